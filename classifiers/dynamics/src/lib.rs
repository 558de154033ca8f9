//! taskframe dynamics models for condition 3 of Peternel et al. 2017: the
//! `mass-spring-damper` model of eq. (7), plus the public signal helpers
//! (amplitude normalisation, time derivatives over phase) that any other
//! dynamics-model crate can reuse.
//!
//! A dynamics model decides whether a consistent force pattern is a side
//! effect of producing a consistent motion (method.md §3, condition 3). It
//! implements [`taskframe_core::plugin::DynamicsModel`] and registers itself
//! in the stage table `dynamics`; the derivation (`peternel2017`) builds the
//! models named in its `dynamics` list.
//!
//! A new model lives in its own crate that depends on `taskframe-core`
//! (and on this crate for the helpers), implements the trait and submits a
//! [`taskframe_core::registry::PluginEntry`], as `taskframe-friction`
//! (Coulomb and viscous friction) does; see `docs/derivation.md`.
#![forbid(unsafe_code)]

use taskframe_core::params::PluginParams;
use taskframe_core::plugin::{BuildContext, DynamicsModel, DynamicsSignals};
use taskframe_core::registry::{ParamDoc, PluginEntry};
use taskframe_core::RecipeError;

/// Plugins this crate registers, as `(stage table, name)`; the
/// registration test in `taskframe-plugins` checks each is registered.
pub const PLUGINS: &[(&str, &str)] = &[("dynamics", "mass-spring-damper")];

/// Relative tolerance below which a signal counts as constant (method.md
/// §3: "a constant signal normalises to 0").
///
/// A signal whose range is at most `CONSTANT_TOLERANCE × floor` is treated
/// as constant, where `floor` is the signal's own largest magnitude (or,
/// for a derivative, the magnitude of what it was derived from divided by
/// `dt^k`). This only absorbs floating-point rounding (≈ 1e-16 relative):
/// without it, a mean trajectory that is constant up to rounding would be
/// blown up to a ±1 pattern of rounding noise.
pub const CONSTANT_TOLERANCE: f64 = 1e-12;

/// Arithmetic mean of `v` (0 for an empty slice).
pub fn mean(v: &[f64]) -> f64 {
    if v.is_empty() {
        0.0
    } else {
        v.iter().sum::<f64>() / v.len() as f64
    }
}

/// `range(v) = max(v) − min(v)` (method.md §3; 0 for an empty slice).
pub fn range(v: &[f64]) -> f64 {
    if v.is_empty() {
        return 0.0;
    }
    let (lo, hi) = v
        .iter()
        .fold((f64::INFINITY, f64::NEG_INFINITY), |(a, b), x| {
            (a.min(*x), b.max(*x))
        });
    hi - lo
}

/// Largest magnitude `max |v|` (0 for an empty slice).
pub fn max_abs(v: &[f64]) -> f64 {
    v.iter().fold(0.0_f64, |a, x| a.max(x.abs()))
}

/// Amplitude normalisation of method.md §3 (the "subscript *" of eqs.
/// (8)–(10) of Peternel 2017), written into `out`:
///
/// `v* = (v − mean(v)) / (range(v)/2)`, so `v*` spans `[−1, 1]` when `v` is
/// symmetric about its mean.
///
/// A constant signal normalises to 0: when `range(v) ≤ CONSTANT_TOLERANCE ×
/// max(max|v|, noise_scale)` every `out[j]` is 0. `noise_scale` is the
/// magnitude the signal's rounding noise is relative to: 0 for a measured
/// signal, `max|x| / dt^k` for a k-th derivative of `x` (see
/// [`derivative_noise_scale`]). Never NaN for finite input.
///
/// # Panics
/// Never; `out` shorter than `v` is filled as far as it goes.
///
/// # Example
/// ```
/// let mut out = [0.0; 3];
/// taskframe_dynamics::normalise_into(&[1.0, 2.0, 3.0], 0.0, &mut out);
/// assert_eq!(out, [-1.0, 0.0, 1.0]);
/// taskframe_dynamics::normalise_into(&[5.0, 5.0, 5.0], 0.0, &mut out);
/// assert_eq!(out, [0.0, 0.0, 0.0]);
/// ```
pub fn normalise_into(v: &[f64], noise_scale: f64, out: &mut [f64]) {
    let r = range(v);
    let floor = CONSTANT_TOLERANCE * max_abs(v).max(noise_scale);
    if r <= floor || !r.is_finite() {
        out.iter_mut().for_each(|o| *o = 0.0);
        return;
    }
    let m = mean(v);
    let half = r / 2.0;
    for (o, x) in out.iter_mut().zip(v) {
        *o = (x - m) / half;
    }
}

/// [`normalise_into`] with a new vector and no derivative noise scale.
pub fn normalise(v: &[f64]) -> Vec<f64> {
    let mut out = vec![0.0; v.len()];
    normalise_into(v, 0.0, &mut out);
    out
}

/// Time step between phase points: `dt = T / (N − 1)` with `T` the mean
/// segment duration and `N` the number of phase points (method.md §3: the
/// mean segment duration turns phase into time). 0 when `N < 2`.
pub fn phase_step(duration: f64, points: usize) -> f64 {
    if points < 2 {
        0.0
    } else {
        duration / (points - 1) as f64
    }
}

/// Time derivative on a uniform grid with step `dt`, written into `out`
/// (method.md §3): central differences inside,
/// `out[j] = (v[j+1] − v[j−1]) / (2 dt)`, one-sided at the ends,
/// `out[0] = (v[1] − v[0]) / dt`, `out[N−1] = (v[N−1] − v[N−2]) / dt`.
/// This is `numpy.gradient(v, dt)` with its default `edge_order=1`.
///
/// Fewer than two samples, or `dt ≤ 0` / non-finite, give all zeros (no
/// slope can be measured).
///
/// # Example
/// ```
/// let mut d = [0.0; 4];
/// taskframe_dynamics::derivative_into(&[0.0, 1.0, 4.0, 9.0], 0.5, &mut d);
/// assert_eq!(d, [2.0, 4.0, 8.0, 10.0]);
/// ```
pub fn derivative_into(v: &[f64], dt: f64, out: &mut [f64]) {
    let n = v.len().min(out.len());
    if n < 2 || !(dt > 0.0 && dt.is_finite()) {
        out.iter_mut().for_each(|o| *o = 0.0);
        return;
    }
    out[0] = (v[1] - v[0]) / dt;
    out[n - 1] = (v[n - 1] - v[n - 2]) / dt;
    let inv = 1.0 / (2.0 * dt);
    for j in 1..n - 1 {
        out[j] = (v[j + 1] - v[j - 1]) * inv;
    }
}

/// [`derivative_into`] with a new vector.
pub fn derivative(v: &[f64], dt: f64) -> Vec<f64> {
    let mut out = vec![0.0; v.len()];
    derivative_into(v, dt, &mut out);
    out
}

/// Velocity and acceleration of `x` over a segment of duration `duration`
/// sampled at `x.len()` phase points: `ẋ = D x`, `ẍ = D ẋ` with `D` the
/// derivative of [`derivative_into`] and `dt` from [`phase_step`].
pub fn velocity_acceleration(x: &[f64], duration: f64) -> (Vec<f64>, Vec<f64>) {
    let dt = phase_step(duration, x.len());
    let xd = derivative(x, dt);
    let xdd = derivative(&xd, dt);
    (xd, xdd)
}

/// The rounding-noise magnitude of the `order`-th derivative of `x` on a
/// grid with step `dt`: `max|x| / dt^order` (0 when `dt ≤ 0`). Pass it to
/// [`normalise_into`] so that the derivative of a (rounding-)constant or
/// linear signal counts as constant.
pub fn derivative_noise_scale(x: &[f64], dt: f64, order: i32) -> f64 {
    if dt > 0.0 && dt.is_finite() {
        max_abs(x) / dt.powi(order)
    } else {
        0.0
    }
}

/// `mean_j |a[j] − b[j]|`, the signed comparison of eqs. (8)–(10) of
/// Peternel 2017 (0 for empty input).
pub fn mean_abs_difference(a: &[f64], b: &[f64]) -> f64 {
    let n = a.len().min(b.len());
    if n == 0 {
        return 0.0;
    }
    a.iter().zip(b).map(|(x, y)| (x - y).abs()).sum::<f64>() / n as f64
}

/// Parameters of `mass-spring-damper` (none).
#[derive(Debug, Clone, Default, serde::Deserialize)]
#[serde(deny_unknown_fields)]
pub struct MassSpringDamperParams {}

/// The mass-spring-damper environment of eq. (7) of Peternel 2017,
/// `F = m ẍ + b ẋ + k x`, checked term by term (eqs. (8)–(10)):
///
/// `q_k = mean|F* − x*|`, `q_b = mean|F* − ẋ*|`, `q_m = mean|F* − ẍ*|`,
///
/// with `v*` the amplitude normalisation of [`normalise_into`]. The
/// comparison is signed, as in the paper: with the force the tool exerts on
/// the environment and positive m, b, k, a force explained by one term has
/// `F* ≈ term*`; an inverted force (`F* ≈ −x*`) is *not* explained
/// (`q ≈ 2 mean|x*|`).
///
/// Each q lies in `[0, 2]` when the signals span `[−1, 1]` and is 0 when
/// both compared signals are constant. Never NaN for finite input.
#[derive(Debug, Clone, Copy, Default, PartialEq, Eq)]
pub struct MassSpringDamper;

impl MassSpringDamper {
    /// `[q_k, q_b, q_m]` for one axis (eqs. (8)–(10)); see the type docs.
    pub fn q(signals: &DynamicsSignals<'_>) -> [f64; 3] {
        let n = signals.force.len();
        let dt = phase_step(signals.duration, n);
        let mut f = vec![0.0; n];
        let mut other = vec![0.0; n];
        normalise_into(signals.force, 0.0, &mut f);
        let mut out = [0.0; 3];
        let terms: [(&[f64], i32); 3] = [(signals.x, 0), (signals.xd, 1), (signals.xdd, 2)];
        for (o, (v, order)) in out.iter_mut().zip(terms) {
            let scale = if order == 0 {
                0.0
            } else {
                derivative_noise_scale(signals.x, dt, order)
            };
            normalise_into(v, scale, &mut other);
            *o = mean_abs_difference(&f, &other);
        }
        out
    }
}

impl DynamicsModel for MassSpringDamper {
    fn residuals(&self, signals: &DynamicsSignals<'_>) -> Vec<(String, f64)> {
        let [k, b, m] = MassSpringDamper::q(signals);
        vec![("q_k".into(), k), ("q_b".into(), b), ("q_m".into(), m)]
    }
}

fn build(params: &PluginParams, _: &BuildContext) -> Result<Box<dyn DynamicsModel>, RecipeError> {
    let _: MassSpringDamperParams = params.parse()?;
    Ok(Box::new(MassSpringDamper))
}

taskframe_core::inventory::submit! {
    PluginEntry::<dyn DynamicsModel> {
        name: "mass-spring-damper",
        summary: "eq. (7) F = m x'' + b x' + k x: residuals q_k, q_b, q_m of the normalised signals (eqs. 8-10)",
        params: &[] as &[ParamDoc],
        build,
    }
}
