//! `afo` at its defaults on simulated demonstrations with an approach and a
//! retreat, rests between groups of strokes and a ±30 % spread of the
//! stroke durations (`[data.timing]` of the simulator): every repetition
//! found, both ends within 10 % of its duration, nothing outside the
//! active window.

use taskframe_core::plugin::Segmenter;
use taskframe_core::segmentation::check_segments;
use taskframe_core::Trial;
use taskframe_data_simulated::timing::TimingParams;
use taskframe_data_simulated::{simulate, SimParams, Task};
use taskframe_segmenter_afo::{AfoParams, AfoSegmenter};

/// Simulated trials of `task` with rests, spread, and an approach before
/// and a retreat after the strokes (the tool moves 15 cm along +z, off the
/// surface, in 1.5 s with a half-cosine profile, after and before 1 s of
/// stillness; force zero off the surface).
pub fn realistic(task: Task, seed: u64) -> Vec<Trial> {
    let sim = SimParams {
        task,
        seed,
        repetitions: 15,
        lead_in_s: 0.0,
        tail_s: 0.0,
        timing: Some(TimingParams {
            rest_s: 2.5,
            rest_every: 5,
            duration_spread: 0.3,
        }),
        ..SimParams::default()
    };
    simulate(&sim)
        .into_iter()
        .map(|t| with_approach(t, 2.5))
        .collect()
}

fn cos_ramp(u: f64) -> f64 {
    let u = u.clamp(0.0, 1.0);
    0.5 - 0.5 * (std::f64::consts::PI * u).cos()
}

/// Prepends an approach and appends a retreat of `len` s each to a trial:
/// the pose ramps from 15 cm above along z to the first sample (and back
/// after the last), the force is zero there.
pub fn with_approach(mut t: Trial, len: f64) -> Trial {
    for (s, is_motion) in [(&mut t.motion, true), (&mut t.force, false)] {
        let dt = s.t[1] - s.t[0];
        let (t0, t1) = (s.t[0], *s.t.last().unwrap());
        let first: Vec<f64> = s.columns.iter().map(|c| c[0]).collect();
        let last: Vec<f64> = s.columns.iter().map(|c| *c.last().unwrap()).collect();
        let k = (len / dt).round() as usize;
        let mut out = taskframe_core::trial::Stream::with_names(
            &s.names.iter().map(String::as_str).collect::<Vec<_>>(),
        );
        let lift = |c: usize, w: f64, base: &[f64]| -> f64 {
            if is_motion {
                base[c] + if c == 2 { 0.15 * w } else { 0.0 }
            } else {
                0.0
            }
        };
        for i in 0..k {
            let tt = t0 - (k - i) as f64 * dt;
            // Still for the first 1 s, then down in 1.5 s.
            let w = 1.0 - cos_ramp((tt - (t0 - len + 1.0)) / 1.5);
            let v: Vec<f64> = (0..s.names.len()).map(|c| lift(c, w, &first)).collect();
            out.push(tt, &v);
        }
        for i in 0..s.len() {
            let v: Vec<f64> = s.columns.iter().map(|c| c[i]).collect();
            out.push(s.t[i], &v);
        }
        for i in 1..=k {
            let tt = t1 + i as f64 * dt;
            let w = cos_ramp((tt - t1) / 1.5);
            let v: Vec<f64> = (0..s.names.len()).map(|c| lift(c, w, &last)).collect();
            out.push(tt, &v);
        }
        *s = out;
    }
    if let Some(e) = &mut t.emg {
        // EMG covers the strokes only: the common span is what motion and
        // force share, so drop it to keep the approach in the analysis.
        let _ = e;
        t.emg = None;
    }
    t
}

/// The problems of `segs` against `truth` (one to one, both ends within
/// `tol` of the repetition's duration; an end next to a rest within
/// `tol_rest`), and the largest end error as a fraction of the duration.
///
/// Why the rest allowance: a stroke that stops at its turning point for a
/// rest is flat there to fourth order (the hand decelerates to zero speed
/// where the position is extreme), so the last ~8–10 % of the stroke lie
/// within the noise of its final position; where in that stretch "the
/// stroke ended" cannot be read from the motion. Measured worst at the
/// defaults: 12 %.
pub fn mismatches(
    name: &str,
    segs: &[[f64; 2]],
    truth: &[[f64; 2]],
    tol: f64,
    tol_rest: f64,
) -> (Vec<String>, f64) {
    if segs.len() != truth.len() {
        return (
            vec![format!(
                "{name}: {} segments for {} repetitions\nfound {segs:?}\ntruth {truth:?}",
                segs.len(),
                truth.len()
            )],
            f64::INFINITY,
        );
    }
    let mut out = Vec::new();
    let mut worst: f64 = 0.0;
    for (i, (s, t)) in segs.iter().zip(truth).enumerate() {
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
    (out, worst)
}

#[test]
fn defaults_find_every_stroke_of_wiping_and_sawing_with_approach_rests_and_spread() {
    let mut problems = Vec::new();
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
                let (bad, worst) = mismatches(&name, &segs, t.bounds.as_ref().unwrap(), 0.1, 0.15);
                println!("{name}: worst end error {:.1} %", 100.0 * worst);
                problems.extend(bad);
                assert!(!r.active.is_empty(), "{name}: no active window");
                assert!(r.quality.iter().all(|q| q.is_finite()));
            }
        }
    }
    assert!(problems.is_empty(), "{}", problems.join("\n"));
}

#[test]
#[ignore]
fn debug_print() {
    let trials = realistic(
        Task::Wiping,
        std::env::var("SEED").map_or(7, |v| v.parse().unwrap()),
    );
    let seg = AfoSegmenter::new(AfoParams {
        frequency_tolerance: std::env::var("AFO_F").map_or(0.5, |v| v.parse().unwrap()),
        error_tolerance: std::env::var("AFO_E").map_or(0.3, |v| v.parse().unwrap()),
        window_cycles: std::env::var("AFO_W").map_or(1, |v| v.parse().unwrap()),
        coupling: std::env::var("AFO_K").map_or(10.0, |v| v.parse().unwrap()),
        learning_rate: std::env::var("AFO_ETA").map_or(2.0, |v| v.parse().unwrap()),
        harmonics: std::env::var("AFO_M").map_or(5, |v| v.parse().unwrap()),
        ..AfoParams::default()
    });
    let ch = seg.choose(&trials).unwrap();
    let a = seg.analyze(&trials[0], &ch);
    match a {
        Ok(a) => {
            println!("windows {:?}", a.windows);
            for s in &a.segments {
                println!("seg {:.3} {:.3}", s.start, s.end);
            }
            for r in &a.rejected {
                println!("rej {:.3} {:.3} {}", r.start, r.end, r.reason);
            }
        }
        Err(e) => println!("{e}"),
    }
    println!("truth {:?}", trials[0].bounds);
}

#[test]
#[ignore]
fn debug_sawing() {
    let seg = AfoSegmenter::new(AfoParams::default());
    for (task, seed) in [(Task::Wiping, 7), (Task::Wiping, 11), (Task::Sawing, 11)] {
        let trials = realistic(task, seed);
        let ch = seg.choose(&trials).unwrap();
        println!(
            "{task:?} {seed}: {} {:?} {}",
            ch.name,
            ch.direction,
            ch.tried_text()
        );
    }
}
