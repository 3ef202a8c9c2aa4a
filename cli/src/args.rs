//! Raw command-line flags (clap) and their conversion into validated configurations.
//!
//! Interface units are named in every flag: mm for lengths, MPa for stresses, strain as a
//! fraction, 1/s for strain rates. Nothing is run until every flag has been checked.

use crate::error::{CliError, Result};
use crate::genesis::{PackConfig, DEFAULT_SIGMA0};
use crate::lab::Precision;
use crate::model::{self, Model, PRESET_POROSITY};
use crate::specimen::Specimen;
use serde::{Deserialize, Serialize};
use std::path::{Path, PathBuf};

/// The material's parameters: preset, model file and overrides (all genesis needs).
#[derive(clap::Args, Debug, Clone, Default, Serialize, Deserialize)]
pub struct MaterialArgs {
    /// Material preset: sandstone-10 (default), sandstone-12, sandstone-14.
    #[arg(long)]
    pub material: Option<String>,
    /// A model file (TOML, PFC parameter names, MPa and degrees) applied over the preset.
    #[arg(long, value_name = "FILE.toml")]
    pub model: Option<PathBuf>,
    /// Override one parameter, e.g. `--set pb_ten=4.5` (MPa); repeatable.
    #[arg(long = "set", value_name = "KEY=VALUE")]
    #[serde(rename = "set")]
    pub sets: Vec<String>,
}

impl MaterialArgs {
    /// The validated model, without effects.
    pub fn resolve(&self) -> Result<Model> {
        model::resolve(self.material.as_deref(), self.model.as_deref(), &self.sets)
    }
}

/// The material and the contact-law effects switched on: what a command that loads a
/// specimen needs.
#[derive(clap::Args, Debug, Clone, Default, Serialize, Deserialize)]
pub struct ModelArgs {
    /// Preset, model file and overrides.
    #[command(flatten)]
    #[serde(flatten)]
    pub material: MaterialArgs,
    /// Switch on a contact-law effect, e.g. `--effect softening=2`; repeatable, applied
    /// after the model file and `--set`. `dem-cli effects` lists names, units and ranges.
    #[arg(long = "effect", value_name = "NAME=VALUE")]
    #[serde(rename = "effect")]
    pub effects: Vec<String>,
}

impl ModelArgs {
    /// The validated model.
    pub fn resolve(&self) -> Result<Model> {
        let mut m = self.material.resolve()?;
        for e in &self.effects {
            m.apply_effect(e)?;
        }
        Ok(m)
    }
}

/// The kernel's precision, for every command that steps a specimen's world (genesis runs in
/// f64 whatever it is, so `pack` has none).
#[derive(clap::Args, Debug, Clone, Serialize, Deserialize)]
pub struct PrecisionArgs {
    /// Floating-point precision of the kernel.
    #[arg(long, value_enum, default_value = "f64")]
    pub precision: Precision,
}

/// Threads and seed, shared by every command that packs or steps a world.
#[derive(clap::Args, Debug, Clone, Serialize, Deserialize)]
pub struct RunArgs {
    /// Threads for force evaluation (results are identical for any count).
    #[arg(long, default_value_t = default_threads())]
    pub threads: usize,
    /// Random seed of the packing (and of per-bond draws).
    #[arg(long, default_value_t = 1)]
    pub seed: u64,
}

fn default_threads() -> usize {
    std::thread::available_parallelism().map_or(1, |n| n.get())
}

impl RunArgs {
    /// Checks the thread count.
    pub fn validate(&self) -> Result<()> {
        if self.threads == 0 || self.threads > 1024 {
            return Err(CliError::bad("--threads", self.threads, "1 to 1024"));
        }
        Ok(())
    }
}

/// The packing genesis makes: size, disk radii and porosity.
#[derive(clap::Args, Debug, Clone, Serialize, Deserialize)]
pub struct PackingArgs {
    /// Minimum disk radius, mm (coarser is faster; the paper's is 0.225).
    #[arg(long, value_name = "MM", default_value_t = 0.225)]
    pub rmin: f64,
    /// Ratio of largest to smallest radius.
    #[arg(long, default_value_t = 1.66)]
    pub rratio: f64,
    /// Specimen width, mm.
    #[arg(long, value_name = "MM", default_value_t = 63.5)]
    pub width: f64,
    /// Specimen height, mm.
    #[arg(long, value_name = "MM", default_value_t = 127.0)]
    pub height: f64,
    /// Target porosity of the packing (2D void fraction).
    #[arg(long, default_value_t = PRESET_POROSITY)]
    pub porosity: f64,
}

impl PackingArgs {
    /// The genesis settings these flags describe, for `model` and `run`.
    pub fn pack_config(&self, model: &Model, run: &RunArgs) -> Result<PackConfig> {
        for (name, v) in [
            ("--rmin (mm)", self.rmin),
            ("--width (mm)", self.width),
            ("--height (mm)", self.height),
        ] {
            if !(v.is_finite() && v > 0.0) {
                return Err(CliError::bad(name, v, "> 0"));
            }
        }
        if !(self.porosity > 0.0 && self.porosity < 1.0) {
            return Err(CliError::bad(
                "--porosity",
                self.porosity,
                "(0, 1), in practice (0.1, 0.5) for 2D disks",
            ));
        }
        let cfg = PackConfig {
            width: self.width * 1e-3,
            height: self.height * 1e-3,
            rmin: self.rmin * 1e-3,
            rratio: self.rratio,
            porosity: self.porosity,
            seed: run.seed,
            emod: model.emod * 1e6,
            sigma0: DEFAULT_SIGMA0,
            threads: run.threads,
        };
        cfg.validate()?;
        // Genesis runs an f64 world of the same size as the test's: refuse it before packing.
        let n = cfg.disk_count();
        crate::lab::check_memory(
            n,
            crate::lab::world_bytes::<f64, ()>(n),
            crate::lab::available_memory(),
        )?;
        Ok(cfg)
    }
}

/// How to obtain a specimen: a file, or genesis with these settings.
#[derive(clap::Args, Debug, Clone, Serialize, Deserialize)]
pub struct SpecimenArgs {
    /// A specimen file written by `dem-cli pack` (without one, the command packs its own).
    /// compare, calibrate and diagnose take it once per replica.
    #[arg(long, value_name = "FILE")]
    pub specimen: Vec<PathBuf>,
    /// The packing made when no file is given.
    #[command(flatten)]
    #[serde(flatten)]
    pub packing: PackingArgs,
}

impl SpecimenArgs {
    /// Loads the specimen file, or packs one (telling the user on stderr).
    pub fn obtain(&self, model: &Model, run: &RunArgs) -> Result<(Specimen, bool)> {
        match self.specimen.as_slice() {
            [] => {}
            [p] => return Ok((Specimen::load(p)?, false)),
            many => {
                return Err(CliError::bad(
                    "--specimen",
                    format!("given {} times", many.len()),
                    "one file (only compare, calibrate and diagnose take one per replica)",
                ))
            }
        }
        let p = &self.packing;
        let cfg = p.pack_config(model, run)?;
        crate::progress::note(&format!(
            "no --specimen given: packing a {} x {} mm specimen (rmin {} mm, about {} disks, seed {})",
            p.width,
            p.height,
            p.rmin,
            cfg.disk_count(),
            run.seed
        ));
        let spec = crate::genesis::pack(&cfg, |stage| {
            crate::progress::note(&format!("  genesis: {stage}"))
        })?;
        // What a run uses is what a file would give back, so packing inline or loading the
        // saved specimen.txt gives the same run.
        let spec = Specimen::parse(&spec.to_text(), "packed specimen")?;
        Ok((spec, true))
    }

    /// The replica specimens: the `--specimen` files, one per replica (then `k`, when
    /// given, must count them), or `k` packings (default 1) with seeds `--seed`, `--seed + 1`,
    /// ... Replica `j`'s runs use the seed plus `j` too.
    pub fn replicas(
        &self,
        model: &Model,
        run: &RunArgs,
        k: Option<usize>,
    ) -> Result<Vec<Specimen>> {
        let files = &self.specimen;
        let k = k.unwrap_or(files.len().max(1));
        if !(1..=MAX_REPLICAS).contains(&k) {
            return Err(CliError::bad(
                "--replicas",
                k,
                &format!("1 to {MAX_REPLICAS} specimens"),
            ));
        }
        if !files.is_empty() {
            if k != files.len() {
                return Err(CliError::bad(
                    "--replicas",
                    k,
                    &format!(
                        "{} with {} --specimen file(s), one per replica (or drop --specimen to pack {k} with seeds {} to {})",
                        files.len(),
                        files.len(),
                        run.seed,
                        run.seed + k as u64 - 1
                    ),
                ));
            }
            return files.iter().map(|p| Specimen::load(p)).collect();
        }
        (0..k)
            .map(|j| {
                let run = RunArgs {
                    seed: run.seed + j as u64,
                    ..run.clone()
                };
                self.obtain(model, &run).map(|s| s.0)
            })
            .collect()
    }

    /// The packing flags that remake [`SpecimenArgs::replicas`]' `k` specimens (None for
    /// `--specimen` files), for a command starting from the same model: genesis scales its
    /// packing stress by `emod`, so a different model packs different specimens (a command
    /// running another model loads the saved files: [`saved_specimen_flags`]).
    pub fn pack_flags(&self, k: usize) -> Option<String> {
        self.specimen.is_empty().then(|| {
            format!(
                "--rmin {} --rratio {} --width {} --height {} --porosity {} --replicas {k}",
                self.packing.rmin,
                self.packing.rratio,
                self.packing.width,
                self.packing.height,
                self.packing.porosity
            )
        })
    }
}

/// Where a command writes and what it prints.
#[derive(clap::Args, Debug, Clone, Serialize, Deserialize)]
pub struct OutputArgs {
    /// Output folder (default: a new folder named after the command or test, with -2, -3...
    /// appended when it exists).
    #[arg(long, value_name = "DIR")]
    // Not recorded: where a run went did not shape it, and `rerun --out` picks a new folder.
    #[serde(skip)]
    pub out: Option<PathBuf>,
    /// Print the command's JSON record (summary.json, report.json, ...) on stdout instead of
    /// the human summary.
    #[arg(long)]
    pub json: bool,
}

/// The flags of every command that runs lab tests on a model (triaxial, uniaxial, twhc,
/// compare, calibrate, diagnose, sweep): the material (or the model a fit starts from),
/// threads and seed, the kernel's precision, the specimen, and where the results go. One
/// group, flattened once by each command; recorded flat in a run's `settings`.
#[derive(clap::Args, Debug, Clone, Serialize, Deserialize)]
pub struct ModelRunArgs {
    /// The material, or the model a fit starts from.
    #[command(flatten)]
    #[serde(flatten)]
    pub model: ModelArgs,
    /// Threads (runs in parallel, one thread each) and seed.
    #[command(flatten)]
    #[serde(flatten)]
    pub run: RunArgs,
    /// Precision of the kernel.
    #[command(flatten)]
    #[serde(flatten)]
    pub kernel: PrecisionArgs,
    /// The specimen, loaded or packed.
    #[command(flatten)]
    #[serde(flatten)]
    pub specimen: SpecimenArgs,
    /// Output folder and --json.
    #[command(flatten)]
    #[serde(flatten)]
    pub output: OutputArgs,
}

/// The flags of a command that runs its own checkpointed lab test (triaxial, uniaxial, twhc,
/// sweep): the model, its run and where it writes, and how the run protects itself.
#[derive(clap::Args, Debug, Clone, Serialize, Deserialize)]
pub struct JobArgs {
    /// The material, threads and seed, precision, the specimen, the output.
    #[command(flatten)]
    #[serde(flatten)]
    pub setup: ModelRunArgs,
    /// Checkpoints and the time step's safety factor.
    #[command(flatten)]
    #[serde(flatten)]
    pub control: ControlArgs,
}

/// How many specimens each model run is averaged over.
#[derive(clap::Args, Debug, Clone, Serialize, Deserialize)]
pub struct ReplicaArgs {
    /// Specimens each model run is averaged over, packed with seeds --seed, --seed + 1, ...
    /// (default 1, or one per --specimen file; diagnose's: enough for about 1,200 disks in
    /// all). More smooth out one coarse packing's scatter, at that many times the cost.
    #[arg(long = "replicas", value_name = "K")]
    #[serde(rename = "replicas")]
    pub count: Option<usize>,
}

/// Largest `--replicas` accepted.
pub const MAX_REPLICAS: usize = 64;

/// The file replica `k` (from 0) is saved in: `specimen.txt`, `specimen-2.txt`, ...
pub fn specimen_file(k: usize) -> String {
    if k == 0 {
        "specimen.txt".into()
    } else {
        format!("specimen-{}.txt", k + 1)
    }
}

/// Saves the replica specimens' text in `dir` as `specimen.txt`, `specimen-2.txt`, ...
/// (atomically), where the printed commands ([`saved_specimen_flags`]) load them from.
pub fn write_replicas(dir: &Path, texts: &[String]) -> Result<()> {
    for (k, text) in texts.iter().enumerate() {
        crate::output::atomic::write(&dir.join(specimen_file(k)), text.as_bytes())?;
    }
    Ok(())
}

/// The replica specimens a checkpointed job keeps as text, parsed; `whose` names the job in
/// an error ("the calibration's specimen-2.txt").
pub fn parse_replicas(texts: &[String], whose: &str) -> Result<Vec<Specimen>> {
    texts
        .iter()
        .enumerate()
        .map(|(k, t)| Specimen::parse(t, &format!("{whose} {}", specimen_file(k))))
        .collect()
}

/// `--specimen DIR/specimen.txt --specimen DIR/specimen-2.txt ...`: the flags that load the
/// `k` replica specimens a command saved in its folder (DIR in its printed commands).
pub fn saved_specimen_flags(k: usize) -> String {
    (0..k)
        .map(|j| format!("--specimen DIR/{}", specimen_file(j)))
        .collect::<Vec<_>>()
        .join(" ")
}

/// Makes the output folder: `out` if given, else a new folder `default` (with `-2`, `-3`...
/// appended when it exists, so an earlier run is never overwritten).
pub fn output_dir(out: Option<&PathBuf>, default: &str) -> Result<PathBuf> {
    let dir = match out {
        Some(d) => d.clone(),
        None => {
            let mut d = PathBuf::from(default);
            let mut k = 2;
            while d.exists() {
                d = PathBuf::from(format!("{default}-{k}"));
                k += 1;
            }
            d
        }
    };
    if dir.exists() && !dir.is_dir() {
        return Err(CliError::bad(
            "--out",
            dir.display(),
            "a folder (this is a file)",
        ));
    }
    Ok(dir)
}

/// A rayon pool of `threads` workers for one run's force evaluation or its parallel tests.
pub fn thread_pool(threads: usize) -> Result<rayon::ThreadPool> {
    rayon::ThreadPoolBuilder::new()
        .num_threads(threads)
        .build()
        .map_err(|e| CliError::Other(format!("cannot start {threads} threads: {e}")))
}

/// How a long run protects itself: checkpoints, and the time step's safety factor.
#[derive(clap::Args, Debug, Clone, Serialize, Deserialize)]
pub struct ControlArgs {
    /// Write a checkpoint (checkpoint.bin in the output folder) every STEPS steps, for
    /// `dem-cli resume DIR`; 0 = only at the start and on Ctrl-C.
    #[arg(long, value_name = "STEPS", default_value_t = crate::checkpoint::DEFAULT_EVERY)]
    // Not recorded in settings: when checkpoints are written is no byte of the outputs (a run
    // checkpointed every 500 steps and resumed writes the bytes of one that never was), and
    // recording it would make the two summaries differ. `rerun` takes the default.
    #[serde(skip, default = "default_checkpoint_every")]
    pub checkpoint_every: u64,
    /// Time step as a fraction of the critical one. Above 1 explicit integration diverges:
    /// values up to 10 are accepted only to show what an unstable run reports.
    #[arg(long, value_name = "FRACTION", default_value_t = dem_core::integrate::DEFAULT_SAFETY)]
    pub dt_safety: f64,
}

fn default_checkpoint_every() -> u64 {
    crate::checkpoint::DEFAULT_EVERY
}

impl ControlArgs {
    /// Checks the values.
    pub fn validate(&self) -> Result<()> {
        if !(self.dt_safety.is_finite() && self.dt_safety > 0.0 && self.dt_safety <= 10.0) {
            return Err(CliError::bad(
                "--dt-safety",
                self.dt_safety,
                "(0, 10] (0.8 is PFC's customary factor; above 1 is unstable)",
            ));
        }
        Ok(())
    }
}
