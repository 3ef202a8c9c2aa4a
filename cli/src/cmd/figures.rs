//! Figures of a compression test: `plot.svg` and the VTK snapshot series.

use crate::error::Result;
use crate::lab::triaxial::{Snapshot, TriaxialResult};
use crate::output::summary::CompressionSummary;
use crate::output::{atomic, plot, vtk};
use std::path::Path;

/// Writes `plot.svg` and, when the run took snapshots, `snapshot-NNNN.vtp` and `snapshots.pvd`.
pub fn triaxial(
    dir: &Path,
    kind: &str,
    confining: f64,
    r: &TriaxialResult,
    summary: &CompressionSummary,
) -> Result<()> {
    let q: Vec<(f64, f64)> = r
        .curve
        .iter()
        .map(|p| (p.axial_strain, p.q() / 1e6))
        .collect();
    let ev: Vec<(f64, f64)> = r
        .curve
        .iter()
        .map(|p| (p.axial_strain, p.volumetric_strain))
        .collect();
    let series = [
        plot::Series {
            label: "deviatoric stress q (MPa)",
            points: &q,
            axis: plot::Axis::Left,
            dashed: false,
        },
        plot::Series {
            label: "volumetric strain (contraction +)",
            points: &ev,
            axis: plot::Axis::Right,
            dashed: true,
        },
    ];
    let mut title = format!(
        "{kind} test, {confining} MPa confining: peak q {:.2} MPa, E {:.0} MPa, nu {:.3}",
        summary.peak_deviatoric_mpa, summary.youngs_modulus_mpa, summary.poisson_ratio
    );
    let effects = summary.run.model.params.effects_label();
    if !effects.is_empty() {
        title.push_str(&format!("; effects {effects}"));
    }
    let chart = plot::Chart {
        title: &title,
        x_label: "axial strain (-)",
        y_left: "deviatoric stress q (MPa)",
        y_right: Some("volumetric strain (-)"),
        series: &series,
        bands: &[],
    };
    atomic::write(&dir.join("plot.svg"), plot::svg(&chart).as_bytes())?;
    for (k, snap) in r.snapshots.iter().enumerate() {
        snapshot(dir, k, snap)?;
    }
    if !r.snapshots.is_empty() {
        let times: Vec<f64> = r.snapshots.iter().map(|s| s.time).collect();
        self::series(dir, &times)?;
    }
    Ok(())
}

/// The file name of snapshot `k`.
pub fn snapshot_name(k: usize) -> String {
    format!("snapshot-{k:04}.vtp")
}

/// A snapshot's disks and bonds as the VTK and picture writers take them.
pub fn vtk_parts(s: &Snapshot) -> (Vec<vtk::SnapshotDisk>, Vec<vtk::SnapshotBond>) {
    let disks = s
        .disks
        .iter()
        .map(|d| vtk::SnapshotDisk {
            x: d[0],
            y: d[1],
            r: d[2],
            vx: d[3],
            vy: d[4],
            rot: d[5],
            spin: d[6],
        })
        .collect();
    let bonds = s
        .bonds
        .iter()
        .map(|&(i, j, kind)| vtk::SnapshotBond { i, j, kind })
        .collect();
    (disks, bonds)
}

/// Writes snapshot `k` as `snapshot-NNNN.vtp` (as it is taken, so that a long run does not
/// hold its snapshots in memory or in its checkpoints).
pub fn snapshot(dir: &Path, k: usize, s: &Snapshot) -> Result<()> {
    let (disks, bonds) = vtk_parts(s);
    atomic::write(
        &dir.join(snapshot_name(k)),
        vtk::vtp(&disks, &bonds, s.time).as_bytes(),
    )
}

/// Writes `damage.svg`: the specimen of `s` with its broken bonds coloured by kind.
pub fn damage(dir: &Path, s: &Snapshot, title: &str) -> Result<()> {
    let (disks, bonds) = vtk_parts(s);
    atomic::write(
        &dir.join("damage.svg"),
        crate::output::picture::damage_svg(&disks, &bonds, title).as_bytes(),
    )
}

/// Writes `snapshots.pvd`, the series of the snapshots taken at `times` (s).
pub fn series(dir: &Path, times: &[f64]) -> Result<()> {
    let entries: Vec<(f64, String)> = times
        .iter()
        .enumerate()
        .map(|(k, &t)| (t, snapshot_name(k)))
        .collect();
    atomic::write(&dir.join("snapshots.pvd"), vtk::pvd(&entries).as_bytes())
}
