//! The client loop: [`RobotBackend`] for [`FriClient`] (start: answer until
//! COMMANDING_ACTIVE; read_state: receive one cycle; write_command: answer
//! it; stop: answer with the hold), and the plugin registration of
//! `kuka-fri` (`sdk = "fri1"` builds the FRI 1.x client).

use nalgebra::Isometry3;
use std::time::Instant;
use taskframe_core::params::PluginParams;
use taskframe_core::plugin::BuildContext;
use taskframe_core::registry::PluginEntry;
use taskframe_core::robot::{
    CommandFlags, RobotBackend, RobotCommand, RobotError, RobotEvent, RobotEventKind, RobotInfo,
    RobotState, StateFlags,
};
use taskframe_core::RecipeError;

use super::{send_datagram, FriClient, FriParams, OverlayMode, FRI_DOCS};
use crate::model::isometry;
use crate::proto::SessionState;

impl FriClient {
    /// Fills and sends the reply to the last monitoring message.
    pub(super) fn reply(
        &mut self,
        command: &RobotCommand,
        refused: bool,
    ) -> Result<(), RobotError> {
        self.build_reply(command, refused)?;
        let (Some(sock), Some(peer)) = (&self.socket, self.peer) else {
            return Err(RobotError::NotStarted("kuka-fri"));
        };
        let sent = send_datagram(sock, peer, &self.tx)?;
        self.seq = self.seq.wrapping_add(1);
        if sent {
            self.counters.sent += 1;
        } else {
            // The controller misses this cycle's answer.
            self.counters.send_failed += 1;
            self.note_missed(1);
        }
        if let Some(t) = self.rx_at.take() {
            self.handling.record(t.elapsed());
        }
        self.reply_due = false;
        // Refresh the flags for the hold decided in this reply.
        self.state
            .flags
            .set(StateFlags::HOLDING, self.guard.holding());
        Ok(())
    }
}

/// The controller closed the session (a message in IDLE).
fn session_closed() -> RobotError {
    RobotError::SessionClosed("the controller closed the FRI session (IDLE)".into())
}

impl RobotBackend for FriClient {
    fn task_frame_in_base(&self) -> Option<Isometry3<f64>> {
        Some(isometry(self.p.task_frame_xyz, self.p.task_frame_rpy))
    }

    fn info(&self) -> RobotInfo {
        RobotInfo {
            name: "kuka-fri",
            n_joints: 7,
            period: self.period() * self.p.receive_multiplier as f64,
            simulated: false,
            q_min: self.model.q_min,
            q_max: self.model.q_max,
            qd_max: self.model.qd_max,
            tau_max: self.model.tau_max,
        }
    }

    /// Binds, then answers the controller (monitoring replies) until the
    /// session is COMMANDING_ACTIVE; the first state is that message's.
    fn start(&mut self, state: &mut RobotState) -> Result<(), RobotError> {
        self.bind().map_err(|e| {
            RobotError::Connection(format!("bind {}:{}: {e}", self.p.bind, self.p.port))
        })?;
        if let Some(rt) = &self.p.realtime {
            rt.apply()
                .map_err(|m| RobotError::Fault(format!("realtime: {m}")))?;
        }
        self.started = false;
        self.guard.reset();
        self.events.clear();
        let deadline = crate::client::deadline_after(self.p.connect_timeout_s);
        let idle = RobotCommand::default();
        loop {
            if Instant::now() >= deadline {
                if self.monitor {
                    return Err(RobotError::Connection(format!(
                        "no FRI controller answered on {}:{} within {} s (`connect_timeout_s`): is the robot application (or `taskframe fri-emulator`) running and sending to this address?",
                        self.p.bind, self.p.port, self.p.connect_timeout_s
                    )));
                }
                return Err(RobotError::Connection(format!(
                    "the controller did not reach COMMANDING_ACTIVE within {} s (session {:?})",
                    self.p.connect_timeout_s, self.session
                )));
            }
            match self.receive() {
                Ok(()) => {}
                Err(RobotError::Connection(_)) if self.last_ctrl_seq.is_none() => continue,
                Err(e) => return Err(e),
            }
            if self.session == SessionState::CommandingActive {
                break;
            }
            if self.session == SessionState::Idle && self.last_ctrl_seq.is_some() {
                return Err(session_closed());
            }
            if self.monitor && self.last_ctrl_seq.is_some() {
                break;
            }
            if self.reply_due {
                self.reply(&idle, false)?;
            }
        }
        self.guard.reset();
        self.events.clear();
        self.events
            .push(self.state.time, RobotEventKind::CommandingStarted);
        self.started = true;
        self.state.flags.set(StateFlags::COMMANDING, !self.monitor);
        *state = self.state;
        Ok(())
    }

    fn read_state(&mut self, state: &mut RobotState) -> Result<(), RobotError> {
        if !self.started {
            return Err(RobotError::NotStarted("kuka-fri"));
        }
        self.receive()?;
        *state = self.state;
        if self.session == SessionState::Idle {
            // The robot application ended the FRI session: nothing more
            // comes, nothing is answered.
            self.started = false;
            return Err(session_closed());
        }
        Ok(())
    }

    fn write_command(&mut self, command: &RobotCommand) -> Result<(), RobotError> {
        if !self.started {
            return Err(RobotError::NotStarted("kuka-fri"));
        }
        let refused = !command.is_finite()
            || (self.p.overlay == OverlayMode::Wrench
                && command.flags.contains(CommandFlags::JOINT_TORQUE)
                && command.tau.iter().any(|v| *v != 0.0));
        if refused {
            self.counters.refused += 1;
            self.events
                .push(self.state.time, RobotEventKind::CommandRefused);
        }
        if self.reply_due {
            self.reply(command, refused)?;
        }
        if refused {
            return Err(RobotError::InvalidCommand(
                "non-finite number in the command (or a joint torque in wrench overlay mode)",
            ));
        }
        Ok(())
    }

    fn stop(&mut self) -> Result<(), RobotError> {
        if self.started && self.reply_due {
            let hold = RobotCommand {
                flags: CommandFlags::HOLD,
                ..RobotCommand::default()
            };
            let _ = self.reply(&hold, false);
        }
        self.started = false;
        Ok(())
    }

    fn poll_event(&mut self) -> Option<RobotEvent> {
        self.events.pop()
    }
}

fn build(params: &PluginParams, ctx: &BuildContext) -> Result<Box<dyn RobotBackend>, RecipeError> {
    // Hook: `sdk = "fri1"` selects the LWR 4+ FRI 1.x client.
    if params.parse::<FriParams>()?.sdk == "fri1" {
        return Ok(Box::new(crate::fri1_client::Fri1Client::from_params_in(
            params, ctx,
        )?));
    }
    Ok(Box::new(FriClient::from_params_in(params, ctx)?))
}

taskframe_core::inventory::submit! {
    PluginEntry::<dyn RobotBackend> {
        name: "kuka-fri",
        summary: "KUKA LBR over Sunrise FRI (SDK 1.15 or 2.7, UDP): torque or wrench overlay on joint impedance, safe hold on outage",
        params: FRI_DOCS,
        build,
    }
}

#[cfg(test)]
mod tests {
    use super::super::test_util::*;
    use super::*;
    use crate::proto::FriCommandMessage;
    use crate::wire::{self, WireFormat};
    use std::net::{SocketAddr, UdpSocket};
    use std::time::Duration;
    use taskframe_core::robot::JointVector;

    /// A client bound on loopback and a controller socket that has sent
    /// it `msgs` (queued in the client's socket).
    fn session(p: FriParams, msgs: &[Msg]) -> (FriClient, UdpSocket, SocketAddr) {
        let mut c = client(FriParams {
            connect_timeout_s: 5.0,
            ..p
        });
        let addr = c.bind().expect("bind 127.0.0.1:0");
        let ctrl = UdpSocket::bind("127.0.0.1:0").expect("bind 127.0.0.1:0");
        ctrl.set_read_timeout(Some(Duration::from_secs(2))).unwrap();
        for m in msgs {
            send(&ctrl, addr, m);
        }
        (c, ctrl, addr)
    }

    fn send(ctrl: &UdpSocket, to: SocketAddr, m: &Msg) {
        ctrl.send_to(&m.datagram(WireFormat::Sdk115), to).unwrap();
    }

    /// The next reply the controller receives: (own counter, reflected
    /// counter, joint positions, joint torques).
    fn next_reply(ctrl: &UdpSocket) -> (u32, u32, Vec<f64>, Option<Vec<f64>>) {
        let mut buf = [0u8; 1500];
        let n = ctrl.recv(&mut buf).expect("a reply");
        let mut m = FriCommandMessage::default();
        wire::decode_command(WireFormat::Sdk115, &buf[..n], &mut m).expect("a command message");
        let cd = m.command_data.expect("command data");
        (
            m.header.sequence_counter,
            m.header.reflected_sequence_counter,
            cd.joint_position.map(|j| j.value).unwrap_or_default(),
            cd.joint_torque.map(|j| j.value),
        )
    }

    /// `start` answers MONITORING_READY and COMMANDING_WAIT and returns at
    /// COMMANDING_ACTIVE (its state that message's); own counter 0, 1, 2
    /// with the controller's reflected; a message in IDLE ends the
    /// session without a reply (facts §A).
    #[test]
    fn start_answers_until_commanding_active_and_idle_ends() {
        let (mut c, ctrl, addr) = session(
            params(),
            &[
                Msg::new(1, MONITORING_READY),
                Msg::new(2, COMMANDING_WAIT),
                Msg::new(3, COMMANDING_ACTIVE),
            ],
        );
        let mut s = RobotState::default();
        c.start(&mut s).expect("reaches COMMANDING_ACTIVE");
        assert_eq!(s.q.as_slice(), &Q);
        assert!(s.flags.contains(StateFlags::COMMANDING));
        assert_eq!(
            c.poll_event().map(|e| e.kind),
            Some(RobotEventKind::CommandingStarted)
        );
        assert_eq!(next_reply(&ctrl), (0, 1, Q.to_vec(), None));
        assert_eq!(next_reply(&ctrl), (1, 2, Q.to_vec(), Some(vec![0.0; 7])));
        c.write_command(&RobotCommand::default()).expect("answered");
        assert_eq!(next_reply(&ctrl), (2, 3, Q.to_vec(), Some(vec![0.0; 7])));
        assert_eq!(c.counters().sent, 3);
        send(&ctrl, addr, &Msg::new(4, IDLE));
        assert!(matches!(
            c.read_state(&mut s),
            Err(RobotError::SessionClosed(_))
        ));
        ctrl.set_read_timeout(Some(Duration::from_millis(100)))
            .unwrap();
        assert!(ctrl.recv(&mut [0u8; 1500]).is_err(), "no reply in IDLE");
        assert!(matches!(
            c.read_state(&mut s),
            Err(RobotError::NotStarted(_))
        ));
    }

    /// Wrench overlay: a joint torque in the command is refused (counted,
    /// `CommandRefused`, `InvalidCommand`) and that cycle still answers,
    /// with the hold (the measured q, zero wrench).
    #[test]
    fn a_joint_torque_in_wrench_mode_is_refused() {
        let (mut c, ctrl, _) = session(
            FriParams {
                overlay: OverlayMode::Wrench,
                ..params()
            },
            &[Msg::new(1, COMMANDING_ACTIVE)],
        );
        let mut s = RobotState::default();
        c.start(&mut s).unwrap();
        while c.poll_event().is_some() {}
        let cmd = RobotCommand {
            flags: CommandFlags::JOINT_TORQUE,
            tau: JointVector::from_element(1.0),
            ..RobotCommand::default()
        };
        assert!(matches!(
            c.write_command(&cmd),
            Err(RobotError::InvalidCommand(_))
        ));
        assert_eq!(c.counters().refused, 1);
        let kinds: Vec<_> = std::iter::from_fn(|| c.poll_event().map(|e| e.kind)).collect();
        assert_eq!(
            kinds,
            [RobotEventKind::CommandRefused, RobotEventKind::HoldEngaged]
        );
        let (seq, refl, q, tau) = next_reply(&ctrl);
        assert_eq!((seq, refl, q, tau), (0, 1, Q.to_vec(), None));
    }

    /// `stop` answers the due message with the hold and ends the session.
    #[test]
    fn stop_answers_with_the_hold() {
        let (mut c, ctrl, addr) = session(params(), &[Msg::new(1, COMMANDING_ACTIVE)]);
        let mut s = RobotState::default();
        c.start(&mut s).unwrap();
        c.write_command(&RobotCommand::default()).unwrap();
        let _ = next_reply(&ctrl);
        let mut q2 = Q;
        q2[0] += 0.01;
        send(
            &ctrl,
            addr,
            &Msg {
                q: q2.to_vec(),
                ..Msg::new(2, COMMANDING_ACTIVE)
            },
        );
        c.read_state(&mut s).unwrap();
        c.stop().unwrap();
        assert_eq!(next_reply(&ctrl), (1, 2, q2.to_vec(), Some(vec![0.0; 7])));
        assert!(matches!(
            c.write_command(&RobotCommand::default()),
            Err(RobotError::NotStarted(_))
        ));
    }

    /// Without a controller `start` fails after `connect_timeout_s`, with
    /// a message for each mode; before `start` nothing is read or written.
    #[test]
    fn without_a_controller_start_times_out() {
        for monitor in [false, true] {
            let mut c = client(FriParams {
                connect_timeout_s: 0.1,
                ..params()
            });
            c.set_monitor_only(monitor);
            let mut s = RobotState::default();
            assert!(matches!(
                c.read_state(&mut s),
                Err(RobotError::NotStarted(_))
            ));
            assert!(matches!(
                c.write_command(&RobotCommand::default()),
                Err(RobotError::NotStarted(_))
            ));
            let e = c.start(&mut s).unwrap_err().to_string();
            let want = if monitor {
                "no FRI controller answered"
            } else {
                "did not reach COMMANDING_ACTIVE"
            };
            assert!(e.contains(want), "{e}");
        }
    }

    /// Facts §A: sample time = sendPeriod × 1 ms (× the multiplier for the
    /// answered cycles).
    #[test]
    fn info_period_is_send_period_times_multiplier() {
        let c = client(FriParams {
            send_period_ms: 2,
            receive_multiplier: 3,
            ..params()
        });
        let i = c.info();
        assert_eq!((i.name, i.n_joints, i.simulated), ("kuka-fri", 7, false));
        assert!((i.period - 0.006).abs() < 1e-15);
    }

    /// The plugin's build: `sdk = "fri1"` builds the FRI 1.x client (whose
    /// check refuses `receive_multiplier` ≠ 1), else the Sunrise client; a
    /// bad `sdk` names its key.
    #[test]
    fn the_build_hook_selects_the_client_by_sdk() {
        let table = |body: &str| PluginParams {
            table_path: vec!["robot".into()],
            source: Some(taskframe_core::params::RecipeSource::new(
                "r.toml",
                format!("[robot]\nplugin = \"kuka-fri\"\n{body}\n"),
            )),
            table: toml::Table::new(),
        };
        let ctx = BuildContext::default();
        assert!(build(&table("receive_multiplier = 2"), &ctx).is_ok());
        let e = build(&table("sdk = \"fri1\"\nreceive_multiplier = 2"), &ctx)
            .err()
            .expect("FRI 1.x answers every measurement");
        assert_eq!(
            e.problems[0].location.key.as_deref(),
            Some("robot.receive_multiplier")
        );
        assert!(build(&table("sdk = \"fri1\""), &ctx).is_ok());
        let e = build(&table("sdk = \"3.0\""), &ctx).err().expect("bad sdk");
        assert_eq!(e.problems[0].location.key.as_deref(), Some("robot.sdk"));
    }
}
