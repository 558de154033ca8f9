//! Backend `sim-lwr`: the 7-DOF KUKA LWR 4+ (project URDF, via
//! `taskframe-robot-model`) with a tool on a 6-axis F/T sensor, in contact
//! with an environment.
//!
//! Joint-space dynamics (Featherstone 2008, eq. 6.1), with the robot's own
//! gravity compensation g̃(q) (exact: the controller knows the tool load):
//!
//! M(q) q̈ + C(q, q̇) q̇ + g(q) = g̃(q) + τ_cmd + J(q)ᵀ W_env − f(q̇)
//!
//! - τ_cmd = sat(τ_overlay + Jᵀ (W + W_imp) + K_j (q_cmd − q) − D_j q̇),
//!   saturated at the URDF effort limits (the gravity term is not counted);
//! - W_env the environment's wrench on the tool at the TCP (task axes mapped
//!   to the base with the task-frame rotation);
//! - joint friction f(q̇) = b q̇ + F_c q̇ / √(q̇² + v_ε²) per joint (viscous
//!   plus regularised Coulomb).
//!
//! Integrators (parameter `integrator`):
//! - `semi-implicit` (default): per substep h,
//!   (M + h B) Δq̇ = h (τ − C q̇ − (g − g̃) − f(q̇)), q̇ ← q̇ + Δq̇,
//!   q ← q + h q̇ (symplectic Euler, velocity first), where
//!   B = diag(∂f/∂q̇) = diag(b + F_c v_ε² / (q̇² + v_ε²)^{3/2}) linearises the
//!   friction: it is implicit in the damping, so the steep regularised
//!   Coulomb law stays stable at 1 kHz; the contact's damping and
//!   regularised friction enter the same way, M + h B + h Jᵀ D_c J with
//!   D_c = −∂W_env/∂twist ([`ContactEnvironment::damping`]) — a linearly
//!   implicit Euler step in the dissipative terms.
//! - `rk4`: classical Runge–Kutta on (q, q̇) for the rigid body, command and
//!   contact, then the joint friction applied implicitly as above (Lie
//!   splitting); far more accurate for free motion (energy), 4 evaluations
//!   per substep.
//!
//! Joint limits are hard stops: a joint past its limit is put back on it and
//! its velocity into the limit removed (an inelastic stop).

use nalgebra::{Isometry3, Matrix3, Matrix6, SMatrix, Vector3, Vector6};
use serde::Deserialize;
use taskframe_core::params::PluginParams;
use taskframe_core::plugin::BuildContext;
use taskframe_core::registry::{ParamDoc, PluginEntry};
use taskframe_core::robot::{
    AnyRobot, CommandFlags, ContactEnvironment, GroundTruth, JointMatrixN, JointVectorN,
    ResizedRobot, RobotBackend, RobotCommandN, RobotError, RobotEvent, RobotEventKind, RobotInfoN,
    RobotStateN, StateFlags, TaskJacobianN, SUPPORTED_JOINTS,
};
use taskframe_core::RecipeError;
use taskframe_robot_model::{
    tools, Chain, IkOptions, RobotModel, LWR4PLUS_BASE, LWR4PLUS_TIP, LWR4PLUS_URDF,
};

use crate::common::{self, Noise};
use crate::linalg::Chol;

/// Integration scheme of `sim-lwr`.
#[derive(Debug, Clone, Copy, PartialEq, Eq, Deserialize)]
#[serde(rename_all = "kebab-case")]
pub enum Integrator {
    /// Semi-implicit (symplectic) Euler with implicit joint damping.
    SemiImplicit,
    /// Classical fourth-order Runge–Kutta, explicit.
    Rk4,
}

/// Parameters of `sim-lwr` (table `[robot]`), generic over the type `J` of
/// the per-joint arrays: [`LwrParamsN`]`<N>` has `J = [f64; N]`,
/// [`LwrParams`] is the 7-joint arm's. (Generic over a type rather than a
/// `const N` because serde's derive takes type parameters only.)
#[derive(Debug, Clone, PartialEq, Deserialize)]
#[serde(
    deny_unknown_fields,
    default,
    bound(deserialize = "J: Deserialize<'de>, LwrParamsOf<J>: Default")
)]
pub struct LwrParamsOf<J> {
    /// Bundled robot model by name (`lwr4+`, `iiwa7`, `iiwa14`, `med7`,
    /// `med14`, `ur5e`: `taskframe_robot_model::MODELS`); `None` with no `urdf`: the
    /// LWR 4+. Excludes `urdf`.
    pub model: Option<String>,
    /// URDF file (relative to the recipe); `None`: the bundled `model`.
    pub urdf: Option<String>,
    /// Base link of the chain (with `urdf`).
    pub base_link: String,
    /// Tip link of the chain (with `urdf`).
    pub tip_link: String,
    /// Tool on the F/T sensor: `sponge`, `saw`, `drill` or `none`.
    pub tool: String,
    /// Task frame in the robot base frame: translation, m.
    pub task_frame_xyz: [f64; 3],
    /// Task frame in the robot base frame: roll, pitch, yaw, rad.
    pub task_frame_rpy: [f64; 3],
    /// Start joint angles, rad (takes precedence over `start_xyz`).
    pub start_q: Option<J>,
    /// Start TCP position in the task frame, m (solved by DLS IK).
    pub start_xyz: [f64; 3],
    /// Start TCP orientation in the task frame (roll, pitch, yaw), rad.
    pub start_rpy: [f64; 3],
    /// Seed of the start-pose IK, rad.
    pub ik_seed: J,
    /// Control period, s.
    pub period_s: f64,
    /// Physics substeps per control period.
    pub substeps: u32,
    /// Integrator: `semi-implicit` or `rk4`.
    pub integrator: Integrator,
    /// Viscous joint friction b, N·m·s/rad.
    pub viscous_friction: J,
    /// Coulomb joint friction F_c, N·m.
    pub coulomb_friction: J,
    /// Regularisation velocity v_ε of the Coulomb friction, rad/s.
    pub friction_velocity: f64,
    /// Simulate gravity.
    pub gravity: bool,
    /// The robot compensates gravity (arm and tool).
    pub gravity_compensation: bool,
    /// Enforce the URDF joint position limits.
    pub joint_limits: bool,
    /// Saturate commanded torques at the URDF effort limits.
    pub torque_limits: bool,
    /// Joint stiffness of the robot's joint impedance around `q` of the
    /// command (with `JOINT_POSITION`), N·m/rad.
    pub joint_stiffness: J,
    /// Joint damping of that impedance, N·m·s/rad.
    pub joint_damping: J,
    /// Joint stiffness of the hold (safe stop), N·m/rad; critically damped.
    pub hold_stiffness: f64,
    /// Standard deviation of the F/T sensor's force noise, N.
    pub force_noise: f64,
    /// Standard deviation of the F/T sensor's moment noise, N·m.
    pub torque_noise: f64,
    /// Seed of the sensor noise.
    pub seed: u64,
    /// Execution duration, s (read by `taskframe run`).
    pub duration_s: f64,
    /// Report Λ in the state every cycle (else only computed when a
    /// Cartesian impedance is commanded; ≈ 15 % of a cycle).
    pub cartesian_inertia: bool,
    /// The physics' link masses (and inertia tensors) against the model the
    /// controller is given (the state's M and Λ): 1.1 = 10 % heavier.
    pub link_mass_scale: f64,
    /// Offset of every link's centre of mass in the physics, in the link's
    /// own frame, m.
    pub link_com_offset: [f64; 3],
    /// The robot's own joint torque control with joint torque sensing (as
    /// in the LWR and the iiwa): friction seen at the link is divided by
    /// 1 + `torque_feedback_gain`.
    pub joint_torque_control: bool,
    /// Gain K_T of that joint torque loop (dimensionless).
    pub torque_feedback_gain: f64,
}

/// The parameters of `sim-lwr` for an arm of `N` joints.
pub type LwrParamsN<const N: usize> = LwrParamsOf<[f64; N]>;

/// The parameters of `sim-lwr` for the common 7-joint arm.
pub type LwrParams = LwrParamsN<7>;

/// Default start seed: elbow bent, flange pointing down in front of the base.
pub const DEFAULT_IK_SEED: [f64; 7] = [0.0, -0.6, 0.0, 1.4, 0.0, -1.1, 0.0];

/// Default joint friction of the 7-joint arm (viscous N·m·s/rad and
/// Coulomb N·m alike).
const DEFAULT_FRICTION: [f64; 7] = [0.5, 0.5, 0.3, 0.3, 0.2, 0.1, 0.1];

/// A 7-entry default as `N` entries: the same for `N = 7`; cut, or the last
/// entry repeated, otherwise.
fn per_joint<const N: usize>(v: [f64; 7]) -> [f64; N] {
    std::array::from_fn(|i| v[i.min(6)])
}

impl<const N: usize> Default for LwrParamsN<N> {
    fn default() -> Self {
        LwrParamsOf {
            model: None,
            urdf: None,
            base_link: LWR4PLUS_BASE.into(),
            tip_link: LWR4PLUS_TIP.into(),
            tool: "sponge".into(),
            task_frame_xyz: [0.59, 0.0, 0.25],
            task_frame_rpy: [0.0, 0.0, 0.0],
            start_q: None,
            start_xyz: [0.0, 0.0, 0.02],
            start_rpy: [std::f64::consts::PI, 0.0, std::f64::consts::PI],
            ik_seed: per_joint(DEFAULT_IK_SEED),
            period_s: 0.001,
            substeps: 1,
            integrator: Integrator::SemiImplicit,
            viscous_friction: per_joint(DEFAULT_FRICTION),
            coulomb_friction: per_joint(DEFAULT_FRICTION),
            friction_velocity: 0.01,
            gravity: true,
            gravity_compensation: true,
            joint_limits: true,
            torque_limits: true,
            joint_stiffness: [0.0; N],
            joint_damping: [0.0; N],
            hold_stiffness: 500.0,
            force_noise: 0.0,
            torque_noise: 0.0,
            seed: 1,
            duration_s: 20.0,
            cartesian_inertia: true,
            link_mass_scale: 1.0,
            link_com_offset: [0.0; 3],
            joint_torque_control: true,
            torque_feedback_gain: 3.0,
        }
    }
}

const LWR_DOCS: &[ParamDoc] = &[
    ParamDoc {
        name: "model",
        ty: "string",
        default: "\"lwr4+\"",
        doc: "bundled robot model: lwr4+, iiwa7, iiwa14, med7, med14 or ur5e (6 joints) (not with urdf)",
    },
    ParamDoc {
        name: "urdf",
        ty: "string",
        default: "(the project's LWR 4+)",
        doc: "URDF of an arm of 6, 7 or 8 joints, relative to the recipe",
    },
    ParamDoc {
        name: "base_link",
        ty: "string",
        default: "\"lwr_base_link\"",
        doc: "base link of the chain",
    },
    ParamDoc {
        name: "tip_link",
        ty: "string",
        default: "\"lwr_flange\"",
        doc: "tip (flange) link of the chain",
    },
    ParamDoc {
        name: "tool",
        ty: "string",
        default: "\"sponge\"",
        doc: "tool on the F/T sensor: sponge, saw, drill or none",
    },
    ParamDoc {
        name: "task_frame_xyz",
        ty: "[float; 3]",
        default: "[0.59, 0.0, 0.25]",
        doc: "task frame origin in the base frame, m",
    },
    ParamDoc {
        name: "task_frame_rpy",
        ty: "[float; 3]",
        default: "[0.0, 0.0, 0.0]",
        doc: "task frame orientation in the base frame (roll, pitch, yaw), rad",
    },
    ParamDoc {
        name: "start_q",
        ty: "[float; joints]",
        default: "(from start_xyz)",
        doc: "start joint angles, rad; overrides start_xyz/start_rpy",
    },
    ParamDoc {
        name: "start_xyz",
        ty: "[float; 3]",
        default: "[0.0, 0.0, 0.02]",
        doc: "start TCP position in the task frame, m (DLS IK)",
    },
    ParamDoc {
        name: "start_rpy",
        ty: "[float; 3]",
        default: "[3.14159…, 0.0, 3.14159…]",
        doc: "start TCP orientation in the task frame, rad (tool pointing down)",
    },
    ParamDoc {
        name: "ik_seed",
        ty: "[float; joints]",
        default: "[0.0, -0.6, 0.0, 1.4, 0.0, -1.1, 0.0]",
        doc: "seed of the start-pose IK, rad",
    },
    ParamDoc {
        name: "period_s",
        ty: "float",
        default: "0.001",
        doc: "control period, s",
    },
    ParamDoc {
        name: "substeps",
        ty: "integer",
        default: "1",
        doc: "physics substeps per control period",
    },
    ParamDoc {
        name: "integrator",
        ty: "string",
        default: "\"semi-implicit\"",
        doc: "semi-implicit (implicit joint damping) or rk4",
    },
    ParamDoc {
        name: "viscous_friction",
        ty: "[float; joints]",
        default: "[0.5, 0.5, 0.3, 0.3, 0.2, 0.1, 0.1]",
        doc: "viscous joint friction, N·m·s/rad",
    },
    ParamDoc {
        name: "coulomb_friction",
        ty: "[float; joints]",
        default: "[0.5, 0.5, 0.3, 0.3, 0.2, 0.1, 0.1]",
        doc: "Coulomb joint friction, N·m",
    },
    ParamDoc {
        name: "friction_velocity",
        ty: "float",
        default: "0.01",
        doc: "regularisation velocity of the Coulomb friction, rad/s",
    },
    ParamDoc {
        name: "gravity",
        ty: "bool",
        default: "true",
        doc: "simulate gravity",
    },
    ParamDoc {
        name: "gravity_compensation",
        ty: "bool",
        default: "true",
        doc: "the robot compensates gravity of arm and tool",
    },
    ParamDoc {
        name: "joint_limits",
        ty: "bool",
        default: "true",
        doc: "enforce joint position limits (inelastic stops)",
    },
    ParamDoc {
        name: "torque_limits",
        ty: "bool",
        default: "true",
        doc: "saturate commanded torques at the effort limits",
    },
    ParamDoc {
        name: "joint_stiffness",
        ty: "[float; joints]",
        default: "[0.0; 7]",
        doc: "joint impedance stiffness around the commanded q, N·m/rad",
    },
    ParamDoc {
        name: "joint_damping",
        ty: "[float; joints]",
        default: "[0.0; 7]",
        doc: "joint impedance damping, N·m·s/rad",
    },
    ParamDoc {
        name: "hold_stiffness",
        ty: "float",
        default: "500.0",
        doc: "joint stiffness of the hold (safe stop), N·m/rad; critically damped",
    },
    ParamDoc {
        name: "force_noise",
        ty: "float",
        default: "0.0",
        doc: "F/T sensor force noise (std), N",
    },
    ParamDoc {
        name: "torque_noise",
        ty: "float",
        default: "0.0",
        doc: "F/T sensor moment noise (std), N·m",
    },
    ParamDoc {
        name: "seed",
        ty: "integer",
        default: "1",
        doc: "seed of the sensor noise",
    },
    ParamDoc {
        name: "duration_s",
        ty: "float",
        default: "20.0",
        doc: "execution duration, s (read by `taskframe run`)",
    },
    ParamDoc {
        name: "cartesian_inertia",
        ty: "bool",
        default: "true",
        doc: "report Λ in the state every cycle (false: only when a Cartesian impedance is commanded)",
    },
    ParamDoc {
        name: "link_mass_scale",
        ty: "float",
        default: "1.0",
        doc: "the physics' link masses and inertias against the controller's nominal model (0.5–2)",
    },
    ParamDoc {
        name: "link_com_offset",
        ty: "[float; 3]",
        default: "[0.0, 0.0, 0.0]",
        doc: "offset of every link's centre of mass in the physics, link frame, m (≤ 0.05)",
    },
    ParamDoc {
        name: "joint_torque_control",
        ty: "bool",
        default: "true",
        doc: "the robot's joint torque control (torque sensing): link-side friction / (1 + torque_feedback_gain)",
    },
    ParamDoc {
        name: "torque_feedback_gain",
        ty: "float",
        default: "3.0",
        doc: "gain K_T of the joint torque loop (0–20)",
    },
];

type Jac<const N: usize> = SMatrix<f64, 6, N>;

/// Kinematics and dynamics at one (q, q̇).
#[derive(Debug, Clone, Copy)]
struct Eval<const N: usize> {
    /// TCP in the task frame.
    pose: Isometry3<f64>,
    /// Twist in task axes.
    twist: Vector6<f64>,
    /// Jacobian in base axes.
    jac: Jac<N>,
    /// M(q).
    m: JointMatrixN<N>,
    /// C q̇ + (g − g̃).
    bias: JointVectorN<N>,
    /// Environment wrench on the tool, task axes.
    env: Vector6<f64>,
    /// Jᵀ W_env in joint space (base-axes wrench), the external torque.
    tau_env: JointVectorN<N>,
}

impl<const N: usize> Eval<N> {
    /// Pose, twist, Jacobian, M and bias at (q, q̇) from one set of frame
    /// updates ([`Chain::rnea_crba_jacobian`]); `env` and `tau_env` are left
    /// as they were (see [`Eval::set_env`]).
    fn update_motion(
        &mut self,
        chain: &mut Chain<N>,
        r_bt: &Matrix3<f64>,
        t_tb: &Isometry3<f64>,
        q: &JointVectorN<N>,
        qd: &JointVectorN<N>,
    ) {
        let pose_b =
            chain.rnea_crba_jacobian(q, qd, None, &mut self.bias, &mut self.m, &mut self.jac);
        let tw_b = self.jac * qd;
        let r_tb = r_bt.transpose();
        let v = r_tb * tw_b.fixed_rows::<3>(0);
        let w = r_tb * tw_b.fixed_rows::<3>(3);
        self.twist = Vector6::new(v.x, v.y, v.z, w.x, w.y, w.z);
        self.pose = t_tb * pose_b;
    }

    /// Sets the environment wrench (task axes) and Jᵀ W_env.
    fn set_env(&mut self, env: Vector6<f64>, r_bt: &Matrix3<f64>) {
        self.env = env;
        self.tau_env = self.jac.tr_mul(&to_base(r_bt, &env));
    }
}

/// Task-axes wrench → base-axes wrench.
fn to_base(r_bt: &Matrix3<f64>, w: &Vector6<f64>) -> Vector6<f64> {
    let f = r_bt * w.fixed_rows::<3>(0);
    let m = r_bt * w.fixed_rows::<3>(3);
    Vector6::new(f.x, f.y, f.z, m.x, m.y, m.z)
}

/// The `sim-lwr` backend for an arm of `N` joints ([`SimLwr`]: 7).
#[derive(Clone)]
pub struct SimLwrN<const N: usize> {
    p: LwrParamsN<N>,
    chain: Chain<N>,
    env: Box<dyn ContactEnvironment>,
    r_bt: Matrix3<f64>,
    t_tb: Isometry3<f64>,
    q_min: JointVectorN<N>,
    q_max: JointVectorN<N>,
    qd_max: JointVectorN<N>,
    tau_max: JointVectorN<N>,
    q0: JointVectorN<N>,
    q: JointVectorN<N>,
    qd: JointVectorN<N>,
    cur: Eval<N>,
    jac_t: TaskJacobianN<N>,
    lambda: Matrix6<f64>,
    lambda_valid: bool,
    noise: Noise,
    /// Running, clock, hold, contact state and events (shared with
    /// `sim-point-mass`).
    cyc: common::Cycles,
    anchor: JointVectorN<N>,
    dissipated: f64,
    at_limit: [bool; N],
    saturated: [bool; N],
    /// The controller's nominal chain when the physics differs from it.
    nominal: Option<Chain<N>>,
    /// M(q) of the nominal model at the current state.
    m_nominal: JointMatrixN<N>,
    /// 1/(1 + K_T) with the robot's joint torque control, else 1.
    friction_factor: f64,
    /// Substeps in use.
    substeps: u32,
    /// Link-side joint torque of the last substep (torque sensing), beyond
    /// gravity.
    tau_joint: JointVectorN<N>,
    /// The next semi-implicit substep's factored matrix M + h B + h Jᵀ D_c J
    /// and joint friction f(q̇), prepared at the current evaluation
    /// ([`SimLwrN::prepare_step`]; `step_valid`), factored in place
    /// (`step_ok`: the matrix was positive definite).
    step_chol: Chol<N>,
    step_ok: bool,
    /// Storage for the factor of the nominal M at the cycle's end (Λ).
    m_chol: Chol<N>,
    step_friction: JointVectorN<N>,
    step_valid: bool,
}

/// Most physics substeps per control period.
pub const MAX_SUBSTEPS: u32 = 1000;

fn rot(iso: &Isometry3<f64>) -> Matrix3<f64> {
    *iso.rotation.to_rotation_matrix().matrix()
}

/// The `sim-lwr` backend of the common 7-joint arm.
pub type SimLwr = SimLwrN<7>;

/// The arm `model` / `urdf` (with `base_link`, `tip_link`) name, without
/// the tool: a bundled model, a URDF file resolved against `ctx`, or the
/// LWR 4+.
fn load_model(
    model: Option<&str>,
    urdf: Option<&str>,
    base_link: &str,
    tip_link: &str,
    ctx: &BuildContext,
) -> Result<RobotModel, (&'static str, String)> {
    match (urdf, model) {
        (Some(_), Some(_)) => Err(("model", "give `model` or `urdf`, not both".into())),
        (None, None) => RobotModel::from_urdf_str(LWR4PLUS_URDF, LWR4PLUS_BASE, LWR4PLUS_TIP)
            .map_err(|e| ("urdf", e.to_string())),
        (None, Some(name)) => Ok(taskframe_robot_model::models::bundled_or_err(name)
            .map_err(|m| ("model", m))?
            .load()),
        (Some(f), None) => RobotModel::from_urdf_file(ctx.resolve(f), base_link, tip_link)
            .map_err(|e| ("urdf", e.to_string())),
    }
}

impl<const N: usize> SimLwrN<N> {
    /// Builds the simulation: loads the URDF (the bundled LWR 4+ unless
    /// `urdf` is set, resolved against `ctx`), attaches the tool and solves
    /// the start pose. Errors are messages naming the parameter at fault as
    /// `(key, message)`.
    pub fn new(
        p: LwrParamsN<N>,
        env: Box<dyn ContactEnvironment>,
        ctx: &BuildContext,
    ) -> Result<Self, (&'static str, String)> {
        Self::new_with_model(p, env, ctx, None)
    }

    /// [`SimLwrN::new`] with the arm's model already loaded from the same
    /// `model` / `urdf` / `base_link` / `tip_link` (the registry's build
    /// loads it once to learn the joint count, and passes it on instead of
    /// parsing the URDF again); `None` loads it here.
    fn new_with_model(
        p: LwrParamsN<N>,
        env: Box<dyn ContactEnvironment>,
        ctx: &BuildContext,
        loaded: Option<RobotModel>,
    ) -> Result<Self, (&'static str, String)> {
        let mut model = match loaded {
            Some(m) => m,
            None => load_model(
                p.model.as_deref(),
                p.urdf.as_deref(),
                &p.base_link,
                &p.tip_link,
                ctx,
            )?,
        };
        if model.dof() != N {
            return Err((
                "urdf",
                format!(
                    "`sim-lwr` needs a chain of {} moving joints; {} → {} has {}",
                    if SUPPORTED_JOINTS.contains(&model.dof()) {
                        N.to_string()
                    } else {
                        "6, 7 or 8".to_string()
                    },
                    p.base_link,
                    p.tip_link,
                    model.dof()
                ),
            ));
        }
        if p.tool != "none" {
            let tool = tools::tool(&p.tool).map_err(|e| ("tool", format!("{e} (or `none`)")))?;
            model
                .attach_payload(&tool.payload_in_flange())
                .map_err(|e| ("tool", e.to_string()))?;
            model.set_tool(tool.tcp);
        }
        let t_bt = common::isometry(p.task_frame_xyz, p.task_frame_rpy);
        let q0 = match p.start_q {
            Some(q) => JointVectorN::<N>::from(q),
            None => {
                let target = t_bt * common::isometry(p.start_xyz, p.start_rpy);
                let sol = model
                    .inverse_kinematics(&target, &p.ik_seed, &IkOptions::default())
                    .map_err(|e| {
                        (
                            "start_xyz",
                            format!("the start pose is not reachable from `ik_seed`: {e}"),
                        )
                    })?;
                JointVectorN::<N>::from_iterator(sol.q.iter().copied())
            }
        };
        let lim = model.joint_limits();
        let q_min = JointVectorN::<N>::from_fn(|i, _| lim[i].lower);
        let q_max = JointVectorN::<N>::from_fn(|i, _| lim[i].upper);
        if p.joint_limits && (0..N).any(|i| q0[i] < q_min[i] || q0[i] > q_max[i]) {
            return Err((
                "start_q",
                "the start pose is outside the joint limits".into(),
            ));
        }
        let mut chain = model.fixed::<N>().map_err(|e| ("urdf", e.to_string()))?;
        let g = model.gravity_vector();
        let g_sim = if p.gravity && !p.gravity_compensation {
            g
        } else {
            Vector3::zeros()
        };
        chain.set_gravity(g_sim);
        // The physics apart from the controller's model: `chain` integrates
        // the perturbed arm, `nominal` gives the state's M and Λ.
        let nominal =
            match crate::mismatch::physics_model(&p, ctx).map_err(|m| ("link_mass_scale", m))? {
                None => None,
                Some(mut phys) => {
                    if p.tool != "none" {
                        let tool = tools::tool(&p.tool).map_err(|e| ("tool", e.to_string()))?;
                        phys.attach_payload(&tool.payload_in_flange())
                            .map_err(|e| ("tool", e.to_string()))?;
                        phys.set_tool(tool.tcp);
                    }
                    let mut pc = phys.fixed::<N>().map_err(|e| ("urdf", e.to_string()))?;
                    pc.set_gravity(g_sim);
                    Some(std::mem::replace(&mut chain, pc))
                }
            };
        let mut s = SimLwrN {
            r_bt: rot(&t_bt),
            t_tb: t_bt.inverse(),
            q_min,
            q_max,
            qd_max: JointVectorN::<N>::from_fn(|i, _| lim[i].velocity),
            tau_max: JointVectorN::<N>::from_fn(|i, _| lim[i].effort),
            q0,
            q: q0,
            qd: JointVectorN::<N>::zeros(),
            cur: Eval {
                pose: Isometry3::identity(),
                twist: Vector6::zeros(),
                jac: Jac::<N>::zeros(),
                m: JointMatrixN::<N>::identity(),
                bias: JointVectorN::<N>::zeros(),
                env: Vector6::zeros(),
                tau_env: JointVectorN::<N>::zeros(),
            },
            jac_t: TaskJacobianN::<N>::zeros(),
            lambda: Matrix6::identity(),
            lambda_valid: false,
            noise: Noise::new(p.seed),
            cyc: common::Cycles::default(),
            anchor: q0,
            dissipated: 0.0,
            at_limit: [false; N],
            saturated: [false; N],
            chain,
            nominal,
            m_nominal: JointMatrixN::<N>::identity(),
            friction_factor: if p.joint_torque_control {
                1.0 / (1.0 + p.torque_feedback_gain)
            } else {
                1.0
            },
            substeps: p.substeps,
            tau_joint: JointVectorN::<N>::zeros(),
            step_chol: Chol::identity(),
            step_ok: false,
            m_chol: Chol::identity(),
            step_friction: JointVectorN::<N>::zeros(),
            step_valid: false,
            env,
            p,
        };
        s.reset();
        s.substeps = s.stable_substeps()?;
        // Prepared by `reset` with the substeps asked for; `start` prepares again.
        s.step_valid = false;
        Ok(s)
    }

    /// Smallest effective mass of the TCP at the start pose,
    /// 1/λ_max(J_v M⁻¹ J_vᵀ), kg (the physics' M).
    pub fn min_effective_mass(&self) -> f64 {
        let Some(ch) = Chol::new(&self.cur.m) else {
            return 0.0;
        };
        let jvt = self.cur.jac.fixed_rows::<3>(0).transpose();
        let y = ch.forward_cols(&jvt);
        let lmax = y.tr_mul(&y).symmetric_eigenvalues().max();
        if lmax > 0.0 {
            1.0 / lmax
        } else {
            0.0
        }
    }

    /// Substeps for a contact spring the integrator treats explicitly: with
    /// ω = √(k_max / (m_min / 2)) (half the start pose's smallest effective
    /// mass, for other poses) every substep must keep h ω ≤ 0.5, a quarter
    /// of the symplectic-Euler stability bound h ω < 2. Below 1000 substeps
    /// the step is subdivided automatically; beyond, the recipe is refused.
    fn stable_substeps(&self) -> Result<u32, (&'static str, String)> {
        let k = self.env.max_stiffness();
        let m = self.min_effective_mass();
        if !(k > 0.0 && m > 0.0) {
            return Ok(self.p.substeps);
        }
        let omega = (k / (0.5 * m)).sqrt();
        let needed = (self.p.period_s * omega / 0.5).ceil();
        if needed > MAX_SUBSTEPS as f64 {
            let k_max = (0.5 * MAX_SUBSTEPS as f64 / self.p.period_s).powi(2) * 0.5 * m;
            return Err((
                "substeps",
                format!(
                    "the [environment] contact stiffness {k:e} N/m cannot be integrated: with the tool's effective mass {m:.3} kg its frequency √(k/m) needs {needed:e} substeps of period_s = {} s (at most {MAX_SUBSTEPS}); use a stiffness up to {k_max:.3e} N/m or a shorter period_s",
                    self.p.period_s
                ),
            ));
        }
        Ok(self.p.substeps.max(needed as u32))
    }

    /// Physics substeps per control period in use (`substeps`, or more
    /// where the contact stiffness needs them).
    pub fn substeps(&self) -> u32 {
        self.substeps
    }

    /// Checks parameters and builds, with the recipe's `[environment]`.
    pub fn from_params(params: &PluginParams, ctx: &BuildContext) -> Result<Self, RecipeError>
    where
        [f64; N]: serde::de::DeserializeOwned,
    {
        Self::from_params_with_model(params, ctx, None)
    }

    /// [`SimLwrN::from_params`] with the arm's model already loaded (see
    /// [`SimLwrN::new_with_model`]): a model that loaded needs no second
    /// check of its URDF.
    fn from_params_with_model(
        params: &PluginParams,
        ctx: &BuildContext,
        loaded: Option<RobotModel>,
    ) -> Result<Self, RecipeError>
    where
        [f64; N]: serde::de::DeserializeOwned,
    {
        let p: LwrParamsN<N> = params.parse()?;
        // A URDF that does not load: the recipe problem keeps the model's
        // typed error as its source (the CLI prints it as `caused by:`).
        if let (Some(f), None, None) = (p.urdf.as_deref(), p.model.as_deref(), loaded.as_ref()) {
            let file = ctx.resolve(f);
            if let Err(e) = RobotModel::from_urdf_file(&file, &p.base_link, &p.tip_link) {
                let what = format!("cannot load the robot model from {}", file.display());
                return Err(params.error("urdf", what).caused_by(e));
            }
        }
        common::finite(params, "task_frame_xyz", &p.task_frame_xyz)?;
        common::finite(params, "task_frame_rpy", &p.task_frame_rpy)?;
        if let Some(q) = &p.start_q {
            common::finite(params, "start_q", q)?;
        }
        common::finite(params, "start_xyz", &p.start_xyz)?;
        common::finite(params, "start_rpy", &p.start_rpy)?;
        common::finite(params, "ik_seed", &p.ik_seed)?;
        common::non_negative(params, "period_s", &[p.period_s], false)?;
        if p.period_s > 0.1 {
            return Err(params.error("period_s", "`period_s` must be at most 0.1 s"));
        }
        if p.substeps == 0 || p.substeps > 1000 {
            return Err(params.error("substeps", "`substeps` must be 1 to 1000"));
        }
        common::non_negative(params, "viscous_friction", &p.viscous_friction, true)?;
        common::non_negative(params, "coulomb_friction", &p.coulomb_friction, true)?;
        common::non_negative(params, "friction_velocity", &[p.friction_velocity], false)?;
        common::non_negative(params, "joint_stiffness", &p.joint_stiffness, true)?;
        common::non_negative(params, "joint_damping", &p.joint_damping, true)?;
        common::non_negative(params, "hold_stiffness", &[p.hold_stiffness], true)?;
        common::non_negative(params, "force_noise", &[p.force_noise], true)?;
        common::non_negative(params, "torque_noise", &[p.torque_noise], true)?;
        common::non_negative(params, "duration_s", &[p.duration_s], false)?;
        common::period_and_duration(params, p.period_s, p.duration_s)?;
        if !(p.link_mass_scale.is_finite() && (0.5..=2.0).contains(&p.link_mass_scale)) {
            return Err(params.error(
                "link_mass_scale",
                format!(
                    "`link_mass_scale` = {}: expected 0.5 to 2",
                    p.link_mass_scale
                ),
            ));
        }
        if !p
            .link_com_offset
            .iter()
            .all(|v| v.is_finite() && v.abs() <= 0.05)
        {
            return Err(params.error(
                "link_com_offset",
                "`link_com_offset`: expected three finite values within ±0.05 m",
            ));
        }
        if !(p.torque_feedback_gain.is_finite() && (0.0..=20.0).contains(&p.torque_feedback_gain)) {
            return Err(params.error(
                "torque_feedback_gain",
                format!(
                    "`torque_feedback_gain` = {}: expected 0 to 20",
                    p.torque_feedback_gain
                ),
            ));
        }
        let env = common::environment_from_recipe(params, ctx)?;
        Self::new_with_model(p, env, ctx, loaded).map_err(|(k, m)| params.error(k, m))
    }

    /// The contact environment.
    pub fn environment(&self) -> &dyn ContactEnvironment {
        self.env.as_ref()
    }

    /// The parameters.
    pub fn params(&self) -> &LwrParamsN<N> {
        &self.p
    }

    /// The start joint angles (given or solved by IK).
    pub fn start_q(&self) -> JointVectorN<N> {
        self.q0
    }

    /// Total energy ½ q̇ᵀ M q̇ at the current state, J (gravity excluded).
    pub fn kinetic_energy(&self) -> f64 {
        0.5 * self.qd.dot(&(self.cur.m * self.qd))
    }

    /// Sets the joint state directly (tests, warm starts); recomputes the
    /// model at it.
    pub fn set_joint_state(&mut self, q: JointVectorN<N>, qd: JointVectorN<N>) {
        self.q = q;
        self.qd = qd;
        self.cur = self.eval(&q, &qd);
        self.update_cycle_model();
    }

    fn reset(&mut self) {
        self.q = self.q0;
        self.qd = JointVectorN::<N>::zeros();
        self.anchor = self.q0;
        self.dissipated = 0.0;
        self.at_limit = [false; N];
        self.saturated = [false; N];
        self.noise = Noise::new(self.p.seed);
        self.env.reset();
        let (q, qd) = (self.q, self.qd);
        self.cur = self.eval(&q, &qd);
        self.update_cycle_model();
        let touching = self.env.in_contact(&self.cur.pose);
        self.cyc.reset(touching);
    }

    /// Kinematics, M, bias and the environment's wrench at (q, q̇).
    fn eval(&mut self, q: &JointVectorN<N>, qd: &JointVectorN<N>) -> Eval<N> {
        let mut ev = self.cur;
        ev.update_motion(&mut self.chain, &self.r_bt, &self.t_tb, q, qd);
        ev.set_env(self.env.wrench(&ev.pose, &ev.twist), &self.r_bt);
        ev
    }

    /// Task-axes wrench → base-axes wrench.
    fn to_base(&self, w: &Vector6<f64>) -> Vector6<f64> {
        to_base(&self.r_bt, w)
    }

    /// Joint friction f(q̇) and its slope ∂f/∂q̇.
    fn friction(&self, qd: &JointVectorN<N>) -> (JointVectorN<N>, JointVectorN<N>) {
        let e = self.p.friction_velocity;
        let mut f = JointVectorN::<N>::zeros();
        let mut b = JointVectorN::<N>::zeros();
        for i in 0..N {
            let v = qd[i];
            let s = (v * v + e * e).sqrt();
            let fc = self.p.coulomb_friction[i];
            f[i] = self.p.viscous_friction[i] * v + fc * v / s;
            b[i] = self.p.viscous_friction[i] + fc * e * e / (s * s * s);
            if self.friction_factor != 1.0 {
                f[i] *= self.friction_factor;
                b[i] *= self.friction_factor;
            }
        }
        (f, b)
    }

    /// The robot's commanded torque (beyond gravity compensation), saturated,
    /// and which joints the saturation clamped.
    fn command_torque(
        &self,
        cmd: &RobotCommandN<N>,
        ev: &Eval<N>,
        q: &JointVectorN<N>,
        qd: &JointVectorN<N>,
    ) -> (JointVectorN<N>, [bool; N]) {
        let mut tau = JointVectorN::<N>::zeros();
        if self.cyc.holding {
            for i in 0..N {
                let k = self.p.hold_stiffness;
                let d = 2.0 * (k * ev.m[(i, i)]).sqrt();
                tau[i] = k * (self.anchor[i] - q[i]) - d * qd[i];
            }
        } else {
            let w = common::command_wrench(cmd, &ev.pose, &ev.twist, &self.lambda);
            if w != Vector6::zeros() {
                tau += ev.jac.tr_mul(&self.to_base(&w));
            }
            if cmd.flags.contains(CommandFlags::JOINT_TORQUE) {
                tau += cmd.tau;
            }
            if cmd.flags.contains(CommandFlags::JOINT_POSITION) {
                for i in 0..N {
                    tau[i] += self.p.joint_stiffness[i] * (cmd.q[i] - q[i])
                        - self.p.joint_damping[i] * qd[i];
                }
            }
        }
        let mut saturated = [false; N];
        if self.p.torque_limits {
            for i in 0..N {
                let lim = self.tau_max[i];
                let sat = tau[i].abs() > lim;
                if sat {
                    tau[i] = tau[i].clamp(-lim, lim);
                }
                saturated[i] = sat;
            }
        }
        (tau, saturated)
    }

    /// Records the joints whose saturation began (events) this cycle.
    fn note_saturation(&mut self, saturated: &[bool; N]) {
        if !self.p.torque_limits {
            return;
        }
        for (i, &sat) in saturated.iter().enumerate() {
            if sat != self.saturated[i] {
                self.saturated[i] = sat;
                if sat {
                    self.cyc.events.push(
                        self.cyc.time,
                        RobotEventKind::TorqueSaturated { joint: i as u8 },
                    );
                }
            }
        }
    }

    /// q̈ (explicit) at (q, q̇) with its evaluation.
    fn accel(
        &self,
        cmd: &RobotCommandN<N>,
        ev: &Eval<N>,
        q: &JointVectorN<N>,
        qd: &JointVectorN<N>,
    ) -> JointVectorN<N> {
        let (tau, _) = self.command_torque(cmd, ev, q, qd);
        let rhs = tau + ev.tau_env - ev.bias;
        match Chol::new(&ev.m) {
            Some(ch) => ch.solve(&rhs),
            None => JointVectorN::<N>::from_element(f64::NAN),
        }
    }

    /// The semi-implicit substep's matrix at the current evaluation and
    /// state, M + h B + h Jᵀ D_c J (lower triangle: all the factorisation
    /// reads), and the joint friction f(q̇).
    /// `task_jacobian`: `jac_t` is the task Jacobian of this evaluation (the
    /// cycle's end), so its rows are reused instead of rotated again.
    fn step_matrix(&self, h: f64, task_jacobian: bool) -> (JointMatrixN<N>, JointVectorN<N>) {
        let ev = &self.cur;
        let (f, b) = self.friction(&self.qd);
        let mut a = ev.m;
        for i in 0..N {
            a[(i, i)] += h * b[i];
        }
        // Contact damping and regularised friction, implicit too:
        // + h Jᵀ D_c J with D_c = −∂W_env/∂twist in base axes.
        let dc = self.env.damping(&ev.pose, &ev.twist);
        if dc != Matrix6::zeros() {
            let r_tb = self.r_bt.transpose();
            let jv = if task_jacobian {
                self.jac_t.fixed_rows::<3>(0).into_owned()
            } else {
                r_tb * ev.jac.fixed_rows::<3>(0)
            };
            let point_contact = dc.fixed_view::<3, 3>(0, 3) == Matrix3::zeros()
                && dc.fixed_view::<3, 3>(3, 0) == Matrix3::zeros()
                && dc.fixed_view::<3, 3>(3, 3) == Matrix3::zeros();
            if point_contact {
                // Translational block only (point contacts): Jvᵀ D Jv.
                let d3 = dc.fixed_view::<3, 3>(0, 0).into_owned();
                let djv = d3 * jv;
                for j in 0..N {
                    let dj = djv.column(j);
                    for i in j..N {
                        let ji = jv.column(i);
                        a[(i, j)] += (ji[0] * dj[0] + ji[1] * dj[1] + ji[2] * dj[2]) * h;
                    }
                }
            } else {
                let jt = if task_jacobian {
                    self.jac_t
                } else {
                    let jw = r_tb * ev.jac.fixed_rows::<3>(3);
                    let mut jt = Jac::<N>::zeros();
                    jt.fixed_rows_mut::<3>(0).copy_from(&jv);
                    jt.fixed_rows_mut::<3>(3).copy_from(&jw);
                    jt
                };
                a += jt.tr_mul(&(dc * jt)) * h;
            }
        }
        (a, f)
    }

    /// Factors the next semi-implicit substep's matrix at the current
    /// evaluation (it does not depend on the command).
    /// `task_jacobian` as for [`SimLwrN::step_matrix`].
    fn prepare_step(&mut self, task_jacobian: bool) {
        let (a, f) = self.step_matrix(self.p.period_s / self.substeps as f64, task_jacobian);
        self.step_ok = self.step_chol.refactor(&a);
        self.step_friction = f;
        self.step_valid = true;
    }

    fn substep_semi_implicit(&mut self, cmd: &RobotCommandN<N>, h: f64, first: bool) {
        if !self.step_valid {
            self.prepare_step(false);
        }
        self.step_valid = false;
        let (q, qd) = (self.q, self.qd);
        let ev = &self.cur;
        let (tau, saturated) = self.command_torque(cmd, ev, &q, &qd);
        let f = self.step_friction;
        let rhs = (tau + ev.tau_env - ev.bias - f) * h;
        let dqd = if self.step_ok {
            self.step_chol.solve(&rhs)
        } else {
            JointVectorN::<N>::from_element(f64::NAN)
        };
        if first {
            self.note_saturation(&saturated);
        }
        if self.p.joint_torque_control {
            self.tau_joint = tau - f;
        }
        let qd1 = qd + dqd;
        self.dissipated += f.dot(&qd1) * h;
        self.qd = qd1;
        self.q = q + qd1 * h;
    }

    fn substep_rk4(&mut self, cmd: &RobotCommandN<N>, h: f64, first: bool) {
        let (q, qd) = (self.q, self.qd);
        let e1 = self.cur;
        if first {
            let (_, saturated) = self.command_torque(cmd, &e1, &q, &qd);
            self.note_saturation(&saturated);
        }
        let a1 = self.accel(cmd, &e1, &q, &qd);
        let (q2, qd2) = (q + qd * (0.5 * h), qd + a1 * (0.5 * h));
        let e2 = self.eval(&q2, &qd2);
        let a2 = self.accel(cmd, &e2, &q2, &qd2);
        let (q3, qd3) = (q + qd2 * (0.5 * h), qd + a2 * (0.5 * h));
        let e3 = self.eval(&q3, &qd3);
        let a3 = self.accel(cmd, &e3, &q3, &qd3);
        let (q4, qd4) = (q + qd3 * h, qd + a3 * h);
        let e4 = self.eval(&q4, &qd4);
        let a4 = self.accel(cmd, &e4, &q4, &qd4);
        self.q = q + (qd + qd2 * 2.0 + qd3 * 2.0 + qd4) * (h / 6.0);
        let qd1 = qd + (a1 + a2 * 2.0 + a3 * 2.0 + a4) * (h / 6.0);
        // Friction split off and applied implicitly (Lie splitting):
        // (M + h B) Δq̇ = −h f(q̇), stable for the steep Coulomb law.
        let (f, b) = self.friction(&qd1);
        if f.iter().any(|v| *v != 0.0) {
            let mut a = e1.m;
            for i in 0..N {
                a[(i, i)] += h * b[i];
            }
            let d = match Chol::new(&a) {
                Some(ch) => ch.solve(&(-f * h)),
                None => JointVectorN::<N>::from_element(f64::NAN),
            };
            self.dissipated += f.dot(&(qd1 + d)) * h;
            self.qd = qd1 + d;
        } else {
            self.qd = qd1;
        }
    }

    /// Hard joint stops; raises an event on reaching one.
    fn enforce_limits(&mut self) {
        if !self.p.joint_limits {
            return;
        }
        for i in 0..N {
            let mut hit = false;
            if self.q[i] > self.q_max[i] {
                self.q[i] = self.q_max[i];
                self.qd[i] = self.qd[i].min(0.0);
                hit = true;
            } else if self.q[i] < self.q_min[i] {
                self.q[i] = self.q_min[i];
                self.qd[i] = self.qd[i].max(0.0);
                hit = true;
            }
            let at = hit || self.q[i] >= self.q_max[i] || self.q[i] <= self.q_min[i];
            if at && !self.at_limit[i] {
                self.cyc
                    .events
                    .push(self.cyc.time, RobotEventKind::JointLimit { joint: i as u8 });
            }
            self.at_limit[i] = at;
        }
    }

    /// Task Jacobian and Λ at the current evaluation (once per cycle).
    fn update_cycle_model(&mut self) {
        let r_tb = self.r_bt.transpose();
        let jb = &self.cur.jac;
        let mut jt = TaskJacobianN::<N>::zeros();
        jt.fixed_rows_mut::<3>(0)
            .copy_from(&(r_tb * jb.fixed_rows::<3>(0)));
        jt.fixed_rows_mut::<3>(3)
            .copy_from(&(r_tb * jb.fixed_rows::<3>(3)));
        self.jac_t = jt;
        match &mut self.nominal {
            Some(n) => n.mass_matrix(&self.q, &mut self.m_nominal),
            None => self.m_nominal = self.cur.m,
        }
        self.lambda_valid = false;
        let semi_implicit = self.p.integrator == Integrator::SemiImplicit;
        if semi_implicit && self.p.cartesian_inertia {
            // The state's Λ and the next substep need one factorisation each;
            // done in lockstep (same numbers as one after the other), into
            // the backend's own storage.
            let (a, f) = self.step_matrix(self.p.period_s / self.substeps as f64, true);
            let (ok_m, ok_a) = self
                .m_chol
                .refactor_pair(&self.m_nominal, &mut self.step_chol, &a);
            self.lambda = lambda_from_factor(ok_m.then_some(&self.m_chol), &self.jac_t);
            self.lambda_valid = true;
            self.step_ok = ok_a;
            self.step_friction = f;
            self.step_valid = true;
        } else {
            if semi_implicit {
                self.prepare_step(true);
            }
            if self.p.cartesian_inertia {
                self.ensure_lambda();
            }
        }
    }

    /// Computes Λ at the current evaluation if not done yet.
    fn ensure_lambda(&mut self) {
        if !self.lambda_valid {
            self.lambda = cartesian_inertia_fast(&self.m_nominal, &self.jac_t);
            self.lambda_valid = true;
        }
    }

    fn fill(&mut self, s: &mut RobotStateN<N>) {
        s.time = self.cyc.time;
        s.cycle = self.cyc.cycle;
        s.period = self.p.period_s;
        s.n_joints = N;
        s.q = self.q;
        s.qd = self.qd;
        s.tau_measured = self.tau_joint;
        s.tau_external = self.cur.tau_env;
        s.pose = self.cur.pose;
        s.twist = self.cur.twist;
        let mut w = -self.cur.env;
        if self.p.force_noise > 0.0 {
            for i in 0..3 {
                w[i] += self.p.force_noise * self.noise.normal();
            }
        }
        if self.p.torque_noise > 0.0 {
            for i in 3..6 {
                w[i] += self.p.torque_noise * self.noise.normal();
            }
        }
        s.wrench = w;
        s.jacobian = self.jac_t;
        s.mass_matrix = self.m_nominal;
        s.cartesian_inertia = self.lambda;
        let mut f = StateFlags::JOINTS
            | StateFlags::EXTERNAL_TORQUE
            | StateFlags::WRENCH
            | StateFlags::MODEL
            | StateFlags::COMMANDING;
        f.set(StateFlags::CARTESIAN_INERTIA, self.lambda_valid);
        f.set(StateFlags::GRAVITY_COMPENSATED, self.p.gravity_compensation);
        f.set(StateFlags::HOLDING, self.cyc.holding);
        f.set(StateFlags::AT_LIMIT, self.at_limit.iter().any(|&b| b));
        f.set(StateFlags::CONTACT, self.cyc.in_contact);
        s.flags = f;
    }
}

/// Λ = (J M⁻¹ Jᵀ)⁻¹, allocation-free (damped near singularities): moved
/// to `taskframe-robot-model` (a robot client needs it without the
/// simulation); re-exported here for this crate's callers.
pub use taskframe_robot_model::cartesian_inertia_fast;
use taskframe_robot_model::cartesian_inertia_from_factor as lambda_from_factor;

impl<const N: usize> RobotBackend<N> for SimLwrN<N> {
    fn task_frame_in_base(&self) -> Option<Isometry3<f64>> {
        Some(common::isometry(
            self.p.task_frame_xyz,
            self.p.task_frame_rpy,
        ))
    }

    fn info(&self) -> RobotInfoN<N> {
        RobotInfoN {
            name: "sim-lwr",
            n_joints: N,
            period: self.p.period_s,
            simulated: true,
            q_min: self.q_min,
            q_max: self.q_max,
            qd_max: self.qd_max,
            tau_max: self.tau_max,
        }
    }

    fn start(&mut self, state: &mut RobotStateN<N>) -> Result<(), RobotError> {
        self.reset();
        self.cyc.start();
        self.fill(state);
        Ok(())
    }

    fn read_state(&mut self, state: &mut RobotStateN<N>) -> Result<(), RobotError> {
        self.cyc.require_started("sim-lwr")?;
        self.fill(state);
        Ok(())
    }

    fn write_command(&mut self, command: &RobotCommandN<N>) -> Result<(), RobotError> {
        let start = self.cyc.begin(
            "sim-lwr",
            command.is_finite(),
            command.flags.contains(CommandFlags::HOLD),
        )?;
        if start.engaged {
            self.anchor = self.q;
        }
        if command.flags.contains(CommandFlags::CARTESIAN_IMPEDANCE) {
            self.ensure_lambda();
        }
        let n = self.substeps;
        let h = self.p.period_s / n as f64;
        for k in 0..n {
            match self.p.integrator {
                Integrator::SemiImplicit => self.substep_semi_implicit(command, h, k == 0),
                Integrator::Rk4 => self.substep_rk4(command, h, k == 0),
            }
            self.enforce_limits();
            let (q, qd) = (self.q, self.qd);
            self.cur
                .update_motion(&mut self.chain, &self.r_bt, &self.t_tb, &q, &qd);
            self.env.advance(&self.cur.pose, &self.cur.twist, h);
            // The environment's wrench after its step.
            let w = self.env.wrench(&self.cur.pose, &self.cur.twist);
            self.cur.set_env(w, &self.r_bt);
        }
        let finite = self.q.iter().all(|v| v.is_finite()) && self.qd.iter().all(|v| v.is_finite());
        self.cyc.advance(self.p.period_s, finite, "joint state")?;
        self.update_cycle_model();
        let c = self.env.in_contact(&self.cur.pose);
        self.cyc.end(c, start)
    }

    fn stop(&mut self) -> Result<(), RobotError> {
        self.cyc.started = false;
        Ok(())
    }

    fn poll_event(&mut self) -> Option<RobotEvent> {
        self.cyc.events.pop()
    }

    fn ground_truth(&self, truth: &mut GroundTruth) -> bool {
        truth.contact_wrench = -self.cur.env;
        truth.kinetic_energy = self.kinetic_energy();
        truth.gravity_energy = 0.0;
        truth.contact_energy = self.env.potential_energy(&self.cur.pose);
        truth.progress = self.env.progress();
        truth.dissipated = self.dissipated;
        true
    }
}

/// The `[robot]` keys that choose the arm (read first: the arm's joint
/// count decides which [`SimLwrN`] to build).
#[derive(Deserialize)]
struct ArmKeys {
    model: Option<String>,
    urdf: Option<String>,
    #[serde(default = "lwr_base")]
    base_link: String,
    #[serde(default = "lwr_tip")]
    tip_link: String,
}

fn lwr_base() -> String {
    LWR4PLUS_BASE.into()
}

fn lwr_tip() -> String {
    LWR4PLUS_TIP.into()
}

/// The arm the recipe names, if it loads (else the 7-joint build reports
/// the problem): its joint count decides the build, and the model is
/// passed on so the URDF is parsed once.
fn arm_model(params: &PluginParams, ctx: &BuildContext) -> Option<RobotModel> {
    let k: ArmKeys = params.parse().ok()?;
    let m = load_model(
        k.model.as_deref(),
        k.urdf.as_deref(),
        &k.base_link,
        &k.tip_link,
        ctx,
    )
    .ok()?;
    Some(m)
}

/// Builds `sim-lwr` at the arm's joint count: a 7-joint arm directly, a 6-
/// or 8-joint one inside a [`ResizedRobot`] (the run takes it out).
fn build(params: &PluginParams, ctx: &BuildContext) -> Result<Box<dyn RobotBackend>, RecipeError> {
    let model = arm_model(params, ctx);
    Ok(match model.as_ref().map(RobotModel::dof) {
        Some(6) => Box::new(ResizedRobot::new(AnyRobot::Joints6(Box::new(
            SimLwrN::<6>::from_params_with_model(params, ctx, model)?,
        )))),
        Some(8) => Box::new(ResizedRobot::new(AnyRobot::Joints8(Box::new(
            SimLwrN::<8>::from_params_with_model(params, ctx, model)?,
        )))),
        Some(7) => Box::new(SimLwr::from_params_with_model(params, ctx, model)?),
        // Another joint count, or a model that does not load: the 7-joint
        // build loads it again and reports the problem.
        _ => Box::new(SimLwr::from_params(params, ctx)?),
    })
}

taskframe_core::inventory::submit! {
    PluginEntry::<dyn RobotBackend> {
        name: "sim-lwr",
        summary: "simulated 7-DOF KUKA LWR 4+ (project URDF; or a bundled / URDF arm of 6, 7 or 8 joints) with a tool on an F/T sensor, torque control, friction, limits, in the [environment]",
        params: LWR_DOCS,
        build,
    }
}
