//! Reading a 10-minute bag: pose and wrench at 100 Hz, 8-channel EMG at
//! 1 kHz (720 000 messages, zstd chunks), written once by this crate's
//! writer into a temporary trial directory.
//!
//!     cargo bench -p taskframe-data-rosbag2 --bench read

use criterion::{criterion_group, criterion_main, Criterion};
use taskframe_core::trial::{Emg, EmgKind, Stream, Trial};
use taskframe_data_recorded::ReadOptions;

fn trial() -> Trial {
    let stream = |n: usize, rate: f64, names: &[&str]| {
        let mut s = Stream::with_names(names);
        let mut row = vec![0.0; names.len()];
        for k in 0..n {
            let t = k as f64 / rate;
            for (i, v) in row.iter_mut().enumerate() {
                *v = (0.7 * t + i as f64).sin();
            }
            s.push(t, &row);
        }
        s
    };
    let emg_names = ["PM", "LD", "AD", "PD", "BB", "TB", "FC", "EC"];
    Trial {
        name: "bench".into(),
        title: None,
        source: ".".into(),
        motion: stream(60_000, 100.0, &["x", "y", "z"]),
        force: stream(60_000, 100.0, &["fx", "fy", "fz"]),
        emg: Some(Emg {
            stream: stream(600_000, 1000.0, &emg_names),
            kind: EmgKind::Raw,
            mvc: vec![1.0; 8],
        }),
        bounds: None,
    }
}

fn bench(c: &mut Criterion) {
    let tmp = tempfile::tempdir().unwrap();
    let dir = tmp.path().join("t");
    std::fs::create_dir_all(&dir).unwrap();
    taskframe_data_rosbag2::write::write_bag_files(&dir, &trial(), 1_700_000_000_000_000_000)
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
