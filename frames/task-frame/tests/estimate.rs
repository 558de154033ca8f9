//! `estimate` against the simulator's ground truth, `given`, the relative
//! orientation around 180°, and the stage's errors and warnings.

use nalgebra::{UnitQuaternion, Vector3};
use taskframe_core::plugin::{DataSource, TaskFrame};
use taskframe_core::trial::{Stream, Trial};
use taskframe_core::warning::kinds;
use taskframe_data_simulated::realism::RealismParams;
use taskframe_data_simulated::{SimParams, Simulated, Task};
use taskframe_task_frame::{
    estimate_frame, mean_orientation, relative_orientation, Estimate, EstimateParams, Given,
};

fn realistic(tilts: Vec<f64>, azimuths: Vec<f64>) -> (SimParams, RealismParams) {
    let r = RealismParams {
        tilt_deg: tilts.clone(),
        tilt_azimuth_deg: azimuths,
        yaw_deg: vec![0.0, 40.0, -70.0, 130.0, 200.0],
        place_m: vec![[0.4, -0.2, 0.8], [-0.3, 0.5, 1.1], [0.0, 0.0, 0.0]],
        tool_tilt_deg: 12.0,
        tool_wobble_deg: 3.0,
        sensor_frame: true,
        bias_n: [3.2, -4.1, 6.5],
        tool_weight_kg: 0.6,
        rest_s: 1.0,
        approach_s: 1.0,
        retreat_s: 1.0,
        ..RealismParams::default()
    };
    let p = SimParams {
        task: Task::Wiping,
        trials: tilts.len(),
        repetitions: 4,
        emg: false,
        realism: Some(r.clone()),
        ..SimParams::default()
    };
    (p, r)
}

fn load(p: &SimParams) -> Vec<Trial> {
    Simulated { params: p.clone() }.load().unwrap()
}

#[test]
fn normal_within_one_degree_for_tilts_up_to_60_in_any_direction() {
    let tilts = vec![0.0, 15.0, 30.0, 45.0, 60.0];
    let mut worst: f64 = 0.0;
    for azimuths in [
        vec![0.0, 72.0, 144.0, 216.0, 288.0],
        vec![200.0, 315.0, 45.0, 100.0, 250.0],
    ] {
        let (p, r) = realistic(tilts.clone(), azimuths.clone());
        let trials = load(&p);
        for (i, t) in trials.iter().enumerate() {
            let e = estimate_frame(t, &EstimateParams::default()).unwrap();
            let truth = r.truth(i, trials.len());
            // The task z axis in the recording frame: R_TWᵀ ẑ.
            let z_est = e.transform.rotation().inverse() * Vector3::z();
            let z_true = truth.rotation().inverse() * Vector3::z();
            let ang = z_est.angle(&z_true).to_degrees();
            worst = worst.max(ang);
            assert!(
                ang < 1.0,
                "tilt {}°, azimuth {}°: normal off by {ang:.3}°",
                tilts[i],
                azimuths[i]
            );
            // x: the principal direction, on the side where contact began.
            let x_est = e.transform.rotation().inverse() * Vector3::x();
            let x_true = truth.rotation().inverse() * Vector3::x();
            let ax = x_est.angle(&x_true).to_degrees();
            assert!(ax < 5.0, "tilt {}°: x off by {ax:.2}°", tilts[i]);
            let c = e.confidence;
            assert!(
                c.contact_fraction > 0.5 && c.contact_fraction < 0.95,
                "{c:?}"
            );
            assert!(c.normal_angle_deg < 3.0, "{c:?}");
            let tool = c.tool_axis_angle_deg.unwrap();
            assert!((tool - 12.0).abs() < 2.0, "tool axis {tool}° (tilt 12°)");
        }
    }
    eprintln!("largest normal error over 10 surfaces: {worst:.3}°");
}

/// A synthetic trial: an ellipse in the plane z = 0 pressed with `force`
/// (constant) for 4 s at 100 Hz, the tool orientation `orient(t)`.
fn synthetic(force: Vector3<f64>, orient: impl Fn(f64) -> Vector3<f64>, moving: bool) -> Trial {
    let mut motion = Stream::with_names(&["x", "y", "z", "rx", "ry", "rz"]);
    let mut f = Stream::with_names(&["fx", "fy", "fz"]);
    for k in 0..400 {
        let t = k as f64 * 0.01;
        let ph = std::f64::consts::TAU * t;
        let a = if moving { 1.0 } else { 0.0 };
        let r = orient(t);
        motion.push(
            t,
            &[0.1 * a * ph.cos(), 0.05 * a * ph.sin(), 0.0, r.x, r.y, r.z],
        );
        f.push(t, &[force.x, force.y, force.z]);
    }
    Trial {
        name: "s".into(),
        title: None,
        source: "mem".into(),
        motion,
        force: f,
        emg: None,
        bounds: None,
    }
}

#[test]
fn orientation_around_180_degrees_has_a_smooth_mean_and_no_jumps() {
    // A tool pointing down (180° about x) rocking ±0.3 rad about x, plus a
    // small turn about z: the recorded rotation vector jumps between about
    // +π and −π whenever the angle crosses 180°.
    let orient = |t: f64| {
        let q = UnitQuaternion::from_scaled_axis(Vector3::z() * 0.05 * (2.0 * t).cos())
            * UnitQuaternion::from_scaled_axis(
                Vector3::x() * (std::f64::consts::PI + 0.3 * (3.0 * t).sin()),
            );
        q.scaled_axis()
    };
    let mut t = synthetic(Vector3::new(0.0, 0.0, -10.0), orient, true);
    let rx = t.motion.column("rx").unwrap().to_vec();
    let raw_jump = rx
        .windows(2)
        .map(|w| (w[1] - w[0]).abs())
        .fold(0.0, f64::max);
    assert!(raw_jump > 3.0, "the recording jumps: {raw_jump}");
    let r_ref = relative_orientation(&mut t.motion).unwrap();
    // The reference is the pointing-down orientation (mean of a symmetric
    // wobble).
    let down = UnitQuaternion::from_scaled_axis(Vector3::x() * std::f64::consts::PI);
    assert!(r_ref.angle_to(&down) < 0.05, "{}", r_ref.angle_to(&down));
    for n in ["rx", "ry", "rz"] {
        let c = t.motion.column(n).unwrap();
        let jump = c
            .windows(2)
            .map(|w| (w[1] - w[0]).abs())
            .fold(0.0, f64::max);
        assert!(jump < 0.02, "{n} jumps by {jump}");
    }
    // rx is the rocking itself: 0.3 sin(3t) about the task x axis.
    let rx = t.motion.column("rx").unwrap();
    for (k, v) in rx.iter().enumerate() {
        let want = 0.3 * (3.0 * k as f64 * 0.01).sin();
        assert!((v - want).abs() < 0.02, "{k}: {v} vs {want}");
    }
    // The mean of q and −q samples is the same rotation (sign alignment).
    let q = [down, UnitQuaternion::new_unchecked(-*down.quaternion())];
    assert!(mean_orientation(&q).unwrap().angle_to(&down) < 1e-12);
}

#[test]
fn no_motion_in_contact_is_a_no_plane_error() {
    let t = synthetic(Vector3::new(0.0, 0.0, -10.0), |_| Vector3::zeros(), false);
    let e = estimate_frame(&t, &EstimateParams::default())
        .unwrap_err()
        .to_string();
    assert!(
        e.contains("trial `s`: no plane: the tool does not move in contact"),
        "{e}"
    );
}

#[test]
fn a_force_off_the_plane_normal_is_a_low_confidence_warning() {
    // Pressing 10° off the plane's normal.
    let a = 10f64.to_radians();
    let mut trials = vec![synthetic(
        Vector3::new(0.0, 20.0 * a.sin(), -20.0 * a.cos()),
        |_| Vector3::zeros(),
        true,
    )];
    let out = Estimate::default().apply(&mut trials).unwrap();
    let c = out.frames[0].confidence.unwrap();
    assert!((c.normal_angle_deg - 10.0).abs() < 1e-6, "{c:?}");
    assert_eq!(out.warnings.len(), 1, "{:?}", out.warnings);
    assert_eq!(out.warnings[0].kind, kinds::LOW_CONFIDENCE);
    assert_eq!(out.warnings[0].trial.as_deref(), Some("s"));
    assert!(
        out.warnings[0].message.contains("differ by 10.00°"),
        "{}",
        out.warnings[0].message
    );
    // z is the plane's normal, not the force's.
    let z = out.frames[0].transform.rotation().inverse() * Vector3::z();
    assert!(z.angle(&Vector3::z()) < 1e-9);
    // Positions in the task frame: the ellipse about the origin, x along
    // its major axis toward the first contact (+x at t = 0).
    let x = trials[0].motion.column("x").unwrap();
    assert!((x[0] - 0.1).abs() < 2e-3, "{}", x[0]);
}

#[test]
fn given_moves_nothing() {
    let mut trials = vec![synthetic(
        Vector3::new(0.0, 0.0, -10.0),
        |_| Vector3::zeros(),
        true,
    )];
    let before = trials.clone();
    let out = Given::default().apply(&mut trials).unwrap();
    assert_eq!(trials, before);
    assert_eq!(out.frames[0].plugin, "given");
    assert!(out.frames[0].reference_orientation.is_none());
    assert!(out.warnings.is_empty());
}

#[test]
fn rotation_vector_conversions_match_nalgebra() {
    use taskframe_task_frame::{quat_from_rotvec, rotvec_from_quat};
    for r in [
        Vector3::new(0.1, -0.2, 0.3),
        Vector3::new(1e-10, 0.0, -2e-10),
        Vector3::new(0.0, 3.1, 0.0),
        Vector3::new(-2.0, 1.0, 1.5),
        Vector3::zeros(),
    ] {
        let q = quat_from_rotvec(r);
        let want = UnitQuaternion::from_scaled_axis(r);
        assert!(q.angle_to(&want) < 1e-14, "{r}");
        assert!((q.quaternion().norm() - 1.0).abs() < 1e-15);
        assert!(
            (rotvec_from_quat(&q) - want.scaled_axis()).norm() < 1e-13,
            "{r}"
        );
    }
}
