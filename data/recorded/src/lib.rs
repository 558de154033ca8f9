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
//! Library use (tests, the simulated demonstrator's round trip):
//! [`read_trial`], [`read_trials`], [`read_stream`].
#![forbid(unsafe_code)]

use std::path::PathBuf;

use serde::Deserialize;
use taskframe_core::error::Result;
use taskframe_core::params::PluginParams;
use taskframe_core::plugin::{BuildContext, DataSource};
use taskframe_core::registry::{ParamDoc, PluginEntry};
use taskframe_core::{RecipeError, Trial};

pub mod csv;
pub mod frames;
pub mod manifest;
mod read;

pub use read::{
    assemble_streams, assemble_streams_record, read_stream, read_trial, read_trial_record,
    read_trial_with, read_trials, read_trials_record, Bias, BiasSpec, ReadOptions, SourceStreams,
};

/// Plugins this crate registers, as `(stage table, name)`; the
/// registration test in `taskframe-plugins` checks each is registered.
pub const PLUGINS: &[(&str, &str)] = &[("data", "recorded")];

/// Parameters of `recorded` (`[data]` table).
#[derive(Debug, Clone, Default, Deserialize)]
#[serde(deny_unknown_fields, default)]
pub struct RecordedParams {
    /// Trial directories, relative to the recipe's folder; each entry as
    /// written is the trial's name in reports.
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
    /// `(name as in the recipe, resolved directory)`, in recipe order.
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
    }
    let bias = match &p.bias {
        None => None,
        Some(b) => {
            let at = || params.error("bias", "").problems.remove(0).location;
            let bias = match (&b.window, &b.offsets) {
                (Some(w), None) => read::check_bias_window(w),
                (None, Some(o)) => read::check_bias_offsets(o),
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
            .map(|t| (t.clone(), ctx.resolve(t)))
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
                doc: "trial directories relative to the recipe; each entry is the trial's name in reports",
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
