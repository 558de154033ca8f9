//! Machine check for 1 kHz work (no FRI code): a "client" thread does
//! about 7 µs of arithmetic every 1 ms while a second thread does about
//! 30 µs per 1 ms with 50 µs sleeps (the emulator's pattern), and the
//! client's per-iteration thread CPU time is recorded. On a machine fit for
//! a 1 kHz loop no iteration should take more than a few tens of µs; every
//! iteration of ≥ 300 µs is listed. Compare with the soak
//! (`tests/soak.rs`, docs/perf/kuka-fri.md): excursions seen here are the
//! machine's (preemption, VM steal charged to the running thread), not
//! the client's.
//!
//!   cargo run --release -p taskframe-robot-kuka-fri --example stall_probe [seconds]

use std::sync::atomic::{AtomicBool, Ordering};
use std::sync::Arc;
use std::time::{Duration, Instant};

use cpu_time::ThreadTime;

fn work(n: usize, acc: &mut f64) {
    for i in 0..n {
        *acc += (i as f64 * 1e-3 + *acc * 1e-9).sqrt();
    }
}

/// The machine's steal time so far, jiffies (`/proc/stat`), if readable.
fn steal() -> Option<u64> {
    let s = std::fs::read_to_string("/proc/stat").ok()?;
    s.lines().next()?.split_whitespace().nth(8)?.parse().ok()
}

fn main() {
    let secs: f64 = std::env::args()
        .nth(1)
        .and_then(|s| s.parse().ok())
        .unwrap_or(60.0);
    let stop = Arc::new(AtomicBool::new(false));
    let s2 = stop.clone();
    let other = std::thread::spawn(move || {
        let mut acc = 0.0;
        let t0 = Instant::now();
        let mut k = 0u64;
        while !s2.load(Ordering::Relaxed) {
            work(8000, &mut acc);
            k += 1;
            let next = t0 + Duration::from_micros(1000 * k);
            while Instant::now() < next {
                std::thread::sleep(Duration::from_micros(50));
            }
        }
        acc
    });
    let n = (secs * 1000.0) as usize;
    let mut slow = Vec::new();
    let mut us_all = Vec::with_capacity(n);
    let mut acc = 0.0;
    let steal0 = steal();
    let t0 = Instant::now();
    for k in 0..n {
        let t = ThreadTime::now();
        work(2000, &mut acc);
        let us = t.elapsed().as_micros() as u64;
        us_all.push(us);
        if us >= 300 {
            slow.push((k, us));
        }
        let next = t0 + Duration::from_micros(1000 * (k as u64 + 1));
        let now = Instant::now();
        if next > now {
            std::thread::sleep(next - now);
        }
    }
    stop.store(true, Ordering::Relaxed);
    let _ = other.join();
    us_all.sort_unstable();
    let q = |f: f64| us_all[((us_all.len() - 1) as f64 * f) as usize];
    let steal = steal0.zip(steal()).map(|(a, b)| (b - a) * 10);
    println!(
        "{n} iterations ({acc:.0}): CPU per iteration p50 {} us, p99 {} us, max {} us; {} of them >= 300 us: {slow:?}; VM steal {steal:?} ms",
        q(0.5),
        q(0.99),
        us_all[us_all.len() - 1],
        slow.len()
    );
}
