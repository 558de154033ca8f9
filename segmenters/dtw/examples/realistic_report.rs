//! `dtw` at its defaults on the realistic-segmentation scenario of the
//! simulator (approach, retreat, rests, ±30 % spread): per trial, the
//! repetitions found, the worst end error against the simulator's bounds,
//! and the rejected matches.
//!
//! `cargo run --release -p taskframe-segmenter-dtw --example realistic_report`
//!
//! Diagnostics: `DTW_THRESHOLD=…` and `DTW_FORCE=…` override `threshold` and
//! `min_force_correlation`; `DTW_ALL=1` lists every segment, not only those
//! with an end more than 10 % off; `DTW_SEEDS=3,5` other simulator seeds
//! than 7 and 11; `DTW_CHANNELS=x,y,z` the channels to match;
//! `DTW_DISCOVERY=1` prints what discovery finds in the first trial;
//! `DTW_PERIODS=1` each channel's period in every trial;
//! `DTW_DUMP=trial,t0,t1,channel` prints a channel's samples in
//! `[t0, t1]` s of that trial.

use taskframe_core::plugin::Segmenter;
use taskframe_data_simulated::scenarios::realistic_segmentation;
use taskframe_data_simulated::{simulate, Task};
use taskframe_segmenter_dtw::segmenter::{DtwParams, DtwSegmenter};

fn main() {
    for task in [Task::Wiping, Task::Sawing, Task::Drilling] {
        let seeds: Vec<u64> = std::env::var("DTW_SEEDS")
            .ok()
            .map(|v| v.split(',').filter_map(|x| x.trim().parse().ok()).collect())
            .unwrap_or_else(|| vec![7, 11]);
        for &seed in &seeds {
            let trials = simulate(&realistic_segmentation(task, seed));
            let mut params = DtwParams::default();
            if let Some(v) = std::env::var("DTW_THRESHOLD")
                .ok()
                .and_then(|v| v.parse().ok())
            {
                params.threshold = v;
            }
            if let Some(v) = std::env::var("DTW_FORCE").ok().and_then(|v| v.parse().ok()) {
                params.min_force_correlation = v;
            }
            if let Ok(v) = std::env::var("DTW_CHANNELS") {
                params.channels = Some(v.split(',').map(|s| s.to_string()).collect());
            }
            let seg = DtwSegmenter::new(params).unwrap();
            let t0 = std::time::Instant::now();
            let report = match seg.segment_report(&trials) {
                Ok(r) => r,
                Err(e) => {
                    println!("{task:?} seed {seed}: {e}");
                    continue;
                }
            };
            let ms = t0.elapsed().as_secs_f64() * 1e3;
            if std::env::var("DTW_DISCOVERY").is_ok() {
                let ch: Vec<String> = ["x", "y", "z", "fx", "fy", "fz"]
                    .iter()
                    .map(|s| s.to_string())
                    .collect();
                println!(
                    "{task:?} seed {seed} discovery {:?}",
                    taskframe_segmenter_dtw::discover::discover(&trials[0], &ch)
                );
            }
            if std::env::var("DTW_PERIODS").is_ok() {
                let ch: Vec<String> = ["x", "y", "z", "fx", "fy", "fz"]
                    .iter()
                    .map(|s| s.to_string())
                    .collect();
                for t in &trials {
                    let an = taskframe_segmenter_dtw::discover::Analysis::new(t, &ch);
                    let per: Vec<String> = ch
                        .iter()
                        .map(|c| match an.period(c) {
                            Some(p) => format!("{c} {:.3} s ({:.2})", p.period_s, p.strength),
                            None => format!("{c} none"),
                        })
                        .collect();
                    println!(
                        "{task:?} seed {seed} {} periods: {}",
                        t.name,
                        per.join(", ")
                    );
                }
            }
            for (t, r) in trials.iter().zip(&report.trials) {
                let truth = t.bounds.as_ref().unwrap();
                let mut worst: f64 = 0.0;
                let mut used = vec![0usize; truth.len()];
                let mut lines = Vec::new();
                for (s, q) in r.segments.iter().zip(&r.quality) {
                    let ov = |b: &[f64; 2]| (s.end.min(b[1]) - s.start.max(b[0])).max(0.0);
                    let best =
                        (0..truth.len()).max_by(|&a, &b| ov(&truth[a]).total_cmp(&ov(&truth[b])));
                    match best.filter(|&i| ov(&truth[i]) > 0.0) {
                        Some(i) => {
                            used[i] += 1;
                            let b = truth[i];
                            let d = b[1] - b[0];
                            let e = ((s.start - b[0]).abs() / d).max((s.end - b[1]).abs() / d);
                            worst = worst.max(e);
                            if e > 0.1 || std::env::var("DTW_ALL").is_ok() {
                                lines.push(format!(
                                    "   [{:.2}, {:.2}] vs [{:.2}, {:.2}] {:.0} % q {q:.2}",
                                    s.start,
                                    s.end,
                                    b[0],
                                    b[1],
                                    100.0 * e
                                ));
                            }
                        }
                        None => lines.push(format!(
                            "   [{:.2}, {:.2}] outside q {q:.2}",
                            s.start, s.end
                        )),
                    }
                }
                for (i, u) in used.iter().enumerate() {
                    if *u != 1 {
                        lines.push(format!(
                            "   truth [{:.2}, {:.2}] found {u}x",
                            truth[i][0], truth[i][1]
                        ));
                    }
                }
                println!(
                    "{task:?} seed {seed} {} ({ms:.0} ms): {} of {} worst {:.1} % period {:?} active {:?}",
                    t.name,
                    used.iter().filter(|u| **u == 1).count(),
                    truth.len(),
                    100.0 * worst,
                    r.period_s,
                    r.active
                );
                for l in lines {
                    println!("{l}");
                }
                if let Ok(spec) = std::env::var("DTW_DUMP") {
                    // `trial,t0,t1,channel`: the channel's samples in [t0, t1].
                    let f: Vec<&str> = spec.split(',').collect();
                    if f.len() == 4 && f[0] == t.name {
                        let (a, b): (f64, f64) =
                            (f[1].parse().unwrap_or(0.0), f[2].parse().unwrap_or(0.0));
                        let (tt, y) = match t.motion.column(f[3]) {
                            Some(c) => (&t.motion.t, c),
                            None => (&t.force.t, t.force.column(f[3]).unwrap_or(&[])),
                        };
                        for (x, v) in tt.iter().zip(y) {
                            if (a..=b).contains(x) {
                                println!("   dump {x:.3} {v:.6}");
                            }
                        }
                    }
                }
                for rj in &r.rejected {
                    println!("   rejected [{:.2}, {:.2}] {}", rj.start, rj.end, rj.reason);
                }
            }
        }
    }
}
