//! The bag path against the CSV path, timed alternately in one process
//! (so that both see the same load):
//!
//!     cargo run --release -p taskframe-data-rosbag2 --example bag_vs_csv [-- ROUNDS [DIR]]
//!
//! Per round, in this order: the CSV benchmark set of `taskframe-data-recorded`
//! (2 trials × 5 min, motion and force 100 Hz, 8 EMG channels 1 kHz, 55 MB;
//! `read_trials`), the same two trials written as bags (`read_bag_trials`),
//! and the 10-minute bag of the `read` bench (one trial, 720 000 messages,
//! zstd chunks; `read_bag_trial`). Wall and CPU time (user + system, of the
//! whole process, from `/proc/self/stat`) of each; medians at the end, with
//! the load average before and after. With DIR the data is written there
//! once and kept.

use std::path::{Path, PathBuf};
use std::time::Instant;

#[path = "../../recorded/benches/support/gen.rs"]
mod gen;
#[path = "../benches/support/ten_minutes.rs"]
mod ten_minutes;

fn cpu_seconds() -> f64 {
    let s = std::fs::read_to_string("/proc/self/stat").unwrap_or_default();
    let f: Vec<&str> = s
        .rsplit(')')
        .next()
        .unwrap_or("")
        .split_whitespace()
        .collect();
    let tick = |i: usize| f.get(i).and_then(|x| x.parse::<f64>().ok()).unwrap_or(0.0);
    (tick(11) + tick(12)) / 100.0
}

fn load() -> String {
    std::fs::read_to_string("/proc/loadavg")
        .map(|s| s.split_whitespace().take(3).collect::<Vec<_>>().join(" "))
        .unwrap_or_else(|_| "n/a".into())
}

fn median(v: &mut [f64]) -> f64 {
    v.sort_by(f64::total_cmp);
    v[v.len() / 2]
}

const START_NS: i64 = 1_700_000_000_000_000_000;

/// Trials as `(name, directory)`.
type List = Vec<(String, PathBuf)>;

fn prepare(root: &Path) -> (List, List, PathBuf) {
    let csv_root = root.join("csv");
    let csv: Vec<(String, PathBuf)> = (0..2)
        .map(|i| (format!("trial{i}"), csv_root.join(format!("trial{i}"))))
        .collect();
    if !csv.iter().all(|(_, d)| d.join("emg.csv").exists()) {
        gen::write_data_set(&csv_root, 2, 300);
    }
    let bags: Vec<(String, PathBuf)> = csv
        .iter()
        .map(|(n, _)| (n.clone(), root.join("bags").join(n)))
        .collect();
    if !bags.iter().all(|(_, d)| d.join("trial.toml").exists()) {
        let trials = taskframe_data_recorded::read_trials(&csv, &Default::default()).unwrap();
        for (t, (_, d)) in trials.iter().zip(&bags) {
            std::fs::create_dir_all(d).unwrap();
            taskframe_data_rosbag2::write::write_bag_files(d, t, START_NS).unwrap();
        }
    }
    let bag10 = root.join("bag10");
    if !bag10.join("trial.toml").exists() {
        std::fs::create_dir_all(&bag10).unwrap();
        taskframe_data_rosbag2::write::write_bag_files(&bag10, &ten_minutes::trial("b"), START_NS)
            .unwrap();
    }
    (csv, bags, bag10)
}

fn main() {
    let rounds: usize = std::env::args()
        .nth(1)
        .map_or(11, |s| s.parse().expect("ROUNDS must be a number"));
    let tmp = tempfile::tempdir().expect("temp dir");
    let root = std::env::args()
        .nth(2)
        .map_or_else(|| tmp.path().to_path_buf(), PathBuf::from);
    let (csv, bags, bag10) = prepare(&root);
    let opts = taskframe_data_recorded::ReadOptions::default();
    let names = ["CSV 2 x 5 min", "same as bags", "10-minute bag"];
    let mut wall = vec![Vec::new(); 3];
    let mut cpu = vec![Vec::new(); 3];
    let load_before = load();
    // One warm-up round (page cache), not counted.
    for r in 0..=rounds {
        let mut line = String::new();
        for (i, name) in names.iter().enumerate() {
            let c0 = cpu_seconds();
            let t0 = Instant::now();
            let n = match i {
                0 => taskframe_data_recorded::read_trials(&csv, &opts)
                    .unwrap()
                    .len(),
                1 => taskframe_data_rosbag2::read_bag_trials(&bags)
                    .unwrap()
                    .len(),
                _ => {
                    let t = taskframe_data_rosbag2::read_bag_trial(&bag10, "b", &opts).unwrap();
                    std::hint::black_box(t).emg.map_or(0, |e| e.stream.len())
                }
            };
            let w = t0.elapsed().as_secs_f64() * 1e3;
            let c = (cpu_seconds() - c0) * 1e3;
            std::hint::black_box(n);
            if r > 0 {
                wall[i].push(w);
                cpu[i].push(c);
            }
            line.push_str(&format!("{name}: {w:6.1} ms (CPU {c:5.0})   "));
        }
        println!("{}{line}", if r == 0 { "warm-up " } else { "" });
    }
    println!("load average before: {load_before}; after: {}", load());
    for (i, name) in names.iter().enumerate() {
        // CPU is counted in clock ticks (10 ms): the mean resolves less.
        let mean_cpu = cpu[i].iter().sum::<f64>() / cpu[i].len().max(1) as f64;
        println!(
            "median of {rounds}: {name}: wall {:.1} ms, CPU {:.0} ms (mean {mean_cpu:.1} ms)",
            median(&mut wall[i]),
            median(&mut cpu[i])
        );
    }
}
