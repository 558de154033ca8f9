//! Client handling per cycle, sans I/O: decode a full 7-joint monitoring
//! datagram and map it into the state (FK, Jacobian, M, Λ, wrench
//! estimate), run the client's Cartesian impedance law and the limits, and
//! encode the torque-overlay reply. Target: p99 < 50 µs.
//!
//!   cargo bench -p taskframe-robot-kuka-fri --bench client

use std::hint::black_box;
use std::net::SocketAddr;
use std::time::{Duration, Instant};

use criterion::{criterion_group, criterion_main, Criterion};
use nalgebra::Vector6;
use taskframe_core::robot::{CommandFlags, RobotCommand};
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

criterion_group! {
    name = benches;
    config = Criterion::default().sample_size(20).measurement_time(Duration::from_secs(3)).warm_up_time(Duration::from_secs(1));
    targets = bench
}
criterion_main!(benches);
