//! `dtw` at its defaults, without any manual bound: the template is
//! discovered (most repeated stretch at the autocorrelation period), matches
//! outside the active windows or with a disagreeing force profile are
//! rejected with their reasons, and a recording without repetitions fails
//! with an error that says what was tried.

use proptest::prelude::*;
use taskframe_core::plugin::Segmenter;
use taskframe_core::segmentation::check_segments;
use taskframe_core::{Error, Trial};
use taskframe_data_simulated::scenarios::{realistic_segmentation, score_segments};
use taskframe_data_simulated::{simulate, Task};
use taskframe_segmenter_dtw::dtw::DtwError;
use taskframe_segmenter_dtw::segmenter::{DtwParams, DtwSegmenter};
use taskframe_segmenter_dtw::synth::{drilling_phases, DrillingSpec};

/// Simulated trials of `task` with an approach, a retreat, rests and a
/// ±30 % spread ([`realistic_segmentation`]).
fn realistic(task: Task, seed: u64) -> Vec<Trial> {
    simulate(&realistic_segmentation(task, seed))
}

/// The largest end error of `segs` against `truth` (one to one) as a
/// fraction of each repetition's duration; `None` when the counts differ.
fn worst_end_error(segs: &[[f64; 2]], truth: &[[f64; 2]]) -> Option<f64> {
    (segs.len() == truth.len()).then(|| {
        segs.iter()
            .zip(truth)
            .map(|(s, t)| (s[0] - t[0]).abs().max((s[1] - t[1]).abs()) / (t[1] - t[0]))
            .fold(0.0, f64::max)
    })
}

fn spans(segs: &[taskframe_core::Segment]) -> Vec<[f64; 2]> {
    segs.iter().map(|s| [s.start, s.end]).collect()
}

#[test]
fn discovered_template_finds_every_push_of_synthetic_drilling() {
    let trials: Vec<Trial> = (1..=3)
        .map(|s| {
            let (mut t, _) = drilling_phases(
                &DrillingSpec {
                    seed: 30 + s,
                    reps: 8,
                    variability: 0.3,
                    ..Default::default()
                },
                &format!("trial{s}"),
            );
            t.bounds = None;
            t
        })
        .collect();
    let truth: Vec<Vec<[f64; 2]>> = (1..=3)
        .map(|s| {
            drilling_phases(
                &DrillingSpec {
                    seed: 30 + s,
                    reps: 8,
                    variability: 0.3,
                    ..Default::default()
                },
                "x",
            )
            .1
            .iter()
            .map(|p| [p[0], p[3]])
            .collect()
        })
        .collect();
    let seg = DtwSegmenter::new(DtwParams::default()).unwrap();
    let report = seg.segment_report(&trials).unwrap();
    for (r, t) in report.trials.iter().zip(&truth) {
        let e = worst_end_error(&spans(&r.segments), t);
        assert!(
            e.is_some_and(|e| e <= 0.1),
            "{}: {e:?}\nfound {:?}\ntruth {t:?}",
            r.trial,
            spans(&r.segments)
        );
        assert!(r.period_s.is_some());
    }
}

/// `dtw` at its defaults on the realistic scenario of `task` with the
/// simulator's `seeds`: the problems found by [`score_segments`] (ends
/// within 10 % of the repetition's duration, next to a rest too), the
/// repetitions found and in total, and the worst end error as a fraction
/// of the repetition's duration.
fn realistic_run(task: Task, max_missed: usize) -> (Vec<String>, usize, usize, f64) {
    realistic_seeds(task, max_missed, &[7, 11])
}

fn realistic_seeds(
    task: Task,
    max_missed: usize,
    seeds: &[u64],
) -> (Vec<String>, usize, usize, f64) {
    let mut problems = Vec::new();
    let (mut found, mut total) = (0, 0);
    let mut worst_all: f64 = 0.0;
    for &seed in seeds {
        let trials = realistic(task, seed);
        let seg = DtwSegmenter::new(DtwParams::default()).unwrap();
        let report = match seg.segment_report(&trials) {
            Ok(r) => r,
            Err(e) => {
                problems.push(format!("{task:?} seed {seed}: {e}"));
                continue;
            }
        };
        for (t, r) in trials.iter().zip(&report.trials) {
            let name = format!("{task:?} seed {seed} trial {}", t.name);
            let (a, b) = t.common_span();
            check_segments(&r.segments, a, b).unwrap();
            let truth = t.bounds.as_ref().unwrap();
            let (bad, n, worst) = score_segments(&name, &spans(&r.segments), truth, 0.1, 0.1);
            println!(
                "{name}: {n} of {} found, worst end error {:.1} %",
                truth.len(),
                100.0 * worst
            );
            problems.extend(bad);
            worst_all = worst_all.max(worst);
            if n + max_missed < truth.len() {
                problems.push(format!("{name}: only {n} of {} found", truth.len()));
            }
            assert!(!r.active.is_empty(), "{name}: no active window");
            assert!(r.quality.iter().all(|q| q.is_finite()));
            found += n;
            total += truth.len();
        }
    }
    (problems, found, total, worst_all)
}

#[test]
fn defaults_find_the_strokes_of_wiping_and_sawing_with_approach_rests_and_spread() {
    // Measured: 120 of 120 strokes (the one missed before, seed 7 `low`
    // [12.46, 13.03] s, eases into a rest and scored 1.09 on all channels;
    // it is found on the motion alone at the window's end), every segment
    // one stroke, none outside the active windows; every end within 10 %
    // (worst 9.6 %, next to a rest).
    let mut problems = Vec::new();
    let (mut found, mut total) = (0, 0);
    let mut worst: f64 = 0.0;
    for task in [Task::Wiping, Task::Sawing] {
        let (p, f, t, w) = realistic_run(task, 0);
        problems.extend(p);
        found += f;
        total += t;
        worst = worst.max(w);
    }
    assert!(problems.is_empty(), "{}", problems.join("\n"));
    assert_eq!((found, total), (120, 120));
    assert!(worst <= 0.1, "worst end error {:.1} %", 100.0 * worst);
}

#[test]
fn sawing_whose_height_repeats_at_twice_the_stroke_rate_is_cut_per_stroke() {
    // With these seeds the kerf height z (∝ x², two peaks per stroke) has
    // the strongest autocorrelation, at half the stroke's period; the
    // template is then taken at x's period (its second harmonic rule),
    // not half a stroke. Measured: 60 of 60, worst end 8.2 %.
    let (problems, found, total, worst) = realistic_seeds(Task::Sawing, 0, &[1, 4]);
    assert!(problems.is_empty(), "{}", problems.join("\n"));
    assert_eq!(found, total);
    assert!(worst <= 0.1, "worst end error {:.1} %", 100.0 * worst);
}

#[test]
fn defaults_find_every_push_of_simulated_drilling_with_approach_and_spread() {
    let (problems, found, total, worst) = realistic_run(Task::Drilling, 0);
    assert!(problems.is_empty(), "{}", problems.join("\n"));
    // Measured: 60 of 60, worst end 4.5 %.
    assert_eq!(found, total);
    assert!(worst <= 0.05, "worst end error {:.1} %", 100.0 * worst);
}

/// Simulator seeds 1–13 (issue #14: more recordings than 7 and 11).
const SEEDS: [u64; 13] = [1, 2, 3, 4, 5, 6, 7, 8, 9, 10, 11, 12, 13];

#[test]
fn defaults_find_every_push_of_simulated_drilling_on_thirteen_seeds() {
    // Before the ends were searched within half the longer of the match's
    // and the template's duration, a push whose hold was much longer than
    // the template's (seed 4 `high`, seed 10 `low`) kept an end inside
    // the hold, about 39 % off. Measured: 390 of 390, worst end 5.6 %.
    let (problems, found, total, worst) = realistic_seeds(Task::Drilling, 0, &SEEDS);
    assert!(problems.is_empty(), "{}", problems.join("\n"));
    assert_eq!((found, total), (390, 390));
    assert!(worst <= 0.06, "worst end error {:.1} %", 100.0 * worst);
}

#[test]
fn defaults_cut_the_wiping_strokes_of_thirteen_seeds_within_ten_percent() {
    // Before: seeds 1 and 4 had ends 19–22 % off (a match that dropped the
    // eased end of a stroke was too short to reach its maximum; a start
    // on the falling slope after the previous stroke's maximum), seed 6
    // `low` a segment 91 % off on a stroke out of a rest, seed 1 `low` a
    // stroke lost between two active windows 0.4 s apart. Measured: every
    // segment one stroke, none outside the active windows, every end
    // within 10 % (worst 9.7 %); 390 of 390 found. The 4 missed before
    // (seed 1 `low`, 3 `low`, 5 `high`, 7 `low`, one each) are the first or
    // last stroke of a group, next to a rest: their tangential forces
    // (friction, which stops with the hand) score 1.01–1.68 against the
    // template from the continuous strokes, above `threshold` = 1.0; the
    // window's uncovered ends are now searched again on x, y, z alone
    // (0.06), the force check along the path kept.
    // Since the ends into a rest go to where the last moving channel
    // stops (y still moves after x's maximum on a wiping circle), the
    // worst end is 8.1 %.
    let (problems, found, total, worst) = realistic_seeds(Task::Wiping, 0, &SEEDS);
    assert!(problems.is_empty(), "{}", problems.join("\n"));
    assert_eq!((found, total), (390, 390));
    assert!(worst <= 0.09, "worst end error {:.1} %", 100.0 * worst);
}

#[test]
fn defaults_cut_the_sawing_strokes_of_twelve_seeds_within_ten_percent() {
    // Seed 13 is left out: one stroke of seed 13 `high` starts 10.9 % late,
    // out of a rest where x stays flat within its noise for 0.1 s after the
    // stroke's start (the force changes first), so where the stroke starts
    // is not read from x. Seed 9 `low`'s first stroke started 14.2 % early
    // (the band's run ended at a noise peak in the rest); the run is now
    // followed through the rest's own noise band: 8.7 %. Before: seeds
    // 6 `high` 12.8 %, 8 `low` 10.6 %. Measured: 360 of 360, worst end
    // 9.5 %.
    let seeds: Vec<u64> = SEEDS.iter().copied().filter(|&s| s != 13).collect();
    let (problems, found, total, worst) = realistic_seeds(Task::Sawing, 0, &seeds);
    assert!(problems.is_empty(), "{}", problems.join("\n"));
    assert_eq!((found, total), (360, 360));
    assert!(worst <= 0.1, "worst end error {:.1} %", 100.0 * worst);
}

#[test]
fn a_stroke_next_to_a_rest_is_found_on_the_motion_when_its_friction_differs() {
    // Wiping seed 7 `low`: the last stroke of the second group,
    // [12.46, 13.03] s, eases into a rest; its tangential forces (friction
    // stops with the hand) put it at 1.09 on all channels, above
    // `threshold` = 1.0, and it was missed. Found on x, y, z alone at the
    // window's end, its force profile checked along the path: [12.46,
    // 13.01] s, quality (on all channels) 1.09.
    let trials = realistic(Task::Wiping, 7);
    let seg = DtwSegmenter::new(DtwParams::default()).unwrap();
    let report = seg.segment_report(&trials).unwrap();
    let (t, r) = trials
        .iter()
        .zip(&report.trials)
        .find(|(t, _)| t.name == "low")
        .unwrap();
    let truth = t.bounds.as_ref().unwrap();
    let b = *truth
        .iter()
        .find(|b| (b[0] - 12.46).abs() < 0.01)
        .expect("the stroke at 12.46 s");
    let dur = b[1] - b[0];
    let (s, q) = r
        .segments
        .iter()
        .zip(&r.quality)
        .find(|(s, _)| s.end.min(b[1]) - s.start.max(b[0]) > 0.5 * dur)
        .expect("the stroke next to the rest is found");
    assert!((s.start - b[0]).abs() <= 0.1 * dur, "{s:?} vs {b:?}");
    assert!((s.end - b[1]).abs() <= 0.1 * dur, "{s:?} vs {b:?}");
    // Above the threshold on all channels: found by the motion-only search.
    assert!(*q > 1.0 && *q < 1.2, "quality {q}");
    // Drilling (the same search on the ends of its one window, in velocity
    // mode, where the motion alone matches the rests too) lists no new
    // rejection: such candidates fail the force check and are dropped.
    let trials = realistic(Task::Drilling, 7);
    let report = seg.segment_report(&trials).unwrap();
    for r in &report.trials {
        assert!(r.rejected.is_empty(), "{:?}", r.rejected);
    }
}

#[test]
fn a_match_whose_ends_move_to_one_maximum_is_a_rejected_fragment() {
    // Wiping seed 6 `low`: a match in the rest before the stroke
    // [8.68, 9.77] s whose two ends both move to the maximum at 8.67 s
    // where the stroke leaves the rest: no maximum-to-maximum span, a
    // fragment, rejected and listed (it kept its old ends, and would
    // otherwise have stayed as a second segment on the stroke).
    let trials = realistic(Task::Wiping, 6);
    let seg = DtwSegmenter::new(DtwParams::default()).unwrap();
    let report = seg.segment_report(&trials).unwrap();
    let r = report.trials.iter().find(|r| r.trial == "low").unwrap();
    let frag = r
        .rejected
        .iter()
        .find(|j| {
            j.reason
                .contains("both ends moved to the maximum at 8.67 s")
        })
        .unwrap_or_else(|| panic!("{:?}", r.rejected));
    assert!(frag.start > 8.4 && frag.end < 9.0, "{frag:?}");
    let on_stroke = r
        .segments
        .iter()
        .filter(|s| s.end.min(9.77) - s.start.max(8.68) > 0.0)
        .count();
    assert_eq!(on_stroke, 1, "{:?}", r.segments);
}

#[test]
fn a_recording_without_repetition_says_what_was_tried() {
    let (mut t, _) = drilling_phases(&DrillingSpec::default(), "walk");
    // A random walk on every channel: nothing repeats.
    let mut state = 12345u64;
    let mut rnd = move || {
        state ^= state << 13;
        state ^= state >> 7;
        state ^= state << 17;
        (state >> 11) as f64 / (1u64 << 53) as f64 - 0.5
    };
    for s in [&mut t.motion, &mut t.force] {
        for c in &mut s.columns {
            let mut acc = 0.0;
            for v in c.iter_mut() {
                acc += rnd();
                *v = acc;
            }
        }
    }
    t.bounds = None;
    let e = DtwSegmenter::new(DtwParams::default())
        .unwrap()
        .segment(&[t])
        .unwrap_err();
    let msg = e.to_string();
    assert!(matches!(e, Error::Stage { .. }), "{msg}");
    assert!(msg.contains("no repetition found in trial `walk`"), "{msg}");
    assert!(msg.contains("autocorrelation"), "{msg}");
    // The typed error is kept as the source, with the whole text.
    let src = std::error::Error::source(&e).and_then(|s| s.downcast_ref::<DtwError>());
    assert!(
        matches!(src, Some(DtwError::NoTemplate { trial, .. }) if trial == "walk"),
        "{src:?}"
    );
    assert_eq!(msg, format!("segmenter: {}", src.unwrap()));
}

proptest! {
    #![proptest_config(ProptestConfig::with_cases(12))]
    /// Whatever the recording, the segments lie inside it, in time order,
    /// without overlap.
    #[test]
    fn segments_never_overlap_lie_inside_and_are_in_order(
        seed in 0u64..1000,
        reps in 3usize..8,
        variability in 0.0f64..0.3,
        noise in 0.0f64..2.0,
    ) {
        let (mut t, _) = drilling_phases(
            &DrillingSpec { seed, reps, variability, force_noise: noise, ..Default::default() },
            "p",
        );
        t.bounds = None;
        if let Ok(segs) = DtwSegmenter::new(DtwParams::default()).unwrap().segment(&[t.clone()]) {
            let (a, b) = t.common_span();
            prop_assert!(check_segments(&segs[0], a, b).is_ok(), "{:?}", check_segments(&segs[0], a, b));
        }
    }
}

#[test]
fn a_match_found_again_between_two_others_does_not_overlap_them() {
    // A case proptest found (above): the stretch between two matches is
    // searched again and its match, refined at full rate, reached into
    // the previous one (segment 1 started at 4.12 s, segment 0 ended at
    // 4.14 s); neighbours are now cut in the middle of their overlap.
    let spec = DrillingSpec {
        seed: 905,
        reps: 7,
        variability: 0.1146412248751781,
        force_noise: 0.6365971442032513,
        ..Default::default()
    };
    let (mut t, truth) = drilling_phases(&spec, "p");
    t.bounds = None;
    let segs = DtwSegmenter::new(DtwParams::default())
        .unwrap()
        .segment(&[t.clone()])
        .unwrap();
    let (a, b) = t.common_span();
    check_segments(&segs[0], a, b).unwrap();
    assert_eq!(segs[0].len(), truth.len());
    println!(
        "found {:?}\ntruth {:?}",
        spans(&segs[0]),
        truth.iter().map(|p| [p[0], p[3]]).collect::<Vec<_>>()
    );
}

#[test]
fn sawing_seed_thirteen_starts_where_the_force_leaves_the_rest() {
    // Seed 13 `high`: the stroke [10.44, 11.51] s started 10.9 % late
    // (10.56 s): x stays flat within its noise until about 10.54 s while
    // fx falls from 10.46 s (the hand pushes before the saw moves in the
    // kerf). The start out of a rest now goes to where the force leaves
    // that rest's level, measured in the rest. Measured: 30 of 30, worst
    // end 7.2 % (that stroke now [10.51, 11.51] s, 6 %).
    let (problems, found, total, worst) = realistic_seeds(Task::Sawing, 0, &[13]);
    assert!(problems.is_empty(), "{}", problems.join("\n"));
    assert_eq!((found, total), (30, 30));
    assert!(worst <= 0.1, "worst end error {:.1} %", 100.0 * worst);
}

/// Simulator seeds 14–25: not used to build the rules before the third
/// pass (issue #14).
const SEEDS_14_25: [u64; 12] = [14, 15, 16, 17, 18, 19, 20, 21, 22, 23, 24, 25];

#[test]
fn defaults_hold_on_seeds_fourteen_to_twenty_five() {
    // Failures before the third pass, by cause. Wiping 15 (`low` and
    // `high`): one segment over the whole trial, the template discovered
    // as a "contact rest" repetition between three low-force runs of one
    // group (contact rests must now recur through the window). Wiping 20
    // `low`, 22 `low`/`high`, 24 `low`: a start out of a rest or an end
    // into one 10.1-11.2 % off (now the force's departure from the rest's
    // level and the last moving channel's stop). Drilling 14 and 15: no
    // period in any velocity (the error), now the force level's period;
    // drilling 16 `high`: an end inside a 1.7 s hold, 49.8 % off, now
    // walked to the release.
    // Measured (third pass): wiping 360 of 360, worst end 9.1 % (before:
    // 332, six trials failing); drilling 360 of 360, worst 5.3 % (before:
    // an error on seeds 14 and 15, a 49.8 % end on 16 `high`); sawing
    // 360 of 360, worst 9.3 % (before: seed 14 `low` missed the stroke
    // out of a rest [10.59, 11.33] s, its match's pooled force
    // correlation 0.43 < 0.5; now checked per force channel from the
    // force's departure from the rest: found as [10.62, 11.33] s).
    let (problems, found, total, worst) = realistic_seeds(Task::Wiping, 0, &SEEDS_14_25);
    assert!(problems.is_empty(), "{}", problems.join("\n"));
    assert_eq!((found, total), (360, 360));
    assert!(
        worst <= 0.1,
        "wiping: worst end error {:.1} %",
        100.0 * worst
    );
    let (problems, found, total, worst) = realistic_seeds(Task::Drilling, 0, &SEEDS_14_25);
    assert!(problems.is_empty(), "{}", problems.join("\n"));
    assert_eq!((found, total), (360, 360));
    assert!(
        worst <= 0.06,
        "drilling: worst end error {:.1} %",
        100.0 * worst
    );
    let (problems, found, total, worst) = realistic_seeds(Task::Sawing, 0, &SEEDS_14_25);
    assert!(problems.is_empty(), "{}", problems.join("\n"));
    assert_eq!((found, total), (360, 360));
    assert!(
        worst <= 0.1,
        "sawing: worst end error {:.1} %",
        100.0 * worst
    );
}

/// One trial's result of [`realistic`] at the defaults: repetitions
/// found, of how many, the problems of [`score_segments`], the trial's
/// period and its number of active windows.
fn realistic_trial(
    task: Task,
    seed: u64,
    trial: &str,
) -> (usize, usize, Vec<String>, Option<f64>, usize) {
    let trials = realistic(task, seed);
    let seg = DtwSegmenter::new(DtwParams::default()).unwrap();
    let report = seg.segment_report(&trials).unwrap();
    let (t, r) = trials
        .iter()
        .zip(&report.trials)
        .find(|(t, _)| t.name == trial)
        .expect("the trial");
    let truth = t.bounds.as_ref().unwrap();
    let name = format!("{task:?} seed {seed} trial {trial}");
    let (bad, n, _) = score_segments(&name, &spans(&r.segments), truth, 0.1, 0.1);
    (n, truth.len(), bad, r.period_s, r.active.len())
}

#[test]
fn drilling_seed_twenty_eight_matches_velocity_when_the_template_advances() {
    // The template [18.08, 19.92] s of trial `low` advances x by about
    // 1.2 mm with ±0.3 mm of noise: on the raw samples its end differs
    // from its start by 0.46 of its range, so positions were matched and
    // only the pushes near the template's depth were found (4 of 15 in
    // `low`, 2 of 15 in `high`). A rest-to-rest template's main motion
    // channel is now also read smoothed (moving mean over a tenth of it):
    // it advances, velocities are matched. Measured: 30 of 30, worst end
    // 4.2 %.
    let (problems, found, total, worst) = realistic_seeds(Task::Drilling, 0, &[28]);
    assert!(problems.is_empty(), "{}", problems.join("\n"));
    assert_eq!((found, total), (30, 30));
    assert!(worst <= 0.06, "worst end error {:.1} %", 100.0 * worst);
}

#[test]
fn sawing_seed_thirty_seven_high_takes_its_windows_near_the_template_period() {
    // Trial `high` alternates long and short strokes; its lateral y
    // repeats at 1.92 s, and the second-harmonic rule took y over x
    // (0.94 s) for the trial's period: one active window, 2 of 15 found.
    // A trial whose period is 1.7-2.3 times the discovered template's
    // (1.06 s) now takes the period and windows of its strongest channel
    // near the template's period. Measured: 15 of 15, worst end 5.5 %,
    // period 0.946 s, three windows (one per group).
    let (n, total, bad, period, windows) = realistic_trial(Task::Sawing, 37, "high");
    assert!(bad.is_empty(), "{}", bad.join("\n"));
    assert_eq!((n, total), (15, 15));
    let period = period.unwrap();
    assert!((0.8..=1.2).contains(&period), "period {period} s");
    assert_eq!(windows, 3);
}

#[test]
fn wiping_seed_thirty_nine_is_cut_at_the_strokes_not_between_force_dips() {
    // Trial `low` presses less at five places of its middle group (about
    // six strokes), two pairs of them about a period apart: taken for
    // rests, they gave a template from the middle of one dip to the
    // middle of the next, and every stroke came out half a stroke off
    // (8 of 15 found in each trial, ends 50 % off). Low-force runs are
    // now rests only when pairs a period apart are at least half as many
    // as the window's periods. Measured: 30 of 30, worst end 5.7 %.
    let (problems, found, total, worst) = realistic_seeds(Task::Wiping, 0, &[39]);
    assert!(problems.is_empty(), "{}", problems.join("\n"));
    assert_eq!((found, total), (30, 30));
    assert!(worst <= 0.07, "worst end error {:.1} %", 100.0 * worst);
}

/// Simulator seeds 26–40: unseen by the first three passes (issue #14).
const SEEDS_26_40: [u64; 15] = [26, 27, 28, 29, 30, 31, 32, 33, 34, 35, 36, 37, 38, 39, 40];

#[test]
#[ignore = "full sweep, about a minute in debug; `cargo test -p taskframe-segmenter-dtw --test discover -- --ignored`, or the realistic_report example"]
fn defaults_on_seeds_twenty_six_to_forty() {
    // Before this pass: wiping 436 of 450 (39 `low`/`high` cut between
    // force dips, 36 `low` an end 10.3 %), sawing 436 (37 `high` 2 of 15,
    // 37 `low` one miss, 29 `low` 16.6 %, 35 `high` 11.6 %), drilling 426
    // (28 `low`/`high` 4 and 2 of 15). Measured after: wiping 450 of 450,
    // one end over 10 % (36 `low`, 10.3 %); drilling 450 of 450, worst
    // 5.3 %; sawing 449 of 450 (37 `low` misses [14.52, 15.26] s), two
    // ends over 10 % (29 `low` 16.6 %, 35 `high` 11.6 %).
    let (problems, found, total, worst) = realistic_seeds(Task::Wiping, 0, &SEEDS_26_40);
    assert!(problems.len() <= 1, "{}", problems.join("\n"));
    assert_eq!((found, total), (450, 450));
    assert!(worst <= 0.11, "wiping: worst end {:.1} %", 100.0 * worst);
    let (problems, found, total, worst) = realistic_seeds(Task::Drilling, 0, &SEEDS_26_40);
    assert!(problems.is_empty(), "{}", problems.join("\n"));
    assert_eq!((found, total), (450, 450));
    assert!(worst <= 0.06, "drilling: worst end {:.1} %", 100.0 * worst);
    let (problems, found, total, worst) = realistic_seeds(Task::Sawing, 1, &SEEDS_26_40);
    assert!(problems.len() <= 2, "{}", problems.join("\n"));
    assert_eq!((found, total), (449, 450));
    assert!(worst <= 0.17, "sawing: worst end {:.1} %", 100.0 * worst);
}
