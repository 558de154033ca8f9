//! Fitting DMPs to a demonstration (off the control loop; may allocate).

use nalgebra::DMatrix;

use crate::basis::Basis;
use crate::discrete::DiscreteState;
use crate::rhythmic::{dot, GridKernel, RhythmicState};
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
    let mut g = vec![0.0; y.len()];
    gradient2_into(y, h, &mut g);
    g
}

/// [`gradient2`] into `g` (`g.len() == y.len() ≥ 3`).
fn gradient2_into(y: &[f64], h: f64, g: &mut [f64]) {
    let n = y.len();
    let c = 0.5 / h;
    for (gj, w) in g[1..n - 1].iter_mut().zip(y.windows(3)) {
        *gj = (w[2] - w[0]) * c;
    }
    g[0] = (-3.0 * y[0] + 4.0 * y[1] - y[2]) * c;
    g[n - 1] = (3.0 * y[n - 1] - 4.0 * y[n - 2] + y[n - 3]) * c;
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
    is_periodic_with(values, dims, tol_value, tol_slope, |d| {
        range_strided(values, dims, d)
    })
}

/// [`is_periodic`] with the ranges of the dimensions already known
/// (`ranges[d]`, as [`ranges`] gives them).
pub(crate) fn is_periodic_ranged(
    values: &[f64],
    dims: usize,
    tol_value: f64,
    tol_slope: f64,
    ranges: &[f64],
) -> bool {
    is_periodic_with(values, dims, tol_value, tol_slope, |d| ranges[d])
}

/// [`is_periodic`] with `range(d)` the range of dimension d.
#[inline]
fn is_periodic_with(
    values: &[f64],
    dims: usize,
    tol_value: f64,
    tol_slope: f64,
    range: impl Fn(usize) -> f64,
) -> bool {
    let n = values.len() / dims;
    if n < 4 {
        return false;
    }
    let h = 1.0 / (n as f64 - 1.0);
    (0..dims).all(|d| {
        // Column d read in place (no copy).
        let y = |j: usize| values[j * dims + d];
        let r = range(d);
        if r <= 0.0 {
            return false;
        }
        let s0 = (-3.0 * y(0) + 4.0 * y(1) - y(2)) / (2.0 * h);
        let s1 = (3.0 * y(n - 1) - 4.0 * y(n - 2) + y(n - 3)) / (2.0 * h);
        (y(n - 1) - y(0)).abs() <= tol_value * r && (s1 - s0).abs() <= tol_slope * r
    })
}

/// Per dimension `max − min` of a row-major `samples × dims` array, all
/// dimensions in one pass over the rows (exact: min and max do not round,
/// so the order does not matter; equal to [`range_strided`] per column,
/// NaN ignored as by `f64::min`/`max`).
pub(crate) fn ranges(values: &[f64], dims: usize) -> Vec<f64> {
    match dims {
        1 => ranges_fixed::<1, 4>(values),
        2 => ranges_fixed::<2, 8>(values),
        3 => ranges_fixed::<3, 12>(values),
        4 => ranges_fixed::<4, 16>(values),
        _ => (0..dims).map(|d| range_strided(values, dims, d)).collect(),
    }
}

/// [`ranges`] for `D` dimensions: the flat values in chunks of `L = 4 D`
/// (four rows), lane `l` holding dimension `l mod D`, so the min/max run
/// over whole vectors; then the remaining rows, then the lanes of each
/// dimension. `if v < lo { v } else { lo }` is one `minsd`/`minpd` and
/// ignores a NaN `v` (as `f64::min` does: the comparison is false).
fn ranges_fixed<const D: usize, const L: usize>(values: &[f64]) -> Vec<f64> {
    debug_assert_eq!(L, 4 * D);
    let (mut lo, mut hi) = ([f64::INFINITY; L], [f64::NEG_INFINITY; L]);
    let (chunks, rest) = values.as_chunks::<L>();
    for c in chunks {
        for l in 0..L {
            lo[l] = if c[l] < lo[l] { c[l] } else { lo[l] };
            hi[l] = if c[l] > hi[l] { c[l] } else { hi[l] };
        }
    }
    for (q, &v) in rest.iter().enumerate() {
        let l = q % D;
        lo[l] = if v < lo[l] { v } else { lo[l] };
        hi[l] = if v > hi[l] { v } else { hi[l] };
    }
    (0..D)
        .map(|d| {
            let (mut a, mut b) = (lo[d], hi[d]);
            for r in 1..4 {
                let (x, y) = (lo[r * D + d], hi[r * D + d]);
                a = if x < a { x } else { a };
                b = if y > b { y } else { b };
            }
            b - a
        })
        .collect()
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
    fit_discrete_at(values, dims, duration, p, None)
}

/// [`fit_discrete`] with the ranges of the dimensions already known
/// ([`ranges`]).
pub(crate) fn fit_discrete_ranged(
    values: &[f64],
    dims: usize,
    duration: f64,
    p: &DmpParams,
    ranges: &[f64],
) -> Result<DiscreteState, String> {
    fit_discrete_at(values, dims, duration, p, Some(ranges))
}

/// [`fit_discrete`] with the ranges of the dimensions, if known.
fn fit_discrete_at(
    values: &[f64],
    dims: usize,
    duration: f64,
    p: &DmpParams,
    ranges: Option<&[f64]>,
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
    let weights = if !mp {
        let Basis::TimeGaussian { h: width, .. } = basis else {
            return Err("the taskframe discrete fit needs a time_gaussian basis".into());
        };
        for d in 0..dims {
            let (y0, g) = (values[d], values[(n - 1) * dims + d]);
            start[d] = y0;
            goal[d] = g;
            let off = g - y0;
            let r = match ranges {
                Some(r) => r[d],
                None => range_strided(values, dims, d),
            };
            // Degenerate goal offset (Ijspeert 2013 §3.1.3): below 1e-3 of
            // the range the (g − y0) scaling is switched off for this
            // dimension.
            demo_offset[d] = if scaling == Scaling::GoalOffset && off.abs() > 1e-3 * r {
                off
            } else {
                0.0
            };
        }
        let mut weights = vec![0.0; dims * k];
        let lwr = Lwr {
            tau,
            alpha,
            beta,
            alpha_x,
            h: width,
            lambda: p.regularization,
        };
        match dims {
            1 => lwr.fixed::<1, 2>(values, k, &goal, &mut weights),
            2 => lwr.fixed::<2, 3>(values, k, &goal, &mut weights),
            3 => lwr.fixed::<3, 4>(values, k, &goal, &mut weights),
            4 => lwr.fixed::<4, 5>(values, k, &goal, &mut weights),
            6 => lwr.fixed::<6, 7>(values, k, &goal, &mut weights),
            _ => {
                let rows = lwr_rows(values, dims, tau, alpha, beta, alpha_x, &goal);
                lwr_sums_any(&rows, dims + 1, n, k, width, p.regularization, &mut weights);
            }
        }
        weights
    } else {
        mp_weights(
            values,
            dims,
            tau,
            h,
            alpha,
            beta,
            &basis,
            p,
            &mut start,
            &mut goal,
            &mut demo_offset,
        )?
    };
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

/// The movement_primitives convention's weights (ridge regression of the
/// forcing targets on the normalised, phase-weighted basis), with the
/// start, goal and goal offset per dimension.
#[allow(clippy::too_many_arguments)]
fn mp_weights(
    values: &[f64],
    dims: usize,
    tau: f64,
    h: f64,
    alpha: f64,
    beta: f64,
    basis: &Basis,
    p: &DmpParams,
    start: &mut [f64],
    goal: &mut [f64],
    demo_offset: &mut [f64],
) -> Result<Vec<f64>, String> {
    let n = values.len() / dims;
    let k = p.basis;
    let alpha_x = ALPHA_X_MP;
    let scaling = Scaling::None;
    // movement_primitives: targets, samples × dims.
    let mut f = vec![0.0; n * dims];
    for d in 0..dims {
        let y = column(values, dims, d);
        let mut yd = gradient1(&y, h);
        yd[n - 1] = 0.0;
        let mut ydd = gradient1(&yd, h);
        ydd[n - 1] = 0.0;
        let g = y[n - 1];
        start[d] = y[0];
        goal[d] = g;
        let off = g - y[0];
        demo_offset[d] = if scaling == Scaling::GoalOffset && off.abs() > 1e-3 * range(&y) {
            off
        } else {
            0.0
        };
        for j in 0..n {
            f[j * dims + d] = tau * tau * ydd[j] - alpha * (beta * (g - y[j]) - tau * yd[j]);
        }
    }
    let mut win = basis.window();
    let mut weights = vec![0.0; dims * k];
    {
        let mut x_mat = DMatrix::<f64>::zeros(k, n);
        for j in 0..n {
            let s = j as f64 / (n as f64 - 1.0);
            let x = (-alpha_x * s).exp();
            basis.eval(x, &mut win);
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
    }
    Ok(weights)
}

/// The rhythmic forcing target of a one-period demonstration (see
/// [`fit_rhythmic`]) with the anchor, amplitude and start per dimension.
pub(crate) struct RhythmicTarget {
    /// `f_t` on the `n` samples, column-major (`D` runs of `n`).
    pub(crate) f: Vec<f64>,
    pub(crate) anchor: Vec<f64>,
    pub(crate) amplitude: Vec<f64>,
    pub(crate) start: Vec<f64>,
}

/// Drift removal, anchor and `f_t = τ² ÿ − α (β (g − y) − τ ẏ)` by periodic
/// central differences (see [`fit_rhythmic`]). With `τ = T/(2π)` and the
/// sample step `T/n` the period cancels: `f_t` depends on the samples only.
pub(crate) fn rhythmic_target(values: &[f64], dims: usize, p: &DmpParams) -> RhythmicTarget {
    let n = values.len() / dims - 1;
    let (alpha, beta) = (p.alpha, p.beta());
    let mut anchor = vec![0.0; dims];
    let mut amplitude = vec![0.0; dims];
    let mut start = vec![0.0; dims];
    let mut f = vec![0.0; n * dims];
    // y with its periodic neighbours: yp[j + 1] = y_j, yp[0] = y_{n−1},
    // yp[n + 1] = y_0.
    let mut yp = vec![0.0; n + 2];
    // τ²/h² = (n/2π)² and α τ/(2h) = α n/(4π): independent of the period
    // (no overflow for extreme periods).
    let nf = n as f64;
    let (c2, c1, c0) = (
        (nf / std::f64::consts::TAU).powi(2),
        alpha * nf / (2.0 * std::f64::consts::TAU),
        alpha * beta,
    );
    for d in 0..dims {
        let drift_step = (values[n * dims + d] - values[d]) / n as f64;
        let mut ramp = 0.0;
        for (o, row) in yp[1..=n].iter_mut().zip(values.chunks_exact(dims)) {
            *o = row[d] - ramp;
            ramp += drift_step;
        }
        let (sum, lo, hi) = sum_min_max(&yp[1..=n]);
        yp[0] = yp[n];
        yp[n + 1] = yp[1];
        let g = sum / n as f64;
        anchor[d] = g;
        amplitude[d] = 0.5 * (hi - lo);
        start[d] = yp[1];
        // f = τ² ÿ − α (β (g − y) − τ ẏ), central differences.
        for (o, w) in f[d * n..(d + 1) * n].iter_mut().zip(yp.windows(3)) {
            let (a, y, b) = (w[0], w[1], w[2]);
            *o = c2 * (b - 2.0 * y + a) + c1 * (b - a) + c0 * (y - g);
        }
    }
    RhythmicTarget {
        f,
        anchor,
        amplitude,
        start,
    }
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
///
/// **Choice (speed):** the least squares runs on the grid of
/// `n_g = K·⌈n/K⌉` phases `2π j/n_g` (the target resampled there by
/// periodic 4-point cubic Lagrange interpolation when `n_g ≠ n`; sums scaled
/// by `n/n_g`). There the normalised features are shifts of one kernel
/// (`GridKernel`), so `X Xᵀ` is circulant (one row of `K` correlations) and
/// `X F` is `K` dot products: about 150 `exp` instead of one per sample
/// and active basis function (≈ 14 000 for n = 1000, K = 50), and no
/// `O(n · window²)` Gram accumulation. On the sample grid itself the two
/// are the same problem (equal to 1e-14); the resampling changes the
/// fitted forcing by 1e-8 of its range at n = 999, K = 50, and up to 2e-5
/// on coarse grids (tested against the direct sample-grid fit).
pub fn fit_rhythmic(
    values: &[f64],
    dims: usize,
    period: f64,
    p: &DmpParams,
) -> Result<RhythmicState, String> {
    let n = values.len() / dims - 1;
    let k = p.basis;
    let (alpha, beta) = (p.alpha, p.beta());
    let basis = Basis::von_mises(k, p.overlap);
    let RhythmicTarget {
        f,
        anchor,
        amplitude,
        start,
    } = rhythmic_target(values, dims, p);
    let weights = if !n.is_multiple_of(k) && n < 2 * k {
        // Fewer than two samples per basis function: resampling onto the
        // grid would be coarse; the direct least squares is cheap here.
        weights_direct(&f, n, dims, &basis, p.regularization)?
    } else {
        weights_on_grid(&f, n, dims, &basis, p.regularization)
    };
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

/// Joint ridge least squares on the normalised features (see
/// [`fit_rhythmic`]) on the grid of `n_g = K m` phases, `m = ⌈n/K⌉`, where
/// the features are shifts of one kernel ([`GridKernel`]): `X Xᵀ` is
/// circulant and `X F` a correlation. `f` is `D` runs of `n`; the weights
/// are `D` runs of `K`.
fn weights_on_grid(f: &[f64], n: usize, dims: usize, basis: &Basis, lambda: f64) -> Vec<f64> {
    let k = basis.count();
    let m = n.div_ceil(k);
    let &Basis::VonMises { h: conc, .. } = basis else {
        unreachable!("von_mises basis")
    };
    let kern = GridKernel::new(conc, k, m);
    let (ng, l) = (kern.n, kern.len());
    // Sums over n_g grid phases scaled to n samples, so that λ keeps its
    // weight relative to the data.
    let scale = n as f64 / ng as f64;
    let c: Vec<f64> = kern.gram_row().iter().map(|v| v * scale).collect();
    // X F per dimension, `D` runs of `K`.
    let mut b = vec![0.0; dims * k];
    // The target on the grid (periodic 4-point cubic Lagrange when n_g ≠ n),
    // periodically padded: fp[t] = f at grid index (t − lo) mod n_g.
    let mut fc = vec![0.0; n + 3];
    let mut fp = vec![0.0; ng + l];
    let lo = kern.lo;
    // Resampling nodes and weights (shared by the dimensions).
    let nodes: Vec<(usize, [f64; 4])> = if ng == n {
        Vec::new()
    } else {
        // Grid point j sits at sample u = j n/n_g = i + t; i and the
        // numerator of t = (j n mod n_g)/n_g stepped without division.
        let mut out = Vec::with_capacity(ng);
        let (mut i, mut num) = (0usize, 0usize);
        let inv = 1.0 / ng as f64;
        for _ in 0..ng {
            out.push((i, lagrange4(num as f64 * inv)));
            num += n;
            while num >= ng {
                num -= ng;
                i += 1;
            }
        }
        out
    };
    for d in 0..dims {
        let fd = &f[d * n..(d + 1) * n];
        // The grid values go to fp[lo..lo + n_g] (grid index j at lo + j).
        let main = &mut fp[lo..lo + ng];
        if ng == n {
            main.copy_from_slice(fd);
        } else {
            // fc[o] = f at sample (o − 1) mod n, o = 0..n+3.
            fc[1..=n].copy_from_slice(fd);
            fc[0] = fd[n - 1];
            fc[n + 1] = fd[0];
            fc[n + 2] = fd[1 % n];
            for (v, (i, w)) in main.iter_mut().zip(&nodes) {
                let c = &fc[*i..*i + 4];
                *v = w[0] * c[0] + w[1] * c[1] + w[2] * c[2] + w[3] * c[3];
            }
        }
        // Periodic padding: fp[t] = grid value (t − lo) mod n_g.
        let (head, rest) = fp.split_at_mut(lo);
        head.copy_from_slice(&rest[ng - lo..ng]);
        let tail_len = l - lo;
        let (body, tail) = rest.split_at_mut(ng);
        for (t, s) in tail[..tail_len].iter_mut().zip(body.iter().cycle()) {
            *t = *s;
        }
        // (X F)_i = Σ_j g(j − i m) f_j = Σ_t g[t] fp[i m + t].
        for i in 0..k {
            b[d * k + i] = scale * dot(&kern.g, &fp[i * m..i * m + l]);
        }
    }
    solve_circulant(&c, &b, lambda)
}

/// Joint ridge least squares on the sample grid written out directly: one
/// basis evaluation per sample, dense `X` (`K × n`), `(X Xᵀ + λ I)⁻¹ X F`
/// by Cholesky (pseudo-inverse if singular). `f` is `D` runs of `n`; the
/// weights are `D` runs of `K`. Used where the grid fit's resampling would
/// be coarse (n < 2K, n not a multiple of K), and as the grid fit's
/// reference in the tests.
pub(crate) fn weights_direct(
    f: &[f64],
    n: usize,
    dims: usize,
    basis: &Basis,
    lambda: f64,
) -> Result<Vec<f64>, String> {
    let k = basis.count();
    let mut win = basis.window();
    let mut x = DMatrix::<f64>::zeros(k, n);
    for j in 0..n {
        basis.eval(std::f64::consts::TAU * j as f64 / n as f64, &mut win);
        let inv = win.inv_sum();
        for (i, v) in win.active() {
            x[(i, j)] = v * inv;
        }
    }
    let fm = DMatrix::from_column_slice(n, dims, f);
    let w = solve_spd(&x * x.transpose(), &x * fm, lambda)?;
    let mut out = vec![0.0; dims * k];
    for d in 0..dims {
        for i in 0..k {
            out[d * k + i] = w[(i, d)];
        }
    }
    Ok(out)
}

/// Solves `(C + λ I) W = B` for the symmetric circulant `C` of first row
/// `c` (`C_il = c[(l − i) mod K]`) and `B` given as `D` runs of `K`, by its
/// eigen-decomposition: `C = F⁻¹ diag(μ) F` with the real eigenvalues
/// `μ_q = Σ_p c_p cos(2π p q/K)`, so `(C + λ I)⁻¹` is the circulant of first
/// row `r_p = (1/K) Σ_q cos(2π p q/K)/(μ_q + λ)`. Eigenvalues with
/// `μ_q + λ ≤ 1e-15 max` are dropped, as `numpy.linalg.pinv` would
/// (Gray 2006, "Toeplitz and circulant matrices: a review", §3.1).
/// `O(K² D)` instead of a Cholesky factorisation.
pub(crate) fn solve_circulant(c: &[f64], b: &[f64], lambda: f64) -> Vec<f64> {
    let k = c.len();
    let dims = b.len() / k;
    let cs: Vec<f64> = (0..k)
        .map(|p| (std::f64::consts::TAU * p as f64 / k as f64).cos())
        .collect();
    // Σ_p x_p cos(2π p q/K) for every q: through the K × K cosine matrix
    // (vectorised dot products) up to K = 1024 (8 MB), else with the index
    // p q mod K stepped (O(K) memory).
    let dense = k <= 1024;
    let mut cm = vec![0.0; if dense { k * k } else { 0 }];
    for (q, row) in cm.chunks_exact_mut(k).enumerate() {
        let mut idx = 0;
        for v in row.iter_mut() {
            *v = cs[idx];
            idx += q;
            if idx >= k {
                idx -= k;
            }
        }
    }
    let cosine_sums = |x: &[f64]| -> Vec<f64> {
        if dense {
            return cm.chunks_exact(k).map(|row| dot(row, x)).collect();
        }
        (0..k)
            .map(|q| {
                let (mut s, mut idx) = (0.0, 0);
                for v in x {
                    s += v * cs[idx];
                    idx += q;
                    if idx >= k {
                        idx -= k;
                    }
                }
                s
            })
            .collect()
    };
    let mu: Vec<f64> = cosine_sums(c).iter().map(|v| v + lambda).collect();
    let top = mu.iter().fold(0.0f64, |a, v| a.max(v.abs()));
    let inv: Vec<f64> = mu
        .iter()
        .map(|&v| {
            if v > 1e-15 * top {
                1.0 / (v * k as f64)
            } else {
                0.0
            }
        })
        .collect();
    let r = cosine_sums(&inv);
    let mut w = vec![0.0; dims * k];
    for d in 0..dims {
        let bd = &b[d * k..(d + 1) * k];
        for (i, wi) in w[d * k..(d + 1) * k].iter_mut().enumerate() {
            // Σ_l r[(l − i) mod K] b_l.
            let (head, tail) = r.split_at(k - i);
            *wi = dot(tail, &bd[..i]) + dot(head, &bd[i..]);
        }
    }
    w
}

/// `(Σ y, min y, max y)` in four interleaved lanes (independent chains).
fn sum_min_max(y: &[f64]) -> (f64, f64, f64) {
    let (mut s, mut lo, mut hi) = ([0.0; 4], [f64::INFINITY; 4], [f64::NEG_INFINITY; 4]);
    let chunks = y.chunks_exact(4);
    let rest = chunks.remainder();
    for c in chunks {
        for i in 0..4 {
            s[i] += c[i];
            lo[i] = if c[i] < lo[i] { c[i] } else { lo[i] };
            hi[i] = if c[i] > hi[i] { c[i] } else { hi[i] };
        }
    }
    for &v in rest {
        s[0] += v;
        lo[0] = if v < lo[0] { v } else { lo[0] };
        hi[0] = if v > hi[0] { v } else { hi[0] };
    }
    (
        (s[0] + s[1]) + (s[2] + s[3]),
        lo[0].min(lo[1]).min(lo[2].min(lo[3])),
        hi[0].max(hi[1]).max(hi[2].max(hi[3])),
    )
}

/// Weights of periodic 4-point cubic Lagrange interpolation at fraction
/// `t ∈ [0, 1)` between the 2nd and 3rd of four equally spaced nodes.
pub(crate) fn lagrange4(t: f64) -> [f64; 4] {
    const SIXTH: f64 = 1.0 / 6.0;
    let (a, b, c, d) = (t + 1.0, t, t - 1.0, t - 2.0);
    [
        -b * c * d * SIXTH,
        0.5 * a * c * d,
        -0.5 * a * b * d,
        a * b * c * SIXTH,
    ]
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

/// `max − min` of column `d` of a row-major `samples × dims` array.
fn range_strided(values: &[f64], dims: usize, d: usize) -> f64 {
    let (lo, hi) = min_max_strided(values, dims, d);
    hi - lo
}

/// `(min, max)` of column `d` of a row-major `samples × dims` array, in
/// four interleaved lanes (independent chains; exact, as any order).
fn min_max_strided(values: &[f64], dims: usize, d: usize) -> (f64, f64) {
    let (mut lo, mut hi) = ([f64::INFINITY; 4], [f64::NEG_INFINITY; 4]);
    let chunks = values.chunks_exact(4 * dims);
    let rest = chunks.remainder();
    for c in chunks {
        for q in 0..4 {
            let v = c[q * dims + d];
            lo[q] = lo[q].min(v);
            hi[q] = hi[q].max(v);
        }
    }
    for v in rest.iter().skip(d).step_by(dims) {
        lo[0] = lo[0].min(*v);
        hi[0] = hi[0].max(*v);
    }
    (
        lo[0].min(lo[1]).min(lo[2].min(lo[3])),
        hi[0].max(hi[1]).max(hi[2].max(hi[3])),
    )
}

/// The LWR rows `[x_j², x_j f_j0, …, x_j f_j(D−1)]` of a taskframe discrete
/// fit (see [`fit_discrete`]), straight from the row-major samples:
/// `ẏ` by [`gradient2`] of each column, `ÿ` by [`gradient2`] of `ẏ`,
/// `f = τ² ÿ − α (β (g − y) − τ ẏ)`, `x_j` by the exact ratio
/// `exp(−α_x δ)`, `δ = 1/(n−1)` — the same operations as column by column,
/// in one pass over the samples for the derivative and one for the rows.
fn lwr_rows(
    values: &[f64],
    dims: usize,
    tau: f64,
    alpha: f64,
    beta: f64,
    alpha_x: f64,
    goal: &[f64],
) -> Vec<f64> {
    let n = values.len() / dims;
    let c = 0.5 / (tau / (n as f64 - 1.0));
    // ẏ, samples × dims (gradient2's formulas), collected in order (first
    // row, inner rows, last row: no zero-filled buffer written twice).
    let y = |j: usize, d: usize| values[j * dims + d];
    let yd: Vec<f64> = (0..dims)
        .map(|d| (-3.0 * y(0, d) + 4.0 * y(1, d) - y(2, d)) * c)
        .chain(
            values[..(n - 2) * dims]
                .iter()
                .zip(&values[2 * dims..])
                .map(|(a, b)| (b - a) * c),
        )
        .chain((0..dims).map(|d| (3.0 * y(n - 1, d) - 4.0 * y(n - 2, d) + y(n - 3, d)) * c))
        .collect();
    debug_assert_eq!(yd.len(), n * dims);
    let w = dims + 1;
    let step = (-alpha_x * (1.0 / (n as f64 - 1.0))).exp();
    let mut rows = vec![0.0; n * w];
    let ydv = |j: usize| &yd[j * dims..(j + 1) * dims];
    // Row j from ÿ_j (per dimension) and x_j.
    let fill = |row: &mut [f64], j: usize, x: f64, ydd: &mut dyn Iterator<Item = f64>| {
        row[0] = x * x;
        let yv = &values[j * dims..(j + 1) * dims];
        let cols = row[1..].iter_mut().zip(yv.iter().zip(ydv(j)).zip(goal));
        for ((r, ((yj, ydj), g)), ydd) in cols.zip(ydd) {
            let f = tau * tau * ydd - alpha * (beta * (g - yj) - tau * ydj);
            *r = x * f;
        }
    };
    let mut x = 1.0;
    let (first, rest) = rows.split_at_mut(w);
    let (inner, last) = rest.split_at_mut((n - 2) * w);
    let v = |j: usize, d: usize| yd[j * dims + d];
    fill(
        first,
        0,
        x,
        &mut (0..dims).map(|d| (-3.0 * v(0, d) + 4.0 * v(1, d) - v(2, d)) * c),
    );
    x *= step;
    for (j, row) in (1..n - 1).zip(inner.chunks_exact_mut(w)) {
        row[0] = x * x;
        let yv = &values[j * dims..(j + 1) * dims];
        let (prev, next) = (ydv(j - 1), ydv(j + 1));
        let cols = row[1..].iter_mut().zip(yv.iter().zip(ydv(j)).zip(goal));
        for ((r, ((yj, ydj), g)), (a, b)) in cols.zip(prev.iter().zip(next)) {
            let ydd = (b - a) * c;
            let f = tau * tau * ydd - alpha * (beta * (g - yj) - tau * ydj);
            *r = x * f;
        }
        x *= step;
    }
    fill(
        last,
        n - 1,
        x,
        &mut (0..dims).map(|d| (3.0 * v(n - 1, d) - 4.0 * v(n - 2, d) + v(n - 3, d)) * c),
    );
    rows
}

/// The constants of a taskframe LWR fit ([`lwr_rows`], [`lwr_sums_any`]).
struct Lwr {
    tau: f64,
    alpha: f64,
    beta: f64,
    alpha_x: f64,
    /// Basis width h.
    h: f64,
    /// Regularisation λ.
    lambda: f64,
}

/// One LWR row `[x_j², x_j f_j0, …]` of `W = D + 1` values, 16-byte
/// aligned (the sums' vector loads of a row are aligned).
#[derive(Debug, Clone, Copy)]
#[repr(C, align(16))]
struct Row<const W: usize>([f64; W]);

impl Lwr {
    /// [`lwr_rows`] and [`lwr_sums_any`] for `D` dimensions (`W = D + 1`):
    /// the samples read as rows of `D` values, `ẏ` and the LWR rows
    /// collected row by row (no zero-filled buffers), then the sums. The
    /// same operations in the same order as the any-width path, so the
    /// same weights.
    fn fixed<const D: usize, const W: usize>(
        &self,
        values: &[f64],
        k: usize,
        goal: &[f64],
        weights: &mut [f64],
    ) {
        debug_assert_eq!(D + 1, W);
        let rows = self.rows::<D, W>(values, goal);
        lwr_sums::<W>(&rows, rows.len(), k, self.h, self.lambda, weights);
    }

    /// The rows of [`lwr_rows`] for `D` dimensions.
    fn rows<const D: usize, const W: usize>(&self, values: &[f64], goal: &[f64]) -> Vec<Row<W>> {
        let (tau, alpha, beta) = (self.tau, self.alpha, self.beta);
        let y = values.as_chunks::<D>().0;
        let n = y.len();
        let c = 0.5 / (tau / (n as f64 - 1.0));
        let mut g = [0.0; D];
        g.copy_from_slice(&goal[..D]);
        // ẏ (gradient2's formulas): first row, inner rows, last row.
        // Plain loops with `push` (the constants stay in registers).
        let mut yd: Vec<[f64; D]> = Vec::with_capacity(n);
        yd.push(std::array::from_fn(|d| {
            (-3.0 * y[0][d] + 4.0 * y[1][d] - y[2][d]) * c
        }));
        yd.extend(
            y.iter()
                .zip(&y[2..])
                .map(move |(a, b)| std::array::from_fn(|d| (b[d] - a[d]) * c)),
        );
        yd.push(std::array::from_fn(|d| {
            (3.0 * y[n - 1][d] - 4.0 * y[n - 2][d] + y[n - 3][d]) * c
        }));
        let step = (-self.alpha_x * (1.0 / (n as f64 - 1.0))).exp();
        // Row j from x_j, y_j, ẏ_j and ÿ_j.
        let row = move |x: f64, yj: &[f64; D], ydj: &[f64; D], ydd: [f64; D]| {
            let mut r = [0.0; W];
            r[0] = x * x;
            for d in 0..D {
                let f = tau * tau * ydd[d] - alpha * (beta * (g[d] - yj[d]) - tau * ydj[d]);
                r[d + 1] = x * f;
            }
            Row(r)
        };
        let mut rows = Vec::with_capacity(n);
        let mut x = 1.0;
        rows.push(row(
            x,
            &y[0],
            &yd[0],
            std::array::from_fn(|d| (-3.0 * yd[0][d] + 4.0 * yd[1][d] - yd[2][d]) * c),
        ));
        x *= step;
        let inner = y[1..n - 1]
            .iter()
            .zip(yd.iter().zip(&yd[1..]).zip(&yd[2..]));
        rows.extend(inner.map(move |(yj, ((a, ydj), b))| {
            let r = row(x, yj, ydj, std::array::from_fn(|d| (b[d] - a[d]) * c));
            x *= step;
            r
        }));
        // x of the last row: the same products as in the loop.
        for _ in 1..n - 1 {
            x *= step;
        }
        rows.push(row(
            x,
            &y[n - 1],
            &yd[n - 1],
            std::array::from_fn(|d| (3.0 * yd[n - 1][d] - 4.0 * yd[n - 2][d] + yd[n - 3][d]) * c),
        ));
        rows
    }
}

/// LWR (Ijspeert 2013 eq. 2.14) for equal-width Gaussians in phase time on
/// uniformly spaced samples `s_j = j/(n−1)` from the rows of [`lwr_rows`]
/// (width `w = D + 1`): per basis function `i`,
/// `w_i = Σ_j ψ_i(s_j) x_j f_j / (Σ_j ψ_i(s_j) x_j² + λ)`, the sums running
/// outwards from the sample nearest `c_i` with the product recurrence
/// `ψ(s ± δ) = ψ(s) a_±`, `a_± ← a_± exp(−2hδ²)` until `ψ < exp(−30)`.
fn lwr_sums_any(
    rows: &[f64],
    w: usize,
    n: usize,
    k: usize,
    h: f64,
    lambda: f64,
    weights: &mut [f64],
) {
    // The fixed widths (D = 1 … 4, 6) take `Lwr::fixed`.
    lwr_sums_dyn(rows, w, n, k, h, lambda, weights)
}

/// The sums of [`lwr_sums_any`] for rows of `W = D + 1` values.
fn lwr_sums<const W: usize>(
    rows: &[Row<W>],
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
    let row = |j: usize| -> &[f64; W] { &rows[j].0 };
    let views = |a: usize, b: usize| rows[a..b].iter().map(|r| &r.0);
    for i in 0..k {
        let c = i as f64 * dc;
        let j0 = ((c / delta).round() as usize).min(n - 1);
        let e = j0 as f64 * delta - c;
        let p0 = (-h * e * e).exp();
        let a0 = (-h * (2.0 * e * delta + delta * delta)).exp();
        let mut acc = [0.0; W];
        for (v, r) in acc.iter_mut().zip(row(j0)) {
            *v = p0 * r;
        }
        walk(views(j0 + 1, n), p0, a0, q, floor, &mut acc);
        walk(views(0, j0).rev(), p0, q / a0, q, floor, &mut acc);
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

    /// The grid fit equals the direct least squares when the sample count
    /// is a multiple of K (the same problem); when the target is resampled
    /// the forcing differs by 1e-8 of its range at n = 999, K = 50 and
    /// 2e-5 on coarse grids (n = 137 with a 9th harmonic; measured).
    #[test]
    fn rhythmic_grid_fit_matches_direct_least_squares() {
        // (n, K, overlap, λ, tolerance relative to the forcing's range):
        // 1e-9 where n is a multiple of K, else the resampling's error.
        for (n, k, ov, lambda, tol) in [
            (1000, 50, 0.5, 1e-10, 1e-9),
            (999, 50, 0.5, 1e-10, 5e-8),
            (100, 50, 0.5, 1e-8, 1e-9),
            (137, 20, 0.7, 1e-8, 5e-5),
            (240, 8, 0.5, 0.0, 1e-9),
            (64, 3, 0.3, 0.0, 2e-5),
        ] {
            let dims = 2;
            let mut v = Vec::with_capacity((n + 1) * dims);
            for j in 0..=n {
                let p = std::f64::consts::TAU * j as f64 / n as f64;
                v.push(0.4 + 0.1 * p.cos() + 0.015 * (2.0 * p + 0.3).cos());
                v.push(-0.2 + 0.05 * p.sin() + 0.01 * (3.0 * p).sin().powi(3));
            }
            let p = DmpParams {
                basis: k,
                overlap: ov,
                regularization: lambda,
                ..DmpParams::default()
            };
            let st = fit_rhythmic(&v, dims, 1.3, &p).unwrap();
            let target = rhythmic_target(&v, dims, &p).f;
            let want = weights_direct(&target, n, dims, &Basis::von_mises(k, ov), lambda).unwrap();
            let basis = Basis::von_mises(k, ov);
            let mut win = basis.window();
            let target = rhythmic_target(&v, dims, &p).f;
            for d in 0..dims {
                let col = &target[d * n..(d + 1) * n];
                let range = col.iter().cloned().fold(f64::MIN, f64::max)
                    - col.iter().cloned().fold(f64::MAX, f64::min);
                let (ws, wd) = (&st.weights[d * k..(d + 1) * k], &want[d * k..(d + 1) * k]);
                let mut worst: f64 = 0.0;
                for j in 0..4 * n {
                    basis.eval(std::f64::consts::TAU * j as f64 / (4 * n) as f64, &mut win);
                    worst = worst.max((win.normalised(ws) - win.normalised(wd)).abs());
                }
                assert!(
                    worst < tol * range,
                    "n {n} K {k} dim {d}: forcing differs by {worst:e} of range {range:e}"
                );
            }
        }
    }

    /// Coarse demonstrations (fewer than two samples per basis function,
    /// n not a multiple of K) take the direct sample-grid least squares,
    /// which passes through the samples; the resampled grid fit was off by
    /// up to 4.5e-3 of the range here (and 8e-2 for n = 3, K = 2).
    #[test]
    fn rhythmic_fit_with_fewer_samples_than_basis_functions() {
        // (n, K, tolerance relative to the target's range): through the
        // samples when K ≥ n (measured ≤ 2e-8); with K = 2 for 3 samples the
        // least-squares residual itself (measured 3.7e-2).
        for (n, k, tol) in [
            (3usize, 50, 1e-6),
            (7, 50, 1e-6),
            (20, 50, 1e-6),
            (11, 10, 1e-6),
            (3, 2, 5e-2),
        ] {
            let v: Vec<f64> = (0..=n)
                .map(|j| (std::f64::consts::TAU * j as f64 / n as f64).cos())
                .collect();
            let p = DmpParams {
                regularization: 1e-8,
                basis: k,
                ..DmpParams::default()
            };
            let st = fit_rhythmic(&v, 1, 1.0, &p).unwrap();
            assert!(st.weights.iter().all(|w| w.is_finite()), "n {n}");
            // The fitted forcing reproduces the target at the samples.
            let target = rhythmic_target(&v, 1, &p).f;
            let basis = Basis::von_mises(p.basis, p.overlap);
            let mut win = basis.window();
            let range = target.iter().cloned().fold(f64::MIN, f64::max)
                - target.iter().cloned().fold(f64::MAX, f64::min);
            for (j, want) in target.iter().enumerate() {
                basis.eval(std::f64::consts::TAU * j as f64 / n as f64, &mut win);
                let got = win.normalised(&st.weights);
                assert!(
                    (got - want).abs() < tol * range,
                    "n {n} K {k} sample {j}: {got} vs {want}"
                );
            }
        }
    }

    /// The recurrences of `lwr_sums_any` against the LWR sums written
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

    /// The fixed-width LWR rows (`Lwr::rows`, D = 1 … 4, 6) equal the
    /// any-width rows of `lwr_rows` bit for bit (odd and even sample
    /// counts), so the fixed-width fit gives the weights of the any-width
    /// rows summed by `lwr_sums`.
    #[test]
    fn fixed_rows_equal_lwr_rows() {
        fn check<const D: usize, const W: usize>(n: usize) {
            let values: Vec<f64> = (0..n * D)
                .map(|q| {
                    let (j, d) = (q / D, q % D);
                    let p = j as f64 / (n - 1) as f64;
                    (0.3 + d as f64) * (2.5 * p + d as f64).sin() + 0.1 * p * p * p
                })
                .collect();
            let goal: Vec<f64> = (0..D).map(|d| values[(n - 1) * D + d]).collect();
            let lwr = Lwr {
                tau: 1.7,
                alpha: 25.0,
                beta: 6.25,
                alpha_x: 4.6,
                h: 1664.0,
                lambda: 0.0,
            };
            let fixed = lwr.rows::<D, W>(&values, &goal);
            let flat = lwr_rows(&values, D, 1.7, 25.0, 6.25, 4.6, &goal);
            assert_eq!(fixed.len() * W, flat.len(), "D {D} n {n}");
            for (j, (a, b)) in fixed.iter().zip(flat.chunks_exact(W)).enumerate() {
                let bits = |v: &[f64]| v.iter().map(|x| x.to_bits()).collect::<Vec<_>>();
                assert_eq!(bits(&a.0), bits(b), "D {D} n {n} row {j}");
            }
            let (k, mut w1, mut w2) = (20, vec![0.0; D * 20], vec![0.0; D * 20]);
            lwr.fixed::<D, W>(&values, k, &goal, &mut w1);
            let rows: Vec<Row<W>> = flat
                .chunks_exact(W)
                .map(|r| Row(r.try_into().unwrap()))
                .collect();
            lwr_sums::<W>(&rows, n, k, 1664.0, 0.0, &mut w2);
            assert_eq!(w1, w2, "D {D} n {n}");
            assert!(w1.iter().any(|w| *w != 0.0));
        }
        for n in [4, 5, 101, 1000] {
            check::<1, 2>(n);
            check::<2, 3>(n);
            check::<3, 4>(n);
            check::<4, 5>(n);
            check::<6, 7>(n);
        }
    }

    /// The one-pass ranges equal the per-column ranges (NaN ignored by both,
    /// an odd and an even number of rows), and a fit given them equals the
    /// fit that computes them.
    #[test]
    fn ranges_equal_the_columns() {
        for dims in 1..=6 {
            for n in [4, 5, 64, 999] {
                let mut values: Vec<f64> = (0..n * dims)
                    .map(|q| ((q * 7919) % 1013) as f64 * 0.01 - 3.0 * (q % dims) as f64)
                    .collect();
                values[dims * (n / 2)] = f64::NAN;
                let got = ranges(&values, dims);
                let want: Vec<f64> = (0..dims).map(|d| range_strided(&values, dims, d)).collect();
                assert_eq!(got, want, "D {dims} n {n}");
                let by_column: Vec<f64> = (0..dims)
                    .map(|d| {
                        range(
                            &column(&values, dims, d)
                                .into_iter()
                                .filter(|v| !v.is_nan())
                                .collect::<Vec<_>>(),
                        )
                    })
                    .collect();
                assert_eq!(got, by_column, "D {dims} n {n}");
            }
            let n = 400;
            let values: Vec<f64> = (0..n * dims)
                .map(|q| ((q / dims) as f64 / n as f64).powi(2) * (1.0 + (q % dims) as f64))
                .collect();
            let p = DmpParams::default();
            let a = fit_discrete(&values, dims, 1.0, &p).unwrap();
            let b = fit_discrete_ranged(&values, dims, 1.0, &p, &ranges(&values, dims)).unwrap();
            assert_eq!(a, b, "D {dims}");
        }
    }
}
