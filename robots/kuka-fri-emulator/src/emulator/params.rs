//! The Sunrise emulator's parameters (`[robot.emulator]`), their
//! documentation, and its report.

use super::*;

/// How the emulator paces its messages.
#[derive(Debug, Clone, Copy, PartialEq, Eq, Deserialize, Default)]
#[serde(rename_all = "kebab-case")]
pub enum Pacing {
    /// A wall-clock grid of the send period (a real controller).
    #[default]
    Realtime,
    /// Next message after the answer (or `answer_timeout_ms`).
    Lockstep,
}

/// The emulated robot application's command mode.
#[derive(Debug, Clone, Copy, PartialEq, Eq, Deserialize, Default)]
#[serde(rename_all = "kebab-case")]
pub enum EmulatedMode {
    /// ClientCommandMode TORQUE (joint torque overlay).
    #[default]
    Torque,
    /// ClientCommandMode WRENCH (Cartesian wrench overlay).
    Wrench,
    /// ClientCommandMode POSITION (SDK 1.x; JOINT_POSITION in 2.5+): the
    /// client commands joint positions only and the arm servoes to them
    /// stiffly ([`POSITION_SERVO_HZ`]).
    Position,
}

/// Bandwidth of the emulated position control (`command_mode =
/// "position"`), Hz: computed torque τ = M(q) [ω² (q_cmd − q) − 2 ω q̇],
/// ω = 2π f, every joint a critically damped second-order servo — a stiff
/// servo to the commanded joint positions, as KUKA's position control; the
/// emulator's choice, not a KUKA figure.
pub const POSITION_SERVO_HZ: f64 = 50.0;

/// Default joint stiffness of the emulated robot application's joint
/// impedance in torque and wrench mode, N·m/rad (A1–A7): the emulator's
/// choice of a typical setting (1000 on A1–A4, 300 on A5–A7, as the FRI 1.x
/// client's hold), not a KUKA figure. `[0, …]` for a pure torque overlay
/// (what `taskframe run` expects).
pub const DEFAULT_JOINT_STIFFNESS: [f64; 7] = [1000.0, 1000.0, 1000.0, 1000.0, 300.0, 300.0, 300.0];

/// Default normalised joint damping ratio (Sunrise's default damping of its
/// impedance control modes, 0.7).
pub const DEFAULT_JOINT_DAMPING: [f64; 7] = [0.7; 7];

/// An IO of the emulated controller (`[[robot.emulator.io]]`).
#[derive(Debug, Clone, PartialEq, Deserialize)]
#[serde(deny_unknown_fields)]
pub struct IoParams {
    /// Name (≤ 64 characters), as the client reads or writes it.
    pub name: String,
    /// `boolean`, `digital` or `analog`.
    #[serde(rename = "type")]
    pub kind: IoKind,
    /// `input` (the controller's value, read by the client) or `output`
    /// (written by the client).
    pub direction: IoDirection,
    /// Initial value (boolean: 0 or 1).
    #[serde(default)]
    pub value: f64,
}

/// Type of an IO (FriIOType).
#[derive(Debug, Clone, Copy, PartialEq, Eq, Deserialize)]
#[serde(rename_all = "kebab-case")]
pub enum IoKind {
    /// BOOLEAN 0.
    Boolean,
    /// DIGITAL 1.
    Digital,
    /// ANALOG 2.
    Analog,
}

/// Direction of an IO (FriIODirection).
#[derive(Debug, Clone, Copy, PartialEq, Eq, Deserialize)]
#[serde(rename_all = "kebab-case")]
pub enum IoDirection {
    /// INPUT 0.
    Input,
    /// OUTPUT 1.
    Output,
}

/// Invalid commands by reason (each also ends commanding: the session drops
/// to MONITORING_WAIT).
#[derive(Debug, Clone, Copy, Default, PartialEq, Eq)]
pub struct InvalidCommands {
    /// No joint positions, or not 7 of them.
    pub joint_position: u64,
    /// A non-finite value.
    pub non_finite: u64,
    /// Torque mode without 7 joint torques.
    pub torque: u64,
    /// Wrench mode without a 6-element wrench.
    pub wrench: u64,
    /// A commanded transformation that was not requested or has the wrong
    /// number of values.
    pub transformation: u64,
    /// An IO written that is not a declared output, or a value outside its
    /// type.
    pub io: u64,
}

impl InvalidCommands {
    /// All of them.
    pub fn total(&self) -> u64 {
        self.joint_position
            + self.non_finite
            + self.torque
            + self.wrench
            + self.transformation
            + self.io
    }
}

/// Parameters of the emulator (`[robot.emulator]` of a `kuka-fri` recipe,
/// or built in code).
#[derive(Debug, Clone, PartialEq, Deserialize)]
#[serde(deny_unknown_fields, default)]
pub struct EmulatorParams {
    /// The client's address (where monitoring messages go).
    pub client: String,
    /// Local address to bind, the controller's address: the client gets
    /// the messages from it (default port 30200; port 0: ephemeral, tests).
    pub bind: String,
    /// Wire format: `"1.15"` or `"2.7"`.
    pub sdk: String,
    /// Send period, ms (1–100); the simulation's period is set to it.
    pub send_period_ms: u32,
    /// Receive multiplier announced to the client.
    pub receive_multiplier: u32,
    /// Client command mode of the emulated application.
    pub command_mode: EmulatedMode,
    /// `realtime` or `lockstep`.
    pub pacing: Pacing,
    /// Lockstep: longest wait for an answer, ms.
    pub answer_timeout_ms: u32,
    /// Expected answers in the quality window.
    pub quality_window: u32,
    /// Mean latency above which quality is at most FAIR, ms (default: one
    /// control period in realtime, none in lockstep).
    pub latency_limit_ms: Option<f64>,
    /// Cycles in MONITORING_READY at GOOD before commanding starts.
    pub ready_cycles: u32,
    /// Cycles in COMMANDING_WAIT before COMMANDING_ACTIVE.
    pub commanding_wait_cycles: u32,
    /// The emulated application starts commanding by itself.
    pub auto_command: bool,
    /// It starts commanding again after a drop to monitoring.
    pub recommand: bool,
    /// Stop after this many cycles (none: until stopped).
    pub max_cycles: Option<u64>,
    /// Joint stiffness of the application's joint impedance (torque and
    /// wrench mode), N·m/rad.
    pub joint_stiffness: [f64; 7],
    /// Normalised joint damping ratios of that impedance (0–1).
    pub joint_damping: [f64; 7],
    /// IOs of the controller, sent in every monitoring message.
    pub io: Vec<IoParams>,
    /// Transformation ids the application requests from the client (≤ 5).
    pub transformations: Vec<String>,
    /// Fault injection.
    pub faults: FaultParams,
    /// `sim-lwr` parameters (`[robot.emulator.sim]`; read separately).
    pub sim: Option<toml::Table>,
    /// The simulated demonstrator guiding the arm (`[robot.emulator.guide]`;
    /// read separately into `guide_params`).
    pub guide: Option<toml::Table>,
    /// The parsed guide ([`crate::guide`]): a hand-guiding application.
    #[serde(skip)]
    pub guide_params: Option<crate::guide::GuideParams>,
    /// The arm's F/T sensor, served as a Net F/T RDT stream
    /// (`[robot.emulator.ft]`; read separately into `ft_params`).
    pub ft: Option<toml::Table>,
    /// The parsed sensor ([`crate::ft::FtParams`]).
    #[serde(skip)]
    pub ft_params: Option<crate::ft::FtParams>,
}

impl Default for EmulatorParams {
    fn default() -> Self {
        EmulatorParams {
            client: "127.0.0.1:30200".into(),
            bind: "0.0.0.0:30200".into(),
            sdk: "1.15".into(),
            send_period_ms: 1,
            receive_multiplier: 1,
            command_mode: EmulatedMode::Torque,
            pacing: Pacing::Realtime,
            answer_timeout_ms: 50,
            quality_window: 100,
            latency_limit_ms: None,
            ready_cycles: 50,
            commanding_wait_cycles: 10,
            auto_command: true,
            recommand: true,
            max_cycles: None,
            joint_stiffness: DEFAULT_JOINT_STIFFNESS,
            joint_damping: DEFAULT_JOINT_DAMPING,
            io: Vec::new(),
            transformations: Vec::new(),
            faults: FaultParams::default(),
            sim: None,
            guide: None,
            guide_params: None,
            ft: None,
            ft_params: None,
        }
    }
}

/// Parameter documentation of `[robot.emulator]`.
pub const EMULATOR_DOCS: &[ParamDoc] = &[
    ParamDoc { name: "client", ty: "string", default: "\"127.0.0.1:30200\"", doc: "the client's address" },
    ParamDoc { name: "bind", ty: "string", default: "\"0.0.0.0:30200\"", doc: "local address of the emulator: the controller sends from port 30200 (tests: port 0)" },
    ParamDoc { name: "sdk", ty: "string", default: "\"1.15\"", doc: "wire format: \"1.15\" or \"2.7\"" },
    ParamDoc { name: "send_period_ms", ty: "integer", default: "1", doc: "send period, ms (1–100)" },
    ParamDoc { name: "receive_multiplier", ty: "integer", default: "1", doc: "receive multiplier announced to the client" },
    ParamDoc { name: "command_mode", ty: "string", default: "\"torque\"", doc: "client command mode: torque, wrench or position (stiff servo to the commanded joint positions)" },
    ParamDoc { name: "pacing", ty: "string", default: "\"realtime\"", doc: "realtime (wall-clock grid) or lockstep (next message after the answer)" },
    ParamDoc { name: "answer_timeout_ms", ty: "integer", default: "50", doc: "lockstep: longest wait for an answer, ms" },
    ParamDoc { name: "quality_window", ty: "integer", default: "100", doc: "expected answers in the quality window" },
    ParamDoc { name: "latency_limit_ms", ty: "float", default: "one period (realtime)", doc: "mean latency above which quality is at most FAIR" },
    ParamDoc { name: "ready_cycles", ty: "integer", default: "50", doc: "cycles at GOOD in MONITORING_READY before commanding" },
    ParamDoc { name: "commanding_wait_cycles", ty: "integer", default: "10", doc: "cycles in COMMANDING_WAIT" },
    ParamDoc { name: "auto_command", ty: "bool", default: "true", doc: "the emulated application starts commanding" },
    ParamDoc { name: "recommand", ty: "bool", default: "true", doc: "it starts again after a drop to monitoring" },
    ParamDoc { name: "max_cycles", ty: "integer", default: "none", doc: "stop after this many cycles" },
    ParamDoc { name: "joint_stiffness", ty: "[float; 7]", default: "[1000, 1000, 1000, 1000, 300, 300, 300]", doc: "joint impedance of the robot application in torque/wrench mode, N·m/rad (0: pure overlay)" },
    ParamDoc { name: "joint_damping", ty: "[float; 7]", default: "[0.7; 7]", doc: "normalised joint damping ratios of that impedance (0–1)" },
    ParamDoc { name: "io", ty: "array of tables", default: "none", doc: "IOs: { name, type = boolean/digital/analog, direction = input/output, value }" },
    ParamDoc { name: "transformations", ty: "[string]", default: "[]", doc: "transformation ids requested from the client (≤ 5)" },
    ParamDoc { name: "faults", ty: "table", default: "none", doc: "loss, answer_loss, delay, delay_cycles, duplicate, reorder, corrupt, corrupt_range, outage_start_cycle, outage_cycles, seed" },
    ParamDoc { name: "sim", ty: "table", default: "sim-lwr defaults", doc: "sim-lwr parameters of the emulated robot" },
    ParamDoc { name: "guide", ty: "table", default: "none", doc: "a simulated person guiding the arm (kinesthetic teaching; docs/kinesthetic.md): task, levels_n, demo_s, rest_s, …" },
    ParamDoc { name: "ft", ty: "table", default: "none", doc: "an F/T sensor between handle and tool, served as a Net F/T RDT stream (crate::ft::FT_DOCS): bind, rate_hz, counts_per_force, counts_per_torque, sensor_xyz, sensor_rpy, tool_weight, force_noise, torque_noise, seed" },
];

/// What the Sunrise emulator did ([`crate::report::SessionReport`], with
/// the IOs and transformations as its wire part).
pub type EmulatorReport =
    crate::report::SessionReport<InvalidCommands, SessionState, crate::report::SunriseWire>;
