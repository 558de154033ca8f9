//! Benchmark of the `recorded` data source on the data set: two
//! trials of 5 minutes each, motion and force at 100 Hz, 8 EMG channels at
//! 1 kHz (about 55 MB of CSV), generated into a temp dir at start.
//!
//! `cargo bench -p taskframe-data-recorded --bench parse`

use std::hint::black_box;
use std::time::Duration;

#[path = "support/gen.rs"]
mod gen;

use criterion::{criterion_group, criterion_main, Criterion};
use taskframe_data_recorded::csv::Csv;
use taskframe_data_recorded::{read_trials, ReadOptions};

fn bench(c: &mut Criterion) {
    let tmp = tempfile::tempdir().unwrap();
    let (trials, total) = gen::write_data_set(tmp.path(), 2, 300);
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
