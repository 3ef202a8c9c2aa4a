//! Bad input: a one-line error naming the field and the accepted range, exit code 2, and no
//! output folder left behind.

mod common;

use std::path::PathBuf;
use std::process::Command;

fn scratch(name: &str) -> PathBuf {
    common::scratch("bad-input", name)
}

/// Runs dem-cli in `dir`; returns (exit code, stderr).
fn dem(dir: &PathBuf, args: &[&str]) -> (i32, String) {
    let out = Command::new(env!("CARGO_BIN_EXE_dem-cli"))
        .args(args)
        .current_dir(dir)
        .output()
        .unwrap();
    (
        out.status.code().unwrap_or(-1),
        String::from_utf8_lossy(&out.stderr).into_owned(),
    )
}

fn rejects(name: &str, args: &[&str], mentions: &[&str]) {
    let dir = scratch(name);
    let mut all: Vec<&str> = args.to_vec();
    all.extend(["--out", "result"]);
    let (code, err) = dem(&dir, &all);
    assert_eq!(code, 2, "{name}: exit code {code}, stderr: {err}");
    let line = err
        .lines()
        .find(|l| l.starts_with("error"))
        .unwrap_or_else(|| panic!("{name}: no error line in {err}"));
    for m in mentions {
        assert!(
            line.contains(m),
            "{name}: error line {line:?} should mention {m:?}"
        );
    }
    assert!(
        !dir.join("result").exists(),
        "{name}: an output folder was left behind"
    );
    let _ = std::fs::remove_dir_all(&dir);
}

#[test]
fn negative_size_is_rejected() {
    rejects(
        "negative-rmin",
        &["triaxial", "--confining", "2", "--rmin", "-1"],
        &["--rmin", "-1", "> 0"],
    );
    rejects(
        "zero-width",
        &["uniaxial", "--width", "0"],
        &["--width", "0", "> 0"],
    );
}

#[test]
fn porosity_outside_zero_one_is_rejected() {
    rejects(
        "porosity",
        &["uniaxial", "--porosity", "1.5"],
        &["--porosity", "1.5", "(0, 1)"],
    );
}

#[test]
fn negative_confining_stress_is_rejected() {
    rejects(
        "confining",
        &["triaxial", "--confining", "-2"],
        &["--confining", "-2", "[0, 1000]"],
    );
}

#[test]
fn unknown_material_is_rejected() {
    rejects(
        "material",
        &["uniaxial", "--material", "granite"],
        &["--material", "granite", "sandstone-10"],
    );
}

#[test]
fn unknown_set_key_is_rejected() {
    rejects(
        "set-key",
        &["uniaxial", "--set", "pb_strength=3"],
        &["pb_strength", "pb_ten"],
    );
    rejects(
        "set-range",
        &["uniaxial", "--set", "fric=-1"],
        &["fric", "-1", "[0, 10]"],
    );
}

#[test]
fn malformed_model_file_is_rejected() {
    let dir = scratch("model-file");
    std::fs::write(dir.join("bad.toml"), "emod = [1, 2\n").unwrap();
    let (code, err) = dem(
        &dir,
        &["uniaxial", "--model", "bad.toml", "--out", "result"],
    );
    assert_eq!(code, 2, "{err}");
    assert!(
        err.contains("bad.toml") && err.contains("model file"),
        "{err}"
    );
    assert!(!dir.join("result").exists());
    std::fs::write(dir.join("units.toml"), "pb_ten = -4\n").unwrap();
    let (code, err) = dem(
        &dir,
        &["uniaxial", "--model", "units.toml", "--out", "result"],
    );
    assert_eq!(code, 2, "{err}");
    assert!(err.contains("pb_ten") && err.contains("MPa"), "{err}");
}

#[test]
fn unparsable_specimen_file_is_rejected() {
    let dir = scratch("specimen");
    std::fs::write(dir.join("s.txt"), "# dem specimen v1\nshape = rectangle\nwidth_mm = 63.5\nheight_mm = 127\nseed = 1\nrmin_mm = 1\nrratio = 1.66\nporosity = 0.16\nemod_mpa = 1000\ndisks = 2\nx_mm y_mm r_mm\n1 1 1\n2 two 1\n").unwrap();
    let (code, err) = dem(
        &dir,
        &["uniaxial", "--specimen", "s.txt", "--out", "result"],
    );
    assert_eq!(code, 2, "{err}");
    assert!(err.contains("s.txt:13") && err.contains("y_mm"), "{err}");
    assert!(!dir.join("result").exists());
    let (code, err) = dem(
        &dir,
        &["uniaxial", "--specimen", "missing.txt", "--out", "result"],
    );
    assert_eq!(code, 2, "{err}");
    assert!(err.contains("missing.txt"), "{err}");
}
