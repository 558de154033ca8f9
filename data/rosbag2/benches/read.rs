//! Reading a 10-minute bag: pose and wrench at 100 Hz, 8-channel EMG at
//! 1 kHz (720 000 messages, zstd chunks), written once by this crate's
//! writer into a temporary trial directory.
//!
//!     cargo bench -p taskframe-data-rosbag2 --bench read

use criterion::{criterion_group, criterion_main, Criterion};
use taskframe_data_recorded::ReadOptions;

#[path = "support/ten_minutes.rs"]
mod ten_minutes;

fn bench(c: &mut Criterion) {
    let tmp = tempfile::tempdir().unwrap();
    let dir = tmp.path().join("t");
    std::fs::create_dir_all(&dir).unwrap();
    taskframe_data_rosbag2::write::write_bag_files(
        &dir,
        &ten_minutes::trial("bench"),
        1_700_000_000_000_000_000,
    )
    .unwrap();
    let opts = ReadOptions::default();
    let t = taskframe_data_rosbag2::read_bag_trial(&dir, "t", &opts).unwrap();
    assert_eq!(t.emg.as_ref().unwrap().stream.len(), 600_000);
    let mut g = c.benchmark_group("rosbag2");
    g.sample_size(10);
    g.bench_function("read 10-minute bag (720k messages)", |b| {
        b.iter(|| taskframe_data_rosbag2::read_bag_trial(&dir, "t", &opts).unwrap())
    });
    g.finish();
}

criterion_group!(benches, bench);
criterion_main!(benches);
