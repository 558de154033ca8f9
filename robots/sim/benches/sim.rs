//! Speed of the simulated robots: one 1 kHz control cycle of `sim-lwr`
//! pressing on the `plane` while moving (contact, friction, impedance), per
//! integrator, and of `sim-point-mass`. Real-time factor = 1 ms / time per
//! cycle. Figures in docs/perf/sim.md.

use criterion::{criterion_group, criterion_main, Criterion};
use nalgebra::Vector6;
use std::hint::black_box;
use taskframe_core::params::{PluginParams, RecipeSource};
use taskframe_core::plugin::BuildContext;
use taskframe_core::robot::{CommandFlags, RobotBackend, RobotCommand, RobotState};
use taskframe_robot_sim::lwr::SimLwr;
use taskframe_robot_sim::point_mass::PointMass;

fn params(text: &str) -> PluginParams {
    PluginParams {
        table_path: vec!["robot".into()],
        source: Some(RecipeSource::new("bench.toml", text)),
        table: toml::Table::new(),
    }
}

/// Presses 20 N on the plane with impedance on the other axes, set point
/// moving along x at 5 cm/s.
fn command(s: &RobotState, k: u64) -> RobotCommand {
    let mut c = RobotCommand {
        flags: CommandFlags::WRENCH | CommandFlags::CARTESIAN_IMPEDANCE,
        ..Default::default()
    };
    c.pose = s.pose;
    c.pose.translation.x = 0.05 * ((k % 4000) as f64 * 1e-3 - 2.0).abs();
    c.wrench[2] = -20.0;
    c.stiffness = Vector6::new(1000.0, 1000.0, 0.0, 100.0, 100.0, 100.0);
    c.damping_ratio = Vector6::new(0.7, 0.7, 0.0, 0.7, 0.7, 0.7);
    c
}

fn bench_backend(c: &mut Criterion, name: &str, mut r: Box<dyn RobotBackend>) {
    let mut s = RobotState::default();
    r.start(&mut s).unwrap();
    // Settle into contact first.
    let mut k = 0u64;
    for _ in 0..1000 {
        let cmd = command(&s, k);
        r.cycle(&cmd, &mut s).unwrap();
        k += 1;
    }
    let mut cmd = command(&s, k);
    c.bench_function(name, |b| {
        b.iter(|| {
            cmd.pose.translation.x = 0.05 * ((k % 4000) as f64 * 1e-3 - 2.0).abs();
            r.cycle(black_box(&cmd), &mut s).unwrap();
            k += 1;
            black_box(s.wrench[2])
        })
    });
}

/// One simulated second (1000 cycles at 1 kHz) of the default `sim-lwr`
/// pressing and sliding on the plane: real-time factor = 1 s / this time.
fn one_second(c: &mut Criterion) {
    let text = "[robot]\nplugin = \"sim-lwr\"\nstart_xyz = [0.0, 0.0, 0.0]\nforce_noise = 0.2\n[environment]\nplugin = \"plane\"\n";
    let mut r = SimLwr::from_params(&params(text), &BuildContext::default()).unwrap();
    let mut s = RobotState::default();
    r.start(&mut s).unwrap();
    let mut k = 0u64;
    let mut cmd = command(&s, 0);
    c.bench_function(
        "sim-lwr, 1 simulated second in contact (1000 cycles)",
        |b| {
            b.iter(|| {
                for _ in 0..1000 {
                    cmd.pose.translation.x = 0.05 * ((k % 4000) as f64 * 1e-3 - 2.0).abs();
                    r.cycle(black_box(&cmd), &mut s).unwrap();
                    k += 1;
                }
                black_box(s.wrench[2])
            })
        },
    );
}

/// As `sim-lwr cycle` but the impedance is computed outside (as the hybrid
/// controller does) and sent as a wrench, with `cartesian_inertia = false`:
/// the backend then skips Λ.
fn wrench_only(c: &mut Criterion) {
    let text = "[robot]\nplugin = \"sim-lwr\"\nstart_xyz = [0.0, 0.0, 0.0]\ncartesian_inertia = false\n[environment]\nplugin = \"plane\"\n";
    let mut r = SimLwr::from_params(&params(text), &BuildContext::default()).unwrap();
    let mut s = RobotState::default();
    r.start(&mut s).unwrap();
    let x0 = s.pose;
    let mut cmd = RobotCommand {
        flags: CommandFlags::WRENCH,
        ..Default::default()
    };
    let mut k = 0u64;
    let step = |s: &RobotState, cmd: &mut RobotCommand, k: u64| {
        let xd = 0.05 * ((k % 4000) as f64 * 1e-3 - 2.0).abs();
        let e = taskframe_robot_sim::common::pose_error(&x0, &s.pose);
        for i in 0..6 {
            let (kp, d) = if i < 3 { (1000.0, 40.0) } else { (100.0, 2.0) };
            cmd.wrench[i] = kp * e[i] - d * s.twist[i];
        }
        cmd.wrench[0] += 1000.0 * xd;
        cmd.wrench[2] = -20.0;
    };
    for _ in 0..1000 {
        step(&s, &mut cmd, k);
        r.cycle(&cmd, &mut s).unwrap();
        k += 1;
    }
    c.bench_function(
        "sim-lwr cycle, semi-implicit, 1 substep, wrench command, no state Λ",
        |b| {
            b.iter(|| {
                step(&s, &mut cmd, k);
                r.cycle(black_box(&cmd), &mut s).unwrap();
                k += 1;
                black_box(s.wrench[2])
            })
        },
    );
}

fn sim(c: &mut Criterion) {
    let ctx = BuildContext::default();
    for (name, extra) in [
        (
            "sim-lwr cycle, semi-implicit, 1 substep",
            "integrator = \"semi-implicit\"\nsubsteps = 1\n",
        ),
        (
            "sim-lwr cycle, semi-implicit, 2 substeps",
            "integrator = \"semi-implicit\"\nsubsteps = 2\n",
        ),
        (
            "sim-lwr cycle, rk4, 1 substep",
            "integrator = \"rk4\"\nsubsteps = 1\n",
        ),
    ] {
        let text = format!("[robot]\nplugin = \"sim-lwr\"\nstart_xyz = [0.0, 0.0, 0.0]\n{extra}[environment]\nplugin = \"plane\"\n");
        let r = SimLwr::from_params(&params(&text), &ctx).unwrap();
        bench_backend(c, name, Box::new(r));
    }
    let text = "[robot]\nplugin = \"sim-point-mass\"\nstart_xyz = [0.0, 0.0, 0.0]\ndamping = 20.0\n[environment]\nplugin = \"plane\"\n";
    let r = PointMass::from_params(&params(text), &ctx).unwrap();
    bench_backend(c, "sim-point-mass cycle, 4 substeps", Box::new(r));
}

criterion_group! {
    name = benches;
    config = Criterion::default()
        .sample_size(30)
        .measurement_time(std::time::Duration::from_secs(3))
        .warm_up_time(std::time::Duration::from_secs(1));
    targets = sim, wrench_only, one_second
}
criterion_main!(benches);
