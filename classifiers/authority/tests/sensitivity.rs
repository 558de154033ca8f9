//! Threshold sensitivity (issue #18) on the paper's three tasks through the
//! real pipeline (`simulated` data, `manual` segmenter, `peternel2017`):
//! for every axis and threshold, re-deriving with the threshold just
//! outside each finite end of its `robust_range` changes the decision (the
//! axis' controller; for `s_th` the stiffness coupling), and just inside
//! (and at the recipe's value, and at the domain's ends) it does not.
//! "Just" is one floating-point step: the ends are exact metric values.

use std::path::PathBuf;

use taskframe_authority::Peternel2017;
use taskframe_core::params::RecipeSource;
use taskframe_core::pipeline::{analyze, Analysis};
use taskframe_core::plugin::Derivation;
use taskframe_core::strategy::{RobustRange, Strategy};
use taskframe_core::{Axis, Recipe};
use taskframe_data_simulated as _;
use taskframe_dynamics as _;
use taskframe_friction as _;
use taskframe_segmenter_manual as _;

fn recipe(task: &str, extra: &str) -> Recipe {
    let p = PathBuf::from(env!("CARGO_MANIFEST_DIR"))
        .join("../../examples")
        .join(format!("{task}.toml"));
    let text = std::fs::read_to_string(&p).unwrap_or_else(|e| panic!("{}: {e}", p.display()));
    let text = text.replace(
        "plugin = \"peternel2017\"\n",
        &format!("plugin = \"peternel2017\"\n{extra}"),
    );
    Recipe::parse(RecipeSource::new(&p, text.as_str())).unwrap_or_else(|e| panic!("{task}: {e}"))
}

/// The recipe's derivation (its parameters and dynamics models, as built
/// from the recipe) with `key = v`, run on the analysed phase set.
fn derive_with(recipe: &Recipe, a: &Analysis, key: &str, v: f64) -> Strategy {
    let built = Peternel2017::from_recipe(&recipe.derivation.params, &recipe.context)
        .unwrap_or_else(|e| panic!("{e}"));
    let mut p = built.params().clone();
    *match key {
        "f_th1" => &mut p.f_th1,
        "f_th2" => &mut p.f_th2,
        "w_th" => &mut p.w_th,
        "q_th" => &mut p.q_th,
        "s_th" => &mut p.s_th,
        _ => panic!("unknown threshold {key}"),
    } = v;
    let d = Peternel2017::new(p, built.models().to_vec())
        .unwrap_or_else(|e| panic!("{key} = {v}: {e}"));
    d.derive(&a.phase, &recipe.stiffness)
        .unwrap_or_else(|e| panic!("{key} = {v}: {e}"))
}

/// The decision a threshold's range is about, as a word.
fn decision(s: &Strategy, axis: Axis, key: &str) -> String {
    if key == "s_th" {
        match s.stiffness.variable.filter(|_| s.stiffness.coupled) {
            Some(a) => format!("coupled to {}", a.force()),
            None => "not coupled".into(),
        }
    } else {
        s.axes[&axis].controller.as_str().to_string()
    }
}

fn up(x: f64) -> f64 {
    f64::from_bits(x.to_bits() + 1)
}

fn down(x: f64) -> f64 {
    f64::from_bits(x.to_bits() - 1)
}

/// Checks every range of every axis; returns how many finite flips were
/// re-derived.
fn check(task: &str, extra: &str) -> usize {
    let recipe = recipe(task, extra);
    let a = analyze(&recipe).unwrap_or_else(|e| panic!("{task}: {e}"));
    let mut flips = 0;
    for (axis, d) in &a.strategy.axes {
        assert_eq!(
            d.robust_range.len(),
            5,
            "{task} {axis}: {:?}",
            d.robust_range
        );
        for (key, r) in &d.robust_range {
            let here = decision(&a.strategy, *axis, key);
            let at = |v: f64| decision(&derive_with(&recipe, &a, key, v), *axis, key);
            let ctx = format!("{task} [{extra}] axis {axis}, {key} {r:?}");
            let RobustRange { value, lo, hi, .. } = *r;
            assert!(lo <= value && value <= hi, "{ctx}");
            assert!(r.lo_closed || value > lo, "{ctx}");
            assert!(r.hi_closed || value < hi, "{ctx}");
            assert_eq!(at(value), here, "{ctx}: at the recipe's value");
            // The lower end.
            let inside = if r.lo_closed { lo } else { up(lo) };
            assert_eq!(at(inside), here, "{ctx}: just inside lo");
            match &r.below {
                Some(b) => {
                    let outside = if r.lo_closed { down(lo) } else { lo };
                    let got = at(outside);
                    assert_ne!(got, here, "{ctx}: just outside lo = {outside}");
                    assert_eq!(&got, b, "{ctx}: below lo");
                    flips += 1;
                }
                None => {
                    let domain = if key == "s_th" { 1.0 } else { 0.0 };
                    assert_eq!(lo, domain, "{ctx}: lo is the domain's end");
                }
            }
            // The upper end.
            match &r.above {
                Some(b) => {
                    assert!(hi.is_finite(), "{ctx}");
                    let (inside, outside) = if r.hi_closed {
                        (hi, up(hi))
                    } else {
                        (down(hi), hi)
                    };
                    assert_eq!(at(inside), here, "{ctx}: just inside hi");
                    let got = at(outside);
                    assert_ne!(got, here, "{ctx}: just outside hi = {outside}");
                    assert_eq!(&got, b, "{ctx}: above hi");
                    flips += 1;
                }
                None => {
                    assert!(hi.is_infinite(), "{ctx}");
                    assert_eq!(at(1e6), here, "{ctx}: unbounded above");
                }
            }
        }
    }
    flips
}

#[test]
fn wiping_ranges_are_exact() {
    let n = check("wiping", "");
    // x, y: w_th and q_th each; z: f_th1, f_th2; s_th on every axis.
    assert_eq!(n, 2 + 2 + 2 + 3, "flips re-derived");
}

#[test]
fn sawing_ranges_are_exact() {
    assert!(check("sawing", "") >= 9);
}

#[test]
fn drilling_ranges_are_exact() {
    assert!(check("drilling", "") >= 8);
}

#[test]
fn offset_check_unresolved_and_floor_ranges_are_exact() {
    // The options that change the decision's rules: the offset check with
    // the friction models (offset fits compared with q_th), an unresolved
    // conflict given position control, an absolute floor of condition 1.
    let friction = "offset_check = \"dynamics\"\ndynamics = [\"mass-spring-damper\", \"coulomb-friction\", \"viscous-friction\"]\n";
    for task in ["wiping", "sawing", "drilling"] {
        assert!(check(task, friction) > 0);
        assert!(check(task, "unresolved_conflict = \"position\"\nf_min = 17.0\n") > 0);
    }
}

mod random {
    //! The same check on random phase sets and random thresholds, with the
    //! three `unresolved_conflict` rules and `f_min`.
    use std::collections::BTreeMap;

    use proptest::prelude::{prop, prop_assert, prop_assert_eq, prop_assert_ne, proptest};
    use proptest::strategy::Strategy as Gen;
    use taskframe_authority::{Peternel2017, UnresolvedConflict};
    use taskframe_core::params::PluginParams;
    use taskframe_core::phase::PhaseVariable;
    use taskframe_core::plugin::{Derivation, StiffnessParams};
    use taskframe_core::{PhaseSet, Segment};

    use super::{decision, down, up};

    fn phase_set() -> impl Gen<Value = PhaseSet> {
        (3usize..10).prop_flat_map(|n| {
            let row = move |lo: f64, hi: f64| prop::collection::vec(lo..hi, n);
            // Forces around an offset of 0, -2 or -8 N, so that every
            // condition decides some axes.
            let var = move |force: bool| {
                let s = if force { 5.0 } else { 0.2 };
                let offsets = if force {
                    vec![0.0, -2.0, -8.0]
                } else {
                    vec![0.0]
                };
                (
                    (row(-s, s), prop::sample::select(offsets))
                        .prop_map(|(v, o)| v.into_iter().map(|x| x + o).collect::<Vec<_>>()),
                    row(0.0, s / 3.0),
                    prop::collection::vec(row(-3.0 * s, 3.0 * s), 2),
                )
            };
            (
                prop::collection::vec((var(false), var(true)), 3),
                (0.05f64..1.0, 0.05f64..1.0),
            )
                .prop_map(move |(vars, (a0, a1))| {
                    let mut variables = BTreeMap::new();
                    for (i, ((xm, xs, xt), (fm, fs, ft))) in vars.into_iter().enumerate() {
                        let [m, f] = [["x", "fx"], ["y", "fy"], ["z", "fz"]][i];
                        for (name, mu, sigma, trial_mu) in [(m, xm, xs, xt), (f, fm, fs, ft)] {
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
                    }
                    PhaseSet {
                        phase: (0..n).map(|j| j as f64 / (n - 1) as f64).collect(),
                        trials: vec!["a".into(), "b".into()],
                        segments: vec![vec![Segment::linear(0.0, 1.0)]; 2],
                        mean_duration: 1.0,
                        variables,
                        trial_activation: vec![Some(a0), Some(a1)],
                    }
                })
        })
    }

    proptest! {
        #![proptest_config(proptest::prelude::ProptestConfig::with_cases(80))]
        #[test]
        fn ranges_end_where_the_real_derivation_flips(
            phase in phase_set(),
            th in (0.0f64..6.0, 0.0f64..0.5, 0.0f64..12.0, 0.0f64..1.0, 1.0f64..3.0),
            option in 0usize..3,
            f_min in prop::sample::select(vec![0.0, 6.0]),
        ) {
            let base = Peternel2017::from_recipe(&PluginParams::empty(&["derivation"]), &Default::default()).unwrap();
            let mut p = base.params().clone();
            (p.f_th1, p.f_th2, p.w_th, p.q_th, p.s_th) = th;
            p.f_min = f_min;
            p.unresolved_conflict = [UnresolvedConflict::Free, UnresolvedConflict::Position, UnresolvedConflict::Force][option];
            let k = StiffnessParams::default();
            let derive = |key: &str, v: f64| {
                let mut q = p.clone();
                *match key {
                    "f_th1" => &mut q.f_th1,
                    "f_th2" => &mut q.f_th2,
                    "w_th" => &mut q.w_th,
                    "q_th" => &mut q.q_th,
                    _ => &mut q.s_th,
                } = v;
                Peternel2017::new(q, base.models().to_vec()).unwrap().derive(&phase, &k).unwrap()
            };
            let s = Peternel2017::new(p.clone(), base.models().to_vec()).unwrap().derive(&phase, &k).unwrap();
            for (axis, d) in &s.axes {
                for (key, r) in &d.robust_range {
                    let here = decision(&s, *axis, key);
                    let at = |v: f64| decision(&derive(key, v), *axis, key);
                    prop_assert!(r.lo <= r.value && r.value <= r.hi);
                    prop_assert_eq!(&at(if r.lo_closed { r.lo } else { up(r.lo) }), &here, "{} {} {:?}", axis, key, r);
                    if let Some(b) = &r.below {
                        let got = at(if r.lo_closed { down(r.lo) } else { r.lo });
                        prop_assert_ne!(&got, &here, "{} {} {:?}", axis, key, r);
                        prop_assert_eq!(&got, b);
                    }
                    if let Some(b) = &r.above {
                        prop_assert_eq!(&at(if r.hi_closed { r.hi } else { down(r.hi) }), &here, "{} {} {:?}", axis, key, r);
                        let got = at(if r.hi_closed { up(r.hi) } else { r.hi });
                        prop_assert_ne!(&got, &here, "{} {} {:?}", axis, key, r);
                        prop_assert_eq!(&got, b);
                    } else {
                        prop_assert!(r.hi.is_infinite());
                        prop_assert_eq!(&at(1e9), &here, "{} {} {:?}", axis, key, r);
                    }
                }
            }
        }
    }
}
