//! Robot backend `kuka-fri`: the client side of the KUKA Fast Research
//! Interface (Sunrise FRI, LBR iiwa / Med), and an emulator of the
//! controller side that runs the simulated LWR (`sim-lwr`) behind the FRI
//! session state machine, for tests and dry runs without a robot.
//!
//! - [`proto`]: the protobuf messages (hand-written `prost` structs, field
//!   numbers of the protocol facts, `shared/reference/fri-protocol.md`);
//! - [`wire`]: the datagram framing of SDK 1.15 and SDK 2.7 (length +
//!   CRC-32) and the checked decoders;
//! - [`client`]: the `kuka-fri` [`taskframe_core::robot::RobotBackend`];
//! - [`fri1`]: the LWR 4+ FRI 1.x fixed-struct codec (916/376 bytes);
//! - [`fri1_client`]: the FRI 1.x client ([`fri1_client::Fri1Client`],
//!   Cartesian impedance / joint modes);
//! - [`fri1_emulator`]: the FRI 1.x controller emulator
//!   ([`fri1_emulator::Fri1Emulator::spawn`]);
//! - [`model`]: the client-side LWR model (pose, twist, J, M, Λ);
//! - [`emulator`]: the controller emulator ([`emulator::Emulator::spawn`],
//!   [`emulator::run_recipe_emulator`] for `taskframe fri-emulator RECIPE`,
//!   either wire format);
//! - [`guide`]: the simulated demonstrator's hand for kinesthetic
//!   teaching (`[robot.emulator.guide]`, a hand-guiding application);
//! - [`record`]: recording demonstrations from the robot's own
//!   measurements (`taskframe record`, monitoring only);
//! - [`realtime`]: optional SCHED_FIFO / mlockall / CPU affinity of the
//!   control thread (`[robot] realtime`);
//! - [`faults`]: fault injection (loss, delay, duplicate, reorder, corrupt,
//!   outage) shared by both emulators.
//!
//! Protocol, parameters, fault injection and fuzzing: `docs/fri.md`.
#![forbid(unsafe_code)]

pub mod client;
pub mod emulator;
pub mod faults;
pub mod fri1;
pub mod fri1_client;
pub mod fri1_emulator;
pub mod guide;
mod hold;
pub mod model;
pub mod proto;
pub mod realtime;
pub mod record;
pub mod wire;

pub use client::{FriClient, FriParams};
pub use emulator::{run_emulator, Emulator, EmulatorHandle, EmulatorParams, EmulatorReport};
pub use wire::WireFormat;

/// Plugins this crate registers, as `(stage table, name)`; the
/// registration test in `taskframe-plugins` checks each is registered.
pub const PLUGINS: &[(&str, &str)] = &[("robot", "kuka-fri")];
