//! Integration tests of taskframe-robot-model.

use taskframe_robot_model::*;

#[test]
fn lwr_loads_and_stretched_pose_is_straight_up() {
    let m = lwr4plus();
    assert_eq!(m.dof(), 7);
    let t = m.forward_kinematics(&[0.0; 7]).unwrap();
    let expected = 0.3105 + 0.4 + 0.39 + 0.078;
    assert!((t.translation.vector - nalgebra::Vector3::new(0.0, 0.0, expected)).norm() < 1e-12);
}
