//! HTML sections of the report for the task frames, the preprocessing
//! record and the warnings (issue #13).

use std::fmt::Write as _;

use taskframe_core::pipeline::Analysis;
use taskframe_core::report::fmt_num as fmt;

use crate::escape;

/// The warnings (a list, each naming its trial and axis); empty without
/// warnings.
pub fn warnings(a: &Analysis) -> String {
    let w = a.all_warnings();
    if w.is_empty() {
        return String::new();
    }
    let mut h = String::from("<h2>Warnings</h2>\n<table><tr><th>kind</th><th>trial</th><th>axis</th><th>what was found</th></tr>\n");
    for x in &w {
        let _ = writeln!(
            h,
            "<tr><td class=\"l\">{}</td><td class=\"l\">{}</td><td class=\"l\">{}</td><td class=\"l\">{}</td></tr>",
            escape(&x.kind),
            escape(x.trial.as_deref().unwrap_or("")),
            escape(x.axis.as_deref().unwrap_or("")),
            escape(&x.message)
        );
    }
    h.push_str("</table>\n");
    h
}

/// The task frame of each trial and what was done to its data.
pub fn frames(a: &Analysis) -> String {
    let mut h = String::new();
    if !a.task_frames.is_empty() {
        h.push_str("<h2>Task frames</h2>\n<p>Recording → task: p_T = R p_W + t, R as a unit quaternion [w, x, y, z] (the convention of <code>[transform]</code>).</p>\n<table><tr><th>trial</th><th>plugin</th><th>R [w, x, y, z]</th><th>angle, °</th><th>t, m</th><th>force vs plane normal, °</th><th>tool axis, °</th><th>in contact</th><th>planarity</th></tr>\n");
        for f in &a.task_frames {
            let r = f.transform.rotation;
            let t = f.transform.translation;
            let c = f.confidence;
            let _ = writeln!(
                h,
                "<tr><td class=\"l\">{}</td><td class=\"l\">{}</td><td>[{}, {}, {}, {}]</td><td>{:.2}</td><td>[{}, {}, {}]</td><td>{}</td><td>{}</td><td>{}</td><td>{}</td></tr>",
                escape(&f.trial),
                escape(&f.plugin),
                fmt(r[0]),
                fmt(r[1]),
                fmt(r[2]),
                fmt(r[3]),
                f.transform.angle_deg(),
                fmt(t[0]),
                fmt(t[1]),
                fmt(t[2]),
                c.map_or("-".into(), |c| format!("{:.2}", c.normal_angle_deg)),
                c.and_then(|c| c.tool_axis_angle_deg)
                    .map_or("-".into(), |v| format!("{v:.1}")),
                c.map_or("-".into(), |c| format!("{:.0} %", 100.0 * c.contact_fraction)),
                c.map_or("-".into(), |c| fmt(c.planarity)),
            );
        }
        h.push_str("</table>\n");
    }
    if !a.preprocessing.is_empty() {
        h.push_str("<h2>Preprocessing</h2>\n<table><tr><th>trial</th><th>force frame</th><th>rotations</th><th>bias subtracted</th><th>transform</th><th>samples unused</th></tr>\n");
        for p in &a.preprocessing {
            let bias = p.bias.as_ref().map_or("none".to_string(), |b| {
                let v: Vec<String> = b.values.iter().map(|v| fmt(*v)).collect();
                let w = b.window.map_or(String::new(), |[t0, t1]| {
                    format!(" [{}, {}] s", fmt(t0), fmt(t1))
                });
                format!("[{}] ({}{w}; {})", v.join(", "), b.method, b.at)
            });
            let tr = p
                .transform
                .map_or("none".to_string(), |t| format!("{:.2}°", t.angle_deg()));
            let dropped: Vec<String> = p
                .dropped
                .iter()
                .map(|d| format!("{} {} ({})", d.samples, d.stream, d.reason))
                .collect();
            let _ = writeln!(
                h,
                "<tr><td class=\"l\">{}</td><td class=\"l\">{}</td><td class=\"l\">{}</td><td class=\"l\">{}</td><td class=\"l\">{}</td><td class=\"l\">{}</td></tr>",
                escape(&p.trial),
                escape(&p.force_frame),
                escape(&if p.rotations.is_empty() { "none".to_string() } else { p.rotations.join("; ") }),
                escape(&bias),
                escape(&tr),
                escape(&if dropped.is_empty() { "none".to_string() } else { dropped.join("; ") }),
            );
        }
        h.push_str("</table>\n");
    }
    h
}
