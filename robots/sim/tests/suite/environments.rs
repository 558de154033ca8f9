//! Contact environments: wrenches against hand-computed values, and the
//! drilling/sawing progress laws, driven through `sim-point-mass`.

use nalgebra::{Isometry3, Translation3, Vector6};
use taskframe_core::robot::{
    CommandFlags, ContactEnvironment, GroundTruth, RobotBackend, RobotCommand, RobotState,
};
use taskframe_robot_sim::env::{Beam, BeamParams, Material, MaterialParams, Plane, PlaneParams};

use crate::point_mass::{press, robot};

fn at(x: f64, y: f64, z: f64) -> Isometry3<f64> {
    Isometry3::from_parts(Translation3::new(x, y, z), Default::default())
}

#[test]
fn plane_wrench_by_hand() {
    let p = Plane::new(PlaneParams::default());
    // Above the surface: nothing.
    assert_eq!(
        p.wrench(&at(0.0, 0.0, 1e-6), &Vector6::zeros()),
        Vector6::zeros()
    );
    // 1 mm deep, sinking at 1 cm/s, sliding at 0.2 m/s along y.
    let tw = Vector6::new(0.0, 0.2, -0.01, 0.0, 0.0, 0.0);
    let w = p.wrench(&at(0.0, 0.0, -1e-3), &tw);
    let fz = 2.0e4 * 1e-3 + 200.0 * 0.01;
    assert!((w[2] - fz).abs() < 1e-12);
    let ft = -0.3 * fz * 0.2 / (0.2f64.powi(2) + 1e-6).sqrt();
    assert!((w[1] - ft).abs() < 1e-12);
    assert_eq!(w[0], 0.0);
    assert!(p.in_contact(&at(0.0, 0.0, -1e-3)));
    assert!((p.potential_energy(&at(0.0, 0.0, -1e-3)) - 0.5 * 2.0e4 * 1e-6).abs() < 1e-15);
    // Leaving fast: the damper would pull; the clamp keeps F_n >= 0.
    let w = p.wrench(
        &at(0.0, 0.0, -1e-4),
        &Vector6::new(0.0, 0.0, 1.0, 0.0, 0.0, 0.0),
    );
    assert_eq!(w[2], 0.0);
}

#[test]
fn beam_resists_along_and_across_the_cut() {
    let b = Beam::new(BeamParams::default());
    let tw = Vector6::new(0.3, 0.0, 0.0, 0.0, 0.0, 0.0);
    let w = b.wrench(&at(0.0, 2e-3, -1e-3), &tw);
    let fz = 2.0e4 * 1e-3;
    assert!((w[2] - fz).abs() < 1e-12);
    assert!(
        (w[1] + 5.0e3 * 2e-3).abs() < 1e-12,
        "walls push back to the kerf"
    );
    let fx = -0.4 * fz * 0.3 / (0.09f64 + 1e-6).sqrt() - 20.0 * 0.3;
    assert!((w[0] - fx).abs() < 1e-12);
    // Out of the beam: nothing.
    assert_eq!(b.wrench(&at(0.0, 2e-3, 1e-3), &tw), Vector6::zeros());
}

#[test]
fn sawing_deepens_the_kerf_with_load_and_travel() {
    // Stroke along x at 0.2 m/s while pressing 20 N: d' = kappa F |v|.
    let mut r = robot(
        "[robot]\nstart_xyz = [0.0, 0.0, 0.0]\n[environment]\nplugin = \"beam\"\ncut_rate = 1e-4\n",
    );
    let mut s = RobotState::default();
    r.start(&mut s).unwrap();
    let mut c = press(-20.0);
    c.stiffness[0] = 3000.0;
    c.twist[0] = 0.2;
    let x0 = s.pose;
    let mut depth_at_1s = 0.0;
    for k in 0..2000 {
        c.pose = x0;
        c.pose.translation.x += 0.2 * k as f64 * 1e-3;
        r.cycle(&c, &mut s).unwrap();
        if k == 999 {
            depth_at_1s = r.environment().progress();
        }
    }
    let rate = (r.environment().progress() - depth_at_1s) / 1.0;
    let expect = 1e-4 * 20.0 * 0.2;
    assert!(
        (rate - expect).abs() < 0.02 * expect,
        "rate {rate} vs {expect}"
    );
    // The tool follows the kerf bottom down.
    assert!(s.pose.translation.z < -r.environment().progress() + 1e-6);
}

#[test]
fn material_wrench_by_hand() {
    let m = Material::new(MaterialParams {
        direction: [0.0, 0.0, -2.0],
        ..Default::default()
    })
    .unwrap();
    let w = m.wrench(&at(1e-3, 0.0, -2e-3), &Vector6::zeros());
    assert!(
        (w[2] - 2.0e4 * 2e-3).abs() < 1e-12,
        "pushes the bit back up"
    );
    assert!((w[0] + 5.0e3 * 1e-3).abs() < 1e-12, "wall centres the bit");
    assert_eq!(
        m.wrench(&at(0.0, 0.0, 1e-3), &Vector6::zeros()),
        Vector6::zeros()
    );
}

fn drill(force: f64, seconds: f64) -> (f64, f64) {
    let mut r = robot(
        "[robot]\ndamping = 0.0\nstart_xyz = [0.0, 0.0, 0.0]\n[environment]\nplugin = \"material\"\nthreshold = 15.0\nyield_damping = 2000.0\n",
    );
    let mut s = RobotState::default();
    r.start(&mut s).unwrap();
    let mut c = RobotCommand {
        flags: CommandFlags::WRENCH | CommandFlags::CARTESIAN_IMPEDANCE,
        ..Default::default()
    };
    c.pose = s.pose;
    c.stiffness = Vector6::new(0.0, 500.0, 500.0, 50.0, 50.0, 50.0);
    c.damping_ratio = Vector6::new(0.0, 0.7, 0.7, 0.7, 0.7, 0.7);
    let n = (seconds * 1000.0) as usize;
    let mut half = 0.0;
    for k in 0..n {
        // Ramp the push over 0.5 s (a step would overshoot on impact).
        c.wrench[0] = force * (k as f64 / 500.0).min(1.0);
        r.cycle(&c, &mut s).unwrap();
        if k == n / 2 {
            half = r.environment().progress();
        }
    }
    let mut t = GroundTruth::default();
    r.ground_truth(&mut t);
    assert_eq!(t.progress, r.environment().progress());
    (
        r.environment().progress(),
        (r.environment().progress() - half) / (seconds / 2.0),
    )
}

#[test]
fn material_yields_only_above_its_threshold() {
    let (depth, _) = drill(14.0, 3.0);
    assert_eq!(depth, 0.0, "advanced below the threshold");
    let (_, rate) = drill(16.0, 3.0);
    assert!((rate - 5e-4).abs() < 0.02 * 5e-4, "just above: rate {rate}");
    let (depth, rate) = drill(25.0, 3.0);
    // Steady feed (F - F_th) / c = 10 / 2000 = 5 mm/s.
    assert!(depth > 0.01, "depth {depth}");
    assert!((rate - 5e-3).abs() < 0.01 * 5e-3, "rate {rate}");
}
