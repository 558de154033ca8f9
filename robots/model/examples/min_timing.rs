//! Best-of-batches timing of the Chain7 kernels, robust to a loaded machine (the
//! criterion bench `benches/dynamics.rs` reports means). Run:
//! `cargo run --release -p taskframe-robot-model --example min_timing`.
use nalgebra::{Matrix6, SMatrix, SVector};
use std::hint::black_box;
use std::time::Instant;
use taskframe_robot_model::*;
/// Prints the best per-call time over 200 batches of 1000 calls.
fn minb<F: FnMut()>(name: &str, mut f: F) {
    let mut best = f64::INFINITY;
    for _ in 0..200 {
        let t = Instant::now();
        for _ in 0..1000 {
            f();
        }
        best = best.min(t.elapsed().as_secs_f64() / 1000.0);
    }
    println!(
        "{name:30} {:8.1} ns (min of 200 batches of 1000)",
        best * 1e9
    );
}
fn main() {
    let mut chain: Chain7 = lwr4plus().fixed().unwrap();
    let q = SVector::<f64, 7>::from_column_slice(&[0.4, -0.7, 0.3, 1.4, -0.6, 0.9, 0.2]);
    let qd = SVector::<f64, 7>::from_column_slice(&[0.5, -0.2, 0.9, -1.0, 0.3, 0.8, -0.4]);
    let qdd = SVector::<f64, 7>::from_column_slice(&[1.0, -2.0, 0.5, 0.3, -1.1, 2.2, 0.9]);
    let mut tau = SVector::<f64, 7>::zeros();
    let mut m = SMatrix::<f64, 7, 7>::zeros();
    let mut j = SMatrix::<f64, 6, 7>::zeros();
    let mut lam = Matrix6::<f64>::zeros();
    let d = LambdaDamping::default();
    minb("rnea", || {
        chain.rnea(black_box(&q), black_box(&qd), black_box(&qdd), &mut tau)
    });
    minb("crba", || chain.mass_matrix(black_box(&q), &mut m));
    minb("jacobian", || {
        chain.jacobian(black_box(&q), &mut j);
    });
    minb("lambda", || {
        cartesian_inertia(black_box(&m), black_box(&j), &d, &mut lam).unwrap()
    });
    let (mut ms, mut js) = (SMatrix::<f64, 7, 7>::zeros(), SMatrix::<f64, 6, 7>::zeros());
    chain.mass_matrix(&SVector::zeros(), &mut ms);
    chain.jacobian(&SVector::zeros(), &mut js);
    minb("lambda at singular pose", || {
        cartesian_inertia(black_box(&ms), black_box(&js), &d, &mut lam).unwrap()
    });
    minb("all four", || {
        chain.rnea(black_box(&q), black_box(&qd), black_box(&qdd), &mut tau);
        chain.mass_matrix(black_box(&q), &mut m);
        chain.jacobian(black_box(&q), &mut j);
        cartesian_inertia(&m, &j, &d, &mut lam).unwrap();
    });
    minb("rnea+crba+jacobian one pass", || {
        chain.rnea_crba_jacobian(
            black_box(&q),
            black_box(&qd),
            Some(black_box(&qdd)),
            &mut tau,
            &mut m,
            &mut j,
        );
    });
    let mut terms = RigidBodyTerms::<7>::default();
    minb("all four, one pass", || {
        chain
            .rnea_crba_jacobian_lambda(black_box(&q), black_box(&qd), black_box(&qdd), &mut terms)
            .unwrap()
    });
    let mut st = DynamicsState::<7>::default();
    minb("dynamics one pass", || {
        chain
            .dynamics(black_box(&q), black_box(&qd), &mut st)
            .unwrap()
    });
}
