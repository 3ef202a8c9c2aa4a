//! Every flag that a command's `--help` shows is accepted and changes the command's output,
//! apart from a named list of exemptions, each with its reason, for pack, triaxial, twhc,
//! compare, calibrate, diagnose, sweep and bench; and `uniaxial --help` shows exactly
//! triaxial's flags but `--confining` (one flag struct, so triaxial's runs cover it). A flag's
//! effect is judged on the output files (their paths and bytes, subfolders included) and
//! stdout, with what records the run rather than results left out: the records of the flags
//! themselves (summary.json's `settings`, the other records' `flags`: every flag given is
//! recorded there, so it would always differ), `wall_seconds`, `dem_version` and `threads`
//! wherever they sit (report.html's settings too), the bench's timings and memory, and the
//! time and thread count in stdout. `--threads` is checked to change nothing.
//!
//! Runs are coarse (Rmin 2 mm, about 300 disks; 0.3 % of axial strain at 1 /s, an annulus
//! ramped to 10 MPa at 200 MPa/s) with the smallest budgets (calibrate: one knob, knobs + 2
//! evaluations; diagnose stopped after the start or the baseline, a full diagnosis only for
//! the flags that act after it, on one candidate without a next test), on campaigns the model
//! made itself. A diagnose flag that acts only through the next test's search (a full
//! diagnosis and some ten model runs per grid test) is exempt, naming the test that covers it.

mod common;

use common::{bin, coarse_specimen, scratch};
use std::collections::BTreeMap;
use std::path::{Path, PathBuf};

/// A command line as (flag, value) pairs, so that a variant can replace or drop a flag.
type Line = Vec<(String, Option<String>)>;

fn line(pairs: &[(&str, Option<&str>)]) -> Line {
    pairs
        .iter()
        .map(|(f, v)| (f.to_string(), v.map(str::to_string)))
        .collect()
}

/// `base` with `changes` applied: `(flag, Some(value))` or `(flag, None)` for a switch sets
/// it (replacing the flag's earlier value), `("-flag", _)` removes `flag`, `("+flag", v)`
/// gives it once more (a repeatable flag).
fn with(base: &Line, changes: &[(&str, Option<&str>)]) -> Line {
    let mut l = base.clone();
    for (f, v) in changes {
        if let Some(gone) = f.strip_prefix("-").filter(|g| g.starts_with("--")) {
            l.retain(|(g, _)| g != gone);
            continue;
        }
        if let Some(again) = f.strip_prefix("+") {
            l.push((again.to_string(), v.map(str::to_string)));
            continue;
        }
        let v = v.map(str::to_string);
        match l.iter_mut().find(|(g, _)| g == f) {
            Some(slot) => slot.1 = v,
            None => l.push((f.to_string(), v)),
        }
    }
    l
}

/// The flags a command's `--help` shows (long names).
fn help_flags(command: &str) -> Vec<String> {
    let out = bin().args([command, "--help"]).output().unwrap();
    let text = String::from_utf8(out.stdout).unwrap();
    let mut flags: Vec<String> = text
        .lines()
        .filter_map(|l| {
            let l = l.trim_start();
            let l = l
                .strip_prefix("-h, ")
                .or(l.strip_prefix("-q, "))
                .unwrap_or(l);
            l.starts_with("--")
                .then(|| l.split([' ', ',', '=']).next().unwrap().to_string())
        })
        .collect();
    flags.sort();
    flags.dedup();
    flags
}

/// What a run produced: its files (without their records of the run) and stdout with times
/// blanked.
#[derive(PartialEq, Debug)]
struct Produced {
    files: BTreeMap<String, Vec<u8>>,
    stdout: String,
}

/// Where a command writes.
#[derive(Clone, Copy)]
enum Out {
    /// `--out o` (a folder).
    Folder,
    /// `--out o/specimen.txt` (pack).
    File,
    /// Stdout only, no `--out` (bench).
    Stdout,
}

/// Keys that record the run rather than its results, removed at any depth of a JSON file or
/// of JSON on stdout: the flags' records, times, versions, thread counts, the bench's speed.
const RECORD_KEYS: [&str; 6] = [
    "flags",
    "wall_seconds",
    "dem_version",
    "threads",
    "particle_steps_per_second",
    "peak_memory_mb",
];

fn strip(v: &mut serde_json::Value) {
    match v {
        serde_json::Value::Object(m) => {
            for k in RECORD_KEYS {
                m.remove(k);
            }
            m.values_mut().for_each(strip);
        }
        serde_json::Value::Array(a) => a.iter_mut().for_each(strip),
        _ => {}
    }
}

/// A file's bytes without its records of the run.
fn normalised(name: &str, bytes: Vec<u8>) -> Vec<u8> {
    if name.ends_with(".json") {
        let mut v: serde_json::Value = serde_json::from_slice(&bytes).unwrap();
        if name.ends_with("summary.json") {
            v.as_object_mut().unwrap().remove("settings");
        }
        strip(&mut v);
        return v.to_string().into_bytes();
    }
    if name.ends_with(".html") {
        // The report's settings block, escaped: one key a line.
        let text = String::from_utf8(bytes).unwrap();
        let kept: Vec<&str> = text
            .lines()
            .filter(|l| {
                !RECORD_KEYS
                    .iter()
                    .any(|k| l.contains(&format!("&quot;{k}&quot;")))
            })
            .collect();
        return kept.join("\n").into_bytes();
    }
    bytes
}

/// Every file under `dir` by relative path, normalised.
fn collect(dir: &Path, prefix: &str, files: &mut BTreeMap<String, Vec<u8>>) {
    for e in std::fs::read_dir(dir).unwrap() {
        let e = e.unwrap();
        let name = format!("{prefix}{}", e.file_name().to_string_lossy());
        if e.path().is_dir() {
            collect(&e.path(), &format!("{name}/"), files);
        } else {
            let bytes = normalised(&name, std::fs::read(e.path()).unwrap());
            files.insert(name, bytes);
        }
    }
}

/// Stdout with times, thread counts and the bench's timings blanked (JSON on stdout stripped
/// as the files are).
fn normalised_stdout(text: &str) -> String {
    if let Ok(mut v) = serde_json::from_str::<serde_json::Value>(text) {
        // summary.json's settings are its flags (`rmin` always among them); report.json's
        // and sweep.json's settings describe the runs and stay.
        if v.get("settings").is_some_and(|s| s.get("rmin").is_some()) {
            v.as_object_mut().unwrap().remove("settings");
        }
        strip(&mut v);
        return v.to_string();
    }
    let text: String = text
        .lines()
        .filter(|l| {
            let first = l.split_whitespace().next().unwrap_or("");
            !RECORD_KEYS.contains(&first)
        })
        .collect::<Vec<_>>()
        .join("\n");
    // A sentinel last, so that the windows reach the last word.
    text.split_whitespace()
        .chain([""])
        .collect::<Vec<_>>()
        .windows(2)
        .map(|w| {
            let timed = matches!(w[1], "s" | "s:" | "s,") && w[0].parse::<f64>().is_ok();
            if timed {
                "T"
            } else if w[1].starts_with("thread(s)") {
                "N"
            } else {
                w[0]
            }
        })
        .collect::<Vec<_>>()
        .join(" ")
}

fn produce(command: &str, l: &Line, folder: &Path, out: Out) -> Produced {
    let _ = std::fs::remove_dir_all(folder);
    std::fs::create_dir_all(folder).unwrap();
    let mut args: Vec<String> = vec!["-q".into(), command.into()];
    for (f, v) in l {
        args.push(f.clone());
        args.extend(v.clone());
    }
    match out {
        Out::Folder => args.extend(["--out".into(), "o".into()]),
        Out::File => {
            std::fs::create_dir_all(folder.join("o")).unwrap();
            args.extend(["--out".into(), "o/specimen.txt".into()]);
        }
        Out::Stdout => {}
    }
    let o = bin().args(&args).current_dir(folder).output().unwrap();
    assert!(
        o.status.success(),
        "{args:?}: {}",
        String::from_utf8_lossy(&o.stderr)
    );
    let mut files = BTreeMap::new();
    if !matches!(out, Out::Stdout) {
        collect(&folder.join("o"), "", &mut files);
    }
    let stdout = normalised_stdout(&String::from_utf8_lossy(&o.stdout));
    Produced { files, stdout }
}

/// One flag's check: the reference line, and the changes that make the variant.
#[derive(Clone)]
struct Variant<'a> {
    flag: &'a str,
    /// Changes to the base for both runs (a flag that only matters without another).
    both: Vec<(&'a str, Option<&'a str>)>,
    /// Changes for the variant only.
    variant: Vec<(&'a str, Option<&'a str>)>,
}

fn v<'a>(
    flag: &'a str,
    both: &[(&'a str, Option<&'a str>)],
    variant: &[(&'a str, Option<&'a str>)],
) -> Variant<'a> {
    Variant {
        flag,
        both: both.to_vec(),
        variant: variant.to_vec(),
    }
}

/// The output of line `l`, run once per distinct line.
fn cached<'c>(
    cache: &'c mut BTreeMap<String, Produced>,
    command: &str,
    l: &Line,
    folder: &Path,
    out: Out,
) -> &'c Produced {
    cache
        .entry(format!("{l:?}"))
        .or_insert_with(|| produce(command, l, folder, out))
}

/// Checks that every flag of `command`'s help is exempt or has a variant, that each variant
/// changes the output and that `--threads 2` does not.
fn every_flag_changes_the_output(
    command: &str,
    base: &Line,
    variants: &[Variant],
    exempt: &[(&str, &str)],
    out: Out,
    dir: &Path,
) {
    let shown = help_flags(command);
    for f in &shown {
        let covered = variants.iter().any(|v| v.flag == f) || exempt.iter().any(|e| e.0 == f);
        assert!(
            covered,
            "{command} --help shows {f}, which this test neither varies nor exempts: add it"
        );
    }
    for (f, why) in exempt {
        assert!(
            shown.iter().any(|s| s == f),
            "exempt {f} ({why}) is not in {command} --help"
        );
    }
    let mut cache: BTreeMap<String, Produced> = BTreeMap::new();
    for (k, var) in variants.iter().enumerate() {
        assert!(
            shown.iter().any(|s| s == var.flag),
            "{} not in {command} --help",
            var.flag
        );
        let reference = with(base, &var.both);
        let variant = with(&reference, &var.variant);
        let folder = dir.join(format!("ref-{k}"));
        let a = format!(
            "{:?}",
            cached(&mut cache, command, &reference, &folder, out)
        );
        let folder = dir.join(format!("var-{k}"));
        let b = format!("{:?}", cached(&mut cache, command, &variant, &folder, out));
        assert!(
            a != b,
            "{command} {}: {:?} gives the same output as {:?}",
            var.flag,
            var.variant,
            reference
        );
    }
    // The one flag that must change nothing.
    let a = format!(
        "{:?}",
        cached(&mut cache, command, base, &dir.join("threads-1"), out)
    );
    let two = with(base, &[("--threads", Some("2"))]);
    let b = format!(
        "{:?}",
        cached(&mut cache, command, &two, &dir.join("threads-2"), out)
    );
    assert!(
        a == b,
        "{command}: --threads 2 changed the output:\n{a}\n{b}"
    );
}

/// A model file setting one parameter, in a fresh folder.
fn model_file(dir: &Path) -> PathBuf {
    let p = dir.join("stiff.toml");
    std::fs::write(&p, "emod = 2000.0\npb_emod = 2000.0\n").unwrap();
    p
}

#[test]
fn every_pack_flag_is_accepted_and_changes_the_specimen() {
    let dir = scratch("help-flags", "pack");
    let model = model_file(&dir);
    let model = model.to_string_lossy().into_owned();
    let model = model.as_str();
    let base = line(&[("--rmin", Some("2.0")), ("--threads", Some("1"))]);
    let variants = [
        v("--material", &[], &[("--material", Some("sandstone-14"))]),
        v("--model", &[], &[("--model", Some(model))]),
        v("--set", &[], &[("--set", Some("emod=1500"))]),
        v("--seed", &[], &[("--seed", Some("2"))]),
        v("--rmin", &[], &[("--rmin", Some("2.2"))]),
        v("--rratio", &[], &[("--rratio", Some("1.5"))]),
        v("--width", &[], &[("--width", Some("60"))]),
        v("--height", &[], &[("--height", Some("120"))]),
        v("--porosity", &[], &[("--porosity", Some("0.18"))]),
    ];
    let exempt = [
        ("--out", "where the specimen is written, not what it is"),
        ("--quiet", "silences progress on stderr only"),
        ("--help", "prints the help"),
        (
            "--threads",
            "must not change the specimen (checked to change nothing)",
        ),
    ];
    every_flag_changes_the_output("pack", &base, &variants, &exempt, Out::File, &dir);
}

#[test]
fn every_triaxial_flag_is_accepted_and_changes_the_output() {
    let dir = scratch("help-flags", "triaxial");
    let spec = coarse_specimen("help-flags-triaxial", "1");
    let other = coarse_specimen("help-flags-triaxial-other", "2");
    let (spec, other, model) = (leak(&spec), leak(&other), leak(&model_file(&dir)));
    // A kept state of the base test, for --from-state's acceptance.
    let base = line(&[
        ("--confining", Some("2")),
        ("--specimen", Some(spec)),
        ("--strain-rate", Some("1.0")),
        ("--max-strain", Some("0.003")),
        ("--threads", Some("1")),
    ]);
    let packed: &[(&str, Option<&str>)] = &[("---specimen", None), ("--rmin", Some("2.0"))];
    let variants = [
        v("--confining", &[], &[("--confining", Some("3"))]),
        v("--strain-rate", &[], &[("--strain-rate", Some("0.8"))]),
        v(
            "--loading",
            &[("---strain-rate", None), ("--loading", Some("fixed"))],
            &[("--loading", Some("adaptive"))],
        ),
        v("--max-strain", &[], &[("--max-strain", Some("0.004"))]),
        v("--output-every", &[], &[("--output-every", Some("0.0002"))]),
        v("--snapshots", &[], &[("--snapshots", Some("2"))]),
        v("--cycle", &[], &[("--cycle", Some("0.0015"))]),
        v(
            "--unload-by",
            &[("--cycle", Some("0.002"))],
            &[("--unload-by", Some("0.0005"))],
        ),
        v(
            "--stop-at-peak",
            &[("--max-strain", Some("0.03"))],
            &[("--stop-at-peak", None)],
        ),
        v("--keep-state", &[], &[("--keep-state", None)]),
        v("--dt-safety", &[], &[("--dt-safety", Some("0.6"))]),
    ];
    let mut variants = variants.to_vec();
    variants.extend(model_run_variants(model, other, packed));
    // 0.3 % of strain breaks few bonds: an override and an effect that act before.
    replace(
        &mut variants,
        v("--set", &[], &[("--set", Some("pb_emod=1500"))]),
    );
    replace(
        &mut variants,
        v("--effect", &[], &[("--effect", Some("rolling=0.2"))]),
    );
    let exempt = [
        ("--out", "where the outputs go, not what they are"),
        ("--quiet", "silences progress on stderr only"),
        ("--help", "prints the help"),
        ("--threads", "must not change the output (checked to change nothing)"),
        (
            "--checkpoint-every",
            "checkpoints only; a resumed run writes the bytes of one never stopped (reliability.rs)",
        ),
        (
            "--from-state",
            "must give the bytes of the same test from scratch (kept_state.rs checks it, and its refusals)",
        ),
    ];
    every_flag_changes_the_output("triaxial", &base, &variants, &exempt, Out::Folder, &dir);
}

#[test]
fn uniaxial_shows_the_flags_of_triaxial_but_the_confining_stress() {
    let mut tri = help_flags("triaxial");
    tri.retain(|f| f != "--confining");
    assert_eq!(help_flags("uniaxial"), tri);
}

/// A path as the `&'static str` the command lines hold.
fn leak(p: &Path) -> &'static str {
    Box::leak(p.to_string_lossy().into_owned().into_boxed_str())
}

/// A file holding `text`, in `dir`.
fn file(dir: &Path, name: &str, text: &str) -> &'static str {
    let p = dir.join(name);
    std::fs::write(&p, text).unwrap();
    leak(&p)
}

#[test]
fn every_twhc_flag_is_accepted_and_changes_the_output() {
    let dir = scratch("help-flags", "twhc");
    // The annulus the base runs on, packed once (100 mm across a 24 mm hole: four disk
    // diameters across the hole at Rmin 2 mm), another seed's, and a block for the plate.
    // An annulus file has its own diameters (twhc refuses --outer and --borehole beside one),
    // so they are flags of the packing runs only.
    let shape = ["--outer", "100", "--borehole", "24"];
    let ramp = [
        "--pressure-rate",
        "200",
        "--pressure-max",
        "10",
        "--output-every",
        "0.5",
        "--threads",
        "1",
    ];
    let annulus = |seed: &str| {
        let out = dir.join(format!("annulus-{seed}"));
        common::ok(
            bin()
                .args(["-q", "twhc", "--rmin", "2.0", "--seed", seed])
                .args(shape)
                .args(ramp)
                .arg("--out")
                .arg(&out)
                .output()
                .unwrap(),
            "twhc",
        );
        leak(&out.join("specimen.txt"))
    };
    let (spec, other) = (annulus("1"), annulus("2"));
    let block = leak(&coarse_specimen("help-flags-twhc", "1"));
    let model = leak(&model_file(&dir));
    let mut base = line(&[("--specimen", Some(spec))]);
    for p in ramp.chunks(2) {
        base.push((p[0].to_string(), Some(p[1].to_string())));
    }
    let packed: &[(&str, Option<&str>)] = &[
        ("---specimen", None),
        ("--rmin", Some("2.0")),
        ("--outer", Some("100")),
        ("--borehole", Some("24")),
    ];
    // The plate takes none of the annulus's pressure flags (refused, not ignored).
    let plate: &[(&str, Option<&str>)] = &[
        ("--geometry", Some("plate")),
        ("--specimen", Some(block)),
        ("--strain-rate", Some("1.0")),
        ("--max-strain", Some("0.003")),
        ("--borehole", Some("24")),
        ("---pressure-rate", None),
        ("---pressure-max", None),
    ];
    let packed_plate: Vec<(&str, Option<&str>)> = plate[..1]
        .iter()
        .chain(&plate[2..])
        .chain(&packed[..2])
        .copied()
        .collect();
    let hold: &[(&str, Option<&str>)] = &[("--hold-time", Some("0.01"))];
    let variants = [
        v("--geometry", &[], plate),
        v("--outer", packed, &[("--outer", Some("90"))]),
        v("--borehole", packed, &[("--borehole", Some("26"))]),
        v("--pressure-rate", &[], &[("--pressure-rate", Some("150"))]),
        v("--pressure-max", &[], &[("--pressure-max", Some("8"))]),
        v("--hold", hold, &[("--hold", Some("5"))]),
        v(
            "--hold-time",
            &[("--hold", Some("5")), ("--hold-time", Some("0.01"))],
            &[("--hold-time", Some("0.005"))],
        ),
        v("--output-every", &[], &[("--output-every", Some("0.25"))]),
        v("--confining", plate, &[("--confining", Some("2"))]),
        v("--strain-rate", plate, &[("--strain-rate", Some("0.8"))]),
        v("--max-strain", plate, &[("--max-strain", Some("0.004"))]),
        v("--dt-safety", &[], &[("--dt-safety", Some("0.6"))]),
    ];
    let mut variants = variants.to_vec();
    variants.extend(model_run_variants(model, other, packed));
    // Four disk diameters across the 24 mm hole need Rmin 2 mm or finer.
    replace(
        &mut variants,
        v("--rmin", packed, &[("--rmin", Some("1.9"))]),
    );
    // The annulus's packing is --outer square: the sides are the plate's.
    replace(
        &mut variants,
        v("--width", &packed_plate, &[("--width", Some("60"))]),
    );
    replace(
        &mut variants,
        v("--height", &packed_plate, &[("--height", Some("120"))]),
    );
    let exempt = [
        ("--out", "where the outputs go, not what they are"),
        ("--quiet", "silences progress on stderr only"),
        ("--help", "prints the help"),
        ("--threads", "must not change the output (checked to change nothing)"),
        (
            "--checkpoint-every",
            "checkpoints only; a resumed run writes the bytes of one never stopped (reliability.rs)",
        ),
    ];
    every_flag_changes_the_output("twhc", &base, &variants, &exempt, Out::Folder, &dir);
}

/// The flags of the output, the model and the specimen that every command running a model
/// shows (compare, calibrate, diagnose and sweep flatten them as `ModelRunArgs`; triaxial and
/// twhc have them too), each varied; `packed` drops the specimen file for the packing flags.
fn model_run_variants<'a>(
    model: &'a str,
    other: &'a str,
    packed: &'a [(&'a str, Option<&'a str>)],
) -> Vec<Variant<'a>> {
    vec![
        v("--json", &[], &[("--json", None)]),
        v("--material", &[], &[("--material", Some("sandstone-14"))]),
        v("--model", &[], &[("--model", Some(model))]),
        v("--set", &[], &[("--set", Some("pb_ten=3"))]),
        v("--effect", &[], &[("--effect", Some("softening=2"))]),
        v("--seed", packed, &[("--seed", Some("2"))]),
        v("--precision", &[], &[("--precision", Some("f32"))]),
        v("--specimen", &[], &[("--specimen", Some(other))]),
        v("--rmin", packed, &[("--rmin", Some("2.2"))]),
        v("--rratio", packed, &[("--rratio", Some("1.5"))]),
        v("--width", packed, &[("--width", Some("60"))]),
        v("--height", packed, &[("--height", Some("120"))]),
        v("--porosity", packed, &[("--porosity", Some("0.18"))]),
    ]
}

/// `variants` with `new` in place of the variant of the same flag.
fn replace<'a>(variants: &mut [Variant<'a>], new: Variant<'a>) {
    let slot = variants.iter_mut().find(|x| x.flag == new.flag).unwrap();
    *slot = new;
}

/// The exemptions every command running a model shares.
const MODEL_RUN_EXEMPT: [(&str, &str); 4] = [
    ("--out", "where the outputs go, not what they are"),
    ("--quiet", "silences progress on stderr only"),
    ("--help", "prints the help"),
    (
        "--threads",
        "must not change the output (checked to change nothing)",
    ),
];

/// The specimen files and the campaign the comparisons run on: the coarse specimen, another
/// seed's, a campaign of the model's own uniaxial and 2 MPa curves to 0.3 % (pre-peak), a
/// one-curve campaign, and a table of scalar properties.
struct Inputs {
    spec: &'static str,
    other: &'static str,
    model: &'static str,
    campaign: &'static str,
    one_curve: &'static str,
    table: &'static str,
}

fn inputs(suite: &str, dir: &Path) -> Inputs {
    let spec = coarse_specimen(&format!("help-flags-{suite}"), "1");
    let other = coarse_specimen(&format!("help-flags-{suite}-other"), "2");
    let campaign = common::own_campaign(dir, &spec, &[("0", "0.003"), ("2", "0.003")]);
    let text = std::fs::read_to_string(&campaign).unwrap();
    let one: String = text
        .lines()
        .filter(|l| !l.starts_with("triaxial-2MPa"))
        .map(|l| format!("{l}\n"))
        .collect();
    Inputs {
        spec: leak(&spec),
        other: leak(&other),
        model: leak(&model_file(dir)),
        campaign: leak(&campaign),
        one_curve: file(dir, "one.csv", &one),
        table: file(
            dir,
            "table.csv",
            "test,kind,confining_mpa,property,value\nucs,uniaxial,0,ucs_mpa,3.5\nucs,uniaxial,0,youngs_modulus_mpa,900\n",
        ),
    }
}

/// The campaign's flags that compare and calibrate share, each varied: another file, one
/// test, the runs' rate and spacing, the scalar runs' reach (on the table), the replicas
/// (packed).
fn campaign_variants<'a>(i: &Inputs, packed: &'a [(&'a str, Option<&'a str>)]) -> Vec<Variant<'a>> {
    let scalar = [
        ("--measured", Some(i.table)),
        ("--max-strain", Some("0.003")),
    ];
    vec![
        v("--measured", &[], &[("--measured", Some(i.one_curve))]),
        v("--test", &[], &[("--test", Some("uniaxial"))]),
        v("--strain-rate", &[], &[("--strain-rate", Some("0.8"))]),
        v("--output-every", &[], &[("--output-every", Some("0.0002"))]),
        v("--max-strain", &scalar, &[("--max-strain", Some("0.004"))]),
        v("--replicas", packed, &[("--replicas", Some("2"))]),
    ]
}

#[test]
fn every_compare_flag_is_accepted_and_changes_the_output() {
    let dir = scratch("help-flags", "compare");
    let i = inputs("compare", &dir);
    let base = line(&[
        ("--measured", Some(i.campaign)),
        ("--specimen", Some(i.spec)),
        ("--strain-rate", Some("1.0")),
        ("--threads", Some("1")),
    ]);
    let packed: &[(&str, Option<&str>)] = &[("---specimen", None), ("--rmin", Some("2.0"))];
    let mut variants = campaign_variants(&i, packed);
    variants.extend(model_run_variants(i.model, i.other, packed));
    every_flag_changes_the_output(
        "compare",
        &base,
        &variants,
        &MODEL_RUN_EXEMPT,
        Out::Folder,
        &dir,
    );
}

#[test]
fn every_calibrate_flag_is_accepted_and_changes_the_output() {
    let dir = scratch("help-flags", "calibrate");
    let i = inputs("calibrate", &dir);
    // One knob and COBYLA's smallest budget (knobs + 2), from a weaker bond than the one that
    // made the campaign, so the fit moves.
    let base = line(&[
        ("--measured", Some(i.campaign)),
        ("--specimen", Some(i.spec)),
        ("--strain-rate", Some("1.0")),
        ("--fit", Some("emod")),
        ("--budget", Some("3")),
        ("--set", Some("pb_ten=3")),
        ("--threads", Some("1")),
    ]);
    let packed: &[(&str, Option<&str>)] = &[("---specimen", None), ("--rmin", Some("2.0"))];
    let mut variants = campaign_variants(&i, packed);
    variants.extend([
        v("--fit", &[], &[("--fit", Some("pb_ten"))]),
        v("--budget", &[], &[("--budget", Some("4"))]),
        // A bond weak enough to peak inside the measured 0.3 %: the stop cuts the post-peak.
        v(
            "--stop-at-peak",
            &[("--set", Some("pb_ten=1"))],
            &[("--stop-at-peak", None)],
        ),
    ]);
    let mut shared = model_run_variants(i.model, i.other, packed);
    for s in &mut shared {
        // The base sets a bond already: another value is the variant.
        if s.flag == "--set" {
            s.variant = vec![("--set", Some("pb_ten=2"))];
        }
        // An effect given is fitted too: two knobs need a budget of 4.
        if s.flag == "--effect" {
            s.both = vec![("--budget", Some("4"))];
        }
    }
    variants.extend(shared);
    every_flag_changes_the_output(
        "calibrate",
        &base,
        &variants,
        &MODEL_RUN_EXEMPT,
        Out::Folder,
        &dir,
    );
}

#[test]
fn every_diagnose_flag_is_accepted_and_changes_the_output() {
    let dir = scratch("help-flags", "diagnose");
    let spec = coarse_specimen("help-flags-diagnose", "1");
    let other = leak(&coarse_specimen("help-flags-diagnose-other", "2"));
    // Three curves past their peaks (the features diagnose needs), and two of them.
    let three = common::own_campaign(
        &dir,
        &spec,
        &[("1", "0.008"), ("2", "0.008"), ("3", "0.008")],
    );
    let text = std::fs::read_to_string(&three).unwrap();
    let two: String = text
        .lines()
        .filter(|l| !l.starts_with("triaxial-3MPa"))
        .map(|l| format!("{l}\n"))
        .collect();
    let (three, two) = (leak(&three), file(&dir, "two.csv", &two));
    let (spec, model) = (leak(&spec), leak(&model_file(&dir)));
    // Stopped once the starting model is scored: one run per test.
    let base = line(&[
        ("--measured", Some(three)),
        ("--specimen", Some(spec)),
        ("--strain-rate", Some("1.0")),
        ("--stop-after", Some("start")),
        ("--budget", Some("7")),
        ("--threads", Some("1")),
    ]);
    let packed: &[(&str, Option<&str>)] = &[
        ("---specimen", None),
        ("--rmin", Some("2.0")),
        ("--replicas", Some("1")),
    ];
    let baseline: &[(&str, Option<&str>)] = &[("--stop-after", Some("baseline"))];
    // A whole diagnosis, as small as one goes: one candidate, no next test, the smallest
    // budget, from a weaker bond so the baseline's fit has something to do.
    let full: &[(&str, Option<&str>)] = &[
        ("---stop-after", None),
        ("--measured", Some(two)),
        ("--candidates", Some("rolling")),
        ("--no-next-test", None),
        ("--set", Some("pb_ten=4")),
    ];
    let mut variants = vec![
        v("--measured", &[], &[("--measured", Some(two))]),
        v(
            "--test",
            &[],
            &[
                ("--test", Some("triaxial-1MPa")),
                ("+--test", Some("triaxial-2MPa")),
            ],
        ),
        v("--strain-rate", &[], &[("--strain-rate", Some("0.8"))]),
        v("--output-every", &[], &[("--output-every", Some("0.0002"))]),
        v("--stop-after", &[], baseline),
        v("--budget", baseline, &[("--budget", Some("8"))]),
        v("--replicas", packed, &[("--replicas", Some("2"))]),
        v("--candidates", full, &[("--candidates", Some("softening"))]),
        v(
            "--campaign-replicas",
            full,
            &[("--campaign-replicas", Some("0"))],
        ),
    ];
    variants.extend(model_run_variants(model, other, packed));
    let mut exempt = MODEL_RUN_EXEMPT.to_vec();
    exempt.extend([
        (
            "--noise-prior",
            "acts only in a whole diagnosis on 3 or more replicas (diagnose.rs refuses none on 2; docs/diagnosis.md measures it)",
        ),
        (
            "--next-test-kinds",
            "acts only through the next test's search, a whole diagnosis and about ten runs per grid test (diagnose.rs: next_test_on_a_campaign_at_one_rate)",
        ),
        (
            "--next-test-confining",
            "acts only through the next test's search (diagnose.rs: next_test_on_a_campaign_at_one_rate)",
        ),
        (
            "--next-test-rates",
            "acts only through the next test's search (diagnose.rs: next_test_on_a_campaign_at_one_rate)",
        ),
        (
            "--no-next-test",
            "acts only through the next test's search (diagnose.rs: next_test_on_a_campaign_at_one_rate)",
        ),
    ]);
    every_flag_changes_the_output("diagnose", &base, &variants, &exempt, Out::Folder, &dir);
}

#[test]
fn every_sweep_flag_is_accepted_and_changes_the_output() {
    let dir = scratch("help-flags", "sweep");
    let spec = leak(&coarse_specimen("help-flags-sweep", "1"));
    let other = leak(&coarse_specimen("help-flags-sweep-other", "2"));
    let model = leak(&model_file(&dir));
    let base = line(&[
        ("--param", Some("pb_ten=4")),
        ("--specimen", Some(spec)),
        ("--strain-rate", Some("1.0")),
        ("--max-strain", Some("0.003")),
        ("--threads", Some("1")),
    ]);
    let packed: &[(&str, Option<&str>)] = &[("---specimen", None), ("--rmin", Some("2.0"))];
    let mut variants = vec![
        v("--param", &[], &[("--param", Some("pb_ten=4,5"))]),
        v("--confining", &[], &[("--confining", Some("1"))]),
        v("--strain-rate", &[], &[("--strain-rate", Some("0.8"))]),
        v(
            "--loading",
            &[("---strain-rate", None), ("--loading", Some("fixed"))],
            &[("--loading", Some("adaptive"))],
        ),
        v("--max-strain", &[], &[("--max-strain", Some("0.004"))]),
        v("--output-every", &[], &[("--output-every", Some("0.0002"))]),
        v("--dt-safety", &[], &[("--dt-safety", Some("0.6"))]),
    ];
    let mut shared = model_run_variants(model, other, packed);
    // --param sets pb_ten: the override is of another parameter.
    for s in &mut shared {
        if s.flag == "--set" {
            s.variant = vec![("--set", Some("pb_coh=3"))];
        }
    }
    variants.extend(shared);
    let mut exempt = MODEL_RUN_EXEMPT.to_vec();
    exempt.push((
        "--checkpoint-every",
        "checkpoints only; a resumed sweep writes the bytes of one never stopped (reliability.rs)",
    ));
    every_flag_changes_the_output("sweep", &base, &variants, &exempt, Out::Folder, &dir);
}

#[test]
fn every_bench_flag_is_accepted_and_changes_the_output() {
    let dir = scratch("help-flags", "bench");
    // The bench's packings (`x y r` in metres): the coarse specimens' disks.
    let packing = |seed: &str| {
        let spec = coarse_specimen(&format!("help-flags-bench-{seed}"), seed);
        let text = std::fs::read_to_string(spec).unwrap();
        let rows: Vec<String> = text
            .lines()
            .skip_while(|l| *l != "x_mm y_mm r_mm")
            .skip(1)
            .map(|l| {
                l.split_whitespace()
                    .map(|x| format!("{x}e-3"))
                    .collect::<Vec<_>>()
                    .join(" ")
            })
            .collect();
        file(
            &dir,
            &format!("packing-{seed}.txt"),
            &(rows.join("\n") + "\n"),
        )
    };
    let (one, two) = (packing("1"), packing("2"));
    let base = line(&[
        ("--packing", Some(one)),
        ("--steps", Some("200")),
        ("--threads", Some("1")),
    ]);
    let variants = [
        v("--packing", &[], &[("--packing", Some(two))]),
        v("--steps", &[], &[("--steps", Some("300"))]),
        v("--precision", &[], &[("--precision", Some("f32"))]),
        v("--size", &[], &[("--size", Some("0.8"))]),
        v("--json", &[], &[("--json", None)]),
    ];
    let exempt = [
        ("--quiet", "silences progress on stderr only"),
        ("--help", "prints the help"),
        (
            "--threads",
            "must not change the output (checked to change nothing)",
        ),
    ];
    every_flag_changes_the_output("bench", &base, &variants, &exempt, Out::Stdout, &dir);
}
