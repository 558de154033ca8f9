//! Movement primitives (stage `[primitive]`, default plugin `dmp`): encode a
//! reference pattern of the derived strategy so the robot can play it back,
//! rescale it in time and amplitude, and restart it from anywhere
//! (method.md §5).
//!
//! Three plain data types and two traits:
//! - [`Demonstration`]: one pattern sampled uniformly over its duration;
//! - [`FittedPrimitive`]: the fitted, serialisable state of one primitive
//!   (saved in the report, loaded again with [`load_runner`]);
//! - [`PrimitiveSet`]: per axis of a [`Strategy`] the fitted pattern, the
//!   constant force offset, or nothing (free axis);
//! - [`Primitive`]: the plugin trait (fit, and build a runner);
//! - [`PrimitiveRunner`]: a runnable primitive whose [`PrimitiveRunner::step`]
//!   writes into caller-provided storage and never allocates (1 kHz loop).

use std::collections::BTreeMap;

use serde::{Deserialize, Serialize};

use crate::axis::Axis;
use crate::error::{Error, Result};
use crate::params::PluginParams;
use crate::plugin::BuildContext;
use crate::registry::{listing, Registry, StageListing};
use crate::strategy::{ControllerKind, Reference, Strategy};

/// One demonstrated pattern: `samples × dims` values, row-major, sampled
/// uniformly over `[0, duration_s]` with both ends included (the phase grid
/// `φ_j = j/(N−1)` of method.md §2, turned into time by the mean segment
/// duration).
#[derive(Debug, Clone, Copy)]
pub struct Demonstration<'a> {
    /// The variable (`x`, `fz`, …); for several dimensions a joined name.
    pub variable: &'a str,
    /// Sample `j`, dimension `d` is `values[j * dims + d]`.
    pub values: &'a [f64],
    /// Number of dimensions (≥ 1).
    pub dims: usize,
    /// Duration (s) of the pattern: the movement time of a discrete pattern,
    /// the period of a periodic one.
    pub duration_s: f64,
}

impl Demonstration<'_> {
    /// Number of samples, `values.len() / dims`.
    pub fn samples(&self) -> usize {
        self.values.len().checked_div(self.dims).unwrap_or(0)
    }

    /// Checks the shape and values: `dims ≥ 1`, at least `min_samples`
    /// samples, a whole number of rows, finite values, and a finite
    /// positive duration. The error names the variable and what was expected.
    pub fn validate(&self, stage: &str, min_samples: usize) -> Result<()> {
        let what = |m: String| Error::stage(stage, format!("pattern `{}`: {m}", self.variable));
        if self.dims == 0 {
            return Err(what("needs at least one dimension".into()));
        }
        if !self.values.len().is_multiple_of(self.dims) {
            return Err(what(format!(
                "{} values is not a whole number of {}-dimensional samples",
                self.values.len(),
                self.dims
            )));
        }
        if self.samples() < min_samples {
            return Err(what(format!(
                "has {} samples; at least {min_samples} are needed",
                self.samples()
            )));
        }
        // The fast test first; the search only for the message.
        let bad = (!all_finite(self.values))
            .then(|| self.values.iter().position(|v| !v.is_finite()))
            .flatten();
        if let Some(i) = bad {
            return Err(what(format!(
                "sample {} (dimension {}) is {}; all values must be finite",
                i / self.dims,
                i % self.dims,
                self.values[i]
            )));
        }
        if !(self.duration_s.is_finite() && self.duration_s > 0.0) {
            return Err(what(format!(
                "duration {} s; a finite duration > 0 is needed",
                self.duration_s
            )));
        }
        Ok(())
    }
}

/// Whether every value is finite, in chunks of 8 lanes: `v · 0` is ±0 for
/// a finite `v` and NaN for ±∞ or NaN, and a NaN stays NaN through the
/// sums, so a lane sum is 0 exactly when every value of the lane is finite
/// (no early exit: vector instructions, about 1 per 2 values).
fn all_finite(values: &[f64]) -> bool {
    let (chunks, rest) = values.as_chunks::<8>();
    let mut acc = [0.0f64; 8];
    for c in chunks {
        for l in 0..8 {
            acc[l] += c[l] * 0.0;
        }
    }
    acc.iter().all(|a| *a == 0.0) && rest.iter().all(|v| v.is_finite())
}

/// The fitted state of one primitive: everything needed to run it again,
/// serialisable with serde (JSON in the report).
///
/// The generic fields say what the primitive is; `state` holds the plugin's
/// own parameters (weights, gains, basis), read back by the same plugin's
/// [`Primitive::runner`].
#[derive(Debug, Clone, PartialEq, Serialize, Deserialize)]
pub struct FittedPrimitive {
    /// The plugin that fitted it (`dmp`), used by [`load_runner`].
    pub plugin: String,
    /// The demonstrated variable (`x`, `fy`, …).
    pub variable: String,
    /// The plugin's kind of primitive (`discrete`, `rhythmic`, …).
    pub kind: String,
    /// True for a periodic (rhythmic) primitive.
    pub periodic: bool,
    /// Number of dimensions.
    pub dims: usize,
    /// Demonstrated duration or period, s.
    pub duration_s: f64,
    /// Demonstrated start, per dimension.
    pub start: Vec<f64>,
    /// Demonstrated goal (discrete) or anchor (rhythmic), per dimension.
    pub goal: Vec<f64>,
    /// The plugin's own state.
    pub state: serde_json::Value,
    /// Why the primitive got its kind, e.g. `recipe (kind = "rhythmic")`,
    /// `segmentation (periodic)` or `pattern ends` (empty when the plugin
    /// does not say; omitted from the JSON then).
    #[serde(default, skip_serializing_if = "String::is_empty")]
    pub kind_from: String,
}

/// What the analysis knows about the demonstrated patterns beyond their
/// samples, passed to [`Primitive::fit_with`]. A plugin may ignore it.
#[derive(Debug, Clone, Copy, PartialEq, Eq, Default)]
pub struct FitHints {
    /// Whether the segmentation found back-to-back cycles of a periodic
    /// motion in every trial ([`crate::segmentation::SegmentationReport::periodic`]):
    /// `Some(true)` means each pattern is one cycle, `Some(false)` that the
    /// segments are separated (by rests or gaps), `None` that it is not known.
    pub periodic: Option<bool>,
}

impl FitHints {
    /// The hints of an analysis's segmentation.
    pub fn from_segmentation(seg: &crate::segmentation::SegmentationReport) -> FitHints {
        FitHints {
            periodic: Some(seg.periodic()),
        }
    }
}

/// What the primitive stage produced for one axis.
#[derive(Debug, Clone, PartialEq, Serialize, Deserialize)]
#[serde(tag = "type", rename_all = "snake_case")]
pub enum AxisPrimitive {
    /// A position or force pattern encoded by a fitted primitive.
    Pattern {
        /// `position` or `force`.
        controller: ControllerKind,
        /// The fitted primitive.
        primitive: FittedPrimitive,
    },
    /// A constant force offset (method.md §5): no primitive is needed.
    Constant {
        /// The force variable (`fz`).
        variable: String,
        /// Mean of μ_F, N (or N·m).
        value: f64,
        /// Per trial, in recipe order (to switch between demonstrated levels).
        per_trial: Vec<f64>,
    },
    /// A free axis: no reference.
    None,
}

/// The primitives of a whole strategy, per axis in order x … rz.
#[derive(Debug, Clone, PartialEq, Default, Serialize, Deserialize)]
pub struct PrimitiveSet {
    /// Per axis present in the strategy.
    pub axes: BTreeMap<Axis, AxisPrimitive>,
}

impl PrimitiveSet {
    /// Serialises to pretty JSON.
    pub fn to_json(&self) -> Result<String> {
        serde_json::to_string_pretty(self).map_err(|e| {
            Error::context("primitive", format!("cannot serialise primitives: {e}"), e)
        })
    }

    /// Reads a set written by [`PrimitiveSet::to_json`]; the error says
    /// where the JSON is wrong.
    pub fn from_json(text: &str) -> Result<PrimitiveSet> {
        serde_json::from_str(text)
            .map_err(|e| Error::context("primitive", format!("bad primitive JSON: {e}"), e))
    }
}

/// An error of a running primitive. `Copy` and allocation-free, so it can
/// be returned from the 1 kHz loop.
#[derive(Debug, Clone, Copy, PartialEq, Eq)]
#[non_exhaustive]
pub enum StepError {
    /// A slice had the wrong length.
    DimensionMismatch {
        /// The primitive's number of dimensions.
        expected: usize,
        /// The slice's length.
        got: usize,
    },
    /// A value was not finite or out of its range; names the argument.
    InvalidValue(&'static str),
}

impl std::fmt::Display for StepError {
    fn fmt(&self, f: &mut std::fmt::Formatter<'_>) -> std::fmt::Result {
        match self {
            StepError::DimensionMismatch { expected, got } => write!(
                f,
                "slice of length {got} given to a {expected}-dimensional primitive"
            ),
            StepError::InvalidValue(what) => write!(f, "invalid {what}"),
        }
    }
}

impl std::error::Error for StepError {}

/// Checks a slice length against the primitive's dimension.
pub fn check_dims(expected: usize, got: usize) -> std::result::Result<(), StepError> {
    if expected == got {
        Ok(())
    } else {
        Err(StepError::DimensionMismatch { expected, got })
    }
}

/// A runnable primitive. State lives inside (allocated when it is built);
/// every method below takes and writes caller storage and must not
/// allocate, lock or do I/O.
///
/// # Implementation
/// - Start at the demonstrated start with zero velocity, phase 0.
/// - [`PrimitiveRunner::step`] advances by `dt` seconds and writes the
///   position, velocity and acceleration reference at the new time; slices
///   of the wrong length, `dt ≤ 0` or non-finite input give a [`StepError`]
///   and leave the state unchanged. Outputs are always finite.
/// - Setters take effect from the next step on.
pub trait PrimitiveRunner: Send + Sync + dyn_clone::DynClone {
    /// Number of dimensions.
    fn dims(&self) -> usize;
    /// True for a periodic primitive.
    fn periodic(&self) -> bool;
    /// Restarts at `start` with zero velocity, phase 0, time 0.
    fn reset(&mut self, start: &[f64]) -> std::result::Result<(), StepError>;
    /// A new goal (discrete) or anchor / centre of oscillation (rhythmic).
    fn set_goal(&mut self, goal: &[f64]) -> std::result::Result<(), StepError>;
    /// Temporal scaling: the new movement duration (discrete) or period
    /// (rhythmic), s.
    fn set_duration(&mut self, duration_s: f64) -> std::result::Result<(), StepError>;
    /// Amplitude scaling: multiplies the forcing term (1 = as demonstrated).
    fn set_amplitude(&mut self, scale: f64) -> std::result::Result<(), StepError>;
    /// Advances by `dt` seconds and writes position `y`, velocity `yd` and
    /// acceleration `ydd` (each of length [`PrimitiveRunner::dims`]).
    fn step(
        &mut self,
        dt: f64,
        y: &mut [f64],
        yd: &mut [f64],
        ydd: &mut [f64],
    ) -> std::result::Result<(), StepError>;
    /// Phase: elapsed fraction of the movement (discrete, 1 at the nominal
    /// end, then beyond) or fraction of the current cycle in `[0, 1)`.
    fn phase(&self) -> f64;
    /// Time since the last reset, s.
    fn time(&self) -> f64;
}
dyn_clone::clone_trait_object!(PrimitiveRunner);

/// The movement-primitive plugin: fits patterns and runs fitted ones.
///
/// A configured prototype is cloned per axis (`dyn-clone`).
///
/// # Implementation
/// - [`Primitive::fit`] validates the demonstration (see
///   [`Demonstration::validate`]), never panics and never returns NaN.
/// - [`Primitive::runner`] must accept every [`FittedPrimitive`] this
///   plugin produced, also after a JSON round trip, and reject others with a
///   clear error; it may allocate (it is not in the control loop).
pub trait Primitive: Send + Sync + dyn_clone::DynClone {
    /// Fits one pattern.
    fn fit(&self, demo: &Demonstration<'_>) -> Result<FittedPrimitive>;

    /// Fits one pattern knowing [`FitHints`] (the segmentation's verdict);
    /// the default ignores the hints and calls [`Primitive::fit`].
    fn fit_with(&self, demo: &Demonstration<'_>, hints: &FitHints) -> Result<FittedPrimitive> {
        let _ = hints;
        self.fit(demo)
    }

    /// A runner for a fitted primitive.
    fn runner(&self, fitted: &FittedPrimitive) -> Result<Box<dyn PrimitiveRunner>>;

    /// Every axis of a strategy: a fitted primitive for each position or
    /// force pattern, the constant for a force offset, nothing for a free
    /// axis (method.md §5). Same as [`Primitive::fit_strategy_with`] with
    /// no hints.
    fn fit_strategy(&self, strategy: &Strategy) -> Result<PrimitiveSet> {
        self.fit_strategy_with(strategy, &FitHints::default())
    }

    /// [`Primitive::fit_strategy`] with each pattern fitted by
    /// [`Primitive::fit_with`] and `hints`.
    fn fit_strategy_with(&self, strategy: &Strategy, hints: &FitHints) -> Result<PrimitiveSet> {
        let mut axes = BTreeMap::new();
        for (axis, decision) in &strategy.axes {
            let p = match &decision.reference {
                Reference::Pattern {
                    variable,
                    values,
                    duration_s,
                } => AxisPrimitive::Pattern {
                    controller: decision.controller,
                    primitive: self.fit_with(
                        &Demonstration {
                            variable,
                            values,
                            dims: 1,
                            duration_s: *duration_s,
                        },
                        hints,
                    )?,
                },
                Reference::Offset { offset, per_trial } => AxisPrimitive::Constant {
                    variable: axis.force().to_string(),
                    value: *offset,
                    per_trial: per_trial.clone(),
                },
                Reference::None => AxisPrimitive::None,
            };
            axes.insert(*axis, p);
        }
        Ok(PrimitiveSet { axes })
    }
}
dyn_clone::clone_trait_object!(Primitive);

crate::declare_stage!(dyn Primitive, "primitive", Some("dmp"));

/// A runner for a fitted primitive loaded from a report: builds its plugin
/// (named in [`FittedPrimitive::plugin`]) with default parameters and asks
/// it for a runner. The plugin crate must be linked (`taskframe-plugins`).
pub fn load_runner(fitted: &FittedPrimitive) -> Result<Box<dyn PrimitiveRunner>> {
    let params = PluginParams::empty(&["primitive"]);
    let plugin = Registry::<dyn Primitive>::get().build(
        &fitted.plugin,
        &params,
        &BuildContext::default(),
    )?;
    plugin.runner(fitted)
}

/// Listings of the stages declared in this module.
pub fn listings() -> Vec<StageListing> {
    vec![listing::<dyn Primitive>()]
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn demonstration_validation() {
        let v = [0.0, 1.0, 2.0, 3.0];
        let ok = Demonstration {
            variable: "x",
            values: &v,
            dims: 2,
            duration_s: 1.0,
        };
        assert_eq!(ok.samples(), 2);
        ok.validate("primitive", 2).unwrap();
        assert!(ok.validate("primitive", 3).is_err());
        let bad = Demonstration { dims: 3, ..ok };
        assert!(bad.validate("primitive", 1).is_err());
        let nan = [0.0, f64::NAN];
        let e = Demonstration {
            values: &nan,
            dims: 1,
            ..ok
        }
        .validate("primitive", 1)
        .unwrap_err();
        assert!(e.to_string().contains("sample 1"), "{e}");
        let neg = Demonstration {
            duration_s: -1.0,
            ..ok
        };
        assert!(neg.validate("primitive", 1).is_err());
    }

    /// The chunked finiteness test finds ±∞ and NaN at every position of
    /// the 8-lane chunks and of the remainder, and huge finite values pass;
    /// `validate` names the first bad sample.
    #[test]
    fn all_finite_finds_every_non_finite_value() {
        for n in [0usize, 1, 7, 8, 9, 16, 23, 40] {
            let base: Vec<f64> = (0..n).map(|i| f64::MAX * (-1f64).powi(i as i32)).collect();
            assert!(all_finite(&base), "n {n}");
            for i in 0..n {
                for bad in [f64::INFINITY, f64::NEG_INFINITY, f64::NAN] {
                    let mut v = base.clone();
                    v[i] = bad;
                    assert!(!all_finite(&v), "n {n} at {i}: {bad}");
                    if i + 1 < n {
                        v[n - 1] = f64::NAN;
                    }
                    let e = Demonstration {
                        variable: "x",
                        values: &v,
                        dims: 1,
                        duration_s: 1.0,
                    }
                    .validate("primitive", 1)
                    .unwrap_err();
                    assert!(e.to_string().contains(&format!("sample {i} ")), "{e}");
                }
            }
        }
    }

    #[test]
    fn step_error_messages() {
        assert_eq!(check_dims(3, 3), Ok(()));
        let e = check_dims(3, 2).unwrap_err();
        assert!(e.to_string().contains("length 2"));
    }

    #[test]
    fn kind_from_is_optional_in_the_json() {
        let f = FittedPrimitive {
            plugin: "dmp".into(),
            variable: "x".into(),
            kind: "discrete".into(),
            periodic: false,
            dims: 1,
            duration_s: 1.0,
            start: vec![0.0],
            goal: vec![1.0],
            state: serde_json::Value::Null,
            kind_from: String::new(),
        };
        // A report written before `kind_from` existed loads unchanged.
        let text = serde_json::to_string(&f).unwrap();
        assert!(!text.contains("kind_from"), "{text}");
        assert_eq!(serde_json::from_str::<FittedPrimitive>(&text).unwrap(), f);
        let g = FittedPrimitive {
            kind_from: "pattern ends".into(),
            ..f
        };
        let text = serde_json::to_string(&g).unwrap();
        assert!(text.contains("\"kind_from\":\"pattern ends\""), "{text}");
        assert_eq!(serde_json::from_str::<FittedPrimitive>(&text).unwrap(), g);
    }

    #[test]
    fn hints_of_a_segmentation() {
        use crate::segmentation::{SegmentationReport, TrialSegmentation};
        let mut seg = SegmentationReport::default();
        // No trial: nothing is periodic.
        assert_eq!(FitHints::from_segmentation(&seg).periodic, Some(false));
        seg.trials.push(TrialSegmentation {
            periodic: true,
            ..TrialSegmentation::default()
        });
        assert_eq!(FitHints::from_segmentation(&seg).periodic, Some(true));
        assert_eq!(FitHints::default().periodic, None);
    }

    #[test]
    fn primitive_stage_is_listed() {
        let l = listings();
        assert_eq!(l.len(), 1);
        assert_eq!(l[0].table, "primitive");
    }
}
