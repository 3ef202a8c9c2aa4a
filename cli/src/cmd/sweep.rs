//! `dem-cli sweep`: one micro-parameter over several values, the same test for each (in
//! parallel), the curves overlaid and peak q, modulus and strain at peak tabulated against it.

use crate::args::{create_dir, output_dir, ModelArgs, RunArgs, SpecimenArgs};
use crate::cmd::compare::check_rates;
use crate::cmd::triaxial::{DEFAULT_MAX_STRAIN, DEFAULT_STRAIN_RATE};
use crate::compare::{run_test, RunSettings};
use crate::error::{CliError, Result};
use crate::lab::triaxial::{summarise, CurveSummary, TriaxialResult};
use crate::output::{atomic, csv, plot};
use rayon::prelude::*;
use serde::Serialize;
use std::fmt::Write as _;
use std::path::PathBuf;

/// Most values in one sweep.
pub const MAX_VALUES: usize = 32;

/// Flags of `dem-cli sweep`.
#[derive(clap::Args, Debug, Clone)]
#[command(allow_negative_numbers = true)]
pub struct SweepArgs {
    /// The parameter and its values, e.g. `kratio=0.5,1,1.5`; `emod+pb_emod=500,1000` sets
    /// both names to each value. Units as in --set (MPa, degrees).
    #[arg(long, value_name = "NAME=V1,V2,...")]
    pub param: String,
    /// Confining stress, MPa (0: uniaxial).
    #[arg(long, value_name = "MPA", default_value_t = 0.0)]
    pub confining: f64,
    /// Axial strain rate, 1/s.
    #[arg(long, value_name = "1/S", default_value_t = DEFAULT_STRAIN_RATE)]
    pub strain_rate: f64,
    /// Stop at this axial strain even before the residual stage.
    #[arg(long, default_value_t = DEFAULT_MAX_STRAIN)]
    pub max_strain: f64,
    /// Axial strain between curve points (fraction).
    #[arg(long, default_value_t = 1e-4)]
    pub output_every: f64,
    /// Output folder (default: a new `sweep-NAME`).
    #[arg(long, value_name = "DIR")]
    pub out: Option<PathBuf>,
    /// Print sweep.json on stdout instead of the table.
    #[arg(long)]
    pub json: bool,
    /// The material the parameter is varied on.
    #[command(flatten)]
    pub model: ModelArgs,
    /// Precision, threads (values run in parallel, one thread each), seed.
    #[command(flatten)]
    pub run: RunArgs,
    /// The specimen, loaded or packed (one for every value).
    #[command(flatten)]
    pub specimen: SpecimenArgs,
}

/// One row of the sweep table.
#[derive(Debug, Clone, Serialize)]
pub struct SweepRow {
    /// The parameter's value.
    pub value: f64,
    /// Peak deviatoric stress, MPa.
    pub peak_deviatoric_mpa: f64,
    /// Axial strain at peak.
    pub axial_strain_at_peak: f64,
    /// Secant Young's modulus at 50 % of peak, MPa.
    pub youngs_modulus_mpa: f64,
    /// Poisson's ratio at the same point.
    pub poisson_ratio: f64,
    /// Residual deviatoric stress, MPa.
    pub residual_deviatoric_mpa: f64,
    /// Why the run stopped.
    pub stop_reason: String,
}

/// `sweep.json`.
#[derive(Debug, Clone, Serialize)]
pub struct SweepReport {
    /// The parameter name(s), `+`-joined.
    pub param: String,
    /// Confining stress, MPa.
    pub confining_mpa: f64,
    /// One row per value, in the order given.
    pub rows: Vec<SweepRow>,
    /// Settings and the base model.
    pub settings: serde_json::Value,
}

/// Parses `NAME=v1,v2,...` into the names and the values.
pub fn parse_param(s: &str) -> Result<(Vec<String>, Vec<f64>)> {
    let accepted = "NAME=V1,V2,... with a model parameter name (or NAME+NAME) and numbers";
    let (names, values) = s
        .split_once('=')
        .ok_or_else(|| CliError::bad("--param", s, accepted))?;
    let names: Vec<String> = names.split('+').map(|n| n.trim().to_string()).collect();
    let mut vs = Vec::new();
    for v in values.split(',') {
        let x: f64 = v
            .trim()
            .parse()
            .map_err(|_| CliError::bad("--param value", v, "a number"))?;
        vs.push(x);
    }
    if vs.is_empty() || vs.len() > MAX_VALUES {
        return Err(CliError::bad(
            "--param",
            s,
            &format!("1 to {MAX_VALUES} values"),
        ));
    }
    Ok((names, vs))
}

fn row(value: f64, s: &CurveSummary, r: &TriaxialResult) -> SweepRow {
    SweepRow {
        value,
        peak_deviatoric_mpa: s.peak_q / 1e6,
        axial_strain_at_peak: s.strain_at_peak,
        youngs_modulus_mpa: s.youngs_modulus / 1e6,
        poisson_ratio: s.poisson_ratio,
        residual_deviatoric_mpa: s.residual_q / 1e6,
        stop_reason: r.stop_reason.to_string(),
    }
}

/// Runs the sweep.
pub fn run(a: &SweepArgs) -> Result<()> {
    check_rates(a.strain_rate, a.output_every, a.max_strain)?;
    if !(a.confining.is_finite() && (0.0..=1000.0).contains(&a.confining)) {
        return Err(CliError::bad("--confining (MPa)", a.confining, "[0, 1000]"));
    }
    a.run.validate()?;
    let base = a.model.resolve()?;
    let (names, values) = parse_param(&a.param)?;
    let mut models = Vec::new();
    for &v in &values {
        let mut m = base;
        for n in &names {
            m.set(n, v)
                .map_err(|e| CliError::Input(format!("--param: {e}")))?;
        }
        models.push(m);
    }
    let label = names.join("+");
    let dir = output_dir(a.out.as_ref(), &format!("sweep-{label}"))?;
    let (spec, _) = a.specimen.obtain(&base, &a.run)?;
    let settings = RunSettings {
        strain_rate: a.strain_rate,
        output_every: a.output_every,
        precision: a.run.precision,
        seed: a.run.seed,
    };
    let pool = crate::args::thread_pool(a.run.threads)?;
    eprintln!(
        "sweeping {label} over {} value(s), {} at a time",
        values.len(),
        a.run.threads.min(values.len())
    );
    let confining = a.confining * 1e6;
    let results: Vec<TriaxialResult> = pool.install(|| {
        models
            .par_iter()
            .map(|m| run_test(&spec, m, &settings, confining, a.max_strain, true))
            .collect::<Result<Vec<_>>>()
    })?;
    let rows: Vec<SweepRow> = values
        .iter()
        .zip(&results)
        .map(|(&v, r)| row(v, &summarise(&r.curve), r))
        .collect();
    let kind = if a.confining == 0.0 {
        "uniaxial"
    } else {
        "triaxial"
    };
    let report = SweepReport {
        param: label.clone(),
        confining_mpa: a.confining,
        rows,
        settings: serde_json::json!({
            "test": kind,
            "strain_rate_per_s": a.strain_rate,
            "max_strain": a.max_strain,
            "output_every": a.output_every,
            "precision": a.run.precision.name(),
            "threads": a.run.threads,
            "seed": a.run.seed,
            "particles": spec.disks.len(),
            "porosity": spec.porosity,
            "base_model": base,
        }),
    };
    // The table, the curves as a campaign (so any value can be compared with `compare`), and
    // the two figures.
    let mut table = format!(
        "{label},peak_deviatoric_mpa,axial_strain_at_peak,youngs_modulus_mpa,poisson_ratio,residual_deviatoric_mpa,stop_reason\n"
    );
    for r in &report.rows {
        let _ = writeln!(
            table,
            "{},{},{},{},{},{},{}",
            r.value,
            r.peak_deviatoric_mpa,
            r.axial_strain_at_peak,
            r.youngs_modulus_mpa,
            r.poisson_ratio,
            r.residual_deviatoric_mpa,
            r.stop_reason
        );
    }
    let mut curves = String::from(csv::TRIAXIAL_HEADER);
    curves.push('\n');
    for (&v, r) in values.iter().zip(&results) {
        let text = csv::triaxial_curve(&format!("{label}={v}"), kind, a.confining, &r.curve);
        curves.push_str(text.split_once('\n').map_or("", |x| x.1));
    }
    let json = serde_json::to_string_pretty(&report).map_err(|e| CliError::Other(e.to_string()))?;
    let overlay = overlay_svg(&report, &values, &results, kind);
    let trend = trend_svg(&report, kind);
    create_dir(&dir)?;
    atomic::write(&dir.join("sweep.csv"), table.as_bytes())?;
    atomic::write(&dir.join("sweep.json"), format!("{json}\n").as_bytes())?;
    atomic::write(&dir.join("curves.csv"), curves.as_bytes())?;
    atomic::write(&dir.join("overlay.svg"), overlay.as_bytes())?;
    atomic::write(&dir.join("trend.svg"), trend.as_bytes())?;
    if a.json {
        println!("{json}");
    } else {
        println!(
            "{:>12} {:>12} {:>14} {:>10} {:>8} {:>14}",
            label, "peak q MPa", "strain at peak", "E MPa", "nu", "residual MPa"
        );
        for r in &report.rows {
            println!(
                "{:>12} {:>12.3} {:>14.5} {:>10.0} {:>8.3} {:>14.3}",
                r.value,
                r.peak_deviatoric_mpa,
                r.axial_strain_at_peak,
                r.youngs_modulus_mpa,
                r.poisson_ratio,
                r.residual_deviatoric_mpa
            );
        }
        println!(
            "wrote {}/{{sweep.csv, sweep.json, curves.csv, overlay.svg, trend.svg}}",
            dir.display()
        );
    }
    Ok(())
}

/// Every value's q curve on one chart.
fn overlay_svg(r: &SweepReport, values: &[f64], results: &[TriaxialResult], kind: &str) -> String {
    let pts: Vec<Vec<(f64, f64)>> = results
        .iter()
        .map(|res| {
            res.curve
                .iter()
                .map(|p| (p.axial_strain, p.q() / 1e6))
                .collect()
        })
        .collect();
    let labels: Vec<String> = values
        .iter()
        .map(|v| format!("{} = {v}", r.param))
        .collect();
    let series: Vec<plot::Series> = pts
        .iter()
        .zip(&labels)
        .map(|(p, l)| plot::Series {
            label: l,
            points: p,
            axis: plot::Axis::Left,
            dashed: false,
        })
        .collect();
    let title = format!(
        "sweep of {}: {kind} test at {} MPa confining",
        r.param, r.confining_mpa
    );
    plot::svg(&plot::Chart {
        title: &title,
        x_label: "axial strain (-)",
        y_left: "deviatoric stress q (MPa)",
        y_right: None,
        series: &series,
        bands: &[],
    })
}

/// Peak q (left) and Young's modulus (right) against the value.
fn trend_svg(r: &SweepReport, kind: &str) -> String {
    let peak: Vec<(f64, f64)> = r
        .rows
        .iter()
        .map(|x| (x.value, x.peak_deviatoric_mpa))
        .collect();
    let modulus: Vec<(f64, f64)> = r
        .rows
        .iter()
        .map(|x| (x.value, x.youngs_modulus_mpa))
        .collect();
    let series = [
        plot::Series {
            label: "peak q (MPa)",
            points: &peak,
            axis: plot::Axis::Left,
            dashed: false,
        },
        plot::Series {
            label: "Young's modulus, secant at 50 % (MPa, right axis)",
            points: &modulus,
            axis: plot::Axis::Right,
            dashed: true,
        },
    ];
    let title = format!(
        "{}: peak q and modulus, {kind} at {} MPa",
        r.param, r.confining_mpa
    );
    plot::svg(&plot::Chart {
        title: &title,
        x_label: &r.param,
        y_left: "peak q (MPa)",
        y_right: Some("Young's modulus (MPa)"),
        series: &series,
        bands: &[],
    })
}
