//! The reply (command message) to the last accepted monitoring message, per
//! session state (the table in [`super`]): header counters, joint set
//! point, and the overlay (torque or wrench) clamped at the limits; built
//! without allocating (the optional fields move between the message and
//! spares).

use nalgebra::Vector6;
use taskframe_core::robot::{CommandFlags, JointVector, RobotCommand, RobotError, RobotEventKind};

use super::{FriClient, OverlayMode};
use crate::hold::HoldReason;
use crate::proto::{self, MessageCommandData, SessionState};
use crate::wire;

impl FriClient {
    /// Fills the reply to the last monitoring message into `self.tx`.
    pub(super) fn build_reply(
        &mut self,
        command: &RobotCommand,
        refused: bool,
    ) -> Result<(), RobotError> {
        if self.monitor {
            return self.build_monitor_reply();
        }
        let hold_cmd = refused || command.flags.contains(CommandFlags::HOLD);
        if hold_cmd {
            self.engage_hold(HoldReason::Command);
        } else if self.guard.hold == HoldReason::Command {
            self.guard.hold = HoldReason::None;
        }
        let active = self.session == SessionState::CommandingActive;
        let overlay_on = active && self.guard.hold == HoldReason::None;
        let torque_mode = self.p.overlay == OverlayMode::Torque;
        // Joint set point.
        let q_set = match self.session {
            SessionState::CommandingActive => {
                if self.guard.holding() {
                    self.anchor
                } else if command.flags.contains(CommandFlags::JOINT_POSITION) {
                    command.q
                } else {
                    self.state.q
                }
            }
            _ => self.mirror,
        };
        // Overlay.
        let mut tau = JointVector::zeros();
        let mut w = Vector6::zeros();
        if overlay_on {
            w = command.cartesian_wrench(
                &self.state.pose,
                &self.state.twist,
                &self.state.cartesian_inertia,
            );
            for i in 0..6 {
                let lim = if i < 3 {
                    self.p.max_force_n
                } else {
                    self.p.max_moment_nm
                };
                w[i] = w[i].clamp(-lim, lim);
            }
            if torque_mode {
                tau = self.state.jacobian.tr_mul(&w);
                if command.flags.contains(CommandFlags::JOINT_TORQUE) {
                    tau += command.tau;
                }
                for i in 0..7 {
                    let lim = self.model.tau_max[i];
                    let sat = tau[i].abs() > lim;
                    tau[i] = tau[i].clamp(-lim, lim);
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
            }
        }
        // Never NaN: fall back to the hold on any non-finite value.
        let finite = q_set.iter().all(|v| v.is_finite())
            && tau.iter().all(|v| v.is_finite())
            && w.iter().all(|v| v.is_finite());
        let (q_set, tau, w) = if finite {
            (q_set, tau, w)
        } else {
            self.engage_hold(HoldReason::Command);
            (self.anchor, JointVector::zeros(), Vector6::zeros())
        };
        let send_torque = torque_mode
            && matches!(
                self.session,
                SessionState::CommandingWait | SessionState::CommandingActive
            );
        let send_wrench = !torque_mode
            && matches!(
                self.session,
                SessionState::CommandingWait | SessionState::CommandingActive
            );
        self.cmd.header.sequence_counter = self.seq;
        self.cmd.header.reflected_sequence_counter = self.last_ctrl_seq.unwrap_or(0);
        let cd = self
            .cmd
            .command_data
            .get_or_insert_with(MessageCommandData::default);
        proto::set_values(&mut cd.joint_position, q_set.as_slice());
        // Present/absent without allocating: move between the message and
        // the spares.
        if send_torque {
            if cd.joint_torque.is_none() {
                cd.joint_torque = self.spare_torque.take();
            }
            proto::set_values(&mut cd.joint_torque, tau.as_slice());
        } else if cd.joint_torque.is_some() {
            self.spare_torque = cd.joint_torque.take();
        }
        if send_wrench {
            if cd.cartesian_wrench_feed_forward.is_none() {
                cd.cartesian_wrench_feed_forward = self.spare_wrench.take();
            }
            proto::set_elements(&mut cd.cartesian_wrench_feed_forward, w.as_slice());
        } else if cd.cartesian_wrench_feed_forward.is_some() {
            self.spare_wrench = cd.cartesian_wrench_feed_forward.take();
        }
        wire::frame(self.format, &self.cmd, &mut self.tx)
            .map_err(|e| RobotError::Connection(e.to_string()))?;
        Ok(())
    }

    /// The monitoring-only reply: the mirror (the measured q in commanding)
    /// and a zero overlay in COMMANDING_WAIT/ACTIVE.
    pub(super) fn build_monitor_reply(&mut self) -> Result<(), RobotError> {
        let commanding = matches!(
            self.session,
            SessionState::CommandingWait | SessionState::CommandingActive
        );
        let q_set = if self.session == SessionState::CommandingActive {
            self.state.q
        } else {
            self.mirror
        };
        let torque_mode = self.p.overlay == OverlayMode::Torque;
        self.cmd.header.sequence_counter = self.seq;
        self.cmd.header.reflected_sequence_counter = self.last_ctrl_seq.unwrap_or(0);
        let cd = self
            .cmd
            .command_data
            .get_or_insert_with(MessageCommandData::default);
        proto::set_values(&mut cd.joint_position, q_set.as_slice());
        if commanding && torque_mode {
            if cd.joint_torque.is_none() {
                cd.joint_torque = self.spare_torque.take();
            }
            proto::set_values(&mut cd.joint_torque, &[0.0; 7]);
        } else if cd.joint_torque.is_some() {
            self.spare_torque = cd.joint_torque.take();
        }
        if commanding && !torque_mode {
            if cd.cartesian_wrench_feed_forward.is_none() {
                cd.cartesian_wrench_feed_forward = self.spare_wrench.take();
            }
            proto::set_elements(&mut cd.cartesian_wrench_feed_forward, &[0.0; 6]);
        } else if cd.cartesian_wrench_feed_forward.is_some() {
            self.spare_wrench = cd.cartesian_wrench_feed_forward.take();
        }
        wire::frame(self.format, &self.cmd, &mut self.tx)
            .map_err(|e| RobotError::Connection(e.to_string()))?;
        Ok(())
    }

    /// Builds the reply to the last accepted monitoring message for
    /// `command` (sans I/O: encoded into the client's buffer, not sent; the
    /// sequence counter is not advanced). For benches and tests.
    pub fn encode_reply(&mut self, command: &RobotCommand) -> Result<&[u8], RobotError> {
        let refused = !command.is_finite();
        self.build_reply(command, refused)?;
        Ok(&self.tx)
    }
}

#[cfg(test)]
mod tests {
    use super::super::test_util::*;
    use super::super::{FriClient, FriParams, OverlayMode};
    use crate::proto::{FriCommandMessage, MessageCommandData};
    use crate::wire::{self, WireFormat};
    use nalgebra::{Translation3, Vector6};
    use taskframe_core::robot::{CommandFlags, JointVector, RobotCommand, RobotEventKind};

    /// The reply to the last message for `command`, decoded as the
    /// controller would (identifier 0x34001 checked).
    fn reply(c: &mut FriClient, command: &RobotCommand) -> FriCommandMessage {
        let format = c.format;
        let bytes = c.encode_reply(command).expect("encodes").to_vec();
        let mut m = FriCommandMessage::default();
        wire::decode_command(format, &bytes, &mut m).expect("a valid command message");
        assert_eq!(m.header.message_identifier, COMMAND_ID);
        m
    }

    fn data(m: &FriCommandMessage) -> &MessageCommandData {
        m.command_data.as_ref().expect("command data")
    }

    fn q(m: &FriCommandMessage) -> Vec<f64> {
        data(m)
            .joint_position
            .as_ref()
            .expect("joint positions")
            .value
            .clone()
    }

    fn torque(m: &FriCommandMessage) -> Option<Vec<f64>> {
        data(m).joint_torque.as_ref().map(|t| t.value.clone())
    }

    fn wrench(m: &FriCommandMessage) -> Option<Vec<f64>> {
        data(m)
            .cartesian_wrench_feed_forward
            .as_ref()
            .map(|w| w.element.clone())
    }

    fn wrench_cmd(w: [f64; 6]) -> RobotCommand {
        RobotCommand {
            flags: CommandFlags::WRENCH,
            wrench: Vector6::from_row_slice(&w),
            ..RobotCommand::default()
        }
    }

    /// Facts §A: own sequence counter from 0, the message's counter
    /// reflected; in MONITORING_WAIT/READY the joint positions mirror the
    /// ipo position and no overlay is sent, whatever the command.
    #[test]
    fn monitoring_replies_mirror_without_overlay() {
        for state in [MONITORING_WAIT, MONITORING_READY] {
            let mut c = client(params());
            feed(
                &mut c,
                &Msg {
                    ipo_q: vec![0.2; 7],
                    ..Msg::new(41, state)
                },
            );
            let m = reply(&mut c, &wrench_cmd([0.0, 0.0, 30.0, 0.0, 0.0, 0.0]));
            assert_eq!(
                (
                    m.header.sequence_counter,
                    m.header.reflected_sequence_counter
                ),
                (0, 41)
            );
            assert_eq!(q(&m), [0.2; 7]);
            assert_eq!((torque(&m), wrench(&m)), (None, None), "state {state}");
        }
    }

    /// COMMANDING_WAIT: the mirror and a zero overlay (facts §A: in torque
    /// mode torques are also sent while COMMANDING_WAIT).
    #[test]
    fn commanding_wait_sends_a_zero_overlay() {
        for (overlay, t, w) in [
            (OverlayMode::Torque, Some(vec![0.0; 7]), None),
            (OverlayMode::Wrench, None, Some(vec![0.0; 6])),
        ] {
            let mut c = client(FriParams {
                overlay,
                ..params()
            });
            feed(
                &mut c,
                &Msg {
                    commanded_q: vec![0.3; 7],
                    ..Msg::new(2, COMMANDING_WAIT)
                },
            );
            let m = reply(&mut c, &wrench_cmd([0.0, 0.0, 30.0, 0.0, 0.0, 0.0]));
            assert_eq!(q(&m), [0.3; 7]);
            assert_eq!((torque(&m), wrench(&m)), (t, w), "{overlay:?}");
        }
    }

    /// COMMANDING_ACTIVE, torque overlay: τ = Jᵀ W with W clamped per axis
    /// at `max_force_n` / `max_moment_nm`, joint positions the measured q
    /// (or the command's with JOINT_POSITION), no wrench field.
    #[test]
    fn the_torque_overlay_is_jt_w_clamped() {
        let mut c = client(FriParams {
            max_force_n: 150.0,
            max_moment_nm: 20.0,
            ..params()
        });
        feed(&mut c, &Msg::new(1, COMMANDING_ACTIVE));
        let m = reply(&mut c, &wrench_cmd([0.0, 0.0, 1000.0, 0.0, 0.0, -50.0]));
        let w = Vector6::new(0.0, 0.0, 150.0, 0.0, 0.0, -20.0);
        let tau = c.state().jacobian.tr_mul(&w);
        let sent = torque(&m).expect("torques");
        for i in 0..7 {
            assert!((sent[i] - tau[i]).abs() < 1e-9, "joint {i}");
        }
        assert_eq!(q(&m), Q);
        assert_eq!(wrench(&m), None);
        let with_q = RobotCommand {
            flags: CommandFlags::JOINT_POSITION,
            q: JointVector::from_element(0.5),
            ..RobotCommand::default()
        };
        let m = reply(&mut c, &with_q);
        assert_eq!(q(&m), [0.5; 7]);
        assert_eq!(torque(&m), Some(vec![0.0; 7]));
    }

    /// Cartesian impedance is computed by the client: 1 cm error along x
    /// at K = 1000 N/m (ζ = 0, at rest) is W = (10, 0, 0, 0, 0, 0) N, sent
    /// as Jᵀ W.
    #[test]
    fn impedance_is_turned_into_joint_torques() {
        let mut c = client(params());
        feed(&mut c, &Msg::new(1, COMMANDING_ACTIVE));
        let s = *c.state();
        let cmd = RobotCommand {
            flags: CommandFlags::CARTESIAN_IMPEDANCE,
            pose: Translation3::new(0.01, 0.0, 0.0) * s.pose,
            stiffness: Vector6::new(1000.0, 0.0, 0.0, 0.0, 0.0, 0.0),
            ..RobotCommand::default()
        };
        let sent = torque(&reply(&mut c, &cmd)).expect("torques");
        let tau = s
            .jacobian
            .tr_mul(&Vector6::new(10.0, 0.0, 0.0, 0.0, 0.0, 0.0));
        for i in 0..7 {
            assert!((sent[i] - tau[i]).abs() < 1e-9, "joint {i}");
        }
    }

    /// τ beyond the model's effort limit is clamped there and raises one
    /// `TorqueSaturated` per joint and episode.
    #[test]
    fn joint_torques_are_clamped_at_the_effort_limit() {
        let mut c = client(params());
        feed(&mut c, &Msg::new(1, COMMANDING_ACTIVE));
        c.events.clear();
        let mut tau = JointVector::zeros();
        tau[0] = 1e4;
        tau[6] = -1e4;
        let cmd = RobotCommand {
            flags: CommandFlags::JOINT_TORQUE,
            tau,
            ..RobotCommand::default()
        };
        let lim = c.model.tau_max;
        for _ in 0..2 {
            let sent = torque(&reply(&mut c, &cmd)).expect("torques");
            assert_eq!(sent[0], lim[0]);
            assert_eq!(sent[6], -lim[6]);
            assert!(sent[1..6].iter().all(|v| *v == 0.0));
        }
        let ev: Vec<_> = std::iter::from_fn(|| c.events.pop().map(|e| e.kind)).collect();
        assert_eq!(
            ev,
            [
                RobotEventKind::TorqueSaturated { joint: 0 },
                RobotEventKind::TorqueSaturated { joint: 6 }
            ]
        );
    }

    /// Wrench overlay in COMMANDING_ACTIVE: the wrench (clamped) and the
    /// joint positions (facts §A: always sent when commanding), no
    /// torques.
    #[test]
    fn the_wrench_overlay_sends_w_and_joint_positions() {
        let mut c = client(FriParams {
            overlay: OverlayMode::Wrench,
            ..params()
        });
        feed(&mut c, &Msg::new(1, COMMANDING_ACTIVE));
        let m = reply(&mut c, &wrench_cmd([1.0, -2.0, 300.0, 0.1, 0.2, 25.0]));
        assert_eq!(wrench(&m), Some(vec![1.0, -2.0, 150.0, 0.1, 0.2, 20.0]));
        assert_eq!(torque(&m), None);
        assert_eq!(q(&m), Q);
    }

    /// A non-finite command (or HOLD) holds: the anchor (the measured q
    /// when the hold began) and a zero overlay, nothing non-finite sent;
    /// the next accepted command releases a command hold.
    #[test]
    fn a_refused_or_hold_command_holds_at_the_anchor() {
        for bad in [
            RobotCommand {
                flags: CommandFlags::JOINT_TORQUE,
                tau: JointVector::from_element(f64::NAN),
                ..RobotCommand::default()
            },
            RobotCommand {
                flags: CommandFlags::HOLD | CommandFlags::WRENCH,
                wrench: Vector6::new(0.0, 0.0, 40.0, 0.0, 0.0, 0.0),
                ..RobotCommand::default()
            },
        ] {
            let mut c = client(params());
            feed(&mut c, &Msg::new(1, COMMANDING_ACTIVE));
            let mut q2 = Q;
            q2[2] += 0.01;
            let m = reply(&mut c, &bad);
            assert_eq!(q(&m), Q);
            assert_eq!(torque(&m), Some(vec![0.0; 7]));
            assert!(c.guard.holding());
            // Still held: the anchor, not the new measured q.
            feed(
                &mut c,
                &Msg {
                    q: q2.to_vec(),
                    ..Msg::new(2, COMMANDING_ACTIVE)
                },
            );
            assert_eq!(q(&reply(&mut c, &bad)), Q);
            let m = reply(&mut c, &RobotCommand::default());
            assert!(!c.guard.holding());
            assert_eq!(q(&m), q2);
        }
    }

    /// Monitoring only never moves the arm: the measured q and a zero
    /// overlay in COMMANDING_ACTIVE, whatever the command; no hold.
    #[test]
    fn monitor_only_never_commands() {
        let mut c = client(params());
        c.set_monitor_only(true);
        feed(&mut c, &Msg::new(1, COMMANDING_ACTIVE));
        let cmd = RobotCommand {
            flags: CommandFlags::JOINT_POSITION | CommandFlags::JOINT_TORQUE,
            q: JointVector::from_element(1.0),
            tau: JointVector::from_element(30.0),
            ..RobotCommand::default()
        };
        let m = reply(&mut c, &cmd);
        assert_eq!(q(&m), Q);
        assert_eq!(torque(&m), Some(vec![0.0; 7]));
        assert!(!c.guard.holding());
    }

    /// CRC-32 of the zlib polynomial, bit by bit (reflected 0xEDB88320).
    fn crc32(bytes: &[u8]) -> u32 {
        let mut c = !0u32;
        for &b in bytes {
            c ^= u32::from(b);
            for _ in 0..8 {
                c = if c & 1 != 0 {
                    (c >> 1) ^ 0xEDB8_8320
                } else {
                    c >> 1
                };
            }
        }
        !c
    }

    /// Facts §A, SDK 2.7: a little-endian u32 length, the message, then the
    /// little-endian CRC-32 of the message bytes.
    #[test]
    fn sdk27_replies_carry_length_and_crc() {
        assert_eq!(crc32(b"123456789"), 0xCBF4_3926, "the standard check value");
        let mut c = client(FriParams {
            sdk: "2.7".into(),
            ..params()
        });
        let d = Msg::new(3, MONITORING_READY).datagram(WireFormat::Sdk27);
        assert!(c.handle_datagram(&d, from()).unwrap());
        let b = c.encode_reply(&RobotCommand::default()).unwrap().to_vec();
        let n = b.len();
        let len = u32::from_le_bytes([b[0], b[1], b[2], b[3]]) as usize;
        assert_eq!(len, n - 8);
        let crc = u32::from_le_bytes([b[n - 4], b[n - 3], b[n - 2], b[n - 1]]);
        assert_eq!(crc, crc32(&b[4..n - 4]));
    }
}
