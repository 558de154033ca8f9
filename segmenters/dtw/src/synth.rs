//! Synthetic drilling-like recordings with known repetition bounds, for
//! the tests, the benchmarks and the alignment experiment of
//! docs/segmentation-dtw.md.
//!
//! One repetition: **push** (force `fz` rises as `F·sin(π/2·τ/P)`, the tool
//! moves `a` into the part), **hold** (drilling: `fz ≈ F` with a small
//! ripple, the tool advances by `depth` at constant speed), **release**
//! (`fz = F·cos(π/2·τ/R)`, the tool retracts to its start); then a **rest**
//! with `fz = 0`. Push, hold and release durations are each scaled by an
//! independent factor uniform in `[1 − v, 1 + v]` (default v = 15 %), the
//! force level per repetition by `[0.9, 1.1]`, rests are uniform in
//! `rest_s`. `x`, `y` hold still; `fx`, `fy` are 5 % side loads of `fz`;
//! every channel has white noise. Motion and force have their own clocks.

use taskframe_core::trial::Stream;
use taskframe_core::Trial;

/// Parameters of [`drilling`].
#[derive(Debug, Clone, PartialEq)]
pub struct DrillingSpec {
    /// Number of repetitions.
    pub reps: usize,
    /// Nominal push, hold and release durations, s.
    pub phases_s: [f64; 3],
    /// Relative variability of each phase duration (0.15 = ±15 %).
    pub variability: f64,
    /// Rest duration range between repetitions (and before the first), s.
    pub rest_s: [f64; 2],
    /// Nominal force level F, N.
    pub force_n: f64,
    /// Contact approach `a` and drilling depth per repetition, m.
    pub approach_m: f64,
    /// Drilling depth during the hold, m.
    pub depth_m: f64,
    /// Force noise standard deviation, N.
    pub force_noise: f64,
    /// Position noise standard deviation, m.
    pub motion_noise: f64,
    /// Motion and force sample rates, Hz.
    pub rates_hz: [f64; 2],
    /// Random seed.
    pub seed: u64,
}

impl Default for DrillingSpec {
    fn default() -> Self {
        DrillingSpec {
            reps: 8,
            phases_s: [0.5, 1.0, 0.4],
            variability: 0.15,
            rest_s: [0.8, 1.6],
            force_n: 20.0,
            approach_m: 0.004,
            depth_m: 0.01,
            force_noise: 0.3,
            motion_noise: 2e-4,
            rates_hz: [120.0, 500.0],
            seed: 1,
        }
    }
}

/// Deterministic xorshift64* generator (uniform and Gaussian samples).
#[derive(Debug, Clone)]
pub struct Rng(u64);

impl Rng {
    /// A generator from `seed` (0 is mapped to a fixed non-zero state).
    pub fn new(seed: u64) -> Self {
        Rng(seed.wrapping_mul(0x9E37_79B9_7F4A_7C15) | 1)
    }
    /// Uniform in [0, 1).
    pub fn uniform(&mut self) -> f64 {
        self.0 ^= self.0 >> 12;
        self.0 ^= self.0 << 25;
        self.0 ^= self.0 >> 27;
        (self.0.wrapping_mul(0x2545_F491_4F6C_DD1D) >> 11) as f64 / (1u64 << 53) as f64
    }
    /// Uniform in [a, b).
    pub fn range(&mut self, a: f64, b: f64) -> f64 {
        a + (b - a) * self.uniform()
    }
    /// Standard normal (Box-Muller).
    pub fn normal(&mut self) -> f64 {
        let u1 = self.uniform().max(1e-300);
        let u2 = self.uniform();
        (-2.0 * u1.ln()).sqrt() * (std::f64::consts::TAU * u2).cos()
    }
}

/// One repetition's timing and level.
#[derive(Debug, Clone, Copy)]
struct Rep {
    t0: f64,
    p: f64,
    h: f64,
    r: f64,
    f: f64,
}

impl Rep {
    fn end(&self) -> f64 {
        self.t0 + self.p + self.h + self.r
    }
}

/// A drilling-like trial named `name` and the true `[start, end]` of each
/// repetition (push onset to end of release). The trial's manual `bounds`
/// are set to the true bounds.
pub fn drilling(spec: &DrillingSpec, name: &str) -> (Trial, Vec<[f64; 2]>) {
    let (t, phases) = drilling_phases(spec, name);
    (t, phases.iter().map(|p| [p[0], p[3]]).collect())
}

/// As [`drilling`], with the true phase times of each repetition:
/// `[push onset, hold start, release start, end of release]`.
pub fn drilling_phases(spec: &DrillingSpec, name: &str) -> (Trial, Vec<[f64; 4]>) {
    let mut rng = Rng::new(spec.seed);
    let v = spec.variability;
    let mut reps = Vec::with_capacity(spec.reps);
    let mut t = rng.range(spec.rest_s[0], spec.rest_s[1]);
    for _ in 0..spec.reps {
        let [p, h, r] = spec.phases_s;
        let rep = Rep {
            t0: t,
            p: p * rng.range(1.0 - v, 1.0 + v),
            h: h * rng.range(1.0 - v, 1.0 + v),
            r: r * rng.range(1.0 - v, 1.0 + v),
            f: spec.force_n * rng.range(0.9, 1.1),
        };
        t = rep.end() + rng.range(spec.rest_s[0], spec.rest_s[1]);
        reps.push(rep);
    }
    let total = t;
    // (fz, z offset) at time t.
    let profile = |t: f64| -> (f64, f64) {
        for r in &reps {
            if t < r.t0 || t >= r.end() {
                continue;
            }
            let tau = t - r.t0;
            let half = std::f64::consts::FRAC_PI_2;
            let deep = spec.approach_m + spec.depth_m;
            return if tau < r.p {
                let s = tau / r.p;
                (r.f * (half * s).sin(), -spec.approach_m * s)
            } else if tau < r.p + r.h {
                let s = (tau - r.p) / r.h;
                let ripple = 1.0 + 0.05 * (std::f64::consts::TAU * 3.0 * (tau - r.p)).sin();
                (r.f * ripple, -spec.approach_m - spec.depth_m * s)
            } else {
                let s = (tau - r.p - r.h) / r.r;
                (r.f * (half * s).cos(), -deep * (half * s).cos())
            };
        }
        (0.0, 0.0)
    };
    let mut motion = Stream::with_names(&["x", "y", "z"]);
    let dtm = 1.0 / spec.rates_hz[0];
    let nm = (total / dtm).floor() as usize + 1;
    for k in 0..nm {
        let t = k as f64 * dtm;
        let (_, dz) = profile(t);
        let e = spec.motion_noise;
        motion.push(
            t,
            &[
                0.40 + e * rng.normal(),
                -0.10 + e * rng.normal(),
                0.25 + dz + e * rng.normal(),
            ],
        );
    }
    let mut force = Stream::with_names(&["fx", "fy", "fz"]);
    let dtf = 1.0 / spec.rates_hz[1];
    let nf = (total / dtf).floor() as usize + 1;
    for k in 0..nf {
        let t = k as f64 * dtf;
        let (fz, _) = profile(t);
        let e = spec.force_noise;
        force.push(
            t,
            &[
                0.05 * fz + e * rng.normal(),
                -0.03 * fz + e * rng.normal(),
                fz + e * rng.normal(),
            ],
        );
    }
    let truth: Vec<[f64; 2]> = reps.iter().map(|r| [r.t0, r.end()]).collect();
    let phases: Vec<[f64; 4]> = reps
        .iter()
        .map(|r| [r.t0, r.t0 + r.p, r.t0 + r.p + r.h, r.end()])
        .collect();
    let trial = Trial {
        name: name.to_string(),
        title: Some("synthetic drilling".into()),
        source: std::path::PathBuf::from(format!("<synthetic {name}>")),
        motion,
        force,
        emg: None,
        bounds: Some(truth),
    };
    (trial, phases)
}

/// Rest intervals `[end of repetition k, start of repetition k+1]` (and
/// before the first) of a truth list, for checking that no match lies in a
/// rest.
pub fn rests(truth: &[[f64; 2]]) -> Vec<[f64; 2]> {
    let mut out = Vec::with_capacity(truth.len());
    let mut prev = 0.0;
    for b in truth {
        out.push([prev, b[0]]);
        prev = b[1];
    }
    out
}
