//! `rolling`: rolling resistance at contacts (PFC's rolling-resistance linear model, `rr_fric`).
//!
//! Physics: angular grains and contacts of finite width resist the relative rotation of two
//! touching disks. The contact carries a rolling moment that grows elastically with the
//! relative rotation, `dM = -kr dtheta` with the rolling stiffness `kr = ks R_bar^2`
//! (`R_bar = ri rj / (ri + rj)`, `ks` the contact's shear stiffness), and slips at the limit
//! `|M| = mu_r R_bar Fn`, `Fn` the contact's normal force: an elastic-perfectly-plastic spring,
//! whose loop between relative rotations `+-theta_a` encloses `4 M_lim (theta_a - M_lim / kr)`.
//! The moment is forgotten when the surfaces part.
//!
//! Value `mu_r`: rolling friction coefficient; unit `-`; accepted [0, 1]; useful 0.05 to 0.5
//! (0 = disks roll freely, the baseline).

use super::{ContactForce, Effect, EffectInfo, Registered};
use crate::law::{Interaction, Kinematics, PairStiffness};
use crate::real::Real;

/// Rolling resistance with coefficient `mu_r`.
#[derive(Debug, Clone, Copy, PartialEq)]
pub struct RollingResistance<R: Real> {
    /// Rolling friction coefficient.
    pub mu_r: R,
}

/// The rolling moment a contact carries.
#[derive(Debug, Clone, Copy, Default, PartialEq)]
#[cfg_attr(feature = "serde", derive(serde::Serialize, serde::Deserialize))]
#[cfg_attr(feature = "serde", serde(bound = ""))]
pub struct RollingState<R: Real> {
    /// Rolling moment on `i`, N m (on `j` it is the opposite).
    pub m: R,
}

/// `R_bar = ri rj / (ri + rj)`, m.
#[inline(always)]
fn r_bar<R: Real>(k: &Kinematics<R>) -> R {
    k.ri * k.rj / (k.ri + k.rj)
}

impl<R: Real> Effect<R> for RollingResistance<R> {
    type State = RollingState<R>;

    #[inline(always)]
    fn extras(
        &self,
        k: &Kinematics<R>,
        c: &ContactForce<R>,
        out: &mut Interaction<R>,
        st: &mut RollingState<R>,
        dt: R,
    ) {
        if self.mu_r == R::ZERO {
            return;
        }
        if c.normal <= R::ZERO {
            st.m = R::ZERO;
            return;
        }
        let rb = r_bar(k);
        let limit = self.mu_r * rb * c.normal;
        let trial = st.m + c.ks * rb * rb * k.dspin * dt;
        st.m = trial.max(-limit).min(limit);
        out.torque_i += st.m;
        out.torque_j -= st.m;
    }

    #[inline(always)]
    fn separated(st: &mut RollingState<R>) {
        st.m = R::ZERO;
    }

    fn stiffness(&self, k: &Kinematics<R>, ks: R, p: &mut PairStiffness<R>) {
        if self.mu_r > R::ZERO && k.gap < R::ZERO {
            let rb = r_bar(k);
            p.rotational_i += ks * rb * rb;
            p.rotational_j += ks * rb * rb;
        }
    }

    /// The moment spring's stored energy `M^2 / (2 kr)`, `kr = ks R_bar^2`: only the elastic
    /// part of the moment is held (what slipped at the limit was dissipated), and a parted
    /// contact holds none because `separated` zeroed its moment.
    fn energy(&self, k: &Kinematics<R>, ks: R, st: &RollingState<R>) -> R {
        if st.m == R::ZERO {
            return R::ZERO;
        }
        let rb = r_bar(k);
        R::HALF * st.m * st.m / (ks * rb * rb)
    }
}

impl<R: Real> Registered<R> for RollingResistance<R> {
    const INFO: EffectInfo = EffectInfo {
        meaning: "rolling resistance: touching disks resist relative rotation with a moment of at most this coefficient x R_bar x normal force",
        unit: "-",
        min: 0.0,
        max: 1.0,
        useful: "0.05 to 0.5",
        useful_max: 0.5,
        symptom: "the residual strength stays high and the specimen dilates as it shears: grains resist rolling over each other once the cement is broken",
    };

    fn from_value(v: f64) -> Self {
        RollingResistance { mu_r: R::of(v) }
    }
}
