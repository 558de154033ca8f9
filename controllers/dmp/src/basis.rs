//! Basis functions of the forcing term and their fast evaluation.
//!
//! Every evaluation writes the active basis functions (index and value)
//! into a preallocated [`Window`]; nothing allocates after construction.

use serde::{Deserialize, Serialize};

use crate::march::{Grid, Walk};

/// Basis functions below `exp(-CUTOFF)` (≈ 9.4e-14) relative to the
/// nearest one are left out: with K ≤ 10000 the normalised sum changes by
/// less than 1e-9 relative, far below any fit error.
pub(crate) const CUTOFF: f64 = 30.0;

/// The basis of a forcing term.
#[derive(Debug, Clone, PartialEq, Serialize, Deserialize)]
#[serde(tag = "type", rename_all = "snake_case")]
pub enum Basis {
    /// Gaussians in the phase time `s = −ln(x)/α_x` (= t/τ at nominal
    /// speed): `ψ_i(s) = exp(−h (s − c_i)²)`, `c_i = i/(K−1)`, with `s`
    /// clamped to `[0, 1]` (so after the nominal end the last centres keep
    /// shaping the decaying term `x·f`). Equally spaced in time with equal
    /// widths, as the centres of Ijspeert et al. 2013 are placed (eq. 2.3 is
    /// written in `x`); evaluated by a product recurrence with two `exp`.
    TimeGaussian {
        /// Number of basis functions K.
        count: usize,
        /// Width h, from the overlap: `h = −ln(overlap) (K−1)²`.
        h: f64,
    },
    /// Gaussians in the phase `x` (Ijspeert 2013 eq. 2.3, movement_primitives
    /// `ForcingTerm`): `ψ_i(x) = exp(−h_i (x − c_i)²)`.
    PhaseGaussian {
        /// Centres c_i.
        centres: Vec<f64>,
        /// Widths h_i.
        widths: Vec<f64>,
    },
    /// Von Mises functions of the oscillator phase φ (Ijspeert, Nakanishi,
    /// Schaal 2002, eq. 5): `ψ_i(φ) = exp(h (cos(φ − c_i) − 1))`,
    /// `c_i = 2π i/K`.
    VonMises {
        /// Number of basis functions K.
        count: usize,
        /// Concentration h, from the overlap: `h = ln(overlap)/(cos(2π/K) − 1)`.
        h: f64,
    },
}

impl Basis {
    /// Equal-width Gaussians in phase time with value `overlap` at the
    /// neighbouring centre.
    pub fn time_gaussian(count: usize, overlap: f64) -> Basis {
        let d = 1.0 / (count as f64 - 1.0);
        Basis::TimeGaussian {
            count,
            h: -overlap.ln() / (d * d),
        }
    }

    /// movement_primitives 0.9.1 `ForcingTerm._init_rbfs`: centres
    /// `c_i = exp(−α_z i/(K−1))`, widths `h_i = −ln(overlap)/(c_{i+1} − c_i)²`,
    /// `h_{K−1} = h_{K−2}`.
    pub fn phase_gaussian_mp(count: usize, alpha_z: f64, overlap: f64) -> Basis {
        let centres: Vec<f64> = (0..count)
            .map(|i| (-alpha_z * i as f64 / (count as f64 - 1.0)).exp())
            .collect();
        let lo = -overlap.ln();
        let mut widths = vec![0.0; count];
        for i in 1..count {
            let d = centres[i] - centres[i - 1];
            widths[i - 1] = lo / (d * d);
        }
        widths[count - 1] = widths[count - 2];
        Basis::PhaseGaussian { centres, widths }
    }

    /// Von Mises functions with value `overlap` at the neighbouring centre.
    pub fn von_mises(count: usize, overlap: f64) -> Basis {
        let d = std::f64::consts::TAU / count as f64;
        Basis::VonMises {
            count,
            h: overlap.ln() / (d.cos() - 1.0),
        }
    }

    /// Number of basis functions K.
    pub fn count(&self) -> usize {
        match self {
            Basis::TimeGaussian { count, .. } | Basis::VonMises { count, .. } => *count,
            Basis::PhaseGaussian { centres, .. } => centres.len(),
        }
    }

    /// Checks a loaded basis (sizes, finite positive widths).
    pub fn validate(&self) -> Result<(), String> {
        let ok = |v: f64| v.is_finite() && v > 0.0;
        match self {
            Basis::TimeGaussian { count, h } | Basis::VonMises { count, h } => {
                if *count < 2 {
                    return Err(format!("basis count {count}; at least 2 are needed"));
                }
                if !ok(*h) || *h > 1e12 {
                    return Err(format!("basis width {h}; a finite value > 0 is needed"));
                }
            }
            Basis::PhaseGaussian { centres, widths } => {
                if centres.len() < 2 || centres.len() != widths.len() {
                    return Err("basis centres and widths must have the same length ≥ 2".into());
                }
                if centres.iter().any(|c| !c.is_finite()) || widths.iter().any(|w| !ok(*w)) {
                    return Err("basis centres must be finite and widths finite > 0".into());
                }
            }
        }
        Ok(())
    }

    /// A window large enough for every evaluation of this basis.
    pub fn window(&self) -> Window {
        let k = self.count();
        Window {
            val: vec![0.0; k],
            ranges: [(0, 0), (0, 0)],
            inv_sum: 0.0,
            plan: self.plan(),
            u: vec![0.0; k],
            walk: Walk::NEW,
        }
    }

    /// Advances a [`Basis::TimeGaussian`] evaluation from the previous
    /// phase time to `s_new = s_old + ds` without `exp` in the common case:
    /// inside the active window `ψ_i(s + ds) = ψ_i(s) u_i` with
    /// `u_i = exp(−h (2 (s − c_i) ds + ds²))` and `u_i ← u_i exp(−2 h ds²)`.
    /// A centre entering the window (within `sqrt(CUTOFF/h)` of s) is
    /// initialised exactly; the whole window is recomputed exactly when `ds`
    /// changes, at the clamp `s = 1`, and every 1024 steps (rounding drift
    /// stays below 1e-13). Other bases: same as [`Basis::eval`].
    /// Allocation-free.
    pub fn advance(&self, s_new: f64, ds: f64, win: &mut Window) {
        if self.march(s_new, ds, win) {
            let (a, b) = win.ranges[0];
            let sum: f64 = win.val[a..b].iter().sum();
            win.set_sum(sum);
        }
    }

    /// [`Basis::advance`] followed by [`Window::normalised_all`], the sum
    /// `Σ ψ_i` taken in the same pass over the window as the weighted sums.
    /// Allocation-free.
    #[inline]
    pub fn advance_normalised_all(
        &self,
        s_new: f64,
        ds: f64,
        win: &mut Window,
        wt: &[f64],
        scale: f64,
        out: &mut [f64],
    ) {
        if !self.march(s_new, ds, win) {
            win.normalised_all(wt, scale, out);
            return;
        }
        let (a, b) = win.ranges[0];
        let val = &win.val[a..b];
        let d = out.len();
        let sum = match d {
            1 => fused::<1>(val, &wt[a..b], out),
            2 => fused::<2>(val, &wt[2 * a..2 * b], out),
            3 => fused::<3>(val, &wt[3 * a..3 * b], out),
            4 => fused::<4>(val, &wt[4 * a..4 * b], out),
            _ => {
                out.iter_mut().for_each(|o| *o = 0.0);
                let mut sum = 0.0;
                for (v, row) in val.iter().zip(wt[a * d..b * d].chunks_exact(d)) {
                    sum += v;
                    for (o, w) in out.iter_mut().zip(row) {
                        *o += v * w;
                    }
                }
                sum
            }
        };
        win.set_sum(sum);
        let c = scale * win.inv_sum;
        out.iter_mut().for_each(|o| *o *= c);
    }

    /// The marching part of [`Basis::advance`]: updates `win.val` and the
    /// window range; `false` (after a plain [`Basis::eval`]) for other bases.
    /// The window is walked by [`Walk::span`], the walk of the fused march
    /// of the discrete runner (`march.rs`): the same values.
    #[inline]
    fn march(&self, s_new: f64, ds: f64, win: &mut Window) -> bool {
        let (Basis::TimeGaussian { count, h }, Plan::Time { d, r, .. }) = (self, &win.plan) else {
            self.eval(s_new, win);
            return false;
        };
        let g = Grid {
            k: *count,
            h: *h,
            d: *d,
            r: *r,
        };
        let sp = win.walk.span(&g, s_new, ds);
        if sp.march {
            let m = sp.lo..sp.m_end;
            for (p, u) in win.val[m.clone()].iter_mut().zip(&mut win.u[m]) {
                *p *= *u;
                *u *= sp.v;
            }
        }
        for i in sp.e_lo..sp.hi + 1 {
            [win.val[i], win.u[i]] = sp.exact(i);
        }
        win.ranges = [(sp.lo, sp.hi + 1), (0, 0)];
        true
    }

    fn plan(&self) -> Plan {
        match self {
            Basis::TimeGaussian { count, h } => {
                let d = 1.0 / (*count as f64 - 1.0);
                Plan::Time {
                    d,
                    q: (-2.0 * h * d * d).exp(),
                    r: (CUTOFF / h).sqrt(),
                }
            }
            Basis::PhaseGaussian { .. } => Plan::Direct,
            Basis::VonMises { count, h } => {
                let d = std::f64::consts::TAU / *count as f64;
                // Half-window m: every centre within angle acos(1 − CUTOFF/h)
                // of φ; the nearest centre is at most d/2 away, so offsets
                // o with o d − d/2 < acos(..) are needed.
                let c = 1.0 - CUTOFF / h;
                let m = if c <= -1.0 {
                    *count
                } else {
                    ((c.acos() / d) + 0.5).floor() as usize
                };
                let (cos, sin) = (0..*count)
                    .map(|i| {
                        let a = d * i as f64;
                        (a.cos(), a.sin())
                    })
                    .unzip();
                Plan::VonMises {
                    d,
                    half: if 2 * m + 1 >= *count { usize::MAX } else { m },
                    cos,
                    sin,
                }
            }
        }
    }

    /// Evaluates the basis at `arg` (s for [`Basis::TimeGaussian`], x for
    /// [`Basis::PhaseGaussian`], φ for [`Basis::VonMises`]) into `win`.
    /// Allocation-free.
    pub fn eval(&self, arg: f64, win: &mut Window) {
        let (sp, cp) = match self {
            Basis::VonMises { .. } => arg.sin_cos(),
            _ => (0.0, 1.0),
        };
        self.eval_sin_cos(arg, sp, cp, win);
    }

    /// As [`Basis::eval`], with `sin φ`, `cos φ` given by the caller (a
    /// rhythmic runner rotates them step by step instead of calling
    /// `sin_cos`); ignored by the Gaussian bases.
    pub fn eval_sin_cos(&self, arg: f64, sp: f64, cp: f64, win: &mut Window) {
        win.walk.invalidate();
        let val = &mut win.val;
        let mut sum = 0.0;
        match (self, &win.plan) {
            (Basis::TimeGaussian { count, h }, Plan::Time { d, q, .. }) => {
                let k_max = count - 1;
                let s = if arg.is_nan() {
                    0.0
                } else {
                    arg.clamp(0.0, 1.0)
                };
                let k = ((s / d).round() as usize).min(k_max);
                let e = k as f64 * d - s;
                let pk = (-h * e * e).exp();
                // ψ_{i+1}/ψ_i = exp(−h(2 e_i d + d²)) =: a_i with a_{i+1} = a_i q;
                // downwards ψ_{i−1}/ψ_i = b_i with b_k = q/a_k, b_{i−1} = b_i q.
                let a0 = (-h * (2.0 * e * d + d * d)).exp();
                let floor = pk * (-CUTOFF).exp();
                val[k] = pk;
                sum += pk;
                let (mut p, mut b, mut lo) = (pk, q / a0, k);
                while lo > 0 {
                    p *= b;
                    if p < floor {
                        break;
                    }
                    b *= q;
                    lo -= 1;
                    val[lo] = p;
                    sum += p;
                }
                let (mut p, mut a, mut hi) = (pk, a0, k);
                while hi < k_max {
                    p *= a;
                    if p < floor {
                        break;
                    }
                    a *= q;
                    hi += 1;
                    val[hi] = p;
                    sum += p;
                }
                win.ranges = [(lo, hi + 1), (0, 0)];
            }
            (Basis::PhaseGaussian { centres, widths }, Plan::Direct) => {
                for ((v, c), h) in val.iter_mut().zip(centres).zip(widths) {
                    *v = (-h * (arg - c) * (arg - c)).exp();
                    sum += *v;
                }
                win.ranges = [(0, centres.len()), (0, 0)];
            }
            (
                Basis::VonMises { count, h },
                Plan::VonMises {
                    d,
                    half,
                    cos: cc,
                    sin: sc,
                },
            ) => {
                let n = *count;
                let mut put = |i: usize| {
                    let v = (h * (cp * cc[i] + sp * sc[i] - 1.0)).exp();
                    val[i] = v;
                    v
                };
                if *half == usize::MAX {
                    for i in 0..n {
                        sum += put(i);
                    }
                    win.ranges = [(0, n), (0, 0)];
                } else {
                    let k = ((arg.rem_euclid(std::f64::consts::TAU) / d).round() as usize) % n;
                    let lo = (k + n - half) % n;
                    let hi = (k + half) % n; // inclusive
                    if lo <= hi {
                        for i in lo..=hi {
                            sum += put(i);
                        }
                        win.ranges = [(lo, hi + 1), (0, 0)];
                    } else {
                        for i in lo..n {
                            sum += put(i);
                        }
                        for i in 0..=hi {
                            sum += put(i);
                        }
                        win.ranges = [(lo, n), (0, hi + 1)];
                    }
                }
            }
            _ => win.ranges = [(0, 0), (0, 0)],
        }
        win.inv_sum = if sum > 0.0 && sum.is_finite() {
            1.0 / sum
        } else {
            0.0
        };
    }
}

/// `out = Σ ψ_i w_i` (rows of `D` weights) and the returned `Σ ψ_i`, one pass.
#[inline]
fn fused<const D: usize>(val: &[f64], wt: &[f64], out: &mut [f64]) -> f64 {
    let mut acc = [0.0; D];
    let mut sum = 0.0;
    for (v, row) in val.iter().zip(wt.chunks_exact(D)) {
        sum += v;
        for q in 0..D {
            acc[q] += v * row[q];
        }
    }
    out.copy_from_slice(&acc);
    sum
}

#[derive(Debug, Clone)]
enum Plan {
    Time {
        d: f64,
        q: f64,
        /// Window half-width `sqrt(CUTOFF/h)` of [`Basis::advance`].
        r: f64,
    },
    Direct,
    VonMises {
        d: f64,
        half: usize,
        cos: Vec<f64>,
        sin: Vec<f64>,
    },
}

/// The active basis functions of one evaluation (preallocated scratch):
/// `val[i] = ψ_i` for `i` in up to two index ranges.
#[derive(Debug, Clone)]
pub struct Window {
    val: Vec<f64>,
    ranges: [(usize, usize); 2],
    inv_sum: f64,
    plan: Plan,
    /// Per-basis step ratios of [`Basis::advance`].
    u: Vec<f64>,
    /// The phase walk of [`Basis::advance`] (invalid after an evaluation).
    walk: Walk,
}

impl Window {
    /// The normalised weighted sum `Σ ψ_i w_i / Σ ψ_i` over the window
    /// (`weights` holds one dimension's K weights); 0 if all ψ vanish.
    #[inline]
    pub fn normalised(&self, weights: &[f64]) -> f64 {
        // Four partial sums: independent chains instead of one long one.
        let mut acc = [0.0; 4];
        for &(a, b) in &self.ranges {
            let (v, w) = (&self.val[a..b], &weights[a..b]);
            let mut vc = v.chunks_exact(4);
            let mut wc = w.chunks_exact(4);
            for (v4, w4) in (&mut vc).zip(&mut wc) {
                for q in 0..4 {
                    acc[q] += v4[q] * w4[q];
                }
            }
            for (x, y) in vc.remainder().iter().zip(wc.remainder()) {
                acc[0] += x * y;
            }
        }
        ((acc[0] + acc[1]) + (acc[2] + acc[3])) * self.inv_sum
    }

    /// `out[d] = scale Σ ψ_i w_{i,d} / Σ ψ_i` for every dimension at once
    /// (the basis values are shared by all dimensions); `wt` holds the
    /// weights transposed, `K × D` row-major with `D = out.len()`.
    #[inline]
    pub fn normalised_all(&self, wt: &[f64], scale: f64, out: &mut [f64]) {
        match out.len() {
            1 => self.sums::<1>(wt, out),
            2 => self.sums::<2>(wt, out),
            3 => self.sums::<3>(wt, out),
            4 => self.sums::<4>(wt, out),
            6 => self.sums::<6>(wt, out),
            d => {
                out.iter_mut().for_each(|o| *o = 0.0);
                for &(a, b) in &self.ranges {
                    for (v, row) in self.val[a..b].iter().zip(wt[a * d..b * d].chunks_exact(d)) {
                        for (o, w) in out.iter_mut().zip(row) {
                            *o += v * w;
                        }
                    }
                }
            }
        }
        let c = scale * self.inv_sum;
        out.iter_mut().for_each(|o| *o *= c);
    }

    #[inline]
    fn sums<const D: usize>(&self, wt: &[f64], out: &mut [f64]) {
        let mut acc = [0.0; D];
        for &(a, b) in &self.ranges {
            for (v, row) in self.val[a..b].iter().zip(wt[a * D..b * D].chunks_exact(D)) {
                for q in 0..D {
                    acc[q] += v * row[q];
                }
            }
        }
        out.copy_from_slice(&acc);
    }

    fn set_sum(&mut self, sum: f64) {
        self.inv_sum = if sum > 0.0 && sum.is_finite() {
            1.0 / sum
        } else {
            0.0
        };
    }

    /// `(index, ψ_i)` of the active basis functions (unnormalised).
    pub fn active(&self) -> impl Iterator<Item = (usize, f64)> + '_ {
        self.ranges
            .iter()
            .flat_map(move |&(a, b)| (a..b).map(move |i| (i, self.val[i])))
    }

    /// `1 / Σ ψ_i` (0 if all vanish).
    pub fn inv_sum(&self) -> f64 {
        self.inv_sum
    }
}

#[cfg(test)]
mod tests {
    use super::*;

    fn direct(b: &Basis, arg: f64) -> Vec<f64> {
        match b {
            Basis::TimeGaussian { count, h } => (0..*count)
                .map(|i| {
                    let c = i as f64 / (*count as f64 - 1.0);
                    let s = arg.clamp(0.0, 1.0);
                    (-h * (s - c) * (s - c)).exp()
                })
                .collect(),
            Basis::VonMises { count, h } => (0..*count)
                .map(|i| {
                    let c = std::f64::consts::TAU * i as f64 / *count as f64;
                    (h * ((arg - c).cos() - 1.0)).exp()
                })
                .collect(),
            Basis::PhaseGaussian { centres, widths } => centres
                .iter()
                .zip(widths)
                .map(|(c, h)| (-h * (arg - c) * (arg - c)).exp())
                .collect(),
        }
    }

    fn check(b: &Basis, args: &[f64]) {
        let mut w = b.window();
        let weights: Vec<f64> = (0..b.count()).map(|i| (i as f64 * 0.7).sin()).collect();
        for &a in args {
            b.eval(a, &mut w);
            let d = direct(b, a);
            let sum: f64 = d.iter().sum();
            let want: f64 = d.iter().zip(&weights).map(|(p, w)| p * w).sum::<f64>() / sum;
            let got = w.normalised(&weights);
            assert!((got - want).abs() < 1e-13, "{b:?} at {a}: {got} vs {want}");
            for (i, v) in w.active() {
                assert!(
                    (v - d[i]).abs() <= 1e-12 * d[i].max(1e-300),
                    "{i}: {v} {}",
                    d[i]
                );
            }
        }
    }

    #[test]
    fn time_gaussian_recurrence_matches_direct() {
        let args: Vec<f64> = (0..=240).map(|i| i as f64 / 200.0 - 0.1).collect();
        check(&Basis::time_gaussian(50, 0.5), &args);
        check(&Basis::time_gaussian(5, 0.9), &args);
        check(&Basis::time_gaussian(2, 0.1), &args);
    }

    #[test]
    fn time_gaussian_advance_matches_direct() {
        for (k, ov) in [(50, 0.5), (5, 0.9), (200, 0.3)] {
            let b = Basis::time_gaussian(k, ov);
            let mut w = b.window();
            let mut w2 = b.window();
            let weights: Vec<f64> = (0..k).map(|i| (i as f64 * 0.7).sin()).collect();
            let mut s = 0.0;
            let mut ds = 0.0007;
            b.eval(0.0, &mut w);
            b.eval(0.0, &mut w2);
            for step in 0..5000 {
                if step == 700 {
                    ds = 0.0003; // duration change
                }
                s += ds;
                b.advance(s, ds, &mut w);
                // The fused path on its own window (weights of 2 dims, K × D).
                let wt: Vec<f64> = weights.iter().flat_map(|v| [*v, -2.0 * v]).collect();
                let mut out = [0.0; 2];
                b.advance_normalised_all(s, ds, &mut w2, &wt, 0.5, &mut out);
                let d = direct(&b, s);
                let sum: f64 = d.iter().sum();
                let want: f64 = d.iter().zip(&weights).map(|(p, w)| p * w).sum::<f64>() / sum;
                let got = w.normalised(&weights);
                assert!(
                    (got - want).abs() < 1e-11,
                    "K {k} step {step}: {got} vs {want}"
                );
                assert!((out[0] - 0.5 * want).abs() < 1e-11, "{out:?} {want}");
                assert!((out[1] + want).abs() < 1e-11, "{out:?} {want}");
            }
        }
    }

    #[test]
    fn von_mises_window_matches_direct() {
        let args: Vec<f64> = (0..=300).map(|i| i as f64 * 0.05 - 1.0).collect();
        check(&Basis::von_mises(50, 0.5), &args);
        check(&Basis::von_mises(8, 0.5), &args);
        check(&Basis::von_mises(200, 0.9), &args);
    }

    #[test]
    fn phase_gaussian_mp_widths() {
        let b = Basis::phase_gaussian_mp(10, -(0.01f64.ln()), 0.8);
        let Basis::PhaseGaussian { centres, widths } = &b else {
            unreachable!()
        };
        assert_eq!(centres[0], 1.0);
        assert!((centres[9] - 0.01).abs() < 1e-15);
        // ψ_i(c_{i+1}) = overlap.
        let v = (-widths[3] * (centres[4] - centres[3]).powi(2)).exp();
        assert!((v - 0.8).abs() < 1e-14);
        assert_eq!(widths[9], widths[8]);
        check(&b, &[1.0, 0.5, 0.1, 0.01, 0.0]);
    }
}
