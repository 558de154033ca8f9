//! Segments and phase normalisation (method.md §2).

use std::collections::BTreeMap;

use serde::{Deserialize, Serialize};

use crate::error::{Error, Result};
use crate::signal::{emg_activations, emg_activations_in_place, median_rate, EmgParams};
use crate::trial::{Emg, EmgKind, Trial};

/// One repetition of the action in a trial's clock.
#[derive(Debug, Clone, PartialEq, Serialize, Deserialize)]
pub struct Segment {
    /// Start time, s.
    pub start: f64,
    /// End time, s (> start).
    pub end: f64,
    /// Optional time warp onto the template's axis: `warp[k]` is the trial
    /// time that corresponds to normalised template time `k / (len - 1)`.
    /// Non-decreasing, from `start` to `end`. `None`: linear in time.
    #[serde(default, skip_serializing_if = "Option::is_none")]
    pub warp: Option<Vec<f64>>,
}

impl Segment {
    /// A segment mapped linearly in time.
    pub fn linear(start: f64, end: f64) -> Self {
        Segment {
            start,
            end,
            warp: None,
        }
    }

    /// Trial time of normalised phase `phi` in [0, 1].
    pub fn time_at(&self, phi: f64) -> f64 {
        match &self.warp {
            Some(w) if w.len() >= 2 => {
                let u = phi.clamp(0.0, 1.0) * (w.len() - 1) as f64;
                let k = (u.floor() as usize).min(w.len() - 2);
                let f = u - k as f64;
                w[k] + f * (w[k + 1] - w[k])
            }
            _ => self.start + phi * (self.end - self.start),
        }
    }

    /// Duration, s.
    pub fn duration(&self) -> f64 {
        self.end - self.start
    }
}

/// How motion enters the analysis (recipe `[phase] position`).
#[derive(Debug, Clone, Copy, PartialEq, Eq, Default, Serialize, Deserialize)]
#[serde(rename_all = "lowercase")]
pub enum PositionMode {
    /// Positions as recorded in the task frame (default).
    #[default]
    Absolute,
    /// Each segment's motion relative to its own mean, for demonstrations
    /// performed at different places.
    Relative,
}

/// Phase normalisation parameters (recipe table `[phase]`).
#[derive(Debug, Clone, Copy, PartialEq, Serialize, Deserialize)]
#[serde(deny_unknown_fields, default)]
pub struct PhaseParams {
    /// Number of phase points N (100), both ends included.
    pub points: usize,
    /// Absolute or per-segment relative motion.
    pub position: PositionMode,
}

impl Default for PhaseParams {
    fn default() -> Self {
        PhaseParams {
            points: 100,
            position: PositionMode::Absolute,
        }
    }
}

/// One variable on the phase grid, pooled over all segments of all trials.
#[derive(Debug, Clone, PartialEq, Serialize, Deserialize)]
pub struct PhaseVariable {
    /// `μ_v(φ_j)`: mean over segments.
    pub mu: Vec<f64>,
    /// `σ_v(φ_j)`: population standard deviation over segments.
    pub sigma: Vec<f64>,
    /// Per trial, the mean over that trial's segments (`μ_v^i`).
    pub trial_mu: Vec<Vec<f64>>,
    /// Every segment's samples, `samples[s][j]`, segments in trial order.
    pub samples: Vec<Vec<f64>>,
}

/// Every variable of every segment on the phase grid
/// `φ_j = j/(N−1), j = 0..N−1` (method.md §2).
#[derive(Debug, Clone, PartialEq, Serialize, Deserialize)]
pub struct PhaseSet {
    /// The grid φ_j.
    pub phase: Vec<f64>,
    /// Trial names, in recipe order.
    pub trials: Vec<String>,
    /// Per trial, its segments.
    pub segments: Vec<Vec<Segment>>,
    /// Mean segment duration over all segments, s (turns phase into time).
    pub mean_duration: f64,
    /// Motion (`x` … `rz`), force (`fx` … `tz`) and EMG activation
    /// (`emg.<muscle>`) variables present in every trial.
    pub variables: BTreeMap<String, PhaseVariable>,
    /// Per trial, `A^i`: mean activation over its segments, all muscles and
    /// all φ; `None` where the trial has no EMG.
    pub trial_activation: Vec<Option<f64>>,
}

impl PhaseSet {
    /// The variable called `name`.
    pub fn var(&self, name: &str) -> Option<&PhaseVariable> {
        self.variables.get(name)
    }

    /// Number of phase points N.
    pub fn points(&self) -> usize {
        self.phase.len()
    }

    /// Total number of segments.
    pub fn segment_count(&self) -> usize {
        self.segments.iter().map(Vec::len).sum()
    }

    /// Builds the phase set from trials and their segments.
    ///
    /// Every stream of every segment is linearly interpolated onto the grid;
    /// μ and σ pool all segments of all trials (σ divides by the count:
    /// method.md §2, choice). At least two segments are required. Raw EMG is
    /// turned into activation first (method.md §4); envelope EMG is divided
    /// by its MVC.
    pub fn build(
        trials: &[Trial],
        segments: &[Vec<Segment>],
        params: &PhaseParams,
        emg: &EmgParams,
    ) -> Result<PhaseSet> {
        let plan = Plan::new(trials, segments, params)?;
        // The EMG filters (the longest stage) run on their own threads
        // while this one puts motion and force on the grid; then the EMG
        // variables are put on the grid on every core. Each variable is
        // computed exactly as alone, so the result does not depend on the
        // scheduling.
        let (mf_built, emg_cols) = std::thread::scope(|scope| {
            let h = scope.spawn(|| activations(trials, emg));
            let mf_built = plan.motion_force(trials);
            (mf_built, h.join().expect("EMG filtering does not panic"))
        });
        let cols: Vec<Option<&[Vec<f64>]>> = emg_cols.iter().map(Option::as_deref).collect();
        Ok(plan.finish(trials, segments, mf_built, &cols))
    }

    /// [`PhaseSet::build`] with each trial's EMG turned into its activation
    /// in place: the same phase set bit for bit, without a second copy of
    /// the EMG (for a long recording the largest buffers of the analysis).
    ///
    /// Afterwards each trial's [`Emg`] holds the activation it entered the
    /// phase set with, as an envelope with MVC 1 ([`EmgKind::Envelope`],
    /// every `mvc` 1.0): the raw samples are gone, and building a phase set
    /// again from these trials gives the same activations (a division by 1
    /// is exact). Use [`PhaseSet::build`] where the raw EMG is still
    /// needed. On an error nothing has been changed.
    pub fn build_in_place(
        trials: &mut [Trial],
        segments: &[Vec<Segment>],
        params: &PhaseParams,
        emg: &EmgParams,
    ) -> Result<PhaseSet> {
        let plan = Plan::new(trials, segments, params)?;
        let mut emgs: Vec<Option<Emg>> = trials.iter_mut().map(|t| t.emg.take()).collect();
        let mf_built = std::thread::scope(|scope| {
            let h = scope.spawn(|| activations_in_place(&mut emgs, emg));
            let mf_built = plan.motion_force(trials);
            h.join().expect("EMG filtering does not panic");
            mf_built
        });
        for (t, e) in trials.iter_mut().zip(emgs) {
            t.emg = e;
        }
        let cols: Vec<Option<&[Vec<f64>]>> = trials
            .iter()
            .map(|t| t.emg.as_ref().map(|e| e.stream.columns.as_slice()))
            .collect();
        Ok(plan.finish(trials, segments, mf_built, &cols))
    }
}

/// What [`PhaseSet::build`] and [`PhaseSet::build_in_place`] share: the
/// checked inputs, the variables to build and the grid's times of every
/// segment.
struct Plan {
    /// Number of phase points N.
    n: usize,
    /// Number of segments of all trials.
    total: usize,
    /// The grid φ_j.
    phase: Vec<f64>,
    /// Motion, force and EMG variables present in every trial.
    names: Vec<(String, Source)>,
    /// `seg_times[trial][segment][j]`: the trial time of φ_j.
    seg_times: Vec<Vec<Vec<f64>>>,
    /// Absolute or relative motion.
    position: PositionMode,
}

impl Plan {
    /// Checks the inputs and lists the variables (motion and force columns
    /// and EMG channels present in every trial).
    fn new(trials: &[Trial], segments: &[Vec<Segment>], params: &PhaseParams) -> Result<Plan> {
        let n = params.points;
        if n < 3 {
            return Err(Error::stage(
                "phase",
                format!("[phase] points = {n}: at least 3 phase points are needed"),
            ));
        }
        if segments.len() != trials.len() {
            return Err(Error::stage(
                "segmenter",
                format!(
                    "returned segments for {} trials, expected {}",
                    segments.len(),
                    trials.len()
                ),
            ));
        }
        let total: usize = segments.iter().map(Vec::len).sum();
        if total < 2 {
            return Err(Error::stage(
                "segmenter",
                format!("found {total} segment(s) in all trials; at least 2 are needed to compute mean and standard deviation"),
            ));
        }
        let phase: Vec<f64> = (0..n).map(|j| j as f64 / (n - 1) as f64).collect();

        // Variables present in every trial.
        let mut names: Vec<(String, Source)> = Vec::new();
        let first = &trials[0];
        for name in &first.motion.names {
            if name != "t" && trials.iter().all(|t| t.motion.column(name).is_some()) {
                names.push((name.clone(), Source::Motion));
            }
        }
        for name in &first.force.names {
            if name != "t" && trials.iter().all(|t| t.force.column(name).is_some()) {
                names.push((name.clone(), Source::Force));
            }
        }
        // EMG channels present in every trial (their activations are
        // computed once per channel).
        if let Some(e) = first.emg.as_ref() {
            for name in &e.stream.names {
                if trials.iter().all(|t| {
                    t.emg
                        .as_ref()
                        .is_some_and(|e| e.stream.column(name).is_some())
                }) {
                    names.push((format!("emg.{name}"), Source::Emg));
                }
            }
        }

        for (trial, segs) in trials.iter().zip(segments) {
            let (t0, t1) = trial.common_span();
            for (si, s) in segs.iter().enumerate() {
                if !(s.start.is_finite() && s.end.is_finite()) || s.end <= s.start {
                    return Err(Error::stage(
                        "segmenter",
                        format!(
                            "trial `{}` segment {}: [{}, {}] must have end > start",
                            trial.name,
                            si + 1,
                            s.start,
                            s.end
                        ),
                    ));
                }
                if s.start < t0 - 1e-9 || s.end > t1 + 1e-9 {
                    return Err(Error::stage(
                        "segmenter",
                        format!(
                            "trial `{}` segment {}: [{}, {}] lies outside the recording [{t0}, {t1}]",
                            trial.name,
                            si + 1,
                            s.start,
                            s.end
                        ),
                    ));
                }
            }
        }

        // The grid's times of every segment, shared by all variables.
        let seg_times: Vec<Vec<Vec<f64>>> = segments
            .iter()
            .map(|segs| {
                segs.iter()
                    .map(|s| phase.iter().map(|&p| s.time_at(p)).collect())
                    .collect()
            })
            .collect();
        Ok(Plan {
            n,
            total,
            phase,
            names,
            seg_times,
            position: params.position,
        })
    }

    /// One variable on the grid; `emg_cols[trial]` are that trial's EMG
    /// activations, one per channel of its stream (read for EMG variables
    /// only).
    fn var(
        &self,
        trials: &[Trial],
        name: &str,
        source: Source,
        emg_cols: &[Option<&[Vec<f64>]>],
    ) -> PhaseVariable {
        let n = self.n;
        let mut samples: Vec<Vec<f64>> = Vec::with_capacity(self.total);
        let mut trial_mu = Vec::with_capacity(trials.len());
        for (ti, trial) in trials.iter().enumerate() {
            let col_name = name.strip_prefix("emg.").unwrap_or(name);
            let (t, col): (&[f64], &[f64]) = match source {
                Source::Motion => (
                    &trial.motion.t,
                    trial.motion.column(col_name).expect("checked above"),
                ),
                Source::Force => (
                    &trial.force.t,
                    trial.force.column(col_name).expect("checked above"),
                ),
                Source::Emg => {
                    let e = trial.emg.as_ref().expect("checked above");
                    let c = e
                        .stream
                        .names
                        .iter()
                        .position(|n| n == col_name)
                        .expect("checked above");
                    (
                        &e.stream.t,
                        &emg_cols[ti].expect("activations of a trial with EMG")[c],
                    )
                }
            };
            let mut mu_i = vec![0.0; n];
            for times in &self.seg_times[ti] {
                let mut v = vec![0.0; n];
                interpolate_into(t, col, times, &mut v);
                if source == Source::Motion && self.position == PositionMode::Relative {
                    let m = v.iter().sum::<f64>() / n as f64;
                    v.iter_mut().for_each(|x| *x -= m);
                }
                for (a, b) in mu_i.iter_mut().zip(&v) {
                    *a += b;
                }
                samples.push(v);
            }
            if !self.seg_times[ti].is_empty() {
                let k = self.seg_times[ti].len() as f64;
                mu_i.iter_mut().for_each(|x| *x /= k);
            }
            trial_mu.push(mu_i);
        }
        let (mu, sigma) = mean_std(&samples, n);
        PhaseVariable {
            mu,
            sigma,
            trial_mu,
            samples,
        }
    }

    /// The motion and force variables, in the order of `names`.
    fn motion_force(&self, trials: &[Trial]) -> Vec<PhaseVariable> {
        self.names
            .iter()
            .filter(|(_, s)| *s != Source::Emg)
            .map(|(nm, s)| self.var(trials, nm, *s, &[]))
            .collect()
    }

    /// The phase set from the motion and force variables and the trials'
    /// EMG activations: the EMG variables on the grid on every core, then
    /// `A^i` and the mean duration.
    fn finish(
        self,
        trials: &[Trial],
        segments: &[Vec<Segment>],
        mf_built: Vec<PhaseVariable>,
        emg_cols: &[Option<&[Vec<f64>]>],
    ) -> PhaseSet {
        let n = self.n;
        let (mf, emg_vars): (Vec<_>, Vec<_>) =
            self.names.iter().partition(|(_, s)| *s != Source::Emg);
        let emg_built = parallel_map(&emg_vars, |(nm, s)| self.var(trials, nm, *s, emg_cols));
        let variables: BTreeMap<String, PhaseVariable> = mf
            .iter()
            .chain(&emg_vars)
            .map(|(nm, _)| nm.clone())
            .zip(mf_built.into_iter().chain(emg_built))
            .collect();

        let trial_activation = (0..trials.len())
            .map(|ti| {
                let emg_vars: Vec<&PhaseVariable> = variables
                    .iter()
                    .filter(|(k, _)| k.starts_with("emg."))
                    .map(|(_, v)| v)
                    .collect();
                if emg_vars.is_empty() || segments[ti].is_empty() {
                    return None;
                }
                let sum: f64 = emg_vars
                    .iter()
                    .map(|v| v.trial_mu[ti].iter().sum::<f64>())
                    .sum();
                Some(sum / (emg_vars.len() * n) as f64)
            })
            .collect();

        let mean_duration = segments
            .iter()
            .flatten()
            .map(Segment::duration)
            .sum::<f64>()
            / self.total as f64;

        PhaseSet {
            phase: self.phase,
            trials: trials.iter().map(|t| t.name.clone()).collect(),
            segments: segments.to_vec(),
            mean_duration,
            variables,
            trial_activation,
        }
    }
}

/// `f` of every item, in order, the items shared out over the available
/// cores (item `i` on thread `i mod threads`, so that neighbours, which
/// tend to cost the same, are spread).
fn parallel_map<T: Sync, R: Send>(items: &[T], f: impl Fn(&T) -> R + Sync) -> Vec<R> {
    let threads = std::thread::available_parallelism()
        .map_or(1, |n| n.get())
        .min(items.len());
    if threads <= 1 {
        return items.iter().map(f).collect();
    }
    let f = &f;
    let parts: Vec<Vec<R>> = std::thread::scope(|scope| {
        let handles: Vec<_> = (0..threads)
            .map(|k| scope.spawn(move || items.iter().skip(k).step_by(threads).map(f).collect()))
            .collect();
        handles
            .into_iter()
            .map(|h| h.join().expect("phase worker does not panic"))
            .collect()
    });
    let mut iters: Vec<_> = parts.into_iter().map(Vec::into_iter).collect();
    (0..items.len())
        .map(|i| iters[i % threads].next().expect("one result per item"))
        .collect()
}

/// EMG activation of every trial (method.md §4): per trial with EMG, one
/// column per channel of its stream (on the stream's clock). The channels
/// of all trials are filtered in parallel on the available cores, eight at
/// a time per job where there are enough jobs for every core, else four.
fn activations(trials: &[Trial], emg: &EmgParams) -> Vec<Option<Vec<Vec<f64>>>> {
    let threads = std::thread::available_parallelism().map_or(1, |n| n.get());
    let channels = |t: &Trial| t.emg.as_ref().map_or(0, |e| e.stream.columns.len());
    let jobs_of = |g: usize| -> usize { trials.iter().map(|t| channels(t).div_ceil(g)).sum() };
    let group = if jobs_of(8) >= threads { 8 } else { 4 };
    // One job per trial and group of channels (filtered interleaved, see
    // `signal::emg_activations`).
    let jobs: Vec<(usize, std::ops::Range<usize>)> = trials
        .iter()
        .enumerate()
        .flat_map(|(ti, t)| {
            let n = channels(t);
            (0..n.div_ceil(group)).map(move |g| (ti, g * group..(g * group + group).min(n)))
        })
        .collect();
    let rates: Vec<f64> = trials
        .iter()
        .map(|t| t.emg.as_ref().map_or(0.0, |e| median_rate(&e.stream.t)))
        .collect();
    let one = |(ti, cols): &(usize, std::ops::Range<usize>)| -> Vec<Vec<f64>> {
        let e = trials[*ti].emg.as_ref().expect("job of a trial with EMG");
        let mvc = &e.mvc[cols.clone()];
        match e.kind {
            EmgKind::Raw => {
                let raw: Vec<&[f64]> = e.stream.columns[cols.clone()]
                    .iter()
                    .map(Vec::as_slice)
                    .collect();
                emg_activations(&raw, rates[*ti], mvc, emg)
            }
            EmgKind::Envelope => e.stream.columns[cols.clone()]
                .iter()
                .zip(mvc)
                .map(|(col, m)| col.iter().map(|v| v / m).collect())
                .collect(),
        }
    };
    let mut results = parallel_map(&jobs, one).into_iter().flatten();
    trials
        .iter()
        .map(|t| {
            t.emg.as_ref().map(|e| {
                (0..e.stream.columns.len())
                    .map(|_| results.next().expect("one result per channel"))
                    .collect()
            })
        })
        .collect()
}

/// One job of [`activations_in_place`]: a group of a trial's EMG
/// channels, with their rate (Hz), kind and MVCs.
struct EmgJob<'a> {
    fs: f64,
    kind: EmgKind,
    mvc: &'a [f64],
    cols: &'a mut [Vec<f64>],
}

/// [`activations`] in place: each trial's EMG columns are replaced by
/// their activations (the same bits), and the EMG becomes an envelope with
/// MVC 1. The same jobs as [`activations`] (a trial's channels eight or
/// four at a time), shared out over the available cores.
fn activations_in_place(emgs: &mut [Option<Emg>], emg: &EmgParams) {
    let threads = std::thread::available_parallelism().map_or(1, |n| n.get());
    let channels = |e: &Option<Emg>| e.as_ref().map_or(0, |e| e.stream.columns.len());
    let jobs_of = |g: usize| -> usize { emgs.iter().map(|e| channels(e).div_ceil(g)).sum() };
    let group = if jobs_of(8) >= threads { 8 } else { 4 };
    // One job per trial and group of channels.
    let mut jobs: Vec<EmgJob<'_>> = Vec::new();
    for e in emgs.iter_mut().flatten() {
        let fs = median_rate(&e.stream.t);
        for (cols, mvc) in e.stream.columns.chunks_mut(group).zip(e.mvc.chunks(group)) {
            jobs.push(EmgJob {
                fs,
                kind: e.kind,
                mvc,
                cols,
            });
        }
    }
    let one = |j: &mut EmgJob<'_>| match j.kind {
        EmgKind::Raw => emg_activations_in_place(j.cols, j.fs, j.mvc, emg),
        EmgKind::Envelope => {
            for (col, m) in j.cols.iter_mut().zip(j.mvc) {
                col.iter_mut().for_each(|v| *v /= m);
            }
        }
    };
    let threads = threads.min(jobs.len());
    if threads <= 1 {
        jobs.iter_mut().for_each(one);
    } else {
        let mut shares: Vec<Vec<&mut EmgJob<'_>>> = (0..threads).map(|_| Vec::new()).collect();
        for (i, j) in jobs.iter_mut().enumerate() {
            shares[i % threads].push(j);
        }
        let one = &one;
        std::thread::scope(|scope| {
            for share in shares {
                scope.spawn(move || share.into_iter().for_each(one));
            }
        });
    }
    drop(jobs);
    for e in emgs.iter_mut().flatten() {
        e.kind = EmgKind::Envelope;
        e.mvc.iter_mut().for_each(|m| *m = 1.0);
    }
}

#[derive(Debug, Clone, Copy, PartialEq, Eq)]
enum Source {
    Motion,
    Force,
    Emg,
}

/// Pointwise mean and population standard deviation of equally long rows.
pub fn mean_std(rows: &[Vec<f64>], n: usize) -> (Vec<f64>, Vec<f64>) {
    let k = rows.len().max(1) as f64;
    let mut mu = vec![0.0; n];
    for r in rows {
        for (m, v) in mu.iter_mut().zip(r) {
            *m += v;
        }
    }
    mu.iter_mut().for_each(|m| *m /= k);
    let mut var = vec![0.0; n];
    for r in rows {
        for ((s, v), m) in var.iter_mut().zip(r).zip(&mu) {
            *s += (v - m) * (v - m);
        }
    }
    let sigma = var.into_iter().map(|s| (s / k).sqrt()).collect();
    (mu, sigma)
}

/// The last sample at or before `q` in the increasing clock `t` (0 when
/// `q` is before `t[0]`): `t.partition_point(|&x| x <= q).saturating_sub(1)`,
/// found from the index the clock's mean rate predicts and a doubling
/// search around it, so that a long recording costs a few cache lines
/// instead of a binary search over all of it.
fn cursor(t: &[f64], q: f64) -> usize {
    let n = t.len();
    if n == 0 || q.is_nan() || q < t[0] {
        return 0;
    }
    if q >= t[n - 1] {
        return n - 1;
    }
    // Here n ≥ 2 and t[0] ≤ q < t[n−1].
    let guess = ((q - t[0]) / (t[n - 1] - t[0]) * (n - 1) as f64) as usize;
    search_near(t, q, guess.min(n - 2))
}

/// The last `k` with `t[k] ≤ q`, for `t[0] ≤ q < t[n−1]`, by a doubling
/// search up or down from the guess `g ≤ n − 2` and a binary search in the
/// last step: a few comparisons when the guess is close.
fn search_near(t: &[f64], q: f64, g: usize) -> usize {
    let n = t.len();
    let (lo, hi) = if t[g] <= q {
        let (mut lo, mut step) = (g, 1);
        while lo + step < n && t[lo + step] <= q {
            lo += step;
            step *= 2;
        }
        (lo, (lo + step).min(n))
    } else {
        let (mut hi, mut step) = (g, 1);
        while hi >= step && t[hi - step] > q {
            hi -= step;
            step *= 2;
        }
        (hi.saturating_sub(step), hi)
    };
    // t[lo] ≤ q, and t[hi] > q where hi < n.
    lo + t[lo + 1..hi].partition_point(|&x| x <= q)
}

/// Linear interpolation of `(t, y)` at increasing query times `tq`, written
/// into `out`. Queries outside `[t0, tn]` take the end value.
pub fn interpolate_into(t: &[f64], y: &[f64], tq: &[f64], out: &mut [f64]) {
    interpolate_at(t, y, tq.iter().copied(), out);
}

/// [`interpolate_into`] at queries given by an iterator (increasing), so
/// that a regular clock `a + k·dt` need not be stored: the same values bit
/// for bit. With `j` the last sample at or before a query `q`,
/// `y_j + f (y_{j+1} − y_j)`, `f = (q − t_j)/(t_{j+1} − t_j)`; the end
/// values outside `[t₀, t_last]`.
pub fn interpolate_at(t: &[f64], y: &[f64], tq: impl IntoIterator<Item = f64>, out: &mut [f64]) {
    let n = t.len();
    if n == 0 {
        out.iter_mut().for_each(|o| *o = 0.0);
        return;
    }
    let mut tq = tq.into_iter().peekable();
    // Start the cursor near the first query, then walk forward.
    let mut k = tq.peek().map_or(0, |&q| cursor(t, q));
    // Samples per second on average (for the guesses; any value is exact).
    let per_second = if n > 1 {
        (n - 1) as f64 / (t[n - 1] - t[0])
    } else {
        0.0
    };
    for (q, o) in tq.zip(out.iter_mut()) {
        if q <= t[0] {
            *o = y[0];
            continue;
        }
        if q >= t[n - 1] {
            *o = y[n - 1];
            continue;
        }
        if t[k] > q {
            k = cursor(t, q);
        }
        // The last k with t[k] ≤ q (the same k as stepping one sample at
        // a time): a few steps first (queries about as dense as the
        // samples, e.g. a regular clock), else from where the clock's mean
        // rate puts q, searched around that guess.
        let mut steps = 0;
        while steps < 4 && k + 1 < n && t[k + 1] <= q {
            k += 1;
            steps += 1;
        }
        if k + 1 < n && t[k + 1] <= q {
            let ahead = ((q - t[k + 1]) * per_second) as usize;
            k = search_near(t, q, (k + 1).saturating_add(ahead).min(n - 2));
        }
        let (t0, t1) = (t[k], t[k + 1]);
        let f = (q - t0) / (t1 - t0);
        *o = y[k] + f * (y[k + 1] - y[k]);
    }
}

#[cfg(test)]
mod tests {
    use super::*;
    use crate::trial::{Emg, Stream};

    fn trial(name: &str, amp: f64, fz: f64) -> Trial {
        // x = amp sin(2 pi t) on 100 Hz, fz constant, 1 s periods.
        let mut motion = Stream::with_names(&["x", "y", "z"]);
        for k in 0..=400 {
            let t = k as f64 * 0.01;
            motion.push(t, &[amp * (2.0 * std::f64::consts::PI * t).sin(), 0.0, t]);
        }
        let mut force = Stream::with_names(&["fx", "fy", "fz"]);
        for k in 0..=1200 {
            let t = k as f64 / 300.0;
            force.push(t, &[0.0, 1.0, fz]);
        }
        Trial {
            name: name.into(),
            title: None,
            source: "mem".into(),
            motion,
            force,
            emg: None,
            bounds: None,
        }
    }

    #[test]
    fn phase_set_pools_segments_and_keeps_trial_means() {
        let trials = vec![trial("a", 1.0, -10.0), trial("b", 2.0, -20.0)];
        let segs = vec![
            vec![Segment::linear(0.0, 1.0), Segment::linear(1.0, 2.0)],
            vec![Segment::linear(2.0, 3.0)],
        ];
        let p = PhaseSet::build(
            &trials,
            &segs,
            &PhaseParams::default(),
            &EmgParams::default(),
        )
        .unwrap();
        assert_eq!(p.points(), 100);
        assert_eq!(p.segment_count(), 3);
        assert!((p.mean_duration - 1.0).abs() < 1e-12);
        let x = p.var("x").unwrap();
        // Phase 0.25 is between grid points; check j = 0 and the pooled
        // mean of amplitudes (1 + 1 + 2) / 3 at the peak-nearest point.
        let j = 25; // phi = 25/99
        let s = (2.0 * std::f64::consts::PI * 25.0 / 99.0).sin();
        assert!((x.trial_mu[0][j] - s).abs() < 2e-3, "{}", x.trial_mu[0][j]);
        assert!((x.trial_mu[1][j] - 2.0 * s).abs() < 4e-3);
        assert!((x.mu[j] - 4.0 / 3.0 * s).abs() < 3e-3);
        // Population sigma of {s, s, 2s}: sqrt(2/9) s.
        assert!((x.sigma[j] - (2.0f64 / 9.0).sqrt() * s).abs() < 3e-3);
        let fz = p.var("fz").unwrap();
        assert!((fz.trial_mu[0][10] + 10.0).abs() < 1e-12);
        assert!((fz.mu[10] + 40.0 / 3.0).abs() < 1e-12);
        assert_eq!(p.trial_activation, vec![None, None]);
        // z = t: linear interpolation is exact.
        let z = p.var("z").unwrap();
        assert!((z.samples[2][99] - 3.0).abs() < 1e-12);
    }

    /// `trial` with EMG at 1 kHz: eight channels of an 80 Hz carrier
    /// whose amplitude follows the motion, plus an offset per channel.
    fn trial_with_emg(name: &str, amp: f64, kind: EmgKind) -> Trial {
        let mut t = trial(name, amp, -10.0 * amp);
        let names: Vec<String> = (0..8).map(|c| format!("m{c}")).collect();
        let refs: Vec<&str> = names.iter().map(String::as_str).collect();
        let mut stream = Stream::with_names(&refs);
        for k in 0..=4000 {
            let s = k as f64 * 1e-3;
            let carrier = (2.0 * std::f64::consts::PI * 80.0 * s).sin();
            let v: Vec<f64> = (0..8)
                .map(|c| {
                    0.1 * c as f64
                        + amp * (0.5 + 0.4 * (2.0 * std::f64::consts::PI * s).sin()) * carrier
                })
                .collect();
            stream.push(s, &v);
        }
        t.emg = Some(Emg {
            stream,
            kind,
            mvc: (0..8).map(|c| 0.5 + 0.25 * c as f64).collect(),
        });
        t
    }

    #[test]
    fn building_in_place_equals_building_from_the_raw_emg() {
        let segs = vec![
            vec![Segment::linear(0.0, 1.0), Segment::linear(1.0, 2.0)],
            vec![Segment::linear(0.5, 1.5), Segment::linear(2.0, 3.5)],
        ];
        for kind in [EmgKind::Raw, EmgKind::Envelope] {
            let trials = vec![
                trial_with_emg("a", 1.0, kind),
                trial_with_emg("b", 2.0, kind),
            ];
            let p = PhaseParams::default();
            let e = EmgParams::default();
            let want = PhaseSet::build(&trials, &segs, &p, &e).unwrap();
            assert!(want.var("emg.m7").is_some());
            let mut consumed = trials.clone();
            let got = PhaseSet::build_in_place(&mut consumed, &segs, &p, &e).unwrap();
            // `{:?}` of every f64 is its shortest round trip: equal text is
            // equal bits.
            assert_eq!(format!("{got:?}"), format!("{want:?}"), "{kind:?}");
            for (c, t) in consumed.iter().zip(&trials) {
                let ce = c.emg.as_ref().unwrap();
                assert_eq!(ce.kind, EmgKind::Envelope);
                assert!(ce.mvc.iter().all(|m| *m == 1.0));
                assert_eq!(ce.stream.t, t.emg.as_ref().unwrap().stream.t);
                assert_eq!((&c.motion, &c.force), (&t.motion, &t.force));
            }
            // The activations kept are those the phase set was built with:
            // building again from them gives the same phase set.
            let again = PhaseSet::build(&consumed, &segs, &p, &e).unwrap();
            assert_eq!(format!("{again:?}"), format!("{want:?}"));
            let a = want.trial_activation[1].unwrap();
            assert!(a > 0.0 && a.is_finite(), "{a}");
        }
        // An error leaves the trials as they were.
        let mut trials = vec![trial_with_emg("a", 1.0, EmgKind::Raw)];
        let before = trials.clone();
        let e = PhaseSet::build_in_place(
            &mut trials,
            &[vec![Segment::linear(0.0, 1.0)]],
            &PhaseParams::default(),
            &EmgParams::default(),
        )
        .unwrap_err();
        assert!(e.to_string().contains("at least 2 are needed"), "{e}");
        assert_eq!(trials, before);
    }

    #[test]
    fn relative_position_removes_segment_mean() {
        let trials = vec![trial("a", 1.0, -10.0)];
        let segs = vec![vec![Segment::linear(0.0, 1.0), Segment::linear(2.0, 3.0)]];
        let params = PhaseParams {
            points: 50,
            position: PositionMode::Relative,
        };
        let p = PhaseSet::build(&trials, &segs, &params, &EmgParams::default()).unwrap();
        let z = p.var("z").unwrap();
        for s in &z.samples {
            assert!(s.iter().sum::<f64>().abs() < 1e-9);
        }
        // Forces are not made relative.
        assert!((p.var("fz").unwrap().mu[3] + 10.0).abs() < 1e-12);
    }

    #[test]
    fn too_few_segments_and_bad_bounds_are_errors() {
        let trials = vec![trial("a", 1.0, -10.0)];
        let e = PhaseSet::build(
            &trials,
            &[vec![Segment::linear(0.0, 1.0)]],
            &PhaseParams::default(),
            &EmgParams::default(),
        )
        .unwrap_err();
        assert!(e.to_string().contains("at least 2 are needed"), "{e}");
        let e = PhaseSet::build(
            &trials,
            &[vec![Segment::linear(0.0, 1.0), Segment::linear(3.5, 4.5)]],
            &PhaseParams::default(),
            &EmgParams::default(),
        )
        .unwrap_err();
        assert!(e.to_string().contains("outside the recording"), "{e}");
        let e = PhaseSet::build(
            &trials,
            &[vec![Segment::linear(0.0, 1.0), Segment::linear(2.0, 2.0)]],
            &PhaseParams::default(),
            &EmgParams::default(),
        )
        .unwrap_err();
        assert!(e.to_string().contains("end > start"), "{e}");
    }

    proptest::proptest! {
        #[test]
        fn interpolation_stays_within_neighbours(
            ys in proptest::collection::vec(-1e3f64..1e3, 2..50),
            qs in proptest::collection::vec(0.0f64..1.0, 1..40),
        ) {
            let n = ys.len();
            let t: Vec<f64> = (0..n).map(|k| k as f64 / (n - 1) as f64).collect();
            let mut q = qs.clone();
            q.sort_by(f64::total_cmp);
            let mut out = vec![0.0; q.len()];
            interpolate_into(&t, &ys, &q, &mut out);
            for (qi, o) in q.iter().zip(&out) {
                let k = ((qi * (n - 1) as f64).floor() as usize).min(n - 2);
                let (lo, hi) = (ys[k].min(ys[k + 1]), ys[k].max(ys[k + 1]));
                proptest::prop_assert!(*o >= lo - 1e-9 && *o <= hi + 1e-9);
            }
        }

        /// The doubling search finds the interval a one-sample-at-a-time
        /// walk finds: the same bits, on uneven clocks and any query
        /// spacing (some queries repeat, some skip many samples).
        #[test]
        fn interpolation_search_equals_a_linear_walk(
            dt in proptest::collection::vec(1e-4f64..1.0, 1..400),
            qs in proptest::collection::vec(-1.0f64..500.0, 1..60),
        ) {
            let mut t = vec![0.0];
            for d in &dt {
                t.push(t[t.len() - 1] + d);
            }
            let ys: Vec<f64> = t.iter().map(|x| (x * 1.7).sin() * 3.0 + x).collect();
            for &qi in &qs {
                proptest::prop_assert_eq!(
                    cursor(&t, qi),
                    t.partition_point(|&x| x <= qi).saturating_sub(1)
                );
            }
            let mut q = qs.clone();
            q.sort_by(f64::total_cmp);
            if q.len() > 2 {
                q[1] = q[0];
            }
            // Sorted queries (the cursor moves forward), then as drawn
            // (it also moves back).
            let mut both = q.clone();
            both.extend_from_slice(&qs);
            let mut out = vec![0.0; both.len()];
            interpolate_into(&t, &ys, &q, &mut out[..q.len()]);
            interpolate_into(&t, &ys, &qs, &mut out[q.len()..]);
            let n = t.len();
            for (qi, o) in both.iter().zip(&out) {
                let want = if *qi <= t[0] {
                    ys[0]
                } else if *qi >= t[n - 1] {
                    ys[n - 1]
                } else {
                    let mut k = 0;
                    while t[k + 1] <= *qi {
                        k += 1;
                    }
                    ys[k] + (qi - t[k]) / (t[k + 1] - t[k]) * (ys[k + 1] - ys[k])
                };
                proptest::prop_assert_eq!(o.to_bits(), want.to_bits(), "q = {}", qi);
            }
        }
    }

    #[test]
    fn interpolation_hits_samples_and_midpoints() {
        let t = [0.0, 1.0, 3.0];
        let y = [0.0, 2.0, 6.0];
        let mut out = [0.0; 5];
        interpolate_into(&t, &y, &[-1.0, 0.5, 1.0, 2.0, 5.0], &mut out);
        assert_eq!(out, [0.0, 1.0, 2.0, 4.0, 6.0]);
    }

    #[test]
    fn warp_maps_phase_through_template_axis() {
        let s = Segment {
            start: 0.0,
            end: 2.0,
            warp: Some(vec![0.0, 1.5, 2.0]),
        };
        assert_eq!(s.time_at(0.0), 0.0);
        assert_eq!(s.time_at(0.5), 1.5);
        assert_eq!(s.time_at(0.75), 1.75);
        assert_eq!(Segment::linear(1.0, 3.0).time_at(0.25), 1.5);
    }

    #[test]
    fn population_std() {
        let rows = vec![vec![1.0, 0.0], vec![3.0, 0.0]];
        let (mu, sd) = mean_std(&rows, 2);
        assert_eq!(mu, vec![2.0, 0.0]);
        assert_eq!(sd, vec![1.0, 0.0]);
    }
}
