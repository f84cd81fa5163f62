//! Writing files and directories so that a reader (or a resumed run) sees either the old
//! content or the new, never a half-written one. Here, in the lowest crate, because run
//! directories, policy checkpoints and the calibration cache all need it.

use std::fs::{self, File};
use std::io::{self, Write};
use std::path::{Path, PathBuf};

/// Writes `bytes` to `path` through a temporary file beside it (`<name>.tmp`), synced and then
/// renamed over `path`.
pub fn write_atomic(path: &Path, bytes: &[u8]) -> io::Result<()> {
    let tmp = tmp_sibling(path, "tmp");
    {
        let mut f = File::create(&tmp)?;
        f.write_all(bytes)?;
        f.sync_all()?;
    }
    fs::rename(&tmp, path)
}

/// A temporary directory path beside `dir` (`<name>.tmp<pid>`), with any
/// leftover of an earlier attempt by this process removed. Fill it, then
/// [`replace_dir`] moves it into place.
pub fn tmp_dir_beside(dir: &Path) -> PathBuf {
    let tmp = tmp_sibling(dir, &format!("tmp{}", std::process::id()));
    // Absent is the normal case; a leftover that cannot be removed fails the later writes.
    let _ = fs::remove_dir_all(&tmp);
    tmp
}

/// Moves the filled directory `tmp` to `dir`, replacing what `dir` held.
pub fn replace_dir(tmp: &Path, dir: &Path) -> io::Result<()> {
    if dir.exists() {
        fs::remove_dir_all(dir)?;
    }
    fs::rename(tmp, dir)
}

fn tmp_sibling(path: &Path, suffix: &str) -> PathBuf {
    let mut name = path.file_name().unwrap_or_default().to_os_string();
    name.push(".");
    name.push(suffix);
    path.with_file_name(name)
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn write_atomic_replaces_and_leaves_no_temporary() {
        let dir = std::env::temp_dir().join(format!("mjcf-fsio-{}", std::process::id()));
        fs::create_dir_all(&dir).unwrap();
        let path = dir.join("state.json");
        write_atomic(&path, b"old").unwrap();
        write_atomic(&path, b"new").unwrap();
        assert_eq!(fs::read(&path).unwrap(), b"new");
        let names: Vec<_> = fs::read_dir(&dir)
            .unwrap()
            .map(|e| e.unwrap().file_name())
            .collect();
        assert_eq!(names, vec![std::ffi::OsString::from("state.json")]);

        let target = dir.join("ckpt");
        for content in ["a", "b"] {
            let tmp = tmp_dir_beside(&target);
            fs::create_dir_all(&tmp).unwrap();
            fs::write(tmp.join("f"), content).unwrap();
            replace_dir(&tmp, &target).unwrap();
            assert!(!tmp.exists());
        }
        assert_eq!(fs::read_to_string(target.join("f")).unwrap(), "b");
        fs::remove_dir_all(&dir).unwrap();
    }
}
