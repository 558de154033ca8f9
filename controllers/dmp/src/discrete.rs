//! Discrete DMP (Ijspeert, Nakanishi, Hoffmann, Pastor, Schaal 2013,
//! "Dynamical Movement Primitives: Learning Attractor Models for Motor
//! Behaviors", Neural Computation 25(2)).
//!
//! Transformation system (eq. 2.1): `τ ż = α (β (g − y) − z) + f(x)`,
//! `τ ẏ = z`; canonical system (eq. 2.2): `τ ẋ = −α_x x`, `x(0) = 1`;
//! forcing term (eq. 2.3 with the scaling convention of [`Scaling`]):
//! `f(x) = x σ Σ ψ_i w_i / Σ ψ_i`.

use serde::{Deserialize, Serialize};
use taskframe_core::primitive::{check_dims, PrimitiveRunner, StepError};

use crate::basis::{Basis, Window};
use crate::march::TimeMarch;
use crate::rk4::Rk4Map;
use crate::{Convention, Scaling};

/// The fitted, serialisable state of a discrete DMP.
#[derive(Debug, Clone, PartialEq, Serialize, Deserialize)]
#[serde(deny_unknown_fields)]
pub struct DiscreteState {
    /// Which conventions it follows (taskframe or movement_primitives).
    pub convention: Convention,
    /// Number of dimensions D (they share one canonical system).
    pub dims: usize,
    /// Demonstrated duration τ, s.
    pub tau: f64,
    /// Spring gain α (α_z of Ijspeert 2013, α_y of movement_primitives).
    pub alpha: f64,
    /// Damper ratio β (α/4: critically damped).
    pub beta: f64,
    /// Canonical decay α_x: `x(t) = exp(−α_x t/τ)`.
    pub alpha_x: f64,
    /// Forcing-term scaling.
    pub scaling: Scaling,
    /// The basis.
    pub basis: Basis,
    /// Weights, `D × K` row-major (dimension d is `weights[d K .. (d+1) K]`).
    pub weights: Vec<f64>,
    /// Demonstrated start y0 per dimension.
    pub start: Vec<f64>,
    /// Demonstrated goal g per dimension.
    pub goal: Vec<f64>,
    /// Per dimension, the demonstrated `g − y0` used as reference of the
    /// goal-offset scaling, or 0 where it is degenerate (then σ = 1).
    pub demo_offset: Vec<f64>,
}

impl DiscreteState {
    /// Checks a (loaded) state for consistency; the message says what is wrong.
    pub fn validate(&self) -> Result<(), String> {
        self.basis.validate()?;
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
            ("start", &self.start),
            ("goal", &self.goal),
            ("demo_offset", &self.demo_offset),
        ] {
            if v.len() != d {
                return Err(format!("{name} has {} values; dims = {d}", v.len()));
            }
        }
        let all = self
            .weights
            .iter()
            .chain(&self.start)
            .chain(&self.goal)
            .chain(&self.demo_offset);
        if all.into_iter().any(|v| !v.is_finite()) {
            return Err("all weights, starts and goals must be finite".into());
        }
        for (name, v) in [
            ("tau", self.tau),
            ("alpha", self.alpha),
            ("beta", self.beta),
            ("alpha_x", self.alpha_x),
        ] {
            if !(v.is_finite() && v > 0.0) {
                return Err(format!("{name} = {v}; a finite value > 0 is needed"));
            }
        }
        Ok(())
    }

    /// The basis argument at phase time `s = t/τ`: `s` itself for
    /// [`Basis::TimeGaussian`], `x = exp(−α_x s)` for a phase basis.
    #[inline]
    fn basis_arg(&self, s: f64, x: f64) -> f64 {
        match self.basis {
            Basis::TimeGaussian { .. } => s,
            _ => x,
        }
    }
}

/// A running discrete DMP: state and scratch preallocated, `step` is
/// allocation-free.
#[derive(Debug, Clone)]
pub struct DiscreteRunner {
    st: DiscreteState,
    win: Window,
    /// The weights transposed, `K × D` row-major (all dimensions of one
    /// basis function together, for [`Window::normalised_all`]).
    wt: Vec<f64>,
    /// The fused march of the taskframe step (time Gaussians only).
    tm: Option<TimeMarch>,
    tau: f64,
    inv_tau2: f64,
    inv_tau: f64,
    /// The RK4 step as an affine map (see `rk4.rs`).
    rk: Rk4Map,
    /// Per dimension, the RK4 map with the inputs folded in (see
    /// [`DiscreteRunner::step_fixed`]), for the step `coef_dt` (NaN: stale).
    coef: Vec<[f64; 8]>,
    coef_dt: f64,
    /// `(A, B) = (αβ/τ², α/τ)` of `coef`.
    ca_cb: [f64; 2],
    scale: f64,
    t: f64,
    s: f64,
    /// `x = exp(−α_x s)`, advanced by a cached factor.
    x: f64,
    /// `(ds, exp(−α_x ds))` of the last step.
    decay: (f64, f64),
    y0: Vec<f64>,
    goal: Vec<f64>,
    sigma: Vec<f64>,
    y: Vec<f64>,
    v: Vec<f64>,
    /// `x Σψw/Σψ` per dimension at the current phase (taskframe mode).
    f_now: Vec<f64>,
    f_next: Vec<f64>,
    f_mid: Vec<f64>,
}

impl DiscreteRunner {
    /// A runner at the demonstrated start and goal, nominal duration.
    pub fn new(state: &DiscreteState) -> Result<DiscreteRunner, String> {
        state.validate()?;
        let d = state.dims;
        let k = state.basis.count();
        let mut wt = vec![0.0; k * d];
        for i in 0..d {
            for j in 0..k {
                wt[j * d + i] = state.weights[i * k + j];
            }
        }
        let mut r = DiscreteRunner {
            win: state.basis.window(),
            wt,
            tm: match state.convention {
                Convention::Taskframe => TimeMarch::new(&state.basis, &state.weights, d),
                Convention::MovementPrimitives => None,
            },
            tau: state.tau,
            inv_tau2: 1.0 / (state.tau * state.tau),
            inv_tau: 1.0 / state.tau,
            rk: Rk4Map::new(),
            coef: vec![[0.0; 8]; d],
            coef_dt: f64::NAN,
            ca_cb: [0.0; 2],
            scale: 1.0,
            t: 0.0,
            s: 0.0,
            x: 1.0,
            decay: (0.0, 1.0),
            y0: state.start.clone(),
            goal: state.goal.clone(),
            sigma: vec![1.0; d],
            y: state.start.clone(),
            v: vec![0.0; d],
            f_now: vec![0.0; d],
            f_next: vec![0.0; d],
            f_mid: vec![0.0; d],
            st: state.clone(),
        };
        r.update_sigma();
        r.forcing_at(0.0, Which::Now);
        Ok(r)
    }

    /// The fitted state.
    pub fn state(&self) -> &DiscreteState {
        &self.st
    }

    fn update_sigma(&mut self) {
        for i in 0..self.st.dims {
            let base = match self.st.scaling {
                Scaling::GoalOffset if self.st.demo_offset[i] != 0.0 => {
                    (self.goal[i] - self.y0[i]) / self.st.demo_offset[i]
                }
                _ => 1.0,
            };
            self.sigma[i] = base * self.scale;
        }
        self.coef_dt = f64::NAN;
    }

    /// `x Σψw/Σψ` at phase time `s` (with `x = exp(−α_x s)`) into one of
    /// the buffers.
    fn forcing_at(&mut self, s: f64, which: Which) {
        let x = (-self.st.alpha_x * s).exp();
        self.forcing_at_x(s, x, which);
    }

    fn forcing_at_x(&mut self, s: f64, x: f64, which: Which) {
        self.st.basis.eval(self.st.basis_arg(s, x), &mut self.win);
        self.weighted(x, which);
    }

    /// `x Σψw/Σψ` per dimension from the current window.
    fn weighted(&mut self, x: f64, which: Which) {
        let out = match which {
            Which::Now => &mut self.f_now,
            Which::Next => &mut self.f_next,
            Which::Mid => &mut self.f_mid,
        };
        self.win.normalised_all(&self.wt, x, out);
    }

    /// Current position.
    pub fn position(&self) -> &[f64] {
        &self.y
    }
}

impl DiscreteRunner {
    /// The taskframe step for `D` dimensions with the fused march
    /// ([`TimeMarch`]), forcing at the step's ends and the midpoint value
    /// interpolated as in the general path of `step`. With
    /// `u = G + F f` (`G = A g`, `F = σ/τ²`, `A = αβ/τ²`) and
    /// `f_m = (f₀ + f₁)/2`, the RK4 map `y' = p₀ y + p₁ ẏ + p₂ u₀ + p₃ u_m +
    /// p₄ u₁` is `y' = p₀ y + p₁ ẏ + K + P f₀ + Q f₁` with
    /// `K = (p₂ + p₃ + p₄) G`, `P = F (p₂ + p₃/2)`, `Q = F (p₄ + p₃/2)`
    /// (likewise for `ẏ'`), computed once per `dt`, goal, amplitude and
    /// duration: the same map, fewer operations, rounded differently
    /// (docs/perf/dmp.md, "Issue 21").
    #[inline]
    fn step_fixed<const D: usize>(
        &mut self,
        dt: f64,
        ds: f64,
        s_new: f64,
        y: &mut [f64],
        yd: &mut [f64],
        ydd: &mut [f64],
    ) {
        if ds != self.decay.0 {
            self.decay = (ds, (-self.st.alpha_x * ds).exp());
        }
        if dt != self.coef_dt {
            self.update_coef(dt);
        }
        let x_new = self.x * self.decay.1;
        let mut f1 = [0.0; D];
        if let Some(tm) = &mut self.tm {
            tm.advance(s_new, ds, x_new, &mut f1);
        }
        self.x = x_new;
        let [p, q] = *self.rk.matrix();
        let (ca, cb) = (self.ca_cb[0], self.ca_cb[1]);
        let (ys, vs) = (&mut self.y[..D], &mut self.v[..D]);
        let (coef, f_now) = (&self.coef[..D], &mut self.f_now[..D]);
        let (y, yd, ydd) = (&mut y[..D], &mut yd[..D], &mut ydd[..D]);
        for i in 0..D {
            let [ky, py, qy, kv, pv, qv, g, fs] = coef[i];
            let (f0, f1) = (f_now[i], f1[i]);
            let (y0, v0) = (ys[i], vs[i]);
            let yn = (p[0] * y0 + p[1] * v0) + (ky + py * f0) + qy * f1;
            let vn = (q[0] * y0 + q[1] * v0) + (kv + pv * f0) + qv * f1;
            ys[i] = yn;
            vs[i] = vn;
            y[i] = yn;
            yd[i] = vn;
            ydd[i] = -ca * yn - cb * vn + (g + fs * f1);
            f_now[i] = f1;
        }
        self.t += dt;
        self.s = s_new;
    }

    /// The folded RK4 coefficients of [`DiscreteRunner::step_fixed`] for
    /// step `dt`.
    fn update_coef(&mut self, dt: f64) {
        let (a, b) = (self.st.alpha, self.st.beta);
        let (ca, cb) = (a * b * self.inv_tau2, a * self.inv_tau);
        self.rk.update(dt, ca, cb);
        self.ca_cb = [ca, cb];
        let [p, q] = *self.rk.matrix();
        for ((c, goal), sigma) in self.coef.iter_mut().zip(&self.goal).zip(&self.sigma) {
            let g = ca * goal;
            let fs = sigma * self.inv_tau2;
            *c = [
                (p[2] + p[3] + p[4]) * g,
                fs * (p[2] + 0.5 * p[3]),
                fs * (p[4] + 0.5 * p[3]),
                (q[2] + q[3] + q[4]) * g,
                fs * (q[2] + 0.5 * q[3]),
                fs * (q[4] + 0.5 * q[3]),
                g,
                fs,
            ];
        }
        self.coef_dt = dt;
    }
}

#[derive(Clone, Copy)]
enum Which {
    Now,
    Next,
    Mid,
}

impl PrimitiveRunner for DiscreteRunner {
    fn dims(&self) -> usize {
        self.st.dims
    }

    fn periodic(&self) -> bool {
        false
    }

    fn reset(&mut self, start: &[f64]) -> Result<(), StepError> {
        check_dims(self.st.dims, start.len())?;
        if start.iter().any(|v| !v.is_finite()) {
            return Err(StepError::InvalidValue("start"));
        }
        self.y0.copy_from_slice(start);
        self.y.copy_from_slice(start);
        self.v.iter_mut().for_each(|v| *v = 0.0);
        self.t = 0.0;
        self.s = 0.0;
        self.x = 1.0;
        self.update_sigma();
        self.forcing_at(0.0, Which::Now);
        if let Some(tm) = &mut self.tm {
            tm.invalidate();
        }
        Ok(())
    }

    fn set_goal(&mut self, goal: &[f64]) -> Result<(), StepError> {
        check_dims(self.st.dims, goal.len())?;
        if goal.iter().any(|v| !v.is_finite()) {
            return Err(StepError::InvalidValue("goal"));
        }
        self.goal.copy_from_slice(goal);
        self.update_sigma();
        Ok(())
    }

    fn set_duration(&mut self, duration_s: f64) -> Result<(), StepError> {
        if !(duration_s.is_finite() && duration_s > 0.0) {
            return Err(StepError::InvalidValue("duration (must be finite and > 0)"));
        }
        self.tau = duration_s;
        self.inv_tau2 = 1.0 / (duration_s * duration_s);
        self.inv_tau = 1.0 / duration_s;
        self.coef_dt = f64::NAN;
        Ok(())
    }

    fn set_amplitude(&mut self, scale: f64) -> Result<(), StepError> {
        if !scale.is_finite() {
            return Err(StepError::InvalidValue("amplitude scale"));
        }
        self.scale = scale;
        self.update_sigma();
        Ok(())
    }

    /// RK4 on `(y, ẏ)`. taskframe convention: forcing at the step's ends,
    /// midpoint value interpolated linearly (one basis evaluation per step).
    /// movement_primitives convention: as its `dmp_step_rk4`, the forcing
    /// is evaluated at `t_new`, `t_new + dt/2`, `t_new + dt` (one step
    /// ahead of the state being integrated; reproduced on purpose).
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
        let ds = dt * self.inv_tau;
        let s_new = self.s + ds;
        if self.tm.is_some() && (1..=4).contains(&d) {
            match d {
                1 => self.step_fixed::<1>(dt, ds, s_new, y, yd, ydd),
                2 => self.step_fixed::<2>(dt, ds, s_new, y, yd, ydd),
                3 => self.step_fixed::<3>(dt, ds, s_new, y, yd, ydd),
                _ => self.step_fixed::<4>(dt, ds, s_new, y, yd, ydd),
            }
            return Ok(());
        }
        let mp = self.st.convention == Convention::MovementPrimitives;
        if mp {
            self.forcing_at(s_new, Which::Now);
            self.forcing_at(s_new + 0.5 * ds, Which::Mid);
            self.forcing_at(s_new + ds, Which::Next);
        } else {
            if ds != self.decay.0 {
                self.decay = (ds, (-self.st.alpha_x * ds).exp());
            }
            let x_new = self.x * self.decay.1;
            if let Some(tm) = &mut self.tm {
                tm.advance(s_new, ds, x_new, &mut self.f_next);
            } else {
                self.st.basis.advance_normalised_all(
                    s_new,
                    ds,
                    &mut self.win,
                    &self.wt,
                    x_new,
                    &mut self.f_next,
                );
            }
            self.x = x_new;
            for i in 0..d {
                self.f_mid[i] = 0.5 * (self.f_now[i] + self.f_next[i]);
            }
        }
        // ÿ = −A y − B ẏ + u, u = (α β g + σ f)/τ² (the RK4 step as an
        // affine map, rk4.rs).
        let (a, b) = (self.st.alpha, self.st.beta);
        let (ca, cb) = (a * b * self.inv_tau2, a * self.inv_tau);
        self.rk.update(dt, ca, cb);
        let (rk, inv_tau2) = (&self.rk, self.inv_tau2);
        let state = self.y.iter_mut().zip(self.v.iter_mut());
        let gains = self.goal.iter().zip(&self.sigma);
        let forcing = self.f_now.iter().zip(self.f_mid.iter().zip(&self.f_next));
        let outputs = y.iter_mut().zip(yd.iter_mut().zip(ydd.iter_mut()));
        for ((((ys, vs), (goal, sigma)), (&f0, (&fm, &f1))), (yo, (ydo, yddo))) in
            state.zip(gains).zip(forcing).zip(outputs)
        {
            let g = ca * goal;
            let fs = sigma * inv_tau2;
            let (u0, um, u1) = (g + fs * f0, g + fs * fm, g + fs * f1);
            let (yn, vn) = rk.apply(*ys, *vs, u0, um, u1);
            *ys = yn;
            *vs = vn;
            *yo = yn;
            *ydo = vn;
            // The acceleration at t_new: f_next (taskframe), f_now (mp).
            *yddo = -ca * yn - cb * vn + if mp { u0 } else { u1 };
        }
        self.t += dt;
        self.s = s_new;
        // f_now now holds f(t_new) in both conventions (mp evaluated it first).
        if !mp {
            std::mem::swap(&mut self.f_now, &mut self.f_next);
        }
        Ok(())
    }

    fn phase(&self) -> f64 {
        self.s
    }

    fn time(&self) -> f64 {
        self.t
    }
}
