//! taskframe data source `rosbag2`: demonstrations recorded with
//! `ros2 bag record` (MCAP storage, the default since ROS 2 Iron), read
//! without a ROS installation (docs/rosbag2.md).
//!
//! A recipe names trial directories, as for `recorded`; each holds a
//! `trial.toml` manifest of the recording format plus a `[bag]` table:
//!
//! ```toml
//! [bag]
//! path = "bag"                 # rosbag2 directory (metadata.yaml + .mcap) or an .mcap file
//! pose = "/tool/pose"          # geometry_msgs/msg/PoseStamped (or tf = ["world", "tool"], or joints = "/joint_states")
//! wrench = "/ft/wrench"        # geometry_msgs/msg/WrenchStamped
//! emg = "/emg"                 # std_msgs/msg/Float64MultiArray or Float32MultiArray
//! emg_channels = ["PM", "LD"]
//! stamp = "header"             # or "log"
//! ```
//!
//! A file with a summary section is decoded chunk by chunk on every core
//! straight into the trial's columns (`par`, sized by its Message Index
//! lengths); anything unusual, and every error, goes to the one-pass
//! reader, whose errors name the message. The container is read with the
//! `mcap` crate ([`bag`]); the CDR payloads
//! are decoded here ([`cdr`]); time is seconds from the bag's starting
//! time. The streams then go through the manifest's steps of
//! `taskframe-recording` ([`taskframe_recording::assemble_streams`]),
//! so a bag whose every message decodes gives the same trial, number for
//! number, as the CSV recording it was made from. [`write`] writes bags
//! (for `taskframe convert`).
#![forbid(unsafe_code)]

use std::path::PathBuf;

use serde::Deserialize;
use taskframe_core::error::Result;
use taskframe_core::params::PluginParams;
use taskframe_core::plugin::{BuildContext, DataSource};
use taskframe_core::registry::{ParamDoc, PluginEntry};
use taskframe_core::{RecipeError, Trial};
use taskframe_recording::ReadOptions;

pub mod bag;
pub mod cdr;
mod format;
mod par;
pub mod read;
pub mod write;

pub use read::{read_bag_trial, read_manifest, StampSource};

/// Plugins this crate registers, as `(stage table, name)`.
pub const PLUGINS: &[(&str, &str)] = &[("data", "rosbag2"), ("format", "bag")];

/// Parameters of `rosbag2` (`[data]` table).
#[derive(Debug, Clone, Default, Deserialize)]
#[serde(deny_unknown_fields, default)]
pub struct Rosbag2Params {
    /// Trial directories (each with a `trial.toml` holding `[bag]`),
    /// relative to the recipe's folder; each entry is the trial's name.
    pub trials: Vec<String>,
}

/// The configured data source.
#[derive(Debug, Clone)]
pub struct Rosbag2 {
    /// `(name, directory)` in recipe order.
    pub trials: Vec<(String, PathBuf)>,
}

/// Reads several bag trials `(name, dir)` in parallel; the first error in
/// list order is returned.
pub fn read_bag_trials(list: &[(String, PathBuf)]) -> Result<Vec<Trial>> {
    let opts = ReadOptions::default();
    if list.len() == 1 {
        return Ok(vec![read_bag_trial(&list[0].1, &list[0].0, &opts)?]);
    }
    std::thread::scope(|s| {
        let handles: Vec<_> = list
            .iter()
            .map(|(name, dir)| {
                let opts = &opts;
                s.spawn(move || read_bag_trial(dir, name, opts))
            })
            .collect();
        handles
            .into_iter()
            .map(|h| h.join().expect("bag reader panicked"))
            .collect()
    })
}

impl DataSource for Rosbag2 {
    fn load(&self) -> Result<Vec<Trial>> {
        read_bag_trials(&self.trials)
    }
}

fn build(
    params: &PluginParams,
    ctx: &BuildContext,
) -> std::result::Result<Box<dyn DataSource>, RecipeError> {
    let p: Rosbag2Params = params.parse()?;
    if p.trials.is_empty() {
        return Err(params.error(
            "trials",
            "`rosbag2` needs `trials = [\"dir1\", …]`: trial directories (trial.toml with [bag]), relative to the recipe",
        ));
    }
    for (i, t) in p.trials.iter().enumerate() {
        if p.trials[..i].contains(t) {
            return Err(params.error(
                "trials",
                format!("trial `{t}` is listed twice; each trial name must be unique"),
            ));
        }
    }
    Ok(Box::new(Rosbag2 {
        trials: p
            .trials
            .iter()
            .map(|t| (t.clone(), ctx.resolve(t)))
            .collect(),
    }))
}

taskframe_core::inventory::submit! {
    PluginEntry::<dyn DataSource> {
        name: "rosbag2",
        summary: "ROS 2 bags (rosbag2 directory or .mcap; PoseStamped/TF/JointState, WrenchStamped, Float64/32MultiArray EMG) with a trial.toml [bag] table",
        params: &[
            ParamDoc {
                name: "trials",
                ty: "[string]",
                default: "required",
                doc: "trial directories relative to the recipe, each with a trial.toml holding [bag] (docs/rosbag2.md); each entry is the trial's name in reports",
            },
        ],
        build,
    }
}
