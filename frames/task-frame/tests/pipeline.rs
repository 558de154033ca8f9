//! The task-frame stage in the pipeline: examples/real-world.toml against
//! examples/wiping.toml, `given` bit for bit, the report's `task_frames`,
//! `preprocessing` and `warnings`, and the errors.

use taskframe_authority as _;
use taskframe_core::frame::Preprocessing;
use taskframe_core::params::RecipeSource;
use taskframe_core::pipeline::{analyze, analyze_trials, Analysis, AnalysisStages};
use taskframe_core::report::analysis_json;
use taskframe_core::warning::kinds;
use taskframe_core::{Error, Recipe};
use taskframe_data_simulated as _;
use taskframe_dynamics as _;
use taskframe_segmenter_manual as _;
use taskframe_task_frame as _;

fn example(name: &str) -> (std::path::PathBuf, String) {
    let p = std::path::Path::new(env!("CARGO_MANIFEST_DIR"))
        .join("../../examples")
        .join(name);
    let text = std::fs::read_to_string(&p).unwrap();
    (p, text)
}

/// A recipe from an example's text with `edit` applied, kept in the
/// examples folder (so relative paths resolve as in the example).
fn recipe(name: &str, edit: impl Fn(String) -> String) -> Recipe {
    let (p, text) = example(name);
    Recipe::parse(RecipeSource::new(p, edit(text))).unwrap()
}

/// The analysis part of a recipe (no execution tables).
fn analysis_only(text: String) -> String {
    text.split("\n# ---- execution").next().unwrap().to_string()
}

fn decisions(a: &Analysis) -> Vec<(String, String, String)> {
    a.strategy
        .axes
        .iter()
        .map(|(ax, d)| {
            (
                ax.name().to_string(),
                d.controller.as_str().to_string(),
                d.decided_by.as_str().to_string(),
            )
        })
        .collect()
}

#[test]
fn real_world_gives_the_decisions_of_wiping() {
    let wiping = analyze(&recipe("wiping.toml", analysis_only)).unwrap();
    let real = analyze(&recipe("real-world.toml", |t| t)).unwrap();
    assert_eq!(decisions(&real), decisions(&wiping));
    let (sw, sr) = (&wiping.strategy.stiffness, &real.strategy.stiffness);
    assert_eq!(sr.coupled, sw.coupled);
    assert_eq!(sr.variable, sw.variable);
    // The force references are the demonstrated levels within 2 %.
    let offs = |a: &Analysis| match &a.strategy.axes[&taskframe_core::Axis::Z].reference {
        taskframe_core::strategy::Reference::Offset { per_trial, .. } => per_trial.clone(),
        r => panic!("{r:?}"),
    };
    for (r, w) in offs(&real).iter().zip(offs(&wiping)) {
        assert!((r - w).abs() < 0.02 * w.abs(), "{r} vs {w}");
    }
    // Both frames estimated with confidence, nothing to warn about.
    assert_eq!(real.task_frames.len(), 2);
    for f in &real.task_frames {
        let c = f.confidence.unwrap();
        assert!(c.normal_angle_deg < 2.0, "{c:?}");
        assert!(f.reference_orientation.is_some());
    }
    assert!(real.all_warnings().is_empty(), "{:?}", real.all_warnings());
    // The record says what the reader did: sensor frame, bias over the rest.
    for p in &real.preprocessing {
        assert_eq!(p.force_frame, "sensor");
        let b = p.bias.as_ref().unwrap();
        assert_eq!(b.method, "window");
        assert_eq!(b.values.len(), 3);
        assert!(p.task_frame.is_some());
        assert_eq!(p.rotations.len(), 1, "{:?}", p.rotations);
    }
}

#[test]
fn real_world_without_the_estimate_is_wrong_and_warns() {
    let given = analyze(&recipe("real-world.toml", |t| {
        t.replace("plugin = \"estimate\"", "plugin = \"given\"")
    }))
    .unwrap();
    let wiping = analyze(&recipe("wiping.toml", analysis_only)).unwrap();
    assert_ne!(decisions(&given), decisions(&wiping));
    let w = given.all_warnings();
    assert!(
        w.iter()
            .any(|w| w.kind == kinds::TRIAL_SPREAD && w.axis.as_deref() == Some("x")),
        "{w:?}"
    );
}

/// Only the reversal of examples/real-world.toml: the second trial done
/// from the other side of the same surface.
fn reversed_only(plugin: &str) -> Recipe {
    let plugin = plugin.to_string();
    recipe("real-world.toml", move |t| {
        let head = t.split("[data.realism]").next().unwrap().to_string();
        let tail = t.split("[task_frame]").nth(1).unwrap();
        format!(
            "{head}[data.realism]\nreversed_trial = 2\n\n[task_frame]{}",
            tail.replace("plugin = \"estimate\"", &format!("plugin = \"{plugin}\""))
        )
    })
}

#[test]
fn a_trial_done_from_the_other_side_is_named_and_the_estimate_fixes_it() {
    let given = analyze(&reversed_only("given")).unwrap();
    let w = given.all_warnings();
    let rev: Vec<_> = w
        .iter()
        .filter(|w| w.kind == kinds::REVERSED_TRIAL)
        .collect();
    assert!(!rev.is_empty(), "{w:?}");
    assert!(
        rev.iter().all(|w| w.trial.as_deref() == Some("high")),
        "{w:?}"
    );
    assert!(rev.iter().any(|w| w.axis.as_deref() == Some("x")), "{w:?}");
    let wiping = analyze(&recipe("wiping.toml", analysis_only)).unwrap();
    assert_ne!(decisions(&given), decisions(&wiping));
    let est = analyze(&reversed_only("estimate")).unwrap();
    assert_eq!(decisions(&est), decisions(&wiping));
    assert!(est.all_warnings().is_empty(), "{:?}", est.all_warnings());
}

/// `a` and `b` are equal, numbers to 1e-12 (JSON text keeps 17 digits, the
/// last one may round).
fn same_json(a: &serde_json::Value, b: &serde_json::Value) {
    use serde_json::Value::*;
    match (a, b) {
        (Number(x), Number(y)) => {
            let (x, y) = (x.as_f64().unwrap(), y.as_f64().unwrap());
            assert!((x - y).abs() <= 1e-12 * x.abs().max(1.0), "{x} vs {y}");
        }
        (Array(x), Array(y)) => {
            assert_eq!(x.len(), y.len());
            x.iter().zip(y).for_each(|(x, y)| same_json(x, y));
        }
        (Object(x), Object(y)) => {
            assert_eq!(x.keys().collect::<Vec<_>>(), y.keys().collect::<Vec<_>>());
            x.iter().zip(y).for_each(|((_, x), (_, y))| same_json(x, y));
        }
        _ => assert_eq!(a, b),
    }
}

#[test]
fn given_is_bit_for_bit_the_analysis_without_the_stage() {
    let base = analyze(&recipe("wiping.toml", analysis_only)).unwrap();
    let given = analyze(&recipe("wiping.toml", |t| {
        analysis_only(t) + "\n[task_frame]\nplugin = \"given\"\n"
    }))
    .unwrap();
    assert_eq!(given.strategy, base.strategy);
    assert_eq!(given.phase, base.phase);
    assert_eq!(given.trials, base.trials);
    assert!(base.task_frames.is_empty());
    assert_eq!(given.task_frames.len(), 2);
    assert_eq!(given.task_frames[0].plugin, "given");
    let j = analysis_json(&given);
    assert_eq!(
        j["task_frames"]["low"]["rotation"],
        serde_json::json!([1.0, 0.0, 0.0, 0.0])
    );
    assert_eq!(j["axes"], analysis_json(&base)["axes"]);
}

#[test]
fn report_json_has_task_frames_preprocessing_and_warnings() {
    let a = analyze(&recipe("real-world.toml", |t| t)).unwrap();
    let j: serde_json::Value =
        serde_json::from_str(&serde_json::to_string(&analysis_json(&a)).unwrap()).unwrap();
    for (i, name) in ["low", "high"].iter().enumerate() {
        let f = &j["task_frames"][name];
        same_json(
            &f["rotation"],
            &serde_json::json!(a.task_frames[i].transform.rotation),
        );
        assert!(f["normal_angle_deg"].as_f64().unwrap() < 2.0);
        assert!(f["contact_fraction"].as_f64().unwrap() > 0.5);
        // preprocessing round trip: JSON text back to the record.
        let back = Preprocessing::from_json(name, &j["preprocessing"][name]).unwrap();
        same_json(&back.to_json(), &a.preprocessing[i].to_json());
        assert_eq!(back.trial, a.preprocessing[i].trial);
        assert_eq!(back.rotations, a.preprocessing[i].rotations);
        assert_eq!(back.dropped, a.preprocessing[i].dropped);
    }
    assert_eq!(j["warnings"], serde_json::json!([]));
    // The text report shows the frames and the bias.
    let text = taskframe_core::report::analysis_table(&a);
    assert!(text.contains("task frames (recording → task"), "{text}");
    assert!(text.contains("low: estimate R = ["), "{text}");
    assert!(
        text.contains("subtracted (window [0.000, 0.900] s)"),
        "{text}"
    );
}

#[test]
fn emg_cut_off_at_or_above_nyquist_is_an_error_unless_disabled() {
    for (key, line) in [
        ("highpass_hz", "highpass_hz = 500.0"),
        ("lowpass_hz", "lowpass_hz = 700.0"),
    ] {
        let r = recipe("wiping.toml", |t| {
            format!("{}\n[emg]\n{line}\n", analysis_only(t))
        });
        let e = analyze(&r).unwrap_err();
        let Error::Recipe(re) = &e else { panic!("{e}") };
        let p = &re.problems[0];
        assert_eq!(
            p.location.key.as_deref(),
            Some(&*format!("emg.{key}")),
            "{e}"
        );
        assert!(p.location.line.is_some(), "{e}");
        assert!(p.message.contains("Nyquist frequency 500.000 Hz"), "{e}");
        assert!(p.message.contains("sampled at 1000.000 Hz"), "{e}");
        assert!(p.message.contains(&format!("{key} = 0 to disable")), "{e}");
    }
    // Disabled explicitly: no error (and the stiffness still derives).
    let r = recipe("wiping.toml", |t| {
        format!("{}\n[emg]\nhighpass_hz = 0.0\n", analysis_only(t))
    });
    assert!(analyze(&r).is_ok());
}

#[test]
fn a_missing_emg_channel_or_variable_is_a_warning_naming_the_trial() {
    let r = recipe("wiping.toml", analysis_only);
    let stages = AnalysisStages::build(&r).unwrap();
    let mut trials = stages.data.load().unwrap();
    let e = trials[1].emg.as_mut().unwrap();
    let bb = e.stream.names.iter().position(|n| n == "BB").unwrap();
    e.stream.names.remove(bb);
    e.stream.columns.remove(bb);
    e.mvc.remove(bb);
    // A force column only the first trial has.
    let n = trials[0].force.len();
    trials[0].force.names.push("tx".into());
    trials[0].force.columns.push(vec![0.0; n]);
    let a = analyze_trials(&r, &stages, trials).unwrap();
    let w: Vec<_> = a
        .all_warnings()
        .into_iter()
        .filter(|w| w.kind == kinds::MISSING_VARIABLE)
        .collect();
    assert_eq!(w.len(), 2, "{w:?}");
    assert_eq!(w[0].trial.as_deref(), Some("high"));
    assert_eq!(
        w.iter()
            .filter(|w| w.axis.as_deref() == Some("emg.BB"))
            .count(),
        1
    );
    assert!(w.iter().any(|w| w.axis.as_deref() == Some("tx")), "{w:?}");
    assert!(a.phase.var("emg.BB").is_none());
}

#[test]
fn estimate_without_contact_is_an_error_naming_the_trial() {
    let r = recipe("wiping.toml", |t| {
        analysis_only(t) + "\n[task_frame]\nplugin = \"estimate\"\ncontact_force_n = 500.0\n"
    });
    let e = analyze(&r).unwrap_err().to_string();
    assert!(e.contains("task_frame: trial `low`: no contact"), "{e}");
    assert!(e.contains("contact_force_n = 500 N"), "{e}");
    // An out-of-range parameter names its key.
    let e = AnalysisStages::build(&recipe("wiping.toml", |t| {
        analysis_only(t) + "\n[task_frame]\nplugin = \"estimate\"\ncontact_force_n = -1.0\n"
    }))
    .err()
    .unwrap()
    .to_string();
    assert!(e.contains("task_frame.contact_force_n"), "{e}");
    // An unknown plugin lists the registered ones.
    let e = AnalysisStages::build(&recipe("wiping.toml", |t| {
        analysis_only(t) + "\n[task_frame]\nplugin = \"estimat\"\n"
    }))
    .err()
    .unwrap()
    .to_string();
    assert!(e.contains("registered: estimate, given"), "{e}");
    assert!(e.contains("did you mean `estimate`"), "{e}");
}

#[test]
fn both_plugins_are_registered() {
    let names =
        taskframe_core::registry::Registry::<dyn taskframe_core::plugin::TaskFrame>::get().names();
    for (_, n) in taskframe_task_frame::PLUGINS {
        assert!(names.contains(n), "{n} in {names:?}");
    }
}
