//! Benchmark of the `recorded` data source on the data set: two
//! trials of 5 minutes each, motion and force at 100 Hz, 8 EMG channels at
//! 1 kHz (about 55 MB of CSV), generated into a temp dir at start.
//!
//! `cargo bench -p taskframe-data-recorded --bench parse`

use std::fmt::Write as _;
use std::hint::black_box;
use std::path::{Path, PathBuf};
use std::time::Duration;

use criterion::{criterion_group, criterion_main, Criterion};
use taskframe_data_recorded::csv::Csv;
use taskframe_data_recorded::{read_trials, ReadOptions};

const MUSCLES: [&str; 8] = ["PM", "LD", "AD", "PD", "BB", "TB", "FC", "EC"];

/// A deterministic pseudo-random sequence in [-1, 1) (xorshift64*).
struct Rng(u64);
impl Rng {
    fn next(&mut self) -> f64 {
        self.0 ^= self.0 >> 12;
        self.0 ^= self.0 << 25;
        self.0 ^= self.0 >> 27;
        let x = self.0.wrapping_mul(0x2545_F491_4F6C_DD1D);
        (x >> 11) as f64 / (1u64 << 52) as f64 - 1.0
    }
}

/// Writes one trial of `seconds` s; returns its size in bytes.
fn write_trial(dir: &Path, seconds: usize, seed: u64) -> usize {
    std::fs::create_dir_all(dir).unwrap();
    let mut rng = Rng(seed | 1);
    let mut size = 0;
    let mut put = |name: &str, s: String| {
        size += s.len();
        std::fs::write(dir.join(name), s).unwrap();
    };
    let n = seconds * 100;
    let mut motion = String::from("t,x,y,z\n");
    let mut force = String::from("t,fx,fy,fz\n");
    for k in 0..n {
        let t = k as f64 * 0.01 + 0.002 * rng.next().abs();
        let w = t * std::f64::consts::TAU / 1.3;
        let _ = writeln!(
            motion,
            "{t:.4},{:.6},{:.6},{:.6}",
            0.1 * w.sin() + 1e-4 * rng.next(),
            0.05 * w.cos() + 1e-4 * rng.next(),
            0.3 + 1e-4 * rng.next()
        );
        let _ = writeln!(
            force,
            "{t:.4},{:.5},{:.5},{:.5}",
            2.0 * w.cos() + 0.1 * rng.next(),
            1.0 * w.sin() + 0.1 * rng.next(),
            -16.2 + 0.3 * rng.next()
        );
    }
    let mut emg = String::from("t,");
    emg.push_str(&MUSCLES.join(","));
    emg.push('\n');
    for k in 0..seconds * 1000 {
        let _ = write!(emg, "{:.3}", k as f64 * 1e-3);
        for _ in 0..MUSCLES.len() {
            let _ = write!(emg, ",{:.6}", 0.2 * rng.next());
        }
        emg.push('\n');
    }
    put("motion.csv", motion);
    put("force.csv", force);
    put("emg.csv", emg);
    let mvc: Vec<String> = MUSCLES.iter().map(|m| format!("{m} = 0.3")).collect();
    put(
        "trial.toml",
        format!(
            "name = \"bench\"\n[emg]\nkind = \"raw\"\nmvc = {{ {} }}\n[segments]\nbounds = [[1.0, 2.3], [2.3, 3.6]]\n",
            mvc.join(", ")
        ),
    );
    size
}

fn bench(c: &mut Criterion) {
    let tmp = tempfile::tempdir().unwrap();
    let mut total = 0;
    let trials: Vec<(String, PathBuf)> = (0..2)
        .map(|i| {
            let d = tmp.path().join(format!("trial{i}"));
            total += write_trial(&d, 300, 7 + i as u64);
            (format!("trial{i}"), d)
        })
        .collect();
    eprintln!(
        "data set: 2 trials, {:.1} MB of CSV in {}",
        total as f64 / 1e6,
        tmp.path().display()
    );
    let mut g = c.benchmark_group("recorded");
    g.sample_size(20).measurement_time(Duration::from_secs(6));
    let opts = ReadOptions::default();
    g.bench_function("load 2 trials x 5 min (55 MB)", |b| {
        b.iter(|| black_box(read_trials(&trials, &opts).unwrap()))
    });
    let one_thread = ReadOptions {
        threads: 1,
        ..Default::default()
    };
    g.bench_function("load 2 trials, 1 thread per file", |b| {
        b.iter(|| black_box(read_trials(&trials, &one_thread).unwrap()))
    });
    let emg = std::fs::read(trials[0].1.join("emg.csv")).unwrap();
    let path = trials[0].1.join("emg.csv");
    g.bench_function("parse one emg.csv (27 MB) single thread", |b| {
        b.iter(|| {
            let csv = Csv::new(&emg, &path).unwrap();
            let cols: Vec<usize> = (0..csv.header().len()).collect();
            black_box(csv.parse(&cols, 1).unwrap())
        })
    });
    g.finish();
}

criterion_group!(benches, bench);
criterion_main!(benches);
