//! The monitoring message → [`RobotState`](taskframe_core::robot::RobotState): validation of the decoded
//! message (joint count, finite and plausible values, the controller's
//! send period and receive multiplier), time from the controller's
//! timestamp, velocity by backward difference, the model quantities, and
//! the mirror of the joint set point for monitoring replies.

use std::net::SocketAddr;

use taskframe_core::robot::{JointVector, RobotError, StateFlags};

use super::FriClient;
use crate::model::ClientModel;
use crate::proto::{self, SessionState};

impl FriClient {
    /// Validates and maps the decoded message into the state; `false`
    /// drops it.
    pub(super) fn accept(&mut self, from: SocketAddr) -> Result<bool, RobotError> {
        let Some(ci) = &self.mon.connection_info else {
            return Ok(false);
        };
        let Ok(session) = SessionState::try_from(ci.session_state) else {
            return Ok(false);
        };
        let quality = ci.quality;
        let send_period = ci.send_period;
        let mult = ci.receive_multiplier;
        let Some(md) = &self.mon.monitor_data else {
            return Ok(false);
        };
        let q = proto::values(&md.measured_joint_position);
        if q.len() != 7 || q.iter().any(|v| !v.is_finite() || v.abs() > 10.0) {
            return Ok(false);
        }
        // Seven finite values within ±`limit` (joint positions in rad,
        // torques in N·m: SDK 1.15 has no checksum, and a flipped exponent
        // bit must not reach the state; the LBR joints are rated ≤ 320 N·m).
        let opt7 = |v: &[f64], limit: f64| {
            v.len() == 7 && v.iter().all(|x| x.is_finite() && x.abs() <= limit)
        };
        let tau_m = proto::values(&md.measured_torque);
        let tau_e = proto::values(&md.external_torque);
        let cmd_q = proto::values(&md.commanded_joint_position);
        let ipo_q = self
            .mon
            .ipo_data
            .as_ref()
            .map(|i| proto::values(&i.joint_position))
            .unwrap_or(&[]);
        for (v, limit) in [
            (tau_m, 1000.0),
            (tau_e, 1000.0),
            (cmd_q, 10.0),
            (ipo_q, 10.0),
        ] {
            if !v.is_empty() && !opt7(v, limit) {
                return Ok(false);
            }
        }
        if let Some(sp) = send_period {
            if sp != self.p.send_period_ms {
                return Err(RobotError::Connection(format!(
                    "the controller's send period is {sp} ms, `send_period_ms` is {}",
                    self.p.send_period_ms
                )));
            }
        }
        if let Some(m) = mult {
            if m != self.p.receive_multiplier {
                return Err(RobotError::Connection(format!(
                    "the controller's receive multiplier is {m}, `receive_multiplier` is {}",
                    self.p.receive_multiplier
                )));
            }
        }
        let t = md
            .timestamp
            .map(|ts| ts.sec as f64 + ts.nanosec as f64 * 1e-9)
            .unwrap_or(self.counters.received as f64 * self.period());
        let t0 = *self.t0.get_or_insert(t);
        let time = t - t0;
        let period = self.p.send_period_ms as f64 * 1e-3 * self.p.receive_multiplier as f64;
        let s = &mut self.state;
        let qv = JointVector::from_column_slice(q);
        let dt = time - self.t_prev;
        s.qd = if self.counters.received > 0 && dt > 0.0 {
            (qv - self.q_prev) / dt
        } else {
            JointVector::zeros()
        };
        s.q = qv;
        self.q_prev = qv;
        self.t_prev = time;
        s.time = time;
        s.period = period;
        s.n_joints = 7;
        s.tau_measured = if tau_m.is_empty() {
            JointVector::zeros()
        } else {
            JointVector::from_column_slice(tau_m)
        };
        s.tau_external = if tau_e.is_empty() {
            JointVector::zeros()
        } else {
            JointVector::from_column_slice(tau_e)
        };
        self.mirror = if !ipo_q.is_empty() {
            JointVector::from_column_slice(ipo_q)
        } else if !cmd_q.is_empty() {
            JointVector::from_column_slice(cmd_q)
        } else {
            qv
        };
        self.model.fill(s);
        s.wrench = ClientModel::wrench_from_external_torque(&s.jacobian, &s.tau_external);
        if !(s.twist.iter().all(|v| v.is_finite()) && s.wrench.iter().all(|v| v.is_finite())) {
            return Ok(false);
        }
        self.peer = Some(from);
        self.transition(session, quality, time);
        let s = &mut self.state;
        s.cycle = self.counters.received;
        let mut f = StateFlags::JOINTS
            | StateFlags::JOINT_TORQUE
            | StateFlags::EXTERNAL_TORQUE
            | StateFlags::WRENCH
            | StateFlags::MODEL
            | StateFlags::CARTESIAN_INERTIA
            | StateFlags::GRAVITY_COMPENSATED;
        // COMMANDING / HOLDING / FAULT: set by `handle_datagram` once this
        // message's misses and recovery are known.
        f.set(
            StateFlags::AT_LIMIT,
            (0..7).any(|i| qv[i] <= self.model.q_min[i] || qv[i] >= self.model.q_max[i]),
        );
        s.flags = f;
        Ok(true)
    }
}

#[cfg(test)]
mod tests {
    use super::super::test_util::*;
    use super::super::FriParams;
    use crate::wire::{self, WireFormat};
    use nalgebra::Vector6;
    use taskframe_core::robot::{JointVector, StateFlags};

    /// The measured q, torques, the controller's time stamp (sec +
    /// nanosec, relative to the first message), q̇ by backward difference,
    /// the period (send period × multiplier) and the flags.
    #[test]
    fn the_message_maps_into_the_state() {
        let mut c = client(params());
        let first = Msg {
            timestamp: Some((10, 500_000_000)),
            tau_external: vec![0.0; 7],
            ..Msg::new(1, COMMANDING_ACTIVE)
        };
        assert!(feed(&mut c, &first));
        let s = *c.state();
        assert_eq!(s.q.as_slice(), &Q);
        assert_eq!(s.qd, JointVector::zeros());
        assert_eq!(
            s.tau_measured.as_slice(),
            &[1.0, 2.0, 3.0, 4.0, 5.0, 6.0, 7.0]
        );
        assert_eq!((s.time, s.period, s.n_joints, s.cycle), (0.0, 0.001, 7, 0));
        assert_eq!(s.wrench, Vector6::zeros());
        for f in [
            StateFlags::JOINTS,
            StateFlags::JOINT_TORQUE,
            StateFlags::EXTERNAL_TORQUE,
            StateFlags::WRENCH,
            StateFlags::MODEL,
            StateFlags::CARTESIAN_INERTIA,
            StateFlags::GRAVITY_COMPENSATED,
        ] {
            assert!(s.flags.contains(f), "{f:?}");
        }
        assert!(!s.flags.contains(StateFlags::AT_LIMIT));
        // τ_ext = Jᵀ W_env: the state's wrench is −W_env (on the tool).
        let w_env = Vector6::new(5.0, -3.0, 12.0, 0.5, -0.2, 0.1);
        let tau_e = s.jacobian.tr_mul(&w_env);
        let mut q2 = Q;
        q2[0] += 0.002;
        let second = Msg {
            timestamp: Some((10, 502_000_000)),
            q: q2.to_vec(),
            tau_external: tau_e.as_slice().to_vec(),
            ..Msg::new(2, COMMANDING_ACTIVE)
        };
        assert!(feed(&mut c, &second));
        let s = c.state();
        assert!((s.time - 0.002).abs() < 1e-12, "{}", s.time);
        assert!((s.qd[0] - 1.0).abs() < 1e-6, "{}", s.qd[0]);
        assert!(s.qd.iter().skip(1).all(|v| *v == 0.0));
        assert_eq!(s.cycle, 1);
        assert_eq!(s.tau_external, tau_e);
        // W at the second q (J changed by 2 mrad on joint 1): close.
        assert!((s.wrench + w_env).norm() < 0.1, "{}", s.wrench);
    }

    /// Without a time stamp time is counted in send periods; the state's
    /// period is the send period × the receive multiplier.
    #[test]
    fn without_a_time_stamp_time_counts_periods() {
        let mut c = client(FriParams {
            send_period_ms: 2,
            receive_multiplier: 3,
            receive_timeout_ms: 20,
            ..params()
        });
        let times: Vec<f64> = (1..=3)
            .map(|s| {
                feed(
                    &mut c,
                    &Msg {
                        send_period: Some(2),
                        multiplier: Some(3),
                        ..Msg::new(s, MONITORING_READY)
                    },
                );
                c.state().time
            })
            .collect();
        assert_eq!(times, [0.0, 0.002, 0.004]);
        assert_eq!(c.state().period, 0.006);
    }

    /// The mirror of monitoring replies (facts §A: mirror
    /// `ipoData.jointPosition` / `commandedJointPosition`): ipo first,
    /// then the commanded q, else the measured q.
    #[test]
    fn the_mirror_prefers_ipo_then_commanded() {
        let ipo = [0.2; 7];
        let cmd = [0.3; 7];
        let cases: [(&[f64], &[f64], [f64; 7]); 3] =
            [(&ipo, &cmd, ipo), (&[], &cmd, cmd), (&[], &[], Q)];
        for (i, (ipo_q, commanded_q, want)) in cases.into_iter().enumerate() {
            let mut c = client(params());
            feed(
                &mut c,
                &Msg {
                    ipo_q: ipo_q.to_vec(),
                    commanded_q: commanded_q.to_vec(),
                    ..Msg::new(1, MONITORING_READY)
                },
            );
            assert_eq!(c.mirror.as_slice(), &want, "case {i}");
        }
    }

    /// Invalid content is dropped (`bad_content`), nothing of it reaches
    /// the state: not 7 joints, non-finite, |q| > 10 rad, |τ| > 1000 N·m,
    /// a commanded q or ipo q of the wrong length, no connection info.
    #[test]
    fn invalid_content_is_dropped() {
        let mut huge_q = Q;
        huge_q[3] = 10.5;
        let mut nan_q = Q;
        nan_q[6] = f64::NAN;
        let bad = [
            Msg {
                q: Q[..6].to_vec(),
                ..Msg::new(1, MONITORING_READY)
            },
            Msg {
                q: huge_q.to_vec(),
                ..Msg::new(1, MONITORING_READY)
            },
            Msg {
                q: nan_q.to_vec(),
                ..Msg::new(1, MONITORING_READY)
            },
            Msg {
                tau_measured: vec![1001.0; 7],
                ..Msg::new(1, MONITORING_READY)
            },
            Msg {
                tau_external: vec![f64::INFINITY; 7],
                ..Msg::new(1, MONITORING_READY)
            },
            Msg {
                commanded_q: vec![0.0; 8],
                ..Msg::new(1, MONITORING_READY)
            },
            Msg {
                ipo_q: vec![11.0; 7],
                ..Msg::new(1, MONITORING_READY)
            },
        ];
        let mut c = client(params());
        for (i, m) in bad.iter().enumerate() {
            assert!(!feed(&mut c, m), "case {i}");
        }
        let mut no_info = Msg::new(1, MONITORING_READY).message();
        no_info.connection_info = None;
        let mut d = Vec::new();
        wire::frame(WireFormat::Sdk115, &no_info, &mut d).unwrap();
        assert!(!c.handle_datagram(&d, from()).unwrap());
        assert_eq!(c.counters().bad_content, 8);
        assert_eq!(c.counters().received, 0);
        assert!(c.state().q.iter().all(|v| *v == 0.0));
        assert_eq!(c.peer, None);
    }

    /// A joint at its limit sets `AT_LIMIT`.
    #[test]
    fn a_joint_at_its_limit_is_flagged() {
        let mut c = client(params());
        let mut q = Q;
        q[1] = c.model.q_max[1];
        feed(
            &mut c,
            &Msg {
                q: q.to_vec(),
                ..Msg::new(1, MONITORING_READY)
            },
        );
        assert!(c.state().flags.contains(StateFlags::AT_LIMIT));
    }

    /// SDK 2.7 `externalForce` (monitor field 6): six finite values, else
    /// none.
    #[test]
    fn external_force_needs_six_finite_values() {
        let mut c = client(params());
        for (values, want) in [
            (vec![1.0, 2.0, 3.0, 0.1, 0.2, 0.3], true),
            (vec![1.0, 2.0, 3.0, 0.1, 0.2], false),
            (vec![1.0, f64::NAN, 3.0, 0.1, 0.2, 0.3], false),
        ] {
            let mut m = Msg::new(c.counters().received as u32 + 1, MONITORING_READY).message();
            if let Some(md) = &mut m.monitor_data {
                md.external_force = Some(crate::proto::CartesianVector {
                    element: values.clone(),
                });
            }
            let mut d = Vec::new();
            wire::frame(WireFormat::Sdk115, &m, &mut d).unwrap();
            assert!(c.handle_datagram(&d, from()).unwrap());
            match c.external_force() {
                Some(f) => {
                    assert!(want);
                    assert_eq!(f.as_slice(), &values[..]);
                }
                None => assert!(!want, "{values:?}"),
            }
        }
    }
}
