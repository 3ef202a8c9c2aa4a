//! A diagnosis's model runs through their cache: each `(model, test)` pair run once over the
//! replica specimens, in parallel, checkpointed as it finishes (the cache is the checkpoint),
//! and the COBYLA fit of a set of knobs on the pointwise curve error.

use crate::calibrate::{self, Knob};
use crate::checkpoint::{self, Checkpoint};
use crate::compare::RunSettings;
use crate::diagnose::features;
use crate::diagnose::job::Job;
use crate::diagnose::lab::{LabTest, Raw, Run};
use crate::diagnose::{self, Score};
use crate::error::{CliError, Result};
use crate::exec::{self, Task};
use crate::model::Model;
use crate::specimen::Specimen;
use std::cell::RefCell;
use std::collections::BTreeMap;
use std::path::Path;
use std::sync::Mutex;

/// COBYLA's first step for the baseline, in the unit box: a factor of 1.17 on a modulus or a
/// strength, 0.04 on fric, 0.09 on kn/ks. Calibrate's 0.1 (a factor of 1.7) is too coarse
/// for a budget of 20 from a preset that is already near: the first simplex overshoots and
/// COBYLA has no evaluations left to shrink its step.
pub(crate) const RHO_BASE: f64 = 0.03;
/// Steps below this in the unit box stop COBYLA.
const X_TOLERANCE: f64 = 1e-3;

/// One cached model run: the model's key, the test, what it gave.
pub(crate) type Entry = (u64, usize, Run);

/// A model run's cache key: the model's fingerprint and the test's index in the campaign.
type CacheKey = (u64, usize);

/// Runs and scores the model through tests, through the cache.
pub(crate) struct Evaluator<'a> {
    pub(crate) tests: &'a [LabTest],
    pub(crate) specs: &'a [Specimen],
    /// The annulus cut from each replica (empty when no test is a TWHC test).
    pub(crate) annuli: &'a [Specimen],
    /// Disks of each test's specimen (the replica's, or its annulus's): the prior's scale.
    pub(crate) disks: Vec<usize>,
    pub(crate) settings: RunSettings,
    pub(crate) pool: &'a rayon::ThreadPool,
    pub(crate) cache: Mutex<BTreeMap<CacheKey, Run>>,
    /// Which features each measured test defines.
    pub(crate) masks: Vec<[bool; features::COUNT]>,
    pub(crate) dir: &'a Path,
    pub(crate) job: &'a Job,
    /// Held while the checkpoint is written (chains finish runs concurrently).
    pub(crate) saving: Mutex<()>,
}

fn key(m: &Model) -> Result<u64> {
    Ok(checkpoint::fnv64(&checkpoint::encode(m)?))
}

impl Evaluator<'_> {
    pub(crate) fn scores(&self, m: &Model, which: &[usize]) -> Result<Vec<Score>> {
        let pairs: Vec<(Model, usize)> = which.iter().map(|&i| (*m, i)).collect();
        self.scores_of(&pairs)
    }

    pub(crate) fn scores_of(&self, pairs: &[(Model, usize)]) -> Result<Vec<Score>> {
        Ok(self.assess(pairs)?.into_iter().map(|a| a.score).collect())
    }

    /// The runs of `(model, test)` pairs: the cached ones at once, the others as one batch of
    /// the run executor (one run per replica specimen, each on one thread), each pair cached
    /// and checkpointed as its last replica's run ends.
    pub(crate) fn assess(&self, pairs: &[(Model, usize)]) -> Result<Vec<Run>> {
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
        // A handful of runs (one COBYLA evaluation) ends before a counter says anything.
        let progress =
            (missing.len() > 4).then(|| crate::progress::counter(missing.len(), "model runs"));
        let r = self.specs.len();
        let tasks: Vec<Task> = missing
            .iter()
            .flat_map(|&j| {
                let (m, i) = &pairs[j];
                (0..r).map(move |k| self.tests[*i].task(m, &self.settings, k))
            })
            .collect();
        let gather = Gather {
            ev: self,
            pairs,
            keys: &keys,
            missing: &missing,
            raws: Mutex::new(vec![vec![None; r]; missing.len()]),
            progress: progress.as_ref(),
        };
        let done = exec::run_batch(
            self.pool,
            exec::Specimens {
                specs: self.specs,
                annuli: self.annuli,
            },
            &tasks,
            &gather,
        );
        if let Some(p) = &progress {
            p.finish_and_clear();
        }
        done?;
        let c = self.cache.lock().expect("cache");
        Ok(keys.iter().map(|k| c[k].clone()).collect())
    }

    pub(crate) fn interrupted(&self) -> CliError {
        CliError::Interrupted(format!(
            "interrupted after {} model run(s): checkpoint written; continue with `dem-cli resume {}`",
            self.runs(),
            self.dir.display()
        ))
    }

    pub(crate) fn runs(&self) -> usize {
        self.cache.lock().expect("cache").len()
    }

    pub(crate) fn entries(&self) -> Vec<Entry> {
        let c = self.cache.lock().expect("cache");
        c.iter().map(|(&(k, i), r)| (k, i, r.clone())).collect()
    }

    pub(crate) fn save(&self) -> Result<()> {
        let _g = self.saving.lock().expect("save");
        save(self.dir, self.job, &self.entries())
    }

    /// Fits `knobs` from `start` on `tests`: the best model and its error there.
    pub(crate) fn fit(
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

/// Collects a batch's replica runs by pair: a pair's run is read, cached and checkpointed as
/// soon as all its replicas have ended, so a job stopped midway keeps every finished pair.
struct Gather<'a, 'b> {
    ev: &'a Evaluator<'b>,
    pairs: &'a [(Model, usize)],
    keys: &'a [CacheKey],
    /// The pairs run, by their index in `pairs`.
    missing: &'a [usize],
    raws: Mutex<Vec<Vec<Option<Raw>>>>,
    progress: Option<&'a crate::progress::Progress>,
}

impl exec::Watch for Gather<'_, '_> {
    fn before(&self) -> Result<()> {
        if crate::interrupt::requested() {
            return Err(self.ev.interrupted());
        }
        Ok(())
    }

    fn after(&self, t: usize, out: &exec::Output) -> Result<()> {
        let r = self.ev.specs.len();
        let (n, k) = (t / r, t % r);
        let raws: Vec<Raw> = {
            let mut all = self.raws.lock().expect("raws");
            all[n][k] = Some(Raw::of(out)?);
            if all[n].iter().any(Option::is_none) {
                return Ok(());
            }
            all[n].iter_mut().filter_map(Option::take).collect()
        };
        let j = self.missing[n];
        let i = self.pairs[j].1;
        let run = self.ev.tests[i].evaluate(&raws, &self.ev.masks[i]);
        self.ev
            .cache
            .lock()
            .expect("cache")
            .insert(self.keys[j], run);
        self.ev.save()?;
        if let Some(p) = self.progress {
            p.inc(1);
        }
        Ok(())
    }
}

pub(crate) fn save(dir: &Path, job: &Job, entries: &[Entry]) -> Result<()> {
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
