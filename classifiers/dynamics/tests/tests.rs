//! Tests of the mass-spring-damper model and the signal helpers against
//! analytic answers and numpy golden values (scripts/golden_q.py).

use std::f64::consts::PI;

use proptest::prelude::*;
use taskframe_core::params::{PluginParams, RecipeSource};
use taskframe_core::plugin::{BuildContext, DynamicsModel, DynamicsSignals};
use taskframe_core::registry::Registry;
use taskframe_dynamics::*;

const N: usize = 100;

fn grid() -> Vec<f64> {
    (0..N).map(|j| j as f64 / (N - 1) as f64).collect()
}

/// q of `MassSpringDamper` for motion `x` and force `force` over `duration`.
fn q_of(x: &[f64], force: &[f64], duration: f64) -> [f64; 3] {
    let (xd, xdd) = velocity_acceleration(x, duration);
    MassSpringDamper::q(&DynamicsSignals {
        x,
        xd: &xd,
        xdd: &xdd,
        force,
        duration,
        axis: taskframe_core::Axis::X,
        others: &[],
    })
}

#[test]
fn registered() {
    use taskframe_core::registry::Stage;
    let names = Registry::<dyn DynamicsModel>::get().names();
    for (table, name) in PLUGINS {
        assert_eq!(*table, <dyn DynamicsModel as Stage>::TABLE);
        assert!(names.contains(name), "{name} not in {names:?}");
    }
}

#[test]
fn normalisation_spans_minus_one_to_one() {
    let v = normalise(&[2.0, 4.0, 6.0, 10.0]);
    // mean 5.5, half range 4
    assert_eq!(v, vec![-0.875, -0.375, 0.125, 1.125]);
    assert_eq!(normalise(&[3.0; 5]), vec![0.0; 5]);
    assert_eq!(normalise(&[]), Vec::<f64>::new());
    // constant up to rounding counts as constant
    let mut r = vec![0.1; 10];
    r[3] = 0.1 + 1e-17 + 2e-17;
    r[4] = 0.30000000000000004 / 3.0;
    assert_eq!(normalise(&r), vec![0.0; 10]);
}

#[test]
fn derivative_is_exact_for_a_quadratic_inside() {
    // x = t^2 on dt = 0.1: central differences are exact inside (2t),
    // the ends are one-sided.
    let dt = 0.1;
    let x: Vec<f64> = (0..6).map(|k| (k as f64 * dt).powi(2)).collect();
    let d = derivative(&x, dt);
    for (k, v) in d.iter().enumerate().take(5).skip(1) {
        assert!((v - 2.0 * k as f64 * dt).abs() < 1e-12, "{k}: {v}");
    }
    assert!((d[0] - 0.1).abs() < 1e-12);
    assert!((d[5] - 0.9).abs() < 1e-12);
    assert_eq!(derivative(&[1.0], 0.1), vec![0.0]);
    assert_eq!(derivative(&[1.0, 2.0], 0.0), vec![0.0, 0.0]);
    assert_eq!(phase_step(2.0, 5), 0.5);
    assert_eq!(phase_step(2.0, 1), 0.0);
}

#[test]
fn velocity_uses_mean_duration() {
    // x = A sin(2π t / T): ẋ peaks at 2πA/T, ẍ at (2π/T)² A.
    let t_seg = 2.0;
    let x: Vec<f64> = grid().iter().map(|p| 0.1 * (2.0 * PI * p).sin()).collect();
    let (xd, xdd) = velocity_acceleration(&x, t_seg);
    let w = 2.0 * PI / t_seg;
    assert!((xd[25] - 0.1 * w * (2.0 * PI * 25.0 / 99.0).cos()).abs() < 1e-3 * 0.1 * w);
    let j = 30;
    let exact = -0.1 * w * w * (2.0 * PI * j as f64 / 99.0).sin();
    assert!(
        (xdd[j] - exact).abs() < 2e-3 * 0.1 * w * w,
        "{} {}",
        xdd[j],
        exact
    );
}

#[test]
fn spring_force_gives_q_k_zero() {
    let x: Vec<f64> = grid().iter().map(|p| 0.1 * (2.0 * PI * p).sin()).collect();
    let f: Vec<f64> = x.iter().map(|x| 5.0 + 300.0 * x).collect();
    let [qk, qb, qm] = q_of(&x, &f, 1.5);
    assert!(qk < 1e-12, "q_k = {qk}");
    // sin vs cos: mean |sin − cos| = √2 · mean|sin| = 2√2/π ≈ 0.90
    assert!((qb - 2.0 * 2f64.sqrt() / PI).abs() < 0.01, "q_b = {qb}");
    // ẍ* = −x*: mean |2 sin| = 4/π
    assert!((qm - 4.0 / PI).abs() < 0.05, "q_m = {qm}");
}

#[test]
fn damper_force_gives_q_b_zero() {
    let t = 1.2;
    let w = 2.0 * PI / t;
    let x: Vec<f64> = grid().iter().map(|p| 0.05 * (2.0 * PI * p).sin()).collect();
    let f: Vec<f64> = grid()
        .iter()
        .map(|p| 40.0 * 0.05 * w * (2.0 * PI * p).cos())
        .collect();
    let [qk, qb, qm] = q_of(&x, &f, t);
    assert!(qb < 0.01, "q_b = {qb}");
    // cos against ±sin: 2√2/π ≈ 0.90 each
    let c = 2.0 * 2f64.sqrt() / PI;
    assert!((qk - c).abs() < 0.01 && (qm - c).abs() < 0.01, "{qk} {qm}");
}

#[test]
fn mass_force_gives_q_m_zero() {
    let t = 0.9;
    let w = 2.0 * PI / t;
    let x: Vec<f64> = grid().iter().map(|p| 0.1 * (2.0 * PI * p).sin()).collect();
    let f: Vec<f64> = grid()
        .iter()
        .map(|p| -2.0 * 0.1 * w * w * (2.0 * PI * p).sin())
        .collect();
    let [qk, qb, qm] = q_of(&x, &f, t);
    // the one-sided ends make a few points deviate; the rest is O(dt²)
    assert!(qm < 0.05, "q_m = {qm}");
    // F* = −x*: the signed comparison does not accept an inverted spring
    assert!((qk - 4.0 / PI).abs() < 0.05, "q_k = {qk}");
    assert!((qb - 2.0 * 2f64.sqrt() / PI).abs() < 0.01, "q_b = {qb}");
}

#[test]
fn constant_signals_give_zero_not_nan() {
    let x = vec![0.3; N];
    let f = vec![-7.0; N];
    assert_eq!(q_of(&x, &f, 1.0), [0.0, 0.0, 0.0]);
    // a linear ramp: ẋ constant, ẍ is rounding noise and counts as constant
    let x: Vec<f64> = grid().iter().map(|p| 0.2 + 0.37 * p).collect();
    let f: Vec<f64> = x.clone();
    let (xd, xdd) = velocity_acceleration(&x, 1.7);
    assert!(normalise(&xd).iter().all(|v| *v == 0.0));
    let [qk, qb, qm] = q_of(&x, &f, 1.7);
    assert!(qk < 1e-12);
    // F* spans [-1, 1] linearly, ẋ* = ẍ* = 0: mean |F*| = 0.5 (+ grid term)
    assert!(
        (qb - 0.5).abs() < 0.01 && (qm - 0.5).abs() < 0.01,
        "{qb} {qm}"
    );
    assert!(xdd.iter().all(|v| v.is_finite()));
    // zero duration: no derivative can be formed; still finite
    let q = q_of(&x, &f, 0.0);
    assert!(q.iter().all(|v| v.is_finite()), "{q:?}");
}

#[test]
fn matches_numpy_golden_values() {
    let doc: serde_json::Value = serde_json::from_str(include_str!("data/q_golden.json")).unwrap();
    let arr = |v: &serde_json::Value| -> Vec<f64> {
        v.as_array()
            .unwrap()
            .iter()
            .map(|x| x.as_f64().unwrap())
            .collect()
    };
    let cases = doc["cases"].as_array().unwrap();
    assert_eq!(cases.len(), 3);
    for c in cases {
        let name = c["name"].as_str().unwrap();
        let duration = c["duration"].as_f64().unwrap();
        let x = arr(&c["x"]);
        let f = arr(&c["force"]);
        let (xd, xdd) = velocity_acceleration(&x, duration);
        for (a, b) in xd.iter().zip(arr(&c["xd"])) {
            assert!((a - b).abs() <= 1e-9 * b.abs().max(1.0), "{name} xd");
        }
        for (a, b) in xdd.iter().zip(arr(&c["xdd"])) {
            assert!((a - b).abs() <= 1e-9 * b.abs().max(1.0), "{name} xdd");
        }
        let q = q_of(&x, &f, duration);
        for (i, key) in ["q_k", "q_b", "q_m"].iter().enumerate() {
            let g = c[*key].as_f64().unwrap();
            assert!((q[i] - g).abs() < 1e-12, "{name} {key}: {} vs {g}", q[i]);
        }
    }
}

#[test]
fn residual_names_through_the_trait() {
    let m: Box<dyn DynamicsModel> = Registry::<dyn DynamicsModel>::get()
        .build(
            "mass-spring-damper",
            &PluginParams::empty(&["derivation", "dynamics"]),
            &BuildContext::default(),
        )
        .unwrap();
    let x = vec![0.0, 1.0, 0.0];
    let r = m.residuals(&DynamicsSignals {
        x: &x,
        xd: &[1.0, 0.0, -1.0],
        xdd: &[-1.0, -1.0, -1.0],
        force: &x,
        duration: 1.0,
        axis: taskframe_core::Axis::X,
        others: &[],
    });
    assert!(
        m.offset_fits(&DynamicsSignals {
            x: &x,
            xd: &[1.0, 1.0, 1.0],
            xdd: &[0.0, 0.0, 0.0],
            force: &[2.0, 2.0, 2.0],
            duration: 1.0,
            axis: taskframe_core::Axis::X,
            others: &[],
        })
        .is_empty(),
        "the mass-spring-damper fits no offsets"
    );
    let names: Vec<&str> = r.iter().map(|(n, _)| n.as_str()).collect();
    assert_eq!(names, ["q_k", "q_b", "q_m"]);
    assert_eq!(r[0].1, 0.0);
}

#[test]
fn unknown_parameter_is_a_recipe_error_with_line() {
    let params = PluginParams {
        table_path: vec!["dyn".into()],
        source: Some(RecipeSource::new(
            "r.toml",
            "[dyn]\nplugin = \"mass-spring-damper\"\nmass = 2.0\n",
        )),
        table: Default::default(),
    };
    let e = match Registry::<dyn DynamicsModel>::get().build(
        "mass-spring-damper",
        &params,
        &BuildContext::default(),
    ) {
        Err(e) => e,
        Ok(_) => panic!("accepted an unknown key"),
    };
    assert_eq!(e.problems[0].location.line, Some(3), "{e}");
    assert!(e.to_string().contains("mass"), "{e}");
}

proptest! {
    #[test]
    fn residuals_are_finite_and_bounded(
        x in prop::collection::vec(-1e6f64..1e6, 2..60),
        f in prop::collection::vec(-1e6f64..1e6, 60),
        duration in 0.0f64..100.0,
        constant in any::<bool>(),
    ) {
        let n = x.len();
        let f = if constant { vec![f[0]; n] } else { f[..n].to_vec() };
        let q = q_of(&x, &f, duration);
        for v in q {
            prop_assert!(v.is_finite() && (0.0..=4.0).contains(&v), "{q:?}");
        }
    }
}
