//! Soak (ignored by default; 60 s of wall time): the client against the
//! emulator at 1 kHz with realtime pacing on loopback. Reports the client's
//! handling time per cycle (datagram received → reply sent, including the
//! command computation) p50 / p99 / max, and checks that no cycle was
//! missed by the client's processing (every reply within one period of its
//! datagram); the controller's view (answers in time, drops to monitoring)
//! is printed.
//!
//!   cargo test -p taskframe-robot-kuka-fri --release --test soak -- --ignored --nocapture
//!
//! `FRI_SOAK_S` sets the duration (default 60 s).
//!
//! "No cycle missed by the client's processing" is asserted twice: on the
//! CPU time the client thread spends per cycle (`cpu-time`'s thread clock:
//! decoding, the model, the command, encoding, the socket calls; blocked
//! waiting costs none), and on the wall-clock handling (receipt → reply,
//! which also catches a blocking call inside the cycle); both must stay
//! below the 1 ms period. The VM's steal time over the soak
//! (`/proc/stat`) is printed. On the project's
//! 2-vCPU VM both clocks show 2–3 isolated 0.4–8 ms excursions per minute,
//! which `examples/stall_probe.rs` reproduces without any FRI code (steal
//! charged to the running thread), so this soak fails there: run the
//! probe first to see whether a machine can hold 1 kHz
//! (docs/perf/kuka-fri.md).

use cpu_time::ThreadTime;
use nalgebra::{Vector3, Vector6};
use taskframe_core::plugin::BuildContext;
use taskframe_core::robot::{CommandFlags, RobotBackend, RobotCommand, RobotState};
use taskframe_robot_kuka_fri::{FriClient, FriParams};
use taskframe_robot_kuka_fri_emulator::emulator::Pacing;
use taskframe_robot_kuka_fri_emulator::{Emulator, EmulatorParams};
use taskframe_robot_sim::env::Free;
use taskframe_robot_sim::lwr::{LwrParams, SimLwr};

/// Per-cycle CPU time of the calling thread, µs (preallocated: no
/// allocation while cycling).
struct CpuProbe {
    us: Vec<u32>,
}

impl CpuProbe {
    fn new(n: usize) -> CpuProbe {
        CpuProbe {
            us: Vec::with_capacity(n),
        }
    }

    fn time<T>(&mut self, f: impl FnOnce() -> T) -> T {
        let t = ThreadTime::now();
        let r = f();
        if self.us.len() < self.us.capacity() {
            self.us
                .push(t.elapsed().as_micros().min(u32::MAX as u128) as u32);
        }
        r
    }

    /// (p50, p99, max) µs.
    fn summary(&mut self) -> (u32, u32, u32) {
        let slow: Vec<(usize, u32)> = self
            .us
            .iter()
            .copied()
            .enumerate()
            .filter(|(_, v)| *v >= 300)
            .collect();
        println!("cycles (index, CPU us) with >= 300 us of client CPU time: {slow:?}");
        self.us.sort_unstable();
        let q = |f: f64| {
            self.us
                .get(((self.us.len() as f64 - 1.0) * f) as usize)
                .copied()
                .unwrap_or(0)
        };
        (q(0.5), q(0.99), self.us.last().copied().unwrap_or(0))
    }
}

/// The machine's steal time so far, ms (`/proc/stat`, Linux), if readable.
fn steal_ms() -> Option<f64> {
    let s = std::fs::read_to_string("/proc/stat").ok()?;
    let cpu = s.lines().next()?;
    let steal: f64 = cpu.split_whitespace().nth(8)?.parse().ok()?;
    Some(steal * 10.0) // USER_HZ = 100
}

/// The soak's duration, s (`FRI_SOAK_S`, default 60).
fn soak_secs() -> f64 {
    std::env::var("FRI_SOAK_S")
        .ok()
        .and_then(|s| s.parse().ok())
        .unwrap_or(60.0)
}

/// The client's `[robot] realtime` (`FRI_SOAK_RT = "PRIORITY,CPU"`, e.g.
/// `"80,1"`, with the memory locked; unset: none).
fn soak_realtime() -> Option<taskframe_robot_kuka_fri::realtime::RealtimeParams> {
    let v = std::env::var("FRI_SOAK_RT").ok()?;
    let mut it = v.split(',').map(|x| x.trim().parse::<usize>().ok());
    let priority = it.next().flatten().map(|p| p as u8);
    let cpu = it.next().flatten();
    Some(taskframe_robot_kuka_fri::realtime::RealtimeParams {
        priority,
        lock_memory: true,
        cpu,
    })
}

/// The simulated arm behind the emulator (free space): `model`.
fn free_sim(model: &str) -> SimLwr {
    SimLwr::new(
        LwrParams {
            model: Some(model.into()),
            ..LwrParams::default()
        },
        Box::new(Free),
        &BuildContext::default(),
    )
    .unwrap()
}

/// What `soak_cycles` measured.
struct SoakRun {
    errors: usize,
    cpu: (u32, u32, u32),
    steal_ms: Option<f64>,
    holding_cycles: u64,
}

/// `n` cycles of a 1 cm, 0.5 Hz Cartesian motion around the start pose,
/// each timed on the thread's CPU clock.
fn soak_cycles(c: &mut dyn RobotBackend, s: &mut RobotState, n: usize) -> SoakRun {
    let p0 = s.pose;
    let mut cmd = RobotCommand {
        flags: CommandFlags::CARTESIAN_IMPEDANCE | CommandFlags::WRENCH,
        stiffness: Vector6::new(1000.0, 1000.0, 1000.0, 100.0, 100.0, 100.0),
        damping_ratio: Vector6::from_element(1.0),
        ..RobotCommand::default()
    };
    let mut errors = 0;
    let mut holding_cycles = 0;
    let mut cpu = CpuProbe::new(n);
    let steal0 = steal_ms();
    for k in 0..n {
        let t = k as f64 * 1e-3;
        let r = cpu.time(|| {
            cmd.pose = p0;
            cmd.pose.translation.vector +=
                Vector3::new(0.01 * (std::f64::consts::PI * t).sin(), 0.0, 0.0);
            c.cycle(&cmd, s)
        });
        if let Err(e) = r {
            errors += 1;
            println!("cycle {k}: {e}");
            break;
        }
        if s.flags.contains(taskframe_core::robot::StateFlags::HOLDING) {
            holding_cycles += 1;
        }
    }
    SoakRun {
        errors,
        cpu: cpu.summary(),
        steal_ms: steal0.zip(steal_ms()).map(|(a, b)| b - a),
        holding_cycles,
    }
}

#[test]
#[ignore = "60 s wall-clock soak; run with --ignored"]
fn soak_one_khz_realtime() {
    let secs = soak_secs();
    let mut c = FriClient::new(FriParams {
        bind: "127.0.0.1".into(),
        port: 0,
        connect_timeout_s: 20.0,
        realtime: soak_realtime(),
        ..FriParams::default()
    })
    .unwrap();
    let addr = c.bind().unwrap();
    let emu = Emulator::spawn(
        EmulatorParams {
            joint_stiffness: [0.0; 7],
            joint_damping: [0.0; 7],
            client: addr.to_string(),
            bind: "127.0.0.1:0".into(),
            pacing: Pacing::Realtime,
            ..EmulatorParams::default()
        },
        free_sim("iiwa14"),
    )
    .unwrap();
    let mut s = RobotState::default();
    c.start(&mut s).unwrap();
    let n = (secs * 1000.0) as usize;
    let start_sent = c.counters().sent;
    let run = soak_cycles(&mut c, &mut s, n);
    let (errors, steal) = (run.errors, run.steal_ms);
    let (cpu50, cpu99, cpu_max) = run.cpu;
    let h = c.handling().clone();
    let cnt = c.counters();
    let r = emu.stop();
    println!("soak realtime: {:?}", c.params().realtime);
    println!(
        "soak {secs} s: client CPU per cycle p50 {cpu50} us, p99 {cpu99} us, max {cpu_max} us; VM steal {steal:?} ms; {} cycles, wall handling p50 {:.1} us, p99 {:.1} us, max {:.1} us, {} cycles handled in 1 ms or more; client missed {}, controller: {} answers, {} in time, {} drops to monitoring",
        h.count(),
        h.quantile_us(0.5),
        h.quantile_us(0.99),
        h.max_us(),
        h.count_at_least_us(1000),
        cnt.missed,
        r.answers,
        r.in_time,
        r.drops_to_monitoring
    );
    assert_eq!(errors, 0, "{r:?}");
    assert!(cnt.sent - start_sent >= n as u64);
    // Wall-clock figures on a shared machine include preemption: the
    // processing target (p99 < 50 µs) is checked by the bench; here the
    // median.
    assert!(h.quantile_us(0.5) < 50.0);
    // No cycle missed by the client's processing: its CPU time per cycle
    // stays below the period (late answers, drops to monitoring and
    // wall-clock excursions from scheduling are reported above).
    assert!(cpu_max < 1000, "client CPU time {cpu_max} us in one cycle");
    // And on the wall clock (a blocking call in the cycle costs no CPU
    // time but shows here): every reply within one period of its datagram.
    assert_eq!(
        h.count_at_least_us(1000),
        0,
        "wall-clock handlings of 1 ms or more"
    );
}

/// FRI 1.x (LWR 4+): the FRI 1.x client against the FRI 1.x emulator at
/// 1 kHz, realtime pacing, joint impedance mode with the Cartesian law as
/// torque overlay (the `taskframe run` path), 60 s (`FRI_SOAK_S`).
#[test]
#[ignore = "60 s wall-clock soak; run with --ignored"]
fn soak_fri1_one_khz_realtime() {
    use taskframe_robot_kuka_fri::fri1_client::{Fri1Client, Fri1Params};
    use taskframe_robot_kuka_fri_emulator::fri1_emulator::{
        Fri1Control, Fri1Emulator, Fri1EmulatorParams,
    };
    let secs = soak_secs();
    let mut c = Fri1Client::new(Fri1Params {
        bind: "127.0.0.1".into(),
        port: 0,
        connect_timeout_s: 20.0,
        realtime: soak_realtime(),
        ..Fri1Params::default()
    })
    .unwrap();
    let addr = c.bind().unwrap();
    let emu = Fri1Emulator::spawn(
        Fri1EmulatorParams {
            client: addr.to_string(),
            bind: "127.0.0.1:0".into(),
            pacing: Pacing::Realtime,
            control: Fri1Control::JntImp,
            ..Fri1EmulatorParams::default()
        },
        free_sim("lwr4+"),
    )
    .unwrap();
    let mut s = RobotState::default();
    c.start(&mut s).unwrap();
    let n = (secs * 1000.0) as usize;
    // Counted from here (start answers the queued monitor-mode
    // measurements, skipping the ones queued before it ran).
    let c0 = c.counters();
    let start_sent = c0.sent;
    let run = soak_cycles(&mut c, &mut s, n);
    let (errors, steal, holding_cycles) = (run.errors, run.steal_ms, run.holding_cycles);
    let (cpu50, cpu99, cpu_max) = run.cpu;
    let h = c.handling().clone();
    let cnt = c.counters();
    let r = emu.stop();
    let d = |x: u64, y: u64| x - y;
    println!(
        "fri1 soak {secs} s: client CPU per cycle p50 {cpu50} us, p99 {cpu99} us, max {cpu_max} us; VM steal {steal:?} ms; controller {} cycles, {} answers, {} in time, {} drops to monitor; client handled {} cycles, handling p50 {:.1} us, p99 {:.1} us, max {:.1} us, {} handled in 1 ms or more; after start: missed {}, stale (skipped, queued behind a newer one) {}, holds {}, holding cycles {}",
        r.cycles,
        r.answers,
        r.in_time,
        r.drops_to_monitoring,
        h.count(),
        h.quantile_us(0.5),
        h.quantile_us(0.99),
        h.max_us(),
        h.count_at_least_us(1000),
        d(cnt.missed, c0.missed),
        d(cnt.stale, c0.stale),
        d(cnt.holds, c0.holds),
        holding_cycles,
    );
    assert_eq!(errors, 0, "{r:?}");
    assert!(r.error.is_none(), "{:?}", r.error);
    assert!(cnt.sent - start_sent >= n as u64);
    assert!(h.quantile_us(0.5) < 50.0);
    // No cycle missed by the client's processing: its CPU time per cycle
    // stays below the period (see the module doc).
    assert!(cpu_max < 1000, "client CPU time {cpu_max} us in one cycle");
    // And on the wall clock (a blocking call in the cycle costs no CPU
    // time but shows here): every reply within one period of its datagram.
    assert_eq!(
        h.count_at_least_us(1000),
        0,
        "wall-clock handlings of 1 ms or more"
    );
}
