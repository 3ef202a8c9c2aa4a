//! Extra physics on top of the baseline bonded-particle law (stage 4 of the contact law).
//!
//! An effect is one small module: its parameters (the struct implementing [`Effect`]), its
//! per-contact state ([`Effect::State`]), and hooks that change the bond at installation, the
//! way a bond fails, or the contact's forces. Every hook has a "does nothing" default, so an
//! effect only writes what it changes. `()` is the empty effect: the baseline law.

use super::parallel_bond::{Bond, BondSection, BondStress, ParallelBond};
use super::{BondStatus, Interaction, Kinematics};
use crate::real::Real;

/// One optional piece of contact physics.
pub trait Effect<R: Real>: Copy + Send + Sync + core::fmt::Debug {
    /// Per-contact state this effect keeps (use `()` for none).
    type State: Copy + Default + Send + Sync + core::fmt::Debug;

    /// At bond installation: may alter the bond's strengths (scatter) or refuse the bond
    /// (partial bonding) by returning `false`. `u` is uniform in [0, 1).
    #[inline(always)]
    fn install(&self, _bond: &mut Bond<R>, _u: R) -> bool {
        true
    }

    /// Decides whether an intact bond fails under `st`; the baseline is brittle failure.
    /// An effect may instead yield (limit and reduce the bond forces) and break later.
    #[inline(always)]
    fn failure(
        &self,
        pb: &ParallelBond<R>,
        tan_fa: R,
        _s: &BondSection<R>,
        b: &mut Bond<R>,
        st: &BondStress<R>,
        _state: &mut Self::State,
    ) -> BondStatus {
        pb.failure(b, st, tan_fa)
    }

    /// Changes the assembled forces of a contact (for example a rolling-resistance moment).
    #[inline(always)]
    fn extras(
        &self,
        _k: &Kinematics<R>,
        _normal: R,
        _out: &mut Interaction<R>,
        _state: &mut Self::State,
        _dt: R,
    ) {
    }
}

/// No extra physics: the baseline law.
impl<R: Real> Effect<R> for () {
    type State = ();
}
