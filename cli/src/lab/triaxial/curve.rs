//! What a compression test produces: the curve's points, the particle snapshots, and the
//! result a finished (or stopped) run hands back.

use crate::lab::LabWorld;
use dem_core::prelude::*;
use serde::{Deserialize, Serialize};

/// One row of `curve.csv` (SI inside).
#[derive(Debug, Clone, Copy, PartialEq, Serialize, Deserialize)]
pub struct CurvePoint {
    /// Axial strain (compression positive).
    pub axial_strain: f64,
    /// Lateral strain (contraction positive).
    pub lateral_strain: f64,
    /// Area strain (contraction positive).
    pub volumetric_strain: f64,
    /// Axial stress, Pa.
    pub sigma1: f64,
    /// Lateral stress, Pa.
    pub sigma3: f64,
    /// Bonds broken in tension so far.
    pub broken_tension: usize,
    /// Bonds broken in shear so far.
    pub broken_shear: usize,
}

impl CurvePoint {
    /// Deviatoric stress q = sigma1 - sigma3, Pa.
    pub fn q(&self) -> f64 {
        self.sigma1 - self.sigma3
    }
}

/// A particle snapshot for VTK output.
#[derive(Debug, Clone)]
pub struct Snapshot {
    /// Simulated time, s.
    pub time: f64,
    /// Axial strain.
    pub axial_strain: f64,
    /// `(x, y, r, vx, vy, rot, spin)` per disk.
    pub disks: Vec<[f64; 7]>,
    /// `(i, j, status)` per bond ever installed (1 intact, 2 tension, 3 shear).
    pub bonds: Vec<(u32, u32, u8)>,
}

/// What a test produced.
#[derive(Debug, Clone)]
pub struct TriaxialResult {
    /// The curve.
    pub curve: Vec<CurvePoint>,
    /// Disks.
    pub particles: usize,
    /// Bonds installed.
    pub bonds: usize,
    /// Steps (consolidation plus loading).
    pub steps: u64,
    /// Time step, s.
    pub dt: f64,
    /// Steps spent consolidating.
    pub consolidation_steps: u64,
    /// Snapshots.
    pub snapshots: Vec<Snapshot>,
    /// Why the run stopped.
    pub stop_reason: &'static str,
}

/// The particles and bonds of `w` now, for VTK snapshots and damage pictures.
pub fn snapshot<R: Real, E: Effect<R>>(w: &LabWorld<R, E>, axial_strain: f64) -> Snapshot {
    let disks = w
        .disks()
        .iter()
        .map(|d| {
            let (x, y) = d.position_f64();
            [
                x,
                y,
                d.radius.f64(),
                d.vel.x().f64(),
                d.vel.y().f64(),
                d.rot.f64(),
                d.spin.f64(),
            ]
        })
        .collect();
    let bonds = w
        .contacts()
        .iter()
        .filter_map(|c| match c.hist.bond.status {
            BondStatus::None => None,
            s => Some((c.i, c.j, s as u8)),
        })
        .collect();
    Snapshot {
        time: w.time(),
        axial_strain,
        disks,
        bonds,
    }
}
