//! `taskframe run` writes run.mcap (read back with the `mcap` crate);
//! `taskframe convert` both ways; a bad bag writes nothing.

use std::path::{Path, PathBuf};
use std::process::{Command, Output};

fn bin() -> Command {
    Command::new(taskframe_tests::taskframe_bin())
}
fn root() -> PathBuf {
    Path::new(env!("CARGO_MANIFEST_DIR")).join("..")
}
fn ok(o: &Output) {
    assert!(o.status.success(), "{}", String::from_utf8_lossy(&o.stderr));
}

/// Runs `taskframe run --quiet` on examples/wiping.toml with its execution
/// part replaced by `execution` (written next to the examples as
/// `.{tag}-{pid}.toml`, so the trial paths resolve, and removed after), into
/// `dir/run`; returns the output directory and the process output.
fn run_wiping_with(dir: &std::path::Path, tag: &str, execution: &str) -> (PathBuf, Output) {
    let full = std::fs::read_to_string(root().join("examples/wiping.toml")).unwrap();
    let text = full[..full.find("# ---- execution").unwrap()].to_string() + execution;
    let recipe = root()
        .join("examples")
        .join(format!(".{tag}-{}.toml", std::process::id()));
    std::fs::write(&recipe, text).unwrap();
    let out = dir.join("run");
    let o = bin()
        .args([
            "run".as_ref(),
            recipe.as_os_str(),
            "--out".as_ref(),
            out.as_os_str(),
            "--quiet".as_ref(),
        ])
        .output()
        .unwrap();
    let _ = std::fs::remove_file(&recipe);
    (out, o)
}

#[test]
fn run_mcap_has_every_channel_one_message_per_cycle_equal_to_the_csv() {
    let d = tempfile::tempdir().unwrap();
    let (out, o) = run_wiping_with(
        d.path(),
        "run-mcap-test",
        "\n[run]\nduration_s = 1.5\napproach_s = 0.5\n\n[robot]\nplugin = \"sim-point-mass\"\nstart_xyz = [0.0, 0.0, 0.01]\n",
    );
    ok(&o);
    let csv = std::fs::read_to_string(out.join("timeseries.csv")).unwrap();
    let mut lines = csv.lines();
    let header: Vec<&str> = lines.next().unwrap().split(',').collect();
    let rows: Vec<Vec<&str>> = lines.map(|l| l.split(',').collect()).collect();
    assert!(rows.len() > 1000);
    let col = |name: &str| header.iter().position(|h| *h == name).unwrap();

    let bytes = std::fs::read(out.join("run.mcap")).unwrap();
    let mut per_topic: std::collections::BTreeMap<String, Vec<(u64, serde_json::Value)>> =
        Default::default();
    for m in mcap::MessageStream::new(&bytes).unwrap() {
        let m = m.unwrap();
        assert_eq!(m.channel.message_encoding, "json");
        let schema = m.channel.schema.as_ref().unwrap();
        assert_eq!(schema.encoding, "jsonschema");
        let _: serde_json::Value = serde_json::from_slice(&schema.data).unwrap();
        let v: serde_json::Value = serde_json::from_slice(&m.data).unwrap();
        per_topic
            .entry(m.channel.topic.clone())
            .or_default()
            .push((m.log_time, v));
    }
    // A point mass has no base: no base -> task transform.
    assert!(!per_topic.contains_key("/tf_static"));
    for t in taskframe_run_mcap::TOPICS {
        if t == "/events" || t == "/tf_static" {
            continue; // present when the run has events / a robot base
        }
        assert_eq!(per_topic[t].len(), rows.len(), "{t}: one message per cycle");
    }
    let f = |s: &str| s.parse::<f64>().unwrap();
    for (k, row) in rows.iter().enumerate() {
        let t = f(row[0]);
        assert_eq!(per_topic["/pose"][k].0, (t * 1e9).round() as u64);
        for (topic, prefix) in [
            ("/pose", ""),
            ("/pose_ref", ""),
            ("/wrench", "f"),
            ("/wrench_ref", "f"),
            ("/stiffness", "k_"),
            ("/cmd_wrench", "cmd_f"),
        ] {
            let v = &per_topic[topic][k].1;
            for a in ["x", "y", "z"] {
                let (key, csv_col) = match topic {
                    "/pose" => (a.to_string(), a.to_string()),
                    "/pose_ref" => (a.to_string(), format!("{a}_ref")),
                    "/wrench" => (format!("f{a}"), format!("f{a}")),
                    "/wrench_ref" => (format!("f{a}"), format!("f{a}_ref")),
                    "/stiffness" => (format!("k_{a}"), format!("k_{a}")),
                    _ => (format!("f{a}"), format!("cmd_f{a}")),
                };
                let _ = prefix;
                let want = f(row[col(&csv_col)]);
                assert_eq!(
                    v[&key].as_f64().unwrap().to_bits(),
                    want.to_bits(),
                    "{topic} {key} row {k}"
                );
            }
        }
        assert_eq!(per_topic["/phase"][k].1["phase"], row[1]);
        let tf = &per_topic["/tf"][k].1;
        assert_eq!(tf["parent_frame_id"], "task");
        assert_eq!(tf["translation"]["x"].as_f64().unwrap(), f(row[col("x")]));
    }
    // Shortest numbers: the file is much smaller than `{}` formatting.
    let mut plain = 0usize;
    for row in &rows {
        plain += row[0].len() + row[1].len() + 2;
        for c in &row[2..] {
            plain += format!("{}", f(c)).len() + 1;
        }
    }
    let now = csv.len() - header.join(",").len();
    eprintln!("timeseries.csv: {now} bytes; with {{}} formatting {plain}");
    assert!(now <= plain);
}

/// The pose of a `foxglove.FrameTransform` message.
fn frame(v: &serde_json::Value) -> nalgebra::Isometry3<f64> {
    let t = &v["translation"];
    let r = &v["rotation"];
    let g = |v: &serde_json::Value, k: &str| v[k].as_f64().unwrap();
    nalgebra::Isometry3::from_parts(
        nalgebra::Translation3::new(g(t, "x"), g(t, "y"), g(t, "z")),
        nalgebra::UnitQuaternion::new_normalize(nalgebra::Quaternion::new(
            g(r, "w"),
            g(r, "x"),
            g(r, "y"),
            g(r, "z"),
        )),
    )
}

#[test]
fn run_mcap_tf_chain_base_task_tool_is_the_forward_kinematics() {
    // The sim-lwr's start joint angles, chosen here (by inverse kinematics
    // of the default start pose), so that the test knows q and can compute
    // the TCP in the base by forward kinematics.
    let mut model = taskframe_robot_model::lwr4plus();
    model.set_tool(taskframe_robot_model::tools::tool("sponge").unwrap().tcp);
    let rpy = |r: f64, p: f64, y: f64| nalgebra::UnitQuaternion::from_euler_angles(r, p, y);
    let t_bt = nalgebra::Isometry3::from_parts(
        nalgebra::Translation3::new(0.55, 0.05, 0.3),
        rpy(0.0, 0.0, 0.3),
    );
    let start = nalgebra::Isometry3::from_parts(
        nalgebra::Translation3::new(0.0, 0.0, 0.02),
        rpy(std::f64::consts::PI, 0.0, std::f64::consts::PI),
    );
    let seed = [0.0, -0.6, 0.0, 1.4, 0.0, -1.1, 0.0];
    let q = model
        .inverse_kinematics(&(t_bt * start), &seed, &Default::default())
        .unwrap()
        .q;
    let q: Vec<f64> = q.iter().copied().collect();
    let fk = model.forward_kinematics(&q).unwrap();

    let d = tempfile::tempdir().unwrap();
    let execution = format!(
            "\n[run]\nduration_s = 0.2\napproach_s = 0.2\n\n[robot]\nplugin = \"sim-lwr\"\ntool = \"sponge\"\ntask_frame_xyz = [0.55, 0.05, 0.3]\ntask_frame_rpy = [0.0, 0.0, 0.3]\nstart_q = {:?}\n\n[environment]\nplugin = \"plane\"\n",
            q.iter().collect::<Vec<_>>()
        );
    let (out, o) = run_wiping_with(d.path(), "run-mcap-tf-test", &execution);
    // A short run may end without contact; the record is written either way.
    assert!(
        out.join("run.mcap").exists(),
        "{}",
        String::from_utf8_lossy(&o.stderr)
    );
    let bytes = std::fs::read(out.join("run.mcap")).unwrap();
    let mut tf_static = Vec::new();
    let mut tf = Vec::new();
    for m in mcap::MessageStream::new(&bytes).unwrap() {
        let m = m.unwrap();
        let v: serde_json::Value = serde_json::from_slice(&m.data).unwrap();
        match m.channel.topic.as_str() {
            "/tf_static" => tf_static.push(v),
            "/tf" => tf.push(v),
            _ => {}
        }
    }
    assert_eq!(tf_static.len(), 1, "one base -> task transform");
    assert_eq!(tf_static[0]["parent_frame_id"], "base");
    assert_eq!(tf_static[0]["child_frame_id"], "task");
    assert_eq!(tf[0]["parent_frame_id"], "task");
    assert_eq!(tf[0]["child_frame_id"], "tool");
    let base_task = frame(&tf_static[0]);
    assert!((base_task.translation.vector - t_bt.translation.vector).norm() < 1e-12);
    assert!(base_task.rotation.angle_to(&t_bt.rotation) < 1e-12);
    // The first cycle: the robot at its start joint angles q.
    let chain = base_task * frame(&tf[0]);
    let dp = (chain.translation.vector - fk.translation.vector).norm();
    let dr = chain.rotation.angle_to(&fk.rotation);
    assert!(
        dp < 1e-9 && dr < 1e-9,
        "base -> task -> tool vs FK(q): {dp} m, {dr} rad"
    );
    // report.json holds the same frames.
    let report: serde_json::Value =
        serde_json::from_str(&std::fs::read_to_string(out.join("report.json")).unwrap()).unwrap();
    let e = &report["execution"];
    let tr = e["task_frame_in_base"]["translation"].as_array().unwrap();
    assert_eq!(tr[0].as_f64().unwrap(), base_task.translation.x);
    assert!(e["start_pose_in_task_frame"]["rotation_xyzw"].is_array());
    // Later cycles: the tool moves in the task frame, the chain stays a
    // rigid motion (unit rotation).
    let last = base_task * frame(tf.last().unwrap());
    assert!((last.rotation.norm() - 1.0).abs() < 1e-12);
}

#[test]
fn convert_csv_to_bag_and_back_is_the_same_trial() {
    let d = tempfile::tempdir().unwrap();
    let src = root().join("examples/data/wiping/low");
    let bag = d.path().join("low-bag");
    ok(&bin()
        .args([
            "convert".as_ref(),
            src.as_os_str(),
            "--to".as_ref(),
            "bag".as_ref(),
            "--out".as_ref(),
            bag.as_os_str(),
        ])
        .output()
        .unwrap());
    assert!(bag.join("bag/metadata.yaml").is_file());
    let back = d.path().join("low");
    ok(&bin()
        .args([
            "convert".as_ref(),
            bag.as_os_str(),
            "--to".as_ref(),
            "csv".as_ref(),
            "--out".as_ref(),
            back.as_os_str(),
        ])
        .output()
        .unwrap());
    let a = taskframe_data_recorded::read_trial(&src, "low").unwrap();
    let b = taskframe_data_recorded::read_trial(&back, "low").unwrap();
    assert_eq!(a.motion, b.motion);
    assert_eq!(a.force, b.force);
    assert_eq!(a.emg, b.emg);
    assert_eq!(a.bounds, b.bounds);
    // The shipped bag converts to the CSV recording it was made from.
    let c = d.path().join("high");
    ok(&bin()
        .args([
            "convert".as_ref(),
            root().join("examples/data/wiping-bag/high").as_os_str(),
            "--to".as_ref(),
            "csv".as_ref(),
            "--out".as_ref(),
            c.as_os_str(),
        ])
        .output()
        .unwrap());
    let x = taskframe_data_recorded::read_trial(&c, "high").unwrap();
    let y = taskframe_data_recorded::read_trial(&root().join("examples/data/wiping/high"), "high")
        .unwrap();
    assert_eq!(x.motion, y.motion);
    assert_eq!(x.emg, y.emg);
}

#[test]
fn a_bad_bag_fails_and_writes_nothing() {
    let d = tempfile::tempdir().unwrap();
    let trial = d.path().join("t");
    std::fs::create_dir_all(&trial).unwrap();
    let nan = root().join("data/rosbag2/tests/data/nan.mcap");
    std::fs::write(
        trial.join("trial.toml"),
        format!(
            "[bag]\npath = {:?}\npose = \"/tool/pose\"\nwrench = \"/ft/wrench\"\n",
            nan.display().to_string()
        ),
    )
    .unwrap();
    let recipe = d.path().join("r.toml");
    std::fs::write(&recipe, "name = \"bad\"\n[data]\nplugin = \"rosbag2\"\ntrials = [\"t\"]\n[segmenter]\nplugin = \"manual\"\n").unwrap();
    let out = d.path().join("out");
    let o = bin()
        .args([
            "analyze".as_ref(),
            recipe.as_os_str(),
            "--plot".as_ref(),
            out.as_os_str(),
        ])
        .output()
        .unwrap();
    assert!(!o.status.success());
    let err = String::from_utf8_lossy(&o.stderr);
    assert!(
        err.contains("nan.mcap (`/ft/wrench`)") && err.contains("message 7"),
        "{err}"
    );
    assert!(!out.exists());
    let csv = d.path().join("csv");
    let o = bin()
        .args([
            "convert".as_ref(),
            trial.as_os_str(),
            "--to".as_ref(),
            "csv".as_ref(),
            "--out".as_ref(),
            csv.as_os_str(),
        ])
        .output()
        .unwrap();
    assert!(!o.status.success());
    assert!(!csv.exists());
}

/// `taskframe convert` takes its formats from the registry: an unknown
/// `--to` lists the registered ones, and an input no other format
/// recognises (a CSV trial converted `--to csv`, a directory without a
/// trial.toml) says what was tried; neither writes anything.
#[test]
fn convert_names_unknown_formats_and_unrecognised_inputs() {
    let d = tempfile::tempdir().unwrap();
    let csv_trial = root().join("examples/data/wiping/low");
    let convert = |input: &Path, to: &str, out: &Path| {
        bin()
            .args([
                "convert".as_ref(),
                input.as_os_str(),
                "--to".as_ref(),
                to.as_ref(),
                "--out".as_ref(),
                out.as_os_str(),
            ])
            .output()
            .unwrap()
    };
    let out = d.path().join("a");
    let o = convert(&csv_trial, "bga", &out);
    let err = String::from_utf8_lossy(&o.stderr);
    assert!(!o.status.success());
    assert!(
        err.contains("convert: --to: unknown format plugin `bga`; registered: bag, csv (did you mean `bag`?)"),
        "{err}"
    );
    assert!(!out.exists());
    let o = convert(&csv_trial, "csv", &out);
    let err = String::from_utf8_lossy(&o.stderr);
    assert!(!o.status.success());
    assert!(
        err.contains("not a trial directory of a format other than `csv` (tried: bag)"),
        "{err}"
    );
    assert!(!out.exists());
    let empty = d.path().join("empty");
    std::fs::create_dir(&empty).unwrap();
    let o = convert(&empty, "bag", &out);
    let err = String::from_utf8_lossy(&o.stderr);
    assert!(!o.status.success());
    assert!(err.contains("(tried: csv)"), "{err}");
    assert!(!out.exists());
}
