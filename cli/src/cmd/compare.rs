//! `dem-cli compare`: runs the model through every measured test and reports where it fails.

use crate::args::{create_dir, output_dir, ModelArgs, RunArgs, SpecimenArgs};
use crate::cmd::triaxial::{DEFAULT_MAX_STRAIN, DEFAULT_STRAIN_RATE};
use crate::compare::campaign::{self, Measured, Property};
use crate::compare::{compare_curve, model_max_strain, report, run_test, RunSettings};
use crate::error::{CliError, Result};
use crate::lab::triaxial::{summarise, TriaxialResult};
use crate::output::atomic;
use rayon::prelude::*;
use std::collections::HashSet;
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

/// What one test's model run gave.
enum Outcome {
    Curve(TriaxialResult),
    Scalar(Option<TriaxialResult>),
}

/// Runs the comparison.
pub fn run(a: &CompareArgs) -> Result<()> {
    check_rates(a.strain_rate, a.output_every, a.max_strain)?;
    a.run.validate()?;
    let model = a.model.resolve()?;
    // Every file is read and checked before anything runs or any folder is made.
    let mut measured: Vec<Measured> = Vec::new();
    let mut names = HashSet::new();
    for f in &a.measured {
        for m in campaign::read(f)? {
            if !names.insert(m.name().to_string()) {
                return Err(CliError::Input(format!(
                    "{}:{}: column 1 (test): test {:?} appears in two files; test names must be unique",
                    m.origin().file,
                    m.origin().line,
                    m.name()
                )));
            }
            measured.push(m);
        }
    }
    if !a.tests.is_empty() {
        for t in &a.tests {
            if !names.contains(t.as_str()) {
                let mut all: Vec<&str> = measured.iter().map(|m| m.name()).collect();
                all.sort_unstable();
                return Err(CliError::bad(
                    "--test",
                    t,
                    &format!("one of {}", all.join(", ")),
                ));
            }
        }
        measured.retain(|m| a.tests.iter().any(|t| t == m.name()));
    }
    if let Some(Measured::Twhc(t)) = measured.iter().find(|m| matches!(m, Measured::Twhc(_))) {
        return Err(CliError::Input(format!(
            "{}:{}: test {:?} is a twhc test: comparing TWHC convergence is not supported yet \
             (it needs the twhc test command); leave it out with --test",
            t.origin.file, t.origin.line, t.name
        )));
    }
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
    let outcomes: Vec<Outcome> = pool.install(|| {
        measured
            .par_iter()
            .map(|m| match m {
                Measured::Curve(t) => run_test(
                    &spec,
                    &model,
                    &settings,
                    t.confining,
                    model_max_strain(t),
                    false,
                )
                .map(Outcome::Curve),
                Measured::Scalar(t) => {
                    // The bulk density needs no run; anything else does.
                    let needs = t.properties.iter().any(|p| p.0 != Property::BulkDensity);
                    if needs {
                        run_test(&spec, &model, &settings, t.confining, a.max_strain, true)
                            .map(|r| Outcome::Scalar(Some(r)))
                    } else {
                        Ok(Outcome::Scalar(None))
                    }
                }
                Measured::Twhc(_) => unreachable_twhc(),
            })
            .collect::<Result<Vec<_>>>()
    })?;
    let bulk_density = model.density * (1.0 - spec.porosity);
    let mut tests = Vec::new();
    let mut plots = Vec::new();
    for (k, (m, o)) in measured.iter().zip(&outcomes).enumerate() {
        match (m, o) {
            (Measured::Curve(t), Outcome::Curve(r)) => {
                let c = compare_curve(t, &r.curve);
                let name = report::plot_name(k, &t.name);
                plots.push((name.clone(), report::curve_svg(t, &c, &r.curve)));
                tests.push(report::curve_test(t, &c, Some(name)));
            }
            (Measured::Scalar(t), Outcome::Scalar(r)) => {
                let s = r.as_ref().map(|r| summarise(&r.curve));
                tests.push(report::scalar_test(t, |p| match (p, s) {
                    (Property::BulkDensity, _) => bulk_density,
                    (_, None) => 0.0,
                    (Property::PeakDeviatoric, Some(s)) => s.peak_q,
                    (Property::StrainAtPeak, Some(s)) => s.strain_at_peak,
                    (Property::YoungsModulus, Some(s)) => s.youngs_modulus,
                    (Property::PoissonRatio, Some(s)) => s.poisson_ratio,
                    (Property::ResidualDeviatoric, Some(s)) => s.residual_q,
                }));
            }
            _ => return Err(CliError::Other("internal: outcome of another test".into())),
        }
    }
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
    let rep = report::assemble(tests, settings_json);
    let json = serde_json::to_string_pretty(&rep).map_err(|e| CliError::Other(e.to_string()))?;
    create_dir(&dir)?;
    for (name, svg) in &plots {
        atomic::write(&dir.join(name), svg.as_bytes())?;
    }
    atomic::write(&dir.join("report.json"), format!("{json}\n").as_bytes())?;
    atomic::write(
        &dir.join("report.html"),
        report::html(&rep, &measured).as_bytes(),
    )?;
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

/// TWHC tests are refused before the runs start.
fn unreachable_twhc() -> Result<Outcome> {
    Err(CliError::Input(
        "comparing TWHC convergence is not supported yet".into(),
    ))
}
