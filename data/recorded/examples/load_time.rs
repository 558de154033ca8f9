//! Wall-clock and CPU time of loading the benchmark data set (2 trials of
//! 5 minutes, about 55 MB of CSV) with the `recorded` reader, as a whole
//! process would: `cargo run --release -p taskframe-data-recorded
//! --example load_time [-- THREADS [DIR]]` (THREADS = 0: all cores). With
//! DIR the data set and a `recipe.toml` for `taskframe analyze` are written
//! there and kept.
//!
//! CPU time is read from `/proc/self/stat` (Linux), so that a loaded
//! machine can be told apart from a slow reader.

#[path = "../benches/support/gen.rs"]
mod gen;

fn cpu_seconds() -> Option<f64> {
    let s = std::fs::read_to_string("/proc/self/stat").ok()?;
    let f: Vec<&str> = s.rsplit(')').next()?.split_whitespace().collect();
    Some((f.get(11)?.parse::<f64>().ok()? + f.get(12)?.parse::<f64>().ok()?) / 100.0)
}

fn main() {
    let threads: usize = std::env::args()
        .nth(1)
        .map_or(0, |s| s.parse().expect("THREADS must be a number"));
    let tmp = tempfile::tempdir().expect("temp dir");
    let root = match std::env::args().nth(2) {
        Some(dir) => std::path::PathBuf::from(dir),
        None => tmp.path().to_path_buf(),
    };
    let (trials, total) = gen::write_data_set(&root, 2, 300);
    std::fs::write(
        root.join("recipe.toml"),
        "name = \"bench\"\n\n[data]\nplugin = \"recorded\"\ntrials = [\"trial0\", \"trial1\"]\n\n[segmenter]\nplugin = \"manual\"\n",
    )
    .expect("write recipe");
    let opts = taskframe_data_recorded::ReadOptions {
        threads,
        ..Default::default()
    };
    if std::env::var_os("PARTS").is_some() {
        parts(&trials);
    }
    let n = 10;
    let c0 = cpu_seconds();
    let t0 = std::time::Instant::now();
    let mut best = f64::MAX;
    for _ in 0..n {
        let t = std::time::Instant::now();
        let loaded = taskframe_data_recorded::read_trials(&trials, &opts).expect("load");
        best = best.min(t.elapsed().as_secs_f64());
        std::hint::black_box(loaded);
    }
    let wall = t0.elapsed().as_secs_f64() / n as f64;
    let cpu = match (c0, cpu_seconds()) {
        (Some(a), Some(b)) => format!("{:.1} ms", (b - a) * 1e3 / n as f64),
        _ => "n/a".into(),
    };
    println!(
        "{:.1} MB in 2 trials: wall mean {:.1} ms, best {:.1} ms; CPU per load {cpu}",
        total as f64 / 1e6,
        wall * 1e3,
        best * 1e3
    );
}

/// Timings of the parts of one file's load (`PARTS=1`).
fn parts(trials: &[(String, std::path::PathBuf)]) {
    use taskframe_data_recorded::csv::Csv;
    let p = trials[0].1.join("emg.csv");
    let t = std::time::Instant::now();
    let mut bytes = Vec::new();
    for _ in 0..10 {
        bytes = std::fs::read(&p).unwrap();
    }
    println!("read emg.csv: {:.1} ms", t.elapsed().as_secs_f64() * 100.0);
    let csv = Csv::new(&bytes, &p).unwrap();
    let cols: Vec<usize> = (0..9).collect();
    let t = std::time::Instant::now();
    for _ in 0..10 {
        std::hint::black_box(csv.parse(&cols, 1).unwrap());
    }
    println!(
        "parse emg.csv 1 thread: {:.1} ms",
        t.elapsed().as_secs_f64() * 100.0
    );
    let t = std::time::Instant::now();
    for _ in 0..10 {
        std::hint::black_box(csv.parse(&[0], 1).unwrap());
    }
    println!(
        "parse emg.csv t only: {:.1} ms",
        t.elapsed().as_secs_f64() * 100.0
    );
    let t = std::time::Instant::now();
    for _ in 0..10 {
        std::hint::black_box(bytes.iter().filter(|&&b| b == b',').count());
    }
    println!("count commas: {:.1} ms", t.elapsed().as_secs_f64() * 100.0);
}
