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
    /// Stored by coefficient, one lane per dimension (D ≤ 4; lanes past D
    /// are 0): `[K_y, P_y, Q_y, K_v, P_v, Q_v, G, F]`, so the step runs
    /// the dimensions in the lanes of one vector (the same operations per
    /// lane as one dimension at a time).
    coef: [[f64; 4]; 8],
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
    /// The fixed-width step's forcing for the next step, computed ahead
    /// at the end of a step for the same `ds` (`ahead_ds`, NaN: none):
    /// `x` and `x Σψw/Σψ` at `s + ds` (see [`DiscreteRunner::step_fixed`]).
    ahead_ds: f64,
    ahead_x: f64,
    ahead_f: [f64; 5],
    /// Whether `step_fixed` computes ahead (off only in a test, as the
    /// reference without it).
    look_ahead: bool,
}

impl DiscreteRunner {
    /// A runner at the demonstrated start and goal, nominal duration.
    pub fn new(state: &DiscreteState) -> Result<DiscreteRunner, String> {
        state.validate()?;
        DiscreteRunner::from_valid(state.clone())
    }

    /// [`DiscreteRunner::new`] taking the state (the plugin's runner: the
    /// state just read from the JSON is moved in, not copied).
    pub(crate) fn from_state(state: DiscreteState) -> Result<DiscreteRunner, String> {
        state.validate()?;
        DiscreteRunner::from_valid(state)
    }

    /// The runner of a validated state.
    fn from_valid(state: DiscreteState) -> Result<DiscreteRunner, String> {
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
            coef: [[0.0; 4]; 8],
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
            ahead_ds: f64::NAN,
            ahead_x: 1.0,
            ahead_f: [0.0; 5],
            look_ahead: true,
            st: state,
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
    #[inline(always)]
    fn step_fixed<const D: usize, const W: usize>(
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
        let Some(tm) = &mut self.tm else {
            return;
        };
        let (x_new, f1) = if ds == self.ahead_ds {
            let mut f1 = [0.0; W];
            f1.copy_from_slice(&self.ahead_f[..W]);
            (self.ahead_x, f1)
        } else {
            let x_new = self.x * self.decay.1;
            (x_new, tm.advance_fixed::<W>(s_new, ds, x_new))
        };
        self.x = x_new;
        let [p, q] = *self.rk.matrix();
        let (ca, cb) = (self.ca_cb[0], self.ca_cb[1]);
        // The D dimensions in the lanes of [f64; 4] (lanes past D are 0).
        let lanes = |v: &[f64]| {
            let mut a = [0.0; 4];
            a[..D].copy_from_slice(&v[..D]);
            a
        };
        let (y0, v0, f0) = (lanes(&self.y), lanes(&self.v), lanes(&self.f_now));
        let f1 = lanes(&f1);
        let [ky, py, qy, kv, pv, qv, g, fs] = self.coef;
        let (mut yn, mut vn, mut an) = ([0.0; 4], [0.0; 4], [0.0; 4]);
        for i in 0..4 {
            yn[i] = (p[0] * y0[i] + p[1] * v0[i]) + (ky[i] + py[i] * f0[i]) + qy[i] * f1[i];
            vn[i] = (q[0] * y0[i] + q[1] * v0[i]) + (kv[i] + pv[i] * f0[i]) + qv[i] * f1[i];
            an[i] = -ca * yn[i] - cb * vn[i] + (g[i] + fs[i] * f1[i]);
        }
        self.y[..D].copy_from_slice(&yn[..D]);
        self.v[..D].copy_from_slice(&vn[..D]);
        self.f_now[..D].copy_from_slice(&f1[..D]);
        y[..D].copy_from_slice(&yn[..D]);
        yd[..D].copy_from_slice(&vn[..D]);
        ydd[..D].copy_from_slice(&an[..D]);
        self.t += dt;
        self.s = s_new;
        // The next step's forcing, for the same ds: the same march call
        // the next step would make (`s_new + ds` is its `self.s + ds`),
        // made now so that it overlaps this step's RK4 and the next
        // step's RK4 does not wait for the window sums and the division.
        // Used only if the next step has the same ds (and no reset came
        // between); otherwise its march starts fresh, as it would have.
        if self.look_ahead {
            let x_next = x_new * self.decay.1;
            let f_next = tm.advance_fixed::<W>(s_new + ds, ds, x_next);
            self.ahead_f[..W].copy_from_slice(&f_next);
            self.ahead_x = x_next;
            self.ahead_ds = ds;
        }
    }

    /// The folded RK4 coefficients of [`DiscreteRunner::step_fixed`] for
    /// step `dt`.
    fn update_coef(&mut self, dt: f64) {
        let (a, b) = (self.st.alpha, self.st.beta);
        let (ca, cb) = (a * b * self.inv_tau2, a * self.inv_tau);
        self.rk.update(dt, ca, cb);
        self.ca_cb = [ca, cb];
        let [p, q] = *self.rk.matrix();
        let c = &mut self.coef;
        for (i, (goal, sigma)) in self.goal.iter().zip(&self.sigma).take(4).enumerate() {
            let g = ca * goal;
            let fs = sigma * self.inv_tau2;
            c[0][i] = (p[2] + p[3] + p[4]) * g;
            c[1][i] = fs * (p[2] + 0.5 * p[3]);
            c[2][i] = fs * (p[4] + 0.5 * p[3]);
            c[3][i] = (q[2] + q[3] + q[4]) * g;
            c[4][i] = fs * (q[2] + 0.5 * q[3]);
            c[5][i] = fs * (q[4] + 0.5 * q[3]);
            c[6][i] = g;
            c[7][i] = fs;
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
        self.ahead_ds = f64::NAN;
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
        // dt finite and > 0 (NaN fails both comparisons).
        if !(dt > 0.0 && dt <= f64::MAX) {
            return Err(StepError::InvalidValue("dt (must be finite and > 0)"));
        }
        let ds = dt * self.inv_tau;
        let s_new = self.s + ds;
        if self.tm.is_some() && (1..=4).contains(&d) {
            match d {
                1 => self.step_fixed::<1, 2>(dt, ds, s_new, y, yd, ydd),
                2 => self.step_fixed::<2, 3>(dt, ds, s_new, y, yd, ydd),
                3 => self.step_fixed::<3, 4>(dt, ds, s_new, y, yd, ydd),
                _ => self.step_fixed::<4, 5>(dt, ds, s_new, y, yd, ydd),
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

#[cfg(test)]
mod tests {
    use super::*;
    use crate::fit::fit_discrete;
    use crate::DmpParams;

    /// A non-periodic demonstration of `dims` dimensions, `n` samples.
    fn demo(dims: usize, n: usize) -> Vec<f64> {
        let mut v = Vec::with_capacity(dims * n);
        for j in 0..n {
            let p = j as f64 / (n - 1) as f64;
            for d in 0..dims {
                let a = 0.1 + 0.05 * d as f64;
                v.push(a * p * p * (3.0 - 2.0 * p) + 0.02 * (7.0 * p + d as f64).sin());
            }
        }
        v
    }

    /// `dt` must be finite and > 0: 0, −0, negative, NaN and ±∞ are
    /// rejected and leave the runner unchanged (phase, time, outputs).
    #[test]
    fn step_rejects_bad_dt() {
        let values = demo(3, 200);
        let st = fit_discrete(&values, 3, 1.0, &DmpParams::default()).unwrap();
        let mut r = DiscreteRunner::new(&st).unwrap();
        let (mut y, mut v, mut a) = ([0.0; 3], [0.0; 3], [0.0; 3]);
        r.step(0.001, &mut y, &mut v, &mut a).unwrap();
        let (s, t, pos) = (r.phase(), r.time(), r.position().to_vec());
        for dt in [
            0.0,
            -0.0,
            -0.001,
            f64::NAN,
            f64::INFINITY,
            f64::NEG_INFINITY,
        ] {
            assert!(r.step(dt, &mut y, &mut v, &mut a).is_err(), "dt {dt}");
            assert_eq!((r.phase(), r.time()), (s, t), "dt {dt}");
            assert_eq!(r.position(), &pos[..], "dt {dt}");
        }
        r.step(0.001, &mut y, &mut v, &mut a).unwrap();
        assert!(r.phase() > s);
    }

    /// A runner with the look-ahead and one without, from the same state.
    fn look_ahead_pair(st: &DiscreteState) -> (DiscreteRunner, DiscreteRunner) {
        let a = DiscreteRunner::new(st).unwrap();
        let mut b = DiscreteRunner::new(st).unwrap();
        b.look_ahead = false;
        (a, b)
    }

    /// One step of both runners of [`look_ahead_pair`]; panics unless their
    /// positions, velocities and accelerations have the same bits. Returns
    /// the position.
    fn step_pair(
        a: &mut DiscreteRunner,
        b: &mut DiscreteRunner,
        dims: usize,
        dt: f64,
        i: usize,
    ) -> [f64; 4] {
        let (mut ya, mut va, mut aa) = ([0.0; 4], [0.0; 4], [0.0; 4]);
        let (mut yb, mut vb, mut ab) = ([0.0; 4], [0.0; 4], [0.0; 4]);
        a.step(dt, &mut ya[..dims], &mut va[..dims], &mut aa[..dims])
            .unwrap();
        b.step(dt, &mut yb[..dims], &mut vb[..dims], &mut ab[..dims])
            .unwrap();
        for (x, y) in [(ya, yb), (va, vb), (aa, ab)] {
            let bits = |v: [f64; 4]| v.map(f64::to_bits);
            assert_eq!(bits(x), bits(y), "D {dims} step {i}: {x:?} vs {y:?}");
        }
        ya
    }

    /// The look-ahead gives the bits of steps without it over long
    /// rollouts: through the walk's exact refresh every 1024 steps (a 6 s
    /// duration keeps `s < 1` for 6000 steps), a goal change, a short `dt`
    /// change and a reset, and the end clamp (6000 steps after the reset).
    #[test]
    fn look_ahead_is_bit_identical_over_long_rollouts() {
        for dims in 1..=4 {
            let values = demo(dims, 900);
            let st = fit_discrete(&values, dims, 6.0, &DmpParams::default()).unwrap();
            let (mut a, mut b) = look_ahead_pair(&st);
            let mut last = [0.0; 4];
            let goal = [0.3, -0.1, 0.2, 0.05];
            let mut reused = 0;
            for i in 0..11300 {
                let both = |r: &mut DiscreteRunner| match i {
                    1003 => r.set_goal(&goal[..dims]).unwrap(),
                    5005 => r.reset(&goal[..dims]).unwrap(),
                    _ => {}
                };
                both(&mut a);
                both(&mut b);
                let dt = if (3001..3004).contains(&i) {
                    0.0007
                } else {
                    0.001
                };
                if a.ahead_ds == dt * a.inv_tau {
                    reused += 1;
                }
                last = step_pair(&mut a, &mut b, dims, dt, i);
            }
            assert!(a.phase() >= 1.0, "the end clamp was reached");
            assert!(last[..dims].iter().all(|v| v.is_finite()));
            assert!(reused > 11290, "{reused}");
        }
    }

    /// The fixed-width step computes the next step's forcing ahead (same
    /// `ds`): a runner without the look-ahead gives the same bits, through
    /// `dt` changes, a duration change that keeps `ds` (the look-ahead is
    /// used across it) and one that changes it, goal and amplitude
    /// changes, the end clamp and a reset.
    #[test]
    fn look_ahead_is_bit_identical() {
        for dims in 1..=4 {
            let values = demo(dims, 700);
            let st = fit_discrete(&values, dims, 1.0, &DmpParams::default()).unwrap();
            let (mut a, mut b) = look_ahead_pair(&st);
            let mut last = [0.0; 4];
            let goal = [0.3, -0.1, 0.2, 0.05];
            let mut reused = 0;
            for i in 0..2600 {
                let both = |r: &mut DiscreteRunner| match i {
                    300 => r.set_goal(&goal[..dims]).unwrap(),
                    400 => r.set_amplitude(0.8).unwrap(),
                    // Twice the duration with twice the dt below: the
                    // same ds, exactly.
                    600 => r.set_duration(2.0).unwrap(),
                    // A different ds from here on.
                    900 => r.set_duration(1.7).unwrap(),
                    2000 => r.reset(&goal[..dims]).unwrap(),
                    _ => {}
                };
                both(&mut a);
                both(&mut b);
                let dt = match i {
                    0..600 if i % 97 == 5 => 0.0017,
                    0..600 => 0.001,
                    600..900 => 0.002,
                    _ => 0.0013,
                };
                if a.ahead_ds == dt * a.inv_tau {
                    reused += 1;
                } else {
                    assert_ne!(i, 600, "the look-ahead is kept across a duration change");
                }
                last = step_pair(&mut a, &mut b, dims, dt, i);
                if i == 1999 {
                    assert!(a.phase() > 1.0, "the end clamp was reached");
                }
            }
            // The look-ahead was used (all but the first step after each
            // change of ds and the reset).
            assert!(reused > 2550, "{reused}");
            assert!(last[..dims].iter().all(|v| v.is_finite()));
        }
    }
}
