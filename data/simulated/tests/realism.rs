//! `[data.realism]`: the raw recordings written as files and read back by
//! `recorded` equal the `simulated` source's trials; the truth it records;
//! its parameter checks.

use taskframe_core::params::{PluginParams, RecipeSource};
use taskframe_core::plugin::DataSource;
use taskframe_core::recording::{manifest_toml, write_trial};
use taskframe_data_simulated::realism::RealismParams;
use taskframe_data_simulated::{SimParams, Simulated, Task};

fn params() -> SimParams {
    SimParams {
        task: Task::Wiping,
        trials: 2,
        repetitions: 3,
        realism: Some(RealismParams {
            tilt_deg: vec![20.0, 55.0],
            tilt_azimuth_deg: vec![10.0, 250.0],
            place_m: vec![[0.3, 0.1, 0.9]],
            reversed_trial: Some(2),
            tool_tilt_deg: 10.0,
            tool_wobble_deg: 2.0,
            sensor_frame: true,
            bias_n: [2.0, -3.0, 4.0],
            tool_weight_kg: 0.5,
            rest_s: 0.8,
            approach_s: 1.0,
            retreat_s: 0.7,
            ..RealismParams::default()
        }),
        ..SimParams::default()
    }
}

#[test]
fn files_read_back_by_recorded_equal_the_simulated_trials() {
    let src = Simulated { params: params() };
    let (trials, record) = src.load_with_record().unwrap();
    let dir = tempfile::tempdir().unwrap();
    for ((raw, extra), (t, p)) in src
        .recordings()
        .unwrap()
        .iter()
        .zip(trials.iter().zip(&record))
    {
        let d = dir.path().join(&raw.name);
        write_trial(&d, raw).unwrap();
        std::fs::write(d.join("trial.toml"), manifest_toml(raw) + extra).unwrap();
        let (back, rec) =
            taskframe_data_recorded::read_trial_record(&d, &raw.name, &Default::default()).unwrap();
        // The same numbers; the force to 1e-12 N (the in-memory path hands
        // the orientation over as quaternions, the file holds rotation
        // vectors: the same rotation, rounded differently).
        assert!(back.motion == t.motion, "motion of {}", raw.name);
        assert_eq!(back.force.t, t.force.t);
        assert_eq!(back.force.names, t.force.names);
        for (a, b) in back.force.columns.iter().zip(&t.force.columns) {
            let d = a
                .iter()
                .zip(b)
                .map(|(x, y)| (x - y).abs())
                .fold(0.0, f64::max);
            assert!(d < 1e-12, "force of {} differs by {d}", raw.name);
        }
        assert!(back.emg == t.emg, "emg of {}", raw.name);
        assert_eq!(back.bounds, t.bounds);
        assert_eq!(
            rec.bias.as_ref().unwrap().values,
            p.bias.as_ref().unwrap().values
        );
        assert_eq!(rec.force_frame, "sensor");
        // The raw file holds the reading in the sensor frame: at rest it is
        // the bias plus the weight (|b + m g R ẑ| between |b| − mg and |b| + mg).
        let f0 = (0..3)
            .map(|c| raw.force.columns[c][0].powi(2))
            .sum::<f64>()
            .sqrt();
        let b = (4.0f64 + 9.0 + 16.0).sqrt();
        assert!(
            f0 > b - 0.5 * 9.81 - 0.1 && f0 < b + 0.5 * 9.81 + 0.1,
            "{f0}"
        );
        // After the reader: no force at rest.
        let fr = (0..3)
            .map(|c| t.force.columns[c][0].powi(2))
            .sum::<f64>()
            .sqrt();
        assert!(fr < 0.3, "{fr}");
    }
}

#[test]
fn positions_are_the_simulated_ones_moved_by_the_truth() {
    let p = params();
    let truth = p.realism.as_ref().unwrap().truth(0, 2);
    let mut plain = p.clone();
    plain.realism = None;
    let sim = taskframe_data_simulated::simulate(&plain);
    let rec = Simulated { params: p.clone() }.load().unwrap();
    // The first segment start: the same instant in both.
    let (b_sim, b_rec) = (
        sim[0].bounds.as_ref().unwrap()[0][0],
        rec[0].bounds.as_ref().unwrap()[0][0],
    );
    let k_sim = sim[0].motion.t.iter().position(|t| *t >= b_sim).unwrap();
    let k_rec = rec[0]
        .motion
        .t
        .iter()
        .position(|t| (*t - (b_rec + sim[0].motion.t[k_sim] - b_sim)).abs() < 1e-9)
        .unwrap();
    for j in 0..50 {
        let ps = nalgebra::Vector3::new(
            sim[0].motion.columns[0][k_sim + j],
            sim[0].motion.columns[1][k_sim + j],
            sim[0].motion.columns[2][k_sim + j],
        );
        let pr = nalgebra::Vector3::new(
            rec[0].motion.columns[0][k_rec + j],
            rec[0].motion.columns[1][k_rec + j],
            rec[0].motion.columns[2][k_rec + j],
        );
        let back = truth.rotation() * pr + truth.translation();
        assert!((back - ps).norm() < 1e-12, "{j}: {back} vs {ps}");
    }
}

#[test]
fn realism_parameters_are_checked_with_their_keys() {
    let text = "[data]\nplugin = \"simulated\"\ntrials = 2\n[data.realism]\nreversed_trial = 3\nbias_n = [1.0, 0.0, 0.0]\ntilt_deg = [95.0]\n";
    let pp = PluginParams {
        table_path: vec!["data".into()],
        source: Some(RecipeSource::new("r.toml", text)),
        table: toml::Table::new(),
    };
    let e = SimParams::from_recipe(&pp).unwrap_err();
    let s = e.to_string();
    assert!(
        s.contains("realism.reversed_trial") && s.contains("1 to 2"),
        "{s}"
    );
    assert!(
        s.contains("realism.rest_s") && s.contains("rest window"),
        "{s}"
    );
    assert!(s.contains("realism.tilt_deg"), "{s}");
    assert_eq!(e.problems.len(), 3, "{s}");
    assert!(e.problems.iter().all(|p| p.location.line.is_some()), "{s}");
}
