//! Inverse kinematics, Cartesian inertia and the tool table.

use nalgebra::{Isometry3, Matrix6, SymmetricEigen, Translation3, UnitQuaternion, Vector3};
use taskframe_robot_model::{lwr4plus, tools, IkOptions, LambdaDamping, ModelError};

#[test]
fn dls_ik_reaches_poses_of_known_configurations() {
    let m = lwr4plus();
    let targets = [
        [0.3, 0.5, -0.2, -1.2, 0.4, 0.8, 0.1],
        [-1.0, -0.4, 0.9, 1.5, -0.7, -0.6, 1.2],
    ];
    for qt in targets {
        let target = m.forward_kinematics(&qt).unwrap();
        let q0: Vec<f64> = qt.iter().map(|x| x + 0.25).collect();
        let sol = m
            .inverse_kinematics(&target, &q0, &IkOptions::default())
            .unwrap();
        let got = m.forward_kinematics(sol.q.as_slice()).unwrap();
        assert!((got.translation.vector - target.translation.vector).norm() < 1e-6);
        assert!((got.rotation * target.rotation.inverse()).angle() < 1e-6);
        for (i, l) in m.joint_limits().iter().enumerate() {
            assert!(sol.q[i] >= l.lower && sol.q[i] <= l.upper);
        }
    }
}

#[test]
fn ik_out_of_reach_is_an_error() {
    let m = lwr4plus();
    let far = Isometry3::from_parts(Translation3::new(2.0, 0.0, 0.5), UnitQuaternion::identity());
    let opts = IkOptions {
        max_iterations: 100,
        ..IkOptions::default()
    };
    let e = m.inverse_kinematics(&far, &[0.1; 7], &opts).unwrap_err();
    match e {
        ModelError::IkDidNotConverge { position_error, .. } => assert!(position_error > 0.5),
        other => panic!("{other}"),
    }
}

#[test]
fn lambda_is_the_exact_inverse_away_from_singularities() {
    let m = lwr4plus();
    let q = [0.4, -0.7, 0.3, 1.4, -0.6, 0.9, 0.2];
    let lam = m.cartesian_inertia(&q, &LambdaDamping::default()).unwrap();
    let mm = m.mass_matrix(&q).unwrap();
    let j = m.jacobian(&q).unwrap();
    let a = &j * mm.try_inverse().unwrap() * j.transpose();
    let a6 = Matrix6::from_fn(|r, c| a[(r, c)]);
    let prod = lam * a6;
    assert!((prod - Matrix6::identity()).amax() < 1e-8, "{prod}");
}

#[test]
fn lambda_stays_bounded_at_the_stretched_singularity() {
    let m = lwr4plus();
    let d = LambdaDamping::default();
    let lam = m.cartesian_inertia(&[0.0; 7], &d).unwrap();
    assert!(lam.iter().all(|x| x.is_finite()));
    let eig = SymmetricEigen::new(lam).eigenvalues;
    // Eigenvalues of the damped inverse are s / (s^2 + l^2) <= 1 / threshold when
    // max_damping == threshold.
    assert!(
        eig.iter()
            .all(|&e| e >= -1e-9 && e <= 1.0 / d.threshold + 1e-6),
        "{eig}"
    );
    // The damping was needed: J M^-1 J^T has an eigenvalue below the threshold there
    // (the stretched arm cannot move its tip along z).
    let j = m.jacobian(&[0.0; 7]).unwrap();
    let a = &j * m.mass_matrix(&[0.0; 7]).unwrap().try_inverse().unwrap() * j.transpose();
    let a6 = Matrix6::from_fn(|r, c| a[(r, c)]);
    let min = SymmetricEigen::new(a6).eigenvalues.min();
    assert!(min < 1e-9, "smallest eigenvalue {min}");
}

#[test]
fn tools_table_and_payload_gravity() {
    let names: Vec<&str> = tools::all().iter().map(|t| t.name).collect();
    assert_eq!(names, ["sponge", "saw", "drill"]);
    for t in tools::all() {
        assert!(t.mass > 0.0 && t.mount_mass > 0.0);
        let p = t.payload_in_flange();
        assert!((p.mass - t.mass - t.mount_mass).abs() < 1e-15);
        assert!(
            p.inertia.cholesky().is_some(),
            "{} inertia positive definite",
            t.name
        );
        assert!(t.tcp.translation.z > t.sensor.translation.z);
    }
    // Adding the drill changes g(q) by J_c^T (m 9.81 z) with J_c the Jacobian at its
    // centre of mass (a rigid payload's weight as a point force).
    let drill = tools::tool("drill").unwrap();
    let p = drill.payload_in_flange();
    let q = [0.2, 0.8, -0.3, -1.1, 0.5, 0.7, 0.0];
    let mut m = lwr4plus();
    let g0 = m.gravity(&q).unwrap();
    m.attach_payload(&p).unwrap();
    let g1 = m.gravity(&q).unwrap();
    let mut at_com = lwr4plus();
    at_com.set_tool(Isometry3::from_parts(
        Translation3::from(p.com),
        UnitQuaternion::identity(),
    ));
    let j = at_com.jacobian(&q).unwrap();
    let w = Vector3::new(0.0, 0.0, p.mass * 9.81);
    let want = j.fixed_view::<3, 7>(0, 0).transpose() * w;
    for i in 0..7 {
        assert!((g1[i] - g0[i] - want[i]).abs() < 1e-10, "joint {i}");
    }
}
