//! A trial from a ROS 2 bag: the `[bag]` (and `[robot]`) tables of
//! `trial.toml`, the decoding of the topics, and the checks; the rest of the
//! manifest (`[emg]`, `[segments]`, `[frames]`, `[bias]`, `[transform]`) is
//! applied by `taskframe-data-recorded` exactly as for CSV files.

use std::path::{Path, PathBuf};

use nalgebra::{Isometry3, Quaternion, Translation3, UnitQuaternion};
use serde::Deserialize;
use taskframe_core::error::{Error, Location, Result};
use taskframe_core::trial::{Stream, Trial};
use taskframe_recording::manifest::{line_of, Manifest};
use taskframe_recording::{assemble_streams, ReadOptions, SourceStreams};
use taskframe_robot_model::RobotModel;
use toml::Spanned;

use crate::bag::{missing_topic, Bag, Want};
use crate::cdr;

/// Message types, as ROS 2 names them.
pub const POSE_STAMPED: &str = "geometry_msgs/msg/PoseStamped";
/// `geometry_msgs/msg/WrenchStamped`.
pub const WRENCH_STAMPED: &str = "geometry_msgs/msg/WrenchStamped";
/// `std_msgs/msg/Float64MultiArray`.
pub const FLOAT64_ARRAY: &str = "std_msgs/msg/Float64MultiArray";
/// `std_msgs/msg/Float32MultiArray`.
pub const FLOAT32_ARRAY: &str = "std_msgs/msg/Float32MultiArray";
/// `sensor_msgs/msg/JointState`.
pub const JOINT_STATE: &str = "sensor_msgs/msg/JointState";
/// `tf2_msgs/msg/TFMessage`.
pub const TF_MESSAGE: &str = "tf2_msgs/msg/TFMessage";

/// Which time a message's sample gets.
#[derive(Debug, Clone, Copy, PartialEq, Eq, Default, Deserialize)]
#[serde(rename_all = "lowercase")]
pub enum StampSource {
    /// `header.stamp` (messages without a header, the EMG arrays, use the
    /// log time).
    #[default]
    Header,
    /// The bag's log (receive) time.
    Log,
}

/// `[bag]` of `trial.toml`.
#[derive(Debug, Clone, Deserialize)]
#[serde(deny_unknown_fields)]
pub struct BagTable {
    /// rosbag2 directory or `.mcap` file, relative to the trial directory.
    pub path: Spanned<String>,
    /// `geometry_msgs/msg/PoseStamped` topic of the tool pose.
    pub pose: Option<Spanned<String>>,
    /// The tool pose from TF: `[parent, child]` frames (`/tf`, `/tf_static`).
    pub tf: Option<Spanned<Vec<String>>>,
    /// `sensor_msgs/msg/JointState` topic: the pose by forward kinematics
    /// with `[robot] model`.
    pub joints: Option<Spanned<String>>,
    /// `geometry_msgs/msg/WrenchStamped` topic.
    pub wrench: Spanned<String>,
    /// `std_msgs/msg/Float64MultiArray` or `Float32MultiArray` topic, one
    /// sample of every channel per message.
    pub emg: Option<Spanned<String>>,
    /// Names of the EMG array's entries, in order.
    pub emg_channels: Option<Spanned<Vec<String>>>,
    /// `"header"` (default) or `"log"`.
    pub stamp: Option<Spanned<StampSource>>,
    /// Keep the tool orientation (rx, ry, rz); default true.
    pub orientation: Option<bool>,
    /// Keep the torques (tx, ty, tz); default true.
    pub torque: Option<bool>,
}

/// `[robot]` of `trial.toml` (with `[bag] joints`).
#[derive(Debug, Clone, Deserialize)]
#[serde(deny_unknown_fields)]
pub struct RobotTable {
    /// `"lwr4plus"` (the bundled KUKA LWR 4+) or a URDF file relative to
    /// the trial directory.
    pub model: Spanned<String>,
    /// Base link (URDF only).
    pub base: Option<String>,
    /// Tip link (URDF only).
    pub tip: Option<String>,
    /// A bundled tool (`sponge`, `saw`, `drill`): the pose is its tool
    /// centre point's (`forward_kinematics` with the tool's TCP), not the
    /// flange's.
    pub tool: Option<Spanned<String>>,
}

#[derive(Debug, Clone, Deserialize)]
struct BagManifest {
    bag: Option<Spanned<BagTable>>,
    robot: Option<Spanned<RobotTable>>,
}

/// The manifest of a bag trial: the recording-format part and the tables
/// of this crate.
#[derive(Debug, Clone)]
pub struct BagManifestParts {
    /// The recording-format manifest (`[bag]` and `[robot]` blanked out).
    pub manifest: Manifest,
    /// `[bag]`.
    pub bag: Spanned<BagTable>,
    /// `[robot]`, if any.
    pub robot: Option<Spanned<RobotTable>>,
}

/// Replaces the lines of table `[name]` (header to the next table header)
/// by spaces, keeping every byte offset and line of the rest.
fn blank_table(text: &str, name: &str) -> String {
    let is_header = |line: &str| -> Option<String> {
        let l = line.trim();
        let l = l.split('#').next().unwrap_or("").trim();
        let inner = l.strip_prefix('[')?.strip_suffix(']')?;
        let inner = inner.trim_start_matches('[').trim_end_matches(']').trim();
        inner
            .chars()
            .all(|c| c.is_ascii_alphanumeric() || "_-. ".contains(c))
            .then(|| inner.to_string())
            .filter(|s| !s.is_empty() && !s.chars().next().unwrap().is_ascii_digit())
    };
    let mut out = String::with_capacity(text.len());
    let mut inside = false;
    for line in text.split_inclusive('\n') {
        if let Some(h) = is_header(line) {
            inside = h == name || h.starts_with(&format!("{name}."));
        }
        if inside {
            out.extend(
                line.chars()
                    .map(|c| if c == '\n' || c == '\r' { c } else { ' ' }),
            );
        } else {
            out.push_str(line);
        }
    }
    out
}

/// Reads `dir/trial.toml` of a bag trial.
pub fn read_manifest(dir: &Path) -> Result<BagManifestParts> {
    let path = dir.join("trial.toml");
    let text = match std::fs::read_to_string(&path) {
        Ok(t) => t,
        Err(e) if e.kind() == std::io::ErrorKind::NotFound => {
            return Err(Error::data(
                Location::file(&path),
                if dir.is_dir() {
                    "missing file: every trial directory needs a trial.toml manifest with a [bag] table (docs/rosbag2.md)".to_string()
                } else {
                    format!(
                        "missing file: the trial directory {} does not exist",
                        dir.display()
                    )
                },
            ))
        }
        Err(e) => return Err(Error::io(&path, e)),
    };
    let parts: BagManifest = toml::from_str::<BagManifest>(&text).map_err(|e| {
        let mut loc = Location::file(&path);
        if let Some(span) = e.span() {
            loc = loc.line(line_of(&text, span.start));
        }
        Error::data(loc, e.message().trim().to_string())
    })?;
    let Some(bag) = parts.bag else {
        return Err(Error::data(
            Location::file(&path).key("bag"),
            "no [bag] table; the `rosbag2` data source needs `[bag]` with `path`, `pose` (or `tf`, `joints`) and `wrench` (docs/rosbag2.md)",
        ));
    };
    let rest = blank_table(&blank_table(&text, "bag"), "robot");
    let manifest = Manifest::parse(path, rest)?;
    if let Some(l) = &manifest.file.layout {
        return Err(Error::data(
            manifest.at(l.span(), "layout"),
            "`layout` is for CSV files; a bag trial reads its streams from [bag]",
        ));
    }
    if let Some(o) = manifest
        .file
        .frames
        .as_ref()
        .and_then(|f| f.orientation.as_ref())
    {
        return Err(Error::data(
            manifest.at(o.span(), "frames.orientation"),
            "[frames] orientation is for CSV columns; a bag's poses are quaternions",
        ));
    }
    Ok(BagManifestParts {
        manifest,
        bag,
        robot: parts.robot,
    })
}

/// Where the pose comes from.
enum PoseSource {
    Pose(String),
    Tf(String, String),
    Joints(String, Box<RobotModel>),
}

/// Per-sample accumulator of one stream: times (ns) and values.
#[derive(Default)]
struct Acc {
    t: Vec<i64>,
    v: Vec<Vec<f64>>,
}

impl Acc {
    fn new(cols: usize) -> Self {
        Acc {
            t: Vec::new(),
            v: vec![Vec::new(); cols],
        }
    }
    fn reserve(&mut self, n: usize) {
        self.t.reserve(n);
        self.v.iter_mut().for_each(|c| c.reserve(n));
    }
    fn push(&mut self, t: i64, vals: &[f64]) {
        self.t.push(t);
        for (c, x) in self.v.iter_mut().zip(vals) {
            c.push(*x);
        }
    }
}

/// A TF edge: parent, child, whether every message of it was on
/// `/tf_static`, and its samples.
type Edge = (String, String, bool, Acc);

/// The three streams a message can add to.
#[derive(Debug, Clone, Copy)]
enum Which {
    Pose = 0,
    Wrench = 1,
    Emg = 2,
}

/// Where decoded samples go: the growing streams of the one-pass reader
/// ([`Decoded`]) or one chunk's share of the preallocated columns
/// ([`Sink`]).
trait Out {
    /// The stamp of stream `s`'s last sample.
    fn last(&self, s: Which) -> Option<i64>;
    /// Appends a sample.
    fn push(&mut self, s: Which, t: i64, v: &[f64]) -> std::result::Result<(), String>;
    /// The TF edges (the one-pass reader only).
    fn edges(&mut self) -> Option<&mut Vec<Edge>>;
}

/// The streams decoded in one pass over a bag.
struct Decoded {
    acc: [Acc; 3],
    edges: Vec<Edge>,
}

impl Decoded {
    fn new(emg_cols: usize) -> Self {
        Decoded {
            acc: [Acc::new(7), Acc::new(6), Acc::new(emg_cols)],
            edges: Vec::new(),
        }
    }
}

impl Out for Decoded {
    fn last(&self, s: Which) -> Option<i64> {
        self.acc[s as usize].t.last().copied()
    }
    fn push(&mut self, s: Which, t: i64, v: &[f64]) -> std::result::Result<(), String> {
        self.acc[s as usize].push(t, v);
        Ok(())
    }
    fn edges(&mut self) -> Option<&mut Vec<Edge>> {
        Some(&mut self.edges)
    }
}

/// One chunk's rows of a stream's preallocated columns.
struct Slot<'a> {
    t: &'a mut [i64],
    v: Vec<&'a mut [f64]>,
    n: usize,
}

/// One chunk's rows of the three streams' columns, as many as its Message
/// Index records count; more messages are an error (the one-pass reader
/// then reads the bag).
struct Sink<'a> {
    slots: [Slot<'a>; 3],
}

impl Slot<'_> {
    /// The row the next sample goes to, if the share has room and `t` is
    /// after the previous sample's stamp; `None` otherwise.
    #[inline(always)]
    fn next_row(&self, t: i64) -> Option<usize> {
        let n = self.n;
        if n >= self.t.len() {
            return None;
        }
        match n.checked_sub(1) {
            Some(p) if t <= self.t[p] => None,
            _ => Some(n),
        }
    }
    /// Stores row `n` (from [`next_row`](Self::next_row)) with stamp `t`.
    #[inline(always)]
    fn store(&mut self, n: usize, t: i64, v: &[f64]) {
        self.t[n] = t;
        for (c, x) in self.v.iter_mut().zip(v) {
            c[n] = *x;
        }
        self.n = n + 1;
    }
}

impl Out for Sink<'_> {
    #[inline]
    fn last(&self, s: Which) -> Option<i64> {
        let s = &self.slots[s as usize];
        s.n.checked_sub(1).map(|i| s.t[i])
    }
    #[inline]
    fn push(&mut self, s: Which, t: i64, v: &[f64]) -> std::result::Result<(), String> {
        let s = &mut self.slots[s as usize];
        if s.n == s.t.len() {
            return Err("more messages in the chunk than its message index counts".into());
        }
        s.t[s.n] = t;
        for (c, x) in s.v.iter_mut().zip(v) {
            c[s.n] = *x;
        }
        s.n += 1;
        Ok(())
    }
    fn edges(&mut self) -> Option<&mut Vec<Edge>> {
        None
    }
}

/// Decodes the bag's chunks on every core straight into the trial's
/// columns, sized by the summary's message counts. `None` when the bag has
/// no usable summary or anything is unusual (a decoding error, counts that
/// do not match, stamps that do not increase across chunks): the caller
/// then reads it in one pass, whose errors name the message.
fn read_parallel(
    bag: &Bag,
    wants: &[Want],
    dec: &Decoder<'_>,
    emg_cols: usize,
) -> Option<(Decoded, crate::bag::Scan)> {
    let plans = crate::par::plan_files(&bag.files, wants)?;
    let hints = plans.hints();
    let width = [7, 6, emg_cols];
    let mut total = [0usize; 3];
    for h in &hints {
        for (s, tot) in total.iter_mut().enumerate() {
            // wants: 0 pose, 1 wrench, then EMG (if any).
            let w = if s == 2 { dec.emg_at } else { Some(s) };
            *tot += w.and_then(|w| h.get(w)).copied().unwrap_or(0);
        }
    }
    // Each column its own zeroed allocation (`vec![vec![..]; n]` would
    // clone, i.e. copy, the first one): its pages are touched first by the
    // worker that decodes into them.
    let mut cols: Vec<(Vec<i64>, Vec<Vec<f64>>)> = (0..3)
        .map(|s| {
            (
                vec![0i64; total[s]],
                (0..width[s]).map(|_| vec![0.0; total[s]]).collect(),
            )
        })
        .collect();
    // Per stream, where each chunk's share ends.
    let mut starts: [Vec<usize>; 3] = Default::default();
    let scan = {
        let mut rest: Vec<(&mut [i64], Vec<&mut [f64]>)> = cols
            .iter_mut()
            .map(|(t, v)| (&mut t[..], v.iter_mut().map(|c| &mut c[..]).collect()))
            .collect();
        let mut sinks = Vec::with_capacity(hints.len());
        for h in &hints {
            let mut slots = Vec::with_capacity(3);
            for (s, (t, v)) in rest.iter_mut().enumerate() {
                let w = if s == 2 { dec.emg_at } else { Some(s) };
                let n = w.and_then(|w| h.get(w)).copied().unwrap_or(0);
                starts[s].push(starts[s].last().map_or(0, |a| a + n));
                let (head, tail) = std::mem::take(t).split_at_mut(n);
                *t = tail;
                let mut vs = Vec::with_capacity(v.len());
                for c in v.iter_mut() {
                    let (head, tail) = std::mem::take(c).split_at_mut(n);
                    *c = tail;
                    vs.push(head);
                }
                slots.push(Slot {
                    t: head,
                    v: vs,
                    n: 0,
                });
            }
            let slots: [Slot<'_>; 3] = slots.try_into().ok()?;
            sinks.push((Sink { slots }, Scratch::default()));
        }
        let (sinks, scan) = crate::par::run(plans, sinks, |(sink, scratch), w, log, data, ty| {
            if dec.message_fast(sink, scratch, w, log, data, ty) {
                Ok(())
            } else {
                dec.message(sink, scratch, w, log, data, ty)
            }
        })?;
        // Every row written, as many as the index counted.
        if sinks
            .iter()
            .any(|(k, _)| k.slots.iter().any(|s| s.n != s.t.len()))
        {
            return None;
        }
        scan
    };
    // Stamps increase across chunk boundaries too (within a share, every
    // stamp was checked against the previous one as it was stored).
    for ((t, _), ends) in cols.iter().zip(&starts) {
        if ends
            .iter()
            .any(|&b| b > 0 && b < t.len() && t[b] <= t[b - 1])
        {
            return None;
        }
    }
    let mut acc = cols.into_iter().map(|(t, v)| Acc { t, v });
    let d = Decoded {
        acc: [acc.next()?, acc.next()?, acc.next()?],
        edges: Vec::new(),
    };
    Some((d, scan))
}

/// Per-reader scratch space (no allocation per message).
#[derive(Default)]
struct Scratch {
    emg: Vec<f64>,
    joint_q: Vec<f64>,
    /// The last type name compared with [`FLOAT64_ARRAY`] (its address
    /// and length: the channel's name, which lives as long as the pass)
    /// and the answer, so a chunk compares each channel's type once.
    f64_ty: Option<((usize, usize), bool)>,
}

impl Scratch {
    /// `ty == FLOAT64_ARRAY`, remembered for the last `ty` seen.
    #[inline(always)]
    fn is_f64_array(&mut self, ty: &str) -> bool {
        let key = (ty.as_ptr() as usize, ty.len());
        match self.f64_ty {
            Some((k, v)) if k == key => v,
            _ => {
                let v = ty == FLOAT64_ARRAY;
                self.f64_ty = Some((key, v));
                v
            }
        }
    }
}

/// How the messages of a trial's topics become samples.
struct Decoder<'a> {
    src: &'a PoseSource,
    stamp: StampSource,
    emg_names: &'a [String],
    emg_at: Option<usize>,
    tf_static_at: Option<usize>,
}

impl Decoder<'_> {
    fn pick(&self, hdr: i64, log: i64) -> i64 {
        if self.stamp == StampSource::Header {
            hdr
        } else {
            log
        }
    }

    /// The parallel reader's fast path of [`message`](Self::message):
    /// a little-endian PoseStamped, WrenchStamped or Float64MultiArray that
    /// decodes and passes every check of `message` (finite values, a unit
    /// quaternion, the array's length, an increasing stamp, room in the
    /// chunk's share) is stored, with the same values, and `true` returned.
    /// Anything else returns `false` without counting a sample (the share's
    /// `n` unchanged), and the caller hands the message to `message`, which
    /// stores it or names what is wrong.
    #[inline]
    fn message_fast(
        &self,
        d: &mut Sink<'_>,
        scratch: &mut Scratch,
        w: usize,
        log: i64,
        data: &[u8],
        ty: &str,
    ) -> bool {
        if w == 0 {
            if !matches!(self.src, PoseSource::Pose(_)) {
                return false;
            }
            let Some((h, [x, y, z, qx, qy, qz, qw])) = cdr::le::pose_stamped(data) else {
                return false;
            };
            let s = &mut d.slots[Which::Pose as usize];
            let t = self.pick(h, log);
            let Some(row) = s.next_row(t) else {
                return false;
            };
            let v = [x, y, z, qw, qx, qy, qz];
            if !v.iter().all(|v| v.is_finite()) {
                return false;
            }
            let Ok(q) = unit([qw, qx, qy, qz]) else {
                return false;
            };
            s.store(row, t, &[x, y, z, q[0], q[1], q[2], q[3]]);
            true
        } else if w == 1 {
            let Some((h, v)) = cdr::le::wrench_stamped(data) else {
                return false;
            };
            let s = &mut d.slots[Which::Wrench as usize];
            let t = self.pick(h, log);
            let Some(row) = s.next_row(t) else {
                return false;
            };
            if !v.iter().all(|v| v.is_finite()) {
                return false;
            }
            s.store(row, t, &v);
            true
        } else if Some(w) == self.emg_at && scratch.is_f64_array(ty) {
            let Some(bytes) = cdr::le::f64_array(data) else {
                return false;
            };
            let s = &mut d.slots[Which::Emg as usize];
            if bytes.len() != 8 * self.emg_names.len() || s.v.len() != self.emg_names.len() {
                return false;
            }
            let Some(row) = s.next_row(log) else {
                return false;
            };
            // Written before the finite check: a rejected row is not
            // counted (`n` unchanged), and `message` overwrites it.
            let mut finite = true;
            for (c, b) in s.v.iter_mut().zip(bytes.chunks_exact(8)) {
                let x = f64::from_le_bytes(b.try_into().unwrap_or([0xff; 8]));
                finite &= x.is_finite();
                c[row] = x;
            }
            if !finite {
                return false;
            }
            s.t[row] = log;
            s.n = row + 1;
            true
        } else {
            false
        }
    }

    /// Message `data` of wanted topic `w` (0 pose source, 1 wrench, then
    /// EMG and `/tf_static`), logged at `log` ns, of type `ty`, into `d`.
    fn message(
        &self,
        d: &mut impl Out,
        scratch: &mut Scratch,
        w: usize,
        log: i64,
        data: &[u8],
        ty: &str,
    ) -> std::result::Result<(), String> {
        if w == 0 {
            match self.src {
                PoseSource::Pose(_) => {
                    let (h, p, q) = cdr::pose_stamped(data).map_err(|e| e.to_string())?;
                    let t = self.pick(h, log);
                    increasing(d.last(Which::Pose).as_ref(), t, "stamp")?;
                    let v = [p[0], p[1], p[2], q[0], q[1], q[2], q[3]];
                    finite(&POSE_NAMES, &v)?;
                    let q = unit(q)?;
                    d.push(Which::Pose, t, &[p[0], p[1], p[2], q[0], q[1], q[2], q[3]])?;
                }
                PoseSource::Joints(_, model) => {
                    let n = model.dof();
                    let joint_q = &mut scratch.joint_q;
                    joint_q.clear();
                    joint_q.resize(n, f64::NAN);
                    let joints = model.joints();
                    let mut bad: Option<String> = None;
                    let h = cdr::joint_state(data, |name, q| {
                        if let Some(i) = joints.iter().position(|j| j.name == name) {
                            if !q.is_finite() && bad.is_none() {
                                bad = Some(format!(
                                    "position of joint `{name}` = {q}; expected a finite number"
                                ));
                            }
                            joint_q[i] = q;
                        }
                    })
                    .map_err(|e| e.to_string())?;
                    if let Some(b) = bad {
                        return Err(b);
                    }
                    if let Some(i) = joint_q.iter().position(|q| q.is_nan()) {
                        return Err(format!(
                            "no position of joint `{}` of the robot model",
                            joints[i].name
                        ));
                    }
                    let t = self.pick(h, log);
                    increasing(d.last(Which::Pose).as_ref(), t, "stamp")?;
                    let x = model
                        .forward_kinematics(joint_q)
                        .map_err(|e| e.to_string())?;
                    let q = x.rotation.quaternion();
                    d.push(
                        Which::Pose,
                        t,
                        &[
                            x.translation.x,
                            x.translation.y,
                            x.translation.z,
                            q.w,
                            q.i,
                            q.j,
                            q.k,
                        ],
                    )?;
                }
                PoseSource::Tf(..) => {
                    let edges = d.edges().ok_or("TF is read in one pass")?;
                    tf_edges(data, log, false, edges, |h, l| self.pick(h, l))?
                }
            }
        } else if w == 1 {
            let (h, f, tq) = cdr::wrench_stamped(data).map_err(|e| e.to_string())?;
            let t = self.pick(h, log);
            increasing(d.last(Which::Wrench).as_ref(), t, "stamp")?;
            let v = [f[0], f[1], f[2], tq[0], tq[1], tq[2]];
            finite(&WRENCH_NAMES, &v)?;
            d.push(Which::Wrench, t, &v)?;
        } else if Some(w) == self.emg_at {
            let names = self.emg_names;
            let a = cdr::multi_array_data(data, ty == FLOAT32_ARRAY).map_err(|e| e.to_string())?;
            if a.len() != names.len() {
                return Err(format!(
                    "{} entries; emg_channels names {} ({})",
                    a.len(),
                    names.len(),
                    names.join(", ")
                ));
            }
            scratch.emg.clear();
            scratch.emg.extend(a.iter());
            if let Some((i, v)) = scratch.emg.iter().enumerate().find(|(_, v)| !v.is_finite()) {
                return Err(format!("{} = {v}; expected a finite number", names[i]));
            }
            increasing(d.last(Which::Emg).as_ref(), log, "log time")?;
            d.push(Which::Emg, log, &scratch.emg)?;
        } else if Some(w) == self.tf_static_at {
            let edges = d.edges().ok_or("TF is read in one pass")?;
            tf_edges(data, log, true, edges, |h, l| self.pick(h, l))?;
        }
        Ok(())
    }
}

fn finite(names: &[&str], vals: &[f64]) -> std::result::Result<(), String> {
    match vals.iter().position(|v| !v.is_finite()) {
        None => Ok(()),
        Some(i) => Err(format!(
            "{} = {}; expected a finite number",
            names[i], vals[i]
        )),
    }
}

fn increasing(prev: Option<&i64>, t: i64, what: &str) -> std::result::Result<(), String> {
    match prev {
        Some(&p) if t <= p => Err(format!(
            "{what} {}.{:09} s is not after the previous message's {}.{:09} s; stamps must be strictly increasing",
            t.div_euclid(1_000_000_000),
            t.rem_euclid(1_000_000_000),
            p.div_euclid(1_000_000_000),
            p.rem_euclid(1_000_000_000)
        )),
        _ => Ok(()),
    }
}

/// A unit quaternion `[w, x, y, z]` within 1 % (normalised), else an error.
fn unit(q: [f64; 4]) -> std::result::Result<[f64; 4], String> {
    let n = (q[0] * q[0] + q[1] * q[1] + q[2] * q[2] + q[3] * q[3]).sqrt();
    if (n - 1.0).abs() > 0.01 {
        return Err(format!(
            "orientation (w, x, y, z) = ({}, {}, {}, {}) has norm {n}; expected a unit quaternion",
            q[0], q[1], q[2], q[3]
        ));
    }
    Ok(if n == 1.0 {
        q
    } else {
        [q[0] / n, q[1] / n, q[2] / n, q[3] / n]
    })
}

fn iso(p: [f64; 3], q: [f64; 4]) -> Isometry3<f64> {
    Isometry3::from_parts(
        Translation3::new(p[0], p[1], p[2]),
        UnitQuaternion::new_unchecked(Quaternion::new(q[0], q[1], q[2], q[3])),
    )
}

const POSE_NAMES: [&str; 7] = ["x", "y", "z", "qw", "qx", "qy", "qz"];
const WRENCH_NAMES: [&str; 6] = ["fx", "fy", "fz", "tx", "ty", "tz"];

/// Loads the robot model of `[robot]`.
fn robot_model(parts: &BagManifestParts, dir: &Path) -> Result<Box<RobotModel>> {
    let m = &parts.manifest;
    let Some(r) = &parts.robot else {
        let j = parts.bag.get_ref().joints.as_ref().expect("joints given");
        return Err(Error::data(
            m.at(j.span(), "bag.joints"),
            "the pose from joint states needs the robot: add `[robot] model = \"lwr4plus\"` (or a URDF file with `base` and `tip` links)",
        ));
    };
    let r = r.get_ref();
    let mut model = robot_chain(m, r, dir)?;
    if let Some(t) = &r.tool {
        let tool = taskframe_robot_model::tools::tool(t.get_ref())
            .map_err(|e| Error::data(m.at(t.span(), "robot.tool"), e.to_string()))?;
        model.set_tool(tool.tcp);
    }
    Ok(model)
}

fn robot_chain(m: &Manifest, r: &RobotTable, dir: &Path) -> Result<Box<RobotModel>> {
    let at = m.at(r.model.span(), "robot.model");
    let name = r.model.get_ref();
    if name == "lwr4plus" {
        return Ok(Box::new(taskframe_robot_model::lwr4plus()));
    }
    let (Some(base), Some(tip)) = (&r.base, &r.tip) else {
        return Err(Error::data(
            at,
            format!("`{name}` is a URDF file: give its `base` and `tip` links in [robot] (or use model = \"lwr4plus\")"),
        ));
    };
    let file = dir.join(name);
    RobotModel::from_urdf_file(&file, base, tip)
        .map(Box::new)
        .map_err(|e| Error::data(at, format!("{}: {e}", file.display())))
}

/// Reads the trial directory `dir` (its `trial.toml` with `[bag]`) as trial
/// `name`.
pub fn read_bag_trial(dir: &Path, name: &str, opts: &ReadOptions) -> Result<Trial> {
    let parts = read_manifest(dir)?;
    let m = &parts.manifest;
    let b = parts.bag.get_ref();
    let stamp = b
        .stamp
        .as_ref()
        .map_or(StampSource::Header, |s| *s.get_ref());
    let keep_rot = b.orientation.unwrap_or(true);
    let keep_torque = b.torque.unwrap_or(true);

    // Which pose source: exactly one.
    let given: Vec<&str> = [
        b.pose.as_ref().map(|_| "pose"),
        b.tf.as_ref().map(|_| "tf"),
        b.joints.as_ref().map(|_| "joints"),
    ]
    .into_iter()
    .flatten()
    .collect();
    if given.len() != 1 {
        return Err(Error::data(
            m.at(parts.bag.span(), "bag"),
            if given.is_empty() {
                "[bag] needs the tool pose: `pose = \"<PoseStamped topic>\"`, `tf = [\"<parent frame>\", \"<child frame>\"]` or `joints = \"<JointState topic>\"`".to_string()
            } else {
                format!(
                    "[bag] gives the pose {} ways ({}); give one",
                    given.len(),
                    given.join(", ")
                )
            },
        ));
    }
    let pose_src = if let Some(p) = &b.pose {
        PoseSource::Pose(p.get_ref().clone())
    } else if let Some(tf) = &b.tf {
        match &tf.get_ref()[..] {
            [a, c] => PoseSource::Tf(a.clone(), c.clone()),
            v => {
                return Err(Error::data(
                    m.at(tf.span(), "bag.tf"),
                    format!(
                        "{} frames; expected [\"<parent frame>\", \"<child frame>\"]",
                        v.len()
                    ),
                ))
            }
        }
    } else {
        let model = robot_model(&parts, dir)?;
        PoseSource::Joints(b.joints.as_ref().expect("given").get_ref().clone(), model)
    };
    let emg_names: Vec<String> = match (&b.emg, &b.emg_channels, &m.file.emg) {
        (Some(_), Some(c), Some(_)) if !c.get_ref().is_empty() => c.get_ref().clone(),
        (Some(e), None, _) => {
            return Err(Error::data(
                m.at(e.span(), "bag.emg_channels"),
                "[bag] emg needs `emg_channels = [\"PM\", …]`: the names of the array's entries, in order",
            ))
        }
        (Some(_), Some(c), _) if c.get_ref().is_empty() => {
            return Err(Error::data(
                m.at(c.span(), "bag.emg_channels"),
                "no channel name; expected the names of the array's entries, in order",
            ))
        }
        (Some(e), Some(_), None) => {
            return Err(Error::data(
                m.at(e.span(), "emg"),
                "[bag] emg is given but trial.toml has no [emg] table; add `[emg]` with `kind` and `mvc`",
            ))
        }
        (None, Some(c), _) => {
            return Err(Error::data(
                m.at(c.span(), "bag.emg_channels"),
                "emg_channels without `emg = \"<topic>\"`",
            ))
        }
        (None, None, Some(e)) => {
            return Err(Error::data(
                m.at(e.span(), "emg"),
                "trial.toml has an [emg] table but [bag] names no `emg` topic",
            ))
        }
        _ => Vec::new(),
    };
    if let Some(c) = &b.emg_channels {
        let v = c.get_ref();
        if let Some(d) = v.iter().enumerate().find(|(i, n)| v[..*i].contains(n)) {
            return Err(Error::data(
                m.at(c.span(), "bag.emg_channels"),
                format!("channel `{}` is named twice", d.1),
            ));
        }
    }

    let bag_path = dir.join(b.path.get_ref());
    let bag = Bag::open(&bag_path).map_err(|e| match e {
        Error::Data { location, message } if location.file == bag_path && !bag_path.exists() => {
            Error::data(
                m.at(b.path.span(), "bag.path"),
                format!("{}: {message}", location.file.display()),
            )
        }
        e => e,
    })?;

    // The wanted topics: 0 pose source, 1 wrench, [2 emg], then TF topics.
    let mut wants = Vec::new();
    match &pose_src {
        PoseSource::Pose(t) => wants.push(Want {
            topic: t.clone(),
            role: "pose",
            types: &[POSE_STAMPED],
        }),
        PoseSource::Joints(t, ..) => wants.push(Want {
            topic: t.clone(),
            role: "joints",
            types: &[JOINT_STATE],
        }),
        PoseSource::Tf(..) => wants.push(Want {
            topic: "/tf".into(),
            role: "tf",
            types: &[TF_MESSAGE],
        }),
    }
    wants.push(Want {
        topic: b.wrench.get_ref().clone(),
        role: "wrench",
        types: &[WRENCH_STAMPED],
    });
    let emg_at = b.emg.as_ref().map(|e| {
        wants.push(Want {
            topic: e.get_ref().clone(),
            role: "emg",
            types: &[FLOAT64_ARRAY, FLOAT32_ARRAY],
        });
        wants.len() - 1
    });
    let tf_static_at = matches!(pose_src, PoseSource::Tf(..)).then(|| {
        wants.push(Want {
            topic: "/tf_static".into(),
            role: "tf_static",
            types: &[TF_MESSAGE],
        });
        wants.len() - 1
    });
    for (i, w) in wants.iter().enumerate() {
        if let Some(j) = wants[..i].iter().position(|x| x.topic == w.topic) {
            return Err(Error::data(
                m.at(parts.bag.span(), "bag"),
                format!(
                    "topic `{}` is both {} and {}",
                    w.topic, wants[j].role, w.role
                ),
            ));
        }
    }

    let dec = Decoder {
        src: &pose_src,
        stamp,
        emg_names: &emg_names,
        emg_at,
        tf_static_at,
    };
    // The chunks decoded on every core (a bag with a summary section, and
    // a pose that is not from TF), else, or on any error, in one pass in
    // file order, whose errors name the message.
    let parallel = if matches!(pose_src, PoseSource::Tf(..)) {
        None
    } else {
        read_parallel(&bag, &wants, &dec, emg_names.len())
    };
    let (decoded, scan) = match parallel {
        Some(x) => x,
        None => {
            let mut d = Decoded::new(emg_names.len());
            // Room for the declared message counts (metadata.yaml), so the
            // columns are not regrown.
            if !matches!(pose_src, PoseSource::Tf(..)) {
                d.acc[0].reserve(bag.count_hint(&wants[0].topic));
            }
            d.acc[1].reserve(bag.count_hint(&wants[1].topic));
            if let Some(w) = emg_at {
                d.acc[2].reserve(bag.count_hint(&wants[w].topic));
            }
            let mut scratch = Scratch::default();
            let scan = bag.scan(&wants, |w, _k, log, data, ty| {
                dec.message(&mut d, &mut scratch, w, log, data, ty)
            })?;
            (d, scan)
        }
    };
    let Decoded {
        acc: [pose, wrench, emg],
        edges,
    } = decoded;

    let start = bag.metadata_start_ns.or(scan.min_log_ns).unwrap_or(0);
    // In place (same size): no second allocation of the time columns.
    // The difference in i128: exact, so the same value as in i64 where that
    // does not overflow, and no overflow on a corrupt file's timestamps.
    let secs = |ns: Vec<i64>| -> Vec<f64> {
        ns.into_iter()
            .map(|t| (i128::from(t) - i128::from(start)) as f64 / 1e9)
            .collect()
    };

    // The pose stream.
    let (pose_topic, pose) = match &pose_src {
        PoseSource::Pose(t) | PoseSource::Joints(t, ..) => {
            if pose.t.is_empty() {
                return Err(missing_topic(&bag.path, &wants[0], &scan));
            }
            (t.clone(), pose)
        }
        PoseSource::Tf(parent, child) => {
            let acc = tf_chain(&bag.path, parent, child, &edges, &scan)?;
            (format!("/tf {parent} -> {child}"), acc)
        }
    };
    if wrench.t.is_empty() {
        return Err(missing_topic(&bag.path, &wants[1], &scan));
    }
    if let Some(w) = emg_at {
        if emg.t.is_empty() {
            return Err(missing_topic(&bag.path, &wants[w], &scan));
        }
    }
    for (acc, topic) in [(&pose, &pose_topic), (&wrench, b.wrench.get_ref())] {
        if acc.t.len() < 2 {
            return Err(Error::data(
                Location::file(&bag.path).key(topic.as_str()),
                format!("{} message; a stream needs at least 2", acc.t.len()),
            ));
        }
    }
    if emg_at.is_some() && emg.t.len() < 2 {
        return Err(Error::data(
            Location::file(&bag.path).key(b.emg.as_ref().unwrap().get_ref().as_str()),
            "1 message; a stream needs at least 2",
        ));
    }

    let label = |topic: &str| PathBuf::from(format!("{} {topic}", bag.path.display()));
    let [x, y, z, qw, qx, qy, qz]: [Vec<f64>; 7] = pose.v.try_into().expect("7 columns");
    let [fx, fy, fz, tx, ty, tz]: [Vec<f64>; 6] = wrench.v.try_into().expect("6 columns");
    let streams = SourceStreams {
        motion_file: label(&pose_topic),
        motion_t: secs(pose.t),
        position: [x, y, z],
        orientation: keep_rot.then_some([qw, qx, qy, qz]),
        force_file: label(b.wrench.get_ref()),
        force_t: secs(wrench.t),
        force: [fx, fy, fz],
        torque: keep_torque.then_some([tx, ty, tz]),
        emg: emg_at.map(|_| Stream {
            t: secs(emg.t),
            names: emg_names.clone(),
            columns: emg.v,
        }),
    };
    assemble_streams(m, dir, name, streams, opts)
}

/// Adds the transforms of one TFMessage to `edges`.
fn tf_edges(
    data: &[u8],
    log: i64,
    is_static: bool,
    edges: &mut Vec<Edge>,
    pick: impl Fn(i64, i64) -> i64,
) -> std::result::Result<(), String> {
    let mut err: Option<String> = None;
    cdr::tf_message(data, |tf| {
        if err.is_some() {
            return;
        }
        let v = [
            tf.p[0], tf.p[1], tf.p[2], tf.q[0], tf.q[1], tf.q[2], tf.q[3],
        ];
        if let Err(e) = finite(&POSE_NAMES, &v) {
            err = Some(format!("transform {} -> {}: {e}", tf.parent, tf.child));
            return;
        }
        let q = match unit(tf.q) {
            Ok(q) => q,
            Err(e) => {
                err = Some(format!("transform {} -> {}: {e}", tf.parent, tf.child));
                return;
            }
        };
        let i = match edges
            .iter()
            .position(|(p, c, _, _)| p == tf.parent && c == tf.child)
        {
            Some(i) => i,
            None => {
                edges.push((
                    tf.parent.to_string(),
                    tf.child.to_string(),
                    is_static,
                    Acc::new(7),
                ));
                edges.len() - 1
            }
        };
        let e = &mut edges[i];
        e.2 &= is_static;
        let t = pick(tf.t, log);
        if !is_static {
            if let Err(m) = increasing(e.3.t.last(), t, "stamp") {
                err = Some(format!("transform {} -> {}: {m}", tf.parent, tf.child));
                return;
            }
        }
        e.3.push(t, &[tf.p[0], tf.p[1], tf.p[2], q[0], q[1], q[2], q[3]]);
    })
    .map_err(|e| e.to_string())?;
    err.map_or(Ok(()), Err)
}

/// The pose of `child` in `parent` along the TF tree: static transforms and
/// at most one moving one, whose stamps the samples get.
fn tf_chain(
    bag: &Path,
    parent: &str,
    child: &str,
    edges: &[Edge],
    scan: &crate::bag::Scan,
) -> Result<Acc> {
    let key = format!("tf {parent} -> {child}");
    let frames = || {
        let mut v: Vec<String> = edges
            .iter()
            .map(|(p, c, s, _)| format!("{p} -> {c}{}", if *s { " (static)" } else { "" }))
            .collect();
        v.dedup();
        if v.is_empty() {
            format!(
                "no transform at all (topics: {})",
                scan.topics
                    .iter()
                    .map(|t| format!("{} ({})", t.topic, t.ty))
                    .collect::<Vec<_>>()
                    .join(", ")
            )
        } else {
            v.join(", ")
        }
    };
    // Walk up from the child.
    let mut chain: Vec<usize> = Vec::new();
    let mut frame = child.to_string();
    while frame != parent {
        let Some(i) = edges.iter().position(|(_, c, _, _)| *c == frame) else {
            return Err(Error::data(
                Location::file(bag).key(key),
                format!("no transform chain from `{parent}` to `{child}`: frame `{frame}` has no parent; the bag's transforms: {}", frames()),
            ));
        };
        if chain.contains(&i) || chain.len() > edges.len() {
            return Err(Error::data(
                Location::file(bag).key(key),
                "the TF tree has a cycle",
            ));
        }
        chain.push(i);
        frame = edges[i].0.clone();
    }
    chain.reverse(); // parent first
    let moving: Vec<usize> = chain.iter().copied().filter(|&i| !edges[i].2).collect();
    let (samples, times): (Vec<Isometry3<f64>>, Vec<i64>) = match moving[..] {
        [] => {
            return Err(Error::data(
                Location::file(bag).key(key),
                format!("every transform from `{parent}` to `{child}` is static; the pose needs a moving one on /tf"),
            ))
        }
        [i] => {
            let a = &edges[i].3;
            let isos = (0..a.t.len())
                .map(|k| {
                    iso(
                        [a.v[0][k], a.v[1][k], a.v[2][k]],
                        [a.v[3][k], a.v[4][k], a.v[5][k], a.v[6][k]],
                    )
                })
                .collect();
            (isos, a.t.clone())
        }
        _ => {
            return Err(Error::data(
                Location::file(bag).key(key),
                format!(
                    "{} moving transforms between `{parent}` and `{child}` ({}); only one moving transform (plus static ones) is read",
                    moving.len(),
                    moving
                        .iter()
                        .map(|&i| format!("{} -> {}", edges[i].0, edges[i].1))
                        .collect::<Vec<_>>()
                        .join(", ")
                ),
            ))
        }
    };
    let fixed = |i: usize| {
        let a = &edges[i].3;
        let k = a.t.len() - 1;
        iso(
            [a.v[0][k], a.v[1][k], a.v[2][k]],
            [a.v[3][k], a.v[4][k], a.v[5][k], a.v[6][k]],
        )
    };
    let mv = moving[0];
    let pos = chain.iter().position(|&i| i == mv).expect("on chain");
    let before = chain[..pos]
        .iter()
        .fold(Isometry3::identity(), |acc, &i| acc * fixed(i));
    let after = chain[pos + 1..]
        .iter()
        .fold(Isometry3::identity(), |acc, &i| acc * fixed(i));
    let mut out = Acc::new(7);
    for (x, t) in samples.iter().zip(times) {
        let w = before * x * after;
        let q = w.rotation.quaternion();
        out.push(
            t,
            &[
                w.translation.x,
                w.translation.y,
                w.translation.z,
                q.w,
                q.i,
                q.j,
                q.k,
            ],
        );
    }
    Ok(out)
}
