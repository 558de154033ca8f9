//! FRI 1.x client (LWR 4+ / KRC2lr, protocol facts §B): the remote side of
//! the fixed-struct protocol of [`crate::fri1`], as a
//! [`RobotBackend`].
//!
//! The client binds `bind:port` (default `0.0.0.0:49938`), and answers every
//! measurement datagram with exactly one command datagram to its sender
//! (sendSeqCount = own counter + 1, reflSeqCount = the measurement's
//! sendSeqCount). Datagrams of the wrong size, `packetSize` or id are
//! dropped and counted ([`Fri1Counters::bad_datagrams`]). Measurements
//! queued behind a newer one (the client paused) are skipped: the newest
//! is answered ([`Fri1Counters::stale`]).
//!
//! - Monitor mode (state MON, or a `HOLD` / refused command): the answer
//!   mirrors the controller, jntPos = cmdJntPos + cmdJntPosFriOffset and
//!   cartPos = msrCartPos (facts §B), so switching to command mode is
//!   bumpless.
//! - Command mode, control strategy CART_IMP (2): a `CARTESIAN_IMPEDANCE`
//!   command is sent as cartPos = x_d (3×4 row-major, translation at 3, 7,
//!   11), cartStiffness = K, cartDamping = the damping ratios, and with
//!   `WRENCH` addTcpFT = the force loop's output (reordered to Fx, Fy, Fz,
//!   Tz, Ty, Tx) — the mapping of the paper's hybrid controller given in
//!   the facts. K is clamped to [0, 5000] N/m and [0, 300] N·m/rad, the
//!   damping ratios to [0, 1], forces and moments to `max_force_n` /
//!   `max_moment_nm`.
//! - Command mode, JNT_IMP (3) or POSITION (1): `JOINT_POSITION` → jntPos,
//!   `JOINT_TORQUE` (JNT_IMP only) → addJntTrq (clamped to the model's
//!   torque limits).
//! - A command that does not fit the controller's strategy or is not
//!   finite is answered with the mirror (the robot holds) and refused with
//!   [`RobotError::InvalidCommand`]; NaN is never sent.
//!
//! The state is computed in f64 from the measured joint positions with the
//! client model ([`ClientModel`], like the Sunrise client); the joint
//! velocity is the backward difference of msrJntPos over the measurement
//! sample time; the wrench is estExtTcpFT (reordered to `[F; M]`).
//! Frames are those of the controller's KRL `$BASE`/`$TOOL`, which must be
//! the recipe's task frame and TCP (the emulator uses the task frame).

use std::io::ErrorKind;
use std::net::{SocketAddr, UdpSocket};
use std::time::{Duration, Instant};

use nalgebra::{Isometry3, Matrix3, Rotation3, Translation3, UnitQuaternion, Vector6};
use taskframe_core::robot::{
    CommandFlags, JointVector, RobotBackend, RobotCommand, RobotError, RobotInfo, RobotState,
    StateFlags,
};

use taskframe_core::params::PluginParams;
use taskframe_core::RecipeError;

use crate::client::FriParams;
use crate::fri1::{
    Command, Measurement, CMD_SIZE, FLAG_CARTDAMP, FLAG_CARTPOS, FLAG_CARTSTIFF, FLAG_JNTPOS,
    FLAG_JNTTRQ, FLAG_TCPFT,
};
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

/// Parameters of the FRI 1.x client.
#[derive(Debug, Clone, PartialEq)]
pub struct Fri1Params {
    /// Local address to bind.
    pub bind: String,
    /// Local UDP port (facts §B: 49938; 0 = ephemeral).
    pub port: u16,
    /// Longest wait for a measurement, ms (then the cycle fails).
    pub receive_timeout_ms: u64,
    /// Longest wait in `start` for command mode, s.
    pub connect_timeout_s: f64,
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
}

impl Default for Fri1Params {
    fn default() -> Self {
        let s = FriParams::default();
        Fri1Params {
            bind: "0.0.0.0".into(),
            port: 49938,
            receive_timeout_ms: 500,
            connect_timeout_s: 20.0,
            tool: s.tool,
            task_frame_xyz: s.task_frame_xyz,
            task_frame_rpy: s.task_frame_rpy,
            max_force_n: s.max_force_n,
            max_moment_nm: s.max_moment_nm,
        }
    }
}

/// What the FRI 1.x client counted.
#[derive(Debug, Clone, Copy, Default, PartialEq, Eq)]
pub struct Fri1Counters {
    /// Valid measurements received.
    pub received: u64,
    /// Datagrams dropped: wrong size, `packetSize` or id.
    pub bad_datagrams: u64,
    /// Commands sent.
    pub sent: u64,
    /// Measurements skipped unanswered because a newer one was queued.
    pub stale: u64,
    /// Commands answered with the mirror although commanding was asked
    /// (monitor mode, refused command).
    pub mirrored: u64,
}

/// The FRI 1.x client backend.
pub struct Fri1Client {
    p: Fri1Params,
    model: ClientModel,
    sock: Option<UdpSocket>,
    peer: Option<SocketAddr>,
    msr: Measurement,
    have_msr: bool,
    seq: u16,
    last_q: JointVector,
    cycle: u64,
    counters: Fri1Counters,
    buf: [u8; 2048],
}

/// A pose as the 3×4 row-major f32 frame of FRI 1.x (translation at 3,
/// 7, 11).
pub fn frame_to_array(p: &Isometry3<f64>) -> [f32; 12] {
    let r = p.rotation.to_rotation_matrix();
    let t = p.translation.vector;
    let mut a = [0f32; 12];
    for i in 0..3 {
        for j in 0..3 {
            a[4 * i + j] = r[(i, j)] as f32;
        }
        a[4 * i + 3] = t[i] as f32;
    }
    a
}

/// The pose of a 3×4 row-major frame (the rotation re-orthonormalised,
/// since f32 rows are not exactly orthonormal: the rotation closest to the
/// matrix, nalgebra's `Rotation3::from_matrix_eps`, started from the
/// quaternion of the raw matrix).
pub fn array_to_frame(a: &[f32; 12]) -> Isometry3<f64> {
    let m = Matrix3::from_fn(|i, j| a[4 * i + j] as f64);
    // Start from the quaternion of the raw matrix (close), then refine.
    let guess = UnitQuaternion::from_rotation_matrix(&Rotation3::from_matrix_unchecked(m));
    let r = Rotation3::from_matrix_eps(&m, 1e-12, 100, guess.to_rotation_matrix());
    Isometry3::from_parts(
        Translation3::new(a[3] as f64, a[7] as f64, a[11] as f64),
        UnitQuaternion::from_rotation_matrix(&r),
    )
}

/// `[F; M]` (Fx, Fy, Fz, Mx, My, Mz) → FRI 1.x order Fx, Fy, Fz, Tz, Ty, Tx.
pub fn wrench_to_fri1(w: &Vector6<f64>) -> [f32; 6] {
    [
        w[0] as f32,
        w[1] as f32,
        w[2] as f32,
        w[5] as f32,
        w[4] as f32,
        w[3] as f32,
    ]
}

/// FRI 1.x order Fx, Fy, Fz, Tz, Ty, Tx → `[F; M]`.
pub fn wrench_from_fri1(a: &[f32; 6]) -> Vector6<f64> {
    Vector6::new(
        a[0] as f64,
        a[1] as f64,
        a[2] as f64,
        a[5] as f64,
        a[4] as f64,
        a[3] as f64,
    )
}

impl Fri1Client {
    /// A client with parameters `p` (not bound yet).
    pub fn new(p: Fri1Params) -> Result<Fri1Client, String> {
        let model = ClientModel::new(&p.tool, isometry(p.task_frame_xyz, p.task_frame_rpy))?;
        Ok(Fri1Client {
            p,
            model,
            sock: None,
            peer: None,
            msr: Measurement::default(),
            have_msr: false,
            seq: 0,
            last_q: JointVector::zeros(),
            cycle: 0,
            counters: Fri1Counters::default(),
            buf: [0; 2048],
        })
    }

    /// The FRI 1.x client of a `kuka-fri` `[robot]` table with
    /// `sdk = "fri1"` (the hook in the plugin's build): `bind`, `port`
    /// (set 49938 for a KRC2lr), `receive_timeout_ms`, `connect_timeout_s`,
    /// `tool`, `task_frame_xyz`, `task_frame_rpy`, `max_force_n`,
    /// `max_moment_nm` are used; the Sunrise-only keys (`overlay`,
    /// `send_period_ms`, `receive_multiplier`, `connection_timeout_ms`,
    /// `max_missed`, `on_outage`, `recover_cycles`) are accepted and ignored.
    pub fn from_params(params: &PluginParams) -> Result<Fri1Client, RecipeError> {
        let p: FriParams = params.parse()?;
        if p.bind.parse::<std::net::IpAddr>().is_err() {
            return Err(params.error("bind", "`bind` must be an IP address such as \"0.0.0.0\""));
        }
        if p.receive_timeout_ms == 0 {
            return Err(params.error(
                "receive_timeout_ms",
                "`receive_timeout_ms` must be at least 1",
            ));
        }
        if !(p.connect_timeout_s.is_finite() && p.connect_timeout_s > 0.0) {
            return Err(params.error(
                "connect_timeout_s",
                "`connect_timeout_s` must be a positive number of seconds",
            ));
        }
        for (k, v) in [
            ("task_frame_xyz", p.task_frame_xyz),
            ("task_frame_rpy", p.task_frame_rpy),
        ] {
            if v.iter().any(|x| !x.is_finite()) {
                return Err(params.error(k, format!("`{k}` must be finite numbers")));
            }
        }
        for (k, v) in [
            ("max_force_n", p.max_force_n),
            ("max_moment_nm", p.max_moment_nm),
        ] {
            if !(v.is_finite() && v > 0.0) {
                return Err(params.error(k, format!("`{k}` must be a positive number")));
            }
        }
        Fri1Client::new(Fri1Params {
            bind: p.bind,
            port: p.port,
            receive_timeout_ms: p.receive_timeout_ms as u64,
            connect_timeout_s: p.connect_timeout_s,
            tool: p.tool,
            task_frame_xyz: p.task_frame_xyz,
            task_frame_rpy: p.task_frame_rpy,
            max_force_n: p.max_force_n,
            max_moment_nm: p.max_moment_nm,
        })
        .map_err(|e| params.error("tool", e))
    }

    /// Binds the UDP socket (once) and returns its address.
    pub fn bind(&mut self) -> std::io::Result<SocketAddr> {
        if self.sock.is_none() {
            let s = UdpSocket::bind((self.p.bind.as_str(), self.p.port))?;
            s.set_read_timeout(Some(Duration::from_millis(
                self.p.receive_timeout_ms.max(1),
            )))?;
            self.sock = Some(s);
        }
        self.sock.as_ref().map_or_else(
            || Err(std::io::Error::other("not bound")),
            |s| s.local_addr(),
        )
    }

    /// The counters so far.
    pub fn counters(&self) -> Fri1Counters {
        self.counters
    }

    /// The last measurement received.
    pub fn measurement(&self) -> &Measurement {
        &self.msr
    }

    /// Receives the next valid measurement before `deadline`, dropping and
    /// counting bad datagrams.
    fn receive(&mut self, deadline: Instant) -> Result<(), RobotError> {
        let Some(sock) = self.sock.as_ref() else {
            return Err(RobotError::NotStarted("kuka-fri"));
        };
        loop {
            let now = Instant::now();
            if now >= deadline {
                return Err(RobotError::Connection(
                    "no FRI 1.x measurement in time".into(),
                ));
            }
            let _ = sock.set_read_timeout(Some((deadline - now).max(Duration::from_micros(100))));
            match sock.recv_from(&mut self.buf) {
                Ok((n, from)) => match Measurement::decode(&self.buf[..n]) {
                    Ok(m) => {
                        self.msr = m;
                        self.have_msr = true;
                        self.peer = Some(from);
                        self.counters.received += 1;
                        self.take_newest();
                        return Ok(());
                    }
                    Err(_) => self.counters.bad_datagrams += 1,
                },
                Err(e) if matches!(e.kind(), ErrorKind::WouldBlock | ErrorKind::TimedOut) => {}
                Err(e) => return Err(RobotError::Connection(e.to_string())),
            }
        }
    }

    /// Skips measurements queued behind the one just received (after a
    /// pause of the client): the newest is answered, the older ones are
    /// counted as `stale`.
    fn take_newest(&mut self) {
        let Some(sock) = self.sock.as_ref() else {
            return;
        };
        if sock.set_nonblocking(true).is_err() {
            return;
        }
        while let Ok((n, from)) = sock.recv_from(&mut self.buf) {
            match Measurement::decode(&self.buf[..n]) {
                Ok(m) => {
                    self.msr = m;
                    self.peer = Some(from);
                    self.counters.received += 1;
                    self.counters.stale += 1;
                }
                Err(_) => self.counters.bad_datagrams += 1,
            }
        }
        let _ = sock.set_nonblocking(false);
    }

    fn mirror(&self, c: &mut Command) {
        let m = &self.msr;
        c.cmd_flags = FLAG_JNTPOS | FLAG_CARTPOS;
        for i in 0..7 {
            c.jnt_pos[i] = m.cmd_jnt_pos[i] + m.cmd_jnt_pos_fri_offset[i];
        }
        c.cart_pos = m.msr_cart_pos;
    }

    /// Fills the answer `c` for `command`; `Err` = mirrored and refused.
    fn fill_command(&self, command: &RobotCommand, c: &mut Command) -> Result<(), &'static str> {
        if self.msr.state != STATE_CMD || command.flags.contains(CommandFlags::HOLD) {
            self.mirror(c);
            return Ok(());
        }
        if !command.is_finite() {
            self.mirror(c);
            return Err("non-finite FRI 1.x command");
        }
        let f = command.flags;
        match self.msr.robot_state[1] {
            CONTROL_CART_IMP => {
                if !f.contains(CommandFlags::CARTESIAN_IMPEDANCE) {
                    self.mirror(c);
                    return Err(
                        "FRI 1.x Cartesian impedance mode needs a CARTESIAN_IMPEDANCE command",
                    );
                }
                c.cmd_flags = FLAG_CARTPOS | FLAG_CARTSTIFF | FLAG_CARTDAMP;
                c.cart_pos = frame_to_array(&command.pose);
                for i in 0..6 {
                    let kmax = if i < 3 { 5000.0 } else { 300.0 };
                    c.cart_stiffness[i] = command.stiffness[i].clamp(0.0, kmax) as f32;
                    c.cart_damping[i] = command.damping_ratio[i].clamp(0.0, 1.0) as f32;
                }
                if f.contains(CommandFlags::WRENCH) {
                    let (fm, mm) = (self.p.max_force_n, self.p.max_moment_nm);
                    let w = Vector6::from_fn(|i, _| {
                        let l = if i < 3 { fm } else { mm };
                        command.wrench[i].clamp(-l, l)
                    });
                    c.cmd_flags |= FLAG_TCPFT;
                    c.add_tcp_ft = wrench_to_fri1(&w);
                }
                Ok(())
            }
            mode @ (CONTROL_JNT_IMP | CONTROL_POSITION) => {
                if !f.contains(CommandFlags::JOINT_POSITION) {
                    self.mirror(c);
                    return Err("FRI 1.x joint modes need a JOINT_POSITION command");
                }
                c.cmd_flags = FLAG_JNTPOS;
                for i in 0..7 {
                    c.jnt_pos[i] = command.q[i] as f32;
                }
                if f.contains(CommandFlags::JOINT_TORQUE) {
                    if mode != CONTROL_JNT_IMP {
                        self.mirror(c);
                        return Err("FRI 1.x joint torques need joint impedance mode");
                    }
                    c.cmd_flags |= FLAG_JNTTRQ;
                    for i in 0..7 {
                        let l = self.model.tau_max[i];
                        c.add_jnt_trq[i] = command.tau[i].clamp(-l, l) as f32;
                    }
                }
                Ok(())
            }
            _ => {
                self.mirror(c);
                Err("FRI 1.x control strategy not commandable")
            }
        }
    }

    fn send(&mut self, c: &mut Command) -> Result<(), RobotError> {
        let (Some(sock), Some(peer)) = (self.sock.as_ref(), self.peer) else {
            return Err(RobotError::NotStarted("kuka-fri"));
        };
        c.header = Command::answer_header(self.seq, &self.msr);
        self.seq = self.seq.wrapping_add(1);
        let mut out = [0u8; CMD_SIZE];
        c.encode(&mut out);
        sock.send_to(&out, peer)
            .map_err(|e| RobotError::Connection(e.to_string()))?;
        self.counters.sent += 1;
        Ok(())
    }

    fn fill_state(&mut self, s: &mut RobotState, first: bool) {
        let m = &self.msr;
        let dt = if m.desired_msr_sample_time > 0.0 {
            m.desired_msr_sample_time as f64
        } else {
            1e-3
        };
        let q = JointVector::from_fn(|i, _| m.msr_jnt_pos[i] as f64);
        s.n_joints = 7;
        s.period = dt;
        s.qd = if first {
            JointVector::zeros()
        } else {
            (q - self.last_q) / dt
        };
        s.q = q;
        self.last_q = q;
        s.tau_measured = JointVector::from_fn(|i, _| m.msr_jnt_trq[i] as f64);
        s.tau_external = JointVector::from_fn(|i, _| m.est_ext_jnt_trq[i] as f64);
        s.wrench = wrench_from_fri1(&m.est_ext_tcp_ft);
        s.cycle = self.cycle;
        s.time = self.cycle as f64 * dt;
        self.model.fill(s);
        let mut fl = StateFlags::JOINTS
            | StateFlags::JOINT_TORQUE
            | StateFlags::EXTERNAL_TORQUE
            | StateFlags::WRENCH
            | StateFlags::MODEL
            | StateFlags::CARTESIAN_INERTIA
            | StateFlags::GRAVITY_COMPENSATED;
        fl = fl
            | if m.state == STATE_CMD {
                StateFlags::COMMANDING
            } else {
                StateFlags::HOLDING
            };
        s.flags = fl;
    }

    fn deadline(&self) -> Instant {
        Instant::now() + Duration::from_millis(self.p.receive_timeout_ms.max(1))
    }
}

impl RobotBackend for Fri1Client {
    fn info(&self) -> RobotInfo {
        RobotInfo {
            name: "kuka-fri",
            n_joints: 7,
            period: if self.msr.desired_msr_sample_time > 0.0 {
                self.msr.desired_msr_sample_time as f64
            } else {
                1e-3
            },
            simulated: false,
            q_min: self.model.q_min,
            q_max: self.model.q_max,
            qd_max: self.model.qd_max,
            tau_max: self.model.tau_max,
        }
    }

    /// Binds, then answers with the mirror until the controller is in
    /// command mode; the first state is that measurement's.
    fn start(&mut self, state: &mut RobotState) -> Result<(), RobotError> {
        self.bind().map_err(|e| {
            RobotError::Connection(format!("bind {}:{}: {e}", self.p.bind, self.p.port))
        })?;
        self.cycle = 0;
        self.have_msr = false;
        let end = Instant::now() + Duration::from_secs_f64(self.p.connect_timeout_s.max(0.0));
        loop {
            self.receive(end.min(self.deadline()).max(Instant::now()))
                .or_else(|e| if Instant::now() < end { Ok(()) } else { Err(e) })?;
            if !self.have_msr {
                continue;
            }
            if self.msr.state == STATE_CMD {
                self.fill_state(state, true);
                return Ok(());
            }
            let mut c = Command::default();
            self.mirror(&mut c);
            self.send(&mut c)?;
            self.have_msr = false;
        }
    }

    fn read_state(&mut self, state: &mut RobotState) -> Result<(), RobotError> {
        let d = self.deadline();
        self.receive(d)?;
        self.cycle += 1;
        self.fill_state(state, false);
        Ok(())
    }

    fn write_command(&mut self, command: &RobotCommand) -> Result<(), RobotError> {
        if !self.have_msr {
            return Err(RobotError::NotStarted("kuka-fri"));
        }
        let mut c = Command::default();
        let r = self.fill_command(command, &mut c);
        if r.is_err()
            || (self.msr.state != STATE_CMD && !command.flags.contains(CommandFlags::HOLD))
        {
            self.counters.mirrored += 1;
        }
        self.send(&mut c)?;
        self.have_msr = false;
        r.map_err(RobotError::InvalidCommand)
    }

    /// Answers the pending measurement with the mirror (hold).
    fn stop(&mut self) -> Result<(), RobotError> {
        if self.have_msr {
            let mut c = Command::default();
            self.mirror(&mut c);
            self.send(&mut c)?;
            self.have_msr = false;
        }
        Ok(())
    }
}
