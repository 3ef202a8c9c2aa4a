//! `dem-cli diagnose`: which physical effect the model lacks. The command's flags, its run
//! (the flags checked and turned into the checkpointed `Job`, the model runs driven through
//! their cache: the cache is the checkpoint, and `dem-cli resume DIR` replays the diagnosis
//! from it to the same bytes) and its outputs (diagnose.json, ranking.csv, the models, the
//! compare reports, the summary on stdout). The algorithm lives in `crate::diagnose`
//! (docs/diagnosis.md).

use crate::args::{output_dir, parse_replicas, specimen_file, write_replicas, MAX_REPLICAS};
use crate::calibrate;
use crate::checkpoint::{self, Checkpoint};
use crate::cmd::compare::CampaignArgs;
use crate::compare::campaign::{self, Measured};
use crate::compare::{build_report, report};
use crate::diagnose::conclusion::{conclude, POINTWISE_ERROR};
use crate::diagnose::evaluator::{Entry, Evaluator};
use crate::diagnose::features;
use crate::diagnose::grid::{grid_test, next_grid};
use crate::diagnose::job::{annuli_of, enough_features, lab_tests, Job};
use crate::diagnose::lab::LabTest;
use crate::diagnose::next_test::TestKind;
use crate::diagnose::report as rep;
use crate::diagnose::runs::{diagnose_all, Diagnosis, Reached};
use crate::error::{CliError, Result};
use crate::exec::campaign::run_campaign;
use crate::output::{atomic, create_dir};
use crate::specimen::Specimen;
use dem_core::law::effects::EFFECTS;
use serde::{Deserialize, Serialize};
use std::path::Path;
use std::sync::Mutex;

pub use crate::diagnose::job::{NoisePrior, StopAfter};

/// Default budget of the baseline's calibration (five knobs).
pub const DEFAULT_BUDGET: usize = 20;
/// Without `--replicas`, a packed diagnosis averages enough specimens to hold about this
/// many disks in all (4 at Rmin 2.0 mm, 1 at Rmin 1.0 mm): at 300 disks one packing's curve
/// scatters about the expected curve by more than most effects move it (docs/diagnosis.md).
pub const REPLICA_DISKS: usize = 1200;

/// Flags of `dem-cli diagnose`.
#[derive(clap::Args, Debug, Clone, Serialize, Deserialize)]
#[command(allow_negative_numbers = true)]
pub struct DiagnoseArgs {
    /// The campaign (two or more curves: triaxial and uniaxial, and TWHC tests beside them),
    /// the model runs and the output.
    #[command(flatten)]
    #[serde(flatten)]
    pub campaign: CampaignArgs,
    /// The effects to try, comma-separated (default: every registered effect; `dem-cli
    /// effects` lists them).
    #[arg(long, value_name = "E1,E2,...", value_delimiter = ',')]
    pub candidates: Vec<String>,
    /// Evaluations of the baseline calibration (each runs every test).
    #[arg(long, value_name = "N", default_value_t = DEFAULT_BUDGET)]
    pub budget: usize,
    /// Stop early: `start` once the starting model's error on the campaign is known (a few
    /// model runs: how well does this model fit?), `baseline` once the baseline is
    /// calibrated. diagnose.json then has the `baseline` block so far and `stopped_after`.
    #[arg(long, value_name = "STAGE")]
    pub stop_after: Option<StopAfter>,
    /// How much the campaign's curves scatter about the expected curve, as the mean of this
    /// many model specimens of the diagnosis's size (the hidden-effect campaigns are means of
    /// 4; 0: not at all, a lab specimen of millions of grains).
    #[arg(long, value_name = "M", default_value_t = DEFAULT_CAMPAIGN_REPLICAS)]
    pub campaign_replicas: usize,
    /// The packing scatter's prior: `preset` (measured on the presets, shrunk towards with
    /// few replicas) or `none` (the replicas alone: needs --replicas 3 or more).
    #[arg(long, value_name = "PRIOR", default_value = "preset")]
    pub noise_prior: NoisePrior,
    /// Kinds of lab test the next test is chosen from, when the decision asks for one
    /// (`undecided`, or `none` without the power to have seen an effect): uniaxial, triaxial,
    /// twhc (one test at the model's pressure rate; needs --rmin 1.41 or finer).
    #[arg(long, value_name = "K1,K2", value_delimiter = ',', default_value = "uniaxial,triaxial")]
    pub next_test_kinds: Vec<String>,
    /// Confining stresses of the triaxial tests the next test is chosen from, MPa.
    #[arg(long, value_name = "MPA,...", value_delimiter = ',', default_value = "3,8")]
    pub next_test_confining: Vec<f64>,
    /// Strain rates the next test is chosen from, as multiples of the lab's rate (the
    /// campaign's slowest test's): a second rate is what tells a rate-dependent strength from
    /// a stronger one.
    #[arg(long, value_name = "F1,F2", value_delimiter = ',', default_value = "1,4")]
    pub next_test_rates: Vec<f64>,
    /// Do not look for a next test (saves its model runs: about 10 per grid test).
    #[arg(long)]
    pub no_next_test: bool,
}

/// diagnose's default strain rate of the model runs, 1/s: four times compare's, since a
/// diagnosis is some 120 model runs; halving it moves the peak by at most 1.3 % at Rmin 2.0
/// and 1.0 mm (docs/diagnosis.md), inside the halving rule's 2 %.
pub const DEFAULT_STRAIN_RATE: f64 = 0.5;
/// Default of `--campaign-replicas`.
pub const DEFAULT_CAMPAIGN_REPLICAS: usize = 4;
/// Largest `--campaign-replicas`.
pub const MAX_CAMPAIGN_REPLICAS: usize = 10_000;
/// Fewest replicas that estimate the packing scatter without a prior.
pub const MIN_REPLICAS_WITHOUT_PRIOR: usize = 3;

/// Runs the diagnosis.
pub fn run(a: &DiagnoseArgs) -> Result<()> {
    let c = &a.campaign;
    c.validate(crate::lab::triaxial::DEFAULT_MAX_STRAIN)?;
    c.setup.run.validate()?;
    let start = c.setup.model.resolve()?;
    // The baseline's calibration moves the base knobs (an effect's, those and its value).
    calibrate::knobs_within_budget(&[], &start, a.budget, "the baseline's calibration")?;
    let names: Vec<&str> = EFFECTS.iter().map(|d| d.name).collect();
    let mut candidates: Vec<String> = Vec::new();
    for n in &a.candidates {
        let n = n.trim();
        if !names.contains(&n) {
            return Err(CliError::bad(
                "--candidates",
                n,
                &format!("a comma-separated list of {}", names.join(", ")),
            ));
        }
        if candidates.iter().any(|c| c == n) {
            return Err(CliError::bad("--candidates", n, "each name once"));
        }
        candidates.push(n.to_string());
    }
    if candidates.is_empty() {
        candidates = names.iter().map(|s| s.to_string()).collect();
    }
    let files = campaign::fingerprint(&c.measured)?;
    let mut job = Job {
        files,
        tests: c.tests.clone(),
        start,
        candidates,
        budget: a.budget,
        strain_rate: c.strain_rate.unwrap_or(DEFAULT_STRAIN_RATE),
        output_every: c.output_every,
        precision: c.setup.kernel.precision,
        seed: c.setup.run.seed,
        threads: c.setup.run.threads,
        specimens: Vec::new(),
        pack_flags: None,
        json: c.setup.output.json,
        stop_after: a.stop_after,
        campaign_replicas: a.campaign_replicas,
        noise_prior: a.noise_prior,
        grid: Vec::new(),
        record: String::new(),
    };
    if job.campaign_replicas > MAX_CAMPAIGN_REPLICAS {
        return Err(CliError::bad(
            "--campaign-replicas",
            job.campaign_replicas,
            &format!("0 to {MAX_CAMPAIGN_REPLICAS} (0: the campaign's specimens do not scatter)"),
        ));
    }
    let measured = job.measured()?;
    crate::compare::twhc::check_flags(&measured, &c.setup.specimen)?;
    let tests = lab_tests(measured.clone())?;
    enough_features(&tests)?;
    if !a.no_next_test {
        job.grid = next_grid(
            &a.next_test_kinds,
            &a.next_test_confining,
            &a.next_test_rates,
            &tests,
            job.strain_rate,
        )?;
    }
    let grid_twhc = job.grid.iter().any(|g| g.kind == TestKind::Twhc);
    if grid_twhc && c.setup.specimen.specimen.is_empty() {
        twhc_resolution(
            c.setup.specimen.packing.rmin,
            c.setup.specimen.packing.rratio,
        )?;
    }
    let dir = output_dir(c.setup.output.out.as_ref(), "diagnose")?;
    checkpoint::require_empty(&dir, "diagnosis")?;
    let sp = &c.setup.specimen;
    let replicas = match (c.replicas.count, sp.specimen.len()) {
        (Some(k), _) => Some(k),
        (None, 0) => {
            let n = sp
                .packing
                .pack_config(&start, &c.setup.run)?
                .disk_count()
                .max(1);
            Some(((REPLICA_DISKS as f64 / n as f64).round() as usize).clamp(1, MAX_REPLICAS))
        }
        (None, _) => None,
    };
    job.specimens = sp
        .replicas(&start, &c.setup.run, replicas)?
        .iter()
        .map(|s| s.to_text())
        .collect();
    job.pack_flags = sp.pack_flags(job.specimens.len());
    if grid_twhc || tests.iter().any(LabTest::is_twhc) {
        let specs = parse_replicas(&job.specimens, "the diagnosis's")?;
        for s in &specs {
            if grid_twhc {
                twhc_resolution(s.rmin, s.rratio)?;
            }
        }
        // An annulus only for TWHC tests, disks fine enough for the hole: as compare checks.
        crate::compare::twhc::check_specimens(&measured, &specs, &sp.specimen)?;
        annuli_of(&specs)?;
    }
    if job.noise_prior == NoisePrior::None && job.specimens.len() < MIN_REPLICAS_WITHOUT_PRIOR {
        return Err(CliError::bad(
            "--replicas",
            job.specimens.len(),
            &format!(
                "{MIN_REPLICAS_WITHOUT_PRIOR} to {MAX_REPLICAS} with --noise-prior none (the packing scatter is then estimated from the replicas alone; --noise-prior preset works with any count)"
            ),
        ));
    }
    let specs = parse_replicas(&job.specimens, "the diagnosis's")?;
    job.record = crate::output::record::record(a, &c.measured, &specs)?;
    create_dir(&dir)?;
    write_replicas(&dir, &job.specimens)?;
    atomic::write(&dir.join("start.toml"), job.start.to_toml().as_bytes())?;
    execute(&dir, &job, Vec::new())
}

/// Continues the diagnosis checkpointed in `dir`.
pub fn resume(dir: &Path, c: Checkpoint) -> Result<()> {
    let (job, cache): (Job, Vec<Entry>) =
        checkpoint::resume_cache(dir, &c, "diagnose", "model run")?;
    execute(dir, &job, cache)
}

/// Refuses a TWHC test in the next test's grid at a resolution whose borehole is too few
/// disks across (the grid then holds a test the model cannot run).
fn twhc_resolution(rmin: f64, rratio: f64) -> Result<()> {
    crate::compare::twhc::check_resolution("twhc", rmin, rratio).map_err(|e| {
        CliError::bad(
            "--next-test-kinds",
            "twhc",
            &format!("a TWHC test the model can run: {e}"),
        )
    })
}

fn execute(dir: &Path, job: &Job, cache: Vec<Entry>) -> Result<()> {
    let tests = lab_tests(job.measured()?)?;
    let specs = parse_replicas(&job.specimens, "the diagnosis's")?;
    let twhc =
        tests.iter().any(LabTest::is_twhc) || job.grid.iter().any(|g| g.kind == TestKind::Twhc);
    let annuli = if twhc { annuli_of(&specs)? } else { Vec::new() };
    let pool = crate::args::thread_pool(job.threads)?;
    crate::interrupt::install();
    // The next test's grid runs after the campaign's tests, as tests without a measurement:
    // every feature read off the model's curve.
    let mut run_tests = tests.clone();
    run_tests.extend(job.grid.iter().map(|g| grid_test(g, &tests)));
    let disks = |t: &LabTest| {
        let s = if t.is_twhc() {
            annuli.first()
        } else {
            specs.first()
        };
        s.map_or(1, |s| s.disks.len())
    };
    let ev = Evaluator {
        tests: &run_tests,
        specs: &specs,
        annuli: &annuli,
        disks: run_tests.iter().map(disks).collect(),
        settings: job.settings(),
        pool: &pool,
        cache: Mutex::new(cache.into_iter().map(|(k, i, r)| ((k, i), r)).collect()),
        masks: tests
            .iter()
            .map(|t| features::defined(&t.measured()))
            .chain(job.grid.iter().map(|_| [true; features::COUNT]))
            .collect(),
        dir,
        job,
        saving: Mutex::new(()),
    };
    let result = diagnose_all(&ev, job, &tests);
    match result {
        Ok(Reached::All(d)) => finish(dir, job, &tests, &specs, &pool, &ev, d),
        Ok(early) => finish_early(dir, job, &tests, &ev, early),
        Err(e) => {
            if matches!(e, CliError::Interrupted(_)) {
                ev.save()?;
                let v = serde_json::json!({
                    "complete": false,
                    "status": e.to_string(),
                    "model_runs": ev.runs(),
                });
                atomic::write_json(&dir.join("diagnose.json"), &v)?;
            }
            Err(e)
        }
    }
}

/// The outputs of a diagnosis stopped by `--stop-after`: diagnose.json with what is known
/// (and baseline.toml once the baseline is calibrated), no checkpoint left to resume.
fn finish_early(
    dir: &Path,
    job: &Job,
    tests: &[LabTest],
    ev: &Evaluator,
    early: Reached,
) -> Result<()> {
    let (stage, mut baseline, line) = match early {
        Reached::Start { start_error } => (
            StopAfter::Start,
            serde_json::json!({ "error_start": start_error, "model_start": job.start }),
            format!("start model: error {start_error:.4}"),
        ),
        Reached::Baseline {
            start_error,
            baseline,
            baseline_error,
        } => {
            atomic::write(&dir.join("baseline.toml"), baseline.to_toml().as_bytes())?;
            (
                StopAfter::Baseline,
                serde_json::json!({
                    "error_start": start_error,
                    "model_start": job.start,
                    "error": baseline_error,
                    "model": baseline,
                    "model_file": "baseline.toml",
                }),
                format!("baseline: error {start_error:.4} -> {baseline_error:.4} calibrated ({}/baseline.toml)", dir.display()),
            )
        }
        Reached::All(_) => unreachable!("a full diagnosis finishes in `finish`"),
    };
    baseline["tests"] = serde_json::json!(tests.iter().map(|t| t.name()).collect::<Vec<_>>());
    let v = serde_json::json!({
        "complete": true,
        "stopped_after": stage.name(),
        "measured": job.files.iter().map(|f| f.0.clone()).collect::<Vec<_>>(),
        "baseline": baseline,
        "model_runs": ev.runs(),
        "replicas": job.specimens.len(),
        "specimens": (0..job.specimens.len()).map(specimen_file).collect::<Vec<_>>(),
        "error": POINTWISE_ERROR,
    });
    let v = crate::output::record::add(v, &job.record);
    let json = checkpoint::write_result(dir, "diagnose.json", &v)?;
    if job.json {
        println!("{json}");
    } else {
        println!(
            "{line}; stopped after the {} (--stop-after {})",
            match stage {
                StopAfter::Start => "starting model's score",
                StopAfter::Baseline => "baseline's calibration",
            },
            stage.name()
        );
    }
    Ok(())
}

/// The outputs of a full diagnosis: the compare reports of the baseline and of the best
/// model, the models, ranking.csv and diagnose.json, and the summary on stdout.
fn finish(
    dir: &Path,
    job: &Job,
    tests: &[LabTest],
    specs: &[Specimen],
    pool: &rayon::ThreadPool,
    ev: &Evaluator,
    d: Diagnosis,
) -> Result<()> {
    let report = conclude(ev, job, tests, d)?;
    let (baseline, best_model) = (report.baseline.model, report.best.model);
    // The compare reports of the baseline and of the best model, for the curves and stages.
    let measured: Vec<Measured> = tests
        .iter()
        .map(|t| match t {
            LabTest::Curve(c) => Measured::Curve(c.clone()),
            LabTest::Twhc { test, .. } => Measured::Twhc(test.clone()),
        })
        .collect();
    let settings = job.settings();
    crate::exec::phase("the reports");
    for (name, m) in [("baseline", &baseline), ("best", &best_model)] {
        let bar = crate::progress::counter(
            crate::compare::campaign_runs(&measured, specs.len()),
            &format!("{name} report runs"),
        );
        let outcomes = run_campaign(
            &measured,
            specs,
            ev.annuli,
            m,
            &settings,
            0.05,
            false,
            pool,
            &|| bar.inc(1),
        )?;
        bar.finish_and_clear();
        let (rep0, plots) = build_report(
            &measured,
            &outcomes,
            m,
            specs,
            serde_json::json!({ "model": m, "seed": job.seed, "precision": settings.precision.name() }),
            true,
        )?;
        report::write_folder(&dir.join(name), &rep0, &plots, &measured)?;
    }
    atomic::write(&dir.join("model.toml"), best_model.to_toml().as_bytes())?;
    atomic::write(&dir.join("baseline.toml"), baseline.to_toml().as_bytes())?;
    let detectable = |x: &rep::Ranked| report.detectable_strength.get(&x.effect).copied().flatten();
    let mut csv = csv::Writer::from_writer(Vec::new());
    let io = |e: csv::Error| CliError::Other(format!("ranking.csv: {e}"));
    csv.write_record([
        "rank",
        "effect",
        "value",
        "unit",
        "heldout_error",
        "reduction",
        "stages",
        "chi2_drop",
        "ruled_out",
        "detectable_strength",
    ])
    .map_err(io)?;
    for (r, x) in report.ranking.iter().enumerate() {
        csv.write_record([
            (r + 1).to_string(),
            x.effect.clone(),
            x.value.to_string(),
            x.unit.to_string(),
            x.heldout_error.to_string(),
            x.reduction.to_string(),
            x.stages.join(" "),
            x.chi2_drop.to_string(),
            x.ruled_out.to_string(),
            detectable(x).map_or(String::new(), |s| s.to_string()),
        ])
        .map_err(io)?;
    }
    let csv = csv
        .into_inner()
        .map_err(|e| CliError::Other(e.to_string()))?;
    atomic::write(&dir.join("ranking.csv"), &csv)?;

    let json = checkpoint::write_result(dir, "diagnose.json", &report)?;
    if job.json {
        println!("{json}");
        return Ok(());
    }
    let (b, th) = (&report.baseline, &report.thresholds.bootstrap);
    println!("decision: {} — {}", report.decision, report.verdict);
    println!("not ruled out: {}", report.not_ruled_out.join(", "));
    println!(
        "baseline: error {:.4} -> {:.4} calibrated; misfit of {} features {:.1} with the knobs refitted (99 % of noise-only campaigns leave less than {:.1}; a claim needs a drop of {:.1})",
        b.error_start, b.error, b.features, b.chi2, th.unexplained, th.false_alarm
    );
    println!(
        "{:<18} {:>10} {:>10} {:>10} {:>9}  {:<11} stages repaired",
        "effect", "strength", "drop", "held-out", "detectable", "ruled out"
    );
    for x in &report.ranking {
        println!(
            "{:<18} {:>10.4} {:>10.1} {:>10.3} {:>9}  {:<11} {}",
            x.effect,
            x.value,
            x.chi2_drop,
            x.heldout_error,
            detectable(x).map_or("-".to_string(), |s| format!("{s:.3}")),
            if x.ruled_out { "yes" } else { "no" },
            if x.stages.is_empty() {
                "-".to_string()
            } else {
                x.stages.join(", ")
            }
        );
    }
    if let Some(x) = &report.verification {
        println!(
            "verification: {} at {:.4}: misfit {:.1} -> {:.1} predicted, {:.1} achieved ({:.0} % / {:.0} %); curve error {:.4} -> {:.4}",
            x.effect, x.value, x.chi2_baseline, x.chi2_predicted, x.chi2_achieved,
            100.0 * x.predicted_reduction, 100.0 * x.achieved_reduction, x.error_baseline, x.error
        );
    }
    if let Some(x) = &report.next_test {
        println!("next test: {}", x.sentence);
    }
    if let Some(u) = &report.unexplained {
        println!(
            "unexplained: a misfit of {:.1} remains after the best candidate (99 % of noise-only campaigns stay below {:.1}), carried by {}",
            u.chi2,
            u.threshold,
            if u.features.is_empty() {
                "no single feature".to_string()
            } else {
                u.features
                    .iter()
                    .take(4)
                    .map(|m| format!("{} {} ({:+.1})", m.test, m.feature, m.noise_widths))
                    .collect::<Vec<_>>()
                    .join(", ")
            }
        );
    }
    println!(
        "best model: {}/model.toml (error {:.4} on all tests, {}); reports in {}/baseline and {}/best",
        dir.display(),
        report.best.error,
        match report.replicas {
            1 => "one specimen".to_string(),
            k => format!("mean of {k} specimens"),
        },
        dir.display(),
        dir.display()
    );
    for c in &report.commands {
        println!(
            "reproduce: {}",
            c.replace("DIR", &dir.display().to_string())
        );
    }
    Ok(())
}
