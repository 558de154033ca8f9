//! taskframe robot model: URDF serial chains, kinematics and rigid-body dynamics in f64
//!
//! (Work in progress.)
#![forbid(unsafe_code)]

/// registration test in `taskframe-plugins` checks each is registered.
pub const PLUGINS: &[(&str, &str)] = &[];
