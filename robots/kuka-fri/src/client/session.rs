//! One received datagram of the Sunrise session (protocol facts §A): the
//! drops (size, CRC, decoding, identifier, content, stale sequence
//! counter), the missed-cycle accounting from sequence gaps and receive
//! timeouts, the recovery after an outage, the session-state transitions
//! and whether the message is answered (IDLE: never; else every
//! `receiveMultiplier`-th).

use std::net::SocketAddr;

use taskframe_core::robot::{RobotError, RobotEventKind, StateFlags};

use super::FriClient;
use crate::hold::HoldReason;
use crate::proto::{SessionState, MAX_DATAGRAM};
use crate::wire::{self, FrameError};

impl FriClient {
    /// Handles one received datagram (sans I/O; `receive` calls it for each
    /// datagram): checks and decodes it, maps it into the state and decides
    /// whether it is answered. `Ok(true)` when it completes a cycle (a reply
    /// is due, or the session is IDLE), `Ok(false)` when it was dropped
    /// (counted) or is not answered (receive multiplier).
    pub fn handle_datagram(
        &mut self,
        datagram: &[u8],
        from: SocketAddr,
    ) -> Result<bool, RobotError> {
        if datagram.len() > MAX_DATAGRAM {
            self.counters.bad_size += 1;
            return Ok(false);
        }
        if let Err(e) = wire::decode_monitoring(self.format, datagram, &mut self.mon) {
            match e {
                FrameError::Size | FrameError::TooLarge => self.counters.bad_size += 1,
                FrameError::Crc => self.counters.bad_crc += 1,
                FrameError::Decode => self.counters.bad_decode += 1,
                FrameError::Identifier => self.counters.bad_identifier += 1,
            }
            return Ok(false);
        }
        let seq = self.mon.header.sequence_counter;
        if let Some(last) = self.last_ctrl_seq {
            let d = seq.wrapping_sub(last) as i32;
            if d <= 0 {
                self.counters.stale += 1;
                return Ok(false);
            }
        }
        if !self.accept(from)? {
            self.counters.bad_content += 1;
            return Ok(false);
        }
        let mut in_time = self.timeout_missed == 0;
        if let Some(last) = self.last_ctrl_seq {
            // Missed: the sequence gap, less what the receive timeouts
            // already counted while waiting for this message.
            let gap = seq.wrapping_sub(last).wrapping_sub(1);
            let extra = gap.saturating_sub(self.timeout_missed);
            if gap == 0 {
                self.end_missed_run();
            } else {
                in_time = false;
                if extra > 0 {
                    self.note_missed(extra);
                }
            }
        }
        self.timeout_missed = 0;
        // Recovery after an outage: only messages in time count as good
        // cycles (as in the FRI 1.x client).
        if self.session == SessionState::CommandingActive {
            if in_time {
                self.guard.good_cycle(self.state.time, &mut self.events);
            }
        } else {
            self.guard.good_cycles = 0;
        }
        // The hold flags after this message's misses and recovery.
        let commanding = self.session == SessionState::CommandingActive && !self.guard.holding();
        self.state.flags.set(StateFlags::COMMANDING, commanding);
        self.state
            .flags
            .set(StateFlags::HOLDING, self.guard.holding());
        self.state.flags.set(StateFlags::FAULT, self.guard.faulted);
        self.last_ctrl_seq = Some(seq);
        self.counters.received += 1;
        self.rx_count += 1;
        let m = self.p.receive_multiplier as u64;
        if self.session == SessionState::Idle {
            self.reply_due = false;
            return Ok(true);
        }
        if self.rx_count.checked_rem(m) == Some(0) {
            self.reply_due = true;
            return Ok(true);
        }
        Ok(false)
    }

    /// The session-state and quality transitions of an accepted message:
    /// entering COMMANDING_ACTIVE raises `CommandingStarted`; leaving it
    /// raises `CommandingStopped` and, once started, engages the outage
    /// hold; a quality change raises `Quality` (POOR 0 … EXCELLENT 3).
    pub(super) fn transition(&mut self, session: SessionState, quality: i32, time: f64) {
        if session != self.session {
            if session == SessionState::CommandingActive {
                self.events.push(time, RobotEventKind::CommandingStarted);
            } else if self.session == SessionState::CommandingActive {
                self.events.push(time, RobotEventKind::CommandingStopped);
                if self.started {
                    self.engage_hold(HoldReason::Outage);
                }
            }
            self.session = session;
        }
        if quality != self.quality {
            self.quality = quality;
            self.events.push(
                time,
                RobotEventKind::Quality {
                    level: quality.clamp(0, 3) as u8,
                },
            );
        }
    }
}

#[cfg(test)]
mod tests {
    use super::super::test_util::*;
    use super::super::{FriClient, FriParams, OutagePolicy};
    use crate::wire::WireFormat;
    use taskframe_core::robot::{RobotEventKind, StateFlags};

    fn kinds(c: &mut FriClient) -> Vec<RobotEventKind> {
        std::iter::from_fn(|| c.events.pop().map(|e| e.kind)).collect()
    }

    /// Facts §A: drop anything with another identifier; a datagram over
    /// 1500 bytes, a bad CRC or length (2.7) or undecodable bytes are
    /// dropped too, each counted, none accepted.
    #[test]
    fn bad_datagrams_are_dropped_and_counted() {
        let mut c = client(params());
        let cmd_id = Msg {
            id: COMMAND_ID,
            ..Msg::new(1, MONITORING_READY)
        };
        assert!(!feed(&mut c, &cmd_id));
        assert!(!c.handle_datagram(&[0; 1501], from()).unwrap());
        assert!(!c.handle_datagram(&[0xFF; 7], from()).unwrap());
        let n = c.counters();
        assert_eq!(
            (n.bad_identifier, n.bad_size, n.bad_decode, n.received),
            (1, 1, 1, 0)
        );
        let mut c = client(FriParams {
            sdk: "2.7".into(),
            ..params()
        });
        let good = Msg::new(1, MONITORING_READY).datagram(WireFormat::Sdk27);
        let mut crc = good.clone();
        *crc.last_mut().unwrap() ^= 1;
        assert!(!c.handle_datagram(&crc, from()).unwrap());
        let mut len = good.clone();
        len[0] = len[0].wrapping_add(1);
        assert!(!c.handle_datagram(&len, from()).unwrap());
        // A 1.15 datagram is not a 2.7 one.
        let plain = Msg::new(1, MONITORING_READY).datagram(WireFormat::Sdk115);
        assert!(!c.handle_datagram(&plain, from()).unwrap());
        assert!(c.handle_datagram(&good, from()).unwrap());
        let n = c.counters();
        assert_eq!((n.bad_crc, n.received), (1, 1));
        assert!(n.bad_size + n.bad_decode + n.bad_crc >= 3, "{n:?}");
    }

    /// Which session state leads to which client action (facts §A):
    /// reply in MONITORING_WAIT/READY, COMMANDING_WAIT/ACTIVE; in IDLE the
    /// cycle completes (the loop ends) with nothing to send.
    #[test]
    fn every_state_but_idle_is_answered() {
        for (state, due) in [
            (IDLE, false),
            (MONITORING_WAIT, true),
            (MONITORING_READY, true),
            (COMMANDING_WAIT, true),
            (COMMANDING_ACTIVE, true),
        ] {
            let mut c = client(params());
            assert!(feed(&mut c, &Msg::new(10, state)), "state {state}");
            assert_eq!(c.reply_due, due, "state {state}");
            assert_eq!(c.session() as i32, state);
        }
        // An unknown session state (5) is invalid content.
        let mut c = client(params());
        assert!(!feed(&mut c, &Msg::new(1, 5)));
        assert_eq!(c.counters().bad_content, 1);
    }

    /// Facts §A: every `receiveMultiplier`-th message is answered.
    #[test]
    fn receive_multiplier_answers_every_nth() {
        let mut c = client(FriParams {
            receive_multiplier: 3,
            ..params()
        });
        let due: Vec<bool> = (1..=7)
            .map(|s| {
                feed(
                    &mut c,
                    &Msg {
                        multiplier: Some(3),
                        ..Msg::new(s, COMMANDING_ACTIVE)
                    },
                )
            })
            .collect();
        assert_eq!(due, [false, false, true, false, false, true, false]);
        assert_eq!(c.counters().received, 7);
    }

    /// A message not newer than the last accepted one (duplicate,
    /// reordered) is stale; the u32 counter wraps (u32::MAX → 0 is
    /// newer).
    #[test]
    fn stale_messages_are_dropped_and_the_counter_wraps() {
        let mut c = client(params());
        assert!(feed(&mut c, &Msg::new(5, MONITORING_READY)));
        assert!(!feed(&mut c, &Msg::new(5, MONITORING_READY)));
        assert!(!feed(&mut c, &Msg::new(4, MONITORING_READY)));
        assert!(feed(&mut c, &Msg::new(6, MONITORING_READY)));
        assert_eq!((c.counters().stale, c.counters().received), (2, 2));
        let mut c = client(params());
        assert!(feed(&mut c, &Msg::new(u32::MAX, MONITORING_READY)));
        assert!(feed(&mut c, &Msg::new(0, MONITORING_READY)));
        assert_eq!((c.counters().stale, c.counters().missed), (0, 0));
    }

    /// A gap in the controller's counter is that many missed cycles; at
    /// `max_missed` the hold engages (one `MissedCycles`, one
    /// `HoldEngaged`), the next in-time message reports the run's length.
    #[test]
    fn sequence_gaps_are_missed_cycles() {
        let mut c = client(FriParams {
            max_missed: 3,
            ..params()
        });
        feed(&mut c, &Msg::new(1, COMMANDING_ACTIVE));
        // The first message: COMMANDING_ACTIVE and EXCELLENT (3).
        assert_eq!(
            kinds(&mut c),
            [
                RobotEventKind::CommandingStarted,
                RobotEventKind::Quality { level: 3 }
            ]
        );
        assert!(c.state().flags.contains(StateFlags::COMMANDING));
        feed(&mut c, &Msg::new(3, COMMANDING_ACTIVE));
        assert_eq!((c.counters().missed, c.counters().holds), (1, 0));
        feed(&mut c, &Msg::new(6, COMMANDING_ACTIVE));
        assert_eq!((c.counters().missed, c.counters().holds), (3, 1));
        assert_eq!(
            kinds(&mut c),
            [
                RobotEventKind::MissedCycles { count: 3 },
                RobotEventKind::HoldEngaged
            ]
        );
        let f = c.state().flags;
        assert!(f.contains(StateFlags::HOLDING) && !f.contains(StateFlags::COMMANDING));
        // The anchor is the measured q when the hold began.
        assert_eq!(c.anchor.as_slice(), &Q);
        feed(&mut c, &Msg::new(7, COMMANDING_ACTIVE));
        assert_eq!(kinds(&mut c), [RobotEventKind::MissedCycles { count: 3 }]);
    }

    /// Cycles the receive timeouts already counted are not counted again
    /// by the gap the next message shows (the unit form of the loopback
    /// test `outage_missed_cycles_counted_once`).
    #[test]
    fn timeouts_and_gaps_count_once() {
        let mut c = client(params());
        feed(&mut c, &Msg::new(1, COMMANDING_ACTIVE));
        // As `receive` does for 4 periods without a message.
        c.note_missed(4);
        c.timeout_missed = 4;
        feed(&mut c, &Msg::new(6, COMMANDING_ACTIVE));
        assert_eq!(c.counters().missed, 4, "the gap of 4 was counted already");
        assert_eq!(c.timeout_missed, 0);
        feed(&mut c, &Msg::new(8, COMMANDING_ACTIVE));
        assert_eq!(c.counters().missed, 5);
    }

    /// Leaving COMMANDING_ACTIVE once started engages the outage hold;
    /// `recover` resumes after `recover_cycles` in-time cycles in
    /// COMMANDING_ACTIVE, `stop` faults and keeps holding. A quality
    /// change is an event with the facts' level (GOOD 2).
    #[test]
    fn leaving_commanding_holds_then_recovers_or_faults() {
        for policy in [OutagePolicy::Recover, OutagePolicy::Stop] {
            let mut c = client(FriParams {
                recover_cycles: 3,
                on_outage: policy,
                ..params()
            });
            feed(&mut c, &Msg::new(1, MONITORING_READY));
            feed(&mut c, &Msg::new(2, COMMANDING_ACTIVE));
            c.started = true;
            c.events.clear();
            feed(
                &mut c,
                &Msg {
                    quality: GOOD,
                    ..Msg::new(3, MONITORING_READY)
                },
            );
            let mut want = vec![
                RobotEventKind::CommandingStopped,
                RobotEventKind::HoldEngaged,
            ];
            if policy == OutagePolicy::Stop {
                want.push(RobotEventKind::Fault);
            }
            want.push(RobotEventKind::Quality { level: 2 });
            assert_eq!(kinds(&mut c), want, "{policy:?}");
            assert_eq!(c.counters().holds, 1);
            for s in 4..=6 {
                feed(&mut c, &Msg::new(s, COMMANDING_ACTIVE));
            }
            let f = c.state().flags;
            match policy {
                OutagePolicy::Recover => {
                    assert_eq!(
                        kinds(&mut c),
                        [
                            RobotEventKind::CommandingStarted,
                            RobotEventKind::Quality { level: 3 },
                            RobotEventKind::CommandingStarted,
                        ]
                    );
                    assert!(f.contains(StateFlags::COMMANDING));
                    assert!(!f.contains(StateFlags::HOLDING) && !f.contains(StateFlags::FAULT));
                }
                OutagePolicy::Stop => {
                    assert!(f.contains(StateFlags::HOLDING) && f.contains(StateFlags::FAULT));
                    assert!(!f.contains(StateFlags::COMMANDING));
                }
            }
        }
    }

    /// The controller's send period and receive multiplier must be the
    /// recipe's: otherwise the connection fails (not a dropped datagram).
    #[test]
    fn a_different_send_period_or_multiplier_fails() {
        let mut c = client(params());
        let e = c
            .handle_datagram(
                &Msg {
                    send_period: Some(2),
                    ..Msg::new(1, MONITORING_READY)
                }
                .datagram(WireFormat::Sdk115),
                from(),
            )
            .unwrap_err();
        assert!(e.to_string().contains("send period is 2 ms"), "{e}");
        let e = c
            .handle_datagram(
                &Msg {
                    multiplier: Some(4),
                    ..Msg::new(1, MONITORING_READY)
                }
                .datagram(WireFormat::Sdk115),
                from(),
            )
            .unwrap_err();
        assert!(e.to_string().contains("receive multiplier is 4"), "{e}");
    }
}
