//! Threshold sensitivity (issue #18): the HTML chart of every axis'
//! `robust_range` (one bar per threshold: the interval, the recipe's value,
//! the flips at its ends) and the figure of `analyze --sweep` (the decision
//! of each axis over the swept threshold).

use std::fmt::Write as _;
use std::path::Path;

use plotters::coord::Shift;
use plotters::prelude::*;
use taskframe_core::pipeline::Analysis;
use taskframe_core::report::fmt_num as fmt;
use taskframe_core::strategy::RobustRange;
use taskframe_core::Result;

use crate::{draw_err, escape, register_font, FigureFiles, FAMILY};

/// The order of the thresholds in the chart.
const ORDER: [&str; 5] = ["f_th1", "f_th2", "w_th", "q_th", "s_th"];

/// Where a value sits on a bar spanning `[0, top]`, in percent: linear
/// up to `top`.
fn pct(v: f64, top: f64) -> f64 {
    if v.is_finite() {
        (100.0 * v / top).clamp(0.0, 100.0)
    } else {
        100.0
    }
}

/// The HTML section "Threshold sensitivity": per axis a bar per threshold
/// from 0 to twice the largest finite end or value; the green span is the
/// interval over which the decision stays, the black tick the recipe's
/// value, and each finite end is labelled with what the decision becomes
/// beyond it. Empty where no axis has ranges.
pub fn html(a: &Analysis) -> String {
    if a.strategy.axes.values().all(|d| d.robust_range.is_empty()) {
        return String::new();
    }
    let mut h = String::from(
        "<h2>Threshold sensitivity</h2>\n<p>Per axis and threshold, the interval (green) over which the axis' controller stays the same with the other thresholds fixed (for s_th: the stiffness coupling), computed exactly from the metrics; the black tick is the recipe's value, each end names what the decision becomes beyond it. <code>taskframe analyze RECIPE --sweep NAME=START:STOP:STEP</code> re-runs the derivation over a range.</p>\n<style>.rr{position:relative;height:16px;background:#f3d6d6;width:420px;border:1px solid #999}.rr .in{position:absolute;top:0;height:16px;background:#8fd18f}.rr .v{position:absolute;top:-3px;width:2px;height:22px;background:#000}</style>\n",
    );
    for (axis, d) in &a.strategy.axes {
        if d.robust_range.is_empty() {
            continue;
        }
        let _ = writeln!(
            h,
            "<h3>axis {}: {}</h3>\n<table><tr><th>threshold</th><th>recipe</th><th>interval</th><th>below it</th><th>above it</th><th>0 … scale</th></tr>",
            axis.name(),
            d.controller.as_str()
        );
        let mut keys: Vec<(&String, &RobustRange)> = d.robust_range.iter().collect();
        keys.sort_by_key(|(k, _)| ORDER.iter().position(|n| n == k).unwrap_or(ORDER.len()));
        for (k, r) in keys {
            let top = 2.0
                * [r.lo, r.hi, r.value]
                    .into_iter()
                    .filter(|v| v.is_finite())
                    .fold(f64::MIN_POSITIVE, f64::max);
            let (l, u, v) = (pct(r.lo, top), pct(r.hi, top), pct(r.value, top));
            let _ = writeln!(
                h,
                "<tr><td class=\"l\">{k}</td><td>{}</td><td>{}{}, {}{}</td><td class=\"l\">{}</td><td class=\"l\">{}</td><td class=\"l\"><div class=\"rr\" title=\"{k}: 0 to {}\"><div class=\"in\" style=\"left:{l:.1}%;width:{:.1}%\"></div><div class=\"v\" style=\"left:{v:.1}%\"></div></div></td></tr>",
                fmt(r.value),
                if r.lo_closed { "[" } else { "(" },
                fmt(r.lo),
                fmt(r.hi),
                if r.hi_closed { "]" } else { ")" },
                escape(r.below.as_deref().unwrap_or("-")),
                escape(r.above.as_deref().unwrap_or("-")),
                fmt(top),
                (u - l).max(0.3),
            );
        }
        h.push_str("</table>\n");
    }
    h
}

/// The decisions of a threshold sweep: one row per axis (and the
/// stiffness), one decision per value.
pub struct SweepRows<'a> {
    /// The threshold's name.
    pub name: &'a str,
    /// The swept values, increasing.
    pub values: &'a [f64],
    /// The recipe's value, marked with a dashed line.
    pub recipe_value: Option<f64>,
    /// `(row label, decision per value)`.
    pub rows: Vec<(String, Vec<String>)>,
}

fn colour(decision: &str) -> RGBColor {
    match decision {
        "position" => RGBColor(31, 119, 180),
        "force_offset" => RGBColor(214, 39, 40),
        "force" => RGBColor(255, 127, 14),
        "free" => RGBColor(170, 170, 170),
        "not coupled" => RGBColor(220, 220, 220),
        // One shade per coupled force variable.
        d if d.starts_with("coupled") => match d.chars().last() {
            Some('x') => RGBColor(44, 160, 44),
            Some('y') => RGBColor(23, 190, 207),
            Some('z') => RGBColor(0, 100, 0),
            _ => RGBColor(188, 189, 34),
        },
        _ => RGBColor(148, 103, 189),
    }
}

/// Writes the sweep figure as `sweep_<name>.png` and `.svg` in `dir`.
pub fn sweep_figure(dir: &Path, s: &SweepRows<'_>) -> Result<FigureFiles> {
    register_font();
    let title = format!("decision per axis over {}", s.name);
    let size = (1200u32, 120 + 70 * s.rows.len().max(1) as u32);
    let png = dir.join(format!("sweep_{}.png", s.name));
    let svg = dir.join(format!("sweep_{}.svg", s.name));
    {
        let root = BitMapBackend::new(&png, size).into_drawing_area();
        draw_sweep(&root, &title, s).map_err(draw_err(&title))?;
        root.present().map_err(draw_err(&title))?;
    }
    {
        let root = SVGBackend::new(&svg, size).into_drawing_area();
        draw_sweep(&root, &title, s).map_err(draw_err(&title))?;
        root.present().map_err(draw_err(&title))?;
    }
    Ok(FigureFiles {
        title,
        png,
        svg,
        panels: 1,
    })
}

fn draw_sweep<DB: DrawingBackend>(
    root: &DrawingArea<DB, Shift>,
    title: &str,
    s: &SweepRows<'_>,
) -> std::result::Result<(), DrawingAreaErrorKind<DB::ErrorType>> {
    root.fill(&WHITE)?;
    let (w, _) = root.dim_in_pixel();
    let (root, legend) = root.split_horizontally(w.saturating_sub(210));
    let root = &root;
    let n = s.values.len();
    // Cell k spans half-way to its neighbours.
    let edge = |k: usize| -> f64 {
        if n == 1 {
            return s.values[0] + if k == 0 { -0.5 } else { 0.5 };
        }
        if k == 0 {
            s.values[0] - 0.5 * (s.values[1] - s.values[0])
        } else if k == n {
            s.values[n - 1] + 0.5 * (s.values[n - 1] - s.values[n - 2])
        } else {
            0.5 * (s.values[k - 1] + s.values[k])
        }
    };
    let rows = s.rows.len().max(1);
    let labels: Vec<String> = s.rows.iter().map(|(l, _)| l.clone()).collect();
    let mut chart = ChartBuilder::on(root)
        .caption(title, (FAMILY, 20))
        .margin(14)
        .x_label_area_size(40)
        .y_label_area_size(110)
        .build_cartesian_2d(edge(0)..edge(n), 0f64..rows as f64)?;
    chart
        .configure_mesh()
        .disable_y_mesh()
        .y_labels(2 * rows + 1)
        .y_label_formatter(&|y: &f64| {
            let i = (y - 0.5).round();
            if (y - 0.5 - i).abs() < 1e-6 && i >= 0.0 {
                labels
                    .get(rows - 1 - i as usize)
                    .cloned()
                    .unwrap_or_default()
            } else {
                String::new()
            }
        })
        .x_desc(s.name)
        .label_style((FAMILY, 14))
        .draw()?;
    let mut seen: Vec<String> = Vec::new();
    for (r, (_, decisions)) in s.rows.iter().enumerate() {
        let y0 = (rows - 1 - r) as f64 + 0.15;
        for (k, d) in decisions.iter().enumerate() {
            if !seen.contains(d) {
                seen.push(d.clone());
            }
            chart.draw_series(std::iter::once(Rectangle::new(
                [(edge(k), y0), (edge(k + 1), y0 + 0.7)],
                colour(d).filled(),
            )))?;
        }
    }
    if let Some(v) = s.recipe_value.filter(|v| v.is_finite()) {
        chart.draw_series(DashedLineSeries::new(
            [(v, 0.0), (v, rows as f64)],
            6,
            4,
            BLACK.stroke_width(2),
        ))?;
    }
    // The legend beside the chart: one swatch per decision seen, then the
    // recipe's value.
    let font = (FAMILY, 14).into_font();
    for (i, d) in seen.iter().enumerate() {
        let y = 50 + 24 * i as i32;
        legend.draw(&Rectangle::new(
            [(10, y - 7), (26, y + 7)],
            colour(d).filled(),
        ))?;
        legend.draw(&Text::new(d.clone(), (34, y - 8), font.clone()))?;
    }
    if let Some(v) = s.recipe_value.filter(|v| v.is_finite()) {
        let y = 50 + 24 * seen.len() as i32;
        legend.draw(&PathElement::new([(10, y), (26, y)], BLACK.stroke_width(2)))?;
        legend.draw(&Text::new(
            format!("recipe {} = {}", s.name, fmt(v)),
            (34, y - 8),
            font.clone(),
        ))?;
    }
    Ok(())
}
