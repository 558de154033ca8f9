//! taskframe-exec: executes a derived strategy on a robot backend and
//! measures how well the robot did (`taskframe run`, method.md §5).
//!
//! The sequence:
//! 1. **fit**: every position or force-pattern axis gets a fitted primitive
//!    (the `[primitive]` plugin, default `dmp`); a force-offset axis a
//!    constant, switched by the `[run] schedule` between the demonstrated
//!    levels;
//! 2. **approach**: position axes move from the robot's start pose to the
//!    primitives' start values along a minimum-jerk path; every force axis
//!    is position-controlled and advances at `approach_speed` in the
//!    direction of its force reference until the measured force reaches
//!    `contact_force` (gentle contact);
//! 3. **contact**: the controller switches to the strategy's modes and the
//!    force references ramp from the contact force to their values over
//!    `ramp_s`;
//! 4. **execute** for `duration_s`: primitives stepped at the control rate,
//!    the stiffness following the law `K = K_const + k_K |F_ref|` of the
//!    coupled axis' force *reference* (method.md §4);
//! 5. **measure**: per axis RMSE after `settling_s` (counted from the start
//!    of execution and from every schedule change), stability, events.
//!
//! The controller gets only what a real robot's client has: the measured
//! state and the robot's (nominal) model — Λ as reported, or computed from
//! M and J; a cycle without a valid model keeps the last one and raises an
//! event, and a controller that needs Λ does not start without it (no
//! silent identity). `[run]` parameters have documented ranges
//! ([`RUN_RANGES`], at most [`MAX_CYCLES`] cycles); the records are bounded
//! ([`MAX_RECORDS`]). A safe stop makes the run a failure ([`failure`]).
//!
//! The loop preallocates its records; one control cycle (primitives,
//! controller, robot) allocates nothing (tested over the whole loop).
#![forbid(unsafe_code)]

pub mod sections;

use std::collections::BTreeMap;

use nalgebra::{Isometry3, Matrix6, Translation3, Vector6};
use serde::{Deserialize, Serialize};
use serde_json::{json, Value};
use taskframe_core::control::{
    ControlInput, ControlOutput, Controller, JointMatrix, SafetyEvent, Setpoint,
};
use taskframe_core::params::PluginParams;
use taskframe_core::pipeline::Analysis;
use taskframe_core::primitive::{
    AxisPrimitive, FitHints, Primitive, PrimitiveRunner, PrimitiveSet,
};
use taskframe_core::recipe::{merge_errors, Recipe, StageSpec};
use taskframe_core::report::num;
use taskframe_core::robot::{
    CommandFlags, RobotBackend, RobotCommand, RobotError, RobotEventKind, RobotState, StateFlags,
};
use taskframe_core::strategy::{ControllerKind, Reference, Strategy};
use taskframe_core::{Axis, Error, RecipeError, Result};

/// One entry of the force-reference schedule (`[[run.schedule]]`).
#[derive(Debug, Clone, PartialEq, Deserialize, Serialize)]
#[serde(deny_unknown_fields)]
pub struct ScheduleEntry {
    /// Time from the start of execution, s.
    pub at_s: f64,
    /// Switch to this trial's demonstrated level (by trial name).
    pub trial: Option<String>,
    /// Or to this force value (signed, the force the tool exerts on the
    /// environment, N).
    pub force: Option<f64>,
    /// The force-offset axis it applies to (default: the coupled axis, else
    /// the first force-offset axis).
    pub axis: Option<String>,
}

/// Execution parameters (recipe table `[run]`).
#[derive(Debug, Clone, PartialEq, Deserialize, Serialize)]
#[serde(deny_unknown_fields, default)]
pub struct RunParams {
    /// Execution duration after contact, s (default: `[robot] duration_s`
    /// when given, else 20).
    pub duration_s: Option<f64>,
    /// Time excluded from the error metrics after the start of execution
    /// and after each schedule change, s (0.5).
    pub settling_s: f64,
    /// Duration of the minimum-jerk approach of the position axes, s (2).
    pub approach_s: f64,
    /// Speed of the force axes toward contact, m/s (0.02).
    pub approach_speed: f64,
    /// Measured force that counts as contact, N (2).
    pub contact_force: f64,
    /// Longest wait for contact, s (10).
    pub contact_timeout_s: f64,
    /// Ramp of the force references from contact to their values, s (1).
    pub ramp_s: f64,
    /// Playback time scale of the primitives: 1 plays the demonstrated
    /// tempo, 2 twice as slow (1).
    pub time_scale: f64,
    /// Ramp of the primitives' playback speed from 0 to 1 at the start of
    /// execution, s (0.5): the pattern starts from rest instead of with a
    /// step of its reference velocity. 0: no ramp.
    pub start_ramp_s: f64,
    /// Force-reference schedule for force-offset axes (default: the mean
    /// offset throughout).
    pub schedule: Vec<ScheduleEntry>,
    /// Sections within the period ([`sections`]): time over which a
    /// section's position reference blends from the current pose onto its
    /// pattern, and its force reference from the measured force to its
    /// value, s (0.1).
    pub section_blend_s: f64,
    /// Sections: farthest a force section's contact search advances along
    /// the axis from where it began, m (0.03).
    pub section_seek_m: f64,
}

impl Default for RunParams {
    fn default() -> Self {
        RunParams {
            duration_s: None,
            settling_s: 0.5,
            approach_s: 2.0,
            approach_speed: 0.02,
            contact_force: 2.0,
            contact_timeout_s: 10.0,
            ramp_s: 1.0,
            time_scale: 1.0,
            start_ramp_s: 0.5,
            schedule: Vec::new(),
            section_blend_s: 0.1,
            section_seek_m: 0.03,
        }
    }
}

/// A phase of the execution.
#[derive(Debug, Clone, Copy, PartialEq, Eq, Serialize)]
#[serde(rename_all = "snake_case")]
pub enum RunPhase {
    /// Moving to the start pose and toward contact.
    Approach,
    /// Force references ramping up.
    Contact,
    /// The task.
    Execute,
}

impl RunPhase {
    fn as_str(self) -> &'static str {
        match self {
            RunPhase::Approach => "approach",
            RunPhase::Contact => "contact",
            RunPhase::Execute => "execute",
        }
    }
}

/// One recorded control cycle.
#[derive(Debug, Clone, Copy, PartialEq)]
pub struct Sample {
    /// Time since the start of the run, s.
    pub t: f64,
    /// Phase.
    pub phase: RunPhase,
    /// Measured pose per axis (position m; rotation vector relative to the
    /// start orientation, rad).
    pub x: [f64; 6],
    /// Reference pose per axis.
    pub x_ref: [f64; 6],
    /// Measured wrench (tool on environment).
    pub f: [f64; 6],
    /// Force reference per axis (0 where none).
    pub f_ref: [f64; 6],
    /// Stiffness per axis.
    pub k: [f64; 6],
    /// Commanded wrench (robot on tool) per axis.
    pub cmd: [f64; 6],
    /// True while the metric of this sample counts (execution, settled).
    pub settled: bool,
    /// Sections within the period: what each sectioned axis did
    /// ([`sections::SectionState::None`] elsewhere).
    pub section: [sections::SectionState; 6],
    /// The section index of each sectioned axis (`u8::MAX` elsewhere).
    pub section_index: [u8; 6],
}

/// An event during execution.
#[derive(Debug, Clone, PartialEq, Serialize)]
pub struct RunEvent {
    /// Time since the start of the run, s.
    pub t: f64,
    /// What happened (a fixed text, so recording it allocates nothing).
    pub what: &'static str,
    /// Details, for the few events that end a run (robot errors).
    pub detail: Option<String>,
}

/// Per-axis execution result.
#[derive(Debug, Clone, PartialEq, Serialize)]
pub struct AxisExecution {
    /// The controller.
    pub controller: ControllerKind,
    /// Position RMSE after settling, m or rad (position axes).
    pub position_rmse: Option<f64>,
    /// Largest position error after settling.
    pub position_max_error: Option<f64>,
    /// Force RMSE after settling, N or N·m (force axes).
    pub force_rmse: Option<f64>,
    /// Largest force error after settling.
    pub force_max_error: Option<f64>,
    /// Range of motion during execution (free axes), m or rad.
    pub motion_range: f64,
    /// Sections within the period (empty for an axis without): per
    /// section its metrics. The axis' `position_rmse` / `force_rmse` then
    /// count its position / force sections.
    #[serde(skip_serializing_if = "Vec::is_empty")]
    pub sections: Vec<sections::SectionExecution>,
    /// Sections: largest measured force (magnitude) within 0.3 s after a
    /// switch into or out of force control, over the force reference's
    /// magnitude there.
    #[serde(skip_serializing_if = "Option::is_none")]
    pub max_switch_force_ratio: Option<f64>,
}

/// The result of an execution.
#[derive(Debug, Clone)]
pub struct Execution {
    /// Backend name.
    pub robot: &'static str,
    /// Control period, s.
    pub period_s: f64,
    /// When contact was made, s (None without force axes).
    pub contact_at_s: Option<f64>,
    /// Start of the execute phase, s.
    pub execute_from_s: f64,
    /// Every recorded cycle.
    pub samples: Vec<Sample>,
    /// Per axis.
    pub axes: BTreeMap<Axis, AxisExecution>,
    /// Events (safety, robot).
    pub events: Vec<RunEvent>,
    /// No safe stop, no robot fault, finite, errors not growing.
    pub stable: bool,
    /// True when the controller entered its safe stop (the run's result is
    /// then a failure: `taskframe run` exits non-zero).
    pub safe_stop: bool,
    /// Times contact was lost on a force axis during the task.
    pub contact_losses: usize,
    /// The fitted primitives.
    pub primitives: PrimitiveSet,
    /// The parameters used.
    pub params: RunParams,
    /// Force-offset levels over time `(at_s, axis, value)`.
    pub schedule: Vec<(f64, Axis, f64)>,
    /// Where each schedule value came from: `mean offset`, `trial <name>`
    /// (a demonstrated level) or `number in the recipe` (typed in).
    pub schedule_from: Vec<String>,
    /// One recorded sample every this many control cycles (1 up to
    /// [`MAX_RECORDS`] cycles).
    pub record_every: usize,
    /// The TCP pose in the task frame at the start of the run (the samples'
    /// rotation vectors are relative to its orientation).
    pub start_pose: Isometry3<f64>,
    /// The task frame in the robot's base frame, if the backend places it
    /// ([`RobotBackend::task_frame_in_base`]).
    pub task_frame_in_base: Option<Isometry3<f64>>,
    /// Sections: the sectioned axes' plans (empty without sections).
    pub section_plans: Vec<sections::AxisPlan>,
    /// Sections: every switch, in time order.
    pub section_switches: Vec<sections::SectionSwitch>,
}

/// The configured execution stages of a recipe.
pub struct ExecutionStages {
    /// The primitive plugin.
    pub primitive: Box<dyn Primitive>,
    /// The controller.
    pub controller: Box<dyn Controller>,
    /// The robot backend.
    pub robot: Box<dyn RobotBackend>,
    /// `[run]`.
    pub params: RunParams,
}

fn default_spec(recipe: &Recipe, table: &str, plugin: &str) -> StageSpec {
    StageSpec {
        plugin: plugin.to_string(),
        params: PluginParams {
            table_path: vec![table.to_string()],
            source: Some(recipe.source.clone()),
            table: toml::Table::new(),
        },
        line: None,
    }
}

impl ExecutionStages {
    /// Builds primitive, controller and robot, collecting every recipe
    /// problem.
    pub fn build(recipe: &Recipe) -> Result<ExecutionStages> {
        let ctx = &recipe.context;
        let prim_spec = recipe
            .primitive
            .clone()
            .unwrap_or_else(|| default_spec(recipe, "primitive", "dmp"));
        let ctl_spec = recipe
            .controller
            .clone()
            .unwrap_or_else(|| default_spec(recipe, "controller", "hybrid-force-impedance"));
        let robot_spec = recipe
            .robot
            .clone()
            .unwrap_or_else(|| default_spec(recipe, "robot", "sim-lwr"));
        let primitive = prim_spec.build::<dyn Primitive>(ctx);
        let controller = ctl_spec.build::<dyn Controller>(ctx);
        let robot = robot_spec.build::<dyn RobotBackend>(ctx);
        let mut params = run_params(recipe, &robot_spec);
        if let (Ok(r), Ok(p)) = (&robot, &params) {
            if let Err(e) = check_cycles(recipe, p, r.info().period) {
                params = Err(e);
            }
        }
        match (primitive, controller, robot, params) {
            (Ok(primitive), Ok(controller), Ok(robot), Ok(params)) => Ok(ExecutionStages {
                primitive,
                controller,
                robot,
                params,
            }),
            (a, b, c, d) => Err(Error::Recipe(
                merge_errors([a.err(), b.err(), c.err(), d.err()].into_iter().flatten())
                    .expect("one failed"),
            )),
        }
    }
}

/// Documented ranges of the `[run]` parameters: `(key, lower bound open,
/// lower, upper)`.
pub const RUN_RANGES: &[(&str, bool, f64, f64)] = &[
    ("duration_s", true, 0.0, MAX_DURATION_S),
    ("settling_s", false, 0.0, 3600.0),
    ("approach_s", true, 0.0, 600.0),
    ("approach_speed", true, 0.0, 0.5),
    ("contact_force", true, 0.0, 1000.0),
    ("contact_timeout_s", true, 0.0, 3600.0),
    ("ramp_s", false, 0.0, 600.0),
    ("time_scale", false, 0.01, 100.0),
    ("start_ramp_s", false, 0.0, 60.0),
    ("section_blend_s", false, 0.0, 10.0),
    ("section_seek_m", true, 0.0, 0.5),
];

/// Longest execution, s (one day).
pub const MAX_DURATION_S: f64 = 86_400.0;

/// Most control cycles of one run (approach, contact wait, ramp and
/// execution at the robot's period): 10⁸, a day at 1 kHz.
pub const MAX_CYCLES: f64 = 1e8;

/// Most recorded samples (about 150 MB); a longer run records every k-th
/// cycle, k = ⌈cycles / MAX_RECORDS⌉, and computes its metrics from those.
pub const MAX_RECORDS: usize = 500_000;

fn run_params(recipe: &Recipe, robot: &StageSpec) -> std::result::Result<RunParams, RecipeError> {
    let params = PluginParams {
        table_path: vec!["run".into()],
        source: Some(recipe.source.clone()),
        table: recipe.run.clone().unwrap_or_default(),
    };
    let mut p: RunParams = params.parse()?;
    if p.duration_s.is_none() {
        if let Some(v) = robot.params.table.get("duration_s") {
            p.duration_s = v.as_float().or_else(|| v.as_integer().map(|i| i as f64));
        }
    }
    let d = p.duration_s.unwrap_or(20.0);
    for &(k, lo_open, lo, hi) in RUN_RANGES {
        let v = match k {
            "duration_s" => d,
            "settling_s" => p.settling_s,
            "approach_s" => p.approach_s,
            "approach_speed" => p.approach_speed,
            "contact_force" => p.contact_force,
            "contact_timeout_s" => p.contact_timeout_s,
            "ramp_s" => p.ramp_s,
            "start_ramp_s" => p.start_ramp_s,
            "section_blend_s" => p.section_blend_s,
            "section_seek_m" => p.section_seek_m,
            _ => p.time_scale,
        };
        let above = if lo_open { v > lo } else { v >= lo };
        if !(v.is_finite() && above && v <= hi) {
            let lo_b = if lo_open { "(" } else { "[" };
            return Err(params.error(
                k,
                format!("{k} = {v}: expected a value in {lo_b}{lo}, {hi}] (docs/execution.md)"),
            ));
        }
    }
    for (i, e) in p.schedule.iter().enumerate() {
        if e.trial.is_some() == e.force.is_some() {
            return Err(params.error(
                "schedule",
                format!(
                    "schedule entry {}: give exactly one of `trial` or `force`",
                    i + 1
                ),
            ));
        }
        if !(e.at_s.is_finite() && e.at_s >= 0.0 && e.at_s <= MAX_DURATION_S) {
            return Err(params.error(
                "schedule",
                format!(
                    "schedule entry {}: at_s = {} must be in [0, {MAX_DURATION_S}] s",
                    i + 1,
                    e.at_s
                ),
            ));
        }
        if let Some(f) = e.force {
            if !(f.is_finite() && f.abs() <= 1000.0) {
                return Err(params.error(
                    "schedule",
                    format!(
                        "schedule entry {}: force = {f}: expected a finite value within ±1000 N",
                        i + 1
                    ),
                ));
            }
        }
        if let Some(a) = &e.axis {
            if Axis::from_name(a).is_none() {
                return Err(params.error(
                    "schedule",
                    format!("schedule entry {}: unknown axis `{a}`", i + 1),
                ));
            }
        }
    }
    p.duration_s = Some(d);
    Ok(p)
}

/// The whole run must fit in [`MAX_CYCLES`] control cycles of the robot's
/// period.
fn check_cycles(
    recipe: &Recipe,
    p: &RunParams,
    period: f64,
) -> std::result::Result<(), RecipeError> {
    let params = PluginParams {
        table_path: vec!["run".into()],
        source: Some(recipe.source.clone()),
        table: recipe.run.clone().unwrap_or_default(),
    };
    let total = p.approach_s + p.contact_timeout_s + p.ramp_s + p.duration_s.unwrap_or(20.0);
    let cycles = total / period;
    if !(period.is_finite() && period > 0.0 && cycles <= MAX_CYCLES) {
        return Err(params.error(
            "duration_s",
            format!(
                "duration_s: the run (approach_s + contact_timeout_s + ramp_s + duration_s = {total} s) takes {cycles:.3e} control cycles at [robot] period_s = {period} s; at most {MAX_CYCLES:.0e} are allowed (shorten duration_s or lengthen period_s)"
            ),
        ));
    }
    Ok(())
}

/// How each axis gets its reference during execution.
enum AxisRef {
    Pattern {
        runner: Box<dyn PrimitiveRunner>,
        start: f64,
        periodic: bool,
        duration: f64,
        force: bool,
    },
    Offset,
    None,
}

/// Resolves the schedule into `(at_s, axis, value)` steps, sorted by time,
/// each with where its value came from (`mean offset`, `trial <name>` or
/// `number in the recipe`).
fn resolve_schedule(
    strategy: &Strategy,
    trials: &[String],
    params: &RunParams,
) -> Result<Vec<(f64, Axis, f64, String)>> {
    let offsets: Vec<(Axis, f64, &Vec<f64>)> = strategy
        .axes
        .iter()
        .filter_map(|(a, d)| match &d.reference {
            Reference::Offset { offset, per_trial } => Some((*a, *offset, per_trial)),
            _ => None,
        })
        .collect();
    let mut out: Vec<(f64, Axis, f64, String)> = offsets
        .iter()
        .map(|(a, o, _)| (0.0, *a, *o, "mean offset".to_string()))
        .collect();
    let default_axis = strategy
        .stiffness
        .variable
        .filter(|v| offsets.iter().any(|(a, _, _)| a == v))
        .or_else(|| offsets.first().map(|(a, _, _)| *a));
    for (i, e) in params.schedule.iter().enumerate() {
        let axis = match &e.axis {
            Some(n) => Axis::from_name(n).expect("checked"),
            None => default_axis.ok_or_else(|| {
                Error::stage("run", format!("[run] schedule entry {}: the strategy has no force-offset axis to schedule", i + 1))
            })?,
        };
        let Some((_, _, per_trial)) = offsets.iter().find(|(a, _, _)| *a == axis) else {
            return Err(Error::stage(
                "run",
                format!(
                    "[run] schedule entry {}: axis {axis} is not force-offset controlled",
                    i + 1
                ),
            ));
        };
        let value = match (&e.trial, e.force) {
            (Some(t), _) => {
                // A trial is named by its directory's last component; the
                // path form of the recipe's `trials` list (`data/low`) is
                // accepted too, as it was before trials had short names.
                let short = std::path::Path::new(t)
                    .file_name()
                    .and_then(|s| s.to_str())
                    .unwrap_or(t);
                let k = trials
                    .iter()
                    .position(|n| n == t)
                    .or_else(|| trials.iter().position(|n| n == short))
                    .ok_or_else(|| {
                        Error::stage(
                            "run",
                            format!(
                                "[run] schedule entry {}: unknown trial `{t}`; trials: {}",
                                i + 1,
                                trials.join(", ")
                            ),
                        )
                    })?;
                (per_trial[k], format!("trial {t}"))
            }
            (None, Some(f)) => (f, "number in the recipe".to_string()),
            (None, None) => unreachable!("checked"),
        };
        out.push((e.at_s, axis, value.0, value.1));
    }
    out.sort_by(|a, b| a.0.total_cmp(&b.0));
    Ok(out)
}

/// Restarts a primitive at `start` with playback duration `duration`
/// (allocation-free).
fn restart(runner: &mut dyn PrimitiveRunner, start: f64, duration: f64) -> Result<()> {
    runner
        .reset(&[start])
        .and_then(|_| runner.set_duration(duration))
        .map_err(|e| Error::stage("primitive", e.to_string()))
}

/// Restarts every pattern primitive at its start value.
fn restart_all(refs: &mut [(Axis, AxisRef)]) -> Result<()> {
    for (_, r) in refs.iter_mut() {
        if let AxisRef::Pattern {
            runner,
            start,
            duration,
            ..
        } = r
        {
            restart(runner.as_mut(), *start, *duration)?;
        }
    }
    Ok(())
}

fn min_jerk(s: f64) -> f64 {
    let s = s.clamp(0.0, 1.0);
    s * s * s * (10.0 - 15.0 * s + 6.0 * s * s)
}

fn pose_coords(pose: &Isometry3<f64>, start: &Isometry3<f64>) -> [f64; 6] {
    let p = pose.translation.vector;
    let r = (pose.rotation * start.rotation.inverse()).scaled_axis();
    [p.x, p.y, p.z, r.x, r.y, r.z]
}

/// The controller's model quantities (Λ, M, M⁻¹) from the robot's state,
/// with the last valid values held — and reported — when a cycle has none.
///
/// Λ is the robot's when it reports one (`CARTESIAN_INERTIA`), else
/// computed from its joint model (`MODEL`: M and J, as a client computes it)
/// as Λ = (J M⁻¹ Jᵀ)⁻¹ by Cholesky factorisations. A cycle whose M or
/// J M⁻¹ Jᵀ is not positive definite (singular, or not finite) keeps the
/// previous cycle's values and raises an event; there is no silent identity.
struct ModelInput {
    lambda: Matrix6<f64>,
    mass: JointMatrix,
    mass_inv: JointMatrix,
    valid: bool,
}

/// What [`ModelInput::update`] found wrong in a cycle.
#[derive(Debug, Clone, Copy, PartialEq, Eq)]
enum ModelIssue {
    /// The robot reported neither Λ nor M, J.
    Missing,
    /// M (or J M⁻¹ Jᵀ) was not positive definite.
    Factorisation,
}

impl ModelIssue {
    fn text(self) -> &'static str {
        match self {
            ModelIssue::Missing => {
                "model: the robot reported no Λ and no M, J this cycle; the last valid Λ, M held"
            }
            ModelIssue::Factorisation => {
                "model: Cholesky factorisation of M or J M⁻¹ Jᵀ failed; the last valid Λ, M held"
            }
        }
    }
}

impl ModelInput {
    fn new() -> Self {
        ModelInput {
            lambda: Matrix6::identity(),
            mass: JointMatrix::identity(),
            mass_inv: JointMatrix::identity(),
            valid: false,
        }
    }

    /// True when `state` carries enough to give the controller Λ.
    fn available(state: &RobotState) -> bool {
        state.flags.contains(StateFlags::CARTESIAN_INERTIA)
            || (state.flags.contains(StateFlags::MODEL) && state.n_joints > 0)
    }

    /// Takes the model quantities of this cycle (allocation-free).
    fn update(&mut self, state: &RobotState) -> Option<ModelIssue> {
        let has_lambda = state.flags.contains(StateFlags::CARTESIAN_INERTIA);
        let has_model = state.flags.contains(StateFlags::MODEL) && state.n_joints > 0;
        if !has_lambda && !has_model {
            return Some(ModelIssue::Missing);
        }
        let mut issue = None;
        let finite = |m: &[f64]| m.iter().all(|v| v.is_finite());
        if has_model {
            match state.mass_matrix.cholesky() {
                Some(c) if finite(state.mass_matrix.as_slice()) => {
                    let inv = c.inverse();
                    if !has_lambda {
                        let a = state.jacobian * inv * state.jacobian.transpose();
                        match a.cholesky() {
                            Some(ca) if finite(a.as_slice()) => self.lambda = ca.inverse(),
                            _ => return Some(ModelIssue::Factorisation),
                        }
                    }
                    self.mass = state.mass_matrix;
                    self.mass_inv = inv;
                }
                _ => issue = Some(ModelIssue::Factorisation),
            }
        }
        if has_lambda {
            if finite(state.cartesian_inertia.as_slice()) {
                self.lambda = state.cartesian_inertia;
            } else {
                issue = Some(ModelIssue::Factorisation);
            }
        }
        if issue.is_none() {
            self.valid = true;
        }
        issue
    }
}

fn control_input(state: &RobotState, model: &ModelInput, t: f64) -> ControlInput {
    ControlInput {
        t,
        dt: state.period,
        pose: state.pose,
        twist: state.twist,
        wrench: state.wrench,
        lambda: model.lambda,
        jacobian: state.jacobian,
        mass: model.mass,
        mass_inv: model.mass_inv,
        q: state.q,
        qd: state.qd,
    }
}

fn approach_strategy(strategy: &Strategy) -> Strategy {
    let mut s = strategy.clone();
    for d in s.axes.values_mut() {
        if matches!(
            d.controller,
            ControllerKind::Force | ControllerKind::ForceOffset
        ) {
            d.controller = ControllerKind::Position;
        }
    }
    s
}

fn safety_name(e: SafetyEvent) -> &'static str {
    match e {
        SafetyEvent::NonFinite => "safe stop: non-finite value",
        SafetyEvent::ForceLimit => "force limit: command clipped",
        SafetyEvent::VelocityLimit => "safe stop: velocity limit",
        SafetyEvent::WorkspaceLimit => "safe stop: workspace limit",
        SafetyEvent::MeasuredForceLimit => {
            "safe stop: measured force beyond the controller's limits"
        }
    }
}

/// Executes `analysis.strategy` with `stages`; `progress(fraction)` is
/// called about every 100 control cycles.
pub fn execute(
    analysis: &Analysis,
    stages: &mut ExecutionStages,
    progress: &mut dyn FnMut(f64),
) -> Result<Execution> {
    let strategy = &analysis.strategy;
    let params = stages.params.clone();
    let duration = params.duration_s.unwrap_or(20.0);
    let hints = FitHints::from_segmentation(&analysis.segmentation);
    let primitives = stages.primitive.fit_strategy_with(strategy, &hints)?;
    let resolved = resolve_schedule(strategy, &analysis.phase.trials, &params)?;
    let schedule: Vec<(f64, Axis, f64)> =
        resolved.iter().map(|(t, a, v, _)| (*t, *a, *v)).collect();
    let schedule_from: Vec<String> = resolved.into_iter().map(|r| r.3).collect();

    // Per-axis references.
    let mut refs: Vec<(Axis, AxisRef)> = Vec::new();
    for axis in Axis::ALL {
        let r = match primitives.axes.get(&axis) {
            Some(AxisPrimitive::Pattern {
                controller,
                primitive,
            }) => {
                let runner = stages.primitive.runner(primitive)?;
                AxisRef::Pattern {
                    periodic: runner.periodic(),
                    runner,
                    start: primitive.start.first().copied().unwrap_or(0.0),
                    duration: primitive.duration_s * params.time_scale,
                    force: *controller == ControllerKind::Force,
                }
            }
            Some(AxisPrimitive::Constant { .. }) => AxisRef::Offset,
            _ => AxisRef::None,
        };
        refs.push((axis, r));
    }
    let force_axes: Vec<Axis> = strategy
        .axes
        .iter()
        .filter(|(_, d)| {
            matches!(
                d.controller,
                ControllerKind::Force | ControllerKind::ForceOffset
            )
        })
        .map(|(a, _)| *a)
        .collect();

    // Sections within the period ([`sections`]): the sectioned axes, the
    // period of their clock, and the schedule in effect per axis.
    let plans = sections::plan(strategy);
    let section_period = analysis.phase.mean_duration * params.time_scale;
    if !plans.is_empty() {
        let mut probe = dyn_clone::clone_box(&*stages.controller);
        if !probe.switch_axis(0, ControllerKind::Position, 0.0) {
            return Err(Error::stage(
                "run",
                "the strategy has sections within the period ([derivation] sections = true), but the [controller] cannot switch single axes during execution",
            ));
        }
        if !(section_period.is_finite() && section_period > 0.0) {
            return Err(Error::stage(
                "run",
                format!("sections: the period's mean duration is {section_period} s; expected > 0"),
            ));
        }
    }
    let section_schedules: Vec<sections::AxisSchedule> = plans
        .iter()
        .map(|p| {
            schedule
                .iter()
                .zip(&schedule_from)
                .filter(|((_, a, _), _)| *a == p.axis)
                .map(|((at, _, v), from)| match from.strip_prefix("trial ") {
                    Some(name) => {
                        let short = std::path::Path::new(name)
                            .file_name()
                            .and_then(|s| s.to_str())
                            .unwrap_or(name);
                        let k = analysis
                            .phase
                            .trials
                            .iter()
                            .position(|n| n == name || n == short);
                        (*at, None, k)
                    }
                    None if from == "number in the recipe" => (*at, Some(*v), None),
                    None => (*at, None, None),
                })
                .collect()
        })
        .collect();
    let mut section_runs = vec![sections::AxisRun::new(); plans.len()];
    let switch_capacity = if plans.is_empty() {
        0
    } else {
        let periods = (duration / section_period).ceil().min(1e6) as usize + 2;
        let per_period: usize = plans.iter().map(|p| 3 * p.sections.len()).sum();
        (periods * per_period + 16).min(1_000_000)
    };
    let mut section_switches: Vec<sections::SectionSwitch> = Vec::with_capacity(switch_capacity);
    let mut section_tau = 0.0f64;
    let mut section_last_x = [0.0f64; 6];
    let mut section_last_f = [0.0f64; 6];

    let info = stages.robot.info();
    let dt = info.period;
    let mut state = RobotState::default();
    stages
        .robot
        .start(&mut state)
        .map_err(|e| Error::stage("robot", e.to_string()))?;
    let start_pose = state.pose;
    // The controller's model: a controller that needs Λ does not start on a
    // robot that reports neither Λ nor M, J, nor with a singular model.
    let mut model = ModelInput::new();
    let first_issue = model.update(&state);
    if stages.controller.needs_cartesian_inertia() {
        let why = if !ModelInput::available(&state) {
            Some("reports neither the Cartesian inertia Λ nor its joint model (M, J)")
        } else if first_issue.is_some() {
            Some("reports a joint model whose M or J M⁻¹ Jᵀ is not positive definite at the start pose")
        } else {
            None
        };
        if let Some(why) = why {
            let _ = stages.robot.stop();
            return Err(Error::stage(
                "run",
                format!(
                    "robot `{}` {why}; the controller needs Λ (double-diagonalisation damping, Λ ẍ_d feed-forward, null-space projector) and will not run with a substitute",
                    info.name
                ),
            ));
        }
    }
    let x_start = pose_coords(&start_pose, &start_pose);

    let approach_steps = (params.approach_s / dt).ceil() as usize;
    let timeout_steps = ((params.approach_s + params.contact_timeout_s) / dt).ceil() as usize;
    let ramp_steps = (params.ramp_s / dt).ceil() as usize;
    let exec_steps = (duration / dt).round() as usize;
    // Cycles are paced by the robot: its clock (`state.time`) drives the
    // phases and the primitives, so a lossy link (a cycle spanning several
    // periods) does not slow the task down. Records are preallocated with
    // a margin; a run that would exceed them stops recording (counted).
    let cycles_estimate = (timeout_steps + ramp_steps + exec_steps) * 11 / 10 + 1000;
    let max_cycles = 4 * cycles_estimate;
    let record_every = cycles_estimate.div_ceil(MAX_RECORDS).max(1);
    let capacity = cycles_estimate / record_every + 1000;
    let mut samples: Vec<Sample> = Vec::with_capacity(capacity);
    let mut unrecorded = 0usize;
    let mut events: Vec<RunEvent> = Vec::with_capacity(256 + switch_capacity);
    for ((at, axis, v), from) in schedule.iter().zip(&schedule_from) {
        if from == "number in the recipe" {
            events.push(RunEvent {
                t: 0.0,
                what: "schedule: a force number typed into the recipe, not a demonstrated trial's level",
                detail: Some(format!("at_s = {at}: {v} N on {}", axis.name())),
            });
        }
    }
    // Preallocated: recording an event never allocates; past the capacity
    // further events are counted only.
    let mut dropped_events = 0usize;
    let push_event =
        |events: &mut Vec<RunEvent>, dropped: &mut usize, t: f64, what: &'static str| {
            // The same event again within a second is not recorded again.
            if events
                .iter()
                .rev()
                .take(16)
                .any(|e| e.what == what && t - e.t < 1.0)
            {
                return;
            }
            if events.len() < events.capacity() {
                events.push(RunEvent {
                    t,
                    what,
                    detail: None,
                });
            } else {
                *dropped += 1;
            }
        };

    let mut ctl = dyn_clone::clone_box(&*stages.controller);
    ctl.configure(&approach_strategy(strategy))?;
    let mut out = ControlOutput::default();
    // A joint robot gets τ = Jᵀ F_cmd + null-space torque, which carries the
    // whole command (the wrench is filled for information only: with the
    // WRENCH flag too the backend would apply it a second time); a
    // Cartesian robot (no joints) gets the wrench.
    let command_flags = if info.n_joints > 0 {
        CommandFlags::JOINT_TORQUE
    } else {
        CommandFlags::WRENCH
    };
    let mut cmd = RobotCommand {
        flags: command_flags,
        ..RobotCommand::default()
    };
    let law = &strategy.stiffness;
    let coupled = law.variable;
    let position_axes: [bool; 6] = Axis::ALL.map(|a| {
        strategy
            .axes
            .get(&a)
            .is_some_and(|d| d.controller == ControllerKind::Position)
    });
    // Force reference of an offset axis at execution time te.
    let offset_at = |axis: Axis, te: f64| -> f64 {
        let mut v = 0.0;
        for (at, a, val) in &schedule {
            if *a == axis && *at <= te + 1e-12 {
                v = *val;
            }
        }
        v
    };
    let settle_points: Vec<f64> = {
        let mut v: Vec<f64> = schedule.iter().map(|s| s.0).filter(|t| *t > 0.0).collect();
        v.insert(0, 0.0);
        v
    };
    let mut y = [0.0f64; 1];
    let mut yd = [0.0f64; 1];
    let mut ydd = [0.0f64; 1];
    let mut x_target = [0.0; 6];
    let mut xd_target = [0.0; 6];
    let mut xdd_target = [0.0; 6];
    let mut f_target = [0.0; 6];
    // Primitive start values (targets of the approach).
    let mut x_goal = x_start;
    for (axis, r) in &refs {
        if let AxisRef::Pattern {
            start,
            force: false,
            ..
        } = r
        {
            x_goal[axis.index()] = *start;
        }
    }
    // Direction of each force axis toward contact (sign of its reference).
    let mut push_dir = [0.0f64; 6];
    for a in &force_axes {
        let i = a.index();
        let v = match &refs[i].1 {
            AxisRef::Offset => offset_at(*a, 0.0),
            _ => match &strategy.axes[a].reference {
                Reference::Pattern { values, .. } => {
                    values.iter().sum::<f64>() / values.len().max(1) as f64
                }
                _ => 0.0,
            },
        };
        push_dir[i] = if v < 0.0 { -1.0 } else { 1.0 };
    }
    let mut contact_at: Option<f64> = None;
    let mut touching = [true; 6];
    let mut contact_losses = 0usize;
    let mut contact_level = [0.0f64; 6];
    let mut phase = RunPhase::Approach;
    let time0 = state.time;
    // Robot time at the last cycle (one period before the first state).
    let mut prev_time = state.time - dt;
    let mut phase_t0 = 0.0f64;
    let mut k_step = 0usize;
    let mut safe_stop = false;
    let mut fault = false;
    let mut last_event: Option<SafetyEvent> = None;
    let total_steps_estimate = (approach_steps + ramp_steps + exec_steps).max(1);
    let mut approach_x = x_start; // moving targets of force axes during approach
                                  // Half a period of tolerance on every phase boundary.
    let eps = 0.5 * dt;
    loop {
        let t = state.time - time0;
        let local = t - phase_t0;
        // The robot time this cycle spans (one period in simulation).
        let step_dt = if state.time > prev_time {
            state.time - prev_time
        } else {
            dt
        };
        if k_step >= max_cycles {
            let _ = stages.robot.stop();
            return Err(Error::stage(
                "run",
                format!(
                    "the robot's clock did not advance: {k_step} cycles for {t:.3} s of robot time"
                ),
            ));
        }
        // Phase transitions.
        match phase {
            RunPhase::Approach => {
                let contact = force_axes.is_empty()
                    || force_axes.iter().all(|a| {
                        let i = a.index();
                        state.wrench[i] * push_dir[i] >= params.contact_force
                    });
                if t + eps >= params.approach_s && contact {
                    if !force_axes.is_empty() {
                        contact_at = Some(t);
                        push_event(&mut events, &mut dropped_events, t, "contact");
                        for a in &force_axes {
                            contact_level[a.index()] = state.wrench[a.index()];
                        }
                    }
                    ctl.configure(strategy)?;
                    phase = if force_axes.is_empty() {
                        RunPhase::Execute
                    } else {
                        RunPhase::Contact
                    };
                    phase_t0 = t;
                    restart_all(&mut refs)?;
                    continue;
                }
                if t + eps >= params.approach_s + params.contact_timeout_s {
                    let _ = stages.robot.stop();
                    let axes: Vec<&str> = force_axes.iter().map(|a| a.name()).collect();
                    return Err(Error::stage(
                        "run",
                        format!(
                            "no contact on force axis {} within {} s of approach at {} m/s; check that the environment is in reach of the start pose ([robot] start_xyz, [environment])",
                            axes.join(", "),
                            params.contact_timeout_s,
                            params.approach_speed
                        ),
                    ));
                }
            }
            RunPhase::Contact => {
                if local + eps >= params.ramp_s {
                    phase = RunPhase::Execute;
                    phase_t0 = t;
                    restart_all(&mut refs)?;
                    continue;
                }
            }
            RunPhase::Execute => {
                if local + eps >= duration {
                    break;
                }
            }
        }

        // Contact loss and recovery on force axes (while the reference
        // pushes with at least twice the contact force).
        if phase != RunPhase::Approach {
            for a in &force_axes {
                let i = a.index();
                let pushed = f_target[i] * push_dir[i];
                let measured = state.wrench[i] * push_dir[i];
                if touching[i]
                    && pushed >= 2.0 * params.contact_force
                    && measured < 0.25 * params.contact_force
                {
                    touching[i] = false;
                    contact_losses += 1;
                    // Recovery: the force loop keeps pushing with the
                    // reference (feed-forward and damping: at most
                    // F_d / force_damping toward the surface) with its
                    // wound-up integral cleared.
                    ctl.reset_force_integrator();
                    push_event(
                        &mut events,
                        &mut dropped_events,
                        t,
                        "contact lost on a force axis",
                    );
                } else if !touching[i] && measured >= params.contact_force {
                    touching[i] = true;
                    push_event(
                        &mut events,
                        &mut dropped_events,
                        t,
                        "contact regained on a force axis",
                    );
                }
            }
        }
        // References.
        let te = if phase == RunPhase::Execute {
            local
        } else {
            0.0
        };
        let x_now = pose_coords(&state.pose, &start_pose);
        // Playback speed σ(te) = s³(10 − 15 s + 6 s²), s = te / start_ramp_s
        // (0 → 1 with zero slope at both ends): primitive time advances by
        // σ dt, so ẏ = σ y', ÿ = σ² y'' + σ̇ y'.
        let (warp, warp_rate) = if phase == RunPhase::Execute && te < params.start_ramp_s {
            let u = te / params.start_ramp_s;
            (
                min_jerk(u).max(1e-3),
                30.0 * u * u * (1.0 - u) * (1.0 - u) / params.start_ramp_s,
            )
        } else {
            (1.0, 0.0)
        };
        for (axis, r) in refs.iter_mut() {
            let i = axis.index();
            match phase {
                RunPhase::Approach => {
                    let s = min_jerk(local / params.approach_s);
                    x_target[i] = x_start[i] + s * (x_goal[i] - x_start[i]);
                    xd_target[i] = 0.0;
                    xdd_target[i] = 0.0;
                    f_target[i] = 0.0;
                    if force_axes.contains(axis) {
                        // Advance toward contact until the force is there.
                        if state.wrench[i] * push_dir[i] < params.contact_force {
                            approach_x[i] += push_dir[i] * params.approach_speed * step_dt;
                        }
                        x_target[i] = approach_x[i];
                        xd_target[i] = 0.0;
                    }
                }
                RunPhase::Contact | RunPhase::Execute => {
                    let ramp = if phase == RunPhase::Contact {
                        min_jerk(local / params.ramp_s.max(dt))
                    } else {
                        1.0
                    };
                    match r {
                        AxisRef::Pattern {
                            runner,
                            start,
                            periodic,
                            duration,
                            force,
                        } => {
                            if phase == RunPhase::Execute {
                                if !*periodic && runner.time() >= *duration {
                                    restart(runner.as_mut(), *start, *duration)?;
                                }
                                runner
                                    .step(step_dt * warp, &mut y, &mut yd, &mut ydd)
                                    .map_err(|e| Error::stage("primitive", e.to_string()))?;
                                ydd[0] = warp * warp * ydd[0] + warp_rate * yd[0];
                                yd[0] *= warp;
                            } else {
                                y[0] = *start;
                                yd[0] = 0.0;
                                ydd[0] = 0.0;
                            }
                            if *force {
                                let c = contact_level[i];
                                f_target[i] = c + ramp * (y[0] - c);
                                x_target[i] = x_now[i];
                            } else {
                                x_target[i] = y[0];
                                xd_target[i] = yd[0];
                                xdd_target[i] = ydd[0];
                            }
                        }
                        AxisRef::Offset => {
                            let c = contact_level[i];
                            f_target[i] = c + ramp * (offset_at(*axis, te) - c);
                            x_target[i] = x_now[i];
                        }
                        AxisRef::None => {
                            if !strategy.axes.contains_key(axis) {
                                x_target[i] = x_goal[i];
                            } else {
                                x_target[i] = x_now[i];
                            }
                            xd_target[i] = 0.0;
                        }
                    }
                }
            }
        }
        // Sections within the period: the sectioned axes' controllers and
        // references at this phase of the period.
        let mut section_state = [sections::SectionState::None; 6];
        let mut section_index = [u8::MAX; 6];
        let mut position_now = position_axes;
        if phase == RunPhase::Execute && !plans.is_empty() {
            section_tau += step_dt * warp;
            let phi = (section_tau / section_period).rem_euclid(1.0);
            for ((plan, run), sched) in plans
                .iter()
                .zip(section_runs.iter_mut())
                .zip(&section_schedules)
            {
                let i = plan.axis.index();
                let (mut value, mut trial) = (None, None);
                for (at, v, k) in sched {
                    if *at <= te + 1e-12 {
                        value = *v;
                        trial = *k;
                    }
                }
                let c = sections::Cycle {
                    t,
                    dt: step_dt,
                    phi,
                    phi_rate: warp / section_period,
                    x: x_now[i],
                    f: state.wrench[i],
                    value,
                    trial,
                    blend_s: params.section_blend_s,
                    seek_m: params.section_seek_m,
                    speed: params.approach_speed,
                    contact_force: params.contact_force,
                };
                let o = run.step(plan, &c, section_last_x[i], section_last_f[i]);
                x_target[i] = o.x;
                xd_target[i] = o.xd;
                xdd_target[i] = o.xdd;
                f_target[i] = o.f;
                section_last_x[i] = o.x;
                section_last_f[i] = o.f;
                if let Some((kind, preset)) = o.controller {
                    ctl.switch_axis(i, kind, preset);
                }
                if let Some((from, to)) = o.switched {
                    let event = if events.len() < events.capacity() {
                        events.push(RunEvent {
                            t,
                            what: sections::switch_text(from, to),
                            detail: None,
                        });
                        Some(events.len() - 1)
                    } else {
                        dropped_events += 1;
                        None
                    };
                    if section_switches.len() < section_switches.capacity() {
                        section_switches.push(sections::SectionSwitch {
                            t,
                            axis: plan.axis,
                            phase: phi,
                            from,
                            to,
                            section: run.current.unwrap_or(0),
                            force: state.wrench[i],
                            event,
                        });
                    }
                }
                section_state[i] = o.state;
                section_index[i] = run.current.map_or(u8::MAX, |k| k.min(254) as u8);
                position_now[i] = matches!(
                    o.state,
                    sections::SectionState::Position
                        | sections::SectionState::Seeking
                        | sections::SectionState::Held
                );
            }
        }
        // Stiffness from the coupled axis' force reference.
        let v_ref = coupled.map_or(0.0, |a| f_target[a.index()]);
        let mut stiffness = Vector6::zeros();
        for a in Axis::ALL {
            stiffness[a.index()] = law.stiffness(a, position_now[a.index()], v_ref);
        }
        let sp = Setpoint {
            pose: Isometry3::from_parts(
                Translation3::new(x_target[0], x_target[1], x_target[2]),
                nalgebra::UnitQuaternion::from_scaled_axis(nalgebra::Vector3::new(
                    x_target[3],
                    x_target[4],
                    x_target[5],
                )) * start_pose.rotation,
            ),
            twist: Vector6::from_row_slice(&xd_target),
            accel: Vector6::from_row_slice(&xdd_target),
            wrench: Vector6::from_row_slice(&f_target),
            stiffness,
        };
        if let Some(issue) = model.update(&state) {
            push_event(&mut events, &mut dropped_events, t, issue.text());
        }
        let input = control_input(&state, &model, t);
        ctl.step(&input, &sp, &mut out);
        if let Some(ev) = out.event.filter(|_| out.event != last_event) {
            push_event(&mut events, &mut dropped_events, t, safety_name(ev));
        }
        last_event = out.event;
        if out.safe_stop {
            safe_stop = true;
        }
        // Record.
        let settled = phase == RunPhase::Execute
            && settle_points
                .iter()
                .all(|p| te < *p || te >= p + params.settling_s);
        let mut f = [0.0; 6];
        f.copy_from_slice(state.wrench.as_slice());
        if !k_step.is_multiple_of(record_every) {
            // decimated (runs longer than MAX_RECORDS cycles)
        } else if samples.len() == samples.capacity() {
            unrecorded += 1;
        } else {
            samples.push(Sample {
                t,
                phase,
                x: x_now,
                x_ref: x_target,
                f,
                f_ref: f_target,
                k: stiffness.into(),
                cmd: out.wrench.into(),
                settled,
                section: section_state,
                section_index,
            });
        }
        cmd.tau = out.tau;
        cmd.wrench = out.wrench;
        if out.safe_stop {
            // Safe stop: the robot holds where it is (its own joint hold),
            // with the controller's damping wrench on top.
            if !cmd.flags.contains(CommandFlags::HOLD) {
                cmd.q = state.q;
            }
            cmd.flags = CommandFlags::HOLD | CommandFlags::JOINT_POSITION;
        } else {
            cmd.q = state.q;
        }
        prev_time = state.time;
        if let Err(e) = stages.robot.cycle(&cmd, &mut state) {
            if let RobotError::SessionClosed(why) = &e {
                // An orderly end by the robot's side (the robot application
                // ended the FRI session): not a fault; the run ends here
                // and reports what it did.
                events.push(RunEvent {
                    t,
                    what: "robot: session ended by the controller",
                    detail: Some(why.clone()),
                });
                break;
            }
            fault = true;
            events.push(RunEvent {
                t,
                what: "robot error",
                detail: Some(e.to_string()),
            });
            break;
        }
        while let Some(ev) = stages.robot.poll_event() {
            let what = match ev.kind {
                RobotEventKind::ContactMade => "robot: contact made",
                RobotEventKind::ContactLost => "robot: contact lost",
                RobotEventKind::HoldEngaged => "robot: hold engaged",
                RobotEventKind::CommandRefused => "robot: command refused",
                RobotEventKind::TorqueSaturated { joint } => {
                    const NAMES: [&str; 8] = [
                        "robot: torque saturated (joint 1)",
                        "robot: torque saturated (joint 2)",
                        "robot: torque saturated (joint 3)",
                        "robot: torque saturated (joint 4)",
                        "robot: torque saturated (joint 5)",
                        "robot: torque saturated (joint 6)",
                        "robot: torque saturated (joint 7)",
                        "robot: torque saturated",
                    ];
                    NAMES[usize::from(joint).min(7)]
                }
                RobotEventKind::JointLimit { joint } => {
                    const NAMES: [&str; 8] = [
                        "robot: joint limit (joint 1)",
                        "robot: joint limit (joint 2)",
                        "robot: joint limit (joint 3)",
                        "robot: joint limit (joint 4)",
                        "robot: joint limit (joint 5)",
                        "robot: joint limit (joint 6)",
                        "robot: joint limit (joint 7)",
                        "robot: joint limit",
                    ];
                    NAMES[usize::from(joint).min(7)]
                }
                RobotEventKind::CommandingStarted => "robot: commanding started",
                RobotEventKind::CommandingStopped => "robot: commanding stopped",
                RobotEventKind::MissedCycles { .. } => "robot: missed cycles",
                RobotEventKind::Quality { .. } => "robot: connection quality changed",
                RobotEventKind::Fault => "robot: fault",
                _ => "robot: event",
            };
            if matches!(ev.kind, RobotEventKind::Fault) {
                fault = true;
            }
            push_event(&mut events, &mut dropped_events, ev.time, what);
        }
        k_step += 1;
        if k_step.is_multiple_of(100) {
            progress((k_step as f64 / total_steps_estimate as f64).min(1.0));
        }
    }
    let _ = stages.robot.stop();
    progress(1.0);

    // Metrics.
    let mut axes = BTreeMap::new();
    let mut growing = false;
    for (axis, d) in &strategy.axes {
        let i = axis.index();
        // (Two passes over the records, no per-run-length allocation.)
        let err_stats = |f: &dyn Fn(&Sample) -> f64| -> Option<(f64, f64, f64, f64)> {
            let n = samples.iter().filter(|s| s.settled).count();
            if n == 0 {
                return None;
            }
            let q = (n / 4).max(1);
            let (mut sum, mut max, mut s1, mut s4) = (0.0, 0.0f64, 0.0, 0.0);
            for (k, smp) in samples.iter().filter(|s| s.settled).enumerate() {
                let e = f(smp);
                sum += e * e;
                max = max.max(e.abs());
                if k < q {
                    s1 += e * e;
                }
                if k >= n - q {
                    s4 += e * e;
                }
            }
            let qf = q as f64;
            Some((
                (sum / n as f64).sqrt(),
                max,
                (s1 / qf).sqrt(),
                (s4 / qf).sqrt(),
            ))
        };
        let (mut prmse, mut pmax, mut frmse, mut fmax) = (None, None, None, None);
        match d.controller {
            ControllerKind::Position => {
                if let Some((r, m, r1, r4)) = err_stats(&|s| s.x_ref[i] - s.x[i]) {
                    prmse = Some(r);
                    pmax = Some(m);
                    growing |= r4 > 2.0 * r1 + 1e-3;
                }
            }
            ControllerKind::Force | ControllerKind::ForceOffset => {
                if let Some((r, m, r1, r4)) = err_stats(&|s| s.f_ref[i] - s.f[i]) {
                    frmse = Some(r);
                    fmax = Some(m);
                    growing |= r4 > 2.0 * r1 + 0.5;
                }
            }
            ControllerKind::Free => {}
        }
        let (lo, hi) = samples
            .iter()
            .filter(|s| s.phase == RunPhase::Execute)
            .fold((f64::INFINITY, f64::NEG_INFINITY), |(a, b), s| {
                (a.min(s.x[i]), b.max(s.x[i]))
            });
        let (mut sections_out, mut ratio) = (Vec::new(), None);
        if let Some(plan) = plans.iter().find(|p| p.axis == *axis) {
            let (per, p, f, r) =
                sections::metrics(plan, &samples, &section_switches, dt * record_every as f64);
            sections_out = per;
            prmse = p;
            frmse = f;
            ratio = r;
        }
        axes.insert(
            *axis,
            AxisExecution {
                controller: d.controller,
                position_rmse: prmse,
                position_max_error: pmax,
                force_rmse: frmse,
                force_max_error: fmax,
                motion_range: if hi >= lo { hi - lo } else { 0.0 },
                sections: sections_out,
                max_switch_force_ratio: ratio,
            },
        );
    }
    let finite = samples
        .iter()
        .all(|s| s.x.iter().chain(&s.f).all(|v| v.is_finite()));
    if growing {
        events.push(RunEvent {
            t: samples.last().map_or(0.0, |s| s.t),
            what: "tracking error grew during execution",
            detail: None,
        });
    }
    if unrecorded > 0 {
        events.push(RunEvent {
            t: samples.last().map_or(0.0, |s| s.t),
            what: "cycles beyond the preallocated records were not recorded",
            detail: Some(format!("{unrecorded} cycles")),
        });
    }
    if dropped_events > 0 {
        events.push(RunEvent {
            t: samples.last().map_or(0.0, |s| s.t),
            what: "further events not recorded",
            detail: Some(format!("{dropped_events} events")),
        });
    }
    Ok(Execution {
        robot: info.name,
        period_s: dt,
        contact_at_s: contact_at,
        execute_from_s: samples
            .iter()
            .find(|s| s.phase == RunPhase::Execute)
            .map_or(0.0, |s| s.t),
        stable: !safe_stop && !fault && finite && !growing,
        safe_stop,
        contact_losses,
        samples,
        axes,
        events,
        primitives,
        params,
        schedule,
        schedule_from,
        record_every,
        start_pose,
        task_frame_in_base: stages.robot.task_frame_in_base(),
        section_plans: plans,
        section_switches,
    })
}

/// Why an execution counts as failed for the command line (a non-zero
/// exit): the safe stop (with the events that caused it), a robot fault or
/// a robot error that ended the run.
/// `None` for a run that ended normally.
pub fn failure(e: &Execution) -> Option<String> {
    let ends = |what: &str| {
        what.starts_with("safe stop") || what == "robot: fault" || what == "robot error"
    };
    if !e.safe_stop && !e.events.iter().any(|ev| ends(ev.what)) {
        return None;
    }
    let why: Vec<String> = e
        .events
        .iter()
        .filter(|ev| ends(ev.what))
        .map(|ev| match &ev.detail {
            Some(d) => format!("{} at t = {:.3} s ({d})", ev.what, ev.t),
            None => format!("{} at t = {:.3} s", ev.what, ev.t),
        })
        .collect();
    Some(if why.is_empty() {
        "the run ended in a safe stop".to_string()
    } else {
        format!("the run failed: {}", why.join("; "))
    })
}

fn opt(v: Option<f64>) -> Value {
    v.map_or(Value::Null, num)
}

/// The `execution` section of `report.json`.
pub fn execution_json(e: &Execution) -> Value {
    let unit = |a: &Axis| {
        if a.is_translational() {
            ("m", "n")
        } else {
            ("rad", "nm")
        }
    };
    let mut axes = serde_json::Map::new();
    for (a, x) in &e.axes {
        let (pu, fu) = unit(a);
        let mut m = serde_json::Map::new();
        m.insert("controller".into(), json!(x.controller.as_str()));
        if x.position_rmse.is_some() {
            m.insert(format!("position_rmse_{pu}"), opt(x.position_rmse));
            m.insert(
                format!("position_max_error_{pu}"),
                opt(x.position_max_error),
            );
        }
        if x.force_rmse.is_some() {
            m.insert(format!("force_rmse_{fu}"), opt(x.force_rmse));
            m.insert(format!("force_max_error_{fu}"), opt(x.force_max_error));
        }
        m.insert(format!("motion_range_{pu}"), num(x.motion_range));
        m.insert("stable".into(), json!(e.stable));
        if !x.sections.is_empty() {
            m.insert(
                "sections".into(),
                Value::Array(
                    x.sections
                        .iter()
                        .map(|s| {
                            let mut o = serde_json::Map::new();
                            o.insert("phase".into(), json!([num(s.phase[0]), num(s.phase[1])]));
                            o.insert("controller".into(), json!(s.controller.as_str()));
                            if s.position_rmse.is_some() {
                                o.insert(format!("position_rmse_{pu}"), opt(s.position_rmse));
                            }
                            if s.force_rmse.is_some() {
                                o.insert(format!("force_rmse_{fu}"), opt(s.force_rmse));
                            }
                            o.insert("samples".into(), json!(s.samples));
                            o.insert("seeking_s".into(), num(s.seeking_s));
                            o.insert("held_s".into(), num(s.held_s));
                            Value::Object(o)
                        })
                        .collect(),
                ),
            );
            m.insert(
                "max_switch_force_ratio".into(),
                opt(x.max_switch_force_ratio),
            );
        }
        axes.insert(a.name().to_string(), Value::Object(m));
    }
    let mut doc = json!({
        "robot": e.robot,
        "period_s": num(e.period_s),
        "duration_s": opt(e.params.duration_s),
        "settling_s": num(e.params.settling_s),
        "contact_at_s": opt(e.contact_at_s),
        "execute_from_s": num(e.execute_from_s),
        "stable": e.stable,
        "safe_stop": e.safe_stop,
        "contact_losses": e.contact_losses,
        "axes": Value::Object(axes),
        "record_every": e.record_every,
        "schedule": e.schedule.iter().zip(&e.schedule_from).map(|((t, a, v), from)| json!({"at_s": num(*t), "axis": a.name(), "force": num(*v), "from": from})).collect::<Vec<_>>(),
        "events": e.events.iter().enumerate().map(|(k, ev)| json!({"t": num(ev.t), "what": ev.what, "detail": ev.detail.clone().or_else(|| section_detail(e, k))})).collect::<Vec<_>>(),
    });
    // Frames (translation m, unit quaternion x y z w, as ROS and Foxglove
    // write them).
    let pose = |p: &Isometry3<f64>| {
        let (t, q) = (p.translation.vector, p.rotation.quaternion());
        json!({"translation": [num(t.x), num(t.y), num(t.z)], "rotation_xyzw": [num(q.i), num(q.j), num(q.k), num(q.w)]})
    };
    doc["start_pose_in_task_frame"] = pose(&e.start_pose);
    if let Some(b) = &e.task_frame_in_base {
        doc["task_frame_in_base"] = pose(b);
    }
    if !e.section_plans.is_empty() {
        doc["section_switches"] = Value::Array(
            e.section_switches
                .iter()
                .map(|s| {
                    json!({
                        "t": num(s.t),
                        "axis": s.axis.name(),
                        "phase": num(s.phase),
                        "section": s.section,
                        "from": s.from.as_str(),
                        "to": s.to.as_str(),
                        "force": num(s.force),
                    })
                })
                .collect(),
        );
    }
    doc
}

/// The details of a section switch's event `k` (axis, phase, states,
/// measured force), made when the report is written: recording the event
/// in the control loop allocates nothing.
pub fn section_detail(e: &Execution, k: usize) -> Option<String> {
    let sw = e.section_switches.iter().find(|s| s.event == Some(k))?;
    Some(format!(
        "axis {} at phase {:.3}: {} → {}, measured {:.2}",
        sw.axis.name(),
        sw.phase,
        sw.from.as_str(),
        sw.to.as_str(),
        sw.force
    ))
}

/// The executed time series as CSV: `t, phase`, then for every axis
/// `<a>, <a>_ref` (pose: m, or rotation vector from the start orientation,
/// rad), `f<a>, f<a>_ref` (measured wrench and reference), `k_<a>`
/// (stiffness) and `cmd_f<a>` (commanded wrench).
pub fn execution_csv(e: &Execution) -> String {
    use std::fmt::Write as _;
    let mut s = String::with_capacity(e.samples.len() * 700);
    s.push_str("t,phase");
    for a in Axis::ALL {
        let _ = write!(
            s,
            ",{0},{0}_ref,{1},{1}_ref,k_{0},cmd_{1}",
            a.motion(),
            a.force()
        );
    }
    s.push('\n');
    // Shortest round-trip numbers (`push_number`): values read back bit
    // for bit, tiny ones in exponent form.
    let num = taskframe_core::recording::push_number;
    for x in &e.samples {
        num(&mut s, x.t);
        s.push(',');
        s.push_str(x.phase.as_str());
        for i in 0..6 {
            for v in [x.x[i], x.x_ref[i], x.f[i], x.f_ref[i], x.k[i], x.cmd[i]] {
                s.push(',');
                num(&mut s, v);
            }
        }
        s.push('\n');
    }
    s
}
