//! Closed-form checks: a 2-link planar arm (M(q), g(q), C(q, qd) qd; Spong, Hutchinson &
//! Vidyasagar 2006, "Robot Modeling and Control", sec. 7.4.1) and a vertical slider.

use nalgebra::Vector3;
use taskframe_robot_model::RobotModel;

const L1: f64 = 0.7;
const LC1: f64 = 0.3;
const LC2: f64 = 0.25;
const M1: f64 = 2.5;
const M2: f64 = 1.5;
const I1: f64 = 0.12;
const I2: f64 = 0.07;
const G: f64 = 9.81;

/// Links along x at q = 0, joints about y, gravity -z. Joint 2 written with an rpy
/// origin that is undone by a fixed joint, and a non-unit axis, to exercise both.
fn planar() -> String {
    format!(
        r#"<robot name="planar2">
  <link name="base"/>
  <link name="l1"><inertial><origin xyz="{LC1} 0 0"/><mass value="{M1}"/>
    <inertia ixx="0.01" ixy="0" ixz="0" iyy="{I1}" iyz="0" izz="0.2"/></inertial></link>
  <link name="mid"/>
  <link name="l2"><inertial><origin xyz="{LC2} 0 0"/><mass value="{M2}"/>
    <inertia ixx="0.02" ixy="0" ixz="0" iyy="{I2}" iyz="0" izz="0.3"/></inertial></link>
  <link name="tip"/>
  <joint name="j1" type="revolute"><parent link="base"/><child link="l1"/>
    <axis xyz="0 1 0"/><limit lower="-3" upper="3" effort="10" velocity="1"/></joint>
  <joint name="f" type="fixed"><parent link="l1"/><child link="mid"/>
    <origin xyz="{L1} 0 0" rpy="0 0 1.5707963267948966"/></joint>
  <joint name="j2" type="continuous"><parent link="mid"/><child link="l2"/>
    <origin rpy="0 0 -1.5707963267948966"/><axis xyz="0 3 0"/></joint>
  <joint name="t" type="fixed"><parent link="l2"/><child link="tip"/><origin xyz="0.5 0 0"/></joint>
</robot>"#
    )
}

#[test]
fn two_link_planar_arm_closed_form() {
    let m = RobotModel::from_urdf_str(&planar(), "base", "tip").unwrap();
    assert_eq!(m.dof(), 2);
    assert!(m.joint_limits()[1].lower.is_infinite());
    let cases: [(f64, f64, f64, f64); 3] = [
        (0.3, -0.8, 1.1, -0.4),
        (-1.2, 2.0, -0.5, 2.5),
        (2.5, 0.1, 0.0, 1.0),
    ];
    for &(q1, q2, qd1, qd2) in &cases {
        let q = [q1, q2];
        let (c1, c2, s2, c12) = (q1.cos(), q2.cos(), q2.sin(), (q1 + q2).cos());
        let m11 = I1 + I2 + M1 * LC1 * LC1 + M2 * (L1 * L1 + LC2 * LC2 + 2.0 * L1 * LC2 * c2);
        let m12 = I2 + M2 * (LC2 * LC2 + L1 * LC2 * c2);
        let m22 = I2 + M2 * LC2 * LC2;
        let mm = m.mass_matrix(&q).unwrap();
        for (a, b) in [
            (mm[(0, 0)], m11),
            (mm[(0, 1)], m12),
            (mm[(1, 0)], m12),
            (mm[(1, 1)], m22),
        ] {
            assert!((a - b).abs() < 1e-12, "M: {a} vs {b}");
        }
        // Height of the centres of mass: z = -lc1 sin q1, -(l1 sin q1 + lc2 sin q12)
        // (rotation about +y turns +x towards -z); g = dV/dq.
        let g1 = -(M1 * LC1 + M2 * L1) * G * c1 - M2 * LC2 * G * c12;
        let g2 = -M2 * LC2 * G * c12;
        let g = m.gravity(&q).unwrap();
        assert!(
            (g[0] - g1).abs() < 1e-12 && (g[1] - g2).abs() < 1e-12,
            "g {g} vs {g1} {g2}"
        );
        let h = -M2 * L1 * LC2 * s2;
        let cq = m.coriolis(&q, &[qd1, qd2]).unwrap();
        let c_1 = h * (2.0 * qd1 * qd2 + qd2 * qd2);
        let c_2 = -h * qd1 * qd1;
        assert!(
            (cq[0] - c_1).abs() < 1e-12 && (cq[1] - c_2).abs() < 1e-12,
            "C qd {cq}"
        );
        // Tip position: x = l1 c1 + 0.5 c12, z = -(l1 s1 + 0.5 s12).
        let t = m.forward_kinematics(&q).unwrap().translation.vector;
        let want = Vector3::new(
            L1 * c1 + 0.5 * c12,
            0.0,
            -(L1 * q1.sin() + 0.5 * (q1 + q2).sin()),
        );
        assert!((t - want).norm() < 1e-12, "tip {t} vs {want}");
        // Full RNEA = M qdd + C qd + g.
        let qdd = [0.7, -1.3];
        let tau = m.rnea(&q, &[qd1, qd2], &qdd).unwrap();
        let want0 = m11 * qdd[0] + m12 * qdd[1] + c_1 + g1;
        let want1 = m12 * qdd[0] + m22 * qdd[1] + c_2 + g2;
        assert!((tau[0] - want0).abs() < 1e-12 && (tau[1] - want1).abs() < 1e-12);
    }
}

#[test]
fn vertical_slider_carries_its_weight() {
    let urdf = r#"<robot name="slider"><link name="b"/>
      <link name="s"><inertial><origin xyz="0.1 0 0"/><mass value="3"/>
        <inertia ixx="1" ixy="0" ixz="0" iyy="1" iyz="0" izz="1"/></inertial></link>
      <joint name="z" type="prismatic"><parent link="b"/><child link="s"/><axis xyz="0 0 1"/>
        <limit lower="-1" upper="1" effort="100" velocity="1"/></joint></robot>"#;
    let m = RobotModel::from_urdf_str(urdf, "b", "s").unwrap();
    // tau = m (qdd + g), M = m, J = [0 0 1 0 0 0]^T.
    let tau = m.rnea(&[0.4], &[2.0], &[1.5]).unwrap();
    assert!((tau[0] - 3.0 * (1.5 + G)).abs() < 1e-12);
    assert!((m.mass_matrix(&[0.4]).unwrap()[(0, 0)] - 3.0).abs() < 1e-12);
    let j = m.jacobian(&[0.4]).unwrap();
    assert_eq!(j.column(0).as_slice(), &[0.0, 0.0, 1.0, 0.0, 0.0, 0.0]);
    assert!((m.forward_kinematics(&[0.4]).unwrap().translation.z - 0.4).abs() < 1e-15);
    // A configurable gravity vector: sideways gravity needs no force along z.
    let mut m2 = m.clone();
    m2.set_gravity(Vector3::new(9.81, 0.0, 0.0));
    assert!(m2.gravity(&[0.0]).unwrap()[0].abs() < 1e-15);
}
