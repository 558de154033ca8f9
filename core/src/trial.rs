//! Recorded trials: streams with one clock each.

use std::path::PathBuf;

use crate::axis::Axis;

/// One sampled stream (motion, force or EMG) with its own clock.
///
/// Samples are stored column-major: `columns[c][k]` is column `c` at time
/// `t[k]`. `t` is strictly increasing and has at least two samples.
#[derive(Debug, Clone, PartialEq, Default)]
pub struct Stream {
    /// Time of each sample, s, strictly increasing.
    pub t: Vec<f64>,
    /// Column names, in the order of `columns`.
    pub names: Vec<String>,
    /// One vector per column, each as long as `t`.
    pub columns: Vec<Vec<f64>>,
}

impl Stream {
    /// An empty stream with the given column names.
    pub fn with_names(names: &[&str]) -> Self {
        Stream {
            t: Vec::new(),
            names: names.iter().map(|s| s.to_string()).collect(),
            columns: vec![Vec::new(); names.len()],
        }
    }

    /// The column called `name`, if any.
    pub fn column(&self, name: &str) -> Option<&[f64]> {
        self.names
            .iter()
            .position(|n| n == name)
            .map(|i| self.columns[i].as_slice())
    }

    /// Number of samples.
    pub fn len(&self) -> usize {
        self.t.len()
    }

    /// True when there are no samples.
    pub fn is_empty(&self) -> bool {
        self.t.is_empty()
    }

    /// First and last time stamp.
    pub fn span(&self) -> Option<(f64, f64)> {
        Some((*self.t.first()?, *self.t.last()?))
    }

    /// Appends one sample; `values` follow `names`.
    pub fn push(&mut self, t: f64, values: &[f64]) {
        self.t.push(t);
        for (c, v) in self.columns.iter_mut().zip(values) {
            c.push(*v);
        }
    }
}

/// What `emg.csv` holds.
#[derive(Debug, Clone, Copy, PartialEq, Eq)]
pub enum EmgKind {
    /// Raw EMG samples; the pipeline computes the envelope (method.md §4).
    Raw,
    /// An already computed envelope (same unit as the MVC values).
    Envelope,
}

/// EMG of a trial with its per-channel MVC.
#[derive(Debug, Clone, PartialEq)]
pub struct Emg {
    /// The samples, one column per muscle.
    pub stream: Stream,
    /// Raw or envelope.
    pub kind: EmgKind,
    /// Envelope value at maximal voluntary contraction, one per column of
    /// `stream`, each > 0.
    pub mvc: Vec<f64>,
}

/// One demonstration session (recording-format.md).
#[derive(Debug, Clone, PartialEq)]
pub struct Trial {
    /// The name used in reports and in `[run] schedule`: for recorded
    /// trials the last component of the directory listed in `trials`.
    pub name: String,
    /// The manifest's optional `name`.
    pub title: Option<String>,
    /// Where the trial came from (directory), for messages.
    pub source: PathBuf,
    /// Tool pose in the task frame: `x y z` (m), optional `rx ry rz` (rad).
    pub motion: Stream,
    /// Force the tool exerts on the environment: `fx fy fz` (N), optional
    /// `tx ty tz` (N·m).
    pub force: Stream,
    /// Muscle activity, where recorded.
    pub emg: Option<Emg>,
    /// Manual segment bounds `[start, end]` (s), where given.
    pub bounds: Option<Vec<[f64; 2]>>,
}

impl Trial {
    /// The axes present in this trial: x, y, z always; rotational axes when
    /// both the motion and the force stream have their columns.
    pub fn axes(&self) -> Vec<Axis> {
        Axis::ALL
            .into_iter()
            .filter(|a| {
                self.motion.column(a.motion()).is_some() && self.force.column(a.force()).is_some()
            })
            .collect()
    }

    /// The time span common to motion and force (and EMG when present).
    pub fn common_span(&self) -> (f64, f64) {
        let (mut a, mut b) = self.motion.span().unwrap_or((0.0, 0.0));
        let mut clip = |s: &Stream| {
            if let Some((s0, s1)) = s.span() {
                a = a.max(s0);
                b = b.min(s1);
            }
        };
        clip(&self.force);
        if let Some(e) = &self.emg {
            clip(&e.stream);
        }
        (a, b)
    }
}
