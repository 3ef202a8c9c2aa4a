//! The readings between curve points: the lateral gauge on the disks of an unconfined
//! specimen, and the meter that averages the wall readings over a point's window.

use crate::lab::LabWorld;
use dem_core::prelude::*;
use serde::{Deserialize, Serialize};

/// Lateral strain from the disks of the middle half (in height) of the specimen: the slope of
/// horizontal displacement against initial horizontal position, by least squares. It is the
/// mean lateral strain of that region, insensitive to a few disks spalling off the sides.
#[derive(Debug, Clone, Serialize, Deserialize)]
pub(super) struct LateralGauge {
    members: Vec<(usize, f64)>,
    mean_x: f64,
    var_x: f64,
}

impl LateralGauge {
    pub(super) fn new<R: Real, E: Effect<R>>(w: &LabWorld<R, E>, height: f64) -> Self {
        let members: Vec<(usize, f64)> = w
            .disks()
            .iter()
            .enumerate()
            .filter_map(|(i, d)| {
                let (x, y) = d.position_f64();
                ((y - 0.5 * height).abs() < 0.25 * height).then_some((i, x))
            })
            .collect();
        let n = members.len().max(1) as f64;
        let mean_x = members.iter().map(|m| m.1).sum::<f64>() / n;
        let var_x = members.iter().map(|m| (m.1 - mean_x).powi(2)).sum::<f64>() / n;
        LateralGauge {
            members,
            mean_x,
            var_x,
        }
    }

    /// Lateral strain, contraction positive.
    pub(super) fn strain<R: Real, E: Effect<R>>(&self, w: &LabWorld<R, E>) -> f64 {
        let d = w.disks();
        let n = self.members.len().max(1) as f64;
        let mean_u = self
            .members
            .iter()
            .map(|&(i, x0)| d[i].position_f64().0 - x0)
            .sum::<f64>()
            / n;
        let cov = self
            .members
            .iter()
            .map(|&(i, x0)| (x0 - self.mean_x) * (d[i].position_f64().0 - x0 - mean_u))
            .sum::<f64>()
            / n;
        if self.var_x > 0.0 {
            -cov / self.var_x
        } else {
            0.0
        }
    }
}

/// Running sums of the wall readings between two curve points.
#[derive(Debug, Clone, Default, Serialize, Deserialize)]
pub(super) struct Meter {
    pub(super) count: u64,
    pub(super) s1: f64,
    pub(super) s3: f64,
    pub(super) ea: f64,
    pub(super) width: f64,
}

impl Meter {
    pub(super) fn add(&mut self, s1: f64, s3: f64, ea: f64, width: f64) {
        self.count += 1;
        self.s1 += s1;
        self.s3 += s3;
        self.ea += ea;
        self.width += width;
    }
}
