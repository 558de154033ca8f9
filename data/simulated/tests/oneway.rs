//! The one-way stroke tasks (`contour`, `scrape`): physics checked against
//! the model's own equations (data/simulated/src/oneway.rs), schedule and
//! bounds, and bad parameters.

use taskframe_core::params::{PluginParams, RecipeSource};
use taskframe_core::Trial;
use taskframe_data_simulated::oneway::{ContourParams, ScrapeParams};
use taskframe_data_simulated::{simulate, SimParams, Task};

fn params(task: Task) -> SimParams {
    SimParams {
        task,
        repetitions: 4,
        ..SimParams::default()
    }
}

/// Mean of column `c` of a stream over the middle half of every segment
/// (steady sliding), and the motion's x displacement over each segment.
fn mid_stroke(t: &Trial, stream: &str, c: &str) -> (f64, Vec<f64>) {
    let s = if stream == "force" {
        &t.force
    } else {
        &t.motion
    };
    let col = s.column(c).unwrap();
    let (mut sum, mut n) = (0.0, 0);
    let x = t.motion.column("x").unwrap();
    let at = |time: f64| {
        let k = t.motion.t.partition_point(|v| *v < time).min(x.len() - 1);
        x[k]
    };
    let mut dx = Vec::new();
    for b in t.bounds.as_ref().unwrap() {
        let (a, e) = (b[0] + 0.25 * (b[1] - b[0]), b[1] - 0.25 * (b[1] - b[0]));
        for (k, time) in s.t.iter().enumerate() {
            if *time >= a && *time <= e {
                sum += col[k];
                n += 1;
            }
        }
        dx.push(at(b[1]) - at(b[0]));
    }
    (sum / n as f64, dx)
}

/// Contour following: every segment is a stroke along +x of about the
/// stroke length; the tool presses +y into the wall and −z onto the
/// surface at the trial's levels; along x the tool drags the edge with
/// μ (N_wall + N_surface) (two contact faces), within 15 %.
#[test]
fn contour_strokes_press_and_drag_the_edge() {
    let p = params(Task::Contour);
    let w = ContourParams::default();
    let trials = simulate(&p);
    assert_eq!(trials.len(), 2);
    for (i, t) in trials.iter().enumerate() {
        assert_eq!(t.bounds.as_ref().unwrap().len(), 4);
        let (fy, dx) = mid_stroke(t, "force", "fy");
        let (fz, _) = mid_stroke(t, "force", "fz");
        let (fx, _) = mid_stroke(t, "force", "fx");
        for d in dx {
            assert!((d - w.length_m).abs() < 0.15 * w.length_m, "stroke {d} m");
        }
        let (side, down) = (w.side_force_levels_n[i], w.down_force_levels_n[i]);
        assert!(
            (fy - side).abs() < 0.2 * side,
            "trial {i}: fy {fy} vs {side}"
        );
        assert!(
            (fz + down).abs() < 0.2 * down,
            "trial {i}: fz {fz} vs {down}"
        );
        let drag = w.friction * (fy.abs() + fz.abs());
        assert!(
            (fx - drag).abs() < 0.15 * drag,
            "trial {i}: fx {fx} vs {drag}"
        );
    }
}

/// Scraping: one contact, so the drag is μ N; nothing holds y (its force is
/// noise-sized).
#[test]
fn scrape_strokes_drag_with_mu_times_the_normal_force() {
    let trials = simulate(&params(Task::Scrape));
    let w = ScrapeParams::default();
    for (i, t) in trials.iter().enumerate() {
        let (fx, dx) = mid_stroke(t, "force", "fx");
        let (fy, _) = mid_stroke(t, "force", "fy");
        let (fz, _) = mid_stroke(t, "force", "fz");
        assert!(
            (fz + w.force_levels_n[i]).abs() < 0.2 * w.force_levels_n[i],
            "fz {fz}"
        );
        assert!(
            (fx - w.friction * fz.abs()).abs() < 0.1 * fx,
            "fx {fx} fz {fz}"
        );
        assert!(fy.abs() < 0.5, "fy {fy}");
        assert!(dx.iter().all(|d| *d > 0.8 * w.length_m), "{dx:?}");
    }
}

fn recipe_error(text: &str) -> String {
    let params = PluginParams {
        table_path: vec!["data".into()],
        source: Some(RecipeSource::new("r.toml", text)),
        table: toml::Table::new(),
    };
    SimParams::from_recipe(&params).unwrap_err().to_string()
}

#[test]
fn bad_one_way_parameters_name_key_and_line() {
    let e = recipe_error(
        "[data]\nplugin = \"simulated\"\ntask = \"contour\"\n\n[data.contour]\nfriction = -0.1\n",
    );
    assert!(
        e.contains("r.toml:6") && e.contains("contour.friction"),
        "{e}"
    );
    let e = recipe_error(
        "[data]\nplugin = \"simulated\"\ntask = \"scrape\"\n\n[data.scrape]\nstroke_s = 0.0\n",
    );
    assert!(
        e.contains("r.toml:6") && e.contains("scrape.stroke_s"),
        "{e}"
    );
    let e = recipe_error(
        "[data]\nplugin = \"simulated\"\ntask = \"scrape\"\n\n[data.contour]\nfriction = 0.1\n",
    );
    assert!(
        e.contains("[data.contour]") && e.contains("task = \"contour\""),
        "{e}"
    );
    let e = recipe_error(
        "[data]\nplugin = \"simulated\"\ntask = \"contour\"\n\n[data.contour]\nfricton = 0.1\n",
    );
    assert!(e.contains("r.toml:6") && e.contains("fricton"), "{e}");
}

/// The same seed gives the same bits; the wiping default is untouched by
/// the new tasks (the fingerprint test in simulator.rs holds it).
#[test]
fn one_way_tasks_are_deterministic() {
    for task in [Task::Contour, Task::Scrape] {
        let a = simulate(&params(task));
        let b = simulate(&params(task));
        assert_eq!(a[1].force.columns, b[1].force.columns);
        assert!(a[1].force.columns.iter().flatten().all(|v| v.is_finite()));
    }
}
