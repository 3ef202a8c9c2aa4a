//! Atomic file writes: write to a temporary file beside the target, flush, then rename.
//!
//! A reader (or a crash) never sees a half-written result: the file is either the old one,
//! absent, or complete.

use crate::error::{CliError, Result};
use std::io::Write;
use std::path::Path;

/// Name prefix of the temporary files (so a resumed run can sweep up those a kill left).
pub const TEMP_PREFIX: &str = ".dem-";
/// Name suffix of the temporary files.
pub const TEMP_SUFFIX: &str = ".tmp";

/// Writes `bytes` to `path` atomically.
pub fn write(path: &Path, bytes: &[u8]) -> Result<()> {
    let dir = path
        .parent()
        .filter(|p| !p.as_os_str().is_empty())
        .unwrap_or(Path::new("."));
    let mut tmp = tempfile::Builder::new()
        .prefix(TEMP_PREFIX)
        .suffix(TEMP_SUFFIX)
        .tempfile_in(dir)
        .map_err(|e| CliError::Other(format!("cannot create a file in {}: {e}", dir.display())))?;
    tmp.write_all(bytes)?;
    tmp.as_file().sync_all()?;
    tmp.persist(path)
        .map_err(|e| CliError::Other(format!("cannot write {}: {}", path.display(), e.error)))?;
    Ok(())
}
