//! One-way strokes with friction: **contour following** along an edge
//! (`task = "contour"`: pressing sideways into a wall and down onto a
//! surface while sliding along x) and a **single-stroke scrape**
//! (`task = "scrape"`: pressing down while drawing a scraper along x).
//!
//! Each repetition is one stroke in one direction: press (contact forces
//! ramp up at the start point), stroke (minimum-jerk along +x while the
//! forces are held), release (forces ramp down), return through the air to
//! the start point. The segments are the strokes. Friction on the tool
//! opposes the motion in every stroke, so along x the force the tool exerts
//! on the environment has a consistent sign — an offset that condition 1 of
//! Peternel 2017 takes for a deliberate push (issue "friction along a
//! one-way stroke is a side effect, not a force offset"). The equations are
//! in `docs/derivation.md`, "Offset check", and in the type docs below.

use serde::{Deserialize, Serialize};

use crate::human::ar1;
use crate::params::{per_trial, SimParams};
use crate::rng::Xoshiro256;
use crate::tasks::{Environment, Intention};

/// `[data.contour]`: following an edge along +x, pressing sideways (+y)
/// into its wall and down (−z) onto its surface.
#[derive(Debug, Clone, PartialEq, Serialize, Deserialize)]
#[serde(deny_unknown_fields, default)]
pub struct ContourParams {
    /// Mean stroke duration, s (2.0).
    pub stroke_s: f64,
    /// Stroke length along x, m (0.3).
    pub length_m: f64,
    /// Force ramp up before a stroke, s (0.4).
    pub press_s: f64,
    /// Force ramp down after a stroke, s (0.3).
    pub release_s: f64,
    /// Return to the start through the air, s (1.0).
    pub return_s: f64,
    /// Start points uniform in ±spread along x, m (0.005).
    pub start_spread_m: f64,
    /// Clearance of the tool from wall and surface on the way back, m (0.01).
    pub clearance_m: f64,
    /// Sideways force into the wall per trial, N ([11.0, 15.0]).
    pub side_force_levels_n: Vec<f64>,
    /// Downward force onto the surface per trial, N ([18.0, 26.0]).
    pub down_force_levels_n: Vec<f64>,
    /// Co-contraction per trial, 0 to 1 ([0.03, 0.08]).
    pub cocontraction: Vec<f64>,
    /// Tool mass below the sensor, kg (1.0).
    pub tool_mass_kg: f64,
    /// Sliding friction coefficient on wall and surface (0.1).
    pub friction: f64,
    /// Friction regularisation speed `v₀`, m/s (0.01).
    pub friction_speed_m_per_s: f64,
    /// The edge bends sideways by this much over the stroke,
    /// `y_e(x) = bend (x/L)²`, m (−0.02: away from the wall side).
    pub edge_bend_m: f64,
    /// The edge rises by this much over the stroke, `z_e(x) = rise x/L`, m
    /// (−0.01: it descends).
    pub edge_rise_m: f64,
    /// Contact stiffness of wall and surface, N/m (5000).
    pub contact_stiffness_n_per_m: f64,
    /// Contact damping, N·s/m (40).
    pub contact_damping_n_s_per_m: f64,
}

impl Default for ContourParams {
    fn default() -> Self {
        ContourParams {
            stroke_s: 2.0,
            length_m: 0.3,
            press_s: 0.4,
            release_s: 0.3,
            return_s: 1.0,
            start_spread_m: 0.005,
            clearance_m: 0.01,
            side_force_levels_n: vec![11.0, 15.0],
            down_force_levels_n: vec![18.0, 26.0],
            cocontraction: vec![0.03, 0.08],
            tool_mass_kg: 1.0,
            friction: 0.1,
            friction_speed_m_per_s: 0.01,
            edge_bend_m: -0.02,
            edge_rise_m: -0.01,
            contact_stiffness_n_per_m: 5000.0,
            contact_damping_n_s_per_m: 40.0,
        }
    }
}

/// `[data.scrape]`: single strokes of a scraper along +x on a surface
/// (z = 0), pressing down; nothing holds the tool sideways.
#[derive(Debug, Clone, PartialEq, Serialize, Deserialize)]
#[serde(deny_unknown_fields, default)]
pub struct ScrapeParams {
    /// Mean stroke duration, s (1.0).
    pub stroke_s: f64,
    /// Stroke length along x, m (0.15).
    pub length_m: f64,
    /// Force ramp up before a stroke, s (0.3).
    pub press_s: f64,
    /// Force ramp down after a stroke, s (0.2).
    pub release_s: f64,
    /// Return to the start through the air, s (0.8).
    pub return_s: f64,
    /// Start points uniform in ±spread along x, m (0.005).
    pub start_spread_m: f64,
    /// Clearance above the surface on the way back, m (0.01).
    pub clearance_m: f64,
    /// Downward force per trial, N ([15.0, 25.0]).
    pub force_levels_n: Vec<f64>,
    /// Co-contraction per trial, 0 to 1 ([0.04, 0.09]).
    pub cocontraction: Vec<f64>,
    /// Tool mass below the sensor, kg (0.5).
    pub tool_mass_kg: f64,
    /// Friction coefficient of the blade on the coating (0.35).
    pub friction: f64,
    /// Friction regularisation speed `v₀`, m/s (0.01).
    pub friction_speed_m_per_s: f64,
    /// Contact stiffness of blade and surface, N/m (8000).
    pub contact_stiffness_n_per_m: f64,
    /// Contact damping, N·s/m (60).
    pub contact_damping_n_s_per_m: f64,
}

impl Default for ScrapeParams {
    fn default() -> Self {
        ScrapeParams {
            stroke_s: 1.0,
            length_m: 0.15,
            press_s: 0.3,
            release_s: 0.2,
            return_s: 0.8,
            start_spread_m: 0.005,
            clearance_m: 0.01,
            force_levels_n: vec![15.0, 25.0],
            cocontraction: vec![0.04, 0.09],
            tool_mass_kg: 0.5,
            friction: 0.35,
            friction_speed_m_per_s: 0.01,
            contact_stiffness_n_per_m: 8000.0,
            contact_damping_n_s_per_m: 60.0,
        }
    }
}

/// Range problems of a table as `(key, message)` (keys relative to
/// `[data]`, e.g. `contour.friction`).
fn check(out: &mut Vec<(String, String)>, table: &str, key: &str, v: f64, lo: f64, hi: f64) {
    if !(v.is_finite() && v >= lo && v <= hi) {
        out.push((
            format!("{table}.{key}"),
            format!("`{table}.{key}` = {v}: must be between {lo} and {hi}"),
        ));
    }
}

fn check_list(out: &mut Vec<(String, String)>, table: &str, key: &str, v: &[f64], hi: f64) {
    if v.is_empty() {
        out.push((
            format!("{table}.{key}"),
            format!("`{table}.{key}` must list at least one value"),
        ));
    }
    for x in v {
        check(out, table, key, *x, 0.0, hi);
    }
}

/// The checks both tasks share, on their common form.
fn check_config(out: &mut Vec<(String, String)>, t: &str, c: &Config) {
    check(out, t, "stroke_s", c.stroke_s, 0.2, 60.0);
    check(out, t, "length_m", c.length_m, 0.001, 2.0);
    check(out, t, "press_s", c.press_s, 0.05, 10.0);
    check(out, t, "release_s", c.release_s, 0.05, 10.0);
    check(out, t, "return_s", c.return_s, 0.1, 60.0);
    check(out, t, "start_spread_m", c.spread, 0.0, 0.1);
    check(out, t, "clearance_m", c.clearance, 0.0, 0.1);
    check(out, t, "tool_mass_kg", c.tool_mass, 0.01, 50.0);
    check(out, t, "friction", c.friction, 0.0, 2.0);
    check(out, t, "friction_speed_m_per_s", c.v0, 1e-4, 1.0);
    check(out, t, "contact_stiffness_n_per_m", c.k, 100.0, 200000.0);
    check(out, t, "contact_damping_n_s_per_m", c.b, 0.0, 2000.0);
}

impl ContourParams {
    /// Every out-of-range value as `(key, message)`.
    pub fn problems(&self) -> Vec<(String, String)> {
        let mut v = Vec::new();
        let t = "contour";
        check_config(&mut v, t, &self.config());
        check_list(
            &mut v,
            t,
            "side_force_levels_n",
            &self.side_force_levels_n,
            500.0,
        );
        check_list(
            &mut v,
            t,
            "down_force_levels_n",
            &self.down_force_levels_n,
            500.0,
        );
        check_list(&mut v, t, "cocontraction", &self.cocontraction, 1.0);
        check(&mut v, t, "edge_bend_m", self.edge_bend_m, -0.5, 0.5);
        check(&mut v, t, "edge_rise_m", self.edge_rise_m, -0.5, 0.5);
        v
    }

    /// Duration of one repetition (press, stroke, release, return), s.
    pub fn repetition_s(&self) -> f64 {
        self.press_s + self.stroke_s + self.release_s + self.return_s
    }

    fn config(&self) -> Config {
        Config {
            stroke_s: self.stroke_s,
            length_m: self.length_m,
            press_s: self.press_s,
            release_s: self.release_s,
            return_s: self.return_s,
            spread: self.start_spread_m,
            clearance: self.clearance_m,
            tool_mass: self.tool_mass_kg,
            friction: self.friction,
            v0: self.friction_speed_m_per_s,
            bend: self.edge_bend_m,
            rise: self.edge_rise_m,
            k: self.contact_stiffness_n_per_m,
            b: self.contact_damping_n_s_per_m,
            wall: true,
        }
    }
}

impl ScrapeParams {
    /// Every out-of-range value as `(key, message)`.
    pub fn problems(&self) -> Vec<(String, String)> {
        let mut v = Vec::new();
        let t = "scrape";
        check_config(&mut v, t, &self.config());
        check_list(&mut v, t, "force_levels_n", &self.force_levels_n, 500.0);
        check_list(&mut v, t, "cocontraction", &self.cocontraction, 1.0);
        v
    }

    /// Duration of one repetition (press, stroke, release, return), s.
    pub fn repetition_s(&self) -> f64 {
        self.press_s + self.stroke_s + self.release_s + self.return_s
    }

    fn config(&self) -> Config {
        Config {
            stroke_s: self.stroke_s,
            length_m: self.length_m,
            press_s: self.press_s,
            release_s: self.release_s,
            return_s: self.return_s,
            spread: self.start_spread_m,
            clearance: self.clearance_m,
            tool_mass: self.tool_mass_kg,
            friction: self.friction,
            v0: self.friction_speed_m_per_s,
            bend: 0.0,
            rise: 0.0,
            k: self.contact_stiffness_n_per_m,
            b: self.contact_damping_n_s_per_m,
            wall: false,
        }
    }
}

/// Both tasks' numbers, in one form.
#[derive(Debug, Clone)]
struct Config {
    stroke_s: f64,
    length_m: f64,
    press_s: f64,
    release_s: f64,
    return_s: f64,
    spread: f64,
    clearance: f64,
    tool_mass: f64,
    friction: f64,
    v0: f64,
    bend: f64,
    rise: f64,
    k: f64,
    b: f64,
    /// Whether there is a wall on the +y side (contour) or not (scrape).
    wall: bool,
}

/// One repetition's schedule and variation.
#[derive(Debug, Clone, Copy)]
struct Stroke {
    /// Stroke start and end (the segment), s.
    start: f64,
    end: f64,
    /// Start point along x and stroke length, m.
    x0: f64,
    length: f64,
    /// Force-level multiplier.
    level: f64,
}

/// A one-way stroke task (contour following or scraping).
pub struct OneWay {
    c: Config,
    strokes: Vec<Stroke>,
    side: f64,
    down: f64,
    kappa: f64,
    duration: f64,
    cursor: usize,
}

/// Half-cosine ramp 0 → 1 over `u ∈ [0, 1]` with its first two
/// derivatives in `u`.
pub(crate) fn ramp(u: f64) -> (f64, f64, f64) {
    use std::f64::consts::PI;
    if u <= 0.0 {
        return (0.0, 0.0, 0.0);
    }
    if u >= 1.0 {
        return (1.0, 0.0, 0.0);
    }
    let (s, c) = (PI * u).sin_cos();
    (0.5 - 0.5 * c, 0.5 * PI * s, 0.5 * PI * PI * c)
}

/// Minimum-jerk profile 0 → 1 over `u ∈ [0, 1]` with its first two
/// derivatives in `u`: `10u³ − 15u⁴ + 6u⁵`.
pub(crate) fn min_jerk(u: f64) -> (f64, f64, f64) {
    let u = u.clamp(0.0, 1.0);
    let (u2, u3) = (u * u, u * u * u);
    (
        10.0 * u3 - 15.0 * u3 * u + 6.0 * u3 * u2,
        30.0 * u2 - 60.0 * u3 + 30.0 * u3 * u,
        60.0 * u - 180.0 * u2 + 120.0 * u3,
    )
}

/// Regularised Coulomb friction of the tool on a contact with normal `n`:
/// `μ N tanh(|v_t|/v₀) v_t/|v_t|` with `v_t = v − (v·n) n` (along the
/// sliding velocity: the tool drags the surface with it).
fn friction(mu_n: f64, v: &[f64; 3], n: &[f64; 3], v0: f64) -> [f64; 3] {
    let vn = v[0] * n[0] + v[1] * n[1] + v[2] * n[2];
    let vt = [v[0] - vn * n[0], v[1] - vn * n[1], v[2] - vn * n[2]];
    let s = (vt[0] * vt[0] + vt[1] * vt[1] + vt[2] * vt[2]).sqrt();
    if s < 1e-12 {
        return [0.0; 3];
    }
    let m = mu_n * (s / v0).tanh() / s;
    [m * vt[0], m * vt[1], m * vt[2]]
}

impl OneWay {
    /// Trial `i` of a contour-following demonstration.
    pub fn contour(sim: &SimParams, i: usize, rng: &mut Xoshiro256) -> OneWay {
        let w = sim.contour.clone().unwrap_or_default();
        let n = sim.trials;
        OneWay::new(
            sim,
            w.config(),
            per_trial(&w.side_force_levels_n, i, n),
            per_trial(&w.down_force_levels_n, i, n),
            per_trial(&w.cocontraction, i, n),
            rng,
        )
    }

    /// Trial `i` of a scraping demonstration.
    pub fn scrape(sim: &SimParams, i: usize, rng: &mut Xoshiro256) -> OneWay {
        let w = sim.scrape.clone().unwrap_or_default();
        let n = sim.trials;
        OneWay::new(
            sim,
            w.config(),
            0.0,
            per_trial(&w.force_levels_n, i, n),
            per_trial(&w.cocontraction, i, n),
            rng,
        )
    }

    fn new(
        sim: &SimParams,
        c: Config,
        side: f64,
        down: f64,
        kappa: f64,
        rng: &mut Xoshiro256,
    ) -> OneWay {
        let h = &sim.human;
        let n = sim.repetitions;
        let ut = ar1(rng, n, h.drift);
        let ua = ar1(rng, n, h.drift);
        let ul = ar1(rng, n, h.drift);
        let mut strokes = Vec::with_capacity(n);
        let mut start = sim.lead_in_s.max(c.press_s);
        for k in 0..n {
            let t = c.stroke_s * (1.0 + h.period_cv * ut[k]).max(0.3);
            let s = Stroke {
                start,
                end: start + t,
                x0: c.spread * rng.symmetric(),
                length: c.length_m * (1.0 + h.amplitude_cv * ua[k]).max(0.1),
                level: (1.0 + h.force_cv * ul[k]).max(0.1),
            };
            strokes.push(s);
            start = s.end + c.release_s + c.return_s + c.press_s;
        }
        let duration = strokes.last().map_or(start, |s| s.end) + sim.tail_s;
        OneWay {
            c,
            strokes,
            side,
            down,
            kappa,
            duration,
            cursor: 0,
        }
    }

    /// Edge wall `y_e(x)` and surface `z_e(x)` with their slopes and
    /// curvatures: `(y, y', y'', z, z')`.
    fn edge(&self, x: f64) -> (f64, f64, f64, f64, f64) {
        let l = self.c.length_m;
        let u = x / l;
        (
            self.c.bend * u * u,
            2.0 * self.c.bend * u / l,
            2.0 * self.c.bend / (l * l),
            self.c.rise * u,
            self.c.rise / l,
        )
    }

    /// Intended x, its rate and acceleration, and the engagement `e` (0:
    /// clear of the contacts, 1: pressing) with its rate and acceleration.
    fn plan(&mut self, t: f64) -> ([f64; 3], [f64; 3], Stroke) {
        while self.cursor + 1 < self.strokes.len()
            && t >= self.strokes[self.cursor + 1].start - self.c.press_s
        {
            self.cursor += 1;
        }
        let s = self.strokes[self.cursor];
        let c = &self.c;
        let press0 = s.start - c.press_s;
        if t < s.start {
            let (e, ed, edd) = ramp((t - press0) / c.press_s);
            return (
                [s.x0, 0.0, 0.0],
                [e, ed / c.press_s, edd / (c.press_s * c.press_s)],
                s,
            );
        }
        if t < s.end {
            let d = s.end - s.start;
            let (p, pd, pdd) = min_jerk((t - s.start) / d);
            return (
                [
                    s.x0 + s.length * p,
                    s.length * pd / d,
                    s.length * pdd / (d * d),
                ],
                [1.0, 0.0, 0.0],
                s,
            );
        }
        let x1 = s.x0 + s.length;
        let rel = t - s.end;
        if rel < c.release_s {
            let (e, ed, edd) = ramp(rel / c.release_s);
            let r2 = c.release_s * c.release_s;
            return ([x1, 0.0, 0.0], [1.0 - e, -ed / c.release_s, -edd / r2], s);
        }
        let next = self.strokes.get(self.cursor + 1).map_or(x1, |n| n.x0);
        let (p, pd, pdd) = min_jerk((rel - c.release_s) / c.return_s);
        let r = c.return_s;
        (
            [
                x1 + (next - x1) * p,
                (next - x1) * pd / r,
                (next - x1) * pdd / (r * r),
            ],
            [0.0, 0.0, 0.0],
            s,
        )
    }

    /// Force of the tool on wall and surface at `p`, `v`.
    fn contact(&self, p: &[f64; 3], v: &[f64; 3]) -> [f64; 3] {
        let (ye, yp, _, ze, zp) = self.edge(p[0]);
        let mut f = [0.0; 3];
        let c = &self.c;
        // Surface z = z_e(x), outward normal n_s (up); the tool presses down.
        let r = (1.0 + zp * zp).sqrt();
        let ns = [-zp / r, 0.0, 1.0 / r];
        let d = (ze - p[2]) / r;
        if d > 0.0 {
            let dd = -(v[0] * ns[0] + v[2] * ns[2]);
            let n = (c.k * d + c.b * dd).max(0.0);
            let fr = friction(c.friction * n, v, &ns, c.v0);
            for a in 0..3 {
                f[a] += -n * ns[a] + fr[a];
            }
        }
        if c.wall {
            // Wall y = y_e(x) on the +y side, normal n_w into it.
            let r = (1.0 + yp * yp).sqrt();
            let nw = [-yp / r, 1.0 / r, 0.0];
            let d = (p[1] - ye) / r;
            if d > 0.0 {
                let dd = v[0] * nw[0] + v[1] * nw[1];
                let n = (c.k * d + c.b * dd).max(0.0);
                let fr = friction(c.friction * n, v, &nw, c.v0);
                for a in 0..3 {
                    f[a] += n * nw[a] + fr[a];
                }
            }
        }
        f
    }
}

impl Environment for OneWay {
    fn intention(&mut self, t: f64) -> Intention {
        let ([x, vx, ax], [e, ed, edd], s) = self.plan(t);
        let (ye, yp, ypp, ze, zp) = self.edge(x);
        let c = &self.c;
        // Penetration when pressing, clearance when clear: offset from the
        // contact = e·δ − (1 − e)·clearance.
        let dw = self.side * s.level / c.k;
        let ds = self.down * s.level / c.k;
        let off = |delta: f64| {
            (
                e * delta - (1.0 - e) * c.clearance,
                ed * (delta + c.clearance),
                edd * (delta + c.clearance),
            )
        };
        let (oy, oyd, oydd) = if c.wall { off(dw) } else { (0.0, 0.0, 0.0) };
        let (oz, ozd, ozdd) = off(ds);
        let (y, vy, ay) = if c.wall {
            (ye + oy, yp * vx + oyd, ypp * vx * vx + yp * ax + oydd)
        } else {
            (0.0, 0.0, 0.0)
        };
        let z = ze - oz;
        let vz = zp * vx - ozd;
        let az = zp * ax - ozdd;
        let p = [x, y, z];
        let v = [vx, vy, vz];
        Intention {
            p,
            v,
            a: [ax, ay, az],
            f_env: self.contact(&p, &v),
        }
    }

    fn force(&self, p: &[f64; 3], v: &[f64; 3]) -> [f64; 3] {
        self.contact(p, v)
    }

    fn advance(&mut self, _: &[f64; 3], _: &[f64; 3], _: &[f64; 3], _: f64) {}

    fn tool_mass(&self) -> f64 {
        self.c.tool_mass
    }
    fn cocontraction(&self) -> f64 {
        self.kappa
    }
    fn level(&self) -> f64 {
        self.down
    }
    fn bounds(&self) -> Vec<[f64; 2]> {
        self.strokes.iter().map(|s| [s.start, s.end]).collect()
    }
    fn duration(&self) -> f64 {
        self.duration
    }
}
