//! taskframe dynamics models for condition 3: `mass-spring-damper`
//!
//! (Work in progress.)
#![forbid(unsafe_code)]

/// Plugins this crate registers, as `(stage table, name)`; the
/// registration test in `taskframe-plugins` checks each is registered.
pub const PLUGINS: &[(&str, &str)] = &[];
