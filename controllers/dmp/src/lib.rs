//! taskframe primitive `dmp`: discrete and rhythmic dynamical movement
//! primitives that encode the reference patterns of a derived strategy
//! (method.md §5), so the robot can replay them, rescale them in time and
//! amplitude, move their goal or anchor, and restart from anywhere.
//!
//! - Discrete DMP: Ijspeert, Nakanishi, Hoffmann, Pastor, Schaal 2013
//!   ([`discrete`]); rhythmic DMP: Ijspeert, Nakanishi, Schaal 2002
//!   ([`rhythmic`]). Multi-dimensional: the dimensions of one primitive
//!   share its canonical system or oscillator.
//! - Per pattern the kind follows the recipe (`kind = "discrete" |
//!   "rhythmic"`); with `kind = "auto"` it follows the segmentation when it
//!   found back-to-back cycles ([`FitHints::periodic`] `= Some(true)` →
//!   rhythmic), and otherwise the data ([`fit::is_periodic`]: start/end
//!   value and slope match → rhythmic, otherwise discrete).
//! - [`fit_strategy`] turns a [`Strategy`] into a [`PrimitiveSet`]
//!   (serde JSON, loadable again); [`runner`] makes a runnable primitive
//!   whose `step` writes into caller storage and never allocates.
//! - `convention = "movement_primitives"` reproduces movement_primitives
//!   0.9.1 (DFKI) for discrete DMPs; every convention is compared with
//!   movement_primitives, pydmps and dmpbbo in `docs/primitives.md`.
#![forbid(unsafe_code)]

pub mod basis;
pub mod discrete;
pub mod error;
pub mod fit;
mod march;
pub mod rhythmic;
mod rk4;

use serde::{Deserialize, Serialize};
use taskframe_core::error::Result;
use taskframe_core::params::PluginParams;
use taskframe_core::plugin::BuildContext;
use taskframe_core::primitive::{
    Demonstration, FitHints, FittedPrimitive, Primitive, PrimitiveRunner, PrimitiveSet,
};
use taskframe_core::registry::{ParamDoc, PluginEntry};
use taskframe_core::strategy::Strategy;
use taskframe_core::RecipeError;

pub use discrete::{DiscreteRunner, DiscreteState};
pub use error::DmpError;
pub use rhythmic::{RhythmicRunner, RhythmicState};

/// Plugins this crate registers, as `(stage table, name)`; the
/// registration test in `taskframe-plugins` checks each is registered.
pub const PLUGINS: &[(&str, &str)] = &[("primitive", "dmp")];

/// The plugin name written into [`FittedPrimitive::plugin`].
pub const NAME: &str = "dmp";

/// Which DMP a pattern gets.
#[derive(Debug, Clone, Copy, PartialEq, Eq, Serialize, Deserialize)]
#[serde(rename_all = "snake_case")]
pub enum Kind {
    /// Rhythmic when the segmentation found back-to-back cycles
    /// ([`FitHints::periodic`] `= Some(true)`); otherwise (segments apart or
    /// unknown) rhythmic for patterns whose ends match
    /// ([`fit::is_periodic`]), discrete for the others.
    Auto,
    /// Always discrete.
    Discrete,
    /// Always rhythmic.
    Rhythmic,
}

/// Whose conventions a discrete DMP follows (docs/primitives.md).
#[derive(Debug, Clone, Copy, PartialEq, Eq, Serialize, Deserialize)]
#[serde(rename_all = "snake_case")]
pub enum Convention {
    /// taskframe's own: Gaussians equally spaced in phase time, LWR,
    /// goal-offset scaling, RK4 with end-point forcing.
    Taskframe,
    /// movement_primitives 0.9.1: Gaussians in x with overlap 0.8,
    /// α_x = −ln 0.01, joint ridge least squares, no (g − y0) scaling,
    /// np.gradient derivatives with zero final velocity, its RK4.
    MovementPrimitives,
}

/// Forcing-term scaling of a discrete DMP.
#[derive(Debug, Clone, Copy, PartialEq, Eq, Serialize, Deserialize)]
#[serde(rename_all = "snake_case")]
pub enum Scaling {
    /// Ijspeert 2013 eq. 2.3: `f ∝ (g − y0)`, written as
    /// `σ = (g − y0)/(g_demo − y0_demo)` times weights in demonstration
    /// units; off (σ = 1) for a dimension whose demonstrated offset is below
    /// 1e-3 of its range.
    GoalOffset,
    /// No scaling with the goal (movement_primitives, dmpbbo default).
    None,
}

/// Parameters of `dmp` (recipe table `[primitive]`).
#[derive(Debug, Clone, PartialEq, Serialize, Deserialize)]
#[serde(deny_unknown_fields, default)]
pub struct DmpParams {
    /// `auto` | `discrete` | `rhythmic` (see [`Dmp::choose_kind`]).
    pub kind: Kind,
    /// Number of basis functions K per dimension.
    pub basis: usize,
    /// Spring gain α of the transformation system.
    pub alpha: f64,
    /// Damper ratio β; `None` means α/4 (critical damping).
    pub beta: Option<f64>,
    /// Canonical decay α_x of the discrete DMP: `x(τ) = exp(−α_x)`.
    pub alpha_x: f64,
    /// Value of a basis function at the neighbouring centre (sets widths).
    pub overlap: f64,
    /// Forcing-term scaling of the discrete DMP.
    pub scaling: Scaling,
    /// `taskframe` | `movement_primitives` (discrete DMPs).
    pub convention: Convention,
    /// Regularisation λ ≥ 0 of the weight fit.
    pub regularization: f64,
    /// Periodicity test: `|y(1) − y(0)| ≤ tol · range`.
    pub periodic_value_tol: f64,
    /// Periodicity test: `|y'(1) − y'(0)| ≤ tol · range` (slopes per unit phase).
    pub periodic_slope_tol: f64,
}

impl Default for DmpParams {
    fn default() -> Self {
        DmpParams {
            kind: Kind::Auto,
            basis: 50,
            alpha: 25.0,
            beta: None,
            alpha_x: fit::ALPHA_X_MP,
            overlap: 0.5,
            scaling: Scaling::GoalOffset,
            convention: Convention::Taskframe,
            regularization: 0.0,
            periodic_value_tol: 0.05,
            periodic_slope_tol: 0.5,
        }
    }
}

impl DmpParams {
    /// β, defaulting to α/4.
    pub fn beta(&self) -> f64 {
        self.beta.unwrap_or(self.alpha / 4.0)
    }

    /// Range checks: `Err((key, what is allowed))`.
    pub fn check(&self) -> std::result::Result<(), (&'static str, String)> {
        let pos = |v: f64| v.is_finite() && v > 0.0;
        if !(2..=10_000).contains(&self.basis) {
            return Err(("basis", format!("{}; allowed 2 ..= 10000", self.basis)));
        }
        if !pos(self.alpha) {
            return Err(("alpha", format!("{}; a finite value > 0", self.alpha)));
        }
        if let Some(b) = self.beta {
            if !pos(b) {
                return Err(("beta", format!("{b}; a finite value > 0")));
            }
        }
        if !pos(self.alpha_x) || self.alpha_x > 700.0 {
            return Err(("alpha_x", format!("{}; allowed (0, 700]", self.alpha_x)));
        }
        if !(self.overlap > 1e-6 && self.overlap < 1.0) {
            return Err(("overlap", format!("{}; allowed (1e-6, 1)", self.overlap)));
        }
        if !(self.regularization.is_finite() && self.regularization >= 0.0) {
            return Err((
                "regularization",
                format!("{}; a finite value ≥ 0", self.regularization),
            ));
        }
        for (k, v) in [
            ("periodic_value_tol", self.periodic_value_tol),
            ("periodic_slope_tol", self.periodic_slope_tol),
        ] {
            if !(v.is_finite() && v >= 0.0) {
                return Err((k, format!("{v}; a finite value ≥ 0")));
            }
        }
        Ok(())
    }
}

/// The fitted state of either kind, as stored in [`FittedPrimitive::state`].
#[derive(Debug, Clone, PartialEq, Serialize, Deserialize)]
#[serde(tag = "kind", rename_all = "snake_case")]
pub enum DmpState {
    /// A discrete DMP.
    Discrete(DiscreteState),
    /// A rhythmic DMP.
    Rhythmic(RhythmicState),
}

/// The `dmp` plugin: a configured prototype, cloned per axis.
#[derive(Debug, Clone, Default)]
pub struct Dmp {
    /// Its parameters.
    pub params: DmpParams,
}

impl Dmp {
    /// A plugin with checked parameters.
    pub fn new(params: DmpParams) -> Result<Dmp> {
        params
            .check()
            .map_err(|(key, message)| DmpError::Parameter { key, message })?;
        Ok(Dmp { params })
    }

    /// Fits and returns the typed state (see [`Primitive::fit`]), with no
    /// hints.
    pub fn fit_state(&self, demo: &Demonstration<'_>) -> Result<DmpState> {
        self.fit_state_with(demo, &FitHints::default()).map(|r| r.0)
    }

    /// Whether a pattern gets a rhythmic DMP, and why (the text written to
    /// [`FittedPrimitive::kind_from`]):
    /// 1. `kind = "discrete" | "rhythmic"` in the recipe wins;
    /// 2. `kind = "auto"` and the segmentation found back-to-back cycles
    ///    (`hints.periodic == Some(true)`): rhythmic, the pattern is one cycle
    ///    even where its mean closes only nearly;
    /// 3. otherwise (segments apart, `Some(false)`, or nothing known, `None`):
    ///    rhythmic when the pattern's ends match ([`fit::is_periodic`]).
    pub fn choose_kind(&self, demo: &Demonstration<'_>, hints: &FitHints) -> (bool, &'static str) {
        let p = &self.params;
        match (p.kind, hints.periodic) {
            (Kind::Discrete, _) => (false, "recipe (kind = \"discrete\")"),
            (Kind::Rhythmic, _) => (true, "recipe (kind = \"rhythmic\")"),
            (Kind::Auto, Some(true)) => (true, "segmentation (periodic)"),
            (Kind::Auto, _) => (
                fit::is_periodic(
                    demo.values,
                    demo.dims,
                    p.periodic_value_tol,
                    p.periodic_slope_tol,
                ),
                "pattern ends",
            ),
        }
    }

    /// Fits with hints; returns the typed state and why it has its kind
    /// ([`Dmp::choose_kind`]).
    pub fn fit_state_with(
        &self,
        demo: &Demonstration<'_>,
        hints: &FitHints,
    ) -> Result<(DmpState, &'static str)> {
        demo.validate("primitive", 4)?;
        let p = &self.params;
        // The ranges of the dimensions, when the periodicity test or the
        // discrete fit needs them: one pass for both.
        let ranges = match (p.kind, hints.periodic, p.convention) {
            (Kind::Rhythmic, _, _) | (Kind::Auto, Some(true), _) => None,
            // The movement_primitives fit takes its ranges per column.
            (Kind::Discrete, _, Convention::MovementPrimitives) => None,
            _ => Some(fit::ranges(demo.values, demo.dims)),
        };
        let (periodic, why) = match (p.kind, hints.periodic, &ranges) {
            (Kind::Auto, None | Some(false), Some(r)) => (
                fit::is_periodic_ranged(
                    demo.values,
                    demo.dims,
                    p.periodic_value_tol,
                    p.periodic_slope_tol,
                    r,
                ),
                "pattern ends",
            ),
            _ => self.choose_kind(demo, hints),
        };
        let r = if periodic {
            fit::fit_rhythmic(demo.values, demo.dims, demo.duration_s, p).map(DmpState::Rhythmic)
        } else {
            match &ranges {
                Some(r) => fit::fit_discrete_ranged(demo.values, demo.dims, demo.duration_s, p, r),
                None => fit::fit_discrete(demo.values, demo.dims, demo.duration_s, p),
            }
            .map(DmpState::Discrete)
        };
        r.map(|st| (st, why)).map_err(|message| {
            DmpError::Fit {
                variable: demo.variable.into(),
                message,
            }
            .into()
        })
    }
}

impl Primitive for Dmp {
    fn fit(&self, demo: &Demonstration<'_>) -> Result<FittedPrimitive> {
        self.fit_with(demo, &FitHints::default())
    }

    fn fit_with(&self, demo: &Demonstration<'_>, hints: &FitHints) -> Result<FittedPrimitive> {
        let (state, why) = self.fit_state_with(demo, hints)?;
        let (kind, periodic, start, goal) = match &state {
            DmpState::Discrete(s) => ("discrete", false, s.start.clone(), s.goal.clone()),
            DmpState::Rhythmic(s) => ("rhythmic", true, s.start.clone(), s.anchor.clone()),
        };
        Ok(FittedPrimitive {
            plugin: NAME.into(),
            variable: demo.variable.into(),
            kind: kind.into(),
            periodic,
            dims: demo.dims,
            duration_s: demo.duration_s,
            start,
            goal,
            state: serde_json::to_value(&state).map_err(DmpError::Serialise)?,
            kind_from: why.into(),
        })
    }

    fn runner(&self, fitted: &FittedPrimitive) -> Result<Box<dyn PrimitiveRunner>> {
        runner(fitted)
    }
}

/// The state read with the `kind` tag dispatched by hand: the variant's
/// struct is deserialised straight from the JSON object's other entries
/// (serde's internally tagged enums first copy the whole value into a
/// buffer). `None` on any problem; [`state_of`] then reports the derived
/// deserialiser's error, so messages are those of the derived format.
fn state_by_tag(v: &serde_json::Value) -> Option<DmpState> {
    use serde::de::value::MapDeserializer;
    let obj = v.as_object()?;
    let rest = || {
        MapDeserializer::<_, serde_json::Error>::new(
            obj.iter()
                .filter(|(k, _)| k.as_str() != "kind")
                .map(|(k, v)| (k.as_str(), v)),
        )
    };
    match obj.get("kind")?.as_str()? {
        "discrete" => DiscreteState::deserialize(rest())
            .ok()
            .map(DmpState::Discrete),
        "rhythmic" => RhythmicState::deserialize(rest())
            .ok()
            .map(DmpState::Rhythmic),
        _ => None,
    }
}

/// The typed state of a fitted primitive of this plugin.
pub fn state_of(fitted: &FittedPrimitive) -> Result<DmpState> {
    if fitted.plugin != NAME {
        return Err(DmpError::OtherPlugin {
            variable: fitted.variable.clone(),
            plugin: fitted.plugin.clone(),
        }
        .into());
    }
    if let Some(st) = state_by_tag(&fitted.state) {
        return Ok(st);
    }
    DmpState::deserialize(&fitted.state).map_err(|source| {
        DmpError::BadState {
            variable: fitted.variable.clone(),
            source,
        }
        .into()
    })
}

/// A runner for a fitted `dmp` primitive (also after a JSON round trip).
pub fn runner(fitted: &FittedPrimitive) -> Result<Box<dyn PrimitiveRunner>> {
    let bad = |message: String| DmpError::Runner {
        variable: fitted.variable.clone(),
        message,
    };
    Ok(match state_of(fitted)? {
        DmpState::Discrete(s) => Box::new(DiscreteRunner::from_state(s).map_err(bad)?),
        DmpState::Rhythmic(s) => Box::new(RhythmicRunner::new(&s).map_err(bad)?),
    })
}

/// Every axis of a strategy: a fitted DMP for each position or force
/// pattern, the constant for a force offset, nothing for a free axis.
pub fn fit_strategy(strategy: &Strategy, params: &DmpParams) -> Result<PrimitiveSet> {
    Dmp::new(params.clone())?.fit_strategy(strategy)
}

/// Runs `runner` open loop for `steps` steps of `dt` from its current state;
/// returns positions, `steps × dims` row-major (allocates: for tests,
/// benches and plots, not for the control loop).
pub fn rollout(
    runner: &mut dyn PrimitiveRunner,
    dt: f64,
    steps: usize,
) -> std::result::Result<Vec<f64>, taskframe_core::primitive::StepError> {
    let d = runner.dims();
    let mut out = vec![0.0; steps * d];
    let mut yd = vec![0.0; d];
    let mut ydd = vec![0.0; d];
    for row in out.chunks_exact_mut(d) {
        runner.step(dt, row, &mut yd, &mut ydd)?;
    }
    Ok(out)
}

fn build(
    params: &PluginParams,
    _: &BuildContext,
) -> std::result::Result<Box<dyn Primitive>, RecipeError> {
    let p: DmpParams = params.parse()?;
    p.check().map_err(|(k, m)| params.error(k, m))?;
    Ok(Box::new(Dmp { params: p }))
}

taskframe_core::inventory::submit! {
    PluginEntry::<dyn Primitive> {
        name: "dmp",
        summary: "dynamical movement primitives: rhythmic (Ijspeert 2002) for periodic patterns, discrete (Ijspeert 2013) otherwise",
        params: &[
            ParamDoc { name: "kind", ty: "string", default: "\"auto\"", doc: "auto (rhythmic when the segmentation found back-to-back cycles, else when start/end value and slope match; otherwise discrete) | discrete | rhythmic" },
            ParamDoc { name: "basis", ty: "integer", default: "50", doc: "basis functions K per dimension (2 ..= 10000)" },
            ParamDoc { name: "alpha", ty: "float", default: "25.0", doc: "spring gain α of τż = α(β(g−y) − z) + f" },
            ParamDoc { name: "beta", ty: "float", default: "6.25", doc: "damper ratio β; when not given, alpha/4 (critically damped), i.e. 6.25 for the default alpha" },
            ParamDoc { name: "alpha_x", ty: "float", default: "4.605170185988091", doc: "discrete canonical decay, τẋ = −α_x x; default −ln 0.01 (x(τ) = 0.01)" },
            ParamDoc { name: "overlap", ty: "float", default: "0.5", doc: "value of a basis function at its neighbour's centre, in (1e-6, 1); sets the widths" },
            ParamDoc { name: "scaling", ty: "string", default: "\"goal_offset\"", doc: "discrete forcing scaling: goal_offset (f ∝ g − y0, Ijspeert 2013) | none" },
            ParamDoc { name: "convention", ty: "string", default: "\"taskframe\"", doc: "taskframe | movement_primitives (discrete DMPs reproduce movement_primitives 0.9.1)" },
            ParamDoc { name: "regularization", ty: "float", default: "0.0", doc: "λ ≥ 0 of the weight fit (LWR denominator, or ridge term in movement_primitives mode)" },
            ParamDoc { name: "periodic_value_tol", ty: "float", default: "0.05", doc: "periodic if |y(end) − y(start)| ≤ tol · range" },
            ParamDoc { name: "periodic_slope_tol", ty: "float", default: "0.5", doc: "and |dy/dφ(end) − dy/dφ(start)| ≤ tol · range (slope per unit phase)" },
        ],
        build,
    }
}

#[cfg(test)]
mod tests {
    use super::*;

    /// The hand-dispatched reader equals the derived deserialiser on the
    /// states the plugin writes, and declines (leaving the error to the
    /// derived one) on a bad key, a bad value and an unknown kind.
    #[test]
    fn tag_dispatch_equals_derived_deserialiser() {
        let n = 200;
        for (kind, periodic) in [(Kind::Discrete, false), (Kind::Rhythmic, true)] {
            let values: Vec<f64> = (0..n)
                .flat_map(|j| {
                    let p = std::f64::consts::TAU * j as f64 / (n - 1) as f64;
                    if periodic {
                        [p.cos(), 0.5 * p.sin()]
                    } else {
                        [j as f64 / n as f64, (j as f64 / n as f64).powi(2)]
                    }
                })
                .collect();
            let dmp = Dmp::new(DmpParams {
                kind,
                ..DmpParams::default()
            })
            .unwrap();
            let demo = Demonstration {
                variable: "xy",
                values: &values,
                dims: 2,
                duration_s: 1.0,
            };
            let fitted = dmp.fit(&demo).unwrap();
            let derived = DmpState::deserialize(&fitted.state).unwrap();
            assert_eq!(state_by_tag(&fitted.state), Some(derived.clone()));
            assert_eq!(state_of(&fitted).unwrap(), derived);
            let mut bad = fitted.state.clone();
            bad["extra"] = serde_json::json!(1);
            assert_eq!(state_by_tag(&bad), None);
            let mut bad = fitted.state.clone();
            bad["dims"] = serde_json::json!("two");
            assert_eq!(state_by_tag(&bad), None);
            let mut bad = fitted.state.clone();
            bad["kind"] = serde_json::json!("spline");
            assert_eq!(state_by_tag(&bad), None);
            let mut f = fitted.clone();
            f.state = bad;
            let e = state_of(&f).unwrap_err().to_string();
            assert!(e.contains("bad dmp state") && e.contains("spline"), "{e}");
        }
    }
}
