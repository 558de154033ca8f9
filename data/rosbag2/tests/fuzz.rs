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

/// The little-endian fast path (`cdr::le`) accepts exactly the payloads
/// the general decoders accept (little-endian ones), with the same bits.
fn fast_path_agrees(b: &[u8]) -> Result<(), TestCaseError> {
    let le = b.len() >= 2 && b[0] == 0 && b[1] == 1;
    let bits = |v: &[f64]| v.iter().map(|x| x.to_bits()).collect::<Vec<_>>();
    match (cdr::pose_stamped(b), cdr::le::pose_stamped(b)) {
        (Ok((t, p, [w, x, y, z])), Some((tf, v))) => {
            prop_assert_eq!(t, tf);
            prop_assert_eq!(bits(&[p[0], p[1], p[2], x, y, z, w]), bits(&v));
        }
        (Ok(_), None) => prop_assert!(!le, "fast path refused a pose"),
        (Err(_), Some(_)) => prop_assert!(false, "fast path accepted a bad pose"),
        (Err(_), None) => {}
    }
    match (cdr::wrench_stamped(b), cdr::le::wrench_stamped(b)) {
        (Ok((t, f, tq)), Some((tf, v))) => {
            prop_assert_eq!(t, tf);
            prop_assert_eq!(bits(&[f[0], f[1], f[2], tq[0], tq[1], tq[2]]), bits(&v));
        }
        (Ok(_), None) => prop_assert!(!le, "fast path refused a wrench"),
        (Err(_), Some(_)) => prop_assert!(false, "fast path accepted a bad wrench"),
        (Err(_), None) => {}
    }
    match (cdr::multi_array_data(b, false), cdr::le::f64_array(b)) {
        (Ok(a), Some(v)) => {
            let fast: Vec<f64> = v
                .chunks_exact(8)
                .map(|c| f64::from_le_bytes(c.try_into().unwrap()))
                .collect();
            prop_assert_eq!(v.len(), 8 * a.len());
            prop_assert_eq!(bits(&a.iter().collect::<Vec<_>>()), bits(&fast));
        }
        (Ok(_), None) => prop_assert!(!le, "fast path refused an array"),
        (Err(_), Some(_)) => prop_assert!(false, "fast path accepted a bad array"),
        (Err(_), None) => {}
    }
    Ok(())
}

proptest! {
    #![proptest_config(ProptestConfig::with_cases(3000))]

    #[test]
    fn le_fast_path_agrees_with_the_decoders(
        ns in 0i64..2_147_483_647_000_000_000,
        v in proptest::array::uniform3(-1e3f64..1e3),
        frame in "[a-z_/]{0,12}",
        vals in proptest::collection::vec(-1e3f64..1e3, 0..12),
        kind in 0usize..3,
        flip in proptest::option::of((0usize..200, 1u8..=255)),
        cut in proptest::option::of(0usize..200),
        mut random in proptest::collection::vec(any::<u8>(), 0..120),
    ) {
        let mut b = match kind {
            0 => cdr::encode_pose(ns, &frame, v, [0.5, 0.5, -0.5, 0.5]),
            1 => cdr::encode_wrench(ns, &frame, v, v),
            _ => cdr::encode_f64_array(&frame, &vals),
        };
        if let Some((at, x)) = flip {
            let n = b.len();
            b[at % n] ^= x;
        }
        if let Some(c) = cut {
            b.truncate(c);
        }
        fast_path_agrees(&b)?;
        if random.len() >= 2 { random[0] = 0; random[1] = 1; }
        fast_path_agrees(&random)?;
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
