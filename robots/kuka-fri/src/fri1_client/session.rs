//! One accepted FRI 1.x measurement: the sequence gap (missed cycles, less
//! those the timeouts already counted), the controller's cycle count, the
//! interface-state transitions (entering CMD: `CommandingStarted`, the hold
//! re-anchored; leaving it: `CommandingStopped` and the outage hold), the
//! quality events, the recovery and the state flags.

use std::net::SocketAddr;
use std::time::Instant;

use taskframe_core::robot::{RobotEventKind, StateFlags};

use super::{Fri1Client, STATE_CMD};
use crate::fri1::Measurement;
use crate::hold::HoldReason;

impl Fri1Client {
    /// Handles one received datagram (sans I/O; the client's receive calls
    /// it for each datagram): checks it, and for a valid newer measurement
    /// updates the missed-cycle accounting, the hold and the state.
    /// `true` when a measurement now waits for its answer
    /// ([`Fri1Client::encode_reply`]).
    pub fn handle_datagram(&mut self, datagram: &[u8], from: SocketAddr) -> bool {
        if !self.accept(Measurement::decode(datagram), from) {
            return false;
        }
        self.finish();
        true
    }

    /// Completes the cycle of the pending measurement: sequence gap,
    /// interface transitions, hold and recovery, the state.
    pub(super) fn finish(&mut self) {
        let seq = self.msr.header.send_seq_count;
        let gap = match self.last_seq {
            Some(l) if !self.resync => u32::from(seq.wrapping_sub(l).wrapping_sub(1)),
            _ => 0,
        };
        let first = self.last_seq.is_none();
        if !first {
            self.ticks += u64::from(gap) + 1;
        }
        self.fill_state(first, gap + 1);
        let time = self.state.time;
        // Missed cycles: the gap, less what the timeouts already counted.
        let newly = gap.saturating_sub(self.timed_missed);
        if newly > 0 {
            self.note_missed(newly);
        }
        let in_time = gap == 0 && self.timed_missed == 0;
        if in_time {
            self.end_missed_run();
        }
        self.timed_missed = 0;
        self.last_rx = self.rx_at.or(self.last_rx).or_else(|| Some(Instant::now()));
        self.last_seq = Some(seq);
        // Interface transitions.
        let state = self.msr.state;
        if state != self.iface {
            if state == STATE_CMD {
                self.events.push(time, RobotEventKind::CommandingStarted);
                if self.guard.holding() {
                    // Bumpless: hold where the robot is now.
                    self.set_anchor();
                }
            } else if self.iface == STATE_CMD {
                self.events.push(time, RobotEventKind::CommandingStopped);
                if self.started {
                    self.engage_hold(HoldReason::Outage);
                }
            }
            self.iface = state;
        }
        if self.msr.quality != self.quality {
            self.quality = self.msr.quality;
            self.events.push(
                time,
                RobotEventKind::Quality {
                    level: self.quality.min(3) as u8,
                },
            );
        }
        // Recovery after an outage.
        if state == STATE_CMD && in_time {
            self.guard.good_cycle(time, &mut self.events);
        } else if state != STATE_CMD {
            self.guard.good_cycles = 0;
        }
        self.set_flags();
    }

    pub(super) fn set_flags(&mut self) {
        let cmd = self.iface == STATE_CMD;
        let f = &mut self.state.flags;
        f.set(
            StateFlags::COMMANDING,
            cmd && self.guard.hold == HoldReason::None,
        );
        f.set(StateFlags::HOLDING, !cmd || self.guard.holding());
        f.set(StateFlags::FAULT, self.guard.faulted);
    }
}

#[cfg(test)]
mod tests {
    use super::super::test_util::*;
    use super::super::{Fri1Client, Fri1Params, OutagePolicy};
    use taskframe_core::robot::{RobotEventKind, StateFlags};

    fn kinds(c: &mut Fri1Client) -> Vec<RobotEventKind> {
        std::iter::from_fn(|| c.events.pop().map(|e| e.kind)).collect()
    }

    /// A gap in sendSeqCount is that many missed cycles, and the state's
    /// time and velocity use the controller's cycles: 1 → 4 is three
    /// periods (3 ms), q̇ = Δq / 3 ms.
    #[test]
    fn a_sequence_gap_is_missed_cycles_and_elapsed_time() {
        let mut c = client(params());
        assert!(feed(&mut c, &msr(1, CMD, JNT_IMP)));
        assert_eq!((c.state().time, c.state().cycle), (0.0, 0));
        let mut m = msr(4, CMD, JNT_IMP);
        m.msr_jnt_pos[0] += 0.003;
        assert!(feed(&mut c, &m));
        assert_eq!(c.counters().missed, 2);
        let s = c.state();
        assert_eq!(s.cycle, 3);
        assert!((s.time - 0.003).abs() < 1e-15);
        let dq = f64::from(m.msr_jnt_pos[0]) - f64::from(Q[0]);
        assert!((s.qd[0] - dq / 0.003).abs() < 1e-9, "{}", s.qd[0]);
    }

    /// Cycles the timeouts counted while waiting are not counted again by
    /// the gap of the measurement that ends the wait.
    #[test]
    fn timeouts_and_gaps_count_once() {
        let mut c = client(params());
        feed(&mut c, &msr(1, CMD, JNT_IMP));
        c.timed_missed = 2;
        c.note_missed(2);
        feed(&mut c, &msr(4, CMD, JNT_IMP));
        assert_eq!(c.counters().missed, 2);
        assert_eq!(c.timed_missed, 0);
        feed(&mut c, &msr(6, CMD, JNT_IMP));
        assert_eq!(c.counters().missed, 3);
    }

    /// Leaving CMD once started: `CommandingStopped` and the outage hold
    /// (`HoldEngaged`; `Fault` with `stop`); HOLDING is set in MON.
    /// Back in CMD the hold is re-anchored where the robot is, and
    /// `recover` releases it after `recover_cycles` in-time cycles.
    #[test]
    fn leaving_command_mode_holds_then_recovers_or_faults() {
        for policy in [OutagePolicy::Recover, OutagePolicy::Stop] {
            let mut c = client(Fri1Params {
                recover_cycles: 3,
                on_outage: policy,
                ..params()
            });
            feed(&mut c, &msr(1, CMD, JNT_IMP));
            c.started = true;
            c.events.clear();
            feed(&mut c, &msr(2, MON, JNT_IMP));
            assert!(kinds(&mut c).is_empty(), "one MON is not taken");
            feed(&mut c, &msr(3, MON, JNT_IMP));
            let mut want = vec![
                RobotEventKind::CommandingStopped,
                RobotEventKind::HoldEngaged,
            ];
            if policy == OutagePolicy::Stop {
                want.push(RobotEventKind::Fault);
            }
            assert_eq!(kinds(&mut c), want, "{policy:?}");
            assert_eq!(c.counters().holds, 1);
            let f = c.state().flags;
            assert!(f.contains(StateFlags::HOLDING) && !f.contains(StateFlags::COMMANDING));
            let mut moved = Q;
            moved[1] += 0.001;
            for s in 4..=8 {
                let mut m = msr(s, CMD, JNT_IMP);
                m.msr_jnt_pos = moved;
                feed(&mut c, &m);
                if s == 5 {
                    assert_eq!(c.anchor_q, moved, "re-anchored on entering CMD");
                }
            }
            let f = c.state().flags;
            match policy {
                OutagePolicy::Recover => {
                    assert_eq!(
                        kinds(&mut c),
                        [
                            RobotEventKind::CommandingStarted,
                            RobotEventKind::CommandingStarted
                        ]
                    );
                    assert!(f.contains(StateFlags::COMMANDING));
                    assert!(!f.contains(StateFlags::HOLDING));
                }
                OutagePolicy::Stop => {
                    assert_eq!(kinds(&mut c), [RobotEventKind::CommandingStarted]);
                    assert!(f.contains(StateFlags::HOLDING) && f.contains(StateFlags::FAULT));
                }
            }
        }
    }

    /// A quality change is an event with the facts' level (OK 2).
    #[test]
    fn quality_changes_are_events() {
        let mut c = client(params());
        feed(&mut c, &msr(1, MON, CART_IMP));
        assert_eq!(kinds(&mut c), [RobotEventKind::Quality { level: 3 }]);
        let mut m = msr(2, MON, CART_IMP);
        m.quality = 2;
        feed(&mut c, &m);
        assert_eq!(kinds(&mut c), [RobotEventKind::Quality { level: 2 }]);
    }
}
