//! Behaviour tests of the `dmp` primitive against known answers: the
//! demonstration itself, the analytic behaviour of the attractor (goal,
//! limit cycle, scaling), and golden data of movement_primitives 0.9.1
//! (`scripts/golden_movement_primitives.py`, `tests/data/`).

use std::collections::BTreeMap;
use std::f64::consts::TAU as TWO_PI;

use taskframe_core::primitive::{
    AxisPrimitive, Demonstration, FitHints, Primitive, PrimitiveRunner, PrimitiveSet, StepError,
};
use taskframe_core::strategy::{
    AxisDecision, Condition, ControllerKind, Reference, StiffnessLaw, Strategy,
};
use taskframe_core::Axis;
mod demos;
use taskframe_dmp::{
    fit_strategy, rollout, runner, state_of, Convention, Dmp, DmpParams, DmpState, Kind,
};

const N: usize = 100;

/// A sigmoid-like push: 0 → depth over the phase grid (N samples).
fn push(depth: f64, offset: f64) -> Vec<f64> {
    let s = |p: f64| 1.0 / (1.0 + (-10.0 * (p - 0.5)).exp());
    let (a, b) = (s(0.0), s(1.0));
    (0..N)
        .map(|j| offset + depth * (s(j as f64 / (N - 1) as f64) - a) / (b - a))
        .collect()
}

/// Ellipse-like sums of sinusoids over one period (x, y interleaved).
fn ellipse() -> Vec<f64> {
    let mut v = Vec::with_capacity(2 * N);
    for j in 0..N {
        let p = TWO_PI * j as f64 / (N - 1) as f64;
        v.push(0.4 + 0.1 * p.cos() + 0.015 * (2.0 * p + 0.3).cos());
        v.push(-0.2 + 0.05 * p.sin() + 0.01 * (3.0 * p).sin());
    }
    v
}

fn column(v: &[f64], dims: usize, d: usize) -> Vec<f64> {
    v.iter().skip(d).step_by(dims).copied().collect()
}

fn range(y: &[f64]) -> f64 {
    y.iter().cloned().fold(f64::NEG_INFINITY, f64::max)
        - y.iter().cloned().fold(f64::INFINITY, f64::min)
}

/// Linear interpolation of a phase-grid pattern at phase p ∈ [0, 1].
fn interp(y: &[f64], p: f64) -> f64 {
    let n = y.len();
    let u = p.clamp(0.0, 1.0) * (n - 1) as f64;
    let i = (u.floor() as usize).min(n - 2);
    let a = u - i as f64;
    y[i] * (1.0 - a) + y[i + 1] * a
}

fn demo<'a>(values: &'a [f64], dims: usize, duration_s: f64) -> Demonstration<'a> {
    Demonstration {
        variable: "x",
        values,
        dims,
        duration_s,
    }
}

fn fit_runner(values: &[f64], dims: usize, dur: f64, p: DmpParams) -> Box<dyn PrimitiveRunner> {
    let dmp = Dmp::new(p).unwrap();
    let f = dmp.fit(&demo(values, dims, dur)).unwrap();
    dmp.runner(&f).unwrap()
}

#[test]
fn discrete_reproduces_push_within_one_percent() {
    let tau = 2.0;
    let dt = 0.001;
    let mut v = Vec::new();
    let (a, b, c) = (push(0.05, 0.3), push(-0.02, 0.1), push(0.2, -0.4));
    for j in 0..N {
        v.extend([a[j], b[j], c[j]]);
    }
    let mut r = fit_runner(&v, 3, tau, DmpParams::default());
    assert!(!r.periodic());
    let steps = (tau / dt).round() as usize;
    let out = rollout(r.as_mut(), dt, steps).unwrap();
    for d in 0..3 {
        let y = column(&v, 3, d);
        let err = (0..steps)
            .map(|i| (out[i * 3 + d] - interp(&y, (i + 1) as f64 * dt / tau)).abs())
            .fold(0.0, f64::max);
        let rel = err / range(&y);
        println!("discrete dim {d}: max error {:.3} % of range", 100.0 * rel);
        assert!(rel < 0.01, "dim {d}: {rel}");
    }
}

#[test]
fn rhythmic_reproduces_ellipse_and_reaches_cycle_from_offset_start() {
    let v = ellipse();
    let period = 1.5;
    let dt = 0.001;
    let dmp = Dmp::new(DmpParams::default()).unwrap();
    let fitted = dmp.fit(&demo(&v, 2, period)).unwrap();
    assert_eq!(fitted.kind, "rhythmic");
    let per = (period / dt).round() as usize;
    let err_in_period = |out: &[f64], k: usize, d: usize| {
        let y = column(&v, 2, d);
        (k * per..(k + 1) * per)
            .map(|i| {
                let t = (i + 1) as f64 * dt;
                (out[i * 2 + d] - interp(&y, (t / period).fract())).abs()
            })
            .fold(0.0, f64::max)
            / range(&y)
    };
    // From the demonstrated start.
    let mut r = dmp.runner(&fitted).unwrap();
    let out = rollout(r.as_mut(), dt, 5 * per).unwrap();
    for d in 0..2 {
        let first = err_in_period(&out, 0, d);
        let steady = err_in_period(&out, 4, d);
        println!(
            "rhythmic dim {d}: first period {:.3} %, fifth {:.3} % of range",
            100.0 * first,
            100.0 * steady
        );
        assert!(steady < 0.01, "dim {d}: {steady}");
    }
    // From an offset start (half a range away, both dimensions): on the
    // demonstrated cycle within 3 periods.
    let mut r = dmp.runner(&fitted).unwrap();
    let start = [fitted.start[0] + 0.1, fitted.start[1] - 0.06];
    r.reset(&start).unwrap();
    let out = rollout(r.as_mut(), dt, 4 * per).unwrap();
    for d in 0..2 {
        let y = column(&v, 2, d);
        let initial = (out[d] - y[0]).abs() / range(&y);
        let first = err_in_period(&out, 0, d);
        let fourth = err_in_period(&out, 3, d);
        println!(
            "offset start dim {d}: first period {:.2} %, after 3 periods {:.3} %",
            100.0 * first,
            100.0 * fourth
        );
        assert!(
            initial > 0.4,
            "the offset must be visible at first: {initial}"
        );
        assert!(fourth < 0.01, "dim {d}: {fourth}");
    }
}

#[test]
fn discrete_new_goal_overshoot_at_most_one_percent() {
    let tau = 1.0;
    let dt = 0.001;
    let y = push(0.05, 0.3);
    let y0 = y[0];
    let g = y[N - 1];
    for factor in [1.5, 0.5, 3.0, -0.8] {
        let mut r = fit_runner(&y, 1, tau, DmpParams::default());
        let goal = y0 + factor * (g - y0);
        r.set_goal(&[goal]).unwrap();
        let out = rollout(r.as_mut(), dt, 3000).unwrap();
        let amp = (goal - y0).abs();
        let dir = (goal - y0).signum();
        let overshoot = out
            .iter()
            .map(|v| dir * (v - goal))
            .fold(f64::NEG_INFINITY, f64::max);
        let end = out[out.len() - 1];
        println!(
            "goal factor {factor}: overshoot {:.4} % of the movement, end error {:.2e}",
            100.0 * overshoot.max(0.0) / amp,
            (end - goal).abs() / amp
        );
        assert!(overshoot <= 0.01 * amp, "factor {factor}: {overshoot}");
        assert!(
            (end - goal).abs() < 1e-3 * amp,
            "factor {factor}: end {end}"
        );
        // Spatial scaling (Ijspeert 2013 §3.1.3): with f ∝ (g − y0) the
        // trajectory is the demonstration scaled about y0.
        let base = {
            let mut r = fit_runner(&y, 1, tau, DmpParams::default());
            rollout(r.as_mut(), dt, 1000).unwrap()
        };
        for i in (0..1000).step_by(50) {
            let want = y0 + factor * (base[i] - y0);
            assert!((out[i] - want).abs() < 1e-9 * amp.max(1.0), "{i}");
        }
    }
}

#[test]
fn temporal_scaling_stretches_time_exactly_enough() {
    let y = push(0.05, 0.3);
    let mut a = fit_runner(&y, 1, 1.0, DmpParams::default());
    let mut b = fit_runner(&y, 1, 1.0, DmpParams::default());
    b.set_duration(2.0).unwrap();
    let ya = rollout(a.as_mut(), 0.001, 1000).unwrap();
    let yb = rollout(b.as_mut(), 0.002, 1000).unwrap();
    for i in 0..1000 {
        // Same equations in s = t/τ: identical up to rounding.
        assert!((ya[i] - yb[i]).abs() < 1e-12, "{i}");
    }
    // And at the same dt, the slow one at 2t matches the fast one at t.
    let mut c = fit_runner(&y, 1, 1.0, DmpParams::default());
    c.set_duration(2.0).unwrap();
    let yc = rollout(c.as_mut(), 0.001, 2000).unwrap();
    for i in (0..1000).step_by(10) {
        assert!((yc[2 * i + 1] - ya[i]).abs() < 1e-4 * 0.05, "{i}");
    }
}

#[test]
fn rhythmic_amplitude_and_frequency_modulation() {
    let v = ellipse();
    let period = 1.5;
    let dt = 0.001;
    let base = {
        let mut r = fit_runner(&v, 2, period, DmpParams::default());
        rollout(r.as_mut(), dt, 6000).unwrap()
    };
    // Amplitude: r = 2 doubles the oscillation about the anchor.
    let mut r = fit_runner(&v, 2, period, DmpParams::default());
    let dmp = Dmp::default();
    let st = match state_of(&dmp.fit(&demo(&v, 2, period)).unwrap()).unwrap() {
        DmpState::Rhythmic(s) => s,
        DmpState::Discrete(_) => panic!("expected rhythmic"),
    };
    r.set_amplitude(2.0).unwrap();
    let amp2 = rollout(r.as_mut(), dt, 6000).unwrap();
    for i in 4500..6000 {
        for d in 0..2 {
            let g = st.anchor[d];
            let want = g + 2.0 * (base[i * 2 + d] - g);
            assert!((amp2[i * 2 + d] - want).abs() < 2e-4 * range(&column(&v, 2, d)));
        }
    }
    // Frequency: half the period, twice as fast, same cycle.
    let mut r = fit_runner(&v, 2, period, DmpParams::default());
    r.set_duration(period / 2.0).unwrap();
    let fast = rollout(r.as_mut(), dt, 3000).unwrap();
    for i in (2500..2999).step_by(7) {
        let t = (i + 1) as f64 * dt;
        let p = (2.0 * t / period).fract();
        for d in 0..2 {
            let y = column(&v, 2, d);
            assert!((fast[i * 2 + d] - interp(&y, p)).abs() < 0.01 * range(&y));
        }
    }
    // Anchor: moving the goal moves the centre of the cycle.
    let mut r = fit_runner(&v, 2, period, DmpParams::default());
    r.set_goal(&[st.anchor[0] + 0.3, st.anchor[1]]).unwrap();
    let moved = rollout(r.as_mut(), dt, 6000).unwrap();
    for i in 4500..6000 {
        assert!((moved[i * 2] - base[i * 2] - 0.3).abs() < 1e-6);
    }
}

#[test]
fn kind_follows_the_pattern_unless_forced() {
    let dmp = Dmp::default();
    let p = push(0.05, 0.0);
    assert_eq!(dmp.fit(&demo(&p, 1, 1.0)).unwrap().kind, "discrete");
    let e = ellipse();
    assert_eq!(dmp.fit(&demo(&e, 2, 1.0)).unwrap().kind, "rhythmic");
    // A half sine starts and ends at 0 but with opposite slopes: discrete.
    let half: Vec<f64> = (0..N)
        .map(|j| (std::f64::consts::PI * j as f64 / (N - 1) as f64).sin())
        .collect();
    assert_eq!(dmp.fit(&demo(&half, 1, 1.0)).unwrap().kind, "discrete");
    // A constant pattern is discrete (holds its value).
    let flat = vec![0.2; N];
    let f = dmp.fit(&demo(&flat, 1, 1.0)).unwrap();
    assert_eq!(f.kind, "discrete");
    let mut r = dmp.runner(&f).unwrap();
    let out = rollout(r.as_mut(), 0.001, 1500).unwrap();
    assert!(out.iter().all(|v| (v - 0.2).abs() < 1e-12));
    for (kind, want) in [(Kind::Rhythmic, "rhythmic"), (Kind::Discrete, "discrete")] {
        let d = Dmp::new(DmpParams {
            kind,
            ..DmpParams::default()
        })
        .unwrap();
        assert_eq!(d.fit(&demo(&p, 1, 1.0)).unwrap().kind, want);
        assert_eq!(d.fit(&demo(&e, 2, 1.0)).unwrap().kind, want);
    }
}

/// One wiping cycle of ±5 cm whose mean closes only nearly: the end is
/// 1 cm beyond the start (10 % of the range, over the 5 % tolerance).
fn nearly_closing() -> Vec<f64> {
    (0..N)
        .map(|j| {
            let p = j as f64 / (N - 1) as f64;
            0.5 + 0.05 * (TWO_PI * p).sin() + 0.01 * p
        })
        .collect()
}

#[test]
fn auto_kind_follows_the_segmentation_hint() {
    let dmp = Dmp::default();
    let c = nearly_closing();
    let d = demo(&c, 1, 1.0);
    let fit = |h: Option<bool>| dmp.fit_with(&d, &FitHints { periodic: h }).unwrap();
    // No hint, or segments apart: the pattern's ends decide (they differ).
    for h in [None, Some(false)] {
        let f = fit(h);
        assert_eq!(
            (f.kind.as_str(), f.kind_from.as_str()),
            ("discrete", "pattern ends")
        );
    }
    assert_eq!(dmp.fit(&d).unwrap(), fit(None));
    // Back-to-back cycles: rhythmic, and it repeats without a step.
    let f = fit(Some(true));
    assert_eq!(f.kind, "rhythmic");
    assert!(f.periodic);
    assert_eq!(f.kind_from, "segmentation (periodic)");
    let mut r = dmp.runner(&f).unwrap();
    let out = rollout(r.as_mut(), 0.001, 3000).unwrap();
    let jump = out
        .windows(2)
        .map(|w| (w[1] - w[0]).abs())
        .fold(0.0, f64::max);
    // Smooth at 1 kHz: |Δy| ≤ amplitude · 2π/period · dt ≈ 0.31 mm (+ margin).
    assert!(jump < 5e-4, "largest step {jump}");
    // A pattern that closes but comes from separated segments stays rhythmic.
    let e = ellipse();
    let fe = dmp
        .fit_with(
            &demo(&e, 2, 1.0),
            &FitHints {
                periodic: Some(false),
            },
        )
        .unwrap();
    assert_eq!(fe.kind, "rhythmic");
    // The recipe's explicit kind wins over the hint.
    let disc = Dmp::new(DmpParams {
        kind: Kind::Discrete,
        ..DmpParams::default()
    })
    .unwrap();
    let f = disc
        .fit_with(
            &d,
            &FitHints {
                periodic: Some(true),
            },
        )
        .unwrap();
    assert_eq!(f.kind, "discrete");
    assert_eq!(f.kind_from, "recipe (kind = \"discrete\")");
    // A constant pattern of a periodic segmentation holds its value.
    let flat = vec![0.2; N];
    let f = dmp
        .fit_with(
            &demo(&flat, 1, 1.0),
            &FitHints {
                periodic: Some(true),
            },
        )
        .unwrap();
    let mut r = dmp.runner(&f).unwrap();
    let out = rollout(r.as_mut(), 0.001, 1500).unwrap();
    assert!(out.iter().all(|v| (v - 0.2).abs() < 1e-9), "{}", f.kind);
}

fn decision(controller: ControllerKind, reference: Reference) -> AxisDecision {
    AxisDecision {
        controller,
        decided_by: Condition::Condition2,
        metrics: BTreeMap::new(),
        explained_by: None,
        reference,
        reason: "test".into(),
        robust_range: BTreeMap::new(),
        sections: Vec::new(),
    }
}

fn strategy() -> Strategy {
    let e = ellipse();
    let mut axes = BTreeMap::new();
    axes.insert(
        Axis::X,
        decision(
            ControllerKind::Position,
            Reference::Pattern {
                variable: "x".into(),
                values: column(&e, 2, 0),
                duration_s: 1.2,
            },
        ),
    );
    axes.insert(
        Axis::Y,
        decision(
            ControllerKind::Force,
            Reference::Pattern {
                variable: "fy".into(),
                values: push(12.0, -3.0),
                duration_s: 2.0,
            },
        ),
    );
    axes.insert(
        Axis::Z,
        decision(
            ControllerKind::ForceOffset,
            Reference::Offset {
                offset: 16.2,
                per_trial: vec![16.2, 28.0],
            },
        ),
    );
    axes.insert(Axis::Rz, decision(ControllerKind::Free, Reference::None));
    Strategy {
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
            reason: "test".into(),
        },
        warnings: Vec::new(),
    }
}

#[test]
fn strategy_round_trip_through_json() {
    let set = fit_strategy(&strategy(), &DmpParams::default()).unwrap();
    let AxisPrimitive::Pattern {
        controller,
        primitive,
    } = &set.axes[&Axis::X]
    else {
        panic!("x must be a pattern")
    };
    assert_eq!(*controller, ControllerKind::Position);
    assert_eq!(primitive.kind, "rhythmic");
    assert!(
        matches!(&set.axes[&Axis::Y], AxisPrimitive::Pattern { primitive, .. } if primitive.kind == "discrete" && primitive.variable == "fy")
    );
    assert_eq!(
        set.axes[&Axis::Z],
        AxisPrimitive::Constant {
            variable: "fz".into(),
            value: 16.2,
            per_trial: vec![16.2, 28.0]
        }
    );
    assert_eq!(set.axes[&Axis::Rz], AxisPrimitive::None);

    let json = set.to_json().unwrap();
    let back = PrimitiveSet::from_json(&json).unwrap();
    assert_eq!(back, set);
    for axis in [Axis::X, Axis::Y] {
        let (
            AxisPrimitive::Pattern { primitive: a, .. },
            AxisPrimitive::Pattern { primitive: b, .. },
        ) = (&set.axes[&axis], &back.axes[&axis])
        else {
            unreachable!()
        };
        let ya = rollout(runner(a).unwrap().as_mut(), 0.001, 2500).unwrap();
        let yb = rollout(runner(b).unwrap().as_mut(), 0.001, 2500).unwrap();
        assert_eq!(ya, yb, "{axis}: the loaded primitive runs identically");
    }
}

#[test]
fn bad_input_is_a_clear_error() {
    let dmp = Dmp::default();
    let mut p = push(0.05, 0.0);
    p[17] = f64::NAN;
    let e = dmp.fit(&demo(&p, 1, 1.0)).unwrap_err().to_string();
    assert!(e.contains("sample 17") && e.contains("finite"), "{e}");
    let e = dmp
        .fit(&demo(&[1.0, 2.0, 3.0], 1, 1.0))
        .unwrap_err()
        .to_string();
    assert!(e.contains("at least 4"), "{e}");
    let ok = push(0.05, 0.0);
    let e = dmp.fit(&demo(&ok, 1, 0.0)).unwrap_err().to_string();
    assert!(e.contains("duration"), "{e}");

    // Parameters out of range.
    for (params, key) in [
        (
            DmpParams {
                basis: 1,
                ..DmpParams::default()
            },
            "basis",
        ),
        (
            DmpParams {
                overlap: 1.5,
                ..DmpParams::default()
            },
            "overlap",
        ),
        (
            DmpParams {
                alpha: f64::NAN,
                ..DmpParams::default()
            },
            "alpha",
        ),
    ] {
        let e = Dmp::new(params).unwrap_err().to_string();
        assert!(e.contains(key), "{e}");
    }

    // A fitted primitive of another plugin, or a corrupted state.
    let mut f = dmp.fit(&demo(&ok, 1, 1.0)).unwrap();
    let mut other = f.clone();
    other.plugin = "promp".into();
    assert!(runner(&other).err().unwrap().to_string().contains("promp"));
    f.state["weights"] = serde_json::json!([1.0, 2.0]);
    let e = runner(&f).err().unwrap().to_string();
    assert!(e.contains("weights"), "{e}");
    f.state = serde_json::json!({"kind": "spline"});
    assert!(runner(&f)
        .err()
        .unwrap()
        .to_string()
        .contains("bad dmp state"));

    // Runtime misuse: a StepError, state unchanged, no panic.
    let f = dmp.fit(&demo(&ok, 1, 1.0)).unwrap();
    let mut r = runner(&f).unwrap();
    let (mut y, mut yd, mut ydd) = ([0.0; 2], [0.0; 1], [0.0; 1]);
    assert_eq!(
        r.step(0.001, &mut y, &mut yd, &mut ydd),
        Err(StepError::DimensionMismatch {
            expected: 1,
            got: 2
        })
    );
    let (mut y, mut yd, mut ydd) = ([0.0; 1], [0.0; 1], [0.0; 1]);
    assert!(r.step(-0.001, &mut y, &mut yd, &mut ydd).is_err());
    assert!(r.step(f64::NAN, &mut y, &mut yd, &mut ydd).is_err());
    assert!(r.set_goal(&[f64::INFINITY]).is_err());
    assert!(r.set_duration(0.0).is_err());
    assert_eq!(r.time(), 0.0);
}

#[test]
fn recipe_parameters_with_lines() {
    use taskframe_core::params::{PluginParams, RecipeSource};
    use taskframe_core::registry::Registry;
    let build = |text: &str| {
        let params = PluginParams {
            table_path: vec!["primitive".into()],
            source: Some(RecipeSource::new("r.toml", text)),
            table: toml_table(),
        };
        Registry::<dyn Primitive>::get().build("dmp", &params, &Default::default())
    };
    assert!(build("[primitive]\nplugin = \"dmp\"\nbasis = 30\nkind = \"rhythmic\"\n").is_ok());
    let e = build("[primitive]\nplugin = \"dmp\"\n\nbasiss = 30\n")
        .err()
        .unwrap();
    assert_eq!(e.problems[0].location.line, Some(4), "{e}");
    let e = build("[primitive]\nplugin = \"dmp\"\nkind = \"wavy\"\n")
        .err()
        .unwrap();
    assert_eq!(e.problems[0].location.line, Some(3), "{e}");
    let e = build("[primitive]\nplugin = \"dmp\"\noverlap = 2.0\n")
        .err()
        .unwrap();
    assert_eq!(e.problems[0].location.line, Some(3), "{e}");
    assert!(e.to_string().contains("overlap"), "{e}");
}

fn toml_table() -> toml::Table {
    toml::Table::new()
}

#[test]
fn plugin_is_registered() {
    use taskframe_core::registry::{Registry, Stage};
    assert_eq!(<dyn Primitive as Stage>::TABLE, "primitive");
    assert_eq!(<dyn Primitive as Stage>::DEFAULT, Some("dmp"));
    for (table, name) in taskframe_dmp::PLUGINS {
        assert_eq!(*table, "primitive");
        assert!(Registry::<dyn Primitive>::get().names().contains(name));
    }
    // load_runner finds the plugin by the name stored in the fitted state.
    let f = Dmp::default().fit(&demo(&push(0.05, 0.0), 1, 1.0)).unwrap();
    let mut r = taskframe_core::primitive::load_runner(&f).unwrap();
    let a = rollout(r.as_mut(), 0.001, 100).unwrap();
    let b = rollout(runner(&f).unwrap().as_mut(), 0.001, 100).unwrap();
    assert_eq!(a, b);
}

#[test]
fn step_does_not_allocate() {
    let e = ellipse();
    let mut v = Vec::new();
    let (a, b, c) = (push(0.05, 0.3), push(-0.02, 0.1), push(0.2, -0.4));
    for j in 0..N {
        v.extend([a[j], b[j], c[j]]);
    }
    let mp = DmpParams {
        convention: Convention::MovementPrimitives,
        ..DmpParams::default()
    };
    let mut runners = [
        fit_runner(&v, 3, 1.0, DmpParams::default()),
        fit_runner(&v, 3, 1.0, mp),
        fit_runner(&e, 2, 1.0, DmpParams::default()),
    ];
    for r in runners.iter_mut() {
        let d = r.dims();
        let (mut y, mut yd, mut ydd) = ([0.0; 3], [0.0; 3], [0.0; 3]);
        let goal = [0.1, 0.2, 0.3];
        let info = allocation_counter::measure(|| {
            for i in 0..3000 {
                if i == 500 {
                    r.set_goal(&goal[..d]).unwrap();
                    r.set_duration(1.3).unwrap();
                    r.set_amplitude(0.7).unwrap();
                }
                if i == 2000 {
                    r.reset(&goal[..d]).unwrap();
                }
                r.step(0.001, &mut y[..d], &mut yd[..d], &mut ydd[..d])
                    .unwrap();
            }
        });
        assert_eq!(info.count_total, 0, "{info:?}");
        assert!(y[..d].iter().all(|v| v.is_finite()));
        // The counter does count: a Vec allocates.
        let info = allocation_counter::measure(|| {
            std::hint::black_box(vec![0.0f64; 8]);
        });
        assert_eq!(info.count_total, 1);
    }
}

mod golden {
    //! movement_primitives 0.9.1, `DMP(n_dims=3, execution_time=1.5,
    //! n_weights_per_dim=50)`, `imitate(..., regularization_coefficient=1e-6)`,
    //! `open_loop(step_function="rk4")` with dt = 1 ms.
    use super::*;
    use serde_json::Value;

    const GOLDEN: &str = include_str!("data/golden_movement_primitives.json");

    fn mat(v: &Value) -> Vec<Vec<f64>> {
        v.as_array()
            .unwrap()
            .iter()
            .map(|r| {
                r.as_array()
                    .unwrap()
                    .iter()
                    .map(|x| x.as_f64().unwrap())
                    .collect()
            })
            .collect()
    }

    fn load() -> (Value, Vec<f64>, DmpParams) {
        let g: Value = serde_json::from_str(GOLDEN).unwrap();
        let demo: Vec<f64> = mat(&g["demo"]).concat();
        let p = DmpParams {
            kind: Kind::Discrete,
            convention: Convention::MovementPrimitives,
            basis: g["n_weights_per_dim"].as_u64().unwrap() as usize,
            alpha: g["alpha_y"].as_f64().unwrap(),
            beta: Some(g["beta_y"].as_f64().unwrap()),
            regularization: g["regularization_coefficient"].as_f64().unwrap(),
            ..DmpParams::default()
        };
        (g, demo, p)
    }

    /// max |a − b| / max |b| per column.
    fn rel_err(a: &[Vec<f64>], b: &[Vec<f64>]) -> f64 {
        let dims = b[0].len();
        (0..dims)
            .map(|d| {
                let scale = b.iter().map(|r| r[d].abs()).fold(0.0, f64::max);
                a.iter()
                    .zip(b)
                    .map(|(x, y)| (x[d] - y[d]).abs())
                    .fold(0.0, f64::max)
                    / scale
            })
            .fold(0.0, f64::max)
    }

    #[test]
    fn movement_primitives_golden() {
        let (g, demo, p) = load();
        let tau = g["tau"].as_f64().unwrap();
        let dmp = Dmp::new(p).unwrap();
        let fitted = dmp
            .fit(&Demonstration {
                variable: "xyz",
                values: &demo,
                dims: 3,
                duration_s: tau,
            })
            .unwrap();
        let DmpState::Discrete(st) = state_of(&fitted).unwrap() else {
            panic!("discrete expected")
        };
        // Basis: centres and widths.
        let taskframe_dmp::basis::Basis::PhaseGaussian { centres, widths } = &st.basis else {
            panic!("phase gaussian expected")
        };
        let gc = mat(&serde_json::json!([g["centers"]]))[0].clone();
        let gw = mat(&serde_json::json!([g["widths"]]))[0].clone();
        for i in 0..50 {
            assert!((centres[i] - gc[i]).abs() <= 1e-12 * gc[i].abs());
            assert!((widths[i] - gw[i]).abs() <= 1e-9 * gw[i].abs());
        }
        // Weights (3 × 50), relative to each dimension's largest weight.
        let gw = mat(&g["weights"]);
        let ours: Vec<Vec<f64>> = (0..3)
            .map(|d| st.weights[d * 50..(d + 1) * 50].to_vec())
            .collect();
        let t = |m: &[Vec<f64>]| -> Vec<Vec<f64>> {
            (0..m[0].len())
                .map(|i| m.iter().map(|r| r[i]).collect())
                .collect()
        };
        let e = rel_err(&t(&ours), &t(&gw));
        println!("weights: max relative error {e:.2e}");
        assert!(e < 1e-6, "weights {e}");

        // Open-loop RK4 rollout, dt = 1 ms, 1500 steps.
        let dt = g["dt"].as_f64().unwrap();
        let gy = mat(&g["rollout_rk4"]);
        let mut r = dmp.runner(&fitted).unwrap();
        let out = rollout(r.as_mut(), dt, gy.len() - 1).unwrap();
        let ours: Vec<Vec<f64>> = std::iter::once(gy[0].clone())
            .chain(out.chunks(3).map(|c| c.to_vec()))
            .collect();
        let e = rel_err(&ours, &gy);
        println!("rollout: max relative error {e:.2e}");
        assert!(e < 1e-6, "rollout {e}");

        // New goal: movement_primitives does not scale f with (g − y0).
        let goal: Vec<f64> = g["new_goal"]
            .as_array()
            .unwrap()
            .iter()
            .map(|v| v.as_f64().unwrap())
            .collect();
        let gg = mat(&g["rollout_new_goal_rk4"]);
        let mut r = dmp.runner(&fitted).unwrap();
        r.set_goal(&goal).unwrap();
        let out = rollout(r.as_mut(), dt, gg.len() - 1).unwrap();
        let ours: Vec<Vec<f64>> = std::iter::once(gg[0].clone())
            .chain(out.chunks(3).map(|c| c.to_vec()))
            .collect();
        let e = rel_err(&ours, &gg);
        println!("new goal rollout: max relative error {e:.2e}");
        assert!(e < 1e-6, "new-goal rollout {e}");
    }

    /// The conventions that differ on purpose, shown on the same data.
    #[test]
    fn taskframe_convention_differs_from_movement_primitives_as_documented() {
        let (g, demo, _) = load();
        let tau = g["tau"].as_f64().unwrap();
        let dt = g["dt"].as_f64().unwrap();
        let goal: Vec<f64> = g["new_goal"]
            .as_array()
            .unwrap()
            .iter()
            .map(|v| v.as_f64().unwrap())
            .collect();
        let gg = mat(&g["rollout_new_goal_rk4"]);
        let gy = mat(&g["rollout_rk4"]);
        let y0 = &gy[0];
        let g_demo = column(&demo, 3, 0)[N - 1];
        let _ = g_demo;
        let ends: Vec<f64> = (0..3).map(|d| column(&demo, 3, d)[N - 1]).collect();
        // Ours: f ∝ (g − y0), so a new goal scales the shape about y0
        // (Ijspeert 2013 §3.1.3). movement_primitives: f unscaled, so the
        // shape is not scaled: for the push (dimension 0, goal 0.08 → 0.12)
        // its trajectory departs from the scaled demonstration by more than 1 %.
        let dmp = Dmp::new(DmpParams {
            kind: Kind::Discrete,
            ..DmpParams::default()
        })
        .unwrap();
        let fitted = dmp
            .fit(&Demonstration {
                variable: "xyz",
                values: &demo,
                dims: 3,
                duration_s: tau,
            })
            .unwrap();
        let mut r = dmp.runner(&fitted).unwrap();
        r.set_goal(&goal).unwrap();
        let ours = rollout(r.as_mut(), dt, 1500).unwrap();
        let d = 0;
        let y = column(&demo, 3, d);
        let k = (goal[d] - y0[d]) / (ends[d] - y0[d]);
        let scaled = |i: usize| y0[d] + k * (interp(&y, (i + 1) as f64 * dt / tau) - y0[d]);
        let amp = (goal[d] - y0[d]).abs();
        let ours_dev = (0..1500)
            .map(|i| (ours[i * 3 + d] - scaled(i)).abs())
            .fold(0.0, f64::max)
            / amp;
        let mp_dev = (0..1500)
            .map(|i| (gg[i + 1][d] - scaled(i)).abs())
            .fold(0.0, f64::max)
            / amp;
        println!(
            "new goal, deviation from the scaled demonstration: taskframe {:.2} %, movement_primitives {:.2} %",
            100.0 * ours_dev,
            100.0 * mp_dev
        );
        assert!(ours_dev < 0.01, "{ours_dev}");
        assert!(mp_dev > 0.01, "{mp_dev}");

        // movement_primitives' RK4 samples the forcing one step ahead of
        // the state (at t_new, t_new + dt/2, t_new + dt). Reproduced in its
        // mode; the taskframe rollout (forcing at the step's own ends) tracks
        // the demonstration at least as well.
        let mut r = dmp.runner(&fitted).unwrap();
        let plain = rollout(r.as_mut(), dt, 1500).unwrap();
        let err = |get: &dyn Fn(usize) -> f64| {
            (0..1500)
                .map(|i| (get(i) - interp(&y, (i + 1) as f64 * dt / tau)).abs())
                .fold(0.0, f64::max)
                / range(&y)
        };
        let e_ours = err(&|i| plain[i * 3 + d]);
        let e_mp = err(&|i| gy[i + 1][d]);
        println!(
            "reproduction of the push: taskframe {:.3} %, movement_primitives {:.3} %",
            100.0 * e_ours,
            100.0 * e_mp
        );
        assert!(e_ours < 0.01);
    }
}

mod reference {
    //! The demonstrations of `benches/dmp.rs` (3-D, K = 50, N = 1000,
    //! dt = τ/999) against the outputs of the code before issue 21
    //! (`tests/data/reference_before_issue21.json`, written by
    //! `examples/dmp_parts.rs dump` at git 427ad54; docs/perf/dmp.md).
    use super::*;
    use crate::demos::{discrete_demo, rhythmic_demo, N, TAU};
    use serde_json::Value;

    const REFERENCE: &str = include_str!("data/reference_before_issue21.json");

    fn floats(v: &Value) -> Vec<f64> {
        v.as_array()
            .unwrap()
            .iter()
            .flat_map(|x| match x.as_array() {
                Some(row) => row.iter().map(|y| y.as_f64().unwrap()).collect(),
                None => vec![x.as_f64().unwrap()],
            })
            .collect()
    }

    /// The fits are bit-identical to the old code (same operations in the
    /// same order). The rhythmic rollout is too (its runner is unchanged);
    /// the discrete step sums the window in two chains and folds the RK4
    /// inputs (docs/perf/dmp.md, "Issue 21"), measured max deviations
    /// 1.4e-15 (y), 8.3e-15 (ẏ), 3.8e-14 (ÿ) of each quantity's largest
    /// value: bounded here at 1e-13, 1e-13, 1e-12 (≥ 12× margin, 1e6× below
    /// the movement_primitives golden tolerance).
    #[test]
    fn bench_cases_match_the_code_before_issue_21() {
        let reference: Value = serde_json::from_str(REFERENCE).unwrap();
        for (name, kind, values, tol) in [
            (
                "discrete",
                Kind::Discrete,
                discrete_demo(),
                [1e-13, 1e-13, 1e-12],
            ),
            ("rhythmic", Kind::Rhythmic, rhythmic_demo(), [0.0; 3]),
        ] {
            let want = &reference["cases"][name];
            let dmp = Dmp::new(DmpParams {
                kind,
                ..DmpParams::default()
            })
            .unwrap();
            let fitted = dmp
                .fit(&Demonstration {
                    variable: "xyz",
                    values: &values,
                    dims: 3,
                    duration_s: TAU,
                })
                .unwrap();
            let weights = match state_of(&fitted).unwrap() {
                DmpState::Discrete(s) => s.weights,
                DmpState::Rhythmic(s) => s.weights,
            };
            assert_eq!(weights, floats(&want["weights"]), "{name} weights");
            let mut r = dmp.runner(&fitted).unwrap();
            let dt = TAU / (N - 1) as f64;
            let (mut y, mut yd, mut ydd) = ([0.0; 3], [0.0; 3], [0.0; 3]);
            let mut got: [Vec<f64>; 3] = Default::default();
            let kept = floats(&want["step"]);
            for step in 1..N {
                r.step(dt, &mut y, &mut yd, &mut ydd).unwrap();
                if kept.contains(&(step as f64)) {
                    for (g, v) in got.iter_mut().zip([y, yd, ydd]) {
                        g.extend(v);
                    }
                }
            }
            for ((g, key), tol) in got.iter().zip(["y", "yd", "ydd"]).zip(tol) {
                let w = floats(&want[key]);
                assert_eq!(g.len(), w.len());
                let scale = w.iter().fold(0.0f64, |m, v| m.max(v.abs()));
                let dev = g
                    .iter()
                    .zip(&w)
                    .map(|(a, b)| (a - b).abs())
                    .fold(0.0, f64::max);
                println!(
                    "{name} {key}: max deviation {:.2e} of max |{key}|",
                    dev / scale
                );
                assert!(
                    dev <= tol * scale,
                    "{name} {key}: {dev:e} (scale {scale:e})"
                );
            }
        }
    }
}
