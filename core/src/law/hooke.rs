//! Unbonded spring-dashpot contact, LAMMPS `gran/hooke/history` (the peer benchmark's law).
//!
//! Constant `kn`, `kt`; normal dashpot `m_eff * gamma_n * vn`; tangential spring with Coulomb
//! limit `mu |Fn|` and no tangential dashpot. Like LAMMPS the normal force is not clipped at
//! zero, so a fast separation can pull briefly. Walls use the same law with `m_eff` the disk's
//! mass and the wall's own `kn`, `ks`, `fric`.

use super::linear::assemble;
use super::{ContactLaw, Interaction, Kinematics, PairStiffness};
use crate::body::WallContactParams;
use crate::real::Real;

/// Parameters of the spring-dashpot law.
#[derive(Debug, Clone, Copy, PartialEq)]
#[cfg_attr(feature = "serde", derive(serde::Serialize, serde::Deserialize))]
#[cfg_attr(feature = "serde", serde(bound = ""))]
pub struct HookeContact<R: Real> {
    /// Normal stiffness, N/m.
    pub kn: R,
    /// Tangential stiffness, N/m.
    pub kt: R,
    /// Normal damping rate, 1/s (force = m_eff gamma_n vn).
    pub gamma_n: R,
    /// Friction coefficient.
    pub mu: R,
}

#[inline(always)]
fn spring_dashpot<R: Real>(
    kn: R,
    kt: R,
    mu: R,
    gamma_n: R,
    k: &Kinematics<R>,
    fs: &mut R,
    dt: R,
) -> Interaction<R> {
    let normal = -kn * k.gap - k.m_eff * gamma_n * k.vn;
    let trial = *fs + kt * k.vs * dt;
    let limit = mu * normal.abs();
    *fs = trial.max(-limit).min(limit);
    assemble(k, normal, *fs)
}

impl<R: Real> ContactLaw<R> for HookeContact<R> {
    type History = R;
    // The Hooke law's constants are the law's own: nothing depends on the radii.
    type Pair = ();

    #[inline(always)]
    fn pair(&self, _ri: R, _rj: R) {}

    #[inline(always)]
    fn interact_with(&self, _: &(), k: &Kinematics<R>, fs: &mut R, dt: R) -> Interaction<R> {
        spring_dashpot(self.kn, self.kt, self.mu, self.gamma_n, k, fs, dt)
    }

    #[inline(always)]
    fn cohesive(_: &R) -> bool {
        false
    }

    #[inline(always)]
    fn separated(fs: &mut R) {
        *fs = R::ZERO;
    }

    #[inline(always)]
    fn wall(
        &self,
        w: &WallContactParams<R>,
        k: &Kinematics<R>,
        fs: &mut R,
        dt: R,
    ) -> Interaction<R> {
        if k.gap >= R::ZERO {
            *fs = R::ZERO;
            return Interaction::default();
        }
        spring_dashpot(w.kn, w.ks, w.fric, self.gamma_n, k, fs, dt)
    }

    fn stiffness(&self, k: &Kinematics<R>, _: &R) -> PairStiffness<R> {
        PairStiffness {
            translational: self.kn + self.kt,
            rotational_i: self.kt * k.ri * k.ri,
            rotational_j: self.kt * k.rj * k.rj,
        }
    }

    fn energy(&self, k: &Kinematics<R>, fs: &R) -> R {
        if k.gap < R::ZERO {
            R::HALF * (self.kn * k.gap * k.gap + *fs * *fs / self.kt)
        } else {
            R::ZERO
        }
    }
}
