//! The root crate's one way to write a file: atomically (forage-policy's
//! temporary file, fsync and rename, so a kill leaves the old file or the new
//! one), creating missing parent folders, with every error naming the file —
//! a full disk or a read-only folder says which file of which run failed
//! (issue #38).
use std::path::{Path, PathBuf};

use anyhow::{Context, Result};

/// Write `bytes` to `path` atomically, creating its missing parent folders;
/// errors name the file (or the folder that could not be made).
pub fn write_atomic(path: &Path, bytes: &[u8]) -> Result<()> {
    let dir = match path.parent() {
        Some(d) if !d.as_os_str().is_empty() => d.to_path_buf(),
        _ => PathBuf::from("."),
    };
    std::fs::create_dir_all(&dir)
        .with_context(|| format!("cannot create folder {}", dir.display()))?;
    forage_policy::write_atomic(path, bytes)
        .with_context(|| format!("cannot write {}", path.display()))
}
