//! Fuzz target: `wire::decode_monitoring` with the SDK 2.7 framing must never
//! panic, and whatever it accepts must re-encode (≤ 1500 bytes) and decode
//! again.
#![no_main]

use libfuzzer_sys::fuzz_target;
use taskframe_robot_kuka_fri::proto::FriMonitoringMessage;
use taskframe_robot_kuka_fri::wire::{self, WireFormat};

fuzz_target!(|data: &[u8]| {
    let mut m = FriMonitoringMessage::default();
    if wire::decode_monitoring(WireFormat::Sdk27, data, &mut m).is_ok() {
        let mut out = Vec::new();
        if wire::frame(WireFormat::Sdk27, &m, &mut out).is_ok() {
            let mut again = FriMonitoringMessage::default();
            wire::decode_monitoring(WireFormat::Sdk27, &out, &mut again).expect("re-encoded message decodes");
        }
    }
});
