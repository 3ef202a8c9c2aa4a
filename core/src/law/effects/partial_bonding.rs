//! `partial_bonding`: poor cementation, some grain contacts left without cement.
//!
//! Physics: in a poorly cemented sandstone not every grain contact is cemented. At bond
//! installation each candidate contact is left unbonded with probability `f`, decided by the
//! pair's own installation draw (so the same seed leaves the same contacts unbonded, whatever
//! the order of installation). The number of bonds made out of `n` candidates is binomial,
//! mean `(1 - f) n`, standard deviation `sqrt(n f (1 - f))`.
//!
//! Value `f`: fraction of contacts left unbonded at installation; unit `-`; accepted [0, 1]
//! (1 = no cement at all); useful 0.05 to 0.5 (0 = all bonded, the baseline).

use super::{Effect, EffectInfo, Registered};
use crate::law::parallel_bond::Bond;
use crate::real::Real;

/// Partial bonding with unbonded fraction `fraction`.
#[derive(Debug, Clone, Copy, PartialEq)]
pub struct PartialBonding<R: Real> {
    /// Fraction of candidate contacts left unbonded.
    pub fraction: R,
}

impl<R: Real> Effect<R> for PartialBonding<R> {
    type State = ();

    #[inline(always)]
    fn install(&self, _bond: &mut Bond<R>, u: R) -> bool {
        u >= self.fraction
    }
}

impl<R: Real> Registered<R> for PartialBonding<R> {
    const INFO: EffectInfo = EffectInfo {
        meaning: "poor cementation: this fraction of the candidate contacts is left unbonded at installation (0 = all bonded)",
        unit: "-",
        min: 0.0,
        max: 1.0,
        useful: "0.05 to 0.5",
        useful_max: 0.5,
        symptom: "the rock is weaker at low confinement and more ductile than its stiffness suggests: part of the grain contacts were never cemented",
    };

    fn from_value(v: f64) -> Self {
        PartialBonding { fraction: R::of(v) }
    }
}
