//! One test per row of docs/bad-input.md: every kind of bad input tried on the flags, the
//! model TOML, the specimen file, the benchmark packing and the resource limits, and the
//! response (exit code 2 and a one-line error naming the field, the value and what is
//! accepted, before any output folder appears). Rows of the resume command are in
//! reliability.rs; the first rows of each kind in bad_input.rs. Test names start with the
//! row's id.

mod common;

use std::path::{Path, PathBuf};
use std::process::Command;

/// A fresh folder, unique per call: tests run in parallel and must not share one.
fn scratch(name: &str) -> PathBuf {
    static NEXT: std::sync::atomic::AtomicUsize = std::sync::atomic::AtomicUsize::new(0);
    let k = NEXT.fetch_add(1, std::sync::atomic::Ordering::Relaxed);
    common::scratch("bad-table", &format!("{name}-{k}"))
}

/// Runs dem-cli in `dir` with `args` and `--out result` where it applies; checks exit code 2,
/// one error line mentioning each of `mentions`, and no output folder.
fn rejects_in(dir: &Path, args: &[&str], mentions: &[&str]) {
    let mut all: Vec<&str> = args.to_vec();
    if matches!(args[0], "triaxial" | "uniaxial" | "pack" | "twhc") && !args.contains(&"--out") {
        all.extend(["--out", "result"]);
    }
    let out = Command::new(env!("CARGO_BIN_EXE_dem-cli"))
        .args(&all)
        .current_dir(dir)
        .output()
        .unwrap();
    let err = String::from_utf8_lossy(&out.stderr);
    assert_eq!(out.status.code(), Some(2), "{all:?}: {err}");
    let line = err
        .lines()
        .find(|l| l.starts_with("error"))
        .unwrap_or_else(|| panic!("{all:?}: no error line in {err}"));
    for m in mentions {
        assert!(line.contains(m), "{all:?}: {line:?} should mention {m:?}");
    }
    assert!(!dir.join("result").exists(), "{all:?}: output left behind");
}

fn rejects(args: &[&str], mentions: &[&str]) {
    let d = scratch("flags");
    rejects_in(&d, args, mentions);
}

/// A file in a fresh scratch folder; returns the folder.
fn with_file(name: &str, file: &str, bytes: &[u8]) -> PathBuf {
    let d = scratch(name);
    std::fs::write(d.join(file), bytes).unwrap();
    d
}

// ---- Flags ----

#[test]
fn f18_cycles_out_of_order_or_range() {
    let nine: Vec<String> = (1..=9).map(|k| format!("{}", 0.002 * k as f64)).collect();
    let mut many = vec!["uniaxial"];
    for c in &nine {
        many.extend(["--cycle", c.as_str()]);
    }
    for (a, m) in [
        (
            vec!["uniaxial", "--cycle", "0.01", "--cycle", "0.005"],
            vec!["--cycle", "0.005", "(0.01, 0.05)"],
        ),
        (
            vec!["uniaxial", "--cycle", "0.0005"],
            vec!["--cycle", "0.0005", "above --unload-by"],
        ),
        (
            vec!["uniaxial", "--cycle", "0.2", "--max-strain", "0.05"],
            vec!["--cycle", "0.2", "below --max-strain"],
        ),
        (
            vec!["uniaxial", "--cycle", "0.01", "--unload-by", "0.0001"],
            vec!["--unload-by", "0.0001", "3 x --output-every"],
        ),
        (many, vec!["--cycle", "9 cycles", "at most 8"]),
    ] {
        rejects(&a, &m);
    }
}

#[test]
fn f05_stress_in_pascals_instead_of_mpa() {
    rejects(
        &["triaxial", "--confining", "2000000"],
        &["--confining (MPa)", "2000000", "[0, 1000]"],
    );
}

#[test]
fn f06_nan_values() {
    for (cmd, flag) in [
        ("triaxial", "--confining"),
        ("uniaxial", "--strain-rate"),
        ("uniaxial", "--max-strain"),
        ("uniaxial", "--output-every"),
        ("uniaxial", "--rmin"),
        ("uniaxial", "--porosity"),
        ("uniaxial", "--rratio"),
        ("uniaxial", "--dt-safety"),
        ("pack", "--width"),
    ] {
        let mut a = vec![cmd, flag, "NaN"];
        if cmd == "triaxial" && flag != "--confining" {
            a.extend(["--confining", "1"]);
        }
        rejects(&a, &[flag, "NaN"]);
    }
}

#[test]
fn f07_infinite_values() {
    rejects(
        &["uniaxial", "--strain-rate", "inf"],
        &["--strain-rate", "inf"],
    );
    rejects(&["pack", "--height", "inf"], &["--height", "inf"]);
}

#[test]
fn f08_not_a_number() {
    rejects(&["triaxial", "--confining", "two"], &["--confining", "two"]);
    rejects(&["uniaxial", "--threads", "-3"], &["--threads", "-3"]);
}

#[test]
fn f09_out_of_range() {
    for (a, m) in [
        (
            vec!["uniaxial", "--threads", "0"],
            vec!["--threads", "1 to 1024"],
        ),
        (
            vec!["uniaxial", "--snapshots", "5000"],
            vec!["--snapshots", "0 to 1000"],
        ),
        (
            vec!["uniaxial", "--dt-safety", "20"],
            vec!["--dt-safety", "(0, 10]"],
        ),
        (
            vec!["uniaxial", "--dt-safety", "0"],
            vec!["--dt-safety", "(0, 10]"],
        ),
        (
            vec!["uniaxial", "--max-strain", "0.9"],
            vec!["--max-strain", "(0, 0.5]"],
        ),
        (
            vec!["uniaxial", "--output-every", "0.1"],
            vec!["--output-every", "at least 10 points"],
        ),
        (
            vec!["uniaxial", "--rratio", "20"],
            vec!["--rratio", "[1, 10]"],
        ),
        (
            vec!["uniaxial", "--strain-rate", "5000"],
            vec!["--strain-rate", "(0, 1000]"],
        ),
        (
            vec!["pack", "--porosity", "0.05"],
            vec!["--porosity", "(0.1, 0.5)"],
        ),
        (vec!["pack", "--rmin", "20"], vec!["too small for Rmax"]),
    ] {
        rejects(&a, &m);
    }
}

#[test]
fn f10_unknown_flag() {
    rejects(&["uniaxial", "--frobnicate", "3"], &["--frobnicate"]);
    rejects(&["compress"], &["compress"]);
}

#[test]
fn f11_duplicated_flag() {
    rejects(
        &["triaxial", "--confining", "1", "--confining", "2"],
        &["--confining", "multiple times"],
    );
}

#[test]
fn f17_specimen_repeated_in_a_one_specimen_command() {
    // Refused before either file is read: neither exists.
    rejects(
        &[
            "triaxial",
            "--confining",
            "2",
            "--specimen",
            "a.txt",
            "--specimen",
            "b.txt",
        ],
        &["--specimen", "given 2 times", "one file"],
    );
}

#[test]
fn f12_set_malformed() {
    for kv in ["pb_ten", "pb_ten=", "pb_ten=abc", "=3"] {
        rejects(&["uniaxial", "--set", kv], &["--set"]);
    }
    rejects(
        &["uniaxial", "--set", "pb_ten=NaN"],
        &["pb_ten", "NaN", "MPa"],
    );
    rejects(
        &["uniaxial", "--set", "pb_ten=inf"],
        &["pb_ten", "inf", "MPa"],
    );
}

#[test]
fn f13_set_duplicated_key_last_wins() {
    let m = dem_cli::model::resolve(None, None, &["pb_ten=3".into(), "pb_ten=4".into()]).unwrap();
    assert_eq!(
        m.pb_ten, 4.0,
        "the later --set overrides the earlier, like any override"
    );
}

#[test]
fn f14_out_is_a_file() {
    let d = with_file("out-file", "taken", b"x");
    rejects_in(
        &d,
        &["uniaxial", "--out", "taken"],
        &["--out", "taken", "a folder"],
    );
}

// ---- Model file ----

#[test]
fn m01_missing_model_file() {
    rejects(
        &["uniaxial", "--model", "no-such.toml"],
        &["--model no-such.toml", "cannot read"],
    );
}

#[test]
fn m02_empty_model_file_keeps_the_preset() {
    let base = dem_cli::model::Model::preset("sandstone-12").unwrap();
    assert_eq!(
        dem_cli::model::Model::from_toml("", base, "empty").unwrap(),
        base
    );
    assert_eq!(
        dem_cli::model::Model::from_toml("# comments only\n\n", base, "empty").unwrap(),
        base
    );
}

#[test]
fn m03_binary_model_file() {
    let d = with_file(
        "model-bin",
        "m.toml",
        &[0x89, b'P', b'N', b'G', 0xff, 0xfe, 0, 1],
    );
    rejects_in(
        &d,
        &["uniaxial", "--model", "m.toml"],
        &["m.toml", "not a text file"],
    );
}

#[test]
fn m04_huge_model_file() {
    let d = scratch("model-huge");
    let f = std::fs::File::create(d.join("m.toml")).unwrap();
    f.set_len(50 << 20).unwrap(); // sparse: costs no disk
    rejects_in(
        &d,
        &["uniaxial", "--model", "m.toml"],
        &["m.toml", "at most"],
    );
}

#[test]
fn m06_to_m13_bad_values_and_shapes() {
    for (text, mentions) in [
        ("pb_ten = nan\n", vec!["pb_ten", "NaN", "MPa"]),
        ("pb_ten = inf\n", vec!["pb_ten", "inf"]),
        ("fric = 100\n", vec!["fric", "100", "[0, 10]"]),
        ("emod = 1e10\n", vec!["emod", "10000000000", "MPa"]),
        (
            "emod = \"1000\"\n",
            vec!["emod = a string", "expected a number", "MPa"],
        ),
        ("pb_strength = 3\n", vec!["pb_strength", "pb_ten"]),
        ("emod = 1\nemod = 2\n", vec!["m.toml", "duplicate key"]),
        (
            "[emod]\nx = 1\n",
            vec!["emod = a table", "expected a number"],
        ),
        ("density = 0\n", vec!["density", "(0, 100000]"]),
        ("damping = -0.1\n", vec!["damping", "-0.1", "[0, 0.99]"]),
    ] {
        let d = with_file("model-values", "m.toml", text.as_bytes());
        rejects_in(&d, &["uniaxial", "--model", "m.toml"], &mentions);
    }
}

// ---- Effects (`--effect NAME=VALUE`, `[effects]` in model files) ----

/// Every run command, with what else it needs to get as far as its flags' checks.
fn run_commands() -> Vec<Vec<&'static str>> {
    vec![
        vec!["triaxial", "--confining", "2"],
        vec!["uniaxial"],
        vec!["compare", "--measured", "m.csv", "--out", "result"],
        vec!["sweep", "--param", "fric=0.3,0.5", "--out", "result"],
    ]
}

#[test]
fn e01_unknown_effect_on_every_run_command() {
    for cmd in run_commands() {
        let mut a = cmd.clone();
        a.extend(["--effect", "softner=1"]);
        rejects(
            &a,
            &[
                "unknown effect \"softner\"",
                "--effect",
                "softening",
                "rolling",
                "dilation",
                "partial_bonding",
                "strength_scatter",
            ],
        );
    }
}

#[test]
fn e02_effect_value_out_of_range() {
    for (kv, mentions) in [
        ("softening=-1", vec!["--effect softening", "-1", "[0, 20]"]),
        ("softening=25", vec!["--effect softening", "25", "[0, 20]"]),
        ("rolling=NaN", vec!["--effect rolling", "NaN", "[0, 1]"]),
        ("dilation=inf", vec!["--effect dilation", "inf", "[0, 1]"]),
        (
            "partial_bonding=1.5",
            vec!["--effect partial_bonding", "1.5", "[0, 1]"],
        ),
        (
            "strength_scatter=3",
            vec!["--effect strength_scatter", "3", "[0, 2]"],
        ),
    ] {
        for cmd in run_commands() {
            let mut a = cmd.clone();
            a.extend(["--effect", kv]);
            rejects(&a, &mentions);
        }
    }
}

#[test]
fn e03_effect_malformed() {
    rejects(
        &["uniaxial", "--effect", "softening"],
        &["--effect", "softening", "NAME=VALUE"],
    );
    rejects(
        &["uniaxial", "--effect", "=2"],
        &["--effect", "=2", "NAME=VALUE"],
    );
    rejects(
        &["uniaxial", "--effect", "softening=two"],
        &["--effect softening", "two", "a number"],
    );
}

#[test]
fn e04_effect_duplicated_last_wins() {
    let a = dem_cli::args::ModelArgs {
        effects: vec!["softening=1".into(), "softening=2".into()],
        ..Default::default()
    };
    let m = a.resolve().unwrap();
    assert_eq!(
        m.effects.get("softening"),
        Some(2.0),
        "the later --effect wins"
    );
}

#[test]
fn e05_model_file_effects_table() {
    for (text, mentions) in [
        (
            "[effects]\nsoft = 1\n",
            vec!["m.toml", "unknown effect \"soft\"", "softening"],
        ),
        (
            "[effects]\nsoftening = 30\n",
            vec!["m.toml", "[effects] softening", "30", "[0, 20]"],
        ),
        (
            "[effects]\nrolling = \"0.1\"\n",
            vec!["m.toml", "[effects] rolling = a string", "a number"],
        ),
        (
            "effects = 3\n",
            vec!["m.toml", "effects is a integer", "table"],
        ),
    ] {
        let d = with_file("model-effects", "m.toml", text.as_bytes());
        rejects_in(&d, &["uniaxial", "--model", "m.toml"], &mentions);
    }
}

#[test]
fn e06_set_of_an_effect_is_range_checked() {
    rejects(
        &["uniaxial", "--set", "softening=30"],
        &["effect softening", "30", "[0, 20]"],
    );
}

// ---- Specimen file ----

const HEADER: &str = "# dem specimen v1\nshape = rectangle\nwidth_mm = 63.5\nheight_mm = 127\nseed = 1\nrmin_mm = 1\nrratio = 1.66\nporosity = 0.16\nemod_mpa = 1000\n";

fn specimen_rejected(name: &str, bytes: &[u8], mentions: &[&str]) {
    let d = with_file(name, "s.txt", bytes);
    rejects_in(&d, &["uniaxial", "--specimen", "s.txt"], mentions);
}

#[test]
fn s02_empty_specimen_file() {
    specimen_rejected("spec-empty", b"", &["s.txt:1", "not a dem specimen file"]);
}

#[test]
fn s03_binary_specimen_file() {
    specimen_rejected(
        "spec-bin",
        &[0u8, 159, 146, 150, 1, 2, 3],
        &["s.txt", "not a text file"],
    );
}

#[test]
fn s04_huge_specimen_file() {
    let d = scratch("spec-huge");
    let f = std::fs::File::create(d.join("s.txt")).unwrap();
    f.set_len(500_000_000).unwrap(); // sparse
    rejects_in(
        &d,
        &["uniaxial", "--specimen", "s.txt"],
        &["s.txt", "larger than any specimen"],
    );
}

#[test]
fn s05_more_disks_than_the_capacity() {
    let t = format!("{HEADER}disks = 3000000\nx_mm y_mm r_mm\n1 1 1\n");
    specimen_rejected(
        "spec-many",
        t.as_bytes(),
        &["disks = 3000000", "(0, 2000000]"],
    );
}

#[test]
fn s07_to_s13_bad_values() {
    for (body, mentions) in [
        (
            "disks = 1\nx_mm y_mm r_mm\nNaN 1 1\n",
            vec!["s.txt:12", "x_mm", "finite"],
        ),
        (
            "disks = 1\nx_mm y_mm r_mm\n1 inf 1\n",
            vec!["s.txt:12", "y_mm", "finite"],
        ),
        (
            "disks = 1\nx_mm y_mm r_mm\n1 1 -1\n",
            vec!["s.txt:12", "r_mm = -1", "> 0"],
        ),
        (
            "disks = 1\nx_mm y_mm r_mm\n1 1 0\n",
            vec!["s.txt:12", "r_mm = 0", "> 0"],
        ),
        // Metres where mm were due: radii a thousand times too small.
        (
            "disks = 1\nx_mm y_mm r_mm\n0.01 0.02 0.001\n",
            vec!["r_mm = 0.001", "in mm"],
        ),
        // A disk outside the outline.
        (
            "disks = 1\nx_mm y_mm r_mm\n500 20 1\n",
            vec!["(500, 20)", "outside", "outline"],
        ),
        (
            "disks = 3\nx_mm y_mm r_mm\n1 1 1\n",
            vec!["disks = 3", "holds 1"],
        ),
        (
            "disks = 1\nx_mm y_mm r_mm\n1 1 1\n2 2 1\n",
            vec!["more disks"],
        ),
        ("disks = 1.5\nx_mm y_mm r_mm\n1 1 1\n", vec!["whole number"]),
        (
            "disks = 1\nx_mm y_mm r_mm\n1 1\n",
            vec!["expected 3 numbers"],
        ),
        (
            "disks = 1\nx_mm y_mm r_mm\n1 1 1 1\n",
            vec!["expected 3 numbers"],
        ),
        ("disks = 1\n1 1 1\n", vec!["key = value"]),
        ("disks = 1\n", vec!["x_mm y_mm r_mm"]),
    ] {
        specimen_rejected(
            "spec-values",
            format!("{HEADER}{body}").as_bytes(),
            &mentions,
        );
    }
}

#[test]
fn s09_header_out_of_range_missing_duplicated() {
    let good = "disks = 1\nx_mm y_mm r_mm\n1 1 1\n";
    for (from, to, mentions) in [
        (
            "porosity = 0.16",
            "porosity = 1.5",
            vec!["porosity = 1.5", "(-1, 1]"],
        ),
        (
            "width_mm = 63.5",
            "width_mm = -63.5",
            vec!["width_mm = -63.5", "(0, 100000]"],
        ),
        ("rmin_mm = 1", "rmin_mm = NaN", vec!["rmin_mm = NaN"]),
        (
            "rmin_mm = 1",
            "rmin_mm = 1\nrmin_mm = 1",
            vec!["duplicated key", "rmin_mm"],
        ),
        ("emod_mpa = 1000\n", "", vec!["missing key emod_mpa"]),
        (
            "shape = rectangle",
            "shape = hexagon",
            vec!["hexagon", "rectangle, annulus"],
        ),
    ] {
        let text = format!("{HEADER}{good}").replacen(from, to, 1);
        specimen_rejected("spec-header", text.as_bytes(), &mentions);
    }
}

#[test]
fn s14_annulus_for_a_compression_test() {
    let t = "# dem specimen v1\nshape = annulus\nouter_mm = 100\ninner_mm = 20\nseed = 1\nrmin_mm = 1\nrratio = 1.66\nporosity = 0.16\nemod_mpa = 1000\ndisks = 1\nx_mm y_mm r_mm\n30 0 1\n";
    specimen_rejected(
        "spec-annulus",
        t.as_bytes(),
        &["rectangular specimen", "annulus"],
    );
}

// ---- Benchmark packing ----

fn packing_rejected(name: &str, bytes: Option<&[u8]>, mentions: &[&str]) {
    let d = scratch(name);
    if let Some(b) = bytes {
        std::fs::write(d.join("p.txt"), b).unwrap();
    }
    rejects_in(
        &d,
        &["bench", "--packing", "p.txt", "--steps", "1"],
        mentions,
    );
}

#[test]
fn p01_to_p06_bad_packings() {
    packing_rejected("pack-missing", None, &["--packing", "p.txt", "readable"]);
    packing_rejected("pack-empty", Some(b""), &["no disks"]);
    packing_rejected("pack-comments", Some(b"# nothing\n\n"), &["no disks"]);
    packing_rejected(
        "pack-bin",
        Some(&[0xff, 0xfe, 0, 0x80]),
        &["--packing", "readable"],
    );
    packing_rejected(
        "pack-nan",
        Some(b"0.01 0.01 NaN\n"),
        &["field r", "finite number"],
    );
    packing_rejected(
        "pack-neg",
        Some(b"0.01 0.01 -0.001\n"),
        &["radius r", "r > 0"],
    );
    // Millimetres where metres were due: the centre lies far outside the 63.5 mm box.
    packing_rejected(
        "pack-mm",
        Some(b"10 20 0.5\n"),
        &["centre x", "inside the box"],
    );
    packing_rejected("pack-fields", Some(b"0.01 0.01\n"), &["2 fields", "x y r"]);
}

/// P07: a file too big to be a packing is refused by its size before it is read (a sparse
/// file, so the test writes nothing), and a packing of one disk more than the capacity is
/// refused at that disk.
#[test]
fn p07_a_huge_packing_or_one_disk_too_many() {
    let d = scratch("pack-huge");
    let cap = dem_cli::specimen::MAX_DISKS;
    let f = std::fs::File::create(d.join("p.txt")).unwrap();
    f.set_len(80 * cap as u64 + 1).unwrap();
    drop(f);
    rejects_in(
        &d,
        &["bench", "--packing", "p.txt", "--steps", "1"],
        &["--packing", "bytes", "a file of at most"],
    );
    let line = "0.01 0.01 0.0001\n";
    let text = line.repeat(cap + 1);
    let e = dem_cli::bench::parse_packing(&text, "big")
        .unwrap_err()
        .to_string();
    assert!(
        e.contains("one disk too many") && e.contains(&cap.to_string()),
        "{e}"
    );
    assert!(dem_cli::bench::parse_packing(&line.repeat(3), "small").is_ok());
}

// ---- Resource limits ----

#[test]
fn c01_a_specimen_beyond_the_capacity_is_refused_before_packing() {
    let d = scratch("capacity");
    let start = std::time::Instant::now();
    rejects_in(
        &d,
        &["uniaxial", "--rmin", "0.001"],
        &["would need", "disks", "2000000"],
    );
    // Refused up front, not after a genesis of a billion disks.
    assert!(start.elapsed().as_secs() < 10);
}

#[test]
fn c02_a_world_beyond_the_memory_is_refused_with_what_it_needs() {
    use dem_cli::lab::{check_memory, world_bytes};
    let n = 1_000_000;
    let need = world_bytes::<f64, ()>(n);
    // At least every disk and its contacts' share, whatever the layout.
    assert!(need >= (n * std::mem::size_of::<dem_core::body::Disk<f64>>()) as u64);
    assert!(world_bytes::<f32, ()>(n) < need);
    let e = check_memory(n, need, Some(need / 2))
        .unwrap_err()
        .to_string();
    assert!(
        e.contains("1000000 disks") && e.contains("GiB") && e.contains("--rmin"),
        "{e}"
    );
    assert!(check_memory(n, need, Some(need)).is_ok());
    assert!(
        check_memory(n, need, None).is_ok(),
        "unknown memory: no refusal"
    );
}

// ---- TWHC (`twhc`) ----

#[test]
fn t01_borehole_not_smaller_than_the_specimen() {
    rejects(
        &["twhc", "--borehole", "70"],
        &["--borehole (mm)", "70", "below --outer"],
    );
    rejects(
        &["twhc", "--borehole", "63.5"],
        &["--borehole (mm)", "63.5"],
    );
    rejects(
        &["twhc", "--geometry", "plate", "--borehole", "64"],
        &["--borehole (mm)", "64", "smaller side"],
    );
}

#[test]
fn t02_negative_or_non_finite_pressure_rate_hold() {
    rejects(
        &["twhc", "--pressure-max", "-5"],
        &["--pressure-max (MPa)", "-5"],
    );
    rejects(
        &["twhc", "--pressure-rate", "-1"],
        &["--pressure-rate (MPa/s)", "-1"],
    );
    rejects(
        &["twhc", "--pressure-rate", "NaN"],
        &["--pressure-rate (MPa/s)", "NaN"],
    );
    rejects(&["twhc", "--hold", "-2"], &["--hold (MPa)", "-2"]);
    rejects(&["twhc", "--hold-time", "0"], &["--hold-time (s)", "0"]);
    rejects(
        &["twhc", "--geometry", "plate", "--confining", "-1"],
        &["--confining (MPa)", "-1"],
    );
}

#[test]
fn t03_hold_above_the_maximum_or_too_few_points() {
    rejects(
        &["twhc", "--hold", "80"],
        &["--hold (MPa)", "80", "--pressure-max"],
    );
    rejects(
        &["twhc", "--output-every", "20"],
        &["--output-every (MPa)", "at least 10 points"],
    );
}

#[test]
fn t04_a_hole_smaller_than_4_mean_disk_diameters() {
    // At rmin 1 mm and rratio 1.66 the mean disk diameter is 2.66 mm: 10.64 mm at least,
    // refused before genesis.
    rejects(
        &["twhc", "--borehole", "8", "--rmin", "1"],
        &["--borehole (mm)", "8", "4 mean disk diameters", "10.640"],
    );
    // An annulus file whose hole is too small for its disks: refused once read.
    let d = with_file(
        "annulus",
        "a.txt",
        b"# dem specimen v1\nshape = annulus\nouter_mm = 63.5\ninner_mm = 8\nseed = 1\nrmin_mm = 1\nrratio = 1.66\nporosity = 0.16\nemod_mpa = 1000\ndisks = 1\nx_mm y_mm r_mm\n20 0 1.2\n",
    );
    rejects_in(
        &d,
        &["twhc", "--specimen", "a.txt"],
        &["--borehole (mm)", "8", "4 mean disk diameters"],
    );
}

#[test]
fn t05_flags_of_the_other_geometry() {
    rejects(
        &["twhc", "--confining", "2"],
        &["--confining", "--geometry plate"],
    );
    rejects(
        &["twhc", "--strain-rate", "0.1"],
        &["--strain-rate", "--geometry plate"],
    );
    rejects(
        &["twhc", "--geometry", "plate", "--hold", "5"],
        &["--hold", "annulus"],
    );
    rejects(&["twhc", "--geometry", "disk"], &["disk"]);
    // Flags the chosen geometry would ignore are refused too.
    rejects(&["twhc", "--width", "80"], &["--width", "--geometry plate"]);
    rejects(
        &["twhc", "--geometry", "plate", "--outer", "70"],
        &["--outer", "annulus only"],
    );
    rejects(
        &["twhc", "--geometry", "plate", "--pressure-rate", "5"],
        &["--pressure-rate", "annulus only"],
    );
    // Typed at its default value, a flag of the other geometry is still one it would ignore.
    rejects(
        &["twhc", "--geometry", "plate", "--outer", "63.5"],
        &["--outer", "annulus only"],
    );
    rejects(
        &["twhc", "--height", "127"],
        &["--height", "--geometry plate"],
    );
}
