//! `dem-cli sweep`: one micro-parameter over several values, the same test for each (in
//! parallel), the curves overlaid and peak q, modulus and strain at peak tabulated against it;
//! and its `dem-cli resume`.
//!
//! The sweep is checkpointed into its output folder: `checkpoint.bin` holds the job (every
//! value's model, the settings, the specimen itself), and each value has its own part,
//! `checkpoint-value-K.bin`, holding its running test (world and driver, as a triaxial run's
//! checkpoint) or, once it has finished, its curve. Values are independent, so any mix of
//! parts a kill leaves is a state to resume from; a resumed sweep writes the same bytes as one
//! never stopped. A value that goes unstable is kept as far as it is valid and does not stop
//! the others; the sweep then exits with code 3.

use crate::args::{output_dir, JobArgs};
use crate::checkpoint::{self, Checkpoint};
use crate::cmd::compare::check_rates;
use crate::error::{CliError, Result};
use crate::exec::sweep_value::{part, Finished, Outcome, Progress, ValueTask};
use crate::exec::{self, Task};
use crate::lab::triaxial::{summarise, Controls, CurvePoint, Test, TriaxialConfig};
use crate::lab::Precision;
use crate::model::Model;
use crate::output::{atomic, create_dir, csv, plot};
use crate::specimen::Specimen;
use serde::{Deserialize, Serialize};
use std::path::Path;

/// Most values in one sweep.
pub const MAX_VALUES: usize = 32;

/// Flags of `dem-cli sweep`.
#[derive(clap::Args, Debug, Clone, Serialize, Deserialize)]
#[command(allow_negative_numbers = true)]
pub struct SweepArgs {
    /// The parameter and its values, e.g. `kratio=0.5,1,1.5`; `emod+pb_emod=500,1000` sets
    /// both names to each value. Units as in --set (MPa, degrees).
    #[arg(long, value_name = "NAME=V1,V2,...")]
    pub param: String,
    /// Confining stress, MPa (0: uniaxial).
    #[arg(long, value_name = "MPA", default_value_t = 0.0)]
    pub confining: f64,
    /// The loading rate and drive, the strain reached, the curve's spacing.
    #[command(flatten)]
    #[serde(flatten)]
    pub load: crate::cmd::triaxial::LoadingArgs,
    /// Output folder, the model and its run, checkpoints (each value's, every STEPS of its
    /// own steps).
    #[command(flatten)]
    #[serde(flatten)]
    pub job: JobArgs,
}

/// One row of the sweep table.
#[derive(Debug, Clone, Serialize)]
pub struct SweepRow {
    /// The parameter's value.
    pub value: f64,
    /// Peak deviatoric stress, MPa (None, left out of the JSON and empty in CSV, when the value
    /// recorded no curve point: it went unstable before loading).
    #[serde(skip_serializing_if = "Option::is_none")]
    pub peak_deviatoric_mpa: Option<f64>,
    /// Axial strain at peak (None as above).
    #[serde(skip_serializing_if = "Option::is_none")]
    pub axial_strain_at_peak: Option<f64>,
    /// Secant Young's modulus at 50 % of peak, MPa (None also when the curve never reached
    /// half its peak after its first point, so no secant exists).
    #[serde(skip_serializing_if = "Option::is_none")]
    pub youngs_modulus_mpa: Option<f64>,
    /// Poisson's ratio at the same point (None with the modulus).
    #[serde(skip_serializing_if = "Option::is_none")]
    pub poisson_ratio: Option<f64>,
    /// Residual deviatoric stress, MPa (None as the peak).
    #[serde(skip_serializing_if = "Option::is_none")]
    pub residual_deviatoric_mpa: Option<f64>,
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
    /// Whether every value ran to its end: false when a value went unstable (its row and
    /// curve end where it did) or the sweep was interrupted (then only the values begun have
    /// rows).
    pub complete: bool,
    /// `complete`, or which values end early, why, and what to do.
    pub status: String,
    /// One row per value (begun), in the order given.
    pub rows: Vec<SweepRow>,
    /// Settings and the base model.
    pub settings: serde_json::Value,
    /// The sweep's record of its run (crate::output::record), for `dem-cli rerun`.
    #[serde(flatten)]
    pub record: serde_json::Map<String, serde_json::Value>,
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

/// Everything a sweep needs, saved in its checkpoint so that `resume` needs nothing else.
#[derive(Debug, Clone, Serialize, Deserialize)]
struct Job {
    /// The parameter name(s), `+`-joined.
    label: String,
    /// `triaxial` or `uniaxial`.
    kind: String,
    confining_mpa: f64,
    values: Vec<f64>,
    /// The model of each value.
    models: Vec<Model>,
    base: Model,
    /// The test of every value (one thread each).
    cfg: TriaxialConfig,
    controls: Controls,
    /// Values run at a time.
    threads: usize,
    precision: Precision,
    json: bool,
    /// The specimen file's text (exact: it round-trips bit for bit).
    specimen: String,
    checkpoint_every: u64,
    /// sweep.json's record of the run (crate::output::record), made at the start.
    record: String,
}

/// Runs the sweep.
pub fn run(a: &SweepArgs) -> Result<()> {
    let (strain_rate, loading) = a.load.resolve(false)?;
    check_rates(strain_rate, a.load.output_every, a.load.max_strain)?;
    if !(a.confining.is_finite() && (0.0..=1000.0).contains(&a.confining)) {
        return Err(CliError::bad("--confining (MPa)", a.confining, "[0, 1000]"));
    }
    a.job.setup.run.validate()?;
    a.job.control.validate()?;
    let base = a.job.setup.model.resolve()?;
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
    let dir = output_dir(a.job.setup.output.out.as_ref(), &format!("sweep-{label}"))?;
    let (spec, _) = a.job.setup.specimen.obtain(&base, &a.job.setup.run)?;
    let job = Job {
        kind: if a.confining == 0.0 {
            "uniaxial"
        } else {
            "triaxial"
        }
        .to_string(),
        label,
        confining_mpa: a.confining,
        values,
        models,
        base,
        cfg: TriaxialConfig {
            confining: a.confining * 1e6,
            strain_rate,
            max_strain: a.load.max_strain,
            output_every: a.load.output_every,
            threads: 1,
            seed: a.job.setup.run.seed,
            snapshots: 0,
            cycles: Default::default(),
            loading,
        },
        controls: Controls {
            dt_safety: a.job.control.dt_safety,
            ..Controls::default()
        },
        threads: a.job.setup.run.threads,
        precision: a.job.setup.kernel.precision,
        json: a.job.setup.output.json,
        specimen: spec.to_text(),
        checkpoint_every: a.job.control.checkpoint_every,
        record: crate::output::record::record(a, &[], std::slice::from_ref(&spec))?,
    };
    // Every value's test is built before the folder appears, so that what a test refuses (a
    // specimen of the wrong shape, a world beyond the memory) is refused before any output.
    for m in &job.models {
        match job.precision {
            Precision::F32 => drop(Test::<f32>::new(&spec, m, &job.cfg, job.controls)?),
            Precision::F64 => drop(Test::<f64>::new(&spec, m, &job.cfg, job.controls)?),
        }
    }
    create_dir(&dir)?;
    checkpoint::write(
        &dir,
        &Checkpoint {
            command: "sweep".into(),
            step: 0,
            config: checkpoint::encode(&job)?,
            world: Vec::new(),
            driver: Vec::new(),
        },
    )?;
    crate::progress::note(&format!(
        "sweeping {} over {} value(s), {} at a time",
        job.label,
        job.values.len(),
        job.threads.min(job.values.len())
    ));
    let fresh = job.values.iter().map(|_| None).collect();
    execute(&dir, &job, &spec, fresh)
}

/// Continues the sweep checkpointed in `dir` (called by `dem-cli resume`).
pub fn resume(dir: &Path, c: Checkpoint) -> Result<()> {
    let job: Job = checkpoint::decode(&c.config, "configuration")?;
    let spec = Specimen::parse(&job.specimen, "the checkpoint's specimen")?;
    checkpoint::clean_temporaries(dir)?;
    // Every part is read (and its checksum checked) before any value runs.
    let mut prior = Vec::with_capacity(job.values.len());
    for k in 0..job.values.len() {
        prior.push(checkpoint::read_part::<Progress>(dir, &part(k))?);
    }
    let done = prior
        .iter()
        .filter(|p| matches!(p, Some(Progress::Finished(_))))
        .count();
    crate::progress::note(&format!(
        "resuming sweep of {} in {}: {done} of {} value(s) finished",
        job.label,
        dir.display(),
        job.values.len()
    ));
    execute(dir, &job, &spec, prior)
}

fn execute(dir: &Path, job: &Job, spec: &Specimen, prior: Vec<Option<Progress>>) -> Result<()> {
    crate::interrupt::install();
    let pool = crate::args::thread_pool(job.threads)?;
    // The values that have ended are read back; the others are one batch of the executor.
    let mut outcomes: Vec<Option<Outcome>> = Vec::with_capacity(job.values.len());
    let mut tasks = Vec::new();
    for (k, p) in prior.into_iter().enumerate() {
        let prior = match p {
            Some(Progress::Finished(f)) => {
                outcomes.push(Some(Outcome::Done(f)));
                continue;
            }
            Some(Progress::Running(c)) => Some(c),
            None => None,
        };
        outcomes.push(None);
        tasks.push(Task::Sweep(ValueTask {
            k,
            model: job.models[k],
            cfg: job.cfg,
            controls: job.controls,
            precision: job.precision,
            checkpoint_every: job.checkpoint_every,
            dir: dir.to_path_buf(),
            prior,
        }));
    }
    let ks: Vec<usize> = (0..outcomes.len())
        .filter(|&k| outcomes[k].is_none())
        .collect();
    let watch = Finishing { dir, job, ks: &ks };
    let on = exec::Specimens {
        specs: std::slice::from_ref(spec),
        annuli: &[],
    };
    for (k, out) in ks.iter().zip(exec::run_batch(&pool, on, &tasks, &watch)?) {
        match out {
            exec::Output::Sweep(o) => outcomes[*k] = Some(o),
            _ => {
                return Err(CliError::Other(
                    "internal: a sweep's run of a campaign".into(),
                ))
            }
        }
    }
    let outcomes: Vec<Outcome> = outcomes
        .into_iter()
        .map(|o| o.unwrap_or(Outcome::NotStarted))
        .collect();
    let interrupted = outcomes
        .iter()
        .filter(|o| !matches!(o, Outcome::Done(_)))
        .count();
    let mut rows = Vec::new();
    let mut curves = Vec::new();
    let mut unstable = Vec::new();
    for (k, o) in outcomes.iter().enumerate() {
        let f = match o {
            Outcome::Done(f) | Outcome::Interrupted(f) => f,
            Outcome::NotStarted => continue,
        };
        let v = job.values[k];
        if let Some(m) = &f.unstable {
            unstable.push(format!("{}={v}: {m}", job.label));
        }
        rows.push(row(v, f));
        curves.push((v, f.curve.as_slice()));
    }
    let n = job.values.len();
    let (complete, status) = if interrupted > 0 {
        (
            false,
            format!(
                "interrupted with {} of {n} value(s) finished; continue with `dem-cli resume {}`",
                n - interrupted,
                dir.display()
            ),
        )
    } else if !unstable.is_empty() {
        (
            false,
            format!(
                "{} of {n} value(s) went unstable (their rows and curves end there): {}",
                unstable.len(),
                unstable.join(" | ")
            ),
        )
    } else {
        (true, "complete".to_string())
    };
    let report = write_outputs(dir, job, spec, rows, &curves, complete, status.clone())?;
    if interrupted > 0 {
        return Err(CliError::Interrupted(status));
    }
    // Ended, to a stop rule or unstable, every value: nothing is left to resume.
    for k in 0..n {
        checkpoint::remove_part(dir, &part(k))?;
    }
    checkpoint::remove(dir)?;
    print_table(dir, job, &report)?;
    if !unstable.is_empty() {
        return Err(CliError::Unstable(status));
    }
    Ok(())
}

/// Records each value as its test ends: its part of the checkpoint, a line on stderr.
struct Finishing<'a> {
    dir: &'a Path,
    job: &'a Job,
    /// The value of each run of the batch.
    ks: &'a [usize],
}

impl exec::Watch for Finishing<'_> {
    fn after(&self, i: usize, out: &exec::Output) -> Result<()> {
        let exec::Output::Sweep(Outcome::Done(f)) = out else {
            return Ok(());
        };
        let (job, k) = (self.job, self.ks[i]);
        checkpoint::write_part(self.dir, &part(k), &Progress::Finished(f.clone()))?;
        crate::progress::note(&format!(
            "  {}={}: {}",
            job.label,
            job.values[k],
            match &f.unstable {
                None => format!("peak q {:.3} MPa", summarise(&f.curve).peak_q / 1e6),
                Some(_) => "unstable (the curve ends there)".to_string(),
            }
        ));
        Ok(())
    }
}

fn row(value: f64, f: &Finished) -> SweepRow {
    let s = summarise(&f.curve);
    // summarise reports 0 for what it could not measure; a row must not show that as data.
    let any = (!f.curve.is_empty()).then_some(());
    let secant = any.filter(|_| s.youngs_modulus > 0.0);
    SweepRow {
        value,
        peak_deviatoric_mpa: any.map(|_| s.peak_q / 1e6),
        axial_strain_at_peak: any.map(|_| s.strain_at_peak),
        youngs_modulus_mpa: secant.map(|_| s.youngs_modulus / 1e6),
        poisson_ratio: secant.map(|_| s.poisson_ratio),
        residual_deviatoric_mpa: any.map(|_| s.residual_q / 1e6),
        stop_reason: f.stop_reason.clone(),
    }
}

/// A CSV cell: the number, or empty where nothing was measured.
fn cell(x: Option<f64>) -> String {
    x.map_or(String::new(), |v| v.to_string())
}

/// A cell of the printed table, `-` where nothing was measured.
fn shown(x: Option<f64>, width: usize, decimals: usize) -> String {
    x.map_or(format!("{:>width$}", "-"), |v| {
        format!("{v:>width$.decimals$}")
    })
}

/// The table, the curves as a campaign (so any value can be compared with `compare`), and the
/// two figures.
fn write_outputs(
    dir: &Path,
    job: &Job,
    spec: &Specimen,
    rows: Vec<SweepRow>,
    curves: &[(f64, &[CurvePoint])],
    complete: bool,
    status: String,
) -> Result<SweepReport> {
    let (label, kind) = (&job.label, job.kind.as_str());
    let report = SweepReport {
        param: label.clone(),
        confining_mpa: job.confining_mpa,
        complete,
        status,
        rows,
        settings: with_loading(
            serde_json::json!({
                "dem_version": crate::output::summary::DEM_VERSION,
                "test": kind,
                "strain_rate_per_s": job.cfg.strain_rate,
                "max_strain": job.cfg.max_strain,
                "output_every": job.cfg.output_every,
                "dt_safety": job.controls.dt_safety,
                "precision": job.precision,
                "threads": job.threads,
                "seed": job.cfg.seed,
                "particles": spec.disks.len(),
                "porosity": spec.porosity,
                "base_model": job.base,
            }),
            job.cfg.loading,
        ),
        record: crate::output::record::keys(&job.record),
    };
    let mut table = csv::Table::new([
        label.as_str(),
        "peak_deviatoric_mpa",
        "axial_strain_at_peak",
        "youngs_modulus_mpa",
        "poisson_ratio",
        "residual_deviatoric_mpa",
        "stop_reason",
    ]);
    for r in &report.rows {
        table.row([
            r.value.to_string(),
            cell(r.peak_deviatoric_mpa),
            cell(r.axial_strain_at_peak),
            cell(r.youngs_modulus_mpa),
            cell(r.poisson_ratio),
            cell(r.residual_deviatoric_mpa),
            r.stop_reason.clone(),
        ]);
    }
    let table = table.into_string();
    let mut curves_csv = csv::Table::with_header(csv::TRIAXIAL_HEADER);
    for &(v, c) in curves {
        let test = format!("{label}={v}");
        csv::triaxial_rows(&mut curves_csv, &test, kind, job.confining_mpa, c);
    }
    let text = curves_csv.into_string();
    let overlay = overlay_svg(&report, curves, kind);
    let trend = trend_svg(&report, kind);
    atomic::write(&dir.join("sweep.csv"), table.as_bytes())?;
    atomic::write_json(&dir.join("sweep.json"), &report)?;
    atomic::write(&dir.join("curves.csv"), text.as_bytes())?;
    atomic::write(&dir.join("overlay.svg"), overlay.as_bytes())?;
    atomic::write(&dir.join("trend.svg"), trend.as_bytes())?;
    Ok(report)
}

fn print_table(dir: &Path, job: &Job, report: &SweepReport) -> Result<()> {
    if job.json {
        let json = crate::output::atomic::pretty_json(report)?;
        println!("{json}");
        return Ok(());
    }
    println!(
        "{:>12} {:>12} {:>14} {:>10} {:>8} {:>14}",
        job.label, "peak q MPa", "strain at peak", "E MPa", "nu", "residual MPa"
    );
    for r in &report.rows {
        println!(
            "{:>12} {} {} {} {} {}",
            r.value,
            shown(r.peak_deviatoric_mpa, 12, 3),
            shown(r.axial_strain_at_peak, 14, 5),
            shown(r.youngs_modulus_mpa, 10, 0),
            shown(r.poisson_ratio, 8, 3),
            shown(r.residual_deviatoric_mpa, 14, 3)
        );
    }
    println!(
        "wrote {}/{{sweep.csv, sweep.json, curves.csv, overlay.svg, trend.svg}}",
        dir.display()
    );
    Ok(())
}

/// Every value's q curve on one chart.
fn overlay_svg(r: &SweepReport, curves: &[(f64, &[CurvePoint])], kind: &str) -> String {
    let pts: Vec<Vec<(f64, f64)>> = curves
        .iter()
        .map(|(_, c)| c.iter().map(|p| (p.axial_strain, p.q() / 1e6)).collect())
        .collect();
    let labels: Vec<String> = curves
        .iter()
        .map(|(v, _)| format!("{} = {v}", r.param))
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
        .filter_map(|x| x.peak_deviatoric_mpa.map(|y| (x.value, y)))
        .collect();
    let modulus: Vec<(f64, f64)> = r
        .rows
        .iter()
        .filter_map(|x| x.youngs_modulus_mpa.map(|y| (x.value, y)))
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
    // A dot at each value run: the lines between them are only a guide.
    plot::svg_marked(
        &plot::Chart {
            title: &title,
            x_label: &r.param,
            y_left: "peak q (MPa)",
            y_right: Some("Young's modulus (MPa)"),
            series: &series,
            bands: &[],
        },
        &plot::Marks {
            points: &[],
            dotted: &[0, 1],
        },
    )
}

/// The settings block with `"loading": "adaptive"` for an adaptive sweep; a fixed-rate sweep's
/// block keeps the bytes it had before there was a choice.
fn with_loading(
    mut v: serde_json::Value,
    loading: crate::lab::triaxial::Loading,
) -> serde_json::Value {
    if loading == crate::lab::triaxial::Loading::Adaptive {
        v["loading"] = loading.name().into();
    }
    v
}
