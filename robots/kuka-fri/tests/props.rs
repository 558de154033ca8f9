//! Property tests: random valid messages round trip through both wire
//! formats (fresh and reused decode targets); random and mutated bytes
//! never panic a decoder.

use proptest::prelude::*;
use taskframe_robot_kuka_fri::proto::*;
use taskframe_robot_kuka_fri::wire::{self, WireFormat};

fn f() -> impl Strategy<Value = f64> {
    prop_oneof![
        -1e6..1e6f64,
        Just(0.0),
        Just(-0.0),
        Just(f64::MAX),
        Just(f64::MIN_POSITIVE)
    ]
}
fn jv() -> impl Strategy<Value = Option<JointValues>> {
    proptest::option::of(
        proptest::collection::vec(f(), 0..8).prop_map(|value| JointValues { value }),
    )
}
fn cv() -> impl Strategy<Value = Option<CartesianVector>> {
    proptest::option::of(
        proptest::collection::vec(f(), 0..7).prop_map(|element| CartesianVector { element }),
    )
}
fn ts() -> impl Strategy<Value = Option<TimeStamp>> {
    proptest::option::of(
        (any::<u32>(), 0..1_000_000_000u32).prop_map(|(sec, nanosec)| TimeStamp { sec, nanosec }),
    )
}
fn transformation() -> impl Strategy<Value = Transformation> {
    (
        "[a-zA-Z0-9_]{0,64}",
        proptest::collection::vec(f(), 0..13),
        ts(),
    )
        .prop_map(|(name, matrix, timestamp)| Transformation {
            name,
            matrix,
            timestamp,
        })
}
fn io() -> impl Strategy<Value = FriIoValue> {
    (
        "[a-zA-Z0-9_.]{1,30}",
        0..3i32,
        0..2i32,
        proptest::option::of(any::<u64>()),
        proptest::option::of(f()),
    )
        .prop_map(|(name, t, d, digital_value, analog_value)| FriIoValue {
            name,
            r#type: t,
            direction: d,
            digital_value,
            analog_value,
        })
}
fn header(id: u32) -> impl Strategy<Value = MessageHeader> {
    (any::<u32>(), any::<u32>()).prop_map(move |(s, r)| MessageHeader {
        message_identifier: id,
        sequence_counter: s,
        reflected_sequence_counter: r,
    })
}

fn monitoring() -> impl Strategy<Value = FriMonitoringMessage> {
    let robot = proptest::option::of(
        (
            proptest::option::of(0..8i32),
            proptest::option::of(0..4i32),
            proptest::collection::vec(0..3i32, 0..8),
            proptest::option::of(0..3i32),
            proptest::option::of(0..4i32),
        )
            .prop_map(|(n, s, d, o, c)| RobotInfo {
                number_of_joints: n,
                safety_state: s,
                drive_state: d,
                operation_mode: o,
                control_mode: c,
            }),
    );
    let md = proptest::option::of(
        (
            jv(),
            jv(),
            jv(),
            jv(),
            jv(),
            cv(),
            proptest::collection::vec(io(), 0..3),
            proptest::option::of(transformation()),
            ts(),
        )
            .prop_map(|(a, b, c, d, e, ef, rio, mcp, t)| MessageMonitorData {
                measured_joint_position: a,
                measured_torque: b,
                commanded_joint_position: c,
                commanded_torque: d,
                external_torque: e,
                external_force: ef,
                read_io_request: rio,
                measured_cartesian_pose: mcp,
                measured_redundancy_information: None,
                timestamp: t,
            }),
    );
    let ci = proptest::option::of(
        (
            0..5i32,
            0..4i32,
            proptest::option::of(1..100u32),
            proptest::option::of(1..10u32),
        )
            .prop_map(|(s, q, p, m)| ConnectionInfo {
                session_state: s,
                quality: q,
                send_period: p,
                receive_multiplier: m,
            }),
    );
    let ipo = proptest::option::of(
        (
            jv(),
            proptest::option::of(0..5i32),
            proptest::option::of(0..3i32),
            proptest::option::of(f()),
        )
            .prop_map(|(j, c, o, t)| MessageIpoData {
                joint_position: j,
                cartesian_pose: None,
                redundancy_information: None,
                client_command_mode: c,
                overlay_type: o,
                tracking_performance: t,
            }),
    );
    (
        header(MONITORING_ID),
        robot,
        md,
        ci,
        ipo,
        proptest::collection::vec(transformation(), 0..2),
    )
        .prop_map(
            |(header, robot_info, monitor_data, connection_info, ipo_data, rt)| {
                FriMonitoringMessage {
                    header,
                    robot_info,
                    monitor_data,
                    connection_info,
                    ipo_data,
                    requested_transformations: rt,
                    end_of_message_data: None,
                }
            },
        )
}

fn command() -> impl Strategy<Value = FriCommandMessage> {
    let cd = proptest::option::of(
        (
            jv(),
            cv(),
            jv(),
            proptest::collection::vec(transformation(), 0..2),
            proptest::collection::vec(io(), 0..3),
        )
            .prop_map(|(j, w, t, ct, wio)| MessageCommandData {
                joint_position: j,
                cartesian_wrench_feed_forward: w,
                joint_torque: t,
                commanded_transformations: ct,
                write_io_request: wio,
                cartesian_pose: None,
                redundancy_information: None,
            }),
    );
    (header(COMMAND_ID), cd).prop_map(|(header, command_data)| FriCommandMessage {
        header,
        command_data,
        end_of_message_data: None,
    })
}

fn formats() -> impl Strategy<Value = WireFormat> {
    prop_oneof![Just(WireFormat::Sdk115), Just(WireFormat::Sdk27)]
}

proptest! {
    #![proptest_config(ProptestConfig { cases: 256, ..ProptestConfig::default() })]

    #[test]
    fn monitoring_round_trips(m in monitoring(), fmt in formats(), prev in monitoring()) {
        let mut buf = Vec::new();
        if wire::frame(fmt, &m, &mut buf).is_ok() {
            let mut d = FriMonitoringMessage::default();
            wire::decode_monitoring(fmt, &buf, &mut d).unwrap();
            prop_assert_eq!(&d, &m);
            // Reused target (after another message): the same values.
            let mut r = FriMonitoringMessage::default();
            let mut b2 = Vec::new();
            if wire::frame(fmt, &prev, &mut b2).is_ok() {
                wire::decode_monitoring(fmt, &b2, &mut r).unwrap();
            }
            wire::decode_monitoring(fmt, &buf, &mut r).unwrap();
            prop_assert_eq!(r.header, m.header);
            let (a, b) = (r.monitor_data.as_ref(), m.monitor_data.as_ref());
            prop_assert_eq!(
                a.map(|x| values(&x.measured_joint_position)).unwrap_or(&[]),
                b.map(|x| values(&x.measured_joint_position)).unwrap_or(&[])
            );
            prop_assert_eq!(
                a.map(|x| values(&x.external_torque)).unwrap_or(&[]),
                b.map(|x| values(&x.external_torque)).unwrap_or(&[])
            );
            prop_assert_eq!(r.connection_info, m.connection_info);
        } else {
            prop_assert!(m.encoded_len_checked() > 1500 - 8);
        }
    }

    #[test]
    fn command_round_trips(m in command(), fmt in formats()) {
        let mut buf = Vec::new();
        if wire::frame(fmt, &m, &mut buf).is_ok() {
            prop_assert!(buf.len() <= 1500);
            let mut d = FriCommandMessage::default();
            wire::decode_command(fmt, &buf, &mut d).unwrap();
            prop_assert_eq!(d, m);
        }
    }

    #[test]
    fn random_bytes_never_panic(bytes in proptest::collection::vec(any::<u8>(), 0..1600), fmt in formats()) {
        let mut m = FriMonitoringMessage::default();
        let _ = wire::decode_monitoring(fmt, &bytes, &mut m);
        let mut c = FriCommandMessage::default();
        let _ = wire::decode_command(fmt, &bytes, &mut c);
    }

    #[test]
    fn mutated_messages_never_panic(m in monitoring(), fmt in formats(), flips in proptest::collection::vec((any::<usize>(), any::<u8>()), 1..6)) {
        let mut buf = Vec::new();
        if wire::frame(fmt, &m, &mut buf).is_ok() && !buf.is_empty() {
            for (i, x) in flips {
                let n = buf.len();
                buf[i % n] ^= x;
            }
            let mut d = FriMonitoringMessage::default();
            let _ = wire::decode_monitoring(fmt, &buf, &mut d);
            let mut c = FriCommandMessage::default();
            let _ = wire::decode_command(fmt, &buf, &mut c);
        }
    }
}

trait LenChecked {
    fn encoded_len_checked(&self) -> usize;
}
impl LenChecked for FriMonitoringMessage {
    fn encoded_len_checked(&self) -> usize {
        prost::Message::encoded_len(self)
    }
}
