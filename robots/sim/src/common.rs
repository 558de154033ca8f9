//! Shared pieces of the simulated backends: seeded sensor noise, frames
//! from recipe parameters, the `[environment]` table, Cartesian impedance.

use nalgebra::{Isometry3, Matrix6, Translation3, UnitQuaternion, Vector6};
use taskframe_core::params::PluginParams;
use taskframe_core::plugin::BuildContext;
use taskframe_core::registry::Registry;
use taskframe_core::robot::{
    ContactEnvironment, EventQueue, RobotCommandN, RobotError, RobotEventKind,
};
use taskframe_core::RecipeError;

/// The seeded Gaussian noise source of the simulated backends (SplitMix64
/// uniforms, Box–Muller normals; bit-reproducible, allocation-free). It
/// lives in `taskframe-numeric` with the demonstrator's PRNGs, so the
/// project has its generators in one documented module.
pub use taskframe_numeric::rng::Noise;

/// An isometry from a translation `xyz` (m) and roll-pitch-yaw `rpy` (rad,
/// R = Rz(yaw) Ry(pitch) Rx(roll), the URDF convention).
pub fn isometry(xyz: [f64; 3], rpy: [f64; 3]) -> Isometry3<f64> {
    Isometry3::from_parts(
        Translation3::new(xyz[0], xyz[1], xyz[2]),
        UnitQuaternion::from_euler_angles(rpy[0], rpy[1], rpy[2]),
    )
}

/// Checks that every number of `v` is finite, else an error at `key`.
pub fn finite(params: &PluginParams, key: &str, v: &[f64]) -> Result<(), RecipeError> {
    if v.iter().all(|x| x.is_finite()) {
        Ok(())
    } else {
        Err(params.error(key, format!("`{key}` must contain finite numbers only")))
    }
}

/// The documented ranges of a simulated robot's `period_s` (1e-5 to 0.1 s)
/// and `duration_s` (at most a day), errors naming the key.
pub fn period_and_duration(
    params: &PluginParams,
    period_s: f64,
    duration_s: f64,
) -> Result<(), RecipeError> {
    if !(1e-5..=0.1).contains(&period_s) {
        return Err(params.error(
            "period_s",
            format!("`period_s` = {period_s} s: expected 1e-5 to 0.1 s"),
        ));
    }
    if duration_s > 86_400.0 {
        return Err(params.error(
            "duration_s",
            format!("`duration_s` = {duration_s} s: expected at most 86400 s (a day)"),
        ));
    }
    Ok(())
}

/// Checks `v ≥ 0` (or `> 0` when `!zero_ok`) for every entry.
pub fn non_negative(
    params: &PluginParams,
    key: &str,
    v: &[f64],
    zero_ok: bool,
) -> Result<(), RecipeError> {
    if v.iter()
        .all(|x| x.is_finite() && (*x > 0.0 || (zero_ok && *x == 0.0)))
    {
        Ok(())
    } else {
        Err(params.error(
            key,
            format!(
                "`{key}` must be finite and {} 0",
                if zero_ok { "≥" } else { ">" }
            ),
        ))
    }
}

/// Builds the contact environment of a simulated robot from the recipe's
/// `[environment]` table (`plugin = "plane" | "beam" | "material" | "free"`,
/// default `plane`, then that plugin's parameters).
pub fn environment_from_recipe(
    robot: &PluginParams,
    ctx: &BuildContext,
) -> Result<Box<dyn ContactEnvironment>, RecipeError> {
    let mut params = PluginParams::empty(&["environment"]);
    params.source = robot.source.clone();
    let mut name = "plane".to_string();
    if let Some(src) = &robot.source {
        if let Ok(t) = src.text.parse::<toml::Table>() {
            if let Some(toml::Value::Table(env)) = t.get("environment") {
                match env.get("plugin") {
                    Some(toml::Value::String(s)) => name = s.clone(),
                    Some(_) => {
                        return Err(params
                            .error("plugin", "`plugin` must be a string naming an environment"))
                    }
                    None => {}
                }
                let mut table = env.clone();
                table.remove("plugin");
                params.table = table;
            }
        }
    }
    Registry::<dyn ContactEnvironment>::get().build(&name, &params, ctx)
}

/// Pose error `[p_d − p; rotvec(R_d Rᵀ)]` (moved to `taskframe-core`, which
/// robot clients share; re-exported here).
pub use taskframe_core::robot::pose_error;

/// Cartesian impedance wrench of
/// [`CARTESIAN_IMPEDANCE`](taskframe_core::robot::CommandFlags::CARTESIAN_IMPEDANCE):
/// W_i = K_i e_i + D_i (ẋ_d,i − ẋ_i), D_i = 2 ζ_i √(K_i Λ_ii), plus the
/// commanded wrench. Returns the total wrench the robot applies to the tool
/// (task frame): [`RobotCommandN::cartesian_wrench`] (moved to
/// `taskframe-core`, where a robot client finds it without the simulation;
/// kept here for this crate's callers).
pub fn command_wrench<const N: usize>(
    cmd: &RobotCommandN<N>,
    pose: &Isometry3<f64>,
    twist: &Vector6<f64>,
    lambda: &Matrix6<f64>,
) -> Vector6<f64> {
    cmd.cartesian_wrench(pose, twist, lambda)
}

/// The hold law: a critically damped Cartesian spring to `anchor`,
/// W = K e − 2 √(K Λ_ii) ẋ per axis with the given stiffnesses
/// (translational, rotational).
pub fn hold_wrench(
    anchor: &Isometry3<f64>,
    pose: &Isometry3<f64>,
    twist: &Vector6<f64>,
    lambda: &Matrix6<f64>,
    k_lin: f64,
    k_rot: f64,
) -> Vector6<f64> {
    let e = pose_error(anchor, pose);
    let mut w = Vector6::zeros();
    for i in 0..6 {
        let k = if i < 3 { k_lin } else { k_rot };
        let d = 2.0 * (k * lambda[(i, i)].max(0.0)).sqrt();
        w[i] = k * e[i] - d * twist[i];
    }
    w
}

/// Records a change of contact (`now` against the last known `state`) as a
/// `ContactMade` / `ContactLost` event at `time`, and updates `state`.
pub fn note_contact(events: &mut EventQueue, time: f64, state: &mut bool, now: bool) {
    if now != *state {
        events.push(
            time,
            if now {
                RobotEventKind::ContactMade
            } else {
                RobotEventKind::ContactLost
            },
        );
        *state = now;
    }
}

/// The result of a cycle: a refused command is reported after the cycle's
/// state was read (the robot held instead).
pub fn cycle_result(refused: bool) -> Result<(), RobotError> {
    if refused {
        Err(RobotError::InvalidCommand(
            "non-finite or negative number in the command",
        ))
    } else {
        Ok(())
    }
}

/// The cycle bookkeeping both simulated backends share (`sim-lwr`,
/// `sim-point-mass`): whether the backend runs, its clock (t = k T, from
/// the cycle count, so no drift), whether it holds, the contact state, and
/// the event queue. [`Cycles::begin`] and [`Cycles::end`] are the two ends
/// of every `write_command`; the backends differ only in what they step in
/// between.
#[derive(Debug, Clone, Default)]
pub struct Cycles {
    /// Events for `poll_event`.
    pub events: EventQueue,
    /// `start` was called and the state has not diverged.
    pub started: bool,
    /// Robot time, s: `cycle · period_s`.
    pub time: f64,
    /// Cycles run since `start`.
    pub cycle: u64,
    /// The hold law is active (HOLD commanded, or a command refused).
    pub holding: bool,
    /// The tool touches the environment (for `ContactMade` / `ContactLost`).
    pub in_contact: bool,
}

/// What [`Cycles::begin`] found about the cycle's command.
#[derive(Debug, Clone, Copy, PartialEq, Eq)]
pub struct CycleStart {
    /// The command was not finite: refused, and the robot holds.
    pub refused: bool,
    /// The hold was engaged at this cycle: the caller anchors it at the
    /// current state.
    pub engaged: bool,
}

impl Cycles {
    /// Back to time 0, not holding, no events, with the contact state
    /// `in_contact` (not started: [`Cycles::started`] is set by `start`).
    pub fn reset(&mut self, in_contact: bool) {
        self.time = 0.0;
        self.cycle = 0;
        self.holding = false;
        self.events.clear();
        self.in_contact = in_contact;
    }

    /// `start`: running, with the `CommandingStarted` event at t = 0.
    pub fn start(&mut self) {
        self.started = true;
        self.events.push(0.0, RobotEventKind::CommandingStarted);
    }

    /// `read_state` and `write_command` before `start` are
    /// [`RobotError::NotStarted`] of backend `name`.
    pub fn require_started(&self, name: &'static str) -> Result<(), RobotError> {
        if self.started {
            Ok(())
        } else {
            Err(RobotError::NotStarted(name))
        }
    }

    /// The start of `write_command`: a command that is not finite is
    /// refused (`CommandRefused`) and held; HOLD or a refusal engages the
    /// hold (`HoldEngaged`, once, at the current time).
    pub fn begin(
        &mut self,
        name: &'static str,
        command_finite: bool,
        hold_flag: bool,
    ) -> Result<CycleStart, RobotError> {
        self.require_started(name)?;
        let refused = !command_finite;
        let hold = refused || hold_flag;
        let engaged = hold && !self.holding;
        if engaged {
            self.events.push(self.time, RobotEventKind::HoldEngaged);
        }
        if refused {
            self.events.push(self.time, RobotEventKind::CommandRefused);
        }
        self.holding = hold;
        Ok(CycleStart { refused, engaged })
    }

    /// After the cycle's substeps: the clock advances one period
    /// (t = k T); a state that is not finite stops the backend with
    /// [`RobotError::Diverged`] naming `what`.
    pub fn advance(
        &mut self,
        period_s: f64,
        state_finite: bool,
        what: &'static str,
    ) -> Result<(), RobotError> {
        self.cycle += 1;
        self.time = self.cycle as f64 * period_s;
        if !state_finite {
            self.started = false;
            return Err(RobotError::Diverged {
                time: self.time,
                what,
            });
        }
        Ok(())
    }

    /// The end of `write_command`: the contact change as an event, then the
    /// cycle's result ([`cycle_result`]).
    pub fn end(&mut self, in_contact: bool, start: CycleStart) -> Result<(), RobotError> {
        note_contact(
            &mut self.events,
            self.time,
            &mut self.in_contact,
            in_contact,
        );
        cycle_result(start.refused)
    }
}

#[cfg(test)]
mod cycles_tests {
    use super::*;

    fn kinds(c: &mut Cycles) -> Vec<(f64, RobotEventKind)> {
        std::iter::from_fn(|| c.events.pop().map(|e| (e.time, e.kind))).collect()
    }

    #[test]
    fn a_cycle_before_start_is_refused_and_the_clock_does_not_drift() {
        let mut c = Cycles::default();
        assert!(matches!(
            c.begin("sim", true, false),
            Err(RobotError::NotStarted("sim"))
        ));
        c.start();
        for _ in 0..1000 {
            let s = c.begin("sim", true, false).unwrap();
            c.advance(0.001, true, "state").unwrap();
            c.end(false, s).unwrap();
        }
        // 1000 · 0.001 exactly as the product, not a running sum.
        assert_eq!(c.time, 1000.0 * 0.001);
        assert_eq!(c.cycle, 1000);
        assert_eq!(kinds(&mut c), [(0.0, RobotEventKind::CommandingStarted)]);
    }

    #[test]
    fn refusal_holds_once_and_contact_changes_are_events() {
        let mut c = Cycles::default();
        c.start();
        let _ = kinds(&mut c);
        let s = c.begin("sim", false, false).unwrap();
        assert_eq!(
            s,
            CycleStart {
                refused: true,
                engaged: true
            }
        );
        c.advance(0.5, true, "state").unwrap();
        assert!(matches!(c.end(true, s), Err(RobotError::InvalidCommand(_))));
        // Still holding: HOLD engages nothing new.
        let s = c.begin("sim", true, true).unwrap();
        assert_eq!(
            s,
            CycleStart {
                refused: false,
                engaged: false
            }
        );
        c.advance(0.5, true, "state").unwrap();
        c.end(false, s).unwrap();
        assert_eq!(
            kinds(&mut c),
            [
                (0.0, RobotEventKind::HoldEngaged),
                (0.0, RobotEventKind::CommandRefused),
                (0.5, RobotEventKind::ContactMade),
                (1.0, RobotEventKind::ContactLost),
            ]
        );
    }

    #[test]
    fn a_diverged_state_stops_the_backend() {
        let mut c = Cycles::default();
        c.start();
        let s = c.begin("sim", true, false).unwrap();
        assert!(matches!(
            c.advance(0.002, false, "joint state"),
            Err(RobotError::Diverged { what: "joint state", time }) if time == 0.002
        ));
        let _ = s;
        assert!(!c.started);
        assert!(c.begin("sim", true, false).is_err());
    }
}
