//! `afo` at its defaults on a kinesthetic recording: the two trials that
//! `taskframe record` writes from `taskframe fri-emulator`'s simulated
//! demonstrator (`examples/kinesthetic-wiping.toml` as
//! `apps/taskframe/tests/record.rs` runs it; `tests/data/kinesthetic`),
//! each segmented alone as `taskframe record` does. The truth is the
//! emulator's guiding schedule (`common::kinesthetic_truth`,
//! `common::kinesthetic_strokes`), not afo.

mod common;

use taskframe_core::plugin::Segmenter;
use taskframe_segmenter_afo::{AfoParams, AfoSegmenter};

/// Every segment is one whole stroke (0.9–1.1 periods of the schedule)
/// inside the demonstration's strokes, ends within 10 % of the schedule's
/// repetitions (maximum to maximum of the commanded x); trial `low` gets
/// both of its repetitions, `high` at least the full-amplitude one. The
/// piece of the first, eased-in stroke that begins where the motion leaves
/// the rest (the cut cycle [1.91, 3.98] s split at x's first, small
/// maximum) is rejected as not swinging from extreme to extreme: it was
/// the 0.7 s fragment that turned record.rs's x axis to `free`.
#[test]
fn kinesthetic_wiping_gives_whole_strokes_inside_the_demonstration() {
    let trials = common::kinesthetic_trials();
    let seg = AfoSegmenter::new(AfoParams::default());
    let period = common::KIN_SCHEDULE[3];
    for (i, t) in trials.iter().enumerate() {
        let r = seg.segment_report(std::slice::from_ref(t)).unwrap();
        let r = &r.trials[0];
        assert_eq!(r.signal, "x", "{}", t.name);
        let s = common::score_trial(&t.name, t, r, 0.1);
        let missed = format!("{}: only {} of {} found", t.name, s.found, s.total);
        let other: Vec<&String> = s.problems.iter().filter(|p| **p != missed).collect();
        assert!(other.is_empty(), "{other:?}");
        assert_eq!(s.total, 2, "{}", t.name);
        let want = if t.name == "low" { 2 } else { 1 };
        assert!(s.found >= want, "{}: {} of {}", t.name, s.found, s.total);
        assert!(s.worst <= 0.1, "{}: worst end {}", t.name, s.worst);
        let strokes = common::kinesthetic_strokes(i);
        let (lo, hi) = (strokes[0][0], strokes[strokes.len() - 1][1]);
        for g in &r.segments {
            assert!(
                g.start >= lo - 0.1 * period && g.end <= hi + 0.1 * period,
                "{}: {g:?} outside the strokes [{lo:.3}, {hi:.3}]",
                t.name
            );
            let d = g.end - g.start;
            assert!(
                (0.9 * period..=1.1 * period).contains(&d),
                "{}: {g:?} is not one stroke",
                t.name
            );
        }
        if t.name == "low" {
            assert!(
                r.rejected.iter().any(|x| (x.start - 1.908).abs() < 0.01
                    && (x.end - 2.608).abs() < 0.01
                    && x.reason.contains("extreme to extreme")),
                "{:?}",
                r.rejected
            );
        }
    }
}

/// The schedule's truth: three strokes of 1.5 s per demonstration, the
/// first from 2.05 s (t0 0.05 s + rest 1.5 s + ramp 0.5 s); the x maxima
/// of the commanded ellipse 0.530, 1.875 and 3.331 s into the strokes.
#[test]
fn the_kinesthetic_truth_is_the_schedule() {
    let s = common::kinesthetic_strokes(0);
    assert_eq!(s.len(), 3);
    assert!((s[0][0] - 2.05).abs() < 1e-9 && (s[2][1] - 6.55).abs() < 1e-9);
    let h = common::kinesthetic_strokes(1);
    assert!((h[0][0] - 9.05).abs() < 1e-9, "{h:?}");
    let t = common::kinesthetic_truth(0);
    assert_eq!(t.len(), 2, "{t:?}");
    for (got, want) in [t[0][0], t[0][1], t[1][1]]
        .iter()
        .zip([0.530, 1.875, 3.331])
    {
        assert!((got - 2.05 - want).abs() < 1e-3, "{t:?}");
    }
}
