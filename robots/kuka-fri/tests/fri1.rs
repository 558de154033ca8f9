//! FRI 1.x (LWR 4+, KRC2lr) codec: fields at the byte offsets of the
//! protocol facts (§B), sizes and ids checked, round trips, random bytes.

use proptest::prelude::*;
use taskframe_robot_kuka_fri::fri1::*;
use taskframe_robot_kuka_fri::wire::FrameError;

fn f32_at(b: &[u8], off: usize) -> f32 {
    f32::from_le_bytes([b[off], b[off + 1], b[off + 2], b[off + 3]])
}
fn u16_at(b: &[u8], off: usize) -> u16 {
    u16::from_le_bytes([b[off], b[off + 1]])
}

fn measurement() -> Measurement {
    let mut m = Measurement {
        header: Header {
            send_seq_count: 0xFFFF,
            refl_seq_count: 7,
            packet_size: MSR_SIZE as u16,
            datagram_id: MSR_ID,
        },
        timestamp: 12.5,
        state: 2,
        quality: 3,
        desired_msr_sample_time: 0.001,
        desired_cmd_sample_time: 0.001,
        miss_counter: 9,
        robot_state: [0x7F, 3, 0, 0],
        ..Measurement::default()
    };
    m.krl.real[0] = 1.5;
    m.krl.int[15] = -2;
    m.krl.bool_ = 0x8001;
    m.stats = [0.99, 0.0002, 0.00001, 0.01];
    m.msr_jnt_pos = [0.1, 0.2, 0.3, 0.4, 0.5, 0.6, 0.7];
    m.msr_cart_pos[3] = 0.55;
    m.msr_cart_pos[11] = 0.3;
    m.est_ext_tcp_ft = [1.0, 2.0, -16.0, 0.1, 0.2, 0.3];
    m.jacobian[0] = -0.25;
    m.jacobian[41] = 1.0;
    m.mass_matrix[48] = 0.02;
    m.gravity = [0.0, 40.0, 0.0, -20.0, 0.0, 1.0, 0.0];
    m
}

#[test]
fn measurement_fields_at_their_offsets() {
    let mut b = [0u8; MSR_SIZE];
    measurement().encode(&mut b);
    // header
    assert_eq!(&b[0..8], &[0xFF, 0xFF, 7, 0, 0x94, 0x03, 0x06, 0x20]);
    // krl: real[0] at 8, int[15] at 8 + 64 + 60 = 132, bool at 136
    assert_eq!(f32_at(&b, 8), 1.5);
    assert_eq!(&b[132..136], &(-2i32).to_le_bytes());
    assert_eq!(u16_at(&b, 136), 0x8001);
    // interface state at 140
    assert_eq!(f32_at(&b, 140), 12.5);
    assert_eq!((u16_at(&b, 144), u16_at(&b, 146)), (2, 3));
    assert_eq!(f32_at(&b, 148), 0.001);
    assert_eq!(f32_at(&b, 160), 0.99); // answerRate
    assert_eq!(&b[176..180], &9u32.to_le_bytes()); // missCounter
                                                   // robot state at 180
    assert_eq!((u16_at(&b, 180), u16_at(&b, 182)), (0x7F, 3));
    // robot data at 216
    assert_eq!(f32_at(&b, 216), 0.1);
    assert_eq!(f32_at(&b, 216 + 24), 0.7);
    assert_eq!(f32_at(&b, 244 + 12), 0.55); // msrCartPos[3]
    assert_eq!(f32_at(&b, 244 + 44), 0.3); // msrCartPos[11]
    assert_eq!(f32_at(&b, 500 + 8), -16.0); // estExtTcpFT Fz
    assert_eq!(f32_at(&b, 524), -0.25); // jacobian[0]
    assert_eq!(f32_at(&b, 524 + 164), 1.0); // jacobian[41]
    assert_eq!(f32_at(&b, 692 + 192), 0.02); // massMatrix[48]
    assert_eq!(f32_at(&b, 888 + 4), 40.0); // gravity[1]
    assert_eq!(f32_at(&b, 912), 0.0); // gravity[6], last 4 bytes
    assert_eq!(Measurement::decode(&b).unwrap(), measurement());
}

#[test]
fn command_fields_at_their_offsets_and_answer_header() {
    let m = measurement();
    let mut c = Command {
        header: Command::answer_header(0xFFFF, &m),
        cmd_flags: FLAG_CARTPOS | FLAG_TCPFT | FLAG_CARTSTIFF | FLAG_CARTDAMP,
        ..Command::default()
    };
    c.jnt_pos[6] = 0.7;
    c.cart_pos[7] = -0.1;
    c.add_jnt_trq[0] = 0.5;
    c.add_tcp_ft[2] = -16.2;
    c.jnt_stiffness[0] = 100.0;
    c.jnt_damping[6] = 0.7;
    c.cart_stiffness = [1000.0, 1000.0, 0.0, 150.0, 150.0, 150.0];
    c.cart_damping = [0.7; 6];
    let mut b = [0u8; CMD_SIZE];
    c.encode(&mut b);
    // Counters wrap; reflects the measurement's counter.
    assert_eq!(&b[0..8], &[0, 0, 0xFF, 0xFF, 0x78, 0x01, 0x05, 0x10]);
    assert_eq!(&b[140..144], &0x3500u32.to_le_bytes());
    assert_eq!(f32_at(&b, 144 + 24), 0.7);
    assert_eq!(f32_at(&b, 172 + 28), -0.1);
    assert_eq!(f32_at(&b, 220), 0.5);
    assert_eq!(f32_at(&b, 248 + 8), -16.2);
    assert_eq!(f32_at(&b, 272), 100.0);
    assert_eq!(f32_at(&b, 300 + 24), 0.7);
    assert_eq!(f32_at(&b, 328 + 12), 150.0);
    assert_eq!(f32_at(&b, 352 + 20), 0.7);
    assert_eq!(Command::decode(&b).unwrap(), c);
}

#[test]
fn wrong_size_or_id_is_rejected() {
    let mut b = [0u8; MSR_SIZE];
    measurement().encode(&mut b);
    assert_eq!(Measurement::decode(&b[..915]), Err(FrameError::Size));
    assert_eq!(Command::decode(&b[..CMD_SIZE]), Err(FrameError::Size));
    let mut bad = b;
    bad[6] = 0x05;
    bad[7] = 0x10;
    assert_eq!(Measurement::decode(&bad), Err(FrameError::Identifier));
    let mut bad = b;
    bad[4] = 0;
    assert_eq!(Measurement::decode(&bad), Err(FrameError::Size));
}

proptest! {
    #[test]
    fn random_bytes_never_panic(bytes in proptest::collection::vec(any::<u8>(), 0..1000)) {
        let _ = Measurement::decode(&bytes);
        let _ = Command::decode(&bytes);
    }

    #[test]
    fn measurement_round_trips(vals in proptest::collection::vec(-1e6f32..1e6, 7), seq in any::<u16>()) {
        let mut m = measurement();
        m.header.send_seq_count = seq;
        m.msr_jnt_pos.copy_from_slice(&vals);
        m.est_ext_jnt_trq.copy_from_slice(&vals);
        let mut b = [0u8; MSR_SIZE];
        m.encode(&mut b);
        prop_assert_eq!(Measurement::decode(&b).unwrap(), m);
    }
}
