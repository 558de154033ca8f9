//! Best-of-K timing of the pressing scene of `sim_speed` (robust on a loaded
//! machine: the fastest run is the one least disturbed): K runs (argument,
//! default 30) of 1 simulated second each; prints the fastest and the median
//! cycle time in ns.
//!
//! `cargo run --release -p taskframe-robot-sim --example sim_speed_min -- 30`

fn main() {
    let k: usize = std::env::args()
        .nth(1)
        .and_then(|s| s.parse().ok())
        .unwrap_or(30);
    let mut t: Vec<f64> = (0..k)
        .map(|_| taskframe_robot_sim::speed::pressing_scene(1).0 * 1e6)
        .collect();
    t.sort_by(f64::total_cmp);
    println!(
        "cycle: min {:.0} ns, median {:.0} ns ({k} runs of 1000 cycles)",
        t[0],
        t[k / 2]
    );
}
