//! The emulators against client programs written only from the protocol
//! facts (`shared/reference/fri-protocol.md`, §A "What client applications
//! expect" and §B), not from this crate's client: a hand-rolled protobuf
//! codec (varints and tags, no `prost`, no `proto` module), the SDK 2.7
//! length + CRC-32 framing, and the FRI 1.x byte offsets of the facts.
//!
//! Each client knows the controller's address, accepts datagrams only from
//! there, answers in MONITORING_WAIT/READY, COMMANDING_WAIT and
//! COMMANDING_ACTIVE (nothing in IDLE), mirrors the ipo joint positions until
//! it commands, and leaves its loop on the first message in IDLE — as a
//! client application of KUKA's SDK does. Lockstep emulators, ephemeral
//! ports, a few hundred cycles each.

use std::net::{SocketAddr, UdpSocket};
use std::time::Duration;

use taskframe_core::plugin::BuildContext;
use taskframe_robot_kuka_fri_emulator::emulator::{
    EmulatedMode, Emulator, EmulatorParams, EmulatorReport, IoDirection, IoKind, IoParams, Pacing,
};
use taskframe_robot_kuka_fri_emulator::fri1_emulator::{
    Fri1Control, Fri1Emulator, Fri1EmulatorParams, Fri1EmulatorReport,
};
use taskframe_robot_sim::env::Free;
use taskframe_robot_sim::lwr::{LwrParams, SimLwr};

// ---------------------------------------------------------------------------
// A minimal protobuf wire codec (proto2: varint = 0, fixed64 = 1, length-
// delimited = 2, fixed32 = 5).

#[derive(Debug, Clone)]
enum Val {
    Varint(u64),
    F64(f64),
    Bytes(Vec<u8>),
}

/// The fields of one message, in order: (field number, value).
#[derive(Debug, Clone, Default)]
struct Msg(Vec<(u32, Val)>);

fn varint(b: &[u8], i: &mut usize) -> Option<u64> {
    let mut v = 0u64;
    for s in 0..10 {
        let x = *b.get(*i)?;
        *i += 1;
        v |= ((x & 0x7f) as u64) << (7 * s);
        if x & 0x80 == 0 {
            return Some(v);
        }
    }
    None
}

impl Msg {
    fn decode(b: &[u8]) -> Option<Msg> {
        let mut i = 0;
        let mut out = Vec::new();
        while i < b.len() {
            let key = varint(b, &mut i)?;
            let (field, wt) = ((key >> 3) as u32, key & 7);
            let v = match wt {
                0 => Val::Varint(varint(b, &mut i)?),
                1 => {
                    let x = f64::from_le_bytes(b.get(i..i + 8)?.try_into().ok()?);
                    i += 8;
                    Val::F64(x)
                }
                2 => {
                    let n = varint(b, &mut i)? as usize;
                    let x = b.get(i..i + n)?.to_vec();
                    i += n;
                    Val::Bytes(x)
                }
                5 => {
                    i += 4;
                    Val::Varint(0)
                }
                _ => return None,
            };
            out.push((field, v));
        }
        Some(Msg(out))
    }
    fn sub(&self, f: u32) -> Option<Msg> {
        self.0.iter().find_map(|(n, v)| match v {
            Val::Bytes(b) if *n == f => Msg::decode(b),
            _ => None,
        })
    }
    fn subs(&self, f: u32) -> Vec<Msg> {
        self.0
            .iter()
            .filter_map(|(n, v)| match v {
                Val::Bytes(b) if *n == f => Msg::decode(b),
                _ => None,
            })
            .collect()
    }
    fn uint(&self, f: u32) -> Option<u64> {
        self.0.iter().find_map(|(n, v)| match v {
            Val::Varint(x) if *n == f => Some(*x),
            _ => None,
        })
    }
    fn string(&self, f: u32) -> Option<String> {
        self.0.iter().find_map(|(n, v)| match v {
            Val::Bytes(b) if *n == f => String::from_utf8(b.clone()).ok(),
            _ => None,
        })
    }
    /// Repeated doubles, unpacked or packed.
    fn doubles(&self, f: u32) -> Vec<f64> {
        let mut out = Vec::new();
        for (n, v) in &self.0 {
            if *n != f {
                continue;
            }
            match v {
                Val::F64(x) => out.push(*x),
                Val::Bytes(b) => out.extend(
                    b.chunks_exact(8)
                        .map(|c| f64::from_le_bytes(c.try_into().unwrap())),
                ),
                Val::Varint(_) => {}
            }
        }
        out
    }
}

#[derive(Default)]
struct Enc(Vec<u8>);

impl Enc {
    fn var(&mut self, mut v: u64) {
        loop {
            let b = (v & 0x7f) as u8;
            v >>= 7;
            if v == 0 {
                self.0.push(b);
                return;
            }
            self.0.push(b | 0x80);
        }
    }
    fn uint(&mut self, f: u32, v: u64) -> &mut Self {
        self.var((f as u64) << 3);
        self.var(v);
        self
    }
    fn double(&mut self, f: u32, v: f64) -> &mut Self {
        self.var(((f as u64) << 3) | 1);
        self.0.extend_from_slice(&v.to_le_bytes());
        self
    }
    fn doubles(&mut self, f: u32, v: &[f64]) -> &mut Self {
        for x in v {
            self.double(f, *x);
        }
        self
    }
    fn bytes(&mut self, f: u32, b: &[u8]) -> &mut Self {
        self.var(((f as u64) << 3) | 2);
        self.var(b.len() as u64);
        self.0.extend_from_slice(b);
        self
    }
    fn msg(&mut self, f: u32, m: Enc) -> &mut Self {
        self.bytes(f, &m.0)
    }
}

fn joints(v: &[f64]) -> Enc {
    let mut e = Enc::default();
    e.doubles(1, v);
    e
}

// ---------------------------------------------------------------------------
// The Sunrise client application.

const MONITORING_ID: u64 = 0x245142;
const COMMAND_ID: u64 = 0x34001;
const IDLE: u64 = 0;
const COMMANDING_WAIT: u64 = 3;
const COMMANDING_ACTIVE: u64 = 4;
// ClientCommandMode
const POSITION: u64 = 1;
const WRENCH: u64 = 2;
const TORQUE: u64 = 3;

/// What the client application does besides commanding.
#[derive(Default, Clone)]
struct Extras {
    /// Read this input IO (name, expected digital value) every message;
    /// abort if missing.
    read_io: Option<(&'static str, u64)>,
    /// Write this analog output every commanding reply.
    write_analog: Option<(&'static str, f64)>,
    /// Write a boolean to this IO (an input: invalid) in commanding.
    write_bool: Option<&'static str>,
    /// Provide a value for every requested transformation; fail if none.
    transformations: bool,
}

/// What the client application saw.
#[derive(Debug, Default)]
struct Seen {
    states: Vec<u64>,
    commanded: u64,
    replies: u64,
    saw_idle_after_active: bool,
    modes: Vec<u64>,
    first_q: Vec<f64>,
    last_q: Vec<f64>,
    last_cmd_q: Vec<f64>,
    cart_pose: Vec<f64>,
    requested: Vec<String>,
    io_read: Option<u64>,
    foreign: u64,
}

fn frame(sdk27: bool, msg: &[u8]) -> Vec<u8> {
    if !sdk27 {
        return msg.to_vec();
    }
    let mut out = (msg.len() as u32).to_le_bytes().to_vec();
    out.extend_from_slice(msg);
    out.extend_from_slice(&crc32fast::hash(msg).to_le_bytes());
    out
}

fn unframe(sdk27: bool, d: &[u8]) -> Option<Vec<u8>> {
    if !sdk27 {
        return Some(d.to_vec());
    }
    let n = u32::from_le_bytes(d.get(0..4)?.try_into().ok()?) as usize;
    if d.len() != n + 8 {
        return None;
    }
    let msg = &d[4..4 + n];
    let crc = u32::from_le_bytes(d[4 + n..].try_into().ok()?);
    (crc == crc32fast::hash(msg)).then(|| msg.to_vec())
}

/// The client application: `mode` is what it commands; joint 7 follows
/// q7(0) + 0.05 sin(2π t) when commanding joint positions.
fn sunrise_client(
    sock: UdpSocket,
    controller: SocketAddr,
    sdk27: bool,
    mode: u64,
    x: Extras,
) -> std::thread::JoinHandle<Seen> {
    std::thread::spawn(move || {
        sock.set_read_timeout(Some(Duration::from_secs(10)))
            .unwrap();
        let mut seen = Seen::default();
        let mut seq = 0u64;
        let mut buf = [0u8; 2048];
        let mut active_t = 0u64;
        let mut was_active = false;
        loop {
            let (n, from) = sock
                .recv_from(&mut buf)
                .expect("the controller stopped sending without IDLE");
            if from != controller {
                seen.foreign += 1;
                continue;
            }
            let body = unframe(sdk27, &buf[..n]).expect("framing");
            let m = Msg::decode(&body).expect("protobuf");
            let h = m.sub(1).unwrap();
            assert_eq!(h.uint(1), Some(MONITORING_ID));
            let ctrl_seq = h.uint(2).unwrap_or(0);
            let state = m.sub(4).and_then(|c| c.uint(1)).unwrap_or(0);
            if seen.states.last() != Some(&state) {
                seen.states.push(state);
            }
            let md = m.sub(3).unwrap();
            let q = md.sub(1).map(|j| j.doubles(1)).unwrap_or_default();
            assert_eq!(q.len(), 7);
            if seen.first_q.is_empty() {
                seen.first_q = q.clone();
            }
            seen.last_q = q.clone();
            if sdk27 {
                seen.cart_pose = md.sub(9).map(|t| t.doubles(2)).unwrap_or_default();
            }
            if let Some((name, _)) = x.read_io {
                let io = md
                    .subs(8)
                    .into_iter()
                    .find(|v| v.string(1).as_deref() == Some(name))
                    .unwrap_or_else(|| panic!("IO `{name}` is not in the monitoring message"));
                assert_eq!(io.uint(2), Some(1), "DIGITAL");
                assert_eq!(io.uint(3), Some(0), "INPUT");
                seen.io_read = io.uint(4);
            }
            seen.requested = m.subs(6).iter().filter_map(|t| t.string(1)).collect();
            if state == IDLE {
                seen.saw_idle_after_active = was_active;
                break;
            }
            let ipo = m.sub(5).unwrap();
            let mode_of_session = ipo.uint(10).unwrap_or(0);
            if seen.modes.last() != Some(&mode_of_session) {
                seen.modes.push(mode_of_session);
            }
            let mirror = ipo
                .sub(1)
                .map(|j| j.doubles(1))
                .unwrap_or_else(|| q.clone());
            // The reply.
            let mut cd = Enc::default();
            let mut jp = mirror.clone();
            if state == COMMANDING_ACTIVE {
                was_active = true;
                let t = active_t as f64 * 1e-3;
                active_t += 1;
                jp = seen.first_q.clone();
                jp[6] += 0.05 * (2.0 * std::f64::consts::PI * t).sin();
                seen.commanded += 1;
                seen.last_cmd_q = jp.clone();
            }
            cd.msg(1, joints(&jp));
            let commanding = state == COMMANDING_WAIT || state == COMMANDING_ACTIVE;
            if commanding && mode == TORQUE {
                cd.msg(3, joints(&[0.0; 7]));
            }
            if commanding && mode == WRENCH {
                let mut w = Enc::default();
                w.doubles(1, &[0.0; 6]);
                cd.msg(2, w);
            }
            if x.transformations {
                assert!(!seen.requested.is_empty(), "no transformation requested");
                for id in &seen.requested {
                    let vals: Vec<f64> = if sdk27 {
                        vec![100.0, 0.0, 50.0, 1.0, 0.0, 0.0, 0.0]
                    } else {
                        vec![1.0, 0.0, 0.0, 0.1, 0.0, 1.0, 0.0, 0.0, 0.0, 0.0, 1.0, 0.05]
                    };
                    let mut t = Enc::default();
                    t.bytes(1, id.as_bytes()).doubles(2, &vals);
                    cd.msg(4, t);
                }
            }
            if state == COMMANDING_ACTIVE {
                if let Some((name, v)) = x.write_analog {
                    let mut io = Enc::default();
                    io.bytes(1, name.as_bytes())
                        .uint(2, 2)
                        .uint(3, 1)
                        .double(5, v);
                    cd.msg(5, io);
                }
                if let Some(name) = x.write_bool {
                    let mut io = Enc::default();
                    io.bytes(1, name.as_bytes())
                        .uint(2, 0)
                        .uint(3, 0)
                        .uint(4, 1);
                    cd.msg(5, io);
                }
            }
            let mut hdr = Enc::default();
            hdr.uint(1, COMMAND_ID).uint(2, seq).uint(3, ctrl_seq);
            let mut msg = Enc::default();
            msg.msg(1, hdr).msg(2, cd);
            sock.send_to(&frame(sdk27, &msg.0), controller).unwrap();
            seq += 1;
            seen.replies += 1;
        }
        seen
    })
}

fn iiwa(model: &str) -> SimLwr {
    SimLwr::new(
        LwrParams {
            model: Some(model.into()),
            ..LwrParams::default()
        },
        Box::new(Free),
        &BuildContext::default(),
    )
    .unwrap()
}

fn run_sunrise(
    sdk: &str,
    mode: EmulatedMode,
    client_mode: u64,
    x: Extras,
    tune: impl FnOnce(&mut EmulatorParams),
) -> (Seen, EmulatorReport) {
    let sock = UdpSocket::bind("127.0.0.1:0").unwrap();
    let mut p = EmulatorParams {
        client: sock.local_addr().unwrap().to_string(),
        bind: "127.0.0.1:0".into(),
        sdk: sdk.into(),
        command_mode: mode,
        pacing: Pacing::Lockstep,
        answer_timeout_ms: 500,
        ready_cycles: 20,
        max_cycles: Some(1200),
        ..EmulatorParams::default()
    };
    tune(&mut p);
    let emu = Emulator::spawn(p, iiwa("iiwa14")).unwrap();
    let seen = sunrise_client(sock, emu.local_addr(), sdk == "2.7", client_mode, x).join();
    let report = emu.join();
    (seen.unwrap(), report)
}

fn check_session(seen: &Seen, r: &EmulatorReport, mode: u64) {
    assert!(r.error.is_none(), "{:?}", r.error);
    assert_eq!(seen.foreign, 0);
    // MONITORING_WAIT, MONITORING_READY, COMMANDING_WAIT, COMMANDING_ACTIVE, IDLE.
    assert_eq!(seen.states, [1, 2, 3, 4, 0], "{r:?}");
    assert!(seen.saw_idle_after_active);
    assert_eq!(seen.modes, [mode]);
    // Commanded for the rest of the run, every message answered in time.
    assert!(seen.commanded > 1000, "{}", seen.commanded);
    assert_eq!(r.commanding_cycles, seen.commanded);
    assert_eq!(r.drops_to_monitoring, 0);
    assert_eq!(r.invalid_commands, 0, "{:?}", r.invalid);
    assert_eq!(r.answers, seen.replies);
    assert_eq!(r.in_time, seen.replies);
}

fn position_mode(sdk: &str) {
    let (seen, r) = run_sunrise(
        sdk,
        EmulatedMode::Position,
        POSITION,
        Extras::default(),
        |_| {},
    );
    check_session(&seen, &r, POSITION);
    // The arm servoes to the commanded joint positions (a 0.05 rad, 1 Hz
    // sine on A7): within 5 mrad of the command one cycle before, the
    // other joints where they started.
    let (q, c) = (&seen.last_q, &seen.last_cmd_q);
    eprintln!("position mode {sdk}: A7 {} rad, command {} rad", q[6], c[6]);
    assert!((q[6] - c[6]).abs() < 5e-3, "A7 {} vs {}", q[6], c[6]);
    for j in 0..6 {
        assert!(
            (q[j] - seen.first_q[j]).abs() < 1e-3,
            "A{} moved: {q:?} from {:?}",
            j + 1,
            seen.first_q
        );
    }
    assert!((q[6] - seen.first_q[6]).abs() > 0.01, "A7 did not move");
}

#[test]
fn position_mode_sdk115() {
    position_mode("1.15");
}

#[test]
fn position_mode_sdk27() {
    position_mode("2.7");
}

fn overlay_mode(sdk: &str, mode: EmulatedMode, client_mode: u64) {
    // The default joint impedance of the robot application holds the arm
    // around the commanded joint positions under a zero overlay.
    let (seen, r) = run_sunrise(sdk, mode, client_mode, Extras::default(), |_| {});
    check_session(&seen, &r, client_mode);
    let (q, c) = (&seen.last_q, &seen.last_cmd_q);
    assert!((q[6] - c[6]).abs() < 0.03, "A7 {} vs {}", q[6], c[6]);
    for (j, (a, b)) in q.iter().zip(&seen.first_q).take(6).enumerate() {
        assert!((a - b).abs() < 5e-3, "A{} moved", j + 1);
    }
}

#[test]
fn torque_mode_sdk115() {
    overlay_mode("1.15", EmulatedMode::Torque, TORQUE);
}

#[test]
fn torque_mode_sdk27() {
    overlay_mode("2.7", EmulatedMode::Torque, TORQUE);
}

#[test]
fn wrench_mode_sdk115() {
    overlay_mode("1.15", EmulatedMode::Wrench, WRENCH);
}

#[test]
fn wrench_mode_sdk27() {
    overlay_mode("2.7", EmulatedMode::Wrench, WRENCH);
}

#[test]
fn sdk27_fills_the_measured_cartesian_pose() {
    let (seen, r) = run_sunrise(
        "2.7",
        EmulatedMode::Position,
        POSITION,
        Extras::default(),
        |_| {},
    );
    check_session(&seen, &r, POSITION);
    // The last message (IDLE) carries the final state: TCP in the base,
    // mm and a unit quaternion; the default task frame is (0.59, 0, 0.25) m.
    let p = &seen.cart_pose;
    assert_eq!(p.len(), 7, "{p:?}");
    let fs = r.final_state.unwrap();
    let t = fs.pose.translation.vector;
    assert!((p[0] - (t.x + 0.59) * 1e3).abs() < 1e-6, "{p:?}");
    assert!((p[1] - t.y * 1e3).abs() < 1e-6);
    assert!((p[2] - (t.z + 0.25) * 1e3).abs() < 1e-6);
    let qn = (p[3] * p[3] + p[4] * p[4] + p[5] * p[5] + p[6] * p[6]).sqrt();
    assert!((qn - 1.0).abs() < 1e-9);
}

fn io_and_transformations(sdk: &str) {
    let x = Extras {
        read_io: Some(("In1", 5)),
        write_analog: Some(("Out1", 0.25)),
        write_bool: None,
        transformations: true,
    };
    let (seen, r) = run_sunrise(sdk, EmulatedMode::Position, POSITION, x, |p| {
        p.io = vec![
            IoParams {
                name: "In1".into(),
                kind: IoKind::Digital,
                direction: IoDirection::Input,
                value: 5.0,
            },
            IoParams {
                name: "Out1".into(),
                kind: IoKind::Analog,
                direction: IoDirection::Output,
                value: 0.0,
            },
        ];
        p.transformations = vec!["PBase".into()];
    });
    check_session(&seen, &r, POSITION);
    assert_eq!(seen.io_read, Some(5));
    assert_eq!(seen.requested, ["PBase"]);
    // The commanded IO value is applied; the provided transformation is
    // reported.
    assert_eq!(
        r.wire.io,
        [("In1".to_string(), 5.0), ("Out1".to_string(), 0.25)]
    );
    assert_eq!(r.wire.io_writes, seen.commanded);
    let tf = &r.wire.transformations[0];
    assert_eq!(tf.0, "PBase");
    let want: &[f64] = if sdk == "2.7" {
        &[100.0, 0.0, 50.0, 1.0, 0.0, 0.0, 0.0]
    } else {
        &[1.0, 0.0, 0.0, 0.1, 0.0, 1.0, 0.0, 0.0, 0.0, 0.0, 1.0, 0.05]
    };
    assert_eq!(tf.1, want);
    assert_eq!(r.wire.transformation_updates, seen.replies);
}

#[test]
fn io_and_transformation_round_trip_sdk115() {
    io_and_transformations("1.15");
}

#[test]
fn io_and_transformation_round_trip_sdk27() {
    io_and_transformations("2.7");
}

#[test]
fn writing_an_input_is_an_invalid_command_counted_by_reason() {
    let x = Extras {
        write_bool: Some("In1"),
        ..Extras::default()
    };
    let (seen, r) = run_sunrise("1.15", EmulatedMode::Position, POSITION, x, |p| {
        p.io = vec![IoParams {
            name: "In1".into(),
            kind: IoKind::Boolean,
            direction: IoDirection::Input,
            value: 0.0,
        }];
        p.max_cycles = Some(300);
    });
    // Each time commanding starts, the first write drops the session to
    // MONITORING_WAIT; the IO keeps its value.
    assert!(r.invalid.io >= 1, "{:?}", r.invalid);
    assert_eq!(r.invalid.total(), r.invalid_commands);
    assert_eq!(r.invalid.io, r.invalid_commands);
    assert_eq!(r.wire.io, [("In1".to_string(), 0.0)]);
    assert!(r.drops_to_monitoring >= 1);
    assert_eq!(seen.states.last(), Some(&IDLE));
}

#[test]
fn a_torque_mode_client_without_torques_is_invalid() {
    // A POSITION client against a TORQUE session: no torques in
    // COMMANDING_WAIT, so the session never becomes active.
    let (seen, r) = run_sunrise(
        "1.15",
        EmulatedMode::Torque,
        POSITION,
        Extras::default(),
        |p| {
            p.max_cycles = Some(300);
        },
    );
    assert!(r.invalid.torque > 0, "{:?}", r.invalid);
    assert_eq!(r.invalid.torque, r.invalid_commands);
    assert_eq!(r.commanding_cycles, 0);
    assert!(!seen.states.contains(&COMMANDING_ACTIVE));
    let line = taskframe_robot_kuka_fri_emulator::emulator::EmulatorRun::Sunrise(r).summary();
    assert!(
        line.contains("invalid commands (0 joint positions, 0 non-finite,"),
        "{line}"
    );
}

// ---------------------------------------------------------------------------
// FRI 1.x remote (facts §B): 916-byte measurements, 376-byte commands.

fn u16_at(b: &[u8], i: usize) -> u16 {
    u16::from_le_bytes([b[i], b[i + 1]])
}
fn f32_at(b: &[u8], i: usize) -> f32 {
    f32::from_le_bytes(b[i..i + 4].try_into().unwrap())
}

#[test]
fn fri1_remote_in_position_control_reaches_command_mode_and_sees_off() {
    let sock = UdpSocket::bind("127.0.0.1:0").unwrap();
    let emu = Fri1Emulator::spawn(
        Fri1EmulatorParams {
            client: sock.local_addr().unwrap().to_string(),
            bind: "127.0.0.1:0".into(),
            control: Fri1Control::Position,
            pacing: Pacing::Lockstep,
            answer_timeout_ms: 500,
            max_cycles: Some(600),
            ..Fri1EmulatorParams::default()
        },
        SimLwr::new(
            LwrParams::default(),
            Box::new(Free),
            &BuildContext::default(),
        )
        .unwrap(),
    )
    .unwrap();
    let controller = emu.local_addr();
    sock.set_read_timeout(Some(Duration::from_secs(10)))
        .unwrap();
    let mut buf = [0u8; 2048];
    let mut seq: u16 = 0;
    let mut states: Vec<u16> = Vec::new();
    let (mut cmd_cycles, mut last_cmd) = (0u32, [0f32; 7]);
    let mut last_q;
    let mut q0: Option<[f32; 7]> = None;
    loop {
        let (n, from) = sock.recv_from(&mut buf).expect("no OFF at the end");
        assert_eq!(from, controller);
        assert_eq!(n, 916);
        let b = &buf[..n];
        assert_eq!(u16_at(b, 4), 916);
        assert_eq!(u16_at(b, 6), 0x2006);
        let state = u16_at(b, 144);
        if states.last() != Some(&state) {
            states.push(state);
        }
        let q: [f32; 7] = std::array::from_fn(|i| f32_at(b, 216 + 4 * i));
        let q0 = *q0.get_or_insert(q);
        last_q = q;
        if state == 0 {
            break;
        }
        // jntPos: the mirror cmdJntPos + offset in MON, the command in CMD.
        let mut jp: [f32; 7] =
            std::array::from_fn(|i| f32_at(b, 292 + 4 * i) + f32_at(b, 320 + 4 * i));
        if state == 2 {
            jp = q0;
            jp[6] += (0.05 * (cmd_cycles as f64 * 1e-3 * 2.0 * std::f64::consts::PI).sin()) as f32;
            cmd_cycles += 1;
            last_cmd = jp;
        }
        let mut c = [0u8; 376];
        seq = seq.wrapping_add(1);
        c[0..2].copy_from_slice(&seq.to_le_bytes());
        c[2..4].copy_from_slice(&u16_at(b, 0).to_le_bytes());
        c[4..6].copy_from_slice(&376u16.to_le_bytes());
        c[6..8].copy_from_slice(&0x1005u16.to_le_bytes());
        c[140..144].copy_from_slice(&0x0001u32.to_le_bytes());
        for (i, v) in jp.iter().enumerate() {
            c[144 + 4 * i..148 + 4 * i].copy_from_slice(&v.to_le_bytes());
        }
        sock.send_to(&c, controller).unwrap();
    }
    let r: Fri1EmulatorReport = emu.join();
    assert!(r.error.is_none(), "{:?}", r.error);
    // MON, CMD, then OFF when the run ends (friClose).
    assert_eq!(states, [1, 2, 0], "{:?}", r.transitions);
    assert!(r.wire.closed);
    assert_eq!(r.commanding_cycles as u32, cmd_cycles);
    assert!(cmd_cycles > 500, "{cmd_cycles}");
    assert_eq!(r.drops_to_monitoring, 0);
    assert!(
        (last_q[6] - last_cmd[6]).abs() < 5e-3,
        "{last_q:?} {last_cmd:?}"
    );
}
