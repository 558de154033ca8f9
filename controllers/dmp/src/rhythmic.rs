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

/// The forcing table of a rhythmic state (see [`TABLE`]): row-major
/// `n × D` with `n = K·⌈TABLE/K⌉` phases `φ_j = 2π j/n`.
///
/// With `m = n/K` table steps between centres, `φ_j − c_i = (j − i m) δ`
/// (`δ = 2π/n`), so every `ψ_i(φ_j) = E[(j − i m) mod n]` with
/// `E[o] = exp(−2h sin²(o δ/2))` (= `exp(h (cos(oδ) − 1))`): about
/// 2·(window)·m `exp` for the whole table instead of one per entry and
/// basis function; `Σ_i ψ_i(φ_j)` depends on `j mod m` only.
pub fn forcing_table(st: &RhythmicState) -> Vec<f64> {
    let d = st.dims;
    let k = st.basis.count();
    let Basis::VonMises { h, .. } = st.basis else {
        return vec![0.0; TABLE * d];
    };
    let m = TABLE.div_ceil(k);
    let n = k * m;
    let delta = TWO_PI / n as f64;
    // E[o] for o = 0..=n/2 until it falls below the floor.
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
    // E at offset `o` ∈ [0, 2n) (modulo n, symmetric), no division.
    let kern = |o: usize| -> f64 {
        let o = if o >= n { o - n } else { o };
        let o = o.min(n - o);
        if o <= o_max {
            e[o]
        } else {
            0.0
        }
    };
    // Centres within o_max of φ_j: i m ∈ [j − o_max, j + o_max].
    let span = (2 * o_max) / m + 2;
    let (full, span) = if span >= k { (true, k) } else { (false, span) };
    let mut wt = vec![0.0; k * d];
    for i in 0..d {
        for c in 0..k {
            wt[c * d + i] = st.weights[i * k + c];
        }
    }
    // 1/Σψ per residue j mod m.
    let first = |j: usize| -> usize {
        if full {
            0
        } else {
            // Lowest centre index whose offset may be ≤ o_max.
            ((j + n - o_max.min(n - 1)) / m) % k
        }
    };
    let inv: Vec<f64> = (0..m)
        .map(|j| {
            let i0 = first(j);
            let mut s = 0.0;
            let mut c = i0;
            for _ in 0..span {
                s += kern(j + n - c * m);
                c = if c + 1 == k { 0 } else { c + 1 };
            }
            if s > 0.0 && s.is_finite() {
                1.0 / s
            } else {
                0.0
            }
        })
        .collect();
    let mut t = vec![0.0; n * d];
    for (j, row) in t.chunks_exact_mut(d).enumerate() {
        let i0 = first(j);
        let mut c = i0;
        for _ in 0..span {
            let p = kern(j + n - c * m);
            for (o, w) in row.iter_mut().zip(&wt[c * d..(c + 1) * d]) {
                *o += p * w;
            }
            c = if c + 1 == k { 0 } else { c + 1 };
        }
        let c = inv[j % m];
        row.iter_mut().for_each(|o| *o *= c);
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
        let u = phi.rem_euclid(TWO_PI) * (nt as f64 / TWO_PI);
        let i = (u.floor() as usize).min(nt - 1);
        let t = u - i as f64;
        let w = [
            -t * (t - 1.0) * (t - 2.0) / 6.0,
            (t + 1.0) * (t - 1.0) * (t - 2.0) / 2.0,
            -(t + 1.0) * t * (t - 2.0) / 2.0,
            (t + 1.0) * t * (t - 1.0) / 6.0,
        ];
        let rows = [(i + nt - 1) % nt, i, (i + 1) % nt, (i + 2) % nt];
        let out = if now {
            &mut self.f_now
        } else {
            &mut self.f_next
        };
        for (k, o) in out.iter_mut().enumerate() {
            *o = w[0] * self.table[rows[0] * d + k]
                + w[1] * self.table[rows[1] * d + k]
                + w[2] * self.table[rows[2] * d + k]
                + w[3] * self.table[rows[3] * d + k];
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
        if !(duration_s.is_finite() && duration_s > 0.0) {
            return Err(StepError::InvalidValue("period (must be finite and > 0)"));
        }
        self.tau = duration_s / TWO_PI;
        self.inv_tau2 = 1.0 / (self.tau * self.tau);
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
        let dphi = dt / self.tau;
        let phi_new = (self.phi + dphi).rem_euclid(TWO_PI);
        self.forcing_at(phi_new, false);
        // ÿ = −A y − B ẏ + u, u = (α β g + r f)/τ² (the RK4 step as an
        // affine map, rk4.rs); the forcing at the midpoint is the mean of
        // its ends.
        let (a, b) = (self.st.alpha, self.st.beta);
        let (ca, cb) = (a * b * self.inv_tau2, a / self.tau);
        self.rk.update(dt, ca, cb);
        let fs = self.scale * self.inv_tau2;
        for i in 0..d {
            let g = ca * self.anchor[i];
            let (f0, f1) = (self.f_now[i], self.f_next[i]);
            let (u0, u1) = (g + fs * f0, g + fs * f1);
            let um = g + fs * (0.5 * (f0 + f1));
            let (yn, vn) = self.rk.apply(self.y[i], self.v[i], u0, um, u1);
            self.y[i] = yn;
            self.v[i] = vn;
            y[i] = yn;
            yd[i] = vn;
            ydd[i] = -ca * yn - cb * vn + u1;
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
