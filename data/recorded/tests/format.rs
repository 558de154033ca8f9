//! The recording format as written in recording-format.md.

use taskframe_core::trial::{Emg, EmgKind, Stream, Trial};
use taskframe_data_recorded::{read_stream, read_trial};

use crate::common::*;

#[test]
fn base_trial_reads_exactly() {
    let d = Dir::base();
    let t = d.read().unwrap();
    assert_eq!(t.name, "trial");
    assert_eq!(t.title.as_deref(), Some("base"));
    assert_eq!(t.source, d.path());
    assert_eq!(t.motion.t, [0.0, 0.25, 0.5, 0.75, 1.0]);
    assert_eq!(t.motion.names, ["x", "y", "z"]);
    assert_eq!(t.motion.column("x").unwrap(), [0.0, 1.0, 2.0, 3.0, 4.0]);
    assert_eq!(t.force.t, [0.0, 0.5, 1.0]);
    assert_eq!(t.force.column("fz").unwrap(), [-1.0, -2.0, -3.0]);
    let e = t.emg.unwrap();
    assert_eq!(e.kind, EmgKind::Raw);
    assert_eq!(e.stream.names, ["PM", "LD"]);
    assert_eq!(e.mvc, [0.5, 0.25]);
    assert_eq!(e.stream.column("LD").unwrap(), [0.2, 0.4, 0.6]);
    assert_eq!(t.bounds.unwrap(), vec![[0.1, 0.5], [0.5, 0.9]]);
}

#[test]
fn free_column_order_unknown_columns_and_rotational_axes() {
    let d = Dir::base();
    // order free, unknown columns (`marker`, `quality`) ignored, even when
    // they hold text; rx ry rz and tx ty tz optional.
    d.put(
        "motion.csv",
        "rz,z,marker,x,t,ry,y,rx\n0.3,3,a,1,0,0.2,2,0.1\n0.6,6,b,4,0.5,0.5,5,0.4\n0.9,9,c,7,1,0.8,8,0.7\n",
    );
    d.put(
        "force.csv",
        "quality,ty,fz,tx,fy,t,fx,tz\nok,-2,-3,-1,-4,0,-5,-6\nok,2,3,1,4,1,5,6\n",
    );
    let t = d.read().unwrap();
    assert_eq!(t.motion.names, ["x", "y", "z", "rx", "ry", "rz"]);
    assert_eq!(t.motion.column("x").unwrap(), [1.0, 4.0, 7.0]);
    assert_eq!(t.motion.column("rz").unwrap(), [0.3, 0.6, 0.9]);
    assert_eq!(t.force.names, ["fx", "fy", "fz", "tx", "ty", "tz"]);
    assert_eq!(t.force.column("fx").unwrap(), [-5.0, 5.0]);
    assert_eq!(t.force.column("tz").unwrap(), [-6.0, 6.0]);
    assert_eq!(t.axes().len(), 6);
}

#[test]
fn partial_rotation_set_is_an_error() {
    let d = Dir::base();
    d.put("motion.csv", "t,x,y,z,rx,ry\n0,0,0,0,0,0\n1,1,1,1,1,1\n");
    assert_at(&d.err(), "motion.csv", Some(1), Some("rz"), "come as a set");
    let d = Dir::base();
    d.put("force.csv", "t,fx,fy,fz,tz\n0,0,0,0,0\n1,1,1,1,1\n");
    assert_at(&d.err(), "force.csv", Some(1), Some("tx"), "come as a set");
}

#[test]
fn uneven_and_different_rates() {
    let d = Dir::base();
    d.put(
        "motion.csv",
        "t,x,y,z\n0,0,0,0\n0.013,1,0,0\n0.5,2,0,0\n0.51,3,0,0\n1,4,0,0\n",
    );
    let mut emg = String::from("t,PM,LD\n");
    for k in 0..=1000 {
        emg.push_str(&format!("{},{},{}\n", k as f64 * 1e-3, k, -(k as f64)));
    }
    d.put("emg.csv", &emg);
    let t = d.read().unwrap();
    assert_eq!(t.motion.t, [0.0, 0.013, 0.5, 0.51, 1.0]);
    let e = t.emg.unwrap();
    assert_eq!(e.stream.len(), 1001);
    assert_eq!(e.stream.t[1000], 1.0);
    assert_eq!(e.stream.columns[1][1000], -1000.0);
}

#[test]
fn line_endings_and_trailing_lines() {
    for (label, motion) in [
        ("crlf", "t,x,y,z\r\n0,0,0,0\r\n1,4,0,0\r\n"),
        ("no trailing newline", "t,x,y,z\n0,0,0,0\n1,4,0,0"),
        ("crlf no trailing newline", "t,x,y,z\r\n0,0,0,0\r\n1,4,0,0"),
        (
            "blank trailing lines",
            "t,x,y,z\n0,0,0,0\n1,4,0,0\n\n\r\n  \n",
        ),
        (
            "bom and spaces",
            "\u{feff}t, x, y, z\n0, 0, 0, 0\n1 , 4 ,0,0\n",
        ),
        ("exponent form", "t,x,y,z\n0e0,0,0,0\n1.0E+0,4e0,0,0\n"),
    ] {
        let d = Dir::base();
        d.put("motion.csv", motion);
        let t = d.read().unwrap_or_else(|e| panic!("{label}: {e}"));
        assert_eq!(t.motion.t, [0.0, 1.0], "{label}");
        assert_eq!(t.motion.column("x").unwrap(), [0.0, 4.0], "{label}");
    }
    // CRLF manifest too.
    let d = Dir::base();
    d.put("trial.toml", &MANIFEST.replace('\n', "\r\n"));
    assert!(d.read().is_ok());
}

#[test]
fn crlf_error_lines_are_file_lines() {
    let d = Dir::base();
    d.put(
        "force.csv",
        "t,fx,fy,fz\r\n0,0,0,-1\r\n0.5,0,x,-2\r\n1,0,0,-3\r\n",
    );
    assert_at(
        &d.err(),
        "force.csv",
        Some(3),
        Some("fy"),
        "`x` is not a number",
    );
}

#[test]
fn optional_parts_absent() {
    let d = Dir::base();
    d.rm("emg.csv");
    d.put("trial.toml", "");
    let t = d.read().unwrap();
    assert!(t.emg.is_none());
    assert!(t.bounds.is_none());
    assert!(t.title.is_none());
}

#[test]
fn envelope_kind() {
    let d = Dir::base();
    d.put("trial.toml", &MANIFEST.replace("\"raw\"", "\"envelope\""));
    assert_eq!(d.read().unwrap().emg.unwrap().kind, EmgKind::Envelope);
}

fn sample_trial() -> Trial {
    let stream = |names: &[&str], n: usize, dt: f64, seed: f64| {
        let mut s = Stream::with_names(names);
        for k in 0..n {
            let t = (k as f64 + 0.2 * (k as f64 * 1.7).sin()) * dt;
            let v: Vec<f64> = (0..names.len())
                .map(|c| ((k as f64 + seed) * 0.37 + c as f64).sin() * 10f64.powi(c as i32 - 2))
                .collect();
            s.push(t, &v);
        }
        s
    };
    Trial {
        name: "trial_low".into(),
        title: Some("wiping, \"low\" force".into()),
        source: Default::default(),
        motion: stream(&["x", "y", "z", "rx", "ry", "rz"], 300, 0.01, 0.0),
        force: stream(&["fx", "fy", "fz"], 700, 0.004, 1.0),
        emg: Some(Emg {
            stream: stream(&["PM", "LD", "AD"], 3000, 0.001, 2.0),
            kind: EmgKind::Raw,
            mvc: vec![0.41, 0.33, 1e-3],
        }),
        bounds: Some(vec![[0.5, 1.25], [1.25, 2.0 + 1.0 / 3.0]]),
    }
}

#[test]
fn round_trip_with_core_writer_is_bit_exact() {
    let trial = sample_trial();
    let tmp = tempfile::tempdir().unwrap();
    let dir = tmp.path().join("trial_low");
    taskframe_core::recording::write_trial(&dir, &trial).unwrap();
    let back = read_trial(&dir, "trial_low").unwrap();
    let mut want = trial.clone();
    want.source = dir.clone();
    assert_eq!(back, want);
}

#[test]
fn read_stream_reads_every_column_in_file_order() {
    let d = Dir::base();
    let s = read_stream(&d.file("emg.csv")).unwrap();
    assert_eq!(s.names, ["PM", "LD"]);
    assert_eq!(s.t, [0.0, 0.5, 1.0]);
    assert_eq!(s.columns[0], [0.1, 0.3, 0.5]);
    d.put("x.csv", "t,a\n0,1\n0,2\n");
    let e = crate::common::data_err(read_stream(&d.file("x.csv")).unwrap_err());
    assert_at(&e, "x.csv", Some(3), Some("t"), "strictly increasing");
}
