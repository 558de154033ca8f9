//! Integration tests of the `recorded` data source: the recording format,
//! every bad input of recording-format.md, the real-world extensions, the
//! plugin, and a property test of the CSV parser.
#![allow(clippy::needless_range_loop)]

mod common;

mod bad_input;
mod extensions;
mod format;
mod plugin;
mod property;
