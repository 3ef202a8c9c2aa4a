//! `dem-cli rerun DIR`: runs the command of folder DIR again from what its own record says,
//! into a new folder: a lab test's summary.json (`settings`, `dem_version`,
//! `specimen_sha256`), or the report.json, calibrate.json, sweep.json or diagnose.json of
//! compare, calibrate, sweep and diagnose (`flags`, `dem_version`, `measured_sha256`,
//! `specimen_sha256`: crate::output::record). The same dem on the same inputs writes the same
//! bytes, so a folder is reproducible from itself.

use crate::cmd::triaxial::{TestArgs, TriaxialArgs};
use crate::cmd::twhc::TwhcArgs;
use crate::error::{CliError, Result};
use crate::output::summary::{sha256_hex, DEM_VERSION};
use crate::specimen::Specimen;
use serde::de::DeserializeOwned;
use serde_json::Value;
use std::path::{Path, PathBuf};

/// Flags of `dem-cli rerun`.
#[derive(clap::Args, Debug, Clone)]
pub struct RerunArgs {
    /// The output folder of a triaxial, uniaxial, twhc, compare, calibrate, sweep or diagnose
    /// run (its summary.json, report.json, calibrate.json, sweep.json or diagnose.json is read).
    #[arg(value_name = "DIR")]
    pub dir: PathBuf,
    /// Output folder of the new run (default: a new folder named after the command, as the
    /// command itself names it).
    #[arg(long, value_name = "DIR")]
    pub out: Option<PathBuf>,
    /// Run even when the record was written by another dem version or a file the run read
    /// (a specimen, a measured campaign) no longer matches its recorded sha256 (the bytes may
    /// then differ).
    #[arg(long)]
    pub force: bool,
}

/// The record file of each command, the first found in DIR naming the command (a
/// calibration's or diagnosis's compare reports sit in subfolders, not beside it).
const RECORDS: [&str; 5] = [
    "summary.json",
    "report.json",
    "calibrate.json",
    "sweep.json",
    "diagnose.json",
];

/// Reruns the run in `a.dir`.
pub fn run(a: &RerunArgs) -> Result<()> {
    let Some(name) = RECORDS.iter().find(|f| a.dir.join(f).is_file()) else {
        return Err(CliError::Input(format!(
            "cannot read {}: no {} there (rerun DIR takes the output folder of a triaxial, uniaxial, twhc, compare, calibrate, sweep or diagnose run)",
            a.dir.join("summary.json").display(),
            RECORDS[1..].join(", ")
        )));
    };
    let path = a.dir.join(name);
    let text = std::fs::read_to_string(&path)
        .map_err(|e| CliError::Input(format!("cannot read {}: {e}", path.display())))?;
    let bad = |why: String| CliError::Input(format!("{}: {why}", path.display()));
    let record: Value = serde_json::from_str(&text).map_err(|e| bad(format!("not JSON ({e})")))?;
    let field = |k: &str| record.get(k).and_then(Value::as_str);
    let Some(version) = field("dem_version") else {
        return Err(bad(
            "no dem_version: written by a dem-cli older than rerun, or by a run that did not finish (resume it with `dem-cli resume DIR`)".into(),
        ));
    };
    if version != DEM_VERSION && !a.force {
        return Err(bad(format!(
            "written by dem {version}, this is dem {DEM_VERSION}: rerun it with the dem-cli that wrote it, or pass --force to run its settings with this one (the bytes may differ)"
        )));
    }
    let lab = *name == "summary.json";
    let key = if lab {
        "settings"
    } else {
        crate::output::record::FLAGS
    };
    let flags = record.get(key).ok_or_else(|| bad(format!("no {key}")))?;
    let specimen_sums: Vec<&str> = match record.get("specimen_sha256") {
        Some(Value::String(s)) => vec![s.as_str()],
        Some(Value::Array(v)) => v.iter().filter_map(Value::as_str).collect(),
        _ => Vec::new(),
    };
    let measured_sums: Vec<&str> = record
        .get("measured_sha256")
        .and_then(Value::as_array)
        .map_or(Vec::new(), |v| v.iter().filter_map(Value::as_str).collect());
    check_files(flags, "specimen", &specimen_sums, a.force, |p| {
        Ok(sha256_hex(Specimen::load(p)?.to_text()))
    })?;
    check_files(flags, "measured", &measured_sums, a.force, |p| {
        std::fs::read(p)
            .map(sha256_hex)
            .map_err(|e| CliError::Input(format!("cannot read {}: {e}", p.display())))
    })?;
    if let Some(out) = &a.out {
        if same_folder(out, &a.dir) {
            return Err(CliError::bad(
                "--out",
                out.display(),
                "a folder other than DIR (the rerun must not overwrite the run it reproduces)",
            ));
        }
    }
    let out = a.out.clone();
    let command = if lab { field("test") } else { Some(*name) };
    match command {
        Some("triaxial") => {
            let mut t: TriaxialArgs = parse(flags, &path)?;
            t.test.job.setup.output.out = out;
            crate::cmd::triaxial::run("triaxial", t.confining, &t.test)
        }
        Some("uniaxial") => {
            let mut t: TestArgs = parse(flags, &path)?;
            t.job.setup.output.out = out;
            crate::cmd::triaxial::run("uniaxial", 0.0, &t)
        }
        Some("twhc") => {
            let mut t: TwhcArgs = parse(flags, &path)?;
            t.job.setup.output.out = out;
            crate::cmd::twhc::run(&t)
        }
        Some("report.json") => {
            let mut c: crate::cmd::compare::CompareArgs = parse(flags, &path)?;
            c.campaign.setup.output.out = out;
            crate::cmd::compare::run(&c)
        }
        Some("calibrate.json") => {
            let mut c: crate::cmd::calibrate::CalibrateArgs = parse(flags, &path)?;
            c.compare.campaign.setup.output.out = out;
            crate::cmd::calibrate::run(&c)
        }
        Some("sweep.json") => {
            let mut c: crate::cmd::sweep::SweepArgs = parse(flags, &path)?;
            c.job.setup.output.out = out;
            crate::cmd::sweep::run(&c)
        }
        Some("diagnose.json") => {
            let mut c: crate::cmd::diagnose::DiagnoseArgs = parse(flags, &path)?;
            c.campaign.setup.output.out = out;
            crate::cmd::diagnose::run(&c)
        }
        other => Err(bad(format!(
            "test {other:?}: rerun reproduces triaxial, uniaxial and twhc runs"
        ))),
    }
}

fn parse<T: DeserializeOwned>(flags: &Value, path: &Path) -> Result<T> {
    T::deserialize(flags).map_err(|e| {
        CliError::Input(format!(
            "{}: the recorded flags do not read as this dem-cli's flags ({e})",
            path.display()
        ))
    })
}

/// The files of flag `--{flag}` the run read must still be there and hash as they did: file
/// `k` against `sums[k]` (a file without a recorded sum, from a dem that recorded none, is
/// only read). `hash` reads one.
fn check_files(
    flags: &Value,
    flag: &str,
    sums: &[&str],
    force: bool,
    hash: impl Fn(&Path) -> Result<String>,
) -> Result<()> {
    let files = flags.get(flag).and_then(Value::as_array);
    let files = files.map_or(Vec::new(), |f| f.iter().filter_map(Value::as_str).collect());
    for (k, file) in files.into_iter().enumerate() {
        let now = hash(Path::new(file)).map_err(|e| {
            CliError::Input(format!(
                "the run's --{flag} {file} (a path as the run was given it, from the folder it ran in): {e}"
            ))
        })?;
        match sums.get(k) {
            Some(then) if *then != now && !force => {
                return Err(CliError::Input(format!(
                    "the run's --{flag} {file} has changed: sha256 {now}, the run's {then}; pass --force to run on it anyway"
                )))
            }
            _ => {}
        }
    }
    Ok(())
}

fn same_folder(a: &Path, b: &Path) -> bool {
    match (a.canonicalize(), b.canonicalize()) {
        (Ok(x), Ok(y)) => x == y,
        _ => false,
    }
}
