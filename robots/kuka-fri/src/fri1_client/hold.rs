//! The FRI 1.x client's use of the safe hold ([`crate::hold::SafeHold`]):
//! missed cycles from sequence gaps and from the time without a
//! measurement, the anchor (joint positions and the model's frame for
//! them), and the hold command per control strategy.

use super::convert::frame_to_array;
use super::{
    Fri1Client, CONTROL_CART_IMP, CONTROL_JNT_IMP, CONTROL_POSITION, HOLD_DAMPING,
    HOLD_JNT_STIFFNESS, HOLD_STIFFNESS,
};
use crate::fri1::{
    Command, FLAG_CARTDAMP, FLAG_CARTPOS, FLAG_CARTSTIFF, FLAG_JNTDAMP, FLAG_JNTPOS, FLAG_JNTSTIFF,
    FLAG_JNTTRQ, FLAG_TCPFT,
};
use crate::hold::HoldReason;

impl Fri1Client {
    /// While waiting: counts the periods elapsed since the last
    /// measurement that were not counted yet.
    pub(super) fn note_timeout(&mut self) {
        let Some(t) = self.last_rx else {
            return;
        };
        let expected = (t.elapsed().as_secs_f64() / self.period_s()).floor();
        let expected = expected.min(u32::MAX as f64) as u32;
        let newly = expected.saturating_sub(self.timed_missed);
        if newly > 0 {
            self.timed_missed += newly;
            self.note_missed(newly);
            self.set_flags();
        }
    }

    /// Counts `n` missed cycles (the hold logic: [`SafeHold::note_missed`](crate::hold::SafeHold::note_missed);
    /// armed once the session has started).
    pub(super) fn note_missed(&mut self, n: u32) {
        self.counters.missed += u64::from(n);
        if self
            .guard
            .note_missed(n, self.started, self.state.time, &mut self.events)
        {
            self.hold_began();
        }
    }

    /// An in-time message ends a run of missed cycles.
    pub(super) fn end_missed_run(&mut self) {
        self.guard.end_missed_run(self.state.time, &mut self.events);
    }

    /// The hold anchor: the measured joint positions and the pose the
    /// client model computes from them (task frame = the KRL `$BASE`, as
    /// the commanded poses), not msrCartPos (unchecked without a checksum).
    pub(super) fn set_anchor(&mut self) {
        self.anchor_q = self.msr.msr_jnt_pos;
        self.anchor_cart = frame_to_array(&self.state.pose);
    }

    pub(super) fn engage_hold(&mut self, reason: HoldReason) {
        if self.guard.engage(reason, self.state.time, &mut self.events) {
            self.hold_began();
        }
    }

    /// A hold began: anchor it and count it.
    pub(super) fn hold_began(&mut self) {
        self.set_anchor();
        self.counters.holds += 1;
    }

    /// The safe hold in command mode: the anchor (joint positions and
    /// frame measured when the hold engaged), no additional force/torque,
    /// the hold impedance in Cartesian impedance mode.
    pub(super) fn hold_command(&self, c: &mut Command) {
        c.jnt_pos = self.anchor_q;
        c.cart_pos = self.anchor_cart;
        match self.msr.robot_state[1] {
            CONTROL_CART_IMP => {
                c.cmd_flags =
                    FLAG_JNTPOS | FLAG_CARTPOS | FLAG_CARTSTIFF | FLAG_CARTDAMP | FLAG_TCPFT;
                c.cart_stiffness = HOLD_STIFFNESS;
                c.cart_damping = [HOLD_DAMPING; 6];
                c.add_tcp_ft = [0.0; 6];
            }
            CONTROL_JNT_IMP => {
                c.cmd_flags = FLAG_JNTPOS | FLAG_JNTTRQ | FLAG_JNTSTIFF | FLAG_JNTDAMP;
                c.add_jnt_trq = [0.0; 7];
                c.jnt_stiffness = HOLD_JNT_STIFFNESS;
                c.jnt_damping = [HOLD_DAMPING; 7];
            }
            CONTROL_POSITION => c.cmd_flags = FLAG_JNTPOS,
            _ => c.cmd_flags = FLAG_JNTPOS | FLAG_CARTPOS,
        }
    }
}

#[cfg(test)]
mod tests {
    use super::super::test_util::*;
    use super::super::Fri1Params;
    use crate::fri1::Command;
    use std::time::{Duration, Instant};

    /// The hold per control strategy (flags of facts §B): Cartesian
    /// impedance holds the anchor frame with the hold stiffness, damping
    /// 0.7 and zero force; joint impedance the anchor q with its own joint
    /// stiffness and zero torque; position mode only the joint positions.
    #[test]
    fn the_hold_command_per_strategy() {
        for (control, flags) in [
            (CART_IMP, JNTPOS | CARTPOS | CARTSTIFF | CARTDAMP | TCPFT),
            (JNT_IMP, JNTPOS | JNTTRQ | JNTSTIFF | JNTDAMP),
            (POSITION, JNTPOS),
            (OTHER, JNTPOS | CARTPOS),
        ] {
            let mut c = client(params());
            feed(&mut c, &msr(1, CMD, control));
            c.set_anchor();
            let mut cmd = Command {
                add_jnt_trq: [9.0; 7],
                ..Command::default()
            };
            c.hold_command(&mut cmd);
            assert_eq!(cmd.cmd_flags, flags, "control {control}");
            assert_eq!(cmd.jnt_pos, Q);
            assert_eq!(
                cmd.cart_pos,
                crate::fri1_client::frame_to_array(&c.state().pose)
            );
            match control {
                CART_IMP => {
                    assert_eq!(
                        cmd.cart_stiffness,
                        [2000.0, 2000.0, 2000.0, 200.0, 200.0, 200.0]
                    );
                    assert_eq!(cmd.cart_damping, [0.7; 6]);
                    assert_eq!(cmd.add_tcp_ft, [0.0; 6]);
                }
                JNT_IMP => {
                    assert_eq!(
                        cmd.jnt_stiffness,
                        [1000.0, 1000.0, 1000.0, 1000.0, 300.0, 300.0, 300.0]
                    );
                    assert_eq!(cmd.jnt_damping, [0.7; 7]);
                    assert_eq!(cmd.add_jnt_trq, [0.0; 7]);
                }
                _ => {}
            }
        }
    }

    /// While waiting, the periods elapsed since the last measurement are
    /// missed cycles, each counted once; `max_missed` of them hold once
    /// the session has started (not before).
    #[test]
    fn timeouts_count_elapsed_periods_once() {
        let mut c = client(Fri1Params {
            max_missed: 10,
            ..params()
        });
        feed(&mut c, &msr(1, CMD, JNT_IMP));
        let Some(t) = Instant::now().checked_sub(Duration::from_millis(20)) else {
            return;
        };
        c.last_rx = Some(t);
        c.note_timeout();
        let first = c.timed_missed;
        assert!(first >= 20, "{first}");
        assert_eq!(c.counters().missed, u64::from(first));
        assert_eq!(c.counters().holds, 0, "not armed before start");
        c.started = true;
        c.note_timeout();
        assert!(c.timed_missed >= first);
        assert_eq!(c.counters().missed, u64::from(c.timed_missed));
        c.note_missed(1);
        assert_eq!(c.counters().holds, 1);
        assert!(c.holding());
    }
}
