//! Shared helpers of the integration tests.
// Synthetic trials for the tests.
#![allow(dead_code)]

use std::f64::consts::TAU;
use std::path::PathBuf;

use taskframe_core::segmentation::{check_segments, TrialSegmentation};
use taskframe_core::trial::Stream;
use taskframe_core::Trial;
use taskframe_data_simulated::scenarios::score_segments;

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

/// How one trial's segmentation compares with the simulator's true
/// repetitions ([`score_trial`]).
#[derive(Debug, Clone, PartialEq)]
pub struct Score {
    /// Every violation found, each naming the trial.
    pub problems: Vec<String>,
    /// True repetitions matched by a segment.
    pub found: usize,
    /// True repetitions.
    pub total: usize,
    /// Worst end error of a matched segment, as a fraction of its
    /// repetition's duration.
    pub worst: f64,
}

/// Scores the segmentation `r` of trial `t` against its true repetitions
/// (`t.bounds`). Problems: the segments break the segmenter contract
/// (`check_segments`: inside the recording, in time order, no overlap); a
/// segment matches no repetition or a second one on a repetition, or has an
/// end further than `tol` of the repetition's duration (`score_segments`,
/// with `tol` next to a rest too); a repetition is not found; a segment
/// lies outside every active window; a quality figure is not finite; there
/// is no active window.
pub fn score_trial(name: &str, t: &Trial, r: &TrialSegmentation, tol: f64) -> Score {
    let mut problems = Vec::new();
    let (a, b) = t.common_span();
    if let Err(e) = check_segments(&r.segments, a, b) {
        problems.push(format!("{name}: {e}"));
    }
    let segs: Vec<[f64; 2]> = r.segments.iter().map(|s| [s.start, s.end]).collect();
    let truth = t.bounds.as_deref().unwrap_or(&[]);
    let (bad, found, worst) = score_segments(name, &segs, truth, tol, tol);
    problems.extend(bad);
    if found < truth.len() {
        problems.push(format!("{name}: only {found} of {} found", truth.len()));
    }
    if r.active.is_empty() {
        problems.push(format!("{name}: no active window"));
    }
    for s in &r.segments {
        if !r.active.iter().any(|w| s.start >= w[0] && s.end <= w[1]) {
            problems.push(format!(
                "{name}: {s:?} outside the active windows {:?}",
                r.active
            ));
        }
    }
    if !r.quality.iter().all(|q| q.is_finite()) {
        problems.push(format!("{name}: a quality figure is not finite"));
    }
    Score {
        problems,
        found,
        total: truth.len(),
        worst,
    }
}
