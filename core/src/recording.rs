//! Writing trials in the recording format (recording-format.md), used by
//! `taskframe simulate` and by tests. Numbers are written in Rust's shortest
//! round-trip form, so reading a written trial gives back the same bits.

use std::fmt::Write as _;
use std::path::Path;

use crate::error::{Error, Result};
use crate::trial::{EmgKind, Stream, Trial};

/// Appends `x` in its shortest round-trip form: Rust's `{}` (the shortest
/// digits that parse back to the same bits, in plain decimal) or `{:e}`
/// (the same digits with an exponent), whichever is shorter (`{}` on a tie).
/// So `2.41e-25` is not written as 27 zeros and digits, `1e-3` replaces
/// `0.001`, and `str::parse::<f64>` gives back `x` bit for bit (tested).
/// Every CSV taskframe writes uses it; JSON (serde_json, Ryū) is already
/// shortest.
pub fn push_number(s: &mut String, x: f64) {
    let start = s.len();
    let _ = write!(s, "{x}");
    let mid = s.len();
    let _ = write!(s, "{x:e}");
    let (plain, exp) = (mid - start, s.len() - mid);
    if exp < plain {
        s.replace_range(start..mid, "");
    } else {
        s.truncate(mid);
    }
}

/// CSV text of a stream: header `t,<names…>`, one line per sample.
pub fn stream_csv(stream: &Stream) -> String {
    let mut s = String::with_capacity(stream.len() * (stream.names.len() + 1) * 12);
    s.push('t');
    for n in &stream.names {
        s.push(',');
        s.push_str(n);
    }
    s.push('\n');
    for k in 0..stream.len() {
        push_number(&mut s, stream.t[k]);
        for c in &stream.columns {
            s.push(',');
            push_number(&mut s, c[k]);
        }
        s.push('\n');
    }
    s
}

/// The `trial.toml` manifest of a trial.
pub fn manifest_toml(trial: &Trial) -> String {
    let mut s = String::new();
    if let Some(title) = &trial.title {
        let _ = writeln!(s, "name = {}", toml_string(title));
    }
    if let Some(e) = &trial.emg {
        let _ = writeln!(s, "\n[emg]");
        let _ = writeln!(
            s,
            "kind = \"{}\"",
            match e.kind {
                EmgKind::Raw => "raw",
                EmgKind::Envelope => "envelope",
            }
        );
        let parts: Vec<String> = e
            .stream
            .names
            .iter()
            .zip(&e.mvc)
            .map(|(n, v)| format!("{} = {v:?}", toml_key(n)))
            .collect();
        let _ = writeln!(s, "mvc = {{ {} }}", parts.join(", "));
    }
    if let Some(b) = &trial.bounds {
        let _ = writeln!(s, "\n[segments]");
        let parts: Vec<String> = b.iter().map(|[a, e]| format!("[{a:?}, {e:?}]")).collect();
        let _ = writeln!(s, "bounds = [\n  {},\n]", parts.join(",\n  "));
    }
    s
}

fn toml_string(s: &str) -> String {
    toml::Value::String(s.to_string()).to_string()
}

fn toml_key(s: &str) -> String {
    if !s.is_empty()
        && s.chars()
            .all(|c| c.is_ascii_alphanumeric() || c == '_' || c == '-')
    {
        s.to_string()
    } else {
        toml_string(s)
    }
}

/// Writes `trial` as a trial directory `dir` (created if needed).
pub fn write_trial(dir: &Path, trial: &Trial) -> Result<()> {
    std::fs::create_dir_all(dir).map_err(|e| Error::io(dir, e))?;
    let w = |name: &str, text: String| {
        let p = dir.join(name);
        std::fs::write(&p, text).map_err(|e| Error::io(&p, e))
    };
    w("trial.toml", manifest_toml(trial))?;
    w("motion.csv", stream_csv(&trial.motion))?;
    w("force.csv", stream_csv(&trial.force))?;
    if let Some(e) = &trial.emg {
        w("emg.csv", stream_csv(&e.stream))?;
    }
    Ok(())
}
