//! The safe-hold bookkeeping shared by the Sunrise and the FRI 1.x clients
//! (docs/fri.md, "Safe hold"): runs of consecutive missed cycles, the hold
//! and its reason, the fault of `on_outage = "stop"`, and the recovery
//! after `recover_cycles` good cycles. Each client keeps its own anchor
//! (what it commands while holding) and counters; this module decides when
//! to hold and raises the events. Allocation-free.

use taskframe_core::robot::{EventQueue, RobotEventKind};

use crate::client::OutagePolicy;

/// Why the client holds.
#[derive(Debug, Clone, Copy, PartialEq, Eq)]
pub(crate) enum HoldReason {
    /// Not holding.
    None,
    /// Missed cycles or the session left command mode; released by
    /// `recover_cycles` good cycles (`recover`) or never (`stop`).
    Outage,
    /// A refused command or the executor's HOLD; released by the next
    /// accepted command.
    Command,
}

/// The hold state machine of one client session.
#[derive(Debug, Clone)]
pub(crate) struct SafeHold {
    max_missed: u32,
    on_outage: OutagePolicy,
    recover_cycles: u32,
    /// Consecutive missed cycles of the current run.
    pub(crate) consecutive_missed: u32,
    /// Good (in-time, command mode) cycles since the last miss.
    pub(crate) good_cycles: u32,
    /// The current hold.
    pub(crate) hold: HoldReason,
    /// `on_outage = "stop"` after an outage: held for the session.
    pub(crate) faulted: bool,
    /// The current run of misses engaged the hold (and was reported).
    run_engaged: bool,
}

impl SafeHold {
    /// A session that is not holding.
    pub(crate) fn new(max_missed: u32, on_outage: OutagePolicy, recover_cycles: u32) -> SafeHold {
        SafeHold {
            max_missed,
            on_outage,
            recover_cycles,
            consecutive_missed: 0,
            good_cycles: 0,
            hold: HoldReason::None,
            faulted: false,
            run_engaged: false,
        }
    }

    /// Back to not holding (a new session).
    pub(crate) fn reset(&mut self) {
        self.consecutive_missed = 0;
        self.good_cycles = 0;
        self.hold = HoldReason::None;
        self.faulted = false;
        self.run_engaged = false;
    }

    /// Counts `n` missed cycles. When the run reaches `max_missed` (and
    /// `armed`: the session has started) it raises one `MissedCycles`
    /// event — the run's total follows when it ends
    /// ([`SafeHold::end_missed_run`]), so a long outage does not flood the
    /// event queue — and engages the outage hold. `true` when a hold began.
    pub(crate) fn note_missed(
        &mut self,
        n: u32,
        armed: bool,
        time: f64,
        events: &mut EventQueue,
    ) -> bool {
        self.consecutive_missed = self.consecutive_missed.saturating_add(n);
        self.good_cycles = 0;
        if !armed || self.consecutive_missed < self.max_missed {
            return false;
        }
        if !self.run_engaged {
            self.run_engaged = true;
            events.push(
                time,
                RobotEventKind::MissedCycles {
                    count: self.consecutive_missed,
                },
            );
        }
        self.engage(HoldReason::Outage, time, events)
    }

    /// An in-time message ends a run of missed cycles; a run that engaged
    /// the hold is reported with its length (`MissedCycles`).
    pub(crate) fn end_missed_run(&mut self, time: f64, events: &mut EventQueue) {
        if self.run_engaged {
            self.run_engaged = false;
            events.push(
                time,
                RobotEventKind::MissedCycles {
                    count: self.consecutive_missed,
                },
            );
        }
        self.consecutive_missed = 0;
    }

    /// Engages (or escalates to) a hold: `HoldEngaged` when one begins
    /// (`true`: the caller sets its anchor and counts it), an outage
    /// overrides a command hold, and with `on_outage = "stop"` an outage
    /// faults the session once (`Fault`).
    pub(crate) fn engage(
        &mut self,
        reason: HoldReason,
        time: f64,
        events: &mut EventQueue,
    ) -> bool {
        let began = self.hold == HoldReason::None;
        if began {
            events.push(time, RobotEventKind::HoldEngaged);
        }
        if reason == HoldReason::Outage || began {
            self.hold = reason;
        }
        if reason == HoldReason::Outage && self.on_outage == OutagePolicy::Stop && !self.faulted {
            self.faulted = true;
            events.push(time, RobotEventKind::Fault);
        }
        began
    }

    /// One good cycle (in time, in command mode): after `recover_cycles`
    /// of them an outage hold is released (`recover`;
    /// `CommandingStarted`).
    pub(crate) fn good_cycle(&mut self, time: f64, events: &mut EventQueue) {
        self.good_cycles = self.good_cycles.saturating_add(1);
        if self.hold == HoldReason::Outage
            && self.on_outage == OutagePolicy::Recover
            && self.good_cycles >= self.recover_cycles
        {
            // The run of misses itself ends (and is reported) with the
            // next in-time message (`end_missed_run`).
            self.hold = HoldReason::None;
            events.push(time, RobotEventKind::CommandingStarted);
        }
    }

    /// Holding for any reason.
    pub(crate) fn holding(&self) -> bool {
        self.hold != HoldReason::None
    }
}

#[cfg(test)]
mod tests {
    use super::*;

    fn kinds(q: &mut EventQueue) -> Vec<RobotEventKind> {
        std::iter::from_fn(|| q.pop().map(|e| e.kind)).collect()
    }

    /// A 100-cycle run counted in 20 slices of 5 with max_missed 10: one
    /// `MissedCycles` at 10, `HoldEngaged` once; its end reports 100;
    /// `recover` releases after recover_cycles good cycles, `stop` faults.
    #[test]
    fn a_long_run_raises_few_events_and_recovers_or_faults() {
        let mut q = EventQueue::default();
        let mut h = SafeHold::new(10, OutagePolicy::Recover, 3);
        let began: Vec<bool> = (0..20)
            .map(|_| h.note_missed(5, true, 0.0, &mut q))
            .collect();
        assert_eq!(began.iter().filter(|b| **b).count(), 1);
        assert!(began[1], "the hold begins when the run reaches 10");
        h.end_missed_run(0.1, &mut q);
        assert_eq!(
            kinds(&mut q),
            [
                RobotEventKind::MissedCycles { count: 10 },
                RobotEventKind::HoldEngaged,
                RobotEventKind::MissedCycles { count: 100 },
            ]
        );
        for _ in 0..2 {
            h.good_cycle(0.2, &mut q);
        }
        assert!(h.holding());
        h.good_cycle(0.2, &mut q);
        assert!(!h.holding());
        assert_eq!(kinds(&mut q), [RobotEventKind::CommandingStarted]);
        // Not armed (before the session started): counted, no hold.
        assert!(!h.note_missed(50, false, 0.3, &mut q));
        assert!(!h.holding());
        let mut h = SafeHold::new(10, OutagePolicy::Stop, 3);
        assert!(h.note_missed(10, true, 0.0, &mut q));
        for _ in 0..10 {
            h.good_cycle(0.1, &mut q);
        }
        assert!(h.holding() && h.faulted);
        assert_eq!(
            kinds(&mut q),
            [
                RobotEventKind::MissedCycles { count: 10 },
                RobotEventKind::HoldEngaged,
                RobotEventKind::Fault,
            ]
        );
    }
}
