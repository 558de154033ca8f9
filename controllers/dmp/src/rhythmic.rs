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

use crate::basis::{Basis, Window};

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
    win: Window,
    tau: f64,
    scale: f64,
    inv_tau2: f64,
    t: f64,
    phi: f64,
    /// `(sin φ, cos φ)`, rotated step by step.
    sc: (f64, f64),
    /// `(dφ, sin dφ, cos dφ)` of the last step.
    rot: (f64, f64, f64),
    /// Steps since `sc` was last computed exactly.
    since_exact: u32,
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
            win: state.basis.window(),
            tau: state.period / TWO_PI,
            inv_tau2: (TWO_PI / state.period).powi(2),
            scale: 1.0,
            t: 0.0,
            phi: 0.0,
            sc: (0.0, 1.0),
            rot: (0.0, 0.0, 1.0),
            since_exact: 0,
            anchor: state.anchor.clone(),
            y: state.start.clone(),
            v: vec![0.0; d],
            f_now: vec![0.0; d],
            f_next: vec![0.0; d],
            st: state.clone(),
        };
        r.forcing_at(0.0, true);
        Ok(r)
    }

    /// The fitted state.
    pub fn state(&self) -> &RhythmicState {
        &self.st
    }

    fn forcing_at(&mut self, phi: f64, now: bool) {
        self.st
            .basis
            .eval_sin_cos(phi, self.sc.0, self.sc.1, &mut self.win);
        let k = self.st.basis.count();
        let out = if now {
            &mut self.f_now
        } else {
            &mut self.f_next
        };
        for (i, o) in out.iter_mut().enumerate() {
            *o = self.win.normalised(&self.st.weights[i * k..(i + 1) * k]);
        }
    }

    #[inline]
    fn acc(&self, i: usize, y: f64, v: f64, f: f64) -> f64 {
        let (a, b, tau) = (self.st.alpha, self.st.beta, self.tau);
        (a * (b * (self.anchor[i] - y) - tau * v) + self.scale * f) * self.inv_tau2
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
        self.sc = (0.0, 1.0);
        self.since_exact = 0;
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

    /// RK4 on `(y, ẏ)` with the forcing at the step's ends and its midpoint
    /// value interpolated linearly (one basis evaluation per step).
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
        // sin/cos of the new phase: rotate by dφ (cached), exact every 256 steps.
        self.since_exact += 1;
        if self.since_exact >= 256 {
            self.since_exact = 0;
            self.sc = phi_new.sin_cos();
        } else {
            if dphi != self.rot.0 {
                let (s, c) = dphi.sin_cos();
                self.rot = (dphi, s, c);
            }
            let (s0, c0) = self.sc;
            let (_, sd, cd) = self.rot;
            self.sc = (s0 * cd + c0 * sd, c0 * cd - s0 * sd);
        }
        self.forcing_at(phi_new, false);
        let h2 = 0.5 * dt;
        for i in 0..d {
            let (y0, v0) = (self.y[i], self.v[i]);
            let (f0, f1) = (self.f_now[i], self.f_next[i]);
            let fm = 0.5 * (f0 + f1);
            let k0 = self.acc(i, y0, v0, f0);
            let c1 = v0 + h2 * k0;
            let k1 = self.acc(i, y0 + h2 * v0, c1, fm);
            let c2 = v0 + h2 * k1;
            let k2 = self.acc(i, y0 + h2 * c1, c2, fm);
            let c3 = v0 + dt * k2;
            let k3 = self.acc(i, y0 + dt * c2, c3, f1);
            self.y[i] = y0 + dt * (v0 + dt / 6.0 * (k0 + k1 + k2));
            self.v[i] = v0 + dt / 6.0 * (k0 + 2.0 * k1 + 2.0 * k2 + k3);
        }
        self.t += dt;
        self.phi = phi_new;
        std::mem::swap(&mut self.f_now, &mut self.f_next);
        for i in 0..d {
            y[i] = self.y[i];
            yd[i] = self.v[i];
            ydd[i] = self.acc(i, self.y[i], self.v[i], self.f_now[i]);
        }
        Ok(())
    }

    fn phase(&self) -> f64 {
        self.phi / TWO_PI
    }

    fn time(&self) -> f64 {
        self.t
    }
}
