//! The rest level of force pushes (drilling) does not depend on where the
//! recording starts and ends: a simulated drilling recording (approach,
//! retreat, rests, ±30 % spread, as in `realistic.rs`) cut in the middle of
//! the hold of its second push and of its second-to-last push gives every
//! complete push (both ends within 10 % of its duration) and neither of the
//! two partial pushes as a cycle; the same with the force's sign flipped
//! (pushes to negative force), to the bit. At e0e22aa (rest level from
//! the first and last 5 %) the cut at 25 % / 75 % put the cuts in the
//! holds (9 or 10 of 11 found, ends up to 141 % off) and, negated, the cut
//! at the middle lost a push.

mod common;

use common::score_trial;
use taskframe_core::plugin::Segmenter;
use taskframe_core::trial::Stream;
use taskframe_core::Trial;
use taskframe_data_simulated::scenarios::realistic_segmentation;
use taskframe_data_simulated::{simulate, Task};
use taskframe_segmenter_afo::{AfoParams, AfoSegmenter};

/// The samples of `s` with `a <= t <= b`.
fn slice(s: &Stream, a: f64, b: f64) -> Stream {
    let keep: Vec<usize> = (0..s.t.len())
        .filter(|&k| s.t[k] >= a && s.t[k] <= b)
        .collect();
    Stream {
        t: keep.iter().map(|&k| s.t[k]).collect(),
        names: s.names.clone(),
        columns: s
            .columns
            .iter()
            .map(|c| keep.iter().map(|&k| c[k]).collect())
            .collect(),
    }
}

/// `trial` cut at the fraction `at[0]` of its second push and `at[1]` of its
/// second-to-last one (0.25 to 0.75 lie in the hold: push 0.4 s, hold
/// 1.2 s, release 0.3 s), with the complete pushes as its bounds; also the
/// two partial pushes' spans.
fn cut_mid_push(trial: &Trial, at: [f64; 2]) -> (Trial, [[f64; 2]; 2]) {
    let bounds = trial.bounds.clone().unwrap();
    let n = bounds.len();
    assert!(n >= 6, "{} pushes", n);
    let within = |b: [f64; 2], f: f64| b[0] + f * (b[1] - b[0]);
    let (a, b) = (within(bounds[1], at[0]), within(bounds[n - 2], at[1]));
    let mut cut = trial.clone();
    cut.motion = slice(&trial.motion, a, b);
    cut.force = slice(&trial.force, a, b);
    if let Some(e) = &mut cut.emg {
        e.stream = slice(&e.stream, a, b);
    }
    cut.bounds = Some(bounds[2..n - 2].to_vec());
    (cut, [[a, bounds[1][1]], [bounds[n - 2][0], b]])
}

/// Segments the trials of drilling `seed` cut at `at` ([`cut_mid_push`];
/// force negated when `flip`) and returns the problems found, and (found,
/// total) complete pushes, and the segments of each trial.
type Checked = (Vec<String>, usize, usize, Vec<Vec<[f64; 2]>>);
fn check(seed: u64, at: [f64; 2], flip: bool) -> Checked {
    let mut problems = Vec::new();
    let (mut found, mut total) = (0, 0);
    let full = simulate(&realistic_segmentation(Task::Drilling, seed));
    let mut trials = Vec::new();
    let mut partial = Vec::new();
    for t in &full {
        let (mut c, p) = cut_mid_push(t, at);
        if flip {
            for col in &mut c.force.columns {
                for v in col.iter_mut() {
                    *v = -*v;
                }
            }
        }
        trials.push(c);
        partial.push(p);
    }
    let seg = AfoSegmenter::new(AfoParams::default());
    let choice = seg.choose(&trials).unwrap();
    assert_eq!(choice.name, "fx", "{}", choice.tried_text());
    assert!(choice.pulses, "seed {seed} {at:?} flip {flip}");
    let report = seg.segment_report(&trials).unwrap();
    let mut all = Vec::new();
    for ((t, r), parts) in trials.iter().zip(&report.trials).zip(&partial) {
        let name = format!(
            "drilling seed {seed} cut at {at:?} flip {flip} trial {}",
            t.name
        );
        let segs: Vec<[f64; 2]> = r.segments.iter().map(|s| [s.start, s.end]).collect();
        // A segment on a partial push matches no (complete) push: a problem.
        let s = score_trial(&name, t, r, 0.1);
        println!(
            "{name}: {} of {} found, worst end error {:.1} %, {} rejected",
            s.found,
            s.total,
            100.0 * s.worst,
            r.rejected.len()
        );
        problems.extend(s.problems);
        found += s.found;
        total += s.total;
        for p in parts {
            for s in &segs {
                let ov = s[1].min(p[1]) - s[0].max(p[0]);
                if ov > 0.0 {
                    problems.push(format!("{name}: segment {s:?} on the partial push {p:?}"));
                }
            }
            for rj in &r.rejected {
                if rj.end.min(p[1]) > rj.start.max(p[0]) && rj.reason.trim().is_empty() {
                    problems.push(format!("{name}: rejected {rj:?} without a reason"));
                }
            }
        }
        all.push(segs);
    }
    (problems, found, total, all)
}

/// Where the recordings are cut: in the middle of the holds, and early in
/// the first hold and late in the last one (the recording's first and last
/// 5 % then lie mostly in a hold).
const CUTS: [[f64; 2]; 2] = [[0.5, 0.5], [0.25, 0.75]];

#[test]
fn drilling_cut_mid_push_gives_every_complete_push_and_no_partial_one() {
    let mut problems = Vec::new();
    let (mut found, mut total) = (0, 0);
    for seed in [7, 11] {
        for at in CUTS {
            let (p, f, t, _) = check(seed, at, false);
            problems.extend(p);
            found += f;
            total += t;
        }
    }
    assert!(
        problems.is_empty(),
        "{}",
        problems[..problems.len().min(20)].join("\n")
    );
    assert_eq!(found, total);
    assert!(total >= 80, "{total}");
}

#[test]
fn drilling_cut_mid_push_with_negative_force_works_the_same() {
    let mut problems = Vec::new();
    let (mut found, mut total) = (0, 0);
    for seed in [7, 11] {
        for at in CUTS {
            let (p, f, t, segs) = check(seed, at, true);
            // The negated force is negated exactly before the oscillator:
            // the very same cycles.
            assert_eq!(segs, check(seed, at, false).3, "seed {seed} {at:?}");
            problems.extend(p);
            found += f;
            total += t;
        }
    }
    assert!(
        problems.is_empty(),
        "{}",
        problems[..problems.len().min(20)].join("\n")
    );
    assert_eq!(found, total);
    assert!(total >= 80, "{total}");
}
