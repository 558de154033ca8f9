//! Property tests of the DTW core: the path is monotone and continuous,
//! starts at (0, 0), ends at (n−1, m−1), stays in the band, and its summed
//! local cost is the distance.

use proptest::prelude::*;
use taskframe_segmenter_dtw::dtw::{
    band_limits, distance_nd, warping_path_nd, Cost, Options, Series,
};

fn case() -> impl Strategy<Value = (usize, Vec<f64>, Vec<f64>, Option<usize>, bool)> {
    (
        1usize..4,
        1usize..50,
        1usize..50,
        proptest::option::of(0usize..8),
        any::<bool>(),
    )
        .prop_flat_map(|(d, n, m, band, abs)| {
            (
                Just(d),
                proptest::collection::vec(-10.0f64..10.0, n * d),
                proptest::collection::vec(-10.0f64..10.0, m * d),
                Just(band),
                Just(abs),
            )
        })
}

proptest! {
    #![proptest_config(ProptestConfig::with_cases(300))]
    #[test]
    fn path_is_monotone_continuous_and_costs_the_distance((d, x, y, band, abs) in case()) {
        let (xs, ys) = (Series::new(&x, d).unwrap(), Series::new(&y, d).unwrap());
        let (n, m) = (xs.len(), ys.len());
        let cost = if abs { Cost::Absolute } else { Cost::Squared };
        let o = Options { cost, band, root: false };
        let a = warping_path_nd(xs, ys, &o).unwrap();
        prop_assert_eq!(a.path[0], (0, 0));
        prop_assert_eq!(*a.path.last().unwrap(), (n - 1, m - 1));
        let (below, above) = band_limits(n, m, band);
        let mut sum = 0.0;
        for (k, &(i, j)) in a.path.iter().enumerate() {
            let dj = j as isize - i as isize;
            prop_assert!(dj >= -(below as isize) && dj <= above as isize);
            let c: f64 = (0..d).map(|q| (x[i * d + q] - y[j * d + q]).powi(2)).sum();
            sum += if abs { c.sqrt() } else { c };
            if k > 0 {
                let (pi, pj) = a.path[k - 1];
                let step = (i - pi, j - pj);
                prop_assert!(step == (1, 0) || step == (0, 1) || step == (1, 1), "step {:?}", step);
            }
        }
        prop_assert!((sum - a.distance).abs() <= 1e-9 * sum.max(1.0));
        let dist = distance_nd(xs, ys, &o).unwrap();
        prop_assert!((dist - a.distance).abs() <= 1e-9 * dist.max(1.0));
        // Widening the band never increases the distance.
        let wide = distance_nd(xs, ys, &Options { band: None, ..o }).unwrap();
        prop_assert!(wide <= dist + 1e-9 * dist.max(1.0));
    }
}
