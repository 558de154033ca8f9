//! Emulator of the Sunrise FRI controller side: the simulated arm
//! (`sim-lwr` with an LBR iiwa / Med model) behind the FRI session state
//! machine, over UDP, as the controller towards any correct client: it
//! sends from the controller's port (default bind `0.0.0.0:30200`), runs
//! the robot application's client command mode (`position`: a stiff servo
//! to the commanded joint positions; `torque`, `wrench`: overlays on the
//! application's joint impedance), sends its IOs and requested
//! transformation ids and takes the client's values, and closes the session
//! with a message in IDLE at the end of its run (docs/fri.md).
//!
//! Every send period the emulator sends a monitoring message to the client
//! (default `127.0.0.1:30200`), collects the answers, computes the
//! connection quality, steps its state machine and advances the simulation
//! by one period:
//!
//! - IDLE → MONITORING_WAIT when the session opens (at once);
//! - MONITORING_WAIT → MONITORING_READY when quality ≥ GOOD;
//! - MONITORING_READY → COMMANDING_WAIT after `ready_cycles` cycles at
//!   GOOD or better (the emulated robot application starts commanding,
//!   with `auto_command`);
//! - COMMANDING_WAIT → COMMANDING_ACTIVE after `commanding_wait_cycles`
//!   cycles with valid answers;
//! - any MONITORING_READY / COMMANDING_* → MONITORING_WAIT when quality
//!   drops below GOOD, or (commanding) on an invalid command (missing or
//!   non-finite joint positions, missing torques in torque mode, a wrench
//!   missing in wrench mode, a bad transformation or IO write; counted by
//!   reason, [`InvalidCommands`]);
//! - at the end of the run (`max_cycles`, `stop`) → IDLE, sent once.
//!
//! Quality over the last `quality_window` expected answers (every
//! `receive_multiplier`-th message): answer rate r of answers in time
//! (realtime: within one control period; lockstep: within
//! `answer_timeout_ms`), EXCELLENT r ≥ 0.98, GOOD r ≥ 0.85, FAIR r ≥ 0.6,
//! else POOR; a mean latency above `latency_limit_ms` caps it at FAIR. A
//! window with fewer than half its expected answers is POOR.
//!
//! The simulation in COMMANDING_ACTIVE gets the last valid command: in
//! position mode the servo torque M(q) [ω² (q_cmd − q) − 2 ω q̇]; in torque
//! and wrench mode the application's joint impedance K_j (q_cmd − q) −
//! 2 ζ_j √(K_j M_jj) q̇ (`joint_stiffness`, `joint_damping`; all zero:
//! `sim-lwr`'s own `joint_stiffness` / `joint_damping` around `q_cmd`) plus
//! the torque overlay or the wrench (task-frame axes); in every other state
//! it holds (`HOLD`, `sim-lwr`'s hold).
//!
//! With `[robot.emulator.guide]` the application is a hand-guiding one
//! instead ([`crate::guide`]): the arm in gravity compensation is guided by
//! the simulated demonstrator's hand in every session state, the client's
//! commands are answered but not applied, the reported external torques are
//! the contact's (plus the configured tool load, bias, hand), and the
//! session ends (IDLE) after the last demonstration's rest.
//!
//! With `[robot.emulator.ft]` the arm carries an F/T sensor between the
//! handle and the tool ([`crate::ft`]): every cycle its reading (the
//! contact and the tool's weight, in the sensor's axes, ATI's load-on-
//! sensor sign) is served as a Net F/T RDT stream on its own socket, whose
//! address `taskframe fri-emulator` prints at start.
//!
//! Pacing: `realtime` sends on a wall-clock grid of the send period (a real
//! controller); `lockstep` sends the next message as soon as the answer
//! came or `answer_timeout_ms` passed (deterministic tests on a loaded
//! machine; simulated time still advances one period per message).
//!
//! Faults (seeded): `loss` (monitoring messages dropped), `answer_loss`
//! (answers dropped on receipt), `delay` (a message sent `delay_cycles`
//! later), `duplicate` (sent twice), `reorder` (sent after the next one),
//! `corrupt` (one bit flipped), and an outage of `outage_cycles` messages
//! from `outage_start_cycle`.

use std::io::ErrorKind;
use std::net::{SocketAddr, UdpSocket};
use std::path::Path;
use std::sync::atomic::{AtomicBool, Ordering};
use std::sync::Arc;
use std::thread::JoinHandle;
use std::time::{Duration, Instant};

use crate::error::EmulatorError;
use serde::Deserialize;
use taskframe_core::params::{PluginParams, RecipeSource};
use taskframe_core::plugin::BuildContext;
use taskframe_core::registry::ParamDoc;
use taskframe_core::robot::{CommandFlags, JointVector, RobotBackend, RobotCommand, RobotState};
use taskframe_core::Error;
use taskframe_robot_sim::lwr::{LwrParams, SimLwr};

use crate::faults::FaultInjector;
pub use crate::faults::FaultParams;
use crate::fri1_emulator::{Fri1Emulator, Fri1EmulatorParams, Fri1EmulatorReport};
use taskframe_robot_kuka_fri::proto::{
    self, ClientCommandMode, ConnectionInfo, ConnectionQuality, ControlMode, DriveState,
    FriCommandMessage, FriMonitoringMessage, MessageHeader, MessageIpoData, MessageMonitorData,
    OperationMode, OverlayType, RobotInfo, SafetyState, SessionState, TimeStamp, MAX_DATAGRAM,
    MONITORING_ID,
};
use taskframe_robot_kuka_fri::wire::{self, FrameError, WireFormat};

mod params;
mod quality;
mod recipe;

pub use params::*;
use quality::Window;
use recipe::check_sunrise_arm;
pub use recipe::*;

/// The controller emulator (runs on its own thread via [`Emulator::spawn`]).
pub struct Emulator {
    p: EmulatorParams,
    format: WireFormat,
    sim: SimLwr,
    socket: UdpSocket,
    client: SocketAddr,
    faults: FaultInjector,
    session: SessionState,
    quality: ConnectionQuality,
    seq: u32,
    last_client_seq: u32,
    window: Window,
    send_times: Vec<Option<Instant>>,
    answered: Vec<bool>,
    mon: FriMonitoringMessage,
    rx_msg: FriCommandMessage,
    tx: Vec<u8>,
    rx: Vec<u8>,
    last_cmd: Option<RobotCommand>,
    answer_this_cycle: bool,
    last_latency: f64,
    state: RobotState,
    ipo_q: JointVector,
    commanded_tau: JointVector,
    counter: u32,
    commanded_once: bool,
    io_values: Vec<f64>,
    tf_values: Vec<Vec<f64>>,
    /// Task frame in the base (the measured Cartesian pose is in the base).
    t_bt: nalgebra::Isometry3<f64>,
    report: EmulatorReport,
    /// The simulated demonstrator's hand (hand-guiding application).
    guide: Option<crate::guide::GuidedArm>,
    /// The arm's F/T sensor (`[robot.emulator.ft]`).
    ft: Option<crate::ft::FtStream>,
}

/// A running emulator.
pub struct EmulatorHandle {
    addr: SocketAddr,
    ft_addr: Option<SocketAddr>,
    stop: Arc<AtomicBool>,
    join: Option<JoinHandle<EmulatorReport>>,
}

impl EmulatorHandle {
    /// The emulator's UDP address (the client answers to it).
    pub fn local_addr(&self) -> SocketAddr {
        self.addr
    }
    /// The address of its F/T sensor's RDT stream (`[robot.emulator.ft]`).
    pub fn ft_addr(&self) -> Option<SocketAddr> {
        self.ft_addr
    }
    /// Stops the emulator and returns its report.
    pub fn stop(mut self) -> EmulatorReport {
        self.stop.store(true, Ordering::SeqCst);
        self.join_inner()
    }
    /// Waits until the emulator ends (`max_cycles`) and returns its report.
    pub fn join(mut self) -> EmulatorReport {
        self.join_inner()
    }
    fn join_inner(&mut self) -> EmulatorReport {
        match self.join.take().map(|j| j.join()) {
            Some(Ok(r)) => r,
            Some(Err(_)) => EmulatorReport {
                error: Some("the emulator thread panicked".into()),
                ..Default::default()
            },
            None => EmulatorReport::default(),
        }
    }
}

impl Drop for EmulatorHandle {
    fn drop(&mut self) {
        self.stop.store(true, Ordering::SeqCst);
        if let Some(j) = self.join.take() {
            let _ = j.join();
        }
    }
}

impl Emulator {
    /// An emulator with `p` around `sim` (its period must equal the send
    /// period); binds the socket.
    pub fn new(p: EmulatorParams, sim: SimLwr) -> Result<Emulator, String> {
        let format = WireFormat::parse(&p.sdk)
            .ok_or_else(|| format!("`sdk` must be \"1.15\" or \"2.7\", not \"{}\"", p.sdk))?;
        if p.send_period_ms == 0 || p.send_period_ms > 100 {
            return Err("`send_period_ms` must be 1 to 100".into());
        }
        if p.receive_multiplier == 0 || p.receive_multiplier > 100 {
            return Err("`receive_multiplier` must be 1 to 100".into());
        }
        if !(2..=100_000).contains(&p.quality_window) {
            return Err("`quality_window` must be 2 to 100000".into());
        }
        p.faults.check().map_err(|(_, m)| m)?;
        check_sunrise_arm(sim.params())?;
        check_controller(&p).map_err(|(_, m)| m)?;
        let period = p.send_period_ms as f64 * 1e-3;
        if (sim.params().period_s - period).abs() > 1e-12 {
            return Err(format!(
                "the simulation's period_s ({} s) differs from send_period_ms ({} ms)",
                sim.params().period_s,
                p.send_period_ms
            ));
        }
        let client: SocketAddr = p.client.parse().map_err(|_| {
            format!(
                "`client` must be an address such as \"127.0.0.1:30200\", not \"{}\"",
                p.client
            )
        })?;
        let socket =
            UdpSocket::bind(p.bind.as_str()).map_err(|e| format!("bind {}: {e}", p.bind))?;
        let n = p.quality_window as usize;
        Ok(Emulator {
            format,
            socket,
            client,
            faults: FaultInjector::new(p.faults.clone()),
            session: SessionState::Idle,
            quality: ConnectionQuality::Poor,
            seq: 0,
            last_client_seq: 0,
            window: Window {
                slots: vec![(false, 0.0); n],
                next: 0,
                filled: 0,
            },
            send_times: vec![None; 4096],
            answered: vec![false; 4096],
            mon: FriMonitoringMessage::default(),
            rx_msg: FriCommandMessage::default(),
            tx: Vec::with_capacity(MAX_DATAGRAM),
            rx: vec![0; MAX_DATAGRAM + 1],
            last_cmd: None,
            answer_this_cycle: false,
            last_latency: 0.0,
            state: RobotState::default(),
            ipo_q: sim.start_q(),
            commanded_tau: JointVector::zeros(),
            counter: 0,
            commanded_once: false,
            io_values: p.io.iter().map(|i| i.value).collect(),
            tf_values: vec![Vec::with_capacity(12); p.transformations.len()],
            t_bt: taskframe_robot_kuka_fri::model::isometry(
                sim.params().task_frame_xyz,
                sim.params().task_frame_rpy,
            ),
            report: EmulatorReport::default(),
            guide: match &p.guide_params {
                Some(g) => Some(crate::guide::GuidedArm::new(g.clone(), sim.params())?),
                None => None,
            },
            ft: crate::ft::FtStream::optional(p.ft_params.as_ref(), sim.params())?,
            sim,
            p,
        })
    }

    /// Builds and starts the emulator on its own thread.
    pub fn spawn(p: EmulatorParams, sim: SimLwr) -> Result<EmulatorHandle, String> {
        let mut e = Emulator::new(p, sim)?;
        let addr = e.socket.local_addr().map_err(|x| x.to_string())?;
        let ft_addr = e.ft_addr();
        let stop = Arc::new(AtomicBool::new(false));
        let s2 = stop.clone();
        let join = std::thread::Builder::new()
            .name("fri-emulator".into())
            .spawn(move || e.run(&s2))
            .map_err(|x| x.to_string())?;
        Ok(EmulatorHandle {
            addr,
            ft_addr,
            stop,
            join: Some(join),
        })
    }

    /// The emulator's UDP address.
    pub fn local_addr(&self) -> std::io::Result<SocketAddr> {
        self.socket.local_addr()
    }

    /// The address of its F/T sensor's RDT stream (`[robot.emulator.ft]`).
    pub fn ft_addr(&self) -> Option<SocketAddr> {
        self.ft.as_ref().map(crate::ft::FtStream::local_addr)
    }

    fn period(&self) -> f64 {
        self.p.send_period_ms as f64 * 1e-3
    }

    /// Runs until `stop` is set or `max_cycles` is reached.
    pub fn run(&mut self, stop: &AtomicBool) -> EmulatorReport {
        if let Err(e) = self.sim.start(&mut self.state) {
            self.report.error = Some(e.to_string());
            return std::mem::take(&mut self.report);
        }
        // The F/T sensor reads the start state from its first record on.
        if let Some(f) = &mut self.ft {
            f.update(&self.state);
        }
        let period = Duration::from_micros(self.p.send_period_ms as u64 * 1000);
        let t_start = Instant::now();
        let mut k: u64 = 0;
        self.transition(0, SessionState::MonitoringWait);
        while !stop.load(Ordering::Relaxed)
            && self.p.max_cycles.is_none_or(|m| k < m)
            && !self.guide_done()
        {
            let sent = self.send_monitoring(k);
            let expected = (k + 1).checked_rem(self.p.receive_multiplier as u64) == Some(0);
            self.answer_this_cycle = false;
            match self.p.pacing {
                Pacing::Realtime => {
                    let deadline = t_start + crate::faults::periods(period, k + 1);
                    self.collect(deadline, None);
                }
                Pacing::Lockstep => {
                    if sent && expected && self.session != SessionState::Idle {
                        let deadline =
                            Instant::now() + Duration::from_millis(self.p.answer_timeout_ms as u64);
                        self.collect(deadline, Some(self.seq.wrapping_sub(1)));
                    } else {
                        self.collect(Instant::now(), None);
                    }
                }
            }
            if expected {
                let i = (self.seq.wrapping_sub(1) as usize) % self.answered.len();
                let ok = self.answered[i];
                self.window.push(ok, self.last_latency);
            }
            let q = self.window.quality(self.latency_limit());
            self.quality = q;
            if let Err(e) = self.step_sim() {
                self.report.error = Some(e);
                break;
            }
            if let Some(f) = &mut self.ft {
                f.update(&self.state);
            }
            self.state_machine(k);
            k += 1;
        }
        // The robot application ends the FRI session: one message in IDLE
        // (the client leaves its loop on it), past the fault injection.
        // (Not a drop to monitoring: the session ends.)
        self.session = SessionState::Idle;
        self.report.transitions.push((k, SessionState::Idle));
        self.fill_monitoring();
        self.seq = self.seq.wrapping_add(1);
        if wire::frame(self.format, &self.mon, &mut self.tx).is_ok()
            && self.socket.send_to(&self.tx, self.client).is_ok()
        {
            self.report.sent += 1;
        }
        self.report.cycles = k;
        self.report.wire.io = self
            .p
            .io
            .iter()
            .zip(&self.io_values)
            .map(|(i, v)| (i.name.clone(), *v))
            .collect();
        self.report.wire.transformations = self
            .p
            .transformations
            .iter()
            .cloned()
            .zip(self.tf_values.iter().cloned())
            .collect();
        self.report.final_state = Some(self.state);
        self.report.injected = self.faults.counters();
        self.report.ft_records = self.ft.as_ref().map(crate::ft::FtStream::sent);
        self.sim.ground_truth(&mut self.report.truth);
        std::mem::take(&mut self.report)
    }

    fn latency_limit(&self) -> Option<f64> {
        match (self.p.latency_limit_ms, self.p.pacing) {
            (Some(l), _) => Some(l * 1e-3),
            (None, Pacing::Realtime) => Some(self.period() * self.p.receive_multiplier as f64),
            (None, Pacing::Lockstep) => None,
        }
    }

    fn transition(&mut self, k: u64, s: SessionState) {
        if s != self.session {
            if self.session == SessionState::CommandingActive {
                self.report.drops_to_monitoring += 1;
                self.ipo_q = self.state.q;
            }
            if s == SessionState::CommandingActive {
                self.commanded_once = true;
            }
            self.session = s;
            self.counter = 0;
            self.report.transitions.push((k, s));
        }
    }

    fn state_machine(&mut self, k: u64) {
        let good = self.quality >= ConnectionQuality::Good;
        self.counter = self.counter.saturating_add(1);
        match self.session {
            SessionState::Idle => self.transition(k, SessionState::MonitoringWait),
            SessionState::MonitoringWait => {
                if good {
                    self.transition(k, SessionState::MonitoringReady);
                }
            }
            SessionState::MonitoringReady => {
                if !good {
                    self.transition(k, SessionState::MonitoringWait);
                } else if self.p.auto_command
                    && (!self.commanded_once || self.p.recommand)
                    && self.counter >= self.p.ready_cycles
                {
                    self.transition(k, SessionState::CommandingWait);
                }
            }
            SessionState::CommandingWait => {
                if !good {
                    self.transition(k, SessionState::MonitoringWait);
                } else if self.counter >= self.p.commanding_wait_cycles && self.last_cmd.is_some() {
                    self.transition(k, SessionState::CommandingActive);
                }
            }
            SessionState::CommandingActive => {
                self.report.commanding_cycles += 1;
                if !good {
                    self.transition(k, SessionState::MonitoringWait);
                }
            }
        }
    }

    fn step_sim(&mut self) -> Result<(), String> {
        if self.guide.is_some() {
            return self.step_guided();
        }
        let cmd = match (self.session, self.last_cmd) {
            (SessionState::CommandingActive, Some(c)) => c,
            _ => RobotCommand {
                flags: CommandFlags::HOLD,
                ..RobotCommand::default()
            },
        };
        self.commanded_tau = if cmd.flags.contains(CommandFlags::JOINT_TORQUE) {
            cmd.tau
        } else {
            JointVector::zeros()
        };
        if cmd.flags.contains(CommandFlags::JOINT_POSITION) {
            self.ipo_q = cmd.q;
        }
        let active = !cmd.flags.contains(CommandFlags::HOLD);
        let sim_cmd = match self.p.command_mode {
            // Position control: a stiff, critically damped servo to the
            // commanded joint positions, decoupled through the joint inertia
            // (computed torque): τ = M(q) [ω² (q_cmd − q) − 2 ω q̇].
            EmulatedMode::Position if active => {
                let w = 2.0 * std::f64::consts::PI * POSITION_SERVO_HZ;
                let a = (cmd.q - self.state.q) * (w * w) - self.state.qd * (2.0 * w);
                RobotCommand {
                    flags: CommandFlags::JOINT_TORQUE,
                    tau: self.state.mass_matrix * a,
                    ..RobotCommand::default()
                }
            }
            // The application's joint impedance around the commanded joint
            // positions, the client's overlay on top.
            EmulatedMode::Torque | EmulatedMode::Wrench
                if active
                    && self
                        .p
                        .joint_stiffness
                        .iter()
                        .chain(&self.p.joint_damping)
                        .any(|v| *v != 0.0) =>
            {
                let imp = crate::fri1_emulator::JointImpedance {
                    k: JointVector::from(self.p.joint_stiffness),
                    zeta: Some(JointVector::from(self.p.joint_damping)),
                    d_abs: JointVector::zeros(),
                };
                let tau = imp.torque(
                    &cmd.q,
                    &self.state.q,
                    &self.state.qd,
                    &self.state.mass_matrix,
                    &self.commanded_tau,
                );
                let mut flags = cmd.flags | CommandFlags::JOINT_TORQUE;
                flags.set(CommandFlags::JOINT_POSITION, false);
                RobotCommand { flags, tau, ..cmd }
            }
            _ => cmd,
        };
        self.sim
            .cycle(&sim_cmd, &mut self.state)
            .map_err(|e| e.to_string())?;
        while self.sim.poll_event().is_some() {}
        Ok(())
    }

    /// One step of the hand-guiding application: gravity compensation
    /// (`sim-lwr`'s) and the hand's torques Jᵀ W_hand; the client's
    /// commands are not applied. The reported external torques: the
    /// contact's, plus the tool's weight, the bias and the hand's as
    /// configured ([`crate::guide`]).
    fn step_guided(&mut self) -> Result<(), String> {
        let Some(g) = &mut self.guide else {
            return Ok(());
        };
        let started = !matches!(
            self.session,
            SessionState::Idle | SessionState::MonitoringWait
        );
        let cmd = g.command(&self.state, started);
        self.commanded_tau = JointVector::zeros();
        self.sim
            .cycle(&cmd, &mut self.state)
            .map_err(|e| e.to_string())?;
        while self.sim.poll_event().is_some() {}
        g.sense(&mut self.state);
        Ok(())
    }

    /// With a guide that ends the session: whether its last rest is over.
    fn guide_done(&self) -> bool {
        self.guide.as_ref().is_some_and(|g| g.done(self.state.time))
    }

    fn fill_monitoring(&mut self) {
        let s = &self.state;
        let t = s.time;
        let m = &mut self.mon;
        m.header = MessageHeader {
            message_identifier: MONITORING_ID,
            sequence_counter: self.seq,
            reflected_sequence_counter: self.last_client_seq,
        };
        m.robot_info = Some(RobotInfo {
            number_of_joints: Some(7),
            safety_state: Some(SafetyState::NormalOperation as i32),
            drive_state: vec![DriveState::Active as i32; 7],
            operation_mode: Some(OperationMode::AutomaticMode as i32),
            control_mode: Some(match self.p.command_mode {
                EmulatedMode::Position => ControlMode::Position as i32,
                _ => ControlMode::JointImpedance as i32,
            }),
        });
        let md = m
            .monitor_data
            .get_or_insert_with(MessageMonitorData::default);
        proto::set_values(&mut md.measured_joint_position, s.q.as_slice());
        proto::set_values(&mut md.measured_torque, s.tau_measured.as_slice());
        if self.format == WireFormat::Sdk115 {
            proto::set_values(&mut md.commanded_joint_position, self.ipo_q.as_slice());
            md.external_force = None;
        } else {
            md.commanded_joint_position = None;
            proto::set_elements(&mut md.external_force, s.wrench.as_slice());
        }
        proto::set_values(&mut md.commanded_torque, self.commanded_tau.as_slice());
        proto::set_values(&mut md.external_torque, s.tau_external.as_slice());
        // SDK 2.5+: the measured Cartesian pose of the TCP in the robot base
        // (tx, ty, tz in mm, qw, qx, qy, qz) and the redundancy E1 (= A3).
        if self.format == WireFormat::Sdk27 {
            let pose = self.t_bt * s.pose;
            let tr = pose.translation.vector * 1e3;
            let r = pose.rotation;
            let el = [tr.x, tr.y, tr.z, r.w, r.i, r.j, r.k];
            let tf = md
                .measured_cartesian_pose
                .get_or_insert_with(|| proto::Transformation {
                    name: "tcp".into(),
                    ..Default::default()
                });
            tf.matrix.clear();
            tf.matrix.extend_from_slice(&el);
            md.measured_redundancy_information = Some(proto::RedundancyInformation {
                strategy: proto::RedundancyStrategy::E1 as i32,
                value: s.q[2],
            });
        } else {
            md.measured_cartesian_pose = None;
            md.measured_redundancy_information = None;
        }
        // The controller's IOs, with their current values.
        md.read_io_request.clear();
        for (io, v) in self.p.io.iter().zip(&self.io_values) {
            let (digital, analog) = match io.kind {
                IoKind::Analog => (None, Some(*v)),
                _ => (Some(*v as u64), None),
            };
            md.read_io_request.push(proto::FriIoValue {
                name: io.name.clone(),
                r#type: io.kind as i32,
                direction: io.direction as i32,
                digital_value: digital,
                analog_value: analog,
            });
        }
        let base = 1_700_000_000.0 + t;
        md.timestamp = Some(TimeStamp {
            sec: base.floor() as u32,
            nanosec: (((base - base.floor()) * 1e9).round() as u32).min(999_999_999),
        });
        m.connection_info = Some(ConnectionInfo {
            session_state: self.session as i32,
            quality: self.quality as i32,
            send_period: Some(self.p.send_period_ms),
            receive_multiplier: Some(self.p.receive_multiplier),
        });
        let ipo = m.ipo_data.get_or_insert_with(MessageIpoData::default);
        proto::set_values(&mut ipo.joint_position, self.ipo_q.as_slice());
        ipo.client_command_mode = Some(match self.p.command_mode {
            EmulatedMode::Torque => ClientCommandMode::Torque as i32,
            EmulatedMode::Wrench => ClientCommandMode::Wrench as i32,
            EmulatedMode::Position => ClientCommandMode::Position as i32,
        });
        ipo.overlay_type = Some(match self.p.command_mode {
            EmulatedMode::Wrench => OverlayType::Cartesian as i32,
            _ => OverlayType::Joint as i32,
        });
        ipo.tracking_performance = Some(1.0);
        let timestamp = m.monitor_data.as_ref().and_then(|d| d.timestamp);
        m.requested_transformations.clear();
        for id in &self.p.transformations {
            m.requested_transformations.push(proto::Transformation {
                name: id.clone(),
                matrix: Vec::new(),
                timestamp,
            });
        }
    }

    /// Sends monitoring message k (with faults); `false` when it was not
    /// sent this cycle.
    fn send_monitoring(&mut self, k: u64) -> bool {
        if self.session == SessionState::Idle {
            return false;
        }
        self.fill_monitoring();
        let i = (self.seq as usize) % self.send_times.len();
        self.send_times[i] = Some(Instant::now());
        self.answered[i] = false;
        self.seq = self.seq.wrapping_add(1);
        if wire::frame(self.format, &self.mon, &mut self.tx).is_err() {
            return false;
        }
        let out = self.faults.send(k, &self.tx, &self.socket, self.client);
        self.report.sent += out.datagrams;
        if out.lost {
            self.report.injected_losses += 1;
        }
        out.delivered
    }

    /// Receives answers until `deadline`, or (lockstep) until the answer to
    /// `want` came.
    ///
    /// Socket receive timeouts are jiffy-granular on Linux (4 ms at
    /// HZ = 250), far too coarse for a 1 ms grid: realtime pacing (and the
    /// final poll) use non-blocking receives with short sleeps (≤ 50 µs,
    /// hrtimer-precise) until the deadline; lockstep waits blocking for the
    /// awaited answer (the timeout only bounds the wait).
    fn collect(&mut self, deadline: Instant, want: Option<u32>) {
        if want.is_some() {
            while let Some(n) = recv_before(&self.socket, &mut self.rx, deadline, true) {
                if self.handle_answer(n) == want {
                    return;
                }
            }
        }
        while let Some(n) = recv_before(&self.socket, &mut self.rx, deadline, false) {
            self.handle_answer(n);
        }
    }

    /// Handles one answer datagram; returns the reflected sequence counter
    /// of an accepted answer.
    fn handle_answer(&mut self, n: usize) -> Option<u32> {
        if n > MAX_DATAGRAM {
            self.report.bad_answers += 1;
            return None;
        }
        if self.faults.drop_answer() {
            return None;
        }
        if let Err(e) = wire::decode_command(self.format, &self.rx[..n], &mut self.rx_msg) {
            let _: FrameError = e;
            self.report.bad_answers += 1;
            return None;
        }
        let r = self.rx_msg.header.reflected_sequence_counter;
        let i = (r as usize) % self.send_times.len();
        let t = self.send_times[i]?;
        if self.answered[i] {
            return None;
        }
        self.answered[i] = true;
        self.report.answers += 1;
        self.last_client_seq = self.rx_msg.header.sequence_counter;
        let lat = t.elapsed().as_secs_f64();
        let in_time = match self.p.pacing {
            Pacing::Realtime => lat <= self.period() * self.p.receive_multiplier as f64,
            Pacing::Lockstep => lat <= self.p.answer_timeout_ms as f64 * 1e-3,
        };
        if in_time {
            self.report.in_time += 1;
        } else {
            self.answered[i] = false;
        }
        self.last_latency = lat;
        self.answer_this_cycle = true;
        // Transformations and IO writes the client provides (in every
        // state); a bad one is an invalid command while commanding.
        let mut bad_tf = false;
        let mut bad_io = false;
        let n_tf = match self.format {
            WireFormat::Sdk115 => 12,
            WireFormat::Sdk27 => 7,
        };
        if let Some(cd) = self.rx_msg.command_data.as_ref() {
            for t in &cd.commanded_transformations {
                match self.p.transformations.iter().position(|id| *id == t.name) {
                    Some(i) if t.matrix.len() == n_tf && t.matrix.iter().all(|v| v.is_finite()) => {
                        self.tf_values[i].clear();
                        self.tf_values[i].extend_from_slice(&t.matrix);
                        self.report.wire.transformation_updates += 1;
                    }
                    _ => bad_tf = true,
                }
            }
            for w in &cd.write_io_request {
                let decl = self.p.io.iter().position(|d| d.name == w.name);
                let ok = decl.and_then(|i| {
                    let d = &self.p.io[i];
                    if d.direction != IoDirection::Output || d.kind as i32 != w.r#type {
                        return None;
                    }
                    let v = match d.kind {
                        IoKind::Analog => w.analog_value.filter(|v| v.is_finite())?,
                        IoKind::Boolean => w.digital_value.filter(|v| *v <= 1)? as f64,
                        IoKind::Digital => w.digital_value? as f64,
                    };
                    Some((i, v))
                });
                match ok {
                    Some((i, v)) => {
                        self.io_values[i] = v;
                        self.report.wire.io_writes += 1;
                    }
                    None => bad_io = true,
                }
            }
        }
        // The command content.
        let cd = self.rx_msg.command_data.as_ref();
        let q = cd.map(|c| proto::values(&c.joint_position)).unwrap_or(&[]);
        let commanding = matches!(
            self.session,
            SessionState::CommandingWait | SessionState::CommandingActive
        );
        if commanding {
            let mut cmd = RobotCommand {
                flags: CommandFlags::JOINT_POSITION,
                ..RobotCommand::default()
            };
            let inv = &mut self.report.invalid;
            let mut valid = true;
            if q.len() != 7 {
                inv.joint_position += 1;
                valid = false;
            } else if q.iter().any(|v| !v.is_finite()) {
                inv.non_finite += 1;
                valid = false;
            } else {
                cmd.q = JointVector::from_column_slice(q);
            }
            match self.p.command_mode {
                EmulatedMode::Torque => {
                    let t = cd.map(|c| proto::values(&c.joint_torque)).unwrap_or(&[]);
                    if t.len() != 7 {
                        inv.torque += 1;
                        valid = false;
                    } else if t.iter().any(|v| !v.is_finite()) {
                        inv.non_finite += 1;
                        valid = false;
                    } else {
                        cmd.tau = JointVector::from_column_slice(t);
                        cmd.flags = cmd.flags | CommandFlags::JOINT_TORQUE;
                    }
                }
                EmulatedMode::Wrench => {
                    let w = cd
                        .map(|c| proto::elements(&c.cartesian_wrench_feed_forward))
                        .unwrap_or(&[]);
                    if w.len() != 6 {
                        inv.wrench += 1;
                        valid = false;
                    } else if w.iter().any(|v| !v.is_finite()) {
                        inv.non_finite += 1;
                        valid = false;
                    } else {
                        cmd.wrench = nalgebra::Vector6::from_column_slice(w);
                        cmd.flags = cmd.flags | CommandFlags::WRENCH;
                    }
                }
                // Joint positions only (torques or a wrench are ignored).
                EmulatedMode::Position => {}
            }
            if bad_tf {
                inv.transformation += 1;
                valid = false;
            }
            if bad_io {
                inv.io += 1;
                valid = false;
            }
            if valid {
                self.last_cmd = Some(cmd);
            } else {
                self.report.invalid_commands += 1;
                self.last_cmd = None;
                if self.session == SessionState::CommandingActive {
                    let k = self.report.cycles;
                    self.transition(k, SessionState::MonitoringWait);
                }
            }
        }
        Some(r)
    }
}

/// Checks the emulated application's settings: joint impedance, IOs and
/// transformation ids.
pub(crate) fn check_controller(p: &EmulatorParams) -> Result<(), (&'static str, String)> {
    if p.joint_stiffness
        .iter()
        .any(|k| !(k.is_finite() && *k >= 0.0))
    {
        return Err((
            "joint_stiffness",
            "`joint_stiffness` must be finite and non-negative, N·m/rad".into(),
        ));
    }
    if p.joint_damping.iter().any(|d| !(0.0..=1.0).contains(d)) {
        return Err((
            "joint_damping",
            "`joint_damping` must be damping ratios from 0 to 1".into(),
        ));
    }
    if p.io.len() > 10 {
        return Err((
            "io",
            "`io`: at most 10 IOs (the monitoring message carries ≤ 10)".into(),
        ));
    }
    for (i, io) in p.io.iter().enumerate() {
        if io.name.is_empty() || io.name.len() > 64 {
            return Err((
                "io",
                format!("`io` {}: a name of 1 to 64 characters is needed", i + 1),
            ));
        }
        if p.io[..i].iter().any(|o| o.name == io.name) {
            return Err(("io", format!("`io`: `{}` is declared twice", io.name)));
        }
        let v = io.value;
        let ok = match io.kind {
            IoKind::Boolean => v == 0.0 || v == 1.0,
            IoKind::Digital => v >= 0.0 && v.fract() == 0.0 && v < 1.8e19,
            IoKind::Analog => v.is_finite(),
        };
        if !ok {
            return Err(("io", format!(
                "`io` `{}`: value {v} does not fit its type (boolean 0 or 1, digital a non-negative integer, analog finite)",
                io.name
            )));
        }
    }
    if p.transformations.len() > 5 {
        return Err(("transformations", "`transformations`: at most 5 ids".into()));
    }
    for (i, t) in p.transformations.iter().enumerate() {
        if t.is_empty() || t.len() > 64 || p.transformations[..i].contains(t) {
            return Err((
                "transformations",
                format!("`transformations`: `{t}` must be 1 to 64 characters and not repeated"),
            ));
        }
    }
    Ok(())
}

/// The next datagram on `socket` into `buf` before `deadline` (its
/// length), or `None` at the deadline; shared by both emulators.
///
/// `wait`: a blocking receive, its timeout bounding the wait. Else
/// non-blocking polls with ≤ 50 µs sleeps until the deadline: socket
/// receive timeouts are jiffy-granular on Linux (4 ms at HZ = 250), far
/// too coarse for a 1 ms grid, while sleeps are hrtimer-precise. With a
/// deadline already passed it returns what is queued, then `None`.
pub(crate) fn recv_before(
    socket: &UdpSocket,
    buf: &mut [u8],
    deadline: Instant,
    wait: bool,
) -> Option<usize> {
    if wait {
        loop {
            let now = Instant::now();
            if now >= deadline {
                return None;
            }
            socket.set_read_timeout(Some(deadline - now)).ok()?;
            if let Ok((n, _)) = socket.recv_from(buf) {
                return Some(n);
            }
        }
    }
    socket.set_nonblocking(true).ok()?;
    let got = loop {
        match socket.recv_from(buf) {
            Ok((n, _)) => break Some(n),
            Err(e) if e.kind() == ErrorKind::WouldBlock => {
                let now = Instant::now();
                if now >= deadline {
                    break None;
                }
                std::thread::sleep((deadline - now).min(Duration::from_micros(50)));
            }
            Err(_) => {
                if Instant::now() >= deadline {
                    break None;
                }
            }
        }
    };
    let _ = socket.set_nonblocking(false);
    got
}

#[cfg(test)]
mod tests {
    use super::*;

    fn io(name: &str, kind: IoKind, value: f64) -> IoParams {
        IoParams {
            name: name.into(),
            kind,
            direction: IoDirection::Output,
            value,
        }
    }

    #[test]
    fn the_default_application_is_valid() {
        assert_eq!(check_controller(&EmulatorParams::default()), Ok(()));
    }

    #[test]
    fn controller_settings_out_of_range_name_their_key() {
        let key = |p: EmulatorParams| check_controller(&p).unwrap_err().0;
        let mut p = EmulatorParams::default();
        p.joint_stiffness[3] = -1.0;
        assert_eq!(key(p), "joint_stiffness");
        let mut p = EmulatorParams::default();
        p.joint_damping[0] = 1.5;
        assert_eq!(key(p), "joint_damping");
        // IO values must fit their type (facts: boolean, digital u64, analog).
        for (kind, bad) in [
            (IoKind::Boolean, 0.5),
            (IoKind::Digital, -1.0),
            (IoKind::Digital, 2.5),
            (IoKind::Analog, f64::NAN),
        ] {
            let p = EmulatorParams {
                io: vec![io("a", kind, bad)],
                ..EmulatorParams::default()
            };
            assert_eq!(key(p), "io", "{kind:?} {bad}");
        }
        let p = EmulatorParams {
            io: vec![io("a", IoKind::Analog, 1.0), io("a", IoKind::Analog, 2.0)],
            ..EmulatorParams::default()
        };
        assert!(check_controller(&p)
            .unwrap_err()
            .1
            .contains("declared twice"));
        // At most 10 IOs and 5 transformation ids fit the messages.
        let p = EmulatorParams {
            io: (0..11)
                .map(|i| io(&format!("io{i}"), IoKind::Boolean, 0.0))
                .collect(),
            ..EmulatorParams::default()
        };
        assert_eq!(key(p), "io");
        let p = EmulatorParams {
            transformations: (0..6).map(|i| format!("t{i}")).collect(),
            ..EmulatorParams::default()
        };
        assert_eq!(key(p), "transformations");
        let p = EmulatorParams {
            transformations: vec!["t".into(), "t".into()],
            ..EmulatorParams::default()
        };
        assert_eq!(key(p), "transformations");
    }

    #[test]
    fn an_empty_table_gives_the_documented_defaults() {
        let p: EmulatorParams = toml::from_str("").unwrap();
        assert_eq!(p, EmulatorParams::default());
        // The documented defaults (EMULATOR_DOCS) are the values used.
        let doc = |k: &str| EMULATOR_DOCS.iter().find(|d| d.name == k).unwrap().default;
        assert_eq!(doc("send_period_ms"), p.send_period_ms.to_string());
        assert_eq!(doc("quality_window"), p.quality_window.to_string());
        assert_eq!(doc("ready_cycles"), p.ready_cycles.to_string());
        assert_eq!(doc("answer_timeout_ms"), p.answer_timeout_ms.to_string());
        assert!(toml::from_str::<EmulatorParams>("period_ms = 1").is_err());
    }
}
