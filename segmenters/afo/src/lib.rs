//! taskframe segmenter `afo`: cuts periodic demonstrations into repetitions
//! with an adaptive frequency oscillator (Righetti, Buchli and Ijspeert
//! 2006) whose output is an adaptive Fourier series (Gams et al. 2009,
//! Petric et al. 2011).
//!
//! The oscillator ([`oscillator::Afo`]) learns phase and frequency online,
//! sample by sample, in O(M) work and without allocation, so the same code
//! can run live on the robot. The segmenter ([`AfoSegmenter`]) runs it over
//! each trial's chosen signal (resampled to a fixed internal rate), detects
//! convergence cycle by cycle ([`oscillator::ConvergenceMonitor`]), and cuts
//! a segment at every wrap of the *signal phase* θ = φ − ψ + δ, where ψ is
//! the phase of the fundamental's maximum, so that a segment starts at a
//! fixed feature of the signal (default: the maximum of its fundamental).
//! Equations, parameters and limits: `docs/segmentation-afo.md`.
#![forbid(unsafe_code)]

pub mod oscillator;

use std::f64::consts::{FRAC_PI_2, PI, TAU};

use serde::Deserialize;
use taskframe_core::error::Result;
use taskframe_core::params::PluginParams;
use taskframe_core::plugin::{BuildContext, Segmenter};
use taskframe_core::registry::{ParamDoc, PluginEntry};
use taskframe_core::segmentation::{
    active_windows, back_to_back, coarse_rate, period, Coarse, Periodicity, Rejected,
    SegmentationReport, TrialSegmentation,
};
use taskframe_core::{Axis, Error, Location, RecipeError, Segment, Trial};

pub use oscillator::{
    wrap, Afo, AfoConfig, AfoOutput, ConvergenceMonitor, Criteria, CycleStats, MAX_HARMONICS,
    MAX_WINDOW,
};

/// The failures of `afo` on valid parameters. Each becomes core's stage
/// error of stage `segmenter` (text `segmenter: <this error>`) that keeps
/// it as its source ([`Error::caused`]), so callers can downcast to it.
#[derive(Debug, Clone, PartialEq, Eq, thiserror::Error)]
pub enum AfoError {
    /// The signal is chosen among the motion axes, and a trial lacks one.
    #[error("afo: not every trial has the motion columns x, y, z; set `signal`")]
    NoMotionAxes,
    /// The oscillator found no periodic motion in a trial.
    #[error("signal `{signal}` of trial `{trial}` did not converge to a periodic motion; use `manual` or `dtw` ({why}{tried})")]
    NotPeriodic {
        /// The signal followed (a column, or `pc1`).
        signal: String,
        /// The trial.
        trial: String,
        /// What was found: the best period candidate, its strength, the
        /// prediction error, or why no candidate exists.
        why: String,
        /// `; signals tried: …` when the signal was chosen automatically,
        /// else empty.
        tried: String,
    },
}

/// A stage error of stage `segmenter` with the [`AfoError`] as its source.
impl From<AfoError> for Error {
    fn from(e: AfoError) -> Self {
        Error::caused("segmenter", e)
    }
}

/// Plugins this crate registers, as `(stage table, name)`; the
/// registration test in `taskframe-plugins` checks each is registered.
pub const PLUGINS: &[(&str, &str)] = &[("segmenter", "afo")];

/// The feature of the signal where a segment starts (recipe `start_at`).
///
/// The fundamental of the learned series is `R cos(φ − ψ)`; a segment starts
/// where `θ = φ − ψ + δ` wraps, i.e. at `φ − ψ = −δ`.
#[derive(Debug, Clone, Copy, PartialEq, Eq, Default, Deserialize)]
#[serde(rename_all = "lowercase")]
pub enum StartAt {
    /// The maximum of the fundamental (δ = 0). Default.
    #[default]
    Maximum,
    /// The rising zero crossing of the fundamental (δ = π/2); for
    /// `y = A sin(θ_true)` this is where θ_true wraps.
    Rising,
    /// The minimum of the fundamental (δ = π).
    Minimum,
    /// The falling zero crossing of the fundamental (δ = 3π/2).
    Falling,
}

impl StartAt {
    /// The offset δ added to `φ − ψ`.
    pub fn delta(self) -> f64 {
        match self {
            StartAt::Maximum => 0.0,
            StartAt::Rising => FRAC_PI_2,
            StartAt::Minimum => PI,
            StartAt::Falling => 3.0 * FRAC_PI_2,
        }
    }
}

/// Parameters of `afo` (recipe table `[segmenter]`); every one has a
/// default (see [`PARAM_DOCS`]).
#[derive(Debug, Clone, PartialEq, Deserialize)]
#[serde(deny_unknown_fields, default)]
pub struct AfoParams {
    /// Column to learn from (a motion or force column); default: the
    /// candidate that repeats most clearly ([`AfoSegmenter::choose`]).
    pub signal: Option<String>,
    /// Initial frequency f₀ = Ω(0)/2π, Hz; default: estimated per trial from
    /// the first peak of the signal's autocorrelation.
    pub frequency_hint_hz: Option<f64>,
    /// Dimensionless coupling κ: `K_φ = κ f₀`, `K_Ω = κ f₀²` (30).
    pub coupling: f64,
    /// Dimensionless learning rate η of the Fourier series: `η f₀` 1/s (2).
    pub learning_rate: f64,
    /// Number of harmonics M of the Fourier series (5).
    pub harmonics: usize,
    /// Internal rate the signal is resampled to and the oscillator is
    /// integrated at, Hz (200).
    pub rate_hz: f64,
    /// 1: forward pass only (cycles before convergence are dropped);
    /// 2: then a backward pass started from the converged state (2).
    pub passes: u8,
    /// Where a segment starts (`maximum`).
    pub start_at: StartAt,
    /// Consecutive locked cycles that mean "converged" (1).
    pub window_cycles: usize,
    /// Largest relative cycle-to-cycle change of the cycle duration T of a
    /// locked cycle; `|T Ω̄/2π − 1|` may be twice this (1.0: repetitions whose durations spread by ±30 % stay locked; a cycle must also last 0.5 to 1.6 periods).
    pub frequency_tolerance: f64,
    /// Largest relative prediction error `rms(e)/std(u)` of a locked
    /// cycle (0.5).
    pub error_tolerance: f64,
    /// Smallest std of a locked cycle, in units of the whole signal's std
    /// (0.2): rest periods are not cycles.
    pub min_amplitude: f64,
    /// Move each cut to the signal's feature (`start_at` maximum or minimum)
    /// within a quarter period (true): the oscillator's phase lags a
    /// repetition that is much shorter or longer than the last. A cut with
    /// no cycle next to it (a rest, the approach or the retreat) then goes
    /// to where the motion leaves or reaches its extreme, extrapolated from
    /// the power law of its distance from it (`rest_onset`).
    pub snap: bool,
}

impl Default for AfoParams {
    fn default() -> Self {
        AfoParams {
            signal: None,
            frequency_hint_hz: None,
            coupling: 30.0,
            learning_rate: 2.0,
            harmonics: 5,
            rate_hz: 200.0,
            passes: 2,
            start_at: StartAt::Maximum,
            window_cycles: 1,
            frequency_tolerance: 1.0,
            error_tolerance: 0.5,
            min_amplitude: 0.2,
            snap: true,
        }
    }
}

/// The documentation of every parameter of `afo` (for `taskframe plugins`
/// and the generated reference).
pub const PARAM_DOCS: &[ParamDoc] = &[
    ParamDoc {
        name: "signal",
        ty: "string",
        default: "most periodic of x, y, z, pc1 (force columns on pushes)",
        doc: "column to learn the phase from: x y z rx ry rz fx fy fz tx ty tz",
    },
    ParamDoc {
        name: "frequency_hint_hz",
        ty: "float",
        default: "from autocorrelation",
        doc: "initial oscillator frequency f0 (Hz), > 0",
    },
    ParamDoc {
        name: "coupling",
        ty: "float",
        default: "30.0",
        doc: "dimensionless coupling kappa: K_phi = kappa f0, K_omega = kappa f0^2 (Petric 2011 K at 1 Hz)",
    },
    ParamDoc {
        name: "learning_rate",
        ty: "float",
        default: "2.0",
        doc: "dimensionless Fourier learning rate eta (eta f0 per second)",
    },
    ParamDoc {
        name: "harmonics",
        ty: "integer",
        default: "5",
        doc: "harmonics M of the adaptive Fourier series, 1..=16",
    },
    ParamDoc {
        name: "rate_hz",
        ty: "float",
        default: "200.0",
        doc: "internal resampling and integration rate (Hz), 10..=100000",
    },
    ParamDoc {
        name: "passes",
        ty: "integer",
        default: "2",
        doc: "1: forward only; 2: plus a backward pass from the converged state (keeps early cycles)",
    },
    ParamDoc {
        name: "start_at",
        ty: "string",
        default: "\"maximum\"",
        doc: "segment start: maximum | rising | minimum | falling of the fundamental",
    },
    ParamDoc {
        name: "window_cycles",
        ty: "integer",
        default: "1",
        doc: "consecutive locked cycles that mean converged, 1..=32",
    },
    ParamDoc {
        name: "frequency_tolerance",
        ty: "float",
        default: "1.0",
        doc: "max relative cycle-to-cycle change of the cycle duration T; |T Omega/2pi - 1| may be twice this",
    },
    ParamDoc {
        name: "error_tolerance",
        ty: "float",
        default: "0.5",
        doc: "max rms(prediction error)/std(signal) of a locked cycle",
    },
    ParamDoc {
        name: "snap",
        ty: "bool",
        default: "true",
        doc: "move each cut to the signal's maximum (minimum) within a quarter period, for start_at = maximum (minimum)",
    },
    ParamDoc {
        name: "min_amplitude",
        ty: "float",
        default: "0.2",
        doc: "min std of a locked cycle, relative to the whole signal's std",
    },
];

/// The 12 column names a recording can have (recording-format.md).
pub fn known_columns() -> Vec<&'static str> {
    Axis::ALL
        .iter()
        .map(|a| a.motion())
        .chain(Axis::ALL.iter().map(|a| a.force()))
        .collect()
}

/// The segmenter `afo`.
#[derive(Debug, Clone)]
pub struct AfoSegmenter {
    /// Its parameters.
    pub params: AfoParams,
    /// Where `signal` is in the recipe (for errors found at run time).
    pub signal_at: Location,
}

/// The result of running the oscillator over one trial.
#[derive(Debug, Clone, PartialEq)]
pub struct TrialAnalysis {
    /// The column used.
    pub signal: String,
    /// The initial frequency f₀, Hz.
    pub hint_hz: f64,
    /// The kept segments.
    pub segments: Vec<Segment>,
    /// Time at which the forward pass had converged (end of its first
    /// window of locked cycles), s.
    pub converged_at: f64,
    /// Mean Ω̄/2π over the kept cycles, Hz.
    pub frequency_hz: f64,
    /// Complete cycles of the forward pass, and how many of them were
    /// locked.
    pub forward_cycles: (usize, usize),
    /// The active windows searched, s (empty: the whole recording).
    pub windows: Vec<[f64; 2]>,
    /// Relative prediction error of each kept segment's cycle.
    pub quality: Vec<f64>,
    /// Cycles not kept, with the reason.
    pub rejected: Vec<Rejected>,
    /// The period the oscillator was started from, s.
    pub period_s: f64,
    /// Autocorrelation strength of that period (0 when given as a hint).
    pub strength: f64,
}

/// One cycle between two wraps of θ, in forward time.
#[derive(Debug, Clone, Copy, PartialEq)]
struct Cycle {
    start: f64,
    end: f64,
    stats: CycleStats,
    locked: bool,
}

/// The result of one pass of the oscillator over `u` (in pass order):
/// the cycles as fractional sample positions, when it converged, and the
/// oscillator state at the end of the last locked cycle.
struct PassResult {
    /// (start position, end position, stats, locked), pass order.
    cycles: Vec<(f64, f64, CycleStats, bool)>,
    /// Index (pass order) of the first sample after the first window of
    /// locked cycles.
    converged_at: Option<usize>,
    /// State at the end of the last locked cycle, with its sample index.
    last_locked: Option<(usize, Afo)>,
}

fn run_pass<I: Iterator<Item = f64>>(
    afo: &mut Afo,
    u: I,
    dt: f64,
    delta: f64,
    criteria: &Criteria,
) -> PassResult {
    // The oscillator's step specialised to the default M (see `Afo::step`).
    match afo.config().harmonics {
        5 => run_pass_m(afo, u, dt, delta, criteria, 5),
        m => run_pass_m(afo, u, dt, delta, criteria, m),
    }
}

/// [`run_pass`] with the oscillator's M = `m`.
#[inline(always)]
fn run_pass_m<I: Iterator<Item = f64>>(
    afo: &mut Afo,
    u: I,
    dt: f64,
    delta: f64,
    criteria: &Criteria,
    m: usize,
) -> PassResult {
    let mut mon = ConvergenceMonitor::new(*criteria);
    let mut cycles = Vec::new();
    let mut converged_at = None;
    let mut last_locked = None;
    // Unwrapped θ = φ − ψ + δ; a cycle ends each time it passes a new
    // multiple of 2π. Its change per step is Δφ − Δψ, with the change of
    // ψ = atan2(β₁, α₁) from the rotation of (α₁, β₁):
    // Δψ = atan(x), x = (α₁β₁' − β₁α₁')/(α₁α₁' + β₁β₁') ≈ x − x³/3 for
    // |x| < 0.01 (error below 2·10⁻¹¹ per step), atan2 otherwise.
    let mut big = afo.signal_phase(delta);
    let mut phi_prev = afo.phase();
    let mut ab_prev = (afo.alpha()[1], afo.beta()[1]);
    let mut next = TAU;
    let mut last_wrap: Option<f64> = None;
    let wrap_pi = |mut d: f64| {
        if d > PI {
            d -= TAU;
        } else if d < -PI {
            d += TAU;
        }
        d
    };
    for (k, y) in u.enumerate() {
        let out = afo.step_m(y, dt, m);
        let phi = afo.phase();
        let ab = (afo.alpha()[1], afo.beta()[1]);
        let dot = ab_prev.0 * ab.0 + ab_prev.1 * ab.1;
        let cross = ab_prev.0 * ab.1 - ab_prev.1 * ab.0;
        let dpsi = if dot > 0.0 && cross.abs() < 0.01 * dot {
            let x = cross / dot;
            x - x * x * x / 3.0
        } else {
            wrap_pi(ab.1.atan2(ab.0) - ab_prev.1.atan2(ab_prev.0))
        };
        let d = wrap_pi(wrap_pi(phi - phi_prev) - dpsi);
        phi_prev = phi;
        ab_prev = ab;
        let big_new = big + d;
        mon.push(&out, dt);
        if big_new >= next {
            // Position of the crossing between samples k (before this
            // step's update, position k) and k + 1.
            let frac = if big_new > big {
                ((next - big) / (big_new - big)).clamp(0.0, 1.0)
            } else {
                1.0
            };
            let pos = k as f64 + frac;
            // The stretch before the first wrap is a partial cycle.
            let stats = if last_wrap.is_some() {
                mon.end_cycle()
            } else {
                mon.restart_cycle();
                None
            };
            if let (Some(start), Some((stats, locked))) = (last_wrap, stats) {
                cycles.push((start, pos, stats, locked));
                if locked {
                    last_locked = Some((k + 1, *afo));
                    if converged_at.is_none() && mon.converged() {
                        converged_at = Some(k + 1);
                    }
                }
            }
            last_wrap = Some(pos);
            while next <= big_new {
                next += TAU;
            }
        }
        big = big_new;
    }
    // A locked cycle next to an unlocked one is where the oscillator starts
    // to lose lock or has just regained it: not kept either.
    // A rest (amplitude below `min_amplitude`) next to a cycle is not a
    // loss of lock: the cycle stays.
    // The last stroke before a rest eases into it and, with a spread of the
    // durations, may last half the previous one: a cycle followed by a rest
    // (or by nothing) that meets every criterion but the cycle-to-cycle
    // change of its duration is locked (its duration is checked against the
    // period by the caller).
    let rest = |c: &(f64, f64, CycleStats, bool)| c.2.amplitude < criteria.min_amplitude;
    for i in 0..cycles.len() {
        let next_rest = cycles.get(i + 1).is_none_or(rest);
        if !cycles[i].3 && !rest(&cycles[i]) && next_rest && criteria.locked(&cycles[i].2, None) {
            cycles[i].3 = true;
        }
    }
    let raw: Vec<bool> = cycles.iter().map(|c| c.3 || rest(c)).collect();
    for (i, c) in cycles.iter_mut().enumerate() {
        let prev_unlocked = i > 0 && !raw[i - 1];
        if raw.get(i + 1) == Some(&false) || prev_unlocked {
            c.3 = false;
        }
    }
    PassResult {
        cycles,
        converged_at,
        last_locked,
    }
}

/// `y(a + k dt)` for `k = 0..n`, linearly interpolated in the samples
/// `(t, y)` by core's [`phase::interpolate_at`](taskframe_core::phase::interpolate_at)
/// (no clock of the queries stored), and the sum of those values in `k`
/// order.
#[cfg(test)]
fn resample(t: &[f64], y: &[f64], a: f64, dt: f64, n: usize) -> (Vec<f64>, f64) {
    let mut out = Vec::new();
    let total = resample_into(t, y, a, dt, n, &mut out);
    (out, total)
}

/// [`resample`] into `out` (resized to `n`, its allocation reused), and
/// the sum.
fn resample_into(t: &[f64], y: &[f64], a: f64, dt: f64, n: usize, out: &mut Vec<f64>) -> f64 {
    out.clear();
    out.resize(n, 0.0);
    taskframe_core::phase::interpolate_at(t, y, (0..n).map(|k| a + k as f64 * dt), out);
    out.iter().sum()
}

/// The per-sample buffers of one trial's analysis (the resampled signal
/// and its normalised copy, `n = duration × rate_hz` values each: 1.2 MB
/// each for 772 s at 200 Hz; before that, the strided force clock and
/// column of the signal choice, 257 kB each), kept per thread across calls. Fresh buffers
/// of that size come from glibc's mmap or from a heap top it trims again
/// after the call, so every call of a long-running process (the bench,
/// `--sweep`, `taskframe record`) faulted their pages in anew (229 710
/// page faults against 8 756 per bench run, docs/perf/afo.md).
#[derive(Default)]
struct Scratch {
    y: Vec<f64>,
    u: Vec<f64>,
}

thread_local! {
    static SCRATCH: std::cell::RefCell<Scratch> = std::cell::RefCell::new(Scratch::default());
}

/// The thread's [`Scratch`] taken for one analysis and given back when
/// dropped (also on an early return); a nested or concurrent use gets
/// empty buffers.
struct Lease(Scratch);

impl Lease {
    fn take() -> Self {
        Lease(
            SCRATCH
                .try_with(|s| {
                    s.try_borrow_mut()
                        .map(|mut s| std::mem::take(&mut *s))
                        .unwrap_or_default()
                })
                .unwrap_or_default(),
        )
    }
}

impl Drop for Lease {
    fn drop(&mut self) {
        let s = std::mem::take(&mut self.0);
        let _ = SCRATCH.try_with(|c| {
            if let Ok(mut c) = c.try_borrow_mut() {
                *c = s;
            }
        });
    }
}

/// First-peak autocorrelation estimate of the dominant frequency of `u`
/// (sampled at `rate` Hz, zero mean): the signal is block-averaged to about
/// 100 Hz, the biased autocorrelation r(L) computed up to half its length,
/// and the first local maximum after r's first zero crossing that reaches
/// half the largest value past that crossing is refined by a parabola.
/// `None` when there is no such peak with r > 0.2 r(0) or fewer than
/// three periods fit.
pub fn autocorrelation_frequency(u: &[f64], rate: f64) -> Option<f64> {
    let block = ((rate / 100.0).floor() as usize).max(1);
    let d: Vec<f64> = u
        .chunks(block)
        .map(|c| c.iter().sum::<f64>() / c.len() as f64)
        .take(12_000)
        .collect();
    let fs = rate / block as f64;
    let n = d.len();
    if n < 8 {
        return None;
    }
    let m = d.iter().sum::<f64>() / n as f64;
    let d: Vec<f64> = d.iter().map(|v| v - m).collect();
    let lmax = n / 2;
    let r: Vec<f64> = (0..=lmax)
        .map(|l| {
            d[..n - l]
                .iter()
                .zip(&d[l..])
                .map(|(a, b)| a * b)
                .sum::<f64>()
                / n as f64
        })
        .collect();
    if r[0].is_nan() || r[0] <= 0.0 {
        return None;
    }
    let l0 = r.iter().position(|&v| v < 0.0)?;
    let top = r[l0..].iter().cloned().fold(f64::MIN, f64::max);
    if top < 0.2 * r[0] {
        return None;
    }
    let lp =
        (l0.max(1)..lmax).find(|&l| r[l] >= 0.5 * top && r[l] >= r[l - 1] && r[l] >= r[l + 1])?;
    let (a, b, c) = (r[lp - 1], r[lp], r[lp + 1]);
    let den = a - 2.0 * b + c;
    let off = if den.abs() > 0.0 {
        (0.5 * (a - c) / den).clamp(-0.5, 0.5)
    } else {
        0.0
    };
    let lag = (lp as f64 + off) / fs;
    let dur = n as f64 / fs;
    if lag <= 0.0 || 3.0 * lag > dur {
        return None;
    }
    Some(1.0 / lag)
}

/// The signal `afo` follows: a column, or the projection of the motion
/// `x, y, z` onto a direction (`pc1`: the first principal component of the
/// motion's velocity, pooled over the trials).
#[derive(Debug, Clone, PartialEq)]
pub struct SignalChoice {
    /// Its name in reports: the column, or `pc1`.
    pub name: String,
    /// For a projection: the unit direction in `x, y, z`.
    pub direction: Option<[f64; 3]>,
    /// Every candidate tried with the mean strength of its period over the
    /// trials (`None`: no period in some trial).
    pub tried: Vec<(String, Option<f64>)>,
    /// The repetitions are pulses on a rest level (push, hold, release):
    /// a force column chosen automatically because its level repeats
    /// ([`FORCE_MARGIN`]). Each cycle is then cut in the rest and trimmed
    /// to where the force leaves and returns to it ([`pulse_bounds`]).
    pub pulses: bool,
}

impl SignalChoice {
    /// A recorded column.
    pub fn column(name: &str) -> Self {
        SignalChoice {
            name: name.to_string(),
            direction: None,
            tried: Vec::new(),
            pulses: false,
        }
    }

    /// The candidates tried, for messages: `x (0.91), y (0.40), pc1 (-)`.
    pub fn tried_text(&self) -> String {
        self.tried
            .iter()
            .map(|(n, s)| match s {
                Some(s) => format!("{n} (strength {s:.2})"),
                None => format!("{n} (no period)"),
            })
            .collect::<Vec<_>>()
            .join(", ")
    }
}

/// Periods of the joined active windows the learning pass runs over, at
/// most: the series has converged after a few periods (η = 2 per period:
/// a time constant of half a period), so a long recording is not learned
/// twice over.
const LEARN_PERIODS: f64 = 64.0;

/// Shortest and longest period searched, s.
const PERIOD_RANGE: (f64, f64) = (0.2, 12.0);

/// A force column is chosen automatically only when its level repeats
/// more clearly than every motion candidate by this much (autocorrelation
/// strength, mean over the trials; a motion candidate without a period
/// counts 0). Measured on the simulated realistic scenarios (seeds 1, 2,
/// 3, 5, 7, 11, 13): on wiping the force never repeats more clearly than
/// the motion, on sawing `fx` by up to 0.13 (seed 1: 0.49 against `z`'s
/// 0.36); on drilling no motion candidate repeats in every trial and `fx`
/// reaches 0.62–0.69.
pub const FORCE_MARGIN: f64 = 0.3;

/// The samples of a chosen signal in a trial: its stream's clock and values.
fn signal_samples<'a>(
    trial: &'a Trial,
    choice: &SignalChoice,
) -> Option<(&'a [f64], std::borrow::Cow<'a, [f64]>)> {
    if let Some(w) = choice.direction {
        let cols: Vec<&[f64]> = ["x", "y", "z"]
            .iter()
            .map(|c| trial.motion.column(c))
            .collect::<Option<_>>()?;
        let y: Vec<f64> = (0..trial.motion.len())
            .map(|k| w[0] * cols[0][k] + w[1] * cols[1][k] + w[2] * cols[2][k])
            .collect();
        return Some((&trial.motion.t, y.into()));
    }
    let name = choice.name.as_str();
    if let Some(c) = trial.motion.column(name) {
        return Some((&trial.motion.t, c.into()));
    }
    trial
        .force
        .column(name)
        .map(|c| (trial.force.t.as_slice(), c.into()))
}

/// The coarse velocity of a signal over a trial's common span.
fn coarse(trial: &Trial, t: &[f64], y: &[f64]) -> Coarse {
    let (a, b) = trial.common_span();
    Coarse::new(t, y, a, b, coarse_rate(b - a))
}

/// The dominant eigenvector of a symmetric 3 × 3 matrix (power iteration
/// from the axis of the largest diagonal entry), sign chosen so that its
/// largest component is positive.
fn principal_direction(c: &[[f64; 3]; 3]) -> Option<[f64; 3]> {
    let i0 = (0..3).max_by(|&a, &b| c[a][a].total_cmp(&c[b][b]))?;
    let mut v = [0.0; 3];
    v[i0] = 1.0;
    for _ in 0..200 {
        let w: Vec<f64> = (0..3)
            .map(|i| (0..3).map(|j| c[i][j] * v[j]).sum())
            .collect();
        let n = w.iter().map(|x| x * x).sum::<f64>().sqrt();
        if !(n.is_finite() && n > 0.0) {
            return None;
        }
        v = [w[0] / n, w[1] / n, w[2] / n];
    }
    let k = (0..3).max_by(|&a, &b| v[a].abs().total_cmp(&v[b].abs()))?;
    if v[k] < 0.0 {
        v.iter_mut().for_each(|x| *x = -*x);
    }
    Some(v)
}

/// Why a cycle was not locked (the first failed criterion, with figures).
fn why_unlocked(c: &CycleStats, prev: Option<&CycleStats>, k: &Criteria) -> String {
    let ratio = c.duration * c.omega / TAU;
    if c.amplitude < k.min_amplitude {
        format!(
            "amplitude {:.2} below min_amplitude = {} (a rest)",
            c.amplitude, k.min_amplitude
        )
    } else if !c.rel_error.is_finite() || c.rel_error > k.error_tolerance {
        format!(
            "relative prediction error {:.2} above error_tolerance = {}",
            c.rel_error, k.error_tolerance
        )
    } else if (ratio - 1.0).abs() > 2.0 * k.frequency_tolerance {
        format!(
            "duration {:.3} s disagrees with the oscillator's period {:.3} s by more than 2 × frequency_tolerance = {}",
            c.duration,
            TAU / c.omega,
            2.0 * k.frequency_tolerance
        )
    } else if let Some(p) =
        prev.filter(|p| ((c.duration - p.duration) / c.duration).abs() > k.frequency_tolerance)
    {
        format!(
            "duration {:.3} s changed by {:.0} % from the previous cycle's {:.3} s (frequency_tolerance = {})",
            c.duration,
            100.0 * ((c.duration - p.duration) / c.duration).abs(),
            p.duration,
            k.frequency_tolerance
        )
    } else {
        "next to a cycle that is not locked (the oscillator is losing or regaining lock)".into()
    }
}

/// Max − min of `y` (clock `a + k dt`) over the window `w` (0 when empty).
fn window_range(y: &[f64], a: f64, dt: f64, w: &[f64; 2]) -> f64 {
    let n = y.len();
    if n == 0 {
        return 0.0;
    }
    let idx = |t: f64| (((t - a) / dt).round().max(0.0) as usize).min(n - 1);
    let (w0, w1) = (idx(w[0]), idx(w[1]));
    if w1 < w0 {
        return 0.0;
    }
    let (lo, hi) = y[w0..=w1]
        .iter()
        .fold((f64::INFINITY, f64::NEG_INFINITY), |(l, h), v| {
            (l.min(*v), h.max(*v))
        });
    hi - lo
}

/// The smallest fraction of the window's range that a piece of a cut
/// cycle ([`interior_extremes`]) must swing through from each of its ends
/// to its opposite extreme to be kept as a repetition ([`excursion`]).
const MIN_PIECE_EXCURSION: f64 = 0.3;

/// How far `y` (clock `a + k dt`) swings over `[s, e]` from extreme to
/// extreme (`start_at` maximum or minimum; others: infinite): with
/// `sign` +1 (maximum) or −1 (minimum), `min(sign y(s), sign y(e)) −
/// min over [s, e] of sign y`, the smaller of the two ends' excursions to
/// the opposite extreme. A repetition cut at its extremes swings through
/// the window's range; a piece that begins where the motion leaves a rest
/// in the middle of the range (kinesthetic wiping: the ellipse starts at
/// its centre line, eased in) does not.
fn excursion(y: &[f64], a: f64, dt: f64, s: f64, e: f64, at: StartAt) -> f64 {
    let sign = match at {
        StartAt::Maximum => 1.0,
        StartAt::Minimum => -1.0,
        _ => return f64::INFINITY,
    };
    let n = y.len();
    if n == 0 {
        return 0.0;
    }
    let idx = |t: f64| (((t - a) / dt).round().max(0.0) as usize).min(n - 1);
    let (i0, i1) = (idx(s), idx(e));
    if i1 <= i0 {
        return 0.0;
    }
    let dip = y[i0..=i1]
        .iter()
        .map(|v| sign * v)
        .fold(f64::INFINITY, f64::min);
    (sign * y[i0]).min(sign * y[i1]) - dip
}

/// A cut at `t` moved to the signal's feature nearby (`start_at` maximum or
/// minimum; others unchanged): among the samples of `y` (clock `a + k dt`)
/// within `±r` of `t` and inside the window `w`, those within
/// [`SNAP_TOLERANCE`] of the window's `range` (max − min of `y` over `w`)
/// of the extreme value, the one nearest to `t`. In continuous motion the
/// extreme is sharp and this is the extreme within a few per cent of the
/// period; the caller joins near-touching cuts and refines those next to a
/// rest ([`rest_onset`]).
#[allow(clippy::too_many_arguments)]
fn snap(y: &[f64], a: f64, dt: f64, t: f64, r: f64, w: &[f64; 2], at: StartAt, range: f64) -> f64 {
    let sign = match at {
        StartAt::Maximum => 1.0,
        StartAt::Minimum => -1.0,
        _ => return t,
    };
    let n = y.len();
    let idx = |t: f64| (((t - a) / dt).round().max(0.0) as usize).min(n - 1);
    let (i0, i1) = (idx((t - r).max(w[0])), idx((t + r).min(w[1])));
    let (w0, w1) = (idx(w[0]), idx(w[1]));
    if i1 <= i0 || w1 <= w0 {
        return t;
    }
    let ext = y[i0..=i1]
        .iter()
        .map(|v| sign * v)
        .fold(f64::NEG_INFINITY, f64::max);
    let tol = SNAP_TOLERANCE * range;
    let k0 = idx(t);
    (i0..=i1)
        .filter(|&k| sign * y[k] >= ext - tol)
        .min_by_key(|&k| k.abs_diff(k0))
        .map_or(t, |k| a + k as f64 * dt)
}

/// The longest cycle with no extreme inside that is kept as one
/// repetition, in periods: with durations spread ±30 % about the mean a
/// repetition lasts up to 1.3/0.7 ≈ 1.9 times the shortest ones, which can
/// pull the autocorrelation period below the mean.
const MAX_SINGLE_PERIODS: f64 = 2.0;

/// The interior extremes (`start_at` maximum or minimum) of a cycle
/// `[s, e]` of `y` (clock `a + k dt`) longer than 1.6 periods `period`,
/// pushed to `out`: where one wrap of θ was missed, two or more repetitions
/// are merged into one cycle, and each repetition begins and ends at the
/// extreme the cycle's ends lie at. Candidates are the samples at least
/// 0.4 periods from either end that are the extreme of `y` within ±0.1
/// periods and lie beyond the middle of the cycle's range
/// ((max + min)/2); taken from the most extreme down, each at least 0.4
/// periods from those already taken. A single repetition (one excursion
/// between its two end extremes) has none. (Simulated wiping and sawing
/// with rests, approach, retreat and a ±30 % spread, seeds 1–25: the
/// merged cycles of two or three strokes are cut within one sample of the
/// strokes' extremes.)
#[allow(clippy::too_many_arguments)]
fn interior_extremes(
    y: &[f64],
    a: f64,
    dt: f64,
    s: f64,
    e: f64,
    period: f64,
    at: StartAt,
    out: &mut Vec<f64>,
) {
    let sign = match at {
        StartAt::Maximum => 1.0,
        StartAt::Minimum => -1.0,
        _ => return,
    };
    let n = y.len();
    if n == 0 {
        return;
    }
    let idx = |t: f64| (((t - a) / dt).round().max(0.0) as usize).min(n - 1);
    let (i0, i1) = (idx(s), idx(e));
    let excl = ((0.4 * period / dt).round() as usize).max(1);
    let half = ((0.1 * period / dt).round() as usize).max(1);
    if i1 < i0 + 2 * excl {
        return;
    }
    let (lo, hi) = y[i0..=i1]
        .iter()
        .fold((f64::INFINITY, f64::NEG_INFINITY), |(l, h), v| {
            (l.min(sign * v), h.max(sign * v))
        });
    let mid = 0.5 * (lo + hi);
    let mut cand: Vec<(f64, usize)> = (i0 + excl..=i1 - excl)
        .filter(|&k| {
            let v = sign * y[k];
            v > mid
                && y[k.saturating_sub(half)..=(k + half).min(n - 1)]
                    .iter()
                    .all(|w| sign * w <= v)
        })
        .map(|k| (sign * y[k], k))
        .collect();
    cand.sort_by(|x, y| y.0.total_cmp(&x.0).then(x.1.cmp(&y.1)));
    let mut taken: Vec<usize> = Vec::new();
    for (_, k) in cand {
        if taken.iter().all(|&j| j.abs_diff(k) >= excl) {
            taken.push(k);
            out.push(a + k as f64 * dt);
        }
    }
}

/// The window's first kept cycle (earliest start) with `true` and its last
/// (latest end) with `false`: the anchors of [`edge_pulses`] and
/// [`edge_repetition`] (none when `here` is empty).
fn first_and_last(here: &[Cycle]) -> impl Iterator<Item = (Cycle, bool)> + '_ {
    let first = here.iter().min_by(|x, y| x.start.total_cmp(&y.start));
    let last = here.iter().max_by(|x, y| x.end.total_cmp(&y.end));
    [(first, true), (last, false)]
        .into_iter()
        .filter_map(|(c, is_before)| Some((*c?, is_before)))
}

/// A repetition `[s, e]` found beside the kept cycle `anchor`, as a locked
/// cycle with the anchor's statistics, when it lasts 0.5 to 1.6 times
/// `reference` (the window's median pulse, or the period) and lies inside
/// the window `w` (1e-9 s of slack).
fn edge_cycle(anchor: &Cycle, s: f64, e: f64, reference: f64, w: [f64; 2]) -> Option<Cycle> {
    let duration = e - s;
    ((0.5 * reference..=1.6 * reference).contains(&duration)
        && s >= w[0] - 1e-9
        && e <= w[1] + 1e-9)
        .then_some(Cycle {
            start: s,
            end: e,
            stats: CycleStats {
                duration,
                ..anchor.stats
            },
            locked: true,
        })
}

/// Complete pulses of `y` (clock `a + k dt`, rising from the rest) in
/// `[s, e]`, beside the kept pulse `anchor` (`[start, end]`; the stretch
/// lies before it when `before`), as `(start, end)` in time order from the
/// anchor outwards: with `lo` and `H` the minimum and range of `y` over the
/// anchor, scanning away from the anchor (past its own tail above
/// `lo + 0.1 H`), each rise through `lo + 0.4 H` that falls back below
/// `lo + 0.1 H` inside the stretch is a pulse; its bounds are
/// [`pulse_bounds`] of the stretch from the rest before it to the next rise
/// through `lo + 0.4 H` (or the stretch's end). A pulse cut by the
/// stretch's end is not one. (Simulated drilling with rests, approach,
/// retreat and a ±30 % spread, seeds 1–25: the last pushes of a trial
/// after the oscillator lost its wraps.)
fn edge_pulses(
    y: &[f64],
    a: f64,
    dt: f64,
    s: f64,
    e: f64,
    anchor: [f64; 2],
    before: bool,
) -> Vec<(f64, f64)> {
    let mut out = Vec::new();
    let n = y.len();
    if n < 4 {
        return out;
    }
    let idx = |t: f64| (((t - a) / dt).round().max(0.0) as usize).min(n - 1);
    let (i0, i1) = (idx(s), idx(e));
    let (c0, c1) = (idx(anchor[0]), idx(anchor[1]));
    if i1 < i0 + 4 || c1 <= c0 {
        return out;
    }
    let (lo, hi) = y[c0..=c1]
        .iter()
        .fold((f64::INFINITY, f64::NEG_INFINITY), |(l, h), v| {
            (l.min(*v), h.max(*v))
        });
    let h = hi - lo;
    if !(h.is_finite() && h > 0.0) {
        return out;
    }
    let q: Vec<f64> = if before {
        y[i0..=i1].iter().rev().copied().collect()
    } else {
        y[i0..=i1].to_vec()
    };
    let (t10, t40) = (lo + 0.1 * h, lo + 0.4 * h);
    let m = q.len();
    let mut k = 0;
    while k < m && q[k] >= t10 {
        k += 1;
    }
    // `k`: where the previous pulse fell below 10 %; each pulse is taken
    // from the middle of the rest before it to the middle of the rest
    // after it (to the stretch's end after the last).
    let mut from = k;
    while k < m {
        let Some(r) = (k..m).find(|&j| q[j] >= t40) else {
            break;
        };
        let Some(f) = (r..m).find(|&j| q[j] < t10) else {
            break;
        };
        let next = (f..m).find(|&j| q[j] >= t40);
        let to = next.map_or(m - 1, |nx| (f + nx) / 2);
        let start = from.max((k + r) / 2).min(r);
        if let Some((ps, pe)) = pulse_bounds(&q, 0.0, 1.0, start as f64, to as f64, 1.0) {
            out.push(if before {
                (a + (i1 as f64 - pe) * dt, a + (i1 as f64 - ps) * dt)
            } else {
                (a + (i0 as f64 + ps) * dt, a + (i0 as f64 + pe) * dt)
            });
        }
        from = to;
        k = f;
    }
    out
}

/// A repetition beside the window's first (`before`) or last kept cycle
/// `anchor` (`[start, end]`) that no pass completed as a cycle, as
/// `(start, end)`: the latest (earliest, after the last cycle) sample of
/// `y` (clock `a + k dt`) inside the window `w`, 0.5 to 1.6 periods from
/// the anchor's start (end), that is the extreme (`start_at` maximum or
/// minimum) of `y` within ±0.1 periods and lies in the quarter of the
/// anchor's range at that extreme, provided that the motion between it and
/// the anchor reaches the opposite quarter (a stroke, not a rest or an
/// approach at the extreme, nor the noise of a rest in the middle). The caller checks the duration and the window and
/// refines the outer cut ([`snap`], [`rest_onset`]). (Simulated wiping
/// with rests, approach, retreat and a ±30 % spread, seeds 1–25: the
/// first, short stroke of a group that the oscillator had not yet
/// locked onto.)
#[allow(clippy::too_many_arguments)]
fn edge_repetition(
    y: &[f64],
    a: f64,
    dt: f64,
    w: &[f64; 2],
    anchor: [f64; 2],
    period: f64,
    at: StartAt,
    before: bool,
) -> Option<(f64, f64)> {
    let sign = match at {
        StartAt::Maximum => 1.0,
        StartAt::Minimum => -1.0,
        _ => return None,
    };
    let n = y.len();
    if n == 0 {
        return None;
    }
    let idx = |t: f64| (((t - a) / dt).round().max(0.0) as usize).min(n - 1);
    let (w0, w1) = (idx(w[0]), idx(w[1]));
    let (c0, c1) = (idx(anchor[0]), idx(anchor[1]));
    if c1 <= c0 {
        return None;
    }
    let (lo, hi) = y[c0..=c1]
        .iter()
        .fold((f64::INFINITY, f64::NEG_INFINITY), |(l, h), v| {
            (l.min(sign * v), h.max(sign * v))
        });
    // The outer cut lies in the top quarter of the anchor's range and the
    // motion between it and the anchor dips into the bottom quarter: a
    // stroke from extreme to extreme, not the noise of a rest elsewhere.
    let (top, bottom) = (hi - 0.25 * (hi - lo), lo + 0.25 * (hi - lo));
    let half = ((0.1 * period / dt).round() as usize).max(1);
    let near = (0.5 * period / dt).round() as usize;
    let far = (1.6 * period / dt).round() as usize;
    let is_peak = |k: usize| {
        let v = sign * y[k];
        v > top
            && y[k.saturating_sub(half).max(w0)..=(k + half).min(w1)]
                .iter()
                .all(|x| sign * x <= v)
    };
    let found = if before {
        let hi_k = c0.checked_sub(near)?;
        let lo_k = c0.saturating_sub(far).max(w0);
        (lo_k..=hi_k).rev().find(|&k| is_peak(k))?
    } else {
        let lo_k = c1 + near;
        let hi_k = (c1 + far).min(w1);
        (lo_k..=hi_k).find(|&k| is_peak(k))?
    };
    let (i, j) = if before { (found, c0) } else { (c1, found) };
    if j <= i || w1 < w0 {
        return None;
    }
    let dip = y[i..=j]
        .iter()
        .map(|v| sign * v)
        .fold(f64::INFINITY, f64::min);
    if dip >= bottom {
        return None;
    }
    let t = a + found as f64 * dt;
    Some(if before {
        (t, anchor[0])
    } else {
        (anchor[1], t)
    })
}

/// A cut at `t` next to a rest moved to where the motion leaves (start) or
/// reaches (end) its extreme: near a turning point the distance from the
/// extreme grows as a power of the time from it, `d(τ) ≈ c τ^p`, with
/// `p = 2` at a sharp turn and `p = 4` where the stroke eases into or out of
/// a rest (zero velocity and acceleration at the turn). Over the samples
/// within `2r` on the stroke's side where `d` is 1 % to 15 % of the
/// window's range `range` (max − min of `y` over `w`; before `d` first exceeds 15 %; at most 64 of them),
/// `d^{1/p}` is fitted by a straight line in time for p = 2, 2.5, 3, 3.5
/// and 4; the zero of the line with the smallest rms residual (relative to
/// the span of `d^{1/p}` over 1 % to 15 %) is the cut. A fit whose slope
/// points the wrong way or whose zero lies further than `r` from `t` is
/// not used; with fewer than 4 samples or no usable fit, and for
/// `start_at` other than maximum or minimum, `t` is unchanged.
/// (Simulated wiping and sawing with rests, approach and retreat, seeds 1,
/// 2, 3, 5, 7, 11, 13: every end of a found repetition within 9.7 % of its
/// duration, where the extreme alone was up to 13.4 % off.)
#[allow(clippy::too_many_arguments)]
fn rest_onset(
    y: &[f64],
    a: f64,
    dt: f64,
    t: f64,
    r: f64,
    w: &[f64; 2],
    range: f64,
    at: StartAt,
    is_start: bool,
) -> f64 {
    let sign = match at {
        StartAt::Maximum => 1.0,
        StartAt::Minimum => -1.0,
        _ => return t,
    };
    let n = y.len();
    if n < 8 {
        return t;
    }
    let idx = |t: f64| (((t - a) / dt).round().max(0.0) as usize).min(n - 1);
    let (w0, w1) = (idx(w[0]), idx(w[1]));
    let (i0, i1) = (idx((t - r).max(w[0])), idx((t + r).min(w[1])));
    if i1 <= i0 || w1 <= w0 {
        return t;
    }
    let ext = y[i0..=i1]
        .iter()
        .map(|v| sign * v)
        .fold(f64::NEG_INFINITY, f64::max);
    if !(range > 0.0 && ext.is_finite()) {
        return t;
    }
    let k0 = idx(t);
    let dir: isize = if is_start { 1 } else { -1 };
    let reach = ((2.0 * r / dt).round() as isize).max(4);
    // (t, d) on the stroke's side of the cut.
    let mut ts = [0.0; 64];
    let mut ds = [0.0; 64];
    let mut m = 0;
    let step = (((2.0 * r / dt) / 256.0).ceil() as isize).max(1);
    let mut j = 0isize;
    while j <= reach {
        let k = k0 as isize + dir * j;
        if k < w0 as isize || k > w1 as isize {
            break;
        }
        let d = (ext - sign * y[k as usize]) / range;
        if d > 0.15 {
            break;
        }
        if d >= 0.01 && m < ts.len() {
            ts[m] = a + k as f64 * dt;
            ds[m] = d;
            m += 1;
        }
        j += step;
    }
    if m < 4 {
        return t;
    }
    // (normalised rms residual, zero) for each exponent p.
    let mut fits: [Option<(f64, f64)>; 5] = [None; 5];
    let mut ls = [0.0; 64];
    for (l, d) in ls.iter_mut().zip(&ds).take(m) {
        *l = d.ln();
    }
    let mut qs = [0.0; 64];
    for (pi, pw) in [2.0, 2.5, 3.0, 3.5, 4.0].into_iter().enumerate() {
        let (mut st, mut sq, mut stt, mut stq) = (0.0, 0.0, 0.0, 0.0);
        for i in 0..m {
            let q = (ls[i] / pw).exp();
            qs[i] = q;
            let tt = ts[i] - t;
            st += tt;
            sq += q;
            stt += tt * tt;
            stq += tt * q;
        }
        let mf = m as f64;
        let den = mf * stt - st * st;
        if den.abs() <= 0.0 {
            continue;
        }
        let beta = (mf * stq - st * sq) / den;
        let alpha = (sq - beta * st) / mf;
        if beta * dir as f64 <= 0.0 {
            continue;
        }
        let (qmin, qmax) = (0.01f64.powf(1.0 / pw), 0.15f64.powf(1.0 / pw));
        let res = (0..m)
            .map(|i| (qs[i] - alpha - beta * (ts[i] - t)).powi(2))
            .sum::<f64>()
            / mf;
        let res = res.sqrt() / (qmax - qmin);
        let t0 = t - alpha / beta;
        if (t0 - t).abs() <= r {
            fits[pi] = Some((res, t0));
        }
    }
    let best = fits
        .iter()
        .flatten()
        .copied()
        .min_by(|x, y| x.0.total_cmp(&y.0));
    best.map_or(t, |b| b.1)
}

/// The phase, of 64 evenly spaced, at which the learned series of `s`
/// (frequency Ω = `s.omega()`) best predicts the first period of `u`
/// (sampled every `dt`): the φ₀ minimising
/// `e(φ₀) = Σ_k (u_k − ŷ(φ₀ + Ω k dt))²` over the samples `k < T/dt`
/// (every `⌈len/150⌉`-th). With `ŷ(x) = Σ_{m=−M}^{M} d_m e^{imx}`
/// (`d_0 = α_0`, `d_{±h} = (α_h ∓ iβ_h)/2`), `θ_k = Ω k dt`,
/// `U_m = Σ_k u_k e^{imθ_k}` and `P_q = Σ_k e^{iqθ_k}`:
/// `e(φ₀) = Σ u_k² − 2 Re Σ_m d_m e^{imφ₀} U_m + Re Σ_q Q_q e^{iqφ₀} P_q`,
/// `Q_q = Σ_{m+m'=q} d_m d_m'` — the same sums as sample by sample, in
/// O(len·M + 64·M) instead of O(64·len·M) with a sine per term.
fn best_start_phase(s: &Afo, u: &[f64], dt: f64) -> f64 {
    let n = u.len();
    if n == 0 {
        return 0.0;
    }
    let omega = s.omega();
    let len = (((TAU / omega) / dt) as usize).clamp(1, n);
    let step = (len / 150).max(1);
    let m = s.config().harmonics.min(MAX_HARMONICS);
    let (al, be) = (s.alpha(), s.beta());
    // d_m for m = 0..=M (d_{−m} = conj d_m), as (re, im).
    let mut d = [(0.0, 0.0); MAX_HARMONICS + 1];
    d[0] = (al[0], 0.0);
    for h in 1..=m {
        d[h] = (0.5 * al[h], -0.5 * be[h]);
    }
    // U_m (m = 0..=M) and P_q (q = 0..=2M); negative indices by conjugation.
    let mut um = [(0.0, 0.0); MAX_HARMONICS + 1];
    let mut pq = [(0.0, 0.0); 2 * MAX_HARMONICS + 1];
    let mut su2 = 0.0;
    for k in (0..len).step_by(step) {
        let (s1, c1) = (omega * k as f64 * dt).sin_cos();
        let (mut c, mut sn) = (1.0, 0.0);
        for q in 0..=2 * m {
            if q <= m {
                um[q].0 += u[k] * c;
                um[q].1 += u[k] * sn;
            }
            pq[q].0 += c;
            pq[q].1 += sn;
            let cn = c * c1 - sn * s1;
            sn = sn * c1 + c * s1;
            c = cn;
        }
        su2 += u[k] * u[k];
    }
    let conj = |z: (f64, f64)| (z.0, -z.1);
    let mul = |a: (f64, f64), b: (f64, f64)| (a.0 * b.0 - a.1 * b.1, a.0 * b.1 + a.1 * b.0);
    let dm = |i: isize| {
        if i >= 0 {
            d[i as usize]
        } else {
            conj(d[(-i) as usize])
        }
    };
    let mi = m as isize;
    // Q_q for q = 0..=2M (Q_{−q} = conj Q_q: the series is real).
    let mut qq = [(0.0, 0.0); 2 * MAX_HARMONICS + 1];
    for (q, slot) in qq.iter_mut().enumerate().take(2 * m + 1) {
        let q = q as isize;
        for a in (q - mi).max(-mi)..=mi.min(q + mi) {
            let z = mul(dm(a), dm(q - a));
            slot.0 += z.0;
            slot.1 += z.1;
        }
    }
    let mut best = (f64::INFINITY, 0.0);
    for j in 0..64 {
        let phi0 = TAU * j as f64 / 64.0;
        let (s1, c1) = phi0.sin_cos();
        // Σ over m ≥ 0 of the real parts; m < 0 terms are the conjugates.
        let (mut c, mut sn) = (1.0, 0.0);
        let (mut cross, mut sq) = (0.0, 0.0);
        for q in 0..=2 * m {
            let w = if q == 0 { 1.0 } else { 2.0 };
            if q <= m {
                cross += w * mul(mul(d[q], (c, sn)), um[q]).0;
            }
            sq += w * mul(mul(qq[q], (c, sn)), pq[q]).0;
            let cn = c * c1 - sn * s1;
            sn = sn * c1 + c * s1;
            c = cn;
        }
        let e = su2 - 2.0 * cross + sq;
        if e < best.0 {
            best = (e, phi0);
        }
    }
    best.1
}

/// The pulse inside the cycle `[s, e]` of `y` (clock `a + k dt`): where
/// `q = sign·y` leaves its rest level and where it returns to it. With
/// `lo`, `H` the minimum and range of `q` over the cycle, `t₁₀` and `t₄₀`
/// are where `q` first reaches `lo + 0.1 H` and `lo + 0.4 H` (linearly
/// interpolated; a tail of the previous pulse at the cycle's start is
/// skipped first), and the start is `2 t₁₀ − t₄₀`: the zero of the line
/// through `√d` at the two crossings, exact where the force leaves the rest
/// as `d ∝ τ²` (a smooth push, e.g. a half-cosine ramp, starts so). The end
/// likewise from the cycle's end backwards. `None` when there is no such
/// pulse (flat cycle, or the two ends cross).
fn pulse_bounds(y: &[f64], a: f64, dt: f64, s: f64, e: f64, sign: f64) -> Option<(f64, f64)> {
    let n = y.len();
    if n < 4 {
        return None;
    }
    let idx = |t: f64| (((t - a) / dt).round().max(0.0) as usize).min(n - 1);
    let (i0, i1) = (idx(s), idx(e));
    if i1 < i0 + 3 {
        return None;
    }
    let q = |k: usize| sign * y[k];
    let (lo, hi) = (i0..=i1).fold((f64::INFINITY, f64::NEG_INFINITY), |(l, h), k| {
        (l.min(q(k)), h.max(q(k)))
    });
    let h = hi - lo;
    if !(h.is_finite() && h > 0.0) {
        return None;
    }
    let (t10, t40) = (lo + 0.1 * h, lo + 0.4 * h);
    // Time at which q crosses `thr` between samples `k` (below) and `j`.
    let cross = |k: usize, j: usize, thr: f64| {
        let (qa, qb) = (q(k), q(j));
        let f = if qb != qa {
            ((thr - qa) / (qb - qa)).clamp(0.0, 1.0)
        } else {
            0.0
        };
        a + (k as f64 + f * (j as f64 - k as f64)) * dt
    };
    // Forward: skip a tail above 10 %, then the first rise through 10 %
    // and 40 %.
    let mut k = i0;
    while k < i1 && q(k) >= t10 {
        k += 1;
    }
    // The 10 % crossing is the last one before the 40 % crossing: noise of
    // the rest that touches 10 % earlier is not the rise.
    let lo_k = k;
    let mut up = None;
    while k < i1 {
        if q(k + 1) >= t40 {
            let mut j = k;
            while j > lo_k && q(j) >= t10 {
                j -= 1;
            }
            if q(j) < t10 {
                up = Some((cross(j, j + 1, t10), cross(k, k + 1, t40)));
            }
            break;
        }
        k += 1;
    }
    let mut k = i1;
    while k > i0 && q(k) >= t10 {
        k -= 1;
    }
    let hi_k = k;
    let mut down = None;
    while k > i0 {
        if q(k - 1) >= t40 {
            let mut j = k;
            while j < hi_k && q(j) >= t10 {
                j += 1;
            }
            if q(j) < t10 {
                down = Some((cross(j, j - 1, t10), cross(k, k - 1, t40)));
            }
            break;
        }
        k -= 1;
    }
    let ((u10, u40), (d10, d40)) = (up?, down?);
    let start = (2.0 * u10 - u40).max(s).min(u10);
    let end = (2.0 * d10 - d40).min(e).max(d10);
    (end > start && d40 > u40).then_some((start, end))
}

/// Width of the band of [`rest_level`], as a fraction of the signal's range
/// over the active windows.
const REST_BAND: f64 = 0.05;

/// The rest level of a pulse train `y` (push, hold, release, rest): the
/// median of the samples in the densest band of width `w`. The band is
/// found on a grid of `w/8` (at most [`REST_BINS`] bins over the range of
/// `y`; `k` = 8 bins, fewer where the grid is capped): the first run of `k`
/// bins that holds the most samples. O(n), no sort; a long `y` is read at
/// every `⌈n / REST_SAMPLES⌉`-th sample ([`REST_SAMPLES`]).
///
/// Why the densest band: the rest is one level, the same from push to push
/// (the force the tool rests with), while each hold has the level of its
/// own push; so the rest's band holds more samples than any hold's even
/// where holds and rests last alike, wherever the recording starts and ends
/// (a push cut at either end adds less than one hold). The mean of the
/// first and last 5 % of the recording, the earlier estimate, lies in the
/// holds when the recording starts and ends mid-push (test
/// `rest_level_is_the_rest_of_pushes_cut_mid_hold`). `y` with no finite
/// value: 0; `w` not positive and finite or the range within `w`: the
/// median of `y`.
fn rest_level(y: &[f64], w: f64) -> f64 {
    let stride = y.len().div_ceil(REST_SAMPLES).max(1);
    let samples = || y.iter().step_by(stride).copied().filter(|v| v.is_finite());
    let (lo, hi) = samples().fold((f64::INFINITY, f64::NEG_INFINITY), |(l, h), v| {
        (l.min(v), h.max(v))
    });
    let median = |mut v: Vec<f64>| -> f64 {
        if v.is_empty() {
            return 0.0;
        }
        let m = v.len() / 2;
        *v.select_nth_unstable_by(m, f64::total_cmp).1
    };
    if lo > hi {
        return 0.0;
    }
    if !(w.is_finite() && w > 0.0 && hi - lo > w) {
        return median(samples().collect());
    }
    let mut h = w / 8.0;
    if (hi - lo) / h > REST_BINS as f64 {
        h = (hi - lo) / REST_BINS as f64;
    }
    let k = ((w / h).floor() as usize).max(1);
    let nb = ((hi - lo) / h).floor() as usize + 1;
    let inv = 1.0 / h;
    let bin = |v: f64| (((v - lo) * inv) as usize).min(nb - 1);
    let mut counts = vec![0u32; nb];
    for v in samples() {
        counts[bin(v)] += 1;
    }
    let mut run: u64 = counts[..k.min(nb)].iter().map(|c| u64::from(*c)).sum();
    let (mut best, mut at) = (run, 0);
    for s in 1..nb.saturating_sub(k - 1) {
        run = run + u64::from(counts[s + k - 1]) - u64::from(counts[s - 1]);
        if run > best {
            best = run;
            at = s;
        }
    }
    let band = at..at + k;
    median(samples().filter(|v| band.contains(&bin(*v))).collect())
}

/// At most this many samples (every `⌈n / REST_SAMPLES⌉`-th) are read by
/// [`rest_level`]: 82 s at 200 Hz in full, 10 minutes every 8th (25 Hz,
/// still some 40 samples in every rest).
const REST_SAMPLES: usize = 16_384;

/// At most this many bins in [`rest_level`]'s grid.
const REST_BINS: usize = 1 << 16;

/// Samples this close to the extreme (fraction of the window's range) count
/// as the feature for [`snap`].
const SNAP_TOLERANCE: f64 = 0.002;

/// The signal choice with what was computed on the way.
struct Chosen {
    choice: SignalChoice,
    /// The period in each trial, when computed from the coarse velocity
    /// of the chosen column.
    periods: Option<Vec<Option<Periodicity>>>,
    /// That coarse velocity in each trial (a recorded motion axis).
    coarse: Option<Vec<Coarse>>,
    /// The force columns were not scored (none could be chosen), so
    /// `choice.tried` lacks them.
    forces_skipped: bool,
}

/// The cycles of one active window.
struct WindowCycles {
    kept: Vec<Cycle>,
    rejected: Vec<Rejected>,
    converged_at: Option<f64>,
    forward: (usize, usize),
    best_error: f64,
}

impl AfoSegmenter {
    /// A segmenter with `params` (not validated: use the recipe build for
    /// checked parameters).
    pub fn new(params: AfoParams) -> Self {
        AfoSegmenter {
            params,
            signal_at: Location::file("<defaults>").key("segmenter.signal"),
        }
    }

    fn criteria(&self) -> Criteria {
        Criteria {
            window_cycles: self.params.window_cycles,
            frequency_tolerance: self.params.frequency_tolerance,
            error_tolerance: self.params.error_tolerance,
            min_amplitude: self.params.min_amplitude,
        }
    }

    fn check_signal(&self, s: &str, trials: &[Trial]) -> Result<()> {
        for t in trials {
            if t.motion.column(s).is_none() && t.force.column(s).is_none() {
                let avail: Vec<&str> = t
                    .motion
                    .names
                    .iter()
                    .chain(&t.force.names)
                    .map(String::as_str)
                    .filter(|n| *n != "t")
                    .collect();
                return Err(Error::Recipe(RecipeError::one(
                    self.signal_at.clone(),
                    format!(
                        "signal `{s}` is not a column of trial `{}`; available: {}",
                        t.name,
                        avail.join(", ")
                    ),
                )));
            }
        }
        Ok(())
    }

    /// The signal used for all trials: `signal`, or the candidate whose
    /// velocity repeats most clearly — the mean autocorrelation strength
    /// over the trials ([`taskframe_core::segmentation::period`]) within 0.1
    /// of the largest, and of those the largest velocity energy — among the
    /// motion axes `x`, `y`, `z` and `pc1`, the projection of the motion
    /// onto the first principal component of its velocity (the main
    /// direction of the strokes in the motion plane). Variance does not
    /// decide: an approach along z has the most variance and no period.
    /// A force column whose level repeats more clearly than every motion
    /// candidate by [`FORCE_MARGIN`] is chosen instead (drilling), with
    /// [`SignalChoice::pulses`] set.
    pub fn choose(&self, trials: &[Trial]) -> Result<SignalChoice> {
        self.choose_with_periods(trials, true).map(|c| c.choice)
    }

    /// [`AfoSegmenter::choose`] and, when the choice is a recorded motion
    /// axis, the period [`period`] found in each trial's coarse velocity of
    /// it and that coarse velocity (the same input [`AfoSegmenter::analyze`]
    /// computes them from). With `all_forces` false the force columns are
    /// not scored when none can be chosen (a strength is at most 1, so
    /// none beats a motion candidate of strength `1 − FORCE_MARGIN` or more
    /// by [`FORCE_MARGIN`]); the choice is the same, but its
    /// [`SignalChoice::tried`] then lacks them ([`Chosen::forces_skipped`]).
    fn choose_with_periods(&self, trials: &[Trial], all_forces: bool) -> Result<Chosen> {
        if let Some(s) = &self.params.signal {
            self.check_signal(s, trials)?;
            return Ok(Chosen {
                choice: SignalChoice::column(s),
                periods: None,
                coarse: None,
                forces_skipped: false,
            });
        }
        let xyz = ["x", "y", "z"];
        if !trials
            .iter()
            .all(|t| xyz.iter().all(|c| t.motion.column(c).is_some()))
        {
            return Err(AfoError::NoMotionAxes.into());
        }
        let coarse_of =
            |t: &Trial, c: &SignalChoice| signal_samples(t, c).map(|(tt, y)| coarse(t, tt, &y));
        // Velocity covariance of x, y, z pooled over trials.
        let mut cov = [[0.0; 3]; 3];
        let mut cols: Vec<[Coarse; 3]> = Vec::new();
        for t in trials {
            let cs: Vec<Coarse> = xyz
                .iter()
                .filter_map(|c| coarse_of(t, &SignalChoice::column(c)))
                .collect();
            let n = cs.iter().map(|c| c.velocity.len()).min().unwrap_or(0);
            for (i, row) in cov.iter_mut().enumerate() {
                for (j, v) in row.iter_mut().enumerate() {
                    *v += (0..n)
                        .map(|k| cs[i].velocity[k] * cs[j].velocity[k])
                        .sum::<f64>();
                }
            }
            let mut it = cs.into_iter();
            if let (Some(a), Some(b), Some(c)) = (it.next(), it.next(), it.next()) {
                cols.push([a, b, c]);
            }
        }
        let mut candidates: Vec<SignalChoice> =
            xyz.iter().map(|c| SignalChoice::column(c)).collect();
        if let Some(d) = principal_direction(&cov) {
            candidates.push(SignalChoice {
                name: "pc1".into(),
                direction: Some(d),
                tried: Vec::new(),
                pulses: false,
            });
        }
        let mut tried = Vec::new();
        // (candidate, strength, velocity energy)
        let mut scored: Vec<(usize, f64, f64)> = Vec::new();
        // Per candidate, the period in each trial when computed from the
        // coarse velocity of a recorded column.
        let mut found: Vec<Option<Vec<Option<Periodicity>>>> = Vec::new();
        for (ci, c) in candidates.iter().enumerate() {
            let mut total = 0.0;
            let mut energy = 0.0;
            let mut all = true;
            let mut per_trial = Some(Vec::with_capacity(trials.len()));
            for (ti, t) in trials.iter().enumerate() {
                if c.direction.is_some() || cols.get(ti).is_none() {
                    per_trial = None;
                }
                let v = match (c.direction, cols.get(ti)) {
                    (Some(d), Some(cs)) => {
                        let n = cs.iter().map(|c| c.velocity.len()).min().unwrap_or(0);
                        let rate = cs[0].rate;
                        let v: Vec<f64> = (0..n)
                            .map(|k| (0..3).map(|i| d[i] * cs[i].velocity[k]).sum())
                            .collect();
                        (v, rate)
                    }
                    (None, Some(cs)) => (cs[ci].velocity.clone(), cs[ci].rate),
                    _ => match coarse_of(t, c) {
                        Some(k) => (k.velocity, k.rate),
                        None => {
                            all = false;
                            continue;
                        }
                    },
                };
                energy += v.0.iter().map(|x| x * x).sum::<f64>() / v.0.len().max(1) as f64;
                let f = period(&v.0, v.1, PERIOD_RANGE.0, PERIOD_RANGE.1);
                match f {
                    Some(p) => total += p.strength,
                    None => all = false,
                }
                if let Some(pt) = per_trial.as_mut() {
                    pt.push(f);
                }
            }
            found.push(per_trial);
            let score = all.then(|| total / trials.len() as f64);
            tried.push((c.name.clone(), score));
            if let Some(sc) = score {
                scored.push((ci, sc, energy));
            }
        }
        // Candidates within 0.1 of the strongest repeat equally well; of
        // those the one that moves most (a harmonic such as the kerf's
        // z = x²/2R repeats as clearly but barely moves), a recorded axis
        // before the projection unless the projection moves 10 % more.
        let top = scored.iter().map(|s| s.1).fold(f64::NEG_INFINITY, f64::max);
        let best = scored
            .iter()
            .filter(|s| s.1 >= top - 0.1)
            .map(|&(ci, _, e)| {
                (
                    ci,
                    if candidates[ci].direction.is_some() {
                        e / 1.1
                    } else {
                        e
                    },
                )
            })
            .max_by(|a, b| a.1.total_cmp(&b.1));
        // Force columns: by the periodicity of their level. Chosen only
        // when one repeats more clearly than every motion candidate by
        // `FORCE_MARGIN` (drilling: the motion barely moves, the force is
        // a train of pushes).
        let motion_top = if top.is_finite() { top } else { 0.0 };
        let forces_skipped = !all_forces && motion_top + FORCE_MARGIN >= 1.0;
        if !forces_skipped {
            if let Some((name, score, per_trial)) = self.best_force(trials, &mut tried) {
                if score > motion_top + FORCE_MARGIN {
                    let mut choice = SignalChoice::column(&name);
                    choice.pulses = true;
                    choice.tried = tried;
                    return Ok(Chosen {
                        choice,
                        periods: Some(per_trial),
                        coarse: None,
                        forces_skipped,
                    });
                }
            }
        }
        // Nothing repeats: the per-trial analysis of `x` explains it.
        let i = best.map_or(0, |b| b.0);
        let periods = found.swap_remove(i);
        // The coarse velocity of a recorded axis in every trial.
        let coarse = (i < 3 && periods.is_some() && cols.len() == trials.len())
            .then(|| {
                cols.into_iter()
                    .map(|c| c.into_iter().nth(i))
                    .collect::<Option<Vec<_>>>()
            })
            .flatten();
        let mut choice = if best.is_some() {
            candidates.swap_remove(i)
        } else {
            SignalChoice::column("x")
        };
        choice.tried = tried;
        Ok(Chosen {
            choice,
            periods,
            coarse,
            forces_skipped,
        })
    }

    /// The force column (of `fx fy fz tx ty tz`, those every trial has)
    /// whose coarse level (bin means over the common span, mean removed)
    /// repeats most clearly: its name, the mean autocorrelation strength
    /// over the trials and the period in each trial. Every column tried is
    /// added to `tried` (`None`: no period in some trial).
    #[allow(clippy::type_complexity)]
    fn best_force(
        &self,
        trials: &[Trial],
        tried: &mut Vec<(String, Option<f64>)>,
    ) -> Option<(String, f64, Vec<Option<Periodicity>>)> {
        let mut best: Option<(String, f64, Vec<Option<Periodicity>>)> = None;
        let mut lease = Lease::take();
        for a in Axis::ALL {
            let name = a.force();
            if trials.is_empty() || !trials.iter().all(|t| t.force.column(name).is_some()) {
                continue;
            }
            let mut per_trial = Vec::with_capacity(trials.len());
            let mut total = 0.0;
            let mut all = true;
            for t in trials {
                let col = t.force.column(name).unwrap_or(&[]);
                let (a, b) = t.common_span();
                let rate = coarse_rate(b - a);
                // At most about 4 samples per coarse bin: a 500 Hz force
                // is taken every 12th sample on a 10 Hz clock.
                let ft = &t.force.t;
                let span = ft.last().copied().unwrap_or(0.0) - ft.first().copied().unwrap_or(0.0);
                let fr = if span > 0.0 {
                    (ft.len() - 1) as f64 / span
                } else {
                    0.0
                };
                let stride = ((fr / (4.0 * rate)).floor() as usize).max(1);
                let c = if stride > 1 {
                    // The thread's buffers ([`Scratch`]; free while the
                    // signal is chosen).
                    let Scratch { y: ts, u: ys } = &mut lease.0;
                    ts.clear();
                    ts.extend(ft.iter().step_by(stride).copied());
                    ys.clear();
                    ys.extend(col.iter().step_by(stride).copied());
                    Coarse::levels(ts, ys, a, b, rate)
                } else {
                    Coarse::levels(ft, col, a, b, rate)
                };
                let m = c.velocity.iter().sum::<f64>() / c.velocity.len().max(1) as f64;
                let level: Vec<f64> = c.velocity.iter().map(|v| v - m).collect();
                let f = period(&level, c.rate, PERIOD_RANGE.0, PERIOD_RANGE.1);
                match f {
                    Some(p) => total += p.strength,
                    None => all = false,
                }
                per_trial.push(f);
            }
            let score = all.then(|| total / trials.len() as f64);
            tried.push((name.to_string(), score));
            if let Some(sc) = score {
                if best.as_ref().is_none_or(|b| sc > b.1) {
                    best = Some((name.to_string(), sc, per_trial));
                }
            }
        }
        best
    }

    /// The name of the signal used for all trials (see
    /// [`AfoSegmenter::choose`]).
    pub fn choose_signal(&self, trials: &[Trial]) -> Result<String> {
        self.choose(trials).map(|c| c.name)
    }

    /// Runs the oscillator over one trial's column `signal` and returns its
    /// segments and diagnostics.
    pub fn analyze_trial(&self, trial: &Trial, signal: &str) -> Result<TrialAnalysis> {
        self.check_signal(signal, std::slice::from_ref(trial))?;
        self.analyze(trial, &SignalChoice::column(signal))
    }

    /// Runs the oscillator over one trial's chosen signal: period by
    /// autocorrelation, active windows, then per window a forward and (with
    /// `passes = 2`) a backward pass; keeps the locked cycles inside the
    /// windows.
    pub fn analyze(&self, trial: &Trial, choice: &SignalChoice) -> Result<TrialAnalysis> {
        self.analyze_with(trial, choice, None, None)
    }

    /// [`AfoSegmenter::analyze`] with the period of the trial's coarse
    /// velocity of the signal (`found`) and that velocity (`cv`) when
    /// already known.
    fn analyze_with(
        &self,
        trial: &Trial,
        choice: &SignalChoice,
        found: Option<Option<Periodicity>>,
        cv: Option<Coarse>,
    ) -> Result<TrialAnalysis> {
        let p = &self.params;
        let signal = choice.name.as_str();
        // The candidates' text only for an error (formatting every
        // strength costs more than a short trial's analysis).
        let not_periodic = |why: String| -> Error {
            let tried = if choice.tried.is_empty() {
                String::new()
            } else {
                format!("; signals tried: {}", choice.tried_text())
            };
            AfoError::NotPeriodic {
                signal: signal.to_string(),
                trial: trial.name.clone(),
                why,
                tried,
            }
            .into()
        };
        let (st, col) = signal_samples(trial, choice).ok_or_else(|| {
            Error::Recipe(RecipeError::one(
                self.signal_at.clone(),
                format!(
                    "signal `{signal}` is not a column of trial `{}`",
                    trial.name
                ),
            ))
        })?;
        let (a, b) = trial.common_span();
        let rate = p.rate_hz;
        let dt = 1.0 / rate;
        if b.is_nan() || a.is_nan() || b <= a {
            return Err(not_periodic("empty recording".into()));
        }
        let n = ((b - a) * rate).floor() as usize + 1;
        // The thread's buffers ([`Scratch`]), given back at the end (an
        // early return gives back empty ones: the next call allocates).
        let mut lease = Lease::take();
        let mut y = std::mem::take(&mut lease.0.y);
        let total = resample_into(st, &col, a, dt, n, &mut y);
        let mean = total / n as f64;
        let sd = (y.iter().map(|v| (v - mean) * (v - mean)).sum::<f64>() / n as f64).sqrt();
        if !(sd.is_finite() && sd > 1e-12 * mean.abs().max(1e-300)) {
            return Err(not_periodic("the signal is constant".into()));
        }
        // Period and active windows from the coarse velocity.
        let cv = cv.unwrap_or_else(|| coarse(trial, st, &col));
        let found =
            found.unwrap_or_else(|| period(&cv.velocity, cv.rate, PERIOD_RANGE.0, PERIOD_RANGE.1));
        let hint = match (p.frequency_hint_hz, found) {
            (Some(h), _) => h,
            (None, Some(f)) => 1.0 / f.period_s,
            (None, None) => {
                return Err(not_periodic(format!(
                    "no period between {} s and {} s in the autocorrelation of its velocity",
                    PERIOD_RANGE.0, PERIOD_RANGE.1
                )))
            }
        };
        if hint * 20.0 > rate {
            return Err(not_periodic(format!(
                "frequency {hint:.3} Hz is above rate_hz/20 = {:.3} Hz",
                rate / 20.0
            )));
        }
        let period_s = 1.0 / hint;
        let strength = found.map_or(0.0, |f| f.strength);
        let coarse_windows = active_windows(&cv.velocity, period_s * cv.rate);
        let margin = 0.25 * period_s;
        let windows: Vec<[f64; 2]> = if coarse_windows.is_empty() {
            vec![[a, b]]
        } else {
            coarse_windows
                .iter()
                .map(|w| {
                    [
                        (cv.time(w[0]) - 0.5 / cv.rate - margin).max(a),
                        (cv.time(w[1] - 1) + 0.5 / cv.rate + margin).min(b),
                    ]
                })
                .collect()
        };
        let idx = |t: f64| (((t - a) * rate).round().max(0.0) as usize).min(n - 1);
        // Pulses (a force chosen automatically): the rest is the level the
        // signal dwells at most densely ([`rest_level`], whatever the
        // recording starts and ends with); pulses rise from it or fall from
        // it (`flip`). Pulses that fall are negated (exactly) so
        // that the oscillator and the cuts see rising ones: a recording
        // and its negative give the same cycles. Cycles are cut at the
        // fundamental's minimum (on the rest's side).
        let flip = if choice.pulses {
            let (lo, hi) = windows
                .iter()
                .fold((f64::INFINITY, f64::NEG_INFINITY), |(l, h), w| {
                    y[idx(w[0])..=idx(w[1])]
                        .iter()
                        .fold((l, h), |(l, h), v| (l.min(*v), h.max(*v)))
                });
            let base = rest_level(&y, REST_BAND * (hi - lo));
            base - lo > hi - base
        } else {
            false
        };
        let mut mean = mean;
        if flip {
            y.iter_mut().for_each(|v| *v = -*v);
            mean = -mean;
        }
        // Normalise with the statistics of the active part.
        let (mut s1, mut s2, mut cnt) = (0.0, 0.0, 0usize);
        for w in &windows {
            for v in &y[idx(w[0])..=idx(w[1])] {
                s1 += v;
                s2 += v * v;
                cnt += 1;
            }
        }
        let wm = s1 / cnt as f64;
        let wsd = (s2 / cnt as f64 - wm * wm).max(0.0).sqrt();
        let (wm, wsd) = if wsd > 1e-12 * wm.abs().max(1e-300) {
            (wm, wsd)
        } else {
            (mean, sd)
        };
        let mut u = std::mem::take(&mut lease.0.u);
        u.clear();
        u.extend(y.iter().map(|v| (v - wm) / wsd));
        let delta = if choice.pulses {
            StartAt::Minimum.delta()
        } else {
            p.start_at.delta()
        };
        let mut kept = Vec::new();
        let mut rejected = Vec::new();
        let mut converged_at = None;
        let mut forward = (0, 0);
        let mut best_error = f64::INFINITY;
        let mut window_notes = Vec::new();
        // Pieces of a cycle cut at its interior extremes, and the cuts.
        let mut pieces: Vec<Cycle> = Vec::new();
        let mut cuts: Vec<f64> = Vec::new();
        // Max − min of the signal over each window ([`window_range`]).
        let mut ranges = Vec::with_capacity(windows.len());
        // Learning: one forward pass over the windows joined end to end (at
        // most their first `LEARN_PERIODS` periods) learns the shape
        // (Fourier series) and frequency, so that each window, however
        // short, starts from a learned oscillator.
        let learned = if windows.len() > 1 {
            let cfg = AfoConfig::scaled(hint, p.coupling, p.learning_rate, p.harmonics);
            let mut afo = Afo::new(cfg);
            let mut budget = (LEARN_PERIODS * period_s * rate).ceil() as usize;
            for w in &windows {
                let part = &u[idx(w[0])..=idx(w[1])];
                let part = &part[..part.len().min(budget)];
                afo.step_all(part, dt);
                budget -= part.len();
            }
            Some(afo)
        } else {
            None
        };
        for w in &windows {
            // A fresh oscillator starts one period before the window, a
            // learned one at the window from the best-fitting phase; when
            // that start rejects a cycle, also from the three phases a
            // quarter cycle apart, and the start that keeps the most cycles
            // (then the smallest error) is used.
            let i0 = idx(w[0] - if learned.is_some() { 0.0 } else { period_s });
            let i1 = idx(w[1] + period_s);
            let phi0 = learned
                .as_ref()
                .map_or(0.0, |l| best_start_phase(l, &u[i0..=i1], dt));
            let run = |shift: f64| {
                self.run_window(
                    &u[i0..=i1],
                    a + i0 as f64 * dt,
                    hint,
                    dt,
                    b,
                    learned.as_ref().map(|l| (l, phi0 + shift)),
                    delta,
                )
            };
            let first = run(0.0);
            let r = if learned.is_some() && !first.rejected.is_empty() {
                [FRAC_PI_2, PI, 3.0 * FRAC_PI_2]
                    .into_iter()
                    .map(run)
                    .chain(std::iter::once(first))
                    .max_by(|x, y| {
                        let q = |r: &WindowCycles| {
                            r.kept.iter().map(|c| c.stats.rel_error).sum::<f64>()
                        };
                        x.kept.len().cmp(&y.kept.len()).then(q(y).total_cmp(&q(x)))
                    })
                    .expect("four starts")
            } else {
                first
            };
            forward.0 += r.forward.0;
            forward.1 += r.forward.1;
            best_error = best_error.min(r.best_error);
            if converged_at.is_none() {
                converged_at = r.converged_at;
            }
            if r.converged_at.is_none() {
                window_notes.push(format!(
                    "window [{:.2}, {:.2}] s: {} of {} cycles locked, never {} in a row",
                    w[0], w[1], r.forward.1, r.forward.0, p.window_cycles
                ));
            }
            let range = window_range(&y, a, dt, w);
            ranges.push(range);
            let before = kept.len();
            for c0 in r.kept {
                // A cycle longer than 1.6 periods is either one long
                // repetition or several merged by a missed wrap: cut at its
                // interior extremes ([`interior_extremes`]), each piece (one
                // repetition, no extreme inside) kept up to 2 periods.
                pieces.clear();
                let long = c0.end - c0.start > 1.6 * period_s
                    && !choice.pulses
                    && p.snap
                    && matches!(p.start_at, StartAt::Maximum | StartAt::Minimum);
                if long {
                    cuts.clear();
                    cuts.push(c0.start);
                    interior_extremes(&y, a, dt, c0.start, c0.end, period_s, p.start_at, &mut cuts);
                    cuts.push(c0.end);
                    cuts.sort_by(f64::total_cmp);
                    for k in 1..cuts.len() {
                        pieces.push(Cycle {
                            start: cuts[k - 1],
                            end: cuts[k],
                            stats: CycleStats {
                                duration: cuts[k] - cuts[k - 1],
                                ..c0.stats
                            },
                            locked: c0.locked,
                        });
                    }
                } else {
                    pieces.push(c0);
                }
                let max_periods = if long { MAX_SINGLE_PERIODS } else { 1.6 };
                for mut c in pieces.drain(..) {
                    let dur = c.end - c.start;
                    if !(0.5 * period_s..=max_periods * period_s).contains(&dur) {
                        rejected.push(Rejected {
                        start: c.start,
                        end: c.end,
                        reason: if long {
                            format!(
                                "duration {dur:.3} s outside 0.5 to {max_periods} times the period {period_s:.3} s (one repetition: no extreme inside)"
                            )
                        } else {
                            format!(
                                "duration {dur:.3} s outside 0.5 to 1.6 times the period {period_s:.3} s (a missed or extra wrap)"
                            )
                        },
                    });
                        continue;
                    }
                    if choice.pulses {
                        match pulse_bounds(&y, a, dt, c.start, c.end, 1.0) {
                            Some((s, e)) => {
                                c.start = s;
                                c.end = e;
                            }
                            None => {
                                rejected.push(Rejected {
                                    start: c.start,
                                    end: c.end,
                                    reason: "no pulse from the rest level in the cycle".into(),
                                });
                                continue;
                            }
                        }
                    } else if p.snap {
                        let r = 0.25 * period_s;
                        c.start = snap(&y, a, dt, c.start, r, w, p.start_at, range);
                        c.end = snap(&y, a, dt, c.end, r, w, p.start_at, range);
                    }
                    // A piece of a cut cycle is a repetition only when it
                    // swings from extreme to extreme (after snapping).
                    if long {
                        let ex = excursion(&y, a, dt, c.start, c.end, p.start_at);
                        if ex < MIN_PIECE_EXCURSION * range {
                            rejected.push(Rejected {
                                start: c.start,
                                end: c.end,
                                reason: format!(
                                    "a piece of a cut cycle that does not swing from extreme to extreme ({:.0} % of the window's range, under {:.0} %)",
                                    100.0 * ex / range,
                                    100.0 * MIN_PIECE_EXCURSION
                                ),
                            });
                            continue;
                        }
                    }
                    if c.start >= w[0] - 1e-9 && c.end <= w[1] + 1e-9 && c.end > c.start {
                        kept.push(c);
                    } else {
                        rejected.push(Rejected {
                            start: c.start,
                            end: c.end,
                            reason: format!(
                                "outside the active window [{:.3}, {:.3}] s",
                                w[0], w[1]
                            ),
                        });
                    }
                }
            }
            // With several windows, each started at its beginning from the
            // learned oscillator, the first repetition of a window (after a
            // rest or the approach) and its last one may lie where neither
            // pass completed a cycle: found from the signal beside the
            // window's first and last kept cycles ([`edge_repetition`]).
            // (One window: the oscillator starts a period before it and the
            // backward pass covers its first cycles.)
            let mut added: Vec<Cycle> = Vec::new();
            if choice.pulses && p.passes >= 2 {
                // Pulses beside the first and last kept ones that no pass
                // completed as a cycle ([`edge_pulses`]), of 0.5 to 1.6
                // times the median duration of the window's kept pulses.
                let here = &kept[before..];
                let mut durs: Vec<f64> = here.iter().map(|c| c.end - c.start).collect();
                durs.sort_by(f64::total_cmp);
                let med = durs.get(durs.len() / 2).copied().unwrap_or(0.0);
                for (anchor, is_before) in first_and_last(here) {
                    let (s, e) = if is_before {
                        (w[0], anchor.start)
                    } else {
                        (anchor.end, w[1])
                    };
                    for (ps, pe) in
                        edge_pulses(&y, a, dt, s, e, [anchor.start, anchor.end], is_before)
                    {
                        added.extend(edge_cycle(&anchor, ps, pe, med, *w));
                    }
                }
            }
            if learned.is_some()
                && !choice.pulses
                && p.snap
                && matches!(p.start_at, StartAt::Maximum | StartAt::Minimum)
            {
                for (anchor, is_before) in first_and_last(&kept[before..]) {
                    let Some((s, e)) = edge_repetition(
                        &y,
                        a,
                        dt,
                        w,
                        [anchor.start, anchor.end],
                        period_s,
                        p.start_at,
                        is_before,
                    ) else {
                        continue;
                    };
                    let r = 0.25 * period_s;
                    let (s, e) = if is_before {
                        (snap(&y, a, dt, s, r, w, p.start_at, range), e)
                    } else {
                        (s, snap(&y, a, dt, e, r, w, p.start_at, range))
                    };
                    added.extend(edge_cycle(&anchor, s, e, period_s, *w));
                }
            }
            let mut r_rejected = r.rejected;
            for c in &added {
                // A rejection the added repetition covers by more than half
                // is no longer one.
                r_rejected.retain(|x| {
                    (c.end.min(x.end) - c.start.max(x.start)).max(0.0) <= 0.5 * (x.end - x.start)
                });
            }
            kept.extend(added);
            rejected.extend(
                r_rejected
                    .into_iter()
                    .filter(|c| c.end > w[0] && c.start < w[1]),
            );
        }
        kept.sort_by(|x, y| x.start.total_cmp(&y.start));
        // Cuts moved apart by snapping meet in the middle; a cycle that
        // overlaps the previous one by more than a quarter is dropped.
        let mut clean: Vec<Cycle> = Vec::with_capacity(kept.len());
        for mut c in kept {
            if let Some(l) = clean.last_mut() {
                let o = l.end - c.start;
                if o > 0.25 * (c.end - c.start) {
                    rejected.push(Rejected {
                        start: c.start,
                        end: c.end,
                        reason: format!(
                            "overlaps the previous cycle [{:.3}, {:.3}] s by {o:.3} s",
                            l.start, l.end
                        ),
                    });
                    continue;
                }
                // Pulses keep their own ends (the rest between them is not
                // part of either).
                if o > -0.1 * period_s && !choice.pulses {
                    let mid = 0.5 * (l.end + c.start);
                    l.end = mid;
                    c.start = mid;
                }
            }
            clean.push(c);
        }
        let mut kept = clean;
        // A cut with no cycle next to it is next to a rest (or an approach
        // or retreat): moved to the onset of the power law the motion leaves
        // (or reaches) its extreme with ([`rest_onset`]).
        if p.snap && !choice.pulses {
            let gap = 0.1 * period_s;
            for i in 0..kept.len() {
                let (w, range) = windows
                    .iter()
                    .zip(&ranges)
                    .find(|(w, _)| kept[i].start >= w[0] - 1e-9 && kept[i].end <= w[1] + 1e-9)
                    .map_or_else(
                        || ([a, b], window_range(&y, a, dt, &[a, b])),
                        |(w, r)| (*w, *r),
                    );
                let r = 0.25 * period_s;
                if i == 0 || kept[i - 1].end < kept[i].start - gap {
                    let lo = if i == 0 {
                        w[0]
                    } else {
                        kept[i - 1].end.max(w[0])
                    };
                    let t = rest_onset(&y, a, dt, kept[i].start, r, &w, range, p.start_at, true);
                    let hi = kept[i].end - 0.5 * period_s;
                    if lo <= hi {
                        kept[i].start = t.max(lo).min(hi);
                    }
                }
                if i + 1 == kept.len() || kept[i + 1].start > kept[i].end + gap {
                    let hi = kept.get(i + 1).map_or(w[1], |n| n.start.min(w[1]));
                    let t = rest_onset(&y, a, dt, kept[i].end, r, &w, range, p.start_at, false);
                    let lo = kept[i].start + 0.5 * period_s;
                    if lo <= hi {
                        kept[i].end = t.max(lo).min(hi);
                    }
                }
            }
        }
        if kept.is_empty() {
            let err = if best_error.is_finite() {
                format!("smallest relative prediction error of a cycle {best_error:.2}, error_tolerance = {}", p.error_tolerance)
            } else {
                "no complete cycle".to_string()
            };
            return Err(not_periodic(format!(
                "best period candidate {period_s:.3} s with autocorrelation strength {strength:.2}; {} active window(s); {}{}",
                coarse_windows.len(),
                if window_notes.is_empty() { "no locked cycle".to_string() } else { window_notes.join("; ") },
                format_args!("; {err}")
            )));
        }
        rejected.sort_by(|x, y| x.start.total_cmp(&y.start));
        let frequency_hz =
            kept.iter().map(|c| c.stats.omega).sum::<f64>() / kept.len() as f64 / TAU;
        lease.0 = Scratch { y, u };
        Ok(TrialAnalysis {
            signal: signal.to_string(),
            hint_hz: hint,
            segments: kept
                .iter()
                .map(|c| Segment::linear(c.start, c.end))
                .collect(),
            converged_at: converged_at.unwrap_or(kept[0].start),
            frequency_hz,
            forward_cycles: forward,
            windows: if coarse_windows.is_empty() {
                Vec::new()
            } else {
                windows
            },
            quality: kept.iter().map(|c| c.stats.rel_error).collect(),
            rejected,
            period_s,
            strength,
        })
    }

    /// Forward (and backward) pass over `u` starting at time `t0`; `delta`
    /// is δ of the signal phase θ = φ − ψ + δ where the cycles are cut.
    #[allow(clippy::too_many_arguments)]
    fn run_window(
        &self,
        u: &[f64],
        t0: f64,
        hint: f64,
        dt: f64,
        t_end: f64,
        init: Option<(&Afo, f64)>,
        delta: f64,
    ) -> WindowCycles {
        // `init`: a learned oscillator and the phase to start it at.
        let p = &self.params;
        let n = u.len();
        let cfg = AfoConfig::scaled(hint, p.coupling, p.learning_rate, p.harmonics);
        let criteria = self.criteria();
        let to_time = |pos: f64| (t0 + pos * dt).clamp(t0, t_end);
        let mut fwd = Afo::new(cfg);
        // A learned oscillator is locked from its first cycle: its cycles
        // are kept from the start, not only after the first window of
        // locked cycles.
        let learned = init.is_some();
        if let Some((s, phi0)) = init {
            fwd.set_state(phi0, s.omega(), s.alpha(), s.beta());
        }
        let res = run_pass(&mut fwd, u.iter().copied(), dt, delta, &criteria);
        let best_error = res
            .cycles
            .iter()
            .map(|c| c.2.rel_error)
            .fold(f64::INFINITY, f64::min);
        let forward: Vec<Cycle> = res
            .cycles
            .iter()
            .map(|&(s, e, stats, locked)| Cycle {
                start: to_time(s),
                end: to_time(e),
                stats,
                locked,
            })
            .collect();
        let counts = (forward.len(), forward.iter().filter(|c| c.locked).count());
        let unlocked = |list: &[Cycle]| -> Vec<Rejected> {
            list.iter()
                .enumerate()
                .filter(|(_, c)| !c.locked && c.end > c.start)
                .map(|(i, c)| Rejected {
                    start: c.start,
                    end: c.end,
                    reason: format!(
                        "cycle not locked: {}",
                        why_unlocked(
                            &c.stats,
                            i.checked_sub(1).map(|j| &list[j].stats),
                            &criteria
                        )
                    ),
                })
                .collect()
        };
        let Some(conv) = res.converged_at else {
            return WindowCycles {
                kept: Vec::new(),
                rejected: unlocked(&forward),
                converged_at: None,
                forward: counts,
                best_error,
            };
        };
        let converged_at = t0 + conv as f64 * dt;
        let mut kept: Vec<Cycle> = forward
            .iter()
            .filter(|c| {
                c.locked && c.end > c.start && (learned || c.start >= converged_at - 1.5 * dt)
            })
            .copied()
            .collect();
        let mut rejected = unlocked(&forward);
        if p.passes >= 2 {
            let (end, state) = res
                .last_locked
                .expect("a converged pass has a locked cycle");
            // Reverse time: ψ = −φ, β → −β (docs/segmentation-afo.md).
            let mut rev = Afo::new(cfg);
            let beta: Vec<f64> = state.beta().iter().map(|v| -v).collect();
            rev.set_state(-state.phase(), state.omega(), state.alpha(), &beta);
            // Step q goes from forward position m − q to m − q − 1 and,
            // like the forward pass, uses the sample where it starts.
            let m = end.min(n - 1);
            let ur = u[1..=m].iter().rev().copied();
            let r = run_pass(&mut rev, ur, dt, -delta, &criteria);
            // The reversed pass starts at forward position m; its position
            // q is forward position m − q.
            let all_back: Vec<Cycle> = r
                .cycles
                .into_iter()
                .map(|(s, e, stats, locked)| Cycle {
                    start: to_time(m as f64 - e),
                    end: to_time(m as f64 - s),
                    stats,
                    locked,
                })
                .collect();
            let mut backward: Vec<Cycle> = all_back
                .iter()
                .filter(|c| c.locked && c.end > c.start)
                .copied()
                .collect();
            backward.reverse();
            // Merge. A cycle found by both passes (overlap > 90 %) gets the
            // mean of their bounds: the two passes lag the signal in opposite
            // directions, so the mean cancels the lag (as filtfilt does).
            // Other cycles come from whichever pass found them, skipping a
            // forward cycle that overlaps a backward one by > 10 %.
            for f in &kept {
                let mut overlaps = false;
                for b in backward.iter_mut() {
                    let o = f.end.min(b.end) - f.start.max(b.start);
                    if o > 0.9 * f.stats.duration.max(b.end - b.start) {
                        b.start = 0.5 * (b.start + f.start);
                        b.end = 0.5 * (b.end + f.end);
                        overlaps = true;
                        break;
                    }
                    if o > 0.1 * f.stats.duration {
                        overlaps = true;
                    }
                }
                if !overlaps {
                    backward.push(*f);
                }
            }
            backward.sort_by(|x, y| x.start.total_cmp(&y.start));
            // A cycle unlocked forward but kept by the backward pass is not
            // a rejection.
            rejected.retain(|r| {
                backward
                    .iter()
                    .map(|b| (b.end.min(r.end) - b.start.max(r.start)).max(0.0))
                    .sum::<f64>()
                    <= 0.5 * (r.end - r.start)
            });
            kept = backward;
        }
        WindowCycles {
            kept,
            rejected,
            converged_at: Some(converged_at),
            forward: counts,
            best_error,
        }
    }

    /// The segmentation of every trial with its report.
    pub fn report(&self, trials: &[Trial]) -> Result<SegmentationReport> {
        self.report_with(trials, false)
    }

    /// [`AfoSegmenter::report`], scoring every force column or (with
    /// `all_forces` false) only those that can be chosen.
    fn report_with(&self, trials: &[Trial], all_forces: bool) -> Result<SegmentationReport> {
        let chosen = self.choose_with_periods(trials, all_forces)?;
        let choice = &chosen.choice;
        let mut coarse = chosen.coarse.map(|c| c.into_iter());
        let mut out = SegmentationReport {
            method: "afo".into(),
            quality: "relative prediction error rms(e)/std(u) of the cycle".into(),
            trials: Vec::with_capacity(trials.len()),
        };
        for (i, t) in trials.iter().enumerate() {
            let found = chosen.periods.as_ref().and_then(|p| p.get(i).copied());
            let cv = coarse.as_mut().and_then(|c| c.next());
            let a = match self.analyze_with(t, choice, found, cv) {
                Ok(a) => a,
                // The error lists every candidate tried, force columns
                // included.
                Err(_) if chosen.forces_skipped => return self.report_with(trials, true),
                Err(e) => return Err(e),
            };
            let periodic = back_to_back(&a.segments);
            out.trials.push(TrialSegmentation {
                trial: t.name.clone(),
                signal: a.signal,
                active: a.windows,
                period_s: Some(a.period_s),
                segments: a.segments,
                quality: a.quality,
                rejected: a.rejected,
                periodic,
            });
        }
        Ok(out)
    }
}

impl Segmenter for AfoSegmenter {
    fn segment(&self, trials: &[Trial]) -> Result<Vec<Vec<Segment>>> {
        Ok(self.report(trials)?.segments())
    }

    fn segment_report(&self, trials: &[Trial]) -> Result<SegmentationReport> {
        self.report(trials)
    }
}

/// Checks the parameters' ranges; errors point at the key's line.
pub fn validate(p: &AfoParams, params: &PluginParams) -> std::result::Result<(), RecipeError> {
    let pos = |v: f64| v.is_finite() && v > 0.0;
    if let Some(s) = &p.signal {
        let known = known_columns();
        if !known.contains(&s.as_str()) {
            return Err(params.error(
                "signal",
                format!(
                    "unknown signal `{s}`; available columns: {}",
                    known.join(", ")
                ),
            ));
        }
    }
    if let Some(h) = p.frequency_hint_hz {
        if !pos(h) {
            return Err(params.error(
                "frequency_hint_hz",
                format!("frequency_hint_hz = {h}: must be a frequency > 0 Hz"),
            ));
        }
    }
    if !pos(p.coupling) {
        return Err(params.error(
            "coupling",
            format!("coupling = {}: must be > 0 (default 30)", p.coupling),
        ));
    }
    if !pos(p.learning_rate) {
        return Err(params.error(
            "learning_rate",
            format!(
                "learning_rate = {}: must be > 0 (default 2)",
                p.learning_rate
            ),
        ));
    }
    if !(1..=MAX_HARMONICS).contains(&p.harmonics) {
        return Err(params.error(
            "harmonics",
            format!("harmonics = {}: must be 1..={MAX_HARMONICS}", p.harmonics),
        ));
    }
    if !(p.rate_hz.is_finite() && (10.0..=100_000.0).contains(&p.rate_hz)) {
        return Err(params.error(
            "rate_hz",
            format!("rate_hz = {}: must be 10..=100000 Hz", p.rate_hz),
        ));
    }
    if !(1..=2).contains(&p.passes) {
        return Err(params.error(
            "passes",
            format!(
                "passes = {}: must be 1 (forward) or 2 (forward, then backward)",
                p.passes
            ),
        ));
    }
    if !(1..=MAX_WINDOW).contains(&p.window_cycles) {
        return Err(params.error(
            "window_cycles",
            format!(
                "window_cycles = {}: must be 1..={MAX_WINDOW}",
                p.window_cycles
            ),
        ));
    }
    for (key, v) in [
        ("frequency_tolerance", p.frequency_tolerance),
        ("error_tolerance", p.error_tolerance),
    ] {
        if !pos(v) {
            return Err(params.error(key, format!("{key} = {v}: must be > 0")));
        }
    }
    if !(p.min_amplitude.is_finite() && p.min_amplitude >= 0.0) {
        return Err(params.error(
            "min_amplitude",
            format!("min_amplitude = {}: must be >= 0", p.min_amplitude),
        ));
    }
    Ok(())
}

fn build(
    params: &PluginParams,
    _: &BuildContext,
) -> std::result::Result<Box<dyn Segmenter>, RecipeError> {
    let p: AfoParams = params.parse()?;
    validate(&p, params)?;
    let signal_at = params.error("signal", "").problems.remove(0).location;
    Ok(Box::new(AfoSegmenter {
        params: p,
        signal_at,
    }))
}

taskframe_core::inventory::submit! {
    PluginEntry::<dyn Segmenter> {
        name: "afo",
        summary: "adaptive frequency oscillator with adaptive Fourier series: cuts at each phase wrap after convergence",
        params: PARAM_DOCS,
        build,
    }
}

#[cfg(test)]
mod tests {
    use super::*;

    /// [`rest_level`] of pushes whose holds (1.2 s, levels 40 N ± 4 %)
    /// and ramps last longer than the rests between them (1.0 s at 2 N), cut
    /// to start and end in a hold: the rest, 2 N (to the noise, ±0.1 N), also for
    /// pushes to negative force; the mean of the first and last 5 % (the
    /// earlier estimate) lies nearer the holds than the rest on the short
    /// recording.
    #[test]
    fn rest_level_is_the_rest_of_pushes_cut_mid_hold() {
        let dt = 0.01;
        let ramp = |u: f64| 0.5 - 0.5 * (PI * u.clamp(0.0, 1.0)).cos();
        let (push, hold, rel, rest) = (0.4, 1.2, 0.3, 1.0);
        let cycle = push + hold + rel + rest;
        let levels = [40.0, 41.6, 38.4, 40.8, 39.2, 41.2, 38.8, 40.4];
        // From the middle of the first hold to the middle of the last; 70
        // cycles (20 300 samples) are read at every second sample.
        for cycles in [7.0, 70.0] {
            let (t0, t1) = (push + 0.5 * hold, cycles * cycle + push + 0.5 * hold);
            let y: Vec<f64> = (0..)
                .map(|k| t0 + k as f64 * dt)
                .take_while(|t| *t <= t1)
                .enumerate()
                .map(|(k, t)| {
                    let c = (t / cycle).floor();
                    let u = t - c * cycle;
                    let f = ramp(u / push) - ramp((u - push - hold) / rel);
                    let l = levels[c as usize % levels.len()];
                    2.0 + (l - 2.0) * f + 0.2 * ((k * 7919 % 13) as f64 / 13.0 - 0.5)
                })
                .collect();
            let range = 41.6 - 2.0;
            for sign in [1.0, -1.0] {
                let yy: Vec<f64> = y.iter().map(|v| sign * v).collect();
                let r = rest_level(&yy, REST_BAND * range);
                assert!((r - 2.0 * sign).abs() < 0.1, "{r}");
                let k = yy.len() / 20;
                let ends = (yy[..k].iter().sum::<f64>() + yy[yy.len() - k..].iter().sum::<f64>())
                    / (2 * k) as f64;
                if cycles < 10.0 {
                    assert!((ends - 2.0 * sign).abs() > 0.5 * range, "{ends}");
                }
            }
        }
        assert_eq!(rest_level(&[], 1.0), 0.0);
        assert_eq!(rest_level(&[3.0, 1.0, 2.0], f64::NAN), 2.0);
    }

    /// A half-cosine pulse on a noisy rest: its onset and end from the
    /// 10 % and 40 % crossings, within 1 % of its duration.
    #[test]
    fn pulse_bounds_find_a_half_cosine_pulse() {
        let dt = 0.005;
        let (on, push, hold, rel) = (1.3, 0.4, 1.2, 0.3);
        let ramp = |u: f64| 0.5 - 0.5 * (PI * u.clamp(0.0, 1.0)).cos();
        let y: Vec<f64> = (0..800)
            .map(|k| {
                let t = k as f64 * dt;
                let f = ramp((t - on) / push) - ramp((t - on - push - hold) / rel);
                2.0 + 38.0 * f + 0.2 * ((k * 7919 % 13) as f64 / 13.0 - 0.5)
            })
            .collect();
        for sign in [1.0, -1.0] {
            let yy: Vec<f64> = y.iter().map(|v| sign * v).collect();
            let (s, e) = pulse_bounds(&yy, 0.0, dt, 0.2, 3.9, sign).unwrap();
            let dur = push + hold + rel;
            assert!((s - on).abs() < 0.01 * dur, "{s}");
            assert!((e - (on + dur)).abs() < 0.01 * dur, "{e}");
        }
        // A flat cycle has no pulse.
        assert!(pulse_bounds(&[1.0; 100], 0.0, dt, 0.0, 0.4, 1.0).is_none());
    }

    /// A spike of the rest to 15 % of the pulse's height 0.5 s before the
    /// push (a 10 % crossing that is not the rise) does not move the start:
    /// the 10 % crossing used is the last one before the 40 % crossing.
    #[test]
    fn pulse_bounds_ignore_rest_noise_before_the_rise() {
        let dt = 0.005;
        let (on, push, hold, rel) = (1.3, 0.4, 1.2, 0.3);
        let ramp = |u: f64| 0.5 - 0.5 * (PI * u.clamp(0.0, 1.0)).cos();
        let pulse = |t: f64| ramp((t - on) / push) - ramp((t - on - push - hold) / rel);
        let clean: Vec<f64> = (0..800)
            .map(|k| 2.0 + 38.0 * pulse(k as f64 * dt))
            .collect();
        let mut y = clean.clone();
        // Spikes at 0.8 s and, after the release, at 3.7 s.
        y[160] = 2.0 + 0.15 * 38.0;
        y[740] = 2.0 + 0.15 * 38.0;
        let dur = push + hold + rel;
        let (s, e) = pulse_bounds(&y, 0.0, dt, 0.2, 3.9, 1.0).unwrap();
        assert!((s - on).abs() < 0.01 * dur, "{s}");
        assert!((e - (on + dur)).abs() < 0.01 * dur, "{e}");
        // The same bounds as without the spikes, to the bit.
        assert_eq!(
            (s, e),
            pulse_bounds(&clean, 0.0, dt, 0.2, 3.9, 1.0).unwrap()
        );
    }

    /// Two strokes `cos(2π t / T)` merged into one cycle `[0, 2T]` have
    /// one interior maximum, at `T`; three strokes of different durations
    /// two, at the strokes' maxima; one long stroke none.
    #[test]
    fn interior_extremes_cut_merged_strokes_at_their_maxima() {
        let dt = 0.005;
        let n = 801;
        // Strokes of 1.0, 0.8 and 1.2 s from t = 0: maxima at 0, 1, 1.8, 3.
        let bounds = [0.0, 1.0, 1.8, 3.0];
        let y: Vec<f64> = (0..n)
            .map(|k| {
                let t = k as f64 * dt;
                let i = bounds.windows(2).position(|b| t < b[1]).unwrap_or(2);
                let (b0, b1) = (bounds[i], bounds[i + 1]);
                (TAU * (t - b0) / (b1 - b0)).cos()
            })
            .collect();
        let mut out = Vec::new();
        interior_extremes(&y, 0.0, dt, 0.0, 1.8, 1.0, StartAt::Maximum, &mut out);
        assert!(out.len() == 1 && (out[0] - 1.0).abs() < 1e-9, "{out:?}");
        out.clear();
        interior_extremes(&y, 0.0, dt, 0.0, 3.0, 1.0, StartAt::Maximum, &mut out);
        out.sort_by(f64::total_cmp);
        assert_eq!(out.len(), 2, "{out:?}");
        assert!(
            (out[0] - 1.0).abs() < 1e-9 && (out[1] - 1.8).abs() < 1e-9,
            "{out:?}"
        );
        // One stroke of 1.8 periods: no interior maximum.
        let long: Vec<f64> = (0..n).map(|k| (TAU * k as f64 * dt / 1.8).cos()).collect();
        out.clear();
        interior_extremes(&long, 0.0, dt, 0.0, 1.8, 1.0, StartAt::Maximum, &mut out);
        assert!(out.is_empty(), "{out:?}");
        // Minimum: the same strokes negated.
        let neg: Vec<f64> = y.iter().map(|v| -v).collect();
        out.clear();
        interior_extremes(&neg, 0.0, dt, 0.0, 1.8, 1.0, StartAt::Minimum, &mut out);
        assert!(out.len() == 1 && (out[0] - 1.0).abs() < 1e-9, "{out:?}");
    }

    /// A rest at the maximum, then strokes `cos` of 0.7 s and 1 s from
    /// t = 1 s: beside the kept cycle [1.7, 2.7] the repetition before it
    /// starts at the maximum where the rest ends (1.0 s, within ±0.1
    /// periods of the rest's noise-free plateau: the latest sample of it),
    /// and there is none before a cycle that follows only the rest.
    #[test]
    fn edge_repetition_finds_the_stroke_after_a_rest() {
        let dt = 0.005;
        let y: Vec<f64> = (0..800)
            .map(|k| {
                let t = k as f64 * dt;
                if t < 1.0 {
                    1.0
                } else if t < 1.7 {
                    (TAU * (t - 1.0) / 0.7).cos()
                } else {
                    (TAU * (t - 1.7)).cos()
                }
            })
            .collect();
        let w = [0.0, 4.0];
        let got = edge_repetition(&y, 0.0, dt, &w, [1.7, 2.7], 1.0, StartAt::Maximum, true);
        let (s, e) = got.unwrap();
        assert_eq!(e, 1.7);
        assert!((s - 1.0).abs() < 0.11, "{s}");
        // Only the rest before the stroke of [1.0, 1.7]: no excursion.
        assert_eq!(
            edge_repetition(&y, 0.0, dt, &w, [1.0, 1.7], 0.7, StartAt::Maximum, true),
            None
        );
        // After the last cycle [2.7, 3.7]: the stroke [3.7, 4.0) is cut by
        // the window's end before its maximum, so none.
        assert_eq!(
            edge_repetition(
                &y,
                0.0,
                dt,
                &[0.0, 3.99],
                [2.7, 3.7],
                1.0,
                StartAt::Maximum,
                false
            ),
            None
        );
    }

    /// A stroke `cos` from maximum to maximum swings through the whole
    /// range (2); a piece from the centre line up to a small maximum (a
    /// stroke eased in from a rest at the centre) barely (its dip is its
    /// start); with `minimum` the negated signal gives the same.
    #[test]
    fn excursion_of_a_stroke_and_of_a_fragment() {
        let dt = 0.001;
        let y: Vec<f64> = (0..=2000).map(|k| (TAU * k as f64 * dt).cos()).collect();
        let ex = excursion(&y, 0.0, dt, 0.0, 1.0, StartAt::Maximum);
        assert!((ex - 2.0).abs() < 1e-9, "{ex}");
        // From the falling zero crossing (t = 0.25, centre) ... the next
        // maximum: it dips to −1 and ends at +1, but starts at 0.
        let ex = excursion(&y, 0.0, dt, 0.25, 1.0, StartAt::Maximum);
        assert!((ex - 1.0).abs() < 1e-6, "{ex}");
        // From the rising zero crossing (0.75) to the maximum (1.0): no dip.
        let ex = excursion(&y, 0.0, dt, 0.75, 1.0, StartAt::Maximum);
        assert!(ex.abs() < 1e-6, "{ex}");
        let neg: Vec<f64> = y.iter().map(|v| -v).collect();
        let ex = excursion(&neg, 0.0, dt, 0.0, 1.0, StartAt::Minimum);
        assert!((ex - 2.0).abs() < 1e-9, "{ex}");
        assert_eq!(
            excursion(&y, 0.0, dt, 0.0, 1.0, StartAt::Rising),
            f64::INFINITY
        );
    }

    /// Three half-cosine pushes after a kept one: the two complete ones are
    /// found, each within 1 % of its duration, in order; the third, cut by
    /// the stretch's end in its hold, is not; before the kept push (only
    /// rest) there is none.
    #[test]
    fn edge_pulses_find_the_complete_pushes_after_the_last_kept_one() {
        let dt = 0.005;
        let ramp = |u: f64| 0.5 - 0.5 * (PI * u.clamp(0.0, 1.0)).cos();
        let push = |t: f64, on: f64| ramp((t - on) / 0.4) - ramp((t - on - 1.6) / 0.3);
        let ons = [1.0, 4.0, 7.5, 11.0];
        let y: Vec<f64> = (0..2500)
            .map(|k| {
                let t = k as f64 * dt;
                2.0 + 38.0 * ons.iter().map(|&on| push(t, on)).sum::<f64>()
            })
            .collect();
        let got = edge_pulses(&y, 0.0, dt, 2.9, 12.0, [1.0, 2.9], false);
        assert_eq!(got.len(), 2, "{got:?}");
        for (g, on) in got.iter().zip([4.0, 7.5]) {
            assert!(
                (g.0 - on).abs() < 0.02 && (g.1 - on - 1.9).abs() < 0.02,
                "{g:?}"
            );
        }
        assert!(edge_pulses(&y, 0.0, dt, 0.0, 1.0, [1.0, 2.9], true).is_empty());
        // Before the kept push at 7.5 s: the pushes at 4.0 and 1.0, nearest
        // first.
        let got = edge_pulses(&y, 0.0, dt, 0.0, 7.5, [7.5, 9.4], true);
        assert_eq!(got.len(), 2, "{got:?}");
        for (g, on) in got.iter().zip([4.0, 1.0]) {
            assert!(
                (g.0 - on).abs() < 0.02 && (g.1 - on - 1.9).abs() < 0.02,
                "{g:?}"
            );
        }
    }

    /// [`resample`] gives core's `interpolate_into` at the queries
    /// `a + k dt` bit for bit, and their sum: on an uneven clock, with
    /// queries before, inside and after it, exactly on samples, and on one
    /// and two samples.
    #[test]
    fn resample_equals_core_interpolation_bit_for_bit() {
        let mut state = 0x2545_f491_4f6c_dd1du64;
        let mut next = || {
            state ^= state << 13;
            state ^= state >> 7;
            state ^= state << 17;
            (state >> 11) as f64 / (1u64 << 53) as f64
        };
        let mut t = vec![0.013];
        for _ in 0..3000 {
            let last = *t.last().unwrap();
            t.push(last + 0.002 + 0.02 * next());
        }
        let y: Vec<f64> = t.iter().map(|&v| (7.0 * v).sin() + next()).collect();
        // (clock, values, first query, query step, queries)
        type Case = (Vec<f64>, Vec<f64>, f64, f64, usize);
        let cases: Vec<Case> = vec![
            (t.clone(), y.clone(), 0.0, 0.005, 7000),
            (t.clone(), y.clone(), t[10], 0.01, 3000),
            // Queries exactly on the samples of an even clock.
            (
                (0..500).map(|k| k as f64 * 0.01).collect(),
                (0..500).map(|k| (k as f64).sqrt()).collect(),
                0.0,
                0.01,
                600,
            ),
            (vec![1.0], vec![3.0], 0.0, 0.5, 5),
            (vec![1.0, 2.0], vec![3.0, -1.0], 0.5, 0.25, 9),
        ];
        for (i, (t, y, a, dt, n)) in cases.into_iter().enumerate() {
            let tq: Vec<f64> = (0..n).map(|k| a + k as f64 * dt).collect();
            let mut want = vec![0.0; n];
            taskframe_core::phase::interpolate_into(&t, &y, &tq, &mut want);
            let (got, total) = resample(&t, &y, a, dt, n);
            let wb: Vec<u64> = want.iter().map(|v| v.to_bits()).collect();
            let gb: Vec<u64> = got.iter().map(|v| v.to_bits()).collect();
            assert_eq!(gb, wb, "case {i}");
            assert_eq!(
                total.to_bits(),
                want.iter().sum::<f64>().to_bits(),
                "case {i}"
            );
        }
    }

    /// The closed form of [`best_start_phase`] picks the phase the direct
    /// sum `Σ (u_k − ŷ(φ₀ + Ω k dt))²` over 64 phases picks, and its error
    /// values agree.
    #[test]
    fn start_phase_matches_the_direct_search() {
        let mut s = Afo::new(AfoConfig::scaled(1.3, 30.0, 2.0, 5));
        let alpha = [0.1, 0.8, -0.2, 0.05, 0.0, 0.02];
        let beta = [0.0, 0.5, 0.3, -0.1, 0.04, 0.0];
        s.set_state(0.0, TAU * 1.3, &alpha, &beta);
        let dt = 1.0 / 200.0;
        for shift in [0.3, 2.0, 4.4] {
            let u: Vec<f64> = (0..400)
                .map(|k| {
                    s.predict(shift + TAU * 1.3 * k as f64 * dt)
                        + 0.05 * ((k * 7919 % 13) as f64 / 13.0 - 0.5)
                })
                .collect();
            let len = ((TAU / s.omega()) / dt) as usize;
            let direct = |phi0: f64| -> f64 {
                (0..len)
                    .map(|k| (u[k] - s.predict(phi0 + s.omega() * k as f64 * dt)).powi(2))
                    .sum()
            };
            let best = (0..64)
                .map(|j| TAU * j as f64 / 64.0)
                .min_by(|a, b| direct(*a).total_cmp(&direct(*b)))
                .unwrap();
            let got = best_start_phase(&s, &u, dt);
            assert!((got - best).abs() < 1e-12, "{got} vs {best}");
            // Within half a grid step of the true shift.
            let off = wrap(got - shift);
            assert!(off.min(TAU - off) <= TAU / 128.0 + 1e-9, "{got} vs {shift}");
        }
    }
}
