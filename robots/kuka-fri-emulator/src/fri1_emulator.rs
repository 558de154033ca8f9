//! Emulator of the LWR 4+ / KRC2lr FRI 1.x controller side (protocol facts
//! §B): the simulated LWR (`sim-lwr`) behind the FRI 1.x interface state
//! machine, over UDP with the fixed structs of [`taskframe_robot_kuka_fri::fri1`].
//!
//! Every cycle the emulator sends a 916-byte measurement to the remote
//! (default `127.0.0.1:49938`), collects the 376-byte answers, computes
//! the quality, steps the state machine and advances the simulation by one
//! period:
//!
//! - quality over the last `quality_window` measurements: answer rate r of
//!   answers in time (the answer reflecting the measurement's
//!   sendSeqCount; realtime: within the period; lockstep: within
//!   `answer_timeout_ms`), PERFECT r ≥ 0.98, OK r ≥ 0.85, BAD r ≥ 0.6,
//!   else UNACCEPTABLE (a window less than half filled is UNACCEPTABLE) —
//!   the thresholds of the Sunrise emulator;
//! - MON → CMD after `command_after` consecutive cycles at OK or better
//!   (the KRL program's `friStart` after the remote answered in time for a
//!   while);
//! - CMD → MON when quality drops below BAD (commanding is allowed from BAD
//!   up, facts §B) or on an invalid command (the fields the control
//!   strategy needs missing, or not finite);
//! - the control strategy (`control`: cart-imp, jnt-imp, position) is
//!   fixed for the run (it changes only in monitor mode).
//!
//! In CMD the simulation gets the last valid command: Cartesian impedance
//! (cartPos required; cartStiffness, cartDamping or the defaults 2000 N/m,
//! 200 N·m/rad, ratio 0.7; addTcpFT as `WRENCH`) as `sim-lwr`'s
//! `CARTESIAN_IMPEDANCE`, with a zero desired twist (FRI 1.x carries none);
//! joint impedance (see [`JointImpedance::torque`]): with jntStiffness or
//! jntDamping commanded (flags JNTSTIFF / JNTDAMP), the emulator computes
//! the KUKA joint impedance law τ = K_j (q_FRI − q) − D_j q̇ + τ_FRI itself
//! and gives it to the (gravity-compensated) simulation as `JOINT_TORQUE`;
//! without them, jntPos goes to `sim-lwr` as `JOINT_POSITION` (its
//! `joint_stiffness` / `joint_damping` are the KRL program's joint
//! impedance) plus addJntTrq as `JOINT_TORQUE`; position: jntPos. In MON
//! the simulation holds (`HOLD`).
//!
//! Faults ([`crate::faults`], the same parameters and semantics as the
//! Sunrise emulator): loss, answer loss, delay, duplicate, reorder,
//! corrupt, outage. FRI 1.x has no checksum: a flipped bit keeps the
//! datagram's 916 bytes; the remote can only detect it in the header
//! (`packetSize` bytes 4–5, `datagramId` bytes 6–7: dropped as bad
//! datagrams) — in a sequence counter it shows as a wrong reflection
//! (the answer does not count as in time), and in any other field (state,
//! quality, every `f32`) it goes unnoticed: a wrong value, possibly ±inf or
//! NaN in a float (an exponent bit), that the remote must tolerate.
//!
//! Measurement contents: msrJntPos = q; msrCartPos = the TCP pose in the
//! task frame (the KRL `$BASE` of the emulated robot); cmdJntPos = the last
//! commanded (or, in MON, measured) joint positions, offsets zero;
//! cmdCartPos = the last commanded pose (MON: the measured one); msrJntTrq
//! = the commanded additional torques; estExtJntTrq = τ_ext; estExtTcpFT =
//! the wrench the tool exerts on the environment (Fx, Fy, Fz, Tz, Ty, Tx);
//! jacobian = the task-frame Jacobian (rows v, ω); massMatrix = M(q);
//! gravity zero (compensated). Answers of the wrong size, `packetSize` or
//! id are dropped and counted.

use std::net::{SocketAddr, UdpSocket};
use std::sync::atomic::{AtomicBool, Ordering};
use std::sync::Arc;
use std::thread::JoinHandle;
use std::time::{Duration, Instant};

use nalgebra::{Isometry3, Vector6};
use serde::Deserialize;
use taskframe_core::registry::ParamDoc;
use taskframe_core::robot::{
    CommandFlags, JointMatrix, JointVector, RobotBackend, RobotCommand, RobotState,
};
use taskframe_robot_sim::lwr::SimLwr;

use crate::emulator::{recv_before, Pacing};
use crate::faults::{FaultInjector, FaultParams};
use taskframe_robot_kuka_fri::fri1::{
    Command, Header, Measurement, FLAG_CARTDAMP, FLAG_CARTPOS, FLAG_CARTSTIFF, FLAG_JNTDAMP,
    FLAG_JNTPOS, FLAG_JNTSTIFF, FLAG_JNTTRQ, FLAG_TCPFT, MSR_ID, MSR_SIZE,
};
use taskframe_robot_kuka_fri::fri1_client::{
    array_to_frame, frame_to_array, wrench_from_fri1, wrench_to_fri1, CONTROL_CART_IMP,
    CONTROL_JNT_IMP, CONTROL_POSITION, STATE_CMD, STATE_MON,
};

/// Quality: UNACCEPTABLE.
pub const QUALITY_UNACCEPTABLE: u16 = 0;
/// Quality: BAD.
pub const QUALITY_BAD: u16 = 1;
/// Quality: OK.
pub const QUALITY_OK: u16 = 2;
/// Quality: PERFECT.
pub const QUALITY_PERFECT: u16 = 3;

/// Control strategy of the emulated KRL program (`control = "cart-imp"`,
/// `"jnt-imp"` or `"position"`).
#[derive(Debug, Clone, Copy, PartialEq, Eq, Default, Deserialize)]
#[serde(rename_all = "kebab-case")]
pub enum Fri1Control {
    /// Cartesian impedance (control 2).
    #[default]
    CartImp,
    /// Joint impedance (control 3).
    JntImp,
    /// Joint position (control 1).
    Position,
}

impl Fri1Control {
    fn code(self) -> u16 {
        match self {
            Fri1Control::CartImp => CONTROL_CART_IMP,
            Fri1Control::JntImp => CONTROL_JNT_IMP,
            Fri1Control::Position => CONTROL_POSITION,
        }
    }
}

/// Parameters of the FRI 1.x emulator (`[robot.emulator]` of a `kuka-fri`
/// recipe with `sdk = "fri1"`, or built in code).
#[derive(Debug, Clone, PartialEq, Deserialize)]
#[serde(deny_unknown_fields, default)]
pub struct Fri1EmulatorParams {
    /// The remote's address (facts §B: port 49938).
    pub client: String,
    /// Local address to bind (port 0: ephemeral).
    pub bind: String,
    /// Cycle time, ms (1–100, `friOpen`); the simulation's period must
    /// equal it.
    pub period_ms: u32,
    /// Control strategy.
    pub control: Fri1Control,
    /// `realtime` or `lockstep`.
    pub pacing: Pacing,
    /// Lockstep: longest wait for an answer, ms.
    pub answer_timeout_ms: u32,
    /// Measurements in the quality window.
    pub quality_window: u32,
    /// Consecutive cycles at OK or better before command mode.
    pub command_after: u32,
    /// Stop after this many cycles (none: until stopped).
    pub max_cycles: Option<u64>,
    /// Fault injection (`[robot.emulator.faults]`).
    pub faults: FaultParams,
    /// `sim-lwr` parameters (`[robot.emulator.sim]`; read separately).
    pub sim: Option<toml::Table>,
    /// The simulated demonstrator guiding the arm (`[robot.emulator.guide]`;
    /// read separately into `guide_params`).
    pub guide: Option<toml::Table>,
    /// The parsed guide ([`crate::guide`]): a hand-guiding KRL program.
    #[serde(skip)]
    pub guide_params: Option<crate::guide::GuideParams>,
    /// The arm's F/T sensor, served as a Net F/T RDT stream
    /// (`[robot.emulator.ft]`; read separately into `ft_params`).
    pub ft: Option<toml::Table>,
    /// The parsed sensor ([`crate::ft::FtParams`]).
    #[serde(skip)]
    pub ft_params: Option<crate::ft::FtParams>,
}

impl Default for Fri1EmulatorParams {
    fn default() -> Self {
        Fri1EmulatorParams {
            client: "127.0.0.1:49938".into(),
            bind: "0.0.0.0:49938".into(),
            period_ms: 1,
            control: Fri1Control::CartImp,
            pacing: Pacing::Realtime,
            answer_timeout_ms: 50,
            quality_window: 100,
            command_after: 50,
            max_cycles: None,
            faults: FaultParams::default(),
            sim: None,
            guide: None,
            guide_params: None,
            ft: None,
            ft_params: None,
        }
    }
}

/// Parameter documentation of `[robot.emulator]` with `sdk = "fri1"`.
pub const FRI1_EMULATOR_DOCS: &[ParamDoc] = &[
    ParamDoc { name: "client", ty: "string", default: "\"127.0.0.1:<[robot] port>\"", doc: "the remote's address (a KRC2lr remote binds 49938)" },
    ParamDoc { name: "bind", ty: "string", default: "\"0.0.0.0:49938\"", doc: "local address of the emulator: the KRC sends from port 49938 (tests: port 0)" },
    ParamDoc { name: "period_ms", ty: "integer", default: "1", doc: "cycle time, ms (1–100); the simulation's period is set to it" },
    ParamDoc { name: "control", ty: "string", default: "\"cart-imp\"", doc: "control strategy: cart-imp, jnt-imp or position" },
    ParamDoc { name: "pacing", ty: "string", default: "\"realtime\"", doc: "realtime (wall-clock grid) or lockstep (next measurement after the answer)" },
    ParamDoc { name: "answer_timeout_ms", ty: "integer", default: "50", doc: "lockstep: longest wait for an answer, ms" },
    ParamDoc { name: "quality_window", ty: "integer", default: "100", doc: "measurements in the quality window" },
    ParamDoc { name: "command_after", ty: "integer", default: "50", doc: "cycles at OK or better before command mode" },
    ParamDoc { name: "max_cycles", ty: "integer", default: "none", doc: "stop after this many cycles" },
    ParamDoc { name: "faults", ty: "table", default: "none", doc: "loss, answer_loss, delay, delay_cycles, duplicate, reorder, corrupt, corrupt_range, outage_start_cycle, outage_cycles, seed" },
    ParamDoc { name: "guide", ty: "table", default: "none", doc: "a simulated person guiding the arm (kinesthetic teaching; docs/kinesthetic.md)" },
    ParamDoc { name: "ft", ty: "table", default: "none", doc: "an F/T sensor between handle and tool, served as a Net F/T RDT stream (crate::ft::FT_DOCS)" },
    ParamDoc { name: "sim", ty: "table", default: "sim-lwr defaults", doc: "sim-lwr parameters of the emulated robot" },
];

/// What the FRI 1.x emulator did ([`crate::report::SessionReport`]: the
/// interface state as `u16`, the closing measurement as its wire part).
pub type Fri1EmulatorReport =
    crate::report::SessionReport<Fri1InvalidCommands, u16, crate::report::Fri1Wire>;

/// Joint impedance of the emulated KRC in JNT_IMP with jntStiffness /
/// jntDamping commanded.
#[derive(Debug, Clone, Copy, PartialEq)]
pub struct JointImpedance {
    /// Joint stiffness K_j, N·m/rad (jntStiffness, else `sim-lwr`'s
    /// `joint_stiffness`).
    pub k: JointVector,
    /// Normalised damping ratios ζ_j ∈ [0, 1] (jntDamping), or `None`.
    pub zeta: Option<JointVector>,
    /// Absolute joint damping, N·m·s/rad, used without ratios (`sim-lwr`'s
    /// `joint_damping`).
    pub d_abs: JointVector,
}

impl JointImpedance {
    /// The KUKA FRI 1.x joint impedance law (Schreiber, Stemmer, Bischoff
    /// 2010, "The Fast Research Interface for the KUKA Lightweight Robot",
    /// joint impedance control: τ_cmd = k_j (q_FRI − q_msr) + D(d_j) +
    /// f_dynamics(q, q̇, q̈) + τ_FRI), with the dynamics term left to the
    /// simulation's gravity compensation:
    ///
    /// τ_j = K_j (q_cmd,j − q_j) − D_j q̇_j + τ_add,j,
    ///
    /// D_j = 2 ζ_j √(K_j M_jj(q)) for a normalised damping ratio ζ_j (a
    /// per-joint damping ratio on the diagonal of the joint inertia — the
    /// emulator's reading of "normalised damping"), else `d_abs`.
    pub fn torque(
        &self,
        q_cmd: &JointVector,
        q: &JointVector,
        qd: &JointVector,
        m: &JointMatrix,
        tau_add: &JointVector,
    ) -> JointVector {
        JointVector::from_fn(|j, _| {
            let d = match &self.zeta {
                Some(z) => 2.0 * z[j] * (self.k[j].max(0.0) * m[(j, j)].max(0.0)).sqrt(),
                None => self.d_abs[j],
            };
            self.k[j] * (q_cmd[j] - q[j]) - d * qd[j] + tau_add[j]
        })
    }
}

/// The FRI 1.x controller emulator.
pub struct Fri1Emulator {
    p: Fri1EmulatorParams,
    sim: SimLwr,
    socket: UdpSocket,
    client: SocketAddr,
    faults: FaultInjector,
    state: RobotState,
    iface: u16,
    quality: u16,
    seq: u16,
    last_refl: u16,
    window: Vec<bool>,
    w_next: usize,
    w_filled: usize,
    good_run: u32,
    sent_at: Instant,
    latency: f32,
    answered: bool,
    rx_cmd: Option<Command>,
    last_cmd: Option<RobotCommand>,
    last_jimp: Option<JointImpedance>,
    misses: u64,
    cmd_q: JointVector,
    cmd_pose: Isometry3<f64>,
    cmd_tau: JointVector,
    report: Fri1EmulatorReport,
    rx: [u8; 2048],
    /// The simulated demonstrator's hand (hand-guiding program).
    guide: Option<crate::guide::GuidedArm>,
    /// The arm's F/T sensor (`[robot.emulator.ft]`).
    ft: Option<crate::ft::FtStream>,
}

/// A running FRI 1.x emulator.
pub struct Fri1EmulatorHandle {
    addr: SocketAddr,
    ft_addr: Option<SocketAddr>,
    stop: Arc<AtomicBool>,
    join: Option<JoinHandle<Fri1EmulatorReport>>,
}

impl Fri1EmulatorHandle {
    /// The emulator's UDP address.
    pub fn local_addr(&self) -> SocketAddr {
        self.addr
    }
    /// The address of its F/T sensor's RDT stream (`[robot.emulator.ft]`).
    pub fn ft_addr(&self) -> Option<SocketAddr> {
        self.ft_addr
    }
    /// Stops the emulator and returns its report.
    pub fn stop(mut self) -> Fri1EmulatorReport {
        self.stop.store(true, Ordering::SeqCst);
        self.join_inner()
    }
    /// Waits until the emulator ends (`max_cycles`) and returns its report.
    pub fn join(mut self) -> Fri1EmulatorReport {
        self.join_inner()
    }
    fn join_inner(&mut self) -> Fri1EmulatorReport {
        match self.join.take().map(|j| j.join()) {
            Some(Ok(r)) => r,
            _ => Fri1EmulatorReport {
                error: Some("the emulator thread panicked".into()),
                ..Default::default()
            },
        }
    }
}

impl Drop for Fri1EmulatorHandle {
    fn drop(&mut self) {
        self.stop.store(true, Ordering::SeqCst);
        if let Some(j) = self.join.take() {
            let _ = j.join();
        }
    }
}

/// The rotation of a commanded 3×4 frame (row-major, translation at 3, 7,
/// 11) is orthonormal within 1e-3 (`‖RᵀR − I‖_max`, f32 quantisation is
/// ~1e-7): a controller refuses a frame that is not a pose.
fn rotation_ok(a: &[f32; 12]) -> bool {
    let r = |i: usize, j: usize| a[4 * i + j] as f64;
    (0..3).all(|p| {
        (0..3).all(|q| {
            let d: f64 = (0..3).map(|i| r(i, p) * r(i, q)).sum();
            (d - if p == q { 1.0 } else { 0.0 }).abs() <= 1e-3
        })
    })
}

fn finite(a: &[f32]) -> bool {
    a.iter().all(|x| x.is_finite())
}

/// Why a command was invalid for the control strategy.
#[derive(Debug, Clone, Copy, PartialEq, Eq)]
enum Fri1Invalid {
    Missing,
    NonFinite,
    OutOfRange,
    NotInStrategy,
}

/// Invalid commands by reason (each drops to monitor mode).
#[derive(Debug, Clone, Copy, Default, PartialEq, Eq)]
pub struct Fri1InvalidCommands {
    /// A field the strategy needs is not flagged (JNTPOS, CARTPOS).
    pub missing: u64,
    /// A non-finite value in a flagged field.
    pub non_finite: u64,
    /// A stiffness < 0, a damping outside [0, 1], a frame that is no
    /// rotation.
    pub out_of_range: u64,
    /// A field the strategy does not take (JNTTRQ outside joint impedance).
    pub not_in_strategy: u64,
}

/// The FRI 1.x emulator runs the LWR 4+: a bundled LBR iiwa / Med model is
/// refused, naming it.
pub(crate) fn check_fri1_arm(sp: &taskframe_robot_sim::lwr::LwrParams) -> Result<(), String> {
    if sp.urdf.is_some() {
        return Ok(());
    }
    let name = sp.model.as_deref().unwrap_or("lwr4+");
    let b = taskframe_robot_model::models::bundled_or_err(name)?;
    taskframe_robot_kuka_fri::model::check_family(b, taskframe_robot_model::Family::Lwr4)
        .map_err(|(_, m)| format!("the emulated arm: {m}"))
}

impl Fri1Emulator {
    /// The address of its F/T sensor's RDT stream (`[robot.emulator.ft]`).
    pub fn ft_addr(&self) -> Option<SocketAddr> {
        self.ft.as_ref().map(crate::ft::FtStream::local_addr)
    }

    /// An emulator with `p` around `sim`; binds the socket.
    pub fn new(p: Fri1EmulatorParams, sim: SimLwr) -> Result<Fri1Emulator, String> {
        if p.period_ms == 0 || p.period_ms > 100 {
            return Err("`period_ms` must be 1 to 100".into());
        }
        if !(2..=100_000).contains(&p.quality_window) {
            return Err("`quality_window` must be 2 to 100000".into());
        }
        p.faults.check().map_err(|(_, m)| m)?;
        check_fri1_arm(sim.params())?;
        if (sim.params().period_s - p.period_ms as f64 * 1e-3).abs() > 1e-12 {
            return Err(format!(
                "the simulation's period_s ({} s) differs from period_ms ({} ms)",
                sim.params().period_s,
                p.period_ms
            ));
        }
        let client: SocketAddr = p.client.parse().map_err(|_| {
            format!(
                "`client` must be an address such as \"127.0.0.1:49938\", not \"{}\"",
                p.client
            )
        })?;
        let socket =
            UdpSocket::bind(p.bind.as_str()).map_err(|e| format!("bind {}: {e}", p.bind))?;
        Ok(Fri1Emulator {
            window: vec![false; p.quality_window as usize],
            w_next: 0,
            w_filled: 0,
            socket,
            client,
            faults: FaultInjector::new(p.faults.clone()),
            state: RobotState::default(),
            iface: STATE_MON,
            quality: QUALITY_UNACCEPTABLE,
            seq: 0,
            last_refl: 0,
            good_run: 0,
            sent_at: Instant::now(),
            latency: 0.0,
            answered: false,
            rx_cmd: None,
            last_cmd: None,
            last_jimp: None,
            misses: 0,
            cmd_q: sim.start_q(),
            cmd_pose: Isometry3::identity(),
            cmd_tau: JointVector::zeros(),
            report: Fri1EmulatorReport::default(),
            rx: [0; 2048],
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
    pub fn spawn(p: Fri1EmulatorParams, sim: SimLwr) -> Result<Fri1EmulatorHandle, String> {
        let mut e = Fri1Emulator::new(p, sim)?;
        let addr = e.socket.local_addr().map_err(|x| x.to_string())?;
        let ft_addr = e.ft_addr();
        let stop = Arc::new(AtomicBool::new(false));
        let s2 = stop.clone();
        let join = std::thread::Builder::new()
            .name("fri1-emulator".into())
            .spawn(move || e.run(&s2))
            .map_err(|x| x.to_string())?;
        Ok(Fri1EmulatorHandle {
            addr,
            ft_addr,
            stop,
            join: Some(join),
        })
    }

    /// Runs until `stop` is set or `max_cycles` is reached.
    pub fn run(&mut self, stop: &AtomicBool) -> Fri1EmulatorReport {
        if let Err(e) = self.sim.start(&mut self.state) {
            self.report.error = Some(e.to_string());
            return std::mem::take(&mut self.report);
        }
        // The F/T sensor reads the start state from its first record on.
        if let Some(f) = &mut self.ft {
            f.update(&self.state);
        }
        self.cmd_q = self.state.q;
        self.cmd_pose = self.state.pose;
        let period = Duration::from_micros(self.p.period_ms as u64 * 1000);
        let t0 = Instant::now();
        let mut k: u64 = 0;
        while !stop.load(Ordering::Relaxed)
            && self.p.max_cycles.is_none_or(|m| k < m)
            && !self.guide.as_ref().is_some_and(|g| g.done(self.state.time))
        {
            self.answered = false;
            self.rx_cmd = None;
            let delivered = self.send_measurement(k);
            match self.p.pacing {
                Pacing::Realtime => self.collect(None, t0 + crate::faults::periods(period, k + 1)),
                Pacing::Lockstep => {
                    let wait = delivered.then(|| {
                        Instant::now() + Duration::from_millis(self.p.answer_timeout_ms as u64)
                    });
                    self.collect(wait, Instant::now());
                }
            }
            if !self.answered {
                self.misses += 1;
            }
            self.push_quality(self.answered);
            if let Err(e) = self.step(k) {
                self.report.error = Some(e);
                break;
            }
            k += 1;
        }
        // friClose: the interface goes OFF; one last measurement says so
        // (past the fault injection).
        // Not counted in `sent` nor in `transitions` (the run's own state
        // changes): `closed` says it went out.
        self.iface = 0;
        let mut m = Measurement::default();
        self.fill(&mut m);
        let mut out = [0u8; MSR_SIZE];
        m.encode(&mut out);
        self.seq = self.seq.wrapping_add(1);
        self.report.wire.closed = self.socket.send_to(&out, self.client).is_ok();
        self.report.cycles = k;
        self.report.final_state = Some(self.state);
        self.report.injected = self.faults.counters();
        self.report.ft_records = self.ft.as_ref().map(crate::ft::FtStream::sent);
        self.sim.ground_truth(&mut self.report.truth);
        std::mem::take(&mut self.report)
    }

    fn push_quality(&mut self, ok: bool) {
        let n = self.window.len();
        self.window[self.w_next] = ok;
        self.w_next = (self.w_next + 1) % n;
        self.w_filled = (self.w_filled + 1).min(n);
        let good = self
            .window
            .iter()
            .take(self.w_filled.max(1))
            .filter(|x| **x)
            .count();
        // The window is circular; while filling, only the first w_filled
        // slots are written.
        self.quality = if self.w_filled * 2 < n {
            QUALITY_UNACCEPTABLE
        } else {
            let r = good as f64 / self.w_filled as f64;
            if r >= 0.98 {
                QUALITY_PERFECT
            } else if r >= 0.85 {
                QUALITY_OK
            } else if r >= 0.6 {
                QUALITY_BAD
            } else {
                QUALITY_UNACCEPTABLE
            }
        };
    }

    fn transition(&mut self, k: u64, s: u16) {
        if s != self.iface {
            if self.iface == STATE_CMD {
                self.report.drops_to_monitoring += 1;
            }
            self.iface = s;
            self.good_run = 0;
            self.report.transitions.push((k, s));
        }
    }

    /// The simulation command of answer `c` in the control strategy (and
    /// the commanded joint impedance, JNT_IMP with JNTSTIFF / JNTDAMP), or
    /// `None` when it is invalid.
    fn to_robot_command(
        &self,
        c: &Command,
    ) -> Result<(RobotCommand, Option<JointImpedance>), Fri1Invalid> {
        let f = c.cmd_flags;
        let mut r = RobotCommand::default();
        match self.p.control {
            Fri1Control::CartImp => {
                if f & FLAG_CARTPOS == 0 {
                    return Err(Fri1Invalid::Missing);
                }
                if !finite(&c.cart_pos) {
                    return Err(Fri1Invalid::NonFinite);
                }
                if !rotation_ok(&c.cart_pos) {
                    return Err(Fri1Invalid::OutOfRange);
                }
                r.flags = CommandFlags::CARTESIAN_IMPEDANCE;
                r.pose = array_to_frame(&c.cart_pos);
                r.twist = Vector6::zeros();
                r.stiffness = if f & FLAG_CARTSTIFF != 0 {
                    if !finite(&c.cart_stiffness) {
                        return Err(Fri1Invalid::NonFinite);
                    }
                    if c.cart_stiffness.iter().any(|k| *k < 0.0) {
                        return Err(Fri1Invalid::OutOfRange);
                    }
                    Vector6::from_fn(|i, _| c.cart_stiffness[i] as f64)
                } else {
                    Vector6::new(2000.0, 2000.0, 2000.0, 200.0, 200.0, 200.0)
                };
                r.damping_ratio = if f & FLAG_CARTDAMP != 0 {
                    if !finite(&c.cart_damping) {
                        return Err(Fri1Invalid::NonFinite);
                    }
                    if c.cart_damping.iter().any(|d| !(0.0..=1.0).contains(d)) {
                        return Err(Fri1Invalid::OutOfRange);
                    }
                    Vector6::from_fn(|i, _| c.cart_damping[i] as f64)
                } else {
                    Vector6::from_element(0.7)
                };
                if f & FLAG_TCPFT != 0 {
                    if !finite(&c.add_tcp_ft) {
                        return Err(Fri1Invalid::NonFinite);
                    }
                    r.flags = r.flags | CommandFlags::WRENCH;
                    r.wrench = wrench_from_fri1(&c.add_tcp_ft);
                }
            }
            Fri1Control::JntImp | Fri1Control::Position => {
                if f & FLAG_JNTPOS == 0 {
                    return Err(Fri1Invalid::Missing);
                }
                if !finite(&c.jnt_pos) {
                    return Err(Fri1Invalid::NonFinite);
                }
                r.flags = CommandFlags::JOINT_POSITION;
                r.q = JointVector::from_fn(|i, _| c.jnt_pos[i] as f64);
                if f & FLAG_JNTTRQ != 0 {
                    if self.p.control != Fri1Control::JntImp {
                        return Err(Fri1Invalid::NotInStrategy);
                    }
                    if !finite(&c.add_jnt_trq) {
                        return Err(Fri1Invalid::NonFinite);
                    }
                    r.flags = r.flags | CommandFlags::JOINT_TORQUE;
                    r.tau = JointVector::from_fn(|i, _| c.add_jnt_trq[i] as f64);
                }
                if self.p.control == Fri1Control::JntImp && f & (FLAG_JNTSTIFF | FLAG_JNTDAMP) != 0
                {
                    let sp = self.sim.params();
                    let k = if f & FLAG_JNTSTIFF != 0 {
                        if !finite(&c.jnt_stiffness) {
                            return Err(Fri1Invalid::NonFinite);
                        }
                        if c.jnt_stiffness.iter().any(|v| *v < 0.0) {
                            return Err(Fri1Invalid::OutOfRange);
                        }
                        JointVector::from_fn(|i, _| c.jnt_stiffness[i] as f64)
                    } else {
                        JointVector::from_column_slice(&sp.joint_stiffness)
                    };
                    let zeta = if f & FLAG_JNTDAMP != 0 {
                        if !finite(&c.jnt_damping) {
                            return Err(Fri1Invalid::NonFinite);
                        }
                        if !c.jnt_damping.iter().all(|v| (0.0..=1.0).contains(v)) {
                            return Err(Fri1Invalid::OutOfRange);
                        }
                        Some(JointVector::from_fn(|i, _| c.jnt_damping[i] as f64))
                    } else {
                        None
                    };
                    let d_abs = JointVector::from_column_slice(&sp.joint_damping);
                    return Ok((r, Some(JointImpedance { k, zeta, d_abs })));
                }
            }
        }
        Ok((r, None))
    }

    /// The command given to the simulation: the emulated joint impedance
    /// law turns `cmd` (joint set point + additional torques) into a pure
    /// `JOINT_TORQUE` command.
    fn sim_command(&self, cmd: &RobotCommand, jimp: Option<&JointImpedance>) -> RobotCommand {
        let Some(ji) = jimp else {
            return *cmd;
        };
        let s = &self.state;
        let tau_add = if cmd.flags.contains(CommandFlags::JOINT_TORQUE) {
            cmd.tau
        } else {
            JointVector::zeros()
        };
        RobotCommand {
            flags: CommandFlags::JOINT_TORQUE,
            tau: ji.torque(&cmd.q, &s.q, &s.qd, &s.mass_matrix, &tau_add),
            ..RobotCommand::default()
        }
    }

    fn step(&mut self, k: u64) -> Result<(), String> {
        // State machine on this cycle's quality and answer.
        if self.iface == STATE_CMD {
            if let Some(c) = self.rx_cmd {
                match self.to_robot_command(&c) {
                    Ok((r, ji)) => {
                        self.last_cmd = Some(r);
                        self.last_jimp = ji;
                    }
                    Err(why) => {
                        let inv = &mut self.report.invalid;
                        match why {
                            Fri1Invalid::Missing => inv.missing += 1,
                            Fri1Invalid::NonFinite => inv.non_finite += 1,
                            Fri1Invalid::OutOfRange => inv.out_of_range += 1,
                            Fri1Invalid::NotInStrategy => inv.not_in_strategy += 1,
                        }
                        self.report.invalid_commands += 1;
                        self.transition(k, STATE_MON);
                    }
                }
            }
            if self.quality < QUALITY_BAD {
                self.transition(k, STATE_MON);
            }
        }
        let cmd = match (self.iface, self.last_cmd) {
            (STATE_CMD, Some(c)) => {
                self.report.commanding_cycles += 1;
                c
            }
            _ => RobotCommand {
                flags: CommandFlags::HOLD,
                ..RobotCommand::default()
            },
        };
        self.cmd_tau = if cmd.flags.contains(CommandFlags::JOINT_TORQUE) {
            cmd.tau
        } else {
            JointVector::zeros()
        };
        if cmd.flags.contains(CommandFlags::JOINT_POSITION) {
            self.cmd_q = cmd.q;
        }
        if cmd.flags.contains(CommandFlags::CARTESIAN_IMPEDANCE) {
            self.cmd_pose = cmd.pose;
        }
        let jimp = if self.iface == STATE_CMD {
            self.last_jimp
        } else {
            None
        };
        let sim_cmd = match &mut self.guide {
            // A hand-guiding KRL program: the hand's torques, the remote's
            // commands answered but not applied.
            Some(g) => g.command(&self.state, self.quality >= QUALITY_OK || self.answered),
            None => self.sim_command(&cmd, jimp.as_ref()),
        };
        self.sim
            .cycle(&sim_cmd, &mut self.state)
            .map_err(|e| e.to_string())?;
        while self.sim.poll_event().is_some() {}
        // The F/T sensor reads the contact (before the KRC's estimate
        // replaces the state's wrench below).
        if let Some(f) = &mut self.ft {
            f.update(&self.state);
        }
        if let Some(g) = &mut self.guide {
            // The KRC's estExtTcpFT is its estimate from the external joint
            // torques (what the hand-guided arm's torque sensing gives).
            g.sense(&mut self.state);
            let w = taskframe_robot_kuka_fri::model::ClientModel::wrench_from_external_torque(
                &self.state.jacobian,
                &self.state.tau_external,
            );
            self.state.wrench = w;
        }
        if self.iface != STATE_CMD {
            self.cmd_q = self.state.q;
            self.cmd_pose = self.state.pose;
            self.last_cmd = None;
            self.last_jimp = None;
            if self.quality >= QUALITY_OK {
                self.good_run += 1;
                if self.good_run >= self.p.command_after {
                    self.transition(k, STATE_CMD);
                }
            } else {
                self.good_run = 0;
            }
        }
        Ok(())
    }

    fn fill(&self, m: &mut Measurement) {
        let s = &self.state;
        let period = self.p.period_ms as f32 * 1e-3;
        m.header = Header {
            send_seq_count: self.seq,
            refl_seq_count: self.last_refl,
            packet_size: MSR_SIZE as u16,
            datagram_id: MSR_ID,
        };
        m.timestamp = s.time as f32;
        m.state = self.iface;
        m.quality = self.quality;
        m.desired_msr_sample_time = period;
        m.desired_cmd_sample_time = period;
        let n = self.w_filled.max(1);
        let rate = self.window.iter().take(n).filter(|x| **x).count() as f32 / n as f32;
        m.stats = [rate, self.latency, 0.0, 1.0 - rate];
        m.miss_counter = self.misses as u32;
        m.robot_state = [0x7f, self.p.control.code(), 0, 0];
        m.temperature = [30.0; 7];
        for i in 0..7 {
            m.msr_jnt_pos[i] = s.q[i] as f32;
            m.cmd_jnt_pos[i] = self.cmd_q[i] as f32;
            m.msr_jnt_trq[i] = s.tau_measured[i] as f32;
            m.est_ext_jnt_trq[i] = s.tau_external[i] as f32;
            for r in 0..6 {
                m.jacobian[7 * r + i] = s.jacobian[(r, i)] as f32;
            }
            for j in 0..7 {
                m.mass_matrix[7 * i + j] = s.mass_matrix[(i, j)] as f32;
            }
        }
        m.msr_cart_pos = frame_to_array(&s.pose);
        m.cmd_cart_pos = frame_to_array(&self.cmd_pose);
        m.est_ext_tcp_ft = wrench_to_fri1(&s.wrench);
    }

    /// Sends measurement k through the fault injector; `true` when it went
    /// out now and intact (an answer to it is expected).
    fn send_measurement(&mut self, k: u64) -> bool {
        let mut m = Measurement::default();
        self.fill(&mut m);
        let mut out = [0u8; MSR_SIZE];
        m.encode(&mut out);
        self.sent_at = Instant::now();
        self.seq = self.seq.wrapping_add(1);
        let o = self.faults.send(k, &out, &self.socket, self.client);
        self.report.sent += o.datagrams;
        if o.lost {
            self.report.injected_losses += 1;
        }
        o.delivered
    }

    /// Receives answers: blocking until `wait` for the answer to the
    /// current measurement (lockstep), then non-blocking until `poll_end`
    /// (realtime: the end of the period; see [`recv_before`]).
    fn collect(&mut self, wait: Option<Instant>, poll_end: Instant) {
        if let Some(deadline) = wait {
            while let Some(n) = recv_before(&self.socket, &mut self.rx, deadline, true) {
                self.handle_answer(n);
                if self.answered {
                    return;
                }
            }
        }
        while let Some(n) = recv_before(&self.socket, &mut self.rx, poll_end, false) {
            self.handle_answer(n);
        }
    }

    /// Handles one answer datagram of `n` bytes.
    fn handle_answer(&mut self, n: usize) {
        if self.faults.drop_answer() {
            return;
        }
        match Command::decode(&self.rx[..n]) {
            Ok(c) => {
                self.report.answers += 1;
                self.last_refl = c.header.send_seq_count;
                if c.header.refl_seq_count == self.seq.wrapping_sub(1) && !self.answered {
                    self.answered = true;
                    self.report.in_time += 1;
                    self.latency = self.sent_at.elapsed().as_secs_f32();
                    self.rx_cmd = Some(c);
                }
            }
            Err(_) => self.report.bad_answers += 1,
        }
    }
}

#[cfg(test)]
mod tests {
    use super::*;

    /// The FRI 1.x joint impedance law by hand, for one joint:
    /// τ = K (q_cmd − q) − D q̇ + τ_add with D = 2 ζ √(K M_jj).
    #[test]
    fn joint_impedance_is_the_fri1_law() {
        let mut m = JointMatrix::identity();
        m[(2, 2)] = 0.25;
        let imp = JointImpedance {
            k: JointVector::repeat(400.0),
            zeta: Some(JointVector::repeat(0.5)),
            d_abs: JointVector::repeat(99.0),
        };
        let q_cmd = JointVector::repeat(0.1);
        let q = JointVector::zeros();
        let qd = JointVector::repeat(2.0);
        let tau_add = JointVector::repeat(1.0);
        let t = imp.torque(&q_cmd, &q, &qd, &m, &tau_add);
        // Joint 0: M = 1, D = 2 · 0.5 · √400 = 20: 40 − 40 + 1 = 1.
        assert!((t[0] - 1.0).abs() < 1e-12, "{}", t[0]);
        // Joint 2: M = 0.25, D = 2 · 0.5 · √100 = 10: 40 − 20 + 1 = 21.
        assert!((t[2] - 21.0).abs() < 1e-12, "{}", t[2]);
        // Without ratios the absolute damping is used: 40 − 198 + 1.
        let abs = JointImpedance { zeta: None, ..imp };
        let t = abs.torque(&q_cmd, &q, &qd, &m, &tau_add);
        assert!((t[0] - (40.0 - 198.0 + 1.0)).abs() < 1e-12, "{}", t[0]);
    }

    #[test]
    fn an_empty_table_gives_the_documented_defaults() {
        let p: Fri1EmulatorParams = toml::from_str("").unwrap();
        assert_eq!(p, Fri1EmulatorParams::default());
        let doc = |k: &str| {
            FRI1_EMULATOR_DOCS
                .iter()
                .find(|d| d.name == k)
                .unwrap()
                .default
        };
        assert_eq!(doc("period_ms"), p.period_ms.to_string());
        assert_eq!(doc("command_after"), p.command_after.to_string());
        assert_eq!(doc("quality_window"), p.quality_window.to_string());
        // The Sunrise emulator's key is not one of FRI 1.x's.
        assert!(toml::from_str::<Fri1EmulatorParams>("send_period_ms = 1").is_err());
    }
}
