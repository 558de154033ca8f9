//! `taskframe record` (kinesthetic teaching, docs/kinesthetic.md) against
//! `taskframe fri-emulator` with the simulated demonstrator guiding the
//! arm ([robot.emulator.guide]): the recorded trials analyse to the wiping
//! strategy, a lost link keeps the completed trials and names the cut one,
//! and bad input gets clear errors. Every socket is on an ephemeral port.

mod common;
use common::{analyze_json, bin, free_port, record};
use std::path::{Path, PathBuf};
use std::process::{Child, Command, Stdio};
use std::time::Duration;

/// examples/kinesthetic-wiping.toml with the client on `port`, the
/// emulator on an ephemeral port, shorter demonstrations, and `extra`
/// replacements applied.
fn recipe(dir: &Path, port: u16, extra: &[(&str, &str)]) -> PathBuf {
    let root = Path::new(env!("CARGO_MANIFEST_DIR")).join("../..");
    let mut t = std::fs::read_to_string(root.join("examples/kinesthetic-wiping.toml")).unwrap();
    let port_line = format!("bind = \"127.0.0.1\"\nport = {port}\nconnection_timeout_ms = 400\nconnect_timeout_s = 20.0\n");
    let client_line = format!("client = \"127.0.0.1:{port}\"");
    for (a, b) in [
        (
            "bind = \"127.0.0.1\"                # the client's address; port 30200\n",
            port_line.as_str(),
        ),
        ("client = \"127.0.0.1:30200\"", client_line.as_str()),
        ("bind = \"127.0.0.2:30200\"", "bind = \"127.0.0.1:0\""),
        ("demo_s = 6.0", "demo_s = 4.5"),
        ("rest_s = 2.0\nperiod_s", "rest_s = 1.5\nperiod_s"),
    ]
    .into_iter()
    .chain(extra.iter().copied())
    {
        assert!(t.contains(a), "the example has `{a}`");
        t = t.replacen(a, b, 1);
    }
    let p = dir.join("k.toml");
    std::fs::write(&p, t).unwrap();
    p
}

fn emulator(recipe: &Path) -> Child {
    Command::new(bin())
        .args(["fri-emulator".as_ref(), recipe.as_os_str()])
        .args(["--duration-s", "60"])
        .stdout(Stdio::piped())
        .stderr(Stdio::piped())
        .spawn()
        .unwrap()
}

#[test]
fn kinesthetic_wiping_is_recorded_and_analysed_to_the_wiping_strategy() {
    let dir = tempfile::tempdir().unwrap();
    let r = recipe(dir.path(), free_port(), &[]);
    let mut emu = emulator(&r);
    let out = dir.path().join("demos");
    let o = record(&r, &out);
    let _ = emu.wait();
    let text = String::from_utf8_lossy(&o.stdout).into_owned();
    let err = String::from_utf8_lossy(&o.stderr).into_owned();
    assert!(o.status.success(), "{text}\n{err}");
    // Split by rest: the two demonstrations, by name, and nothing cut.
    assert!(text.contains("recorded 2 trial(s)"), "{text}");
    assert!(!text.contains("was cut"), "{text}");
    assert!(
        text.contains("force: the controller's external joint torques"),
        "{text}"
    );
    assert!(text.contains("K_const"), "{text}");
    for t in ["low", "high"] {
        let m = std::fs::read_to_string(out.join(t).join("trial.toml")).unwrap();
        assert!(
            m.contains("[segments]") && m.contains("orientation = \"quaternion\""),
            "{m}"
        );
        let head = std::fs::read_to_string(out.join(t).join("motion.csv")).unwrap();
        assert!(head.starts_with("t,x,y,z,qw,qx,qy,qz\n"), "{}", &head[..60]);
    }
    // The reader's checks pass on every trial (the recording format), and
    // `taskframe analyze` reads them unchanged.
    for t in ["low", "high"] {
        taskframe_data_recorded::read_trial(&out.join(t), t).unwrap();
    }
    let j = analyze_json(&out.join("recipe.toml"));
    let axis = |n: &str| &j["axes"][n];
    for a in ["x", "y"] {
        assert_eq!(axis(a)["controller"], "position", "{a}: {}", axis(a));
    }
    let z = axis("z");
    assert_eq!(z["controller"], "force_offset", "{z}");
    assert_eq!(z["decided_by"], "condition1", "{z}");
    // Per-trial force offsets (trial order: low, high) within 10 % of the
    // guided levels (the tool pushes on the board: fz < 0).
    let per = z["reference"]["per_trial"]
        .as_array()
        .expect("per-trial offsets");
    for (f, level) in per.iter().zip([16.0, 28.0]) {
        let f = f.as_f64().unwrap();
        assert!(
            (f + level).abs() <= 0.1 * level,
            "offset {f} N against the guided {level} N"
        );
    }
    assert_eq!(per.len(), 2);
}

#[test]
fn a_lost_connection_keeps_the_completed_trials_and_names_the_cut_one() {
    let dir = tempfile::tempdir().unwrap();
    // Realtime pacing: the controller's clock runs on the wall clock, so
    // the test knows when the second demonstration is under way.
    let r = recipe(
        dir.path(),
        free_port(),
        &[
            ("pacing = \"lockstep\"", "pacing = \"realtime\""),
            (
                "trial_names = [\"low\", \"high\"]",
                "trial_names = [\"low\", \"high\"]\nemg = { file = \"emg.csv\", kind = \"raw\", mvc = { BB = 0.5, TB = 0.4 } }",
            ),
        ],
    );
    // An EMG recording made alongside, on the session clock (100 Hz).
    let mut emg = String::from("t,BB,TB\n");
    for k in 0..6000 {
        let t = k as f64 * 0.01;
        emg.push_str(&format!(
            "{t},{},{}\n",
            0.1 * (t * 40.0).sin(),
            0.05 * (t * 37.0).cos()
        ));
    }
    std::fs::write(dir.path().join("emg.csv"), emg).unwrap();
    let mut emu = emulator(&r);
    let out = dir.path().join("demos");
    let rec = Command::new(bin())
        .args([
            "record".as_ref(),
            r.as_os_str(),
            "--out".as_ref(),
            out.as_os_str(),
        ])
        .arg("--quiet")
        .stdin(Stdio::null())
        .stdout(Stdio::piped())
        .stderr(Stdio::piped())
        .spawn()
        .unwrap();
    // The controller disappears during the second demonstration: `low`
    // is written 0.8 s after its strokes (about 7.8 s), `high` moves from
    // about 9 s to 14 s.
    let deadline = std::time::Instant::now() + Duration::from_secs(90);
    while !out.join("low").exists() {
        assert!(
            std::time::Instant::now() < deadline,
            "trial `low` never written"
        );
        std::thread::sleep(Duration::from_millis(20));
    }
    std::thread::sleep(Duration::from_millis(3000));
    emu.kill().unwrap();
    let _ = emu.wait();
    let o = rec.wait_with_output().unwrap();
    let text = String::from_utf8_lossy(&o.stdout).into_owned();
    let err = String::from_utf8_lossy(&o.stderr).into_owned();
    assert!(!o.status.success(), "a lost link is a failure: {text}");
    assert!(err.contains("connection lost"), "{err}");
    assert!(err.contains("1 completed trial(s) kept"), "{err}");
    assert!(err.contains("trial `high` was cut"), "{err}");
    assert!(text.contains("trial `high` was cut"), "{text}");
    // The completed trial is whole and in the recipe; the cut one apart.
    // Its EMG is the recording's, cut to the trial's span.
    assert!(text.contains("EMG: recorded alongside"), "{text}");
    let low = taskframe_data_recorded::read_trial(&out.join("low"), "low").unwrap();
    let e = low.emg.as_ref().expect("EMG of trial low");
    assert_eq!(e.stream.names, ["BB", "TB"]);
    assert_eq!(e.mvc, [0.5, 0.4]);
    let (t0, t1) = (low.motion.t[0], *low.motion.t.last().unwrap());
    assert!(e.stream.t[0] >= t0 && *e.stream.t.last().unwrap() <= t1);
    assert!(e.stream.t[0] - t0 < 0.011 && t1 - e.stream.t.last().unwrap() < 0.011);
    assert!(out.join("incomplete/high/motion.csv").exists());
    assert!(!out.join("high").exists());
    let rt = std::fs::read_to_string(out.join("recipe.toml")).unwrap();
    assert!(rt.contains("trials = [\"low\"]"), "{rt}");
}

#[test]
fn bad_input_gets_clear_errors() {
    let dir = tempfile::tempdir().unwrap();
    // No robot answering.
    let port = free_port();
    let r = recipe(
        dir.path(),
        port,
        &[("connect_timeout_s = 20.0", "connect_timeout_s = 0.3")],
    );
    let o = record(&r, &dir.path().join("none"));
    let err = String::from_utf8_lossy(&o.stderr).into_owned();
    assert!(!o.status.success());
    assert!(err.contains("no FRI controller answered"), "{err}");
    assert!(
        !dir.path().join("none").exists(),
        "no output without a session"
    );
    // The output directory exists and is not empty.
    let full = dir.path().join("full");
    std::fs::create_dir_all(&full).unwrap();
    std::fs::write(full.join("x"), "keep").unwrap();
    let o = record(&r, &full);
    let err = String::from_utf8_lossy(&o.stderr).into_owned();
    assert!(err.contains("exists and is not empty"), "{err}");
    assert_eq!(std::fs::read_to_string(full.join("x")).unwrap(), "keep");
    // A segmenter that cannot give bounds.
    let r2 = recipe(
        dir.path(),
        port,
        &[("plugin = \"afo\"", "plugin = \"manual\"")],
    );
    let o = record(&r2, &dir.path().join("m"));
    let err = String::from_utf8_lossy(&o.stderr).into_owned();
    assert!(err.contains("segmenter") && err.contains("afo"), "{err}");
    // A bad guide key: the emulator names it and its line.
    let r3 = recipe(
        dir.path(),
        port,
        &[("levels_n = [16.0, 28.0]", "levels = [16.0, 28.0]")],
    );
    let line = std::fs::read_to_string(&r3)
        .unwrap()
        .lines()
        .position(|l| l.starts_with("levels = "))
        .unwrap()
        + 1;
    let o = Command::new(bin())
        .args([
            "fri-emulator".as_ref(),
            r3.as_os_str(),
            "--duration-s".as_ref(),
            "0.1".as_ref(),
        ])
        .output()
        .unwrap();
    let err = String::from_utf8_lossy(&o.stderr).into_owned();
    assert!(!o.status.success());
    assert!(
        err.contains("unknown field `levels`") && err.contains(&format!("k.toml:{line} (")),
        "{err}"
    );
    // A bad [robot.record] value names its key.
    let r4 = recipe(dir.path(), port, &[("rest_s = 0.8", "rest_s = -1.0")]);
    let o = record(&r4, &dir.path().join("r"));
    let err = String::from_utf8_lossy(&o.stderr).into_owned();
    assert!(err.contains("robot.record.rest_s"), "{err}");
}

/// `taskframe record` finds the recorder of the recipe's `[robot] plugin`:
/// a recipe without `[robot]`, and a robot without a recorder (the
/// simulated arm), are errors naming the robots that have one, with the
/// file and line; nothing is written.
#[test]
fn a_robot_without_a_recorder_is_an_error_naming_the_ones_with_one() {
    let dir = tempfile::tempdir().unwrap();
    let root = Path::new(env!("CARGO_MANIFEST_DIR")).join("../..");
    let out = dir.path().join("demos");
    let o = record(&root.join("examples/data/sawing/recipe.toml"), &out);
    let err = String::from_utf8_lossy(&o.stderr);
    assert!(!o.status.success());
    assert!(
        err.contains(
            "recipe.toml: `taskframe record` needs a [robot] table with plugin = \"kuka-fri\""
        ),
        "{err}"
    );
    assert!(!out.exists());
    let wiping = root.join("examples/wiping.toml");
    let line = std::fs::read_to_string(&wiping)
        .unwrap()
        .lines()
        .position(|l| l.starts_with("plugin = \"sim-lwr\""))
        .unwrap()
        + 1;
    let o = record(&wiping, &out);
    let err = String::from_utf8_lossy(&o.stderr);
    assert!(!o.status.success());
    assert!(
        err.contains("`taskframe record` records from a robot with a recorder: [robot] plugin = \"kuka-fri\", not \"sim-lwr\""),
        "{err}"
    );
    assert!(err.contains(&format!("wiping.toml:{line}")), "{err}");
    assert!(!out.exists());
}
