//! The FRI 1.x client loop: [`RobotBackend`] for [`Fri1Client`] (start:
//! mirror until command mode; read_state: receive one measurement;
//! write_command: answer it; stop: answer with the hold).

use std::time::{Duration, Instant};

use nalgebra::Isometry3;
use taskframe_core::robot::{
    CommandFlags, RobotBackend, RobotCommand, RobotError, RobotEvent, RobotEventKind, RobotInfo,
    RobotState,
};

use super::{Fri1Client, STATE_CMD};
use crate::fri1::Command;
use crate::model::isometry;

impl RobotBackend for Fri1Client {
    fn task_frame_in_base(&self) -> Option<Isometry3<f64>> {
        Some(isometry(self.p.task_frame_xyz, self.p.task_frame_rpy))
    }

    fn info(&self) -> RobotInfo {
        RobotInfo {
            name: "kuka-fri",
            n_joints: 7,
            period: self.period_s(),
            simulated: false,
            q_min: self.model.q_min,
            q_max: self.model.q_max,
            qd_max: self.model.qd_max,
            tau_max: self.model.tau_max,
        }
    }

    /// Binds, then answers with the mirror until the controller is in
    /// command mode; the first state is that measurement's. Fails when the
    /// controller's sample time is not `send_period_ms`.
    fn start(&mut self, state: &mut RobotState) -> Result<(), RobotError> {
        self.bind().map_err(|e| {
            RobotError::Connection(format!("bind {}:{}: {e}", self.p.bind, self.p.port))
        })?;
        if let Some(rt) = &self.p.realtime {
            rt.apply()
                .map_err(|m| RobotError::Fault(format!("realtime: {m}")))?;
        }
        self.started = false;
        self.have_msr = false;
        self.newest_seq = None;
        self.rejected = None;
        self.pending_change = None;
        self.last_seq = None;
        self.ticks = 0;
        self.iface = 0;
        let end = crate::client::deadline_after(self.p.connect_timeout_s);
        loop {
            let now = Instant::now();
            if now >= end {
                if self.monitor {
                    return Err(RobotError::Connection(format!(
                        "no FRI 1.x controller answered on {}:{} within {} s (`connect_timeout_s`): is the KRL program (or `taskframe fri-emulator`) running and sending to this address?",
                        self.p.bind, self.p.port, self.p.connect_timeout_s
                    )));
                }
                return Err(RobotError::Connection(format!(
                    "the FRI 1.x controller did not enter command mode within {} s (state {})",
                    self.p.connect_timeout_s, self.msr.state
                )));
            }
            match self.receive(end) {
                Ok(()) => {}
                Err(RobotError::Connection(_)) => continue,
                Err(e) => return Err(e),
            }
            let dt = self.period_s() as f32;
            let sample = self.msr.desired_msr_sample_time;
            if (sample - dt).abs() > 1e-3 * dt {
                return Err(RobotError::Connection(format!(
                    "the controller's sample time is {} ms, `send_period_ms` is {}",
                    sample * 1e3,
                    self.p.send_period_ms
                )));
            }
            if self.msr.state == STATE_CMD || self.monitor {
                break;
            }
            let mut c = Command::default();
            self.mirror(&mut c);
            c.header = Command::answer_header(self.seq, &self.msr);
            c.encode(&mut self.tx);
            self.send()?;
        }
        self.guard.reset();
        self.timed_missed = 0;
        self.events.clear();
        self.events
            .push(self.state.time, RobotEventKind::CommandingStarted);
        self.started = true;
        self.set_flags();
        *state = self.state;
        Ok(())
    }

    fn read_state(&mut self, state: &mut RobotState) -> Result<(), RobotError> {
        if !self.started {
            return Err(RobotError::NotStarted("kuka-fri"));
        }
        let give_up = Instant::now() + Duration::from_millis(self.p.connection_timeout_ms);
        self.receive(give_up)?;
        *state = self.state;
        Ok(())
    }

    fn write_command(&mut self, command: &RobotCommand) -> Result<(), RobotError> {
        if !self.started || !self.have_msr {
            return Err(RobotError::NotStarted("kuka-fri"));
        }
        let r = self.build_reply(command);
        self.send()?;
        match r {
            Some(e) => Err(RobotError::InvalidCommand(e)),
            None => Ok(()),
        }
    }

    /// Answers the pending measurement with the hold (command mode) or the
    /// mirror, and ends the session.
    fn stop(&mut self) -> Result<(), RobotError> {
        if self.started && self.have_msr {
            let hold = RobotCommand {
                flags: CommandFlags::HOLD,
                ..RobotCommand::default()
            };
            self.build_reply(&hold);
            let _ = self.send();
        }
        self.started = false;
        Ok(())
    }

    fn poll_event(&mut self) -> Option<RobotEvent> {
        self.events.pop()
    }
}

#[cfg(test)]
mod tests {
    use super::super::test_util::*;
    use super::super::Fri1Params;
    use super::*;
    use std::net::UdpSocket;

    fn controller() -> UdpSocket {
        let s = UdpSocket::bind("127.0.0.1:0").expect("bind 127.0.0.1:0");
        s.set_read_timeout(Some(Duration::from_secs(5))).unwrap();
        s
    }

    fn recv_answer(ctrl: &UdpSocket) -> Command {
        let mut b = [0u8; 1024];
        let n = ctrl.recv(&mut b).expect("an answer");
        Command::decode(&b[..n]).expect("376 bytes, id 0x1005")
    }

    /// `start` mirrors until command mode (taken when two measurements
    /// show CMD), one answer per measurement (sendSeqCount 1, 2, …,
    /// reflected); then each cycle answers exactly once; `stop` answers
    /// the pending measurement with the hold.
    #[test]
    fn start_mirrors_until_command_mode_then_answers_each_cycle() {
        let mut c = client(Fri1Params {
            connect_timeout_s: 10.0,
            ..params()
        });
        let addr = c.bind().unwrap();
        let ctrl = controller();
        let script = std::thread::spawn(move || {
            let mut answers = Vec::new();
            for (seq, state) in [(1, MON), (2, CMD)] {
                ctrl.send_to(&bytes(&msr(seq, state, JNT_IMP)), addr)
                    .unwrap();
                answers.push(recv_answer(&ctrl));
            }
            ctrl.send_to(&bytes(&msr(3, CMD, JNT_IMP)), addr).unwrap();
            (ctrl, answers)
        });
        let mut s = RobotState::default();
        c.start(&mut s).expect("command mode");
        let (ctrl, answers) = script.join().unwrap();
        for (i, a) in answers.iter().enumerate() {
            assert_eq!(a.header.send_seq_count, i as u16 + 1);
            assert_eq!(a.header.refl_seq_count, i as u16 + 1);
            assert_eq!((a.cmd_flags, a.jnt_pos), (JNTPOS | CARTPOS, [0.75; 7]));
        }
        assert_eq!(s.time, 0.002, "the third measurement, two periods on");
        assert_eq!(
            c.poll_event().map(|e| e.kind),
            Some(RobotEventKind::CommandingStarted)
        );
        c.write_command(&RobotCommand::default()).unwrap();
        let a = recv_answer(&ctrl);
        assert_eq!((a.header.send_seq_count, a.header.refl_seq_count), (3, 3));
        assert_eq!((a.cmd_flags, a.jnt_pos), (JNTPOS | JNTTRQ, Q));
        // No measurement pending: nothing to answer.
        assert!(matches!(
            c.write_command(&RobotCommand::default()),
            Err(RobotError::NotStarted(_))
        ));
        ctrl.send_to(&bytes(&msr(4, CMD, JNT_IMP)), c.bind().unwrap())
            .unwrap();
        c.read_state(&mut s).unwrap();
        c.stop().unwrap();
        let a = recv_answer(&ctrl);
        assert_eq!(a.header.refl_seq_count, 4);
        assert_eq!(a.cmd_flags, JNTPOS | JNTTRQ | JNTSTIFF | JNTDAMP);
        assert_eq!(c.counters().sent, 4);
    }

    /// Measurements queued behind a newer one are skipped (stale): the
    /// newest is answered.
    #[test]
    fn queued_measurements_are_skipped_to_the_newest() {
        let mut c = client(Fri1Params {
            connect_timeout_s: 10.0,
            ..params()
        });
        let addr = c.bind().unwrap();
        let ctrl = controller();
        for seq in 1..=3 {
            ctrl.send_to(&bytes(&msr(seq, CMD, JNT_IMP)), addr).unwrap();
        }
        // Let all three arrive before the first receive.
        std::thread::sleep(Duration::from_millis(50));
        let mut s = RobotState::default();
        c.start(&mut s).unwrap();
        assert_eq!(c.measurement().header.send_seq_count, 3);
        assert_eq!(c.counters().stale, 2);
        c.write_command(&RobotCommand::default()).unwrap();
        let a = recv_answer(&ctrl);
        assert_eq!((a.header.send_seq_count, a.header.refl_seq_count), (1, 3));
    }

    /// The controller's sample time must be `send_period_ms`; without a
    /// controller `start` fails after `connect_timeout_s`.
    #[test]
    fn start_checks_the_sample_time_and_times_out() {
        let mut c = client(Fri1Params {
            connect_timeout_s: 10.0,
            ..params()
        });
        let addr = c.bind().unwrap();
        let ctrl = controller();
        let mut m = msr(1, MON, JNT_IMP);
        m.desired_msr_sample_time = 0.002;
        ctrl.send_to(&bytes(&m), addr).unwrap();
        let e = c.start(&mut RobotState::default()).unwrap_err().to_string();
        assert!(e.contains("sample time is 2 ms"), "{e}");
        let mut c = client(Fri1Params {
            connect_timeout_s: 0.1,
            ..params()
        });
        let e = c.start(&mut RobotState::default()).unwrap_err().to_string();
        assert!(e.contains("did not enter command mode"), "{e}");
        let i = c.info();
        assert_eq!((i.name, i.n_joints, i.period), ("kuka-fri", 7, 0.001));
    }
}
