//! The client-side LWR model: the Cartesian state (pose, twist, Jacobian,
//! M, Λ) computed from measured joint positions with the project's LWR 4+
//! model (`taskframe-robot-model`), with the same tool and task frame
//! conventions as `sim-lwr`.

use nalgebra::{Isometry3, Matrix3, Matrix6, SMatrix, Translation3, UnitQuaternion, Vector6};
use taskframe_core::robot::{JointMatrix, JointVector, RobotState, TaskJacobian};
use taskframe_robot_model::{
    tools, Chain7, RobotModel, LWR4PLUS_BASE, LWR4PLUS_TIP, LWR4PLUS_URDF,
};

/// The robot model of the client: chain, task frame and limits.
#[derive(Clone)]
pub struct ClientModel {
    chain: Chain7,
    r_bt: Matrix3<f64>,
    t_tb: Isometry3<f64>,
    /// Joint torque limits (URDF effort), N·m.
    pub tau_max: JointVector,
    /// Lower joint limits, rad.
    pub q_min: JointVector,
    /// Upper joint limits, rad.
    pub q_max: JointVector,
    /// Joint velocity limits, rad/s.
    pub qd_max: JointVector,
}

/// The task frame in the base frame from translation (m) and roll, pitch,
/// yaw (rad, R = Rz(yaw) Ry(pitch) Rx(roll)) — the convention of `sim-lwr`.
pub fn isometry(xyz: [f64; 3], rpy: [f64; 3]) -> Isometry3<f64> {
    Isometry3::from_parts(
        Translation3::new(xyz[0], xyz[1], xyz[2]),
        UnitQuaternion::from_euler_angles(rpy[0], rpy[1], rpy[2]),
    )
}

impl ClientModel {
    /// The bundled LWR 4+ with tool `tool` (`sponge`, `saw`, `drill` or
    /// `none`) and the task frame `task_frame` (in the base frame).
    pub fn new(tool: &str, task_frame: Isometry3<f64>) -> Result<Self, String> {
        let mut model = RobotModel::from_urdf_str(LWR4PLUS_URDF, LWR4PLUS_BASE, LWR4PLUS_TIP)
            .map_err(|e| e.to_string())?;
        if tool != "none" {
            let t = tools::tool(tool).map_err(|e| format!("{e} (or `none`)"))?;
            model
                .attach_payload(&t.payload_in_flange())
                .map_err(|e| e.to_string())?;
            model.set_tool(t.tcp);
        }
        let lim = model.joint_limits();
        let chain = model.fixed::<7>().map_err(|e| e.to_string())?;
        Ok(ClientModel {
            chain,
            r_bt: *task_frame.rotation.to_rotation_matrix().matrix(),
            t_tb: task_frame.inverse(),
            tau_max: JointVector::from_fn(|i, _| lim[i].effort),
            q_min: JointVector::from_fn(|i, _| lim[i].lower),
            q_max: JointVector::from_fn(|i, _| lim[i].upper),
            qd_max: JointVector::from_fn(|i, _| lim[i].velocity),
        })
    }

    /// Fills pose, twist, Jacobian (task axes), M and Λ of `s` from `s.q`
    /// and `s.qd`: pose = T_tb · FK(q), twist = R_tbᵀ-blocks · J(q) q̇,
    /// Λ = (J M⁻¹ Jᵀ)⁻¹ (`sim-lwr`'s `cartesian_inertia_fast`).
    pub fn fill(&mut self, s: &mut RobotState) {
        let mut jb = SMatrix::<f64, 6, 7>::zeros();
        let pose_b = self.chain.jacobian(&s.q, &mut jb);
        let r_tb = self.r_bt.transpose();
        let mut jt = TaskJacobian::zeros();
        jt.fixed_rows_mut::<3>(0)
            .copy_from(&(r_tb * jb.fixed_rows::<3>(0)));
        jt.fixed_rows_mut::<3>(3)
            .copy_from(&(r_tb * jb.fixed_rows::<3>(3)));
        s.pose = self.t_tb * pose_b;
        s.twist = jt * s.qd;
        s.jacobian = jt;
        let mut m = JointMatrix::zeros();
        self.chain.mass_matrix(&s.q, &mut m);
        s.mass_matrix = m;
        s.cartesian_inertia = taskframe_robot_sim::lwr::cartesian_inertia_fast(&m, &jt);
    }

    /// The wrench the tool exerts on the environment estimated from the
    /// external joint torques: τ_ext = Jᵀ W_env (W_env on the tool), so
    /// W = −(J Jᵀ + μ I)⁻¹ J τ_ext with μ = 1e-9 (damped least squares,
    /// exact for τ_ext in the range of Jᵀ away from singularities).
    pub fn wrench_from_external_torque(jt: &TaskJacobian, tau_ext: &JointVector) -> Vector6<f64> {
        let mut a: Matrix6<f64> = jt * jt.transpose();
        for i in 0..6 {
            a[(i, i)] += 1e-9;
        }
        let b = jt * tau_ext;
        match a.cholesky() {
            Some(c) => -c.solve(&b),
            None => Vector6::zeros(),
        }
    }
}
