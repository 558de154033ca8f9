//! The reader against bags written by someone else: the Python `rosbags`
//! (rosbag2 directories) and `mcap` (single files, zstd/lz4/no chunk
//! compression) packages, from `scripts/make_fixtures.py`.

use std::path::{Path, PathBuf};

use taskframe_core::trial::Trial;
use taskframe_data_recorded::{read_trial, ReadOptions};
use taskframe_data_rosbag2::{read_bag_trial, read_bag_trials};
use taskframe_plugins as _;

fn root() -> PathBuf {
    Path::new(env!("CARGO_MANIFEST_DIR")).join("../..")
}
fn fixture(name: &str) -> PathBuf {
    Path::new(env!("CARGO_MANIFEST_DIR"))
        .join("tests/data")
        .join(name)
}

/// A trial directory in `tmp` with `trial.toml` = `toml` (`{bag}` replaced
/// by the fixture's absolute path).
fn trial_dir(tmp: &Path, name: &str, bag: &Path, toml: &str) -> PathBuf {
    let d = tmp.join(name);
    std::fs::create_dir_all(&d).unwrap();
    let text = toml.replace("{bag}", &bag.display().to_string().replace('\\', "/"));
    std::fs::write(d.join("trial.toml"), text).unwrap();
    d
}

fn same_data(a: &Trial, b: &Trial) {
    assert_eq!(a.name, b.name);
    assert_eq!(a.title, b.title);
    assert_eq!(a.motion, b.motion);
    assert_eq!(a.force, b.force);
    assert_eq!(a.emg, b.emg);
    assert_eq!(a.bounds, b.bounds);
}

#[test]
fn wiping_bags_are_the_csv_recordings_number_for_number() {
    let bags = root().join("examples/data/wiping-bag");
    let csv = root().join("examples/data/wiping");
    for name in ["low", "high"] {
        let b = read_bag_trial(&bags.join(name), name, &ReadOptions::default()).unwrap();
        let c = read_trial(&csv.join(name), name).unwrap();
        same_data(&b, &c);
        assert!(b.motion.len() > 300 && b.emg.as_ref().unwrap().stream.len() > 3000);
    }
}

#[test]
fn wiping_bags_analyse_exactly_as_the_csv_recordings() {
    let load = |p: &Path| {
        let r = taskframe_core::recipe::Recipe::load(p).unwrap();
        taskframe_core::pipeline::analyze(&r).unwrap()
    };
    let a = load(&root().join("examples/data/wiping-bag/recipe.toml"));
    let b = load(&root().join("examples/data/wiping/recipe.toml"));
    assert_eq!(a.trials.len(), 2);
    for (x, y) in a.trials.iter().zip(&b.trials) {
        same_data(x, y);
    }
    assert_eq!(format!("{:?}", a.phase), format!("{:?}", b.phase));
    assert_eq!(format!("{:?}", a.strategy), format!("{:?}", b.strategy));
    assert_eq!(
        format!("{:?}", a.segmentation),
        format!("{:?}", b.segmentation)
    );
}

const LOW_TOML: &str = r#"
[emg]
kind = "raw"
mvc = { PM = 0.3, LD = 0.3, AD = 0.3, PD = 0.3, BB = 0.3, TB = 0.3, FC = 0.3, EC = 0.3 }

[bag]
path = "{bag}"
pose = "/tool/pose"
wrench = "/ft/wrench"
emg = "/emg"
emg_channels = ["PM", "LD", "AD", "PD", "BB", "TB", "FC", "EC"]
orientation = false
torque = false
"#;

#[test]
fn zstd_and_lz4_chunks_read_as_the_csv_recording() {
    let tmp = tempfile::tempdir().unwrap();
    let csv = read_trial(&root().join("examples/data/wiping/low"), "low").unwrap();
    for f in ["wiping-low-zstd.mcap", "wiping-low-lz4.mcap"] {
        let d = trial_dir(tmp.path(), f, &fixture(f), LOW_TOML);
        let b = read_bag_trial(&d, "low", &ReadOptions::default()).unwrap();
        assert_eq!(b.motion, csv.motion, "{f}");
        assert_eq!(b.force, csv.force, "{f}");
        assert_eq!(
            b.emg.unwrap().stream,
            csv.emg.as_ref().unwrap().stream,
            "{f}"
        );
    }
}

fn kin(tmp: &Path, name: &str, pose: &str, extra: &str) -> Trial {
    let toml = format!("{extra}\n[bag]\npath = \"{{bag}}\"\n{pose}\nwrench = \"/ft/wrench\"\n");
    let d = trial_dir(tmp, name, &fixture("kinematics.mcap"), &toml);
    read_bag_trial(&d, name, &ReadOptions::default()).unwrap()
}

fn close(a: &Trial, b: &Trial, tol: f64) {
    assert_eq!(a.motion.t, b.motion.t);
    assert_eq!(a.motion.names, b.motion.names);
    for (ca, cb) in a.motion.columns.iter().zip(&b.motion.columns) {
        for (x, y) in ca.iter().zip(cb) {
            assert!((x - y).abs() <= tol, "{x} vs {y}");
        }
    }
    assert_eq!(a.force, b.force);
}

#[test]
fn joint_state_pose_by_forward_kinematics_equals_pose_stamped() {
    let tmp = tempfile::tempdir().unwrap();
    let p = kin(tmp.path(), "p", "pose = \"/tool/pose\"", "");
    let j = kin(
        tmp.path(),
        "j",
        "joints = \"/joint_states\"",
        "[robot]\nmodel = \"lwr4plus\"\n",
    );
    assert_eq!(p.motion.len(), 200);
    assert_eq!(p.motion.names, ["x", "y", "z", "rx", "ry", "rz"]);
    close(&p, &j, 1e-9);
    // The arm moves: the check is not on a constant.
    let x = p.motion.column("x").unwrap();
    assert!(
        x.iter().cloned().fold(f64::MIN, f64::max) - x.iter().cloned().fold(f64::MAX, f64::min)
            > 0.01
    );
}

#[test]
fn joint_state_with_a_bundled_tool_gives_its_tool_centre_point() {
    let tmp = tempfile::tempdir().unwrap();
    let flange = kin(
        tmp.path(),
        "f",
        "joints = \"/joint_states\"",
        "[robot]\nmodel = \"lwr4plus\"\n",
    );
    let tcp = kin(
        tmp.path(),
        "s",
        "joints = \"/joint_states\"",
        "[robot]\nmodel = \"lwr4plus\"\ntool = \"sponge\"\n",
    );
    let off = taskframe_robot_model::tools::tool("sponge")
        .unwrap()
        .tcp
        .translation
        .vector;
    assert!(off.norm() > 0.01);
    let c = |t: &Trial, n: &str, k: usize| t.motion.column(n).unwrap()[k];
    for k in [0, 99, 199] {
        // p_tcp = p_flange + R_flange · tcp (rotation vector of the flange).
        let r = nalgebra::Vector3::new(
            c(&flange, "rx", k),
            c(&flange, "ry", k),
            c(&flange, "rz", k),
        );
        let rot = nalgebra::Rotation3::from_scaled_axis(r);
        let p = nalgebra::Vector3::new(c(&flange, "x", k), c(&flange, "y", k), c(&flange, "z", k))
            + rot * off;
        for (i, n) in ["x", "y", "z"].iter().enumerate() {
            assert!((c(&tcp, n, k) - p[i]).abs() < 1e-12, "{n} {k}");
        }
    }
    // An unknown tool names the known ones, at its line.
    let d = trial_dir(
        tmp.path(),
        "u",
        &fixture("kinematics.mcap"),
        "[robot]\nmodel = \"lwr4plus\"\ntool = \"mop\"\n[bag]\npath = \"{bag}\"\njoints = \"/joint_states\"\nwrench = \"/ft/wrench\"\n",
    );
    let e = read_bag_trial(&d, "u", &ReadOptions::default())
        .unwrap_err()
        .to_string();
    assert!(e.contains("trial.toml:3") && e.contains("sponge"), "{e}");
}

#[test]
fn tf_pose_through_a_static_transform_equals_pose_stamped() {
    let tmp = tempfile::tempdir().unwrap();
    let p = kin(tmp.path(), "p", "pose = \"/tool/pose_world\"", "");
    let t = kin(tmp.path(), "t", "tf = [\"world\", \"tool\"]", "");
    close(&p, &t, 1e-9);
    // Directly on the moving edge too.
    let p = kin(tmp.path(), "p2", "pose = \"/tool/pose\"", "");
    let t = kin(tmp.path(), "t2", "tf = [\"lwr_base_link\", \"tool\"]", "");
    close(&p, &t, 1e-12);
}

#[test]
fn float32_emg_torques_and_log_time() {
    let tmp = tempfile::tempdir().unwrap();
    let toml = "[emg]\nkind = \"raw\"\nmvc = { A = 1.0, B = 1.0 }\n[bag]\npath = \"{bag}\"\npose = \"/tool/pose\"\nwrench = \"/ft/wrench\"\nemg = \"/emg32\"\nemg_channels = [\"A\", \"B\"]\nstamp = \"log\"\n";
    let d = trial_dir(tmp.path(), "e", &fixture("kinematics.mcap"), toml);
    let t = read_bag_trial(&d, "e", &ReadOptions::default()).unwrap();
    let e = t.emg.unwrap().stream;
    assert_eq!(e.len(), 2000);
    assert_eq!(e.t[1], 0.001);
    // Float32 entries widened exactly.
    let k = 123;
    assert_eq!(
        e.columns[0][k],
        (0.01 * (0.05 * k as f64).sin()) as f32 as f64
    );
    assert_eq!(t.force.names, ["fx", "fy", "fz", "tx", "ty", "tz"]);
    assert_eq!(t.force.columns[4][10], -0.2);
    assert_eq!(t.force.t[10], 0.1);
}

fn err(name: &str, toml: &str, fixture_name: &str) -> String {
    let tmp = tempfile::tempdir().unwrap();
    let d = trial_dir(tmp.path(), name, &fixture(fixture_name), toml);
    let e = read_bag_trial(&d, name, &ReadOptions::default()).unwrap_err();
    e.to_string()
}

const SMALL: &str = "[bag]\npath = \"{bag}\"\npose = \"/tool/pose\"\nwrench = \"/ft/wrench\"\n";

#[test]
fn missing_topic_lists_the_topics_present_with_their_types() {
    let e = err("m", &SMALL.replace("/ft/wrench", "/ft/nope"), "small.mcap");
    assert!(e.contains("small.mcap"), "{e}");
    assert!(e.contains("`/ft/nope`"), "{e}");
    assert!(
        e.contains("/ft/wrench (geometry_msgs/msg/WrenchStamped, 50 messages)"),
        "{e}"
    );
    assert!(e.contains("/emg (std_msgs/msg/Float64MultiArray"), "{e}");
}

#[test]
fn wrong_type_names_topic_and_types() {
    let e = err(
        "w",
        &SMALL
            .replace("pose = \"/tool/pose\"", "pose = \"/ft/wrench\"")
            .replace("wrench = \"/ft/wrench\"", "wrench = \"/tool/pose\""),
        "small.mcap",
    );
    assert!(e.contains("small.mcap"), "{e}");
    assert!(
        e.contains(
            "has type `geometry_msgs/msg/PoseStamped`; expected geometry_msgs/msg/WrenchStamped"
        ) || e.contains(
            "has type `geometry_msgs/msg/WrenchStamped`; expected geometry_msgs/msg/PoseStamped"
        ),
        "{e}"
    );
}

#[test]
fn truncated_chunk_is_an_error_naming_the_last_message() {
    let e = err("t", SMALL, "truncated.mcap");
    assert!(e.contains("truncated.mcap"), "{e}");
    assert!(e.contains("truncated or corrupt"), "{e}");
    assert!(e.contains("index"), "{e}");
}

#[test]
fn stamps_out_of_order_name_the_message() {
    let e = err("u", SMALL, "unordered.mcap");
    assert!(e.contains("unordered.mcap (`/tool/pose`)"), "{e}");
    // Message 5 was stamped 10 ms late, as late as message 6.
    assert!(e.contains("message 6 "), "{e}");
    assert!(e.contains("strictly increasing"), "{e}");
}

/// A bag of one message per chunk (zstd), so that every pair of
/// consecutive messages of a topic lies in two chunks decoded apart;
/// pose message `late` (if any) gets its predecessor's stamp.
fn one_message_per_chunk(path: &Path, late: Option<usize>) {
    use taskframe_data_rosbag2::cdr;
    use taskframe_data_rosbag2::read::{POSE_STAMPED, WRENCH_STAMPED};
    let f = std::io::BufWriter::new(std::fs::File::create(path).unwrap());
    let mut w = mcap::WriteOptions::new()
        .compression(Some(mcap::Compression::Zstd))
        .chunk_size(Some(1))
        .profile("ros2")
        .create(f)
        .unwrap();
    let none = std::collections::BTreeMap::new();
    let sp = w.add_schema(POSE_STAMPED, "ros2msg", b"").unwrap();
    let sw = w.add_schema(WRENCH_STAMPED, "ros2msg", b"").unwrap();
    let cp = w.add_channel(sp, "/tool/pose", "cdr", &none).unwrap();
    let cw = w.add_channel(sw, "/ft/wrench", "cdr", &none).unwrap();
    for k in 0..10u32 {
        let log = 1_000_000_000 + 10_000_000 * k as u64;
        let stamp = |k: u32| 1_000_000_000 + 10_000_000 * k as i64;
        let ks = if Some(k as usize) == late { k - 1 } else { k };
        let x = k as f64 * 0.25;
        let pose = cdr::encode_pose(stamp(ks), "task", [x, 0.5, -x], [1.0, 0.0, 0.0, 0.0]);
        let wrench = cdr::encode_wrench(stamp(k), "task", [x, 1.0, -2.0], [0.0, x, 0.0]);
        for (chan, data, t) in [(cp, pose, log), (cw, wrench, log + 1)] {
            let header = mcap::records::MessageHeader {
                channel_id: chan,
                sequence: k,
                log_time: t,
                publish_time: t,
            };
            w.write_to_known_channel(&header, &data).unwrap();
        }
    }
    w.finish().unwrap();
}

#[test]
fn stamps_out_of_order_across_chunks_name_the_message() {
    let tmp = tempfile::tempdir().unwrap();
    let good = tmp.path().join("good.mcap");
    one_message_per_chunk(&good, None);
    let d = trial_dir(tmp.path(), "g", &good, SMALL);
    let t = read_bag_trial(&d, "g", &ReadOptions::default()).unwrap();
    assert_eq!(t.motion.len(), 10);
    assert_eq!(t.force.len(), 10);
    // t from the earliest log time; position x = 0.25 k.
    assert_eq!(t.motion.t[3], 0.03);
    assert_eq!(t.motion.columns[0][3], 0.75);
    assert_eq!(t.force.columns[1][9], 1.0);

    let bad = tmp.path().join("late.mcap");
    one_message_per_chunk(&bad, Some(6));
    let d = trial_dir(tmp.path(), "l", &bad, SMALL);
    let e = read_bag_trial(&d, "l", &ReadOptions::default())
        .unwrap_err()
        .to_string();
    assert!(e.contains("late.mcap (`/tool/pose`)"), "{e}");
    assert!(e.contains("message 6 "), "{e}");
    assert!(e.contains("strictly increasing"), "{e}");
}

#[test]
fn nan_names_the_message_and_field() {
    let e = err("n", SMALL, "nan.mcap");
    assert!(e.contains("nan.mcap (`/ft/wrench`)"), "{e}");
    assert!(e.contains("message 7 "), "{e}");
    assert!(e.contains("fx = NaN"), "{e}");
}

#[test]
fn short_payload_names_the_message_and_field() {
    let e = err("s", SMALL, "short.mcap");
    assert!(e.contains("short.mcap (`/ft/wrench`)"), "{e}");
    assert!(e.contains("message 3 "), "{e}");
    assert!(
        e.contains("CDR payload") && e.contains("header.frame_id"),
        "{e}"
    );
}

#[test]
fn manifest_errors_name_key_and_line() {
    let tmp = tempfile::tempdir().unwrap();
    let cases = [
        ("[bag]\npath = \"{bag}\"\nwrench = \"/ft/wrench\"\n", "needs the tool pose"),
        ("[bag]\npath = \"{bag}\"\npose = \"/tool/pose\"\nwrench = \"/ft/wrench\"\nposes = 1\n", "unknown field `poses`"),
        ("[bag]\npath = \"{bag}\"\njoints = \"/joint_states\"\nwrench = \"/ft/wrench\"\n", "[robot] model"),
        ("[bag]\npath = \"{bag}\"\npose = \"/tool/pose\"\nwrench = \"/ft/wrench\"\nemg = \"/emg\"\n", "emg_channels"),
        ("[bag]\npath = \"{bag}\"\npose = \"/tool/pose\"\nwrench = \"/ft/wrench\"\nstamp = \"wall\"\n", "unknown variant `wall`"),
        ("name = \"x\"\n", "no [bag] table"),
        ("[bag]\npath = \"{bag}\"\ntf = [\"world\", \"nowhere\"]\nwrench = \"/ft/wrench\"\n", "frame `nowhere` has no parent"),
    ];
    for (i, (toml, want)) in cases.iter().enumerate() {
        let d = trial_dir(
            tmp.path(),
            &format!("c{i}"),
            &fixture("kinematics.mcap"),
            toml,
        );
        let e = read_bag_trial(&d, "c", &ReadOptions::default())
            .unwrap_err()
            .to_string();
        assert!(e.contains(want), "case {i}: {e}");
        assert!(
            e.contains("trial.toml") || e.contains("kinematics.mcap"),
            "case {i}: {e}"
        );
    }
    // Line numbers of the recording-format tables survive the [bag] table.
    let d = trial_dir(
        tmp.path(),
        "seg",
        &fixture("small.mcap"),
        &format!("{SMALL}\n[segments]\nbounds = [[0.1, 9.0]]\n"),
    );
    let e = read_bag_trial(&d, "s", &ReadOptions::default())
        .unwrap_err()
        .to_string();
    assert!(e.contains("trial.toml:7"), "{e}");
    assert!(e.contains("outside the recording"), "{e}");
}

#[test]
fn several_trials_in_parallel_in_recipe_order() {
    let bags = root().join("examples/data/wiping-bag");
    let list = vec![
        ("high".to_string(), bags.join("high")),
        ("low".to_string(), bags.join("low")),
    ];
    let t = read_bag_trials(&list).unwrap();
    assert_eq!(t[0].name, "high");
    assert_eq!(t[1].name, "low");
}

#[test]
fn shortest_numbers_read_back_bit_identical() {
    use proptest::prelude::*;
    let mut runner = proptest::test_runner::TestRunner::default();
    runner
        .run(&any::<u64>(), |bits| {
            let x = f64::from_bits(bits);
            if x.is_finite() {
                let mut s = String::new();
                taskframe_core::recording::push_number(&mut s, x);
                prop_assert_eq!(s.parse::<f64>().unwrap().to_bits(), bits);
                let plain = format!("{x}");
                prop_assert!(s.len() <= plain.len());
            }
            Ok(())
        })
        .unwrap();
    let mut s = String::new();
    for x in [2.41e-25, 0.001, 1.0, -0.5, 1e16, 123.456] {
        taskframe_core::recording::push_number(&mut s, x);
        s.push(' ');
    }
    assert_eq!(s, "2.41e-25 1e-3 1 -0.5 1e16 123.456 ");
}

/// The same file without its summary section (the footer's summary_start
/// set to 0, which the MCAP specification reads as "no summary"): read by
/// the one-pass reader instead of the parallel one; the trial is the same,
/// bit for bit, and the same as the CSV recording.
#[test]
fn without_a_summary_the_one_pass_reader_gives_the_same_trial() {
    let tmp = tempfile::tempdir().unwrap();
    let csv = read_trial(&root().join("examples/data/wiping/low"), "low").unwrap();
    for f in ["wiping-low-zstd.mcap", "wiping-low-lz4.mcap"] {
        let mut bytes = std::fs::read(fixture(f)).unwrap();
        let n = bytes.len();
        // Footer record: opcode 0x02, length 20, summary_start, ..., magic.
        assert_eq!(bytes[n - 8 - 29], 0x02, "{f}: footer");
        let at = n - 8 - 20;
        assert_ne!(bytes[at..at + 8], [0; 8], "{f}: the fixture has a summary");
        bytes[at..at + 16].fill(0);
        let plain = tmp.path().join(format!("plain-{f}"));
        std::fs::write(&plain, &bytes).unwrap();
        let a = read_bag_trial(
            &trial_dir(tmp.path(), &format!("a-{f}"), &fixture(f), LOW_TOML),
            "low",
            &ReadOptions::default(),
        )
        .unwrap();
        let b = read_bag_trial(
            &trial_dir(tmp.path(), &format!("b-{f}"), &plain, LOW_TOML),
            "low",
            &ReadOptions::default(),
        )
        .unwrap();
        assert_eq!(a.motion, b.motion, "{f}");
        assert_eq!(a.force, b.force, "{f}");
        assert_eq!(a.emg, b.emg, "{f}");
        assert_eq!(b.motion, csv.motion, "{f}");
    }
}
