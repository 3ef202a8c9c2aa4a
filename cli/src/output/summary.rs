//! What a lab test's `summary.json` says: the compression test's summary, and the run record
//! (size, steps, how it ended, the model, the dem that ran it and every setting that shaped
//! it, enough for `dem-cli rerun DIR`) every lab test's summary carries.

use crate::error::Result;
use crate::lab::Precision;
use crate::model::Model;
use crate::specimen::Specimen;
use serde::Serialize;

/// `summary.json` of a compression test (triaxial, uniaxial).
#[derive(Serialize)]
pub struct CompressionSummary {
    /// `triaxial` or `uniaxial`.
    pub test: String,
    /// Confining stress, MPa.
    pub confining_mpa: f64,
    /// Peak deviatoric stress, MPa.
    pub peak_deviatoric_mpa: f64,
    /// Axial strain at peak.
    pub axial_strain_at_peak: f64,
    /// Whether the curve went on 0.1 % of axial strain past its largest stress (the rule that
    /// confirms a peak): false for a run stopped before its peak, whose "peak" fields are the
    /// largest stress so far and its strain, and whose residual is no residual.
    pub peak_reached: bool,
    /// Secant modulus at 50 % of peak, MPa.
    pub youngs_modulus_mpa: f64,
    /// Poisson's ratio at the same point.
    pub poisson_ratio: f64,
    /// Residual deviatoric stress, MPa.
    pub residual_deviatoric_mpa: f64,
    /// Axial strain rate, 1/s (the quasi-static one, for an adaptive loading).
    pub strain_rate_per_s: f64,
    /// `adaptive` for an adaptive loading; absent at a fixed rate (whose summaries keep the
    /// bytes they had before there was a choice).
    #[serde(skip_serializing_if = "Option::is_none")]
    pub loading: Option<&'static str>,
    /// The unload-reload cycles (`--cycle`), in order; absent without them.
    #[serde(skip_serializing_if = "Vec::is_empty")]
    pub cycles: Vec<CycleRecord>,
    /// The run's bookkeeping and model.
    #[serde(flatten)]
    pub run: RunRecord,
}

/// One unload-reload cycle in `summary.json`.
#[derive(Serialize)]
pub struct CycleRecord {
    /// Axial strain where the unloading began.
    pub start_axial_strain: f64,
    /// Deviatoric stress there, MPa.
    pub start_deviatoric_mpa: f64,
    /// Axial strain where the unloading ended.
    pub end_axial_strain: f64,
    /// Deviatoric stress there, MPa.
    pub end_deviatoric_mpa: f64,
    /// Secant modulus of the unloading branch, MPa: below the first cycle's by the damage done.
    pub unloading_modulus_mpa: f64,
    /// Deviatoric stress when the reloading is back at the start strain, MPa.
    pub return_deviatoric_mpa: f64,
}

/// What every lab test's `summary.json` records about its run: size, steps, how it ended,
/// where, and the whole model.
#[derive(Serialize)]
pub struct RunRecord {
    /// Disks.
    pub particles: usize,
    /// Bonds installed.
    pub bonds: usize,
    /// Steps.
    pub steps: u64,
    /// Time step, s.
    pub dt_s: f64,
    /// Why the run stopped.
    pub stop_reason: String,
    /// Whether the run went to its end: false for a run interrupted or stopped as unstable,
    /// whose curve then ends where `status` says.
    pub complete: bool,
    /// `complete`, or where and why the outputs end and what to do.
    pub status: String,
    /// Wall-clock seconds of the run (genesis included when it packed its own specimen).
    pub wall_seconds: f64,
    /// `f32` or `f64`.
    pub precision: Precision,
    /// Threads.
    pub threads: usize,
    /// Packing seed.
    pub seed: u64,
    /// Specimen porosity.
    pub porosity: f64,
    /// Bulk density of the specimen, kg/m3.
    pub bulk_density_kg_m3: f64,
    /// Every model parameter, in interface units, plus the effects.
    pub model: ModelBlock,
    /// The dem that ran it: the crate version and, when built from a git checkout, the commit
    /// ([`DEM_VERSION`]); `dem-cli rerun` refuses a summary of another.
    pub dem_version: &'static str,
    /// sha256 of the specimen as the run used it, in dem's specimen format (for a packed
    /// specimen, of the folder's specimen.txt): `rerun` checks a `--specimen` file against it.
    pub specimen_sha256: String,
    /// Every flag of the command as the run took it, defaults filled in (the flag's name with
    /// underscores; `--out` left out): what `dem-cli rerun DIR` runs again.
    pub settings: serde_json::Value,
}

/// The version of dem a run records: the crate version and, when built from a git checkout,
/// the commit (stamped by the build script).
pub const DEM_VERSION: &str = env!("DEM_VERSION");

/// A command's flags as summary.json's `settings` (JSON text), with the triaxial test's
/// `confining`, which sits beside the compression flags. A flag not given whose default is
/// "none" (`--strain-rate`, `--material`, ...) is left out rather than written as `null`,
/// which the output files never hold (it is what a NaN would read as); read back, it is
/// absent again.
pub fn settings<T: Serialize>(args: &T, confining: Option<f64>) -> Result<String> {
    use crate::error::CliError;
    let v = serde_json::to_value(args).map_err(|e| CliError::Other(e.to_string()))?;
    let serde_json::Value::Object(mut m) = v else {
        return Err(CliError::Other("a command's flags are not a map".into()));
    };
    m.retain(|_, v| !v.is_null());
    if let Some(c) = confining {
        m.insert("confining".into(), c.into());
    }
    Ok(serde_json::Value::Object(m).to_string())
}

/// sha256 of `bytes` (a text's, a file's), in lowercase hex.
pub fn sha256_hex(bytes: impl AsRef<[u8]>) -> String {
    use sha2::{Digest, Sha256};
    Sha256::digest(bytes.as_ref())
        .iter()
        .map(|b| format!("{b:02x}"))
        .collect()
}

/// How a run went, for [`RunRecord::new`].
pub struct RunFacts<'a> {
    /// Disks.
    pub particles: usize,
    /// Bonds installed.
    pub bonds: usize,
    /// Steps.
    pub steps: u64,
    /// Time step, s.
    pub dt: f64,
    /// Why the run stopped.
    pub stop_reason: &'a str,
    /// How the run ended.
    pub outcome: &'a Result<()>,
    /// Wall-clock seconds.
    pub wall_seconds: f64,
    /// The command's settings as JSON text ([`RunRecord::settings`]).
    pub settings: &'a str,
}

impl RunRecord {
    /// The record of a run of `model` on `spec` in `precision` with `threads` and `seed`.
    pub fn new(
        facts: RunFacts,
        spec: &Specimen,
        model: &Model,
        precision: Precision,
        threads: usize,
        seed: u64,
    ) -> Self {
        let (complete, status) = match facts.outcome {
            Ok(()) => (true, "complete".to_string()),
            Err(e) => (false, e.to_string()),
        };
        RunRecord {
            particles: facts.particles,
            bonds: facts.bonds,
            steps: facts.steps,
            dt_s: facts.dt,
            stop_reason: facts.stop_reason.to_string(),
            complete,
            status,
            wall_seconds: facts.wall_seconds,
            precision,
            threads,
            seed,
            porosity: spec.porosity,
            bulk_density_kg_m3: model.density * (1.0 - spec.porosity),
            model: ModelBlock { params: *model },
            dem_version: DEM_VERSION,
            specimen_sha256: sha256_hex(spec.to_text()),
            // Written by the command from its own flags, so it parses; Null would only hide a bug.
            settings: serde_json::from_str(facts.settings).unwrap_or(serde_json::Value::Null),
        }
    }
}

/// The `model` block: every parameter (MPa, degrees, kg/m3) and the active effects.
#[derive(Serialize)]
pub struct ModelBlock {
    /// Parameters, and `active_effects` (name -> value of each effect that is on).
    #[serde(flatten)]
    pub params: Model,
}
