//! FRI 1.x client (LWR 4+ / KRC2lr, protocol facts §B): the remote side of
//! the fixed-struct protocol of [`crate::fri1`], as a
//! [`RobotBackend`](taskframe_core::robot::RobotBackend).
//!
//! The client binds `bind:port` (default `0.0.0.0:49938`), and answers every
//! measurement datagram with exactly one command datagram to its sender
//! (sendSeqCount = own counter + 1, reflSeqCount = the measurement's
//! sendSeqCount). Datagrams of the wrong size, `packetSize` or id are
//! dropped and counted ([`Fri1Counters::bad_datagrams`]), so are
//! measurements with a non-finite or out-of-range value
//! ([`Fri1Counters::bad_content`]) and measurements whose sendSeqCount is
//! not newer than the last accepted one (duplicate, reordered:
//! [`Fri1Counters::reordered`]). FRI 1.x has no checksum, so a measurement
//! is also checked against the last accepted one (`bad_content` when it
//! fails, accepted when the next one fails too): a sequence jump of more
//! than `max_missed` that the f32 timestamp does not show (where it
//! resolves it), a joint jump faster than 1.5 × the velocity limit
//! (+ 1 mrad); a change of the interface state or control strategy is
//! taken only when two consecutive measurements show it. Measurements queued behind a newer one
//! (the client paused) are skipped: the newest is answered
//! ([`Fri1Counters::stale`]).
//!
//! - Monitor mode (state MON): the answer mirrors the controller, jntPos =
//!   cmdJntPos + cmdJntPosFriOffset and cartPos = msrCartPos (facts §B), so
//!   switching to command mode is bumpless.
//! - Command mode, control strategy CART_IMP (2): a `CARTESIAN_IMPEDANCE`
//!   command is sent as cartPos = x_d (3×4 row-major, translation at 3, 7,
//!   11), cartStiffness = K, cartDamping = the damping ratios, and with
//!   `WRENCH` addTcpFT = the force loop's output (reordered to Fx, Fy, Fz,
//!   Tz, Ty, Tx) — the mapping of the paper's hybrid controller given in
//!   the facts. K is clamped to [0, 5000] N/m and [0, 300] N·m/rad, the
//!   damping ratios to [0, 1], forces and moments to `max_force_n` /
//!   `max_moment_nm`.
//! - Command mode, JNT_IMP (3), as the Sunrise torque overlay: jntPos =
//!   the command's q with `JOINT_POSITION`, else the measured q (no spring
//!   force of the joint impedance), addJntTrq = τ_cmd + Jᵀ (W + W_imp)
//!   (`JOINT_TORQUE`, `WRENCH`, `CARTESIAN_IMPEDANCE` computed by the
//!   client with its model, W clamped per axis, τ clamped at the model's
//!   torque limits, `TorqueSaturated` events). This is the mode for
//!   `taskframe run`, which commands joint torques; the KRL program's
//!   joint stiffness and damping should be zero (else they add to the
//!   task's law). POSITION (1): `JOINT_POSITION` → jntPos only.
//!   Cartesian impedance refuses a non-zero joint torque.
//!
//! Safe hold (as the Sunrise client, [`crate::client`]): missed cycles are
//! counted from gaps in the measurements' sendSeqCount (lost, or skipped
//! because late) and, while waiting, from the time since the last
//! measurement (each `receive_timeout_ms` without one counts the periods
//! elapsed). After `max_missed` consecutive missed cycles, or when the
//! interface leaves CMD, the client holds: in CMD it sends the joint
//! positions measured when the hold engaged and the frame of the client
//! model for them
//! (re-anchored when CMD is entered again), the hold impedance
//! [`HOLD_STIFFNESS`] / [`HOLD_DAMPING`] and a zero additional force /
//! torque; in MON the mirror. It raises `MissedCycles`, `CommandingStopped`,
//! `HoldEngaged`. `on_outage = "recover"` resumes after `recover_cycles`
//! good cycles in CMD (`CommandingStarted`); `"stop"` keeps holding and
//! raises `Fault` (state flag `FAULT`). No valid measurement for
//! `connection_timeout_ms`: the cycle fails with [`RobotError::Connection`](taskframe_core::robot::RobotError::Connection).
//! A `HOLD` command holds the same way; a command that does not fit the
//! controller's strategy or is not finite is refused
//! ([`RobotError::InvalidCommand`](taskframe_core::robot::RobotError::InvalidCommand), `CommandRefused`) and that cycle holds.
//! Every value is checked finite before encoding: NaN is never sent.
//!
//! The state is computed in f64 from the measured joint positions with the
//! client model ([`ClientModel`], like the Sunrise client); time and the
//! joint velocity (backward difference of msrJntPos) use the controller's
//! cycles counted from sendSeqCount × the sample time, so a lost
//! measurement makes the next state two periods later; the wrench is
//! estExtTcpFT (reordered to `[F; M]`). Frames are those of the
//! controller's KRL `$BASE`/`$TOOL`, which must be the recipe's task frame
//! and TCP (the emulator uses the task frame).
//!
//! The cycle path (receive, [`Fri1Client::handle_datagram`], the state,
//! [`Fri1Client::encode_reply`], send) allocates nothing.
//!
//! Layout (one concern per file, unit tests next to each):
//! - `convert`: frames and wrenches between the client's f64 types and
//!   the FRI 1.x f32 arrays (3×4 row-major; Fx, Fy, Fz, Tz, Ty, Tx);
//! - `check`: the checks of a received datagram (size, id, content,
//!   sequence order, plausibility, confirmed state changes);
//! - `session`: one accepted measurement: sequence gap, interface-state
//!   transitions, recovery, state flags;
//! - `state`: the measurement → [`RobotState`];
//! - `hold`: missed-cycle accounting into the safe hold and the hold
//!   command per control strategy;
//! - `reply`: the command datagram (mirror, command per strategy, hold);
//! - `io`: the socket: bind, receive (skipping queued stale
//!   measurements), send;
//! - `backend`: the client loop ([`RobotBackend`](taskframe_core::robot::RobotBackend)).

mod backend;
mod check;
mod convert;
mod hold;
mod io;
mod reply;
mod session;
mod state;
#[cfg(test)]
mod test_util;

pub use convert::{array_to_frame, frame_to_array, wrench_from_fri1, wrench_to_fri1};

use std::net::{SocketAddr, UdpSocket};
use std::time::Instant;

use taskframe_core::params::PluginParams;
use taskframe_core::robot::{EventQueue, JointVector, RobotState};
use taskframe_core::RecipeError;

use crate::client::{FriParams, Handling, OutagePolicy};
use crate::fri1::{Measurement, CMD_SIZE};
use crate::hold::SafeHold;
use crate::model::{isometry, ClientModel};

/// FRI 1.x interface state: command mode.
pub const STATE_CMD: u16 = 2;

/// FRI 1.x interface state: monitor mode.
pub const STATE_MON: u16 = 1;

/// Control strategy: joint position.
pub const CONTROL_POSITION: u16 = 1;

/// Control strategy: Cartesian impedance.
pub const CONTROL_CART_IMP: u16 = 2;

/// Control strategy: joint impedance.
pub const CONTROL_JNT_IMP: u16 = 3;

/// Largest plausible measured joint torque, N·m (the LWR 4+ joints are
/// rated 176 N·m at most): beyond it a measurement is a flipped exponent
/// bit (FRI 1.x has no checksum) and is dropped.
pub const MAX_PLAUSIBLE_TORQUE: f32 = 1000.0;

/// Largest plausible estimated TCP force, N (bound as for the torques).
pub const MAX_PLAUSIBLE_FORCE: f32 = 10_000.0;

/// Largest plausible estimated TCP moment, N·m.
pub const MAX_PLAUSIBLE_MOMENT: f32 = 1000.0;

/// The UDP port of an FRI 1.x remote (facts §B: the remote binds 49938).
pub const FRI1_PORT: u16 = 49938;

/// Drive power bits with all seven drives on (robot state `power`).
pub const POWER_ALL_ON: u16 = 0x7F;

/// Cartesian stiffness of the safe hold in Cartesian impedance mode
/// (translation N/m, rotation N·m/rad): every axis stiff, also those the
/// task left force-controlled (K = 0 there); the values the emulator
/// assumes when cartStiffness is absent.
pub const HOLD_STIFFNESS: [f32; 6] = [2000.0, 2000.0, 2000.0, 200.0, 200.0, 200.0];

/// Damping ratio of the safe hold on every Cartesian axis (and, in joint
/// impedance mode, every joint).
pub const HOLD_DAMPING: f32 = 0.7;

/// Joint stiffness of the safe hold in joint impedance mode, N·m/rad,
/// commanded with JNTSTIFF/JNTDAMP: the task runs joint impedance with zero
/// KRL joint stiffness (the Cartesian law is the torque overlay), so a hold
/// must command its own stiffness or the gravity-compensated arm is limp.
pub const HOLD_JNT_STIFFNESS: [f32; 7] = [1000.0, 1000.0, 1000.0, 1000.0, 300.0, 300.0, 300.0];

/// Parameters of the FRI 1.x client (the `kuka-fri` keys it uses, same
/// names, meanings and defaults as [`FriParams`] except the port).
#[derive(Debug, Clone, PartialEq)]
pub struct Fri1Params {
    /// Local address to bind.
    pub bind: String,
    /// Local UDP port (facts §B: 49938; 0 = ephemeral).
    pub port: u16,
    /// Expected cycle time of the controller (`friOpen`), ms; checked
    /// against desiredMsrSampleTime on connect.
    pub send_period_ms: u32,
    /// Wait per slice for the next measurement before counting missed
    /// cycles (the periods elapsed since the last measurement), ms.
    pub receive_timeout_ms: u64,
    /// Longest time without any valid measurement before the cycle fails,
    /// ms.
    pub connection_timeout_ms: u64,
    /// Longest wait in `start` for command mode, s.
    pub connect_timeout_s: f64,
    /// Consecutive missed cycles that engage the safe hold (≥ 1).
    pub max_missed: u32,
    /// After an outage: `Recover` or `Stop`.
    pub on_outage: OutagePolicy,
    /// Good cycles in CMD before resuming after an outage.
    pub recover_cycles: u32,
    /// Robot model (bundled, by name; `None`: `lwr4+`); an LBR iiwa / Med
    /// is refused (Sunrise FRI robots).
    pub model: Option<String>,
    /// URDF file (a path) of a 7-joint arm instead of `model`, with
    /// `base_link` and `tip_link`.
    pub urdf: Option<String>,
    /// Base link of the chain (with `urdf`).
    pub base_link: Option<String>,
    /// Tip link of the chain (with `urdf`).
    pub tip_link: Option<String>,
    /// Tool on the flange (model): `sponge`, `saw`, `drill` or `none`.
    pub tool: String,
    /// Task frame in the robot base frame: translation, m.
    pub task_frame_xyz: [f64; 3],
    /// Task frame in the robot base frame: roll, pitch, yaw, rad.
    pub task_frame_rpy: [f64; 3],
    /// Largest commanded force per axis, N (clamped).
    pub max_force_n: f64,
    /// Largest commanded moment per axis, N·m (clamped).
    pub max_moment_nm: f64,
    /// Real-time setup of the control thread at `start`.
    pub realtime: Option<crate::realtime::RealtimeParams>,
}

impl Default for Fri1Params {
    fn default() -> Self {
        let s = FriParams::default();
        Fri1Params {
            bind: "0.0.0.0".into(),
            port: FRI1_PORT,
            send_period_ms: s.send_period_ms,
            receive_timeout_ms: s.receive_timeout_ms as u64,
            connection_timeout_ms: s.connection_timeout_ms as u64,
            connect_timeout_s: s.connect_timeout_s,
            max_missed: s.max_missed,
            on_outage: s.on_outage,
            recover_cycles: s.recover_cycles,
            model: None,
            urdf: None,
            base_link: None,
            tip_link: None,
            tool: s.tool,
            task_frame_xyz: s.task_frame_xyz,
            task_frame_rpy: s.task_frame_rpy,
            max_force_n: s.max_force_n,
            max_moment_nm: s.max_moment_nm,
            realtime: None,
        }
    }
}

/// What the FRI 1.x client counted.
#[derive(Debug, Clone, Copy, Default, PartialEq, Eq)]
pub struct Fri1Counters {
    /// Valid measurements received (answered or skipped as stale).
    pub received: u64,
    /// Datagrams dropped: wrong size, `packetSize` or id.
    pub bad_datagrams: u64,
    /// Measurements dropped: a non-finite or out-of-range value (|q| >
    /// 10 rad, unknown interface state, a sample time other than
    /// `send_period_ms`).
    pub bad_content: u64,
    /// Measurements dropped: sendSeqCount not newer than the last accepted
    /// one (duplicate, reordered).
    pub reordered: u64,
    /// Commands sent.
    pub sent: u64,
    /// Measurements skipped unanswered because a newer one was queued.
    pub stale: u64,
    /// Answers that were the mirror or the hold although a motion was
    /// commanded (monitor mode, hold, refused command).
    pub mirrored: u64,
    /// Cycles missed or late (sequence gaps, including skipped stale
    /// measurements, and periods without a measurement).
    pub missed: u64,
    /// Safe holds engaged.
    pub holds: u64,
    /// Commands refused (non-finite, or not fitting the strategy).
    pub refused: u64,
    /// Answers the socket did not send (also counted in `missed`).
    pub send_failed: u64,
}

/// The FRI 1.x client backend.
pub struct Fri1Client {
    p: Fri1Params,
    model: ClientModel,
    sock: Option<UdpSocket>,
    peer: Option<SocketAddr>,
    msr: Measurement,
    /// A measurement is waiting for its answer.
    have_msr: bool,
    seq: u16,
    /// sendSeqCount of the newest accepted measurement.
    newest_seq: Option<u16>,
    /// sendSeqCount of the last measurement that completed a cycle.
    last_seq: Option<u16>,
    resync: bool,
    stale_run: u32,
    rejected: Option<Measurement>,
    pending_change: Option<(u16, u16)>,
    ticks: u64,
    last_q: JointVector,
    iface: u16,
    quality: u16,
    started: bool,
    events: EventQueue,
    counters: Fri1Counters,
    state: RobotState,
    /// The safe-hold state machine (shared with the Sunrise client).
    guard: SafeHold,
    timed_missed: u32,
    last_rx: Option<Instant>,
    anchor_q: [f32; 7],
    anchor_cart: [f32; 12],
    saturated: [bool; 7],
    rx_at: Option<Instant>,
    handling: Handling,
    /// Monitoring only (`taskframe record`): never commands motion.
    monitor: bool,
    rx: [u8; 2048],
    tx: [u8; CMD_SIZE],
}

impl Fri1Client {
    /// A client with parameters `p` (not bound yet).
    pub fn new(p: Fri1Params) -> Result<Fri1Client, String> {
        if p.max_missed == 0 {
            return Err("`max_missed` must be at least 1".into());
        }
        if p.send_period_ms == 0 || p.send_period_ms > 100 {
            return Err("`send_period_ms` must be 1 to 100".into());
        }
        let guard = SafeHold::new(p.max_missed, p.on_outage, p.recover_cycles);
        let robot = crate::model::select_model(
            p.model.as_deref(),
            p.urdf.as_deref().map(std::path::Path::new),
            p.base_link.as_deref(),
            p.tip_link.as_deref(),
            taskframe_robot_model::Family::Lwr4,
        )
        .map_err(|(_, m)| m)?;
        let model =
            ClientModel::with_model(robot, &p.tool, isometry(p.task_frame_xyz, p.task_frame_rpy))?;
        Ok(Fri1Client {
            p,
            model,
            sock: None,
            peer: None,
            msr: Measurement::default(),
            have_msr: false,
            seq: 0,
            newest_seq: None,
            last_seq: None,
            resync: false,
            stale_run: 0,
            rejected: None,
            pending_change: None,
            ticks: 0,
            last_q: JointVector::zeros(),
            iface: 0,
            quality: 0,
            started: false,
            events: EventQueue::default(),
            counters: Fri1Counters::default(),
            state: RobotState::default(),
            guard,
            timed_missed: 0,
            last_rx: None,
            anchor_q: [0.0; 7],
            anchor_cart: [0.0; 12],
            saturated: [false; 7],
            rx_at: None,
            handling: Handling::default(),
            monitor: false,
            rx: [0; 2048],
            tx: [0; CMD_SIZE],
        })
    }

    /// The FRI 1.x client of a `kuka-fri` `[robot]` table with
    /// `sdk = "fri1"` (the hook in the plugin's build). Used keys, with the
    /// Sunrise client's meanings and checks: `bind`, `port` (default
    /// [`FRI1_PORT`] = 49938, the KRC2lr remote's port), `send_period_ms`, `receive_timeout_ms`,
    /// `connection_timeout_ms`, `connect_timeout_s`, `max_missed`,
    /// `on_outage`, `recover_cycles`, `tool`, `task_frame_xyz`,
    /// `task_frame_rpy`, `max_force_n`, `max_moment_nm`.
    /// `receive_multiplier` must be 1 (FRI 1.x answers every measurement);
    /// `overlay` is ignored (the overlay is the controller's strategy).
    pub fn from_params(params: &PluginParams) -> Result<Fri1Client, RecipeError> {
        Self::from_params_in(params, &taskframe_core::plugin::BuildContext::default())
    }

    /// [`Fri1Client::from_params`] with `urdf` resolved against the recipe's
    /// directory.
    pub fn from_params_in(
        params: &PluginParams,
        ctx: &taskframe_core::plugin::BuildContext,
    ) -> Result<Fri1Client, RecipeError> {
        // Name the key of a bad `on_outage` (serde's message names only the
        // variant).
        #[derive(serde::Deserialize, Default)]
        #[serde(default)]
        struct Outage {
            on_outage: Option<String>,
        }
        if let Ok(Outage { on_outage: Some(v) }) = params.parse::<Outage>() {
            if v != "recover" && v != "stop" {
                return Err(params.error(
                    "on_outage",
                    format!("`on_outage` must be \"recover\" or \"stop\", not \"{v}\""),
                ));
            }
        }
        // `port` given in the recipe, else the FRI 1.x port (not Sunrise's).
        #[derive(serde::Deserialize, Default)]
        #[serde(default)]
        struct Port {
            port: Option<u16>,
        }
        let port = params
            .parse::<Port>()
            .ok()
            .and_then(|p| p.port)
            .unwrap_or(FRI1_PORT);
        let mut p: FriParams = params.parse()?;
        crate::client::check_params(&p, params, true)?;
        crate::client::resolve_urdf(&mut p, ctx);
        crate::model::select_model(
            p.model.as_deref(),
            p.urdf.as_deref().map(std::path::Path::new),
            p.base_link.as_deref(),
            p.tip_link.as_deref(),
            taskframe_robot_model::Family::Lwr4,
        )
        .map_err(|(k, m)| params.error(k, m))?;
        Fri1Client::new(Fri1Params {
            bind: p.bind,
            port,
            send_period_ms: p.send_period_ms,
            receive_timeout_ms: p.receive_timeout_ms as u64,
            connection_timeout_ms: p.connection_timeout_ms as u64,
            connect_timeout_s: p.connect_timeout_s,
            max_missed: p.max_missed,
            on_outage: p.on_outage,
            recover_cycles: p.recover_cycles,
            model: p.model,
            urdf: p.urdf,
            base_link: p.base_link,
            tip_link: p.tip_link,
            tool: p.tool,
            task_frame_xyz: p.task_frame_xyz,
            task_frame_rpy: p.task_frame_rpy,
            max_force_n: p.max_force_n,
            max_moment_nm: p.max_moment_nm,
            realtime: p.realtime,
        })
        .map_err(|e| params.error("tool", e))
    }

    /// The parameters.
    pub fn params(&self) -> &Fri1Params {
        &self.p
    }

    /// Monitoring only, for recording demonstrations (`taskframe record`,
    /// docs/kinesthetic.md): `start` returns at the first valid measurement
    /// (MON or CMD), and every answer mirrors the controller (facts §B:
    /// jntPos = cmdJntPos + cmdJntPosFriOffset, cartPos = msrCartPos, no
    /// additional torque or force) whatever the command — the remote never
    /// moves the arm and never holds it.
    pub fn set_monitor_only(&mut self, on: bool) {
        self.monitor = on;
    }

    /// The counters so far.
    pub fn counters(&self) -> Fri1Counters {
        self.counters
    }

    /// The last measurement accepted.
    pub fn measurement(&self) -> &Measurement {
        &self.msr
    }

    /// The state of the last measurement that completed a cycle.
    pub fn state(&self) -> &RobotState {
        &self.state
    }

    /// Handling time per answered cycle (measurement received → command
    /// sent, including the caller's control step), fixed 1 µs histogram up
    /// to 10 ms.
    pub fn handling(&self) -> &Handling {
        &self.handling
    }

    /// `true` while the safe hold is engaged (outage, `HOLD` or a refused
    /// command).
    pub fn holding(&self) -> bool {
        self.guard.holding()
    }

    fn period_s(&self) -> f64 {
        self.p.send_period_ms as f64 * 1e-3
    }
}
