//! Sections within the period (issue #18; docs/derivation.md, "Sections
//! within the period"): with `[derivation] sections = true` each axis'
//! phase [0, 1] is split where the local evidence changes, and every
//! section gets its own decision (conditions 1–3 and free of method.md §3
//! applied to the phase slice alone).
//!
//! **What is measured.** A candidate section is a slice `[i, j]` of the
//! phase grid whose ends lie on a coarse grid of candidate boundaries (every
//! `section_step` of the period, and 0 and 1) and which is at least
//! `min_section` long. On the slice the derivation computes the same
//! metrics as over the whole period (f1, f2, w_pos, w_force, the dynamics
//! residuals, the offset fits) from the sliced μ, σ and per-trial means, and
//! decides it exactly as the whole period ([`crate::decide`]). Its
//! evidence is how robust that decision is: with `ρ` the factor by which
//! the nearest threshold (f_th1, f_th2, w_th, q_th) can be multiplied or
//! divided before the slice's controller flips (from the exact
//! [`crate::sensitivity`] ranges), the section's robustness is
//! `g = 1 − 1/ρ` ∈ [0, 1] (0 on a threshold, 1 where no threshold flips it).
//!
//! **How the change points are chosen.** Among all partitions of [0, 1]
//! into sections of candidate boundaries, each at least `min_section` long,
//! the exact optimum of
//!
//! `J = Σ_k len_k · g_k − section_penalty · (K − 1)`
//!
//! is found by dynamic programming over the candidate boundaries (optimal
//! partitioning, Jackson et al., IEEE SPL 12(2), 2005): `J` rewards
//! sections whose decision is clearly inside its thresholds, weighted by
//! their length, and charges each change point. A split therefore pays off
//! exactly where the pieces are decided more robustly than the whole, which
//! is where the evidence changes: a force offset that holds on the pressing
//! half and a consistent lift on the other half are each far inside their
//! thresholds, while the whole period mixes them. Neighbouring sections
//! with the same controller are then merged (and the merged slice decided
//! again) until every neighbour differs.

use taskframe_core::error::Result;
use taskframe_core::strategy::{AxisDecision, RobustRange, Section};
use taskframe_core::warning::Warning;
use taskframe_core::{Axis, Error, PhaseSet, Segment};

use crate::decide::{self, Motion};
use crate::numeric::show;
use crate::Peternel2017;

/// Robustness of a decision, `g = 1 − 1/ρ` ∈ [0, 1], where `ρ ≥ 1` is the
/// smallest factor by which one of the thresholds in `ranges` (f_th1,
/// f_th2, w_th, q_th; `s_th` is ignored, it concerns the coupling) can be
/// multiplied (`hi / value`) or divided (`value / lo`) before the
/// controller flips. An end without a flip (`below`/`above` is `None`) and
/// a threshold of 0 impose nothing; no range at all gives 1.
///
/// # Example
/// A decision that flips when f_th1 = 2 rises above 4 (`ρ = 2`) has `g = 0.5`.
pub fn robustness(ranges: &std::collections::BTreeMap<String, RobustRange>) -> f64 {
    let mut rho = f64::INFINITY;
    for (name, r) in ranges {
        if name == "s_th" || !(r.value > 0.0 && r.value.is_finite()) {
            continue;
        }
        if r.above.is_some() && r.hi.is_finite() {
            rho = rho.min(r.hi / r.value);
        }
        if r.below.is_some() && r.lo > 0.0 {
            rho = rho.min(r.value / r.lo);
        }
    }
    if rho.is_nan() || rho <= 1.0 {
        0.0
    } else if rho.is_infinite() {
        1.0
    } else {
        1.0 - 1.0 / rho
    }
}

/// The grid-dependent sizes of the search, from the recipe's fractions of
/// the period.
#[derive(Debug, Clone, Copy, PartialEq, Eq)]
pub struct Grid {
    /// Number of phase points N.
    pub points: usize,
    /// Minimum section length in phase intervals, `⌈min_section (N−1)⌉`.
    pub min_len: usize,
    /// Candidate-boundary spacing in phase intervals, `max(1, round(section_step (N−1)))`.
    pub step: usize,
}

impl Grid {
    /// The sizes for `points` phase points; an error (naming the key) when
    /// `min_section` spans fewer than 2 phase intervals.
    pub fn new(points: usize, min_section: f64, section_step: f64) -> Result<Grid> {
        let intervals = points.saturating_sub(1);
        let min_len = (min_section * intervals as f64 - 1e-9).ceil().max(0.0) as usize;
        if min_len < 2 {
            return Err(Error::stage(
                "derivation",
                format!(
                    "min_section = {} spans {} phase interval(s) of the {points}-point phase grid; a section needs at least 2 (raise min_section to ≥ {} or [phase] points)",
                    show(min_section),
                    show(min_section * intervals as f64),
                    show(2.0 / intervals.max(1) as f64)
                ),
            ));
        }
        let step = ((section_step * intervals as f64).round() as usize).max(1);
        Ok(Grid {
            points,
            min_len: min_len.min(intervals),
            step,
        })
    }

    /// The candidate boundaries: 0, step, 2·step, … below N−1, and N−1.
    pub fn candidates(&self) -> Vec<usize> {
        let last = self.points - 1;
        let mut c: Vec<usize> = (0..last).step_by(self.step).collect();
        c.push(last);
        c
    }
}

/// The exact optimal partition of the candidate boundaries `cand` (sorted,
/// first 0, last N−1): the boundaries `b_0 = 0 < b_1 < … < b_K = N−1`, a
/// subset of `cand`, with every `b_{k+1} − b_k ≥ min_len`, maximising
/// `Σ_k score(b_k, b_{k+1}) − penalty · (K − 1)`. `score(i, j)` is the
/// section's `len · g`; it is called once per admissible pair. Ties go to
/// fewer sections, then to the earlier boundary. A grid too short for
/// `min_len` gives the single section `[0, N−1]`.
pub fn optimal_partition(
    cand: &[usize],
    min_len: usize,
    penalty: f64,
    mut score: impl FnMut(usize, usize) -> Result<f64>,
) -> Result<Vec<usize>> {
    let m = cand.len();
    if m < 2 {
        return Ok(cand.to_vec());
    }
    // best[k]: the best objective of a partition of [0, cand[k]] (−∞ if
    // none), with its last boundary before k and its section count.
    let mut best = vec![f64::NEG_INFINITY; m];
    let mut prev = vec![usize::MAX; m];
    let mut count = vec![0usize; m];
    best[0] = 0.0;
    for k in 1..m {
        for i in 0..k {
            if best[i] == f64::NEG_INFINITY || cand[k] - cand[i] < min_len {
                continue;
            }
            let charge = if i == 0 { 0.0 } else { penalty };
            let v = best[i] + score(cand[i], cand[k])? - charge;
            let n = count[i] + 1;
            // Strictly better, or as good with fewer sections.
            let better = v > best[k] + 1e-12 || ((v - best[k]).abs() <= 1e-12 && n < count[k]);
            if better {
                best[k] = v;
                prev[k] = i;
                count[k] = n;
            }
        }
    }
    if best[m - 1] == f64::NEG_INFINITY {
        return Ok(vec![cand[0], cand[m - 1]]);
    }
    let mut out = vec![cand[m - 1]];
    let mut k = m - 1;
    while k > 0 {
        k = prev[k];
        out.push(cand[k]);
    }
    out.reverse();
    Ok(out)
}

/// The phase set restricted to the grid points `i ..= j`: the decided
/// axes' motion and force variables only (μ, σ and per-trial means; no
/// per-segment samples or EMG, which the decision does not read), the mean
/// duration scaled by the slice's share of the period, so the time step
/// between phase points is the whole period's.
pub(crate) fn slice(phase: &PhaseSet, axes: &[Axis], i: usize, j: usize) -> PhaseSet {
    let n = phase.points();
    let mut variables = std::collections::BTreeMap::new();
    for a in axes {
        for name in [a.motion(), a.force()] {
            if let Some(v) = phase.var(name) {
                variables.insert(
                    name.to_string(),
                    taskframe_core::phase::PhaseVariable {
                        mu: v.mu[i..=j].to_vec(),
                        sigma: v.sigma[i..=j].to_vec(),
                        trial_mu: v.trial_mu.iter().map(|t| t[i..=j].to_vec()).collect(),
                        samples: Vec::new(),
                    },
                );
            }
        }
    }
    PhaseSet {
        phase: phase.phase[i..=j].to_vec(),
        trials: phase.trials.clone(),
        // Read only for "has segments"; the warps are not needed.
        segments: phase
            .segments
            .iter()
            .map(|s| s.iter().map(|g| Segment::linear(g.start, g.end)).collect())
            .collect(),
        mean_duration: phase.mean_duration * (j - i) as f64 / (n - 1) as f64,
        variables,
        trial_activation: phase.trial_activation.clone(),
    }
}

/// One decided slice.
struct Decided {
    i: usize,
    j: usize,
    decision: AxisDecision,
    warning: Option<Warning>,
}

/// The sections of `axis` (the phase set is checked, `motion` holds the
/// whole period's derivatives of every axis) and the sections' warnings.
pub(crate) fn sections(
    d: &Peternel2017,
    phase: &PhaseSet,
    axis: Axis,
    motion: &[Motion],
) -> Result<(Vec<Section>, Vec<Warning>)> {
    let p = &d.params;
    let grid = Grid::new(phase.points(), p.min_section, p.section_step)?;
    let axes = Peternel2017::axes(phase);
    let n = phase.points();
    let decide_slice = |i: usize, j: usize| -> Result<Decided> {
        let sub = slice(phase, &axes, i, j);
        let m: Vec<Motion> = motion.iter().map(|m| m.slice(i, j)).collect();
        let (decision, warning) = decide::decide(d, &sub, axis, &m)?;
        Ok(Decided {
            i,
            j,
            decision,
            warning,
        })
    };
    let scale = (n - 1) as f64;
    let bounds = optimal_partition(
        &grid.candidates(),
        grid.min_len,
        p.section_penalty,
        |i, j| {
            let s = decide_slice(i, j)?;
            Ok((j - i) as f64 / scale * robustness(&s.decision.robust_range))
        },
    )?;
    let mut parts: Vec<Decided> = bounds
        .windows(2)
        .map(|w| decide_slice(w[0], w[1]))
        .collect::<Result<_>>()?;
    // Merge neighbours with the same controller, deciding the union again,
    // until every neighbour differs.
    loop {
        let k = parts
            .windows(2)
            .position(|w| w[0].decision.controller == w[1].decision.controller);
        let Some(k) = k else { break };
        let merged = decide_slice(parts[k].i, parts[k + 1].j)?;
        parts.splice(k..k + 2, [merged]);
    }
    let mut warnings = Vec::new();
    let sections = parts
        .into_iter()
        .map(|s| {
            let (from, to) = (s.i as f64 / scale, s.j as f64 / scale);
            let at = format!("phase [{}, {}]", show(from), show(to));
            if let Some(w) = s.warning {
                let mut w = w;
                w.message = format!("section {at}: {}", w.message);
                warnings.push(w);
            }
            let dd = s.decision;
            Section {
                phase: [from, to],
                index: [s.i, s.j],
                controller: dd.controller,
                decided_by: dd.decided_by,
                metrics: dd.metrics,
                explained_by: dd.explained_by,
                reference: dd.reference,
                reason: format!(
                    "{at} (robustness {}): {}",
                    show(robustness(&dd.robust_range)),
                    dd.reason
                ),
            }
        })
        .collect();
    Ok((sections, warnings))
}
