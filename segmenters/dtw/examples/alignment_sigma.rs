//! Effect of the alignment on σ (docs/segmentation-dtw.md): synthetic
//! drilling-like trials with ±15 % independent timing variability of the
//! push, hold and release phases; mean σ over φ and the consistency
//! metrics of Peternel 2017 (eq. 2: f1 = |mean μ_F| / mean σ_F; eq. 5:
//! w_v = range(μ_v) / mean σ_v) for
//! - `manual`: the true bounds, linear in time;
//! - `dtw` with `align = "linear"`: found bounds, linear in time;
//! - `dtw` with `align = "dtw"` (default): found bounds, warped onto the
//!   template; also with `band = 0.1`.
//!
//! `cargo run --release -p taskframe-segmenter-dtw --example alignment_sigma`

use taskframe_core::phase::{PhaseParams, PhaseSet};
use taskframe_core::signal::EmgParams;
use taskframe_core::{Segment, Trial};
use taskframe_segmenter_dtw::segmenter::{Align, DtwParams, DtwSegmenter};
use taskframe_segmenter_dtw::synth::{drilling, DrillingSpec};

fn mean(v: &[f64]) -> f64 {
    v.iter().sum::<f64>() / v.len() as f64
}

fn range(v: &[f64]) -> f64 {
    v.iter().cloned().fold(f64::MIN, f64::max) - v.iter().cloned().fold(f64::MAX, f64::min)
}

fn report(label: &str, trials: &[Trial], segs: &[Vec<Segment>]) {
    let ps = PhaseSet::build(trials, segs, &PhaseParams::default(), &EmgParams::default()).unwrap();
    let mut row = format!("| {label} | {} |", ps.segment_count());
    for v in ["z", "fz", "x", "fx"] {
        let pv = ps.var(v).unwrap();
        let ms = mean(&pv.sigma);
        let w = range(&pv.mu) / ms;
        let unit = if v.starts_with('f') { 1.0 } else { 1000.0 }; // N or mm
        row += &format!(" {:.3} | {:.1} |", ms * unit, w);
    }
    let fz = ps.var("fz").unwrap();
    row += &format!(" {:.2} |", mean(&fz.mu).abs() / mean(&fz.sigma));
    println!("{row}");
}

fn main() {
    for variability in [0.0, 0.15, 0.3] {
        let mut trials = Vec::new();
        for s in 1..=4 {
            let spec = DrillingSpec {
                seed: s,
                reps: 10,
                variability,
                ..Default::default()
            };
            trials.push(drilling(&spec, &format!("t{s}")).0);
        }
        println!(
            "\ntiming variability ±{:.0} % (4 trials × 10 repetitions)",
            variability * 100.0
        );
        println!("| segmentation | segments | mean σ_z (mm) | w_z | mean σ_fz (N) | w_fz | mean σ_x (mm) | w_x | mean σ_fx (N) | w_fx | f1 (fz) |");
        println!("|---|---|---|---|---|---|---|---|---|---|---|");
        let manual: Vec<Vec<Segment>> = trials
            .iter()
            .map(|t| {
                t.bounds
                    .as_ref()
                    .unwrap()
                    .iter()
                    .map(|b| Segment::linear(b[0], b[1]))
                    .collect()
            })
            .collect();
        report("manual (true bounds), linear", &trials, &manual);
        for (align, band) in [
            (Align::Linear, None),
            (Align::Dtw, None),
            (Align::Dtw, Some(0.1)),
        ] {
            let s = DtwSegmenter::new(DtwParams {
                align,
                band,
                ..Default::default()
            })
            .unwrap();
            let segs: Vec<Vec<Segment>> = s
                .find(&trials)
                .unwrap()
                .into_iter()
                .map(|v| v.into_iter().map(|f| f.segment).collect())
                .collect();
            let label = match band {
                None => format!("dtw, align = {align:?}"),
                Some(b) => format!("dtw, align = {align:?}, band = {b}"),
            };
            report(&label, &trials, &segs);
        }
    }
}
