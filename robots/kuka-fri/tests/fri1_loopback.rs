//! Loopback end to end for FRI 1.x (LWR 4+): the FRI 1.x client against the
//! FRI 1.x controller emulator (lockstep pacing, ephemeral ports, bounded
//! socket timeouts).

use std::net::UdpSocket;

use nalgebra::{Isometry3, Vector3, Vector6};
use taskframe_core::plugin::BuildContext;
use taskframe_core::robot::{
    CommandFlags, RobotBackend, RobotCommand, RobotError, RobotState, StateFlags,
};
use taskframe_robot_kuka_fri::fri1::{Command, CMD_SIZE, MSR_SIZE};
use taskframe_robot_kuka_fri::fri1_client::{Fri1Client, Fri1Params, STATE_CMD};
use taskframe_robot_kuka_fri_emulator::emulator::Pacing;
use taskframe_robot_kuka_fri_emulator::fri1_emulator::{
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
    assert_eq!(r.drops_to_monitoring, 0);
    assert_eq!(r.invalid_commands, 0);
    assert_eq!(r.bad_answers, 0);
    assert!(r.commanding_cycles >= 1500, "{}", r.commanding_cycles);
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
    assert_eq!(r.drops_to_monitoring, 0);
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
    assert_eq!(r.drops_to_monitoring, 0);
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
    // Refused: the client holds (the pose measured at the first refusal),
    // the robot stays, the session stays in CMD.
    assert!((s.pose.translation.vector - p0.translation.vector).norm() < 1e-3);
    assert!(s.flags.contains(StateFlags::HOLDING));
    assert!(!s.flags.contains(StateFlags::COMMANDING));
    assert_eq!(c.measurement().state, STATE_CMD);
    assert_eq!(c.counters().mirrored, 300);
    assert_eq!(c.counters().refused, 300);
    assert_eq!(c.counters().holds, 1);
    // A fitting command releases the hold.
    let ok = impedance(p0, 2000.0, Vector6::zeros());
    c.cycle(&ok, &mut s).unwrap();
    c.cycle(&ok, &mut s).unwrap();
    assert!(s.flags.contains(StateFlags::COMMANDING));
    let r = emu.stop();
    assert_eq!(r.invalid_commands, 0);
    assert_eq!(r.drops_to_monitoring, 0);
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
    assert_eq!(r.drops_to_monitoring, 0);
}

#[test]
fn fri1_joint_impedance_carries_a_cartesian_law_as_torque_overlay() {
    // Joint impedance mode (zero joint stiffness in sim-lwr): the client
    // sends jntPos = measured q and addJntTrq = Jᵀ (W + W_imp), as the
    // Sunrise torque overlay. 5 N against K = 1000 N/m: 5 mm.
    let (mut c, emu) = setup(Fri1Control::JntImp);
    let mut s = RobotState::default();
    c.start(&mut s).unwrap();
    let p0 = s.pose;
    let cmd = impedance(p0, 1000.0, Vector6::new(0.0, 0.0, 5.0, 0.0, 0.0, 0.0));
    for _ in 0..1500 {
        c.cycle(&cmd, &mut s).unwrap();
    }
    let d = s.pose.translation.vector - p0.translation.vector;
    assert!((d.z - 0.005).abs() < 0.0005, "z offset {} m", d.z);
    assert!(d.x.abs() < 0.0005 && d.y.abs() < 0.0005, "{d:?}");
    let r = emu.stop();
    assert!(r.error.is_none(), "{:?}", r.error);
    assert_eq!((r.drops_to_monitoring, r.invalid_commands), (0, 0));
    // A torque command in Cartesian impedance mode is refused (held).
    let (mut c, emu) = setup(Fri1Control::CartImp);
    c.start(&mut s).unwrap();
    let mut t = RobotCommand {
        flags: CommandFlags::JOINT_TORQUE,
        ..RobotCommand::default()
    };
    t.tau[1] = 2.0;
    assert!(
        matches!(c.cycle(&t, &mut s), Err(RobotError::InvalidCommand(m)) if m.contains("joint impedance"))
    );
    assert!(s.flags.contains(StateFlags::HOLDING));
    drop(emu);
}

#[test]
fn fri1_joint_impedance_hold_commands_its_own_stiffness() {
    // The `taskframe run` path: joint impedance with zero joint stiffness,
    // the Cartesian law as torque overlay. A push sets the arm moving; a
    // HOLD then commands the anchor with the hold joint stiffness and
    // damping (JNTSTIFF/JNTDAMP): the arm comes back to where the hold
    // began and stays there. (Without them it would coast on, limp.)
    let (mut c, emu) = setup(Fri1Control::JntImp);
    let mut s = RobotState::default();
    c.start(&mut s).unwrap();
    let p0 = s.pose;
    let push = impedance(p0, 500.0, Vector6::new(0.0, 0.0, 10.0, 0.0, 0.0, 0.0));
    for _ in 0..80 {
        c.cycle(&push, &mut s).unwrap();
    }
    let moving = s.qd.norm();
    assert!(
        moving > 0.05,
        "the push moves the arm: |q̇| = {moving} rad/s"
    );
    let hold = RobotCommand {
        flags: CommandFlags::HOLD,
        ..RobotCommand::default()
    };
    c.cycle(&hold, &mut s).unwrap();
    let q_hold = s.q;
    for _ in 0..1500 {
        c.cycle(&hold, &mut s).unwrap();
    }
    assert!(s.flags.contains(StateFlags::HOLDING));
    let err = (s.q - q_hold).amax();
    // One cycle of motion between the hold's anchor and q_hold.
    assert!(err < 2e-3, "held {err} rad from the hold's start");
    assert!(s.qd.norm() < 1e-3, "at rest: |q̇| = {}", s.qd.norm());
    let r = emu.stop();
    assert!(r.error.is_none(), "{:?}", r.error);
    assert_eq!((r.drops_to_monitoring, r.invalid_commands), (0, 0), "{r:?}");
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
    assert_eq!(r.drops_to_monitoring, 0);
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
    assert_eq!(r.drops_to_monitoring, 1);
    let states: Vec<u16> = r.transitions.iter().map(|t| t.1).collect();
    assert_eq!(states, vec![STATE_CMD, 1, STATE_CMD]);
    eprintln!(
        "FRI 1.x silence: back in CMD after {} cycles, stale skipped {}, transitions {:?}",
        back_at.unwrap(),
        client.counters().stale,
        r.transitions
    );
}

// ---------------------------------------------------------------------
// Safe hold. A hand-written FRI 1.x "controller": a UDP socket that sends
// valid measurements (the `fri1` codec) in command mode, waits for each
// answer (lockstep) and can pause, skip sequence numbers, or go silent.

mod krc {
    use std::net::{SocketAddr, UdpSocket};
    use std::time::Duration;

    use taskframe_robot_kuka_fri::fri1::{Command, Header, Measurement, MSR_ID, MSR_SIZE};
    use taskframe_robot_kuka_fri::fri1_client::{CONTROL_CART_IMP, STATE_CMD};

    /// Joint positions of the hand-written controller (a pose away from
    /// singularities).
    pub const Q: [f32; 7] = [0.1, -0.5, 0.2, 1.4, -0.1, -1.0, 0.3];

    /// The measurement with sendSeqCount `seq` (timestamp seq ms): command
    /// mode, quality PERFECT, Cartesian impedance, 1 ms; msrCartPos x =
    /// 0.5 + 1e-5·seq.
    pub fn measurement(seq: u16, refl: u16) -> Measurement {
        let mut m = Measurement {
            header: Header {
                send_seq_count: seq,
                refl_seq_count: refl,
                packet_size: MSR_SIZE as u16,
                datagram_id: MSR_ID,
            },
            timestamp: seq as f32 * 1e-3,
            state: STATE_CMD,
            quality: 3,
            desired_msr_sample_time: 1e-3,
            desired_cmd_sample_time: 1e-3,
            robot_state: [0x7f, CONTROL_CART_IMP, 0, 0],
            msr_jnt_pos: Q,
            cmd_jnt_pos: Q,
            ..Measurement::default()
        };
        // Joint 1 creeps by 1e-5 rad per measurement (an anchor tells
        // which measurement it came from).
        m.msr_jnt_pos[0] += 1e-5 * seq as f32;
        m.msr_cart_pos = [
            1.0,
            0.0,
            0.0,
            0.5 + 1e-5 * seq as f32,
            0.0,
            1.0,
            0.0,
            0.0,
            0.0,
            0.0,
            1.0,
            0.3,
        ];
        m
    }

    pub fn datagram(seq: u16) -> [u8; MSR_SIZE] {
        let mut out = [0u8; MSR_SIZE];
        measurement(seq, 0).encode(&mut out);
        out
    }

    /// What the controller does in one step.
    #[derive(Clone, Copy)]
    pub enum Step {
        /// Send the measurement with this sendSeqCount and wait (≤ 200 ms)
        /// for its answer.
        Send(u16),
        /// Send nothing for this long.
        Pause(Duration),
    }

    /// Runs `steps` against the client at `client`; returns every answer
    /// (with the sendSeqCount of the measurement it answered).
    pub fn spawn(client: SocketAddr, steps: Vec<Step>) -> std::thread::JoinHandle<Vec<Command>> {
        let sock = UdpSocket::bind("127.0.0.1:0").unwrap();
        sock.set_read_timeout(Some(Duration::from_millis(200)))
            .unwrap();
        std::thread::spawn(move || {
            let mut answers = Vec::new();
            let mut refl = 0u16;
            let mut buf = [0u8; 2048];
            for st in steps {
                match st {
                    Step::Pause(d) => std::thread::sleep(d),
                    Step::Send(seq) => {
                        let mut out = [0u8; MSR_SIZE];
                        measurement(seq, refl).encode(&mut out);
                        sock.send_to(&out, client).unwrap();
                        while let Ok((n, _)) = sock.recv_from(&mut buf) {
                            if let Ok(c) = Command::decode(&buf[..n]) {
                                refl = c.header.send_seq_count;
                                let done = c.header.refl_seq_count == seq;
                                answers.push(c);
                                if done {
                                    break;
                                }
                            }
                        }
                    }
                }
            }
            answers
        })
    }

    /// `before` measurements, a pause of `pause_cycles` ms in which that
    /// many measurements are not sent, then `after` measurements.
    pub fn with_outage(before: u16, pause_cycles: u16, after: u16) -> Vec<Step> {
        let mut v: Vec<Step> = (0..before).map(Step::Send).collect();
        v.push(Step::Pause(Duration::from_millis(pause_cycles as u64)));
        v.extend((before + pause_cycles..before + pause_cycles + after).map(Step::Send));
        v
    }
}

use taskframe_core::robot::RobotEventKind;
use taskframe_robot_kuka_fri::client::OutagePolicy;
use taskframe_robot_kuka_fri::fri1::{FLAG_CARTPOS, FLAG_CARTSTIFF, FLAG_TCPFT};
use taskframe_robot_kuka_fri::fri1_client::{HOLD_DAMPING, HOLD_STIFFNESS};

fn hand_client(policy: OutagePolicy) -> Fri1Client {
    let mut c = Fri1Client::new(Fri1Params {
        bind: "127.0.0.1".into(),
        port: 0,
        receive_timeout_ms: 20,
        connection_timeout_ms: 2000,
        connect_timeout_s: 5.0,
        max_missed: 10,
        on_outage: policy,
        recover_cycles: 50,
        ..Fri1Params::default()
    })
    .unwrap();
    c.bind().unwrap();
    c
}

struct OutageRun {
    flags: Vec<StateFlags>,
    events: Vec<RobotEventKind>,
    answers: Vec<Command>,
    counters: taskframe_robot_kuka_fri::fri1_client::Fri1Counters,
}

/// 300 measurements, a 100 ms pause (100 measurements not sent), 300 more;
/// the client commands a pose 1 cm away with a 5 N push.
fn hand_outage(policy: OutagePolicy) -> OutageRun {
    let mut c = hand_client(policy);
    let krc = krc::spawn(c.bind().unwrap(), krc::with_outage(300, 100, 300));
    let mut s = RobotState::default();
    c.start(&mut s).unwrap();
    let mut pd = s.pose;
    pd.translation.vector.x += 0.01;
    let cmd = impedance(pd, 1000.0, Vector6::new(0.0, 0.0, 5.0, 0.0, 0.0, 0.0));
    let (mut flags, mut events) = (Vec::new(), Vec::new());
    for _ in 0..599 {
        c.cycle(&cmd, &mut s).unwrap();
        flags.push(s.flags);
        while let Some(e) = c.poll_event() {
            events.push(e.kind);
        }
        assert!(s.time.is_finite());
    }
    let counters = c.counters();
    c.stop().unwrap();
    OutageRun {
        flags,
        events,
        answers: krc.join().unwrap(),
        counters,
    }
}

/// `a` is the hold anchored at measurement `seq`: its joint positions, the
/// client model's frame for them, zero force, the hold impedance.
fn is_hold_of(a: &Command, seq: u16) -> bool {
    let anchor = krc::measurement(seq, 0);
    let mut model = Fri1Client::new(Fri1Params::default()).unwrap();
    assert!(model.handle_datagram(&krc::datagram(seq), "127.0.0.1:1".parse().unwrap()));
    let frame = taskframe_robot_kuka_fri::fri1_client::frame_to_array(&model.state().pose);
    a.cmd_flags & (FLAG_CARTPOS | FLAG_CARTSTIFF | FLAG_TCPFT)
        == FLAG_CARTPOS | FLAG_CARTSTIFF | FLAG_TCPFT
        && a.cart_pos == frame
        && a.jnt_pos == anchor.msr_jnt_pos
        && a.add_tcp_ft == [0.0; 6]
        && a.cart_stiffness == HOLD_STIFFNESS
        && a.cart_damping == [HOLD_DAMPING; 6]
}

#[test]
fn fri1_outage_of_100_ms_holds_then_recovers() {
    let r = hand_outage(OutagePolicy::Recover);
    // flags[i] is the state of measurement i + 1 (start read measurement
    // 0); the outage is between measurement 299 and 400.
    assert!(r.flags[..299]
        .iter()
        .all(|f| f.contains(StateFlags::COMMANDING)));
    // The first state after the outage holds.
    assert!(
        r.flags[299].contains(StateFlags::HOLDING),
        "{:?}",
        r.flags[299]
    );
    assert!(!r.flags[299].contains(StateFlags::COMMANDING));
    assert!(r.events.contains(&RobotEventKind::HoldEngaged));
    assert!(r
        .events
        .iter()
        .any(|e| matches!(e, RobotEventKind::MissedCycles { count } if *count >= 10)));
    // 100 measurements missing: counted once (the periods elapsed while
    // waiting, reconciled with the sequence gap; more if the pause
    // overran on a loaded machine — those cycles were late too).
    assert!(
        r.counters.missed >= 100 && r.counters.missed < 1000,
        "{:?}",
        r.counters
    );
    assert_eq!(r.counters.holds, 1);
    // Recovers after recover_cycles = 50 good cycles in CMD (400 came
    // after a gap, 401–450 are good).
    let resumed = r.flags[299..]
        .iter()
        .position(|f| f.contains(StateFlags::COMMANDING))
        .expect("commanding resumes");
    assert_eq!(resumed, 50, "resumed {resumed} cycles after the outage");
    assert!(r.flags[349..]
        .iter()
        .all(|f| f.contains(StateFlags::COMMANDING)));
    assert_eq!(
        r.events
            .iter()
            .filter(|e| **e == RobotEventKind::CommandingStarted)
            .count(),
        2,
        "{:?}",
        r.events
    );
    assert!(!r.flags.iter().any(|f| f.contains(StateFlags::FAULT)));
    // The answers: commanded before (the 1 cm set point, 5 N), the hold
    // of the last measurement before the outage (299) with zero force
    // after it, commanded again after the recovery.
    let a = &r.answers;
    let i_after = a
        .iter()
        .position(|c| c.header.refl_seq_count == 400)
        .unwrap();
    assert_eq!(a[i_after - 1].header.refl_seq_count, 299);
    assert_eq!(a[i_after - 1].add_tcp_ft[2], 5.0);
    for c in &a[i_after..i_after + 50] {
        assert!(is_hold_of(c, 299), "{c:?}");
    }
    assert_eq!(a[i_after + 50].header.refl_seq_count, 450);
    assert_eq!(a[i_after + 50].add_tcp_ft[2], 5.0);
    assert!(a.iter().all(command_is_finite));
}

#[test]
fn fri1_outage_of_100_ms_holds_and_stops_with_a_fault() {
    let r = hand_outage(OutagePolicy::Stop);
    assert!(r.flags[..299]
        .iter()
        .all(|f| !f.contains(StateFlags::HOLDING)));
    assert!(r.flags[299..]
        .iter()
        .all(|f| f.contains(StateFlags::HOLDING)
            && f.contains(StateFlags::FAULT)
            && !f.contains(StateFlags::COMMANDING)));
    assert!(r.events.contains(&RobotEventKind::Fault));
    assert_eq!(r.counters.holds, 1);
    let i_after = r
        .answers
        .iter()
        .position(|c| c.header.refl_seq_count == 400)
        .unwrap();
    for c in &r.answers[i_after..] {
        assert!(is_hold_of(c, 299), "{c:?}");
    }
}

#[test]
fn fri1_short_gaps_below_max_missed_do_not_hold() {
    // 9 lost measurements at once (max_missed 10), then every 10th lost.
    let mut c = hand_client(OutagePolicy::Stop);
    let mut steps: Vec<krc::Step> = (0..100).map(krc::Step::Send).collect();
    steps.extend((109..200).map(krc::Step::Send));
    steps.extend((200..600).filter(|k| k % 10 != 0).map(krc::Step::Send));
    let n = steps.len();
    let krc = krc::spawn(c.bind().unwrap(), steps);
    let mut s = RobotState::default();
    c.start(&mut s).unwrap();
    let cmd = impedance(s.pose, 1000.0, Vector6::zeros());
    for _ in 0..n - 1 {
        c.cycle(&cmd, &mut s).unwrap();
        assert!(
            s.flags.contains(StateFlags::COMMANDING),
            "{:?}",
            c.counters()
        );
    }
    let k = c.counters();
    c.stop().unwrap();
    krc.join().unwrap();
    assert_eq!(k.holds, 0);
    assert_eq!(k.missed, 9 + 40, "{k:?}");
    // Time counts the controller's cycles: measurement 599 is 599 ms in.
    assert!((s.time - 0.599).abs() < 1e-9, "{}", s.time);
}

#[test]
fn fri1_a_dead_link_is_an_error() {
    let mut c = Fri1Client::new(Fri1Params {
        bind: "127.0.0.1".into(),
        port: 0,
        receive_timeout_ms: 20,
        connection_timeout_ms: 300,
        connect_timeout_s: 5.0,
        ..Fri1Params::default()
    })
    .unwrap();
    let krc = krc::spawn(c.bind().unwrap(), (0..50).map(krc::Step::Send).collect());
    let mut s = RobotState::default();
    c.start(&mut s).unwrap();
    let cmd = impedance(s.pose, 1000.0, Vector6::zeros());
    let mut err = None;
    for _ in 0..100 {
        if let Err(e) = c.cycle(&cmd, &mut s) {
            err = Some(e);
            break;
        }
    }
    krc.join().unwrap();
    match err {
        Some(RobotError::Connection(m)) => assert!(m.contains("connection_timeout_ms"), "{m}"),
        other => panic!("{other:?}"),
    }
    // Before failing it held (max_missed 10 at 1 ms).
    assert_eq!(c.counters().holds, 1);
}

fn command_is_finite(c: &Command) -> bool {
    let f = |a: &[f32]| a.iter().all(|x| x.is_finite());
    f(&c.jnt_pos)
        && f(&c.cart_pos)
        && f(&c.add_jnt_trq)
        && f(&c.add_tcp_ft)
        && f(&c.jnt_stiffness)
        && f(&c.jnt_damping)
        && f(&c.cart_stiffness)
        && f(&c.cart_damping)
}

/// In both command strategies: Cartesian impedance, and joint impedance
/// (the `taskframe run` path: the torque overlay through the client model,
/// and the hold with JNTSTIFF/JNTDAMP).
#[test]
fn fri1_cycle_allocates_nothing_and_never_sends_nan() {
    use taskframe_robot_kuka_fri::fri1_client::{CONTROL_CART_IMP, CONTROL_JNT_IMP};
    for control in [CONTROL_CART_IMP, CONTROL_JNT_IMP] {
        cycle_allocates_nothing(control);
    }
}

fn cycle_allocates_nothing(control: u16) {
    use std::net::SocketAddr;
    let from: SocketAddr = "127.0.0.1:1".parse().unwrap();
    let mut c = Fri1Client::new(Fri1Params::default()).unwrap();
    // 1200 measurements with two gaps of 20 (holds, then recoveries) and
    // a non-finite command every 100th cycle.
    let seqs: Vec<u16> = (0..1300u16)
        .filter(|k| !(400..420).contains(k) && !(800..820).contains(k))
        .collect();
    let grams: Vec<_> = seqs
        .iter()
        .map(|&k| {
            let mut m = krc::measurement(k, 0);
            m.robot_state[1] = control;
            let mut out = [0u8; MSR_SIZE];
            m.encode(&mut out);
            out
        })
        .collect();
    let mut nan = impedance(Isometry3::identity(), 1000.0, Vector6::zeros());
    nan.wrench[2] = f64::NAN;
    for g in &grams[..200] {
        assert!(c.handle_datagram(g, from));
        let cmd = impedance(
            c.state().pose,
            1000.0,
            Vector6::new(0.0, 0.0, 5.0, 0.0, 0.0, 0.0),
        );
        c.encode_reply(&cmd);
    }
    let mut all_finite = true;
    let info = allocation_counter::measure(|| {
        for (i, g) in grams[200..].iter().enumerate() {
            assert!(c.handle_datagram(g, from));
            let cmd = if i % 100 == 7 {
                nan
            } else {
                impedance(
                    c.state().pose,
                    1000.0,
                    Vector6::new(0.0, 0.0, 5.0, 0.0, 0.0, 0.0),
                )
            };
            let out = c.encode_reply(&cmd);
            let back = Command::decode(out).unwrap();
            all_finite &= command_is_finite(&back);
            while c.poll_event().is_some() {}
        }
    });
    assert_eq!(info.count_total, 0);
    assert!(all_finite);
    let k = c.counters();
    // Both gaps held (the outage hold and the refusals' holds), 40 missed.
    assert_eq!(k.missed, 40, "{k:?}");
    assert!(k.holds >= 2, "{k:?}");
    assert_eq!(k.refused, 11, "{k:?}");
}

/// Facts §B: the remote mirrors with drives off, also in command mode;
/// a mirror whose sum overflows f32 sends the measured q (never ±inf).
#[test]
fn fri1_drives_off_is_answered_with_the_mirror() {
    use std::net::SocketAddr;
    use taskframe_robot_kuka_fri::fri1::{FLAG_CARTPOS, FLAG_JNTPOS};
    let from: SocketAddr = "127.0.0.1:1".parse().unwrap();
    let mut c = Fri1Client::new(Fri1Params::default()).unwrap();
    let mut out = [0u8; MSR_SIZE];
    let cmd = impedance(Isometry3::identity(), 1000.0, Vector6::zeros());
    let mut send = |c: &mut Fri1Client, seq: u16, power: u16, offset: f32| {
        // Two consecutive measurements make a state change count.
        for s in [seq, seq + 1] {
            let mut m = krc::measurement(s, 0);
            m.robot_state[0] = power;
            m.cmd_jnt_pos_fri_offset = [offset; 7];
            if offset != 0.0 {
                m.cmd_jnt_pos = [3e38; 7];
            }
            m.encode(&mut out);
            assert!(c.handle_datagram(&out, from));
        }
        Command::decode(c.encode_reply(&cmd)).unwrap()
    };
    let on = send(&mut c, 1, 0x7f, 0.0);
    assert_ne!(
        on.cmd_flags,
        FLAG_JNTPOS | FLAG_CARTPOS,
        "drives on: commanded"
    );
    let off = send(&mut c, 3, 0x00, 0.0);
    assert_eq!(
        off.cmd_flags,
        FLAG_JNTPOS | FLAG_CARTPOS,
        "drives off: mirror"
    );
    assert_eq!(off.jnt_pos, krc::Q);
    let huge = send(&mut c, 5, 0x00, 3e38);
    assert!(
        huge.jnt_pos.iter().all(|q| q.is_finite()),
        "{:?}",
        huge.jnt_pos
    );
}

#[test]
fn fri1_bad_measurements_are_dropped_and_counted() {
    use std::net::SocketAddr;
    let from: SocketAddr = "127.0.0.1:1".parse().unwrap();
    let mut c = Fri1Client::new(Fri1Params::default()).unwrap();
    assert!(c.handle_datagram(&krc::datagram(1), from));
    assert!(c.handle_datagram(&krc::datagram(2), from));
    // Duplicate and reordered: not newer than the last accepted.
    assert!(!c.handle_datagram(&krc::datagram(2), from));
    assert!(c.handle_datagram(&krc::datagram(4), from));
    assert!(!c.handle_datagram(&krc::datagram(3), from));
    // NaN / infinite / out of range values, unknown state, a force with a
    // flipped exponent bit (5 N → 9.2e19 N).
    let mut out = [0u8; MSR_SIZE];
    for k in 0..5 {
        let mut m = krc::measurement(5, 0);
        match k {
            0 => m.msr_jnt_pos[3] = f32::NAN,
            1 => m.msr_cart_pos[3] = f32::INFINITY,
            2 => m.msr_jnt_pos[0] = 11.0,
            3 => m.est_ext_tcp_ft[2] = f32::from_bits(5.0f32.to_bits() ^ (1 << 29)),
            _ => m.state = 7,
        }
        m.encode(&mut out);
        assert!(!c.handle_datagram(&out, from));
    }
    assert!(c.handle_datagram(&krc::datagram(5), from));
    let k = c.counters();
    assert_eq!((k.reordered, k.bad_content, k.received), (2, 5, 4), "{k:?}");
    // The gap 2 → 4 is one missed cycle; no hold below max_missed.
    assert_eq!((k.missed, k.holds), (1, 0), "{k:?}");
    // A counter that restarts far back is followed (resynchronised) once
    // the next measurement continues from it; the first is held back.
    assert!(!c.handle_datagram(&krc::datagram(40000), from));
    assert!(c.handle_datagram(&krc::datagram(40001), from));
    assert!(c.handle_datagram(&krc::datagram(40002), from));
    assert!(c.state().q.iter().all(|v| v.is_finite()));
    let before = c.counters();
    let t_before = c.state().time;
    // One flipped high bit makes the counter jump far back (40003 with
    // bit 15 cleared = 7235): dropped, and the sequence goes on from 40004
    // with one missed cycle, no resynchronisation, no hold.
    assert!(!c.handle_datagram(&krc::datagram(40003 & !0x8000), from));
    assert!(c.handle_datagram(&krc::datagram(40004), from));
    let k = c.counters();
    assert_eq!(k.bad_content - before.bad_content, 1, "{k:?}");
    assert_eq!(k.missed - before.missed, 1, "{k:?}");
    assert_eq!(k.holds, 0, "{k:?}");
    let dt = c.state().time - t_before;
    assert!((dt - 0.002).abs() < 1e-9, "time advanced {dt} s");
}

#[test]
fn fri1_implausible_measurements_are_dropped_without_a_checksum() {
    use std::net::SocketAddr;
    let from: SocketAddr = "127.0.0.1:1".parse().unwrap();
    let mut c = Fri1Client::new(Fri1Params::default()).unwrap();
    // The hold needs a started client: go through `start` with the
    // hand-written controller, then feed datagrams directly.
    let krc = krc::spawn(c.bind().unwrap(), vec![krc::Step::Send(0)]);
    let mut s = RobotState::default();
    c.start(&mut s).unwrap();
    krc.join().unwrap();
    let mut out = [0u8; MSR_SIZE];
    for k in 1..=5 {
        assert!(c.handle_datagram(&krc::datagram(k), from));
    }
    let base = c.counters();
    // A flipped bit in sendSeqCount: 6 + 512, timestamp of 6.
    let mut m = krc::measurement(6, 0);
    m.header.send_seq_count = 6 + 512;
    m.encode(&mut out);
    assert!(!c.handle_datagram(&out, from));
    assert!(c.handle_datagram(&krc::datagram(6), from));
    // A flipped exponent bit in a joint position (1.4 → 2.8 rad), twice
    // in a row (each dropped: not plausible against the other either).
    let mut m = krc::measurement(7, 0);
    m.msr_jnt_pos[3] *= 2.0;
    m.encode(&mut out);
    assert!(!c.handle_datagram(&out, from));
    let mut m = krc::measurement(8, 0);
    m.msr_jnt_pos[3] *= 0.5;
    m.encode(&mut out);
    assert!(!c.handle_datagram(&out, from));
    let mut m = krc::measurement(9, 0);
    m.msr_jnt_pos[3] *= 2.0;
    m.encode(&mut out);
    assert!(!c.handle_datagram(&out, from));
    assert!(c.handle_datagram(&krc::datagram(10), from));
    // A flipped bit in the state (CMD → OFF) once: still commanding.
    let mut m = krc::measurement(11, 0);
    m.state = 0;
    m.encode(&mut out);
    assert!(c.handle_datagram(&out, from));
    assert!(c.state().flags.contains(StateFlags::COMMANDING));
    for k in 12..20 {
        assert!(c.handle_datagram(&krc::datagram(k), from));
    }
    let k = c.counters();
    assert_eq!(k.bad_content - base.bad_content, 4, "{k:?}");
    // 7, 8, 9 dropped: 3 missed, below max_missed.
    assert_eq!((k.missed - base.missed, k.holds), (3, 0), "{k:?}");
    assert!(c.state().flags.contains(StateFlags::COMMANDING));
    // Two consecutive measurements in MON: the interface left CMD, hold.
    for k in 20..22 {
        let mut m = krc::measurement(k, 0);
        m.state = 1;
        m.encode(&mut out);
        assert!(c.handle_datagram(&out, from));
    }
    assert!(c.holding());
    assert_eq!(c.counters().holds, 1);
    // A controller whose timestamp does not advance: a real gap of 20 is
    // dropped once, then accepted (and counted).
    let mut c = Fri1Client::new(Fri1Params::default()).unwrap();
    for k in [1u16, 2, 23, 24] {
        let mut m = krc::measurement(k, 0);
        m.timestamp = 0.0;
        m.encode(&mut out);
        assert_eq!(c.handle_datagram(&out, from), k != 23, "{k}");
    }
    assert_eq!(c.counters().missed, 21);
}

#[test]
fn fri1_hold_parameters_are_checked_with_file_line_and_key() {
    let cases = [
        ("max_missed = 0\n", "max_missed"),
        ("on_outage = \"panic\"\n", "on_outage"),
        ("receive_multiplier = 2\n", "receive_multiplier"),
        ("receive_timeout_ms = 0\n", "receive_timeout_ms"),
        (
            "receive_timeout_ms = 50\nconnection_timeout_ms = 10\n",
            "connection_timeout_ms",
        ),
        ("send_period_ms = 0\n", "send_period_ms"),
        // Would panic in `start` (Duration overflow) if accepted.
        ("connect_timeout_s = 1e20\n", "connect_timeout_s"),
        (
            "send_period_ms = 5\nreceive_timeout_ms = 2\n",
            "receive_timeout_ms",
        ),
    ];
    for (keys, word) in cases {
        let text = format!("[robot]\nplugin = \"kuka-fri\"\nsdk = \"fri1\"\n{keys}");
        let e = Fri1Client::from_params(&params(&text)).err().expect(keys);
        let line = 4 + keys.lines().position(|l| l.starts_with(word)).unwrap();
        assert_eq!(e.problems[0].location.line, Some(line), "{keys}: {e}");
        let msg = e.to_string();
        assert!(
            msg.contains("r.toml") && msg.contains(word),
            "{keys}: {msg}"
        );
    }
    let ok = Fri1Client::from_params(&params(
        "[robot]\nplugin = \"kuka-fri\"\nsdk = \"fri1\"\nmax_missed = 3\non_outage = \"stop\"\nrecover_cycles = 7\nconnection_timeout_ms = 900\n",
    ))
    .unwrap();
    let p = ok.params();
    assert_eq!(
        (
            p.max_missed,
            p.on_outage,
            p.recover_cycles,
            p.connection_timeout_ms
        ),
        (3, OutagePolicy::Stop, 7, 900)
    );
    // Without `port` the FRI 1.x client uses the KRC2lr port (facts §B),
    // with it the recipe's.
    assert_eq!(p.port, 49938);
    let ported = Fri1Client::from_params(&params(
        "[robot]\nplugin = \"kuka-fri\"\nsdk = \"fri1\"\nport = 30211\n",
    ))
    .unwrap();
    assert_eq!(ported.params().port, 30211);
}

// ---------------------------------------------------------------------
// Safe hold against the FRI 1.x emulator with injected faults (lockstep:
// a lost measurement costs no time, the simulation still advances one
// period).

use taskframe_robot_kuka_fri_emulator::faults::FaultParams;

fn setup_faults(faults: FaultParams, policy: OutagePolicy) -> (Fri1Client, Fri1EmulatorHandle) {
    let mut client = Fri1Client::new(Fri1Params {
        bind: "127.0.0.1".into(),
        port: 0,
        receive_timeout_ms: 500,
        connection_timeout_ms: 5000,
        connect_timeout_s: 20.0,
        max_missed: 10,
        on_outage: policy,
        recover_cycles: 50,
        ..Fri1Params::default()
    })
    .unwrap();
    let addr = client.bind().unwrap();
    let emu = Fri1Emulator::spawn(
        Fri1EmulatorParams {
            client: addr.to_string(),
            bind: "127.0.0.1:0".into(),
            pacing: Pacing::Lockstep,
            answer_timeout_ms: 200,
            faults,
            ..Fri1EmulatorParams::default()
        },
        sim(LwrParams::default()),
    )
    .unwrap();
    (client, emu)
}

struct EmuOutage {
    states: Vec<RobotState>,
    events: Vec<RobotEventKind>,
    p0: Isometry3<f64>,
    counters: taskframe_robot_kuka_fri::fri1_client::Fri1Counters,
    report: taskframe_robot_kuka_fri_emulator::fri1_emulator::Fri1EmulatorReport,
}

/// A 5 N push against K = 1000 N/m (5 mm), then 100 measurements lost
/// (100 ms) from emulator cycle 700.
fn emulated_outage(policy: OutagePolicy) -> EmuOutage {
    let faults = FaultParams {
        outage_start_cycle: Some(700),
        outage_cycles: 100,
        ..FaultParams::default()
    };
    let (mut c, emu) = setup_faults(faults, policy);
    let mut s = RobotState::default();
    c.start(&mut s).unwrap();
    let p0 = s.pose;
    let cmd = impedance(p0, 1000.0, Vector6::new(0.0, 0.0, 5.0, 0.0, 0.0, 0.0));
    let (mut states, mut events) = (Vec::new(), Vec::new());
    for _ in 0..1800 {
        c.cycle(&cmd, &mut s).unwrap();
        states.push(s);
        while let Some(e) = c.poll_event() {
            events.push(e.kind);
        }
    }
    let counters = c.counters();
    c.stop().unwrap();
    let report = emu.stop();
    assert!(report.error.is_none(), "{:?}", report.error);
    assert_eq!(report.injected_losses, 100, "{report:?}");
    EmuOutage {
        states,
        events,
        p0,
        counters,
        report,
    }
}

/// Index of the first holding state and the largest distance of the pose
/// from the pose there over `range` (indices from the first hold).
fn hold_excursion(r: &EmuOutage, len: Option<usize>) -> (usize, f64) {
    let i = r
        .states
        .iter()
        .position(|s| s.flags.contains(StateFlags::HOLDING))
        .expect("the outage engages the hold");
    let end = len.map_or(r.states.len(), |n| i + n);
    let a = r.states[i].pose.translation.vector;
    let d = r.states[i..end]
        .iter()
        .map(|s| (s.pose.translation.vector - a).norm())
        .fold(0.0, f64::max);
    (i, d)
}

#[test]
fn fri1_emulated_outage_holds_then_recovers() {
    let r = emulated_outage(OutagePolicy::Recover);
    let (i, _) = hold_excursion(&r, None);
    // Before: commanding, pushed 5 mm.
    assert!(r.states[..i]
        .iter()
        .all(|s| s.flags.contains(StateFlags::COMMANDING)));
    let dz = r.states[i - 1].pose.translation.z - r.p0.translation.z;
    assert!((dz - 0.005).abs() < 0.0005, "{dz}");
    let resumed = r.states[i..]
        .iter()
        .position(|s| s.flags.contains(StateFlags::COMMANDING))
        .expect("commanding resumes");
    // During the hold (the controller in MON, then CMD again with the
    // client holding for recover_cycles) the pose stays within 1 mm,
    // although the 5 N push is gone.
    let (_, d) = hold_excursion(&r, Some(resumed));
    eprintln!(
        "FRI 1.x emulated outage: hold at state {i}, {resumed} held cycles, excursion {:.3} mm, transitions {:?}",
        d * 1e3,
        r.report.transitions
    );
    assert!(d < 1e-3, "moved {d} m during the hold");
    assert!(resumed > 50);
    assert!(r
        .events
        .iter()
        .any(|e| matches!(e, RobotEventKind::MissedCycles { count } if *count >= 100)));
    for e in [
        RobotEventKind::HoldEngaged,
        RobotEventKind::CommandingStopped,
        RobotEventKind::CommandingStarted,
    ] {
        assert!(r.events.contains(&e), "{e:?} in {:?}", r.events);
    }
    assert!(!r.states.iter().any(|s| s.flags.contains(StateFlags::FAULT)));
    assert_eq!(r.counters.holds, 1);
    assert_eq!(r.counters.missed, 100);
    assert_eq!(r.report.drops_to_monitoring, 1);
    // After the recovery the push acts again: 5 mm.
    let dz = r.states.last().unwrap().pose.translation.z - r.p0.translation.z;
    assert!((dz - 0.005).abs() < 0.0005, "{dz}");
}

#[test]
fn fri1_emulated_outage_holds_and_stops() {
    let r = emulated_outage(OutagePolicy::Stop);
    let (i, d) = hold_excursion(&r, None);
    eprintln!(
        "FRI 1.x emulated outage, stop: hold at state {i}, excursion over the remaining {} cycles {:.3} mm",
        r.states.len() - i,
        d * 1e3
    );
    assert!(r.states[i..]
        .iter()
        .all(|s| s.flags.contains(StateFlags::HOLDING)
            && s.flags.contains(StateFlags::FAULT)
            && !s.flags.contains(StateFlags::COMMANDING)));
    assert!(r.events.contains(&RobotEventKind::Fault));
    assert!(d < 1e-3, "moved {d} m while held");
    assert_eq!(r.counters.holds, 1);
    // The controller went back to CMD, the client kept holding.
    assert_eq!(r.report.transitions.last().unwrap().1, STATE_CMD);
}

#[test]
fn fri1_five_percent_loss_completes_without_holds() {
    let faults = FaultParams {
        loss: 0.05,
        seed: 11,
        ..FaultParams::default()
    };
    let (mut c, emu) = setup_faults(faults, OutagePolicy::Stop);
    let mut s = RobotState::default();
    c.start(&mut s).unwrap();
    let p0 = s.pose;
    let c0 = c.counters();
    let cmd = impedance(p0, 1000.0, Vector6::new(0.0, 0.0, 5.0, 0.0, 0.0, 0.0));
    for _ in 0..3000 {
        c.cycle(&cmd, &mut s).unwrap();
        assert!(
            s.flags.contains(StateFlags::COMMANDING),
            "{:?}",
            c.counters()
        );
    }
    let dz = s.pose.translation.z - p0.translation.z;
    assert!((dz - 0.005).abs() < 0.0005, "{dz}");
    let k = c.counters();
    let r = emu.stop();
    assert!(r.error.is_none(), "{:?}", r.error);
    eprintln!(
        "FRI 1.x 5 % loss: {} missed of {} cycles, {} injected losses",
        k.missed - c0.missed,
        r.cycles,
        r.injected_losses
    );
    assert_eq!(k.holds, 0);
    assert!(!s.flags.contains(StateFlags::FAULT));
    assert_eq!(r.drops_to_monitoring, 0, "{r:?}");
    let m = k.missed - c0.missed;
    assert!(m > 75 && m < 250, "{m} missed");
    assert!(r.injected_losses >= m);
}

#[test]
fn fri1_five_percent_corrupt_measurements_do_not_stop_the_run() {
    // One flipped bit in 5 % of the measurements (anywhere in the 916
    // bytes; FRI 1.x has no checksum), `on_outage = "stop"`: the client
    // drops what it can detect and never leaves commanding.
    let faults = FaultParams {
        corrupt: 0.05,
        seed: 5,
        ..FaultParams::default()
    };
    let (mut c, emu) = setup_faults(faults, OutagePolicy::Stop);
    let mut s = RobotState::default();
    c.start(&mut s).unwrap();
    let p0 = s.pose;
    let cmd = impedance(p0, 1000.0, Vector6::new(0.0, 0.0, 5.0, 0.0, 0.0, 0.0));
    let mut held = 0;
    for _ in 0..3000 {
        match c.cycle(&cmd, &mut s) {
            Ok(()) => {}
            Err(e) => panic!("{e} {:?}", c.counters()),
        }
        if !s.flags.contains(StateFlags::COMMANDING) {
            held += 1;
        }
    }
    let k = c.counters();
    let r = emu.stop();
    eprintln!(
        "FRI 1.x 5 % corrupt: {:?} injected, client {k:?}, held cycles {held}, drops {}",
        r.injected, r.drops_to_monitoring
    );
    assert!(r.error.is_none(), "{:?}", r.error);
    assert_eq!(k.holds, 0, "{k:?}");
    assert_eq!(held, 0);
    let dz = s.pose.translation.z - p0.translation.z;
    assert!((dz - 0.005).abs() < 0.0005, "{dz}");
}

#[test]
fn fri1_network_cycle_allocates_nothing_through_an_outage() {
    // The whole `cycle` over UDP (receive with timeouts, skipping, state,
    // hold, encode, send) against the hand-written controller, through a
    // 100 ms pause: the counting allocator (per thread) sees nothing.
    let mut c = hand_client(OutagePolicy::Recover);
    let krc = krc::spawn(c.bind().unwrap(), krc::with_outage(300, 100, 300));
    let mut s = RobotState::default();
    c.start(&mut s).unwrap();
    let cmd = impedance(s.pose, 1000.0, Vector6::new(0.0, 0.0, 5.0, 0.0, 0.0, 0.0));
    for _ in 0..100 {
        c.cycle(&cmd, &mut s).unwrap();
    }
    let mut ok = true;
    let info = allocation_counter::measure(|| {
        for _ in 0..499 {
            ok &= c.cycle(&cmd, &mut s).is_ok();
            while c.poll_event().is_some() {}
        }
    });
    assert!(ok);
    assert_eq!(info.count_total, 0);
    assert_eq!(c.counters().holds, 1);
    assert!(s.flags.contains(StateFlags::COMMANDING));
    c.stop().unwrap();
    krc.join().unwrap();
}

#[test]
fn fri1_the_controller_closing_the_session_ends_the_run_in_order() {
    // The emulator runs 800 cycles, then sends one measurement in OFF
    // (friClose) and stops: the client's cycle ends with SessionClosed, not
    // with a lost connection.
    let mut client = Fri1Client::new(Fri1Params {
        bind: "127.0.0.1".into(),
        port: 0,
        receive_timeout_ms: 20,
        connection_timeout_ms: 300,
        connect_timeout_s: 20.0,
        ..Fri1Params::default()
    })
    .unwrap();
    let addr = client.bind().unwrap();
    let emu = Fri1Emulator::spawn(
        Fri1EmulatorParams {
            client: addr.to_string(),
            bind: "127.0.0.1:0".into(),
            pacing: Pacing::Lockstep,
            answer_timeout_ms: 200,
            control: Fri1Control::CartImp,
            max_cycles: Some(800),
            ..Fri1EmulatorParams::default()
        },
        sim(LwrParams::default()),
    )
    .unwrap();
    let mut s = RobotState::default();
    client.start(&mut s).unwrap();
    let cmd = impedance(s.pose, 1000.0, Vector6::zeros());
    let mut n = 0u32;
    let err = loop {
        match client.cycle(&cmd, &mut s) {
            Ok(()) => n += 1,
            Err(e) => break e,
        }
        assert!(n < 2000, "the run never ended");
    };
    let r = emu.join();
    assert!(r.wire.closed, "{r:?}");
    match err {
        RobotError::SessionClosed(m) => assert!(m.contains("OFF"), "{m}"),
        other => panic!("{other:?}"),
    }
    assert!(n > 500, "{n} cycles");
}
