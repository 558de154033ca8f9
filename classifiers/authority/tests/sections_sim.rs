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

/// The Must-show on the simulator, three seeds: z (a force offset
/// over the whole period, the paper) gives two sections, a force offset
/// over about [0, 0.5] and position over about [0.5, 1] (boundaries within
/// 0.05; the simulator lifts off centred on phase 0.5 and touches down
/// centred on phase 0); the pressing section's offset is the pressing
/// force (≈ −18 N, not the period's −9 N). y is one position section.
/// `sections = false` gives today's analysis unchanged.
///
/// x: the whole-period decision (position) is unchanged, and position holds
/// at least three quarters of the period; around the touch-down (phase ≈
/// 0.9 … 0.1, x turning, friction ≈ 5 N) a force-offset section remains
/// (docs/derivation.md, "Sections within the period", limits).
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
        let on = lift_wiping(seed, "sections = true");
        let txt = show(&on);
        for (a, d) in &on.strategy.axes {
            assert_eq!(
                d.controller, paper.strategy.axes[a].controller,
                "seed {seed}"
            );
            assert_eq!(d.metrics, paper.strategy.axes[a].metrics);
        }
        let z = &on.strategy.axes[&Axis::Z];
        assert_eq!(z.controller, ControllerKind::ForceOffset);
        let kinds: Vec<ControllerKind> = z.sections.iter().map(|s| s.controller).collect();
        assert_eq!(
            kinds,
            [ControllerKind::ForceOffset, ControllerKind::Position],
            "seed {seed}\n{txt}"
        );
        assert!(
            (z.sections[0].phase[1] - 0.5).abs() <= 0.05,
            "seed {seed}\n{txt}"
        );
        let Reference::Offset { offset, .. } = z.sections[0].reference else {
            panic!("seed {seed}: offset")
        };
        assert!((-21.0..-15.0).contains(&offset), "seed {seed}: {offset}");
        let y = &on.strategy.axes[&Axis::Y];
        assert_eq!(y.sections.len(), 1, "seed {seed}\n{txt}");
        assert_eq!(y.sections[0].controller, ControllerKind::Position);
        let x = &on.strategy.axes[&Axis::X];
        assert_eq!(x.controller, ControllerKind::Position);
        let pos: f64 = x
            .sections
            .iter()
            .filter(|s| s.controller == ControllerKind::Position)
            .map(|s| s.phase[1] - s.phase[0])
            .sum();
        assert!(pos >= 0.75, "seed {seed}: x position over {pos}\n{txt}");
        // The JSON and the text show the sections; without them, neither.
        let doc = taskframe_core::report::analysis_json(&on);
        let zs = doc["axes"]["z"]["sections"].as_array().unwrap();
        assert_eq!(zs.len(), 2);
        assert_eq!(zs[0]["controller"], "force_offset");
        assert_eq!(zs[0]["phase"][0], 0.0);
        assert_eq!(zs[1]["phase"][1], 1.0);
        assert_eq!(zs[1]["reference"]["kind"], "pattern");
        assert!(zs[0]["f1"].is_number() && zs[0]["margins"]["f1"].is_number());
        assert!(txt.contains("sections: [0.000, "), "{txt}");
        let plain = serde_json::to_string(&taskframe_core::report::analysis_json(&paper)).unwrap();
        assert!(!plain.contains("\"sections\""));
        assert!(!show(&paper).contains("sections:"));
    }
}
