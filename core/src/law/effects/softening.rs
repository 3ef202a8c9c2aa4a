//! `softening`: gradual bond yielding after the strength is reached, instead of brittle
//! failure (the reference study's softening parameter, after Potyondy's soft-bond model).
//!
//! Physics: the bond is elastic up to its strength. From there its forces follow a linear
//! softening branch down to zero over a further displacement of `softening` times the
//! elastic displacement at peak, and only then does the bond break. Unloading and reloading
//! on the way are elastic with the damaged stiffness (back towards the origin). In pure
//! tension the force-displacement curve is the triangle of peak `F = pb_ten A` at `d_peak`,
//! ending at `(1 + softening) d_peak`; the work spent breaking the bond is its area,
//! `F d_peak (1 + softening) / 2`, `1 + softening` times the brittle bond's.
//!
//! Formally: with the stress ratio `r = max(tension / pb_ten, shear / (pb_coh + sigma
//! tan pb_fa))` of the undamaged (elastic) forces and `kappa` its largest value so far, the
//! bond carries `keep(kappa) = (1 + s - kappa) / (s kappa)` of its undamaged forces once
//! `kappa > 1`, and breaks (in the mode of the larger ratio) when `keep` reaches 0.
//!
//! Value `s`: softening displacement / elastic displacement at peak; unit `-`; accepted
//! [0, 20]; useful 0.5 to 5 (0 = brittle, the baseline).

use super::{BondCheck, Effect, EffectInfo, Registered};
use crate::law::parallel_bond::Bond;
use crate::law::BondStatus;
use crate::real::Real;

/// Bond softening with softening ratio `s`.
#[derive(Debug, Clone, Copy, PartialEq)]
pub struct BondSoftening<R: Real> {
    /// Softening displacement as a multiple of the elastic displacement at peak.
    pub s: R,
}

/// A softening bond's memory: the largest stress ratio reached and the undamaged forces.
#[derive(Debug, Clone, Copy, Default, PartialEq)]
#[cfg_attr(feature = "serde", derive(serde::Serialize, serde::Deserialize))]
#[cfg_attr(feature = "serde", serde(bound = ""))]
pub struct SofteningState<R: Real> {
    /// Largest stress ratio so far once past 1; 0 while the bond has never yielded.
    pub kappa: R,
    /// Undamaged normal force, N.
    pub fn0: R,
    /// Undamaged shear force, N.
    pub fs0: R,
    /// Undamaged moment, N m.
    pub m0: R,
}

impl<R: Real> BondSoftening<R> {
    /// The fraction of the undamaged forces a bond that reached ratio `kappa` carries.
    #[inline(always)]
    pub fn keep(&self, kappa: R) -> R {
        (R::ONE + self.s - kappa) / (self.s * kappa)
    }
}

/// The stress ratio of `st` against the strengths of `c`, and the mode it would break in.
#[inline(always)]
fn ratio<R: Real>(
    c: &BondCheck<'_, R>,
    st: &crate::law::parallel_bond::BondStress<R>,
) -> (R, BondStatus) {
    let rt = st.tension / c.ten;
    let shear_strength = c.coh + st.normal * c.tan_fa;
    let rs = if shear_strength > R::ZERO {
        st.shear / shear_strength
    } else {
        R::MAX
    };
    if rt >= rs {
        (rt, BondStatus::BrokenTension)
    } else {
        (rs, BondStatus::BrokenShear)
    }
}

impl<R: Real> Effect<R> for BondSoftening<R> {
    type State = SofteningState<R>;

    #[inline(always)]
    fn failure(
        &self,
        c: &BondCheck<'_, R>,
        b: &mut Bond<R>,
        st: &mut SofteningState<R>,
    ) -> Option<BondStatus> {
        if self.s == R::ZERO {
            return None;
        }
        let (r, mode) = if st.kappa == R::ZERO {
            // Never yielded: the bond's forces are the undamaged ones.
            let (r, mode) = ratio(c, &c.stress);
            if r < R::ONE {
                return Some(BondStatus::Intact);
            }
            st.fn0 = b.fn_;
            st.fs0 = b.fs;
            st.m0 = b.m;
            (r, mode)
        } else {
            // This step's elastic increment is what `load` added to the damaged forces.
            let keep = self.keep(st.kappa);
            st.fn0 += b.fn_ - keep * st.fn0;
            st.fs0 += b.fs - keep * st.fs0;
            st.m0 += b.m - keep * st.m0;
            let undamaged = Bond {
                fn_: st.fn0,
                fs: st.fs0,
                m: st.m0,
                ..*b
            };
            ratio(c, &c.pb.stress(c.section, &undamaged))
        };
        st.kappa = st.kappa.max(r);
        let keep = self.keep(st.kappa);
        if keep <= R::ZERO {
            return Some(mode);
        }
        b.fn_ = keep * st.fn0;
        b.fs = keep * st.fs0;
        b.m = keep * st.m0;
        Some(BondStatus::Intact)
    }
}

impl<R: Real> Registered<R> for BondSoftening<R> {
    const INFO: EffectInfo = EffectInfo {
        meaning: "gradual bond yielding: after the peak the bond force falls linearly to 0 over this multiple of the elastic displacement at peak, then the bond breaks (0 = brittle)",
        unit: "-",
        min: 0.0,
        max: 20.0,
        useful: "0.5 to 5",
        useful_max: 5.0,
        symptom: "the specimen keeps carrying load after the peak and weakens gradually instead of dropping at once: the cement yields before it breaks",
    };

    fn from_value(v: f64) -> Self {
        BondSoftening { s: R::of(v) }
    }
}
