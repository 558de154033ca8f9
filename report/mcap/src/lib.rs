//! taskframe-run-mcap: writes a run (`taskframe run`) as `run.mcap`, the
//! container Foxglove and PlotJuggler open directly (docs/user-guide.md).
//!
//! Every channel is JSON-encoded (`message_encoding = "json"`) with a JSON
//! Schema (`schema encoding = "jsonschema"`), the encoding Foxglove reads
//! without plugins (MCAP well-known encodings registry). One message per
//! recorded control cycle on each time-series channel, with log and
//! publish time = the run's time `t` in nanoseconds (the same samples and
//! values as `timeseries.csv`):
//!
//! | topic | schema | content |
//! | --- | --- | --- |
//! | `/pose`, `/pose_ref` | `taskframe.Axes` | `x y z` (m), `rx ry rz` (rad, rotation vector from the start orientation) |
//! | `/wrench`, `/wrench_ref` | `taskframe.Wrench` | `fx fy fz` (N), `tx ty tz` (N·m), tool on environment |
//! | `/stiffness` | `taskframe.Stiffness` | `k_x … k_rz` |
//! | `/cmd_wrench` | `taskframe.Wrench` | commanded wrench (robot on tool) |
//! | `/phase` | `taskframe.Phase` | `phase` (approach, contact, execute, …) |
//! | `/tf` | `foxglove.FrameTransform` | the tool in the task frame (`task` → `tool`, measured; rotation = the sample's rotation vector applied to the start orientation) |
//! | `/events` | `foxglove.Log` | one log message per event |
//! | `/tf_static` | `foxglove.FrameTransform` | the task frame in the robot base (`base` → `task`), one message at the first cycle, for robots that place the task frame (`sim-lwr`, `kuka-fri`) |
//!
//! So `base` → `task` → `tool` is the TCP in the robot's base frame, the
//! pose the robot's forward kinematics gives.
#![forbid(unsafe_code)]

use std::collections::BTreeMap;
use std::io::BufWriter;
use std::path::Path;

use nalgebra::{UnitQuaternion, Vector3};
use serde_json::{json, Value};
use taskframe_core::{Axis, Error, Location, Result};
use taskframe_exec::Execution;

/// Topics of `run.mcap`, in channel order.
pub const TOPICS: [&str; 10] = [
    "/pose",
    "/pose_ref",
    "/wrench",
    "/wrench_ref",
    "/stiffness",
    "/cmd_wrench",
    "/phase",
    "/tf",
    "/events",
    "/tf_static",
];

fn object_schema(title: &str, fields: &[&str]) -> Value {
    let props: serde_json::Map<String, Value> = fields
        .iter()
        .map(|f| (f.to_string(), json!({"type": "number"})))
        .collect();
    json!({"title": title, "type": "object", "properties": props})
}

fn time_schema() -> Value {
    json!({"type": "object", "properties": {"sec": {"type": "integer"}, "nsec": {"type": "integer"}}})
}

fn stamp(ns: u64) -> Value {
    json!({"sec": ns / 1_000_000_000, "nsec": ns % 1_000_000_000})
}

fn axes(names: impl Iterator<Item = String>, v: &[f64; 6]) -> Value {
    Value::Object(names.zip(v).map(|(n, x)| (n, json!(x))).collect())
}

/// Run time `t` (s) in nanoseconds.
pub fn time_ns(t: f64) -> u64 {
    (t.max(0.0) * 1e9).round() as u64
}

/// Writes `run.mcap` for execution `e` to `path` (zstd chunks). The caller
/// writes into a temporary directory renamed into place (as `taskframe
/// run` does), so no half-written file is left.
pub fn write_run_mcap(path: &Path, e: &Execution) -> Result<()> {
    let err = |x: mcap::McapError| Error::data(Location::file(path), format!("writing MCAP: {x}"));
    let file = std::fs::File::create(path).map_err(|x| Error::io(path, x))?;
    let mut w = mcap::WriteOptions::new()
        .compression(Some(mcap::Compression::Zstd))
        .profile("")
        .library("taskframe-run-mcap")
        .create(BufWriter::new(file))
        .map_err(err)?;
    let motion: Vec<&str> = Axis::ALL.iter().map(|a| a.motion()).collect();
    let force: Vec<&str> = Axis::ALL.iter().map(|a| a.force()).collect();
    let kn: Vec<String> = Axis::ALL
        .iter()
        .map(|a| format!("k_{}", a.motion()))
        .collect();
    let kr: Vec<&str> = kn.iter().map(|s| s.as_str()).collect();
    let vec3 = json!({"type": "object", "properties": {"x": {"type": "number"}, "y": {"type": "number"}, "z": {"type": "number"}}});
    let schemas = [
        ("taskframe.Axes", object_schema("taskframe.Axes", &motion)),
        (
            "taskframe.Wrench",
            object_schema("taskframe.Wrench", &force),
        ),
        (
            "taskframe.Stiffness",
            object_schema("taskframe.Stiffness", &kr),
        ),
        (
            "taskframe.Phase",
            json!({"title": "taskframe.Phase", "type": "object", "properties": {"phase": {"type": "string"}}}),
        ),
        (
            "foxglove.FrameTransform",
            json!({"title": "foxglove.FrameTransform", "type": "object", "properties": {
                "timestamp": time_schema(),
                "parent_frame_id": {"type": "string"},
                "child_frame_id": {"type": "string"},
                "translation": vec3,
                "rotation": {"type": "object", "properties": {"x": {"type": "number"}, "y": {"type": "number"}, "z": {"type": "number"}, "w": {"type": "number"}}},
            }}),
        ),
        (
            "foxglove.Log",
            json!({"title": "foxglove.Log", "type": "object", "properties": {
                "timestamp": time_schema(),
                "level": {"type": "integer", "description": "1 debug, 2 info, 3 warning, 4 error, 5 fatal"},
                "message": {"type": "string"},
                "name": {"type": "string"},
                "file": {"type": "string"},
                "line": {"type": "integer"},
            }}),
        ),
    ];
    let mut ids = BTreeMap::new();
    for (name, s) in &schemas {
        let id = w
            .add_schema(name, "jsonschema", s.to_string().as_bytes())
            .map_err(err)?;
        ids.insert(*name, id);
    }
    let chan_schema = [
        "taskframe.Axes",
        "taskframe.Axes",
        "taskframe.Wrench",
        "taskframe.Wrench",
        "taskframe.Stiffness",
        "taskframe.Wrench",
        "taskframe.Phase",
        "foxglove.FrameTransform",
        "foxglove.Log",
        "foxglove.FrameTransform",
    ];
    let none = BTreeMap::new();
    let mut chans = [0u16; 10];
    for (i, topic) in TOPICS.iter().enumerate() {
        chans[i] = w
            .add_channel(ids[chan_schema[i]], topic, "json", &none)
            .map_err(err)?;
    }
    let mut seq = [0u32; 10];
    let mut put = |w: &mut mcap::Writer<BufWriter<std::fs::File>>, i: usize, ns: u64, v: &Value| {
        let r = w.write_to_known_channel(
            &mcap::records::MessageHeader {
                channel_id: chans[i],
                sequence: seq[i],
                log_time: ns,
                publish_time: ns,
            },
            v.to_string().as_bytes(),
        );
        seq[i] += 1;
        r
    };
    let mnames = || motion.iter().map(|s| s.to_string());
    let fnames = || force.iter().map(|s| s.to_string());
    let transform =
        |ns: u64, parent: &str, child: &str, t: Vector3<f64>, q: UnitQuaternion<f64>| {
            json!({
                "timestamp": stamp(ns),
                "parent_frame_id": parent,
                "child_frame_id": child,
                "translation": {"x": t.x, "y": t.y, "z": t.z},
                "rotation": {"x": q.i, "y": q.j, "z": q.k, "w": q.w},
            })
        };
    if let (Some(b), Some(s0)) = (&e.task_frame_in_base, e.samples.first()) {
        let v = transform(
            time_ns(s0.t),
            "base",
            "task",
            b.translation.vector,
            b.rotation,
        );
        put(&mut w, 9, time_ns(s0.t), &v).map_err(err)?;
    }
    let start_rot = e.start_pose.rotation;
    let mut events = e.events.iter().peekable();
    for s in &e.samples {
        let ns = time_ns(s.t);
        // Events up to this cycle first, so the log is in time order.
        while let Some(ev) = events.next_if(|ev| time_ns(ev.t) <= ns) {
            put(&mut w, 8, time_ns(ev.t), &log(ev)).map_err(err)?;
        }
        put(&mut w, 0, ns, &axes(mnames(), &s.x)).map_err(err)?;
        put(&mut w, 1, ns, &axes(mnames(), &s.x_ref)).map_err(err)?;
        put(&mut w, 2, ns, &axes(fnames(), &s.f)).map_err(err)?;
        put(&mut w, 3, ns, &axes(fnames(), &s.f_ref)).map_err(err)?;
        put(&mut w, 4, ns, &axes(kn.iter().cloned(), &s.k)).map_err(err)?;
        put(&mut w, 5, ns, &axes(fnames(), &s.cmd)).map_err(err)?;
        // RunPhase serialises as the snake_case name timeseries.csv writes.
        put(&mut w, 6, ns, &json!({"phase": s.phase})).map_err(err)?;
        // x[3..6] is the rotation from the start orientation (exec's pose
        // coordinates): R = exp([r]) · R_start.
        let q = UnitQuaternion::from_scaled_axis(Vector3::new(s.x[3], s.x[4], s.x[5])) * start_rot;
        let tf = transform(ns, "task", "tool", Vector3::new(s.x[0], s.x[1], s.x[2]), q);
        put(&mut w, 7, ns, &tf).map_err(err)?;
    }
    for ev in events {
        put(&mut w, 8, time_ns(ev.t), &log(ev)).map_err(err)?;
    }
    w.finish().map_err(err)?;
    Ok(())
}

fn log(ev: &taskframe_exec::RunEvent) -> Value {
    let message = match &ev.detail {
        Some(d) => format!("{}: {d}", ev.what),
        None => ev.what.to_string(),
    };
    json!({
        "timestamp": stamp(time_ns(ev.t)),
        "level": if ev.detail.is_some() { 4 } else { 2 },
        "message": message,
        "name": "taskframe run",
        "file": "",
        "line": 0,
    })
}
