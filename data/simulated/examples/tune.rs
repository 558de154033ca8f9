//! Prints the method.md §3 metrics of the simulated demonstrations for a
//! few seeds (a tuning aid): `cargo run --release -p
//! taskframe-data-simulated --example tune -- wiping 20`.
#[path = "../tests/common/mod.rs"]
mod common;

use taskframe_data_simulated::{simulate, SimParams, Task};

fn main() {
    let args: Vec<String> = std::env::args().collect();
    let task = match args.get(1).map(String::as_str) {
        Some("sawing") => Task::Sawing,
        Some("drilling") => Task::Drilling,
        _ => Task::Wiping,
    };
    let seeds: u64 = args.get(2).and_then(|s| s.parse().ok()).unwrap_or(5);
    let reps: usize = args.get(3).and_then(|s| s.parse().ok()).unwrap_or(10);
    let base: SimParams = match args.get(4) {
        Some(text) => toml::from_str(text).expect("TOML parameters"),
        None => SimParams::default(),
    };
    for seed in 0..seeds {
        let p = SimParams {
            task,
            seed,
            repetitions: reps,
            ..base.clone()
        };
        let trials = simulate(&p);
        let ps = common::phase_set(&trials);
        let mut line = format!("seed {seed:2}:");
        for ax in ["x", "y", "z"] {
            let m = common::axis(&ps, ax);
            line += &format!(
                " | {ax} f1 {:.2} f2 {:.3} wx {:.2} wF {:.2} qk {:.2} qb {:.2} qm {:.2} off {:.2}",
                m.f1, m.f2, m.w_pos, m.w_force, m.q_k, m.q_b, m.q_m, m.offset
            );
        }
        if task != Task::Drilling {
            line += &format!(" | s_z {:.3}", common::s_value(&ps, "z"));
        }
        let off = common::per_trial_offsets(&ps, if task == Task::Drilling { "x" } else { "z" });
        line += &format!(" | per trial {off:.2?}");
        let offy = common::per_trial_offsets(&ps, "y");
        line += &format!(" | y per trial {offy:.3?}");
        println!("{line}");
    }
}
