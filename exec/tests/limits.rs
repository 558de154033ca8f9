//! Bad run parameters, an unintegrable contact, a measured force beyond the
//! limits, and a robot without (or with a broken) model: refused with the
//! key or reported as events — never a silent substitute (issue 17).

use taskframe_core::params::RecipeSource;
use taskframe_core::pipeline;
use taskframe_core::robot::{
    RobotBackend, RobotCommand, RobotError, RobotEvent, RobotInfo, RobotState, StateFlags,
};
use taskframe_core::Recipe;
use taskframe_exec::{execute, failure, Execution, ExecutionStages, MAX_RECORDS};
use taskframe_plugins as _;

use crate::common;
use common::{example, run, with};

fn wiping() -> (String, String) {
    example("wiping")
}

fn build_error(text: String) -> String {
    let (path, _) = wiping();
    let recipe = Recipe::parse(RecipeSource::new(path, text)).unwrap();
    match ExecutionStages::build(&recipe) {
        Ok(_) => panic!("accepted"),
        Err(e) => e.to_string(),
    }
}

fn line_of(text: &str, key: &str) -> usize {
    text.lines().position(|l| l.starts_with(key)).unwrap() + 1
}

#[test]
fn huge_durations_and_tiny_periods_are_refused_with_the_key() {
    let (_, text) = wiping();
    // 1e9 s passes the range check of neither [run] nor the cycle cap.
    for d in ["1e9", "1e12", "86401.0"] {
        let t = text.replace("duration_s = 12.0", &format!("duration_s = {d}"));
        let e = build_error(t.clone());
        assert!(e.contains("duration_s"), "{d}: {e}");
        assert!(
            e.contains(&format!("wiping.toml:{}", line_of(&t, "duration_s"))),
            "{e}"
        );
    }
    // Within the range but too many cycles at the period.
    let t = with(&text, "robot", "period_s = 1e-5");
    let t = t.replace("duration_s = 12.0", "duration_s = 2000.0");
    let e = build_error(t);
    assert!(
        e.contains("duration_s") && e.contains("control cycles"),
        "{e}"
    );
    for p in ["1e-9", "0.0", "0.5"] {
        let t = with(&text, "robot", &format!("period_s = {p}"));
        let e = build_error(t.clone());
        assert!(e.contains("period_s"), "{p}: {e}");
        assert!(
            e.contains(&format!("wiping.toml:{}", line_of(&t, "period_s"))),
            "{e}"
        );
    }
    for (key, v) in [
        ("time_scale", "0.0"),
        ("approach_speed", "5.0"),
        ("settling_s", "-1.0"),
        ("ramp_s", "1e9"),
        ("contact_force", "nan"),
    ] {
        let t = with(&text, "run", &format!("{key} = {v}"));
        let e = build_error(t.clone());
        assert!(
            e.contains(key) && e.contains("expected a value in"),
            "{key}: {e}"
        );
    }
}

#[test]
fn an_unintegrable_contact_stiffness_is_refused_and_a_stiff_one_substepped() {
    let (path, text) = wiping();
    let t = with(&text, "environment", "stiffness = 1e12");
    let e = build_error(t);
    assert!(
        e.contains("contact stiffness")
            && e.contains("substeps")
            && e.contains("use a stiffness up to"),
        "{e}"
    );
    // 2e5 N/m (ten times the default): substepped, stable, force held.
    let t = with(&text, "environment", "stiffness = 2e5");
    let t = t.replace("duration_s = 12.0", "duration_s = 3.0");
    let e = run(&path, t);
    assert!(e.stable, "{:?}", e.events);
    let f = e.axes[&taskframe_core::Axis::Z].force_rmse.unwrap();
    assert!(f < 1.5, "fz RMSE {f}");
    // 1e7 N/m (steel-like): integrated with many substeps, finite; the
    // force loop tuned for a compliant surface bounces on it and the
    // impact beyond the limits stops the run — a failure with its event,
    // not a report of 4e11 N.
    let t = with(&text, "environment", "stiffness = 1e7");
    let t = t.replace("duration_s = 12.0", "duration_s = 3.0");
    let e = run(&path, t);
    assert!(e
        .samples
        .iter()
        .all(|s| s.f.iter().all(|v| v.is_finite() && v.abs() < 1e4)));
    if !e.stable {
        let why = failure(&e).expect("a failure");
        assert!(why.contains("safe stop"), "{why}");
    }
}

#[test]
fn a_measured_force_beyond_the_limits_is_a_safe_stop_and_a_failed_run() {
    let (path, text) = wiping();
    // The "high" level presses with 28 N: beyond a 25 N limit.
    let t = with(&text, "controller", "max_measured_force = 25.0");
    let e = run(&path, t);
    assert!(!e.stable && e.safe_stop);
    let why = failure(&e).expect("a failed run");
    assert!(
        why.contains("measured force beyond the controller's limits"),
        "{why}"
    );
    // The normal run is not a failure.
    let e = run(&path, text.replace("duration_s = 12.0", "duration_s = 2.0"));
    assert!(failure(&e).is_none(), "{:?}", e.events);
}

/// A backend wrapper that hides or corrupts the model of the state.
struct Strip {
    inner: Box<dyn RobotBackend>,
    /// Clear CARTESIAN_INERTIA.
    no_lambda: bool,
    /// Clear MODEL too.
    no_model: bool,
    /// Cycles at which M is made singular.
    broken: std::ops::Range<u64>,
    /// From this cycle on, the controller has closed the session.
    closes_at: u64,
}

impl Strip {
    fn edit(&self, s: &mut RobotState) {
        if self.no_lambda {
            s.flags.set(StateFlags::CARTESIAN_INERTIA, false);
        }
        if self.no_model {
            s.flags.set(StateFlags::MODEL, false);
        }
        if self.broken.contains(&s.cycle) {
            s.mass_matrix.fill(0.0);
            s.flags.set(StateFlags::CARTESIAN_INERTIA, false);
        }
    }
}

impl RobotBackend for Strip {
    fn info(&self) -> RobotInfo {
        RobotInfo {
            name: "stripped-sim",
            ..self.inner.info()
        }
    }
    fn start(&mut self, state: &mut RobotState) -> Result<(), RobotError> {
        self.inner.start(state)?;
        self.edit(state);
        Ok(())
    }
    fn read_state(&mut self, state: &mut RobotState) -> Result<(), RobotError> {
        self.inner.read_state(state)?;
        self.edit(state);
        if state.cycle >= self.closes_at {
            return Err(RobotError::SessionClosed("test: application ended".into()));
        }
        Ok(())
    }
    fn write_command(&mut self, command: &RobotCommand) -> Result<(), RobotError> {
        self.inner.write_command(command)
    }
    fn stop(&mut self) -> Result<(), RobotError> {
        self.inner.stop()
    }
    fn poll_event(&mut self) -> Option<RobotEvent> {
        self.inner.poll_event()
    }
}

fn run_stripped(
    no_lambda: bool,
    no_model: bool,
    broken: std::ops::Range<u64>,
) -> Result<Execution, String> {
    run_strip(no_lambda, no_model, broken, u64::MAX)
}

fn run_strip(
    no_lambda: bool,
    no_model: bool,
    broken: std::ops::Range<u64>,
    closes_at: u64,
) -> Result<Execution, String> {
    let (path, text) = wiping();
    let text = text.replace("duration_s = 12.0", "duration_s = 3.0");
    let recipe = Recipe::parse(RecipeSource::new(path, text)).unwrap();
    let analysis = pipeline::analyze(&recipe).unwrap();
    let ExecutionStages {
        primitive,
        controller,
        robot,
        params,
    } = ExecutionStages::build(&recipe).unwrap();
    let mut stages = ExecutionStages {
        primitive,
        controller,
        robot: Box::new(Strip {
            inner: robot,
            no_lambda,
            no_model,
            broken,
            closes_at,
        }),
        params,
    };
    execute(&analysis, &mut stages, &mut |_| {}).map_err(|e| e.to_string())
}

#[test]
fn a_robot_without_a_model_is_refused_naming_it() {
    let err = run_stripped(true, true, 0..0).unwrap_err();
    assert!(
        err.contains("robot `stripped-sim`")
            && err.contains("neither the Cartesian inertia Λ nor its joint model"),
        "{err}"
    );
}

#[test]
fn lambda_is_computed_from_m_and_j_when_the_robot_reports_none() {
    let e = run_stripped(true, false, 0..0).unwrap();
    assert!(e.stable, "{:?}", e.events);
    assert!(
        !e.events.iter().any(|ev| ev.what.starts_with("model:")),
        "{:?}",
        e.events
    );
    let x = e.axes[&taskframe_core::Axis::X].position_rmse.unwrap();
    assert!(x < 5e-3, "{x}");
}

#[test]
fn a_failed_factorisation_is_an_event_not_an_identity() {
    // M singular for 5 cycles in the middle of the task: the last valid
    // model is held and the report says so.
    let e = run_stripped(false, false, 4000..4005).unwrap();
    let ev = e
        .events
        .iter()
        .find(|ev| {
            ev.what
                .contains("Cholesky factorisation of M or J M⁻¹ Jᵀ failed")
        })
        .unwrap_or_else(|| panic!("{:?}", e.events));
    assert!((ev.t - 4.0).abs() < 0.01, "{}", ev.t);
    assert!(e.stable, "{:?}", e.events);
    // And a singular M at the start refuses the run.
    let err = run_stripped(false, false, 0..1).unwrap_err();
    assert!(
        err.contains("not positive definite at the start pose"),
        "{err}"
    );
}

#[test]
fn the_records_stay_bounded() {
    assert!(MAX_RECORDS * std::mem::size_of::<taskframe_exec::Sample>() < 200 << 20);
    // 100 kHz for 16 s of robot time (approach, contact wait, ramp, 3 s of
    // task) is about 1.6 million cycles: every 4th is recorded.
    let (path, text) = wiping();
    let t = with(&text, "robot", "period_s = 1e-5");
    let t = t.replace("duration_s = 12.0", "duration_s = 3.0");
    let e = run(&path, t);
    assert_eq!(e.record_every, 4);
    assert!(e.samples.len() <= MAX_RECORDS);
    let dt = e.samples[1].t - e.samples[0].t;
    assert!((dt - 4e-5).abs() < 1e-9, "{dt}");
    assert!(e.stable, "{:?}", e.events);
    assert!(e.axes[&taskframe_core::Axis::X].position_rmse.unwrap() < 5e-3);
}

#[test]
fn contact_lost_on_a_rough_surface_is_an_event_and_recovered() {
    // Waviness of 2 mm at 5 cm (slope 0.25) at the example's tempo (ridges at
    // about 10 Hz):
    // the sponge leaves the surface on crests and comes back.
    let (path, text) = wiping();
    let t = with(
        &text,
        "environment",
        "waviness_amplitude = 0.002\nwaviness_wavelength = 0.05",
    );
    let t = t.replace("duration_s = 12.0", "duration_s = 4.0");
    let e = run(&path, t);
    let lost = e
        .events
        .iter()
        .filter(|ev| ev.what == "contact lost on a force axis")
        .count();
    let back = e
        .events
        .iter()
        .filter(|ev| ev.what == "contact regained on a force axis")
        .count();
    eprintln!(
        "losses {} events {lost}/{back}: {:?}",
        e.contact_losses, e.events
    );
    assert!(e.contact_losses >= 1 && lost >= 1 && back >= 1);
    // Recovered every time without a safe stop (the integrator is cleared
    // and the force loop brings the tool back), in contact most of the time
    // (72 % measured: the force loop cannot follow 10 Hz ridges).
    assert!(!e.safe_stop, "{:?}", e.events);
    let exec: Vec<_> = e
        .samples
        .iter()
        .filter(|s| s.phase == taskframe_exec::RunPhase::Execute)
        .collect();
    let touching = exec.iter().filter(|s| -s.f[2] > 1.0).count();
    eprintln!("in contact {touching} of {}", exec.len());
    assert!(
        touching as f64 > 0.6 * exec.len() as f64,
        "{touching} of {}",
        exec.len()
    );
}

#[test]
fn a_session_the_controller_closes_ends_the_run_cleanly() {
    // The robot application ends the FRI session (IDLE) at cycle 2500, in
    // the middle of the task: the run stops there, is not a failure, and
    // says why it ended.
    let e = run_strip(false, false, 0..0, 2500).unwrap();
    let ev = e
        .events
        .iter()
        .find(|ev| ev.what == "robot: session ended by the controller")
        .unwrap_or_else(|| panic!("{:?}", e.events));
    assert_eq!(ev.detail.as_deref(), Some("test: application ended"));
    assert!((ev.t - 2.5).abs() < 0.01, "{}", ev.t);
    assert!(failure(&e).is_none(), "{:?}", e.events);
    assert!(e.stable, "{:?}", e.events);
}
