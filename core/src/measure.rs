//! Measurements: energies, momentum, the contact-virial stress and the bond-break tally.
//!
//! Everything here reads the world and returns f64, so measurements of f32 and f64 runs are
//! compared in one precision.

use crate::body::branch;
use crate::law::{BondStatus, ContactLaw};
use crate::real::{Real, Vector};
use crate::storage::Storage;
use crate::world::World;

/// Energy held by the assembly, J (per metre of thickness).
#[derive(Debug, Clone, Copy, Default, PartialEq)]
pub struct Energy {
    /// Translational plus rotational kinetic energy.
    pub kinetic: f64,
    /// Elastic energy in disk-disk contacts and bonds.
    pub contacts: f64,
    /// Elastic energy in disk-wall contacts.
    pub walls: f64,
}

impl Energy {
    /// Kinetic plus elastic.
    pub fn total(&self) -> f64 {
        self.kinetic + self.contacts + self.walls
    }
}

/// Bonds by state.
#[derive(Debug, Clone, Copy, Default, PartialEq, Eq)]
pub struct BondTally {
    /// Intact bonds.
    pub intact: usize,
    /// Bonds broken in tension.
    pub tension: usize,
    /// Bonds broken in shear.
    pub shear: usize,
}

/// Kinetic energy of the disks, J.
pub fn kinetic_energy<R: Real, L: ContactLaw<R>, S: Storage>(w: &World<R, L, S>) -> f64 {
    w.disks().iter().map(|d| d.kinetic_energy().f64()).sum()
}

/// Kinetic and elastic energy.
pub fn energy<R: Real, L: ContactLaw<R>, S: Storage>(w: &World<R, L, S>) -> Energy {
    let mut e = Energy {
        kinetic: kinetic_energy(w),
        ..Energy::default()
    };
    for c in w.contacts() {
        if let Some(k) = w.contact_kinematics(c) {
            e.contacts += w.law.energy(&k, &c.hist).f64();
        }
    }
    for wc in w.wall_contacts() {
        let d = &w.disks()[wc.i as usize];
        let wall = &w.walls()[wc.wall as usize];
        let (l, side) = wall.offset(d.pos, d.pos_lo);
        let gap = l.length_squared().sqrt() - d.radius;
        if side > R::ZERO && gap < R::ZERO {
            let p = wall.params;
            e.walls += (R::HALF * (p.kn * gap * gap + wc.fs * wc.fs / p.ks)).f64();
        }
    }
    e
}

/// Total linear momentum `(px, py)`, kg m/s.
pub fn momentum<R: Real, L: ContactLaw<R>, S: Storage>(w: &World<R, L, S>) -> (f64, f64) {
    w.disks().iter().fold((0.0, 0.0), |(x, y), d| {
        let m = d.mass().f64();
        (x + m * d.vel.x().f64(), y + m * d.vel.y().f64())
    })
}

/// Mean stress `(sxx, syy, sxy)` over `area` (m^2), compression positive, Pa: the contact
/// virial of the disk-disk forces of the last step, plus the kinetic term when `kinetic`.
pub fn stress<R: Real, L: ContactLaw<R>, S: Storage>(
    w: &World<R, L, S>,
    area: f64,
    kinetic: bool,
) -> [f64; 3] {
    let (mut xx, mut yy, mut xy) = (0.0, 0.0, 0.0);
    let disks = w.disks();
    for (c, o) in w.contacts().iter().zip(w.interactions()) {
        let l = branch(&disks[c.i as usize], &disks[c.j as usize]);
        let f = o.force;
        // f is the force on i and l points from i to j: a compressive pair gives f . l < 0.
        xx -= (f.x() * l.x()).f64();
        yy -= (f.y() * l.y()).f64();
        xy -= (R::HALF * (f.x() * l.y() + f.y() * l.x())).f64();
    }
    if kinetic {
        for d in disks {
            let m = d.mass().f64();
            let (vx, vy) = (d.vel.x().f64(), d.vel.y().f64());
            xx += m * vx * vx;
            yy += m * vy * vy;
            xy += m * vx * vy;
        }
    }
    [xx / area, yy / area, xy / area]
}

/// Bonds by state.
pub fn bonds<R: Real, L: ContactLaw<R>, S: Storage>(w: &World<R, L, S>) -> BondTally {
    let mut t = BondTally::default();
    for c in w.contacts() {
        match L::bond_status(&c.hist) {
            BondStatus::Intact => t.intact += 1,
            BondStatus::BrokenTension => t.tension += 1,
            BondStatus::BrokenShear => t.shear += 1,
            BondStatus::None => {}
        }
    }
    t
}

/// Number of touching disk-disk pairs (overlapping or bonded).
pub fn touching<R: Real, L: ContactLaw<R>, S: Storage>(w: &World<R, L, S>) -> usize {
    w.contacts()
        .iter()
        .filter(|c| {
            L::cohesive(&c.hist) || w.contact_kinematics(c).is_some_and(|k| k.gap < R::ZERO)
        })
        .count()
}
