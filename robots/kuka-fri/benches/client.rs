//! Client handling per cycle, sans I/O: decode a full 7-joint monitoring
//! datagram and map it into the state (FK, Jacobian, M, Λ, wrench
//! estimate), run the client's Cartesian impedance law and the limits, and
//! encode the torque-overlay reply. Target: p99 < 50 µs.
//!
//! FRI 1.x (LWR 4+): decode a 916-byte measurement, validate it, map it
//! into the state (the same model), build the command and encode the
//! 376-byte answer; in joint impedance mode (the Cartesian law and the
//! wrench as torque overlay, the `taskframe run` path) and in Cartesian
//! impedance mode (cartPos/cartStiffness/cartDamping/addTcpFT).
//!
//! Recording (`taskframe record`, monitoring only): decode the datagram,
//! map it into the state, the recorder's step (FK pose, quaternion, the
//! external-torque wrench with tool weight and bias taken out, the split
//! state machine, the sample into the writer's channel) and encode the
//! monitoring reply. Target: p99 < 50 µs.
//!
//!   cargo bench -p taskframe-robot-kuka-fri --bench client

use std::hint::black_box;
use std::net::SocketAddr;
use std::time::{Duration, Instant};

use criterion::{criterion_group, criterion_main, Criterion};
use nalgebra::Vector6;
use taskframe_core::robot::{CommandFlags, RobotCommand};
use taskframe_robot_kuka_fri::fri1::{Header, Measurement, MSR_ID, MSR_SIZE};
use taskframe_robot_kuka_fri::fri1_client::{
    frame_to_array, Fri1Client, Fri1Params, CONTROL_CART_IMP, CONTROL_JNT_IMP, STATE_CMD,
};
use taskframe_robot_kuka_fri::proto::*;
use taskframe_robot_kuka_fri::wire::{self, WireFormat};
use taskframe_robot_kuka_fri::{FriClient, FriParams};

const Q: [f64; 7] = [0.1, -0.5, 0.2, 1.4, -0.1, -1.0, 0.3];

fn datagram(format: WireFormat, seq: u32) -> Vec<u8> {
    let jv = |v: &[f64]| Some(JointValues { value: v.to_vec() });
    let t = seq as f64 * 1e-3;
    let m = FriMonitoringMessage {
        header: MessageHeader {
            message_identifier: MONITORING_ID,
            sequence_counter: seq,
            reflected_sequence_counter: seq,
        },
        robot_info: Some(RobotInfo {
            number_of_joints: Some(7),
            safety_state: Some(0),
            drive_state: vec![2; 7],
            operation_mode: Some(2),
            control_mode: Some(2),
        }),
        monitor_data: Some(MessageMonitorData {
            measured_joint_position: jv(&Q.map(|q| q + 1e-4 * (t * 3.0).sin())),
            measured_torque: jv(&[1.0; 7]),
            commanded_joint_position: jv(&Q),
            commanded_torque: jv(&[1.0; 7]),
            external_torque: jv(&[0.5, -0.2, 0.1, 0.3, 0.0, 0.1, 0.0]),
            timestamp: Some(TimeStamp {
                sec: 1000 + seq / 1000,
                nanosec: (seq % 1000) * 1_000_000,
            }),
            ..Default::default()
        }),
        connection_info: Some(ConnectionInfo {
            session_state: SessionState::CommandingActive as i32,
            quality: ConnectionQuality::Excellent as i32,
            send_period: Some(1),
            receive_multiplier: Some(1),
        }),
        ipo_data: Some(MessageIpoData {
            joint_position: jv(&Q),
            client_command_mode: Some(ClientCommandMode::Torque as i32),
            overlay_type: Some(OverlayType::Joint as i32),
            tracking_performance: Some(1.0),
            ..Default::default()
        }),
        requested_transformations: vec![],
        end_of_message_data: None,
    };
    let mut out = Vec::new();
    wire::frame(format, &m, &mut out).unwrap();
    out
}

fn client(format: WireFormat) -> FriClient {
    FriClient::new(FriParams {
        sdk: format.as_str().into(),
        ..FriParams::default()
    })
    .unwrap()
}

fn command(c: &FriClient) -> RobotCommand {
    RobotCommand {
        flags: CommandFlags::JOINT_TORQUE
            | CommandFlags::WRENCH
            | CommandFlags::CARTESIAN_IMPEDANCE,
        pose: c.state().pose,
        stiffness: Vector6::new(800.0, 800.0, 0.0, 100.0, 100.0, 100.0),
        damping_ratio: Vector6::from_element(0.7),
        wrench: Vector6::new(0.0, 0.0, 10.0, 0.0, 0.0, 0.0),
        ..RobotCommand::default()
    }
}

fn bench(cr: &mut Criterion) {
    let from: SocketAddr = "127.0.0.1:30201".parse().unwrap();
    for format in [WireFormat::Sdk115, WireFormat::Sdk27] {
        let mut c = client(format);
        let mut seq = 1u32;
        c.handle_datagram(&datagram(format, 0), from).unwrap();
        let cmd = command(&c);
        cr.bench_function(&format!("fri client cycle sdk {}", format.as_str()), |b| {
            b.iter_custom(|iters| {
                let grams: Vec<Vec<u8>> = (0..iters)
                    .map(|i| datagram(format, seq + i as u32))
                    .collect();
                seq += iters as u32;
                let t = Instant::now();
                for g in &grams {
                    assert!(c.handle_datagram(black_box(g), from).unwrap());
                    black_box(c.encode_reply(&cmd).unwrap());
                }
                t.elapsed()
            })
        });
        // Distribution per cycle (p50 / p99 / max) over 50 000 cycles.
        let n = 50_000u32;
        let grams: Vec<Vec<u8>> = (0..n).map(|i| datagram(format, seq + i)).collect();
        let mut times: Vec<Duration> = Vec::with_capacity(n as usize);
        for g in &grams {
            let t = Instant::now();
            assert!(c.handle_datagram(black_box(g), from).unwrap());
            black_box(c.encode_reply(&cmd).unwrap());
            times.push(t.elapsed());
        }
        times.sort();
        let us = |d: Duration| d.as_secs_f64() * 1e6;
        println!(
            "fri client cycle sdk {}: p50 {:.2} us, p99 {:.2} us, max {:.2} us over {n} cycles",
            format.as_str(),
            us(times[times.len() / 2]),
            us(times[times.len() * 99 / 100]),
            us(*times.last().unwrap())
        );
    }
}

/// A full FRI 1.x measurement (every field filled) with sendSeqCount
/// `seq`, in command mode with control strategy `control`.
fn fri1_datagram(seq: u16, control: u16) -> [u8; MSR_SIZE] {
    let t = seq as f64 * 1e-3;
    let q = Q.map(|q| (q + 1e-4 * (t * 3.0).sin()) as f32);
    let mut m = Measurement {
        header: Header {
            send_seq_count: seq,
            refl_seq_count: seq,
            packet_size: MSR_SIZE as u16,
            datagram_id: MSR_ID,
        },
        timestamp: t as f32,
        state: STATE_CMD,
        quality: 3,
        desired_msr_sample_time: 1e-3,
        desired_cmd_sample_time: 1e-3,
        stats: [1.0, 2e-4, 1e-5, 0.0],
        robot_state: [0x7f, control, 0, 0],
        temperature: [30.0; 7],
        msr_jnt_pos: q,
        cmd_jnt_pos: Q.map(|q| q as f32),
        msr_jnt_trq: [1.0; 7],
        est_ext_jnt_trq: [0.5, -0.2, 0.1, 0.3, 0.0, 0.1, 0.0],
        est_ext_tcp_ft: [0.0, 0.0, 10.0, 0.0, 0.0, 0.0],
        jacobian: [0.1; 42],
        mass_matrix: [0.2; 49],
        ..Measurement::default()
    };
    m.msr_cart_pos = frame_to_array(&nalgebra::Isometry3::translation(0.5, 0.0, 0.3));
    m.cmd_cart_pos = m.msr_cart_pos;
    let mut out = [0u8; MSR_SIZE];
    m.encode(&mut out);
    out
}

fn bench_fri1(cr: &mut Criterion) {
    let from: SocketAddr = "127.0.0.1:49939".parse().unwrap();
    for (name, control) in [("jnt-imp", CONTROL_JNT_IMP), ("cart-imp", CONTROL_CART_IMP)] {
        let mut c = Fri1Client::new(Fri1Params::default()).unwrap();
        assert!(c.handle_datagram(&fri1_datagram(0, control), from));
        let mut cmd = RobotCommand {
            flags: CommandFlags::WRENCH | CommandFlags::CARTESIAN_IMPEDANCE,
            pose: c.state().pose,
            stiffness: Vector6::new(800.0, 800.0, 0.0, 100.0, 100.0, 100.0),
            damping_ratio: Vector6::from_element(0.7),
            wrench: Vector6::new(0.0, 0.0, 10.0, 0.0, 0.0, 0.0),
            ..RobotCommand::default()
        };
        if control == CONTROL_JNT_IMP {
            cmd.flags = cmd.flags | CommandFlags::JOINT_TORQUE;
            cmd.tau = nalgebra::SVector::<f64, 7>::from_element(0.1);
        }
        let mut seq = 1u16;
        cr.bench_function(&format!("fri1 client cycle {name}"), |b| {
            b.iter_custom(|iters| {
                let grams: Vec<[u8; MSR_SIZE]> = (0..iters)
                    .map(|i| fri1_datagram(seq.wrapping_add(i as u16), control))
                    .collect();
                seq = seq.wrapping_add(iters as u16);
                let t = Instant::now();
                for g in &grams {
                    assert!(c.handle_datagram(black_box(g), from));
                    black_box(c.encode_reply(&cmd));
                }
                t.elapsed()
            })
        });
        // Distribution per cycle (p50 / p99 / max) over 50 000 cycles.
        let n = 50_000u32;
        let grams: Vec<[u8; MSR_SIZE]> = (0..n)
            .map(|i| fri1_datagram(seq.wrapping_add(i as u16), control))
            .collect();
        let mut times: Vec<Duration> = Vec::with_capacity(n as usize);
        for g in &grams {
            let t = Instant::now();
            assert!(c.handle_datagram(black_box(g), from));
            black_box(c.encode_reply(&cmd));
            times.push(t.elapsed());
        }
        assert_eq!(c.counters().holds, 0);
        times.sort();
        let us = |d: Duration| d.as_secs_f64() * 1e6;
        println!(
            "fri1 client cycle {name}: p50 {:.2} us, p99 {:.2} us, max {:.2} us over {n} cycles",
            us(times[times.len() / 2]),
            us(times[times.len() * 99 / 100]),
            us(*times.last().unwrap())
        );
    }
}

/// The recording cycle: the monitoring-only client and the recorder.
fn bench_record(cr: &mut Criterion) {
    use std::sync::atomic::AtomicU32;
    use taskframe_robot_kuka_fri::record::{Msg, RecordParams, Recorder};
    let from: SocketAddr = "127.0.0.1:30201".parse().unwrap();
    let format = WireFormat::Sdk115;
    let mut c = client(format);
    c.set_monitor_only(true);
    c.handle_datagram(&datagram(format, 0), from).unwrap();
    let (tx, rx) = std::sync::mpsc::sync_channel::<Msg>(1 << 16);
    // The writer: drains the channel off the measured thread.
    let stop = std::sync::Arc::new(std::sync::atomic::AtomicBool::new(false));
    let s2 = stop.clone();
    let drain = std::thread::spawn(move || {
        let mut n = 0u64;
        while !s2.load(std::sync::atomic::Ordering::Relaxed) {
            n += rx.try_iter().count() as u64;
            std::thread::sleep(Duration::from_millis(2));
        }
        n
    });
    // split = "timer" with a short trial: begins, samples and ends keep
    // coming (the datagrams' small joint motion is below the speed
    // threshold, so motion_speed 0 marks every cycle as motion).
    let p = RecordParams {
        split: taskframe_robot_kuka_fri::record::SplitMode::Timer,
        trial_s: 2.0,
        motion_speed: 0.0,
        ..RecordParams::default()
    };
    let mut rec = Recorder::new(
        p,
        "sponge",
        &taskframe_robot_kuka_fri::model::isometry([0.59, 0.0, 0.25], [0.0; 3]),
        false,
        1e-3,
        tx,
    );
    let key = AtomicU32::new(0);
    let idle = RobotCommand::default();
    let mut seq = 1u32;
    cr.bench_function("fri record cycle sdk 1.15", |b| {
        b.iter_custom(|iters| {
            let grams: Vec<Vec<u8>> = (0..iters)
                .map(|i| datagram(format, seq + i as u32))
                .collect();
            seq += iters as u32;
            let t = Instant::now();
            for g in &grams {
                assert!(c.handle_datagram(black_box(g), from).unwrap());
                black_box(rec.on_state(c.state(), &key));
                black_box(c.encode_reply(&idle).unwrap());
            }
            t.elapsed()
        })
    });
    let n = 50_000u32;
    let grams: Vec<Vec<u8>> = (0..n).map(|i| datagram(format, seq + i)).collect();
    let mut times: Vec<Duration> = Vec::with_capacity(n as usize);
    for g in &grams {
        let t = Instant::now();
        assert!(c.handle_datagram(black_box(g), from).unwrap());
        black_box(rec.on_state(c.state(), &key));
        black_box(c.encode_reply(&idle).unwrap());
        times.push(t.elapsed());
    }
    times.sort();
    let us = |d: Duration| d.as_secs_f64() * 1e6;
    println!(
        "fri record cycle sdk 1.15: p50 {:.2} us, p99 {:.2} us, max {:.2} us over {n} cycles; {} samples lost by the writer",
        us(times[times.len() / 2]),
        us(times[times.len() * 99 / 100]),
        us(*times.last().unwrap()),
        rec.overflow
    );
    stop.store(true, std::sync::atomic::Ordering::Relaxed);
    drop(rec);
    black_box(drain.join().unwrap());
}

criterion_group! {
    name = benches;
    config = Criterion::default().sample_size(20).measurement_time(Duration::from_secs(3)).warm_up_time(Duration::from_secs(1));
    targets = bench, bench_fri1, bench_record
}
criterion_main!(benches);
