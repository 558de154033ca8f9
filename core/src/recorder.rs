//! `taskframe record`: demonstrations recorded from a robot by the recorder
//! its `[robot]` plugin registers (the FRI client registers `kuka-fri`).
//! The binary looks the recorder up by `[robot] plugin` and names no robot
//! crate; a robot crate adds `taskframe record` for its arm by submitting a
//! `PluginEntry::<dyn Recorder>` under its robot plugin's name.

use std::path::Path;
use std::sync::atomic::{AtomicBool, AtomicU32};
use std::sync::Arc;

use crate::error::Result;
use crate::registry::{listing, StageListing};

/// The registry table of [`Recorder`]s: not a recipe table; a recorder is
/// chosen by `[robot] plugin`.
pub const RECORDER_TABLE: &str = "recorder";

/// How `taskframe record` was asked to record.
#[derive(Debug, Clone)]
pub struct RecordOptions<'a> {
    /// Demonstrations to record (`--trials`; overrides the recipe's).
    pub trials: Option<usize>,
    /// No progress line.
    pub quiet: bool,
    /// Set from outside (Ctrl-C) to end the session.
    pub stop: &'a AtomicBool,
    /// Key presses (Enter) so far, counted by the caller off the cycle
    /// thread (for a recorder that splits demonstrations by key).
    pub keys: Arc<AtomicU32>,
}

/// What a recording session gave.
#[derive(Debug, Clone, PartialEq, Eq)]
pub struct Recording {
    /// The summary for the terminal (trials written, session statistics,
    /// the next command).
    pub text: String,
    /// The connection was lost: why, and what was kept (the command fails
    /// with this after printing `text`; the completed trials stay).
    pub lost: Option<String>,
}

/// Records demonstrations from a robot into a directory of trials and a
/// recipe that analyses them (docs/kinesthetic.md).
pub trait Recorder: Send + Sync {
    /// Records from the robot of the recipe at `recipe_path` into `out`
    /// (new or empty), writing nothing half-done.
    fn record(&self, recipe_path: &Path, out: &Path, opts: &RecordOptions<'_>)
        -> Result<Recording>;
}

crate::declare_stage!(dyn Recorder, "recorder", None);

/// Listings of the stage declared in this module.
pub fn listings() -> Vec<StageListing> {
    vec![listing::<dyn Recorder>()]
}
