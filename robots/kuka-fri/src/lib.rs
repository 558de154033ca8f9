//! Robot backend `kuka-fri`: the client side of the KUKA Fast Research
//! Interface (Sunrise FRI, LBR iiwa / Med; FRI 1.x, LWR 4+), and the wire
//! formats both sides speak. The emulator of the controller side (the
//! simulated arm behind the FRI session state machine, for tests and dry
//! runs without a robot) is the crate `taskframe-robot-kuka-fri-emulator`
//! (`robots/kuka-fri-emulator`), which uses this crate's wire formats.
//!
//! - [`proto`]: the protobuf messages (hand-written `prost` structs, field
//!   numbers of the protocol facts, `shared/reference/fri-protocol.md`);
//! - [`wire`]: the datagram framing of SDK 1.15 and SDK 2.7 (length +
//!   CRC-32) and the checked decoders;
//! - [`client`]: the `kuka-fri` [`taskframe_core::robot::RobotBackend`];
//! - [`fri1`]: the LWR 4+ FRI 1.x fixed-struct codec (916/376 bytes);
//! - [`fri1_client`]: the FRI 1.x client ([`fri1_client::Fri1Client`],
//!   Cartesian impedance / joint modes);
//! - [`model`]: the client-side LWR model (pose, twist, J, M, Λ);
//! - [`record`]: recording demonstrations from the robot's own
//!   measurements (`taskframe record`, monitoring only);
//! - [`realtime`]: optional SCHED_FIFO / mlockall / CPU affinity of the
//!   control thread (`[robot] realtime`).
//!
//! Protocol, parameters, fault injection and fuzzing: `docs/fri.md`.
#![forbid(unsafe_code)]

pub mod client;
pub mod fri1;
pub mod fri1_client;
mod hold;
pub mod model;
pub mod proto;
pub mod realtime;
pub mod record;
pub mod record_cmd;
pub mod wire;

pub use client::{FriClient, FriParams};
pub use wire::WireFormat;

/// Plugins this crate registers, as `(stage table, name)`; the
/// registration test in `taskframe-plugins` checks each is registered.
pub const PLUGINS: &[(&str, &str)] = &[("robot", "kuka-fri"), ("recorder", "kuka-fri")];
