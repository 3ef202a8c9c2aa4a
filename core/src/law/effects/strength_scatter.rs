//! `strength_scatter`: a spread of bond strengths (cement of uneven quality).
//!
//! Physics: real cement bridges differ in size and quality, so their strengths spread around
//! the mean; weak bonds break early and start cracks before the mean strength is reached. At
//! installation each bond's tensile strength and cohesion are multiplied by one factor drawn
//! from a lognormal distribution of mean 1 and coefficient of variation `cv` (so the mean
//! strengths are the model's `pb_ten` and `pb_coh`, and no strength is negative):
//! `factor = exp(mu + sigma z)`, `sigma^2 = ln(1 + cv^2)`, `mu = -sigma^2 / 2`, `z` standard
//! normal (Box-Muller from two draws derived from the pair's installation draw).
//!
//! Value `cv`: coefficient of variation of the bond strengths; unit `-`; accepted [0, 2];
//! useful 0.1 to 0.6 (0 = every bond has the model's strengths, the baseline).

use super::{derive_uniform, Effect, EffectInfo, Registered};
use crate::law::parallel_bond::Bond;
use crate::real::Real;

/// Strength scatter with coefficient of variation `cv`.
#[derive(Debug, Clone, Copy, PartialEq)]
pub struct StrengthScatter<R: Real> {
    /// Coefficient of variation of the bond strengths.
    pub cv: R,
}

/// Salts of the two draws (any constants, fixed so runs repeat).
const SALT_1: u64 = 0x5ca7_7e71;
const SALT_2: u64 = 0x5ca7_7e72;

impl<R: Real> StrengthScatter<R> {
    /// The strength factor of the bond whose installation draw is `u`.
    pub fn factor(&self, u: f64) -> f64 {
        let cv = self.cv.f64();
        let var = libm::log(1.0 + cv * cv);
        let u1 = 1.0 - derive_uniform(u, SALT_1); // (0, 1]: ln stays finite
        let u2 = derive_uniform(u, SALT_2);
        let z = libm::sqrt(-2.0 * libm::log(u1)) * libm::cos(2.0 * core::f64::consts::PI * u2);
        libm::exp(-0.5 * var + libm::sqrt(var) * z)
    }
}

impl<R: Real> Effect<R> for StrengthScatter<R> {
    type State = ();

    #[inline(always)]
    fn install(&self, bond: &mut Bond<R>, u: R) -> bool {
        if self.cv != R::ZERO {
            let f = R::of(self.factor(u.f64()));
            bond.ten *= f;
            bond.coh *= f;
        }
        true
    }
}

impl<R: Real> Registered<R> for StrengthScatter<R> {
    const INFO: EffectInfo = EffectInfo {
        meaning: "spread of bond strengths: each bond's pb_ten and pb_coh are scaled by a lognormal factor of mean 1 and this coefficient of variation",
        unit: "-",
        min: 0.0,
        max: 2.0,
        useful: "0.1 to 0.6",
        useful_max: 0.6,
        symptom: "damage starts early and the peak is rounded instead of sharp: the cement's strength varies from contact to contact",
    };

    fn from_value(v: f64) -> Self {
        StrengthScatter { cv: R::of(v) }
    }
}
