//! Stage 1, **approach** (`approach_s`, `approach_speed`, `contact_force`,
//! `contact_timeout_s`): position axes move from the start pose to the
//! primitives' start values along a minimum-jerk path; every force axis is
//! position-controlled and its target advances at `approach_speed` in the
//! direction of its force reference until the measured force reaches
//! `contact_force`. The stage ends when the path is done and every force
//! axis is in contact, or fails after `contact_timeout_s` more.

use nalgebra::Vector6;
use taskframe_core::strategy::{ControllerKind, Reference, Strategy};
use taskframe_core::{Axis, Error};

use crate::reference::{min_jerk, AxisRef, Targets};
use crate::schedule::offset_at;
use crate::RunParams;

/// The strategy of the approach: every force axis position-controlled.
pub(crate) fn approach_strategy(strategy: &Strategy) -> Strategy {
    let mut s = strategy.clone();
    for d in s.axes.values_mut() {
        if matches!(
            d.controller,
            ControllerKind::Force | ControllerKind::ForceOffset
        ) {
            d.controller = ControllerKind::Position;
        }
    }
    s
}

/// How the approach ended this cycle.
#[derive(Debug, Clone, Copy, PartialEq, Eq)]
pub(crate) enum ApproachEnd {
    /// The path is done and every force axis touches (or there is none).
    Contact,
    /// No contact within `contact_timeout_s` after the path.
    Timeout,
}

/// The approach of one run.
#[derive(Debug, Clone)]
pub(crate) struct Approach {
    /// The force and force-offset axes (strategy order).
    pub force_axes: Vec<Axis>,
    /// Where the path starts (the start pose's coordinates).
    pub x_start: [f64; 6],
    /// Where it ends: the position primitives' start values, else the
    /// start pose.
    pub x_goal: [f64; 6],
    /// Per force axis the direction toward contact (±1, the sign of its
    /// force reference).
    pub push_dir: [f64; 6],
    /// The moving targets of the force axes.
    x_force: [f64; 6],
}

impl Approach {
    /// An approach from `x_start` to `x_goal`, the `force_axes` advancing
    /// along `push_dir`.
    pub(crate) fn new(
        force_axes: Vec<Axis>,
        x_start: [f64; 6],
        x_goal: [f64; 6],
        push_dir: [f64; 6],
    ) -> Approach {
        Approach {
            force_axes,
            x_start,
            x_goal,
            push_dir,
            x_force: x_start,
        }
    }

    /// The approach of `strategy` from `x_start`: goals from the position
    /// patterns' start values, directions from the force references (a
    /// pattern's mean, an offset's value at the start of execution).
    pub(crate) fn plan(
        strategy: &Strategy,
        refs: &[(Axis, AxisRef)],
        schedule: &[(f64, Axis, f64)],
        x_start: [f64; 6],
    ) -> Approach {
        let force_axes: Vec<Axis> = strategy
            .axes
            .iter()
            .filter(|(_, d)| {
                matches!(
                    d.controller,
                    ControllerKind::Force | ControllerKind::ForceOffset
                )
            })
            .map(|(a, _)| *a)
            .collect();
        let mut x_goal = x_start;
        for (axis, r) in refs {
            if let AxisRef::Pattern {
                start,
                force: false,
                ..
            } = r
            {
                x_goal[axis.index()] = *start;
            }
        }
        let mut push_dir = [0.0f64; 6];
        for a in &force_axes {
            let i = a.index();
            let v = match &refs[i].1 {
                AxisRef::Offset => offset_at(schedule, *a, 0.0),
                _ => match &strategy.axes[a].reference {
                    Reference::Pattern { values, .. } => {
                        values.iter().sum::<f64>() / values.len().max(1) as f64
                    }
                    _ => 0.0,
                },
            };
            push_dir[i] = if v < 0.0 { -1.0 } else { 1.0 };
        }
        Approach::new(force_axes, x_start, x_goal, push_dir)
    }

    /// True when every force axis measures at least `contact_force` in its
    /// direction (or there is none).
    pub(crate) fn touching(&self, wrench: &Vector6<f64>, contact_force: f64) -> bool {
        self.force_axes.is_empty()
            || self.force_axes.iter().all(|a| {
                let i = a.index();
                wrench[i] * self.push_dir[i] >= contact_force
            })
    }

    /// Whether the approach ends at run time `t` (`eps`: the tolerance on
    /// the boundaries, half a period).
    pub(crate) fn end(
        &self,
        t: f64,
        eps: f64,
        wrench: &Vector6<f64>,
        params: &RunParams,
    ) -> Option<ApproachEnd> {
        let contact = self.touching(wrench, params.contact_force);
        if t + eps >= params.approach_s && contact {
            return Some(ApproachEnd::Contact);
        }
        if t + eps >= params.approach_s + params.contact_timeout_s {
            return Some(ApproachEnd::Timeout);
        }
        None
    }

    /// The error of an approach that found no contact.
    pub(crate) fn timeout_error(&self, params: &RunParams) -> Error {
        let axes: Vec<&str> = self.force_axes.iter().map(|a| a.name()).collect();
        crate::ExecError::NoContact {
            axes: axes.join(", "),
            timeout_s: params.contact_timeout_s,
            speed: params.approach_speed,
        }
        .into()
    }

    /// The targets `local` s into the approach; a force axis short of
    /// contact advances by `approach_speed · step_dt` (allocation-free).
    pub(crate) fn targets(
        &mut self,
        local: f64,
        step_dt: f64,
        wrench: &Vector6<f64>,
        params: &RunParams,
        tg: &mut Targets,
    ) {
        for axis in Axis::ALL {
            let i = axis.index();
            let s = min_jerk(local / params.approach_s);
            tg.x[i] = self.x_start[i] + s * (self.x_goal[i] - self.x_start[i]);
            tg.xd[i] = 0.0;
            tg.xdd[i] = 0.0;
            tg.f[i] = 0.0;
            if self.force_axes.contains(&axis) {
                // Advance toward contact until the force is there.
                if wrench[i] * self.push_dir[i] < params.contact_force {
                    self.x_force[i] += self.push_dir[i] * params.approach_speed * step_dt;
                }
                tg.x[i] = self.x_force[i];
                tg.xd[i] = 0.0;
            }
        }
    }
}

#[cfg(test)]
mod tests {
    use super::*;

    /// A stub backend: the tool follows its target exactly one cycle late,
    /// and presses on a plane at `z = surface` with stiffness `k` (N/m).
    struct Stub {
        z: f64,
        surface: f64,
        k: f64,
    }

    impl Stub {
        fn wrench(&self) -> Vector6<f64> {
            let mut w = Vector6::zeros();
            // The force the tool exerts on the environment, pressing down:
            // negative z.
            w[2] = self.k * (self.z - self.surface).min(0.0);
            w
        }
    }

    fn down(x_goal_x: f64) -> Approach {
        let mut dir = [0.0; 6];
        dir[2] = -1.0;
        let mut goal = [0.0; 6];
        goal[0] = x_goal_x;
        Approach::new(vec![Axis::Z], [0.0; 6], goal, dir)
    }

    /// Runs the approach on the stub; `(end, t, z)` when it ended.
    fn run(a: &mut Approach, stub: &mut Stub, p: &RunParams) -> (ApproachEnd, f64, Targets) {
        let dt = 0.001;
        let mut tg = Targets::default();
        for k in 0.. {
            let t = k as f64 * dt;
            let w = stub.wrench();
            if let Some(end) = a.end(t, 0.5 * dt, &w, p) {
                return (end, t, tg);
            }
            a.targets(t, dt, &w, p, &mut tg);
            stub.z = tg.x[2];
        }
        unreachable!()
    }

    #[test]
    fn the_approach_stops_at_contact_within_the_expected_distance() {
        let p = RunParams::default(); // 2 s path, 0.02 m/s, 2 N, 10 s timeout
        let mut stub = Stub {
            z: 0.0,
            surface: -0.05,
            k: 5000.0,
        };
        let mut a = down(0.1);
        let (end, t, mut tg) = run(&mut a, &mut stub, &p);
        assert_eq!(end, ApproachEnd::Contact);
        // 5 cm at 2 cm/s, plus 2 N / 5000 N/m of press-in, plus a cycle.
        let expected_t = (0.05 + 2.0 / 5000.0) / 0.02;
        assert!((t - expected_t).abs() <= 0.002, "contact at {t} s");
        // The target stopped at most one step past the force threshold.
        let press = stub.surface - tg.x[2];
        assert!(press >= 2.0 / 5000.0 - 1e-9, "{press}");
        assert!(press <= 2.0 / 5000.0 + 0.02 * 0.001 + 1e-9, "{press}");
        // The position axis finished its minimum-jerk path at rest.
        assert_eq!(tg.x[0], 0.1);
        assert_eq!(tg.xd, [0.0; 6]);
        // At contact the target no longer advances.
        let before = tg.x[2];
        a.targets(t, 0.001, &stub.wrench(), &p, &mut tg);
        assert_eq!(tg.x[2], before);
    }

    #[test]
    fn contact_before_the_path_ends_waits_for_the_path() {
        let p = RunParams::default();
        let mut stub = Stub {
            z: 0.0,
            surface: -0.001,
            k: 5000.0,
        };
        let (end, t, tg) = run(&mut down(0.1), &mut stub, &p);
        assert_eq!(end, ApproachEnd::Contact);
        assert!((t - (p.approach_s - 0.0005)).abs() < 0.001, "{t}");
        assert!((tg.x[0] - 0.1).abs() < 1e-6, "{}", tg.x[0]);
    }

    #[test]
    fn a_surface_out_of_reach_times_out() {
        let p = RunParams {
            contact_timeout_s: 1.0,
            ..RunParams::default()
        };
        let mut stub = Stub {
            z: 0.0,
            surface: -1.0,
            k: 5000.0,
        };
        let mut a = down(0.0);
        let (end, t, tg) = run(&mut a, &mut stub, &p);
        assert_eq!(end, ApproachEnd::Timeout);
        assert!((t - 3.0).abs() < 0.001, "{t}");
        // Advanced 3 s at 0.02 m/s.
        assert!((tg.x[2] + 0.06).abs() < 0.0001, "{}", tg.x[2]);
        let e = a.timeout_error(&p).to_string();
        assert!(e.contains("no contact on force axis z within 1 s"), "{e}");
    }
}
