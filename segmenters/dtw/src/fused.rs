//! The unbanded univariate DTW distance on AVX2 by sweeps over groups of
//! [`T`] consecutive anti-diagonals (issue 21).
//!
//! The one-diagonal wavefront of [`crate::dtw`] reads five vectors (x, y
//! and the three predecessors) and writes one per four cells, so it is
//! bound by loads. A sweep here runs down the rows once for the
//! diagonals `k … k + T − 1`: the four rows `i … i + 3` of diagonal
//! `k + t` are computed from diagonal `k + t − 1` in registers and from
//! its copy shifted by one row (the previous block's last lane shifted in,
//! two shuffles), so `x`, `D_{k−2}` and `D_{k−1}` are loaded once per
//! group and only the group's last two diagonals are stored: 8 loads and
//! 2 stores per 16 cells instead of 20 and 4.
//!
//! # The same result
//! Each cell is `c(x_i, y_j) + min(min(D(i−1, j−1), D(i−1, j)), D(i, j−1))`
//! with the same operands and operations as in [`crate::dtw`]
//! (`vminpd` is `if a < b { a } else { b }` per lane, `vsubpd`/`vmulpd`/
//! `vaddpd` round per lane as the scalar instructions, `|·|` clears the
//! sign bit), so the distance is bit-identical on every level
//! (tests/levels.rs). A sweep covers the union of its diagonals' rows,
//! rounded up to whole vectors; cells outside the matrix read `y` padded
//! with +∞ and come out +∞ (x is finite: no ∞ − ∞), which is the
//! recurrence's boundary; rows past `n − 1` are never read by a cell of
//! the matrix.

use crate::dtw::{band_limits, Options, Series};
#[cfg(target_arch = "x86_64")]
use crate::dtw::{finish, Cost};
use crate::simd::Level;

/// Anti-diagonals per sweep.
#[cfg(target_arch = "x86_64")]
const T: usize = 4;
/// Lanes of f64 per AVX2 vector.
#[cfg(target_arch = "x86_64")]
const W: usize = 4;

/// The distance by the fused AVX2 kernel when it applies: one channel, no
/// effective band, a `level` of AVX2 (or AVX-512 on a CPU without it) and
/// a CPU with AVX2. `None`: use the one-diagonal kernels.
pub(crate) fn distance(level: Level, x: Series<'_>, y: Series<'_>, opts: &Options) -> Option<f64> {
    let (x, y) = if x.len() <= y.len() { (x, y) } else { (y, x) };
    let (n, m) = (x.len(), y.len());
    let (below, above) = band_limits(n, m, opts.band);
    if x.dims() != 1 || below + 1 < n || above + 1 < m || level == Level::Baseline {
        return None;
    }
    #[cfg(target_arch = "x86_64")]
    {
        if level == Level::Avx512 && pulp::x86::V4::try_new().is_some() {
            return None;
        }
        let simd = pulp::x86::V3::try_new()?;
        let d = pulp::Simd::vectorize(
            simd,
            Op {
                simd,
                x: x.data(),
                y: y.data(),
                abs: opts.cost == Cost::Absolute,
            },
        );
        Some(finish(d, opts))
    }
    #[cfg(not(target_arch = "x86_64"))]
    {
        None
    }
}

#[cfg(target_arch = "x86_64")]
use pulp::x86::V3;
#[cfg(target_arch = "x86_64")]
use std::arch::x86_64::__m256d;

/// The kernel as an operation run with AVX2 enabled.
#[cfg(target_arch = "x86_64")]
struct Op<'a> {
    simd: V3,
    x: &'a [f64],
    y: &'a [f64],
    abs: bool,
}

#[cfg(target_arch = "x86_64")]
impl pulp::WithSimd for Op<'_> {
    type Output = f64;
    #[inline(always)]
    fn with_simd<S: pulp::Simd>(self, _: S) -> f64 {
        if self.abs {
            raw(self.simd, self.x, self.y, Cell::<true>)
        } else {
            raw(self.simd, self.x, self.y, Cell::<false>)
        }
    }
}

/// The local cost: `|x − y|` (`ABS`) or `(x − y)²`.
#[cfg(target_arch = "x86_64")]
#[derive(Clone, Copy)]
struct Cell<const ABS: bool>;

#[cfg(target_arch = "x86_64")]
impl<const ABS: bool> Cell<ABS> {
    #[inline(always)]
    fn cost(self, s: V3, x: __m256d, y: __m256d) -> __m256d {
        let d = s.avx._mm256_sub_pd(x, y);
        if ABS {
            s.avx._mm256_andnot_pd(s.avx._mm256_set1_pd(-0.0), d)
        } else {
            s.avx._mm256_mul_pd(d, d)
        }
    }
}

#[cfg(target_arch = "x86_64")]
#[inline(always)]
fn load(s: &[f64], i: usize) -> __m256d {
    let a: [f64; W] = s[i..i + W].try_into().unwrap();
    pulp::bytemuck::cast(a)
}

#[cfg(target_arch = "x86_64")]
#[inline(always)]
fn store(s: &mut [f64], i: usize, v: __m256d) {
    let a: [f64; W] = pulp::bytemuck::cast(v);
    s[i..i + W].copy_from_slice(&a);
}

/// `[p₃, v₀, v₁, v₂]`: the rows one above those of `v`, `p` the block
/// above.
#[cfg(target_arch = "x86_64")]
#[inline(always)]
fn shift_in(s: V3, p: __m256d, v: __m256d) -> __m256d {
    let t = s.avx._mm256_permute2f128_pd::<0x21>(p, v); // [p₂, p₃, v₀, v₁]
    s.avx._mm256_shuffle_pd::<0b0101>(t, v)
}

/// `D(n − 1, m − 1)` (no root), `x` the shorter series.
#[cfg(target_arch = "x86_64")]
#[inline(always)]
fn raw<const ABS: bool>(s: V3, x: &[f64], y: &[f64], cell: Cell<ABS>) -> f64 {
    let (n, m) = (x.len(), y.len());
    let inf = f64::INFINITY;
    let pad = T + W;
    // y reversed (y[j] at pad + m − 1 − j), +∞ around it.
    let mut yp = vec![inf; m + 2 * pad];
    for (o, &v) in yp[pad..pad + m].iter_mut().zip(y.iter().rev()) {
        *o = v;
    }
    let mut xp = vec![0.0; n + W];
    xp[..n].copy_from_slice(x);
    // Diagonals: index i + 1 holds row i, index 0 row −1.
    let len = n + W + 2;
    let mut p2 = vec![inf; len];
    let mut p1 = vec![inf; len];
    let mut q2 = vec![inf; len];
    let mut q1 = vec![inf; len];
    p2[0] = 0.0; // D(−1, −1), on diagonal −2
    let g = Sweep {
        s,
        xp: &xp,
        yp: &yp,
        pad,
        n,
        m,
        cell,
    };
    let diags = n + m - 1;
    let mut k = 0;
    while k < diags {
        let t = (diags - k).min(T);
        match t {
            4 => g.run::<4>(k, &p2, &p1, &mut q2, &mut q1),
            3 => g.run::<3>(k, &p2, &p1, &mut q2, &mut q1),
            2 => g.run::<2>(k, &p2, &p1, &mut q2, &mut q1),
            _ => g.run::<1>(k, &p2, &p1, &mut q2, &mut q1),
        }
        if t >= 2 {
            std::mem::swap(&mut p2, &mut q2);
            std::mem::swap(&mut p1, &mut q1);
        } else {
            // One diagonal: the old D_{k−1} becomes D_{k−2}.
            std::mem::swap(&mut p2, &mut p1);
            std::mem::swap(&mut p1, &mut q1);
        }
        // Row −1 is +∞ on every later diagonal.
        q2[0] = inf;
        q1[0] = inf;
        k += t;
    }
    p1[n]
}

/// The inputs of the sweeps of one distance.
#[cfg(target_arch = "x86_64")]
struct Sweep<'a, const ABS: bool> {
    s: V3,
    xp: &'a [f64],
    yp: &'a [f64],
    pad: usize,
    n: usize,
    m: usize,
    cell: Cell<ABS>,
}

#[cfg(target_arch = "x86_64")]
impl<const ABS: bool> Sweep<'_, ABS> {
    /// Diagonals `k … k + G − 1` from `D_{k−2}` (`p2`) and `D_{k−1}`
    /// (`p1`); stores `D_{k+G−2}` in `q2` (G ≥ 2) and `D_{k+G−1}` in `q1`.
    #[inline(always)]
    fn run<const G: usize>(
        &self,
        k: usize,
        p2: &[f64],
        p1: &[f64],
        q2: &mut [f64],
        q1: &mut [f64],
    ) {
        let s = self.s;
        let lo = k.saturating_sub(self.m - 1);
        let hi = (self.n - 1).min(k + G - 1);
        let blocks = (hi + 1 - lo).div_ceil(W);
        // yp index of diagonal k + t at row i: pad + m − 1 − k − t + i.
        let ybase = self.pad + self.m - 1 + lo - k;
        let inf = s.avx._mm256_set1_pd(f64::INFINITY);
        let mut prev = [inf; G];
        let cells = blocks * W;
        // The block b of every input and output, one bounds check each:
        // rows lo + bW … of x, D_{k−2} (row − 1), D_{k−1} (rows − 1 and 0,
        // W + 1 values), the outputs, and the T − 1 + W values of y that
        // the diagonals k + T − 1 … k read.
        let xs = self.xp[lo..lo + cells].chunks_exact(W);
        let a2 = p2[lo..lo + cells].chunks_exact(W);
        let o1 = q1[lo + 1..lo + 1 + cells].chunks_exact_mut(W);
        let o2 = q2[lo + 1..lo + 1 + cells].chunks_exact_mut(W);
        let p1 = &p1[lo..lo + cells + 1];
        let yw = &self.yp[ybase + 1 - T..ybase + cells];
        for (b, (((xv, a0), o1), o2)) in xs.zip(a2).zip(o1).zip(o2).enumerate() {
            let i = b * W;
            let xv = load(xv, 0);
            let a0 = load(a0, 0);
            let pw: &[f64; W + 1] = p1[i..i + W + 1].try_into().unwrap();
            let b0 = load(pw, 0);
            let c0 = load(pw, 1);
            let yb: &[f64; W + T - 1] = yw[i..i + W + T - 1].try_into().unwrap();
            let mut v = [inf; G];
            let mut sh = [inf; G];
            for t in 0..G {
                let yv = load(yb, T - 1 - t);
                let (a, bb, c) = match t {
                    0 => (a0, b0, c0),
                    1 => (b0, sh[0], v[0]),
                    _ => (sh[t - 2], sh[t - 1], v[t - 1]),
                };
                let best = s.avx._mm256_min_pd(s.avx._mm256_min_pd(a, bb), c);
                v[t] = s.avx._mm256_add_pd(self.cell.cost(s, xv, yv), best);
                if t + 1 < G {
                    sh[t] = shift_in(s, prev[t], v[t]);
                }
            }
            store(o1, 0, v[G - 1]);
            if G >= 2 {
                store(o2, 0, v[G - 2]);
            }
            prev = v;
        }
    }
}
