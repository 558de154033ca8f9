//! Simulating 10 minutes of demonstration (motion 100 Hz, force 500 Hz,
//! 8 EMG channels at 1 kHz; 1 kHz internal integration) per task.
//! Target: under 0.5 s. `cargo bench -p taskframe-data-simulated --bench simulate`
use criterion::{criterion_group, criterion_main, Criterion};
use taskframe_data_simulated::{simulate, SimParams, Task};

fn ten_minutes(task: Task) -> SimParams {
    // Mean repetition lengths: wiping 0.8 s, sawing 1.1 s, drilling 3.5 s.
    let reps = match task {
        Task::Wiping => 750,
        Task::Sawing => 545,
        Task::Drilling => 171,
        // One-way strokes: contour 3.7 s, scrape 2.3 s per repetition.
        Task::Contour => 162,
        Task::Scrape => 261,
        // Lift-wiping strokes of 1.2 s.
        Task::LiftWiping => 500,
    };
    SimParams {
        task,
        trials: 1,
        repetitions: reps,
        ..SimParams::default()
    }
}

fn bench(c: &mut Criterion) {
    let mut g = c.benchmark_group("simulate_10_min");
    g.sample_size(10);
    g.measurement_time(std::time::Duration::from_secs(8));
    for task in [Task::Wiping, Task::Sawing, Task::Drilling] {
        let p = ten_minutes(task);
        let t = simulate(&p);
        let d = t[0].motion.t.last().unwrap();
        assert!((590.0..640.0).contains(d), "{task:?}: {d} s");
        g.bench_function(task.name(), |b| {
            b.iter(|| simulate(std::hint::black_box(&p)))
        });
    }
    g.finish();
}

criterion_group!(benches, bench);
criterion_main!(benches);
