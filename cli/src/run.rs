//! A checkpointed lab run that is a whole command (triaxial, uniaxial, twhc), written once: the
//! precision and the law's effect type chosen once, the folder opened, the steps with their
//! checkpoints, the wall-clock time kept across resumes. What differs (building the driver,
//! the progress bar, the outputs) is the command's [`LabJob::drive`].

use crate::args::{ControlArgs, PrecisionArgs};
use crate::checkpoint::{self, Checkpoint};
use crate::error::Result;
use crate::lab::Precision;
use crate::model::Model;
use crate::specimen::Specimen;
use crate::state::{Checkpointed, Saved, Stepper};
use dem_core::law::effects::{EffectSet, WithLaw};
use dem_core::Real;
use serde::de::DeserializeOwned;
use serde::{Deserialize, Serialize};
use std::path::Path;
use std::time::Instant;

/// The [`LabJob`] accessors of a Job that keeps its flags in `cfg` (with `threads`) and its
/// [`RunSetup`] in `setup`, as triaxial's and twhc's do: written once here, not per command.
macro_rules! cfg_threads_and_setup {
    () => {
        fn threads(&self) -> usize {
            self.cfg.threads
        }
        fn setup(&self) -> &$crate::run::RunSetup {
            &self.setup
        }
        fn setup_mut(&mut self) -> &mut $crate::run::RunSetup {
            &mut self.setup
        }
    };
}
pub(crate) use cfg_threads_and_setup;

/// A command's configuration, saved as each checkpoint's `config` so that `resume` needs
/// nothing else.
pub trait LabJob: Serialize + DeserializeOwned + Clone + Sync {
    /// The subcommand, which `resume` dispatches on.
    fn command(&self) -> &str;
    /// Threads of the run's force evaluation.
    fn threads(&self) -> usize;
    /// What every lab run's configuration holds: precision, model, specimen, checkpoints.
    fn setup(&self) -> &RunSetup;
    /// The same, for the time kept across resumes.
    fn setup_mut(&mut self) -> &mut RunSetup;
    /// Builds the driver (or resumes it from `from`) in precision `R` with effect `E`, steps it
    /// with [`Run::open`] and [`Run::advance`], and writes the outputs.
    fn drive<R: Real, E: EffectSet<R>>(run: &Run<'_, Self>, from: Option<Saved>) -> Result<()>;

    /// The kernel's precision.
    fn precision(&self) -> Precision {
        self.setup().precision
    }
    /// The material (and the effects, which pick the law's type).
    fn model(&self) -> &Model {
        &self.setup().model
    }
    /// The specimen file's text, and whether the run packed it (then saved in its folder).
    fn specimen(&self) -> (&str, bool) {
        let s = self.setup();
        (&s.specimen, s.packed)
    }
    /// Steps between checkpoints (0: only at the start and on Ctrl-C).
    fn checkpoint_every(&self) -> u64 {
        self.setup().checkpoint_every
    }
    /// Wall-clock seconds spent before the last checkpoint (runs and resumes added up).
    fn elapsed_s(&self) -> f64 {
        self.setup().elapsed_s
    }
    /// Sets them, in the configuration a checkpoint saves.
    fn set_elapsed_s(&mut self, s: f64) {
        self.setup_mut().elapsed_s = s;
    }
}

/// The end of every lab command's checkpointed configuration, shared by triaxial, uniaxial and
/// twhc. Its fields are the ones each command's configuration ended with, in the same order,
/// so a checkpoint's bytes are unchanged: postcard writes a nested struct as its fields in a
/// row.
#[derive(Debug, Clone, Serialize, Deserialize)]
pub struct RunSetup {
    /// The kernel's precision.
    pub precision: Precision,
    /// The material and its effects.
    pub model: Model,
    /// The specimen file's text (exact: it round-trips bit for bit).
    pub specimen: String,
    /// Whether the run packed the specimen (then saved in its folder).
    pub packed: bool,
    /// Steps between checkpoints (0: only at the start and on Ctrl-C).
    pub checkpoint_every: u64,
    /// Wall-clock seconds spent before the last checkpoint (runs and resumes added up).
    pub elapsed_s: f64,
}

impl RunSetup {
    /// The record of a run of this setup on `spec` with `threads` and `seed` (summary.json's
    /// `run` block).
    pub fn record(
        &self,
        facts: crate::output::summary::RunFacts,
        spec: &Specimen,
        threads: usize,
        seed: u64,
    ) -> crate::output::summary::RunRecord {
        crate::output::summary::RunRecord::new(
            facts,
            spec,
            &self.model,
            self.precision,
            threads,
            seed,
        )
    }

    /// A run's setup at its start, from the flag groups every lab command has: no time spent
    /// yet.
    pub fn start(
        kernel: &PrecisionArgs,
        control: &ControlArgs,
        model: Model,
        spec: &Specimen,
        packed: bool,
    ) -> Self {
        RunSetup {
            precision: kernel.precision,
            model,
            specimen: spec.to_text(),
            packed,
            checkpoint_every: control.checkpoint_every,
            elapsed_s: 0.0,
        }
    }
}

/// One stint of a run: its folder, configuration, specimen and when the stint started.
pub struct Run<'a, J> {
    /// The output folder.
    pub dir: &'a Path,
    /// The configuration.
    pub job: &'a J,
    /// The specimen.
    pub spec: &'a Specimen,
    /// When this stint started.
    pub started: Instant,
}

impl<J: LabJob> Run<'_, J> {
    /// Writes a checkpoint of driver `t`.
    pub fn save<T: Stepper + Checkpointed>(&self, t: &T) -> Result<()> {
        checkpoint::write(self.dir, &self.checkpoint_of(t)?)
    }

    /// The checkpoint of driver `t` now (what [`Run::save`] writes; a kept state too).
    pub fn checkpoint_of<T: Stepper + Checkpointed>(&self, t: &T) -> Result<Checkpoint> {
        let mut job = self.job.clone();
        job.set_elapsed_s(job.elapsed_s() + self.started.elapsed().as_secs_f64());
        Ok(Checkpoint {
            command: job.command().to_string(),
            step: t.steps(),
            config: checkpoint::encode(&job)?,
            world: t.world_bytes()?,
            driver: t.driver_bytes()?,
        })
    }

    /// Opens the folder: a fresh run creates it with its packed specimen and first
    /// checkpoint; a resumed one says where it resumes.
    pub fn open<T: Stepper + Checkpointed>(&self, t: &T, fresh: bool) -> Result<()> {
        let resumed = (!fresh).then(|| (self.job.command(), t.steps()));
        let (text, packed) = self.job.specimen();
        checkpoint::begin(self.dir, resumed, packed.then_some(text), || self.save(t))
    }

    /// Steps `t` to its end, checkpointing as the job says; how the run ended (the outer
    /// error is a failed checkpoint write).
    pub fn advance<T: Stepper + Checkpointed>(
        &self,
        t: &mut T,
        events: &mut impl FnMut(T::Event),
    ) -> Result<Result<()>> {
        let every = self.job.checkpoint_every();
        checkpoint::run_loop(t, self.dir, every, events, |t| self.save(t))
    }

    /// Wall-clock seconds of the run so far, every stint included.
    pub fn wall_seconds(&self) -> f64 {
        self.job.elapsed_s() + self.started.elapsed().as_secs_f64()
    }
}

/// Runs `job` on `spec` into `dir` from its start (`from` None) or from a checkpoint.
pub fn execute<J: LabJob>(
    dir: &Path,
    job: J,
    spec: Specimen,
    from: Option<Saved>,
    started: Instant,
) -> Result<()> {
    let pool = crate::args::thread_pool(job.threads())?;
    let go = Go {
        run: Run {
            dir,
            job: &job,
            spec: &spec,
            started,
        },
        from,
    };
    pool.install(|| crate::lab::with_law(job.precision(), &job.model().effects, go))
}

/// Continues the run checkpointed in `dir` as `c` (called by `dem-cli resume`).
pub fn resume<J: LabJob>(dir: &Path, c: Checkpoint) -> Result<()> {
    let started = Instant::now();
    let job: J = checkpoint::decode(&c.config, "configuration")?;
    let spec = Specimen::parse(job.specimen().0, "the checkpoint's specimen")?;
    let from = Saved {
        world: c.world,
        driver: c.driver,
    };
    execute(dir, job, spec, Some(from), started)
}

/// A run waiting for its precision and its law's effect type (chosen once, by
/// [`crate::lab::with_law`]).
struct Go<'a, J> {
    run: Run<'a, J>,
    from: Option<Saved>,
}

impl<R: Real, J: LabJob> WithLaw<R> for Go<'_, J> {
    type Out = Result<()>;
    fn run<E: EffectSet<R>>(self) -> Result<()> {
        J::drive::<R, E>(&self.run, self.from)
    }
}
