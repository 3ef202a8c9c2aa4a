//! The linear parallel bond of Potyondy & Cundall (2004), PFC's `linearpbond` cement.
//!
//! A bond is an elastic beam of radius `R = pb_rmul * min(ri, rj)` glued across the contact,
//! in parallel with the linear contact. In 2D at unit thickness `t` its area is `A = 2 R t` and
//! its second moment `I = (2/3) R^3 t`. Its stiffnesses per unit area are
//! `kn = pb_emod / L` (`L = ri + rj`) and `ks = kn / pb_kratio`. The bond is installed stress
//! free; its normal force, shear force and moment then grow incrementally with the relative
//! motion. It breaks in tension when `-Fn/A + |M| R / I >= pb_ten`, otherwise in shear when
//! `|Fs| / A >= pb_coh + (Fn/A) tan(pb_fa)` (Fn compressive positive), and from then on
//! carries nothing.

use super::{BondStatus, Kinematics};
use crate::body::THICKNESS;
use crate::real::Real;

/// Bond parameters, in PFC's names and SI units.
#[derive(Debug, Clone, Copy, PartialEq)]
#[cfg_attr(feature = "serde", derive(serde::Serialize, serde::Deserialize))]
#[cfg_attr(feature = "serde", serde(bound = ""))]
pub struct ParallelBond<R: Real> {
    /// Bond effective modulus, Pa.
    pub pb_emod: R,
    /// Bond normal-to-shear stiffness ratio.
    pub pb_kratio: R,
    /// Bond radius multiplier.
    pub pb_rmul: R,
    /// Tensile strength, Pa.
    pub pb_ten: R,
    /// Cohesion, Pa.
    pub pb_coh: R,
    /// Friction angle of the shear strength, degrees.
    pub pb_fa: R,
}

/// The cement of one contact: its state, its forces and its own strengths.
#[derive(Debug, Clone, Copy, Default, PartialEq)]
#[cfg_attr(feature = "serde", derive(serde::Serialize, serde::Deserialize))]
#[cfg_attr(feature = "serde", serde(bound = ""))]
pub struct Bond<R: Real> {
    /// Intact, broken (and how), or never bonded.
    pub status: BondStatus,
    /// Normal force, compression positive, N.
    pub fn_: R,
    /// Shear force on `i` along `t`, N.
    pub fs: R,
    /// Moment on `i`, N m.
    pub m: R,
    /// This bond's tensile strength, Pa (the law's `pb_ten` unless an effect scatters it).
    pub ten: R,
    /// This bond's cohesion, Pa.
    pub coh: R,
}

/// Geometry and stiffness of a bond between radii `ri` and `rj`.
#[derive(Debug, Clone, Copy, Default)]
pub struct BondSection<R: Real> {
    /// Bond radius, m.
    pub radius: R,
    /// Area, m^2.
    pub area: R,
    /// Second moment of area, m^4.
    pub inertia: R,
    /// Normal stiffness per unit area, Pa/m.
    pub kn: R,
    /// Shear stiffness per unit area, Pa/m.
    pub ks: R,
    /// 1 / area, 1/m^2.
    pub inv_area: R,
    /// radius / inertia, 1/m^3 (peak bending stress per unit moment).
    pub r_over_i: R,
}

/// Stresses in a bond, used by the failure check and by effects that yield.
#[derive(Debug, Clone, Copy)]
pub struct BondStress<R: Real> {
    /// Peak tensile stress (tension positive), Pa.
    pub tension: R,
    /// Shear stress magnitude, Pa.
    pub shear: R,
    /// Normal stress (compression positive), Pa.
    pub normal: R,
}

impl<R: Real> ParallelBond<R> {
    /// The bond's section between two radii.
    #[inline]
    pub fn section(&self, ri: R, rj: R) -> BondSection<R> {
        self.section_with(ri, rj, R::ONE / (ri + rj), R::ONE / self.pb_kratio)
    }

    /// The section from `1 / (ri + rj)` and `1 / pb_kratio` precomputed by the caller.
    #[inline(always)]
    pub fn section_with(&self, ri: R, rj: R, inv_sum: R, inv_kratio: R) -> BondSection<R> {
        let radius = self.pb_rmul * ri.min(rj);
        let t = R::of(THICKNESS);
        let kn = self.pb_emod * inv_sum;
        let inv_r = R::ONE / radius;
        BondSection {
            radius,
            area: R::TWO * radius * t,
            inertia: R::of(2.0 / 3.0) * radius * radius * radius * t,
            kn,
            ks: kn * inv_kratio,
            inv_area: R::HALF * inv_r / t,
            r_over_i: R::of(1.5) * inv_r * inv_r / t,
        }
    }

    /// A new intact, stress-free bond with the law's strengths.
    pub fn install(&self) -> Bond<R> {
        Bond {
            status: BondStatus::Intact,
            ten: self.pb_ten,
            coh: self.pb_coh,
            ..Bond::default()
        }
    }

    /// Advances the bond's forces by one step of relative motion (elastic trial).
    #[inline(always)]
    pub fn load(&self, s: &BondSection<R>, k: &Kinematics<R>, b: &mut Bond<R>, dt: R) {
        b.fn_ -= s.kn * s.area * k.vn * dt;
        b.fs += s.ks * s.area * k.vs * dt;
        b.m += s.kn * s.inertia * k.dspin * dt;
    }

    /// The stresses the bond carries now.
    #[inline(always)]
    pub fn stress(&self, s: &BondSection<R>, b: &Bond<R>) -> BondStress<R> {
        let normal = b.fn_ * s.inv_area;
        BondStress {
            tension: -normal + b.m.abs() * s.r_over_i,
            shear: b.fs.abs() * s.inv_area,
            normal,
        }
    }

    /// `tan(pb_fa)`, which the law computes once per run rather than once per contact.
    pub fn tan_fa(&self) -> R {
        (self.pb_fa * R::PI / R::of(180.0)).tan()
    }

    /// The brittle failure check: which way the bond breaks under `st`, if it does.
    #[inline(always)]
    pub fn failure(&self, b: &Bond<R>, st: &BondStress<R>, tan_fa: R) -> BondStatus {
        self.failure_at(st, b.ten, b.coh, tan_fa)
    }

    /// The brittle failure check against the strengths `ten` and `coh` (Pa), which an effect
    /// may have changed for this step (for example with the loading rate).
    #[inline(always)]
    pub fn failure_at(&self, st: &BondStress<R>, ten: R, coh: R, tan_fa: R) -> BondStatus {
        let shear_strength = coh + st.normal * tan_fa;
        if st.tension >= ten {
            BondStatus::BrokenTension
        } else if st.shear >= shear_strength {
            BondStatus::BrokenShear
        } else {
            BondStatus::Intact
        }
    }

    /// Elastic energy stored in the bond, J.
    #[inline]
    pub fn energy(&self, s: &BondSection<R>, b: &Bond<R>) -> R {
        if b.status != BondStatus::Intact {
            return R::ZERO;
        }
        R::HALF
            * (b.fn_ * b.fn_ / (s.kn * s.area)
                + b.fs * b.fs / (s.ks * s.area)
                + b.m * b.m / (s.kn * s.inertia))
    }
}
