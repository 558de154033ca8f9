//! Figures render (files exist, decode, have the expected size and panels)
//! and the HTML report references them.

use std::collections::BTreeMap;

use taskframe_core::phase::{PhaseParams, PhaseSet};
use taskframe_core::pipeline::Analysis;
use taskframe_core::signal::EmgParams;
use taskframe_core::strategy::{
    AxisDecision, Condition, ControllerKind, Metric, Reference, StiffnessLaw, Strategy,
};
use taskframe_core::trial::{Stream, Trial};
use taskframe_core::{Axis, Segment};
use taskframe_figures::{
    analysis_figures, html_report, time_series_figure, Panel, ANALYSIS_PANELS, ANALYSIS_SIZE,
};

fn analysis() -> Analysis {
    let mut motion = Stream::with_names(&["x", "y", "z"]);
    let mut force = Stream::with_names(&["fx", "fy", "fz"]);
    for k in 0..=600 {
        let t = k as f64 * 0.01;
        let w = 2.0 * std::f64::consts::PI * t;
        motion.push(t, &[0.1 * w.sin(), 0.05 * w.cos(), 0.0]);
        force.push(
            t,
            &[-2.0 * w.sin(), 1.0 * w.cos(), -16.0 - 0.1 * (3.0 * w).sin()],
        );
    }
    let trial = Trial {
        name: "low".into(),
        title: None,
        source: "mem".into(),
        motion,
        force,
        emg: None,
        bounds: None,
    };
    let segs = vec![(0..5)
        .map(|i| Segment::linear(i as f64, i as f64 + 1.0))
        .collect()];
    let trials = vec![trial];
    let phase = PhaseSet::build(
        &trials,
        &segs,
        &PhaseParams::default(),
        &EmgParams::default(),
    )
    .unwrap();
    let mut axes = BTreeMap::new();
    for (axis, ctl, cond) in [
        (Axis::X, ControllerKind::Position, Condition::Condition3),
        (Axis::Y, ControllerKind::Position, Condition::Condition3),
        (Axis::Z, ControllerKind::ForceOffset, Condition::Condition1),
    ] {
        let mut metrics = BTreeMap::new();
        metrics.insert(
            "f1".into(),
            Metric::above(if axis == Axis::Z { f64::INFINITY } else { 0.1 }, 2.0),
        );
        metrics.insert("f2".into(), Metric::above(0.01, 0.1));
        metrics.insert("w_pos".into(), Metric::above(60.0, 5.0));
        metrics.insert("w_force".into(), Metric::above(25.0, 5.0));
        metrics.insert("q_k".into(), Metric::below(1.2, 0.3));
        metrics.insert("q_b".into(), Metric::below(0.9, 0.3));
        metrics.insert("q_m".into(), Metric::below(0.05, 0.3));
        axes.insert(
            axis,
            AxisDecision {
                controller: ctl,
                decided_by: cond,
                metrics,
                explained_by: None,
                reference: Reference::None,
                reason: "test <reason> & more".into(),
                robust_range: BTreeMap::new(),
                sections: Vec::new(),
            },
        );
    }
    Analysis {
        recipe_name: "wiping <test>".into(),
        trials,
        phase,
        strategy: Strategy {
            axes,
            stiffness: StiffnessLaw {
                coupled: false,
                variable: None,
                s: None,
                candidates: BTreeMap::new(),
                s_th: 2.0,
                k_const: [400.0, 400.0, 400.0, 200.0, 200.0, 200.0],
                k_k: [40.0, 40.0, 0.0, 0.0, 0.0, 0.0],
                per_trial: vec![],
                reason: "one trial".into(),
            },
            warnings: Vec::new(),
        },
        task_frames: Vec::new(),
        preprocessing: Vec::new(),
        warnings: Vec::new(),
        segmentation: Default::default(),
    }
}

#[test]
fn html_shows_warnings_task_frames_and_preprocessing() {
    use taskframe_core::frame::{BiasRecord, Preprocessing, TaskFrameInfo, Transform};
    use taskframe_core::warning::{kinds, Warning};
    let mut a = analysis();
    let html = html_report(&a, "", &[], "").unwrap();
    assert!(!html.contains("<h2>Warnings</h2>") && !html.contains("<h2>Task frames</h2>"));
    a.warnings.push(
        Warning::new(kinds::REVERSED_TRIAL, "moves <the> other way")
            .trial("t2")
            .axis("y"),
    );
    a.task_frames.push(TaskFrameInfo {
        trial: "t1".into(),
        plugin: "estimate".into(),
        transform: Transform {
            rotation: [0.5, 0.5, 0.5, 0.5],
            translation: [0.1, 0.2, 0.3],
        },
        reference_orientation: None,
        confidence: None,
    });
    let mut p = Preprocessing::untouched(&a.trials[0]);
    p.force_frame = "sensor".into();
    p.bias = Some(BiasRecord {
        method: "window".into(),
        window: Some([0.0, 0.9]),
        values: vec![1.5, -2.0, 3.25],
        at: "trial.toml:7".into(),
    });
    a.preprocessing.push(p);
    let html = html_report(&a, "", &[], "").unwrap();
    assert!(html.contains("<h2>Warnings</h2>"), "{html}");
    assert!(html.contains("moves &lt;the&gt; other way"), "{html}");
    assert!(
        html.contains("<td>[0.500, 0.500, 0.500, 0.500]</td><td>120.00</td>"),
        "{html}"
    );
    assert!(
        html.contains("[1.500, -2.000, 3.250] (window [0.000, 0.900] s; trial.toml:7)"),
        "{html}"
    );
}

fn png_size(path: &std::path::Path) -> (u32, u32) {
    let decoder = png::Decoder::new(std::io::BufReader::new(std::fs::File::open(path).unwrap()));
    let reader = decoder.read_info().unwrap();
    let info = reader.info();
    (info.width, info.height)
}

#[test]
fn analysis_figures_render_for_every_axis() {
    let a = analysis();
    let dir = tempfile::tempdir().unwrap();
    let figs = analysis_figures(&a, dir.path()).unwrap();
    assert_eq!(figs.len(), 3);
    for f in &figs {
        assert_eq!(png_size(&f.png), ANALYSIS_SIZE);
        let svg = std::fs::read_to_string(&f.svg).unwrap();
        assert!(
            svg.starts_with("<svg") || svg.contains("<svg"),
            "not an SVG"
        );
        for caption in ANALYSIS_PANELS {
            assert!(
                svg.contains(&caption.replace('<', "&lt;")),
                "panel `{caption}` missing in {}",
                f.svg.display()
            );
        }
        assert!(svg.contains(&f.title), "title missing");
        assert_eq!(f.panels, 6);
    }
    assert!(figs[2].title.contains("force_offset") && figs[2].title.contains("condition1"));
    let html = html_report(&a, "[data]\nplugin = \"x\"\n", &figs, "").unwrap();
    for f in &figs {
        let name = f.png.file_name().unwrap().to_string_lossy().into_owned();
        assert!(
            html.contains(&format!("href=\"{name}\"")),
            "{name} not referenced"
        );
    }
    assert_eq!(html.matches("<svg").count(), 3);
    assert!(html.contains("wiping &lt;test&gt;"));
    assert!(html.contains("test &lt;reason&gt; &amp; more"));
    assert!(html.contains("plugin = &quot;x&quot;"));
    // Infinite metric shown as inf, and in the SVG bar label.
    assert!(html.contains(">inf<"));
    assert!(std::fs::read_to_string(&figs[2].svg)
        .unwrap()
        .contains("f1 = inf"));
}

#[test]
fn time_series_figure_has_one_panel_per_series_group() {
    let dir = tempfile::tempdir().unwrap();
    let t: Vec<f64> = (0..2000).map(|k| k as f64 * 1e-3).collect();
    let a: Vec<f64> = t.iter().map(|t| t.sin()).collect();
    let b: Vec<f64> = t.iter().map(|t| t.cos()).collect();
    let panels = vec![
        Panel {
            caption: "x".into(),
            ylabel: "x (m)".into(),
            series: vec![("reference".into(), &t, &a), ("actual".into(), &t, &b)],
        },
        Panel {
            caption: "force z".into(),
            ylabel: "fz (N)".into(),
            series: vec![("reference".into(), &t, &b)],
        },
        Panel {
            caption: "stiffness".into(),
            ylabel: "K (N/m)".into(),
            series: vec![("K_x".into(), &t, &a)],
        },
    ];
    let f = time_series_figure(dir.path(), "execution", "wiping on sim-lwr", &panels).unwrap();
    assert_eq!(f.panels, 3);
    assert_eq!(png_size(&f.png), (1400, 260 * 3 + 60));
    let svg = std::fs::read_to_string(&f.svg).unwrap();
    for c in [
        "force z",
        "stiffness",
        "wiping on sim-lwr",
        "reference",
        "actual",
    ] {
        assert!(svg.contains(c), "{c}");
    }
}

#[test]
fn html_shows_the_segmentation_timeline_with_rejections() {
    use taskframe_core::segmentation::{Rejected, SegmentationReport, TrialSegmentation};
    let mut a = analysis();
    let html = html_report(&a, "", &[], "").unwrap();
    assert!(!html.contains("<h2>Segmentation</h2>"));
    a.segmentation = SegmentationReport {
        method: "afo".into(),
        quality: "relative prediction error".into(),
        trials: vec![TrialSegmentation {
            trial: "low".into(),
            signal: "x".into(),
            active: vec![[0.5, 5.5]],
            period_s: Some(1.0),
            segments: a.phase.segments[0].clone(),
            quality: vec![0.1; 5],
            rejected: vec![Rejected {
                start: 5.0,
                end: 5.9,
                reason: "outside the <active> window".into(),
            }],
            periodic: true,
        }],
    };
    let html = html_report(&a, "", &[], "").unwrap();
    assert!(html.contains("<h2>Segmentation</h2>"), "{html}");
    assert!(html.contains("low: 5 segments, 1 rejected, period 1.000 s, signal x"));
    // One bar per segment, one per rejection, one band per window, the
    // reason escaped in the tooltip and the table.
    assert_eq!(html.matches("<title>segment ").count(), 5);
    assert_eq!(html.matches("<title>rejected ").count(), 1);
    assert_eq!(html.matches("<title>active window").count(), 1);
    assert_eq!(html.matches("outside the &lt;active&gt; window").count(), 2);
    assert!(html.contains("<polyline"));
}

/// Sections within the period: the execution figure shades spans behind
/// every panel (with a legend entry) and marks their ends; without spans it
/// is byte for byte the plain figure.
#[test]
fn time_series_spans_are_shaded_and_no_spans_is_the_plain_figure() {
    use taskframe_figures::{time_series_figure_with_spans, Span};
    let dir = tempfile::tempdir().unwrap();
    let t: Vec<f64> = (0..2000).map(|k| k as f64 * 1e-3).collect();
    let a: Vec<f64> = t.iter().map(|t| t.sin()).collect();
    let panels = vec![Panel {
        caption: "z".into(),
        ylabel: "z (m)".into(),
        series: vec![("reference".into(), &t, &a)],
    }];
    let plain = time_series_figure(dir.path(), "plain", "t", &panels).unwrap();
    let none = time_series_figure_with_spans(dir.path(), "none", "t", &panels, &[]).unwrap();
    assert_eq!(
        std::fs::read(&plain.svg).unwrap(),
        std::fs::read(&none.svg).unwrap()
    );
    let spans = vec![
        Span {
            t0: 0.2,
            t1: 0.7,
            label: "z: force control (section)".into(),
        },
        Span {
            t0: 1.2,
            t1: 1.7,
            label: "z: force control (section)".into(),
        },
    ];
    let f = time_series_figure_with_spans(dir.path(), "spans", "t", &panels, &spans).unwrap();
    let svg = std::fs::read_to_string(&f.svg).unwrap();
    let plain_svg = std::fs::read_to_string(&plain.svg).unwrap();
    assert!(svg.contains("#F0AA5A"), "the shade is drawn");
    assert!(!plain_svg.contains("#F0AA5A"));
    // One legend entry for the label, however many spans carry it.
    assert_eq!(svg.matches("z: force control (section)").count(), 1);
}
