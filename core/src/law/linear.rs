//! The linear contact (PFC's `linear` model): normal and tangential stages.
//!
//! Stiffness from the deformability relation `kn = A emod / L`, with `A = 2 r t`,
//! `r = min(ri, rj)` and `L = ri + rj` for two disks (`r = L = ri` against a wall, so
//! `kn = 2 t emod`), and `ks = kn / kratio`. The normal force is no-tension; the shear force is
//! incremental and limited by Coulomb slip at `fric` times the normal force.

use super::{Interaction, Kinematics};
use crate::body::{WallContactParams, THICKNESS};
use crate::real::{Real, Vector};

/// Parameters of the linear contact, in PFC's names.
#[derive(Debug, Clone, Copy, PartialEq)]
#[cfg_attr(feature = "serde", derive(serde::Serialize, serde::Deserialize))]
#[cfg_attr(feature = "serde", serde(bound = ""))]
pub struct LinearContact<R: Real> {
    /// Effective modulus E*, Pa.
    pub emod: R,
    /// Normal-to-shear stiffness ratio kn/ks.
    pub kratio: R,
    /// Friction coefficient.
    pub fric: R,
}

impl<R: Real> LinearContact<R> {
    /// Normal and shear stiffness of a disk-disk contact, N/m.
    #[inline(always)]
    pub fn stiffness(&self, ri: R, rj: R) -> (R, R) {
        let kn = R::TWO * ri.min(rj) * R::of(THICKNESS) * self.emod / (ri + rj);
        (kn, kn / self.kratio)
    }

    /// Normal and shear stiffness from `1 / (ri + rj)` and `1 / kratio`, precomputed by the
    /// caller so the hot loop does no division it can share.
    #[inline(always)]
    pub fn stiffness_with(&self, ri: R, rj: R, inv_sum: R, inv_kratio: R) -> (R, R) {
        let kn = R::TWO * ri.min(rj) * R::of(THICKNESS) * self.emod * inv_sum;
        (kn, kn * inv_kratio)
    }

    /// Stage 1: the normal force (compression positive), N; no tension.
    #[inline(always)]
    pub fn normal(&self, kn: R, k: &Kinematics<R>) -> R {
        (-kn * k.gap).max(R::ZERO)
    }

    /// Stage 2: the shear force on `i` along `t`, N, updated incrementally with Coulomb slip.
    #[inline(always)]
    pub fn tangential(&self, ks: R, k: &Kinematics<R>, fs: &mut R, normal: R, dt: R) -> R {
        let trial = *fs + ks * k.vs * dt;
        let limit = self.fric * normal;
        *fs = trial.max(-limit).min(limit);
        *fs
    }
}

/// Assembles the force and torques of a normal force and a shear force (on `i`) at the contact.
#[inline(always)]
pub fn assemble<R: Real>(k: &Kinematics<R>, normal: R, shear: R) -> Interaction<R> {
    let t = k.n.perp();
    Interaction {
        force: k.n * (-normal) + t * shear,
        torque_i: k.ri * shear,
        torque_j: k.rj * shear,
    }
}

/// The linear law between a disk and a wall, with the wall's own stiffness and friction.
#[inline(always)]
pub fn wall_contact<R: Real>(
    w: &WallContactParams<R>,
    k: &Kinematics<R>,
    fs: &mut R,
    dt: R,
) -> Interaction<R> {
    let normal = (-w.kn * k.gap).max(R::ZERO);
    let trial = *fs + w.ks * k.vs * dt;
    let limit = w.fric * normal;
    *fs = trial.max(-limit).min(limit);
    assemble(k, normal, *fs)
}
