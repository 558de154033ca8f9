//! LWR 4+ / KRC2lr "FRI 1.x" wire format (protocol facts §B): fixed C
//! structs, little-endian, 4-byte packing, `f32`. Measurement datagram 916
//! bytes, id 0x2006; command datagram 376 bytes, id 0x1005. Packets of the
//! wrong size (or id, or `packetSize` field) are rejected.
//!
//! The codec (encode, checked decode); the client mode is
//! [`crate::fri1_client`], the emulator side [`crate::fri1_emulator`].
//!
//! Offsets (bytes): header 0 (u16 sendSeqCount, reflSeqCount, packetSize,
//! datagramId); KRL data 8 (f32 real[16], i32 int[16], u16 bool, u16
//! fill); measurement: interface state 140 (f32 timestamp, u16 state, u16
//! quality, f32 desiredMsrSampleTime, desiredCmdSampleTime, safetyLimits,
//! stats f32 answerRate, latency, jitter, missRate, u32 missCounter), robot
//! state 180 (u16 power, control, error, warning, f32 temperature[7]),
//! robot data 216 (msrJntPos 216, msrCartPos 244, cmdJntPos 292,
//! cmdJntPosFriOffset 320, cmdCartPos 348, cmdCartPosFriOffset 396,
//! msrJntTrq 444, estExtJntTrq 472, estExtTcpFT 500, jacobian 524,
//! massMatrix 692, gravity 888); command: robot command 140 (u32 cmdFlags,
//! jntPos 144, cartPos 172, addJntTrq 220, addTcpFT 248, jntStiffness 272,
//! jntDamping 300, cartStiffness 328, cartDamping 352).

use crate::wire::FrameError;

/// Size of a measurement datagram, bytes.
pub const MSR_SIZE: usize = 916;
/// Size of a command datagram, bytes.
pub const CMD_SIZE: usize = 376;
/// Datagram id of a measurement.
pub const MSR_ID: u16 = 0x2006;
/// Datagram id of a command.
pub const CMD_ID: u16 = 0x1005;

/// Command flag: joint positions valid.
pub const FLAG_JNTPOS: u32 = 0x0001;
/// Command flag: additional joint torques valid.
pub const FLAG_JNTTRQ: u32 = 0x0004;
/// Command flag: joint stiffness valid.
pub const FLAG_JNTSTIFF: u32 = 0x0010;
/// Command flag: joint damping valid.
pub const FLAG_JNTDAMP: u32 = 0x0020;
/// Command flag: Cartesian pose valid.
pub const FLAG_CARTPOS: u32 = 0x0100;
/// Command flag: additional TCP force/torque valid.
pub const FLAG_TCPFT: u32 = 0x0400;
/// Command flag: Cartesian stiffness valid.
pub const FLAG_CARTSTIFF: u32 = 0x1000;
/// Command flag: Cartesian damping valid.
pub const FLAG_CARTDAMP: u32 = 0x2000;

/// Datagram header.
#[derive(Debug, Clone, Copy, Default, PartialEq, Eq)]
pub struct Header {
    /// Sender's sequence counter (wraps).
    pub send_seq_count: u16,
    /// The peer's last sequence counter reflected.
    pub refl_seq_count: u16,
    /// Datagram size, bytes.
    pub packet_size: u16,
    /// Datagram id.
    pub datagram_id: u16,
}

/// KRL exchange data.
#[derive(Debug, Clone, Copy, Default, PartialEq)]
pub struct KrlData {
    /// `$FRI_TO_REA` / `$FRI_FRM_REA`.
    pub real: [f32; 16],
    /// `$FRI_TO_INT` / `$FRI_FRM_INT`.
    pub int: [i32; 16],
    /// `$FRI_TO_BOOL` / `$FRI_FRM_BOOL` bits.
    pub bool_: u16,
    /// Padding.
    pub fill: u16,
}

/// Measurement datagram (controller → remote), 916 bytes.
#[derive(Debug, Clone, Copy, PartialEq)]
pub struct Measurement {
    /// Header.
    pub header: Header,
    /// KRL data.
    pub krl: KrlData,
    /// Controller timestamp, s.
    pub timestamp: f32,
    /// State: OFF 0, MON 1, CMD 2.
    pub state: u16,
    /// Quality: UNACCEPTABLE 0, BAD 1, OK 2, PERFECT 3.
    pub quality: u16,
    /// Measurement sample time, s.
    pub desired_msr_sample_time: f32,
    /// Command sample time, s.
    pub desired_cmd_sample_time: f32,
    /// Safety limits.
    pub safety_limits: f32,
    /// Statistics: answer rate, latency, jitter, miss rate.
    pub stats: [f32; 4],
    /// Statistics: missed packets.
    pub miss_counter: u32,
    /// Drive power bits, control (OTHER 0, POSITION 1, CART_IMP 2,
    /// JNT_IMP 3), error and warning bits.
    pub robot_state: [u16; 4],
    /// Drive temperatures.
    pub temperature: [f32; 7],
    /// Measured joint positions, rad.
    pub msr_jnt_pos: [f32; 7],
    /// Measured Cartesian frame, 3×4 row-major (translation at 3, 7, 11).
    pub msr_cart_pos: [f32; 12],
    /// Commanded joint positions, rad.
    pub cmd_jnt_pos: [f32; 7],
    /// FRI offset of the commanded joint positions, rad.
    pub cmd_jnt_pos_fri_offset: [f32; 7],
    /// Commanded Cartesian frame.
    pub cmd_cart_pos: [f32; 12],
    /// FRI offset of the commanded Cartesian frame.
    pub cmd_cart_pos_fri_offset: [f32; 12],
    /// Measured joint torques, N·m.
    pub msr_jnt_trq: [f32; 7],
    /// Estimated external joint torques, N·m.
    pub est_ext_jnt_trq: [f32; 7],
    /// Estimated external TCP force/torque, Fx, Fy, Fz, Tz, Ty, Tx.
    pub est_ext_tcp_ft: [f32; 6],
    /// Jacobian, 6 × 7 row-major.
    pub jacobian: [f32; 42],
    /// Mass matrix, 7 × 7.
    pub mass_matrix: [f32; 49],
    /// Gravity torques, N·m.
    pub gravity: [f32; 7],
}

impl Default for Measurement {
    fn default() -> Self {
        Measurement {
            header: Header::default(),
            krl: KrlData::default(),
            timestamp: 0.0,
            state: 0,
            quality: 0,
            desired_msr_sample_time: 0.0,
            desired_cmd_sample_time: 0.0,
            safety_limits: 0.0,
            stats: [0.0; 4],
            miss_counter: 0,
            robot_state: [0; 4],
            temperature: [0.0; 7],
            msr_jnt_pos: [0.0; 7],
            msr_cart_pos: [0.0; 12],
            cmd_jnt_pos: [0.0; 7],
            cmd_jnt_pos_fri_offset: [0.0; 7],
            cmd_cart_pos: [0.0; 12],
            cmd_cart_pos_fri_offset: [0.0; 12],
            msr_jnt_trq: [0.0; 7],
            est_ext_jnt_trq: [0.0; 7],
            est_ext_tcp_ft: [0.0; 6],
            jacobian: [0.0; 42],
            mass_matrix: [0.0; 49],
            gravity: [0.0; 7],
        }
    }
}

/// Command datagram (remote → controller), 376 bytes.
#[derive(Debug, Clone, Copy, Default, PartialEq)]
pub struct Command {
    /// Header.
    pub header: Header,
    /// KRL data.
    pub krl: KrlData,
    /// Which fields are valid (`FLAG_*`).
    pub cmd_flags: u32,
    /// Joint positions, rad.
    pub jnt_pos: [f32; 7],
    /// Cartesian frame, 3×4 row-major.
    pub cart_pos: [f32; 12],
    /// Additional joint torques, N·m.
    pub add_jnt_trq: [f32; 7],
    /// Additional TCP force/torque, Fx, Fy, Fz, Tz, Ty, Tx.
    pub add_tcp_ft: [f32; 6],
    /// Joint stiffness.
    pub jnt_stiffness: [f32; 7],
    /// Joint damping.
    pub jnt_damping: [f32; 7],
    /// Cartesian stiffness.
    pub cart_stiffness: [f32; 6],
    /// Cartesian damping (ratios).
    pub cart_damping: [f32; 6],
}

struct W<'a> {
    b: &'a mut [u8],
    at: usize,
}

impl W<'_> {
    fn u16(&mut self, v: u16) {
        self.b[self.at..self.at + 2].copy_from_slice(&v.to_le_bytes());
        self.at += 2;
    }
    fn u32(&mut self, v: u32) {
        self.b[self.at..self.at + 4].copy_from_slice(&v.to_le_bytes());
        self.at += 4;
    }
    fn f32s(&mut self, v: &[f32]) {
        for x in v {
            self.u32(x.to_bits());
        }
    }
}

struct R<'a> {
    b: &'a [u8],
    at: usize,
}

impl R<'_> {
    fn u16(&mut self) -> u16 {
        let v = u16::from_le_bytes([self.b[self.at], self.b[self.at + 1]]);
        self.at += 2;
        v
    }
    fn u32(&mut self) -> u32 {
        let s = &self.b[self.at..self.at + 4];
        self.at += 4;
        u32::from_le_bytes([s[0], s[1], s[2], s[3]])
    }
    fn f32s<const N: usize>(&mut self) -> [f32; N] {
        let mut v = [0.0; N];
        for x in &mut v {
            *x = f32::from_bits(self.u32());
        }
        v
    }
}

fn put_header_krl(w: &mut W<'_>, h: &Header, k: &KrlData) {
    w.u16(h.send_seq_count);
    w.u16(h.refl_seq_count);
    w.u16(h.packet_size);
    w.u16(h.datagram_id);
    w.f32s(&k.real);
    for i in k.int {
        w.u32(i as u32);
    }
    w.u16(k.bool_);
    w.u16(k.fill);
}

fn get_header_krl(r: &mut R<'_>) -> (Header, KrlData) {
    let h = Header {
        send_seq_count: r.u16(),
        refl_seq_count: r.u16(),
        packet_size: r.u16(),
        datagram_id: r.u16(),
    };
    let real = r.f32s::<16>();
    let mut int = [0i32; 16];
    for i in &mut int {
        *i = r.u32() as i32;
    }
    let k = KrlData {
        real,
        int,
        bool_: r.u16(),
        fill: r.u16(),
    };
    (h, k)
}

fn check(b: &[u8], size: usize, id: u16) -> Result<(), FrameError> {
    if b.len() != size {
        return Err(FrameError::Size);
    }
    let packet = u16::from_le_bytes([b[4], b[5]]);
    if packet as usize != size {
        return Err(FrameError::Size);
    }
    if u16::from_le_bytes([b[6], b[7]]) != id {
        return Err(FrameError::Identifier);
    }
    Ok(())
}

impl Measurement {
    /// Encodes into 916 bytes (the header's size and id fields as given).
    pub fn encode(&self, out: &mut [u8; MSR_SIZE]) {
        let mut w = W { b: out, at: 0 };
        put_header_krl(&mut w, &self.header, &self.krl);
        w.f32s(&[self.timestamp]);
        w.u16(self.state);
        w.u16(self.quality);
        w.f32s(&[
            self.desired_msr_sample_time,
            self.desired_cmd_sample_time,
            self.safety_limits,
        ]);
        w.f32s(&self.stats);
        w.u32(self.miss_counter);
        for v in self.robot_state {
            w.u16(v);
        }
        w.f32s(&self.temperature);
        w.f32s(&self.msr_jnt_pos);
        w.f32s(&self.msr_cart_pos);
        w.f32s(&self.cmd_jnt_pos);
        w.f32s(&self.cmd_jnt_pos_fri_offset);
        w.f32s(&self.cmd_cart_pos);
        w.f32s(&self.cmd_cart_pos_fri_offset);
        w.f32s(&self.msr_jnt_trq);
        w.f32s(&self.est_ext_jnt_trq);
        w.f32s(&self.est_ext_tcp_ft);
        w.f32s(&self.jacobian);
        w.f32s(&self.mass_matrix);
        w.f32s(&self.gravity);
        debug_assert_eq!(w.at, MSR_SIZE);
    }

    /// Decodes a measurement datagram: exactly 916 bytes, `packetSize`
    /// 916, id 0x2006.
    pub fn decode(b: &[u8]) -> Result<Measurement, FrameError> {
        check(b, MSR_SIZE, MSR_ID)?;
        let mut r = R { b, at: 0 };
        let (header, krl) = get_header_krl(&mut r);
        let [timestamp] = r.f32s::<1>();
        let state = r.u16();
        let quality = r.u16();
        let [desired_msr_sample_time, desired_cmd_sample_time, safety_limits] = r.f32s::<3>();
        let stats = r.f32s::<4>();
        let miss_counter = r.u32();
        let robot_state = [r.u16(), r.u16(), r.u16(), r.u16()];
        Ok(Measurement {
            header,
            krl,
            timestamp,
            state,
            quality,
            desired_msr_sample_time,
            desired_cmd_sample_time,
            safety_limits,
            stats,
            miss_counter,
            robot_state,
            temperature: r.f32s(),
            msr_jnt_pos: r.f32s(),
            msr_cart_pos: r.f32s(),
            cmd_jnt_pos: r.f32s(),
            cmd_jnt_pos_fri_offset: r.f32s(),
            cmd_cart_pos: r.f32s(),
            cmd_cart_pos_fri_offset: r.f32s(),
            msr_jnt_trq: r.f32s(),
            est_ext_jnt_trq: r.f32s(),
            est_ext_tcp_ft: r.f32s(),
            jacobian: r.f32s(),
            mass_matrix: r.f32s(),
            gravity: r.f32s(),
        })
    }
}

impl Command {
    /// Encodes into 376 bytes (the header's size and id fields as given).
    pub fn encode(&self, out: &mut [u8; CMD_SIZE]) {
        let mut w = W { b: out, at: 0 };
        put_header_krl(&mut w, &self.header, &self.krl);
        w.u32(self.cmd_flags);
        w.f32s(&self.jnt_pos);
        w.f32s(&self.cart_pos);
        w.f32s(&self.add_jnt_trq);
        w.f32s(&self.add_tcp_ft);
        w.f32s(&self.jnt_stiffness);
        w.f32s(&self.jnt_damping);
        w.f32s(&self.cart_stiffness);
        w.f32s(&self.cart_damping);
        debug_assert_eq!(w.at, CMD_SIZE);
    }

    /// Decodes a command datagram: exactly 376 bytes, `packetSize` 376, id
    /// 0x1005.
    pub fn decode(b: &[u8]) -> Result<Command, FrameError> {
        check(b, CMD_SIZE, CMD_ID)?;
        let mut r = R { b, at: 0 };
        let (header, krl) = get_header_krl(&mut r);
        Ok(Command {
            header,
            krl,
            cmd_flags: r.u32(),
            jnt_pos: r.f32s(),
            cart_pos: r.f32s(),
            add_jnt_trq: r.f32s(),
            add_tcp_ft: r.f32s(),
            jnt_stiffness: r.f32s(),
            jnt_damping: r.f32s(),
            cart_stiffness: r.f32s(),
            cart_damping: r.f32s(),
        })
    }

    /// The answer to measurement `m` per the facts: sendSeqCount = own
    /// counter + 1 (wrapping), reflSeqCount = the measurement's
    /// sendSeqCount, packetSize 376, datagramId 0x1005.
    pub fn answer_header(own_counter: u16, m: &Measurement) -> Header {
        Header {
            send_seq_count: own_counter.wrapping_add(1),
            refl_seq_count: m.header.send_seq_count,
            packet_size: CMD_SIZE as u16,
            datagram_id: CMD_ID,
        }
    }
}
