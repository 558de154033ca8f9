//! Execution with a physics apart from the controller's model (issue 17):
//! heavier links and more friction than the controller knows, imperfect
//! surfaces, and the model's absence refused — the tolerances of
//! docs/execution.md.

use taskframe_core::Axis;
use taskframe_exec::Execution;
use taskframe_plugins as _;

use crate::common;
use common::{example, run, with};

/// 10 % heavier links, 50 % more joint friction than the nominal values.
const HEAVIER_AND_STICKIER: &str = "link_mass_scale = 1.1\n\
    viscous_friction = [0.75, 0.75, 0.45, 0.45, 0.3, 0.15, 0.15]\n\
    coulomb_friction = [0.75, 0.75, 0.45, 0.45, 0.3, 0.15, 0.15]";

fn report(what: &str, e: &Execution) {
    for (a, x) in &e.axes {
        eprintln!(
            "{what}: {a} pos {:?} force {:?} range {:.4}",
            x.position_rmse.map(|v| v * 1e3),
            x.force_rmse,
            x.motion_range
        );
    }
    eprintln!("{what}: stable {} events {:?}", e.stable, e.events);
}

fn assert_wiping(what: &str, e: &Execution) {
    report(what, e);
    assert!(e.stable, "{what}: events {:?}", e.events);
    for axis in [Axis::X, Axis::Y] {
        let r = e.axes[&axis].position_rmse.unwrap();
        assert!(r < 5e-3, "{what}: {axis} RMSE {r} m");
    }
    let f = e.axes[&Axis::Z].force_rmse.unwrap();
    assert!(f < 1.5, "{what}: fz RMSE {f} N");
}

#[test]
fn wiping_tracks_with_heavier_links_and_more_friction_than_the_controller_knows() {
    let (path, text) = example("wiping");
    // The controller knows no friction model (the example), the arm has
    // 50 % more friction than the simulator's nominal values.
    let e = run(&path, with(&text, "robot", HEAVIER_AND_STICKIER));
    assert_wiping("mismatch, observer", &e);
    // A controller that declares the nominal friction as its model, with
    // the arm 50 % above it: the observer takes out the rest.
    let t = with(&text, "robot", HEAVIER_AND_STICKIER);
    let t = with(
        &t,
        "controller",
        "friction_coulomb = [0.5, 0.5, 0.3, 0.3, 0.2, 0.1, 0.1]\nfriction_viscous = [0.5, 0.5, 0.3, 0.3, 0.2, 0.1, 0.1]",
    );
    assert_wiping("mismatch, declared friction", &run(&path, t));
}

#[test]
fn wiping_tracks_on_a_tilted_wavy_plane() {
    let (path, text) = example("wiping");
    let t = with(
        &text,
        "environment",
        "tilt_deg = 3.0\nwaviness_amplitude = 0.001\nwaviness_wavelength = 0.2",
    );
    let t = with(&t, "robot", HEAVIER_AND_STICKIER);
    assert_wiping("tilted, wavy", &run(&path, t));
}

#[test]
fn sawing_and_drilling_under_the_same_mismatch() {
    let (path, text) = example("sawing");
    let e = run(&path, with(&text, "robot", HEAVIER_AND_STICKIER));
    report("sawing", &e);
    assert!(e.stable, "{:?}", e.events);
    assert!(e.axes[&Axis::X].position_rmse.unwrap() < 0.015);
    assert!(e.axes[&Axis::Y].force_rmse.unwrap() < 0.5);
    assert!(e.axes[&Axis::Z].force_rmse.unwrap() < 1.0);
    let (path, text) = example("drilling");
    let e = run(&path, with(&text, "robot", HEAVIER_AND_STICKIER));
    report("drilling", &e);
    assert!(e.stable, "{:?}", e.events);
    let x = &e.axes[&Axis::X];
    assert!(x.force_rmse.unwrap() < 1.0, "{:?}", x.force_rmse);
    assert!(x.motion_range > 0.01);
}
