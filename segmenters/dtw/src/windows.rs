//! [`taskframe_core::segmentation::active_windows`] with the same result,
//! computed without a buffer per lag.
//!
//! The core function builds, for each of the ~0.8 p lags `L`, the series
//! `(v_k − v_{k+L})²` and `v_k² + v_{k+L}²`, their prefix sums and their
//! moving means as six new vectors; on a 10-minute recording (8 000 coarse
//! samples, 39 lags) that is most of the time of the active windows, and
//! of its page faults, and three divisions per sample and lag. Here the
//! prefix sums are made directly into two buffers reused from lag to lag
//! (the same operations in the same order as in the core function), and
//! only whether the ratio of the moving means is below 0.6 is kept (all
//! that the windows depend on): it is decided from the two differences of
//! prefix sums, with the core function's divisions made only where the
//! ratio is within [0.5, 0.7] ([`below`]). The windows are the same
//! (tested against the core function).

/// The windows (coarse sample ranges `[a, b)`) in which `v` oscillates with
/// period about `period` samples, exactly as
/// [`taskframe_core::segmentation::active_windows`]: where the local energy
/// (mean v² over one period) exceeds `0.05 ×` its 90th percentile and
/// `Σ (v_τ − v_{τ±L})² / Σ (v_τ² + v_{τ±L}²) < 0.6` over one period for
/// some lag `L` within ±40 % of the period; gaps shorter than half a period
/// closed, windows shorter than two periods dropped.
pub fn active_windows(v: &[f64], period: f64) -> Vec<[usize; 2]> {
    let n = v.len();
    let p = period.round().max(2.0) as usize;
    if n < 2 * p {
        return Vec::new();
    }
    let half = p / 2;
    // Moving mean over one period of the series whose prefix sums are
    // `c[0..=len]`, at sample k: (c[b] − c[a]) / max(b − a, 1).
    let span = |k: usize, len: usize| -> (usize, usize) {
        (k.saturating_sub(half), (k + p - half).min(len))
    };
    let mut cn = vec![0.0; n + 1];
    let mut cd = vec![0.0; n + 1];
    let mut sum = 0.0;
    for (c, x) in cn[1..].iter_mut().zip(v) {
        sum += x * x;
        *c = sum;
    }
    let energy: Vec<f64> = (0..n)
        .map(|k| {
            let (a, b) = span(k, n);
            (cn[b] - cn[a]) / (b - a).max(1) as f64
        })
        .collect();
    // The element of rank ⌊0.9 (n − 1)⌋ in the total order, as the core
    // function's full sort gives it (elements equal in that order have
    // the same bits).
    let mut sorted = energy.clone();
    let rank = (0.9 * (n - 1) as f64) as usize;
    let ref_e = *sorted.select_nth_unstable_by(rank, f64::total_cmp).1;
    if ref_e <= 0.0 {
        return Vec::new();
    }
    let lo = ((0.6 * p as f64).floor() as usize).max(1);
    let hi = ((1.4 * p as f64).ceil() as usize).min(n - 1);
    // `repeats[k]`: the core function's `min over the lags of the ratio <
    // 0.6`, decided per lag by `below` (the ratio itself only where it is
    // near 0.6).
    let mut repeats = vec![false; n];
    let mut hit = vec![false; n];
    for l in lo..=hi {
        let len = n - l;
        let (ahead, back) = (&v[..len], &v[l..]);
        // The running sums in registers (not read back from the buffers).
        let (mut sn, mut sd) = (0.0, 0.0);
        for ((&x, &y), (on, od)) in ahead
            .iter()
            .zip(back)
            .zip(cn[1..=len].iter_mut().zip(&mut cd[1..=len]))
        {
            sn += (x - y).powi(2);
            sd += x * x + y * y;
            (*on, *od) = (sn, sd);
        }
        for (k, h) in hit[..len].iter_mut().enumerate() {
            let (a, b) = span(k, len);
            *h = below(cn[b] - cn[a], cd[b] - cd[a], b - a);
        }
        // Ahead from k, back from k + l.
        for (r, &h) in repeats[..len].iter_mut().zip(&hit[..len]) {
            *r |= h;
        }
        for (r, &h) in repeats[l..].iter_mut().zip(&hit[..len]) {
            *r |= h;
        }
    }
    let mut runs: Vec<[usize; 2]> = Vec::new();
    let on = |k: usize| energy[k] > 0.05 * ref_e && repeats[k];
    let mut k = 0;
    while k < n {
        if on(k) {
            let a = k;
            while k < n && on(k) {
                k += 1;
            }
            match runs.last_mut() {
                Some(last) if a - last[1] < p.div_ceil(2) => last[1] = k,
                _ => runs.push([a, k]),
            }
        } else {
            k += 1;
        }
    }
    runs.retain(|r| r[1] - r[0] >= 2 * p);
    runs
}

/// Whether the core function's ratio of moving means is below 0.6:
/// `e = (dn / w) / (dd / w)` (`e = 1` when `dd / w` is not positive),
/// `w = max(cnt, 1)`, from the differences of prefix sums `dn`, `dd`.
/// The three divisions are made only when `dn / dd` lies within
/// [0.5, 0.7]: each rounds by at most 2⁻⁵³ relative, so outside that
/// range `e` is on the same side of 0.6 as `dn / dd` (with `dd` far above
/// the subnormal range, where `dd / w` is exact to that bound; `0.5 · dd`
/// is exact and `0.7 · dd` off by 2⁻⁵³ relative at most). NaN and
/// infinities go to the divisions.
#[inline(always)]
fn below(dn: f64, dd: f64, cnt: usize) -> bool {
    // Branch-free in the common case (whether the ratio is below 0.5 is
    // not predictable).
    let (yes, no) = (dn < 0.5 * dd, dn > 0.7 * dd);
    if (yes | no) & (dd > 1e-290) & dd.is_finite() & (dn >= 0.0) {
        return yes;
    }
    let w = cnt.max(1) as f64;
    let (mn, md) = (dn / w, dd / w);
    (if md > 0.0 { mn / md } else { 1.0 }) < 0.6
}

#[cfg(test)]
mod tests {
    use super::*;

    /// The same windows as the core function on signals with an approach,
    /// bursts of oscillation of varying period separated by rests, and
    /// noise; at several periods (even and odd p, short series).
    #[test]
    fn the_windows_are_the_core_functions() {
        let mut state = 0x2545_f491_4f6c_dd1du64;
        let mut noise = move || {
            state ^= state << 13;
            state ^= state >> 7;
            state ^= state << 17;
            (state >> 11) as f64 / (1u64 << 53) as f64 - 0.5
        };
        let mut cases = 0;
        for &(n, per) in &[(3000usize, 40.0), (2500, 33.3), (800, 17.0), (120, 25.0)] {
            let v: Vec<f64> = (0..n)
                .map(|k| {
                    let t = k as f64;
                    let burst = (k / (7 * per as usize)) % 3 != 2 && k > n / 10;
                    let amp = if burst { 1.0 } else { 0.02 };
                    amp * (std::f64::consts::TAU * t / (per * (1.0 + 0.1 * (t / 500.0).sin())))
                        .sin()
                        + 0.05 * noise()
                })
                .collect();
            for &pp in &[per, per * 0.8, per * 1.3, 2.0, n as f64 / 2.0 + 1.0] {
                let ours = active_windows(&v, pp);
                let core = taskframe_core::segmentation::active_windows(&v, pp);
                assert_eq!(ours, core, "n = {n}, period {pp}");
                cases += usize::from(!core.is_empty());
            }
        }
        // Not every case trivially empty.
        assert!(cases >= 6, "{cases}");
        // A burst that repeats exactly at the period (ratio 0 at its lag):
        // one window over the burst.
        let v: Vec<f64> = (0..1000)
            .map(|k| {
                if (200..800).contains(&k) {
                    (std::f64::consts::TAU * k as f64 / 25.0).sin()
                } else {
                    0.0
                }
            })
            .collect();
        let w = active_windows(&v, 25.0);
        assert_eq!(w, taskframe_core::segmentation::active_windows(&v, 25.0));
        assert_eq!(w.len(), 1, "{w:?}");
        assert!(
            w[0][0].abs_diff(200) <= 13 && w[0][1].abs_diff(800) <= 13,
            "{w:?}"
        );
        // All zero: no windows (reference energy 0).
        assert!(active_windows(&[0.0; 400], 20.0).is_empty());
    }

    /// [`below`] decides as the three divisions do, on ratios spread over
    /// [0, 2], at the edges of its fast range, at 0.6 itself, and on zero,
    /// tiny, infinite and NaN sums.
    #[test]
    fn below_is_the_ratio_test() {
        let exact = |dn: f64, dd: f64, cnt: usize| {
            let w = cnt.max(1) as f64;
            let (mn, md) = (dn / w, dd / w);
            (if md > 0.0 { mn / md } else { 1.0 }) < 0.6
        };
        let mut state = 0x9e37_79b9_7f4a_7c15u64;
        let mut uni = move || {
            state ^= state << 13;
            state ^= state >> 7;
            state ^= state << 17;
            (state >> 11) as f64 / (1u64 << 53) as f64
        };
        let mut cases = Vec::new();
        for _ in 0..20_000 {
            let dd = 10f64.powf(uni() * 40.0 - 20.0);
            cases.push((2.0 * uni() * dd, dd));
        }
        for dd in [1.0, 3.7e-5, 1e300, 1e-290, 1e-300, 5e-324, 0.0] {
            for r in [
                0.0,
                0.5,
                0.6,
                0.7,
                0.6 * (1.0 + 1e-16),
                0.6 * (1.0 - 1e-16),
                1e-320,
            ] {
                cases.push((r * dd, dd));
                cases.push((f64::from_bits((r * dd).to_bits() + 1), dd));
            }
        }
        for (dn, dd) in [
            (f64::INFINITY, f64::INFINITY),
            (1.0, f64::INFINITY),
            (f64::NAN, 1.0),
            (1.0, f64::NAN),
            (0.0, 0.0),
        ] {
            cases.push((dn, dd));
        }
        let mut yes = 0;
        for &(dn, dd) in &cases {
            for cnt in [0, 1, 46, 47] {
                assert_eq!(
                    below(dn, dd, cnt),
                    exact(dn, dd, cnt),
                    "{dn:e} / {dd:e}, {cnt}"
                );
                yes += usize::from(exact(dn, dd, cnt));
            }
        }
        assert!(yes > 10_000 && yes < 4 * cases.len() - 10_000, "{yes}");
    }
}
