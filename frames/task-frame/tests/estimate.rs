//! `estimate` against the simulator's ground truth, `given`, the relative
//! orientation around 180°, and the stage's errors and warnings.

use nalgebra::{UnitQuaternion, Vector3};
use taskframe_core::plugin::{DataSource, TaskFrame};
use taskframe_core::trial::{Stream, Trial};
use taskframe_core::warning::kinds;
use taskframe_data_simulated::realism::RealismParams;
use taskframe_data_simulated::{SimParams, Simulated, Task};
use taskframe_task_frame::{
    estimate_frame, mean_orientation, relative_orientation, Estimate, EstimateParams, Given,
};

fn realistic(tilts: Vec<f64>, azimuths: Vec<f64>) -> (SimParams, RealismParams) {
    let r = RealismParams {
        tilt_deg: tilts.clone(),
        tilt_azimuth_deg: azimuths,
        yaw_deg: vec![0.0, 40.0, -70.0, 130.0, 200.0],
        place_m: vec![[0.4, -0.2, 0.8], [-0.3, 0.5, 1.1], [0.0, 0.0, 0.0]],
        tool_tilt_deg: 12.0,
        tool_wobble_deg: 3.0,
        sensor_frame: true,
        bias_n: [3.2, -4.1, 6.5],
        tool_weight_kg: 0.6,
        rest_s: 1.0,
        approach_s: 1.0,
        retreat_s: 1.0,
        ..RealismParams::default()
    };
    let p = SimParams {
        task: Task::Wiping,
        trials: tilts.len(),
        repetitions: 4,
        emg: false,
        realism: Some(r.clone()),
        ..SimParams::default()
    };
    (p, r)
}

fn load(p: &SimParams) -> Vec<Trial> {
    Simulated { params: p.clone() }.load().unwrap()
}

#[test]
fn normal_within_one_degree_for_tilts_up_to_60_in_any_direction() {
    let tilts = vec![0.0, 15.0, 30.0, 45.0, 60.0];
    for azimuths in [
        vec![0.0, 72.0, 144.0, 216.0, 288.0],
        vec![200.0, 315.0, 45.0, 100.0, 250.0],
    ] {
        let (p, r) = realistic(tilts.clone(), azimuths.clone());
        let trials = load(&p);
        for (i, t) in trials.iter().enumerate() {
            let e = estimate_frame(t, &EstimateParams::default()).unwrap();
            let truth = r.truth(i, trials.len());
            // The task z axis in the recording frame: R_TWᵀ ẑ.
            let z_est = e.transform.rotation().inverse() * Vector3::z();
            let z_true = truth.rotation().inverse() * Vector3::z();
            let ang = z_est.angle(&z_true).to_degrees();
            assert!(
                ang < 1.0,
                "tilt {}°, azimuth {}°: normal off by {ang:.3}°",
                tilts[i],
                azimuths[i]
            );
            // x: the principal direction, on the side where contact began.
            let x_est = e.transform.rotation().inverse() * Vector3::x();
            let x_true = truth.rotation().inverse() * Vector3::x();
            let ax = x_est.angle(&x_true).to_degrees();
            assert!(ax < 5.0, "tilt {}°: x off by {ax:.2}°", tilts[i]);
            let c = e.confidence;
            assert!(
                c.contact_fraction > 0.5 && c.contact_fraction < 0.95,
                "{c:?}"
            );
            assert!(c.normal_angle_deg < 3.0, "{c:?}");
            let tool = c.tool_axis_angle_deg.unwrap();
            assert!((tool - 12.0).abs() < 2.0, "tool axis {tool}° (tilt 12°)");
        }
    }
}
