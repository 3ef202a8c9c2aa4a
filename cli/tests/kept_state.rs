//! `--keep-state` and `--from-state`: a compression test started from the consolidated state
//! another run kept writes the same bytes as the same test (the same specimen, model and
//! confining stress, consolidated the same way) run from scratch; a kept state that does not
//! fit (another confining stress, another checkpoint format, a foreign file, model flags
//! beside it) is refused with exit code 2.

mod common;

use common::{bin, coarse_specimen, ok, scratch};
use std::path::{Path, PathBuf};

const LOADING: [&str; 8] = [
    "--strain-rate",
    "0.5",
    "--output-every",
    "0.0002",
    "--threads",
    "2",
    "--snapshots",
    "2",
];

fn run(
    args: &[&str],
    spec_or_state: &[&str],
    max_strain: &str,
    out: &Path,
) -> std::process::Output {
    bin()
        .arg("-q")
        .args(args)
        .args(spec_or_state)
        .args(LOADING)
        .args(["--max-strain", max_strain, "--out"])
        .arg(out)
        .output()
        .unwrap()
}

/// summary.json without what names how the run was started (`settings`) and its time.
fn summary(dir: &Path) -> serde_json::Value {
    let text = std::fs::read_to_string(dir.join("summary.json")).unwrap();
    let mut v: serde_json::Value = serde_json::from_str(&text).unwrap();
    let m = v.as_object_mut().unwrap();
    m.remove("settings");
    m.remove("wall_seconds");
    v
}

fn kept(dir: &Path, spec: &str) -> PathBuf {
    let first = dir.join("kept");
    let out = run(
        &["triaxial", "--confining", "2", "--keep-state"],
        &["--specimen", spec],
        "0.002",
        &first,
    );
    let out = ok(out, "triaxial --keep-state");
    assert!(String::from_utf8_lossy(&out.stdout).contains("state.bin"));
    first.join("state.bin")
}

#[test]
fn a_test_from_a_kept_state_writes_the_bytes_of_the_same_test_from_scratch() {
    let dir = scratch("kept-state", "same");
    let spec = coarse_specimen("kept-state-same", "1");
    let spec = spec.to_str().unwrap();
    let state = kept(&dir, spec);
    assert!(state.exists(), "no state.bin kept");
    let (from, scratch_run) = (dir.join("from-state"), dir.join("from-scratch"));
    // Loaded further than the run that kept it: the same specimen consolidated to 2 MPa.
    let tri = ["triaxial", "--confining", "2"];
    ok(
        run(
            &tri,
            &["--from-state", state.to_str().unwrap()],
            "0.008",
            &from,
        ),
        "from state",
    );
    ok(
        run(&tri, &["--specimen", spec], "0.008", &scratch_run),
        "from scratch",
    );
    let mut names: Vec<_> = std::fs::read_dir(&scratch_run)
        .unwrap()
        .map(|e| e.unwrap().file_name())
        .collect();
    names.sort();
    assert!(names.len() >= 5, "{names:?}");
    for name in names {
        let name = name.to_string_lossy();
        if name == "summary.json" {
            assert_eq!(summary(&from), summary(&scratch_run));
        } else {
            let (a, b) = (
                std::fs::read(from.join(&*name)).unwrap(),
                std::fs::read(scratch_run.join(&*name)).unwrap(),
            );
            assert!(a == b, "{name} differs between from-state and from-scratch");
        }
    }
    // A run without --keep-state keeps nothing: the checkpoint goes at the end, as before.
    assert!(!from.join("state.bin").exists() && !from.join("checkpoint.bin").exists());
}

#[test]
fn a_kept_state_that_does_not_fit_is_refused() {
    let dir = scratch("kept-state", "refused");
    let spec = coarse_specimen("kept-state-refused", "2");
    let state = kept(&dir, spec.to_str().unwrap());
    let s = state.to_str().unwrap();
    let refused = |args: &[&str], state: &str, mention: &str| {
        let out = dir.join("refused");
        let o = run(args, &["--from-state", state], "0.004", &out);
        let err = String::from_utf8_lossy(&o.stderr);
        assert_eq!(o.status.code(), Some(2), "{args:?}: {err}");
        assert!(
            err.contains(mention),
            "{args:?}: {err} should mention {mention:?}"
        );
        assert!(!out.exists(), "{args:?}: a folder was made");
    };
    refused(
        &["triaxial", "--confining", "3"],
        s,
        "accepted 2 (the kept state's",
    );
    refused(&["uniaxial"], s, "--confining (MPa) = 0");
    refused(
        &["triaxial", "--confining", "2", "--precision", "f32"],
        s,
        "--precision",
    );
    refused(
        &["triaxial", "--confining", "2", "--set", "pb_ten=5"],
        s,
        "carries the specimen and the model",
    );
    // Another checkpoint format: the format number after the magic bytes changed.
    let mut bytes = std::fs::read(&state).unwrap();
    bytes[8] = bytes[8].wrapping_add(1);
    let other = dir.join("other-format.bin");
    std::fs::write(&other, &bytes).unwrap();
    refused(
        &["triaxial", "--confining", "2"],
        other.to_str().unwrap(),
        "this dem-cli reads format",
    );
    let foreign = dir.join("foreign.bin");
    std::fs::write(&foreign, b"not a state at all").unwrap();
    refused(
        &["triaxial", "--confining", "2"],
        foreign.to_str().unwrap(),
        "not a dem checkpoint",
    );
}
