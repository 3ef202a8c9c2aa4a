//! The chart's layout before plotters is involved: the finite data, thinned to half a pixel,
//! the ranges of the axes, the legend's rows and the image height.

use super::axis::{Extent, NiceAxis};
use super::legend::{self, LegendEntry};
use super::style::{BASE_HEIGHT, LEGEND_ROW, WIDTH};
use super::{Axis, Chart};

/// Largest magnitude taken as data: beyond it spans of the axes could overflow to infinity.
const MAX_MAGNITUDE: f64 = 1e300;

/// The sanitised data and the fixed geometry, computed before plotters is involved.
pub(super) struct Layout {
    pub(super) series: Vec<Vec<(f64, f64)>>,
    pub(super) bands: Vec<(f64, f64)>,
    pub(super) x: NiceAxis,
    pub(super) y_left: NiceAxis,
    pub(super) y_right: Option<NiceAxis>,
    pub(super) legend: Vec<LegendEntry>,
    pub(super) legend_rows: u32,
    pub(super) height: u32,
}

impl Layout {
    pub(super) fn new(chart: &Chart) -> Self {
        let series: Vec<Vec<(f64, f64)>> = chart
            .series
            .iter()
            .map(|s| {
                s.points
                    .iter()
                    .copied()
                    .filter(|&(x, y)| usable(x) && usable(y))
                    .collect()
            })
            .collect();
        let bands: Vec<(f64, f64)> = chart
            .bands
            .iter()
            .filter(|b| usable(b.x0) && usable(b.x1))
            .map(|b| (b.x0.min(b.x1), b.x0.max(b.x1)))
            .collect();

        let mut x = Extent::default();
        let mut left = Extent::default();
        let mut right = Extent::default();
        for (s, pts) in chart.series.iter().zip(&series) {
            for &(px, py) in pts {
                x.add(px);
                match s.axis {
                    Axis::Left => left.add(py),
                    Axis::Right => right.add(py),
                }
            }
        }
        for &(b0, b1) in &bands {
            x.add(b0);
            x.add(b1);
        }
        let has_right =
            chart.y_right.is_some() || chart.series.iter().any(|s| s.axis == Axis::Right);

        let x = NiceAxis::ending_at_data(x.get());
        let y_left = NiceAxis::new(left.get());
        let y_right = has_right.then(|| NiceAxis::new(right.get()));

        // Thinning to about half a pixel keeps the file small for long records without a
        // visible change; the plot area is never wider than the image.
        let rx = x.span() / (2.0 * WIDTH as f64);
        let series = chart
            .series
            .iter()
            .zip(series)
            .map(|(s, pts)| {
                let y_axis = match (s.axis, &y_right) {
                    (Axis::Right, Some(r)) => r,
                    _ => &y_left,
                };
                thin(pts, rx, y_axis.span() / (2.0 * BASE_HEIGHT as f64))
            })
            .collect();

        let (legend, legend_rows) = legend::entries(chart, y_right.is_some());
        let height = BASE_HEIGHT + legend_rows * LEGEND_ROW + if legend_rows > 0 { 8 } else { 0 };

        Self {
            series,
            bands,
            x,
            y_left,
            y_right,
            legend,
            legend_rows,
            height,
        }
    }
}

pub(super) fn usable(v: f64) -> bool {
    v.is_finite() && v.abs() <= MAX_MAGNITUDE
}

/// Drops points within a fraction of a pixel of the last kept one; the last point is kept so
/// the curve ends where the data ends.
fn thin(points: Vec<(f64, f64)>, rx: f64, ry: f64) -> Vec<(f64, f64)> {
    let n = points.len();
    if n < 3 {
        return points;
    }
    let mut out = Vec::with_capacity(n.min(8192));
    let mut last = points[0];
    out.push(last);
    for (k, &p) in points.iter().enumerate().skip(1) {
        if k == n - 1 || (p.0 - last.0).abs() > rx || (p.1 - last.1).abs() > ry {
            out.push(p);
            last = p;
        }
    }
    out
}
