//! `dem-cli compare`: runs the model through every measured test and reports where it fails.

use crate::args::{output_dir, ModelArgs, RunArgs, SpecimenArgs};
use crate::cmd::triaxial::{DEFAULT_MAX_STRAIN, DEFAULT_STRAIN_RATE};
use crate::compare::{build_report, campaign, report, run_campaign, RunSettings};
use crate::error::{CliError, Result};
use std::path::PathBuf;

/// Flags of `dem-cli compare`.
#[derive(clap::Args, Debug, Clone)]
#[command(allow_negative_numbers = true)]
pub struct CompareArgs {
    /// A campaign (curves) or a scalar table (docs/compare.md); repeatable.
    #[arg(long, value_name = "FILE", required = true)]
    pub measured: Vec<PathBuf>,
    /// Compare only this test (repeatable; default: every test in the files).
    #[arg(long = "test", value_name = "NAME")]
    pub tests: Vec<String>,
    /// Axial strain rate of the model runs, 1/s (a DEM run is not at the lab's rate).
    #[arg(long, value_name = "1/S", default_value_t = DEFAULT_STRAIN_RATE)]
    pub strain_rate: f64,
    /// Axial strain between the model's curve points (fraction).
    #[arg(long, default_value_t = 1e-4)]
    pub output_every: f64,
    /// Largest axial strain of the runs behind scalar properties (curves go as far as the
    /// measurement).
    #[arg(long, default_value_t = DEFAULT_MAX_STRAIN)]
    pub max_strain: f64,
    /// Output folder for report.html, report.json and the plots (default: a new `compare`).
    #[arg(long, value_name = "DIR")]
    pub out: Option<PathBuf>,
    /// Print report.json on stdout instead of the table.
    #[arg(long)]
    pub json: bool,
    /// The material.
    #[command(flatten)]
    pub model: ModelArgs,
    /// Precision, threads (tests run in parallel, one thread each), seed.
    #[command(flatten)]
    pub run: RunArgs,
    /// The specimen, loaded or packed (one for every test).
    #[command(flatten)]
    pub specimen: SpecimenArgs,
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
    check_rates(a.strain_rate, a.output_every, a.max_strain)?;
    a.run.validate()?;
    let model = a.model.resolve()?;
    // Every file is read and checked before anything runs or any folder is made.
    let measured = campaign::read_all(&a.measured, &a.tests)?;
    let dir = output_dir(a.out.as_ref(), "compare")?;
    let (spec, _) = a.specimen.obtain(&model, &a.run)?;
    let settings = RunSettings {
        strain_rate: a.strain_rate,
        output_every: a.output_every,
        precision: a.run.precision,
        seed: a.run.seed,
    };
    let pool = crate::args::thread_pool(a.run.threads)?;
    eprintln!(
        "running the model for {} test(s), {} at a time",
        measured.len(),
        a.run.threads.min(measured.len().max(1))
    );
    let outcomes = run_campaign(&measured, &spec, &model, &settings, a.max_strain, &pool)?;
    let settings_json = serde_json::json!({
        "strain_rate_per_s": a.strain_rate,
        "output_every": a.output_every,
        "max_strain_scalar_runs": a.max_strain,
        "precision": a.run.precision.name(),
        "threads": a.run.threads,
        "seed": a.run.seed,
        "particles": spec.disks.len(),
        "porosity": spec.porosity,
        "specimen": a.specimen.specimen.as_ref().map_or("packed by this run".to_string(), |p| p.display().to_string()),
        "measured": a.measured.iter().map(|p| p.display().to_string()).collect::<Vec<_>>(),
        "model": model,
    });
    let (rep, plots) = build_report(&measured, &outcomes, &model, &spec, settings_json, true)?;
    let json = report::write_folder(&dir, &rep, &plots, &measured)?;
    if a.json {
        println!("{json}");
    } else {
        print!("{}", report::table(&rep));
        println!(
            "wrote {}/{{report.html, report.json}} and {} plot(s)",
            dir.display(),
            plots.len()
        );
    }
    Ok(())
}
