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
