//! File output that a reader never sees half-written: write to a temporary sibling, then rename.

use std::path::{Path, PathBuf};

use crate::error::{Error, Result};

/// A temporary sibling of `path` (same folder, so the rename is atomic), ending in `suffix`.
pub fn temporary_sibling(path: &Path, suffix: &str) -> PathBuf {
    let name = path.file_name().map(|n| n.to_string_lossy().into_owned()).unwrap_or_default();
    path.with_file_name(format!(".{name}.tmp{}{suffix}", std::process::id()))
}

/// Whether `name` is a temporary sibling's file name (`.NAME.tmpPID…`, see [`temporary_sibling`]).
fn is_temporary_name(name: &str) -> bool {
    name.strip_prefix('.')
        .and_then(|rest| rest.rsplit_once(".tmp"))
        .is_some_and(|(base, pid)| !base.is_empty() && pid.starts_with(|c: char| c.is_ascii_digit()))
}

/// Removes the temporary siblings a killed process left in `dir` (its own files only, not
/// subfolders). Call it with the folder's lock held: then no live writer owns one.
pub fn remove_stale_temporaries(dir: &Path) -> Result<()> {
    let Ok(entries) = std::fs::read_dir(dir) else { return Ok(()) };
    for entry in entries.flatten() {
        let stale =
            entry.file_type().is_ok_and(|t| t.is_file()) && entry.file_name().to_str().is_some_and(is_temporary_name);
        if stale {
            std::fs::remove_file(entry.path()).map_err(Error::io(&entry.path(), "cannot remove"))?;
        }
    }
    Ok(())
}

/// Moves a finished temporary file onto `path`; on failure the temporary file is removed.
pub fn rename_into_place(tmp: &Path, path: &Path) -> Result<()> {
    std::fs::rename(tmp, path).map_err(|e| {
        let _ = std::fs::remove_file(tmp);
        Error::io(path, "cannot rename into place")(e)
    })
}

/// Writes `bytes` to `path` atomically (temporary file in the same folder, then rename).
pub fn write_atomic(path: &Path, bytes: &[u8]) -> Result<()> {
    let tmp = temporary_sibling(path, "");
    std::fs::write(&tmp, bytes).map_err(|e| {
        let _ = std::fs::remove_file(&tmp);
        Error::io(path, "cannot write")(e)
    })?;
    rename_into_place(&tmp, path)
}

/// Name of the lock file a run holds in its results folder.
pub const LOCK: &str = ".safezones.lock";

/// An exclusive advisory lock on a results folder (`flock` on `<dir>/.safezones.lock`), held
/// while a run writes it. The kernel releases it when the holder exits, however it exits, so
/// a killed run leaves no stale lock; the file records the holder's pid for the message and
/// is removed when the lock is dropped.
#[derive(Debug)]
pub struct FolderLock {
    file: std::fs::File,
    path: PathBuf,
}

impl FolderLock {
    /// Takes the lock of `dir` (creating the folder), or fails at once naming the holder.
    pub fn acquire(dir: &Path) -> Result<FolderLock> {
        std::fs::create_dir_all(dir).map_err(Error::io(dir, "cannot create folder"))?;
        let path = dir.join(LOCK);
        loop {
            let file = std::fs::OpenOptions::new()
                .read(true)
                .write(true)
                .create(true)
                .truncate(false)
                .open(&path)
                .map_err(Error::io(&path, "cannot open"))?;
            match file.try_lock() {
                Ok(()) => {}
                Err(std::fs::TryLockError::WouldBlock) => {
                    let holder = std::fs::read_to_string(&path).unwrap_or_default();
                    let holder = holder.trim();
                    return Err(Error::invalid(
                        &path,
                        "--out",
                        format!(
                            "the folder is locked by a run that is still writing it ({}); allowed: wait for it to \
                             finish, or another --out",
                            if holder.is_empty() { "holder unknown".to_string() } else { holder.to_string() }
                        ),
                    ));
                }
                Err(std::fs::TryLockError::Error(e)) => return Err(Error::io(&path, "cannot lock")(e)),
            }
            // A holder that was finishing may have removed the file between our open and our
            // lock: then we hold a lock on a file no one else can find, so take the new one.
            if same_file(&file, &path) {
                let mut lock = FolderLock { file, path };
                lock.record_holder()?;
                return Ok(lock);
            }
        }
    }

    fn record_holder(&mut self) -> Result<()> {
        use std::io::{Seek, Write};
        let text = format!("pid {}", std::process::id());
        self.file
            .set_len(0)
            .and_then(|_| self.file.seek(std::io::SeekFrom::Start(0)))
            .and_then(|_| self.file.write_all(text.as_bytes()))
            .map_err(Error::io(&self.path, "cannot write"))
    }
}

#[cfg(unix)]
fn same_file(file: &std::fs::File, path: &Path) -> bool {
    use std::os::unix::fs::MetadataExt;
    match (file.metadata(), std::fs::metadata(path)) {
        (Ok(a), Ok(b)) => a.dev() == b.dev() && a.ino() == b.ino(),
        _ => false,
    }
}

#[cfg(not(unix))]
fn same_file(_file: &std::fs::File, path: &Path) -> bool {
    path.exists()
}

impl Drop for FolderLock {
    fn drop(&mut self) {
        // Removed while still held, so no one can lock the old file and find it gone later.
        let _ = std::fs::remove_file(&self.path);
    }
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn only_temporary_siblings_are_stale_temporaries() {
        let sibling = temporary_sibling(Path::new("/x/runs.csv"), "");
        assert!(is_temporary_name(sibling.file_name().unwrap().to_str().unwrap()));
        for name in [".runs.csv.tmp123", ".summary.csv.tmp9.png"] {
            assert!(is_temporary_name(name), "{name}");
        }
        for name in [LOCK, "runs.csv", ".tmp12", "runs.csv.tmp12", ".runs.csv.tmpx", ".hidden"] {
            assert!(!is_temporary_name(name), "{name}");
        }
    }
}
