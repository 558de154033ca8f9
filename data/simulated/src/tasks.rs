//! The three task environments: what the demonstrator intends at every
//! instant, and the force the tool exerts on the environment at the actual
//! state (docs/simulated-demonstrator.md gives the equations).

use crate::human::ar1;
use crate::params::{per_trial, DrillingParams, SawingParams, SimParams, WipingParams};
use crate::rng::Xoshiro256;

/// What the demonstrator intends at one instant: the tool's desired state
/// and the environment force the learned internal model expects there.
#[derive(Debug, Clone, Copy, Default)]
pub struct Intention {
    /// Desired position, m.
    pub p: [f64; 3],
    /// Desired velocity, m/s.
    pub v: [f64; 3],
    /// Desired acceleration, m/s².
    pub a: [f64; 3],
    /// Expected force of the tool on the environment, N (fed forward).
    pub f_env: [f64; 3],
}

/// A task environment driven by the integrator at 1 kHz.
pub trait Environment {
    /// The intention at time `t` (non-decreasing between calls).
    fn intention(&mut self, t: f64) -> Intention;
    /// Force the tool exerts on the environment at position `p` and
    /// velocity `v` (the negative of the environment's reaction), N.
    fn force(&self, p: &[f64; 3], v: &[f64; 3]) -> [f64; 3];
    /// Advances the environment's own state (cut depth, hole depth) by `dt`,
    /// given the force `f` of [`Environment::force`] at `p`, `v`.
    fn advance(&mut self, p: &[f64; 3], v: &[f64; 3], f: &[f64; 3], dt: f64);
    /// Mass of the tool below the force sensor, kg.
    fn tool_mass(&self) -> f64;
    /// Co-contraction of this trial.
    fn cocontraction(&self) -> f64;
    /// The trial's force target, N (for the title).
    fn level(&self) -> f64;
    /// Ground-truth segment bounds `[start, end]`, s.
    fn bounds(&self) -> Vec<[f64; 2]>;
    /// Recording duration, s.
    fn duration(&self) -> f64;
}

/// Periodic stroke schedule: boundaries `τ_i` with periods, amplitude and
/// force-level multipliers per stroke (AR(1) drift), and the recording
/// window that puts `lead_in` before the first segmented stroke.
#[derive(Debug, Clone)]
pub(crate) struct Strokes {
    /// Stroke start times in the recording's clock, s (one more than
    /// strokes).
    tau: Vec<f64>,
    /// Amplitude multiplier at each boundary.
    amp: Vec<f64>,
    /// Force-level multiplier at each boundary.
    level: Vec<f64>,
    /// First segmented stroke.
    first: usize,
    /// Segmented strokes.
    count: usize,
    /// Recording duration.
    pub(crate) duration: f64,
    cursor: usize,
    /// With `[data.timing]`: stroke ends and the rests around each stroke
    /// ([`crate::timing::Schedule`]).
    rests: Option<crate::timing::Schedule>,
}

impl Strokes {
    pub(crate) fn new(sim: &SimParams, i: usize, period: f64, rng: &mut Xoshiro256) -> Strokes {
        let h = &sim.human;
        let warm = (sim.lead_in_s / (period * 0.7)).ceil() as usize + 1;
        let after = (sim.tail_s / (period * 0.7)).ceil() as usize + 1;
        let n = warm + sim.repetitions + after;
        let up = ar1(rng, n + 1, h.drift);
        let ua = ar1(rng, n + 1, h.drift);
        let ul = ar1(rng, n + 1, h.drift);
        let mut tau = Vec::with_capacity(n + 1);
        let mut t = 0.0;
        for u in up.iter().take(n) {
            tau.push(t);
            t += period * (1.0 + h.period_cv * u).max(0.3);
        }
        tau.push(t);
        let mut rests = sim.timing.as_ref().map(|p| {
            let mut g = crate::timing::generator(sim.seed, i);
            crate::timing::schedule(&tau, warm, sim.repetitions, p, &mut g)
        });
        if let Some(r) = &rests {
            tau.clone_from(&r.tau);
        }
        let t0 = tau[warm] - sim.lead_in_s;
        let t1 = match &rests {
            Some(r) => r.ends[warm + sim.repetitions - 1] + sim.tail_s,
            None => tau[warm + sim.repetitions] + sim.tail_s,
        };
        for x in &mut tau {
            *x -= t0;
        }
        if let Some(r) = &mut rests {
            r.tau.clone_from(&tau);
            r.ends.iter_mut().for_each(|x| *x -= t0);
        }
        Strokes {
            tau,
            amp: ua
                .iter()
                .map(|u| (1.0 + h.amplitude_cv * u).max(0.1))
                .collect(),
            level: ul.iter().map(|u| (1.0 + h.force_cv * u).max(0.1)).collect(),
            first: warm,
            count: sim.repetitions,
            duration: t1 - t0,
            cursor: 0,
            rests,
        }
    }

    /// `(i, φ, ω, α, α̇, λ, λ̇)` at time `t`: stroke index, phase 2π·u,
    /// phase rate, amplitude and level multipliers (linear over the stroke)
    /// and their rates.
    pub(crate) fn at(&mut self, t: f64) -> StrokeState {
        while self.cursor + 2 < self.tau.len() && t >= self.tau[self.cursor + 1] {
            self.cursor += 1;
        }
        while self.cursor > 0 && t < self.tau[self.cursor] {
            self.cursor -= 1;
        }
        let i = self.cursor;
        if let Some(r) = &self.rests {
            return timed_state(r, &self.amp, &self.level, i, t);
        }
        let period = self.tau[i + 1] - self.tau[i];
        let u = (t - self.tau[i]) / period;
        let omega = std::f64::consts::TAU / period;
        StrokeState {
            index: i,
            u,
            phi: std::f64::consts::TAU * u,
            omega,
            amp: self.amp[i] + (self.amp[i + 1] - self.amp[i]) * u,
            amp_rate: (self.amp[i + 1] - self.amp[i]) / period,
            level: self.level[i] + (self.level[i + 1] - self.level[i]) * u,
            level_rate: (self.level[i + 1] - self.level[i]) / period,
        }
    }

    pub(crate) fn bounds(&self) -> Vec<[f64; 2]> {
        (self.first..self.first + self.count)
            .map(|i| match &self.rests {
                Some(r) => [r.tau[i], r.ends[i]],
                None => [self.tau[i], self.tau[i + 1]],
            })
            .collect()
    }
}

/// The stroke state of a `[data.timing]` schedule at `t` in stroke `i`:
/// eased phase within `[tau_i, end_i]`, at rest (phase 2π, zero rates)
/// after `end_i`.
fn timed_state(
    r: &crate::timing::Schedule,
    amp: &[f64],
    level: &[f64],
    i: usize,
    t: f64,
) -> StrokeState {
    let d = r.ends[i] - r.tau[i];
    let s = ((t - r.tau[i]) / d).clamp(0.0, 1.0);
    let moving = t < r.ends[i];
    let (u, du) = crate::timing::ease(s, r.rest_before[i], r.rest_after[i]);
    let rate = if moving { du / d } else { 0.0 };
    StrokeState {
        index: i,
        u,
        phi: std::f64::consts::TAU * u,
        omega: std::f64::consts::TAU * rate,
        amp: amp[i] + (amp[i + 1] - amp[i]) * u,
        amp_rate: (amp[i + 1] - amp[i]) * rate,
        level: level[i] + (level[i + 1] - level[i]) * u,
        level_rate: (level[i + 1] - level[i]) * rate,
    }
}

/// The state of the stroke schedule at one instant ([`Strokes::at`]).
#[derive(Debug, Clone, Copy)]
pub(crate) struct StrokeState {
    /// Stroke index.
    pub(crate) index: usize,
    /// Phase within the stroke, 0 to 1.
    pub(crate) u: f64,
    /// 2π u.
    pub(crate) phi: f64,
    /// Phase rate dφ/dt, rad/s.
    pub(crate) omega: f64,
    /// Amplitude multiplier and its rate.
    pub(crate) amp: f64,
    pub(crate) amp_rate: f64,
    /// Force-level multiplier and its rate.
    pub(crate) level: f64,
    pub(crate) level_rate: f64,
}

/// Regularised Coulomb friction on a velocity: magnitude
/// `μ N tanh(|v|/v0)` along `v/|v|`.
#[inline]
pub(crate) fn friction_2d(mu_n: f64, vx: f64, vy: f64, v0: f64) -> [f64; 2] {
    let s = (vx * vx + vy * vy).sqrt();
    if s < 1e-12 {
        return [0.0, 0.0];
    }
    let m = mu_n * (s / v0).tanh() / s;
    [m * vx, m * vy]
}

/// The force of a tool on the compliant plane z = 0 (wiping, lift-wiping)
/// at `p`, `v`, with `[k, b, μ, v₀]` its stiffness, damping, friction
/// coefficient and friction speed: `N = max(0, k(−z) − b ż)` while `z < 0`,
/// `F = (μN tanh(|v|/v₀) v̂_xy, −N)`; zero off the plane.
#[inline]
pub(crate) fn plane_contact(surface: [f64; 4], p: &[f64; 3], v: &[f64; 3]) -> [f64; 3] {
    let [k, b, mu, v0] = surface;
    let d = -p[2];
    if d <= 0.0 {
        return [0.0; 3];
    }
    let n = (k * d - b * v[2]).max(0.0);
    let f = friction_2d(mu * n, v[0], v[1], v0);
    [f[0], f[1], -n]
}

/// Wiping: elliptical strokes on the plane z = 0, pressing into it.
pub struct Wiping {
    w: WipingParams,
    strokes: Strokes,
    force: f64,
    kappa: f64,
}

impl Wiping {
    /// Trial `i` of `n`.
    pub fn new(sim: &SimParams, i: usize, rng: &mut Xoshiro256) -> Wiping {
        let w = sim.wiping();
        let strokes = Strokes::new(sim, i, w.period_s, rng);
        Wiping {
            force: per_trial(&w.force_levels_n, i, sim.trials),
            kappa: per_trial(&w.cocontraction, i, sim.trials),
            w,
            strokes,
        }
    }

    /// Tool-on-plane force for normal force `n` and in-plane velocity.
    fn contact(&self, n: f64, vx: f64, vy: f64) -> [f64; 3] {
        let f = friction_2d(self.w.friction * n, vx, vy, self.w.friction_speed_m_per_s);
        [f[0], f[1], -n]
    }
}

impl Environment for Wiping {
    fn intention(&mut self, t: f64) -> Intention {
        let s = self.strokes.at(t);
        let [ax, ay] = self.w.semi_axes_m;
        let (sn, cs) = s.phi.sin_cos();
        let (a, ad, w) = (s.amp, s.amp_rate, s.omega);
        let x = a * ax * cs;
        let y = a * ay * sn;
        let vx = ax * (ad * cs - a * w * sn);
        let vy = ay * (ad * sn + a * w * cs);
        let accx = ax * (-2.0 * ad * w * sn - a * w * w * cs);
        let accy = ay * (2.0 * ad * w * cs - a * w * w * sn);
        let beta = self.w.force_modulation;
        let l = self.force * s.level * (1.0 + beta * cs);
        let ld = self.force * (s.level_rate * (1.0 + beta * cs) - s.level * beta * w * sn);
        let ldd = -self.force * s.level * beta * w * w * cs;
        let k = self.w.surface_stiffness_n_per_m;
        Intention {
            p: [x, y, -l / k],
            v: [vx, vy, -ld / k],
            a: [accx, accy, -ldd / k],
            f_env: self.contact(l, vx, vy),
        }
    }

    fn force(&self, p: &[f64; 3], v: &[f64; 3]) -> [f64; 3] {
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

/// Sawing: strokes along x in a kerf whose bottom is the arc
/// `z = z_cut + x²/(2R)`, guided laterally about the cut location `y_c`.
pub struct Sawing {
    w: SawingParams,
    strokes: Strokes,
    force: f64,
    kappa: f64,
    /// Cut location at each stroke boundary, m.
    knots: Vec<f64>,
    /// Depth of the kerf's lowest point, m (decreases as material is cut).
    z_cut: f64,
    y_c: f64,
}

impl Sawing {
    /// Trial `i` of `n`.
    pub fn new(sim: &SimParams, i: usize, rng: &mut Xoshiro256) -> Sawing {
        let w = sim.sawing();
        let strokes = Strokes::new(sim, i, w.period_s, rng);
        let knots = (0..strokes.tau.len())
            .map(|_| w.location_spread_m * rng.symmetric())
            .collect();
        Sawing {
            force: per_trial(&w.force_levels_n, i, sim.trials),
            kappa: per_trial(&w.cocontraction, i, sim.trials),
            w,
            strokes,
            knots,
            z_cut: 0.0,
            y_c: 0.0,
        }
    }

    /// Cut location `y_c(t)` and its rate: cosine interpolation between the
    /// knots at the stroke boundaries.
    fn location(&self, s: &StrokeState) -> (f64, f64, f64) {
        let (a, b) = (self.knots[s.index], self.knots[s.index + 1]);
        let (sn, cs) = (std::f64::consts::PI * s.u).sin_cos();
        let w = s.omega / 2.0; // π / period
        (
            a + (b - a) * (1.0 - cs) / 2.0,
            (b - a) * w * sn / 2.0,
            (b - a) * w * w * cs / 2.0,
        )
    }

    /// Tool-on-kerf force for normal force `n` at blade position `x` and
    /// velocity `(vx, vz)`: the reaction `N n̂ − μN tanh(v_t/v0) t̂` with
    /// normal `n̂ = (−x/R, 1)/√(1+(x/R)²)` and tangent `t̂ = (1, x/R)/√…`,
    /// negated.
    fn kerf(&self, n: f64, x: f64, vx: f64, vz: f64) -> [f64; 2] {
        let s = x / self.w.kerf_radius_m;
        let r = 1.0 / (1.0 + s * s).sqrt();
        let vt = (vx + s * vz) * r;
        let fr = self.w.friction * n * (vt / self.w.friction_speed_m_per_s).tanh();
        [n * s * r + fr * r, -n * r + fr * s * r]
    }
}

impl Environment for Sawing {
    fn intention(&mut self, t: f64) -> Intention {
        let s = self.strokes.at(t);
        let amp = self.w.amplitude_m;
        let (sn, cs) = s.phi.sin_cos();
        let (a, ad, w) = (s.amp * amp, s.amp_rate * amp, s.omega);
        let x = a * cs;
        let vx = ad * cs - a * w * sn;
        let ax = -2.0 * ad * w * sn - a * w * w * cs;
        let (yc, vyc, ayc) = self.location(&s);
        self.y_c = yc;
        let sw = self.w.sway_m;
        let y = yc + self.w.lateral_offset_m + sw * sn;
        let vy = vyc + sw * w * cs;
        let ay = ayc - sw * w * w * sn;
        let r = self.w.kerf_radius_m;
        let l = self.force * s.level;
        let k = self.w.kerf_stiffness_n_per_m;
        let z = self.z_cut + x * x / (2.0 * r) - l / k;
        let vz = x * vx / r - self.force * s.level_rate / k;
        let az = (vx * vx + x * ax) / r;
        let f = self.kerf(l, x, vx, vz);
        Intention {
            p: [x, y, z],
            v: [vx, vy, vz],
            a: [ax, ay, az],
            // The blade's lateral guidance is passive: not fed forward.
            f_env: [f[0], 0.0, f[1]],
        }
    }

    fn force(&self, p: &[f64; 3], v: &[f64; 3]) -> [f64; 3] {
        let r = self.w.kerf_radius_m;
        let d = self.z_cut + p[0] * p[0] / (2.0 * r) - p[2];
        let fy = self.w.guide_stiffness_n_per_m * (p[1] - self.y_c);
        if d <= 0.0 {
            return [0.0, fy, 0.0];
        }
        let dd = p[0] * v[0] / r - v[2];
        let n = (self.w.kerf_stiffness_n_per_m * d + self.w.kerf_damping_n_s_per_m * dd).max(0.0);
        let f = self.kerf(n, p[0], v[0], v[2]);
        [f[0], fy, f[1]]
    }

    fn advance(&mut self, p: &[f64; 3], v: &[f64; 3], f: &[f64; 3], dt: f64) {
        // Material removal proportional to the friction work along the kerf.
        let s = p[0] / self.w.kerf_radius_m;
        let r = 1.0 / (1.0 + s * s).sqrt();
        let vt = (v[0] + s * v[2]) * r;
        let ft = f[0] * r + f[2] * s * r; // tangential component of the tool force
        let power = (ft * vt).max(0.0);
        self.z_cut -= self.w.cut_rate_m_per_j * power * dt;
    }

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

/// One push of the drill: onset, phase durations and hold level.
#[derive(Debug, Clone, Copy)]
struct Push {
    onset: f64,
    push: f64,
    hold: f64,
    release: f64,
    level: f64,
}

/// Drilling along +x: push, hold, release and rest; the bit advances while
/// the axial force exceeds the yield force.
pub struct Drilling {
    w: DrillingParams,
    pushes: Vec<Push>,
    bounds: Vec<[f64; 2]>,
    duration: f64,
    force: f64,
    kappa: f64,
    /// Depth of the hole's bottom, m.
    x_hole: f64,
    /// Its rate, m/s.
    v_hole: f64,
    cursor: usize,
}

/// Half-cosine ramp from 0 at `u ≤ 0` to 1 at `u ≥ 1`.
#[inline]
fn ramp(u: f64) -> f64 {
    let u = u.clamp(0.0, 1.0);
    0.5 - 0.5 * (std::f64::consts::PI * u).cos()
}

impl Drilling {
    /// Trial `i` of `n`.
    pub fn new(sim: &SimParams, i: usize, rng: &mut Xoshiro256) -> Drilling {
        let w = sim.drilling();
        let force = per_trial(&w.force_levels_n, i, sim.trials);
        let n = sim.repetitions;
        let ul = ar1(rng, n, sim.human.drift);
        let cv = w.timing_cv;
        let mut jitter = |d: f64| d * (1.0 + cv * rng.normal()).clamp(0.5, 1.5);
        // `[data.timing]` spread: its own generator, drawn only when set.
        let spread = sim.timing.as_ref().map(|p| p.duration_spread);
        let mut timing_rng = crate::timing::generator(sim.seed, i);
        let mut pushes = Vec::with_capacity(n);
        let mut bounds = Vec::with_capacity(n);
        let mut seg_start = sim.lead_in_s;
        let mut t = seg_start + jitter(w.rest_s) / 2.0;
        for u in ul.iter().take(n) {
            let mut p = Push {
                onset: t,
                push: jitter(w.push_s),
                hold: jitter(w.hold_s),
                release: jitter(w.release_s),
                level: force * (1.0 + sim.human.force_cv * u).max(0.1),
            };
            if let Some(s) = spread {
                let f = crate::timing::factor(&mut timing_rng, s);
                p.push *= f;
                p.hold *= f;
                p.release *= f;
            }
            let rest_after = jitter(w.rest_s);
            let end = t + p.push + p.hold + p.release;
            // Segments meet in the middle of each rest.
            let seg_end = end + rest_after / 2.0;
            bounds.push(match spread {
                // With `[data.timing]`: the repetition's motion only.
                Some(_) => [t, end],
                None => [seg_start, seg_end],
            });
            pushes.push(p);
            t = end + rest_after;
            seg_start = seg_end;
        }
        let duration = bounds.last().map_or(t, |b| b[1]) + sim.tail_s;
        Drilling {
            kappa: per_trial(&w.cocontraction, i, sim.trials),
            w,
            pushes,
            bounds,
            duration,
            force,
            x_hole: 0.0,
            v_hole: 0.0,
            cursor: 0,
        }
    }

    /// The intended axial force at `t`.
    fn profile(&mut self, t: f64) -> f64 {
        while self.cursor + 1 < self.pushes.len() && t >= self.pushes[self.cursor + 1].onset {
            self.cursor += 1;
        }
        // Retracted between pushes: nothing to rest on.
        let rest = if self.w.retract_m > 0.0 {
            0.0
        } else {
            self.w.rest_force_n
        };
        let Some(p) = self.pushes.get(self.cursor) else {
            return rest;
        };
        let dt = t - p.onset;
        let up = ramp(dt / p.push);
        let down = ramp((dt - p.push - p.hold) / p.release);
        rest + (p.level - rest) * (up - down)
    }

    /// Peck drilling (`retract_m > 0`): how far the bit is drawn back, 0 (at
    /// the hole's bottom) to 1 (at `x = −retract_m`), with its first two
    /// time derivatives. 0 from a push's onset to the end of its release;
    /// after it a half-cosine retraction over `retract_s`, before the next
    /// push an approach over `approach_s` ending at its onset (the smaller
    /// of the two where they meet); retracted before the first push and
    /// after the last. Call after [`Drilling::profile`] (the cursor).
    fn retraction(&self, t: f64) -> (f64, f64, f64) {
        let Some(p) = self.pushes.get(self.cursor) else {
            return (1.0, 0.0, 0.0);
        };
        let (tr, ta) = (self.w.retract_s, self.w.approach_s);
        let end = p.onset + p.push + p.hold + p.release;
        let approach = |onset: f64| {
            let (r, rd, rdd) = crate::oneway::ramp((onset - t) / ta);
            (r, -rd / ta, rdd / (ta * ta))
        };
        if t < p.onset {
            return approach(p.onset);
        }
        if t <= end {
            return (0.0, 0.0, 0.0);
        }
        let (r, rd, rdd) = crate::oneway::ramp((t - end) / tr);
        let out = (r, rd / tr, rdd / (tr * tr));
        match self.pushes.get(self.cursor + 1) {
            Some(n) => {
                let back = approach(n.onset);
                if back.0 < out.0 {
                    back
                } else {
                    out
                }
            }
            None => out,
        }
    }
}

impl Environment for Drilling {
    fn intention(&mut self, t: f64) -> Intention {
        let f = self.profile(t);
        let k = self.w.material_stiffness_n_per_m;
        if self.w.retract_m > 0.0 {
            // Blend from the hole's bottom to the standoff x = −retract_m.
            let (r, rd, rdd) = self.retraction(t);
            let x_in = self.x_hole + f / k;
            let gap = -self.w.retract_m - x_in;
            return Intention {
                p: [x_in + r * gap, 0.0, 0.0],
                v: [(1.0 - r) * self.v_hole + rd * gap, 0.0, 0.0],
                a: [rdd * gap, 0.0, 0.0],
                f_env: [f, 0.0, 0.0],
            };
        }
        Intention {
            p: [self.x_hole + f / k, 0.0, 0.0],
            v: [self.v_hole, 0.0, 0.0],
            a: [0.0; 3],
            f_env: [f, 0.0, 0.0],
        }
    }

    fn force(&self, p: &[f64; 3], v: &[f64; 3]) -> [f64; 3] {
        let kl = self.w.lateral_stiffness_n_per_m;
        if self.w.retract_m > 0.0 && p[0] < 0.0 {
            // Out of the hole: nothing guides the bit.
            return [0.0; 3];
        }
        let d = p[0] - self.x_hole;
        let n = if d > 0.0 {
            (self.w.material_stiffness_n_per_m * d
                + self.w.material_damping_n_s_per_m * (v[0] - self.v_hole))
                .max(0.0)
        } else {
            0.0
        };
        [n, kl * p[1], kl * p[2]]
    }

    fn advance(&mut self, _: &[f64; 3], _: &[f64; 3], f: &[f64; 3], dt: f64) {
        let n = f[0];
        self.v_hole = self.w.feed_m_per_n_s * (n - self.w.yield_force_n).max(0.0);
        self.x_hole += self.v_hole * dt;
    }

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
        self.bounds.clone()
    }
    fn duration(&self) -> f64 {
        self.duration
    }
}
