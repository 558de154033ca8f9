//! End-to-end executions in simulation: the example tasks analysed, encoded
//! and executed on the simulated LWR 4+, with the tolerances of
//! docs/execution.md.

use taskframe_core::params::RecipeSource;
use taskframe_core::pipeline;
use taskframe_core::strategy::{ControllerKind, Reference};
use taskframe_core::{Axis, Recipe};
use taskframe_exec::{execute, Execution, ExecutionStages, RunPhase};
use taskframe_plugins as _;

fn example(name: &str) -> Recipe {
    let path = format!("{}/../examples/{name}.toml", env!("CARGO_MANIFEST_DIR"));
    let text = std::fs::read_to_string(&path).unwrap();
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
    let recipe = example("wiping");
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
    // The strokes start from rest (start_ramp_s): no saturated command at
    // the switch to the task.
    assert!(
        !e.events.iter().any(|ev| ev.what.starts_with("force limit")),
        "{:?}",
        e.events
    );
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
    // The stiffness steps with the reference: K = 400 + 40 |F_ref|.
    let exec: Vec<_> = e
        .samples
        .iter()
        .filter(|s| s.phase == RunPhase::Execute)
        .collect();
    let t0 = exec[0].t;
    let before = exec.iter().find(|s| s.t - t0 > 5.0).unwrap();
    let after = exec.iter().find(|s| s.t - t0 > 6.5).unwrap();
    let k_of = |f: f64| 400.0 + 40.0 * f.abs();
    assert!(
        (before.k[0] - k_of(before.f_ref[2])).abs() < 1e-9,
        "{}",
        before.k[0]
    );
    assert!(
        (after.k[0] - k_of(after.f_ref[2])).abs() < 1e-9,
        "{}",
        after.k[0]
    );
    assert!((after.k[1] - k_of(after.f_ref[2])).abs() < 1e-9);
    assert!(after.k[0] > before.k[0] + 400.0);
    assert!(
        (after.k[2] - 400.0).abs() < 1e-9,
        "z is force controlled: K_const"
    );
    // The references are the derived trials' levels, taken by name.
    let Reference::Offset { per_trial, .. } = &a.strategy.axes[&Axis::Z].reference else {
        panic!("z is force-offset controlled")
    };
    let low = per_trial[a.phase.trials.iter().position(|t| t == "low").unwrap()];
    let high = per_trial[a.phase.trials.iter().position(|t| t == "high").unwrap()];
    assert!(
        (low + 16.2).abs() < 1.0 && (high + 28.0).abs() < 1.0,
        "{low} {high}"
    );
    assert_eq!(before.f_ref[2], low);
    assert_eq!(after.f_ref[2], high);
    assert_eq!(e.schedule_from, ["mean offset", "trial low", "trial high"]);
}

#[test]
fn sawing_strokes_with_zero_lateral_force_and_a_cutting_force() {
    let recipe = example("sawing");
    let (a, e) = run(&recipe);
    assert_eq!(
        a.strategy.axes[&Axis::X].controller,
        ControllerKind::Position
    );
    assert_eq!(a.strategy.axes[&Axis::Y].controller, ControllerKind::Force);
    assert_eq!(
        a.strategy.axes[&Axis::Z].controller,
        ControllerKind::ForceOffset
    );
    assert!(e.stable, "events: {:?}", e.events);
    // The beam resists the stroke with mu F_z plus cutting damping, about
    // 8-10 N at K = 1100 N/m: the stroke lags by about a centimetre.
    let x = e.axes[&Axis::X].position_rmse.unwrap();
    assert!(x < 0.015, "x RMSE {x}");
    let y = e.axes[&Axis::Y].force_rmse.unwrap();
    assert!(y < 0.5, "fy RMSE {y}");
    let z = e.axes[&Axis::Z].force_rmse.unwrap();
    assert!(z < 1.0, "fz RMSE {z}");
    // The stroke is played: the blade moves over most of the demonstrated range.
    assert!(e.axes[&Axis::X].motion_range > 0.1);
}

#[test]
fn drilling_follows_the_force_pattern_and_the_bit_advances() {
    let recipe = example("drilling");
    let (a, e) = run(&recipe);
    assert_eq!(a.strategy.axes[&Axis::X].controller, ControllerKind::Force);
    assert!(e.stable, "events: {:?}", e.events);
    let x = &e.axes[&Axis::X];
    assert!(x.force_rmse.unwrap() < 1.0, "fx RMSE {:?}", x.force_rmse);
    // Pushing beyond the material's threshold makes the bit advance.
    assert!(x.motion_range > 0.01, "bit advanced {} m", x.motion_range);
    for axis in [Axis::Y, Axis::Z] {
        if let Some(d) = e.axes.get(&axis) {
            if d.controller == ControllerKind::Free {
                assert!(
                    d.motion_range < 0.005,
                    "{axis} drifted {} m",
                    d.motion_range
                );
            }
        }
    }
}

#[test]
fn a_run_without_contact_fails_with_a_clear_error() {
    let path = format!("{}/../examples/wiping.toml", env!("CARGO_MANIFEST_DIR"));
    let text = std::fs::read_to_string(&path)
        .unwrap()
        .replace("plugin = \"plane\"", "plugin = \"free\"")
        .replace("mu = 0.2\n", "")
        .replace(
            "duration_s = 12.0",
            "duration_s = 1.0\ncontact_timeout_s = 0.5",
        );
    let recipe = Recipe::parse(RecipeSource::new(path, text)).unwrap();
    let analysis = pipeline::analyze(&recipe).unwrap();
    let mut stages = ExecutionStages::build(&recipe).unwrap();
    let err = execute(&analysis, &mut stages, &mut |_| {})
        .unwrap_err()
        .to_string();
    assert!(err.contains("no contact on force axis z"), "{err}");
}

#[test]
fn bad_run_parameters_are_recipe_errors_with_lines() {
    let path = format!("{}/../examples/wiping.toml", env!("CARGO_MANIFEST_DIR"));
    let full_text = std::fs::read_to_string(&path).unwrap();
    // The analysis part of the example, without its execution tables.
    let text = &full_text[..full_text.find("# ---- execution").unwrap()];
    for (extra, key) in [
        ("[run]\nduration_s = -1.0\n", "duration_s"),
        ("[run]\nspeed = 2.0\n", "speed"),
        ("[run]\nschedule = [{ at_s = 1.0 }]\n", "schedule"),
        (
            "[run]\nschedule = [{ at_s = 1.0, force = 3.0, axis = \"w\" }]\n",
            "schedule",
        ),
    ] {
        let full = format!("{text}\n{extra}");
        let line = full
            .lines()
            .position(|l| l.starts_with(key))
            .map(|i| i + 1)
            .unwrap();
        let recipe = Recipe::parse(RecipeSource::new(&path, full.clone())).unwrap();
        let err = match ExecutionStages::build(&recipe) {
            Err(e) => e.to_string(),
            Ok(_) => panic!("{extra} accepted"),
        };
        assert!(err.contains(key), "{extra}: {err}");
        assert!(
            err.contains(&format!("wiping.toml:{line}")),
            "{extra}: {err}"
        );
    }
}

#[test]
fn schedule_names_trials_by_short_name_or_by_their_path() {
    let path = format!("{}/../examples/wiping.toml", env!("CARGO_MANIFEST_DIR"));
    let text = std::fs::read_to_string(&path).unwrap();
    let start = text.find("schedule = ").unwrap();
    let end = start + text[start..].find('\n').unwrap();
    let with_schedule = |schedule: &str| {
        let t = format!("{}{schedule}{}", &text[..start], &text[end..])
            .replace("duration_s = 12.0", "duration_s = 2.0");
        Recipe::parse(RecipeSource::new(&path, t)).unwrap()
    };
    // A path whose last component is the trial's name selects that trial.
    let recipe = with_schedule(
        "schedule = [{ at_s = 0.0, trial = \"low\" }, { at_s = 1.0, trial = \"data/wiping/high\" }]",
    );
    let (_, e) = run(&recipe);
    assert_eq!(
        e.schedule_from,
        ["mean offset", "trial low", "trial data/wiping/high"]
    );
    // An unknown name is refused before the robot moves, listing the trials.
    let recipe = with_schedule("schedule = [{ at_s = 0.0, trial = \"data/medium\" }]");
    let analysis = pipeline::analyze(&recipe).unwrap();
    let mut stages = ExecutionStages::build(&recipe).unwrap();
    let err = execute(&analysis, &mut stages, &mut |_| {})
        .unwrap_err()
        .to_string();
    assert!(
        err.contains("unknown trial `data/medium`") && err.contains("low, high"),
        "{err}"
    );
}

/// Largest change of the x reference between consecutive recorded samples
/// of the execute phase, m, and the primitive kind x got.
fn x_reference_steps(a: &pipeline::Analysis, recipe: &Recipe) -> (f64, String, String) {
    let mut stages = ExecutionStages::build(recipe).unwrap();
    stages.params.duration_s = Some(6.0);
    let e = execute(a, &mut stages, &mut |_| {}).unwrap();
    let exec: Vec<_> = e
        .samples
        .iter()
        .filter(|s| s.phase == RunPhase::Execute)
        .collect();
    let jump = exec
        .windows(2)
        .map(|w| (w[1].x_ref[0] - w[0].x_ref[0]).abs())
        .fold(0.0, f64::max);
    let taskframe_core::primitive::AxisPrimitive::Pattern { primitive, .. } =
        &e.primitives.axes[&Axis::X]
    else {
        panic!("x is a pattern")
    };
    (jump, primitive.kind.clone(), primitive.kind_from.clone())
}

#[test]
fn auto_kind_follows_a_periodic_segmentation_so_the_reference_does_not_step() {
    let recipe = example("wiping");
    let mut a = pipeline::analyze(&recipe).unwrap();
    assert!(a.segmentation.periodic(), "wiping: back-to-back cycles");
    // A mean cycle that closes only nearly: its end beyond its start by
    // 10 % of its range (the ends test allows 5 %).
    let Reference::Pattern { values, .. } =
        &mut a.strategy.axes.get_mut(&Axis::X).unwrap().reference
    else {
        panic!("x is a pattern")
    };
    let n = values.len();
    let range = values.iter().cloned().fold(f64::NEG_INFINITY, f64::max)
        - values.iter().cloned().fold(f64::INFINITY, f64::min);
    let drift = 0.1 * range;
    for (j, v) in values.iter_mut().enumerate() {
        *v += drift * j as f64 / (n - 1) as f64;
    }
    let (jump, kind, from) = x_reference_steps(&a, &recipe);
    assert_eq!(
        (kind.as_str(), from.as_str()),
        ("rhythmic", "segmentation (periodic)")
    );
    assert!(
        jump < 0.2 * drift,
        "x reference steps by {jump} m, drift {drift} m"
    );
    // The same pattern from separated segments: the ends decide (discrete),
    // and the reference steps back by the drift at every restart.
    for t in &mut a.segmentation.trials {
        t.periodic = false;
    }
    let (jump, kind, from) = x_reference_steps(&a, &recipe);
    assert_eq!((kind.as_str(), from.as_str()), ("discrete", "pattern ends"));
    assert!(
        jump > 0.8 * drift,
        "x reference steps by {jump} m, drift {drift} m"
    );
}
