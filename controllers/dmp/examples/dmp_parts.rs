//! The bench demonstrations of `benches/dmp.rs` (3-D, K = 50, N = 1000),
//! for comparing two builds of this crate (docs/perf/dmp.md, "Issue 21").
//!
//! - `cargo run --release -p taskframe-dmp --example dmp_parts -- dump`:
//!   the fitted weights and the 999-step rollout (y, ẏ, ÿ) of the discrete
//!   and the rhythmic case, one JSON object per line, every float exact
//!   (shortest round-trip form).
//! - `... -- time [discrete | rhythmic | mp]`: medians and minima over
//!   1000 runs of the parts of the fit + rollout through the plugin API, µs
//!   (discrete with `kind = "auto"`, as `taskframe-side-by-side dmp`;
//!   rhythmic; discrete in the movement_primitives convention).

use std::hint::black_box;
use std::time::Instant;

use taskframe_core::primitive::{Demonstration, Primitive};
use taskframe_dmp::{Dmp, DmpParams, DmpState, Kind};

#[path = "../tests/demos/mod.rs"]
mod demos;
use demos::{discrete_demo, rhythmic_demo, N, TAU};

fn demo(values: &[f64]) -> Demonstration<'_> {
    Demonstration {
        variable: "xyz",
        values,
        dims: 3,
        duration_s: TAU,
    }
}

fn dmp(kind: Kind) -> Dmp {
    Dmp::new(DmpParams {
        kind,
        ..DmpParams::default()
    })
    .unwrap()
}

fn dump() {
    for (name, kind, values) in [
        ("discrete", Kind::Discrete, discrete_demo()),
        ("rhythmic", Kind::Rhythmic, rhythmic_demo()),
    ] {
        let dmp = dmp(kind);
        let fitted = dmp.fit(&demo(&values)).unwrap();
        let weights = match taskframe_dmp::state_of(&fitted).unwrap() {
            DmpState::Discrete(s) => s.weights,
            DmpState::Rhythmic(s) => s.weights,
        };
        let mut r = dmp.runner(&fitted).unwrap();
        let dt = TAU / (N - 1) as f64;
        let (mut y, mut yd, mut ydd) = ([0.0; 3], [0.0; 3], [0.0; 3]);
        let mut out = Vec::with_capacity(N - 1);
        for _ in 0..N - 1 {
            r.step(dt, &mut y, &mut yd, &mut ydd).unwrap();
            out.push([y, yd, ydd]);
        }
        let line = serde_json::json!({ "case": name, "weights": weights, "rollout": out });
        println!("{line}");
    }
}

/// `(median, minimum)`.
fn median(mut v: Vec<f64>) -> (f64, f64) {
    v.sort_by(f64::total_cmp);
    (v[v.len() / 2], v[0])
}

fn time(case: &str) {
    let (values, dmp) = match case {
        "rhythmic" => (rhythmic_demo(), dmp(Kind::Rhythmic)),
        "mp" => (
            discrete_demo(),
            Dmp::new(DmpParams {
                kind: Kind::Discrete,
                convention: taskframe_dmp::Convention::MovementPrimitives,
                ..DmpParams::default()
            })
            .unwrap(),
        ),
        _ => (discrete_demo(), dmp(Kind::Auto)),
    };
    let dt = TAU / (N - 1) as f64;
    let fitted = dmp.fit(&demo(&values)).unwrap();
    let mut parts: [Vec<f64>; 5] = Default::default();
    for _ in 0..1000 {
        let t0 = Instant::now();
        let st = dmp.fit_state(black_box(&demo(&values))).unwrap();
        let t1 = Instant::now();
        let f = dmp.fit(black_box(&demo(&values))).unwrap();
        let t2 = Instant::now();
        let mut r = dmp.runner(black_box(&fitted)).unwrap();
        let t3 = Instant::now();
        let (mut y, mut yd, mut ydd) = ([0.0; 3], [0.0; 3], [0.0; 3]);
        for _ in 0..N - 1 {
            r.step(dt, &mut y, &mut yd, &mut ydd).unwrap();
        }
        let t4 = Instant::now();
        let mut r = dmp.runner(black_box(&f)).unwrap();
        for _ in 0..N - 1 {
            r.step(dt, &mut y, &mut yd, &mut ydd).unwrap();
        }
        let t5 = Instant::now();
        black_box((st, y));
        let us = |a: Instant, b: Instant| 1e6 * (b - a).as_secs_f64();
        // The last part is what `taskframe-side-by-side dmp` times: fit,
        // runner from the fitted primitive, 999 steps.
        let all = [
            us(t0, t1),
            us(t1, t2),
            us(t2, t3),
            us(t3, t4),
            us(t1, t2) + us(t4, t5),
        ];
        for (p, v) in parts.iter_mut().zip(all) {
            p.push(v);
        }
    }
    let names = [
        "fit_state",
        "fit (plugin)",
        "runner",
        "999 steps",
        "fit + runner + steps",
    ];
    let line: Vec<String> = names
        .iter()
        .zip(parts.map(median))
        .map(|(n, (med, min))| format!("{n} {med:.2} (min {min:.2})"))
        .collect();
    println!("{} µs", line.join(" | "));
}

fn main() {
    match std::env::args().nth(1).as_deref() {
        Some("dump") => dump(),
        Some("time") => time(std::env::args().nth(2).as_deref().unwrap_or("discrete")),
        _ => eprintln!("usage: dmp_parts dump | time [discrete | rhythmic | mp]"),
    }
}
