//! `taskframe record RECIPE --out DIR [--trials N]` for `[robot] plugin =
//! "kuka-fri"`: kinesthetic teaching (docs/kinesthetic.md), registered as
//! the `kuka-fri` recorder (core's [`Recorder`]), so the binary
//! finds it by the recipe's robot plugin. Connects like `taskframe run`
//! but only monitors (the client never commands motion), records what the
//! robot measures ([`crate::record`]) and writes one trial directory per
//! demonstration in the recording format (docs/recording-format.md), with
//! `[segments]` from the recipe's segmenter, plus a `recipe.toml` that
//! analyses them (`manual` segmentation) and runs the result.
//!
//! The cycle thread only fills a bounded channel; this module's writer
//! thread builds the trials, segments and writes them. Each trial is
//! written to a temporary directory and renamed, so a trial directory is
//! always complete; `recipe.toml` is rewritten (also by rename) after each
//! trial, so whatever ends the session, the directory analyses.

use std::io::IsTerminal as _;
use std::path::{Path, PathBuf};
use std::sync::atomic::{AtomicBool, AtomicU32};
use std::sync::mpsc::{sync_channel, Receiver, TryRecvError};
use std::sync::Arc;

use taskframe_core::output::write_dir_atomically;
use taskframe_core::params::PluginParams;
use taskframe_core::plugin::Segmenter;
use taskframe_core::trial::{Emg, EmgKind, Stream};
use taskframe_core::{recording, Error, Recipe, Trial};

use crate::record::{
    record_fri1, record_sunrise, Activity, Msg, RecordParams, Recorder as SessionRecorder, Sample,
    SessionEnd,
};
use crate::{FriClient, FriParams};
use taskframe_core::recorder::{RecordOptions, Recorder, Recording};
use taskframe_core::registry::PluginEntry;

/// Why `taskframe record` refused or failed, outside the FRI session and
/// the recipe: each is core's `Error::Stage { stage: "record" }` with this
/// error as its source (`record: <error>`).
#[derive(Debug, thiserror::Error)]
#[non_exhaustive]
pub enum RecordCmdError {
    /// `--out` has files.
    #[error("{} exists and is not empty: record into a new or empty directory (nothing was overwritten)", .0.display())]
    OutNotEmpty(PathBuf),
    /// `--out` is a file.
    #[error("{} is a file, not a directory: {source}", path.display())]
    OutIsFile {
        /// The `--out` path.
        path: PathBuf,
        /// The error of reading it as a directory.
        #[source]
        source: std::io::Error,
    },
    /// The recipe has no `[robot]`.
    #[error("{}: `taskframe record` needs a [robot] table with plugin = \"kuka-fri\"", .0.display())]
    NoRobot(PathBuf),
    /// `--trials 0`.
    #[error("--trials must be at least 1")]
    ZeroTrials,
    /// The writer thread could not be started.
    #[error("cannot start the writer thread: {0}")]
    WriterThread(#[source] std::io::Error),
    /// The writer thread panicked.
    #[error("the writer thread panicked")]
    WriterPanicked,
    /// The written recipe could not be serialised.
    #[error("recipe.toml: {0}")]
    RecipeToml(#[source] toml::ser::Error),
}

impl From<RecordCmdError> for Error {
    /// `record: <error>`, with the [`RecordCmdError`] kept as the source.
    fn from(e: RecordCmdError) -> Self {
        Error::caused("record", e)
    }
}

/// The `kuka-fri` recorder: [`record`], its summary as the text, and a
/// lost connection as [`Recording::lost`].
struct FriRecorder;

impl Recorder for FriRecorder {
    fn record(
        &self,
        recipe_path: &Path,
        out: &Path,
        opts: &RecordOptions<'_>,
    ) -> Result<Recording, Error> {
        let s = record(
            recipe_path,
            out,
            &Options {
                trials: opts.trials,
                quiet: opts.quiet,
                stop: opts.stop,
                keys: opts.keys.clone(),
            },
        )?;
        let lost = match &s.end {
            SessionEnd::Lost(m) => Some(format!(
                "connection lost ({m}); {} completed trial(s) kept{}",
                s.written.len(),
                s.cut
                    .as_ref()
                    .map(|c| format!(", trial `{c}` was cut (kept apart in incomplete/)"))
                    .unwrap_or_default()
            )),
            _ => None,
        };
        Ok(Recording {
            text: s.text(out),
            lost,
        })
    }
}

taskframe_core::inventory::submit! {
    PluginEntry::<dyn Recorder> {
        name: "kuka-fri",
        summary: "kinesthetic teaching on a KUKA arm over FRI (Sunrise or FRI 1.x): monitors only, records pose, wrench (external-torque estimate or [robot.record.ft]) and EMG per demonstration (docs/kinesthetic.md)",
        params: &[],
        build: |_, _| Ok(Box::new(FriRecorder)),
    }
}

/// The client of the recipe's controller family.
enum Client {
    Sunrise(Box<FriClient>),
    Fri1(Box<crate::fri1_client::Fri1Client>),
}

/// Options of one recording.
pub struct Options<'a> {
    /// Demonstrations to record (overrides `[robot.record] trials`).
    pub trials: Option<usize>,
    /// No progress line.
    pub quiet: bool,
    /// Set from outside (Ctrl-C) to stop.
    pub stop: &'a AtomicBool,
    /// Key presses so far (`split = "key"`), counted by the caller.
    pub keys: Arc<AtomicU32>,
}

/// One written trial.
#[derive(Debug, Clone)]
pub struct Written {
    /// Its name (directory).
    pub name: String,
    /// Samples.
    pub samples: usize,
    /// First and last time, s.
    pub span: [f64; 2],
    /// Segments the segmenter found (0: none, see `problems`).
    pub segments: usize,
}

/// What a recording did.
#[derive(Debug)]
pub struct Summary {
    /// The trials written, in order.
    pub written: Vec<Written>,
    /// Movements dropped as too short: (index, length s).
    pub dropped: Vec<(usize, f64)>,
    /// The demonstration that was open when the session ended (its name),
    /// kept apart in `incomplete/`.
    pub cut: Option<String>,
    /// How the session ended.
    pub end: SessionEnd,
    /// Problems found while writing (segmentation failures).
    pub problems: Vec<String>,
    /// Which force source was used (a sentence).
    pub force_source: String,
    /// Cycle handling (receipt → reply, recorder included): p50, p99,
    /// max, µs; cycles.
    pub handling_us: [f64; 3],
    /// Cycles handled.
    pub cycles: u64,
    /// Missed cycles the client counted.
    pub missed: u64,
    /// Samples the writer had no room for (must be 0).
    pub overflow: u64,
    /// Whether EMG was recorded alongside.
    pub emg: bool,
    /// The F/T sensor, when the force came from one: its description and
    /// counters.
    pub ft: Option<(String, taskframe_core::sensor::SensorCounters)>,
}

impl Summary {
    /// The report printed at the end.
    pub fn text(&self, out: &Path) -> String {
        use std::fmt::Write as _;
        let mut s = String::new();
        let _ = writeln!(
            s,
            "recorded {} trial(s) in {}:",
            self.written.len(),
            out.display()
        );
        for w in &self.written {
            let _ = writeln!(
                s,
                "  {:<12} {:>7} samples  {:.2}–{:.2} s  {} segments",
                w.name, w.samples, w.span[0], w.span[1], w.segments
            );
        }
        for (i, l) in &self.dropped {
            let _ = writeln!(
                s,
                "  (a movement of {l:.2} s before trial {} was shorter than min_trial_s: dropped)",
                i + 1
            );
        }
        if let Some(c) = &self.cut {
            let _ = writeln!(
                s,
                "  trial `{c}` was cut when the session ended ({}): kept apart in {}, not in recipe.toml",
                end_text(&self.end),
                out.join("incomplete").join(c).display()
            );
        }
        for p in &self.problems {
            let _ = writeln!(s, "  warning: {p}");
        }
        let _ = writeln!(s, "force: {}", self.force_source);
        if let Some((d, c)) = &self.ft {
            let _ = writeln!(
                s,
                "F/T stream {d}: {} readings, {} lost, {} out of order, {} bad packets, {} with a status flag{}",
                c.received,
                c.lost,
                c.out_of_order,
                c.bad,
                c.status_flagged,
                if c.status_flagged > 0 {
                    format!(" (last 0x{:08x})", c.last_status)
                } else {
                    String::new()
                }
            );
        }
        if self.emg {
            let _ = writeln!(
                s,
                "EMG: recorded alongside, cut per trial (stiffness from the EMG)"
            );
        } else {
            let _ = writeln!(
                s,
                "EMG: none recorded, so the analysis uses the constant stiffness K_const of [stiffness] (K = K_const + k_K |F|)"
            );
        }
        let _ = writeln!(
            s,
            "session: {}; {} cycles, handling p50 {:.1} µs, p99 {:.1} µs, max {:.1} µs; {} missed cycles; {} samples lost by the writer",
            end_text(&self.end),
            self.cycles,
            self.handling_us[0],
            self.handling_us[1],
            self.handling_us[2],
            self.missed,
            self.overflow
        );
        let _ = writeln!(
            s,
            "next: taskframe analyze {}",
            out.join("recipe.toml").display()
        );
        s
    }
}

fn end_text(e: &SessionEnd) -> String {
    match e {
        SessionEnd::Done => "the requested trials are complete".into(),
        SessionEnd::Closed(m) => format!("the controller ended it: {m}"),
        SessionEnd::Lost(m) => format!("connection lost: {m}"),
        SessionEnd::Stopped => "stopped (Ctrl-C)".into(),
    }
}

/// Checks `out`: absent (created here: `Ok(true)`), or an empty directory
/// (`Ok(false)`).
fn prepare_out(out: &Path) -> Result<bool, Error> {
    match std::fs::read_dir(out) {
        Ok(mut it) => {
            if it.next().is_some() {
                return Err(RecordCmdError::OutNotEmpty(out.to_path_buf()).into());
            }
            Ok(false)
        }
        Err(e) if e.kind() == std::io::ErrorKind::NotFound => {
            std::fs::create_dir_all(out).map_err(|e| Error::io(out, e))?;
            Ok(true)
        }
        Err(e) if out.is_file() => Err(RecordCmdError::OutIsFile {
            path: out.to_path_buf(),
            source: e,
        }
        .into()),
        Err(e) => Err(Error::io(out, e)),
    }
}

/// The `[robot.record]` parameters, checked (errors name the key and line).
fn record_params(robot: &PluginParams) -> Result<RecordParams, Error> {
    let pp = PluginParams {
        table_path: vec!["robot".into(), "record".into()],
        source: robot.source.clone(),
        table: toml::Table::new(),
    };
    let p: RecordParams = pp.parse()?;
    p.check().map_err(|(k, m)| Error::Recipe(pp.error(k, m)))?;
    Ok(p)
}

/// An EMG recording made alongside: its stream, kind and MVC per column.
fn emg_source(
    recipe: &Recipe,
    p: &RecordParams,
    robot: &PluginParams,
) -> Result<Option<(Stream, EmgKind, Vec<f64>)>, Error> {
    let Some(e) = &p.emg else { return Ok(None) };
    let pp = PluginParams {
        table_path: vec!["robot".into(), "record".into(), "emg".into()],
        source: robot.source.clone(),
        table: toml::Table::new(),
    };
    let kind = match e.kind.as_str() {
        "raw" => EmgKind::Raw,
        "envelope" => EmgKind::Envelope,
        other => {
            return Err(Error::Recipe(pp.error(
                "kind",
                format!("`kind` is \"raw\" or \"envelope\", not \"{other}\""),
            )))
        }
    };
    let path = recipe.context.resolve(&e.file);
    let stream = taskframe_recording::read_stream(&path)?;
    let mut mvc = Vec::new();
    for n in &stream.names {
        let v = e
            .mvc
            .get(n)
            .and_then(|v| v.as_float().or(v.as_integer().map(|i| i as f64)));
        match v {
            Some(v) if v.is_finite() && v > 0.0 => mvc.push(v),
            _ => {
                return Err(Error::Recipe(pp.error(
                    "mvc",
                    format!(
                        "an MVC > 0 is needed for EMG column `{n}` of {}",
                        path.display()
                    ),
                )))
            }
        }
    }
    Ok(Some((stream, kind, mvc)))
}

/// Records from the robot of `recipe_path` into `out`.
pub fn record(recipe_path: &Path, out: &Path, opts: &Options) -> Result<Summary, Error> {
    let recipe = Recipe::load(recipe_path)?;
    let Some(robot) = &recipe.robot else {
        return Err(RecordCmdError::NoRobot(recipe_path.to_path_buf()).into());
    };
    if robot.plugin != "kuka-fri" {
        let mut e = robot.params.error(
            "plugin",
            format!(
                "`taskframe record` records from a KUKA arm over FRI: [robot] plugin = \"kuka-fri\", not \"{}\"",
                robot.plugin
            ),
        );
        if let (Some(l), Some(p)) = (robot.line, e.problems.first_mut()) {
            p.location = p.location.clone().line(l);
        }
        return Err(Error::Recipe(e));
    }
    let fp: FriParams = robot.params.parse()?;
    let fri1 = fp.sdk == "fri1";
    let mut rp = record_params(&robot.params)?;
    if let Some(n) = opts.trials {
        if n == 0 {
            return Err(RecordCmdError::ZeroTrials.into());
        }
        rp.trials = Some(n);
    }
    let emg = emg_source(&recipe, &rp, &robot.params)?;
    if recipe.segmenter.plugin == "manual" {
        let mut e = recipe.segmenter.params.error(
            "plugin",
            "the recorded trials get their [segments] bounds from the recipe's segmenter: choose one that finds them (\"afo\" or \"dtw\"), not \"manual\"",
        );
        if let (Some(l), Some(p)) = (recipe.segmenter.line, e.problems.first_mut()) {
            p.location = p.location.clone().line(l);
        }
        return Err(Error::Recipe(e));
    }
    let segmenter = recipe.segmenter.build::<dyn Segmenter>(&recipe.context)?;
    let mut ft = ft_sensor(&rp, &robot.params, &recipe)?;
    if let Some(f) = &mut ft {
        f.start().map_err(|e| Error::caused("record", e))?;
    }
    let mut client = if fri1 {
        Client::Fri1(Box::new(crate::fri1_client::Fri1Client::from_params_in(
            &robot.params,
            &recipe.context,
        )?))
    } else {
        Client::Sunrise(Box::new(FriClient::from_params_in(
            &robot.params,
            &recipe.context,
        )?))
    };
    let created = prepare_out(out)?;
    let weight = if rp.tool_weight && fp.tool != "none" {
        ", the tool's weight taken out"
    } else {
        ""
    };
    let bias = if rp.bias {
        ", bias taken out (mean over the rest before the first demonstration)"
    } else {
        ""
    };
    let force_source = if let Some(f) = &ft {
        format!(
            "{}, the F/T sensor's wrench moved to the TCP in the task frame (mount sensor_xyz, sensor_rpy){}",
            f.describe(),
            if rp.bias {
                ", bias taken out (mean over the rest before the first demonstration)"
            } else {
                ""
            }
        )
    } else if fri1 {
        format!(
            "the controller's estimated TCP force/torque (FRI 1.x estExtTcpFT; model {}, tool {}){weight}{bias}",
            fp.model.as_deref().unwrap_or("lwr4+"),
            fp.tool,
        )
    } else {
        format!(
            "the controller's external joint torques (Sunrise FRI {}), mapped to the TCP wrench by the damped pseudo-inverse of Jᵀ (model {}, tool {}){weight}{bias}",
            fp.sdk,
            fp.model.as_deref().unwrap_or("iiwa14"),
            fp.tool,
        )
    };
    let base = written_recipe_base(&recipe)?;
    let (tx, rx) = sync_channel::<Msg>(1 << 16);
    let period = fp.send_period_ms as f64 * 1e-3 * fp.receive_multiplier as f64;
    let task_frame = crate::model::isometry(fp.task_frame_xyz, fp.task_frame_rpy);
    let mut rec = SessionRecorder::new(rp.clone(), &fp.tool, &task_frame, fri1, period, tx);
    if let Some(f) = ft {
        rec.set_ft(f);
    }
    let writer = Writer {
        out: out.to_path_buf(),
        p: rp,
        segmenter,
        base,
        emg: emg.clone(),
        current: None,
        written: Vec::new(),
        dropped: Vec::new(),
        problems: Vec::new(),
        header: format!(
            "# Recorded by `taskframe record` from {} (kinesthetic teaching, docs/kinesthetic.md).\n# Pose: forward kinematics of the measured joint positions ([robot] model, tool, task frame).\n# Force: {}.\n",
            recipe_path.display(),
            force_source
        ),
        progress: !opts.quiet,
        tty: std::io::stderr().is_terminal(),
        last_state: None,
    };
    let handle = std::thread::Builder::new()
        .name("record-writer".into())
        .spawn(move || writer.run(rx))
        .map_err(RecordCmdError::WriterThread)?;
    let end = match &mut client {
        Client::Sunrise(c) => record_sunrise(c, &mut rec, opts.stop, &opts.keys),
        Client::Fri1(c) => record_fri1(c, &mut rec, opts.stop, &opts.keys),
    };
    let overflow = rec.overflow;
    let ft = rec.ft_counters();
    drop(rec);
    let w = handle.join().map_err(|_| RecordCmdError::WriterPanicked)?;
    let end = match end {
        Ok(e) => e,
        Err(e) => {
            // Nothing was recorded: leave no directory we made.
            if created {
                let _ = std::fs::remove_dir(out);
            }
            return Err(Error::caused("record", e));
        }
    };
    let mut w = w?;
    let cut = match w.current.take() {
        Some((i, samples)) if !samples.is_empty() => {
            let name = w.p.trial_name(i);
            let trial = w.trial(i, &name, &samples, None);
            let dir = out.join("incomplete").join(&name);
            write_dir_atomically(&dir, |tmp| recording::write_trial(tmp, &trial))?;
            Some(name)
        }
        _ => None,
    };
    let (h, missed) = match &client {
        Client::Sunrise(c) => (c.handling(), c.counters().missed),
        Client::Fri1(c) => (c.handling(), c.counters().missed),
    };
    Ok(Summary {
        written: w.written,
        dropped: w.dropped,
        cut,
        end,
        problems: w.problems,
        force_source,
        handling_us: [h.quantile_us(0.5), h.quantile_us(0.99), h.max_us()],
        cycles: h.count(),
        missed,
        overflow,
        emg: emg.is_some(),
        ft,
    })
}

/// The F/T sensor of `[robot.record.ft]` (built, not started), when the
/// force comes from one; errors name the key and line.
fn ft_sensor(
    rp: &RecordParams,
    robot: &PluginParams,
    recipe: &Recipe,
) -> Result<Option<Box<dyn taskframe_core::sensor::WrenchSource>>, Error> {
    let Some(t) = &rp.ft else { return Ok(None) };
    if rp.force_source() != crate::record::ForceSource::Ft {
        return Ok(None);
    }
    let pp = PluginParams {
        table_path: vec!["robot".into(), "record".into(), "ft".into()],
        source: robot.source.clone(),
        table: t.clone(),
    };
    let Some(name) = t.get("plugin").and_then(|v| v.as_str()) else {
        return Err(Error::Recipe(pp.error(
            "plugin",
            "[robot.record.ft] needs `plugin = \"netft\"` (the F/T sensor's plugin)",
        )));
    };
    let reg = taskframe_core::registry::Registry::<dyn taskframe_core::sensor::WrenchSource>::get();
    Ok(Some(reg.build(name, &pp, &recipe.context)?))
}

/// The recipe the recorded trials get: the original's tables with `[data]`
/// = these trials, `[segmenter] manual`, `[output] dir = "out"`, and the
/// guide taken out of `[robot.emulator]` (so that `taskframe fri-emulator`
/// on it emulates the robot for `taskframe run`); URDF paths made absolute.
fn written_recipe_base(recipe: &Recipe) -> Result<toml::Table, Error> {
    let mut t: toml::Table = recipe.source.text.parse().map_err(|e: toml::de::Error| {
        Error::context(
            "record",
            format!("{}: {e}", recipe.source.path.display()),
            e,
        )
    })?;
    t.insert(
        "name".into(),
        toml::Value::String(format!("{} (recorded)", recipe.name)),
    );
    let mut seg = toml::Table::new();
    seg.insert("plugin".into(), "manual".into());
    t.insert("segmenter".into(), toml::Value::Table(seg));
    let mut o = toml::Table::new();
    o.insert("dir".into(), "out".into());
    t.insert("output".into(), toml::Value::Table(o));
    let absolute = |tab: &mut toml::Table| {
        if let Some(toml::Value::String(u)) = tab.get("urdf") {
            let p = recipe.context.resolve(u);
            tab.insert("urdf".into(), toml::Value::String(p.display().to_string()));
        }
    };
    if let Some(toml::Value::Table(r)) = t.get_mut("robot") {
        absolute(r);
        if let Some(toml::Value::Table(e)) = r.get_mut("emulator") {
            e.remove("guide");
            if let Some(toml::Value::Table(s)) = e.get_mut("sim") {
                absolute(s);
            }
        }
    }
    Ok(t)
}

struct Writer {
    out: PathBuf,
    p: RecordParams,
    segmenter: Box<dyn Segmenter>,
    base: toml::Table,
    emg: Option<(Stream, EmgKind, Vec<f64>)>,
    current: Option<(usize, Vec<Sample>)>,
    written: Vec<Written>,
    dropped: Vec<(usize, f64)>,
    problems: Vec<String>,
    header: String,
    progress: bool,
    tty: bool,
    last_state: Option<Activity>,
}

impl Writer {
    fn run(mut self, rx: Receiver<Msg>) -> Result<Writer, Error> {
        loop {
            match rx.try_recv() {
                Ok(m) => self.handle(m)?,
                // Polling: the cycle thread never wakes a sleeping receiver
                // (no system call on its side).
                Err(TryRecvError::Empty) => std::thread::sleep(std::time::Duration::from_millis(2)),
                Err(TryRecvError::Disconnected) => break,
            }
        }
        if self.progress && self.tty {
            eprintln!();
        }
        Ok(self)
    }

    fn handle(&mut self, m: Msg) -> Result<(), Error> {
        match m {
            Msg::Begin { index } => {
                self.current = Some((index, Vec::with_capacity(1 << 14)));
            }
            Msg::Sample(s) => {
                if let Some((_, v)) = &mut self.current {
                    v.push(s);
                }
            }
            Msg::Dropped { index, length_s } => {
                self.current = None;
                self.dropped.push((index, length_s));
            }
            Msg::End { index, t_end } => {
                if let Some((i, mut v)) = self.current.take() {
                    debug_assert_eq!(i, index);
                    v.retain(|s| s.t <= t_end);
                    self.write(index, &v)?;
                }
            }
            Msg::Progress { t, state } => self.show(t, state),
        }
        Ok(())
    }

    fn show(&mut self, t: f64, state: Activity) {
        if !self.progress {
            return;
        }
        let n = self.p.trials.map(|n| format!("/{n}")).unwrap_or_default();
        let line = match state {
            Activity::Waiting => format!(
                "recording · {} trial(s) done{n} · {t:7.2} s · waiting for a demonstration ({})",
                self.written.len(),
                match self.p.split {
                    crate::record::SplitMode::Key => "press Enter to begin",
                    _ => "move to begin",
                }
            ),
            Activity::Demonstrating(i) => format!(
                "recording · trial {}{n} `{}` · {t:7.2} s · demonstrating",
                i + 1,
                self.p.trial_name(i)
            ),
        };
        if self.tty {
            eprint!("\r{line:<90}");
        } else if self.last_state != Some(state) {
            eprintln!("{line}");
        }
        self.last_state = Some(state);
    }

    /// The trial of samples `v` (with the EMG cut to its span).
    fn trial(&self, i: usize, name: &str, v: &[Sample], bounds: Option<Vec<[f64; 2]>>) -> Trial {
        let t: Vec<f64> = v.iter().map(|s| s.t).collect();
        let col = |f: &dyn Fn(&Sample) -> f64| v.iter().map(f).collect::<Vec<f64>>();
        let motion = Stream {
            t: t.clone(),
            names: ["x", "y", "z", "qw", "qx", "qy", "qz"]
                .iter()
                .map(|s| s.to_string())
                .collect(),
            columns: vec![
                col(&|s| s.p[0]),
                col(&|s| s.p[1]),
                col(&|s| s.p[2]),
                col(&|s| s.q[0]),
                col(&|s| s.q[1]),
                col(&|s| s.q[2]),
                col(&|s| s.q[3]),
            ],
        };
        let n = if self.p.torques { 6 } else { 3 };
        let names = ["fx", "fy", "fz", "tx", "ty", "tz"];
        let force = Stream {
            t: t.clone(),
            names: names[..n].iter().map(|s| s.to_string()).collect(),
            columns: (0..n).map(|k| col(&|s| s.w[k])).collect(),
        };
        let emg = self.emg.as_ref().map(|(st, kind, mvc)| {
            let (a, b) = (
                t.first().copied().unwrap_or(0.0),
                t.last().copied().unwrap_or(0.0),
            );
            let keep: Vec<usize> = (0..st.t.len())
                .filter(|&k| st.t[k] >= a && st.t[k] <= b)
                .collect();
            Emg {
                stream: Stream {
                    t: keep.iter().map(|&k| st.t[k]).collect(),
                    names: st.names.clone(),
                    columns: st
                        .columns
                        .iter()
                        .map(|c| keep.iter().map(|&k| c[k]).collect())
                        .collect(),
                },
                kind: *kind,
                mvc: mvc.clone(),
            }
        });
        Trial {
            name: name.to_string(),
            title: Some(format!("kinesthetic demonstration {} ({name})", i + 1)),
            source: self.out.join(name),
            motion,
            force,
            emg,
            bounds,
        }
    }

    fn write(&mut self, i: usize, v: &[Sample]) -> Result<(), Error> {
        let name = self.p.trial_name(i);
        if v.len() < 2 {
            self.problems.push(format!(
                "trial `{name}` had fewer than 2 samples: not written"
            ));
            return Ok(());
        }
        let mut trial = self.trial(i, &name, v, None);
        let mut segments = 0;
        match self.segmenter.segment(std::slice::from_ref(&trial)) {
            Ok(s) if s.first().is_some_and(|s| !s.is_empty()) => {
                segments = s[0].len();
                trial.bounds = Some(s[0].iter().map(|g| [g.start, g.end]).collect());
            }
            Ok(_) => self.problems.push(format!(
                "trial `{name}`: the segmenter found no segments; written without [segments]"
            )),
            Err(e) => self.problems.push(format!(
                "trial `{name}`: the segmenter failed ({e}); written without [segments]"
            )),
        }
        let dir = self.out.join(&name);
        let manifest = format!(
            "{}{}\n[frames]\norientation = \"quaternion\"   # motion.csv: qw qx qy qz\n",
            self.header,
            recording::manifest_toml(&trial)
        );
        write_dir_atomically(&dir, |tmp| {
            recording::write_trial(tmp, &trial)?;
            let p = tmp.join("trial.toml");
            std::fs::write(&p, &manifest).map_err(|e| Error::io(&p, e))
        })?;
        self.written.push(Written {
            name,
            samples: v.len(),
            span: [v[0].t, v[v.len() - 1].t],
            segments,
        });
        self.write_recipe()
    }

    /// `recipe.toml` for the trials written so far (by rename).
    fn write_recipe(&self) -> Result<(), Error> {
        let mut t = self.base.clone();
        let mut d = toml::Table::new();
        d.insert("plugin".into(), "recorded".into());
        d.insert(
            "trials".into(),
            toml::Value::Array(
                self.written
                    .iter()
                    .map(|w| toml::Value::String(w.name.clone()))
                    .collect(),
            ),
        );
        t.insert("data".into(), toml::Value::Table(d));
        let body = toml::to_string(&t).map_err(RecordCmdError::RecipeToml)?;
        let text = format!(
            "# Written by `taskframe record`: the recorded trials, segmented by the\n# original recipe's segmenter ([segments] in each trial.toml), analysed with\n# `manual` segmentation. {}\n{}{body}",
            if self.emg.is_some() {
                "EMG was recorded alongside."
            } else {
                "No EMG was recorded: the stiffness is the constant\n# K_const of [stiffness] (K = K_const + k_K |F|)."
            },
            self.header
        );
        let p = self.out.join("recipe.toml");
        let tmp = self.out.join(".recipe.toml.tmp");
        std::fs::write(&tmp, text).map_err(|e| Error::io(&tmp, e))?;
        std::fs::rename(&tmp, &p).map_err(|e| Error::io(&p, e))
    }
}
