//! File output that a reader never sees half-written: write to a temporary sibling, then rename.

use std::path::{Path, PathBuf};

use crate::error::{Error, Result};

/// A temporary sibling of `path` (same folder, so the rename is atomic), ending in `suffix`.
pub fn temporary_sibling(path: &Path, suffix: &str) -> PathBuf {
    let name = path.file_name().map(|n| n.to_string_lossy().into_owned()).unwrap_or_default();
    path.with_file_name(format!(".{name}.tmp{}{suffix}", std::process::id()))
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
