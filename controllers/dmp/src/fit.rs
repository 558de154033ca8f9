//! Fitting DMPs to a demonstration (off the control loop; may allocate).

use nalgebra::DMatrix;

use crate::basis::Basis;
use crate::discrete::DiscreteState;
use crate::rhythmic::RhythmicState;
use crate::{Convention, DmpParams, Scaling};

/// `−ln 0.01`: movement_primitives' canonical decay (x(τ) = 0.01).
pub const ALPHA_X_MP: f64 = 4.605_170_185_988_091;

/// Overlap of movement_primitives' RBFs (`ForcingTerm(..., overlap=0.8)`).
pub const OVERLAP_MP: f64 = 0.8;

/// Column `d` of a row-major `samples × dims` array.
pub fn column(values: &[f64], dims: usize, d: usize) -> Vec<f64> {
    values.iter().skip(d).step_by(dims).copied().collect()
}

/// Derivative of uniformly sampled `y` (step `h`): central differences
/// inside; at the ends second-order one-sided differences
/// (`(−3y₀ + 4y₁ − y₂)/2h`), as `numpy.gradient(edge_order=2)`.
pub fn gradient2(y: &[f64], h: f64) -> Vec<f64> {
    let n = y.len();
    let mut g = vec![0.0; n];
    let c = 0.5 / h;
    for (gj, w) in g[1..n - 1].iter_mut().zip(y.windows(3)) {
        *gj = (w[2] - w[0]) * c;
    }
    g[0] = (-3.0 * y[0] + 4.0 * y[1] - y[2]) * c;
    g[n - 1] = (3.0 * y[n - 1] - 4.0 * y[n - 2] + y[n - 3]) * c;
    g
}

/// `numpy.gradient` with its default `edge_order=1`: central inside,
/// first-order one-sided at the ends.
pub fn gradient1(y: &[f64], h: f64) -> Vec<f64> {
    let n = y.len();
    let mut g = vec![0.0; n];
    let c = 0.5 / h;
    for (gj, w) in g[1..n - 1].iter_mut().zip(y.windows(3)) {
        *gj = (w[2] - w[0]) * c;
    }
    g[0] = (y[1] - y[0]) / h;
    g[n - 1] = (y[n - 1] - y[n - 2]) / h;
    g
}

/// Whether a pattern is periodic: for every dimension, with `R` its range,
/// `|y(1) − y(0)| ≤ tol_value · R` and `|y'(1) − y'(0)| ≤ tol_slope · R`,
/// slopes `dy/dφ` per unit phase by second-order one-sided differences at
/// the ends. A constant dimension (R = 0) is not periodic.
pub fn is_periodic(values: &[f64], dims: usize, tol_value: f64, tol_slope: f64) -> bool {
    let n = values.len() / dims;
    if n < 4 {
        return false;
    }
    let h = 1.0 / (n as f64 - 1.0);
    (0..dims).all(|d| {
        let y = column(values, dims, d);
        let (lo, hi) = y
            .iter()
            .fold((f64::INFINITY, f64::NEG_INFINITY), |(a, b), v| {
                (a.min(*v), b.max(*v))
            });
        let r = hi - lo;
        if r <= 0.0 {
            return false;
        }
        let s0 = (-3.0 * y[0] + 4.0 * y[1] - y[2]) / (2.0 * h);
        let s1 = (3.0 * y[n - 1] - 4.0 * y[n - 2] + y[n - 3]) / (2.0 * h);
        (y[n - 1] - y[0]).abs() <= tol_value * r && (s1 - s0).abs() <= tol_slope * r
    })
}

fn range(y: &[f64]) -> f64 {
    let (lo, hi) = y
        .iter()
        .fold((f64::INFINITY, f64::NEG_INFINITY), |(a, b), v| {
            (a.min(*v), b.max(*v))
        });
    hi - lo
}

/// Fits a discrete DMP to `samples × dims` values over `[0, duration]`.
///
/// Target forcing (Ijspeert 2013 eq. 2.12): `f_t = τ² ÿ − α (β (g − y) − τ ẏ)`
/// with `g = y(τ)`, `y0 = y(0)`.
/// - taskframe: derivatives by [`gradient2`] (applied twice), weights by
///   locally weighted regression (eq. 2.14) `w_i = Σ_j ψ_ij x_j f_j /
///   (Σ_j ψ_ij x_j² + λ)` in demonstration units (σ = 1 at the
///   demonstration).
/// - movement_primitives: derivatives by [`gradient1`] with final velocity
///   and acceleration set to 0, weights by joint ridge least squares
///   `W = pinv(X Xᵀ + λ I) X F` with `X_ij = x_j ψ_i(x_j)/Σ_k ψ_k(x_j)`
///   (their `dmp_imitate`).
pub fn fit_discrete(
    values: &[f64],
    dims: usize,
    duration: f64,
    p: &DmpParams,
) -> Result<DiscreteState, String> {
    let n = values.len() / dims;
    let k = p.basis;
    let tau = duration;
    let h = tau / (n as f64 - 1.0);
    let (alpha, beta) = (p.alpha, p.beta());
    let mp = p.convention == Convention::MovementPrimitives;
    let (alpha_x, basis, scaling) = if mp {
        (
            ALPHA_X_MP,
            Basis::phase_gaussian_mp(k, ALPHA_X_MP, OVERLAP_MP),
            Scaling::None,
        )
    } else {
        (p.alpha_x, Basis::time_gaussian(k, p.overlap), p.scaling)
    };
    let mut start = vec![0.0; dims];
    let mut goal = vec![0.0; dims];
    let mut demo_offset = vec![0.0; dims];
    // Targets, samples × dims.
    let mut f = vec![0.0; n * dims];
    for d in 0..dims {
        let y = column(values, dims, d);
        let (yd, ydd) = if mp {
            let mut yd = gradient1(&y, h);
            yd[n - 1] = 0.0;
            let mut ydd = gradient1(&yd, h);
            ydd[n - 1] = 0.0;
            (yd, ydd)
        } else {
            let yd = gradient2(&y, h);
            let ydd = gradient2(&yd, h);
            (yd, ydd)
        };
        let g = y[n - 1];
        start[d] = y[0];
        goal[d] = g;
        let off = g - y[0];
        // Degenerate goal offset (Ijspeert 2013 §3.1.3): below 1e-3 of the
        // range the (g − y0) scaling is switched off for this dimension.
        demo_offset[d] = if scaling == Scaling::GoalOffset && off.abs() > 1e-3 * range(&y) {
            off
        } else {
            0.0
        };
        for j in 0..n {
            f[j * dims + d] = tau * tau * ydd[j] - alpha * (beta * (g - y[j]) - tau * yd[j]);
        }
    }
    let arg = |s: f64, x: f64| if mp { x } else { s };
    let mut win = basis.window();
    let mut weights = vec![0.0; dims * k];
    if mp {
        let mut x_mat = DMatrix::<f64>::zeros(k, n);
        for j in 0..n {
            let s = j as f64 / (n as f64 - 1.0);
            let x = (-alpha_x * s).exp();
            basis.eval(arg(s, x), &mut win);
            for (i, v) in win.active() {
                x_mat[(i, j)] = x * v * win.inv_sum();
            }
        }
        let f_mat = DMatrix::from_row_slice(n, dims, &f);
        let w = ridge(&x_mat, &f_mat, p.regularization)?;
        for d in 0..dims {
            for i in 0..k {
                weights[d * k + i] = w[(i, d)];
            }
        }
    } else if let Basis::TimeGaussian { h, .. } = basis {
        lwr_time_gaussian(&f, dims, n, k, h, alpha_x, p.regularization, &mut weights);
    } else {
        return Err("the taskframe discrete fit needs a time_gaussian basis".into());
    }
    if weights.iter().any(|w| !w.is_finite()) {
        return Err("the fit produced non-finite weights (check the demonstration)".into());
    }
    Ok(DiscreteState {
        convention: p.convention,
        dims,
        tau,
        alpha,
        beta,
        alpha_x,
        scaling,
        basis,
        weights,
        start,
        goal,
        demo_offset,
    })
}

/// Fits a rhythmic DMP to one period: `samples × dims` values over
/// `[0, period]`, both ends included.
///
/// The linear drift `(y(T) − y(0)) j/(N−1)` is removed so the pattern closes
/// exactly, the duplicated end sample dropped; derivatives by periodic
/// central differences; anchor `g` = mean; `τ = T/(2π)`; target
/// `f_t = τ² ÿ − α (β (g − y) − τ ẏ)`; weights (r = 1) by joint ridge least
/// squares `W = (X Xᵀ + λ I)⁻¹ X F` with `X_ij = ψ_i(φ_j)/Σ_k ψ_k(φ_j)`.
///
/// **Choice:** not LWR. The forcing term of a rhythmic DMP is dominated by
/// `α β (y − g)`, and LWR's kernel smoothing (the weight is a local average,
/// then averaged again by the normalised basis) attenuates a harmonic `n` by
/// about `n²/h` — 1.1 % for the fundamental with K = 50, overlap 0.5, which
/// shows 1:1 in the amplitude. Least squares has no such bias.
pub fn fit_rhythmic(
    values: &[f64],
    dims: usize,
    period: f64,
    p: &DmpParams,
) -> Result<RhythmicState, String> {
    let n_all = values.len() / dims;
    let n = n_all - 1;
    let k = p.basis;
    let h = period / n as f64;
    let tau = period / std::f64::consts::TAU;
    let (alpha, beta) = (p.alpha, p.beta());
    let basis = Basis::von_mises(k, p.overlap);
    let mut win = basis.window();
    let mut anchor = vec![0.0; dims];
    let mut amplitude = vec![0.0; dims];
    let mut start = vec![0.0; dims];
    let mut f = vec![0.0; n * dims];
    for d in 0..dims {
        let raw = column(values, dims, d);
        let drift = raw[n] - raw[0];
        let y: Vec<f64> = (0..n)
            .map(|j| raw[j] - drift * j as f64 / n as f64)
            .collect();
        let g = y.iter().sum::<f64>() / n as f64;
        anchor[d] = g;
        amplitude[d] = 0.5 * range(&y);
        start[d] = y[0];
        for j in 0..n {
            let (a, b) = (y[(j + n - 1) % n], y[(j + 1) % n]);
            let yd = (b - a) / (2.0 * h);
            let ydd = (b - 2.0 * y[j] + a) / (h * h);
            f[j * dims + d] = tau * tau * ydd - alpha * (beta * (g - y[j]) - tau * yd);
        }
    }
    // Joint least squares on the normalised features (see the doc comment),
    // normal equations accumulated over each sample's active window.
    // Only the pairs (p ≤ q) of each window are accumulated (into
    // a[i k + l] for the p-th and q-th active functions i, l); the full
    // matrix is M + Mᵀ off the diagonal.
    let mut a = vec![0.0; k * k];
    let mut b = vec![0.0; k * dims];
    let mut act: Vec<(usize, f64)> = Vec::with_capacity(k);
    for j in 0..n {
        let phi = std::f64::consts::TAU * j as f64 / n as f64;
        basis.eval(phi, &mut win);
        let inv = win.inv_sum();
        act.clear();
        act.extend(win.active().map(|(i, v)| (i, v * inv)));
        let fj = &f[j * dims..(j + 1) * dims];
        for (p, &(i, vi)) in act.iter().enumerate() {
            let row = &mut a[i * k..(i + 1) * k];
            row[i] += vi * vi;
            for &(l, vl) in &act[p + 1..] {
                row[l] += vi * vl;
            }
            for (bd, fd) in b[i * dims..(i + 1) * dims].iter_mut().zip(fj) {
                *bd += vi * fd;
            }
        }
    }
    let mut am = DMatrix::<f64>::zeros(k, k);
    for i in 0..k {
        for l in 0..k {
            am[(i, l)] = if i == l {
                a[i * k + i]
            } else {
                a[i * k + l] + a[l * k + i]
            };
        }
    }
    let b = DMatrix::from_row_slice(k, dims, &b);
    let a = am;
    let w = solve_spd(a, b, p.regularization)?;
    let mut weights = vec![0.0; dims * k];
    for d in 0..dims {
        for i in 0..k {
            weights[d * k + i] = w[(i, d)];
        }
    }
    if weights.iter().any(|w| !w.is_finite()) {
        return Err("the fit produced non-finite weights (check the demonstration)".into());
    }
    Ok(RhythmicState {
        dims,
        period,
        alpha,
        beta,
        basis,
        weights,
        anchor,
        amplitude,
        start,
    })
}

/// Ridge regression as movement_primitives' `ridge_regression`:
/// `W = pinv(X Xᵀ + λ I) X F` (`numpy.linalg.pinv`: singular values below
/// `1e-15 σ_max` dropped). `X` is `K × n`, `F` is `n × D`; returns `K × D`.
pub fn ridge(x: &DMatrix<f64>, f: &DMatrix<f64>, lambda: f64) -> Result<DMatrix<f64>, String> {
    let k = x.nrows();
    let a = x * x.transpose() + DMatrix::identity(k, k) * lambda;
    let svd = a.svd(true, true);
    let smax = svd.singular_values.max();
    let pinv = svd
        .pseudo_inverse(1e-15 * smax)
        .map_err(|e| format!("least squares failed: {e}"))?;
    Ok(pinv * (x * f))
}

/// Solves `(A + λ I) W = B` for a symmetric positive (semi)definite `A`:
/// Cholesky, or the pseudo-inverse if `A + λ I` is singular.
pub fn solve_spd(a: DMatrix<f64>, b: DMatrix<f64>, lambda: f64) -> Result<DMatrix<f64>, String> {
    let k = a.nrows();
    let a = a + DMatrix::identity(k, k) * lambda;
    if let Some(ch) = a.clone().cholesky() {
        let w = ch.solve(&b);
        if w.iter().all(|v| v.is_finite()) {
            return Ok(w);
        }
    }
    let svd = a.svd(true, true);
    let smax = svd.singular_values.max();
    let pinv = svd
        .pseudo_inverse(1e-15 * smax)
        .map_err(|e| format!("least squares failed: {e}"))?;
    Ok(pinv * b)
}

/// LWR (Ijspeert 2013 eq. 2.14) for equal-width Gaussians in phase time on
/// uniformly spaced samples `s_j = j/(n−1)`: per basis function `i`,
/// `w_i = Σ_j ψ_i(s_j) x_j f_j / (Σ_j ψ_i(s_j) x_j² + λ)`, the sums running
/// outwards from the sample nearest `c_i` with the product recurrence
/// `ψ(s ± δ) = ψ(s) a_±`, `a_± ← a_± exp(−2hδ²)` until `ψ < exp(−30)`.
#[allow(clippy::too_many_arguments)]
fn lwr_time_gaussian(
    f: &[f64],
    dims: usize,
    n: usize,
    k: usize,
    h: f64,
    alpha_x: f64,
    lambda: f64,
    weights: &mut [f64],
) {
    let delta = 1.0 / (n as f64 - 1.0);
    // Rows `[x_j², x_j f_j0, …, x_j f_j(D−1)]`, x_j by the exact ratio
    // exp(−α_x δ).
    let w = dims + 1;
    let step = (-alpha_x * delta).exp();
    let mut rows = vec![0.0; n * w];
    let mut x = 1.0;
    for (row, fj) in rows.chunks_exact_mut(w).zip(f.chunks_exact(dims)) {
        row[0] = x * x;
        for (r, fv) in row[1..].iter_mut().zip(fj) {
            *r = x * fv;
        }
        x *= step;
    }
    match w {
        2 => lwr_sums::<2>(&rows, n, k, h, lambda, weights),
        3 => lwr_sums::<3>(&rows, n, k, h, lambda, weights),
        4 => lwr_sums::<4>(&rows, n, k, h, lambda, weights),
        5 => lwr_sums::<5>(&rows, n, k, h, lambda, weights),
        7 => lwr_sums::<7>(&rows, n, k, h, lambda, weights),
        _ => lwr_sums_dyn(&rows, w, n, k, h, lambda, weights),
    }
}

/// The sums of [`lwr_time_gaussian`] for rows of `W = D + 1` values.
fn lwr_sums<const W: usize>(
    rows: &[f64],
    n: usize,
    k: usize,
    h: f64,
    lambda: f64,
    weights: &mut [f64],
) {
    let delta = 1.0 / (n as f64 - 1.0);
    let dc = 1.0 / (k as f64 - 1.0);
    let q = (-2.0 * h * delta * delta).exp();
    let floor = (-30.0f64).exp();
    let rows: Vec<[f64; W]> = rows
        .chunks_exact(W)
        .map(|r| std::array::from_fn(|q| r[q]))
        .collect();
    for i in 0..k {
        let c = i as f64 * dc;
        let j0 = ((c / delta).round() as usize).min(n - 1);
        let e = j0 as f64 * delta - c;
        let p0 = (-h * e * e).exp();
        let a0 = (-h * (2.0 * e * delta + delta * delta)).exp();
        let mut acc = [0.0; W];
        for (v, r) in acc.iter_mut().zip(&rows[j0]) {
            *v = p0 * r;
        }
        walk(rows[j0 + 1..].iter(), p0, a0, q, floor, &mut acc);
        walk(rows[..j0].iter().rev(), p0, q / a0, q, floor, &mut acc);
        let qd = acc[0] + lambda;
        for d in 0..W - 1 {
            weights[d * k + i] = if qd > 0.0 { acc[d + 1] / qd } else { 0.0 };
        }
    }
}

/// One side of an LWR sum: samples 1, 2, … away from the nearest one
/// (value `p0`, first ratio `r0`, ratios growing by `q`), until ψ falls
/// below `floor`. Two independent product chains (odd and even samples,
/// `ψ_{j+2} = ψ_j r_j r_{j+1}`, `r_{j+2} r_{j+3} = r_j r_{j+1} q⁴`) so the
/// multiplications overlap.
#[inline]
fn walk<'a, const W: usize>(
    mut it: impl Iterator<Item = &'a [f64; W]>,
    p0: f64,
    r0: f64,
    q: f64,
    floor: f64,
    acc: &mut [f64; W],
) {
    let q2 = q * q;
    let q4 = q2 * q2;
    let (mut po, mut ro) = (p0 * r0, r0 * r0 * q * q2);
    let (mut pe, mut re) = (po * (r0 * q), ro * q2);
    let mut acc2 = [0.0; W];
    while let Some(r) = it.next() {
        if po < floor {
            break;
        }
        for t in 0..W {
            acc[t] += po * r[t];
        }
        let Some(r) = it.next() else { break };
        if pe < floor {
            break;
        }
        for t in 0..W {
            acc2[t] += pe * r[t];
        }
        po *= ro;
        ro *= q4;
        pe *= re;
        re *= q4;
    }
    for t in 0..W {
        acc[t] += acc2[t];
    }
}

/// [`lwr_sums`] for any row width `w`.
fn lwr_sums_dyn(
    rows: &[f64],
    w: usize,
    n: usize,
    k: usize,
    h: f64,
    lambda: f64,
    weights: &mut [f64],
) {
    let delta = 1.0 / (n as f64 - 1.0);
    let dc = 1.0 / (k as f64 - 1.0);
    let q = (-2.0 * h * delta * delta).exp();
    let floor = (-30.0f64).exp();
    let mut acc = vec![0.0; w];
    for i in 0..k {
        let c = i as f64 * dc;
        let j0 = ((c / delta).round() as usize).min(n - 1);
        let e = j0 as f64 * delta - c;
        let p0 = (-h * e * e).exp();
        let a0 = (-h * (2.0 * e * delta + delta * delta)).exp();
        for (v, r) in acc.iter_mut().zip(&rows[j0 * w..(j0 + 1) * w]) {
            *v = p0 * r;
        }
        let (mut p, mut a) = (p0, a0);
        for r in rows[(j0 + 1) * w..].chunks_exact(w) {
            p *= a;
            if p < floor {
                break;
            }
            a *= q;
            for (v, x) in acc.iter_mut().zip(r) {
                *v += p * x;
            }
        }
        let (mut p, mut b) = (p0, q / a0);
        for r in rows[..j0 * w].chunks_exact(w).rev() {
            p *= b;
            if p < floor {
                break;
            }
            b *= q;
            for (v, x) in acc.iter_mut().zip(r) {
                *v += p * x;
            }
        }
        let qd = acc[0] + lambda;
        for d in 0..w - 1 {
            weights[d * k + i] = if qd > 0.0 { acc[d + 1] / qd } else { 0.0 };
        }
    }
}

#[cfg(test)]
mod tests {
    use super::*;

    /// The recurrences of `lwr_time_gaussian` against the LWR sums written
    /// out over every sample with one `exp` each (fixed-width and any-width
    /// paths).
    #[test]
    fn lwr_matches_direct_sums() {
        for (dims, k, n, lambda) in [(1, 20, 500, 0.0), (3, 50, 1000, 1e-3), (8, 13, 301, 0.0)] {
            let values: Vec<f64> = (0..n * dims)
                .map(|q| {
                    let (j, d) = (q / dims, q % dims);
                    let p = j as f64 / (n - 1) as f64;
                    (d as f64 + 1.0) * (3.0 * p + d as f64).sin() + 0.2 * p * p
                })
                .collect();
            let p = DmpParams {
                basis: k,
                regularization: lambda,
                ..DmpParams::default()
            };
            let st = fit_discrete(&values, dims, 1.3, &p).unwrap();
            let Basis::TimeGaussian { h, .. } = st.basis else {
                unreachable!()
            };
            let (tau, alpha, beta) = (1.3, p.alpha, p.beta());
            let dt = tau / (n as f64 - 1.0);
            for d in 0..dims {
                let y = column(&values, dims, d);
                let yd = gradient2(&y, dt);
                let ydd = gradient2(&yd, dt);
                let g = y[n - 1];
                let ws = &st.weights[d * k..(d + 1) * k];
                let scale = ws.iter().fold(0.0f64, |m, w| m.max(w.abs()));
                for (i, w) in ws.iter().enumerate() {
                    let c = i as f64 / (k as f64 - 1.0);
                    let (mut num, mut den) = (0.0, 0.0);
                    for j in 0..n {
                        let s = j as f64 / (n as f64 - 1.0);
                        let x = (-p.alpha_x * s).exp();
                        let psi = (-h * (s - c) * (s - c)).exp();
                        let f = tau * tau * ydd[j] - alpha * (beta * (g - y[j]) - tau * yd[j]);
                        num += psi * x * f;
                        den += psi * x * x;
                    }
                    let want = num / (den + lambda);
                    assert!(
                        (w - want).abs() <= 1e-9 * scale,
                        "dims {dims} d {d} i {i}: {w} vs {want}"
                    );
                }
            }
        }
    }
}
