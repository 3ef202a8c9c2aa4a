//! Progress where stderr is not a terminal (issue 28 item 3): a piped run prints a plain line
//! every `DEM_PROGRESS_SECONDS`, and `-q` prints none; diagnose's stage lines ("start model:
//! error ...") go the same way, so `-q` silences a diagnosis whole. Counts are checked against the run's
//! elapsed time loosely (a loaded machine stretches a run, it cannot add lines), never speed.

mod common;

use common::{bin, coarse_specimen, ok, own_campaign, scratch};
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

#[test]
fn diagnose_prints_its_stages_when_piped_and_nothing_with_quiet() {
    let spec = coarse_specimen("progress-diagnose", "1");
    let dir = scratch("progress", "diagnose");
    let campaign = own_campaign(&dir, &spec, &[("1", "0.008"), ("2", "0.008")]);
    let stderr = |quiet: bool, name: &str| {
        let mut c = bin();
        if quiet {
            c.arg("-q");
        }
        c.args(["diagnose", "--strain-rate", "1.0", "--stop-after", "start"])
            .args(["--threads", "1", "--measured"])
            .arg(&campaign)
            .arg("--specimen")
            .arg(&spec)
            .arg("--out")
            .arg(dir.join(name));
        String::from_utf8_lossy(&ok(c.output().unwrap(), name).stderr).into_owned()
    };
    let piped = stderr(false, "piped");
    assert!(
        piped.contains("diagnose: scoring the starting model on 2 tests")
            && piped.contains("start model: error"),
        "{piped}"
    );
    let quiet = stderr(true, "quiet");
    assert!(quiet.is_empty(), "-q printed: {quiet:?}");
}
