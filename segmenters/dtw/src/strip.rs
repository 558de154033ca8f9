//! The unbanded univariate DTW distance and warping path on AVX2, by
//! strided strips (issue 21): no lane shuffle in the inner loop.
//! The distance alone is computed by [`crate::chain`] (the same strips
//! chained lane by lane, no ramp per band); this module's kernel always
//! stores the predecessor codes, for the path.
//!
//! # Layout
//! The rows are cut into bands of `4·S` rows (`S` ≤ 32); lane `l` of a
//! vector holds row `B + l·S + r` of the band starting at row `B` (strip
//! `l`, `r = 0 … S − 1`). The lanes of a vector are `L = S + 2·T − 1`
//! anti-diagonals apart: lane `l` at "band diagonal" `q` holds column
//! `j = q − r − l·L`. Then
//! - the row above a cell is the previous vector of the same lane (`r − 1`),
//!   so the three predecessors of a vector are whole vectors: no shuffle;
//! - a sweep down the `S` rows computes [`T`] = 4 consecutive band
//!   diagonals from registers: per `r`, `x`, `y` and the two stored
//!   diagonals `q − 2`, `q − 1` are loaded once (4 loads, 2 stores and 20
//!   arithmetic operations per 16 cells, against 8 loads, 2 stores and 26
//!   operations, 6 of them shuffles, in the four-diagonal kernel this
//!   replaces, `src/fused.rs` of 607fe40);
//! - only the first row of a strip (`r = 0`) needs the strip above: its
//!   last row at band diagonals `q − 2·T − 1` and `q − 2·T`, two sweeps
//!   behind (so the sweep does not wait for the end of the previous one),
//!   kept per band diagonal (`h`), and for strip 0 the last row of the band
//!   above (`rows`); one shift per diagonal per sweep.
//!
//! `y` is stored once as 4-lane vectors `y4[idx] = [y(idx − l·L)]`, `+∞`
//! outside `0 … m − 1`; a cell outside the matrix therefore costs `+∞` and
//! comes out `+∞` (the recurrence's boundary, x is finite: no `∞ − ∞`);
//! rows past `n − 1` (x padded with 0) are finite garbage that no cell of
//! the matrix reads. The cost of the layout is the lag: a band runs
//! `m + 4·S + 6·T − 4` band diagonals for `m` useful ones; `S = 32`
//! measured faster than 8, 16, 24 and 48 on 1000 × 1000 (the per-sweep
//! work is amortised over more rows).
//!
//! # The same result
//! Each cell is `c(x_i, y_j) + min(min(D(i−1, j−1), D(i−1, j)), D(i, j−1))`
//! with the same operands and operations as in [`crate::dtw`] (`vminpd` is
//! `a < b ? a : b`, `vsubpd`/`vmulpd`/`vaddpd` round per lane as the scalar
//! instructions, `|·|` clears the sign bit; no value is `−0` or NaN, so
//! the order of the two `min`s does not change the value). The path kernel
//! stores per cell the predecessor chosen by exactly the comparisons of
//! [`crate::dtw`]'s path kernel (`up = D(i−1, j) < D(i−1, j−1)`,
//! `left = D(i, j−1) < min(up, diagonal)`: ties go diagonal > up > left),
//! as 2 bits (bit `2·l` up, `2·l + 1` left of lane `l`: one `vblendps` and
//! one `vmovmskps` per vector), about 0.3 MB for 1000 × 1000 instead of
//! 1 MB; the backtrack reads the same decisions, so distance
//! and path are bit-identical (tests/levels.rs, tests/golden.rs, and the
//! tests below against the one-diagonal kernels).

#[cfg(target_arch = "x86_64")]
use crate::dtw::{band_limits, finish, Cost};
use crate::dtw::{Alignment, Options, Series};
use crate::simd::Level;

/// The AVX2 token when the strip kernels apply: one channel, no effective
/// band, a `level` of AVX2 (or AVX-512 on a CPU without it) and a CPU
/// with AVX2.
#[cfg(target_arch = "x86_64")]
fn applies(level: Level, x: Series<'_>, y: Series<'_>, opts: &Options) -> Option<pulp::x86::V3> {
    let (n, m) = (x.len(), y.len());
    let (below, above) = band_limits(n, m, opts.band);
    if x.dims() != 1 || below + 1 < n || above + 1 < m || level == Level::Baseline {
        return None;
    }
    if level == Level::Avx512 && pulp::x86::V4::try_new().is_some() {
        return None;
    }
    pulp::x86::V3::try_new()
}

/// The distance by the strip kernel when it applies (module docs);
/// `None`: use the other kernels.
pub(crate) fn distance(level: Level, x: Series<'_>, y: Series<'_>, opts: &Options) -> Option<f64> {
    #[cfg(target_arch = "x86_64")]
    {
        // Columns the longer series: the lag costs 4·S + 6·T − 4 band
        // diagonals per band, against m useful ones.
        let (x, y) = if x.len() <= y.len() { (x, y) } else { (y, x) };
        let simd = applies(level, x, y, opts)?;
        // The strips chained lane by lane (src/chain.rs): no ramp per band.
        Some(crate::chain::distance(simd, x, y, opts))
    }
    #[cfg(not(target_arch = "x86_64"))]
    {
        let _ = (level, x, y, opts);
        None
    }
}

/// Distance and warping path by the strip kernel when it applies (module
/// docs); `None`: use the other kernels.
pub(crate) fn path(
    level: Level,
    x: Series<'_>,
    y: Series<'_>,
    opts: &Options,
) -> Option<Alignment> {
    #[cfg(target_arch = "x86_64")]
    {
        // No transposition: it would swap up and left in the tie-break.
        let simd = applies(level, x, y, opts)?;
        let plan = Plan::new(x.len(), y.len());
        let mut dirs = vec![0u8; plan.dir_bytes()];
        let d = pulp::Simd::vectorize(
            simd,
            Op {
                simd,
                plan: &plan,
                x: x.data(),
                y: y.data(),
                abs: opts.cost == Cost::Absolute,
                dirs: &mut dirs,
            },
        );
        Some(Alignment {
            distance: finish(d, opts),
            path: plan.backtrack(&dirs),
        })
    }
    #[cfg(not(target_arch = "x86_64"))]
    {
        let _ = (level, x, y, opts);
        None
    }
}

/// Band diagonals per sweep.
#[cfg(target_arch = "x86_64")]
const T: usize = 4;
/// Lanes of f64 per AVX2 vector (strips per band).
#[cfg(target_arch = "x86_64")]
const W: usize = 4;
/// Largest strip height `S`.
#[cfg(target_arch = "x86_64")]
const S_MAX: usize = 32;

/// The band geometry of one `n × m` problem (module docs).
#[cfg(target_arch = "x86_64")]
struct Plan {
    n: usize,
    m: usize,
    /// Strip height S.
    s: usize,
    /// Lag between lanes, in band diagonals: S + 2·T − 1 (module docs).
    l: usize,
    bands: usize,
    /// Last band diagonal of a full band: lane 3, row S − 1, column m − 1.
    qmax: usize,
}

#[cfg(target_arch = "x86_64")]
impl Plan {
    fn new(n: usize, m: usize) -> Plan {
        let s = n.div_ceil(W).clamp(1, S_MAX);
        let l = s + 2 * T - 1;
        Plan {
            n,
            m,
            s,
            l,
            bands: n.div_ceil(W * s),
            qmax: m - 1 + s - 1 + (W - 1) * l,
        }
    }

    /// Last band diagonal that band `b` computes: `qmax`, or for the last
    /// band the one of cell `(n − 1, m − 1)`.
    fn qend(&self, b: usize) -> usize {
        if b + 1 < self.bands {
            self.qmax
        } else {
            let ii = self.n - 1 - b * W * self.s;
            self.m - 1 + ii % self.s + ii / self.s * self.l
        }
    }

    /// Sweeps of band `b`.
    fn sweeps(&self, b: usize) -> usize {
        (self.qend(b) + 1).div_ceil(T)
    }

    /// First band diagonal of band `b` (in `1 − T … 0`), so that its last
    /// sweep ends at [`Plan::qend`].
    fn kk0(&self, b: usize) -> isize {
        (self.qend(b) + 1) as isize - (T * self.sweeps(b)) as isize
    }

    /// Bytes of predecessor codes: one per vector of cells.
    fn dir_bytes(&self) -> usize {
        (0..self.bands).map(|b| self.sweeps(b) * self.s * T).sum()
    }

    /// The path from `(0, 0)` to `(n − 1, m − 1)` from the predecessor
    /// codes: bit `2·l` up, bit `2·l + 1` left, for lane `l` (module docs);
    /// left, else up, else diagonal, as [`crate::dtw`]'s backtrack.
    fn backtrack(&self, dirs: &[u8]) -> Vec<(usize, usize)> {
        let mut band_off = Vec::with_capacity(self.bands);
        let mut kk0 = Vec::with_capacity(self.bands);
        let mut off = 0;
        for b in 0..self.bands {
            band_off.push(off);
            kk0.push(self.kk0(b));
            off += self.sweeps(b) * self.s * T;
        }
        let mut path = Vec::with_capacity(self.n + self.m);
        let (mut i, mut j) = (self.n - 1, self.m - 1);
        path.push((i, j));
        // Band b, lane l, row r of row i, followed as i decreases.
        let mut b = i / (W * self.s);
        let ii = i - b * W * self.s;
        let (mut l, mut r) = (ii / self.s, ii % self.s);
        while i > 0 || j > 0 {
            let rel = ((j + r + l * self.l) as isize - kk0[b]) as usize;
            let code = dirs[band_off[b] + ((rel / T) * T + rel % T) * self.s + r];
            let up = if (code >> (2 * l + 1)) & 1 != 0 {
                j -= 1;
                false
            } else {
                if (code >> (2 * l)) & 1 == 0 {
                    j -= 1;
                }
                true
            };
            if up {
                i -= 1;
                if r > 0 {
                    r -= 1;
                } else {
                    r = self.s - 1;
                    if l > 0 {
                        l -= 1;
                    } else {
                        l = W - 1;
                        b -= 1;
                    }
                }
            }
            path.push((i, j));
        }
        path.reverse();
        path
    }
}

#[cfg(target_arch = "x86_64")]
use pulp::x86::V3;
#[cfg(target_arch = "x86_64")]
use std::arch::x86_64::__m256d;

/// One vector of values.
#[cfg(target_arch = "x86_64")]
type Vf = [f64; W];

/// The kernel as an operation run with AVX2 enabled; it stores the
/// predecessor codes in `dirs`.
#[cfg(target_arch = "x86_64")]
struct Op<'a> {
    simd: V3,
    plan: &'a Plan,
    x: &'a [f64],
    y: &'a [f64],
    abs: bool,
    dirs: &'a mut [u8],
}

#[cfg(target_arch = "x86_64")]
impl pulp::WithSimd for Op<'_> {
    type Output = f64;
    #[inline(always)]
    fn with_simd<S: pulp::Simd>(self, _: S) -> f64 {
        if self.abs {
            run::<true>(self.simd, self.plan, self.x, self.y, self.dirs)
        } else {
            run::<false>(self.simd, self.plan, self.x, self.y, self.dirs)
        }
    }
}

#[cfg(target_arch = "x86_64")]
#[inline(always)]
pub(crate) fn load(v: &Vf) -> __m256d {
    pulp::bytemuck::cast(*v)
}

#[cfg(target_arch = "x86_64")]
#[inline(always)]
pub(crate) fn store(v: &mut Vf, a: __m256d) {
    *v = pulp::bytemuck::cast(a);
}

/// The local cost: `|x − y|` (`ABS`) or `(x − y)²`.
#[cfg(target_arch = "x86_64")]
#[inline(always)]
pub(crate) fn cost<const ABS: bool>(s: V3, x: __m256d, y: __m256d) -> __m256d {
    let d = s.avx._mm256_sub_pd(x, y);
    if ABS {
        s.avx._mm256_andnot_pd(s.avx._mm256_set1_pd(-0.0), d)
    } else {
        s.avx._mm256_mul_pd(d, d)
    }
}

/// `[p, v₀, v₁, v₂]`.
#[cfg(target_arch = "x86_64")]
#[inline(always)]
fn shift_in(s: V3, p: f64, v: __m256d) -> __m256d {
    let p = s.avx._mm256_set1_pd(p);
    let t = s.avx._mm256_permute2f128_pd::<0x21>(p, v); // [p, p, v₀, v₁]
    s.avx._mm256_shuffle_pd::<0b0101>(t, v)
}

/// `D(n − 1, m − 1)` (no root), and the predecessor codes in
/// `dirs` (layout: [`Plan::backtrack`]).
///
/// The row counter `r` of the inner loop is kept by hand: with
/// `.enumerate()` on the zipped iterators the loop's induction went
/// through the stack and the distance measured 0.26–0.29 ms against
/// 0.22 ms.
#[cfg(target_arch = "x86_64")]
#[inline(always)]
#[allow(clippy::explicit_counter_loop)]
fn run<const ABS: bool>(s: V3, plan: &Plan, x: &[f64], y: &[f64], dirs: &mut [u8]) -> f64 {
    let inf = f64::INFINITY;
    let infv = s.avx._mm256_set1_pd(inf);
    let (n, m, sh, lag) = (plan.n, plan.m, plan.s, plan.l);
    let qmax = plan.qmax;
    // y4[idx + oy] = [y(idx − l·L)], idx = q − r ≥ 1 − T − (S − 1).
    let oy = sh + T - 2;
    let y4: Vec<Vf> = (0..qmax + oy + 1)
        .map(|u| {
            std::array::from_fn(|l| {
                let j = u as isize - oy as isize - (l * lag) as isize;
                if j >= 0 && (j as usize) < m {
                    y[j as usize]
                } else {
                    inf
                }
            })
        })
        .collect();
    // rows[or + j]: D(B − 1, j), the last row of the band above; column
    // −1 is D(−1, −1) = 0 for the first band, +∞ otherwise.
    let or = T;
    let rlen = qmax + 2 * T + or + 2;
    let mut rows = vec![inf; rlen];
    rows[or - 1] = 0.0;
    let mut next = vec![inf; rlen];
    let mut xb = vec![[0.0; W]; sh];
    let mut p1 = vec![[inf; W]; sh];
    let mut p2 = vec![[inf; W]; sh];
    let mut h: Vec<Vf> = Vec::new();
    let mut dir_off = 0;
    for b in 0..plan.bands {
        let base = b * W * sh;
        for (r, v) in xb.iter_mut().enumerate() {
            *v = std::array::from_fn(|l| x.get(base + l * sh + r).copied().unwrap_or(0.0));
        }
        p1.iter_mut().for_each(|v| *v = [inf; W]);
        p2.iter_mut().for_each(|v| *v = [inf; W]);
        let sweeps = plan.sweeps(b);
        let kk0 = plan.kk0(b);
        // h[q − kk0 + ho]: row S − 1 of band diagonal q; +∞ before kk0.
        let ho = lag - sh + 2;
        h.clear();
        h.resize(sweeps * T + ho, [inf; W]);
        next.iter_mut().for_each(|v| *v = inf);
        for sw in 0..sweeps {
            let kk = kk0 + (sw * T) as isize;
            // The row above r = 0 on band diagonal p: lane 0 from `rows`
            // (column p + 1), lane l from lane l − 1 of h at p − (L − S).
            let above = |p: isize| {
                let hv = load(&h[(p + 2 - kk0) as usize]);
                shift_in(s, rows[(or as isize + p + 1) as usize], hv)
            };
            let mut p2prev = above(kk - 2);
            let mut p1prev = above(kk - 1);
            let mut prev: [__m256d; T] = [infv; T];
            for (t, pv) in prev.iter_mut().enumerate().take(T - 1) {
                *pv = above(kk + t as isize);
            }
            let y0 = (kk + oy as isize) as usize;
            let mut yv: [__m256d; T] = [infv; T];
            for (t, v) in yv.iter_mut().enumerate().take(T - 1) {
                *v = load(&y4[y0 + 1 + t]);
            }
            let ys = &y4[y0 + 1 - sh..y0 + 1];
            // Codes of diagonal kk + t at row r: dk[t][r] (one slice per
            // diagonal, so that the four byte stores are not combined).
            let mut dk: [&mut [u8]; T] = Default::default();
            for (d, c) in dk
                .iter_mut()
                .zip(dirs[dir_off..dir_off + sh * T].chunks_exact_mut(sh))
            {
                *d = c;
            }
            let mut r = 0;
            for (((xr, p1r), p2r), yr) in xb
                .iter()
                .zip(p1.iter_mut())
                .zip(p2.iter_mut())
                .zip(ys.iter().rev())
            {
                let yn = load(yr);
                let mut ny = [yn; T];
                ny[1..].copy_from_slice(&yv[..T - 1]);
                yv = ny;
                let xv = load(xr);
                let c0 = load(p1r);
                let a2 = load(p2r);
                let mut v = [infv; T];
                for t in 0..T {
                    let (a, bb, c) = match t {
                        0 => (p2prev, p1prev, c0),
                        1 => (p1prev, prev[0], v[0]),
                        _ => (prev[t - 2], prev[t - 1], v[t - 1]),
                    };
                    let ct = cost::<ABS>(s, xv, yv[t]);
                    let up = s.avx._mm256_cmp_pd::<17>(bb, a); // _CMP_LT_OQ
                    let bab = s.avx._mm256_min_pd(bb, a);
                    let left = s.avx._mm256_cmp_pd::<17>(c, bab);
                    v[t] = s.avx._mm256_add_pd(ct, s.avx._mm256_min_pd(c, bab));
                    // Bit 2l: up, bit 2l + 1: left, of lane l.
                    let both = s.avx._mm256_blend_ps::<0b1010_1010>(
                        s.avx._mm256_castpd_ps(up),
                        s.avx._mm256_castpd_ps(left),
                    );
                    if let Some(d) = dk[t].get_mut(r) {
                        *d = s.avx._mm256_movemask_ps(both) as u8;
                    }
                }
                store(p2r, v[T - 2]);
                store(p1r, v[T - 1]);
                p2prev = a2;
                p1prev = c0;
                prev = v;
                r += 1;
            }
            dir_off += sh * T;
            // Row S − 1 of this sweep's diagonals: h, and lane 3 into the
            // next band's row above.
            for (t, pv) in prev.iter().enumerate() {
                let q = kk + t as isize;
                let hv: Vf = pulp::bytemuck::cast(*pv);
                h[(q - kk0) as usize + ho] = hv;
                let j = q - (sh - 1) as isize - ((W - 1) * lag) as isize;
                if j >= 0 && (j as usize) < m {
                    next[or + j as usize] = hv[W - 1];
                }
            }
        }
        std::mem::swap(&mut rows, &mut next);
        rows[or - 1] = inf;
    }
    let ii = n - 1 - (plan.bands - 1) * W * sh;
    p1[ii % sh][ii / sh]
}

#[cfg(all(test, target_arch = "x86_64"))]
mod tests {
    use super::*;
    use crate::dtw::{distance_nd_at, warping_path_nd_at};

    use crate::test_series::walk;

    /// The strip kernels against the one-diagonal kernels of the baseline
    /// level, bit for bit, on sizes around every band and strip boundary,
    /// with ties, both costs, root or not.
    #[test]
    fn strips_equal_one_diagonal_kernels() {
        if pulp::x86::V3::try_new().is_none() {
            return;
        }
        let mut seed = 0x2545F4914F6CDD1Du64;
        let sizes = [
            1, 2, 3, 4, 5, 7, 8, 15, 16, 17, 31, 33, 63, 64, 65, 66, 100, 129, 200,
        ];
        let mut case = 0;
        for &n in &sizes {
            for &m in &sizes {
                case += 1;
                let ties = case % 3 == 0;
                let x = walk(&mut seed, n, ties);
                let y = walk(&mut seed, m, ties);
                let xs = Series::new(&x, 1).unwrap();
                let ys = Series::new(&y, 1).unwrap();
                for opts in [
                    Options::default(),
                    Options::raw(Cost::Absolute),
                    Options::raw(Cost::Squared),
                ] {
                    let d0 = distance_nd_at(Level::Baseline, xs, ys, &opts).unwrap();
                    let a0 = warping_path_nd_at(Level::Baseline, xs, ys, &opts).unwrap();
                    let d = distance(Level::Avx2, xs, ys, &opts).unwrap();
                    assert_eq!(d.to_bits(), d0.to_bits(), "n={n} m={m} {opts:?}");
                    let a = path(Level::Avx2, xs, ys, &opts).unwrap();
                    assert_eq!(a.distance.to_bits(), d0.to_bits(), "n={n} m={m}");
                    assert_eq!(a.path, a0.path, "n={n} m={m} ties={ties} {opts:?}");
                }
            }
        }
    }

    /// Known answers: the tie of the module docs of crate::dtw (diagonal
    /// wins over up), and one where up wins over left.
    #[test]
    fn known_ties() {
        if pulp::x86::V3::try_new().is_none() {
            return;
        }
        let o = Options::raw(Cost::Absolute);
        let x = [0.0, 1.0, 2.0];
        let y = [0.0, 2.0];
        let a = path(
            Level::Avx2,
            Series::new(&x, 1).unwrap(),
            Series::new(&y, 1).unwrap(),
            &o,
        )
        .unwrap();
        assert_eq!(a.distance, 1.0);
        assert_eq!(a.path, vec![(0, 0), (1, 0), (2, 1)]);
        // x = [0, 0], y = [0, 0]: every cell costs 0; diagonal everywhere.
        let z = [0.0, 0.0];
        let a = path(
            Level::Avx2,
            Series::new(&z, 1).unwrap(),
            Series::new(&z, 1).unwrap(),
            &o,
        )
        .unwrap();
        assert_eq!(a.path, vec![(0, 0), (1, 1)]);
        // A band or two channels: not this kernel.
        let zs = Series::new(&z, 1).unwrap();
        assert!(distance(Level::Avx2, zs, zs, &o.with_band(0)).is_none());
        let z2 = Series::new(&z, 2).unwrap();
        assert!(path(Level::Avx2, z2, z2, &o).is_none());
        assert!(distance(Level::Baseline, zs, zs, &o).is_none());
    }
}
