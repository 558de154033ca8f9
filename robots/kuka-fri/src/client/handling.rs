//! The handling-time histogram of the clients (datagram received → reply
//! sent), allocation-free to record.

use std::time::Duration;

/// A fixed histogram of handling times (1 µs bins up to 10 ms; longer in
/// the last bin), allocation-free to record.
#[derive(Clone)]
pub struct Handling {
    bins: Box<[u32; Handling::BINS]>,
    count: u64,
    max_ns: u64,
}

impl Default for Handling {
    fn default() -> Self {
        Handling {
            bins: Box::new([0; Handling::BINS]),
            count: 0,
            max_ns: 0,
        }
    }
}

impl Handling {
    const BINS: usize = 10_000;

    /// Records one handling time.
    pub fn record(&mut self, d: Duration) {
        let ns = d.as_nanos().min(u64::MAX as u128) as u64;
        let b = ((ns / 1000) as usize).min(Self::BINS - 1);
        self.bins[b] = self.bins[b].saturating_add(1);
        self.count += 1;
        self.max_ns = self.max_ns.max(ns);
    }
    /// Number of recorded cycles.
    pub fn count(&self) -> u64 {
        self.count
    }
    /// The `p`-quantile (0–1), µs (upper edge of its 1 µs bin).
    pub fn quantile_us(&self, p: f64) -> f64 {
        if self.count == 0 {
            return 0.0;
        }
        let target = ((p.clamp(0.0, 1.0) * self.count as f64).ceil() as u64).max(1);
        let mut acc = 0u64;
        for (i, &n) in self.bins.iter().enumerate() {
            acc += n as u64;
            if acc >= target {
                return (i + 1) as f64;
            }
        }
        Self::BINS as f64
    }
    /// Number of recorded times of at least `us` µs (1 µs resolution).
    pub fn count_at_least_us(&self, us: usize) -> u64 {
        self.bins[us.min(Self::BINS - 1)..]
            .iter()
            .map(|&n| n as u64)
            .sum()
    }
    /// The longest recorded handling time, µs.
    pub fn max_us(&self) -> f64 {
        self.max_ns as f64 * 1e-3
    }
}

#[cfg(test)]
mod tests {
    use super::*;

    /// Nine times of 1.5 µs and one of 20 ms: the median and the 90 %
    /// quantile are the upper edge of the 1–2 µs bin (2 µs), the maximum
    /// quantile the last bin (10 ms, everything longer lands there), the
    /// maximum the exact 20 ms.
    #[test]
    fn quantiles_are_upper_bin_edges() {
        let mut h = Handling::default();
        assert_eq!((h.count(), h.quantile_us(0.5), h.max_us()), (0, 0.0, 0.0));
        for _ in 0..9 {
            h.record(Duration::from_nanos(1500));
        }
        h.record(Duration::from_millis(20));
        assert_eq!(h.count(), 10);
        assert_eq!(h.quantile_us(0.5), 2.0);
        assert_eq!(h.quantile_us(0.9), 2.0);
        assert_eq!(h.quantile_us(0.91), 10_000.0);
        assert_eq!(h.quantile_us(1.0), 10_000.0);
        // Out-of-range p is clamped: p < 0 is the first sample's bin.
        assert_eq!(h.quantile_us(-1.0), 2.0);
        assert_eq!(h.quantile_us(7.0), 10_000.0);
        assert_eq!(h.max_us(), 20_000.0);
        assert_eq!(h.count_at_least_us(0), 10);
        assert_eq!(h.count_at_least_us(1), 10);
        assert_eq!(h.count_at_least_us(2), 1);
        // Beyond the last bin: the last bin.
        assert_eq!(h.count_at_least_us(1_000_000), 1);
    }

    /// An enormous time saturates: the last bin, the maximum at u64 ns.
    #[test]
    fn recording_a_huge_time_saturates() {
        let mut h = Handling::default();
        h.record(Duration::MAX);
        assert_eq!(h.count(), 1);
        assert_eq!(h.max_us(), u64::MAX as f64 * 1e-3);
        assert_eq!(h.quantile_us(0.5), 10_000.0);
    }
}
