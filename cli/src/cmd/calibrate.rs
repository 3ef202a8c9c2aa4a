//! `dem-cli calibrate`: fits base micro-parameters to a measured campaign with COBYLA, a
//! derivative-free optimiser, minimising compare's overall error (docs/calibration.md).
//!
//! Every evaluation runs the campaign's tests (in parallel, one thread each) on the same
//! specimen and seed, so the error is a deterministic function of the knobs. Each evaluation's
//! result is kept in the checkpoint, keyed by the exact knob values; `dem-cli resume DIR`
//! replays the optimiser from it (the same calls in the same order, answered from the cache)
//! and carries on, so a resumed calibration writes the same bytes as one never stopped.

use crate::args::{
    output_dir, parse_replicas, saved_specimen_flags, specimen_file, write_replicas,
};
use crate::calibrate::{self, Knob, Target};
use crate::checkpoint::{self, Checkpoint};
use crate::cmd::compare::CompareArgs;
use crate::compare::campaign::{self, Measured, Property};
use crate::compare::{build_report, report, Outcome, RunSettings};
use crate::error::{CliError, Result};
use crate::exec::campaign::run_campaign;
use crate::lab::Precision;
use crate::model::Model;
use crate::output::{atomic, create_dir, csv};
use crate::specimen::Specimen;
use serde::{Deserialize, Serialize};
use std::cell::RefCell;
use std::path::Path;

/// Default evaluation budget: enough for COBYLA to settle five knobs (its first simplex takes
/// six evaluations) on a smooth objective.
pub const DEFAULT_BUDGET: usize = 40;
pub use crate::calibrate::MAX_BUDGET;
/// COBYLA's first step, in the unit box: a tenth of each knob's range (a factor of 1.7 for
/// a modulus, 0.3 for kn/ks).
const RHO_BEGIN: f64 = 0.1;
/// COBYLA stops once its steps are this small in the unit box (a 0.5 % change of a modulus).
const X_TOLERANCE: f64 = 1e-3;

/// Flags of `dem-cli calibrate`.
#[derive(clap::Args, Debug, Clone, Serialize, Deserialize)]
#[command(allow_negative_numbers = true)]
pub struct CalibrateArgs {
    /// compare's flags: the campaign, the model runs, the output.
    #[command(flatten)]
    #[serde(flatten)]
    pub compare: CompareArgs,
    /// The parameters to fit, comma-separated (default emod,kratio,pb_ten,pb_coh,fric; emod
    /// moves pb_emod and kratio moves pb_kratio with it). Effects may be named too; every
    /// `--effect NAME[=START]` given here is fitted as well, from START (default 0).
    #[arg(long, value_name = "P1,P2,...", value_delimiter = ',')]
    pub fit: Vec<String>,
    /// Most evaluations (each one runs every test of the campaign).
    #[arg(long, value_name = "N", default_value_t = DEFAULT_BUDGET)]
    pub budget: usize,
    /// End every compression run once its peak is confirmed (the curve 0.1 % of axial strain
    /// below it), about 40 % fewer steps, for campaigns of pre-peak curves and of properties up
    /// to the peak; refused when a measured curve goes past its peak or a residual stress is
    /// measured, since those stages need the post-peak.
    #[arg(long)]
    pub stop_at_peak: bool,
}

/// Everything a calibration needs to start or resume (the checkpoint's configuration).
#[derive(Debug, Clone, Serialize, Deserialize)]
struct Job {
    /// Measurement files, absolute, with a checksum of each (a resume refuses a changed file).
    files: Vec<(String, u64)>,
    tests: Vec<String>,
    knobs: Vec<Knob>,
    start: Model,
    budget: usize,
    strain_rate: f64,
    output_every: f64,
    max_strain: f64,
    #[serde(with = "crate::lab::f32_flag")]
    precision: Precision,
    seed: u64,
    threads: usize,
    /// The replica specimens' text (the runs do not depend on files that may move).
    specimens: Vec<String>,
    json: bool,
    /// `--stop-at-peak`.
    stop_at_peak: bool,
    /// calibrate.json's record of the run (crate::output::record), made at the start.
    record: String,
}

impl Job {
    fn settings(&self) -> RunSettings {
        RunSettings {
            strain_rate: self.strain_rate,
            output_every: self.output_every,
            precision: self.precision,
            seed: self.seed,
        }
    }

    /// The measurement files read again (refused if one changed since the start).
    fn measured(&self) -> Result<Vec<Measured>> {
        campaign::read_fingerprinted(&self.files, &self.tests, "the calibration")
    }
}

/// The campaign run for a model: its overall error and the outcomes behind it.
type ErrorOf<'a> = dyn Fn(&Model) -> Result<(f64, Vec<Outcome>)> + 'a;

/// One call of the objective: the unit-box point and the error there.
#[derive(Debug, Clone, Serialize, Deserialize)]
struct Evaluation {
    u: Vec<f64>,
    error: f64,
}

fn same_point(a: &[f64], b: &[f64]) -> bool {
    a.len() == b.len() && a.iter().zip(b).all(|(x, y)| x.to_bits() == y.to_bits())
}

/// Runs the calibration.
pub fn run(a: &CalibrateArgs) -> Result<()> {
    let c = &a.compare.campaign;
    c.validate(a.compare.max_strain)?;
    c.setup.run.validate()?;
    // `--effect NAME[=START]` asks for the effect to be fitted, from START (from 0, off, when
    // no value is given): it joins the `--fit` list, and START goes into the starting model.
    let (mut model_args, mut fit) = (c.setup.model.clone(), a.fit.clone());
    if fit.is_empty() {
        fit = calibrate::DEFAULT_FIT
            .iter()
            .map(|s| s.to_string())
            .collect();
    }
    model_args.effects.clear();
    for e in &c.setup.model.effects {
        let name = e.split_once('=').map_or(e.as_str(), |(n, _)| n).trim();
        if e.contains('=') {
            model_args.effects.push(e.clone());
        } else if !dem_core::law::effects::EFFECTS
            .iter()
            .any(|d| d.name == name)
        {
            let names: Vec<&str> = dem_core::law::effects::EFFECTS
                .iter()
                .map(|d| d.name)
                .collect();
            return Err(CliError::bad(
                "--effect",
                name,
                &format!("one of {}", names.join(", ")),
            ));
        }
        if !fit.iter().any(|f| f.trim() == name) {
            fit.push(name.to_string());
        }
    }
    let start = model_args.resolve()?;
    let knobs = calibrate::knobs_within_budget(&fit, &start, a.budget, "the calibration")?;
    // Absolute paths, so the reports and a resume from elsewhere name the same files.
    let files = campaign::fingerprint(&c.measured)?;
    let mut job = Job {
        files,
        tests: c.tests.clone(),
        knobs,
        start,
        budget: a.budget,
        strain_rate: c.rate(),
        output_every: c.output_every,
        max_strain: a.compare.max_strain,
        precision: c.setup.kernel.precision,
        seed: c.setup.run.seed,
        threads: c.setup.run.threads,
        specimens: Vec::new(),
        json: c.setup.output.json,
        stop_at_peak: a.stop_at_peak,
        record: String::new(),
    };
    let measured = job.measured()?;
    check_usable(&measured, &job.knobs)?;
    if job.stop_at_peak {
        if let Some(what) = crate::compare::needs_post_peak(&measured) {
            return Err(CliError::bad(
                "--stop-at-peak",
                "set",
                &format!(
                    "only for campaigns of pre-peak curves and properties up to the peak; \
                     {what} needs the post-peak stages (drop the flag, or cut the curve at its peak)"
                ),
            ));
        }
    }
    crate::compare::twhc::check_flags(&measured, &c.setup.specimen)?;
    let dir = output_dir(c.setup.output.out.as_ref(), "calibrate")?;
    checkpoint::require_empty(&dir, "calibration")?;
    let specs = c
        .setup
        .specimen
        .replicas(&start, &c.setup.run, c.replicas.count)?;
    crate::compare::twhc::check_specimens(&measured, &specs, &c.setup.specimen.specimen)?;
    job.specimens = specs.iter().map(|s| s.to_text()).collect();
    job.record = crate::output::record::record(a, &c.measured, &specs)?;
    create_dir(&dir)?;
    write_replicas(&dir, &job.specimens)?;
    execute(&dir, &job, Vec::new())
}

/// Continues the calibration checkpointed in `dir`.
pub fn resume(dir: &Path, c: Checkpoint) -> Result<()> {
    let (job, cache): (Job, Vec<Evaluation>) =
        checkpoint::resume_cache(dir, &c, "calibrate", "evaluation")?;
    execute(dir, &job, cache)
}

/// A campaign the knobs can move: at least one curve, or a scalar test with a property other
/// than the bulk density (which no knob changes).
fn check_usable(measured: &[Measured], knobs: &[Knob]) -> Result<()> {
    let usable = measured.iter().any(|m| match m {
        Measured::Curve(_) => true,
        Measured::Scalar(t) => t.properties.iter().any(|p| p.0 != Property::BulkDensity),
        Measured::Twhc(_) => true,
    });
    if usable {
        return Ok(());
    }
    let names: Vec<&str> = knobs.iter().map(|k| k.name.as_str()).collect();
    Err(CliError::Input(format!(
        "--measured: no usable test to calibrate {} on: a campaign needs a curve or a scalar \
         property other than bulk_density_kg_m3 (the tests given: {})",
        names.join(", "),
        measured
            .iter()
            .map(|m| m.name())
            .collect::<Vec<_>>()
            .join(", ")
    )))
}

/// What the objective keeps between calls.
struct State {
    calls: Vec<Evaluation>,
    /// Model runs made by this process (cache hits excluded).
    runs: usize,
    /// The first failure or the interruption; later calls return at once.
    failure: Option<CliError>,
    /// The campaign's outcomes at the start and at the best point so far, when run here.
    start_outcomes: Option<Vec<Outcome>>,
    best: Option<(f64, Vec<f64>, Vec<Outcome>)>,
}

fn model_for(job: &Job, u0: &[f64], u: &[f64]) -> Result<Model> {
    // The start exactly, not its round trip through the unit box.
    if same_point(u, u0) {
        Ok(job.start)
    } else {
        calibrate::model_at(&job.knobs, &job.start, u)
    }
}

fn knob_values(job: &Job, m: &Model) -> String {
    job.knobs
        .iter()
        .map(|k| format!("{}={:.4}", k.name, k.get(m)))
        .collect::<Vec<_>>()
        .join(" ")
}

fn save(dir: &Path, job: &Job, calls: &[Evaluation]) -> Result<()> {
    checkpoint::write(
        dir,
        &Checkpoint {
            command: "calibrate".into(),
            step: calls.len() as u64,
            config: checkpoint::encode(job)?,
            world: Vec::new(),
            driver: checkpoint::encode(calls)?,
        },
    )
}

fn execute(dir: &Path, job: &Job, cache: Vec<Evaluation>) -> Result<()> {
    let measured = job.measured()?;
    let specs = parse_replicas(&job.specimens, "the calibration's")?;
    let settings = job.settings();
    let pool = crate::args::thread_pool(job.threads)?;
    crate::interrupt::install();
    let u0: Vec<f64> = job
        .knobs
        .iter()
        .map(|k| k.unit(k.get(&job.start)))
        .collect();
    if cache.is_empty() {
        save(dir, job, &[])?;
    }
    crate::progress::note(&format!(
        "calibrating {} on {} test(s), {} at a time, budget {} evaluations",
        job.knobs
            .iter()
            .map(|k| k.name.as_str())
            .collect::<Vec<_>>()
            .join(", "),
        measured.len(),
        job.threads.min(measured.len().max(1)),
        job.budget
    ));
    let state = RefCell::new(State {
        calls: Vec::new(),
        runs: 0,
        failure: None,
        start_outcomes: None,
        best: None,
    });
    // TWHC tests run on the middle of each replica (an annulus replica as it is), the same
    // annuli at every evaluation, as `compare --specimen` with the saved replicas cuts them.
    let annuli: Vec<Specimen> = if measured.iter().any(|m| matches!(m, Measured::Twhc(_))) {
        specs
            .iter()
            .map(crate::compare::twhc::annulus_of)
            .collect::<Result<_>>()?
    } else {
        Vec::new()
    };
    let error_of = |m: &Model| -> Result<(f64, Vec<Outcome>)> {
        let outcomes = run_campaign(
            &measured,
            &specs,
            &annuli,
            m,
            &settings,
            job.max_strain,
            job.stop_at_peak,
            &pool,
            &|| {},
        )?;
        let (rep, _) = build_report(
            &measured,
            &outcomes,
            m,
            &specs,
            serde_json::Value::Null,
            false,
        )?;
        Ok((rep.overall_error, outcomes))
    };
    let objective = |u: &[f64], _: &mut ()| -> f64 {
        let mut st = state.borrow_mut();
        let last = st.calls.last().map_or(0.0, |e| e.error);
        if st.failure.is_some() {
            return last;
        }
        let known = cache
            .iter()
            .chain(st.calls.iter())
            .find(|e| same_point(&e.u, u))
            .map(|e| e.error);
        let (error, fresh) = match known {
            Some(e) => (e, false),
            None => {
                if crate::interrupt::requested() {
                    st.failure = Some(CliError::Interrupted(format!(
                        "interrupted after {} evaluation(s): checkpoint written; continue with `dem-cli resume {}`",
                        st.calls.len(),
                        dir.display()
                    )));
                    return last;
                }
                let run = model_for(job, &u0, u).and_then(|m| error_of(&m));
                match run {
                    Ok((e, outcomes)) => {
                        st.runs += 1;
                        if same_point(u, &u0) {
                            st.start_outcomes = Some(outcomes);
                        } else if st.best.as_ref().is_none_or(|b| e < b.0) {
                            st.best = Some((e, u.to_vec(), outcomes));
                        }
                        (e, true)
                    }
                    Err(e) => {
                        st.failure = Some(e);
                        return last;
                    }
                }
            }
        };
        st.calls.push(Evaluation {
            u: u.to_vec(),
            error,
        });
        if fresh {
            if let Err(e) = save(dir, job, &st.calls) {
                st.failure = Some(e);
            }
        }
        let best = st
            .calls
            .iter()
            .map(|e| e.error)
            .fold(f64::INFINITY, f64::min);
        let model = model_for(job, &u0, u).unwrap_or(job.start);
        crate::progress::note(&format!(
            "evaluation {}/{}: error {error:.5}, best {best:.5}{}; {}",
            st.calls.len(),
            job.budget,
            if fresh { "" } else { " (from the cache)" },
            knob_values(job, &model)
        ));
        error
    };
    let n = job.knobs.len();
    let no_constraints: Vec<&dyn cobyla::Func<()>> = Vec::new();
    let outcome = cobyla::minimize(
        objective,
        &u0,
        &vec![(0.0, 1.0); n],
        &no_constraints,
        (),
        job.budget,
        cobyla::RhoBeg::All(RHO_BEGIN),
        Some(cobyla::StopTols {
            xtol_abs: vec![X_TOLERANCE; n],
            ..cobyla::StopTols::default()
        }),
    );
    let stop = match &outcome {
        Ok((s, _, _)) => format!("{s:?}"),
        Err((s, _, _)) => format!("{s:?}"),
    };
    let mut st = state.into_inner();
    if let Some(e) = st.failure.take() {
        if matches!(e, CliError::Interrupted(_)) {
            write_journal(dir, job, &u0, &st.calls)?;
            atomic::write_json(
                &dir.join("calibrate.json"),
                &serde_json::json!({
                    "complete": false,
                    "status": e.to_string(),
                    "evaluations": st.calls.len(),
                }),
            )?;
        }
        return Err(e);
    }
    finish(dir, job, &measured, &specs, &u0, st, &stop, &error_of)
}

/// The evaluation journal: one row per call of the objective.
fn write_journal(dir: &Path, job: &Job, u0: &[f64], calls: &[Evaluation]) -> Result<()> {
    let head = ["evaluation", "error", "best_error"].map(String::from);
    let mut t = csv::Table::new(head.into_iter().chain(job.knobs.iter().map(|k| k.column())));
    let mut best = f64::INFINITY;
    for (i, e) in calls.iter().enumerate() {
        best = best.min(e.error);
        let m = model_for(job, u0, &e.u)?;
        let first = [(i + 1).to_string(), e.error.to_string(), best.to_string()];
        t.row(
            first
                .into_iter()
                .chain(job.knobs.iter().map(|k| k.get(&m).to_string())),
        );
    }
    atomic::write(&dir.join("evaluations.csv"), t.into_string().as_bytes())
}

#[allow(clippy::too_many_arguments)]
fn finish(
    dir: &Path,
    job: &Job,
    measured: &[Measured],
    specs: &[Specimen],
    u0: &[f64],
    st: State,
    stop: &str,
    error_of: &ErrorOf,
) -> Result<()> {
    // The best call (the first of equals), and the start: from memory when this process ran
    // them, else run again (deterministic, so the same numbers as the cached ones).
    let (ib, _) = st
        .calls
        .iter()
        .enumerate()
        .fold((usize::MAX, f64::INFINITY), |b, (i, e)| {
            if e.error < b.1 {
                (i, e.error)
            } else {
                b
            }
        });
    if ib == usize::MAX {
        return Err(CliError::Other("the optimiser made no evaluation".into()));
    }
    let u_best = st.calls[ib].u.clone();
    let after_model = model_for(job, u0, &u_best)?;
    let start_outcomes = match st.start_outcomes {
        Some(o) => o,
        None => error_of(&job.start)?.1,
    };
    let after_outcomes = if same_point(&u_best, u0) {
        None
    } else {
        match st.best {
            Some((_, u, o)) if same_point(&u, &u_best) => Some(o),
            _ => Some(error_of(&after_model)?.1),
        }
    };
    let settings = |m: &Model| {
        serde_json::json!({
            "dem_version": crate::output::summary::DEM_VERSION,
            "strain_rate_per_s": job.strain_rate,
            "output_every": job.output_every,
            "max_strain_scalar_runs": job.max_strain,
            "precision": job.settings().precision.name(),
            "seed": job.seed,
            "particles": specs[0].disks.len(),
            "porosity": crate::compare::mean_porosity(specs),
            "replicas": specs.len(),
            "specimen": if specs.len() == 1 {
                "specimen.txt in the calibration folder".to_string()
            } else {
                format!("the mean of {} replica specimens, specimen.txt to {} in the calibration folder", specs.len(), specimen_file(specs.len() - 1))
            },
            "measured": job.files.iter().map(|f| f.0.clone()).collect::<Vec<_>>(),
            "model": m,
        })
    };
    let (rep_before, plots) = build_report(
        measured,
        &start_outcomes,
        &job.start,
        specs,
        settings(&job.start),
        true,
    )?;
    report::write_folder(&dir.join("before"), &rep_before, &plots, measured)?;
    let after = after_outcomes.as_ref().unwrap_or(&start_outcomes);
    let (rep_after, plots) = build_report(
        measured,
        after,
        &after_model,
        specs,
        settings(&after_model),
        true,
    )?;
    let after_dir = dir.join("after");
    report::write_folder(&after_dir, &rep_after, &plots, measured)?;
    // The fitted model's curves, for plotting or for checking `triaxial --model` against.
    for (k, (m, o)) in measured.iter().zip(after).enumerate() {
        let text = match (m, o) {
            (Measured::Curve(t), Outcome::Curve(r)) => {
                csv::triaxial_curve(&t.name, t.kind.name(), t.confining / 1e6, &r.curve)
            }
            (Measured::Twhc(t), Outcome::Twhc(p, c)) => csv::twhc_mean_curve(&t.name, p, c),
            _ => continue,
        };
        let name = report::plot_name(k, m.name()).replace(".svg", ".csv");
        atomic::write(&after_dir.join(name), text.as_bytes())?;
    }
    atomic::write(&dir.join("model.toml"), after_model.to_toml().as_bytes())?;
    write_journal(dir, job, u0, &st.calls)?;
    let knobs: Vec<serde_json::Value> = job
        .knobs
        .iter()
        .map(|k| {
            let Target::Param { tied, .. } = &k.target;
            serde_json::json!({
                "name": k.name,
                "unit": k.unit,
                "lower": k.lo,
                "upper": k.hi,
                "log_scale": k.log,
                "tied": tied,
                "start": k.get(&job.start),
                "fitted": k.get(&after_model),
            })
        })
        .collect();
    let files = campaign::measured_flags(&job.files);
    // The saved replicas: packing again with the fitted emod would give other specimens.
    let specimen_flags = saved_specimen_flags(job.specimens.len());
    let reproduce = format!(
        "dem-cli compare {} --model DIR/model.toml {specimen_flags} --strain-rate {} \
         --output-every {} --max-strain {} --precision {} --seed {}",
        files,
        job.strain_rate,
        job.output_every,
        job.max_strain,
        job.settings().precision.name(),
        job.seed
    );
    let error_before = rep_before.overall_error;
    let error_after = rep_after.overall_error;
    let mut v = serde_json::json!({
        "dem_version": crate::output::summary::DEM_VERSION,
        "complete": true,
        "error_before": error_before,
        "error_after": error_after,
        "reduction": if error_before > 0.0 { 1.0 - error_after / error_before } else { 0.0 },
        "evaluations": st.calls.len(),
        "best_evaluation": ib + 1,
        "budget": job.budget,
        "optimiser": format!("COBYLA (crate cobyla) on the unit box, first step {RHO_BEGIN}, stop at steps below {X_TOLERANCE}"),
        "stop": stop,
        "knobs": knobs,
        "model": after_model,
        "model_before": job.start,
        "objective": "compare's overall_error: RMS over the tests of each test's RMS q difference / measured peak",
        "reproduce": reproduce,
        "reproduce_note": "DIR is this calibration's folder",
    });
    // Curves that end before their peak fit no strength: said here as in the reports.
    let notes = crate::compare::peak::unreached_notes(measured);
    if !notes.is_empty() {
        v["notes"] = serde_json::json!(notes);
    }
    let v = crate::output::record::add(v, &job.record);
    let json = checkpoint::write_result(dir, "calibrate.json", &v)?;
    if job.json {
        println!("{json}");
    } else {
        println!(
            "error {error_before:.4} -> {error_after:.4} after {} evaluation(s) ({} model run(s) here; stop: {stop})",
            st.calls.len(),
            st.runs
        );
        for k in &job.knobs {
            println!(
                "  {:<8} {:>10.4} -> {:>10.4} {} (bounds {} to {})",
                k.name,
                k.get(&job.start),
                k.get(&after_model),
                k.unit,
                k.lo,
                k.hi
            );
        }
        println!(
            "wrote {}/{{model.toml, calibrate.json, evaluations.csv, {}}}, before/ and after/ reports",
            dir.display(),
            match job.specimens.len() {
                1 => specimen_file(0),
                k => format!("{} ... {}", specimen_file(0), specimen_file(k - 1)),
            }
        );
        println!(
            "reproduce: {}",
            reproduce.replace("DIR", &dir.display().to_string())
        );
        for n in &notes {
            println!("note: {n}");
        }
    }
    Ok(())
}
