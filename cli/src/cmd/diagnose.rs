//! `dem-cli diagnose`: which physical effect the model lacks. It calibrates the baseline on the
//! whole campaign, then scores the baseline and every registered effect on tests they were not
//! fitted to (leave one test out), so that an effect which only adds freedom does not win
//! (docs/diagnosis.md).
//!
//! Each candidate (the calibrated baseline, or one effect at a ladder of values on it) has its
//! base knobs refitted by Gauss-Newton steps once per fold, on all tests but the one left out.
//! In each fold a candidate takes its model best on the other tests, and is scored with it on
//! the test left out: the choice never sees that test. Every model run is cached by the exact
//! model and test; the cache is the checkpoint, and `dem-cli resume DIR` replays the whole
//! diagnosis from it to the same bytes.

use crate::args::{
    create_dir, output_dir, parse_replicas, saved_specimen_flags, specimen_file, write_replicas,
    ModelArgs, RunArgs, SpecimenArgs, MAX_REPLICAS,
};
use crate::calibrate::{self, Knob};
use crate::checkpoint::{self, Checkpoint};
use crate::cmd::compare::CampaignArgs;
use crate::compare::campaign::{self, CurveTest, Measured};
use crate::compare::RunSettings;
use crate::compare::{
    build_report, model_max_strain, report, run_campaign, run_test, settings_for, STAGES,
};
use crate::diagnose::{self, Score};
use crate::error::{CliError, Result};
use crate::model::Model;
use crate::output::atomic;
use crate::specimen::Specimen;
use dem_core::law::effects::{EffectDoc, EFFECTS};
use rayon::prelude::*;
use serde::{Deserialize, Serialize};
use std::cell::RefCell;
use std::collections::BTreeMap;
use std::fmt::Write as _;
use std::path::{Path, PathBuf};
use std::sync::Mutex;

/// Default budget of the baseline's calibration (five knobs).
pub const DEFAULT_BUDGET: usize = 20;
/// Largest budget accepted.
pub const MAX_BUDGET: usize = 10_000;
/// Without `--replicas`, a packed diagnosis averages enough specimens to hold about this
/// many disks in all (4 at Rmin 2.0 mm, 1 at Rmin 1.0 mm): at 300 disks one packing's curve
/// scatters about the expected curve by more than most effects move it (docs/diagnosis.md).
pub const REPLICA_DISKS: usize = 1200;
/// COBYLA's first step for the baseline, in the unit box: a factor of 1.17 on a modulus or a
/// strength, 0.04 on fric, 0.09 on kn/ks. Calibrate's 0.1 (a factor of 1.7) is too coarse
/// for a budget of 20 from a preset that is already near: the first simplex overshoots and
/// COBYLA has no evaluations left to shrink its step.
const RHO_BASE: f64 = 0.03;
/// Steps below this in the unit box stop COBYLA.
const X_TOLERANCE: f64 = 1e-3;

/// Flags of `dem-cli diagnose`.
#[derive(clap::Args, Debug, Clone)]
#[command(allow_negative_numbers = true)]
pub struct DiagnoseArgs {
    /// The campaign (two or more curve tests) and the model runs.
    #[command(flatten)]
    pub campaign: CampaignArgs,
    /// The effects to try, comma-separated (default: every registered effect; `dem-cli
    /// effects` lists them).
    #[arg(long, value_name = "E1,E2,...", value_delimiter = ',')]
    pub candidates: Vec<String>,
    /// Evaluations of the baseline calibration (each runs every test).
    #[arg(long, value_name = "N", default_value_t = DEFAULT_BUDGET)]
    pub budget: usize,
    /// Output folder (default: a new `diagnose`); must be new or empty.
    #[arg(long, value_name = "DIR")]
    pub out: Option<PathBuf>,
    /// Print diagnose.json on stdout instead of the summary.
    #[arg(long)]
    pub json: bool,
    /// The starting model.
    #[command(flatten)]
    pub model: ModelArgs,
    /// Precision, threads (model runs in parallel, one thread each), seed.
    #[command(flatten)]
    pub run: RunArgs,
    /// The specimen, loaded or packed once (the same for every run).
    #[command(flatten)]
    pub specimen: SpecimenArgs,
    /// Specimens each model run is averaged over, packed with seeds --seed, --seed + 1, ...
    /// (default: enough for about 1,200 disks in all; 1 with --specimen).
    #[arg(long, value_name = "K")]
    pub replicas: Option<usize>,
    /// Stop early: `start` once the starting model's error on the campaign is known (a few
    /// model runs: how well does this model fit?), `baseline` once the baseline is
    /// calibrated. diagnose.json then has the `baseline` block so far and `stopped_after`.
    #[arg(long, value_name = "STAGE")]
    pub stop_after: Option<StopAfter>,
}

/// Where `--stop-after` ends a diagnosis.
#[derive(clap::ValueEnum, Debug, Clone, Copy, PartialEq, Eq, Serialize, Deserialize)]
pub enum StopAfter {
    /// After scoring the starting model on every test.
    Start,
    /// After calibrating the baseline (no effect) on every test.
    Baseline,
}

impl StopAfter {
    fn name(self) -> &'static str {
        match self {
            StopAfter::Start => "start",
            StopAfter::Baseline => "baseline",
        }
    }
}

/// Everything a diagnosis needs to start or resume (the checkpoint's configuration).
#[derive(Debug, Clone, Serialize, Deserialize)]
struct Job {
    /// Measurement files, absolute, with a checksum of each.
    files: Vec<(String, u64)>,
    tests: Vec<String>,
    start: Model,
    candidates: Vec<String>,
    budget: usize,
    strain_rate: f64,
    output_every: f64,
    precision_f32: bool,
    seed: u64,
    threads: usize,
    /// The replica specimens (text), the first packed with `seed`, the next with `seed + 1`...
    specimens: Vec<String>,
    /// The packing flags that remake them (None when the one specimen was a file).
    pack_flags: Option<String>,
    json: bool,
    stop_after: Option<StopAfter>,
}

impl Job {
    /// The settings of replica 0; replica k runs with the seed plus k, like its packing.
    fn settings(&self) -> RunSettings {
        RunSettings {
            strain_rate: self.strain_rate,
            output_every: self.output_every,
            precision: if self.precision_f32 {
                crate::args::Precision::F32
            } else {
                crate::args::Precision::F64
            },
            seed: self.seed,
        }
    }

    /// The measurement read again (refused if a file changed since the start).
    fn measured(&self) -> Result<Vec<Measured>> {
        let m = campaign::read_fingerprinted(&self.files, &self.tests, "the diagnosis")?;
        campaign::refuse_twhc(&m, "the diagnosis")?;
        Ok(m)
    }

    fn effects(&self) -> Vec<&'static EffectDoc> {
        self.candidates
            .iter()
            .filter_map(|c| EFFECTS.iter().find(|d| d.name == c))
            .collect()
    }
}

/// The curve tests of a campaign, refused unless there are two or more and nothing else.
fn curves(measured: Vec<Measured>) -> Result<Vec<CurveTest>> {
    let mut out = Vec::new();
    for m in measured {
        match m {
            Measured::Curve(t) => out.push(t),
            other => {
                return Err(CliError::Input(format!(
                    "--measured: test {} is not a triaxial or uniaxial curve; diagnose ranks \
                     effects on compression curves only (select curves with --test)",
                    other.name()
                )))
            }
        }
    }
    if out.len() < 2 {
        return Err(CliError::bad(
            "--measured (curve tests)",
            format!(
                "{} ({})",
                out.len(),
                out.iter()
                    .map(|t| t.name.as_str())
                    .collect::<Vec<_>>()
                    .join(", ")
            ),
            "2 or more: held-out ranking fits on all tests but one and scores the one left out, \
             so a single test leaves nothing to fit on (for one test use `dem-cli calibrate`)",
        ));
    }
    Ok(out)
}

/// One cached model run: the model's key, the test, its score and residual vector.
type Entry = (u64, usize, Score, Vec<f64>);

/// A model run's cache key: the model's fingerprint and the test's index in the campaign.
type CacheKey = (u64, usize);

/// Runs and scores the model through tests, through the cache.
struct Evaluator<'a> {
    tests: &'a [CurveTest],
    specs: &'a [Specimen],
    settings: RunSettings,
    pool: &'a rayon::ThreadPool,
    cache: Mutex<BTreeMap<CacheKey, (Score, Vec<f64>)>>,
    dir: &'a Path,
    job: &'a Job,
    /// Held while the checkpoint is written (chains finish runs concurrently).
    saving: Mutex<()>,
}

fn key(m: &Model) -> Result<u64> {
    Ok(checkpoint::fnv64(&checkpoint::encode(m)?))
}

impl Evaluator<'_> {
    fn scores(&self, m: &Model, which: &[usize]) -> Result<Vec<Score>> {
        let pairs: Vec<(Model, usize)> = which.iter().map(|&i| (*m, i)).collect();
        self.scores_of(&pairs)
    }

    fn scores_of(&self, pairs: &[(Model, usize)]) -> Result<Vec<Score>> {
        Ok(self.assess(pairs)?.into_iter().map(|a| a.0).collect())
    }

    /// The scores and residuals of `(model, test)` pairs: the cached ones at once, the
    /// others run in parallel (one thread each, each over the replica specimens), each cached
    /// and checkpointed as it finishes.
    fn assess(&self, pairs: &[(Model, usize)]) -> Result<Vec<(Score, Vec<f64>)>> {
        let keys: Vec<(u64, usize)> = pairs
            .iter()
            .map(|(m, i)| key(m).map(|k| (k, *i)))
            .collect::<Result<_>>()?;
        let missing: Vec<usize> = {
            let c = self.cache.lock().expect("cache");
            let mut seen = std::collections::HashSet::new();
            (0..pairs.len())
                .filter(|&j| !c.contains_key(&keys[j]) && seen.insert(keys[j]))
                .collect()
        };
        let (total, done) = (missing.len(), std::sync::atomic::AtomicUsize::new(0));
        self.pool.install(|| {
            missing.par_iter().try_for_each(|&j| -> Result<()> {
                if crate::interrupt::requested() {
                    return Err(self.interrupted());
                }
                let (m, i) = &pairs[j];
                let t = &self.tests[*i];
                let curves: Vec<Vec<_>> = (0..self.specs.len())
                    .into_par_iter()
                    .map(|k| {
                        run_test(
                            &self.specs[k],
                            m,
                            &settings_for(t, &self.settings).replica(k),
                            t.confining,
                            model_max_strain(t),
                            false,
                        )
                        .map(|r| r.curve)
                    })
                    .collect::<Result<_>>()?;
                let s = diagnose::assess(t, &diagnose::mean_curve(&curves));
                self.cache.lock().expect("cache").insert(keys[j], s);
                self.save()?;
                let d = done.fetch_add(1, std::sync::atomic::Ordering::Relaxed) + 1;
                if total > 4 && (d % 10 == 0 || d == total) {
                    eprintln!("  {d}/{total} model runs");
                }
                Ok(())
            })
        })?;
        let c = self.cache.lock().expect("cache");
        Ok(keys.iter().map(|k| c[k].clone()).collect())
    }

    fn interrupted(&self) -> CliError {
        CliError::Interrupted(format!(
            "interrupted after {} model run(s): checkpoint written; continue with `dem-cli resume {}`",
            self.runs(),
            self.dir.display()
        ))
    }

    fn runs(&self) -> usize {
        self.cache.lock().expect("cache").len()
    }

    fn entries(&self) -> Vec<Entry> {
        let c = self.cache.lock().expect("cache");
        c.iter()
            .map(|(&(k, i), (s, r))| (k, i, *s, r.clone()))
            .collect()
    }

    fn save(&self) -> Result<()> {
        let _g = self.saving.lock().expect("save");
        save(self.dir, self.job, &self.entries())
    }

    /// Fits `knobs` from `start` on `tests`: the best model and its error there.
    fn fit(
        &self,
        knobs: &[Knob],
        start: &Model,
        tests: &[usize],
        budget: usize,
        rho: f64,
    ) -> Result<(Model, f64)> {
        let u0: Vec<f64> = knobs.iter().map(|k| k.unit(k.get(start))).collect();
        let failure: RefCell<Option<CliError>> = RefCell::new(None);
        let best: RefCell<(f64, Model)> = RefCell::new((f64::INFINITY, *start));
        let objective = |u: &[f64], _: &mut ()| -> f64 {
            if failure.borrow().is_some() {
                return f64::MAX;
            }
            // The start exactly, not its round trip through the unit box.
            let m = if u.iter().zip(&u0).all(|(a, b)| a.to_bits() == b.to_bits()) {
                Ok(*start)
            } else {
                calibrate::model_at(knobs, start, u)
            };
            match m.and_then(|m| self.scores(&m, tests).map(|s| (m, s))) {
                Ok((m, s)) => {
                    let e = diagnose::rms(s.iter().map(|x| x.error));
                    let mut b = best.borrow_mut();
                    if e < b.0 {
                        *b = (e, m);
                    }
                    e
                }
                Err(e) => {
                    *failure.borrow_mut() = Some(e);
                    f64::MAX
                }
            }
        };
        let n = knobs.len();
        let no_constraints: Vec<&dyn cobyla::Func<()>> = Vec::new();
        let _ = cobyla::minimize(
            objective,
            &u0,
            &vec![(0.0, 1.0); n],
            &no_constraints,
            (),
            budget,
            cobyla::RhoBeg::All(rho),
            Some(cobyla::StopTols {
                xtol_abs: vec![X_TOLERANCE; n],
                ..cobyla::StopTols::default()
            }),
        );
        if let Some(e) = failure.into_inner() {
            return Err(e);
        }
        let (e, m) = best.into_inner();
        Ok((m, e))
    }
}

fn save(dir: &Path, job: &Job, entries: &[Entry]) -> Result<()> {
    checkpoint::write(
        dir,
        &Checkpoint {
            command: "diagnose".into(),
            step: entries.len() as u64,
            config: checkpoint::encode(job)?,
            world: Vec::new(),
            driver: checkpoint::encode(entries)?,
        },
    )
}

/// Runs the diagnosis.
pub fn run(a: &DiagnoseArgs) -> Result<()> {
    let c = &a.campaign;
    c.validate()?;
    a.run.validate()?;
    let start = a.model.resolve()?;
    let base_knobs = calibrate::knobs(&[])?;
    for k in &base_knobs {
        k.check_start(&start)?;
    }
    // An effect's calibration moves the base knobs and its value.
    let least = base_knobs.len() + 2;
    if !(least..=MAX_BUDGET).contains(&a.budget) {
        return Err(CliError::bad(
            "--budget",
            a.budget,
            &format!("{least} to {MAX_BUDGET} evaluations (the baseline's calibration moves {} knobs; COBYLA's first simplex needs knobs + 2)", base_knobs.len()),
        ));
    }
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
        strain_rate: c.strain_rate,
        output_every: c.output_every,
        precision_f32: a.run.precision == crate::args::Precision::F32,
        seed: a.run.seed,
        threads: a.run.threads,
        specimens: Vec::new(),
        pack_flags: None,
        json: a.json,
        stop_after: a.stop_after,
    };
    curves(job.measured()?)?;
    let dir = output_dir(a.out.as_ref(), "diagnose")?;
    if dir.read_dir().is_ok_and(|mut d| d.next().is_some()) {
        return Err(CliError::bad(
            "--out",
            dir.display(),
            "a new or empty folder (this one holds files; `dem-cli resume DIR` continues an interrupted diagnosis)",
        ));
    }
    let sp = &a.specimen;
    let replicas = match (a.replicas, sp.specimen.len()) {
        (Some(k), _) => Some(k),
        (None, 0) => {
            let n = sp.pack_config(&start, &a.run)?.disk_count().max(1);
            Some(((REPLICA_DISKS as f64 / n as f64).round() as usize).clamp(1, MAX_REPLICAS))
        }
        (None, _) => None,
    };
    job.specimens = sp
        .replicas(&start, &a.run, replicas)?
        .iter()
        .map(|s| s.to_text())
        .collect();
    job.pack_flags = sp.pack_flags(job.specimens.len());
    create_dir(&dir)?;
    write_replicas(&dir, &job.specimens)?;
    atomic::write(&dir.join("start.toml"), job.start.to_toml().as_bytes())?;
    execute(&dir, &job, Vec::new())
}

/// Continues the diagnosis checkpointed in `dir`.
pub fn resume(dir: &Path, c: Checkpoint) -> Result<()> {
    let job: Job = checkpoint::decode(&c.config, "configuration")?;
    let cache: Vec<Entry> = checkpoint::decode(&c.driver, "model-run cache")?;
    checkpoint::clean_temporaries(dir)?;
    eprintln!(
        "resuming diagnose in {}: {} model run(s) cached, replaying",
        dir.display(),
        cache.len()
    );
    execute(dir, &job, cache)
}

/// The effect values each candidate is run at, as fractions of the effect's useful maximum
/// (`useful_max` in its registry entry): a ladder over the useful range, strong values
/// included.
pub const SCAN: [f64; 3] = [0.25, 0.5, 1.0];
/// The forward-difference step of the Jacobian in the unit box of each base knob (a factor
/// of 1.3 on a modulus or a strength): large enough to rise above the scatter of a
/// replica-averaged curve, small enough to stay near linear.
const JACOBIAN_STEP: f64 = 0.05;
/// Tikhonov damping of the refit step, as a fraction of the mean diagonal of JᵀJ.
const REFIT_DAMPING: f64 = 0.01;
/// Largest refit move of one knob in the unit box (a factor of about 3 on a modulus).
const REFIT_MAX_STEP: f64 = 0.2;
/// Gauss-Newton steps of each refit. The steps after the first are chord steps: the
/// baseline's Jacobian again, with the residuals of the previous step's model on the tests
/// it is fitted to. Each step's model is a point the folds may choose from, so a step that
/// overshoots (one step from a baseline that had absorbed the effect can go past the truth)
/// is not forced on the candidate.
const REFIT_STEPS: usize = 2;

/// What one candidate (or the baseline, `effect` None) scored.
struct Candidate {
    effect: Option<&'static EffectDoc>,
    /// Per fold (the test left out): the model refitted on the other tests, and its score on
    /// the one left out.
    folds: Vec<(Model, Score)>,
    /// The candidate's model on every test: the baseline, or its best scanned point.
    fitted: Model,
    heldout: f64,
    stages: [Option<f64>; 5],
}

impl Candidate {
    /// The fitted value.
    fn value(&self) -> f64 {
        self.effect
            .map_or(0.0, |d| self.fitted.get(d.name).unwrap_or(0.0))
    }

    fn heldout_scores(&self) -> Vec<Score> {
        self.folds.iter().map(|f| f.1).collect()
    }
}

/// The index of the smallest `f(i)` (the first of equals).
fn argmin(n: usize, f: impl Fn(usize) -> f64) -> usize {
    (0..n).fold(0, |b, i| if f(i) < f(b) { i } else { b })
}

fn execute(dir: &Path, job: &Job, cache: Vec<Entry>) -> Result<()> {
    let tests = curves(job.measured()?)?;
    let specs = parse_replicas(&job.specimens, "the diagnosis's")?;
    let pool = crate::args::thread_pool(job.threads)?;
    crate::interrupt::install();
    let ev = Evaluator {
        tests: &tests,
        specs: &specs,
        settings: job.settings(),
        pool: &pool,
        cache: Mutex::new(
            cache
                .into_iter()
                .map(|(k, i, s, r)| ((k, i), (s, r)))
                .collect(),
        ),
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
                write_json(dir, &v)?;
            }
            Err(e)
        }
    }
}

struct Diagnosis {
    start_error: f64,
    baseline: Model,
    baseline_error: f64,
    /// The baseline first, then the effects in the registry's order.
    candidates: Vec<Candidate>,
}

/// How far a diagnosis went: all the way, or to its `--stop-after` stage.
enum Reached {
    Start {
        start_error: f64,
    },
    Baseline {
        start_error: f64,
        baseline: Model,
        baseline_error: f64,
    },
    All(Diagnosis),
}

fn diagnose_all(ev: &Evaluator, job: &Job, tests: &[CurveTest]) -> Result<Reached> {
    let n = tests.len();
    let all: Vec<usize> = (0..n).collect();
    let base_knobs = calibrate::knobs(&[])?;
    if job.stop_after == Some(StopAfter::Start) {
        eprintln!("diagnose: scoring the starting model on {n} tests (--stop-after start)");
    } else {
        eprintln!(
            "diagnose: calibrating the baseline ({}) on {n} tests, budget {}",
            base_knobs
                .iter()
                .map(|k| k.name.as_str())
                .collect::<Vec<_>>()
                .join(", "),
            job.budget
        );
    }
    let start_error = diagnose::rms(ev.scores(&job.start, &all)?.iter().map(|s| s.error));
    eprintln!(
        "start model: error {start_error:.4} on {n} tests ({} replica specimen(s))",
        ev.specs.len()
    );
    if job.stop_after == Some(StopAfter::Start) {
        return Ok(Reached::Start { start_error });
    }
    let (baseline, baseline_error) = ev.fit(&base_knobs, &job.start, &all, job.budget, RHO_BASE)?;
    eprintln!(
        "baseline calibrated: error {start_error:.4} -> {baseline_error:.4} ({} model runs so far)",
        ev.runs()
    );
    if job.stop_after == Some(StopAfter::Baseline) {
        return Ok(Reached::Baseline {
            start_error,
            baseline,
            baseline_error,
        });
    }
    // The Jacobian of the residuals in the base knobs at the calibrated baseline (forward
    // differences in the unit box), shared by every refit below.
    let u0: Vec<f64> = base_knobs
        .iter()
        .map(|k| k.unit(k.get(&baseline)))
        .collect();
    let probes: Vec<(Model, f64)> = (0..base_knobs.len())
        .map(|j| {
            let mut u = u0.clone();
            let h = if u[j] + JACOBIAN_STEP <= 1.0 {
                JACOBIAN_STEP
            } else {
                -JACOBIAN_STEP
            };
            u[j] += h;
            calibrate::model_at(&base_knobs, &baseline, &u).map(|m| (m, h))
        })
        .collect::<Result<_>>()?;
    // The scan: the baseline, and each effect at each ladder value on it.
    let effects = job.effects();
    let mut scan: Vec<(Option<usize>, Model)> = vec![(None, baseline)];
    for (e, d) in effects.iter().enumerate() {
        for f in SCAN {
            let mut m = baseline;
            m.set(d.name, (f * d.info.useful_max).min(d.info.max))?;
            scan.push((Some(e), m));
        }
    }
    eprintln!(
        "scanning {} effect(s) at {:?} x their useful maximum on the baseline, then refitting the base knobs with each candidate, once per fold: {} model runs",
        effects.len(),
        SCAN,
        (probes.len() + scan.len() + REFIT_STEPS * (1 + effects.len()) * n) * n
    );
    let pairs = |ms: &mut dyn Iterator<Item = Model>| -> Vec<(Model, usize)> {
        ms.flat_map(|m| all.iter().map(move |&i| (m, i))).collect()
    };
    let first = ev.assess(&pairs(
        &mut probes.iter().map(|p| p.0).chain(scan.iter().map(|p| p.1)),
    ))?;
    let residual_of = |runs: &[(Score, Vec<f64>)]| -> Vec<Vec<f64>> {
        runs.iter().map(|r| r.1.clone()).collect()
    };
    let r0 = residual_of(&first[probes.len() * n..(probes.len() + 1) * n]);
    let jacobian: Vec<Vec<Vec<f64>>> = (0..probes.len())
        .map(|j| {
            (0..n)
                .map(|i| {
                    first[j * n + i]
                        .1
                        .iter()
                        .zip(&r0[i])
                        .map(|(a, b)| (a - b) / probes[j].1)
                        .collect()
                })
                .collect()
        })
        .collect();
    let scanned = &first[probes.len() * n..];
    // One damped Gauss-Newton step from `u` on the tests `fit`, each knob moved at most
    // REFIT_MAX_STEP and kept in its box: the first refit step and the chord steps alike.
    let refit_step = |u: &[f64], r: &[Vec<f64>], fit: &[usize]| -> Vec<f64> {
        let du = diagnose::gauss_newton_step(&jacobian, r, fit, REFIT_DAMPING);
        u.iter()
            .zip(&du)
            .map(|(a, d)| (a + d.clamp(-REFIT_MAX_STEP, REFIT_MAX_STEP)).clamp(0.0, 1.0))
            .collect()
    };
    // The refits: each scanned model with its base knobs moved by regularised Gauss-Newton
    // steps (REFIT_STEPS) fitted on all tests but the one left out. An effect is judged with
    // the baseline recalibrated around it (else the baseline, which has already absorbed
    // part of the effect, counts it twice), and the baseline is judged refitted the same
    // way, so that neither has seen the test it is scored on.
    // Per candidate and fold, only the refit the linearised residuals predict to fit the
    // other tests best is run (one model per candidate and fold instead of one per scanned
    // value: the 10-minute budget at Rmin 1.0 mm).
    let mut refits: Vec<(Option<usize>, Model, usize, Vec<f64>)> = Vec::new();
    let owners: Vec<Option<usize>> = std::iter::once(None)
        .chain((0..effects.len()).map(Some))
        .collect();
    for c in &owners {
        for k in 0..n {
            let fit: Vec<usize> = (0..n).filter(|&i| i != k).collect();
            let mut best: Option<(f64, Model, Vec<f64>)> = None;
            for (j, (e, m)) in scan.iter().enumerate() {
                if e != c {
                    continue;
                }
                let r = residual_of(&scanned[j * n..(j + 1) * n]);
                let u = refit_step(&u0, &r, &fit);
                let moved: Vec<f64> = u.iter().zip(&u0).map(|(a, b)| a - b).collect();
                let predicted = diagnose::predicted_error(&jacobian, &r, &fit, &moved);
                if best.as_ref().is_none_or(|b| predicted < b.0) {
                    best = Some((predicted, calibrate::model_at(&base_knobs, m, &u)?, u));
                }
            }
            if let Some((_, m, u)) = best {
                refits.push((*c, m, k, u));
            }
        }
    }
    // Each step's refits are run on every test (the folds score them on the test left out);
    // their residuals on the other tests give the next chord step.
    let mut stepped: Vec<(Option<usize>, Model, usize)> = Vec::new();
    let mut second: Vec<Score> = Vec::new();
    for step in 0..REFIT_STEPS {
        let runs = ev.assess(&pairs(&mut refits.iter().map(|p| p.1)))?;
        let mut next = Vec::new();
        if step + 1 < REFIT_STEPS {
            for (j, (c, m, k, u)) in refits.iter().enumerate() {
                let fit: Vec<usize> = (0..n).filter(|i| i != k).collect();
                let u = refit_step(u, &residual_of(&runs[j * n..(j + 1) * n]), &fit);
                next.push((*c, calibrate::model_at(&base_knobs, m, &u)?, *k, u));
            }
        }
        second.extend(runs.into_iter().map(|r| r.0));
        stepped.extend(refits.drain(..).map(|(c, m, k, _)| (c, m, k)));
        refits = next;
    }
    let refits = stepped;
    // The points each candidate may choose from: its scanned models, and their refits.
    let points: Vec<(Option<usize>, Model, Vec<Score>)> = scan
        .iter()
        .enumerate()
        .map(|(j, (e, m))| {
            (
                *e,
                *m,
                scanned[j * n..(j + 1) * n].iter().map(|r| r.0).collect(),
            )
        })
        .chain(
            refits
                .iter()
                .enumerate()
                .map(|(j, (e, m, _))| (*e, *m, second[j * n..(j + 1) * n].to_vec())),
        )
        .collect();
    // The folds: each candidate takes its point best on the other tests (a refit only if it
    // was fitted without the test left out), and is scored with it on the test left out.
    let mut candidates = Vec::new();
    let held_out_by: Vec<Option<usize>> = std::iter::repeat_n(None, scan.len())
        .chain(refits.iter().map(|r| Some(r.2)))
        .collect();
    for c in owners {
        let mine: Vec<usize> = (0..points.len()).filter(|&p| points[p].0 == c).collect();
        let folds: Vec<(Model, Score)> = (0..n)
            .map(|k| {
                let usable: Vec<usize> = mine
                    .iter()
                    .copied()
                    .filter(|&p| held_out_by[p].is_none_or(|h| h == k))
                    .collect();
                let j = argmin(usable.len(), |j| {
                    diagnose::rms(
                        (0..n)
                            .filter(|&i| i != k)
                            .map(|i| points[usable[j]].2[i].error),
                    )
                });
                (points[usable[j]].1, points[usable[j]].2[k])
            })
            .collect();
        let j = argmin(mine.len(), |j| {
            diagnose::rms(points[mine[j]].2.iter().map(|s| s.error))
        });
        let scores: Vec<Score> = folds.iter().map(|f| f.1).collect();
        candidates.push(Candidate {
            effect: c.map(|e| effects[e]),
            heldout: diagnose::rms(scores.iter().map(|s| s.error)),
            stages: diagnose::stage_rms(&scores),
            folds,
            fitted: points[mine[j]].1,
        });
    }
    Ok(Reached::All(Diagnosis {
        start_error,
        baseline,
        baseline_error,
        candidates,
    }))
}

/// The outputs of a diagnosis stopped by `--stop-after`: diagnose.json with what is known
/// (and baseline.toml once the baseline is calibrated), no checkpoint left to resume.
fn finish_early(
    dir: &Path,
    job: &Job,
    tests: &[CurveTest],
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
    baseline["tests"] = serde_json::json!(tests.iter().map(|t| t.name.clone()).collect::<Vec<_>>());
    let v = serde_json::json!({
        "complete": true,
        "stopped_after": stage.name(),
        "measured": job.files.iter().map(|f| f.0.clone()).collect::<Vec<_>>(),
        "baseline": baseline,
        "model_runs": ev.runs(),
        "replicas": job.specimens.len(),
        "specimens": (0..job.specimens.len()).map(specimen_file).collect::<Vec<_>>(),
        "error": "per test, the RMS of compare's q error and the volumetric-strain error of the model's curve averaged over the replica specimens; over tests, their RMS",
    });
    let json = write_json(dir, &v)?;
    checkpoint::remove(dir)?;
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

fn write_json(dir: &Path, v: &serde_json::Value) -> Result<String> {
    let json = serde_json::to_string_pretty(v).map_err(|e| CliError::Other(e.to_string()))?;
    atomic::write(&dir.join("diagnose.json"), format!("{json}\n").as_bytes())?;
    Ok(json)
}

fn stage_map(s: &[Option<f64>; 5]) -> serde_json::Value {
    let mut m = serde_json::Map::new();
    for (i, name) in STAGES.iter().enumerate() {
        m.insert(
            name.to_string(),
            s[i].map_or(serde_json::Value::Null, |x| serde_json::json!(x)),
        );
    }
    serde_json::Value::Object(m)
}

#[allow(clippy::too_many_arguments)]
fn finish(
    dir: &Path,
    job: &Job,
    tests: &[CurveTest],
    specs: &[Specimen],
    pool: &rayon::ThreadPool,
    ev: &Evaluator,
    d: Diagnosis,
) -> Result<()> {
    let base = &d.candidates[0];
    let mut ranked: Vec<&Candidate> = d.candidates[1..].iter().collect();
    // Best first; equal errors keep the registry's order (the sort is stable).
    ranked.sort_by(|a, b| a.heldout.total_cmp(&b.heldout));
    let base_folds: Vec<f64> = base.folds.iter().map(|f| f.1.error).collect();
    let consistent = |c: &Candidate| {
        let w: Vec<f64> = c.folds.iter().map(|f| f.1.error).collect();
        diagnose::consistent(&base_folds, &w)
    };
    let entry = |c: &Candidate| {
        let d0 = c.effect.expect("an effect");
        let reduction = diagnose::reduction(base.heldout, c.heldout);
        let stages = diagnose::repaired(&base.stages, &c.stages);
        let sentence = diagnose::sentence(
            d0.name,
            c.value(),
            d0.info.unit,
            reduction,
            consistent(c),
            &stages,
            d0.info.symptom,
        );
        (d0, reduction, stages, sentence)
    };
    // The top effect is recommended when it cuts the held-out error by a fifth or more, and
    // in every fold.
    let top = ranked
        .first()
        .filter(|c| {
            diagnose::reduction(base.heldout, c.heldout) >= diagnose::MEANINGFUL_REDUCTION
                && consistent(c)
        })
        .copied();
    let best_model = match top {
        Some(c) => c.fitted,
        None => d.baseline,
    };
    let all: Vec<usize> = (0..tests.len()).collect();
    let best_error = diagnose::rms(ev.scores(&best_model, &all)?.iter().map(|s| s.error));
    // The compare reports of the baseline and of the best model, for the curves and stages.
    let measured: Vec<Measured> = tests.iter().cloned().map(Measured::Curve).collect();
    let settings = job.settings();
    for (name, m) in [("baseline", &d.baseline), ("best", &best_model)] {
        let outcomes = run_campaign(&measured, specs, &[], m, &settings, 0.05, pool, &|| {})?;
        let (rep, plots) = build_report(
            &measured,
            &outcomes,
            m,
            specs,
            serde_json::json!({ "model": m, "seed": job.seed, "precision": settings.precision.name() }),
            true,
        )?;
        report::write_folder(&dir.join(name), &rep, &plots, &measured)?;
    }
    atomic::write(&dir.join("model.toml"), best_model.to_toml().as_bytes())?;
    atomic::write(&dir.join("baseline.toml"), d.baseline.to_toml().as_bytes())?;
    let mut ranking_json = Vec::new();
    let mut csv = String::from("rank,effect,value,unit,heldout_error,reduction,stages\n");
    for (r, c) in ranked.iter().enumerate() {
        let (d0, reduction, stages, sentence) = entry(c);
        let _ = writeln!(
            csv,
            "{},{},{},{},{},{},{}",
            r + 1,
            d0.name,
            c.value(),
            d0.info.unit,
            c.heldout,
            reduction,
            stages.join(" "),
        );
        ranking_json.push(serde_json::json!({
            "effect": d0.name,
            "value": c.value(),
            "unit": d0.info.unit,
            "heldout_error": c.heldout,
            "reduction": reduction,
            "every_fold": consistent(c),
            "stages": stages,
            "stage_heldout_errors": stage_map(&c.stages),
            "model": c.fitted,
            "fold_values": c.folds.iter().map(|f| f.0.get(d0.name).unwrap_or(0.0)).collect::<Vec<_>>(),
            "fold_heldout_errors": c.heldout_scores().iter().map(|s| s.error).collect::<Vec<_>>(),
            "sentence": sentence,
        }));
    }
    atomic::write(&dir.join("ranking.csv"), csv.as_bytes())?;
    let files = campaign::measured_flags(&job.files);
    let run_flags = format!(
        "--strain-rate {} --output-every {} --precision {} --seed {}",
        job.strain_rate,
        job.output_every,
        job.settings().precision.name(),
        job.seed
    );
    // compare loads the saved replicas (packing them again with the best model's emod would
    // give other specimens), so it shows the mean curves of the reports and the ranking;
    // diagnose starts from the same model, so its packing flags remake them.
    let saved = format!("{} {run_flags}", saved_specimen_flags(job.specimens.len()));
    let diagnose_flags = match &job.pack_flags {
        Some(p) => format!("{p} {run_flags}"),
        None => saved.clone(),
    };
    let common = saved;
    let tests_flags: String = job.tests.iter().map(|t| format!(" --test {t}")).collect();
    let commands = vec![
        format!(
            "dem-cli compare {}{tests_flags} --model DIR/model.toml {common}",
            files
        ),
        format!(
            "dem-cli diagnose {}{tests_flags} --model DIR/start.toml --candidates {} --budget {} --threads {} {diagnose_flags}",
            files,
            job.candidates.join(","),
            job.budget,
            job.threads
        ),
    ];
    let verdict = match top {
        Some(c) => entry(c).3,
        None => format!(
            "No effect cuts the held-out error by {:.0} % or more in every fold: the calibrated baseline explains the campaign as well as any added effect.",
            100.0 * diagnose::MEANINGFUL_REDUCTION
        ),
    };
    let v = serde_json::json!({
        "complete": true,
        "tests": tests.iter().map(|t| t.name.clone()).collect::<Vec<_>>(),
        "measured": job.files.iter().map(|f| f.0.clone()).collect::<Vec<_>>(),
        "baseline": {
            "error_start": d.start_error,
            "error": d.baseline_error,
            "heldout_error": base.heldout,
            "stage_heldout_errors": stage_map(&base.stages),
            "fold_heldout_errors": base.heldout_scores().iter().map(|s| s.error).collect::<Vec<_>>(),
            "model": d.baseline,
        },
        "ranking": ranking_json,
        "best": {
            "effect": top.and_then(|c| c.effect).map(|d0| d0.name),
            "value": top.map(|c| c.value()),
            "error": best_error,
            "model_file": "model.toml",
            "model": best_model,
        },
        "verdict": verdict,
        "commands": commands,
        "commands_note": "DIR is this diagnosis's folder",
        "model_runs": ev.runs(),
        "replicas": job.specimens.len(),
        "specimens": (0..job.specimens.len()).map(specimen_file).collect::<Vec<_>>(),
        "method": {
            "baseline": format!("COBYLA from the starting model on {}, every test, budget {}", calibrate::DEFAULT_FIT.join(", "), job.budget),
            "scan": format!("the baseline, and each effect on it at {SCAN:?} x its useful maximum"),
            "refit": format!("per candidate and fold, the scanned model whose linearised refit predicts the best fit on the other tests, with {} moved by {REFIT_STEPS} Gauss-Newton steps, each step's model a point the folds may choose (Jacobian by forward differences of {JACOBIAN_STEP} in the unit box at the baseline, reused by the later chord steps, damping {REFIT_DAMPING}, at most {REFIT_MAX_STEP} per knob per step)", calibrate::DEFAULT_FIT.join(", ")),
            "folds": "leave one test out: each candidate (the baseline, or one effect) takes, among its scanned models and its refit fitted without the test left out, the one best on the other tests, and is scored with it on the test left out",
            "replicas": "each model run is the mean curve of the test on the replica specimens",
            "error": "per test, the RMS of compare's q error and the volumetric-strain error of the model's curve averaged over the replica specimens; over tests, their RMS",
            "meaningful_reduction": diagnose::MEANINGFUL_REDUCTION,
            "recommended_when": "the top effect's reduction is at least meaningful_reduction and its held-out error is below the baseline's in every fold",
        },
    });
    let json = write_json(dir, &v)?;
    checkpoint::remove(dir)?;
    if job.json {
        println!("{json}");
        return Ok(());
    }
    println!(
        "baseline: error {:.4} -> {:.4} calibrated; held-out {:.4}",
        d.start_error, d.baseline_error, base.heldout
    );
    println!(
        "{:<4} {:<18} {:>10} {:>10} {:>9}  stages repaired",
        "rank", "effect", "value", "held-out", "reduction"
    );
    for (r, c) in ranked.iter().enumerate() {
        let (d0, reduction, stages, _) = entry(c);
        println!(
            "{:<4} {:<18} {:>10.4} {:>10.4} {:>8.0} %  {}",
            r + 1,
            d0.name,
            c.value(),
            c.heldout,
            100.0 * reduction,
            if stages.is_empty() {
                "-".to_string()
            } else {
                stages.join(", ")
            }
        );
    }
    println!("{verdict}");
    println!(
        "best model: {}/model.toml (error {best_error:.4} on all tests, {}); reports in {}/baseline and {}/best",
        dir.display(),
        match job.specimens.len() {
            1 => "one specimen".to_string(),
            k => format!("mean of {k} specimens"),
        },
        dir.display(),
        dir.display()
    );
    for c in &commands {
        println!(
            "reproduce: {}",
            c.replace("DIR", &dir.display().to_string())
        );
    }
    Ok(())
}
