//! The analysis pipeline: data → segmentation → phase → derivation (with
//! stiffness), built from a recipe with every recipe problem reported at
//! once.

use crate::error::{Error, Result};
use crate::phase::PhaseSet;
use crate::plugin::{DataSource, Derivation, Segmenter};
use crate::recipe::{merge_errors, Recipe};
use crate::strategy::Strategy;
use crate::trial::Trial;

/// The configured analysis stages of a recipe.
pub struct AnalysisStages {
    /// The data source.
    pub data: Box<dyn DataSource>,
    /// The segmenter.
    pub segmenter: Box<dyn Segmenter>,
    /// The derivation.
    pub derivation: Box<dyn Derivation>,
}

impl AnalysisStages {
    /// Builds the three stages, collecting every recipe problem.
    pub fn build(recipe: &Recipe) -> Result<AnalysisStages> {
        let ctx = &recipe.context;
        let data = recipe.data.build::<dyn DataSource>(ctx);
        let segmenter = recipe.segmenter.build::<dyn Segmenter>(ctx);
        let derivation = recipe.derivation.build::<dyn Derivation>(ctx);
        match (data, segmenter, derivation) {
            (Ok(data), Ok(segmenter), Ok(derivation)) => Ok(AnalysisStages {
                data,
                segmenter,
                derivation,
            }),
            (d, s, v) => Err(Error::Recipe(
                merge_errors([d.err(), s.err(), v.err()].into_iter().flatten())
                    .expect("at least one stage failed"),
            )),
        }
    }
}

/// The result of `taskframe analyze`.
#[derive(Debug, Clone)]
pub struct Analysis {
    /// The recipe's name.
    pub recipe_name: String,
    /// The trials as loaded.
    pub trials: Vec<Trial>,
    /// Every variable on the phase grid.
    pub phase: PhaseSet,
    /// The derived strategy.
    pub strategy: Strategy,
}

/// Runs the analysis of a recipe.
pub fn analyze(recipe: &Recipe) -> Result<Analysis> {
    let stages = AnalysisStages::build(recipe)?;
    let trials = stages.data.load()?;
    analyze_trials(recipe, &stages, trials)
}

/// Runs segmentation, phase normalisation and derivation on loaded trials.
pub fn analyze_trials(
    recipe: &Recipe,
    stages: &AnalysisStages,
    trials: Vec<Trial>,
) -> Result<Analysis> {
    if trials.is_empty() {
        return Err(Error::stage("data", "the data source returned no trials"));
    }
    let segments = stages.segmenter.segment(&trials)?;
    let phase = PhaseSet::build(&trials, &segments, &recipe.phase, &recipe.emg)?;
    let strategy = stages.derivation.derive(&phase, &recipe.stiffness)?;
    Ok(Analysis {
        recipe_name: recipe.name.clone(),
        trials,
        phase,
        strategy,
    })
}
