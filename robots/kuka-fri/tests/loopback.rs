//! Loopback end to end: the `kuka-fri` client against the controller
//! emulator (lockstep pacing, ephemeral ports, bounded socket timeouts).

use nalgebra::{Isometry3, Vector3, Vector6};
use taskframe_core::plugin::BuildContext;
use taskframe_core::robot::{
    CommandFlags, RobotBackend, RobotCommand, RobotEventKind, RobotState, StateFlags,
};
use taskframe_robot_kuka_fri::client::OutagePolicy;
use taskframe_robot_kuka_fri::proto::SessionState;
use taskframe_robot_kuka_fri::{FriClient, FriParams};
use taskframe_robot_kuka_fri_emulator::emulator::{FaultParams, Pacing};
use taskframe_robot_kuka_fri_emulator::{Emulator, EmulatorHandle, EmulatorParams};
use taskframe_robot_sim::env::Free;
use taskframe_robot_sim::lwr::{LwrParams, SimLwr};

fn setup(sdk: &str, faults: FaultParams, policy: OutagePolicy) -> (FriClient, EmulatorHandle) {
    let mut client = FriClient::new(FriParams {
        bind: "127.0.0.1".into(),
        port: 0,
        sdk: sdk.into(),
        receive_timeout_ms: 500,
        connection_timeout_ms: 5000,
        connect_timeout_s: 20.0,
        on_outage: policy,
        ..FriParams::default()
    })
    .unwrap();
    let addr = client.bind().unwrap();
    let sim = SimLwr::new(
        LwrParams {
            model: Some("iiwa14".into()),
            ..LwrParams::default()
        },
        Box::new(Free),
        &BuildContext::default(),
    )
    .unwrap();
    let emu = Emulator::spawn(
        EmulatorParams {
            joint_stiffness: [0.0; 7],
            joint_damping: [0.0; 7],
            client: addr.to_string(),
            bind: "127.0.0.1:0".into(),
            sdk: sdk.into(),
            pacing: Pacing::Lockstep,
            answer_timeout_ms: 200,
            faults,
            ..EmulatorParams::default()
        },
        sim,
    )
    .unwrap();
    (client, emu)
}

/// Cartesian impedance around `pose` plus a constant wrench.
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

fn run_hold_with_push(sdk: &str) {
    let (mut c, emu) = setup(sdk, FaultParams::default(), OutagePolicy::Recover);
    let mut s = RobotState::default();
    c.start(&mut s).unwrap();
    assert!(s.flags.contains(StateFlags::COMMANDING));
    assert_eq!(c.session(), SessionState::CommandingActive);
    let p0 = s.pose;
    // 5 N along z against K = 1000 N/m: static offset F/K = 5 mm.
    let cmd = impedance(p0, 1000.0, Vector6::new(0.0, 0.0, 5.0, 0.0, 0.0, 0.0));
    for _ in 0..1500 {
        c.cycle(&cmd, &mut s).unwrap();
    }
    let d = s.pose.translation.vector - p0.translation.vector;
    assert!((d.z - 0.005).abs() < 0.0005, "z offset {} m", d.z);
    assert!(d.x.abs() < 0.0005 && d.y.abs() < 0.0005, "{d:?}");
    assert!(s.twist.norm() < 1e-3);
    let r = emu.stop();
    assert!(r.error.is_none(), "{:?}", r.error);
    // The emulator's simulation agrees with the client's model.
    let fs = r.final_state.unwrap();
    assert!((fs.pose.translation.vector - s.pose.translation.vector).norm() < 1e-4);
    assert_eq!(c.counters().missed, 0);
    assert_eq!(r.drops_to_monitoring, 0);
}

#[test]
fn holds_a_pose_against_a_push_sdk115() {
    run_hold_with_push("1.15");
}

#[test]
fn holds_a_pose_against_a_push_sdk27() {
    run_hold_with_push("2.7");
}

#[test]
fn tracks_a_small_motion() {
    let (mut c, emu) = setup("1.15", FaultParams::default(), OutagePolicy::Recover);
    let mut s = RobotState::default();
    c.start(&mut s).unwrap();
    let p0 = s.pose;
    let mut max_err: f64 = 0.0;
    let mut max_x: f64 = 0.0;
    for k in 0..3000 {
        let t = k as f64 * 1e-3;
        let a = 0.02 * (2.0 * std::f64::consts::PI * 0.5 * t).sin();
        let mut pd = p0;
        pd.translation.vector += Vector3::new(a, 0.0, 0.0);
        let mut cmd = impedance(pd, 3000.0, Vector6::zeros());
        cmd.twist[0] = 0.02 * std::f64::consts::PI * (std::f64::consts::PI * t).cos();
        c.cycle(&cmd, &mut s).unwrap();
        if k > 200 {
            let e = (s.pose.translation.vector - pd.translation.vector).norm();
            max_err = max_err.max(e);
        }
        max_x = max_x.max(s.pose.translation.x - p0.translation.x);
    }
    assert!(max_x > 0.018, "amplitude {max_x}");
    assert!(max_err < 0.003, "tracking error {max_err}");
    drop(emu);
}

#[test]
fn completes_with_five_percent_loss() {
    let faults = FaultParams {
        loss: 0.05,
        seed: 3,
        ..FaultParams::default()
    };
    let (mut c, emu) = setup("2.7", faults, OutagePolicy::Recover);
    let mut s = RobotState::default();
    c.start(&mut s).unwrap();
    let p0 = s.pose;
    let cmd = impedance(p0, 1000.0, Vector6::new(0.0, 0.0, 5.0, 0.0, 0.0, 0.0));
    for _ in 0..2000 {
        c.cycle(&cmd, &mut s).unwrap();
        assert!(s.flags.contains(StateFlags::COMMANDING));
    }
    let d = s.pose.translation.vector - p0.translation.vector;
    assert!((d.z - 0.005).abs() < 0.0006, "z offset {}", d.z);
    let cnt = c.counters();
    let r = emu.stop();
    assert!(cnt.missed > 50 && cnt.missed < 200, "{cnt:?}");
    assert_eq!(r.drops_to_monitoring, 0, "{r:?}");
}

fn outage(policy: OutagePolicy) -> (Vec<StateFlags>, Vec<RobotEventKind>) {
    let faults = FaultParams {
        outage_start_cycle: Some(400),
        outage_cycles: 100,
        ..FaultParams::default()
    };
    let (mut c, emu) = setup("1.15", faults, policy);
    let mut s = RobotState::default();
    c.start(&mut s).unwrap();
    let cmd = impedance(s.pose, 1000.0, Vector6::zeros());
    let mut flags = Vec::new();
    let mut events = Vec::new();
    for _ in 0..1500 {
        c.cycle(&cmd, &mut s).unwrap();
        flags.push(s.flags);
        while let Some(e) = c.poll_event() {
            events.push(e.kind);
        }
    }
    let r = emu.stop();
    assert_eq!(r.drops_to_monitoring, 1, "{r:?}");
    (flags, events)
}

#[test]
fn outage_holds_then_recovers() {
    let (flags, events) = outage(OutagePolicy::Recover);
    let first_hold = flags
        .iter()
        .position(|f| f.contains(StateFlags::HOLDING))
        .expect("the outage engages the hold");
    assert!(events
        .iter()
        .any(|e| matches!(e, RobotEventKind::MissedCycles { count } if *count >= 99)));
    assert!(events.contains(&RobotEventKind::HoldEngaged));
    assert!(events.contains(&RobotEventKind::CommandingStopped));
    let resumed = flags[first_hold..]
        .iter()
        .position(|f| f.contains(StateFlags::COMMANDING) && !f.contains(StateFlags::HOLDING))
        .expect("commanding resumes");
    assert!(resumed > 50);
    assert!(!flags.iter().any(|f| f.contains(StateFlags::FAULT)));
}

#[test]
fn outage_holds_then_stops() {
    let (flags, events) = outage(OutagePolicy::Stop);
    let first_hold = flags
        .iter()
        .position(|f| f.contains(StateFlags::HOLDING))
        .expect("the outage engages the hold");
    assert!(flags[first_hold..]
        .iter()
        .all(|f| f.contains(StateFlags::HOLDING)));
    assert!(flags.last().unwrap().contains(StateFlags::FAULT));
    assert!(events.contains(&RobotEventKind::Fault));
}

/// A 100-cycle outage at realtime pacing with 20 ms receive slices: the
/// timeouts count the cycles while the client waits, and the sequence gap
/// of the first message after the outage adds only what they did not
/// count — the outage is counted once (≈ 100), not twice (≈ 200).
#[test]
fn outage_missed_cycles_counted_once() {
    let mut c = FriClient::new(FriParams {
        bind: "127.0.0.1".into(),
        port: 0,
        receive_timeout_ms: 20,
        connection_timeout_ms: 5000,
        connect_timeout_s: 20.0,
        ..FriParams::default()
    })
    .unwrap();
    let addr = c.bind().unwrap();
    let sim = SimLwr::new(
        LwrParams {
            model: Some("iiwa14".into()),
            ..LwrParams::default()
        },
        Box::new(Free),
        &BuildContext::default(),
    )
    .unwrap();
    let emu = Emulator::spawn(
        EmulatorParams {
            joint_stiffness: [0.0; 7],
            joint_damping: [0.0; 7],
            client: addr.to_string(),
            bind: "127.0.0.1:0".into(),
            pacing: Pacing::Realtime,
            faults: FaultParams {
                outage_start_cycle: Some(300),
                outage_cycles: 100,
                ..FaultParams::default()
            },
            ..EmulatorParams::default()
        },
        sim,
    )
    .unwrap();
    let mut s = RobotState::default();
    c.start(&mut s).unwrap();
    let cmd = impedance(s.pose, 1000.0, Vector6::zeros());
    let before = c.counters().missed;
    let mut timeouts_seen = false;
    let mut missed_events = Vec::new();
    // Run until the outage has ended and 50 cycles after it, not for a fixed
    // count: on a loaded machine the 300 cycles before the outage and its
    // 100 can take more client cycles than planned (a fixed 400 failed in a
    // clean-clone CI run with the end event not yet seen). Capped so that a
    // client that never sees the outage still fails, not hangs.
    let mut after_end = 0;
    for _ in 0..5000 {
        c.cycle(&cmd, &mut s).unwrap();
        timeouts_seen |= s.flags.contains(StateFlags::HOLDING);
        while let Some(e) = c.poll_event() {
            if let RobotEventKind::MissedCycles { count } = e.kind {
                missed_events.push(count);
            }
        }
        if missed_events.len() >= 2 {
            after_end += 1;
            if after_end == 50 {
                break;
            }
        }
    }
    let missed = c.counters().missed - before;
    let r = emu.stop();
    assert!(timeouts_seen, "the outage engaged the hold");
    // One event when the run of misses engages the hold, one with its
    // length when it ends (not one per receive slice).
    assert_eq!(missed_events.len(), 2, "{missed_events:?}");
    assert!(missed_events[1] >= 100, "{missed_events:?}");
    // 100 outage cycles, plus a few late wake-ups on a loaded machine.
    assert!(
        (100..160).contains(&missed),
        "missed {missed}; injected {:?}",
        r.injected
    );
}

#[test]
fn the_controller_closing_the_session_ends_the_run() {
    // The emulator ends its run after 400 cycles with a message in IDLE:
    // the client's next cycle fails at once with that reason (not after
    // connection_timeout_ms, 5 s here) and answers nothing more.
    let mut client = FriClient::new(FriParams {
        bind: "127.0.0.1".into(),
        port: 0,
        receive_timeout_ms: 500,
        connection_timeout_ms: 5000,
        ..FriParams::default()
    })
    .unwrap();
    let addr = client.bind().unwrap();
    let emu = Emulator::spawn(
        EmulatorParams {
            client: addr.to_string(),
            bind: "127.0.0.1:0".into(),
            pacing: Pacing::Lockstep,
            answer_timeout_ms: 200,
            max_cycles: Some(400),
            ..EmulatorParams::default()
        },
        SimLwr::new(
            LwrParams {
                model: Some("iiwa14".into()),
                ..LwrParams::default()
            },
            Box::new(Free),
            &BuildContext::default(),
        )
        .unwrap(),
    )
    .unwrap();
    let mut s = RobotState::default();
    client.start(&mut s).unwrap();
    let cmd = impedance(s.pose, 1000.0, Vector6::zeros());
    let mut n = 0;
    let err = loop {
        let t = std::time::Instant::now();
        match client.cycle(&cmd, &mut s) {
            Ok(()) => n += 1,
            Err(e) => break (e, t.elapsed()),
        }
        assert!(n < 1000);
    };
    let r = emu.join();
    assert!(
        err.0.to_string().contains("closed the FRI session (IDLE)"),
        "{}",
        err.0
    );
    assert!(err.1 < std::time::Duration::from_millis(500), "{:?}", err.1);
    assert_eq!(client.session(), SessionState::Idle);
    assert_eq!(r.transitions.last(), Some(&(400, SessionState::Idle)));
    assert_eq!(n as u64 + 1, r.commanding_cycles, "{r:?}");
    assert_eq!(client.counters().sent, r.answers);
    assert_eq!(client.counters().send_failed, 0);
}

#[test]
fn models_of_the_other_controller_family_are_refused() {
    use taskframe_robot_kuka_fri::fri1_client::{Fri1Client, Fri1Params};
    let e = FriClient::new(FriParams {
        model: Some("lwr4+".into()),
        ..FriParams::default()
    })
    .err()
    .unwrap();
    assert_eq!(e.0, "model");
    assert!(
        e.1.contains("model `lwr4+` (KUKA LWR 4+)") && e.1.contains("Sunrise FRI"),
        "{}",
        e.1
    );
    let e = Fri1Client::new(Fri1Params {
        model: Some("med7".into()),
        ..Fri1Params::default()
    })
    .err()
    .unwrap();
    assert!(
        e.contains("model `med7` (KUKA LBR Med 7 R800)") && e.contains("FRI 1.x"),
        "{e}"
    );
    // The defaults: an iiwa 14 for Sunrise (its A1 torque 320 N·m), the
    // LWR 4+ for FRI 1.x (176 N·m).
    let c = FriClient::new(FriParams::default()).unwrap();
    assert_eq!(c.info().tau_max[0], 320.0);
    let c = Fri1Client::new(Fri1Params::default()).unwrap();
    assert_eq!(c.info().tau_max[0], 176.0);
    for (m, tau) in [("iiwa7", 176.0), ("med14", 320.0)] {
        let c = FriClient::new(FriParams {
            model: Some(m.into()),
            ..FriParams::default()
        })
        .unwrap();
        assert_eq!(c.info().tau_max[0], tau, "{m}");
    }
}
