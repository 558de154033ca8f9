//! Bound accuracy of the `dtw` segmenter against `std_floor` and
//! `rate_hz` (docs/segmentation-dtw.md, z-normalisation table): 4 synthetic
//! drilling trials × 10 repetitions, ±15 % phase durations, threshold 0.5.
//!
//! `cargo run --release -p taskframe-segmenter-dtw --example std_floor_sweep`

use taskframe_segmenter_dtw::segmenter::{DtwParams, DtwSegmenter};
use taskframe_segmenter_dtw::synth::{drilling, DrillingSpec};

fn main() {
    let (trials, truths): (Vec<_>, Vec<_>) = (1..=4)
        .map(|s| {
            let spec = DrillingSpec {
                seed: s,
                reps: 10,
                ..Default::default()
            };
            drilling(&spec, &format!("t{s}"))
        })
        .unzip();
    println!("| rate_hz | std_floor | found | worst bound error | mean signed error | largest δ |");
    println!("|---|---|---|---|---|---|");
    for rate in [100.0, 200.0] {
        for floor in [0.0, 0.1, 0.3, 0.5, 1.0] {
            let s = DtwSegmenter::new(DtwParams {
                std_floor: floor,
                rate_hz: rate,
                ..Default::default()
            })
            .unwrap();
            match s.find(&trials) {
                Err(e) => println!("| {rate} | {floor} | error: {e} | | | |"),
                Ok(f) => {
                    let (mut worst, mut sum, mut cnt, mut dmax, mut nf) =
                        (0.0f64, 0.0, 0, 0.0f64, 0);
                    for (fs, tr) in f.iter().zip(&truths) {
                        nf += fs.len();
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
                            for e in [(x.segment.start - b[0]) / dur, (x.segment.end - b[1]) / dur]
                            {
                                worst = worst.max(e.abs());
                                sum += e;
                                cnt += 1;
                            }
                            dmax = dmax.max(x.distance);
                        }
                    }
                    println!(
                        "| {rate} | {floor} | {nf}/40 | {:.2} % | {:+.2} % | {dmax:.3} |",
                        100.0 * worst,
                        100.0 * sum / cnt as f64
                    );
                }
            }
        }
    }
}
