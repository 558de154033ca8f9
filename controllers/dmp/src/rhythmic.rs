//! Rhythmic DMP (Ijspeert, Nakanishi, Schaal 2002, "Learning rhythmic
//! movements by demonstration using nonlinear oscillators", IROS; notation
//! of Ijspeert et al. 2013 §2.1.2).
//!
//! Phase oscillator `τ φ̇ = 1` with `τ = T/(2π)` (T the period);
//! transformation system `τ ż = α (β (g − y) − z) + f(φ)`, `τ ẏ = z`, with
//! `g` the anchor (centre of oscillation); forcing term
//! `f(φ) = r Σ ψ_i w_i / Σ ψ_i`, von Mises basis
//! `ψ_i = exp(h (cos(φ − c_i) − 1))`; `r` the amplitude scale (1 as
//! demonstrated). Being a stable linear system driven by a periodic input,
//! it converges onto the limit cycle from any start.

use std::f64::consts::TAU as TWO_PI;

use serde::{Deserialize, Serialize};
use taskframe_core::primitive::{check_dims, PrimitiveRunner, StepError};

use crate::basis::Basis;
use crate::rk4::Rk4Map;

/// Shortest period a rhythmic DMP accepts, s (beyond it `1/τ²` overflows
/// towards infinity in the step).
pub const MIN_PERIOD_S: f64 = 1e-6;
/// Longest period a rhythmic DMP accepts, s.
pub const MAX_PERIOD_S: f64 = 1e9;

/// Minimum size of a rhythmic runner's forcing table (phases per period).
///
/// **Choice:** the runner does not evaluate the von Mises basis each step
/// (≈ 15 `exp` at K = 50); it tabulates `Σψw/Σψ` once on `K·⌈TABLE/K⌉`
/// phases (1050 for K = 50) and interpolates with 4-point cubic Lagrange.
/// The basis is band-limited (Gaussian-like of width `1/√h`), so the
/// interpolation error is below 1e-6 of the forcing amplitude for the
/// defaults (tested).
pub const TABLE: usize = 1024;

/// Below this value a von Mises term is left out of the table (as the
/// basis evaluation leaves out terms below `exp(−30)` of the nearest).
const TABLE_FLOOR: f64 = 9.357_622_968_840_175e-14; // exp(−30)

/// The normalised von Mises basis on a uniform periodic grid of `n = K·m`
/// phases `φ_j = 2π j/n`, `m` grid steps between neighbouring centres.
///
/// With `δ = 2π/n`, `φ_j − c_i = (j − i m) δ`, so the normalised feature
/// `X_ij = ψ_i(φ_j)/Σ_k ψ_k(φ_j)` is one kernel shifted by `i m`:
/// `X_ij = g(j − i m)`, `g(o) = E(o)/S(o mod m)`, with
/// `E(o) = exp(−2h sin²(o δ/2))` (= `exp(h (cos(oδ) − 1))`) and
/// `S(r) = Σ_i E(r − i m)` (the basis sum depends on `j mod m` only).
/// Building it costs one `exp` per offset within the basis window instead
/// of one per sample and basis function. Terms below `exp(−30)` are left
/// out, as in [`Basis::eval`](crate::basis::Basis::eval).
#[derive(Debug, Clone)]
pub(crate) struct GridKernel {
    /// Grid size `n = K m`.
    pub(crate) n: usize,
    /// Grid steps between centres.
    pub(crate) m: usize,
    /// Lowest offset is `−lo`; the highest `len − 1 − lo`.
    pub(crate) lo: usize,
    /// `g(o)` at index `o + lo`: each cyclic offset once, zero-free ends.
    pub(crate) g: Vec<f64>,
}

impl GridKernel {
    /// The kernel of `K` von Mises functions of concentration `h` on a grid
    /// with `m` steps between centres.
    pub(crate) fn new(h: f64, k: usize, m: usize) -> GridKernel {
        let n = k * m;
        let delta = TWO_PI / n as f64;
        let mut e: Vec<f64> = Vec::with_capacity(n / 2 + 1);
        for o in 0..=n / 2 {
            let sh = (0.5 * delta * o as f64).sin();
            let v = (-2.0 * h * sh * sh).exp();
            if v < TABLE_FLOOR && o > 0 {
                break;
            }
            e.push(v);
        }
        let o_max = e.len() - 1;
        // Every cyclic offset once: −lo ..= hi covers at most n offsets.
        let lo = o_max.min((n - 1) / 2);
        let hi = o_max.min(n / 2);
        // Residue of offset o = t − lo modulo m, stepped without division.
        let r0 = (m - lo % m) % m;
        let mut s = vec![0.0; m];
        let mut r = r0;
        for t in 0..=lo + hi {
            s[r] += e[t.abs_diff(lo)];
            r = if r + 1 == m { 0 } else { r + 1 };
        }
        let mut r = r0;
        let g = (0..=lo + hi)
            .map(|t| {
                let sum = s[r];
                r = if r + 1 == m { 0 } else { r + 1 };
                if sum > 0.0 && sum.is_finite() {
                    e[t.abs_diff(lo)] / sum
                } else {
                    0.0
                }
            })
            .collect();
        GridKernel { n, m, lo, g }
    }

    /// Number of stored offsets `L`.
    pub(crate) fn len(&self) -> usize {
        self.g.len()
    }

    /// `c(q) = Σ_j g(j) g(j − q m)` (cyclic) for `q = 0..K`: the first row of
    /// the circulant Gram matrix `X Xᵀ` (`(X Xᵀ)_il = c((l − i) mod K)`).
    pub(crate) fn gram_row(&self) -> Vec<f64> {
        let (n, m, l) = (self.n, self.m, self.len());
        let k = n / m;
        // g cyclic and padded: gp[u] = g at cyclic offset (u mod n).
        let mut gp = vec![0.0; n + l];
        let mut u = (n - self.lo) % n;
        for &v in &self.g {
            gp[u] = v;
            u = if u + 1 == n { 0 } else { u + 1 };
        }
        let (cyc, pad) = gp.split_at_mut(n);
        for (p, c) in pad.iter_mut().zip(cyc.iter().cycle()) {
            *p = *c;
        }
        (0..k)
            .map(|q| {
                let shift = q * m;
                if shift.min(n - shift) > l - 1 {
                    return 0.0;
                }
                // Σ_t g[t] · g(t − lo − q m), the second factor at cyclic
                // offset (t − lo − q m) mod n = s + t.
                let s = (2 * n - self.lo - shift) % n;
                dot(&self.g, &gp[s..s + l])
            })
            .collect()
    }
}

/// `Σ a_i b_i` (over the shorter slice) with eight independent
/// accumulators, so that the sum vectorises; the summation order differs
/// from a left-to-right loop (rounding only).
pub(crate) fn dot(a: &[f64], b: &[f64]) -> f64 {
    let n = a.len().min(b.len());
    let (a, b) = (&a[..n], &b[..n]);
    let mut acc = [0.0f64; 8];
    let (ca, cb) = (a.chunks_exact(8), b.chunks_exact(8));
    let (ra, rb) = (ca.remainder(), cb.remainder());
    for (x, y) in ca.zip(cb) {
        let x: &[f64; 8] = x.try_into().expect("chunk of 8");
        let y: &[f64; 8] = y.try_into().expect("chunk of 8");
        for i in 0..8 {
            acc[i] += x[i] * y[i];
        }
    }
    let mut s = ((acc[0] + acc[4]) + (acc[1] + acc[5])) + ((acc[2] + acc[6]) + (acc[3] + acc[7]));
    for (x, y) in ra.iter().zip(rb) {
        s += x * y;
    }
    s
}

/// The forcing table of a rhythmic state (see [`TABLE`]): row-major
/// `n × D` with `n = K·⌈TABLE/K⌉` phases `φ_j = 2π j/n`:
/// `T_j = Σ_i g(j − i m) w_i` with the [`GridKernel`] `g`, accumulated
/// per centre over its window (a contiguous multiply-add).
pub fn forcing_table(st: &RhythmicState) -> Vec<f64> {
    let d = st.dims;
    let k = st.basis.count();
    let Basis::VonMises { h, .. } = st.basis else {
        return vec![0.0; TABLE * d];
    };
    let m = TABLE.div_ceil(k);
    let kern = GridKernel::new(h, k, m);
    let (n, l) = (kern.n, kern.len());
    let mut t = vec![0.0; n * d];
    let mut acc = vec![0.0; n + l];
    for i in 0..d {
        acc.iter_mut().for_each(|v| *v = 0.0);
        // acc[i m + t] holds row (i m + t − lo) mod n.
        for (c, &w) in st.weights[i * k..(i + 1) * k].iter().enumerate() {
            for (a, g) in acc[c * m..c * m + l].iter_mut().zip(&kern.g) {
                *a += g * w;
            }
        }
        // Fold the padding: acc[u] is row (u − lo) mod n.
        let mut row = (n - kern.lo) % n;
        for &v in &acc {
            t[row * d + i] += v;
            row = if row + 1 == n { 0 } else { row + 1 };
        }
    }
    t
}

/// The fitted, serialisable state of a rhythmic DMP.
#[derive(Debug, Clone, PartialEq, Serialize, Deserialize)]
#[serde(deny_unknown_fields)]
pub struct RhythmicState {
    /// Number of dimensions D (they share one oscillator).
    pub dims: usize,
    /// Demonstrated period T, s.
    pub period: f64,
    /// Spring gain α.
    pub alpha: f64,
    /// Damper ratio β.
    pub beta: f64,
    /// The von Mises basis.
    pub basis: Basis,
    /// Weights, `D × K` row-major.
    pub weights: Vec<f64>,
    /// Demonstrated anchor g (mean over the period) per dimension.
    pub anchor: Vec<f64>,
    /// Demonstrated amplitude (half the range) per dimension, for reference.
    pub amplitude: Vec<f64>,
    /// Demonstrated value at φ = 0 per dimension.
    pub start: Vec<f64>,
}

impl RhythmicState {
    /// Checks a (loaded) state for consistency.
    pub fn validate(&self) -> Result<(), String> {
        self.basis.validate()?;
        if !matches!(self.basis, Basis::VonMises { .. }) {
            return Err("a rhythmic DMP needs a von_mises basis".into());
        }
        let d = self.dims;
        let k = self.basis.count();
        if d == 0 {
            return Err("dims must be ≥ 1".into());
        }
        if self.weights.len() != d * k {
            return Err(format!(
                "weights has {} values; dims × basis count = {}",
                self.weights.len(),
                d * k
            ));
        }
        for (name, v) in [
            ("anchor", &self.anchor),
            ("amplitude", &self.amplitude),
            ("start", &self.start),
        ] {
            if v.len() != d {
                return Err(format!("{name} has {} values; dims = {d}", v.len()));
            }
        }
        let all = self
            .weights
            .iter()
            .chain(&self.anchor)
            .chain(&self.amplitude)
            .chain(&self.start);
        if all.into_iter().any(|v| !v.is_finite()) {
            return Err("all weights, anchors and starts must be finite".into());
        }
        for (name, v) in [
            ("period", self.period),
            ("alpha", self.alpha),
            ("beta", self.beta),
        ] {
            if !(v.is_finite() && v > 0.0) {
                return Err(format!("{name} = {v}; a finite value > 0 is needed"));
            }
        }
        if !(MIN_PERIOD_S..=MAX_PERIOD_S).contains(&self.period) {
            return Err(format!(
                "period = {} s; allowed {MIN_PERIOD_S} to {MAX_PERIOD_S} s",
                self.period
            ));
        }
        if let Basis::VonMises { count, h } = self.basis {
            // Halfway between two centres the nearest function must stay
            // well above the exp(−30) cut-off, or the normalised basis has
            // holes (`2h sin²(π/2K)` ≤ 25; any overlap ≥ 1e-6 gives ≤ 7).
            let half = (std::f64::consts::PI / (2.0 * count as f64)).sin();
            if 2.0 * h * half * half > 25.0 {
                return Err(format!(
                    "von_mises basis too narrow (h = {h} for {count} functions): halfway between centres it falls below exp(−25)"
                ));
            }
        }
        Ok(())
    }
}

/// A running rhythmic DMP; `step` is allocation-free.
#[derive(Debug, Clone)]
pub struct RhythmicRunner {
    st: RhythmicState,
    /// `Σ ψ_i w_i / Σ ψ_i` per dimension on `n_table` phases
    /// `2π j/n_table`, row-major `n_table × D` (see [`forcing_table`]).
    table: Vec<f64>,
    n_table: usize,
    tau: f64,
    /// `1/τ`.
    inv_tau: f64,
    /// Table rows per radian, `n_table/(2π)`.
    rows_per_rad: f64,
    scale: f64,
    inv_tau2: f64,
    /// The RK4 step as an affine map (see `rk4.rs`).
    rk: Rk4Map,
    t: f64,
    phi: f64,
    anchor: Vec<f64>,
    y: Vec<f64>,
    v: Vec<f64>,
    f_now: Vec<f64>,
    f_next: Vec<f64>,
}

impl RhythmicRunner {
    /// A runner at the demonstrated start, anchor and period.
    pub fn new(state: &RhythmicState) -> Result<RhythmicRunner, String> {
        state.validate()?;
        let d = state.dims;
        let mut r = RhythmicRunner {
            table: Vec::new(),
            n_table: 0,
            tau: state.period / TWO_PI,
            inv_tau: TWO_PI / state.period,
            rows_per_rad: 0.0,
            inv_tau2: (TWO_PI / state.period).powi(2),
            rk: Rk4Map::new(),
            scale: 1.0,
            t: 0.0,
            phi: 0.0,
            anchor: state.anchor.clone(),
            y: state.start.clone(),
            v: vec![0.0; d],
            f_now: vec![0.0; d],
            f_next: vec![0.0; d],
            st: state.clone(),
        };
        r.table = forcing_table(state);
        r.n_table = r.table.len() / d;
        r.rows_per_rad = r.n_table as f64 / TWO_PI;
        r.forcing_at(0.0, true);
        Ok(r)
    }

    /// The fitted state.
    pub fn state(&self) -> &RhythmicState {
        &self.st
    }

    /// The normalised forcing at φ by periodic 4-point (cubic Lagrange)
    /// interpolation of the table.
    fn forcing_at(&mut self, phi: f64, now: bool) {
        let d = self.st.dims;
        let nt = self.n_table;
        // φ is kept in [0, 2π) by the caller; wrap again only if not.
        let phi = if (0.0..TWO_PI).contains(&phi) {
            phi
        } else {
            phi.rem_euclid(TWO_PI)
        };
        let u = phi * self.rows_per_rad;
        let i = (u as usize).min(nt - 1);
        let w = crate::fit::lagrange4(u - i as f64);
        // Rows i − 1, i, i + 1, i + 2 (periodic), without division.
        let prev = if i == 0 { nt - 1 } else { i - 1 };
        let next = if i + 1 >= nt { i + 1 - nt } else { i + 1 };
        let next2 = if i + 2 >= nt { i + 2 - nt } else { i + 2 };
        let rows = [prev * d, i * d, next * d, next2 * d];
        let out = if now {
            &mut self.f_now
        } else {
            &mut self.f_next
        };
        let t = &self.table;
        for (k, o) in out.iter_mut().enumerate() {
            *o = w[0] * t[rows[0] + k]
                + w[1] * t[rows[1] + k]
                + w[2] * t[rows[2] + k]
                + w[3] * t[rows[3] + k];
        }
    }
}

impl PrimitiveRunner for RhythmicRunner {
    fn dims(&self) -> usize {
        self.st.dims
    }

    fn periodic(&self) -> bool {
        true
    }

    fn reset(&mut self, start: &[f64]) -> Result<(), StepError> {
        check_dims(self.st.dims, start.len())?;
        if start.iter().any(|v| !v.is_finite()) {
            return Err(StepError::InvalidValue("start"));
        }
        self.y.copy_from_slice(start);
        self.v.iter_mut().for_each(|v| *v = 0.0);
        self.t = 0.0;
        self.phi = 0.0;
        self.forcing_at(0.0, true);
        Ok(())
    }

    /// Moves the anchor (centre of oscillation).
    fn set_goal(&mut self, goal: &[f64]) -> Result<(), StepError> {
        check_dims(self.st.dims, goal.len())?;
        if goal.iter().any(|v| !v.is_finite()) {
            return Err(StepError::InvalidValue("anchor"));
        }
        self.anchor.copy_from_slice(goal);
        Ok(())
    }

    /// Frequency modulation: the new period T, `τ = T/(2π)`.
    fn set_duration(&mut self, duration_s: f64) -> Result<(), StepError> {
        if !(MIN_PERIOD_S..=MAX_PERIOD_S).contains(&duration_s) {
            return Err(StepError::InvalidValue("period (must be 1e-6 to 1e9 s)"));
        }
        self.tau = duration_s / TWO_PI;
        self.inv_tau = 1.0 / self.tau;
        self.inv_tau2 = self.inv_tau * self.inv_tau;
        Ok(())
    }

    /// Amplitude modulation: `r` multiplies the forcing term, so the
    /// oscillation about the anchor scales by `r`.
    fn set_amplitude(&mut self, scale: f64) -> Result<(), StepError> {
        if !scale.is_finite() {
            return Err(StepError::InvalidValue("amplitude scale"));
        }
        self.scale = scale;
        Ok(())
    }

    /// RK4 on `(y, ẏ)` with the forcing at the step's ends (from the table,
    /// see [`TABLE`]) and its midpoint value interpolated linearly.
    fn step(
        &mut self,
        dt: f64,
        y: &mut [f64],
        yd: &mut [f64],
        ydd: &mut [f64],
    ) -> Result<(), StepError> {
        let d = self.st.dims;
        check_dims(d, y.len())?;
        check_dims(d, yd.len())?;
        check_dims(d, ydd.len())?;
        if !(dt.is_finite() && dt > 0.0) {
            return Err(StepError::InvalidValue("dt (must be finite and > 0)"));
        }
        let dphi = dt * self.inv_tau;
        // φ in [0, 2π): one subtraction for a step below a period.
        let mut phi_new = self.phi + dphi;
        if phi_new >= TWO_PI {
            phi_new -= TWO_PI;
            if phi_new >= TWO_PI {
                phi_new = phi_new.rem_euclid(TWO_PI);
            }
        }
        self.forcing_at(phi_new, false);
        // ÿ = −A y − B ẏ + u, u = (α β g + r f)/τ² (the RK4 step as an
        // affine map, rk4.rs); the forcing at the midpoint is the mean of
        // its ends.
        let (a, b) = (self.st.alpha, self.st.beta);
        let (ca, cb) = (a * b * self.inv_tau2, a * self.inv_tau);
        self.rk.update(dt, ca, cb);
        let fs = self.scale * self.inv_tau2;
        let rk = &self.rk;
        let state = self.y.iter_mut().zip(self.v.iter_mut());
        let inputs = self.anchor.iter().zip(self.f_now.iter().zip(&self.f_next));
        let outputs = y.iter_mut().zip(yd.iter_mut().zip(ydd.iter_mut()));
        for (((ys, vs), (anchor, (&f0, &f1))), (yo, (ydo, yddo))) in state.zip(inputs).zip(outputs)
        {
            let g = ca * anchor;
            let (u0, u1) = (g + fs * f0, g + fs * f1);
            let um = g + fs * (0.5 * (f0 + f1));
            let (yn, vn) = rk.apply(*ys, *vs, u0, um, u1);
            *ys = yn;
            *vs = vn;
            *yo = yn;
            *ydo = vn;
            *yddo = -ca * yn - cb * vn + u1;
        }
        self.t += dt;
        self.phi = phi_new;
        std::mem::swap(&mut self.f_now, &mut self.f_next);
        Ok(())
    }

    fn phase(&self) -> f64 {
        self.phi / TWO_PI
    }

    fn time(&self) -> f64 {
        self.t
    }
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn table_nodes_match_direct_basis() {
        // Any K (dividing TABLE or not), narrow and wide functions.
        for (k, ov, dims) in [
            (50, 0.5, 3),
            (8, 0.5, 1),
            (7, 0.95, 2),
            (200, 0.9, 2),
            (3, 0.3, 1),
        ] {
            let basis = Basis::von_mises(k, ov);
            let weights: Vec<f64> = (0..dims * k)
                .map(|i| ((i * 7919) % 13) as f64 / 13.0 - 0.4)
                .collect();
            let st = RhythmicState {
                dims,
                period: 1.0,
                alpha: 25.0,
                beta: 6.25,
                basis: basis.clone(),
                weights: weights.clone(),
                anchor: vec![0.0; dims],
                amplitude: vec![1.0; dims],
                start: vec![0.0; dims],
            };
            let t = forcing_table(&st);
            let n = t.len() / dims;
            assert_eq!(n, k * TABLE.div_ceil(k));
            let mut win = basis.window();
            for j in 0..n {
                basis.eval(TWO_PI * j as f64 / n as f64, &mut win);
                for d in 0..dims {
                    let want = win.normalised(&weights[d * k..(d + 1) * k]);
                    let got = t[j * dims + d];
                    assert!(
                        (got - want).abs() < 1e-12,
                        "K {k} node {j}: {got} vs {want}"
                    );
                }
            }
        }
    }

    /// Narrow functions: at K = 2000 the table has one step between
    /// centres, and near the validation bound the kernel has no
    /// neighbouring offset at all (lo = 0) — the table is still the direct
    /// basis at its nodes; narrower states are refused, not a panic.
    #[test]
    fn narrow_basis_tables_and_the_width_bound() {
        let k = 2000;
        let half = (std::f64::consts::PI / (2.0 * k as f64)).sin();
        let st = |h: f64| RhythmicState {
            dims: 1,
            period: 1.0,
            alpha: 25.0,
            beta: 6.25,
            basis: Basis::VonMises { count: k, h },
            weights: (0..k).map(|i| ((i * 7919) % 13) as f64 / 13.0).collect(),
            anchor: vec![0.0],
            amplitude: vec![1.0],
            start: vec![0.0],
        };
        let ok = st(24.0 / (2.0 * half * half));
        ok.validate().unwrap();
        let t = forcing_table(&ok);
        assert_eq!(t.len(), k);
        let mut win = ok.basis.window();
        for (j, got) in t.iter().enumerate() {
            ok.basis.eval(TWO_PI * j as f64 / k as f64, &mut win);
            let want = win.normalised(&ok.weights);
            assert!((got - want).abs() < 1e-12, "node {j}: {got} vs {want}");
        }
        let mut r = RhythmicRunner::new(&ok).unwrap();
        // Frequency modulation outside 1e-6..1e9 s is refused with its
        // message (1/τ² would overflow in the step), a period inside taken.
        for bad in [1e-160, 1e12, 0.0, f64::NAN] {
            assert_eq!(
                r.set_duration(bad),
                Err(StepError::InvalidValue("period (must be 1e-6 to 1e9 s)")),
                "{bad}"
            );
        }
        assert!(r.set_duration(2.0).is_ok());
        for h in [26.0, 1e3, 1e6].map(|x| x / (2.0 * half * half)) {
            let bad = st(h);
            let e = bad.validate().unwrap_err();
            assert!(e.contains("too narrow"), "{e}");
            assert!(RhythmicRunner::new(&bad).is_err());
        }
        // The period bounds (1/τ² must stay finite in the step).
        let mut short = st(100.0);
        short.period = 1e-160;
        assert!(short.validate().unwrap_err().contains("period"));
    }

    #[test]
    fn table_interpolation_matches_direct_basis() {
        let k = 50;
        let basis = Basis::von_mises(k, 0.5);
        // Rough weights (a sawtooth plus noise-like terms): a hard case.
        let weights: Vec<f64> = (0..2 * k)
            .map(|i| (i % k) as f64 / k as f64 + 0.3 * ((i * 7919) % 13) as f64 / 13.0)
            .collect();
        let st = RhythmicState {
            dims: 2,
            period: 1.0,
            alpha: 25.0,
            beta: 6.25,
            basis: basis.clone(),
            weights: weights.clone(),
            anchor: vec![0.0; 2],
            amplitude: vec![1.0; 2],
            start: vec![0.0; 2],
        };
        let mut r = RhythmicRunner::new(&st).unwrap();
        let mut win = basis.window();
        let mut worst: f64 = 0.0;
        for j in 0..5000 {
            let phi = j as f64 * 0.001_313 * TWO_PI;
            r.forcing_at(phi, true);
            basis.eval(phi, &mut win);
            for d in 0..2 {
                let want = win.normalised(&weights[d * k..(d + 1) * k]);
                worst = worst.max((r.f_now[d] - want).abs());
            }
        }
        eprintln!("table interpolation worst error {worst:e}");
        assert!(worst < 1e-6, "{worst}");
    }
}
