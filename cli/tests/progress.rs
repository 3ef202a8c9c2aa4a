//! Progress where stderr is not a terminal (issue 28 item 3): a piped run prints a plain line
//! every `DEM_PROGRESS_SECONDS`, and `-q` prints none. Counts are checked against the run's
//! elapsed time loosely (a loaded machine stretches a run, it cannot add lines), never speed.

mod common;

use common::{bin, coarse_specimen, ok, scratch};
use std::time::Instant;

// Short against the run: at the default rate the coarse UCS test can finish in under a second
// on an idle machine (0.86 s in CI), which left fewer than five intervals of 0.2 s to count.
const INTERVAL_S: f64 = 0.05;

/// Runs a coarse UCS test with stderr piped; returns its progress lines, its curve.csv and
/// the seconds it took.
fn run(quiet: bool, name: &str) -> (Vec<String>, Vec<u8>, f64) {
    let spec = coarse_specimen("progress", "1");
    let out = scratch("progress", name).join("ucs");
    let mut c = bin();
    c.args([
        "uniaxial",
        "--max-strain",
        "0.02",
        "--strain-rate",
        "0.0625",
        "--threads",
        "1",
        "--specimen",
    ])
    .arg(&spec)
    .arg("--out")
    .arg(&out)
    .env("DEM_PROGRESS_SECONDS", INTERVAL_S.to_string());
    if quiet {
        c.arg("-q");
    }
    let t = Instant::now();
    let o = ok(c.output().unwrap(), name);
    let elapsed = t.elapsed().as_secs_f64();
    let lines = String::from_utf8_lossy(&o.stderr)
        .lines()
        .filter(|l| l.contains("axial strain"))
        .map(str::to_string)
        .collect();
    (
        lines,
        std::fs::read(out.join("curve.csv")).unwrap(),
        elapsed,
    )
}

#[test]
fn lines_at_the_interval_when_piped_and_none_with_quiet() {
    let (lines, curve, elapsed) = run(false, "piped");
    let most = (elapsed / INTERVAL_S).floor() as usize;
    assert!(
        elapsed >= 5.0 * INTERVAL_S,
        "the run took {elapsed:.2} s: too short to count lines at {INTERVAL_S} s"
    );
    // The ticker runs only while the test loads; loading the specimen and writing the outputs
    // take part of the elapsed time, so the lower bound is loose.
    assert!(
        lines.len() <= most && lines.len() * 4 >= most,
        "{} lines in {elapsed:.2} s at {INTERVAL_S} s: {lines:?}",
        lines.len()
    );
    for l in &lines {
        let ok = l.starts_with('[')
            && l.as_bytes().get(9) == Some(&b']')
            && l.contains("] axial strain ")
            && l.contains(" of 0.02 (")
            // No message before the first output point.
            && (l.ends_with(" %)") || (l.contains(" %), q ") && l.ends_with(" MPa")));
        assert!(ok, "not a progress line: {l:?}");
    }
    let (quiet, quiet_curve, _) = run(true, "quiet");
    assert!(quiet.is_empty(), "-q printed progress: {quiet:?}");
    assert_eq!(curve, quiet_curve, "progress changed the curve");
}
