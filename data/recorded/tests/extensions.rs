//! The real-world extensions (docs/recording-format.md): forces in the
//! sensor or recording frame, F/T bias, a fixed recording-to-task
//! transform, and the merged layout.
//!
//! The known-answer recordings are built here: task-frame forces `f_T(t)`,
//! a tool orientation `R_WS(t)` turning at a constant rate about a fixed
//! axis (so slerp between samples is exact), a transform `R_TW, p_TW` and a
//! bias `b`; the sensor records `f_S = (R_TW R_WS)ᵀ f_T + b`. Reading must
//! give back `f_T` to 1e-9 N, on different and uneven clocks.

use nalgebra::{UnitQuaternion, Vector3};
use taskframe_core::recording::stream_csv;
use taskframe_core::trial::Stream;
use taskframe_data_recorded::frames::{from_rotvec, to_rotvec};
use taskframe_data_recorded::{read_trial, read_trial_with, Bias, BiasSpec, ReadOptions};

use crate::common::*;

const AXIS: [f64; 3] = [0.3, -0.5, 0.8];
const R_TW: [f64; 3] = [0.2, -0.4, 1.0];
const P_TW: [f64; 3] = [0.5, -1.0, 2.0];
const BIAS: [f64; 6] = [1.5, -0.7, 4.2, 0.05, -0.02, 0.01];
const REST_END: f64 = 0.5;

fn r_ws(t: f64) -> UnitQuaternion<f64> {
    from_rotvec(Vector3::from(AXIS).normalize() * (0.3 + 0.8 * t))
}
fn r_tw() -> UnitQuaternion<f64> {
    from_rotvec(Vector3::from(R_TW))
}
fn f_task(t: f64) -> [f64; 6] {
    if t < REST_END {
        return [0.0; 6];
    }
    [
        3.0 * (2.0 * t).sin(),
        -2.0 * t.cos(),
        -10.0 - t,
        0.1 * t,
        0.2,
        -0.3 * t.sin(),
    ]
}
fn p_rec(t: f64) -> Vector3<f64> {
    Vector3::new(0.2 * t.sin(), 0.1 * t, -0.05 * (3.0 * t).cos())
}
fn motion_times() -> Vec<f64> {
    // 100 Hz, uneven, spanning the force clock.
    (0..=230)
        .map(|k| -0.1 + k as f64 * 0.01 + 0.003 * (k as f64).sin())
        .collect()
}
fn force_times() -> Vec<f64> {
    // 250 Hz
    (0..=500).map(|k| k as f64 * 0.004).collect()
}

/// Writes a sensor-frame recording; `quat` picks the orientation columns.
fn sensor_recording(d: &Dir, quat: bool, bias_toml: &str) {
    let tm = motion_times();
    let names: &[&str] = if quat {
        &["x", "y", "z", "qw", "qx", "qy", "qz"]
    } else {
        &["x", "y", "z", "rx", "ry", "rz"]
    };
    let mut m = Stream::with_names(names);
    for &t in &tm {
        let p = p_rec(t);
        let q = r_ws(t);
        let mut row = vec![p.x, p.y, p.z];
        if quat {
            let c = q.quaternion();
            // write the other hemisphere at odd samples: same rotation
            let s = if (t * 100.0).round() as i64 % 2 == 0 {
                1.0
            } else {
                -1.0
            };
            row.extend([s * c.w, s * c.i, s * c.j, s * c.k]);
        } else {
            let r = to_rotvec(&q);
            row.extend([r.x, r.y, r.z]);
        }
        m.push(t, &row);
    }
    let mut f = Stream::with_names(&["fx", "fy", "fz", "tx", "ty", "tz"]);
    for t in force_times() {
        let ft = f_task(t);
        let rot = (r_tw() * r_ws(t)).inverse();
        let fs = rot * Vector3::new(ft[0], ft[1], ft[2]);
        let ts = rot * Vector3::new(ft[3], ft[4], ft[5]);
        f.push(
            t,
            &[
                fs.x + BIAS[0],
                fs.y + BIAS[1],
                fs.z + BIAS[2],
                ts.x + BIAS[3],
                ts.y + BIAS[4],
                ts.z + BIAS[5],
            ],
        );
    }
    d.put("motion.csv", &stream_csv(&m));
    d.put("force.csv", &stream_csv(&f));
    d.put(
        "trial.toml",
        &format!(
            "name = \"sensor\"\n\n[frames]\nforce = \"sensor\"\norientation = \"{}\"\n\n[transform]\nrotation = {R_TW:?}\ntranslation = {P_TW:?}\n\n{bias_toml}\n[segments]\nbounds = [[0.6, 1.2], [1.2, 1.9]]\n",
            if quat { "quaternion" } else { "rotvec" }
        ),
    );
}

/// Asserts the trial's forces, positions and orientations are the known
/// task-frame values.
fn assert_recovered(t: &taskframe_core::Trial) {
    let names = ["fx", "fy", "fz", "tx", "ty", "tz"];
    assert_eq!(t.force.names, names);
    let mut worst = 0.0f64;
    for (k, &tf) in t.force.t.iter().enumerate() {
        let want = f_task(tf);
        for c in 0..6 {
            worst = worst.max((t.force.columns[c][k] - want[c]).abs());
        }
    }
    assert!(worst < 1e-9, "force error {worst}");
    let mut worst_p = 0.0f64;
    let mut worst_r = 0.0f64;
    assert_eq!(t.motion.names, ["x", "y", "z", "rx", "ry", "rz"]);
    for (k, &tm) in t.motion.t.iter().enumerate() {
        let p = r_tw() * p_rec(tm) + Vector3::from(P_TW);
        let r = to_rotvec(&(r_tw() * r_ws(tm)));
        for c in 0..3 {
            worst_p = worst_p.max((t.motion.columns[c][k] - p[c]).abs());
            worst_r = worst_r.max((t.motion.columns[3 + c][k] - r[c]).abs());
        }
    }
    assert!(worst_p < 1e-9, "position error {worst_p}");
    assert!(worst_r < 1e-9, "orientation error {worst_r}");
}

const WINDOW: &str = "[bias]\nwindow = [0.0, 0.45]\n";
const OFFSETS: &str = "[bias]\noffsets = [1.5, -0.7, 4.2, 0.05, -0.02, 0.01]\n";

#[test]
fn sensor_frame_rotvec_with_bias_window_recovers_task_forces() {
    let d = Dir::empty();
    sensor_recording(&d, false, WINDOW);
    assert_recovered(&d.read().unwrap());
}

#[test]
fn sensor_frame_quaternion_with_offsets_recovers_task_forces() {
    let d = Dir::empty();
    sensor_recording(&d, true, OFFSETS);
    assert_recovered(&d.read().unwrap());
}

#[test]
fn without_bias_removal_the_forces_are_off() {
    let d = Dir::empty();
    sensor_recording(&d, false, "");
    let t = d.read().unwrap();
    // In the rest window the task force is zero; what is left is R b.
    let b = r_tw() * r_ws(0.0) * Vector3::new(BIAS[0], BIAS[1], BIAS[2]);
    assert!((t.force.columns[0][0] - b.x).abs() < 1e-9);
    assert!(b.norm() > 1.0);
}

#[test]
fn recipe_bias_overrides_the_manifest() {
    let d = Dir::empty();
    // manifest offsets are wrong; the recipe's window is right.
    sensor_recording(&d, false, "[bias]\noffsets = [9, 9, 9]\n");
    let wrong = d.read().unwrap();
    assert!((wrong.force.columns[0][0]).abs() > 1.0);
    let opts = ReadOptions {
        bias: Some(BiasSpec {
            bias: Bias::Window([0.0, 0.45]),
            at: taskframe_core::Location::file("recipe.toml").line(4),
        }),
        threads: 0,
    };
    assert_recovered(&read_trial_with(d.path(), "x", &opts).unwrap());
}

#[test]
fn recording_frame_forces_rotate_by_the_transform_only() {
    let d = Dir::base();
    d.put(
        "trial.toml",
        "[frames]\nforce = \"recording\"\n[transform]\nrotation = [0.0, 0.0, 1.5707963267948966]\n",
    );
    d.rm("emg.csv");
    let t = d.read().unwrap();
    // FORCE has f = (0, 0, fz); motion x along recording x → task y.
    assert!(t.force.columns[2]
        .iter()
        .zip([-1.0, -2.0, -3.0])
        .all(|(a, b)| (a - b).abs() < 1e-12));
    assert!((t.motion.columns[1][4] - 4.0).abs() < 1e-12);
    assert!(t.motion.columns[0][4].abs() < 1e-12);
    // With the default force frame ("task") the forces are left alone.
    d.put("trial.toml", "[transform]\nrotation = [0.0, 0.0, 1.0]\n");
    assert_eq!(d.read().unwrap().force.columns[2], [-1.0, -2.0, -3.0]);
}

#[test]
fn quaternion_transform_equals_rotvec_transform() {
    let q = r_tw();
    let c = q.quaternion();
    let a = Dir::empty();
    sensor_recording(&a, false, WINDOW);
    let text = std::fs::read_to_string(a.file("trial.toml"))
        .unwrap()
        .replace(
            &format!("rotation = {R_TW:?}"),
            &format!("rotation = [{:?}, {:?}, {:?}, {:?}]", c.w, c.i, c.j, c.k),
        );
    a.put("trial.toml", &text);
    assert_recovered(&a.read().unwrap());
}

#[test]
fn no_extension_keys_leave_the_data_bit_exact() {
    let d = Dir::base();
    d.put(
        "motion.csv",
        "t,x,y,z,rx,ry,rz\n0,0.1,0.2,0.3,0.4,0.5,0.6\n1,0.7,0.8,0.9,1.0,1.1,1.2\n",
    );
    d.put(
        "trial.toml",
        &format!("{MANIFEST}\n[frames]\nforce = \"task\"\n"),
    );
    let t = d.read().unwrap();
    assert_eq!(t.motion.column("rx").unwrap(), [0.4, 1.0]);
    assert_eq!(t.motion.column("x").unwrap(), [0.1, 0.7]);
}

// ---- merged layout ---------------------------------------------------------

#[test]
fn merged_layout_gives_the_same_trial_as_split() {
    let n = 400;
    let mut motion = Stream::with_names(&["x", "y", "z", "rx", "ry", "rz"]);
    let mut force = Stream::with_names(&["fx", "fy", "fz", "tx", "ty", "tz"]);
    let mut emg = Stream::with_names(&["PM", "LD"]);
    let mut merged = String::from("EC,fz,t,ty,x,fx,PM,y,rz,tz,z,unused,LD,rx,fy,tx,ry\n");
    for k in 0..n {
        let t = k as f64 / 150.0 + 1e-4 * (k as f64).cos();
        let v = |c: usize| ((k * 7 + c * 13) as f64 * 0.1).sin() * (c as f64 + 0.5);
        motion.push(t, &[v(0), v(1), v(2), v(3), v(4), v(5)]);
        force.push(t, &[v(6), v(7), v(8), v(9), v(10), v(11)]);
        emg.push(t, &[v(12), v(13)]);
        merged.push_str(&format!(
            "{},{},{},{},{},{},{},{},{},{},{},{},{},{},{},{},{}\r\n",
            v(99),
            v(8),
            t,
            v(10),
            v(0),
            v(6),
            v(12),
            v(1),
            v(5),
            v(11),
            v(2),
            "txt",
            v(13),
            v(3),
            v(7),
            v(9),
            v(4)
        ));
    }
    let manifest = "name = \"m\"\n\n[emg]\nkind = \"raw\"\nmvc = { PM = 0.5, LD = 0.25 }\n\n[segments]\nbounds = [[0.2, 1.0], [1.0, 2.5]]\n";
    let split = Dir::empty();
    split.put("trial.toml", manifest);
    split.put("motion.csv", &stream_csv(&motion));
    split.put("force.csv", &stream_csv(&force));
    split.put("emg.csv", &stream_csv(&emg));
    let one = Dir::empty();
    one.put("trial.toml", &format!("layout = \"merged\"\n{manifest}"));
    one.put("recording.csv", &merged);
    let a = split.read().unwrap();
    let mut b = one.read().unwrap();
    b.source = a.source.clone();
    assert_eq!(a, b);
    // Extensions apply to the merged layout as to the split one.
    assert_eq!(a.emg.as_ref().unwrap().stream.names, ["PM", "LD"]);
}

#[test]
fn merged_layout_with_sensor_frame_recovers_task_forces() {
    // Same clock for everything: slerp is not even needed.
    let split = Dir::empty();
    sensor_recording(&split, false, WINDOW);
    let m = taskframe_data_recorded::read_stream(&split.file("motion.csv")).unwrap();
    let tm = m.t.clone();
    let mut s = Stream::with_names(&["x", "y", "z", "rx", "ry", "rz", "fx", "fy", "fz"]);
    for (k, &t) in tm.iter().enumerate() {
        let ft = f_task(t);
        let rot = (r_tw() * r_ws(t)).inverse();
        let fs = rot * Vector3::new(ft[0], ft[1], ft[2]);
        let mut row: Vec<f64> = m.columns.iter().map(|c| c[k]).collect();
        row.extend([fs.x + BIAS[0], fs.y + BIAS[1], fs.z + BIAS[2]]);
        s.push(t, &row);
    }
    let d = Dir::empty();
    d.put("recording.csv", &stream_csv(&s));
    d.put(
        "trial.toml",
        &format!("layout = \"merged\"\n[frames]\nforce = \"sensor\"\n[transform]\nrotation = {R_TW:?}\ntranslation = {P_TW:?}\n[bias]\noffsets = [1.5, -0.7, 4.2]\n"),
    );
    let t = d.read().unwrap();
    for (k, &tf) in t.force.t.iter().enumerate() {
        let want = f_task(tf);
        for c in 0..3 {
            assert!((t.force.columns[c][k] - want[c]).abs() < 1e-9);
        }
    }
}

// ---- errors of the extension keys -------------------------------------------

#[test]
fn unknown_frame_value() {
    let d = Dir::base();
    d.put(
        "trial.toml",
        &format!("{MANIFEST}\n[frames]\nforce = \"tool\"\n"),
    );
    assert_at(&d.err(), "trial.toml", Some(11), None, "tool");
    d.put(
        "trial.toml",
        &format!("{MANIFEST}\n[frames]\norientation = \"euler\"\n"),
    );
    assert_at(&d.err(), "trial.toml", Some(11), None, "euler");
    d.put(
        "trial.toml",
        &format!("{MANIFEST}\n[frames]\nforces = \"task\"\n"),
    );
    assert_at(&d.err(), "trial.toml", Some(11), None, "forces");
}

#[test]
fn sensor_frame_without_orientation_columns() {
    let d = Dir::base();
    d.put(
        "trial.toml",
        &format!("{MANIFEST}\n[frames]\nforce = \"sensor\"\n"),
    );
    assert_at(
        &d.err(),
        "motion.csv",
        Some(1),
        Some("rx"),
        "force = \"sensor\"",
    );
    d.put(
        "trial.toml",
        &format!("{MANIFEST}\n[frames]\nforce = \"sensor\"\norientation = \"quaternion\"\n"),
    );
    assert_at(&d.err(), "motion.csv", Some(1), Some("qw"), "quaternion");
}

#[test]
fn quaternion_and_rotvec_columns_together() {
    let d = Dir::base();
    d.put(
        "motion.csv",
        "t,x,y,z,rx,ry,rz,qw,qx,qy,qz\n0,0,0,0,0,0,0,1,0,0,0\n1,0,0,0,0,0,0,1,0,0,0\n",
    );
    d.put(
        "trial.toml",
        &format!("{MANIFEST}\n[frames]\norientation = \"quaternion\"\n"),
    );
    assert_at(
        &d.err(),
        "motion.csv",
        Some(1),
        Some("rx"),
        "keep one orientation",
    );
}

#[test]
fn non_unit_quaternion_row() {
    let d = Dir::base();
    d.put(
        "motion.csv",
        "t,x,y,z,qw,qx,qy,qz\n0,0,0,0,1,0,0,0\n0.5,0,0,0,0.5,0,0,0\n1,0,0,0,1,0,0,0\n",
    );
    d.put(
        "trial.toml",
        &format!("{MANIFEST}\n[frames]\norientation = \"quaternion\"\n"),
    );
    assert_at(&d.err(), "motion.csv", Some(3), Some("qw"), "has norm 0.5");
}

#[test]
fn quaternion_orientation_becomes_a_rotation_vector() {
    let d = Dir::base();
    let h = std::f64::consts::FRAC_1_SQRT_2;
    d.put(
        "motion.csv",
        &format!("t,x,y,z,qw,qx,qy,qz\n0,0,0,0,1,0,0,0\n1,0,0,0,{h},0,0,{h}\n"),
    );
    d.put(
        "trial.toml",
        &format!("{MANIFEST}\n[frames]\norientation = \"quaternion\"\n"),
    );
    let t = d.read().unwrap();
    assert_eq!(t.motion.names, ["x", "y", "z", "rx", "ry", "rz"]);
    assert!((t.motion.column("rz").unwrap()[1] - std::f64::consts::FRAC_PI_2).abs() < 1e-15);
}

#[test]
fn bad_transform_keys() {
    let d = Dir::base();
    d.put(
        "trial.toml",
        &format!("{MANIFEST}\n[transform]\nrotation = [1.0, 2.0]\n"),
    );
    assert_at(
        &d.err(),
        "trial.toml",
        Some(11),
        Some("transform.rotation"),
        "2 values",
    );
    d.put(
        "trial.toml",
        &format!("{MANIFEST}\n[transform]\nrotation = [2.0, 0, 0, 0]\n"),
    );
    assert_at(
        &d.err(),
        "trial.toml",
        Some(11),
        Some("transform.rotation"),
        "unit quaternion",
    );
    d.put(
        "trial.toml",
        &format!("{MANIFEST}\n[transform]\nrotation = [nan, 0, 0]\n"),
    );
    assert_at(
        &d.err(),
        "trial.toml",
        Some(11),
        Some("transform.rotation"),
        "finite",
    );
    d.put(
        "trial.toml",
        &format!("{MANIFEST}\n[transform]\n\ntranslation = [1.0]\n"),
    );
    assert_at(
        &d.err(),
        "trial.toml",
        Some(12),
        Some("transform.translation"),
        "three finite",
    );
    d.put(
        "trial.toml",
        &format!("{MANIFEST}\n[transform]\nrotate = [0, 0, 0]\n"),
    );
    assert_at(&d.err(), "trial.toml", Some(11), None, "rotate");
}

#[test]
fn bad_bias_keys() {
    let d = Dir::base();
    for (body, line, key, what) in [
        ("window = [0.5, 0.1]", 11, Some("bias.window"), "t0 < t1"),
        ("window = [0.1]", 11, Some("bias.window"), "1 values"),
        ("offsets = [1, 2]", 11, Some("bias.offsets"), "2 values"),
        ("offsets = [1, 2, inf]", 11, Some("bias.offsets"), "finite"),
        (
            "window = [5.0, 6.0]",
            11,
            Some("bias.window"),
            "no sample of",
        ),
        (
            "offsets = [1, 2, 3, 4, 5, 6]",
            11,
            Some("bias.offsets"),
            "no torque columns",
        ),
        (
            "window = [0, 1]\noffsets = [1, 2, 3]",
            12,
            Some("bias"),
            "both",
        ),
        ("windows = [0, 1]", 11, None, "windows"),
    ] {
        d.put("trial.toml", &format!("{MANIFEST}\n[bias]\n{body}\n"));
        assert_at(&d.err(), "trial.toml", Some(line), key, what);
    }
    d.put("trial.toml", &format!("{MANIFEST}\n[bias]\n"));
    assert_at(
        &d.err(),
        "trial.toml",
        Some(10),
        Some("bias"),
        "needs `window",
    );
}

#[test]
fn bad_layout_keys() {
    let d = Dir::base();
    d.put("trial.toml", &format!("layout = \"single\"\n{MANIFEST}"));
    assert_at(&d.err(), "trial.toml", Some(1), None, "single");
    // merged without recording.csv
    d.put("trial.toml", &format!("layout = \"merged\"\n{MANIFEST}"));
    assert_at(&d.err(), "recording.csv", None, None, "missing file");
    // merged with an EMG column of [emg] mvc missing
    d.put(
        "recording.csv",
        "t,x,y,z,fx,fy,fz,PM\n0,0,0,0,0,0,0,1\n1,0,0,0,0,0,0,1\n",
    );
    assert_at(
        &d.err(),
        "recording.csv",
        Some(1),
        Some("LD"),
        "missing column `LD`",
    );
    // split layout, only recording.csv: the message points at `layout`
    let e = Dir::base();
    e.rm("motion.csv");
    e.put("recording.csv", "t\n");
    assert_at(&e.err(), "motion.csv", None, None, "layout = \"merged\"");
}

#[test]
fn read_trial_is_the_default_options() {
    let d = Dir::empty();
    sensor_recording(&d, false, WINDOW);
    assert_eq!(
        read_trial(d.path(), "x").unwrap(),
        read_trial_with(d.path(), "x", &ReadOptions::default()).unwrap()
    );
}
