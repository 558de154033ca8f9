//! Speed of the adaptive frequency oscillator: one `Afo::step` per sample on
//! y(t) = √2 sin(2π·0.8 t) at 1 kHz (the data of `scripts/peer_speed.py`),
//! for M = 1, 5 and 10 harmonics; and the whole segmenter on a 60 s trial.
use std::f64::consts::TAU;
use std::hint::black_box;
use std::time::Duration;

use criterion::{criterion_group, criterion_main, BenchmarkId, Criterion, Throughput};
use taskframe_core::trial::Stream;
use taskframe_core::Trial;
use taskframe_segmenter_afo::{Afo, AfoConfig, AfoParams, AfoSegmenter};

fn signal(n: usize) -> Vec<f64> {
    (0..n)
        .map(|k| 2f64.sqrt() * (TAU * 0.8 * k as f64 * 1e-3).sin())
        .collect()
}

fn step(c: &mut Criterion) {
    let n = 100_000;
    let y = signal(n);
    let mut g = c.benchmark_group("afo_step");
    g.throughput(Throughput::Elements(n as u64));
    g.measurement_time(Duration::from_secs(3));
    g.sample_size(20);
    for m in [1usize, 5, 10] {
        g.bench_with_input(BenchmarkId::new("harmonics", m), &m, |b, &m| {
            let mut cfg = AfoConfig::new(0.7);
            cfg.harmonics = m;
            b.iter(|| {
                let mut afo = Afo::new(cfg);
                let mut acc = 0.0;
                for &v in &y {
                    let o = afo.step(black_box(v), 1e-3);
                    acc += o.phase;
                }
                black_box(acc)
            })
        });
    }
    g.finish();
}

fn segmenter(c: &mut Criterion) {
    // 60 s at 200 Hz, resampled to 1 kHz inside: 60 001 internal samples.
    let mut motion = Stream::with_names(&["x", "y", "z"]);
    let mut force = Stream::with_names(&["fx", "fy", "fz"]);
    for k in 0..=12_000 {
        let t = k as f64 / 200.0;
        motion.push(t, &[0.1 * (TAU * 0.8 * t).sin(), 0.0, 0.0]);
        force.push(t, &[0.0, 0.0, -5.0]);
    }
    let trial = Trial {
        name: "bench".into(),
        title: None,
        source: "bench".into(),
        motion,
        force,
        emg: None,
        bounds: None,
    };
    let mut g = c.benchmark_group("afo_segmenter");
    g.throughput(Throughput::Elements(60_001));
    g.measurement_time(Duration::from_secs(4));
    g.sample_size(10);
    for passes in [1u8, 2] {
        let s = AfoSegmenter::new(AfoParams {
            passes,
            ..AfoParams::default()
        });
        g.bench_with_input(BenchmarkId::new("passes", passes), &passes, |b, _| {
            b.iter(|| black_box(s.analyze_trial(&trial, "x").unwrap().segments.len()))
        });
    }
    g.finish();
}

/// The segmenter at its defaults (signal choice, period, active windows,
/// learning pass, passes, snapping) on 10 minutes of simulated wiping:
/// motion at 100 Hz, a 2.5 s rest after every fifth stroke, durations
/// spread ±30 %.
fn ten_minutes(c: &mut Criterion) {
    use taskframe_core::plugin::Segmenter;
    use taskframe_data_simulated::simulate;
    let sim = taskframe_data_simulated::scenarios::ten_minutes_wiping();
    let trials = simulate(&sim);
    let span = trials[0].common_span();
    eprintln!("afo ten_minutes: {:.0} s of motion", span.1 - span.0);
    let s = AfoSegmenter::new(AfoParams::default());
    let mut g = c.benchmark_group("afo_ten_minutes");
    g.measurement_time(Duration::from_secs(5));
    g.sample_size(10);
    g.bench_function("defaults", |b| {
        b.iter(|| black_box(s.segment(&trials).unwrap()[0].len()))
    });
    g.finish();
}

criterion_group!(benches, step, segmenter, ten_minutes);
criterion_main!(benches);
