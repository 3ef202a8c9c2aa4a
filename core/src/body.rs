//! Disks and wall segments: the bodies the integrator moves.
//!
//! PFC2D conventions: a disk is a cylinder of unit thickness (`t = 1 m`), so its mass is
//! `rho * pi * r^2` and its moment of inertia `m r^2 / 2`. Positions are stored as a
//! compensated pair (`pos + pos_lo`) so that f32 runs keep the tiny per-step motion of a
//! quasi-static test instead of rounding it away (docs/precision.md: f32 spacing near 0.1 m is
//! about 7e-9 m, a disk moves about 1e-8 m per step).

use crate::real::{v2, Real, Vector, V2};

/// Thickness of every 2D body, in metres (PFC2D's unit-thickness convention).
pub const THICKNESS: f64 = 1.0;

/// One disk.
#[derive(Debug, Clone, Copy, Default, PartialEq)]
#[cfg_attr(feature = "serde", derive(serde::Serialize, serde::Deserialize))]
#[cfg_attr(feature = "serde", serde(bound = ""))]
// Aligned so that the fields the contact kernel reads, which come first (64 bytes in f64, 32 in
// f32), sit in one cache line: unaligned, most disks' hot part straddled two lines, and the
// contact pass's load of its second disk was its most expensive instruction.
#[repr(C, align(64))]
pub struct Disk<R: Real> {
    /// Centre (high part), m.
    pub pos: V2<R>,
    /// Centre (low part: the rounding error of `pos`), m.
    pub pos_lo: V2<R>,
    /// Velocity at the last half step, m/s.
    pub vel: V2<R>,
    /// Angular velocity at the last half step, rad/s (counter-clockwise positive).
    pub spin: R,
    /// Radius, m.
    pub radius: R,
    /// Rotation angle accumulated since creation, rad.
    pub rot: R,
    /// 1 / mass, 1/kg (0 for a disk held fixed).
    pub inv_mass: R,
    /// 1 / moment of inertia, 1/(kg m^2).
    pub inv_inertia: R,
    /// A force applied from outside every step (pressure boundaries), N.
    pub applied: V2<R>,
}

impl<R: Real> Disk<R> {
    /// What a step carries over to the next (centre in both parts, velocity, spin, rotation):
    /// the values whose bits a determinism check compares.
    pub fn state(&self) -> [R; 8] {
        [
            self.pos.x(),
            self.pos.y(),
            self.pos_lo.x(),
            self.pos_lo.y(),
            self.vel.x(),
            self.vel.y(),
            self.spin,
            self.rot,
        ]
    }

    /// A disk at rest of radius `r` and density `rho` (kg/m^3) at unit thickness.
    pub fn new(pos: V2<R>, radius: R, density: R) -> Self {
        let mass = density * R::PI * radius * radius * R::of(THICKNESS);
        let inertia = R::HALF * mass * radius * radius;
        Disk {
            pos,
            pos_lo: V2::<R>::ZERO,
            vel: V2::<R>::ZERO,
            rot: R::ZERO,
            spin: R::ZERO,
            radius,
            inv_mass: R::ONE / mass,
            inv_inertia: R::ONE / inertia,
            applied: V2::<R>::ZERO,
        }
    }

    /// Mass, kg; 0 for a disk held fixed (it moves only as prescribed and takes no part in
    /// momentum or energy sums).
    #[inline]
    pub fn mass(&self) -> R {
        if self.inv_mass > R::ZERO {
            R::ONE / self.inv_mass
        } else {
            R::ZERO
        }
    }

    /// Moment of inertia, kg m^2; 0 for a disk whose rotation is held fixed.
    #[inline]
    pub fn inertia(&self) -> R {
        if self.inv_inertia > R::ZERO {
            R::ONE / self.inv_inertia
        } else {
            R::ZERO
        }
    }

    /// Centre in f64 (the compensated pair summed), m.
    #[inline]
    pub fn position_f64(&self) -> (f64, f64) {
        (
            self.pos.x().f64() + self.pos_lo.x().f64(),
            self.pos.y().f64() + self.pos_lo.y().f64(),
        )
    }

    /// Translational plus rotational kinetic energy, J.
    pub fn kinetic_energy(&self) -> R {
        R::HALF * (self.vel.length_squared() * self.mass() + self.spin * self.spin * self.inertia())
    }

    /// Moves the centre by `d`, keeping the rounding error in `pos_lo` (Kahan's two-sum).
    #[inline(always)]
    pub fn displace(&mut self, d: V2<R>) {
        two_sum::<R>(&mut self.pos, &mut self.pos_lo, d);
    }
}

/// Normal and tangential stiffness and friction of one wall (PFC's ball-wall linear contact).
#[derive(Debug, Clone, Copy, PartialEq)]
#[cfg_attr(feature = "serde", derive(serde::Serialize, serde::Deserialize))]
#[cfg_attr(feature = "serde", serde(bound = ""))]
pub struct WallContactParams<R: Real> {
    /// Normal stiffness, N/m.
    pub kn: R,
    /// Shear stiffness, N/m.
    pub ks: R,
    /// Friction coefficient.
    pub fric: R,
}

/// A rigid wall segment moving with imposed velocity; disks touch its front side only.
///
/// The front side is the left of the direction `a -> b`; a disk whose centre lies behind the
/// segment's line is not in contact. That is what keeps a box's disks inside.
#[derive(Debug, Clone, Copy, PartialEq)]
#[cfg_attr(feature = "serde", derive(serde::Serialize, serde::Deserialize))]
#[cfg_attr(feature = "serde", serde(bound = ""))]
pub struct Wall<R: Real> {
    /// First end, m.
    pub a: V2<R>,
    /// Second end, m.
    pub b: V2<R>,
    /// Imposed velocity, m/s.
    pub vel: V2<R>,
    /// Contact stiffness and friction.
    pub params: WallContactParams<R>,
    /// Total force the disks exert on this wall at the last step, N (for servos and stresses).
    pub force: V2<R>,
    /// Displacement since the last neighbour rebuild, m.
    pub(crate) moved: V2<R>,
    /// Rounding errors of `a` and `b` (compensated like disk centres: in f32 a platen's
    /// per-step move of 1e-8 m near y = 0.127 m would otherwise round to 1.5e-8 m).
    pub(crate) a_lo: V2<R>,
    pub(crate) b_lo: V2<R>,
}

impl<R: Real> Wall<R> {
    /// A wall from `a` to `b` (front side on the left), at rest.
    pub fn new(a: V2<R>, b: V2<R>, params: WallContactParams<R>) -> Self {
        Wall {
            a,
            b,
            vel: V2::<R>::ZERO,
            params,
            force: V2::<R>::ZERO,
            moved: V2::<R>::ZERO,
            a_lo: V2::<R>::ZERO,
            b_lo: V2::<R>::ZERO,
        }
    }

    /// Unit normal pointing to the front side.
    #[inline]
    pub fn normal(&self) -> V2<R> {
        let d = self.b - self.a;
        let l = d.length_squared().sqrt();
        d.perp() / l
    }

    /// Translates the wall (used by servos and platens between steps).
    #[inline]
    pub fn translate(&mut self, d: V2<R>) {
        two_sum::<R>(&mut self.a, &mut self.a_lo, d);
        two_sum::<R>(&mut self.b, &mut self.b_lo, d);
        self.moved += d;
    }

    /// From a disk centre `p + p_lo` to the closest point of the segment, and the signed
    /// distance of the centre from the wall's line (positive in front), both from compensated
    /// differences so that f32 keeps sub-ulp gaps.
    #[inline(always)]
    pub fn offset(&self, p: V2<R>, p_lo: V2<R>) -> (V2<R>, R) {
        let d = (self.b - self.a) + (self.b_lo - self.a_lo);
        let ap = (p - self.a) + (p_lo - self.a_lo);
        let l2 = d.length_squared();
        let s = (ap.dot(d) / l2).max(R::ZERO).min(R::ONE);
        (d * s - ap, d.perp_dot(ap) / l2.sqrt())
    }
}

/// `hi + lo += d`, keeping the rounding error of the sum in `lo` (Kahan's compensated sum).
#[inline(always)]
fn two_sum<R: Real>(hi: &mut V2<R>, lo: &mut V2<R>, d: V2<R>) {
    let y = d + *lo;
    let t = *hi + y;
    *lo = y - (t - *hi);
    *hi = t;
}

/// A disk-sized helper: the vector from `a` to `b` including the low parts, in precision `R`.
#[inline(always)]
pub(crate) fn branch<R: Real>(a: &Disk<R>, b: &Disk<R>) -> V2<R> {
    (b.pos - a.pos) + (b.pos_lo - a.pos_lo)
}

/// A point in precision `R` from f64 coordinates.
#[inline]
pub fn point<R: Real>(x: f64, y: f64) -> V2<R> {
    v2(R::of(x), R::of(y))
}
