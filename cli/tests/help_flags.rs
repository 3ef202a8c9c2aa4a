//! Every flag that `pack --help` and `triaxial --help` show is accepted and changes the
//! command's output, apart from a named list of exemptions, each with its reason; and
//! `uniaxial --help` shows exactly triaxial's flags but `--confining` (one flag struct, so
//! triaxial's runs cover it). A flag's effect is judged on the output files (their names and
//! bytes) and stdout, with what records the run rather than results left out: summary.json's
//! `settings` (every flag given is recorded there, so it would always differ),
//! `wall_seconds`, `dem_version` and `threads`, and the time and thread count in stdout. `--threads` is checked to change
//! nothing. Runs are coarse (Rmin 2 mm, about 300 disks, 0.3 % of axial strain at 1 /s).
//!
//! Not covered here, and why: twhc, compare, calibrate, diagnose, sweep and bench take
//! seconds to minutes a run, too slow to run once per flag in a test; their flags are
//! exercised by their own test files and the golden guard.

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
/// it (replacing the flag's earlier value), `("-flag", _)` removes `flag`.
fn with(base: &Line, changes: &[(&str, Option<&str>)]) -> Line {
    let mut l = base.clone();
    for (f, v) in changes {
        if let Some(gone) = f.strip_prefix("-").filter(|g| g.starts_with("--")) {
            l.retain(|(g, _)| g != gone);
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

/// What a run produced: its files (summary.json without its records of the run) and stdout
/// with times blanked.
#[derive(PartialEq, Debug)]
struct Produced {
    files: BTreeMap<String, Vec<u8>>,
    stdout: String,
}

fn produce(command: &str, l: &Line, folder: &Path, out_is_file: bool) -> Produced {
    let _ = std::fs::remove_dir_all(folder);
    std::fs::create_dir_all(folder).unwrap();
    let mut args: Vec<String> = vec!["-q".into(), command.into()];
    for (f, v) in l {
        args.push(f.clone());
        args.extend(v.clone());
    }
    let out_path = if out_is_file { "o/specimen.txt" } else { "o" };
    if out_is_file {
        std::fs::create_dir_all(folder.join("o")).unwrap();
    }
    args.extend(["--out".into(), out_path.into()]);
    let o = bin().args(&args).current_dir(folder).output().unwrap();
    assert!(
        o.status.success(),
        "{args:?}: {}",
        String::from_utf8_lossy(&o.stderr)
    );
    let mut files = BTreeMap::new();
    for e in std::fs::read_dir(folder.join("o")).unwrap() {
        let e = e.unwrap();
        let name = e.file_name().to_string_lossy().into_owned();
        let mut bytes = std::fs::read(e.path()).unwrap();
        if name == "summary.json" {
            let mut v: serde_json::Value = serde_json::from_slice(&bytes).unwrap();
            let m = v.as_object_mut().unwrap();
            for k in ["settings", "wall_seconds", "dem_version", "threads"] {
                m.remove(k);
            }
            bytes = v.to_string().into_bytes();
        }
        files.insert(name, bytes);
    }
    let text = String::from_utf8_lossy(&o.stdout);
    // A sentinel last, so that the windows reach the last word.
    let stdout = text
        .split_whitespace()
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
        .join(" ");
    Produced { files, stdout }
}

/// One flag's check: the reference line, and the changes that make the variant.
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
    out_is_file: bool,
) -> &'c Produced {
    cache
        .entry(format!("{l:?}"))
        .or_insert_with(|| produce(command, l, folder, out_is_file))
}

/// Checks that every flag of `command`'s help is exempt or has a variant, that each variant
/// changes the output and that `--threads 2` does not.
fn every_flag_changes_the_output(
    command: &str,
    base: &Line,
    variants: &[Variant],
    exempt: &[(&str, &str)],
    out_is_file: bool,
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
            cached(&mut cache, command, &reference, &folder, out_is_file)
        );
        let folder = dir.join(format!("var-{k}"));
        let b = format!(
            "{:?}",
            cached(&mut cache, command, &variant, &folder, out_is_file)
        );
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
        cached(
            &mut cache,
            command,
            base,
            &dir.join("threads-1"),
            out_is_file
        )
    );
    let two = with(base, &[("--threads", Some("2"))]);
    let b = format!(
        "{:?}",
        cached(
            &mut cache,
            command,
            &two,
            &dir.join("threads-2"),
            out_is_file
        )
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
    every_flag_changes_the_output("pack", &base, &variants, &exempt, true, &dir);
}

#[test]
fn every_triaxial_flag_is_accepted_and_changes_the_output() {
    let dir = scratch("help-flags", "triaxial");
    let spec = coarse_specimen("help-flags-triaxial", "1");
    let other = coarse_specimen("help-flags-triaxial-other", "2");
    let leak =
        |p: &Path| -> &'static str { Box::leak(p.to_string_lossy().into_owned().into_boxed_str()) };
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
        v("--json", &[], &[("--json", None)]),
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
        v("--material", &[], &[("--material", Some("sandstone-14"))]),
        v("--model", &[], &[("--model", Some(model))]),
        v("--set", &[], &[("--set", Some("pb_emod=1500"))]),
        v("--effect", &[], &[("--effect", Some("rolling=0.2"))]),
        v("--seed", packed, &[("--seed", Some("2"))]),
        v("--precision", &[], &[("--precision", Some("f32"))]),
        v("--specimen", &[], &[("--specimen", Some(other))]),
        v("--rmin", packed, &[("--rmin", Some("2.2"))]),
        v("--rratio", packed, &[("--rratio", Some("1.5"))]),
        v("--width", packed, &[("--width", Some("60"))]),
        v("--height", packed, &[("--height", Some("120"))]),
        v("--porosity", packed, &[("--porosity", Some("0.18"))]),
        v("--dt-safety", &[], &[("--dt-safety", Some("0.6"))]),
    ];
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
    every_flag_changes_the_output("triaxial", &base, &variants, &exempt, false, &dir);
}

#[test]
fn uniaxial_shows_the_flags_of_triaxial_but_the_confining_stress() {
    let mut tri = help_flags("triaxial");
    tri.retain(|f| f != "--confining");
    assert_eq!(help_flags("uniaxial"), tri);
}
