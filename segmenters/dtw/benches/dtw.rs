//! DTW speed: exact 1000 × 1000 distance and path, banded DTW for several
//! radii, SPRING per stream sample. Same data as
//! `scripts/bench_dtaidistance.py` (random walks from a fixed xorshift
//! generator, written there and here identically).
//!
//! `cargo bench -p taskframe-segmenter-dtw --bench dtw`

use std::hint::black_box;
use std::time::Duration;

use criterion::{criterion_group, criterion_main, BenchmarkId, Criterion};
use taskframe_segmenter_dtw::dtw::{
    distance, distance_nd_at, warping_path, warping_path_nd_at, Cost, Options, Series,
};
use taskframe_segmenter_dtw::simd::Level;
use taskframe_segmenter_dtw::spring::{Spring, SpringOptions};

/// Random walk of `n` steps uniform in [-0.5, 0.5) (xorshift64, seed),
/// identical to `walk()` in scripts/bench_dtaidistance.py.
fn walk(n: usize, mut s: u64) -> Vec<f64> {
    let mut v = 0.0;
    (0..n)
        .map(|_| {
            s ^= s << 13;
            s ^= s >> 7;
            s ^= s << 17;
            v += (s >> 11) as f64 / (1u64 << 53) as f64 - 0.5;
            v
        })
        .collect()
}

fn bench(c: &mut Criterion) {
    let x = walk(1000, 1);
    let y = walk(1000, 2);
    let mut g = c.benchmark_group("dtw_1000");
    g.sample_size(30).measurement_time(Duration::from_secs(3));
    g.warm_up_time(Duration::from_secs(1));
    g.bench_function("distance", |b| {
        b.iter(|| distance(black_box(&x), black_box(&y), &Options::default()).unwrap())
    });
    g.bench_function("distance_absolute_raw", |b| {
        b.iter(|| distance(black_box(&x), black_box(&y), &Options::raw(Cost::Absolute)).unwrap())
    });
    g.bench_function("path", |b| {
        b.iter(|| warping_path(black_box(&x), black_box(&y), &Options::default()).unwrap())
    });
    g.finish();

    // Each instruction-set level the CPU has, forced (src/simd.rs; the
    // default above takes the best one).
    let mut g = c.benchmark_group("dtw_1000_levels");
    g.sample_size(30).measurement_time(Duration::from_secs(2));
    g.warm_up_time(Duration::from_millis(500));
    let (xs, ys) = (Series::new(&x, 1).unwrap(), Series::new(&y, 1).unwrap());
    for level in Level::available() {
        g.bench_function(format!("distance_{}", level.name()), |b| {
            b.iter(|| distance_nd_at(level, black_box(xs), black_box(ys), &Options::default()))
        });
        g.bench_function(format!("path_{}", level.name()), |b| {
            b.iter(|| warping_path_nd_at(level, black_box(xs), black_box(ys), &Options::default()))
        });
    }
    g.finish();

    let mut g = c.benchmark_group("dtw_1000_band");
    g.sample_size(30).measurement_time(Duration::from_secs(2));
    g.warm_up_time(Duration::from_millis(500));
    for r in [10usize, 50, 100, 200, 500] {
        let o = Options::default().with_band(r);
        g.bench_with_input(BenchmarkId::new("distance", r), &r, |b, _| {
            b.iter(|| distance(black_box(&x), black_box(&y), &o).unwrap())
        });
        g.bench_with_input(BenchmarkId::new("path", r), &r, |b, _| {
            b.iter(|| warping_path(black_box(&x), black_box(&y), &o).unwrap())
        });
    }
    g.finish();

    // Band scaling at n = 10 000: time ~ n·r, not n².
    let xl = walk(10_000, 3);
    let yl = walk(10_000, 4);
    let mut g = c.benchmark_group("dtw_10000_band");
    g.sample_size(10).measurement_time(Duration::from_secs(2));
    g.warm_up_time(Duration::from_millis(500));
    for r in [10usize, 100] {
        let o = Options::default().with_band(r);
        g.bench_with_input(BenchmarkId::new("distance", r), &r, |b, _| {
            b.iter(|| distance(black_box(&xl), black_box(&yl), &o).unwrap())
        });
    }
    g.finish();

    // SPRING: one stream sample against a 300-sample, 3-channel template.
    let tpl: Vec<f64> = walk(900, 5);
    let stream: Vec<f64> = walk(30_000, 6);
    let mut g = c.benchmark_group("spring");
    g.sample_size(10).measurement_time(Duration::from_secs(2));
    g.warm_up_time(Duration::from_millis(500));
    g.bench_function("m300_d3_10000_samples", |b| {
        b.iter(|| {
            let mut sp = Spring::new(
                Series::new(&tpl, 3).unwrap(),
                SpringOptions {
                    threshold: 1.0,
                    cost: Cost::Squared,
                    band: None,
                    min_len: 150,
                    max_len: 600,
                },
            );
            let mut n = 0;
            for s in stream.chunks_exact(3) {
                n += usize::from(sp.push(s).is_some());
            }
            n
        })
    });
    g.finish();
}

/// The segmenter at its defaults, template discovery included, on 10
/// minutes of simulated drilling (motion at 100 Hz, force at 500 Hz,
/// durations spread ±30 %).
fn ten_minutes(c: &mut Criterion) {
    use taskframe_core::plugin::Segmenter;
    use taskframe_data_simulated::simulate;
    use taskframe_segmenter_dtw::segmenter::{DtwParams, DtwSegmenter};
    let sim = taskframe_data_simulated::scenarios::ten_minutes_drilling();
    let trials = simulate(&sim);
    let span = trials[0].common_span();
    eprintln!("dtw ten_minutes: {:.0} s of recording", span.1 - span.0);
    let s = DtwSegmenter::new(DtwParams::default()).unwrap();
    let mut g = c.benchmark_group("dtw_ten_minutes");
    g.measurement_time(std::time::Duration::from_secs(5));
    g.sample_size(10);
    g.bench_function("defaults", |b| {
        b.iter(|| std::hint::black_box(s.segment(&trials).unwrap()[0].len()))
    });
    g.finish();
}

criterion_group!(benches, bench, ten_minutes);
criterion_main!(benches);
