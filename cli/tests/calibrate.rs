//! `dem-cli calibrate` through the binary, at coarse resolution (Rmin 2 mm, about 300 disks):
//! a campaign made by a known model on the same specimen and seed is recovered from the
//! preset; the knobs stay within their bounds; the written model.toml reproduces the fitted
//! curve with `triaxial --model`; bad input is refused with exit code 2 before any folder is
//! made; a calibration killed with SIGKILL resumes to the same bytes; with `--replicas` it
//! scores the mean curve of its packings, exactly as `compare --replicas` does.

use std::path::{Path, PathBuf};
use std::process::{Command, Output, Stdio};
use std::sync::OnceLock;
use std::time::{Duration, Instant};

mod common;
use common::{bin, ok};

fn scratch(name: &str) -> PathBuf {
    common::scratch("calibrate", name)
}

/// The coarse specimen every run here shares, packed once by the binary.
fn specimen() -> &'static Path {
    static SPEC: OnceLock<PathBuf> = OnceLock::new();
    SPEC.get_or_init(|| common::coarse_specimen("calibrate", "3"))
}

const RATE: &str = "0.5";

/// A campaign of triaxial curves at `confining` MPa made by sandstone-10 with `sets`, on the
/// shared specimen: each test's curve.csv, concatenated under one header.
fn campaign(dir: &Path, sets: &[&str], confining: &[&str]) -> PathBuf {
    let mut text = String::new();
    for c in confining {
        let out = dir.join(format!("truth-{c}"));
        let mut cmd = bin();
        cmd.args(["triaxial", "--confining", c, "--strain-rate", RATE])
            .args(["--max-strain", "0.012", "--threads", "1", "--specimen"])
            .arg(specimen())
            .arg("--out")
            .arg(&out);
        for s in sets {
            cmd.args(["--set", s]);
        }
        ok(cmd.output().unwrap(), "truth run");
        let curve = std::fs::read_to_string(out.join("curve.csv")).unwrap();
        let skip = if text.is_empty() { 0 } else { 1 };
        for l in curve.lines().skip(skip) {
            text.push_str(l);
            text.push('\n');
        }
    }
    let p = dir.join("campaign.csv");
    std::fs::write(&p, text).unwrap();
    p
}

fn calibrate_args(
    campaign: &Path,
    out: &Path,
    fit: &str,
    budget: &str,
    threads: &str,
) -> Vec<String> {
    let mut a: Vec<String> = [
        "calibrate",
        "--strain-rate",
        RATE,
        "--fit",
        fit,
        "--budget",
        budget,
        "--threads",
        threads,
        "--json",
    ]
    .iter()
    .map(|s| s.to_string())
    .collect();
    for (flag, p) in [
        ("--measured", campaign),
        ("--specimen", specimen()),
        ("--out", out),
    ] {
        a.push(flag.into());
        a.push(p.display().to_string());
    }
    a
}

fn json(out: &Output) -> serde_json::Value {
    serde_json::from_slice(&out.stdout).expect("--json prints calibrate.json")
}

fn knob<'a>(j: &'a serde_json::Value, name: &str) -> &'a serde_json::Value {
    j["knobs"]
        .as_array()
        .unwrap()
        .iter()
        .find(|k| k["name"] == name)
        .unwrap()
}

/// Every knob value of every evaluation in evaluations.csv lies within the knob's bounds.
fn assert_within_bounds(dir: &Path, j: &serde_json::Value) {
    let text = std::fs::read_to_string(dir.join("evaluations.csv")).unwrap();
    let mut lines = text.lines();
    let header: Vec<&str> = lines.next().unwrap().split(',').collect();
    let rows: Vec<Vec<f64>> = lines
        .map(|l| l.split(',').map(|x| x.parse().unwrap()).collect())
        .collect();
    assert_eq!(rows.len() as u64, j["evaluations"].as_u64().unwrap());
    for (i, k) in j["knobs"].as_array().unwrap().iter().enumerate() {
        let (lo, hi) = (k["lower"].as_f64().unwrap(), k["upper"].as_f64().unwrap());
        let col = 3 + i;
        assert!(header[col].starts_with(k["name"].as_str().unwrap()));
        for r in &rows {
            assert!(
                r[col] >= lo && r[col] <= hi,
                "{} = {} outside [{lo}, {hi}]",
                header[col],
                r[col]
            );
        }
    }
}

/// Recovery: the campaign is made by sandstone-10 with emod (and pb_emod with it) and pb_ten
/// raised by 30 %, at 0.5 and 2 MPa, on the specimen and seed the calibration uses, so the
/// truth has error exactly 0 and the start (the preset) does not.
///
/// Tolerances: the modulus is fixed by the elastic stage, which varies smoothly with emod, so
/// it must come back within 5 %. The bond strength is read from the peak and after, where a
/// 300-disk specimen fails along a different path for any change of the parameters: one step
/// off the truth the error jumps to a floor of 0.03 to 0.05 (measured at pb_ten 4.5 to 6 MPa
/// around the truth, 5.4), which hides strength differences of a few per cent; so pb_ten
/// within 10 %, and the error must fall by a factor of at least 3 (the start is about 0.15).
#[test]
fn a_known_model_is_recovered_and_its_file_reproduces_the_fitted_curve() {
    let d = scratch("recovery");
    let camp = campaign(
        &d,
        &["emod=1300", "pb_emod=1300", "pb_ten=5.395"],
        &["0.5", "2"],
    );
    let out = d.join("fit");
    let run = ok(
        bin()
            .args(calibrate_args(&camp, &out, "emod,pb_ten", "30", "2"))
            .output()
            .unwrap(),
        "calibrate",
    );
    let j = json(&run);
    let (before, after) = (
        j["error_before"].as_f64().unwrap(),
        j["error_after"].as_f64().unwrap(),
    );
    assert!(after * 3.0 < before, "error {before} -> {after}");
    let emod = knob(&j, "emod")["fitted"].as_f64().unwrap();
    let ten = knob(&j, "pb_ten")["fitted"].as_f64().unwrap();
    assert!(
        (emod / 1300.0 - 1.0).abs() < 0.05,
        "emod {emod}, truth 1300"
    );
    assert!(
        (ten / 5.395 - 1.0).abs() < 0.10,
        "pb_ten {ten}, truth 5.395"
    );
    // Tied: pb_emod moved with emod.
    assert_eq!(j["model"]["pb_emod"], j["model"]["emod"]);
    assert_within_bounds(&out, &j);
    for f in [
        "before/report.html",
        "after/report.html",
        "after/report.json",
        "model.toml",
    ] {
        assert!(out.join(f).is_file(), "{f} missing");
    }

    // model.toml round trip: `triaxial --model` on the kept specimen gives the fitted curve,
    // point for point, as far as the triaxial run goes (it stops after the peak).
    let tri = d.join("tri");
    ok(
        bin()
            .args([
                "triaxial",
                "--confining",
                "2",
                "--strain-rate",
                RATE,
                "--max-strain",
                "0.012",
            ])
            .args(["--threads", "1", "--model"])
            .arg(out.join("model.toml"))
            .arg("--specimen")
            .arg(out.join("specimen.txt"))
            .arg("--out")
            .arg(&tri)
            .output()
            .unwrap(),
        "triaxial --model",
    );
    let cols = |l: &str| l.split(',').skip(3).map(String::from).collect::<Vec<_>>();
    let mine = std::fs::read_to_string(tri.join("curve.csv")).unwrap();
    let fitted = std::fs::read_to_string(out.join("after/02-triaxial-2MPa.csv")).unwrap();
    let (mine, fitted): (Vec<_>, Vec<_>) = (
        mine.lines().skip(1).map(cols).collect(),
        fitted.lines().skip(1).map(cols).collect(),
    );
    assert!(mine.len() > 50 && fitted.len() >= mine.len() - 1);
    for (i, (a, b)) in mine.iter().zip(&fitted).enumerate() {
        assert_eq!(a, b, "curve point {i}");
    }
    // And compare with the file gives the fitted error.
    let cmp = ok(
        bin()
            .args([
                "compare",
                "--strain-rate",
                RATE,
                "--threads",
                "2",
                "--json",
                "--measured",
            ])
            .arg(&camp)
            .arg("--model")
            .arg(out.join("model.toml"))
            .arg("--specimen")
            .arg(out.join("specimen.txt"))
            .arg("--out")
            .arg(d.join("cmp"))
            .output()
            .unwrap(),
        "compare --model",
    );
    let rep: serde_json::Value = serde_json::from_slice(&cmp.stdout).unwrap();
    assert_eq!(rep["overall_error"].as_f64().unwrap(), after);
    let _ = std::fs::remove_dir_all(&d);
}

/// A truth outside the bounds (bond tensile strength 0.3 MPa, below the knob's floor of
/// 0.5): the optimiser is pushed against the bound, reaches it and never crosses it.
#[test]
fn the_knobs_stay_within_their_bounds() {
    let d = scratch("bounds");
    let camp = campaign(&d, &["pb_ten=0.3"], &["1"]);
    let out = d.join("fit");
    let run = ok(
        bin()
            .args(calibrate_args(&camp, &out, "pb_ten", "10", "1"))
            .output()
            .unwrap(),
        "calibrate",
    );
    let j = json(&run);
    assert_within_bounds(&out, &j);
    let fitted = knob(&j, "pb_ten")["fitted"].as_f64().unwrap();
    assert!(
        (0.5..0.55).contains(&fitted),
        "pb_ten {fitted}: at the floor 0.5"
    );
    let text = std::fs::read_to_string(out.join("evaluations.csv")).unwrap();
    let lowest = text
        .lines()
        .skip(1)
        .map(|l| l.split(',').nth(3).unwrap().parse::<f64>().unwrap())
        .fold(f64::INFINITY, f64::min);
    assert_eq!(lowest, 0.5, "the bound itself was tried");
    let _ = std::fs::remove_dir_all(&d);
}

/// `--effect NAME` (no start) makes the effect a knob: linear over its documented range from
/// 0 (off), searched from 0, next to the `--fit` parameters; the fitted value reaches the
/// model file, and `--model` reads it back as the same effect.
#[test]
fn an_effect_named_with_effect_is_fitted_over_its_range() {
    let d = scratch("effect-knob");
    let camp = campaign(&d, &["softening=3"], &["1"]);
    let out = d.join("fit");
    let mut args = calibrate_args(&camp, &out, "pb_ten", "6", "1");
    args.extend(["--effect".to_string(), "softening".to_string()]);
    let j = json(&ok(bin().args(&args).output().unwrap(), "calibrate"));
    let k = knob(&j, "softening");
    assert_eq!(k["lower"].as_f64(), Some(0.0), "{k}");
    let info = dem_core::law::effects::EFFECTS
        .iter()
        .find(|e| e.name == "softening")
        .unwrap()
        .info;
    assert_eq!(k["upper"].as_f64(), Some(info.max), "{k}");
    assert_within_bounds(&out, &j);
    let text = std::fs::read_to_string(out.join("evaluations.csv")).unwrap();
    let col = 3 + 1;
    let tried: Vec<f64> = text
        .lines()
        .skip(1)
        .map(|l| l.split(',').nth(col).unwrap().parse().unwrap())
        .collect();
    assert_eq!(tried[0], 0.0, "searched from off");
    assert!(
        tried.iter().any(|&v| v > 0.0),
        "the effect was moved: {tried:?}"
    );
    let fitted = k["fitted"].as_f64().unwrap();
    let file = std::fs::read_to_string(out.join("model.toml")).unwrap();
    let m = dem_cli::model::Model::from_toml(
        &file,
        dem_cli::model::Model::preset("sandstone-10").unwrap(),
        "model.toml",
    )
    .unwrap();
    assert_eq!(m.get("softening"), Some(fitted), "{file}");
    let _ = std::fs::remove_dir_all(&d);
}

/// `--replicas 2`: the objective is the error of the mean curve over two packings, the one
/// `compare` reports on the same two specimens, not the first packing's. So compare on the
/// saved specimens gives calibrate's error before (the start model) and after (the printed
/// command with model.toml) exactly, and compare on the first specimen alone gives another
/// number. The fit cannot end worse than its start, which is one of its evaluations.
#[test]
fn with_replicas_calibrate_scores_the_mean_curve_that_compare_scores() {
    let d = scratch("replicas");
    let camp = campaign(&d, &["emod=1300", "pb_emod=1300"], &["2"]);
    let out = d.join("fit");
    let mut args = calibrate_args(&camp, &out, "emod", "6", "2");
    // calibrate packs its own two replicas (seeds 1 and 2) instead of the shared specimen.
    let at = args.iter().position(|a| a == "--specimen").unwrap();
    args.drain(at..at + 2);
    args.extend(["--rmin", "2.0", "--replicas", "2"].map(String::from));
    let j = json(&ok(bin().args(&args).output().unwrap(), "calibrate"));
    let (before, after) = (
        j["error_before"].as_f64().unwrap(),
        j["error_after"].as_f64().unwrap(),
    );
    assert!(after <= before, "error {before} -> {after}");
    let command = j["reproduce"].as_str().unwrap();
    assert!(
        command.contains("--specimen DIR/specimen-2.txt"),
        "{command}"
    );
    let compare = |argv: Vec<String>, name: &str| -> f64 {
        let o = ok(
            bin()
                .args(argv)
                .args(["--json", "--threads", "2", "--out"])
                .arg(d.join(name))
                .output()
                .unwrap(),
            name,
        );
        let rep: serde_json::Value = serde_json::from_slice(&o.stdout).unwrap();
        rep["overall_error"].as_f64().unwrap()
    };
    let printed: Vec<String> = command
        .replace("DIR", &out.display().to_string())
        .split_whitespace()
        .skip(1)
        .map(String::from)
        .collect();
    assert_eq!(compare(printed.clone(), "again"), after);
    // The same command with the start model: drop `--model DIR/model.toml`.
    let at = printed.iter().position(|a| a == "--model").unwrap();
    let mut start = printed.clone();
    start.drain(at..at + 2);
    assert_eq!(compare(start.clone(), "start"), before);
    // One replica alone scores something else: the mean is what was fitted.
    let at = start
        .iter()
        .position(|a| a.ends_with("specimen-2.txt"))
        .unwrap();
    start.drain(at - 1..at + 1);
    let one = compare(start, "one");
    assert!(one != before, "one replica {one}, two {before}");
    let _ = std::fs::remove_dir_all(&d);
}

/// Regression guard for the CSV writers (issue 27): a test named with a comma and a quote,
/// `s1, "dry"`, went through calibrate, whose `after/` curve then had an unquoted name that
/// compare refused ("found record with 12 fields"). Now every CSV is written by the `csv`
/// crate: the name is quoted, and the written `after/` file reads back in compare, under the
/// same name.
#[test]
fn a_test_named_with_a_comma_and_a_quote_goes_through_calibrate_and_back_into_compare() {
    const NAME: &str = "s1, \"dry\"";
    let d = scratch("quoted-name");
    let made = campaign(&d, &[], &["1"]);
    // The campaign again with the awkward test name, written by the csv crate (quoted).
    let mut rdr = csv::Reader::from_path(&made).unwrap();
    let mut w = csv::Writer::from_path(d.join("quoted.csv")).unwrap();
    w.write_record(rdr.headers().unwrap()).unwrap();
    for r in rdr.records() {
        let r = r.unwrap();
        w.write_record(std::iter::once(NAME).chain(r.iter().skip(1)))
            .unwrap();
    }
    w.flush().unwrap();
    let camp = d.join("quoted.csv");
    let out = d.join("fit");
    let j = json(&ok(
        bin()
            .args(calibrate_args(&camp, &out, "pb_ten", "3", "1"))
            .output()
            .unwrap(),
        "calibrate",
    ));
    assert_eq!(j["evaluations"], 3, "{j}");
    let after: Vec<PathBuf> = std::fs::read_dir(out.join("after"))
        .unwrap()
        .map(|e| e.unwrap().path())
        .filter(|p| p.extension().is_some_and(|x| x == "csv"))
        .collect();
    assert_eq!(after.len(), 1, "one fitted curve per test: {after:?}");
    let text = std::fs::read_to_string(&after[0]).unwrap();
    assert!(
        text.lines()
            .nth(1)
            .unwrap()
            .starts_with("\"s1, \"\"dry\"\"\","),
        "the name is quoted, its quotes doubled: {text:.300}"
    );
    let cmp = ok(
        bin()
            .args(["compare", "--strain-rate", RATE, "--threads", "1", "--json"])
            .arg("--measured")
            .arg(&after[0])
            .arg("--model")
            .arg(out.join("model.toml"))
            .arg("--specimen")
            .arg(specimen())
            .arg("--out")
            .arg(d.join("back"))
            .output()
            .unwrap(),
        "compare on the after/ curve",
    );
    let r: serde_json::Value = serde_json::from_slice(&cmp.stdout).unwrap();
    assert_eq!(r["tests"].as_array().unwrap().len(), 1, "{r}");
    assert_eq!(r["tests"][0]["test"], NAME);
}

fn refused(args: &[&str], cwd: &Path, mentions: &[&str]) {
    let out = bin().args(args).current_dir(cwd).output().unwrap();
    let err = String::from_utf8_lossy(&out.stderr);
    assert_eq!(out.status.code(), Some(2), "{args:?}: {err}");
    assert_eq!(err.trim().lines().count(), 1, "one line: {err}");
    for m in mentions {
        assert!(err.contains(m), "{args:?}: {err} should mention {m}");
    }
    assert!(
        !cwd.join("calibrate").exists(),
        "{args:?} made an output folder"
    );
}

#[test]
fn bad_input_is_refused_with_exit_2_before_any_folder_is_made() {
    let d = scratch("bad");
    let curve = "test,kind,confining_mpa,axial_strain,deviatoric_mpa\n\
                 a,triaxial,1,0,0\na,triaxial,1,0.001,1\na,triaxial,1,0.002,2\n\
                 a,triaxial,1,0.003,3\na,triaxial,1,0.004,2\n";
    std::fs::write(d.join("c.csv"), curve).unwrap();
    std::fs::write(
        d.join("density.csv"),
        "test,kind,confining_mpa,property,value\nt,uniaxial,0,bulk_density_kg_m3,1792\n",
    )
    .unwrap();
    let base = ["calibrate", "--measured", "c.csv", "--rmin", "2"];
    let with = |extra: &[&'static str]| -> Vec<&'static str> {
        let mut v: Vec<&str> = base.to_vec();
        v.extend_from_slice(extra);
        v
    };
    refused(
        &with(&["--fit", "emod,density"]),
        &d,
        &["--fit", "density", "emod, kratio, pb_ten"],
    );
    refused(&with(&["--fit", "pb_emod"]), &d, &["--fit", "tied to emod"]);
    refused(
        &with(&["--effect", "glue"]),
        &d,
        &["--effect", "glue", "softening, rolling"],
    );
    refused(
        &with(&["--effect", "softening=99"]),
        &d,
        &["softening", "99"],
    );
    refused(
        &with(&["--budget", "0"]),
        &d,
        &["--budget", "= 0", "to 10000"],
    );
    refused(
        &with(&["--fit", "fric", "--budget", "2"]),
        &d,
        &["--budget", "3 to 10000"],
    );
    refused(
        &with(&["--set", "pb_ten=200"]),
        &d,
        &["pb_ten", "200", "[0.5, 100]"],
    );
    refused(
        &["calibrate", "--measured", "density.csv", "--rmin", "2"],
        &d,
        &["--measured", "no usable test"],
    );
    // The curve falls after its peak: its post-peak and residual stages need the post-peak.
    refused(
        &with(&["--stop-at-peak"]),
        &d,
        &["--stop-at-peak", "curve test \"a\"", "post-peak"],
    );
    std::fs::create_dir_all(d.join("full")).unwrap();
    std::fs::write(d.join("full/x"), "x").unwrap();
    refused(&with(&["--out", "full"]), &d, &["--out", "new or empty"]);
    let _ = std::fs::remove_dir_all(&d);
}

/// Every file under `dir` (recursively), by relative path, with its bytes; calibrate.json
/// without its `"threads":` line.
fn tree(dir: &Path) -> Vec<(String, Vec<u8>)> {
    let mut v = common::tree(dir);
    for (rel, bytes) in &mut v {
        if rel == "calibrate.json" {
            // Its record of the flags holds the thread count it was given (for `rerun`), the
            // one line a thread count may change.
            let text = String::from_utf8(std::mem::take(bytes)).unwrap();
            let kept: Vec<&str> = text
                .lines()
                .filter(|l| !l.trim_start().starts_with("\"threads\":"))
                .collect();
            *bytes = kept.join("\n").into_bytes();
        }
    }
    v
}

/// Waits until the checkpoint in `dir` has been replaced `n` times after the first one (it
/// is, atomically, after every evaluation).
fn wait_for_evaluations(child: &mut std::process::Child, dir: &Path, n: usize) {
    use std::os::unix::fs::MetadataExt;
    let start = Instant::now();
    let mut seen = Vec::new();
    while seen.len() <= n {
        assert!(
            child.try_wait().unwrap().is_none(),
            "ended before it could be stopped"
        );
        if let Ok(m) = std::fs::metadata(dir.join("checkpoint.bin")) {
            if seen.last() != Some(&m.ino()) {
                seen.push(m.ino());
            }
        }
        assert!(start.elapsed() < Duration::from_secs(120), "no checkpoint");
        std::thread::sleep(Duration::from_millis(5));
    }
}

/// Killed with SIGKILL after a few evaluations, on one thread, then resumed: the same bytes,
/// every file, as a run on two threads never stopped (so the thread count changes nothing).
#[test]
fn a_calibration_killed_with_sigkill_resumes_to_the_same_bytes() {
    let d = scratch("sigkill");
    let camp = campaign(&d, &["pb_ten=5.0"], &["1"]);
    let (whole, killed) = (d.join("whole"), d.join("killed"));
    ok(
        bin()
            .args(calibrate_args(&camp, &whole, "emod,pb_ten", "12", "2"))
            .output()
            .unwrap(),
        "calibrate",
    );
    assert!(
        !whole.join("checkpoint.bin").exists(),
        "a complete calibration keeps no checkpoint"
    );

    let mut child = bin()
        .args(calibrate_args(&camp, &killed, "emod,pb_ten", "12", "1"))
        .stdout(Stdio::null())
        .stderr(Stdio::null())
        .spawn()
        .unwrap();
    wait_for_evaluations(&mut child, &killed, 4);
    child.kill().unwrap();
    assert!(!child.wait().unwrap().success());
    assert!(
        !killed.join("calibrate.json").exists(),
        "killed before its end"
    );

    let out = ok(bin().arg("resume").arg(&killed).output().unwrap(), "resume");
    let err = String::from_utf8_lossy(&out.stderr);
    assert!(
        err.contains("resuming calibrate") && err.contains("(from the cache)"),
        "{err}"
    );
    let (a, b) = (tree(&whole), tree(&killed));
    let names = |t: &[(String, Vec<u8>)]| t.iter().map(|x| x.0.clone()).collect::<Vec<_>>();
    assert_eq!(names(&a), names(&b));
    for ((n, x), (_, y)) in a.iter().zip(&b) {
        assert!(x == y, "{n} differs after the resume");
    }
    // A finished calibration is not resumed again.
    let again = bin().arg("resume").arg(&killed).output().unwrap();
    assert_eq!(again.status.code(), Some(2));

    // Ctrl-C: the evaluation in flight ends, the checkpoint stays, calibrate.json says
    // incomplete, exit 130; the resume again gives the same bytes.
    let stopped = d.join("stopped");
    let mut child = bin()
        .args(calibrate_args(&camp, &stopped, "emod,pb_ten", "12", "1"))
        .stdout(Stdio::null())
        .stderr(Stdio::piped())
        .spawn()
        .unwrap();
    wait_for_evaluations(&mut child, &stopped, 2);
    let kill = Command::new("kill")
        .args(["-INT", &child.id().to_string()])
        .status()
        .unwrap();
    assert!(kill.success());
    let out = child.wait_with_output().unwrap();
    assert_eq!(out.status.code(), Some(130));
    assert!(String::from_utf8_lossy(&out.stderr).contains("dem-cli resume"));
    assert!(stopped.join("checkpoint.bin").is_file());
    let partial = std::fs::read_to_string(stopped.join("calibrate.json")).unwrap();
    assert!(partial.contains("\"complete\": false"), "{partial}");
    // Bad-input row K07: a campaign file changed since the start is refused (exit 2, one
    // line naming it) and the folder is left as it was, resumable once the file is back.
    let original = std::fs::read(&camp).unwrap();
    let before = tree(&stopped);
    std::fs::write(&camp, [&original[..], b"# edited\n"].concat()).unwrap();
    let refused_resume = bin().arg("resume").arg(&stopped).output().unwrap();
    let err = String::from_utf8_lossy(&refused_resume.stderr);
    assert_eq!(refused_resume.status.code(), Some(2), "{err}");
    assert!(
        err.contains("changed since the calibration started"),
        "{err}"
    );
    assert!(
        tree(&stopped) == before,
        "a refused resume touched the folder"
    );
    std::fs::write(&camp, &original).unwrap();
    ok(
        bin().arg("resume").arg(&stopped).output().unwrap(),
        "resume",
    );
    assert!(tree(&whole) == tree(&stopped), "a resumed Ctrl-C differs");
    let _ = std::fs::remove_dir_all(&d);
}
