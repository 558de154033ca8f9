//! Stage times of reading a 10-minute bag (writes it to the given dir once).
//!
//!     cargo run --release -p taskframe-data-rosbag2 --example read_time -- /tmp/bag10
use std::time::Instant;

#[path = "../benches/support/ten_minutes.rs"]
mod ten_minutes;

fn main() {
    let dir = std::path::PathBuf::from(std::env::args().nth(1).expect("dir"));
    if !dir.join("trial.toml").exists() {
        let t = ten_minutes::trial("b");
        std::fs::create_dir_all(&dir).unwrap();
        taskframe_data_rosbag2::write::write_bag_files(&dir, &t, 1_700_000_000_000_000_000)
            .unwrap();
    }
    if let Some(other) = std::env::args().nth(2) {
        // A/B: the trial in `dir` against the trial in `other`, alternately.
        let other = std::path::PathBuf::from(other);
        for _ in 0..5 {
            for d in [&dir, &other] {
                let t0 = Instant::now();
                let _ =
                    taskframe_data_rosbag2::read_bag_trial(d, "b", &Default::default()).unwrap();
                print!("{}: {:?}  ", d.display(), t0.elapsed());
            }
            println!();
        }
        return;
    }
    let file = dir.join("bag/bag_0.mcap");
    for _ in 0..3 {
        let t0 = Instant::now();
        let bytes = std::fs::read(&file).unwrap();
        let t1 = Instant::now();
        let bag = taskframe_data_rosbag2::bag::Bag::open(&dir.join("bag")).unwrap();
        let mut n = 0usize;
        bag.scan(&[], |_, _, _, _, _| Ok(())).unwrap();
        let t2 = Instant::now();
        let wants = vec![taskframe_data_rosbag2::bag::Want {
            topic: "/emg".into(),
            role: "emg",
            types: &["std_msgs/msg/Float64MultiArray"],
        }];
        let mut out = Vec::new();
        bag.scan(&wants, |_, _, _, d, _| {
            n += 1;
            out.clear();
            taskframe_data_rosbag2::cdr::multi_array(d, false, &mut out)
                .map(|_| ())
                .map_err(|e| e.to_string())
        })
        .unwrap();
        let t3 = Instant::now();
        let tr = taskframe_data_rosbag2::read_bag_trial(&dir, "b", &Default::default()).unwrap();
        let t4 = Instant::now();
        println!("file {} MB read {:?}; scan no decode {:?}; scan + emg decode {:?} ({n}); full {:?} ({} emg)", bytes.len() / 1_000_000, t1 - t0, t2 - t1, t3 - t2, t4 - t3, tr.emg.unwrap().stream.len());
    }
}
