//! `dem-cli diagnose` through the binary, at coarse resolution (Rmin 2 mm, about 300 disks),
//! on the committed campaigns of fixtures/hidden-effect (made by its make.py on other packing
//! seeds, with noise): the campaign made without any effect is decided `none`, with every
//! effect tried and the report agreeing with its own numbers; on a campaign made with rolling
//! resistance on shifted base parameters, the decision is rolling and its fitted point
//! verifies; the next test asked for on a campaign at one rate widens every gap; bad input (an
//! unknown effect, a value out of range, a single-test campaign, replicas out of range or
//! too few without a prior, a campaign without the features the fit needs, a next-test grid
//! with an unknown kind, a value out of range or no test to add) is refused with
//! exit code 2 before any folder is made; a diagnosis on two replicas and two threads, and the
//! same on one thread killed with SIGKILL and resumed, give the same bytes; tests that carry
//! their own strain rate are run at it.
//!
//! The statistics themselves are tested on synthetic problems with known answers in
//! cli/src/diagnose/decision.rs; the accuracy over many campaigns is measured, not asserted,
//! in docs/diagnosis.md.

use std::path::{Path, PathBuf};
use std::process::Stdio;
use std::sync::OnceLock;
use std::time::{Duration, Instant};

mod common;
use common::{bin, ok};

fn scratch(name: &str) -> PathBuf {
    common::scratch("diagnose", name)
}

fn fixture(name: &str) -> PathBuf {
    Path::new(env!("CARGO_MANIFEST_DIR"))
        .join("../fixtures/hidden-effect")
        .join(name)
}

/// The specimen diagnose runs on (seed 1, not one of the fixtures' packing seeds).
fn specimen() -> &'static Path {
    static SPEC: OnceLock<PathBuf> = OnceLock::new();
    SPEC.get_or_init(|| common::coarse_specimen("diagnose", "1"))
}

/// The run flags of every diagnosis here (the fixtures' strain rate): on the seed-1 specimen
/// file, or, when `extra` asks for `--replicas`, on specimens diagnose packs itself.
/// `fixed` flags, then `--measured`, the `between` flags, `--out` and `extra`: the command
/// line every diagnose here is run with.
fn command_line(
    fixed: &[&str],
    measured: &Path,
    between: &[String],
    out: &Path,
    extra: &[&str],
) -> Vec<String> {
    let mut a: Vec<String> = fixed.iter().map(|s| s.to_string()).collect();
    a.extend(["--measured".into(), measured.display().to_string()]);
    a.extend(between.iter().cloned());
    a.extend(["--out".into(), out.display().to_string()]);
    a.extend(extra.iter().map(|s| s.to_string()));
    a
}

fn args(campaign: &Path, out: &Path, extra: &[&str]) -> Vec<String> {
    let between = if extra.contains(&"--replicas") {
        vec!["--rmin".into(), "2.0".into()]
    } else {
        vec!["--specimen".into(), specimen().display().to_string()]
    };
    command_line(
        &[
            "diagnose",
            "--strain-rate",
            "0.5",
            "--threads",
            "1",
            "--json",
        ],
        campaign,
        &between,
        out,
        extra,
    )
}

fn diagnose(campaign: &Path, out: &Path, extra: &[&str]) -> serde_json::Value {
    let o = ok(
        bin().args(args(campaign, out, extra)).output().unwrap(),
        "diagnose",
    );
    serde_json::from_slice(&o.stdout).unwrap()
}

fn f(v: &serde_json::Value) -> f64 {
    v.as_f64().unwrap()
}

#[test]
fn regression_on_the_campaign_made_without_an_effect_the_decision_is_none() {
    let dir = scratch("none");
    // diagnose's default at this resolution: four replica specimens, packed by it.
    // The next test's grid cut to two uniaxial tests, at the lab's rate and at 4 x (a UCS test
    // peaks inside the campaign's 1.2 % window, where an 8 MPa test would not).
    let d = diagnose(
        &fixture("none-pack101.csv"),
        &dir.join("out"),
        &["--replicas", "4", "--next-test-kinds", "uniaxial"],
    );
    assert_eq!(d["replicas"].as_u64(), Some(4));
    assert_eq!(d["decision"], "none", "{}", d["verdict"]);
    assert!(d["recommended"].is_null());
    let nr: Vec<&str> = d["not_ruled_out"]
        .as_array()
        .unwrap()
        .iter()
        .map(|x| x.as_str().unwrap())
        .collect();
    assert!(nr.contains(&"none"), "{nr:?}");
    let bar = f(&d["thresholds"]["false_alarm"]);
    let base = f(&d["baseline"]["heldout_error"]);
    let ranking = d["ranking"].as_array().unwrap();
    assert_eq!(ranking.len(), 6, "every registered effect is tried");
    for r in ranking {
        // The reduction is the one its own held-out errors give, and no drop passes the bar
        // (else the decision would not be none).
        let folds: Vec<f64> = r["fold_heldout_errors"]
            .as_array()
            .unwrap()
            .iter()
            .map(f)
            .collect();
        let rms = (folds.iter().map(|x| x * x).sum::<f64>() / folds.len() as f64).sqrt();
        assert!((rms - f(&r["heldout_error"])).abs() < 1e-12);
        assert!((f(&r["reduction"]) - (1.0 - rms / base)).abs() < 1e-12);
        assert!(
            f(&r["chi2_drop"]) <= bar,
            "{}: {}",
            r["effect"],
            r["chi2_drop"]
        );
        let name = r["effect"].as_str().unwrap();
        assert_eq!(
            r["ruled_out"].as_bool(),
            Some(!nr.contains(&name)),
            "{name}"
        );
        assert!(d["detectable_strength"].get(name).is_some(), "{name}");
    }
    let drops: Vec<f64> = ranking.iter().map(|r| f(&r["chi2_drop"])).collect();
    assert!(drops.windows(2).all(|w| w[0] >= w[1]), "{drops:?}");
    assert!(d["verification"].is_null());
    assert!(d["best"]["effect"].is_null(), "{}", d["verdict"]);
    // The best model is then the baseline.
    let model = std::fs::read_to_string(dir.join("out/model.toml")).unwrap();
    let baseline = std::fs::read_to_string(dir.join("out/baseline.toml")).unwrap();
    assert_eq!(model, baseline);
    for f in [
        "diagnose.json",
        "ranking.csv",
        "specimen.txt",
        "specimen-4.txt",
        "start.toml",
    ] {
        assert!(dir.join("out").join(f).is_file(), "{f}");
    }
    assert!(dir.join("out/best/report.json").is_file());
    assert!(!dir.join("out/checkpoint.bin").exists());
    next_test_on_a_campaign_at_one_rate(&d);
}

/// The next test of a `none` at one strain rate: rate_strength cannot have been seen (at one
/// rate a rate-dependent strength is a stronger bond, which the knobs reproduce), so a test is
/// asked for; joining a test to the campaign can only widen every gap (a fit to more data
/// leaves at least the misfit it left on the old), and the template is a campaign row of the
/// test asked for.
fn next_test_on_a_campaign_at_one_rate(d: &serde_json::Value) {
    let nt = &d["next_test"];
    assert!(nt.is_object(), "a none without power asks for a test: {d}");
    let cands: Vec<&str> = nt["candidates"]
        .as_array()
        .unwrap()
        .iter()
        .map(|x| x.as_str().unwrap())
        .collect();
    assert_eq!(cands[0], "none");
    assert!(cands.contains(&"rate_strength"), "{cands:?}");
    let grid = nt["grid"].as_array().unwrap();
    let names: Vec<&str> = grid.iter().map(|t| t["test"].as_str().unwrap()).collect();
    assert_eq!(names, ["uniaxial", "uniaxial-rate2"]);
    let today = &nt["today"];
    let gap = |t: &serde_json::Value, truth: &str, other: &str| -> f64 {
        t["pairs"]
            .as_array()
            .unwrap()
            .iter()
            .find(|p| p["truth"] == truth && p["taken_for"] == other)
            .map(|p| f(&p["chi2"]))
            .unwrap()
    };
    for t in grid {
        for p in today["pairs"].as_array().unwrap() {
            let (a, b) = (
                p["truth"].as_str().unwrap(),
                p["taken_for"].as_str().unwrap(),
            );
            assert!(
                gap(t, a, b) >= f(&p["chi2"]) - 1e-6,
                "{}: {a} -> {b} narrowed",
                t["test"]
            );
        }
        assert!(f(&t["pairs_told_apart"]) >= f(&today["pairs_told_apart"]) - 1e-9);
    }
    let best = nt["test"].as_str().unwrap();
    assert!(names.contains(&best), "{best}");
    let template = nt["template"].as_str().unwrap();
    assert!(
        template.starts_with("test,kind,confining_mpa,axial_strain,"),
        "{template}"
    );
    assert!(
        template.contains(&format!("\n{best},uniaxial,0,")),
        "{template}"
    );
    assert!(nt["sentence"]
        .as_str()
        .unwrap()
        .starts_with("run a uniaxial test at "));
}

/// The campaign made with rolling resistance on shifted base parameters
/// (fixtures/hidden-effect/shifted, truth rolling 0.3963, every test peaking inside its 1.6 %
/// window): the decision is rolling, the only effect not ruled out, at a strength near the
/// truth, and the verification run at the fitted point removes most of the misfit it was
/// predicted to remove.
#[test]
fn on_the_shifted_rolling_campaign_the_decision_is_rolling_and_the_fitted_point_verifies() {
    let truth = std::fs::read_to_string(fixture("shifted/truth.toml")).unwrap();
    assert!(
        truth.contains("file = \"rolling-s901.csv\"\neffect = \"rolling\"\nvalue = 0.3963"),
        "the fixture's truth changed: {truth}"
    );
    let dir = scratch("rolling");
    let d = diagnose(
        &fixture("shifted/rolling-s901.csv"),
        &dir.join("out"),
        &["--replicas", "4"],
    );
    assert_eq!(d["decision"], "effect", "{}", d["verdict"]);
    assert_eq!(d["recommended"], "rolling", "{}", d["verdict"]);
    assert_eq!(d["not_ruled_out"], serde_json::json!(["rolling"]));
    let first = &d["ranking"][0];
    assert_eq!(first["effect"], "rolling");
    // Within the useful range's half width (0.25) of the truth.
    assert!(
        (f(&first["value"]) - 0.3963).abs() <= 0.25,
        "{}",
        first["value"]
    );
    let v = &d["verification"];
    assert!(
        f(&v["achieved_reduction"]) >= 0.5 * f(&v["predicted_reduction"]),
        "{v}"
    );
    assert!(f(&v["error"]) < f(&v["error_baseline"]), "{v}");
    // The printed compare command loads the four saved replicas (packing again with the
    // best model's emod would give other specimens), so it scores the best model exactly as
    // the diagnosis's own best/ report did.
    let out = dir.join("out");
    let command = d["commands"][0].as_str().unwrap();
    assert!(
        command.contains("--specimen DIR/specimen-4.txt"),
        "{command}"
    );
    let argv: Vec<String> = command
        .replace("DIR", &out.display().to_string())
        .split_whitespace()
        .skip(1)
        .map(String::from)
        .chain([
            "--json".into(),
            "--out".into(),
            dir.join("again").display().to_string(),
        ])
        .collect();
    let again = ok(bin().args(&argv).output().unwrap(), "the reproduce command");
    let again: serde_json::Value = serde_json::from_slice(&again.stdout).unwrap();
    let report: serde_json::Value =
        serde_json::from_slice(&std::fs::read(out.join("best/report.json")).unwrap()).unwrap();
    assert_eq!(again["overall_error"], report["overall_error"]);
    assert_eq!(again["tests"], report["tests"]);
    let _ = std::fs::remove_dir_all(&dir);
}

fn refused(extra: &[&str], campaign: &Path, needles: &[&str]) {
    let dir = scratch("bad");
    let out = dir.join("out");
    let o = bin().args(args(campaign, &out, extra)).output().unwrap();
    let err = String::from_utf8_lossy(&o.stderr);
    assert_eq!(o.status.code(), Some(2), "{extra:?}: {err}");
    for n in needles {
        assert!(err.contains(n), "{extra:?}: {n:?} not in {err}");
    }
    assert!(!out.exists(), "{extra:?}: no folder for refused input");
}

#[test]
fn bad_input_is_refused_naming_the_field_and_the_accepted_range() {
    let c = fixture("none-pack101.csv");
    refused(
        &["--candidates", "rolling,glue"],
        &c,
        &["--candidates", "glue", "softening, rolling"],
    );
    refused(
        &["--candidates", "rolling,rolling"],
        &c,
        &["each name once"],
    );
    refused(&["--effect", "softening=50"], &c, &["softening", "50"]);
    refused(&["--effect", "glue=1"], &c, &["glue"]);
    refused(&["--budget", "3"], &c, &["--budget", "7 to 10000"]);
    refused(&["--replicas", "0"], &c, &["--replicas", "0", "1 to 64"]);
    // args() passes --specimen unless --replicas is asked for; here both.
    let mut both = args(&c, &scratch("bad").join("out"), &["--replicas", "2"]);
    both.extend(["--specimen".into(), specimen().display().to_string()]);
    let o = bin().args(&both).output().unwrap();
    let err = String::from_utf8_lossy(&o.stderr);
    assert_eq!(o.status.code(), Some(2), "{err}");
    assert!(
        err.contains("--replicas") && err.contains("1 with 1 --specimen file(s), one per replica"),
        "{err}"
    );
    refused(
        &["--test", "triaxial-2MPa"],
        &c,
        &["curve tests", "2 or more", "triaxial-2MPa"],
    );
    refused(
        &["--campaign-replicas", "20000"],
        &c,
        &["--campaign-replicas", "20000", "0 to 10000"],
    );
    refused(
        &["--replicas", "2", "--noise-prior", "none"],
        &c,
        &["--replicas", "2", "3 to 64 with --noise-prior none"],
    );
    refused(
        &["--next-test-kinds", "shear"],
        &c,
        &["--next-test-kinds", "shear", "uniaxial, triaxial, twhc"],
    );
    // A grid whose one test the model cannot run: the borehole of a TWHC test is under four
    // disks across at Rmin 2.0 mm.
    refused(
        &["--next-test-kinds", "twhc"],
        &c,
        &[
            "--next-test-kinds",
            "twhc",
            "a TWHC test the model can run",
            "--rmin 1.41 or finer",
        ],
    );
    // A TWHC curve of five points defines no elastic line and no failure.
    let mut short = std::fs::read_to_string(&c).unwrap();
    short = short
        .lines()
        .filter(|l| !l.starts_with('#'))
        .map(|l| format!("{l},\n"))
        .collect::<String>()
        .replacen(",\n", ",pressure_mpa,convergence_mm\n", 1)
        .replace(",\n", ",,\n");
    for i in 0..5 {
        short.push_str(&format!("h,twhc,0,,,,{},{}\n", i, 0.03 * i as f64));
    }
    let short_file = scratch("short").join("short.csv");
    std::fs::write(&short_file, short).unwrap();
    refused(
        &[],
        &short_file,
        &["--measured (twhc test h)", "5 points", "12 or more points"],
    );
    refused(
        &["--next-test-confining", "0"],
        &c,
        &["--next-test-confining (MPa)", "(0, 100] MPa"],
    );
    refused(
        &["--next-test-rates", "5000"],
        &c,
        &["--next-test-rates", "5000", "the lab's rate of 0.5 /s"],
    );
    // Every test of this grid is one the campaign has: nothing the model could add.
    refused(
        &[
            "--next-test-kinds",
            "triaxial",
            "--next-test-confining",
            "1,2",
            "--next-test-rates",
            "1",
        ],
        &c,
        &["at least one test the campaign does not already have"],
    );
    // The campaign cut before its peaks and without its lateral strain: one feature per test
    // (the modulus), too few to project five knobs out of.
    let text = std::fs::read_to_string(&c).unwrap();
    let mut cut = String::from("test,kind,confining_mpa,axial_strain,deviatoric_mpa\n");
    for l in text.lines().filter(|l| !l.starts_with('#')).skip(1) {
        let x: Vec<&str> = l.split(',').collect();
        if x[3].parse::<f64>().unwrap() <= 0.003 {
            cut.push_str(&format!("{},{},{},{},{}\n", x[0], x[1], x[2], x[3], x[5]));
        }
    }
    let few = scratch("few").join("few.csv");
    std::fs::write(&few, cut).unwrap();
    refused(
        &[],
        &few,
        &[
            "--measured (features)",
            "triaxial-1MPa: 1",
            "at least 7 features",
        ],
    );
}

/// Also: two replica specimens on two threads give the same bytes as on one thread.
#[test]
fn a_diagnosis_killed_mid_run_resumes_to_the_same_bytes() {
    let dir = scratch("resume");
    let c = fixture("rolling-pack101.csv");
    // A one-test grid, so that a next test's runs (if the decision asks for one) are
    // resumed too.
    let small = [
        "--candidates",
        "rolling",
        "--budget",
        "7",
        "--replicas",
        "2",
        "--next-test-kinds",
        "uniaxial",
        "--next-test-rates",
        "4",
    ];
    let whole = dir.join("whole");
    let mut two = args(&c, &whole, &small);
    let t = two.iter().position(|a| a == "--threads").unwrap();
    two[t + 1] = "2".into();
    ok(bin().args(&two).output().unwrap(), "diagnose on 2 threads");
    let cut = dir.join("cut");
    let mut child = bin()
        .args(args(&c, &cut, &small))
        .stdout(Stdio::null())
        .stderr(Stdio::null())
        .spawn()
        .unwrap();
    // Kill it once a few model runs are checkpointed.
    let t0 = Instant::now();
    loop {
        std::thread::sleep(Duration::from_millis(50));
        if cut.join("checkpoint.bin").is_file()
            && std::fs::metadata(cut.join("checkpoint.bin")).unwrap().len() > 4000
        {
            break;
        }
        assert!(t0.elapsed() < Duration::from_secs(120), "no checkpoint");
    }
    child.kill().unwrap();
    child.wait().unwrap();
    assert!(!cut.join("model.toml").exists(), "killed before the end");
    ok(bin().arg("resume").arg(&cut).output().unwrap(), "resume");
    for f in [
        "diagnose.json",
        "ranking.csv",
        "model.toml",
        "baseline.toml",
        "specimen-2.txt",
    ] {
        // The reproduce commands and the record of the flags name each run's own thread
        // count; nothing else may differ.
        let a = std::fs::read_to_string(whole.join(f))
            .unwrap()
            .replace("--threads 2", "--threads 1")
            .replace("\"threads\": 2", "\"threads\": 1");
        let b = std::fs::read_to_string(cut.join(f)).unwrap();
        assert_eq!(
            a.replace(&whole.display().to_string(), "DIR"),
            b.replace(&cut.display().to_string(), "DIR"),
            "{f}"
        );
    }
}

/// The preset's own triaxial curve (curve.csv) at `confining` MPa and `rate` /s on the
/// specimen diagnose runs on, to 0.8 % axial strain: a measurement the model fits exactly.
fn own_curve(dir: &Path, confining: &str, rate: &str) -> String {
    let out = dir.join(format!("made-{confining}-{rate}"));
    ok(
        bin()
            .args(["triaxial", "--confining", confining, "--strain-rate", rate])
            .args(["--max-strain", "0.008", "--threads", "1", "--specimen"])
            .arg(specimen())
            .arg("--out")
            .arg(&out)
            .output()
            .unwrap(),
        "triaxial",
    );
    std::fs::read_to_string(out.join("curve.csv")).unwrap()
}

/// `--stop-after`: a campaign made by the model itself (two triaxial runs on the specimen
/// diagnose runs on, concatenated) is scored as fitting exactly, since the same model, specimen
/// and seed give the same curve; started from a weaker bond, the baseline's calibration must
/// move towards the model that made the data, so it ends with a lower error than it began.
#[test]
fn stop_after_scores_a_model_on_its_own_curves_as_exact_and_the_baseline_fit_improves_on_it() {
    let d = scratch("stop-after");
    let mut campaign = String::new();
    for c in ["1", "2"] {
        let text = own_curve(&d, c, "0.5");
        let skip = usize::from(!campaign.is_empty());
        for l in text.lines().skip(skip) {
            campaign.push_str(l);
            campaign.push('\n');
        }
    }
    let file = d.join("own.csv");
    std::fs::write(&file, campaign).unwrap();
    let v = diagnose(&file, &d.join("start"), &["--stop-after", "start"]);
    assert_eq!(v["stopped_after"], "start");
    assert_eq!(
        v["model_runs"], 2,
        "one run per test, nothing after the start"
    );
    let e = f(&v["baseline"]["error_start"]);
    assert!(e < 1e-9, "the model's own curves scored {e}, not 0");
    assert!(
        !d.join("start/checkpoint.bin").exists(),
        "nothing to resume"
    );
    // pb_ten and pb_coh 25 % below the model's: the start misses, the calibration closes in.
    let weak = ["--stop-after", "baseline", "--budget", "8"];
    let weak: Vec<&str> = weak
        .iter()
        .copied()
        .chain(["--set", "pb_ten=3.1", "--set", "pb_coh=3.1"])
        .collect();
    let v = diagnose(&file, &d.join("baseline"), &weak);
    assert_eq!(v["stopped_after"], "baseline");
    let (start, fitted) = (f(&v["baseline"]["error_start"]), f(&v["baseline"]["error"]));
    assert!(
        start > 0.05,
        "a bond 25 % weak should miss its own curves: {start}"
    );
    assert!(fitted < 0.5 * start, "calibration {start} -> {fitted}");
    assert!(d.join("baseline/baseline.toml").exists());
    let _ = std::fs::remove_dir_all(&d);
}

/// A campaign whose tests carry their own strain rates (column `strain_rate_per_s`): the
/// model's own runs at 1 MPa and 0.5 /s and at 2 MPa and 2 /s are scored as fitting exactly,
/// since diagnose runs each test at its rate; the same curves without the column are run at
/// `--strain-rate 0.5` and the 2 /s one misses.
#[test]
fn each_test_is_run_at_its_own_strain_rate() {
    let d = scratch("own-rate");
    let (mut rated, mut plain) = (String::new(), String::new());
    for (c, rate) in [("1", "0.5"), ("2", "2")] {
        let text = own_curve(&d, c, rate);
        for (i, l) in text.lines().enumerate() {
            if i == 0 && !plain.is_empty() {
                continue;
            }
            let extra = if i == 0 { "strain_rate_per_s" } else { rate };
            rated.push_str(&format!("{l},{extra}\n"));
            plain.push_str(&format!("{l}\n"));
        }
    }
    let error_of = |text: &str, name: &str| -> f64 {
        let file = d.join(format!("{name}.csv"));
        std::fs::write(&file, text).unwrap();
        let v = diagnose(&file, &d.join(name), &["--stop-after", "start"]);
        f(&v["baseline"]["error_start"])
    };
    let own = error_of(&rated, "rated");
    assert!(
        own < 1e-9,
        "the model's own curves at their rates scored {own}, not 0"
    );
    let other = error_of(&plain, "plain");
    assert!(other > 1e-4, "the 2 /s curve run at 0.5 /s scored {other}");
    let _ = std::fs::remove_dir_all(&d);
}

/// A diagnosis at Rmin 1.4 mm (the borehole four disks across) on 63.5 mm square specimens,
/// one replica, two candidates and the smallest budget: cheap enough for a test.
fn twhc_args(measured: &Path, out: &Path, extra: &[&str]) -> Vec<String> {
    command_line(
        &[
            "diagnose",
            "--strain-rate",
            "0.5",
            "--threads",
            "2",
            "--json",
            "--rmin",
            "1.4",
            "--height",
            "63.5",
            "--replicas",
            "1",
            "--candidates",
            "softening,rolling",
            "--budget",
            "7",
        ],
        measured,
        &[],
        out,
        extra,
    )
}

/// The campaign made without an effect with a TWHC test beside its triaxial ones
/// (fixtures/hidden-effect/twhc, Rmin 1.4 mm): diagnosed on its 1 MPa and TWHC tests, the TWHC
/// test's features join the fit, the calibrated baseline (the model that made the campaign)
/// reproduces its elastic convergence within the noise, and the decision is none; diagnosed
/// on its triaxial tests with TWHC as the grid, a TWHC test is scored as the next test (at the
/// model's pressure rate, no strain rate) and, joined to the campaign, narrows no gap.
#[test]
fn a_campaign_with_a_twhc_test_is_diagnosed_and_a_twhc_test_can_be_asked_for() {
    let c = fixture("twhc/none-pack201.csv");
    let dir = scratch("twhc");
    let run = |out: &str, extra: &[&str]| -> serde_json::Value {
        let o = ok(
            bin()
                .args(twhc_args(&c, &dir.join(out), extra))
                .output()
                .unwrap(),
            "diagnose",
        );
        serde_json::from_slice(&o.stdout).unwrap()
    };
    let whole = run(
        "whole",
        &[
            "--test",
            "triaxial-1MPa",
            "--test",
            "twhc",
            "--no-next-test",
        ],
    );
    assert_eq!(whole["decision"], "none", "{}", whole["verdict"]);
    let feats = whole["noise"]["features"].as_array().unwrap();
    let twhc: Vec<&serde_json::Value> = feats.iter().filter(|x| x["test"] == "twhc").collect();
    let names: Vec<&str> = twhc
        .iter()
        .map(|x| x["feature"].as_str().unwrap())
        .collect();
    assert!(names.contains(&"elastic_convergence"), "{names:?}");
    assert!(
        names.iter().all(|n| [
            "elastic_convergence",
            "failure_pressure",
            "post_failure_convergence"
        ]
        .contains(n)),
        "{names:?}"
    );
    let e = twhc
        .iter()
        .find(|x| x["feature"] == "elastic_convergence")
        .unwrap();
    let off = (f(&e["measured"]) - f(&e["baseline"])).abs() / f(&e["sd_total"]);
    assert!(
        off < 3.0,
        "elastic convergence {off:.2} noise widths off: {e}"
    );

    let tri = run(
        "triaxial",
        &[
            "--test",
            "triaxial-1MPa",
            "--test",
            "triaxial-4MPa",
            "--next-test-kinds",
            "twhc",
        ],
    );
    let nt = &tri["next_test"];
    assert!(
        nt.is_object(),
        "softening cannot be seen here: a test is asked for: {tri}"
    );
    let grid = nt["grid"].as_array().unwrap();
    let t = grid
        .iter()
        .find(|t| t["test"] == "twhc")
        .unwrap_or_else(|| panic!("no TWHC test scored: {nt}"));
    assert_eq!(t["kind"], "twhc");
    assert!(t["strain_rate_per_s"].is_null());
    assert_eq!(f(&t["pressure_rate_mpa_per_s"]), 12.5);
    for p in nt["today"]["pairs"].as_array().unwrap() {
        let after = t["pairs"]
            .as_array()
            .unwrap()
            .iter()
            .find(|q| q["truth"] == p["truth"] && q["taken_for"] == p["taken_for"])
            .unwrap();
        assert!(f(&after["chi2"]) >= f(&p["chi2"]) - 1e-6, "{p} -> {after}");
    }
    if nt["test"] == "twhc" {
        assert!(nt["template"]
            .as_str()
            .unwrap()
            .starts_with("test,kind,pressure_mpa,convergence_mm\ntwhc,twhc,"));
    }
    let _ = std::fs::remove_dir_all(&dir);
}
