//! Stage 3, **execute** (`duration_s`): the primitives run at the control
//! rate, their playback speed ramping up over `start_ramp_s`
//! (σ = s³(10 − 15 s + 6 s²): the primitive's time advances by σ dt,
//! ẋ_d = σ y′, ẍ_d = σ² y″ + σ̇ y′), so a periodic pattern starts from
//! rest; a discrete pattern restarts when it ends. The force-offset axes
//! follow the schedule. Sectioned axes ([`crate::sections`]) switch their
//! controller at the section boundaries of every period.

use taskframe_core::control::Controller;
use taskframe_core::pipeline::Analysis;
use taskframe_core::{Axis, Error, Result};

use crate::events::EventLog;
use crate::reference::{follow, min_jerk, restart, Around, AxisRef, Targets};
use crate::sections::{self, AxisPlan, AxisRun, AxisSchedule, SectionState, SectionSwitch};
use crate::RunParams;

/// True when the execution is done `local` s into the stage (`eps`: half
/// a period of tolerance).
pub(crate) fn done(local: f64, eps: f64, duration: f64) -> bool {
    local + eps >= duration
}

/// The playback speed σ and its rate σ̇ `te` s into execution, with
/// `start_ramp_s` (σ at least 10⁻³, so a primitive always advances).
pub(crate) fn playback(te: f64, start_ramp_s: f64) -> (f64, f64) {
    if te < start_ramp_s {
        let u = te / start_ramp_s;
        (
            min_jerk(u).max(1e-3),
            30.0 * u * u * (1.0 - u) * (1.0 - u) / start_ramp_s,
        )
    } else {
        (1.0, 0.0)
    }
}

/// The targets `te` s into execution: every pattern stepped by
/// `step_dt · warp` (restarted when a discrete one ended), the offsets at
/// `te` (allocation-free).
pub(crate) fn targets(
    refs: &mut [(Axis, AxisRef)],
    te: f64,
    step_dt: f64,
    (warp, warp_rate): (f64, f64),
    around: &Around,
    tg: &mut Targets,
) -> Result<()> {
    let (mut y, mut yd, mut ydd) = ([0.0f64; 1], [0.0f64; 1], [0.0f64; 1]);
    for (axis, r) in refs.iter_mut() {
        if let AxisRef::Pattern {
            runner,
            start,
            periodic,
            duration,
            ..
        } = r
        {
            if !*periodic && runner.time() >= *duration {
                restart(runner.as_mut(), *start, *duration)?;
            }
            runner
                .step(step_dt * warp, &mut y, &mut yd, &mut ydd)
                .map_err(|e| Error::caused("primitive", e))?;
            ydd[0] = warp * warp * ydd[0] + warp_rate * yd[0];
            yd[0] *= warp;
        }
        follow(tg, *axis, r, (y[0], yd[0], ydd[0]), 1.0, te, around);
    }
    Ok(())
}

/// The sectioned axes during execution: their plans, runs, schedules, the
/// period clock and the switches (preallocated).
pub(crate) struct Sections {
    /// The sectioned axes (empty without sections).
    pub plans: Vec<AxisPlan>,
    runs: Vec<AxisRun>,
    schedules: Vec<AxisSchedule>,
    /// The period of the section clock, s.
    period: f64,
    /// The clock: warped playback time since the start of execution.
    tau: f64,
    last_x: [f64; 6],
    last_f: [f64; 6],
    /// Every switch, in time order (at most `capacity`).
    pub switches: Vec<SectionSwitch>,
    /// Room reserved for switches (and as many events).
    pub capacity: usize,
}

impl Sections {
    /// The sections of `analysis.strategy` for a run of `duration` s
    /// following `schedule`; an error when the controller cannot switch
    /// single axes or the period is not positive.
    pub(crate) fn new<const N: usize>(
        analysis: &Analysis,
        controller: &dyn Controller<N>,
        schedule: &[(f64, Axis, f64)],
        schedule_from: &[String],
        params: &RunParams,
        duration: f64,
    ) -> Result<Sections> {
        let plans = sections::plan(&analysis.strategy);
        let period = analysis.phase.mean_duration * params.time_scale;
        if !plans.is_empty() {
            let mut probe = dyn_clone::clone_box(controller);
            if !probe.switch_axis(0, taskframe_core::strategy::ControllerKind::Position, 0.0) {
                return Err(crate::ExecError::SectionsNeedAxisSwitching.into());
            }
            if !(period.is_finite() && period > 0.0) {
                return Err(crate::ExecError::SectionsPeriod { period }.into());
            }
        }
        let schedules: Vec<AxisSchedule> = plans
            .iter()
            .map(|p| {
                schedule
                    .iter()
                    .zip(schedule_from)
                    .filter(|((_, a, _), _)| *a == p.axis)
                    .map(|((at, _, v), from)| match from.strip_prefix("trial ") {
                        Some(name) => {
                            let short = std::path::Path::new(name)
                                .file_name()
                                .and_then(|s| s.to_str())
                                .unwrap_or(name);
                            let k = analysis
                                .phase
                                .trials
                                .iter()
                                .position(|n| n == name || n == short);
                            (*at, None, k)
                        }
                        None if from == "number in the recipe" => (*at, Some(*v), None),
                        None => (*at, None, None),
                    })
                    .collect()
            })
            .collect();
        let runs = vec![AxisRun::new(); plans.len()];
        let capacity = if plans.is_empty() {
            0
        } else {
            let periods = (duration / period).ceil().min(1e6) as usize + 2;
            let per_period: usize = plans.iter().map(|p| 3 * p.sections.len()).sum();
            (periods * per_period + 16).min(1_000_000)
        };
        Ok(Sections {
            plans,
            runs,
            schedules,
            period,
            tau: 0.0,
            last_x: [0.0; 6],
            last_f: [0.0; 6],
            switches: Vec::with_capacity(capacity),
            capacity,
        })
    }

    /// One execute cycle of the sectioned axes (allocation-free): advances
    /// the clock, writes their targets over `tg`, switches their
    /// controllers, records switches; per axis its state, section index
    /// and whether it is position-controlled now.
    #[allow(clippy::too_many_arguments)]
    pub(crate) fn step<const N: usize>(
        &mut self,
        cycle: &SectionCycle,
        params: &RunParams,
        tg: &mut Targets,
        ctl: &mut dyn Controller<N>,
        events: &mut EventLog,
        state: &mut [SectionState; 6],
        index: &mut [u8; 6],
        position_now: &mut [bool; 6],
    ) {
        let SectionCycle {
            t,
            te,
            step_dt,
            warp,
            x_now,
            wrench,
        } = *cycle;
        self.tau += step_dt * warp;
        let phi = (self.tau / self.period).rem_euclid(1.0);
        for ((plan, run), sched) in self
            .plans
            .iter()
            .zip(self.runs.iter_mut())
            .zip(&self.schedules)
        {
            let i = plan.axis.index();
            let (mut value, mut trial) = (None, None);
            for (at, v, k) in sched {
                if *at <= te + 1e-12 {
                    value = *v;
                    trial = *k;
                }
            }
            let c = sections::Cycle {
                t,
                dt: step_dt,
                phi,
                phi_rate: warp / self.period,
                x: x_now[i],
                f: wrench[i],
                value,
                trial,
                blend_s: params.section_blend_s,
                seek_m: params.section_seek_m,
                speed: params.approach_speed,
                contact_force: params.contact_force,
            };
            let o = run.step(plan, &c, self.last_x[i], self.last_f[i]);
            tg.x[i] = o.x;
            tg.xd[i] = o.xd;
            tg.xdd[i] = o.xdd;
            tg.f[i] = o.f;
            self.last_x[i] = o.x;
            self.last_f[i] = o.f;
            if let Some((kind, preset)) = o.controller {
                ctl.switch_axis(i, kind, preset);
            }
            if let Some((from, to)) = o.switched {
                let event = events.push_indexed(t, sections::switch_text(from, to));
                if self.switches.len() < self.switches.capacity() {
                    self.switches.push(SectionSwitch {
                        t,
                        axis: plan.axis,
                        phase: phi,
                        from,
                        to,
                        section: run.current.unwrap_or(0),
                        force: wrench[i],
                        event,
                    });
                }
            }
            state[i] = o.state;
            index[i] = run.current.map_or(u8::MAX, |k| k.min(254) as u8);
            position_now[i] = matches!(
                o.state,
                SectionState::Position | SectionState::Seeking | SectionState::Held
            );
        }
    }
}

/// What a section step takes of the cycle.
#[derive(Debug, Clone, Copy)]
pub(crate) struct SectionCycle<'a> {
    /// Run time, s.
    pub t: f64,
    /// Execution time, s.
    pub te: f64,
    /// The robot time the cycle spans, s.
    pub step_dt: f64,
    /// Playback speed σ.
    pub warp: f64,
    /// Measured pose coordinates.
    pub x_now: &'a [f64; 6],
    /// Measured wrench.
    pub wrench: &'a nalgebra::Vector6<f64>,
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn playback_ramps_from_rest_to_full_speed() {
        assert_eq!(playback(0.0, 0.5), (1e-3, 0.0));
        let (s, rate) = playback(0.25, 0.5);
        assert_eq!(s, 0.5);
        // σ̇ = 30 u²(1 − u)² / T at u = ½: 30/16/0.5.
        assert!((rate - 3.75).abs() < 1e-12, "{rate}");
        assert_eq!(playback(0.5, 0.5), (1.0, 0.0));
        assert_eq!(playback(3.0, 0.0), (1.0, 0.0), "no ramp");
        // The rate is the derivative of σ.
        let h = 1e-6;
        let num = (playback(0.1 + h, 0.5).0 - playback(0.1 - h, 0.5).0) / (2.0 * h);
        assert!((num - playback(0.1, 0.5).1).abs() < 1e-6);
    }

    #[test]
    fn execution_ends_after_its_duration() {
        assert!(!done(11.998, 0.0005, 12.0));
        assert!(done(11.9995, 0.0005, 12.0));
    }
}
