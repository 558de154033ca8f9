//! The JSON report of `analyze` (recipe.md) and its readable table.
//!
//! Infinite metrics are written as the strings `"inf"` / `"-inf"`; NaN is
//! never written (it cannot reach a strategy, and is written as `null` if a
//! bug ever let it through).

use serde_json::{json, Map, Value};

use crate::axis::Axis;
use crate::pipeline::Analysis;
use crate::strategy::{AxisDecision, ControllerKind, Reference, RobustRange};

/// A JSON number, with ±∞ as `"inf"` / `"-inf"`.
pub fn num(v: f64) -> Value {
    if v.is_finite() {
        json!(v)
    } else if v == f64::INFINITY {
        json!("inf")
    } else if v == f64::NEG_INFINITY {
        json!("-inf")
    } else {
        Value::Null
    }
}

fn nums(v: &[f64]) -> Value {
    Value::Array(v.iter().map(|x| num(*x)).collect())
}

/// The JSON object of one axis: controller, decided_by, every metric flat,
/// thresholds, margins, reference.
pub fn axis_json(d: &AxisDecision) -> Value {
    let mut m = Map::new();
    decision_fields(
        &mut m,
        d.controller,
        d.decided_by,
        &d.metrics,
        d.explained_by.as_deref(),
        &d.reference,
        &d.reason,
    );
    if !d.robust_range.is_empty() {
        let r: Map<String, Value> = d
            .robust_range
            .iter()
            .map(|(k, r)| (k.clone(), json!([num(r.lo), num(r.hi)])))
            .collect();
        m.insert("robust_range".into(), Value::Object(r));
    }
    if !d.sections.is_empty() {
        m.insert(
            "sections".into(),
            Value::Array(d.sections.iter().map(section_json).collect()),
        );
    }
    Value::Object(m)
}

/// The JSON object of one section (issue #18): `phase` `[from, to]`, the
/// grid `index` `[i, j]`, then the same fields as an axis (controller,
/// decided_by, metrics flat, margins, thresholds, explained_by, reference,
/// reason).
pub fn section_json(x: &crate::strategy::Section) -> Value {
    let mut m = Map::new();
    m.insert("phase".into(), json!([num(x.phase[0]), num(x.phase[1])]));
    m.insert("index".into(), json!(x.index));
    decision_fields(
        &mut m,
        x.controller,
        x.decided_by,
        &x.metrics,
        x.explained_by.as_deref(),
        &x.reference,
        &x.reason,
    );
    Value::Object(m)
}

/// The fields an axis and a section share, in this order: controller,
/// decided_by, every metric flat, margins, thresholds, explained_by,
/// reference, reason.
fn decision_fields(
    m: &mut Map<String, Value>,
    controller: crate::strategy::ControllerKind,
    decided_by: crate::strategy::Condition,
    metrics: &std::collections::BTreeMap<String, crate::strategy::Metric>,
    explained_by: Option<&str>,
    reference: &crate::strategy::Reference,
    reason: &str,
) {
    m.insert("controller".into(), json!(controller.as_str()));
    m.insert("decided_by".into(), json!(decided_by.as_str()));
    let mut margins = Map::new();
    let mut thresholds = Map::new();
    for (k, metric) in metrics {
        m.insert(k.clone(), num(metric.value));
        margins.insert(k.clone(), num(metric.margin));
        thresholds.insert(k.clone(), num(metric.threshold));
    }
    m.insert("margins".into(), Value::Object(margins));
    m.insert("thresholds".into(), Value::Object(thresholds));
    m.insert(
        "explained_by".into(),
        explained_by.map_or(Value::Null, |s| json!(s)),
    );
    m.insert("reference".into(), reference_json(reference));
    m.insert("reason".into(), json!(reason));
}

/// The readable line of an axis' sections (`sections: [0, 0.52]
/// force_offset (condition1) | [0.52, 1] position (condition2)`), or
/// `None` without sections.
pub fn sections_line(d: &AxisDecision) -> Option<String> {
    if d.sections.is_empty() {
        return None;
    }
    let parts: Vec<String> = d
        .sections
        .iter()
        .map(|x| {
            let what = match &x.reference {
                Reference::Offset { offset, .. } => format!(" {}", fmt_num(*offset)),
                _ => String::new(),
            };
            format!(
                "[{}, {}] {}{what} ({})",
                fmt_num(x.phase[0]),
                fmt_num(x.phase[1]),
                x.controller.as_str(),
                x.decided_by.as_str()
            )
        })
        .collect();
    Some(format!("sections: {}", parts.join(" | ")))
}

/// The order of the thresholds in the text: the derivation's (f_th1,
/// f_th2, w_th, q_th, s_th), then any other by name.
fn threshold_order(k: &str) -> (usize, &str) {
    let known = ["f_th1", "f_th2", "w_th", "q_th", "s_th"];
    (known.iter().position(|n| *n == k).unwrap_or(known.len()), k)
}

/// `[lo, hi)` with the ends' closedness.
fn interval(r: &RobustRange) -> String {
    format!(
        "{}{}, {}{}",
        if r.lo_closed { "[" } else { "(" },
        fmt_num(r.lo),
        fmt_num(r.hi),
        if r.hi_closed { "]" } else { ")" }
    )
}

/// The readable line of an axis' threshold ranges and its nearest flip
/// (`z would become free if f_th1 ≥ 3.840`), nearest relative to each
/// threshold's recipe value; `s_th` (the stiffness coupling, the same on
/// every axis) is left to [`coupling_line`]. `None` without ranges.
pub fn robust_line(axis: Axis, d: &AxisDecision) -> Option<String> {
    let mut own: Vec<(&String, &RobustRange)> = d
        .robust_range
        .iter()
        .filter(|(k, _)| k.as_str() != "s_th")
        .collect();
    if own.is_empty() {
        return None;
    }
    own.sort_by_key(|(k, _)| threshold_order(k));
    let ranges: Vec<String> = own
        .iter()
        .map(|(k, r)| format!("{k} {}", interval(r)))
        .collect();
    let rel = |r: &RobustRange, b: f64| (b - r.value).abs() / r.value.abs().max(f64::MIN_POSITIVE);
    let nearest = own
        .iter()
        .filter_map(|(k, r)| r.nearest_flip().map(|f| (k, r, f)))
        .min_by(|a, b| rel(a.1, a.2 .0).total_cmp(&rel(b.1, b.2 .0)));
    let flip = match nearest {
        Some((k, r, (b, op, to))) => format!(
            "nearest flip: {} would become {to} if {k} {op} {} (recipe {})",
            axis.name(),
            fmt_num(b),
            fmt_num(r.value)
        ),
        None => "no threshold alone changes it".into(),
    };
    Some(format!("robust: {}; {flip}", ranges.join("  ")))
}

/// The readable line of the `s_th` range of the stiffness coupling (from
/// any axis; it is the same on all), or `None` without one.
pub fn coupling_line(a: &Analysis) -> Option<String> {
    let r = a
        .strategy
        .axes
        .values()
        .find_map(|d| d.robust_range.get("s_th"))?;
    let flip = match r.nearest_flip() {
        Some((b, op, to)) => format!("it would become {to} if s_th {op} {}", fmt_num(b)),
        None => "no s_th changes it".into(),
    };
    Some(format!(
        "robust: s_th {} (recipe {}); {flip}",
        interval(r),
        fmt_num(r.value)
    ))
}

/// The JSON of a reference.
pub fn reference_json(r: &Reference) -> Value {
    match r {
        Reference::Offset { offset, per_trial } => json!({
            "kind": "offset",
            "offset": num(*offset),
            "per_trial": nums(per_trial),
        }),
        Reference::Pattern {
            variable,
            values,
            duration_s,
        } => {
            let (lo, hi) = values
                .iter()
                .fold((f64::INFINITY, f64::NEG_INFINITY), |(a, b), v| {
                    (a.min(*v), b.max(*v))
                });
            let mean = values.iter().sum::<f64>() / values.len().max(1) as f64;
            json!({
                "kind": "pattern",
                "variable": variable,
                "duration_s": num(*duration_s),
                "mean": num(mean),
                "range": num(hi - lo),
                "values": nums(values),
            })
        }
        Reference::None => json!({ "kind": "none" }),
    }
}

/// The whole `analyze --json` document.
pub fn analysis_json(a: &Analysis) -> Value {
    let mut segments = Map::new();
    for (name, segs) in a.phase.trials.iter().zip(&a.phase.segments) {
        segments.insert(
            name.clone(),
            Value::Array(
                segs.iter()
                    .map(|s| json!([num(s.start), num(s.end)]))
                    .collect(),
            ),
        );
    }
    let mut axes = Map::new();
    for (axis, d) in &a.strategy.axes {
        axes.insert(axis.name().to_string(), axis_json(d));
    }
    let st = &a.strategy.stiffness;
    let mut candidates = Map::new();
    for (axis, s) in &st.candidates {
        candidates.insert(axis.name().to_string(), num(*s));
    }
    let per_trial: Vec<Value> = st
        .per_trial
        .iter()
        .map(|t| {
            json!({
                "trial": t.trial,
                "force_reference": t.force_reference.map_or(Value::Null, num),
                "k": nums(&t.k),
            })
        })
        .collect();
    json!({
        "recipe": a.recipe_name,
        "segments": Value::Object(segments),
        "phase": {
            "points": a.phase.points(),
            "segment_count": a.phase.segment_count(),
            "mean_duration_s": num(a.phase.mean_duration),
        },
        "axes": Value::Object(axes),
        "segmentation": a.segmentation.to_json(),
        "task_frames": Value::Object(
            a.task_frames
                .iter()
                .map(|f| (f.trial.clone(), f.to_json()))
                .collect(),
        ),
        "preprocessing": Value::Object(
            a.preprocessing
                .iter()
                .map(|p| (p.trial.clone(), p.to_json()))
                .collect(),
        ),
        "warnings": crate::warning::warnings_json(&a.all_warnings()),
        "stiffness": {
            "coupled": st.coupled,
            "variable": st.variable.map_or(Value::Null, |v| json!(v.name())),
            "s": st.s.map_or(Value::Null, num),
            "s_th": num(st.s_th),
            "candidates": Value::Object(candidates),
            "k_const": nums(&st.k_const),
            "k_k": nums(&st.k_k),
            "per_trial": per_trial,
            "reason": st.reason,
        },
    })
}

/// A number for people: `inf`, 3 decimals, or 3 significant digits in
/// exponent form for very large or small magnitudes.
pub fn fmt_num(v: f64) -> String {
    if v.is_infinite() {
        if v > 0.0 {
            "inf".into()
        } else {
            "-inf".into()
        }
    } else if v != 0.0 && (v.abs() >= 1e4 || v.abs() < 1e-3) {
        format!("{v:.3e}")
    } else {
        format!("{v:.3}")
    }
}

/// The readable table printed by `analyze` without `--json`.
pub fn analysis_table(a: &Analysis) -> String {
    use std::fmt::Write as _;
    let mut s = String::new();
    let _ = writeln!(s, "recipe: {}", a.recipe_name);
    let _ = writeln!(
        s,
        "segments: {} over {} trial(s), {} phase points, mean duration {:.3} s",
        a.phase.segment_count(),
        a.phase.trials.len(),
        a.phase.points(),
        a.phase.mean_duration
    );
    for (name, segs) in a.phase.trials.iter().zip(&a.phase.segments) {
        let _ = writeln!(s, "  {name}: {} segments", segs.len());
    }
    let _ = writeln!(s);
    let _ = writeln!(
        s,
        "{:<5} {:<13} {:<11} metrics (value [margin]; margin > 0: test holds)",
        "axis", "controller", "decided by"
    );
    for (axis, d) in &a.strategy.axes {
        let metrics: Vec<String> = d
            .metrics
            .iter()
            .map(|(k, m)| format!("{k}={} [{}]", fmt_num(m.value), fmt_num(m.margin)))
            .collect();
        let _ = writeln!(
            s,
            "{:<5} {:<13} {:<11} {}",
            axis.name(),
            d.controller.as_str(),
            d.decided_by.as_str(),
            metrics.join("  ")
        );
        match &d.reference {
            Reference::Offset { offset, per_trial } => {
                let pt: Vec<String> = per_trial.iter().map(|v| fmt_num(*v)).collect();
                let _ = writeln!(
                    s,
                    "      reference: offset {} (per trial: {})",
                    fmt_num(*offset),
                    pt.join(", ")
                );
            }
            Reference::Pattern {
                variable,
                duration_s,
                ..
            } => {
                let _ = writeln!(
                    s,
                    "      reference: pattern of {variable} over {:.3} s",
                    duration_s
                );
            }
            Reference::None => {}
        }
        let _ = writeln!(s, "      {}", d.reason);
        if let Some(line) = robust_line(*axis, d) {
            let _ = writeln!(s, "      {line}");
        }
        if let Some(line) = sections_line(d) {
            let _ = writeln!(s, "      {line}");
        }
    }
    let st = &a.strategy.stiffness;
    let _ = writeln!(s);
    if st.coupled {
        let v = st.variable.map_or("?", Axis::name);
        let _ = writeln!(
            s,
            "stiffness: coupled to f{v} (s = {}), K = K_const + k_K |F_{v}| on position axes",
            st.s.map_or("-".into(), fmt_num)
        );
    } else {
        let _ = writeln!(s, "stiffness: constant K = K_const");
    }
    let _ = writeln!(s, "  {}", st.reason);
    if let Some(line) = coupling_line(a) {
        let _ = writeln!(s, "  {line}");
    }
    let pos: Vec<Axis> = a
        .strategy
        .axes
        .iter()
        .filter(|(_, d)| d.controller == ControllerKind::Position)
        .map(|(a, _)| *a)
        .collect();
    for t in &st.per_trial {
        let ks: Vec<String> = pos
            .iter()
            .map(|ax| format!("K_{}={:.1}", ax.name(), t.k[ax.index()]))
            .collect();
        let _ = writeln!(
            s,
            "  {}: force reference {}  {}",
            t.trial,
            t.force_reference.map_or("-".into(), fmt_num),
            ks.join(" ")
        );
    }
    s.push_str(&frames_table(a));
    s
}

/// The text lines of the task frames, the preprocessing and the warnings
/// (empty where there is nothing to say: a recipe without `[task_frame]`,
/// trials taken as they came, no warning).
pub fn frames_table(a: &Analysis) -> String {
    use std::fmt::Write as _;
    let mut s = String::new();
    if !a.task_frames.is_empty() {
        let _ = writeln!(s, "\ntask frames (recording → task, p_T = R p_W + t):");
        for f in &a.task_frames {
            let r = f.transform.rotation;
            let p = f.transform.translation;
            let _ = write!(
                s,
                "  {}: {} R = [{}, {}, {}, {}] ({:.2}°), t = [{}, {}, {}] m",
                f.trial,
                f.plugin,
                fmt_num(r[0]),
                fmt_num(r[1]),
                fmt_num(r[2]),
                fmt_num(r[3]),
                f.transform.angle_deg(),
                fmt_num(p[0]),
                fmt_num(p[1]),
                fmt_num(p[2]),
            );
            if let Some(c) = &f.confidence {
                let _ = write!(
                    s,
                    "; force vs plane normal {:.2}°, {:.0} % in contact, planarity {}",
                    c.normal_angle_deg,
                    100.0 * c.contact_fraction,
                    fmt_num(c.planarity)
                );
                if let Some(t) = c.tool_axis_angle_deg {
                    let _ = write!(s, ", tool axis {t:.1}°");
                }
            }
            let _ = writeln!(s);
        }
    }
    let touched: Vec<&crate::frame::Preprocessing> = a
        .preprocessing
        .iter()
        .filter(|p| {
            p.force_frame != "task"
                || p.bias.is_some()
                || p.transform.is_some()
                || !p.rotations.is_empty()
                || p.task_frame
                    .is_some_and(|t| t != crate::frame::Transform::IDENTITY)
        })
        .collect();
    if !touched.is_empty() {
        let _ = writeln!(s, "\npreprocessing:");
        for p in touched {
            let _ = write!(s, "  {}: force in the {} frame", p.trial, p.force_frame);
            if let Some(b) = &p.bias {
                let v: Vec<String> = b.values.iter().map(|v| fmt_num(*v)).collect();
                let _ = write!(s, "; bias [{}] subtracted ({}", v.join(", "), b.method);
                if let Some([t0, t1]) = b.window {
                    let _ = write!(s, " [{}, {}] s", fmt_num(t0), fmt_num(t1));
                }
                let _ = write!(s, ")");
            }
            if let Some(t) = &p.transform {
                let _ = write!(s, "; [transform] {:.2}°", t.angle_deg());
            }
            for d in &p.dropped {
                let _ = write!(
                    s,
                    "; {} {} samples unused ({})",
                    d.samples, d.stream, d.reason
                );
            }
            if p.dropped.is_empty() {
                let _ = write!(s, "; no sample unused");
            }
            let _ = writeln!(s);
            for r in &p.rotations {
                let _ = writeln!(s, "      {r}");
            }
        }
    }
    let w = a.all_warnings();
    if !w.is_empty() {
        let _ = writeln!(s, "\nwarnings:");
        for x in &w {
            let _ = writeln!(s, "  {}", x.line());
        }
    }
    s
}
