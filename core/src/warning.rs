//! Warnings: things a user should look at that do not stop the analysis
//! (JSON `warnings`, the text report, the HTML report).
//!
//! Any stage may add warnings: the pipeline collects those of the data
//! source, the task-frame stage and its own checks of the phase set into
//! [`crate::pipeline::Analysis::warnings`]; a derivation puts its own into
//! [`crate::strategy::Strategy::warnings`]. The report lists both
//! ([`crate::pipeline::Analysis::all_warnings`]).
//!
//! Each warning has a `kind` (a stable snake_case code, see [`kinds`]), the
//! trial and the axis or variable it concerns where it concerns one, and
//! one sentence saying what was found, with the figure and its limit, and
//! what to do.

use serde::{Deserialize, Serialize};
use serde_json::{json, Value};

/// The kinds of warning raised by core and the stock plugins. Plugins may
/// use their own codes (snake_case).
pub mod kinds {
    /// The spread between trials dominates the standard deviation of an
    /// axis (suggest `[phase] position = "relative"`).
    pub const TRIAL_SPREAD: &str = "trial_spread";
    /// A trial moves the other way round from the rest.
    pub const REVERSED_TRIAL: &str = "reversed_trial";
    /// A variable (motion or force column, EMG channel) is missing from
    /// some trials and was left out of the analysis.
    pub const MISSING_VARIABLE: &str = "missing_variable";
    /// An estimated task frame has low confidence.
    pub const LOW_CONFIDENCE: &str = "low_confidence";
}

/// One warning.
#[derive(Debug, Clone, PartialEq, Eq, Serialize, Deserialize)]
pub struct Warning {
    /// Stable code ([`kinds`]).
    pub kind: String,
    /// The trial it concerns, where one.
    #[serde(default, skip_serializing_if = "Option::is_none")]
    pub trial: Option<String>,
    /// The axis or variable it concerns (`x`, `fz`, `emg.BB`), where one.
    #[serde(default, skip_serializing_if = "Option::is_none")]
    pub axis: Option<String>,
    /// What was found and what to do, one sentence.
    pub message: String,
}

impl Warning {
    /// A warning of `kind` with `message`.
    pub fn new(kind: impl Into<String>, message: impl Into<String>) -> Warning {
        Warning {
            kind: kind.into(),
            trial: None,
            axis: None,
            message: message.into(),
        }
    }

    /// Names the trial.
    pub fn trial(mut self, trial: impl Into<String>) -> Warning {
        self.trial = Some(trial.into());
        self
    }

    /// Names the axis or variable.
    pub fn axis(mut self, axis: impl Into<String>) -> Warning {
        self.axis = Some(axis.into());
        self
    }

    /// The JSON object `{kind, trial, axis, message}` (`trial`, `axis`
    /// `null` where none).
    pub fn to_json(&self) -> Value {
        json!({
            "kind": self.kind,
            "trial": self.trial,
            "axis": self.axis,
            "message": self.message,
        })
    }

    /// One line for the text report: `[kind] trial `t`, axis x: message`.
    pub fn line(&self) -> String {
        let mut s = format!("[{}]", self.kind);
        if let Some(t) = &self.trial {
            s.push_str(&format!(" trial `{t}`"));
        }
        if let Some(a) = &self.axis {
            if self.trial.is_some() {
                s.push(',');
            }
            s.push_str(&format!(" {a}"));
        }
        s.push_str(": ");
        s.push_str(&self.message);
        s
    }
}

/// The JSON list of `warnings`.
pub fn warnings_json(w: &[Warning]) -> Value {
    Value::Array(w.iter().map(Warning::to_json).collect())
}

/// Share of an axis' variance that is spread between trials above which
/// [`phase_warnings`] suggests relative positions.
pub const TRIAL_SPREAD_SHARE: f64 = 0.5;
/// Correlation with the other trials' mean pattern below which a trial
/// moves the other way round ([`phase_warnings`]).
pub const REVERSED_CORRELATION: f64 = -0.5;

/// Warnings from the phase set, for the motion axes `x y z rx ry rz`:
///
/// - [`kinds::TRIAL_SPREAD`]: the pooled variance `mean_φ σ²` splits into
///   the within-trial part and the between-trial part of the trials'
///   levels `Σ_i (n_i/n) (m_i − m)²` (n_i segments of trial i, `m_i` the
///   mean over φ of `μ^i`, `m` that of μ); when the
///   between-trial share exceeds [`TRIAL_SPREAD_SHARE`] and positions are
///   absolute, the standard deviation on that axis measures where the
///   trials were done rather than how consistent the motion is.
/// - [`kinds::REVERSED_TRIAL`]: trial i's mean pattern `μ^i` correlates
///   with the mean pattern of the other trials below
///   [`REVERSED_CORRELATION`] (Pearson, over φ) while both move (range
///   above the pooled mean σ).
pub fn phase_warnings(
    phase: &crate::phase::PhaseSet,
    position: crate::phase::PositionMode,
) -> Vec<Warning> {
    let mut out = Vec::new();
    let nt = phase.trials.len();
    if nt < 2 {
        return out;
    }
    let counts: Vec<f64> = phase.segments.iter().map(|s| s.len() as f64).collect();
    let total: f64 = counts.iter().sum();
    for axis in ["x", "y", "z", "rx", "ry", "rz"] {
        let Some(v) = phase.var(axis) else { continue };
        let n = v.mu.len().max(1) as f64;
        let pooled = v.sigma.iter().map(|s| s * s).sum::<f64>() / n;
        let level = |x: &[f64]| x.iter().sum::<f64>() / n;
        let m = level(&v.mu);
        let between = (0..nt)
            .filter(|&i| counts[i] > 0.0)
            .map(|i| counts[i] / total * (level(&v.trial_mu[i]) - m).powi(2))
            .sum::<f64>();
        if position == crate::phase::PositionMode::Absolute
            && between.sqrt() > 1e-6 // numerically zero (e.g. a constant orientation)
            && between / pooled > TRIAL_SPREAD_SHARE
        {
            let means: Vec<String> = (0..nt)
                .map(|i| {
                    let m = v.trial_mu[i].iter().sum::<f64>() / n;
                    format!("{} {}", phase.trials[i], crate::report::fmt_num(m))
                })
                .collect();
            out.push(
                Warning::new(
                    kinds::TRIAL_SPREAD,
                    format!(
                        "{:.0} % of the variance on {axis} is spread between the trials (trial means: {}), so σ measures where the trials were done, not how consistently; if they were done at different places, set [phase] position = \"relative\"",
                        100.0 * between / pooled,
                        means.join(", ")
                    ),
                )
                .axis(axis),
            );
        }
        let mean_sigma = v.sigma.iter().sum::<f64>() / n;
        let range = |x: &[f64]| {
            x.iter().cloned().fold(f64::NEG_INFINITY, f64::max)
                - x.iter().cloned().fold(f64::INFINITY, f64::min)
        };
        // With two trials, the second is the one "the other way round".
        for i in (if nt == 2 { 1 } else { 0 })..nt {
            if counts[i] == 0.0 {
                continue;
            }
            let others: Vec<f64> = (0..v.mu.len())
                .map(|j| {
                    let (mut s, mut w) = (0.0, 0.0);
                    for k in (0..nt).filter(|&k| k != i && counts[k] > 0.0) {
                        s += counts[k] * v.trial_mu[k][j];
                        w += counts[k];
                    }
                    if w > 0.0 {
                        s / w
                    } else {
                        0.0
                    }
                })
                .collect();
            let mine = &v.trial_mu[i];
            if range(mine) <= mean_sigma || range(&others) <= mean_sigma {
                continue;
            }
            let r = pearson(mine, &others);
            if r < REVERSED_CORRELATION {
                out.push(
                    Warning::new(
                        kinds::REVERSED_TRIAL,
                        format!(
                            "this trial moves the other way round from the rest on {axis}: its mean pattern correlates {r:.2} with the other trials' (below {REVERSED_CORRELATION}); pooled, the patterns cancel. Check the trial's direction or task frame ([task_frame] plugin = \"estimate\" chooses the frame's signs the same way in every trial)"
                        ),
                    )
                    .trial(&phase.trials[i])
                    .axis(axis),
                );
            }
        }
    }
    out
}

/// Pearson correlation of two equally long series (0 when either is
/// constant).
fn pearson(a: &[f64], b: &[f64]) -> f64 {
    let n = a.len().min(b.len()).max(1) as f64;
    let ma = a.iter().sum::<f64>() / n;
    let mb = b.iter().sum::<f64>() / n;
    let (mut sab, mut saa, mut sbb) = (0.0, 0.0, 0.0);
    for (x, y) in a.iter().zip(b) {
        sab += (x - ma) * (y - mb);
        saa += (x - ma) * (x - ma);
        sbb += (y - mb) * (y - mb);
    }
    if saa > 0.0 && sbb > 0.0 {
        sab / (saa * sbb).sqrt()
    } else {
        0.0
    }
}

#[cfg(test)]
mod tests {
    use super::*;
    use crate::phase::{PhaseSet, PositionMode};

    fn phase_of(trials: Vec<(&str, Vec<Vec<f64>>)>) -> PhaseSet {
        use crate::phase::{mean_std, PhaseVariable, Segment};
        let names: Vec<String> = trials.iter().map(|(n, _)| n.to_string()).collect();
        let segments: Vec<Vec<Segment>> = trials
            .iter()
            .map(|(_, s)| s.iter().map(|_| Segment::linear(0.0, 1.0)).collect())
            .collect();
        let n = trials[0].1[0].len();
        let samples: Vec<Vec<f64>> = trials.iter().flat_map(|(_, s)| s.clone()).collect();
        let trial_mu = trials.iter().map(|(_, s)| mean_std(s, n).0).collect();
        let (mu, sigma) = mean_std(&samples, n);
        let mut variables = std::collections::BTreeMap::new();
        variables.insert(
            "x".to_string(),
            PhaseVariable {
                mu,
                sigma,
                trial_mu,
                samples,
            },
        );
        PhaseSet {
            phase: (0..n).map(|j| j as f64 / (n - 1) as f64).collect(),
            trials: names,
            segments,
            mean_duration: 1.0,
            variables,
            trial_activation: vec![None; trials.len()],
        }
    }

    fn wave(amp: f64, off: f64, noise: f64) -> Vec<f64> {
        (0..50)
            .map(|j| off + amp * (j as f64 * 0.128).sin() + noise * ((j * 7 % 5) as f64 - 2.0))
            .collect()
    }

    #[test]
    fn spread_between_trials_is_a_warning_only_for_absolute_positions() {
        let p = phase_of(vec![
            ("a", vec![wave(0.1, 0.0, 0.001), wave(0.1, 0.0, -0.001)]),
            ("b", vec![wave(0.1, 0.5, 0.001), wave(0.1, 0.5, -0.001)]),
        ]);
        let w = phase_warnings(&p, PositionMode::Absolute);
        assert_eq!(w.len(), 1, "{w:?}");
        assert_eq!(w[0].kind, kinds::TRIAL_SPREAD);
        assert_eq!(w[0].axis.as_deref(), Some("x"));
        assert!(
            w[0].message.contains("position = \"relative\""),
            "{}",
            w[0].message
        );
        assert!(phase_warnings(&p, PositionMode::Relative).is_empty());
        // The same trials at one place: no warning.
        let p = phase_of(vec![
            ("a", vec![wave(0.1, 0.0, 0.001), wave(0.1, 0.0, -0.001)]),
            ("b", vec![wave(0.1, 0.0, 0.002), wave(0.1, 0.0, -0.002)]),
        ]);
        assert!(phase_warnings(&p, PositionMode::Absolute).is_empty());
    }

    #[test]
    fn a_trial_the_other_way_round_is_named() {
        let p = phase_of(vec![
            ("a", vec![wave(0.1, 0.0, 0.001), wave(0.1, 0.0, -0.001)]),
            ("b", vec![wave(0.1, 0.0, 0.002), wave(0.1, 0.0, -0.002)]),
            ("c", vec![wave(-0.1, 0.0, 0.001), wave(-0.1, 0.0, -0.001)]),
        ]);
        let w = phase_warnings(&p, PositionMode::Absolute);
        let rev: Vec<&Warning> = w
            .iter()
            .filter(|w| w.kind == kinds::REVERSED_TRIAL)
            .collect();
        assert_eq!(rev.len(), 1, "{w:?}");
        assert_eq!(rev[0].trial.as_deref(), Some("c"));
        assert_eq!(rev[0].axis.as_deref(), Some("x"));
    }

    #[test]
    fn warning_json_and_line() {
        let w = Warning::new(kinds::REVERSED_TRIAL, "moves the other way")
            .trial("high")
            .axis("y");
        assert_eq!(
            w.to_json(),
            json!({"kind": "reversed_trial", "trial": "high", "axis": "y", "message": "moves the other way"})
        );
        assert_eq!(
            w.line(),
            "[reversed_trial] trial `high`, y: moves the other way"
        );
        let w = Warning::new(kinds::TRIAL_SPREAD, "m");
        assert_eq!(w.to_json()["trial"], Value::Null);
        assert_eq!(w.line(), "[trial_spread]: m");
        let back: Warning = serde_json::from_value(serde_json::to_value(&w).unwrap()).unwrap();
        assert_eq!(back, w);
    }
}
