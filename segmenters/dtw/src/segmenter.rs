//! The `dtw` segmenter plugin (recipe.md): finds every repetition of a
//! template in every trial with [`crate::spring`], and warps each found
//! repetition onto the template's time axis ([`Segment::warp`]).
//!
//! Steps (docs/segmentation-dtw.md):
//! 1. motion and force of each trial are resampled onto a common clock at
//!    `rate_hz` (default 100 Hz): mean of the input samples within ±half a
//!    period of each output time when the input is faster, linear
//!    interpolation otherwise;
//! 2. the template `[t_start, t_end]` of trial `template_trial` is sampled
//!    on the same clock (`m` samples);
//! 3. every channel is z-normalised (`normalize = "trial"`, default): the
//!    template with its own mean and standard deviation `σ_c`, each trial
//!    with those of its own repetitions (found in a first pass with the
//!    trial's whole-recording statistics); `normalize = "template"`: every
//!    trial with the template's. Each `σ_c` is floored at
//!    `std_floor · max σ` of the channels of the same kind (translation,
//!    rotation, force, torque);
//! 4. SPRING with squared cost, on block means of `q` samples
//!    (`template_samples`), separately inside each active window and in
//!    each stretch between them; inside an active window, every stretch
//!    that no match covers and that could hold one is searched again on its
//!    own (SPRING drops a repetition whose best path shares a sample with a
//!    better neighbour), skipped when the envelope bound of the template
//!    against it already exceeds the threshold; each match refined at
//!    `rate_hz` in a
//!    corridor around its coarse path ([`crate::subsequence`]), and with a
//!    discovered template in continuous motion its ends moved to the
//!    nearest maximum of the template's feature channel (docs: "Coarse to
//!    fine"; an end into a rest to where the motion leaves the maximum's
//!    band, `snap_to_maxima`); neighbours that overlap after refinement
//!    are cut in the middle of the overlap. A match is accepted when its
//!    normalised (on the coarse
//!    clock: m and S of the decimated template)
//!    distance `δ = D / (m · S)` is at most `threshold`, where
//!    `S = (1/m) Σ_i ‖ŷ_i − mean ŷ‖²` is the template's self-scale (its
//!    mean squared deviation after normalisation, = number of channels
//!    without floor). A constant signal at the template's mean has δ ≥ 1.
//! 5. `align = "dtw"`: DTW path between template and segment; warp entry `i`
//!    is the mid-time of the segment samples matched to template sample `i`,
//!    with the ends pinned to the segment's start and end.

use serde::Deserialize;
use taskframe_core::error::Result;
use taskframe_core::params::PluginParams;
use taskframe_core::plugin::{BuildContext, Segmenter};
use taskframe_core::registry::{ParamDoc, PluginEntry};
use taskframe_core::segmentation::{back_to_back, Rejected, SegmentationReport, TrialSegmentation};
use taskframe_core::trial::Stream;
use taskframe_core::{Axis, Error, RecipeError, Segment, Trial};

use crate::discover::Analysis;
use crate::dtw::{warping_path_nd, Cost, DtwError, Options, Series};
use crate::spring::{Spring, SpringOptions};
use crate::subsequence::Corridor;

/// How a found segment is mapped onto the phase grid.
#[derive(Debug, Clone, Copy, PartialEq, Eq, Default, Deserialize)]
#[serde(rename_all = "lowercase")]
pub enum Align {
    /// Warped onto the template's time axis by the DTW path (default).
    #[default]
    Dtw,
    /// Linear in time between start and end (as `manual`).
    Linear,
}

/// What of the motion channels is matched.
#[derive(Debug, Clone, Copy, PartialEq, Eq, Default, Deserialize)]
#[serde(rename_all = "lowercase")]
pub enum Motion {
    /// Velocity when a motion channel of the template does not return to
    /// its start (its end differs from its start by more than half its
    /// range: an advancing drill, a drift), position otherwise (default).
    #[default]
    Auto,
    /// Positions as recorded.
    Position,
    /// Velocities (central differences over ±50 ms): insensitive to a
    /// position offset or drift between repetitions, e.g. a drill that
    /// advances and does not return.
    Velocity,
}

/// True when a motion channel of the template (row-major m × d) does not
/// return: its end differs from its start by more than half its range over
/// the template (a drill that advances, a drift). `motion = "auto"` then
/// matches velocities.
///
/// With `still_ends` (a template that runs from one rest to the next, so
/// that the motion is still at both ends: [`crate::discover::Discovery::rests`]),
/// also true when one of the template's main motion channels (standard
/// deviation at least half the largest of the motion channels') does not
/// return once smoothed by a centred moving mean over `2 r + 1` samples,
/// `r = max(1, ⌊m / 20⌋)` (truncated at the ends): on the raw samples the
/// noise widens the range and moves the two ends, so a push that advances
/// by a few times the position noise can come out as one that returns
/// (drilling seed 28 `low`: x advances about 1.2 mm over the template
/// [18.08, 19.92] s with ±0.3 mm of noise, 0.46 of its raw range;
/// positions were then matched, and only the pushes near the template's
/// depth were found, 4 of 15). Only main channels: a channel that is noise
/// around a constant (a wiping's normal axis) drifts once smoothed. Only
/// still ends: a truncated mean at an end where the channel moves (a
/// wiping circle's y at x's maximum) lags that end by about `r / 2`
/// samples, in opposite directions at the two ends.
fn does_not_return(raw: &[f64], is_motion: &[bool], still_ends: bool) -> bool {
    let d = is_motion.len();
    let m = raw.len() / d.max(1);
    if m < 2 {
        return false;
    }
    let col = |c: usize| (0..m).map(move |i| raw[i * d + c]);
    let range_of = |v: &mut dyn Iterator<Item = f64>| {
        let (lo, hi) = v.fold((f64::INFINITY, f64::NEG_INFINITY), |(a, b), v| {
            (a.min(v), b.max(v))
        });
        hi - lo
    };
    let motion: Vec<usize> = (0..d).filter(|&c| is_motion[c]).collect();
    let raw_rule = motion.iter().any(|&c| {
        let range = range_of(&mut col(c));
        range > 0.0 && (raw[(m - 1) * d + c] - raw[c]).abs() > 0.5 * range
    });
    if raw_rule || !still_ends {
        return raw_rule;
    }
    let sd = |c: usize| {
        let mean = col(c).sum::<f64>() / m as f64;
        (col(c).map(|v| (v - mean) * (v - mean)).sum::<f64>() / m as f64).sqrt()
    };
    let top = motion.iter().map(|&c| sd(c)).fold(0.0, f64::max);
    let r = (m / 20).max(1);
    motion
        .iter()
        .filter(|&&c| top > 0.0 && sd(c) >= 0.5 * top)
        .any(|&c| {
            // Prefix sums of the channel, for the moving mean.
            let mut cum = vec![0.0; m + 1];
            for (i, v) in col(c).enumerate() {
                cum[i + 1] = cum[i] + v;
            }
            let smooth = |i: usize| {
                let (a, b) = (i.saturating_sub(r), (i + r + 1).min(m));
                (cum[b] - cum[a]) / (b - a) as f64
            };
            let range = range_of(&mut (0..m).map(smooth));
            range > 0.0 && (smooth(m - 1) - smooth(0)).abs() > 0.5 * range
        })
}

/// Whose statistics z-normalise the channels.
#[derive(Debug, Clone, Copy, PartialEq, Eq, Default, Deserialize)]
#[serde(rename_all = "lowercase")]
pub enum Normalize {
    /// The template's mean and standard deviation, one affine map for every
    /// trial.
    Template,
    /// Each trial with the mean and standard deviation of its own
    /// repetitions, the template with its own (default): invariant to a
    /// per-trial gain and offset such as a different force level or sensor
    /// bias, and to the trial's rest fraction. Two passes: the repetitions
    /// are first found with each trial's whole-recording statistics.
    #[default]
    Trial,
}

/// Parameters of the `dtw` segmenter (recipe table `[segmenter]`).
#[derive(Debug, Clone, PartialEq, Deserialize)]
#[serde(deny_unknown_fields, default)]
pub struct DtwParams {
    /// Template `[t_start, t_end]`, s, in trial `template_trial`; default:
    /// the first `[segments]` bound of that trial.
    pub template: Option<[f64; 2]>,
    /// The trial holding the template (its name in the recipe); default:
    /// the first trial.
    pub template_trial: Option<String>,
    /// Channels matched (`x` … `rz`, `fx` … `tz`); default: the
    /// translations and forces `x y z fx fy fz` present in all trials
    /// (channels constant over the template are left out).
    pub channels: Option<Vec<String>>,
    /// Largest accepted normalised distance `δ = D / (m · S)` (module docs).
    pub threshold: f64,
    /// Sakoe-Chiba radius as a fraction of the template length (for the
    /// search and the alignment); default: no band.
    pub band: Option<f64>,
    /// `dtw` (default) or `linear`.
    pub align: Align,
    /// Common clock for matching, Hz.
    pub rate_hz: f64,
    /// Shortest accepted repetition, as a fraction of the template length.
    pub min_length: f64,
    /// Longest accepted repetition, as a multiple of the template length.
    pub max_length: f64,
    /// Floor of each channel's standard deviation, as a fraction of the
    /// largest standard deviation among channels of the same kind.
    pub std_floor: f64,
    /// `trial` (default) or `template` statistics for z-normalisation.
    pub normalize: Normalize,
    /// Match motion `position` (default) or `velocity`.
    pub motion: Motion,
    /// Drop still (rest) stretches at the template's ends before matching
    /// ([`rest_trim`]), so that rests are never part of a repetition.
    pub trim_rest: bool,
    /// Without `template`: take the first `[segments]` bound of
    /// `template_trial` (true) or discover the template
    /// ([`crate::discover`], default).
    pub template_from_bounds: bool,
    /// Reject a match whose force profile correlates with the template's
    /// by less than this (Pearson, over the force channels at the pairs of
    /// the DTW path); 0 switches the check off.
    pub min_force_correlation: f64,
    /// Reject matches outside the active windows ([`crate::discover`]).
    pub active_only: bool,
    /// Matching runs on a clock decimated from `rate_hz` by the integer
    /// factor `q = max(1, ⌊m / template_samples⌋)` (m: template samples at
    /// `rate_hz`), so that the template has about this many samples; the
    /// ends of every match are then refined at `rate_hz`. 0: match at
    /// `rate_hz`.
    pub template_samples: usize,
}

impl Default for DtwParams {
    fn default() -> Self {
        DtwParams {
            template: None,
            template_trial: None,
            channels: None,
            threshold: 1.0,
            band: None,
            align: Align::Dtw,
            rate_hz: 100.0,
            min_length: 0.5,
            max_length: 2.0,
            std_floor: 0.5,
            normalize: Normalize::Trial,
            trim_rest: true,
            motion: Motion::Auto,
            template_from_bounds: false,
            min_force_correlation: 0.5,
            active_only: true,
            template_samples: 40,
        }
    }
}

/// Parameter documentation (generates the user docs).
pub const PARAMS: &[ParamDoc] = &[
    ParamDoc {
        name: "template",
        ty: "[float; 2]",
        default: "discovered",
        doc: "template [t_start, t_end] in seconds, in trial `template_trial`; default: the most repeated stretch at the autocorrelation period",
    },
    ParamDoc {
        name: "template_from_bounds",
        ty: "bool",
        default: "false",
        doc: "without `template`: use the first [segments] bound of `template_trial` instead of discovering one",
    },
    ParamDoc {
        name: "min_force_correlation",
        ty: "float",
        default: "0.5",
        doc: "reject a match whose force profile correlates with the template's by less than this (0: off)",
    },
    ParamDoc {
        name: "active_only",
        ty: "bool",
        default: "true",
        doc: "reject matches outside the active windows (where the motion is energetic and repeats at the period)",
    },
    ParamDoc {
        name: "template_samples",
        ty: "integer",
        default: "40",
        doc: "match on a clock decimated from `rate_hz` so that the template has about this many samples (ends refined at `rate_hz`); 0: match at `rate_hz`",
    },
    ParamDoc {
        name: "template_trial",
        ty: "string",
        default: "the first trial",
        doc: "name (as in [data] trials) of the trial holding the template",
    },
    ParamDoc {
        name: "channels",
        ty: "[string]",
        default: "x y z fx fy fz (those present in every trial)",
        doc: "channels matched: x y z rx ry rz fx fy fz tx ty tz, each z-normalised with the template's statistics",
    },
    ParamDoc {
        name: "threshold",
        ty: "float",
        default: "1.0",
        doc: "largest accepted DTW distance per template sample relative to the template's own variance (a rest at the template's mean scores >= 1)",
    },
    ParamDoc {
        name: "band",
        ty: "float",
        default: "none",
        doc: "Sakoe-Chiba radius as a fraction of the template length, for the search and the alignment",
    },
    ParamDoc {
        name: "align",
        ty: "string",
        default: "\"dtw\"",
        doc: "\"dtw\": each segment warped onto the template's time axis; \"linear\": linear in time",
    },
    ParamDoc {
        name: "rate_hz",
        ty: "float",
        default: "100.0",
        doc: "common clock the streams are resampled to for matching (Hz)",
    },
    ParamDoc {
        name: "min_length",
        ty: "float",
        default: "0.5",
        doc: "shortest accepted repetition, fraction of the template length",
    },
    ParamDoc {
        name: "max_length",
        ty: "float",
        default: "2.0",
        doc: "longest accepted repetition, multiple of the template length",
    },
    ParamDoc {
        name: "std_floor",
        ty: "float",
        default: "0.5",
        doc: "floor of a channel's standard deviation, fraction of the largest among channels of the same kind (0: plain z-normalisation)",
    },
    ParamDoc {
        name: "motion",
        ty: "string",
        default: "\"auto\"",
        doc: "match motion channels as \"position\", \"velocity\" or \"auto\" (velocity when the template does not return to its start) (central differences over ±50 ms; insensitive to offsets and drift between repetitions)",
    },
    ParamDoc {
        name: "trim_rest",
        ty: "bool",
        default: "true",
        doc: "drop rest (still) stretches of at least 15 % of the template at its ends before matching, so found repetitions exclude rests",
    },
    ParamDoc {
        name: "normalize",
        ty: "string",
        default: "\"trial\"",
        doc: "z-normalise each \"trial\" with the statistics of its own repetitions (invariant to per-trial force level and sensor offset) or every trial with the \"template\"'s",
    },
];

/// One found repetition with its match quality.
#[derive(Debug, Clone, PartialEq)]
pub struct Found {
    /// The segment (with its warp when `align = "dtw"`).
    pub segment: Segment,
    /// Normalised distance `δ = D / (m · S)`.
    pub distance: f64,
}

/// The `dtw` segmenter.
#[derive(Debug, Clone)]
pub struct DtwSegmenter {
    params: DtwParams,
    src: PluginParams,
}

const MOTION: [&str; 6] = ["x", "y", "z", "rx", "ry", "rz"];
const FORCE: [&str; 6] = ["fx", "fy", "fz", "tx", "ty", "tz"];

/// Kind of a channel for the standard-deviation floor: 0 translation,
/// 1 rotation, 2 force, 3 torque.
fn kind(name: &str) -> usize {
    let a = Axis::from_name(name).map_or(0, |a| a.index());
    let rot = usize::from(a >= 3);
    if FORCE.contains(&name) {
        2 + rot
    } else {
        rot
    }
}

impl DtwSegmenter {
    /// Parses and checks the recipe table (errors name the key and its
    /// line).
    pub fn from_params(src: &PluginParams) -> std::result::Result<Self, RecipeError> {
        let params: DtwParams = src.parse()?;
        check(&params, src)?;
        Ok(DtwSegmenter {
            params,
            src: src.clone(),
        })
    }

    /// A segmenter with `params` (no recipe: errors name the key only).
    pub fn new(params: DtwParams) -> std::result::Result<Self, RecipeError> {
        let src = PluginParams::empty(&["segmenter"]);
        check(&params, &src)?;
        Ok(DtwSegmenter { params, src })
    }
    /// The parameters.
    pub fn params(&self) -> &DtwParams {
        &self.params
    }

    fn err(&self, key: &str, msg: String) -> Error {
        Error::Recipe(self.src.error(key, msg))
    }

    /// Finds the repetitions of every trial with their normalised distance.
    pub fn find(&self, trials: &[Trial]) -> Result<Vec<Vec<Found>>> {
        self.find_report(trials).map(|(f, _)| f)
    }

    /// Finds the repetitions with their normalised distance and the
    /// segmentation report (active windows, period, rejected matches with
    /// their reasons).
    pub fn find_report(&self, trials: &[Trial]) -> Result<(Vec<Vec<Found>>, SegmentationReport)> {
        let p = &self.params;
        if trials.is_empty() {
            return Err(DtwError::NoTrials.into());
        }
        let ti =
            match &p.template_trial {
                None => 0,
                Some(name) => {
                    trials.iter().position(|t| &t.name == name).ok_or_else(|| {
                        self.err(
                            "template_trial",
                            format!(
                        "template_trial = {name:?} is not a trial of this recipe; trials: {}",
                        trials.iter().map(|t| t.name.as_str()).collect::<Vec<_>>().join(", ")
                    ),
                        )
                    })?
                }
            };
        let tt = &trials[ti];
        // Channels.
        let channels: Vec<String> = match &p.channels {
            Some(c) => {
                for t in trials {
                    for name in c {
                        if column(t, name).is_none() {
                            return Err(self.err(
                                "channels",
                                format!(
                                    "unknown channel `{name}` in trial `{}`: it has motion columns [{}] and force columns [{}]",
                                    t.name,
                                    t.motion.names.join(", "),
                                    t.force.names.join(", ")
                                ),
                            ));
                        }
                    }
                }
                c.clone()
            }
            // Translations and forces: a tool's orientation and torques
            // (wobble, a sensor frame turning with the tool) are noise for
            // finding repetitions; list them in `channels` to match them.
            None => MOTION[..3]
                .iter()
                .chain(FORCE[..3].iter())
                .filter(|n| trials.iter().all(|t| column(t, n).is_some()))
                .map(|n| n.to_string())
                .collect(),
        };
        let mut discovered: Option<crate::discover::Discovery> = None;
        // Each trial's coarse signals and periods, made once.
        let mut analyses: Vec<Option<Analysis>> = vec![None; trials.len()];
        let [ts, te] = match p.template {
            Some(b) => b,
            None => match tt
                .bounds
                .as_ref()
                .and_then(|b| b.first())
                .filter(|_| p.template_from_bounds)
            {
                Some(b) => *b,
                None => match crate::discover::discover_with(
                    tt,
                    analyses[ti].get_or_insert_with(|| Analysis::new(tt, &channels)),
                    &channels,
                ) {
                    Ok(d) => {
                        let t = d.template;
                        discovered = Some(d);
                        t
                    }
                    Err(why) => {
                        return Err(DtwError::NoTemplate {
                            trial: tt.name.clone(),
                            why,
                        }
                        .into())
                    }
                },
            },
        };
        let rate = p.rate_hz;
        let h = 1.0 / rate;
        // Template on its own clock starting at ts.
        let (s0, s1) = span(tt);
        if ts < s0 - 1e-9 || te > s1 + 1e-9 {
            return Err(self.err(
                "template",
                format!(
                    "template [{ts}, {te}] lies outside the recording of trial `{}` [{s0}, {s1}]",
                    tt.name
                ),
            ));
        }
        let m = ((te - ts) * rate).round() as usize + 1;
        if m < 4 {
            return Err(self.err(
                "template",
                format!("template [{ts}, {te}] has only {m} samples at rate_hz = {rate}; it needs at least 4"),
            ));
        }
        // Velocity mode: motion channels become smoothed central
        // differences over ±kv samples; the template is resampled with a
        // margin of kv samples on each side so that its ends are true
        // differences too.
        let is_motion: Vec<bool> = channels
            .iter()
            .map(|c| MOTION.contains(&c.as_str()))
            .collect();
        let velocity = match p.motion {
            Motion::Position => false,
            Motion::Velocity => true,
            Motion::Auto => {
                let clk: Vec<f64> = (0..m).map(|k| (ts + k as f64 * h).clamp(s0, s1)).collect();
                does_not_return(
                    &resample(tt, &channels, &clk, h),
                    &is_motion,
                    discovered.as_ref().is_some_and(|d| d.rests),
                )
            }
        };
        let kv = if velocity {
            ((0.05 * rate).round() as usize).max(1)
        } else {
            0
        };
        let tclock: Vec<f64> = (0..m + 2 * kv)
            .map(|k| (ts + (k as f64 - kv as f64) * h).clamp(s0, s1))
            .collect();
        let mut raw_tpl = resample(tt, &channels, &tclock, h);
        differentiate(&mut raw_tpl, &is_motion, kv, h);
        let raw_tpl_full = raw_tpl;
        let mut raw_tpl = raw_tpl_full[kv * channels.len()..(kv + m) * channels.len()].to_vec();
        let mut m = m;
        // Statistics, kept channels, floor.
        let d0 = channels.len();
        let (mut tmean, mut tsd) = stats(&raw_tpl, d0);
        let mut keep = Vec::new();
        for c in 0..d0 {
            let flat = tsd[c] <= 1e-12 * (1.0 + tmean[c].abs());
            if flat {
                if p.channels.is_some() {
                    return Err(self.err(
                        "channels",
                        format!(
                            "channel `{}` is constant over the template [{ts}, {te}]; it cannot be matched, leave it out",
                            channels[c]
                        ),
                    ));
                }
            } else {
                keep.push(c);
            }
        }
        if keep.is_empty() {
            return Err(self.err(
                "template",
                format!("the template [{ts}, {te}] is constant on every channel; nothing to match"),
            ));
        }
        let d = keep.len();
        let floored = |mean: &[f64], sd: &[f64]| -> Vec<f64> {
            let mut scale = vec![1.0; d0];
            for &c in &keep {
                let k = kind(&channels[c]);
                let top = keep
                    .iter()
                    .filter(|&&q| kind(&channels[q]) == k)
                    .map(|&q| sd[q])
                    .fold(0.0, f64::max);
                scale[c] = sd[c]
                    .max(p.std_floor * top)
                    .max(1e-12 * (1.0 + mean[c].abs()));
            }
            scale
        };
        if p.trim_rest {
            // Trim on the template normalised as for matching (floored
            // scales, dropped channels zero), so noise-only channels do not
            // hide a rest.
            let sc = floored(&tmean, &tsd);
            let z: Vec<f64> = raw_tpl
                .chunks_exact(d0)
                .flat_map(|row| {
                    (0..d0).map(|c| {
                        if keep.contains(&c) {
                            (row[c] - tmean[c]) / sc[c]
                        } else {
                            0.0
                        }
                    })
                })
                .collect();
            let (i0, i1) = rest_trim(&z, d0);
            if i1 + 1 - i0 < m {
                raw_tpl = raw_tpl[i0 * d0..(i1 + 1) * d0].to_vec();
                m = i1 + 1 - i0;
                (tmean, tsd) = stats(&raw_tpl, d0);
            }
        }
        // Every trial on the common clock.
        let clocks: Vec<Vec<f64>> = trials
            .iter()
            .map(|t| {
                let (a, b) = span(t);
                let n = ((b - a) * rate).floor() as usize + 1;
                (0..n).map(|k| (a + k as f64 * h).min(b)).collect()
            })
            .collect();
        let raws: Vec<Vec<f64>> = trials
            .iter()
            .zip(&clocks)
            .map(|(t, c)| {
                let mut r = resample(t, &channels, c, h);
                differentiate(&mut r, &is_motion, kv, h);
                r
            })
            .collect();
        let every_kept = d == d0 && keep.iter().enumerate().all(|(i, &c)| i == c);
        let znorm = |raw: &[f64], (mean, scale): &(Vec<f64>, Vec<f64>)| -> Vec<f64> {
            let n = raw.len() / d0;
            // Every channel kept (the usual case): the same operations
            // over rows of a size known to the compiler.
            if every_kept {
                match d0 {
                    3 => return znorm_all::<3>(raw, mean, scale),
                    6 => return znorm_all::<6>(raw, mean, scale),
                    _ => {}
                }
            }
            let mut out = Vec::with_capacity(n * d);
            for i in 0..n {
                for &c in &keep {
                    out.push((raw[i * d0 + c] - mean[c]) / scale[c]);
                }
            }
            out
        };
        // Coarse to fine: the search runs on block means of q samples
        // (coarse sample K stands for the samples K q … K q + q − 1), each
        // match is then refined at `rate_hz` inside a corridor around its
        // coarse path ([`crate::subsequence`]).
        let q = match p.template_samples {
            0 => 1,
            n => (m / n).max(1),
        };
        let block = |z: &[f64]| -> Vec<f64> { block_means(z, d, q) };
        let mc = m.div_ceil(q);
        let band = p.band.map(|b| (b * m as f64).round() as usize);
        let band_c = p.band.map(|b| (b * mc as f64).round() as usize);
        let spring_opts = |self_scale: f64| SpringOptions {
            threshold: p.threshold * mc as f64 * self_scale,
            cost: Cost::Squared,
            band: band_c,
            min_len: ((p.min_length * mc as f64).ceil() as usize).max(2),
            max_len: (p.max_length * mc as f64).floor() as usize,
        };
        let search =
            |z: &[f64], tpl: &[f64], opts: SpringOptions| -> (Vec<crate::spring::Match>, f64) {
                let tpl_s = Series::trusted(tpl, d);
                let mut sp = Spring::new(tpl_s, opts).with_overlap(2 * usize::from(q > 1));
                let mut found = Vec::new();
                for row in z.chunks_exact(d) {
                    found.extend(sp.push(row));
                }
                found.extend(sp.finish());
                (found, sp.lowest_distance())
            };
        // The same on the motion channels alone (dm of them).
        let search_m =
            |z: &[f64], tpl: &[f64], opts: SpringOptions| -> (Vec<crate::spring::Match>, f64) {
                let dm = tpl.len() / mc;
                let tpl_s = Series::trusted(tpl, dm);
                let mut sp = Spring::new(tpl_s, opts).with_overlap(2 * usize::from(q > 1));
                let mut found = Vec::new();
                for row in z.chunks_exact(dm) {
                    found.extend(sp.push(row));
                }
                found.extend(sp.finish());
                (found, sp.lowest_distance())
            };
        // The affine map (mean, scale) of each trial, and the template's.
        let tmap = (tmean.clone(), floored(&tmean, &tsd));
        let maps: Vec<(Vec<f64>, Vec<f64>)> = match p.normalize {
            Normalize::Template => vec![tmap.clone(); trials.len()],
            Normalize::Trial => {
                // Pass 1: each trial (and the template) with the trial's
                // whole-recording statistics.
                let maps1: Vec<(Vec<f64>, Vec<f64>)> = raws
                    .iter()
                    .map(|raw| {
                        let (mu, sd) = stats(raw, d0);
                        let sc = floored(&mu, &sd);
                        (mu, sc)
                    })
                    .collect();
                let tpl1 = block(&znorm(&raw_tpl, &maps1[ti]));
                let s1 = total_variance(&tpl1, d);
                // Pass 2 uses the statistics of each trial's pass-1
                // repetitions (independent of its rest fraction).
                raws.iter()
                    .zip(maps1)
                    .map(|(raw, map1)| {
                        // The block means of the normalised trial made in
                        // one pass (no normalised copy at full rate).
                        let zc1 = block_means_of(raw, d0, &keep, &map1, q);
                        let (found, _) = search(&zc1, &tpl1, spring_opts(s1));
                        if found.is_empty() {
                            return map1;
                        }
                        let n = raw.len() / d0;
                        // The statistics of the found rows, in their order
                        // (no copy of them).
                        let ranges: Vec<[usize; 2]> = found
                            .iter()
                            .map(|f| [(f.start * q).min(n), ((f.end + 1) * q).min(n)])
                            .collect();
                        let (mu, sd) = stats_of_ranges(raw, d0, &ranges);
                        let sc = floored(&mu, &sd);
                        (mu, sc)
                    })
                    .collect()
            }
        };
        let tpl = znorm(&raw_tpl, &tmap);
        let tpl_c = block(&tpl);
        let self_scale: f64 = keep.iter().map(|&c| (tsd[c] / tmap.1[c]).powi(2)).sum();
        let self_c = total_variance(&tpl_c, d);
        let tpl_s = Series::new(&tpl, d)
            .map_err(|e| Error::context("segmenter", format!("dtw: template: {e}"), e))?;
        let tpl_cs = Series::trusted(&tpl_c, d);
        let norm = m as f64 * self_scale;
        let norm_c = mc as f64 * self_c;
        let tpl_stats = stats(&tpl, d);
        // The motion channels (columns of `keep`), and the decimated
        // template on them alone, for the motion-only search of the
        // stretches that no match covers (below).
        let motion_cols: Vec<usize> = keep
            .iter()
            .enumerate()
            .filter(|(_, &c)| is_motion[c])
            .map(|(j, _)| j)
            .collect();
        let dm = motion_cols.len();
        let only_motion = |z: &[f64]| -> Vec<f64> {
            z.chunks_exact(d)
                .flat_map(|row| motion_cols.iter().map(move |&j| row[j]))
                .collect()
        };
        let tpl_cm = only_motion(&tpl_c);
        let self_cm = if dm > 0 {
            total_variance(&tpl_cm, dm)
        } else {
            0.0
        };
        let force_cols: Vec<usize> = keep
            .iter()
            .enumerate()
            .filter(|(_, &c)| FORCE.contains(&channels[c].as_str()))
            .map(|(j, _)| j)
            .collect();
        let path_opts = |band: Option<usize>| Options {
            cost: Cost::Squared,
            band,
            root: false,
        };
        let mut corridor = Corridor::new();
        let mut out = Vec::with_capacity(trials.len());
        let mut report = SegmentationReport {
            method: "dtw".into(),
            quality: "normalised DTW distance D / (m S) to the template".into(),
            trials: Vec::with_capacity(trials.len()),
        };
        for (k, trial) in trials.iter().enumerate() {
            let clock = &clocks[k];
            let n = clock.len();
            // The normalised trial: at full rate only where a match is
            // refined when the search is decimated (rows `a..b` on demand;
            // the block means made from the raw rows in one pass), whole
            // otherwise. The same operations per value either way.
            let raw_k = &raws[k];
            let zrows = |a: usize, b: usize| znorm(&raw_k[a * d0..b * d0], &maps[k]);
            let z_all = if q > 1 { Vec::new() } else { zrows(0, n) };
            let zc_own;
            let zc: &[f64] = if q > 1 {
                zc_own = block_means_of(raw_k, d0, &keep, &maps[k], q);
                &zc_own
            } else {
                &z_all
            };
            let nc = zc.len() / d;
            let tried = || {
                match &discovered {
                Some(dsc) => format!(
                    "; the template [{:.3}, {:.3}] s of trial `{}` was discovered at the period {:.3} s (autocorrelation strength {:.2} on `{}`)",
                    dsc.template[0], dsc.template[1], tt.name, dsc.period.period_s, dsc.period.strength, dsc.channel
                ),
                None => String::new(),
            }
            };
            let (period_s, windows) = if p.active_only {
                let an = analyses[k].get_or_insert_with(|| Analysis::new(trial, &channels));
                // A trial whose own period is 1.7–2.3 times the
                // discovered template's took a channel that repeats in
                // pairs of repetitions for its period (sawing seed 37
                // `high`: y at 1.92 s, taken by the second-harmonic rule
                // of [`Analysis::best`] over x at 0.94 s, for a template
                // period of 1.06 s); its active windows at that period
                // miss the repetitions that do not repeat a pair (one
                // window, 2 of 15 found). Every trial repeats the same
                // task: the period and windows are then those of the
                // trial's strongest channel that repeats near the
                // template's period (within ±40 %), when there is one.
                let near = discovered
                    .as_ref()
                    .map(|d| d.period.period_s)
                    .filter(|&pd| {
                        k != ti
                            && an.best().is_some_and(|(_, per, _)| {
                                (1.7..=2.3).contains(&(per.period_s / pd))
                            })
                    })
                    .and_then(|pd| an.near(pd));
                match (an.best(), near) {
                    (Some(_), Some((per, w))) => (Some(per.period_s), w),
                    (Some((_, per, _)), None) => (Some(per.period_s), an.windows_s()),
                    (None, _) => (None, Vec::new()),
                }
            } else {
                (discovered.as_ref().map(|d| d.period.period_s), Vec::new())
            };
            // The search runs separately inside each active window and in
            // each stretch between them, so that a match in a rest or an
            // approach (rejected below) cannot shadow a repetition next to
            // it.
            let cidx = |t: f64| -> usize {
                let i = clock.partition_point(|&c| c < t);
                (i / q).min(nc)
            };
            let mut pieces: Vec<([usize; 2], bool)> = Vec::new();
            let mut at = 0usize;
            for w in &windows {
                let (a, b) = (cidx(w[0]).max(at), cidx(w[1]));
                if b <= a {
                    continue;
                }
                if a > at {
                    pieces.push(([at, a], false));
                }
                pieces.push(([a, b], true));
                at = b;
            }
            if at < nc {
                pieces.push(([at, nc], windows.is_empty()));
            }
            let mut found = Vec::new();
            let mut lowest = f64::INFINITY;
            // Coarse starts of the matches found on the motion channels
            // alone (unique: matches of one stretch do not share a start).
            let mut second: Vec<usize> = Vec::new();
            for ([a, b], inside) in pieces {
                let (mut f, low) = search(&zc[a * d..b * d], &tpl_c, spring_opts(self_c));
                if inside {
                    // SPRING reports, among overlapping candidates, the
                    // best only, and drops every cell that started inside
                    // it: a repetition whose best path shares a sample
                    // with a better neighbour is lost with the cells that
                    // could still have matched it (Sakurai et al. 2007,
                    // §4.3). Each stretch that no match covers and that
                    // could hold one is searched again on its own.
                    let slack = usize::from(q > 1);
                    let opts = spring_opts(self_c);
                    for _ in 0..2 {
                        let mut more = Vec::new();
                        let mut from = 0usize;
                        for g in f
                            .iter()
                            .map(|x| [x.start, x.end + 1])
                            .chain([[b - a, b - a]])
                        {
                            let (g0, g1) = (from.saturating_sub(slack), (g[0] + slack).min(b - a));
                            let gap = &zc[(a + g0) * d..(a + g1) * d];
                            if g1 >= g0 + opts.min_len
                                && envelope_bound(gap, &tpl_c, d) <= opts.threshold
                            {
                                let (r, _) = search(gap, &tpl_c, opts);
                                more.extend(r.into_iter().map(|mut x| {
                                    x.start += g0;
                                    x.end += g0;
                                    x
                                }));
                            }
                            from = from.max(g[1]);
                        }
                        if more.is_empty() {
                            break;
                        }
                        f.extend(more);
                        f.sort_by_key(|x| x.start);
                    }
                    // The stretches still uncovered at the two ends of a
                    // window in which the template matched (a group of
                    // repetitions between rests) are searched once more
                    // on the motion channels alone: the first or last
                    // stroke of a group next to a rest keeps the template's motion
                    // but not its tangential forces (friction stops with
                    // the hand), and scores above the threshold on all
                    // channels (wiping: 1.01–1.68, 0.06 on x, y, z). The
                    // force check along the path (below) still guards
                    // against wrong matches, and the threshold, the length
                    // limits and the active window hold as for any match.
                    if dm > 0
                        && dm < d
                        && self_cm > 0.0
                        && p.min_force_correlation > 0.0
                        && !force_cols.is_empty()
                        && !f.is_empty()
                    {
                        let mopts = spring_opts(self_cm);
                        let mut more = Vec::new();
                        let mut from = 0usize;
                        let last = f.len();
                        for (gi, g) in f
                            .iter()
                            .map(|x| [x.start, x.end + 1])
                            .chain([[b - a, b - a]])
                            .enumerate()
                        {
                            let (g0, g1) = (from.saturating_sub(slack), (g[0] + slack).min(b - a));
                            // Only the window's two ends, next to the rests
                            // (or the approach and retreat) around it.
                            if (gi == 0 || gi == last) && g1 >= g0 + mopts.min_len {
                                let gap = only_motion(&zc[(a + g0) * d..(a + g1) * d]);
                                if envelope_bound(&gap, &tpl_cm, dm) <= mopts.threshold {
                                    let (r, _) = search_m(&gap, &tpl_cm, mopts);
                                    more.extend(r.into_iter().map(|mut x| {
                                        x.start += g0;
                                        x.end += g0;
                                        x
                                    }));
                                }
                            }
                            from = from.max(g[1]);
                        }
                        if !more.is_empty() {
                            second.extend(more.iter().map(|x| x.start + a));
                            f.extend(more);
                            f.sort_by_key(|x| x.start);
                        }
                    }
                }
                lowest = lowest.min(low);
                found.extend(f.into_iter().map(|mut f| {
                    f.start += a;
                    f.end += a;
                    (f, inside)
                }));
            }
            if found.is_empty() {
                let low = lowest / norm_c;
                return Err(self.err(
                    "threshold",
                    format!(
                        "no repetition of the template found in trial `{}`: lowest normalised distance {} > threshold = {} (raise `threshold`, or check `channels`/`template`){}",
                        trial.name,
                        if low.is_finite() { format!("{low:.3}") } else { "(none of admissible length)".into() },
                        p.threshold,
                        tried()
                    ),
                ));
            }
            let mut segs: Vec<Found> = Vec::with_capacity(found.len());
            // Whether each of `segs` was found on the motion alone.
            let mut segs_second: Vec<bool> = Vec::with_capacity(found.len());
            let mut rejected = Vec::new();
            for (f, inside) in found {
                let is_second = inside && second.contains(&f.start);
                if !inside {
                    let (a, b) = ((f.start * q).min(n - 1), ((f.end + 1) * q).min(n) - 1);
                    rejected.push(Rejected {
                        start: clock[a],
                        end: clock[b],
                        reason: format!(
                            "outside the active windows {} (normalised distance {:.3})",
                            windows
                                .iter()
                                .map(|w| format!("[{:.2}, {:.2}] s", w[0], w[1]))
                                .collect::<Vec<_>>()
                                .join(", "),
                            f.distance / norm_c
                        ),
                    });
                    continue;
                }
                // Full-rate refinement: the best subsequence match inside
                // the corridor around the coarse path. `zwin` holds the
                // normalised rows from `zbase` on that cover the match.
                let (zwin, zbase);
                let (fs, fe, dist) = if q > 1 {
                    let cp = warping_path_nd(
                        tpl_cs,
                        Series::trusted(&zc[f.start * d..(f.end + 1) * d], d),
                        &path_opts(band_c),
                    )
                    .map_err(|e| Error::context("segmenter", format!("dtw: {e}"), e))?;
                    let j0 = (f.start * q).saturating_sub(q);
                    let j1 = ((f.end + 2) * q).min(n);
                    // A match on the motion alone must carry the
                    // template's force profile: checked on the coarse path
                    // first (cheap), so that the stretches of a rest, where
                    // the motion alone matches too, cost no refinement.
                    if is_second
                        && !force_cols.is_empty()
                        && path_correlation(
                            &tpl_c,
                            &zc[f.start * d..(f.end + 1) * d],
                            d,
                            &force_cols,
                            &cp.path,
                        ) < p.min_force_correlation
                    {
                        continue;
                    }
                    corridor.project(&cp.path, q, f.start * q - j0, q / 2 + 1, m, j1 - j0);
                    (zwin, zbase) = (zrows(j0, j1), j0);
                    match corridor.matched(&zwin, &tpl, d) {
                        Some(r) => (j0 + r.start, j0 + r.end, r.distance),
                        // No path in the corridor: the coarse bounds.
                        None => (
                            (f.start * q).min(n - 1),
                            ((f.end + 1) * q).min(n) - 1,
                            f.distance * (m as f64 / mc as f64),
                        ),
                    }
                } else {
                    (zwin, zbase) = (Vec::new(), 0);
                    (f.start, f.end, f.distance)
                };
                let z: &[f64] = if q > 1 { &zwin } else { &z_all };
                let len = fe + 1 - fs;
                if len < 2 {
                    rejected.push(Rejected {
                        start: clock[fs.min(n - 1)],
                        end: clock[fe.min(n - 1)],
                        reason: format!(
                            "refined at rate_hz to fewer than two samples (normalised distance {:.3})",
                            f.distance / norm_c
                        ),
                    });
                    continue;
                }
                // `fs`, `start`: moved by the force check out of a rest.
                let mut fs = fs;
                let (mut start, end) = (clock[fs], clock[fe]);
                let seg_z = &z[(fs - zbase) * d..(fe + 1 - zbase) * d];
                // The alignment (shapes, not levels: level-matched
                // segment), for the warp and the force check.
                let need_path = p.align == Align::Dtw || !force_cols.is_empty();
                let mut path: Option<Vec<(usize, usize)>> = if need_path {
                    let seg = level_matched(seg_z, &tpl_stats, d);
                    if q > 1 {
                        let base = fs - ((f.start * q).saturating_sub(q));
                        let rel: Vec<(usize, usize)> = corridor
                            .path
                            .iter()
                            .map(|&(i, j)| (i, j.saturating_sub(base)))
                            .collect();
                        corridor.project(&rel, 1, 0, q / 2 + 1, m, len);
                        Some(pinned_path(&mut corridor, &seg, &tpl, d, &rel))
                    } else {
                        let a = warping_path_nd(tpl_s, Series::trusted(&seg, d), &path_opts(band))
                            .map_err(|e| Error::context("segmenter", format!("dtw: {e}"), e))?;
                        Some(a.path)
                    }
                } else {
                    None
                };
                if p.min_force_correlation > 0.0 && !force_cols.is_empty() {
                    let r = path_correlation(
                        &tpl,
                        seg_z,
                        d,
                        &force_cols,
                        path.as_deref().unwrap_or(&[]),
                    );
                    // A stroke out of a rest: the pooled correlation
                    // weighs each force channel by its variance, and the
                    // first stroke after a rest carries the contact's
                    // settling in the normal force at several times the
                    // template's amplitude, while its tangential force,
                    // released from static friction, swings less (sawing
                    // seed 14 `low`, [10.59, 11.33] s: fz varies 14× the
                    // template's, fx a quarter; pooled 0.43 on the match
                    // [10.70, 11.33] s, 0.44 from the force's departure).
                    // Such a match, when it starts after the push, is
                    // checked once more from where the force leaves the
                    // rest's level (`rest_ends::starts_at_force`) with
                    // every force channel on its own: each must
                    // correlate at least `min_force_correlation` along
                    // the path (there: fx 0.70, fy 0.77, fz 0.55).
                    let retry = if r < p.min_force_correlation && !is_second {
                        let fcols: Vec<usize> = (0..d0)
                            .filter(|&c| FORCE.contains(&channels[c].as_str()))
                            .collect();
                        let dur = end - start;
                        // The rest before the match: from half its
                        // duration before it (the measuring stretch of
                        // `starts_at_force`, which needs a rest there).
                        let mut e = [[start - 0.5 * dur, start - 0.5 * dur], [start, end]];
                        let moved =
                            crate::rest_ends::starts_at_force(&mut e, clock, &raws[k], d0, &fcols);
                        let fs2 = clock.partition_point(|&x| x < e[1][0]).min(fs);
                        if moved && fs2 < fs {
                            let z2 = zrows(fs2, fe + 1);
                            let seg2 = level_matched(&z2, &tpl_stats, d);
                            warping_path_nd(tpl_s, Series::trusted(&seg2, d), &path_opts(band))
                                .ok()
                                .map(|a| a.path)
                                .filter(|pa| {
                                    force_cols.iter().all(|&c| {
                                        path_correlation(&tpl, &z2, d, &[c], pa)
                                            >= p.min_force_correlation
                                    })
                                })
                                .map(|pa| (fs2, pa))
                        } else {
                            None
                        }
                    } else {
                        None
                    };
                    if let Some((fs2, pa)) = retry {
                        (fs, start) = (fs2, clock[fs2]);
                        if need_path {
                            path = Some(pa);
                        }
                    } else if r < p.min_force_correlation {
                        if is_second {
                            // Not a match on all channels, and not one of
                            // the template's force profile either.
                            continue;
                        }
                        rejected.push(Rejected {
                            start,
                            end,
                            reason: format!(
                                "force profile disagrees with the template: correlation {r:.2} < min_force_correlation = {}",
                                p.min_force_correlation
                            ),
                        });
                        continue;
                    }
                }
                let warp = match p.align {
                    Align::Linear => None,
                    Align::Dtw => path
                        .as_ref()
                        .map(|pa| smooth_warp(warp_from_path(pa, m, &clock[fs..=fe]))),
                };
                segs.push(Found {
                    segment: Segment { start, end, warp },
                    distance: dist / norm,
                });
                segs_second.push(is_second);
            }
            if let Some((c, dsc_period)) = discovered
                .as_ref()
                .and_then(|d| d.feature.as_deref().map(|c| (c, d.period.period_s)))
            {
                if let Some(col) = trial.motion.column(c) {
                    // Ends on maxima less than `min_length` periods
                    // apart: a fragment of a stroke (a stroke out of a
                    // rest matched in part before its own maximum), not a
                    // repetition (one 30 % shorter than usual is 0.7
                    // periods long).
                    let per = period_s.unwrap_or(dsc_period);
                    let min_s = p.min_length * per;
                    let tpl_dur = (m - 1) as f64 * h;
                    if segs_second.iter().any(|&s| s) {
                        // A fragment found on the motion alone is dropped
                        // before the ends are moved, so that it does not
                        // shape its neighbours' ends (one cut shared with
                        // a fragment, an end no longer into a rest).
                        let mut tried = segs.clone();
                        let one = snap_to_maxima(&mut tried, &trial.motion.t, col, tpl_dur);
                        let short: Vec<bool> = tried
                            .iter()
                            .zip(&segs_second)
                            .zip(&one)
                            .map(|((f, &s), o)| {
                                s && (o.is_some() || f.segment.end - f.segment.start < min_s)
                            })
                            .collect();
                        let mut short_of = short.iter();
                        segs.retain(|_| !short_of.next().copied().unwrap_or(false));
                        let mut short_of = short.iter();
                        segs_second.retain(|_| !short_of.next().copied().unwrap_or(false));
                    }
                    let one = snap_to_maxima(&mut segs, &trial.motion.t, col, tpl_dur);
                    let mut second_of = segs_second.iter().zip(&one);
                    segs.retain(|f| {
                        let (a, b) = (f.segment.start, f.segment.end);
                        let (is_second, one) = second_of
                            .next()
                            .map_or((false, None), |(&s, &o)| (s, o));
                        let keep = b - a >= min_s && one.is_none();
                        if !keep && !is_second {
                            rejected.push(Rejected {
                                start: a,
                                end: b,
                                reason: match one {
                                    Some(c) => format!(
                                    "both ends moved to the maximum at {c:.2} s: a fragment of a stroke, no maximum-to-maximum span (normalised distance {:.3})",
                                    f.distance
                                ),
                                    None => format!(
                                    "{:.2} s between the maxima its ends moved to, shorter than min_length = {} of the period {per:.2} s (normalised distance {:.3})",
                                    b - a,
                                    p.min_length,
                                    f.distance
                                ),
                                },
                            });
                        }
                        keep
                    });
                    // Starts out of a rest where the force leaves the
                    // rest's level, when it leaves before the motion.
                    let fcols: Vec<usize> = (0..d0)
                        .filter(|&c| FORCE.contains(&channels[c].as_str()))
                        .collect();
                    let old: Vec<(f64, f64)> = segs
                        .iter()
                        .map(|f| (f.segment.start, f.segment.end))
                        .collect();
                    let mut ends: Vec<[f64; 2]> = old.iter().map(|&(a, b)| [a, b]).collect();
                    // Ends into a rest where the last moving channel stops.
                    let mcols: Vec<&[f64]> = channels
                        .iter()
                        .filter_map(|c| trial.motion.column(c))
                        .collect();
                    let a =
                        crate::rest_ends::starts_at_force(&mut ends, clock, &raws[k], d0, &fcols);
                    let b =
                        crate::rest_ends::ends_at_motion_stop(&mut ends, &trial.motion.t, &mcols);
                    if a || b {
                        for (f, e) in segs.iter_mut().zip(&ends) {
                            (f.segment.start, f.segment.end) = (e[0], e[1]);
                        }
                        remap_warps(&mut segs, old);
                    }
                }
            }
            if let Some(dsc) = discovered.as_ref().filter(|d| d.contact) {
                // Contact rests: ends at the rest's force level.
                let fcols: Vec<usize> = (0..d0)
                    .filter(|&c| FORCE.contains(&channels[c].as_str()))
                    .collect();
                let raw = &raws[k];
                let fnorm: Vec<f64> = raw
                    .chunks_exact(d0)
                    .map(|r| fcols.iter().map(|&c| r[c] * r[c]).sum::<f64>().sqrt())
                    .collect();
                let per = period_s.unwrap_or(dsc.period.period_s);
                let min_rest = ((0.1 * per * rate).ceil() as usize).max(2);
                let old: Vec<(f64, f64)> = segs
                    .iter()
                    .map(|f| (f.segment.start, f.segment.end))
                    .collect();
                let mut ends: Vec<[f64; 2]> = old.iter().map(|&(a, b)| [a, b]).collect();
                let groups = crate::discover::snap_to_contact(
                    &mut ends,
                    clock,
                    &fnorm,
                    min_rest,
                    (m - 1) as f64 * h,
                );
                for (f, e) in segs.iter_mut().zip(&ends) {
                    (f.segment.start, f.segment.end) = (e[0], e[1]);
                }
                remap_warps(&mut segs, old);
                if groups.len() < segs.len() {
                    // Pieces of one repetition (no rest between them): one
                    // segment, aligned to the template as a whole.
                    let mut merged = Vec::with_capacity(groups.len());
                    for g in groups {
                        if g.len() == 1 {
                            merged.push(segs[g.start].clone());
                            continue;
                        }
                        let (start, end) =
                            (segs[g.start].segment.start, segs[g.end - 1].segment.end);
                        let fs = clock.partition_point(|&c| c < start).min(n - 1);
                        let fe = clock.partition_point(|&c| c < end).min(n - 1).max(fs + 1);
                        let seg_own = zrows(fs, fe + 1);
                        let seg_z = &seg_own[..];
                        let whole =
                            warping_path_nd(tpl_s, Series::trusted(seg_z, d), &path_opts(band))
                                .map_err(|e| Error::context("segmenter", format!("dtw: {e}"), e))?;
                        let warp = match p.align {
                            Align::Linear => None,
                            Align::Dtw => {
                                let seg = level_matched(seg_z, &tpl_stats, d);
                                let a = warping_path_nd(
                                    tpl_s,
                                    Series::trusted(&seg, d),
                                    &path_opts(band),
                                )
                                .map_err(|e| Error::context("segmenter", format!("dtw: {e}"), e))?;
                                Some(smooth_warp(warp_from_path(&a.path, m, &clock[fs..=fe])))
                            }
                        };
                        merged.push(Found {
                            segment: Segment {
                                start: clock[fs],
                                end: clock[fe],
                                warp,
                            },
                            distance: whole.distance / norm,
                        });
                    }
                    segs = merged;
                }
            }
            // Matches found again in a stretch between two others
            // (above) may share a few samples with a neighbour after the
            // full-rate refinement: such neighbours are cut in the middle
            // of their overlap (a match inside the previous one is
            // dropped).
            if segs
                .windows(2)
                .any(|w| w[1].segment.start < w[0].segment.end)
            {
                segs.sort_by(|a, b| a.segment.start.total_cmp(&b.segment.start));
                let mut kept: Vec<Found> = Vec::with_capacity(segs.len());
                for f in segs {
                    match kept.last() {
                        Some(l) if f.segment.end <= l.segment.end => rejected.push(Rejected {
                            start: f.segment.start,
                            end: f.segment.end,
                            reason: format!(
                                "inside the match [{:.2}, {:.2}] s (normalised distance {:.3})",
                                l.segment.start, l.segment.end, f.distance
                            ),
                        }),
                        _ => kept.push(f),
                    }
                }
                let old: Vec<(f64, f64)> = kept
                    .iter()
                    .map(|f| (f.segment.start, f.segment.end))
                    .collect();
                for i in 1..kept.len() {
                    let (pe, ns) = (kept[i - 1].segment.end, kept[i].segment.start);
                    if ns < pe {
                        let cut = 0.5 * (ns + pe);
                        kept[i - 1].segment.end = cut;
                        kept[i].segment.start = cut;
                    }
                }
                remap_warps(&mut kept, old);
                segs = kept;
            }
            if segs.is_empty() {
                return Err(DtwError::AllRejected {
                    trial: trial.name.clone(),
                    rejected,
                    tried: tried(),
                }
                .into());
            }
            let segments: Vec<Segment> = segs.iter().map(|f| f.segment.clone()).collect();
            report.trials.push(TrialSegmentation {
                trial: trial.name.clone(),
                signal: keep
                    .iter()
                    .map(|&c| channels[c].as_str())
                    .collect::<Vec<_>>()
                    .join(",")
                    + if kv > 0 { " (motion as velocity)" } else { "" },
                active: windows,
                period_s,
                quality: segs.iter().map(|f| f.distance).collect(),
                periodic: back_to_back(&segments),
                segments,
                rejected,
            });
            out.push(segs);
        }
        Ok((out, report))
    }
}

/// Pearson correlation of the columns `cols` of a template (m × d) and a
/// segment (n × d, linearly resampled onto m samples), each column centred
/// on its own mean, all columns pooled. 1 when the segment has no
/// variation on those columns but the template neither.
fn profile_correlation(tpl: &[f64], seg: &[f64], d: usize, cols: &[usize]) -> f64 {
    let m = tpl.len() / d;
    let n = seg.len() / d;
    if m < 2 || n < 2 {
        return 1.0;
    }
    let (mut sxy, mut sxx, mut syy) = (0.0, 0.0, 0.0);
    for &c in cols {
        let a: Vec<f64> = (0..m).map(|i| tpl[i * d + c]).collect();
        let b: Vec<f64> = (0..m)
            .map(|i| {
                let x = i as f64 * (n - 1) as f64 / (m - 1) as f64;
                let j = (x.floor() as usize).min(n - 2);
                let f = x - j as f64;
                seg[j * d + c] * (1.0 - f) + seg[(j + 1) * d + c] * f
            })
            .collect();
        let ma = a.iter().sum::<f64>() / m as f64;
        let mb = b.iter().sum::<f64>() / m as f64;
        for (x, y) in a.iter().zip(&b) {
            sxy += (x - ma) * (y - mb);
            sxx += (x - ma) * (x - ma);
            syy += (y - mb) * (y - mb);
        }
    }
    if sxx <= 0.0 || syy <= 0.0 {
        return if sxx <= 0.0 && syy <= 0.0 { 1.0 } else { 0.0 };
    }
    sxy / (sxx * syy).sqrt()
}

/// Moves the ends of every segment to the nearest maximum of `y` (samples
/// at times `t`): among the samples within `±0.35` of the segment's
/// duration or of `tpl_s` (the template's, s), the longer, of the end
/// (grown while `y` still rises where the largest value is on the window's
/// edge, up to `±0.6`), those within 0.2 % of the segment's range of `y`
/// of the largest value there, the one nearest the end. Where a stroke
/// leaves or reaches a rest at its maximum, this is where the motion
/// leaves or reaches the flat stretch, which a subsequence match, free to
/// drop samples that cost little either way, otherwise places inside the
/// eased part of the stroke. An end followed by a rest (the next segment
/// starts at least a fifth of the duration later) goes to the last sample
/// of that run within the tolerance instead: into a rest the motion is
/// flat to fourth order at the maximum (ease `s + s² − s³`), so it enters
/// the band 5–10 % of the stroke before it stops, and leaves it (drift,
/// the hand settling) after (dips out of the band shorter than 3 % of the
/// duration, noise, are crossed; at most a tenth of the duration past the
/// first). A start after a rest (the first segment, or one that starts a
/// fifth of the duration after the previous one ends) likewise goes to the
/// last sample of its run, where the motion leaves the maximum.
/// Consecutive segments that then overlap or
/// leave a gap shorter than a fifth of their duration (too short for a
/// rest) share one cut, at the higher of the two maxima; the warp is
/// mapped affinely onto the new ends. Returns, for each segment whose two
/// ends moved to the same sample (a fragment of a stroke, with no maximum
/// to maximum span), that time; such a segment keeps its old ends.
fn snap_to_maxima(segs: &mut [Found], t: &[f64], y: &[f64], tpl_s: f64) -> Vec<Option<f64>> {
    let n = t.len().min(y.len());
    if n < 3 {
        return vec![None; segs.len()];
    }
    let at = |v: f64| t[..n].partition_point(|&x| x < v).min(n - 1);
    let snap = |v: f64, dur: f64, tol: f64, wide: f64, late: bool| -> f64 {
        let r = 0.35 * dur;
        let (mut i0, mut i1) = (at(v - r), at(v + r));
        if i1 <= i0 {
            return v;
        }
        // An edge of the window on a rising slope is no maximum: the
        // window grows that way while the motion still rises (up to
        // 0.6 of the duration), so a match that ended or started far from
        // the maximum still reaches it.
        let top = (i0..=i1)
            .max_by(|&a, &b| y[a].total_cmp(&y[b]))
            .unwrap_or(i0);
        let (lim0, lim1) = (at(v - 0.6 * dur), at(v + 0.6 * dur));
        if top == i0 {
            while i0 > lim0 && y[i0 - 1] >= y[i0] {
                i0 -= 1;
            }
        }
        if top == i1 {
            while i1 < lim1 && y[i1 + 1] >= y[i1] {
                i1 += 1;
            }
        }
        let ext = y[i0..=i1].iter().copied().fold(f64::NEG_INFINITY, f64::max);
        let k0 = at(v);
        (i0..=i1)
            .filter(|&k| y[k] >= ext - tol)
            .min_by_key(|&k| k.abs_diff(k0))
            .map(|mut k| {
                // Across dips of the noise shorter than 3 % of the stroke.
                let hop = ((0.03 * dur) / ((t[i1] - t[i0]) / (i1 - i0) as f64)).ceil() as usize;
                if late {
                    // At most a tenth of the duration beyond the band's
                    // first sample (the stretch that the fourth-order
                    // flatness hides), so that a rest flat within the
                    // noise is not crossed to its far end.
                    let far = (k + 10 * hop.max(1) / 3).min(i1);
                    while let Some(j) = (k + 1..=(k + hop.max(1)).min(far))
                        .rev()
                        .find(|&j| y[j] >= ext - tol)
                    {
                        k = j;
                    }
                    // A rest flat within its noise (`wide`: three of its
                    // deviations, wider than `tol`): its noise peaks rise
                    // above `tol`'s band, so that band's run can end at a
                    // peak inside the rest. The run is followed within the
                    // noise band (across the same dips) to where the
                    // motion leaves the rest; when that lies beyond `far`
                    // (the `tol` run stopped inside the rest, not where
                    // the fourth-order flatness hides the motion), the end
                    // goes there (sawing seed 9 `low`: 2.29 s, a noise
                    // peak, for the stroke's start at 2.50 s; now 2.51 s).
                    if wide > tol {
                        let mut e = k;
                        while let Some(j) = (e + 1..=(e + hop.max(1)).min(i1))
                            .rev()
                            .find(|&j| y[j] >= ext - wide)
                        {
                            e = j;
                        }
                        if e > far {
                            k = e;
                        }
                    }
                }
                k
            })
            .map_or(v, |k| t[k])
    };
    let old: Vec<(f64, f64)> = segs
        .iter()
        .map(|f| (f.segment.start, f.segment.end))
        .collect();
    // Ends into a rest before the next segment: the stroke eases into the
    // maximum (flat to fourth order, the last 5–10 % within the noise),
    // and ends where the motion leaves the maximum's tolerance band, not
    // where it enters it.
    let into_rest: Vec<bool> = (0..segs.len())
        .map(|i| {
            let (a, b) = old[i];
            old.get(i + 1).is_some_and(|n| n.0 - b >= 0.2 * (b - a))
        })
        .collect();
    // Starts out of a rest (the first segment, or one that starts at
    // least a fifth of the duration after the previous one ends) likewise
    // go to where the motion leaves the maximum's band, the last sample of
    // its run: the rest before lies within the band (noise), so the sample
    // nearest the match's start can be anywhere in it.
    let out_of_rest: Vec<bool> = (0..segs.len())
        .map(|i| {
            let (a, b) = old[i];
            i == 0 || a - old[i - 1].1 >= 0.2 * (b - a)
        })
        .collect();
    for ((f, late), early) in segs.iter_mut().zip(into_rest).zip(out_of_rest) {
        let s = &mut f.segment;
        // The search radius from the template's duration too: subsequence
        // DTW drops the eased ends of a stroke next to a rest (they cost
        // little either way), so the match can be much shorter than the
        // stroke and its own duration too short a radius to reach the
        // maximum.
        let dur = (s.end - s.start).max(tpl_s);
        let (a, b) = (at(s.start), at(s.end));
        let (lo, hi) = y[a..=b.max(a)]
            .iter()
            .fold((f64::INFINITY, f64::NEG_INFINITY), |(l, h), v| {
                (l.min(*v), h.max(*v))
            });
        let tol = 0.002 * (hi - lo);
        // A start out of a rest: the noise band `wide` of that rest, three
        // deviations of its noise (the samples up to a third of the
        // duration before the start; robust: the median absolute first
        // difference is 0.6745 √2 σ for white noise), so that a noise
        // peak in a rest flat within its noise does not end the run
        // before the motion leaves (in `snap`).
        let wide = if early {
            let i0 = at(s.start - dur / 3.0);
            let mut dif: Vec<f64> = (i0 + 1..=a).map(|i| (y[i] - y[i - 1]).abs()).collect();
            if dif.len() >= 8 {
                let mid = dif.len() / 2;
                let (_, med, _) = dif.select_nth_unstable_by(mid, f64::total_cmp);
                let sigma = *med / (0.6745 * std::f64::consts::SQRT_2);
                tol.max(3.0 * sigma)
            } else {
                tol
            }
        } else {
            tol
        };
        s.start = snap(s.start, dur, tol, wide, early);
        s.end = snap(s.end, dur, tol, tol, late);
    }
    let collapsed: Vec<Option<f64>> = segs
        .iter()
        .map(|f| (f.segment.end <= f.segment.start).then_some(f.segment.start))
        .collect();
    for i in 1..segs.len() {
        let (pe, ns) = (segs[i - 1].segment.end, segs[i].segment.start);
        let dur = (segs[i].segment.end - ns).min(pe - segs[i - 1].segment.start);
        if ns < pe || ns - pe < 0.2 * dur {
            // Back to back (overlapping, or a gap too short for a rest):
            // one cut, at the higher of the two maxima.
            let cut = if y[at(pe)] >= y[at(ns)] { pe } else { ns };
            segs[i - 1].segment.end = cut;
            segs[i].segment.start = cut;
        }
    }
    remap_warps(segs, old);
    collapsed
}

/// After the ends of `segs` were moved from `old`: a segment whose ends
/// no longer make a span gets its old ends back; every warp is mapped
/// affinely onto the new ends (first and last entries pinned).
fn remap_warps(segs: &mut [Found], old: Vec<(f64, f64)>) {
    for (f, (a0, b0)) in segs.iter_mut().zip(old) {
        let s = &mut f.segment;
        if s.end.partial_cmp(&s.start) != Some(std::cmp::Ordering::Greater) {
            (s.start, s.end) = (a0, b0);
        }
        let (a, b) = (s.start, s.end);
        if let Some(w) = s.warp.as_mut() {
            let g = (b - a) / (b0 - a0).max(1e-12);
            for v in w.iter_mut() {
                *v = a + (*v - a0) * g;
            }
            if let Some(l) = w.last_mut() {
                *l = b;
            }
            w[0] = a;
        }
    }
}

/// Block means of `q` consecutive rows of a row-major n × d block (the
/// last block may be shorter): row `K` of the result stands for rows
/// `K q … K q + q − 1`. `q = 1`: a copy.
fn block_means(z: &[f64], d: usize, q: usize) -> Vec<f64> {
    let n = z.len() / d;
    let nc = n.div_ceil(q);
    let mut out = vec![0.0; nc * d];
    for (k, o) in out.chunks_exact_mut(d).enumerate() {
        let (a, b) = (k * q, ((k + 1) * q).min(n));
        for row in z[a * d..b * d].chunks_exact(d) {
            for (v, x) in o.iter_mut().zip(row) {
                *v += x;
            }
        }
        let w = 1.0 / (b - a) as f64;
        o.iter_mut().for_each(|v| *v *= w);
    }
    out
}

/// `block_means(&znorm(raw, map), d, q)` without the full-rate copy: the
/// kept channels `keep` of a row-major n × d0 block mapped by
/// `(mean, scale)` (`(v − μ_c) / s_c`), then averaged over blocks of `q`
/// rows, with the same operations in the same order (bit-identical).
fn block_means_of(
    raw: &[f64],
    d0: usize,
    keep: &[usize],
    (mean, scale): &(Vec<f64>, Vec<f64>),
    q: usize,
) -> Vec<f64> {
    let d = keep.len();
    let n = raw.len() / d0;
    let nc = n.div_ceil(q);
    let mut out = vec![0.0; nc * d];
    // Every channel kept (the usual case): the channel count known to the
    // compiler, the same sums over arrays.
    if keep.iter().enumerate().all(|(i, &c)| i == c) && d == d0 {
        match d {
            3 => return fixed_block_means::<3>(raw, mean, scale, q, out),
            6 => return fixed_block_means::<6>(raw, mean, scale, q, out),
            _ => {}
        }
    }
    for (k, o) in out.chunks_exact_mut(d).enumerate() {
        let (a, b) = (k * q, ((k + 1) * q).min(n));
        for row in raw[a * d0..b * d0].chunks_exact(d0) {
            for (v, &c) in o.iter_mut().zip(keep) {
                *v += (row[c] - mean[c]) / scale[c];
            }
        }
        let w = 1.0 / (b - a) as f64;
        o.iter_mut().for_each(|v| *v *= w);
    }
    out
}

/// [`block_means_of`] with every one of `D` channels kept, into `out`
/// (zeros, ⌈n / q⌉ × D).
fn fixed_block_means<const D: usize>(
    raw: &[f64],
    mean: &[f64],
    scale: &[f64],
    q: usize,
    mut out: Vec<f64>,
) -> Vec<f64> {
    let n = raw.len() / D;
    let (mean, scale): (&[f64; D], &[f64; D]) = (
        mean[..D].try_into().expect("D channels"),
        scale[..D].try_into().expect("D channels"),
    );
    for (k, o) in out.chunks_exact_mut(D).enumerate() {
        let (a, b) = (k * q, ((k + 1) * q).min(n));
        let mut acc = [0.0; D];
        for row in raw[a * D..b * D].chunks_exact(D) {
            for c in 0..D {
                acc[c] += (row[c] - mean[c]) / scale[c];
            }
        }
        let w = 1.0 / (b - a) as f64;
        for c in 0..D {
            o[c] = acc[c] * w;
        }
    }
    out
}

/// [`stats`] of the rows `[a, b)` of each range of a row-major n × d block
/// taken one after the other (as if concatenated; a row in two ranges
/// counts twice), bit-identical to `stats` of that concatenation.
fn stats_of_ranges(raw: &[f64], d: usize, ranges: &[[usize; 2]]) -> (Vec<f64>, Vec<f64>) {
    // The channel count known to the compiler for the usual counts (the
    // same sums, unrolled over the channels).
    match d {
        3 => fixed_stats::<3>(raw, ranges),
        6 => fixed_stats::<6>(raw, ranges),
        _ => any_stats(raw, d, ranges),
    }
}

fn any_stats(raw: &[f64], d: usize, ranges: &[[usize; 2]]) -> (Vec<f64>, Vec<f64>) {
    let rows = || {
        ranges
            .iter()
            .flat_map(move |&[a, b]| raw[a * d..b * d].chunks_exact(d))
    };
    let count: usize = ranges.iter().map(|&[a, b]| b - a).sum();
    let n = count.max(1) as f64;
    let mut mean = vec![0.0; d];
    for row in rows() {
        for (m, v) in mean.iter_mut().zip(row) {
            *m += v;
        }
    }
    mean.iter_mut().for_each(|m| *m /= n);
    let mut var = vec![0.0; d];
    for row in rows() {
        for ((s, v), m) in var.iter_mut().zip(row).zip(&mean) {
            *s += (v - m) * (v - m);
        }
    }
    (mean, var.into_iter().map(|s| (s / n).sqrt()).collect())
}

fn fixed_stats<const D: usize>(raw: &[f64], ranges: &[[usize; 2]]) -> (Vec<f64>, Vec<f64>) {
    let count: usize = ranges.iter().map(|&[a, b]| b - a).sum();
    let n = count.max(1) as f64;
    let mut mean = [0.0; D];
    for &[a, b] in ranges {
        for row in raw[a * D..b * D].chunks_exact(D) {
            for c in 0..D {
                mean[c] += row[c];
            }
        }
    }
    mean.iter_mut().for_each(|m| *m /= n);
    let mut var = [0.0; D];
    for &[a, b] in ranges {
        for row in raw[a * D..b * D].chunks_exact(D) {
            for c in 0..D {
                var[c] += (row[c] - mean[c]) * (row[c] - mean[c]);
            }
        }
    }
    (mean.to_vec(), var.iter().map(|s| (s / n).sqrt()).collect())
}

/// A lower bound of the DTW cost (squared local cost) of template `tpl`
/// (m × d) against any subsequence of `x` (n × d): every template sample is
/// matched to at least one sample of the subsequence, whose channel `c`
/// lies in `[lo_c, hi_c]`, the range of `x`'s channel `c`, so
/// `D ≥ Σ_i Σ_c dist(y_ic, [lo_c, hi_c])²` (the envelope bound of LB_Keogh,
/// Keogh and Ratanamahatana 2005, with one envelope for the whole
/// stretch). A rest is a narrow envelope: its bound alone exceeds the
/// threshold, and the stretch need not be searched. +∞ for an empty `x`.
fn envelope_bound(x: &[f64], tpl: &[f64], d: usize) -> f64 {
    if x.is_empty() {
        return f64::INFINITY;
    }
    let mut lo = vec![f64::INFINITY; d];
    let mut hi = vec![f64::NEG_INFINITY; d];
    for row in x.chunks_exact(d) {
        for ((l, h), &v) in lo.iter_mut().zip(hi.iter_mut()).zip(row) {
            *l = l.min(v);
            *h = h.max(v);
        }
    }
    tpl.chunks_exact(d)
        .map(|row| {
            row.iter()
                .zip(lo.iter().zip(&hi))
                .map(|(&y, (&l, &h))| {
                    let e = if y < l {
                        l - y
                    } else if y > h {
                        y - h
                    } else {
                        0.0
                    };
                    e * e
                })
                .sum::<f64>()
        })
        .sum()
}

/// Sum over the channels of the population variance of a row-major n × d
/// block: the self-scale `S` of a normalised template.
fn total_variance(z: &[f64], d: usize) -> f64 {
    let (_, sd) = stats(z, d);
    sd.iter().map(|s| s * s).sum()
}

/// The DTW path of template `tpl` (m × d) onto the whole of segment `seg`
/// (n × d) inside the corridor set on `c` (a full-rate path `guide` of the
/// same pair, widened): both ends pinned, so that the warp runs from the
/// segment's start to its end. Falls back to `guide` when the corridor
/// holds no pinned path.
fn pinned_path(
    c: &mut Corridor,
    seg: &[f64],
    tpl: &[f64],
    d: usize,
    guide: &[(usize, usize)],
) -> Vec<(usize, usize)> {
    let n = seg.len() / d;
    match c.pinned(seg, tpl, d) {
        Some(_) if c.path.first() == Some(&(0, 0)) && c.path.last().map(|x| x.1) == Some(n - 1) => {
            c.path.clone()
        }
        _ => guide.to_vec(),
    }
}

/// Pearson correlation of the columns `cols` of a template (m × d) and a
/// segment (n × d) over the pairs `(i, j)` of their DTW path (template
/// sample `i` with segment sample `j`), each column centred on its mean
/// over the path, all columns pooled; without a path the segment is
/// resampled linearly onto the template's length. 1 when neither varies
/// on those columns, 0 when only one does.
fn path_correlation(
    tpl: &[f64],
    seg: &[f64],
    d: usize,
    cols: &[usize],
    path: &[(usize, usize)],
) -> f64 {
    if path.len() < 2 {
        return profile_correlation(tpl, seg, d, cols);
    }
    let (mut sxy, mut sxx, mut syy) = (0.0, 0.0, 0.0);
    let k = path.len() as f64;
    for &c in cols {
        let (mut ma, mut mb) = (0.0, 0.0);
        for &(i, j) in path {
            ma += tpl[i * d + c];
            mb += seg[j * d + c];
        }
        ma /= k;
        mb /= k;
        for &(i, j) in path {
            let (x, y) = (tpl[i * d + c] - ma, seg[j * d + c] - mb);
            sxy += x * y;
            sxx += x * x;
            syy += y * y;
        }
    }
    if sxx <= 0.0 || syy <= 0.0 {
        return if sxx <= 0.0 && syy <= 0.0 { 1.0 } else { 0.0 };
    }
    sxy / (sxx * syy).sqrt()
}

/// A warp smoothed by a centred moving average over `max(1, m/10)`
/// entries (shrinking at the ends; first and last entries kept): a DTW path
/// is a staircase, and differentiating a staircase-warped signal (the
/// velocity and acceleration of the dynamics model) amplifies its steps.
/// The mean of a non-decreasing sequence is non-decreasing, so the warp
/// stays monotone.
fn smooth_warp(w: Vec<f64>) -> Vec<f64> {
    let m = w.len();
    let h = (m / 20).max(1);
    if m < 3 {
        return w;
    }
    let mut c = vec![0.0; m + 1];
    for (i, v) in w.iter().enumerate() {
        c[i + 1] = c[i] + v;
    }
    let mut out: Vec<f64> = (0..m)
        .map(|i| {
            let r = h.min(i).min(m - 1 - i);
            (c[i + r + 1] - c[i - r]) / (2 * r + 1) as f64
        })
        .collect();
    out[0] = w[0];
    out[m - 1] = w[m - 1];
    out
}

/// Warp of a template of `m` samples onto a segment with sample times
/// `times`, from a DTW path `(template index, segment index)`: entry `i` is
/// the mid-time of the segment samples matched to template sample `i`; the
/// first and last entries are the segment's start and end. Non-decreasing
/// because the path is monotone.
pub fn warp_from_path(path: &[(usize, usize)], m: usize, times: &[f64]) -> Vec<f64> {
    let mut lo = vec![usize::MAX; m];
    let mut hi = vec![0usize; m];
    for &(i, j) in path {
        lo[i] = lo[i].min(j);
        hi[i] = hi[i].max(j);
    }
    let mut w: Vec<f64> = (0..m)
        .map(|i| 0.5 * (times[lo[i].min(times.len() - 1)] + times[hi[i].min(times.len() - 1)]))
        .collect();
    w[0] = times[0];
    w[m - 1] = times[times.len() - 1];
    w
}

/// Range checks of the parameters, located at their keys in `src`.
fn check(p: &DtwParams, src: &PluginParams) -> std::result::Result<(), RecipeError> {
    if let Some([a, b]) = p.template {
        if !(a.is_finite() && b.is_finite() && b > a) {
            return Err(src.error(
                    "template",
                    format!("template = [{a}, {b}]: expected [t_start, t_end] in seconds with t_end > t_start"),
                ));
        }
    }
    if !(p.threshold.is_finite() && p.threshold > 0.0) {
        return Err(src.error(
            "threshold",
            format!(
                "threshold = {}: expected a number > 0 (default 1.0)",
                p.threshold
            ),
        ));
    }
    if let Some(b) = p.band {
        if !(b.is_finite() && b >= 0.0) {
            return Err(src.error(
                "band",
                format!("band = {b}: expected a fraction of the template length >= 0"),
            ));
        }
    }
    if !(p.rate_hz.is_finite() && p.rate_hz > 0.0 && p.rate_hz <= 10_000.0) {
        return Err(src.error(
            "rate_hz",
            format!("rate_hz = {}: expected a rate in (0, 10000] Hz", p.rate_hz),
        ));
    }
    if !(p.min_length.is_finite() && p.min_length > 0.0 && p.min_length <= 1.0) {
        return Err(src.error(
            "min_length",
            format!(
                "min_length = {}: expected a fraction in (0, 1]",
                p.min_length
            ),
        ));
    }
    if !(p.max_length.is_finite() && p.max_length >= 1.0) {
        return Err(src.error(
            "max_length",
            format!("max_length = {}: expected a multiple >= 1", p.max_length),
        ));
    }
    if !(p.std_floor.is_finite() && (0.0..=1.0).contains(&p.std_floor)) {
        return Err(src.error(
            "std_floor",
            format!("std_floor = {}: expected a fraction in [0, 1]", p.std_floor),
        ));
    }
    if !(p.min_force_correlation.is_finite() && (-1.0..=1.0).contains(&p.min_force_correlation)) {
        return Err(src.error(
            "min_force_correlation",
            format!(
                "min_force_correlation = {}: expected a correlation in [-1, 1]",
                p.min_force_correlation
            ),
        ));
    }
    if p.template_samples != 0 && p.template_samples < 8 {
        return Err(src.error(
            "template_samples",
            format!(
                "template_samples = {}: expected 0 (no decimation) or at least 8",
                p.template_samples
            ),
        ));
    }
    if let Some(ch) = &p.channels {
        if ch.is_empty() {
            return Err(src.error("channels", "channels = []: name at least one channel"));
        }
        for (i, c) in ch.iter().enumerate() {
            if !MOTION.contains(&c.as_str()) && !FORCE.contains(&c.as_str()) {
                return Err(src.error(
                    "channels",
                    format!("unknown channel `{c}`; allowed: x y z rx ry rz fx fy fz tx ty tz"),
                ));
            }
            if ch[..i].contains(c) {
                return Err(src.error("channels", format!("channel `{c}` is listed twice")));
            }
        }
    }
    Ok(())
}

/// A found segment (row-major n × d, already normalised) with each channel
/// mapped affinely so that its mean and standard deviation equal the
/// template's (`(v − μ_seg) · σ_tpl / σ_seg + μ_tpl`), for the alignment
/// only: DTW then aligns shapes, not levels, so a repetition done with
/// 10 % more force is not warped to "reach" the template's force earlier.
/// A channel constant over the segment is shifted only.
fn level_matched(seg: &[f64], (tm, ts): &(Vec<f64>, Vec<f64>), d: usize) -> Vec<f64> {
    let (sm, ss) = stats(seg, d);
    // Each channel's gain once (the same division as per value).
    let g: Vec<f64> = (0..d)
        .map(|c| if ss[c] > 1e-12 { ts[c] / ss[c] } else { 1.0 })
        .collect();
    let mut out = seg.to_vec();
    for row in out.chunks_exact_mut(d) {
        for (c, v) in row.iter_mut().enumerate() {
            *v = (*v - sm[c]) * g[c] + tm[c];
        }
    }
    out
}

/// The rows of a row-major n × D block mapped by `(v − μ_c) / s_c`, every
/// channel kept (`znorm` of [`DtwSegmenter::find_report`] with the channel
/// count known to the compiler; the same operation per value).
fn znorm_all<const D: usize>(raw: &[f64], mean: &[f64], scale: &[f64]) -> Vec<f64> {
    let (mean, scale): (&[f64; D], &[f64; D]) = (
        mean[..D].try_into().expect("D channels"),
        scale[..D].try_into().expect("D channels"),
    );
    let mut out = vec![0.0; raw.len() / D * D];
    for (o, row) in out.chunks_exact_mut(D).zip(raw.chunks_exact(D)) {
        for c in 0..D {
            o[c] = (row[c] - mean[c]) / scale[c];
        }
    }
    out
}

/// The active part `[i0, i1]` of a template (row-major m × d): leading and
/// trailing stretches where the template stays still are dropped.
///
/// The input is the template normalised as for matching; each channel is
/// smoothed by a centred moving average of `w = max(1, m/20)` samples
/// (`ȳ`). The leading
/// rest is the run of samples from the start with
/// `‖ȳ_i − ȳ_0‖ < 0.05 · max_k ‖ȳ_k − ȳ_0‖`, the trailing rest likewise
/// against `ȳ_{m−1}`; a run is dropped only when it covers at least 15 % of
/// the template (shorter flat stretches are part of the motion, e.g. a
/// periodic signal starting at a peak) and at least 4 samples remain.
pub fn rest_trim(raw: &[f64], d: usize) -> (usize, usize) {
    let m = raw.len() / d;
    if m < 8 {
        return (0, m.saturating_sub(1));
    }
    let w = (m / 20).max(1);
    let half = w / 2;
    let smooth: Vec<f64> = (0..m)
        .flat_map(|i| {
            let a = i.saturating_sub(half);
            let b = (i + half).min(m - 1);
            (0..d).map(move |c| (a..=b).map(|k| raw[k * d + c]).sum::<f64>() / (b - a + 1) as f64)
        })
        .collect();
    let dist = |i: usize, j: usize| -> f64 {
        (0..d)
            .map(|c| (smooth[i * d + c] - smooth[j * d + c]).powi(2))
            .sum::<f64>()
            .sqrt()
    };
    let run = |edge: usize, order: &mut dyn Iterator<Item = usize>| -> usize {
        let idx: Vec<usize> = order.collect();
        let top = idx.iter().map(|&i| dist(i, edge)).fold(0.0, f64::max);
        let tol = 0.05 * top;
        idx.iter().take_while(|&&i| dist(i, edge) < tol).count()
    };
    let min_run = (0.15 * m as f64).ceil() as usize;
    let lead = run(0, &mut (0..m));
    let trail = run(m - 1, &mut (0..m).rev());
    let i0 = if lead >= min_run { lead } else { 0 };
    let i1 = if trail >= min_run {
        m - 1 - trail
    } else {
        m - 1
    };
    if i1 < i0 + 3 {
        return (0, m - 1);
    }
    (i0, i1)
}

/// Replaces the flagged channels of a row-major n × d block by central
/// differences over ±k samples, `(v_{i+k} − v_{i−k}) / (t_{i+k} − t_{i−k})`
/// with indices clamped at the ends (one-sided there); `k = 0`: unchanged.
fn differentiate(raw: &mut [f64], flags: &[bool], k: usize, h: f64) {
    let d = flags.len();
    let n = raw.len() / d;
    if k == 0 || n < 2 {
        return;
    }
    for (c, _) in flags.iter().enumerate().filter(|(_, f)| **f) {
        let col: Vec<f64> = (0..n).map(|i| raw[i * d + c]).collect();
        for i in 0..n {
            let a = i.saturating_sub(k);
            let b = (i + k).min(n - 1);
            raw[i * d + c] = (col[b] - col[a]) / ((b - a) as f64 * h);
        }
    }
}

/// Per-channel mean and population standard deviation of a row-major
/// n × d block.
fn stats(raw: &[f64], d: usize) -> (Vec<f64>, Vec<f64>) {
    stats_of_ranges(raw, d, &[[0, raw.len() / d]])
}

/// The column `name` of a trial's motion or force stream, with its stream.
fn column<'a>(t: &'a Trial, name: &str) -> Option<(&'a Stream, &'a [f64])> {
    if MOTION.contains(&name) {
        t.motion.column(name).map(|c| (&t.motion, c))
    } else {
        t.force.column(name).map(|c| (&t.force, c))
    }
}

/// Time span common to motion and force.
fn span(t: &Trial) -> (f64, f64) {
    let (a0, a1) = t.motion.span().unwrap_or((0.0, 0.0));
    let (b0, b1) = t.force.span().unwrap_or((0.0, 0.0));
    (a0.max(b0), a1.min(b1))
}

/// Channels of `t` at times `clock` (row-major n × channels): the mean of
/// the input samples in `[tq − h/2, tq + h/2)` when there are at least two
/// (input faster than the clock: anti-aliasing box filter), linear
/// interpolation otherwise.
fn resample(t: &Trial, channels: &[String], clock: &[f64], h: f64) -> Vec<f64> {
    let n = clock.len();
    let d = channels.len();
    let mut out = vec![0.0; n * d];
    // The bins and the interpolation weights depend on the stream's clock
    // only: made once per stream (motion, force) and shared by its
    // channels, with the same operations per channel as one pass each.
    // Each output sample is a bin mean (`bins`: sample, first input, count)
    // or an interpolation (`lin`: sample, input j, fraction) or an end
    // value (`ends`); each channel runs through the three lists in turn.
    let cols: Vec<(&Stream, &[f64])> = channels
        .iter()
        .map(|name| column(t, name).expect("channels checked by the caller"))
        .collect();
    let mut done = vec![false; d];
    let mut bins: Vec<(usize, usize, usize)> = Vec::new();
    let mut lin: Vec<(usize, usize, f64)> = Vec::new();
    let mut ends: Vec<(usize, Lin)> = Vec::new();
    for c0 in 0..d {
        if done[c0] {
            continue;
        }
        let s = cols[c0].0;
        let ts = &s.t;
        let m = ts.len();
        bins.clear();
        lin.clear();
        ends.clear();
        // The linear interpolation where a bin holds fewer than two input
        // samples ([`taskframe_core::phase::interpolate_into`]'s rule: the
        // end values outside the input's clock, else between the last
        // input sample at or before the query and the next).
        let mut a = 0usize;
        let mut j = 0usize;
        for (k, &tq) in clock.iter().enumerate() {
            let (w0, w1) = (tq - 0.5 * h, tq + 0.5 * h);
            while a < m && ts[a] < w0 {
                a += 1;
            }
            let mut b = a;
            while b < m && ts[b] < w1 {
                b += 1;
            }
            if b - a >= 2 {
                bins.push((k, a, b - a));
            } else if m == 0 {
                ends.push((k, Lin::Zero));
            } else if tq <= ts[0] {
                ends.push((k, Lin::First));
            } else if tq >= ts[m - 1] {
                ends.push((k, Lin::Last));
            } else {
                while j + 1 < m && ts[j + 1] <= tq {
                    j += 1;
                }
                lin.push((k, j, (tq - ts[j]) / (ts[j + 1] - ts[j])));
            }
        }
        // The channels of this stream, written row by row (not one
        // strided pass over the output per channel).
        let mine: Vec<(usize, &[f64])> = (c0..d)
            .filter(|&c| !done[c] && std::ptr::eq(cols[c].0, s))
            .map(|c| (c, cols[c].1))
            .collect();
        for &(c, _) in &mine {
            done[c] = true;
        }
        for &(k, a, cnt) in &bins {
            let row = &mut out[k * d..(k + 1) * d];
            for &(c, col) in &mine {
                row[c] = col[a..a + cnt].iter().fold(0.0, |acc, v| acc + v) / cnt as f64;
            }
        }
        for &(k, j, f) in &lin {
            let row = &mut out[k * d..(k + 1) * d];
            for &(c, col) in &mine {
                row[c] = col[j] + f * (col[j + 1] - col[j]);
            }
        }
        for &(k, e) in &ends {
            for &(c, col) in &mine {
                out[k * d + c] = match e {
                    Lin::Zero => 0.0,
                    Lin::First => col[0],
                    Lin::Last => col[col.len() - 1],
                };
            }
        }
    }
    out
}

/// An output sample of [`resample`] at an end of the input's clock.
#[derive(Clone, Copy)]
enum Lin {
    /// No input samples.
    Zero,
    /// At or before the first input sample: its value.
    First,
    /// At or after the last input sample: its value.
    Last,
}

impl Segmenter for DtwSegmenter {
    fn segment(&self, trials: &[Trial]) -> Result<Vec<Vec<Segment>>> {
        Ok(self
            .find(trials)?
            .into_iter()
            .map(|v| v.into_iter().map(|f| f.segment).collect())
            .collect())
    }

    fn segment_report(&self, trials: &[Trial]) -> Result<SegmentationReport> {
        self.find_report(trials).map(|(_, r)| r)
    }
}

fn build(
    params: &PluginParams,
    _: &BuildContext,
) -> std::result::Result<Box<dyn Segmenter>, RecipeError> {
    Ok(Box::new(DtwSegmenter::from_params(params)?))
}

taskframe_core::inventory::submit! {
    PluginEntry::<dyn Segmenter> {
        name: "dtw",
        summary: "repetitions of a template found by subsequence DTW (SPRING), warped onto the template's time axis",
        params: PARAMS,
        build,
    }
}

#[cfg(test)]
mod tests {
    use super::*;
    use crate::dtw::distance_nd;

    /// The per-channel resampling this crate had before the bins were
    /// shared per stream (box mean of at least two samples, else
    /// `interpolate_into` over the whole clock): the reference for
    /// [`resample`].
    fn resample_per_channel(t: &Trial, channels: &[String], clock: &[f64], h: f64) -> Vec<f64> {
        let (n, d) = (clock.len(), channels.len());
        let mut out = vec![0.0; n * d];
        let mut lin = vec![0.0; n];
        for (c, name) in channels.iter().enumerate() {
            let (s, col) = column(t, name).unwrap();
            let mut have_lin = false;
            let mut a = 0usize;
            for (k, &tq) in clock.iter().enumerate() {
                let (w0, w1) = (tq - 0.5 * h, tq + 0.5 * h);
                while a < s.t.len() && s.t[a] < w0 {
                    a += 1;
                }
                let mut b = a;
                let mut sum = 0.0;
                while b < s.t.len() && s.t[b] < w1 {
                    sum += col[b];
                    b += 1;
                }
                out[k * d + c] = if b - a >= 2 {
                    sum / (b - a) as f64
                } else {
                    if !have_lin {
                        taskframe_core::phase::interpolate_into(&s.t, col, clock, &mut lin);
                        have_lin = true;
                    }
                    lin[k]
                };
            }
        }
        out
    }

    /// [`block_means_of`] is `block_means` of the normalised kept
    /// channels, and [`stats_of_ranges`] is `stats` of the concatenated
    /// ranges (overlapping ones included), bit for bit, for 3, 6 and 5
    /// channels (the unrolled and the general sums).
    #[test]
    fn fused_block_means_and_range_statistics_are_the_two_step_ones() {
        for d0 in [3usize, 5, 6] {
            let n = 203;
            let raw: Vec<f64> = (0..n * d0)
                .map(|i| ((i * 7919) % 1013) as f64 * 0.37 - 150.0 + (i as f64).sin())
                .collect();
            let mean: Vec<f64> = (0..d0).map(|c| c as f64 * 1.5 - 2.0).collect();
            let scale: Vec<f64> = (0..d0).map(|c| 0.3 + c as f64).collect();
            // Every channel kept (the unrolled sums for 3 and 6), and some.
            for keep in [
                (0..d0).collect::<Vec<usize>>(),
                (0..d0).filter(|c| c % 4 != 1).collect(),
            ] {
                let z: Vec<f64> = raw
                    .chunks_exact(d0)
                    .flat_map(|row| keep.iter().map(|&c| (row[c] - mean[c]) / scale[c]))
                    .collect();
                let map = (mean.clone(), scale.clone());
                for q in [1, 4, 7] {
                    let a = block_means_of(&raw, d0, &keep, &map, q);
                    let b = block_means(&z, keep.len(), q);
                    assert_eq!(a.len(), b.len());
                    assert!(
                        a.iter().zip(&b).all(|(x, y)| x.to_bits() == y.to_bits()),
                        "d0 {d0} q {q} keep {keep:?}"
                    );
                }
            }
            let ranges = [[0, 17], [10, 60], [150, 203], [90, 90]];
            let cat: Vec<f64> = ranges
                .iter()
                .flat_map(|&[a, b]| raw[a * d0..b * d0].iter().copied())
                .collect();
            let (m1, s1) = stats_of_ranges(&raw, d0, &ranges);
            let (m2, s2) = any_stats(&cat, d0, &[[0, cat.len() / d0]]);
            let bits = |v: &[f64]| v.iter().map(|x| x.to_bits()).collect::<Vec<_>>();
            assert_eq!((bits(&m1), bits(&s1)), (bits(&m2), bits(&s2)), "d0 {d0}");
            // Known answer: a constant channel has sd 0 and its mean.
            let flat = vec![2.5; 10 * d0];
            let (m, sd) = stats(&flat, d0);
            assert!(m.iter().all(|&v| v == 2.5) && sd.iter().all(|&v| v == 0.0));
        }
    }

    /// [`resample`] gives the per-channel reference bit for bit: motion at
    /// a jittered ~117 Hz (bins of 1 or 2 samples, both rules), force at
    /// 500 Hz (box means), channels interleaved between the streams, and a
    /// clock that starts before and ends after the samples (end values).
    #[test]
    fn resampling_per_stream_is_the_per_channel_resampling() {
        let mut state = 0x1234_5678_9abc_def1u64;
        let mut uni = move || crate::test_series::unit(&mut state);
        let stream = |rate: f64, names: &[&str], uni: &mut dyn FnMut() -> f64| {
            let mut s = Stream::with_names(names);
            let mut tk = 0.013;
            while tk < 20.0 {
                s.t.push(tk);
                tk += (1.0 + 0.3 * (uni() - 0.5)) / rate;
            }
            s.columns = (0..names.len())
                .map(|c| {
                    s.t.iter()
                        .map(|&t| (t * (1.0 + c as f64)).sin() + 0.01 * uni())
                        .collect()
                })
                .collect();
            s
        };
        let motion = stream(117.0, &["x", "y", "z"], &mut uni);
        let force = stream(500.0, &["fx", "fy", "fz"], &mut uni);
        let trial = Trial {
            name: "t".into(),
            title: None,
            source: std::path::PathBuf::from("<test>"),
            motion,
            force,
            emg: None,
            bounds: None,
        };
        let channels: Vec<String> = ["fz", "x", "fx", "z", "y", "fy"]
            .iter()
            .map(|c| c.to_string())
            .collect();
        let h = 0.01;
        let clock: Vec<f64> = (0..2100).map(|k| -0.5 + k as f64 * h).collect();
        let ours = resample(&trial, &channels, &clock, h);
        let reference = resample_per_channel(&trial, &channels, &clock, h);
        assert_eq!(ours.len(), reference.len());
        for (i, (a, b)) in ours.iter().zip(&reference).enumerate() {
            assert_eq!(
                a.to_bits(),
                b.to_bits(),
                "sample {}, channel {}",
                i / 6,
                channels[i % 6]
            );
        }
        // Both rules and the end values occur.
        let x = &trial.motion.columns[0];
        assert_eq!(ours[1], x[0]);
        assert_eq!(ours[(clock.len() - 1) * 6 + 1], *x.last().unwrap());
    }

    #[test]
    fn envelope_bound_is_below_every_subsequence_dtw() {
        // Two channels; brute force over every subsequence.
        let x: Vec<f64> = (0..30)
            .flat_map(|k| {
                let t = k as f64 * 0.4;
                [t.sin(), (0.7 * t).cos() + 0.1 * (k % 3) as f64]
            })
            .collect();
        let tpl: Vec<f64> = (0..8)
            .flat_map(|k| {
                let t = k as f64 * 0.9;
                [1.5 * t.sin(), t.cos() - 0.5]
            })
            .collect();
        let lb = envelope_bound(&x, &tpl, 2);
        let mut best = f64::INFINITY;
        for a in 0..30 {
            for b in a..30 {
                let s = Series::new(&x[a * 2..(b + 1) * 2], 2).unwrap();
                let t = Series::new(&tpl, 2).unwrap();
                best = best.min(distance_nd(s, t, &Options::raw(Cost::Squared)).unwrap());
            }
        }
        assert!(lb > 0.0 && lb <= best, "{lb} vs {best}");
        // A flat stretch: the bound is the template's distance to the level.
        let flat = vec![0.0; 20];
        let lb = envelope_bound(&flat, &tpl, 2);
        let exact: f64 = tpl.iter().map(|v| v * v).sum();
        assert!((lb - exact).abs() < 1e-12);
        assert_eq!(envelope_bound(&[], &tpl, 2), f64::INFINITY);
    }
}
