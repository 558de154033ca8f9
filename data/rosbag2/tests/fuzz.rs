//! Property tests: the CDR decoder and the bag reader never panic, whatever
//! the bytes.

use proptest::prelude::*;
use taskframe_data_rosbag2::cdr;

fn all_decoders(b: &[u8]) {
    let _ = cdr::pose_stamped(b);
    let _ = cdr::wrench_stamped(b);
    let mut out = Vec::new();
    let _ = cdr::multi_array(b, false, &mut out);
    let _ = cdr::multi_array(b, true, &mut out);
    let _ = cdr::joint_state(b, |_, _| {});
    let _ = cdr::tf_message(b, |_| {});
}

proptest! {
    #![proptest_config(ProptestConfig::with_cases(2000))]

    #[test]
    fn cdr_decoders_never_panic(mut b in proptest::collection::vec(any::<u8>(), 0..200)) {
        all_decoders(&b);
        // With a valid header, so the bodies are exercised too.
        if b.len() >= 2 { b[0] = 0; b[1] = 1; }
        all_decoders(&b);
    }

    #[test]
    fn encoded_messages_decode_to_their_values(
        ns in 0i64..2_147_483_647_000_000_000, // ROS Time: int32 seconds
        p in proptest::array::uniform3(-1e3f64..1e3),
        f in proptest::array::uniform3(-1e3f64..1e3),
        frame in "[a-z_/]{0,12}",
        vals in proptest::collection::vec(-1e3f64..1e3, 0..12),
        cut in 0usize..200,
    ) {
        let q = [0.5, 0.5, -0.5, 0.5];
        let b = cdr::encode_pose(ns, &frame, p, q);
        prop_assert_eq!(cdr::pose_stamped(&b).unwrap(), (ns, p, q));
        // Any truncation is an error, never a panic or a wrong value.
        if cut < b.len() { prop_assert!(cdr::pose_stamped(&b[..cut]).is_err()); }
        let b = cdr::encode_wrench(ns, &frame, f, p);
        prop_assert_eq!(cdr::wrench_stamped(&b).unwrap(), (ns, f, p));
        let b = cdr::encode_f64_array(&frame, &vals);
        let mut out = Vec::new();
        prop_assert_eq!(cdr::multi_array(&b, false, &mut out).unwrap(), vals.len());
        prop_assert_eq!(&out, &vals);
        if cut < b.len() { prop_assert!(cdr::multi_array(&b[..cut], false, &mut out).is_err()); }
    }
}

/// The bag reader on corrupted copies of a real bag: flipped bytes and
/// truncations give an error or a trial, never a panic.
#[test]
fn bag_reader_never_panics_on_corrupt_files() {
    let src = std::path::Path::new(env!("CARGO_MANIFEST_DIR")).join("tests/data/small.mcap");
    let good = std::fs::read(&src).unwrap();
    let tmp = tempfile::tempdir().unwrap();
    let dir = tmp.path().join("t");
    std::fs::create_dir_all(&dir).unwrap();
    std::fs::write(
        dir.join("trial.toml"),
        "[bag]\npath = \"b.mcap\"\npose = \"/tool/pose\"\nwrench = \"/ft/wrench\"\n",
    )
    .unwrap();
    let mut runner = proptest::test_runner::TestRunner::new(ProptestConfig::with_cases(300));
    runner
        .run(
            &(0..good.len(), any::<u8>(), 0..good.len() + 1, any::<bool>()),
            |(at, byte, cut, truncate)| {
                let mut b = good.clone();
                b[at] ^= byte | 1;
                if truncate {
                    b.truncate(cut);
                }
                std::fs::write(dir.join("b.mcap"), &b).unwrap();
                let _ = taskframe_data_rosbag2::read_bag_trial(
                    &dir,
                    "t",
                    &taskframe_data_recorded::ReadOptions::default(),
                );
                Ok(())
            },
        )
        .unwrap();
}
