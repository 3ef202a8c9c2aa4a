//! `dem-cli compare`: runs the model through every measured test and reports where it fails.

use crate::args::{output_dir, ModelRunArgs, ReplicaArgs, RunArgs};
use crate::compare::campaign::Measured;
use crate::compare::{build_report, campaign, report, RunSettings};
use crate::error::{CliError, Result};
use crate::exec::campaign::run_campaign;
use crate::lab::triaxial::{DEFAULT_MAX_STRAIN, DEFAULT_STRAIN_RATE};
use crate::lab::Precision;
use serde::{Deserialize, Serialize};
use std::path::PathBuf;

/// The campaign and how the model is run through it: the flags `compare`, `calibrate` and
/// `diagnose` share.
#[derive(clap::Args, Debug, Clone, Serialize, Deserialize)]
pub struct CampaignArgs {
    /// A campaign (curves) or a scalar table (docs/compare.md); repeatable.
    #[arg(long, value_name = "FILE", required = true)]
    pub measured: Vec<PathBuf>,
    /// Use only this test (repeatable; default: every test in the files).
    #[arg(long = "test", value_name = "NAME")]
    #[serde(rename = "test")]
    pub tests: Vec<String>,
    /// Axial strain rate of the model runs, 1/s (a DEM run is not at the lab's rate; default
    /// 0.125, and 0.5 for diagnose, whose some 120 model runs would otherwise take hours:
    /// docs/diagnosis.md shows the peak moves by at most 1.3 % when it halves).
    #[arg(long, value_name = "1/S")]
    pub strain_rate: Option<f64>,
    /// Axial strain between the model's curve points (fraction).
    #[arg(long, default_value_t = 1e-4)]
    pub output_every: f64,
    /// Specimens each model run is averaged over.
    #[command(flatten)]
    #[serde(flatten)]
    pub replicas: ReplicaArgs,
    /// The material, threads and seed, precision, the specimen, the output.
    #[command(flatten)]
    #[serde(flatten)]
    pub setup: ModelRunArgs,
}

impl CampaignArgs {
    /// Checks the run flags; `max_strain` is the scalar runs' (diagnose: the default, which
    /// bounds `--output-every` as before).
    pub fn validate(&self, max_strain: f64) -> Result<()> {
        check_rates(self.rate(), self.output_every, max_strain)
    }

    /// The strain rate of the model runs: the flag's, or compare's and calibrate's default.
    pub fn rate(&self) -> f64 {
        self.strain_rate.unwrap_or(DEFAULT_STRAIN_RATE)
    }

    /// How each model run goes, in `precision` with the run flags' seed.
    pub fn settings(&self, run: &RunArgs, precision: Precision) -> RunSettings {
        RunSettings {
            strain_rate: self.rate(),
            output_every: self.output_every,
            precision,
            seed: run.seed,
        }
    }
}

/// Flags of `dem-cli compare` (and of `calibrate`, which adds the fit's).
#[derive(clap::Args, Debug, Clone, Serialize, Deserialize)]
#[command(allow_negative_numbers = true)]
pub struct CompareArgs {
    /// The campaign, the model runs and the output.
    #[command(flatten)]
    #[serde(flatten)]
    pub campaign: CampaignArgs,
    /// Largest axial strain of the runs behind a scalar table's properties (curves go as far
    /// as the measurement; diagnose, which reads curves only, has no such flag).
    #[arg(long, default_value_t = DEFAULT_MAX_STRAIN)]
    pub max_strain: f64,
}

/// Checks the run flags shared by `compare` and `sweep`.
pub fn check_rates(strain_rate: f64, output_every: f64, max_strain: f64) -> Result<()> {
    if !(strain_rate.is_finite() && strain_rate > 0.0 && strain_rate <= 1000.0) {
        return Err(CliError::bad(
            "--strain-rate (1/s)",
            strain_rate,
            "(0, 1000]",
        ));
    }
    if !(max_strain > 0.0 && max_strain <= 0.5) {
        return Err(CliError::bad("--max-strain", max_strain, "(0, 0.5]"));
    }
    if !(output_every > 0.0 && output_every <= max_strain / 10.0) {
        return Err(CliError::bad(
            "--output-every",
            output_every,
            &format!("(0, {}] (at least 10 points)", max_strain / 10.0),
        ));
    }
    Ok(())
}

/// Runs the comparison.
pub fn run(a: &CompareArgs) -> Result<()> {
    let c = &a.campaign;
    let max_strain = a.max_strain;
    c.validate(max_strain)?;
    c.setup.run.validate()?;
    let model = c.setup.model.resolve()?;
    // Every file is read and checked before anything runs or any folder is made.
    let measured = campaign::read_all(&c.measured, &c.tests)?;
    let has_twhc = measured.iter().any(|m| matches!(m, Measured::Twhc(_)));
    crate::compare::twhc::check_flags(&measured, &c.setup.specimen)?;
    let dir = output_dir(c.setup.output.out.as_ref(), "compare")?;
    let specs = c
        .setup
        .specimen
        .replicas(&model, &c.setup.run, c.replicas.count)?;
    crate::compare::twhc::check_specimens(&measured, &specs, &c.setup.specimen.specimen)?;
    let settings = c.settings(&c.setup.run, c.setup.kernel.precision);
    // The files' sums as the run read them.
    let record = crate::output::record::record(a, &c.measured, &specs)?;
    let pool = crate::args::thread_pool(c.setup.run.threads)?;
    crate::progress::note(&format!(
        "running the model for {} test(s) on {} specimen(s), {} run(s) at a time",
        measured.len(),
        specs.len(),
        c.setup
            .run
            .threads
            .min((measured.len() * specs.len()).max(1))
    ));
    let annuli = if has_twhc {
        crate::compare::twhc::annuli(&c.setup.specimen, &model, &c.setup.run, specs.len())?
    } else {
        Vec::new()
    };
    let bar = crate::progress::counter(
        crate::compare::campaign_runs(&measured, specs.len()),
        "model runs",
    );
    let outcomes = run_campaign(
        &measured,
        &specs,
        &annuli,
        &model,
        &settings,
        max_strain,
        false,
        &pool,
        &|| bar.inc(1),
    )?;
    bar.finish_and_clear();
    let settings_json = serde_json::json!({
        "dem_version": crate::output::summary::DEM_VERSION,
        "strain_rate_per_s": c.rate(),
        "output_every": c.output_every,
        "max_strain_scalar_runs": max_strain,
        "precision": c.setup.kernel.precision.name(),
        "threads": c.setup.run.threads,
        "seed": c.setup.run.seed,
        "particles": specs[0].disks.len(),
        "porosity": crate::compare::mean_porosity(&specs),
        "replicas": specs.len(),
        "specimen": if c.setup.specimen.specimen.is_empty() {
            "packed by this run".to_string()
        } else {
            c.setup.specimen.specimen.iter().map(|p| p.display().to_string()).collect::<Vec<_>>().join(", ")
        },
        "measured": c.measured.iter().map(|p| p.display().to_string()).collect::<Vec<_>>(),
        "twhc": has_twhc.then(|| serde_json::json!({
            "outer_mm": crate::compare::twhc::OUTER_MM,
            "borehole_mm": crate::compare::twhc::BOREHOLE_MM,
            "pressure_rate_mpa_per_s": crate::lab::twhc::DEFAULT_PRESSURE_RATE,
            "particles": annuli.first().map_or(0, |s| s.disks.len()),
        })),
        "model": model,
    });
    let (mut rep, plots) = build_report(&measured, &outcomes, &model, &specs, settings_json, true)?;
    rep.record = crate::output::record::keys(&record);
    let json = report::write_folder(&dir, &rep, &plots, &measured)?;
    if c.setup.output.json {
        println!("{json}");
    } else {
        print!("{}", report::table(&rep));
        for n in crate::compare::peak::unreached_notes(&measured) {
            println!("note: {n}");
        }
        println!(
            "wrote {}/{{report.html, report.json}} and {} plot(s)",
            dir.display(),
            plots.len()
        );
    }
    Ok(())
}
