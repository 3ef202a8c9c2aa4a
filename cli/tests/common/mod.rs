//! Helpers the binary-driving test files share: the binary, a fresh scratch folder, and a
//! check that a run succeeded (its stderr in the failure message).

// Each test file uses the subset it needs.
#![allow(dead_code)]

use std::path::PathBuf;
use std::process::{Command, Output};

/// The dem-cli binary under test.
pub fn bin() -> Command {
    Command::new(env!("CARGO_BIN_EXE_dem-cli"))
}

/// A fresh, empty folder `dem-{suite}-{pid}-{name}` in the temporary directory.
pub fn scratch(suite: &str, name: &str) -> PathBuf {
    let d = std::env::temp_dir().join(format!("dem-{suite}-{}-{name}", std::process::id()));
    let _ = std::fs::remove_dir_all(&d);
    std::fs::create_dir_all(&d).unwrap();
    d
}

/// `out`, after checking that the run behind it succeeded.
pub fn ok(out: Output, what: &str) -> Output {
    assert!(
        out.status.success(),
        "{what}: {}",
        String::from_utf8_lossy(&out.stderr)
    );
    out
}

/// A coarse specimen (Rmin 2 mm, about 300 disks) packed by the binary with `seed` into a
/// fresh folder of `suite`.
pub fn coarse_specimen(suite: &str, seed: &str) -> PathBuf {
    let p = scratch(suite, "specimen").join("coarse.txt");
    ok(
        bin()
            .args([
                "pack",
                "--rmin",
                "2.0",
                "--threads",
                "1",
                "--seed",
                seed,
                "--out",
            ])
            .arg(&p)
            .output()
            .unwrap(),
        "pack",
    );
    p
}
