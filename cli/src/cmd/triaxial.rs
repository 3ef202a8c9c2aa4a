//! `dem-cli triaxial` and `dem-cli uniaxial`: flags, the run, and its outputs; and their
//! `dem-cli resume`.
//!
//! The run is checkpointed into its output folder (crate::checkpoint): at the start, every
//! `--checkpoint-every` steps and on Ctrl-C. A resumed run continues from the checkpoint's
//! exact step and writes the same bytes as a run never stopped, `wall_seconds` apart.

use crate::args::{output_dir, JobArgs};
use crate::checkpoint::{self, Checkpoint};
use crate::error::{CliError, Result};
use crate::lab::triaxial::{
    cycles, summarise, Controls, Cycles, DriverState, Event, Loading, Test, TriaxialConfig,
    TriaxialResult, DEFAULT_LOADING, DEFAULT_MAX_STRAIN, DEFAULT_STRAIN_RATE, MAX_CYCLES,
};
use crate::output::summary::{CompressionSummary, CycleRecord, RunFacts};
use crate::output::{atomic, csv};
use crate::run::{LabJob, Run, RunSetup};
use crate::specimen::Specimen;
use crate::state::Saved;
use dem_core::law::effects::EffectSet;
use dem_core::Real;
use serde::{Deserialize, Serialize};
use std::path::Path;
use std::time::Instant;

/// How a compression run loads and records: the rate and how the platens are driven, how
/// far it goes and how often it records a point (triaxial's, uniaxial's and sweep's flags).
#[derive(clap::Args, Debug, Clone, Serialize, Deserialize)]
pub struct LoadingArgs {
    /// Axial strain rate, 1/s (each platen moves at rate x height / 2) [default: 0.125]. A
    /// rate given here is kept fixed throughout, whatever --loading's default.
    #[arg(long, value_name = "1/S")]
    pub strain_rate: Option<f64>,
    /// How the platens are driven: `fixed` (the strain rate throughout) or `adaptive` (up to 8x
    /// the quasi-static 0.125 /s while the specimen is near equilibrium and no bond has broken,
    /// back to it once bonds begin to break; docs/triaxial.md, "Adaptive loading") [default:
    /// fixed].
    #[arg(long, value_name = "MODE")]
    pub loading: Option<Loading>,
    /// Stop at this axial strain (fraction) even before the residual stage.
    #[arg(long, default_value_t = DEFAULT_MAX_STRAIN)]
    pub max_strain: f64,
    /// Axial strain between curve points (fraction).
    #[arg(long, default_value_t = 1e-4)]
    pub output_every: f64,
}

impl LoadingArgs {
    /// The strain rate and the loading ([`resolve_loading`]); `cycles`: unload-reload cycles
    /// are asked for.
    pub fn resolve(&self, cycles: bool) -> Result<(f64, Loading)> {
        resolve_loading(self.strain_rate, self.loading, cycles)
    }
}

/// Flags of a compression test.
#[derive(clap::Args, Debug, Clone, Serialize, Deserialize)]
#[command(allow_negative_numbers = true)]
pub struct TestArgs {
    /// The loading rate and drive, the strain reached, the curve's spacing.
    #[command(flatten)]
    #[serde(flatten)]
    pub load: LoadingArgs,
    /// Particle snapshots: N frames spread over the run made, one at the peak, one at the end
    /// (VTK .vtp of the disks and bonds and of the contact forces, with a .pvd series).
    #[arg(long, value_name = "N", default_value_t = 0)]
    pub snapshots: usize,
    /// An unload-reload cycle starting at this axial strain (fraction); repeat for more, in
    /// increasing order (at most 8). The unloading modulus shows damage.
    #[arg(long = "cycle", value_name = "STRAIN")]
    pub cycle: Vec<f64>,
    /// Axial strain (fraction) each cycle's unloading backs off by.
    #[arg(long, value_name = "STRAIN", default_value_t = 1e-3)]
    pub unload_by: f64,
    /// End the run once the peak is confirmed (the curve 0.1 % of axial strain below it),
    /// about 40 % fewer steps when only the properties up to the peak are wanted; the residual
    /// stress is then the stress at the stop.
    #[arg(long)]
    pub stop_at_peak: bool,
    /// Keep the consolidated specimen's state in the output folder (state.bin: the run's
    /// checkpoint at the step consolidation ended), to start further tests from it with
    /// --from-state.
    #[arg(long)]
    pub keep_state: bool,
    /// Start from a state kept with --keep-state (DIR/state.bin) instead of consolidating:
    /// the specimen, model, seed, confining stress, precision and --dt-safety are the kept
    /// run's (flags that contradict them are refused); the loading flags are this run's.
    #[arg(long, value_name = "FILE")]
    pub from_state: Option<std::path::PathBuf>,
    /// Output folder, the model and its run, checkpoints.
    #[command(flatten)]
    #[serde(flatten)]
    pub job: JobArgs,
}

impl TestArgs {
    /// The strain rate and the loading ([`resolve_loading`]).
    pub fn loading(&self) -> Result<(f64, Loading)> {
        self.load.resolve(!self.cycle.is_empty())
    }

    /// The validated unload-reload cycles.
    pub fn cycles(&self) -> Result<Cycles> {
        let mut c = Cycles {
            unload_by: self.unload_by,
            ..Cycles::default()
        };
        if self.cycle.is_empty() {
            return Ok(c);
        }
        if self.cycle.len() > MAX_CYCLES {
            return Err(CliError::bad(
                "--cycle",
                format!("{} cycles", self.cycle.len()),
                &format!("at most {MAX_CYCLES}"),
            ));
        }
        let lowest = 3.0 * self.load.output_every;
        if !(self.unload_by >= lowest && self.unload_by <= 0.05) {
            return Err(CliError::bad(
                "--unload-by",
                self.unload_by,
                &format!(
                    "[{}, 0.05] (3 x --output-every, so each branch has points)",
                    format!("{lowest:.9}").trim_end_matches('0')
                ),
            ));
        }
        let mut last = self.unload_by;
        for &at in &self.cycle {
            if !(at > last && at < self.load.max_strain) {
                return Err(CliError::bad(
                    "--cycle",
                    at,
                    &format!(
                        "({last}, {}): above --unload-by {} and the cycle before, below --max-strain",
                        self.load.max_strain, self.unload_by
                    ),
                ));
            }
            c.at[c.count] = at;
            c.count += 1;
            last = at;
        }
        Ok(c)
    }
}

/// The strain rate and the loading of a compression run from `--strain-rate` and `--loading`:
/// a rate given is a fixed rate; otherwise the default rate with `--loading` (or its default).
/// An adaptive loading asked for beside a rate, or beside cycles (an unloading modulus needs
/// the slow rate throughout), is refused.
pub fn resolve_loading(
    strain_rate: Option<f64>,
    loading: Option<Loading>,
    cycles: bool,
) -> Result<(f64, Loading)> {
    let rate = strain_rate.unwrap_or(DEFAULT_STRAIN_RATE);
    if !(rate.is_finite() && rate > 0.0 && rate <= 1000.0) {
        return Err(CliError::bad("--strain-rate (1/s)", rate, "(0, 1000]"));
    }
    match (strain_rate, loading) {
        (Some(_), Some(Loading::Adaptive)) => Err(CliError::bad(
            "--loading",
            "adaptive",
            "fixed, or no --strain-rate (a rate given is a fixed rate; the adaptive loading chooses its own)",
        )),
        (_, Some(Loading::Adaptive)) if cycles => Err(CliError::bad(
            "--loading",
            "adaptive",
            "fixed with --cycle (an unloading modulus needs the quasi-static rate throughout)",
        )),
        (Some(_), _) => Ok((rate, Loading::Fixed)),
        (None, l) => Ok((rate, l.unwrap_or(DEFAULT_LOADING))),
    }
}

/// Flags of `dem-cli triaxial`.
#[derive(clap::Args, Debug, Clone, Serialize, Deserialize)]
#[command(allow_negative_numbers = true)]
pub struct TriaxialArgs {
    /// Confining stress, MPa.
    #[arg(long, value_name = "MPA")]
    pub confining: f64,
    /// The compression-test settings.
    #[command(flatten)]
    #[serde(flatten)]
    pub test: TestArgs,
}

/// Everything a run needs, saved in its checkpoints so that `resume` needs nothing else.
#[derive(Debug, Clone, Serialize, Deserialize)]
struct Job {
    /// `triaxial` or `uniaxial`.
    name: String,
    confining_mpa: f64,
    label: String,
    cfg: TriaxialConfig,
    controls: Controls,
    json: bool,
    /// Precision, model, specimen and checkpoints, last (the checkpoint's bytes: see
    /// [`RunSetup`]).
    setup: RunSetup,
    /// Every flag as given, JSON (summary.json's `settings`, for `dem-cli rerun`).
    settings: String,
    /// Write state.bin when consolidation ends (`--keep-state`).
    keep_state: bool,
    /// The kept state a fresh run starts from (`--from-state`).
    from_state: Option<std::path::PathBuf>,
}

/// Runs a compression test at `confining` MPa; `name` is `triaxial` or `uniaxial`.
pub fn run(name: &str, confining: f64, a: &TestArgs) -> Result<()> {
    let started = Instant::now();
    if !(confining.is_finite() && (0.0..=1000.0).contains(&confining)) {
        return Err(CliError::bad("--confining (MPa)", confining, "[0, 1000]"));
    }
    let (strain_rate, loading) = a.loading()?;
    if !(a.load.max_strain > 0.0 && a.load.max_strain <= 0.5) {
        return Err(CliError::bad("--max-strain", a.load.max_strain, "(0, 0.5]"));
    }
    if !(a.load.output_every > 0.0 && a.load.output_every <= a.load.max_strain / 10.0) {
        return Err(CliError::bad(
            "--output-every",
            a.load.output_every,
            &format!("(0, {}] (at least 10 points)", a.load.max_strain / 10.0),
        ));
    }
    if a.snapshots > 1000 {
        return Err(CliError::bad("--snapshots", a.snapshots, "0 to 1000"));
    }
    let cycles = a.cycles()?;
    a.job.setup.run.validate()?;
    a.job.control.validate()?;
    let model = a.job.setup.model.resolve()?;
    let label = if name == "uniaxial" {
        "uniaxial".to_string()
    } else {
        format!("triaxial-{confining}MPa")
    };
    let dir = output_dir(a.job.setup.output.out.as_ref(), &label)?;
    let kept = match &a.from_state {
        Some(p) => Some(kept_job(p, a, confining)?),
        None => None,
    };
    let (spec, packed) = match &kept {
        Some(k) => (
            Specimen::parse(&k.setup.specimen, "the kept state's specimen")?,
            false,
        ),
        None => a.job.setup.specimen.obtain(&model, &a.job.setup.run)?,
    };
    let mut job = Job {
        name: name.to_string(),
        confining_mpa: confining,
        label,
        cfg: TriaxialConfig {
            confining: confining * 1e6,
            strain_rate,
            max_strain: a.load.max_strain,
            output_every: a.load.output_every,
            threads: a.job.setup.run.threads,
            seed: a.job.setup.run.seed,
            snapshots: a.snapshots,
            cycles,
            loading,
        },
        controls: Controls {
            dt_safety: a.job.control.dt_safety,
            stop_at_peak: a.stop_at_peak,
            ..Controls::default()
        },
        json: a.job.setup.output.json,
        setup: RunSetup::start(&a.job.setup.kernel, &a.job.control, model, &spec, packed),
        settings: crate::output::summary::settings(a, (name == "triaxial").then_some(confining))?,
        keep_state: a.keep_state,
        from_state: a.from_state.clone(),
    };
    if let Some(k) = kept {
        // The consolidated specimen is the kept run's, and so is all that shaped it.
        job.setup.model = k.setup.model;
        job.cfg.seed = k.cfg.seed;
    }
    crate::run::execute(&dir, job, spec, None, started)
}

/// The job that kept the state at `path`, checked against this run's flags: a kept state
/// fixes the specimen, the model, the confining stress, the precision and the time step.
fn kept_job(path: &Path, a: &TestArgs, confining: f64) -> Result<Job> {
    let m = &a.job.setup.model;
    if !a.job.setup.specimen.specimen.is_empty()
        || m.material.material.is_some()
        || m.material.model.is_some()
        || !m.material.sets.is_empty()
        || !m.effects.is_empty()
    {
        return Err(CliError::Input(
            "--from-state carries the specimen and the model: drop --specimen, --material, --model, --set and --effect".into(),
        ));
    }
    let c = crate::kept_state::read(path)?;
    let origin = format!("--from-state {}", path.display());
    if !matches!(c.command.as_str(), "triaxial" | "uniaxial") {
        return Err(CliError::Input(format!(
            "{origin}: a state of a {} run; a compression test starts from a triaxial or uniaxial one",
            c.command
        )));
    }
    let k: Job = checkpoint::decode(&c.config, "configuration")?;
    let why = |was: String| format!("{was} (the kept state's; {origin})");
    if confining != k.confining_mpa {
        return Err(CliError::bad(
            "--confining (MPa)",
            confining,
            &why(format!("{}", k.confining_mpa)),
        ));
    }
    if a.job.setup.kernel.precision != k.setup.precision {
        return Err(CliError::bad(
            "--precision",
            a.job.setup.kernel.precision.name(),
            &why(k.setup.precision.name().to_string()),
        ));
    }
    if a.job.control.dt_safety != k.controls.dt_safety {
        return Err(CliError::bad(
            "--dt-safety",
            a.job.control.dt_safety,
            &why(format!("{}", k.controls.dt_safety)),
        ));
    }
    Ok(k)
}

/// Continues the run checkpointed in `dir` (called by `dem-cli resume`).
pub fn resume(dir: &Path, c: Checkpoint) -> Result<()> {
    crate::run::resume::<Job>(dir, c)
}

impl LabJob for Job {
    fn command(&self) -> &str {
        &self.name
    }
    crate::run::cfg_threads_and_setup!();

    fn drive<R: Real, E: EffectSet<R>>(run: &Run<'_, Job>, from: Option<Saved>) -> Result<()> {
        let (dir, job, spec) = (run.dir, run.job, run.spec);
        let fresh = from.is_none();
        let from = match (from, &job.from_state) {
            (None, Some(p)) => {
                let c = crate::kept_state::read(p)?;
                Some(Saved {
                    world: c.world,
                    driver: c.driver,
                })
            }
            (from, _) => from,
        };
        let mut t = match from {
            None => Test::<R, E>::new(spec, &job.setup.model, &job.cfg, job.controls)?,
            Some(s) => {
                let st: DriverState = checkpoint::decode(&s.driver, "driver state")?;
                Test::<R, E>::resume(spec, &job.setup.model, &job.cfg, job.controls, &s.world, st)?
            }
        };
        run.open(&t, fresh)?;
        let bar = crate::progress::bar(job.cfg.max_strain, "axial strain");
        let mut failed: Option<CliError> = None;
        let mut events = |e: Event| match e {
            Event::Point(e, _, q) => {
                crate::progress::update(&bar, e, &format!("q {:.3} MPa", q / 1e6))
            }
            Event::Snapshot(id, s) => {
                let stem = super::figures::candidate_stem(id);
                if let Err(e) = super::figures::snapshot(dir, &stem, &s) {
                    failed.get_or_insert(e);
                }
            }
            Event::DropSnapshot(id) => {
                if let Err(e) = super::figures::drop_candidate(dir, id) {
                    failed.get_or_insert(e);
                }
            }
        };
        let keep = job.keep_state && !dir.join(crate::kept_state::FILE).exists();
        let outcome = run.advance(
            &mut crate::kept_state::Keeping {
                inner: &mut t,
                consolidated: |t: &Test<R, E>| t.result().consolidation_steps > 0,
                state: |t: &Test<R, E>| run.checkpoint_of(t),
                dir: keep.then_some(dir),
            },
            &mut events,
        )?;
        if let Some(e) = failed {
            return Err(e);
        }
        bar.finish_and_clear();
        let wall = run.wall_seconds();
        let result = t.result();
        let summary = summary(job, spec, &result, wall, &outcome);
        write_outputs(
            dir,
            &job.label,
            &job.name,
            job.confining_mpa,
            &result,
            &summary,
            None,
        )?;
        let end = t.end_snapshot();
        let what = format!("{}, {} MPa", job.name, job.confining_mpa);
        super::figures::cracks(dir, &what, t.peak_snapshot(), &end)?;
        // Interrupted, the candidates stay for the resumed run to choose from.
        if job.cfg.snapshots > 0 && t.done() && outcome.is_ok() {
            let frames = t.frames();
            super::figures::finish_frames(dir, &frames, t.kept_frames(), t.peak_snapshot(), &end)?;
        }
        checkpoint::finish(dir, &outcome)?;
        outcome?;
        let end_strain = result.curve.last().map_or(0.0, |p| p.axial_strain);
        print_summary(dir, job, &summary, end_strain)
    }
}

fn summary(
    job: &Job,
    spec: &Specimen,
    result: &TriaxialResult,
    wall_seconds: f64,
    outcome: &Result<()>,
) -> CompressionSummary {
    let s = summarise(&result.curve);
    let facts = RunFacts {
        particles: result.particles,
        bonds: result.bonds,
        steps: result.steps,
        dt: result.dt,
        stop_reason: result.stop_reason,
        outcome,
        wall_seconds,
        settings: &job.settings,
    };
    CompressionSummary {
        test: job.name.clone(),
        confining_mpa: job.confining_mpa,
        peak_deviatoric_mpa: s.peak_q / 1e6,
        axial_strain_at_peak: s.strain_at_peak,
        peak_reached: crate::lab::peak::curve_reached(&result.curve),
        youngs_modulus_mpa: s.youngs_modulus / 1e6,
        poisson_ratio: s.poisson_ratio,
        residual_deviatoric_mpa: s.residual_q / 1e6,
        strain_rate_per_s: job.cfg.strain_rate,
        loading: (job.cfg.loading == Loading::Adaptive && job.cfg.cycles.count == 0)
            .then_some(Loading::Adaptive.name()),
        cycles: cycles(&result.curve)
            .iter()
            .map(|c| CycleRecord {
                start_axial_strain: c.start_axial_strain,
                start_deviatoric_mpa: c.start_q / 1e6,
                end_axial_strain: c.end_axial_strain,
                end_deviatoric_mpa: c.end_q / 1e6,
                unloading_modulus_mpa: c.unloading_modulus / 1e6,
                return_deviatoric_mpa: c.return_q / 1e6,
            })
            .collect(),
        run: job.setup.record(facts, spec, job.cfg.threads, job.cfg.seed),
    }
}

/// Prints the run's summary; `end_strain` is the axial strain of the curve's last point.
fn print_summary(
    dir: &Path,
    job: &Job,
    summary: &CompressionSummary,
    end_strain: f64,
) -> Result<()> {
    let json = crate::output::atomic::pretty_json(summary)?;
    let (name, confining) = (&job.name, job.confining_mpa);
    if job.json {
        println!("{json}");
    } else {
        let effects = job.setup.model.effects_label();
        if !effects.is_empty() {
            println!("effects on: {effects}");
        }
        if summary.peak_reached {
            println!(
                "{name} at {confining} MPa confining: peak q {:.3} MPa at axial strain {:.4}; E {:.0} MPa, nu {:.3}; residual q {:.3} MPa",
                summary.peak_deviatoric_mpa, summary.axial_strain_at_peak, summary.youngs_modulus_mpa, summary.poisson_ratio, summary.residual_deviatoric_mpa
            );
        } else {
            println!(
                "{name} at {confining} MPa confining: no peak reached by axial strain {end_strain:.4}; largest q {:.3} MPa at axial strain {:.4}; E {:.0} MPa, nu {:.3} (at 50 % of the largest q)",
                summary.peak_deviatoric_mpa, summary.axial_strain_at_peak, summary.youngs_modulus_mpa, summary.poisson_ratio
            );
        }
        for (k, c) in summary.cycles.iter().enumerate() {
            println!(
                "cycle {}: unloaded at axial strain {:.4} (q {:.3} MPa) to {:.4} (q {:.3} MPa): unloading modulus {:.0} MPa; back at q {:.3} MPa",
                k + 1,
                c.start_axial_strain,
                c.start_deviatoric_mpa,
                c.end_axial_strain,
                c.end_deviatoric_mpa,
                c.unloading_modulus_mpa,
                c.return_deviatoric_mpa
            );
        }
        println!(
            "{} disks, {} bonds, {} steps, {:.1} s on {} thread(s), {}; stopped: {}",
            summary.run.particles,
            summary.run.bonds,
            summary.run.steps,
            summary.run.wall_seconds,
            summary.run.threads,
            summary.run.precision,
            summary.run.stop_reason
        );
        println!(
            "wrote {}/{{curve.csv, summary.json, plot.svg, cracks-peak.svg, cracks-end.svg}}",
            dir.display()
        );
        if job.keep_state {
            println!(
                "kept the consolidated specimen: {}/{} (start a test from it with --from-state)",
                dir.display(),
                crate::kept_state::FILE
            );
        }
    }
    Ok(())
}

fn write_outputs(
    dir: &Path,
    label: &str,
    kind: &str,
    confining: f64,
    r: &TriaxialResult,
    summary: &CompressionSummary,
    packed: Option<&Specimen>,
) -> Result<()> {
    if let Some(spec) = packed {
        atomic::write(&dir.join("specimen.txt"), spec.to_text().as_bytes())?;
    }
    atomic::write(
        &dir.join("curve.csv"),
        csv::triaxial_curve(label, kind, confining, &r.curve).as_bytes(),
    )?;
    atomic::write_json(&dir.join("summary.json"), summary)?;
    super::figures::triaxial(dir, kind, confining, r, summary)?;
    Ok(())
}
