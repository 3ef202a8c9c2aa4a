//! `rate_strength`: rate-dependent bond strength (the worked example of
//! docs/adding-an-effect.md).
//!
//! Physics: weak rock and its cement are stronger when loaded faster, by a few per cent per
//! decade of strain rate at quasi-static rates (subcritical crack growth), more in the dynamic
//! range: the strength grows with the logarithm of the rate. Here each bond's strain rate is
//! its relative velocity over its length, `rate = sqrt(vn^2 + vs^2) / (ri + rj)`, and for
//! `rate > 0.02 /s` both strengths are multiplied by `1 + c ln(rate / 0.02 s^-1)`. The
//! reference sits below the bond rates of the model's quasi-static loading (measured: at
//! platen strain rates of 0.5 and 2 /s the peak rises as if the breaking bonds were loaded
//! at about a twelfth of the platen rate), so a test at another rate sees the law; below it
//! (bonds at rest, a specimen held) the strength is the model's, so nothing weakens at rest.
//!
//! Value `c`: strength increase per e-fold of strain rate above 0.02 /s; unit `-`; accepted
//! [0, 1]; useful 0.01 to 0.2 (0 = rate-independent, the baseline).

use super::{Effect, EffectInfo, Registered};
use crate::law::Kinematics;
use crate::real::Real;

/// Rate-dependent bond strength with coefficient `c`.
#[derive(Debug, Clone, Copy, PartialEq)]
pub struct RateStrength<R: Real> {
    /// Strength increase per e-fold of strain rate above the reference rate.
    pub c: R,
}

/// The reference strain rate, 1/s: below it the strength is the model's.
pub const REFERENCE_RATE: f64 = 0.02;

impl<R: Real> RateStrength<R> {
    /// The factor on both strengths at bond strain rate `rate` (1/s).
    pub fn factor(&self, rate: f64) -> f64 {
        if rate > REFERENCE_RATE {
            1.0 + self.c.f64() * libm::log(rate / REFERENCE_RATE)
        } else {
            1.0
        }
    }
}

impl<R: Real> Effect<R> for RateStrength<R> {
    type State = ();

    #[inline(always)]
    fn strength(&self, k: &Kinematics<R>, ten: R, coh: R) -> (R, R) {
        if self.c == R::ZERO {
            return (ten, coh);
        }
        let rate = (k.vn * k.vn + k.vs * k.vs).sqrt() / (k.ri + k.rj);
        let f = R::of(self.factor(rate.f64()));
        (ten * f, coh * f)
    }
}

impl<R: Real> Registered<R> for RateStrength<R> {
    const INFO: EffectInfo = EffectInfo {
        meaning: "rate-dependent bond strength: above a bond strain rate of 0.02/s both strengths grow by this coefficient x ln(rate / 0.02 s^-1)",
        unit: "-",
        min: 0.0,
        max: 1.0,
        useful: "0.01 to 0.2",
        useful_max: 0.2,
        symptom: "the measured strength depends on the loading rate: the cement is stronger when it is loaded faster",
    };

    fn from_value(v: f64) -> Self {
        RateStrength { c: R::of(v) }
    }
}
