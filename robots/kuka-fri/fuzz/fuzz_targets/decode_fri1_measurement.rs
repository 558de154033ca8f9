//! Fuzz target: the FRI 1.x measurement decoder (`fri1::Measurement::decode`,
//! 916 bytes, id 0x2006) must never panic on any bytes, and whatever it
//! accepts must re-encode to the same 916 bytes (every byte of the fixed
//! struct is a field; floats are copied bit for bit) and decode again.
//!
//! Random inputs almost never have the exact size and header, so the
//! input is also fitted into a well-formed datagram (truncated or
//! zero-padded to 916 bytes, packetSize and datagramId set): that one
//! must be accepted and round-trip — every field value the fuzzer makes
//! (NaN, ±inf, denormals, any counter) goes through the decoder.
#![no_main]

use libfuzzer_sys::fuzz_target;
use taskframe_robot_kuka_fri::fri1::{Measurement, MSR_ID, MSR_SIZE};

fn round_trip(data: &[u8]) {
    let m = Measurement::decode(data).expect("a well-formed datagram decodes");
    let mut out = [0u8; MSR_SIZE];
    m.encode(&mut out);
    assert_eq!(&out[..], data, "re-encoded measurement differs");
    let again = Measurement::decode(&out).expect("re-encoded measurement decodes");
    let mut out2 = [0u8; MSR_SIZE];
    again.encode(&mut out2);
    assert_eq!(out, out2);
}

fuzz_target!(|data: &[u8]| {
    if Measurement::decode(data).is_ok() {
        round_trip(data);
    }
    let mut fitted = [0u8; MSR_SIZE];
    let n = data.len().min(MSR_SIZE);
    fitted[..n].copy_from_slice(&data[..n]);
    fitted[4..6].copy_from_slice(&(MSR_SIZE as u16).to_le_bytes());
    fitted[6..8].copy_from_slice(&MSR_ID.to_le_bytes());
    round_trip(&fitted);
});
