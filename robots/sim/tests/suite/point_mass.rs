//! `sim-point-mass`: analytic responses, contact forces, events, bad input.

use nalgebra::Vector6;
use taskframe_core::params::{PluginParams, RecipeSource};
use taskframe_core::plugin::BuildContext;
use taskframe_core::robot::{
    CommandFlags, GroundTruth, RobotBackend, RobotCommand, RobotError, RobotEventKind, RobotState,
};
use taskframe_robot_sim::point_mass::PointMass;

pub fn params(text: &str) -> PluginParams {
    PluginParams {
        table_path: vec!["robot".into()],
        source: Some(RecipeSource::new("r.toml", text)),
        table: toml::Table::new(),
    }
}

pub fn robot(text: &str) -> PointMass {
    PointMass::from_params(&params(text), &BuildContext::default()).unwrap()
}

#[test]
fn constant_force_step_response_is_exact() {
    // m x'' = F - d x', x(0) = x'(0) = 0: x(t) = F/d (t - m/d (1 - exp(-d t / m))).
    let mut r = robot(
        "[robot]\nplugin = \"sim-point-mass\"\nmass = 2.0\ndamping = 5.0\nstart_xyz = [0.0, 0.0, 1.0]\nsubsteps = 3\n[environment]\nplugin = \"free\"\n",
    );
    let mut s = RobotState::default();
    r.start(&mut s).unwrap();
    let mut c = RobotCommand {
        flags: CommandFlags::WRENCH,
        ..Default::default()
    };
    c.wrench[0] = 3.0;
    c.wrench[4] = 0.0;
    let (m, d, f) = (2.0_f64, 5.0_f64, 3.0_f64);
    for k in 1..=2000 {
        r.cycle(&c, &mut s).unwrap();
        let t = k as f64 * 1e-3;
        let x = f / d * (t - m / d * (1.0 - (-d * t / m).exp()));
        let v = f / d * (1.0 - (-d * t / m).exp());
        assert!((s.time - t).abs() < 1e-12);
        assert!(
            (s.pose.translation.x - x).abs() < 1e-12,
            "t={t}: {} vs {x}",
            s.pose.translation.x
        );
        assert!((s.twist[0] - v).abs() < 1e-12);
    }
    assert!((s.pose.translation.z - 1.0).abs() < 1e-15);
}

#[test]
fn undamped_rotation_follows_constant_torque() {
    // I w' = M: angle = M t^2 / (2 I) about a fixed axis.
    let mut r = robot(
        "[robot]\ninertia = 0.05\nstart_xyz = [0.0, 0.0, 1.0]\n[environment]\nplugin = \"free\"\n",
    );
    let mut s = RobotState::default();
    r.start(&mut s).unwrap();
    let mut c = RobotCommand {
        flags: CommandFlags::WRENCH,
        ..Default::default()
    };
    c.wrench[5] = 0.01;
    for _ in 0..1000 {
        r.cycle(&c, &mut s).unwrap();
    }
    let angle = s.pose.rotation.angle();
    let expect = 0.01 * 1.0 / (2.0 * 0.05);
    assert!((angle - expect).abs() < 1e-12, "{angle} vs {expect}");
    assert!((s.twist[5] - 0.01 / 0.05).abs() < 1e-12);
}

#[test]
fn three_dof_holds_orientation() {
    let mut r = robot("[robot]\ndof = 3\n[environment]\nplugin = \"free\"\n");
    let mut s = RobotState::default();
    r.start(&mut s).unwrap();
    let mut c = RobotCommand {
        flags: CommandFlags::WRENCH,
        ..Default::default()
    };
    c.wrench = Vector6::new(1.0, 0.0, 0.0, 1.0, 1.0, 1.0);
    for _ in 0..100 {
        r.cycle(&c, &mut s).unwrap();
    }
    assert_eq!(s.pose.rotation.angle(), 0.0);
    assert!(s.twist[0] > 0.0);
}

/// Impedance on x, y and orientation, force command on z.
pub fn press(fz: f64) -> RobotCommand {
    let mut c = RobotCommand {
        flags: CommandFlags::WRENCH | CommandFlags::CARTESIAN_IMPEDANCE,
        ..Default::default()
    };
    c.wrench[2] = fz;
    c.stiffness = Vector6::new(500.0, 500.0, 0.0, 50.0, 50.0, 50.0);
    c.damping_ratio = Vector6::new(0.7, 0.7, 0.0, 0.7, 0.7, 0.7);
    c
}

#[test]
fn pressing_on_the_plane_gives_the_commanded_force() {
    let mut r = robot(
        "[robot]\nmass = 2.0\ndamping = 20.0\nstart_xyz = [0.0, 0.0, 0.01]\n[environment]\nplugin = \"plane\"\n",
    );
    let mut s = RobotState::default();
    r.start(&mut s).unwrap();
    let mut c = press(-20.0);
    c.pose = s.pose;
    let mut made = false;
    for _ in 0..3000 {
        r.cycle(&c, &mut s).unwrap();
        while let Some(e) = r.poll_event() {
            made |= e.kind == RobotEventKind::ContactMade;
        }
    }
    assert!(made, "no contact event");
    // The measured wrench is the tool's on the environment: equal to the command.
    assert!((s.wrench[2] + 20.0).abs() < 0.2, "fz = {}", s.wrench[2]);
    assert!(
        (s.wrench[2] + 20.0).abs() < 1e-6,
        "static: fz = {}",
        s.wrench[2]
    );
    // Penetration k delta = 20 N.
    assert!((s.pose.translation.z + 20.0 / 2.0e4).abs() < 1e-9);
}

#[test]
fn noisy_sensor_is_seeded_and_unbiased() {
    let text = "[robot]\ndamping = 20.0\nstart_xyz = [0.0, 0.0, 0.0]\nforce_noise = 0.5\nseed = 3\n[environment]\nplugin = \"plane\"\n";
    let run = || {
        let mut r = robot(text);
        let mut s = RobotState::default();
        r.start(&mut s).unwrap();
        let mut c = press(-20.0);
        c.pose = s.pose;
        let mut samples = Vec::new();
        for k in 0..4000 {
            r.cycle(&c, &mut s).unwrap();
            if k >= 2000 {
                samples.push(s.wrench[2]);
            }
        }
        samples
    };
    let a = run();
    assert_eq!(a, run(), "not reproducible");
    let mean = a.iter().sum::<f64>() / a.len() as f64;
    let sd = (a.iter().map(|x| (x - mean).powi(2)).sum::<f64>() / a.len() as f64).sqrt();
    assert!((mean + 20.0).abs() < 0.05, "mean {mean}");
    assert!((sd - 0.5).abs() < 0.05, "sd {sd}");
}

#[test]
fn sliding_friction_is_mu_times_normal_force() {
    let mut r = robot(
        "[robot]\ndamping = 0.0\nstart_xyz = [0.0, 0.0, 0.0]\n[environment]\nplugin = \"plane\"\nmu = 0.35\n",
    );
    let mut s = RobotState::default();
    r.start(&mut s).unwrap();
    let mut c = press(-25.0);
    c.stiffness[0] = 2000.0;
    c.twist[0] = 0.1;
    let start = s.pose;
    for k in 0..3000 {
        c.pose = start;
        c.pose.translation.x = start.translation.x + 0.1 * (k as f64 * 1e-3);
        r.cycle(&c, &mut s).unwrap();
    }
    assert!((s.twist[0] - 0.1).abs() < 1e-3, "vx {}", s.twist[0]);
    let mu_fn = 0.35 * s.wrench[2].abs();
    // The tool drags the surface along +x.
    assert!(s.wrench[0] > 0.0);
    assert!(
        (s.wrench[0] - mu_fn).abs() < 0.02 * mu_fn,
        "fx {} vs mu fn {mu_fn}",
        s.wrench[0]
    );
    assert!((s.wrench[2] + 25.0).abs() < 0.25, "fz {}", s.wrench[2]);
}

#[test]
fn hold_and_refused_commands() {
    let mut r = robot("[robot]\n[environment]\nplugin = \"free\"\n");
    let mut s = RobotState::default();
    r.start(&mut s).unwrap();
    let mut c = RobotCommand {
        flags: CommandFlags::WRENCH,
        ..Default::default()
    };
    c.wrench[0] = 1.0;
    for _ in 0..100 {
        r.cycle(&c, &mut s).unwrap();
    }
    c.wrench[0] = f64::NAN;
    let e = r.write_command(&c).unwrap_err();
    assert!(matches!(e, RobotError::InvalidCommand(_)), "{e}");
    r.read_state(&mut s).unwrap();
    assert!(s.flags.contains(taskframe_core::robot::StateFlags::HOLDING));
    let mut kinds = Vec::new();
    while let Some(e) = r.poll_event() {
        kinds.push(e.kind);
    }
    assert!(kinds.contains(&RobotEventKind::HoldEngaged));
    assert!(kinds.contains(&RobotEventKind::CommandRefused));
    let hold = RobotCommand {
        flags: CommandFlags::HOLD,
        ..Default::default()
    };
    for _ in 0..3000 {
        r.cycle(&hold, &mut s).unwrap();
        assert!(s.pose.translation.vector.iter().all(|v| v.is_finite()));
    }
    // The hold brings the moving mass to rest.
    assert!(s.twist.norm() < 1e-3, "twist {}", s.twist.norm());
    let mut t = GroundTruth::default();
    assert!(r.ground_truth(&mut t));
    assert!(t.kinetic_energy < 1e-6);
}

#[test]
fn not_started_is_an_error() {
    let mut r = robot("[robot]\n");
    let mut s = RobotState::default();
    assert!(matches!(
        r.read_state(&mut s),
        Err(RobotError::NotStarted(_))
    ));
}

fn error_of(text: &str) -> String {
    match PointMass::from_params(&params(text), &BuildContext::default()) {
        Ok(_) => panic!("accepted: {text}"),
        Err(e) => e.to_string(),
    }
}

#[test]
fn bad_params_name_key_and_line() {
    let e = error_of("[robot]\nplugin = \"sim-point-mass\"\n\nmas = 2.0\n");
    assert!(e.contains("r.toml:4") && e.contains("mas"), "{e}");
    let e = error_of("[robot]\nplugin = \"sim-point-mass\"\nmass = -1.0\n");
    assert!(e.contains("r.toml:3") && e.contains("robot.mass"), "{e}");
    let e = error_of("[robot]\ndof = 4\n");
    assert!(e.contains("r.toml:2") && e.contains("3 or 6"), "{e}");
    let e = error_of("[robot]\nsubsteps = 0\n");
    assert!(e.contains("r.toml:2") && e.contains("substeps"), "{e}");
    let e = error_of("[robot]\nmass = \"heavy\"\n");
    assert!(e.contains("r.toml:2"), "{e}");
    let e = error_of("[robot]\n[environment]\nplugin = \"plain\"\n");
    assert!(
        e.contains("unknown environment plugin `plain`") && e.contains("plane"),
        "{e}"
    );
    let e = error_of("[robot]\n[environment]\nplugin = \"plane\"\nstiffness = 0.0\n");
    assert!(
        e.contains("r.toml:4") && e.contains("environment.stiffness"),
        "{e}"
    );
    let e = error_of("[robot]\n[environment]\nplugin = \"plane\"\nstifness = 1.0\n");
    assert!(e.contains("r.toml:4") && e.contains("stifness"), "{e}");
    let e =
        error_of("[robot]\n[environment]\nplugin = \"material\"\ndirection = [0.0, 0.0, 0.0]\n");
    assert!(e.contains("r.toml:4") && e.contains("non-zero"), "{e}");
}
