//! The controller side of the KUKA Fast Research Interface, emulated: the
//! simulated arm (`sim-lwr` of `robots/sim`) behind the FRI session state
//! machine over UDP, for tests and dry runs of the `kuka-fri` client
//! without a robot (`taskframe fri-emulator RECIPE`).
//!
//! This is not a plugin crate: it registers no plugins (linking it links
//! the simulated robots and environments of `robots/sim`, which do). The
//! wire formats are the client crate's (`taskframe-robot-kuka-fri`:
//! [`taskframe_robot_kuka_fri::proto`], [`taskframe_robot_kuka_fri::wire`],
//! [`taskframe_robot_kuka_fri::fri1`]), so both sides speak one codec.
//!
//! - [`emulator`]: the Sunrise FRI (SDK 1.15 / 2.7) controller emulator
//!   ([`emulator::Emulator::spawn`], [`emulator::run_recipe_emulator`] for
//!   `taskframe fri-emulator RECIPE`, either controller family);
//! - [`fri1_emulator`]: the LWR 4+ / KRC2lr FRI 1.x controller emulator
//!   ([`fri1_emulator::Fri1Emulator::spawn`]);
//! - [`guide`]: the simulated demonstrator's hand for kinesthetic
//!   teaching (`[robot.emulator.guide]`, a hand-guiding application);
//! - [`ft`]: the arm's F/T sensor between handle and tool, served as an
//!   ATI Net F/T RDT stream (`[robot.emulator.ft]`);
//! - [`faults`]: fault injection (loss, delay, duplicate, reorder, corrupt,
//!   outage) shared by both emulators.
//!
//! Protocol, parameters, fault injection: `docs/fri.md`.
#![forbid(unsafe_code)]

pub mod emulator;
pub mod error;
pub mod faults;
pub mod fri1_emulator;
pub mod ft;
pub mod guide;
pub mod report;

pub use emulator::{run_emulator, Emulator, EmulatorHandle, EmulatorParams, EmulatorReport};
pub use error::EmulatorError;
