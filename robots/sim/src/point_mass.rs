//! Backend `sim-point-mass`: a Cartesian mass-damper robot (the TCP as a
//! rigid body) in contact with an environment, for quick controller tests.
//!
//! Dynamics in the task frame (gravity compensated, isotropic inertia, so no
//! gyroscopic term):
//!
//! m v̇ = F_cmd + F_env − d v,  I ω̇ = M_cmd + M_env − d_r ω,  Ṙ = [ω]× R
//!
//! Integration: each substep holds the forces at their value at the start
//! of the substep (zero-order hold) and integrates the linear mass-damper
//! exactly (exponential integrator): with a = d/m and v∞ = F/d,
//! v(h) = v∞ + (v₀ − v∞) e^{−a h}, x(h) = x₀ + v∞ h + (v₀ − v∞)(1 − e^{−a h})/a
//! (a = 0: v = v₀ + F h/m, x = x₀ + v₀ h + F h²/2m). The rotation advances
//! by exp([θ]×) with θ the integral of ω over the substep. A constant
//! command is therefore reproduced exactly, whatever the step.

use nalgebra::{Isometry3, Matrix6, Translation3, UnitQuaternion, Vector3, Vector6};
use serde::Deserialize;
use taskframe_core::params::PluginParams;
use taskframe_core::plugin::BuildContext;
use taskframe_core::registry::{ParamDoc, PluginEntry};
use taskframe_core::robot::{
    CommandFlags, ContactEnvironment, GroundTruth, JointVector, RobotBackend, RobotCommand,
    RobotError, RobotEvent, RobotInfo, RobotState, StateFlags,
};
use taskframe_core::RecipeError;

use crate::common::{self, Noise};

/// Parameters of `sim-point-mass` (table `[robot]`).
#[derive(Debug, Clone, PartialEq, Deserialize)]
#[serde(deny_unknown_fields, default)]
pub struct PointMassParams {
    /// Translational mass m, kg.
    pub mass: f64,
    /// Rotational inertia I (isotropic), kg·m².
    pub inertia: f64,
    /// Translational damping d, N·s/m.
    pub damping: f64,
    /// Rotational damping d_r, N·m·s/rad.
    pub angular_damping: f64,
    /// 6 (full rigid body) or 3 (translation only, orientation held).
    pub dof: u32,
    /// Control period, s.
    pub period_s: f64,
    /// Physics substeps per control period.
    pub substeps: u32,
    /// Start position of the TCP in the task frame, m.
    pub start_xyz: [f64; 3],
    /// Start orientation (roll, pitch, yaw), rad.
    pub start_rpy: [f64; 3],
    /// Standard deviation of the F/T sensor's force noise, N.
    pub force_noise: f64,
    /// Standard deviation of the F/T sensor's moment noise, N·m.
    pub torque_noise: f64,
    /// Seed of the sensor noise.
    pub seed: u64,
    /// Hold stiffness (translation), N/m.
    pub hold_stiffness: f64,
    /// Hold stiffness (rotation), N·m/rad.
    pub hold_rot_stiffness: f64,
    /// Execution duration, s (read by `taskframe run`).
    pub duration_s: f64,
}

impl Default for PointMassParams {
    fn default() -> Self {
        PointMassParams {
            mass: 2.0,
            inertia: 0.02,
            damping: 0.0,
            angular_damping: 0.0,
            dof: 6,
            period_s: 0.001,
            substeps: 4,
            start_xyz: [0.0, 0.0, 0.05],
            start_rpy: [0.0, 0.0, 0.0],
            force_noise: 0.0,
            torque_noise: 0.0,
            seed: 1,
            hold_stiffness: 2000.0,
            hold_rot_stiffness: 50.0,
            duration_s: 20.0,
        }
    }
}

const POINT_MASS_DOCS: &[ParamDoc] = &[
    ParamDoc {
        name: "mass",
        ty: "float",
        default: "2.0",
        doc: "translational mass m, kg",
    },
    ParamDoc {
        name: "inertia",
        ty: "float",
        default: "0.02",
        doc: "isotropic rotational inertia I, kg·m²",
    },
    ParamDoc {
        name: "damping",
        ty: "float",
        default: "0.0",
        doc: "translational damping d, N·s/m",
    },
    ParamDoc {
        name: "angular_damping",
        ty: "float",
        default: "0.0",
        doc: "rotational damping, N·m·s/rad",
    },
    ParamDoc {
        name: "dof",
        ty: "integer",
        default: "6",
        doc: "6 (rigid body) or 3 (translation, orientation held)",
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
        default: "4",
        doc: "physics substeps per control period",
    },
    ParamDoc {
        name: "start_xyz",
        ty: "[float; 3]",
        default: "[0.0, 0.0, 0.05]",
        doc: "start TCP position in the task frame, m",
    },
    ParamDoc {
        name: "start_rpy",
        ty: "[float; 3]",
        default: "[0.0, 0.0, 0.0]",
        doc: "start TCP orientation (roll, pitch, yaw), rad",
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
        name: "hold_stiffness",
        ty: "float",
        default: "2000.0",
        doc: "stiffness of the hold (safe stop), N/m; critically damped",
    },
    ParamDoc {
        name: "hold_rot_stiffness",
        ty: "float",
        default: "50.0",
        doc: "rotational stiffness of the hold, N·m/rad",
    },
    ParamDoc {
        name: "duration_s",
        ty: "float",
        default: "20.0",
        doc: "execution duration, s (read by `taskframe run`)",
    },
];

/// The `sim-point-mass` backend.
#[derive(Clone)]
pub struct PointMass {
    p: PointMassParams,
    env: Box<dyn ContactEnvironment>,
    noise: Noise,
    /// Running, clock, hold, contact state and events (shared with
    /// `sim-lwr`).
    cyc: common::Cycles,
    pose: Isometry3<f64>,
    twist: Vector6<f64>,
    contact: Vector6<f64>,
    anchor: Isometry3<f64>,
    dissipated: f64,
    lambda: Matrix6<f64>,
}

impl PointMass {
    /// A point-mass robot with parameters `p` in environment `env`
    /// (parameters are assumed valid; [`build`](Self::from_params) checks them).
    pub fn new(p: PointMassParams, env: Box<dyn ContactEnvironment>) -> Self {
        let mut lambda = Matrix6::zeros();
        for i in 0..3 {
            lambda[(i, i)] = p.mass;
            lambda[(i + 3, i + 3)] = p.inertia;
        }
        let start = common::isometry(p.start_xyz, p.start_rpy);
        PointMass {
            noise: Noise::new(p.seed),
            p,
            env,
            cyc: common::Cycles::default(),
            pose: start,
            twist: Vector6::zeros(),
            contact: Vector6::zeros(),
            anchor: start,
            dissipated: 0.0,
            lambda,
        }
    }

    /// Checks parameters and builds, with the recipe's environment.
    pub fn from_params(params: &PluginParams, ctx: &BuildContext) -> Result<Self, RecipeError> {
        let p: PointMassParams = params.parse()?;
        common::non_negative(params, "mass", &[p.mass], false)?;
        common::non_negative(params, "inertia", &[p.inertia], false)?;
        common::non_negative(params, "damping", &[p.damping], true)?;
        common::non_negative(params, "angular_damping", &[p.angular_damping], true)?;
        if p.dof != 3 && p.dof != 6 {
            return Err(params.error("dof", format!("`dof` must be 3 or 6, got {}", p.dof)));
        }
        common::non_negative(params, "period_s", &[p.period_s], false)?;
        if p.substeps == 0 || p.substeps > 1000 {
            return Err(params.error("substeps", "`substeps` must be 1 to 1000"));
        }
        common::finite(params, "start_xyz", &p.start_xyz)?;
        common::finite(params, "start_rpy", &p.start_rpy)?;
        common::non_negative(params, "force_noise", &[p.force_noise], true)?;
        common::non_negative(params, "torque_noise", &[p.torque_noise], true)?;
        common::non_negative(params, "hold_stiffness", &[p.hold_stiffness], true)?;
        common::non_negative(params, "hold_rot_stiffness", &[p.hold_rot_stiffness], true)?;
        common::non_negative(params, "duration_s", &[p.duration_s], false)?;
        common::period_and_duration(params, p.period_s, p.duration_s)?;
        let env = common::environment_from_recipe(params, ctx)?;
        // The contact spring is explicit within a substep: h √(k/m) ≤ 0.5
        // (as sim-lwr); more substeps when needed, refused beyond 1000.
        let mut p = p;
        let k = env.max_stiffness();
        if k > 0.0 {
            let needed = (p.period_s * (k / p.mass).sqrt() / 0.5).ceil();
            if needed > 1000.0 {
                return Err(params.error(
                    "substeps",
                    format!(
                        "the [environment] contact stiffness {k:e} N/m cannot be integrated: with mass {} kg it needs {needed:e} substeps of period_s = {} s (at most 1000); use a stiffness up to {:.3e} N/m",
                        p.mass,
                        p.period_s,
                        (500.0 / p.period_s).powi(2) * p.mass
                    ),
                ));
            }
            p.substeps = p.substeps.max(needed as u32);
        }
        Ok(PointMass::new(p, env))
    }

    /// The contact environment.
    pub fn environment(&self) -> &dyn ContactEnvironment {
        self.env.as_ref()
    }

    /// The parameters.
    pub fn params(&self) -> &PointMassParams {
        &self.p
    }

    fn fill(&mut self, s: &mut RobotState) {
        s.time = self.cyc.time;
        s.cycle = self.cyc.cycle;
        s.period = self.p.period_s;
        s.n_joints = 0;
        s.q = JointVector::zeros();
        s.qd = JointVector::zeros();
        s.tau_measured = JointVector::zeros();
        s.tau_external = JointVector::zeros();
        s.pose = self.pose;
        s.twist = self.twist;
        let mut w = self.contact;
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
        s.jacobian.fill(0.0);
        s.mass_matrix.fill(0.0);
        s.cartesian_inertia = self.lambda;
        let mut f = StateFlags::WRENCH
            | StateFlags::CARTESIAN_INERTIA
            | StateFlags::COMMANDING
            | StateFlags::GRAVITY_COMPENSATED;
        f.set(StateFlags::HOLDING, self.cyc.holding);
        f.set(StateFlags::CONTACT, self.cyc.in_contact);
        s.flags = f;
    }

    /// Integrates one substep of `h` seconds with `cmd` (already checked).
    fn substep(&mut self, cmd: &RobotCommand, h: f64) {
        let env_w = self.env.wrench(&self.pose, &self.twist);
        let robot_w = if self.cyc.holding {
            common::hold_wrench(
                &self.anchor,
                &self.pose,
                &self.twist,
                &self.lambda,
                self.p.hold_stiffness,
                self.p.hold_rot_stiffness,
            )
        } else {
            common::command_wrench(cmd, &self.pose, &self.twist, &self.lambda)
        };
        let w = env_w + robot_w;
        let v0 = Vector3::new(self.twist[0], self.twist[1], self.twist[2]);
        let w0 = Vector3::new(self.twist[3], self.twist[4], self.twist[5]);
        let (dx, v1) = exact_mass_damper(
            self.p.mass,
            self.p.damping,
            &v0,
            &Vector3::new(w[0], w[1], w[2]),
            h,
        );
        self.dissipated += self.p.damping * 0.5 * (v0.norm_squared() + v1.norm_squared()) * h;
        self.pose.translation = Translation3::from(self.pose.translation.vector + dx);
        let w1 = if self.p.dof == 6 {
            let (dth, w1) = exact_mass_damper(
                self.p.inertia,
                self.p.angular_damping,
                &w0,
                &Vector3::new(w[3], w[4], w[5]),
                h,
            );
            self.dissipated +=
                self.p.angular_damping * 0.5 * (w0.norm_squared() + w1.norm_squared()) * h;
            self.pose.rotation = UnitQuaternion::from_scaled_axis(dth) * self.pose.rotation;
            self.pose.rotation.renormalize_fast();
            w1
        } else {
            Vector3::zeros()
        };
        self.twist = Vector6::new(v1.x, v1.y, v1.z, w1.x, w1.y, w1.z);
        self.env.advance(&self.pose, &self.twist, h);
    }
}

/// Exact step of m v̇ = F − d v over `h` with constant F: returns
/// (Δx, v(h)); see the module docs.
pub fn exact_mass_damper(
    m: f64,
    d: f64,
    v0: &Vector3<f64>,
    f: &Vector3<f64>,
    h: f64,
) -> (Vector3<f64>, Vector3<f64>) {
    let a = d / m;
    if a * h < 1e-9 {
        let v1 = v0 + f * (h / m);
        (v0 * h + f * (0.5 * h * h / m), v1)
    } else {
        let vinf = f / d;
        let e = (-a * h).exp();
        let v1 = vinf + (v0 - vinf) * e;
        let dx = vinf * h + (v0 - vinf) * ((1.0 - e) / a);
        (dx, v1)
    }
}

impl RobotBackend for PointMass {
    fn info(&self) -> RobotInfo {
        RobotInfo {
            name: "sim-point-mass",
            n_joints: 0,
            period: self.p.period_s,
            simulated: true,
            q_min: JointVector::zeros(),
            q_max: JointVector::zeros(),
            qd_max: JointVector::zeros(),
            tau_max: JointVector::zeros(),
        }
    }

    fn start(&mut self, state: &mut RobotState) -> Result<(), RobotError> {
        let start = common::isometry(self.p.start_xyz, self.p.start_rpy);
        self.pose = start;
        self.anchor = start;
        self.twist = Vector6::zeros();
        self.dissipated = 0.0;
        self.noise = Noise::new(self.p.seed);
        self.env.reset();
        self.contact = -self.env.wrench(&self.pose, &self.twist);
        let touching = self.env.in_contact(&self.pose);
        self.cyc.reset(touching);
        self.cyc.start();
        self.fill(state);
        Ok(())
    }

    fn read_state(&mut self, state: &mut RobotState) -> Result<(), RobotError> {
        self.cyc.require_started("sim-point-mass")?;
        self.fill(state);
        Ok(())
    }

    fn write_command(&mut self, command: &RobotCommand) -> Result<(), RobotError> {
        let start = self.cyc.begin(
            "sim-point-mass",
            command.is_finite(),
            command.flags.contains(CommandFlags::HOLD),
        )?;
        if start.engaged {
            self.anchor = self.pose;
        }
        let n = self.p.substeps;
        let h = self.p.period_s / n as f64;
        for _ in 0..n {
            self.substep(command, h);
        }
        let finite = self.pose.translation.vector.iter().all(|v| v.is_finite())
            && self.twist.iter().all(|v| v.is_finite());
        self.cyc
            .advance(self.p.period_s, finite, "point-mass state")?;
        self.contact = -self.env.wrench(&self.pose, &self.twist);
        let c = self.env.in_contact(&self.pose);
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
        let v = Vector3::new(self.twist[0], self.twist[1], self.twist[2]);
        let w = Vector3::new(self.twist[3], self.twist[4], self.twist[5]);
        truth.contact_wrench = self.contact;
        truth.kinetic_energy =
            0.5 * self.p.mass * v.norm_squared() + 0.5 * self.p.inertia * w.norm_squared();
        truth.gravity_energy = 0.0;
        truth.contact_energy = self.env.potential_energy(&self.pose);
        truth.progress = self.env.progress();
        truth.dissipated = self.dissipated;
        true
    }
}

fn build(params: &PluginParams, ctx: &BuildContext) -> Result<Box<dyn RobotBackend>, RecipeError> {
    Ok(Box::new(PointMass::from_params(params, ctx)?))
}

taskframe_core::inventory::submit! {
    PluginEntry::<dyn RobotBackend> {
        name: "sim-point-mass",
        summary: "Cartesian mass-damper robot (6-D or 3-D) in contact with the [environment], for quick controller tests",
        params: POINT_MASS_DOCS,
        build,
    }
}
