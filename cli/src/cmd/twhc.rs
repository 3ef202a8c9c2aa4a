//! `dem-cli twhc`: the thick-walled hollow cylinder test (an annulus under a rising external
//! pressure, borehole free) and its plate-with-a-hole variant (`--geometry plate`, the biaxial
//! test of a rectangle with a central hole); flags, the checkpointed run, and the outputs
//! (`curve.csv`, `summary.json`, `plot.svg`, `damage.svg`, `broken_bonds.csv`).

use crate::args::{output_dir, JobArgs};
use crate::checkpoint::{self, Checkpoint};
use crate::error::{CliError, Result};
use crate::lab::triaxial::{Controls, TriaxialConfig, DEFAULT_MAX_STRAIN, DEFAULT_STRAIN_RATE};
use crate::lab::twhc::{
    self, mean_diameter, Annulus, AnnulusState, Plate, PlateState, TwhcConfig, TwhcResult,
    DEFAULT_OUTPUT_EVERY, DEFAULT_PRESSURE_RATE, MIN_HOLE_DIAMETERS,
};
use crate::model::Model;
use crate::output::summary::{RunFacts, RunRecord};
use crate::output::{atomic, csv, plot};
use crate::run::{LabJob, Run, RunSetup};
use crate::specimen::{Shape, Specimen};
use crate::state::{Checkpointed, Saved, Stepper};
use dem_core::law::effects::EffectSet;
use dem_core::Real;
use serde::{Deserialize, Serialize};
use std::path::Path;
use std::time::Instant;

/// Default confining stress of the plate, MPa: at 1 MPa shear bands through the whole plate
/// hide the breakouts of the coarse specimens.
pub const DEFAULT_PLATE_CONFINING: f64 = 3.0;

/// The specimen's geometry.
#[derive(Debug, Clone, Copy, PartialEq, Eq, clap::ValueEnum, Serialize, Deserialize)]
#[serde(rename_all = "lowercase")]
pub enum Geometry {
    /// The TWHC cross-section: an annulus, external pressure on a flexible membrane.
    Annulus,
    /// A rectangle with a central hole in the biaxial frame (servo side walls, platens).
    Plate,
}

/// `--outer`'s default, mm: the paper's TWHC specimen.
const DEFAULT_OUTER: f64 = 63.5;
/// `--borehole`'s default, mm.
const DEFAULT_BOREHOLE: f64 = 15.0;
/// `--pressure-max`'s default, MPa.
const DEFAULT_PRESSURE_MAX: f64 = 50.0;

/// Flags of `dem-cli twhc`.
#[derive(clap::Args, Debug, Clone, Serialize, Deserialize)]
#[command(allow_negative_numbers = true)]
pub struct TwhcArgs {
    /// annulus (the TWHC cross-section) or plate (a rectangle with a central hole).
    #[arg(long, value_enum, default_value = "annulus")]
    pub geometry: Geometry,
    /// Outer diameter of the annulus, mm.
    #[arg(long, value_name = "MM", default_value_t = DEFAULT_OUTER)]
    pub outer: f64,
    /// Borehole diameter, mm.
    #[arg(long, value_name = "MM", default_value_t = DEFAULT_BOREHOLE)]
    pub borehole: f64,
    /// Rate of the external pressure, MPa/s (annulus).
    #[arg(long, value_name = "MPA/S", default_value_t = DEFAULT_PRESSURE_RATE)]
    pub pressure_rate: f64,
    /// Largest external pressure, MPa (annulus): the ramp stops here if the hole has not
    /// failed before.
    #[arg(long, value_name = "MPA", default_value_t = DEFAULT_PRESSURE_MAX)]
    pub pressure_max: f64,
    /// Ramp to this pressure, MPa, and hold it for --hold-time (annulus).
    #[arg(long, value_name = "MPA")]
    pub hold: Option<f64>,
    /// How long a --hold lasts, s of simulated time.
    #[arg(long, value_name = "S", default_value_t = 0.2)]
    pub hold_time: f64,
    /// Pressure between curve points, MPa (annulus; during a hold, the same time).
    #[arg(long, value_name = "MPA", default_value_t = DEFAULT_OUTPUT_EVERY)]
    pub output_every: f64,
    /// Confining stress sigma3 of the plate's servo side walls, MPa (plate; default 3).
    #[arg(long, value_name = "MPA")]
    pub confining: Option<f64>,
    /// Axial strain rate of the plate's platens, 1/s (plate).
    #[arg(long, value_name = "1/S")]
    pub strain_rate: Option<f64>,
    /// Largest axial strain of the plate (fraction).
    #[arg(long)]
    pub max_strain: Option<f64>,
    /// Output folder, the model and its run, checkpoints.
    #[command(flatten)]
    #[serde(flatten)]
    pub job: JobArgs,
    /// The flags typed on the command line (clap's ids, the field names), which the parser's
    /// caller fills ([`crate::app::run_args`]): a flag of the other geometry is refused when
    /// typed, even at its default value. Empty when the flags come from a record (`rerun`),
    /// whose run was checked when it was typed.
    #[arg(skip)]
    #[serde(skip)]
    pub typed: Vec<String>,
}

impl TwhcArgs {
    /// Whether the flag with clap id `id` was typed.
    fn typed(&self, id: &str) -> bool {
        self.typed.iter().any(|t| t == id)
    }
}

/// `summary.json`.
#[derive(Serialize)]
pub struct Summary {
    /// `twhc`.
    pub test: String,
    /// `annulus` or `plate`.
    pub geometry: Geometry,
    /// Nominal outer diameter (annulus) or the plate's width, mm.
    pub outer_mm: f64,
    /// Nominal borehole diameter, mm.
    pub borehole_mm: f64,
    /// Measured hole radius (mean distance of the lining's inner edges from its centre), mm.
    pub hole_radius_mm: f64,
    /// Mean distance of the gauge's disk centres from the hole's centre, mm.
    pub lining_radius_mm: f64,
    /// Radius the membrane's pressure acts at (annulus; 0 for the plate), mm.
    pub outer_radius_mm: f64,
    /// The plate's confining stress, MPa (0 for the annulus).
    pub confining_mpa: f64,
    /// The loading rate: the annulus's pressure rate, MPa/s, or the plate's strain rate, 1/s.
    pub loading_rate: f64,
    /// Whether the onset criterion found a failure.
    pub failed: bool,
    /// Pressure (plate: sigma1) at the onset of borehole failure, MPa.
    #[serde(skip_serializing_if = "Option::is_none")]
    pub failure_pressure_mpa: Option<f64>,
    /// Mean convergence at the onset, mm.
    #[serde(skip_serializing_if = "Option::is_none")]
    pub convergence_at_failure_mm: Option<f64>,
    /// Pressure at the end of the elastic range (0.5 % of the bonds broken), MPa.
    #[serde(skip_serializing_if = "Option::is_none")]
    pub elastic_end_pressure_mpa: Option<f64>,
    /// Slope of the elastic line, mm of convergence per MPa (0 if no elastic range was found).
    pub elastic_convergence_mm_per_mpa: f64,
    /// Axis of the breakout, degrees from the x axis in [0, 180).
    #[serde(skip_serializing_if = "Option::is_none")]
    pub breakout_angle_deg: Option<f64>,
    /// Depth of the damaged zone beyond the hole's wall along that axis, mm.
    #[serde(skip_serializing_if = "Option::is_none")]
    pub breakout_depth_mm: Option<f64>,
    /// Bonds broken in tension and in shear at the end.
    pub broken_tension: usize,
    /// See `broken_tension`.
    pub broken_shear: usize,
    /// Peak pressure (plate: peak sigma1) of the run, MPa.
    pub peak_pressure_mpa: f64,
    /// The run's bookkeeping and model.
    #[serde(flatten)]
    pub run: RunRecord,
}

/// Everything a run needs, saved in its checkpoints so that `resume` needs nothing else.
#[derive(Debug, Clone, Serialize, Deserialize)]
struct Job {
    geometry: Geometry,
    label: String,
    outer_mm: f64,
    borehole_mm: f64,
    cfg: TwhcConfig,
    plate: Option<(TriaxialConfig, Controls)>,
    json: bool,
    /// Precision, model, specimen and checkpoints, last (the checkpoint's bytes: see
    /// [`RunSetup`]).
    setup: RunSetup,
    /// Every flag as given, JSON (summary.json's `settings`, for `dem-cli rerun`).
    settings: String,
}

fn in_range(flag: &str, v: f64, lo_open: f64, hi: f64) -> Result<()> {
    if v.is_finite() && v > lo_open && v <= hi {
        Ok(())
    } else {
        Err(CliError::bad(flag, v, &format!("({lo_open}, {hi}]")))
    }
}

/// Checks the hole against the disks: below a few disk diameters there is no wall to watch.
fn check_hole(borehole: f64, rmin: f64, rratio: f64) -> Result<()> {
    let d = mean_diameter(rmin, rratio);
    if borehole < MIN_HOLE_DIAMETERS * d {
        return Err(CliError::bad(
            "--borehole (mm)",
            borehole,
            &format!(
                "at least {MIN_HOLE_DIAMETERS} mean disk diameters, {:.3} mm at rmin {rmin} mm and rratio {rratio} (refine --rmin or widen the hole)",
                MIN_HOLE_DIAMETERS * d
            ),
        ));
    }
    Ok(())
}

/// Validates the flags (every one before any work) and builds the job.
fn validate(a: &TwhcArgs) -> Result<()> {
    in_range("--outer (mm)", a.outer, 0.0, 1e4)?;
    in_range("--borehole (mm)", a.borehole, 0.0, 1e4)?;
    in_range("--pressure-rate (MPa/s)", a.pressure_rate, 0.0, 1e4)?;
    in_range("--pressure-max (MPa)", a.pressure_max, 0.0, 1000.0)?;
    in_range("--hold-time (s)", a.hold_time, 0.0, 100.0)?;
    in_range(
        "--output-every (MPa)",
        a.output_every,
        0.0,
        a.pressure_max / 10.0,
    )
    .map_err(|_| {
        CliError::bad(
            "--output-every (MPa)",
            a.output_every,
            &format!(
                "(0, {}] (at least 10 points up to --pressure-max)",
                a.pressure_max / 10.0
            ),
        )
    })?;
    if let Some(h) = a.hold {
        if !(h.is_finite() && h > 0.0 && h <= a.pressure_max) {
            return Err(CliError::bad(
                "--hold (MPa)",
                h,
                &format!("(0, --pressure-max = {}]", a.pressure_max),
            ));
        }
    }
    match a.geometry {
        Geometry::Annulus => {
            if a.borehole >= a.outer {
                return Err(CliError::bad(
                    "--borehole (mm)",
                    a.borehole,
                    &format!("below --outer (mm) = {}", a.outer),
                ));
            }
            for (flag, given) in [
                ("--confining", a.confining.is_some()),
                ("--strain-rate", a.strain_rate.is_some()),
                ("--max-strain", a.max_strain.is_some()),
            ] {
                if given {
                    return Err(CliError::Input(format!(
                        "{flag} applies to --geometry plate only: the annulus is loaded by its external pressure (--pressure-rate, --pressure-max, --hold)"
                    )));
                }
            }
            // The annulus is cut from a block packed --outer wide, so a block size given is
            // not used: refused, not ignored.
            for (flag, id) in [("--width", "width"), ("--height", "height")] {
                if a.typed(id) {
                    return Err(CliError::Input(format!(
                        "{flag} applies to --geometry plate only: the annulus is cut from a block packed --outer = {} mm wide and high",
                        a.outer
                    )));
                }
            }
        }
        Geometry::Plate => {
            let side = a
                .job
                .setup
                .specimen
                .packing
                .width
                .min(a.job.setup.specimen.packing.height);
            if a.borehole >= side {
                return Err(CliError::bad(
                    "--borehole (mm)",
                    a.borehole,
                    &format!("below the plate's smaller side (--width, --height) = {side} mm"),
                ));
            }
            for (flag, given) in [
                ("--hold", a.hold.is_some()),
                ("--outer", a.typed("outer")),
                ("--pressure-rate", a.typed("pressure_rate")),
                ("--pressure-max", a.typed("pressure_max")),
            ] {
                if given {
                    return Err(CliError::Input(format!(
                        "{flag} applies to the annulus only: the plate is loaded by its platens (--strain-rate) and is --width x --height"
                    )));
                }
            }
            let c = a.confining.unwrap_or(DEFAULT_PLATE_CONFINING);
            if !(c.is_finite() && (0.0..=1000.0).contains(&c)) {
                return Err(CliError::bad("--confining (MPa)", c, "[0, 1000]"));
            }
            let rate = a.strain_rate.unwrap_or(DEFAULT_STRAIN_RATE);
            in_range("--strain-rate (1/s)", rate, 0.0, 1000.0)?;
            let max = a.max_strain.unwrap_or(DEFAULT_MAX_STRAIN);
            in_range("--max-strain", max, 0.0, 0.5)?;
        }
    }
    a.job.setup.run.validate()?;
    a.job.control.validate()
}

/// The specimen of the test: the given file (a block is cut, an annulus used as it is) or a
/// packed block, cut.
fn specimen(a: &TwhcArgs, model: &Model) -> Result<(Specimen, bool)> {
    if a.job.setup.specimen.specimen.is_empty() {
        check_hole(
            a.borehole,
            a.job.setup.specimen.packing.rmin,
            a.job.setup.specimen.packing.rratio,
        )?;
    }
    let mut block_args = a.job.setup.specimen.clone();
    if a.geometry == Geometry::Annulus {
        block_args.packing.width = a.outer;
        block_args.packing.height = a.outer;
    }
    let (block, packed) = block_args.obtain(model, &a.job.setup.run)?;
    let spec = match (a.geometry, block.shape) {
        (Geometry::Annulus, Shape::Annulus { .. }) => {
            // An annulus file has its own diameters (outer_mm, inner_mm): flags that would
            // set others are refused, not ignored.
            for (flag, given) in [
                ("--outer", a.typed("outer")),
                ("--borehole", a.typed("borehole")),
            ] {
                if given {
                    return Err(CliError::Input(format!(
                        "{flag} does not apply to an annulus --specimen file: its diameters are the file's own (outer_mm, inner_mm)"
                    )));
                }
            }
            block
        }
        (Geometry::Annulus, Shape::Rectangle { .. }) => {
            twhc::annulus_from_block(&block, a.outer, a.borehole)?
        }
        (Geometry::Plate, _) => twhc::plate_from_block(&block, a.borehole)?,
    };
    check_hole(hole_of(a, &spec), spec.rmin, spec.rratio)?;
    Ok((spec, packed))
}

/// The borehole diameter of the run, mm: an annulus file's own, else the flag's.
fn hole_of(a: &TwhcArgs, spec: &Specimen) -> f64 {
    match spec.shape {
        Shape::Annulus { inner, .. } => inner,
        Shape::Rectangle { .. } => a.borehole,
    }
}

/// Runs `dem-cli twhc`.
pub fn run(a: &TwhcArgs) -> Result<()> {
    let started = Instant::now();
    validate(a)?;
    let model = a.job.setup.model.resolve()?;
    let label = match a.geometry {
        Geometry::Annulus => "twhc".to_string(),
        Geometry::Plate => format!(
            "twhc-plate-{}MPa",
            a.confining.unwrap_or(DEFAULT_PLATE_CONFINING)
        ),
    };
    let dir = output_dir(a.job.setup.output.out.as_ref(), &label)?;
    let (spec, packed) = specimen(a, &model)?;
    let borehole = hole_of(a, &spec);
    let outer = match spec.shape {
        Shape::Annulus { outer, .. } => outer,
        Shape::Rectangle { width, .. } => width,
    };
    let cfg = TwhcConfig {
        pressure_rate: a.pressure_rate * 1e6,
        pressure_max: a.pressure_max * 1e6,
        hold: a.hold.map(|h| h * 1e6),
        hold_time: a.hold_time,
        output_every: a.output_every * 1e6,
        borehole: borehole * 1e-3,
        threads: a.job.setup.run.threads,
        seed: a.job.setup.run.seed,
        dt_safety: a.job.control.dt_safety,
    };
    let plate = (a.geometry == Geometry::Plate).then(|| {
        (
            TriaxialConfig {
                confining: a.confining.unwrap_or(DEFAULT_PLATE_CONFINING) * 1e6,
                strain_rate: a.strain_rate.unwrap_or(DEFAULT_STRAIN_RATE),
                max_strain: a.max_strain.unwrap_or(DEFAULT_MAX_STRAIN),
                output_every: 1e-4,
                threads: a.job.setup.run.threads,
                seed: a.job.setup.run.seed,
                snapshots: 0,
                cycles: Default::default(),
                loading: Default::default(),
            },
            Controls {
                dt_safety: a.job.control.dt_safety,
                ..Controls::default()
            },
        )
    });
    let job = Job {
        geometry: a.geometry,
        label,
        outer_mm: outer,
        borehole_mm: borehole,
        cfg,
        plate,
        json: a.job.setup.output.json,
        setup: RunSetup::start(&a.job.setup.kernel, &a.job.control, model, &spec, packed),
        settings: crate::output::summary::settings(a, None)?,
    };
    crate::run::execute(&dir, job, spec, None, started)
}

/// Continues the run checkpointed in `dir` (called by `dem-cli resume`).
pub fn resume(dir: &Path, c: Checkpoint) -> Result<()> {
    crate::run::resume::<Job>(dir, c)
}

/// Either geometry's test in progress.
enum HoleTest<R: Real, E: EffectSet<R>> {
    Annulus(Box<Annulus<R, E>>),
    Plate(Box<Plate<R, E>>),
}

impl<R: Real, E: EffectSet<R>> HoleTest<R, E> {
    fn build(job: &Job, spec: &Specimen, from: Option<Saved>) -> Result<Self> {
        let m = &job.setup.model;
        Ok(match (&job.plate, from) {
            (None, None) => HoleTest::Annulus(Box::new(Annulus::new(spec, m, &job.cfg)?)),
            (None, Some(s)) => {
                let st: AnnulusState = checkpoint::decode(&s.driver, "driver state")?;
                HoleTest::Annulus(Box::new(Annulus::resume(spec, m, &job.cfg, &s.world, st)?))
            }
            (Some((tc, ctl)), None) => {
                HoleTest::Plate(Box::new(Plate::new(spec, m, tc, *ctl, job.cfg.borehole)?))
            }
            (Some((tc, ctl)), Some(s)) => {
                let st: PlateState = checkpoint::decode(&s.driver, "driver state")?;
                HoleTest::Plate(Box::new(Plate::resume(spec, m, tc, *ctl, &s.world, st)?))
            }
        })
    }

    fn result(&self) -> TwhcResult {
        match self {
            HoleTest::Annulus(t) => t.result(),
            HoleTest::Plate(t) => t.result(),
        }
    }
}

impl<R: Real, E: EffectSet<R>> Checkpointed for HoleTest<R, E> {
    fn world_bytes(&self) -> Result<Vec<u8>> {
        match self {
            HoleTest::Annulus(t) => t.world_bytes(),
            HoleTest::Plate(t) => t.world_bytes(),
        }
    }
    fn driver_bytes(&self) -> Result<Vec<u8>> {
        match self {
            HoleTest::Annulus(t) => t.driver_bytes(),
            HoleTest::Plate(t) => t.driver_bytes(),
        }
    }
}

impl<R: Real, E: EffectSet<R>> Stepper for HoleTest<R, E> {
    /// A curve point: (pressure or sigma1, convergence), SI.
    type Event = (f64, f64);
    fn done(&self) -> bool {
        match self {
            HoleTest::Annulus(t) => t.done(),
            HoleTest::Plate(t) => t.done(),
        }
    }
    fn steps(&self) -> u64 {
        match self {
            HoleTest::Annulus(t) => t.steps(),
            HoleTest::Plate(t) => t.steps(),
        }
    }
    fn tick(&mut self, events: &mut impl FnMut((f64, f64))) -> Result<()> {
        let mut point = |p: f64, c: f64| events((p, c));
        match self {
            HoleTest::Annulus(t) => t.tick(&mut point),
            HoleTest::Plate(t) => t.tick(&mut point),
        }
    }
}

impl LabJob for Job {
    fn command(&self) -> &str {
        "twhc"
    }
    crate::run::cfg_threads_and_setup!();

    fn drive<R: Real, E: EffectSet<R>>(run: &Run<'_, Job>, from: Option<Saved>) -> Result<()> {
        let (dir, job, spec) = (run.dir, run.job, run.spec);
        let fresh = from.is_none();
        let mut t = HoleTest::<R, E>::build(job, spec, from)?;
        run.open(&t, fresh)?;
        let (max, what) = match &job.plate {
            None => (job.cfg.hold.unwrap_or(job.cfg.pressure_max) / 1e6, "MPa"),
            Some(_) => (job.cfg.pressure_max / 1e6, "MPa sigma1"),
        };
        let bar = crate::progress::bar(max, what);
        let mut point = |(p, c): (f64, f64)| {
            crate::progress::update(&bar, p / 1e6, &format!("convergence {:.4} mm", c * 1e3))
        };
        let outcome = run.advance(&mut t, &mut point)?;
        bar.finish_and_clear();
        let wall = run.wall_seconds();
        let result = t.result();
        let summary = summary(job, spec, &result, wall, &outcome);
        write_outputs(dir, job, &result, &summary)?;
        checkpoint::finish(dir, &outcome)?;
        outcome?;
        print_summary(dir, job, &summary)
    }
}

fn summary(
    job: &Job,
    spec: &Specimen,
    r: &TwhcResult,
    wall_seconds: f64,
    outcome: &Result<()>,
) -> Summary {
    let failure = r.onset.failure.map(|k| r.curve[k]);
    let last = r.curve.last();
    let (confining, rate) = match &job.plate {
        Some((tc, _)) => (tc.confining / 1e6, tc.strain_rate),
        None => (0.0, job.cfg.pressure_rate / 1e6),
    };
    let facts = RunFacts {
        particles: r.particles,
        bonds: r.bonds,
        steps: r.steps,
        dt: r.dt,
        stop_reason: r.stop_reason,
        outcome,
        wall_seconds,
        settings: &job.settings,
    };
    Summary {
        test: "twhc".into(),
        geometry: job.geometry,
        outer_mm: job.outer_mm,
        borehole_mm: job.borehole_mm,
        hole_radius_mm: r.hole_radius * 1e3,
        lining_radius_mm: r.lining_radius * 1e3,
        outer_radius_mm: r.outer_radius * 1e3,
        confining_mpa: confining,
        loading_rate: rate,
        failed: failure.is_some(),
        failure_pressure_mpa: failure.map(|p| p.pressure / 1e6),
        convergence_at_failure_mm: failure.map(|p| p.convergence * 1e3),
        elastic_end_pressure_mpa: r.onset.elastic_end.map(|k| r.curve[k].pressure / 1e6),
        elastic_convergence_mm_per_mpa: r.onset.slope * 1e3 * 1e6,
        breakout_angle_deg: r.breakout.map(|b| b.angle_deg),
        breakout_depth_mm: r.breakout.map(|b| b.depth * 1e3),
        broken_tension: last.map_or(0, |p| p.broken_tension),
        broken_shear: last.map_or(0, |p| p.broken_shear),
        peak_pressure_mpa: r.curve.iter().map(|p| p.pressure).fold(0.0, f64::max) / 1e6,
        run: job.setup.record(facts, spec, job.cfg.threads, job.cfg.seed),
    }
}

fn write_outputs(dir: &Path, job: &Job, r: &TwhcResult, s: &Summary) -> Result<()> {
    atomic::write(
        &dir.join("curve.csv"),
        csv::twhc_curve(&job.label, &r.curve).as_bytes(),
    )?;
    atomic::write(
        &dir.join("broken_bonds.csv"),
        csv::broken_bonds(&r.breaks).as_bytes(),
    )?;
    atomic::write_json(&dir.join("summary.json"), s)?;
    atomic::write(&dir.join("plot.svg"), plot_svg(job, r, s).as_bytes())?;
    let title = match s.breakout_angle_deg {
        Some(b) => format!("{}: broken bonds; breakout axis {b:.0} deg", job.label),
        None => format!("{}: broken bonds", job.label),
    };
    super::figures::damage(dir, &r.last, &title)
}

/// Convergence against pressure: the mean, the four directions and the elastic line.
fn plot_svg(job: &Job, r: &TwhcResult, s: &Summary) -> String {
    // A curve of thousands of points draws no better than one of 400: thin it for the file size.
    let stride = (r.curve.len() / 400).max(1);
    let pick = |f: &dyn Fn(&twhc::TwhcPoint) -> f64| -> Vec<(f64, f64)> {
        r.curve
            .iter()
            .step_by(stride)
            .map(|p| (p.pressure / 1e6, f(p) * 1e3))
            .collect()
    };
    let mean = pick(&|p| p.convergence);
    let dirs: Vec<Vec<(f64, f64)>> = (0..4).map(|k| pick(&|p| p.directions[k])).collect();
    let pmax = s.peak_pressure_mpa;
    let elastic: Vec<(f64, f64)> = if r.onset.slope > 0.0 {
        let c = r.onset.intercept * 1e3;
        let k = s.elastic_convergence_mm_per_mpa;
        vec![(0.0, c), (pmax, c + k * pmax)]
    } else {
        Vec::new()
    };
    let labels = [
        "convergence at 0 deg (mm)",
        "convergence at 45 deg (mm)",
        "convergence at 90 deg (mm)",
        "convergence at 135 deg (mm)",
    ];
    let mut series = vec![plot::Series {
        label: "mean convergence (mm)",
        points: &mean,
        axis: plot::Axis::Left,
        dashed: false,
    }];
    for (k, d) in dirs.iter().enumerate() {
        series.push(plot::Series {
            label: labels[k],
            points: d,
            axis: plot::Axis::Left,
            dashed: true,
        });
    }
    if !elastic.is_empty() {
        series.push(plot::Series {
            label: "elastic line",
            points: &elastic,
            axis: plot::Axis::Left,
            dashed: true,
        });
    }
    let bands: Vec<plot::Band> = s
        .failure_pressure_mpa
        .map(|pf| plot::Band {
            x0: pf,
            x1: pmax.max(pf),
            label: "failed",
        })
        .into_iter()
        .collect();
    let title = match s.failure_pressure_mpa {
        Some(pf) => format!(
            "{}: failure at {pf:.2} MPa, elastic {:.4} mm/MPa",
            job.label, s.elastic_convergence_mm_per_mpa
        ),
        None => format!("{}: no failure detected", job.label),
    };
    let x_label = match job.geometry {
        Geometry::Annulus => "external pressure (MPa)",
        Geometry::Plate => "axial stress sigma1 (MPa)",
    };
    plot::svg(&plot::Chart {
        title: &title,
        x_label,
        y_left: "borehole convergence (mm)",
        y_right: None,
        series: &series,
        bands: &bands,
    })
}

fn print_summary(dir: &Path, job: &Job, s: &Summary) -> Result<()> {
    if job.json {
        let json = crate::output::atomic::pretty_json(s)?;
        println!("{json}");
        return Ok(());
    }
    match s.failure_pressure_mpa {
        Some(pf) => println!(
            "{}: borehole failure at {pf:.3} MPa, convergence {:.4} mm; elastic {:.5} mm/MPa; breakout at {:.0} deg, {:.2} mm deep",
            job.label,
            s.convergence_at_failure_mm.unwrap_or(0.0),
            s.elastic_convergence_mm_per_mpa,
            s.breakout_angle_deg.unwrap_or(0.0),
            s.breakout_depth_mm.unwrap_or(0.0)
        ),
        None => println!(
            "{}: no borehole failure up to {:.3} MPa; elastic {:.5} mm/MPa",
            job.label, s.peak_pressure_mpa, s.elastic_convergence_mm_per_mpa
        ),
    }
    println!(
        "{} disks, {} bonds, {} steps, {:.1} s on {} thread(s), {}; stopped: {}",
        s.run.particles,
        s.run.bonds,
        s.run.steps,
        s.run.wall_seconds,
        s.run.threads,
        s.run.precision,
        s.run.stop_reason
    );
    println!(
        "wrote {}/{{curve.csv, summary.json, plot.svg, damage.svg, broken_bonds.csv}}",
        dir.display()
    );
    Ok(())
}
