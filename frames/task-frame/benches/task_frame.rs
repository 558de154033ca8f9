//! The task-frame stage on 10 minutes of demonstration: 2 trials × 5 min
//! of wiping (motion and force 100 Hz, the set of the `analyze` benchmark
//! in docs/performance.md), recorded on tilted surfaces with the tool
//! orientation. Target: under 5 ms.
//! `cargo bench -p taskframe-task-frame --bench task_frame`
use criterion::{criterion_group, criterion_main, BatchSize, Criterion};
use taskframe_core::plugin::TaskFrame;
use taskframe_data_simulated::realism::RealismParams;
use taskframe_data_simulated::{simulate, SimParams, Task};
use taskframe_task_frame::{Estimate, Given, GivenParams, OrientationMode};

fn bench(c: &mut Criterion) {
    let p = SimParams {
        task: Task::Wiping,
        trials: 2,
        repetitions: 375,
        force_rate_hz: 100.0,
        emg: false,
        realism: Some(RealismParams {
            tilt_deg: vec![20.0, 45.0],
            tilt_azimuth_deg: vec![30.0, 200.0],
            tool_tilt_deg: 10.0,
            tool_wobble_deg: 3.0,
            ..RealismParams::default()
        }),
        ..SimParams::default()
    };
    let trials = simulate(&p);
    let d = trials[0].motion.t.last().unwrap();
    assert!((290.0..330.0).contains(d), "{d} s");
    let mut g = c.benchmark_group("task_frame_10_min");
    g.sample_size(20);
    let est = Estimate::default();
    g.bench_function("estimate", |b| {
        b.iter_batched_ref(
            || trials.clone(),
            |t| est.apply(t).unwrap(),
            BatchSize::LargeInput,
        )
    });
    // The set of the `analyze` benchmark has no orientation columns.
    let mut plain = trials.clone();
    for t in &mut plain {
        t.motion.names.truncate(3);
        t.motion.columns.truncate(3);
    }
    g.bench_function("estimate_position_only", |b| {
        b.iter_batched_ref(
            || plain.clone(),
            |t| est.apply(t).unwrap(),
            BatchSize::LargeInput,
        )
    });
    let given = Given {
        params: GivenParams {
            orientation: OrientationMode::Relative,
        },
    };
    g.bench_function("given_relative", |b| {
        b.iter_batched_ref(
            || trials.clone(),
            |t| given.apply(t).unwrap(),
            BatchSize::LargeInput,
        )
    });
    g.finish();
}

criterion_group!(benches, bench);
criterion_main!(benches);
