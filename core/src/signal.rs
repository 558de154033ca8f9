//! Signal processing for EMG: 2nd-order Butterworth sections run forward and
//! backward, and the activation envelope of method.md §4.

use serde::{Deserialize, Serialize};

/// A biquad (second-order IIR section), `a0 = 1`:
/// `y[k] = b0 x[k] + b1 x[k-1] + b2 x[k-2] - a1 y[k-1] - a2 y[k-2]`.
#[derive(Debug, Clone, Copy, PartialEq)]
pub struct Biquad {
    /// Numerator `b0, b1, b2`.
    pub b: [f64; 3],
    /// Denominator `a1, a2` (a0 = 1).
    pub a: [f64; 2],
}

impl Biquad {
    /// 2nd-order Butterworth low-pass with cut-off `fc` (Hz) at sample rate
    /// `fs` (Hz), by the bilinear transform with pre-warping (as
    /// `scipy.signal.butter(2, fc, fs=fs)`).
    pub fn butter_lowpass(fc: f64, fs: f64) -> Biquad {
        let k = (std::f64::consts::PI * fc / fs).tan();
        let q = std::f64::consts::FRAC_1_SQRT_2;
        let norm = 1.0 / (1.0 + k / q + k * k);
        let b0 = k * k * norm;
        Biquad {
            b: [b0, 2.0 * b0, b0],
            a: [2.0 * (k * k - 1.0) * norm, (1.0 - k / q + k * k) * norm],
        }
    }

    /// 2nd-order Butterworth high-pass with cut-off `fc` (Hz) at `fs` (Hz)
    /// (as `scipy.signal.butter(2, fc, 'highpass', fs=fs)`).
    pub fn butter_highpass(fc: f64, fs: f64) -> Biquad {
        let k = (std::f64::consts::PI * fc / fs).tan();
        let q = std::f64::consts::FRAC_1_SQRT_2;
        let norm = 1.0 / (1.0 + k / q + k * k);
        Biquad {
            b: [norm, -2.0 * norm, norm],
            a: [2.0 * (k * k - 1.0) * norm, (1.0 - k / q + k * k) * norm],
        }
    }

    /// Steady-state gain for a constant input, `H(1) = Σb / (1 + Σa)`.
    fn dc_gain(&self) -> f64 {
        (self.b[0] + self.b[1] + self.b[2]) / (1.0 + self.a[0] + self.a[1])
    }

    /// Filters `x` in place, forward, starting from the steady state for the
    /// first sample (transposed direct form II, like `lfilter` with
    /// `lfilter_zi * x[0]`).
    pub fn run(&self, x: &mut [f64]) {
        let Some(&x0) = x.first() else { return };
        let [b0, b1, b2] = self.b;
        let [a1, a2] = self.a;
        let y0 = self.dc_gain() * x0;
        let mut z2 = b2 * x0 - a2 * y0;
        let mut z1 = y0 - b0 * x0;
        for v in x.iter_mut() {
            let xi = *v;
            let y = b0 * xi + z1;
            z1 = b1 * xi - a1 * y + z2;
            z2 = b2 * xi - a2 * y;
            *v = y;
        }
    }

    /// Filters `x` in place, backward in time (last sample first), starting
    /// from the steady state for the last sample: the same as reversing,
    /// [`Biquad::run`] and reversing again, without the two copies.
    pub fn run_backward(&self, x: &mut [f64]) {
        let Some(&xn) = x.last() else { return };
        let [b0, b1, b2] = self.b;
        let [a1, a2] = self.a;
        let yn = self.dc_gain() * xn;
        let mut z2 = b2 * xn - a2 * yn;
        let mut z1 = yn - b0 * xn;
        for v in x.iter_mut().rev() {
            let xi = *v;
            let y = b0 * xi + z1;
            z1 = b1 * xi - a1 * y + z2;
            z2 = b2 * xi - a2 * y;
            *v = y;
        }
    }

    /// Writes `x` with an odd extension of `pad` samples at each end into
    /// `ext` (`2 x[0] − x[pad..1]`, `x`, `2 x[n−1] − x[n−2..]`), as
    /// `scipy.signal.filtfilt` pads; `f` maps every sample as it is copied.
    fn odd_extension(x: &[f64], pad: usize, f: impl Fn(f64) -> f64, ext: &mut Vec<f64>) {
        let n = x.len();
        ext.clear();
        ext.reserve(n + 2 * pad);
        let (first, last) = (f(x[0]), f(x[n - 1]));
        for i in (1..=pad).rev() {
            ext.push(2.0 * first - f(x[i]));
        }
        ext.extend(x.iter().map(|v| f(*v)));
        for i in 1..=pad {
            ext.push(2.0 * last - f(x[n - 1 - i]));
        }
    }

    /// Zero-phase filtering (forward then backward) with odd extension of
    /// `3 * 3 = 9` samples at each end, as `scipy.signal.filtfilt` does by
    /// default for one biquad.
    pub fn filtfilt(&self, x: &mut Vec<f64>) {
        let n = x.len();
        if n < 2 {
            return;
        }
        let pad = 9.min(n - 1);
        let mut ext = Vec::new();
        Self::odd_extension(x, pad, |v| v, &mut ext);
        self.run(&mut ext);
        self.run_backward(&mut ext);
        x.clear();
        x.extend_from_slice(&ext[pad..pad + n]);
    }
}

/// EMG processing parameters (recipe table `[emg]`, method.md §4).
#[derive(Debug, Clone, Copy, PartialEq, Serialize, Deserialize)]
#[serde(deny_unknown_fields, default)]
pub struct EmgParams {
    /// High-pass cut-off that removes offset and motion artefact, Hz (20).
    pub highpass_hz: f64,
    /// Low-pass cut-off of the rectified signal, Hz (6).
    pub lowpass_hz: f64,
}

impl Default for EmgParams {
    fn default() -> Self {
        EmgParams {
            highpass_hz: 20.0,
            lowpass_hz: 6.0,
        }
    }
}

/// Median sampling rate of a clock, Hz (robust to uneven sampling):
/// `1 / median(t[k+1] − t[k])`, the median being the element of rank
/// `⌊(n−1)/2⌋` of the n − 1 steps in `f64::total_cmp` order.
///
/// A long clock whose steps take few distinct values (a logger's fixed
/// rate written with a fixed number of decimals) is answered in one pass
/// without a copy: the median of a sample of the steps is checked by
/// counting the steps below and equal to it. Otherwise, and whenever that
/// check fails, the steps are copied and selected; the same value either
/// way (tested).
pub fn median_rate(t: &[f64]) -> f64 {
    if t.len() > 4096 {
        let m = t.len() - 1;
        let mid = m / 2;
        let stride = m / 1024;
        let mut sample: Vec<f64> = (0..m).step_by(stride).map(|k| t[k + 1] - t[k]).collect();
        let p = sample.len() / 2;
        let (_, c, _) = sample.select_nth_unstable_by(p, |a, b| a.total_cmp(b));
        let c = *c;
        let (mut below, mut equal) = (0usize, 0usize);
        for w in t.windows(2) {
            // Counted without a branch (the steps' order is random).
            let o = (w[1] - w[0]).total_cmp(&c);
            below += usize::from(o == std::cmp::Ordering::Less);
            equal += usize::from(o == std::cmp::Ordering::Equal);
        }
        if below <= mid && mid < below + equal {
            return 1.0 / c;
        }
    }
    median_rate_by_selection(t)
}

/// [`median_rate`] by copying the steps and selecting the middle one.
fn median_rate_by_selection(t: &[f64]) -> f64 {
    let mut dt: Vec<f64> = t.windows(2).map(|w| w[1] - w[0]).collect();
    if dt.is_empty() {
        return 0.0;
    }
    let mid = dt.len() / 2;
    let (_, m, _) = dt.select_nth_unstable_by(mid, |a, b| a.total_cmp(b));
    1.0 / *m
}

/// Activation envelope of one raw EMG channel (method.md §4, eq. 1 of
/// Peternel 2017): `A(t) = LP(|HP(e)|) / MVC`, with 2nd-order Butterworth
/// high-pass and low-pass filters each run forward and backward.
///
/// A cut-off at or above the Nyquist frequency skips that filter.
pub fn emg_activation(raw: &[f64], fs: f64, mvc: f64, params: &EmgParams) -> Vec<f64> {
    if raw.len() < 2 {
        return raw.iter().map(|v| v.abs() / mvc).collect();
    }
    let [a] = activation_lanes([raw], fs, [mvc], params);
    a
}

/// [`emg_activation`] of several channels sampled at the same rate: the
/// channels are filtered eight (or four) at a time, interleaved, so that the
/// independent recursions of a biquad overlap in the processor (a single
/// recursion is latency-bound: about 16 cycles per sample). Same result as
/// calling [`emg_activation`] on each channel, bit for bit.
pub fn emg_activations(raw: &[&[f64]], fs: f64, mvc: &[f64], params: &EmgParams) -> Vec<Vec<f64>> {
    let mut out = Vec::with_capacity(raw.len());
    let mut c = 0;
    while c < raw.len() {
        let n = raw[c].len();
        let group = raw[c..].iter().take(8).take_while(|r| r.len() == n).count();
        if n >= 2 && group == 8 {
            let chans: [&[f64]; 8] = std::array::from_fn(|k| raw[c + k]);
            let m: [f64; 8] = std::array::from_fn(|k| mvc[c + k]);
            out.extend(activation_lanes(chans, fs, m, params));
            c += 8;
        } else if n >= 2 && group >= 4 {
            let chans: [&[f64]; 4] = std::array::from_fn(|k| raw[c + k]);
            let m: [f64; 4] = std::array::from_fn(|k| mvc[c + k]);
            out.extend(activation_lanes(chans, fs, m, params));
            c += 4;
        } else {
            out.push(emg_activation(raw[c], fs, mvc[c], params));
            c += 1;
        }
    }
    out
}

/// [`emg_activations`] computed in place: each column of `cols` is
/// replaced by its activation `LP(|HP(e)|) / MVC`, the same bits as
/// [`emg_activations`] returns, without a second buffer as large as the
/// channels (the raw signal is overwritten, so no memory is taken, and
/// none first written, for the envelope). The channels are grouped as
/// [`emg_activations`] groups them; a group of eight or four with both
/// filters on is filtered in the raw columns themselves
/// (`activation_lanes_in_place`), anything else is computed as
/// [`emg_activations`] does and copied back.
pub fn emg_activations_in_place(cols: &mut [Vec<f64>], fs: f64, mvc: &[f64], params: &EmgParams) {
    let mut c = 0;
    while c < cols.len() {
        let n = cols[c].len();
        let group = cols[c..]
            .iter()
            .take(8)
            .take_while(|r| r.len() == n)
            .count();
        if n >= 2 && group == 8 {
            let m: [f64; 8] = std::array::from_fn(|k| mvc[c + k]);
            activation_lanes_in_place(lanes_mut(&mut cols[c..c + 8]), fs, m, params);
            c += 8;
        } else if n >= 2 && group >= 4 {
            let m: [f64; 4] = std::array::from_fn(|k| mvc[c + k]);
            activation_lanes_in_place(lanes_mut(&mut cols[c..c + 4]), fs, m, params);
            c += 4;
        } else {
            cols[c] = emg_activation(&cols[c], fs, mvc[c], params);
            c += 1;
        }
    }
}

/// The `L` columns of `cols` (exactly `L` of them) as mutable slices.
fn lanes_mut<const L: usize>(cols: &mut [Vec<f64>]) -> [&mut [f64]; L] {
    let mut it = cols.iter_mut();
    std::array::from_fn(|_| it.next().expect("L columns").as_mut_slice())
}

/// [`activation_lanes`] in the channels' own memory: the four passes of
/// the fused version (high-pass forward and backward storing `|y|`, the
/// rectified interior re-padded, low-pass forward and backward storing
/// `y / MVC`) over the odd extension, whose `pad` samples at each end are
/// kept in two small arrays per lane while the interior is the channel
/// itself. Every stored and carried value is the same operation on the
/// same number, in the same order, as in [`activation_lanes`] (the
/// low-pass forward pass stores in place instead of `pad` places
/// earlier: the same values), so the result is the same bit for bit
/// (tested). Where one filter is off, the stage-by-stage version runs and
/// its result is copied in.
fn activation_lanes_in_place<const L: usize>(
    mut x: [&mut [f64]; L],
    fs: f64,
    mvc: [f64; L],
    params: &EmgParams,
) {
    let n = x[0].len();
    let nyq = fs / 2.0;
    let pad = 9.min(n - 1);
    let hp_on = params.highpass_hz > 0.0 && params.highpass_hz < nyq;
    let lp_on = params.lowpass_hz > 0.0 && params.lowpass_hz < nyq;
    if !(hp_on && lp_on) {
        let out = {
            let raw: [&[f64]; L] = std::array::from_fn(|k| &*x[k]);
            activation_lanes_stagewise(raw, fs, mvc, params)
        };
        for (d, s) in x.iter_mut().zip(&out) {
            d.copy_from_slice(s);
        }
        return;
    }
    let hp = Biquad::butter_highpass(params.highpass_hz, fs);
    let lp = Biquad::butter_lowpass(params.lowpass_hz, fs);
    // The odd extension's ends: `pre[j]` is extended sample `j`
    // (`2 x[0] − x[pad − j]`), `post[j]` is extended sample `pad + n + j`
    // (`2 x[n−1] − x[n−2−j]`).
    let mut pre = [[0.0f64; 9]; L];
    let mut post = [[0.0f64; 9]; L];
    let fill_pads = |x: &[&mut [f64]; L], pre: &mut [[f64; 9]; L], post: &mut [[f64; 9]; L]| {
        for k in 0..L {
            let (first, last) = (x[k][0], x[k][n - 1]);
            for i in 1..=pad {
                pre[k][pad - i] = 2.0 * first - x[k][i];
                post[k][i - 1] = 2.0 * last - x[k][n - 1 - i];
            }
        }
    };
    fill_pads(&x, &mut pre, &mut post);
    // The three parts of the extended signal of every lane, in time order.
    macro_rules! parts {
        ($a:expr) => {{
            let s: [&mut [f64]; L] = $a.each_mut().map(|v| &mut v[..pad]);
            s
        }};
    }
    // High-pass forward.
    let mut st = hp.state_for(std::array::from_fn(|k| pre[k][0]));
    hp.pass_in_place(&mut parts!(pre), 0..pad, Dir::Fwd, &mut st, |_, y| y);
    hp.pass_in_place(&mut x, 0..n, Dir::Fwd, &mut st, |_, y| y);
    hp.pass_in_place(&mut parts!(post), 0..pad, Dir::Fwd, &mut st, |_, y| y);
    // High-pass backward, storing |y| (the rectification).
    let mut st = hp.state_for(std::array::from_fn(|k| post[k][pad - 1]));
    hp.pass_in_place(&mut parts!(post), 0..pad, Dir::Back, &mut st, |_, y| {
        y.abs()
    });
    hp.pass_in_place(&mut x, 0..n, Dir::Back, &mut st, |_, y| y.abs());
    hp.pass_in_place(&mut parts!(pre), 0..pad, Dir::Back, &mut st, |_, y| y.abs());
    // The odd extension of the rectified interior.
    fill_pads(&x, &mut pre, &mut post);
    // Low-pass forward.
    let mut st = lp.state_for(std::array::from_fn(|k| pre[k][0]));
    lp.pass_in_place(&mut parts!(pre), 0..pad, Dir::Fwd, &mut st, |_, y| y);
    lp.pass_in_place(&mut x, 0..n, Dir::Fwd, &mut st, |_, y| y);
    lp.pass_in_place(&mut parts!(post), 0..pad, Dir::Fwd, &mut st, |_, y| y);
    // Low-pass backward from the last sample down to the first of the
    // interior, storing y / MVC.
    let mut st = lp.state_for(std::array::from_fn(|k| post[k][pad - 1]));
    lp.pass_in_place(&mut parts!(post), 0..pad, Dir::Back, &mut st, |k, y| {
        y / mvc[k]
    });
    lp.pass_in_place(&mut x, 0..n, Dir::Back, &mut st, |k, y| y / mvc[k]);
}

/// `L` equally long channels (n ≥ 2) through [`emg_activation`],
/// interleaved, each in a single buffer of `n + 2·pad` samples: the odd
/// extension of the raw signal, high-pass forward and backward, rectified
/// and re-padded in place (the same odd extension `filtfilt` makes of its
/// input), low-pass forward and backward, then shifted to the front while
/// divided by the MVC. The arithmetic per sample is that of
/// [`Biquad::filtfilt`] on each stage, in the same order, so the result is
/// the same bit for bit; only one allocation per channel.
///
/// Where both filters run (the usual case), the stages share passes over
/// the buffers, so that each sample goes through memory four times
/// instead of seven: the high-pass forward pass reads the raw signal
/// (and the odd extension's padding) and appends to the buffer (its first
/// write: no zero fill), the backward pass stores the rectified output,
/// the low-pass forward pass stores each output `pad` places earlier (so
/// the result starts at the front: no final move), the low-pass backward
/// pass stores its output divided by the MVC. Each stored value is the
/// same operation on the same number as in the separate passes (`|y|`,
/// `y / mvc`, exact or correctly rounded), and the recursions carry the
/// unmapped `y`, so the bits do not change.
fn activation_lanes<const L: usize>(
    raw: [&[f64]; L],
    fs: f64,
    mvc: [f64; L],
    params: &EmgParams,
) -> [Vec<f64>; L] {
    let n = raw[0].len();
    let nyq = fs / 2.0;
    let pad = 9.min(n - 1);
    let hp_on = params.highpass_hz > 0.0 && params.highpass_hz < nyq;
    let lp_on = params.lowpass_hz > 0.0 && params.lowpass_hz < nyq;
    if !(hp_on && lp_on) {
        return activation_lanes_stagewise(raw, fs, mvc, params);
    }
    let hp = Biquad::butter_highpass(params.highpass_hz, fs);
    let lp = Biquad::butter_lowpass(params.lowpass_hz, fs);
    let len = n + 2 * pad;
    // Each buffer is written first by the high-pass forward pass, as it
    // grows (no zero fill before it): the odd extension's leading padding,
    // then the interior read from `raw`, then the trailing padding.
    let mut buf: [Vec<f64>; L] = std::array::from_fn(|k| {
        let x = raw[k];
        let mut b = Vec::with_capacity(len);
        b.extend((1..=pad).rev().map(|i| 2.0 * x[0] - x[i]));
        b
    });
    // High-pass forward: padding in place, interior from `raw`, padding.
    let mut st = hp.state_for(std::array::from_fn(|k| buf[k][0]));
    {
        let mut s: [&mut [f64]; L] = buf.each_mut().map(|v| &mut v[..pad]);
        hp.pass_in_place(&mut s, 0..pad, Dir::Fwd, &mut st, |_, y| y);
    }
    hp.pass_append(&raw, &mut buf, &mut st);
    for (b, x) in buf.iter_mut().zip(raw) {
        b.extend((1..=pad).map(|i| 2.0 * x[n - 1] - x[n - 1 - i]));
    }
    {
        let mut s: [&mut [f64]; L] = buf.each_mut().map(|v| &mut v[..len]);
        hp.pass_in_place(&mut s, pad + n..len, Dir::Fwd, &mut st, |_, y| y);
        // High-pass backward, storing |y| (the rectification).
        let mut st = hp.state_for(std::array::from_fn(|k| s[k][len - 1]));
        hp.pass_in_place(&mut s, 0..len, Dir::Back, &mut st, |_, y| y.abs());
    }
    for b in buf.iter_mut() {
        // The odd extension of the rectified interior: 2 x[0] − x[i]
        // before, 2 x[n−1] − x[n−1−i] after.
        let (first, last) = (b[pad], b[pad + n - 1]);
        for i in 1..=pad {
            b[pad - i] = 2.0 * first - b[pad + i];
            b[pad + n - 1 + i] = 2.0 * last - b[pad + n - 1 - i];
        }
    }
    {
        let mut s: [&mut [f64]; L] = buf.each_mut().map(|v| &mut v[..len]);
        // Low-pass forward, each output stored `pad` places earlier (the
        // outputs of the leading padding are not needed: the backward
        // pass below only feeds samples before them), so that the result
        // ends up at the front without a final move.
        let mut st = lp.state_for(std::array::from_fn(|k| s[k][0]));
        lp.pass_shifted(&mut s, len, pad, &mut st);
        // Low-pass backward from the last sample down to the first of the
        // interior (what lies before it only depends on it), storing
        // y / MVC.
        let mut st = lp.state_for(std::array::from_fn(|k| s[k][n + pad - 1]));
        lp.pass_in_place(&mut s, 0..n + pad, Dir::Back, &mut st, |k, y| y / mvc[k]);
    }
    for b in buf.iter_mut() {
        b.truncate(n);
    }
    buf
}

/// [`activation_lanes`] stage by stage (one of the filters is off).
fn activation_lanes_stagewise<const L: usize>(
    raw: [&[f64]; L],
    fs: f64,
    mvc: [f64; L],
    params: &EmgParams,
) -> [Vec<f64>; L] {
    let n = raw[0].len();
    let nyq = fs / 2.0;
    let pad = 9.min(n - 1);
    let mut buf: [Vec<f64>; L] = std::array::from_fn(|k| {
        let mut b = Vec::new();
        Biquad::odd_extension(raw[k], pad, |v| v, &mut b);
        b
    });
    if params.highpass_hz > 0.0 && params.highpass_hz < nyq {
        let hp = Biquad::butter_highpass(params.highpass_hz, fs);
        hp.run_lanes(&mut buf, false);
        hp.run_lanes(&mut buf, true);
    }
    for b in buf.iter_mut() {
        // |x| of the interior, then the odd extension of the rectified
        // interior: 2 x[0] − x[i] before, 2 x[n−1] − x[n−1−i] after.
        let interior = &mut b[pad..pad + n];
        interior.iter_mut().for_each(|v| *v = v.abs());
        let (first, last) = (b[pad], b[pad + n - 1]);
        for i in 1..=pad {
            b[pad - i] = 2.0 * first - b[pad + i];
            b[pad + n - 1 + i] = 2.0 * last - b[pad + n - 1 - i];
        }
    }
    if params.lowpass_hz > 0.0 && params.lowpass_hz < nyq {
        let lp = Biquad::butter_lowpass(params.lowpass_hz, fs);
        lp.run_lanes(&mut buf, false);
        lp.run_lanes(&mut buf, true);
    }
    for (b, m) in buf.iter_mut().zip(mvc) {
        // Forward, so every source sample is read before it is overwritten.
        for i in 0..n {
            b[i] = b[i + pad] / m;
        }
        b.truncate(n);
    }
    buf
}

/// The direction of a pass over the samples: forward in time, or back.
#[derive(Clone, Copy)]
enum Dir {
    Fwd,
    Back,
}

/// The two states `(z1, z2)` of a transposed direct form II biquad per
/// lane.
type LaneState<const L: usize> = ([f64; L], [f64; L]);

impl Biquad {
    /// [`Biquad::run`] (or [`Biquad::run_backward`]) on `L` equally long
    /// signals at once; the same arithmetic in the same order per signal.
    fn run_lanes<const L: usize>(&self, x: &mut [Vec<f64>; L], backward: bool) {
        let n = x[0].len();
        if n == 0 {
            return;
        }
        let start = if backward { n - 1 } else { 0 };
        let mut st = self.state_for(std::array::from_fn(|k| x[k][start]));
        let mut s: [&mut [f64]; L] = x.each_mut().map(|v| &mut v[..n]);
        if backward {
            self.pass_in_place(&mut s, 0..n, Dir::Back, &mut st, |_, y| y);
        } else {
            self.pass_in_place(&mut s, 0..n, Dir::Fwd, &mut st, |_, y| y);
        }
    }

    /// The steady state for a constant input equal to each lane's first
    /// sample `x0` ([`Biquad::run`]'s start).
    fn state_for<const L: usize>(&self, x0: [f64; L]) -> LaneState<L> {
        let [b0, _, b2] = self.b;
        let [_, a2] = self.a;
        let g = self.dc_gain();
        let mut z1 = [0.0; L];
        let mut z2 = [0.0; L];
        for k in 0..L {
            let y0 = g * x0[k];
            z2[k] = b2 * x0[k] - a2 * y0;
            z1[k] = y0 - b0 * x0[k];
        }
        (z1, z2)
    }

    /// One step of the recursion on every lane: the outputs `y` for the
    /// inputs `xs` (transposed direct form II, as in [`Biquad::run`]).
    #[inline(always)]
    fn step<const L: usize>(&self, xs: [f64; L], (z1, z2): &mut LaneState<L>) -> [f64; L] {
        let [b0, b1, b2] = self.b;
        let [a1, a2] = self.a;
        std::array::from_fn(|k| {
            let xi = xs[k];
            let y = b0 * xi + z1[k];
            z1[k] = b1 * xi - a1 * y + z2[k];
            z2[k] = b2 * xi - a2 * y;
            y
        })
    }

    /// The recursion over the samples `range` of `L` signals in place, in
    /// the direction `dir` (`Back`: from `range.end − 1` down to
    /// `range.start`), from the state `st` (left at the last sample's);
    /// stores `f(lane, y)` and carries `y`. The state is a local so that
    /// it stays in registers. Every lane is cut to `range` first, so all
    /// have the length of the first and the loop's indices need no check
    /// per lane and sample.
    #[inline(always)]
    fn pass_in_place<const L: usize>(
        &self,
        s: &mut [&mut [f64]; L],
        range: std::ops::Range<usize>,
        dir: Dir,
        st: &mut LaneState<L>,
        f: impl Fn(usize, f64) -> f64,
    ) {
        let mut z = *st;
        let lanes: [&mut [f64]; L] = s.each_mut().map(|v| &mut v[range.clone()]);
        let m = lanes[0].len();
        let lanes: [&mut [f64]; L] = lanes.map(|v| &mut v[..m]);
        for j in 0..m {
            let i = match dir {
                Dir::Fwd => j,
                Dir::Back => m - 1 - j,
            };
            let xs: [f64; L] = std::array::from_fn(|k| lanes[k][i]);
            let ys = self.step(xs, &mut z);
            for k in 0..L {
                lanes[k][i] = f(k, ys[k]);
            }
        }
        *st = z;
    }

    /// The recursion forward over `src` (all of it), appending the outputs
    /// to `dst[k]` (whose spare capacity they fill: no zero fill first),
    /// from the state `st`. The outputs go through a small block on the
    /// stack and are appended a block at a time.
    #[inline(always)]
    fn pass_append<const L: usize>(
        &self,
        src: &[&[f64]; L],
        dst: &mut [Vec<f64>; L],
        st: &mut LaneState<L>,
    ) {
        const BLOCK: usize = 128;
        let n = src[0].len();
        let mut z = *st;
        let mut tmp = [[0.0f64; BLOCK]; L];
        let mut at = 0;
        while at < n {
            let m = BLOCK.min(n - at);
            let part: [&[f64]; L] = std::array::from_fn(|k| &src[k][at..at + m]);
            for i in 0..m {
                let xs: [f64; L] = std::array::from_fn(|k| part[k][i]);
                let ys = self.step(xs, &mut z);
                for k in 0..L {
                    tmp[k][i] = ys[k];
                }
            }
            for k in 0..L {
                dst[k].extend_from_slice(&tmp[k][..m]);
            }
            at += m;
        }
        *st = z;
    }

    /// The recursion forward over the first `len` samples of `s` in place,
    /// from the state `st`, storing the output of sample `i` at `i − shift`
    /// (already read); the outputs of the first `shift` samples are
    /// dropped.
    #[inline(always)]
    fn pass_shifted<const L: usize>(
        &self,
        s: &mut [&mut [f64]; L],
        len: usize,
        shift: usize,
        st: &mut LaneState<L>,
    ) {
        let mut z = *st;
        for i in 0..len {
            let xs: [f64; L] = std::array::from_fn(|k| s[k][i]);
            let ys = self.step(xs, &mut z);
            if let Some(j) = i.checked_sub(shift) {
                for k in 0..L {
                    s[k][j] = ys[k];
                }
            }
        }
        *st = z;
    }
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn butterworth_and_filtfilt_match_scipy() {
        // Golden data: core/scripts/golden_filtfilt.py (scipy.signal.butter
        // and filtfilt with default odd padding).
        let g: serde_json::Value =
            serde_json::from_str(include_str!("../tests/data/filtfilt.json")).unwrap();
        let fs = g["fs"].as_f64().unwrap();
        let x: Vec<f64> = serde_json::from_value(g["x"].clone()).unwrap();
        for case in g["cases"].as_array().unwrap() {
            let fc = case["fc"].as_f64().unwrap();
            let bq = match case["kind"].as_str().unwrap() {
                "lowpass" => Biquad::butter_lowpass(fc, fs),
                _ => Biquad::butter_highpass(fc, fs),
            };
            let b: Vec<f64> = serde_json::from_value(case["b"].clone()).unwrap();
            let a: Vec<f64> = serde_json::from_value(case["a"].clone()).unwrap();
            for i in 0..3 {
                assert!((bq.b[i] - b[i]).abs() < 1e-14, "{bq:?} vs {b:?}");
            }
            for i in 0..2 {
                assert!((bq.a[i] - a[i + 1]).abs() < 1e-14, "{bq:?} vs {a:?}");
            }
            let want: Vec<f64> = serde_json::from_value(case["y"].clone()).unwrap();
            let mut y = x.clone();
            bq.filtfilt(&mut y);
            for (k, (u, v)) in y.iter().zip(&want).enumerate() {
                assert!(
                    (u - v).abs() < 1e-12,
                    "{} {fc} Hz sample {k}: {u} vs {v}",
                    case["kind"]
                );
            }
        }
    }

    #[test]
    fn envelope_of_sine_carrier_is_rectified_mean() {
        // 80 Hz carrier of amplitude 0.5 plus offset 0.3: the envelope is the
        // rectified mean 2A/pi once offset and carrier are filtered.
        let fs = 1000.0;
        let raw: Vec<f64> = (0..5000)
            .map(|k| 0.3 + 0.5 * (2.0 * std::f64::consts::PI * 80.0 * k as f64 / fs).sin())
            .collect();
        let a = emg_activation(&raw, fs, 2.0, &EmgParams::default());
        let expect = 2.0 * 0.5 / std::f64::consts::PI / 2.0;
        for v in &a[1000..4000] {
            assert!((v - expect).abs() < 0.01 * expect, "{v} vs {expect}");
        }
    }

    #[test]
    fn activation_is_filtfilt_rectify_filtfilt() {
        // The single-pass activation equals the textbook composition.
        let fs = 1000.0;
        let raw: Vec<f64> = (0..3000)
            .map(|k| {
                let t = k as f64 / fs;
                0.2 + (0.3 + 0.2 * (3.0 * t).sin()) * (2.0 * std::f64::consts::PI * 90.0 * t).sin()
                    + 0.05 * (2.0 * std::f64::consts::PI * 230.0 * t).cos()
            })
            .collect();
        let p = EmgParams::default();
        let mut v = raw.clone();
        Biquad::butter_highpass(p.highpass_hz, fs).filtfilt(&mut v);
        v.iter_mut().for_each(|x| *x = x.abs());
        Biquad::butter_lowpass(p.lowpass_hz, fs).filtfilt(&mut v);
        let a = emg_activation(&raw, fs, 0.5, &p);
        for (x, y) in a.iter().zip(&v) {
            assert!((x - y / 0.5).abs() < 1e-12, "{x} vs {}", y / 0.5);
        }
    }

    /// `count` channels of `len` samples, channel `c` being
    /// `a·c + b + noise + sin(w·k)` for `(a, b, w)`: a noisy carrier with
    /// offsets (so that the rectification and the re-padding matter). The
    /// noise is uniform in [−0.5, 0.5), from one xorshift64 stream seeded
    /// with `seed` that runs on from channel to channel.
    fn noisy_channels(
        seed: u64,
        count: usize,
        len: usize,
        (a, b, w): (f64, f64, f64),
    ) -> Vec<Vec<f64>> {
        let mut x = seed;
        (0..count)
            .map(|c| {
                (0..len)
                    .map(|k| {
                        x ^= x << 13;
                        x ^= x >> 7;
                        x ^= x << 17;
                        let noise = (x >> 11) as f64 / (1u64 << 53) as f64 - 0.5;
                        a * c as f64 + b + noise + (k as f64 * w).sin()
                    })
                    .collect()
            })
            .collect()
    }

    /// The bits of every sample of every channel (to compare results bit
    /// for bit, −0.0 against 0.0 included).
    fn bits<V: AsRef<[f64]>>(v: &[V]) -> Vec<Vec<u64>> {
        v.iter()
            .map(|c| c.as_ref().iter().map(|x| x.to_bits()).collect())
            .collect()
    }

    #[test]
    fn in_place_equals_the_returned_activations_bit_for_bit() {
        // 1 to 13 channels (groups of eight, four and single channels), a
        // length around the padding, a block and a long one, with both
        // filters, one filter off, and a high-pass above the Nyquist
        // frequency; against `emg_activations` and the copy-per-stage
        // reference.
        let chans = noisy_channels(0x1234_5678_9ABC_DEF1, 13, 3000, (0.15, -0.9, 0.37));
        let mvc: Vec<f64> = (0..13).map(|c| 0.3 + 0.2 * c as f64).collect();
        for (fs, p) in [
            (1000.0, EmgParams::default()),
            (
                2000.0,
                EmgParams {
                    highpass_hz: 35.0,
                    lowpass_hz: 4.0,
                },
            ),
            (
                1000.0,
                EmgParams {
                    highpass_hz: 0.0,
                    lowpass_hz: 6.0,
                },
            ),
            (
                1000.0,
                EmgParams {
                    highpass_hz: 20.0,
                    lowpass_hz: 0.0,
                },
            ),
            (
                1000.0,
                EmgParams {
                    highpass_hz: 600.0,
                    lowpass_hz: 6.0,
                },
            ),
        ] {
            for count in 1..=13 {
                for n in [2, 3, 9, 10, 11, 128, 129, 3000] {
                    let raw: Vec<&[f64]> = chans[..count].iter().map(|c| &c[..n]).collect();
                    let want = emg_activations(&raw, fs, &mvc[..count], &p);
                    let mut cols: Vec<Vec<f64>> = raw.iter().map(|c| c.to_vec()).collect();
                    emg_activations_in_place(&mut cols, fs, &mvc[..count], &p);
                    assert_eq!(
                        bits(&cols),
                        bits(&want),
                        "fs {fs}, {p:?}, {count} channels, n = {n}"
                    );
                    let first = activation_by_copies(raw[0], fs, mvc[0], &p);
                    assert_eq!(bits(&cols[..1]), bits(&[first]), "{p:?}, n = {n}");
                }
            }
        }
        // Channels of unequal lengths are grouped as `emg_activations`
        // groups them.
        let raw: Vec<&[f64]> = (0..11)
            .map(|c| &chans[c][..if c < 5 { 700 } else { 900 }])
            .collect();
        let want = emg_activations(&raw, 1000.0, &mvc[..11], &EmgParams::default());
        let mut cols: Vec<Vec<f64>> = raw.iter().map(|c| c.to_vec()).collect();
        emg_activations_in_place(&mut cols, 1000.0, &mvc[..11], &EmgParams::default());
        assert_eq!(bits(&cols), bits(&want));
        // A known answer: the envelope of an 80 Hz carrier of amplitude
        // 0.5 with an offset is its rectified mean 2·0.5/π, over the MVC.
        let mut cols: Vec<Vec<f64>> = vec![
            (0..5000)
                .map(|k| 0.3 + 0.5 * (2.0 * std::f64::consts::PI * 80.0 * k as f64 / 1000.0).sin())
                .collect();
            4
        ];
        emg_activations_in_place(&mut cols, 1000.0, &[2.0; 4], &EmgParams::default());
        let expect = 2.0 * 0.5 / std::f64::consts::PI / 2.0;
        for v in &cols[3][1000..4000] {
            assert!((v - expect).abs() < 0.01 * expect, "{v} vs {expect}");
        }
    }

    /// The activation as separate passes with a copy per stage (the first
    /// implementation): odd extension, high-pass forward and backward,
    /// rectified copy with a new odd extension, low-pass forward and
    /// backward, interior divided by the MVC.
    fn activation_by_copies(raw: &[f64], fs: f64, mvc: f64, params: &EmgParams) -> Vec<f64> {
        let n = raw.len();
        let nyq = fs / 2.0;
        let pad = 9.min(n - 1);
        let mut ext = Vec::new();
        Biquad::odd_extension(raw, pad, |v| v, &mut ext);
        if params.highpass_hz > 0.0 && params.highpass_hz < nyq {
            let hp = Biquad::butter_highpass(params.highpass_hz, fs);
            hp.run(&mut ext);
            hp.run_backward(&mut ext);
        }
        let mut env = Vec::new();
        Biquad::odd_extension(&ext[pad..pad + n], pad, f64::abs, &mut env);
        if params.lowpass_hz > 0.0 && params.lowpass_hz < nyq {
            let lp = Biquad::butter_lowpass(params.lowpass_hz, fs);
            lp.run(&mut env);
            lp.run_backward(&mut env);
        }
        env[pad..pad + n].iter().map(|v| v / mvc).collect()
    }

    #[test]
    fn channels_interleaved_equal_one_at_a_time_bit_for_bit() {
        let fs = 1000.0;
        // 13 channels: a group of eight, one of four, one alone; and short
        // channels (n = 2, 5: the padding is shorter than 9).
        let chans: Vec<Vec<f64>> = (0..13)
            .map(|c| {
                (0..2000)
                    .map(|k| ((k * (c + 3)) as f64 * 0.37).sin() + 0.1 * c as f64 - 0.3)
                    .collect()
            })
            .collect();
        let refs: Vec<&[f64]> = chans.iter().map(Vec::as_slice).collect();
        let mvc: Vec<f64> = (0..13).map(|c| 0.5 + 0.1 * c as f64).collect();
        for p in [
            EmgParams::default(),
            EmgParams {
                highpass_hz: 0.0,
                lowpass_hz: 6.0,
            },
            EmgParams {
                highpass_hz: 20.0,
                lowpass_hz: 0.0,
            },
        ] {
            let many = emg_activations(&refs, fs, &mvc, &p);
            for c in 0..13 {
                let want = activation_by_copies(&chans[c], fs, mvc[c], &p);
                let one = emg_activation(&chans[c], fs, mvc[c], &p);
                assert_eq!(bits(&[&many[c]]), bits(&[&want]), "channel {c} {p:?}");
                assert_eq!(bits(&[&one]), bits(&[&want]), "channel {c} {p:?}");
            }
            for n in [2, 3, 5, 10] {
                let short: Vec<&[f64]> = refs.iter().map(|r| &r[..n]).collect();
                let many = emg_activations(&short, fs, &mvc, &p);
                for c in 0..13 {
                    assert_eq!(
                        many[c],
                        activation_by_copies(short[c], fs, mvc[c], &p),
                        "n = {n}, channel {c}"
                    );
                }
            }
        }
    }

    #[test]
    fn fused_passes_equal_the_stages_bit_for_bit() {
        // The four shared passes against the stage-by-stage buffers, for
        // several rates and cut-offs, four lanes of a noisy carrier with
        // offsets (the rectification and the re-padding matter), long and
        // short (n = 2: one sample of padding).
        let chans = noisy_channels(0x9E37_79B9_7F4A_7C15, 4, 5000, (0.3, -0.4, 0.21));
        for (fs, hp, lp) in [
            (1000.0, 20.0, 6.0),
            (2000.0, 10.0, 3.0),
            (1111.0, 150.0, 40.0),
        ] {
            let p = EmgParams {
                highpass_hz: hp,
                lowpass_hz: lp,
            };
            for n in [5000, 777, 10, 2] {
                let raw: [&[f64]; 4] = std::array::from_fn(|k| &chans[k][..n]);
                let mvc = [0.5, 0.75, 1.5, 3.0];
                let fused = activation_lanes(raw, fs, mvc, &p);
                let staged = activation_lanes_stagewise(raw, fs, mvc, &p);
                assert_eq!(
                    bits(&fused),
                    bits(&staged),
                    "fs {fs}, {hp}/{lp} Hz, n = {n}"
                );
                assert_eq!(fused[0].len(), n);
            }
        }
    }

    #[test]
    fn fused_passes_equal_the_stages_at_block_edges() {
        // The high-pass forward pass appends its outputs a block (128
        // samples) at a time and the low-pass forward pass stores them
        // `pad` places earlier: lengths around the block size and the
        // padding, eight lanes and four, bit for bit against the
        // stage-by-stage buffers and the copy-per-stage reference.
        let chans = noisy_channels(0x2545_F491_4F6C_DD1D, 8, 1200, (0.2, -0.7, 0.13));
        let p = EmgParams::default();
        let fs = 1000.0;
        for n in [2, 3, 9, 10, 11, 127, 128, 129, 137, 255, 256, 257, 1200] {
            let raw8: [&[f64]; 8] = std::array::from_fn(|k| &chans[k][..n]);
            let mvc8: [f64; 8] = std::array::from_fn(|k| 0.25 + 0.5 * k as f64);
            let fused = activation_lanes(raw8, fs, mvc8, &p);
            assert_eq!(
                bits(&fused),
                bits(&activation_lanes_stagewise(raw8, fs, mvc8, &p)),
                "n = {n}"
            );
            for k in 0..8 {
                assert_eq!(fused[k].len(), n);
                let want = activation_by_copies(raw8[k], fs, mvc8[k], &p);
                assert_eq!(bits(&fused[k..k + 1]), bits(&[want]), "n = {n}, lane {k}");
            }
            let raw4: [&[f64]; 4] = std::array::from_fn(|k| &chans[k + 4][..n]);
            let mvc4: [f64; 4] = std::array::from_fn(|k| mvc8[k + 4]);
            assert_eq!(
                bits(&activation_lanes(raw4, fs, mvc4, &p)),
                bits(&fused[4..]),
                "n = {n}, four lanes"
            );
        }
    }

    #[test]
    fn filtfilt_keeps_a_constant() {
        let mut v = vec![2.5; 100];
        Biquad::butter_lowpass(6.0, 1000.0).filtfilt(&mut v);
        assert!(v.iter().all(|x| (x - 2.5).abs() < 1e-12));
    }

    #[test]
    fn median_rate_by_counting_equals_selection() {
        // A fixed rate written with 3 decimals (few distinct steps), the
        // same with jitter (all steps distinct: the selection answers), a
        // clock with a pause, and one whose steps alternate.
        let fixed: Vec<f64> = (0..300_000)
            .map(|k| format!("{:.3}", k as f64 * 1e-3).parse().unwrap())
            .collect();
        let mut x = 1u64;
        let jitter: Vec<f64> = (0..20_000)
            .map(|k| {
                x ^= x << 13;
                x ^= x >> 7;
                x ^= x << 17;
                k as f64 * 0.01 + 0.002 * (x % 1000) as f64 / 1000.0
            })
            .collect();
        let paused: Vec<f64> = (0..10_000)
            .map(|k| k as f64 * 1e-3 + if k > 6000 { 5.0 } else { 0.0 })
            .collect();
        let alternating: Vec<f64> = (0..9_001)
            .map(|k| k as f64 * 1.5e-3 + if k % 2 == 1 { 0.5e-3 } else { 0.0 })
            .collect();
        for t in [&fixed, &jitter, &paused, &alternating] {
            assert_eq!(
                median_rate(t).to_bits(),
                median_rate_by_selection(t).to_bits()
            );
        }
        assert!((median_rate(&fixed) - 1000.0).abs() < 1e-6);
    }

    #[test]
    fn median_rate_of_uneven_clock() {
        let t = [0.0, 0.01, 0.021, 0.03, 0.04];
        assert!((median_rate(&t) - 100.0).abs() < 1e-9);
    }
}
