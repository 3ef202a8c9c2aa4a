//! What the JSON record of compare, calibrate, sweep and diagnose (report.json,
//! calibrate.json, sweep.json, diagnose.json) carries beside its results, so that
//! `dem-cli rerun DIR` can run the command again: the dem that wrote it, every flag as the
//! command took it, and the sha256 of every file it read.
//!
//! The keys sit at the top of each record: `dem_version`, `flags` (the command's flags, the
//! flag's name with underscores, defaults filled in, `--out` and `--checkpoint-every` left
//! out, as summary.json's `settings`), `measured_sha256` (one per `--measured` file, in
//! order, of its bytes) and `specimen_sha256` (one per specimen the runs used, in dem's
//! specimen format, as summary.json's). Named `flags` rather than `settings` because
//! report.json and sweep.json already had a `settings` block describing the runs, which
//! scripts read.

use crate::error::{CliError, Result};
use crate::output::summary::{settings, sha256_hex, DEM_VERSION};
use crate::specimen::Specimen;
use serde::Serialize;
use serde_json::{Map, Value};
use std::path::PathBuf;

/// The record's key holding the flags.
pub const FLAGS: &str = "flags";

/// The record of a command started with `flags`, reading the `measured` files and running
/// on `specimens`, as JSON text: a checkpointed job keeps it as it is (postcard stores no
/// free-form JSON value), so a resumed run writes the record the run started with.
pub fn record<T: Serialize>(
    flags: &T,
    measured: &[PathBuf],
    specimens: &[Specimen],
) -> Result<String> {
    let flags: Value = serde_json::from_str(&settings(flags, None)?)
        .map_err(|e| CliError::Other(e.to_string()))?;
    let mut m = Map::new();
    m.insert("dem_version".into(), DEM_VERSION.into());
    m.insert(FLAGS.into(), flags);
    if !measured.is_empty() {
        let mut sums = Vec::new();
        for f in measured {
            let bytes = std::fs::read(f).map_err(|e| {
                CliError::Input(format!(
                    "cannot read the measurement file {}: {e}",
                    f.display()
                ))
            })?;
            sums.push(Value::from(sha256_hex(&bytes)));
        }
        m.insert("measured_sha256".into(), Value::Array(sums));
    }
    let specs = specimens.iter().map(|s| sha256_hex(s.to_text()).into());
    m.insert("specimen_sha256".into(), Value::Array(specs.collect()));
    Ok(Value::Object(m).to_string())
}

/// The record's keys, to flatten into a command's JSON (`#[serde(flatten)]`) or to add to
/// it ([`add`]). Empty for an empty `record` (a part of a command that is no rerun's record).
pub fn keys(record: &str) -> Map<String, Value> {
    match serde_json::from_str(record) {
        Ok(Value::Object(m)) => m,
        _ => Map::new(),
    }
}

/// `v` (a JSON object) with the record's keys added.
pub fn add(mut v: Value, record: &str) -> Value {
    if let Value::Object(m) = &mut v {
        m.extend(keys(record));
    }
    v
}
