//! taskframe derivation `peternel2017`: conditions 1-3 and the stiffness law of Peternel et al. 2017
//!
//! (Work in progress.)
#![forbid(unsafe_code)]

/// Plugins this crate registers, as `(stage table, name)`; the
/// registration test in `taskframe-plugins` checks each is registered.
pub const PLUGINS: &[(&str, &str)] = &[];
