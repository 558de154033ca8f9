//! Robot backends (stage `[robot]`) and contact environments (stage
//! `[environment]`).
//!
//! A [`RobotBackend`] is anything that executes a control loop: a simulation
//! that advances its own time (`sim-lwr`, `sim-point-mass`) or a real robot
//! over a network whose every cycle is paced by the robot's messages
//! (`kuka-fri`). Both have the same shape:
//!
//! ```text
//! backend.start(&mut state)?;                 // connect / reset, first state
//! while running {
//!     controller.step(&state, &mut command);  // no allocation
//!     backend.cycle(&command, &mut state)?;   // apply for one period, next state
//!     while let Some(e) = backend.poll_event() { /* report */ }
//! }
//! backend.stop()?;
//! ```
//!
//! All per-cycle data are fixed-size ([`RobotState`], [`RobotCommand`]:
//! nalgebra `Vector6`, `Isometry3`, 7-joint vectors) and written into
//! caller-provided storage, so a cycle allocates nothing.
//!
//! **Frames and signs.** Cartesian quantities are in the *task frame* (the
//! frame of the strategy's axes x, y, z, rx, ry, rz), about the tool centre
//! point (TCP). Twists are `[v; ω]` (linear velocity of the TCP, angular
//! velocity), wrenches `[F; M]` (force, moment about the TCP). A *measured*
//! wrench is the wrench the tool exerts **on the environment** (the sign of
//! the recordings, method.md §1); a *commanded* wrench is the wrench the robot
//! applies **to the tool**, so at static equilibrium against an environment
//! the measured wrench equals the commanded one. A [`ContactEnvironment`]
//! returns the wrench the environment exerts **on the tool** (the negative of
//! the measured one).

use nalgebra::{Isometry3, Matrix6, SMatrix, SVector, Vector6};

use crate::registry::{listing, StageListing};

/// The largest number of joints a backend may have (the LWR 4+ and the iiwa
/// have 7); joint vectors are fixed at this size and entries at and beyond
/// [`RobotState::n_joints`] are zero.
pub const MAX_JOINTS: usize = 7;

/// A joint-space vector (rad, rad/s or N·m), fixed size [`MAX_JOINTS`].
pub type JointVector = SVector<f64, MAX_JOINTS>;

/// A joint-space matrix (the joint inertia M(q), kg·m²).
pub type JointMatrix = SMatrix<f64, MAX_JOINTS, MAX_JOINTS>;

/// A geometric Jacobian of the TCP in task-frame axes: `twist = J q̇`
/// (rows v then ω), 6 × [`MAX_JOINTS`].
pub type TaskJacobian = SMatrix<f64, 6, MAX_JOINTS>;

/// Which fields of a [`RobotState`] are valid this cycle (bit set).
#[derive(Debug, Clone, Copy, Default, PartialEq, Eq, Hash)]
pub struct StateFlags(pub u32);

impl StateFlags {
    /// No field beyond time and the Cartesian pose/twist.
    pub const NONE: StateFlags = StateFlags(0);
    /// `q`, `qd` are measured.
    pub const JOINTS: StateFlags = StateFlags(1);
    /// `tau_measured` is measured (joint torque sensors).
    pub const JOINT_TORQUE: StateFlags = StateFlags(1 << 1);
    /// `tau_external` is an estimate of the external joint torques.
    pub const EXTERNAL_TORQUE: StateFlags = StateFlags(1 << 2);
    /// `wrench` is measured by a force/torque sensor (or estimated).
    pub const WRENCH: StateFlags = StateFlags(1 << 3);
    /// `jacobian` and `mass_matrix` hold the robot model at this state.
    pub const MODEL: StateFlags = StateFlags(1 << 4);
    /// `cartesian_inertia` holds Λ(q) at this state.
    pub const CARTESIAN_INERTIA: StateFlags = StateFlags(1 << 5);
    /// Commands are applied (FRI: session COMMANDING_ACTIVE; a simulation:
    /// always after `start`). Without it the robot ignores motion commands.
    pub const COMMANDING: StateFlags = StateFlags(1 << 6);
    /// At least one joint is at (or was pushed against) a position limit.
    pub const AT_LIMIT: StateFlags = StateFlags(1 << 7);
    /// The backend holds the robot by itself (after [`CommandFlags::HOLD`],
    /// a fault, or a lost connection); commands other than `HOLD` are not
    /// applied until the condition clears.
    pub const HOLDING: StateFlags = StateFlags(1 << 8);
    /// A fault (safety stop, drives off, error state): stop the task.
    pub const FAULT: StateFlags = StateFlags(1 << 9);
    /// The robot compensates gravity (of arm and configured tool) itself.
    pub const GRAVITY_COMPENSATED: StateFlags = StateFlags(1 << 10);
    /// Simulation only: the tool touches the environment (ground truth).
    pub const CONTACT: StateFlags = StateFlags(1 << 11);

    /// `true` when every bit of `other` is set.
    pub fn contains(self, other: StateFlags) -> bool {
        self.0 & other.0 == other.0
    }
    /// Sets or clears the bits of `other`.
    pub fn set(&mut self, other: StateFlags, on: bool) {
        if on {
            self.0 |= other.0;
        } else {
            self.0 &= !other.0;
        }
    }
}

impl std::ops::BitOr for StateFlags {
    type Output = StateFlags;
    fn bitor(self, rhs: StateFlags) -> StateFlags {
        StateFlags(self.0 | rhs.0)
    }
}

/// What a robot reports each cycle; filled by [`RobotBackend::read_state`]
/// into storage the caller owns.
#[derive(Debug, Clone, Copy, PartialEq)]
pub struct RobotState {
    /// Time on the robot's clock since [`RobotBackend::start`], s.
    pub time: f64,
    /// Cycles completed since start.
    pub cycle: u64,
    /// The control period of this cycle, s (FRI: send period × receive
    /// multiplier).
    pub period: f64,
    /// Number of joints (0 for a Cartesian robot such as `sim-point-mass`).
    pub n_joints: usize,
    /// Measured joint positions, rad.
    pub q: JointVector,
    /// Joint velocities, rad/s (measured, or differentiated by the backend).
    pub qd: JointVector,
    /// Measured joint torques, N·m (valid with [`StateFlags::JOINT_TORQUE`]).
    pub tau_measured: JointVector,
    /// Estimated external joint torques, N·m (with
    /// [`StateFlags::EXTERNAL_TORQUE`]).
    pub tau_external: JointVector,
    /// Pose of the TCP in the task frame.
    pub pose: Isometry3<f64>,
    /// Twist `[v; ω]` of the TCP in task-frame axes, m/s and rad/s.
    pub twist: Vector6<f64>,
    /// Wrench `[F; M]` the tool exerts on the environment, measured at the
    /// F/T sensor and referred to the TCP, task-frame axes, N and N·m (with
    /// [`StateFlags::WRENCH`]).
    pub wrench: Vector6<f64>,
    /// Geometric Jacobian of the TCP in task-frame axes (with
    /// [`StateFlags::MODEL`]); columns beyond `n_joints` are zero.
    pub jacobian: TaskJacobian,
    /// Joint-space inertia M(q), kg·m² (with [`StateFlags::MODEL`]);
    /// entries beyond `n_joints` are zero.
    pub mass_matrix: JointMatrix,
    /// Cartesian inertia of the TCP in task-frame axes,
    /// Λ = (J M⁻¹ Jᵀ)⁻¹ (with [`StateFlags::CARTESIAN_INERTIA`]; a damped
    /// inverse near singularities, see the backend's docs).
    pub cartesian_inertia: Matrix6<f64>,
    /// Which fields are valid, and the robot's condition.
    pub flags: StateFlags,
}

impl Default for RobotState {
    fn default() -> Self {
        RobotState {
            time: 0.0,
            cycle: 0,
            period: 0.001,
            n_joints: 0,
            q: JointVector::zeros(),
            qd: JointVector::zeros(),
            tau_measured: JointVector::zeros(),
            tau_external: JointVector::zeros(),
            pose: Isometry3::identity(),
            twist: Vector6::zeros(),
            wrench: Vector6::zeros(),
            jacobian: TaskJacobian::zeros(),
            mass_matrix: JointMatrix::zeros(),
            cartesian_inertia: Matrix6::zeros(),
            flags: StateFlags::NONE,
        }
    }
}

/// Which parts of a [`RobotCommand`] are to be applied (bit set). The
/// commanded joint torque is the sum of the selected terms, on top of the
/// robot's own gravity compensation:
///
/// τ = τ_overlay + Jᵀ (W + W_imp) + K_j (q_cmd − q) − D_j q̇
///
/// where `W` is the commanded wrench, `W_imp` the Cartesian impedance
/// wrench (if selected) and the joint-impedance term is present when the
/// backend runs a joint impedance around `q` (FRI joint-impedance mode; in
/// simulation with a non-zero joint stiffness parameter).
#[derive(Debug, Clone, Copy, Default, PartialEq, Eq, Hash)]
pub struct CommandFlags(pub u32);

impl CommandFlags {
    /// Nothing: the robot only compensates gravity (it floats).
    pub const NONE: CommandFlags = CommandFlags(0);
    /// Apply `tau` as a joint-torque overlay.
    pub const JOINT_TORQUE: CommandFlags = CommandFlags(1);
    /// Apply `wrench` at the TCP (task-frame axes): τ += Jᵀ W.
    pub const WRENCH: CommandFlags = CommandFlags(1 << 1);
    /// `q` is valid: the joint set point (always sent on FRI; the set point
    /// of the robot's joint impedance, if it has one).
    pub const JOINT_POSITION: CommandFlags = CommandFlags(1 << 2);
    /// Cartesian impedance around `pose` with `stiffness` and
    /// `damping_ratio` run by the robot (FRI 1.x Cartesian impedance mode):
    /// W_imp,i = K_i e_i − 2 ζ_i √(K_i Λ_ii) ẋ_i per task axis i, e the pose
    /// error (position; rotation vector of R_d Rᵀ).
    pub const CARTESIAN_IMPEDANCE: CommandFlags = CommandFlags(1 << 3);
    /// Hold: the backend stops and holds the current pose by itself (safe
    /// stop, hold with damping); every other field is ignored.
    pub const HOLD: CommandFlags = CommandFlags(1 << 4);

    /// `true` when every bit of `other` is set.
    pub fn contains(self, other: CommandFlags) -> bool {
        self.0 & other.0 == other.0
    }
    /// Sets or clears the bits of `other`.
    pub fn set(&mut self, other: CommandFlags, on: bool) {
        if on {
            self.0 |= other.0;
        } else {
            self.0 &= !other.0;
        }
    }
}

impl std::ops::BitOr for CommandFlags {
    type Output = CommandFlags;
    fn bitor(self, rhs: CommandFlags) -> CommandFlags {
        CommandFlags(self.0 | rhs.0)
    }
}

/// What the controller asks of the robot for one cycle.
#[derive(Debug, Clone, Copy, PartialEq)]
pub struct RobotCommand {
    /// Which fields to apply.
    pub flags: CommandFlags,
    /// Joint-torque overlay, N·m (with [`CommandFlags::JOINT_TORQUE`]).
    pub tau: JointVector,
    /// Wrench `[F; M]` the robot applies to the tool at the TCP, task-frame
    /// axes (with [`CommandFlags::WRENCH`]).
    pub wrench: Vector6<f64>,
    /// Joint set point, rad (with [`CommandFlags::JOINT_POSITION`]).
    pub q: JointVector,
    /// Desired TCP pose in the task frame (with
    /// [`CommandFlags::CARTESIAN_IMPEDANCE`]).
    pub pose: Isometry3<f64>,
    /// Desired TCP twist in task-frame axes (impedance damping acts on
    /// `twist_desired − twist`).
    pub twist: Vector6<f64>,
    /// Cartesian stiffness per task axis, N/m and N·m/rad (≥ 0).
    pub stiffness: Vector6<f64>,
    /// Damping ratio per task axis (≥ 0), ζ of
    /// [`CommandFlags::CARTESIAN_IMPEDANCE`]: D_i = 2 ζ_i √(K_i Λ_ii), so a
    /// zero stiffness gives zero damping (put damping of a free axis into
    /// `wrench`).
    pub damping_ratio: Vector6<f64>,
}

impl Default for RobotCommand {
    fn default() -> Self {
        RobotCommand {
            flags: CommandFlags::NONE,
            tau: JointVector::zeros(),
            wrench: Vector6::zeros(),
            q: JointVector::zeros(),
            pose: Isometry3::identity(),
            twist: Vector6::zeros(),
            stiffness: Vector6::zeros(),
            damping_ratio: Vector6::zeros(),
        }
    }
}

impl RobotCommand {
    /// `true` when every number the flags select is finite (a backend must
    /// refuse a command for which this is false).
    pub fn is_finite(&self) -> bool {
        let f = self.flags;
        (!f.contains(CommandFlags::JOINT_TORQUE) || self.tau.iter().all(|v| v.is_finite()))
            && (!f.contains(CommandFlags::WRENCH) || self.wrench.iter().all(|v| v.is_finite()))
            && (!f.contains(CommandFlags::JOINT_POSITION) || self.q.iter().all(|v| v.is_finite()))
            && (!f.contains(CommandFlags::CARTESIAN_IMPEDANCE)
                || (self.pose.translation.vector.iter().all(|v| v.is_finite())
                    && self.pose.rotation.coords.iter().all(|v| v.is_finite())
                    && self.twist.iter().all(|v| v.is_finite())
                    && self.stiffness.iter().all(|v| v.is_finite() && *v >= 0.0)
                    && self
                        .damping_ratio
                        .iter()
                        .all(|v| v.is_finite() && *v >= 0.0)))
    }
}

/// Static facts about a backend.
#[derive(Debug, Clone, Copy, PartialEq)]
pub struct RobotInfo {
    /// The plugin name (`sim-lwr`).
    pub name: &'static str,
    /// Number of joints (0 for a Cartesian robot).
    pub n_joints: usize,
    /// Nominal control period, s.
    pub period: f64,
    /// `true` for a simulation (time advanced by the backend).
    pub simulated: bool,
    /// Lower joint position limits, rad.
    pub q_min: JointVector,
    /// Upper joint position limits, rad.
    pub q_max: JointVector,
    /// Joint velocity limits, rad/s.
    pub qd_max: JointVector,
    /// Joint torque limits, N·m.
    pub tau_max: JointVector,
}

/// Something that happened in the backend, for the run's report.
#[derive(Debug, Clone, Copy, PartialEq)]
pub struct RobotEvent {
    /// Robot time, s.
    pub time: f64,
    /// What happened.
    pub kind: RobotEventKind,
}

/// The kinds of [`RobotEvent`] (fixed size: no allocation when raised).
#[derive(Debug, Clone, Copy, PartialEq, Eq)]
#[non_exhaustive]
pub enum RobotEventKind {
    /// Joint `joint` (0-based) reached a position limit.
    JointLimit {
        /// Joint index.
        joint: u8,
    },
    /// The tool touched the environment (simulation ground truth).
    ContactMade,
    /// The tool left the environment (simulation ground truth).
    ContactLost,
    /// The robot started applying commands.
    CommandingStarted,
    /// The robot stopped applying commands (FRI: back to monitoring).
    CommandingStopped,
    /// The backend holds the robot by itself.
    HoldEngaged,
    /// A command with a non-finite number was refused (the backend held).
    CommandRefused,
    /// `count` cycles were missed or late (network backends).
    MissedCycles {
        /// How many.
        count: u32,
    },
    /// Connection quality changed (FRI: 0 poor … 3 excellent).
    Quality {
        /// The new quality.
        level: u8,
    },
    /// A torque was saturated at its limit.
    TorqueSaturated {
        /// Joint index.
        joint: u8,
    },
    /// A fault: the task must stop.
    Fault,
}

/// A fixed-capacity FIFO of events a backend can raise without allocating;
/// when full the oldest event is dropped and counted.
#[derive(Debug, Clone)]
pub struct EventQueue {
    buf: [Option<RobotEvent>; EventQueue::CAPACITY],
    head: usize,
    len: usize,
    dropped: u64,
}

impl Default for EventQueue {
    fn default() -> Self {
        EventQueue {
            buf: [None; EventQueue::CAPACITY],
            head: 0,
            len: 0,
            dropped: 0,
        }
    }
}

impl EventQueue {
    /// Capacity.
    pub const CAPACITY: usize = 64;

    /// Appends an event (drops the oldest when full).
    pub fn push(&mut self, time: f64, kind: RobotEventKind) {
        if self.len == Self::CAPACITY {
            self.head = (self.head + 1) % Self::CAPACITY;
            self.len -= 1;
            self.dropped += 1;
        }
        let i = (self.head + self.len) % Self::CAPACITY;
        self.buf[i] = Some(RobotEvent { time, kind });
        self.len += 1;
    }
    /// Removes the oldest event.
    pub fn pop(&mut self) -> Option<RobotEvent> {
        if self.len == 0 {
            return None;
        }
        let e = self.buf[self.head].take();
        self.head = (self.head + 1) % Self::CAPACITY;
        self.len -= 1;
        e
    }
    /// Number of queued events.
    pub fn len(&self) -> usize {
        self.len
    }
    /// `true` when empty.
    pub fn is_empty(&self) -> bool {
        self.len == 0
    }
    /// Events dropped because the queue was full.
    pub fn dropped(&self) -> u64 {
        self.dropped
    }
    /// Empties the queue.
    pub fn clear(&mut self) {
        *self = EventQueue::default();
    }
}

/// An error of a robot backend.
#[derive(Debug, Clone, PartialEq, thiserror::Error)]
#[non_exhaustive]
pub enum RobotError {
    /// `start` was not called (or `stop` was).
    #[error("robot `{0}` is not started")]
    NotStarted(&'static str),
    /// The connection failed or timed out.
    #[error("robot connection: {0}")]
    Connection(String),
    /// The robot reported a fault (safety stop, drives off).
    #[error("robot fault: {0}")]
    Fault(String),
    /// A command was refused (non-finite number, out of range); the robot
    /// holds.
    #[error("command refused: {0}")]
    InvalidCommand(&'static str),
    /// The controller ended the session in order (FRI: a message in IDLE,
    /// sent when the robot application ends the FRI session). Not a fault:
    /// a run that meets it ends cleanly with what it did so far.
    #[error("the controller ended the session: {0}")]
    SessionClosed(String),
    /// The simulation diverged (non-finite state).
    #[error("simulation diverged at t = {time} s: {what}")]
    Diverged {
        /// Simulation time, s.
        time: f64,
        /// What became non-finite.
        what: &'static str,
    },
}

/// Simulation ground truth that a real robot cannot report (for tests and
/// the run's stability check).
#[derive(Debug, Clone, Copy, Default, PartialEq)]
pub struct GroundTruth {
    /// Noise-free contact wrench the tool exerts on the environment,
    /// task frame, about the TCP.
    pub contact_wrench: Vector6<f64>,
    /// Kinetic energy of the robot, J (½ q̇ᵀ M q̇, or ½ vᵀ M v).
    pub kinetic_energy: f64,
    /// Potential energy of gravity (0 when compensated or off), J.
    pub gravity_energy: f64,
    /// Energy stored in the compliant contact, J.
    pub contact_energy: f64,
    /// Environment progress (depth of the hole or kerf, m).
    pub progress: f64,
    /// Energy dissipated by joint/Cartesian friction since start, J.
    pub dissipated: f64,
}

/// A robot that executes a control loop: a simulation (time advanced by the
/// backend) or a real robot over a network (each cycle paced by the robot).
///
/// # Implementation
/// - [`start`](Self::start) resets a simulation to its start pose (or
///   connects and waits for the robot's first message) and writes the first
///   state; it may allocate and block.
/// - [`read_state`](Self::read_state) writes the state of the current cycle
///   into `state`: a simulation copies its state (time does not advance); a
///   network robot blocks until the robot's next message (the robot paces
///   the loop) and decodes it. Set [`RobotState::flags`] to say which fields
///   are valid; Cartesian fields are always valid, in the task frame and
///   with the signs of the module docs. Never write NaN: a non-finite
///   measurement is a [`RobotError`].
/// - [`write_command`](Self::write_command) applies `command` for one
///   period: a simulation integrates one control period (its physics
///   substeps) and advances time; a network robot encodes and sends its
///   answer. A command that fails [`RobotCommand::is_finite`] is refused with
///   [`RobotError::InvalidCommand`], and the robot holds
///   ([`CommandFlags::HOLD`]) instead.
/// - `read_state`, `write_command`, `cycle`, `poll_event` and
///   `ground_truth` allocate nothing, take no lock that another thread holds
///   in the loop, and do no I/O other than the robot's own transport.
/// - Raise events (joint limit, contact, commanding, hold, missed cycles)
///   through [`poll_event`](Self::poll_event), e.g. with an [`EventQueue`].
/// - [`stop`](Self::stop) holds the robot and ends the session; calling it
///   twice is not an error.
pub trait RobotBackend: Send {
    /// Static facts (joints, period, limits).
    fn info(&self) -> RobotInfo;

    /// Resets (simulation) or connects (robot) and writes the first state.
    fn start(&mut self, state: &mut RobotState) -> Result<(), RobotError>;

    /// Writes the current cycle's state into `state`.
    fn read_state(&mut self, state: &mut RobotState) -> Result<(), RobotError>;

    /// Applies `command` for one control period.
    fn write_command(&mut self, command: &RobotCommand) -> Result<(), RobotError>;

    /// One cycle: [`write_command`](Self::write_command) then
    /// [`read_state`](Self::read_state) of the next cycle.
    /// A refused command ([`RobotError::InvalidCommand`]) still completes
    /// the cycle (the robot held): the state is read, then the error
    /// returned.
    fn cycle(&mut self, command: &RobotCommand, state: &mut RobotState) -> Result<(), RobotError> {
        match self.write_command(command) {
            Ok(()) => self.read_state(state),
            Err(e @ RobotError::InvalidCommand(_)) => {
                self.read_state(state)?;
                Err(e)
            }
            Err(e) => Err(e),
        }
    }

    /// Holds the robot and ends the session.
    fn stop(&mut self) -> Result<(), RobotError>;

    /// The oldest pending event, if any.
    fn poll_event(&mut self) -> Option<RobotEvent> {
        None
    }

    /// Simulation ground truth; `false` (and `truth` untouched) for a real
    /// robot.
    fn ground_truth(&self, truth: &mut GroundTruth) -> bool {
        let _ = truth;
        false
    }

    /// Where the task frame is: its pose in the robot's base frame
    /// (`T_base_task`, so that the TCP in the base is `T_base_task ·
    /// pose`), if the backend places it (e.g. `task_frame_xyz` /
    /// `task_frame_rpy`); `None` for a robot without a base (a point mass).
    /// Read once per run (`run.mcap` publishes it as the `base` → `task`
    /// transform).
    fn task_frame_in_base(&self) -> Option<Isometry3<f64>> {
        None
    }
}

/// A compliant contact environment (plane, beam, material, …) acting on the
/// tool of a simulated robot.
///
/// # Implementation
/// - [`wrench`](Self::wrench) returns the wrench `[F; M]` the environment
///   exerts **on the tool**, about the TCP in task-frame axes, for a TCP
///   `pose` in the task frame and its `twist` `[v; ω]`. It is a pure function
///   of its arguments and the environment's state (an integrator may call it
///   several times per step), allocates nothing and is finite for finite
///   input; zero out of contact.
/// - [`advance`](Self::advance) updates the internal state (material
///   removed, depth of a hole or kerf) once per physics step of length `dt`,
///   after the step; stateless environments keep the default.
/// - [`reset`](Self::reset) returns to the initial state.
/// - [`potential_energy`](Self::potential_energy) is the energy stored in
///   the compliant contact at `pose` (½ k δ² for a linear spring), used for
///   stability checks.
pub trait ContactEnvironment: Send + Sync + dyn_clone::DynClone {
    /// Wrench on the tool for the TCP `pose` and `twist` (task frame).
    fn wrench(&self, pose: &Isometry3<f64>, twist: &Vector6<f64>) -> Vector6<f64>;

    /// −∂W/∂twist: the contact's damping matrix (symmetric positive
    /// semi-definite part of the negative derivative of [`wrench`](Self::wrench)
    /// with respect to the twist, task axes) at `pose`/`twist`, for
    /// integrators that treat contact damping and regularised friction
    /// implicitly. Default: zero (fully explicit).
    fn damping(&self, pose: &Isometry3<f64>, twist: &Vector6<f64>) -> Matrix6<f64> {
        let _ = (pose, twist);
        Matrix6::zeros()
    }

    /// Updates the internal state after a physics step of `dt` seconds.
    fn advance(&mut self, pose: &Isometry3<f64>, twist: &Vector6<f64>, dt: f64) {
        let _ = (pose, twist, dt);
    }

    /// Back to the initial state.
    fn reset(&mut self) {}

    /// `true` when the tool at `pose` touches the environment.
    fn in_contact(&self, pose: &Isometry3<f64>) -> bool;

    /// Energy stored in the contact at `pose`, J.
    fn potential_energy(&self, pose: &Isometry3<f64>) -> f64 {
        let _ = pose;
        0.0
    }

    /// Progress of the task in the environment (hole or kerf depth, m).
    fn progress(&self) -> f64 {
        0.0
    }

    /// The largest contact stiffness the environment can present, N/m: an
    /// integrator that is explicit in the contact spring picks its step (or
    /// refuses the recipe) from √(k / m). Default: 0 (no spring).
    fn max_stiffness(&self) -> f64 {
        0.0
    }
}
dyn_clone::clone_trait_object!(ContactEnvironment);

crate::declare_stage!(dyn RobotBackend, "robot", Some("sim-lwr"));
crate::declare_stage!(dyn ContactEnvironment, "environment", Some("plane"));

/// Listings of the stages declared in this module.
pub fn listings() -> Vec<StageListing> {
    vec![
        listing::<dyn RobotBackend>(),
        listing::<dyn ContactEnvironment>(),
    ]
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn event_queue_is_fifo_and_drops_oldest() {
        let mut q = EventQueue::default();
        for i in 0..(EventQueue::CAPACITY + 3) {
            q.push(i as f64, RobotEventKind::ContactMade);
        }
        assert_eq!(q.len(), EventQueue::CAPACITY);
        assert_eq!(q.dropped(), 3);
        assert_eq!(q.pop().unwrap().time, 3.0);
        let mut n = 1;
        while q.pop().is_some() {
            n += 1;
        }
        assert_eq!(n, EventQueue::CAPACITY);
        assert!(q.is_empty());
    }

    #[test]
    fn command_finiteness_checks_selected_fields_only() {
        let mut c = RobotCommand::default();
        c.tau[0] = f64::NAN;
        assert!(c.is_finite());
        c.flags = CommandFlags::JOINT_TORQUE;
        assert!(!c.is_finite());
        c.tau[0] = 0.0;
        c.flags = c.flags | CommandFlags::CARTESIAN_IMPEDANCE;
        c.stiffness[2] = -1.0;
        assert!(!c.is_finite());
        c.stiffness[2] = 1.0;
        assert!(c.is_finite());
    }

    #[test]
    fn flags_set_and_contain() {
        let mut f = StateFlags::JOINTS | StateFlags::WRENCH;
        assert!(f.contains(StateFlags::WRENCH));
        f.set(StateFlags::WRENCH, false);
        assert!(!f.contains(StateFlags::WRENCH));
        assert!(f.contains(StateFlags::JOINTS));
    }
}
