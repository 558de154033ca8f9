//! Atomic output: a run writes into a temporary sibling directory and
//! renames it into place only when everything succeeded, so a failed run
//! leaves no half-written output.

use std::path::{Path, PathBuf};

use crate::error::{Error, Result};

/// Runs `write` on a fresh temporary directory next to `dir`, then replaces
/// `dir` with it. On error the temporary directory is removed and `dir` is
/// left as it was.
pub fn write_dir_atomically<T>(dir: &Path, write: impl FnOnce(&Path) -> Result<T>) -> Result<T> {
    let parent = dir
        .parent()
        .filter(|p| !p.as_os_str().is_empty())
        .map(Path::to_path_buf)
        .unwrap_or_else(|| PathBuf::from("."));
    std::fs::create_dir_all(&parent).map_err(|e| Error::io(&parent, e))?;
    let base = dir
        .file_name()
        .map(|s| s.to_string_lossy().into_owned())
        .unwrap_or_else(|| "out".into());
    let tmp = parent.join(format!(".{base}.tmp-{}", std::process::id()));
    if tmp.exists() {
        std::fs::remove_dir_all(&tmp).map_err(|e| Error::io(&tmp, e))?;
    }
    std::fs::create_dir_all(&tmp).map_err(|e| Error::io(&tmp, e))?;
    let out = match write(&tmp) {
        Ok(v) => v,
        Err(e) => {
            let _ = std::fs::remove_dir_all(&tmp);
            return Err(e);
        }
    };
    if dir.exists() {
        let old = parent.join(format!(".{base}.old-{}", std::process::id()));
        std::fs::rename(dir, &old).map_err(|e| Error::io(dir, e))?;
        std::fs::rename(&tmp, dir).map_err(|e| Error::io(dir, e))?;
        let _ = std::fs::remove_dir_all(&old);
    } else {
        std::fs::rename(&tmp, dir).map_err(|e| Error::io(dir, e))?;
    }
    Ok(out)
}

/// Writes a file atomically (temporary file in the same folder, renamed).
pub fn write_file_atomically(path: &Path, bytes: &[u8]) -> Result<()> {
    let tmp = path.with_extension(format!("tmp-{}", std::process::id()));
    std::fs::write(&tmp, bytes).map_err(|e| Error::io(&tmp, e))?;
    std::fs::rename(&tmp, path).map_err(|e| Error::io(path, e))
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn failed_write_leaves_nothing() {
        let root = std::env::temp_dir().join(format!("tf-atomic-{}", std::process::id()));
        let dir = root.join("out");
        let r: Result<()> = write_dir_atomically(&dir, |tmp| {
            std::fs::write(tmp.join("a.txt"), "x").unwrap();
            Err(Error::stage("test", "boom"))
        });
        assert!(r.is_err());
        assert!(!dir.exists());
        assert_eq!(std::fs::read_dir(&root).unwrap().count(), 0);
        write_dir_atomically(&dir, |tmp| {
            std::fs::write(tmp.join("a.txt"), "y").map_err(|e| Error::io(tmp, e))
        })
        .unwrap();
        assert_eq!(std::fs::read_to_string(dir.join("a.txt")).unwrap(), "y");
        std::fs::remove_dir_all(&root).unwrap();
    }
}
