//! The force-reference schedule of the force-offset axes (`[[run.schedule]]`):
//! resolved once before the run into time-ordered steps, read each cycle
//! by [`offset_at`].

use taskframe_core::strategy::{Reference, Strategy};
use taskframe_core::{Axis, Error, Result};

use crate::{ExecError, RunParams};

/// Resolves the schedule into `(at_s, axis, value)` steps, sorted by time,
/// each with where its value came from (`mean offset`, `trial <name>` or
/// `number in the recipe`).
pub(crate) fn resolve(
    strategy: &Strategy,
    trials: &[String],
    params: &RunParams,
) -> Result<Vec<(f64, Axis, f64, String)>> {
    let offsets: Vec<(Axis, f64, &Vec<f64>)> = strategy
        .axes
        .iter()
        .filter_map(|(a, d)| match &d.reference {
            Reference::Offset { offset, per_trial } => Some((*a, *offset, per_trial)),
            _ => None,
        })
        .collect();
    let mut out: Vec<(f64, Axis, f64, String)> = offsets
        .iter()
        .map(|(a, o, _)| (0.0, *a, *o, "mean offset".to_string()))
        .collect();
    let default_axis = strategy
        .stiffness
        .variable
        .filter(|v| offsets.iter().any(|(a, _, _)| a == v))
        .or_else(|| offsets.first().map(|(a, _, _)| *a));
    for (i, e) in params.schedule.iter().enumerate() {
        let axis = match &e.axis {
            Some(n) => Axis::from_name(n).expect("checked"),
            None => default_axis
                .ok_or_else(|| Error::from(ExecError::ScheduleNoOffsetAxis { entry: i + 1 }))?,
        };
        let Some((_, _, per_trial)) = offsets.iter().find(|(a, _, _)| *a == axis) else {
            return Err(ExecError::ScheduleAxisNotOffset {
                entry: i + 1,
                axis: axis.to_string(),
            }
            .into());
        };
        let value = match (&e.trial, e.force) {
            (Some(t), _) => {
                // A trial is named by its directory's last component; the
                // path form of the recipe's `trials` list (`data/low`) is
                // accepted too, as it was before trials had short names.
                let short = std::path::Path::new(t)
                    .file_name()
                    .and_then(|s| s.to_str())
                    .unwrap_or(t);
                let k = trials
                    .iter()
                    .position(|n| n == t)
                    .or_else(|| trials.iter().position(|n| n == short))
                    .ok_or_else(|| {
                        Error::from(ExecError::ScheduleUnknownTrial {
                            entry: i + 1,
                            trial: t.clone(),
                            trials: trials.join(", "),
                        })
                    })?;
                (per_trial[k], format!("trial {t}"))
            }
            (None, Some(f)) => (f, "number in the recipe".to_string()),
            (None, None) => unreachable!("checked"),
        };
        out.push((e.at_s, axis, value.0, value.1));
    }
    out.sort_by(|a, b| a.0.total_cmp(&b.0));
    Ok(out)
}

/// The force reference of the offset axis `axis` at execution time `te`:
/// the last step at or before `te` (0 before the first), allocation-free.
pub(crate) fn offset_at(schedule: &[(f64, Axis, f64)], axis: Axis, te: f64) -> f64 {
    let mut v = 0.0;
    for (at, a, val) in schedule {
        if *a == axis && *at <= te + 1e-12 {
            v = *val;
        }
    }
    v
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn the_last_step_at_or_before_the_time_counts() {
        let s = [
            (0.0, Axis::Z, -10.0),
            (0.0, Axis::X, 3.0),
            (2.0, Axis::Z, -20.0),
            (5.0, Axis::Z, -5.0),
        ];
        assert_eq!(offset_at(&s, Axis::Z, 0.0), -10.0);
        assert_eq!(offset_at(&s, Axis::Z, 1.999), -10.0);
        assert_eq!(offset_at(&s, Axis::Z, 2.0), -20.0);
        assert_eq!(
            offset_at(&s, Axis::Z, 2.0 - 1e-13),
            -20.0,
            "1e-12 tolerance"
        );
        assert_eq!(offset_at(&s, Axis::Z, 7.0), -5.0);
        assert_eq!(offset_at(&s, Axis::X, 7.0), 3.0);
        assert_eq!(offset_at(&s, Axis::Y, 7.0), 0.0, "no step: 0");
    }
}
