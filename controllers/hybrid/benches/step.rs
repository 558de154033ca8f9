//! One control step of `hybrid-force-impedance` on a 7-joint input (wiping
//! modes: x, y impedance, z force), with and without the momentum
//! observer; the stiffness changes every step in the `new K` variant so
//! that the double diagonalisation is recomputed each time (the worst case).
//!
//! `cargo bench -p taskframe-hybrid --bench step`

use criterion::{criterion_group, criterion_main, Criterion};
use nalgebra::{Isometry3, Matrix6, Vector6};
use std::hint::black_box;
use taskframe_core::control::{
    ControlInput, ControlOutput, Controller, Jacobian, JointMatrix, JointVector, Setpoint,
};
use taskframe_hybrid::{AxisMode, HybridController, HybridParams};

fn input() -> ControlInput {
    let m = JointMatrix::from_fn(|i, j| if i == j { 1.0 + 0.2 * i as f64 } else { 0.05 });
    let j = Jacobian::from_fn(|i, k| {
        ((i * 3 + k * 5) % 7) as f64 * 0.1 - 0.25 + if i == k { 1.0 } else { 0.0 }
    });
    let m_inv = m.try_inverse().unwrap();
    let lambda: Matrix6<f64> = (j * m_inv * j.transpose()).try_inverse().unwrap();
    ControlInput {
        t: 0.0,
        dt: 1e-3,
        pose: Isometry3::translation(0.01, 0.0, 0.0),
        twist: Vector6::repeat(0.01),
        wrench: Vector6::new(0.5, 0.2, -16.0, 0.0, 0.0, 0.0),
        lambda: (lambda + lambda.transpose()) * 0.5,
        jacobian: j,
        mass: m,
        mass_inv: m_inv,
        q: JointVector::repeat(0.1),
        qd: JointVector::repeat(0.05),
    }
}

fn controller(observer: bool) -> HybridController {
    let mut ctl = HybridController::new(HybridParams {
        momentum_observer: observer,
        ..HybridParams::default()
    });
    let mut modes = [AxisMode::Impedance; 6];
    modes[2] = AxisMode::Force;
    ctl.set_modes(modes);
    ctl
}

fn bench(c: &mut Criterion) {
    let inp = input();
    let mut sp = Setpoint {
        pose: Isometry3::translation(0.012, 0.001, 0.0),
        twist: Vector6::zeros(),
        accel: Vector6::zeros(),
        wrench: Vector6::new(0.0, 0.0, -16.6, 0.0, 0.0, 0.0),
        stiffness: Vector6::new(1065.0, 1065.0, 400.0, 200.0, 200.0, 200.0),
    };
    let mut out = ControlOutput::default();
    for observer in [false, true] {
        let name = if observer { "observer" } else { "no observer" };
        let mut ctl = controller(observer);
        c.bench_function(&format!("hybrid step, {name}, same K"), |b| {
            b.iter(|| ctl.step(black_box(&inp), black_box(&sp), &mut out))
        });
        let mut ctl = controller(observer);
        let mut k = 0u32;
        c.bench_function(&format!("hybrid step, {name}, new K"), |b| {
            b.iter(|| {
                k = k.wrapping_add(1);
                sp.stiffness[0] = 1065.0 + (k % 100) as f64;
                ctl.step(black_box(&inp), black_box(&sp), &mut out)
            })
        });
    }
}

criterion_group!(benches, bench);
criterion_main!(benches);
