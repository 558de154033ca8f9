//! The physics apart from the controller's model, joint torque control,
//! imperfect surfaces and the stiff-contact check (issue 17).

use nalgebra::{Isometry3, Vector6};
use taskframe_core::plugin::BuildContext;
use taskframe_core::robot::{
    CommandFlags, ContactEnvironment, JointVector, RobotBackend, RobotCommand, RobotState,
};
use taskframe_robot_sim::env::{Material, MaterialParams, Plane, PlaneParams};
use taskframe_robot_sim::lwr::SimLwr;

use crate::lwr::lwr;
use crate::point_mass::params;

fn env_params(text: &str) -> taskframe_core::params::PluginParams {
    taskframe_core::params::PluginParams {
        table_path: vec!["environment".into()],
        source: Some(taskframe_core::params::RecipeSource::new("r.toml", text)),
        table: toml::Table::new(),
    }
}

const FREE: &str = "gravity = false\nviscous_friction = [0.0, 0.0, 0.0, 0.0, 0.0, 0.0, 0.0]\ncoulomb_friction = [0.0, 0.0, 0.0, 0.0, 0.0, 0.0, 0.0]\n";

/// q̇ after one 1 ms step from rest under a constant joint torque, and the
/// state's (reported) M at the start.
fn one_step(extra: &str) -> (JointVector, RobotState) {
    let mut r = lwr(&format!(
        "[robot]\n{FREE}{extra}\n[environment]\nplugin = \"free\"\n"
    ));
    let mut s = RobotState::default();
    r.start(&mut s).unwrap();
    let s0 = s;
    let cmd = RobotCommand {
        flags: CommandFlags::JOINT_TORQUE,
        tau: JointVector::from([2.0, -1.5, 1.0, 1.0, 0.5, 0.3, 0.2]),
        ..RobotCommand::default()
    };
    r.cycle(&cmd, &mut s).unwrap();
    (s.qd, s0)
}

#[test]
fn heavier_links_move_slower_than_the_nominal_model_the_state_reports() {
    let (qd_nom, s_nom) = one_step("");
    let (qd_heavy, s_heavy) = one_step("link_mass_scale = 1.1");
    // The state reports the nominal model in both cases, bit for bit.
    assert_eq!(s_nom.mass_matrix, s_heavy.mass_matrix);
    assert_eq!(s_nom.cartesian_inertia, s_heavy.cartesian_inertia);
    // The nominal model predicts the nominal arm: q̇ = h M⁻¹ τ (one step
    // from rest, no friction, no gravity, no velocity terms yet).
    let tau = JointVector::from([2.0, -1.5, 1.0, 1.0, 0.5, 0.3, 0.2]);
    let pred = s_nom.mass_matrix.cholesky().unwrap().solve(&tau) * 1e-3;
    assert!(
        (qd_nom - pred).norm() < 1e-9 * pred.norm(),
        "{qd_nom} vs {pred}"
    );
    // The heavier arm accelerates less: its kinetic response to the same
    // torque, τᵀ q̇, is below the nominal one (10 % on the links, the tool
    // unchanged).
    let (e_nom, e_heavy) = (tau.dot(&qd_nom), tau.dot(&qd_heavy));
    assert!(
        e_heavy < 0.99 * e_nom && e_heavy > 0.85 * e_nom,
        "{e_heavy} vs {e_nom}"
    );
    // A centre-of-mass offset changes the physics too.
    let (qd_com, _) = one_step("link_com_offset = [0.0, 0.01, 0.0]");
    assert!((qd_com - qd_nom).norm() > 1e-3 * qd_nom.norm());
}

#[test]
fn joint_torque_control_divides_the_friction() {
    // Joint 1 alone, from 0.1 rad/s, coasting against its friction: the
    // velocity lost in one 1 ms step is h (M⁻¹ f)₁ to first order (a small
    // change on the large inertia about joint 1), 1/(1 + K_T) of it with
    // the robot's torque loop.
    let lose = |extra: &str| {
        // Friction on joint 1 only (the implicit Coulomb slope of a still
        // joint would otherwise couple the others in).
        let mut r = lwr(&format!(
            "[robot]\ngravity = false\n{extra}\n[environment]\nplugin = \"free\"\n"
        ).replace("[robot]\n", "[robot]\nviscous_friction = [0.5, 0.0, 0.0, 0.0, 0.0, 0.0, 0.0]\ncoulomb_friction = [0.5, 0.0, 0.0, 0.0, 0.0, 0.0, 0.0]\n"));
        let mut s = RobotState::default();
        r.start(&mut s).unwrap();
        let mut qd = JointVector::zeros();
        qd[0] = 0.1;
        r.set_joint_state(r.start_q(), qd);
        r.cycle(&RobotCommand::default(), &mut s).unwrap();
        0.1 - s.qd[0]
    };
    // (Without friction the velocity terms change q̇₁ by < 1e-7: ignored.)
    let off = lose("joint_torque_control = false");
    let on = lose("");
    let k3 = lose("torque_feedback_gain = 9.0");
    assert!((on / off - 0.25).abs() < 0.01, "{on} / {off}");
    assert!((k3 / off - 0.1).abs() < 0.01, "{k3} / {off}");
}

fn plane(text: &str) -> Plane {
    let p: PlaneParams = env_params(&format!("[environment]\n{text}"))
        .parse()
        .unwrap_or_else(|e| panic!("{e}"));
    Plane::new(p)
}

#[test]
fn a_tilted_wavy_plane_pushes_along_its_normal() {
    let t = 3f64.to_radians();
    let p = plane("tilt_deg = 3.0\n");
    // 1 mm below the surface at y = 0.1 (surface height 0.1 tan θ).
    let zs = 0.1 * t.tan();
    let pose = Isometry3::translation(0.0, 0.1, zs - 1e-3);
    let w = p.wrench(&pose, &Vector6::zeros());
    let delta = 1e-3 * t.cos();
    let f = 2.0e4 * delta;
    assert!((w[0]).abs() < 1e-12);
    assert!((w[1] + f * t.sin()).abs() < 1e-9, "{w}");
    assert!((w[2] - f * t.cos()).abs() < 1e-9, "{w}");
    assert!(p.in_contact(&pose) && !p.in_contact(&Isometry3::translation(0.0, 0.1, zs + 1e-6)));
    // Waviness: the crest at x = λ/4 is A above the mean height.
    let p = plane("waviness_amplitude = 0.001\nwaviness_wavelength = 0.2\n");
    assert!((p.surface(0.05, 0.0).0 - 1e-3).abs() < 1e-15);
    assert!((p.surface(0.15, 0.3).0 + 1e-3).abs() < 1e-15);
    let n = p.surface(0.0, 0.0).1; // steepest point: slope 2πA/λ
    assert!((n.x / n.z + 2.0 * std::f64::consts::PI * 1e-3 / 0.2).abs() < 1e-12);
    // Sliding on it: friction opposes the tangential velocity.
    let pose = Isometry3::translation(0.05, 0.0, 1e-3 - 1e-3);
    let w = p.wrench(&pose, &Vector6::new(0.1, 0.0, 0.0, 0.0, 0.0, 0.0));
    assert!(w[0] < 0.0 && w[2] > 0.0);
    // The flat plane is unchanged.
    let flat = plane("");
    let w = flat.wrench(&Isometry3::translation(0.0, 0.0, -1e-3), &Vector6::zeros());
    assert_eq!(w[2], 20.0);
}

#[test]
fn bad_imperfections_are_refused_with_the_key() {
    for (text, key) in [
        ("tilt_deg = 60.0", "tilt_deg"),
        ("waviness_amplitude = -0.001", "waviness_amplitude"),
        ("waviness_wavelength = 0.0", "waviness_wavelength"),
        (
            "waviness_amplitude = 0.05\nwaviness_wavelength = 0.1",
            "waviness_amplitude",
        ),
    ] {
        let e = SimLwr::from_params(
            &params(&format!(
                "[robot]\n[environment]\nplugin = \"plane\"\n{text}\n"
            )),
            &BuildContext::default(),
        )
        .err()
        .unwrap_or_else(|| panic!("{text} accepted"))
        .to_string();
        assert!(e.contains(key), "{text}: {e}");
    }
}

#[test]
fn harder_layers_raise_the_threshold() {
    let p: MaterialParams =
        env_params("[environment]\nthreshold_variation = 0.5\nvariation_wavelength = 0.01\n")
            .parse()
            .unwrap();
    let m = Material::new(p).unwrap();
    assert!((m.threshold_at(0.0025) - 22.5).abs() < 1e-9);
    assert!((m.threshold_at(0.0075) - 7.5).abs() < 1e-9);
}

#[test]
fn a_stiff_contact_is_substepped_and_an_unintegrable_one_refused() {
    let r = lwr("[robot]\n[environment]\nplugin = \"plane\"\n");
    assert_eq!(r.substeps(), 1);
    let m = r.min_effective_mass();
    assert!(m > 0.1 && m < 20.0, "{m}");
    let r = lwr("[robot]\n[environment]\nplugin = \"plane\"\nstiffness = 1e8\n");
    let expect = (1e-3 * (1e8 / (0.5 * m)).sqrt() / 0.5).ceil() as u32;
    assert_eq!(r.substeps(), expect);
    assert!(expect > 10);
    let e = SimLwr::from_params(
        &params("[robot]\n[environment]\nplugin = \"plane\"\nstiffness = 1e12\n"),
        &BuildContext::default(),
    )
    .err()
    .unwrap()
    .to_string();
    assert!(
        e.contains("cannot be integrated") && e.contains("substeps"),
        "{e}"
    );
    // The point mass too.
    let e = taskframe_robot_sim::point_mass::PointMass::from_params(
        &params("[robot]\nplugin = \"sim-point-mass\"\n[environment]\nplugin = \"plane\"\nstiffness = 1e12\n"),
        &BuildContext::default(),
    )
    .err()
    .unwrap()
    .to_string();
    assert!(e.contains("cannot be integrated"), "{e}");
}

#[test]
fn tiny_periods_and_huge_durations_are_refused() {
    for (text, key) in [
        ("period_s = 1e-9", "period_s"),
        ("duration_s = 1e9", "duration_s"),
        ("link_mass_scale = 5.0", "link_mass_scale"),
        ("link_com_offset = [0.0, 0.2, 0.0]", "link_com_offset"),
        ("torque_feedback_gain = -1.0", "torque_feedback_gain"),
    ] {
        let e = SimLwr::from_params(
            &params(&format!(
                "[robot]\n{text}\n[environment]\nplugin = \"free\"\n"
            )),
            &BuildContext::default(),
        )
        .err()
        .unwrap_or_else(|| panic!("{text} accepted"))
        .to_string();
        assert!(e.contains(key), "{text}: {e}");
    }
}
