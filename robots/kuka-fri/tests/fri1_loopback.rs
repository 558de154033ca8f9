//! Loopback end to end for FRI 1.x (LWR 4+): the FRI 1.x client against the
//! FRI 1.x controller emulator (lockstep pacing, ephemeral ports, bounded
//! socket timeouts).

use std::net::UdpSocket;

use nalgebra::{Isometry3, Vector3, Vector6};
use taskframe_core::plugin::BuildContext;
use taskframe_core::robot::{
    CommandFlags, RobotBackend, RobotCommand, RobotError, RobotState, StateFlags,
};
use taskframe_robot_kuka_fri::emulator::Pacing;
use taskframe_robot_kuka_fri::fri1::{Command, CMD_SIZE, MSR_SIZE};
use taskframe_robot_kuka_fri::fri1_client::{Fri1Client, Fri1Params, STATE_CMD};
use taskframe_robot_kuka_fri::fri1_emulator::{
    Fri1Control, Fri1Emulator, Fri1EmulatorHandle, Fri1EmulatorParams,
};
use taskframe_robot_sim::env::Free;
use taskframe_robot_sim::lwr::{LwrParams, SimLwr};

fn sim(lp: LwrParams) -> SimLwr {
    SimLwr::new(lp, Box::new(Free), &BuildContext::default()).unwrap()
}

fn setup(control: Fri1Control) -> (Fri1Client, Fri1EmulatorHandle) {
    setup_with(control, LwrParams::default())
}

fn setup_with(control: Fri1Control, lp: LwrParams) -> (Fri1Client, Fri1EmulatorHandle) {
    let mut client = Fri1Client::new(Fri1Params {
        bind: "127.0.0.1".into(),
        port: 0,
        receive_timeout_ms: 500,
        connect_timeout_s: 20.0,
        ..Fri1Params::default()
    })
    .unwrap();
    let addr = client.bind().unwrap();
    let sim = sim(lp);
    let emu = Fri1Emulator::spawn(
        Fri1EmulatorParams {
            client: addr.to_string(),
            bind: "127.0.0.1:0".into(),
            pacing: Pacing::Lockstep,
            answer_timeout_ms: 200,
            control,
            ..Fri1EmulatorParams::default()
        },
        sim,
    )
    .unwrap();
    (client, emu)
}

fn impedance(pose: Isometry3<f64>, k: f64, w: Vector6<f64>) -> RobotCommand {
    RobotCommand {
        flags: CommandFlags::CARTESIAN_IMPEDANCE | CommandFlags::WRENCH,
        pose,
        stiffness: Vector6::new(k, k, k, 100.0, 100.0, 100.0),
        damping_ratio: Vector6::from_element(1.0),
        wrench: w,
        ..RobotCommand::default()
    }
}

#[test]
fn fri1_holds_a_pose_against_a_push() {
    let (mut c, emu) = setup(Fri1Control::CartImp);
    let mut s = RobotState::default();
    c.start(&mut s).unwrap();
    assert!(s.flags.contains(StateFlags::COMMANDING));
    assert_eq!(c.measurement().state, STATE_CMD);
    let p0 = s.pose;
    // addTcpFT 5 N along z against K = 1000 N/m: static offset F/K = 5 mm.
    let cmd = impedance(p0, 1000.0, Vector6::new(0.0, 0.0, 5.0, 0.0, 0.0, 0.0));
    for _ in 0..1500 {
        c.cycle(&cmd, &mut s).unwrap();
    }
    let d = s.pose.translation.vector - p0.translation.vector;
    assert!((d.z - 0.005).abs() < 0.0005, "z offset {} m", d.z);
    assert!(d.x.abs() < 0.0005 && d.y.abs() < 0.0005, "{d:?}");
    assert!(s.twist.norm() < 1e-3, "{}", s.twist.norm());
    c.stop().unwrap();
    let r = emu.stop();
    assert!(r.error.is_none(), "{:?}", r.error);
    // MON → CMD once, never back.
    assert_eq!(r.transitions.len(), 1, "{:?}", r.transitions);
    assert_eq!(r.transitions[0].1, STATE_CMD);
    assert_eq!(r.drops_to_monitor, 0);
    assert_eq!(r.invalid_commands, 0);
    assert_eq!(r.bad_answers, 0);
    assert!(r.command_cycles >= 1500, "{}", r.command_cycles);
    // The emulator's simulation agrees with the client's model (f32 joints).
    let fs = r.final_state.unwrap();
    assert!((fs.pose.translation.vector - s.pose.translation.vector).norm() < 1e-4);
    assert_eq!(c.counters().bad_datagrams, 0);
}

#[test]
fn fri1_tracks_a_small_motion() {
    let (mut c, emu) = setup(Fri1Control::CartImp);
    let mut s = RobotState::default();
    c.start(&mut s).unwrap();
    let p0 = s.pose;
    let (mut max_err, mut max_x, mut min_x): (f64, f64, f64) = (0.0, 0.0, 0.0);
    let mut cmds = Vec::with_capacity(3000);
    let mut poses = Vec::with_capacity(3000);
    for k in 0..3000 {
        let t = k as f64 * 1e-3;
        let a = 0.02 * (2.0 * std::f64::consts::PI * 0.5 * t).sin();
        let mut pd = p0;
        pd.translation.vector += Vector3::new(a, 0.0, 0.0);
        let cmd = impedance(pd, 3000.0, Vector6::zeros());
        c.cycle(&cmd, &mut s).unwrap();
        cmds.push(cmd);
        poses.push(s.pose);
        if k > 200 {
            let e = (s.pose.translation.vector - pd.translation.vector).norm();
            max_err = max_err.max(e);
        }
        let x = s.pose.translation.x - p0.translation.x;
        max_x = max_x.max(x);
        min_x = min_x.min(x);
    }
    let r = emu.stop();
    assert!(r.error.is_none(), "{:?}", r.error);
    assert_eq!(r.drops_to_monitor, 0);
    // The same commands straight to sim-lwr after the same number of hold
    // cycles in monitor mode (FRI 1.x carries no desired twist: zero in
    // both).
    let k_cmd = r.transitions[0].0;
    let mut direct = sim(LwrParams::default());
    let mut sd = RobotState::default();
    direct.start(&mut sd).unwrap();
    let hold = RobotCommand {
        flags: CommandFlags::HOLD,
        ..RobotCommand::default()
    };
    for _ in 0..=k_cmd {
        direct.cycle(&hold, &mut sd).unwrap();
    }
    let mut max_dev: f64 = 0.0;
    for (cmd, p) in cmds.iter().zip(&poses) {
        direct.cycle(cmd, &mut sd).unwrap();
        max_dev = max_dev.max((p.translation.vector - sd.pose.translation.vector).norm());
    }
    eprintln!(
        "FRI 1.x tracking: max error {max_err} m, x in [{min_x}, {max_x}], max deviation from sim-lwr {max_dev} m"
    );
    assert!(
        max_x > 0.016 && min_x < -0.016,
        "amplitude {min_x}..{max_x}"
    );
    // Lag of the damping on the absolute velocity: D v / K with
    // v = 2π·0.5·0.02 m/s (≈ 7 mm here).
    assert!(max_err < 0.01, "tracking error {max_err} m");
    // Through FRI 1.x (f32 frames, one answer per measurement) = sim-lwr.
    // (Measured 5e-8 m; a frame decoded with a poorly converged
    // re-orthonormalisation gave 1.7e-4 m.)
    assert!(max_dev < 1e-6, "deviation from sim-lwr {max_dev} m");
}

#[test]
fn fri1_bad_datagrams_are_dropped_and_counted() {
    let (mut c, emu) = setup(Fri1Control::CartImp);
    let mut s = RobotState::default();
    c.start(&mut s).unwrap();
    let p0 = s.pose;
    let cmd = impedance(p0, 2000.0, Vector6::zeros());
    for _ in 0..20 {
        c.cycle(&cmd, &mut s).unwrap();
    }
    let me = c.bind().unwrap();
    let side = UdpSocket::bind("127.0.0.1:0").unwrap();
    // To the client: too short, a command-sized datagram, and a 916-byte
    // one whose packetSize field says 376.
    side.send_to(&[0u8; 100], me).unwrap();
    side.send_to(&[0u8; CMD_SIZE], me).unwrap();
    let mut wrong = [0u8; MSR_SIZE];
    wrong[4..6].copy_from_slice(&(CMD_SIZE as u16).to_le_bytes());
    side.send_to(&wrong, me).unwrap();
    // To the emulator: a 375-byte and a 377-byte "command".
    let mut good = [0u8; CMD_SIZE];
    Command::default().encode(&mut good);
    side.send_to(&good[..CMD_SIZE - 1], emu.local_addr())
        .unwrap();
    side.send_to(&[0u8; CMD_SIZE + 1], emu.local_addr())
        .unwrap();
    for _ in 0..200 {
        c.cycle(&cmd, &mut s).unwrap();
    }
    assert_eq!(c.counters().bad_datagrams, 3);
    assert!(s.flags.contains(StateFlags::COMMANDING));
    assert!((s.pose.translation.vector - p0.translation.vector).norm() < 1e-3);
    let r = emu.stop();
    assert!(r.error.is_none(), "{:?}", r.error);
    assert_eq!(r.bad_answers, 2);
    assert_eq!(r.drops_to_monitor, 0);
}

#[test]
fn fri1_refuses_a_command_the_strategy_cannot_take_and_holds() {
    let (mut c, emu) = setup(Fri1Control::CartImp);
    let mut s = RobotState::default();
    c.start(&mut s).unwrap();
    let p0 = s.pose;
    let mut bad = RobotCommand {
        flags: CommandFlags::JOINT_POSITION,
        q: s.q,
        ..RobotCommand::default()
    };
    bad.q[0] += 0.2;
    for _ in 0..300 {
        match c.cycle(&bad, &mut s) {
            Err(RobotError::InvalidCommand(_)) => {}
            other => panic!("{other:?}"),
        }
    }
    // Mirrored (cartPos = msrCartPos): the robot stays, the session too.
    assert!((s.pose.translation.vector - p0.translation.vector).norm() < 1e-3);
    assert!(s.flags.contains(StateFlags::COMMANDING));
    assert_eq!(c.counters().mirrored, 300);
    let r = emu.stop();
    assert_eq!(r.invalid_commands, 0);
    assert_eq!(r.drops_to_monitor, 0);
}

#[test]
fn fri1_joint_impedance_moves_a_joint() {
    // The emulator's joint impedance is sim-lwr's joint_stiffness /
    // joint_damping (jntStiffness / jntDamping are not applied).
    let lp = LwrParams {
        joint_stiffness: [500.0, 500.0, 300.0, 300.0, 50.0, 50.0, 20.0],
        joint_damping: [63.0, 63.0, 24.0, 24.0, 3.2, 3.2, 0.9],
        ..LwrParams::default()
    };
    let (mut c, emu) = setup_with(Fri1Control::JntImp, lp);
    let mut s = RobotState::default();
    c.start(&mut s).unwrap();
    let q0 = s.q;
    let mut qd = q0;
    qd[0] += 0.05;
    let cmd = RobotCommand {
        flags: CommandFlags::JOINT_POSITION,
        q: qd,
        ..RobotCommand::default()
    };
    for _ in 0..2000 {
        c.cycle(&cmd, &mut s).unwrap();
    }
    let e = (s.q - qd).abs().max();
    eprintln!("FRI 1.x joint impedance: max joint error {e} rad");
    assert!(e < 1e-4, "joint error {e}");
    assert!((s.q[0] - q0[0]) > 0.045);
    let r = emu.stop();
    assert!(r.error.is_none(), "{:?}", r.error);
    assert_eq!(r.drops_to_monitor, 0);
}

#[test]
fn fri1_frames_and_wrenches_convert_both_ways() {
    use nalgebra::{Translation3, UnitQuaternion};
    use taskframe_robot_kuka_fri::fri1_client::{array_to_frame, wrench_from_fri1, wrench_to_fri1};
    let p = Isometry3::from_parts(
        Translation3::new(0.4, -0.2, 0.6),
        UnitQuaternion::from_euler_angles(2.5, -0.7, 1.9),
    );
    let r = p.rotation.to_rotation_matrix();
    let mut a = [0f32; 12];
    for i in 0..3 {
        for j in 0..3 {
            a[4 * i + j] = r[(i, j)] as f32;
        }
        a[4 * i + 3] = p.translation.vector[i] as f32;
    }
    let q = array_to_frame(&a);
    assert!(
        q.rotation.angle_to(&p.rotation) < 1e-6,
        "{}",
        q.rotation.angle_to(&p.rotation)
    );
    assert!((q.translation.vector - p.translation.vector).norm() < 1e-6);
    // [F; M] → Fx, Fy, Fz, Tz, Ty, Tx (facts §B) and back.
    let w = Vector6::new(1.0, 2.0, 3.0, 4.0, 5.0, 6.0);
    assert_eq!(wrench_to_fri1(&w), [1.0, 2.0, 3.0, 6.0, 5.0, 4.0]);
    assert_eq!(wrench_from_fri1(&wrench_to_fri1(&w)), w);
}

fn params(text: &str) -> taskframe_core::params::PluginParams {
    taskframe_core::params::PluginParams {
        table_path: vec!["robot".into()],
        source: Some(taskframe_core::params::RecipeSource::new("r.toml", text)),
        table: toml::Table::new(),
    }
}

#[test]
fn fri1_is_selected_by_sdk_fri1_in_the_recipe() {
    use taskframe_core::registry::Registry;
    // A free port for the client (the boxed backend does not tell its own).
    let port = UdpSocket::bind("127.0.0.1:0")
        .unwrap()
        .local_addr()
        .unwrap()
        .port();
    let text = format!(
        "[robot]\nplugin = \"kuka-fri\"\nsdk = \"fri1\"\nbind = \"127.0.0.1\"\nport = {port}\n"
    );
    let mut robot = Registry::<dyn RobotBackend>::get()
        .build("kuka-fri", &params(&text), &BuildContext::default())
        .unwrap();
    let emu = Fri1Emulator::spawn(
        Fri1EmulatorParams {
            client: format!("127.0.0.1:{port}"),
            bind: "127.0.0.1:0".into(),
            pacing: Pacing::Lockstep,
            answer_timeout_ms: 200,
            ..Fri1EmulatorParams::default()
        },
        sim(LwrParams::default()),
    )
    .unwrap();
    let mut s = RobotState::default();
    robot.start(&mut s).unwrap();
    assert!(s.flags.contains(StateFlags::COMMANDING));
    let p0 = s.pose;
    let cmd = impedance(p0, 1000.0, Vector6::new(0.0, 0.0, 5.0, 0.0, 0.0, 0.0));
    for _ in 0..1500 {
        robot.cycle(&cmd, &mut s).unwrap();
    }
    let dz = s.pose.translation.z - p0.translation.z;
    assert!((dz - 0.005).abs() < 0.0005, "z offset {dz} m");
    robot.stop().unwrap();
    let r = emu.stop();
    assert!(r.error.is_none(), "{:?}", r.error);
    assert_eq!(r.drops_to_monitor, 0);
    // Parameter errors name the file, line and key.
    let e = Fri1Client::from_params(&params(
        "[robot]\nplugin = \"kuka-fri\"\nsdk = \"fri1\"\ntool = \"hammer\"\n",
    ))
    .err()
    .unwrap();
    assert_eq!(e.problems[0].location.line, Some(4), "{e}");
    assert!(
        e.to_string().contains("r.toml") && e.to_string().contains("tool"),
        "{e}"
    );
    let e = Fri1Client::from_params(&params(
        "[robot]\nplugin = \"kuka-fri\"\nsdk = \"fri1\"\nmax_force_n = -1\n",
    ))
    .err()
    .unwrap();
    assert!(e.to_string().contains("max_force_n"), "{e}");
}

#[test]
fn fri1_emulator_drops_to_monitor_on_silence_and_recommands() {
    let mut client = Fri1Client::new(Fri1Params {
        bind: "127.0.0.1".into(),
        port: 0,
        ..Fri1Params::default()
    })
    .unwrap();
    let addr = client.bind().unwrap();
    let emu = Fri1Emulator::spawn(
        Fri1EmulatorParams {
            client: addr.to_string(),
            bind: "127.0.0.1:0".into(),
            pacing: Pacing::Lockstep,
            answer_timeout_ms: 20,
            ..Fri1EmulatorParams::default()
        },
        sim(LwrParams::default()),
    )
    .unwrap();
    let mut s = RobotState::default();
    client.start(&mut s).unwrap();
    let p0 = s.pose;
    let cmd = impedance(p0, 2000.0, Vector6::zeros());
    for _ in 0..200 {
        client.cycle(&cmd, &mut s).unwrap();
    }
    // Silence: ~75 unanswered measurements (20 ms each); the answer rate
    // over the 100-measurement window falls below 0.6 → MON.
    std::thread::sleep(std::time::Duration::from_millis(1500));
    let (mut saw_monitor, mut back_at) = (false, None);
    for k in 0..1000 {
        client.cycle(&cmd, &mut s).unwrap();
        if s.flags.contains(StateFlags::HOLDING) {
            saw_monitor = true;
        } else if saw_monitor && back_at.is_none() {
            back_at = Some(k);
        }
    }
    assert!(saw_monitor);
    assert!(back_at.is_some(), "never back in command mode");
    assert!(s.flags.contains(StateFlags::COMMANDING));
    assert!(client.counters().stale > 0);
    assert!((s.pose.translation.vector - p0.translation.vector).norm() < 1e-3);
    let r = emu.stop();
    assert!(r.error.is_none(), "{:?}", r.error);
    assert_eq!(r.drops_to_monitor, 1);
    let states: Vec<u16> = r.transitions.iter().map(|t| t.1).collect();
    assert_eq!(states, vec![STATE_CMD, 1, STATE_CMD]);
    eprintln!(
        "FRI 1.x silence: back in CMD after {} cycles, stale skipped {}, transitions {:?}",
        back_at.unwrap(),
        client.counters().stale,
        r.transitions
    );
}
