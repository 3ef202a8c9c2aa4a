//! Extra physics on top of the baseline bonded-particle law (stage 4 of the contact law).
//!
//! An effect is one small module: its parameters (the struct implementing [`Effect`]), its
//! per-contact state ([`Effect::State`]), and hooks that change the bond at installation, the
//! contact's normal force, the bond's strength or the way it fails, or the assembled forces.
//! Every hook has a "does nothing" default, so an effect only writes what it changes, and
//! every effect does nothing at value 0. `()` is the empty effect: the baseline law.
//!
//! Effects are listed once, in [`registry`]: that list gives their names, the parser of
//! `NAME=VALUE`, [`EffectValues`], the [`Combined`] effect that applies several at once, and
//! [`dispatch`], which picks the effect type once per run so that the step stays
//! monomorphised (no per-contact test of which effect is on). docs/adding-an-effect.md walks
//! through adding one.

pub mod dilation;
pub mod partial_bonding;
pub mod rate_strength;
pub mod registry;
pub mod rolling;
pub mod softening;
pub mod strength_scatter;

pub use registry::*;

use super::parallel_bond::{Bond, BondSection, BondStress, ParallelBond};
use super::{BondStatus, Interaction, Kinematics, PairStiffness};
use crate::real::{MaybeSerde, Real};

/// The linear contact's stiffnesses and normal force at this step, as the extras see them.
#[derive(Debug, Clone, Copy)]
pub struct ContactForce<R: Real> {
    /// Normal stiffness, N/m.
    pub kn: R,
    /// Shear stiffness, N/m.
    pub ks: R,
    /// Normal force of the contact (compression positive, after [`Effect::normal`]), N.
    pub normal: R,
}

/// What a bond's failure check sees: the bond law, its section, the stresses of the elastic
/// trial, and the strengths of this step (after [`Effect::strength`]).
#[derive(Debug, Clone, Copy)]
pub struct BondCheck<'a, R: Real> {
    /// The bond law.
    pub pb: &'a ParallelBond<R>,
    /// `tan(pb_fa)`.
    pub tan_fa: R,
    /// The bond's section.
    pub section: &'a BondSection<R>,
    /// Stresses of the forces now in the bond (after this step's elastic increment).
    pub stress: BondStress<R>,
    /// Tensile strength for this step, Pa.
    pub ten: R,
    /// Cohesion for this step, Pa.
    pub coh: R,
}

impl<R: Real> BondCheck<'_, R> {
    /// The baseline's brittle decision under stresses `st`.
    #[inline(always)]
    pub fn brittle(&self, st: &BondStress<R>) -> BondStatus {
        self.pb.failure_at(st, self.ten, self.coh, self.tan_fa)
    }
}

/// One optional piece of contact physics.
pub trait Effect<R: Real>: Copy + Send + Sync + core::fmt::Debug {
    /// Per-contact state this effect keeps (use `()` for none); checkpoints save it.
    type State: Copy + Default + Send + Sync + core::fmt::Debug + MaybeSerde;

    /// At bond installation: may alter the bond's strengths (scatter) or refuse the bond
    /// (partial bonding) by returning `false`. `u` is uniform in [0, 1) and depends only on
    /// the pair and the seed; an effect needing more draws derives them with
    /// [`derive_uniform`] and a salt of its own.
    #[inline(always)]
    fn install(&self, _bond: &mut Bond<R>, _u: R) -> bool {
        true
    }

    /// Stage 1 and a half: may change the contact's normal force `normal` (N, compression
    /// positive, 0 while apart) before the friction limit is taken from it. `cemented` says
    /// the pair carries or carried a bond. `kn` is the contact's normal stiffness, N/m.
    #[inline(always)]
    fn normal(
        &self,
        _k: &Kinematics<R>,
        _kn: R,
        normal: R,
        _cemented: bool,
        _state: &mut Self::State,
        _dt: R,
    ) -> R {
        normal
    }

    /// The bond's strengths `(ten, coh)` (Pa) for this step, from its own.
    #[inline(always)]
    fn strength(&self, _k: &Kinematics<R>, ten: R, coh: R) -> (R, R) {
        (ten, coh)
    }

    /// Decides the fate of an intact bond, or returns `None` to leave it to the baseline's
    /// brittle check. An effect that yields may limit and reduce the bond's forces in `b`
    /// (its elastic trial on entry) and break it later.
    #[inline(always)]
    fn failure(
        &self,
        _c: &BondCheck<'_, R>,
        _b: &mut Bond<R>,
        _state: &mut Self::State,
    ) -> Option<BondStatus> {
        None
    }

    /// Changes the assembled forces of a disk-disk contact (for example a rolling moment).
    #[inline(always)]
    fn extras(
        &self,
        _k: &Kinematics<R>,
        _c: &ContactForce<R>,
        _out: &mut Interaction<R>,
        _state: &mut Self::State,
        _dt: R,
    ) {
    }

    /// True when the pair still acts while its surfaces are apart (for example dilated
    /// asperities), so the step keeps calling the law for it.
    #[inline(always)]
    fn holds(_state: &Self::State) -> bool {
        false
    }

    /// The pair's surfaces parted and the law is no longer called for it: forget what a
    /// closed contact builds up.
    #[inline(always)]
    fn separated(_state: &mut Self::State) {}

    /// Adds the effect's stiffness to the pair's (for the critical time step); `ks` is the
    /// contact's shear stiffness, N/m.
    #[inline(always)]
    fn stiffness(&self, _k: &Kinematics<R>, _ks: R, _p: &mut PairStiffness<R>) {}

    /// Elastic energy held by the effect's own springs at this pair, J per metre of
    /// thickness (for example the rolling moment's spring); `ks` is the contact's shear
    /// stiffness, N/m. The law adds it to the contact's and the bond's, so the energy balance
    /// sees every spring that pushes back. Measurements call it, never the step; an effect
    /// whose extra force stores no energy (one that only changes strengths) keeps the zero.
    #[inline(always)]
    fn energy(&self, _k: &Kinematics<R>, _ks: R, _state: &Self::State) -> R {
        R::ZERO
    }
}

/// No extra physics: the baseline law.
impl<R: Real> Effect<R> for () {
    type State = ();
}

/// A further uniform number in [0, 1) from the installation draw `u` and a salt, so that
/// effects drawing at installation draw independently of each other (SplitMix64 of the bits).
pub fn derive_uniform(u: f64, salt: u64) -> f64 {
    let mut z = u.to_bits() ^ salt.wrapping_mul(0x9E37_79B9_7F4A_7C15);
    z = (z ^ (z >> 30)).wrapping_mul(0xBF58_476D_1CE4_E5B9);
    z = (z ^ (z >> 27)).wrapping_mul(0x94D0_49BB_1331_11EB);
    z ^= z >> 31;
    (z >> 11) as f64 / (1u64 << 53) as f64
}
