//! Test helpers: a small valid trial directory to break one file at a time.

use std::path::{Path, PathBuf};

use taskframe_core::{Error, Location, Trial};

pub const MOTION: &str = "t,x,y,z\n0,0,0,0\n0.25,1,0,0\n0.5,2,0,0\n0.75,3,0,0\n1,4,0,0\n";
pub const FORCE: &str = "t,fx,fy,fz\n0,0,0,-1\n0.5,0,0,-2\n1,0,0,-3\n";
pub const EMG: &str = "t,PM,LD\n0,0.1,0.2\n0.5,0.3,0.4\n1,0.5,0.6\n";
pub const MANIFEST: &str = r#"name = "base"

[emg]
kind = "raw"
mvc = { PM = 0.5, LD = 0.25 }

[segments]
bounds = [[0.1, 0.5], [0.5, 0.9]]
"#;

/// A trial directory in a temp folder.
pub struct Dir {
    pub tmp: tempfile::TempDir,
}

impl Dir {
    /// The valid base trial.
    pub fn base() -> Dir {
        let d = Dir::empty();
        d.put("trial.toml", MANIFEST);
        d.put("motion.csv", MOTION);
        d.put("force.csv", FORCE);
        d.put("emg.csv", EMG);
        d
    }
    pub fn empty() -> Dir {
        Dir {
            tmp: tempfile::tempdir().unwrap(),
        }
    }
    pub fn path(&self) -> &Path {
        self.tmp.path()
    }
    pub fn file(&self, name: &str) -> PathBuf {
        self.tmp.path().join(name)
    }
    pub fn put(&self, name: &str, text: &str) {
        std::fs::write(self.file(name), text).unwrap();
    }
    pub fn rm(&self, name: &str) {
        std::fs::remove_file(self.file(name)).unwrap();
    }
    pub fn read(&self) -> taskframe_core::Result<Trial> {
        taskframe_data_recorded::read_trial(self.path(), "trial")
    }
    /// The data error of reading this trial.
    pub fn err(&self) -> (Location, String) {
        data_err(self.read().expect_err("expected an error"))
    }
}

pub fn data_err(e: Error) -> (Location, String) {
    match e {
        Error::Data { location, message } => (location, message),
        other => panic!("expected a data error, got: {other}"),
    }
}

/// Asserts the error names `file` (file name), `line` and `key`, and that
/// the message (and the displayed error) contains `text`.
#[track_caller]
pub fn assert_at(
    (loc, msg): &(Location, String),
    file: &str,
    line: Option<usize>,
    key: Option<&str>,
    text: &str,
) {
    let shown = format!("{loc}: {msg}");
    assert_eq!(
        loc.file.file_name().and_then(|f| f.to_str()),
        Some(file),
        "{shown}"
    );
    assert_eq!(loc.line, line, "{shown}");
    assert_eq!(loc.key.as_deref(), key, "{shown}");
    assert!(msg.contains(text), "expected `{text}` in: {shown}");
    if let Some(l) = line {
        assert!(shown.contains(&format!("{file}:{l}")), "{shown}");
    }
}
