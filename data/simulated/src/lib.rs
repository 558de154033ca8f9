//! taskframe data source `simulated`: a human demonstrator acting on wiping, sawing and drilling environments
//!
//! (Work in progress.)
#![forbid(unsafe_code)]

/// Plugins this crate registers, as `(stage table, name)`; the
/// registration test in `taskframe-plugins` checks each is registered.
pub const PLUGINS: &[(&str, &str)] = &[];
