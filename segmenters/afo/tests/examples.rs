//! End to end: the periodic example demonstrations (simulated wiping and
//! sawing) give the same labels with `afo` as with `manual` segmentation.

use std::path::PathBuf;

use taskframe_core::params::RecipeSource;
use taskframe_core::pipeline::analyze;
use taskframe_core::Recipe;
use taskframe_plugins as _;

fn example(name: &str) -> (PathBuf, String) {
    let path = PathBuf::from(env!("CARGO_MANIFEST_DIR"))
        .join("../../examples")
        .join(name);
    let text = std::fs::read_to_string(&path).unwrap();
    (path, text)
}

/// The recipe with its `[segmenter]` table replaced by `afo` (defaults).
fn with_afo(text: &str) -> String {
    with_segmenter(text, "afo")
}

/// The recipe with its `[segmenter]` table replaced by `plugin` (defaults).
fn with_segmenter(text: &str, plugin: &str) -> String {
    let mut out = String::new();
    let mut in_seg = false;
    for line in text.lines() {
        let l = line.trim();
        if l.starts_with('[') {
            in_seg = l == "[segmenter]";
            out.push_str(line);
            out.push('\n');
            if in_seg {
                out.push_str(&format!("plugin = \"{plugin}\"\n"));
            }
            continue;
        }
        if !in_seg {
            out.push_str(line);
            out.push('\n');
        }
    }
    assert!(
        out.contains(&format!("plugin = \"{plugin}\"")),
        "no [segmenter] table"
    );
    out
}

fn labels(path: &PathBuf, text: &str) -> (Vec<String>, String, usize, f64) {
    let recipe = Recipe::parse(RecipeSource::new(path, text)).unwrap();
    let a = analyze(&recipe).unwrap();
    let axes = a
        .strategy
        .axes
        .iter()
        .map(|(axis, d)| format!("{axis}: {:?}", d.controller))
        .collect();
    let stiff = format!(
        "coupled {} to {:?}",
        a.strategy.stiffness.coupled, a.strategy.stiffness.variable
    );
    (axes, stiff, a.phase.segment_count(), a.phase.mean_duration)
}

#[test]
fn periodic_examples_give_the_same_labels_with_afo_as_with_manual() {
    for name in ["wiping.toml", "sawing.toml"] {
        let (path, text) = example(name);
        let (manual, manual_k, n_manual, d_manual) = labels(&path, &text);
        let afo_text = with_afo(&text);
        let (afo, afo_k, n_afo, d_afo) = labels(&path, &afo_text);
        eprintln!("{name}: manual {n_manual} segments {manual:?} {manual_k}; afo {n_afo} segments {afo:?} {afo_k}");
        assert_eq!(afo, manual, "{name}");
        assert_eq!(afo_k, manual_k, "{name}");
        // afo finds (nearly) all the strokes: at most one cycle per trial lost.
        assert!(
            n_afo + 2 >= n_manual && n_afo > 0,
            "{name}: {n_afo} vs {n_manual}"
        );
        // ... of the same mean duration (whatever feature the bounds start at).
        assert!(
            (d_afo / d_manual - 1.0).abs() < 0.02,
            "{name}: {d_afo} vs {d_manual}"
        );
    }
}

/// `examples/real-world.toml` (tilted surfaces, a reversed trial, sensor
/// frame, bias, tool weight, rest, approach and retreat; task frame
/// estimated) segmented by `plugin` at its defaults: its decisions against
/// those of the manual (ground-truth) segmentation.
fn real_world_with(plugin: &str) {
    let (path, text) = example("real-world.toml");
    let (manual, manual_k, n_manual, _) = labels(&path, &text);
    let (auto, auto_k, n_auto, _) = labels(&path, &with_segmenter(&text, plugin));
    eprintln!("real-world {plugin}: {n_auto} segments (manual {n_manual}) {auto:?} {auto_k}");
    assert_eq!(auto, manual, "{plugin}");
    assert_eq!(auto_k, manual_k, "{plugin}");
    assert!(n_auto + 4 >= n_manual, "{plugin}: {n_auto} vs {n_manual}");
}

#[test]
fn real_world_example_gives_the_manual_decisions_with_afo() {
    real_world_with("afo");
}

#[test]
fn real_world_example_gives_the_manual_decisions_with_dtw() {
    real_world_with("dtw");
}
