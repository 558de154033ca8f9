//! Wall and CPU time and page faults of each stage of `taskframe analyze`
//! run in-process on the 10-minute data set (2 trials × 5 min, 55 MB of
//! CSV; `benches/support/gen.rs`): `cargo run --release -p
//! taskframe-data-recorded --example analyze_time [-- RUNS [DIR]]`.
//! With DIR the data set and its `recipe.toml` are written there (or used
//! as they are, if `DIR/recipe.toml` exists). Prints per stage the median
//! and range over RUNS (default 11) runs, and the minor page faults and
//! CPU time of the process per run (Linux `/proc/self/stat`).
//!
//! The stages: `load` (the `recorded` data source), `analysis` (task
//! frame where configured, segmentation, phase normalisation with the EMG
//! envelope, derivation: `pipeline::analyze_loaded`).

#[path = "../benches/support/gen.rs"]
mod gen;

use taskframe_core::{pipeline, Recipe};

/// (minor faults, CPU seconds) of this process so far.
fn usage() -> (u64, f64) {
    let s = std::fs::read_to_string("/proc/self/stat").unwrap_or_default();
    let f: Vec<&str> = s
        .rsplit(')')
        .next()
        .unwrap_or("")
        .split_whitespace()
        .collect();
    let num = |i: usize| f.get(i).and_then(|v| v.parse::<f64>().ok()).unwrap_or(0.0);
    (num(7) as u64, (num(11) + num(12)) / 100.0)
}

fn median(v: &mut [f64]) -> f64 {
    v.sort_by(f64::total_cmp);
    let n = v.len();
    if n % 2 == 1 {
        v[n / 2]
    } else {
        (v[n / 2 - 1] + v[n / 2]) / 2.0
    }
}

fn main() {
    let runs: usize = std::env::args()
        .nth(1)
        .map_or(11, |s| s.parse().expect("RUNS must be a number"));
    let tmp = tempfile::tempdir().expect("temp dir");
    let root = match std::env::args().nth(2) {
        Some(dir) => std::path::PathBuf::from(dir),
        None => tmp.path().to_path_buf(),
    };
    let recipe_path = root.join("recipe.toml");
    if !recipe_path.is_file() {
        gen::write_data_set(&root, 2, 300);
        std::fs::write(
            &recipe_path,
            "name = \"bench\"\n\n[data]\nplugin = \"recorded\"\ntrials = [\"trial0\", \"trial1\"]\n\n[segmenter]\nplugin = \"manual\"\n",
        )
        .expect("write recipe");
    }
    // Keep the plugin crates linked (their `inventory` registrations).
    std::hint::black_box((
        taskframe_data_recorded::PLUGINS,
        taskframe_authority::PLUGINS,
        taskframe_dynamics::PLUGINS,
    ));
    std::hint::black_box(taskframe_segmenter_manual::Manual);
    let recipe = Recipe::load(&recipe_path).expect("recipe");
    let stages = pipeline::AnalysisStages::build(&recipe).expect("stages");
    let (mut load, mut analysis, mut total) = (Vec::new(), Vec::new(), Vec::new());
    let (f0, c0) = usage();
    for _ in 0..runs {
        let t0 = std::time::Instant::now();
        let (trials, pre) = stages.data.load_with_record().expect("load");
        let t1 = std::time::Instant::now();
        let a = pipeline::analyze_loaded(&recipe, &stages, trials, pre).expect("analysis");
        let t2 = std::time::Instant::now();
        std::hint::black_box(&a);
        drop(a);
        load.push((t1 - t0).as_secs_f64() * 1e3);
        analysis.push((t2 - t1).as_secs_f64() * 1e3);
        total.push((t2 - t0).as_secs_f64() * 1e3);
    }
    let (f1, c1) = usage();
    let show = |name: &str, v: &mut Vec<f64>| {
        let m = median(v);
        println!(
            "{name:>9}: median {m:6.1} ms [{:.1}, {:.1}]",
            v[0],
            v[v.len() - 1]
        );
    };
    println!("{runs} runs of {}", recipe_path.display());
    show("load", &mut load);
    show("analysis", &mut analysis);
    show("total", &mut total);
    println!(
        "per run: {:.0} minor page faults, {:.1} ms CPU",
        (f1 - f0) as f64 / runs as f64,
        (c1 - c0) * 1e3 / runs as f64
    );
}
