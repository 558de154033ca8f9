//! The speed scene of `docs/perf/sim.md` and of the "arm pressing a tool"
//! row of `benches/side_by_side.sh` (issue #21): `sim-lwr` at its defaults
//! (semi-implicit, 1 substep, 1 kHz) pressing 20 N on the `plane` while its
//! x reference slides back and forth by 5 cm every 4 s. One definition, so
//! the example and the side-by-side binary time the same work.

use std::time::Instant;

use nalgebra::Vector6;
use taskframe_core::params::{PluginParams, RecipeSource};
use taskframe_core::plugin::BuildContext;
use taskframe_core::robot::{CommandFlags, RobotBackend, RobotCommand, RobotState};

use crate::lwr::SimLwr;

/// Runs the pressing scene for `seconds` simulated seconds (1000 cycles
/// each) and returns the wall time it took, in seconds, and the final
/// measured `f_z` in N.
pub fn pressing_scene(seconds: u64) -> (f64, f64) {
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
    let t0 = Instant::now();
    for k in 0..seconds * 1000 {
        c.pose.translation.x = 0.05 * ((k % 4000) as f64 * 1e-3 - 2.0).abs();
        r.cycle(&c, &mut s).expect("cycle");
    }
    (t0.elapsed().as_secs_f64(), s.wrench[2])
}
