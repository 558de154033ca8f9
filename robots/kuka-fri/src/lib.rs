//! Robot backend `kuka-fri`: the client side of the KUKA Fast Research
//! Interface (Sunrise FRI), and an emulator of the controller side.
#![forbid(unsafe_code)]

/// Plugins this crate registers, as `(stage table, name)`.
pub const PLUGINS: &[(&str, &str)] = &[];
