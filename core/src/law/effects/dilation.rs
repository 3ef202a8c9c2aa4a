//! `dilation`: shear-induced dilation at cohesive contacts (the reference study's dilation
//! coefficient of the cohesive contacts).
//!
//! Physics: the surfaces of a cemented contact, and of the rough fracture a broken bond
//! leaves, ride up on their asperities when they shear, so shearing pushes the grains apart.
//! At a pair that is or was bonded, the contact acts as if its overlap were increased by
//! `tan(psi) |S|`, with `S` the shear displacement accumulated since the surfaces closed:
//! the normal force is `kn (overlap + tan(psi) |S|)`, and it keeps acting across a gap until
//! the gap exceeds `tan(psi) |S|`. When the surfaces part, `S` is forgotten (the asperities
//! disengage). Never-bonded contacts are not affected.
//!
//! Value `tan(psi)`: dilation coefficient, the ratio of dilatant normal displacement to shear
//! displacement; unit `-`; accepted [0, 1] (psi up to 45 degrees); useful 0.05 to 0.5
//! (0 = no dilation, the baseline).

use super::{Effect, EffectInfo, Registered};
use crate::law::Kinematics;
use crate::real::Real;

/// Shear dilation with coefficient `tan_psi`.
#[derive(Debug, Clone, Copy, PartialEq)]
pub struct ShearDilation<R: Real> {
    /// Dilation coefficient tan(psi).
    pub tan_psi: R,
}

/// The shear displacement a cohesive contact has accumulated since its surfaces closed.
#[derive(Debug, Clone, Copy, Default, PartialEq)]
#[cfg_attr(feature = "serde", derive(serde::Serialize, serde::Deserialize))]
#[cfg_attr(feature = "serde", serde(bound = ""))]
pub struct DilationState<R: Real> {
    /// Shear displacement of `j` relative to `i` along `t`, m.
    pub s: R,
}

impl<R: Real> Effect<R> for ShearDilation<R> {
    type State = DilationState<R>;

    #[inline(always)]
    fn normal(
        &self,
        k: &Kinematics<R>,
        kn: R,
        normal: R,
        cemented: bool,
        st: &mut DilationState<R>,
        dt: R,
    ) -> R {
        if self.tan_psi == R::ZERO || !cemented {
            return normal;
        }
        let s = st.s + k.vs * dt;
        let f = kn * (self.tan_psi * s.abs() - k.gap);
        if f <= R::ZERO {
            // Surfaces apart even with the dilated asperities: nothing to ride on.
            st.s = R::ZERO;
            return normal;
        }
        st.s = s;
        f
    }

    #[inline(always)]
    fn holds(st: &DilationState<R>) -> bool {
        st.s != R::ZERO
    }

    #[inline(always)]
    fn separated(st: &mut DilationState<R>) {
        st.s = R::ZERO;
    }
}

impl<R: Real> Registered<R> for ShearDilation<R> {
    const INFO: EffectInfo = EffectInfo {
        meaning: "shear dilation at bonded and broken-bond contacts: the normal force gains kn x this coefficient (tan psi) x the accumulated shear displacement",
        unit: "-",
        min: 0.0,
        max: 1.0,
        useful: "0.05 to 0.5",
        useful_max: 0.5,
        symptom: "the cemented specimen bulks as it shears before and at the peak, more than loose grains sliding on each other would explain",
    };

    fn from_value(v: f64) -> Self {
        ShearDilation { tan_psi: R::of(v) }
    }
}
