//! One RK4 step of the transformation system as an affine map.
//!
//! Both DMP kinds integrate `ÿ = −A y − B ẏ + u(t)` per dimension, with
//! `A = α β/τ²`, `B = α/τ`, and the input `u = (α β g + σ f)/τ²` known at
//! the step's start, midpoint and end (`u₀`, `u_m`, `u₁`). The classical
//! RK4 step (Runge–Kutta, 4 stages) is linear in `(y, ẏ, u₀, u_m, u₁)`, so
//! its 2 × 5 coefficient matrix is computed once per `(dt, A, B)` by
//! applying the RK4 formulas to unit vectors; a step is then 10
//! multiply-adds instead of four dependent stage evaluations. The result
//! is the RK4 step up to floating-point rounding.

/// Cached RK4 step matrix for one `(dt, A, B)`.
#[derive(Debug, Clone, Copy)]
pub(crate) struct Rk4Map {
    key: (f64, f64, f64),
    /// Rows: new y, new ẏ; columns: y, ẏ, u₀, u_m, u₁.
    c: [[f64; 5]; 2],
}

impl Rk4Map {
    /// An empty cache (the first [`Rk4Map::update`] fills it).
    pub(crate) fn new() -> Rk4Map {
        Rk4Map {
            key: (f64::NAN, f64::NAN, f64::NAN),
            c: [[0.0; 5]; 2],
        }
    }

    /// The classical RK4 step of `ÿ = −A y − B ẏ + u` with `u` at the
    /// start, midpoint and end of the step.
    fn rk4(dt: f64, a: f64, b: f64, x: [f64; 5]) -> [f64; 2] {
        let [y0, v0, u0, um, u1] = x;
        let acc = |y: f64, v: f64, u: f64| -a * y - b * v + u;
        let h2 = 0.5 * dt;
        let k0 = acc(y0, v0, u0);
        let c1 = v0 + h2 * k0;
        let k1 = acc(y0 + h2 * v0, c1, um);
        let c2 = v0 + h2 * k1;
        let k2 = acc(y0 + h2 * c1, c2, um);
        let c3 = v0 + dt * k2;
        let k3 = acc(y0 + dt * c2, c3, u1);
        [
            y0 + dt * (v0 + dt / 6.0 * (k0 + k1 + k2)),
            v0 + dt / 6.0 * (k0 + 2.0 * k1 + 2.0 * k2 + k3),
        ]
    }

    /// Recomputes the matrix if `(dt, A, B)` changed (no allocation).
    #[inline]
    pub(crate) fn update(&mut self, dt: f64, a: f64, b: f64) {
        if self.key == (dt, a, b) {
            return;
        }
        for col in 0..5 {
            let mut x = [0.0; 5];
            x[col] = 1.0;
            let r = Self::rk4(dt, a, b, x);
            self.c[0][col] = r[0];
            self.c[1][col] = r[1];
        }
        self.key = (dt, a, b);
    }

    /// The matrix: rows new y, new ẏ; columns y, ẏ, u₀, u_m, u₁.
    #[inline]
    pub(crate) fn matrix(&self) -> &[[f64; 5]; 2] {
        &self.c
    }

    /// New `(y, ẏ)` from `(y, ẏ)` and the inputs.
    #[inline]
    pub(crate) fn apply(&self, y: f64, v: f64, u0: f64, um: f64, u1: f64) -> (f64, f64) {
        let [p, q] = &self.c;
        (
            p[0] * y + p[1] * v + p[2] * u0 + p[3] * um + p[4] * u1,
            q[0] * y + q[1] * v + q[2] * u0 + q[3] * um + q[4] * u1,
        )
    }
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn matrix_reproduces_the_stages() {
        let (dt, a, b) = (0.0015, 277.7, 16.7);
        let mut m = Rk4Map::new();
        m.update(dt, a, b);
        let x = [0.3, -1.2, 40.0, 35.0, 31.0];
        let want = Rk4Map::rk4(dt, a, b, x);
        let got = m.apply(x[0], x[1], x[2], x[3], x[4]);
        assert!((got.0 - want[0]).abs() < 1e-14, "{got:?} {want:?}");
        assert!((got.1 - want[1]).abs() < 1e-13, "{got:?} {want:?}");
    }
}
