//! The integrator: the demonstrator's arm drives the tool through the task
//! environment at 1 kHz; the devices sample motion, force and EMG at their
//! own rates.

use std::path::PathBuf;

use taskframe_core::trial::{Emg, EmgKind, Stream, Trial};

use crate::human::{activations, effort, muscle_names, mvc, BandNoise, OrnsteinUhlenbeck};
use crate::params::{SimParams, Task};
use crate::rng::Xoshiro256;
use crate::tasks::{Drilling, Environment, Sawing, Wiping};

/// Internal integration step, s (1 kHz).
pub const DT: f64 = 0.001;

/// Random stream labels, one per purpose, so that changing one process
/// leaves the others' draws unchanged.
mod streams {
    pub const PLAN: u64 = 1;
    pub const TREMOR: u64 = 2;
    pub const MOTOR: u64 = 3;
    pub const MOTION_NOISE: u64 = 4;
    pub const FORCE_NOISE: u64 = 5;
    pub const EMG: u64 = 6;
    pub const MOTION_JITTER: u64 = 7;
    pub const FORCE_JITTER: u64 = 8;
}

/// Names of the trials: `low`/`high` for two, `low` for one, and `low`,
/// `level2`, … `high` for more.
pub fn trial_names(n: usize) -> Vec<String> {
    (0..n)
        .map(|i| match (i, n) {
            (0, _) => "low".to_string(),
            (i, n) if i + 1 == n => "high".to_string(),
            (i, _) => format!("level{}", i + 1),
        })
        .collect()
}

/// Simulates every trial of `sim` (in order, named by [`trial_names`]),
/// recorded as `[data.realism]` says where it is given
/// ([`crate::realism::record`]: raw, as a lab's files hold it).
pub fn simulate(sim: &SimParams) -> Vec<Trial> {
    let names = trial_names(sim.trials);
    names
        .iter()
        .enumerate()
        .map(|(i, name)| {
            let t = simulate_trial(sim, i, name);
            match &sim.realism {
                Some(r) => crate::realism::record(sim, r, i, t),
                None => t,
            }
        })
        .collect()
}

/// Second-order resonator driven by white noise, for tremor: a lightly
/// damped oscillator at `f` Hz (ζ = 0.1) whose output is scaled to RMS `σ`.
#[derive(Debug, Clone)]
struct Tremor {
    x: f64,
    v: f64,
    w: f64,
    zeta: f64,
    gain: f64,
}

impl Tremor {
    fn new(sigma: f64, f: f64) -> Tremor {
        let w = std::f64::consts::TAU * f;
        let zeta = 0.1;
        // Stationary variance of x'' + 2ζw x' + w² x = g ξ(t) with white
        // ξ of intensity 1: g² / (4 ζ w³). The discrete white sample has
        // variance 1/dt.
        let gain = sigma * (4.0 * zeta * w * w * w).sqrt();
        Tremor {
            x: 0.0,
            v: 0.0,
            w,
            zeta,
            gain,
        }
    }
    #[inline]
    fn step(&mut self, white: f64) -> f64 {
        let a = -2.0 * self.zeta * self.w * self.v - self.w * self.w * self.x
            + self.gain * white / DT.sqrt();
        self.v += a * DT;
        self.x += self.v * DT;
        self.x
    }
}

/// Linear sampling of a stream at `rate` from the 1 kHz state, with an
/// optional Gaussian timing jitter of each sample (σ `jitter` s, clipped
/// to ±0.4 periods, the first sample not before 0).
struct Sampler {
    rate: f64,
    next: usize,
    /// σ of the jitter, s, and its generator; `None`: an even clock.
    jitter: Option<(f64, Xoshiro256)>,
    /// Timing offset of the pending sample, s.
    offset: f64,
}

impl Sampler {
    fn new(rate: f64, jitter: Option<(f64, Xoshiro256)>) -> Sampler {
        let mut s = Sampler {
            rate,
            next: 0,
            jitter,
            offset: 0.0,
        };
        s.offset = s.draw().max(0.0);
        s
    }
    /// A clipped offset; 0 (and no draw) for an even clock.
    fn draw(&mut self) -> f64 {
        let lim = 0.4 / self.rate;
        match &mut self.jitter {
            Some((sigma, rng)) => (*sigma * rng.normal()).clamp(-lim, lim),
            None => 0.0,
        }
    }
    /// The next sample time if it lies in `(t0, t1]` (or at 0 for the first).
    #[inline]
    fn due(&self, t1: f64) -> Option<f64> {
        let t = self.next as f64 / self.rate + self.offset;
        (t <= t1 + 1e-12).then_some(t)
    }
    /// The pending sample was taken.
    fn advance(&mut self) {
        self.next += 1;
        self.offset = self.draw();
    }
}

fn build_env(sim: &SimParams, i: usize, rng: &mut Xoshiro256) -> Box<dyn Environment> {
    match sim.task {
        Task::Wiping => Box::new(Wiping::new(sim, i, rng)),
        Task::Sawing => Box::new(Sawing::new(sim, i, rng)),
        Task::Drilling => Box::new(Drilling::new(sim, i, rng)),
        Task::Contour => Box::new(crate::oneway::OneWay::contour(sim, i, rng)),
        Task::Scrape => Box::new(crate::oneway::OneWay::scrape(sim, i, rng)),
        Task::LiftWiping => Box::new(crate::lift::LiftWiping::new(sim, i, rng)),
    }
}

/// Simulates trial `i` of `sim`.
pub fn simulate_trial(sim: &SimParams, i: usize, name: &str) -> Trial {
    let seed = sim.seed;
    let label = |s: u64| s + 16 * i as u64;
    let mut plan = Xoshiro256::stream(seed, label(streams::PLAN));
    let mut env = build_env(sim, i, &mut plan);
    let mut r_tremor = Xoshiro256::stream(seed, label(streams::TREMOR));
    let mut r_motor = Xoshiro256::stream(seed, label(streams::MOTOR));
    let mut r_mnoise = Xoshiro256::stream(seed, label(streams::MOTION_NOISE));
    let mut r_fnoise = Xoshiro256::stream(seed, label(streams::FORCE_NOISE));
    let mut r_emg = Xoshiro256::stream(seed, label(streams::EMG));

    let h = &sim.human;
    let m_tool = env.tool_mass();
    let mass = h.arm_mass_kg + m_tool;
    let kappa = env.cocontraction();
    let k = h.stiffness_n_per_m + h.cocontraction_stiffness_n_per_m * kappa;
    let d = 2.0 * h.damping_ratio * (k * mass).sqrt();
    let g = h.feedforward_gain;
    let duration = env.duration();
    let steps = (duration / DT).ceil() as usize;

    let mut tremor = [
        Tremor::new(h.tremor_n, h.tremor_hz),
        Tremor::new(h.tremor_n, h.tremor_hz * 0.93),
        Tremor::new(h.tremor_n, h.tremor_hz * 1.07),
    ];
    let mut motor: Vec<OrnsteinUhlenbeck> = (0..3)
        .map(|_| OrnsteinUhlenbeck::new(h.motor_noise_n, h.motor_noise_tau_s, DT, &mut r_motor))
        .collect();

    let motion_n = (duration * sim.motion_rate_hz) as usize + 2;
    let force_n = (duration * sim.force_rate_hz) as usize + 2;
    let emg_n = (duration * sim.emg_rate_hz) as usize + 2;
    let mut motion = Stream::with_names(&["x", "y", "z"]);
    let mut force = Stream::with_names(&["fx", "fy", "fz"]);
    reserve(&mut motion, motion_n);
    reserve(&mut force, force_n);
    let mut emg = Stream {
        t: Vec::new(),
        names: muscle_names(),
        columns: vec![Vec::new(); 8],
    };
    if sim.emg {
        reserve(&mut emg, emg_n);
    }
    // Jitter from its own generator, drawn only when enabled (so the other
    // streams and an even clock stay bit for bit as without the option).
    let jitter = |sigma: f64, stream: u64| {
        (sigma > 0.0).then(|| (sigma, Xoshiro256::stream(seed, label(stream))))
    };
    let (mut sm, mut sf, mut se) = (
        Sampler::new(
            sim.motion_rate_hz,
            jitter(sim.sensor.motion_jitter_s, streams::MOTION_JITTER),
        ),
        Sampler::new(
            sim.force_rate_hz,
            jitter(sim.sensor.force_jitter_s, streams::FORCE_JITTER),
        ),
        Sampler::new(sim.emg_rate_hz, None),
    );
    let mp = &sim.muscles;
    let mut carriers: Vec<BandNoise> = (0..8)
        .map(|_| BandNoise::new(mp.carrier_hz, mp.carrier_q, sim.emg_rate_hz))
        .collect();
    let a_act = DT / mp.activation_tau_s;
    let mn = sim.sensor.motion_noise_m;
    let fn_ = sim.sensor.force_noise_n;
    let en = sim.sensor.emg_noise;
    let (qm, qf, qe) = (
        Quantiser::new(sim.sensor.motion_lsb_m),
        Quantiser::new(sim.sensor.force_lsb_n),
        Quantiser::new(sim.sensor.emg_lsb),
    );

    let start = env.intention(0.0);
    let mut p = start.p;
    let mut v = start.v;
    // Previous and current sampled quantities: position, sensor force, effort.
    let mut prev_p = p;
    let mut prev_f = [0.0; 3];
    let mut prev_e = 0.0;
    let mut eff = 0.0;
    let mut act = [0.0; 8];
    let mut row = [0.0; 8];
    for step in 0..=steps {
        let t = step as f64 * DT;
        let want = env.intention(t);
        let f_env = env.force(&p, &v);
        let mut f_hand = [0.0; 3];
        let mut acc = [0.0; 3];
        let mut f_sensor = [0.0; 3];
        for ax in 0..3 {
            let ff = g * (mass * want.a[ax] + want.f_env[ax]);
            let imp = k * (want.p[ax] - p[ax]) + d * (want.v[ax] - v[ax]);
            let noise = tremor[ax].step(r_tremor.normal()) + motor[ax].step(&mut r_motor);
            f_hand[ax] = ff + imp + noise;
            acc[ax] = (f_hand[ax] - f_env[ax]) / mass;
            // The sensor sits between hand and tool: it carries the tool's
            // inertia plus the tool's force on the environment.
            f_sensor[ax] = m_tool * acc[ax] + f_env[ax];
        }
        let e_target = effort(mp, &f_hand);
        if step == 0 {
            eff = e_target;
            prev_f = f_sensor;
            prev_e = eff;
        } else {
            eff += a_act * (e_target - eff);
        }
        let t0 = t - DT;
        // Devices sample the state linearly between the last two steps.
        while let Some(ts) = sm.due(t) {
            let u = if step == 0 { 1.0 } else { (ts - t0) / DT };
            let vals = [
                qm.apply(lerp(prev_p[0], p[0], u) + mn * r_mnoise.normal()),
                qm.apply(lerp(prev_p[1], p[1], u) + mn * r_mnoise.normal()),
                qm.apply(lerp(prev_p[2], p[2], u) + mn * r_mnoise.normal()),
            ];
            motion.push(ts, &vals);
            sm.advance();
        }
        while let Some(ts) = sf.due(t) {
            let u = if step == 0 { 1.0 } else { (ts - t0) / DT };
            let vals = [
                qf.apply(lerp(prev_f[0], f_sensor[0], u) + fn_ * r_fnoise.normal()),
                qf.apply(lerp(prev_f[1], f_sensor[1], u) + fn_ * r_fnoise.normal()),
                qf.apply(lerp(prev_f[2], f_sensor[2], u) + fn_ * r_fnoise.normal()),
            ];
            force.push(ts, &vals);
            sf.advance();
        }
        if sim.emg {
            while let Some(ts) = se.due(t) {
                let u = if step == 0 { 1.0 } else { (ts - t0) / DT };
                activations(mp, lerp(prev_e, eff, u), kappa, &mut act);
                for m in 0..8 {
                    let c = carriers[m].step(r_emg.normal());
                    row[m] = qe.apply(mp.gain[m] * (act[m] * c + en * r_emg.normal()));
                }
                emg.push(ts, &row);
                se.advance();
            }
        }
        prev_p = p;
        prev_f = f_sensor;
        prev_e = eff;
        env.advance(&p, &v, &f_env, DT);
        for ax in 0..3 {
            v[ax] += acc[ax] * DT;
            p[ax] += v[ax] * DT;
        }
    }

    let title = format!(
        "{}, {} ({} N)",
        sim.task.name(),
        match name {
            "low" => "low force".to_string(),
            "high" => "high force".to_string(),
            n => n.to_string(),
        },
        env.level()
    );
    Trial {
        name: name.to_string(),
        title: Some(title),
        source: PathBuf::from(format!("simulated/{}/{name}", sim.task.name())),
        motion,
        force,
        emg: sim.emg.then(|| Emg {
            stream: emg,
            kind: EmgKind::Raw,
            mvc: mvc(mp, sim.emg_rate_hz).to_vec(),
        }),
        bounds: Some(env.bounds()),
    }
}

/// A converter's quantisation: `v ↦ round(v/q)·q`. When `1/q` is an
/// integer (q = 10⁻ⁿ) it is computed as `round(v·s)/s` with `s = 1/q`
/// exact, so that a recorded value is the double nearest its decimal and
/// prints short. `q = 0`: unquantised.
#[derive(Debug, Clone, Copy)]
struct Quantiser {
    q: f64,
    s: f64,
}

impl Quantiser {
    fn new(q: f64) -> Quantiser {
        let s = if q > 0.0 { (1.0 / q).round() } else { 0.0 };
        Quantiser { q, s }
    }
    #[inline]
    fn apply(&self, v: f64) -> f64 {
        if self.q <= 0.0 {
            v
        } else if (self.s * self.q - 1.0).abs() < 1e-12 {
            // `+ 0.0` turns a rounded −0 into +0.
            (v * self.s).round() / self.s + 0.0
        } else {
            (v / self.q).round() * self.q + 0.0
        }
    }
}

#[inline]
fn lerp(a: f64, b: f64, u: f64) -> f64 {
    a + (b - a) * u
}

fn reserve(s: &mut Stream, n: usize) {
    s.t.reserve(n);
    for c in &mut s.columns {
        c.reserve(n);
    }
}
