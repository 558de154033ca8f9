//! Speed of the `dmp` primitive (docs/perf/dmp.md): 3-D, 50 basis
//! functions, 1000 samples — fit plus full rollout, and one control step.
//!
//! `cargo bench -p taskframe-dmp --bench dmp`

use std::hint::black_box;
use std::time::Duration;

use criterion::{criterion_group, criterion_main, Criterion};
use taskframe_core::primitive::{Demonstration, Primitive, PrimitiveRunner};
use taskframe_dmp::{Convention, DiscreteRunner, Dmp, DmpParams, DmpState, Kind};

#[path = "../tests/demos/mod.rs"]
mod demos;
use demos::{discrete_demo, rhythmic_demo, N, TAU};

fn fit_and_rollout(dmp: &Dmp, values: &[f64]) -> f64 {
    let demo = Demonstration {
        variable: "xyz",
        values,
        dims: 3,
        duration_s: TAU,
    };
    let fitted = dmp.fit(&demo).unwrap();
    let mut r = dmp.runner(&fitted).unwrap();
    let dt = TAU / (N - 1) as f64;
    let (mut y, mut yd, mut ydd) = ([0.0; 3], [0.0; 3], [0.0; 3]);
    let mut acc = 0.0;
    for _ in 0..N - 1 {
        r.step(dt, &mut y, &mut yd, &mut ydd).unwrap();
        acc += y[0];
    }
    acc
}

fn params(kind: Kind, convention: Convention) -> Dmp {
    Dmp::new(DmpParams {
        kind,
        convention,
        ..DmpParams::default()
    })
    .unwrap()
}

fn bench(c: &mut Criterion) {
    let disc = discrete_demo();
    let rhy = rhythmic_demo();
    let cases = [
        ("discrete", Kind::Discrete, Convention::Taskframe, &disc),
        ("rhythmic", Kind::Rhythmic, Convention::Taskframe, &rhy),
        (
            "discrete_mp_mode",
            Kind::Discrete,
            Convention::MovementPrimitives,
            &disc,
        ),
    ];
    let mut g = c.benchmark_group("fit_plus_rollout_3d_k50_n1000");
    g.measurement_time(Duration::from_secs(3))
        .sample_size(30)
        .warm_up_time(Duration::from_millis(500));
    for (name, kind, conv, data) in &cases {
        let dmp = params(*kind, *conv);
        g.bench_function(*name, |b| b.iter(|| fit_and_rollout(&dmp, black_box(data))));
    }
    // The typed path (no FittedPrimitive / JSON value in between).
    let dmp = params(Kind::Discrete, Convention::Taskframe);
    g.bench_function("discrete_typed", |b| {
        b.iter(|| {
            let demo = Demonstration {
                variable: "xyz",
                values: black_box(&disc),
                dims: 3,
                duration_s: TAU,
            };
            let DmpState::Discrete(st) = dmp.fit_state(&demo).unwrap() else {
                unreachable!()
            };
            let mut r = DiscreteRunner::new(&st).unwrap();
            let (mut y, mut yd, mut ydd) = ([0.0; 3], [0.0; 3], [0.0; 3]);
            for _ in 0..N - 1 {
                r.step(TAU / (N - 1) as f64, &mut y, &mut yd, &mut ydd)
                    .unwrap();
            }
            y[0]
        })
    });
    g.finish();

    // The parts: typed fit only, fit through the serialised FittedPrimitive,
    // and the rollout only.
    let mut g = c.benchmark_group("parts_3d_k50_n1000");
    g.measurement_time(Duration::from_secs(2))
        .sample_size(30)
        .warm_up_time(Duration::from_millis(300));
    for (name, kind, conv, data) in &cases {
        let dmp = params(*kind, *conv);
        let demo = Demonstration {
            variable: "xyz",
            values: data,
            dims: 3,
            duration_s: TAU,
        };
        g.bench_function(format!("{name}_fit_state"), |b| {
            b.iter(|| dmp.fit_state(black_box(&demo)).unwrap())
        });
        g.bench_function(format!("{name}_fit_and_runner"), |b| {
            b.iter(|| dmp.runner(&dmp.fit(black_box(&demo)).unwrap()).unwrap())
        });
        let fitted = dmp.fit(&demo).unwrap();
        g.bench_function(format!("{name}_rollout_999_steps"), |b| {
            b.iter(|| {
                let mut r = dmp.runner(&fitted).unwrap();
                let (mut y, mut yd, mut ydd) = ([0.0; 3], [0.0; 3], [0.0; 3]);
                for _ in 0..N - 1 {
                    r.step(TAU / (N - 1) as f64, &mut y, &mut yd, &mut ydd)
                        .unwrap();
                }
                y[0]
            })
        });
    }
    g.finish();

    let mut g = c.benchmark_group("step");
    g.measurement_time(Duration::from_secs(2))
        .warm_up_time(Duration::from_millis(300));
    for (name, kind, conv, data) in &cases {
        let dmp = params(*kind, *conv);
        let fitted = dmp
            .fit(&Demonstration {
                variable: "xyz",
                values: data,
                dims: 3,
                duration_s: TAU,
            })
            .unwrap();
        for dims in [3usize, 1] {
            let mut r: Box<dyn PrimitiveRunner> = if dims == 3 {
                dmp.runner(&fitted).unwrap()
            } else {
                // One axis of a strategy: a 1-D primitive.
                let one: Vec<f64> = data.iter().step_by(3).copied().collect();
                let f = dmp
                    .fit(&Demonstration {
                        variable: "x",
                        values: &one,
                        dims: 1,
                        duration_s: TAU,
                    })
                    .unwrap();
                dmp.runner(&f).unwrap()
            };
            let (mut y, mut yd, mut ydd) = ([0.0; 3], [0.0; 3], [0.0; 3]);
            let mut i = 0usize;
            g.bench_function(format!("{name}_{dims}d"), |b| {
                b.iter(|| {
                    // Restart every 3000 steps so the phase stays in the
                    // movement (a discrete DMP after its end is cheaper).
                    i += 1;
                    if i.is_multiple_of(3000) {
                        r.reset(&fitted.start[..dims]).unwrap();
                    }
                    r.step(
                        black_box(0.001),
                        &mut y[..dims],
                        &mut yd[..dims],
                        &mut ydd[..dims],
                    )
                    .unwrap();
                    y[0]
                })
            });
        }
    }
    g.finish();
}

criterion_group!(benches, bench);
criterion_main!(benches);
