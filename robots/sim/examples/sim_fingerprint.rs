//! Prints one 64-bit fingerprint (FNV-1a over the bits of every number of
//! the state and the ground truth, every cycle) per scene of `sim-lwr` and
//! `sim-point-mass`: default pressing and sliding with impedance and noise,
//! rk4, two substeps, the saw on the `beam`, the drill in `material`, a
//! heavier physics than the model, wrench commands without Λ, joint
//! impedance in free motion, a hold. A speed change of the simulator that
//! keeps every fingerprint keeps the simulation bit for bit: build this at
//! the old and the new commit and compare the output
//! (docs/perf/sim.md). The fingerprints depend on the platform's libm
//! (sin, cos, ln), so they are compared between builds, not committed.
//!
//! `cargo run --release -p taskframe-robot-sim --example sim_fingerprint -- 3000`

use nalgebra::Vector6;
use taskframe_core::params::{PluginParams, RecipeSource};
use taskframe_core::plugin::BuildContext;
use taskframe_core::robot::{
    CommandFlags, GroundTruth, JointVector, RobotBackend, RobotCommand, RobotState,
};
use taskframe_robot_sim::lwr::SimLwr;
use taskframe_robot_sim::point_mass::PointMass;

struct Fnv(u64);

impl Fnv {
    fn f(&mut self, v: f64) {
        for b in v.to_bits().to_le_bytes() {
            self.0 = (self.0 ^ u64::from(b)).wrapping_mul(0x0100_0000_01b3);
        }
    }
    fn all<'a>(&mut self, v: impl IntoIterator<Item = &'a f64>) {
        for x in v {
            self.f(*x);
        }
    }
    fn state(&mut self, s: &RobotState, t: &GroundTruth) {
        self.f(s.time);
        self.f(f64::from(s.flags.0));
        self.all(s.q.iter());
        self.all(s.qd.iter());
        self.all(s.tau_measured.iter());
        self.all(s.tau_external.iter());
        self.all(s.pose.translation.vector.iter());
        self.all(s.pose.rotation.coords.iter());
        self.all(s.twist.iter());
        self.all(s.wrench.iter());
        self.all(s.jacobian.iter());
        self.all(s.mass_matrix.iter());
        self.all(s.cartesian_inertia.iter());
        self.all(t.contact_wrench.iter());
        self.all([
            &t.kinetic_energy,
            &t.contact_energy,
            &t.progress,
            &t.dissipated,
        ]);
    }
}

fn params(text: &str) -> PluginParams {
    PluginParams {
        table_path: vec!["robot".into()],
        source: Some(RecipeSource::new("fingerprint.toml", text)),
        table: toml::Table::new(),
    }
}

/// The command of cycle `k` for a scene kind.
fn command(kind: &str, s0: &RobotState, k: u64) -> RobotCommand {
    let mut c = RobotCommand::default();
    let slide = 0.05 * ((k % 4000) as f64 * 1e-3 - 2.0).abs();
    match kind {
        "press" => {
            c.flags = CommandFlags::WRENCH | CommandFlags::CARTESIAN_IMPEDANCE;
            c.pose = s0.pose;
            c.pose.translation.x = slide;
            c.wrench[2] = -20.0;
            c.stiffness = Vector6::new(1000.0, 1000.0, 0.0, 100.0, 100.0, 100.0);
            c.damping_ratio = Vector6::new(0.7, 0.7, 0.0, 0.7, 0.7, 0.7);
        }
        "drill" => {
            c.flags = CommandFlags::WRENCH | CommandFlags::CARTESIAN_IMPEDANCE;
            c.pose = s0.pose;
            c.wrench[0] = 25.0;
            c.stiffness = Vector6::new(0.0, 1000.0, 1000.0, 100.0, 100.0, 100.0);
            c.damping_ratio = Vector6::new(0.0, 0.7, 0.7, 0.7, 0.7, 0.7);
        }
        "wrench" => {
            c.flags = CommandFlags::WRENCH;
            c.wrench[0] = 5.0 * (k as f64 * 2e-3).sin();
            c.wrench[2] = -15.0;
        }
        "joint" => {
            c.flags = CommandFlags::JOINT_POSITION | CommandFlags::JOINT_TORQUE;
            c.q = s0.q + JointVector::from_element(0.3 * (k as f64 * 1e-3).sin());
            c.tau[6] = 0.1;
        }
        _ => {
            // "hold": joint torques that drive, then a hold from cycle 500 on.
            c.flags = CommandFlags::JOINT_TORQUE;
            c.tau = JointVector::from_element(2.0);
            if k >= 500 {
                c.flags = CommandFlags::HOLD;
            }
        }
    }
    c
}

fn run(name: &str, kind: &str, mut r: Box<dyn RobotBackend>, cycles: u64) {
    let mut s = RobotState::default();
    let mut t = GroundTruth::default();
    r.start(&mut s).expect("starts");
    let s0 = s;
    let mut h = Fnv(0xcbf2_9ce4_8422_2325);
    for k in 0..cycles {
        let c = command(kind, &s0, k);
        if r.cycle(&c, &mut s).is_err() {
            h.f(-1.0);
        }
        r.ground_truth(&mut t);
        h.state(&s, &t);
        while let Some(e) = r.poll_event() {
            h.f(e.time);
        }
    }
    println!("{name:28} {:016x}  fz {:.6}", h.0, s.wrench[2]);
}

fn main() {
    let cycles: u64 = std::env::args()
        .nth(1)
        .and_then(|s| s.parse().ok())
        .unwrap_or(3000);
    let ctx = BuildContext::default();
    let lwr = |extra: &str, env: &str| -> Box<dyn RobotBackend> {
        let text = format!("[robot]\nplugin = \"sim-lwr\"\n{extra}\n[environment]\n{env}\n");
        Box::new(SimLwr::from_params(&params(&text), &ctx).expect("valid recipe"))
    };
    let plane = "plugin = \"plane\"";
    let base = "start_xyz = [0.0, 0.0, 0.0]\nforce_noise = 0.2";
    run("press (default)", "press", lwr(base, plane), cycles);
    run(
        "press rk4",
        "press",
        lwr(&format!("{base}\nintegrator = \"rk4\""), plane),
        cycles,
    );
    run(
        "press 2 substeps",
        "press",
        lwr(&format!("{base}\nsubsteps = 2"), plane),
        cycles,
    );
    run(
        "press wavy tilted plane",
        "press",
        lwr(
            base,
            "plugin = \"plane\"\ntilt_deg = 5.0\nwaviness_amplitude = 0.002",
        ),
        cycles,
    );
    run(
        "press heavier physics",
        "press",
        lwr(
            &format!("{base}\nlink_mass_scale = 1.1\nlink_com_offset = [0.01, 0.0, 0.0]"),
            plane,
        ),
        cycles,
    );
    run(
        "wrench, no state Λ",
        "wrench",
        lwr(&format!("{base}\ncartesian_inertia = false"), plane),
        cycles,
    );
    run(
        "saw on beam",
        "press",
        lwr(
            "tool = \"saw\"\nstart_xyz = [0.0, 0.0, 0.0]\ntorque_noise = 0.01",
            "plugin = \"beam\"",
        ),
        cycles,
    );
    run(
        "drill in material",
        "drill",
        lwr(
            "tool = \"drill\"\nstart_xyz = [0.2, 0.0, 0.02]\nstart_rpy = [0.0, 1.5708, 0.0]\nik_seed = [0.0, -0.8, 0.0, 1.76, 0.0, 0.98, 0.0]",
            "plugin = \"material\"\nentry = [0.21, 0.0, 0.02]",
        ),
        cycles,
    );
    run(
        "joint impedance, free",
        "joint",
        lwr(
            "joint_stiffness = [200.0, 200.0, 100.0, 100.0, 50.0, 20.0, 20.0]\njoint_damping = [10.0, 10.0, 5.0, 5.0, 2.0, 1.0, 1.0]\njoint_torque_control = false",
            "plugin = \"free\"",
        ),
        cycles,
    );
    run(
        "torques then hold, rk4",
        "hold",
        lwr(
            "integrator = \"rk4\"\ngravity_compensation = false\ntorque_limits = true",
            "plugin = \"free\"",
        ),
        cycles,
    );
    let pm = "[robot]\nplugin = \"sim-point-mass\"\nstart_xyz = [0.0, 0.0, 0.0]\ndamping = 20.0\nforce_noise = 0.2\n[environment]\nplugin = \"plane\"\n";
    run(
        "point mass press",
        "press",
        Box::new(PointMass::from_params(&params(pm), &ctx).expect("valid recipe")),
        cycles,
    );
}
