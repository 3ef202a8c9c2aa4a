//! The TWHC membrane: the pressure on the annulus's outer chain of disks, found as a convex
//! hull bridged over dents and re-found as the shape deforms.

use crate::lab::LabWorld;
use dem_core::law::effects::Effect;
use dem_core::prelude::*;
use serde::{Deserialize, Serialize};
use std::f64::consts::PI;

/// The flexible boundary: the outer chain of disks, counter-clockwise.
#[derive(Debug, Clone, Serialize, Deserialize)]
pub struct Membrane {
    pub(super) chain: Vec<u32>,
}

/// Forces (N per m of thickness) of a pressure `p` (Pa) on a closed counter-clockwise chain
/// of points: point k takes `p` times half the chord from its predecessor to its successor,
/// turned to point inwards. The chords telescope, so the resultant force and moment vanish
/// whatever the shape: the membrane loads the specimen and never pushes it as a whole.
pub fn membrane_forces(points: &[(f64, f64)], p: f64) -> Vec<(f64, f64)> {
    let m = points.len();
    (0..m)
        .map(|k| {
            let next = points[(k + 1) % m];
            let prev = points[(k + m - 1) % m];
            let (tx, ty) = (next.0 - prev.0, next.1 - prev.1);
            (-0.5 * p * ty, 0.5 * p * tx)
        })
        .collect()
}

/// Indices of the convex hull of `pts`, counter-clockwise (Andrew's monotone chain); points
/// on a hull edge are left out.
pub fn convex_hull(pts: &[(f64, f64)]) -> Vec<usize> {
    let mut idx: Vec<usize> = (0..pts.len()).collect();
    idx.sort_by(|&a, &b| {
        pts[a]
            .0
            .total_cmp(&pts[b].0)
            .then(pts[a].1.total_cmp(&pts[b].1))
    });
    if idx.len() < 3 {
        return idx;
    }
    let cross = |o: usize, a: usize, b: usize| {
        (pts[a].0 - pts[o].0) * (pts[b].1 - pts[o].1)
            - (pts[a].1 - pts[o].1) * (pts[b].0 - pts[o].0)
    };
    let mut hull: Vec<usize> = Vec::with_capacity(2 * idx.len());
    for pass in 0..2 {
        let start = hull.len();
        let order: Vec<usize> = if pass == 0 {
            idx.clone()
        } else {
            idx.iter().rev().copied().collect()
        };
        for &k in &order {
            while hull.len() >= start + 2
                && cross(hull[hull.len() - 2], hull[hull.len() - 1], k) <= 0.0
            {
                hull.pop();
            }
            hull.push(k);
        }
        hull.pop();
    }
    hull
}

/// The disk of each of `sectors` equal angular sectors about `centre` that maximises
/// `score(radial distance, radius)`, in angular order, each disk once.
pub(super) fn sector_extremes(
    disks: &[(f64, f64, f64)],
    centre: (f64, f64),
    sectors: usize,
    score: impl Fn(f64, f64) -> f64,
) -> Vec<u32> {
    let mut best: Vec<Option<(f64, u32)>> = vec![None; sectors];
    for (i, &(x, y, r)) in disks.iter().enumerate() {
        let (dx, dy) = (x - centre.0, y - centre.1);
        let theta = dy.atan2(dx).rem_euclid(2.0 * PI);
        let k = ((theta / (2.0 * PI) * sectors as f64) as usize).min(sectors - 1);
        let s = score(dx.hypot(dy), r);
        if best[k].is_none_or(|(b, _)| s > b) {
            best[k] = Some((s, i as u32));
        }
    }
    let mut chain: Vec<u32> = Vec::with_capacity(sectors);
    for (_, i) in best.into_iter().flatten() {
        if chain.last() != Some(&i) {
            chain.push(i);
        }
    }
    while chain.len() > 1 && chain.first() == chain.last() {
        chain.pop();
    }
    chain
}

pub(super) fn disk_list<R: Real, E: Effect<R>>(w: &LabWorld<R, E>) -> Vec<(f64, f64, f64)> {
    w.disks()
        .iter()
        .map(|d| {
            let (x, y) = d.position_f64();
            (x, y, d.radius.f64())
        })
        .collect()
}

pub(super) fn mean_disk_diameter<R: Real, E: Effect<R>>(w: &LabWorld<R, E>) -> f64 {
    let n = w.disks().len().max(1) as f64;
    2.0 * w.disks().iter().map(|d| d.radius.f64()).sum::<f64>() / n
}

impl Membrane {
    /// The outermost disk of each sector about `centre` one mean disk diameter long.
    pub fn new<R: Real, E: Effect<R>>(w: &LabWorld<R, E>, centre: (f64, f64)) -> Self {
        let disks = disk_list(w);
        let b = disks
            .iter()
            .map(|d| (d.0 - centre.0).hypot(d.1 - centre.1) + d.2)
            .fold(0.0, f64::max);
        let sectors = ((2.0 * PI * b / mean_disk_diameter(w)).floor() as usize).max(8);
        Membrane {
            chain: sector_extremes(&disks, centre, sectors, |rho, r| rho + r),
        }
    }

    /// Mean distance from `centre` of the centres of the disks the membrane loads (the hull
    /// of the chain), m: the radius the pressure acts at.
    pub fn radius<R: Real, E: Effect<R>>(&self, w: &LabWorld<R, E>, centre: (f64, f64)) -> f64 {
        let d = w.disks();
        let points: Vec<(f64, f64)> = self
            .chain
            .iter()
            .map(|&i| d[i as usize].position_f64())
            .collect();
        let hull = convex_hull(&points);
        hull.iter()
            .map(|&k| (points[k].0 - centre.0).hypot(points[k].1 - centre.1))
            .sum::<f64>()
            / hull.len().max(1) as f64
    }

    /// Puts the forces of pressure `p` (Pa) on the chain as it is now. The membrane is a
    /// jacket stretched over the specimen: it lies on the convex hull of the chain and bridges
    /// the dents between, so a disk pushed in through a crack leaves the hull and is no longer
    /// loaded (following the chain into every dent would shove such a disk along the chain,
    /// out of the specimen).
    pub fn apply<R: Real, L: ContactLaw<R>>(&self, w: &mut World<R, L, Heap>, p: f64) {
        let points: Vec<(f64, f64)> = self
            .chain
            .iter()
            .map(|&i| w.disks()[i as usize].position_f64())
            .collect();
        let hull = convex_hull(&points);
        let on_hull: Vec<(f64, f64)> = hull.iter().map(|&k| points[k]).collect();
        for &i in &self.chain {
            w.set_applied(i as usize, V2::<R>::ZERO);
        }
        for (&k, f) in hull.iter().zip(membrane_forces(&on_hull, p)) {
            w.set_applied(self.chain[k] as usize, point::<R>(f.0, f.1));
        }
    }

    /// Disks in the chain.
    pub fn len(&self) -> usize {
        self.chain.len()
    }

    /// Whether the chain is empty.
    pub fn is_empty(&self) -> bool {
        self.chain.is_empty()
    }
}
