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
    let mut builder = tempfile::Builder::new();
    builder.prefix(TEMP_PREFIX).suffix(TEMP_SUFFIX);
    // A temporary file is private (0600); a result is the user's ordinary file, so it gets the
    // mode a plain `create` would give it (0666 less the umask).
    #[cfg(unix)]
    {
        use std::os::unix::fs::PermissionsExt;
        builder.permissions(std::fs::Permissions::from_mode(0o666));
    }
    let mut tmp = builder
        .tempfile_in(dir)
        .map_err(|e| CliError::Other(format!("cannot create a file in {}: {e}", dir.display())))?;
    tmp.write_all(bytes)?;
    tmp.as_file().sync_all()?;
    tmp.persist(path)
        .map_err(|e| CliError::Other(format!("cannot write {}: {}", path.display(), e.error)))?;
    Ok(())
}

/// Writes `v` to `path` as pretty JSON with a final newline, atomically, and returns the JSON
/// text (what `--json` prints, so stdout and the file agree).
pub fn write_json<T: serde::Serialize>(path: &Path, v: &T) -> Result<String> {
    let json = pretty_json(v)?;
    write(path, format!("{json}\n").as_bytes())?;
    Ok(json)
}

/// `v` as pretty JSON.
pub fn pretty_json<T: serde::Serialize>(v: &T) -> Result<String> {
    serde_json::to_string_pretty(v).map_err(|e| CliError::Other(e.to_string()))
}

#[cfg(test)]
mod tests {
    use super::*;

    #[cfg(unix)]
    #[test]
    fn regression_results_get_the_mode_of_a_plain_create_not_0600() {
        use std::os::unix::fs::PermissionsExt;
        let dir = tempfile::tempdir().unwrap();
        let plain = dir.path().join("plain.txt");
        std::fs::write(&plain, b"x").unwrap();
        let ours = dir.path().join("ours.txt");
        write(&ours, b"x").unwrap();
        let mode = |p: &Path| std::fs::metadata(p).unwrap().permissions().mode() & 0o777;
        assert_eq!(mode(&ours), mode(&plain));
    }

    #[test]
    fn replaces_the_old_content_whole() {
        let dir = tempfile::tempdir().unwrap();
        let p = dir.path().join("f.txt");
        write(&p, b"first, longer content").unwrap();
        write(&p, b"second").unwrap();
        assert_eq!(std::fs::read(&p).unwrap(), b"second");
        let leftovers = std::fs::read_dir(dir.path()).unwrap().count();
        assert_eq!(leftovers, 1, "no temporary file left behind");
    }
}
