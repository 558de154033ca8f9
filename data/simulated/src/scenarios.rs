//! Named simulator scenarios shared by tests of several crates, so that a
//! scenario is written once.

use crate::realism::RealismParams;
use crate::timing::TimingParams;
use crate::{SimParams, Task};

/// The realistic-segmentation scenario of issue #14 ("Real recordings II"):
/// two trials of `task` with 15 repetitions, recorded with a 1 s rest above
/// the surface, a 1.5 s approach before and a 1.5 s retreat after the
/// repetitions (15 cm lift, `[data.realism]`), a 2.5 s rest after every
/// fifth stroke and a ±30 % spread of the repetitions' durations
/// (`[data.timing]`; drilling has its own rests between pushes). The
/// ground-truth bounds of each trial are the repetitions' motion only.
pub fn realistic_segmentation(task: Task, seed: u64) -> SimParams {
    SimParams {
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
    }
}

/// The ten-minute speed scenario of `afo` (issue #14, "Speed"): one trial
/// of 600 wiping strokes, motion at 100 Hz, no EMG, a 2.5 s rest after
/// every fifth stroke and a ±30 % spread of the durations (772 s). Used by
/// `segmenters/afo`'s `ten_minutes` bench and its `fingerprint` example.
pub fn ten_minutes_wiping() -> SimParams {
    SimParams {
        trials: 1,
        repetitions: 600,
        emg: false,
        timing: Some(TimingParams {
            rest_s: 2.5,
            rest_every: 5,
            duration_spread: 0.3,
        }),
        ..SimParams::default()
    }
}

/// The ten-minute speed scenario of `dtw` (issue #14, "Speed"): one trial
/// of 170 drilling pushes (about 10 minutes), no EMG, durations spread
/// ±30 % (drilling has its own rests between pushes). Used by
/// `segmenters/dtw`'s `ten_minutes` bench and its `output_hash` and
/// `ten_minutes_profile` examples.
pub fn ten_minutes_drilling() -> SimParams {
    SimParams {
        task: Task::Drilling,
        trials: 1,
        repetitions: 170,
        emg: false,
        timing: Some(TimingParams {
            duration_spread: 0.3,
            ..TimingParams::default()
        }),
        ..SimParams::default()
    }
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
pub fn score_segments(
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
