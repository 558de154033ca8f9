//! The simulator's own behaviour: reproducibility, the recording contract,
//! the physics each task is built on, the round trip through the recording
//! format, and recipe errors.

use taskframe_core::params::{PluginParams, RecipeSource};
use taskframe_core::trial::{Stream, Trial};
use taskframe_data_simulated::{simulate, SimParams, Task};

fn params(task: Task, seed: u64) -> SimParams {
    SimParams {
        task,
        seed,
        repetitions: 6,
        ..SimParams::default()
    }
}

fn bits(s: &Stream) -> Vec<u64> {
    s.t.iter()
        .chain(s.columns.iter().flatten())
        .map(|v| v.to_bits())
        .collect()
}

fn trial_bits(t: &Trial) -> Vec<u64> {
    let mut v = bits(&t.motion);
    v.extend(bits(&t.force));
    if let Some(e) = &t.emg {
        v.extend(bits(&e.stream));
        v.extend(e.mvc.iter().map(|x| x.to_bits()));
    }
    for b in t.bounds.iter().flatten() {
        v.extend([b[0].to_bits(), b[1].to_bits()]);
    }
    v
}

#[test]
fn same_seed_same_bits_other_seed_other_bits() {
    for task in [Task::Wiping, Task::Sawing, Task::Drilling] {
        let a = simulate(&params(task, 3));
        let b = simulate(&params(task, 3));
        let c = simulate(&params(task, 4));
        for (x, y) in a.iter().zip(&b) {
            assert_eq!(trial_bits(x), trial_bits(y), "{task:?}");
        }
        for (x, z) in a.iter().zip(&c) {
            let (bx, bz) = (trial_bits(x), trial_bits(z));
            let same = bx.iter().zip(&bz).filter(|(p, q)| p == q).count();
            // Only the time stamps may coincide.
            assert!(
                same < bx.len() / 2,
                "{task:?}: {same} of {} equal",
                bx.len()
            );
        }
    }
}

/// A golden fingerprint of seed 7: the simulator is a function of its
/// parameters (documented integer PRNG; the floating-point maths is IEEE
/// with the platform's `ln`/`sin`/`cos`/`tanh`, so the bits hold per build
/// target — these were made on x86_64 Linux). If a model change alters them
/// on purpose, update them with the docs.
#[test]
fn seed_fingerprint_is_stable() {
    let t = simulate(&params(Task::Wiping, 7));
    let sum = |s: &Stream, c: &str| s.column(c).unwrap().iter().sum::<f64>();
    let fz = sum(&t[0].force, "fz");
    let x = sum(&t[0].motion, "x");
    let pm = sum(&t[1].emg.as_ref().unwrap().stream, "PM");
    assert_eq!(
        (fz, x, pm),
        GOLDEN,
        "fingerprint changed: {fz:e} {x:e} {pm:e}"
    );
}

const GOLDEN: (f64, f64, f64) = (
    -5.3770387000000104e4,
    5.488900000000023e-1,
    -2.3500000000000165e-1,
);

fn check_stream(s: &Stream, rate: f64, names: &[&str]) {
    assert_eq!(s.names, names);
    assert!(
        s.t.windows(2).all(|w| w[1] > w[0]),
        "time strictly increasing"
    );
    let dt = (s.t[s.len() - 1] - s.t[0]) / (s.len() - 1) as f64;
    assert!(
        (dt * rate - 1.0).abs() < 1e-9,
        "rate {} vs {rate}",
        1.0 / dt
    );
    for c in &s.columns {
        assert_eq!(c.len(), s.len());
        assert!(c.iter().all(|v| v.is_finite()));
    }
}

#[test]
fn streams_follow_the_recording_contract() {
    for task in [Task::Wiping, Task::Sawing, Task::Drilling] {
        let p = SimParams {
            force_rate_hz: 250.0,
            ..params(task, 1)
        };
        let trials = simulate(&p);
        assert_eq!(
            trials.iter().map(|t| t.name.as_str()).collect::<Vec<_>>(),
            ["low", "high"]
        );
        for t in &trials {
            check_stream(&t.motion, 100.0, &["x", "y", "z"]);
            check_stream(&t.force, 250.0, &["fx", "fy", "fz"]);
            let e = t.emg.as_ref().unwrap();
            check_stream(
                &e.stream,
                1000.0,
                &["PM", "LD", "AD", "PD", "BB", "TB", "FC", "EC"],
            );
            assert_eq!(e.mvc.len(), 8);
            assert!(e.mvc.iter().all(|m| *m > 0.0));
            let b = t.bounds.as_ref().unwrap();
            assert_eq!(b.len(), 6);
            let (t0, t1) = t.common_span();
            for w in b {
                assert!(
                    w[0] >= t0 && w[1] <= t1 && w[1] > w[0],
                    "{w:?} in [{t0}, {t1}]"
                );
            }
            assert!(
                b.windows(2).all(|w| w[1][0] >= w[0][1] - 1e-12),
                "segments in order"
            );
        }
    }
}

fn mean(v: &[f64]) -> f64 {
    v.iter().sum::<f64>() / v.len() as f64
}

/// Mean of a column over the segmented part of a trial.
fn seg_mean(t: &Trial, s: &Stream, col: &str) -> f64 {
    let b = t.bounds.as_ref().unwrap();
    let (a, e) = (b[0][0], b[b.len() - 1][1]);
    let c = s.column(col).unwrap();
    let v: Vec<f64> =
        s.t.iter()
            .zip(c)
            .filter(|(t, _)| **t >= a && **t <= e)
            .map(|(_, v)| *v)
            .collect();
    mean(&v)
}

#[test]
fn wiping_presses_with_the_target_force_and_friction_opposes_sliding() {
    let trials = simulate(&params(Task::Wiping, 2));
    for (t, target) in trials.iter().zip([16.2, 28.0]) {
        // Pushing down on the table: fz negative, at the target level.
        let fz = seg_mean(t, &t.force, "fz");
        // The level drifts (AR(1), 4 % per stroke): over 6 strokes the mean
        // has a standard deviation of about 3 %; allow 10 %.
        assert!((fz + target).abs() < 0.1 * target, "{fz} vs -{target}");
        // The tool stays in the sponge's contact band (penetration F/k).
        let z = seg_mean(t, &t.motion, "z");
        assert!((z + target / 5000.0).abs() < 1e-3, "{z}");
    }
    // With friction off and no noise, the tangential force is the tool's
    // inertia alone: m ẍ, so fx is in anti-phase with x (F = −m ω² x).
    let mut p = params(Task::Wiping, 2);
    let mut w = p.wiping();
    w.friction = 0.0;
    p.wiping = Some(w);
    let t = &simulate(&p)[0];
    let x = t.motion.column("x").unwrap();
    let fx = t.force.column("fx").unwrap();
    // Sample fx at the motion clock (force 500 Hz: every 5th sample).
    let corr: f64 = x
        .iter()
        .enumerate()
        .map(|(k, xv)| xv * fx[(5 * k).min(fx.len() - 1)])
        .sum();
    assert!(corr < 0.0, "fx must oppose x when only inertia acts");
}

#[test]
fn drilling_bit_advances_only_above_the_yield_force() {
    let mut p = params(Task::Drilling, 5);
    // Below the yield force the hole does not deepen: positions stay put.
    let mut d = p.drilling();
    d.force_levels_n = vec![20.0, 20.0];
    d.yield_force_n = 25.0;
    p.drilling = Some(d);
    let t = &simulate(&p)[0];
    let x = t.motion.column("x").unwrap();
    let n = x.len();
    // Only contact compression (≤ 20 N / 50 kN/m = 0.4 mm) and noise.
    let moved = mean(&x[n - 50..]) - mean(&x[..50]);
    assert!(moved.abs() < 2e-4, "{moved}");
    // Above it the bit advances by about feed · (F − F_y) · hold per push.
    let p = params(Task::Drilling, 5);
    let t = &simulate(&p)[0];
    let x = t.motion.column("x").unwrap();
    let depth = x[x.len() - 1] - x[0];
    let expect = 6.0 * 1e-4 * (40.0 - 25.0) * 1.2;
    assert!(
        depth > 0.6 * expect && depth < 1.6 * expect,
        "{depth} vs {expect}"
    );
    // The force pushes along +x.
    assert!(seg_mean(t, &t.force, "fx") > 10.0);
}

#[test]
fn sawing_cuts_at_changing_locations_and_presses_into_the_cut() {
    let trials = simulate(&params(Task::Sawing, 9));
    let t = &trials[0];
    assert!(
        seg_mean(t, &t.force, "fz") < -10.0,
        "pressing into the cut (−z)"
    );
    // The cut location changes from stroke to stroke: the stroke means of
    // y spread over centimetres.
    let y = t.motion.column("y").unwrap();
    let b = t.bounds.as_ref().unwrap();
    let means: Vec<f64> = b
        .iter()
        .map(|w| {
            let v: Vec<f64> = t
                .motion
                .t
                .iter()
                .zip(y)
                .filter(|(s, _)| **s >= w[0] && **s < w[1])
                .map(|(_, v)| *v)
                .collect();
            mean(&v)
        })
        .collect();
    let spread = means.iter().cloned().fold(f64::MIN, f64::max)
        - means.iter().cloned().fold(f64::MAX, f64::min);
    assert!(spread > 0.01, "{means:?}");
    // Material is removed: the kerf deepens over the trial.
    let z = t.motion.column("z").unwrap();
    let n = z.len();
    assert!(mean(&z[n - 100..]) < mean(&z[..100]));
}

#[test]
fn emg_grows_with_the_force_level() {
    let trials = simulate(&params(Task::Wiping, 4));
    let rms = |t: &Trial| {
        let c = t.emg.as_ref().unwrap().stream.column("TB").unwrap();
        (c.iter().map(|v| v * v).sum::<f64>() / c.len() as f64).sqrt()
    };
    assert!(rms(&trials[1]) > 1.5 * rms(&trials[0]));
}

fn recipe_params(text: &str) -> PluginParams {
    PluginParams {
        table_path: vec!["data".into()],
        source: Some(RecipeSource::new("r.toml", text)),
        table: toml::Table::new(),
    }
}

fn error(text: &str) -> String {
    let e = SimParams::from_recipe(&recipe_params(text)).unwrap_err();
    e.to_string()
}

#[test]
fn recipe_errors_name_key_and_line() {
    let e = error("[data]\nplugin = \"simulated\"\ntask = \"wiping\"\nrepetitons = 4\n");
    assert!(e.contains("r.toml:4") && e.contains("repetitons"), "{e}");
    let e = error("[data]\nplugin = \"simulated\"\ntask = \"mopping\"\n");
    assert!(e.contains("r.toml:3") && e.contains("wiping"), "{e}");
    let e = error("[data]\nplugin = \"simulated\"\ntrials = \"two\"\n");
    assert!(e.contains("r.toml:3"), "{e}");
    let e = error("[data]\nplugin = \"simulated\"\nforce_rate_hz = 5000.0\n");
    assert!(
        e.contains("r.toml:3") && e.contains("force_rate_hz") && e.contains("1000"),
        "{e}"
    );
    // Nested tables: unknown key and range error with their lines.
    let e = error("[data]\nplugin = \"simulated\"\n\n[data.human]\ntremor = 1.0\n");
    assert!(e.contains("r.toml:5") && e.contains("tremor"), "{e}");
    let e = error("[data]\nplugin = \"simulated\"\n\n[data.wiping]\nfriction = -0.5\n");
    assert!(
        e.contains("r.toml:5") && e.contains("data.wiping.friction"),
        "{e}"
    );
    // A table for another task is a mistake, not silently ignored.
    let e =
        error("[data]\nplugin = \"simulated\"\ntask = \"wiping\"\n[data.sawing]\nperiod_s = 1.0\n");
    assert!(e.contains("data.sawing") && e.contains("wiping"), "{e}");
    let e = error("[data]\nplugin = \"simulated\"\ntrials = 1\nrepetitions = 1\n");
    assert!(e.contains("at least 2"), "{e}");
    // Defaults parse.
    let p = SimParams::from_recipe(&recipe_params("[data]\nplugin = \"simulated\"\n")).unwrap();
    assert_eq!(p, SimParams::default());
}

/// Every field of the parameter structs has a `ParamDoc` (the generated
/// plugin reference), and every `ParamDoc` names a field.
#[test]
fn every_parameter_is_documented() {
    let p = SimParams {
        wiping: Some(Default::default()),
        sawing: Some(Default::default()),
        drilling: Some(Default::default()),
        contour: Some(Default::default()),
        scrape: Some(Default::default()),
        lift_wiping: Some(Default::default()),
        timing: Some(Default::default()),
        ..SimParams::default()
    };
    let v = toml::Value::try_from(&p).unwrap();
    let mut keys = Vec::new();
    for (k, val) in v.as_table().unwrap() {
        match val.as_table() {
            Some(t) => keys.extend(t.keys().map(|n| format!("{k}.{n}"))),
            None => keys.push(k.clone()),
        }
    }
    keys.sort();
    let mut docs: Vec<String> = taskframe_data_simulated::PARAMS
        .iter()
        .map(|d| d.name.to_string())
        .collect();
    docs.sort();
    assert_eq!(keys, docs);
    // And each documented default is the actual default.
    let num = |v: &toml::Value| v.as_float().or(v.as_integer().map(|i| i as f64));
    for d in taskframe_data_simulated::PARAMS {
        let actual = match d.name.split_once('.') {
            Some((t, k)) => &v[t][k],
            None => &v[d.name],
        };
        let doc: toml::Value = toml::from_str::<toml::Table>(&format!("x = {}", d.default))
            .unwrap_or_else(|e| panic!("{}: {e}", d.name))["x"]
            .clone();
        let same = match (actual.as_array(), doc.as_array()) {
            (Some(a), Some(b)) => {
                a.len() == b.len() && a.iter().zip(b).all(|(x, y)| num(x) == num(y))
            }
            _ => match (num(actual), num(&doc)) {
                (Some(x), Some(y)) => x == y,
                _ => *actual == doc,
            },
        };
        assert!(same, "{}: documented {} but is {actual}", d.name, d.default);
    }
}

/// Parameters that make the integration unstable give an error, not NaN.
#[test]
fn unstable_parameters_are_an_error_not_nan() {
    use taskframe_core::plugin::{BuildContext, DataSource};
    use taskframe_core::registry::Registry;
    use taskframe_data_simulated as _;
    // Arm stiffness on a tiny mass: √(K/M)·Δt = √(20000/0.002)·0.001 ≈ 3.2 > 2.
    let text = "[data]\nplugin = \"simulated\"\ntask = \"wiping\"\nrepetitions = 2\n\
                [data.human]\narm_mass_kg = 0.001\nstiffness_n_per_m = 20000.0\n\
                [data.wiping]\ntool_mass_kg = 0.001\n";
    let reg = Registry::<dyn DataSource>::get();
    let src = reg
        .build("simulated", &recipe_params(text), &BuildContext::default())
        .unwrap();
    let e = match src.load() {
        Ok(_) => panic!("an unstable simulation must be an error"),
        Err(e) => e.to_string(),
    };
    assert!(e.contains("not finite") && e.contains("unstable"), "{e}");
    // Too long a trial is refused before anything is simulated.
    let e = error("[data]\nplugin = \"simulated\"\nrepetitions = 90000\n");
    assert!(e.contains("4 hours") && e.contains("r.toml:3"), "{e}");
}

/// `motion_jitter_s` / `force_jitter_s`: each sample's time is its nominal
/// time plus a Gaussian offset of that σ clipped to ±0.4 periods (here ±2σ:
/// a normal clamped at ±2σ has a standard deviation of 0.959σ);
/// times stay strictly increasing; the EMG clock stays even; other streams
/// are drawn from their own generators (the force values of a motion-only
/// jitter equal the unjittered run's bit for bit).
#[test]
fn jittered_device_clocks() {
    let base = params(Task::Wiping, 3);
    let mut p = base.clone();
    p.sensor.motion_jitter_s = 0.002; // 100 Hz: clip at ±4 ms = 2σ
    p.sensor.force_jitter_s = 0.0004; // 500 Hz: clip at ±0.8 ms = 2σ
    let t = simulate(&p);
    for (s, rate, sigma) in [
        (&t[0].motion, p.motion_rate_hz, 0.002),
        (&t[0].force, p.force_rate_hz, 0.0004),
    ] {
        assert!(s.t.windows(2).all(|w| w[1] > w[0]), "strictly increasing");
        let off: Vec<f64> =
            s.t.iter()
                .enumerate()
                .map(|(k, t)| t - k as f64 / rate)
                .collect();
        assert!(off.iter().all(|o| o.abs() <= 0.4 / rate + 1e-12));
        assert!(off[0] >= 0.0, "the first sample not before 0");
        let n = off.len() as f64;
        let mean = off.iter().sum::<f64>() / n;
        let sd = (off.iter().map(|o| (o - mean).powi(2)).sum::<f64>() / n).sqrt();
        assert!(mean.abs() < 0.1 * sigma, "mean offset {mean}");
        assert!((sd / sigma - 0.959).abs() < 0.05, "sd {sd} for σ {sigma}");
    }
    let e = &t[0].emg.as_ref().unwrap().stream;
    check_stream(
        e,
        p.emg_rate_hz,
        &e.names.iter().map(String::as_str).collect::<Vec<_>>(),
    );
    let mut only_motion = base.clone();
    only_motion.sensor.motion_jitter_s = 0.002;
    let a = simulate(&only_motion);
    let b = simulate(&base);
    assert_eq!(bits(&a[0].force), bits(&b[0].force));
    assert_ne!(bits(&a[0].motion), bits(&b[0].motion));
    // Out of range: more than a quarter period is refused, naming the key.
    let text = "[data]\nplugin = \"simulated\"\n\n[data.sensor]\nmotion_jitter_s = 0.01\n";
    let params = PluginParams {
        table_path: vec!["data".into()],
        source: Some(RecipeSource::new("r.toml", text)),
        table: toml::Table::new(),
    };
    let err = SimParams::from_recipe(&params).unwrap_err().to_string();
    assert!(
        err.contains("motion_jitter_s") && err.contains("r.toml"),
        "{err}"
    );
}
