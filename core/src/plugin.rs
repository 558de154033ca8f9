//! One small trait per pipeline stage.
//!
//! Each trait is object safe and `Send + Sync`; a plugin crate implements
//! one and registers a [`crate::registry::PluginEntry`] for it with
//! `inventory::submit!`.

use std::path::{Path, PathBuf};

use crate::error::Result;
use crate::frame::{Preprocessing, TaskFrameInfo};
use crate::phase::{PhaseSet, Segment};
use crate::segmentation::SegmentationReport;
use crate::strategy::Strategy;
use crate::trial::Trial;
use crate::warning::Warning;

/// Where a plugin is built: the recipe's folder, for relative paths.
#[derive(Debug, Clone, Default)]
pub struct BuildContext {
    /// The folder of the recipe; relative paths resolve against it.
    pub recipe_dir: PathBuf,
    /// The recipe file.
    pub recipe_file: PathBuf,
}

impl BuildContext {
    /// Resolves `p` against the recipe's folder (absolute paths unchanged).
    pub fn resolve(&self, p: impl AsRef<std::path::Path>) -> PathBuf {
        let p = p.as_ref();
        if p.is_absolute() {
            p.to_path_buf()
        } else {
            self.recipe_dir.join(p)
        }
    }
}

/// Produces the trials (recorded from disk, or simulated).
///
/// # Implementation
/// Return every trial in recipe order with [`Trial::name`] set to its name
/// in the recipe. Streams must satisfy the recording contract (strictly
/// increasing time, at least two samples, finite numbers); bad input is an
/// [`crate::Error::Data`] naming the file and line or key.
pub trait DataSource: Send + Sync {
    /// Loads (or synthesises) the trials.
    fn load(&self) -> Result<Vec<Trial>>;

    /// Loads the trials with the record of what was done to each one's
    /// data (frames, rotations, bias, transform), one per trial in the same
    /// order. Default: [`DataSource::load`], every trial recorded as taken
    /// as it came ([`Preprocessing::untouched`]).
    fn load_with_record(&self) -> Result<(Vec<Trial>, Vec<Preprocessing>)> {
        let trials = self.load()?;
        let record = trials.iter().map(Preprocessing::untouched).collect();
        Ok((trials, record))
    }

    /// The trials as a lab's files would hold them, each with the extra
    /// `trial.toml` tables that say how to read it (`[frames]`, `[bias]`),
    /// for `taskframe simulate --out`. Default: [`DataSource::load`], no
    /// extra tables.
    fn recordings(&self) -> Result<Vec<(Trial, String)>> {
        Ok(self
            .load()?
            .into_iter()
            .map(|t| (t, String::new()))
            .collect())
    }
}

/// The registry table of [`TrialFormat`]s. It is not a recipe table:
/// formats are named on the command line (`taskframe convert --to NAME`).
pub const FORMAT_TABLE: &str = "format";

/// A recording format that reads and writes one trial directory, for
/// `taskframe convert DIR --to NAME --out OUT`: the input is read by the
/// registered format (other than `NAME`) that [recognises](Self::recognises)
/// it, and written by `NAME`. `csv` (the recording format,
/// `data/recorded`) and `bag` (ROS 2 bags, `data/rosbag2`) are registered;
/// a crate adds a format by submitting a `PluginEntry::<dyn TrialFormat>`
/// (built without parameters), so the binary names no format crate.
pub trait TrialFormat: Send + Sync {
    /// Whether the directory `dir` holds a trial of this format, decided
    /// from its manifest without reading the data (e.g. `bag`: its
    /// `trial.toml` has a `[bag]` table).
    fn recognises(&self, dir: &Path) -> bool;
    /// Reads the trial directory `dir` as the trial `name`, with the
    /// recording format's default read options.
    fn read(&self, dir: &Path, name: &str) -> Result<Trial>;
    /// Writes `trial` into the new, empty directory `dir` as a trial
    /// directory this format reads back (the caller makes the write atomic).
    fn write(&self, trial: &Trial, dir: &Path) -> Result<()>;
}

/// Whether the trial directory `dir` has a `trial.toml` that parses and has
/// a top-level table `key` (`bag`): how a [`TrialFormat`] recognises its
/// trials. `None` when there is no readable, parsable `trial.toml`.
pub fn manifest_has_table(dir: &Path, key: &str) -> Option<bool> {
    let text = std::fs::read_to_string(dir.join("trial.toml")).ok()?;
    let t: toml::Table = toml::from_str(&text).ok()?;
    Some(matches!(t.get(key), Some(toml::Value::Table(_))))
}

/// What the task-frame stage did: one frame per trial, and its warnings.
#[derive(Debug, Clone, Default)]
pub struct TaskFrameOutcome {
    /// One per trial, in trial order.
    pub frames: Vec<TaskFrameInfo>,
    /// For example low confidence of an estimated frame.
    pub warnings: Vec<Warning>,
}

/// Expresses every trial in its task frame (recipe `[task_frame]`,
/// docs/task-frame.md), between the data source and segmentation.
///
/// # Implementation
/// Map each trial's motion (`x y z`, and `rx ry rz` where present) and
/// force (`fx fy fz`, `tx ty tz`) in place into the task frame, keep every
/// time stamp, and return one [`TaskFrameInfo`] per trial with the
/// recording-to-task transform applied. A trial in which no frame can be
/// found (no contact, no plane) is an [`crate::Error::Stage`] naming it.
pub trait TaskFrame: Send + Sync {
    /// Applies the task frame to every trial.
    fn apply(&self, trials: &mut [Trial]) -> Result<TaskFrameOutcome>;
}

/// Cuts trials into repetitions.
///
/// # Implementation
/// Return one list per trial (same order as `trials`), each segment with
/// `start < end` inside the trial's recording. A segment may carry a time
/// warp onto a template axis ([`Segment::warp`]).
pub trait Segmenter: Send + Sync {
    /// Finds the segments of every trial.
    fn segment(&self, trials: &[Trial]) -> Result<Vec<Vec<Segment>>>;

    /// The segments with the report of how they were found (per trial: the
    /// signal followed, active windows, period, quality per segment and the
    /// rejected candidates with their reasons). The segments are those of
    /// [`Segmenter::segment`]. Default: the segments only
    /// ([`SegmentationReport::basic`], `method` left empty for the pipeline
    /// to fill in).
    fn segment_report(&self, trials: &[Trial]) -> Result<SegmentationReport> {
        let s = self.segment(trials)?;
        Ok(SegmentationReport::basic("", trials, &s))
    }
}

/// Signals handed to a dynamics model for one axis (condition 3).
///
/// All slices have the phase grid's length N; time derivatives use the mean
/// segment duration to turn phase into time.
#[derive(Debug, Clone, Copy)]
pub struct DynamicsSignals<'a> {
    /// μ_x.
    pub x: &'a [f64],
    /// dμ_x/dt.
    pub xd: &'a [f64],
    /// d²μ_x/dt².
    pub xdd: &'a [f64],
    /// μ_F.
    pub force: &'a [f64],
    /// Mean segment duration, s.
    pub duration: f64,
    /// The axis these signals belong to.
    pub axis: crate::axis::Axis,
    /// The other axes of the phase set that have both a motion and a force
    /// variable, in order x … rz (empty when the caller has only one axis):
    /// what a model needs that couples axes, e.g. Coulomb friction from the
    /// normal force measured on the other axes.
    pub others: &'a [AxisSignals<'a>],
}

/// One other axis' mean velocity and force, for models that couple axes
/// ([`DynamicsSignals::others`]).
#[derive(Debug, Clone, Copy)]
pub struct AxisSignals<'a> {
    /// The axis.
    pub axis: crate::axis::Axis,
    /// dμ_x/dt of that axis, on the same phase grid.
    pub xd: &'a [f64],
    /// μ_F of that axis.
    pub force: &'a [f64],
}

/// A dynamics model's explanation of a force **offset** as a side effect of
/// the motion (`[derivation] offset_check = "dynamics"`): a model
/// `F̂ = c · g(motion, other forces)` with one coefficient `c` fitted by
/// least squares and clamped to `[0, bound]`, and the relative residual
/// `q = mean|F − F̂| / mean|F|` (0 when the force is 0).
#[derive(Debug, Clone, PartialEq)]
pub struct OffsetFit {
    /// Name of the residual (`q_coulomb`); unique across the models and
    /// their pattern residuals. `q < q_th` means "explained".
    pub residual: String,
    /// The residual, finite and ≥ 0.
    pub q: f64,
    /// Name of the fitted coefficient (`mu_coulomb`), also unique.
    pub coefficient: String,
    /// The least-squares coefficient before clamping (may be negative or
    /// above `bound`: then the model does not explain the force).
    pub value: f64,
    /// Largest physically plausible coefficient (`+∞` for none).
    pub bound: f64,
}

/// A dynamics model that may explain a force pattern as a side effect of a
/// motion (condition 3 of Peternel 2017).
///
/// # Implementation
/// Return one or more residual metrics `(name, q)`, each ≥ 0 and finite,
/// where `q < q_th` means "the force is explained by this term of the
/// model". Names must be unique across the models of a recipe (for example
/// `q_k`, `q_b`, `q_m`).
pub trait DynamicsModel: Send + Sync + dyn_clone::DynClone {
    /// The residuals of this model for one axis.
    fn residuals(&self, signals: &DynamicsSignals<'_>) -> Vec<(String, f64)>;

    /// Fits of this model to a force **offset** (the optional offset check
    /// of the derivation, `offset_check = "dynamics"`); default none (the
    /// model explains patterns only). Residual and coefficient names must
    /// be the same whatever the signals.
    fn offset_fits(&self, signals: &DynamicsSignals<'_>) -> Vec<OffsetFit> {
        let _ = signals;
        Vec::new()
    }
}
dyn_clone::clone_trait_object!(DynamicsModel);

/// Stiffness parameters (recipe table `[stiffness]`, method.md §4).
#[derive(Debug, Clone, PartialEq, serde::Serialize, serde::Deserialize)]
#[serde(deny_unknown_fields, default)]
pub struct StiffnessParams {
    /// `K_const` per axis x, y, z, rx, ry, rz (N/m, N·m/rad).
    pub k_const: [f64; 6],
    /// `k_K` per axis (1/m); applied to position axes only.
    pub k_k: [f64; 6],
}

impl Default for StiffnessParams {
    fn default() -> Self {
        StiffnessParams {
            k_const: [400.0, 400.0, 400.0, 200.0, 200.0, 200.0],
            k_k: [40.0, 40.0, 0.0, 0.0, 0.0, 0.0],
        }
    }
}

/// Derives the per-axis strategy and the stiffness law from the phase set.
///
/// # Implementation
/// Decide every axis present in `phase` (motion and force variables both
/// present); never let NaN reach a decision or the strategy.
pub trait Derivation: Send + Sync {
    /// Derives the strategy.
    fn derive(&self, phase: &PhaseSet, stiffness: &StiffnessParams) -> Result<Strategy>;
}
