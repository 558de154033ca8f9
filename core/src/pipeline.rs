//! The analysis pipeline: data → segmentation → phase → derivation (with
//! stiffness), built from a recipe with every recipe problem reported at
//! once.

use crate::error::{Error, Location, RecipeError, Result};
use crate::frame::{Preprocessing, TaskFrameInfo};
use crate::phase::PhaseSet;
use crate::plugin::{DataSource, Derivation, Segmenter, TaskFrame};
use crate::recipe::{merge_errors, Recipe};
use crate::segmentation::SegmentationReport;
use crate::strategy::Strategy;
use crate::trial::{EmgKind, Trial};
use crate::warning::Warning;

/// The configured analysis stages of a recipe.
pub struct AnalysisStages {
    /// The data source.
    pub data: Box<dyn DataSource>,
    /// The task-frame stage, where `[task_frame]` is written (absent: the
    /// data source's frame is the task frame).
    pub task_frame: Option<Box<dyn TaskFrame>>,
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
        let task_frame = recipe
            .task_frame
            .as_ref()
            .map(|t| t.build::<dyn TaskFrame>(ctx))
            .transpose();
        match (data, task_frame, segmenter, derivation) {
            (Ok(data), Ok(task_frame), Ok(segmenter), Ok(derivation)) => Ok(AnalysisStages {
                data,
                task_frame,
                segmenter,
                derivation,
            }),
            (d, f, s, v) => Err(Error::Recipe(
                merge_errors([d.err(), f.err(), s.err(), v.err()].into_iter().flatten())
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
    /// Per trial, its task frame (empty without a `[task_frame]` stage).
    pub task_frames: Vec<TaskFrameInfo>,
    /// Per trial, what was done to its data before the analysis.
    pub preprocessing: Vec<Preprocessing>,
    /// Warnings of the data, task-frame and phase stages (the derivation's
    /// are in `strategy.warnings`; [`Analysis::all_warnings`] lists both).
    pub warnings: Vec<Warning>,
    /// How the trials were segmented (JSON `segmentation`).
    pub segmentation: SegmentationReport,
}

impl Analysis {
    /// Every warning: the pipeline's, then the derivation's.
    pub fn all_warnings(&self) -> Vec<Warning> {
        let mut w = self.warnings.clone();
        w.extend(self.strategy.warnings.iter().cloned());
        w
    }
}

/// Runs the analysis of a recipe.
pub fn analyze(recipe: &Recipe) -> Result<Analysis> {
    let stages = AnalysisStages::build(recipe)?;
    let (trials, preprocessing) = stages.data.load_with_record()?;
    analyze_loaded(recipe, &stages, trials, preprocessing)
}

/// Runs segmentation, phase normalisation and derivation on loaded trials
/// (recorded as taken as they came: [`Preprocessing::untouched`]).
pub fn analyze_trials(
    recipe: &Recipe,
    stages: &AnalysisStages,
    trials: Vec<Trial>,
) -> Result<Analysis> {
    let preprocessing = trials.iter().map(Preprocessing::untouched).collect();
    analyze_loaded(recipe, stages, trials, preprocessing)
}

/// The `[emg]` filters against each raw EMG stream's Nyquist frequency: a
/// cut-off at or above it is a recipe error naming the key and the rate
/// (a cut-off of 0 disables the filter and is never checked).
pub fn check_emg_filters(recipe: &Recipe, trials: &[Trial]) -> Result<()> {
    let mut problems = Vec::new();
    // Each trial's EMG rate, computed once for both keys.
    let mut rates: Vec<Option<f64>> = vec![None; trials.len()];
    for (key, fc) in [
        ("highpass_hz", recipe.emg.highpass_hz),
        ("lowpass_hz", recipe.emg.lowpass_hz),
    ] {
        if fc <= 0.0 {
            continue;
        }
        for (t, rate) in trials.iter().zip(rates.iter_mut()) {
            let Some(e) = t.emg.as_ref().filter(|e| e.kind == EmgKind::Raw) else {
                continue;
            };
            let fs = *rate.get_or_insert_with(|| crate::signal::median_rate(&e.stream.t));
            if fc >= fs / 2.0 {
                let mut loc = Location::file(&recipe.source.path).key(format!("emg.{key}"));
                if let Some(l) =
                    crate::params::find_key_line(&recipe.source.text, &["emg".to_string()], key)
                {
                    loc = loc.line(l);
                }
                problems.push(crate::error::RecipeProblem::new(loc, format!(
                        "[emg] {key} = {fc} Hz is at or above the Nyquist frequency {} Hz of trial `{}`'s EMG (sampled at {} Hz); set it below {} Hz, or {key} = 0 to disable the filter",
                        crate::report::fmt_num(fs / 2.0),
                        t.name,
                        crate::report::fmt_num(fs),
                        crate::report::fmt_num(fs / 2.0),
                    )));
                break;
            }
        }
    }
    if problems.is_empty() {
        Ok(())
    } else {
        Err(Error::Recipe(RecipeError { problems }))
    }
}

/// Variables (motion and force columns, EMG channels) present in some
/// trials but not in others: the analysis uses only those all trials have,
/// so each one left out is a warning naming the trial that lacks it.
pub fn missing_variable_warnings(trials: &[Trial]) -> Vec<Warning> {
    use crate::warning::kinds::MISSING_VARIABLE;
    let names = |t: &Trial| -> Vec<(String, &'static str)> {
        let mut v: Vec<(String, &'static str)> = Vec::new();
        v.extend(t.motion.names.iter().map(|n| (n.clone(), "motion column")));
        v.extend(t.force.names.iter().map(|n| (n.clone(), "force column")));
        if let Some(e) = &t.emg {
            v.extend(
                e.stream
                    .names
                    .iter()
                    .map(|n| (format!("emg.{n}"), "EMG channel")),
            );
        }
        v
    };
    let mut all: Vec<(String, &'static str)> = Vec::new();
    for t in trials {
        for n in names(t) {
            if !all.contains(&n) {
                all.push(n);
            }
        }
    }
    let mut out = Vec::new();
    let any_emg = trials.iter().any(|t| t.emg.is_some());
    for t in trials {
        let have = names(t);
        if any_emg && t.emg.is_none() {
            out.push(
                Warning::new(
                    MISSING_VARIABLE,
                    "this trial has no EMG while others have; the stiffness cannot be derived from muscle activity across all trials",
                )
                .trial(&t.name)
                .axis("emg"),
            );
            continue;
        }
        for (n, what) in &all {
            if what == &"EMG channel" && t.emg.is_none() {
                continue;
            }
            if !have.iter().any(|(h, _)| h == n) {
                let effect = if what == &"EMG channel" {
                    "so it is left out of every trial's activation, which changes A^i of all trials"
                } else {
                    "so it is left out of the analysis of every trial"
                };
                out.push(
                    Warning::new(
                        MISSING_VARIABLE,
                        format!(
                            "{what} `{}` is missing from this trial, {effect}",
                            n.strip_prefix("emg.").unwrap_or(n)
                        ),
                    )
                    .trial(&t.name)
                    .axis(n.clone()),
                );
            }
        }
    }
    out
}

/// What the analysis may do with the trials' raw EMG once the phase set
/// has its activations ([`analyze_loaded_with`]).
#[derive(Debug, Clone, Copy, PartialEq, Eq, Default)]
pub enum RawEmg {
    /// Keep it: [`Analysis::trials`] hold the EMG as loaded.
    #[default]
    Keep,
    /// Turn it into its activation in place ([`PhaseSet::build_in_place`]):
    /// the same results bit for bit without a second copy of the EMG;
    /// [`Analysis::trials`] then hold each trial's activation as an
    /// envelope with MVC 1. For callers that read no raw EMG after the
    /// analysis (`taskframe analyze`: its JSON, table, figures and sweep
    /// read the phase set, the segmentation and the motion and force
    /// streams).
    ReplaceByActivation,
}

/// Runs the task-frame stage (where configured), segmentation, phase
/// normalisation and derivation on loaded trials with their preprocessing
/// record.
pub fn analyze_loaded(
    recipe: &Recipe,
    stages: &AnalysisStages,
    trials: Vec<Trial>,
    preprocessing: Vec<Preprocessing>,
) -> Result<Analysis> {
    analyze_loaded_with(recipe, stages, trials, preprocessing, RawEmg::Keep)
}

/// [`analyze_loaded`], with what happens to the raw EMG chosen by
/// `raw_emg`; the analysis is the same either way.
pub fn analyze_loaded_with(
    recipe: &Recipe,
    stages: &AnalysisStages,
    mut trials: Vec<Trial>,
    mut preprocessing: Vec<Preprocessing>,
    raw_emg: RawEmg,
) -> Result<Analysis> {
    if trials.is_empty() {
        return Err(Error::stage("data", "the data source returned no trials"));
    }
    check_emg_filters(recipe, &trials)?;
    let mut warnings = missing_variable_warnings(&trials);
    let mut task_frames = Vec::new();
    if let Some(tf) = &stages.task_frame {
        let out = tf.apply(&mut trials)?;
        for (p, f) in preprocessing.iter_mut().zip(&out.frames) {
            p.task_frame = Some(f.transform);
        }
        task_frames = out.frames;
        warnings.extend(out.warnings);
    }
    for (p, t) in preprocessing.iter_mut().zip(&trials) {
        p.dropped.extend(crate::frame::outside_common_span(t));
    }
    let mut segmentation = stages.segmenter.segment_report(&trials)?;
    if segmentation.method.is_empty() {
        segmentation.method = recipe.segmenter.plugin.clone();
    }
    let segments = segmentation.segments();
    let phase = match raw_emg {
        RawEmg::Keep => PhaseSet::build(&trials, &segments, &recipe.phase, &recipe.emg)?,
        RawEmg::ReplaceByActivation => {
            PhaseSet::build_in_place(&mut trials, &segments, &recipe.phase, &recipe.emg)?
        }
    };
    let strategy = stages.derivation.derive(&phase, &recipe.stiffness)?;
    // The spread between trials matters where positions decide; an axis
    // whose force offset holds (condition 1) does not depend on them.
    warnings.extend(
        crate::warning::phase_warnings(&phase, recipe.phase.position)
            .into_iter()
            .filter(|w| {
                w.kind != crate::warning::kinds::TRIAL_SPREAD
                    || w.axis
                        .as_deref()
                        .and_then(crate::axis::Axis::from_name)
                        .and_then(|a| strategy.axes.get(&a))
                        .is_none_or(|d| d.decided_by != crate::strategy::Condition::Condition1)
            }),
    );
    Ok(Analysis {
        recipe_name: recipe.name.clone(),
        trials,
        phase,
        strategy,
        segmentation,
        task_frames,
        preprocessing,
        warnings,
    })
}
