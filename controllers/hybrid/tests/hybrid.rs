//! Closed-loop and algebraic tests of the hybrid force/impedance controller.

use nalgebra::{Isometry3, Matrix6, SMatrix, Translation3, UnitQuaternion, Vector3, Vector6};
use taskframe_core::control::{
    ControlInput, ControlOutput, Controller, Jacobian, JointMatrix, JointVector, SafetyEvent,
    Setpoint,
};
use taskframe_hybrid::{double_diagonalisation, AxisMode, HybridController, HybridParams};

fn input(mass: f64, x: Vector3<f64>, v: Vector3<f64>, wrench: Vector6<f64>) -> ControlInput {
    let mut twist = Vector6::zeros();
    twist.fixed_rows_mut::<3>(0).copy_from(&v);
    ControlInput {
        t: 0.0,
        dt: 1e-3,
        pose: Isometry3::from_parts(Translation3::from(x), UnitQuaternion::identity()),
        twist,
        wrench,
        lambda: Matrix6::identity() * mass,
        jacobian: Jacobian::zeros(),
        mass: JointMatrix::identity(),
        mass_inv: JointMatrix::identity(),
        q: JointVector::zeros(),
        qd: JointVector::zeros(),
    }
}

fn setpoint(x: Vector3<f64>, f: Vector6<f64>, k: f64) -> Setpoint {
    Setpoint {
        pose: Isometry3::from_parts(Translation3::from(x), UnitQuaternion::identity()),
        twist: Vector6::zeros(),
        accel: Vector6::zeros(),
        wrench: f,
        stiffness: Vector6::repeat(k),
    }
}

#[test]
fn double_diagonalisation_of_isotropic_inertia_is_textbook_damping() {
    let m = 2.5;
    let k = Matrix6::from_diagonal(&Vector6::new(400.0, 1048.0, 0.0, 200.0, 50.0, 10.0));
    let d = double_diagonalisation(&(Matrix6::identity() * m), &k, 0.7).unwrap();
    for i in 0..6 {
        for j in 0..6 {
            let want = if i == j {
                2.0 * 0.7 * (m * k[(i, i)]).sqrt()
            } else {
                0.0
            };
            assert!(
                (d[(i, j)] - want).abs() < 1e-9,
                "D[{i},{j}] = {}",
                d[(i, j)]
            );
        }
    }
}

#[test]
fn double_diagonalisation_gives_every_mode_the_damping_ratio() {
    // A coupled, anisotropic Λ: in the modal coordinates of (Λ, K) the
    // damping must be diagonal with 2 ζ sqrt(k0_i).
    let a = SMatrix::<f64, 6, 6>::from_fn(|i, j| {
        ((i * 7 + j * 3) % 5) as f64 * 0.1 + if i == j { 1.0 } else { 0.0 }
    });
    let lambda = a * a.transpose() + Matrix6::identity() * 0.5;
    let k = Matrix6::from_diagonal(&Vector6::new(400.0, 900.0, 1500.0, 200.0, 100.0, 50.0));
    let zeta = 0.7;
    let d = double_diagonalisation(&lambda, &k, zeta).unwrap();
    let l = lambda.cholesky().unwrap().unpack();
    let li = l.try_inverse().unwrap();
    let ak = li * k * li.transpose();
    let eig = ak.symmetric_eigen();
    let modal = eig.eigenvectors.transpose() * (li * d * li.transpose()) * eig.eigenvectors;
    for i in 0..6 {
        for j in 0..6 {
            let want = if i == j {
                2.0 * zeta * eig.eigenvalues[i].sqrt()
            } else {
                0.0
            };
            assert!(
                (modal[(i, j)] - want).abs() < 1e-8,
                "modal D[{i},{j}] = {} want {want}",
                modal[(i, j)]
            );
        }
    }
    assert!((d - d.transpose()).norm() < 1e-10);
    assert!(double_diagonalisation(&(-Matrix6::identity()), &k, zeta).is_none());
}

/// Simulates a point mass of `m` kg on every translational axis under the
/// controller at 1 kHz with 10 physics substeps, optionally against a wall
/// `z < 0` of stiffness `k_env`. Returns the z trajectory and last output.
fn simulate(
    ctl: &mut HybridController,
    m: f64,
    x0: Vector3<f64>,
    sp: &Setpoint,
    k_env: Option<f64>,
    seconds: f64,
) -> (Vec<Vector3<f64>>, Vec<f64>, ControlOutput) {
    let mut x = x0;
    let mut v = Vector3::zeros();
    let mut out = ControlOutput::default();
    let mut xs = Vec::new();
    let mut fz = Vec::new();
    let contact = |x: &Vector3<f64>| match k_env {
        Some(k) if x.z < 0.0 => -k * x.z, // reaction on the tool, +z
        _ => 0.0,
    };
    for _ in 0..(seconds * 1000.0).round() as usize {
        let mut w = Vector6::zeros();
        w[2] = -contact(&x); // the tool pushes the wall with -reaction
        ctl.step(&input(m, x, v, w), sp, &mut out);
        for _ in 0..10 {
            let dt = 1e-4;
            let mut f = Vector3::new(out.wrench[0], out.wrench[1], out.wrench[2]);
            f.z += contact(&x);
            v += f / m * dt;
            x += v * dt;
        }
        xs.push(x);
        fz.push(-contact(&x));
    }
    (xs, fz, out)
}

#[test]
fn impedance_step_response_has_the_damping_ratio_overshoot() {
    // m = 2 kg, K = 400 N/m, zeta = 0.7: overshoot exp(-pi zeta / sqrt(1 - zeta^2)) = 4.6 %.
    let mut ctl = HybridController::new(HybridParams::default());
    ctl.set_modes([AxisMode::Impedance; 6]);
    let sp = setpoint(Vector3::new(0.05, 0.0, 0.0), Vector6::zeros(), 400.0);
    let (xs, _, _) = simulate(&mut ctl, 2.0, Vector3::zeros(), &sp, None, 2.0);
    let peak = xs.iter().map(|x| x.x).fold(f64::MIN, f64::max);
    let overshoot = (peak - 0.05) / 0.05;
    let zeta: f64 = 0.7;
    let want = (-std::f64::consts::PI * zeta / (1.0 - zeta * zeta).sqrt()).exp();
    assert!(
        (overshoot - want).abs() < 0.006,
        "overshoot {overshoot} want {want}"
    );
    assert!((xs.last().unwrap().x - 0.05).abs() < 1e-5);
}

#[test]
fn force_loop_reaches_the_reference_on_a_stiff_wall() {
    let mut ctl = HybridController::new(HybridParams::default());
    let mut modes = [AxisMode::Impedance; 6];
    modes[2] = AxisMode::Force;
    ctl.set_modes(modes);
    let mut f = Vector6::zeros();
    f[2] = -20.0;
    let sp = setpoint(Vector3::new(0.0, 0.0, 0.0), f, 400.0);
    let (xs, fz, out) = simulate(
        &mut ctl,
        2.0,
        Vector3::new(0.0, 0.0, 0.002),
        &sp,
        Some(5000.0),
        2.0,
    );
    // After 0.5 s of settling the measured force is within 1 % (0.2 N) of -20 N.
    for (k, v) in fz.iter().enumerate().skip(1000) {
        assert!((v + 20.0).abs() < 0.2, "t = {} ms: fz = {v}", k);
    }
    assert!(!out.safe_stop);
    // x, y held by impedance at 0.
    assert!(xs.last().unwrap().x.abs() < 1e-6);
}

#[test]
fn integrator_is_bounded_without_contact() {
    let p = HybridParams::default();
    let mut ctl = HybridController::new(p.clone());
    let mut modes = [AxisMode::Impedance; 6];
    modes[2] = AxisMode::Force;
    ctl.set_modes(modes);
    let mut f = Vector6::zeros();
    f[2] = -20.0;
    let sp = setpoint(Vector3::zeros(), f, 400.0);
    let mut out = ControlOutput::default();
    // Held in place (no contact), the error stays at 20 N for 10 s.
    for _ in 0..10_000 {
        ctl.step(
            &input(2.0, Vector3::zeros(), Vector3::zeros(), Vector6::zeros()),
            &sp,
            &mut out,
        );
    }
    assert!(ctl.integral()[2].abs() <= p.integral_limit + 1e-12);
    assert!(out.wrench[2].abs() <= p.max_force + 1e-12);
}

#[test]
fn force_limit_clips_and_reports() {
    let p = HybridParams {
        max_force: 10.0,
        ..HybridParams::default()
    };
    let mut ctl = HybridController::new(p);
    let sp = setpoint(Vector3::new(1.0, 0.0, 0.0), Vector6::zeros(), 400.0);
    let mut out = ControlOutput::default();
    ctl.step(
        &input(2.0, Vector3::zeros(), Vector3::zeros(), Vector6::zeros()),
        &sp,
        &mut out,
    );
    assert_eq!(out.wrench[0], 10.0);
    assert_eq!(out.event, Some(SafetyEvent::ForceLimit));
    assert!(!out.safe_stop);
}

#[test]
fn non_finite_input_enters_a_latched_safe_stop() {
    let mut ctl = HybridController::new(HybridParams::default());
    let sp = setpoint(Vector3::zeros(), Vector6::zeros(), 400.0);
    let mut out = ControlOutput::default();
    let mut bad = input(
        2.0,
        Vector3::zeros(),
        Vector3::new(0.1, 0.0, 0.0),
        Vector6::zeros(),
    );
    bad.wrench[1] = f64::NAN;
    ctl.step(&bad, &sp, &mut out);
    assert!(out.safe_stop);
    assert_eq!(out.event, Some(SafetyEvent::NonFinite));
    assert!(out.wrench.iter().all(|v| v.is_finite()));
    // Hold with damping: opposes the velocity.
    assert!(out.wrench[0] < 0.0);
    // Latched: a good input afterwards still holds.
    ctl.step(
        &input(2.0, Vector3::zeros(), Vector3::zeros(), Vector6::zeros()),
        &sp,
        &mut out,
    );
    assert!(out.safe_stop);
    ctl.reset();
    ctl.step(
        &input(2.0, Vector3::zeros(), Vector3::zeros(), Vector6::zeros()),
        &sp,
        &mut out,
    );
    assert!(!out.safe_stop);
}

#[test]
fn velocity_and_workspace_limits_stop() {
    let mut ctl = HybridController::new(HybridParams::default());
    let sp = setpoint(Vector3::zeros(), Vector6::zeros(), 400.0);
    let mut out = ControlOutput::default();
    ctl.step(
        &input(
            2.0,
            Vector3::zeros(),
            Vector3::new(2.0, 0.0, 0.0),
            Vector6::zeros(),
        ),
        &sp,
        &mut out,
    );
    assert_eq!(out.event, Some(SafetyEvent::VelocityLimit));
    let mut ctl = HybridController::new(HybridParams::default());
    ctl.step(
        &input(
            2.0,
            Vector3::new(0.0, 3.0, 0.0),
            Vector3::zeros(),
            Vector6::zeros(),
        ),
        &sp,
        &mut out,
    );
    assert_eq!(out.event, Some(SafetyEvent::WorkspaceLimit));
}

#[test]
fn null_space_torque_produces_no_task_force() {
    let j = Jacobian::from_fn(|i, k| {
        ((i * 3 + k * 5) % 7) as f64 * 0.1 - 0.25 + if i == k { 1.0 } else { 0.0 }
    });
    let m_inv = JointMatrix::from_fn(|i, k| if i == k { 0.5 + 0.1 * i as f64 } else { 0.02 });
    let lambda = (j * m_inv * j.transpose()).try_inverse().unwrap();
    let mut ctl = HybridController::new(HybridParams::default());
    ctl.set_modes([AxisMode::Free; 6]);
    ctl.set_posture(JointVector::repeat(0.3));
    let mut inp = input(1.0, Vector3::zeros(), Vector3::zeros(), Vector6::zeros());
    inp.jacobian = j;
    inp.mass_inv = m_inv;
    inp.lambda = lambda;
    let sp = setpoint(Vector3::zeros(), Vector6::zeros(), 0.0);
    let mut out = ControlOutput::default();
    ctl.step(&inp, &sp, &mut out);
    // Free axes, zero velocity: F = 0, so tau is pure null-space torque:
    // its task-space acceleration J M^-1 tau vanishes.
    assert!(out.wrench.norm() < 1e-12);
    assert!(out.tau.norm() > 0.1);
    let acc = j * m_inv * out.tau;
    assert!(acc.norm() < 1e-9 * out.tau.norm(), "{acc}");
}

proptest::proptest! {
    #[test]
    fn output_is_always_finite_and_bounded(
        vals in proptest::collection::vec(proptest::prop_oneof![
            -1e3f64..1e3, proptest::strategy::Just(f64::NAN), proptest::strategy::Just(f64::INFINITY)
        ], 12),
    ) {
        let p = HybridParams::default();
        let mut ctl = HybridController::new(p.clone());
        let mut modes = [AxisMode::Impedance; 6];
        modes[2] = AxisMode::Force;
        modes[1] = AxisMode::Free;
        ctl.set_modes(modes);
        let x = Vector3::new(vals[0] * 1e-3, vals[1] * 1e-3, vals[2] * 1e-3);
        let v = Vector3::new(vals[3] * 1e-3, vals[4] * 1e-3, vals[5] * 1e-3);
        let w = Vector6::new(vals[6], vals[7], vals[8], 0.0, 0.0, 0.0);
        let sp = setpoint(Vector3::new(vals[9] * 1e-3, 0.0, 0.0), Vector6::new(0.0, 0.0, vals[10], 0.0, 0.0, 0.0), vals[11].abs());
        let mut out = ControlOutput::default();
        for _ in 0..3 {
            ctl.step(&input(2.0, x, v, w), &sp, &mut out);
            proptest::prop_assert!(out.wrench.iter().all(|f| f.is_finite()));
            proptest::prop_assert!(out.tau.iter().all(|f| f.is_finite()));
            for i in 0..3 {
                proptest::prop_assert!(out.wrench[i].abs() <= p.max_force.max(p.stop_damping * 1e3) + 1e-9);
            }
        }
    }
}

/// Joint-space closed loop on M = 2 I (J = 0: only the null-space posture
/// acts) against a constant friction torque c; returns the final posture
/// error and the observer's estimate.
fn posture_against_friction(observer: bool) -> (JointVector, JointVector) {
    let mut ctl = HybridController::new(HybridParams {
        momentum_observer: observer,
        null_damping: 6.0,
        ..HybridParams::default()
    });
    ctl.set_modes([AxisMode::Free; 6]);
    let q0 = JointVector::repeat(0.1);
    ctl.set_posture(q0);
    let c = JointVector::from([0.3, -0.2, 0.25, 0.1, -0.15, 0.05, 0.02]);
    let m = 2.0;
    let (mut q, mut qd) = (JointVector::zeros(), JointVector::zeros());
    let sp = setpoint(Vector3::zeros(), Vector6::zeros(), 0.0);
    let mut out = ControlOutput::default();
    for _ in 0..10_000 {
        let mut inp = input(1.0, Vector3::zeros(), Vector3::zeros(), Vector6::zeros());
        inp.mass = JointMatrix::identity() * m;
        inp.mass_inv = JointMatrix::identity() / m;
        inp.q = q;
        inp.qd = qd;
        ctl.step(&inp, &sp, &mut out);
        assert!(!out.safe_stop);
        // Semi-implicit Euler of M q̈ = τ − c.
        qd += (out.tau - c) * (1e-3 / m);
        q += qd * 1e-3;
    }
    (q0 - q, *ctl.observed_disturbance())
}

#[test]
fn the_momentum_observer_estimates_and_cancels_a_constant_friction() {
    let c = JointVector::from([0.3, -0.2, 0.25, 0.1, -0.15, 0.05, 0.02]);
    // Without it: the posture spring k_n = 5 N·m/rad is off by c / k_n.
    let (e, _) = posture_against_friction(false);
    assert!((e - c / 5.0).norm() < 1e-6, "{e}");
    // With it: r → −c (the disturbance torque), no steady-state error.
    let (e, r) = posture_against_friction(true);
    assert!((r + c).norm() < 1e-6, "{r}");
    assert!(e.norm() < 1e-6, "{e}");
}

#[test]
fn a_measured_force_beyond_the_limit_is_a_safe_stop() {
    let mut ctl = HybridController::new(HybridParams::default());
    assert!(ctl.needs_cartesian_inertia());
    let mut out = ControlOutput::default();
    let sp = setpoint(Vector3::zeros(), Vector6::zeros(), 400.0);
    let inp = input(
        2.0,
        Vector3::zeros(),
        Vector3::zeros(),
        Vector6::new(0.0, 0.0, -249.0, 0.0, 0.0, 0.0),
    );
    ctl.step(&inp, &sp, &mut out);
    assert!(!out.safe_stop);
    let inp = input(
        2.0,
        Vector3::zeros(),
        Vector3::zeros(),
        Vector6::new(0.0, 0.0, -251.0, 0.0, 0.0, 0.0),
    );
    ctl.step(&inp, &sp, &mut out);
    assert!(out.safe_stop);
    assert_eq!(out.event, Some(SafetyEvent::MeasuredForceLimit));
    // Moments too.
    let mut ctl = HybridController::new(HybridParams::default());
    let inp = input(
        2.0,
        Vector3::zeros(),
        Vector3::zeros(),
        Vector6::new(0.0, 0.0, 0.0, 81.0, 0.0, 0.0),
    );
    ctl.step(&inp, &sp, &mut out);
    assert_eq!(out.event, Some(SafetyEvent::MeasuredForceLimit));
}

/// Sections within the period: `switch_axis` into force control presets
/// the integrator from the measured force, so that the force loop's output
/// `F_d + k_p (F_d − F) + ∫` equals the measured force at the switch
/// (bumpless transfer); back to impedance it is cleared, and the other
/// axes keep their modes.
#[test]
fn switch_axis_presets_the_integrator_from_the_measured_force() {
    use taskframe_core::strategy::ControllerKind;
    let p = HybridParams::default();
    let mut ctl = HybridController::new(p.clone());
    let (fm, fd) = (-7.0, -15.0);
    let mut w = Vector6::zeros();
    w[2] = fm;
    let mut f = Vector6::zeros();
    f[2] = fd;
    let x = Vector3::new(0.0, 0.0, 0.01);
    // At rest (no damping term): the command along z is the force loop's.
    let inp = input(2.0, x, Vector3::zeros(), w);
    let sp = setpoint(x, f, 400.0);
    assert!(ctl.switch_axis(2, ControllerKind::ForceOffset, fm));
    assert_eq!(ctl.modes()[2], AxisMode::Force);
    assert_eq!(ctl.modes()[0], AxisMode::Impedance);
    let mut out = ControlOutput::default();
    ctl.step(&inp, &sp, &mut out);
    // ∫ = F_m − (F_d + k_p (F_d − F_m)) = −7 + 15 + 0.5 · 8 = 12 N, then
    // one integration step k_i (F_d − F_m) dt.
    let want = fm - (fd + p.force_kp * (fd - fm));
    let integrated = want + p.force_ki * (fd - fm) * 1e-3;
    assert!((ctl.integral()[2] - integrated).abs() < 1e-12);
    assert!(
        (out.wrench[2] - (fm + p.force_ki * (fd - fm) * 1e-3)).abs() < 1e-9,
        "{}",
        out.wrench[2]
    );
    // Back to impedance: cleared.
    assert!(ctl.switch_axis(2, ControllerKind::Position, 0.0));
    assert_eq!(ctl.integral()[2], 0.0);
    assert_eq!(ctl.modes()[2], AxisMode::Impedance);
    assert!(ctl.switch_axis(2, ControllerKind::Free, 0.0));
    assert_eq!(ctl.modes()[2], AxisMode::Free);
    assert!(!ctl.switch_axis(6, ControllerKind::Free, 0.0));
}
