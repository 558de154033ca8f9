//! The segmentation report: what a segmenter found in each trial and why
//! it kept or rejected each candidate (JSON `segmentation`, the HTML
//! timeline).
//!
//! A segmenter returns it from [`crate::plugin::Segmenter::segment_report`];
//! the default implementation reports the segments only (no active window,
//! no period, no rejections), so every segmenter has one.

use serde_json::{json, Value};

use crate::phase::Segment;
use crate::report::num;
use crate::trial::Trial;

/// A candidate repetition that a segmenter did not keep.
#[derive(Debug, Clone, PartialEq)]
pub struct Rejected {
    /// Start time, s.
    pub start: f64,
    /// End time, s.
    pub end: f64,
    /// Why it was rejected (one sentence with the measured figure and its
    /// limit).
    pub reason: String,
}

/// The segmentation of one trial.
#[derive(Debug, Clone, PartialEq, Default)]
pub struct TrialSegmentation {
    /// The trial's name.
    pub trial: String,
    /// The signal the segmenter followed (a column, a projection such as
    /// `pc1(x,y)`, or a list of channels).
    pub signal: String,
    /// The active windows `[start, end]` (s) in which repetitions were
    /// searched; empty: the whole recording.
    pub active: Vec<[f64; 2]>,
    /// The period found (s), where the segmenter finds one.
    pub period_s: Option<f64>,
    /// The kept segments, in time order.
    pub segments: Vec<Segment>,
    /// One quality figure per kept segment (see
    /// [`SegmentationReport::quality`] for its meaning; lower is better).
    pub quality: Vec<f64>,
    /// Candidates that were not kept, in time order.
    pub rejected: Vec<Rejected>,
    /// True when the segments are back-to-back cycles of a periodic motion
    /// (each ends where the next starts): their mean is a closed cycle and
    /// a rhythmic primitive fits it.
    pub periodic: bool,
}

/// The segmentation of every trial of a recipe.
#[derive(Debug, Clone, PartialEq, Default)]
pub struct SegmentationReport {
    /// The segmenter plugin's name.
    pub method: String,
    /// What the per-segment quality figure is (e.g. "relative prediction
    /// error rms(e)/std(u)", "normalised DTW distance").
    pub quality: String,
    /// One entry per trial, in recipe order.
    pub trials: Vec<TrialSegmentation>,
}

impl SegmentationReport {
    /// A report with the segments only (the default of
    /// [`crate::plugin::Segmenter::segment_report`]).
    pub fn basic(method: &str, trials: &[Trial], segments: &[Vec<Segment>]) -> Self {
        SegmentationReport {
            method: method.to_string(),
            quality: String::new(),
            trials: trials
                .iter()
                .zip(segments)
                .map(|(t, s)| TrialSegmentation {
                    trial: t.name.clone(),
                    segments: s.clone(),
                    quality: Vec::new(),
                    periodic: back_to_back(s),
                    ..Default::default()
                })
                .collect(),
        }
    }

    /// The segments of every trial (the segmenter's result).
    pub fn segments(&self) -> Vec<Vec<Segment>> {
        self.trials.iter().map(|t| t.segments.clone()).collect()
    }

    /// True when every trial's segments are back-to-back cycles
    /// ([`TrialSegmentation::periodic`]) and there is at least one trial.
    pub fn periodic(&self) -> bool {
        !self.trials.is_empty() && self.trials.iter().all(|t| t.periodic)
    }

    /// The JSON object `segmentation` of the report: method, quality
    /// measure, `periodic`, per trial its signal, active windows, period,
    /// segments with quality and rejected candidates, and `rejected`: every
    /// rejection of every trial with its trial name and reason.
    pub fn to_json(&self) -> Value {
        let pair = |a: f64, b: f64| json!([num(a), num(b)]);
        let trials: Vec<Value> = self
            .trials
            .iter()
            .map(|t| {
                json!({
                    "trial": t.trial,
                    "signal": t.signal,
                    "active": t.active.iter().map(|w| pair(w[0], w[1])).collect::<Vec<_>>(),
                    "period_s": t.period_s.map_or(Value::Null, num),
                    "periodic": t.periodic,
                    "segments": t.segments.iter().enumerate().map(|(i, s)| json!({
                        "start": num(s.start),
                        "end": num(s.end),
                        "quality": t.quality.get(i).copied().map_or(Value::Null, num),
                    })).collect::<Vec<_>>(),
                    "rejected": t.rejected.iter().map(rejected_json).collect::<Vec<_>>(),
                })
            })
            .collect();
        let rejected: Vec<Value> = self
            .trials
            .iter()
            .flat_map(|t| {
                t.rejected.iter().map(|r| {
                    let mut v = rejected_json(r);
                    v["trial"] = json!(t.trial);
                    v
                })
            })
            .collect();
        json!({
            "method": self.method,
            "quality": self.quality,
            "periodic": self.periodic(),
            "trials": trials,
            "rejected": rejected,
        })
    }
}

fn rejected_json(r: &Rejected) -> Value {
    json!({ "start": num(r.start), "end": num(r.end), "reason": r.reason })
}

/// True when there are at least two segments and each ends where the next
/// starts (within 1 % of the mean segment duration): back-to-back cycles.
pub fn back_to_back(segments: &[Segment]) -> bool {
    if segments.len() < 2 {
        return false;
    }
    let mean = segments.iter().map(|s| s.end - s.start).sum::<f64>() / segments.len() as f64;
    segments
        .windows(2)
        .all(|w| (w[1].start - w[0].end).abs() <= 0.01 * mean)
}

/// Checks the segmenter contract on one trial's segments: each has
/// `start < end`, lies inside `[t0, t1]`, and they are in time order
/// without overlap. Returns the first violation.
pub fn check_segments(segments: &[Segment], t0: f64, t1: f64) -> Result<(), String> {
    for (i, s) in segments.iter().enumerate() {
        if !(s.start.is_finite() && s.end.is_finite() && s.start < s.end) {
            return Err(format!("segment {i}: [{}, {}] is empty", s.start, s.end));
        }
        if s.start < t0 - 1e-9 || s.end > t1 + 1e-9 {
            return Err(format!(
                "segment {i}: [{}, {}] is outside the recording [{t0}, {t1}]",
                s.start, s.end
            ));
        }
        if i > 0 && s.start < segments[i - 1].end - 1e-9 {
            return Err(format!(
                "segment {i}: starts at {} before segment {} ends at {}",
                s.start,
                i - 1,
                segments[i - 1].end
            ));
        }
    }
    Ok(())
}
