//! The demonstrator's body: noise processes (tremor, motor noise), muscle
//! activation from effort, and the raw EMG it produces.

use crate::params::{MuscleParams, MUSCLES};
use crate::rng::Xoshiro256;
use taskframe_core::signal::Biquad;

/// An AR(1) sequence with unit stationary variance:
/// `u_k = ρ u_{k−1} + √(1−ρ²) ξ_k`, `ξ ~ N(0, 1)`, `u_0 = ξ_0`.
pub fn ar1(rng: &mut Xoshiro256, n: usize, rho: f64) -> Vec<f64> {
    let mut out = Vec::with_capacity(n);
    let mut u = rng.normal();
    let g = (1.0 - rho * rho).sqrt();
    for _ in 0..n {
        out.push(u);
        u = rho * u + g * rng.normal();
    }
    out
}

/// Ornstein–Uhlenbeck force noise, exact discretisation at step `dt`:
/// `n_{k+1} = e^{−dt/τ} n_k + σ √(1 − e^{−2dt/τ}) ξ_k` (stationary RMS σ).
#[derive(Debug, Clone)]
pub struct OrnsteinUhlenbeck {
    a: f64,
    g: f64,
    /// Current value.
    pub value: f64,
}

impl OrnsteinUhlenbeck {
    /// A process with RMS `sigma` and correlation time `tau`, started from
    /// its stationary distribution.
    pub fn new(sigma: f64, tau: f64, dt: f64, rng: &mut Xoshiro256) -> Self {
        let a = (-dt / tau).exp();
        OrnsteinUhlenbeck {
            a,
            g: sigma * (1.0 - a * a).sqrt(),
            value: sigma * rng.normal(),
        }
    }
    /// Advances one step.
    pub fn step(&mut self, rng: &mut Xoshiro256) -> f64 {
        self.value = self.a * self.value + self.g * rng.normal();
        self.value
    }
}

/// Band-limited noise: white noise through an RBJ band-pass biquad (peak
/// gain 1 at `f0`, quality `q`), scaled to unit RMS.
///
/// RBJ cookbook band-pass (constant 0 dB peak): `w0 = 2π f0/fs`,
/// `α = sin w0 / (2q)`, `b = [α, 0, −α] / (1+α)`,
/// `a = [−2 cos w0, 1 − α] / (1+α)`.
#[derive(Debug, Clone)]
pub struct BandNoise {
    b: [f64; 3],
    a: [f64; 2],
    z1: f64,
    z2: f64,
    scale: f64,
}

impl BandNoise {
    /// The band-pass at `f0` Hz with quality `q` at rate `fs`.
    pub fn new(f0: f64, q: f64, fs: f64) -> Self {
        let w0 = std::f64::consts::TAU * f0 / fs;
        let alpha = w0.sin() / (2.0 * q);
        let n = 1.0 + alpha;
        let b = [alpha / n, 0.0, -alpha / n];
        let a = [-2.0 * w0.cos() / n, (1.0 - alpha) / n];
        let bq = Biquad { b, a };
        let var = band_variance(&[(bq, 1)]);
        BandNoise {
            b,
            a,
            z1: 0.0,
            z2: 0.0,
            scale: 1.0 / var.sqrt(),
        }
    }
    /// The biquad of the band-pass.
    pub fn biquad(&self) -> Biquad {
        Biquad {
            b: self.b,
            a: self.a,
        }
    }
    /// Filters one white sample; the output has unit RMS in steady state.
    #[inline]
    pub fn step(&mut self, white: f64) -> f64 {
        let y = self.b[0] * white + self.z1;
        self.z1 = self.b[1] * white - self.a[0] * y + self.z2;
        self.z2 = self.b[2] * white - self.a[1] * y;
        y * self.scale
    }
}

/// `|H(e^{jω})|²` of a biquad.
fn gain2(bq: &Biquad, w: f64) -> f64 {
    let (c1, s1) = (w.cos(), -w.sin());
    let (c2, s2) = ((2.0 * w).cos(), -(2.0 * w).sin());
    let nr = bq.b[0] + bq.b[1] * c1 + bq.b[2] * c2;
    let ni = bq.b[1] * s1 + bq.b[2] * s2;
    let dr = 1.0 + bq.a[0] * c1 + bq.a[1] * c2;
    let di = bq.a[0] * s1 + bq.a[1] * s2;
    (nr * nr + ni * ni) / (dr * dr + di * di)
}

/// Output variance of unit-variance white noise through a cascade of
/// biquads, each `(filter, power)` contributing `|H|^(2·power)`:
/// `σ² = (1/π) ∫₀^π Π |H_i|^(2 p_i) dω` (midpoint rule, 8192 points).
pub fn band_variance(chain: &[(Biquad, i32)]) -> f64 {
    let n = 8192;
    let mut sum = 0.0;
    for k in 0..n {
        let w = std::f64::consts::PI * (k as f64 + 0.5) / n as f64;
        let mut g = 1.0;
        for (bq, p) in chain {
            g *= gain2(bq, w).powi(*p);
        }
        sum += g;
    }
    sum / n as f64
}

/// The expected EMG envelope at full activation for each muscle: the MVC
/// value of the manifest.
///
/// The carrier has unit RMS; after the analysis' 20 Hz high-pass run
/// forward and backward (|H_hp|⁴) it is Gaussian with standard deviation
/// `ρ = √(band_variance(bp² · hp⁴)) / √(band_variance(bp²))`, and the mean
/// of its rectified value is `ρ √(2/π)` (the low-pass keeps the mean).
/// So `MVC_m = gain_m · ρ · √(2/π)`, as a lab measures it from a maximal
/// contraction.
pub fn mvc(m: &MuscleParams, fs: f64) -> [f64; 8] {
    let bp = BandNoise::new(m.carrier_hz, m.carrier_q, fs).biquad();
    let hp = Biquad::butter_highpass(20.0, fs);
    let rho = (band_variance(&[(bp, 1), (hp, 2)]) / band_variance(&[(bp, 1)])).sqrt();
    let k = rho * (2.0 / std::f64::consts::PI).sqrt();
    let mut out = [0.0; 8];
    for (o, g) in out.iter_mut().zip(m.gain) {
        *o = g * k;
    }
    out
}

/// Activation of each muscle from the common effort `e` (already through
/// activation dynamics) and co-contraction `κ`:
/// `A_m = clamp(rest + w_m (e + κ), 0, 1)`.
#[inline]
pub fn activations(m: &MuscleParams, effort: f64, kappa: f64, out: &mut [f64; 8]) {
    for (o, w) in out.iter_mut().zip(m.weights) {
        *o = (m.rest + w * (effort + kappa)).clamp(0.0, 1.0);
    }
}

/// Effort of a hand force: `e = (|F_hand| / F_max)^p`.
#[inline]
pub fn effort(m: &MuscleParams, f: &[f64; 3]) -> f64 {
    let n = (f[0] * f[0] + f[1] * f[1] + f[2] * f[2]).sqrt() / m.force_max_n;
    if m.exponent == 1.0 {
        n
    } else if m.exponent == 2.0 {
        n * n
    } else {
        n.powf(m.exponent)
    }
}

/// Names of the EMG columns.
pub fn muscle_names() -> Vec<String> {
    MUSCLES.iter().map(|s| s.to_string()).collect()
}

#[cfg(test)]
mod tests {
    use super::*;
    use taskframe_core::signal::{emg_activation, EmgParams};

    #[test]
    fn band_noise_has_unit_rms() {
        let mut rng = Xoshiro256::new(3);
        let mut b = BandNoise::new(100.0, 0.5, 1000.0);
        let n = 200_000;
        let mut s2 = 0.0;
        for k in 0..n + 1000 {
            let y = b.step(rng.normal());
            if k >= 1000 {
                s2 += y * y;
            }
        }
        let rms = (s2 / n as f64).sqrt();
        assert!((rms - 1.0).abs() < 0.02, "{rms}");
    }

    #[test]
    fn envelope_at_full_activation_equals_mvc() {
        // The analysis' own envelope of a constant full activation is the
        // MVC value (1 after division), within the noise of 20 s of data.
        let m = MuscleParams::default();
        let fs = 1000.0;
        let mvc = mvc(&m, fs);
        let mut rng = Xoshiro256::new(11);
        let mut b = BandNoise::new(m.carrier_hz, m.carrier_q, fs);
        let raw: Vec<f64> = (0..20_000)
            .map(|_| m.gain[0] * b.step(rng.normal()))
            .collect();
        let a = emg_activation(&raw, fs, mvc[0], &EmgParams::default());
        let mean = a[1000..19_000].iter().sum::<f64>() / 18_000.0;
        assert!((mean - 1.0).abs() < 0.02, "{mean}");
    }

    #[test]
    fn ar1_is_unit_variance_and_correlated() {
        let mut rng = Xoshiro256::new(5);
        let u = ar1(&mut rng, 100_000, 0.6);
        let var = u.iter().map(|x| x * x).sum::<f64>() / u.len() as f64;
        let c1 = u.windows(2).map(|w| w[0] * w[1]).sum::<f64>() / (u.len() - 1) as f64;
        assert!((var - 1.0).abs() < 0.03, "{var}");
        assert!((c1 - 0.6).abs() < 0.03, "{c1}");
    }
}
