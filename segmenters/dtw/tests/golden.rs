//! DTW distances and paths equal to dtaidistance 2.5.1 (C implementation)
//! on random pairs of varied lengths, with and without band, 1-D and 3-D,
//! squared and absolute cost. Golden file written by
//! `scripts/golden_dtaidistance.py` (our band radius r = dtaidistance's
//! `window = r + 1`).

use serde_json::Value;
use taskframe_segmenter_dtw::dtw::{
    distance, distance_nd, warping_path, warping_path_nd, Cost, Options, Series,
};

fn golden() -> Vec<Value> {
    let text = include_str!("data/golden_dtaidistance.json");
    let v: Value = serde_json::from_str(text).unwrap();
    assert!(v["peer"].as_str().unwrap().starts_with("dtaidistance"));
    v["cases"].as_array().unwrap().clone()
}

fn floats(v: &Value) -> Vec<f64> {
    v.as_array()
        .unwrap()
        .iter()
        .map(|x| x.as_f64().unwrap())
        .collect()
}

fn opts(c: &Value) -> Options {
    Options {
        cost: match c["cost"].as_str().unwrap() {
            "squared" => Cost::Squared,
            "absolute" => Cost::Absolute,
            other => panic!("cost {other}"),
        },
        band: c["band"].as_u64().map(|r| r as usize),
        root: c["root"].as_bool().unwrap(),
    }
}

#[test]
fn distances_equal_dtaidistance() {
    let cases = golden();
    let mut checked = 0;
    let mut banded = 0;
    for (k, c) in cases.iter().enumerate() {
        let (x, y) = (floats(&c["x"]), floats(&c["y"]));
        let dims = c["dims"].as_u64().unwrap() as usize;
        let o = opts(c);
        let want = c["distance"].as_f64().unwrap();
        let got = if dims == 1 {
            distance(&x, &y, &o).unwrap()
        } else {
            distance_nd(
                Series::new(&x, dims).unwrap(),
                Series::new(&y, dims).unwrap(),
                &o,
            )
            .unwrap()
        };
        assert!(
            (got - want).abs() <= 1e-10 * want.max(1.0),
            "case {k}: {got} vs dtaidistance {want} ({o:?}, n={}, m={})",
            x.len() / dims,
            y.len() / dims
        );
        checked += 1;
        banded += usize::from(o.band.is_some());
    }
    assert!(
        checked >= 20 && banded >= 10,
        "{checked} cases, {banded} banded"
    );
}

#[test]
fn paths_equal_dtaidistance() {
    let mut checked = 0;
    for (k, c) in golden().iter().enumerate() {
        if c["kind"] != "path" {
            continue;
        }
        let (x, y) = (floats(&c["x"]), floats(&c["y"]));
        let dims = c["dims"].as_u64().unwrap() as usize;
        let o = opts(c);
        let a = if dims == 1 {
            warping_path(&x, &y, &o).unwrap()
        } else {
            warping_path_nd(
                Series::new(&x, dims).unwrap(),
                Series::new(&y, dims).unwrap(),
                &o,
            )
            .unwrap()
        };
        let want: Vec<(usize, usize)> = c["path"]
            .as_array()
            .unwrap()
            .iter()
            .map(|p| {
                (
                    p[0].as_u64().unwrap() as usize,
                    p[1].as_u64().unwrap() as usize,
                )
            })
            .collect();
        assert_eq!(a.path, want, "case {k} ({o:?})");
        let d = c["distance"].as_f64().unwrap();
        assert!((a.distance - d).abs() <= 1e-10 * d.max(1.0), "case {k}");
        checked += 1;
    }
    assert!(checked >= 20, "{checked} path cases");
}

/// The benchmark's data (xorshift random walks, `benches/dtw.rs` and
/// `scripts/bench_dtaidistance.py`): dtaidistance's `distance_fast` printed
/// 171.313479794137 for the two 1000-sample walks.
#[test]
fn bench_data_distance_equals_dtaidistance() {
    fn walk(n: usize, mut s: u64) -> Vec<f64> {
        let mut v = 0.0;
        (0..n)
            .map(|_| {
                s ^= s << 13;
                s ^= s >> 7;
                s ^= s << 17;
                v += (s >> 11) as f64 / (1u64 << 53) as f64 - 0.5;
                v
            })
            .collect()
    }
    let d = distance(&walk(1000, 1), &walk(1000, 2), &Options::default()).unwrap();
    assert!((d - 171.313479794137).abs() < 1e-9, "{d}");
}
