//! Execution of sections within the period (issue #18, docs/execution.md
//! "Sections"): the run of `examples/lift-wiping.toml` presses while its
//! force section runs and is lifted while its position section runs, with
//! the force and position errors of each kind of section, no force spike at
//! a switch, an event per switch; a force section without contact searches
//! along the axis and then holds; and the sectioned loop allocates nothing.

use crate::common;

use common::example;
use taskframe_core::params::RecipeSource;
use taskframe_core::pipeline;
use taskframe_core::strategy::{Condition, ControllerKind, Reference, Section, Strategy};
use taskframe_core::{Axis, Recipe};
use taskframe_exec::sections::SectionState;
use taskframe_exec::{execute, execution_json, Execution, ExecutionStages};
use taskframe_plugins as _;

fn analyze_and_run(path: &str, text: String) -> (pipeline::Analysis, Execution) {
    let recipe = Recipe::parse(RecipeSource::new(path, text)).unwrap();
    let analysis = pipeline::analyze(&recipe).unwrap();
    let mut stages = ExecutionStages::build(&recipe).unwrap();
    let e = execute(&analysis, &mut stages, &mut |_| {}).unwrap();
    (analysis, e)
}

/// The `[t0, t1)` spans in which axis `i` was in `state`, from the records.
fn spans(e: &Execution, i: usize, state: SectionState) -> Vec<(f64, f64)> {
    let mut out = Vec::new();
    let mut start = None;
    for s in &e.samples {
        match (start, s.section[i] == state) {
            (None, true) => start = Some(s.t),
            (Some(t0), false) => {
                out.push((t0, s.t));
                start = None;
            }
            _ => {}
        }
    }
    out
}

#[test]
fn lift_wiping_presses_while_pressing_and_is_lifted_while_returning() {
    let (path, text) = example("lift-wiping");
    let (analysis, e) = analyze_and_run(&path, text);
    let z = &analysis.strategy.axes[&Axis::Z];
    // The derivation's sections (docs/derivation.md): z force offset over
    // about the first half, position over the second.
    assert!(z.sections.len() >= 2, "{:?}", z.sections);
    let force = z
        .sections
        .iter()
        .find(|s| s.controller == ControllerKind::ForceOffset)
        .expect("a force-offset section of z");
    assert!(
        force.phase[0] < 0.05 && (force.phase[1] - 0.5).abs() < 0.05,
        "{:?}",
        force.phase
    );
    assert!(e.stable && !e.safe_stop, "{:?}", e.events);
    let i = Axis::Z.index();
    let settled_from = e.execute_from_s + e.params.settling_s;
    // In contact while pressing: over the middle 80 % of every force span
    // the tool presses (measured force beyond the contact force).
    let pressing = spans(&e, i, SectionState::Force);
    assert!(pressing.len() >= 5, "{pressing:?}");
    for (t0, t1) in pressing.iter().filter(|(t0, _)| *t0 >= settled_from) {
        let (a, b) = (t0 + 0.1 * (t1 - t0), t1 - 0.1 * (t1 - t0));
        for s in e.samples.iter().filter(|s| s.t >= a && s.t <= b) {
            assert!(
                s.f[i] < -e.params.contact_force,
                "not pressing at t = {}: fz = {}",
                s.t,
                s.f[i]
            );
        }
    }
    // Lifted while returning: over the middle half of every position span
    // no contact force and the tool above the surface (the plane at z = 0).
    let lifted = spans(&e, i, SectionState::Position);
    assert!(lifted.len() >= 5, "{lifted:?}");
    let mut top = 0.0f64;
    for (t0, t1) in &lifted {
        let (a, b) = (t0 + 0.25 * (t1 - t0), t1 - 0.25 * (t1 - t0));
        for s in e.samples.iter().filter(|s| s.t >= a && s.t <= b) {
            assert!(
                s.f[i].abs() < 0.5,
                "touching at t = {}: fz = {}",
                s.t,
                s.f[i]
            );
            assert!(s.x[i] > 0.004, "not lifted at t = {}: z = {}", s.t, s.x[i]);
            top = top.max(s.x[i]);
        }
    }
    assert!(top > 0.02, "lifted at most {top} m");
    // The errors per kind of section, and no force spike at a switch.
    let ze = &e.axes[&Axis::Z];
    let f_rmse = ze.force_rmse.unwrap();
    let p_rmse = ze.position_rmse.unwrap();
    assert!(f_rmse < 1.5, "force RMSE {f_rmse} N in the force sections");
    assert!(
        p_rmse < 0.005,
        "position RMSE {p_rmse} m in the position sections"
    );
    let ratio = ze.max_switch_force_ratio.unwrap();
    assert!(
        ratio < 2.0,
        "force spike {ratio} × the reference at a switch"
    );
    // Every switch is an event with its details in the report.
    let switches: Vec<_> = e
        .section_switches
        .iter()
        .filter(|s| s.axis == Axis::Z)
        .collect();
    assert!(switches.len() >= 2 * lifted.len() - 1, "{}", switches.len());
    let j = execution_json(&e);
    let events = j["events"].as_array().unwrap();
    let n = events
        .iter()
        .filter(|v| {
            v["what"].as_str().unwrap().starts_with("section")
                && v["detail"]
                    .as_str()
                    .is_some_and(|d| d.starts_with("axis z"))
        })
        .count();
    assert_eq!(n, switches.len());
    assert_eq!(
        j["section_switches"].as_array().unwrap().len(),
        e.section_switches.len()
    );
    assert!(j["axes"]["z"]["sections"].as_array().unwrap().len() >= 2);
}

/// The wiping example's strategy with z given two sections by hand: a force
/// offset over [0, ½] and, over [½, 1], either a position pattern (a lift
/// of `lift` m above the start height) or a second force section.
fn wiping_with_sections(second: Section, run: &str) -> (pipeline::Analysis, Recipe) {
    let (path, text) = example("wiping");
    let text = text.replace("duration_s = 12.0", &format!("duration_s = 6.0\n{run}"));
    let recipe = Recipe::parse(RecipeSource::new(path, text)).unwrap();
    let mut analysis = pipeline::analyze(&recipe).unwrap();
    let d = analysis.strategy.axes.get_mut(&Axis::Z).unwrap();
    let (offset, per_trial) = match &d.reference {
        Reference::Offset { offset, per_trial } => (*offset, per_trial.clone()),
        r => panic!("{r:?}"),
    };
    d.sections = vec![
        Section {
            phase: [0.0, 0.5],
            index: [0, 49],
            controller: ControllerKind::ForceOffset,
            decided_by: Condition::Condition1,
            metrics: Default::default(),
            explained_by: None,
            reference: Reference::Offset { offset, per_trial },
            reason: String::new(),
        },
        second,
    ];
    (analysis, recipe)
}

fn lift_section(lift: f64) -> Section {
    // Up and down again, as sin²: 0 at both ends.
    let values: Vec<f64> = (0..51)
        .map(|k| lift * (std::f64::consts::PI * k as f64 / 50.0).sin().powi(2))
        .collect();
    Section {
        phase: [0.5, 1.0],
        index: [49, 99],
        controller: ControllerKind::Position,
        decided_by: Condition::Condition2,
        metrics: Default::default(),
        explained_by: None,
        reference: Reference::Pattern {
            variable: "z".into(),
            values,
            duration_s: 0.4,
        },
        reason: String::new(),
    }
}

#[test]
fn hand_made_sections_switch_the_controller_every_period() {
    let (analysis, recipe) = wiping_with_sections(lift_section(0.02), "");
    let mut stages = ExecutionStages::build(&recipe).unwrap();
    let e = execute(&analysis, &mut stages, &mut |_| {}).unwrap();
    assert!(e.stable, "{:?}", e.events);
    let i = Axis::Z.index();
    let pressing = spans(&e, i, SectionState::Force);
    let lifted = spans(&e, i, SectionState::Position);
    // 6 s at 1.5 × 0.8 s: five periods.
    assert!(
        pressing.len() >= 4 && lifted.len() >= 4,
        "{pressing:?} {lifted:?}"
    );
    // Position reference starts at the pose: no step of the reference at
    // the switch into position control.
    for sw in e
        .section_switches
        .iter()
        .filter(|s| s.to == SectionState::Position)
    {
        let k = e.samples.iter().position(|s| s.t >= sw.t).unwrap();
        let s = &e.samples[k];
        assert!(
            (s.x_ref[i] - s.x[i]).abs() < 1e-9,
            "{} {}",
            s.x_ref[i],
            s.x[i]
        );
    }
    // Force reference starts at the measured force.
    for sw in e
        .section_switches
        .iter()
        .filter(|s| s.to == SectionState::Force)
    {
        let s = e.samples.iter().find(|s| s.t >= sw.t).unwrap();
        assert!(
            (s.f_ref[i] - sw.force).abs() < 1e-9,
            "{} {}",
            s.f_ref[i],
            sw.force
        );
    }
    let ze = &e.axes[&Axis::Z];
    assert!(ze.force_rmse.unwrap() < 2.0, "{:?}", ze.force_rmse);
    assert!(ze.position_rmse.unwrap() < 0.005, "{:?}", ze.position_rmse);
    assert!(ze.max_switch_force_ratio.unwrap() < 2.0);
}

#[test]
fn a_force_section_without_contact_searches_then_holds() {
    // The second section pushes upward (+z), away from the plane: there
    // is nothing to touch.
    let up = Section {
        phase: [0.5, 1.0],
        index: [49, 99],
        controller: ControllerKind::ForceOffset,
        decided_by: Condition::Condition1,
        metrics: Default::default(),
        explained_by: None,
        reference: Reference::Offset {
            offset: 10.0,
            per_trial: vec![10.0, 10.0],
        },
        reason: String::new(),
    };
    let (analysis, recipe) = wiping_with_sections(up, "section_seek_m = 0.005");
    let mut stages = ExecutionStages::build(&recipe).unwrap();
    let e = execute(&analysis, &mut stages, &mut |_| {}).unwrap();
    assert!(e.stable && !e.safe_stop, "{:?}", e.events);
    let i = Axis::Z.index();
    let held = spans(&e, i, SectionState::Held);
    assert!(held.len() >= 3, "{held:?} {:?}", e.section_switches);
    assert!(e
        .events
        .iter()
        .any(|v| v.what.contains("no contact within section_seek_m")));
    // Never force-controlled in free space, and each search went at most
    // section_seek_m (5 mm) from where it began, just above the surface.
    let seek = e.params.section_seek_m;
    for s in &e.samples {
        if s.section[i] == SectionState::Seeking || s.section[i] == SectionState::Held {
            assert_eq!(s.f_ref[i], 0.0);
        }
    }
    for (t0, t1) in spans(&e, i, SectionState::Seeking) {
        let mut it = e.samples.iter().filter(|s| s.t >= t0 && s.t < t1);
        let first = it.next().unwrap().x_ref[i];
        for s in it {
            assert!(
                (s.x_ref[i] - first).abs() <= seek + 1e-9,
                "{} {first}",
                s.x_ref[i]
            );
        }
    }
    let per = &e.axes[&Axis::Z].sections;
    assert!(per[1].held_s > 0.5 && per[1].seeking_s > 0.0, "{per:?}");
    assert!(per[1].force_rmse.is_none());
}

#[test]
fn a_strategy_with_sections_and_one_without_differ_only_on_the_sectioned_axis() {
    // Sections on z alone leave the strategy's other decisions as they are.
    let (analysis, _) = wiping_with_sections(lift_section(0.01), "");
    let (path, text) = example("wiping");
    let recipe = Recipe::parse(RecipeSource::new(path, text)).unwrap();
    let plain: Strategy = pipeline::analyze(&recipe).unwrap().strategy;
    for a in [Axis::X, Axis::Y] {
        assert_eq!(analysis.strategy.axes[&a], plain.axes[&a]);
        assert!(plain.axes[&a].sections.is_empty());
    }
    let plans = taskframe_exec::sections::plan(&plain);
    assert!(plans.is_empty());
    assert_eq!(taskframe_exec::sections::plan(&analysis.strategy).len(), 1);
}

/// Allocations of a lift-wiping run of `duration` s of execution.
fn allocations(duration: &str) -> (u64, usize, usize) {
    let (path, text) = example("lift-wiping");
    let text = text.replace("duration_s = 12.0", &format!("duration_s = {duration}"));
    let recipe = Recipe::parse(RecipeSource::new(path, text)).unwrap();
    let analysis = pipeline::analyze(&recipe).unwrap();
    let mut stages = ExecutionStages::build(&recipe).unwrap();
    let (mut n, mut k) = (0, 0);
    let info = allocation_counter::measure(|| {
        let e = execute(&analysis, &mut stages, &mut |_| {}).unwrap();
        n = e.samples.len();
        k = e.section_switches.len();
    });
    (info.count_total, n, k)
}

#[test]
fn the_sectioned_loop_allocates_nothing() {
    let (a, na, ka) = allocations("3.0");
    let (b, nb, kb) = allocations("6.0");
    assert!(nb >= na + 2999, "{na} {nb}");
    assert!(kb > ka, "more switches in the longer run: {ka} {kb}");
    assert_eq!(
        a,
        b,
        "{} cycles and {} switches more made {} more allocations",
        nb - na,
        kb - ka,
        b as i64 - a as i64
    );
}

#[test]
fn peck_drilling_approaches_pushes_and_retracts_along_one_axis() {
    let (path, text) = example("drilling-peck");
    let text = text.replace("duration_s = 12.0", "duration_s = 8.0");
    let (analysis, e) = analyze_and_run(&path, text);
    let x = &analysis.strategy.axes[&Axis::X];
    let kinds: Vec<ControllerKind> = x.sections.iter().map(|s| s.controller).collect();
    assert_eq!(
        kinds,
        [
            ControllerKind::Position,
            ControllerKind::Force,
            ControllerKind::Position
        ],
        "{:?}",
        x.sections
    );
    assert!(e.stable && !e.safe_stop, "{:?}", e.events);
    let xe = &e.axes[&Axis::X];
    // Every push found its contact (the hole deepens; the search follows).
    assert!(
        xe.sections.iter().all(|s| s.held_s == 0.0),
        "{:?}",
        xe.sections
    );
    let pushes = spans(&e, Axis::X.index(), SectionState::Force);
    assert!(pushes.len() >= 2, "{pushes:?}");
    assert!(xe.force_rmse.unwrap() < 2.0, "{:?}", xe.force_rmse);
    assert!(xe.position_rmse.unwrap() < 0.005, "{:?}", xe.position_rmse);
    assert!(xe.max_switch_force_ratio.unwrap() < 2.0);
    assert!(!e.events.iter().any(|v| v.what.starts_with("force limit")));
}
