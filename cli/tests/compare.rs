//! `dem-cli compare` at coarse resolution: a run compared with itself, campaigns made with one
//! parameter changed landing their largest error in the stage that parameter governs, the
//! scalar form, tests at their own strain rate, and the bad-input cases (exit 2, file:line:column, no output folder).

mod common;

use dem_cli::compare::campaign::{self, Measured};
use dem_cli::compare::{compare_curve, model_max_strain, run_test, RunSettings, STAGES};
use dem_cli::lab::Precision;
use dem_cli::model::Model;
use dem_cli::output::csv::triaxial_curve;
use dem_cli::specimen::Specimen;
use std::path::{Path, PathBuf};
use std::process::Command;
use std::sync::OnceLock;

/// A coarse specimen (Rmin 1.2 mm, about 800 disks), packed once for every test here.
fn specimen() -> &'static Specimen {
    static SPEC: OnceLock<Specimen> = OnceLock::new();
    SPEC.get_or_init(|| common::packed(1.2e-3, 3))
}

const RATE: f64 = 0.5;

fn settings() -> RunSettings {
    RunSettings {
        strain_rate: RATE,
        output_every: 1e-4,
        precision: Precision::F64,
        seed: 1,
    }
}

fn scratch(name: &str) -> PathBuf {
    common::scratch("compare", name)
}

/// Runs dem-cli in `dir`; returns (exit code, stdout, stderr).
fn dem(dir: &Path, args: &[&str]) -> (i32, String, String) {
    let out = Command::new(env!("CARGO_BIN_EXE_dem-cli"))
        .args(args)
        .current_dir(dir)
        .output()
        .unwrap();
    (
        out.status.code().unwrap_or(-1),
        String::from_utf8_lossy(&out.stdout).into_owned(),
        String::from_utf8_lossy(&out.stderr).into_owned(),
    )
}

/// The stage with the largest error when a 1 MPa triaxial run of sandstone-10 with `set`
/// applied serves as the measurement and plain sandstone-10 as the model.
fn worst_stage(set: (&str, f64)) -> usize {
    let base = Model::preset("sandstone-10").unwrap();
    let mut changed = base;
    changed.set(set.0, set.1).unwrap();
    let measured = run_test(specimen(), &changed, &settings(), 1e6, 0.012, true).unwrap();
    let text = triaxial_curve("lab", "triaxial", 1.0, &measured.curve);
    let m = campaign::read_from(text.as_bytes(), "made.csv").unwrap();
    let Measured::Curve(t) = &m[0] else {
        panic!("a curve campaign")
    };
    let model = run_test(
        specimen(),
        &base,
        &settings(),
        1e6,
        model_max_strain(t),
        false,
    )
    .unwrap();
    let c = compare_curve(t, &model.curve);
    let errors: Vec<f64> = c.stage_errors.iter().map(|e| e.unwrap_or(0.0)).collect();
    let worst = (0..5)
        .max_by(|&a, &b| errors[a].total_cmp(&errors[b]))
        .unwrap();
    eprintln!("{set:?}: stage errors {errors:?}, worst {}", STAGES[worst]);
    worst
}

#[test]
fn a_stiffer_contact_fails_before_the_peak() {
    let w = worst_stage(("emod", 2000.0));
    assert!(
        STAGES[w] == "elastic" || STAGES[w] == "pre_peak",
        "emod changed: worst stage {}",
        STAGES[w]
    );
}

#[test]
fn a_stronger_bond_fails_at_the_peak_or_later() {
    let w = worst_stage(("pb_ten", 4.5));
    assert!(w >= 2, "pb_ten changed: worst stage {}", STAGES[w]);
}

#[test]
fn a_run_compared_with_itself_has_no_error() {
    let dir = scratch("self");
    std::fs::write(dir.join("spec.txt"), specimen().to_text()).unwrap();
    let common = [
        "--specimen",
        "spec.txt",
        "--strain-rate",
        "0.5",
        "--threads",
        "1",
    ];
    let mut args = vec!["uniaxial", "--max-strain", "0.006", "--out", "run"];
    args.extend(common);
    let (code, _, err) = dem(&dir, &args);
    assert_eq!(code, 0, "{err}");
    // Table 1's form, from the run's own summary: a UCS and a Poisson's ratio.
    let summary: serde_json::Value =
        serde_json::from_str(&std::fs::read_to_string(dir.join("run/summary.json")).unwrap())
            .unwrap();
    let table = format!(
        "# made from run/summary.json\ntest,kind,confining_mpa,property,value\n\
         scalars,uniaxial,0,ucs_mpa,{}\nscalars,uniaxial,0,poisson_ratio,{}\n",
        summary["peak_deviatoric_mpa"], summary["poisson_ratio"]
    );
    std::fs::write(dir.join("table.csv"), table).unwrap();
    let mut args = vec![
        "compare",
        "--measured",
        "run/curve.csv",
        "--measured",
        "table.csv",
        "--max-strain",
        "0.006",
        "--json",
        "--out",
        "cmp",
    ];
    args.extend(common);
    let (code, out, err) = dem(&dir, &args);
    assert_eq!(code, 0, "{err}");
    let r: serde_json::Value = serde_json::from_str(&out).unwrap();
    let overall = r["overall_error"].as_f64().unwrap();
    assert!(overall < 1e-6, "self-comparison error {overall}");
    let tests = r["tests"].as_array().unwrap();
    assert_eq!(tests.len(), 2);
    assert_eq!(tests[0]["test"], "uniaxial");
    assert_eq!(tests[1]["test"], "scalars");
    for t in tests {
        assert!(t["error"].as_f64().unwrap() < 1e-6, "{t}");
    }
    for s in STAGES {
        assert!(
            tests[0]["stages"][s].as_f64().is_some(),
            "stage {s} missing"
        );
    }
    assert!(r["worst"]["test"].is_string() && r["worst"]["stage"].is_string());
    assert!(!out.contains("NaN"));
    for f in ["report.html", "report.json", "01-uniaxial.svg"] {
        assert!(dir.join("cmp").join(f).is_file(), "{f} not written");
    }
    let svg = std::fs::read_to_string(dir.join("cmp/01-uniaxial.svg")).unwrap();
    roxmltree::Document::parse(&svg).expect("the plot is well-formed XML");
    let _ = std::fs::remove_dir_all(&dir);
}

/// A test that carries its own strain rate (column `strain_rate_per_s`) is run at that rate,
/// whatever `--strain-rate` says: a uniaxial run at 2 /s, compared with the column at
/// `--strain-rate 0.5`, has no error; without the column the same curve is compared with a
/// run at 0.5 /s, which is another curve (the loading rate changes a DEM curve: inertia, and
/// the steps between output points).
#[test]
fn a_test_with_its_own_strain_rate_is_run_at_that_rate() {
    let dir = scratch("own-rate");
    std::fs::write(dir.join("spec.txt"), specimen().to_text()).unwrap();
    let common = [
        "--specimen",
        "spec.txt",
        "--threads",
        "1",
        "--max-strain",
        "0.006",
    ];
    let mut args = vec!["uniaxial", "--strain-rate", "2", "--out", "run"];
    args.extend(common);
    let (code, _, err) = dem(&dir, &args);
    assert_eq!(code, 0, "{err}");
    let curve = std::fs::read_to_string(dir.join("run/curve.csv")).unwrap();
    let mut header = true;
    let rated: String = curve
        .lines()
        .map(|l| {
            if l.starts_with('#') {
                format!("{l}\n")
            } else if std::mem::take(&mut header) {
                format!("{l},strain_rate_per_s\n")
            } else {
                format!("{l},2\n")
            }
        })
        .collect();
    std::fs::write(dir.join("rated.csv"), rated).unwrap();
    let error_of = |measured: &str, out: &str| -> (f64, serde_json::Value) {
        let mut args = vec!["compare", "--measured", measured, "--strain-rate", "0.5"];
        args.extend(["--json", "--out", out]);
        args.extend(common);
        let (code, stdout, err) = dem(&dir, &args);
        assert_eq!(code, 0, "{err}");
        let r: serde_json::Value = serde_json::from_str(&stdout).unwrap();
        (r["overall_error"].as_f64().unwrap(), r["tests"][0].clone())
    };
    let (own, t) = error_of("rated.csv", "own");
    assert!(own < 1e-6, "at its own rate: error {own}");
    assert_eq!(t["strain_rate_per_s"].as_f64(), Some(2.0), "{t}");
    let (other, t) = error_of("run/curve.csv", "other");
    assert!(
        other > 1e-4,
        "run at 0.5 /s against a 2 /s curve: error {other}"
    );
    assert!(t.get("strain_rate_per_s").is_none(), "{t}");
    let _ = std::fs::remove_dir_all(&dir);
}

/// `--replicas 2` runs each test on the packings of seeds 1 and 2 and compares their mean
/// curve: the same bytes on one thread or two, and each test's model peak is the peak of a
/// mean, so at most the mean of the two replicas' own peaks (max (f + g) / 2 <= (max f +
/// max g) / 2) and, the packings differing, not the first replica's.
#[test]
fn replicas_compare_the_mean_curve_whatever_the_thread_count() {
    let dir = scratch("replicas");
    let campaign = Path::new(env!("CARGO_MANIFEST_DIR"))
        .join("../fixtures/hidden-effect/none-pack101.csv")
        .display()
        .to_string();
    let run = |seed: &str, replicas: &str, threads: &str| -> serde_json::Value {
        let out = format!("s{seed}-k{replicas}-t{threads}");
        let (code, stdout, err) = dem(
            &dir,
            &[
                "compare",
                "--measured",
                &campaign,
                "--rmin",
                "2.0",
                "--strain-rate",
                "0.5",
                "--seed",
                seed,
                "--replicas",
                replicas,
                "--threads",
                threads,
                "--json",
                "--out",
                &out,
            ],
        );
        assert_eq!(code, 0, "{err}");
        serde_json::from_str(&stdout).unwrap()
    };
    let (one, two) = (run("1", "1", "2"), run("2", "1", "2"));
    let mean = run("1", "2", "2");
    let serial = run("1", "2", "1");
    let bytes = |dirname: &str| std::fs::read(dir.join(dirname).join("report.json")).unwrap();
    let (a, b) = (
        String::from_utf8(bytes("s1-k2-t2")).unwrap(),
        String::from_utf8(bytes("s1-k2-t1")).unwrap(),
    );
    let other_than_threads = |t: &str| -> String {
        t.lines()
            .filter(|l| !l.contains("\"threads\""))
            .collect::<Vec<_>>()
            .join("\n")
    };
    assert_eq!(other_than_threads(&a), other_than_threads(&b));
    assert_eq!(mean["settings"]["replicas"], 2);
    assert_eq!(serial["overall_error"], mean["overall_error"]);
    let peak = |r: &serde_json::Value, i: usize| {
        r["tests"][i]["peak_deviatoric_mpa"]["model"]
            .as_f64()
            .unwrap()
    };
    for i in 0..3 {
        let (p1, p2, pm) = (peak(&one, i), peak(&two, i), peak(&mean, i));
        assert!(pm <= 0.5 * (p1 + p2) + 1e-9, "test {i}: {pm} vs {p1}, {p2}");
        assert!(pm != p1, "test {i}: the mean is replica 1 alone ({pm})");
    }
    let _ = std::fs::remove_dir_all(&dir);
}

/// Writes `text` as `bad.csv`, runs compare on it, and checks the refusal.
fn rejects(name: &str, text: &str, mentions: &[&str]) {
    let dir = scratch(name);
    std::fs::write(dir.join("bad.csv"), text).unwrap();
    let (code, _, err) = dem(
        &dir,
        &[
            "compare",
            "--measured",
            "bad.csv",
            "--out",
            "result",
            "--rmin",
            "1.2",
        ],
    );
    assert_eq!(code, 2, "{name}: exit code {code}, stderr: {err}");
    let line = err
        .lines()
        .find(|l| l.starts_with("error"))
        .unwrap_or_else(|| panic!("{name}: no error line in {err}"));
    for m in mentions {
        assert!(line.contains(m), "{name}: {line:?} should mention {m:?}");
    }
    assert!(
        !dir.join("result").exists(),
        "{name}: an output folder was left behind"
    );
    let _ = std::fs::remove_dir_all(&dir);
}

const HEAD: &str = "test,kind,confining_mpa,axial_strain,deviatoric_mpa\n";

fn rows(n: usize) -> String {
    (0..n)
        .map(|i| format!("t,triaxial,2,{},{}\n", i as f64 * 1e-3, i))
        .collect()
}

#[test]
fn a_missing_column_is_refused() {
    rejects(
        "missing",
        "test,kind,confining_mpa,axial_strain\nt,triaxial,2,0.001\n",
        &["bad.csv:2", "deviatoric_mpa"],
    );
    rejects(
        "no-kind",
        "test,axial_strain\nt,0.1\n",
        &["bad.csv:1", "kind"],
    );
}

#[test]
fn a_non_numeric_cell_is_refused() {
    rejects(
        "non-numeric",
        &format!("{HEAD}{}t,triaxial,2,0.01,abc\n", rows(6)),
        &["bad.csv:8", "column 5", "deviatoric_mpa", "abc"],
    );
}

#[test]
fn an_unknown_kind_is_refused() {
    rejects(
        "kind",
        &format!("{HEAD}t,brazilian,2,0,0\n{}", rows(6)),
        &["bad.csv:2", "column 2", "kind", "brazilian"],
    );
}

#[test]
fn a_test_with_too_few_points_is_refused() {
    rejects(
        "few",
        &format!("{HEAD}{}", rows(3)),
        &["bad.csv:2", "column 1", "test", "3 point"],
    );
}

/// Rows W01-W06 of docs/bad-input.md: a missing, empty or binary file, NaN, strains in per
/// cent, a duplicated column.
#[test]
fn missing_empty_binary_nan_per_cent_and_duplicated_columns_are_refused() {
    let dir = scratch("missing-file");
    let (code, _, err) = dem(
        &dir,
        &["compare", "--measured", "none.csv", "--out", "result"],
    );
    assert_eq!(code, 2, "{err}");
    assert!(
        err.contains("none.csv") && err.contains("cannot read"),
        "{err}"
    );
    assert!(!dir.join("result").exists());
    rejects("empty", "", &["bad.csv:1", "missing column test"]);
    rejects(
        "binary",
        "\u{0}\u{1}\u{2}\u{3}",
        &["bad.csv:1", "missing column test"],
    );
    rejects(
        "nan",
        &format!("{HEAD}{}t,triaxial,2,0.01,NaN\n", rows(6)),
        &["bad.csv:8", "column 5", "NaN", "out of range"],
    );
    rejects(
        "per-cent",
        &format!("{HEAD}t,triaxial,2,1.5,3\n{}", rows(6)),
        &["bad.csv:2", "axial_strain", "1.5", "not per cent"],
    );
    rejects(
        "duplicated-column",
        &format!(
            "test,kind,confining_mpa,axial_strain,deviatoric_mpa,deviatoric_mpa\n{}",
            rows(6).replace('\n', ",1\n")
        ),
        &[
            "bad.csv:1",
            "deviatoric_mpa appears twice",
            "columns 5 and 6",
        ],
    );
}

#[test]
fn a_file_of_a_million_rows_streams() {
    use std::io::Write;
    let dir = scratch("big");
    let path = dir.join("big.csv");
    {
        let mut f = std::io::BufWriter::new(std::fs::File::create(&path).unwrap());
        f.write_all(HEAD.as_bytes()).unwrap();
        for k in 0..4 {
            for i in 0..250_000u32 {
                writeln!(f, "t{k},uniaxial,0,{},{}", f64::from(i) * 1e-7, i % 1000).unwrap();
            }
        }
    }
    let m = campaign::read(&path).unwrap();
    assert_eq!(m.len(), 4);
    let Measured::Curve(t) = &m[3] else { panic!() };
    assert_eq!(t.strain.len(), 250_000);
    let _ = std::fs::remove_dir_all(&dir);
}
