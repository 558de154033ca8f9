//! Subsequence DTW by SPRING (Sakurai, Faloutsos and Yamamuro, "Stream
//! monitoring under the time warping distance", ICDE 2007): every
//! non-overlapping subsequence of a stream whose DTW distance to a template
//! is below a threshold, each the best (lowest distance) among the
//! subsequences overlapping it.
//!
//! # Recurrence (Sakurai et al. 2007, eq. 6–8, with star padding)
//! Template `y_0 … y_{m−1}`, stream `x_0, x_1, …`; `d(t, i)` is the
//! accumulated cost of the best warping path that matches `y_0 … y_i` to a
//! stream subsequence ending at `t`, and `s(t, i)` its start:
//! ```text
//! d(t, 0) = c(t, 0),                                 s(t, 0) = t
//! d(t, i) = c(t, i) + min( d(t, i−1), d(t−1, i−1), d(t−1, i) )
//! ```
//! (ties in that order), `s(t, i)` taken from the chosen predecessor. The
//! local cost is [`Cost`] summed over channels (squared: `‖x_t − y_i‖²`).
//! Matches are reported by the paper's rule: the running best candidate
//! `(d_min, t_s, t_e)` with `d(t_e, m−1) = d_min ≤ ε` is reported once every
//! cell either has `d(t, i) ≥ d_min` or starts after `t_e`; then every cell
//! starting at or before `t_e` is reset to +∞, so matches never overlap.
//!
//! # Constraints (this crate's additions)
//! - length: a match of `L = t_e − t_s + 1` samples is accepted only when
//!   `min_len ≤ L ≤ max_len`; cells whose start is more than `max_len − 1`
//!   samples back are +∞ (they can never become a valid match);
//! - band `r` (optional): a cell `(t, i)` with start `s` is allowed only if
//!   `|(t − s) − i| ≤ r`, a Sakoe-Chiba band around the diagonal through
//!   the match's own start. Because `s` is a property of the path, this is
//!   the usual greedy (path-dependent) form of the band in SPRING.
//!
//! Work per stream sample: O(m·d); memory O(m·d); no allocation per sample
//! ([`Spring::push`]), so it can run live.

use crate::dtw::{Cost, DtwError, Series};

/// Parameters of a SPRING search.
#[derive(Debug, Clone, Copy, PartialEq)]
pub struct SpringOptions {
    /// Threshold ε on the raw accumulated cost `d(t_e, m−1)` (no root).
    pub threshold: f64,
    /// Local cost.
    pub cost: Cost,
    /// Start-relative Sakoe-Chiba radius `r`, samples; `None`: no band.
    pub band: Option<usize>,
    /// Shortest accepted match, samples (≥ 1).
    pub min_len: usize,
    /// Longest accepted match, samples.
    pub max_len: usize,
}

/// One found subsequence.
#[derive(Debug, Clone, Copy, PartialEq)]
pub struct Match {
    /// First stream sample of the match.
    pub start: usize,
    /// Last stream sample of the match (inclusive).
    pub end: usize,
    /// Raw accumulated cost `d(end, m−1)`.
    pub distance: f64,
}

/// Streaming SPRING matcher: feed stream samples with [`Spring::push`],
/// end with [`Spring::finish`].
#[derive(Debug, Clone)]
pub struct Spring {
    template: Vec<f64>,
    /// The template channel-major, each channel padded with zeros to
    /// `stride` rows (row `i` of channel `k` at `k stride + i`), for the
    /// local costs of a column at once.
    template_t: Vec<f64>,
    /// Rows per channel in `template_t` (`m` rounded up to 8).
    stride: usize,
    /// The instruction set the local costs are computed with.
    level: crate::simd::Level,
    /// The local costs `c(t, i)` of the current column (`stride` values,
    /// the first `m` used).
    cost: Vec<f64>,
    dims: usize,
    opts: SpringOptions,
    d: Vec<f64>,
    s: Vec<usize>,
    dn: Vec<f64>,
    sn: Vec<usize>,
    t: usize,
    best: Option<Match>,
    lowest: f64,
    overlap: usize,
}

impl Spring {
    /// A matcher for `template` (m × d, row-major).
    pub fn new(template: Series<'_>, opts: SpringOptions) -> Self {
        let m = template.len();
        let dims = template.dims();
        let data = template.data();
        let stride = m.div_ceil(8) * 8;
        let mut template_t = vec![0.0; stride * dims];
        for (i, row) in data.chunks_exact(dims.max(1)).enumerate() {
            for (k, &v) in row.iter().enumerate() {
                template_t[k * stride + i] = v;
            }
        }
        Spring {
            template: data.to_vec(),
            template_t,
            stride,
            level: crate::simd::Level::best(),
            cost: vec![0.0; stride],
            dims,
            opts,
            d: vec![f64::INFINITY; m],
            s: vec![0; m],
            dn: vec![f64::INFINITY; m],
            sn: vec![0; m],
            t: 0,
            best: None,
            lowest: f64::INFINITY,
            overlap: 0,
        }
    }

    /// Lets consecutive reported matches share up to `k` samples (default
    /// 0, the paper's rule): a path starting at or after `t_e − k + 1`
    /// counts as disjoint from the candidate ending at `t_e`. On a
    /// decimated clock, back-to-back repetitions share the block that
    /// holds their common boundary; with `k = 1` the better of two such
    /// neighbours no longer displaces the other.
    pub fn with_overlap(mut self, k: usize) -> Self {
        self.overlap = k;
        self
    }

    /// Template length m.
    pub fn template_len(&self) -> usize {
        self.d.len()
    }

    /// The lowest `d(t, m−1)` of any admissible-length path seen so far,
    /// matched or not (for diagnosing a threshold that is too low).
    pub fn lowest_distance(&self) -> f64 {
        self.lowest
    }

    /// Consumes stream sample `x` (d values) at the next time index; returns
    /// a match when one is confirmed. No allocation.
    pub fn push(&mut self, x: &[f64]) -> Option<Match> {
        // The recurrence with the channel count known to the compiler for
        // the usual counts (and the sample's length too, so that the
        // channel loop of the local cost is unrolled).
        let x = &x[..self.dims.min(x.len())];
        match (self.dims, x.len() == self.dims) {
            (1, true) => self.recur::<1>(x, 1),
            (2, true) => self.recur::<2>(x, 2),
            (3, true) => self.recur::<3>(x, 3),
            (4, true) => self.recur::<4>(x, 4),
            (5, true) => self.recur::<5>(x, 5),
            (6, true) => self.recur::<6>(x, 6),
            (d, _) => self.recur::<0>(x, d),
        }
        self.confirm()
    }

    /// Column `t` of `d` and `s` into `dn` and `sn` (the recurrence of the
    /// module docs), the local cost of each cell computed in the loop.
    #[inline(always)]
    /// `D > 0`: `x` has exactly `D = dims` values (the channel loop over
    /// arrays, unrolled); `D = 0`: any count.
    fn recur<const D: usize>(&mut self, x: &[f64], dims: usize) {
        let m = self.d.len();
        let t = self.t;
        let absolute = self.opts.cost == Cost::Absolute;
        // c(t, i): squared (or absolute in 1-D) difference, channels
        // summed in order from 0 (root of the sum for the absolute cost).
        let x = &x[..dims.min(x.len())];
        let cost = |y: &[f64]| -> f64 {
            if dims == 1 {
                let e = x[0] - y[0];
                if absolute {
                    e.abs()
                } else {
                    e * e
                }
            } else {
                let mut acc = 0.0;
                match (
                    <&[f64; D]>::try_from(x),
                    <&[f64; D]>::try_from(&y[..D.min(y.len())]),
                ) {
                    (Ok(xa), Ok(ya)) if D > 0 => {
                        for k in 0..D {
                            let e = xa[k] - ya[k];
                            acc += e * e;
                        }
                    }
                    _ => {
                        for (a, b) in x.iter().zip(y) {
                            let e = a - b;
                            acc += e * e;
                        }
                    }
                }
                if absolute {
                    acc.sqrt()
                } else {
                    acc
                }
            }
        };
        let max_back = self.opts.max_len.saturating_sub(1);
        let band = self.opts.band;
        let admissible = |s: usize, i: usize| -> bool {
            let back = t - s;
            back <= max_back && band.is_none_or(|r| back.abs_diff(i) <= r)
        };
        let tpl = &self.template[..m * dims];
        // The local costs of the column first (independent of the
        // recurrence's chain): the squared cost from the channel-major
        // template, many rows at once, with the same operations per cell
        // (x − y squared, summed from 0.0 over the channels in order).
        if absolute {
            for (o, yi) in self.cost[..m].iter_mut().zip(tpl.chunks_exact(dims)) {
                *o = cost(yi);
            }
        } else {
            crate::simd::dispatch(
                self.level,
                ColumnCosts {
                    x,
                    template_t: &self.template_t,
                    stride: self.stride,
                    out: &mut self.cost,
                },
            );
        }
        let cs = &self.cost[..m];
        // i = 0: a fresh start at t always beats extending an older start.
        let (mut v0, mut s0) = (cs[0], t);
        self.dn[0] = v0;
        self.sn[0] = t;
        let (d, s) = (&self.d[..m], &self.s[..m]);
        let (dn, sn) = (&mut self.dn[1..m], &mut self.sn[1..m]);
        for (i, ((((&ci, (&v1, &v2)), (&s1, &s2)), o), so)) in cs[1..]
            .iter()
            .zip(d.iter().zip(&d[1..]))
            .zip(s.iter().zip(&s[1..]))
            .zip(dn.iter_mut())
            .zip(sn.iter_mut())
            .enumerate()
        {
            let i = i + 1;
            // Order of ties: d(t, i−1), d(t−1, i−1), d(t−1, i); selects,
            // not branches (the comparisons are data-dependent). The first
            // of the two cells of column t − 1 is chosen before d(t, i−1)
            // is known, so that the chain from cell to cell is one compare
            // and one add: the first minimum of (v1, v2), then of v0 and
            // it, is the first minimum of (v0, v1, v2).
            let c12 = v2 < v1;
            let (b12, s12) = (if c12 { v2 } else { v1 }, if c12 { s2 } else { s1 });
            let c0 = b12 < v0;
            let (mut best, mut start) = (if c0 { b12 } else { v0 }, if c0 { s12 } else { s0 });
            if best.is_finite() && !admissible(start, i) {
                // The best predecessor leaves the band or is too old: take
                // the best admissible one.
                best = f64::INFINITY;
                start = t;
                for (v, s) in [(v0, s0), (v1, s1), (v2, s2)] {
                    if v < best && admissible(s, i) {
                        best = v;
                        start = s;
                    }
                }
            }
            v0 = ci + best;
            s0 = start;
            *o = v0;
            *so = start;
        }
    }

    /// The paper's reporting rule after column `t` (module docs), then the
    /// step to `t + 1`.
    fn confirm(&mut self) -> Option<Match> {
        let m = self.d.len();
        let t = self.t;
        let mut out = None;
        if let Some(b) = self.best {
            // Paths starting after `cut` are disjoint from the candidate.
            let cut = (b.end + 1).saturating_sub(self.overlap).max(b.start + 1) - 1;
            let done = self
                .dn
                .iter()
                .zip(&self.sn)
                .all(|(&d, &s)| d >= b.distance || s > cut);
            if done {
                out = Some(b);
                self.best = None;
                for (d, &s) in self.dn.iter_mut().zip(&self.sn) {
                    if s <= cut {
                        *d = f64::INFINITY;
                    }
                }
            }
        }
        let (dm, sm) = (self.dn[m - 1], self.sn[m - 1]);
        let len = t - sm + 1;
        if len >= self.opts.min_len && len <= self.opts.max_len {
            self.lowest = self.lowest.min(dm);
            if dm <= self.opts.threshold && self.best.is_none_or(|b| dm < b.distance) {
                self.best = Some(Match {
                    start: sm,
                    end: t,
                    distance: dm,
                });
            }
        }
        std::mem::swap(&mut self.d, &mut self.dn);
        std::mem::swap(&mut self.s, &mut self.sn);
        self.t += 1;
        out
    }

    /// Ends the stream: the pending candidate, if any.
    pub fn finish(&mut self) -> Option<Match> {
        self.best.take()
    }
}

/// The squared local costs `c(t, i) = Σ_k (x_k − y_{i,k})²` of one column
/// for every template row `i` at once (the channel-major template, one
/// vector of rows per step), with the same operations per cell as the
/// one-cell form: the sum from 0.0 over the channels in order from 0, each
/// term `(x_k − y_{i,k})²` (the padding rows past `m` get a cost too,
/// never read).
struct ColumnCosts<'a> {
    x: &'a [f64],
    template_t: &'a [f64],
    stride: usize,
    out: &'a mut [f64],
}

impl pulp::WithSimd for ColumnCosts<'_> {
    type Output = ();
    #[inline(always)]
    fn with_simd<S: pulp::Simd>(self, s: S) {
        let ColumnCosts {
            x,
            template_t,
            stride,
            out,
        } = self;
        let (ov, ot) = S::as_mut_simd_f64s(&mut out[..stride]);
        let zero = s.splat_f64s(0.0);
        ov.iter_mut().for_each(|o| *o = zero);
        ot.iter_mut().for_each(|o| *o = 0.0);
        for (k, &xk) in x.iter().enumerate() {
            let (tv, tt) = S::as_simd_f64s(&template_t[k * stride..(k + 1) * stride]);
            let xv = s.splat_f64s(xk);
            for (o, &y) in ov.iter_mut().zip(tv) {
                let e = s.sub_f64s(xv, y);
                *o = s.add_f64s(*o, s.mul_f64s(e, e));
            }
            for (o, &y) in ot.iter_mut().zip(tt) {
                let e = xk - y;
                *o += e * e;
            }
        }
    }
}

/// Every match of `template` in `stream` (both m × d / n × d with the same
/// d), in time order.
pub fn search(
    stream: Series<'_>,
    template: Series<'_>,
    opts: &SpringOptions,
) -> Result<Vec<Match>, DtwError> {
    if stream.dims() != template.dims() {
        return Err(DtwError::Dims(stream.dims(), template.dims()));
    }
    let mut sp = Spring::new(template, *opts);
    let mut out = Vec::new();
    for t in 0..stream.len() {
        if let Some(m) = sp.push(stream.sample(t)) {
            out.push(m);
        }
    }
    out.extend(sp.finish());
    Ok(out)
}

#[cfg(test)]
mod tests {
    use super::*;
    use crate::dtw::{distance, Options};

    fn opts(threshold: f64) -> SpringOptions {
        SpringOptions {
            threshold,
            cost: Cost::Squared,
            band: None,
            min_len: 1,
            max_len: usize::MAX,
        }
    }

    #[test]
    fn finds_exact_copies_with_zero_distance() {
        let tpl = [0.0, 1.0, 3.0, 1.0, 0.0];
        let mut stream = vec![5.0; 4];
        stream.extend_from_slice(&tpl);
        stream.extend_from_slice(&[5.0; 6]);
        stream.extend_from_slice(&[0.0, 1.0, 1.0, 3.0, 3.0, 1.0, 0.0]); // warped copy
        stream.extend_from_slice(&[5.0; 3]);
        let s = Series::new(&stream, 1).unwrap();
        let t = Series::new(&tpl, 1).unwrap();
        let found = search(s, t, &opts(0.5)).unwrap();
        assert_eq!(found.len(), 2, "{found:?}");
        assert_eq!((found[0].start, found[0].end), (4, 8));
        assert_eq!(found[0].distance, 0.0);
        assert_eq!((found[1].start, found[1].end), (15, 21));
        assert_eq!(found[1].distance, 0.0);
    }

    #[test]
    fn match_distance_is_the_best_subsequence_dtw() {
        // Brute force: min over all subsequences of the DTW distance
        // equals SPRING's d for the single best match.
        let stream = [0.3, -0.2, 1.1, 2.2, 0.9, 0.1, 0.4, 2.5, 2.0, 0.2, -0.1];
        let tpl = [0.0, 1.0, 2.0, 1.0, 0.0];
        let mut best = f64::INFINITY;
        for a in 0..stream.len() {
            for b in a..stream.len() {
                let d = distance(&stream[a..=b], &tpl, &Options::raw(Cost::Squared)).unwrap();
                best = best.min(d);
            }
        }
        let s = Series::new(&stream, 1).unwrap();
        let t = Series::new(&tpl, 1).unwrap();
        let found = search(s, t, &opts(f64::INFINITY)).unwrap();
        let lowest = found
            .iter()
            .map(|m| m.distance)
            .fold(f64::INFINITY, f64::min);
        assert!((lowest - best).abs() < 1e-12, "{lowest} vs {best}");
    }

    #[test]
    fn column_costs_are_the_one_cell_costs_bit_for_bit() {
        // Every instruction set, channel counts 1…7, template lengths that
        // are and are not multiples of the vector width.
        for level in crate::simd::Level::available() {
            for dims in 1..=7usize {
                for m in [1usize, 3, 8, 13, 43] {
                    let tpl: Vec<f64> = (0..m * dims)
                        .map(|v| ((v * 7 + 3) as f64 * 0.61).sin() * 2.3)
                        .collect();
                    let x: Vec<f64> = (0..dims).map(|k| (k as f64 * 1.7).cos() / 3.0).collect();
                    let mut sp = Spring::new(Series::new(&tpl, dims).unwrap(), opts(1.0));
                    sp.level = level;
                    crate::simd::dispatch(
                        level,
                        ColumnCosts {
                            x: &x,
                            template_t: &sp.template_t,
                            stride: sp.stride,
                            out: &mut sp.cost,
                        },
                    );
                    for i in 0..m {
                        let mut want = 0.0;
                        for k in 0..dims {
                            let e = x[k] - tpl[i * dims + k];
                            want += e * e;
                        }
                        assert_eq!(
                            sp.cost[i].to_bits(),
                            want.to_bits(),
                            "{level:?} dims {dims} m {m} row {i}"
                        );
                    }
                }
            }
        }
    }

    #[test]
    fn threshold_and_length_reject() {
        let tpl = [0.0, 2.0, 0.0];
        let stream = [
            9.0, 9.0, 0.0, 2.0, 0.0, 9.0, 0.0, 2.0, 2.0, 2.0, 2.0, 2.0, 0.0, 9.0,
        ];
        let s = Series::new(&stream, 1).unwrap();
        let t = Series::new(&tpl, 1).unwrap();
        assert!(search(s, t, &opts(-1.0)).unwrap().is_empty());
        let mut o = opts(0.5);
        assert_eq!(search(s, t, &o).unwrap().len(), 2);
        o.max_len = 4; // the stretched copy (7 samples) is too long
        let f = search(s, t, &o).unwrap();
        assert_eq!(f.len(), 1);
        assert_eq!((f[0].start, f[0].end), (2, 4));
        o.max_len = usize::MAX;
        o.band = Some(1); // stretching by 4 leaves the band
        assert_eq!(search(s, t, &o).unwrap().len(), 1);
    }
}
