//! End-to-end executions in simulation: the example tasks analysed, encoded
//! and executed on the simulated LWR 4+, with the tolerances of
//! docs/execution.md.

use taskframe_core::params::RecipeSource;
use taskframe_core::pipeline;
use taskframe_core::strategy::ControllerKind;
use taskframe_core::{Axis, Recipe};
use taskframe_exec::{execute, Execution, ExecutionStages, RunPhase};
use taskframe_plugins as _;

fn example(name: &str, extra: &str) -> Recipe {
    let path = format!("{}/../examples/{name}.toml", env!("CARGO_MANIFEST_DIR"));
    let text = std::fs::read_to_string(&path).unwrap() + "\n" + extra;
    Recipe::parse(RecipeSource::new(path, text)).unwrap()
}

fn run(recipe: &Recipe) -> (pipeline::Analysis, Execution) {
    let analysis = pipeline::analyze(recipe).unwrap();
    let mut stages = ExecutionStages::build(recipe).unwrap();
    let e = execute(&analysis, &mut stages, &mut |_| {}).unwrap();
    (analysis, e)
}

#[test]
fn wiping_tracks_the_ellipse_holds_the_force_and_steps_the_stiffness() {
    let recipe = example(
        "wiping",
        r#"
[run]
duration_s = 12.0
time_scale = 1.5
schedule = [{ at_s = 0.0, force = -16.2 }, { at_s = 6.0, force = -28.0 }]

[robot]
plugin = "sim-lwr"

[controller]
plugin = "hybrid-force-impedance"
# The simulated arm's joint friction, identified: compensated.
friction_coulomb = [0.5, 0.5, 0.3, 0.3, 0.2, 0.1, 0.1]
friction_viscous = [0.5, 0.5, 0.3, 0.3, 0.2, 0.1, 0.1]

[environment]
plugin = "plane"
mu = 0.2
"#,
    );
    let (a, e) = run(&recipe);
    assert_eq!(
        a.strategy.axes[&Axis::X].controller,
        ControllerKind::Position
    );
    assert_eq!(
        a.strategy.axes[&Axis::Z].controller,
        ControllerKind::ForceOffset
    );
    assert!(e.stable, "events: {:?}", e.events);
    for axis in [Axis::X, Axis::Y] {
        let r = e.axes[&axis].position_rmse.unwrap();
        assert!(r < 5e-3, "{axis} RMSE {r} m");
    }
    let z = &e.axes[&Axis::Z];
    assert!(
        z.force_max_error.unwrap() < 1.0,
        "fz max error {:?}",
        z.force_max_error
    );
    // The stiffness steps from 1048 to 1520 N/m with the reference.
    let exec: Vec<_> = e
        .samples
        .iter()
        .filter(|s| s.phase == RunPhase::Execute)
        .collect();
    let t0 = exec[0].t;
    let before = exec.iter().find(|s| s.t - t0 > 5.0).unwrap();
    let after = exec.iter().find(|s| s.t - t0 > 6.5).unwrap();
    assert!((before.k[0] - 1048.0).abs() < 1e-9, "{}", before.k[0]);
    assert!((after.k[0] - 1520.0).abs() < 1e-9, "{}", after.k[0]);
    assert!((after.k[1] - 1520.0).abs() < 1e-9);
    assert!(
        (after.k[2] - 400.0).abs() < 1e-9,
        "z is force controlled: K_const"
    );
    assert!((before.f_ref[2] + 16.2).abs() < 1e-12 && (after.f_ref[2] + 28.0).abs() < 1e-12);
}
