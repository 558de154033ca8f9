//! One measurement of one row of the performance table, printed as a single
//! number on stdout, for `benches/side_by_side.sh`, which runs it
//! interleaved with the row's peer (criterion's minutes per benchmark are
//! too long to interleave rounds).
//!
//! `taskframe-side-by-side ROW` with ROW one of
//! - `dtw-distance`, `dtw-path`: exact DTW of the two 1000-sample random
//!   walks of `segmenters/dtw/benches/dtw.rs` (squared cost, root, no
//!   band); median of 200 calls, in ms;
//! - `dmp`: discrete DMP, 3-D, K = 50, N = 1000, fit plus 999-step rollout
//!   through the plugin API (`controllers/dmp/benches/dmp.rs`); median of
//!   300 calls, in µs;
//! - `afo`: one `Afo::step` (5 harmonics) on √2 sin(2π·0.8 t) at 1 kHz
//!   (`segmenters/afo/benches/afo.rs`); median over 5 runs of 100 000
//!   samples, ns per sample;
//! - `dynamics`: RNEA + CRBA + Jacobian + Λ of the LWR 4+ at one state
//!   (`robots/model/examples/min_timing.rs`); median of 100 batches of
//!   1000 calls, µs per call;
//! - `sim`: `sim-lwr` at 1 kHz pressing 20 N on the `plane` while sliding
//!   (`robots/sim/examples/sim_speed.rs`), 20 s simulated; real-time
//!   factor (higher is better).
#![forbid(unsafe_code)]

use std::hint::black_box;
use std::time::Instant;

/// Median of the values (sorted in place).
fn median(v: &mut [f64]) -> f64 {
    v.sort_by(f64::total_cmp);
    let n = v.len();
    if n % 2 == 1 {
        v[n / 2]
    } else {
        0.5 * (v[n / 2 - 1] + v[n / 2])
    }
}

/// Median wall time of `reps` calls of `f`, after `reps / 10 + 1` warm-up
/// calls, in seconds.
fn median_time<R>(reps: usize, mut f: impl FnMut() -> R) -> f64 {
    for _ in 0..reps / 10 + 1 {
        black_box(f());
    }
    let mut t: Vec<f64> = (0..reps)
        .map(|_| {
            let t0 = Instant::now();
            black_box(f());
            t0.elapsed().as_secs_f64()
        })
        .collect();
    median(&mut t)
}

/// Random walk of `n` uniform steps in [-0.5, 0.5) (xorshift64), as
/// `walk()` in segmenters/dtw/benches/dtw.rs and benches/peers/dtw.py.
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

fn dtw(path: bool) -> f64 {
    use taskframe_segmenter_dtw::dtw::{distance, warping_path, Options};
    let (x, y) = (walk(1000, 1), walk(1000, 2));
    let o = Options::default();
    1e3 * if path {
        median_time(200, || {
            warping_path(black_box(&x), black_box(&y), &o).unwrap()
        })
    } else {
        median_time(200, || distance(black_box(&x), black_box(&y), &o).unwrap())
    }
}

fn dmp() -> f64 {
    use taskframe_core::primitive::{Demonstration, Primitive};
    use taskframe_dmp::{Dmp, DmpParams};
    const N: usize = 1000;
    const TAU: f64 = 1.5;
    // The demonstration of controllers/dmp/benches/dmp.rs and
    // controllers/dmp/scripts/bench_movement_primitives.py.
    let mut values = Vec::with_capacity(3 * N);
    for j in 0..N {
        let p = j as f64 / (N - 1) as f64;
        let s = |p: f64| 1.0 / (1.0 + (-12.0 * (p - 0.5)).exp());
        values.push(0.08 * (s(p) - s(0.0)) / (s(1.0) - s(0.0)));
        values.push(0.3 + 0.2 * (10.0 * p.powi(3) - 15.0 * p.powi(4) + 6.0 * p.powi(5)));
        values.push(-0.05 + 0.03 * (std::f64::consts::PI * p).sin().powi(2) + 0.01 * p);
    }
    let dmp = Dmp::new(DmpParams::default()).unwrap();
    let dt = TAU / (N - 1) as f64;
    1e6 * median_time(300, || {
        let demo = Demonstration {
            variable: "xyz",
            values: black_box(&values),
            dims: 3,
            duration_s: TAU,
        };
        let fitted = dmp.fit(&demo).unwrap();
        let mut r = dmp.runner(&fitted).unwrap();
        let (mut y, mut yd, mut ydd) = ([0.0; 3], [0.0; 3], [0.0; 3]);
        for _ in 0..N - 1 {
            r.step(dt, &mut y, &mut yd, &mut ydd).unwrap();
        }
        y[0]
    })
}

fn afo() -> f64 {
    use taskframe_segmenter_afo::{Afo, AfoConfig};
    let n = 100_000;
    let y: Vec<f64> = (0..n)
        .map(|k| 2f64.sqrt() * (std::f64::consts::TAU * 0.8 * k as f64 * 1e-3).sin())
        .collect();
    let mut cfg = AfoConfig::new(0.7);
    cfg.harmonics = 5;
    1e9 * median_time(5, || {
        let mut a = Afo::new(cfg);
        let mut acc = 0.0;
        for &v in &y {
            acc += a.step(black_box(v), 1e-3).phase;
        }
        acc
    }) / n as f64
}

fn dynamics() -> f64 {
    use nalgebra::{Matrix6, SMatrix, SVector};
    use taskframe_robot_model::{cartesian_inertia, lwr4plus, Chain7, LambdaDamping};
    let mut chain: Chain7 = lwr4plus().fixed().unwrap();
    // The state of robots/model/scripts/bench_pinocchio.py.
    let q = SVector::<f64, 7>::from_column_slice(&[0.4, -0.7, 0.3, 1.4, -0.6, 0.9, 0.2]);
    let qd = SVector::<f64, 7>::from_column_slice(&[0.5, -0.2, 0.9, -1.0, 0.3, 0.8, -0.4]);
    let qdd = SVector::<f64, 7>::from_column_slice(&[1.0, -2.0, 0.5, 0.3, -1.1, 2.2, 0.9]);
    let mut tau = SVector::<f64, 7>::zeros();
    let mut m = SMatrix::<f64, 7, 7>::zeros();
    let mut j = SMatrix::<f64, 6, 7>::zeros();
    let mut lam = Matrix6::<f64>::zeros();
    let d = LambdaDamping::default();
    1e6 * median_time(100, || {
        for _ in 0..1000 {
            chain.rnea(black_box(&q), black_box(&qd), black_box(&qdd), &mut tau);
            chain.mass_matrix(black_box(&q), &mut m);
            chain.jacobian(black_box(&q), &mut j);
            cartesian_inertia(&m, &j, &d, &mut lam).unwrap();
        }
        lam[(0, 0)]
    }) / 1000.0
}

fn sim() -> f64 {
    let seconds = 20u64;
    let (wall, fz) = taskframe_robot_sim::speed::pressing_scene(seconds);
    black_box(fz);
    seconds as f64 / wall
}

fn main() {
    let row = std::env::args().nth(1).unwrap_or_default();
    let v = match row.as_str() {
        "dtw-distance" => dtw(false),
        "dtw-path" => dtw(true),
        "dmp" => dmp(),
        "afo" => afo(),
        "dynamics" => dynamics(),
        "sim" => sim(),
        _ => {
            eprintln!(
                "usage: taskframe-side-by-side ROW, ROW one of dtw-distance dtw-path dmp afo dynamics sim (got `{row}`)"
            );
            std::process::exit(2);
        }
    };
    println!("{v:.4}");
}
