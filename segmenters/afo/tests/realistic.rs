//! `afo` at its defaults on simulated demonstrations with an approach and a
//! retreat (`[data.realism]`), rests between groups of strokes and a ±30 %
//! spread of the stroke durations (`[data.timing]`): every segment is one
//! repetition (nothing outside the active windows, no split, no merge),
//! every repetition is found (measured: 120 of 120) and both ends lie within
//! 10 % of its duration, also next to a rest, where `score_segments` would
//! allow 15 % (measured worst: 8.4 %, an end into a rest; the cut there is
//! the onset of the power law the stroke reaches its extreme with).

use taskframe_core::plugin::Segmenter;
use taskframe_core::segmentation::check_segments;
use taskframe_core::Trial;
use taskframe_data_simulated::scenarios::{realistic_segmentation, score_segments};
use taskframe_data_simulated::{simulate, Task};
use taskframe_segmenter_afo::{AfoParams, AfoSegmenter};

/// Simulated trials of `task` with an approach, a retreat, rests and a
/// ±30 % spread ([`realistic_segmentation`]).
pub fn realistic(task: Task, seed: u64) -> Vec<Trial> {
    simulate(&realistic_segmentation(task, seed))
}

#[test]
fn defaults_find_the_strokes_of_wiping_and_sawing_with_approach_rests_and_spread() {
    let mut problems = Vec::new();
    let (mut found, mut total) = (0, 0);
    for task in [Task::Wiping, Task::Sawing] {
        for seed in [7, 11] {
            let trials = realistic(task, seed);
            let seg = AfoSegmenter::new(AfoParams::default());
            let report = seg.segment_report(&trials).unwrap();
            for (t, r) in trials.iter().zip(&report.trials) {
                let name = format!("{task:?} seed {seed} trial {}", t.name);
                let (a, b) = t.common_span();
                check_segments(&r.segments, a, b).unwrap();
                let segs: Vec<[f64; 2]> = r.segments.iter().map(|s| [s.start, s.end]).collect();
                let truth = t.bounds.as_ref().unwrap();
                let (bad, n, worst) = score_segments(&name, &segs, truth, 0.1, 0.15);
                // Measured worst 8.4 %: 10 % next to a rest too.
                let (strict, _, _) = score_segments(&name, &segs, truth, 0.1, 0.1);
                problems.extend(strict);
                println!(
                    "{name}: {n} of {} found, worst end error {:.1} %",
                    truth.len(),
                    100.0 * worst
                );
                problems.extend(bad);
                found += n;
                total += truth.len();
                // Measured: every stroke found.
                if n < truth.len() {
                    problems.push(format!("{name}: only {n} of {} found", truth.len()));
                }
                assert!(!r.active.is_empty(), "{name}: no active window");
                assert!(r.quality.iter().all(|q| q.is_finite()));
            }
        }
    }
    assert!(problems.is_empty(), "{}", problems.join("\n"));
    // Measured 120 of 120.
    assert!(found * 100 >= 97 * total, "{found} of {total}");
    assert_eq!(found, total);
}

/// Drilling (push, hold, release, a rest after every push) at the
/// defaults, with the approach and retreat of the same scenario and the
/// ±30 % spread of the pushes' durations: the motion barely moves (the bit
/// advances a few mm), so the automatic choice takes the force `fx`, whose
/// level repeats; every push is found as one segment from where the force
/// leaves the rest level to where it returns, both ends within 10 % of the
/// push's duration (measured worst 3.2 %, seeds 7 and 11; seeds 1, 2, 3,
/// 5, 13: 150 of 150, worst 4.0 %), none in the approach, retreat or rests.
#[test]
fn defaults_find_every_push_of_drilling_with_approach_rests_and_spread() {
    let mut problems = Vec::new();
    let (mut found, mut total) = (0, 0);
    for seed in [7, 11] {
        let trials = realistic(Task::Drilling, seed);
        let seg = AfoSegmenter::new(AfoParams::default());
        let choice = seg.choose(&trials).unwrap();
        assert_eq!(choice.name, "fx", "{}", choice.tried_text());
        assert!(choice.pulses);
        let report = seg.segment_report(&trials).unwrap();
        for (t, r) in trials.iter().zip(&report.trials) {
            let name = format!("drilling seed {seed} trial {}", t.name);
            let (a, b) = t.common_span();
            check_segments(&r.segments, a, b).unwrap();
            let segs: Vec<[f64; 2]> = r.segments.iter().map(|s| [s.start, s.end]).collect();
            let truth = t.bounds.as_ref().unwrap();
            let (bad, n, worst) = score_segments(&name, &segs, truth, 0.1, 0.1);
            println!(
                "{name}: {n} of {} found, worst end error {:.1} %",
                truth.len(),
                100.0 * worst
            );
            problems.extend(bad);
            found += n;
            total += truth.len();
            if n < truth.len() {
                problems.push(format!("{name}: only {n} of {} found", truth.len()));
            }
            // Pushes separated by rests: not back to back.
            assert!(!r.periodic, "{name}");
            assert!(!r.active.is_empty(), "{name}: no active window");
            for s in &r.segments {
                assert!(
                    r.active.iter().any(|w| s.start >= w[0] && s.end <= w[1]),
                    "{name}: {s:?} outside the active windows {:?}",
                    r.active
                );
            }
            assert!(r.quality.iter().all(|q| q.is_finite()));
        }
    }
    assert!(problems.is_empty(), "{}", problems.join("\n"));
    assert_eq!(found, total);
}

/// Drilling whose force is replaced by noise: nothing repeats, and the
/// error says what was tried, force columns included.
#[test]
fn drilling_without_repeating_force_says_what_was_tried() {
    let mut trials = realistic(Task::Drilling, 7);
    let mut state = 0x9e37_79b9_7f4a_7c15u64;
    for t in &mut trials {
        for c in &mut t.force.columns {
            for v in c.iter_mut() {
                state ^= state << 13;
                state ^= state >> 7;
                state ^= state << 17;
                *v = (state >> 11) as f64 / (1u64 << 53) as f64;
            }
        }
    }
    let e = AfoSegmenter::new(AfoParams::default())
        .segment(&trials)
        .unwrap_err();
    let msg = e.to_string();
    println!("{msg}");
    assert!(msg.contains("did not converge"), "{msg}");
    assert!(msg.contains("signals tried: x (no period)"), "{msg}");
    assert!(msg.contains("fx (no period)"), "{msg}");
    assert!(!msg.contains("inf") && !msg.contains("NaN"), "{msg}");
}
