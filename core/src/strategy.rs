//! The derived control strategy: per axis the controller, the deciding
//! condition, every metric with its margin, the references, and the
//! stiffness law (method.md §3–§4).

use std::collections::BTreeMap;

use serde::{Deserialize, Serialize};

use crate::axis::Axis;

/// The controller prescribed for one axis.
#[derive(Debug, Clone, Copy, PartialEq, Eq, Hash, Serialize, Deserialize)]
#[serde(rename_all = "snake_case")]
pub enum ControllerKind {
    /// Impedance control tracking the mean position pattern μ_x.
    Position,
    /// Force control of a constant offset (mean of μ_F).
    ForceOffset,
    /// Force control tracking the mean force pattern μ_F.
    Force,
    /// Zero stiffness, damping only.
    Free,
}

impl ControllerKind {
    /// The contract name (`position`, `force_offset`, `force`, `free`).
    pub fn as_str(self) -> &'static str {
        match self {
            ControllerKind::Position => "position",
            ControllerKind::ForceOffset => "force_offset",
            ControllerKind::Force => "force",
            ControllerKind::Free => "free",
        }
    }
}

impl std::fmt::Display for ControllerKind {
    fn fmt(&self, f: &mut std::fmt::Formatter<'_>) -> std::fmt::Result {
        f.write_str(self.as_str())
    }
}

/// The condition of Fig. 2 (Peternel 2017) that decided an axis.
#[derive(Debug, Clone, Copy, PartialEq, Eq, Hash, Serialize, Deserialize)]
#[serde(rename_all = "snake_case")]
pub enum Condition {
    /// Force offset, eqs. (2)–(3).
    Condition1,
    /// Consistency, eqs. (4)–(6).
    Condition2,
    /// Arbitration by a dynamics model, eqs. (7)–(10).
    Condition3,
}

impl Condition {
    /// The contract name (`condition1` …).
    pub fn as_str(self) -> &'static str {
        match self {
            Condition::Condition1 => "condition1",
            Condition::Condition2 => "condition2",
            Condition::Condition3 => "condition3",
        }
    }
}

/// One metric of the derivation with its threshold and margin.
///
/// `margin` is signed so that a positive margin always means "the test
/// holds": `value − threshold` for a `>` test (f1, f2, w), and
/// `threshold − value` for a `<` test (q). It may be ±∞, never NaN.
#[derive(Debug, Clone, Copy, PartialEq, Serialize, Deserialize)]
pub struct Metric {
    /// The metric's value (may be +∞, never NaN).
    pub value: f64,
    /// The threshold it is compared with.
    pub threshold: f64,
    /// Signed distance to the threshold; > 0 means the test holds.
    pub margin: f64,
    /// The test: `">"` or `"<"`.
    pub test: Test,
}

/// Direction of a threshold test.
#[derive(Debug, Clone, Copy, PartialEq, Eq, Serialize, Deserialize)]
pub enum Test {
    /// Holds when value > threshold.
    #[serde(rename = ">")]
    Above,
    /// Holds when value < threshold.
    #[serde(rename = "<")]
    Below,
}

impl Metric {
    /// A metric tested with `value > threshold`.
    pub fn above(value: f64, threshold: f64) -> Metric {
        Metric {
            value,
            threshold,
            margin: finite_diff(value, threshold),
            test: Test::Above,
        }
    }
    /// A metric tested with `value < threshold`.
    pub fn below(value: f64, threshold: f64) -> Metric {
        Metric {
            value,
            threshold,
            margin: finite_diff(threshold, value),
            test: Test::Below,
        }
    }
    /// Whether the test holds.
    pub fn holds(&self) -> bool {
        match self.test {
            Test::Above => self.value > self.threshold,
            Test::Below => self.value < self.threshold,
        }
    }
}

fn finite_diff(a: f64, b: f64) -> f64 {
    let d = a - b;
    if d.is_nan() {
        0.0
    } else {
        d
    }
}

/// The reference an axis' controller follows.
#[derive(Debug, Clone, PartialEq, Serialize, Deserialize)]
#[serde(tag = "kind", rename_all = "snake_case")]
pub enum Reference {
    /// Constant force: the mean of μ_F, and per trial the mean over that
    /// trial's segments alone.
    Offset {
        /// Mean of μ_F over φ, N (or N·m).
        offset: f64,
        /// Per trial, in recipe order.
        per_trial: Vec<f64>,
    },
    /// A pattern over phase (μ_x for position, μ_F for force).
    Pattern {
        /// The variable (`x`, `fx`, …).
        variable: String,
        /// μ_v on the phase grid.
        values: Vec<f64>,
        /// Mean segment duration, s: the pattern's period or length.
        duration_s: f64,
    },
    /// No reference: zero stiffness, damping only.
    None,
}

/// The decision for one axis.
#[derive(Debug, Clone, PartialEq, Serialize, Deserialize)]
pub struct AxisDecision {
    /// The prescribed controller.
    pub controller: ControllerKind,
    /// The condition that decided it.
    pub decided_by: Condition,
    /// Every metric by name: `f1`, `f2`, `w_pos`, `w_force`, and each
    /// dynamics model's residuals (`q_k`, `q_b`, `q_m` for the
    /// mass-spring-damper), whether or not the decision needed it.
    pub metrics: BTreeMap<String, Metric>,
    /// The dynamics metric that resolved a conflict, if one did.
    pub explained_by: Option<String>,
    /// The reference.
    pub reference: Reference,
    /// One sentence on why, for readers of the report.
    pub reason: String,
    /// Per threshold (`f_th1`, `f_th2`, `w_th`, `q_th`, `s_th`), the largest
    /// interval around the recipe's value over which this axis' controller
    /// (for `s_th`: the stiffness coupling) stays the same, the other
    /// thresholds fixed (docs/derivation.md, "Threshold sensitivity").
    /// Empty where the derivation does not compute it.
    #[serde(default, skip_serializing_if = "BTreeMap::is_empty")]
    pub robust_range: BTreeMap<String, RobustRange>,
    /// Sections within the period (`[derivation] sections = true`, issue
    /// #18; docs/derivation.md, "Sections within the period"): in phase
    /// order, covering [0, 1] exactly, neighbours with different
    /// controllers. Empty when sections are off (the paper), and then
    /// absent from the JSON. The top-level `controller` stays the
    /// whole-period decision.
    #[serde(default, skip_serializing_if = "Vec::is_empty")]
    pub sections: Vec<Section>,
}

/// One section of an axis' period with its own decision (issue #18).
///
/// A section spans the phase-grid points `index[0] ..= index[1]` of
/// `φ_j = j/(N−1)`, i.e. phase `[phase[0], phase[1]] = [index[0]/(N−1),
/// index[1]/(N−1)]`; neighbouring sections share their boundary point
/// (`next.index[0] == this.index[1]`), the first starts at 0 and the last
/// ends at 1. The decision is the whole-period derivation (conditions 1–3)
/// applied to the phase slice alone.
#[derive(Debug, Clone, PartialEq, Serialize, Deserialize)]
pub struct Section {
    /// `[from, to]`, phase in [0, 1] (`from < to`).
    pub phase: [f64; 2],
    /// First and last phase-grid index of the section, both included.
    pub index: [usize; 2],
    /// The controller in this section.
    pub controller: ControllerKind,
    /// The condition that decided it, on the slice.
    pub decided_by: Condition,
    /// The metrics of the slice (same names as [`AxisDecision::metrics`]).
    pub metrics: BTreeMap<String, Metric>,
    /// The dynamics metric that resolved a conflict, if one did.
    #[serde(default)]
    pub explained_by: Option<String>,
    /// The reference on the slice: a `Pattern` holds `μ_v[index[0] ..=
    /// index[1]]` (both ends included, so `values[k]` is at phase
    /// `phase[0] + k/(N−1)`) with `duration_s` = mean segment duration ×
    /// (`phase[1] − phase[0]`); an `Offset` is the mean of μ_F over the
    /// slice (per trial: the trial's mean over the slice).
    pub reference: Reference,
    /// One sentence on why.
    #[serde(default)]
    pub reason: String,
}

impl Section {
    /// Whether phase `phi` ∈ [0, 1] lies in this section (`from ≤ φ < to`,
    /// the last section also takes φ = 1).
    pub fn contains(&self, phi: f64) -> bool {
        phi >= self.phase[0] && (phi < self.phase[1] || (self.phase[1] >= 1.0 && phi <= 1.0))
    }
}

impl AxisDecision {
    /// The section that holds phase `phi` (wrapped into [0, 1)), or `None`
    /// when the axis has no sections.
    pub fn section_at(&self, phi: f64) -> Option<&Section> {
        if self.sections.is_empty() {
            return None;
        }
        let p = if (0.0..=1.0).contains(&phi) {
            phi
        } else {
            phi.rem_euclid(1.0)
        };
        self.sections
            .iter()
            .find(|s| s.contains(p))
            .or(self.sections.last())
    }
}

/// The interval of one threshold over which a decision stays the same,
/// with what it becomes beyond each end.
///
/// The decision is piecewise constant in each threshold: it changes only
/// where the threshold equals a metric it is compared with, so `lo` and
/// `hi` are metric values (or the end of the threshold's domain: 0, or 1
/// for `s_th`, and +∞).
#[derive(Debug, Clone, PartialEq, Serialize, Deserialize)]
pub struct RobustRange {
    /// The recipe's value of the threshold.
    pub value: f64,
    /// Lower end (the domain's end where `below` is `None`).
    #[serde(with = "inf_as_string")]
    pub lo: f64,
    /// Whether `lo` itself belongs to the interval.
    pub lo_closed: bool,
    /// Upper end (+∞ where `above` is `None`).
    #[serde(with = "inf_as_string")]
    pub hi: f64,
    /// Whether `hi` itself belongs to the interval.
    pub hi_closed: bool,
    /// The decision just below `lo`, where `lo` is a flip.
    pub below: Option<String>,
    /// The decision just above `hi`, where `hi` is a flip.
    pub above: Option<String>,
}

impl RobustRange {
    /// The nearer of the two flips as `(the threshold's bound, the
    /// comparison that flips, the decision it flips to)`, measured
    /// relative to the recipe's value; `None` when no flip is finite.
    pub fn nearest_flip(&self) -> Option<(f64, &'static str, &str)> {
        let rel = |b: f64| (b - self.value).abs() / self.value.abs().max(f64::MIN_POSITIVE);
        let lo = self
            .below
            .as_deref()
            .map(|d| (self.lo, if self.lo_closed { "<" } else { "≤" }, d));
        let hi = self
            .above
            .as_deref()
            .map(|d| (self.hi, if self.hi_closed { ">" } else { "≥" }, d));
        match (lo, hi) {
            (Some(l), Some(h)) => Some(if rel(l.0) <= rel(h.0) { l } else { h }),
            (l, h) => l.or(h),
        }
    }
}

/// A trial's stiffness on every axis, at that trial's force reference.
#[derive(Debug, Clone, PartialEq, Serialize, Deserialize)]
pub struct TrialStiffness {
    /// Trial name.
    pub trial: String,
    /// The coupled axis' force reference in this trial (|mean μ_v^i|), where
    /// coupled.
    pub force_reference: Option<f64>,
    /// K per axis x … rz: `K_const + k_K |v|` (N/m or N·m/rad).
    pub k: [f64; 6],
}

/// The stiffness behaviour derived from muscle activity (method.md §4).
#[derive(Debug, Clone, PartialEq, Serialize, Deserialize)]
pub struct StiffnessLaw {
    /// True when K follows a force variable, eq. (12).
    pub coupled: bool,
    /// The coupled force axis.
    pub variable: Option<Axis>,
    /// The chosen axis' s, eq. (11).
    pub s: Option<f64>,
    /// s of every force-controlled axis that could be computed.
    pub candidates: BTreeMap<Axis, f64>,
    /// The threshold s_th.
    pub s_th: f64,
    /// `K_const` per axis x … rz.
    pub k_const: [f64; 6],
    /// `k_K` per axis x … rz; applied on position axes only.
    pub k_k: [f64; 6],
    /// Per trial, K at that trial's force reference.
    pub per_trial: Vec<TrialStiffness>,
    /// Why the law is coupled or not.
    pub reason: String,
}

impl StiffnessLaw {
    /// Eqs. (12), (15): `K_a = K_const,a + k_K,a |v|` on position axes when
    /// coupled; `K_const,a` elsewhere. `v` is the coupled axis' force
    /// reference at that moment.
    pub fn stiffness(&self, axis: Axis, position_axis: bool, v: f64) -> f64 {
        let i = axis.index();
        if self.coupled && position_axis {
            self.k_const[i] + self.k_k[i] * v.abs()
        } else {
            self.k_const[i]
        }
    }
}

/// The derived strategy for all axes present.
#[derive(Debug, Clone, PartialEq, Serialize, Deserialize)]
pub struct Strategy {
    /// Per axis, in order x … rz.
    pub axes: BTreeMap<Axis, AxisDecision>,
    /// The stiffness law.
    pub stiffness: StiffnessLaw,
    /// Warnings of the derivation (see [`crate::warning`]); the report
    /// lists them after the pipeline's.
    #[serde(default, skip_serializing_if = "Vec::is_empty")]
    pub warnings: Vec<crate::warning::Warning>,
}

/// ±∞ written as the strings `"inf"` / `"-inf"`, as in the report JSON
/// (`crate::report`), so a [`RobustRange`] survives a serde_json round trip
/// (serde_json would write an infinite `f64` as `null`, which does not read
/// back as a number).
mod inf_as_string {
    use serde::{de, Deserialize, Deserializer, Serializer};

    pub fn serialize<S: Serializer>(x: &f64, s: S) -> Result<S::Ok, S::Error> {
        if *x == f64::INFINITY {
            s.serialize_str("inf")
        } else if *x == f64::NEG_INFINITY {
            s.serialize_str("-inf")
        } else {
            s.serialize_f64(*x)
        }
    }

    #[derive(Deserialize)]
    #[serde(untagged)]
    enum NumOrStr {
        Num(f64),
        Str(String),
    }

    pub fn deserialize<'de, D: Deserializer<'de>>(d: D) -> Result<f64, D::Error> {
        match NumOrStr::deserialize(d)? {
            NumOrStr::Num(x) => Ok(x),
            NumOrStr::Str(s) if s == "inf" => Ok(f64::INFINITY),
            NumOrStr::Str(s) if s == "-inf" => Ok(f64::NEG_INFINITY),
            NumOrStr::Str(s) => Err(de::Error::custom(format!(
                "expected a number, \"inf\" or \"-inf\", found \"{s}\""
            ))),
        }
    }
}

#[cfg(test)]
mod robust_range_serde_tests {
    use super::RobustRange;

    #[test]
    fn an_unbounded_range_round_trips_through_json() {
        let r = RobustRange {
            value: 2.0,
            lo: 0.0,
            lo_closed: true,
            hi: f64::INFINITY,
            hi_closed: false,
            below: None,
            above: None,
        };
        let text = serde_json::to_string(&r).unwrap();
        assert!(text.contains("\"hi\":\"inf\""), "{text}");
        let back: RobustRange = serde_json::from_str(&text).unwrap();
        assert_eq!(back, r);
        let finite = RobustRange {
            hi: 3.841,
            above: Some("free".into()),
            ..r
        };
        let back: RobustRange =
            serde_json::from_str(&serde_json::to_string(&finite).unwrap()).unwrap();
        assert_eq!(back, finite);
    }

    #[test]
    fn a_bad_bound_names_what_was_expected() {
        let e = serde_json::from_str::<RobustRange>(
            r#"{"value":2,"lo":0,"lo_closed":true,"hi":"big","hi_closed":false,"below":null,"above":null}"#,
        )
        .unwrap_err()
        .to_string();
        assert!(e.contains("expected a number, \"inf\" or \"-inf\""), "{e}");
    }
}
