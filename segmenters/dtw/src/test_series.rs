//! Test inputs shared by the kernels' unit tests (src/strip.rs,
//! src/chain.rs and the other modules' tests): seeded series, so that a failure reproduces.

/// The next state of the xorshift64 generator (Marsaglia, "Xorshift
/// RNGs", J. Stat. Softw. 8(14), 2003: shifts 13, 7, 17) on `seed`, which
/// is advanced in place.
pub(crate) fn next_u64(seed: &mut u64) -> u64 {
    *seed ^= *seed << 13;
    *seed ^= *seed >> 7;
    *seed ^= *seed << 17;
    *seed
}

/// A uniform sample in [0, 1) from the top 53 bits of [`next_u64`].
pub(crate) fn unit(seed: &mut u64) -> f64 {
    (next_u64(seed) >> 11) as f64 / (1u64 << 53) as f64
}

/// `len` samples from an xorshift64 generator seeded by `seed` (advanced in
/// place): a random walk of uniform steps in [−0.5, 0.5), or with `ties`
/// the steps rounded to the few integers −3 … 3, which makes many costs and
/// predecessors equal (the tie order of the path kernels is exercised).
pub(crate) fn walk(seed: &mut u64, len: usize, ties: bool) -> Vec<f64> {
    let mut v = 0.0;
    (0..len)
        .map(|_| {
            let u = unit(seed) - 0.5;
            if ties {
                (u * 6.0).round()
            } else {
                v += u;
                v
            }
        })
        .collect()
}
