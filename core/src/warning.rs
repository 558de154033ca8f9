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

#[cfg(test)]
mod tests {
    use super::*;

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
