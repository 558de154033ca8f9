//! Threshold sensitivity (issue #18): per axis and per threshold, the
//! largest interval around the recipe's value over which the axis'
//! controller stays the same, the other thresholds fixed; for `s_th`, the
//! interval over which the stiffness coupling stays the same.
//!
//! The decision of method.md §3 compares each threshold only with metrics
//! (`f1 > f_th1`, `f2 > f_th2`, `w_pos > w_th` and `w_force > w_th`, every
//! dynamics residual `q < q_th`, with `offset_check = "dynamics"` also every
//! offset-fit residual `q < q_th`), so as a function of one threshold it is
//! piecewise constant with its breakpoints at exactly those metric values.
//! [`range_of`] evaluates [`controller`] once per cell between consecutive
//! breakpoints (at a point that is exactly inside the cell) and merges the
//! cells around the recipe's value that give the same controller: exact,
//! no sampling. For `s_th` the coupling of eq. (11) is `1/s_th ≤ s ≤ s_th`
//! for the candidate with the smallest `max(s, 1/s)`, so its only
//! breakpoint is that ratio ([`coupling_range`]).

use std::collections::BTreeMap;

use taskframe_core::strategy::{ControllerKind, RobustRange};
use taskframe_core::Axis;

use crate::{OffsetCheck, Peternel2017Params, UnresolvedConflict};

/// The thresholds whose ranges are computed per axis, in report order.
pub const THRESHOLDS: [&str; 5] = ["f_th1", "f_th2", "w_th", "q_th", "s_th"];

/// The metrics one axis' decision compares with the thresholds.
#[derive(Debug, Clone, Default, PartialEq)]
pub struct Inputs {
    /// `f1` of eq. (2).
    pub f1: f64,
    /// `f2` of eq. (3).
    pub f2: f64,
    /// `w_pos` of eq. (5).
    pub w_pos: f64,
    /// `w_force` of eq. (5).
    pub w_force: f64,
    /// `|mean μ_F|`, compared with `f_min` (where `f_min > 0`).
    pub offset: f64,
    /// The dynamics models' residuals (`q_k`, `q_b`, `q_m`, …).
    pub residuals: Vec<f64>,
    /// The offset fits' residuals (used with `offset_check = "dynamics"`).
    pub fits: Vec<f64>,
}

/// The four per-axis thresholds of a decision.
#[derive(Debug, Clone, Copy, PartialEq)]
pub struct Thresholds {
    /// Condition 1, eq. (2).
    pub f_th1: f64,
    /// Condition 1, eq. (3).
    pub f_th2: f64,
    /// Condition 2, eq. (6).
    pub w_th: f64,
    /// Condition 3, eqs. (8)–(10).
    pub q_th: f64,
}

impl Thresholds {
    /// The recipe's thresholds.
    pub fn of(p: &Peternel2017Params) -> Thresholds {
        Thresholds {
            f_th1: p.f_th1,
            f_th2: p.f_th2,
            w_th: p.w_th,
            q_th: p.q_th,
        }
    }

    fn get(&self, name: &str) -> f64 {
        match name {
            "f_th1" => self.f_th1,
            "f_th2" => self.f_th2,
            "w_th" => self.w_th,
            _ => self.q_th,
        }
    }

    fn with(mut self, name: &str, v: f64) -> Thresholds {
        match name {
            "f_th1" => self.f_th1 = v,
            "f_th2" => self.f_th2 = v,
            "w_th" => self.w_th = v,
            _ => self.q_th = v,
        }
        self
    }
}

/// The controller of method.md §3 from the metrics alone (the same rules
/// as the derivation: condition 1 with the `f_min` floor and the offset
/// check, condition 2, condition 3 and `unresolved_conflict`).
pub fn controller(x: &Inputs, t: &Thresholds, p: &Peternel2017Params) -> ControllerKind {
    let wx = x.w_pos > t.w_th;
    let explained = |qs: &[f64]| qs.iter().any(|q| *q < t.q_th);
    if x.f1 > t.f_th1 && x.f2 > t.f_th2 && (p.f_min <= 0.0 || x.offset > p.f_min) {
        if p.offset_check == OffsetCheck::Dynamics && wx && explained(&x.fits) {
            return ControllerKind::Position;
        }
        return ControllerKind::ForceOffset;
    }
    match (wx, x.w_force > t.w_th) {
        (true, false) => ControllerKind::Position,
        (false, true) => ControllerKind::Force,
        (false, false) => ControllerKind::Free,
        (true, true) if explained(&x.residuals) => ControllerKind::Position,
        (true, true) => match p.unresolved_conflict {
            UnresolvedConflict::Free => ControllerKind::Free,
            UnresolvedConflict::Position => ControllerKind::Position,
            UnresolvedConflict::Force => ControllerKind::Force,
        },
    }
}

/// The metric values threshold `name` is compared with, and whether the
/// test is `metric > threshold` (true) or `metric < threshold`.
fn breakpoints(x: &Inputs, name: &str, p: &Peternel2017Params) -> (Vec<f64>, bool) {
    match name {
        "f_th1" => (vec![x.f1], true),
        "f_th2" => (vec![x.f2], true),
        "w_th" => (vec![x.w_pos, x.w_force], true),
        _ => {
            let mut v = x.residuals.clone();
            if p.offset_check == OffsetCheck::Dynamics {
                v.extend(&x.fits);
            }
            (v, false)
        }
    }
}

/// The range of threshold `name` (`f_th1`, `f_th2`, `w_th` or `q_th`) over
/// which [`controller`] stays what it is at the recipe's thresholds.
///
/// Domain `[0, ∞)`. For a `>` test (`m > t`) a breakpoint `m` starts a cell
/// `[m, next)`; for a `<` test (`q < t`) it ends a cell `(prev, q]`. Each
/// cell is evaluated at its closed end (the unbounded cell at `2m + 1`).
pub fn range_of(x: &Inputs, p: &Peternel2017Params, name: &str) -> RobustRange {
    let t = Thresholds::of(p);
    let value = t.get(name);
    let (mut b, above) = breakpoints(x, name, p);
    // A `>` test with m ≤ 0 never holds and one with m = ∞ always does on
    // the domain; a `<` test with q = 0 flips between t = 0 and t > 0.
    b.retain(|m| m.is_finite() && if above { *m > 0.0 } else { *m >= 0.0 });
    b.sort_by(f64::total_cmp);
    b.dedup();
    let at = |v: f64| controller(x, &t.with(name, v), p);
    // Cells as (lo, hi, the point evaluated); for `>`: [0, b0), [b0, b1), …,
    // [b_last, ∞); for `<`: [0, b0], (b0, b1], …, (b_last, ∞).
    let mut cells: Vec<(f64, f64, f64)> = Vec::with_capacity(b.len() + 1);
    let mut lo = 0.0;
    for &m in &b {
        if above {
            cells.push((lo, m, lo));
        } else {
            cells.push((lo, m, m));
        }
        lo = m;
    }
    let last = if above { lo } else { 2.0 * lo + 1.0 };
    cells.push((lo, f64::INFINITY, last));
    let k = cells
        .iter()
        .enumerate()
        .position(|(i, c)| {
            if above {
                c.0 <= value && value < c.1
            } else {
                (c.0 < value || i == 0) && value <= c.1
            }
        })
        .unwrap_or(cells.len() - 1);
    let decisions: Vec<ControllerKind> = cells.iter().map(|c| at(c.2)).collect();
    let here = decisions[k];
    let mut i = k;
    while i > 0 && decisions[i - 1] == here {
        i -= 1;
    }
    let mut j = k;
    while j + 1 < cells.len() && decisions[j + 1] == here {
        j += 1;
    }
    let (lo, hi) = (cells[i].0, cells[j].1);
    RobustRange {
        value,
        lo,
        // `>`: [lo, hi); `<`: (lo, hi] — except the domain's end 0, which
        // always belongs to the first cell.
        lo_closed: above || i == 0,
        hi,
        hi_closed: !above && hi.is_finite(),
        below: (i > 0).then(|| decisions[i - 1].as_str().to_string()),
        above: (j + 1 < cells.len()).then(|| decisions[j + 1].as_str().to_string()),
    }
}

/// The four per-axis ranges (`f_th1`, `f_th2`, `w_th`, `q_th`).
pub fn axis_ranges(x: &Inputs, p: &Peternel2017Params) -> BTreeMap<String, RobustRange> {
    THRESHOLDS[..4]
        .iter()
        .map(|n| (n.to_string(), range_of(x, p, n)))
        .collect()
}

/// The coupling decision as a word: `coupled to fz` or `not coupled`.
pub fn coupling_word(variable: Option<Axis>) -> String {
    match variable {
        Some(a) => format!("coupled to {}", a.force()),
        None => "not coupled".into(),
    }
}

/// The range of `s_th` (domain `[1, ∞)`) over which the stiffness coupling
/// of eq. (11) stays the same: coupled, to the same axis, or not coupled.
///
/// With `r_a = max(s_a, 1/s_a)` of every candidate, candidate `a`
/// qualifies when `s_th ≥ r_a`, and the chosen one (closest to 1 in
/// `|ln s|`) is always the qualifying one with the smallest `r`; so the
/// coupling is "none" for `s_th < r_min` and the axis of `r_min` above.
/// The breakpoint is the smallest float `s_th` that passes the derivation's
/// own test (`1/s_th ≤ s` in floating point for `s < 1`).
pub fn coupling_range(
    candidates: &BTreeMap<Axis, f64>,
    s_th: f64,
    chosen: Option<Axis>,
) -> RobustRange {
    let passes = |s: f64, th: f64| 1.0 / th <= s && s <= th;
    // The first minimum in axis order, as the derivation's `min_by`.
    let best = candidates
        .iter()
        .filter(|(_, s)| s.is_finite() && **s > 0.0)
        .map(|(a, s)| (*a, *s, s.max(1.0 / s)))
        .min_by(|a, b| a.2.total_cmp(&b.2));
    let Some((axis, s, r)) = best.filter(|b| b.2.is_finite()) else {
        return RobustRange {
            value: s_th,
            lo: 1.0,
            lo_closed: true,
            hi: f64::INFINITY,
            hi_closed: false,
            below: None,
            above: None,
        };
    };
    // The smallest float th ≥ 1 with passes(s, th).
    let mut b = r.max(1.0);
    while b > 1.0 && passes(s, next_down(b)) {
        b = next_down(b);
    }
    while !passes(s, b) {
        b = next_up(b);
    }
    let word = coupling_word(Some(axis));
    if chosen.is_some() {
        RobustRange {
            value: s_th,
            lo: b,
            lo_closed: true,
            hi: f64::INFINITY,
            hi_closed: false,
            below: (b > 1.0).then(|| coupling_word(None)),
            above: None,
        }
    } else {
        RobustRange {
            value: s_th,
            lo: 1.0,
            lo_closed: true,
            hi: b,
            hi_closed: false,
            below: None,
            above: Some(word),
        }
    }
}

fn next_up(x: f64) -> f64 {
    f64::from_bits(x.to_bits() + 1)
}

fn next_down(x: f64) -> f64 {
    f64::from_bits(x.to_bits() - 1)
}

#[cfg(test)]
mod tests {
    use super::*;

    fn inputs() -> Inputs {
        Inputs {
            f1: 3.84,
            f2: 0.5,
            w_pos: 2.0,
            w_force: 8.0,
            offset: 10.0,
            residuals: vec![0.9, 0.2, 0.6],
            fits: vec![0.05],
        }
    }

    #[test]
    fn force_offset_flips_at_f1_and_f2() {
        let p = Peternel2017Params::default();
        let x = inputs();
        let r = range_of(&x, &p, "f_th1");
        assert_eq!(
            (r.lo, r.hi, r.lo_closed, r.hi_closed),
            (0.0, 3.84, true, false)
        );
        // Above f1: condition 1 fails, w_force > 5 and w_pos ≤ 5 → force.
        assert_eq!((r.below, r.above.as_deref()), (None, Some("force")));
        let r = range_of(&x, &p, "f_th2");
        assert_eq!((r.lo, r.hi), (0.0, 0.5));
        // w_th and q_th do not matter while condition 1 holds.
        for n in ["w_th", "q_th"] {
            let r = range_of(&x, &p, n);
            assert_eq!(
                (r.lo, r.hi, r.below, r.above),
                (0.0, f64::INFINITY, None, None),
                "{n}"
            );
        }
    }

    #[test]
    fn conflict_cells_of_w_th_and_q_th() {
        // Condition 1 fails (f1 = 1 < 2); w_pos = 20, w_force = 8.
        let p = Peternel2017Params::default();
        let mut x = inputs();
        x.f1 = 1.0;
        x.w_pos = 20.0;
        // w_th = 5 < 8: conflict, q = 0.2 < 0.3 → position. Above 8: w_pos
        // alone → position too; above 20: free. Below nothing changes.
        let r = range_of(&x, &p, "w_th");
        assert_eq!(
            (r.lo, r.hi, r.lo_closed, r.hi_closed),
            (0.0, 20.0, true, false)
        );
        assert_eq!(r.above.as_deref(), Some("free"));
        // q_th: position for q_th > 0.2, the unresolved conflict (free) for
        // q_th ≤ 0.2.
        let r = range_of(&x, &p, "q_th");
        assert_eq!((r.lo, r.hi, r.lo_closed), (0.2, f64::INFINITY, false));
        assert_eq!(r.below.as_deref(), Some("free"));
        // unresolved_conflict = position: q_th does not matter at all.
        let pp = Peternel2017Params {
            unresolved_conflict: UnresolvedConflict::Position,
            ..p.clone()
        };
        let r = range_of(&x, &pp, "q_th");
        assert_eq!(
            (r.lo, r.hi, r.below, r.above),
            (0.0, f64::INFINITY, None, None)
        );
        // From a q_th below every residual: free on [0, 0.2].
        let pq = Peternel2017Params { q_th: 0.1, ..p };
        let r = range_of(&x, &pq, "q_th");
        assert_eq!(
            (r.lo, r.hi, r.lo_closed, r.hi_closed),
            (0.0, 0.2, true, true)
        );
        assert_eq!(r.above.as_deref(), Some("position"));
    }

    #[test]
    fn offset_check_and_f_min() {
        // Condition 1 holds and the motion is consistent; the offset fit
        // (0.05) explains it: position for w_th < 20 and q_th > 0.05.
        let p = Peternel2017Params {
            offset_check: OffsetCheck::Dynamics,
            ..Peternel2017Params::default()
        };
        let mut x = inputs();
        x.w_pos = 20.0;
        assert_eq!(
            controller(&x, &Thresholds::of(&p), &p),
            ControllerKind::Position
        );
        let r = range_of(&x, &p, "w_th");
        assert_eq!(
            (r.lo, r.hi, r.above.as_deref()),
            (0.0, 20.0, Some("force_offset"))
        );
        let r = range_of(&x, &p, "q_th");
        assert_eq!(
            (r.lo, r.hi, r.below.as_deref()),
            (0.05, f64::INFINITY, Some("force_offset"))
        );
        // f_min above the offset: condition 1 never holds, f_th1 is moot.
        let p = Peternel2017Params {
            f_min: 20.0,
            ..Peternel2017Params::default()
        };
        let r = range_of(&inputs(), &p, "f_th1");
        assert_eq!(
            (r.lo, r.hi, r.below, r.above),
            (0.0, f64::INFINITY, None, None)
        );
    }

    #[test]
    fn infinite_and_zero_metrics() {
        let p = Peternel2017Params::default();
        let x = Inputs {
            f1: f64::INFINITY,
            f2: f64::INFINITY,
            w_pos: 0.0,
            w_force: f64::INFINITY,
            ..Inputs::default()
        };
        for n in ["f_th1", "f_th2", "w_th", "q_th"] {
            let r = range_of(&x, &p, n);
            assert_eq!((r.lo, r.hi), (0.0, f64::INFINITY), "{n}");
        }
        // A residual of exactly 0 explains nothing at q_th = 0 only.
        let x = Inputs {
            w_pos: 9.0,
            w_force: 9.0,
            residuals: vec![0.0],
            ..Inputs::default()
        };
        let r = range_of(&x, &p, "q_th");
        assert_eq!(
            (r.lo, r.hi, r.lo_closed, r.below.as_deref()),
            (0.0, f64::INFINITY, false, Some("free"))
        );
    }

    #[test]
    fn coupling_band() {
        let mut c = BTreeMap::new();
        c.insert(Axis::Y, 3.0);
        c.insert(Axis::Z, 1.0 / 1.44);
        // Chosen z (|ln s| smaller): coupled for s_th ≥ 1.44.
        let r = coupling_range(&c, 2.0, Some(Axis::Z));
        assert!((r.lo - 1.44).abs() < 1e-12 && r.hi.is_infinite());
        assert!(1.0 / r.lo <= c[&Axis::Z] && 1.0 / next_down(r.lo) > c[&Axis::Z]);
        assert_eq!(r.below.as_deref(), Some("not coupled"));
        // s_th = 1.2: not coupled on [1, 1.44).
        let r = coupling_range(&c, 1.2, None);
        assert_eq!((r.lo, r.above.as_deref()), (1.0, Some("coupled to fz")));
        // s exactly 1: coupled on the whole domain.
        let one: BTreeMap<Axis, f64> = [(Axis::Z, 1.0)].into();
        let r = coupling_range(&one, 2.0, Some(Axis::Z));
        assert_eq!((r.lo, r.below), (1.0, None));
        // No candidates: s_th is moot.
        let r = coupling_range(&BTreeMap::new(), 2.0, None);
        assert_eq!((r.lo, r.hi, r.above), (1.0, f64::INFINITY, None));
    }
}
