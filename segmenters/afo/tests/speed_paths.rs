//! The shortcuts of the segmenter's fast paths give the results of the
//! plain computation bit for bit: the report (which reuses the choice's
//! coarse velocity and periods and scores force columns only when one can
//! be chosen) against each trial analysed on its own from `choose()`; the
//! error of a trial that fails after a choice made without the force
//! columns still lists them; `Afo::step_all` against `Afo::step`.

use std::f64::consts::TAU;

use taskframe_core::plugin::Segmenter;
use taskframe_data_simulated::scenarios::realistic_segmentation;
use taskframe_data_simulated::{simulate, SimParams, Task};
use taskframe_segmenter_afo::{Afo, AfoConfig, AfoParams, AfoSegmenter};

/// Bits of every bound and quality figure.
fn bits(segs: &[taskframe_core::Segment], q: &[f64]) -> Vec<u64> {
    segs.iter()
        .flat_map(|s| [s.start.to_bits(), s.end.to_bits()])
        .chain(q.iter().map(|v| v.to_bits()))
        .collect()
}

#[test]
fn report_equals_the_analysis_of_each_trial_from_the_full_choice() {
    let mut checked = 0;
    // (Not drilling: a force chosen for its pulses starts from the period
    // of its thinned level found by the choice, which `analyze` alone does
    // not compute.)
    for (task, seed) in [(Task::Wiping, 7), (Task::Sawing, 11), (Task::Contour, 1)] {
        let trials = simulate(&realistic_segmentation(task, seed));
        let s = AfoSegmenter::new(AfoParams::default());
        let choice = s.choose(&trials).unwrap();
        assert!(!choice.pulses, "{task:?}");
        // The full choice scores the force columns too.
        assert!(
            choice.tried.iter().any(|(n, _)| n == "fx"),
            "{task:?}: {}",
            choice.tried_text()
        );
        let report = s.segment_report(&trials).unwrap();
        assert_eq!(report.trials.len(), trials.len());
        for (t, r) in trials.iter().zip(&report.trials) {
            let a = s.analyze(t, &choice).unwrap();
            assert_eq!(r.signal, choice.name);
            assert_eq!(r.period_s.map(f64::to_bits), Some(a.period_s.to_bits()));
            assert!(!a.segments.is_empty(), "{task:?} {}", t.name);
            assert_eq!(
                bits(&r.segments, &r.quality),
                bits(&a.segments, &a.quality),
                "{task:?} trial {}",
                t.name
            );
            assert_eq!(r.rejected, a.rejected, "{task:?} trial {}", t.name);
            checked += 1;
        }
    }
    assert!(checked >= 6, "{checked}");
}

/// Wiping repeats clearly in its motion (strength 0.89 ≥ 1 − FORCE_MARGIN),
/// so no force column can be chosen and the report does not score them;
/// a trial that then fails (here: its period is too fast for `rate_hz`)
/// still gets the error that lists every candidate, force columns with
/// their strengths included, as `choose` lists them.
#[test]
fn an_error_after_a_choice_without_force_columns_lists_them() {
    let trials = simulate(&SimParams::default());
    let s = AfoSegmenter::new(AfoParams {
        rate_hz: 10.0,
        ..AfoParams::default()
    });
    let choice = s.choose(&trials).unwrap();
    let x = choice.tried.iter().find(|c| c.0 == "x").unwrap().1.unwrap();
    assert!(x >= 0.7, "{x}");
    let msg = s.segment(&trials).unwrap_err().to_string();
    println!("{msg}");
    assert!(msg.contains("above rate_hz/20"), "{msg}");
    assert!(
        msg.contains(&format!("signals tried: {}", choice.tried_text())),
        "{msg}"
    );
    assert!(msg.contains("fx (strength 0.88"), "{msg}");
}

#[test]
fn step_all_equals_stepping_sample_by_sample() {
    let y: Vec<f64> = (0..5000)
        .map(|k| {
            let t = k as f64 * 0.005;
            (TAU * 1.1 * t).sin()
                + 0.3 * (TAU * 3.3 * t).cos()
                + if k == 1234 { f64::NAN } else { 0.0 }
        })
        .collect();
    for m in [1usize, 3, 5, 8] {
        let cfg = AfoConfig::scaled(0.9, 30.0, 2.0, m);
        let mut a = Afo::new(cfg);
        for &v in &y {
            a.step(v, 0.005);
        }
        let mut b = Afo::new(cfg);
        b.step_all(&y, 0.005);
        assert_eq!(a, b, "M = {m}");
        assert!(
            a.frequency_hz() > 0.9 && a.frequency_hz() < 1.3,
            "{}",
            a.frequency_hz()
        );
    }
}
