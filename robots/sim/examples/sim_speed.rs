//! Runs `sim-lwr` (defaults: semi-implicit, 1 substep, 1 kHz) pressing
//! 20 N on the `plane` while sliding, for N simulated seconds (argument,
//! default 20), and prints the wall time and the real-time factor. Run under
//! `perf stat -e task-clock` to see the CPU time on a loaded machine.
//!
//! `cargo run --release -p taskframe-robot-sim --example sim_speed -- 20`

fn main() {
    let seconds: u64 = std::env::args()
        .nth(1)
        .and_then(|s| s.parse().ok())
        .unwrap_or(20);
    let (wall, fz) = taskframe_robot_sim::speed::pressing_scene(seconds);
    println!(
        "{seconds} s simulated in {wall:.3} s wall: {:.0}x real time; final fz = {fz:.2} N",
        seconds as f64 / wall,
    );
}
