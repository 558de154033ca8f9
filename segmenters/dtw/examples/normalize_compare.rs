//! `normalize = "template"` vs `"trial"` (docs/segmentation-dtw.md): two
//! synthetic drilling trials × 10 repetitions (±15 % phase durations) in
//! three scenarios: same conditions; trial 2 at 62/40 × the force (the
//! force levels of examples/drilling.toml) with a 3 N sensor bias; trial 2
//! with rests 2.5× longer. Found repetitions, worst bound error (fraction
//! of the repetition's duration) and largest δ of a found repetition.
//!
//! `cargo run --release -p taskframe-segmenter-dtw --example normalize_compare`

use taskframe_core::Trial;
use taskframe_segmenter_dtw::segmenter::{DtwParams, DtwSegmenter, Normalize};
use taskframe_segmenter_dtw::synth::{drilling, DrillingSpec};

fn run(label: &str, trials: &[Trial], truths: &[Vec<[f64; 2]>]) {
    for norm in [Normalize::Template, Normalize::Trial] {
        let s = DtwSegmenter::new(DtwParams {
            normalize: norm,
            ..Default::default()
        })
        .unwrap();
        match s.find(trials) {
            Err(e) => println!("| {label} | {norm:?} | error: {e} | | |"),
            Ok(f) => {
                let (mut worst, mut dmax, mut nf) = (0.0f64, 0.0f64, 0);
                for (fs, tr) in f.iter().zip(truths) {
                    for x in fs {
                        let b = tr
                            .iter()
                            .min_by(|a, b| {
                                (a[0] - x.segment.start)
                                    .abs()
                                    .total_cmp(&(b[0] - x.segment.start).abs())
                            })
                            .unwrap();
                        let dur = b[1] - b[0];
                        worst = worst
                            .max(((x.segment.start - b[0]) / dur).abs())
                            .max(((x.segment.end - b[1]) / dur).abs());
                        dmax = dmax.max(x.distance);
                        nf += 1;
                    }
                }
                let want: usize = truths.iter().map(Vec::len).sum();
                println!(
                    "| {label} | {norm:?} | {nf}/{want} | {:.2} % | {dmax:.3} |",
                    100.0 * worst
                );
            }
        }
    }
}

fn main() {
    println!("| scenario | normalize | found | worst bound error | largest δ |");
    println!("|---|---|---|---|---|");
    let spec = |seed| DrillingSpec {
        seed,
        reps: 10,
        ..Default::default()
    };
    let (a, ta) = drilling(&spec(1), "t1");
    let (b, tb) = drilling(&spec(2), "t2");
    run(
        "same conditions",
        &[a.clone(), b.clone()],
        &[ta.clone(), tb.clone()],
    );
    let mut b2 = b.clone();
    for c in &mut b2.force.columns {
        c.iter_mut().for_each(|v| *v = *v * 62.0 / 40.0 + 3.0);
    }
    run(
        "trial 2 at 62/40 force, 3 N bias",
        &[a.clone(), b2],
        &[ta.clone(), tb],
    );
    let (c, tc) = drilling(
        &DrillingSpec {
            rest_s: [2.0, 4.0],
            ..spec(3)
        },
        "t3",
    );
    run("trial 2 with 2.5x longer rests", &[a, c], &[ta, tc]);
}
