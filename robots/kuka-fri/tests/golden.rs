//! Golden byte vectors of every Sunrise FRI message kind in both wire
//! formats, written by hand from the field numbers of the protocol facts
//! (tag = field << 3 | wire type; doubles little-endian IEEE 754; repeated
//! doubles unpacked). The SDK 2.7 CRC trailers come from zlib
//! (`scripts/golden_crc.py`). Each vector is checked both ways: our encoder
//! produces exactly these bytes, our decoder reads them back.

use taskframe_robot_kuka_fri::proto::*;
use taskframe_robot_kuka_fri::wire::{self, FrameError, WireFormat};

fn hex(s: &str) -> Vec<u8> {
    let s: String = s.chars().filter(|c| c.is_ascii_hexdigit()).collect();
    (0..s.len())
        .step_by(2)
        .map(|i| u8::from_str_radix(&s[i..i + 2], 16).unwrap())
        .collect()
}

// JointValues [1.0, -0.5] as a field-1 sub-message: 0a 12, then
// 09 <1.0 LE> 09 <-0.5 LE>.
const Q: &str = "0a12 09 000000000000f03f 09 000000000000e0bf";
// Field 2, JointValues [2.0].
const TAU: &str = "1209 09 0000000000000040";

fn monitoring_115_hex() -> String {
    [
        "0a09 08 c2a29101 10 05 18 03", // 1 header: id 0x245142, seq 5, refl 3
        "120c 08 07 10 00 28 02 28 02 30 02 38 02", // 2 robotInfo: 7 joints, NORMAL, ACTIVE x2, AUTOMATIC, JOINT_IMPEDANCE
        "1a3a",                                     // 3 monitorData (58 bytes)
        Q,                                          //   1 measuredJointPosition
        TAU,                                        //   2 measuredTorque
        "1a12 09 000000000000f03f 09 000000000000e0bf", // 3 commandedJointPosition
        "7a05 08 0a 10 f403",                       //   15 timestamp 10 s 500 ns
        "2208 08 04 10 03 18 01 20 01", // 4 connectionInfo: COMMANDING_ACTIVE, EXCELLENT, 1 ms, x1
        "2a18",                         // 5 ipoData (24 bytes)
        Q,                              //   1 jointPosition
        "50 03 58 01",                  //   10 TORQUE, 11 JOINT
    ]
    .concat()
}

fn monitoring_27_body_hex() -> String {
    [
        "0a09 08 c2a29101 10 05 18 03",
        "120c 08 07 10 00 28 02 28 02 30 02 38 02",
        "1a31", // 3 monitorData (49 bytes): no field 3 in 2.x
        Q,
        TAU,
        "3209 09 000000000000e03f", // 6 externalForce [0.5]
        "7a05 08 0a 10 f403",
        "2208 08 04 10 03 18 01 20 01",
        "2a18",
        Q,
        "50 03 58 01",
    ]
    .concat()
}

fn jv(v: &[f64]) -> Option<JointValues> {
    Some(JointValues { value: v.to_vec() })
}

fn monitoring(format: WireFormat) -> FriMonitoringMessage {
    FriMonitoringMessage {
        header: MessageHeader {
            message_identifier: MONITORING_ID,
            sequence_counter: 5,
            reflected_sequence_counter: 3,
        },
        robot_info: Some(RobotInfo {
            number_of_joints: Some(7),
            safety_state: Some(SafetyState::NormalOperation as i32),
            drive_state: vec![DriveState::Active as i32; 2],
            operation_mode: Some(OperationMode::AutomaticMode as i32),
            control_mode: Some(ControlMode::JointImpedance as i32),
        }),
        monitor_data: Some(MessageMonitorData {
            measured_joint_position: jv(&[1.0, -0.5]),
            measured_torque: jv(&[2.0]),
            commanded_joint_position: if format == WireFormat::Sdk115 {
                jv(&[1.0, -0.5])
            } else {
                None
            },
            external_force: if format == WireFormat::Sdk27 {
                Some(CartesianVector { element: vec![0.5] })
            } else {
                None
            },
            timestamp: Some(TimeStamp {
                sec: 10,
                nanosec: 500,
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
            joint_position: jv(&[1.0, -0.5]),
            client_command_mode: Some(ClientCommandMode::Torque as i32),
            overlay_type: Some(OverlayType::Joint as i32),
            ..Default::default()
        }),
        requested_transformations: vec![],
        end_of_message_data: None,
    }
}

fn command(wrench: bool) -> FriCommandMessage {
    FriCommandMessage {
        header: MessageHeader {
            message_identifier: COMMAND_ID,
            sequence_counter: 7,
            reflected_sequence_counter: 5,
        },
        command_data: Some(MessageCommandData {
            joint_position: jv(&[1.0, -0.5]),
            joint_torque: if wrench { None } else { jv(&[2.0]) },
            cartesian_wrench_feed_forward: if wrench {
                Some(CartesianVector { element: vec![0.5] })
            } else {
                None
            },
            ..Default::default()
        }),
        end_of_message_data: None,
    }
}

// 1 header: id 0x34001 (81 80 0d), seq 7, refl 5; 2 commandData.
const COMMAND_115: &str = "0a08 08 81800d 10 07 18 05  121f 0a12 09 000000000000f03f 09 000000000000e0bf 1a09 09 0000000000000040";
const COMMAND_27_BODY: &str = "0a08 08 81800d 10 07 18 05  121f 0a12 09 000000000000f03f 09 000000000000e0bf 1209 09 000000000000e03f";

fn framed27(body: &str, len: &str, crc: &str) -> Vec<u8> {
    hex(&format!("{len}{body}{crc}"))
}

#[test]
fn monitoring_sdk115_golden() {
    let want = hex(&monitoring_115_hex());
    assert_eq!(want.len(), 121);
    let mut out = Vec::new();
    wire::frame(
        WireFormat::Sdk115,
        &monitoring(WireFormat::Sdk115),
        &mut out,
    )
    .unwrap();
    assert_eq!(out, want);
    let mut m = FriMonitoringMessage::default();
    wire::decode_monitoring(WireFormat::Sdk115, &want, &mut m).unwrap();
    assert_eq!(m, monitoring(WireFormat::Sdk115));
}

#[test]
fn monitoring_sdk27_golden() {
    let want = framed27(&monitoring_27_body_hex(), "70000000", "64b2b74a");
    assert_eq!(want.len(), 112 + 8);
    let mut out = Vec::new();
    wire::frame(WireFormat::Sdk27, &monitoring(WireFormat::Sdk27), &mut out).unwrap();
    assert_eq!(out, want);
    let mut m = FriMonitoringMessage::default();
    wire::decode_monitoring(WireFormat::Sdk27, &want, &mut m).unwrap();
    assert_eq!(m, monitoring(WireFormat::Sdk27));
}

#[test]
fn command_sdk115_golden() {
    let want = hex(COMMAND_115);
    assert_eq!(want.len(), 43);
    let mut out = Vec::new();
    wire::frame(WireFormat::Sdk115, &command(false), &mut out).unwrap();
    assert_eq!(out, want);
    let mut m = FriCommandMessage::default();
    wire::decode_command(WireFormat::Sdk115, &want, &mut m).unwrap();
    assert_eq!(m, command(false));
}

#[test]
fn command_sdk27_golden() {
    let want = framed27(COMMAND_27_BODY, "2b000000", "5e3fb53f");
    let mut out = Vec::new();
    wire::frame(WireFormat::Sdk27, &command(true), &mut out).unwrap();
    assert_eq!(out, want);
    let mut m = FriCommandMessage::default();
    wire::decode_command(WireFormat::Sdk27, &want, &mut m).unwrap();
    assert_eq!(m, command(true));
}

#[test]
fn packed_doubles_and_end_of_message_are_accepted() {
    // commandData.jointPosition packed (0a 10 + 16 bytes) and a 1.x
    // MessageEndOf {1: 43, 2: {1: 0}} (7a 06 08 2b 12 02 08 00).
    let bytes = hex("0a08 08 81800d 10 07 18 05  1214 0a12 0a10 000000000000f03f 000000000000e0bf  7a06 08 2b 12 02 08 00");
    let mut m = FriCommandMessage::default();
    wire::decode_command(WireFormat::Sdk115, &bytes, &mut m).unwrap();
    let cd = m.command_data.unwrap();
    assert_eq!(values(&cd.joint_position), &[1.0, -0.5]);
    let eom = m.end_of_message_data.unwrap();
    assert_eq!(eom.message_length, Some(43));
    assert_eq!(eom.message_checksum.unwrap().crc32, Some(0));
}

#[test]
fn wrong_identifier_size_and_crc_are_rejected() {
    let mut m = FriMonitoringMessage::default();
    // A command header is not a monitoring message (identifier); a full
    // command message does not even decode as one (field 2 mismatches).
    assert_eq!(
        wire::decode_monitoring(
            WireFormat::Sdk115,
            &hex("0a08 08 81800d 10 07 18 05"),
            &mut m
        ),
        Err(FrameError::Identifier)
    );
    assert_eq!(
        wire::decode_monitoring(WireFormat::Sdk115, &hex(COMMAND_115), &mut m),
        Err(FrameError::Decode)
    );
    let mut c = FriCommandMessage::default();
    assert_eq!(
        wire::decode_command(
            WireFormat::Sdk115,
            &hex("0a09 08 c2a29101 10 05 18 03"),
            &mut c
        ),
        Err(FrameError::Identifier)
    );
    let good = framed27(&monitoring_27_body_hex(), "70000000", "64b2b74a");
    let mut bad = good.clone();
    bad[20] ^= 0x04;
    assert_eq!(
        wire::decode_monitoring(WireFormat::Sdk27, &bad, &mut m),
        Err(FrameError::Crc)
    );
    assert_eq!(
        wire::decode_monitoring(WireFormat::Sdk27, &good[..good.len() - 1], &mut m),
        Err(FrameError::Size)
    );
    assert_eq!(
        wire::decode_monitoring(WireFormat::Sdk27, &good[..5], &mut m),
        Err(FrameError::Size)
    );
    assert_eq!(
        wire::decode_monitoring(WireFormat::Sdk115, &vec![0u8; 1501], &mut m),
        Err(FrameError::Size)
    );
    // Truncated protobuf.
    assert_eq!(
        wire::decode_monitoring(
            WireFormat::Sdk115,
            &hex(&monitoring_115_hex())[..50],
            &mut m
        ),
        Err(FrameError::Decode)
    );
    wire::decode_monitoring(WireFormat::Sdk27, &good, &mut m).unwrap();
}
