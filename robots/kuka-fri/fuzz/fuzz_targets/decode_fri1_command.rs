//! Fuzz target: the FRI 1.x command decoder (`fri1::Command::decode`,
//! 376 bytes, id 0x1005) must never panic on any bytes, and whatever it
//! accepts must re-encode to the same 376 bytes (every byte of the fixed
//! struct is a field; floats are copied bit for bit) and decode again.
//!
//! Random inputs almost never have the exact size and header, so the
//! input is also fitted into a well-formed datagram (truncated or
//! zero-padded to 376 bytes, packetSize and datagramId set): that one
//! must be accepted and round-trip — every field value the fuzzer makes
//! (NaN, ±inf, denormals, any counter) goes through the decoder.
#![no_main]

use libfuzzer_sys::fuzz_target;
use taskframe_robot_kuka_fri::fri1::{Command, CMD_ID, CMD_SIZE};

fn round_trip(data: &[u8]) {
    let m = Command::decode(data).expect("a well-formed datagram decodes");
    let mut out = [0u8; CMD_SIZE];
    m.encode(&mut out);
    assert_eq!(&out[..], data, "re-encoded command differs");
    let again = Command::decode(&out).expect("re-encoded command decodes");
    let mut out2 = [0u8; CMD_SIZE];
    again.encode(&mut out2);
    assert_eq!(out, out2);
}

fuzz_target!(|data: &[u8]| {
    if Command::decode(data).is_ok() {
        round_trip(data);
    }
    let mut fitted = [0u8; CMD_SIZE];
    let n = data.len().min(CMD_SIZE);
    fitted[..n].copy_from_slice(&data[..n]);
    fitted[4..6].copy_from_slice(&(CMD_SIZE as u16).to_le_bytes());
    fitted[6..8].copy_from_slice(&CMD_ID.to_le_bytes());
    round_trip(&fitted);
});
