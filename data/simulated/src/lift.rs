//! Lift-wiping (`task = "lift-wiping"`): wiping strokes that press on the
//! way out and are lifted off the surface on the way back, so that the
//! normal axis z needs force control over one part of the period and
//! position control over the other (Peternel et al. 2017, section IV: "some
//! portion of period requires force control while the other position
//! control"; docs/simulated-demonstrator.md, "Lift-wiping").
//!
//! Each stroke (phase `u = (t − τ_i)/T_i ∈ [0, 1)`) goes round an ellipse
//! in the plane, `x = −A a_x cos 2πu`, `y = A a_y sin 2πu`: out from
//! `x = −a_x` to `x = +a_x` over `u ∈ [0, ½]`, back over `u ∈ [½, 1)`. The
//! engagement `e(u) ∈ [0, 1]` is 1 while pressing and 0 while lifted, with
//! minimum-jerk touch-downs centred on `u = 0` and lift-offs centred on
//! `u = press_fraction`, each `transition` of the period long. The hand
//! intends the surface offset
//!
//! `z = −e δ + (1 − e) h b(u)`, `δ = F_trial λ (1 + β cos 2πu) / k_s`,
//!
//! pressed `δ` into the surface (normal force `k_s δ`) while engaged and on
//! a return arc `b = sin²(π v)` up to `h = lift_m` above it while lifted
//! (`v` runs from 0 at the start of the lift-off to 1 at the end of the
//! touch-down, [`LiftWiping::arc`]). The surface (plane z = 0, stiffness
//! `k_s`, damping `b_s`, Coulomb friction `μ`) and the arm are those of
//! wiping ([`crate::tasks::Wiping`]); the per-stroke drift of period,
//! amplitude and force level and `[data.timing]`, `[data.realism]` apply as
//! for wiping.

use serde::{Deserialize, Serialize};

use crate::oneway::min_jerk;
use crate::params::{per_trial, SimParams};
use crate::rng::Xoshiro256;
use crate::tasks::{plane_contact, Environment, Intention, StrokeState, Strokes};

/// `[data.lift-wiping]`: strokes that press on the way out and lift off on
/// the way back.
#[derive(Debug, Clone, PartialEq, Serialize, Deserialize)]
#[serde(deny_unknown_fields, default)]
pub struct LiftWipingParams {
    /// Mean stroke period (out and back), s (1.2).
    pub period_s: f64,
    /// Semi-axes of the stroke's ellipse along x and y, m ([0.12, 0.04]).
    pub semi_axes_m: [f64; 2],
    /// Fraction of the period from touch-down to lift-off (0.5: pressing
    /// on the way out, lifted on the way back).
    pub press_fraction: f64,
    /// Duration of each touch-down and lift-off (minimum-jerk), as a
    /// fraction of the period (0.15).
    pub transition: f64,
    /// Peak height of the return arc above the surface, m (0.03).
    pub lift_m: f64,
    /// Normal force target per trial while pressing, N ([15.0, 25.0]);
    /// trials beyond the list interpolate between its first and last value.
    pub force_levels_n: Vec<f64>,
    /// Co-contraction per trial, 0 to 1 ([0.03, 0.09]).
    pub cocontraction: Vec<f64>,
    /// Relative modulation of the normal force over a stroke (0.05).
    pub force_modulation: f64,
    /// Mass of the tool below the force sensor, kg (1.5).
    pub tool_mass_kg: f64,
    /// Sliding (Coulomb) friction coefficient (0.1).
    pub friction: f64,
    /// Regularisation speed of friction, m/s (0.01).
    pub friction_speed_m_per_s: f64,
    /// Contact stiffness of sponge and plane, N/m (5000).
    pub surface_stiffness_n_per_m: f64,
    /// Contact damping, N·s/m (40).
    pub surface_damping_n_s_per_m: f64,
}

impl Default for LiftWipingParams {
    fn default() -> Self {
        LiftWipingParams {
            period_s: 1.2,
            semi_axes_m: [0.12, 0.04],
            press_fraction: 0.5,
            transition: 0.15,
            lift_m: 0.03,
            force_levels_n: vec![15.0, 25.0],
            cocontraction: vec![0.03, 0.09],
            force_modulation: 0.05,
            tool_mass_kg: 1.5,
            friction: 0.1,
            friction_speed_m_per_s: 0.01,
            surface_stiffness_n_per_m: 5000.0,
            surface_damping_n_s_per_m: 40.0,
        }
    }
}

impl LiftWipingParams {
    /// Every out-of-range value as `(key, message)` (keys relative to
    /// `[data]`).
    pub fn problems(&self) -> Vec<(String, String)> {
        let mut out = Vec::new();
        let o = &mut out;
        range(o, "period_s", self.period_s, 0.2, 10.0, "a period in s");
        for a in self.semi_axes_m {
            range(o, "semi_axes_m", a, 0.0, 1.0, "lengths in m");
        }
        range(
            o,
            "press_fraction",
            self.press_fraction,
            0.1,
            0.9,
            "a fraction of the period",
        );
        // Touch-down and lift-off must not overlap: each needs its own part
        // of the pressed and of the lifted span.
        if (0.1..=0.9).contains(&self.press_fraction) {
            let most = self.press_fraction.min(1.0 - self.press_fraction);
            range(
                o,
                "transition",
                self.transition,
                0.005,
                most,
                "a fraction of the period, at most the shorter of press_fraction and 1 − press_fraction",
            );
        }
        range(o, "lift_m", self.lift_m, 0.0, 0.5, "a height in m");
        for (key, list, hi) in [
            ("force_levels_n", &self.force_levels_n, 500.0),
            ("cocontraction", &self.cocontraction, 1.0),
        ] {
            if list.is_empty() {
                o.push((
                    format!("lift-wiping.{key}"),
                    format!("`lift-wiping.{key}` must list at least one value"),
                ));
            }
            for x in list {
                range(o, key, *x, 0.0, hi, "a list of numbers");
            }
        }
        range(
            o,
            "force_modulation",
            self.force_modulation,
            0.0,
            0.9,
            "a relative modulation",
        );
        range(
            o,
            "tool_mass_kg",
            self.tool_mass_kg,
            0.01,
            50.0,
            "a mass in kg",
        );
        range(
            o,
            "friction",
            self.friction,
            0.0,
            2.0,
            "a friction coefficient",
        );
        range(
            o,
            "friction_speed_m_per_s",
            self.friction_speed_m_per_s,
            1e-4,
            1.0,
            "a speed in m/s",
        );
        range(
            o,
            "surface_stiffness_n_per_m",
            self.surface_stiffness_n_per_m,
            100.0,
            200000.0,
            "a stiffness in N/m",
        );
        range(
            o,
            "surface_damping_n_s_per_m",
            self.surface_damping_n_s_per_m,
            0.0,
            2000.0,
            "a damping in N·s/m",
        );
        out
    }
}

/// A range problem of `[data.lift-wiping] key` as `(key, message)`.
fn range(out: &mut Vec<(String, String)>, key: &str, v: f64, lo: f64, hi: f64, what: &str) {
    if !(v.is_finite() && v >= lo && v <= hi) {
        out.push((
            format!("lift-wiping.{key}"),
            format!("`lift-wiping.{key}` = {v}: must be {what} (between {lo} and {hi})"),
        ));
    }
}

/// The lift-wiping environment (module docs).
pub struct LiftWiping {
    w: LiftWipingParams,
    strokes: Strokes,
    force: f64,
    kappa: f64,
}

impl LiftWiping {
    /// Trial `i` of `sim.trials`.
    pub fn new(sim: &SimParams, i: usize, rng: &mut Xoshiro256) -> LiftWiping {
        let w = sim.lift_wiping();
        let strokes = Strokes::new(sim, i, w.period_s, rng);
        LiftWiping {
            force: per_trial(&w.force_levels_n, i, sim.trials),
            kappa: per_trial(&w.cocontraction, i, sim.trials),
            w,
            strokes,
        }
    }

    /// Engagement `e(u)` and its first two derivatives in `u`: touch-down
    /// centred on `u = 0`, lift-off centred on `u = press_fraction`.
    pub fn engagement(&self, u: f64) -> (f64, f64, f64) {
        let (tr, pf) = (self.w.transition, self.w.press_fraction);
        // Phase from the touch-down, in [−tr/2, 1 − tr/2).
        let s = if u >= 1.0 - tr / 2.0 { u - 1.0 } else { u };
        let (a, ad, add) = min_jerk((s + tr / 2.0) / tr);
        let (b, bd, bdd) = min_jerk((s - pf + tr / 2.0) / tr);
        (a - b, (ad - bd) / tr, (add - bdd) / (tr * tr))
    }

    /// The return arc `b(u) = sin²(π v)` over the span off the pressing part,
    /// `v = ((u − u₀) mod 1) / L` from the start of the lift-off
    /// `u₀ = press_fraction − transition/2` to the end of the touch-down
    /// (`L = 1 − press_fraction + transition`), 0 elsewhere, with its first
    /// two derivatives in `u`.
    pub fn arc(&self, u: f64) -> (f64, f64, f64) {
        use std::f64::consts::PI;
        let (tr, pf) = (self.w.transition, self.w.press_fraction);
        let len = 1.0 - pf + tr;
        let v = (u - (pf - tr / 2.0)).rem_euclid(1.0) / len;
        if v >= 1.0 {
            return (0.0, 0.0, 0.0);
        }
        let (s2, c2) = (2.0 * PI * v).sin_cos();
        let sn = (PI * v).sin();
        (sn * sn, PI * s2 / len, 2.0 * PI * PI * c2 / (len * len))
    }

    /// Force of the tool on the plane at `p`, `v` (0 off the surface).
    fn contact(&self, p: &[f64; 3], v: &[f64; 3]) -> [f64; 3] {
        let w = &self.w;
        plane_contact(
            [
                w.surface_stiffness_n_per_m,
                w.surface_damping_n_s_per_m,
                w.friction,
                w.friction_speed_m_per_s,
            ],
            p,
            v,
        )
    }

    fn plan(&self, s: &StrokeState) -> Intention {
        let [ax, ay] = self.w.semi_axes_m;
        let (sn, cs) = s.phi.sin_cos();
        let (a, ad, w) = (s.amp, s.amp_rate, s.omega);
        // x = −A a_x cos φ, y = A a_y sin φ.
        let x = -a * ax * cs;
        let y = a * ay * sn;
        let vx = -ax * (ad * cs - a * w * sn);
        let vy = ay * (ad * sn + a * w * cs);
        let accx = -ax * (-2.0 * ad * w * sn - a * w * w * cs);
        let accy = ay * (2.0 * ad * w * cs - a * w * w * sn);
        // Pressed depth δ(t) = l/k and the engagement e(u(t)).
        let beta = self.w.force_modulation;
        let k = self.w.surface_stiffness_n_per_m;
        let l = self.force * s.level * (1.0 + beta * cs);
        let ld = self.force * (s.level_rate * (1.0 + beta * cs) - s.level * beta * w * sn);
        let ldd = -self.force * s.level * beta * w * w * cs;
        let (dl, dld, dldd) = (l / k, ld / k, ldd / k);
        let rate = w / std::f64::consts::TAU;
        let (e, eu, euu) = self.engagement(s.u);
        let (ed, edd) = (eu * rate, euu * rate * rate);
        // The return arc g = h b(u) and z = −e δ + (1 − e) g.
        let (b, bu, buu) = self.arc(s.u);
        let h = self.w.lift_m;
        let (g, gd, gdd) = (h * b, h * bu * rate, h * buu * rate * rate);
        let z = -e * dl + (1.0 - e) * g;
        let vz = -ed * (dl + g) - e * dld + (1.0 - e) * gd;
        let az = -edd * (dl + g) - 2.0 * ed * (dld + gd) - e * dldd + (1.0 - e) * gdd;
        let p = [x, y, z];
        let v = [vx, vy, vz];
        Intention {
            p,
            v,
            a: [accx, accy, az],
            f_env: self.contact(&p, &v),
        }
    }
}

impl Environment for LiftWiping {
    fn intention(&mut self, t: f64) -> Intention {
        let s = self.strokes.at(t);
        self.plan(&s)
    }

    fn force(&self, p: &[f64; 3], v: &[f64; 3]) -> [f64; 3] {
        self.contact(p, v)
    }

    fn advance(&mut self, _: &[f64; 3], _: &[f64; 3], _: &[f64; 3], _: f64) {}

    fn tool_mass(&self) -> f64 {
        self.w.tool_mass_kg
    }
    fn cocontraction(&self) -> f64 {
        self.kappa
    }
    fn level(&self) -> f64 {
        self.force
    }
    fn bounds(&self) -> Vec<[f64; 2]> {
        self.strokes.bounds()
    }
    fn duration(&self) -> f64 {
        self.strokes.duration
    }
}

#[cfg(test)]
mod tests {
    use super::*;

    fn env(pf: f64, tr: f64) -> LiftWiping {
        let sim = SimParams {
            task: crate::Task::LiftWiping,
            lift_wiping: Some(LiftWipingParams {
                press_fraction: pf,
                transition: tr,
                ..Default::default()
            }),
            ..SimParams::default()
        };
        let mut rng = Xoshiro256::stream(1, 1);
        LiftWiping::new(&sim, 0, &mut rng)
    }

    #[test]
    fn engagement_is_one_while_pressing_and_zero_while_lifted() {
        let e = env(0.5, 0.1);
        let at = |u: f64| e.engagement(u).0;
        assert!((at(0.0) - 0.5).abs() < 1e-12);
        assert_eq!(at(0.05), 1.0);
        assert_eq!(at(0.25), 1.0);
        assert_eq!(at(0.45), 1.0);
        assert!((at(0.5) - 0.5).abs() < 1e-12);
        assert_eq!(at(0.55), 0.0);
        assert_eq!(at(0.75), 0.0);
        assert_eq!(at(0.95), 0.0);
        // Minimum jerk 10s³ − 15s⁴ + 6s⁵ at s = 1/4 of the touch-down.
        assert!((at(0.975) - (10.0 / 64.0 - 15.0 / 256.0 + 6.0 / 1024.0)).abs() < 1e-12);
        // Derivatives against central differences.
        let arc = |u: f64| e.arc(u).0;
        assert_eq!(arc(0.3), 0.0);
        assert!(arc(0.46) > 0.0 && arc(0.04) > 0.0 && arc(0.06) == 0.0);
        for u in [0.02, 0.48, 0.51, 0.7, 0.97, 0.99] {
            let h = 1e-6;
            let num = (at(u + h) - at(u - h)) / (2.0 * h);
            assert!((num - e.engagement(u).1).abs() < 1e-5, "{u}");
            let num = (arc(u + h) - arc(u - h)) / (2.0 * h);
            assert!((num - e.arc(u).1).abs() < 1e-5, "{u}");
            let num = (e.arc(u + h).1 - e.arc(u - h).1) / (2.0 * h);
            assert!((num - e.arc(u).2).abs() < 1e-3, "{u}");
        }
    }

    #[test]
    fn intention_presses_out_and_lifts_back() {
        let e = env(0.5, 0.08);
        let s = |u: f64| StrokeState {
            index: 0,
            u,
            phi: std::f64::consts::TAU * u,
            omega: std::f64::consts::TAU / 1.2,
            amp: 1.0,
            amp_rate: 0.0,
            level: 1.0,
            level_rate: 0.0,
        };
        let press = e.plan(&s(0.25));
        // δ = 15 N / 5000 N/m at cos φ = 0.
        assert!((press.p[2] + 15.0 / 5000.0).abs() < 1e-12);
        assert!(press.f_env[2] < -14.0 && press.v[0] > 0.0);
        let lifted = e.plan(&s(0.75));
        // The top of the arc: u₀ = 0.46, L = 0.58, so v = ½ at u = 0.75.
        let b = e.arc(0.75).0;
        assert!((lifted.p[2] - 0.03 * b).abs() < 1e-15 && b > 0.9);
        assert_eq!(lifted.f_env, [0.0; 3]);
        assert!(lifted.v[0] < 0.0);
    }
}
