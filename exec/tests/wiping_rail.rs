//! The wiping task on an 8-joint arm: the LWR 4+ on a linear rail (a
//! prismatic joint under its base, "7+1"), from a URDF written here (the
//! project's LWR 4+ URDF with a rail link and joint added), runs through
//! the 8-joint control loop (`sim-lwr` hands out its `SimLwrN<8>`, the
//! controller its 8-joint form) and does the task to the same bounds as
//! the LWR 4+ and the UR5e (`run.rs`, `wiping_ur5e.rs`: position RMSE
//! < 5 mm, force error < 1 N).

use crate::common;

use common::example;
use taskframe_core::params::RecipeSource;
use taskframe_core::pipeline;
use taskframe_core::{Axis, Recipe};
use taskframe_exec::{execute, execution_json, ExecutionStages};
use taskframe_plugins as _;
use taskframe_robot_model::{RobotModel, LWR4PLUS_TIP, LWR4PLUS_URDF};

/// The LWR 4+ URDF on a rail along x: a 6 kg carriage (`rail_base` →
/// `lwr_base_link`, prismatic, ±0.4 m).
fn rail_urdf() -> String {
    let rail = r#"
  <link name="rail_base"/>
  <joint name="rail" type="prismatic">
    <parent link="rail_base"/>
    <child link="rail_carriage"/>
    <origin xyz="0 0 0" rpy="0 0 0"/>
    <axis xyz="1 0 0"/>
    <limit lower="-0.4" upper="0.4" effort="600" velocity="1.0"/>
  </joint>
  <link name="rail_carriage">
    <inertial>
      <origin xyz="0 0 0" rpy="0 0 0"/>
      <mass value="6.0"/>
      <inertia ixx="0.05" ixy="0" ixz="0" iyy="0.05" iyz="0" izz="0.05"/>
    </inertial>
  </link>
  <joint name="rail_mount" type="fixed">
    <parent link="rail_carriage"/>
    <child link="lwr_base_link"/>
    <origin xyz="0 0 0" rpy="0 0 0"/>
  </joint>
"#;
    let at = LWR4PLUS_URDF.rfind("</robot>").unwrap();
    format!("{}{rail}{}", &LWR4PLUS_URDF[..at], &LWR4PLUS_URDF[at..])
}

#[test]
fn wiping_on_an_lwr_on_a_rail_runs_the_eight_joint_loop() {
    let dir = tempfile::tempdir().unwrap();
    let urdf = dir.path().join("lwr_rail.urdf");
    std::fs::write(&urdf, rail_urdf()).unwrap();
    // The URDF is what the test says: 8 moving joints, the first prismatic.
    let m = RobotModel::from_urdf_file(&urdf, "rail_base", LWR4PLUS_TIP).unwrap();
    assert_eq!(m.dof(), 8);

    let (path, text) = example("wiping");
    let text = text
        .replacen("duration_s = 12.0", "duration_s = 4.0", 1)
        .replacen(
            r#"{ at_s = 6.0, trial = "high" }"#,
            r#"{ at_s = 2.0, trial = "high" }"#,
            1,
        )
        .replacen(
            "plugin = \"sim-lwr\"",
            &format!(
                // The LWR's default seed behind the rail at 0 (the default
                // seed of an 8-joint arm repeats the LWR's last entry).
                "plugin = \"sim-lwr\"\nurdf = {:?}\nbase_link = \"rail_base\"\ntip_link = {LWR4PLUS_TIP:?}\nik_seed = [0.0, 0.0, -0.6, 0.0, 1.4, 0.0, -1.1, 0.0]",
                urdf.display().to_string()
            ),
            1,
        );
    // Two null-space dimensions: the default posture stiffness (5 N·m/rad,
    // on the rail 5 N/m) lets the posture drift into joint 5's limit at
    // 4.9 s (measured); 20 / 5 already holds it, 50 / 10 is used here.
    let text = text.replacen(
        "momentum_observer = true",
        "momentum_observer = true\nnull_stiffness = 50.0\nnull_damping = 10.0",
        1,
    );
    assert!(text.contains("base_link = \"rail_base\"") && text.contains("duration_s = 4.0"));
    let recipe = Recipe::parse(RecipeSource::new(path, text)).unwrap();
    let analysis = pipeline::analyze(&recipe).unwrap();
    let mut stages = ExecutionStages::build(&recipe).unwrap();
    assert_eq!(stages.robot.info().n_joints, 8);
    let e = execute(&analysis, &mut stages, &mut |_| {}).unwrap();

    assert_eq!(e.joints, 8);
    assert!(e.stable, "events: {:?}", e.events);
    assert!(!e.safe_stop, "events: {:?}", e.events);
    assert!(e.contact_at_s.is_some(), "no contact: {:?}", e.events);
    assert_eq!(e.contact_losses, 0, "events: {:?}", e.events);
    for axis in [Axis::X, Axis::Y] {
        let x = &e.axes[&axis];
        let r = x.position_rmse.unwrap();
        assert!(r < 5e-3, "{axis} RMSE {r} m");
        assert!(x.motion_range > 0.1, "{axis} range {}", x.motion_range);
    }
    let z = &e.axes[&Axis::Z];
    assert!(
        z.force_max_error.unwrap() < 1.0,
        "fz max error {:?}",
        z.force_max_error
    );
    eprintln!(
        "8 joints: x {:.2} mm, y {:.2} mm, fz max error {:.3} N",
        e.axes[&Axis::X].position_rmse.unwrap() * 1e3,
        e.axes[&Axis::Y].position_rmse.unwrap() * 1e3,
        z.force_max_error.unwrap()
    );
    assert_eq!(execution_json(&e)["joints"], 8);
}
