//! Controller `hybrid-force-impedance`: the hybrid force/impedance
//! controller of Peternel et al. 2017, eqs. (13)–(14), per task-frame axis.
//!
//! `F_cmd = F_imp + F_for`, with
//! - position axes: impedance `F_imp = K (x_d − x) + D (ẋ_d − ẋ)`, K from
//!   the stiffness law (changing with the force reference), plus the
//!   inertia feed-forward `Λ ẍ_d` (option `acceleration_feedforward`);
//! - force axes: a PI loop with feed-forward of the reference and
//!   anti-windup, `F_for = F_d + k_p (F_d − F) + ∫ k_i (F_d − F) dt`, plus
//!   damping;
//! - free axes: zero stiffness, damping only;
//! - axes the strategy does not cover (orientation when rotational axes were
//!   not recorded): held by impedance;
//! - D by double diagonalisation (Albu-Schäffer, Ott, Frese, Hirzinger,
//!   ICRA 2003) of the Cartesian inertia Λ and K with damping ratio ζ;
//! - joint torques `τ = Jᵀ F_cmd + (I − Jᵀ J̄ᵀ) τ₀`, with the dynamically
//!   consistent pseudo-inverse `J̄ = M⁻¹ Jᵀ Λ` and a posture torque
//!   `τ₀ = k_n (q₀ − q) − d_n q̇` for the redundant joint (gravity is
//!   compensated by the robot), plus optional model-based joint friction
//!   compensation `F̂_c tanh(q̇/v_f) + B̂ q̇`;
//! - optionally (`momentum_observer`) a generalised-momentum disturbance
//!   observer (De Luca & Mattone, ICRA 2003; Haddadin, De Luca &
//!   Albu-Schäffer, IEEE T-RO 33(6) 2017, eq. 29) on the client's nominal
//!   model: `r = K_O (p − p₀ − ∫ (τ + r) dt)`, `p = M q̇`, which follows
//!   the total disturbance torque with the first-order lag `K_O/(s + K_O)`;
//!   the part that the F/T sensor does not explain,
//!   `τ̂_d = r − LP(Jᵀ W_env)`, is friction and model error and is
//!   cancelled, `τ −= sat(τ̂_d)`. So the wiping tracks with a friction model
//!   that is wrong or absent.
//!
//! Joint count: [`HybridControllerN`] is generic over the arm's joint count
//! `N` ([`HybridController`] is the 7-joint one the registry builds;
//! [`Controller::resized`] gives the 6- and 8-joint ones), with the same
//! arithmetic for every `N`.
//!
//! Safety: force/torque limits clip the command; a non-finite input, a
//! velocity above its limit, a pose outside the workspace box or a measured
//! wrench far beyond the limits (`max_measured_force`,
//! `max_measured_torque`) enter a safe stop (hold with damping) reported as
//! an event. A step never allocates and never writes a non-finite value.
#![forbid(unsafe_code)]

use nalgebra::{Matrix6, Vector3, Vector6};
use serde::Deserialize;
use taskframe_core::control::{
    AnyController, ControlInputN, ControlOutputN, Controller, JointMatrixN, JointVectorN,
    SafetyEvent, Setpoint,
};
use taskframe_core::params::PluginParams;
use taskframe_core::plugin::BuildContext;
use taskframe_core::registry::{ParamDoc, PluginEntry};
use taskframe_core::robot::{JointValues, SUPPORTED_JOINTS};
use taskframe_core::strategy::{ControllerKind, Strategy};
use taskframe_core::{Axis, RecipeError};

/// The hybrid controller's own errors; each becomes core's
/// `Error::Stage { stage: "controller" }` with this error as its source.
#[derive(Debug, Clone, PartialEq, Eq, thiserror::Error)]
#[non_exhaustive]
pub enum HybridError {
    /// `friction_coulomb` / `friction_viscous` lists whose length is not
    /// the arm's joint count (nor empty).
    #[error("[controller] friction_coulomb / friction_viscous: {coulomb} / {viscous} values for an arm of {joints} joints; expected {joints} (or all zero)")]
    FrictionLength {
        /// `friction_coulomb`'s length.
        coulomb: usize,
        /// `friction_viscous`'s length.
        viscous: usize,
        /// The arm's joint count.
        joints: usize,
    },
}

impl From<HybridError> for taskframe_core::Error {
    /// `controller: <error>`, with the [`HybridError`] kept as the source.
    fn from(e: HybridError) -> Self {
        taskframe_core::Error::caused("controller", e)
    }
}

/// Plugins this crate registers, as `(stage table, name)`.
pub const PLUGINS: &[(&str, &str)] = &[("controller", "hybrid-force-impedance")];

/// How one axis is controlled.
#[derive(Debug, Clone, Copy, PartialEq, Eq)]
pub enum AxisMode {
    /// Impedance toward the reference pose with the setpoint's stiffness.
    Impedance,
    /// PI force control toward the setpoint's wrench, with damping.
    Force,
    /// Zero stiffness, damping only.
    Free,
}

/// Parameters of `hybrid-force-impedance` (recipe table `[controller]`).
#[derive(Debug, Clone, PartialEq, Deserialize)]
#[serde(deny_unknown_fields, default)]
pub struct HybridParams {
    /// Damping ratio ζ of the double diagonalisation (0.7).
    pub damping_ratio: f64,
    /// Add the inertia feed-forward `Λ ẍ_d` on impedance axes (true), so
    /// that the impedance acts on the tracking error only.
    pub acceleration_feedforward: bool,
    /// Proportional force gain k_p (dimensionless, 0.5).
    pub force_kp: f64,
    /// Integral force gain k_i, 1/s (10).
    pub force_ki: f64,
    /// Bound of the force integrator, N (30); anti-windup also stops
    /// integrating while the command is clipped.
    pub integral_limit: f64,
    /// Damping on force axes, N·s/m (40).
    pub force_damping: f64,
    /// Damping on free axes, N·s/m (40; N·m·s/rad on rotational axes uses
    /// `free_damping / 10`).
    pub free_damping: f64,
    /// Null-space posture stiffness k_n, N·m/rad (5).
    pub null_stiffness: f64,
    /// Null-space posture damping d_n, N·m·s/rad (1).
    pub null_damping: f64,
    /// Limit of each commanded force component, N (120).
    pub max_force: f64,
    /// Limit of each commanded torque component, N·m (40).
    pub max_torque: f64,
    /// Tool speed that triggers a safe stop, m/s (1.0).
    pub max_velocity: f64,
    /// Workspace box, lower corner (m) in the task frame.
    pub workspace_min: [f64; 3],
    /// Workspace box, upper corner (m).
    pub workspace_max: [f64; 3],
    /// Damping of the safe stop, N·s/m (60).
    pub stop_damping: f64,
    /// Identified Coulomb friction of each joint to compensate, N·m, one
    /// value per joint of the arm (all zeros, of any length: off). Added as
    /// `F̂_c tanh(q̇ / v_f)` from the measured joint velocity (model-based
    /// friction compensation).
    pub friction_coulomb: JointValues,
    /// Identified viscous friction of each joint to compensate, N·m·s/rad,
    /// one value per joint (all zeros: off), added as `B̂ q̇`.
    pub friction_viscous: JointValues,
    /// Smoothing velocity v_f of the Coulomb compensation, rad/s (0.01).
    pub friction_velocity: f64,
    /// Recompute D when Λ changed by more than this relative amount
    /// (Frobenius norm) since the last decomposition (0.01); D is always
    /// recomputed when K changes.
    pub lambda_tolerance: f64,
    /// Cancel friction and model errors estimated by the generalised
    /// momentum observer (false).
    pub momentum_observer: bool,
    /// Observer gain K_O, 1/s (50: a 20 ms time constant).
    pub observer_gain: f64,
    /// Largest compensation torque of the observer per joint, N·m (10).
    pub observer_limit: f64,
    /// Measured force (any component, N) that triggers the safe stop (250).
    pub max_measured_force: f64,
    /// Measured moment (any component, N·m) that triggers the safe stop (80).
    pub max_measured_torque: f64,
}

impl Default for HybridParams {
    fn default() -> Self {
        HybridParams {
            damping_ratio: 0.7,
            acceleration_feedforward: true,
            force_kp: 0.5,
            force_ki: 10.0,
            integral_limit: 30.0,
            force_damping: 40.0,
            free_damping: 40.0,
            null_stiffness: 5.0,
            null_damping: 1.0,
            max_force: 120.0,
            max_torque: 40.0,
            max_velocity: 1.0,
            workspace_min: [-2.0, -2.0, -2.0],
            workspace_max: [2.0, 2.0, 2.0],
            stop_damping: 60.0,
            lambda_tolerance: 0.01,
            friction_coulomb: JointValues::repeat(7, 0.0),
            friction_viscous: JointValues::repeat(7, 0.0),
            friction_velocity: 0.01,
            momentum_observer: false,
            observer_gain: 50.0,
            observer_limit: 10.0,
            max_measured_force: 250.0,
            max_measured_torque: 80.0,
        }
    }
}

impl HybridParams {
    fn check(&self, params: &PluginParams) -> Result<(), RecipeError> {
        let nonneg = [
            ("force_kp", self.force_kp),
            ("force_ki", self.force_ki),
            ("integral_limit", self.integral_limit),
            ("force_damping", self.force_damping),
            ("free_damping", self.free_damping),
            ("null_stiffness", self.null_stiffness),
            ("null_damping", self.null_damping),
            ("stop_damping", self.stop_damping),
            ("lambda_tolerance", self.lambda_tolerance),
        ];
        let most = SUPPORTED_JOINTS[SUPPORTED_JOINTS.len() - 1];
        if self
            .friction_coulomb
            .iter()
            .chain(&self.friction_viscous)
            .any(|v| !(v.is_finite() && *v >= 0.0))
        {
            return Err(params.error(
                "friction_coulomb",
                format!("friction_coulomb and friction_viscous: expected one finite value ≥ 0 per joint (at most {most})"),
            ));
        }
        if !(self.friction_velocity.is_finite() && self.friction_velocity > 0.0) {
            return Err(params.error(
                "friction_velocity",
                "friction_velocity: expected a value > 0",
            ));
        }
        for (k, v) in nonneg {
            if !(v.is_finite() && v >= 0.0) {
                return Err(params.error(k, format!("{k} = {v}: expected a finite value ≥ 0")));
            }
        }
        for (k, v) in [
            ("damping_ratio", self.damping_ratio),
            ("max_force", self.max_force),
            ("max_torque", self.max_torque),
            ("max_velocity", self.max_velocity),
            ("max_measured_force", self.max_measured_force),
            ("max_measured_torque", self.max_measured_torque),
            ("observer_limit", self.observer_limit),
        ] {
            if !(v.is_finite() && v > 0.0) {
                return Err(params.error(k, format!("{k} = {v}: expected a finite value > 0")));
            }
        }
        // K_O dt must stay below 1 at any sensible rate (1 kHz: K_O < 1000).
        if !(self.observer_gain.is_finite()
            && self.observer_gain > 0.0
            && self.observer_gain <= 500.0)
        {
            return Err(params.error(
                "observer_gain",
                format!(
                    "observer_gain = {}: expected 0 < K_O ≤ 500 1/s",
                    self.observer_gain
                ),
            ));
        }
        for i in 0..3 {
            let (lo, hi) = (self.workspace_min[i], self.workspace_max[i]);
            if !(lo.is_finite() && hi.is_finite() && lo < hi) {
                return Err(params.error(
                    "workspace_min",
                    "workspace_min must be below workspace_max on every axis",
                ));
            }
        }
        Ok(())
    }
}

/// Double diagonalisation (Albu-Schäffer et al. 2003): the damping matrix
/// `D = Q^T D₀ Q` with `Λ = Q^T Q`, `K = Q^T K₀ Q`, `K₀` diagonal and
/// `D₀ = diag(2 ζ √k₀ᵢ)`.
///
/// Computed with the Cholesky factor `Λ = L Lᵀ` and the symmetric eigen
/// decomposition `L⁻¹ K L⁻ᵀ = V K₀ Vᵀ`, so `Q = Vᵀ Lᵀ` and
/// `D = L V D₀ Vᵀ Lᵀ`. Every mode of `Λ ẍ + D ẋ + K x = 0` then has damping
/// ratio ζ. Returns `None` when Λ is not positive definite. For a diagonal
/// `Λ = m I`, `K = diag(kᵢ)`: `D = diag(2 ζ √(m kᵢ))`.
pub fn double_diagonalisation(
    lambda: &Matrix6<f64>,
    k: &Matrix6<f64>,
    zeta: f64,
) -> Option<Matrix6<f64>> {
    let l = lambda.cholesky()?.unpack();
    let l_inv = l.try_inverse()?;
    let a = l_inv * k * l_inv.transpose();
    let a = (a + a.transpose()) * 0.5;
    let eig = a.symmetric_eigen();
    let mut d0 = Matrix6::zeros();
    for i in 0..6 {
        d0[(i, i)] = 2.0 * zeta * eig.eigenvalues[i].max(0.0).sqrt();
    }
    let lv = l * eig.eigenvectors;
    let d = lv * d0 * lv.transpose();
    Some((d + d.transpose()) * 0.5)
}

/// The per-joint friction of the compensation as `N` values (zero beyond
/// the given ones), and whether the given ones fit an `N`-joint arm (as
/// many values as joints, or all zero).
fn joint_values<const N: usize>(v: &[f64]) -> (JointVectorN<N>, bool) {
    let fits = v.len() == N || v.iter().all(|x| *x == 0.0);
    (
        JointVectorN::from_fn(|i, _| v.get(i).copied().unwrap_or(0.0)),
        fits,
    )
}

/// The hybrid force/impedance controller for an arm of `N` joints.
#[derive(Debug, Clone)]
pub struct HybridControllerN<const N: usize> {
    params: HybridParams,
    /// `params.friction_coulomb` as `N` values.
    friction_coulomb: JointVectorN<N>,
    /// `params.friction_viscous` as `N` values.
    friction_viscous: JointVectorN<N>,
    /// The friction values fit `N` joints (checked by `configure`).
    friction_fits: bool,
    modes: [AxisMode; 6],
    integral: Vector6<f64>,
    damping: Matrix6<f64>,
    last_k: Vector6<f64>,
    last_lambda: Matrix6<f64>,
    posture: Option<JointVectorN<N>>,
    safe_stop: bool,
    observer: MomentumObserver<N>,
    /// Per axis, the measured force to preset the integrator from at the
    /// next step ([`Controller::switch_axis`]).
    preset: [Option<f64>; 6],
}

/// The hybrid force/impedance controller of the common 7-joint arm.
pub type HybridController = HybridControllerN<7>;

/// Generalised-momentum observer state (De Luca & Mattone 2003).
#[derive(Debug, Clone)]
struct MomentumObserver<const N: usize> {
    started: bool,
    p0: JointVectorN<N>,
    integral: JointVectorN<N>,
    /// r: estimate of the total disturbance torque.
    r: JointVectorN<N>,
    /// Jᵀ W_env through the same first-order lag.
    contact: JointVectorN<N>,
    /// The torque commanded in the previous period.
    tau_prev: JointVectorN<N>,
}

impl<const N: usize> Default for MomentumObserver<N> {
    fn default() -> Self {
        MomentumObserver {
            started: false,
            p0: JointVectorN::zeros(),
            integral: JointVectorN::zeros(),
            r: JointVectorN::zeros(),
            contact: JointVectorN::zeros(),
            tau_prev: JointVectorN::zeros(),
        }
    }
}

impl<const N: usize> MomentumObserver<N> {
    /// One update; returns r − LP(τ_contact), the disturbance the F/T sensor
    /// does not explain.
    fn update(&mut self, input: &ControlInputN<N>, gain: f64) -> JointVectorN<N> {
        let p = input.mass * input.qd;
        // Environment on the tool = −(measured wrench, tool on environment).
        let tau_c = -(input.jacobian.transpose() * input.wrench);
        if !self.started {
            self.started = true;
            self.p0 = p;
            self.integral = JointVectorN::zeros();
            self.r = JointVectorN::zeros();
            self.contact = tau_c;
            return JointVectorN::zeros();
        }
        self.integral += (self.tau_prev + self.r) * input.dt;
        self.r = (p - self.p0 - self.integral) * gain;
        let a = (gain * input.dt).min(1.0);
        self.contact += (tau_c - self.contact) * a;
        self.r - self.contact
    }
}

impl<const N: usize> HybridControllerN<N> {
    /// A controller with all axes held by impedance until configured.
    pub fn new(params: HybridParams) -> Self {
        let (friction_coulomb, c_fits) = joint_values::<N>(params.friction_coulomb.as_slice());
        let (friction_viscous, v_fits) = joint_values::<N>(params.friction_viscous.as_slice());
        HybridControllerN {
            friction_coulomb,
            friction_viscous,
            friction_fits: c_fits && v_fits,
            params,
            modes: [AxisMode::Impedance; 6],
            integral: Vector6::zeros(),
            damping: Matrix6::zeros(),
            last_k: Vector6::repeat(f64::NAN),
            last_lambda: Matrix6::zeros(),
            posture: None,
            safe_stop: false,
            observer: MomentumObserver::default(),
            preset: [None; 6],
        }
    }

    /// The observer's current estimate of the disturbance torque r (total,
    /// contact included), N·m; zero while it is off.
    pub fn observed_disturbance(&self) -> &JointVectorN<N> {
        &self.observer.r
    }

    /// Sets the axis modes directly.
    pub fn set_modes(&mut self, modes: [AxisMode; 6]) {
        self.modes = modes;
        self.last_k = Vector6::repeat(f64::NAN);
    }

    /// The axis modes.
    pub fn modes(&self) -> [AxisMode; 6] {
        self.modes
    }

    /// The current damping matrix D (N·s/m).
    pub fn damping(&self) -> &Matrix6<f64> {
        &self.damping
    }

    /// The force integrator state.
    pub fn integral(&self) -> &Vector6<f64> {
        &self.integral
    }

    /// The posture the null-space term holds (set from the first step's q
    /// unless given).
    pub fn set_posture(&mut self, q0: JointVectorN<N>) {
        self.posture = Some(q0);
    }

    fn update_damping(&mut self, lambda: &Matrix6<f64>, k: &Vector6<f64>) -> bool {
        let k_changed = (0..6).any(|i| self.last_k[i] != k[i]);
        let dl = (lambda - self.last_lambda).norm();
        let l_changed = dl > self.params.lambda_tolerance * lambda.norm();
        if !(k_changed || l_changed) {
            return true;
        }
        let kd = Matrix6::from_diagonal(k);
        let Some(mut d) = double_diagonalisation(lambda, &kd, self.params.damping_ratio) else {
            return false;
        };
        for (i, mode) in self.modes.iter().enumerate() {
            let scale = if i < 3 { 1.0 } else { 0.1 };
            match mode {
                AxisMode::Impedance => {}
                AxisMode::Force => d[(i, i)] += self.params.force_damping * scale,
                AxisMode::Free => d[(i, i)] += self.params.free_damping * scale,
            }
        }
        self.damping = d;
        self.last_k = *k;
        self.last_lambda = *lambda;
        true
    }

    fn stop(
        &mut self,
        input: &ControlInputN<N>,
        out: &mut ControlOutputN<N>,
        event: Option<SafetyEvent>,
    ) {
        self.safe_stop = true;
        let mut w = -input.twist * self.params.stop_damping;
        for i in 3..6 {
            w[i] *= 0.1;
        }
        if !w.iter().all(|v| v.is_finite()) {
            w = Vector6::zeros();
        }
        let tau = input.jacobian.transpose() * w;
        out.wrench = w;
        out.tau = if tau.iter().all(|v| v.is_finite()) {
            tau
        } else {
            JointVectorN::zeros()
        };
        self.observer.started = false;
        out.safe_stop = true;
        out.event = event;
    }
}

fn all_finite<I: IntoIterator<Item = f64>>(it: I) -> bool {
    it.into_iter().all(f64::is_finite)
}

fn input_finite<const N: usize>(i: &ControlInputN<N>, s: &Setpoint) -> bool {
    all_finite(i.pose.translation.vector.iter().copied())
        && all_finite(i.pose.rotation.coords.iter().copied())
        && all_finite(i.twist.iter().copied())
        && all_finite(i.wrench.iter().copied())
        && all_finite(i.lambda.iter().copied())
        && all_finite(i.jacobian.iter().copied())
        && all_finite(i.mass_inv.iter().copied())
        && all_finite(i.q.iter().copied())
        && all_finite(i.qd.iter().copied())
        && i.dt.is_finite()
        && all_finite(s.pose.translation.vector.iter().copied())
        && all_finite(s.pose.rotation.coords.iter().copied())
        && all_finite(s.twist.iter().copied())
        && all_finite(s.accel.iter().copied())
        && all_finite(s.wrench.iter().copied())
        && all_finite(s.stiffness.iter().copied())
}

impl<const N: usize> Controller<N> for HybridControllerN<N> {
    fn configure(&mut self, strategy: &Strategy) -> taskframe_core::Result<()> {
        if !self.friction_fits {
            return Err(HybridError::FrictionLength {
                coulomb: self.params.friction_coulomb.len(),
                viscous: self.params.friction_viscous.len(),
                joints: N,
            }
            .into());
        }
        let mut modes = [AxisMode::Impedance; 6];
        for axis in Axis::ALL {
            if let Some(d) = strategy.axes.get(&axis) {
                modes[axis.index()] = match d.controller {
                    ControllerKind::Position => AxisMode::Impedance,
                    ControllerKind::ForceOffset | ControllerKind::Force => AxisMode::Force,
                    ControllerKind::Free => AxisMode::Free,
                };
            }
        }
        self.set_modes(modes);
        // A new strategy mid-run (approach → task): the force integrators
        // restart, the observer keeps its estimate.
        self.integral = Vector6::zeros();
        self.safe_stop = false;
        Ok(())
    }

    fn reset(&mut self) {
        self.integral = Vector6::zeros();
        self.safe_stop = false;
        self.last_k = Vector6::repeat(f64::NAN);
        self.observer = MomentumObserver::default();
    }

    fn needs_cartesian_inertia(&self) -> bool {
        true
    }

    fn reset_force_integrator(&mut self) {
        self.integral = Vector6::zeros();
    }

    /// Sections within the period: axis `axis` becomes impedance
    /// (`position`), PI force (`force`, `force_offset`) or free; D is
    /// recomputed at the next step (force and free axes carry extra
    /// damping). Bumpless transfer into force control: at the next step the
    /// integrator is preset from the measured force `F_m` at the switch,
    /// `∫ = F_m − (F_d + k_p (F_d − F_m))` (clamped to `integral_limit`), so
    /// the loop's output `F_d + k_p (F_d − F) + ∫` starts at the force the
    /// tool exerts; leaving force control clears it.
    fn switch_axis(&mut self, axis: usize, kind: ControllerKind, measured: f64) -> bool {
        if axis >= 6 {
            return false;
        }
        self.modes[axis] = match kind {
            ControllerKind::Position => AxisMode::Impedance,
            ControllerKind::ForceOffset | ControllerKind::Force => AxisMode::Force,
            ControllerKind::Free => AxisMode::Free,
        };
        self.integral[axis] = 0.0;
        self.preset[axis] =
            (self.modes[axis] == AxisMode::Force && measured.is_finite()).then_some(measured);
        self.last_k = Vector6::repeat(f64::NAN);
        true
    }

    fn resized(&self, joints: usize) -> Option<AnyController> {
        let p = self.params.clone();
        match joints {
            6 => Some(AnyController::Joints6(Box::new(
                HybridControllerN::<6>::new(p),
            ))),
            7 => Some(AnyController::Joints7(Box::new(
                HybridControllerN::<7>::new(p),
            ))),
            8 => Some(AnyController::Joints8(Box::new(
                HybridControllerN::<8>::new(p),
            ))),
            _ => None,
        }
    }

    fn step(&mut self, input: &ControlInputN<N>, sp: &Setpoint, out: &mut ControlOutputN<N>) {
        out.event = None;
        if self.safe_stop {
            self.stop(input, out, None);
            return;
        }
        if !input_finite(input, sp) {
            self.stop(input, out, Some(SafetyEvent::NonFinite));
            return;
        }
        let p = &self.params;
        if (0..3).any(|i| input.wrench[i].abs() > p.max_measured_force)
            || (3..6).any(|i| input.wrench[i].abs() > p.max_measured_torque)
        {
            self.stop(input, out, Some(SafetyEvent::MeasuredForceLimit));
            return;
        }
        let p = self.params.clone();
        let v = input.twist.fixed_rows::<3>(0).norm();
        if v > p.max_velocity {
            self.stop(input, out, Some(SafetyEvent::VelocityLimit));
            return;
        }
        let x = input.pose.translation.vector;
        if (0..3).any(|i| x[i] < p.workspace_min[i] || x[i] > p.workspace_max[i]) {
            self.stop(input, out, Some(SafetyEvent::WorkspaceLimit));
            return;
        }

        // Pose error: translation, and the rotation vector of R_d R^T.
        let e_p = sp.pose.translation.vector - x;
        let e_r: Vector3<f64> = (sp.pose.rotation * input.pose.rotation.inverse()).scaled_axis();
        let mut k = Vector6::zeros();
        let mut e = Vector6::zeros();
        let mut e_v = Vector6::zeros();
        for i in 0..6 {
            let pos_err = if i < 3 { e_p[i] } else { e_r[i - 3] };
            match self.modes[i] {
                AxisMode::Impedance => {
                    k[i] = sp.stiffness[i].max(0.0);
                    e[i] = pos_err;
                    e_v[i] = sp.twist[i] - input.twist[i];
                }
                AxisMode::Force | AxisMode::Free => {
                    e_v[i] = -input.twist[i];
                }
            }
        }
        if !self.update_damping(&input.lambda, &k) {
            self.stop(input, out, Some(SafetyEvent::NonFinite));
            return;
        }
        let mut f = k.component_mul(&e) + self.damping * e_v;
        if p.acceleration_feedforward {
            let mut a = Vector6::zeros();
            for i in 0..6 {
                if self.modes[i] == AxisMode::Impedance {
                    a[i] = sp.accel[i];
                }
            }
            f += input.lambda * a;
        }

        // Force loop with feed-forward and conditional integration.
        let mut clipped = false;
        for i in 0..6 {
            let limit = if i < 3 { p.max_force } else { p.max_torque };
            if self.modes[i] == AxisMode::Force {
                let fd = sp.wrench[i];
                if let Some(m) = self.preset[i].take() {
                    self.integral[i] = (m - (fd + p.force_kp * (fd - m)))
                        .clamp(-p.integral_limit, p.integral_limit);
                }
                let err = fd - input.wrench[i];
                let trial = f[i] + fd + p.force_kp * err + self.integral[i];
                let saturating = trial.abs() >= limit && trial.signum() == err.signum();
                if !saturating {
                    self.integral[i] = (self.integral[i] + p.force_ki * err * input.dt)
                        .clamp(-p.integral_limit, p.integral_limit);
                }
                f[i] += fd + p.force_kp * err + self.integral[i];
            }
            if f[i].abs() > limit {
                f[i] = f[i].clamp(-limit, limit);
                clipped = true;
            }
        }

        // Joint torques with null-space posture control.
        let jt = input.jacobian.transpose();
        let q0 = *self.posture.get_or_insert(input.q);
        let tau0 = (q0 - input.q) * p.null_stiffness - input.qd * p.null_damping;
        // N^T = I - J^T Λ J M^-1 (dynamically consistent).
        let jbar_t = input.lambda * input.jacobian * input.mass_inv;
        let proj = JointMatrixN::<N>::identity() - jt * jbar_t;
        let mut tau = jt * f + proj * tau0;
        for i in 0..tau.len() {
            let qd = input.qd[i];
            tau[i] += self.friction_coulomb[i] * (qd / p.friction_velocity).tanh()
                + self.friction_viscous[i] * qd;
        }
        if p.momentum_observer {
            let d = self.observer.update(input, p.observer_gain);
            for i in 0..tau.len() {
                tau[i] -= d[i].clamp(-p.observer_limit, p.observer_limit);
            }
        }
        if !(all_finite(f.iter().copied()) && all_finite(tau.iter().copied())) {
            self.stop(input, out, Some(SafetyEvent::NonFinite));
            return;
        }
        self.observer.tau_prev = tau;
        out.wrench = f;
        out.tau = tau;
        out.safe_stop = false;
        out.event = clipped.then_some(SafetyEvent::ForceLimit);
    }
}

fn build(params: &PluginParams, _: &BuildContext) -> Result<Box<dyn Controller>, RecipeError> {
    let p: HybridParams = params.parse()?;
    p.check(params)?;
    Ok(Box::new(HybridController::new(p)))
}

taskframe_core::inventory::submit! {
    PluginEntry::<dyn Controller> {
        name: "hybrid-force-impedance",
        summary: "impedance on position axes, PI force loop on force axes, damping on free axes; D by double diagonalisation",
        params: &[
            ParamDoc { name: "damping_ratio", ty: "float", default: "0.7", doc: "damping ratio of the double diagonalisation" },
            ParamDoc { name: "acceleration_feedforward", ty: "bool", default: "true", doc: "add the inertia feed-forward Λ ẍ_d on impedance axes" },
            ParamDoc { name: "force_kp", ty: "float", default: "0.5", doc: "proportional force gain (dimensionless)" },
            ParamDoc { name: "force_ki", ty: "float", default: "10.0", doc: "integral force gain, 1/s" },
            ParamDoc { name: "integral_limit", ty: "float", default: "30.0", doc: "bound of the force integrator, N" },
            ParamDoc { name: "force_damping", ty: "float", default: "40.0", doc: "damping on force axes, N·s/m" },
            ParamDoc { name: "free_damping", ty: "float", default: "40.0", doc: "damping on free axes, N·s/m" },
            ParamDoc { name: "null_stiffness", ty: "float", default: "5.0", doc: "null-space posture stiffness, N·m/rad" },
            ParamDoc { name: "null_damping", ty: "float", default: "1.0", doc: "null-space posture damping, N·m·s/rad" },
            ParamDoc { name: "max_force", ty: "float", default: "120.0", doc: "limit of each commanded force component, N" },
            ParamDoc { name: "max_torque", ty: "float", default: "40.0", doc: "limit of each commanded torque component, N·m" },
            ParamDoc { name: "max_velocity", ty: "float", default: "1.0", doc: "tool speed that triggers a safe stop, m/s" },
            ParamDoc { name: "workspace_min", ty: "[float; 3]", default: "[-2.0, -2.0, -2.0]", doc: "workspace box lower corner, m" },
            ParamDoc { name: "workspace_max", ty: "[float; 3]", default: "[2.0, 2.0, 2.0]", doc: "workspace box upper corner, m" },
            ParamDoc { name: "stop_damping", ty: "float", default: "60.0", doc: "damping of the safe stop, N·s/m" },
            ParamDoc { name: "friction_coulomb", ty: "[float; joints]", default: "[0.0; 7]", doc: "identified joint Coulomb friction to compensate, N·m, one per joint" },
            ParamDoc { name: "friction_viscous", ty: "[float; joints]", default: "[0.0; 7]", doc: "identified joint viscous friction to compensate, N·m·s/rad, one per joint" },
            ParamDoc { name: "friction_velocity", ty: "float", default: "0.01", doc: "smoothing velocity of the Coulomb compensation, rad/s" },
            ParamDoc { name: "lambda_tolerance", ty: "float", default: "0.01", doc: "relative change of Λ that triggers a new double diagonalisation" },
            ParamDoc { name: "momentum_observer", ty: "bool", default: "false", doc: "cancel friction and model errors estimated by a generalised-momentum observer (minus the F/T sensor's contact torques)" },
            ParamDoc { name: "observer_gain", ty: "float", default: "50.0", doc: "observer gain K_O, 1/s (0 < K_O ≤ 500)" },
            ParamDoc { name: "observer_limit", ty: "float", default: "10.0", doc: "largest observer compensation per joint, N·m" },
            ParamDoc { name: "max_measured_force", ty: "float", default: "250.0", doc: "measured force component that triggers the safe stop, N" },
            ParamDoc { name: "max_measured_torque", ty: "float", default: "80.0", doc: "measured moment component that triggers the safe stop, N·m" },
        ],
        build,
    }
}
