//! The Sunrise client's use of the safe hold ([`crate::hold::SafeHold`]):
//! missed cycles counted into the hold, and the hold's anchor (the
//! measured joint positions when it began).

use super::FriClient;
use crate::hold::HoldReason;

impl FriClient {
    /// Counts `n` missed cycles (the hold logic: [`SafeHold::note_missed`](crate::hold::SafeHold::note_missed)).
    pub(super) fn note_missed(&mut self, n: u32) {
        self.counters.missed += u64::from(n);
        if self
            .guard
            .note_missed(n, true, self.state.time, &mut self.events)
        {
            self.hold_began();
        }
    }

    /// An in-time message ends a run of missed cycles.
    pub(super) fn end_missed_run(&mut self) {
        self.guard.end_missed_run(self.state.time, &mut self.events);
    }

    pub(super) fn engage_hold(&mut self, reason: HoldReason) {
        if self.guard.engage(reason, self.state.time, &mut self.events) {
            self.hold_began();
        }
    }

    /// A hold began: its anchor is the measured joint positions.
    pub(super) fn hold_began(&mut self) {
        self.anchor = self.state.q;
        self.counters.holds += 1;
    }
}

#[cfg(test)]
mod tests {
    use super::super::test_util::*;
    use super::super::FriParams;
    use super::*;
    use taskframe_core::robot::RobotEventKind;

    /// A hold anchors at the measured q and is counted once per hold; a
    /// second reason while holding neither re-anchors nor counts; missed
    /// cycles are counted below `max_missed` without holding.
    #[test]
    fn a_hold_anchors_at_the_measured_q_once() {
        let mut c = client(FriParams {
            max_missed: 5,
            ..params()
        });
        feed(&mut c, &Msg::new(1, COMMANDING_ACTIVE));
        c.events.clear();
        c.note_missed(4);
        assert_eq!((c.counters().missed, c.counters().holds), (4, 0));
        assert!(!c.guard.holding());
        c.engage_hold(HoldReason::Command);
        assert_eq!(c.anchor.as_slice(), &Q);
        assert_eq!(c.counters().holds, 1);
        let mut q2 = Q;
        q2[0] += 0.1;
        feed(
            &mut c,
            &Msg {
                q: q2.to_vec(),
                ..Msg::new(2, COMMANDING_ACTIVE)
            },
        );
        // The run of 4 ended (below max_missed: not reported); an outage
        // now escalates the command hold without re-anchoring.
        c.note_missed(5);
        assert_eq!(c.guard.hold, HoldReason::Outage);
        assert_eq!(c.anchor.as_slice(), &Q);
        assert_eq!((c.counters().missed, c.counters().holds), (9, 1));
        let ev: Vec<_> = std::iter::from_fn(|| c.events.pop().map(|e| e.kind)).collect();
        assert_eq!(
            ev,
            [
                RobotEventKind::HoldEngaged,
                RobotEventKind::MissedCycles { count: 5 }
            ]
        );
    }
}
