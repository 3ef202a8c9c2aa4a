//! TWHC specimens cut from a genesis block: the annulus and the plate with a central hole,
//! and the mean disk diameter that sizes the smallest hole a lining can wall.

use crate::error::{CliError, Result};
use crate::model::BOND_GAP;
use crate::specimen::{Shape, Specimen};
use std::f64::consts::PI;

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
