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
use taskframe_core::phase::interpolate_into;
use taskframe_core::plugin::{BuildContext, Segmenter};
use taskframe_core::registry::{ParamDoc, PluginEntry};
use taskframe_core::{Axis, Error, Location, RecipeError, Segment, Trial};

pub use oscillator::{
    wrap, Afo, AfoConfig, AfoOutput, ConvergenceMonitor, Criteria, CycleStats, MAX_HARMONICS,
    MAX_WINDOW,
};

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
    /// translational motion axis (x, y, z) with the largest variance, summed
    /// over all trials.
    pub signal: Option<String>,
    /// Initial frequency f₀ = Ω(0)/2π, Hz; default: estimated per trial from
    /// the first peak of the signal's autocorrelation.
    pub frequency_hint_hz: Option<f64>,
    /// Dimensionless coupling κ: `K_φ = κ f₀`, `K_Ω = κ f₀²` (10).
    pub coupling: f64,
    /// Dimensionless learning rate η of the Fourier series: `η f₀` 1/s (2).
    pub learning_rate: f64,
    /// Number of harmonics M of the Fourier series (5).
    pub harmonics: usize,
    /// Internal rate the signal is resampled to and the oscillator is
    /// integrated at, Hz (1000).
    pub rate_hz: f64,
    /// 1: forward pass only (cycles before convergence are dropped);
    /// 2: then a backward pass started from the converged state (2).
    pub passes: u8,
    /// Where a segment starts (`maximum`).
    pub start_at: StartAt,
    /// Consecutive locked cycles that mean "converged" (3).
    pub window_cycles: usize,
    /// Largest relative cycle-to-cycle change of the cycle duration T of a
    /// locked cycle; `|T Ω̄/2π − 1|` may be twice this (0.1).
    pub frequency_tolerance: f64,
    /// Largest relative prediction error `rms(e)/std(u)` of a locked
    /// cycle (0.3).
    pub error_tolerance: f64,
    /// Smallest std of a locked cycle, in units of the whole signal's std
    /// (0.2): rest periods are not cycles.
    pub min_amplitude: f64,
}

impl Default for AfoParams {
    fn default() -> Self {
        AfoParams {
            signal: None,
            frequency_hint_hz: None,
            coupling: 10.0,
            learning_rate: 2.0,
            harmonics: 5,
            rate_hz: 1000.0,
            passes: 2,
            start_at: StartAt::Maximum,
            window_cycles: 3,
            frequency_tolerance: 0.1,
            error_tolerance: 0.3,
            min_amplitude: 0.2,
        }
    }
}

/// The documentation of every parameter of `afo` (for `taskframe plugins`
/// and the generated reference).
pub const PARAM_DOCS: &[ParamDoc] = &[
    ParamDoc {
        name: "signal",
        ty: "string",
        default: "largest-variance of x, y, z",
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
        default: "10.0",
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
        default: "1000.0",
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
        default: "3",
        doc: "consecutive locked cycles that mean converged, 1..=32",
    },
    ParamDoc {
        name: "frequency_tolerance",
        ty: "float",
        default: "0.1",
        doc: "max relative cycle-to-cycle change of the cycle duration T; |T Omega/2pi - 1| may be twice this",
    },
    ParamDoc {
        name: "error_tolerance",
        ty: "float",
        default: "0.3",
        doc: "max rms(prediction error)/std(signal) of a locked cycle",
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

fn run_pass(afo: &mut Afo, u: &[f64], dt: f64, delta: f64, criteria: &Criteria) -> PassResult {
    let mut mon = ConvergenceMonitor::new(*criteria);
    let mut cycles = Vec::new();
    let mut converged_at = None;
    let mut last_locked = None;
    // Unwrapped θ; a cycle ends each time it passes a new multiple of 2π.
    let mut theta_prev = afo.signal_phase(delta);
    let mut big = theta_prev;
    let mut next = TAU;
    let mut last_wrap: Option<f64> = None;
    for (k, &y) in u.iter().enumerate() {
        let out = afo.step(y, dt);
        let th = afo.signal_phase(delta);
        let mut d = th - theta_prev;
        if d > PI {
            d -= TAU;
        } else if d < -PI {
            d += TAU;
        }
        let big_new = big + d;
        theta_prev = th;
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
    let raw: Vec<bool> = cycles.iter().map(|c| c.3).collect();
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

    /// The signal used for all trials: `signal`, or the translational motion
    /// axis with the largest variance summed over trials.
    pub fn choose_signal(&self, trials: &[Trial]) -> Result<String> {
        if let Some(s) = &self.params.signal {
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
            return Ok(s.clone());
        }
        let mut best: Option<(&str, f64)> = None;
        for name in ["x", "y", "z"] {
            let mut total = 0.0;
            let mut present = true;
            for t in trials {
                match t.motion.column(name) {
                    Some(c) if !c.is_empty() => {
                        let m = c.iter().sum::<f64>() / c.len() as f64;
                        total += c.iter().map(|v| (v - m) * (v - m)).sum::<f64>() / c.len() as f64;
                    }
                    _ => present = false,
                }
            }
            if present && total.is_finite() && best.is_none_or(|(_, b)| total > b) {
                best = Some((name, total));
            }
        }
        best.map(|(n, _)| n.to_string()).ok_or_else(|| {
            Error::stage(
                "segmenter",
                "afo: no trial has the motion columns x, y, z; set `signal`",
            )
        })
    }

    /// Runs the oscillator over one trial's `signal` and returns its
    /// segments and diagnostics.
    pub fn analyze_trial(&self, trial: &Trial, signal: &str) -> Result<TrialAnalysis> {
        let p = &self.params;
        let not_periodic = |why: String| {
            Error::stage(
                "segmenter",
                format!(
                    "signal `{signal}` of trial `{}` did not converge to a periodic motion; use `manual` or `dtw` ({why})",
                    trial.name
                ),
            )
        };
        let stream = if trial.motion.column(signal).is_some() {
            &trial.motion
        } else {
            &trial.force
        };
        let col = stream.column(signal).ok_or_else(|| {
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
        let tq: Vec<f64> = (0..n).map(|k| a + k as f64 * dt).collect();
        let mut y = vec![0.0; n];
        interpolate_into(&stream.t, col, &tq, &mut y);
        let mean = y.iter().sum::<f64>() / n as f64;
        let sd = (y.iter().map(|v| (v - mean) * (v - mean)).sum::<f64>() / n as f64).sqrt();
        if !(sd.is_finite() && sd > 1e-12 * mean.abs().max(1e-300)) {
            return Err(not_periodic("the signal is constant".into()));
        }
        let u: Vec<f64> = y.iter().map(|v| (v - mean) / sd).collect();
        let hint = match p.frequency_hint_hz {
            Some(h) => h,
            None => autocorrelation_frequency(&u, rate)
                .ok_or_else(|| not_periodic("no period found by autocorrelation".into()))?,
        };
        if hint * 20.0 > rate {
            return Err(not_periodic(format!(
                "frequency {hint:.3} Hz is above rate_hz/20 = {:.3} Hz",
                rate / 20.0
            )));
        }
        let cfg = AfoConfig::scaled(hint, p.coupling, p.learning_rate, p.harmonics);
        let criteria = self.criteria();
        let delta = p.start_at.delta();

        let mut fwd = Afo::new(cfg);
        let res = run_pass(&mut fwd, &u, dt, delta, &criteria);
        let Some(conv) = res.converged_at else {
            let locked = res.cycles.iter().filter(|c| c.3).count();
            let mut errs: Vec<f64> = res.cycles.iter().map(|c| c.2.rel_error).collect();
            errs.sort_by(f64::total_cmp);
            let med = errs.get(errs.len() / 2).copied().unwrap_or(f64::INFINITY);
            return Err(not_periodic(format!(
                "{locked} of {} cycles locked, never {} in a row; median relative prediction error {med:.2}, tolerance {}",
                res.cycles.len(),
                p.window_cycles,
                p.error_tolerance
            )));
        };
        let converged_at = a + conv as f64 * dt;
        let to_time = |pos: f64| (a + pos * dt).clamp(a, b);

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
        // Forward pass: the locked cycles from convergence on.
        let mut kept: Vec<Cycle> = forward
            .iter()
            .filter(|c| c.locked && c.end > c.start && c.start >= converged_at - 0.5 * dt)
            .copied()
            .collect();
        let forward_cycles = (forward.len(), forward.iter().filter(|c| c.locked).count());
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
            let ur: Vec<f64> = u[1..=m].iter().rev().copied().collect();
            let r = run_pass(&mut rev, &ur, dt, -delta, &criteria);
            // The reversed pass starts at forward position m; its position
            // q is forward position m − q.
            let mut backward: Vec<Cycle> = r
                .cycles
                .into_iter()
                .map(|(s, e, stats, locked)| Cycle {
                    start: to_time(m as f64 - e),
                    end: to_time(m as f64 - s),
                    stats,
                    locked,
                })
                .filter(|c| c.locked && c.end > c.start)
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
            kept = backward;
        }
        if kept.is_empty() {
            return Err(not_periodic("no locked cycle".into()));
        }
        let frequency_hz =
            kept.iter().map(|c| c.stats.omega).sum::<f64>() / kept.len() as f64 / TAU;
        Ok(TrialAnalysis {
            signal: signal.to_string(),
            hint_hz: hint,
            segments: kept
                .iter()
                .map(|c| Segment::linear(c.start, c.end))
                .collect(),
            converged_at,
            frequency_hz,
            forward_cycles,
        })
    }
}

impl Segmenter for AfoSegmenter {
    fn segment(&self, trials: &[Trial]) -> Result<Vec<Vec<Segment>>> {
        let signal = self.choose_signal(trials)?;
        trials
            .iter()
            .map(|t| self.analyze_trial(t, &signal).map(|a| a.segments))
            .collect()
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
            format!("coupling = {}: must be > 0 (default 10)", p.coupling),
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
