//! Prints every figure `afo` reports (segments, quality, rejections,
//! windows, periods, errors; floats in their exact shortest round-trip
//! form) on the simulated data of the tests and benches and on the example
//! recipes, so that two builds can be compared byte for byte:
//!
//! ```text
//! cargo run --release -p taskframe-segmenter-afo --example fingerprint > after.txt
//! diff before.txt after.txt
//! ```
//!
//! `fingerprint repeat N` instead segments the ten-minute bench set N times
//! (for a profiler).
use std::f64::consts::TAU;
use std::path::PathBuf;

use taskframe_core::params::RecipeSource;
use taskframe_core::pipeline::analyze;
use taskframe_core::plugin::Segmenter;
use taskframe_core::trial::Stream;
use taskframe_core::{Recipe, Trial};
use taskframe_data_simulated::scenarios::realistic_segmentation;
use taskframe_data_simulated::{simulate, SimParams, Task};
use taskframe_plugins as _;
use taskframe_segmenter_afo::{AfoParams, AfoSegmenter, StartAt};

fn ten_minutes() -> Vec<Trial> {
    simulate(&taskframe_data_simulated::scenarios::ten_minutes_wiping())
}

fn bench_trial() -> Trial {
    let mut motion = Stream::with_names(&["x", "y", "z"]);
    let mut force = Stream::with_names(&["fx", "fy", "fz"]);
    for k in 0..=12_000 {
        let t = k as f64 / 200.0;
        motion.push(t, &[0.1 * (TAU * 0.8 * t).sin(), 0.0, 0.0]);
        force.push(t, &[0.0, 0.0, -5.0]);
    }
    Trial {
        name: "bench".into(),
        title: None,
        source: "bench".into(),
        motion,
        force,
        emg: None,
        bounds: None,
    }
}

fn report(name: &str, s: &AfoSegmenter, trials: &[Trial]) {
    match s.choose(trials) {
        Ok(c) => println!("{name} choice: {c:?}"),
        Err(e) => println!("{name} choice error: {e}"),
    }
    match s.segment_report(trials) {
        Ok(r) => {
            println!("{name} report: {r:?}");
            println!("{name} json: {}", r.to_json());
        }
        Err(e) => println!("{name} error: {e}"),
    }
}

fn example(name: &str) -> (PathBuf, String) {
    let path = PathBuf::from(env!("CARGO_MANIFEST_DIR"))
        .join("../../examples")
        .join(name);
    let text = std::fs::read_to_string(&path).unwrap();
    (path, text)
}

/// The recipe with its `[segmenter]` table replaced by `afo` (defaults).
fn with_afo(text: &str) -> String {
    let mut out = String::new();
    let mut in_seg = false;
    for line in text.lines() {
        let l = line.trim();
        if l.starts_with('[') {
            in_seg = l == "[segmenter]";
            out.push_str(line);
            out.push('\n');
            if in_seg {
                out.push_str("plugin = \"afo\"\n");
            }
            continue;
        }
        if !in_seg {
            out.push_str(line);
            out.push('\n');
        }
    }
    out
}

fn main() {
    let args: Vec<String> = std::env::args().collect();
    if args.get(1).map(String::as_str) == Some("repeat") {
        let n: usize = args.get(2).and_then(|s| s.parse().ok()).unwrap_or(20);
        let trials = ten_minutes();
        let s = AfoSegmenter::new(AfoParams::default());
        let mut total = 0;
        for _ in 0..n {
            total += s.segment(&trials).unwrap()[0].len();
        }
        println!("{total}");
        return;
    }
    let d = AfoSegmenter::new(AfoParams::default());
    report("ten_minutes", &d, &ten_minutes());
    let bench = bench_trial();
    for passes in [1u8, 2] {
        let s = AfoSegmenter::new(AfoParams {
            passes,
            ..AfoParams::default()
        });
        println!(
            "bench passes {passes}: {:?}",
            s.analyze_trial(&bench, "x").map_err(|e| e.to_string())
        );
    }
    for task in [Task::Wiping, Task::Sawing, Task::Drilling] {
        for seed in [1, 2, 3, 5, 7, 11, 13] {
            let trials = simulate(&realistic_segmentation(task, seed));
            report(&format!("realistic {task:?} {seed}"), &d, &trials);
        }
    }
    for task in [Task::Wiping, Task::Sawing, Task::Drilling, Task::Contour] {
        let trials = simulate(&SimParams {
            task,
            ..SimParams::default()
        });
        report(&format!("default {task:?}"), &d, &trials);
        for (label, p) in [
            (
                "passes 1",
                AfoParams {
                    passes: 1,
                    ..AfoParams::default()
                },
            ),
            (
                "rising",
                AfoParams {
                    start_at: StartAt::Rising,
                    ..AfoParams::default()
                },
            ),
            (
                "minimum no snap",
                AfoParams {
                    start_at: StartAt::Minimum,
                    snap: false,
                    ..AfoParams::default()
                },
            ),
            (
                "signal x",
                AfoParams {
                    signal: Some("x".into()),
                    ..AfoParams::default()
                },
            ),
        ] {
            report(
                &format!("default {task:?} {label}"),
                &AfoSegmenter::new(p),
                &trials,
            );
        }
    }
    for name in [
        "wiping-afo.toml",
        "kinesthetic-wiping.toml",
        "kinesthetic-wiping-ft.toml",
        "wiping.toml",
        "sawing.toml",
        "real-world.toml",
        "drilling.toml",
        "drilling-dtw.toml",
    ] {
        let (path, text) = example(name);
        let text = if text.contains("plugin = \"afo\"") {
            text
        } else {
            with_afo(&text)
        };
        match Recipe::parse(RecipeSource::new(&path, text.as_str())).map(|r| analyze(&r)) {
            Ok(Ok(a)) => println!(
                "example {name}: {:?} segments {} mean {:?}",
                a.segmentation,
                a.phase.segment_count(),
                a.phase.mean_duration
            ),
            Ok(Err(e)) => println!("example {name} error: {e}"),
            Err(e) => println!("example {name} recipe error: {e}"),
        }
    }
}
