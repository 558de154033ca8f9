//! Runs `sim-lwr` (defaults: semi-implicit, 1 substep, 1 kHz) pressing
//! 20 N on the `plane` while sliding, for N simulated seconds (argument,
//! default 20), and prints the wall time and the real-time factor. Run under
//! `perf stat -e task-clock` to see the CPU time on a loaded machine.
//!
//! `cargo run --release -p taskframe-robot-sim --example sim_speed -- 20`

use nalgebra::Vector6;
use taskframe_core::params::{PluginParams, RecipeSource};
use taskframe_core::plugin::BuildContext;
use taskframe_core::robot::{CommandFlags, RobotBackend, RobotCommand, RobotState};
use taskframe_robot_sim::lwr::SimLwr;

fn main() {
    let seconds: u64 = std::env::args()
        .nth(1)
        .and_then(|s| s.parse().ok())
        .unwrap_or(20);
    let text = "[robot]\nplugin = \"sim-lwr\"\nstart_xyz = [0.0, 0.0, 0.0]\nforce_noise = 0.2\n[environment]\nplugin = \"plane\"\n";
    let params = PluginParams {
        table_path: vec!["robot".into()],
        source: Some(RecipeSource::new("speed.toml", text)),
        table: toml::Table::new(),
    };
    let mut r = SimLwr::from_params(&params, &BuildContext::default()).expect("valid recipe");
    let mut s = RobotState::default();
    r.start(&mut s).expect("starts");
    let mut c = RobotCommand {
        flags: CommandFlags::WRENCH | CommandFlags::CARTESIAN_IMPEDANCE,
        ..Default::default()
    };
    c.pose = s.pose;
    c.wrench[2] = -20.0;
    c.stiffness = Vector6::new(1000.0, 1000.0, 0.0, 100.0, 100.0, 100.0);
    c.damping_ratio = Vector6::new(0.7, 0.7, 0.0, 0.7, 0.7, 0.7);
    let t0 = std::time::Instant::now();
    for k in 0..seconds * 1000 {
        c.pose.translation.x = 0.05 * ((k % 4000) as f64 * 1e-3 - 2.0).abs();
        r.cycle(&c, &mut s).expect("cycle");
    }
    let wall = t0.elapsed().as_secs_f64();
    println!(
        "{seconds} s simulated in {wall:.3} s wall: {:.0}x real time; final fz = {:.2} N",
        seconds as f64 / wall,
        s.wrench[2]
    );
}
