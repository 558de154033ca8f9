//! A control step allocates nothing: a counting global allocator wraps the
//! system allocator for this test binary only.
//!
//! Reviewed reason for `unsafe`: `GlobalAlloc` is an unsafe trait; the
//! implementation only forwards to `std::alloc::System` and counts calls.
//! It exists in this test binary alone, never in a library.
#![allow(unsafe_code)]

use std::alloc::{GlobalAlloc, Layout, System};
use std::sync::atomic::{AtomicUsize, Ordering};

use nalgebra::{Isometry3, Matrix6, Vector6};
use taskframe_core::control::{
    ControlInput, ControlOutput, Controller, Jacobian, JointMatrix, JointVector, Setpoint,
};
use taskframe_hybrid::{AxisMode, HybridController, HybridParams};

struct Counting;
static ALLOCS: AtomicUsize = AtomicUsize::new(0);

unsafe impl GlobalAlloc for Counting {
    unsafe fn alloc(&self, layout: Layout) -> *mut u8 {
        ALLOCS.fetch_add(1, Ordering::SeqCst);
        // SAFETY: forwarded unchanged to the system allocator.
        unsafe { System.alloc(layout) }
    }
    unsafe fn dealloc(&self, ptr: *mut u8, layout: Layout) {
        // SAFETY: forwarded unchanged to the system allocator.
        unsafe { System.dealloc(ptr, layout) }
    }
}

#[global_allocator]
static GLOBAL: Counting = Counting;

#[test]
fn a_control_step_does_not_allocate() {
    let mut ctl = HybridController::new(HybridParams {
        momentum_observer: true,
        ..HybridParams::default()
    });
    let mut modes = [AxisMode::Impedance; 6];
    modes[2] = AxisMode::Force;
    modes[1] = AxisMode::Free;
    ctl.set_modes(modes);
    let inp = ControlInput {
        t: 0.0,
        dt: 1e-3,
        pose: Isometry3::identity(),
        twist: Vector6::repeat(0.01),
        wrench: Vector6::new(0.0, 0.0, -10.0, 0.0, 0.0, 0.0),
        lambda: Matrix6::identity() * 3.0,
        jacobian: Jacobian::from_fn(|i, j| if i == j { 1.0 } else { 0.1 }),
        mass: JointMatrix::identity(),
        mass_inv: JointMatrix::identity(),
        q: JointVector::zeros(),
        qd: JointVector::zeros(),
    };
    let mut sp = Setpoint {
        pose: Isometry3::translation(0.01, 0.0, 0.0),
        twist: Vector6::zeros(),
        accel: Vector6::zeros(),
        wrench: Vector6::new(0.0, 0.0, -20.0, 0.0, 0.0, 0.0),
        stiffness: Vector6::repeat(400.0),
    };
    let mut out = ControlOutput::default();
    ctl.step(&inp, &sp, &mut out); // warm-up
    let before = ALLOCS.load(Ordering::SeqCst);
    for k in 0..1000 {
        sp.stiffness[0] = 400.0 + k as f64; // forces a new double diagonalisation
        ctl.step(&inp, &sp, &mut out);
    }
    assert_eq!(ALLOCS.load(Ordering::SeqCst) - before, 0);
}
