//! Shared helpers of the integration tests.
// Synthetic trials for the tests.
#![allow(dead_code)]

use std::f64::consts::TAU;
use std::path::PathBuf;

use taskframe_core::trial::Stream;
use taskframe_core::Trial;

/// A deterministic uniform generator (xorshift*), values in [-0.5, 0.5).
pub struct Rng(pub u64);
impl Rng {
    /// Uniform in [-0.5, 0.5).
    pub fn uniform(&mut self) -> f64 {
        self.0 ^= self.0 >> 12;
        self.0 ^= self.0 << 25;
        self.0 ^= self.0 >> 27;
        let v = self.0.wrapping_mul(0x2545_F491_4F6C_DD1D);
        (v >> 11) as f64 / (1u64 << 53) as f64 - 0.5
    }
    /// Approximately normal (sum of 4 uniforms), unit variance.
    pub fn normal(&mut self) -> f64 {
        (self.uniform() + self.uniform() + self.uniform() + self.uniform()) * 3f64.sqrt()
    }
}

/// Ground truth phase θ(t) of `f(t) = f0 (1 + d sin(2π t / td))`:
/// θ(t) = 2π f0 (t − d td/(2π) (cos(2π t/td) − 1)).
pub fn drift_phase(t: f64, f0: f64, d: f64, td: f64) -> f64 {
    TAU * f0 * (t - d * td / TAU * ((TAU * t / td).cos() - 1.0))
}

/// Times where a phase function crosses multiples of 2π (bisection).
pub fn phase_wraps(theta: impl Fn(f64) -> f64, t0: f64, t1: f64, offset: f64) -> Vec<f64> {
    let dt = 1e-3;
    let mut out = Vec::new();
    let mut t = t0;
    let cyc = |t: f64| ((theta(t) - offset) / TAU).floor();
    while t < t1 {
        let t2 = (t + dt).min(t1);
        if cyc(t2) > cyc(t) {
            let (mut a, mut b) = (t, t2);
            for _ in 0..60 {
                let m = 0.5 * (a + b);
                if cyc(m) > cyc(t) {
                    b = m
                } else {
                    a = m
                }
            }
            out.push(0.5 * (a + b));
        }
        t = t2;
    }
    out
}

/// A trial whose `x` is `y(t)` sampled at `times`; y and z are small
/// fixed sines, forces small constants.
pub fn trial(name: &str, times: &[f64], mut y: impl FnMut(f64) -> f64) -> Trial {
    let mut motion = Stream::with_names(&["x", "y", "z"]);
    let mut force = Stream::with_names(&["fx", "fy", "fz"]);
    for &t in times {
        motion.push(t, &[y(t), 0.001 * (0.3 * t).sin(), 0.002 * (0.2 * t).cos()]);
        force.push(t, &[0.1, 0.2, -5.0 + 0.01 * (0.1 * t).sin()]);
    }
    Trial {
        name: name.to_string(),
        title: None,
        source: PathBuf::from(format!("/data/{name}")),
        motion,
        force,
        emg: None,
        bounds: None,
    }
}

/// Uniform clock at `rate` Hz over `[0, dur]`.
pub fn clock(rate: f64, dur: f64) -> Vec<f64> {
    let n = (dur * rate).round() as usize + 1;
    (0..n).map(|k| k as f64 / rate).collect()
}

/// Error of each found start against the nearest true start, in periods
/// (true period = distance to the next true start).
pub fn start_errors(found: &[f64], truth: &[f64]) -> Vec<f64> {
    found
        .iter()
        .map(|&s| {
            let k = truth
                .iter()
                .enumerate()
                .min_by(|a, b| (a.1 - s).abs().total_cmp(&(b.1 - s).abs()))
                .unwrap()
                .0;
            let period = if k + 1 < truth.len() {
                truth[k + 1] - truth[k]
            } else {
                truth[k] - truth[k - 1]
            };
            (s - truth[k]).abs() / period
        })
        .collect()
}
