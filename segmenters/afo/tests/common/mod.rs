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

/// The emulated hand-guiding schedule of the kinesthetic recording in
/// `tests/data/kinesthetic` (`taskframe fri-emulator` + `taskframe record`
/// on `examples/kinesthetic-wiping.toml` as `apps/taskframe/tests/record.rs`
/// runs it: `rest_s = 1.5`, `ramp_s = 0.5`, `demo_s = 4.5`,
/// `period_s = 1.5`, `amplitude_m = [0.06, 0.04]`, two demonstrations).
/// The guide's clock starts when the client first answers, at robot time
/// `KIN_T0`: the emulator ran 15 550 cycles of 1 ms and ends the session
/// once `t − t0 ≥ total_s = 1.5 + 2 (5.5 + 1.5) = 15.5 s`.
pub const KIN_T0: f64 = 0.050;
/// `rest_s`, `ramp_s`, `demo_s`, `period_s` of that schedule, s.
pub const KIN_SCHEDULE: [f64; 4] = [1.5, 0.5, 4.5, 1.5];

/// The schedule's strokes of demonstration `i` (0-based) in robot time
/// (`robots/kuka-fri-emulator/src/guide.rs`, `Guide::phase`): the
/// ellipse `x_d = a A sin θ`, `y_d = a A_y (1 − cos θ)`, `θ = 2π st/P`
/// from the start pose, `st` from `t0 + rest + i (2 ramp + demo + rest) +
/// ramp`, one stroke per period.
pub fn kinesthetic_strokes(i: usize) -> Vec<[f64; 2]> {
    let [rest, ramp, demo, period] = KIN_SCHEDULE;
    let s0 = KIN_T0 + rest + i as f64 * (2.0 * ramp + demo + rest) + ramp;
    let n = (demo / period).round() as usize;
    (0..n)
        .map(|k| [s0 + k as f64 * period, s0 + (k + 1) as f64 * period])
        .collect()
}

/// The repetitions of demonstration `i` as `afo` cuts them at its default
/// `start_at = "maximum"`: from maximum to maximum of the schedule's
/// commanded `x_d(t) = a(st) A sin(2π st/P)`, `a(st) = min(s(st/P),
/// s((demo − st)/P))` with the smooth step `s(u) = 3u² − 2u³` (the
/// amplitude eased in over the first stroke and out over the last). Its
/// maxima (found on a 0.1 ms grid) are at st ≈ 0.530, 1.875 and 3.331 s:
/// two repetitions per demonstration.
pub fn kinesthetic_truth(i: usize) -> Vec<[f64; 2]> {
    let [rest, ramp, demo, period] = KIN_SCHEDULE;
    let s0 = KIN_T0 + rest + i as f64 * (2.0 * ramp + demo + rest) + ramp;
    let smooth = |u: f64| {
        let u = u.clamp(0.0, 1.0);
        u * u * (3.0 - 2.0 * u)
    };
    let xd =
        |st: f64| smooth(st / period).min(smooth((demo - st) / period)) * (TAU * st / period).sin();
    let h = 1e-4;
    let n = (demo / h).round() as usize;
    let maxima: Vec<f64> = (1..n)
        .map(|k| k as f64 * h)
        .filter(|&st| xd(st) > xd(st - h) && xd(st) >= xd(st + h))
        .map(|st| s0 + st)
        .collect();
    maxima.windows(2).map(|w| [w[0], w[1]]).collect()
}

/// A CSV file of `taskframe record` (a header `t,NAME,…`, then numbers).
fn read_stream(path: &std::path::Path) -> Stream {
    let text = std::fs::read_to_string(path).unwrap_or_else(|e| panic!("{}: {e}", path.display()));
    let mut lines = text.lines();
    let header: Vec<&str> = lines.next().expect("a header").split(',').collect();
    let mut s = Stream::with_names(&header[1..]);
    let mut row = Vec::with_capacity(header.len());
    for (k, line) in lines.enumerate() {
        row.clear();
        row.extend(line.split(',').map(|v| {
            v.parse::<f64>()
                .unwrap_or_else(|e| panic!("{}:{}: {e}", path.display(), k + 2))
        }));
        s.push(row[0], &row[1..]);
    }
    s
}

/// The two trials (`low`, `high`) of the kinesthetic recording in
/// `tests/data/kinesthetic` (written by `taskframe record`; motion `t,x,y,z`
/// of its motion.csv, the orientation columns left out; force.csv as
/// written), with [`kinesthetic_truth`] as their bounds.
pub fn kinesthetic_trials() -> Vec<Trial> {
    let dir = std::path::Path::new(env!("CARGO_MANIFEST_DIR")).join("tests/data/kinesthetic");
    ["low", "high"]
        .iter()
        .enumerate()
        .map(|(i, name)| Trial {
            name: name.to_string(),
            title: None,
            source: dir.join(name),
            motion: read_stream(&dir.join(name).join("motion.csv")),
            force: read_stream(&dir.join(name).join("force.csv")),
            emg: None,
            bounds: Some(kinesthetic_truth(i)),
        })
        .collect()
}
