//! The 10-minute trial of the bag-reading bench and of the `read_time`
//! example: pose and wrench at 100 Hz, 8-channel EMG at 1 kHz (720 000
//! messages once written as a bag), every column a smooth sine.

use taskframe_core::trial::{Emg, EmgKind, Stream, Trial};

/// The trial, named `name`.
pub fn trial(name: &str) -> Trial {
    let stream = |n: usize, rate: f64, names: &[&str]| {
        let mut s = Stream::with_names(names);
        let mut row = vec![0.0; names.len()];
        for k in 0..n {
            let t = k as f64 / rate;
            for (i, v) in row.iter_mut().enumerate() {
                *v = (0.7 * t + i as f64).sin();
            }
            s.push(t, &row);
        }
        s
    };
    let emg_names = ["PM", "LD", "AD", "PD", "BB", "TB", "FC", "EC"];
    Trial {
        name: name.into(),
        title: None,
        source: ".".into(),
        motion: stream(60_000, 100.0, &["x", "y", "z"]),
        force: stream(60_000, 100.0, &["fx", "fy", "fz"]),
        emg: Some(Emg {
            stream: stream(600_000, 1000.0, &emg_names),
            kind: EmgKind::Raw,
            mvc: vec![1.0; 8],
        }),
        bounds: None,
    }
}
