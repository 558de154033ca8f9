//! The FRI 1.x measurement → [`RobotState`](taskframe_core::robot::RobotState): f64 joint values, time and
//! velocity from the controller's cycles (sendSeqCount × the sample time),
//! the wrench from estExtTcpFT, the model quantities of the client model.

use taskframe_core::robot::{JointVector, StateFlags};

use super::convert::wrench_from_fri1;
use super::Fri1Client;

impl Fri1Client {
    pub(super) fn fill_state(&mut self, first: bool, steps: u32) {
        let m = &self.msr;
        let dt = self.period_s();
        let q = JointVector::from_fn(|i, _| m.msr_jnt_pos[i] as f64);
        let s = &mut self.state;
        s.n_joints = 7;
        s.period = dt;
        s.qd = if first {
            JointVector::zeros()
        } else {
            (q - self.last_q) / (dt * steps.max(1) as f64)
        };
        s.q = q;
        self.last_q = q;
        s.tau_measured = JointVector::from_fn(|i, _| m.msr_jnt_trq[i] as f64);
        s.tau_external = JointVector::from_fn(|i, _| m.est_ext_jnt_trq[i] as f64);
        s.wrench = wrench_from_fri1(&m.est_ext_tcp_ft);
        s.cycle = self.ticks;
        s.time = self.ticks as f64 * dt;
        self.model.fill(s);
        s.flags = StateFlags::JOINTS
            | StateFlags::JOINT_TORQUE
            | StateFlags::EXTERNAL_TORQUE
            | StateFlags::WRENCH
            | StateFlags::MODEL
            | StateFlags::CARTESIAN_INERTIA
            | StateFlags::GRAVITY_COMPENSATED;
        s.flags.set(
            StateFlags::AT_LIMIT,
            (0..7).any(|i| q[i] <= self.model.q_min[i] || q[i] >= self.model.q_max[i]),
        );
    }
}

#[cfg(test)]
mod tests {
    use super::super::test_util::*;
    use nalgebra::Vector6;
    use taskframe_core::robot::StateFlags;

    /// The measurement in the state: f64 joint values, the period, the
    /// wrench from estExtTcpFT (Fx, Fy, Fz, Tz, Ty, Tx → [F; M]), the
    /// model flags.
    #[test]
    fn the_measurement_maps_into_the_state() {
        let mut c = client(params());
        let mut m = msr(1, CMD, JNT_IMP);
        m.est_ext_tcp_ft = [1.0, 2.0, 3.0, 4.0, 5.0, 6.0];
        m.est_ext_jnt_trq = [0.5; 7];
        feed(&mut c, &m);
        let s = c.state();
        for (q, want) in s.q.iter().zip(Q) {
            assert_eq!(*q, f64::from(want));
        }
        assert_eq!(s.qd, nalgebra::SVector::<f64, 7>::zeros());
        assert_eq!(
            s.tau_measured.as_slice(),
            &[1.0, 2.0, 3.0, 4.0, 5.0, 6.0, 7.0]
        );
        assert_eq!(s.tau_external.as_slice(), &[0.5; 7]);
        assert_eq!(s.wrench, Vector6::new(1.0, 2.0, 3.0, 6.0, 5.0, 4.0));
        assert_eq!((s.period, s.n_joints), (0.001, 7));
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
        let mut m = msr(2, CMD, JNT_IMP);
        m.msr_jnt_pos[0] = c.model.q_min[0] as f32 - 0.001;
        let mut c = client(params());
        feed(&mut c, &m);
        assert!(c.state().flags.contains(StateFlags::AT_LIMIT));
    }
}
