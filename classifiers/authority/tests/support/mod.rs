//! Synthetic trials with known answers, built into a `PhaseSet` by the real
//! `PhaseSet::build`, and a NaN finder over a whole `Strategy`.

use std::f64::consts::PI;

use taskframe_authority::{Peternel2017, Peternel2017Params, UnresolvedConflict};
use taskframe_core::params::PluginParams;
use taskframe_core::phase::PhaseParams;
use taskframe_core::signal::EmgParams;
use taskframe_core::strategy::{Reference, Strategy};
use taskframe_core::trial::{Emg, EmgKind, Stream};
use taskframe_core::{PhaseSet, Segment, Trial};

/// Samples per segment: 199 = 2·99 + 1, so every phase point φ_j = j/99
/// falls on a sample and interpolation adds no error.
pub const SAMPLES: usize = 199;
/// Gap between segments, s (each segment has its own samples).
pub const GAP: f64 = 0.05;

/// A signal: `(trial index, segment index within the trial, φ) -> value`.
pub type Signal = Box<dyn Fn(usize, usize, f64) -> f64>;

/// One synthetic trial.
pub struct TrialSpec {
    /// Trial name.
    pub name: &'static str,
    /// Number of segments.
    pub segments: usize,
    /// Constant EMG envelope per channel (MVC 1), or none.
    pub emg: Option<Vec<f64>>,
}

/// The columns of all trials (absent ones are 0).
pub struct Columns {
    /// Segment duration, s.
    pub duration: f64,
    /// `(column, signal)` for motion (`x` …).
    pub motion: Vec<(&'static str, Signal)>,
    /// `(column, signal)` for force (`fx` …).
    pub force: Vec<(&'static str, Signal)>,
}

fn get<'a>(cols: &'a [(&'static str, Signal)], name: &str) -> Option<&'a Signal> {
    cols.iter().find(|(n, _)| *n == name).map(|(_, s)| s)
}

/// Builds the trials and runs `PhaseSet::build` with N = 100.
pub fn phase_set(trials: &[TrialSpec], cols: &Columns) -> PhaseSet {
    let rot = cols
        .motion
        .iter()
        .chain(&cols.force)
        .any(|(n, _)| n.starts_with('r') || n.starts_with('t'));
    let mut mnames = vec!["x", "y", "z"];
    let mut fnames = vec!["fx", "fy", "fz"];
    if rot {
        mnames.extend(["rx", "ry", "rz"]);
        fnames.extend(["tx", "ty", "tz"]);
    }
    let t_seg = cols.duration;
    let mut out_trials = Vec::new();
    let mut out_segs = Vec::new();
    for (ti, spec) in trials.iter().enumerate() {
        let mut motion = Stream::with_names(&mnames);
        let mut force = Stream::with_names(&fnames);
        let mut segs = Vec::new();
        for s in 0..spec.segments {
            let t0 = s as f64 * (t_seg + GAP);
            segs.push(Segment::linear(t0, t0 + t_seg));
            for i in 0..SAMPLES {
                let phi = i as f64 / (SAMPLES - 1) as f64;
                let t = t0 + phi * t_seg;
                let m: Vec<f64> = mnames
                    .iter()
                    .map(|n| get(&cols.motion, n).map_or(0.0, |f| f(ti, s, phi)))
                    .collect();
                let f: Vec<f64> = fnames
                    .iter()
                    .map(|n| get(&cols.force, n).map_or(0.0, |f| f(ti, s, phi)))
                    .collect();
                motion.push(t, &m);
                force.push(t, &f);
            }
        }
        let end = *motion.t.last().unwrap();
        let emg = spec.emg.as_ref().map(|levels| {
            let names: Vec<String> = (0..levels.len()).map(|c| format!("m{c}")).collect();
            let refs: Vec<&str> = names.iter().map(String::as_str).collect();
            let mut st = Stream::with_names(&refs);
            st.push(-1.0, levels);
            st.push(end + 1.0, levels);
            Emg {
                stream: st,
                kind: EmgKind::Envelope,
                mvc: vec![1.0; levels.len()],
            }
        });
        out_trials.push(Trial {
            name: spec.name.to_string(),
            title: None,
            source: Default::default(),
            motion,
            force,
            emg,
            bounds: None,
        });
        out_segs.push(segs);
    }
    PhaseSet::build(
        &out_trials,
        &out_segs,
        &PhaseParams::default(),
        &EmgParams::default(),
    )
    .expect("phase set builds")
}

/// `sin(2π φ)`.
pub fn sin(phi: f64) -> f64 {
    (2.0 * PI * phi).sin()
}

/// `cos(2π φ)`.
pub fn cos(phi: f64) -> f64 {
    (2.0 * PI * phi).cos()
}

/// A deterministic value in [−0.5, 0.5) from integers (a hash, so any
/// (trial, segment, sample) gets its own noise).
pub fn noise(a: usize, b: usize, c: u64) -> f64 {
    let mut z = (a as u64)
        .wrapping_mul(0x9E37_79B9_7F4A_7C15)
        .wrapping_add((b as u64).wrapping_mul(0xBF58_476D_1CE4_E5B9))
        .wrapping_add(c.wrapping_mul(0x94D0_49BB_1331_11EB));
    z ^= z >> 30;
    z = z.wrapping_mul(0xBF58_476D_1CE4_E5B9);
    z ^= z >> 27;
    z = z.wrapping_mul(0x94D0_49BB_1331_11EB);
    z ^= z >> 31;
    (z >> 11) as f64 / (1u64 << 53) as f64 - 0.5
}

/// The default derivation built through the registry.
pub fn default_derivation() -> Peternel2017 {
    Peternel2017::from_recipe(&PluginParams::empty(&["derivation"]), &Default::default())
        .expect("builds")
}

/// The default derivation with another unresolved-conflict rule.
pub fn with_unresolved(u: UnresolvedConflict) -> Peternel2017 {
    let d = default_derivation();
    let params = Peternel2017Params {
        unresolved_conflict: u,
        ..d.params().clone()
    };
    Peternel2017::new(params, d.models().to_vec()).expect("valid")
}

/// Every f64 of a strategy, with where it is.
pub fn floats(s: &Strategy) -> Vec<(String, f64)> {
    let mut v = Vec::new();
    for (axis, d) in &s.axes {
        for (k, m) in &d.metrics {
            v.push((format!("{axis}.{k}.value"), m.value));
            v.push((format!("{axis}.{k}.threshold"), m.threshold));
            v.push((format!("{axis}.{k}.margin"), m.margin));
        }
        match &d.reference {
            Reference::Offset { offset, per_trial } => {
                v.push((format!("{axis}.offset"), *offset));
                v.extend(per_trial.iter().map(|x| (format!("{axis}.per_trial"), *x)));
            }
            Reference::Pattern {
                values, duration_s, ..
            } => {
                v.push((format!("{axis}.duration"), *duration_s));
                v.extend(values.iter().map(|x| (format!("{axis}.pattern"), *x)));
            }
            Reference::None => {}
        }
    }
    let st = &s.stiffness;
    if let Some(x) = st.s {
        v.push(("s".into(), x));
    }
    v.push(("s_th".into(), st.s_th));
    v.extend(st.candidates.iter().map(|(a, x)| (format!("s_{a}"), *x)));
    v.extend(st.k_const.iter().map(|x| ("k_const".into(), *x)));
    v.extend(st.k_k.iter().map(|x| ("k_k".into(), *x)));
    for t in &st.per_trial {
        if let Some(x) = t.force_reference {
            v.push((format!("{}.force_reference", t.trial), x));
        }
        v.extend(t.k.iter().map(|x| (format!("{}.k", t.trial), *x)));
    }
    v
}

/// Panics with the place of the first NaN.
pub fn assert_no_nan(s: &Strategy) {
    if let Some((place, _)) = floats(s).into_iter().find(|(_, x)| x.is_nan()) {
        panic!("NaN at {place}");
    }
    for d in s.axes.values() {
        assert!(!d.reason.is_empty());
        assert!(!d.reason.contains("NaN"), "{}", d.reason);
    }
    assert!(
        !s.stiffness.reason.contains("NaN"),
        "{}",
        s.stiffness.reason
    );
}
