//! A hash of every output bit of the `dtw` segmenter at its defaults, to
//! check that a speed change leaves results bit-identical: the ten-minute
//! bench scenario and the realistic-segmentation scenario of wiping, sawing
//! and drilling for the seeds in `DTW_SEEDS` (default 1…11).
//!
//! `cargo run --release -p taskframe-segmenter-dtw --example output_hash`
//! before and after a change; the lines must be equal. The hash is FNV-1a
//! of the `Debug` text of `find_report`'s result (segments, warps,
//! distances, active windows, periods, rejections with their reasons, or
//! the error): Rust prints an `f64` with the shortest text that reads back
//! to the same bits, so every bit of every number enters the hash.

use taskframe_data_simulated::scenarios::realistic_segmentation;
use taskframe_data_simulated::{simulate, Task};
use taskframe_segmenter_dtw::segmenter::{DtwParams, DtwSegmenter};

fn fnv(s: &str) -> u64 {
    let mut h: u64 = 0xcbf2_9ce4_8422_2325;
    for b in s.bytes() {
        h ^= u64::from(b);
        h = h.wrapping_mul(0x0000_0100_0000_01b3);
    }
    h
}

fn main() {
    let seg = DtwSegmenter::new(DtwParams::default()).unwrap();
    let ten = simulate(&taskframe_data_simulated::scenarios::ten_minutes_drilling());
    let text = format!("{:?}", seg.find_report(&ten));
    println!("ten_minutes {:016x} ({} bytes)", fnv(&text), text.len());
    let mut all = fnv(&text);
    let seeds: Vec<u64> = std::env::var("DTW_SEEDS")
        .ok()
        .map(|v| v.split(',').filter_map(|x| x.trim().parse().ok()).collect())
        .unwrap_or_else(|| (1..=11).collect());
    for task in [Task::Wiping, Task::Sawing, Task::Drilling] {
        for &seed in &seeds {
            let trials = simulate(&realistic_segmentation(task, seed));
            let text = format!("{:?}", seg.find_report(&trials));
            let h = fnv(&text);
            all ^= h.rotate_left(seed as u32);
            println!("{task:?} seed {seed} {h:016x} ({} bytes)", text.len());
        }
    }
    println!("all {all:016x}");
}
