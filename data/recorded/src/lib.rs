//! taskframe data source `recorded`: trial directories in the recording
//! format (recording-format.md, with the extensions of
//! docs/recording-format.md).
//!
//! A recipe names the trial directories, relative to its folder:
//!
//! ```toml
//! [data]
//! plugin = "recorded"
//! trials = ["trial_low", "trial_high"]
//! # optional: override every manifest's [bias]
//! bias = { window = [0.0, 0.5] }
//! ```
//!
//! Each trial is read with [`read_trial_with`]; all trials are read in
//! parallel, each file of a trial on its own thread and large files in
//! chunks ([`csv::Csv::parse`]). Every bad input is an
//! [`taskframe_core::Error::Data`] naming the file and the line or key.
//!
//! This crate is the thin plugin: the recipe keys, their checks and the
//! registration. The reader is the `taskframe-recording` library (which
//! `rosbag2` and `simulated` use too); its items are re-exported here, so
//! library use (tests, tools) can keep calling [`read_trial`],
//! [`read_trials`], [`read_stream`] from this crate.
#![forbid(unsafe_code)]

use std::path::PathBuf;

use serde::Deserialize;
use taskframe_core::error::Result;
use taskframe_core::params::PluginParams;
use taskframe_core::plugin::{BuildContext, DataSource};
use taskframe_core::registry::{ParamDoc, PluginEntry};
use taskframe_core::{RecipeError, Trial};

// The reader itself is the `taskframe-recording` library; re-exported so
// that `taskframe_data_recorded::read_trial` etc. keep working.
pub use taskframe_recording::{
    assemble_streams, assemble_streams_record, csv, frames, manifest, read_stream, read_trial,
    read_trial_record, read_trial_with, read_trials, read_trials_record, Bias, BiasSpec,
    ReadOptions, SourceStreams,
};
use taskframe_recording::{check_bias_offsets, check_bias_window};

mod format;

/// Plugins this crate registers, as `(stage table, name)`; the
/// registration test in `taskframe-plugins` checks each is registered.
pub const PLUGINS: &[(&str, &str)] = &[("data", "recorded"), ("format", "csv")];

/// Parameters of `recorded` (`[data]` table).
#[derive(Debug, Clone, Default, Deserialize)]
#[serde(deny_unknown_fields, default)]
pub struct RecordedParams {
    /// Trial directories, relative to the recipe's folder; the last
    /// component of each is the trial's name in reports ([`trial_name`]).
    #[serde(deserialize_with = "trial_list")]
    pub trials: Vec<String>,
    /// Overrides the `[bias]` of every trial's manifest.
    pub bias: Option<BiasParams>,
}

/// Recipe-level F/T bias (`[data] bias = { … }`): exactly one key.
#[derive(Debug, Clone, Default, Deserialize)]
#[serde(deny_unknown_fields)]
pub struct BiasParams {
    /// Rest window `[t0, t1]` (s): the bias is the mean force over it.
    pub window: Option<Vec<f64>>,
    /// Explicit offsets `[fx, fy, fz]` or `[fx, fy, fz, tx, ty, tz]`.
    pub offsets: Option<Vec<f64>>,
}

/// The configured data source: trial directories and read options.
#[derive(Debug, Clone)]
pub struct Recorded {
    /// `(name, resolved directory)`, in recipe order.
    pub trials: Vec<(String, PathBuf)>,
    /// Read options (bias override, threads).
    pub options: ReadOptions,
}

impl DataSource for Recorded {
    fn load(&self) -> Result<Vec<Trial>> {
        read_trials(&self.trials, &self.options)
    }

    fn load_with_record(&self) -> Result<(Vec<Trial>, Vec<taskframe_core::frame::Preprocessing>)> {
        Ok(read_trials_record(&self.trials, &self.options)?
            .into_iter()
            .unzip())
    }
}

/// `trials`: a list of strings; a single string is an error that names
/// the key and the value and shows the list form.
fn trial_list<'de, D: serde::Deserializer<'de>>(
    d: D,
) -> std::result::Result<Vec<String>, D::Error> {
    #[derive(Deserialize)]
    #[serde(untagged)]
    enum OneOrMany {
        One(String),
        Many(Vec<String>),
    }
    match OneOrMany::deserialize(d) {
        Ok(OneOrMany::Many(v)) => Ok(v),
        Ok(OneOrMany::One(v)) => Err(serde::de::Error::custom(format!(
            "`trials = {v:?}` is a string; expected a list of trial directories: `trials = [{v:?}]`"
        ))),
        Err(_) => Err(serde::de::Error::custom(
            "`trials`: expected a list of trial directories, e.g. `trials = [\"trial1\", \"trial2\"]`",
        )),
    }
}

/// A trial's name: the last component of its directory as listed
/// (`data/wiping/low` → `low`, `./high` → `high`); the entry itself where
/// it has no such component (`..`).
pub fn trial_name(entry: &str) -> String {
    let p = std::path::Path::new(entry);
    match p.components().next_back() {
        Some(std::path::Component::Normal(s)) => s.to_string_lossy().into_owned(),
        _ => entry.to_string(),
    }
}

fn build(
    params: &PluginParams,
    ctx: &BuildContext,
) -> std::result::Result<Box<dyn DataSource>, RecipeError> {
    let p: RecordedParams = params.parse()?;
    if p.trials.is_empty() {
        return Err(params.error(
            "trials",
            "`recorded` needs `trials = [\"dir1\", …]`: at least one trial directory, relative to the recipe",
        ));
    }
    for (i, t) in p.trials.iter().enumerate() {
        if p.trials[..i].contains(t) {
            return Err(params.error(
                "trials",
                format!("trial `{t}` is listed twice; each trial name must be unique"),
            ));
        }
        let name = trial_name(t);
        if let Some(other) = p.trials[..i].iter().find(|o| trial_name(o) == name) {
            return Err(params.error(
                "trials",
                format!(
                    "trials `{other}` and `{t}` both have the name `{name}` (a trial's name is its directory's last component); rename one of the directories"
                ),
            ));
        }
    }
    let bias = match &p.bias {
        None => None,
        Some(b) => {
            let at = || params.error("bias", "").problems.remove(0).location;
            let bias = match (&b.window, &b.offsets) {
                (Some(w), None) => check_bias_window(w),
                (None, Some(o)) => check_bias_offsets(o),
                (Some(_), Some(_)) => Err("give either `window` or `offsets`, not both".into()),
                (None, None) => Err(
                    "expected `bias = { window = [t0, t1] }` or `bias = { offsets = [fx, fy, fz] }`"
                        .into(),
                ),
            }
            .map_err(|msg| params.error("bias", msg))?;
            Some(BiasSpec { bias, at: at() })
        }
    };
    Ok(Box::new(Recorded {
        trials: p
            .trials
            .iter()
            .map(|t| (trial_name(t), ctx.resolve(t)))
            .collect(),
        options: ReadOptions { bias, threads: 0 },
    }))
}

taskframe_core::inventory::submit! {
    PluginEntry::<dyn DataSource> {
        name: "recorded",
        summary: "trial directories in the recording format (split or merged CSV, trial.toml)",
        params: &[
            ParamDoc {
                name: "trials",
                ty: "[string]",
                default: "required",
                doc: "trial directories relative to the recipe; a trial's name in reports (segments, schedule) is its directory's last component",
            },
            ParamDoc {
                name: "bias",
                ty: "{ window = [float; 2] } | { offsets = [float; 3 or 6] }",
                default: "none (each manifest's [bias])",
                doc: "F/T bias for every trial, overriding the manifests: mean force over a rest window [t0, t1] (s), or explicit offsets fx fy fz [tx ty tz]",
            },
        ],
        build,
    }
}
