//! The connection quality the emulated controller reports: the share of
//! answers in time over the last `quality_window` cycles, and their mean
//! latency.

use super::*;

/// The last `quality_window` answers: `(in time, latency s)` in a ring.
///
/// Quality (docs/fri.md, "Connection quality"): with r the share of
/// answers in time among the filled slots, EXCELLENT for r ≥ 0.98, GOOD
/// for r ≥ 0.85, FAIR for r ≥ 0.6, else POOR; POOR while fewer than half
/// the slots are filled; at most FAIR when the mean latency of the answers
/// in time exceeds `latency_limit` (fri-protocol.md: the controller drops
/// a client whose quality falls below GOOD, from answer rate and latency).
pub(super) struct Window {
    pub(super) slots: Vec<(bool, f64)>,
    pub(super) next: usize,
    pub(super) filled: usize,
}

impl Window {
    /// Records one cycle: answered in time or not, with its latency.
    pub(super) fn push(&mut self, ok: bool, latency: f64) {
        let n = self.slots.len();
        self.slots[self.next] = (ok, latency);
        self.next = (self.next + 1) % n;
        self.filled = (self.filled + 1).min(n);
    }
    /// The quality the window gives, with the latency limit `latency_limit`
    /// (s) if any.
    pub(super) fn quality(&self, latency_limit: Option<f64>) -> ConnectionQuality {
        let n = self.slots.len();
        if self.filled * 2 < n {
            return ConnectionQuality::Poor;
        }
        let (mut ok, mut lat) = (0usize, 0.0);
        for i in 0..self.filled {
            let (a, l) = self.slots[(self.next + n - 1 - i) % n];
            if a {
                ok += 1;
                lat += l;
            }
        }
        let r = ok as f64 / self.filled as f64;
        let mut q = if r >= 0.98 {
            ConnectionQuality::Excellent
        } else if r >= 0.85 {
            ConnectionQuality::Good
        } else if r >= 0.6 {
            ConnectionQuality::Fair
        } else {
            ConnectionQuality::Poor
        };
        if let (Some(lim), true) = (latency_limit, ok > 0) {
            if lat / ok as f64 > lim && q > ConnectionQuality::Fair {
                q = ConnectionQuality::Fair;
            }
        }
        q
    }
}

#[cfg(test)]
mod tests {
    use super::*;

    fn window(n: usize) -> Window {
        Window {
            slots: vec![(false, 0.0); n],
            next: 0,
            filled: 0,
        }
    }

    /// `answered` of `of` cycles in time (the misses first), each 1 ms late.
    fn after(n: usize, answered: usize, of: usize) -> Window {
        let mut w = window(n);
        for k in 0..of {
            w.push(k >= of - answered, 1e-3);
        }
        w
    }

    #[test]
    fn thresholds_of_the_answer_rate() {
        use ConnectionQuality::*;
        // 100 slots: 98 / 97 / 85 / 84 / 60 / 59 answered.
        assert_eq!(after(100, 98, 100).quality(None), Excellent);
        assert_eq!(after(100, 97, 100).quality(None), Good);
        assert_eq!(after(100, 85, 100).quality(None), Good);
        assert_eq!(after(100, 84, 100).quality(None), Fair);
        assert_eq!(after(100, 60, 100).quality(None), Fair);
        assert_eq!(after(100, 59, 100).quality(None), Poor);
    }

    #[test]
    fn poor_until_half_filled_then_the_filled_slots_count() {
        use ConnectionQuality::*;
        assert_eq!(after(100, 49, 49).quality(None), Poor);
        assert_eq!(after(100, 50, 50).quality(None), Excellent);
    }

    #[test]
    fn the_ring_forgets_old_cycles() {
        use ConnectionQuality::*;
        // 100 misses, then 100 answers: only the answers remain.
        let mut w = window(100);
        for _ in 0..100 {
            w.push(false, 0.0);
        }
        assert_eq!(w.quality(None), Poor);
        for _ in 0..100 {
            w.push(true, 1e-3);
        }
        assert_eq!(w.quality(None), Excellent);
    }

    #[test]
    fn latency_above_the_limit_caps_the_quality_at_fair() {
        use ConnectionQuality::*;
        let w = after(100, 100, 100); // every answer 1 ms late
        assert_eq!(w.quality(Some(2e-3)), Excellent);
        assert_eq!(w.quality(Some(0.5e-3)), Fair);
        // A worse quality is not raised to FAIR.
        assert_eq!(after(100, 59, 100).quality(Some(0.5e-3)), Poor);
    }
}
