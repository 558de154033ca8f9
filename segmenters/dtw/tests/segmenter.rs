//! The `dtw` segmenter on drilling-like recordings with known bounds
//! (push-hold-release force pulses, rests between, phase durations ±15 %,
//! noise, motion at 120 Hz and force at 500 Hz), and its errors.

use taskframe_core::params::{PluginParams, RecipeSource};
use taskframe_core::plugin::{BuildContext, Segmenter};
use taskframe_core::registry::Registry;
use taskframe_core::{Error, Trial};
use taskframe_segmenter_dtw::segmenter::{Align, DtwParams, DtwSegmenter};
use taskframe_segmenter_dtw::synth::{drilling_phases, rests, DrillingSpec};

fn trials(n: u64) -> (Vec<Trial>, Vec<Vec<[f64; 4]>>) {
    (1..=n)
        .map(|s| {
            let spec = DrillingSpec {
                seed: 10 + s,
                reps: 8,
                ..Default::default()
            };
            drilling_phases(&spec, &format!("trial{s}"))
        })
        .unzip()
}

/// The defaults with the template given by each template trial's first
/// `[segments]` bound (these tests measure matching against a known
/// template; discovery is tested in tests/discover.rs).
fn given() -> DtwParams {
    DtwParams {
        template_from_bounds: true,
        ..DtwParams::default()
    }
}

fn recipe(body: &str) -> PluginParams {
    PluginParams {
        table_path: vec!["segmenter".into()],
        source: Some(RecipeSource::new(
            "recipe.toml",
            format!("[data]\nplugin = \"recorded\"\n\n[segmenter]\nplugin = \"dtw\"\n{body}template_from_bounds = true\n"),
        )),
        table: Default::default(),
    }
}

#[test]
fn finds_every_repetition_within_two_percent_and_none_in_rests() {
    let (ts, truth) = trials(3);
    let seg = DtwSegmenter::new(given()).unwrap();
    let found = seg.find(&ts).unwrap();
    for (k, (f, tr)) in found.iter().zip(&truth).enumerate() {
        assert_eq!(f.len(), tr.len(), "trial {k}: {f:?}");
        for (x, t) in f.iter().zip(tr) {
            let dur = t[3] - t[0];
            let (es, ee) = (x.segment.start - t[0], x.segment.end - t[3]);
            assert!(
                es.abs() <= 0.02 * dur && ee.abs() <= 0.02 * dur,
                "trial {k}: found [{}, {}], true [{}, {}] ({:.2} %, {:.2} %)",
                x.segment.start,
                x.segment.end,
                t[0],
                t[3],
                100.0 * es / dur,
                100.0 * ee / dur
            );
        }
        // No match inside a rest: overlap with any rest ≤ 2 % of the match.
        let bounds: Vec<[f64; 2]> = tr.iter().map(|p| [p[0], p[3]]).collect();
        for x in f {
            for r in rests(&bounds) {
                let ov = (x.segment.end.min(r[1]) - x.segment.start.max(r[0])).max(0.0);
                assert!(
                    ov <= 0.02 * x.segment.duration(),
                    "{x:?} overlaps rest {r:?}"
                );
            }
        }
    }
}

#[test]
fn without_the_activity_and_force_checks_the_threshold_is_what_rejects_rests() {
    let (ts, truth) = trials(2);
    let want: usize = truth.iter().map(Vec::len).sum();
    // At the full rate (no decimation) SPRING's loose matches reach into
    // the rests; the coarse search at the defaults happens not to.
    let loose = DtwSegmenter::new(DtwParams {
        threshold: 50.0,
        active_only: false,
        min_force_correlation: 0.0,
        template_samples: 0,
        ..given()
    })
    .unwrap();
    let found = loose.find(&ts).unwrap();
    let total: usize = found.iter().map(Vec::len).sum();
    assert!(
        total > want,
        "a loose threshold also accepts rests: {total} vs {want}"
    );
    let worst_rest = found.iter().flatten().filter(|f| f.distance > 0.5).count();
    assert!(worst_rest > 0);
    // With the checks on (default), the same loose threshold keeps only the
    // repetitions: the matches in rests are rejected, each with its reason.
    let checked = DtwSegmenter::new(DtwParams {
        threshold: 50.0,
        template_samples: 0,
        ..given()
    })
    .unwrap();
    let (found, report) = checked.find_report(&ts).unwrap();
    let kept: usize = found.iter().map(Vec::len).sum();
    assert_eq!(kept, want);
    let rejected: Vec<_> = report.trials.iter().flat_map(|t| &t.rejected).collect();
    assert_eq!(rejected.len(), total - want, "{rejected:?}");
    for r in rejected {
        assert!(
            r.reason.contains("outside the active windows")
                || r.reason.contains("force profile disagrees"),
            "{r:?}"
        );
    }
    // Every true repetition scores far below the default threshold 0.5.
    let strict = DtwSegmenter::new(given()).unwrap().find(&ts).unwrap();
    assert!(strict.iter().flatten().all(|f| f.distance < 0.2));
}

#[test]
fn dtw_warp_is_monotone_and_recovers_the_phase_times() {
    let (ts, truth) = trials(2);
    let seg = DtwSegmenter::new(given()).unwrap();
    let found = seg.find(&ts).unwrap();
    // The template is trial 1's first repetition: its phase fractions.
    let t0 = truth[0][0];
    let tdur = t0[3] - t0[0];
    let frac = [(t0[1] - t0[0]) / tdur, (t0[2] - t0[0]) / tdur];
    let (mut worst_dtw, mut sum_dtw, mut sum_lin, mut count) = (0.0f64, 0.0, 0.0, 0.0);
    for (f, tr) in found.iter().zip(&truth) {
        for (x, t) in f.iter().zip(tr) {
            let s = &x.segment;
            let w = s.warp.as_ref().expect("align = dtw gives a warp");
            assert_eq!(w[0], s.start);
            assert_eq!(*w.last().unwrap(), s.end);
            assert!(w.windows(2).all(|p| p[1] >= p[0]), "monotone");
            // Template's hold start and release start land on this
            // repetition's own hold and release starts; compare with the
            // linear mapping of the same segment.
            let dur = t[3] - t[0];
            for (q, want) in frac.iter().zip([t[1], t[2]]) {
                let e_dtw = (s.time_at(*q) - want).abs() / dur;
                let e_lin = (s.start + q * s.duration() - want).abs() / dur;
                worst_dtw = worst_dtw.max(e_dtw);
                sum_dtw += e_dtw;
                sum_lin += e_lin;
                count += 1.0;
            }
        }
    }
    let (mean_dtw, mean_lin) = (sum_dtw / count, sum_lin / count);
    eprintln!(
        "phase-time error: dtw mean {mean_dtw:.4} worst {worst_dtw:.4}; linear mean {mean_lin:.4}"
    );
    assert!(worst_dtw <= 0.05, "worst dtw phase-time error {worst_dtw}");
    assert!(mean_dtw <= 0.015, "mean dtw phase-time error {mean_dtw}");
    assert!(
        mean_dtw < 0.6 * mean_lin,
        "dtw {mean_dtw} vs linear {mean_lin}"
    );
    let lin = DtwSegmenter::new(DtwParams {
        align: Align::Linear,
        ..given()
    })
    .unwrap()
    .segment(&ts)
    .unwrap();
    assert!(lin.iter().flatten().all(|s| s.warp.is_none()));
}

#[test]
fn registered_and_built_from_a_recipe() {
    let reg = Registry::<dyn Segmenter>::get();
    assert!(reg.names().contains(&"dtw"));
    assert_eq!(taskframe_segmenter_dtw::PLUGINS, &[("segmenter", "dtw")]);
    let p = recipe("threshold = 0.4\nalign = \"linear\"\nband = 0.2\nchannels = [\"z\", \"fz\"]\n");
    let s = reg.build("dtw", &p, &BuildContext::default()).unwrap();
    let (ts, truth) = trials(1);
    let segs = s.segment(&ts).unwrap();
    assert_eq!(segs[0].len(), truth[0].len());
}

fn line_of(e: &taskframe_core::RecipeError) -> Option<usize> {
    e.problems[0].location.line
}

#[test]
fn bad_params_are_errors_with_their_line() {
    let cases = [
        ("threshold = -1.0\n", 6, "threshold"),
        ("band = -0.5\n", 6, "band"),
        ("rate_hz = 0.0\n", 6, "rate_hz"),
        ("min_length = 1.5\n", 6, "min_length"),
        ("max_length = 0.5\n", 6, "max_length"),
        ("std_floor = 2.0\n", 6, "std_floor"),
        ("template = [3.0, 1.0]\n", 6, "template"),
        ("\nchannels = [\"z\", \"q\"]\n", 7, "q"),
        ("channels = [\"z\", \"z\"]\n", 6, "twice"),
        ("align = \"cubic\"\n", 6, "cubic"),
        ("normalize = \"global\"\n", 6, "global"),
        ("treshold = 0.3\n", 6, "treshold"),
        ("threshold = \"low\"\n", 6, ""),
    ];
    for (body, line, word) in cases {
        let e = DtwSegmenter::from_params(&recipe(body)).unwrap_err();
        assert_eq!(line_of(&e), Some(line), "{body}: {e}");
        assert!(e.to_string().contains(word), "{body}: {e}");
        assert!(e.to_string().contains("recipe.toml"), "{e}");
    }
}

fn recipe_error(
    r: Result<Vec<Vec<taskframe_core::Segment>>, Error>,
) -> taskframe_core::RecipeError {
    match r {
        Err(Error::Recipe(e)) => e,
        other => panic!("expected a recipe error, got {other:?}"),
    }
}

#[test]
fn data_dependent_errors_name_the_key_and_line() {
    let (mut ts, _) = trials(1);
    // No [segments] bounds and no `template`: the template is discovered.
    ts[0].bounds = None;
    let s = DtwSegmenter::from_params(&recipe("threshold = 0.5\n")).unwrap();
    assert_eq!(s.segment(&ts).unwrap()[0].len(), 8);
    // Template outside the recording.
    let s = DtwSegmenter::from_params(&recipe("template = [1.0, 900.0]\n")).unwrap();
    let e = recipe_error(s.segment(&ts));
    assert!(e.to_string().contains("outside the recording"), "{e}");
    assert_eq!(line_of(&e), Some(6));
    // Unknown trial.
    let s = DtwSegmenter::from_params(&recipe(
        "template = [1.0, 3.0]\ntemplate_trial = \"nope\"\n",
    ))
    .unwrap();
    let e = recipe_error(s.segment(&ts));
    assert!(
        e.to_string().contains("nope") && e.to_string().contains("trial1"),
        "{e}"
    );
    assert_eq!(line_of(&e), Some(7));
    // A channel the trial does not have.
    let s = DtwSegmenter::from_params(&recipe(
        "template = [1.0, 3.0]\n\nchannels = [\"z\", \"rx\"]\n",
    ))
    .unwrap();
    let e = recipe_error(s.segment(&ts));
    assert!(
        e.to_string()
            .contains("unknown channel `rx` in trial `trial1`"),
        "{e}"
    );
    assert_eq!(line_of(&e), Some(8));
    // No match: a template cut from a rest-and-pulse region scored against
    // a threshold far too strict.
    let (ts, truth) = trials(1);
    let t = truth[0][1];
    let body = format!("template = [{}, {}]\nthreshold = 1e-9\n", t[0], t[3]);
    let s = DtwSegmenter::from_params(&recipe(&body)).unwrap();
    let e = recipe_error(s.segment(&ts));
    assert!(
        e.to_string()
            .contains("no repetition of the template found"),
        "{e}"
    );
    assert!(e.to_string().contains("lowest normalised distance"), "{e}");
    assert_eq!(line_of(&e), Some(7));
    // Template too short for the clock.
    let s = DtwSegmenter::from_params(&recipe("template = [1.0, 1.01]\n")).unwrap();
    let e = recipe_error(s.segment(&ts));
    assert!(e.to_string().contains("at least 4"), "{e}");
}

#[test]
fn trial_normalisation_handles_a_different_force_level_and_sensor_bias() {
    let (mut ts, truth) = trials(2);
    // Trial 2 pushed 60 % harder, with a 5 N sensor bias on every force axis.
    for c in &mut ts[1].force.columns {
        c.iter_mut().for_each(|v| *v = 1.6 * *v + 5.0);
    }
    let template = DtwSegmenter::new(DtwParams {
        normalize: taskframe_segmenter_dtw::segmenter::Normalize::Template,
        ..given()
    })
    .unwrap();
    let r = template.find(&ts);
    let missed = match &r {
        Err(_) => true,
        Ok(f) => f[1].len() < truth[1].len(),
    };
    assert!(
        missed,
        "template statistics cannot see through the gain and bias"
    );
    let trial = DtwSegmenter::new(DtwParams {
        normalize: taskframe_segmenter_dtw::segmenter::Normalize::Trial,
        ..given()
    })
    .unwrap();
    let found = trial.find(&ts).unwrap();
    for (f, tr) in found.iter().zip(&truth) {
        assert_eq!(f.len(), tr.len());
        for (x, t) in f.iter().zip(tr) {
            let dur = t[3] - t[0];
            assert!(
                (x.segment.start - t[0]).abs() <= 0.02 * dur,
                "{x:?} vs {t:?}"
            );
            assert!((x.segment.end - t[3]).abs() <= 0.02 * dur, "{x:?} vs {t:?}");
        }
    }
}

#[test]
fn a_template_with_rest_at_its_ends_is_trimmed_to_the_action() {
    let (ts, truth) = trials(2);
    let t = truth[0][0];
    // Template with 0.6 s of rest before and 0.5 s after the repetition.
    let p = DtwParams {
        template: Some([t[0] - 0.6, t[3] + 0.5]),
        ..Default::default()
    };
    for (trim, ok) in [(true, true), (false, false)] {
        let s = DtwSegmenter::new(DtwParams {
            trim_rest: trim,
            ..p.clone()
        })
        .unwrap();
        let found = s.find(&ts).unwrap();
        let mut all_close = true;
        for (f, tr) in found.iter().zip(&truth) {
            all_close &= f.len() == tr.len();
            for (x, t) in f.iter().zip(tr) {
                let dur = t[3] - t[0];
                all_close &= (x.segment.start - t[0]).abs() <= 0.03 * dur
                    && (x.segment.end - t[3]).abs() <= 0.03 * dur;
            }
        }
        assert_eq!(all_close, ok, "trim_rest = {trim}");
    }
}

#[test]
fn velocity_matching_sees_through_a_drifting_position() {
    let (mut ts, truth) = trials(1);
    // The tool does not return: z drifts down 5 mm per repetition.
    let bounds = truth[0].clone();
    let motion = &mut ts[0].motion;
    for (t, z) in motion.t.iter().zip(&mut motion.columns[2]) {
        let done = bounds.iter().filter(|b| b[3] <= *t).count() as f64;
        *z -= 0.005 * done;
    }
    let pos = DtwSegmenter::new(given()).unwrap().find(&ts);
    let pos_found = pos.map_or(0, |f| f[0].len());
    assert!(
        pos_found < truth[0].len(),
        "position matching misses drifted repetitions"
    );
    let vel = DtwSegmenter::new(DtwParams {
        motion: taskframe_segmenter_dtw::segmenter::Motion::Velocity,
        ..given()
    })
    .unwrap()
    .find(&ts)
    .unwrap();
    assert_eq!(vel[0].len(), truth[0].len());
    // Differentiation over ±50 ms blurs the onsets: 4 % here, not 2 %.
    for (x, t) in vel[0].iter().zip(&truth[0]) {
        let dur = t[3] - t[0];
        assert!(
            (x.segment.start - t[0]).abs() <= 0.04 * dur,
            "{:?} {t:?}",
            x.segment.start
        );
        assert!(
            (x.segment.end - t[3]).abs() <= 0.04 * dur,
            "{:?} {t:?}",
            x.segment.end
        );
    }
}
