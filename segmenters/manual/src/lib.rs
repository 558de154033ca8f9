//! Segmenter `manual`: the repetitions a person cut by hand, read from the
//! `[segments] bounds` of each trial's manifest (recording-format.md).
#![forbid(unsafe_code)]

use taskframe_core::error::Result;
use taskframe_core::params::PluginParams;
use taskframe_core::plugin::{BuildContext, Segmenter};
use taskframe_core::registry::{ParamDoc, PluginEntry};
use taskframe_core::{Error, RecipeError, Segment, Trial};

/// Parameters of `manual` (none).
#[derive(Debug, Clone, Default, serde::Deserialize)]
#[serde(deny_unknown_fields)]
pub struct ManualParams {}

/// Segments from each trial's manual bounds, mapped linearly in time.
#[derive(Debug, Clone, Default)]
pub struct Manual;

impl Segmenter for Manual {
    fn segment(&self, trials: &[Trial]) -> Result<Vec<Vec<Segment>>> {
        trials
            .iter()
            .map(|t| match &t.bounds {
                Some(b) => Ok(b.iter().map(|[s, e]| Segment::linear(*s, *e)).collect()),
                None => Err(Error::stage(
                    "segmenter",
                    format!(
                        "segmenter `manual` needs `[segments] bounds` in {} (trial `{}`); add them or choose `afo` or `dtw`",
                        t.source.join("trial.toml").display(),
                        t.name
                    ),
                )),
            })
            .collect()
    }
}

fn build(
    params: &PluginParams,
    _: &BuildContext,
) -> std::result::Result<Box<dyn Segmenter>, RecipeError> {
    let _: ManualParams = params.parse()?;
    Ok(Box::new(Manual))
}

taskframe_core::inventory::submit! {
    PluginEntry::<dyn Segmenter> {
        name: "manual",
        summary: "the [segments] bounds of each trial.toml, linear in time",
        params: &[] as &[ParamDoc],
        build,
    }
}
