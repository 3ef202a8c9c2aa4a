//! `dem-cli rerun DIR`: a run's folder reproduced from its own record holds the same bytes in
//! every file (wall_seconds apart, as the golden guard normalises it): from summary.json, a
//! triaxial test on a specimen file, a uniaxial test that packed its own specimen and a TWHC
//! annulus; from report.json, calibrate.json, sweep.json and diagnose.json, a comparison, a
//! calibration, a sweep and a diagnosis stopped after its start (all at coarse resolution, on
//! a campaign the model made, with the smallest budgets); a record of another dem version, a
//! changed specimen file or a changed measured campaign is refused.

mod common;

use common::{bin, coarse_specimen, ok, own_campaign, scratch};
use std::path::Path;
use std::process::Output;

/// Every file in `dir` and its subfolders by relative path, summary.json with its
/// wall_seconds value blanked.
fn files(dir: &Path) -> Vec<(String, Vec<u8>)> {
    let mut v: Vec<(String, Vec<u8>)> = Vec::new();
    for e in std::fs::read_dir(dir).unwrap() {
        let e = e.unwrap();
        let name = e.file_name().to_string_lossy().into_owned();
        if e.path().is_dir() {
            v.extend(
                files(&e.path())
                    .into_iter()
                    .map(|(f, b)| (format!("{name}/{f}"), b)),
            );
            continue;
        }
        let mut bytes = std::fs::read(e.path()).unwrap();
        if name == "summary.json" {
            let text = String::from_utf8(bytes).unwrap();
            bytes = text
                .lines()
                .filter(|l| !l.trim_start().starts_with("\"wall_seconds\""))
                .collect::<Vec<_>>()
                .join("\n")
                .into_bytes();
        }
        v.push((name, bytes));
    }
    v.sort();
    v
}

fn rerun(from: &Path, to: &Path, extra: &[&str]) -> Output {
    bin()
        .args(["-q", "rerun"])
        .arg(from)
        .arg("--out")
        .arg(to)
        .args(extra)
        .output()
        .unwrap()
}

/// Runs `args` into `name`, reruns it into `name-again`, and checks every file is the same.
fn reproduces(suite_dir: &Path, name: &str, args: &[&str]) -> std::path::PathBuf {
    let first = suite_dir.join(name);
    let again = suite_dir.join(format!("{name}-again"));
    let out = bin()
        .arg("-q")
        .args(args)
        .arg("--out")
        .arg(&first)
        .output()
        .unwrap();
    ok(out, name);
    // stdout is not compared: it names the folder and the time taken.
    ok(rerun(&first, &again, &[]), &format!("rerun {name}"));
    let (a, b) = (files(&first), files(&again));
    let names = |v: &[(String, Vec<u8>)]| v.iter().map(|f| f.0.clone()).collect::<Vec<_>>();
    assert_eq!(names(&a), names(&b), "{name}: not the same files");
    assert!(a.len() >= 3, "{name}: wrote only {:?}", names(&a));
    for ((f, x), (_, y)) in a.iter().zip(&b) {
        assert!(x == y, "{name}: {f} differs between the run and its rerun");
    }
    first
}

#[test]
fn a_triaxial_folder_is_reproduced_from_its_summary() {
    let dir = scratch("rerun", "triaxial");
    let spec = coarse_specimen("rerun-triaxial", "1");
    let spec = spec.to_str().unwrap();
    let first = reproduces(
        &dir,
        "tri",
        &[
            "triaxial",
            "--confining",
            "2",
            "--specimen",
            spec,
            "--strain-rate",
            "0.5",
            "--max-strain",
            "0.01",
            "--cycle",
            "0.003",
            "--snapshots",
            "2",
            "--effect",
            "rolling=0.2",
            "--set",
            "pb_ten=5",
            "--threads",
            "2",
        ],
    );
    // The specimen file replaced since by another valid specimen (another seed's packing):
    // refused (exit 2, naming it), unless --force.
    let other = coarse_specimen("rerun-triaxial-other", "2");
    std::fs::copy(&other, spec).unwrap();
    let changed = rerun(&first, &dir.join("changed"), &[]);
    let msg = String::from_utf8_lossy(&changed.stderr);
    assert_eq!(changed.status.code(), Some(2), "{msg}");
    assert!(msg.contains(spec) && msg.contains("has changed"), "{msg}");
    assert!(
        !dir.join("changed").exists(),
        "a folder was made for a refused rerun"
    );
}

#[test]
fn a_uniaxial_that_packed_its_own_specimen_is_reproduced() {
    let dir = scratch("rerun", "uniaxial");
    reproduces(
        &dir,
        "ucs",
        &[
            "uniaxial",
            "--rmin",
            "2.0",
            "--seed",
            "3",
            "--strain-rate",
            "0.5",
            "--max-strain",
            "0.008",
            "--threads",
            "1",
        ],
    );
}

#[test]
fn a_twhc_folder_is_reproduced_from_its_summary() {
    let dir = scratch("rerun", "twhc");
    reproduces(
        &dir,
        "twhc",
        &[
            "twhc",
            "--rmin",
            "2.0",
            "--outer",
            "100",
            "--borehole",
            "24",
            "--pressure-rate",
            "100",
            "--pressure-max",
            "30",
            "--output-every",
            "1",
            "--threads",
            "2",
        ],
    );
}

#[test]
fn a_summary_of_another_dem_version_is_refused_unless_forced() {
    let dir = scratch("rerun", "version");
    let spec = coarse_specimen("rerun-version", "2");
    let first = dir.join("ucs");
    ok(
        bin()
            .args(["-q", "uniaxial", "--specimen"])
            .arg(&spec)
            .args([
                "--strain-rate",
                "0.5",
                "--max-strain",
                "0.004",
                "--threads",
                "1",
                "--out",
            ])
            .arg(&first)
            .output()
            .unwrap(),
        "uniaxial",
    );
    let p = first.join("summary.json");
    let text = std::fs::read_to_string(&p).unwrap();
    let line = text
        .lines()
        .find(|l| l.contains("\"dem_version\""))
        .unwrap();
    std::fs::write(&p, text.replace(line, "  \"dem_version\": \"0.0.1\",")).unwrap();
    let refused = rerun(&first, &dir.join("refused"), &[]);
    let msg = String::from_utf8_lossy(&refused.stderr);
    assert_eq!(refused.status.code(), Some(2), "{msg}");
    assert!(
        msg.contains("dem 0.0.1") && msg.contains("--force"),
        "{msg}"
    );
    assert!(
        !dir.join("refused").exists(),
        "a folder was made for a refused rerun"
    );
    ok(
        rerun(&first, &dir.join("forced"), &["--force"]),
        "rerun --force",
    );
    // Nor may the rerun write over the folder it reproduces (RR04).
    let onto = rerun(&first, &first, &["--force"]);
    let msg = String::from_utf8_lossy(&onto.stderr);
    assert_eq!(onto.status.code(), Some(2), "{msg}");
    assert!(msg.contains("a folder other than DIR"), "{msg}");
    // A record without dem_version (RR06): an older dem's, or an interrupted run's.
    let text = std::fs::read_to_string(&p).unwrap();
    let line = text
        .lines()
        .find(|l| l.contains("\"dem_version\""))
        .unwrap();
    std::fs::write(&p, text.replace(&format!("{line}\n"), "")).unwrap();
    let old = rerun(&first, &dir.join("old"), &["--force"]);
    let msg = String::from_utf8_lossy(&old.stderr);
    assert_eq!(old.status.code(), Some(2), "{msg}");
    assert!(msg.contains("no dem_version"), "{msg}");
    assert!(!dir.join("old").exists());
    // A folder that is no run's (RR01).
    let empty = scratch("rerun", "empty");
    let none = rerun(&empty, &dir.join("none"), &[]);
    let msg = String::from_utf8_lossy(&none.stderr);
    assert_eq!(none.status.code(), Some(2), "{msg}");
    assert!(msg.contains("summary.json"), "{msg}");
    assert!(!dir.join("none").exists());
}

#[test]
fn compare_calibrate_and_sweep_folders_are_reproduced_from_their_records() {
    let dir = scratch("rerun", "campaign");
    let spec = coarse_specimen("rerun-campaign", "1");
    let campaign = own_campaign(&dir, &spec, &[("0", "0.003"), ("2", "0.003")]);
    let (spec, campaign) = (spec.to_str().unwrap(), campaign.to_str().unwrap());
    let fast = ["--strain-rate", "1.0", "--threads", "1", "--specimen", spec];
    let cmp: Vec<&str> = ["compare", "--measured", campaign, "--set", "pb_ten=5"]
        .into_iter()
        .chain(fast)
        .collect();
    let compared = reproduces(&dir, "compare", &cmp);
    let record: serde_json::Value =
        serde_json::from_slice(&std::fs::read(compared.join("report.json")).unwrap()).unwrap();
    assert_eq!(record["flags"]["set"], serde_json::json!(["pb_ten=5"]));
    // One knob, COBYLA's smallest budget (knobs + 2).
    let cal: Vec<&str> = [
        "calibrate",
        "--measured",
        campaign,
        "--fit",
        "emod",
        "--budget",
        "3",
    ]
    .into_iter()
    .chain(fast)
    .collect();
    reproduces(&dir, "calibrate", &cal);
    let sweep: Vec<&str> = ["sweep", "--param", "pb_ten=4,5", "--max-strain", "0.003"]
        .into_iter()
        .chain(fast)
        .collect();
    reproduces(&dir, "sweep", &sweep);
    // The campaign edited since (RR05): refused, naming the file, unless --force.
    let text = std::fs::read_to_string(campaign).unwrap();
    std::fs::write(
        campaign,
        text.replacen("uniaxial,uniaxial", "ucs,uniaxial", 1),
    )
    .unwrap();
    let changed = rerun(&compared, &dir.join("changed"), &[]);
    let msg = String::from_utf8_lossy(&changed.stderr);
    assert_eq!(changed.status.code(), Some(2), "{msg}");
    assert!(
        msg.contains(campaign) && msg.contains("--measured") && msg.contains("has changed"),
        "{msg}"
    );
    assert!(!dir.join("changed").exists());
}

#[test]
fn a_diagnosis_stopped_after_its_start_is_reproduced_from_diagnose_json() {
    let dir = scratch("rerun", "diagnose");
    let spec = coarse_specimen("rerun-diagnose", "1");
    // Two curves past their peaks: the features diagnose needs (its cheapest run scores the
    // starting model on them, one run per test).
    let campaign = own_campaign(&dir, &spec, &[("1", "0.008"), ("2", "0.008")]);
    reproduces(
        &dir,
        "diagnose",
        &[
            "diagnose",
            "--measured",
            campaign.to_str().unwrap(),
            "--specimen",
            spec.to_str().unwrap(),
            "--strain-rate",
            "1.0",
            "--stop-after",
            "start",
            "--threads",
            "1",
        ],
    );
}
