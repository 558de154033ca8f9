//! Subsequence DTW inside a corridor: the full-rate refinement of a match
//! found on a decimated clock (coarse to fine, as FastDTW's projection,
//! Salvador and Chan, "FastDTW: toward accurate dynamic time warping in
//! linear time and space", Intelligent Data Analysis 2007, §3.2).
//!
//! Template `y_0 … y_{m−1}` and stream `x` (both row-major, `d` values per
//! sample); row `i` of the cost matrix may only use stream columns
//! `lo_i ≤ j ≤ hi_i` (the corridor, `lo` and `hi` non-decreasing). The
//! match may start at any column of row 0 and end at any column of row
//! `m − 1` (subsequence DTW, open begin and end):
//! ```text
//! D(0, j) = c(0, j)                                       (a fresh start)
//! D(i, j) = c(i, j) + min( D(i−1, j−1), D(i−1, j), D(i, j−1) )
//! result  = min_j D(m−1, j)
//! ```
//! with `c(i, j) = ‖x_j − y_i‖²` and +∞ outside the corridor, ties in the
//! order diagonal, up, left (as [`crate::dtw`]). Work and memory
//! `O(Σ_i (hi_i − lo_i + 1))`; the buffers of a [`Corridor`] are reused from
//! call to call (no allocation once they have grown).

/// Reusable buffers of a corridor match.
#[derive(Debug, Clone, Default)]
pub struct Corridor {
    lo: Vec<usize>,
    hi: Vec<usize>,
    off: Vec<usize>,
    acc: Vec<f64>,
    back: Vec<u8>,
    /// The stream's corridor columns `lo_0 …` in groups of 4, each group
    /// channel-major (`xt[4 d g + 4 c + l]`: channel `c` of column
    /// `lo_0 + 4 g + l`), for the row costs.
    xt: Vec<f64>,
    /// The local costs of one row's column groups (`c(i, lo_i + k)` at
    /// `(lo_i − lo_0) mod 4 + k`).
    cst: Vec<f64>,
    /// The instruction-set level of the fill (`None`: the best the CPU
    /// has; the tests force each).
    level: Option<crate::simd::Level>,
    /// The last path, `(template index, stream index)` from start to end.
    pub path: Vec<(usize, usize)>,
}

/// The result of [`Corridor::matched`].
#[derive(Debug, Clone, Copy, PartialEq)]
pub struct CorridorMatch {
    /// First stream sample of the match.
    pub start: usize,
    /// Last stream sample of the match (inclusive).
    pub end: usize,
    /// Accumulated squared cost along the path.
    pub distance: f64,
}

impl Corridor {
    /// An empty workspace.
    pub fn new() -> Self {
        Self::default()
    }

    /// Sets the corridor from a coarse path `(I, J)` between a template and
    /// a stream both decimated by `q` (coarse sample `K` stands for the
    /// full-rate samples `K q … K q + q − 1`), shifted by `shift` stream
    /// columns, widened by `radius` full-rate samples on each side and
    /// clamped to the `m` template rows and `n` stream columns. `q = 1`
    /// projects a full-rate path (a corridor of `radius` around it).
    pub fn project(
        &mut self,
        coarse: &[(usize, usize)],
        q: usize,
        shift: usize,
        radius: usize,
        m: usize,
        n: usize,
    ) {
        self.lo.clear();
        self.hi.clear();
        self.lo.resize(m, usize::MAX);
        self.hi.resize(m, 0);
        for &(ci, cj) in coarse {
            let (r0, r1) = (ci * q, ((ci + 1) * q).min(m));
            let c0 = cj * q + shift;
            let c1 = c0 + q - 1;
            for r in r0..r1 {
                self.lo[r] = self.lo[r].min(c0);
                self.hi[r] = self.hi[r].max(c1);
            }
        }
        // Rows the coarse path did not reach (a template longer than its
        // coarse blocks): inherit the previous row.
        for r in 0..m {
            if self.lo[r] == usize::MAX {
                let (a, b) = if r > 0 {
                    (self.lo[r - 1], self.hi[r - 1])
                } else {
                    (0, 0)
                };
                self.lo[r] = a;
                self.hi[r] = b;
            }
        }
        // Widen, keep monotone, clamp.
        let last = n.saturating_sub(1);
        for r in 0..m {
            self.lo[r] = self.lo[r].saturating_sub(radius).min(last);
            self.hi[r] = (self.hi[r] + radius).min(last);
        }
        for r in 1..m {
            self.lo[r] = self.lo[r].max(self.lo[r - 1]);
        }
        for r in (0..m.saturating_sub(1)).rev() {
            self.hi[r] = self.hi[r].min(self.hi[r + 1]);
        }
        for r in 0..m {
            if self.hi[r] < self.lo[r] {
                self.hi[r] = self.lo[r];
            }
        }
    }

    /// The best subsequence match of template `y` (m × d) in stream `x`
    /// (n × d) within the corridor set by [`Corridor::project`] for the
    /// same `m` and `n`; the path is left in [`Corridor::path`]. `None`
    /// when no path exists inside the corridor.
    pub fn matched(&mut self, x: &[f64], y: &[f64], d: usize) -> Option<CorridorMatch> {
        self.run(x, y, d, false)
    }

    /// Like [`Corridor::matched`] but with both ends pinned: the path runs
    /// from `(0, 0)` to `(m − 1, n − 1)` (plain DTW inside the corridor).
    /// `None` when the corridor does not hold both corners.
    pub fn pinned(&mut self, x: &[f64], y: &[f64], d: usize) -> Option<CorridorMatch> {
        self.run(x, y, d, true)
    }

    fn run(&mut self, x: &[f64], y: &[f64], d: usize, pinned: bool) -> Option<CorridorMatch> {
        let m = y.len() / d;
        let n = x.len() / d;
        if m == 0 || n == 0 || self.lo.len() != m || self.hi[m - 1] >= n {
            return None;
        }
        if pinned && (self.lo[0] != 0 || self.hi[m - 1] != n - 1) {
            return None;
        }
        self.off.clear();
        let mut total = 0;
        // Row r is stored over columns lo_r ..= max(hi_r, hi_{r+1}) (=
        // hi_{r+1}: hi is non-decreasing): the fill sets the columns past
        // hi_r to +∞ before row r + 1 reads them, so that row r + 1 reads
        // its `up` and `diag` without a test for the end of row r.
        for r in 0..m {
            self.off.push(total);
            total += self.hi[(r + 1).min(m - 1)] + 1 - self.lo[r];
        }
        // Every cell of the corridor is written by the fill (no need to
        // reset the buffers from the last call, only to grow them).
        if self.acc.len() < total {
            self.acc.resize(total, f64::INFINITY);
            self.back.resize(total, 0);
        }
        // The corridor's stream columns lo_0 ..= hi_{m−1} in groups of 4
        // consecutive columns, each group channel-major (`xt[4 d g + 4 c +
        // l]`: channel c of column lo_0 + 4 g + l), so that every row's
        // costs are computed in whole groups.
        let (base, wt) = (self.lo[0], self.hi[m - 1] + 1 - self.lo[0]);
        let groups = wt.div_ceil(4);
        if self.xt.len() < groups * 4 * d {
            self.xt.resize(groups * 4 * d, 0.0);
        }
        let wmax = (0..m)
            .map(|r| self.hi[r] + 1 - self.lo[r])
            .max()
            .unwrap_or(0);
        if self.cst.len() < wmax + 8 {
            self.cst.resize(wmax + 8, 0.0);
        }
        for (blk, xs) in self.xt[..groups * 4 * d]
            .chunks_exact_mut(4 * d)
            .zip(x[base * d..(base + wt) * d].chunks(4 * d))
        {
            for (l, xj) in xs.chunks_exact(d).enumerate() {
                for (c, &v) in xj.iter().enumerate() {
                    blk[4 * c + l] = v;
                }
            }
        }
        // The cell loops, with the channel count known to the compiler for
        // 1 … 6 channels, compiled for the best instruction set the CPU
        // has ([`crate::simd`]; the same operations on every level).
        crate::simd::dispatch(
            self.level.unwrap_or_else(crate::simd::Level::best),
            FillOp {
                c: self,
                y,
                d,
                pinned,
            },
        );
        let (lo, hi, off) = (self.lo[m - 1], self.hi[m - 1], self.off[m - 1]);
        let (end, distance) = if pinned {
            (hi, self.acc[off + hi - lo])
        } else {
            (lo..=hi)
                .map(|j| (j, self.acc[off + j - lo]))
                .min_by(|a, b| a.1.total_cmp(&b.1))?
        };
        if !distance.is_finite() {
            return None;
        }
        self.path.clear();
        let (mut i, mut j) = (m - 1, end);
        // The steps from the direction codes by table, not by branches
        // (the codes along a path are not predictable): 1 diagonal, 2 up,
        // 3 left; 0 ends the path.
        const DI: [usize; 4] = [0, 1, 1, 0];
        const DJ: [usize; 4] = [0, 1, 0, 1];
        loop {
            self.path.push((i, j));
            let code = usize::from(self.back[self.off[i] + j - self.lo[i]] & 3);
            if code == 0 {
                break;
            }
            i -= DI[code];
            j -= DJ[code];
        }
        self.path.reverse();
        Some(CorridorMatch {
            start: j,
            end,
            distance,
        })
    }
}

/// [`Corridor::fill`] as an operation for [`crate::simd::dispatch`].
struct FillOp<'a> {
    c: &'a mut Corridor,
    y: &'a [f64],
    d: usize,
    pinned: bool,
}

impl pulp::WithSimd for FillOp<'_> {
    type Output = ();
    #[inline(always)]
    fn with_simd<S: pulp::Simd>(self, s: S) {
        let FillOp { c, y, d, pinned } = self;
        match d {
            1 => c.fill(s, y, pinned, Fixed::<1>),
            2 => c.fill(s, y, pinned, Fixed::<2>),
            3 => c.fill(s, y, pinned, Fixed::<3>),
            4 => c.fill(s, y, pinned, Fixed::<4>),
            5 => c.fill(s, y, pinned, Fixed::<5>),
            6 => c.fill(s, y, pinned, Fixed::<6>),
            _ => c.fill(s, y, pinned, Any(d)),
        }
    }
}

/// The number of channels of a corridor match, fixed at compile time
/// ([`Fixed`]) or not ([`Any`]).
trait Dims: Copy {
    /// Channels per sample.
    fn d(self) -> usize;
    /// `‖a − b‖²` summed over the channels in order from 0 (`a`: stream
    /// sample, `b`: template sample).
    #[cfg(test)]
    #[inline(always)]
    fn cost(self, a: &[f64], b: &[f64]) -> f64 {
        let mut c = 0.0;
        for (u, v) in a[..self.d()].iter().zip(&b[..self.d()]) {
            let e = u - v;
            c += e * e;
        }
        c
    }
    /// The local costs of template sample `yi` against the stream column
    /// groups `g0 …` of `xt` (4 columns per group, channel-major inside:
    /// channel `c` of the group's column `l` at `4 d g + 4 c + l`):
    /// `out[4 (g − g0) + l] = Σ_c (x_c − yi[c])²`, summed from 0.0 over
    /// the channels in order (the same operations as the one-cell
    /// `‖a − b‖²`, so the same bits). `out.len()` is a multiple of 4.
    ///
    /// With 4 lanes of f64 (AVX2) a group is one vector per channel; other
    /// lane counts take the same operations on arrays of 4 (left to the
    /// compiler). Lane by lane the same IEEE operations either way.
    #[inline(always)]
    fn row_costs<S: pulp::Simd>(self, s: S, xt: &[f64], g0: usize, yi: &[f64], out: &mut [f64]) {
        let d = self.d();
        let yi = &yi[..d];
        let groups = out
            .chunks_exact_mut(4)
            .zip(xt[g0 * 4 * d..].chunks_exact(4 * d));
        if S::F64_LANES == 4 {
            for (o, blk) in groups {
                let mut acc = s.splat_f64s(0.0);
                for (c, &v) in yi.iter().enumerate() {
                    let (xv, _) = S::as_simd_f64s(&blk[4 * c..4 * c + 4]);
                    let e = s.sub_f64s(xv[0], s.splat_f64s(v));
                    acc = s.add_f64s(acc, s.mul_f64s(e, e));
                }
                let (ov, _) = S::as_mut_simd_f64s(o);
                ov[0] = acc;
            }
        } else {
            for (o, blk) in groups {
                let mut acc = [0.0f64; 4];
                for (c, &v) in yi.iter().enumerate() {
                    let x4 = &blk[4 * c..4 * c + 4];
                    for l in 0..4 {
                        let e = x4[l] - v;
                        acc[l] += e * e;
                    }
                }
                o.copy_from_slice(&acc);
            }
        }
    }
}

#[derive(Clone, Copy)]
struct Fixed<const D: usize>;

impl<const D: usize> Dims for Fixed<D> {
    #[inline(always)]
    fn d(self) -> usize {
        D
    }
}

#[derive(Clone, Copy)]
struct Any(usize);

impl Dims for Any {
    #[inline(always)]
    fn d(self) -> usize {
        self.0
    }
}

/// One cell: `c + min(diag, up, left)` with the ties diagonal, up, left,
/// and the direction code (1 diagonal, 2 up, 3 left), without branches.
/// All three +∞: +∞ (the direction is then never followed).
#[inline(always)]
fn step(left: f64, diag: f64, up: f64, c: f64) -> (f64, u8) {
    let u = up < diag;
    let b1 = if u { up } else { diag };
    let d1 = 1 + u8::from(u);
    let l = left < b1;
    let best = if l { left } else { b1 };
    (c + best, if l { 3 } else { d1 })
}

impl Corridor {
    /// The accumulated costs and directions of every corridor cell
    /// (buffers sized by [`Corridor::run`]). Each row's local costs are
    /// computed first, four columns at a time from the channel-major copy
    /// `xt` ([`Dims::row_costs`]), then the chain reads them.
    #[inline(always)]
    fn fill<S: pulp::Simd, K: Dims>(&mut self, s: S, y: &[f64], pinned: bool, k: K) {
        let d = k.d();
        let m = y.len() / d;
        let inf = f64::INFINITY;
        let lo0 = self.lo[0];
        let xt = &self.xt[..];
        {
            let w = self.hi[0] + 1 - lo0;
            let cst = &mut self.cst[..w.div_ceil(4) * 4];
            k.row_costs(s, xt, 0, &y[..d], cst);
            let (acc, back) = (&mut self.acc[..w], &mut self.back[..w]);
            for j in 0..w {
                let c = cst[j];
                if pinned && j > 0 {
                    acc[j] = acc[j - 1] + c;
                    back[j] = 3;
                } else {
                    acc[j] = c;
                    back[j] = 0;
                }
            }
        }
        for i in 1..m {
            let (plo, phi, poff) = (self.lo[i - 1], self.hi[i - 1], self.off[i - 1]);
            let (lo, hi, off) = (self.lo[i], self.hi[i], self.off[i]);
            let yi = &y[i * d..(i + 1) * d];
            let w = hi + 1 - lo;
            // Groups (lo − lo_0) / 4 ..= (hi − lo_0) / 4; column lo at
            // `ofs` of the first.
            let (g0, ofs) = ((lo - lo0) / 4, (lo - lo0) % 4);
            let cst = &mut self.cst[..(ofs + w).div_ceil(4) * 4];
            k.row_costs(s, xt, g0, yi, cst);
            let cst = &cst[ofs..ofs + w];
            let (before, cur) = self.acc.split_at_mut(off);
            // Row i − 1 holds columns plo..=phi (plo ≤ lo, phi ≤ hi) and
            // is stored up to column hi: +∞ past phi. `up` (column j) and
            // `diag` (column j − 1) are read from it, +∞ before plo.
            let stored = &mut before[poff..poff + hi + 1 - plo];
            stored[phi + 1 - plo..].fill(inf);
            let stored = &*stored;
            let diag0 = if lo > plo { stored[lo - 1 - plo] } else { inf };
            let prev = &stored[lo - plo..];
            let cur = &mut cur[..w];
            let back = &mut self.back[off..off + w];
            // Column lo, then lo + 1 ..= hi.
            let (v, dir) = step(inf, diag0, prev[0], cst[0]);
            cur[0] = v;
            back[0] = dir;
            let mut left = v;
            for ((((o, bv), &c), &u), &dg) in cur[1..]
                .iter_mut()
                .zip(back[1..].iter_mut())
                .zip(&cst[1..])
                .zip(&prev[1..])
                .zip(prev)
            {
                let (v, dir) = step(left, dg, u, c);
                *o = v;
                *bv = dir;
                left = v;
            }
        }
    }
}

#[cfg(test)]
impl Corridor {
    /// The fill as it was before the row costs (every cell's cost on
    /// the chain, from the row-major stream): the reference of
    /// `tests::the_row_costs_change_no_bit`.
    fn fill_reference<K: Dims>(&mut self, x: &[f64], y: &[f64], pinned: bool, k: K) {
        let d = k.d();
        let m = y.len() / d;
        let inf = f64::INFINITY;
        let lo0 = self.lo[0];
        let y0 = &y[..d];
        for j in lo0..=self.hi[0] {
            let c = k.cost(&x[j * d..(j + 1) * d], y0);
            if pinned && j > lo0 {
                self.acc[j - lo0] = self.acc[j - 1 - lo0] + c;
                self.back[j - lo0] = 3;
            } else {
                self.acc[j - lo0] = c;
                self.back[j - lo0] = 0;
            }
        }
        for i in 1..m {
            let (plo, phi, poff) = (self.lo[i - 1], self.hi[i - 1], self.off[i - 1]);
            let (lo, hi, off) = (self.lo[i], self.hi[i], self.off[i]);
            let yi = &y[i * d..(i + 1) * d];
            let (before, cur) = self.acc.split_at_mut(off);
            // Row i − 1 holds columns plo..=phi (plo ≤ lo, phi ≤ hi): `up`
            // (column j) and `diag` (column j − 1) are read from it where
            // they exist, +∞ elsewhere.
            let prev = &before[poff..poff + phi + 1 - plo];
            let cur = &mut cur[..hi + 1 - lo];
            let back = &mut self.back[off..off + hi + 1 - lo];
            let get = |j: usize| -> f64 {
                if j >= plo && j <= phi {
                    prev[j - plo]
                } else {
                    inf
                }
            };
            let xs = &x[lo * d..(hi + 1) * d];
            // Column lo, then lo + 1 ..= min(phi, hi) (both `up` and
            // `diag` in row i − 1), then the rest.
            let diag0 = if lo > 0 { get(lo - 1) } else { inf };
            let (v, dir) = step(inf, diag0, get(lo), k.cost(&xs[..d], yi));
            cur[0] = v;
            back[0] = dir;
            let mut left = v;
            let mid = phi.min(hi);
            if mid > lo {
                let w = mid - lo;
                let ups = &prev[lo + 1 - plo..mid + 1 - plo];
                let diags = &prev[lo - plo..mid - plo];
                for ((((o, bv), xj), &u), &dg) in cur[1..=w]
                    .iter_mut()
                    .zip(back[1..=w].iter_mut())
                    .zip(xs[d..(w + 1) * d].chunks_exact(d))
                    .zip(ups)
                    .zip(diags)
                {
                    let (v, dir) = step(left, dg, u, k.cost(xj, yi));
                    *o = v;
                    *bv = dir;
                    left = v;
                }
            }
            for j in (mid + 1).max(lo + 1)..=hi {
                let c = k.cost(&xs[(j - lo) * d..(j - lo + 1) * d], yi);
                let (v, dir) = step(left, get(j - 1), get(j), c);
                cur[j - lo] = v;
                back[j - lo] = dir;
                left = v;
            }
        }
    }
}

#[cfg(test)]
mod tests {
    use super::*;
    use crate::dtw::{distance, Cost, Options};

    #[test]
    fn a_full_corridor_is_the_best_subsequence_dtw() {
        // With a corridor covering the whole matrix the result is the
        // brute-force minimum over all subsequences.
        let stream = [0.3, -0.2, 1.1, 2.2, 0.9, 0.1, 0.4, 2.5, 2.0, 0.2, -0.1];
        let tpl = [0.0, 1.0, 2.0, 1.0, 0.0];
        let mut best = (f64::INFINITY, 0, 0);
        for a in 0..stream.len() {
            for b in a..stream.len() {
                let d = distance(&stream[a..=b], &tpl, &Options::raw(Cost::Squared)).unwrap();
                if d < best.0 {
                    best = (d, a, b);
                }
            }
        }
        let mut c = Corridor::new();
        let n = stream.len();
        c.project(&[(0, 0), (1, n - 1)], 1, 0, n, tpl.len(), n);
        let r = c.matched(&stream, &tpl, 1).unwrap();
        assert!((r.distance - best.0).abs() < 1e-12, "{r:?} vs {best:?}");
        assert_eq!((r.start, r.end), (best.1, best.2));
        // The path runs from (0, start) to (m − 1, end), monotone and
        // continuous, and costs the distance.
        assert_eq!(c.path[0], (0, r.start));
        assert_eq!(*c.path.last().unwrap(), (tpl.len() - 1, r.end));
        let cost: f64 = c
            .path
            .iter()
            .map(|&(i, j)| (stream[j] - tpl[i]).powi(2))
            .sum();
        assert!((cost - r.distance).abs() < 1e-12);
        for w in c.path.windows(2) {
            let (di, dj) = (w[1].0 - w[0].0, w[1].1 - w[0].1);
            assert!(di <= 1 && dj <= 1 && di + dj >= 1, "{:?}", c.path);
        }
    }

    #[test]
    fn projection_keeps_the_match_in_its_corridor() {
        // A copy of the template at samples 20..29 of a stream of 40; the
        // coarse (q = 5) path of the copy finds it exactly.
        let tpl: Vec<f64> = (0..10).map(|i| (i as f64 * 0.7).sin()).collect();
        let mut stream = vec![3.0; 40];
        stream[20..30].copy_from_slice(&tpl);
        let mut c = Corridor::new();
        c.project(&[(0, 4), (1, 5)], 5, 0, 2, 10, 40);
        let r = c.matched(&stream, &tpl, 1).unwrap();
        assert_eq!((r.start, r.end, r.distance), (20, 29, 0.0));
        // A corridor that excludes the copy does not find it.
        c.project(&[(0, 0), (1, 1)], 5, 0, 0, 10, 40);
        let r = c.matched(&stream, &tpl, 1).unwrap();
        assert!(r.end <= 9 && r.distance > 1.0, "{r:?}");
    }

    #[test]
    fn the_row_costs_change_no_bit() {
        // The fill with each row's costs computed first from the
        // channel-major copy against the fill with every cell's cost on
        // the chain (`fill_reference`): the same accumulated costs and
        // directions, bit for bit, in every corridor cell, for 1–8
        // channels (1–6 with the channel count fixed at compile time),
        // open and pinned ends, corridors of every width, on every
        // instruction-set level the CPU has.
        let mut s: u64 = 0x9e37_79b9_7f4a_7c15;
        let mut rnd = move || crate::test_series::next_u64(&mut s);
        let mut c = Corridor::new();
        let mut checked = 0;
        for round in 0..400 {
            let d = 1 + (rnd() % 8) as usize;
            let m = 1 + (rnd() % 40) as usize;
            let n = 1 + (rnd() % 90) as usize;
            let val = |r: u64| (r >> 11) as f64 / (1u64 << 53) as f64 * 4.0 - 2.0;
            let x: Vec<f64> = (0..n * d).map(|_| val(rnd())).collect();
            let y: Vec<f64> = (0..m * d).map(|_| val(rnd())).collect();
            // A monotone coarse path from (0, 0) to the last coarse
            // cells, decimated by q.
            let q = 1 + (rnd() % 6) as usize;
            let (mc, nc) = (m.div_ceil(q), n.div_ceil(q));
            let mut path = vec![(0, 0)];
            let (mut i, mut j) = (0, 0);
            while i + 1 < mc || j + 1 < nc {
                match rnd() % 3 {
                    0 if i + 1 < mc && j + 1 < nc => (i, j) = (i + 1, j + 1),
                    1 if i + 1 < mc => i += 1,
                    _ if j + 1 < nc => j += 1,
                    _ => i += 1,
                }
                path.push((i, j));
            }
            let radius = (rnd() % 5) as usize;
            c.project(&path, q, 0, radius, m, n);
            let pinned = round % 2 == 1;
            let levels = crate::simd::Level::available();
            c.level = Some(levels[(round / 2) % levels.len()]);
            let got = c.run(&x, &y, d, pinned);
            let total: usize = (0..m).map(|r| c.hi[r] + 1 - c.lo[r]).sum();
            if c.hi[m - 1] >= n || (pinned && (c.lo[0] != 0 || c.hi[m - 1] != n - 1)) {
                assert!(got.is_none());
                continue;
            }
            let (acc, back) = (c.acc[..total].to_vec(), c.back[..total].to_vec());
            c.fill_reference(&x, &y, pinned, Any(d));
            for k in 0..total {
                assert_eq!(
                    acc[k].to_bits(),
                    c.acc[k].to_bits(),
                    "round {round} cell {k}"
                );
                assert_eq!(back[k], c.back[k], "round {round} cell {k}");
            }
            checked += 1;
        }
        // Most rounds reach the comparison (a pinned corridor needs
        // both corners).
        assert!(checked > 250, "{checked}");
    }
}
