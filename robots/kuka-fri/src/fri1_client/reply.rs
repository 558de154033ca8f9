//! The FRI 1.x answer to the pending measurement: the mirror (monitor mode
//! or drives off), the command mapped onto the controller's control
//! strategy (Cartesian impedance, joint position, joint impedance with the
//! torque overlay), or the hold; the header per protocol facts §B.

use nalgebra::Vector6;
use taskframe_core::robot::{CommandFlags, RobotCommand, RobotEventKind};

use super::convert::{command_finite, frame_to_array, wrench_to_fri1};
use super::{
    Fri1Client, CONTROL_CART_IMP, CONTROL_JNT_IMP, CONTROL_POSITION, POWER_ALL_ON, STATE_CMD,
};
use crate::fri1::{
    Command, CMD_SIZE, FLAG_CARTDAMP, FLAG_CARTPOS, FLAG_CARTSTIFF, FLAG_JNTPOS, FLAG_JNTTRQ,
    FLAG_TCPFT,
};
use crate::hold::HoldReason;

impl Fri1Client {
    /// The mirror (facts §B: monitor mode or drives off): jntPos =
    /// cmdJntPos + cmdJntPosFriOffset, cartPos = msrCartPos; where the sum
    /// overflows f32 (two huge finite values) the measured joint position
    /// is sent instead, so nothing non-finite goes on the wire.
    pub(super) fn mirror(&self, c: &mut Command) {
        let m = &self.msr;
        c.cmd_flags = FLAG_JNTPOS | FLAG_CARTPOS;
        for i in 0..7 {
            let q = m.cmd_jnt_pos[i] + m.cmd_jnt_pos_fri_offset[i];
            c.jnt_pos[i] = if q.is_finite() { q } else { m.msr_jnt_pos[i] };
        }
        c.cart_pos = m.msr_cart_pos;
    }

    /// Maps `command` onto the controller's strategy; `Err` = it does not
    /// fit (refused).
    pub(super) fn commanded(
        &mut self,
        command: &RobotCommand,
        c: &mut Command,
    ) -> Result<(), &'static str> {
        let f = command.flags;
        let torque = f.contains(CommandFlags::JOINT_TORQUE);
        match self.msr.robot_state[1] {
            CONTROL_CART_IMP => {
                if !f.contains(CommandFlags::CARTESIAN_IMPEDANCE) {
                    return Err(
                        "FRI 1.x Cartesian impedance mode needs a CARTESIAN_IMPEDANCE command (joint torques: run joint impedance, control 3)",
                    );
                }
                if torque && command.tau.iter().any(|t| *t != 0.0) {
                    return Err("FRI 1.x joint torques need joint impedance mode (control 3)");
                }
                c.cmd_flags = FLAG_CARTPOS | FLAG_CARTSTIFF | FLAG_CARTDAMP;
                c.cart_pos = frame_to_array(&command.pose);
                for i in 0..6 {
                    let kmax = if i < 3 { 5000.0 } else { 300.0 };
                    c.cart_stiffness[i] = command.stiffness[i].clamp(0.0, kmax) as f32;
                    c.cart_damping[i] = command.damping_ratio[i].clamp(0.0, 1.0) as f32;
                }
                if f.contains(CommandFlags::WRENCH) {
                    let (fm, mm) = (self.p.max_force_n, self.p.max_moment_nm);
                    let w = Vector6::from_fn(|i, _| {
                        let l = if i < 3 { fm } else { mm };
                        command.wrench[i].clamp(-l, l)
                    });
                    c.cmd_flags |= FLAG_TCPFT;
                    c.add_tcp_ft = wrench_to_fri1(&w);
                }
                Ok(())
            }
            CONTROL_POSITION => {
                if !f.contains(CommandFlags::JOINT_POSITION) {
                    return Err("FRI 1.x position mode needs a JOINT_POSITION command");
                }
                if torque
                    || f.contains(CommandFlags::WRENCH)
                    || f.contains(CommandFlags::CARTESIAN_IMPEDANCE)
                {
                    return Err(
                        "FRI 1.x position mode takes joint positions only (torques, wrenches and Cartesian impedance need joint impedance, control 3)",
                    );
                }
                c.cmd_flags = FLAG_JNTPOS;
                for i in 0..7 {
                    c.jnt_pos[i] = command.q[i] as f32;
                }
                Ok(())
            }
            CONTROL_JNT_IMP => {
                // As the Sunrise torque overlay: the set point is the
                // command's q with JOINT_POSITION, else the measured q (no
                // spring force of the joint impedance); addJntTrq =
                // τ_cmd + Jᵀ (W + W_imp), W clamped per axis, τ clamped at
                // the model's torque limits.
                c.cmd_flags = FLAG_JNTPOS | FLAG_JNTTRQ;
                let q = if f.contains(CommandFlags::JOINT_POSITION) {
                    command.q
                } else {
                    self.state.q
                };
                let mut w = command.cartesian_wrench(
                    &self.state.pose,
                    &self.state.twist,
                    &self.state.cartesian_inertia,
                );
                for i in 0..6 {
                    let l = if i < 3 {
                        self.p.max_force_n
                    } else {
                        self.p.max_moment_nm
                    };
                    w[i] = w[i].clamp(-l, l);
                }
                let mut tau = self.state.jacobian.tr_mul(&w);
                if torque {
                    tau += command.tau;
                }
                for i in 0..7 {
                    c.jnt_pos[i] = q[i] as f32;
                    let l = self.model.tau_max[i];
                    let sat = tau[i].abs() > l;
                    c.add_jnt_trq[i] = tau[i].clamp(-l, l) as f32;
                    if sat != self.saturated[i] {
                        self.saturated[i] = sat;
                        if sat {
                            self.events.push(
                                self.state.time,
                                RobotEventKind::TorqueSaturated { joint: i as u8 },
                            );
                        }
                    }
                }
                Ok(())
            }
            _ => Err("FRI 1.x control strategy not commandable"),
        }
    }

    /// Builds the answer to the pending measurement for `command` into the
    /// send buffer; `Some(reason)` when the command was refused (the
    /// answer is then the hold).
    pub(super) fn build_reply(&mut self, command: &RobotCommand) -> Option<&'static str> {
        if self.monitor {
            let mut c = Command::default();
            self.mirror(&mut c);
            self.counters.mirrored += 1;
            c.header = Command::answer_header(self.seq, &self.msr);
            c.encode(&mut self.tx);
            self.set_flags();
            return None;
        }
        let mut refused = if command.is_finite() {
            None
        } else {
            Some("non-finite FRI 1.x command")
        };
        let hold_cmd = command.flags.contains(CommandFlags::HOLD);
        // Facts §B: the remote mirrors in monitor mode or with drives off.
        let cmd_mode = self.msr.state == STATE_CMD && self.msr.robot_state[0] == POWER_ALL_ON;
        let mut c = Command::default();
        let mut forwarded = false;
        if cmd_mode && refused.is_none() && !hold_cmd {
            match self.commanded(command, &mut c) {
                Ok(()) => {
                    if self.guard.hold == HoldReason::Command {
                        self.guard.hold = HoldReason::None;
                    }
                    forwarded = self.guard.hold == HoldReason::None;
                }
                Err(e) => refused = Some(e),
            }
        }
        if refused.is_some() || hold_cmd {
            self.engage_hold(HoldReason::Command);
        }
        if forwarded && !command_finite(&c) {
            // Never NaN on the wire (cannot happen for a finite command;
            // kept as the last guard).
            self.engage_hold(HoldReason::Command);
            forwarded = false;
        }
        if !forwarded {
            c = Command::default();
            if cmd_mode {
                self.hold_command(&mut c);
            } else {
                self.mirror(&mut c);
            }
            if !hold_cmd {
                self.counters.mirrored += 1;
            }
        }
        if refused.is_some() {
            self.counters.refused += 1;
            self.events
                .push(self.state.time, RobotEventKind::CommandRefused);
        }
        c.header = Command::answer_header(self.seq, &self.msr);
        c.encode(&mut self.tx);
        self.set_flags();
        refused
    }

    /// Builds the answer to the last accepted measurement for `command`
    /// (sans I/O: encoded into the client's buffer, not sent; the sequence
    /// counter is not advanced). For benches and tests.
    pub fn encode_reply(&mut self, command: &RobotCommand) -> &[u8; CMD_SIZE] {
        self.build_reply(command);
        &self.tx
    }
}

#[cfg(test)]
mod tests {
    use super::super::test_util::*;
    use super::super::{frame_to_array, Fri1Client, Fri1Params};
    use crate::fri1::Command;
    use nalgebra::{Isometry3, Vector3, Vector6};
    use taskframe_core::robot::{CommandFlags, JointVector, RobotCommand, RobotEventKind};

    fn answer(c: &mut Fri1Client, cmd: &RobotCommand) -> Command {
        let b = *c.encode_reply(cmd);
        Command::decode(&b).expect("a valid 376-byte command")
    }

    /// Facts §B: in monitor mode the remote mirrors jntPos = cmdJntPos +
    /// cmdJntPosFriOffset and cartPos = msrCartPos; the header is
    /// sendSeqCount = own counter + 1, reflSeqCount = the measurement's,
    /// packetSize 376, id 0x1005.
    #[test]
    fn monitor_mode_mirrors_the_controller() {
        let mut c = client(params());
        let m = msr(77, MON, CART_IMP);
        feed(&mut c, &m);
        let a = answer(&mut c, &RobotCommand::default());
        assert_eq!(
            (
                a.header.send_seq_count,
                a.header.refl_seq_count,
                a.header.packet_size,
                a.header.datagram_id
            ),
            (1, 77, CMD_SIZE, CMD_ID)
        );
        assert_eq!(a.cmd_flags, JNTPOS | CARTPOS);
        assert_eq!(a.jnt_pos, [0.75; 7]);
        assert_eq!(a.cart_pos, m.msr_cart_pos);
        assert_eq!(c.counters().mirrored, 1);
    }

    /// A mirror sum that overflows f32 sends the measured q instead;
    /// drives off (power ≠ 0x7F) in CMD mirror too.
    #[test]
    fn the_mirror_never_sends_infinity_and_drives_off_mirror() {
        let mut c = client(params());
        let mut m = msr(1, MON, CART_IMP);
        m.cmd_jnt_pos[3] = f32::MAX;
        m.cmd_jnt_pos_fri_offset[3] = f32::MAX;
        feed(&mut c, &m);
        let a = answer(&mut c, &RobotCommand::default());
        assert_eq!(a.jnt_pos[3], Q[3]);
        assert_eq!(a.jnt_pos[0], 0.75);
        let mut c = client(params());
        let mut m = msr(1, CMD, JNT_IMP);
        m.robot_state[0] = 0x3F;
        feed(&mut c, &m);
        let a = answer(&mut c, &RobotCommand::default());
        assert_eq!((a.cmd_flags, a.jnt_pos), (JNTPOS | CARTPOS, [0.75; 7]));
    }

    /// Cartesian impedance: cartPos = x_d (3×4 row-major), K clamped to
    /// [0, 5000] N/m / [0, 300] N·m/rad, ζ to [0, 1], the force loop's
    /// output clamped and reordered (Fx, Fy, Fz, Tz, Ty, Tx) into addTcpFT.
    #[test]
    fn cartesian_impedance_maps_pose_stiffness_damping_and_force() {
        let mut c = client(Fri1Params {
            max_force_n: 150.0,
            max_moment_nm: 20.0,
            ..params()
        });
        feed(&mut c, &msr(1, CMD, CART_IMP));
        let pose = Isometry3::new(Vector3::new(0.5, 0.0, 0.4), Vector3::new(0.0, 0.3, 0.0));
        let cmd = RobotCommand {
            flags: CommandFlags::CARTESIAN_IMPEDANCE | CommandFlags::WRENCH,
            pose,
            stiffness: Vector6::new(6000.0, 100.0, 0.0, 400.0, 50.0, 0.0),
            damping_ratio: Vector6::new(1.5, 0.5, 0.0, 0.7, 0.7, 0.0),
            wrench: Vector6::new(1.0, 2.0, 200.0, 4.0, 5.0, -30.0),
            ..RobotCommand::default()
        };
        let a = answer(&mut c, &cmd);
        assert_eq!(a.cmd_flags, CARTPOS | CARTSTIFF | CARTDAMP | TCPFT);
        assert_eq!(a.cart_pos, frame_to_array(&pose));
        assert_eq!(a.cart_pos[3], 0.5);
        assert_eq!(a.cart_pos[11], 0.4);
        assert_eq!(a.cart_stiffness, [5000.0, 100.0, 0.0, 300.0, 50.0, 0.0]);
        assert_eq!(a.cart_damping, [1.0, 0.5, 0.0, 0.7, 0.7, 0.0]);
        assert_eq!(a.add_tcp_ft, [1.0, 2.0, 150.0, -20.0, 5.0, 4.0]);
        assert_eq!(c.counters().refused, 0);
    }

    /// A command that does not fit the strategy is refused
    /// (`CommandRefused`, counted) and that cycle sends the hold.
    #[test]
    fn commands_not_fitting_the_strategy_are_refused() {
        let torque = RobotCommand {
            flags: CommandFlags::CARTESIAN_IMPEDANCE | CommandFlags::JOINT_TORQUE,
            tau: JointVector::from_element(1.0),
            ..RobotCommand::default()
        };
        let wrench_only = RobotCommand {
            flags: CommandFlags::WRENCH,
            ..RobotCommand::default()
        };
        let pos_with_wrench = RobotCommand {
            flags: CommandFlags::JOINT_POSITION | CommandFlags::WRENCH,
            ..RobotCommand::default()
        };
        let nan = RobotCommand {
            flags: CommandFlags::JOINT_POSITION,
            q: JointVector::from_element(f64::NAN),
            ..RobotCommand::default()
        };
        for (control, cmd, hold_flags) in [
            (
                CART_IMP,
                &torque,
                JNTPOS | CARTPOS | CARTSTIFF | CARTDAMP | TCPFT,
            ),
            (
                CART_IMP,
                &wrench_only,
                JNTPOS | CARTPOS | CARTSTIFF | CARTDAMP | TCPFT,
            ),
            (POSITION, &wrench_only, JNTPOS),
            (POSITION, &pos_with_wrench, JNTPOS),
            (POSITION, &nan, JNTPOS),
            (OTHER, &wrench_only, JNTPOS | CARTPOS),
        ] {
            let mut c = client(params());
            feed(&mut c, &msr(1, CMD, control));
            c.events.clear();
            let a = answer(&mut c, cmd);
            assert_eq!(a.cmd_flags, hold_flags, "control {control}");
            assert_eq!(a.jnt_pos, Q);
            assert_eq!(c.counters().refused, 1);
            let ev: Vec<_> = std::iter::from_fn(|| c.events.pop().map(|e| e.kind)).collect();
            assert_eq!(
                ev,
                [RobotEventKind::HoldEngaged, RobotEventKind::CommandRefused]
            );
        }
    }

    /// Position mode: `JOINT_POSITION` → jntPos only.
    #[test]
    fn position_mode_sends_joint_positions() {
        let mut c = client(params());
        feed(&mut c, &msr(1, CMD, POSITION));
        let cmd = RobotCommand {
            flags: CommandFlags::JOINT_POSITION,
            q: JointVector::from_element(0.5),
            ..RobotCommand::default()
        };
        let a = answer(&mut c, &cmd);
        assert_eq!((a.cmd_flags, a.jnt_pos), (JNTPOS, [0.5; 7]));
        assert_eq!(a.add_jnt_trq, [0.0; 7]);
    }

    /// Joint impedance, as the Sunrise torque overlay: jntPos = the
    /// measured q, addJntTrq = Jᵀ W (W clamped), τ clamped at the model's
    /// effort limit with `TorqueSaturated`.
    #[test]
    fn joint_impedance_sends_the_torque_overlay() {
        let mut c = client(params());
        feed(&mut c, &msr(1, CMD, JNT_IMP));
        c.events.clear();
        let cmd = RobotCommand {
            flags: CommandFlags::WRENCH,
            wrench: Vector6::new(0.0, 0.0, 500.0, 0.0, 0.0, 0.0),
            ..RobotCommand::default()
        };
        let a = answer(&mut c, &cmd);
        assert_eq!(a.cmd_flags, JNTPOS | JNTTRQ);
        assert_eq!(a.jnt_pos, Q);
        let tau = c
            .state()
            .jacobian
            .tr_mul(&Vector6::new(0.0, 0.0, 150.0, 0.0, 0.0, 0.0));
        for i in 0..7 {
            assert!(
                (f64::from(a.add_jnt_trq[i]) - tau[i]).abs() < 1e-4,
                "joint {i}"
            );
        }
        let mut big = JointVector::zeros();
        big[2] = -1e4;
        let a = answer(
            &mut c,
            &RobotCommand {
                flags: CommandFlags::JOINT_TORQUE,
                tau: big,
                ..RobotCommand::default()
            },
        );
        assert_eq!(a.add_jnt_trq[2], -(c.model.tau_max[2] as f32));
        assert_eq!(
            c.events.pop().map(|e| e.kind),
            Some(RobotEventKind::TorqueSaturated { joint: 2 })
        );
    }

    /// Monitoring only: the mirror in command mode too, whatever the
    /// command; never a hold.
    #[test]
    fn monitor_only_always_mirrors() {
        let mut c = client(params());
        c.set_monitor_only(true);
        feed(&mut c, &msr(1, CMD, JNT_IMP));
        let cmd = RobotCommand {
            flags: CommandFlags::JOINT_TORQUE,
            tau: JointVector::from_element(50.0),
            ..RobotCommand::default()
        };
        let a = answer(&mut c, &cmd);
        assert_eq!((a.cmd_flags, a.jnt_pos), (JNTPOS | CARTPOS, [0.75; 7]));
        assert_eq!(a.add_jnt_trq, [0.0; 7]);
        assert!(!c.holding());
    }
}
