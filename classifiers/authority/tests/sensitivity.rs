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
