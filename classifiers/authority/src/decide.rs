//! Conditions 1, 2, 3 and free for one axis (method.md §3, Fig. 2 of
//! Peternel 2017).

use std::collections::BTreeMap;

use taskframe_core::error::Result;
use taskframe_core::phase::PhaseVariable;
use taskframe_core::plugin::DynamicsSignals;
use taskframe_core::strategy::{AxisDecision, Condition, ControllerKind, Metric, Reference};
use taskframe_core::{Axis, Error, PhaseSet};

use crate::numeric::{derivative_into, mean, range, ratio, show};
use crate::{Peternel2017, UnresolvedConflict};

/// Largest magnitude accepted in the phase set: keeps every sum, square and
/// range of the derivation finite (so ∞ − ∞ cannot make a NaN).
const MAX_MAGNITUDE: f64 = 1e100;

fn err(message: String) -> Error {
    Error::stage("derivation", message)
}

/// Checks the parts of the phase set the derivation reads: consistent
/// lengths, a positive finite mean duration, finite values (|v| ≤ 1e100),
/// σ ≥ 0, finite activations.
pub(crate) fn check_phase(phase: &PhaseSet) -> Result<()> {
    let n = phase.points();
    if n < 2 {
        return Err(err(format!(
            "the phase set has {n} phase point(s); at least 2 are needed for time derivatives"
        )));
    }
    let trials = phase.trials.len();
    if trials == 0 {
        return Err(err("the phase set has no trials".into()));
    }
    if phase.segments.len() != trials || phase.trial_activation.len() != trials {
        return Err(err(format!(
            "the phase set is inconsistent: {trials} trials, {} segment lists, {} activations",
            phase.segments.len(),
            phase.trial_activation.len()
        )));
    }
    if !(phase.mean_duration.is_finite() && phase.mean_duration > 0.0) {
        return Err(err(format!(
            "mean segment duration {} s: expected a finite duration > 0",
            phase.mean_duration
        )));
    }
    for (name, a) in phase.trials.iter().zip(&phase.trial_activation) {
        if let Some(a) = a {
            if !(a.is_finite() && a.abs() <= MAX_MAGNITUDE) {
                return Err(err(format!(
                    "trial `{name}`: mean activation {a} is not a finite number"
                )));
            }
        }
    }
    for axis in Peternel2017::axes(phase) {
        for name in [axis.motion(), axis.force()] {
            let v = phase.var(name).expect("axes() checked presence");
            check_variable(name, v, n, trials)?;
        }
    }
    Ok(())
}

fn check_variable(name: &str, v: &PhaseVariable, n: usize, trials: usize) -> Result<()> {
    if v.mu.len() != n || v.sigma.len() != n {
        return Err(err(format!(
            "variable `{name}`: μ has {} and σ {} points; the phase grid has {n}",
            v.mu.len(),
            v.sigma.len()
        )));
    }
    if v.trial_mu.len() != trials || v.trial_mu.iter().any(|t| t.len() != n) {
        return Err(err(format!(
            "variable `{name}`: per-trial means must be {trials} rows of {n} points"
        )));
    }
    let bad = |x: &f64| !(x.is_finite() && x.abs() <= MAX_MAGNITUDE);
    let rows = std::iter::once(&v.mu)
        .chain(std::iter::once(&v.sigma))
        .chain(v.trial_mu.iter());
    for row in rows {
        if let Some(j) = row.iter().position(bad) {
            return Err(err(format!(
                "variable `{name}`: value {} at phase index {j} is not a finite number of magnitude ≤ 1e100",
                row[j]
            )));
        }
    }
    if let Some(j) = v.sigma.iter().position(|s| *s < 0.0) {
        return Err(err(format!(
            "variable `{name}`: σ = {} < 0 at phase index {j}",
            v.sigma[j]
        )));
    }
    Ok(())
}

fn unit(axis: Axis) -> &'static str {
    if axis.is_translational() {
        "N"
    } else {
        "N·m"
    }
}

fn cmp(m: &Metric) -> &'static str {
    match (m.test, m.holds()) {
        (taskframe_core::strategy::Test::Above, true) => ">",
        (taskframe_core::strategy::Test::Above, false) => "≤",
        (taskframe_core::strategy::Test::Below, true) => "<",
        (taskframe_core::strategy::Test::Below, false) => "≥",
    }
}

fn said(name: &str, m: &Metric) -> String {
    format!(
        "{name} = {} {} {}",
        show(m.value),
        cmp(m),
        show(m.threshold)
    )
}

/// The decision for one axis; the phase set has been checked.
pub(crate) fn decide(d: &Peternel2017, phase: &PhaseSet, axis: Axis) -> Result<AxisDecision> {
    let p = &d.params;
    let missing = |v: &str| {
        err(format!(
            "axis {axis}: variable `{v}` is not in the phase set"
        ))
    };
    let xv = phase
        .var(axis.motion())
        .ok_or_else(|| missing(axis.motion()))?;
    let fv = phase
        .var(axis.force())
        .ok_or_else(|| missing(axis.force()))?;

    // Condition 1, eqs. (2)–(3).
    let offset = mean(&fv.mu);
    let mean_sigma_f = mean(&fv.sigma);
    let range_f = range(&fv.mu);
    let f1 = ratio(offset.abs(), mean_sigma_f);
    let f2 = ratio(f1, range_f);
    // Condition 2, eqs. (4)–(5), w computed as range / mean σ.
    let w_x = ratio(range(&xv.mu), mean(&xv.sigma));
    let w_f = ratio(range_f, mean_sigma_f);

    let m_f1 = Metric::above(f1, p.f_th1);
    let m_f2 = Metric::above(f2, p.f_th2);
    let m_wx = Metric::above(w_x, p.w_th);
    let m_wf = Metric::above(w_f, p.w_th);
    let mut metrics = BTreeMap::new();
    metrics.insert("f1".to_string(), m_f1);
    metrics.insert("f2".to_string(), m_f2);
    metrics.insert("w_pos".to_string(), m_wx);
    metrics.insert("w_force".to_string(), m_wf);

    // Condition 3, eqs. (7)–(10): every model's residuals, for every axis.
    let n = xv.mu.len();
    let dt = phase.mean_duration / (n - 1) as f64;
    let mut xd = vec![0.0; n];
    let mut xdd = vec![0.0; n];
    derivative_into(&xv.mu, dt, &mut xd);
    derivative_into(&xd, dt, &mut xdd);
    let signals = DynamicsSignals {
        x: &xv.mu,
        xd: &xd,
        xdd: &xdd,
        force: &fv.mu,
        duration: phase.mean_duration,
    };
    let mut residuals: Vec<(String, Metric)> = Vec::new();
    for m in &d.models {
        for (name, q) in m.model.residuals(&signals) {
            if !(q.is_finite() && q >= 0.0) {
                return Err(err(format!(
                    "dynamics model `{}` returned {name} = {q} on axis {axis}; residuals must be finite and ≥ 0",
                    m.name
                )));
            }
            let metric = Metric::below(q, p.q_th);
            if metrics.insert(name.clone(), metric).is_some() {
                return Err(err(format!(
                    "dynamics model `{}` returned the metric name `{name}` twice (or one the derivation uses)",
                    m.name
                )));
            }
            residuals.push((name, metric));
        }
    }

    let position = || Reference::Pattern {
        variable: axis.motion().to_string(),
        values: xv.mu.clone(),
        duration_s: phase.mean_duration,
    };
    let force = || Reference::Pattern {
        variable: axis.force().to_string(),
        values: fv.mu.clone(),
        duration_s: phase.mean_duration,
    };
    let u = unit(axis);

    if m_f1.holds() && m_f2.holds() {
        let per_trial: Vec<f64> = fv.trial_mu.iter().map(|t| mean(t)).collect();
        let empty: Vec<&str> = phase
            .trials
            .iter()
            .zip(&phase.segments)
            .filter(|(_, s)| s.is_empty())
            .map(|(t, _)| t.as_str())
            .collect();
        let shown: Vec<String> = per_trial.iter().map(|v| show(*v)).collect();
        let mut reason = format!(
            "condition 1 holds: the force offset {} {u} is consistent ({}) and dominates its pattern ({}), so the axis controls a constant force (per trial: {} {u})",
            show(offset),
            said("f1", &m_f1),
            said("f2", &m_f2),
            shown.join(", ")
        );
        if !empty.is_empty() {
            reason.push_str(&format!(
                "; trial(s) {} have no segments, their per-trial value is 0",
                empty.join(", ")
            ));
        }
        reason.push('.');
        return Ok(AxisDecision {
            controller: ControllerKind::ForceOffset,
            decided_by: Condition::Condition1,
            metrics,
            explained_by: None,
            reference: Reference::Offset { offset, per_trial },
            reason,
        });
    }

    let c1 = format!(
        "condition 1 fails ({}, {})",
        said("f1", &m_f1),
        said("f2", &m_f2)
    );
    let (controller, decided_by, explained_by, reference, reason) = match (m_wx.holds(), m_wf.holds())
    {
        (true, false) => (
            ControllerKind::Position,
            Condition::Condition2,
            None,
            position(),
            format!(
                "{c1}; condition 2: the position pattern is consistent ({}) and the force is not ({}), so the axis tracks the position pattern.",
                said("w_pos", &m_wx),
                said("w_force", &m_wf)
            ),
        ),
        (false, true) => (
            ControllerKind::Force,
            Condition::Condition2,
            None,
            force(),
            format!(
                "{c1}; condition 2: the force pattern is consistent ({}) and the position is not ({}), so the axis tracks the force pattern.",
                said("w_force", &m_wf),
                said("w_pos", &m_wx)
            ),
        ),
        (false, false) => (
            ControllerKind::Free,
            Condition::Condition2,
            None,
            Reference::None,
            format!(
                "{c1}; condition 2: neither the position ({}) nor the force ({}) is consistent, so the axis is left free.",
                said("w_pos", &m_wx),
                said("w_force", &m_wf)
            ),
        ),
        (true, true) => {
            let conflict = format!(
                "{c1}; condition 2 finds a conflict (w_pos = {} and w_force = {} both > {})",
                show(w_x),
                show(w_f),
                show(p.w_th)
            );
            // The best explanation: the smallest residual below q_th.
            let best = residuals
                .iter()
                .filter(|(_, m)| m.holds())
                .min_by(|a, b| a.1.value.total_cmp(&b.1.value));
            match best {
                Some((name, m)) => (
                    ControllerKind::Position,
                    Condition::Condition3,
                    Some(name.clone()),
                    position(),
                    format!(
                        "{conflict}; condition 3: {}, so the force is a side effect of the motion and the axis tracks the position pattern.",
                        said(name, m)
                    ),
                ),
                None => {
                    let smallest = residuals
                        .iter()
                        .min_by(|a, b| a.1.value.total_cmp(&b.1.value))
                        .map(|(n, m)| format!(" (smallest {n} = {})", show(m.value)))
                        .unwrap_or_default();
                    let (controller, reference, what) = match p.unresolved_conflict {
                        UnresolvedConflict::Free => {
                            (ControllerKind::Free, Reference::None, "left free")
                        }
                        UnresolvedConflict::Position => {
                            (ControllerKind::Position, position(), "given position control")
                        }
                        UnresolvedConflict::Force => {
                            (ControllerKind::Force, force(), "given force control")
                        }
                    };
                    (
                        controller,
                        Condition::Condition3,
                        None,
                        reference,
                        format!(
                            "{conflict}; condition 3: no dynamics residual is below {}{smallest}, so the conflict is unresolved and the axis is {what} (unresolved_conflict = \"{}\").",
                            show(p.q_th),
                            controller_word(p.unresolved_conflict)
                        ),
                    )
                }
            }
        }
    };
    Ok(AxisDecision {
        controller,
        decided_by,
        metrics,
        explained_by,
        reference,
        reason,
    })
}

fn controller_word(u: UnresolvedConflict) -> &'static str {
    match u {
        UnresolvedConflict::Free => "free",
        UnresolvedConflict::Position => "position",
        UnresolvedConflict::Force => "force",
    }
}
