//! Tasks with sections within the period: `lift-wiping` (presses on the way
//! out, lifted on the way back) and peck drilling (`[data.drilling]
//! retract_m > 0`: approach, push, retract in the same axis). The physics
//! is checked against the model's own equations (src/lift.rs, src/tasks.rs)
//! over the phase of every segment, and bad parameters are errors.

use taskframe_core::params::{PluginParams, RecipeSource};
use taskframe_core::Trial;
use taskframe_data_simulated::lift::LiftWipingParams;
use taskframe_data_simulated::params::DrillingParams;
use taskframe_data_simulated::{simulate, SimParams, Task};

/// The samples of column `c` of `stream` whose phase within their segment
/// lies in `[from, to]`.
fn in_phase(t: &Trial, stream: &str, c: &str, from: f64, to: f64) -> Vec<f64> {
    let s = if stream == "force" {
        &t.force
    } else {
        &t.motion
    };
    let col = s.column(c).unwrap();
    let mut out = Vec::new();
    for b in t.bounds.as_ref().unwrap() {
        for (k, time) in s.t.iter().enumerate() {
            let u = (time - b[0]) / (b[1] - b[0]);
            if (from..=to).contains(&u) {
                out.push(col[k]);
            }
        }
    }
    out
}

fn lift(seed: u64) -> SimParams {
    SimParams {
        task: Task::LiftWiping,
        seed,
        repetitions: 8,
        ..SimParams::default()
    }
}

#[test]
fn lift_wiping_presses_on_the_way_out_and_is_lifted_on_the_way_back() {
    let p = LiftWipingParams::default();
    for seed in [1, 2, 3] {
        let trials = simulate(&lift(seed));
        assert_eq!(trials.len(), 2);
        for (t, level) in trials.iter().zip(&p.force_levels_n) {
            assert_eq!(t.bounds.as_ref().unwrap().len(), 8);
            // Pressing: the normal force near the trial's level (±25 %:
            // per-stroke drift and modulation), the tool in the surface.
            let fz = in_phase(t, "force", "fz", 0.1, 0.4);
            let z = in_phase(t, "motion", "z", 0.1, 0.4);
            let mean = fz.iter().sum::<f64>() / fz.len() as f64;
            assert!(
                (mean + level).abs() < 0.25 * level,
                "{}: mean fz {mean} while pressing, level {level}",
                t.name
            );
            assert!(fz.iter().all(|f| *f < -0.4 * level), "{}", t.name);
            assert!(z.iter().all(|z| *z < 0.0), "{}: z while pressing", t.name);
            // Lifted: no contact force (the tool's inertia and sensor noise
            // only), the tool on its arc above the surface.
            let fz = in_phase(t, "force", "fz", 0.6, 0.9);
            let z = in_phase(t, "motion", "z", 0.62, 0.88);
            assert!(
                fz.iter().all(|f| f.abs() < 3.0),
                "{}: |fz| up to {} while lifted",
                t.name,
                fz.iter().fold(0.0f64, |a, f| a.max(f.abs()))
            );
            let zmin = z.iter().fold(f64::INFINITY, |a, z| a.min(*z));
            assert!(
                zmin > 0.4 * p.lift_m,
                "{}: z down to {zmin} while lifted",
                t.name
            );
            // Out along +x while pressing, back along −x while lifted.
            let x = in_phase(t, "motion", "x", 0.0, 0.02);
            let x_mid = in_phase(t, "motion", "x", 0.48, 0.52);
            let m = |v: &[f64]| v.iter().sum::<f64>() / v.len() as f64;
            assert!(m(&x) < -0.08 && m(&x_mid) > 0.08, "{} {}", m(&x), m(&x_mid));
        }
    }
}

#[test]
fn lift_wiping_press_fraction_moves_the_lift_off() {
    let sim = SimParams {
        lift_wiping: Some(LiftWipingParams {
            press_fraction: 0.3,
            ..Default::default()
        }),
        ..lift(1)
    };
    let t = &simulate(&sim)[0];
    let pressed = in_phase(t, "force", "fz", 0.08, 0.2);
    let lifted = in_phase(t, "force", "fz", 0.4, 0.9);
    assert!(pressed.iter().all(|f| *f < -5.0));
    assert!(lifted.iter().all(|f| f.abs() < 3.0));
}

#[test]
fn lift_wiping_takes_timing_and_realism() {
    let text = "[data]\nplugin = \"simulated\"\ntask = \"lift-wiping\"\nrepetitions = 10\n\
                [data.timing]\nrest_s = 1.0\nrest_every = 5\n\
                [data.realism]\ntilt_deg = [10.0]\nsensor_frame = true\nrest_s = 1.0\nbias_n = [1.0, 2.0, 3.0]\n";
    let p = SimParams::from_recipe(&recipe_params(text)).unwrap();
    let trials = simulate(&p);
    assert_eq!(trials.len(), 2);
    for t in &trials {
        assert_eq!(t.bounds.as_ref().unwrap().len(), 10);
        assert!(t.force.columns.iter().flatten().all(|v| v.is_finite()));
    }
}

fn peck() -> SimParams {
    SimParams {
        task: Task::Drilling,
        repetitions: 6,
        drilling: Some(DrillingParams {
            retract_m: 0.03,
            ..Default::default()
        }),
        ..SimParams::default()
    }
}

#[test]
fn peck_drilling_approaches_pushes_and_retracts_along_the_drill_axis() {
    let d = DrillingParams::default();
    for t in simulate(&peck()) {
        let b = t.bounds.clone().unwrap();
        let x = t.motion.column("x").unwrap();
        let fx = t.force.column("fx").unwrap();
        let at = |s: &taskframe_core::trial::Stream, time: f64| {
            s.t.partition_point(|v| *v < time).min(s.t.len() - 1)
        };
        // At every segment boundary (the middle of a rest) the bit is
        // drawn out to x = −retract_m and nothing touches it.
        for seg in &b {
            let k = at(&t.motion, seg[0]);
            assert!(
                (x[k] + 0.03).abs() < 0.004,
                "{}: x {} at rest",
                t.name,
                x[k]
            );
            let k = at(&t.force, seg[0]);
            assert!(fx[k].abs() < 1.5, "{}: fx {} at rest", t.name, fx[k]);
        }
        // During each hold (middle of the segment) the bit pushes above the
        // yield force, at the bottom of a hole that deepens push by push.
        let mut depth = Vec::new();
        for seg in &b {
            let mid = 0.5 * (seg[0] + seg[1]);
            let k = at(&t.force, mid);
            assert!(
                fx[k] > d.yield_force_n,
                "{}: fx {} in the hold",
                t.name,
                fx[k]
            );
            depth.push(x[at(&t.motion, mid)]);
        }
        assert!(depth.windows(2).all(|w| w[1] > w[0]), "{depth:?}");
        assert!(depth[0] > 0.0);
    }
}

#[test]
fn no_retraction_is_the_paper_drilling_bit_for_bit() {
    let base = SimParams {
        task: Task::Drilling,
        repetitions: 3,
        ..SimParams::default()
    };
    let explicit = SimParams {
        drilling: Some(DrillingParams {
            retract_m: 0.0,
            retract_s: 0.2,
            approach_s: 0.9,
            ..Default::default()
        }),
        ..base.clone()
    };
    let (a, b) = (simulate(&base), simulate(&explicit));
    for (x, y) in a.iter().zip(&b) {
        assert_eq!(x.motion.columns, y.motion.columns);
        assert_eq!(x.force.columns, y.force.columns);
    }
}

fn recipe_params(text: &str) -> PluginParams {
    let src = RecipeSource::new("recipe.toml", text);
    let table: toml::Table = toml::from_str(text).unwrap();
    PluginParams {
        table_path: vec!["data".into()],
        source: Some(src),
        table: table["data"].as_table().unwrap().clone(),
    }
}

fn error(text: &str) -> String {
    SimParams::from_recipe(&recipe_params(text))
        .unwrap_err()
        .to_string()
}

#[test]
fn bad_parameters_name_the_key_and_line() {
    let head = "[data]\nplugin = \"simulated\"\ntask = \"lift-wiping\"\n[data.lift-wiping]\n";
    let e = error(&format!("{head}press_fraction = 0.95\n"));
    assert!(
        e.contains("lift-wiping.press_fraction") && e.contains("recipe.toml:5"),
        "{e}"
    );
    let e = error(&format!("{head}transition = 0.6\n"));
    assert!(e.contains("lift-wiping.transition"), "{e}");
    let e = error(&format!("{head}lift_m = -0.01\n"));
    assert!(e.contains("lift-wiping.lift_m"), "{e}");
    let e = error(&format!("{head}force_levels_n = []\n"));
    assert!(e.contains("at least one value"), "{e}");
    let e = error(&format!("{head}stroke = 1.0\n"));
    assert!(e.contains("stroke"), "{e}");
    // The table of another task.
    let e = error(
        "[data]\nplugin = \"simulated\"\ntask = \"wiping\"\n[data.lift-wiping]\nlift_m = 0.01\n",
    );
    assert!(e.contains("lift-wiping") && e.contains("wiping"), "{e}");
    // Peck drilling: retraction and approach must fit in the rest.
    let e = error("[data]\nplugin = \"simulated\"\ntask = \"drilling\"\n[data.drilling]\nretract_m = 0.03\nretract_s = 1.0\napproach_s = 1.0\n");
    assert!(
        e.contains("drilling.retract_s") && e.contains("rest_s"),
        "{e}"
    );
    let e = error(
        "[data]\nplugin = \"simulated\"\ntask = \"drilling\"\n[data.drilling]\nretract_m = 0.9\n",
    );
    assert!(e.contains("drilling.retract_m"), "{e}");
}
