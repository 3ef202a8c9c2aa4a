//! Helpers the test files share: the binary, a fresh scratch folder, a check that a run
//! succeeded (its stderr in the failure message), and coarse specimens packed in process.

// Each test file uses the subset it needs.
#![allow(dead_code)]

use dem_cli::genesis::{self, PackConfig, DEFAULT_SIGMA0};
use dem_cli::model::Model;
use dem_cli::specimen::Specimen;
use std::path::PathBuf;
use std::process::{Command, Output};

/// The dem-cli binary under test.
pub fn bin() -> Command {
    Command::new(env!("CARGO_BIN_EXE_dem-cli"))
}

/// A fresh, empty folder `{suite}-{name}` under cargo's scratch folder for integration tests
/// (`target/tmp`), not the machine's temporary directory: a run replaces the previous run's
/// folder of the same name, so runs do not pile up folders in /tmp, and a failed test's
/// files stay for inspection until the next run.
pub fn scratch(suite: &str, name: &str) -> PathBuf {
    let d = std::path::Path::new(env!("CARGO_TARGET_TMPDIR")).join(format!("{suite}-{name}"));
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

/// A specimen of the paper's 63.5 x 127 mm at `rmin` (m), packed in process from `seed` with
/// the default genesis (sandstone-10's modulus, one thread): the in-library tests' specimen.
pub fn packed(rmin: f64, seed: u64) -> Specimen {
    let m = Model::preset("sandstone-10").unwrap();
    let cfg = PackConfig {
        width: 0.0635,
        height: 0.127,
        rmin,
        rratio: 1.66,
        porosity: 0.16,
        seed,
        emod: m.emod * 1e6,
        sigma0: DEFAULT_SIGMA0,
        threads: 1,
    };
    let s = genesis::pack(&cfg, |_| {}).unwrap();
    Specimen::parse(&s.to_text(), "test").unwrap()
}

/// A campaign the model made on `spec` (its own curves: every fit starts at its answer, so
/// the smallest budgets do): one curve per `(confining MPa, max strain)` (confining "0": a
/// uniaxial test), at 1 /s on one thread, concatenated into `dir/campaign.csv`.
pub fn own_campaign(
    dir: &std::path::Path,
    spec: &std::path::Path,
    tests: &[(&str, &str)],
) -> PathBuf {
    let mut text = String::new();
    for (c, max) in tests {
        let out = dir.join(format!("made-{c}-{max}"));
        let test = if *c == "0" {
            vec!["uniaxial"]
        } else {
            vec!["triaxial", "--confining", c]
        };
        ok(
            bin()
                .arg("-q")
                .args(&test)
                .args([
                    "--strain-rate",
                    "1.0",
                    "--max-strain",
                    max,
                    "--threads",
                    "1",
                ])
                .arg("--specimen")
                .arg(spec)
                .arg("--out")
                .arg(&out)
                .output()
                .unwrap(),
            "the campaign's run",
        );
        let curve = std::fs::read_to_string(out.join("curve.csv")).unwrap();
        let skip = usize::from(!text.is_empty());
        for l in curve.lines().skip(skip) {
            text.push_str(l);
            text.push('\n');
        }
    }
    let p = dir.join("campaign.csv");
    std::fs::write(&p, text).unwrap();
    p
}

/// Every file under `dir` (recursively), by relative path, with its bytes, sorted by path.
pub fn tree(dir: &std::path::Path) -> Vec<(String, Vec<u8>)> {
    let mut v = Vec::new();
    let mut stack = vec![dir.to_path_buf()];
    while let Some(p) = stack.pop() {
        for e in std::fs::read_dir(&p).unwrap().flatten() {
            let path = e.path();
            if path.is_dir() {
                stack.push(path);
            } else {
                let rel = path.strip_prefix(dir).unwrap().display().to_string();
                v.push((rel, std::fs::read(&path).unwrap()));
            }
        }
    }
    v.sort();
    v
}
