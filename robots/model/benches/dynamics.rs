//! Criterion bench: RNEA + CRBA + Jacobian + Lambda for the 7-joint LWR 4+ (`Chain7`,
//! allocation-free). Run: `cargo bench -p taskframe-robot-model --bench dynamics`.

use std::hint::black_box;
use std::time::Duration;

use criterion::{criterion_group, criterion_main, Criterion};
use nalgebra::{Matrix6, SMatrix, SVector};
use taskframe_robot_model::{
    cartesian_inertia, lwr4plus, Chain7, DynamicsState, LambdaDamping, RigidBodyTerms,
};

fn bench(c: &mut Criterion) {
    let mut chain: Chain7 = lwr4plus().fixed().unwrap();
    let q = SVector::<f64, 7>::from_column_slice(&[0.4, -0.7, 0.3, 1.4, -0.6, 0.9, 0.2]);
    let qd = SVector::<f64, 7>::from_column_slice(&[0.5, -0.2, 0.9, -1.0, 0.3, 0.8, -0.4]);
    let qdd = SVector::<f64, 7>::from_column_slice(&[1.0, -2.0, 0.5, 0.3, -1.1, 2.2, 0.9]);
    let mut tau = SVector::<f64, 7>::zeros();
    let mut m = SMatrix::<f64, 7, 7>::zeros();
    let mut j = SMatrix::<f64, 6, 7>::zeros();
    let mut lam = Matrix6::<f64>::zeros();
    let damping = LambdaDamping::default();
    let mut g = c.benchmark_group("lwr4plus_chain7");
    g.measurement_time(Duration::from_secs(2))
        .warm_up_time(Duration::from_millis(500))
        .sample_size(50);
    g.bench_function("rnea", |b| {
        b.iter(|| chain.rnea(black_box(&q), black_box(&qd), black_box(&qdd), &mut tau))
    });
    g.bench_function("crba", |b| {
        b.iter(|| chain.mass_matrix(black_box(&q), &mut m))
    });
    g.bench_function("jacobian", |b| {
        b.iter(|| chain.jacobian(black_box(&q), &mut j))
    });
    chain.mass_matrix(&q, &mut m);
    chain.jacobian(&q, &mut j);
    g.bench_function("lambda_from_m_j", |b| {
        b.iter(|| cartesian_inertia(black_box(&m), black_box(&j), &damping, &mut lam).unwrap())
    });
    // At the stretched (singular) pose the damped eigen-decomposition path runs.
    let mut ms = SMatrix::<f64, 7, 7>::zeros();
    let mut js = SMatrix::<f64, 6, 7>::zeros();
    chain.mass_matrix(&SVector::zeros(), &mut ms);
    chain.jacobian(&SVector::zeros(), &mut js);
    g.bench_function("lambda_from_m_j_singular", |b| {
        b.iter(|| cartesian_inertia(black_box(&ms), black_box(&js), &damping, &mut lam).unwrap())
    });
    g.bench_function("rnea+crba+jacobian+lambda", |b| {
        b.iter(|| {
            chain.rnea(black_box(&q), black_box(&qd), black_box(&qdd), &mut tau);
            chain.mass_matrix(black_box(&q), &mut m);
            chain.jacobian(black_box(&q), &mut j);
            cartesian_inertia(&m, &j, &damping, &mut lam).unwrap();
        })
    });
    // The same four from one set of frame updates, Lambda from that M's Cholesky factor.
    let mut terms = RigidBodyTerms::<7>::default();
    g.bench_function("rnea+crba+jacobian+lambda_one_pass", |b| {
        b.iter(|| {
            chain
                .rnea_crba_jacobian_lambda(
                    black_box(&q),
                    black_box(&qd),
                    black_box(&qdd),
                    &mut terms,
                )
                .unwrap()
        })
    });
    let mut st = DynamicsState::<7>::default();
    g.bench_function("dynamics_one_pass", |b| {
        b.iter(|| {
            chain
                .dynamics(black_box(&q), black_box(&qd), &mut st)
                .unwrap()
        })
    });
    g.finish();
}

criterion_group!(benches, bench);
criterion_main!(benches);
