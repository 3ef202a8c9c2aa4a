//! The plate with a hole: the biaxial test of the compression machine on a rectangle with a
//! central hole, watched by the TWHC observer.

use super::annulus::result_of;
use super::annulus::TwhcResult;
use super::gauge::Observer;
use super::BREAK_SCAN;
use crate::error::{CliError, Result};
use crate::lab::triaxial::{self, CurvePoint, TriaxialConfig};
use crate::lab::LabWorld;
use crate::model::Model;
use crate::specimen::{Shape, Specimen};
use dem_core::law::effects::{Effect, EffectSet};
use dem_core::prelude::*;
use serde::{Deserialize, Serialize};

/// The plate's state: the compression test's and the observer's.
#[derive(Debug, Clone, Serialize, Deserialize)]
pub struct PlateState {
    test: triaxial::DriverState,
    observer: Observer,
}

/// [`PlateState`] borrowed from a running plate: the same fields in the same order, so its
/// bytes decode as a `PlateState`, without copying the curve to save it.
#[derive(Serialize)]
struct PlateStateView<'a> {
    test: &'a triaxial::DriverState,
    observer: &'a Observer,
}

impl<R: Real, E: EffectSet<R>> crate::state::Checkpointed for Plate<R, E> {
    fn world_bytes(&self) -> Result<Vec<u8>> {
        crate::state::world_bytes(self.t.world())
    }
    fn driver_bytes(&self) -> Result<Vec<u8>> {
        crate::state::encode(&PlateStateView {
            test: self.t.state(),
            observer: &self.observer,
        })
    }
}

/// The biaxial test of a plate with a central hole, watched by the TWHC observer.
pub struct Plate<R: Real, E: Effect<R> = ()> {
    t: triaxial::Test<R, E>,
    observer: Observer,
    particles: usize,
}

fn plate_centre(spec: &Specimen) -> Result<(f64, f64)> {
    match spec.shape {
        Shape::Rectangle { width, height } => Ok((0.5e-3 * width, 0.5e-3 * height)),
        Shape::Annulus { .. } => Err(CliError::Input(
            "--geometry plate needs a rectangular specimen (this one is an annulus)".into(),
        )),
    }
}

impl<R: Real, E: EffectSet<R>> Plate<R, E> {
    /// Builds the compression test of the plate `spec` with its hole of nominal diameter
    /// `borehole` (m).
    pub fn new(
        spec: &Specimen,
        model: &Model,
        cfg: &TriaxialConfig,
        controls: triaxial::Controls,
        borehole: f64,
    ) -> Result<Self> {
        let centre = plate_centre(spec)?;
        let t = triaxial::Test::<R, E>::new(spec, model, cfg, controls)?;
        let observer = Observer::new(t.world(), centre, 0.5 * borehole);
        Ok(Plate {
            t,
            observer,
            particles: spec.disks.len(),
        })
    }

    /// Rebuilds the plate test from a checkpoint.
    pub fn resume(
        spec: &Specimen,
        model: &Model,
        cfg: &TriaxialConfig,
        controls: triaxial::Controls,
        world: &[u8],
        st: PlateState,
    ) -> Result<Self> {
        plate_centre(spec)?;
        let t = triaxial::Test::<R, E>::resume(spec, model, cfg, controls, world, st.test)?;
        Ok(Plate {
            t,
            observer: st.observer,
            particles: spec.disks.len(),
        })
    }

    /// The world.
    pub fn world(&self) -> &LabWorld<R, E> {
        self.t.world()
    }

    fn sigma1(&self) -> f64 {
        self.t.last_point().map_or(0.0, |p: &CurvePoint| p.sigma1)
    }

    /// One step; `point(sigma1, convergence)` is told of every curve point (SI).
    pub fn tick(&mut self, point: &mut impl FnMut(f64, f64)) -> Result<()> {
        let mut recorded = false;
        self.t.tick(&mut |e| {
            if let triaxial::Event::Point(..) = e {
                recorded = true;
            }
        })?;
        let s1 = self.sigma1();
        if recorded {
            let p = self.observer.record(self.t.world(), s1);
            point(s1, p.convergence);
        } else if self.t.steps().is_multiple_of(BREAK_SCAN) {
            self.observer.scan(self.t.world(), s1);
        }
        Ok(())
    }

    /// What the test has produced so far.
    pub fn result(&self) -> TwhcResult {
        let r = self.t.result();
        result_of(
            self.t.world(),
            &self.observer,
            0.0,
            self.particles,
            r.dt,
            r.stop_reason,
        )
    }

    /// The compression curve of the same run (sigma1, sigma3, strains).
    pub fn compression(&self) -> triaxial::TriaxialResult {
        self.t.result()
    }
}

impl<R: Real, E: EffectSet<R>> Plate<R, E> {
    /// Whether the run has ended.
    pub fn done(&self) -> bool {
        self.t.done()
    }
    /// Steps taken.
    pub fn steps(&self) -> u64 {
        self.t.steps()
    }
}
