//! The `ten_minutes` bench scenario run in a loop, for a profiler:
//! `cargo build --release -p taskframe-segmenter-dtw --example ten_minutes_profile`
//! then `perf record target/release/examples/ten_minutes_profile`.

use taskframe_core::plugin::Segmenter;
use taskframe_data_simulated::simulate;
use taskframe_segmenter_dtw::segmenter::{DtwParams, DtwSegmenter};

fn main() {
    let sim = taskframe_data_simulated::scenarios::ten_minutes_drilling();
    let trials = simulate(&sim);
    let s = DtwSegmenter::new(DtwParams::default()).unwrap();
    let t0 = std::time::Instant::now();
    let mut n = 0;
    for _ in 0..20 {
        n += s.segment(&trials).unwrap()[0].len();
    }
    println!(
        "{n} segments, {:.1} ms per run",
        t0.elapsed().as_secs_f64() * 1e3 / 20.0
    );
}
