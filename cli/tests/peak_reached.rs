//! A compression run stopped before its peak says so (`"peak_reached": false` in summary.json
//! and "no peak reached" in the printed summary), a run to the default strain says it reached
//! it, and `dem-cli compare` on a campaign holding a curve without its peak leaves that curve's
//! peak and later stages and its peak strength out of the error, and says so.

mod common;

use common::{bin, coarse_specimen, ok, scratch};
use std::path::Path;

fn uniaxial(spec: &Path, max_strain: &str, out: &Path) -> (String, serde_json::Value) {
    let o = ok(
        bin()
            .args(["-q", "uniaxial", "--specimen"])
            .arg(spec)
            .args([
                "--strain-rate",
                "0.5",
                "--threads",
                "1",
                "--max-strain",
                max_strain,
                "--out",
            ])
            .arg(out)
            .output()
            .unwrap(),
        "uniaxial",
    );
    let s = std::fs::read_to_string(out.join("summary.json")).unwrap();
    (
        String::from_utf8_lossy(&o.stdout).into_owned(),
        serde_json::from_str(&s).unwrap(),
    )
}

#[test]
fn a_run_stopped_before_its_peak_says_so_and_compare_leaves_its_peak_out() {
    let dir = scratch("peak-reached", "runs");
    let spec = coarse_specimen("peak-reached", "1");
    // 0.2 % of axial strain: below the coarse UCS specimen's peak strain (about 0.5 %).
    let (short_out, short) = uniaxial(&spec, "0.002", &dir.join("short"));
    assert_eq!(short["peak_reached"], false, "{short}");
    assert_eq!(short["stop_reason"], "reached --max-strain");
    assert!(
        short_out.contains("no peak reached by axial strain"),
        "{short_out}"
    );
    assert!(!short_out.contains("peak q"), "{short_out}");
    // The default --max-strain (5 %): the post-peak rules stop it after its peak.
    let (full_out, full) = uniaxial(&spec, "0.05", &dir.join("full"));
    assert_eq!(full["peak_reached"], true, "{full}");
    assert!(full_out.contains("peak q"), "{full_out}");
    assert!(
        full["axial_strain_at_peak"].as_f64().unwrap() > 0.002,
        "the short run must stop below the peak strain for this test to mean anything: {full}"
    );

    // A campaign of the two curves, the short one renamed.
    let text = |d: &str| std::fs::read_to_string(dir.join(d).join("curve.csv")).unwrap();
    let short_csv = text("short").replace("\nuniaxial,", "\nshort,");
    let full_csv = text("full");
    let body: String = full_csv.lines().skip(1).map(|l| format!("{l}\n")).collect();
    let campaign = dir.join("campaign.csv");
    std::fs::write(&campaign, format!("{short_csv}{body}")).unwrap();
    let cmp = dir.join("cmp");
    let o = ok(
        bin()
            .args(["-q", "compare", "--measured"])
            .arg(&campaign)
            .arg("--specimen")
            .arg(&spec)
            .args(["--strain-rate", "0.5", "--threads", "1", "--out"])
            .arg(&cmp)
            .output()
            .unwrap(),
        "compare",
    );
    let stdout = String::from_utf8_lossy(&o.stdout);
    assert!(
        stdout.contains("note: short: the measured curve ends before its peak"),
        "{stdout}"
    );
    assert!(
        !stdout.contains("note: uniaxial: the measured curve ends"),
        "{stdout}"
    );
    let report: serde_json::Value =
        serde_json::from_str(&std::fs::read_to_string(cmp.join("report.json")).unwrap()).unwrap();
    let test = |name: &str| {
        report["tests"]
            .as_array()
            .unwrap()
            .iter()
            .find(|t| t["test"] == name)
            .unwrap_or_else(|| panic!("no test {name} in {report}"))
            .clone()
    };
    let (s, f) = (test("short"), test("uniaxial"));
    for stage in ["peak", "post_peak", "residual"] {
        assert!(s["stages"][stage].is_null(), "short {stage}: {s}");
    }
    assert!(s["stages"]["elastic"].is_number(), "{s}");
    assert!(s["peak_strength_error_pct"].is_null(), "{s}");
    assert!(
        f["stages"]["peak"].is_number(),
        "the full curve keeps its peak: {f}"
    );
    assert!(f["peak_strength_error_pct"].is_number(), "{f}");
    let notes = report["notes"].as_array().unwrap();
    assert!(
        notes.iter().any(|n| n
            .as_str()
            .unwrap()
            .starts_with("short: the measured curve ends before its peak")),
        "{notes:?}"
    );
    let html = std::fs::read_to_string(cmp.join("report.html")).unwrap();
    assert!(html.contains("ends before its peak"));
}
