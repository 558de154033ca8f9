//! taskframe-exec: executes a derived strategy on a robot backend and
//! measures how well the robot did (`taskframe run`, method.md §5).
//!
//! [`execute()`] fits the primitives (the `[primitive]` plugin, default
//! `dmp`; a force-offset axis gets a constant switched by the
//! `[run] schedule`, `schedule.rs`), then runs one control
//! loop through named stages, each in its own module:
//! 1. `approach.rs`: position axes move from the robot's
//!    start pose to the primitives' start values along a minimum-jerk
//!    path; every force axis is position-controlled and advances at
//!    `approach_speed` in the direction of its force reference until the
//!    measured force reaches `contact_force` (gentle contact);
//! 2. `contact.rs`: the controller switches to the
//!    strategy's modes and the force references ramp from the contact
//!    force to their values over `ramp_s`; from here on contact losses are
//!    watched;
//! 3. `execute.rs` for `duration_s`: primitives stepped at
//!    the control rate, the stiffness following the law
//!    `K = K_const + k_K |F_ref|` of the coupled axis' force *reference*
//!    (method.md §4), sectioned axes switching ([`sections`]);
//! 4. `settle.rs`: the samples within `settling_s` of the
//!    start of execution and of every schedule change do not count;
//! 5. `report.rs`: per axis RMSE of the settled samples,
//!    stability, events; `report.json`'s `execution`, `timeseries.csv`.
//!
//! The controller gets only what a real robot's client has: the measured
//! state and the robot's (nominal) model (`model.rs`) — Λ as
//! reported, or computed from M and J; a cycle without a valid model keeps
//! the last one and raises an event, and a controller that needs Λ does
//! not start without it (no silent identity). `[run]` parameters have
//! documented ranges ([`RUN_RANGES`], at most [`MAX_CYCLES`] cycles); the
//! records are bounded ([`MAX_RECORDS`]). A safe stop makes the run a
//! failure ([`failure`]).
//!
//! The loop preallocates its records and events (`events.rs`);
//! one control cycle (primitives, controller, robot) allocates nothing
//! (tested over the whole loop).
#![forbid(unsafe_code)]

mod approach;
mod contact;
mod error;
mod events;
mod execute;
mod model;
mod params;
mod reference;
mod report;
mod schedule;
pub mod sections;
mod settle;

use std::collections::BTreeMap;

use nalgebra::{Isometry3, Translation3, Vector6};
use serde::Serialize;
use taskframe_core::control::{AnyController, ControlOutputN, Controller, SafetyEvent, Setpoint};
use taskframe_core::params::PluginParams;
use taskframe_core::pipeline::Analysis;
use taskframe_core::primitive::{FitHints, Primitive, PrimitiveSet};
use taskframe_core::recipe::{merge_errors, Recipe, StageSpec};
use taskframe_core::robot::{
    AnyRobot, CommandFlags, ResizedRobot, RobotBackend, RobotCommandN, RobotError, RobotEventKind,
    RobotStateN, DEFAULT_JOINTS,
};
use taskframe_core::strategy::ControllerKind;
use taskframe_core::{Axis, Error, Result};

pub use error::ExecError;
pub use params::{RunParams, ScheduleEntry, MAX_CYCLES, MAX_DURATION_S, MAX_RECORDS, RUN_RANGES};
pub use report::{execution_csv, execution_json, failure, section_detail};

use approach::{approach_strategy, Approach, ApproachEnd};
use contact::{ContactChange, ContactWatch};
use events::{robot_event_name, safety_name, EventLog};
use execute::{SectionCycle, Sections};
use model::{control_input, ModelInput};
use params::{check_cycles, run_params};
use reference::{pose_coords, restart_all, Around, Targets};
use settle::Settling;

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
    /// The name in `timeseries.csv`.
    pub(crate) fn as_str(self) -> &'static str {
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
    /// The robot's joint count (`RobotInfo::n_joints`: 0 for a Cartesian
    /// robot); `report.json` names it when it is not the default 7.
    pub joints: usize,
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

/// Executes `analysis.strategy` with `stages`; `progress(fraction)` is
/// called about every 100 control cycles.
///
/// The stages: fit the primitives and resolve the schedule, start the
/// robot (a controller that needs Λ does not start without it), then one
/// control loop through approach, contact and execute (each cycle: the
/// stage's targets, stiffness, controller step, record, robot cycle), and
/// the report of the records.
///
/// Joint count: the loop is generic in the robot's joint count `N` and
/// monomorphised per count (docs/architecture.md, "Joint count"). A robot
/// registered as a 7-joint entry that carries an arm of another count
/// ([`taskframe_core::robot::ResizedRobot`]) is taken out here, once
/// ([`RobotBackend::take_resized`]), the controller is rebuilt for it
/// ([`Controller::resized`]), and the run dispatches once to the loop of
/// that count; afterwards the backend goes back into `stages` (a second
/// `execute` runs it again). A 7-joint robot runs the 7-joint loop
/// directly, with the very same arithmetic as before the joint count became
/// a parameter.
pub fn execute(
    analysis: &Analysis,
    stages: &mut ExecutionStages,
    progress: &mut dyn FnMut(f64),
) -> Result<Execution> {
    let Some(mut resized) = stages.robot.take_resized() else {
        return run_loop::<DEFAULT_JOINTS>(
            analysis,
            &*stages.primitive,
            &*stages.controller,
            stages.robot.as_mut(),
            &stages.params,
            progress,
        );
    };
    let joints = resized.joints();
    let result = match stages.controller.resized(joints) {
        None => Err(ExecError::NoJointForm {
            robot: resized.info().name.to_string(),
            joints,
        }
        .into()),
        Some(controller) => {
            let (prim, params) = (&*stages.primitive, &stages.params);
            match (&mut resized, controller) {
                (AnyRobot::Joints6(r), AnyController::Joints6(c)) => {
                    run_loop::<6>(analysis, prim, &*c, r.as_mut(), params, progress)
                }
                (AnyRobot::Joints7(r), AnyController::Joints7(c)) => {
                    run_loop::<7>(analysis, prim, &*c, r.as_mut(), params, progress)
                }
                (AnyRobot::Joints8(r), AnyController::Joints8(c)) => {
                    run_loop::<8>(analysis, prim, &*c, r.as_mut(), params, progress)
                }
                _ => Err(ExecError::JointFormMismatch { joints }.into()),
            }
        }
    };
    // The backend goes back into its shell: `stages` can run again.
    stages.robot = Box::new(ResizedRobot::new(resized));
    result
}

/// The run of [`execute()`] on an `N`-joint robot and controller
/// (monomorphised per joint count; no dispatch on `N` inside the loop).
fn run_loop<const N: usize>(
    analysis: &Analysis,
    primitive: &dyn Primitive,
    controller: &dyn Controller<N>,
    robot: &mut dyn RobotBackend<N>,
    run_params: &RunParams,
    progress: &mut dyn FnMut(f64),
) -> Result<Execution> {
    let strategy = &analysis.strategy;
    let params = run_params.clone();
    let duration = params.duration_s.unwrap_or(20.0);
    let hints = FitHints::from_segmentation(&analysis.segmentation);
    let primitives = primitive.fit_strategy_with(strategy, &hints)?;
    let resolved = schedule::resolve(strategy, &analysis.phase.trials, &params)?;
    let schedule: Vec<(f64, Axis, f64)> =
        resolved.iter().map(|(t, a, v, _)| (*t, *a, *v)).collect();
    let schedule_from: Vec<String> = resolved.into_iter().map(|r| r.3).collect();
    let mut refs = reference::axis_refs(&primitives, primitive, params.time_scale)?;
    let mut sections = Sections::new(
        analysis,
        controller,
        &schedule,
        &schedule_from,
        &params,
        duration,
    )?;

    let info = robot.info();
    let dt = info.period;
    let mut state = RobotStateN::<N>::default();
    robot
        .start(&mut state)
        .map_err(|e| Error::caused("robot", e))?;
    let start_pose = state.pose;
    // The controller's model: a controller that needs Λ does not start on a
    // robot that reports neither Λ nor M, J, nor with a singular model.
    let mut model = ModelInput::<N>::new();
    let first_issue = model.update(&state);
    if controller.needs_cartesian_inertia() {
        if let Some(why) = model::start_problem(&state, first_issue) {
            let _ = robot.stop();
            return Err(ExecError::NoCartesianInertia {
                robot: info.name.to_string(),
                why: why.to_string(),
            }
            .into());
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
    // Preallocated: recording an event never allocates; past the capacity
    // further events are counted only.
    let mut log = EventLog::with_capacity(256 + sections.capacity);
    for ((at, axis, v), from) in schedule.iter().zip(&schedule_from) {
        if from == "number in the recipe" {
            log.push_detail(
                0.0,
                "schedule: a force number typed into the recipe, not a demonstrated trial's level",
                Some(format!("at_s = {at}: {v} N on {}", axis.name())),
            );
        }
    }

    let mut ctl = dyn_clone::clone_box(controller);
    ctl.configure(&approach_strategy(strategy))?;
    let mut out = ControlOutputN::<N>::default();
    // A joint robot gets τ = Jᵀ F_cmd + null-space torque, which carries the
    // whole command (the wrench is filled for information only: with the
    // WRENCH flag too the backend would apply it a second time); a
    // Cartesian robot (no joints) gets the wrench.
    let command_flags = if info.n_joints > 0 {
        CommandFlags::JOINT_TORQUE
    } else {
        CommandFlags::WRENCH
    };
    let mut cmd = RobotCommandN::<N> {
        flags: command_flags,
        ..RobotCommandN::default()
    };
    let law = &strategy.stiffness;
    let coupled = law.variable;
    let position_axes: [bool; 6] = Axis::ALL.map(|a| {
        strategy
            .axes
            .get(&a)
            .is_some_and(|d| d.controller == ControllerKind::Position)
    });
    let settling = Settling::new(&schedule, params.settling_s);
    let mut tg = Targets::default();
    let mut approach = Approach::plan(strategy, &refs, &schedule, x_start);
    let force_axes = approach.force_axes.clone();
    let mut contact = ContactWatch::new();
    let mut contact_at: Option<f64> = None;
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
            let _ = robot.stop();
            return Err(ExecError::ClockStalled { cycles: k_step, t }.into());
        }
        // Stage transitions.
        match phase {
            RunPhase::Approach => match approach.end(t, eps, &state.wrench, &params) {
                Some(ApproachEnd::Contact) => {
                    if !force_axes.is_empty() {
                        contact_at = Some(t);
                        log.push(t, "contact");
                        contact.made(&force_axes, &state.wrench);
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
                Some(ApproachEnd::Timeout) => {
                    let _ = robot.stop();
                    return Err(approach.timeout_error(&params));
                }
                None => {}
            },
            RunPhase::Contact => {
                if contact::done(local, eps, &params) {
                    phase = RunPhase::Execute;
                    phase_t0 = t;
                    restart_all(&mut refs)?;
                    continue;
                }
            }
            RunPhase::Execute => {
                if execute::done(local, eps, duration) {
                    break;
                }
            }
        }

        // Contact loss and recovery on force axes (while the reference
        // pushes with at least twice the contact force).
        if phase != RunPhase::Approach {
            for a in &force_axes {
                let i = a.index();
                let dir = approach.push_dir[i];
                let change = contact.update(
                    i,
                    tg.f[i] * dir,
                    state.wrench[i] * dir,
                    params.contact_force,
                );
                if change == Some(ContactChange::Lost) {
                    // Recovery: the force loop keeps pushing with the
                    // reference (feed-forward and damping: at most
                    // F_d / force_damping toward the surface) with its
                    // wound-up integral cleared.
                    ctl.reset_force_integrator();
                }
                if let Some(c) = change {
                    log.push(t, c.text());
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
        // Playback speed σ(te) (0 → 1 over start_ramp_s).
        let warp = if phase == RunPhase::Execute {
            execute::playback(te, params.start_ramp_s)
        } else {
            (1.0, 0.0)
        };
        let around = Around {
            x_now: &x_now,
            x_goal: &approach.x_goal,
            contact_level: &contact.level,
            strategy,
            schedule: &schedule,
        };
        match phase {
            RunPhase::Approach => approach.targets(local, step_dt, &state.wrench, &params, &mut tg),
            RunPhase::Contact => contact::targets(&refs, local, &params, dt, &around, &mut tg),
            RunPhase::Execute => execute::targets(&mut refs, te, step_dt, warp, &around, &mut tg)?,
        }
        // Sections within the period: the sectioned axes' controllers and
        // references at this phase of the period.
        let mut section_state = [sections::SectionState::None; 6];
        let mut section_index = [u8::MAX; 6];
        let mut position_now = position_axes;
        if phase == RunPhase::Execute && !sections.plans.is_empty() {
            let cycle = SectionCycle {
                t,
                te,
                step_dt,
                warp: warp.0,
                x_now: &x_now,
                wrench: &state.wrench,
            };
            sections.step(
                &cycle,
                &params,
                &mut tg,
                ctl.as_mut(),
                &mut log,
                &mut section_state,
                &mut section_index,
                &mut position_now,
            );
        }
        // Stiffness from the coupled axis' force reference.
        let v_ref = coupled.map_or(0.0, |a| tg.f[a.index()]);
        let mut stiffness = Vector6::zeros();
        for a in Axis::ALL {
            stiffness[a.index()] = law.stiffness(a, position_now[a.index()], v_ref);
        }
        let sp = setpoint(&tg, &start_pose, stiffness);
        if let Some(issue) = model.update(&state) {
            log.push(t, issue.text());
        }
        let input = control_input(&state, &model, t);
        ctl.step(&input, &sp, &mut out);
        if let Some(ev) = out.event.filter(|_| out.event != last_event) {
            log.push(t, safety_name(ev));
        }
        last_event = out.event;
        if out.safe_stop {
            safe_stop = true;
        }
        // Record.
        let settled = settling.settled(phase, te);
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
                x_ref: tg.x,
                f,
                f_ref: tg.f,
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
        if let Err(e) = robot.cycle(&cmd, &mut state) {
            if let RobotError::SessionClosed(why) = &e {
                // An orderly end by the robot's side (the robot application
                // ended the FRI session): not a fault; the run ends here
                // and reports what it did.
                log.push_detail(
                    t,
                    "robot: session ended by the controller",
                    Some(why.clone()),
                );
                break;
            }
            fault = true;
            log.push_detail(t, "robot error", Some(e.to_string()));
            break;
        }
        while let Some(ev) = robot.poll_event() {
            if matches!(ev.kind, RobotEventKind::Fault) {
                fault = true;
            }
            log.push(ev.time, robot_event_name(&ev));
        }
        k_step += 1;
        if k_step.is_multiple_of(100) {
            progress((k_step as f64 / total_steps_estimate as f64).min(1.0));
        }
    }
    let _ = robot.stop();
    progress(1.0);

    // Report.
    let controllers: Vec<(Axis, ControllerKind)> = strategy
        .axes
        .iter()
        .map(|(a, d)| (*a, d.controller))
        .collect();
    let (axes, growing) = report::metrics(
        &controllers,
        &samples,
        &sections.plans,
        &sections.switches,
        dt * record_every as f64,
    );
    let finite = report::finite(&samples);
    report::closing_events(&mut log, &samples, growing, unrecorded);
    Ok(Execution {
        robot: info.name,
        joints: info.n_joints,
        period_s: dt,
        contact_at_s: contact_at,
        execute_from_s: samples
            .iter()
            .find(|s| s.phase == RunPhase::Execute)
            .map_or(0.0, |s| s.t),
        stable: !safe_stop && !fault && finite && !growing,
        safe_stop,
        contact_losses: contact.losses,
        samples,
        axes,
        events: log.events,
        primitives,
        params,
        schedule,
        schedule_from,
        record_every,
        start_pose,
        task_frame_in_base: robot.task_frame_in_base(),
        section_plans: sections.plans,
        section_switches: sections.switches,
    })
}

/// The controller's setpoint from the targets: the pose with its rotation
/// vector applied to the start orientation, and the stiffness.
fn setpoint(tg: &Targets, start_pose: &Isometry3<f64>, stiffness: Vector6<f64>) -> Setpoint {
    Setpoint {
        pose: Isometry3::from_parts(
            Translation3::new(tg.x[0], tg.x[1], tg.x[2]),
            nalgebra::UnitQuaternion::from_scaled_axis(nalgebra::Vector3::new(
                tg.x[3], tg.x[4], tg.x[5],
            )) * start_pose.rotation,
        ),
        twist: Vector6::from_row_slice(&tg.xd),
        accel: Vector6::from_row_slice(&tg.xdd),
        wrench: Vector6::from_row_slice(&tg.f),
        stiffness,
    }
}
