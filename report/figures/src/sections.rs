//! Sections within the period (issue #18): the HTML band of every axis'
//! sections (one coloured block per section over phase 0 … 1, labelled
//! with its controller, deciding condition and reference), shown where
//! `[derivation] sections = true`.

use std::fmt::Write as _;

use std::collections::BTreeMap;
use taskframe_core::pipeline::Analysis;
use taskframe_core::report::fmt_num as fmt;

use taskframe_core::strategy::{AxisDecision, ControllerKind, Reference};
use taskframe_core::Axis;

use crate::escape;

/// The block colour of a controller.
fn colour(c: ControllerKind) -> &'static str {
    match c {
        ControllerKind::Position => "#8fb8e0",
        ControllerKind::ForceOffset => "#e0a070",
        ControllerKind::Force => "#e07a7a",
        ControllerKind::Free => "#d0d0d0",
    }
}

/// The HTML section "Sections within the period": per axis a band over
/// phase [0, 1] with one block per section (width = its share of the
/// period; hover for its reason), and a table of the sections' phase,
/// controller, condition and reference. Empty where no axis has sections.
pub fn html(a: &Analysis) -> String {
    band(&a.strategy.axes)
}

/// [`html`] of the axes' decisions.
fn band(axes: &BTreeMap<Axis, AxisDecision>) -> String {
    if axes.values().all(|d| d.sections.is_empty()) {
        return String::new();
    }
    let mut h = String::from(
        "<h2>Sections within the period</h2>\n<p>With <code>[derivation] sections = true</code> each axis' period is split where the evidence changes (docs/derivation.md, \"Sections within the period\"); each block is one section over phase 0 … 1 with its own decision on that slice. The axis' controller in the table above is the whole-period decision.</p>\n<style>.sb{display:flex;width:600px;height:22px;border:1px solid #999}.sb div{height:22px;font-size:11px;line-height:22px;overflow:hidden;text-align:center;border-right:1px solid #fff}</style>\n",
    );
    for (axis, d) in axes {
        if d.sections.is_empty() {
            continue;
        }
        let _ = writeln!(
            h,
            "<h3>axis {}: {} over the whole period</h3>\n<div class=\"sb\">",
            axis.name(),
            d.controller.as_str()
        );
        for x in &d.sections {
            let w = 100.0 * (x.phase[1] - x.phase[0]);
            let _ = writeln!(
                h,
                "<div style=\"width:{w:.2}%;background:{}\" title=\"{}\">{}</div>",
                colour(x.controller),
                escape(&x.reason),
                x.controller.as_str()
            );
        }
        h.push_str("</div>\n<table><tr><th>phase</th><th>controller</th><th>decided by</th><th>reference</th></tr>\n");
        for x in &d.sections {
            let reference = match &x.reference {
                Reference::Offset { offset, .. } => format!("offset {}", fmt(*offset)),
                Reference::Pattern {
                    variable,
                    duration_s,
                    ..
                } => format!("pattern of {variable} over {} s", fmt(*duration_s)),
                Reference::None => "none".into(),
            };
            let _ = writeln!(
                h,
                "<tr><td>[{}, {}]</td><td class=\"l\">{}</td><td class=\"l\">{}</td><td class=\"l\">{}</td></tr>",
                fmt(x.phase[0]),
                fmt(x.phase[1]),
                x.controller.as_str(),
                x.decided_by.as_str(),
                escape(&reference)
            );
        }
        h.push_str("</table>\n");
    }
    h
}

#[cfg(test)]
mod tests {
    use super::*;
    use taskframe_core::strategy::{Condition, Section};

    fn decision(sections: Vec<Section>) -> AxisDecision {
        AxisDecision {
            controller: ControllerKind::ForceOffset,
            decided_by: Condition::Condition1,
            metrics: BTreeMap::new(),
            explained_by: None,
            reference: Reference::None,
            reason: String::new(),
            robust_range: BTreeMap::new(),
            sections,
        }
    }

    fn section(i: usize, j: usize, controller: ControllerKind, reference: Reference) -> Section {
        Section {
            phase: [i as f64 / 99.0, j as f64 / 99.0],
            index: [i, j],
            controller,
            decided_by: Condition::Condition2,
            metrics: BTreeMap::new(),
            explained_by: None,
            reference,
            reason: "a <b> & c".into(),
        }
    }

    /// One block per section with its share of the period as width, the
    /// reason escaped in the tooltip, a table row per section; nothing
    /// without sections.
    #[test]
    fn band_per_axis_with_blocks_and_rows() {
        let mut axes = BTreeMap::new();
        axes.insert(Axis::X, decision(Vec::new()));
        assert_eq!(band(&axes), "");
        let z = decision(vec![
            section(
                0,
                48,
                ControllerKind::ForceOffset,
                Reference::Offset {
                    offset: -18.25,
                    per_trial: vec![],
                },
            ),
            section(
                48,
                99,
                ControllerKind::Position,
                Reference::Pattern {
                    variable: "z".into(),
                    values: vec![0.0; 52],
                    duration_s: 0.6,
                },
            ),
        ]);
        axes.insert(Axis::Z, z);
        let h = band(&axes);
        assert!(
            h.contains("<h3>axis z: force_offset over the whole period</h3>"),
            "{h}"
        );
        assert!(!h.contains("axis x"), "{h}");
        assert!(h.contains("width:48.48%;background:#e0a070"), "{h}");
        assert!(h.contains("width:51.52%;background:#8fb8e0"), "{h}");
        assert!(h.contains("title=\"a &lt;b&gt; &amp; c\""), "{h}");
        assert!(h.contains("<td>[0.000, 0.485]</td><td class=\"l\">force_offset</td><td class=\"l\">condition2</td><td class=\"l\">offset -18.250</td>"), "{h}");
        assert!(h.contains("pattern of z over 0.600 s"), "{h}");
    }
}
