//! The checks of one received FRI 1.x datagram (sans I/O): size, packetSize
//! and id (the codec), content (finite, plausible, the sample time),
//! sequence order (duplicates and reordered measurements dropped, a
//! restarted counter taken when the next one continues it), plausibility
//! against the last accepted measurement (FRI 1.x has no checksum), and
//! changes of the interface state or control strategy taken only when two
//! consecutive measurements show them.

use std::net::SocketAddr;

use super::convert::{finite, within};
use super::{
    Fri1Client, MAX_PLAUSIBLE_FORCE, MAX_PLAUSIBLE_MOMENT, MAX_PLAUSIBLE_TORQUE, STATE_CMD,
};
use crate::fri1::Measurement;
use crate::wire::FrameError;

impl Fri1Client {
    /// Checks, decodes and validates one datagram (sans I/O); a valid,
    /// newer measurement becomes the pending one. `false`: dropped
    /// (counted).
    pub(super) fn accept(
        &mut self,
        decoded: Result<Measurement, FrameError>,
        from: SocketAddr,
    ) -> bool {
        let mut m = match decoded {
            Ok(m) => m,
            Err(_) => {
                self.counters.bad_datagrams += 1;
                return false;
            }
        };
        let dt = self.period_s() as f32;
        let content_ok = m.state <= STATE_CMD
            && m.msr_jnt_pos
                .iter()
                .all(|q| q.is_finite() && q.abs() <= 10.0)
            && finite(&m.msr_cart_pos)
            && finite(&m.cmd_jnt_pos)
            && finite(&m.cmd_jnt_pos_fri_offset)
            && within(&m.msr_jnt_trq, MAX_PLAUSIBLE_TORQUE)
            && within(&m.est_ext_jnt_trq, MAX_PLAUSIBLE_TORQUE)
            && within(&m.est_ext_tcp_ft[..3], MAX_PLAUSIBLE_FORCE)
            && within(&m.est_ext_tcp_ft[3..], MAX_PLAUSIBLE_MOMENT)
            && (!self.started || (m.desired_msr_sample_time - dt).abs() <= 1e-3 * dt);
        if !content_ok {
            self.counters.bad_content += 1;
            return false;
        }
        let seq = m.header.send_seq_count;
        self.resync = false;
        if let Some(last) = self.newest_seq {
            let d = seq.wrapping_sub(last) as i16;
            if d <= 0 {
                // Duplicate or reordered: dropped. A long run of them, or a
                // jump far back, may be a restarted counter — or one flipped
                // bit: it is taken (resynchronised) only when the next
                // measurement continues from it, else dropped.
                if d > -1000 && self.stale_run < self.p.max_missed {
                    self.stale_run += 1;
                    self.counters.reordered += 1;
                    return false;
                }
                let continues = self.rejected.as_ref().is_some_and(|r| {
                    let dr = seq.wrapping_sub(r.header.send_seq_count) as i16;
                    dr > 0 && dr < 1000 && !self.implausible(&m, r)
                });
                if !continues {
                    self.rejected = Some(m);
                    self.counters.bad_content += 1;
                    return false;
                }
                self.resync = true;
            }
        }
        self.stale_run = 0;
        // FRI 1.x has no checksum: plausibility against the last accepted
        // measurement. One that fails is dropped (bad_content) unless it is
        // plausible against the one dropped just before (then the reference
        // is what was wrong, e.g. a controller whose clock does not move).
        if self.newest_seq.is_some() && !self.resync && self.implausible(&m, &self.msr) {
            let confirmed = self
                .rejected
                .as_ref()
                .is_some_and(|r| !self.implausible(&m, r));
            if !confirmed {
                self.rejected = Some(m);
                self.counters.bad_content += 1;
                return false;
            }
        }
        self.rejected = None;
        // A change of the interface state or the control strategy is taken
        // when two consecutive measurements show it (one flipped bit must
        // not leave command mode); until then the old values stand.
        if self.newest_seq.is_some() && !self.resync {
            let new = (m.state, m.robot_state[1]);
            if new != (self.msr.state, self.msr.robot_state[1]) {
                if self.pending_change == Some(new) {
                    self.pending_change = None;
                } else {
                    self.pending_change = Some(new);
                    m.state = self.msr.state;
                    m.robot_state[1] = self.msr.robot_state[1];
                }
            } else {
                self.pending_change = None;
            }
        }
        if self.have_msr {
            // A newer one replaces the pending, unanswered measurement.
            self.counters.stale += 1;
        }
        self.newest_seq = Some(seq);
        self.msr = m;
        self.have_msr = true;
        self.peer = Some(from);
        self.counters.received += 1;
        true
    }

    /// `m` is implausible after `prev`: a sequence jump of more than
    /// `max_missed` that the controller's f32 timestamp does not show
    /// (where it resolves it: a flipped bit in sendSeqCount), or a joint
    /// position jump faster than 1.5 × the velocity limit (+ 1 mrad).
    pub(super) fn implausible(&self, m: &Measurement, prev: &Measurement) -> bool {
        let d = m
            .header
            .send_seq_count
            .wrapping_sub(prev.header.send_seq_count) as i16;
        if d <= 0 {
            return true;
        }
        let claimed = d as f64 * self.period_s();
        let ulp = m.timestamp.abs().max(prev.timestamp.abs()) as f64 * f32::EPSILON as f64;
        let dts = m.timestamp as f64 - prev.timestamp as f64;
        let seq_jump = d as u32 > self.p.max_missed && ulp < 0.25 * claimed && dts < 0.5 * claimed;
        seq_jump
            || (0..7).any(|i| {
                let lim = 1.5 * self.model.qd_max[i] * claimed + 1e-3;
                (m.msr_jnt_pos[i] as f64 - prev.msr_jnt_pos[i] as f64).abs() > lim
            })
    }
}

#[cfg(test)]
mod tests {
    use super::super::test_util::*;
    use super::super::Fri1Params;

    /// Facts §B: packets of the wrong size are dropped; so are a wrong
    /// `packetSize` field or datagram id (a command's 0x1005).
    #[test]
    fn wrong_size_packet_size_or_id_is_dropped() {
        let mut c = client(params());
        let b = bytes(&msr(1, MON, CART_IMP));
        assert!(!c.handle_datagram(&b[..915], from()));
        let mut long = b.to_vec();
        long.push(0);
        assert!(!c.handle_datagram(&long, from()));
        let mut m = msr(1, MON, CART_IMP);
        m.header.packet_size = CMD_SIZE;
        assert!(!feed(&mut c, &m));
        let mut m = msr(1, MON, CART_IMP);
        m.header.datagram_id = CMD_ID;
        assert!(!feed(&mut c, &m));
        assert_eq!((c.counters().bad_datagrams, c.counters().received), (4, 0));
        assert!(feed(&mut c, &msr(1, MON, CART_IMP)));
        assert_eq!(c.counters().received, 1);
    }

    /// Out-of-range content is dropped (`bad_content`): an unknown state,
    /// |q| > 10 rad, a non-finite value, |τ| > 1000 N·m, |F| > 10 kN,
    /// |M| > 1 kN·m, and once started a sample time other than
    /// `send_period_ms`.
    #[test]
    fn implausible_content_is_dropped() {
        type Edit = fn(&mut crate::fri1::Measurement);
        let edits: [Edit; 8] = [
            |m| m.state = 3,
            |m| m.msr_jnt_pos[2] = 10.5,
            |m| m.cmd_jnt_pos[0] = f32::NAN,
            |m| m.msr_cart_pos[3] = f32::INFINITY,
            |m| m.msr_jnt_trq[6] = 1000.5,
            |m| m.est_ext_tcp_ft[2] = -10_001.0,
            |m| m.est_ext_tcp_ft[4] = 1000.5,
            |m| m.est_ext_jnt_trq[1] = f32::NAN,
        ];
        let mut c = client(params());
        for (i, edit) in edits.iter().enumerate() {
            let mut m = msr(1, MON, CART_IMP);
            edit(&mut m);
            assert!(!feed(&mut c, &m), "edit {i}");
        }
        assert_eq!(c.counters().bad_content, 8);
        // Bounds are inclusive.
        let mut m = msr(1, MON, CART_IMP);
        m.msr_jnt_trq = [1000.0; 7];
        m.est_ext_tcp_ft = [10_000.0, 0.0, 0.0, 1000.0, 0.0, 0.0];
        assert!(feed(&mut c, &m));
        // The sample time is checked once started (start checks the
        // first one itself).
        c.started = true;
        let mut m = msr(2, MON, CART_IMP);
        m.desired_msr_sample_time = 0.002;
        assert!(!feed(&mut c, &m));
        assert_eq!(c.counters().bad_content, 9);
    }

    /// Duplicates and reordered measurements are dropped (`reordered`);
    /// the u16 counter wraps (65535 → 0 is newer).
    #[test]
    fn reordered_and_duplicates_are_dropped() {
        let mut c = client(params());
        assert!(feed(&mut c, &msr(10, MON, CART_IMP)));
        assert!(!feed(&mut c, &msr(10, MON, CART_IMP)));
        assert!(!feed(&mut c, &msr(9, MON, CART_IMP)));
        assert!(feed(&mut c, &msr(11, MON, CART_IMP)));
        assert_eq!((c.counters().reordered, c.counters().received), (2, 2));
        let mut c = client(params());
        let mut last = msr(65535, MON, CART_IMP);
        last.timestamp = 65.535;
        assert!(feed(&mut c, &last));
        let mut next = msr(0, MON, CART_IMP);
        next.timestamp = 65.536;
        assert!(feed(&mut c, &next));
        assert_eq!(c.counters().missed, 0);
    }

    /// A counter that restarts far back is taken when the next
    /// measurement continues from it (resynchronised, no missed cycles),
    /// not on its own.
    #[test]
    fn a_restarted_counter_is_taken_when_confirmed() {
        let mut c = client(params());
        assert!(feed(&mut c, &msr(1000, MON, CART_IMP)));
        assert!(feed(&mut c, &msr(1001, MON, CART_IMP)));
        assert!(!feed(&mut c, &msr(0, MON, CART_IMP)));
        assert_eq!(c.counters().bad_content, 1);
        assert!(feed(&mut c, &msr(1, MON, CART_IMP)));
        assert_eq!(c.measurement().header.send_seq_count, 1);
        assert_eq!(c.counters().missed, 0);
    }

    /// FRI 1.x has no checksum: a joint jump faster than 1.5 × the
    /// velocity limit is dropped unless the next measurement confirms it;
    /// a sequence jump beyond `max_missed` the time stamp does not show
    /// is dropped, one it shows is a gap.
    #[test]
    fn jumps_need_confirmation() {
        let mut c = client(params());
        assert!(feed(&mut c, &msr(1, MON, CART_IMP)));
        let mut jump = msr(2, MON, CART_IMP);
        jump.msr_jnt_pos[0] += 0.5;
        assert!(!feed(&mut c, &jump));
        assert_eq!(c.counters().bad_content, 1);
        let mut again = msr(3, MON, CART_IMP);
        again.msr_jnt_pos[0] += 0.5;
        assert!(feed(&mut c, &again), "confirmed by the next one");
        let mut c = client(Fri1Params {
            max_missed: 10,
            ..params()
        });
        assert!(feed(&mut c, &msr(1, MON, CART_IMP)));
        let mut flipped = msr(1025, MON, CART_IMP);
        flipped.timestamp = 0.002;
        assert!(!feed(&mut c, &flipped), "a flipped bit of sendSeqCount");
        assert!(feed(&mut c, &msr(2, MON, CART_IMP)));
        assert!(
            feed(&mut c, &msr(30, MON, CART_IMP)),
            "shown by the time stamp"
        );
        assert_eq!(c.counters().missed, 27);
    }

    /// A change of the interface state or the control strategy is taken
    /// when two consecutive measurements show it.
    #[test]
    fn state_changes_need_two_measurements() {
        let mut c = client(params());
        feed(&mut c, &msr(1, MON, CART_IMP));
        feed(&mut c, &msr(2, CMD, CART_IMP));
        assert_eq!(c.measurement().state, MON);
        feed(&mut c, &msr(3, CMD, CART_IMP));
        assert_eq!(c.measurement().state, CMD);
        feed(&mut c, &msr(4, CMD, JNT_IMP));
        assert_eq!(c.measurement().robot_state[1], CART_IMP);
        feed(&mut c, &msr(5, CMD, CART_IMP));
        assert_eq!(c.measurement().robot_state[1], CART_IMP);
        feed(&mut c, &msr(6, CMD, JNT_IMP));
        feed(&mut c, &msr(7, CMD, JNT_IMP));
        assert_eq!(c.measurement().robot_state[1], JNT_IMP);
        // A single OFF is not taken either.
        feed(&mut c, &msr(8, OFF, JNT_IMP));
        assert_eq!(c.measurement().state, CMD);
    }
}
