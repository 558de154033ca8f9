//! The online adaptive frequency oscillator with an adaptive Fourier series
//! in its feedback loop, and an allocation-free convergence monitor.
//!
//! Equations (Petric, Gams, Ijspeert and Žlajpah, IJRR 30(14), 2011,
//! eqs. (1)–(6); Gams, Ijspeert, Schaal and Lenarčič, Auton. Robots 27,
//! 2009; the phase-oscillator form of the adaptive frequency oscillator of
//! Righetti, Buchli and Ijspeert, Physica D 216, 2006 / Buchli et al. 2008):
//!
//! ```text
//! u      = (y − offset) · scale                      normalised input
//! ŷ      = Σ_{c=0}^{M} α_c cos(cφ) + β_c sin(cφ)      adaptive Fourier series
//! e      = u − ŷ                                      prediction error
//! φ̇      = Ω − K e sin φ                              phase
//! Ω̇      = −K e sin φ                                 frequency, rad/s
//! α̇_c    = η e cos(cφ),   β̇_c = η e sin(cφ)           series learning
//! ```
//!
//! integrated with explicit Euler at a fixed step `dt` (as on the robot),
//! φ kept in `[0, 2π)` and Ω clamped to `[omega_min, omega_max]`.

use std::f64::consts::TAU;

/// Largest number of harmonics `M` (fixed-size state, no allocation).
pub const MAX_HARMONICS: usize = 16;

/// Largest convergence window, in cycles.
pub const MAX_WINDOW: usize = 32;

/// Configuration of one oscillator.
#[derive(Debug, Clone, Copy, PartialEq)]
pub struct AfoConfig {
    /// Coupling gain `K_φ` of the phase: `φ̇ = Ω − K_φ e sin φ`, rad/s per
    /// unit of normalised error (Petric 2011 use one `K` for both gains; ν in
    /// Righetti 2006).
    pub k_phase: f64,
    /// Coupling gain `K_Ω` of the frequency: `Ω̇ = −K_Ω e sin φ`, rad/s²
    /// per unit of normalised error.
    pub k_omega: f64,
    /// Learning rate `η` of the Fourier coefficients, 1/s.
    pub learning_rate: f64,
    /// Number of harmonics `M` (1..=[`MAX_HARMONICS`]).
    pub harmonics: usize,
    /// Initial frequency Ω(0), rad/s.
    pub omega0: f64,
    /// Lower clamp of Ω, rad/s.
    pub omega_min: f64,
    /// Upper clamp of Ω, rad/s.
    pub omega_max: f64,
    /// Input offset: `u = (y − offset) · scale`.
    pub offset: f64,
    /// Input scale: `u = (y − offset) · scale` (e.g. 1/std of the signal).
    pub scale: f64,
}

impl AfoConfig {
    /// Gains for a signal of about `hint_hz` Hz, normalised to unit std,
    /// from dimensionless gains `kappa` and `eta` (per cycle of the hint):
    /// `K_φ = κ f`, `K_Ω = κ f²`, `η_eff = η f`, so that the convergence, in
    /// cycles, does not depend on the frequency (at f = 1 Hz this is exactly
    /// Petric 2011 with `K = κ`). Ω(0) = 2πf, clamped to [¼, 4]× that.
    pub fn scaled(hint_hz: f64, kappa: f64, eta: f64, harmonics: usize) -> Self {
        let w = TAU * hint_hz;
        AfoConfig {
            k_phase: kappa * hint_hz,
            k_omega: kappa * hint_hz * hint_hz,
            learning_rate: eta * hint_hz,
            harmonics,
            omega0: w,
            omega_min: 0.25 * w,
            omega_max: 4.0 * w,
            offset: 0.0,
            scale: 1.0,
        }
    }

    /// [`AfoConfig::scaled`] with the defaults κ = 10, η = 2, M = 5.
    pub fn new(hint_hz: f64) -> Self {
        Self::scaled(hint_hz, 10.0, 2.0, 5)
    }
}

/// What one step returns.
#[derive(Debug, Clone, Copy, PartialEq, Default)]
pub struct AfoOutput {
    /// Oscillator phase φ after the step, in `[0, 2π)`.
    pub phase: f64,
    /// Frequency Ω after the step, rad/s.
    pub omega: f64,
    /// Normalised input `u` of this step.
    pub input: f64,
    /// Prediction ŷ(φ) before the update (the series' estimate of `u`).
    pub prediction: f64,
    /// Prediction error `e = u − ŷ`.
    pub error: f64,
    /// True when φ passed 2π during this step (a cycle of the oscillator).
    pub wrapped: bool,
}

/// State of one adaptive frequency oscillator with its Fourier series.
///
/// `step` is O(M) per sample without any `sin`/`cos` call in the common
/// case: (sin φ, cos φ) is rotated by each step's dφ (a short Taylor series)
/// and resynchronised exactly once per cycle, the harmonics follow by the
/// angle-addition recurrence. Allocation- and lock-free, so it can run in a
/// 1 kHz control loop. The state is `Copy` (no heap data).
#[derive(Debug, Clone, Copy, PartialEq)]
pub struct Afo {
    cfg: AfoConfig,
    phi: f64,
    /// sin φ and cos φ, propagated by rotation (see [`Afo::step`]).
    sin_phi: f64,
    cos_phi: f64,
    omega: f64,
    alpha: [f64; MAX_HARMONICS + 1],
    beta: [f64; MAX_HARMONICS + 1],
}

impl Afo {
    /// A fresh oscillator: φ = 0, Ω = `omega0`, all coefficients 0.
    /// `harmonics` is clamped to 1..=[`MAX_HARMONICS`].
    pub fn new(mut cfg: AfoConfig) -> Self {
        cfg.harmonics = cfg.harmonics.clamp(1, MAX_HARMONICS);
        Afo {
            phi: 0.0,
            sin_phi: 0.0,
            cos_phi: 1.0,
            omega: cfg.omega0.clamp(cfg.omega_min, cfg.omega_max),
            alpha: [0.0; MAX_HARMONICS + 1],
            beta: [0.0; MAX_HARMONICS + 1],
            cfg,
        }
    }

    /// The configuration.
    pub fn config(&self) -> &AfoConfig {
        &self.cfg
    }

    /// Phase φ in `[0, 2π)`.
    pub fn phase(&self) -> f64 {
        self.phi
    }

    /// Frequency Ω, rad/s.
    pub fn omega(&self) -> f64 {
        self.omega
    }

    /// Frequency Ω/2π, Hz.
    pub fn frequency_hz(&self) -> f64 {
        self.omega / TAU
    }

    /// Fourier coefficients `α_0..α_M` (cosine terms; α_0 is the offset).
    pub fn alpha(&self) -> &[f64] {
        &self.alpha[..=self.cfg.harmonics]
    }

    /// Fourier coefficients `β_0..β_M` (sine terms; β_0 is unused, 0).
    pub fn beta(&self) -> &[f64] {
        &self.beta[..=self.cfg.harmonics]
    }

    /// Phase of the fundamental's maximum: the fundamental
    /// `α_1 cos φ + β_1 sin φ = R cos(φ − ψ)` peaks at `φ = ψ = atan2(β_1, α_1)`.
    pub fn fundamental_peak(&self) -> f64 {
        self.beta[1].atan2(self.alpha[1])
    }

    /// The phase of the *signal*: `θ = φ − ψ + δ` wrapped to `[0, 2π)`, so
    /// that θ = 0 at the feature `δ` selects (`δ = 0`: the maximum of the
    /// fundamental; π/2: its rising zero crossing; π: its minimum; 3π/2: its
    /// falling zero crossing).
    pub fn signal_phase(&self, delta: f64) -> f64 {
        wrap(self.phi - self.fundamental_peak() + delta)
    }

    /// The series' prediction ŷ(φ) of the normalised input at phase `phi`.
    pub fn predict(&self, phi: f64) -> f64 {
        let (s1, c1) = phi.sin_cos();
        let (mut s, mut c) = (s1, c1);
        let mut y = self.alpha[0];
        for h in 1..=self.cfg.harmonics {
            y += self.alpha[h] * c + self.beta[h] * s;
            let cn = c * c1 - s * s1;
            s = s * c1 + c * s1;
            c = cn;
        }
        y
    }

    /// Sets the state (for warm starts: a second pass, a saved state).
    /// Ω is clamped; `alpha`/`beta` beyond `M` are ignored.
    pub fn set_state(&mut self, phi: f64, omega: f64, alpha: &[f64], beta: &[f64]) {
        self.phi = wrap(phi);
        (self.sin_phi, self.cos_phi) = self.phi.sin_cos();
        self.omega = omega.clamp(self.cfg.omega_min, self.cfg.omega_max);
        let m = self.cfg.harmonics;
        for (d, s) in self.alpha[..=m].iter_mut().zip(alpha) {
            *d = *s;
        }
        for (d, s) in self.beta[..=m].iter_mut().zip(beta) {
            *d = *s;
        }
    }

    /// One explicit-Euler step of length `dt` (s) with the raw input `y`
    /// (equations in the module docs). Non-finite `y` or `dt ≤ 0` leave the
    /// state unchanged (the output then repeats the current phase, error 0).
    #[inline]
    pub fn step(&mut self, y: f64, dt: f64) -> AfoOutput {
        self.step_m(y, dt, self.cfg.harmonics)
    }

    /// [`Afo::step`] over every sample of `ys` in order (the outputs
    /// discarded), with M dispatched once instead of per step.
    pub fn step_all(&mut self, ys: &[f64], dt: f64) {
        match self.cfg.harmonics {
            5 => ys.iter().for_each(|&y| {
                self.step_m(y, dt, 5);
            }),
            m => ys.iter().for_each(|&y| {
                self.step_m(y, dt, m);
            }),
        }
    }

    /// [`Afo::step`] with `m` = M harmonics, inlined into each caller so
    /// that a loop over many samples can pass a constant `m` (the harmonic
    /// loops unrolled, no per-harmonic branch: the same operations in the
    /// same order, so the same values bit for bit); `m` must be the
    /// configured M.
    #[inline(always)]
    pub(crate) fn step_m(&mut self, y: f64, dt: f64, m: usize) -> AfoOutput {
        let u = (y - self.cfg.offset) * self.cfg.scale;
        if !(u.is_finite() && dt > 0.0) {
            return AfoOutput {
                phase: self.phi,
                omega: self.omega,
                input: u,
                prediction: 0.0,
                error: 0.0,
                wrapped: false,
            };
        }
        let m = m.min(MAX_HARMONICS);
        let (s1, c1) = (self.sin_phi, self.cos_phi);
        // cos(hφ), sin(hφ) for h = 1..=M by angle addition, in two
        // independent chains (odd and even h, each advancing by 2φ) to halve
        // the dependency latency; computed again (the same operations, so
        // the same values) for the update instead of being stored.
        let c2 = c1 * c1 - s1 * s1;
        let s2 = 2.0 * s1 * c1;
        let (mut ya, mut yb) = (self.alpha[0], 0.0);
        let (mut ca, mut sa, mut cb, mut sb) = (c1, s1, c2, s2);
        let mut h = 1;
        while h <= m {
            ya += self.alpha[h] * ca + self.beta[h] * sa;
            if h < m {
                yb += self.alpha[h + 1] * cb + self.beta[h + 1] * sb;
            }
            let can = ca * c2 - sa * s2;
            sa = sa * c2 + ca * s2;
            ca = can;
            let cbn = cb * c2 - sb * s2;
            sb = sb * c2 + cb * s2;
            cb = cbn;
            h += 2;
        }
        let yhat = ya + yb;
        let e = u - yhat;
        let ge = self.cfg.learning_rate * e * dt;
        self.alpha[0] += ge;
        let (mut ca, mut sa, mut cb, mut sb) = (c1, s1, c2, s2);
        let mut h = 1;
        while h <= m {
            self.alpha[h] += ge * ca;
            self.beta[h] += ge * sa;
            if h < m {
                self.alpha[h + 1] += ge * cb;
                self.beta[h + 1] += ge * sb;
            }
            let can = ca * c2 - sa * s2;
            sa = sa * c2 + ca * s2;
            ca = can;
            let cbn = cb * c2 - sb * s2;
            sb = sb * c2 + cb * s2;
            cb = cbn;
            h += 2;
        }
        let es = e * s1;
        let dphi = dt * (self.omega - self.cfg.k_phase * es);
        let mut phi = self.phi + dphi;
        self.omega =
            (self.omega - dt * self.cfg.k_omega * es).clamp(self.cfg.omega_min, self.cfg.omega_max);
        // Rotate (sin φ, cos φ) by dφ: Taylor series of sin/cos to 5th/6th
        // order for small steps (truncation below 2e-13 per step for
        // |dφ| < 0.05, about 1e-20 for a 1 kHz step at 1 Hz), and an exact
        // resync at every wrap bounds the drift of phase and norm.
        let (sd, cd) = if dphi.abs() < 0.05 {
            let d2 = dphi * dphi;
            (
                dphi * (1.0 - d2 / 6.0 * (1.0 - d2 / 20.0)),
                1.0 - d2 / 2.0 * (1.0 - d2 / 12.0 * (1.0 - d2 / 30.0)),
            )
        } else {
            dphi.sin_cos()
        };
        self.sin_phi = s1 * cd + c1 * sd;
        self.cos_phi = c1 * cd - s1 * sd;
        let mut wrapped = false;
        if phi >= TAU {
            phi -= TAU;
            wrapped = true;
            if phi >= TAU {
                phi = phi.rem_euclid(TAU);
            }
            (self.sin_phi, self.cos_phi) = phi.sin_cos();
        } else if phi < 0.0 {
            phi = phi.rem_euclid(TAU);
            (self.sin_phi, self.cos_phi) = phi.sin_cos();
        }
        self.phi = phi;
        AfoOutput {
            phase: phi,
            omega: self.omega,
            input: u,
            prediction: yhat,
            error: e,
            wrapped,
        }
    }
}

/// `x` wrapped to `[0, 2π)`.
pub fn wrap(x: f64) -> f64 {
    let r = x.rem_euclid(TAU);
    if r >= TAU {
        0.0
    } else {
        r
    }
}

/// Statistics of one cycle (between two wraps of the phase used for cutting).
#[derive(Debug, Clone, Copy, PartialEq, Default)]
pub struct CycleStats {
    /// Duration T, s.
    pub duration: f64,
    /// Mean Ω over the cycle, rad/s.
    pub omega: f64,
    /// `sqrt(mean e²) / std(u)` over the cycle (relative prediction error).
    pub rel_error: f64,
    /// `std(u)` over the cycle (normalised units).
    pub amplitude: f64,
}

/// Convergence criteria (recipe parameters `window_cycles`,
/// `frequency_tolerance`, `error_tolerance`, `min_amplitude`).
#[derive(Debug, Clone, Copy, PartialEq)]
pub struct Criteria {
    /// Consecutive locked cycles needed to call the oscillator converged.
    pub window_cycles: usize,
    /// Largest relative change of the cycle duration from one cycle to the
    /// next, `|T − T_prev|/T`; a cycle must also have `|T·Ω̄/2π − 1|` at most
    /// twice this (the oscillator's frequency agrees with the cycle).
    pub frequency_tolerance: f64,
    /// Largest relative prediction error `sqrt(mean e²)/std(u)` of a cycle.
    pub error_tolerance: f64,
    /// Smallest `std(u)` of a cycle (normalised input: the whole signal has
    /// std 1), so that rest periods are not cycles.
    pub min_amplitude: f64,
}

impl Default for Criteria {
    fn default() -> Self {
        Criteria {
            window_cycles: 3,
            frequency_tolerance: 0.1,
            error_tolerance: 0.3,
            min_amplitude: 0.2,
        }
    }
}

impl Criteria {
    /// True when cycle `c` (following `prev`, if any) is phase locked:
    /// `|T − T_prev|/T ≤ tol_f`, `|T·Ω̄/2π − 1| ≤ 2 tol_f`,
    /// relative error ≤ `tol_e`, amplitude ≥ `min_amplitude`.
    pub fn locked(&self, c: &CycleStats, prev: Option<&CycleStats>) -> bool {
        let tf = self.frequency_tolerance;
        if !(c.duration > 0.0 && c.omega > 0.0) {
            return false;
        }
        let ok_period = (c.duration * c.omega / TAU - 1.0).abs() <= 2.0 * tf;
        let ok_change = prev.is_none_or(|p| ((c.duration - p.duration) / c.duration).abs() <= tf);
        ok_period
            && ok_change
            && c.rel_error <= self.error_tolerance
            && c.amplitude >= self.min_amplitude
    }
}

/// Accumulates per-cycle statistics sample by sample and tells when the
/// last `window_cycles` cycles were all locked. Allocation-free (`Copy`).
#[derive(Debug, Clone, Copy, PartialEq)]
pub struct ConvergenceMonitor {
    criteria: Criteria,
    n: usize,
    t: f64,
    sum_w: f64,
    sum_e2: f64,
    sum_u: f64,
    sum_u2: f64,
    last: Option<CycleStats>,
    run: usize,
}

impl ConvergenceMonitor {
    /// A monitor with no cycle yet.
    pub fn new(mut criteria: Criteria) -> Self {
        criteria.window_cycles = criteria.window_cycles.clamp(1, MAX_WINDOW);
        ConvergenceMonitor {
            criteria,
            n: 0,
            t: 0.0,
            sum_w: 0.0,
            sum_e2: 0.0,
            sum_u: 0.0,
            sum_u2: 0.0,
            last: None,
            run: 0,
        }
    }

    /// Adds one sample of length `dt` to the current cycle.
    #[inline]
    pub fn push(&mut self, out: &AfoOutput, dt: f64) {
        self.n += 1;
        self.t += dt;
        self.sum_w += out.omega;
        self.sum_e2 += out.error * out.error;
        self.sum_u += out.input;
        self.sum_u2 += out.input * out.input;
    }

    /// Closes the current cycle; returns its statistics and whether it was
    /// locked. A cycle closed with no sample returns `None`.
    pub fn end_cycle(&mut self) -> Option<(CycleStats, bool)> {
        if self.n == 0 {
            return None;
        }
        let n = self.n as f64;
        let mean_u = self.sum_u / n;
        let var_u = (self.sum_u2 / n - mean_u * mean_u).max(0.0);
        let amp = var_u.sqrt();
        let rms_e = (self.sum_e2 / n).sqrt();
        let c = CycleStats {
            duration: self.t,
            omega: self.sum_w / n,
            rel_error: if amp > 0.0 {
                rms_e / amp
            } else {
                f64::INFINITY
            },
            amplitude: amp,
        };
        let locked = self.criteria.locked(&c, self.last.as_ref());
        self.run = if locked { self.run + 1 } else { 0 };
        self.last = Some(c);
        self.restart_cycle();
        Some((c, locked))
    }

    /// Discards the samples of the current cycle without closing it (for a
    /// partial cycle, e.g. from the start of the signal to the first wrap).
    pub fn restart_cycle(&mut self) {
        self.n = 0;
        self.t = 0.0;
        self.sum_w = 0.0;
        self.sum_e2 = 0.0;
        self.sum_u = 0.0;
        self.sum_u2 = 0.0;
    }

    /// Number of consecutive locked cycles up to the last closed one.
    pub fn locked_run(&self) -> usize {
        self.run
    }

    /// True when the last `window_cycles` closed cycles were all locked.
    pub fn converged(&self) -> bool {
        self.run >= self.criteria.window_cycles
    }

    /// The criteria.
    pub fn criteria(&self) -> &Criteria {
        &self.criteria
    }
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn harmonics_by_recurrence_match_direct_evaluation() {
        let mut a = Afo::new(AfoConfig::new(1.0));
        let alpha: Vec<f64> = (0..=5).map(|h| 0.1 * h as f64 + 0.05).collect();
        let beta: Vec<f64> = (0..=5).map(|h| -0.07 * h as f64).collect();
        a.set_state(0.3, 6.0, &alpha, &beta);
        for phi in [0.0, 0.4, 2.0, 5.9] {
            let direct: f64 = alpha[0]
                + (1..=5)
                    .map(|h| alpha[h] * (h as f64 * phi).cos() + beta[h] * (h as f64 * phi).sin())
                    .sum::<f64>();
            assert!((a.predict(phi) - direct).abs() < 1e-12);
        }
    }

    #[test]
    fn time_reversed_state_predicts_the_reversed_signal() {
        // ψ = −φ, β → −β: the series at −φ equals the original at φ, and
        // the signal phase is mirrored (θ_rev(−δ) = −θ(δ)).
        let mut a = Afo::new(AfoConfig::new(1.0));
        let alpha = [0.2, 0.9, 0.1, 0.0, 0.0, 0.0];
        let beta = [0.0, 0.4, -0.3, 0.05, 0.0, 0.0];
        a.set_state(1.1, 6.0, &alpha, &beta);
        let mut r = Afo::new(AfoConfig::new(1.0));
        let nb: Vec<f64> = beta.iter().map(|b| -b).collect();
        r.set_state(-1.1, 6.0, &alpha, &nb);
        for phi in [0.0, 1.0, 3.0] {
            assert!((a.predict(phi) - r.predict(-phi)).abs() < 1e-12);
        }
        for d in [0.0, 1.0, 2.5] {
            let x = wrap(a.signal_phase(d) + r.signal_phase(-d));
            assert!(x < 1e-9 || TAU - x < 1e-9, "{x}");
        }
    }

    #[test]
    fn rotated_sin_cos_stay_equal_to_those_of_phi() {
        let mut a = Afo::new(AfoConfig::new(0.7));
        let mut worst: f64 = 0.0;
        for k in 0..50_000 {
            let t = k as f64 * 1e-3;
            // Includes large errors (square wave) that make dφ jumpy.
            let y = if (TAU * 0.8 * t).sin() > 0.0 {
                1.5
            } else {
                -1.5
            };
            a.step(y, 1e-3);
            let (s, c) = a.phase().sin_cos();
            worst = worst.max((a.sin_phi - s).abs()).max((a.cos_phi - c).abs());
        }
        assert!(worst < 1e-10, "{worst}");
        // Large steps take the exact branch.
        let mut b = Afo::new(AfoConfig::new(2.0));
        for k in 0..200 {
            b.step((k as f64 * 0.9).sin(), 0.02);
            let (s, c) = b.phase().sin_cos();
            assert!((b.sin_phi - s).abs() < 1e-10 && (b.cos_phi - c).abs() < 1e-10);
        }
    }

    #[test]
    fn bad_samples_leave_the_state_unchanged() {
        let mut a = Afo::new(AfoConfig::new(1.0));
        a.step(1.0, 1e-3);
        let before = a;
        let o = a.step(f64::NAN, 1e-3);
        assert_eq!(a, before);
        assert_eq!(o.error, 0.0);
        a.step(1.0, 0.0);
        assert_eq!(a, before);
    }

    #[test]
    fn convergence_monitor_counts_locked_cycles() {
        let mut m = ConvergenceMonitor::new(Criteria::default());
        let mut afo = Afo::new(AfoConfig::new(1.0));
        let dt = 1e-3;
        let mut k = 0;
        let mut locked_runs = Vec::new();
        while k < 20_000 {
            let o = afo.step(2f64.sqrt() * (TAU * k as f64 * dt).sin(), dt);
            m.push(&o, dt);
            if o.wrapped {
                let (c, _) = m.end_cycle().unwrap();
                assert!(c.duration > 0.0);
                locked_runs.push(m.locked_run());
            }
            k += 1;
        }
        assert!(m.converged(), "{locked_runs:?}");
        assert!(locked_runs[0] == 0 || locked_runs[0] == 1);
        assert!(*locked_runs.last().unwrap() >= 10, "{locked_runs:?}");
        assert!(m.end_cycle().is_some());
        assert!(m.end_cycle().is_none());
    }
}
