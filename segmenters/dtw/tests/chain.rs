//! The exact distance by chained strips (src/chain.rs, AVX2, one channel,
//! no band) equals the baseline one-diagonal kernel bit for bit through
//! the public API, on sizes around the strip heights it chooses (n near
//! multiples of 4·S for S = 50, 36, 32), both orders (the kernel
//! transposes so that the rows are the shorter series), both costs, root
//! or not, and series with many ties. On a CPU without AVX2 both calls run
//! the baseline and the test still holds.

use taskframe_segmenter_dtw::dtw::{distance_nd_at, Cost, Options, Series};
use taskframe_segmenter_dtw::simd::Level;

fn series(seed: &mut u64, len: usize, ties: bool) -> Vec<f64> {
    let mut v = 0.0;
    (0..len)
        .map(|_| {
            *seed ^= *seed << 13;
            *seed ^= *seed >> 7;
            *seed ^= *seed << 17;
            let u = (*seed >> 11) as f64 / (1u64 << 53) as f64 - 0.5;
            if ties {
                (u * 4.0).round()
            } else {
                v += u;
                v
            }
        })
        .collect()
}

#[test]
fn chained_strips_equal_baseline() {
    let mut seed = 0xD1B54A32D192ED03u64;
    let pairs = [
        (199, 200),
        (200, 200),
        (201, 230),
        (400, 399),
        (401, 401),
        (576, 577),
        (801, 900),
        (1001, 1000),
        (300, 120),
        (37, 1500),
    ];
    for (k, &(n, m)) in pairs.iter().enumerate() {
        let ties = k % 3 == 2;
        let x = series(&mut seed, n, ties);
        let y = series(&mut seed, m, ties);
        let (xs, ys) = (Series::new(&x, 1).unwrap(), Series::new(&y, 1).unwrap());
        for o in [
            Options::default(),
            Options::raw(Cost::Absolute),
            Options::raw(Cost::Squared),
        ] {
            let d0 = distance_nd_at(Level::Baseline, xs, ys, &o).unwrap();
            let d = distance_nd_at(Level::Avx2, xs, ys, &o).unwrap();
            assert_eq!(d.to_bits(), d0.to_bits(), "n={n} m={m} {o:?}: {d} vs {d0}");
            let d = distance_nd_at(Level::Avx2, ys, xs, &o).unwrap();
            assert_eq!(d.to_bits(), d0.to_bits(), "transposed n={n} m={m} {o:?}");
        }
    }
}

/// A known answer through the kernel: on a ramp against the ramp shifted
/// by half a step every cell costs at least the diagonal's.
#[test]
fn ramp_known_answer() {
    // x = 0, 1, …, n − 1 and y = x + 0.5: the best path is the diagonal,
    // each cell |x_i − y_i| = 0.5, so D = 0.5·n (exact in binary).
    for n in [1usize, 7, 200, 201, 401] {
        let x: Vec<f64> = (0..n).map(|i| i as f64).collect();
        let y: Vec<f64> = x.iter().map(|v| v + 0.5).collect();
        let (xs, ys) = (Series::new(&x, 1).unwrap(), Series::new(&y, 1).unwrap());
        let d = distance_nd_at(Level::Avx2, xs, ys, &Options::raw(Cost::Absolute)).unwrap();
        assert_eq!(d, 0.5 * n as f64, "n={n}");
        let d = distance_nd_at(Level::Avx2, xs, ys, &Options::default()).unwrap();
        assert_eq!(d, (0.25 * n as f64).sqrt(), "n={n}");
    }
}
