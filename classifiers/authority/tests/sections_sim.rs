//! Sections within the period (issue #18) on the simulated demonstrator,
//! end to end through the real pipeline (`simulated` data, `manual`
//! segmenter on the ground-truth stroke bounds, `peternel2017`): the
//! lift-wiping task (presses on the way out, lifted on the way back) for
//! three seeds, the paper's tasks, and the JSON and text report.
//!
//! The simulator is the project's own, calibrated to the paper
//! (docs/simulated-demonstrator.md); these are not recordings.

use taskframe_authority as _;
use taskframe_core::params::RecipeSource;
use taskframe_core::pipeline::{analyze, Analysis};
use taskframe_core::strategy::{ControllerKind, Reference};
use taskframe_core::{Axis, Recipe};
use taskframe_data_simulated as _;
use taskframe_dynamics as _;
use taskframe_friction as _;
use taskframe_segmenter_manual as _;

/// The lift-wiping recipe for `seed` with `derivation` lines.
fn lift_wiping(seed: u64, derivation: &str) -> Analysis {
    let text = format!(
        "name = \"lift-wiping\"\n[data]\nplugin = \"simulated\"\ntask = \"lift-wiping\"\ntrials = 2\nseed = {seed}\nrepetitions = 10\n[segmenter]\nplugin = \"manual\"\n[derivation]\nplugin = \"peternel2017\"\n{derivation}\n"
    );
    let recipe = Recipe::parse(RecipeSource::new("lift-wiping.toml", text.as_str()))
        .unwrap_or_else(|e| panic!("{e}\n{text}"));
    analyze(&recipe).unwrap_or_else(|e| panic!("{e}"))
}

fn show(a: &Analysis) -> String {
    taskframe_core::report::analysis_table(a)
}

/// The recipe's derivation lines for lift-wiping with sections: `f_min = 3`
/// N, the absolute floor of condition 1, because at the top of the lift the
/// tool's inertia gives z a consistent −1.4 N over a few tenths of the
/// period (σ is sensor noise there, so f1 passes its relative test) — not
/// a deliberate push (docs/derivation.md, "Sections within the period").
const SECTIONS: &str = "sections = true\nf_min = 3.0";

/// The sections of `d` with one that runs across the period's end (first
/// and last entry with the same controller) joined: `(controller, from,
/// to)`, `to` > 1 for the joined one.
fn periodic(d: &taskframe_core::strategy::AxisDecision) -> Vec<(ControllerKind, f64, f64)> {
    let mut v: Vec<(ControllerKind, f64, f64)> = d
        .sections
        .iter()
        .map(|s| (s.controller, s.phase[0], s.phase[1]))
        .collect();
    if v.len() > 1 && v[0].0 == v[v.len() - 1].0 {
        let first = v.remove(0);
        v.last_mut().unwrap().2 = 1.0 + first.2;
    } else if v[0].1 == 0.0 {
        // No wrap: the first section starts the next period.
        let first = v.remove(0);
        v.push((first.0, 1.0 + first.1, 1.0 + first.2));
    }
    v
}

/// The Must-show on the simulator, three seeds: z (a force offset
/// of −9 N over the whole period, the paper) gives two sections, a force
/// offset over about [0, 0.5] and position over about [0.5, 1] (boundaries
/// within 0.05; the simulator lifts off centred on phase 0.5 and touches
/// down centred on phase 0, so the force section may start just before 1
/// and run across the period's end); the pressing section's offset is the
/// pressing force (≈ −18 N). x is one position section. `sections =
/// false` gives today's analysis unchanged, and the whole-period decisions
/// stay what they are with sections on.
#[test]
fn lift_wiping_sections_for_three_seeds() {
    for seed in [7, 1, 2] {
        let paper = lift_wiping(seed, "");
        let off = lift_wiping(seed, "sections = false");
        assert_eq!(
            taskframe_core::report::analysis_json(&paper),
            taskframe_core::report::analysis_json(&off)
        );
        assert!(paper.strategy.axes.values().all(|d| d.sections.is_empty()));
        let floor = lift_wiping(seed, "f_min = 3.0");
        let on = lift_wiping(seed, SECTIONS);
        let txt = show(&on);
        for (a, d) in &on.strategy.axes {
            assert_eq!(
                d.controller, paper.strategy.axes[a].controller,
                "seed {seed}"
            );
            assert_eq!(d.controller, floor.strategy.axes[a].controller);
            assert_eq!(d.metrics, floor.strategy.axes[a].metrics);
        }
        let z = &on.strategy.axes[&Axis::Z];
        assert_eq!(z.controller, ControllerKind::ForceOffset);
        let zp = periodic(z);
        let kinds: Vec<ControllerKind> = zp.iter().map(|s| s.0).collect();
        assert_eq!(
            kinds,
            [ControllerKind::Position, ControllerKind::ForceOffset],
            "seed {seed}\n{txt}"
        );
        // Position from ≈ 0.5 to ≈ 1; the force offset from there on to
        // ≈ 0.5 of the next period.
        assert!((zp[0].1 - 0.5).abs() <= 0.05, "seed {seed}\n{txt}");
        assert!((zp[0].2 - 1.0).abs() <= 0.05, "seed {seed}\n{txt}");
        assert!((zp[1].2 - 1.5).abs() <= 0.05, "seed {seed}\n{txt}");
        let Reference::Offset { offset, .. } = z.sections[0].reference else {
            panic!("seed {seed}: offset")
        };
        assert!((-21.0..-15.0).contains(&offset), "seed {seed}: {offset}");
        let x = &on.strategy.axes[&Axis::X];
        assert_eq!(x.controller, ControllerKind::Position);
        assert_eq!(x.sections.len(), 1, "seed {seed}\n{txt}");
        assert_eq!(x.sections[0].controller, ControllerKind::Position);
        assert_eq!(x.sections[0].metrics, x.metrics);
        // The JSON and the text show the sections; without them, neither.
        let doc = taskframe_core::report::analysis_json(&on);
        let zs = doc["axes"]["z"]["sections"].as_array().unwrap();
        assert_eq!(zs.len(), z.sections.len());
        assert_eq!(zs[0]["controller"], "force_offset");
        assert_eq!(zs[0]["reference"]["kind"], "offset");
        assert_eq!(zs[1]["reference"]["kind"], "pattern");
        assert_eq!(zs[0]["phase"][0], 0.0);
        assert_eq!(zs.last().unwrap()["phase"][1], 1.0);
        assert!(zs[0]["f1"].is_number() && zs[0]["margins"]["f1"].is_number());
        assert!(txt.contains("sections: [0.000, "), "{txt}");
        let plain = serde_json::to_string(&taskframe_core::report::analysis_json(&paper)).unwrap();
        assert!(!plain.contains("\"sections\""));
        assert!(!show(&paper).contains("sections:"));
    }
}

/// The example `task` with `[derivation]` keys `extra` (its own
/// `sections` line dropped).
fn example(task: &str, extra: &str) -> Analysis {
    let p = std::path::PathBuf::from(env!("CARGO_MANIFEST_DIR"))
        .join("../../examples")
        .join(format!("{task}.toml"));
    let text = std::fs::read_to_string(&p).unwrap_or_else(|e| panic!("{}: {e}", p.display()));
    let text = text.replace("sections = true\n", "").replace(
        "plugin = \"peternel2017\"\n",
        &format!("plugin = \"peternel2017\"\n{extra}\n"),
    );
    let recipe = Recipe::parse(RecipeSource::new(&p, text.as_str()))
        .unwrap_or_else(|e| panic!("{task}: {e}"));
    analyze(&recipe).unwrap_or_else(|e| panic!("{task}: {e}"))
}

/// Where the evidence does not change within the period, sections add
/// nothing: on the paper's wiping and sawing every axis is one section
/// with the whole-period decision. Peck drilling (approach, push, retract
/// along x; `[data.drilling] retract_m = 0.03`), free over the whole
/// period, becomes position → force → position, the push starting within
/// 0.05 of the simulator's ≈ 0.23.
#[test]
fn paper_tasks_keep_one_section_and_peck_drilling_gets_three() {
    for task in ["wiping", "sawing"] {
        let a = example(task, "sections = true");
        for (ax, d) in &a.strategy.axes {
            assert_eq!(d.sections.len(), 1, "{task} {ax}: {}", show(&a));
            assert_eq!(d.sections[0].controller, d.controller);
            assert_eq!(d.sections[0].metrics, d.metrics);
            assert_eq!(d.sections[0].reference, d.reference);
        }
    }
    let a = example("drilling-peck", "sections = true");
    let x = &a.strategy.axes[&Axis::X];
    let kinds: Vec<ControllerKind> = x.sections.iter().map(|s| s.controller).collect();
    assert_eq!(
        kinds,
        [
            ControllerKind::Position,
            ControllerKind::Force,
            ControllerKind::Position
        ],
        "{}",
        show(&a)
    );
    assert!(
        (x.sections[1].phase[0] - 0.23).abs() <= 0.05,
        "{}",
        show(&a)
    );
    assert!(x.sections[1].phase[1] > 0.7, "{}", show(&a));
}
