//! The recording format as a [`TrialFormat`] (`csv`), for `taskframe
//! convert --to csv`: a trial directory of CSV files and `trial.toml`
//! (recording-format.md), read with the default options and written by
//! core's `recording::write_trial`.

use std::path::Path;

use taskframe_core::plugin::{manifest_has_table, TrialFormat};
use taskframe_core::registry::PluginEntry;
use taskframe_core::{recording, Result, Trial};

/// The `csv` trial format.
struct Csv;

impl TrialFormat for Csv {
    /// A directory whose `trial.toml` parses and has no `[bag]` table (a
    /// bag trial's manifest has one).
    fn recognises(&self, dir: &Path) -> bool {
        manifest_has_table(dir, "bag") == Some(false)
    }
    fn read(&self, dir: &Path, name: &str) -> Result<Trial> {
        taskframe_recording::read_trial(dir, name)
    }
    fn write(&self, trial: &Trial, dir: &Path) -> Result<()> {
        recording::write_trial(dir, trial)
    }
}

taskframe_core::inventory::submit! {
    PluginEntry::<dyn TrialFormat> {
        name: "csv",
        summary: "the CSV recording format (recording-format.md): a trial directory with trial.toml and pose, wrench and EMG CSV files",
        params: &[],
        build: |_, _| Ok(Box::new(Csv)),
    }
}
