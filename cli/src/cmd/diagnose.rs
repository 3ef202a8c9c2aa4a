//! `dem-cli diagnose`: which physical effect the model lacks. The command's flags, its model
//! runs (cached by the exact model and test: the cache is the checkpoint, and `dem-cli
//! resume DIR` replays the diagnosis from it to the same bytes) and its outputs; the
//! statistics live in `crate::diagnose` (docs/diagnosis.md).
//!
//! The runs, in order: the starting model, the baseline's COBYLA calibration on the
//! pointwise curve error, then at the calibrated baseline one run per base knob (the
//! Jacobian) and two per effect (its signature), all on the same replica packings; at the
//! end, with an effect decided, one verification run at the fitted point.

use crate::args::{
    output_dir, parse_replicas, saved_specimen_flags, specimen_file, write_replicas, ModelArgs,
    OutputArgs, PrecisionArgs, ReplicaArgs, RunArgs, SpecimenArgs, MAX_REPLICAS,
};
use crate::calibrate::{self, Knob};
use crate::checkpoint::{self, Checkpoint};
use crate::cmd::compare::CampaignArgs;
use crate::compare::campaign::{self, CurveTest, Measured};
use crate::compare::RunSettings;
use crate::compare::{build_report, report, run_campaign, STAGES};
use crate::diagnose::decision::{self, Decision, Problem};
use crate::diagnose::features::{self, Sampled, Values, FEATURES};
use crate::diagnose::lab::{self, LabTest, Raw, Run};
use crate::diagnose::next_test::{self, GridTest, TestKind};
use crate::diagnose::noise::{self, Slot};
use crate::diagnose::report as rep;
use crate::diagnose::signatures::Signature;
use crate::diagnose::{self, Score};
use crate::error::{CliError, Result};
use crate::lab::Precision;
use crate::model::Model;
use crate::output::{atomic, create_dir};
use crate::specimen::Specimen;
use dem_core::law::effects::{EffectDoc, EFFECTS};
use nalgebra::{DMatrix, DVector};
use rayon::prelude::*;
use serde::{Deserialize, Serialize};
use std::cell::RefCell;
use std::collections::BTreeMap;
use std::path::Path;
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
    /// The campaign (two or more curves: triaxial and uniaxial, and TWHC tests beside them)
    /// and the model runs.
    #[command(flatten)]
    pub campaign: CampaignArgs,
    /// The effects to try, comma-separated (default: every registered effect; `dem-cli
    /// effects` lists them).
    #[arg(long, value_name = "E1,E2,...", value_delimiter = ',')]
    pub candidates: Vec<String>,
    /// Evaluations of the baseline calibration (each runs every test).
    #[arg(long, value_name = "N", default_value_t = DEFAULT_BUDGET)]
    pub budget: usize,
    /// Output folder and --json.
    #[command(flatten)]
    pub output: OutputArgs,
    /// The starting model.
    #[command(flatten)]
    pub model: ModelArgs,
    /// Threads (model runs in parallel, one thread each), seed.
    #[command(flatten)]
    pub run: RunArgs,
    /// Precision of the kernel.
    #[command(flatten)]
    pub kernel: PrecisionArgs,
    /// The specimen, loaded or packed once (the same for every run).
    #[command(flatten)]
    pub specimen: SpecimenArgs,
    /// Specimens each model run is averaged over.
    #[command(flatten)]
    pub replicas: ReplicaArgs,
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
    #[arg(
        long,
        value_name = "K1,K2",
        value_delimiter = ',',
        default_value = "uniaxial,triaxial"
    )]
    pub next_test_kinds: Vec<String>,
    /// Confining stresses of the triaxial tests the next test is chosen from, MPa.
    #[arg(
        long,
        value_name = "MPA,...",
        value_delimiter = ',',
        default_value = "3,8"
    )]
    pub next_test_confining: Vec<f64>,
    /// Strain rates the next test is chosen from, as multiples of the lab's rate (the
    /// campaign's slowest test's): a second rate is what tells a rate-dependent strength from
    /// a stronger one.
    #[arg(
        long,
        value_name = "F1,F2",
        value_delimiter = ',',
        default_value = "1,4"
    )]
    pub next_test_rates: Vec<f64>,
    /// Do not look for a next test (saves its model runs: about 10 per grid test).
    #[arg(long)]
    pub no_next_test: bool,
}

/// Largest confining stress of a next test, MPa (the presets' calibrated range ends near 10).
pub const MAX_NEXT_CONFINING_MPA: f64 = 100.0;
/// Largest rate factor of a next test.
pub const MAX_RATE_FACTOR: f64 = 100.0;

/// The next test's grid from the flags: the tests the campaign does not have, refused
/// before any run when a flag is out of range or nothing is left.
fn next_grid(a: &DiagnoseArgs, tests: &[LabTest], model_rate: f64) -> Result<Vec<GridTest>> {
    if a.no_next_test {
        return Ok(Vec::new());
    }
    let mut kinds = Vec::new();
    for k in &a.next_test_kinds {
        let kind = match k.trim() {
            "uniaxial" => TestKind::Uniaxial,
            "triaxial" => TestKind::Triaxial,
            "twhc" => TestKind::Twhc,
            _ => {
                return Err(CliError::bad(
                    "--next-test-kinds",
                    k,
                    "uniaxial, triaxial, twhc",
                ))
            }
        };
        if !kinds.contains(&kind) {
            kinds.push(kind);
        }
    }
    for &c in &a.next_test_confining {
        if !(c.is_finite() && c > 0.0 && c <= MAX_NEXT_CONFINING_MPA) {
            return Err(CliError::bad(
                "--next-test-confining (MPa)",
                c,
                &format!("(0, {MAX_NEXT_CONFINING_MPA}] MPa, comma-separated"),
            ));
        }
    }
    let lab = tests
        .iter()
        .filter_map(LabTest::curve)
        .map(|t| t.strain_rate.unwrap_or(model_rate))
        .fold(f64::INFINITY, f64::min);
    for &f in &a.next_test_rates {
        if !(f.is_finite() && f > 0.0 && f <= MAX_RATE_FACTOR && f * lab <= 1000.0) {
            return Err(CliError::bad(
                "--next-test-rates",
                f,
                &format!(
                    "(0, {}] x the lab's rate of {lab} /s (a model rate of at most 1000 /s)",
                    MAX_RATE_FACTOR.min(1000.0 / lab)
                ),
            ));
        }
    }
    let existing: Vec<(TestKind, f64, f64)> = tests
        .iter()
        .map(|t| match t {
            LabTest::Curve(t) => {
                let k = match t.kind {
                    campaign::Kind::Uniaxial => TestKind::Uniaxial,
                    _ => TestKind::Triaxial,
                };
                (k, t.confining, t.strain_rate.unwrap_or(model_rate))
            }
            LabTest::Twhc { .. } => (TestKind::Twhc, 0.0, 0.0),
        })
        .collect();
    let grid = next_test::Grid {
        kinds,
        confining: a.next_test_confining.iter().map(|c| c * 1e6).collect(),
        rate_factors: a.next_test_rates.clone(),
    };
    let out = next_test::tests(&grid, &existing, lab);
    if out.is_empty() {
        return Err(CliError::bad(
            "--next-test-kinds / --next-test-confining / --next-test-rates",
            format!(
                "{} / {} / {}",
                a.next_test_kinds.join(","),
                a.next_test_confining
                    .iter()
                    .map(|c| c.to_string())
                    .collect::<Vec<_>>()
                    .join(","),
                a.next_test_rates
                    .iter()
                    .map(|c| c.to_string())
                    .collect::<Vec<_>>()
                    .join(",")
            ),
            "a grid with at least one test the campaign does not already have (or --no-next-test)",
        ));
    }
    Ok(out)
}

/// A grid test as a test without a measurement: a compression test on the campaign's strain
/// window at its first curve's point count, q and lateral strain zero (only the model's curve
/// is read); a TWHC test on the pressures its runs reach.
fn grid_test(g: &GridTest, tests: &[LabTest]) -> LabTest {
    if g.kind == TestKind::Twhc {
        return lab::grid_twhc(g.name());
    }
    let tests: Vec<&CurveTest> = tests.iter().filter_map(LabTest::curve).collect();
    let last = tests
        .iter()
        .map(|t| t.strain.last().copied().unwrap_or(0.0))
        .fold(0.0, f64::max);
    let n = tests.first().map_or(0, |t| t.strain.len()).max(11);
    LabTest::Curve(CurveTest {
        name: g.name(),
        kind: match g.kind {
            TestKind::Uniaxial => campaign::Kind::Uniaxial,
            _ => campaign::Kind::Triaxial,
        },
        confining: g.confining,
        strain_rate: Some(g.strain_rate),
        strain: (0..n).map(|i| last * i as f64 / (n - 1) as f64).collect(),
        q: vec![0.0; n],
        lateral: Some(vec![0.0; n]),
        off_envelope: 0,
        origin: campaign::Origin {
            file: "(next-test grid)".into(),
            line: 0,
        },
    })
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

/// The packing scatter's prior.
#[derive(clap::ValueEnum, Debug, Clone, Copy, PartialEq, Eq, Serialize, Deserialize)]
pub enum NoisePrior {
    /// The prior measured on the presets (docs/diagnosis.md).
    Preset,
    /// No prior: the replicas alone.
    None,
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
    #[serde(with = "crate::lab::f32_flag")]
    precision: Precision,
    seed: u64,
    threads: usize,
    /// The replica specimens (text), the first packed with `seed`, the next with `seed + 1`...
    specimens: Vec<String>,
    /// The packing flags that remake them (None when the one specimen was a file).
    pack_flags: Option<String>,
    json: bool,
    stop_after: Option<StopAfter>,
    campaign_replicas: usize,
    noise_prior: NoisePrior,
    /// The next test's grid (empty: not looked for).
    grid: Vec<GridTest>,
}

impl Job {
    /// The settings of replica 0; replica k runs with the seed plus k, like its packing.
    fn settings(&self) -> RunSettings {
        RunSettings {
            strain_rate: self.strain_rate,
            output_every: self.output_every,
            precision: self.precision,
            seed: self.seed,
        }
    }

    /// The measurement read again (refused if a file changed since the start).
    fn measured(&self) -> Result<Vec<Measured>> {
        campaign::read_fingerprinted(&self.files, &self.tests, "the diagnosis")
    }

    fn effects(&self) -> Vec<&'static EffectDoc> {
        self.candidates
            .iter()
            .filter_map(|c| EFFECTS.iter().find(|d| d.name == c))
            .collect()
    }
}

/// Fewest points of a measured TWHC curve: the elastic line is fitted over 5 to 30 % of its
/// largest pressure and failure is looked for past it, so a curve sampled more coarsely
/// defines neither.
pub const MIN_TWHC_POINTS: usize = 12;

/// The curve tests of a campaign (compression and TWHC curves), refused unless there are two
/// or more, one of them a compression curve, and nothing else.
fn lab_tests(measured: Vec<Measured>) -> Result<Vec<LabTest>> {
    let mut out = Vec::new();
    for m in measured {
        match m {
            Measured::Curve(t) => out.push(LabTest::Curve(t)),
            Measured::Twhc(t) => {
                if t.pressure.len() < MIN_TWHC_POINTS {
                    return Err(CliError::bad(
                        &format!("--measured (twhc test {})", t.name),
                        format!("{} points", t.pressure.len()),
                        &format!(
                            "{MIN_TWHC_POINTS} or more points of pressure_mpa, convergence_mm (the elastic line is fitted over 5 to 30 % of the largest pressure, failure looked for past it)"
                        ),
                    ));
                }
                out.push(LabTest::Twhc {
                    test: t,
                    grid: false,
                })
            }
            other => {
                return Err(CliError::Input(format!(
                    "--measured: test {} is a table of scalar properties; diagnose reads \
                     triaxial, uniaxial and TWHC curves (select curves with --test)",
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
                out.iter().map(|t| t.name()).collect::<Vec<_>>().join(", ")
            ),
            "2 or more: the held-out errors fit on all tests but one and predict the one left \
             out, so a single test leaves nothing to fit on (for one test use `dem-cli calibrate`)",
        ));
    }
    if out.iter().all(LabTest::is_twhc) {
        return Err(CliError::bad(
            "--measured (curve tests)",
            "TWHC tests only",
            "at least one triaxial or uniaxial curve beside the TWHC tests (the base knobs need the modulus and strength a compression curve gives)",
        ));
    }
    Ok(out)
}

/// One cached model run: the model's key, the test, what it gave.
type Entry = (u64, usize, Run);

/// A model run's cache key: the model's fingerprint and the test's index in the campaign.
type CacheKey = (u64, usize);

/// Runs and scores the model through tests, through the cache.
struct Evaluator<'a> {
    tests: &'a [LabTest],
    specs: &'a [Specimen],
    /// The annulus cut from each replica (empty when no test is a TWHC test).
    annuli: &'a [Specimen],
    /// Disks of each test's specimen (the replica's, or its annulus's): the prior's scale.
    disks: Vec<usize>,
    settings: RunSettings,
    pool: &'a rayon::ThreadPool,
    cache: Mutex<BTreeMap<CacheKey, Run>>,
    /// Which features each measured test defines.
    masks: Vec<[bool; features::COUNT]>,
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
        Ok(self.assess(pairs)?.into_iter().map(|a| a.score).collect())
    }

    /// The runs of `(model, test)` pairs: the cached ones at once, the others run in
    /// parallel (one thread each, each over the replica specimens), each cached and
    /// checkpointed as it finishes.
    fn assess(&self, pairs: &[(Model, usize)]) -> Result<Vec<Run>> {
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
                let raws: Vec<Raw> = (0..self.specs.len())
                    .into_par_iter()
                    .map(|k| t.run(&self.specs[k], self.annuli.get(k), m, &self.settings, k))
                    .collect::<Result<_>>()?;
                let run = t.evaluate(&raws, &self.masks[*i]);
                self.cache.lock().expect("cache").insert(keys[j], run);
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
        c.iter().map(|(&(k, i), r)| (k, i, r.clone())).collect()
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
        strain_rate: c.strain_rate.unwrap_or(DEFAULT_STRAIN_RATE),
        output_every: c.output_every,
        precision: a.kernel.precision,
        seed: a.run.seed,
        threads: a.run.threads,
        specimens: Vec::new(),
        pack_flags: None,
        json: a.output.json,
        stop_after: a.stop_after,
        campaign_replicas: a.campaign_replicas,
        noise_prior: a.noise_prior,
        grid: Vec::new(),
    };
    if job.campaign_replicas > MAX_CAMPAIGN_REPLICAS {
        return Err(CliError::bad(
            "--campaign-replicas",
            job.campaign_replicas,
            &format!("0 to {MAX_CAMPAIGN_REPLICAS} (0: the campaign's specimens do not scatter)"),
        ));
    }
    let measured = job.measured()?;
    crate::compare::twhc::check_flags(&measured, &a.specimen)?;
    let tests = lab_tests(measured.clone())?;
    enough_features(&tests)?;
    job.grid = next_grid(a, &tests, job.strain_rate)?;
    let grid_twhc = job.grid.iter().any(|g| g.kind == TestKind::Twhc);
    if grid_twhc && a.specimen.specimen.is_empty() {
        twhc_resolution(a.specimen.packing.rmin, a.specimen.packing.rratio)?;
    }
    let dir = output_dir(a.output.out.as_ref(), "diagnose")?;
    if dir.read_dir().is_ok_and(|mut d| d.next().is_some()) {
        return Err(CliError::bad(
            "--out",
            dir.display(),
            "a new or empty folder (this one holds files; `dem-cli resume DIR` continues an interrupted diagnosis)",
        ));
    }
    let sp = &a.specimen;
    let replicas = match (a.replicas.count, sp.specimen.len()) {
        (Some(k), _) => Some(k),
        (None, 0) => {
            let n = sp.packing.pack_config(&start, &a.run)?.disk_count().max(1);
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

/// The annulus of each replica, for the TWHC tests: the middle of the block cut, as compare
/// cuts it.
fn annuli_of(specs: &[Specimen]) -> Result<Vec<Specimen>> {
    specs
        .iter()
        .enumerate()
        .map(|(k, s)| {
            crate::compare::twhc::annulus_of(s).map_err(|e| {
                CliError::Input(format!("replica specimen {k}: a TWHC test's annulus: {e}"))
            })
        })
        .collect()
}

/// Refuses a campaign whose tests define too few features to project the base knobs out of.
fn enough_features(tests: &[LabTest]) -> Result<()> {
    let knobs = calibrate::DEFAULT_FIT.len();
    let per: Vec<(String, usize)> = tests
        .iter()
        .map(|t| {
            let m = features::defined(&t.measured());
            (t.name().to_string(), m.iter().filter(|&&x| x).count())
        })
        .collect();
    let total: usize = per.iter().map(|p| p.1).sum();
    if total < knobs + 2 {
        return Err(CliError::bad(
            "--measured (features)",
            format!(
                "{total} ({})",
                per.iter()
                    .map(|(n, k)| format!("{n}: {k}"))
                    .collect::<Vec<_>>()
                    .join(", ")
            ),
            &format!(
                "at least {} features over the tests: the {knobs} base knobs are projected out of them (a lateral strain column gives Poisson's ratio and the crack-damage pair; a peak inside the window gives the peak, the drop and the residual)",
                knobs + 2
            ),
        ));
    }
    Ok(())
}

/// Effect strengths of each signature run, as fractions of the useful maximum: two points
/// show where a response bends (softening's does).
pub const SIGNATURE_AT: [f64; 2] = [0.5, 1.0];
/// The signature is extended linearly to this multiple of the useful maximum (or the
/// effect's largest value, if smaller): strengths just past the useful range can be fitted.
pub const SIGNATURE_REACH: f64 = 1.5;
/// The forward-difference step of the Jacobian in the unit box of each base knob (a factor
/// of 1.3 on a modulus or a strength): large enough to rise above what the paired replicas
/// leave of the scatter, small enough to stay near linear.
const JACOBIAN_STEP: f64 = 0.05;
/// Seeds of the bootstrap and of the measurement-noise draws, mixed with `--seed`.
const BOOTSTRAP_SEED: u64 = 0x0b00_7577;
const MEASUREMENT_SEED: u64 = 0x5ca1_7e57;
const CONFUSION_SEED: u64 = 0xc0f0_5e55;
/// A feature more than this many noise widths off after the best candidate is named as
/// carrying an unexplained misfit.
const MISFIT_NAMED: f64 = 2.5;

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
                write_json(dir, &v)?;
            }
            Err(e)
        }
    }
}

/// The model runs of a diagnosis, before the statistics.
struct Diagnosis {
    start_error: f64,
    baseline: Model,
    baseline_error: f64,
    /// The baseline's knobs in the unit box.
    u0: Vec<f64>,
    /// Each knob's probe step in the unit box.
    steps: Vec<f64>,
    /// The probe models, one per knob.
    probes: Vec<Model>,
    /// Each effect's signature models and strengths.
    signature_models: Vec<Vec<(f64, Model)>>,
    /// Runs on every test: the baseline, the knob probes, then each effect's signature runs.
    runs: Vec<Vec<Run>>,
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

fn diagnose_all(ev: &Evaluator, job: &Job, tests: &[LabTest]) -> Result<Reached> {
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
    let u0: Vec<f64> = base_knobs
        .iter()
        .map(|k| k.unit(k.get(&baseline)))
        .collect();
    let mut steps = Vec::new();
    let mut models = vec![baseline];
    for j in 0..base_knobs.len() {
        let mut u = u0.clone();
        let h = if u[j] + JACOBIAN_STEP <= 1.0 {
            JACOBIAN_STEP
        } else {
            -JACOBIAN_STEP
        };
        u[j] += h;
        steps.push(h);
        models.push(calibrate::model_at(&base_knobs, &baseline, &u)?);
    }
    let effects = job.effects();
    let mut signature_models = Vec::new();
    for d in &effects {
        let mut list = Vec::new();
        for f in SIGNATURE_AT {
            let s = (f * d.info.useful_max).min(d.info.max);
            let mut m = baseline;
            m.set(d.name, s)?;
            list.push((s, m));
            models.push(m);
        }
        signature_models.push(list);
    }
    eprintln!(
        "signatures: each of {} base knobs and {} effect(s) at {:?} x their useful maximum on the calibrated baseline, on the same replicas: {} model runs",
        base_knobs.len(),
        effects.len(),
        SIGNATURE_AT,
        (models.len() - 1) * n
    );
    let pairs: Vec<(Model, usize)> = models
        .iter()
        .flat_map(|m| all.iter().map(move |&i| (*m, i)))
        .collect();
    let flat = ev.assess(&pairs)?;
    let runs: Vec<Vec<Run>> = flat.chunks(n).map(|c| c.to_vec()).collect();
    let probes = models[1..=base_knobs.len()].to_vec();
    Ok(Reached::All(Diagnosis {
        start_error,
        baseline,
        baseline_error,
        u0,
        steps,
        probes,
        signature_models,
        runs,
    }))
}

/// The statistics of a diagnosis: slots, noise, the problem and its verdict.
struct Analysis {
    slots: Vec<Slot>,
    left_out: Vec<String>,
    measured: DVector<f64>,
    baseline: DVector<f64>,
    sd_one: DVector<f64>,
    sd_measurement: DVector<f64>,
    source: noise::Source,
    problem: Problem,
    thresholds: decision::Thresholds,
    verdict: decision::Verdict,
    held_out: Vec<(f64, Vec<f64>)>,
    confusion: Vec<Vec<f64>>,
    /// Per effect: cosines beyond the knobs to every effect.
    cosines: Vec<Vec<f64>>,
    white_residual: DVector<f64>,
}

fn analyse(
    job: &Job,
    tests: &[LabTest],
    masks: &[[bool; features::COUNT]],
    disks: &[usize],
    d: &Diagnosis,
) -> Result<Analysis> {
    let n = tests.len();
    let measured_curves: Vec<Sampled> = tests.iter().map(LabTest::measured).collect();
    let measured: Vec<Values> = measured_curves.iter().map(features::extract).collect();
    let means: Vec<Vec<Values>> = d
        .runs
        .iter()
        .map(|rs| {
            rs.iter()
                .enumerate()
                .map(|(i, r)| tests[i].values(r, &masks[i]))
                .collect()
        })
        .collect();
    let mut slots = Vec::new();
    let mut left_out = Vec::new();
    for i in 0..n {
        // A compression curve's slots, or a TWHC curve's.
        let own = if tests[i].is_twhc() {
            features::COMPRESSION..features::COUNT
        } else {
            0..features::COMPRESSION
        };
        for (f, feat) in FEATURES.iter().enumerate().filter(|(f, _)| own.contains(f)) {
            if measured[i][f].is_none() {
                left_out.push(format!(
                    "{} {}: not defined by the measured curve",
                    tests[i].name(),
                    feat.0
                ));
                continue;
            }
            if means.iter().any(|m| m[i][f].is_none()) {
                left_out.push(format!(
                    "{} {}: not defined by some model run",
                    tests[i].name(),
                    feat.0
                ));
                continue;
            }
            slots.push((i, f));
        }
    }
    let knobs = d.steps.len();
    if slots.len() < knobs + 2 {
        return Err(CliError::Other(format!(
            "the model runs define only {} of the campaign's features ({}), fewer than the {} base knobs plus 2: nothing is left once the knobs are projected out",
            slots.len(),
            left_out.join("; "),
            knobs
        )));
    }
    let m = slots.len();
    let vec_of = |v: &[Values]| {
        DVector::from_iterator(m, slots.iter().map(|&(i, f)| v[i][f].unwrap_or(0.0)))
    };
    let z = vec_of(&measured);
    let f0 = vec_of(&means[0]);
    let r = &z - &f0;
    let mut jac = DMatrix::zeros(m, knobs);
    for j in 0..knobs {
        let fj = vec_of(&means[1 + j]);
        jac.set_column(j, &((fj - &f0) / d.steps[j]));
    }
    let effects = job.effects();
    let mut signatures = Vec::new();
    let mut at = 1 + knobs;
    for (e, list) in d.signature_models.iter().enumerate() {
        let mut deltas = Vec::new();
        let mut strengths = Vec::new();
        for (s, _) in list {
            deltas.push(vec_of(&means[at]) - &f0);
            strengths.push(*s);
            at += 1;
        }
        let info = effects[e].info;
        signatures.push(Signature {
            strengths,
            deltas,
            max: (SIGNATURE_REACH * info.useful_max).min(info.max),
        });
    }
    // Packing scatter: each model's replicas, paired across models.
    let k = job.specimens.len();
    let replica_sets: Vec<Vec<DVector<f64>>> = d
        .runs
        .iter()
        .map(|rs| {
            (0..k)
                .filter_map(|rep| {
                    let x: Option<Vec<f64>> = slots
                        .iter()
                        .map(|&(i, f)| rs[i].replicas.get(rep).and_then(|v| v[f]))
                        .collect();
                    x.map(DVector::from_vec)
                })
                .collect::<Vec<_>>()
        })
        .filter(|v: &Vec<DVector<f64>>| v.len() == k)
        .collect();
    let (one, source) = noise::packing(
        &replica_sets,
        &f0,
        &slots,
        disks,
        job.noise_prior == NoisePrior::Preset,
    );
    let campaign = if job.campaign_replicas == 0 {
        0.0
    } else {
        1.0 / job.campaign_replicas as f64
    };
    let base_curves: Vec<Sampled> = d.runs[0].iter().map(|r| r.mean.clone()).collect();
    let meas = noise::measurement(
        &measured_curves,
        &base_curves,
        masks,
        &slots,
        job.seed ^ MEASUREMENT_SEED,
    );
    // The model's replica mean scatters by one packing's covariance / K on every test; the
    // campaign's compression curves are means of M packings, shared across its tests, and a
    // TWHC test is one specimen (a mean of annuli that fail at different pressures fails
    // nowhere: the hidden-effect maker takes the first packing's), so between two TWHC
    // features the campaign's part is one packing's, and 1/M otherwise.
    let twhc_slot: Vec<bool> = slots.iter().map(|&(i, _)| tests[i].is_twhc()).collect();
    let cov = DMatrix::from_fn(m, m, |r, c| {
        let part = if job.campaign_replicas == 0 {
            0.0
        } else if twhc_slot[r] && twhc_slot[c] {
            1.0
        } else {
            campaign
        };
        one[(r, c)] * (1.0 / k.max(1) as f64 + part)
    }) + &meas;
    let problem = Problem {
        residual: r,
        cov,
        jacobian: jac,
        signatures,
        useful_max: effects.iter().map(|d| d.info.useful_max).collect(),
        test_of: slots.iter().map(|s| s.0).collect(),
    };
    let space = problem.space().ok_or_else(|| {
        CliError::Other(
            "the features' noise covariance is singular: no feature scatters at all".into(),
        )
    })?;
    let thresholds = problem.thresholds(&space, job.seed ^ BOOTSTRAP_SEED);
    let b = space.whiten(&problem.rows(), &problem.residual);
    let verdict = problem.decide(&space, &b, &thresholds);
    let held_out = problem.held_out();
    let confusion = problem.predicted_confusion(&space, &thresholds, job.seed ^ CONFUSION_SEED);
    let ne = problem.signatures.len();
    let ju = |e: usize| space.nearest(e, problem.useful_max[e]);
    let cosines = (0..ne)
        .map(|a| (0..ne).map(|c| space.cosine(a, ju(a), c, ju(c))).collect())
        .collect();
    let sd =
        |c: &DMatrix<f64>| DVector::from_iterator(m, (0..m).map(|i| c[(i, i)].max(0.0).sqrt()));
    Ok(Analysis {
        left_out,
        measured: z,
        baseline: f0,
        sd_one: sd(&one),
        sd_measurement: sd(&meas),
        source,
        thresholds,
        verdict,
        held_out,
        confusion,
        cosines,
        white_residual: b,
        slots,
        problem,
    })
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

/// The next test: the grid's model runs at the calibrated baseline (the baseline, each knob
/// probe, each candidate effect at its strength, on the same replicas) and the grid ranked
/// by how well each test would separate the candidates; `None` when the decision needs no
/// further test or the grid is off.
fn next_test_of(
    ev: &Evaluator,
    job: &Job,
    tests: &[LabTest],
    d: &Diagnosis,
    a: &Analysis,
) -> Result<Option<rep::NextTest>> {
    if job.grid.is_empty() {
        return Ok(None);
    }
    let Some(cands) = next_test::candidates(&a.verdict, &a.problem.useful_max) else {
        return Ok(None);
    };
    let effects = job.effects();
    let n = tests.len();
    let mut models = vec![d.baseline];
    models.extend(d.probes.iter().copied());
    let mut effect_run: Vec<Option<(f64, usize)>> = vec![None; effects.len()];
    for c in &cands {
        if let Some(e) = c.effect {
            let s = c.strength.min(effects[e].info.max);
            let mut m = d.baseline;
            m.set(effects[e].name, s)?;
            effect_run[e] = Some((s, models.len()));
            models.push(m);
        }
    }
    let per = models.len();
    let pairs: Vec<(Model, usize)> = (0..job.grid.len())
        .flat_map(|g| models.iter().map(move |m| (*m, n + g)))
        .collect();
    let name_of = |c: Option<usize>| c.map_or("none".to_string(), |e| effects[e].name.to_string());
    eprintln!(
        "next test: separating {} on {} grid test(s): {} model runs",
        cands
            .iter()
            .map(|c| name_of(c.effect))
            .collect::<Vec<_>>()
            .join(", "),
        job.grid.len(),
        pairs.len()
    );
    // A grid test whose model runs fail (an unstable run at a rate or stress the campaign never
    // asked of the model) is left out of the ranking, said why, and the others go on; the
    // campaign's own runs are not at stake here.
    let mut failed: Vec<String> = Vec::new();
    let mut grid_runs: Vec<Option<Vec<Run>>> = Vec::with_capacity(job.grid.len());
    for (g, chunk) in pairs.chunks(per).enumerate() {
        match ev.assess(chunk) {
            Ok(r) => grid_runs.push(Some(r)),
            Err(e @ CliError::Interrupted(_)) => return Err(e),
            Err(e) => {
                let why = format!("{}: a model run failed: {e}", job.grid[g].name());
                eprintln!("next test: {why}");
                failed.push(why);
                grid_runs.push(None);
            }
        }
    }
    let k = job.specimens.len();
    let campaign = if job.campaign_replicas == 0 {
        0.0
    } else {
        1.0 / job.campaign_replicas as f64
    };
    let scale = 1.0 / k.max(1) as f64 + campaign;
    // The lab measures the new test as it measured the campaign: each feature's measurement
    // noise relative to its value, averaged over the campaign's tests; a compression feature
    // no campaign test defines is not measured in the new one either. A TWHC test asked of a
    // campaign without one is taken as measured to `TWHC_MEASUREMENT_REL`.
    let mut rel = [(0.0f64, 0usize); features::COUNT];
    for (r, &(_, f)) in a.slots.iter().enumerate() {
        rel[f].0 += a.sd_measurement[r] / a.baseline[r].abs().max(noise::PRIOR_SCALE[f]);
        rel[f].1 += 1;
    }
    if !tests.iter().any(LabTest::is_twhc) {
        for (j, &x) in TWHC_MEASUREMENT_REL.iter().enumerate() {
            rel[features::COMPRESSION + j] = (x, 1);
        }
    }
    let ff = a.thresholds.false_alarm;
    let mut seps = Vec::with_capacity(job.grid.len());
    for (g, runs) in grid_runs.iter().enumerate() {
        let Some(runs) = runs else {
            seps.push(None);
            continue;
        };
        let grid_test = &ev.tests[n + g];
        let vals: Vec<Values> = runs
            .iter()
            .map(|r| grid_test.values(r, &[true; features::COUNT]))
            .collect();
        let base = if grid_test.is_twhc() {
            vals[0]
        } else {
            features::extract(&runs[0].mean)
        };
        let kept: Vec<usize> = (0..features::COUNT)
            .filter(|&f| rel[f].1 > 0 && base[f].is_some() && vals.iter().all(|v| v[f].is_some()))
            .collect();
        if kept.len() < 2 {
            seps.push(None);
            continue;
        }
        let m1 = kept.len();
        let vec_of =
            |v: &Values| DVector::from_iterator(m1, kept.iter().map(|&f| v[f].unwrap_or(0.0)));
        let f0 = vec_of(&vals[0]);
        let mut jac = DMatrix::zeros(m1, d.steps.len());
        for j in 0..d.steps.len() {
            jac.set_column(j, &((vec_of(&vals[1 + j]) - &f0) / d.steps[j]));
        }
        let deltas = effect_run
            .iter()
            .map(|x| x.map(|(s, at)| (s, vec_of(&vals[at]) - &f0)))
            .collect();
        let slots: Vec<Slot> = kept.iter().map(|&f| (n + g, f)).collect();
        let sets: Vec<Vec<DVector<f64>>> = runs
            .iter()
            .filter_map(|r| {
                r.replicas
                    .iter()
                    .map(|v| {
                        kept.iter()
                            .map(|&f| v[f])
                            .collect::<Option<Vec<f64>>>()
                            .map(DVector::from_vec)
                    })
                    .collect::<Option<Vec<_>>>()
            })
            .filter(|v| v.len() == k)
            .collect();
        let (one, _) = noise::packing(
            &sets,
            &f0,
            &slots,
            &ev.disks,
            job.noise_prior == NoisePrior::Preset,
        );
        let meas = DMatrix::from_diagonal(&DVector::from_iterator(
            m1,
            kept.iter().enumerate().map(|(r, &f)| {
                let sd = rel[f].0 / rel[f].1 as f64 * f0[r].abs().max(noise::PRIOR_SCALE[f]);
                sd * sd
            }),
        ));
        let rows = next_test::Rows {
            test: n + g,
            jacobian: jac,
            deltas,
            cov: one
                * (scale
                    + if grid_test.is_twhc() && campaign > 0.0 {
                        1.0 - campaign
                    } else {
                        0.0
                    })
                + meas,
        };
        seps.push(next_test::separation(
            &next_test::augmented(&a.problem, &rows),
            &cands,
            ff,
        ));
    }
    let today = next_test::separation(&a.problem, &cands, ff)
        .unwrap_or(next_test::Separation { gaps: Vec::new() });
    let order = next_test::ranked(&seps);
    let Some(&first) = order.first() else {
        eprintln!("next test: no grid test defines enough features to be scored");
        return Ok(None);
    };
    let score = |s: &next_test::Separation| rep::TestScore {
        expected_separation: s.widths(),
        hardest_pair: s
            .hardest()
            .map_or(Vec::new(), |h| vec![name_of(h.truth), name_of(h.taken_for)]),
        pairs_told_apart: s.chance(),
        pairs: s
            .gaps
            .iter()
            .map(|x| rep::PairGap {
                truth: name_of(x.truth),
                taken_for: name_of(x.taken_for),
                chi2: x.chi2,
                chance: x.chance,
            })
            .collect(),
    };
    let option = |g: usize| -> Option<rep::TestOption> {
        let t = &job.grid[g];
        let twhc = t.kind == TestKind::Twhc;
        seps[g].as_ref().map(|s| rep::TestOption {
            test: t.name(),
            kind: t.kind.name(),
            confining_mpa: t.confining / 1e6,
            strain_rate_per_s: (!twhc).then_some(t.strain_rate),
            rate_factor: t.rate_factor,
            pressure_rate_mpa_per_s: twhc.then_some(crate::lab::twhc::DEFAULT_PRESSURE_RATE),
            score: score(s),
        })
    };
    let best = option(first).expect("ranked tests are scored");
    let alternatives: Vec<rep::TestOption> = order
        .iter()
        .skip(1)
        .take(1)
        .filter_map(|&g| option(g))
        .collect();
    let t = &job.grid[first];
    let hard = best.score.hardest_pair.clone();
    let sentence = format!(
        "run {}{}: it separates {} from {} (the hardest pair) by about {:.1} noise widths (today {:.1}), and tells {:.0} % of the candidate pairs apart (today {:.0} %)",
        t.words(),
        order
            .get(1)
            .map_or(String::new(), |&g| format!(", or {}", job.grid[g].words())),
        hard.first().map_or("-", |s| s.as_str()),
        hard.get(1).map_or("-", |s| s.as_str()),
        best.score.expected_separation,
        today.widths(),
        100.0 * best.score.pairs_told_apart,
        100.0 * today.chance(),
    );
    let rated = t.rate_factor != 1.0
        || tests
            .iter()
            .filter_map(LabTest::curve)
            .any(|x| x.strain_rate.is_some());
    let template = if t.kind == TestKind::Twhc {
        format!(
            "test,kind,pressure_mpa,convergence_mm\n{},twhc,PRESSURE_MPA,CONVERGENCE_MM\n",
            t.name()
        )
    } else {
        format!(
        "test,kind,confining_mpa,axial_strain,lateral_strain,deviatoric_mpa{}\n{},{},{},AXIAL_STRAIN,LATERAL_STRAIN,DEVIATORIC_MPA{}\n",
        if rated { ",strain_rate_per_s" } else { "" },
        t.name(),
        t.kind.name(),
        t.confining / 1e6,
        if rated { format!(",{}", t.strain_rate) } else { String::new() }
        )
    };
    Ok(Some(rep::NextTest {
        best,
        alternatives,
        candidates: cands.iter().map(|c| name_of(c.effect)).collect(),
        candidate_strengths: cands.iter().map(|c| c.strength).collect(),
        today: score(&today),
        sentence,
        template,
        grid: (0..job.grid.len()).filter_map(option).collect(),
        model_runs: pairs.len(),
        failed,
    }))
}

/// The measurement noise of a TWHC test's features (elastic convergence, failure pressure,
/// convergence past failure), relative, when the campaign has no TWHC test to read it from:
/// a borehole gauge reading to a few micrometres on a curve sampled every 0.25 MPa (the
/// hidden-effect maker's `TWHC_NOISE_MM`), propagated through the features' fits.
const TWHC_MEASUREMENT_REL: [f64; 3] = [0.02, 0.03, 0.02];

/// What the pointwise error is, for the reports.
const POINTWISE_ERROR: &str = "per test, the RMS of compare's q error and the volumetric-strain error of the model's curve averaged over the replica specimens; over tests, their RMS";

fn write_json<T: Serialize>(dir: &Path, v: &T) -> Result<String> {
    let json = serde_json::to_string_pretty(v).map_err(|e| CliError::Other(e.to_string()))?;
    atomic::write(&dir.join("diagnose.json"), format!("{json}\n").as_bytes())?;
    Ok(json)
}

/// A value with its unit, for sentences.
fn with_unit(v: f64, unit: &str) -> String {
    if unit == "-" {
        format!("{v:.3}")
    } else {
        format!("{v:.3} {unit}")
    }
}

#[allow(clippy::too_many_arguments)]
fn finish(
    dir: &Path,
    job: &Job,
    tests: &[LabTest],
    specs: &[Specimen],
    pool: &rayon::ThreadPool,
    ev: &Evaluator,
    d: Diagnosis,
) -> Result<()> {
    let a = analyse(job, tests, &ev.masks, &ev.disks, &d)?;
    let effects = job.effects();
    let v = &a.verdict;
    let th = &a.thresholds;
    let all: Vec<usize> = (0..tests.len()).collect();
    let base_knobs = calibrate::knobs(&[])?;
    // Stages each effect repairs: its fit cuts the noise-scaled misfit of the stage's features
    // by a quarter or more, where the baseline's was above the noise.
    let std_base = a.problem.standardized(None, &v.fits[0]);
    let stage_norms = |x: &DVector<f64>| {
        let mut s = [(0.0f64, 0usize); 5];
        for (r, &(_, f)) in a.slots.iter().enumerate() {
            let st = FEATURES[f].2;
            s[st].0 += x[r] * x[r];
            s[st].1 += 1;
        }
        s
    };
    let base_stages = stage_norms(&std_base);
    let repaired = |e: usize| -> Vec<&'static str> {
        let x = a.problem.standardized(Some(e), &v.fits[e + 1]);
        let s = stage_norms(&x);
        (0..5)
            .filter(|&st| {
                let (b, c) = base_stages[st];
                c > 0 && b >= c as f64 && s[st].0.sqrt() <= 0.75 * b.sqrt()
            })
            .map(|st| STAGES[st])
            .collect()
    };
    let base_heldout = a.held_out[0].0;
    let mut order: Vec<usize> = (0..effects.len()).collect();
    // Strongest evidence first; ties keep the registry's order (the sort is stable).
    order.sort_by(|&x, &y| v.evidence[y].chi2_drop.total_cmp(&v.evidence[x].chi2_drop));
    let sentence_of = |e: usize| -> String {
        let d0 = effects[e];
        let ev0 = &v.evidence[e];
        let val = with_unit(ev0.strength, d0.info.unit);
        if v.recommended == Some(e) {
            let st = repaired(e);
            let where_ = if st.is_empty() {
                String::new()
            } else {
                format!(
                    ", mostly in the {} stage(s)",
                    st.join(", ").replace('_', "-")
                )
            };
            format!(
                "Adding {} ({val}) explains what the base knobs cannot: the misfit falls from {:.1} to {:.1} (chi-square; a claim needs a fall of {:.1}, which 5 % of campaigns without an effect reach by chance){where_}: {}.",
                d0.name, v.chi2_baseline, ev0.chi2, th.false_alarm, d0.info.symptom
            )
        } else if !ev0.ruled_out {
            format!(
                "{} ({val}) is not ruled out: it fits within {:.2} of the best candidate (chi-square drop {:.1}, the bar for a claim {:.1}).",
                d0.name, decision::RULED_OUT, ev0.chi2_drop, th.false_alarm
            )
        } else {
            format!(
                "{} is ruled out: at any strength that matters it fits worse than the best candidate by more than {:.2} (chi-square drop {:.1}).",
                d0.name, decision::RULED_OUT, ev0.chi2_drop
            )
        }
    };
    let name_of = |c: &Option<usize>| c.map_or("none".to_string(), |e| effects[e].name.to_string());
    let ranking: Vec<rep::Ranked> = order
        .iter()
        .map(|&e| {
            let (h, folds) = &a.held_out[e + 1];
            rep::Ranked {
                effect: effects[e].name.into(),
                value: v.evidence[e].strength,
                unit: effects[e].info.unit,
                heldout_error: *h,
                reduction: diagnose::reduction(base_heldout, *h),
                fold_heldout_errors: folds.clone(),
                stages: repaired(e),
                chi2_drop: v.evidence[e].chi2_drop,
                ruled_out: v.evidence[e].ruled_out,
                sentence: sentence_of(e),
            }
        })
        .collect();
    // The verification run: the recommended effect at its fitted strength, with the knob
    // change the fit asked for.
    let mut verification = None;
    let mut best_model = d.baseline;
    if let Some(e) = v.recommended {
        let fit = &v.fits[e + 1];
        let u: Vec<f64> =
            d.u0.iter()
                .zip(fit.knobs.iter())
                .map(|(a, b)| (a + b).clamp(0.0, 1.0))
                .collect();
        let mut m = calibrate::model_at(&base_knobs, &d.baseline, &u)?;
        m.set(effects[e].name, fit.strength.min(effects[e].info.max))?;
        eprintln!(
            "verification: {} at {:.4} with the knobs refitted, on every test",
            effects[e].name, fit.strength
        );
        let runs = ev.assess(&all.iter().map(|&i| (m, i)).collect::<Vec<_>>())?;
        let fv: Vec<Values> = runs
            .iter()
            .enumerate()
            .map(|(i, r)| tests[i].values(r, &ev.masks[i]))
            .collect();
        let space = a.problem.space().expect("the space was built once");
        let rv = DVector::from_iterator(
            a.slots.len(),
            a.slots.iter().enumerate().map(|(r, &(i, f))| {
                fv[i][f].map_or(a.measured[r] - a.baseline[r], |x| a.measured[r] - x)
            }),
        );
        let achieved = space.whiten(&a.problem.rows(), &rv).norm_squared();
        let before = a.white_residual.norm_squared();
        let predicted = fit.residual.norm_squared();
        let error = diagnose::rms(runs.iter().map(|r| r.score.error));
        verification = Some(rep::Verification {
            effect: effects[e].name.into(),
            value: fit.strength,
            model: m,
            chi2_baseline: before,
            chi2_predicted: predicted,
            chi2_achieved: achieved,
            predicted_reduction: diagnose::reduction(before, predicted),
            achieved_reduction: diagnose::reduction(before, achieved),
            error_baseline: d.baseline_error,
            error,
        });
        best_model = m;
    }
    let next = next_test_of(ev, job, tests, &d, &a)?;
    let best_error = diagnose::rms(ev.scores(&best_model, &all)?.iter().map(|s| s.error));
    // The compare reports of the baseline and of the best model, for the curves and stages.
    let measured: Vec<Measured> = tests
        .iter()
        .map(|t| match t {
            LabTest::Curve(c) => Measured::Curve(c.clone()),
            LabTest::Twhc { test, .. } => Measured::Twhc(test.clone()),
        })
        .collect();
    let settings = job.settings();
    for (name, m) in [("baseline", &d.baseline), ("best", &best_model)] {
        let outcomes = run_campaign(
            &measured,
            specs,
            ev.annuli,
            m,
            &settings,
            0.05,
            pool,
            &|| {},
        )?;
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
    atomic::write(&dir.join("baseline.toml"), d.baseline.to_toml().as_bytes())?;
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
    for (r, x) in ranking.iter().enumerate() {
        let e = effects
            .iter()
            .position(|d0| d0.name == x.effect)
            .unwrap_or(0);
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
            v.evidence[e]
                .detectable_strength
                .map_or(String::new(), |s| s.to_string()),
        ])
        .map_err(io)?;
    }
    let csv = csv
        .into_inner()
        .map_err(|e| CliError::Other(e.to_string()))?;
    atomic::write(&dir.join("ranking.csv"), &csv)?;
    let files = campaign::measured_flags(&job.files);
    let run_flags = format!(
        "--strain-rate {} --output-every {} --precision {} --seed {}",
        job.strain_rate,
        job.output_every,
        job.settings().precision.name(),
        job.seed
    );
    // compare loads the saved replicas (packing them again with the best model's emod would
    // give other specimens), so it shows the mean curves of the reports; diagnose starts
    // from the same model, so its packing flags remake them.
    let saved = format!("{} {run_flags}", saved_specimen_flags(job.specimens.len()));
    let diagnose_flags = match &job.pack_flags {
        Some(p) => format!("{p} {run_flags}"),
        None => saved.clone(),
    };
    let tests_flags: String = job.tests.iter().map(|t| format!(" --test {t}")).collect();
    let commands = vec![
        format!("dem-cli compare {files}{tests_flags} --model DIR/model.toml {saved}"),
        format!(
            "dem-cli diagnose {files}{tests_flags} --model DIR/start.toml --candidates {} --budget {} --campaign-replicas {} --noise-prior {} --threads {} {diagnose_flags}",
            job.candidates.join(","),
            job.budget,
            job.campaign_replicas,
            match job.noise_prior {
                NoisePrior::Preset => "preset",
                NoisePrior::None => "none",
            },
            job.threads
        ),
    ];
    let ruled_in: Vec<String> = v.not_ruled_out.iter().map(name_of).collect();
    let largest = order.first().copied();
    let verdict = match (v.decision, v.recommended) {
        (Decision::Effect, Some(e)) => sentence_of(e),
        (Decision::None, _) => {
            let (who, drop) = largest.map_or(("no effect".to_string(), 0.0), |e| {
                (effects[e].name.to_string(), v.evidence[e].chi2_drop)
            });
            format!(
                "No effect explains more than the noise: the largest misfit drop ({who}, {drop:.1}) is below the bar for a claim, {:.1}, which 5 % of campaigns without an effect pass by chance.",
                th.false_alarm
            )
        }
        _ => format!(
            "The campaign needs an effect beyond the base knobs, but the data cannot tell {} apart: each fits within {:.2} of the best.",
            ruled_in.join(", "),
            decision::RULED_OUT
        ),
    };
    let unexplained = v.unexplained.then(|| {
        let best = v.recommended.or(v.best);
        let x = a
            .problem
            .standardized(best, &v.fits[best.map_or(0, |e| e + 1)]);
        let mut list: Vec<rep::Misfit> = a
            .slots
            .iter()
            .enumerate()
            .filter(|(r, _)| x[*r].abs() >= MISFIT_NAMED)
            .map(|(r, &(i, f))| rep::Misfit {
                test: tests[i].name().to_string(),
                feature: FEATURES[f].0,
                stage: STAGES[FEATURES[f].2],
                noise_widths: x[r],
            })
            .collect();
        list.sort_by(|p, q| q.noise_widths.abs().total_cmp(&p.noise_widths.abs()));
        rep::Unexplained {
            chi2: best.map_or(v.chi2_baseline, |e| v.evidence[e].chi2),
            threshold: th.unexplained,
            features: list,
        }
    });
    let k = job.specimens.len();
    let campaign = if job.campaign_replicas == 0 {
        0.0
    } else {
        1.0 / job.campaign_replicas as f64
    };
    let report = rep::Report {
        complete: true,
        tests: tests.iter().map(|t| t.name().to_string()).collect(),
        measured: job.files.iter().map(|f| f.0.clone()).collect(),
        decision: v.decision.name(),
        recommended: v.recommended.map(|e| effects[e].name.to_string()),
        not_ruled_out: ruled_in.clone(),
        unexplained,
        verdict: verdict.clone(),
        baseline: rep::Baseline {
            error_start: d.start_error,
            error: d.baseline_error,
            heldout_error: base_heldout,
            fold_heldout_errors: a.held_out[0].1.clone(),
            chi2: v.chi2_baseline,
            features: a.slots.len(),
            model: d.baseline,
        },
        ranking: ranking.clone(),
        evidence: effects
            .iter()
            .enumerate()
            .map(|(e, d0)| (d0.name.to_string(), v.evidence[e].clone()))
            .collect(),
        detectable_strength: effects
            .iter()
            .enumerate()
            .map(|(e, d0)| (d0.name.to_string(), v.evidence[e].detectable_strength))
            .collect(),
        verification: verification.clone(),
        next_test: next.clone(),
        noise: rep::NoiseReport {
            source: a.source,
            replicas: k,
            campaign_replicas: job.campaign_replicas,
            features: a
                .slots
                .iter()
                .enumerate()
                .map(|(r, &(i, f))| rep::FeatureNoise {
                    test: tests[i].name().to_string(),
                    feature: FEATURES[f].0,
                    unit: FEATURES[f].1,
                    measured: a.measured[r],
                    baseline: a.baseline[r],
                    sd_one_packing: a.sd_one[r],
                    sd_measurement: a.sd_measurement[r],
                    sd_total: a.problem.cov[(r, r)].max(0.0).sqrt(),
                })
                .collect(),
            left_out: a.left_out.clone(),
        },
        thresholds: rep::ThresholdReport {
            bootstrap: *th,
            ruled_out: decision::RULED_OUT,
            false_alarm_rate: decision::FALSE_ALARM,
        },
        detectability: rep::Detectability {
            effects: effects
                .iter()
                .enumerate()
                .map(|(e, d0)| rep::EffectDetectability {
                    effect: d0.name.into(),
                    useful_max: d0.info.useful_max,
                    noise_widths_at_useful_max: v.evidence[e].noise_widths_at_useful_max,
                    knob_share: v.evidence[e].knob_share,
                    cosines: effects
                        .iter()
                        .enumerate()
                        .filter(|&(c, _)| c != e)
                        .map(|(c, d1)| (d1.name.to_string(), a.cosines[e][c]))
                        .collect(),
                })
                .collect(),
            predicted_confusion: rep::Confusion {
                strength: decision::CONFUSION_STRENGTH,
                rows: std::iter::once("none".to_string())
                    .chain(effects.iter().map(|d0| d0.name.to_string()))
                    .collect(),
                columns: std::iter::once("none".to_string())
                    .chain(effects.iter().map(|d0| d0.name.to_string()))
                    .chain(std::iter::once("undecided".to_string()))
                    .collect(),
                shares: a.confusion.clone(),
            },
        },
        best: rep::Best {
            effect: v.recommended.map(|e| effects[e].name.to_string()),
            value: verification.as_ref().map(|x| x.value),
            error: best_error,
            model_file: "model.toml",
            model: best_model,
        },
        commands: commands.clone(),
        commands_note: "DIR is this diagnosis's folder",
        model_runs: ev.runs(),
        replicas: k,
        specimens: (0..k).map(specimen_file).collect(),
        method: [
            ("baseline", format!("COBYLA from the starting model on {}, every test, budget {}, on the pointwise curve error", calibrate::DEFAULT_FIT.join(", "), job.budget)),
            ("features", format!("per compression test: {}; per TWHC test: {} (docs/diagnosis.md), read on the measured strains (pressures) after a {}-point moving average", FEATURES[..features::COMPRESSION].iter().map(|f| f.0).collect::<Vec<_>>().join(", "), FEATURES[features::COMPRESSION..].iter().map(|f| f.0).collect::<Vec<_>>().join(", "), 2 * features::SMOOTH_HALF + 1)),
            ("signatures", format!("at the calibrated baseline, on the same replicas: each base knob moved by {JACOBIAN_STEP} of its unit box, each effect at {SIGNATURE_AT:?} x its useful maximum; an effect's signature is the feature change, joined linearly through the origin and extended to {SIGNATURE_REACH} x the useful maximum")),
            ("noise", format!("one packing's scatter from the replicas (K - 1 = {} degrees of freedom) shrunk towards the shipped prior (weight {}), times 1/K + 1/M (K = {k} replicas, M = {} campaign replicas), plus the measurement noise read off the measured curves' roughness ({} draws)", k.saturating_sub(1), noise::PRIOR_WEIGHT, job.campaign_replicas, noise::MEASUREMENT_DRAWS)),
            ("fit", format!("residual = knob changes (Gaussian prior of {} per unit box) + one effect's signature at a fitted strength, whitened by the noise covariance; chi-square with the knobs solved in closed form", crate::diagnose::signatures::KNOB_PRIOR)),
            ("decision", format!("no effect is ruled out when the largest chi-square drop exceeds the {:.0} % point of {} noise-only campaigns ({:.2}); an effect is ruled out when it fits worse than the best candidate by more than {}; one effect left: effect; several: undecided", 100.0 * (1.0 - decision::FALSE_ALARM), th.draws, th.false_alarm, decision::RULED_OUT)),
            ("heldout_error", "leave one test out: the knobs (and the strength) fitted on the other tests' features predict the one left out; its whitened residual per feature, RMS over folds (noise widths)".to_string()),
            ("campaign_scatter", format!("{campaign} of one packing's variance")),
            ("error", POINTWISE_ERROR.to_string()),
        ]
        .into_iter()
        .collect(),
    };
    let json = write_json(dir, &report)?;
    checkpoint::remove(dir)?;
    if job.json {
        println!("{json}");
        return Ok(());
    }
    println!("decision: {} — {verdict}", v.decision.name());
    println!("not ruled out: {}", ruled_in.join(", "));
    println!(
        "baseline: error {:.4} -> {:.4} calibrated; misfit of {} features {:.1} with the knobs refitted (99 % of noise-only campaigns leave less than {:.1}; a claim needs a drop of {:.1})",
        d.start_error, d.baseline_error, a.slots.len(), v.chi2_baseline, th.unexplained, th.false_alarm
    );
    println!(
        "{:<18} {:>10} {:>10} {:>10} {:>9}  {:<11} stages repaired",
        "effect", "strength", "drop", "held-out", "detectable", "ruled out"
    );
    for x in &ranking {
        let e = effects
            .iter()
            .position(|d0| d0.name == x.effect)
            .unwrap_or(0);
        println!(
            "{:<18} {:>10.4} {:>10.1} {:>10.3} {:>9}  {:<11} {}",
            x.effect,
            x.value,
            x.chi2_drop,
            x.heldout_error,
            v.evidence[e]
                .detectable_strength
                .map_or("-".to_string(), |s| format!("{s:.3}")),
            if x.ruled_out { "yes" } else { "no" },
            if x.stages.is_empty() {
                "-".to_string()
            } else {
                x.stages.join(", ")
            }
        );
    }
    if let Some(x) = &verification {
        println!(
            "verification: {} at {:.4}: misfit {:.1} -> {:.1} predicted, {:.1} achieved ({:.0} % / {:.0} %); curve error {:.4} -> {:.4}",
            x.effect, x.value, x.chi2_baseline, x.chi2_predicted, x.chi2_achieved,
            100.0 * x.predicted_reduction, 100.0 * x.achieved_reduction, x.error_baseline, x.error
        );
    }
    if let Some(x) = &next {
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
        "best model: {}/model.toml (error {best_error:.4} on all tests, {}); reports in {}/baseline and {}/best",
        dir.display(),
        match k {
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
