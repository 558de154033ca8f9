//! Behaviour of the `afo` oscillator and segmenter against known answers:
//! analytic signals with a known ground-truth phase.

mod common;

use std::f64::consts::{FRAC_PI_2, TAU};

use common::*;
use taskframe_core::params::{PluginParams, RecipeSource};
use taskframe_core::plugin::{BuildContext, Segmenter};
use taskframe_core::registry::Registry;
use taskframe_core::{Error, Trial};
use taskframe_segmenter_afo::*;

/// The oscillator as Petric et al. 2011 tune it (κ = 10) at 1 kHz with
/// strict convergence (3 cycles, 10 % frequency, 0.3 error): the defaults
/// before the ±30 % spread of real repetitions and the speed target made
/// them κ = 30, 200 Hz, 1 cycle, 100 %, 0.5. These tests measure the phase accuracy on analytic signals, which
/// that setting gives within 2 % of a period even forward only; the
/// defaults are tested on simulated demonstrations (tests/realistic.rs).
fn params(f: impl FnOnce(&mut AfoParams)) -> AfoParams {
    let mut p = AfoParams {
        coupling: 10.0,
        rate_hz: 1000.0,
        window_cycles: 3,
        frequency_tolerance: 0.1,
        error_tolerance: 0.3,
        ..AfoParams::default()
    };
    f(&mut p);
    p
}

/// Runs the segmenter on `x` of one trial.
fn run(trial: &Trial, p: AfoParams) -> TrialAnalysis {
    AfoSegmenter::new(p).analyze_trial(trial, "x").unwrap()
}

/// Worst start error (in periods) against the true wraps of `theta − offset`,
/// asserting a minimum number of segments.
fn worst_start_error(a: &TrialAnalysis, theta: impl Fn(f64) -> f64, dur: f64, offset: f64) -> f64 {
    let truth = phase_wraps(theta, -2.0, dur + 2.0, offset);
    let starts: Vec<f64> = a.segments.iter().map(|s| s.start).collect();
    start_errors(&starts, &truth)
        .into_iter()
        .fold(0.0, f64::max)
}

#[test]
fn clean_sine_frequency_error_below_1_percent_within_10_periods() {
    let f: f64 = 0.8;
    for hint in [0.6, 1.0] {
        let mut afo = Afo::new(AfoConfig::new(hint));
        let dt = 1e-3;
        let per = (1.0 / f / dt).round() as usize;
        let mut mean_err = Vec::new();
        for p in 0..10 {
            let mut sum = 0.0;
            for j in 0..per {
                let t = (p * per + j) as f64 * dt;
                let o = afo.step(2f64.sqrt() * (TAU * f * t).sin(), dt);
                sum += o.omega;
            }
            mean_err.push((sum / per as f64 / TAU / f - 1.0).abs());
        }
        // The hint is 25 % off: the first period is far off, the tenth
        // within 1 %.
        assert!(mean_err[0] > 0.01, "hint {hint}: {mean_err:?}");
        assert!(mean_err[9] < 0.01, "hint {hint}: {mean_err:?}");
        assert!((afo.frequency_hz() / f - 1.0).abs() < 0.01, "hint {hint}");
    }
}

#[test]
fn segment_starts_agree_with_true_period_starts() {
    let (f, dur) = (0.8, 40.0);
    let th = |t: f64| TAU * f * t + 0.7;
    let tr = trial("clean", &clock(200.0, dur), |t| 0.05 + 0.1 * th(t).sin());
    for passes in [1, 2] {
        // Rising zero crossing of the fundamental = wrap of θ_true.
        let a = run(
            &tr,
            params(|p| {
                p.passes = passes;
                p.start_at = StartAt::Rising;
            }),
        );
        assert!(a.segments.len() >= 25, "{}", a.segments.len());
        let e = worst_start_error(&a, th, dur, 0.0);
        assert!(e < 0.02, "passes {passes}: worst start error {e} periods");
        // Default: the maximum of the fundamental, θ_true = π/2.
        let a = run(&tr, params(|p| p.passes = passes));
        let e = worst_start_error(&a, th, dur, FRAC_PI_2);
        assert!(e < 0.02, "passes {passes}, maximum: {e}");
        // ... which is a quarter period away from the rising crossings.
        let e = worst_start_error(&a, th, dur, 0.0);
        assert!((e - 0.25).abs() < 0.02, "{e}");
        for s in &a.segments {
            assert!((s.duration() * f - 1.0).abs() < 0.02, "{s:?}");
        }
    }
}

#[test]
fn two_passes_keep_the_cycles_before_convergence() {
    let (f, dur) = (0.8, 40.0);
    let th = |t: f64| TAU * f * t;
    let tr = trial("clean", &clock(200.0, dur), |t| 0.1 * th(t).sin());
    let one = run(&tr, params(|p| p.passes = 1));
    let two = run(&tr, params(|p| p.passes = 2));
    // Forward only: nothing before convergence; backward: nearly every cycle.
    assert!(
        one.segments[0].start >= one.converged_at - 1.5 / f,
        "{one:?}"
    );
    assert!(one.converged_at > 2.0 / f);
    assert!(two.segments[0].start < 1.5 / f, "{:?}", two.segments[0]);
    let full = (dur * f).floor() as usize - 1;
    assert!(
        two.segments.len() >= full,
        "{} < {full}",
        two.segments.len()
    );
    assert!(two.segments.len() > one.segments.len());
    // No overlapping segments.
    for w in two.segments.windows(2) {
        assert!(w[1].start >= w[0].end - 0.05 / f, "{w:?}");
    }
}

#[test]
fn slow_frequency_drift_of_20_percent_is_tracked_within_2_percent() {
    // f(t) = f0 (1 + 0.2 sin(2π t / 50 s)): 0.64 to 0.96 Hz.
    let (f0, d, td, dur) = (0.8, 0.2, 50.0, 60.0);
    let th = move |t: f64| drift_phase(t, f0, d, td);
    let tr = trial("drift", &clock(200.0, dur), |t| 0.1 * th(t).sin());
    let truth = phase_wraps(th, -2.0, dur + 2.0, 0.0);
    for passes in [1, 2] {
        let a = run(
            &tr,
            params(|p| {
                p.passes = passes;
                p.start_at = StartAt::Rising;
            }),
        );
        assert!(a.segments.len() >= 30, "{}", a.segments.len());
        for s in &a.segments {
            // The true period around this segment: between the nearest true
            // wraps.
            let k = truth
                .iter()
                .position(|&w| w > s.start + 0.5 * s.duration())
                .unwrap();
            let true_period = truth[k] - truth[k - 1];
            let err = (s.duration() / true_period - 1.0).abs();
            assert!(err < 0.02, "passes {passes}: {s:?} vs {true_period}: {err}");
        }
        let e = worst_start_error(&a, th, dur, 0.0);
        assert!(e < 0.02, "passes {passes}: {e}");
    }
    // The oscillator's own Ω follows within 2 % once converged... when the
    // change per period is small: 20 % over 200 s.
    let td = 200.0;
    let mut afo = Afo::new(AfoConfig::new(f0));
    let dt = 1e-3;
    let mut worst: f64 = 0.0;
    let (mut sw, mut sf, mut n) = (0.0, 0.0, 0.0);
    for k in 0..(120.0 / dt) as usize {
        let t = k as f64 * dt;
        let f = f0 * (1.0 + d * (TAU * t / td).sin());
        let o = afo.step(2f64.sqrt() * drift_phase(t, f0, d, td).sin(), dt);
        sw += o.omega / TAU;
        sf += f;
        n += 1.0;
        if o.wrapped {
            if t > 15.0 {
                worst = worst.max((sw / sf - 1.0).abs());
            }
            (sw, sf) = (0.0, 0.0);
        }
    }
    assert!(n > 0.0 && worst < 0.02, "cycle-mean Ω error {worst}");
}

#[test]
fn robust_to_noise_amplitude_drift_and_harmonics() {
    let (f0, dur) = (0.8, 60.0);
    // (name, frequency drift, amplitude drift, 2nd harmonic, noise std) as
    // fractions of the amplitude; the fundamental always rises through 0 at
    // θ_true = 0.
    let cases = [
        ("noise 20 %", 0.0, 0.0, 0.0, 0.2, (0.02, 0.02)),
        ("amplitude ±40 %", 0.0, 0.4, 0.0, 0.0, (0.02, 0.02)),
        ("2nd harmonic 50 %", 0.0, 0.0, 0.5, 0.0, (0.02, 0.02)),
        ("harmonic + noise", 0.0, 0.0, 0.5, 0.2, (0.02, 0.02)),
        ("drift + amplitude", 0.2, 0.4, 0.0, 0.0, (0.02, 0.02)),
        // Everything at once: measured 1.2 % (1 pass); 3.0 % (2 passes) in
        // the cycles only the backward pass found (before the forward pass
        // converged), 1.4 % in the others.
        ("all", 0.2, 0.4, 0.5, 0.2, (0.02, 0.035)),
    ];
    for (name, d, amp, h2, noise, tol) in cases {
        let th = move |t: f64| drift_phase(t, f0, d, 50.0);
        let mut rng = Rng(11);
        let tr = trial(name, &clock(200.0, dur), |t| {
            let a = 0.1 * (1.0 + amp * (TAU * t / 37.0).sin());
            a * (th(t).sin() + h2 * (2.0 * th(t) + 1.0).sin()) + 0.1 * noise * rng.normal()
        });
        for passes in [1, 2] {
            let a = run(
                &tr,
                params(|p| {
                    p.passes = passes;
                    p.start_at = StartAt::Rising;
                }),
            );
            assert!(a.segments.len() >= 30, "{name}: {}", a.segments.len());
            let e = worst_start_error(&a, th, dur, 0.0);
            let tol = if passes == 1 { tol.0 } else { tol.1 };
            assert!(e < tol, "{name}, passes {passes}: {e}");
        }
    }
}

#[test]
fn uneven_clock_is_resampled() {
    let (f, dur) = (1.1, 30.0);
    let th = |t: f64| TAU * f * t;
    let mut rng = Rng(5);
    let mut times = vec![0.0];
    while *times.last().unwrap() < dur {
        let dt = 0.005 + 0.004 * rng.uniform();
        times.push(times.last().unwrap() + dt);
    }
    let tr = trial("jitter", &times, |t| 0.1 * th(t).sin());
    let a = run(&tr, params(|p| p.start_at = StartAt::Rising));
    assert!(a.segments.len() >= 25);
    let e = worst_start_error(&a, th, dur, 0.0);
    assert!(e < 0.02, "{e}");
}

#[test]
fn rest_periods_hold_no_segment() {
    let dur = 40.0;
    let mut rng = Rng(6);
    let rest = |t: f64| t < 10.0 || (22.0..28.0).contains(&t);
    let tr = trial("rest", &clock(200.0, dur), |t| {
        if rest(t) {
            0.001 * rng.normal()
        } else {
            0.1 * (TAU * 0.9 * (t - 10.0)).sin()
        }
    });
    for passes in [1, 2] {
        let a = run(&tr, params(|p| p.passes = passes));
        // 21 strokes in two bursts. Forward only, each burst's oscillator
        // must first converge (3 locked cycles): measured 8 kept; with the
        // backward pass 20 (all but the last, cut by the rest).
        let want = if passes == 1 { 8 } else { 20 };
        assert!(a.segments.len() >= want, "{}", a.segments.len());
        for s in &a.segments {
            let inside = |t: f64| rest(t) && rest(t - 0.05) && rest(t + 0.05);
            let mut t = s.start;
            while t < s.end {
                assert!(
                    !inside(t),
                    "passes {passes}: segment {s:?} reaches into a rest period"
                );
                t += 0.01;
            }
        }
    }
}

#[test]
fn non_periodic_signals_fail_with_a_clear_error() {
    let dur = 40.0;
    let mut rng = Rng(3);
    let white = trial("white", &clock(200.0, dur), |_| rng.normal());
    let mut rng = Rng(4);
    let mut acc = 0.0;
    let walk = trial("walk", &clock(200.0, dur), |_| {
        acc += rng.normal();
        acc
    });
    let mut rng = Rng(5);
    let mut lp = 0.0;
    let low = trial("low", &clock(200.0, dur), |_| {
        lp += 0.03 * (rng.normal() - lp);
        lp
    });
    let constant = trial("const", &clock(200.0, dur), |_| 0.3);
    for tr in [white, walk, low, constant] {
        for hint in [None, Some(1.0), Some(0.3)] {
            let e = AfoSegmenter::new(params(|p| p.frequency_hint_hz = hint))
                .analyze_trial(&tr, "x")
                .unwrap_err();
            let msg = e.to_string();
            let want = format!(
                "signal `x` of trial `{}` did not converge to a periodic motion; use `manual` or `dtw`",
                tr.name
            );
            assert!(msg.contains(&want), "{msg}");
            assert!(msg.starts_with("segmenter: signal `x`"), "{msg}");
            assert!(matches!(e, Error::Stage { .. }));
            // The typed error is kept as the source, with the same text.
            let src = std::error::Error::source(&e).expect("a source");
            let afo = src.downcast_ref::<AfoError>().expect("an AfoError");
            assert!(
                matches!(afo, AfoError::NotPeriodic { trial, .. } if *trial == tr.name),
                "{afo:?}"
            );
            assert_eq!(msg, format!("segmenter: {afo}"));
        }
    }
}

#[test]
fn default_signal_is_the_motion_axis_with_the_largest_variance() {
    let mk = |name: &str| {
        let mut tr = trial(name, &clock(100.0, 30.0), |t| 0.01 * (TAU * 0.5 * t).sin());
        // y moves most.
        tr.motion.columns[1] = tr.motion.t.iter().map(|t| 0.2 * (TAU * t).sin()).collect();
        tr
    };
    let trials = vec![mk("a"), mk("b")];
    let s = AfoSegmenter::new(AfoParams::default());
    assert_eq!(s.choose_signal(&trials).unwrap(), "y");
    let segs = s.segment(&trials).unwrap();
    assert_eq!(segs.len(), 2);
    for tr in &segs {
        assert!(tr.len() >= 25, "{}", tr.len());
        for s in tr {
            assert!((s.duration() - 1.0).abs() < 0.02, "{s:?}");
        }
    }
    // A force column works too.
    let s = AfoSegmenter::new(params(|p| p.signal = Some("fz".into())));
    let mut t2 = trials.clone();
    for t in &mut t2 {
        t.force.columns[2] = t
            .force
            .t
            .iter()
            .map(|t| -5.0 + (TAU * 0.7 * t).sin())
            .collect();
    }
    let segs = s.segment(&t2).unwrap();
    assert!((segs[0][3].duration() * 0.7 - 1.0).abs() < 0.02);
}

fn build(text: &str) -> Result<Box<dyn Segmenter>, taskframe_core::RecipeError> {
    let p = PluginParams {
        table_path: vec!["segmenter".into()],
        source: Some(RecipeSource::new("recipe.toml", text)),
        table: toml::Table::new(),
    };
    Registry::<dyn Segmenter>::get().build("afo", &p, &BuildContext::default())
}

#[test]
fn registered_and_built_from_a_recipe() {
    for (stage, name) in PLUGINS {
        assert_eq!(*stage, "segmenter");
        assert!(Registry::<dyn Segmenter>::get().names().contains(name));
    }
    let s = build("[data]\nplugin = \"recorded\"\n[segmenter]\nplugin = \"afo\"\nharmonics = 3\nstart_at = \"rising\"\n");
    assert!(s.is_ok());
}

#[test]
fn bad_parameters_name_the_key_and_line() {
    let cases = [
        (
            "signal = \"q\"",
            "signal",
            "available columns: x, y, z, rx, ry, rz, fx, fy, fz, tx, ty, tz",
        ),
        ("coupling = -1.0", "coupling", "must be > 0"),
        ("learning_rate = 0.0", "learning_rate", "must be > 0"),
        ("harmonics = 0", "harmonics", "1..=16"),
        ("passes = 3", "passes", "must be 1"),
        ("rate_hz = 1.0", "rate_hz", "10..=100000"),
        ("frequency_hint_hz = -2.0", "frequency_hint_hz", "> 0 Hz"),
        ("window_cycles = 0", "window_cycles", "1..=32"),
        ("error_tolerance = -0.1", "error_tolerance", "> 0"),
        ("min_amplitude = -1.0", "min_amplitude", ">= 0"),
    ];
    for (line, key, want) in cases {
        let text =
            format!("[data]\nplugin = \"recorded\"\n\n[segmenter]\nplugin = \"afo\"\n{line}\n");
        let e = build(&text).err().expect(line);
        let p = &e.problems[0];
        assert_eq!(p.location.line, Some(6), "{e}");
        assert_eq!(
            p.location.key.as_deref(),
            Some(&*format!("segmenter.{key}")),
            "{e}"
        );
        assert!(p.message.contains(want), "{e}");
    }
    // Unknown key and wrong type: the TOML parser's errors, with the line.
    let e = build("[segmenter]\nplugin = \"afo\"\ncoupeling = 1.0\n")
        .err()
        .unwrap();
    assert_eq!(e.problems[0].location.line, Some(3), "{e}");
    assert!(e.to_string().contains("coupeling"), "{e}");
    let e = build("[segmenter]\nplugin = \"afo\"\nstart_at = \"top\"\n")
        .err()
        .unwrap();
    assert_eq!(e.problems[0].location.line, Some(3), "{e}");
}

#[test]
fn a_signal_missing_from_a_trial_is_a_recipe_error_listing_its_columns() {
    let s = build("[segmenter]\nplugin = \"afo\"\nsignal = \"rx\"\n").unwrap();
    let tr = trial("t1", &clock(100.0, 10.0), |t| t.sin());
    let e = s.segment(&[tr]).unwrap_err();
    let Error::Recipe(r) = &e else { panic!("{e}") };
    assert_eq!(r.problems[0].location.line, Some(3), "{e}");
    assert!(
        r.problems[0]
            .message
            .contains("signal `rx` is not a column of trial `t1`; available: x, y, z, fx, fy, fz"),
        "{e}"
    );
}

#[test]
fn the_state_is_plain_data() {
    fn copy<T: Copy>() {}
    copy::<Afo>();
    copy::<ConvergenceMonitor>();
}

#[test]
fn without_the_motion_axes_the_automatic_signal_choice_fails_with_a_typed_error() {
    let mut t = trial("only-x", &clock(100.0, 20.0), |t| (TAU * 0.8 * t).sin());
    let mut motion = taskframe_core::trial::Stream::with_names(&["x"]);
    for (k, &tt) in t.motion.t.clone().iter().enumerate() {
        motion.push(tt, &[t.motion.column("x").unwrap()[k]]);
    }
    t.motion = motion;
    let e = AfoSegmenter::new(AfoParams::default())
        .choose(std::slice::from_ref(&t))
        .unwrap_err();
    assert_eq!(
        e.to_string(),
        "segmenter: afo: not every trial has the motion columns x, y, z; set `signal`"
    );
    let src = std::error::Error::source(&e).expect("a source");
    assert_eq!(
        src.downcast_ref::<AfoError>(),
        Some(&AfoError::NoMotionAxes)
    );
    // With `signal` set, the column is used.
    let s = AfoSegmenter::new(AfoParams {
        signal: Some("x".into()),
        ..AfoParams::default()
    });
    assert_eq!(s.choose_signal(std::slice::from_ref(&t)).unwrap(), "x");
}
