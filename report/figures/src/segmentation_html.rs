//! The segmentation timeline of the HTML report (issue #14): per trial the
//! signal the segmenter followed, its active windows (grey bands), the kept
//! segments (alternating blue bars) and the rejected candidates (red bars,
//! the reason as a tooltip and in a table below).

use std::fmt::Write as _;

use taskframe_core::pipeline::Analysis;
use taskframe_core::segmentation::TrialSegmentation;
use taskframe_core::Trial;

use crate::escape;

/// The samples to draw for a trial: the column the segmenter names as its
/// signal when it is one, else the motion column with the largest range.
fn signal<'a>(t: &'a Trial, s: &TrialSegmentation) -> Option<(String, &'a [f64], &'a [f64])> {
    let named = s.signal.as_str();
    if let Some(c) = t.motion.column(named) {
        return Some((named.to_string(), &t.motion.t, c));
    }
    if let Some(c) = t.force.column(named) {
        return Some((named.to_string(), &t.force.t, c));
    }
    let range = |c: &[f64]| {
        let (lo, hi) = c
            .iter()
            .fold((f64::INFINITY, f64::NEG_INFINITY), |(a, b), v| {
                (a.min(*v), b.max(*v))
            });
        hi - lo
    };
    t.motion
        .names
        .iter()
        .zip(&t.motion.columns)
        .filter(|(n, _)| ["x", "y", "z"].contains(&n.as_str()))
        .max_by(|a, b| range(a.1).total_cmp(&range(b.1)))
        .map(|(n, c)| (n.clone(), t.motion.t.as_slice(), c.as_slice()))
}

/// The `<h2>Segmentation</h2>` section; empty when the report has no trial.
pub fn timeline(a: &Analysis) -> String {
    let seg = &a.segmentation;
    if seg.trials.is_empty() {
        return String::new();
    }
    let mut h = String::new();
    let _ = writeln!(
        h,
        "<h2>Segmentation</h2>\n<p>Segmenter <code>{}</code>{}. Grey: active windows; blue: kept segments; red: rejected candidates (hover for the reason).</p>",
        escape(&seg.method),
        if seg.quality.is_empty() {
            String::new()
        } else {
            format!("; quality per segment: {}", escape(&seg.quality))
        }
    );
    let (w, ht, pad) = (1400.0, 150.0, 40.0);
    for ts in &seg.trials {
        let Some(trial) = a.trials.iter().find(|t| t.name == ts.trial) else {
            continue;
        };
        let (t0, t1) = trial.common_span();
        if t1.partial_cmp(&t0) != Some(std::cmp::Ordering::Greater) {
            continue;
        }
        let x = |t: f64| pad + (t - t0) / (t1 - t0) * (w - 2.0 * pad);
        let _ = writeln!(
            h,
            "<h3>{}: {} segments, {} rejected{}{}</h3>",
            escape(&ts.trial),
            ts.segments.len(),
            ts.rejected.len(),
            ts.period_s
                .map_or(String::new(), |p| format!(", period {p:.3} s")),
            if ts.signal.is_empty() {
                String::new()
            } else {
                format!(", signal {}", escape(&ts.signal))
            }
        );
        let _ = writeln!(
            h,
            "<svg xmlns=\"http://www.w3.org/2000/svg\" viewBox=\"0 0 {w} {ht}\" width=\"{w}\" height=\"{ht}\"><rect width=\"{w}\" height=\"{ht}\" fill=\"white\"/>"
        );
        for win in &ts.active {
            let _ = writeln!(
                h,
                "<rect x=\"{:.1}\" y=\"5\" width=\"{:.1}\" height=\"{:.1}\" fill=\"#e6e6e6\"><title>active window [{:.3}, {:.3}] s</title></rect>",
                x(win[0].max(t0)),
                (x(win[1].min(t1)) - x(win[0].max(t0))).max(0.5),
                ht - 45.0,
                win[0],
                win[1]
            );
        }
        if let Some((name, tt, y)) = signal(trial, ts) {
            let (lo, hi) = y
                .iter()
                .fold((f64::INFINITY, f64::NEG_INFINITY), |(a, b), v| {
                    (a.min(*v), b.max(*v))
                });
            let span = if hi > lo { hi - lo } else { 1.0 };
            let yy = |v: f64| 10.0 + (1.0 - (v - lo) / span) * (ht - 55.0);
            let step = (tt.len() / 2000).max(1);
            let pts: String = tt
                .iter()
                .zip(y)
                .step_by(step)
                .map(|(t, v)| format!("{:.1},{:.1} ", x(*t), yy(*v)))
                .collect();
            let _ = writeln!(
                h,
                "<polyline fill=\"none\" stroke=\"#333\" stroke-width=\"1\" points=\"{pts}\"/><text x=\"2\" y=\"14\" font-size=\"11\">{}</text>",
                escape(&name)
            );
        }
        for (i, s) in ts.segments.iter().enumerate() {
            let q = ts
                .quality
                .get(i)
                .map_or(String::new(), |q| format!(", quality {q:.3}"));
            let _ = writeln!(
                h,
                "<rect x=\"{:.1}\" y=\"{:.1}\" width=\"{:.1}\" height=\"10\" fill=\"{}\"><title>segment {i}: [{:.3}, {:.3}] s{q}</title></rect>",
                x(s.start),
                ht - 32.0,
                (x(s.end) - x(s.start)).max(0.5),
                if i % 2 == 0 { "#1f77b4" } else { "#7fb2e0" },
                s.start,
                s.end
            );
        }
        for r in &ts.rejected {
            let _ = writeln!(
                h,
                "<rect x=\"{:.1}\" y=\"{:.1}\" width=\"{:.1}\" height=\"10\" fill=\"#d62728\" fill-opacity=\"0.7\"><title>rejected [{:.3}, {:.3}] s: {}</title></rect>",
                x(r.start.max(t0)),
                ht - 18.0,
                (x(r.end.min(t1)) - x(r.start.max(t0))).max(0.5),
                r.start,
                r.end,
                escape(&r.reason)
            );
        }
        let _ = writeln!(
            h,
            "<text x=\"{pad}\" y=\"{:.0}\" font-size=\"10\">{t0:.1} s</text><text x=\"{:.0}\" y=\"{:.0}\" font-size=\"10\" text-anchor=\"end\">{t1:.1} s</text></svg>",
            ht - 2.0,
            w - pad,
            ht - 2.0
        );
        if !ts.rejected.is_empty() {
            let _ = writeln!(
                h,
                "<table><tr><th>rejected</th><th>start, s</th><th>end, s</th><th>reason</th></tr>"
            );
            for (i, r) in ts.rejected.iter().enumerate() {
                let _ = writeln!(
                    h,
                    "<tr><td>{i}</td><td>{:.3}</td><td>{:.3}</td><td class=\"l\">{}</td></tr>",
                    r.start,
                    r.end,
                    escape(&r.reason)
                );
            }
            let _ = writeln!(h, "</table>");
        }
    }
    h
}
