//! `afo` at its defaults: a recording with no repetition fails with an
//! error that says what was tried, and on any recording the segments lie
//! inside it, in time order, without overlap (property test).

mod common;

use std::f64::consts::TAU;

use common::*;
use proptest::prelude::*;
use taskframe_core::plugin::Segmenter;
use taskframe_core::segmentation::check_segments;
use taskframe_core::Error;
use taskframe_segmenter_afo::{AfoParams, AfoSegmenter};

#[test]
fn defaults_on_a_recording_without_repetition_say_what_was_tried() {
    let mut t = trial("walk", &clock(100.0, 60.0), |_| 0.0);
    // A random walk on every channel: nothing repeats.
    let mut rng = Rng(17);
    for s in [&mut t.motion, &mut t.force] {
        for c in &mut s.columns {
            let mut acc = 0.0;
            for v in c.iter_mut() {
                acc += 0.001 * rng.normal();
                *v = acc;
            }
        }
    }
    let e = AfoSegmenter::new(AfoParams::default())
        .segment(&[t])
        .unwrap_err();
    let msg = e.to_string();
    println!("{msg}");
    assert!(matches!(e, Error::Stage { .. }), "{msg}");
    assert!(msg.contains("walk"), "{msg}");
    assert!(msg.contains("tried"), "{msg}");
    assert!(!msg.contains("inf") && !msg.contains("NaN"), "{msg}");
}

proptest! {
    #![proptest_config(ProptestConfig::with_cases(12))]
    /// Bursts of strokes of random frequency, rests of random length and
    /// noise: whatever is found lies inside the recording, in time order,
    /// without overlap.
    #[test]
    fn segments_never_overlap_lie_inside_and_are_in_order(
        seed in 0u64..1000,
        f in 0.5f64..2.0,
        rest_s in 0.0f64..6.0,
        noise in 0.0f64..0.02,
    ) {
        let mut rng = Rng(seed + 1);
        let dur = 30.0;
        let t = trial("p", &clock(100.0, dur), |t| {
            let resting = (10.0..10.0 + rest_s).contains(&t);
            let s = if resting { 0.0 } else { 0.1 * (TAU * f * t).sin() };
            s + noise * rng.normal()
        });
        if let Ok(segs) = AfoSegmenter::new(AfoParams::default()).segment(std::slice::from_ref(&t)) {
            let (a, b) = t.common_span();
            prop_assert!(check_segments(&segs[0], a, b).is_ok(), "{:?}", check_segments(&segs[0], a, b));
        }
    }
}
