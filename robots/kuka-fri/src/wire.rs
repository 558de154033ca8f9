//! Datagram framing of the Sunrise FRI wire formats (protocol facts §A).
//!
//! - SDK 1.15 ([`WireFormat::Sdk115`]): the datagram is exactly one
//!   serialized message.
//! - SDK 2.7 ([`WireFormat::Sdk27`]): `u32` little-endian length L, the L
//!   message bytes, then the `u32` little-endian CRC-32 (zlib polynomial
//!   0xEDB88320 reflected, as `crc32fast`) of the message bytes.
//!
//! Every decoder checks, in order: datagram size (≤ 1500 bytes, framing
//! length), CRC (2.7), protobuf decoding, message identifier. A failed check
//! is a [`FrameError`] and the datagram is dropped by the caller.

use prost::Message;

use crate::proto::{
    FriCommandMessage, FriMonitoringMessage, Recycle, COMMAND_ID, MAX_DATAGRAM, MONITORING_ID,
};

/// Which Sunrise FRI wire format.
#[derive(Debug, Clone, Copy, PartialEq, Eq, Hash, Default)]
pub enum WireFormat {
    /// SDK 1.15 (also 1.11–1.16, 2.5 framing): one message per datagram.
    #[default]
    Sdk115,
    /// SDK 2.7: length + message + CRC-32.
    Sdk27,
}

impl WireFormat {
    /// Parses `"1.15"` or `"2.7"`.
    pub fn parse(s: &str) -> Option<WireFormat> {
        match s {
            "1.15" => Some(WireFormat::Sdk115),
            "2.7" => Some(WireFormat::Sdk27),
            _ => None,
        }
    }
    /// The SDK version text.
    pub fn as_str(self) -> &'static str {
        match self {
            WireFormat::Sdk115 => "1.15",
            WireFormat::Sdk27 => "2.7",
        }
    }
}

/// Why a datagram was dropped.
#[derive(Debug, Clone, Copy, PartialEq, Eq, Hash)]
pub enum FrameError {
    /// Longer than 1500 bytes, shorter than the framing, or a framing
    /// length that disagrees with the datagram's size.
    Size,
    /// The CRC-32 of the message bytes differs from the trailer (2.7).
    Crc,
    /// Not a valid protobuf message of the expected type.
    Decode,
    /// A valid message with the wrong message identifier.
    Identifier,
    /// The encoded message does not fit in 1500 bytes.
    TooLarge,
}

impl std::fmt::Display for FrameError {
    fn fmt(&self, f: &mut std::fmt::Formatter<'_>) -> std::fmt::Result {
        f.write_str(match self {
            FrameError::Size => "wrong datagram size",
            FrameError::Crc => "CRC-32 mismatch",
            FrameError::Decode => "not a valid FRI message",
            FrameError::Identifier => "wrong message identifier",
            FrameError::TooLarge => "message larger than 1500 bytes",
        })
    }
}

impl std::error::Error for FrameError {}

/// The message bytes inside a datagram (framing checked).
pub fn unframe(format: WireFormat, datagram: &[u8]) -> Result<&[u8], FrameError> {
    if datagram.len() > MAX_DATAGRAM {
        return Err(FrameError::Size);
    }
    match format {
        WireFormat::Sdk115 => Ok(datagram),
        WireFormat::Sdk27 => {
            if datagram.len() < 8 {
                return Err(FrameError::Size);
            }
            let len =
                u32::from_le_bytes([datagram[0], datagram[1], datagram[2], datagram[3]]) as usize;
            if len != datagram.len() - 8 {
                return Err(FrameError::Size);
            }
            let msg = &datagram[4..4 + len];
            let t = &datagram[4 + len..];
            let crc = u32::from_le_bytes([t[0], t[1], t[2], t[3]]);
            if crc32fast::hash(msg) != crc {
                return Err(FrameError::Crc);
            }
            Ok(msg)
        }
    }
}

/// Encodes `msg` into `out` (cleared first) with the framing of `format`.
/// Allocation-free when `out` has 1500 bytes of capacity.
pub fn frame<M: Message>(format: WireFormat, msg: &M, out: &mut Vec<u8>) -> Result<(), FrameError> {
    out.clear();
    let len = msg.encoded_len();
    let total = len + if format == WireFormat::Sdk27 { 8 } else { 0 };
    if total > MAX_DATAGRAM {
        return Err(FrameError::TooLarge);
    }
    if format == WireFormat::Sdk27 {
        out.extend_from_slice(&(len as u32).to_le_bytes());
    }
    msg.encode(out).map_err(|_| FrameError::TooLarge)?;
    if format == WireFormat::Sdk27 {
        let crc = crc32fast::hash(&out[4..]);
        out.extend_from_slice(&crc.to_le_bytes());
    }
    Ok(())
}

/// Decodes a monitoring datagram into `msg` (reused: see
/// [`Recycle`]); checks size, CRC and identifier.
pub fn decode_monitoring(
    format: WireFormat,
    datagram: &[u8],
    msg: &mut FriMonitoringMessage,
) -> Result<(), FrameError> {
    let bytes = unframe(format, datagram)?;
    msg.recycle();
    msg.merge(bytes).map_err(|_| FrameError::Decode)?;
    if msg.header.message_identifier != MONITORING_ID {
        return Err(FrameError::Identifier);
    }
    Ok(())
}

/// Decodes a command datagram into `msg` (reused); checks size, CRC and
/// identifier.
pub fn decode_command(
    format: WireFormat,
    datagram: &[u8],
    msg: &mut FriCommandMessage,
) -> Result<(), FrameError> {
    let bytes = unframe(format, datagram)?;
    msg.recycle();
    msg.merge(bytes).map_err(|_| FrameError::Decode)?;
    if msg.header.message_identifier != COMMAND_ID {
        return Err(FrameError::Identifier);
    }
    Ok(())
}
