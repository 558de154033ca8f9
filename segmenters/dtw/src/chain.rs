//! The unbanded univariate DTW distance on AVX2 by chained strips (issue
//! 21): the strided strips of [`crate::strip`] without the ramp of every
//! band.
//!
//! # Layout
//! The rows are cut into strips of `S` rows (strip `k`: rows `k·S … k·S +
//! S − 1`); lane `l` of a vector runs the strips `l, l + 4, l + 8, …` one
//! after the other, each `P = max(m + T − 1, S + 3·L + 2·T − 1)` band
//! diagonals long (`m` columns and a pad of at least `T − 1`), and lane `l`
//! lags lane `l − 1` by `L = S + 2·T − 1` band diagonals as in
//! [`crate::strip`]. Lane `l`, row `r` of its strip `l + 4·u`, at band
//! diagonal `q` is column `j = q − r − l·L − u·P`. So
//! - the strip above a strip of lane `l ≥ 1` is in lane `l − 1`, `L`
//!   diagonals back, exactly as in a band of [`crate::strip`]; the strip
//!   above a strip of lane 0 is the previous strip of lane 3,
//!   `P − S − 3·L` diagonals back: the last row of every diagonal is kept
//!   in a ring (`h`) long enough for both;
//! - the ramp of the strided strips (lane 3 starting `3·L` diagonals after
//!   lane 0, lane 0 idle for the last `3·L`) is paid once, not once per band
//!   of `4·S` rows: at 1000 × 1000, `S = 32`, 8 145 diagonals of 128 cells
//!   (1.043 M cells) against 9 184 in bands (1.175 M);
//! - a cell in the pad (`j ≥ m` of the strip before, `j < 0` of the next)
//!   costs `+∞` (y is `+∞` there) and comes out `+∞`: the boundary
//!   `D(i, −1) = +∞` of the next strip, whatever x its row holds. A row
//!   switches its x to the next strip between two sweeps inside its pad
//!   (a pad of `T − 1` diagonals holds every sweep of `T` that touches no
//!   real column of either strip), at most `T` rows per lane per sweep;
//! - before its first strip a lane computes finite garbage (x = 0 and
//!   real y): it reaches no real cell through the pad, except lane 0's
//!   first strip, which reads lane 3's "strip −1" as the row above: that
//!   lane is written `+∞` into the ring there (`D(−1, j) = +∞`), and the
//!   slot of `D(−1, −1)` is 0.
//!
//! The strip height is the even `S ≤ 52` that minimises the cells computed
//! plus about 30 cells per sweep (its own work: the row above, the ring,
//! the x switch): at 1000 × 1000, `S = 50` (40 strips, 10 per lane;
//! 1.046 M cells in 1 308 sweeps, against 1.043 M in 2 037 at `S = 32`).
//!
//! The sweep (`T` = 4 band diagonals per sweep down the `S` rows) computes
//! each cell with the operations of [`crate::strip`] on the same operands,
//! so the distance is the same bits (module docs there; tests/levels.rs,
//! tests/golden.rs, tests/chain.rs and the tests below against the
//! one-diagonal kernels). It goes two rows per iteration, and each `y` is
//! loaded where it is used (a memory operand of `vsubpd`) instead of
//! rotated through registers: 20 arithmetic operations, 6 loads and 4
//! stores per 2 × 16 cells and 5 of loop control, no register moves (the
//! row-by-row loop had 3 moves and 5 of loop control per 16 cells).
//! Measured and rejected: a skewed sweep (step `i` computes diagonal `t`
//! at row `i − t`, so no cell of a step waits for another of the same
//! step; 8 register moves per step, slower), and the two rows' cells
//! interleaved in dependency order (slower).

#![cfg(target_arch = "x86_64")]

use crate::dtw::{finish, Cost, Options, Series};
// The vector load, store and local cost of the strided strips: the same
// operations per cell, so the same bits.
use crate::strip::{cost, load, store};
use pulp::x86::V3;
use std::arch::x86_64::__m256d;

/// Band diagonals per sweep.
const T: usize = 4;
/// Lanes of f64 per AVX2 vector.
const W: usize = 4;
/// Largest strip height `S`.
const S_MAX: usize = 52;
/// The cost of one sweep's own work (the row above, the ring, the x
/// switch), in cells: measured about 17 cycles, some 30 cells.
const SWEEP_COST: usize = 30;

/// One vector of values.
type Vf = [f64; W];

/// The geometry of one `n × m` problem (module docs).
#[derive(Debug, Clone, Copy)]
struct Chain {
    m: usize,
    /// Strip height S.
    s: usize,
    /// Lag between lanes, in band diagonals: S + 2·T − 1.
    l: usize,
    /// Band diagonals per strip (columns and pad).
    p: usize,
    /// Row of cell (n − 1, m − 1) in its strip, and its lane.
    r_end: usize,
    lane_end: usize,
    /// Sweeps, and the first band diagonal (in `1 − T … 0`), so that the
    /// last sweep ends at the band diagonal of (n − 1, m − 1).
    sweeps: usize,
    kk0: isize,
}

impl Chain {
    /// The plan of the even strip height `S ≤ S_MAX` that minimises the
    /// cells computed plus [`SWEEP_COST`] per sweep.
    fn new(n: usize, m: usize) -> Chain {
        (2..=S_MAX / 2)
            .map(|h| Chain::with_s(n, m, 2 * h))
            .min_by_key(|c| c.sweeps * (T * W * c.s + SWEEP_COST))
            .unwrap_or_else(|| Chain::with_s(n, m, S_MAX))
    }

    fn with_s(n: usize, m: usize, s: usize) -> Chain {
        let l = s + 2 * T - 1;
        let p = (m + T - 1).max(s + 3 * l + 2 * T - 1);
        let k = (n - 1) / s;
        let (r_end, lane_end, u) = ((n - 1) % s, k % W, k / W);
        let q_end = m - 1 + r_end + lane_end * l + u * p;
        let sweeps = (q_end + 1).div_ceil(T);
        Chain {
            m,
            s,
            l,
            p,
            r_end,
            lane_end,
            sweeps,
            kk0: (q_end + 1) as isize - (T * sweeps) as isize,
        }
    }

    /// Cells computed (garbage and pad included): for the docs and tests.
    #[cfg(test)]
    fn cells(&self) -> usize {
        self.sweeps * T * W * self.s
    }
}

/// The distance of `x` (rows, the shorter) and `y` by chained strips.
pub(crate) fn distance(simd: V3, x: Series<'_>, y: Series<'_>, opts: &Options) -> f64 {
    distance_by(simd, &Chain::new(x.len(), y.len()), x, y, opts)
}

/// [`distance`] with the plan given (tests force every strip height).
fn distance_by(simd: V3, plan: &Chain, x: Series<'_>, y: Series<'_>, opts: &Options) -> f64 {
    let d = pulp::Simd::vectorize(
        simd,
        Op {
            simd,
            plan,
            x: x.data(),
            y: y.data(),
            abs: opts.cost == Cost::Absolute,
        },
    );
    finish(d, opts)
}

/// The kernel as an operation run with AVX2 enabled.
struct Op<'a> {
    simd: V3,
    plan: &'a Chain,
    x: &'a [f64],
    y: &'a [f64],
    abs: bool,
}

impl pulp::WithSimd for Op<'_> {
    type Output = f64;
    #[inline(always)]
    fn with_simd<S: pulp::Simd>(self, _: S) -> f64 {
        if self.abs {
            run::<true>(self.simd, self.plan, self.x, self.y)
        } else {
            run::<false>(self.simd, self.plan, self.x, self.y)
        }
    }
}

/// `[a₃, b₀, b₁, b₂]`.
#[inline(always)]
fn shift_in(s: V3, a: __m256d, b: __m256d) -> __m256d {
    let t = s.avx._mm256_permute2f128_pd::<0x21>(a, b); // [a₂, a₃, b₀, b₁]
    s.avx._mm256_shuffle_pd::<0b0101>(t, b)
}

/// x of row `r` of lane `lane`'s strip `u` (`u < 0`: before its first
/// strip), 0 past the last row (finite garbage that no real cell reads).
#[inline(always)]
fn x_of(x: &[f64], s: usize, lane: usize, u: isize, r: usize) -> f64 {
    if u < 0 {
        return 0.0;
    }
    x.get((lane + W * u as usize) * s + r)
        .copied()
        .unwrap_or(0.0)
}

/// Which rows of one lane use which strip's x (module docs): rows
/// `0 … done − 1` have switched to strip `u`, which row 0 enters at band
/// diagonal `b = l·L + u·P`; row `r` switches before the first sweep `kk`
/// with `kk + T − 1 − r ≥ b`.
#[derive(Clone, Copy)]
struct Switch {
    u: isize,
    b: isize,
    done: usize,
}

impl Switch {
    /// The state before the sweep at `kk`, `xb` filled to match.
    fn new(c: &Chain, x: &[f64], lane: usize, kk: isize, xb: &mut [Vf]) -> Switch {
        let (p, ll) = (c.p as isize, (lane * c.l) as isize);
        let u = (kk + (T - 1) as isize - ll).div_euclid(p);
        let b = ll + u * p;
        // Rows 0 … done − 1 are in strip u, the others (S < P) in u − 1.
        let done = ((kk + T as isize - b) as usize).min(c.s);
        for (r, v) in xb.iter_mut().enumerate() {
            v[lane] = x_of(x, c.s, lane, if r < done { u } else { u - 1 }, r);
        }
        let mut sw = Switch { u, b, done };
        sw.roll(c);
        sw
    }

    /// To the next strip once every row has switched.
    fn roll(&mut self, c: &Chain) {
        if self.done == c.s {
            self.u += 1;
            self.b += c.p as isize;
            self.done = 0;
        }
    }

    /// First sweep at which a row switches.
    fn next(&self) -> isize {
        self.b + self.done as isize - T as isize + 1
    }

    /// Switches the rows due before the sweep at `kk`.
    #[inline(always)]
    fn apply(&mut self, c: &Chain, x: &[f64], lane: usize, kk: isize, xb: &mut [Vf]) {
        let lim = kk + T as isize - self.b;
        if lim > self.done as isize {
            let lim = (lim as usize).min(c.s);
            for (r, v) in xb.iter_mut().enumerate().take(lim).skip(self.done) {
                v[lane] = x_of(x, c.s, lane, self.u, r);
            }
            self.done = lim;
            self.roll(c);
        }
    }
}

/// `D(n − 1, m − 1)` (no root).
///
/// The row counter `r` is kept by hand, as in [`crate::strip`] (with
/// `.enumerate()` the induction went through the stack).
#[inline(always)]
#[allow(clippy::explicit_counter_loop)]
fn run<const ABS: bool>(s: V3, c: &Chain, x: &[f64], y: &[f64]) -> f64 {
    let inf = f64::INFINITY;
    let (m, sh, lag, per) = (c.m, c.s, c.l, c.p);
    // y4[k] = [y((k − l·L) mod P)], +∞ where that is ≥ m (the pad); the
    // sweep at kk reads y4[ypos … ypos + S + T − 2], ypos = (kk − S + 1)
    // mod P.
    let ylen = per + sh + T;
    // Built backwards: yr[k] = y4[ylen − 1 − k], as the sweep reads it.
    let mut yr: Vec<Vf> = vec![[inf; W]; ylen];
    for l in 0..W {
        let mut j = per - l * lag;
        if j == per {
            j = 0;
        }
        for v in yr.iter_mut().rev() {
            if j < m {
                v[l] = y[j];
            }
            j += 1;
            if j == per {
                j = 0;
            }
        }
    }
    let mut ypos = (c.kk0 - sh as isize + 1).rem_euclid(per as isize) as usize;
    // h[q & mask]: row S − 1 of band diagonal q. Lane 0 reads lane 3 of
    // h[p + o0] (the previous strip of lane 3), lane l ≥ 1 lane l − 1 of
    // h[p + o1], as the row above on band diagonal p.
    let rl = (per - sh - 3 * lag + 2 * T + 2).next_power_of_two();
    let mask = rl - 1;
    let o0 = (sh + 3 * lag) as isize - per as isize;
    let o1 = sh as isize - lag as isize;
    let mut h: Vec<Vf> = vec![[inf; W]; rl];
    h[((o0 - 2) as usize) & mask][W - 1] = 0.0; // D(−1, −1)
                                                // Lane 3 before its first strip ("strip −1", band diagonals below
                                                // S − 1 + 3·L) is the row above lane 0's first strip: +∞.
    let virt = (sh - 1 + 3 * lag) as isize;
    let mut xb = vec![[0.0; W]; sh];
    // p1[r + 1], p2[r + 1]: row r of the sweep's last two diagonals (index
    // 0 unused).
    let mut p1 = vec![[inf; W]; sh + 1];
    let mut p2 = vec![[inf; W]; sh + 1];
    let mut sw: [Switch; W] = std::array::from_fn(|l| Switch::new(c, x, l, c.kk0, &mut xb));
    let mut next: [isize; W] = std::array::from_fn(|l| sw[l].next());
    for k in 0..c.sweeps {
        let kk = c.kk0 + (k * T) as isize;
        for (l, (w, nx)) in sw.iter_mut().zip(next.iter_mut()).enumerate() {
            if kk >= *nx {
                w.apply(c, x, l, kk, &mut xb);
                *nx = w.next();
            }
        }
        let above = |p: isize| {
            let a = load(&h[((p + o0) as usize) & mask]);
            let b = load(&h[((p + o1) as usize) & mask]);
            shift_in(s, a, b)
        };
        let last: [__m256d; T] = {
            let ybase = ylen - ypos - sh;
            let ysl = &yr[ybase - (T - 1)..ybase + sh];
            sweep_rows::<ABS>(
                s,
                [above(kk - 2), above(kk - 1)],
                [above(kk), above(kk + 1), above(kk + 2)],
                &xb,
                ysl,
                &mut p1[1..],
                &mut p2[1..],
            )
        };
        for (t, pv) in last.iter().enumerate() {
            let q = kk + t as isize;
            let mut hv: Vf = pulp::bytemuck::cast(*pv);
            if q < virt {
                hv[W - 1] = inf;
            }
            h[(q as usize) & mask] = hv;
        }
        ypos += T;
        if ypos >= per {
            ypos -= per;
        }
    }
    p1[c.r_end + 1][c.lane_end]
}

/// One sweep row by row: `p12` the row above on the two diagonals before
/// the sweep's, `top` on the sweep's first `T − 1`; y of diagonal `t`,
/// row `r` is `ysl[r + T − 1 − t]` (each y loaded where it is used, folded
/// into `vsubpd`: no register rotation). Returns row S − 1.
#[inline(always)]
fn sweep_rows<const ABS: bool>(
    s: V3,
    p12: [__m256d; 2],
    top: [__m256d; T - 1],
    xb: &[Vf],
    ysl: &[Vf],
    p1: &mut [Vf],
    p2: &mut [Vf],
) -> [__m256d; T] {
    let sh = xb.len();
    let [mut p2prev, mut p1prev] = p12;
    let mut prev = [top[0], top[1], top[2], top[2]];
    // Two rows per iteration (S is even): the four diagonals of row r + 1
    // take the registers of row r's, no moves.
    for (((xr, p1r), p2r), w) in xb
        .chunks_exact(2)
        .zip(p1[..sh].chunks_exact_mut(2))
        .zip(p2[..sh].chunks_exact_mut(2))
        .zip(ysl.windows(T + 1).step_by(2))
    {
        let (p1a, p1b) = p1r.split_at_mut(1);
        let (p2a, p2b) = p2r.split_at_mut(1);
        row::<ABS>(
            s,
            &xr[0],
            &mut p1a[0],
            &mut p2a[0],
            &w[..T],
            &mut p2prev,
            &mut p1prev,
            &mut prev,
        );
        row::<ABS>(
            s,
            &xr[1],
            &mut p1b[0],
            &mut p2b[0],
            &w[1..],
            &mut p2prev,
            &mut p1prev,
            &mut prev,
        );
    }
    prev
}

/// One row of [`sweep_rows`]: its four diagonals.
#[inline(always)]
#[allow(clippy::too_many_arguments)]
fn row<const ABS: bool>(
    s: V3,
    xr: &Vf,
    p1r: &mut Vf,
    p2r: &mut Vf,
    w: &[Vf],
    p2prev: &mut __m256d,
    p1prev: &mut __m256d,
    prev: &mut [__m256d; T],
) {
    let xv = load(xr);
    let c0 = load(p1r);
    let a2 = load(p2r);
    let mut v = *prev;
    for t in 0..T {
        let (a, bb, cc) = match t {
            0 => (*p2prev, *p1prev, c0),
            1 => (*p1prev, prev[0], v[0]),
            _ => (prev[t - 2], prev[t - 1], v[t - 1]),
        };
        let ct = cost::<ABS>(s, xv, load(&w[T - 1 - t]));
        let best = s.avx._mm256_min_pd(s.avx._mm256_min_pd(a, bb), cc);
        v[t] = s.avx._mm256_add_pd(ct, best);
    }
    store(p2r, v[T - 2]);
    store(p1r, v[T - 1]);
    *p2prev = a2;
    *p1prev = c0;
    *prev = v;
}

#[cfg(test)]
mod tests {
    use super::*;
    use crate::dtw::distance_nd_at;
    use crate::simd::Level;

    use crate::test_series::walk;

    /// The geometry of the benchmark's 1000 × 1000 (module docs): S = 50
    /// (40 strips, 10 per lane, lane 3 last), 1.046 M cells; S = 32 (the
    /// strided strips' height) would be 1.043 M cells in 2 037 sweeps
    /// instead of 1 308; the bands of src/strip.rs 1.175 M.
    #[test]
    fn geometry_1000() {
        let c = Chain::new(1000, 1000);
        assert_eq!((c.s, c.l, c.p), (50, 57, 1003));
        assert_eq!((c.r_end, c.lane_end), (49, 3));
        // Row 999 is strip 19 = lane 3, round 4: band diagonal
        // 999 + 49 + 3·57 + 4·1003 = 5231, the last of 1308 sweeps.
        assert_eq!(c.sweeps, 1308);
        assert_eq!(c.kk0, 5232 - 1308 * 4);
        assert_eq!(c.cells(), 1_046_400);
        let c32 = Chain::with_s(1000, 1000, 32);
        assert_eq!((c32.sweeps, c32.cells()), (2037, 1_042_944));
        // Short y: P is the least that keeps lane 0 two sweeps behind the
        // previous strip of lane 3 (S + 3·L + 2·T − 1).
        assert_eq!(Chain::with_s(500, 20, 32).p, 32 + 3 * 39 + 7);
    }

    /// Chained strips against the one-diagonal kernels of the baseline
    /// level, bit for bit, on sizes around every strip, lane-wrap and pad
    /// boundary (n up to 3 strips per lane, m below and above the least P
    /// of S = 32 and S = 50), with ties, both costs, the strip height
    /// chosen and forced.
    #[test]
    fn chain_equals_one_diagonal_kernels() {
        let Some(simd) = pulp::x86::V3::try_new() else {
            return;
        };
        let mut seed = 0x9E3779B97F4A7C15u64;
        let ns = [
            1, 2, 5, 9, 16, 17, 127, 128, 129, 199, 200, 201, 255, 256, 257, 399, 400, 401, 513,
        ];
        let ms = [
            1, 3, 4, 31, 32, 33, 152, 153, 154, 155, 224, 225, 226, 300, 700,
        ];
        let mut case = 0;
        for &n in &ns {
            for &m in &ms {
                if m < n {
                    continue;
                }
                case += 1;
                let ties = case % 3 == 0;
                let x = walk(&mut seed, n, ties);
                let y = walk(&mut seed, m, ties);
                let xs = Series::new(&x, 1).unwrap();
                let ys = Series::new(&y, 1).unwrap();
                for opts in [Options::default(), Options::raw(Cost::Absolute)] {
                    let d0 = distance_nd_at(Level::Baseline, xs, ys, &opts).unwrap();
                    let d = distance(simd, xs, ys, &opts);
                    assert_eq!(d.to_bits(), d0.to_bits(), "n={n} m={m} {opts:?}");
                    // Every strip height on a few pairs: the smallest, odd
                    // multiples of T/2, the largest.
                    if case % 7 == 1 {
                        for sh in [4, 6, 10, 32, 50, 52] {
                            let d = distance_by(simd, &Chain::with_s(n, m, sh), xs, ys, &opts);
                            assert_eq!(d.to_bits(), d0.to_bits(), "n={n} m={m} S={sh}");
                        }
                    }
                }
            }
        }
    }
}
