//! Shared by `tests/wiping.rs` (Sunrise) and `tests/fri1_wiping.rs`
//! (FRI 1.x), and `tests/alloc_loop.rs`: the wiping example with our
//! `[run]`, `[controller]` and `[environment]`, the Sunrise loopback
//! `[robot]` table on a free port, and running a recipe end to end.
#![allow(dead_code)]

use std::net::UdpSocket;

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

/// The wiping example over `kuka-fri` (iiwa 14, Sunrise 1.15) against the
/// emulator of `[robot.emulator]`, on a port the system chose, with
/// `faults` appended to the emulator table; written to a temporary
/// `wiping-fri.toml` (text, its directory, the file).
pub fn fri_recipe(faults: &str) -> (String, tempfile::TempDir, std::path::PathBuf) {
    let port = UdpSocket::bind("127.0.0.1:0")
        .unwrap()
        .local_addr()
        .unwrap()
        .port();
    let fri_robot = format!(
        r#"[robot]
plugin = "kuka-fri"
model = "iiwa14"
bind = "127.0.0.1"
port = {port}
receive_timeout_ms = 500
connection_timeout_ms = 5000
connect_timeout_s = 20.0

[robot.emulator]
client = "127.0.0.1:{port}"
bind = "127.0.0.1:0"
pacing = "lockstep"
answer_timeout_ms = 200
# `taskframe run` commands joint torques: a pure torque overlay (the robot
# application sets its joint impedance to zero).
joint_stiffness = [0.0, 0.0, 0.0, 0.0, 0.0, 0.0, 0.0]
joint_damping = [0.0, 0.0, 0.0, 0.0, 0.0, 0.0, 0.0]
{faults}
"#
    );
    let text = example_text(&fri_robot);
    let dir = tempfile::tempdir().unwrap();
    let file = dir.path().join("wiping-fri.toml");
    std::fs::write(&file, &text).unwrap();
    (text, dir, file)
}
