//! Test helpers of the Sunrise client: monitoring datagrams as a controller
//! sends them, with the numbers of the protocol facts
//! (`shared/reference/fri-protocol.md` §A) written out, not taken from
//! this crate's constants.

use std::net::SocketAddr;

use super::{FriClient, FriParams};
use crate::proto::{
    ConnectionInfo, FriMonitoringMessage, JointValues, MessageHeader, MessageIpoData,
    MessageMonitorData, TimeStamp,
};
use crate::wire::{self, WireFormat};

/// Facts §A: message identifier of the monitoring message.
pub(super) const MONITORING_ID: u32 = 0x245142;
/// Facts §A: message identifier of the command message.
pub(super) const COMMAND_ID: u32 = 0x34001;
/// Facts §A: SessionState numbers.
pub(super) const IDLE: i32 = 0;
pub(super) const MONITORING_WAIT: i32 = 1;
pub(super) const MONITORING_READY: i32 = 2;
pub(super) const COMMANDING_WAIT: i32 = 3;
pub(super) const COMMANDING_ACTIVE: i32 = 4;
/// Facts §A: ConnectionQuality GOOD and EXCELLENT.
pub(super) const GOOD: i32 = 2;
pub(super) const EXCELLENT: i32 = 3;

/// Measured joint positions of the test messages, rad (inside the iiwa's
/// joint limits).
pub(super) const Q: [f64; 7] = [0.1, 0.4, -0.2, -1.2, 0.3, 0.8, 0.05];

/// The controller's address (the client answers the sender).
pub(super) fn from() -> SocketAddr {
    SocketAddr::from(([127, 0, 0, 1], 30200))
}

/// `kuka-fri` defaults on loopback, ephemeral port.
pub(super) fn params() -> FriParams {
    FriParams {
        bind: "127.0.0.1".into(),
        port: 0,
        ..FriParams::default()
    }
}

/// A client of `p` (not bound).
pub(super) fn client(p: FriParams) -> FriClient {
    match FriClient::new(p) {
        Ok(c) => c,
        Err((k, m)) => panic!("{k}: {m}"),
    }
}

/// One monitoring message as the controller would send it.
#[derive(Clone)]
pub(super) struct Msg {
    pub(super) id: u32,
    pub(super) seq: u32,
    pub(super) session: i32,
    pub(super) quality: i32,
    pub(super) send_period: Option<u32>,
    pub(super) multiplier: Option<u32>,
    pub(super) q: Vec<f64>,
    pub(super) tau_measured: Vec<f64>,
    pub(super) tau_external: Vec<f64>,
    pub(super) commanded_q: Vec<f64>,
    pub(super) ipo_q: Vec<f64>,
    /// `(sec, nanosec)`.
    pub(super) timestamp: Option<(u32, u32)>,
}

impl Msg {
    /// Sequence counter `seq` in `session`, quality EXCELLENT, send period
    /// 1 ms, multiplier 1, joint positions [`Q`].
    pub(super) fn new(seq: u32, session: i32) -> Msg {
        Msg {
            id: MONITORING_ID,
            seq,
            session,
            quality: EXCELLENT,
            send_period: Some(1),
            multiplier: Some(1),
            q: Q.to_vec(),
            tau_measured: vec![1.0, 2.0, 3.0, 4.0, 5.0, 6.0, 7.0],
            tau_external: vec![0.0; 7],
            commanded_q: Vec::new(),
            ipo_q: Vec::new(),
            timestamp: None,
        }
    }

    /// The message.
    pub(super) fn message(&self) -> FriMonitoringMessage {
        let jv = |v: &Vec<f64>| (!v.is_empty()).then(|| JointValues { value: v.clone() });
        FriMonitoringMessage {
            header: MessageHeader {
                message_identifier: self.id,
                sequence_counter: self.seq,
                reflected_sequence_counter: 0,
            },
            connection_info: Some(ConnectionInfo {
                session_state: self.session,
                quality: self.quality,
                send_period: self.send_period,
                receive_multiplier: self.multiplier,
            }),
            monitor_data: Some(MessageMonitorData {
                measured_joint_position: jv(&self.q),
                measured_torque: jv(&self.tau_measured),
                external_torque: jv(&self.tau_external),
                commanded_joint_position: jv(&self.commanded_q),
                timestamp: self
                    .timestamp
                    .map(|(sec, nanosec)| TimeStamp { sec, nanosec }),
                ..Default::default()
            }),
            ipo_data: (!self.ipo_q.is_empty()).then(|| MessageIpoData {
                joint_position: jv(&self.ipo_q),
                ..Default::default()
            }),
            ..Default::default()
        }
    }

    /// The datagram in `format`.
    pub(super) fn datagram(&self, format: WireFormat) -> Vec<u8> {
        let mut out = Vec::with_capacity(1500);
        wire::frame(format, &self.message(), &mut out).expect("test message fits");
        out
    }
}

/// Feeds `m` (SDK 1.15) to `c` from [`from`].
pub(super) fn feed(c: &mut FriClient, m: &Msg) -> bool {
    c.handle_datagram(&m.datagram(WireFormat::Sdk115), from())
        .expect("no connection error")
}
