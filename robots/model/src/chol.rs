//! Small dense Cholesky factorisations on fixed-size arrays, faster than
//! nalgebra's generic ones for the 7×7 joint inertia and the 6×6 Cartesian
//! mobility (the 1 kHz loop and the simulator's inner loop), allocation-free.
//!
//! A = L Lᵀ with l_jj = √(a_jj − Σ_{k<j} l_jk²),
//! l_ij = (a_ij − Σ_{k<j} l_ik l_jk) / l_jj (Golub & Van Loan, *Matrix
//! Computations*, 4th ed., Alg. 4.2.1).
//!
//! The Gram products ([`Chol::inverse`], [`Chol::forward_gram`]) compute
//! each entry as the same left-to-right sum as nalgebra's `tr_mul`, once per
//! symmetric pair and without the structurally zero terms of L⁻¹, so they
//! give nalgebra's numbers at about half the work.

// Index loops mirror the textbook algorithm.
#![allow(clippy::needless_range_loop)]

use nalgebra::{SMatrix, SVector};

/// The lower Cholesky factor of a symmetric positive-definite matrix.
#[derive(Debug, Clone, Copy)]
pub struct Chol<const N: usize> {
    l: [[f64; N]; N],
    inv_diag: [f64; N],
}

impl<const N: usize> Chol<N> {
    /// Factors `a` (only its lower triangle is read); `None` unless
    /// positive definite.
    #[inline]
    pub fn new(a: &SMatrix<f64, N, N>) -> Option<Self> {
        let mut c = Chol {
            l: [[0.0; N]; N],
            inv_diag: [0.0; N],
        };
        for j in 0..N {
            if !c.column(a, j) {
                return None;
            }
        }
        Some(c)
    }

    /// Factors `a` and `b` in lockstep, column by column: the same numbers as
    /// [`Chol::new`] of each, but the two dependent chains of square roots and
    /// divisions are interleaved, so the processor overlaps them.
    #[inline]
    pub fn new_pair<const M: usize>(
        a: &SMatrix<f64, N, N>,
        b: &SMatrix<f64, M, M>,
    ) -> (Option<Self>, Option<Chol<M>>) {
        let mut ca = Chol {
            l: [[0.0; N]; N],
            inv_diag: [0.0; N],
        };
        let mut cb = Chol::<M> {
            l: [[0.0; M]; M],
            inv_diag: [0.0; M],
        };
        let (mut ok_a, mut ok_b) = (true, true);
        for j in 0..N.max(M) {
            if ok_a && j < N {
                ok_a = ca.column(a, j);
            }
            if ok_b && j < M {
                ok_b = cb.column(b, j);
            }
        }
        (ok_a.then_some(ca), ok_b.then_some(cb))
    }

    /// The factor of the identity (L = I), as storage for [`Chol::refactor`].
    pub fn identity() -> Self {
        let mut c = Chol {
            l: [[0.0; N]; N],
            inv_diag: [1.0; N],
        };
        for j in 0..N {
            c.l[j][j] = 1.0;
        }
        c
    }

    /// Factors `a` into `self`, reusing its storage (no copy of the factor
    /// out of a return value): on `true` the same factor as [`Chol::new`];
    /// on `false` (`a` not positive definite) `self` is unusable until the
    /// next successful call. Only the lower triangle of L is ever written,
    /// so a `self` from [`Chol::identity`] or [`Chol::new`] keeps its zero
    /// upper triangle.
    #[inline]
    pub fn refactor(&mut self, a: &SMatrix<f64, N, N>) -> bool {
        for j in 0..N {
            if !self.column(a, j) {
                return false;
            }
        }
        true
    }

    /// [`Chol::new_pair`] into existing storage: `self` factors `a`, `other`
    /// factors `b`, in lockstep; each flag as [`Chol::refactor`]'s.
    #[inline]
    pub fn refactor_pair<const M: usize>(
        &mut self,
        a: &SMatrix<f64, N, N>,
        other: &mut Chol<M>,
        b: &SMatrix<f64, M, M>,
    ) -> (bool, bool) {
        let (mut ok_a, mut ok_b) = (true, true);
        for j in 0..N.max(M) {
            if ok_a && j < N {
                ok_a = self.column(a, j);
            }
            if ok_b && j < M {
                ok_b = other.column(b, j);
            }
        }
        (ok_a, ok_b)
    }

    /// Column `j` of L (after columns `0..j`); false unless its pivot is positive.
    #[inline(always)]
    fn column(&mut self, a: &SMatrix<f64, N, N>, j: usize) -> bool {
        let l = &mut self.l;
        let lj = l[j];
        let d = a[(j, j)] - lj[..j].iter().map(|x| x * x).sum::<f64>();
        if d.is_nan() || d <= 0.0 {
            return false;
        }
        let ljj = d.sqrt();
        l[j][j] = ljj;
        let inv = 1.0 / ljj;
        self.inv_diag[j] = inv;
        for (i, li) in l.iter_mut().enumerate().skip(j + 1) {
            let s = a[(i, j)]
                - li[..j]
                    .iter()
                    .zip(&lj[..j])
                    .map(|(x, y)| x * y)
                    .sum::<f64>();
            li[j] = s * inv;
        }
        true
    }

    /// Solves A x = b in place (forward then back substitution).
    #[inline]
    pub fn solve_mut(&self, b: &mut SVector<f64, N>) {
        let v = b.as_mut_slice();
        for i in 0..N {
            let s = v[i]
                - self.l[i][..i]
                    .iter()
                    .zip(&v[..i])
                    .map(|(x, y)| x * y)
                    .sum::<f64>();
            v[i] = s * self.inv_diag[i];
        }
        for i in (0..N).rev() {
            let mut s = v[i];
            for k in (i + 1)..N {
                s -= self.l[k][i] * v[k];
            }
            v[i] = s * self.inv_diag[i];
        }
    }

    /// A⁻¹ b.
    #[inline]
    pub fn solve(&self, b: &SVector<f64, N>) -> SVector<f64, N> {
        let mut x = *b;
        self.solve_mut(&mut x);
        x
    }

    /// A⁻¹ B for a matrix of `C` right-hand sides.
    #[inline]
    pub fn solve_cols<const C: usize>(&self, b: &SMatrix<f64, N, C>) -> SMatrix<f64, N, C> {
        let mut x = *b;
        for c in 0..C {
            let mut col = x.column(c).into_owned();
            self.solve_mut(&mut col);
            x.set_column(c, &col);
        }
        x
    }

    /// A⁻¹ = L⁻ᵀ L⁻¹ (symmetric), with Z = L⁻¹ lower triangular: entry
    /// (i, j) is Σ_k z_ki z_kj over the rows k ≥ max(i, j) where both are
    /// non-zero.
    #[inline]
    pub fn inverse(&self) -> SMatrix<f64, N, N> {
        // Z = L⁻¹ by forward substitution on the identity, column by
        // column; column c is zero above row c.
        let mut z = [[0.0; N]; N]; // z[c][i] = Z_ic
        for c in 0..N {
            let zc = &mut z[c];
            zc[c] = self.inv_diag[c];
            for i in (c + 1)..N {
                let row = &self.l[i];
                let s = -(row[c..i]
                    .iter()
                    .zip(&zc[c..i])
                    .map(|(a, b)| a * b)
                    .sum::<f64>());
                zc[i] = s * self.inv_diag[i];
            }
        }
        let mut out = SMatrix::<f64, N, N>::zeros();
        for j in 0..N {
            for i in 0..=j {
                let mut s = 0.0;
                for k in j..N {
                    s += z[i][k] * z[j][k];
                }
                out[(i, j)] = s;
                out[(j, i)] = s;
            }
        }
        out
    }

    /// L⁻¹ B (forward substitution only), so that Bᵀ A⁻¹ B = (L⁻¹B)ᵀ (L⁻¹B).
    #[inline]
    pub fn forward_cols<const C: usize>(&self, b: &SMatrix<f64, N, C>) -> SMatrix<f64, N, C> {
        let mut x = *b;
        for c in 0..C {
            // Column-major storage: column c is one contiguous run.
            let v = &mut x.as_mut_slice()[c * N..(c + 1) * N];
            for i in 0..N {
                let row = &self.l[i][..i];
                let s = v[i] - row.iter().zip(&v[..i]).map(|(a, b)| a * b).sum::<f64>();
                v[i] = s * self.inv_diag[i];
            }
        }
        x
    }

    /// Bᵀ A⁻¹ B = Yᵀ Y with Y = L⁻¹ B ([`Chol::forward_cols`]), each
    /// symmetric entry computed once.
    #[inline]
    pub fn forward_gram<const C: usize>(&self, b: &SMatrix<f64, N, C>) -> SMatrix<f64, C, C> {
        let y = self.forward_cols(b);
        let mut out = SMatrix::<f64, C, C>::zeros();
        let ys = y.as_slice();
        for j in 0..C {
            let yj = &ys[j * N..(j + 1) * N];
            for i in 0..=j {
                let yi = &ys[i * N..(i + 1) * N];
                let mut s = 0.0;
                for k in 0..N {
                    s += yi[k] * yj[k];
                }
                out[(i, j)] = s;
                out[(j, i)] = s;
            }
        }
        out
    }
}

#[cfg(test)]
mod tests {
    use super::*;

    fn spd() -> SMatrix<f64, 7, 7> {
        let b = SMatrix::<f64, 7, 7>::from_fn(|i, j| ((i * 7 + j) as f64 * 0.37).sin());
        b * b.transpose() + SMatrix::<f64, 7, 7>::identity() * 0.5
    }

    #[test]
    fn matches_nalgebra() {
        let a = spd();
        let r = SVector::<f64, 7>::from_fn(|i, _| i as f64 - 2.0);
        let x = Chol::new(&a).unwrap().solve(&r);
        let y = a.cholesky().unwrap().solve(&r);
        assert!((x - y).norm() < 1e-12 * y.norm());
        let inv = Chol::new(&a).unwrap().inverse();
        assert!((inv * a - SMatrix::<f64, 7, 7>::identity()).norm() < 1e-10);
        assert!(Chol::new(&(-a)).is_none());
    }

    #[test]
    fn pair_equals_two_single_factorisations() {
        let a = spd();
        let b = SMatrix::<f64, 6, 6>::from_fn(|i, j| ((i * 6 + j) as f64 * 0.53).cos());
        let b = b * b.transpose() + SMatrix::<f64, 6, 6>::identity();
        let (pa, pb) = Chol::new_pair(&a, &b);
        let (sa, sb) = (Chol::new(&a).unwrap(), Chol::new(&b).unwrap());
        let (pa, pb) = (pa.unwrap(), pb.unwrap());
        assert_eq!((pa.l, pa.inv_diag), (sa.l, sa.inv_diag));
        assert_eq!((pb.l, pb.inv_diag), (sb.l, sb.inv_diag));
        let (na, nb) = Chol::new_pair(&(-a), &b);
        assert!(na.is_none() && nb.is_some());
    }

    /// Factoring into existing storage gives the factor of a fresh one.
    #[test]
    fn refactor_equals_new() {
        let a = spd();
        let b = SMatrix::<f64, 6, 6>::from_fn(|i, j| ((i * 6 + j) as f64 * 0.53).cos());
        let b = b * b.transpose() + SMatrix::<f64, 6, 6>::identity();
        let (fa, fb) = (Chol::new(&a).unwrap(), Chol::new(&b).unwrap());
        let mut ca = Chol::<7>::identity();
        assert!(ca.refactor(&(a * 3.0)));
        assert!(ca.refactor(&a));
        assert_eq!((ca.l, ca.inv_diag), (fa.l, fa.inv_diag));
        assert!(!ca.refactor(&(-a)));
        let mut cb = Chol::<6>::identity();
        assert_eq!(ca.refactor_pair(&a, &mut cb, &b), (true, true));
        assert_eq!((ca.l, ca.inv_diag), (fa.l, fa.inv_diag));
        assert_eq!((cb.l, cb.inv_diag), (fb.l, fb.inv_diag));
        assert_eq!(ca.refactor_pair(&a, &mut cb, &(-b)), (true, false));
    }

    /// The structured Gram products give the numbers of the plain
    /// products `Zᵀ Z` and `Yᵀ Y` (nalgebra's `tr_mul`) bit for bit.
    #[test]
    fn gram_products_equal_the_plain_products() {
        let a = spd();
        let ch = Chol::new(&a).unwrap();
        let z = ch.forward_cols(&SMatrix::<f64, 7, 7>::identity());
        assert_eq!(ch.inverse(), z.tr_mul(&z));
        let b = SMatrix::<f64, 7, 6>::from_fn(|i, j| ((i * 6 + j) as f64 * 0.71).cos());
        let y = ch.forward_cols(&b);
        assert_eq!(ch.forward_gram(&b), y.tr_mul(&y));
    }
}
