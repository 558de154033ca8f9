//! Criterion bench `derive`: the derivation alone on 1000 segments of 100
//! phase points (issue 2, "Speed": must be under 2 ms).
//!
//! The phase set (x, y, z, fx, fy, fz and two EMG channels, two trials of
//! 500 segments) is built once outside the timed loop; `derive` is timed on
//! its own, and `moments+derive` also recomputes μ and σ of the six axis
//! variables from the 1000 × 100 samples (what `PhaseSet::build` does).

use std::collections::BTreeMap;
use std::f64::consts::PI;

use criterion::{criterion_group, criterion_main, Criterion};
use taskframe_authority::Peternel2017;
use taskframe_core::phase::{mean_std, PhaseVariable};
use taskframe_core::plugin::{Derivation, StiffnessParams};
use taskframe_core::{PhaseSet, Segment};
use taskframe_dynamics as _;
use taskframe_friction as _;

const SEGMENTS: usize = 1000;
const N: usize = 100;

/// A variable's value at phase φ in trial t.
type Shape = fn(f64, usize) -> f64;

fn phase_set() -> PhaseSet {
    let phase: Vec<f64> = (0..N).map(|j| j as f64 / (N - 1) as f64).collect();
    let mut seed = 0x2017_u64;
    let mut noise = move || {
        seed ^= seed << 13;
        seed ^= seed >> 7;
        seed ^= seed << 17;
        (seed >> 11) as f64 / (1u64 << 53) as f64 - 0.5
    };
    let per_trial = SEGMENTS / 2;
    let shapes: [(&str, Shape); 8] = [
        ("x", |p, _| 0.1 * (2.0 * PI * p).sin()),
        ("y", |p, _| 0.05 * (2.0 * PI * p).cos()),
        ("z", |_, _| 0.0),
        ("fx", |p, _| -3.0 * (2.0 * PI * p).sin()),
        ("fy", |p, _| -1.5 * (2.0 * PI * p).cos()),
        ("fz", |_, t| if t == 0 { -16.2 } else { -28.0 }),
        ("emg.ad", |_, t| if t == 0 { 0.1 } else { 0.25 }),
        ("emg.bb", |_, t| if t == 0 { 0.12 } else { 0.3 }),
    ];
    let mut variables = BTreeMap::new();
    for (name, f) in shapes {
        let mut samples = Vec::with_capacity(SEGMENTS);
        let mut trial_mu = vec![vec![0.0; N]; 2];
        for s in 0..SEGMENTS {
            let t = s / per_trial;
            let row: Vec<f64> = phase.iter().map(|&p| f(p, t) + 0.01 * noise()).collect();
            for (m, v) in trial_mu[t].iter_mut().zip(&row) {
                *m += v / per_trial as f64;
            }
            samples.push(row);
        }
        let (mu, sigma) = mean_std(&samples, N);
        variables.insert(
            name.to_string(),
            PhaseVariable {
                mu,
                sigma,
                trial_mu,
                samples,
            },
        );
    }
    let segs = |t0: f64| {
        (0..per_trial)
            .map(|k| Segment::linear(t0 + k as f64, t0 + k as f64 + 1.0))
            .collect::<Vec<_>>()
    };
    PhaseSet {
        phase,
        trials: vec!["low".into(), "high".into()],
        segments: vec![segs(0.0), segs(1000.0)],
        mean_duration: 1.0,
        variables,
        trial_activation: vec![Some(0.11), Some(0.275)],
    }
}

fn bench(c: &mut Criterion) {
    let phase = phase_set();
    let d = Peternel2017::from_recipe(
        &taskframe_core::params::PluginParams::empty(&["derivation"]),
        &Default::default(),
    )
    .expect("default derivation builds");
    let k = StiffnessParams::default();
    let s = d.derive(&phase, &k).expect("derives");
    assert!(s.stiffness.coupled, "{}", s.stiffness.reason);
    let mut g = c.benchmark_group("derive");
    g.sample_size(50)
        .measurement_time(std::time::Duration::from_secs(3))
        .warm_up_time(std::time::Duration::from_secs(1));
    g.bench_function("derive_1000x100", |b| {
        b.iter(|| d.derive(std::hint::black_box(&phase), &k).unwrap())
    });
    // The same with `offset_check = "dynamics"` and the two friction models
    // (issue 22, "Speed": the check must add under 1 ms to analyze).
    let text = "[derivation]\nplugin = \"peternel2017\"\noffset_check = \"dynamics\"\ndynamics = [\"mass-spring-damper\", \"coulomb-friction\", \"viscous-friction\"]\n";
    let checked = Peternel2017::from_recipe(
        &taskframe_core::params::PluginParams {
            table_path: vec!["derivation".into()],
            source: Some(taskframe_core::params::RecipeSource::new(
                "bench.toml",
                text,
            )),
            table: Default::default(),
        },
        &Default::default(),
    )
    .expect("offset-check derivation builds");
    let sc = checked.derive(&phase, &k).expect("derives");
    assert!(sc
        .axes
        .values()
        .all(|a| a.metrics.contains_key("q_coulomb")));
    g.bench_function("derive_1000x100_offset_check", |b| {
        b.iter(|| checked.derive(std::hint::black_box(&phase), &k).unwrap())
    });
    // The same with `sections = true` (issue 18, "Speed": analyze on the
    // 10-minute set under 0.3 s): the periodic search on six axes' worth of
    // candidate arcs (three axes here), each decided on its slice.
    let text = "[derivation]\nplugin = \"peternel2017\"\nsections = true\n";
    let sectioned = Peternel2017::from_recipe(
        &taskframe_core::params::PluginParams {
            table_path: vec!["derivation".into()],
            source: Some(taskframe_core::params::RecipeSource::new(
                "bench.toml",
                text,
            )),
            table: Default::default(),
        },
        &Default::default(),
    )
    .expect("sections derivation builds");
    let ss = sectioned.derive(&phase, &k).expect("derives");
    assert!(ss.axes.values().all(|a| !a.sections.is_empty()));
    g.bench_function("derive_1000x100_sections", |b| {
        b.iter(|| sectioned.derive(std::hint::black_box(&phase), &k).unwrap())
    });
    g.bench_function("moments+derive_1000x100", |b| {
        b.iter(|| {
            let mut p = phase.clone_without_samples();
            for (name, v) in &phase.variables {
                if !name.starts_with("emg.") {
                    let (mu, sigma) = mean_std(&v.samples, N);
                    let pv = p.variables.get_mut(name).unwrap();
                    pv.mu = mu;
                    pv.sigma = sigma;
                }
            }
            d.derive(std::hint::black_box(&p), &k).unwrap()
        })
    });
    g.finish();
}

trait CloneWithoutSamples {
    fn clone_without_samples(&self) -> PhaseSet;
}

impl CloneWithoutSamples for PhaseSet {
    fn clone_without_samples(&self) -> PhaseSet {
        PhaseSet {
            phase: self.phase.clone(),
            trials: self.trials.clone(),
            segments: self.segments.clone(),
            mean_duration: self.mean_duration,
            variables: self
                .variables
                .iter()
                .map(|(k, v)| {
                    (
                        k.clone(),
                        PhaseVariable {
                            mu: v.mu.clone(),
                            sigma: v.sigma.clone(),
                            trial_mu: v.trial_mu.clone(),
                            samples: Vec::new(),
                        },
                    )
                })
                .collect(),
            trial_activation: self.trial_activation.clone(),
        }
    }
}

criterion_group!(benches, bench);
criterion_main!(benches);
