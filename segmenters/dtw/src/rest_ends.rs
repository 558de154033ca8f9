//! Starts out of a rest read from the force channels, ends into a rest
//! where the motion stops (issue #14, docs/segmentation-dtw.md "Starts out
//! of a rest at the force, ends into a rest where the motion stops").
//!
//! Out of a rest the hand pushes before the tool moves: static friction
//! (a saw in its kerf, a cloth on the surface) holds the tool while the
//! tangential force builds up. On the simulator the force channels leave
//! the rest's level at the stroke's start while the position stays flat
//! within its noise for about a tenth of the stroke (sawing seed 13
//! `high`: fx falls from 10.46 s, x moves from about 10.54 s, for the
//! stroke [10.44, 11.51] s; wiping seed 20 `low`: fy rises from 15.13 s,
//! x and y move from about 15.18 s, for [15.12, 15.97] s). No rule on the
//! position can see such a start; the force can.
//!
//! The rest's level is measured in that rest (rest forces drift: the hand
//! settles, the pressing force wanders), on the samples from half to a
//! fifth of the stroke's duration before the start found on the motion:
//! per force channel `c` the median `r_c` and the noise `σ_c` (median
//! absolute first difference / (0.6745 √2), robust to a slow drift). A
//! force sample is at the rest's level when every channel lies within
//! `θ_c = max(5 σ_c, 0.05 R_c)` of `r_c` (`R_c`: the channel's range over
//! the segment, so a noise-free recording does not make every drift a
//! departure). When the force is not at the rest's level at the start,
//! the start walks back to the last sample that is; it never moves into
//! the measuring stretch (at most a fifth of the duration) and only moves
//! earlier, or later within 15 % of the duration when the force is still
//! at the rest's level there (a start on the position's drift in the
//! rest, before the push).
//!
//! Ends into a rest are read from the motion ([`ends_at_motion_stop`]):
//! after a stroke the tangential force relaxes over a quarter of a second
//! or more (wiping seed 24 `low`), so the force's return to the rest's
//! level is late; the end goes to where the last moving channel stops.

/// Moves the start of each segment (`[start, end]`, s, in time order)
/// that comes out of a rest (the first one, or one that starts at least a
/// fifth of its duration after the previous one ends) to where the force
/// leaves the rest's level, when that is before it or within 15 % of the
/// duration after it (module docs). `clock`:
/// the sample times of `raw` (row-major, `d0` channels per row);
/// `fcols`: the force columns of `raw`. Returns whether any start moved.
pub fn starts_at_force(
    segs: &mut [[f64; 2]],
    clock: &[f64],
    raw: &[f64],
    d0: usize,
    fcols: &[usize],
) -> bool {
    let n = clock.len().min(raw.len() / d0.max(1));
    if fcols.is_empty() || n < 16 {
        return false;
    }
    let at = |v: f64| clock[..n].partition_point(|&x| x < v).min(n - 1);
    let val = |i: usize, c: usize| raw[i * d0 + c];
    let mut moved = false;
    for i in 0..segs.len() {
        let [a, b] = segs[i];
        let dur = b - a;
        if dur <= 0.0 {
            continue;
        }
        // Out of a rest between repetitions: not the first segment, whose
        // stretch before is the contact settling after the approach.
        let out_of_rest = i > 0 && a - segs[i - 1][1] >= 0.2 * dur;
        if !out_of_rest {
            continue;
        }
        // The measuring stretch in the rest, after the previous segment.
        let floor = segs[i - 1][1];
        let (m0, m1) = (at((a - 0.5 * dur).max(floor)), at(a - 0.2 * dur));
        let (k0, k1) = (at(a), at(b));
        if m1 < m0 + 8 || k1 <= k0 || m1 >= k0 {
            continue;
        }
        // Per channel: level, noise, tolerance.
        let mut tol = Vec::with_capacity(fcols.len());
        for &c in fcols {
            let mut v: Vec<f64> = (m0..m1).map(|j| val(j, c)).collect();
            let mid = v.len() / 2;
            let r = *v.select_nth_unstable_by(mid, f64::total_cmp).1;
            let mut dif: Vec<f64> = (m0 + 1..m1)
                .map(|j| (val(j, c) - val(j - 1, c)).abs())
                .collect();
            let mid = dif.len() / 2;
            let sigma = *dif.select_nth_unstable_by(mid, f64::total_cmp).1
                / (0.6745 * std::f64::consts::SQRT_2);
            let (lo, hi) = (k0..=k1).fold((f64::INFINITY, f64::NEG_INFINITY), |(l, h), j| {
                (l.min(val(j, c)), h.max(val(j, c)))
            });
            // Only a channel that the stroke moves well beyond the rest's
            // noise (a wiping's normal force varies by about as much in
            // a rest as in a stroke, and drifts).
            if hi - lo >= 50.0 * sigma {
                tol.push((c, r, (5.0 * sigma).max(0.05 * (hi - lo))));
            }
        }
        if tol.is_empty() {
            continue;
        }
        let at_rest = |j: usize| tol.iter().all(|&(c, r, t)| (val(j, c) - r).abs() <= t);
        if at_rest(k0) {
            // Still at rest: on to the last sample before the force
            // leaves, when it leaves within 15 % of the duration (a start
            // on the motion's drift in the rest, before the push).
            let lim = at(a + 0.15 * dur).min(k1);
            if let Some(j) = (k0 + 1..=lim).find(|&j| !at_rest(j)) {
                if j - 1 > k0 {
                    segs[i][0] = clock[j - 1];
                    moved = true;
                }
            }
            continue;
        }
        // Back to the last sample at the rest's level.
        if let Some(j) = (m1..k0).rev().find(|&j| at_rest(j)) {
            segs[i][0] = clock[j];
            moved = true;
        }
    }
    moved
}

/// Moves the end of each segment (`[start, end]`, s, in time order) that
/// goes into a rest (the next segment starts at least a fifth of its
/// duration later) to where the last of the motion channels that move
/// into that end stops, when that is later, within 20 % of the duration.
/// The end found at the feature channel's maximum is where that channel
/// stops; a curved stroke's other channels can still be moving there (a
/// wiping circle closes at x's maximum while y still rises, for about a
/// tenth of the stroke: wiping seed 24 `low`, x stops at 7.00 s, y at
/// 7.12 s, 18 % of the match's 0.74 s later, the stroke ends at 7.08 s). A channel counts when the stroke
/// moves it well beyond its noise (its range over the segment at least
/// 50 σ, σ from the median absolute first difference in the rest after,
/// from 25 % to 55 % of the duration past the end),
/// it moves into the end (by more than 3 σ over the last 5 % of the
/// duration) and on past the end by more than 6 σ (the largest of a
/// noise-flat channel's few samples lies about 3.5 σ above the first), and
/// it stops inside the 20 % (its extreme in that stretch before the
/// stretch's end; a drift that goes on is no stop). `t`, `cols`:
/// the motion clock and the motion channels. Returns whether any end
/// moved.
pub fn ends_at_motion_stop(segs: &mut [[f64; 2]], t: &[f64], cols: &[&[f64]]) -> bool {
    let n = cols.iter().map(|c| c.len()).fold(t.len(), usize::min);
    if cols.is_empty() || n < 16 {
        return false;
    }
    let at = |v: f64| t[..n].partition_point(|&x| x < v).min(n - 1);
    let mut moved = false;
    for i in 0..segs.len().saturating_sub(1) {
        let [a, b] = segs[i];
        let dur = b - a;
        let next = segs[i + 1][0];
        if dur <= 0.0 || next - b < 0.2 * dur {
            continue;
        }
        let (ka, kb, kl) = (at(a), at(b), at((b + 0.2 * dur).min(next)));
        let (r0, r1) = (at(b + 0.25 * dur), at((b + 0.55 * dur).min(next)));
        let back = at(b - 0.05 * dur);
        if kl <= kb + 1 || r1 < r0 + 8 || back >= kb || ka >= kb {
            continue;
        }
        let mut stop: Option<usize> = None;
        for y in cols {
            let mut dif: Vec<f64> = (r0 + 1..r1).map(|j| (y[j] - y[j - 1]).abs()).collect();
            let mid = dif.len() / 2;
            let sigma = *dif.select_nth_unstable_by(mid, f64::total_cmp).1
                / (0.6745 * std::f64::consts::SQRT_2);
            let (lo, hi) = y[ka..=kb]
                .iter()
                .fold((f64::INFINITY, f64::NEG_INFINITY), |(l, h), v| {
                    (l.min(*v), h.max(*v))
                });
            let step = y[kb] - y[back];
            if hi - lo < 50.0 * sigma || step.abs() <= 3.0 * sigma {
                continue;
            }
            let sgn = step.signum();
            let top = (kb..=kl)
                .max_by(|&p, &q| (sgn * y[p]).total_cmp(&(sgn * y[q])))
                .unwrap_or(kb);
            // A stop after a move beyond the noise (a channel flat within
            // its noise at the end has its extreme anywhere).
            if top < kl && sgn * (y[top] - y[kb]) > 6.0 * sigma {
                stop = Some(stop.map_or(top, |s| s.max(top)));
            }
        }
        if let Some(j) = stop.filter(|&j| j > kb) {
            segs[i][1] = t[j];
            moved = true;
        }
    }
    moved
}

#[cfg(test)]
mod tests {
    use super::*;

    /// One force channel at 100 Hz: a rest at 2.0 N with ±0.1 N of
    /// alternating noise, then a ramp from `t_push` on.
    fn trial(t_push: f64) -> (Vec<f64>, Vec<f64>) {
        let clock: Vec<f64> = (0..400).map(|k| k as f64 * 0.01).collect();
        let raw = clock
            .iter()
            .enumerate()
            .map(|(k, &t)| {
                let noise = if k % 2 == 0 { 0.1 } else { -0.1 };
                2.0 + noise + if t > t_push { 40.0 * (t - t_push) } else { 0.0 }
            })
            .collect();
        (clock, raw)
    }

    #[test]
    fn a_start_after_the_push_moves_to_where_the_force_leaves_the_rest() {
        // The push starts at 2.00 s; the motion's start at 2.10 s, a
        // tenth of the 1 s stroke late. θ = max(5 σ, 0.05 R) = 1.8 N (σ
        // from the ±0.1 N alternation 0.2 / (0.6745 √2) ≈ 0.21 N, 5 σ ≈
        // 1.05 N; R = 36 N over the segment): the force leaves 2.0 ± 1.8 N
        // at about 2.045 s, and the start goes to the last sample at the
        // rest's level, 2.04 s, 4 % of the stroke from the push.
        // The stroke before it ends at 1.0 s (the first segment's own
        // start is not moved: the stretch before it follows the approach).
        let (clock, raw) = trial(2.0);
        let mut segs = [[0.2, 1.0], [2.10, 3.00]];
        assert!(starts_at_force(&mut segs, &clock, &raw, 1, &[0]));
        assert!((segs[1][0] - 2.04).abs() < 0.015, "{segs:?}");
        assert_eq!((segs[0], segs[1][1]), ([0.2, 1.0], 3.00));
        // The same stroke as the first segment: left alone.
        let mut first = [[2.10, 3.00]];
        assert!(!starts_at_force(&mut first, &clock, &raw, 1, &[0]));
    }

    #[test]
    fn a_start_before_the_push_or_between_strokes_stays() {
        // The force still at the rest's level at the start: no move.
        let (clock, raw) = trial(2.2);
        let mut segs = [[0.2, 1.0], [2.10, 3.00]];
        assert!(!starts_at_force(&mut segs, &clock, &raw, 1, &[0]));
        assert_eq!(segs[1][0], 2.10);
        // Back to back with the previous segment (no rest): no move.
        let (clock, raw) = trial(2.0);
        let mut segs = [[1.0, 2.08], [2.10, 3.00]];
        starts_at_force(&mut segs, &clock, &raw, 1, &[0]);
        assert_eq!(segs[1][0], 2.10);
        // Without force channels: nothing.
        assert!(!starts_at_force(&mut [[2.1, 3.0]], &clock, &raw, 1, &[]));
    }
}
