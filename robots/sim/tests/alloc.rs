//! One control cycle of each simulated backend allocates nothing (a
//! counting global allocator, `allocation-counter`, around 1000 cycles in
//! contact).

use nalgebra::Vector6;
use taskframe_core::params::{PluginParams, RecipeSource};
use taskframe_core::plugin::BuildContext;
use taskframe_core::robot::{CommandFlags, RobotBackend, RobotCommand, RobotState};
use taskframe_robot_sim::lwr::SimLwr;
use taskframe_robot_sim::point_mass::PointMass;

fn params(text: &str) -> PluginParams {
    PluginParams {
        table_path: vec!["robot".into()],
        source: Some(RecipeSource::new("r.toml", text)),
        table: toml::Table::new(),
    }
}

fn count(mut r: Box<dyn RobotBackend>) -> usize {
    let mut s = RobotState::default();
    r.start(&mut s).unwrap();
    let mut c = RobotCommand {
        flags: CommandFlags::WRENCH
            | CommandFlags::CARTESIAN_IMPEDANCE
            | CommandFlags::JOINT_TORQUE,
        ..Default::default()
    };
    c.pose = s.pose;
    c.wrench[2] = -20.0;
    c.stiffness = Vector6::new(1000.0, 1000.0, 0.0, 100.0, 100.0, 100.0);
    c.damping_ratio = Vector6::repeat(0.7);
    let info = allocation_counter::measure(|| {
        for _ in 0..1000 {
            r.cycle(&c, &mut s).unwrap();
            while r.poll_event().is_some() {}
        }
    });
    info.count_total as usize
}

#[test]
fn cycles_allocate_nothing() {
    let ctx = BuildContext::default();
    for integ in ["semi-implicit", "rk4"] {
        let text = format!("[robot]\nintegrator = \"{integ}\"\nsubsteps = 2\nforce_noise = 0.1\nstart_xyz = [0.0, 0.0, 0.0]\n[environment]\nplugin = \"material\"\ndirection = [0.0, 0.0, -1.0]\n");
        let r = SimLwr::from_params(&params(&text), &ctx).unwrap();
        assert_eq!(count(Box::new(r)), 0, "sim-lwr {integ}");
    }
    let r = PointMass::from_params(&params("[robot]\nforce_noise = 0.1\nstart_xyz = [0.0, 0.0, 0.0]\n[environment]\nplugin = \"beam\"\n"), &ctx).unwrap();
    assert_eq!(count(Box::new(r)), 0, "sim-point-mass");
}
