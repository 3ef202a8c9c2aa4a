//! The bonded-particle law: linear contact + linear parallel bond + optional effects.
//!
//! This is PFC's `linearpbond` model assembled from the stages of [`super`]: the linear
//! contact acts while the disks overlap, the bond acts while it is intact whatever the gap,
//! and the effect `E` (by default none) gets the last word.

use super::effects::{BondCheck, ContactForce, Effect, EffectSet, EffectValues};
use super::linear::{assemble, LinearContact};
use super::parallel_bond::{Bond, BondSection, ParallelBond};
use super::{BondStatus, ContactLaw, Interaction, Kinematics, PairStiffness};
use crate::real::Real;

/// Per-contact history of the bonded-particle law.
#[derive(Debug, Clone, Copy, Default, PartialEq)]
#[cfg_attr(feature = "serde", derive(serde::Serialize, serde::Deserialize))]
#[cfg_attr(
    feature = "serde",
    serde(bound(
        serialize = "S: serde::Serialize",
        deserialize = "S: serde::de::DeserializeOwned"
    ))
)]
pub struct BondedHistory<R: Real, S> {
    /// Shear force of the linear contact on `i` along `t`, N.
    pub fs: R,
    /// The cement.
    pub bond: Bond<R>,
    /// The effect's own per-contact state.
    pub effect: S,
}

/// What the bonded law needs of a pair's radii: the linear contact's stiffnesses and the
/// bond's section. Computed at each neighbour rebuild rather than every step, they spare the
/// step two divisions and about twenty further instructions per contact.
#[derive(Debug, Clone, Copy, Default)]
pub struct BondedPair<R: Real> {
    /// Normal stiffness of the linear contact, N/m.
    pub kn: R,
    /// Shear stiffness of the linear contact, N/m.
    pub ks: R,
    /// The bond's section (computed for every pair: whether a bond is intact changes between
    /// rebuilds).
    pub section: BondSection<R>,
}

/// Linear contact and parallel bond, plus the effect `E` (`()` = baseline).
#[derive(Debug, Clone, Copy, PartialEq)]
#[cfg_attr(feature = "serde", derive(serde::Serialize, serde::Deserialize))]
#[cfg_attr(
    feature = "serde",
    serde(bound(
        serialize = "E: serde::Serialize",
        deserialize = "E: serde::de::DeserializeOwned"
    ))
)]
pub struct BondedParticleLaw<R: Real, E = ()> {
    /// Stages 1 and 2.
    pub contact: LinearContact<R>,
    /// Stage 3.
    pub bond: ParallelBond<R>,
    /// Stage 4.
    pub effect: E,
    tan_fa: R,
    inv_kratio: R,
    inv_pb_kratio: R,
}

impl<R: Real, E: EffectSet<R>> BondedParticleLaw<R, E> {
    /// The law with the effect type `E` built from a run's effect values.
    pub fn with_values(contact: LinearContact<R>, bond: ParallelBond<R>, v: &EffectValues) -> Self {
        Self::new(contact, bond, E::from_values(v))
    }
}

impl<R: Real, E: Effect<R>> BondedParticleLaw<R, E> {
    /// Composes the law; derived constants are computed here, once per run.
    pub fn new(contact: LinearContact<R>, bond: ParallelBond<R>, effect: E) -> Self {
        BondedParticleLaw {
            contact,
            bond,
            effect,
            tan_fa: bond.tan_fa(),
            inv_kratio: R::ONE / contact.kratio,
            inv_pb_kratio: R::ONE / bond.pb_kratio,
        }
    }
}

impl<R: Real, E: Effect<R>> ContactLaw<R> for BondedParticleLaw<R, E> {
    type History = BondedHistory<R, E::State>;

    type Pair = BondedPair<R>;

    const USES_REDUCED_MASS: bool = false;

    #[inline(always)]
    fn pair(&self, ri: R, rj: R) -> BondedPair<R> {
        let inv_sum = R::ONE / (ri + rj);
        let (kn, ks) = self
            .contact
            .stiffness_with(ri, rj, inv_sum, self.inv_kratio);
        BondedPair {
            kn,
            ks,
            section: self.bond.section_with(ri, rj, inv_sum, self.inv_pb_kratio),
        }
    }

    #[inline(always)]
    fn interact_with(
        &self,
        p: &BondedPair<R>,
        k: &Kinematics<R>,
        h: &mut Self::History,
        dt: R,
    ) -> Interaction<R> {
        let (kn, ks) = (p.kn, p.ks);
        let base = if k.gap < R::ZERO {
            self.contact.normal(kn, k)
        } else {
            R::ZERO
        };
        let cemented = h.bond.status != BondStatus::None;
        let normal = self.effect.normal(k, kn, base, cemented, &mut h.effect, dt);
        let shear = if k.gap < R::ZERO || normal > R::ZERO {
            self.contact.tangential(ks, k, &mut h.fs, normal, dt)
        } else {
            h.fs = R::ZERO;
            R::ZERO
        };
        let b = &mut h.bond;
        if b.status == BondStatus::Intact {
            let s = &p.section;
            self.bond.load(s, k, b, dt);
            let (ten, coh) = self.effect.strength(k, b.ten, b.coh);
            let check = BondCheck {
                pb: &self.bond,
                tan_fa: self.tan_fa,
                section: s,
                stress: self.bond.stress(s, b),
                ten,
                coh,
            };
            let status = match self.effect.failure(&check, b, &mut h.effect) {
                Some(status) => status,
                None => check.brittle(&check.stress),
            };
            if status != BondStatus::Intact {
                b.status = status;
                b.fn_ = R::ZERO;
                b.fs = R::ZERO;
                b.m = R::ZERO;
            }
        }
        let mut out = assemble(k, normal + b.fn_, shear + b.fs);
        out.torque_i += b.m;
        out.torque_j -= b.m;
        let c = ContactForce { kn, ks, normal };
        self.effect.extras(k, &c, &mut out, &mut h.effect, dt);
        out
    }

    #[inline(always)]
    fn cohesive(h: &Self::History) -> bool {
        h.bond.status == BondStatus::Intact || E::holds(&h.effect)
    }

    #[inline(always)]
    fn separated(h: &mut Self::History) {
        h.fs = R::ZERO;
        E::separated(&mut h.effect);
    }

    #[inline(always)]
    fn retain(h: &Self::History) -> bool {
        h.bond.status != BondStatus::None
    }

    fn stiffness(&self, k: &Kinematics<R>, h: &Self::History) -> PairStiffness<R> {
        let (kn, ks) = self.contact.stiffness(k.ri, k.rj);
        let mut p = PairStiffness {
            translational: kn + ks,
            rotational_i: ks * k.ri * k.ri,
            rotational_j: ks * k.rj * k.rj,
        };
        if h.bond.status == BondStatus::Intact {
            let s = self.bond.section(k.ri, k.rj);
            p.translational += (s.kn + s.ks) * s.area;
            p.rotational_i += s.kn * s.inertia + s.ks * s.area * k.ri * k.ri;
            p.rotational_j += s.kn * s.inertia + s.ks * s.area * k.rj * k.rj;
        }
        self.effect.stiffness(k, ks, &mut p);
        p
    }

    fn energy(&self, k: &Kinematics<R>, h: &Self::History) -> R {
        let (kn, ks) = self.contact.stiffness(k.ri, k.rj);
        let contact = if k.gap < R::ZERO {
            R::HALF * (kn * k.gap * k.gap + h.fs * h.fs / ks)
        } else {
            R::ZERO
        };
        let bond = self.bond.energy(&self.bond.section(k.ri, k.rj), &h.bond);
        contact + bond + self.effect.energy(k, ks, &h.effect)
    }

    fn bond_status(h: &Self::History) -> BondStatus {
        h.bond.status
    }

    fn install_bond(&self, _k: &Kinematics<R>, h: &mut Self::History, u: R) -> bool {
        let mut b = self.bond.install();
        if !self.effect.install(&mut b, u) {
            return false;
        }
        h.bond = b;
        true
    }
}
