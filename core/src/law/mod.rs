//! Contact laws: what two touching (or bonded) bodies do to each other.
//!
//! A law is chosen once per run and the whole step is monomorphised over it, so the hot loop
//! never dispatches per contact. The bonded-particle law of this crate is built from fixed
//! stages, in this order because each needs the previous one's result:
//!
//! 1. **normal** ([`linear::LinearContact::normal`]): overlap -> normal force;
//! 2. **tangential** ([`linear::LinearContact::tangential`]): incremental shear force with
//!    Coulomb slip, limited by the normal force of stage 1;
//! 3. **bond** ([`parallel_bond::ParallelBond`]): the cement, carrying normal force, shear force
//!    and moment, breaking in tension or shear;
//! 4. **extras** ([`effects::Effect`]): optional physics (softening, rolling resistance, ...),
//!    each a small module with its own parameters and per-contact state; `()` is "none".
//!
//! Conventions shared by every law: `n` is the unit vector from body `i` to body `j`,
//! `t = perp(n)` (n turned +90 degrees); the law returns the force on `i` (the force on `j` is
//! its opposite) and the torques on both. A wall plays the part of `j`.

pub mod bonded;
pub mod effects;
pub mod hooke;
pub mod linear;
pub mod parallel_bond;

use crate::body::WallContactParams;
use crate::real::{Real, V2};

/// The relative geometry and motion of a pair, computed once by the step and shared by stages.
#[derive(Debug, Clone, Copy)]
pub struct Kinematics<R: Real> {
    /// Unit normal from `i` to `j`.
    pub n: V2<R>,
    /// Surface gap, m: centre distance minus the radii (negative = overlap).
    pub gap: R,
    /// Radius of `i`, m.
    pub ri: R,
    /// Radius of `j`, m (0 for a wall).
    pub rj: R,
    /// Relative normal velocity of `j` with respect to `i` (positive = separating), m/s.
    pub vn: R,
    /// Relative tangential velocity of `j`'s contact point with respect to `i`'s along `t`, m/s.
    pub vs: R,
    /// Spin of `j` minus spin of `i`, rad/s.
    pub dspin: R,
    /// Reduced mass `mi mj / (mi + mj)` (the disk's mass against a wall), kg; 0 when the law
    /// does not use it ([`ContactLaw::USES_REDUCED_MASS`]).
    pub m_eff: R,
}

/// What a pair does to its two bodies during one step.
#[derive(Debug, Clone, Copy, Default, PartialEq)]
#[cfg_attr(feature = "serde", derive(serde::Serialize, serde::Deserialize))]
#[cfg_attr(feature = "serde", serde(bound = ""))]
pub struct Interaction<R: Real> {
    /// Force on `i`, N (the force on `j` is `-force`).
    pub force: V2<R>,
    /// Torque on `i`, N m.
    pub torque_i: R,
    /// Torque on `j`, N m.
    pub torque_j: R,
}

/// State of the cement at a contact, as reported to measurements.
#[derive(Debug, Clone, Copy, Default, PartialEq, Eq)]
#[cfg_attr(feature = "serde", derive(serde::Serialize, serde::Deserialize))]
#[repr(u8)]
pub enum BondStatus {
    /// Never bonded.
    #[default]
    None = 0,
    /// Bonded and carrying load.
    Intact = 1,
    /// Broken because the tensile stress reached the tensile strength.
    BrokenTension = 2,
    /// Broken because the shear stress reached the shear strength.
    BrokenShear = 3,
}

/// Pair stiffnesses used for the critical time step.
#[derive(Debug, Clone, Copy, Default, PartialEq)]
pub struct PairStiffness<R: Real> {
    /// Translational stiffness (normal plus shear, contact plus bond), N/m.
    pub translational: R,
    /// Rotational stiffness felt by `i`, N m/rad.
    pub rotational_i: R,
    /// Rotational stiffness felt by `j`, N m/rad.
    pub rotational_j: R,
}

/// A contact law: the per-pair physics of a run.
pub trait ContactLaw<R: Real>: Copy + Send + Sync {
    /// Per-contact history carried from step to step and across neighbour rebuilds.
    type History: Copy + Default + Send + Sync + core::fmt::Debug;

    /// Whether the law reads [`Kinematics::m_eff`] (a dashpot does); when not, the step skips
    /// computing it and leaves it 0.
    const USES_REDUCED_MASS: bool = true;

    /// Per-contact constants that depend only on the two radii (stiffnesses, a bond's
    /// section). The step computes them once per contact at each neighbour rebuild, not every
    /// step, with the operations [`ContactLaw::interact`] would do, so the results are the
    /// same bits; `()` for a law that has none.
    type Pair: Copy + Default + Send + Sync + core::fmt::Debug;

    /// The constants of a pair of disks of radii `ri` and `rj`.
    fn pair(&self, ri: R, rj: R) -> Self::Pair;

    /// The law between two disks for one step of length `dt`, updating the history, with the
    /// pair's constants `p` (from [`ContactLaw::pair`] of the same radii).
    fn interact_with(
        &self,
        p: &Self::Pair,
        k: &Kinematics<R>,
        h: &mut Self::History,
        dt: R,
    ) -> Interaction<R>;

    /// The law between two disks for one step of length `dt`, updating the history; the
    /// pair's constants are computed on the spot.
    #[inline(always)]
    fn interact(&self, k: &Kinematics<R>, h: &mut Self::History, dt: R) -> Interaction<R> {
        self.interact_with(&self.pair(k.ri, k.rj), k, h, dt)
    }

    /// True when the pair acts on each other even while apart (an intact bond).
    fn cohesive(h: &Self::History) -> bool;

    /// Called instead of [`ContactLaw::interact`] when a non-cohesive pair is apart: forget the
    /// contact's elastic history (PFC resets the shear force when a contact opens).
    fn separated(h: &mut Self::History);

    /// True when the pair must stay in the contact list at any distance (bonds, intact or
    /// broken, so the break record survives neighbour rebuilds).
    fn retain(h: &Self::History) -> bool {
        Self::cohesive(h)
    }

    /// A disk against a wall for one step; `fs` is the wall contact's shear force history.
    fn wall(
        &self,
        w: &WallContactParams<R>,
        k: &Kinematics<R>,
        fs: &mut R,
        dt: R,
    ) -> Interaction<R> {
        linear::wall_contact(w, k, fs, dt)
    }

    /// Stiffnesses of the pair (for the critical time step).
    fn stiffness(&self, k: &Kinematics<R>, h: &Self::History) -> PairStiffness<R>;

    /// Stiffnesses of a disk touching a wall (for the critical time step; the wall's side,
    /// `rotational_j`, is unused). The default is the wall's own springs, `kn + ks` and
    /// `ks r^2`, which is what [`ContactLaw::wall`]'s default and every law here use; a law
    /// whose wall contact adds a spring says so here, so the time step sees it.
    fn wall_stiffness(&self, w: &WallContactParams<R>, k: &Kinematics<R>) -> PairStiffness<R> {
        PairStiffness {
            translational: w.kn + w.ks,
            rotational_i: w.ks * k.ri * k.ri,
            rotational_j: R::ZERO,
        }
    }

    /// Elastic energy stored in the pair, J.
    fn energy(&self, k: &Kinematics<R>, h: &Self::History) -> R;

    /// The bond's state, for measurements.
    fn bond_status(_h: &Self::History) -> BondStatus {
        BondStatus::None
    }

    /// Installs a bond on a pair (genesis); `u` is a uniform random number in [0, 1) the
    /// law may use (for strength scatter, partial bonding). Returns whether a bond was made.
    fn install_bond(&self, _k: &Kinematics<R>, _h: &mut Self::History, _u: R) -> bool {
        false
    }
}
