//! `dem-cli compare` on TWHC tests, at coarse resolution (Rmin 1.2 mm, about 260 disks in the
//! annulus): a `dem-cli twhc` curve against the model that made it, against the same specimen
//! made stiffer and softer (linear elasticity: convergence goes as 1 / E), replicas on 1 and 2
//! threads, calibration of emod on the curve's elastic part, and the inputs a TWHC comparison
//! refuses.

mod common;

use serde_json::Value;
use std::path::{Path, PathBuf};
use std::sync::OnceLock;

/// A `dem-cli twhc` run of sandstone-10 at Rmin 1.2 mm, seed 1, made once for every test
/// here: its folder (curve.csv, specimen.txt).
fn made() -> &'static Path {
    static DIR: OnceLock<PathBuf> = OnceLock::new();
    DIR.get_or_init(|| {
        let dir = common::scratch("compare-twhc", "made");
        common::ok(
            common::bin()
                .args(["twhc", "--rmin", "1.2", "--seed", "1", "--threads", "1"])
                .args(["--out", "made"])
                .current_dir(&dir)
                .output()
                .unwrap(),
            "dem-cli twhc",
        );
        dir.join("made")
    })
}

/// `dem-cli compare --json --out cmp` of the made curve with `extra` flags (one thread unless
/// they say otherwise) in folder `compare-twhc-NAME`; the report.
fn compare(name: &str, extra: &[&str]) -> Value {
    let dir = common::scratch("compare-twhc", name);
    let curve = made().join("curve.csv");
    let threads: &[&str] = if extra.contains(&"--threads") {
        &[]
    } else {
        &["--threads", "1"]
    };
    let out = common::ok(
        common::bin()
            .args(["compare", "--measured", curve.to_str().unwrap(), "--json"])
            .args(["--out", "cmp"])
            .args(threads)
            .args(extra)
            .current_dir(&dir)
            .output()
            .unwrap(),
        name,
    );
    serde_json::from_slice(&out.stdout).unwrap()
}

/// The `error_pct` of property `name` of the report's only test.
fn property_error(r: &Value, name: &str) -> f64 {
    r["tests"][0]["properties"]
        .as_array()
        .unwrap()
        .iter()
        .find(|p| p["property"] == name)
        .unwrap_or_else(|| panic!("no {name} in {r}"))["error_pct"]
        .as_f64()
        .unwrap()
}

/// Regression guard: compare must run the TWHC test exactly as `dem-cli twhc` does (the same
/// packing recipe, seed, rate and curve interval), so its own curve reads zero in every stage.
#[test]
fn a_twhc_curve_compared_with_the_model_that_made_it_reads_zero() {
    let r = compare("itself", &["--rmin", "1.2", "--seed", "1"]);
    // Zero but for the decimal round trip of curve.csv (mm printed, read back to metres).
    let zero = |v: &Value| v.as_f64().is_some_and(|x| x.abs() < 1e-12);
    assert!(zero(&r["overall_error"]), "{r}");
    let t = &r["tests"][0];
    assert_eq!(t["kind"], "twhc");
    for stage in ["elastic", "pre_peak", "post_peak"] {
        assert!(zero(&t["stages"][stage]), "{stage}: {t}");
        assert!(
            t["stage_points"][stage].as_u64().unwrap() > 0,
            "{stage}: {t}"
        );
    }
    assert!(t["stages"]["peak"].is_null() && t["stages"]["residual"].is_null());
    assert!(property_error(&r, "failure_pressure_mpa").abs() < 1e-9);
}

/// Two replicas (seeds 1 and 2), run one at a time and side by side: the same mean curve,
/// report and plot, to the byte.
#[test]
fn twhc_replicas_give_the_same_report_whatever_the_thread_count() {
    let run = |t: &str| {
        let name = format!("replicas-{t}");
        let r = compare(&name, &["--rmin", "1.2", "--replicas", "2", "--threads", t]);
        let dir = Path::new(env!("CARGO_TARGET_TMPDIR")).join(format!("compare-twhc-{name}/cmp"));
        let svg = std::fs::read(dir.join("01-twhc.svg")).unwrap();
        (r["tests"].clone(), r["overall_error"].clone(), svg)
    };
    let (one, two) = (run("1"), run("2"));
    assert!(
        one.1.as_f64().unwrap() > 0.0,
        "a second packing must differ from the first"
    );
    assert_eq!(one, two);
}

/// In the elastic range the annulus is a linear elastic body, so on the same specimen all
/// stiffnesses times k give convergence times 1 / k (Lame: u = p f(a, b, nu) / E, and the
/// model's nu is set by the stiffness ratios, which do not change): the elastic convergence
/// per MPa reads -20 % at k = 1.25 and +25 % at k = 0.8. The strength is a stress, not a
/// stiffness, so the failure pressure moves much less (measured: -2.7 % and +5.4 %).
#[test]
fn stiffnesses_times_k_give_the_elastic_convergence_over_k() {
    let spec = made().join("specimen.txt");
    for (k, want) in [(1.25, -20.0), (0.8, 25.0)] {
        let e = format!("{}", 1000.0 * k);
        let r = compare(
            &format!("stiffer-{k}"),
            &[
                "--specimen",
                spec.to_str().unwrap(),
                "--set",
                &format!("emod={e}"),
                "--set",
                &format!("pb_emod={e}"),
            ],
        );
        let got = property_error(&r, "elastic_convergence_mm_per_mpa");
        assert!(
            (got - want).abs() < 1.0,
            "k {k}: elastic convergence {got:+.2} %, want {want:+} %"
        );
        let pf = property_error(&r, "failure_pressure_mpa");
        assert!(pf.abs() < 10.0, "k {k}: failure pressure {pf:+.1} %");
        assert!(r["tests"][0]["stages"]["elastic"].as_f64().unwrap() > 0.0);
    }
}

/// Runs dem-cli in a fresh folder and expects exit code 2, an error line naming every one of
/// `mentions`, and no output folder.
fn refuses(name: &str, text: &str, args: &[&str], mentions: &[&str]) {
    let dir = common::scratch("compare-twhc", name);
    std::fs::write(dir.join("hole.csv"), text).unwrap();
    let tri: String = (0..6)
        .map(|i| format!("tri,triaxial,2,{},{i}\n", 1e-3 * i as f64))
        .collect();
    std::fs::write(
        dir.join("tri.csv"),
        format!("test,kind,confining_mpa,axial_strain,deviatoric_mpa\n{tri}"),
    )
    .unwrap();
    let out = common::bin()
        .args(args)
        .args(["--measured", "hole.csv", "--out", "result"])
        .current_dir(&dir)
        .output()
        .unwrap();
    let err = String::from_utf8_lossy(&out.stderr);
    assert_eq!(out.status.code(), Some(2), "{name}: {err}");
    let line = err.lines().find(|l| l.starts_with("error")).unwrap_or("");
    for m in mentions {
        assert!(line.contains(m), "{name}: {m:?} not in {line:?}");
    }
    assert!(
        !dir.join("result").exists(),
        "{name}: an output folder was made"
    );
}

#[test]
fn a_twhc_comparison_refuses_a_confining_stress_a_coarse_hole_an_annulus_for_triaxial_tests_and_diagnosis(
) {
    let rows = |conf: &str| {
        let mut t = String::from("test,kind,confining_mpa,pressure_mpa,convergence_mm\n");
        for i in 0..6 {
            t.push_str(&format!("hole,twhc,{conf},{i},{}\n", 0.01 * i as f64));
        }
        t
    };
    refuses(
        "confining",
        &rows("5"),
        &["compare", "--rmin", "1.2"],
        &["hole.csv:2", "confining_mpa", "5 MPa", "pressure_mpa alone"],
    );
    for cmd in ["compare", "calibrate"] {
        refuses(
            &format!("coarse-{cmd}"),
            &rows("0"),
            &[cmd, "--rmin", "2.0"],
            &["hole", "15 mm borehole", "--rmin 2", "--rmin 1.41 or finer"],
        );
    }
    // A triaxial test (tri.csv) beside the TWHC test, and the made annulus as the specimen.
    let annulus = made().join("specimen.txt");
    refuses(
        "annulus-for-triaxial",
        &rows("0"),
        &[
            "compare",
            "--measured",
            "tri.csv",
            "--specimen",
            annulus.to_str().unwrap(),
        ],
        &[
            "--specimen",
            "specimen.txt",
            "an annulus serves TWHC tests only",
        ],
    );
    // diagnose takes TWHC tests (docs/diagnosis.md), but not a curve too short to define an
    // elastic line and a failure past it.
    refuses(
        "diagnose",
        &rows("0"),
        &["diagnose", "--rmin", "1.2"],
        &[
            "--measured (twhc test hole)",
            "6 points",
            "12 or more points",
        ],
    );
}

/// Calibration on a TWHC curve: the elastic part of the made curve (up to 3 MPa, before the
/// first bonds break) from a start a third too stiff. Convergence there goes as 1 / E, so the
/// error has one minimum, at the emod that made the curve (1000 MPa), and COBYLA must find it.
#[test]
fn calibrating_emod_on_an_elastic_twhc_curve_recovers_the_modulus_that_made_it() {
    let dir = common::scratch("compare-twhc", "calibrate");
    let text = std::fs::read_to_string(made().join("curve.csv")).unwrap();
    let mut lines = text.lines();
    let header = lines.next().unwrap();
    let col = header.split(',').position(|c| c == "pressure_mpa").unwrap();
    let mut elastic = format!("{header}\n");
    let mut top = 0.0f64;
    for l in lines {
        let p: f64 = l.split(',').nth(col).unwrap().parse().unwrap();
        if p <= 3.0 {
            elastic.push_str(&format!("{l}\n"));
            top = top.max(p);
        }
    }
    std::fs::write(dir.join("elastic.csv"), elastic).unwrap();
    let spec = made().join("specimen.txt");
    let out = common::ok(
        common::bin()
            .args(["calibrate", "--measured", "elastic.csv", "--fit", "emod"])
            .args(["--specimen", spec.to_str().unwrap()])
            .args([
                "--set",
                "emod=1333",
                "--set",
                "pb_emod=1333",
                "--budget",
                "12",
            ])
            .args(["--threads", "1", "--out", "cal", "--json"])
            .current_dir(&dir)
            .output()
            .unwrap(),
        "dem-cli calibrate",
    );
    let r: Value = serde_json::from_slice(&out.stdout).unwrap();
    let (before, after) = (
        r["error_before"].as_f64().unwrap(),
        r["error_after"].as_f64().unwrap(),
    );
    let emod = r["model"]["emod"].as_f64().unwrap();
    assert!(
        (emod - 1000.0).abs() < 30.0,
        "emod {emod}, before {before}, after {after}"
    );
    assert!(after < 0.2 * before, "error {before} -> {after}");
    // The fitted model's convergence curve, a campaign in its own right.
    let fitted = std::fs::read_to_string(dir.join("cal/after/01-twhc.csv")).unwrap();
    assert!(fitted.starts_with("test,kind,pressure_mpa,convergence_mm\n"));
    let rows: Vec<Vec<f64>> = fitted
        .lines()
        .skip(1)
        .map(|l| l.split(',').skip(2).map(|v| v.parse().unwrap()).collect())
        .collect();
    // Up to the measured largest pressure, where the run stops.
    assert!(
        (rows.last().unwrap()[0] - top).abs() < 1e-3 * top,
        "{top}: {fitted}"
    );
    assert!(
        rows.windows(2)
            .all(|w| w[1][0] > w[0][0] && w[1][1] > w[0][1]),
        "{fitted}"
    );
}
