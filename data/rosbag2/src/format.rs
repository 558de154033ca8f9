//! ROS 2 bags as a [`TrialFormat`] (`bag`), for `taskframe convert --to
//! bag`: a trial directory whose `trial.toml` has a `[bag]` table
//! (docs/rosbag2.md), read by [`crate::read_bag_trial`] and written by
//! [`crate::write::write_bag_files`].

use std::path::Path;

use taskframe_core::plugin::{manifest_has_table, TrialFormat};
use taskframe_core::registry::PluginEntry;
use taskframe_core::{Result, Trial};

/// The `bag` trial format.
struct Bag;

impl TrialFormat for Bag {
    /// A directory whose `trial.toml` has a `[bag]` table.
    fn recognises(&self, dir: &Path) -> bool {
        manifest_has_table(dir, "bag") == Some(true)
    }
    fn read(&self, dir: &Path, name: &str) -> Result<Trial> {
        crate::read_bag_trial(dir, name, &taskframe_recording::ReadOptions::default())
    }
    fn write(&self, trial: &Trial, dir: &Path) -> Result<()> {
        crate::write::write_bag_files(dir, trial, 0)
    }
}

taskframe_core::inventory::submit! {
    PluginEntry::<dyn TrialFormat> {
        name: "bag",
        summary: "ROS 2 bags (docs/rosbag2.md): a trial directory whose trial.toml has a [bag] table naming the topics; written as one MCAP bag (metadata.yaml + .mcap)",
        params: &[],
        build: |_, _| Ok(Box::new(Bag)),
    }
}
