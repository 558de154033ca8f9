//! The segmentation report: what a segmenter found in each trial and why
//! it kept or rejected each candidate (JSON `segmentation`, the HTML
//! timeline).
//!
//! A segmenter returns it from [`crate::plugin::Segmenter::segment_report`];
//! the default implementation reports the segments only (no active window,
//! no period, no rejections), so every segmenter has one.

use serde_json::{json, Value};

use crate::phase::Segment;
use crate::report::num;
use crate::trial::Trial;

/// A candidate repetition that a segmenter did not keep.
#[derive(Debug, Clone, PartialEq)]
pub struct Rejected {
    /// Start time, s.
    pub start: f64,
    /// End time, s.
    pub end: f64,
    /// Why it was rejected (one sentence with the measured figure and its
    /// limit).
    pub reason: String,
}

/// The segmentation of one trial.
#[derive(Debug, Clone, PartialEq, Default)]
pub struct TrialSegmentation {
    /// The trial's name.
    pub trial: String,
    /// The signal the segmenter followed (a column, a projection such as
    /// `pc1(x,y)`, or a list of channels).
    pub signal: String,
    /// The active windows `[start, end]` (s) in which repetitions were
    /// searched; empty: the whole recording.
    pub active: Vec<[f64; 2]>,
    /// The period found (s), where the segmenter finds one.
    pub period_s: Option<f64>,
    /// The kept segments, in time order.
    pub segments: Vec<Segment>,
    /// One quality figure per kept segment (see
    /// [`SegmentationReport::quality`] for its meaning; lower is better).
    pub quality: Vec<f64>,
    /// Candidates that were not kept, in time order.
    pub rejected: Vec<Rejected>,
    /// True when the segments are back-to-back cycles of a periodic motion
    /// (each ends where the next starts): their mean is a closed cycle and
    /// a rhythmic primitive fits it.
    pub periodic: bool,
}

/// The segmentation of every trial of a recipe.
#[derive(Debug, Clone, PartialEq, Default)]
pub struct SegmentationReport {
    /// The segmenter plugin's name.
    pub method: String,
    /// What the per-segment quality figure is (e.g. "relative prediction
    /// error rms(e)/std(u)", "normalised DTW distance").
    pub quality: String,
    /// One entry per trial, in recipe order.
    pub trials: Vec<TrialSegmentation>,
}

impl SegmentationReport {
    /// A report with the segments only (the default of
    /// [`crate::plugin::Segmenter::segment_report`]).
    pub fn basic(method: &str, trials: &[Trial], segments: &[Vec<Segment>]) -> Self {
        SegmentationReport {
            method: method.to_string(),
            quality: String::new(),
            trials: trials
                .iter()
                .zip(segments)
                .map(|(t, s)| TrialSegmentation {
                    trial: t.name.clone(),
                    segments: s.clone(),
                    quality: Vec::new(),
                    periodic: back_to_back(s),
                    ..Default::default()
                })
                .collect(),
        }
    }

    /// The segments of every trial (the segmenter's result).
    pub fn segments(&self) -> Vec<Vec<Segment>> {
        self.trials.iter().map(|t| t.segments.clone()).collect()
    }

    /// True when every trial's segments are back-to-back cycles
    /// ([`TrialSegmentation::periodic`]) and there is at least one trial.
    pub fn periodic(&self) -> bool {
        !self.trials.is_empty() && self.trials.iter().all(|t| t.periodic)
    }

    /// The JSON object `segmentation` of the report: method, quality
    /// measure, `periodic`, per trial its signal, active windows, period,
    /// segments with quality and rejected candidates, and `rejected`: every
    /// rejection of every trial with its trial name and reason.
    pub fn to_json(&self) -> Value {
        let pair = |a: f64, b: f64| json!([num(a), num(b)]);
        let trials: Vec<Value> = self
            .trials
            .iter()
            .map(|t| {
                json!({
                    "trial": t.trial,
                    "signal": t.signal,
                    "active": t.active.iter().map(|w| pair(w[0], w[1])).collect::<Vec<_>>(),
                    "period_s": t.period_s.map_or(Value::Null, num),
                    "periodic": t.periodic,
                    "segments": t.segments.iter().enumerate().map(|(i, s)| json!({
                        "start": num(s.start),
                        "end": num(s.end),
                        "quality": t.quality.get(i).copied().map_or(Value::Null, num),
                    })).collect::<Vec<_>>(),
                    "rejected": t.rejected.iter().map(rejected_json).collect::<Vec<_>>(),
                })
            })
            .collect();
        let rejected: Vec<Value> = self
            .trials
            .iter()
            .flat_map(|t| {
                t.rejected.iter().map(|r| {
                    let mut v = rejected_json(r);
                    v["trial"] = json!(t.trial);
                    v
                })
            })
            .collect();
        json!({
            "method": self.method,
            "quality": self.quality,
            "periodic": self.periodic(),
            "trials": trials,
            "rejected": rejected,
        })
    }
}

fn rejected_json(r: &Rejected) -> Value {
    json!({ "start": num(r.start), "end": num(r.end), "reason": r.reason })
}

/// True when there are at least two segments and each ends where the next
/// starts (within 1 % of the mean segment duration): back-to-back cycles.
pub fn back_to_back(segments: &[Segment]) -> bool {
    if segments.len() < 2 {
        return false;
    }
    let mean = segments.iter().map(|s| s.end - s.start).sum::<f64>() / segments.len() as f64;
    segments
        .windows(2)
        .all(|w| (w[1].start - w[0].end).abs() <= 0.01 * mean)
}

/// Checks the segmenter contract on one trial's segments: each has
/// `start < end`, lies inside `[t0, t1]`, and they are in time order
/// without overlap. Returns the first violation.
pub fn check_segments(segments: &[Segment], t0: f64, t1: f64) -> Result<(), String> {
    for (i, s) in segments.iter().enumerate() {
        if !(s.start.is_finite() && s.end.is_finite() && s.start < s.end) {
            return Err(format!("segment {i}: [{}, {}] is empty", s.start, s.end));
        }
        if s.start < t0 - 1e-9 || s.end > t1 + 1e-9 {
            return Err(format!(
                "segment {i}: [{}, {}] is outside the recording [{t0}, {t1}]",
                s.start, s.end
            ));
        }
        if i > 0 && s.start < segments[i - 1].end - 1e-9 {
            return Err(format!(
                "segment {i}: starts at {} before segment {} ends at {}",
                s.start,
                i - 1,
                segments[i - 1].end
            ));
        }
    }
    Ok(())
}

/// The dominant period of a signal and how clearly it repeats.
#[derive(Debug, Clone, Copy, PartialEq)]
pub struct Periodicity {
    /// The period, s (the first major peak of the autocorrelation).
    pub period_s: f64,
    /// Normalised autocorrelation at that lag, `r(L)/r(0)` ∈ (0, 1]: 1 for
    /// a perfectly repeating signal, near 0 for none.
    pub strength: f64,
}

/// A signal on a coarse even clock, for period and activity analysis.
#[derive(Debug, Clone, PartialEq)]
pub struct Coarse {
    /// Time of sample 0, s.
    pub t0: f64,
    /// Sample rate, Hz.
    pub rate: f64,
    /// The samples' rate of change (central differences of the bin
    /// means), unit/s.
    pub velocity: Vec<f64>,
    /// The bin means.
    pub bins: Vec<f64>,
}

impl Coarse {
    /// `y(t)` (samples at times `t`, sorted) over `[t0, t1]` on an even
    /// clock at `rate` Hz: each output sample is the mean of the input
    /// samples in its bin `[t0 + k/rate, t0 + (k+1)/rate)` (linear
    /// interpolation at the bin's centre where the bin is empty), then
    /// differentiated by central differences. O(n).
    pub fn new(t: &[f64], y: &[f64], t0: f64, t1: f64, rate: f64) -> Coarse {
        let n = (((t1 - t0) * rate).floor() as usize).max(1);
        let mut bins = vec![0.0; n];
        let mut a = t.partition_point(|&v| v < t0);
        for (k, b) in bins.iter_mut().enumerate() {
            let hi = t0 + (k + 1) as f64 / rate;
            let mut sum = 0.0;
            let mut cnt = 0usize;
            let start = a;
            while a < t.len() && t[a] < hi {
                sum += y[a];
                cnt += 1;
                a += 1;
            }
            *b = if cnt > 0 {
                sum / cnt as f64
            } else {
                let tc = t0 + (k as f64 + 0.5) / rate;
                let j = start.min(t.len().saturating_sub(1));
                if j == 0 || t.len() < 2 {
                    y.get(j).copied().unwrap_or(0.0)
                } else {
                    let (ta, tb, ya, yb) = (t[j - 1], t[j], y[j - 1], y[j]);
                    if tb > ta {
                        ya + (yb - ya) * ((tc - ta) / (tb - ta)).clamp(0.0, 1.0)
                    } else {
                        yb
                    }
                }
            };
        }
        let velocity = (0..n)
            .map(|k| {
                let (a, b) = (k.saturating_sub(1), (k + 1).min(n - 1));
                if b > a {
                    (bins[b] - bins[a]) * rate / (b - a) as f64
                } else {
                    0.0
                }
            })
            .collect();
        Coarse {
            t0,
            rate,
            velocity,
            bins,
        }
    }

    /// Like [`Coarse::new`] but keeping the bin means themselves (in
    /// `velocity`'s place, not differentiated): the signal's level.
    pub fn levels(t: &[f64], y: &[f64], t0: f64, t1: f64, rate: f64) -> Coarse {
        let mut c = Coarse::new(t, y, t0, t1, rate);
        c.velocity = c.bins;
        c.bins = Vec::new();
        c
    }

    /// Time of coarse sample `k`, s (the centre of its bin).
    pub fn time(&self, k: usize) -> f64 {
        self.t0 + (k as f64 + 0.5) / self.rate
    }
}

/// The coarse rate for period analysis of a recording `duration` s long:
/// 25 Hz, lowered for long recordings so that at most 8000 samples are
/// analysed (at least 8 Hz).
pub fn coarse_rate(duration: f64) -> f64 {
    if duration > 0.0 {
        (8000.0 / duration).clamp(8.0, 25.0)
    } else {
        25.0
    }
}

/// Smallest autocorrelation strength [`period`] accepts as a period (white
/// noise reaches about 0.05 on a few thousand samples; the repetitions of
/// the simulated tasks with ±30 % spread 0.4–0.9).
pub const MIN_STRENGTH: f64 = 0.2;

/// The dominant period of `v` (sampled at `rate` Hz) between `min_s` and
/// `max_s`, from its normalised autocorrelation
/// `ρ(L) = Σ v_k v_{k+L} / Σ v_k²`: the first local maximum after ρ's
/// first zero crossing that reaches half the largest ρ there, refined by a
/// parabola. Velocities are used so that a slow approach or a drift does
/// not dominate, and rests (v ≈ 0) add nothing to either sum. `None` when
/// `v` is zero, no such peak exists below `max_s`, or the peak is below
/// [`MIN_STRENGTH`].
pub fn period(v: &[f64], rate: f64, min_s: f64, max_s: f64) -> Option<Periodicity> {
    let lmax = lag_range(v.len(), rate, min_s, max_s)?;
    let sums = lag_sums(v, lmax + 1);
    peak(&sums, rate, min_s, lmax)
}

/// [`period`] with the lag sums `Σ a_k b_k` computed by `dot` (a caller
/// with many long channels passes a faster summation order; the sums, and
/// so the last digits of the period, are then its own). `period` is
/// `period_with` with the sequential sum `Σ_k` in k order.
pub fn period_with(
    v: &[f64],
    rate: f64,
    min_s: f64,
    max_s: f64,
    dot: impl Fn(&[f64], &[f64]) -> f64,
) -> Option<Periodicity> {
    let n = v.len();
    let lmax = lag_range(n, rate, min_s, max_s)?;
    let sums: Vec<f64> = (0..=lmax + 1).map(|l| dot(&v[..n - l], &v[l..])).collect();
    peak(&sums, rate, min_s, lmax)
}

/// The longest lag searched, `min(⌈max_s · rate⌉, (n − 2) / 2)`; `None`
/// when it leaves fewer than three lags above `⌊min_s · rate⌋`.
fn lag_range(n: usize, rate: f64, min_s: f64, max_s: f64) -> Option<usize> {
    let lmax = ((max_s * rate).ceil() as usize).min(n.saturating_sub(2) / 2);
    let lmin = ((min_s * rate).floor() as usize).max(1);
    (lmax >= lmin + 2).then_some(lmax)
}

/// `Σ_k v_k v_{k+L}` for `L = 0 ..= top`, each summed in k order from −0
/// (the sequential sum, bit for bit), but eight lags per sweep over `v`,
/// so that eight chains of dependent additions overlap instead of running
/// one after the other.
fn lag_sums(v: &[f64], top: usize) -> Vec<f64> {
    let n = v.len();
    let mut out = vec![0.0; top + 1];
    let mut l = 0;
    while l <= top {
        let m = (top + 1 - l).min(8);
        let mut s = [-0.0f64; 8];
        // Every k < common has all m products in range.
        let common = n.saturating_sub(l + m - 1);
        if m == 8 {
            let a = &v[..common];
            let b = &v[l..l + common + 7];
            for (k, &x) in a.iter().enumerate() {
                let w = &b[k..k + 8];
                s[0] += x * w[0];
                s[1] += x * w[1];
                s[2] += x * w[2];
                s[3] += x * w[3];
                s[4] += x * w[4];
                s[5] += x * w[5];
                s[6] += x * w[6];
                s[7] += x * w[7];
            }
        } else {
            for k in 0..common {
                let x = v[k];
                for (j, acc) in s.iter_mut().enumerate().take(m) {
                    *acc += x * v[k + l + j];
                }
            }
        }
        for (j, acc) in s.iter_mut().enumerate().take(m) {
            for k in common..n.saturating_sub(l + j) {
                *acc += v[k] * v[k + l + j];
            }
            out[l + j] = *acc;
        }
        l += m;
    }
    out
}

/// The period from the lag sums `sums[L]`, `L = 0 ..= lmax + 1` (see
/// [`period`]): `ρ(L) = sums[L] / sums[0]`, the first local maximum after
/// ρ's first zero crossing reaching half the largest ρ there, parabola-refined.
fn peak(sums: &[f64], rate: f64, min_s: f64, lmax: usize) -> Option<Periodicity> {
    let lmin = ((min_s * rate).floor() as usize).max(1);
    let r0 = sums[0];
    if !(r0.is_finite() && r0 > 0.0) {
        return None;
    }
    let r: Vec<f64> = sums.iter().map(|s| s / r0).collect();
    let z = (1..=lmax).find(|&l| r[l] < 0.0)?;
    let top = r[z..=lmax].iter().copied().fold(f64::MIN, f64::max);
    if top <= 0.0 {
        return None;
    }
    let lp = (z.max(lmin)..=lmax)
        .find(|&l| r[l] >= 0.5 * top && r[l] >= r[l - 1] && r[l] >= r[l + 1])?;
    let (a, b, c) = (r[lp - 1], r[lp], r[lp + 1]);
    let den = a - 2.0 * b + c;
    let off = if den < 0.0 {
        (0.5 * (a - c) / den).clamp(-0.5, 0.5)
    } else {
        0.0
    };
    if b < MIN_STRENGTH {
        return None;
    }
    Some(Periodicity {
        period_s: (lp as f64 + off) / rate,
        strength: b.min(1.0),
    })
}

/// The windows (coarse sample ranges `[a, b)`) in which `v` oscillates with
/// period about `period` samples: where its local energy (mean v² over one
/// period) exceeds `0.05 ×` the 90th percentile of that energy, and the
/// stretch repeats — `Σ (v_τ − v_{τ±L})² / Σ (v_τ² + v_{τ±L}²) < 0.6` over
/// one period, for some lag `L` within ±40 % of the period, looking back or
/// ahead. Gaps shorter than half a period are closed; windows shorter than
/// two periods dropped. An approach, a retreat or a rest is neither
/// energetic and repeating at once.
///
/// Computed without a buffer per lag: the prefix sums of each lag are made
/// into two buffers reused from lag to lag (the operations of the plain
/// definition, in its order), and only whether the ratio of the moving
/// means is below 0.6 is kept, decided from the two differences of prefix
/// sums, with the three divisions made only where the ratio lies within
/// [0.5, 0.7] (`below`); the ratio is tested only where it can still
/// decide an energetic sample, and the lags stop when every energetic
/// sample is decided. The windows are those of the plain definition
/// (test `active_windows_equal_the_plain_definition`).
pub fn active_windows(v: &[f64], period: f64) -> Vec<[usize; 2]> {
    let n = v.len();
    let p = period.round().max(2.0) as usize;
    if n < 2 * p {
        return Vec::new();
    }
    let half = p / 2;
    // Moving mean over one period of the series whose prefix sums are
    // `c[0..=len]`, at sample k: (c[b] − c[a]) / max(b − a, 1).
    let span = |k: usize, len: usize| -> (usize, usize) {
        (k.saturating_sub(half), (k + p - half).min(len))
    };
    let mut cn = vec![0.0; n + 1];
    let mut cd = vec![0.0; n + 1];
    let mut sum = 0.0;
    for (c, x) in cn[1..].iter_mut().zip(v) {
        sum += x * x;
        *c = sum;
    }
    let energy: Vec<f64> = (0..n)
        .map(|k| {
            let (a, b) = span(k, n);
            (cn[b] - cn[a]) / (b - a).max(1) as f64
        })
        .collect();
    // The element of rank ⌊0.9 (n − 1)⌋ in the total order, as a full sort
    // gives it (elements equal in that order have the same bits).
    let mut sorted = energy.clone();
    let rank = (0.9 * (n - 1) as f64) as usize;
    let ref_e = *sorted.select_nth_unstable_by(rank, f64::total_cmp).1;
    if ref_e <= 0.0 {
        return Vec::new();
    }
    let lo = ((0.6 * p as f64).floor() as usize).max(1);
    let hi = ((1.4 * p as f64).ceil() as usize).min(n - 1);
    // `open[k]`: sample k is energetic and no lag has yet found it
    // repeating (the plain definition's `min over the lags of the ratio <
    // 0.6`, decided per lag by `below`, the ratio itself only where it is
    // near 0.6). A window's sample is on when it is energetic and not
    // open at the end. Only the pairs (k, k + l) with an open end are
    // tested (a test can only close open samples; whether the others
    // repeat is never read), and the lags stop once none is open.
    let mut open: Vec<bool> = energy.iter().map(|&e| e > 0.05 * ref_e).collect();
    let mut left = open.iter().filter(|&&o| o).count();
    for l in lo..=hi {
        if left == 0 {
            break;
        }
        let len = n - l;
        let (ahead, back) = (&v[..len], &v[l..]);
        // The running sums in registers (not read back from the buffers).
        let (mut sn, mut sd) = (0.0, 0.0);
        for ((&x, &y), (on, od)) in ahead
            .iter()
            .zip(back)
            .zip(cn[1..=len].iter_mut().zip(&mut cd[1..=len]))
        {
            sn += (x - y).powi(2);
            sd += x * x + y * y;
            (*on, *od) = (sn, sd);
        }
        // Ahead from k, back from k + l.
        for k in 0..len {
            let (oa, ob) = (open[k], open[k + l]);
            if oa | ob {
                let (a, b) = span(k, len);
                if below(cn[b] - cn[a], cd[b] - cd[a], b - a) {
                    open[k] = false;
                    open[k + l] = false;
                    left -= usize::from(oa) + usize::from(ob);
                }
            }
        }
    }
    let mut runs: Vec<[usize; 2]> = Vec::new();
    let on = |k: usize| energy[k] > 0.05 * ref_e && !open[k];
    let mut k = 0;
    while k < n {
        if on(k) {
            let a = k;
            while k < n && on(k) {
                k += 1;
            }
            match runs.last_mut() {
                Some(last) if a - last[1] < p.div_ceil(2) => last[1] = k,
                _ => runs.push([a, k]),
            }
        } else {
            k += 1;
        }
    }
    runs.retain(|r| r[1] - r[0] >= 2 * p);
    runs
}

/// Whether the plain definition's ratio of moving means is below 0.6:
/// `e = (dn / w) / (dd / w)` (`e = 1` when `dd / w` is not positive),
/// `w = max(cnt, 1)`, from the differences of prefix sums `dn`, `dd`.
/// The three divisions are made only when `dn / dd` lies within
/// [0.5, 0.7]: each rounds by at most 2⁻⁵³ relative, so outside that
/// range `e` is on the same side of 0.6 as `dn / dd` (with `dd` far above
/// the subnormal range, where `dd / w` is exact to that bound; `0.5 · dd`
/// is exact and `0.7 · dd` off by 2⁻⁵³ relative at most). NaN and
/// infinities go to the divisions.
#[inline(always)]
fn below(dn: f64, dd: f64, cnt: usize) -> bool {
    // Branch-free in the common case (whether the ratio is below 0.5 is
    // not predictable).
    let (yes, no) = (dn < 0.5 * dd, dn > 0.7 * dd);
    if (yes | no) & (dd > 1e-290) & dd.is_finite() & (dn >= 0.0) {
        return yes;
    }
    let w = cnt.max(1) as f64;
    let (mn, md) = (dn / w, dd / w);
    (if md > 0.0 { mn / md } else { 1.0 }) < 0.6
}

#[cfg(test)]
mod tests {
    use super::*;

    /// The plain definition of [`active_windows`] (one set of moving means
    /// per lag, the ratio divided out everywhere): the reference its
    /// buffer-free computation must equal.
    fn plain_active_windows(v: &[f64], period: f64) -> Vec<[usize; 2]> {
        let n = v.len();
        let p = period.round().max(2.0) as usize;
        if n < 2 * p {
            return Vec::new();
        }
        // Centred moving mean over one period of a series.
        let moving = |x: &[f64]| -> Vec<f64> {
            let mut c = vec![0.0; x.len() + 1];
            for (i, v) in x.iter().enumerate() {
                c[i + 1] = c[i] + v;
            }
            (0..x.len())
                .map(|k| {
                    let a = k.saturating_sub(p / 2);
                    let b = (k + p - p / 2).min(x.len());
                    (c[b] - c[a]) / (b - a).max(1) as f64
                })
                .collect()
        };
        let energy = moving(&v.iter().map(|x| x * x).collect::<Vec<_>>());
        let mut sorted = energy.clone();
        sorted.sort_by(f64::total_cmp);
        let ref_e = sorted[(0.9 * (n - 1) as f64) as usize];
        if ref_e <= 0.0 {
            return Vec::new();
        }
        let lo = ((0.6 * p as f64).floor() as usize).max(1);
        let hi = ((1.4 * p as f64).ceil() as usize).min(n - 1);
        let mut best = vec![f64::INFINITY; n];
        for l in lo..=hi {
            let mut num = vec![0.0; n - l];
            let mut den = vec![0.0; n - l];
            for k in 0..n - l {
                num[k] = (v[k] - v[k + l]).powi(2);
                den[k] = v[k] * v[k] + v[k + l] * v[k + l];
            }
            let (mn, md) = (moving(&num), moving(&den));
            for k in 0..n - l {
                let e = if md[k] > 0.0 { mn[k] / md[k] } else { 1.0 };
                // Ahead from k, back from k + l.
                best[k] = best[k].min(e);
                best[k + l] = best[k + l].min(e);
            }
        }
        let on: Vec<bool> = (0..n)
            .map(|k| energy[k] > 0.05 * ref_e && best[k] < 0.6)
            .collect();
        let mut runs: Vec<[usize; 2]> = Vec::new();
        let mut k = 0;
        while k < n {
            if on[k] {
                let a = k;
                while k < n && on[k] {
                    k += 1;
                }
                match runs.last_mut() {
                    Some(last) if a - last[1] < p.div_ceil(2) => last[1] = k,
                    _ => runs.push([a, k]),
                }
            } else {
                k += 1;
            }
        }
        runs.retain(|r| r[1] - r[0] >= 2 * p);
        runs
    }

    /// The same windows as the plain definition on signals with an approach,
    /// bursts of oscillation of varying period separated by rests, and
    /// noise; at several periods (even and odd p, short series).
    #[test]
    fn active_windows_equal_the_plain_definition() {
        let mut state = 0x2545_f491_4f6c_dd1du64;
        let mut noise = move || {
            state ^= state << 13;
            state ^= state >> 7;
            state ^= state << 17;
            (state >> 11) as f64 / (1u64 << 53) as f64 - 0.5
        };
        let mut cases = 0;
        for &(n, per) in &[(3000usize, 40.0), (2500, 33.3), (800, 17.0), (120, 25.0)] {
            let v: Vec<f64> = (0..n)
                .map(|k| {
                    let t = k as f64;
                    let burst = (k / (7 * per as usize)) % 3 != 2 && k > n / 10;
                    let amp = if burst { 1.0 } else { 0.02 };
                    amp * (std::f64::consts::TAU * t / (per * (1.0 + 0.1 * (t / 500.0).sin())))
                        .sin()
                        + 0.05 * noise()
                })
                .collect();
            for &pp in &[per, per * 0.8, per * 1.3, 2.0, n as f64 / 2.0 + 1.0] {
                let ours = active_windows(&v, pp);
                let plain = plain_active_windows(&v, pp);
                assert_eq!(ours, plain, "n = {n}, period {pp}");
                cases += usize::from(!plain.is_empty());
            }
        }
        // Not every case trivially empty.
        assert!(cases >= 6, "{cases}");
        // A burst that repeats exactly at the period (ratio 0 at its lag):
        // one window over the burst.
        let v: Vec<f64> = (0..1000)
            .map(|k| {
                if (200..800).contains(&k) {
                    (std::f64::consts::TAU * k as f64 / 25.0).sin()
                } else {
                    0.0
                }
            })
            .collect();
        let w = active_windows(&v, 25.0);
        assert_eq!(w, plain_active_windows(&v, 25.0));
        assert_eq!(w.len(), 1, "{w:?}");
        assert!(
            w[0][0].abs_diff(200) <= 13 && w[0][1].abs_diff(800) <= 13,
            "{w:?}"
        );
        // All zero: no windows (reference energy 0).
        assert!(active_windows(&[0.0; 400], 20.0).is_empty());
    }

    /// [`below`] decides as the three divisions do, on ratios spread over
    /// [0, 2], at the edges of its fast range, at 0.6 itself, and on zero,
    /// tiny, infinite and NaN sums.
    #[test]
    fn below_is_the_ratio_test() {
        let exact = |dn: f64, dd: f64, cnt: usize| {
            let w = cnt.max(1) as f64;
            let (mn, md) = (dn / w, dd / w);
            (if md > 0.0 { mn / md } else { 1.0 }) < 0.6
        };
        let mut state = 0x9e37_79b9_7f4a_7c15u64;
        let mut uni = move || {
            state ^= state << 13;
            state ^= state >> 7;
            state ^= state << 17;
            (state >> 11) as f64 / (1u64 << 53) as f64
        };
        let mut cases = Vec::new();
        for _ in 0..20_000 {
            let dd = 10f64.powf(uni() * 40.0 - 20.0);
            cases.push((2.0 * uni() * dd, dd));
        }
        for dd in [1.0, 3.7e-5, 1e300, 1e-290, 1e-300, 5e-324, 0.0] {
            for r in [
                0.0,
                0.5,
                0.6,
                0.7,
                0.6 * (1.0 + 1e-16),
                0.6 * (1.0 - 1e-16),
                1e-320,
            ] {
                cases.push((r * dd, dd));
                cases.push((f64::from_bits((r * dd).to_bits() + 1), dd));
            }
        }
        for (dn, dd) in [
            (f64::INFINITY, f64::INFINITY),
            (1.0, f64::INFINITY),
            (f64::NAN, 1.0),
            (1.0, f64::NAN),
            (0.0, 0.0),
        ] {
            cases.push((dn, dd));
        }
        let mut yes = 0;
        for &(dn, dd) in &cases {
            for cnt in [0, 1, 46, 47] {
                assert_eq!(
                    below(dn, dd, cnt),
                    exact(dn, dd, cnt),
                    "{dn:e} / {dd:e}, {cnt}"
                );
                yes += usize::from(exact(dn, dd, cnt));
            }
        }
        assert!(yes > 10_000 && yes < 4 * cases.len() - 10_000, "{yes}");
    }

    /// [`period`]'s batched lag sums give the result of the sequential sum
    /// (`period_with` with `Σ_k a_k b_k` in k order) bit for bit, on a noisy
    /// periodic velocity and on noise, for lengths that are not multiples
    /// of 8 and lag counts with a partial last batch.
    #[test]
    fn batched_lag_sums_give_the_sequential_period_bit_for_bit() {
        let mut state = 12345u64;
        let mut noise = || {
            state ^= state << 13;
            state ^= state >> 7;
            state ^= state << 17;
            (state >> 11) as f64 / (1u64 << 53) as f64 - 0.5
        };
        let seq = |a: &[f64], b: &[f64]| a.iter().zip(b).map(|(x, y)| x * y).sum::<f64>();
        let mut found = 0;
        for (n, amp) in [(7999usize, 1.0), (4001, 1.0), (3000, 0.0), (50, 1.0)] {
            let v: Vec<f64> = (0..n)
                .map(|k| amp * (std::f64::consts::TAU * k as f64 / 31.7).sin() + 0.3 * noise())
                .collect();
            for rate in [10.4, 25.0] {
                let a = period(&v, rate, 0.2, 12.0);
                let b = period_with(&v, rate, 0.2, 12.0, seq);
                found += usize::from(a.is_some());
                assert_eq!(
                    a.map(|p| (p.period_s.to_bits(), p.strength.to_bits())),
                    b.map(|p| (p.period_s.to_bits(), p.strength.to_bits())),
                    "n {n} rate {rate}"
                );
            }
        }
        // The periodic cases find their period, so the comparison is not
        // only of `None`s.
        assert!(found >= 4, "{found}");
    }

    fn sine(n: usize, rate: f64, period: f64, on: impl Fn(f64) -> bool) -> Vec<f64> {
        (0..n)
            .map(|k| {
                let t = k as f64 / rate;
                if on(t) {
                    (std::f64::consts::TAU * t / period).sin()
                } else {
                    0.0
                }
            })
            .collect()
    }

    #[test]
    fn period_of_a_sine_is_found_and_noise_has_none() {
        let v = sine(1000, 25.0, 1.3, |_| true);
        let p = period(&v, 25.0, 0.2, 12.0).unwrap();
        assert!((p.period_s - 1.3).abs() < 0.01, "{p:?}");
        assert!(p.strength > 0.9, "{p:?}");
        // xorshift white noise: no period.
        let mut s = 88172645463325252u64;
        let noise: Vec<f64> = (0..2000)
            .map(|_| {
                s ^= s << 13;
                s ^= s >> 7;
                s ^= s << 17;
                (s >> 11) as f64 / (1u64 << 53) as f64 - 0.5
            })
            .collect();
        assert_eq!(period(&noise, 25.0, 0.2, 12.0), None);
        assert_eq!(period(&[0.0; 500], 25.0, 0.2, 12.0), None);
    }

    #[test]
    fn active_windows_exclude_rest_and_a_single_bump() {
        // 0–10 s rest, a single bump at 4–5 s, oscillation 10–30 s, rest.
        let rate = 25.0;
        let mut v = sine(1000, rate, 1.0, |t| (10.0..30.0).contains(&t));
        for (k, x) in v.iter_mut().enumerate() {
            let t = k as f64 / rate;
            if (4.0..5.0).contains(&t) {
                *x = (std::f64::consts::PI * (t - 4.0)).sin();
            }
        }
        let w = active_windows(&v, rate);
        assert_eq!(w.len(), 1, "{w:?}");
        let (a, b) = (w[0][0] as f64 / rate, w[0][1] as f64 / rate);
        assert!((a - 10.0).abs() < 0.6 && (b - 30.0).abs() < 0.6, "{a} {b}");
    }

    #[test]
    fn check_segments_finds_each_violation() {
        let s = |a: f64, b: f64| Segment::linear(a, b);
        assert!(check_segments(&[s(0.0, 1.0), s(1.0, 2.0)], 0.0, 2.0).is_ok());
        assert!(check_segments(&[s(0.0, 1.0), s(0.9, 2.0)], 0.0, 2.0)
            .unwrap_err()
            .contains("before segment 0 ends"));
        assert!(check_segments(&[s(0.0, 3.0)], 0.0, 2.0)
            .unwrap_err()
            .contains("outside"));
        assert!(check_segments(&[s(1.0, 1.0)], 0.0, 2.0)
            .unwrap_err()
            .contains("empty"));
        assert!(back_to_back(&[s(0.0, 1.0), s(1.0, 2.0)]));
        assert!(!back_to_back(&[s(0.0, 1.0), s(1.5, 2.5)]));
    }
}
