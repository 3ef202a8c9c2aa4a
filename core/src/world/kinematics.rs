//! The relative motion of two disks, or of a disk and a wall, that a contact law reads.

use super::World;
use crate::body::{branch, Disk, Wall};
use crate::contacts::Contact;
use crate::law::{ContactLaw, Kinematics};
use crate::real::{Real, Vector, V2};
use crate::storage::Storage;

/// `1 / inv_mass_sum`, or 0 between bodies that are both held fixed (so no dashpot turns
/// infinity times zero into NaN).
#[inline(always)]
fn reduced_mass<R: Real>(inv_mass_sum: R) -> R {
    if inv_mass_sum > R::ZERO {
        R::ONE / inv_mass_sum
    } else {
        R::ZERO
    }
}

/// Relative kinematics of disks `a` (as `i`) and `b` (as `j`) at centre distance `d` along `l`.
#[inline(always)]
/// `mass` says whether to compute the reduced mass; callers pass a law's associated constant,
/// so the test folds away.
pub(super) fn kinematics<R: Real>(
    a: &Disk<R>,
    b: &Disk<R>,
    l: V2<R>,
    d: R,
    mass: bool,
) -> Kinematics<R> {
    let n = l / d;
    let t = n.perp();
    let dv = b.vel - a.vel;
    Kinematics {
        n,
        gap: d - a.radius - b.radius,
        ri: a.radius,
        rj: b.radius,
        vn: dv.dot(n),
        vs: dv.dot(t) - (a.spin * a.radius + b.spin * b.radius),
        dspin: b.spin - a.spin,
        m_eff: if mass {
            reduced_mass(a.inv_mass + b.inv_mass)
        } else {
            R::ZERO
        },
    }
}

/// Kinematics of disk `a` against wall `w`, or `None` when the disk is behind it.
#[inline(always)]
pub(super) fn wall_kinematics<R: Real>(a: &Disk<R>, w: &Wall<R>) -> Option<Kinematics<R>> {
    let (l, side) = w.offset(a.pos, a.pos_lo);
    let d2 = l.length_squared();
    if side <= R::ZERO || d2 <= R::ZERO {
        return None;
    }
    let d = d2.sqrt();
    let n = l / d;
    let t = n.perp();
    let dv = w.vel - a.vel;
    Some(Kinematics {
        n,
        gap: d - a.radius,
        ri: a.radius,
        rj: R::ZERO,
        vn: dv.dot(n),
        vs: dv.dot(t) - a.spin * a.radius,
        dspin: -a.spin,
        m_eff: reduced_mass(a.inv_mass),
    })
}

impl<R: Real, L: ContactLaw<R>, S: Storage> World<R, L, S> {
    /// Relative kinematics of contact `c` now (for measurements and bond installation).
    pub fn contact_kinematics(&self, c: &Contact<R, L::History>) -> Option<Kinematics<R>> {
        let (a, b) = (&self.disks[c.i as usize], &self.disks[c.j as usize]);
        let l = branch(a, b);
        let d = l.length_squared().sqrt();
        if d <= R::ZERO {
            return None;
        }
        Some(kinematics(a, b, l, d, true))
    }
}
