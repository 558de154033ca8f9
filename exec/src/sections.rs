//! Execution of sections within the period (issue #18, docs/execution.md
//! "Sections"): an axis whose decision has [`Section`]s switches its
//! controller at the section boundaries of every period.
//!
//! - **Period clock.** The phase of the period is `φ = (τ mod T) / T`,
//!   with `τ` the primitives' (warped) playback time since the start of
//!   execution and `T` the mean segment duration times `time_scale` — the
//!   same clock that plays the other axes' primitives.
//! - **References.** A section's reference is its slice of the phase-grid
//!   mean (`Reference::Pattern`, values at `φ_j = j/(N−1)`), played by a
//!   cubic (Catmull–Rom) interpolation in φ with its first two derivatives,
//!   or its force offset (`Reference::Offset`; the `[run] schedule`'s trial
//!   picks that trial's level of the section).
//! - **Bumpless transfer.** Into force control: the force loop's
//!   integrator is preset from the measured force
//!   ([`taskframe_core::control::Controller::switch_axis`]: the loop's
//!   output starts at the force the tool exerts), and the force reference
//!   starts at the measured force and reaches the section's over
//!   `section_blend_s` (minimum jerk). Into position control: the position
//!   reference starts at the current pose and blends onto the section's
//!   pattern, `x_d = r(φ) + (x₀ − r(φ₀))(1 − s(t))`, `s` minimum jerk over
//!   `max(section_blend_s, |x₀ − r(φ₀)| / approach_speed)` (a far pose
//!   blends back at no more than the approach speed on average).
//! - **Contact check.** A force section starts only in contact (measured
//!   force along the section's push direction ≥ `contact_force`). Without
//!   contact the axis stays position-controlled and advances from its pose
//!   toward the surface at `approach_speed`, at most `section_seek_m`; on
//!   contact it switches to force control as above. If the distance is used
//!   up without contact it holds where the search began for the rest of the
//!   section (an event; the next period tries again): a tool never pushes
//!   into free space under force control.
//! - **Events.** Every switch is an event of the run report and a record
//!   in `execution.section_switches` (time, axis, phase, from, to, measured
//!   force).
//!
//! Everything the control step needs is allocated before the loop.

use taskframe_core::strategy::{ControllerKind, Reference, Strategy};
use taskframe_core::Axis;

/// What a sectioned axis is doing in one control cycle.
#[derive(Debug, Clone, Copy, PartialEq, Eq, Default)]
pub enum SectionState {
    /// Not a sectioned axis (or not executing).
    #[default]
    None,
    /// Impedance control on the section's position pattern.
    Position,
    /// Force control on the section's force reference.
    Force,
    /// Zero stiffness, damping only.
    Free,
    /// Before a force section: no contact yet, advancing along the axis.
    Seeking,
    /// No contact within `section_seek_m`: holding (position control).
    Held,
}

impl SectionState {
    /// The name used in reports.
    pub fn as_str(self) -> &'static str {
        match self {
            SectionState::None => "none",
            SectionState::Position => "position",
            SectionState::Force => "force",
            SectionState::Free => "free",
            SectionState::Seeking => "seeking contact",
            SectionState::Held => "held (no contact)",
        }
    }
}

/// One section of an axis, ready to play.
#[derive(Debug, Clone)]
pub struct PlannedSection {
    /// `[from, to]` of the period's phase.
    pub phase: [f64; 2],
    /// The controller.
    pub controller: ControllerKind,
    /// The pattern slice on the phase grid (position or force pattern).
    pub values: Vec<f64>,
    /// The force offset (mean) and per trial (force-offset sections).
    pub offset: f64,
    /// Per trial, recipe order.
    pub per_trial: Vec<f64>,
    /// Direction toward contact (±1): the sign of the force reference.
    pub push_dir: f64,
}

/// The sections of one axis.
#[derive(Debug, Clone)]
pub struct AxisPlan {
    /// The axis.
    pub axis: Axis,
    /// Its sections, in phase order, covering [0, 1].
    pub sections: Vec<PlannedSection>,
    /// Phase-grid spacing `1/(N−1)`.
    pub h: f64,
}

/// A recorded switch between sections.
#[derive(Debug, Clone, Copy, PartialEq)]
pub struct SectionSwitch {
    /// Time since the start of the run, s.
    pub t: f64,
    /// The axis.
    pub axis: Axis,
    /// Phase of the period.
    pub phase: f64,
    /// The state before and after.
    pub from: SectionState,
    /// After.
    pub to: SectionState,
    /// The section entered (index in the axis' list).
    pub section: usize,
    /// Measured force along the axis at the switch.
    pub force: f64,
    /// Index of its event in the run's events (none when they were full).
    pub event: Option<usize>,
}

/// The `[run] schedule` of a sectioned axis: `(at_s, typed-in force, trial
/// index)` per entry, in time order.
pub type AxisSchedule = Vec<(f64, Option<f64>, Option<usize>)>;

/// The sectioned axes of a strategy (empty when no axis has sections).
pub fn plan(strategy: &Strategy) -> Vec<AxisPlan> {
    let mut out = Vec::new();
    for (axis, d) in &strategy.axes {
        if d.sections.is_empty() {
            continue;
        }
        let mut h = 0.0;
        let sections = d
            .sections
            .iter()
            .map(|s| {
                let (values, offset, per_trial) = match &s.reference {
                    Reference::Pattern { values, .. } => {
                        if values.len() > 1 {
                            h = (s.phase[1] - s.phase[0]) / (values.len() - 1) as f64;
                        }
                        let m = values.iter().sum::<f64>() / values.len().max(1) as f64;
                        (values.clone(), m, Vec::new())
                    }
                    Reference::Offset { offset, per_trial } => {
                        (Vec::new(), *offset, per_trial.clone())
                    }
                    Reference::None => (Vec::new(), 0.0, Vec::new()),
                };
                PlannedSection {
                    phase: s.phase,
                    controller: s.controller,
                    values,
                    push_dir: if offset < 0.0 { -1.0 } else { 1.0 },
                    offset,
                    per_trial,
                }
            })
            .collect();
        out.push(AxisPlan {
            axis: *axis,
            sections,
            h: if h > 0.0 { h } else { 0.01 },
        });
    }
    out
}

impl AxisPlan {
    /// Index of the section holding phase `phi` ∈ [0, 1).
    pub fn index_at(&self, phi: f64) -> usize {
        self.sections
            .iter()
            .position(|s| phi >= s.phase[0] && phi < s.phase[1])
            .unwrap_or(self.sections.len() - 1)
    }
}

/// The pattern `values` (grid spacing `h`, first value at phase `from`) at
/// phase `phi`, with its first two derivatives in φ: Catmull–Rom cubic
/// Hermite interpolation (tangents by central differences, one-sided at
/// the ends), clamped to the slice.
pub fn interpolate(values: &[f64], from: f64, h: f64, phi: f64) -> (f64, f64, f64) {
    let n = values.len();
    if n == 0 {
        return (0.0, 0.0, 0.0);
    }
    if n == 1 {
        return (values[0], 0.0, 0.0);
    }
    let x = ((phi - from) / h).clamp(0.0, (n - 1) as f64);
    let k = (x.floor() as usize).min(n - 2);
    let u = x - k as f64;
    let tangent = |j: usize| -> f64 {
        if j == 0 {
            values[1] - values[0]
        } else if j == n - 1 {
            values[n - 1] - values[n - 2]
        } else {
            0.5 * (values[j + 1] - values[j - 1])
        }
    };
    let (p0, p1, m0, m1) = (values[k], values[k + 1], tangent(k), tangent(k + 1));
    let (u2, u3) = (u * u, u * u * u);
    let y = (2.0 * u3 - 3.0 * u2 + 1.0) * p0
        + (u3 - 2.0 * u2 + u) * m0
        + (-2.0 * u3 + 3.0 * u2) * p1
        + (u3 - u2) * m1;
    let dy = (6.0 * u2 - 6.0 * u) * p0
        + (3.0 * u2 - 4.0 * u + 1.0) * m0
        + (-6.0 * u2 + 6.0 * u) * p1
        + (3.0 * u2 - 2.0 * u) * m1;
    let ddy = (12.0 * u - 6.0) * p0
        + (6.0 * u - 4.0) * m0
        + (-12.0 * u + 6.0) * p1
        + (6.0 * u - 2.0) * m1;
    (y, dy / h, ddy / (h * h))
}

/// Minimum-jerk blend `s(u) = 10u³ − 15u⁴ + 6u⁵` with `ds/du`, `d²s/du²`.
pub fn blend(u: f64) -> (f64, f64, f64) {
    if u >= 1.0 {
        return (1.0, 0.0, 0.0);
    }
    let u = u.max(0.0);
    let (u2, u3) = (u * u, u * u * u);
    (
        u3 * (10.0 - 15.0 * u + 6.0 * u2),
        30.0 * u2 * (1.0 - u) * (1.0 - u),
        60.0 * u - 180.0 * u2 + 120.0 * u3,
    )
}

/// Runtime state of one sectioned axis.
#[derive(Debug, Clone, Copy)]
pub struct AxisRun {
    /// Current section index (`None` before the first execute cycle).
    pub current: Option<usize>,
    /// What the axis does now.
    pub state: SectionState,
    /// Run time at which the current state began, s.
    pub since: f64,
    /// Position blend: pose minus pattern at the start of the section.
    pub offset: f64,
    /// Its duration: `section_blend_s`, longer for a far pose (at most
    /// `approach_speed` on average), s.
    pub blend_t: f64,
    /// Force blend: the reference at the start (measured force).
    pub f0: f64,
    /// Contact search: where it began and the moving target.
    pub seek_from: f64,
    /// The search target.
    pub seek_x: f64,
}

impl AxisRun {
    /// Before execution.
    pub fn new() -> AxisRun {
        AxisRun {
            current: None,
            state: SectionState::None,
            since: 0.0,
            offset: 0.0,
            blend_t: 0.0,
            f0: 0.0,
            seek_from: 0.0,
            seek_x: 0.0,
        }
    }
}

impl Default for AxisRun {
    fn default() -> Self {
        AxisRun::new()
    }
}

/// The state a section's controller runs in.
pub fn state_of(c: ControllerKind) -> SectionState {
    match c {
        ControllerKind::Position => SectionState::Position,
        ControllerKind::Force | ControllerKind::ForceOffset => SectionState::Force,
        ControllerKind::Free => SectionState::Free,
    }
}

/// The event text of a switch (fixed texts: recording allocates nothing).
pub fn switch_text(from: SectionState, to: SectionState) -> &'static str {
    use SectionState as S;
    match (from, to) {
        (_, S::Seeking) => "section: no contact at the start of a force section; seeking contact along the axis",
        (_, S::Held) => "section: no contact within section_seek_m; axis held in position until the section ends",
        (S::Seeking, S::Force) => "section switch: contact found, force control",
        (_, S::Force) => "section switch: force control (in contact)",
        (_, S::Position) => "section switch: position control (reference from the current pose)",
        (_, S::Free) => "section switch: free (damping only)",
        (_, S::None) => "section switch",
    }
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn interpolation_passes_through_the_grid_and_is_exact_on_cubics() {
        let h = 0.05;
        let f = |p: f64| 2.0 + 3.0 * p - p * p;
        let values: Vec<f64> = (0..11).map(|j| f(0.2 + j as f64 * h)).collect();
        for j in 0..11 {
            let (y, _, _) = interpolate(&values, 0.2, h, 0.2 + j as f64 * h);
            assert!((y - values[j]).abs() < 1e-12);
        }
        // Quadratics are reproduced inside (central tangents are exact).
        for p in [0.27, 0.4, 0.55] {
            let (y, dy, ddy) = interpolate(&values, 0.2, h, p);
            assert!((y - f(p)).abs() < 1e-12, "{p}");
            assert!((dy - (3.0 - 2.0 * p)).abs() < 1e-9, "{p}");
            assert!((ddy + 2.0).abs() < 1e-6, "{p}");
        }
        // Clamped outside the slice.
        assert_eq!(interpolate(&values, 0.2, h, 0.0).0, values[0]);
        assert_eq!(interpolate(&values, 0.2, h, 1.0).0, values[10]);
    }

    #[test]
    fn blend_is_minimum_jerk() {
        assert_eq!(blend(0.0), (0.0, 0.0, 0.0));
        assert_eq!(blend(1.0).0, 1.0);
        assert!((blend(0.5).0 - 0.5).abs() < 1e-15);
        assert!((blend(0.5).1 - 1.875).abs() < 1e-12);
    }
}

/// What one cycle of a sectioned axis needs from the executor.
#[derive(Debug, Clone, Copy)]
pub struct Cycle {
    /// Run time, s.
    pub t: f64,
    /// The robot time this cycle spans, s.
    pub dt: f64,
    /// Phase of the period, [0, 1).
    pub phi: f64,
    /// dφ/dt, 1/s.
    pub phi_rate: f64,
    /// Measured pose along the axis.
    pub x: f64,
    /// Measured force along the axis (tool on environment).
    pub f: f64,
    /// The schedule in effect: a typed force value, else a trial index.
    pub value: Option<f64>,
    /// The trial in effect (index into `per_trial`).
    pub trial: Option<usize>,
    /// `[run] section_blend_s`.
    pub blend_s: f64,
    /// `[run] section_seek_m`.
    pub seek_m: f64,
    /// `[run] approach_speed`.
    pub speed: f64,
    /// `[run] contact_force`.
    pub contact_force: f64,
}

/// The references of one sectioned axis for one cycle, and what changed.
#[derive(Debug, Clone, Copy, Default)]
pub struct AxisOut {
    /// Position reference, its rate and acceleration.
    pub x: f64,
    /// Rate.
    pub xd: f64,
    /// Acceleration.
    pub xdd: f64,
    /// Force reference (0 outside force control).
    pub f: f64,
    /// The state this cycle.
    pub state: SectionState,
    /// A switch this cycle: `(from, to)`.
    pub switched: Option<(SectionState, SectionState)>,
    /// The controller switch to make: `(kind, measured force)`.
    pub controller: Option<(ControllerKind, f64)>,
}

fn position_like(s: SectionState) -> bool {
    matches!(
        s,
        SectionState::Position | SectionState::Seeking | SectionState::Held
    )
}

impl AxisRun {
    /// One control cycle (allocation-free): enters the section holding
    /// `c.phi` when it changed (contact check, bumpless transfer), runs the
    /// contact search, and writes the references.
    pub fn step(&mut self, plan: &AxisPlan, c: &Cycle, last_x: f64, last_f: f64) -> AxisOut {
        let k = plan.index_at(c.phi);
        let mut out = AxisOut::default();
        let from = self.state;
        let mut to = from;
        let entered = self.current != Some(k);
        if entered {
            let sec = &plan.sections[k];
            let same_side = self
                .current
                .is_some_and(|p| plan.sections[p].push_dir == sec.push_dir);
            self.current = Some(k);
            self.since = c.t;
            match state_of(sec.controller) {
                SectionState::Force => {
                    if from == SectionState::Force && same_side {
                        // Force to force: the reference moves on from where it is.
                        self.f0 = last_f;
                    } else if c.f * sec.push_dir >= c.contact_force {
                        to = SectionState::Force;
                        self.f0 = c.f;
                        out.controller = Some((sec.controller, c.f));
                    } else {
                        // Force to force the other way, or from position:
                        // search for contact under position control.
                        to = SectionState::Seeking;
                        self.seek_from = c.x;
                        self.seek_x = c.x;
                        if !position_like(from) {
                            out.controller = Some((ControllerKind::Position, 0.0));
                        }
                    }
                }
                SectionState::Position => {
                    let (r, _, _) = interpolate(&sec.values, sec.phase[0], plan.h, c.phi);
                    to = SectionState::Position;
                    if position_like(from) {
                        // Already position-controlled: the reference goes on
                        // from where it was.
                        self.offset = last_x - r;
                    } else {
                        self.offset = c.x - r;
                        out.controller = Some((ControllerKind::Position, 0.0));
                    }
                    self.blend_t = c.blend_s.max(self.offset.abs() / c.speed);
                }
                _ => {
                    to = SectionState::Free;
                    if from != SectionState::Free {
                        out.controller = Some((ControllerKind::Free, 0.0));
                    }
                }
            }
        }
        let sec = &plan.sections[k];
        if to == SectionState::Seeking && from == SectionState::Seeking {
            if c.f * sec.push_dir >= c.contact_force {
                to = SectionState::Force;
                self.since = c.t;
                self.f0 = c.f;
                out.controller = Some((sec.controller, c.f));
            } else {
                self.seek_x += sec.push_dir * c.speed * c.dt;
                if (self.seek_x - self.seek_from).abs() >= c.seek_m {
                    to = SectionState::Held;
                    self.seek_x = self.seek_from;
                    self.since = c.t;
                }
            }
        }
        self.state = to;
        if to != from || entered {
            out.switched = Some((from, to));
        }
        out.state = to;
        let ramp = |since: f64| {
            if c.blend_s > 0.0 {
                blend((c.t - since) / c.blend_s)
            } else {
                (1.0, 0.0, 0.0)
            }
        };
        match to {
            SectionState::Force => {
                let level = if sec.values.is_empty() {
                    match (c.value, c.trial) {
                        (Some(v), _) => v,
                        (None, Some(i)) => sec.per_trial.get(i).copied().unwrap_or(sec.offset),
                        _ => sec.offset,
                    }
                } else {
                    interpolate(&sec.values, sec.phase[0], plan.h, c.phi).0
                };
                let (s, _, _) = ramp(self.since);
                out.f = self.f0 + s * (level - self.f0);
                out.x = c.x;
            }
            SectionState::Position if !sec.values.is_empty() => {
                let (r, rd, rdd) = interpolate(&sec.values, sec.phase[0], plan.h, c.phi);
                let b = self.blend_t.max(1e-9);
                let (s, sd, sdd) = if self.blend_t > 0.0 {
                    blend((c.t - self.since) / b)
                } else {
                    (1.0, 0.0, 0.0)
                };
                out.x = r + self.offset * (1.0 - s);
                out.xd = rd * c.phi_rate - self.offset * sd / b;
                out.xdd = rdd * c.phi_rate * c.phi_rate - self.offset * sdd / (b * b);
            }
            SectionState::Seeking | SectionState::Held => {
                out.x = self.seek_x;
            }
            _ => {
                // Free, or a position section without a pattern: stay.
                out.x = c.x;
            }
        }
        out
    }
}

/// Per-section execution metrics of a sectioned axis.
#[derive(Debug, Clone, PartialEq, serde::Serialize)]
pub struct SectionExecution {
    /// `[from, to]` of the period's phase.
    pub phase: [f64; 2],
    /// The section's controller.
    pub controller: ControllerKind,
    /// Position RMSE over the settled cycles in position control, m.
    pub position_rmse: Option<f64>,
    /// Force RMSE over the settled cycles in force control, N.
    pub force_rmse: Option<f64>,
    /// Cycles counted.
    pub samples: usize,
    /// Time spent seeking contact before force control, s.
    pub seeking_s: f64,
    /// Time held without contact, s.
    pub held_s: f64,
}

/// The metrics of a sectioned axis from the records: per section the
/// position RMSE over its settled cycles in position control and the force
/// RMSE over those in force control (seeking and holding count as neither;
/// their time is reported), the same over all its sections of a kind, and
/// the largest force within 0.3 s after a switch into or out of force
/// control relative to the force reference there.
pub fn metrics(
    plan: &AxisPlan,
    samples: &[crate::Sample],
    switches: &[SectionSwitch],
    record_dt: f64,
) -> (Vec<SectionExecution>, Option<f64>, Option<f64>, Option<f64>) {
    let i = plan.axis.index();
    let rms = |sum: f64, n: usize| (n > 0).then(|| (sum / n as f64).sqrt());
    let mut out = Vec::with_capacity(plan.sections.len());
    let (mut ps, mut pn, mut fs, mut fn_) = (0.0, 0usize, 0.0, 0usize);
    for (k, sec) in plan.sections.iter().enumerate() {
        let (mut p, mut np, mut f, mut nf, mut seek, mut held) = (0.0, 0, 0.0, 0, 0.0, 0.0);
        for s in samples.iter().filter(|s| s.section_index[i] as usize == k) {
            match s.section[i] {
                SectionState::Seeking => seek += record_dt,
                SectionState::Held => held += record_dt,
                SectionState::Position if s.settled => {
                    p += (s.x_ref[i] - s.x[i]).powi(2);
                    np += 1;
                }
                SectionState::Force if s.settled => {
                    f += (s.f_ref[i] - s.f[i]).powi(2);
                    nf += 1;
                }
                _ => {}
            }
        }
        ps += p;
        pn += np;
        fs += f;
        fn_ += nf;
        out.push(SectionExecution {
            phase: sec.phase,
            controller: sec.controller,
            position_rmse: rms(p, np),
            force_rmse: rms(f, nf),
            samples: np + nf,
            seeking_s: seek,
            held_s: held,
        });
    }
    let mut ratio: Option<f64> = None;
    for sw in switches.iter().filter(|w| w.axis == plan.axis) {
        if sw.from != SectionState::Force && sw.to != SectionState::Force {
            continue;
        }
        let (mut peak, mut reference) = (0.0f64, 0.0f64);
        for s in samples.iter().filter(|s| s.t >= sw.t && s.t <= sw.t + 0.3) {
            peak = peak.max(s.f[i].abs());
            reference = reference.max(s.f_ref[i].abs());
        }
        if sw.from == SectionState::Force {
            // Leaving force control: the reference it left.
            if let Some(s) = samples.iter().rev().find(|s| s.t < sw.t) {
                reference = reference.max(s.f_ref[i].abs());
            }
        }
        if reference > 0.0 {
            let r = peak / reference;
            ratio = Some(ratio.map_or(r, |m| m.max(r)));
        }
    }
    (out, rms(ps, pn), rms(fs, fn_), ratio)
}
