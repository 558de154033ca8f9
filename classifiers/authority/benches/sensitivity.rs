//! Criterion bench `sensitivity`: the threshold ranges of issue #18 for six
//! axes (four thresholds each, three dynamics residuals and three offset
//! fits per axis) and the `s_th` range of the coupling: what the
//! sensitivity adds to a derivation ("Speed": under 1 ms).

use std::collections::BTreeMap;

use criterion::{criterion_group, criterion_main, Criterion};
use taskframe_authority::sensitivity::{axis_ranges, coupling_range, Inputs};
use taskframe_authority::{OffsetCheck, Peternel2017Params};
use taskframe_core::Axis;

fn bench(c: &mut Criterion) {
    let axes: Vec<Inputs> = (0..6)
        .map(|i| Inputs {
            f1: 0.5 + i as f64,
            f2: 0.02 * (i + 1) as f64,
            w_pos: 10.0 * i as f64,
            w_force: 4.0 + 3.0 * i as f64,
            offset: 3.0 * i as f64,
            residuals: vec![0.8, 0.1 * (i + 1) as f64, 0.5],
            fits: vec![0.4, 0.05 * i as f64, 0.7],
        })
        .collect();
    let p = Peternel2017Params {
        offset_check: OffsetCheck::Dynamics,
        ..Peternel2017Params::default()
    };
    let candidates: BTreeMap<Axis, f64> = [(Axis::Y, 0.3), (Axis::Z, 1.44)].into();
    c.bench_function("sensitivity_6_axes", |b| {
        b.iter(|| {
            let r: Vec<_> = axes
                .iter()
                .map(|x| axis_ranges(std::hint::black_box(x), &p))
                .collect();
            (r, coupling_range(&candidates, 2.0, Some(Axis::Z)))
        })
    });
}

criterion_group!(benches, bench);
criterion_main!(benches);
