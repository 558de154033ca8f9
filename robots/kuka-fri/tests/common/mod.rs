//! Shared by `tests/wiping.rs` (Sunrise) and `tests/fri1_wiping.rs`
//! (FRI 1.x): the wiping example with our `[run]`, `[controller]` and
//! `[environment]`, and running a recipe end to end.
#![allow(dead_code)]

use taskframe_core::params::RecipeSource;
use taskframe_core::pipeline;
use taskframe_core::Recipe;
use taskframe_exec::{execute, Execution, ExecutionStages};

pub const RUN: &str = r#"
[run]
duration_s = 6.0
time_scale = 1.5
schedule = [{ at_s = 0.0, force = -16.2 }]

[controller]
plugin = "hybrid-force-impedance"
friction_coulomb = [0.5, 0.5, 0.3, 0.3, 0.2, 0.1, 0.1]
friction_viscous = [0.5, 0.5, 0.3, 0.3, 0.2, 0.1, 0.1]

[environment]
plugin = "plane"
mu = 0.2
"#;

pub fn recipe(text: &str) -> Recipe {
    let path = format!("{}/../../examples/wiping.toml", env!("CARGO_MANIFEST_DIR"));
    Recipe::parse(RecipeSource::new(path, text)).unwrap()
}

/// The example with its `[run]`, `[controller]`, `[robot]` and
/// `[environment]` tables (if any) replaced by ours.
pub fn example_text(robot: &str) -> String {
    let path = format!("{}/../../examples/wiping.toml", env!("CARGO_MANIFEST_DIR"));
    let text = std::fs::read_to_string(path).unwrap();
    let mut keep = String::new();
    let mut skip = false;
    for line in text.lines() {
        let l = line.trim();
        if l.starts_with('[') {
            let name = l
                .trim_matches(|c| c == '[' || c == ']')
                .split('.')
                .next()
                .unwrap_or("");
            skip = matches!(name.trim(), "run" | "controller" | "robot" | "environment");
        }
        if !skip {
            keep.push_str(line);
            keep.push('\n');
        }
    }
    keep + "\n" + RUN + "\n" + robot
}

pub fn run(r: &Recipe) -> (pipeline::Analysis, Execution) {
    let analysis = pipeline::analyze(r).unwrap();
    let mut stages = ExecutionStages::build(r).unwrap();
    let e = execute(&analysis, &mut stages, &mut |_| {}).unwrap();
    (analysis, e)
}
