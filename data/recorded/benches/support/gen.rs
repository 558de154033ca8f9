//! Generator of the benchmark data set (shared by `benches/parse.rs` and
//! `examples/load_time.rs`): two trials of 5 minutes, motion and force at
//! 100 Hz, 8 EMG channels at 1 kHz, numbers with 4 to 6 decimals as real
//! loggers write them (about 55 MB of CSV).

use std::fmt::Write as _;
use std::path::{Path, PathBuf};

/// EMG column names.
pub const MUSCLES: [&str; 8] = ["PM", "LD", "AD", "PD", "BB", "TB", "FC", "EC"];

/// A deterministic pseudo-random sequence in [-1, 1) (xorshift64*).
struct Rng(u64);
impl Rng {
    fn next(&mut self) -> f64 {
        self.0 ^= self.0 >> 12;
        self.0 ^= self.0 << 25;
        self.0 ^= self.0 >> 27;
        let x = self.0.wrapping_mul(0x2545_F491_4F6C_DD1D);
        (x >> 11) as f64 / (1u64 << 52) as f64 - 1.0
    }
}

/// Writes one trial of `seconds` s; returns its size in bytes.
pub fn write_trial(dir: &Path, seconds: usize, seed: u64) -> usize {
    std::fs::create_dir_all(dir).unwrap();
    let mut rng = Rng(seed | 1);
    let mut size = 0;
    let mut put = |name: &str, s: String| {
        size += s.len();
        std::fs::write(dir.join(name), s).unwrap();
    };
    let n = seconds * 100;
    let mut motion = String::from("t,x,y,z\n");
    let mut force = String::from("t,fx,fy,fz\n");
    for k in 0..n {
        let t = k as f64 * 0.01 + 0.002 * rng.next().abs();
        let w = t * std::f64::consts::TAU / 1.3;
        let _ = writeln!(
            motion,
            "{t:.4},{:.6},{:.6},{:.6}",
            0.1 * w.sin() + 1e-4 * rng.next(),
            0.05 * w.cos() + 1e-4 * rng.next(),
            0.3 + 1e-4 * rng.next()
        );
        let _ = writeln!(
            force,
            "{t:.4},{:.5},{:.5},{:.5}",
            2.0 * w.cos() + 0.1 * rng.next(),
            1.0 * w.sin() + 0.1 * rng.next(),
            -16.2 + 0.3 * rng.next()
        );
    }
    let mut emg = String::from("t,");
    emg.push_str(&MUSCLES.join(","));
    emg.push('\n');
    for k in 0..seconds * 1000 {
        let _ = write!(emg, "{:.3}", k as f64 * 1e-3);
        for _ in 0..MUSCLES.len() {
            let _ = write!(emg, ",{:.6}", 0.2 * rng.next());
        }
        emg.push('\n');
    }
    put("motion.csv", motion);
    put("force.csv", force);
    put("emg.csv", emg);
    let mvc: Vec<String> = MUSCLES.iter().map(|m| format!("{m} = 0.3")).collect();
    // One segment per motion period (1.3 s), from 1 s to the end.
    let mut bounds = Vec::new();
    let mut a = 1.0f64;
    while a + 1.3 < seconds as f64 - 1.0 {
        bounds.push(format!("[{a:.1}, {:.1}]", a + 1.3));
        a += 1.3;
    }
    put(
        "trial.toml",
        format!(
            "name = \"bench\"\n[emg]\nkind = \"raw\"\nmvc = {{ {} }}\n[segments]\nbounds = [\n  {},\n]\n",
            mvc.join(", "),
            bounds.join(",\n  ")
        ),
    );
    size
}

/// Writes `n` trials `trial0`, `trial1`, … of `seconds` s under `root`;
/// returns `(name, dir)` per trial and the total size in bytes.
pub fn write_data_set(root: &Path, n: usize, seconds: usize) -> (Vec<(String, PathBuf)>, usize) {
    let mut total = 0;
    let trials = (0..n)
        .map(|i| {
            let d = root.join(format!("trial{i}"));
            total += write_trial(&d, seconds, 7 + i as u64);
            (format!("trial{i}"), d)
        })
        .collect();
    (trials, total)
}
