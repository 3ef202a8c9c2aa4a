//! The loading frame: the four walls' indices, their stresses, and the servo that holds a
//! wall at a target stress.

use crate::lab::LabWorld;
use dem_core::prelude::*;

/// Fraction of the force error the servo removes per step (PFC's 0.5).
const SERVO_ALPHA: f64 = 0.5;

/// Wall indices.
pub(super) const BOTTOM: usize = 0;
pub(super) const RIGHT: usize = 1;
pub(super) const TOP: usize = 2;
pub(super) const LEFT: usize = 3;

/// The loading frame's servo: proportional-integral on each wall's stress. The proportional
/// part is PFC's (remove `SERVO_ALPHA` of the force error per step); the integral part supplies
/// the steady velocity a dilating specimen needs, which a proportional servo can only get from
/// a standing error. Its integrals are state and live in [`DriverState`].
pub(super) struct Frame {
    pub(super) kn: f64,
    pub(super) vmax: f64,
}

/// Per-step gain of the servo's integral part.
const SERVO_INTEGRAL: f64 = 2e-3;

impl Frame {
    /// Servo velocity of wall `k` (along its inward normal) for a target stress.
    #[allow(clippy::too_many_arguments)]
    pub(super) fn servo<R: Real, E: Effect<R>>(
        &self,
        integral: &mut [f64; 4],
        w: &LabWorld<R, E>,
        k: usize,
        target: f64,
        contacts: usize,
        dt: f64,
    ) -> f64 {
        let walls = w.walls();
        let (len, f) = match k {
            BOTTOM | TOP => (
                walls[RIGHT].a.x().f64() - walls[LEFT].a.x().f64(),
                walls[k].force.y().f64().abs(),
            ),
            _ => (
                walls[TOP].a.y().f64() - walls[BOTTOM].a.y().f64(),
                walls[k].force.x().f64().abs(),
            ),
        };
        let err = target * len - f;
        // Move in (positive) when the wall carries too little; none touching: approach.
        if contacts == 0 {
            integral[k] = 0.0;
            return self.vmax;
        }
        let p = SERVO_ALPHA * err / (self.kn * contacts as f64 * dt);
        integral[k] = (integral[k] + SERVO_INTEGRAL * p).clamp(-self.vmax, self.vmax);
        (p + integral[k]).clamp(-self.vmax, self.vmax)
    }
}

pub(super) fn inward<R: Real>(k: usize, v: f64) -> V2<R> {
    match k {
        BOTTOM => point::<R>(0.0, v),
        TOP => point::<R>(0.0, -v),
        LEFT => point::<R>(v, 0.0),
        _ => point::<R>(-v, 0.0),
    }
}

pub(super) fn wall_contact_counts<R: Real, E: Effect<R>>(w: &LabWorld<R, E>) -> [usize; 4] {
    let mut n = [0; 4];
    for wc in w.wall_contacts() {
        if wc.force.x() != R::ZERO || wc.force.y() != R::ZERO {
            n[wc.wall as usize] += 1;
        }
    }
    n
}

pub(super) fn stresses<R: Real, E: Effect<R>>(w: &LabWorld<R, E>) -> (f64, f64, f64, f64) {
    let walls = w.walls();
    let width = walls[RIGHT].a.x().f64() - walls[LEFT].a.x().f64();
    let height = walls[TOP].a.y().f64() - walls[BOTTOM].a.y().f64();
    let s1 = 0.5 * (walls[BOTTOM].force.y().f64().abs() + walls[TOP].force.y().f64().abs()) / width;
    let s3 =
        0.5 * (walls[LEFT].force.x().f64().abs() + walls[RIGHT].force.x().f64().abs()) / height;
    (s1, s3, width, height)
}
