//! The marched basis window of a discrete runner's step, fused with the
//! forcing sums (taskframe convention, [`Basis::TimeGaussian`]).
//!
//! Same arithmetic as [`Basis::advance`] followed by
//! [`crate::basis::Window::normalised_all`]: inside the active window
//! `ψ_i(s + ds) = ψ_i(s) u_i`, `u_i ← u_i exp(−2 h ds²)`; a centre entering
//! the window (within `sqrt(CUTOFF/h)` of s) is initialised exactly; the
//! whole window is recomputed exactly when `ds` changes, at the clamp
//! `s = 1`, after a jump back and every 1024 steps. What differs is the
//! memory layout and the number of passes: `ψ_i` and `u_i` are kept in two
//! arrays (plain 8- or 16-byte loads and stores of one array, so a step
//! reads back what the step before stored at the same width), each weight
//! row carries a trailing 1 so that `Σ ψ_i`
//! is the last of the weighted sums (`ψ · 1 = ψ` exactly), and the march,
//! the window update and the sums are one pass over the window. The sums
//! run in two interleaved chains (even and odd `i` of the window, added at
//! the end), so the additions of neighbouring basis functions overlap; this
//! is the only change of floating-point order against `Basis::advance` +
//! `normalised_all` (≤ 1 ulp per sum; measured on the bench demonstration
//! in docs/perf/dmp.md).

use crate::basis::{Basis, CUTOFF};

/// State of the fused march between steps (allocation-free after `new`).
#[derive(Debug, Clone)]
pub(crate) struct TimeMarch {
    k: usize,
    h: f64,
    /// Centre spacing `1/(K−1)`.
    d: f64,
    /// Window half-width `sqrt(CUTOFF/h)`.
    r: f64,
    /// Number of dimensions D.
    dims: usize,
    /// Per basis function `ψ_i` and `u_i` (two arrays: the march's loads
    /// and stores stay plain 8- or 16-byte accesses of one array).
    psi: Vec<f64>,
    u: Vec<f64>,
    /// Rows `[w_{i,0} … w_{i,D−1}, 1]`, `K × (D+1)` row-major.
    rows: Vec<f64>,
    /// Where the window is (the phase walk shared with [`Basis::advance`]).
    walk: Walk,
}

/// The phase walk of a [`Basis::TimeGaussian`] window between steps, shared
/// by the fused march ([`TimeMarch`]) and [`Basis::advance`]: which centres
/// are active at the phase time `s`, which of them are marched by their
/// ratio and which are initialised exactly ([`Walk::span`]).
#[derive(Debug, Clone, Copy)]
pub(crate) struct Walk {
    ds: f64,
    /// `exp(−2 h ds²)`.
    v: f64,
    lo: usize,
    hi: usize,
    s: f64,
    steps: u32,
    frozen: bool,
    /// False until the first step, and after a reset or an evaluation.
    valid: bool,
}

/// The constants of a [`Basis::TimeGaussian`] walk.
#[derive(Debug, Clone, Copy)]
pub(crate) struct Grid {
    /// Number of basis functions K.
    pub(crate) k: usize,
    /// Width h.
    pub(crate) h: f64,
    /// Centre spacing `1/(K−1)`.
    pub(crate) d: f64,
    /// Window half-width `sqrt(CUTOFF/h)`.
    pub(crate) r: f64,
}

impl TimeMarch {
    /// For a [`Basis::TimeGaussian`] basis and weights `D × K` row-major;
    /// `None` for the other bases.
    pub(crate) fn new(basis: &Basis, weights: &[f64], dims: usize) -> Option<TimeMarch> {
        let &Basis::TimeGaussian { count: k, h } = basis else {
            return None;
        };
        let w = dims + 1;
        let mut rows = vec![1.0; k * w];
        for (j, row) in rows.chunks_exact_mut(w).enumerate() {
            for (i, r) in row[..dims].iter_mut().enumerate() {
                *r = weights[i * k + j];
            }
        }
        Some(TimeMarch {
            k,
            h,
            d: 1.0 / (k as f64 - 1.0),
            r: (CUTOFF / h).sqrt(),
            dims,
            psi: vec![0.0; k],
            u: vec![0.0; k],
            rows,
            walk: Walk::NEW,
        })
    }

    /// The next step starts a fresh (exact) window.
    pub(crate) fn invalidate(&mut self) {
        self.walk.invalidate();
    }

    /// Advances to phase time `s_new = s_old + ds` and writes
    /// `out[q] = scale Σ ψ_i w_{i,q} / Σ ψ_i` (0 if all ψ vanish).
    #[inline]
    pub(crate) fn advance(&mut self, s_new: f64, ds: f64, scale: f64, out: &mut [f64]) {
        let args = self.span(s_new, ds);
        let (pu, rows) = ((&mut self.psi[..], &mut self.u[..]), &self.rows[..]);
        let sum = match self.dims {
            1 => split(args.sums::<2>(pu, rows), out),
            2 => split(args.sums::<3>(pu, rows), out),
            3 => split(args.sums::<4>(pu, rows), out),
            4 => split(args.sums::<5>(pu, rows), out),
            _ => args.sums_dyn(pu, rows, out),
        };
        let c = scale * inverse(sum);
        out.iter_mut().for_each(|o| *o *= c);
    }

    /// [`TimeMarch::advance`] for `D = W − 1` dimensions, by value:
    /// `scale Σ ψ_i w_{i,q} / Σ ψ_i` for `q < D` (the same operations).
    #[inline(always)]
    pub(crate) fn advance_fixed<const W: usize>(
        &mut self,
        s_new: f64,
        ds: f64,
        scale: f64,
    ) -> [f64; W] {
        debug_assert_eq!(self.dims + 1, W);
        let args = self.span(s_new, ds);
        let mut total = args.sums::<W>((&mut self.psi, &mut self.u), &self.rows);
        let c = scale * inverse(total[W - 1]);
        for t in total.iter_mut().take(W - 1) {
            *t *= c;
        }
        total
    }

    /// The window at `s_new` (updating the walk).
    #[inline(always)]
    fn span(&mut self, s_new: f64, ds: f64) -> Span {
        let g = Grid {
            k: self.k,
            h: self.h,
            d: self.d,
            r: self.r,
        };
        self.walk.span(&g, s_new, ds)
    }
}

impl Walk {
    /// A walk that starts fresh (exact) at its first step.
    pub(crate) const NEW: Walk = Walk {
        ds: 0.0,
        v: 1.0,
        lo: 0,
        hi: 0,
        s: 0.0,
        steps: 0,
        frozen: false,
        valid: false,
    };

    /// The next step starts a fresh (exact) window.
    pub(crate) fn invalidate(&mut self) {
        self.valid = false;
    }

    /// The window at `s_new = s_old + ds` (updating the walk): what is
    /// marched and what is initialised exactly. Fresh (every active centre
    /// exact, window by position) at the first step, when `ds` changes, at
    /// the clamp `s = 1`, after a jump back and every 1024 steps; frozen
    /// (unchanged values) after the clamp.
    #[inline(always)]
    pub(crate) fn span(&mut self, g: &Grid, s_new: f64, ds: f64) -> Span {
        let (k, h, d, r) = (g.k, g.h, g.d, g.r);
        let s = if s_new.is_nan() {
            0.0
        } else {
            s_new.clamp(0.0, 1.0)
        };
        let fresh = !self.valid
            || self.ds != ds
            || self.steps >= 1024
            || (s >= 1.0 && !self.frozen)
            || self.s > s;
        // Marched part `lo..m_end` (ψ multiplied by u), exact part
        // `e_lo..=hi` (ψ and u from exp).
        let (lo, m_end, e_lo, hi, v) = if fresh {
            let lo = ((s - r) / d).ceil().max(0.0) as usize;
            let hi = (((s + r) / d).floor() as usize).min(k - 1);
            let (lo, hi) = if lo > hi {
                let n = ((s / d).round() as usize).min(k - 1);
                (n, n)
            } else {
                (lo, hi)
            };
            let v = (-2.0 * h * ds * ds).exp();
            self.ds = ds;
            self.v = v;
            self.s = s;
            self.steps = 0;
            self.frozen = s >= 1.0;
            self.valid = true;
            (lo, lo, lo, hi, v)
        } else if self.frozen {
            // Unchanged window: sums of the stored values.
            (self.lo, self.hi + 1, self.hi + 1, self.hi, 1.0)
        } else {
            let (lo0, hi0) = (self.lo, self.hi);
            let mut hi = hi0;
            // Indices as `i64` first: the same value (an index is far
            // below 2⁵³), one signed conversion instead of the unsigned
            // sequence of a `usize`.
            while hi + 1 < k && (hi + 1) as i64 as f64 * d - s < r {
                hi += 1;
            }
            let mut lo = lo0;
            while lo < hi && s - lo as i64 as f64 * d > r {
                lo += 1;
            }
            self.s = s;
            self.steps += 1;
            (lo, (hi0 + 1).max(lo), lo.max(hi0 + 1), hi, self.v)
        };
        self.lo = lo;
        self.hi = hi;
        let frozen = self.frozen && !fresh;
        Span {
            lo,
            m_end,
            e_lo,
            hi,
            v,
            march: !frozen,
            s,
            ds,
            h,
            d,
        }
    }
}

/// `1/Σψ`, or 0 if the sum vanished or is not finite.
#[inline(always)]
fn inverse(sum: f64) -> f64 {
    // `sum > 0 && sum.is_finite()` (NaN fails the comparison): for
    // `sum = +∞`, `1/sum` is +0, the value of the other branch, so the
    // finiteness needs no test of its own (one comparison and a select).
    if sum > 0.0 {
        1.0 / sum
    } else {
        0.0
    }
}

/// The first `W − 1` values into `out`; returns the last.
#[inline(always)]
fn split<const W: usize>(total: [f64; W], out: &mut [f64]) -> f64 {
    out.copy_from_slice(&total[..W - 1]);
    total[W - 1]
}

/// The index ranges and constants of one step of a [`Walk`]: centres
/// `lo..m_end` are marched (`ψ_i ← ψ_i u_i`, `u_i ← u_i v`, if `march`),
/// `e_lo..=hi` initialised exactly ([`Span::exact`]); `lo..=hi` is the
/// window.
pub(crate) struct Span {
    pub(crate) lo: usize,
    pub(crate) m_end: usize,
    pub(crate) e_lo: usize,
    pub(crate) hi: usize,
    pub(crate) v: f64,
    pub(crate) march: bool,
    s: f64,
    ds: f64,
    h: f64,
    d: f64,
}

impl Span {
    /// `ψ_i` and `u_i` of a centre entering the window, exactly.
    #[inline(always)]
    pub(crate) fn exact(&self, i: usize) -> [f64; 2] {
        let e = self.s - i as i64 as f64 * self.d;
        [
            (-self.h * e * e).exp(),
            (-self.h * (2.0 * e * self.ds + self.ds * self.ds)).exp(),
        ]
    }

    /// Marches and sums with rows of `W = D + 1` values; returns the `D`
    /// weighted sums and `Σ ψ_i` (last). The marched window is summed in
    /// two interleaved chains (basis function `lo + q` into chain
    /// `q mod 2`), the chains added at the end, then the entering centres.
    /// Plain indexed loops over fixed-width rows (no iterator adaptors:
    /// fewer instructions per basis function).
    #[inline(always)]
    fn sums<const W: usize>(&self, (psi, u): Pu<'_>, rows: &[f64]) -> [f64; W] {
        let rows: &[[f64; W]] = rows.as_chunks::<W>().0;
        let (lo, n) = (self.lo, self.m_end - self.lo);
        let (pm, um, rm) = (&mut psi[lo..lo + n], &mut u[lo..lo + n], &rows[lo..lo + n]);
        // The loop without the `march` test inside (unswitched by hand).
        let mut total = if self.march {
            chains::<W, true>(pm, um, rm, self.v)
        } else {
            chains::<W, false>(pm, um, rm, self.v)
        };
        for i in self.e_lo..self.hi + 1 {
            let [p, q] = self.exact(i);
            psi[i] = p;
            u[i] = q;
            for t in 0..W {
                total[t] += p * rows[i][t];
            }
        }
        total
    }

    /// [`Span::sums`] for any width (one chain).
    fn sums_dyn(&self, (psi, u): Pu<'_>, rows: &[f64], out: &mut [f64]) -> f64 {
        let w = out.len() + 1;
        out.iter_mut().for_each(|o| *o = 0.0);
        let mut sum = 0.0;
        let (m, e) = (self.lo..self.m_end, self.e_lo..self.hi + 1);
        for i in m {
            let p = if self.march {
                let p = psi[i] * u[i];
                psi[i] = p;
                u[i] *= self.v;
                p
            } else {
                psi[i]
            };
            sum += p;
            for (o, x) in out.iter_mut().zip(&rows[i * w..(i + 1) * w]) {
                *o += p * x;
            }
        }
        for i in e {
            let [p, q] = self.exact(i);
            psi[i] = p;
            u[i] = q;
            sum += p;
            for (o, x) in out.iter_mut().zip(&rows[i * w..(i + 1) * w]) {
                *o += p * x;
            }
        }
        sum
    }
}

/// The marched window's sums of [`Span::sums`]: with `MARCH`, `ψ_i ← ψ_i
/// u_i`, `u_i ← u_i v` first; basis function `q` of the window into chain
/// `q mod 2`, the chains added at the end.
#[inline(always)]
fn chains<const W: usize, const MARCH: bool>(
    pm: &mut [f64],
    um: &mut [f64],
    rm: &[[f64; W]],
    v: f64,
) -> [f64; W] {
    let n = rm.len().min(pm.len()).min(um.len());
    let (mut a0, mut a1) = ([0.0; W], [0.0; W]);
    let mut i = 0;
    while i + 1 < n {
        let (p0, p1) = if MARCH {
            let (p0, p1) = (pm[i] * um[i], pm[i + 1] * um[i + 1]);
            pm[i] = p0;
            pm[i + 1] = p1;
            um[i] *= v;
            um[i + 1] *= v;
            (p0, p1)
        } else {
            (pm[i], pm[i + 1])
        };
        let (r0, r1) = (&rm[i], &rm[i + 1]);
        for t in 0..W {
            a0[t] += p0 * r0[t];
            a1[t] += p1 * r1[t];
        }
        i += 2;
    }
    if i < n {
        let p0 = if MARCH {
            let p0 = pm[i] * um[i];
            pm[i] = p0;
            um[i] *= v;
            p0
        } else {
            pm[i]
        };
        for t in 0..W {
            a0[t] += p0 * rm[i][t];
        }
    }
    for t in 0..W {
        a0[t] += a1[t];
    }
    a0
}

/// The march state `(ψ, u)` of every basis function.
type Pu<'a> = (&'a mut [f64], &'a mut [f64]);

#[cfg(test)]
mod tests {
    use super::*;

    /// `inverse` with one comparison equals the two-comparison form
    /// `sum > 0 && sum < ∞` bit for bit, on zeros, subnormals, the
    /// extremes, ±∞ and NaN.
    #[test]
    fn inverse_equals_the_finite_test() {
        let old = |x: f64| {
            if x > 0.0 && x < f64::INFINITY {
                1.0 / x
            } else {
                0.0
            }
        };
        for x in [
            0.0,
            -0.0,
            f64::MIN_POSITIVE,
            5e-324,
            1e-310,
            0.5,
            1.0,
            3.0,
            1e300,
            f64::MAX,
            -1.0,
            f64::MIN,
            f64::INFINITY,
            f64::NEG_INFINITY,
            f64::NAN,
        ] {
            assert_eq!(inverse(x).to_bits(), old(x).to_bits(), "{x:e}");
        }
        assert_eq!(inverse(4.0), 0.25);
        assert_eq!(inverse(f64::INFINITY).to_bits(), 0.0f64.to_bits());
    }

    /// `Basis::advance` and the fused march walk the window the same way
    /// (one `Walk`): the same active centres and the same `ψ_i` bit for
    /// bit at every step, through a duration change, the walk's exact
    /// refresh every 1024 steps, the end clamp and a restart.
    #[test]
    fn one_walk_for_basis_advance_and_fused_march() {
        for (k, ov) in [(50, 0.5), (5, 0.9), (200, 0.3)] {
            let b = Basis::time_gaussian(k, ov);
            let weights: Vec<f64> = (0..3 * k).map(|q| ((q as f64) * 0.61).cos()).collect();
            let mut tm = TimeMarch::new(&b, &weights, 3).unwrap();
            let mut win = b.window();
            let (mut s, mut ds) = (0.0f64, 0.0003);
            let mut out = [0.0; 3];
            for step in 0..5000 {
                if step == 2100 {
                    ds = 0.0011;
                }
                if step == 4500 {
                    s = 0.0;
                    tm.invalidate();
                }
                s += ds;
                tm.advance(s, ds, 0.5, &mut out);
                b.advance(s, ds, &mut win);
                let active: Vec<(usize, u64)> =
                    win.active().map(|(i, v)| (i, v.to_bits())).collect();
                let fused: Vec<(usize, u64)> = (tm.walk.lo..=tm.walk.hi)
                    .map(|i| (i, tm.psi[i].to_bits()))
                    .collect();
                assert_eq!(active, fused, "K {k} step {step}");
                assert!(!active.is_empty());
            }
        }
    }

    /// The fused march against `Basis::advance_normalised_all` (march and
    /// sums written separately, one chain) over a rollout with a duration
    /// change, the end clamp (frozen window) and a restart, for the fixed
    /// widths D = 1…4 and the any-width path (D = 5).
    #[test]
    fn fused_march_matches_advance_normalised_all() {
        for (k, ov) in [(50, 0.5), (5, 0.9), (200, 0.3), (2, 0.1)] {
            let b = Basis::time_gaussian(k, ov);
            for dims in 1..=5 {
                let weights: Vec<f64> = (0..dims * k)
                    .map(|q| ((q as f64) * 0.37).sin() * (1.0 + q as f64 / 7.0))
                    .collect();
                let mut wt = vec![0.0; k * dims];
                for i in 0..dims {
                    for j in 0..k {
                        wt[j * dims + i] = weights[i * k + j];
                    }
                }
                let mut tm = TimeMarch::new(&b, &weights, dims).unwrap();
                let mut win = b.window();
                b.eval(0.0, &mut win);
                let (mut got, mut want) = (vec![0.0; dims], vec![0.0; dims]);
                let (mut s, mut ds) = (0.0f64, 0.0007);
                for step in 0..3000 {
                    if step == 700 {
                        ds = 0.0011; // duration change
                    }
                    if step == 2500 {
                        // Restart from the beginning.
                        s = 0.0;
                        tm.invalidate();
                        b.eval(0.0, &mut win);
                    }
                    s += ds;
                    let x = (-4.6 * s).exp();
                    tm.advance(s, ds, x, &mut got);
                    b.advance_normalised_all(s, ds, &mut win, &wt, x, &mut want);
                    let scale = weights.iter().fold(0.0f64, |m, w| m.max(w.abs()));
                    for (g, w) in got.iter().zip(&want) {
                        assert!(
                            (g - w).abs() <= 1e-14 * scale,
                            "K {k} D {dims} step {step}: {got:?} vs {want:?}"
                        );
                    }
                }
            }
        }
        // Other bases have no fused march.
        assert!(TimeMarch::new(&Basis::von_mises(8, 0.5), &[0.0; 8], 1).is_none());
    }
}
