//! The analysis of a TWHC record: the onset of borehole failure (the convergence leaving the
//! elastic line) and the breakout's axis and depth.

use super::gauge::angle_gap;
use super::gauge::Break;
use super::gauge::TwhcPoint;
use super::DEPTH_WINDOW_DEG;
use super::ELASTIC_BROKEN;
use super::FAILURE_FACTOR;
use super::FIT_RANGE;
use std::f64::consts::PI;

/// The onset of borehole failure found on a curve (docs/twhc.md).
#[derive(Debug, Clone, Copy, PartialEq, Default)]
pub struct Onset {
    /// The first point with [`ELASTIC_BROKEN`] of the bonds broken: the end of the elastic
    /// range.
    pub elastic_end: Option<usize>,
    /// Elastic convergence per pressure, m/Pa (0 until the elastic range is known).
    pub slope: f64,
    /// The elastic line's convergence at zero pressure, m.
    pub intercept: f64,
    /// The first point past the fitting range whose convergence exceeds
    /// [`FAILURE_FACTOR`] x the elastic line: the onset of failure.
    pub failure: Option<usize>,
}

/// Least squares line `y = c + s x` through `pts`; `None` for fewer than 2 distinct x.
pub(crate) fn fit_line(pts: &[(f64, f64)]) -> Option<(f64, f64)> {
    let n = pts.len() as f64;
    if pts.len() < 2 {
        return None;
    }
    let mx = pts.iter().map(|p| p.0).sum::<f64>() / n;
    let my = pts.iter().map(|p| p.1).sum::<f64>() / n;
    let sxx: f64 = pts.iter().map(|p| (p.0 - mx).powi(2)).sum();
    let sxy: f64 = pts.iter().map(|p| (p.0 - mx) * (p.1 - my)).sum();
    (sxx > 0.0).then(|| (my - sxy / sxx * mx, sxy / sxx))
}

/// Finds the elastic range, its line and the onset of failure on `curve` of a specimen with
/// `bonds` installed bonds.
pub fn onset(curve: &[TwhcPoint], bonds: usize) -> Onset {
    let mut o = Onset::default();
    let limit = ELASTIC_BROKEN * bonds as f64;
    let Some(e) = curve
        .iter()
        .position(|p| (p.broken_tension + p.broken_shear) as f64 >= limit.max(1.0))
    else {
        return o;
    };
    o.elastic_end = Some(e);
    let pe = curve[e].pressure;
    let (lo, hi) = (FIT_RANGE.0 * pe, FIT_RANGE.1 * pe);
    let pts: Vec<(f64, f64)> = curve[..=e]
        .iter()
        .filter(|p| p.pressure >= lo && p.pressure <= hi)
        .map(|p| (p.pressure, p.convergence))
        .collect();
    let Some((c, s)) = fit_line(&pts) else {
        return o;
    };
    o.slope = s;
    o.intercept = c;
    if s <= 0.0 {
        return o;
    }
    o.failure = curve
        .iter()
        .enumerate()
        .skip_while(|(_, p)| p.pressure <= hi)
        .find(|(_, p)| p.convergence > FAILURE_FACTOR * (c + s * p.pressure))
        .map(|(k, _)| k);
    o
}

/// The breakout: its axis, degrees in [0, 180) from the x axis, and its depth beyond the
/// hole's wall, m.
#[derive(Debug, Clone, Copy, PartialEq)]
pub struct Breakout {
    /// Axis, degrees.
    pub angle_deg: f64,
    /// Depth, m.
    pub depth: f64,
    /// Near-hole breaks the axis was found from.
    pub breaks: usize,
}

/// Fewest near-hole breaks the breakout axis is found from.
pub const MIN_AXIS_BREAKS: usize = 8;

/// The breakout of a hole of radius `a` (m) from the break record. The axis is the
/// doubled-angle circular mean (breakouts come in opposite pairs) of the breaks within one
/// hole radius of the wall up to time `until` (s; the end of the elastic range), or of the
/// first [`MIN_AXIS_BREAKS`] of them if fewer broke by then. The depth is the 90th percentile
/// of the distance beyond the wall of every break within [`DEPTH_WINDOW_DEG`] of that axis
/// and two hole radii of the wall. `None` without a near-hole break.
pub fn breakout(breaks: &[Break], a: f64, until: f64) -> Option<Breakout> {
    let all_near: Vec<&Break> = breaks.iter().filter(|b| b.radius() - a <= a).collect();
    let early = all_near.iter().filter(|b| b.time <= until).count();
    let near = &all_near[..early.max(MIN_AXIS_BREAKS).min(all_near.len())];
    if near.is_empty() {
        return None;
    }
    let (s, c) = near.iter().fold((0.0, 0.0), |(s, c), b| {
        let t = 2.0 * b.angle();
        (s + t.sin(), c + t.cos())
    });
    let axis = (0.5 * s.atan2(c)).rem_euclid(PI);
    let window = DEPTH_WINDOW_DEG.to_radians();
    let mut depths: Vec<f64> = breaks
        .iter()
        .filter(|b| {
            let g = angle_gap(b.angle(), axis).min(angle_gap(b.angle(), axis + PI));
            g <= window && b.radius() - a <= 2.0 * a
        })
        .map(|b| (b.radius() - a).max(0.0))
        .collect();
    depths.sort_by(f64::total_cmp);
    let depth = if depths.is_empty() {
        0.0
    } else {
        depths[((0.9 * depths.len() as f64).ceil() as usize).clamp(1, depths.len()) - 1]
    };
    Some(Breakout {
        angle_deg: axis.to_degrees(),
        depth,
        breaks: near.len(),
    })
}
