//! The FRI 1.x controller emulator: fault injection (shared with the
//! Sunrise emulator) against the FRI 1.x client, and the commanded joint
//! impedance (jntStiffness / jntDamping) against its analytic static
//! answer, with a minimal hand-written remote. Lockstep pacing, ephemeral
//! ports.

use std::net::UdpSocket;
use std::time::Duration;

use nalgebra::{Isometry3, Vector6};
use taskframe_core::plugin::BuildContext;
use taskframe_core::robot::{
    CommandFlags, JointMatrix, JointVector, RobotBackend, RobotCommand, RobotState, StateFlags,
};
use taskframe_robot_kuka_fri::fri1::{
    Command, Measurement, CMD_SIZE, FLAG_JNTDAMP, FLAG_JNTPOS, FLAG_JNTSTIFF, FLAG_JNTTRQ,
};
use taskframe_robot_kuka_fri::fri1_client::{Fri1Client, Fri1Params, STATE_CMD, STATE_MON};
use taskframe_robot_kuka_fri_emulator::emulator::Pacing;
use taskframe_robot_kuka_fri_emulator::faults::FaultParams;
use taskframe_robot_kuka_fri_emulator::fri1_emulator::{
    Fri1Control, Fri1Emulator, Fri1EmulatorHandle, Fri1EmulatorParams, Fri1EmulatorReport,
    JointImpedance,
};
use taskframe_robot_sim::env::Free;
use taskframe_robot_sim::lwr::{LwrParams, SimLwr};

fn sim(lp: LwrParams) -> SimLwr {
    SimLwr::new(lp, Box::new(Free), &BuildContext::default()).unwrap()
}

fn emulator(
    client: String,
    control: Fri1Control,
    faults: FaultParams,
    timeout_ms: u32,
    lp: LwrParams,
) -> Fri1EmulatorHandle {
    Fri1Emulator::spawn(
        Fri1EmulatorParams {
            client,
            bind: "127.0.0.1:0".into(),
            pacing: Pacing::Lockstep,
            answer_timeout_ms: timeout_ms,
            control,
            faults,
            ..Fri1EmulatorParams::default()
        },
        sim(lp),
    )
    .unwrap()
}

/// The FRI 1.x client (Cartesian impedance) against an emulator with
/// `faults`.
fn setup(faults: FaultParams, timeout_ms: u32) -> (Fri1Client, Fri1EmulatorHandle) {
    let mut client = Fri1Client::new(Fri1Params {
        bind: "127.0.0.1".into(),
        port: 0,
        receive_timeout_ms: 500,
        connect_timeout_s: 20.0,
        ..Fri1Params::default()
    })
    .unwrap();
    let addr = client.bind().unwrap();
    let emu = emulator(
        addr.to_string(),
        Fri1Control::CartImp,
        faults,
        timeout_ms,
        LwrParams::default(),
    );
    (client, emu)
}

fn hold(pose: Isometry3<f64>) -> RobotCommand {
    RobotCommand {
        flags: CommandFlags::CARTESIAN_IMPEDANCE,
        pose,
        stiffness: Vector6::new(2000.0, 2000.0, 2000.0, 150.0, 150.0, 150.0),
        damping_ratio: Vector6::from_element(1.0),
        ..RobotCommand::default()
    }
}

/// Runs `n` client cycles holding the start pose; returns the client's
/// states' COMMANDING count, whether HOLDING was seen, and the report.
fn run_hold(
    faults: FaultParams,
    timeout_ms: u32,
    n: usize,
) -> (Fri1Client, usize, bool, Fri1EmulatorReport, f64) {
    let (mut c, emu) = setup(faults, timeout_ms);
    let mut s = RobotState::default();
    c.start(&mut s).unwrap();
    let p0 = s.pose;
    let cmd = hold(p0);
    let (mut commanding, mut holding) = (0, false);
    let mut max_dev: f64 = 0.0;
    for _ in 0..n {
        c.cycle(&cmd, &mut s).unwrap();
        if s.flags.contains(StateFlags::COMMANDING) {
            commanding += 1;
        }
        holding |= s.flags.contains(StateFlags::HOLDING);
        max_dev = max_dev.max((s.pose.translation.vector - p0.translation.vector).norm());
    }
    c.stop().unwrap();
    let r = emu.stop();
    assert!(r.error.is_none(), "{:?}", r.error);
    (c, commanding, holding, r, max_dev)
}

/// |x − n p| ≤ 4 σ, σ = √(n p (1 − p)): a binomial count.
fn binomial_ok(x: u64, n: u64, p: f64) -> bool {
    let mean = n as f64 * p;
    let sd = (n as f64 * p * (1.0 - p)).sqrt();
    (x as f64 - mean).abs() <= 4.0 * sd
}

#[test]
fn five_percent_loss_completes_without_leaving_command_mode() {
    let faults = FaultParams {
        loss: 0.05,
        seed: 11,
        ..FaultParams::default()
    };
    let n = 3000;
    let (c, commanding, holding, r, dev) = run_hold(faults, 200, n);
    eprintln!(
        "FRI 1.x 5 % loss: {} cycles, {} injected losses, client {:?}, max deviation {dev} m",
        r.cycles,
        r.injected_losses,
        c.counters()
    );
    assert_eq!(commanding, n, "every client cycle in command mode");
    assert!(!holding);
    assert_eq!(r.drops_to_monitoring, 0, "{:?}", r.transitions);
    assert_eq!(r.transitions.len(), 1);
    assert_eq!(r.injected_losses, r.injected.lost);
    assert!(
        binomial_ok(r.injected_losses, r.cycles, 0.05),
        "{} losses in {} cycles",
        r.injected_losses,
        r.cycles
    );
    // Every measurement not lost reached the client and was answered in
    // time (but the last one or two, sent after the client stopped).
    assert_eq!(r.sent, r.cycles - r.injected_losses);
    assert!(r.sent - c.counters().received <= 2);
    assert!(r.sent - r.in_time <= 2);
    assert!(dev < 1e-3, "{dev}");
}

#[test]
fn answer_loss_is_counted_and_tolerated() {
    let faults = FaultParams {
        answer_loss: 0.05,
        seed: 3,
        ..FaultParams::default()
    };
    let (c, commanding, _, r, _) = run_hold(faults, 20, 1500);
    assert_eq!(commanding, 1500);
    assert_eq!(r.drops_to_monitoring, 0);
    let answers = c.counters().sent;
    assert!(
        binomial_ok(r.injected.answers_lost, answers, 0.05),
        "{} of {answers}",
        r.injected.answers_lost
    );
    assert_eq!(r.answers + r.injected.answers_lost, answers);
}

#[test]
fn duplicated_delayed_and_reordered_measurements_are_skipped_as_stale() {
    for (name, faults) in [
        (
            "duplicate",
            FaultParams {
                duplicate: 0.05,
                seed: 5,
                ..FaultParams::default()
            },
        ),
        (
            "reorder",
            FaultParams {
                reorder: 0.05,
                seed: 6,
                ..FaultParams::default()
            },
        ),
        (
            "delay",
            FaultParams {
                delay: 0.05,
                delay_cycles: 3,
                seed: 7,
                ..FaultParams::default()
            },
        ),
    ] {
        let (c, commanding, _, r, dev) = run_hold(faults, 200, 1500);
        let n = c.counters();
        let injected = r.injected.duplicated + r.injected.reordered + r.injected.delayed;
        eprintln!(
            "FRI 1.x {name}: injected {:?}, emulator sent {} in {} cycles, {} answers ({} in time), client {n:?}",
            r.injected, r.sent, r.cycles, r.answers, r.in_time
        );
        assert!(injected > 30, "{name}: {:?}", r.injected);
        // Every cycle's measurement went out (a duplicate twice, a delayed
        // or reordered one late, queued just before a newer one) ...
        assert_eq!(r.sent, r.cycles + r.injected.duplicated, "{name}");
        // ... but the client answered (nearly) every measurement once: the
        // extra or late copies queued behind a newer one were skipped
        // (stale, or dropped as not newer). (A client that skips only what
        // is already queued may answer a copy that arrives late: a few.)
        assert!(
            r.answers <= r.cycles + injected / 10,
            "{name}: {} answers",
            r.answers
        );
        assert!(n.sent <= r.cycles + injected / 10, "{name}: {n:?}");
        // A late copy is not answered in time: its cycle is missed.
        let late = r.injected.reordered + r.injected.delayed;
        assert!(r.cycles - r.in_time >= late, "{name}");
        assert!(r.cycles - r.in_time <= late + 2, "{name}");
        // The client's counters: an extra or late copy is skipped as stale
        // (queued behind a newer one) or dropped as not newer; a late copy
        // that is alone in the queue for a moment (the newer one not sent
        // yet) is answered — late for the controller, which awaits the
        // newer one. How many are skipped depends on the scheduling alone
        // (measured: 7–82 of 82 reordered skipped over eight full-suite
        // runs): the bound on the answers above is what the client must
        // keep; here only that nothing is skipped that was not injected.
        let skipped = n.stale + n.reordered;
        assert!(skipped <= injected, "{name}: {n:?}");
        assert_eq!(n.bad_datagrams, 0);
        assert_eq!(commanding, 1500, "{name}");
        assert_eq!(r.drops_to_monitoring, 0, "{name}");
        assert!(dev < 1e-3, "{name}: {dev}");
    }
}

#[test]
fn corrupted_header_bytes_are_dropped_by_the_client() {
    // packetSize (bytes 4–5) and datagramId (6–7): every flipped bit there
    // is detected.
    let faults = FaultParams {
        corrupt: 0.05,
        corrupt_range: Some([4, 8]),
        seed: 9,
        ..FaultParams::default()
    };
    let (c, commanding, _, r, dev) = run_hold(faults, 200, 1500);
    let n = c.counters();
    eprintln!("FRI 1.x corrupt header: {:?}, client {n:?}", r.injected);
    assert!(r.injected.corrupted > 40, "{:?}", r.injected);
    assert_eq!(n.bad_datagrams, r.injected.corrupted);
    assert_eq!(commanding, 1500);
    assert_eq!(r.drops_to_monitoring, 0);
    assert!(dev < 1e-3);
}

#[test]
fn an_outage_of_100_cycles_drops_to_monitor_mode_and_recovers() {
    let faults = FaultParams {
        outage_start_cycle: Some(600),
        outage_cycles: 100,
        ..FaultParams::default()
    };
    let (mut c, emu) = setup(faults, 200);
    let mut s = RobotState::default();
    c.start(&mut s).unwrap();
    let p0 = s.pose;
    let cmd = hold(p0);
    let (mut hold_at, mut back_at) = (None, None);
    for k in 0..1500 {
        // Lockstep: the emulator runs the 100 silent cycles at once; the
        // client waits in its receive (500 ms > the outage) and gets the
        // first measurement after it, in monitor mode.
        c.cycle(&cmd, &mut s).unwrap();
        if s.flags.contains(StateFlags::HOLDING) {
            hold_at.get_or_insert(k);
        } else if hold_at.is_some() && back_at.is_none() {
            back_at = Some(k);
        }
    }
    let r = emu.stop();
    assert!(r.error.is_none(), "{:?}", r.error);
    eprintln!(
        "FRI 1.x outage: client holding from cycle {hold_at:?}, commanding again at {back_at:?}; transitions {:?}, {:?}",
        r.transitions, r.injected
    );
    assert_eq!(r.injected.outage, 100);
    assert_eq!(r.injected_losses, 100);
    assert!(r.drops_to_monitoring >= 1);
    let states: Vec<u16> = r.transitions.iter().map(|t| t.1).collect();
    assert_eq!(states, vec![STATE_CMD, STATE_MON, STATE_CMD]);
    // The drop happens within the outage (the window is 100 cycles: the
    // rate falls below 0.6 after 41 silent cycles).
    let drop = r.transitions[1].0;
    assert!((600..700).contains(&drop), "{drop}");
    assert!(hold_at.is_some() && back_at.is_some());
    assert!(s.flags.contains(StateFlags::COMMANDING));
    assert!((s.pose.translation.vector - p0.translation.vector).norm() < 1e-3);
}

/// A minimal FRI 1.x remote: answers every measurement with `answer(m)`
/// (header per the facts) for `cycles` measurements and returns the last
/// measurement.
fn raw_remote(
    sock: &UdpSocket,
    cycles: usize,
    mut answer: impl FnMut(&Measurement) -> Command,
) -> Measurement {
    let mut buf = [0u8; 2048];
    let mut seq = 0u16;
    let mut last = Measurement::default();
    for _ in 0..cycles {
        let (n, from) = sock.recv_from(&mut buf).expect("measurement in time");
        let m = Measurement::decode(&buf[..n]).unwrap();
        let mut c = answer(&m);
        c.header = Command::answer_header(seq, &m);
        seq = seq.wrapping_add(1);
        let mut out = [0u8; CMD_SIZE];
        c.encode(&mut out);
        sock.send_to(&out, from).unwrap();
        last = m;
    }
    last
}

fn q_of(a: &[f32; 7]) -> JointVector {
    JointVector::from_fn(|i, _| a[i] as f64)
}

/// Joint impedance with commanded stiffness `k` on every joint, damping
/// ratio 0.7, the set point = the measured q at command mode, and `tau`
/// N·m of addJntTrq on joint `j`: returns q − q_cmd after 3 s and the
/// emulator report.
fn joint_offset(k: f32, j: usize, tau: f32) -> (JointVector, Fri1EmulatorReport) {
    let sock = UdpSocket::bind("127.0.0.1:0").unwrap();
    sock.set_read_timeout(Some(Duration::from_secs(2))).unwrap();
    let emu = emulator(
        sock.local_addr().unwrap().to_string(),
        Fri1Control::JntImp,
        FaultParams::default(),
        200,
        LwrParams::default(),
    );
    let mut q_cmd: Option<[f32; 7]> = None;
    let last = raw_remote(&sock, 3200, |m| {
        let mut c = Command {
            cmd_flags: FLAG_JNTPOS,
            ..Command::default()
        };
        if m.state != STATE_CMD {
            // Monitor mode: mirror.
            c.jnt_pos = m.cmd_jnt_pos;
            return c;
        }
        let qc = *q_cmd.get_or_insert(m.msr_jnt_pos);
        c.cmd_flags = FLAG_JNTPOS | FLAG_JNTTRQ | FLAG_JNTSTIFF | FLAG_JNTDAMP;
        c.jnt_pos = qc;
        c.jnt_stiffness = [k; 7];
        c.jnt_damping = [0.7; 7];
        c.add_jnt_trq[j] = tau;
        c
    });
    let r = emu.stop();
    assert!(r.error.is_none(), "{:?}", r.error);
    assert_eq!(last.state, STATE_CMD);
    assert_eq!(r.drops_to_monitoring, 0);
    assert_eq!(r.invalid_commands, 0);
    (q_of(&last.msr_jnt_pos) - q_of(&q_cmd.unwrap()), r)
}

#[test]
fn commanded_joint_stiffness_gives_the_static_offset_tau_over_k() {
    // Static equilibrium of τ = K (q_cmd − q) − D q̇ + τ_add with gravity
    // compensated and q̇ = 0: q_j − q_cmd,j = τ_add,j / K_j, the other
    // joints at their set point.
    let (j, tau) = (3, 2.0);
    let (d200, r) = joint_offset(200.0, j, tau);
    let (d400, _) = joint_offset(400.0, j, tau);
    eprintln!(
        "FRI 1.x joint impedance: offset {} rad (K 200), {} rad (K 400)",
        d200[j], d400[j]
    );
    assert!(r.commanding_cycles > 3000);
    assert!((d200[j] - 0.01).abs() < 1e-4, "{}", d200[j]);
    assert!((d400[j] - 0.005).abs() < 5e-5, "{}", d400[j]);
    assert!((d200[j] / d400[j] - 2.0).abs() < 0.02);
    for i in (0..7).filter(|i| *i != j) {
        assert!(d200[i].abs() < 1e-4, "joint {i}: {}", d200[i]);
        assert!(d400[i].abs() < 1e-4, "joint {i}: {}", d400[i]);
    }
}

#[test]
fn joint_impedance_law_matches_its_formula() {
    let m = JointMatrix::from_fn(|i, k| if i == k { 0.25 * (i + 1) as f64 } else { 0.01 });
    let ji = JointImpedance {
        k: JointVector::from_element(100.0),
        zeta: Some(JointVector::from_element(0.5)),
        d_abs: JointVector::from_element(7.0),
    };
    let q_cmd = JointVector::from_element(0.1);
    let q = JointVector::zeros();
    let qd = JointVector::from_element(0.2);
    let tau_add = JointVector::from_element(1.0);
    let t = ji.torque(&q_cmd, &q, &qd, &m, &tau_add);
    for i in 0..7 {
        // 100·0.1 − 2·0.5·√(100 M_ii)·0.2 + 1
        let want = 10.0 - (100.0 * m[(i, i)]).sqrt() * 0.2 + 1.0;
        assert!((t[i] - want).abs() < 1e-12, "{i}: {} vs {want}", t[i]);
    }
    let abs = JointImpedance { zeta: None, ..ji };
    let t = abs.torque(&q_cmd, &q, &qd, &m, &tau_add);
    assert!((t[0] - (10.0 - 7.0 * 0.2 + 1.0)).abs() < 1e-12);
}

#[test]
fn invalid_joint_impedance_drops_to_monitor_mode() {
    // A negative stiffness or a damping ratio above 1 is an invalid command.
    for (stiff, damp) in [(-10.0f32, 0.7f32), (100.0, 1.5), (f32::NAN, 0.7)] {
        let sock = UdpSocket::bind("127.0.0.1:0").unwrap();
        sock.set_read_timeout(Some(Duration::from_secs(2))).unwrap();
        let emu = emulator(
            sock.local_addr().unwrap().to_string(),
            Fri1Control::JntImp,
            FaultParams::default(),
            200,
            LwrParams::default(),
        );
        let mut cmd_seen = false;
        raw_remote(&sock, 200, |m| {
            let mut c = Command {
                cmd_flags: FLAG_JNTPOS,
                jnt_pos: m.cmd_jnt_pos,
                ..Command::default()
            };
            if m.state == STATE_CMD && !cmd_seen {
                cmd_seen = true;
                c.cmd_flags |= FLAG_JNTSTIFF | FLAG_JNTDAMP;
                c.jnt_stiffness = [stiff; 7];
                c.jnt_damping = [damp; 7];
            }
            c
        });
        let r = emu.stop();
        assert!(cmd_seen);
        assert_eq!(r.invalid_commands, 1, "{stiff} {damp}");
        // By reason: out of range, or (NaN) non-finite.
        let (range, nan) = if stiff.is_nan() { (0, 1) } else { (1, 0) };
        assert_eq!(
            (r.invalid.out_of_range, r.invalid.non_finite),
            (range, nan),
            "{:?}",
            r.invalid
        );
        assert!(r.drops_to_monitoring >= 1, "{stiff} {damp}");
    }
}

#[test]
fn bad_fault_parameters_are_refused() {
    for f in [
        FaultParams {
            loss: 1.5,
            ..FaultParams::default()
        },
        FaultParams {
            corrupt_range: Some([8, 4]),
            ..FaultParams::default()
        },
    ] {
        let e = Fri1Emulator::new(
            Fri1EmulatorParams {
                bind: "127.0.0.1:0".into(),
                faults: f,
                ..Fri1EmulatorParams::default()
            },
            sim(LwrParams::default()),
        )
        .err()
        .unwrap();
        assert!(e.contains("faults."), "{e}");
    }
}

fn write(text: &str) -> (tempfile::TempDir, std::path::PathBuf) {
    let dir = tempfile::tempdir().unwrap();
    let f = dir.path().join("r.toml");
    std::fs::write(&f, text).unwrap();
    (dir, f)
}

#[test]
fn a_fri1_recipe_selects_the_fri1_emulator() {
    use taskframe_robot_kuka_fri_emulator::emulator::{
        emulator_from_recipe, fri1_emulator_from_recipe, recipe_emulator, run_recipe_emulator,
        EmulatorRun, RecipeEmulator,
    };
    let text = "[robot]\nplugin = \"kuka-fri\"\nsdk = \"fri1\"\nport = 30251\n\
        [robot.emulator]\nbind = \"127.0.0.1:0\"\nperiod_ms = 2\ncontrol = \"jnt-imp\"\npacing = \"lockstep\"\nanswer_timeout_ms = 1\n\
        [robot.emulator.faults]\nloss = 0.1\nseed = 4\n\
        [robot.emulator.sim]\ntool = \"drill\"\n";
    let (_d, f) = write(text);
    let (ep, sim) = fri1_emulator_from_recipe(&f).unwrap();
    // No `client`: the client of the same recipe ([robot] port).
    assert_eq!(ep.client, "127.0.0.1:30251");
    assert_eq!(ep.period_ms, 2);
    assert_eq!(ep.control, Fri1Control::JntImp);
    assert_eq!(ep.pacing, Pacing::Lockstep);
    assert_eq!(ep.faults.loss, 0.1);
    assert_eq!(sim.params().tool, "drill");
    assert!((sim.params().period_s - 0.002).abs() < 1e-12);
    assert!(matches!(
        recipe_emulator(&f).unwrap(),
        RecipeEmulator::Fri1(..)
    ));
    // The Sunrise reader refuses it, naming the key.
    let e = emulator_from_recipe(&f).err().unwrap().to_string();
    assert!(e.contains("sdk") && e.contains("fri1"), "{e}");
    // 0.1 s at 2 ms: 50 cycles, nobody answers: monitor mode throughout.
    match run_recipe_emulator(&f, Some(0.1)).unwrap() {
        EmulatorRun::Fri1(r) => {
            assert_eq!(r.cycles, 50);
            assert_eq!(r.sent + r.injected_losses, 50);
            assert!(r.injected_losses > 0);
            assert_eq!(r.answers, 0);
            assert!(r.transitions.is_empty());
        }
        other => panic!("{other:?}"),
    }
    // A Sunrise recipe still runs the Sunrise emulator.
    let (_d2, f2) = write("[robot]\nplugin = \"sim-lwr\"\nmodel = \"iiwa14\"\nperiod_s = 0.002\n");
    let silent = std::net::UdpSocket::bind("127.0.0.1:0").unwrap();
    let o = taskframe_robot_kuka_fri_emulator::emulator::RunOptions {
        duration_s: Some(0.02),
        client: Some(silent.local_addr().unwrap().to_string()),
        bind: Some("127.0.0.1:0".into()),
        stop: None,
    };
    assert!(matches!(
        taskframe_robot_kuka_fri_emulator::emulator::run_recipe_emulator_with(&f2, &o).unwrap(),
        EmulatorRun::Sunrise(r) if r.cycles == 10
    ));
}

#[test]
fn bad_fri1_recipes_name_the_file_line_and_key() {
    use taskframe_robot_kuka_fri_emulator::emulator::run_recipe_emulator;
    let head = "[robot]\nplugin = \"kuka-fri\"\nsdk = \"fri1\"\n";
    let cases = [
        ("[robot.emulator]\nperod_ms = 2\n", "perod_ms", 5),
        ("[robot.emulator]\nperiod_ms = 0\n", "period_ms", 5),
        ("[robot.emulator]\ncontrol = \"force\"\n", "force", 5),
        ("[robot.emulator]\nclient = \"nowhere\"\n", "client", 5),
        ("[robot.emulator.faults]\nloss = 1.5\n", "loss", 5),
        ("[robot.emulator.faults]\nlos = 0.1\n", "los", 5),
        (
            "[robot.emulator.faults]\ncorrupt_range = [8, 4]\n",
            "corrupt_range",
            5,
        ),
        ("[robot.emulator.sim]\ntool = \"hammer\"\n", "tool", 5),
    ];
    for (tail, key, line) in cases {
        let text = format!("{head}{tail}");
        let (_d, f) = write(&text);
        let e = run_recipe_emulator(&f, Some(0.01))
            .expect_err(&text)
            .to_string();
        assert!(e.contains(key), "{text}: {e}");
        assert!(e.contains(&format!("r.toml:{line}")), "{text}: {e}");
    }
}

/// Step of `step` rad on joint `j` in joint impedance with stiffness `k`
/// and damping ratio `zeta` on every joint (no joint friction): the
/// overshoot of joint j, as a fraction of the step.
fn step_overshoot(j: usize, k: f32, zeta: f32, step: f32) -> f64 {
    let sock = UdpSocket::bind("127.0.0.1:0").unwrap();
    sock.set_read_timeout(Some(Duration::from_secs(2))).unwrap();
    let lp = LwrParams {
        viscous_friction: [0.0; 7],
        coulomb_friction: [0.0; 7],
        ..LwrParams::default()
    };
    let emu = emulator(
        sock.local_addr().unwrap().to_string(),
        Fri1Control::JntImp,
        FaultParams::default(),
        200,
        lp,
    );
    let mut q_cmd: Option<[f32; 7]> = None;
    let mut peak: f64 = 0.0;
    let mut kstiff = [500.0f32; 7];
    kstiff[j] = k;
    raw_remote(&sock, 2600, |m| {
        let mut c = Command {
            cmd_flags: FLAG_JNTPOS,
            jnt_pos: m.cmd_jnt_pos,
            ..Command::default()
        };
        if m.state != STATE_CMD {
            return c;
        }
        let q0 = *q_cmd.get_or_insert(m.msr_jnt_pos);
        let mut qc = q0;
        qc[j] += step;
        peak = peak.max((m.msr_jnt_pos[j] - q0[j]) as f64);
        c.cmd_flags = FLAG_JNTPOS | FLAG_JNTSTIFF | FLAG_JNTDAMP;
        c.jnt_pos = qc;
        c.jnt_stiffness = kstiff;
        c.jnt_damping = [1.0; 7];
        c.jnt_damping[j] = zeta;
        c
    });
    let r = emu.stop();
    assert_eq!(r.drops_to_monitoring, 0);
    peak / step as f64 - 1.0
}

#[test]
fn commanded_joint_damping_ratio_sets_the_overshoot() {
    // Second-order step response: overshoot exp(−π ζ / √(1 − ζ²)) (37.2 %
    // at ζ = 0.3, 4.6 % at 0.7, none at 1).
    // Joint 7 (index 6) with K = 1 N·m/rad: M_66 ≈ 4·10⁻⁴ kg·m² (sponge),
    // ω ≈ 50 rad/s, ω h = 0.05 at 1 ms; the other joints stiff (500
    // N·m/rad, ζ = 1). The 1 ms zero-order hold of the law leaves a small
    // difference (measured 0.369 and 0.041; with K = 20, ω h = 0.22:
    // 0.358 and 0.024).
    for (zeta, want, tol) in [(0.3f32, 0.372, 0.01), (0.7, 0.046, 0.01), (1.0, 0.0, 1e-3)] {
        let os = step_overshoot(6, 1.0, zeta, 0.05);
        eprintln!("FRI 1.x joint damping ζ = {zeta}: overshoot {os:.4} (analytic {want})");
        assert!(
            (os - want).abs() < tol,
            "ζ = {zeta}: overshoot {os}, analytic {want}"
        );
    }
}

#[test]
fn a_flipped_bit_anywhere_is_only_partly_detected() {
    // FRI 1.x has no checksum: the remote sees a flip only in the header
    // (packetSize, datagramId: dropped) or where it makes a value invalid
    // (its content checks); a flip in most float bits is a plausible
    // wrong value.
    let faults = FaultParams {
        corrupt: 0.2,
        seed: 13,
        ..FaultParams::default()
    };
    let (mut c, emu) = setup(faults, 50);
    let mut s = RobotState::default();
    c.start(&mut s).unwrap();
    let cmd = hold(s.pose);
    let mut errors = 0;
    for _ in 0..1500 {
        if c.cycle(&cmd, &mut s).is_err() {
            errors += 1;
        }
    }
    let r = emu.stop();
    let n = c.counters();
    let detected = n.bad_datagrams + n.bad_content;
    eprintln!(
        "FRI 1.x corrupt anywhere: {} corrupted, {} detected ({} framing, {} content), client errors {errors}, drops {}",
        r.injected.corrupted, detected, n.bad_datagrams, n.bad_content, r.drops_to_monitoring
    );
    assert!(r.error.is_none(), "{:?}", r.error);
    assert!(r.injected.corrupted > 250, "{:?}", r.injected);
    // Only header flips (4 of 916 bytes: ~0.4 %) and the few that make a
    // value invalid are caught; nearly every corrupted measurement passes
    // every check (measured: 3 of 593).
    assert!(detected < r.injected.corrupted / 20, "{detected}");
    assert_eq!(errors, 0);
}
