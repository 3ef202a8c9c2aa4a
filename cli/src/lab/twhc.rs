//! The thick-walled hollow cylinder (TWHC) test in 2D, and the plate with a hole.
//!
//! The TWHC specimen is the cross-section of the lab's hollow cylinder: an annulus cut from a
//! square block made by the usual genesis. Its outer boundary carries a flexible membrane: the
//! outer chain of disks, each pushed along the chain's local inward normal with the pressure
//! times its share of the chain's current length, recomputed every step, so the load follows
//! the shape as it deforms (a rigid box would not). The borehole is free. The pressure ramps
//! at a constant rate up to a maximum, or to a hold pressure that is then held.
//!
//! The plate variant (Figure 1b of the paper) is the biaxial test of [`super::triaxial`] on a
//! rectangle with a central hole: the same servo side walls and platens, here watched by the
//! same convergence gauge and bond-break record as the annulus.
//!
//! What both record ([`Observer`]): borehole convergence (the reduction of the hole's
//! diameter) from the disks lining the hole, along 0, 45, 90 and 135 degrees and as the mean
//! over all directions; every bond break with its time, pressure, kind and place. From these
//! [`onset`] finds the onset of borehole failure and [`breakout`] the breakout's axis and
//! depth (docs/twhc.md gives the criterion).

use super::triaxial::{self, CurvePoint, TriaxialConfig};
use super::{build_world, set_time_step_with, LabWorld, Precision, CHECK_EVERY, CONTACTS_PER_DISK};
use crate::error::{CliError, Result};
use crate::model::{Model, BOND_GAP};
use crate::specimen::{Shape, Specimen};
use dem_core::law::effects::{Effect, EffectSet};
use dem_core::measure;
use dem_core::prelude::*;
use serde::{Deserialize, Serialize};
use std::collections::BTreeSet;
use std::f64::consts::PI;

/// Steps between two scans of the contact list for new bond breaks (the time resolution of
/// the break record; a scan costs a fraction of a step).
pub const BREAK_SCAN: u64 = 16;
/// The elastic range ends once this fraction of the installed bonds is broken.
pub const ELASTIC_BROKEN: f64 = 0.005;
/// The elastic line is fitted over this part of the elastic range's pressure.
pub const FIT_RANGE: (f64, f64) = (0.1, 0.6);
/// The hole has failed once its convergence exceeds the elastic line by this factor.
pub const FAILURE_FACTOR: f64 = 1.25;
/// After failure the annulus is loaded on to this multiple of the failure pressure.
pub const POST_FAILURE: f64 = 1.2;
/// Breakouts: half-width of the angular window about the axis that counts for the depth, deg.
pub const DEPTH_WINDOW_DEG: f64 = 30.0;
/// Fewest mean disk diameters a borehole's diameter must span for its lining to be a wall.
pub const MIN_HOLE_DIAMETERS: f64 = 4.0;
/// Default rate of the external pressure, MPa/s: quasi-static at `--rmin 1` (docs/twhc.md:
/// 25 -> 12.5 -> 6.25 MPa/s changed the elastic convergence by +0.1 % and +0.1 %, the failure
/// pressure by -29 % and then 0 %: the damage before failure needs the time).
pub const DEFAULT_PRESSURE_RATE: f64 = 12.5;
/// Default pressure between curve points, MPa.
pub const DEFAULT_OUTPUT_EVERY: f64 = 0.25;

// ---------------------------------------------------------------------------------------
// Specimens

/// Neighbours of each disk: pairs whose gap is at most `tol` (mm), found on a grid.
fn touching_counts(disks: &[[f64; 3]], tol: f64) -> Vec<u32> {
    let n = disks.len();
    let mut counts = vec![0u32; n];
    if n == 0 {
        return counts;
    }
    let rmax = disks.iter().fold(0.0f64, |m, d| m.max(d[2]));
    let cell = 2.0 * rmax + tol;
    let (x0, y0) = disks
        .iter()
        .fold((f64::MAX, f64::MAX), |(x, y), d| (x.min(d[0]), y.min(d[1])));
    let key = |d: &[f64; 3]| {
        (
            ((d[0] - x0) / cell).floor() as i64,
            ((d[1] - y0) / cell).floor() as i64,
        )
    };
    let mut grid: std::collections::BTreeMap<(i64, i64), Vec<usize>> = Default::default();
    for (i, d) in disks.iter().enumerate() {
        grid.entry(key(d)).or_default().push(i);
    }
    for (i, d) in disks.iter().enumerate() {
        let (cx, cy) = key(d);
        for dx in -1..=1 {
            for dy in -1..=1 {
                if let Some(list) = grid.get(&(cx + dx, cy + dy)) {
                    for &j in list {
                        if j == i {
                            continue;
                        }
                        let e = disks[j];
                        let gap = (d[0] - e[0]).hypot(d[1] - e[1]) - d[2] - e[2];
                        if gap <= tol {
                            counts[i] += 1;
                        }
                    }
                }
            }
        }
    }
    counts
}

/// Keeps the disks `keep` accepts, then removes, repeatedly, every disk left with fewer than
/// two bondable neighbours: cutting leaves such disks hanging off the new surfaces, where
/// nothing would hold them.
fn cut(block: &Specimen, keep: impl Fn(&[f64; 3]) -> bool) -> Vec<[f64; 3]> {
    let mut disks: Vec<[f64; 3]> = block.disks.iter().copied().filter(|d| keep(d)).collect();
    loop {
        let counts = touching_counts(&disks, BOND_GAP * block.rmin);
        let before = disks.len();
        disks = disks
            .into_iter()
            .zip(counts)
            .filter(|&(_, c)| c >= 2)
            .map(|(d, _)| d)
            .collect();
        if disks.len() == before {
            return disks;
        }
    }
}

/// Mean disk diameter of genesis's uniform radii, mm.
pub fn mean_diameter(rmin: f64, rratio: f64) -> f64 {
    rmin * (1.0 + rratio)
}

/// The annulus of `outer` and `inner` diameters (mm) cut from the middle of a rectangular
/// block, centred on the origin: the disks lying wholly inside it.
pub fn annulus_from_block(block: &Specimen, outer: f64, inner: f64) -> Result<Specimen> {
    let Shape::Rectangle { width, height } = block.shape else {
        return Err(CliError::Input(
            "--specimen: an annulus is cut from a rectangular block (this file is an annulus already; it is used as it is only without --geometry plate)".into(),
        ));
    };
    if outer > width.min(height) {
        return Err(CliError::Input(format!(
            "--outer (mm) = {outer}: the block of the specimen is {width} x {height} mm; accepted up to {}",
            width.min(height)
        )));
    }
    let (cx, cy) = (0.5 * width, 0.5 * height);
    let (a, b) = (0.5 * inner, 0.5 * outer);
    let disks = cut(block, |d| {
        let rho = (d[0] - cx).hypot(d[1] - cy);
        rho >= a + d[2] && rho <= b - d[2]
    });
    let disks: Vec<[f64; 3]> = disks.iter().map(|d| [d[0] - cx, d[1] - cy, d[2]]).collect();
    let solid: f64 = disks.iter().map(|d| PI * d[2] * d[2]).sum();
    let area = PI / 4.0 * (outer * outer - inner * inner);
    Ok(Specimen {
        shape: Shape::Annulus { outer, inner },
        porosity: 1.0 - solid / area,
        disks,
        ..block.clone()
    })
}

/// The rectangular block with a central hole of diameter `hole` (mm): the plate of Figure 1b.
pub fn plate_from_block(block: &Specimen, hole: f64) -> Result<Specimen> {
    let Shape::Rectangle { width, height } = block.shape else {
        return Err(CliError::Input(
            "--geometry plate needs a rectangular --specimen (this one is an annulus)".into(),
        ));
    };
    if hole >= width.min(height) {
        return Err(CliError::Input(format!(
            "--borehole (mm) = {hole}: accepted below the plate's smaller side, {} mm",
            width.min(height)
        )));
    }
    let (cx, cy, a) = (0.5 * width, 0.5 * height, 0.5 * hole);
    let disks = cut(block, |d| (d[0] - cx).hypot(d[1] - cy) >= a + d[2]);
    let solid: f64 = disks.iter().map(|d| PI * d[2] * d[2]).sum();
    let area = width * height - PI * a * a;
    Ok(Specimen {
        porosity: 1.0 - solid / area,
        disks,
        ..block.clone()
    })
}

// ---------------------------------------------------------------------------------------
// The membrane

/// The flexible boundary: the outer chain of disks, counter-clockwise.
#[derive(Debug, Clone, Serialize, Deserialize)]
pub struct Membrane {
    chain: Vec<u32>,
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
fn sector_extremes(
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

fn disk_list<R: Real, E: Effect<R>>(w: &LabWorld<R, E>) -> Vec<(f64, f64, f64)> {
    w.disks()
        .iter()
        .map(|d| {
            let (x, y) = d.position_f64();
            (x, y, d.radius.f64())
        })
        .collect()
}

fn mean_disk_diameter<R: Real, E: Effect<R>>(w: &LabWorld<R, E>) -> f64 {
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

// ---------------------------------------------------------------------------------------
// The convergence gauge and the break record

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

fn angle_gap(a: f64, b: f64) -> f64 {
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

// ---------------------------------------------------------------------------------------
// Failure and breakout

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

// ---------------------------------------------------------------------------------------
// The annulus test

/// Settings of one TWHC test on the annulus (SI).
#[derive(Debug, Clone, Copy, PartialEq, Serialize, Deserialize)]
pub struct TwhcConfig {
    /// Rate of the external pressure, Pa/s.
    pub pressure_rate: f64,
    /// Largest external pressure, Pa.
    pub pressure_max: f64,
    /// Pressure to ramp to and hold, Pa (none: ramp to failure or the maximum).
    pub hold: Option<f64>,
    /// How long the hold lasts, s.
    pub hold_time: f64,
    /// Pressure between curve points, Pa (during a hold, the same time between points).
    pub output_every: f64,
    /// Nominal borehole diameter, m.
    pub borehole: f64,
    /// Threads.
    pub threads: usize,
    /// Seed of per-bond draws.
    pub seed: u64,
    /// Time step as a fraction of the critical one.
    pub dt_safety: f64,
}

/// Which stop rule ended the run.
#[derive(Debug, Clone, Copy, PartialEq, Eq, Serialize, Deserialize)]
pub enum Stop {
    /// `--pressure-max` reached.
    PressureMax,
    /// The pressure reached 1.2 x the failure pressure.
    PastFailure,
    /// The hold ended.
    HoldEnd,
}

impl Stop {
    /// The text `summary.json` records.
    pub fn text(self) -> &'static str {
        match self {
            Stop::PressureMax => "reached --pressure-max",
            Stop::PastFailure => "the pressure reached 1.2 x the failure pressure",
            Stop::HoldEnd => "the hold ended (--hold-time)",
        }
    }
}

#[derive(Debug, Clone, PartialEq, Serialize, Deserialize)]
enum Phase {
    Ramping,
    Holding { since: f64 },
    Done(Stop),
    Unstable(String),
}

/// The annulus driver's own state: with the world's, everything that decides the future.
#[derive(Debug, Clone, Serialize, Deserialize)]
pub struct AnnulusState {
    phase: Phase,
    membrane: Membrane,
    observer: Observer,
    /// Outer radius where the pressure acts, m.
    outer_radius: f64,
    since: u64,
    failure: Option<usize>,
    energy0: f64,
    work: f64,
    checked_step: u64,
}

/// One TWHC test on the annulus in progress.
pub struct Annulus<R: Real, E: Effect<R> = ()> {
    w: LabWorld<R, E>,
    cfg: TwhcConfig,
    dt: f64,
    steps_per_point: u64,
    particles: usize,
    st: AnnulusState,
}

fn annulus_shape(spec: &Specimen) -> Result<()> {
    match spec.shape {
        Shape::Annulus { .. } => Ok(()),
        Shape::Rectangle { .. } => Err(CliError::Input(
            "the annulus test needs an annulus specimen".into(),
        )),
    }
}

/// A lab world rebuilt from a checkpoint's world bytes for `spec`, with `walls` walls.
fn restored_world<R: Real, E: EffectSet<R>>(
    spec: &Specimen,
    model: &Model,
    threads: usize,
    world: &[u8],
    walls: usize,
) -> Result<LabWorld<R, E>> {
    let n = spec.disks.len();
    let wc = WorldConfig::new(R::of(1e-9), R::ZERO);
    let mut w = LabWorld::<R, E>::new(wc, model.law::<R, E>(), n, CONTACTS_PER_DISK * n)?;
    w.parallel = threads > 1;
    crate::state::restore_world(&mut w, world)?;
    if w.disks().len() != n || w.walls().len() != walls {
        return Err(CliError::Input(format!(
            "checkpoint world holds {} disks and {} walls, the specimen {n} disks and {walls} walls",
            w.disks().len(),
            w.walls().len()
        )));
    }
    Ok(w)
}

/// What a TWHC run (either geometry) produced.
#[derive(Debug, Clone)]
pub struct TwhcResult {
    /// The curve.
    pub curve: Vec<TwhcPoint>,
    /// Every bond break.
    pub breaks: Vec<Break>,
    /// The onset of failure.
    pub onset: Onset,
    /// The breakout, if any near-hole bond broke.
    pub breakout: Option<Breakout>,
    /// Measured hole radius (the lining's inner edge), m.
    pub hole_radius: f64,
    /// Mean radius of the gauge's disk centres, m.
    pub lining_radius: f64,
    /// Outer radius where the pressure acts (annulus), m; 0 for the plate.
    pub outer_radius: f64,
    /// Disks.
    pub particles: usize,
    /// Bonds installed.
    pub bonds: usize,
    /// Steps.
    pub steps: u64,
    /// Time step, s.
    pub dt: f64,
    /// Why the run stopped.
    pub stop_reason: &'static str,
    /// Disks and bonds at the end, for the damage picture.
    pub last: triaxial::Snapshot,
}

fn result_of<R: Real, E: Effect<R>>(
    w: &LabWorld<R, E>,
    obs: &Observer,
    outer_radius: f64,
    particles: usize,
    dt: f64,
    stop_reason: &'static str,
) -> TwhcResult {
    let curve = obs.curve().to_vec();
    let onset = onset(&curve, obs.bonds);
    // The axis from the breaks of the elastic range's end, where breakouts start (Kirsch's
    // hoop-stress peak), not from the collapse that follows, whose shear bands cross the hole
    // in directions of their own.
    let until = onset.elastic_end.map_or(f64::INFINITY, |k| curve[k].time);
    let a = obs.gauge().hole_radius;
    TwhcResult {
        breakout: breakout(obs.breaks(), a, until),
        breaks: obs.breaks().to_vec(),
        curve,
        onset,
        hole_radius: a,
        lining_radius: obs.gauge().lining_radius,
        outer_radius,
        particles,
        bonds: obs.bonds,
        steps: w.steps(),
        dt,
        stop_reason,
        last: triaxial::snapshot(w, 0.0),
    }
}

impl<R: Real, E: EffectSet<R>> Annulus<R, E> {
    /// Builds the world from the annulus specimen, ready for the first tick.
    pub fn new(spec: &Specimen, model: &Model, cfg: &TwhcConfig) -> Result<Self> {
        annulus_shape(spec)?;
        let mut w = build_world::<R, E>(spec, model, cfg.threads, cfg.seed)?;
        set_time_step_with(&mut w, model, cfg.dt_safety)?;
        let membrane = Membrane::new(&w, (0.0, 0.0));
        let observer = Observer::new(&w, (0.0, 0.0), 0.5 * cfg.borehole);
        let outer_radius = membrane.radius(&w, observer.gauge().centre);
        let st = AnnulusState {
            phase: Phase::Ramping,
            membrane,
            observer,
            outer_radius,
            since: 0,
            failure: None,
            energy0: measure::energy(&w).total(),
            work: 0.0,
            checked_step: 0,
        };
        Ok(Self::assemble(w, spec, cfg, st))
    }

    /// Rebuilds a test from a checkpoint; `spec`, `model` and `cfg` must be the original ones.
    pub fn resume(
        spec: &Specimen,
        model: &Model,
        cfg: &TwhcConfig,
        world: &[u8],
        st: AnnulusState,
    ) -> Result<Self> {
        annulus_shape(spec)?;
        let w = restored_world::<R, E>(spec, model, cfg.threads, world, 0)?;
        Ok(Self::assemble(w, spec, cfg, st))
    }

    fn assemble(w: LabWorld<R, E>, spec: &Specimen, cfg: &TwhcConfig, st: AnnulusState) -> Self {
        let dt = w.config.dt.f64();
        Annulus {
            steps_per_point: ((cfg.output_every / (cfg.pressure_rate * dt)).ceil() as u64).max(1),
            cfg: *cfg,
            dt,
            particles: spec.disks.len(),
            w,
            st,
        }
    }

    /// The world.
    pub fn world(&self) -> &LabWorld<R, E> {
        &self.w
    }

    /// The time step, s.
    pub fn dt(&self) -> f64 {
        self.dt
    }

    /// The external pressure now, Pa.
    fn pressure(&self) -> f64 {
        let ramp = self.cfg.pressure_rate * self.w.time();
        match (&self.st.phase, self.cfg.hold) {
            (Phase::Holding { .. }, Some(h)) => h,
            (_, Some(h)) => ramp.min(h),
            _ => ramp.min(self.cfg.pressure_max),
        }
    }

    /// One step and its bookkeeping; `point(pressure, convergence)` is told of every curve
    /// point (SI).
    pub fn tick(&mut self, point: &mut impl FnMut(f64, f64)) -> Result<()> {
        match self.st.phase.clone() {
            Phase::Done(_) => return Ok(()),
            Phase::Unstable(m) => return Err(CliError::Unstable(m)),
            _ => {}
        }
        if self.st.since == 0 {
            self.record(point)?;
            if matches!(self.st.phase, Phase::Done(_)) {
                return Ok(());
            }
        }
        let p = self.pressure();
        self.st.membrane.apply(&mut self.w, p);
        self.w.step()?;
        // The membrane's work: its forces times the displacement the disks then make.
        let d = self.w.disks();
        self.st.work += self
            .st
            .membrane
            .chain
            .iter()
            .map(|&i| {
                let k = &d[i as usize];
                k.applied.x().f64() * k.vel.x().f64() + k.applied.y().f64() * k.vel.y().f64()
            })
            .sum::<f64>()
            * self.dt;
        let steps = self.w.steps();
        if steps.is_multiple_of(BREAK_SCAN) {
            self.st.observer.scan(&self.w, p);
        }
        if steps.is_multiple_of(CHECK_EVERY) {
            self.check()?;
        }
        self.st.since = (self.st.since + 1) % self.steps_per_point;
        Ok(())
    }

    fn record(&mut self, point: &mut impl FnMut(f64, f64)) -> Result<()> {
        self.check()?;
        let p = self.pressure();
        let pt = self.st.observer.record(&self.w, p);
        if !(pt.convergence.is_finite() && pt.directions.iter().all(|v| v.is_finite())) {
            return Err(self.unstable(super::Symptom::Divergence(
                "a non-finite convergence".into(),
            )));
        }
        point(p, pt.convergence);
        if self.st.failure.is_none() {
            let o = onset(self.st.observer.curve(), self.st.observer.bonds);
            self.st.failure = o.failure;
        }
        let t = self.w.time();
        let tol = 1e-9 * self.cfg.pressure_max;
        let stop = match (&self.st.phase, self.cfg.hold) {
            (Phase::Holding { since }, _) => {
                (t - since >= self.cfg.hold_time).then_some(Stop::HoldEnd)
            }
            (_, Some(h)) => {
                if self.cfg.pressure_rate * t >= h - tol {
                    self.st.phase = Phase::Holding { since: t };
                }
                None
            }
            _ => {
                let pf = self
                    .st
                    .failure
                    .map(|k| self.st.observer.curve()[k].pressure);
                match pf {
                    Some(pf) if p >= (POST_FAILURE * pf).min(self.cfg.pressure_max) - tol => {
                        Some(Stop::PastFailure)
                    }
                    _ if p >= self.cfg.pressure_max - tol => Some(Stop::PressureMax),
                    _ => None,
                }
            }
        };
        if let Some(s) = stop {
            self.st.phase = Phase::Done(s);
        }
        Ok(())
    }

    fn check(&mut self) -> Result<()> {
        let (e0, work) = (self.st.energy0, self.st.work);
        match super::instability(&mut self.w, self.dt, e0, work, &[]) {
            Some(what) => Err(self.unstable(what)),
            None => {
                self.st.checked_step = self.w.steps();
                Ok(())
            }
        }
    }

    fn unstable(&mut self, what: super::Symptom) -> CliError {
        let ends = match self.st.observer.curve().last() {
            Some(p) => format!(
                "The outputs keep the {} curve points up to {:.3} MPa; the last passed check was at step {}",
                self.st.observer.curve().len(),
                p.pressure / 1e6,
                self.st.checked_step
            ),
            None => format!(
                "No curve point was recorded (the last passed check was at step {})",
                self.st.checked_step
            ),
        };
        let msg = super::unstable_message(
            self.w.steps(),
            "loading",
            &what,
            self.dt,
            self.cfg.dt_safety,
            "--pressure-rate",
            &ends,
        );
        self.st.phase = Phase::Unstable(msg.clone());
        CliError::Unstable(msg)
    }

    /// What the test has produced so far.
    pub fn result(&self) -> TwhcResult {
        let stop = match &self.st.phase {
            Phase::Done(s) => s.text(),
            Phase::Unstable(_) => "unstable",
            _ => "interrupted",
        };
        result_of(
            &self.w,
            &self.st.observer,
            self.st.outer_radius,
            self.particles,
            self.dt,
            stop,
        )
    }
}

impl<R: Real, E: EffectSet<R>> Annulus<R, E> {
    /// Whether the run has ended (a stop rule, or an instability).
    pub fn done(&self) -> bool {
        matches!(self.st.phase, Phase::Done(_) | Phase::Unstable(_))
    }
    /// Steps taken.
    pub fn steps(&self) -> u64 {
        self.w.steps()
    }
}

/// Runs a TWHC test on an annulus to its end, quietly and on the calling thread (comparisons
/// run many at once), in `precision` with the model's effects.
pub fn run_annulus(
    spec: &Specimen,
    model: &Model,
    cfg: &TwhcConfig,
    precision: Precision,
) -> Result<TwhcResult> {
    struct Go<'a> {
        spec: &'a Specimen,
        model: &'a Model,
        cfg: &'a TwhcConfig,
    }
    impl<R: Real> WithLaw<R> for Go<'_> {
        type Out = Result<TwhcResult>;
        fn run<E: EffectSet<R>>(self) -> Self::Out {
            let mut t = Annulus::<R, E>::new(self.spec, self.model, self.cfg)?;
            let mut quiet = |_: f64, _: f64| {};
            while !t.done() {
                t.tick(&mut quiet)?;
            }
            Ok(t.result())
        }
    }
    super::with_law(precision, &model.effects, Go { spec, model, cfg })
}

// ---------------------------------------------------------------------------------------
// The plate with a hole

/// The plate's state: the compression test's and the observer's.
#[derive(Debug, Clone, Serialize, Deserialize)]
pub struct PlateState {
    test: triaxial::DriverState,
    observer: Observer,
}

/// [`PlateState`] borrowed from a running plate: the same fields in the same order, so its
/// bytes decode as a `PlateState`, without copying the curve to save it.
#[derive(Serialize)]
struct PlateStateView<'a> {
    test: &'a triaxial::DriverState,
    observer: &'a Observer,
}

impl<R: Real, E: EffectSet<R>> crate::state::Checkpointed for Plate<R, E> {
    fn world_bytes(&self) -> Result<Vec<u8>> {
        crate::state::world_bytes(self.t.world())
    }
    fn driver_bytes(&self) -> Result<Vec<u8>> {
        crate::state::encode(&PlateStateView {
            test: self.t.state(),
            observer: &self.observer,
        })
    }
}

impl<R: Real, E: EffectSet<R>> crate::state::Checkpointed for Annulus<R, E> {
    fn world_bytes(&self) -> Result<Vec<u8>> {
        crate::state::world_bytes(&self.w)
    }
    fn driver_bytes(&self) -> Result<Vec<u8>> {
        crate::state::encode(&self.st)
    }
}

/// The biaxial test of a plate with a central hole, watched by the TWHC observer.
pub struct Plate<R: Real, E: Effect<R> = ()> {
    t: triaxial::Test<R, E>,
    observer: Observer,
    particles: usize,
}

fn plate_centre(spec: &Specimen) -> Result<(f64, f64)> {
    match spec.shape {
        Shape::Rectangle { width, height } => Ok((0.5e-3 * width, 0.5e-3 * height)),
        Shape::Annulus { .. } => Err(CliError::Input(
            "--geometry plate needs a rectangular specimen (this one is an annulus)".into(),
        )),
    }
}

impl<R: Real, E: EffectSet<R>> Plate<R, E> {
    /// Builds the compression test of the plate `spec` with its hole of nominal diameter
    /// `borehole` (m).
    pub fn new(
        spec: &Specimen,
        model: &Model,
        cfg: &TriaxialConfig,
        controls: triaxial::Controls,
        borehole: f64,
    ) -> Result<Self> {
        let centre = plate_centre(spec)?;
        let t = triaxial::Test::<R, E>::new(spec, model, cfg, controls)?;
        let observer = Observer::new(t.world(), centre, 0.5 * borehole);
        Ok(Plate {
            t,
            observer,
            particles: spec.disks.len(),
        })
    }

    /// Rebuilds the plate test from a checkpoint.
    pub fn resume(
        spec: &Specimen,
        model: &Model,
        cfg: &TriaxialConfig,
        controls: triaxial::Controls,
        world: &[u8],
        st: PlateState,
    ) -> Result<Self> {
        plate_centre(spec)?;
        let t = triaxial::Test::<R, E>::resume(spec, model, cfg, controls, world, st.test)?;
        Ok(Plate {
            t,
            observer: st.observer,
            particles: spec.disks.len(),
        })
    }

    /// The world.
    pub fn world(&self) -> &LabWorld<R, E> {
        self.t.world()
    }

    fn sigma1(&self) -> f64 {
        self.t.last_point().map_or(0.0, |p: &CurvePoint| p.sigma1)
    }

    /// One step; `point(sigma1, convergence)` is told of every curve point (SI).
    pub fn tick(&mut self, point: &mut impl FnMut(f64, f64)) -> Result<()> {
        let mut recorded = false;
        self.t.tick(&mut |e| {
            if let triaxial::Event::Point(..) = e {
                recorded = true;
            }
        })?;
        let s1 = self.sigma1();
        if recorded {
            let p = self.observer.record(self.t.world(), s1);
            point(s1, p.convergence);
        } else if self.t.steps().is_multiple_of(BREAK_SCAN) {
            self.observer.scan(self.t.world(), s1);
        }
        Ok(())
    }

    /// What the test has produced so far.
    pub fn result(&self) -> TwhcResult {
        let r = self.t.result();
        result_of(
            self.t.world(),
            &self.observer,
            0.0,
            self.particles,
            r.dt,
            r.stop_reason,
        )
    }

    /// The compression curve of the same run (sigma1, sigma3, strains).
    pub fn compression(&self) -> triaxial::TriaxialResult {
        self.t.result()
    }
}

impl<R: Real, E: EffectSet<R>> Plate<R, E> {
    /// Whether the run has ended.
    pub fn done(&self) -> bool {
        self.t.done()
    }
    /// Steps taken.
    pub fn steps(&self) -> u64 {
        self.t.steps()
    }
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn membrane_forces_have_no_resultant_and_no_moment_on_any_shape() {
        // A lumpy, off-centre closed chain.
        let pts: Vec<(f64, f64)> = (0..37)
            .map(|k| {
                let t = 2.0 * PI * k as f64 / 37.0;
                let r = 0.03 * (1.0 + 0.1 * (3.0 * t).sin() + 0.05 * (7.0 * t).cos());
                (0.01 + r * t.cos(), -0.02 + r * t.sin())
            })
            .collect();
        let p = 10e6;
        let f = membrane_forces(&pts, p);
        let (fx, fy) = f.iter().fold((0.0, 0.0), |a, b| (a.0 + b.0, a.1 + b.1));
        let m: f64 = pts.iter().zip(&f).map(|(x, g)| x.0 * g.1 - x.1 * g.0).sum();
        let total: f64 = f.iter().map(|g| g.0.hypot(g.1)).sum();
        assert!(
            fx.hypot(fy) < 1e-12 * total,
            "resultant {fx} {fy} of {total}"
        );
        assert!(m.abs() < 1e-12 * total * 0.03, "moment {m}");
        // On a circle the load is the pressure times the perimeter, pointing inwards.
        let circle: Vec<(f64, f64)> = (0..400)
            .map(|k| {
                let t = 2.0 * PI * k as f64 / 400.0;
                (0.03 * t.cos(), 0.03 * t.sin())
            })
            .collect();
        let f = membrane_forces(&circle, p);
        let total: f64 = f.iter().map(|g| g.0.hypot(g.1)).sum();
        assert!((total / (p * 2.0 * PI * 0.03) - 1.0).abs() < 1e-4);
        assert!(f[0].0 < 0.0 && f[0].1.abs() < 1e-9 * total);
    }

    #[test]
    fn the_membrane_bridges_a_dent() {
        // A square with one point pushed in on its right side: the hull leaves it out.
        let pts = [(0.0, 0.0), (1.0, 0.0), (0.7, 0.5), (1.0, 1.0), (0.0, 1.0)];
        assert_eq!(convex_hull(&pts), vec![0, 1, 3, 4]);
    }

    fn pt(p: f64, c: f64, broken: usize) -> TwhcPoint {
        TwhcPoint {
            time: p * 1e-7,
            pressure: p,
            convergence: c,
            directions: [c; 4],
            broken_tension: broken,
            broken_shear: 0,
        }
    }

    #[test]
    fn onset_finds_the_elastic_line_and_the_first_point_above_1_25_times_it() {
        // Elastic at 2e-9 m/Pa up to 10 MPa, where 0.5 % of 1000 bonds are broken; then the
        // convergence grows as (p - 10 MPa)^2 and crosses 1.25 x the line at 15 MPa.
        let s = 2e-9;
        let curve: Vec<TwhcPoint> = (0..=40)
            .map(|k| {
                let p = 0.5e6 * k as f64;
                let extra = if p > 10e6 {
                    0.25 * s * 15e6 * ((p - 10e6) / 5e6).powi(2)
                } else {
                    0.0
                };
                pt(p, s * p + extra, if p >= 10e6 { 5 + k } else { 0 })
            })
            .collect();
        let o = onset(&curve, 1000);
        assert_eq!(o.elastic_end, Some(20));
        assert!((o.slope / s - 1.0).abs() < 1e-9 && o.intercept.abs() < 1e-15);
        let k = o.failure.unwrap();
        assert!(
            curve[k].pressure > 15e6 && curve[k - 1].pressure <= 15e6,
            "{}",
            curve[k].pressure
        );
    }

    #[test]
    fn breakout_axis_is_the_doubled_angle_mean_of_opposite_pairs() {
        let a = 7.5e-3;
        let mut breaks = Vec::new();
        // Two opposite clusters about 80 and 260 degrees, near the wall; a far break elsewhere.
        for (k, deg) in [76.0f64, 80.0, 84.0, 256.0, 260.0, 264.0]
            .iter()
            .enumerate()
        {
            let r = a + 1e-3 * (1 + k % 3) as f64;
            let t = deg.to_radians();
            breaks.push(Break {
                time: k as f64,
                pressure: 0.0,
                kind: 2,
                x: r * t.cos(),
                y: r * t.sin(),
            });
        }
        breaks.push(Break {
            time: 0.0,
            pressure: 0.0,
            kind: 3,
            x: 0.05,
            y: 0.0,
        });
        let b = breakout(&breaks, a, f64::INFINITY).unwrap();
        assert!((b.angle_deg - 80.0).abs() < 1e-6, "{}", b.angle_deg);
        assert!((b.depth - 3e-3).abs() < 1e-9, "{}", b.depth);
        assert_eq!(b.breaks, 6);
    }
}
