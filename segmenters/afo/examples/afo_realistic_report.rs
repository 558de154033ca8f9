//! `afo` at its defaults on the realistic-segmentation scenario of the
//! simulator (approach, retreat, rests, ±30 % spread; the trials
//! `tests/realistic.rs` builds): per task, seed and trial, the signal
//! chosen, the repetitions found, the worst end error against the
//! simulator's bounds, and every problem the tests' scoring
//! (`tests/common`'s `score_trial`, ends within 10 %) finds.
//!
//! `cargo run --release -p taskframe-segmenter-afo --example afo_realistic_report`
//!
//! `AFO_SEEDS=1-25` or `AFO_SEEDS=3,5` the simulator seeds (default 7,11);
//! `AFO_TASKS=wiping,sawing,drilling,kinesthetic` the tasks (default all
//! four; `kinesthetic` is the recording of `tests/data/kinesthetic`, scored
//! against the FRI emulator's guiding schedule);
//! `AFO_ALL=1` also lists every segment and rejected cycle of a trial with
//! a problem; `AFO_DUMP=trial,t0,t1,column` prints that column's samples in
//! `[t0, t1]` s of that trial.

#[path = "../tests/common/mod.rs"]
mod common;

use taskframe_core::plugin::Segmenter;
use taskframe_data_simulated::scenarios::realistic_segmentation;
use taskframe_data_simulated::{simulate, Task};
use taskframe_segmenter_afo::{AfoParams, AfoSegmenter};

/// `1-25`, `3,5,7` or a mix: the seeds listed.
fn seeds(spec: &str) -> Vec<u64> {
    let mut out = Vec::new();
    for part in spec.split(',').map(str::trim).filter(|p| !p.is_empty()) {
        match part.split_once('-') {
            Some((a, b)) => {
                if let (Ok(a), Ok(b)) = (a.trim().parse::<u64>(), b.trim().parse::<u64>()) {
                    out.extend(a..=b);
                }
            }
            None => out.extend(part.parse::<u64>().ok()),
        }
    }
    out
}

fn main() {
    let seeds = seeds(&std::env::var("AFO_SEEDS").unwrap_or_else(|_| "7,11".into()));
    let tasks =
        std::env::var("AFO_TASKS").unwrap_or_else(|_| "wiping,sawing,drilling,kinesthetic".into());
    let all = std::env::var("AFO_ALL").is_ok();
    let mut summary = Vec::new();
    for (label, task) in [
        ("wiping", Task::Wiping),
        ("sawing", Task::Sawing),
        ("drilling", Task::Drilling),
    ] {
        if !tasks.split(',').any(|t| t.trim() == label) {
            continue;
        }
        let (mut found, mut total, mut worst, mut failed) = (0, 0, 0.0f64, Vec::new());
        for &seed in &seeds {
            let trials = simulate(&realistic_segmentation(task, seed));
            let seg = AfoSegmenter::new(AfoParams::default());
            let t0 = std::time::Instant::now();
            let report = match seg.segment_report(&trials) {
                Ok(r) => r,
                Err(e) => {
                    println!("{label} seed {seed}: error {e}");
                    failed.push(format!("{seed}"));
                    continue;
                }
            };
            let ms = t0.elapsed().as_secs_f64() * 1e3;
            for (t, r) in trials.iter().zip(&report.trials) {
                let name = format!("{label} seed {seed} trial {}", t.name);
                let s = common::score_trial(&name, t, r, 0.1);
                println!(
                    "{name} ({ms:.0} ms, signal {}, period {:.3} s): {} of {} found, worst end {:.1} %{}",
                    r.signal,
                    r.period_s.unwrap_or(f64::NAN),
                    s.found,
                    s.total,
                    100.0 * s.worst,
                    if s.problems.is_empty() { "" } else { "  FAIL" }
                );
                for p in &s.problems {
                    println!("   {p}");
                }
                if all && !s.problems.is_empty() {
                    let truth = t.bounds.as_deref().unwrap_or(&[]);
                    println!("   active {:?}", r.active);
                    for b in truth {
                        println!("   truth [{:.3}, {:.3}]", b[0], b[1]);
                    }
                    for (x, q) in r.segments.iter().zip(&r.quality) {
                        println!("   segment [{:.3}, {:.3}] q {q:.2}", x.start, x.end);
                    }
                    for rj in &r.rejected {
                        println!("   rejected [{:.3}, {:.3}] {}", rj.start, rj.end, rj.reason);
                    }
                }
                if let Ok(spec) = std::env::var("AFO_DUMP") {
                    // `trial,t0,t1,column`: that column's samples in [t0, t1].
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
                found += s.found;
                total += s.total;
                worst = worst.max(s.worst);
                if !s.problems.is_empty() {
                    failed.push(format!("{seed} {}", t.name));
                }
            }
        }
        summary.push(format!(
            "{label}: {found} of {total} found, worst end {:.1} %, trials with a problem: {}",
            100.0 * worst,
            if failed.is_empty() {
                "none".to_string()
            } else {
                failed.join(", ")
            }
        ));
    }
    if tasks.split(',').any(|t| t.trim() == "kinesthetic") {
        summary.push(kinesthetic());
    }
    for s in summary {
        println!("{s}");
    }
}

/// The kinesthetic recording of `tests/data/kinesthetic` (`taskframe
/// record` of the FRI emulator's simulated demonstrator), each trial
/// segmented alone as `taskframe record` does, scored against the
/// emulator's schedule: its repetitions from maximum to maximum of the
/// commanded x (`common::kinesthetic_truth`, the gated score) and its
/// strokes from the start pose (`common::kinesthetic_strokes`, shown
/// only: the cut at x's maximum lies a quarter stroke from them).
fn kinesthetic() -> String {
    let seg = AfoSegmenter::new(AfoParams::default());
    let (mut found, mut total, mut worst, mut failed) = (0, 0, 0.0f64, Vec::new());
    for (i, t) in common::kinesthetic_trials().iter().enumerate() {
        let name = format!("kinesthetic trial {}", t.name);
        let report = match seg.segment_report(std::slice::from_ref(t)) {
            Ok(r) => r,
            Err(e) => {
                println!("{name}: error {e}");
                failed.push(t.name.clone());
                continue;
            }
        };
        let r = &report.trials[0];
        let s = common::score_trial(&name, t, r, 0.1);
        let mut strokes = t.clone();
        strokes.bounds = Some(common::kinesthetic_strokes(i));
        let st = common::score_trial(&name, &strokes, r, 0.1);
        println!(
            "{name} (signal {}, period {:.3} s): {} of {} found, worst end {:.1} %{}; against the strokes from the start pose {} of {}, worst end {:.1} %",
            r.signal,
            r.period_s.unwrap_or(f64::NAN),
            s.found,
            s.total,
            100.0 * s.worst,
            if s.problems.is_empty() { "" } else { "  FAIL" },
            st.found,
            st.total,
            100.0 * st.worst
        );
        for p in &s.problems {
            println!("   {p}");
        }
        for g in &r.segments {
            println!("   segment [{:.3}, {:.3}]", g.start, g.end);
        }
        for rj in &r.rejected {
            println!("   rejected [{:.3}, {:.3}] {}", rj.start, rj.end, rj.reason);
        }
        found += s.found;
        total += s.total;
        worst = worst.max(s.worst);
        if !s.problems.is_empty() {
            failed.push(t.name.clone());
        }
    }
    format!(
        "kinesthetic: {found} of {total} found, worst end {:.1} %, trials with a problem: {}",
        100.0 * worst,
        if failed.is_empty() {
            "none".to_string()
        } else {
            failed.join(", ")
        }
    )
}
