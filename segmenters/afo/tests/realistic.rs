//! `afo` at its defaults on simulated demonstrations with an approach and a
//! retreat (`[data.realism]`), rests between groups of strokes and a ±30 %
//! spread of the stroke durations (`[data.timing]`): every segment is one
//! repetition (nothing outside the active windows, no split, no merge),
//! both ends within 10 % of its duration (15 % next to a rest, see
//! [`matches`]); at most one of 15 strokes per trial is missed (measured:
//! 117 of 120; the miss is the first or last stroke of a group, where the
//! oscillator has not locked yet).

use taskframe_core::plugin::Segmenter;
use taskframe_core::segmentation::check_segments;
use taskframe_core::Trial;
use taskframe_data_simulated::realism::RealismParams;
use taskframe_data_simulated::timing::TimingParams;
use taskframe_data_simulated::{simulate, SimParams, Task};
use taskframe_segmenter_afo::{AfoParams, AfoSegmenter};

/// Simulated trials of `task` recorded with a rest above the surface, an
/// approach before and a retreat after the repetitions (`[data.realism]`),
/// rests between groups of five strokes and a ±30 % spread of the
/// repetitions' durations (`[data.timing]`).
pub fn realistic(task: Task, seed: u64) -> Vec<Trial> {
    let sim = SimParams {
        task,
        seed,
        repetitions: 15,
        timing: Some(TimingParams {
            rest_s: 2.5,
            rest_every: 5,
            duration_spread: 0.3,
        }),
        realism: Some(RealismParams {
            rest_s: 1.0,
            approach_s: 1.5,
            retreat_s: 1.5,
            lift_m: 0.15,
            ..RealismParams::default()
        }),
        ..SimParams::default()
    };
    simulate(&sim)
}

/// Matches `segs` to `truth` (each segment to the repetition it overlaps
/// most): the problems (a segment matching no repetition, two segments on
/// one repetition, an end further than `tol` of the repetition's duration
/// or `tol_rest` for an end next to a rest), the number of repetitions
/// found, and the largest end error as a fraction of the duration.
///
/// Why the rest allowance: a stroke that stops at its turning point for a
/// rest is flat there to fourth order (the hand decelerates to zero speed
/// where the position is extreme), so the last ~8–10 % of the stroke lie
/// within the noise of its final position; where in that stretch "the
/// stroke ended" cannot be read from the motion. Measured worst at the
/// defaults: 11.5 %.
pub fn matches(
    name: &str,
    segs: &[[f64; 2]],
    truth: &[[f64; 2]],
    tol: f64,
    tol_rest: f64,
) -> (Vec<String>, usize, f64) {
    let mut out = Vec::new();
    let mut worst: f64 = 0.0;
    let mut used = vec![false; truth.len()];
    for s in segs {
        let ov = |t: &[f64; 2]| (s[1].min(t[1]) - s[0].max(t[0])).max(0.0);
        let Some((i, t)) = truth
            .iter()
            .enumerate()
            .filter(|(_, t)| ov(t) > 0.0)
            .max_by(|a, b| ov(a.1).total_cmp(&ov(b.1)))
        else {
            out.push(format!("{name}: segment {s:?} matches no repetition"));
            continue;
        };
        if std::mem::replace(&mut used[i], true) {
            out.push(format!(
                "{name}: segment {s:?} is a second one on repetition {t:?}"
            ));
        }
        let d = t[1] - t[0];
        let rest_before = i == 0 || truth[i - 1][1] < t[0] - 0.05;
        let rest_after = i + 1 == truth.len() || truth[i + 1][0] > t[1] + 0.05;
        for (e, rest) in [
            ((s[0] - t[0]).abs() / d, rest_before),
            ((s[1] - t[1]).abs() / d, rest_after),
        ] {
            worst = worst.max(e);
            if e > if rest { tol_rest } else { tol } {
                out.push(format!(
                    "{name}: segment {s:?} vs repetition {t:?} ({:.1} %{})",
                    100.0 * e,
                    if rest { ", next to a rest" } else { "" }
                ));
            }
        }
    }
    (out, used.iter().filter(|u| **u).count(), worst)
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
                let (bad, n, worst) = matches(&name, &segs, truth, 0.1, 0.15);
                println!(
                    "{name}: {n} of {} found, worst end error {:.1} %",
                    truth.len(),
                    100.0 * worst
                );
                problems.extend(bad);
                found += n;
                total += truth.len();
                // Measured: at most one stroke of 15 missed per trial.
                if n + 1 < truth.len() {
                    problems.push(format!("{name}: only {n} of {} found", truth.len()));
                }
                assert!(!r.active.is_empty(), "{name}: no active window");
                assert!(r.quality.iter().all(|q| q.is_finite()));
            }
        }
    }
    assert!(problems.is_empty(), "{}", problems.join("\n"));
    // Measured 117 of 120.
    assert!(found * 100 >= 97 * total, "{found} of {total}");
}
