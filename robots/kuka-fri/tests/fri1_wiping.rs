//! The wiping example executed with `robot.plugin = "kuka-fri"`,
//! `sdk = "fri1"` (LWR 4+ FRI 1.x, Cartesian impedance with addTcpFT)
//! against the FRI 1.x controller emulator built from the same recipe
//! (`fri1_emulator_from_recipe`: `[robot.emulator]`,
//! `[robot.emulator.faults]`, `[robot.emulator.sim]`, `[environment]`), compared with the same recipe
//! on `sim-lwr` (as `tests/wiping.rs` does for Sunrise).

use std::net::UdpSocket;

use taskframe_core::Axis;
use taskframe_exec::Execution;
use taskframe_plugins as _;
use taskframe_robot_kuka_fri_emulator::emulator::fri1_emulator_from_recipe;
use taskframe_robot_kuka_fri_emulator::fri1_emulator::Fri1Emulator;

mod common;
use common::{example_text, recipe, run};

/// The recipe text with a `kuka-fri` FRI 1.x `[robot]` on a free port,
/// written to a temporary file.
fn fri1_recipe(extra: &str) -> (String, tempfile::TempDir, std::path::PathBuf) {
    let port = UdpSocket::bind("127.0.0.1:0")
        .unwrap()
        .local_addr()
        .unwrap()
        .port();
    let fri_robot = format!(
        r#"[robot]
plugin = "kuka-fri"
sdk = "fri1"
bind = "127.0.0.1"
port = {port}
receive_timeout_ms = 500
connection_timeout_ms = 5000
connect_timeout_s = 20.0
max_missed = 10

[robot.emulator]
client = "127.0.0.1:{port}"
bind = "127.0.0.1:0"
pacing = "lockstep"
answer_timeout_ms = 200
control = "jnt-imp"
{extra}
"#
    );
    let text = example_text(&fri_robot);
    let dir = tempfile::tempdir().unwrap();
    let file = dir.path().join("wiping-fri1.toml");
    std::fs::write(&file, &text).unwrap();
    (text, dir, file)
}

/// Largest sample-wise differences of position (m) and force (N) between
/// two executions, over the samples both have.
fn deviation(a: &Execution, b: &Execution) -> (f64, f64) {
    let (mut dx, mut df): (f64, f64) = (0.0, 0.0);
    for (p, q) in a.samples.iter().zip(&b.samples) {
        for i in 0..3 {
            dx = dx.max((p.x[i] - q.x[i]).abs());
            df = df.max((p.f[i] - q.f[i]).abs());
        }
    }
    (dx, df)
}

#[test]
fn wiping_on_fri1_matches_sim_lwr() {
    let (_, sim) = run(&recipe(&example_text("[robot]\nplugin = \"sim-lwr\"\n")));
    let (text, _dir, file) = fri1_recipe("");
    let (ep, simlwr) = fri1_emulator_from_recipe(&file).unwrap();
    let emu = Fri1Emulator::spawn(ep, simlwr).unwrap();
    let (_, fri) = run(&recipe(&text));
    let report = emu.stop();
    assert!(report.error.is_none(), "{:?}", report.error);
    assert_eq!(report.drops_to_monitoring, 0, "{report:?}");
    assert_eq!(report.invalid_commands, 0, "{report:?}");
    // The execution really ran over FRI 1.x: the emulator commanded its
    // simulation for the whole run (approach + ramp + 6 s).
    let steps = fri.samples.len() as u64;
    assert!(
        report.commanding_cycles + 5 >= steps && steps > 6000,
        "{} cycles commanded, {steps} samples",
        report.commanding_cycles
    );
    assert!(fri.stable, "events: {:?}", fri.events);
    assert!(
        !fri.events
            .iter()
            .any(|e| e.what.contains("hold") || e.what.contains("fault")),
        "{:?}",
        fri.events
    );
    assert_eq!(fri.samples.len(), sim.samples.len());
    let (dx, df) = deviation(&fri, &sim);
    let m = |e: &Execution, a: Axis| e.axes[&a].position_rmse.unwrap();
    let fz = |e: &Execution| e.axes[&Axis::Z].force_max_error.unwrap();
    println!(
        "fri1 vs sim-lwr: x rmse {:.6} / {:.6} m, y rmse {:.6} / {:.6} m, fz max err {:.5} / {:.5} N; sample-wise max |Δx| {dx:.3e} m, |Δf| {df:.3e} N",
        m(&fri, Axis::X), m(&sim, Axis::X), m(&fri, Axis::Y), m(&sim, Axis::Y), fz(&fri), fz(&sim)
    );
    // Tolerance: the f32 quantisation of FRI 1.x (joint positions and
    // torques, ~1e-7 relative) is all that separates the runs: metrics
    // within 10 µm and 0.01 N. Sample-wise the runs agreed to 1e-7 m until
    // `sim-lwr` gained stick-slip friction and joint torque control: now
    // the quantisation flips one friction transition (first sample apart:
    // t = 2.543 s, y) and the runs then differ by up to 0.34 mm and 1.4 N
    // (measured), the metrics still within 1e-6: bounds 1 mm and 2 N.
    for a in [Axis::X, Axis::Y] {
        assert!((m(&fri, a) - m(&sim, a)).abs() < 1e-5, "{a}");
    }
    assert!((fz(&fri) - fz(&sim)).abs() < 0.01);
    assert!(dx < 1e-3, "max position deviation {dx} m");
    assert!(df < 2.0, "max force deviation {df} N");
}

#[test]
fn wiping_on_fri1_completes_with_five_percent_loss() {
    let (text, _dir, file) = fri1_recipe("[robot.emulator.faults]\nloss = 0.05\nseed = 9\n");
    let (ep, simlwr) = fri1_emulator_from_recipe(&file).unwrap();
    assert_eq!(ep.faults.loss, 0.05);
    let emu = Fri1Emulator::spawn(ep, simlwr).unwrap();
    let (_, fri) = run(&recipe(&text));
    let report = emu.stop();
    assert!(report.error.is_none(), "{:?}", report.error);
    assert!(report.injected_losses > 200, "{report:?}");
    assert_eq!(report.drops_to_monitoring, 0, "{report:?}");
    assert!(fri.stable, "events: {:?}", fri.events);
    assert!(
        !fri.events
            .iter()
            .any(|e| e.what.contains("hold") || e.what.contains("fault")),
        "{:?}",
        fri.events
    );
    let m = |a: Axis| fri.axes[&a].position_rmse.unwrap();
    let fz = fri.axes[&Axis::Z].force_max_error.unwrap();
    println!(
        "fri1 with 5 % loss ({} lost): x rmse {:.6} m, y rmse {:.6} m, fz max err {fz:.4} N",
        report.injected_losses,
        m(Axis::X),
        m(Axis::Y)
    );
    // The same bounds as the Sunrise test with 5 % loss.
    assert!(m(Axis::X) < 5e-3 && m(Axis::Y) < 5e-3);
    assert!(fz < 2.0, "fz max error {fz} N with 5 % loss");
}
