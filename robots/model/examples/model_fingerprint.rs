//! Prints every output of the fixed-size LWR 4+ model (`Chain7`: M, RNEA τ,
//! the bias C q̇ + g, J, pose, Λ by each of its four routes, `dynamics()`)
//! at `n` pseudo-random states (argument, default 2000; a fixed LCG, so
//! every build sees the same states), one line per output with each number
//! in Rust's exact round-trip form. Two builds' outputs compared line by
//! line give the largest deviation of one against the other (issue #21:
//! reordered floating-point work must be reported).
//!
//! `cargo run --release -p taskframe-robot-model --example model_fingerprint -- 2000 > out.txt`

use nalgebra::{Matrix6, SMatrix, SVector};
use taskframe_robot_model::{
    cartesian_inertia, cartesian_inertia_fast, lwr4plus, Chain7, DynamicsState, LambdaDamping,
    RigidBodyTerms,
};

/// Uniform in [lo, hi) from a 64-bit LCG (Knuth's MMIX constants).
fn next(state: &mut u64, lo: f64, hi: f64) -> f64 {
    *state = state
        .wrapping_mul(6364136223846793005)
        .wrapping_add(1442695040888963407);
    lo + (hi - lo) * ((*state >> 11) as f64 / (1u64 << 53) as f64)
}

fn line(name: &str, k: usize, v: &[f64]) {
    let mut s = format!("{name} {k}");
    for x in v {
        s.push_str(&format!(" {x:?}"));
    }
    println!("{s}");
}

fn main() {
    let n: usize = std::env::args()
        .nth(1)
        .and_then(|s| s.parse().ok())
        .unwrap_or(2000);
    let model = lwr4plus();
    let mut chain: Chain7 = model.fixed().expect("7 joints");
    let damping = LambdaDamping::default();
    let mut st = 0x2112_u64;
    let mut tau = SVector::<f64, 7>::zeros();
    let mut bias = SVector::<f64, 7>::zeros();
    let mut m = SMatrix::<f64, 7, 7>::zeros();
    let mut m1 = SMatrix::<f64, 7, 7>::zeros();
    let mut j = SMatrix::<f64, 6, 7>::zeros();
    let mut j1 = SMatrix::<f64, 6, 7>::zeros();
    let mut lam = Matrix6::<f64>::zeros();
    let mut terms = RigidBodyTerms::<7>::default();
    let mut dynst = DynamicsState::<7>::default();
    for k in 0..n {
        let q = SVector::<f64, 7>::from_fn(|_, _| next(&mut st, -2.9, 2.9));
        let qd = SVector::<f64, 7>::from_fn(|_, _| next(&mut st, -2.0, 2.0));
        let qdd = SVector::<f64, 7>::from_fn(|_, _| next(&mut st, -5.0, 5.0));
        chain.rnea(&q, &qd, &qdd, &mut tau);
        line("rnea", k, tau.as_slice());
        chain.mass_matrix(&q, &mut m);
        line("crba", k, m.as_slice());
        let pose = chain.jacobian(&q, &mut j);
        line("jacobian", k, j.as_slice());
        line(
            "pose",
            k,
            &[
                pose.translation.x,
                pose.translation.y,
                pose.translation.z,
                pose.rotation.i,
                pose.rotation.j,
                pose.rotation.k,
                pose.rotation.w,
            ],
        );
        let ok = cartesian_inertia(&m, &j, &damping, &mut lam).is_ok();
        line("lambda", k, if ok { lam.as_slice() } else { &[] });
        line("lambda_fast", k, cartesian_inertia_fast(&m, &j).as_slice());
        chain.rnea_crba_jacobian(&q, &qd, None, &mut bias, &mut m1, &mut j1);
        line("one_pass_bias", k, bias.as_slice());
        line("one_pass_m", k, m1.as_slice());
        line("one_pass_j", k, j1.as_slice());
        let ok = chain
            .rnea_crba_jacobian_lambda(&q, &qd, &qdd, &mut terms)
            .is_ok();
        line("one_pass_tau", k, terms.tau.as_slice());
        line(
            "one_pass_lambda",
            k,
            if ok { terms.lambda.as_slice() } else { &[] },
        );
        // The general (allocating) model: the same kernels through slices.
        let (qs, qds, qdds) = (q.as_slice(), qd.as_slice(), qdd.as_slice());
        let dm = model.mass_matrix(qs).expect("7 joints");
        line("model_m", k, dm.as_slice());
        let dt = model.rnea(qs, qds, qdds).expect("7 joints");
        line("model_rnea", k, dt.as_slice());
        let dj = model.jacobian(qs).expect("7 joints");
        line("model_j", k, dj.as_slice());
        match model.cartesian_inertia(qs, &damping) {
            Ok(l) => line("model_lambda", k, l.as_slice()),
            Err(_) => line("model_lambda", k, &[]),
        }
        let ok = chain.dynamics(&q, &qd, &mut dynst).is_ok();
        line("dynamics_g", k, dynst.gravity.as_slice());
        line("dynamics_c", k, dynst.coriolis.as_slice());
        line("dynamics_jdot_qd", k, dynst.jacobian_dot_qd.as_slice());
        line(
            "dynamics_lambda",
            k,
            if ok { dynst.lambda.as_slice() } else { &[] },
        );
    }
}
