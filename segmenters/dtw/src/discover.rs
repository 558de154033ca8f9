//! Template discovery for the `dtw` segmenter: the most repeated stretch of
//! the template trial at the period found by autocorrelation, without any
//! manual bound (docs/segmentation-dtw.md, "Automatic template").
//!
//! 1. Every channel (motion and force) is put on a coarse clock
//!    ([`Coarse`], 8–25 Hz) and differentiated; the period `P` of each is
//!    the first major peak of the autocorrelation of its velocity
//!    ([`fast_period`]); the channel with the strongest peak gives `P`,
//!    unless another channel repeats at about `2P` with at least 70 % of
//!    its strength: then that one (the strongest channel was a second
//!    harmonic, e.g. a saw's height along a curved kerf).
//! 2. The active windows ([`active_windows`]) of that channel are where the
//!    motion is energetic and repeats with lag `P ± 40 %`; approach,
//!    retreat and long rests are outside. Windows less than a period
//!    apart are one (a stroke easing into a rest is not a rest).
//! 3. Rests: the overall activity `A = Σ_c (v_c / σ_c)²` is quiet
//!    (`A < 0.05 · p90(A)`) over runs of at least `0.1 P`. When the active
//!    window holds at least two such runs, the repetitions are separated by
//!    rests and the template runs from the middle of one rest to the middle
//!    of the next (the rests at its ends are then trimmed by `trim_rest`).
//!    Still runs at a high force (the hold of a push) are not rests: only
//!    runs whose mean force norm is in the lower half of the runs' range
//!    count. Where runs of low contact force (within 15 % of the force
//!    range above its 5th percentile) recur about a period apart, they are
//!    the rests instead, still or not (a drill backing off between pushes).
//! 4. Contact rests: when no pair of rests a period apart survives that
//!    filter (the hold-vs-rest level filter drops the between-push runs
//!    when the approach and retreat, at no contact at all, are lower still)
//!    but the low-force runs themselves are regular (at least three, each
//!    at least `0.2 P`, 70 % of consecutive ones `0.6–1.4 P` apart), the
//!    template is one repetition from the end of one run to the start of
//!    the next (the one nearest the median repetition's duration, not next
//!    to the approach or retreat), [`Discovery::contact`]; the segmenter
//!    then puts every end that borders a rest where the force leaves or
//!    reaches the rest's level and merges pieces with no rest between them
//!    ([`snap_to_contact`]).
//! 5. Otherwise the motion is continuous and the template runs from one
//!    maximum of the position of the most energetic repeating motion
//!    channel to the next (within `P ± 40 %`), skipping the window's first
//!    cycle: cycles then start at a fixed feature of the motion, as `afo`'s
//!    default `start_at = "maximum"`.

use taskframe_core::segmentation::{active_windows, coarse_rate, Coarse, Periodicity};
use taskframe_core::Trial;

/// Shortest and longest period searched, s.
pub const PERIOD_RANGE: (f64, f64) = (0.2, 12.0);

/// What discovery found in the template trial.
#[derive(Debug, Clone, PartialEq)]
pub struct Discovery {
    /// The template `[t_start, t_end]`, s.
    pub template: [f64; 2],
    /// The period and its strength.
    pub period: Periodicity,
    /// The channel that gave the period.
    pub channel: String,
    /// True when the repetitions are separated by rests.
    pub rests: bool,
    /// Continuous motion: the motion channel at whose maxima the template
    /// starts and ends (the segmenter snaps the ends of every match to the
    /// nearest maximum of it, [`crate::segmenter`]).
    pub feature: Option<String>,
    /// Contact rests: the repetitions are separated by runs of low contact
    /// force (push-hold-release with the tool resting or lifted between
    /// pushes) and the template runs from the end of one such run to the
    /// start of the next. The segmenter then moves every end that borders
    /// such a run to where the force leaves or reaches the rest's level
    /// ([`snap_to_contact`]).
    pub contact: bool,
}

/// A channel's samples (clock, values) in a trial.
fn samples<'a>(t: &'a Trial, name: &str) -> Option<(&'a [f64], &'a [f64])> {
    t.motion
        .column(name)
        .map(|c| (t.motion.t.as_slice(), c))
        .or_else(|| t.force.column(name).map(|c| (t.force.t.as_slice(), c)))
}

fn coarse_of(t: &Trial, name: &str) -> Option<Coarse> {
    let (a, b) = t.common_span();
    let (tt, y) = samples(t, name)?;
    Some(Coarse::new(tt, y, a, b, coarse_rate(b - a)))
}

/// `Σ a_k b_k` with eight independent partial sums (so that it
/// vectorises; the sum differs from the serial one by rounding only),
/// compiled for the best instruction set the CPU has ([`crate::simd`]:
/// the eight sums in two AVX2 vectors instead of four SSE2 ones; lane by
/// lane the same multiplications and additions, so the same bits on every
/// level).
fn dot(a: &[f64], b: &[f64]) -> f64 {
    crate::simd::dispatch(crate::simd::Level::best(), Dot(a, b))
}

/// [`dot`] as an operation for [`crate::simd::dispatch`].
struct Dot<'a>(&'a [f64], &'a [f64]);

impl pulp::WithSimd for Dot<'_> {
    type Output = f64;
    #[inline(always)]
    fn with_simd<S: pulp::Simd>(self, _: S) -> f64 {
        dot_eight(self.0, self.1)
    }
}

/// The body of [`dot`], inlined into each instruction-set level.
#[inline(always)]
fn dot_eight(a: &[f64], b: &[f64]) -> f64 {
    let n = a.len().min(b.len());
    let (a, b) = (&a[..n], &b[..n]);
    let mut acc = [0.0f64; 8];
    let (ca, cb) = (a.chunks_exact(8), b.chunks_exact(8));
    let tail: f64 = ca
        .remainder()
        .iter()
        .zip(cb.remainder())
        .map(|(x, y)| x * y)
        .sum();
    for (x, y) in ca.zip(cb) {
        for k in 0..8 {
            acc[k] += x[k] * y[k];
        }
    }
    acc.iter().sum::<f64>() + tail
}

/// [`taskframe_core::segmentation::period`] (the same rule: the first local maximum of the normalised
/// autocorrelation `ρ(L) = Σ v_k v_{k+L} / Σ v_k²` after its first zero
/// that reaches half the largest value beyond it, parabolic refinement,
/// strength at least [`taskframe_core::segmentation::MIN_STRENGTH`]) with
/// the lag sums computed with eight partial sums: the autocorrelation of every channel
/// of a 10-minute recording is most of the discovery's time otherwise.
pub fn fast_period(v: &[f64], rate: f64, min_s: f64, max_s: f64) -> Option<Periodicity> {
    taskframe_core::segmentation::period_with(v, rate, min_s, max_s, dot)
}

/// The period of a channel's level (its bin means less their mean, by
/// [`fast_period`]), the fallback when no channel's velocity repeats.
/// Push-hold-release repetitions whose phases spread by ±30 % have a
/// velocity whose autocorrelation is spread thin (sharp force edges at
/// jittered times: simulated drilling seeds 14 and 15 `low`, the strongest
/// velocity peak 0.26–0.31 on `fx`, after a shoulder at 0.15–0.19 that the
/// first-peak rule takes, below [`taskframe_core::segmentation::MIN_STRENGTH`]),
/// while the force level, a pulse per push, repeats clearly (0.63 at
/// 3.4 s on seed 14 `low`). A position that drifts (a drill advancing)
/// never crosses its mean once per period and has no period here.
pub fn level_period(k: &Coarse) -> Option<Periodicity> {
    if k.bins.is_empty() {
        return None;
    }
    let mean = k.bins.iter().sum::<f64>() / k.bins.len() as f64;
    let level: Vec<f64> = k.bins.iter().map(|b| b - mean).collect();
    fast_period(&level, k.rate, PERIOD_RANGE.0, PERIOD_RANGE.1)
}

/// Every channel's coarse signal and period over one trial, computed once
/// and shared by discovery and the active windows (each costs a pass over
/// the channel's samples and an autocorrelation).
#[derive(Debug, Clone)]
pub struct Analysis {
    names: Vec<String>,
    coarse: Vec<Option<Coarse>>,
    periods: Vec<Option<Periodicity>>,
    /// The active windows of the best channel ([`Analysis::windows`]),
    /// computed once.
    windows: std::cell::OnceCell<Vec<[usize; 2]>>,
}

impl Analysis {
    /// The coarse velocity and period of each of `channels` in `t`.
    pub fn new(t: &Trial, channels: &[String]) -> Self {
        let coarse: Vec<Option<Coarse>> = channels.iter().map(|c| coarse_of(t, c)).collect();
        let mut periods: Vec<Option<Periodicity>> = coarse
            .iter()
            .map(|k| {
                k.as_ref()
                    .and_then(|k| fast_period(&k.velocity, k.rate, PERIOD_RANGE.0, PERIOD_RANGE.1))
            })
            .collect();
        if periods.iter().all(Option::is_none) {
            // No velocity repeats: the periods of the levels instead
            // ([`level_period`]).
            periods = coarse
                .iter()
                .map(|k| k.as_ref().and_then(level_period))
                .collect();
        }
        Analysis {
            names: channels.to_vec(),
            coarse,
            periods,
            windows: std::cell::OnceCell::new(),
        }
    }

    /// The active windows ([`active_windows`], coarse samples) of the
    /// channel of [`Analysis::best`] at its period; empty without a period.
    pub fn windows(&self) -> &[[usize; 2]] {
        self.windows.get_or_init(|| match self.best_index() {
            Some(i) => {
                let (k, p) = (
                    self.coarse[i].as_ref().expect("a period has a signal"),
                    self.periods[i].expect("set"),
                );
                active_windows(&k.velocity, p.period_s * k.rate)
            }
            None => Vec::new(),
        })
    }

    /// The active windows of [`Analysis::windows`] in s, widened by a
    /// quarter period on each side, as [`trial_windows`].
    pub fn windows_s(&self) -> Vec<[f64; 2]> {
        let Some(i) = self.best_index() else {
            return Vec::new();
        };
        let (k, p) = (
            self.coarse[i].as_ref().expect("a period has a signal"),
            self.periods[i].expect("set"),
        );
        widen(k, &p, self.windows())
    }

    /// The strongest channel whose period lies within `0.6–1.4 period_s`
    /// (the template's period, when [`Analysis::best`]'s is a multiple of
    /// it: [`crate::segmenter`]), with that period and its active windows
    /// in s, widened as [`Analysis::windows_s`]; `None` when no channel
    /// repeats near `period_s`.
    pub fn near(&self, period_s: f64) -> Option<(Periodicity, Vec<[f64; 2]>)> {
        let i = self
            .periods
            .iter()
            .enumerate()
            .filter_map(|(i, p)| p.map(|p| (i, p)))
            .filter(|(_, p)| (0.6..=1.4).contains(&(p.period_s / period_s)))
            .max_by(|a, b| a.1.strength.total_cmp(&b.1.strength))
            .map(|(i, _)| i)?;
        let (k, p) = (
            self.coarse[i].as_ref().expect("a period has a signal"),
            self.periods[i].expect("set"),
        );
        Some((
            p,
            widen(k, &p, &active_windows(&k.velocity, p.period_s * k.rate)),
        ))
    }

    fn index(&self, name: &str) -> Option<usize> {
        self.names.iter().position(|n| n == name)
    }

    /// A channel's coarse signal.
    pub fn coarse(&self, name: &str) -> Option<&Coarse> {
        self.index(name).and_then(|i| self.coarse[i].as_ref())
    }

    /// A channel's period.
    pub fn period(&self, name: &str) -> Option<Periodicity> {
        self.index(name).and_then(|i| self.periods[i])
    }

    /// A channel's bin means (its level, not differentiated) in
    /// [`Coarse::velocity`]'s place.
    fn level(&self, name: &str) -> Option<Coarse> {
        self.coarse(name).map(|k| Coarse {
            t0: k.t0,
            rate: k.rate,
            velocity: k.bins.clone(),
            bins: Vec::new(),
        })
    }

    /// The channel of [`Analysis::best`]: the strongest period, unless
    /// that is a second harmonic. When another channel repeats at 1.7–2.3
    /// times that period with at least 70 % of its strength, the strongest
    /// such channel is taken: a repetition moves some channels at twice its
    /// rate (a saw's height along a curved kerf, `z ∝ x²`, peaks at both
    /// ends of every stroke), never at half of it.
    fn best_index(&self) -> Option<usize> {
        let mut best: Option<usize> = None;
        for (i, p) in self.periods.iter().enumerate() {
            if let Some(p) = p {
                if best.is_none_or(|b| p.strength > self.periods[b].expect("set").strength) {
                    best = Some(i);
                }
            }
        }
        let b = best?;
        let pb = self.periods[b].expect("set");
        let fundamental = self
            .periods
            .iter()
            .enumerate()
            .filter_map(|(i, p)| p.map(|p| (i, p)))
            .filter(|(_, p)| {
                (1.7..=2.3).contains(&(p.period_s / pb.period_s)) && p.strength >= 0.7 * pb.strength
            })
            .max_by(|a, b| a.1.strength.total_cmp(&b.1.strength))
            .map(|(i, _)| i);
        Some(fundamental.unwrap_or(b))
    }

    /// The channel whose velocity repeats most clearly, with its period
    /// and coarse signal.
    pub fn best(&self) -> Option<(String, Periodicity, Coarse)> {
        self.best_index().map(|i| {
            (
                self.names[i].clone(),
                self.periods[i].expect("set"),
                self.coarse[i].clone().expect("a period has a signal"),
            )
        })
    }
}

/// Runs (coarse sample ranges within window `w`, at least `min_len` long)
/// where the force norm over the force channels of `channels` is within
/// 15 % of its range above its 5th percentile; `None` without force
/// channels or force variation.
fn low_force_runs(
    t: &Trial,
    a: &Analysis,
    channels: &[String],
    w: [usize; 2],
    min_len: usize,
) -> Option<Vec<[usize; 2]>> {
    let fs: Vec<Coarse> = channels
        .iter()
        .filter(|c| t.force.column(c).is_some())
        .filter_map(|c| a.level(c))
        .collect();
    let n = fs.iter().map(|f| f.velocity.len()).min()?;
    let hi_w = w[1].min(n);
    if hi_w <= w[0] {
        return None;
    }
    let norm: Vec<f64> = (0..n)
        .map(|i| fs.iter().map(|f| f.velocity[i].powi(2)).sum::<f64>().sqrt())
        .collect();
    let mut sorted = norm[w[0]..hi_w].to_vec();
    sorted.sort_by(f64::total_cmp);
    let lo = sorted[(0.05 * (sorted.len() - 1) as f64) as usize];
    let hi = sorted[sorted.len() - 1];
    if hi - lo <= 1e-9 * hi.abs().max(1.0) {
        return None;
    }
    let cut = lo + 0.15 * (hi - lo);
    let mut runs = Vec::new();
    let mut i = w[0];
    while i < hi_w {
        if norm[i] <= cut {
            let a = i;
            while i < hi_w && norm[i] <= cut {
                i += 1;
            }
            if i - a >= min_len {
                runs.push([a, i]);
            }
        } else {
            i += 1;
        }
    }
    Some(runs)
}

/// The period of a trial: the channel of `channels` whose velocity repeats
/// most clearly, with its coarse signal.
pub fn trial_period(t: &Trial, channels: &[String]) -> Option<(String, Periodicity, Coarse)> {
    Analysis::new(t, channels).best()
}

/// The active windows of a trial, s, widened by a quarter period on each
/// side (empty when none is found).
pub fn trial_windows(k: &Coarse, p: &Periodicity) -> Vec<[f64; 2]> {
    widen(k, p, &active_windows(&k.velocity, p.period_s * k.rate))
}

/// Windows `w` (coarse samples of `k`) in s, widened by a quarter period;
/// consecutive windows less than a period apart are one window: a gap
/// shorter than a period is too short for a rest between repetitions (it
/// is a stroke that eases in or out of a rest, slow enough to fall below
/// the energy cut), and a repetition across it would be cut in two.
fn widen(k: &Coarse, p: &Periodicity, w: &[[usize; 2]]) -> Vec<[f64; 2]> {
    let m = 0.25 * p.period_s;
    let mut out: Vec<[f64; 2]> = Vec::with_capacity(w.len());
    for w in w {
        let s = [
            k.time(w[0]) - 0.5 / k.rate - m,
            k.time(w[1] - 1) + 0.5 / k.rate + m,
        ];
        match out.last_mut() {
            Some(l) if s[0] - l[1] < p.period_s => l[1] = l[1].max(s[1]),
            _ => out.push(s),
        }
    }
    out
}

/// Discovers a template in trial `t` from `channels`; `Err` says what was
/// tried.
pub fn discover(t: &Trial, channels: &[String]) -> Result<Discovery, String> {
    discover_with(t, &Analysis::new(t, channels), channels)
}

/// [`discover`] with the trial's [`Analysis`] already made.
pub fn discover_with(t: &Trial, an: &Analysis, channels: &[String]) -> Result<Discovery, String> {
    let Some((name, per, k)) = an.best() else {
        return Err(format!(
            "no period between {} s and {} s in the autocorrelation of the velocity of any of {}",
            PERIOD_RANGE.0,
            PERIOD_RANGE.1,
            channels.join(", ")
        ));
    };
    let pl = per.period_s * k.rate;
    let wins = an.windows();
    let Some(&w) = wins.iter().max_by_key(|w| w[1] - w[0]) else {
        return Err(format!(
            "period {:.3} s (strength {:.2} on `{name}`) but no stretch where the motion is energetic and repeats for two periods",
            per.period_s, per.strength
        ));
    };
    // Overall activity on the coarse clock.
    let coarse: Vec<&Coarse> = channels.iter().filter_map(|c| an.coarse(c)).collect();
    let n = coarse.iter().map(|c| c.velocity.len()).min().unwrap_or(0);
    let mut act = vec![0.0; n];
    for c in &coarse {
        let v = &c.velocity[..n];
        let sd = (v[w[0]..w[1].min(n)].iter().map(|x| x * x).sum::<f64>()
            / (w[1].min(n) - w[0]).max(1) as f64)
            .sqrt();
        if sd > 0.0 {
            for (a, x) in act.iter_mut().zip(v) {
                *a += (x / sd).powi(2);
            }
        }
    }
    let mut sorted: Vec<f64> = act[w[0]..w[1].min(n)].to_vec();
    sorted.sort_by(f64::total_cmp);
    let p90 = sorted
        .get((0.9 * sorted.len().saturating_sub(1) as f64) as usize)
        .copied()
        .unwrap_or(0.0);
    let quiet_min = ((0.1 * pl).ceil() as usize).max(2);
    let mut quiet: Vec<[usize; 2]> = Vec::new();
    let mut i = w[0];
    while i < w[1].min(n) {
        if act[i] < 0.05 * p90 {
            let a = i;
            while i < w[1].min(n) && act[i] < 0.05 * p90 {
                i += 1;
            }
            if i - a >= quiet_min {
                quiet.push([a, i]);
            }
        } else {
            i += 1;
        }
    }
    // Runs of low contact force (force norm within 15 % of its range above
    // its 5th percentile in the window): where a tool is lifted or
    // released between pushes, which may move (a drill backing off) and so
    // not be still. They are the rests ...
    let low = low_force_runs(t, an, channels, w, quiet_min);
    if let Some(low) = low.clone() {
        // ... when consecutive ones are about a period apart all through
        // the window: at least half as many such pairs as the periods in
        // the window (as for contact rests, [`contact_pair`]). One or two
        // such pairs are dips of a continuous motion's force: wiping seed
        // 39 `low` pressed less at five places of a group of about six
        // strokes, two pairs of them about a period apart (1.17 and 1.35
        // periods), and the template ran from the middle of one dip to
        // the middle of the next, half a stroke off every stroke.
        let spaced = low
            .windows(2)
            .filter(|r| {
                let d = 0.5 * ((r[1][0] + r[1][1]) as f64 - (r[0][0] + r[0][1]) as f64);
                (0.5 * pl..=1.5 * pl).contains(&d)
            })
            .count();
        if spaced > 0 && spaced as f64 >= 0.5 * (w[1] - w[0]) as f64 / pl {
            quiet = low;
        }
    }
    // A hold (push-hold-release) is as still as a rest; rests are the
    // still runs at the lower force: keep the runs whose mean force norm is
    // at most halfway between the lowest and the highest run's.
    let force: Vec<&String> = channels
        .iter()
        .filter(|c| t.force.column(c).is_some())
        .collect();
    if quiet.len() >= 2 && !force.is_empty() {
        let fs: Vec<Coarse> = force.iter().filter_map(|c| an.level(c)).collect();
        let level = |q: &[usize; 2]| -> f64 {
            (q[0]..q[1])
                .map(|i| {
                    fs.iter()
                        .map(|f| f.velocity.get(i).map_or(0.0, |v| v * v))
                        .sum::<f64>()
                        .sqrt()
                })
                .sum::<f64>()
                / (q[1] - q[0]).max(1) as f64
        };
        let levels: Vec<f64> = quiet.iter().map(level).collect();
        let lo = levels.iter().copied().fold(f64::INFINITY, f64::min);
        let hi = levels.iter().copied().fold(f64::NEG_INFINITY, f64::max);
        let cut = lo + 0.5 * (hi - lo);
        quiet = quiet
            .into_iter()
            .zip(levels)
            .filter(|(_, l)| *l <= cut + 1e-12)
            .map(|(q, _)| q)
            .collect();
    }
    let time = |i: f64| k.t0 + (i + 0.5) / k.rate;
    // From the middle of one rest to the middle of the next: the pair
    // whose spacing is closest to the period, if it is within 0.5–1.6
    // periods (two runs far apart are a rest before and after the whole
    // activity, not the rests between repetitions).
    let mids: Vec<f64> = quiet.iter().map(|q| 0.5 * (q[0] + q[1]) as f64).collect();
    let pair = mids
        .windows(2)
        .enumerate()
        .map(|(j, m)| (j, ((m[1] - m[0]) - pl).abs()))
        .min_by(|a, b| a.1.total_cmp(&b.1))
        .filter(|&(_, e)| e <= 0.6 * pl && quiet.len() >= 2);
    if let Some((j, _)) = pair {
        return Ok(Discovery {
            template: [time(mids[j]), time(mids[j + 1])],
            period: per,
            channel: name,
            rests: true,
            feature: None,
            contact: false,
        });
    }
    // Contact rests: low-force runs at a regular spacing, each a fair part
    // of the period (a drill backing off or resting between pushes; not
    // the short force dips at a wiping stroke's turning points). The
    // template is one repetition between two of them.
    if let Some((r0, r1)) = low
        .as_deref()
        .and_then(|l| contact_pair(l, pl, (w[1] - w[0]) as f64))
    {
        return Ok(Discovery {
            template: [k.t0 + r0[1] as f64 / k.rate, k.t0 + r1[0] as f64 / k.rate],
            period: per,
            channel: name,
            rests: true,
            feature: None,
            contact: true,
        });
    }
    // Continuous: maxima of the most energetic repeating motion channel.
    let motion: Vec<&String> = channels
        .iter()
        .filter(|c| t.motion.column(c).is_some())
        .collect();
    let mut pick: Option<(&String, f64)> = None;
    for c in motion {
        let (Some(kc), Some(pc)) = (an.coarse(c), an.period(c)) else {
            continue;
        };
        if pc.strength < 0.8 * per.strength.min(0.9) {
            continue;
        }
        let hi = w[1].min(kc.velocity.len());
        let e = kc.velocity[w[0]..hi].iter().map(|x| x * x).sum::<f64>();
        if pick.is_none_or(|(_, b)| e > b) {
            pick = Some((c, e));
        }
    }
    let (t0w, t1w) = (time(w[0] as f64), time(w[1] as f64 - 1.0));
    let mut feature = None;
    let tpl = match pick.and_then(|(c, _)| samples(t, c).map(|s| (c, s))) {
        Some((c, (tt, y))) => {
            let argmax = |a: f64, b: f64| -> Option<f64> {
                let i0 = tt.partition_point(|&x| x < a);
                let i1 = tt.partition_point(|&x| x <= b);
                (i0..i1)
                    .max_by(|&i, &j| y[i].total_cmp(&y[j]))
                    .map(|i| tt[i])
            };
            let ps = per.period_s;
            let s = argmax(t0w + ps, t0w + 2.0 * ps);
            let e = s.and_then(|s| argmax(s + 0.6 * ps, s + 1.4 * ps));
            match (s, e) {
                (Some(s), Some(e)) if e > s && e <= t1w + 0.25 * ps => {
                    feature = Some(c.clone());
                    [s, e]
                }
                _ => [t0w, (t0w + ps).min(t1w)],
            }
        }
        None => [t0w + per.period_s, (t0w + 2.0 * per.period_s).min(t1w)],
    };
    Ok(Discovery {
        template: tpl,
        period: per,
        channel: name,
        rests: false,
        feature,
        contact: false,
    })
}

/// The low-force runs `low` (coarse samples) as contact rests between
/// repetitions of period `pl` (coarse samples): at least three runs of at
/// least `0.2 pl` whose consecutive midpoints are `0.6–1.4 pl` apart for
/// at least 70 % of the pairs, the median repetition between them at least
/// `0.3 pl` long, and the regular pairs at least half as many as the
/// periods in the window (`wlen` coarse samples long): contact rests come
/// between most repetitions, all through the window. Wiping seed 15 `low`
/// pressed less over three strokes of a group of five (three low-force
/// runs, two regular pairs, in a window of 6.2 periods): not contact
/// rests, but that group's continuous strokes (before, the template was
/// the stretch between two such runs, and the whole trial one segment).
/// Returns the two consecutive runs between
/// which the repetition is nearest the median one's duration, preferring
/// pairs that do not start at
/// the first run or end at the last (those border the approach and the
/// retreat).
fn contact_pair(low: &[[usize; 2]], pl: f64, wlen: f64) -> Option<([usize; 2], [usize; 2])> {
    let runs: Vec<[usize; 2]> = low
        .iter()
        .copied()
        .filter(|r| (r[1] - r[0]) as f64 >= 0.2 * pl)
        .collect();
    if runs.len() < 3 {
        return None;
    }
    let mid = |r: &[usize; 2]| 0.5 * (r[0] + r[1]) as f64;
    let spacing: Vec<f64> = runs.windows(2).map(|w| mid(&w[1]) - mid(&w[0])).collect();
    let regular = spacing
        .iter()
        .filter(|&&d| (0.6 * pl..=1.4 * pl).contains(&d))
        .count();
    if (regular as f64) < 0.7 * spacing.len() as f64 || (regular as f64) < 0.5 * wlen / pl {
        return None;
    }
    // The repetition between runs j and j + 1, and the median of them.
    let body = |j: usize| (runs[j + 1][0] - runs[j][1]) as f64;
    let mut bodies: Vec<f64> = (0..spacing.len()).map(body).collect();
    bodies.sort_by(f64::total_cmp);
    let median = bodies[bodies.len() / 2];
    // A repetition between contact rests is a fair part of the period (a
    // drill's push, hold and release about half of it); short bodies
    // between long low-force runs are the dips of a continuous motion's
    // force (a wiping stroke pressing less at one end).
    if median < 0.3 * pl {
        return None;
    }
    let inner = if spacing.len() >= 3 {
        1..spacing.len() - 1
    } else {
        0..spacing.len()
    };
    let best = inner
        .filter(|&j| (0.6 * pl..=1.4 * pl).contains(&spacing[j]) && body(j) >= 0.3 * pl)
        .min_by(|&a, &b| {
            (body(a) - median)
                .abs()
                .total_cmp(&(body(b) - median).abs())
        })?;
    Some((runs[best], runs[best + 1]))
}

/// Moves the ends of segments (`[start, end]`, s) that border a contact
/// rest to where the force leaves or reaches the rest's level. `t`, `f`:
/// the trial's force norm on its clock; `min_rest`: the shortest rest, in
/// samples of `t`.
///
/// With `lo`, `hi` the 5th and 99.5th percentiles of `f`, a rest is a run
/// of at least `min_rest` samples at or below `cut = lo + 0.15 (hi − lo)`
/// (as in discovery). A start is moved when, within ±50 % of `d` (the
/// longer of the segment's duration and `min_dur`, below), the force rises through `cut` after such a run: to the last
/// sample at the rest's level before that rise, i.e. at or below
/// `θ = r + max(0.05 (hi − r), 4 σ)` (`r`, `σ`: the median and the
/// MAD-based standard deviation of the force over the run's last
/// `min_rest` samples; `θ ≤ cut`). An end likewise, to the first sample at
/// the level of the rest that follows a fall through `cut`. A
/// half-cosine push that takes 20 % of the repetition reaches 5 % of its
/// level 3 % of the repetition after its onset.
///
/// Returns the groups of consecutive segments with no rest between them
/// (overlapping, or no run of `min_rest` samples at or below `cut` between
/// one's end and the next one's start): the pieces of one repetition that
/// the caller merges. One group per segment when nothing is merged.
///
/// `d` is the segment's duration or `min_dur` (s, the template's
/// duration), the longer: a match that dropped part of a long hold is
/// shorter than its repetition, and its own duration too short a radius
/// to reach the release.
pub fn snap_to_contact(
    segs: &mut [[f64; 2]],
    t: &[f64],
    f: &[f64],
    min_rest: usize,
    min_dur: f64,
) -> Vec<std::ops::Range<usize>> {
    let n = t.len().min(f.len());
    let single = |k: usize| (0..k).map(|i| i..i + 1).collect();
    if n < 3 || min_rest == 0 {
        return single(segs.len());
    }
    // The two order statistics (selection, not a sort of the recording).
    let mut sorted = f[..n].to_vec();
    let mut q = |p: f64| {
        *sorted
            .select_nth_unstable_by(((p * (n - 1) as f64) as usize).min(n - 1), f64::total_cmp)
            .1
    };
    let (lo, hi) = (q(0.05), q(0.995));
    if hi - lo <= 1e-9 * hi.abs().max(1.0) {
        return single(segs.len());
    }
    let cut = lo + 0.15 * (hi - lo);
    let at = |v: f64| t[..n].partition_point(|&x| x < v).min(n - 1);
    // Rest level threshold over samples [a, b).
    let theta = |a: usize, b: usize| -> f64 {
        let mut v = f[a..b].to_vec();
        v.sort_by(f64::total_cmp);
        let r = v[v.len() / 2];
        let mut dev: Vec<f64> = v.iter().map(|x| (x - r).abs()).collect();
        dev.sort_by(f64::total_cmp);
        let sd = 1.4826 * dev[dev.len() / 2];
        (r + (0.05 * (hi - r)).max(4.0 * sd)).min(cut)
    };
    let is_rise =
        |i: usize| f[i] > cut && f[i - 1] <= cut && f[i - min_rest..i].iter().all(|&x| x <= cut);
    let is_fall = |i: usize| {
        f[i] > cut && f[i + 1] <= cut && f[i + 1..=i + min_rest].iter().all(|&x| x <= cut)
    };
    for j in 0..segs.len() {
        // An end in contact (above `cut`) with no rise or fall within
        // reach lies inside a hold longer than the radius: it is walked
        // to the rise before it (after the previous segment's end) or the
        // fall after it (before the next segment's start), since a
        // repetition between contact rests starts and ends at one.
        let prev_end = if j > 0 { at(segs[j - 1][1]) } else { 0 };
        let next_start = segs.get(j + 1).map_or(n - 1, |x| at(x[0]));
        let s = &mut segs[j];
        let dur = (s[1] - s[0]).max(min_dur);
        let (r0, r1) = (at(s[0] - 0.5 * dur), at(s[0] + 0.5 * dur));
        // Rises through `cut` after a rest, the one nearest the start.
        let k0 = at(s[0]);
        let rise = (r0.max(min_rest)..=r1.min(n - 1))
            .filter(|&i| is_rise(i))
            .min_by_key(|&i| i.abs_diff(k0))
            .or_else(|| {
                (f[k0] > cut)
                    .then(|| {
                        (prev_end.max(min_rest)..=k0)
                            .rev()
                            .find(|&i| f[i] <= cut || is_rise(i))
                            .filter(|&i| is_rise(i))
                    })
                    .flatten()
            });
        if let Some(i) = rise {
            let th = theta(i - min_rest, i);
            let mut j = i - 1;
            while j > i - min_rest && f[j] > th {
                j -= 1;
            }
            s[0] = t[j];
        }
        let (r0, r1) = (at(s[1] - 0.5 * dur), at(s[1] + 0.5 * dur));
        let k1 = at(s[1]);
        let last = n.saturating_sub(min_rest + 1);
        let fall = (r0..=r1.min(last))
            .filter(|&i| is_fall(i))
            .min_by_key(|&i| i.abs_diff(k1))
            .or_else(|| {
                (f[k1] > cut)
                    .then(|| {
                        (k1..=next_start.min(last))
                            .find(|&i| f[i + 1] <= cut)
                            .filter(|&i| is_fall(i))
                    })
                    .flatten()
            });
        if let Some(i) = fall {
            let th = theta(i + 1, i + 1 + min_rest);
            let mut j = i + 1;
            while j < i + min_rest && f[j] > th {
                j += 1;
            }
            s[1] = t[j];
        }
    }
    // A rest between consecutive segments: a run of `min_rest` samples at
    // or below `cut`.
    let rest_between = |a: f64, b: f64| -> bool {
        if b <= a {
            return false;
        }
        let mut run = 0;
        for &x in &f[at(a)..=at(b)] {
            run = if x <= cut { run + 1 } else { 0 };
            if run >= min_rest {
                return true;
            }
        }
        false
    };
    let mut groups: Vec<std::ops::Range<usize>> = Vec::new();
    for i in 0..segs.len() {
        match groups.last_mut() {
            Some(g) if !rest_between(segs[i - 1][1], segs[i][0]) => g.end = i + 1,
            _ => groups.push(i..i + 1),
        }
    }
    groups
}

#[cfg(test)]
mod tests {
    use super::*;
    use taskframe_core::segmentation::period;

    #[test]
    fn fast_period_is_core_period_up_to_rounding() {
        // A sine with a slow drift and xorshift noise, and pure noise.
        let mut s = 88172645463325252u64;
        let mut noise = move || crate::test_series::unit(&mut s) - 0.5;
        let v: Vec<f64> = (0..5003)
            .map(|k| (k as f64 * 0.13).sin() + 0.01 * k as f64 / 5003.0 + 0.3 * noise())
            .collect();
        let (a, b) = (
            period(&v, 13.3, 0.2, 12.0),
            fast_period(&v, 13.3, 0.2, 12.0),
        );
        let (a, b) = (a.unwrap(), b.unwrap());
        assert!((a.period_s - b.period_s).abs() < 1e-9, "{a:?} {b:?}");
        assert!(
            (a.period_s - std::f64::consts::TAU / 0.13 / 13.3).abs() < 0.05,
            "{a:?}"
        );
        assert!((a.strength - b.strength).abs() < 1e-12);
        let w: Vec<f64> = (0..3001).map(|_| noise()).collect();
        assert_eq!(period(&w, 25.0, 0.2, 12.0), None);
        assert_eq!(fast_period(&w, 25.0, 0.2, 12.0), None);
        assert_eq!(fast_period(&[0.0; 500], 25.0, 0.2, 12.0), None);
        assert_eq!(dot(&[1.0; 19], &[2.0; 19]), 38.0);
    }

    #[test]
    fn dot_has_the_same_bits_on_every_level() {
        // The dispatched dot against its body run without target
        // features, bit for bit, on every level the CPU has, lengths
        // 0–70 (every remainder of the eight sums).
        let mut s: u64 = 0x2545_f491_4f6c_dd1d;
        let mut val = move || crate::test_series::unit(&mut s) * 2.0 - 1.0;
        for n in 0..=70 {
            let a: Vec<f64> = (0..n).map(|_| val() * 1e3).collect();
            let b: Vec<f64> = (0..n + 3).map(|_| val() * 1e-2).collect();
            let want = dot_eight(&a, &b).to_bits();
            for level in crate::simd::Level::available() {
                let got = crate::simd::dispatch(level, Dot(&a, &b));
                assert_eq!(got.to_bits(), want, "n {n} {level:?}");
            }
        }
    }
}
