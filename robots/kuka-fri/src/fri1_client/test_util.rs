//! Test helpers of the FRI 1.x client: measurements as a KRC2lr sends them,
//! with the numbers of the protocol facts (`shared/reference/
//! fri-protocol.md` §B) written out, not taken from this crate's
//! constants.

use std::net::SocketAddr;

use super::{Fri1Client, Fri1Params};
use crate::fri1::{Header, Measurement};

/// Facts §B: measurement datagram size and id.
pub(super) const MSR_SIZE: u16 = 916;
pub(super) const MSR_ID: u16 = 0x2006;
/// Facts §B: command datagram size and id.
pub(super) const CMD_SIZE: u16 = 376;
pub(super) const CMD_ID: u16 = 0x1005;
/// Facts §B: interface state OFF 0, MON 1, CMD 2.
pub(super) const OFF: u16 = 0;
pub(super) const MON: u16 = 1;
pub(super) const CMD: u16 = 2;
/// Facts §B: control OTHER 0, POSITION 1, CART_IMP 2, JNT_IMP 3.
pub(super) const OTHER: u16 = 0;
pub(super) const POSITION: u16 = 1;
pub(super) const CART_IMP: u16 = 2;
pub(super) const JNT_IMP: u16 = 3;
/// Facts §B: command flags.
pub(super) const JNTPOS: u32 = 0x0001;
pub(super) const JNTTRQ: u32 = 0x0004;
pub(super) const JNTSTIFF: u32 = 0x0010;
pub(super) const JNTDAMP: u32 = 0x0020;
pub(super) const CARTPOS: u32 = 0x0100;
pub(super) const TCPFT: u32 = 0x0400;
pub(super) const CARTSTIFF: u32 = 0x1000;
pub(super) const CARTDAMP: u32 = 0x2000;

/// Measured joint positions of the test measurements, rad (inside the
/// LWR 4+ limits).
pub(super) const Q: [f32; 7] = [0.1, 0.4, -0.2, -1.2, 0.3, 0.8, 0.05];

/// The controller's address (the client answers the sender).
pub(super) fn from() -> SocketAddr {
    SocketAddr::from(([127, 0, 0, 1], 49938))
}

/// FRI 1.x client defaults on loopback, ephemeral port.
pub(super) fn params() -> Fri1Params {
    Fri1Params {
        bind: "127.0.0.1".into(),
        port: 0,
        ..Fri1Params::default()
    }
}

/// A client of `p` (not bound).
pub(super) fn client(p: Fri1Params) -> Fri1Client {
    Fri1Client::new(p).expect("valid parameters")
}

/// Measurement `seq` in interface `state` with control strategy `control`:
/// 1 ms sample time, time stamp `seq` ms, all drives on, quality PERFECT,
/// q = [`Q`], cmdJntPos 0.25 with an FRI offset of 0.5 (mirror 0.75), the
/// measured frame a translation (0.5, 0.1, 0.3).
pub(super) fn msr(seq: u16, state: u16, control: u16) -> Measurement {
    let mut cart = [0f32; 12];
    cart[0] = 1.0;
    cart[5] = 1.0;
    cart[10] = 1.0;
    cart[3] = 0.5;
    cart[7] = 0.1;
    cart[11] = 0.3;
    Measurement {
        header: Header {
            send_seq_count: seq,
            refl_seq_count: 0,
            packet_size: MSR_SIZE,
            datagram_id: MSR_ID,
        },
        timestamp: f32::from(seq) * 0.001,
        state,
        quality: 3,
        desired_msr_sample_time: 0.001,
        desired_cmd_sample_time: 0.001,
        robot_state: [0x7F, control, 0, 0],
        msr_jnt_pos: Q,
        msr_cart_pos: cart,
        cmd_jnt_pos: [0.25; 7],
        cmd_jnt_pos_fri_offset: [0.5; 7],
        msr_jnt_trq: [1.0, 2.0, 3.0, 4.0, 5.0, 6.0, 7.0],
        ..Measurement::default()
    }
}

/// The 916-byte datagram of `m`.
pub(super) fn bytes(m: &Measurement) -> [u8; 916] {
    let mut b = [0u8; 916];
    m.encode(&mut b);
    b
}

/// Feeds `m` to `c` from [`from`].
pub(super) fn feed(c: &mut Fri1Client, m: &Measurement) -> bool {
    c.handle_datagram(&bytes(m), from())
}
