//! The fixed-size `Chain7` agrees with itself and with the dynamic model.

use nalgebra::{Isometry3, SMatrix, SVector, Translation3, UnitQuaternion, Vector3};
use taskframe_robot_model::{lwr4plus, Chain7, DynamicsState, LambdaDamping};

fn q_test() -> SVector<f64, 7> {
    SVector::from_column_slice(&[0.4, -0.7, 0.3, 1.4, -0.6, 0.9, 0.2])
}

#[test]
fn dynamics_in_one_pass_equals_the_single_calls() {
    let model = lwr4plus();
    let mut c: Chain7 = model.fixed().unwrap();
    let tool = Isometry3::from_parts(
        Translation3::new(0.0, 0.02, 0.13),
        UnitQuaternion::from_euler_angles(0.1, 0.2, 0.3),
    );
    c.set_tool(tool);
    let mut dm = model.clone();
    dm.set_tool(tool);
    let q = q_test();
    let qd = SVector::<f64, 7>::from_column_slice(&[0.5, -0.2, 0.9, -1.0, 0.3, 0.8, -0.4]);
    let mut st = DynamicsState::<7>::default();
    c.dynamics(&q, &qd, &mut st).unwrap();
    let pose = dm.forward_kinematics(q.as_slice()).unwrap();
    assert!((pose.to_homogeneous() - st.pose.to_homogeneous()).amax() < 1e-12);
    let j = dm.jacobian(q.as_slice()).unwrap();
    assert!((SMatrix::<f64, 6, 7>::from_fn(|r, k| j[(r, k)]) - st.jacobian).amax() < 1e-12);
    let mut g = SVector::<f64, 7>::zeros();
    c.gravity(&q, &mut g);
    assert!((g - st.gravity).amax() < 1e-12);
    let mut cq = SVector::<f64, 7>::zeros();
    c.coriolis(&q, &qd, &mut cq);
    assert!((cq - st.coriolis).amax() < 1e-12);
    let lam = dm
        .cartesian_inertia(q.as_slice(), &LambdaDamping::default())
        .unwrap();
    assert!((lam - st.lambda).amax() < 1e-9 * lam.amax());
    // M symmetric positive definite.
    assert!((st.mass_matrix - st.mass_matrix.transpose()).amax() < 1e-14);
    assert!(st.mass_matrix.cholesky().is_some());
}

#[test]
fn forward_dynamics_inverts_rnea() {
    let mut c: Chain7 = lwr4plus().fixed().unwrap();
    let q = q_test();
    let qd = SVector::<f64, 7>::from_column_slice(&[0.1, 0.2, -0.3, 0.4, -0.5, 0.6, -0.7]);
    let qdd = SVector::<f64, 7>::from_column_slice(&[1.0, -2.0, 0.5, 0.3, -1.1, 2.2, 0.9]);
    let mut tau = SVector::<f64, 7>::zeros();
    c.rnea(&q, &qd, &qdd, &mut tau);
    let mut back = SVector::<f64, 7>::zeros();
    c.forward_dynamics(&q, &qd, &tau, &mut back).unwrap();
    assert!((back - qdd).amax() < 1e-9, "{back} vs {qdd}");
}

#[test]
fn jacobian_is_the_derivative_of_forward_kinematics() {
    // Central differences of FK (position; orientation through R(q+h) R(q-h)^T).
    let mut c: Chain7 = lwr4plus().fixed().unwrap();
    let q = q_test();
    let mut j = SMatrix::<f64, 6, 7>::zeros();
    c.jacobian(&q, &mut j);
    let h = 1e-6;
    for k in 0..7 {
        let mut qp = q;
        let mut qm = q;
        qp[k] += h;
        qm[k] -= h;
        let tp = c.forward_kinematics(&qp);
        let tm = c.forward_kinematics(&qm);
        let dp = (tp.translation.vector - tm.translation.vector) / (2.0 * h);
        let dw = (tp.rotation * tm.rotation.inverse()).scaled_axis() / (2.0 * h);
        let col: Vector3<f64> = j.fixed_view::<3, 1>(0, k).into();
        let colw: Vector3<f64> = j.fixed_view::<3, 1>(3, k).into();
        assert!(
            (dp - col).norm() < 1e-8 && (dw - colw).norm() < 1e-8,
            "column {k}"
        );
    }
}

#[test]
fn kinetic_energy_rate_matches_power() {
    // d/dt (qd^T M qd / 2) = qd^T (tau - g) with tau from RNEA (energy balance,
    // checks C consistency: qd^T (Mdot - 2C) qd = 0). Differences of M along qd.
    let mut c: Chain7 = lwr4plus().fixed().unwrap();
    c.set_gravity(Vector3::zeros());
    let q = q_test();
    let qd = SVector::<f64, 7>::from_column_slice(&[0.3, -0.6, 0.2, 0.9, -0.4, 0.5, 0.7]);
    let qdd = SVector::<f64, 7>::zeros();
    let mut tau = SVector::<f64, 7>::zeros();
    c.rnea(&q, &qd, &qdd, &mut tau); // = C qd
    let h = 1e-6;
    let mut mp = SMatrix::<f64, 7, 7>::zeros();
    let mut mm = SMatrix::<f64, 7, 7>::zeros();
    c.mass_matrix(&(q + qd * h), &mut mp);
    c.mass_matrix(&(q - qd * h), &mut mm);
    let mdot = (mp - mm) / (2.0 * h);
    // With qdd = 0: dE/dt = qd^T Mdot qd / 2, and the power of C qd is qd^T C qd,
    // which must equal qd^T Mdot qd / 2.
    let lhs = (qd.transpose() * mdot * qd)[0] * 0.5;
    let rhs = qd.dot(&tau);
    assert!((lhs - rhs).abs() < 1e-7, "{lhs} vs {rhs}");
}

#[test]
fn jacobian_dot_qd_matches_finite_differences() {
    let model = lwr4plus();
    let mut c: Chain7 = model.fixed().unwrap();
    let tool = Isometry3::from_parts(
        Translation3::new(0.03, -0.01, 0.15),
        UnitQuaternion::identity(),
    );
    c.set_tool(tool);
    let mut dm = model.clone();
    dm.set_tool(tool);
    let q = q_test();
    let qd = SVector::<f64, 7>::from_column_slice(&[0.5, -0.2, 0.9, -1.0, 0.3, 0.8, -0.4]);
    let h = 1e-6;
    let mut jp = SMatrix::<f64, 6, 7>::zeros();
    let mut jm = SMatrix::<f64, 6, 7>::zeros();
    c.jacobian(&(q + qd * h), &mut jp);
    c.jacobian(&(q - qd * h), &mut jm);
    let want = (jp - jm) / (2.0 * h) * qd;
    let got = c.jacobian_dot_qd(&q, &qd);
    assert!((got - want).amax() < 1e-7, "{got} vs {want}");
    let got_dyn = dm.jacobian_dot_qd(q.as_slice(), qd.as_slice()).unwrap();
    assert!((got_dyn - got).amax() < 1e-12);
    let mut st = DynamicsState::<7>::default();
    c.dynamics(&q, &qd, &mut st).unwrap();
    assert!((st.jacobian_dot_qd - got).amax() < 1e-12);
}

/// The one-pass calls give the numbers of the separate calls bit for bit (and Λ that
/// of `cartesian_inertia` from those M and J), for the bundled models with their
/// different joint structures.
#[test]
fn one_pass_equals_the_separate_calls_bit_for_bit() {
    use taskframe_robot_model::{bundled, cartesian_inertia, RigidBodyTerms};
    let q = q_test();
    let qd = SVector::<f64, 7>::from_column_slice(&[0.5, -0.2, 0.9, -1.0, 0.3, 0.8, -0.4]);
    let qdd = SVector::<f64, 7>::from_column_slice(&[1.0, -2.0, 0.5, 0.3, -1.1, 2.2, 0.9]);
    for name in ["lwr4+", "iiwa14", "med7"] {
        let mut c: Chain7 = bundled(name).unwrap().load().fixed().unwrap();
        let (mut tau, mut m, mut j) = (SVector::zeros(), SMatrix::zeros(), SMatrix::zeros());
        c.rnea(&q, &qd, &qdd, &mut tau);
        c.mass_matrix(&q, &mut m);
        let pose = c.jacobian(&q, &mut j);
        let mut lam = nalgebra::Matrix6::zeros();
        cartesian_inertia(&m, &j, &LambdaDamping::default(), &mut lam).unwrap();
        let mut t = RigidBodyTerms::<7>::default();
        c.rnea_crba_jacobian_lambda(&q, &qd, &qdd, &mut t).unwrap();
        assert_eq!(
            (t.tau, t.mass_matrix, t.jacobian, t.lambda, t.pose),
            (tau, m, j, lam, pose),
            "{name}"
        );
        let mut bias = SVector::zeros();
        c.rnea(&q, &qd, &SVector::zeros(), &mut bias);
        let (mut b2, mut m2, mut j2) = (SVector::zeros(), SMatrix::zeros(), SMatrix::zeros());
        c.rnea_crba_jacobian(&q, &qd, None, &mut b2, &mut m2, &mut j2);
        assert_eq!((b2, m2, j2), (bias, m, j), "{name}, q̈ = 0");
    }
}
