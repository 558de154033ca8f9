//! Known-answer tests of `peternel2017` (method.md §3–§4): analytic
//! dynamics cases, the paper's task shapes, the zero-division rules, the
//! stiffness law, recipe errors and a no-NaN property.

mod support;

use std::collections::BTreeMap;
use std::f64::consts::PI;

use support::*;
use taskframe_authority::*;
use taskframe_core::params::{PluginParams, RecipeSource};
use taskframe_core::phase::PhaseVariable;
use taskframe_core::plugin::{
    BuildContext, Derivation, DynamicsModel, DynamicsSignals, StiffnessParams,
};
use taskframe_core::registry::{ParamDoc, PluginEntry, Registry};
use taskframe_core::strategy::{Condition, ControllerKind, Reference, Strategy};
use taskframe_core::{Axis, PhaseSet, RecipeError, Segment};
// Links `mass-spring-damper` into this test binary.
use taskframe_dynamics as _;

fn derive(phase: &PhaseSet) -> Strategy {
    let s = default_derivation()
        .derive(phase, &StiffnessParams::default())
        .expect("derives");
    assert_no_nan(&s);
    s
}

fn two_trials(n: usize) -> Vec<TrialSpec> {
    vec![
        TrialSpec {
            name: "a",
            segments: n,
            emg: None,
        },
        TrialSpec {
            name: "b",
            segments: n,
            emg: None,
        },
    ]
}

fn sig(f: impl Fn(usize, usize, f64) -> f64 + 'static) -> Signal {
    Box::new(f)
}

#[test]
fn registered() {
    let names = Registry::<dyn Derivation>::get().names();
    for (table, name) in PLUGINS {
        assert_eq!(*table, "derivation");
        assert!(names.contains(name), "{name} not in {names:?}");
    }
}

#[test]
fn derivative_of_a_parabola_is_exact_inside_and_one_sided_at_the_ends() {
    // v = t² on a grid of step dt: the central difference is exactly 2 t
    // inside; the ends are (v[1] − v[0]) / dt = dt and
    // (v[N−1] − v[N−2]) / dt = 2 t[N−1] − dt (numpy.gradient's edges).
    let dt = 0.013;
    let t: Vec<f64> = (0..37).map(|k| k as f64 * dt).collect();
    let v: Vec<f64> = t.iter().map(|t| t * t).collect();
    let mut d = vec![0.0; v.len()];
    derivative_into(&v, dt, &mut d);
    let n = v.len();
    assert!((d[0] - dt).abs() < 1e-12, "{}", d[0]);
    assert!(
        (d[n - 1] - (2.0 * t[n - 1] - dt)).abs() < 1e-12,
        "{}",
        d[n - 1]
    );
    for j in 1..n - 1 {
        assert!((d[j] - 2.0 * t[j]).abs() < 1e-12, "{j}: {}", d[j]);
    }
    // And it is the one operator of the workspace (dynamics re-exports it too).
    let mut b = vec![0.0; n];
    taskframe_dynamics::derivative_into(&v, dt, &mut b);
    assert_eq!(d, b);
}

#[test]
fn division_rule() {
    assert_eq!(ratio(2.0, 0.0), f64::INFINITY);
    assert_eq!(ratio(0.0, 0.0), 0.0);
    assert_eq!(ratio(6.0, 3.0), 2.0);
    assert_eq!(ratio(f64::INFINITY, 4.0), f64::INFINITY);
    assert!(!ratio(f64::INFINITY, f64::INFINITY).is_nan());
}

/// Amplitude that varies by ±5 % from segment to segment (consistent but
/// not identical repetitions, w ≈ 100).
///
/// Less variation would make even the tiny mean of a cosine on the grid
/// (both ends included: mean = A/N) a "consistent offset" by condition 1.
fn amp(t: usize, s: usize) -> f64 {
    1.0 + 0.1 * noise(t, s, 1)
}

mod dynamics_cases {
    use super::*;

    const T: f64 = 1.25;

    fn case(force: Signal) -> (Strategy, PhaseSet) {
        let cols = Columns {
            duration: T,
            motion: vec![("x", sig(|t, s, p| 0.1 * amp(t, s) * sin(p)))],
            force: vec![("fx", force)],
        };
        let phase = phase_set(&two_trials(4), &cols);
        (derive(&phase), phase)
    }

    #[test]
    fn spring_force_is_position_by_condition_3() {
        // F = k x: the force is the spring's reaction to the motion.
        let (s, _) = case(sig(|t, s, p| 800.0 * 0.1 * amp(t, s) * sin(p)));
        let x = &s.axes[&Axis::X];
        assert!(x.metrics["q_k"].value < 1e-9, "{:?}", x.metrics["q_k"]);
        assert!(x.metrics["w_pos"].holds() && x.metrics["w_force"].holds());
        assert!(!x.metrics["f1"].holds());
        assert_eq!(x.controller, ControllerKind::Position);
        assert_eq!(x.decided_by, Condition::Condition3);
        assert_eq!(x.explained_by.as_deref(), Some("q_k"));
        assert!(x.reason.contains("q_k"), "{}", x.reason);
        match &x.reference {
            Reference::Pattern {
                variable,
                values,
                duration_s,
            } => {
                assert_eq!(variable, "x");
                assert_eq!(values.len(), 100);
                assert!((duration_s - T).abs() < 1e-12);
                assert!((values[25] - 0.1 * sin(25.0 / 99.0)).abs() < 2e-3);
            }
            r => panic!("{r:?}"),
        }
        // The margin is threshold − value for a `<` test.
        let q = x.metrics["q_k"];
        assert!((q.margin - (0.3 - q.value)).abs() < 1e-15);
        // Unused axes y, z are all-zero: free, and finite metrics.
        assert_eq!(s.axes[&Axis::Y].controller, ControllerKind::Free);
        assert_eq!(s.axes[&Axis::Y].metrics["w_pos"].value, 0.0);
    }

    #[test]
    fn damper_force_gives_q_b_near_zero() {
        let w = 2.0 * PI / T;
        let (s, _) = case(sig(move |t, s, p| 30.0 * 0.1 * amp(t, s) * w * cos(p)));
        let x = &s.axes[&Axis::X];
        assert!(x.metrics["q_b"].value < 0.01, "{:?}", x.metrics);
        assert!(x.metrics["q_k"].value > 0.8 && x.metrics["q_m"].value > 0.8);
        assert_eq!(x.controller, ControllerKind::Position);
        assert_eq!(x.explained_by.as_deref(), Some("q_b"));
    }

    #[test]
    fn mass_force_gives_q_m_near_zero() {
        // F = m ẍ = −m A ω² sin: the signed comparison rejects the spring
        // (F* = −x*, q_k = 4/π) and accepts the mass.
        let w = 2.0 * PI / T;
        let (s, _) = case(sig(move |t, s, p| -2.0 * 0.1 * amp(t, s) * w * w * sin(p)));
        let x = &s.axes[&Axis::X];
        let qm = x.metrics["q_m"].value;
        assert!(qm < 0.05, "q_m = {qm}");
        // μ_F ∝ −μ_x exactly, so q_k = mean|2 sin_j| / (range(sin_j)/2) on
        // the grid (≈ 4/π).
        let sj: Vec<f64> = (0..100).map(|j| sin(j as f64 / 99.0)).collect();
        let qk = mean(&sj.iter().map(|v| 2.0 * v.abs()).collect::<Vec<_>>()) / (range(&sj) / 2.0);
        assert!(
            (x.metrics["q_k"].value - qk).abs() < 1e-9,
            "{}",
            x.metrics["q_k"].value
        );
        assert!((qk - 4.0 / PI).abs() < 0.02);
        assert_eq!(x.controller, ControllerKind::Position);
        assert_eq!(x.decided_by, Condition::Condition3);
        assert_eq!(x.explained_by.as_deref(), Some("q_m"));
    }

    #[test]
    fn unrelated_consistent_force_is_an_unresolved_conflict() {
        // x = sin 2πφ, F = sin 4πφ: both consistent, no term of (7) fits
        // (numpy: q_k ≈ q_b ≈ q_m ≈ 0.79).
        let force = |t: usize, s: usize, p: f64| 5.0 * amp(t, s) * (4.0 * PI * p).sin();
        let cols = || Columns {
            duration: T,
            motion: vec![("x", sig(|t, s, p| 0.1 * amp(t, s) * sin(p)))],
            force: vec![("fx", sig(force))],
        };
        let phase = phase_set(&two_trials(4), &cols());
        let s = derive(&phase);
        let x = &s.axes[&Axis::X];
        for q in ["q_k", "q_b", "q_m"] {
            assert!(
                (x.metrics[q].value - 0.79).abs() < 0.02,
                "{q} = {}",
                x.metrics[q].value
            );
            assert!(!x.metrics[q].holds());
        }
        assert_eq!(x.controller, ControllerKind::Free);
        assert_eq!(x.decided_by, Condition::Condition3);
        assert_eq!(x.explained_by, None);
        assert_eq!(x.reference, Reference::None);
        assert!(x.reason.contains("unresolved"), "{}", x.reason);

        for (u, kind, var) in [
            (UnresolvedConflict::Position, ControllerKind::Position, "x"),
            (UnresolvedConflict::Force, ControllerKind::Force, "fx"),
        ] {
            let s = with_unresolved(u)
                .derive(&phase, &Default::default())
                .unwrap();
            let x = &s.axes[&Axis::X];
            assert_eq!(x.controller, kind);
            assert_eq!(x.decided_by, Condition::Condition3);
            assert_eq!(x.explained_by, None);
            match &x.reference {
                Reference::Pattern { variable, .. } => assert_eq!(variable, var),
                r => panic!("{r:?}"),
            }
        }
    }
}

mod paper_tasks {
    use super::*;

    /// Wiping (Fig. 4): elliptic motion in x-y with inertial forces, a
    /// constant push in z at −16.2 N (trial "low") and −28.0 N ("high"),
    /// EMG with mean activations 0.1 and 0.25.
    fn wiping() -> PhaseSet {
        let t_seg = 1.0;
        let w = 2.0 * PI / t_seg;
        let level = |t: usize| if t == 0 { -16.2 } else { -28.0 };
        let cols = Columns {
            duration: t_seg,
            motion: vec![
                ("x", sig(|t, s, p| 0.1 * amp(t, s) * sin(p))),
                ("y", sig(|t, s, p| 0.05 * amp(t, s) * cos(p))),
            ],
            force: vec![
                (
                    "fx",
                    sig(move |t, s, p| -1.5 * 0.1 * amp(t, s) * w * w * sin(p)),
                ),
                (
                    "fy",
                    sig(move |t, s, p| -1.5 * 0.05 * amp(t, s) * w * w * cos(p)),
                ),
                // ±0.5 N from segment to segment (zero mean per trial) and a
                // small consistent ripple of zero mean.
                (
                    "fz",
                    sig(move |t, s, p| {
                        level(t) + if s % 2 == 0 { 0.5 } else { -0.5 } + 0.2 * sin(p)
                    }),
                ),
            ],
        };
        let trials = vec![
            TrialSpec {
                name: "low",
                segments: 4,
                emg: Some(vec![0.05, 0.15]),
            },
            TrialSpec {
                name: "high",
                segments: 4,
                emg: Some(vec![0.2, 0.3]),
            },
        ];
        phase_set(&trials, &cols)
    }

    #[test]
    fn wiping_matches_the_paper() {
        let s = derive(&wiping());
        let z = &s.axes[&Axis::Z];
        assert_eq!(z.controller, ControllerKind::ForceOffset);
        assert_eq!(z.decided_by, Condition::Condition1);
        assert!(z.metrics["f1"].holds() && z.metrics["f2"].holds());
        match &z.reference {
            Reference::Offset { offset, per_trial } => {
                assert!((offset + 22.1).abs() < 1e-9, "{offset}");
                assert_eq!(per_trial.len(), 2);
                assert!((per_trial[0] + 16.2).abs() < 1e-9, "{per_trial:?}");
                assert!((per_trial[1] + 28.0).abs() < 1e-9, "{per_trial:?}");
            }
            r => panic!("{r:?}"),
        }
        for a in [Axis::X, Axis::Y] {
            let d = &s.axes[&a];
            assert_eq!(d.controller, ControllerKind::Position, "{a}: {}", d.reason);
            assert_eq!(d.decided_by, Condition::Condition3);
            assert_eq!(d.explained_by.as_deref(), Some("q_m"));
            assert!(d.metrics["q_m"].value < 0.3);
        }
        // Stiffness: s by hand = (16.2 / 0.1) / (28.0 / 0.25) = 81/56.
        let st = &s.stiffness;
        assert!(st.coupled, "{}", st.reason);
        assert_eq!(st.variable, Some(Axis::Z));
        assert!((st.s.unwrap() - 81.0 / 56.0).abs() < 1e-12, "{:?}", st.s);
        assert_eq!(st.per_trial.len(), 2);
        let (low, high) = (&st.per_trial[0], &st.per_trial[1]);
        assert_eq!((low.trial.as_str(), high.trial.as_str()), ("low", "high"));
        assert!((low.force_reference.unwrap() - 16.2).abs() < 1e-9);
        assert!((high.force_reference.unwrap() - 28.0).abs() < 1e-9);
        // The paper's 1048 and 1520 N/m on x and y; K_const elsewhere.
        for a in [0, 1] {
            assert!((low.k[a] - 1048.0).abs() < 1e-9, "{:?}", low.k);
            assert!((high.k[a] - 1520.0).abs() < 1e-9, "{:?}", high.k);
        }
        assert_eq!(low.k[2], 400.0);
        assert_eq!(&low.k[3..], &[200.0; 3]);
        assert_eq!(
            st.reason,
            "coupled to fz: s_z = 1.446 lies in [0.5, 2], so K = K_const + k_K |fz| on the position axes (x, y)."
        );
        assert_eq!(
            z.reason,
            "condition 1 holds: the force offset -22.1 N is consistent (f1 = 3.732 > 2) and dominates its pattern (f2 = 9.332 > 0.1), so the axis controls a constant force (per trial: -16.2, -28 N)."
        );
        // The law the controller evaluates matches the per-trial values.
        assert!((st.stiffness(Axis::X, true, -16.2) - 1048.0).abs() < 1e-9);
        assert_eq!(st.stiffness(Axis::Z, false, -16.2), 400.0);
    }

    #[test]
    fn drilling_is_force_by_condition_2() {
        // Large offset (f1 > 2) but a dominant consistent pattern
        // (f2 < 0.1), and a position that drifts 1 cm per repetition.
        let cols = Columns {
            duration: 2.0,
            motion: vec![("x", sig(|t, s, p| 0.01 * (4 * t + s) as f64 + 0.002 * p))],
            force: vec![(
                "fx",
                sig(|_, s, p| {
                    let bell = (PI * p).sin().powi(2) - 0.5;
                    25.0 + 60.0 * bell + if s % 2 == 0 { 5.0 } else { -5.0 }
                }),
            )],
        };
        let s = derive(&phase_set(&two_trials(4), &cols));
        let x = &s.axes[&Axis::X];
        let (f1, f2) = (x.metrics["f1"], x.metrics["f2"]);
        // by hand: σ_F = 5 at every φ, mean μ_F ≈ 25 → f1 ≈ 5; range ≈ 60
        assert!((f1.value - 5.0).abs() < 0.1, "{f1:?}");
        assert!(f1.holds() && !f2.holds(), "{f2:?}");
        assert!((f2.value - 5.0 / 60.0).abs() < 0.01, "{f2:?}");
        assert!((x.metrics["w_force"].value - 12.0).abs() < 0.1);
        assert!(x.metrics["w_pos"].value < 5.0);
        assert_eq!(x.controller, ControllerKind::Force);
        assert_eq!(x.decided_by, Condition::Condition2);
        match &x.reference {
            Reference::Pattern { variable, .. } => assert_eq!(variable, "fx"),
            r => panic!("{r:?}"),
        }
        // No EMG: constant stiffness, and the reason says so.
        assert!(!s.stiffness.coupled);
        assert!(
            s.stiffness.reason.contains("no EMG"),
            "{}",
            s.stiffness.reason
        );
        assert_eq!(
            s.stiffness.per_trial[0].k,
            StiffnessParams::default().k_const
        );
    }

    /// Sawing (Fig. 6): x spring-like, y inconsistent position with a
    /// zero-mean consistent force, z a constant push of −10 / −12 N with
    /// activations 0.25 / 0.27 (s_z = 0.9 by hand).
    #[test]
    fn sawing_matches_the_paper() {
        let cols = Columns {
            duration: 1.5,
            motion: vec![
                ("x", sig(|t, s, p| 0.15 * amp(t, s) * sin(p))),
                ("y", sig(|t, s, p| 0.02 * noise(t, s, 7) + 0.001 * sin(p))),
            ],
            force: vec![
                ("fx", sig(|t, s, p| 200.0 * 0.15 * amp(t, s) * sin(p))),
                // σ = 2 at every φ, range 12: w_F just above 5; per-trial
                // means 0 and 0.1 keep s_y far outside [0.5, 2].
                (
                    "fy",
                    sig(|t, s, p| {
                        6.0 * sin(p) + if s % 2 == 0 { 2.0 } else { -2.0 } + 0.1 * t as f64
                    }),
                ),
                (
                    "fz",
                    sig(|t, s, p| {
                        (if t == 0 { -10.0 } else { -12.0 })
                            + if s % 2 == 0 { 0.3 } else { -0.3 }
                            + 0.1 * sin(p)
                    }),
                ),
            ],
        };
        let trials = vec![
            TrialSpec {
                name: "t1",
                segments: 4,
                emg: Some(vec![0.25]),
            },
            TrialSpec {
                name: "t2",
                segments: 4,
                emg: Some(vec![0.27]),
            },
        ];
        let s = derive(&phase_set(&trials, &cols));
        let (x, y, z) = (&s.axes[&Axis::X], &s.axes[&Axis::Y], &s.axes[&Axis::Z]);
        assert_eq!(z.controller, ControllerKind::ForceOffset, "{}", z.reason);
        assert_eq!(x.controller, ControllerKind::Position);
        assert_eq!(x.explained_by.as_deref(), Some("q_k"));
        assert_eq!(y.controller, ControllerKind::Force, "{}", y.reason);
        assert_eq!(y.decided_by, Condition::Condition2);
        let wf = y.metrics["w_force"].value;
        assert!(wf > 5.0 && wf < 6.1, "w_force = {wf}");
        assert!(y.metrics["w_pos"].value < 5.0);
        let st = &s.stiffness;
        assert!(st.coupled, "{}", st.reason);
        assert_eq!(st.variable, Some(Axis::Z));
        // (10 / 0.25) / (12 / 0.27) = 0.9
        assert!((st.s.unwrap() - 0.9).abs() < 1e-12, "{:?}", st.s);
        assert_eq!(st.candidates.len(), 2, "{:?}", st.candidates);
        // s_y = (|mean fy¹| / 0.25) / (|mean fy²| / 0.27): mean fy¹ is only
        // rounding noise, so s_y is ~0, far outside the band.
        assert!(st.candidates[&Axis::Y] < 0.5, "{:?}", st.candidates);
        // K on x (k_K = 40) at 10 and 12 N; y is force-controlled: K_const.
        assert!((st.per_trial[0].k[0] - 800.0).abs() < 1e-9);
        assert!((st.per_trial[1].k[0] - 880.0).abs() < 1e-9);
        assert_eq!(st.per_trial[1].k[1], 400.0);
    }
}

mod simple_cases {
    use super::*;

    #[test]
    fn constant_push_is_force_offset_by_condition_1() {
        let cols = Columns {
            duration: 0.8,
            motion: vec![("x", sig(|t, s, _| 0.001 * noise(t, s, 3)))],
            force: vec![(
                "fx",
                sig(|t, s, p| {
                    let level = if t == 0 { 7.0 } else { 9.0 };
                    level + 0.3 * noise(t, s, 4) + 0.01 * noise(t, s, (p * 1e4) as u64)
                }),
            )],
        };
        let phase = phase_set(&two_trials(5), &cols);
        let s = derive(&phase);
        let x = &s.axes[&Axis::X];
        assert_eq!(x.controller, ControllerKind::ForceOffset, "{}", x.reason);
        assert_eq!(x.decided_by, Condition::Condition1);
        let v = phase.var("fx").unwrap();
        let expect_trial: Vec<f64> = v.trial_mu.iter().map(|t| mean(t)).collect();
        match &x.reference {
            Reference::Offset { offset, per_trial } => {
                assert!((offset - mean(&v.mu)).abs() < 1e-12);
                assert!((offset - 8.0).abs() < 0.2, "{offset}");
                assert_eq!(per_trial, &expect_trial);
                assert!((per_trial[0] - 7.0).abs() < 0.2 && (per_trial[1] - 9.0).abs() < 0.2);
            }
            r => panic!("{r:?}"),
        }
        // f1 by hand: |mean μ| / mean σ; f2 = f1 / range μ.
        let f1 = mean(&v.mu).abs() / mean(&v.sigma);
        assert!((x.metrics["f1"].value - f1).abs() < 1e-12);
        assert!((x.metrics["f2"].value - f1 / range(&v.mu)).abs() < 1e-9);
        assert!(x.reason.starts_with("condition 1 holds"), "{}", x.reason);
    }

    #[test]
    fn noise_only_is_free_by_condition_2() {
        let cols = Columns {
            duration: 1.0,
            motion: vec![("x", sig(|t, s, p| 0.01 * noise(t, s, (p * 1e6) as u64)))],
            force: vec![("fx", sig(|t, s, p| 2.0 * noise(t + 9, s, (p * 1e6) as u64)))],
        };
        let s = derive(&phase_set(&two_trials(6), &cols));
        let x = &s.axes[&Axis::X];
        assert_eq!(x.controller, ControllerKind::Free, "{}", x.reason);
        assert_eq!(x.decided_by, Condition::Condition2);
        assert!(!x.metrics["f1"].holds());
        assert!(x.metrics["w_pos"].value < 5.0 && x.metrics["w_force"].value < 5.0);
        assert_eq!(x.reference, Reference::None);
        // Every metric is there, also those not needed.
        let keys: Vec<&str> = x.metrics.keys().map(String::as_str).collect();
        assert_eq!(keys, ["f1", "f2", "q_b", "q_k", "q_m", "w_force", "w_pos"]);
        assert!(!s.stiffness.coupled);
        assert!(s.stiffness.reason.contains("no axis is force-controlled"));
    }

    #[test]
    fn rotational_axes_are_analysed_like_translational_ones() {
        let cols = Columns {
            duration: 1.0,
            motion: vec![("rx", sig(|t, s, p| 0.3 * amp(t, s) * sin(p)))],
            force: vec![
                ("tx", sig(|t, s, p| 4.0 * 0.3 * amp(t, s) * sin(p))),
                ("tz", sig(|t, s, _| 1.5 + 0.05 * noise(t, s, 2))),
            ],
        };
        let s = derive(&phase_set(&two_trials(3), &cols));
        assert_eq!(s.axes.len(), 6);
        let rx = &s.axes[&Axis::Rx];
        assert_eq!(rx.controller, ControllerKind::Position);
        assert_eq!(rx.explained_by.as_deref(), Some("q_k"));
        let rz = &s.axes[&Axis::Rz];
        assert_eq!(rz.controller, ControllerKind::ForceOffset);
        assert!(rz.reason.contains("N·m"), "{}", rz.reason);
    }
}

/// A phase set made directly (no trials), N points, one trial per entry of
/// `acts`, two segments per trial.
fn direct(
    n: usize,
    vars: &[(&str, Vec<f64>, Vec<f64>)],
    trial_mu: impl Fn(&str, usize) -> Vec<f64>,
    acts: Vec<Option<f64>>,
) -> PhaseSet {
    let trials: Vec<String> = (0..acts.len()).map(|i| format!("t{i}")).collect();
    let mut variables = BTreeMap::new();
    for (name, mu, sigma) in vars {
        variables.insert(
            name.to_string(),
            PhaseVariable {
                mu: mu.clone(),
                sigma: sigma.clone(),
                trial_mu: (0..acts.len()).map(|i| trial_mu(name, i)).collect(),
                samples: Vec::new(),
            },
        );
    }
    PhaseSet {
        phase: (0..n).map(|j| j as f64 / (n - 1) as f64).collect(),
        segments: trials
            .iter()
            .map(|_| vec![Segment::linear(0.0, 1.0), Segment::linear(1.0, 2.0)])
            .collect(),
        trials,
        mean_duration: 1.0,
        variables,
        trial_activation: acts,
    }
}

mod zero_division {
    use super::*;

    fn xyz(x: Vec<f64>, sx: Vec<f64>, f: Vec<f64>, sf: Vec<f64>) -> PhaseSet {
        let n = x.len();
        let z = vec![0.0; n];
        direct(
            n,
            &[
                ("x", x.clone(), sx),
                ("fx", f.clone(), sf),
                ("y", z.clone(), z.clone()),
                ("fy", z.clone(), z.clone()),
                ("z", z.clone(), z.clone()),
                ("fz", z.clone(), z),
            ],
            move |name, _| match name {
                "x" => x.clone(),
                "fx" => f.clone(),
                _ => vec![0.0; n],
            },
            vec![None],
        )
    }

    #[test]
    fn identical_constant_push_gives_infinite_f1_and_f2() {
        let s = derive(&xyz(vec![0.5; 5], vec![0.0; 5], vec![5.0; 5], vec![0.0; 5]));
        let x = &s.axes[&Axis::X];
        // f1 = 5/0 = ∞, f2 = ∞/0 = ∞, w = 0/0 = 0, all q = 0 (constants → 0)
        assert_eq!(x.metrics["f1"].value, f64::INFINITY);
        assert_eq!(x.metrics["f1"].margin, f64::INFINITY);
        assert_eq!(x.metrics["f2"].value, f64::INFINITY);
        assert_eq!(x.metrics["w_pos"].value, 0.0);
        assert_eq!(x.metrics["w_force"].value, 0.0);
        assert_eq!(x.metrics["w_force"].margin, -5.0);
        for q in ["q_k", "q_b", "q_m"] {
            assert_eq!(x.metrics[q].value, 0.0);
        }
        assert_eq!(x.controller, ControllerKind::ForceOffset);
        assert!(x.reason.contains("f1 = inf > 2"), "{}", x.reason);
        // The JSON writes ∞ as "inf".
        let j = taskframe_core::report::axis_json(x);
        assert_eq!(j["f1"], "inf");
        assert_eq!(j["margins"]["f2"], "inf");
        // Zero signals elsewhere: 0/0 = 0 everywhere, free by condition 2.
        let y = &s.axes[&Axis::Y];
        assert_eq!(y.controller, ControllerKind::Free);
        assert_eq!(y.decided_by, Condition::Condition2);
        for m in y.metrics.values() {
            assert_eq!(m.value, 0.0);
        }
    }

    #[test]
    fn exact_pattern_with_zero_sigma_is_infinitely_consistent() {
        let x = vec![0.0, 1.0, 0.0, -1.0];
        // position only: w_pos = 2/0 = ∞, w_force = 0/0 = 0 → position (2)
        let s = derive(&xyz(x.clone(), vec![0.0; 4], vec![0.0; 4], vec![0.0; 4]));
        let d = &s.axes[&Axis::X];
        assert_eq!(d.metrics["w_pos"].value, f64::INFINITY);
        assert_eq!(d.controller, ControllerKind::Position);
        assert_eq!(d.decided_by, Condition::Condition2);
        // both exact (zero-mean force so f1 = 0/0 = 0): conflict, F = k x
        let s = derive(&xyz(x.clone(), vec![0.0; 4], x.clone(), vec![0.0; 4]));
        let d = &s.axes[&Axis::X];
        assert_eq!(d.metrics["f1"].value, 0.0);
        assert_eq!(d.metrics["w_force"].value, f64::INFINITY);
        assert_eq!(d.metrics["q_k"].value, 0.0);
        assert_eq!(d.controller, ControllerKind::Position);
        assert_eq!(d.decided_by, Condition::Condition3);
    }

    #[test]
    fn zero_activation_follows_the_same_rules() {
        // s = (|m_i|/A_i) / (|m_j|/A_j)
        assert_eq!(s_factor(10.0, 0.0, 20.0, 0.5), Ok(f64::INFINITY));
        assert_eq!(s_factor(10.0, 0.5, 20.0, 0.0), Ok(0.0));
        assert_eq!(s_factor(0.0, 0.0, 20.0, 0.5), Ok(0.0));
        assert_eq!(s_factor(0.0, 0.0, 0.0, 0.0), Ok(0.0));
        assert!(s_factor(10.0, 0.0, 20.0, 0.0).is_err());
        assert!(s_factor(10.0, -0.1, 20.0, 0.2).is_err());
        assert!((s_factor(-16.2, 0.1, -28.0, 0.25).unwrap() - 81.0 / 56.0).abs() < 1e-12);
    }
}

mod stiffness {
    use super::*;

    /// z and y force offsets with per-trial means `(fy, fz)`, x position.
    fn two_force_axes(fy: [f64; 2], fz: [f64; 2], acts: Vec<Option<f64>>) -> PhaseSet {
        let n = 6;
        let x: Vec<f64> = (0..n).map(|j| (j as f64).sin()).collect();
        let c = |v: f64| vec![v; n];
        let k = acts.len();
        let mean_of = |v: [f64; 2]| v[0].min(v[k - 1]) * 0.5 + v[k - 1].max(v[0]) * 0.5;
        let (my, mz) = (mean_of(fy), mean_of(fz));
        direct(
            n,
            &[
                ("x", x.clone(), c(0.01)),
                ("fx", c(0.0), c(0.0)),
                ("y", c(0.0), c(0.0)),
                ("fy", c(my), c(0.5)),
                ("z", c(0.0), c(0.0)),
                ("fz", c(mz), c(0.5)),
            ],
            move |name, i| {
                let i = if i == 0 { 0 } else { 1 };
                match name {
                    "fy" => c(fy[i]),
                    "fz" => c(fz[i]),
                    "x" => x.clone(),
                    _ => c(0.0),
                }
            },
            acts,
        )
    }

    fn law(phase: &PhaseSet) -> taskframe_core::strategy::StiffnessLaw {
        derive(phase).stiffness
    }

    #[test]
    fn the_axis_with_s_closest_to_one_is_chosen() {
        // s_y = (4/0.2)/(6/0.25) = 0.8333 (|ln| 0.182),
        // s_z = (10/0.2)/(11/0.25) = 1.1364 (|ln| 0.128): z wins.
        let acts = vec![Some(0.2), Some(0.25)];
        let st = law(&two_force_axes([4.0, 6.0], [10.0, 11.0], acts.clone()));
        assert!(st.coupled, "{}", st.reason);
        assert_eq!(st.variable, Some(Axis::Z));
        assert!((st.candidates[&Axis::Y] - 20.0 / 24.0).abs() < 1e-12);
        assert!((st.candidates[&Axis::Z] - 50.0 / 44.0).abs() < 1e-12);
        assert!(st.reason.contains("closest to 1"), "{}", st.reason);
        // K on the position axis x at 10 and 11 N
        assert!((st.per_trial[0].k[0] - 800.0).abs() < 1e-9);
        assert!((st.per_trial[1].k[0] - 840.0).abs() < 1e-9);
        // swap: now y (s = 50/44 … ) is closer
        let st = law(&two_force_axes([10.0, 11.0], [4.0, 6.0], acts));
        assert_eq!(st.variable, Some(Axis::Y));
    }

    #[test]
    fn uncoupled_cases_say_why() {
        // s outside [1/2, 2]: (10/0.1)/(11/0.5) = 4.5
        let st = law(&two_force_axes(
            [0.0, 0.0],
            [10.0, 11.0],
            vec![Some(0.1), Some(0.5)],
        ));
        assert!(!st.coupled);
        assert!((st.candidates[&Axis::Z] - 100.0 / 22.0).abs() < 1e-12);
        assert!(
            st.reason.contains("no force-controlled axis has s in"),
            "{}",
            st.reason
        );
        assert!(st
            .per_trial
            .iter()
            .all(|t| t.k == StiffnessParams::default().k_const));
        // one trial
        let st = law(&two_force_axes([4.0, 4.0], [10.0, 10.0], vec![Some(0.1)]));
        assert!(!st.coupled);
        assert!(st.reason.contains("only one trial"), "{}", st.reason);
        // a trial without EMG
        let st = law(&two_force_axes(
            [4.0, 6.0],
            [10.0, 11.0],
            vec![Some(0.1), None],
        ));
        assert!(!st.coupled);
        assert!(
            st.reason.contains("`t1`") && st.reason.contains("no EMG"),
            "{}",
            st.reason
        );
        // zero activation in both trials with force: s cannot be formed
        let st = law(&two_force_axes(
            [4.0, 6.0],
            [10.0, 11.0],
            vec![Some(0.0), Some(0.0)],
        ));
        assert!(!st.coupled);
        assert!(st.candidates.is_empty());
        assert!(st.reason.contains("cannot be formed"), "{}", st.reason);
    }

    #[test]
    fn s_from_raw_emg_with_known_rectified_means() {
        // Raw EMG: an 80 Hz carrier of amplitude a has the rectified mean
        // 2a/π; with amplitudes 0.5 and 1.0 and forces 10 and 20 N,
        // s = (10 / (1/π)) / (20 / (2/π)) = 1.
        use taskframe_core::phase::PhaseParams;
        use taskframe_core::signal::EmgParams;
        use taskframe_core::trial::{Emg, EmgKind, Stream};
        use taskframe_core::Trial;
        let mut trials = Vec::new();
        let mut segs = Vec::new();
        for (ti, (force, a)) in [(10.0, 0.5), (20.0, 1.0)].into_iter().enumerate() {
            let mut motion = Stream::with_names(&["x", "y", "z"]);
            let mut f = Stream::with_names(&["fx", "fy", "fz"]);
            for k in 0..=600 {
                let t = k as f64 * 0.01;
                motion.push(t, &[0.1 * (2.0 * PI * t).sin(), 0.0, 0.0]);
                let wob = 0.2 * noise(ti, (t as usize) + 1, 5);
                f.push(t, &[0.0, 0.0, force + wob]);
            }
            let mut e = Stream::with_names(&["m0"]);
            for k in 0..8000 {
                let t = -1.0 + k as f64 * 0.001;
                e.push(t, &[0.3 + a * (2.0 * PI * 80.0 * t).sin()]);
            }
            trials.push(Trial {
                name: format!("t{ti}"),
                title: None,
                source: Default::default(),
                motion,
                force: f,
                emg: Some(Emg {
                    stream: e,
                    kind: EmgKind::Raw,
                    mvc: vec![1.0],
                }),
                bounds: None,
            });
            segs.push(
                (0..5)
                    .map(|s| Segment::linear(s as f64 + 0.5, s as f64 + 1.5))
                    .collect(),
            );
        }
        let phase = PhaseSet::build(
            &trials,
            &segs,
            &PhaseParams::default(),
            &EmgParams::default(),
        )
        .unwrap();
        for (i, a) in [0.5, 1.0].into_iter().enumerate() {
            let got = phase.trial_activation[i].unwrap();
            let expect = 2.0 * a / PI;
            assert!(
                (got - expect).abs() < 0.01 * expect,
                "A^{i} = {got} vs {expect}"
            );
        }
        let s = derive(&phase);
        assert_eq!(s.axes[&Axis::Z].controller, ControllerKind::ForceOffset);
        let st = &s.stiffness;
        assert!(st.coupled, "{}", st.reason);
        let fz = phase.var("fz").unwrap();
        let by_hand = (mean(&fz.trial_mu[0]) / phase.trial_activation[0].unwrap())
            / (mean(&fz.trial_mu[1]) / phase.trial_activation[1].unwrap());
        assert!((st.s.unwrap() - by_hand).abs() < 1e-12);
        assert!((st.s.unwrap() - 1.0).abs() < 0.01, "{:?}", st.s);
    }
}

mod recipe_errors {
    use super::*;

    fn build(derivation_table: &str) -> Result<Peternel2017, RecipeError> {
        let text = format!("[data]\nplugin = \"recorded\"\n\n[derivation]\nplugin = \"peternel2017\"\n{derivation_table}");
        let params = PluginParams {
            table_path: vec!["derivation".into()],
            source: Some(RecipeSource::new("wipe.toml", text)),
            table: Default::default(),
        };
        Peternel2017::from_recipe(&params, &BuildContext::default())
    }

    #[test]
    fn defaults_and_explicit_values() {
        let d = build("").unwrap();
        assert_eq!(d.params(), &Peternel2017Params::default());
        assert_eq!(d.models().len(), 1);
        let d = build(
            "f_th1 = 3.0\nunresolved_conflict = \"force\"\ndynamics = [\"mass-spring-damper\"]\n",
        )
        .unwrap();
        assert_eq!(d.params().f_th1, 3.0);
        assert_eq!(d.params().unresolved_conflict, UnresolvedConflict::Force);
        // through the registry, as the pipeline does
        let params = PluginParams::empty(&["derivation"]);
        assert!(Registry::<dyn Derivation>::get()
            .build("peternel2017", &params, &BuildContext::default())
            .is_ok());
    }

    #[test]
    fn unknown_key_names_its_line() {
        let e = build("f_th1 = 2.0\nf_th3 = 1.0\n").unwrap_err();
        let p = &e.problems[0];
        assert_eq!(p.location.line, Some(7), "{e}");
        assert!(p.message.contains("f_th3"), "{e}");
        assert_eq!(p.location.file.to_str(), Some("wipe.toml"));
    }

    #[test]
    fn wrong_type_and_bad_option() {
        let e = build("w_th = \"high\"\n").unwrap_err();
        assert_eq!(e.problems[0].location.line, Some(6), "{e}");
        let e = build("unresolved_conflict = \"maybe\"\n").unwrap_err();
        assert_eq!(e.problems[0].location.line, Some(6), "{e}");
        assert!(e.to_string().contains("free"), "{e}");
    }

    #[test]
    fn out_of_range_thresholds() {
        let e = build("f_th1 = -1.0\n").unwrap_err();
        let p = &e.problems[0];
        assert_eq!(p.location.key.as_deref(), Some("derivation.f_th1"), "{e}");
        assert_eq!(p.location.line, Some(6), "{e}");
        assert!(p.message.contains("≥ 0"), "{e}");
        let e = build("s_th = 0.5\n").unwrap_err();
        assert_eq!(
            e.problems[0].location.key.as_deref(),
            Some("derivation.s_th")
        );
        let e = build("q_th = nan\n").unwrap_err();
        assert_eq!(
            e.problems[0].location.key.as_deref(),
            Some("derivation.q_th")
        );
        // every problem at once
        let e = build("f_th1 = -1.0\nw_th = -2.0\ndynamics = [\"spring\"]\n").unwrap_err();
        assert_eq!(e.problems.len(), 3, "{e}");
    }

    #[test]
    fn unknown_dynamics_model_lists_the_registered_ones() {
        let e = build("\ndynamics = [\"mass-spring-dampr\"]\n").unwrap_err();
        let p = &e.problems[0];
        assert_eq!(
            p.location.key.as_deref(),
            Some("derivation.dynamics"),
            "{e}"
        );
        assert_eq!(p.location.line, Some(7), "{e}");
        assert!(p.message.contains("registered: "), "{e}");
        assert!(p.message.contains("mass-spring-damper"), "{e}");
        assert!(
            p.message.contains("did you mean `mass-spring-damper`"),
            "{e}"
        );
        let e = build("dynamics = []\n").unwrap_err();
        assert!(e.to_string().contains("at least one"), "{e}");
        let e = build("dynamics = [\"mass-spring-damper\", \"mass-spring-damper\"]\n").unwrap_err();
        assert!(e.to_string().contains("twice"), "{e}");
    }
}

/// A dynamics model defined outside `taskframe-dynamics` (here in a test
/// binary; a real one lives in its own crate): Coulomb friction
/// `F = μ N sign(ẋ)`, with residual `q_c = mean|F* − sign(ẋ)*|`.
#[derive(Debug, Clone)]
struct Coulomb;

impl DynamicsModel for Coulomb {
    fn residuals(&self, s: &DynamicsSignals<'_>) -> Vec<(String, f64)> {
        let sign: Vec<f64> =
            s.xd.iter()
                .map(|v| if *v == 0.0 { 0.0 } else { v.signum() })
                .collect();
        let f = taskframe_dynamics::normalise(s.force);
        let g = taskframe_dynamics::normalise(&sign);
        vec![(
            "q_c".into(),
            taskframe_dynamics::mean_abs_difference(&f, &g),
        )]
    }
}

/// A broken model: reuses `q_k` and returns NaN.
#[derive(Debug, Clone)]
struct Broken(&'static str);

impl DynamicsModel for Broken {
    fn residuals(&self, _: &DynamicsSignals<'_>) -> Vec<(String, f64)> {
        vec![(self.0.into(), f64::NAN)]
    }
}

taskframe_core::inventory::submit! {
    PluginEntry::<dyn DynamicsModel> {
        name: "test-coulomb",
        summary: "test only: Coulomb friction F = mu N sign(x')",
        params: &[] as &[ParamDoc],
        build: |_, _| Ok(Box::new(Coulomb)),
    }
}

taskframe_core::inventory::submit! {
    PluginEntry::<dyn DynamicsModel> {
        name: "test-clash",
        summary: "test only: reuses the name q_k",
        params: &[] as &[ParamDoc],
        build: |_, _| Ok(Box::new(Broken("q_k"))),
    }
}

mod extension {
    use super::*;

    fn with_models(models: &[&str]) -> Result<Peternel2017, RecipeError> {
        let list: Vec<String> = models.iter().map(|m| format!("\"{m}\"")).collect();
        let text = format!("[derivation]\ndynamics = [{}]\n", list.join(", "));
        let params = PluginParams {
            table_path: vec!["derivation".into()],
            source: Some(RecipeSource::new("r.toml", text)),
            table: Default::default(),
        };
        Peternel2017::from_recipe(&params, &BuildContext::default())
    }

    #[test]
    fn a_model_from_another_crate_resolves_a_friction_conflict() {
        // Wiping against friction: F = μN sign(ẋ), a square wave in phase
        // with the velocity. Mass-spring-damper cannot explain it (q_b =
        // 1 − 2/π ≈ 0.36 by numpy), Coulomb can.
        let cols = || Columns {
            duration: 1.0,
            motion: vec![("x", sig(|t, s, p| 0.1 * amp(t, s) * sin(p)))],
            force: vec![(
                "fx",
                sig(|t, s, p| {
                    let c = cos(p);
                    6.0 * amp(t, s) * if c.abs() < 1e-12 { 0.0 } else { c.signum() }
                }),
            )],
        };
        let phase = phase_set(&two_trials(4), &cols());
        let plain = derive(&phase);
        let x = &plain.axes[&Axis::X];
        assert!(
            (x.metrics["q_b"].value - 0.36).abs() < 0.02,
            "{:?}",
            x.metrics
        );
        assert_eq!(x.controller, ControllerKind::Free);

        let d = with_models(&["mass-spring-damper", "test-coulomb"]).unwrap();
        let s = d.derive(&phase, &Default::default()).unwrap();
        let x = &s.axes[&Axis::X];
        assert!(x.metrics["q_c"].value < 0.05, "{:?}", x.metrics);
        assert_eq!(x.controller, ControllerKind::Position);
        assert_eq!(x.explained_by.as_deref(), Some("q_c"));
    }

    #[test]
    fn clashing_or_nan_residuals_are_errors_not_nan() {
        let e = with_models(&["mass-spring-damper", "test-clash"]).unwrap_err();
        assert!(e.to_string().contains("q_k"), "{e}");
        assert_eq!(
            e.problems[0].location.key.as_deref(),
            Some("derivation.dynamics")
        );
        let d = Peternel2017::new(
            Peternel2017Params::default(),
            vec![NamedModel {
                name: "broken".into(),
                model: Box::new(Broken("q_z")),
            }],
        )
        .unwrap();
        let phase = phase_set(
            &two_trials(2),
            &Columns {
                duration: 1.0,
                motion: vec![],
                force: vec![],
            },
        );
        let e = d.derive(&phase, &Default::default()).unwrap_err();
        assert!(
            e.to_string().contains("broken") && e.to_string().contains("NaN"),
            "{e}"
        );
    }
}

mod bad_phase_sets {
    use super::*;

    #[test]
    fn non_finite_or_inconsistent_input_is_an_error() {
        let mk = |v: f64| {
            direct(
                3,
                &[
                    ("x", vec![0.0, v, 0.0], vec![0.0; 3]),
                    ("fx", vec![0.0; 3], vec![0.0; 3]),
                ],
                |_, _| vec![0.0; 3],
                vec![None],
            )
        };
        let d = default_derivation();
        assert!(d.derive(&mk(1.0), &Default::default()).is_ok());
        let e = d.derive(&mk(f64::NAN), &Default::default()).unwrap_err();
        assert!(e.to_string().contains("`x`"), "{e}");
        assert!(d.derive(&mk(f64::INFINITY), &Default::default()).is_err());
        let mut p = mk(1.0);
        p.mean_duration = 0.0;
        assert!(d.derive(&p, &Default::default()).is_err());
        let mut p = mk(1.0);
        p.variables.get_mut("fx").unwrap().sigma[1] = -1.0;
        assert!(d.derive(&p, &Default::default()).is_err());
        let mut p = mk(1.0);
        p.variables.remove("fx");
        let e = d.derive(&p, &Default::default()).unwrap_err();
        assert!(e.to_string().contains("no task-frame axis"), "{e}");
        let k = StiffnessParams {
            k_const: [f64::NAN, 0.0, 0.0, 0.0, 0.0, 0.0],
            ..Default::default()
        };
        assert!(d.derive(&mk(1.0), &k).is_err());
    }
}

mod properties {
    use super::*;
    use proptest::prelude::{
        any, prop, prop_assert, prop_assert_eq, prop_oneof, proptest, Just, ProptestConfig,
    };
    use proptest::strategy::Strategy as Gen;

    fn value() -> impl Gen<Value = f64> {
        prop_oneof![Just(0.0), Just(1.0), -1e3f64..1e3, -1e-6f64..1e-6]
    }

    fn row(n: usize, nonneg: bool) -> impl Gen<Value = Vec<f64>> {
        prop_oneof![
            Just(vec![0.0; n]),
            value().prop_map(move |c| vec![c; n]),
            prop::collection::vec(value(), n),
        ]
        .prop_map(move |v| {
            if nonneg {
                v.into_iter().map(f64::abs).collect()
            } else {
                v
            }
        })
    }

    fn phase_set() -> impl Gen<Value = PhaseSet> {
        (2usize..12, 1usize..4, any::<bool>()).prop_flat_map(|(n, trials, rot)| {
            let names: Vec<&'static str> = if rot {
                vec![
                    "x", "y", "z", "rx", "ry", "rz", "fx", "fy", "fz", "tx", "ty", "tz",
                ]
            } else {
                vec!["x", "y", "z", "fx", "fy", "fz"]
            };
            let vars = prop::collection::vec(
                (
                    row(n, false),
                    row(n, true),
                    prop::collection::vec(row(n, false), trials),
                ),
                names.len(),
            );
            let acts = prop::collection::vec(
                prop_oneof![Just(None), Just(Some(0.0)), (0.0f64..2.0).prop_map(Some)],
                trials,
            );
            (vars, acts, 1e-3f64..10.0).prop_map(move |(vars, acts, dur)| {
                let mut variables = BTreeMap::new();
                for (name, (mu, sigma, trial_mu)) in names.iter().zip(vars) {
                    variables.insert(
                        name.to_string(),
                        PhaseVariable {
                            mu,
                            sigma,
                            trial_mu,
                            samples: Vec::new(),
                        },
                    );
                }
                PhaseSet {
                    phase: (0..n).map(|j| j as f64 / (n - 1) as f64).collect(),
                    trials: (0..acts.len()).map(|i| format!("t{i}")).collect(),
                    segments: acts
                        .iter()
                        .map(|_| vec![Segment::linear(0.0, dur)])
                        .collect(),
                    mean_duration: dur,
                    variables,
                    trial_activation: acts,
                }
            })
        })
    }

    proptest! {
        #![proptest_config(ProptestConfig::with_cases(400))]
        #[test]
        fn random_phase_sets_never_give_nan(phase in phase_set(), option in 0usize..3) {
            let u = [UnresolvedConflict::Free, UnresolvedConflict::Position, UnresolvedConflict::Force][option];
            let s = with_unresolved(u).derive(&phase, &StiffnessParams::default()).unwrap();
            if let Some((place, _)) = floats(&s).into_iter().find(|(_, x)| x.is_nan()) {
                prop_assert!(false, "NaN at {}", place);
            }
            for (axis, d) in &s.axes {
                // margins agree with the tests, and the decision with them
                for m in d.metrics.values() {
                    prop_assert_eq!(m.holds(), m.margin > 0.0);
                }
                let h = |k: &str| d.metrics[k].holds();
                let expect = if h("f1") && h("f2") {
                    ControllerKind::ForceOffset
                } else {
                    match (h("w_pos"), h("w_force")) {
                        (true, false) => ControllerKind::Position,
                        (false, true) => ControllerKind::Force,
                        (false, false) => ControllerKind::Free,
                        (true, true) => {
                            if ["q_k", "q_b", "q_m"].iter().any(|q| h(q)) {
                                ControllerKind::Position
                            } else {
                                [ControllerKind::Free, ControllerKind::Position, ControllerKind::Force][option]
                            }
                        }
                    }
                };
                prop_assert_eq!(d.controller, expect, "{}: {}", axis, d.reason);
            }
        }
    }
}

mod offset_check;
mod sections;
mod sections_sim;
mod sensitivity;
