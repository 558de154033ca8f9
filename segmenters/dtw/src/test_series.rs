//! Test inputs shared by the kernels' unit tests (src/strip.rs,
//! src/chain.rs): seeded series, so that a failure reproduces.

/// `len` samples from an xorshift64 generator seeded by `seed` (advanced in
/// place): a random walk of uniform steps in [−0.5, 0.5), or with `ties`
/// the steps rounded to the few integers −3 … 3, which makes many costs and
/// predecessors equal (the tie order of the path kernels is exercised).
pub(crate) fn walk(seed: &mut u64, len: usize, ties: bool) -> Vec<f64> {
    let mut v = 0.0;
    (0..len)
        .map(|_| {
            *seed ^= *seed << 13;
            *seed ^= *seed >> 7;
            *seed ^= *seed << 17;
            let u = (*seed >> 11) as f64 / (1u64 << 53) as f64 - 0.5;
            if ties {
                (u * 6.0).round()
            } else {
                v += u;
                v
            }
        })
        .collect()
}
