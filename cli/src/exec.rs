//! The run executor under the campaigns' evaluation loops (compare, calibrate, diagnose,
//! sweep): a batch of independent model runs in (each one test on one replica specimen, run
//! on one thread), their results out in the batch's order. Locally the batch runs on the
//! command's thread pool; in an MPI job (the `mpi` feature, launched by `mpirun` or `srun`)
//! rank 0 hands the runs out to the other ranks as they become free (docs/cluster.md).
//!
//! Every run is bit-identical whichever thread or rank makes it, and the results are combined
//! in the batch's order, so the outputs do not depend on where the runs were made.

pub mod campaign;
#[cfg(feature = "mpi")]
mod farm;
pub mod sweep_value;

use crate::compare::campaign::TwhcTest;
use crate::compare::{run_test_controlled, twhc, RunSettings};
use crate::error::{CliError, Result};
use crate::lab::triaxial::{Controls, CurvePoint, Stop, TriaxialResult};
use crate::lab::twhc::TwhcPoint;
use crate::model::Model;
use crate::specimen::Specimen;
use rayon::prelude::*;
use serde::{Deserialize, Serialize};

/// One model run.
#[derive(Debug, Clone, Serialize, Deserialize)]
pub enum Task {
    /// A compression test of replica `replica`'s specimen.
    Compression {
        /// Which replica specimen.
        replica: usize,
        /// The model.
        model: Model,
        /// The replica's settings (its seed).
        settings: RunSettings,
        /// Confining stress, Pa.
        confining: f64,
        /// Axial strain the run goes to at most.
        max_strain: f64,
        /// Which stop rules apply.
        controls: Controls,
    },
    /// A TWHC test of the annulus cut from replica `replica`.
    Twhc {
        /// Which replica's annulus.
        replica: usize,
        /// The measured test (its pressure range).
        test: TwhcTest,
        /// The model.
        model: Model,
        /// The replica's settings.
        settings: RunSettings,
    },
    /// One value of a sweep, on the sweep's one specimen.
    Sweep(sweep_value::ValueTask),
}

/// What a run gave.
#[derive(Debug, Clone, Serialize, Deserialize)]
pub enum Output {
    /// A compression test's result.
    Compression(Compressed),
    /// A TWHC test's curve.
    Twhc(Vec<TwhcPoint>),
    /// A sweep value's outcome.
    Sweep(sweep_value::Outcome),
}

/// A compression run's [`TriaxialResult`] as it travels between ranks (the campaigns' runs
/// keep no snapshots; the stop reason is one of the machine's own texts).
#[derive(Debug, Clone, Serialize, Deserialize)]
pub struct Compressed {
    curve: Vec<CurvePoint>,
    particles: usize,
    bonds: usize,
    steps: u64,
    dt: f64,
    consolidation_steps: u64,
    stop_reason: String,
}

impl Compressed {
    fn of(r: TriaxialResult) -> Compressed {
        Compressed {
            curve: r.curve,
            particles: r.particles,
            bonds: r.bonds,
            steps: r.steps,
            dt: r.dt,
            consolidation_steps: r.consolidation_steps,
            stop_reason: r.stop_reason.to_string(),
        }
    }

    /// The curve.
    pub fn curve(&self) -> &[CurvePoint] {
        &self.curve
    }

    /// The result again.
    pub fn result(self) -> Result<TriaxialResult> {
        let known = [Stop::MaxStrain, Stop::Fell, Stop::Far, Stop::Peak]
            .map(Stop::text)
            .into_iter()
            .chain(["unstable", "interrupted"]);
        let stop_reason = known
            .into_iter()
            .find(|s| *s == self.stop_reason)
            .ok_or_else(|| {
                CliError::Other(format!(
                    "internal: a run's stop reason {:?} is none of this binary's",
                    self.stop_reason
                ))
            })?;
        Ok(TriaxialResult {
            curve: self.curve,
            particles: self.particles,
            bonds: self.bonds,
            steps: self.steps,
            dt: self.dt,
            consolidation_steps: self.consolidation_steps,
            snapshots: Vec::new(),
            stop_reason,
        })
    }
}

/// What the runs of a batch are made on: the replica specimens and the annulus cut from each
/// (empty when no run is a TWHC test).
#[derive(Debug, Clone, Copy)]
pub struct Specimens<'a> {
    /// The replica specimens.
    pub specs: &'a [Specimen],
    /// Their annuli.
    pub annuli: &'a [Specimen],
}

impl Task {
    /// Makes the run. `leader` is true on the process that writes the outputs (the local
    /// executor's), which alone may write a sweep value's checkpoint parts.
    pub fn run(&self, on: Specimens, leader: bool) -> Result<Output> {
        match self {
            Task::Compression {
                replica,
                model,
                settings,
                confining,
                max_strain,
                controls,
            } => {
                let spec = on.specs.get(*replica).ok_or_else(|| no_replica(*replica))?;
                run_test_controlled(spec, model, settings, *confining, *max_strain, *controls)
                    .map(|r| Output::Compression(Compressed::of(r)))
            }
            Task::Twhc {
                replica,
                test,
                model,
                settings,
            } => {
                let a = on.annuli.get(*replica).ok_or_else(|| {
                    CliError::Other(format!(
                        "test {}: no annulus was cut for a TWHC run",
                        test.name
                    ))
                })?;
                twhc::run(test, a, model, settings).map(Output::Twhc)
            }
            Task::Sweep(v) => {
                let spec = on.specs.first().ok_or_else(|| no_replica(0))?;
                sweep_value::run_value(v, spec, leader).map(Output::Sweep)
            }
        }
    }
}

fn no_replica(k: usize) -> CliError {
    CliError::Other(format!(
        "internal: a run on replica {k}, which was not made"
    ))
}

/// What the caller does around each run of a batch, on the process that writes the outputs:
/// `before` may refuse to start another (Ctrl-C), `after` sees each result as it arrives
/// (to checkpoint it, count it), in whatever order the runs end.
pub trait Watch: Sync {
    /// Called before a run is started; an error stops the batch.
    fn before(&self) -> Result<()> {
        Ok(())
    }
    /// Called with run `i`'s result as it ends; an error stops the batch.
    fn after(&self, _i: usize, _out: &Output) -> Result<()> {
        Ok(())
    }
}

/// Names the phase the batches that follow belong to (diagnose's "baseline's calibration"),
/// for an MPI job's closing lines: each phase's idle share of the serving ranks, which says
/// where more ranks would help. Changes nothing else; outside an MPI job it does nothing.
pub fn phase(name: &str) {
    #[cfg(feature = "mpi")]
    farm::phase(name);
    let _ = name;
}

/// Runs `tasks` on `on` and gives their results in the tasks' order: in an MPI job on the
/// other ranks, else on `pool` (one thread per run). The first error stops the batch.
pub fn run_batch(
    pool: &rayon::ThreadPool,
    on: Specimens,
    tasks: &[Task],
    watch: &dyn Watch,
) -> Result<Vec<Output>> {
    #[cfg(feature = "mpi")]
    if farm::workers() > 0 {
        return farm::run_batch(on, tasks, watch);
    }
    pool.install(|| {
        tasks
            .par_iter()
            .enumerate()
            .map(|(i, t)| {
                watch.before()?;
                let out = t.run(on, true)?;
                watch.after(i, &out)?;
                Ok(out)
            })
            .collect()
    })
}

/// Runs the command `f` as this process's part of the job: all of it on one machine, or under
/// MPI rank 0's part (the command, handing its runs out) while every other rank serves runs.
/// The ranks first check that they run the same binary on the same command line and input
/// files; if they do not, none runs anything and every rank exits with code 2. Gives the exit
/// code.
pub fn launched(args: &[std::ffi::OsString], f: impl FnOnce() -> u8) -> u8 {
    #[cfg(feature = "mpi")]
    if farm::under_mpi() {
        return farm::launched(args, f);
    }
    let _ = args;
    f()
}
