//! `[derivation] offset_check`, `f_min` and the consistent-motion warning
//! on the simulated one-way strokes (contour following, scraping) and the
//! paper's tasks, end to end through the real pipeline (`simulated` data,
//! `manual` segmenter on the ground-truth bounds, `peternel2017` with the
//! friction models).

use std::path::PathBuf;

use taskframe_authority as _;
use taskframe_core::params::RecipeSource;
use taskframe_core::pipeline::analyze;
use taskframe_core::strategy::{Condition, ControllerKind, Strategy};
use taskframe_core::{Axis, Recipe};
use taskframe_data_simulated as _;
use taskframe_dynamics as _;
use taskframe_friction as _;
use taskframe_segmenter_manual as _;

fn example(task: &str) -> (PathBuf, String) {
    let p = PathBuf::from(env!("CARGO_MANIFEST_DIR"))
        .join("../../examples")
        .join(format!("{task}.toml"));
    let text = std::fs::read_to_string(&p).unwrap_or_else(|e| panic!("{}: {e}", p.display()));
    (p, text)
}

/// The example `task` with its `offset_check` line replaced by `check`
/// (`None`: the line removed, the default) and `extra` lines added to
/// `[derivation]`.
fn run(task: &str, check: Option<&str>, extra: &str) -> Strategy {
    run_seed(task, check, extra, 7)
}

/// [`run`] with another seed of the simulated demonstrator.
fn run_seed(task: &str, check: Option<&str>, extra: &str, seed: u64) -> Strategy {
    let (p, text) = example(task);
    let text = text.replace("seed = 7", &format!("seed = {seed}"));
    let mut out = String::new();
    for line in text.lines() {
        if line.starts_with("offset_check") {
            continue;
        }
        out.push_str(line);
        out.push('\n');
        if line == "plugin = \"peternel2017\"" {
            if let Some(c) = check {
                out.push_str(&format!("offset_check = \"{c}\"\n"));
                if !text.contains("coulomb-friction") {
                    out.push_str(
                        "dynamics = [\"mass-spring-damper\", \"coulomb-friction\", \"viscous-friction\"]\n",
                    );
                }
            }
            out.push_str(extra);
        }
    }
    let recipe = Recipe::parse(RecipeSource::new(&p, out.as_str()))
        .unwrap_or_else(|e| panic!("{task}: {e}\n{out}"));
    analyze(&recipe)
        .unwrap_or_else(|e| panic!("{task}: {e}"))
        .strategy
}

fn ax(s: &Strategy, a: Axis) -> &taskframe_core::strategy::AxisDecision {
    &s.axes[&a]
}

fn decisions(s: &Strategy) -> Vec<(Axis, ControllerKind, Condition, Option<String>)> {
    s.axes
        .iter()
        .map(|(a, d)| (*a, d.controller, d.decided_by, d.explained_by.clone()))
        .collect()
}

fn error_of(task: &str, extra: &str) -> String {
    let (p, text) = example(task);
    let text = text.replace(
        "plugin = \"peternel2017\"\n",
        &format!("plugin = \"peternel2017\"\n{extra}"),
    );
    match Recipe::parse(RecipeSource::new(&p, text.as_str())) {
        Err(e) => e.to_string(),
        Ok(r) => taskframe_core::pipeline::AnalysisStages::build(&r)
            .err()
            .unwrap_or_else(|| panic!("{extra}: accepted"))
            .to_string(),
    }
}

/// The case on the simulated edge: friction along a one-way stroke
/// passes condition 1 on x. With `offset_check = "dynamics"` Coulomb
/// friction from the pressing forces explains it (μ fitted near the
/// simulator's 0.1 × (N_wall + N_surface)/|N| ≈ 0.14), so x is position;
/// the pressing axes y and z stay force offsets although their motion is
/// consistent too (the edge bends and descends) and the check runs there.
/// `"none"` (and no key at all) gives the paper's result: x force_offset,
/// with the warning naming offset_check.
#[test]
fn contour_friction_is_a_side_effect_with_offset_check() {
    for seed in [7, 1, 2] {
        let extra = "";
        let s = run_seed("contour", Some("dynamics"), extra, seed);
        let x = ax(&s, Axis::X);
        assert_eq!(
            x.controller,
            ControllerKind::Position,
            "seed {seed}: {}",
            x.reason
        );
        assert_eq!(x.decided_by, Condition::Condition3);
        assert_eq!(x.explained_by.as_deref(), Some("q_coulomb"), "{}", x.reason);
        assert!(
            x.metrics["f1"].holds() && x.metrics["f2"].holds(),
            "condition 1 holds"
        );
        let mu = x.metrics["mu_coulomb"].value;
        assert!((0.1..0.2).contains(&mu), "seed {seed}: mu = {mu}");
        assert!(x.reason.contains("coulomb-friction"), "{}", x.reason);
        for a in [Axis::Y, Axis::Z] {
            let d = ax(&s, a);
            assert_eq!(
                d.controller,
                ControllerKind::ForceOffset,
                "seed {seed} {a}: {}",
                d.reason
            );
            assert_eq!(d.decided_by, Condition::Condition1);
            assert!(d.metrics["w_pos"].holds(), "seed {seed} {a}: the check ran");
            assert!(
                d.reason.contains("no dynamics model explains"),
                "{}",
                d.reason
            );
        }
        assert!(s.warnings.iter().all(|w| w.axis.as_deref() != Some("x")));

        let none = run_seed("contour", Some("none"), extra, seed);
        let default = run_seed("contour", None, extra, seed);
        assert_eq!(none, default, "\"none\" is the default");
        for a in [Axis::X, Axis::Y, Axis::Z] {
            let d = ax(&none, a);
            assert_eq!(
                d.controller,
                ControllerKind::ForceOffset,
                "seed {seed} {a}: {}",
                d.reason
            );
            assert_eq!(d.decided_by, Condition::Condition1);
            assert!(
                !d.metrics.contains_key("q_coulomb"),
                "no offset fits without the check"
            );
        }
        let w = none
            .warnings
            .iter()
            .find(|w| w.axis.as_deref() == Some("x"))
            .unwrap_or_else(|| panic!("seed {seed}: no warning on x: {:?}", none.warnings));
        assert_eq!(w.kind, taskframe_authority::CONSISTENT_MOTION_OFFSET);
        assert_eq!(w.kind, "consistent_motion_offset");
        assert!(
            w.message.contains("offset_check = \"dynamics\""),
            "{}",
            w.message
        );
    }
}

/// Single scraping strokes: the blade's friction (μ = 0.35 in the
/// simulator, one contact, so μ is recovered) is explained; z stays the
/// pressing force offset (its motion is not consistent: no check), y is
/// free.
#[test]
fn scrape_friction_is_a_side_effect_with_offset_check() {
    let s = run("scrape", Some("dynamics"), "");
    let x = ax(&s, Axis::X);
    assert_eq!(x.controller, ControllerKind::Position, "{}", x.reason);
    assert_eq!(x.explained_by.as_deref(), Some("q_coulomb"));
    let mu = x.metrics["mu_coulomb"].value;
    assert!((mu - 0.35).abs() < 0.03, "mu = {mu}");
    let z = ax(&s, Axis::Z);
    assert_eq!(z.controller, ControllerKind::ForceOffset, "{}", z.reason);
    assert!(!z.metrics["w_pos"].holds() && !z.reason.contains("offset_check"));
    assert_eq!(ax(&s, Axis::Y).controller, ControllerKind::Free);
    let none = run("scrape", None, "");
    assert_eq!(ax(&none, Axis::X).controller, ControllerKind::ForceOffset);
    assert_eq!(ax(&none, Axis::Z).controller, ControllerKind::ForceOffset);
}

/// The paper's tasks decide exactly as without the check, over three
/// seeds: wiping (x, y position by q_m; z offset), sawing (x position by
/// q_k, y force, z offset — its z motion follows the kerf's arc, so the
/// check runs there and keeps the cutting force), drilling (x force).
#[test]
fn paper_tasks_do_not_change_with_offset_check() {
    for task in ["wiping", "sawing", "drilling"] {
        for seed in [7, 3, 11] {
            let with = run_seed(task, Some("dynamics"), "", seed);
            let without = run_seed(task, None, "", seed);
            assert_eq!(decisions(&with), decisions(&without), "{task} seed {seed}");
            assert_eq!(with.stiffness.variable, without.stiffness.variable);
        }
    }
}

/// A real constant push with no motion (the paper's wiping z) stays a force
/// offset with the check on (w_pos < w_th: the check does not run); a real
/// push along a consistent motion that no model explains (sawing z) stays
/// one too, and its warning says the check found nothing.
#[test]
fn a_real_constant_push_stays_a_force_offset() {
    let s = run("wiping", Some("dynamics"), "");
    let z = ax(&s, Axis::Z);
    assert_eq!(z.controller, ControllerKind::ForceOffset, "{}", z.reason);
    assert_eq!(z.decided_by, Condition::Condition1);
    assert!(!z.metrics["w_pos"].holds(), "no motion on wiping z");
    assert!(
        z.metrics["q_coulomb"].value > 0.9,
        "{:?}",
        z.metrics["q_coulomb"]
    );
    let s = run("sawing", Some("dynamics"), "");
    let z = ax(&s, Axis::Z);
    assert_eq!(z.controller, ControllerKind::ForceOffset, "{}", z.reason);
    assert!(z.metrics["w_pos"].holds() && z.reason.contains("no dynamics model explains"));
    let w = s
        .warnings
        .iter()
        .find(|w| w.axis.as_deref() == Some("z"))
        .unwrap();
    assert!(
        w.message.contains("found no dynamics model"),
        "{}",
        w.message
    );
}

/// `f_min`: the contour's 3 N friction offset is below a 5 N floor, so
/// condition 1 fails on x (metric `f_offset`, reason naming f_min) while
/// the 13 N and 22 N pressing forces pass; the default 0 adds no metric.
#[test]
fn f_min_is_an_absolute_floor_of_condition_1() {
    let s = run("contour", None, "f_min = 5.0\n");
    let x = ax(&s, Axis::X);
    assert_ne!(x.controller, ControllerKind::ForceOffset, "{}", x.reason);
    let fo = x.metrics["f_offset"];
    assert!(
        !fo.holds() && fo.value > 1.0 && fo.threshold == 5.0,
        "{fo:?}"
    );
    assert!(x.reason.contains("f_min"), "{}", x.reason);
    for a in [Axis::Y, Axis::Z] {
        assert_eq!(ax(&s, a).controller, ControllerKind::ForceOffset);
        assert!(ax(&s, a).metrics["f_offset"].holds());
    }
    let s = run("contour", None, "");
    assert!(s.axes.values().all(|d| !d.metrics.contains_key("f_offset")));
}

/// The warning threshold: `offset_warning_ratio = inf` never warns; a
/// ratio above the contour's w_pos / w_th neither.
#[test]
fn offset_warning_ratio_sets_the_warning() {
    assert!(run("contour", None, "offset_warning_ratio = inf\n")
        .warnings
        .is_empty());
    let s = run("contour", None, "offset_warning_ratio = 20.0\n");
    assert!(s.warnings.is_empty(), "{:?}", s.warnings);
    let s = run("contour", None, "offset_warning_ratio = 1.0\n");
    let axes: Vec<_> = s.warnings.iter().filter_map(|w| w.axis.clone()).collect();
    assert_eq!(axes, ["x", "y", "z"]);
}

/// Bad values are recipe errors naming the key and its line.
#[test]
fn bad_offset_check_parameters_are_errors() {
    for (extra, key) in [
        (
            "offset_check = \"maybe\"\n",
            "expected `none` or `dynamics`",
        ),
        ("f_min = -1.0\n", "f_min"),
        ("f_min = nan\n", "f_min"),
        ("offset_warning_ratio = 0.5\n", "offset_warning_ratio"),
    ] {
        let e = error_of("wiping", extra);
        assert!(
            e.contains(key) && e.contains("wiping.toml:24"),
            "{extra}: {e}"
        );
    }
    // The check needs a model that fits offsets.
    let e = error_of("wiping", "offset_check = \"dynamics\"\n");
    assert!(
        e.contains("offset_check")
            && e.contains("coulomb-friction")
            && e.contains("viscous-friction"),
        "{e}"
    );
}

/// The figures of docs/derivation.md, "Offset check" (run with
/// `cargo test -p taskframe-authority --test tests offset_check:: -- --ignored
/// --nocapture`): per task over seeds 1–20, the decisions with and without
/// the check, the offset residuals and the warnings; and the contour's x
/// residual against the edge's geometry.
#[test]
#[ignore = "measurement for the docs (about 30 s)"]
fn measure_offset_check() {
    let range = |v: &[f64]| {
        let lo = v.iter().cloned().fold(f64::INFINITY, f64::min);
        let hi = v.iter().cloned().fold(f64::NEG_INFINITY, f64::max);
        format!("{lo:.3}–{hi:.3}")
    };
    println!("| task | axis | `none`: decisions | `dynamics`: decisions | q_coulomb | mu_coulomb | q_viscous | w_pos | warned (`none`) |");
    println!("|---|---|---|---|---|---|---|---|---|");
    for task in ["contour", "scrape", "wiping", "sawing", "drilling"] {
        let mut rows: std::collections::BTreeMap<Axis, [Vec<String>; 2]> = Default::default();
        let mut q: std::collections::BTreeMap<Axis, [Vec<f64>; 4]> = Default::default();
        let mut warned: std::collections::BTreeMap<Axis, usize> = Default::default();
        for seed in 1..=20 {
            let none = run_seed(task, None, "", seed);
            let dynm = run_seed(task, Some("dynamics"), "", seed);
            for (a, d) in &none.axes {
                let e = dynm.axes[a].clone();
                let r = rows.entry(*a).or_default();
                r[0].push(format!("{} ({})", d.controller, d.decided_by.as_str()));
                r[1].push(format!(
                    "{} ({}{})",
                    e.controller,
                    e.decided_by.as_str(),
                    e.explained_by.map(|x| format!(", {x}")).unwrap_or_default()
                ));
                let m = q.entry(*a).or_default();
                m[0].push(dynm.axes[a].metrics["q_coulomb"].value);
                m[1].push(dynm.axes[a].metrics["mu_coulomb"].value);
                m[2].push(dynm.axes[a].metrics["q_viscous"].value);
                m[3].push(d.metrics["w_pos"].value);
            }
            for w in &none.warnings {
                let a = w.axis.as_deref().and_then(Axis::from_name).unwrap();
                *warned.entry(a).or_default() += 1;
            }
        }
        let count = |v: &[String]| {
            let mut c: std::collections::BTreeMap<&str, usize> = Default::default();
            for s in v {
                *c.entry(s.as_str()).or_default() += 1;
            }
            c.iter()
                .map(|(k, n)| format!("{k} {n}/20"))
                .collect::<Vec<_>>()
                .join(", ")
        };
        for (a, r) in &rows {
            let m = &q[a];
            println!(
                "| {task} | {a} | {} | {} | {} | {} | {} | {} | {}/20 |",
                count(&r[0]),
                count(&r[1]),
                range(&m[0]),
                range(&m[1]),
                range(&m[2]),
                range(&m[3]),
                warned.get(a).copied().unwrap_or(0)
            );
        }
    }
    println!();
    println!("| edge_bend_m | edge_rise_m | x position (of 10) | q_coulomb on x |");
    println!("|---|---|---|---|");
    for (bend, rise) in [
        (-0.02, -0.01),
        (0.0, 0.0),
        (0.01, 0.005),
        (0.02, 0.0),
        (0.02, 0.01),
        (0.04, 0.02),
    ] {
        let mut qs = Vec::new();
        let mut pos = 0;
        for seed in 1..=10 {
            let extra_table =
                format!("[data.contour]\nedge_bend_m = {bend}\nedge_rise_m = {rise}\n");
            let (p, text) = example("contour");
            let text = text
                .replace("[data.contour]\n", &extra_table)
                .replace("seed = 7", &format!("seed = {seed}"));
            let recipe = Recipe::parse(RecipeSource::new(&p, text.as_str())).unwrap();
            let s = analyze(&recipe).unwrap().strategy;
            let x = &s.axes[&Axis::X];
            qs.push(x.metrics["q_coulomb"].value);
            pos += usize::from(x.controller == ControllerKind::Position);
        }
        println!("| {bend} | {rise} | {pos} | {} |", range(&qs));
    }
}

/// `Peternel2017::new` with explicit models applies the same rule: the
/// check needs a model that fits offsets.
#[test]
fn explicit_models_without_offset_fits_are_refused() {
    use taskframe_authority::{NamedModel, OffsetCheck, Peternel2017, Peternel2017Params};
    use taskframe_core::plugin::DynamicsModel;
    use taskframe_core::registry::Registry;
    let build = |name: &str| NamedModel {
        name: name.into(),
        model: Registry::<dyn DynamicsModel>::get()
            .build(
                name,
                &taskframe_core::params::PluginParams::empty(&["derivation", "model", name]),
                &Default::default(),
            )
            .unwrap(),
    };
    let params = Peternel2017Params {
        offset_check: OffsetCheck::Dynamics,
        ..Peternel2017Params::default()
    };
    let e = Peternel2017::new(params.clone(), vec![build("mass-spring-damper")]).unwrap_err();
    assert!(e.to_string().contains("derivation.offset_check"), "{e}");
    Peternel2017::new(
        params,
        vec![build("mass-spring-damper"), build("coulomb-friction")],
    )
    .unwrap();
}

/// A model whose offset fit is NaN makes the derivation fail naming the
/// model (never a NaN in the strategy); a coefficient name that clashes
/// with another model's residual is refused when the derivation is built.
#[test]
fn bad_offset_fits_are_errors() {
    use taskframe_authority::{NamedModel, OffsetCheck, Peternel2017, Peternel2017Params};
    use taskframe_core::plugin::{
        Derivation, DynamicsModel, DynamicsSignals, OffsetFit, StiffnessParams,
    };
    #[derive(Clone)]
    struct Bad(&'static str, f64);
    impl DynamicsModel for Bad {
        fn residuals(&self, _: &DynamicsSignals<'_>) -> Vec<(String, f64)> {
            Vec::new()
        }
        fn offset_fits(&self, _: &DynamicsSignals<'_>) -> Vec<OffsetFit> {
            vec![OffsetFit {
                residual: "q_bad".into(),
                q: self.1,
                coefficient: self.0.into(),
                value: 1.0,
                bound: 2.0,
            }]
        }
    }
    let params = Peternel2017Params {
        offset_check: OffsetCheck::Dynamics,
        ..Peternel2017Params::default()
    };
    let msd = || NamedModel {
        name: "mass-spring-damper".into(),
        model: Box::new(taskframe_dynamics::MassSpringDamper),
    };
    let bad = |c: &'static str, q: f64| NamedModel {
        name: "bad".into(),
        model: Box::new(Bad(c, q)),
    };
    let e = Peternel2017::new(params.clone(), vec![msd(), bad("q_k", 0.1)]).unwrap_err();
    assert!(e.to_string().contains("`q_k`"), "{e}");
    let d = Peternel2017::new(params, vec![msd(), bad("c_bad", f64::NAN)]).unwrap();
    let (p, text) = example("contour");
    let recipe = Recipe::parse(RecipeSource::new(&p, text.as_str())).unwrap();
    let phase = analyze(&recipe).unwrap().phase;
    let e = d.derive(&phase, &StiffnessParams::default()).unwrap_err();
    assert!(
        e.to_string().contains("`bad`") && e.to_string().contains("q_bad"),
        "{e}"
    );
}
