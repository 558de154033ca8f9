//! taskframe-plugins: links every plugin crate into the binary, tests and
//! benches, so that their `inventory` registrations are kept.
//!
//! A crate nothing references is dropped by the linker and registers
//! nothing, even when it is a dependency; each line below references one.
//! Add a line here when you add a plugin crate to the workspace.
#![forbid(unsafe_code)]

use taskframe_segmenter_manual as _;

/// Every plugin name this crate is expected to register, by stage table;
/// a test checks each one is in the registry.
pub const EXPECTED: &[(&str, &str)] = &[("segmenter", "manual")];
