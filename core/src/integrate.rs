//! Explicit central-difference integration with PFC local damping, and the critical time step.
//!
//! Velocities live at half steps: `v(t + dt/2) = v(t - dt/2) + (F + Fd) / m dt`, then
//! `x(t + dt) = x(t) + v(t + dt/2) dt`. Local damping (PFC's, coefficient `alpha`, 0.7 by
//! default) opposes each velocity component with `alpha |F|`: it removes kinetic energy where a
//! disk accelerates, not where it moves steadily, which is what a quasi-static test wants.

use crate::body::Disk;
use crate::real::{v2, Real, Vector, V2};

/// PFC's default local damping coefficient.
pub const DEFAULT_LOCAL_DAMPING: f64 = 0.7;
/// PFC's customary safety factor on the critical time step.
pub const DEFAULT_SAFETY: f64 = 0.8;

/// `alpha |f| sign(v)`, with `sign(0) = 0` as in PFC.
#[inline(always)]
fn damp<R: Real>(f: R, v: R, alpha: R) -> R {
    // Written as selects, not branches: a velocity's sign is unpredictable, and mispredicted
    // branches here cost a tenth of a step.
    let s = R::ONE.copysign(v);
    let s = if v == R::ZERO { R::ZERO } else { s };
    f - alpha * f.abs() * s
}

/// Advances one disk by `dt` under force `f` and torque `m`; returns its displacement.
#[inline(always)]
pub fn advance<R: Real>(d: &mut Disk<R>, f: V2<R>, m: R, alpha: R, dt: R) -> V2<R> {
    let fd = v2(damp(f.x(), d.vel.x(), alpha), damp(f.y(), d.vel.y(), alpha));
    let md = damp(m, d.spin, alpha);
    d.vel += fd * (d.inv_mass * dt);
    d.spin += md * d.inv_inertia * dt;
    let dx = d.vel * dt;
    d.displace(dx);
    d.rot += d.spin * dt;
    dx
}

/// The critical time step of one body: `min(sqrt(m / k_tran), sqrt(I / k_rot))`.
#[inline]
pub fn body_critical_dt<R: Real>(d: &Disk<R>, k_tran: R, k_rot: R) -> R {
    let mut dt = R::MAX;
    if k_tran > R::ZERO {
        dt = dt.min((R::ONE / (d.inv_mass * k_tran)).sqrt());
    }
    if k_rot > R::ZERO {
        dt = dt.min((R::ONE / (d.inv_inertia * k_rot)).sqrt());
    }
    dt
}
