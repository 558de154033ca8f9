//! Basis functions of the forcing term and their fast evaluation.
//!
//! Every evaluation writes the active basis functions (index and value)
//! into a preallocated [`Window`]; nothing allocates after construction.

use serde::{Deserialize, Serialize};

/// Basis functions below `exp(-CUTOFF)` (≈ 8.5e-17) relative to the
/// nearest one are left out: their contribution is below f64 rounding.
const CUTOFF: f64 = 37.0;

/// The basis of a forcing term.
#[derive(Debug, Clone, PartialEq, Serialize, Deserialize)]
#[serde(tag = "type", rename_all = "snake_case")]
pub enum Basis {
    /// Gaussians in the phase time `s = −ln(x)/α_x` (= t/τ at nominal
    /// speed): `ψ_i(s) = exp(−h (s − c_i)²)`, `c_i = i/(K−1)`, with `s`
    /// clamped to `[0, 1]` (so after the nominal end the last centres keep
    /// shaping the decaying term `x·f`). Equally spaced in time with equal
    /// widths, as the centres of Ijspeert et al. 2013 are placed (eq. 2.3 is
    /// written in `x`); evaluated by a product recurrence with two `exp`.
    TimeGaussian {
        /// Number of basis functions K.
        count: usize,
        /// Width h, from the overlap: `h = −ln(overlap) (K−1)²`.
        h: f64,
    },
    /// Gaussians in the phase `x` (Ijspeert 2013 eq. 2.3, movement_primitives
    /// `ForcingTerm`): `ψ_i(x) = exp(−h_i (x − c_i)²)`.
    PhaseGaussian {
        /// Centres c_i.
        centres: Vec<f64>,
        /// Widths h_i.
        widths: Vec<f64>,
    },
    /// Von Mises functions of the oscillator phase φ (Ijspeert, Nakanishi,
    /// Schaal 2002, eq. 5): `ψ_i(φ) = exp(h (cos(φ − c_i) − 1))`,
    /// `c_i = 2π i/K`.
    VonMises {
        /// Number of basis functions K.
        count: usize,
        /// Concentration h, from the overlap: `h = ln(overlap)/(cos(2π/K) − 1)`.
        h: f64,
    },
}

impl Basis {
    /// Equal-width Gaussians in phase time with value `overlap` at the
    /// neighbouring centre.
    pub fn time_gaussian(count: usize, overlap: f64) -> Basis {
        let d = 1.0 / (count as f64 - 1.0);
        Basis::TimeGaussian {
            count,
            h: -overlap.ln() / (d * d),
        }
    }

    /// movement_primitives 0.9.1 `ForcingTerm._init_rbfs`: centres
    /// `c_i = exp(−α_z i/(K−1))`, widths `h_i = −ln(overlap)/(c_{i+1} − c_i)²`,
    /// `h_{K−1} = h_{K−2}`.
    pub fn phase_gaussian_mp(count: usize, alpha_z: f64, overlap: f64) -> Basis {
        let centres: Vec<f64> = (0..count)
            .map(|i| (-alpha_z * i as f64 / (count as f64 - 1.0)).exp())
            .collect();
        let lo = -overlap.ln();
        let mut widths = vec![0.0; count];
        for i in 1..count {
            let d = centres[i] - centres[i - 1];
            widths[i - 1] = lo / (d * d);
        }
        widths[count - 1] = widths[count - 2];
        Basis::PhaseGaussian { centres, widths }
    }

    /// Von Mises functions with value `overlap` at the neighbouring centre.
    pub fn von_mises(count: usize, overlap: f64) -> Basis {
        let d = std::f64::consts::TAU / count as f64;
        Basis::VonMises {
            count,
            h: overlap.ln() / (d.cos() - 1.0),
        }
    }

    /// Number of basis functions K.
    pub fn count(&self) -> usize {
        match self {
            Basis::TimeGaussian { count, .. } | Basis::VonMises { count, .. } => *count,
            Basis::PhaseGaussian { centres, .. } => centres.len(),
        }
    }

    /// Checks a loaded basis (sizes, finite positive widths).
    pub fn validate(&self) -> Result<(), String> {
        let ok = |v: f64| v.is_finite() && v > 0.0;
        match self {
            Basis::TimeGaussian { count, h } | Basis::VonMises { count, h } => {
                if *count < 2 {
                    return Err(format!("basis count {count}; at least 2 are needed"));
                }
                if !ok(*h) || *h > 1e12 {
                    return Err(format!("basis width {h}; a finite value > 0 is needed"));
                }
            }
            Basis::PhaseGaussian { centres, widths } => {
                if centres.len() < 2 || centres.len() != widths.len() {
                    return Err("basis centres and widths must have the same length ≥ 2".into());
                }
                if centres.iter().any(|c| !c.is_finite()) || widths.iter().any(|w| !ok(*w)) {
                    return Err("basis centres must be finite and widths finite > 0".into());
                }
            }
        }
        Ok(())
    }

    /// A window large enough for every evaluation of this basis.
    pub fn window(&self) -> Window {
        let k = self.count();
        Window {
            val: vec![0.0; k],
            ranges: [(0, 0), (0, 0)],
            inv_sum: 0.0,
            plan: self.plan(),
        }
    }

    fn plan(&self) -> Plan {
        match self {
            Basis::TimeGaussian { count, h } => {
                let d = 1.0 / (*count as f64 - 1.0);
                Plan::Time {
                    d,
                    q: (-2.0 * h * d * d).exp(),
                }
            }
            Basis::PhaseGaussian { .. } => Plan::Direct,
            Basis::VonMises { count, h } => {
                let d = std::f64::consts::TAU / *count as f64;
                // Half-window m: centres with h (cos(o d − d/2) − 1) > −CUTOFF.
                let c = 1.0 - CUTOFF / h;
                let m = if c <= -1.0 {
                    *count
                } else {
                    ((c.acos() / d) + 1.5).ceil() as usize
                };
                let (cos, sin) = (0..*count)
                    .map(|i| {
                        let a = d * i as f64;
                        (a.cos(), a.sin())
                    })
                    .unzip();
                Plan::VonMises {
                    d,
                    half: if 2 * m + 1 >= *count { usize::MAX } else { m },
                    cos,
                    sin,
                }
            }
        }
    }

    /// Evaluates the basis at `arg` (s for [`Basis::TimeGaussian`], x for
    /// [`Basis::PhaseGaussian`], φ for [`Basis::VonMises`]) into `win`.
    /// Allocation-free.
    pub fn eval(&self, arg: f64, win: &mut Window) {
        let val = &mut win.val;
        let mut sum = 0.0;
        match (self, &win.plan) {
            (Basis::TimeGaussian { count, h }, Plan::Time { d, q }) => {
                let k_max = count - 1;
                let s = if arg.is_nan() {
                    0.0
                } else {
                    arg.clamp(0.0, 1.0)
                };
                let k = ((s / d).round() as usize).min(k_max);
                let e = k as f64 * d - s;
                let pk = (-h * e * e).exp();
                // ψ_{i+1}/ψ_i = exp(−h(2 e_i d + d²)) =: a_i with a_{i+1} = a_i q;
                // downwards ψ_{i−1}/ψ_i = b_i with b_k = q/a_k, b_{i−1} = b_i q.
                let a0 = (-h * (2.0 * e * d + d * d)).exp();
                let floor = pk * (-CUTOFF).exp();
                val[k] = pk;
                sum += pk;
                let (mut p, mut b, mut lo) = (pk, q / a0, k);
                while lo > 0 {
                    p *= b;
                    if p < floor {
                        break;
                    }
                    b *= q;
                    lo -= 1;
                    val[lo] = p;
                    sum += p;
                }
                let (mut p, mut a, mut hi) = (pk, a0, k);
                while hi < k_max {
                    p *= a;
                    if p < floor {
                        break;
                    }
                    a *= q;
                    hi += 1;
                    val[hi] = p;
                    sum += p;
                }
                win.ranges = [(lo, hi + 1), (0, 0)];
            }
            (Basis::PhaseGaussian { centres, widths }, Plan::Direct) => {
                for ((v, c), h) in val.iter_mut().zip(centres).zip(widths) {
                    *v = (-h * (arg - c) * (arg - c)).exp();
                    sum += *v;
                }
                win.ranges = [(0, centres.len()), (0, 0)];
            }
            (
                Basis::VonMises { count, h },
                Plan::VonMises {
                    d,
                    half,
                    cos: cc,
                    sin: sc,
                },
            ) => {
                let (sp, cp) = arg.sin_cos();
                let n = *count;
                let mut put = |i: usize| {
                    let v = (h * (cp * cc[i] + sp * sc[i] - 1.0)).exp();
                    val[i] = v;
                    v
                };
                if *half == usize::MAX {
                    for i in 0..n {
                        sum += put(i);
                    }
                    win.ranges = [(0, n), (0, 0)];
                } else {
                    let k = ((arg.rem_euclid(std::f64::consts::TAU) / d).round() as usize) % n;
                    let lo = (k + n - half) % n;
                    let hi = (k + half) % n; // inclusive
                    if lo <= hi {
                        for i in lo..=hi {
                            sum += put(i);
                        }
                        win.ranges = [(lo, hi + 1), (0, 0)];
                    } else {
                        for i in lo..n {
                            sum += put(i);
                        }
                        for i in 0..=hi {
                            sum += put(i);
                        }
                        win.ranges = [(lo, n), (0, hi + 1)];
                    }
                }
            }
            _ => win.ranges = [(0, 0), (0, 0)],
        }
        win.inv_sum = if sum > 0.0 && sum.is_finite() {
            1.0 / sum
        } else {
            0.0
        };
    }
}

#[derive(Debug, Clone)]
enum Plan {
    Time {
        d: f64,
        q: f64,
    },
    Direct,
    VonMises {
        d: f64,
        half: usize,
        cos: Vec<f64>,
        sin: Vec<f64>,
    },
}

/// The active basis functions of one evaluation (preallocated scratch):
/// `val[i] = ψ_i` for `i` in up to two index ranges.
#[derive(Debug, Clone)]
pub struct Window {
    val: Vec<f64>,
    ranges: [(usize, usize); 2],
    inv_sum: f64,
    plan: Plan,
}

impl Window {
    /// The normalised weighted sum `Σ ψ_i w_i / Σ ψ_i` over the window
    /// (`weights` holds one dimension's K weights); 0 if all ψ vanish.
    #[inline]
    pub fn normalised(&self, weights: &[f64]) -> f64 {
        let mut acc = 0.0;
        for &(a, b) in &self.ranges {
            for (v, w) in self.val[a..b].iter().zip(&weights[a..b]) {
                acc += v * w;
            }
        }
        acc * self.inv_sum
    }

    /// `(index, ψ_i)` of the active basis functions (unnormalised).
    pub fn active(&self) -> impl Iterator<Item = (usize, f64)> + '_ {
        self.ranges
            .iter()
            .flat_map(move |&(a, b)| (a..b).map(move |i| (i, self.val[i])))
    }

    /// `1 / Σ ψ_i` (0 if all vanish).
    pub fn inv_sum(&self) -> f64 {
        self.inv_sum
    }
}

#[cfg(test)]
mod tests {
    use super::*;

    fn direct(b: &Basis, arg: f64) -> Vec<f64> {
        match b {
            Basis::TimeGaussian { count, h } => (0..*count)
                .map(|i| {
                    let c = i as f64 / (*count as f64 - 1.0);
                    let s = arg.clamp(0.0, 1.0);
                    (-h * (s - c) * (s - c)).exp()
                })
                .collect(),
            Basis::VonMises { count, h } => (0..*count)
                .map(|i| {
                    let c = std::f64::consts::TAU * i as f64 / *count as f64;
                    (h * ((arg - c).cos() - 1.0)).exp()
                })
                .collect(),
            Basis::PhaseGaussian { centres, widths } => centres
                .iter()
                .zip(widths)
                .map(|(c, h)| (-h * (arg - c) * (arg - c)).exp())
                .collect(),
        }
    }

    fn check(b: &Basis, args: &[f64]) {
        let mut w = b.window();
        let weights: Vec<f64> = (0..b.count()).map(|i| (i as f64 * 0.7).sin()).collect();
        for &a in args {
            b.eval(a, &mut w);
            let d = direct(b, a);
            let sum: f64 = d.iter().sum();
            let want: f64 = d.iter().zip(&weights).map(|(p, w)| p * w).sum::<f64>() / sum;
            let got = w.normalised(&weights);
            assert!((got - want).abs() < 1e-13, "{b:?} at {a}: {got} vs {want}");
            for (i, v) in w.active() {
                assert!(
                    (v - d[i]).abs() <= 1e-12 * d[i].max(1e-300),
                    "{i}: {v} {}",
                    d[i]
                );
            }
        }
    }

    #[test]
    fn time_gaussian_recurrence_matches_direct() {
        let args: Vec<f64> = (0..=240).map(|i| i as f64 / 200.0 - 0.1).collect();
        check(&Basis::time_gaussian(50, 0.5), &args);
        check(&Basis::time_gaussian(5, 0.9), &args);
        check(&Basis::time_gaussian(2, 0.1), &args);
    }

    #[test]
    fn von_mises_window_matches_direct() {
        let args: Vec<f64> = (0..=300).map(|i| i as f64 * 0.05 - 1.0).collect();
        check(&Basis::von_mises(50, 0.5), &args);
        check(&Basis::von_mises(8, 0.5), &args);
        check(&Basis::von_mises(200, 0.9), &args);
    }

    #[test]
    fn phase_gaussian_mp_widths() {
        let b = Basis::phase_gaussian_mp(10, -(0.01f64.ln()), 0.8);
        let Basis::PhaseGaussian { centres, widths } = &b else {
            unreachable!()
        };
        assert_eq!(centres[0], 1.0);
        assert!((centres[9] - 0.01).abs() < 1e-15);
        // ψ_i(c_{i+1}) = overlap.
        let v = (-widths[3] * (centres[4] - centres[3]).powi(2)).exp();
        assert!((v - 0.8).abs() < 1e-14);
        assert_eq!(widths[9], widths[8]);
        check(&b, &[1.0, 0.5, 0.1, 0.01, 0.0]);
    }
}
