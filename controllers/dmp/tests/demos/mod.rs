//! The two 3-D demonstrations (K = 50 basis functions, N = 1000 samples over
//! τ = 1.5 s) timed by `benches/dmp.rs`, taken apart by
//! `examples/dmp_parts.rs` and compared with the code before issue 21 by
//! `tests/tests.rs` (`reference`); the discrete one is also
//! `scripts/bench_movement_primitives.py`'s. Included by `#[path]` in each.
#![allow(dead_code)]

/// Samples per dimension.
pub const N: usize = 1000;
/// Demonstrated duration, s.
pub const TAU: f64 = 1.5;

/// Discrete: a logistic step in x, a minimum-jerk rise in y, a bump in z
/// (row-major, 3 values per sample).
pub fn discrete_demo() -> Vec<f64> {
    let mut v = Vec::with_capacity(3 * N);
    for j in 0..N {
        let p = j as f64 / (N - 1) as f64;
        let s = |p: f64| 1.0 / (1.0 + (-12.0 * (p - 0.5)).exp());
        v.push(0.08 * (s(p) - s(0.0)) / (s(1.0) - s(0.0)));
        v.push(0.3 + 0.2 * (10.0 * p.powi(3) - 15.0 * p.powi(4) + 6.0 * p.powi(5)));
        v.push(-0.05 + 0.03 * (std::f64::consts::PI * p).sin().powi(2) + 0.01 * p);
    }
    v
}

/// Rhythmic: one period of a closed 3-D curve with harmonics 1–3.
pub fn rhythmic_demo() -> Vec<f64> {
    let mut v = Vec::with_capacity(3 * N);
    for j in 0..N {
        let p = std::f64::consts::TAU * j as f64 / (N - 1) as f64;
        v.push(0.4 + 0.1 * p.cos() + 0.015 * (2.0 * p + 0.3).cos());
        v.push(-0.2 + 0.05 * p.sin() + 0.01 * (3.0 * p).sin());
        v.push(0.1 + 0.02 * (2.0 * p).sin());
    }
    v
}
