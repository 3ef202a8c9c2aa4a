//! A measured curve that ends before its peak (the rule of [`crate::lab::peak`]): the
//! comparison leaves its `peak`, `post_peak` and `residual` stages and its peak strength and
//! strain out of the error, and the report says so in a note, since a largest stress so far
//! is no strength to fit.

use super::campaign::{CurveTest, Measured};
use super::{CurveComparison, STAGES};

/// The first stage left out of a curve whose peak was not reached (`peak`, and all after it).
const FIRST_LEFT_OUT: usize = 2;

/// Leaves out of `c` what a measured curve `m` without its peak cannot judge: the errors of
/// its peak and later stages (their points stay counted in `stage_points`), the peak
/// strength's and strain's errors, and those points' share of the test's error.
pub fn leave_out_unreached(m: &CurveTest, c: &mut CurveComparison) {
    if crate::lab::peak::reached(&m.strain, &m.q) {
        return;
    }
    for e in &mut c.stage_errors[FIRST_LEFT_OUT..] {
        *e = None;
    }
    let qp = m.q.iter().copied().fold(0.0f64, |a, q| a.max(q.abs()));
    let scale = if qp > 0.0 { qp } else { 1.0 };
    let (mut sum, mut n) = (0.0, 0usize);
    for ((&a, &q), &s) in c.aligned.iter().zip(&m.q).zip(&c.stage_of) {
        if s < FIRST_LEFT_OUT {
            sum += ((a - q) / scale).powi(2);
            n += 1;
        }
    }
    let error = (sum / n.max(1) as f64).sqrt();
    c.error = if error.is_finite() { error } else { 0.0 };
    c.peak.error_pct = None;
    c.strain_at_peak.error_pct = None;
}

/// One note per measured curve that ends before its peak, naming what was left out.
pub fn unreached_notes(measured: &[Measured]) -> Vec<String> {
    measured
        .iter()
        .filter_map(|m| match m {
            Measured::Curve(t) if !crate::lab::peak::reached(&t.strain, &t.q) => Some(note(t)),
            _ => None,
        })
        .collect()
}

fn note(t: &CurveTest) -> String {
    let (ip, qmax) =
        t.q.iter()
            .copied()
            .enumerate()
            .max_by(|a, b| a.1.total_cmp(&b.1))
            .unwrap_or((0, 0.0));
    let stages = super::stages(&t.q);
    let left: usize = stages.iter().filter(|&&s| s >= FIRST_LEFT_OUT).count();
    format!(
        "{}: the measured curve ends before its peak (its largest q, {:.3} MPa at axial strain \
         {:.4}, is not followed by 0.1 % more strain; it ends at {:.4}): its {} stage(s) \
         ({left} point(s)) and its peak strength and strain are left out of the error",
        t.name,
        qmax / 1e6,
        t.strain.get(ip).copied().unwrap_or(0.0),
        t.strain.last().copied().unwrap_or(0.0),
        STAGES[FIRST_LEFT_OUT..].join(", "),
    )
}
