//! What a TWHC test records: the convergence gauge on the disks lining the hole, the bond-break
//! record, and the observer that keeps both as curve points.

use super::membrane::disk_list;
use super::membrane::mean_disk_diameter;
use super::membrane::sector_extremes;
use crate::lab::LabWorld;
use dem_core::law::effects::Effect;
use dem_core::measure;
use dem_core::prelude::*;
use serde::{Deserialize, Serialize};
use std::collections::BTreeSet;
use std::f64::consts::PI;

/// Directions of the convergence readings, degrees from the x axis.
pub const DIRECTIONS_DEG: [f64; 4] = [0.0, 45.0, 90.0, 135.0];

/// The virtual convergence measuring device: the disks lining the hole (the innermost of each
/// sector one mean disk diameter long), read about their own centroid so that a rigid motion
/// of the specimen reads zero. A lining disk that has lost every bond is debris falling into
/// the hole, no longer its wall: it leaves the reading (the wall it left is read by the rest).
#[derive(Debug, Clone, Serialize, Deserialize)]
pub struct Gauge {
    /// `(disk, initial x m, initial y m, initial angle about the centre rad)`.
    members: Vec<(u32, f64, f64, f64)>,
    /// Initial centroid of the lining, m.
    pub centre: (f64, f64),
    /// Hole radius: mean distance of the lining's inner edges from the centroid, m.
    pub hole_radius: f64,
    /// Mean distance of the lining's centres from the centroid, m.
    pub lining_radius: f64,
}

pub(super) fn angle_gap(a: f64, b: f64) -> f64 {
    let d = (a - b).rem_euclid(2.0 * PI);
    d.min(2.0 * PI - d)
}

fn mean_point(pts: impl Iterator<Item = (f64, f64)>) -> (f64, f64) {
    let (mut n, mut sx, mut sy) = (0.0, 0.0, 0.0);
    for (x, y) in pts {
        n += 1.0;
        sx += x;
        sy += y;
    }
    let n = f64::max(n, 1.0);
    (sx / n, sy / n)
}

impl Gauge {
    /// The lining of the hole of nominal radius `a` (m) centred near `centre` (m).
    pub fn new<R: Real, E: Effect<R>>(w: &LabWorld<R, E>, centre: (f64, f64), a: f64) -> Self {
        let disks = disk_list(w);
        let sectors = ((2.0 * PI * a / mean_disk_diameter(w)).floor() as usize).max(8);
        let lining = sector_extremes(&disks, centre, sectors, |rho, r| -(rho - r));
        let c = mean_point(lining.iter().map(|&i| {
            let d = disks[i as usize];
            (d.0, d.1)
        }));
        let n = lining.len().max(1) as f64;
        let mut g = Gauge {
            members: Vec::with_capacity(lining.len()),
            centre: c,
            hole_radius: 0.0,
            lining_radius: 0.0,
        };
        for &i in &lining {
            let (x, y, r) = disks[i as usize];
            let (dx, dy) = (x - c.0, y - c.1);
            g.members.push((i, x, y, dy.atan2(dx)));
            g.hole_radius += (dx.hypot(dy) - r) / n;
            g.lining_radius += dx.hypot(dy) / n;
        }
        g
    }

    /// Disks in the lining.
    pub fn len(&self) -> usize {
        self.members.len()
    }

    /// Whether the lining is empty.
    pub fn is_empty(&self) -> bool {
        self.members.is_empty()
    }

    /// Mean convergence and the convergence along each of [`DIRECTIONS_DEG`], m (reduction of
    /// the diameter, closing positive), from the lining disks still bonded to the specimen,
    /// each read as the change of its distance from their centroid (now, and initially for
    /// the same disks). A direction reads the disks within 22.5 degrees of it and of its
    /// opposite (the nearest one where a window is empty).
    pub fn read<R: Real, E: Effect<R>>(&self, w: &LabWorld<R, E>) -> (f64, [f64; 4]) {
        let mut bonded = vec![false; w.disks().len()];
        for c in w.contacts() {
            if c.hist.bond.status == BondStatus::Intact {
                bonded[c.i as usize] = true;
                bonded[c.j as usize] = true;
            }
        }
        let mut live: Vec<&(u32, f64, f64, f64)> = self
            .members
            .iter()
            .filter(|m| bonded[m.0 as usize])
            .collect();
        if live.is_empty() {
            live = self.members.iter().collect();
        }
        let d = w.disks();
        let c0 = mean_point(live.iter().map(|m| (m.1, m.2)));
        let c = mean_point(live.iter().map(|m| d[m.0 as usize].position_f64()));
        // (initial angle, closing of the distance from the centroid) per live disk.
        let closing: Vec<(f64, f64)> = live
            .iter()
            .map(|m| {
                let (x, y) = d[m.0 as usize].position_f64();
                let r0 = (m.1 - c0.0).hypot(m.2 - c0.1);
                (m.3, r0 - (x - c.0).hypot(y - c.1))
            })
            .collect();
        let n = closing.len().max(1) as f64;
        let mean = 2.0 * closing.iter().map(|k| k.1).sum::<f64>() / n;
        let mut dirs = [0.0; 4];
        for (k, deg) in DIRECTIONS_DEG.iter().enumerate() {
            let theta = deg.to_radians();
            let mut diameter_change = 0.0;
            for side in [theta, theta + PI] {
                let (mut s, mut cnt) = (0.0, 0usize);
                for &(t, dr) in &closing {
                    if angle_gap(t, side) <= PI / 8.0 {
                        s += dr;
                        cnt += 1;
                    }
                }
                if cnt == 0 {
                    let nearest = closing
                        .iter()
                        .min_by(|a, b| angle_gap(a.0, side).total_cmp(&angle_gap(b.0, side)));
                    if let Some(&(_, dr)) = nearest {
                        s = dr;
                        cnt = 1;
                    }
                }
                diameter_change += s / cnt.max(1) as f64;
            }
            dirs[k] = diameter_change;
        }
        (mean, dirs)
    }
}

/// One bond break, stamped when it was seen.
#[derive(Debug, Clone, Copy, PartialEq, Serialize, Deserialize)]
pub struct Break {
    /// Simulated time, s.
    pub time: f64,
    /// The loading pressure then (the annulus's external pressure, the plate's sigma1), Pa.
    pub pressure: f64,
    /// 2 tension, 3 shear (the VTK bond codes).
    pub kind: u8,
    /// The bond's midpoint relative to the hole's initial centre, m.
    pub x: f64,
    /// See `x`.
    pub y: f64,
}

impl Break {
    /// Distance from the hole's centre, m.
    pub fn radius(&self) -> f64 {
        self.x.hypot(self.y)
    }

    /// Angle from the x axis, rad.
    pub fn angle(&self) -> f64 {
        self.y.atan2(self.x)
    }
}

/// One curve point (SI inside).
#[derive(Debug, Clone, Copy, PartialEq, Serialize, Deserialize)]
pub struct TwhcPoint {
    /// Simulated time, s.
    pub time: f64,
    /// Loading pressure, Pa.
    pub pressure: f64,
    /// Mean convergence, m.
    pub convergence: f64,
    /// Convergence along 0, 45, 90, 135 degrees, m.
    pub directions: [f64; 4],
    /// Bonds broken in tension so far.
    pub broken_tension: usize,
    /// Bonds broken in shear so far.
    pub broken_shear: usize,
}

/// What both geometries record: the gauge's curve and the break record.
#[derive(Debug, Clone, Serialize, Deserialize)]
pub struct Observer {
    gauge: Gauge,
    /// Bonds installed.
    pub bonds: usize,
    seen: BTreeSet<(u32, u32)>,
    breaks: Vec<Break>,
    curve: Vec<TwhcPoint>,
}

impl Observer {
    /// Starts watching the hole of nominal radius `a` (m) at `centre` (m).
    pub fn new<R: Real, E: Effect<R>>(w: &LabWorld<R, E>, centre: (f64, f64), a: f64) -> Self {
        Observer {
            gauge: Gauge::new(w, centre, a),
            bonds: measure::bonds(w).intact,
            seen: BTreeSet::new(),
            breaks: Vec::new(),
            curve: Vec::new(),
        }
    }

    /// Stamps the bonds that broke since the last scan with `time` and `pressure`.
    pub fn scan<R: Real, E: Effect<R>>(&mut self, w: &LabWorld<R, E>, pressure: f64) {
        let mut broken = 0;
        for c in w.contacts() {
            if matches!(
                c.hist.bond.status,
                BondStatus::BrokenTension | BondStatus::BrokenShear
            ) {
                broken += 1;
            }
        }
        if broken == self.seen.len() {
            return;
        }
        let d = w.disks();
        let c0 = self.gauge.centre;
        for c in w.contacts() {
            let kind = match c.hist.bond.status {
                BondStatus::BrokenTension => 2,
                BondStatus::BrokenShear => 3,
                _ => continue,
            };
            if self.seen.insert((c.i, c.j)) {
                let (xi, yi) = d[c.i as usize].position_f64();
                let (xj, yj) = d[c.j as usize].position_f64();
                self.breaks.push(Break {
                    time: w.time(),
                    pressure,
                    kind,
                    x: 0.5 * (xi + xj) - c0.0,
                    y: 0.5 * (yi + yj) - c0.1,
                });
            }
        }
    }

    /// Records a curve point at loading pressure `pressure` (Pa).
    pub fn record<R: Real, E: Effect<R>>(
        &mut self,
        w: &LabWorld<R, E>,
        pressure: f64,
    ) -> TwhcPoint {
        self.scan(w, pressure);
        let (convergence, directions) = self.gauge.read(w);
        let t = measure::bonds(w);
        let p = TwhcPoint {
            time: w.time(),
            pressure,
            convergence,
            directions,
            broken_tension: t.tension,
            broken_shear: t.shear,
        };
        self.curve.push(p);
        p
    }

    /// The curve so far.
    pub fn curve(&self) -> &[TwhcPoint] {
        &self.curve
    }

    /// The break record so far.
    pub fn breaks(&self) -> &[Break] {
        &self.breaks
    }

    /// The gauge.
    pub fn gauge(&self) -> &Gauge {
        &self.gauge
    }
}
