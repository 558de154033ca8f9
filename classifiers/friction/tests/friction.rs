//! The example plugin registers, is selected by a recipe, and decides a
//! friction-driven axis that the mass-spring-damper cannot explain.

use taskframe_core::params::RecipeSource;
use taskframe_core::phase::{PhaseParams, PhaseSet};
use taskframe_core::pipeline::{analyze_trials, AnalysisStages};
use taskframe_core::plugin::{DynamicsModel, DynamicsSignals};
use taskframe_core::registry::Registry;
use taskframe_core::signal::EmgParams;
use taskframe_core::strategy::{Condition, ControllerKind};
use taskframe_core::trial::{Stream, Trial};
use taskframe_core::{Axis, Recipe};
use taskframe_example_coulomb::{CoulombFriction, CoulombParams};
use taskframe_plugins as _;

/// A sinusoidal stroke with friction force mu N sign(v) plus small noise:
/// a square-wave force that no term of the mass-spring-damper explains
/// (q_b = mean|sign(cos) - cos| = 1 - 2/pi = 0.36 > 0.3).
fn friction_trial(seed: u64) -> Trial {
    let mut motion = Stream::with_names(&["x", "y", "z"]);
    let mut force = Stream::with_names(&["fx", "fy", "fz"]);
    let mut state = seed;
    let mut noise = || {
        state = state
            .wrapping_mul(6364136223846793005)
            .wrapping_add(1442695040888963407);
        ((state >> 11) as f64 / (1u64 << 53) as f64) - 0.5
    };
    for k in 0..=1000 {
        let t = k as f64 * 0.01; // 10 strokes of 1 s
        let w = 2.0 * std::f64::consts::PI * t;
        let x = 0.05 * w.sin();
        let v = w.cos().signum();
        motion.push(t, &[x + 1e-4 * noise(), 0.001 * noise(), 0.0]);
        force.push(
            t,
            &[
                0.4 * 20.0 * v + 0.2 * noise(),
                0.2 * noise(),
                -20.0 + 0.2 * noise(),
            ],
        );
    }
    Trial {
        name: format!("t{seed}"),
        title: None,
        source: "mem".into(),
        motion,
        force,
        emg: None,
        bounds: Some((0..10).map(|i| [i as f64, i as f64 + 1.0]).collect()),
    }
}

#[test]
fn coulomb_friction_is_registered() {
    let names = Registry::<dyn DynamicsModel>::get().names();
    assert!(names.contains(&"coulomb-friction"), "{names:?}");
}

#[test]
fn q_c_is_small_for_friction_and_large_for_a_spring_force() {
    let n = 100;
    let duration = 1.0;
    let x: Vec<f64> = (0..n)
        .map(|j| {
            let ph = j as f64 / (n - 1) as f64;
            if ph < 0.5 {
                ph
            } else {
                1.0 - ph
            }
        })
        .collect();
    let (xd, xdd) = taskframe_dynamics::velocity_acceleration(&x, duration);
    let friction: Vec<f64> = xd.iter().map(|v| 8.0 * v.signum()).collect();
    let m = CoulombFriction::new(CoulombParams::default());
    let s = DynamicsSignals {
        x: &x,
        xd: &xd,
        xdd: &xdd,
        force: &friction,
        duration,
    };
    assert!(m.q(&s) < 0.1, "q_c = {}", m.q(&s));
    let spring: Vec<f64> = x.iter().map(|v| 500.0 * v).collect();
    let s = DynamicsSignals {
        force: &spring,
        ..s
    };
    assert!(m.q(&s) > 0.3, "q_c = {}", m.q(&s));
}

#[test]
fn a_recipe_selects_the_example_model_and_it_decides_the_axis() {
    let recipe_text = "[data]\nplugin = \"recorded\"\ntrials = [\"unused\"]\n\n[derivation]\nplugin = \"peternel2017\"\ndynamics = [\"mass-spring-damper\", \"coulomb-friction\"]\n";
    let recipe = Recipe::parse(RecipeSource::new("mem/r.toml", recipe_text)).unwrap();
    let stages = AnalysisStages::build(&recipe).unwrap();
    let trials = vec![friction_trial(1), friction_trial(2)];
    let a = analyze_trials(&recipe, &stages, trials.clone()).unwrap();
    let x = &a.strategy.axes[&Axis::X];
    assert!(x.metrics.contains_key("q_c"), "{:?}", x.metrics.keys());
    assert_eq!(x.controller, ControllerKind::Position, "{}", x.reason);
    assert_eq!(x.decided_by, Condition::Condition3);
    assert_eq!(x.explained_by.as_deref(), Some("q_c"));
    // Without the example model the conflict stays unresolved: free.
    let recipe = Recipe::parse(RecipeSource::new(
        "mem/r.toml",
        "[data]\nplugin = \"recorded\"\ntrials = [\"unused\"]\n",
    ))
    .unwrap();
    let stages = AnalysisStages::build(&recipe).unwrap();
    let a = analyze_trials(&recipe, &stages, trials).unwrap();
    let x = &a.strategy.axes[&Axis::X];
    assert_eq!(x.controller, ControllerKind::Free, "{}", x.reason);
    let _ = PhaseSet::build; // phase normalisation is exercised through analyze_trials
    let _ = (PhaseParams::default(), EmgParams::default());
}

/// `[derivation.model.coulomb-friction]` reaches the plugin: its
/// parameter changes q_c (a wider regularisation rounds the sign off, so
/// the friction force fits it less well); a misspelt key, a bad value and
/// a table for a model that is not listed are errors naming file, line
/// and key.
#[test]
fn a_recipe_sets_the_example_models_parameters() {
    let base = "[data]\nplugin = \"recorded\"\ntrials = [\"unused\"]\n\n[derivation]\nplugin = \"peternel2017\"\ndynamics = [\"mass-spring-damper\", \"coulomb-friction\"]\n";
    let trials = vec![friction_trial(1), friction_trial(2)];
    let q_c = |extra: &str| {
        let text = format!("{base}{extra}");
        let recipe = Recipe::parse(RecipeSource::new("mem/r.toml", text.as_str())).unwrap();
        let stages = AnalysisStages::build(&recipe).unwrap();
        let a = analyze_trials(&recipe, &stages, trials.clone()).unwrap();
        a.strategy.axes[&Axis::X].metrics["q_c"].value
    };
    let default = q_c("");
    let same = q_c("\n[derivation.model.coulomb-friction]\nvelocity_fraction = 0.05\n");
    let wide = q_c("\n[derivation.model.coulomb-friction]\nvelocity_fraction = 0.5\n");
    assert_eq!(default, same, "the default is 0.05");
    assert!(wide > default + 0.05, "q_c {default} -> {wide}");
    for (extra, line, key) in [
        (
            "\n[derivation.model.coulomb-friction]\nvelocity_frac = 0.5\n",
            10,
            "velocity_frac",
        ),
        (
            "\n[derivation.model.coulomb-friction]\nvelocity_fraction = -1.0\n",
            10,
            "velocity_fraction",
        ),
        (
            "\n[derivation.model.viscous]\nb = 1.0\n",
            9,
            "model.viscous",
        ),
    ] {
        let text = format!("{base}{extra}");
        let recipe = Recipe::parse(RecipeSource::new("mem/r.toml", text.as_str())).unwrap();
        let e = AnalysisStages::build(&recipe)
            .err()
            .expect(extra)
            .to_string();
        assert!(
            e.contains(&format!("mem/r.toml:{line}")) && e.contains(key),
            "{extra}: {e}"
        );
    }
}
