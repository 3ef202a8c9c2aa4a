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

/// The force at one disk-disk contact or bond of a snapshot, N per metre of thickness (the
/// disks are unit-thickness cylinders, PFC2D's convention).
#[derive(Debug, Clone, Copy, PartialEq, Serialize, Deserialize)]
pub struct ContactForce {
    /// First disk.
    pub i: u32,
    /// Second disk.
    pub j: u32,
    /// Normal force, compression positive: along the line of centres, pushing the two apart.
    pub normal: f64,
    /// Shear force on `i`, along the normal turned a quarter turn anticlockwise (i to j).
    pub shear: f64,
    /// Whether the pair holds an intact bond.
    pub bonded: bool,
}

/// A particle snapshot for VTK output and crack pictures.
#[derive(Debug, Clone, Serialize, Deserialize)]
pub struct Snapshot {
    /// Simulated time, s.
    pub time: f64,
    /// Axial strain.
    pub axial_strain: f64,
    /// `(x, y, r, vx, vy, rot, spin)` per disk.
    pub disks: Vec<[f64; 7]>,
    /// `(i, j, status)` per bond ever installed (1 intact, 2 tension, 3 shear).
    pub bonds: Vec<(u32, u32, u8)>,
    /// The force of every touching or bonded pair (empty unless taken with forces).
    pub forces: Vec<ContactForce>,
    /// `(fx, fy)` per wall: the force the disks exert on it, N per metre of thickness.
    pub walls: Vec<[f64; 2]>,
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
        forces: Vec::new(),
        walls: w
            .walls()
            .iter()
            .map(|wall| [wall.force.x().f64(), wall.force.y().f64()])
            .collect(),
    }
}

/// [`snapshot`] with the force of every touching or bonded pair, for the VTK force chains.
pub fn snapshot_with_forces<R: Real, E: Effect<R>>(
    w: &LabWorld<R, E>,
    axial_strain: f64,
) -> Snapshot {
    let mut s = snapshot(w, axial_strain);
    let d = w.disks();
    s.forces = w
        .contacts()
        .iter()
        .zip(w.interactions())
        .filter_map(|(c, o)| {
            let bonded = c.hist.bond.status == BondStatus::Intact;
            let (fx, fy) = (o.force.x().f64(), o.force.y().f64());
            if fx == 0.0 && fy == 0.0 && !bonded {
                return None;
            }
            let (xi, yi) = d[c.i as usize].position_f64();
            let (xj, yj) = d[c.j as usize].position_f64();
            let len = (xj - xi).hypot(yj - yi);
            if len.is_nan() || len <= 0.0 {
                return None;
            }
            let (nx, ny) = ((xj - xi) / len, (yj - yi) / len);
            // `o.force` acts on i; pushing i away from j is compression.
            Some(ContactForce {
                i: c.i,
                j: c.j,
                normal: -(fx * nx + fy * ny),
                shear: fx * -ny + fy * nx,
                bonded,
            })
        })
        .collect();
    s
}
