//! Figures of a compression test: `plot.svg`, the crack pictures `cracks-peak.svg` and
//! `cracks-end.svg`, and the VTK snapshot series (disks and bonds, and the contact forces).

use crate::error::Result;
use crate::lab::triaxial::{ChosenFrame, FrameSource, Kept, Snapshot, TriaxialResult};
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
    let peak_label = format!(
        "peak q {:.2} MPa at axial strain {:.4}",
        summary.peak_deviatoric_mpa, summary.axial_strain_at_peak
    );
    let peak = [plot::Mark {
        x: summary.axial_strain_at_peak,
        y: summary.peak_deviatoric_mpa,
        label: &peak_label,
    }];
    // A curve with no point has no peak to mark.
    let marks = plot::Marks {
        points: if r.curve.is_empty() { &[] } else { &peak },
        dotted: &[],
    };
    atomic::write(
        &dir.join("plot.svg"),
        plot::svg_marked(&chart, &marks).as_bytes(),
    )?;
    for (k, snap) in r.snapshots.iter().enumerate() {
        snapshot(dir, &snapshot_stem(k), snap)?;
    }
    if !r.snapshots.is_empty() {
        let times: Vec<f64> = r.snapshots.iter().map(|s| s.time).collect();
        self::series(dir, &times)?;
    }
    Ok(())
}

/// The file stem of snapshot `k` of the final series (`snapshot-NNNN`): its disks and bonds
/// are `STEM.vtp`, its contact forces `STEM-forces.vtp`.
pub fn snapshot_stem(k: usize) -> String {
    format!("snapshot-{k:04}")
}

/// The file name of snapshot `k`.
pub fn snapshot_name(k: usize) -> String {
    format!("{}.vtp", snapshot_stem(k))
}

/// The file stem of candidate frame `id`, kept while the run goes on (docs/triaxial.md,
/// "Snapshots"): the finished run renames the chosen ones and deletes the rest.
pub fn candidate_stem(id: usize) -> String {
    format!("frame-candidate-{id:05}")
}

/// Deletes candidate frame `id`'s files; one already gone (a resumed run repeating what it
/// did after its last checkpoint) is not an error.
pub fn drop_candidate(dir: &Path, id: usize) -> Result<()> {
    for name in [
        format!("{}.vtp", candidate_stem(id)),
        format!("{}-forces.vtp", candidate_stem(id)),
    ] {
        match std::fs::remove_file(dir.join(&name)) {
            Err(e) if e.kind() != std::io::ErrorKind::NotFound => {
                return Err(crate::error::CliError::Other(format!(
                    "cannot delete {}: {e}",
                    dir.join(name).display()
                )))
            }
            _ => {}
        }
    }
    Ok(())
}

/// Writes the final `--snapshots` series of a finished run: each chosen frame as
/// `snapshot-NNNN.vtp` and `snapshot-NNNN-forces.vtp` (a kept candidate renamed, the peak's
/// and the end's written from their states), `snapshots.pvd`, and deletes the candidates
/// not chosen.
pub fn finish_frames(
    dir: &Path,
    frames: &[ChosenFrame],
    kept: &[Kept],
    peak: Option<&Snapshot>,
    end: &Snapshot,
) -> Result<()> {
    let rename = |from: String, to: String| {
        std::fs::rename(dir.join(&from), dir.join(&to)).map_err(|e| {
            crate::error::CliError::Other(format!(
                "cannot rename {} to {to}: {e}",
                dir.join(&from).display()
            ))
        })
    };
    for (k, f) in frames.iter().enumerate() {
        let stem = snapshot_stem(k);
        match f.source {
            FrameSource::Kept(id) => {
                let from = candidate_stem(id as usize);
                rename(format!("{from}.vtp"), format!("{stem}.vtp"))?;
                rename(format!("{from}-forces.vtp"), format!("{stem}-forces.vtp"))?;
            }
            FrameSource::Peak => {
                if let Some(p) = peak {
                    snapshot(dir, &stem, p)?;
                }
            }
            FrameSource::End => snapshot(dir, &stem, end)?,
        }
    }
    for c in kept {
        if !frames.iter().any(|f| f.source == FrameSource::Kept(c.id)) {
            drop_candidate(dir, c.id as usize)?;
        }
    }
    let times: Vec<f64> = frames.iter().map(|f| f.time).collect();
    series(dir, &times)
}

/// Writes `cracks-peak.svg` and `cracks-end.svg`: the specimen with its bonds broken in
/// tension and in shear at the peak (the state at the highest q; left out when there is
/// none) and at the end of the run.
pub fn cracks(dir: &Path, what: &str, peak: Option<&Snapshot>, end: &Snapshot) -> Result<()> {
    if let Some(p) = peak {
        let title = format!(
            "{what}: broken bonds at the peak (axial strain {:.5})",
            p.axial_strain
        );
        picture(dir, "cracks-peak.svg", p, &title)?;
    }
    let title = format!(
        "{what}: broken bonds at the end (axial strain {:.5})",
        end.axial_strain
    );
    picture(dir, "cracks-end.svg", end, &title)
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

/// Writes snapshot `s` as `STEM.vtp` (disks and bonds) and `STEM-forces.vtp` (the contact
/// forces), as it is taken, so that a long run does not hold its snapshots in memory or in
/// its checkpoints.
pub fn snapshot(dir: &Path, stem: &str, s: &Snapshot) -> Result<()> {
    let (disks, bonds) = vtk_parts(s);
    atomic::write(
        &dir.join(format!("{stem}.vtp")),
        vtk::vtp(&disks, &bonds, s.time).as_bytes(),
    )?;
    let forces: Vec<vtk::SnapshotForce> = s
        .forces
        .iter()
        .map(|f| vtk::SnapshotForce {
            i: f.i,
            j: f.j,
            normal: f.normal,
            shear: f.shear,
            bonded: f.bonded,
        })
        .collect();
    atomic::write(
        &dir.join(format!("{stem}-forces.vtp")),
        vtk::forces_vtp(&disks, &forces, &s.walls, s.time, s.axial_strain).as_bytes(),
    )
}

/// Writes `name`: the specimen of `s` with its broken bonds coloured by kind.
fn picture(dir: &Path, name: &str, s: &Snapshot, title: &str) -> Result<()> {
    let (disks, bonds) = vtk_parts(s);
    atomic::write(
        &dir.join(name),
        crate::output::picture::damage_svg(&disks, &bonds, title).as_bytes(),
    )
}

/// Writes `damage.svg`: the specimen of `s` with its broken bonds coloured by kind.
pub fn damage(dir: &Path, s: &Snapshot, title: &str) -> Result<()> {
    picture(dir, "damage.svg", s, title)
}

/// Writes `snapshots.pvd`, the series of the snapshots taken at `times` (s): at each time the
/// disks and bonds as part 0 and the contact forces as part 1.
pub fn series(dir: &Path, times: &[f64]) -> Result<()> {
    let entries: Vec<(f64, u32, String)> = times
        .iter()
        .enumerate()
        .flat_map(|(k, &t)| {
            [
                (t, 0, snapshot_name(k)),
                (t, 1, format!("{}-forces.vtp", snapshot_stem(k))),
            ]
        })
        .collect();
    atomic::write(
        &dir.join("snapshots.pvd"),
        vtk::pvd_parts(&entries).as_bytes(),
    )
}
