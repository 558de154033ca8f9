//! `run_emulator` / `emulator_from_recipe`: recipes for the CLI
//! (`taskframe fri-emulator RECIPE`), their errors, and the session
//! sequence of the state machine seen from a silent client.

use taskframe_robot_kuka_fri::emulator::emulator_from_recipe;
use taskframe_robot_kuka_fri::proto::SessionState;
use taskframe_robot_kuka_fri::run_emulator;

fn write(text: &str) -> (tempfile::TempDir, std::path::PathBuf) {
    let dir = tempfile::tempdir().unwrap();
    let f = dir.path().join("r.toml");
    std::fs::write(&f, text).unwrap();
    (dir, f)
}

#[test]
fn sim_lwr_recipe_runs_for_its_duration() {
    // Nobody answers: the session stays in MONITORING_WAIT.
    let (_d, f) = write(
        "[robot]\nplugin = \"sim-lwr\"\nperiod_s = 0.002\n[environment]\nplugin = \"free\"\n",
    );
    let r = run_emulator(&f, Some(0.1)).unwrap();
    assert_eq!(r.cycles, 50);
    assert_eq!(r.answers, 0);
    assert_eq!(r.transitions, vec![(0, SessionState::MonitoringWait)]);
    assert_eq!(r.commanding_cycles, 0);
}

#[test]
fn kuka_fri_recipe_reads_the_emulator_tables() {
    let (_d, f) = write(
        "[robot]\nplugin = \"kuka-fri\"\nport = 30250\n[robot.emulator]\nclient = \"127.0.0.1:30250\"\nsdk = \"2.7\"\nsend_period_ms = 2\n[robot.emulator.faults]\nloss = 0.1\n[robot.emulator.sim]\ntool = \"drill\"\n",
    );
    let (ep, sim) = emulator_from_recipe(&f).unwrap();
    assert_eq!(ep.sdk, "2.7");
    assert_eq!(ep.faults.loss, 0.1);
    assert_eq!(sim.params().tool, "drill");
    assert!((sim.params().period_s - 0.002).abs() < 1e-12);
}

#[test]
fn bad_recipes_are_clear_errors() {
    let cases = [
        ("[robot]\nplugin = \"sim-point-mass\"\n", "sim-point-mass"),
        (
            "[robot]\nplugin = \"sim-lwr\"\nperiod_s = 0.0015\n",
            "period_s",
        ),
        (
            "[robot]\nplugin = \"kuka-fri\"\n[robot.emulator]\nsdk = 2.7\n",
            "r.toml:4",
        ),
        (
            "[robot]\nplugin = \"kuka-fri\"\n[robot.emulator]\nlos = 0.1\n",
            "los",
        ),
        (
            "[robot]\nplugin = \"kuka-fri\"\n[robot.emulator.sim]\ntool = \"hammer\"\n",
            "tool",
        ),
        (
            "[robot]\nplugin = \"kuka-fri\"\n[robot.emulator.faults]\nloss = 1.5\n",
            "loss",
        ),
    ];
    for (text, word) in cases {
        let (_d, f) = write(text);
        let e = run_emulator(&f, Some(0.01)).expect_err(text).to_string();
        assert!(e.contains(word), "{text}: {e}");
    }
}
