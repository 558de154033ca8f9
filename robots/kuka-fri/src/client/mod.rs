//! Backend `kuka-fri`: the client side of Sunrise FRI over UDP.
//!
//! Session (protocol facts §A): the controller sends a monitoring message
//! every send period; the client answers every `receiveMultiplier`-th one
//! to the sender's address, with its own sequence counter (0, 1, 2, …,
//! incremented after each reply) and the monitoring message's counter
//! reflected. In IDLE nothing is sent. Replies:
//!
//! | session            | jointPosition            | jointTorque / wrench |
//! |--------------------|--------------------------|----------------------|
//! | MONITORING_WAIT/READY | mirror (commanded / ipo) | —                 |
//! | COMMANDING_WAIT    | mirror                   | zero                 |
//! | COMMANDING_ACTIVE  | set point (see below)    | the overlay          |
//!
//! The controller runs joint impedance; the hybrid controller's output is
//! the overlay: in `torque` mode τ = τ_cmd + Jᵀ (W + W_imp) (clamped at the
//! URDF effort limits), in `wrench` mode W + W_imp plus nothing else (a
//! joint torque overlay in wrench mode is refused). The joint set point is
//! the command's `q` with `JOINT_POSITION`, else the measured q (no spring
//! force of the joint impedance), the hold anchor when holding.
//!
//! Safety: a datagram with a wrong size, CRC, encoding or identifier is
//! dropped and counted ([`ClientCounters`]); one older than the last
//! accepted (duplicate, reordered) too. Missed cycles are counted from gaps
//! in the controller's sequence counter and from receive timeouts; after
//! `max_missed` consecutive missed cycles, or when the session leaves
//! COMMANDING_ACTIVE, the client holds (measured joint positions at the
//! hold, zero overlay) and raises events; with `on_outage = "recover"` it
//! resumes after `recover_cycles` good cycles in COMMANDING_ACTIVE, with
//! `"stop"` it stays held and reports a fault. A non-finite command is
//! refused (hold). No NaN is ever sent: every value is checked before
//! encoding.
//!
//! Layout (one concern per file, unit tests next to each):
//! - `params`: the `[robot]` table ([`FriParams`], [`FRI_DOCS`]) and its
//!   checks;
//! - `io`: the socket: bind, receive with timeouts (missed cycles while
//!   waiting), send one datagram;
//! - `session`: one received datagram: drops, sequence and missed-cycle
//!   accounting, session-state transitions, whether a reply is due;
//! - `state`: the monitoring message → [`RobotState`];
//! - `hold`: this client's use of the safe hold (`crate::hold`);
//! - `reply`: the command message for each session state;
//! - `handling`: the handling-time histogram ([`Handling`]);
//! - `backend`: the client loop ([`RobotBackend`](taskframe_core::robot::RobotBackend): start, read_state,
//!   write_command, stop) and the plugin registration.

mod backend;
mod handling;
mod hold;
mod io;
mod params;
mod reply;
mod session;
mod state;
#[cfg(test)]
mod test_util;

pub use handling::Handling;
pub(crate) use io::send_datagram;
pub(crate) use params::{check_params, deadline_after, resolve_urdf};
pub use params::{FriParams, OutagePolicy, OverlayMode, FRI_DOCS};

use std::net::{SocketAddr, UdpSocket};
use std::time::Instant;

use nalgebra::Vector6;
use taskframe_core::params::PluginParams;
use taskframe_core::plugin::BuildContext;
use taskframe_core::robot::{EventQueue, JointVector, RobotState};
use taskframe_core::RecipeError;

use crate::hold::SafeHold;
use crate::model::{isometry, ClientModel};
use crate::proto::{
    self, CartesianVector, FriCommandMessage, FriMonitoringMessage, JointValues,
    MessageCommandData, MessageHeader, SessionState, COMMAND_ID, MAX_DATAGRAM,
};
use crate::wire::WireFormat;

/// Counters of the client (dropped datagrams, missed cycles).
#[derive(Debug, Clone, Copy, Default, PartialEq, Eq)]
pub struct ClientCounters {
    /// Monitoring messages accepted.
    pub received: u64,
    /// Replies sent.
    pub sent: u64,
    /// Dropped: wrong size or framing length.
    pub bad_size: u64,
    /// Dropped: CRC mismatch (2.7).
    pub bad_crc: u64,
    /// Dropped: not decodable.
    pub bad_decode: u64,
    /// Dropped: wrong identifier.
    pub bad_identifier: u64,
    /// Dropped: invalid content (joint count, non-finite value).
    pub bad_content: u64,
    /// Dropped: older than or equal to the last accepted (duplicate,
    /// reordered).
    pub stale: u64,
    /// Cycles missed (sequence gaps and timeouts).
    pub missed: u64,
    /// Holds engaged.
    pub holds: u64,
    /// Commands refused (non-finite).
    pub refused: u64,
    /// Replies the socket did not send (also counted in `missed`).
    pub send_failed: u64,
}

/// The `kuka-fri` backend.
pub struct FriClient {
    p: FriParams,
    format: WireFormat,
    model: ClientModel,
    socket: Option<UdpSocket>,
    peer: Option<SocketAddr>,
    rx: Vec<u8>,
    tx: Vec<u8>,
    mon: FriMonitoringMessage,
    cmd: FriCommandMessage,
    spare_torque: Option<JointValues>,
    spare_wrench: Option<CartesianVector>,
    seq: u32,
    last_ctrl_seq: Option<u32>,
    reply_due: bool,
    rx_count: u64,
    session: SessionState,
    quality: i32,
    started: bool,
    events: EventQueue,
    counters: ClientCounters,
    state: RobotState,
    q_prev: JointVector,
    t_prev: f64,
    t0: Option<f64>,
    mirror: JointVector,
    /// The safe-hold state machine (shared with the FRI 1.x client).
    guard: SafeHold,
    /// Cycles counted as missed by receive timeouts since the last accepted
    /// message (the next sequence gap counts only what exceeds them).
    timeout_missed: u32,
    anchor: JointVector,
    saturated: [bool; 7],
    rx_at: Option<Instant>,
    handling: Handling,
    /// Monitoring only (`taskframe record`): never commands motion.
    monitor: bool,
}

impl FriClient {
    /// A client with `p` (not yet bound).
    pub fn new(p: FriParams) -> Result<Self, (&'static str, String)> {
        let format = WireFormat::parse(&p.sdk).ok_or((
            "sdk",
            format!("`sdk` must be \"1.15\" or \"2.7\", not \"{}\"", p.sdk),
        ))?;
        let robot = crate::model::select_model(
            p.model.as_deref(),
            p.urdf.as_deref().map(std::path::Path::new),
            p.base_link.as_deref(),
            p.tip_link.as_deref(),
            taskframe_robot_model::Family::Sunrise,
        )?;
        let model =
            ClientModel::with_model(robot, &p.tool, isometry(p.task_frame_xyz, p.task_frame_rpy))
                .map_err(|e| ("tool", e))?;
        let mut cmd = FriCommandMessage {
            header: MessageHeader {
                message_identifier: COMMAND_ID,
                ..Default::default()
            },
            command_data: Some(MessageCommandData::default()),
            end_of_message_data: None,
        };
        if let Some(c) = &mut cmd.command_data {
            c.joint_position = Some(JointValues {
                value: Vec::with_capacity(7),
            });
        }
        Ok(FriClient {
            format,
            model,
            socket: None,
            peer: None,
            rx: vec![0; MAX_DATAGRAM + 1],
            tx: Vec::with_capacity(MAX_DATAGRAM),
            mon: prealloc_monitoring(),
            cmd,
            spare_torque: Some(JointValues {
                value: Vec::with_capacity(7),
            }),
            spare_wrench: Some(CartesianVector {
                element: Vec::with_capacity(6),
            }),
            seq: 0,
            last_ctrl_seq: None,
            reply_due: false,
            rx_count: 0,
            session: SessionState::Idle,
            quality: 0,
            started: false,
            events: EventQueue::default(),
            counters: ClientCounters::default(),
            state: RobotState::default(),
            q_prev: JointVector::zeros(),
            t_prev: 0.0,
            t0: None,
            mirror: JointVector::zeros(),
            guard: SafeHold::new(p.max_missed, p.on_outage, p.recover_cycles),
            timeout_missed: 0,
            anchor: JointVector::zeros(),
            saturated: [false; 7],
            rx_at: None,
            handling: Handling::default(),
            monitor: false,
            p,
        })
    }

    /// Checks the recipe's parameters and builds.
    pub fn from_params(params: &PluginParams) -> Result<Self, RecipeError> {
        Self::from_params_in(params, &BuildContext::default())
    }

    /// Checks the recipe's parameters and builds, `urdf` resolved against
    /// the recipe's directory.
    pub fn from_params_in(params: &PluginParams, ctx: &BuildContext) -> Result<Self, RecipeError> {
        let mut p: FriParams = params.parse()?;
        check_params(&p, params, false)?;
        resolve_urdf(&mut p, ctx);
        FriClient::new(p).map_err(|(k, m)| params.error(k, m))
    }

    /// The parameters.
    pub fn params(&self) -> &FriParams {
        &self.p
    }

    /// Counters of dropped datagrams and missed cycles.
    pub fn counters(&self) -> ClientCounters {
        self.counters
    }

    /// Monitoring only, for recording demonstrations with the robot in a
    /// hand-guiding or gravity-compensation application (`taskframe
    /// record`, docs/kinesthetic.md): `start` returns at the first valid
    /// message in any session state but IDLE (no wait for
    /// COMMANDING_ACTIVE), and every reply mirrors the controller — in
    /// COMMANDING_WAIT/ACTIVE the joint set point is the measured q and the
    /// overlay (torque or wrench) is zero, whatever the command, so the
    /// client never moves the arm. No hold is engaged (a hold would pull
    /// the arm to its anchor); missed cycles are still counted and a lost
    /// link still fails the cycle after `connection_timeout_ms`.
    pub fn set_monitor_only(&mut self, on: bool) {
        self.monitor = on;
    }

    /// The last accepted message's `externalForce` (SDK 2.7, monitor field
    /// 6: the controller's external TCP wrench; the emulator sends its
    /// simulated F/T reading there), when present with 6 finite values.
    pub fn external_force(&self) -> Option<Vector6<f64>> {
        let md = self.mon.monitor_data.as_ref()?;
        let e = md.external_force.as_ref()?;
        (e.element.len() >= 6 && e.element[..6].iter().all(|v| v.is_finite()))
            .then(|| Vector6::from_column_slice(&e.element[..6]))
    }

    /// Whether the client is in monitoring-only mode.
    pub fn monitor_only(&self) -> bool {
        self.monitor
    }

    /// The controller's session state of the last accepted message.
    pub fn session(&self) -> SessionState {
        self.session
    }

    fn period(&self) -> f64 {
        self.p.send_period_ms as f64 * 1e-3
    }

    /// The state of the last accepted monitoring message.
    pub fn state(&self) -> &RobotState {
        &self.state
    }

    /// Handling time of the client per answered cycle (datagram received
    /// → reply sent, including the caller's control step), fixed 1 µs
    /// histogram up to 10 ms.
    pub fn handling(&self) -> &Handling {
        &self.handling
    }
}

fn prealloc_monitoring() -> FriMonitoringMessage {
    let jv = || {
        Some(JointValues {
            value: Vec::with_capacity(16),
        })
    };
    FriMonitoringMessage {
        robot_info: Some(proto::RobotInfo {
            drive_state: Vec::with_capacity(16),
            ..Default::default()
        }),
        monitor_data: Some(proto::MessageMonitorData {
            measured_joint_position: jv(),
            measured_torque: jv(),
            commanded_joint_position: jv(),
            commanded_torque: jv(),
            external_torque: jv(),
            external_force: Some(CartesianVector {
                element: Vec::with_capacity(12),
            }),
            ..Default::default()
        }),
        ipo_data: Some(proto::MessageIpoData {
            joint_position: jv(),
            ..Default::default()
        }),
        ..Default::default()
    }
}
