//! taskframe segmenter `dtw`: subsequence dynamic time warping
//!
//! (Work in progress.)
#![forbid(unsafe_code)]

/// Plugins this crate registers, as `(stage table, name)`; the
/// registration test in `taskframe-plugins` checks each is registered.
pub const PLUGINS: &[(&str, &str)] = &[];
