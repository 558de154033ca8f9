//! Every instruction-set level the CPU has (`simd::Level::available`) gives
//! bit-identical DTW distances and paths: the golden dtaidistance cases,
//! the benchmark's 1000 × 1000 walks, and random pairs of varied lengths,
//! channels, bands and costs. On a CPU without AVX2 or AVX-512 only the
//! baseline runs here; the levels it lacks fall back (tested too).

use serde_json::Value;
use taskframe_segmenter_dtw::dtw::{distance_nd_at, warping_path_nd_at, Cost, Options, Series};
use taskframe_segmenter_dtw::simd::Level;

fn xorshift(s: &mut u64) -> f64 {
    *s ^= *s << 13;
    *s ^= *s >> 7;
    *s ^= *s << 17;
    (*s >> 11) as f64 / (1u64 << 53) as f64 - 0.5
}

/// Distance and path on every available level equal the baseline's, bit
/// for bit; returns the baseline distance.
fn same_on_all_levels(x: &[f64], y: &[f64], dims: usize, o: &Options) -> f64 {
    let xs = Series::new(x, dims).unwrap();
    let ys = Series::new(y, dims).unwrap();
    let d0 = distance_nd_at(Level::Baseline, xs, ys, o).unwrap();
    let a0 = warping_path_nd_at(Level::Baseline, xs, ys, o).unwrap();
    assert_eq!(d0.to_bits(), a0.distance.to_bits());
    for level in Level::available() {
        let d = distance_nd_at(level, xs, ys, o).unwrap();
        assert_eq!(
            d.to_bits(),
            d0.to_bits(),
            "{level:?} distance {d} vs {d0} ({o:?})"
        );
        let a = warping_path_nd_at(level, xs, ys, o).unwrap();
        assert_eq!(
            a.distance.to_bits(),
            d0.to_bits(),
            "{level:?} path distance"
        );
        assert_eq!(a.path, a0.path, "{level:?} path ({o:?})");
    }
    d0
}

#[test]
fn levels_detected_in_order() {
    let v = Level::available();
    assert_eq!(v[0], Level::Baseline);
    assert!(v.contains(&Level::best()));
    assert_eq!(*v.last().unwrap(), Level::best());
    // A CPU with AVX-512 (as x86-64-v4 requires) has AVX2 too.
    if v.contains(&Level::Avx512) {
        assert!(v.contains(&Level::Avx2));
    }
    #[cfg(target_arch = "x86_64")]
    assert_eq!(
        v.contains(&Level::Avx2),
        std::arch::is_x86_feature_detected!("avx2") && std::arch::is_x86_feature_detected!("fma")
    );
}

#[test]
fn random_pairs_bit_identical_on_every_level() {
    let mut s = 0x2545F4914F6CDD1Du64;
    for case in 0..120usize {
        let dims = 1 + case % 3;
        // Lengths around the vector widths and their remainders.
        let n = 1 + (case * 13) % 70;
        let m = 1 + (case * 29) % 90;
        let x: Vec<f64> = (0..n * dims).map(|_| xorshift(&mut s)).collect();
        let y: Vec<f64> = (0..m * dims).map(|_| xorshift(&mut s)).collect();
        let o = Options {
            cost: if case % 3 == 0 {
                Cost::Absolute
            } else {
                Cost::Squared
            },
            band: match case % 4 {
                0 => None,
                1 => Some(0),
                2 => Some(3),
                _ => Some(case % 17),
            },
            root: case % 2 == 0,
        };
        same_on_all_levels(&x, &y, dims, &o);
    }
}

#[test]
fn bench_walks_bit_identical_on_every_level() {
    fn walk(n: usize, mut s: u64) -> Vec<f64> {
        let mut v = 0.0;
        (0..n)
            .map(|_| {
                v += xorshift(&mut s);
                v
            })
            .collect()
    }
    let (x, y) = (walk(1000, 1), walk(1000, 2));
    let d = same_on_all_levels(&x, &y, 1, &Options::default());
    // dtaidistance's distance_fast on the same walks (tests/golden.rs).
    assert!((d - 171.313479794137).abs() < 1e-9, "{d}");
    same_on_all_levels(&x[..777], &y, 1, &Options::default().with_band(40));
}

#[test]
fn golden_cases_bit_identical_on_every_level() {
    let v: Value = serde_json::from_str(include_str!("data/golden_dtaidistance.json")).unwrap();
    let mut n = 0;
    for c in v["cases"].as_array().unwrap() {
        let f = |k: &str| -> Vec<f64> {
            c[k].as_array()
                .unwrap()
                .iter()
                .map(|x| x.as_f64().unwrap())
                .collect()
        };
        let o = Options {
            cost: if c["cost"] == "absolute" {
                Cost::Absolute
            } else {
                Cost::Squared
            },
            band: c["band"].as_u64().map(|r| r as usize),
            root: c["root"].as_bool().unwrap(),
        };
        let dims = c["dims"].as_u64().unwrap() as usize;
        same_on_all_levels(&f("x"), &f("y"), dims, &o);
        n += 1;
    }
    assert!(n >= 20);
}

#[test]
fn bad_input_is_an_error_on_every_level() {
    let a = Series::new(&[1.0, 2.0], 2).unwrap();
    let b = Series::new(&[1.0, 2.0], 1).unwrap();
    for level in [Level::Baseline, Level::Avx2, Level::Avx512] {
        assert!(distance_nd_at(level, a, b, &Options::default()).is_err());
        assert!(warping_path_nd_at(level, a, b, &Options::default()).is_err());
    }
}
