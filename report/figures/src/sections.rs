//! Sections within the period (issue #18): the HTML band of every axis'
//! sections (one coloured block per section over phase 0 … 1, labelled
//! with its controller, deciding condition and reference), shown where
//! `[derivation] sections = true`.

use std::fmt::Write as _;

use taskframe_core::pipeline::Analysis;
use taskframe_core::report::fmt_num as fmt;
use taskframe_core::strategy::{ControllerKind, Reference};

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
    if a.strategy.axes.values().all(|d| d.sections.is_empty()) {
        return String::new();
    }
    let mut h = String::from(
        "<h2>Sections within the period</h2>\n<p>With <code>[derivation] sections = true</code> each axis' period is split where the evidence changes (docs/derivation.md, \"Sections within the period\"); each block is one section over phase 0 … 1 with its own decision on that slice. The axis' controller in the table above is the whole-period decision.</p>\n<style>.sb{display:flex;width:600px;height:22px;border:1px solid #999}.sb div{height:22px;font-size:11px;line-height:22px;overflow:hidden;text-align:center;border-right:1px solid #fff}</style>\n",
    );
    for (axis, d) in &a.strategy.axes {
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
