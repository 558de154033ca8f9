//! The execution stage's own errors: what stopped a run that its recipe
//! allowed to start. Each becomes core's `Error::Stage { stage: "run" }`
//! with this error as its `source` (`Error::caused`), so the text printed
//! is `run: <this error>` and a caller can downcast to [`ExecError`].

use taskframe_core::Error;

/// Why `taskframe run` stopped (or refused to start) execution.
#[derive(Debug, Clone, PartialEq, thiserror::Error)]
#[non_exhaustive]
pub enum ExecError {
    /// The approach along the force axes met no contact in time.
    #[error("no contact on force axis {axes} within {timeout_s} s of approach at {speed} m/s; check that the environment is in reach of the start pose ([robot] start_xyz, [environment])")]
    NoContact {
        /// The force-controlled axes, comma-separated (`z`, `x, z`).
        axes: String,
        /// `[run] contact_timeout_s`.
        timeout_s: f64,
        /// `[run] approach_speed`, m/s.
        speed: f64,
    },
    /// The controller has no form for the robot's joint count.
    #[error("robot `{robot}` has {joints} joints, and the [controller] has no {joints}-joint form (Controller::resized)")]
    NoJointForm {
        /// The robot backend's name.
        robot: String,
        /// Its joint count.
        joints: usize,
    },
    /// The controller's resized form has another joint count than the robot.
    #[error(
        "the [controller]'s {joints}-joint form (Controller::resized) is for another joint count"
    )]
    JointFormMismatch {
        /// The robot's joint count.
        joints: usize,
    },
    /// The controller needs the Cartesian inertia Λ and the robot's model
    /// cannot give it at the start pose.
    #[error("robot `{robot}` {why}; the controller needs Λ (double-diagonalisation damping, Λ ẍ_d feed-forward, null-space projector) and will not run with a substitute")]
    NoCartesianInertia {
        /// The robot backend's name.
        robot: String,
        /// What the model lacks (e.g. `gives no Cartesian inertia`).
        why: String,
    },
    /// The robot's clock did not advance over the cycle budget.
    #[error("the robot's clock did not advance: {cycles} cycles for {t:.3} s of robot time")]
    ClockStalled {
        /// Cycles run.
        cycles: usize,
        /// Robot time reached, s.
        t: f64,
    },
    /// A `[run] schedule` entry without `axis`, and no force-offset axis.
    #[error("[run] schedule entry {entry}: the strategy has no force-offset axis to schedule")]
    ScheduleNoOffsetAxis {
        /// The entry's number, from 1.
        entry: usize,
    },
    /// A `[run] schedule` entry on an axis that is not force-offset controlled.
    #[error("[run] schedule entry {entry}: axis {axis} is not force-offset controlled")]
    ScheduleAxisNotOffset {
        /// The entry's number, from 1.
        entry: usize,
        /// The axis named.
        axis: String,
    },
    /// A `[run] schedule` entry naming a trial the analysis does not have.
    #[error("[run] schedule entry {entry}: unknown trial `{trial}`; trials: {trials}")]
    ScheduleUnknownTrial {
        /// The entry's number, from 1.
        entry: usize,
        /// The trial named.
        trial: String,
        /// The analysis's trials, comma-separated.
        trials: String,
    },
    /// Sections within the period, and a controller that cannot switch axes.
    #[error("the strategy has sections within the period ([derivation] sections = true), but the [controller] cannot switch single axes during execution")]
    SectionsNeedAxisSwitching,
    /// Sections within the period, and no positive period to place them in.
    #[error("sections: the period's mean duration is {period} s; expected > 0")]
    SectionsPeriod {
        /// The period's mean duration times `[run] time_scale`, s.
        period: f64,
    },
}

impl From<ExecError> for Error {
    /// `run: <error>`, with the [`ExecError`] kept as the source.
    fn from(e: ExecError) -> Self {
        Error::caused("run", e)
    }
}

#[cfg(test)]
mod tests {
    use super::*;
    use std::error::Error as _;

    #[test]
    fn converts_to_a_run_stage_error_that_keeps_its_source() {
        let e: Error = ExecError::ClockStalled { cycles: 12, t: 0.5 }.into();
        assert_eq!(
            e.to_string(),
            "run: the robot's clock did not advance: 12 cycles for 0.500 s of robot time"
        );
        let src = e.source().expect("source kept");
        assert_eq!(
            src.downcast_ref::<ExecError>(),
            Some(&ExecError::ClockStalled { cycles: 12, t: 0.5 })
        );
        // The CLI prints one line: the source's text is already on it.
        assert_eq!(taskframe_core::error::chain_lines(&e).len(), 1);
    }

    #[test]
    fn schedule_errors_name_the_entry_and_what_was_expected() {
        let e: Error = ExecError::ScheduleUnknownTrial {
            entry: 2,
            trial: "hi".into(),
            trials: "low, high".into(),
        }
        .into();
        assert_eq!(
            e.to_string(),
            "run: [run] schedule entry 2: unknown trial `hi`; trials: low, high"
        );
    }
}
