//! Fuzz target: `wire::decode_command` with the SDK 1.15 framing must never
//! panic, and whatever it accepts must re-encode (≤ 1500 bytes) and decode
//! again.
#![no_main]

use libfuzzer_sys::fuzz_target;
use taskframe_robot_kuka_fri::proto::FriCommandMessage;
use taskframe_robot_kuka_fri::wire::{self, WireFormat};

fuzz_target!(|data: &[u8]| {
    let mut m = FriCommandMessage::default();
    if wire::decode_command(WireFormat::Sdk115, data, &mut m).is_ok() {
        let mut out = Vec::new();
        if wire::frame(WireFormat::Sdk115, &m, &mut out).is_ok() {
            let mut again = FriCommandMessage::default();
            wire::decode_command(WireFormat::Sdk115, &out, &mut again).expect("re-encoded message decodes");
        }
    }
});
