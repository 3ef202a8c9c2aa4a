//! The annulus test: the TWHC driver, its configuration, state, stop rule and result, and a
//! quiet run of it for the comparisons.

use super::analysis::breakout;
use super::analysis::onset;
use super::analysis::Breakout;
use super::analysis::Onset;
use super::gauge::Break;
use super::gauge::Observer;
use super::gauge::TwhcPoint;
use super::membrane::Membrane;
use super::BREAK_SCAN;
use super::POST_FAILURE;
use crate::error::{CliError, Result};
use crate::lab::triaxial::{self};
use crate::lab::{
    build_world, set_time_step_with, LabWorld, Precision, CHECK_EVERY, CONTACTS_PER_DISK,
};
use crate::model::Model;
use crate::specimen::{Shape, Specimen};
use dem_core::law::effects::{Effect, EffectSet};
use dem_core::measure;
use dem_core::prelude::*;
use serde::{Deserialize, Serialize};

/// Settings of one TWHC test on the annulus (SI).
#[derive(Debug, Clone, Copy, PartialEq, Serialize, Deserialize)]
pub struct TwhcConfig {
    /// Rate of the external pressure, Pa/s.
    pub pressure_rate: f64,
    /// Largest external pressure, Pa.
    pub pressure_max: f64,
    /// Pressure to ramp to and hold, Pa (none: ramp to failure or the maximum).
    pub hold: Option<f64>,
    /// How long the hold lasts, s.
    pub hold_time: f64,
    /// Pressure between curve points, Pa (during a hold, the same time between points).
    pub output_every: f64,
    /// Nominal borehole diameter, m.
    pub borehole: f64,
    /// Threads.
    pub threads: usize,
    /// Seed of per-bond draws.
    pub seed: u64,
    /// Time step as a fraction of the critical one.
    pub dt_safety: f64,
}

/// Which stop rule ended the run.
#[derive(Debug, Clone, Copy, PartialEq, Eq, Serialize, Deserialize)]
pub enum Stop {
    /// `--pressure-max` reached.
    PressureMax,
    /// The pressure reached 1.2 x the failure pressure.
    PastFailure,
    /// The hold ended.
    HoldEnd,
}

impl Stop {
    /// The text `summary.json` records.
    pub fn text(self) -> &'static str {
        match self {
            Stop::PressureMax => "reached --pressure-max",
            Stop::PastFailure => "the pressure reached 1.2 x the failure pressure",
            Stop::HoldEnd => "the hold ended (--hold-time)",
        }
    }
}

#[derive(Debug, Clone, PartialEq, Serialize, Deserialize)]
enum Phase {
    Ramping,
    Holding { since: f64 },
    Done(Stop),
    Unstable(String),
}

/// The annulus driver's own state: with the world's, everything that decides the future.
#[derive(Debug, Clone, Serialize, Deserialize)]
pub struct AnnulusState {
    phase: Phase,
    membrane: Membrane,
    observer: Observer,
    /// Outer radius where the pressure acts, m.
    outer_radius: f64,
    since: u64,
    failure: Option<usize>,
    energy0: f64,
    work: f64,
    checked_step: u64,
}

/// One TWHC test on the annulus in progress.
pub struct Annulus<R: Real, E: Effect<R> = ()> {
    w: LabWorld<R, E>,
    cfg: TwhcConfig,
    // The time step and the disk count are read from the world (`dt()`, `w.disks()`), not
    // kept as copies.
    steps_per_point: u64,
    st: AnnulusState,
}

fn annulus_shape(spec: &Specimen) -> Result<()> {
    match spec.shape {
        Shape::Annulus { .. } => Ok(()),
        Shape::Rectangle { .. } => Err(CliError::Input(
            "the annulus test needs an annulus specimen".into(),
        )),
    }
}

/// A lab world rebuilt from a checkpoint's world bytes for `spec`, with `walls` walls.
fn restored_world<R: Real, E: EffectSet<R>>(
    spec: &Specimen,
    model: &Model,
    threads: usize,
    world: &[u8],
    walls: usize,
) -> Result<LabWorld<R, E>> {
    let n = spec.disks.len();
    let wc = WorldConfig::new(R::of(1e-9), R::ZERO);
    let mut w = LabWorld::<R, E>::new(wc, model.law::<R, E>(), n, CONTACTS_PER_DISK * n)?;
    w.parallel = threads > 1;
    crate::state::restore_world(&mut w, world)?;
    if w.disks().len() != n || w.walls().len() != walls {
        return Err(CliError::Input(format!(
            "checkpoint world holds {} disks and {} walls, the specimen {n} disks and {walls} walls",
            w.disks().len(),
            w.walls().len()
        )));
    }
    Ok(w)
}

/// What a TWHC run (either geometry) produced.
#[derive(Debug, Clone)]
pub struct TwhcResult {
    /// The curve.
    pub curve: Vec<TwhcPoint>,
    /// Every bond break.
    pub breaks: Vec<Break>,
    /// The onset of failure.
    pub onset: Onset,
    /// The breakout, if any near-hole bond broke.
    pub breakout: Option<Breakout>,
    /// Measured hole radius (the lining's inner edge), m.
    pub hole_radius: f64,
    /// Mean radius of the gauge's disk centres, m.
    pub lining_radius: f64,
    /// Outer radius where the pressure acts (annulus), m; 0 for the plate.
    pub outer_radius: f64,
    /// Disks.
    pub particles: usize,
    /// Bonds installed.
    pub bonds: usize,
    /// Steps.
    pub steps: u64,
    /// Time step, s.
    pub dt: f64,
    /// Why the run stopped.
    pub stop_reason: &'static str,
    /// Disks and bonds at the end, for the damage picture.
    pub last: triaxial::Snapshot,
}

pub(super) fn result_of<R: Real, E: Effect<R>>(
    w: &LabWorld<R, E>,
    obs: &Observer,
    outer_radius: f64,
    particles: usize,
    dt: f64,
    stop_reason: &'static str,
) -> TwhcResult {
    let curve = obs.curve().to_vec();
    let onset = onset(&curve, obs.bonds);
    // The axis from the breaks of the elastic range's end, where breakouts start (Kirsch's
    // hoop-stress peak), not from the collapse that follows, whose shear bands cross the hole
    // in directions of their own.
    let until = onset.elastic_end.map_or(f64::INFINITY, |k| curve[k].time);
    let a = obs.gauge().hole_radius;
    TwhcResult {
        breakout: breakout(obs.breaks(), a, until),
        breaks: obs.breaks().to_vec(),
        curve,
        onset,
        hole_radius: a,
        lining_radius: obs.gauge().lining_radius,
        outer_radius,
        particles,
        bonds: obs.bonds,
        steps: w.steps(),
        dt,
        stop_reason,
        last: triaxial::snapshot(w, 0.0),
    }
}

impl<R: Real, E: EffectSet<R>> Annulus<R, E> {
    /// Builds the world from the annulus specimen, ready for the first tick.
    pub fn new(spec: &Specimen, model: &Model, cfg: &TwhcConfig) -> Result<Self> {
        annulus_shape(spec)?;
        let mut w = build_world::<R, E>(spec, model, cfg.threads, cfg.seed)?;
        set_time_step_with(&mut w, model, cfg.dt_safety)?;
        let membrane = Membrane::new(&w, (0.0, 0.0));
        let observer = Observer::new(&w, (0.0, 0.0), 0.5 * cfg.borehole);
        let outer_radius = membrane.radius(&w, observer.gauge().centre);
        let st = AnnulusState {
            phase: Phase::Ramping,
            membrane,
            observer,
            outer_radius,
            since: 0,
            failure: None,
            energy0: measure::energy(&w).total(),
            work: 0.0,
            checked_step: 0,
        };
        Ok(Self::assemble(w, cfg, st))
    }

    /// Rebuilds a test from a checkpoint; `spec`, `model` and `cfg` must be the original ones.
    pub fn resume(
        spec: &Specimen,
        model: &Model,
        cfg: &TwhcConfig,
        world: &[u8],
        st: AnnulusState,
    ) -> Result<Self> {
        annulus_shape(spec)?;
        let w = restored_world::<R, E>(spec, model, cfg.threads, world, 0)?;
        Ok(Self::assemble(w, cfg, st))
    }

    fn assemble(w: LabWorld<R, E>, cfg: &TwhcConfig, st: AnnulusState) -> Self {
        let dt = w.config.dt.f64();
        Annulus {
            steps_per_point: ((cfg.output_every / (cfg.pressure_rate * dt)).ceil() as u64).max(1),
            cfg: *cfg,
            w,
            st,
        }
    }

    /// The world.
    pub fn world(&self) -> &LabWorld<R, E> {
        &self.w
    }

    /// The time step, s.
    pub fn dt(&self) -> f64 {
        self.w.config.dt.f64()
    }

    /// The external pressure now, Pa.
    fn pressure(&self) -> f64 {
        let ramp = self.cfg.pressure_rate * self.w.time();
        match (&self.st.phase, self.cfg.hold) {
            (Phase::Holding { .. }, Some(h)) => h,
            (_, Some(h)) => ramp.min(h),
            _ => ramp.min(self.cfg.pressure_max),
        }
    }

    /// One step and its bookkeeping; `point(pressure, convergence)` is told of every curve
    /// point (SI).
    pub fn tick(&mut self, point: &mut impl FnMut(f64, f64)) -> Result<()> {
        match self.st.phase.clone() {
            Phase::Done(_) => return Ok(()),
            Phase::Unstable(m) => return Err(CliError::Unstable(m)),
            _ => {}
        }
        if self.st.since == 0 {
            self.record(point)?;
            if matches!(self.st.phase, Phase::Done(_)) {
                return Ok(());
            }
        }
        let p = self.pressure();
        self.st.membrane.apply(&mut self.w, p);
        self.w.step()?;
        // The membrane's work: its forces times the displacement the disks then make.
        let d = self.w.disks();
        self.st.work += self
            .st
            .membrane
            .chain
            .iter()
            .map(|&i| {
                let k = &d[i as usize];
                k.applied.x().f64() * k.vel.x().f64() + k.applied.y().f64() * k.vel.y().f64()
            })
            .sum::<f64>()
            * self.dt();
        let steps = self.w.steps();
        if steps.is_multiple_of(BREAK_SCAN) {
            self.st.observer.scan(&self.w, p);
        }
        if steps.is_multiple_of(CHECK_EVERY) {
            self.check()?;
        }
        self.st.since = (self.st.since + 1) % self.steps_per_point;
        Ok(())
    }

    fn record(&mut self, point: &mut impl FnMut(f64, f64)) -> Result<()> {
        self.check()?;
        let p = self.pressure();
        let pt = self.st.observer.record(&self.w, p);
        if !(pt.convergence.is_finite() && pt.directions.iter().all(|v| v.is_finite())) {
            return Err(self.unstable(crate::lab::Symptom::Divergence(
                "a non-finite convergence".into(),
            )));
        }
        point(p, pt.convergence);
        if self.st.failure.is_none() {
            let o = onset(self.st.observer.curve(), self.st.observer.bonds);
            self.st.failure = o.failure;
        }
        let t = self.w.time();
        let tol = 1e-9 * self.cfg.pressure_max;
        let stop = match (&self.st.phase, self.cfg.hold) {
            (Phase::Holding { since }, _) => {
                (t - since >= self.cfg.hold_time).then_some(Stop::HoldEnd)
            }
            (_, Some(h)) => {
                if self.cfg.pressure_rate * t >= h - tol {
                    self.st.phase = Phase::Holding { since: t };
                }
                None
            }
            _ => {
                let pf = self
                    .st
                    .failure
                    .map(|k| self.st.observer.curve()[k].pressure);
                match pf {
                    Some(pf) if p >= (POST_FAILURE * pf).min(self.cfg.pressure_max) - tol => {
                        Some(Stop::PastFailure)
                    }
                    _ if p >= self.cfg.pressure_max - tol => Some(Stop::PressureMax),
                    _ => None,
                }
            }
        };
        if let Some(s) = stop {
            self.st.phase = Phase::Done(s);
        }
        Ok(())
    }

    fn check(&mut self) -> Result<()> {
        let (e0, work) = (self.st.energy0, self.st.work);
        let dt = self.dt();
        match crate::lab::instability(&mut self.w, dt, e0, work, &[]) {
            Some(what) => Err(self.unstable(what)),
            None => {
                self.st.checked_step = self.w.steps();
                Ok(())
            }
        }
    }

    fn unstable(&mut self, what: crate::lab::Symptom) -> CliError {
        let ends = match self.st.observer.curve().last() {
            Some(p) => format!(
                "The outputs keep the {} curve points up to {:.3} MPa; the last passed check was at step {}",
                self.st.observer.curve().len(),
                p.pressure / 1e6,
                self.st.checked_step
            ),
            None => format!(
                "No curve point was recorded (the last passed check was at step {})",
                self.st.checked_step
            ),
        };
        let msg = crate::lab::unstable_message(
            self.w.steps(),
            "loading",
            &what,
            self.dt(),
            self.cfg.dt_safety,
            "--pressure-rate",
            &ends,
        );
        self.st.phase = Phase::Unstable(msg.clone());
        CliError::Unstable(msg)
    }

    /// What the test has produced so far.
    pub fn result(&self) -> TwhcResult {
        let stop = match &self.st.phase {
            Phase::Done(s) => s.text(),
            Phase::Unstable(_) => "unstable",
            _ => "interrupted",
        };
        result_of(
            &self.w,
            &self.st.observer,
            self.st.outer_radius,
            self.w.disks().len(),
            self.dt(),
            stop,
        )
    }
}

impl<R: Real, E: EffectSet<R>> Annulus<R, E> {
    /// Whether the run has ended (a stop rule, or an instability).
    pub fn done(&self) -> bool {
        matches!(self.st.phase, Phase::Done(_) | Phase::Unstable(_))
    }
    /// Steps taken.
    pub fn steps(&self) -> u64 {
        self.w.steps()
    }
}

/// Runs a TWHC test on an annulus to its end, quietly and on the calling thread (comparisons
/// run many at once), in `precision` with the model's effects.
pub fn run_annulus(
    spec: &Specimen,
    model: &Model,
    cfg: &TwhcConfig,
    precision: Precision,
) -> Result<TwhcResult> {
    struct Go<'a> {
        spec: &'a Specimen,
        model: &'a Model,
        cfg: &'a TwhcConfig,
    }
    impl<R: Real> WithLaw<R> for Go<'_> {
        type Out = Result<TwhcResult>;
        fn run<E: EffectSet<R>>(self) -> Self::Out {
            let mut t = Annulus::<R, E>::new(self.spec, self.model, self.cfg)?;
            let mut quiet = |_: f64, _: f64| {};
            while !t.done() {
                t.tick(&mut quiet)?;
            }
            Ok(t.result())
        }
    }
    crate::lab::with_law(precision, &model.effects, Go { spec, model, cfg })
}

impl<R: Real, E: EffectSet<R>> crate::state::Checkpointed for Annulus<R, E> {
    fn world_bytes(&self) -> Result<Vec<u8>> {
        crate::state::world_bytes(&self.w)
    }
    fn driver_bytes(&self) -> Result<Vec<u8>> {
        crate::state::encode(&self.st)
    }
}
