//! The wiping task on a 6-joint arm: `examples/wiping-ur5e.toml` (the wiping
//! example with `[robot] model = "ur5e"`) runs through the 6-joint control
//! loop (the `sim-lwr` entry hands out its `SimLwrN<6>`, the controller its
//! 6-joint form) and does the task as well as the LWR 4+ does
//! (`run.rs`, `wiping_tracks_the_ellipse_…`: position RMSE < 5 mm, force
//! error < 1 N). Shortened to 4 s of execution (both force levels: the
//! schedule switches at 2 s) to keep the debug test short.

use crate::common;

use common::example;
use taskframe_core::params::RecipeSource;
use taskframe_core::pipeline;
use taskframe_core::{Axis, Recipe};
use taskframe_exec::{execute, execution_json, ExecutionStages, RunPhase};
use taskframe_plugins as _;

fn short(name: &str) -> (String, String) {
    let (path, text) = example(name);
    let text = text
        .replacen("duration_s = 12.0", "duration_s = 4.0", 1)
        .replacen(
            r#"{ at_s = 6.0, trial = "high" }"#,
            r#"{ at_s = 2.0, trial = "high" }"#,
            1,
        );
    assert!(text.contains("duration_s = 4.0") && text.contains("at_s = 2.0"));
    (path, text)
}

#[test]
fn wiping_on_the_ur5e_keeps_contact_tracks_and_reports_six_joints() {
    let (path, text) = short("wiping-ur5e");
    let recipe = Recipe::parse(RecipeSource::new(path, text)).unwrap();
    let analysis = pipeline::analyze(&recipe).unwrap();
    let mut stages = ExecutionStages::build(&recipe).unwrap();
    // The registry's entry is the 7-joint shell around the 6-joint arm.
    assert_eq!(stages.robot.info().n_joints, 6);
    let e = execute(&analysis, &mut stages, &mut |_| {}).unwrap();

    assert_eq!(e.joints, 6);
    assert!(e.stable, "events: {:?}", e.events);
    assert!(!e.safe_stop);
    assert!(e.contact_at_s.is_some(), "no contact: {:?}", e.events);
    assert_eq!(e.contact_losses, 0, "events: {:?}", e.events);
    assert!(
        !e.events.iter().any(|ev| ev.what.starts_with("force limit")
            || ev.what.starts_with("robot: torque saturated")
            || ev.what.starts_with("robot: joint limit")),
        "{:?}",
        e.events
    );
    // Tracking as on the LWR 4+ (run.rs: < 5 mm; the 12 s LWR run has
    // 2.6 / 2.4 mm, the 12 s UR5e run 2.9 / 2.2 mm).
    for axis in [Axis::X, Axis::Y] {
        let x = &e.axes[&axis];
        let r = x.position_rmse.unwrap();
        assert!(r < 5e-3, "{axis} RMSE {r} m");
        // The strokes were really made (±0.12 m in x, ±0.09 m in y).
        assert!(x.motion_range > 0.1, "{axis} range {}", x.motion_range);
    }
    // Force as on the LWR 4+ (run.rs: max error < 1 N; the 12 s LWR run has
    // RMSE 0.46 N, the 12 s UR5e run 0.23 N).
    let z = &e.axes[&Axis::Z];
    assert!(z.force_rmse.unwrap() < 0.5, "fz RMSE {:?}", z.force_rmse);
    assert!(
        z.force_max_error.unwrap() < 1.0,
        "fz max error {:?}",
        z.force_max_error
    );
    // In contact on both levels: the settled measured force of each half
    // within 1 N of its reference (16.6 N, then 28.0 N).
    let exec: Vec<_> = e
        .samples
        .iter()
        .filter(|s| s.phase == RunPhase::Execute && s.settled)
        .collect();
    let t0 = e.execute_from_s;
    for (from, to) in [(0.0, 2.0), (2.0, 4.0)] {
        let part: Vec<_> = exec
            .iter()
            .filter(|s| s.t - t0 >= from && s.t - t0 < to)
            .collect();
        assert!(part.len() > 500, "{} settled samples", part.len());
        let mean = |f: &dyn Fn(&taskframe_exec::Sample) -> f64| {
            part.iter().map(|s| f(s)).sum::<f64>() / part.len() as f64
        };
        let (f, f_ref) = (mean(&|s| s.f[2]), mean(&|s| s.f_ref[2]));
        assert!(f_ref.abs() > 10.0, "reference {f_ref}");
        assert!(
            (f - f_ref).abs() < 1.0,
            "{from}–{to} s: {f} N for {f_ref} N"
        );
    }
    // report.json names the joint count of a non-7-joint arm.
    assert_eq!(execution_json(&e)["joints"], 6);

    // The backend went back into `stages`: a second run does the same.
    let again = execute(&analysis, &mut stages, &mut |_| {}).unwrap();
    assert_eq!(again.samples, e.samples);
}

#[test]
fn a_seven_joint_report_does_not_name_the_joint_count() {
    // 7-joint reports keep their form (byte-identical to before the loop
    // became generic): no `joints` key.
    let (path, text) = short("wiping");
    let e = common::run(&path, text);
    assert_eq!(e.joints, 7);
    assert!(execution_json(&e).get("joints").is_none());
}
