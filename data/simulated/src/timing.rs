//! Optional timing realism (`[data.timing]`): rests between groups of
//! strokes (wiping, sawing) and a spread of the repetitions' durations (all
//! tasks), as a person pauses and works at an uneven pace.
//!
//! Without the table nothing changes (the default output is bit for bit the
//! same): the draws come from their own generator (stream label 9).
//!
//! - **Spread** `s`: the duration of every repetition (a stroke, or the
//!   push, hold and release of a drilling repetition) is multiplied by a
//!   factor uniform in `[1 − s, 1 + s]`, drawn independently per
//!   repetition.
//! - **Rests** (wiping, sawing): after every `rest_every`-th segmented
//!   stroke (not after the last), the hand stops for `rest_s` seconds (±20 %
//!   uniform). Strokes next to a rest ease in and out: the stroke phase is
//!   `u = g(s)` of the normalised time `s`, with `g(s) = s + s² − s³` into
//!   a rest, `1 − g(1 − s)` out of one, and `s − sin(2πs)/(2π)` between two
//!   rests, so the intended velocity is zero during the rest and continuous
//!   at its ends.
//! - With `[data.timing]`, the ground-truth bounds are the repetitions'
//!   motion only: stroke start to stroke end (rests excluded), and for
//!   drilling push onset to release end.

use serde::{Deserialize, Serialize};

use crate::rng::Xoshiro256;

/// `[data.timing]` (every key has a default; the table's absence means no
/// timing realism at all).
#[derive(Debug, Clone, PartialEq, Serialize, Deserialize)]
#[serde(deny_unknown_fields, default)]
pub struct TimingParams {
    /// Rest between groups of strokes, s (0: none; wiping and sawing).
    pub rest_s: f64,
    /// Segmented strokes between two rests (5).
    pub rest_every: usize,
    /// Relative spread `s` of each repetition's duration, uniform in
    /// `[1 − s, 1 + s]` (0; at most 0.5).
    pub duration_spread: f64,
}

impl Default for TimingParams {
    fn default() -> Self {
        TimingParams {
            rest_s: 0.0,
            rest_every: 5,
            duration_spread: 0.0,
        }
    }
}

/// The generator of the timing draws of trial `i`.
pub fn generator(seed: u64, i: usize) -> Xoshiro256 {
    Xoshiro256::stream(seed, 9 + 16 * i as u64)
}

/// A duration factor uniform in `[1 − s, 1 + s]` (no draw when `s = 0`).
pub fn factor(rng: &mut Xoshiro256, s: f64) -> f64 {
    if s > 0.0 {
        1.0 + s * rng.symmetric()
    } else {
        1.0
    }
}

/// A stroke schedule with rests: stroke `j` moves in `[tau[j], ends[j]]`
/// and rests in `[ends[j], tau[j + 1]]`.
#[derive(Debug, Clone, PartialEq)]
pub struct Schedule {
    /// Stroke starts (one more than strokes: the last is the end).
    pub tau: Vec<f64>,
    /// Stroke ends.
    pub ends: Vec<f64>,
    /// Whether a rest precedes stroke `j`.
    pub rest_before: Vec<bool>,
    /// Whether a rest follows stroke `j`.
    pub rest_after: Vec<bool>,
}

/// Rebuilds a stroke schedule from the nominal boundaries `tau` (starting
/// at 0): durations spread, rests inserted after every `rest_every`-th of
/// the `count` segmented strokes starting at stroke `first`.
pub fn schedule(
    tau: &[f64],
    first: usize,
    count: usize,
    p: &TimingParams,
    rng: &mut Xoshiro256,
) -> Schedule {
    let n = tau.len() - 1;
    let mut out = Schedule {
        tau: Vec::with_capacity(n + 1),
        ends: Vec::with_capacity(n),
        rest_before: vec![false; n],
        rest_after: vec![false; n],
    };
    let mut t = tau[0];
    for j in 0..n {
        out.tau.push(t);
        let d = (tau[j + 1] - tau[j]) * factor(rng, p.duration_spread);
        t += d;
        out.ends.push(t);
        let k = j + 1 - first.min(j + 1);
        let rest = p.rest_s > 0.0
            && j >= first
            && j + 1 < first + count
            && p.rest_every > 0
            && k.is_multiple_of(p.rest_every);
        if rest {
            t += p.rest_s * (1.0 + 0.2 * rng.symmetric());
            out.rest_after[j] = true;
            out.rest_before[j + 1] = true;
        }
    }
    out.tau.push(t);
    out
}

/// The eased stroke phase `u` and its derivative `du/ds` at normalised time
/// `s ∈ [0, 1]` of a stroke (module docs).
pub fn ease(s: f64, rest_before: bool, rest_after: bool) -> (f64, f64) {
    let g = |s: f64| (s + s * s - s * s * s, 1.0 + 2.0 * s - 3.0 * s * s);
    match (rest_before, rest_after) {
        (false, false) => (s, 1.0),
        (false, true) => g(s),
        (true, false) => {
            let (v, d) = g(1.0 - s);
            (1.0 - v, d)
        }
        (true, true) => {
            let w = std::f64::consts::TAU * s;
            (s - w.sin() / std::f64::consts::TAU, 1.0 - w.cos())
        }
    }
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn ease_is_monotone_from_0_to_1_with_zero_rate_at_rests() {
        for (b, a) in [(false, true), (true, false), (true, true)] {
            let (u0, d0) = ease(0.0, b, a);
            let (u1, d1) = ease(1.0, b, a);
            assert!(u0.abs() < 1e-12 && (u1 - 1.0).abs() < 1e-12);
            assert_eq!(d0.abs() < 1e-12, b);
            assert_eq!(d1.abs() < 1e-12, a);
            let mut prev = 0.0;
            for k in 1..=100 {
                let (u, _) = ease(k as f64 / 100.0, b, a);
                assert!(u >= prev - 1e-12);
                prev = u;
            }
        }
    }

    #[test]
    fn schedule_spreads_durations_and_inserts_rests() {
        let tau: Vec<f64> = (0..=14).map(|k| k as f64).collect();
        let p = TimingParams {
            rest_s: 2.0,
            rest_every: 3,
            duration_spread: 0.3,
        };
        let s = schedule(&tau, 2, 10, &p, &mut generator(7, 0));
        let d: Vec<f64> = (0..14).map(|j| s.ends[j] - s.tau[j]).collect();
        assert!(d.iter().all(|d| (0.7..=1.3).contains(d)));
        assert!(d.iter().any(|d| *d < 0.85) && d.iter().any(|d| *d > 1.15));
        // Rests after segmented strokes 3, 6, 9 (indices 4, 7, 10), not
        // after the last (11).
        let rests: Vec<usize> = (0..14).filter(|&j| s.rest_after[j]).collect();
        assert_eq!(rests, vec![4, 7, 10]);
        for &j in &rests {
            let r = s.tau[j + 1] - s.ends[j];
            assert!((1.6..=2.4).contains(&r), "{r}");
        }
        for j in (0..14).filter(|j| !s.rest_after[*j]) {
            assert_eq!(s.tau[j + 1], s.ends[j]);
        }
    }
}
