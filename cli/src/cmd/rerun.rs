//! `dem-cli rerun DIR`: runs the lab test of folder DIR again from what its own summary.json
//! recorded (`settings`, `dem_version`, `specimen_sha256`), into a new folder. The same dem
//! on the same inputs writes the same bytes, so a folder is reproducible from itself.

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
    /// The output folder of a triaxial, uniaxial or twhc run (its summary.json is read).
    #[arg(value_name = "DIR")]
    pub dir: PathBuf,
    /// Output folder of the new run (default: a new folder named after the test, as the
    /// command itself names it).
    #[arg(long, value_name = "DIR")]
    pub out: Option<PathBuf>,
    /// Run even when summary.json was written by another dem version or the specimen file no
    /// longer matches its recorded sha256 (the bytes may then differ).
    #[arg(long)]
    pub force: bool,
}

/// Reruns the run in `a.dir`.
pub fn run(a: &RerunArgs) -> Result<()> {
    let path = a.dir.join("summary.json");
    let text = std::fs::read_to_string(&path).map_err(|e| {
        CliError::Input(format!(
            "cannot read {}: {e} (rerun DIR takes the output folder of a triaxial, uniaxial or twhc run)",
            path.display()
        ))
    })?;
    let bad = |why: String| CliError::Input(format!("{}: {why}", path.display()));
    let summary: Value = serde_json::from_str(&text).map_err(|e| bad(format!("not JSON ({e})")))?;
    let field = |k: &str| summary.get(k).and_then(Value::as_str);
    let Some(version) = field("dem_version") else {
        return Err(bad(
            "no dem_version: written by a dem-cli older than rerun, whose summary does not record its settings".into(),
        ));
    };
    if version != DEM_VERSION && !a.force {
        return Err(bad(format!(
            "written by dem {version}, this is dem {DEM_VERSION}: rerun it with the dem-cli that wrote it, or pass --force to run its settings with this one (the bytes may differ)"
        )));
    }
    let settings = summary
        .get("settings")
        .ok_or_else(|| bad("no settings".into()))?;
    check_specimen(settings, field("specimen_sha256"), a.force)?;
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
    match field("test") {
        Some("triaxial") => {
            let mut t: TriaxialArgs = parse(settings, &path)?;
            t.test.output.out = out;
            crate::cmd::triaxial::run("triaxial", t.confining, &t.test)
        }
        Some("uniaxial") => {
            let mut t: TestArgs = parse(settings, &path)?;
            t.output.out = out;
            crate::cmd::triaxial::run("uniaxial", 0.0, &t)
        }
        Some("twhc") => {
            let mut t: TwhcArgs = parse(settings, &path)?;
            t.output.out = out;
            crate::cmd::twhc::run(&t)
        }
        other => Err(bad(format!(
            "test {other:?}: rerun reproduces triaxial, uniaxial and twhc runs"
        ))),
    }
}

fn parse<T: DeserializeOwned>(settings: &Value, path: &Path) -> Result<T> {
    T::deserialize(settings).map_err(|e| {
        CliError::Input(format!(
            "{}: settings do not read as this dem-cli's flags ({e})",
            path.display()
        ))
    })
}

/// A `--specimen` file the run loaded must still be there and hold the same specimen.
fn check_specimen(settings: &Value, sha256: Option<&str>, force: bool) -> Result<()> {
    let files = settings.get("specimen").and_then(Value::as_array);
    let Some(file) = files.and_then(|f| f.first()).and_then(Value::as_str) else {
        // Packed by the run itself: genesis packs it again from the recorded packing flags.
        return Ok(());
    };
    let spec = Specimen::load(Path::new(file)).map_err(|e| {
        CliError::Input(format!(
            "the run's --specimen {file} (a path as the run was given it, from the folder it ran in): {e}"
        ))
    })?;
    let now = sha256_hex(&spec.to_text());
    match sha256 {
        Some(then) if then != now && !force => Err(CliError::Input(format!(
            "the run's --specimen {file} has changed: sha256 {now}, the run's {then}; pass --force to run on it anyway"
        ))),
        _ => Ok(()),
    }
}

fn same_folder(a: &Path, b: &Path) -> bool {
    match (a.canonicalize(), b.canonicalize()) {
        (Ok(x), Ok(y)) => x == y,
        _ => false,
    }
}
