//! The pictures of a compression test (issue 28 item 4), on a coarse UCS run: `--snapshots 5`
//! gives five frames spread over the run made, one at the summary's peak; the forces file of
//! a frame balances: across a horizontal cut, the contact forces carry the platen's load (a
//! free body's equilibrium, not a number of the code's); the crack pictures count the broken
//! bonds that curve.csv records at the peak and at the end.

mod common;

use common::{bin, coarse_specimen, ok, scratch};
use std::path::{Path, PathBuf};

/// Runs the coarse UCS test with five snapshots; its output folder.
fn ucs() -> PathBuf {
    let spec = coarse_specimen("pictures", "1");
    let out = scratch("pictures", "run").join("ucs");
    let mut c = bin();
    c.args([
        "uniaxial",
        "--snapshots",
        "5",
        "--threads",
        "1",
        "-q",
        "--specimen",
    ])
    .arg(&spec)
    .arg("--out")
    .arg(&out);
    ok(c.output().unwrap(), "uniaxial");
    out
}

fn summary(dir: &Path) -> serde_json::Value {
    serde_json::from_slice(&std::fs::read(dir.join("summary.json")).unwrap()).unwrap()
}

/// A `DataArray` of `doc` by name, as numbers.
fn array(doc: &roxmltree::Document, name: &str) -> Vec<f64> {
    let node = doc
        .descendants()
        .find(|n| n.has_tag_name("DataArray") && n.attribute("Name") == Some(name))
        .unwrap_or_else(|| panic!("no DataArray {name}"));
    node.text()
        .unwrap_or("")
        .split_whitespace()
        .map(|t| t.parse().unwrap())
        .collect()
}

/// The final frames' forces files, in order.
fn force_files(dir: &Path) -> Vec<String> {
    let mut v: Vec<String> = std::fs::read_dir(dir)
        .unwrap()
        .map(|e| e.unwrap().file_name().to_string_lossy().into_owned())
        .filter(|n| n.starts_with("snapshot-") && n.ends_with("-forces.vtp"))
        .collect();
    v.sort();
    v
}

/// The vertical force the disks above `y = cut` receive from the disks below it, N/m.
fn force_across(points: &[f64], lines: &[usize], normal: &[f64], shear: &[f64], cut: f64) -> f64 {
    let mut sum = 0.0;
    for (k, pair) in lines.chunks(2).enumerate() {
        let (i, j) = (pair[0], pair[1]);
        let (xi, yi, xj, yj) = (
            points[3 * i],
            points[3 * i + 1],
            points[3 * j],
            points[3 * j + 1],
        );
        let len = (xj - xi).hypot(yj - yi);
        let (nx, ny) = ((xj - xi) / len, (yj - yi) / len);
        // The force on i: compression pushes it away from j; shear along n turned +90 degrees.
        let fy_on_i = -normal[k] * ny + shear[k] * nx;
        if yi > cut && yj <= cut {
            sum += fy_on_i;
        } else if yj > cut && yi <= cut {
            sum -= fy_on_i;
        }
    }
    sum
}

#[test]
fn five_frames_one_at_the_peak_forces_that_balance_and_crack_counts() {
    let dir = ucs();
    let s = summary(&dir);
    let peak_strain = s["axial_strain_at_peak"].as_f64().unwrap();

    // Five frames, each a disks file and a forces file, in the series; no candidate left.
    let forces = force_files(&dir);
    assert_eq!(forces.len(), 5, "{forces:?}");
    for k in 0..5 {
        assert!(dir.join(format!("snapshot-{k:04}.vtp")).exists());
    }
    let names: Vec<String> = std::fs::read_dir(&dir)
        .unwrap()
        .map(|e| e.unwrap().file_name().to_string_lossy().into_owned())
        .collect();
    assert!(
        !names.iter().any(|n| n.starts_with("frame-candidate")),
        "{names:?}"
    );
    let pvd = std::fs::read_to_string(dir.join("snapshots.pvd")).unwrap();
    assert_eq!(pvd.matches("<DataSet").count(), 10);

    // Spread over the run made, one at the peak, the last at the end.
    let curve = std::fs::read_to_string(dir.join("curve.csv")).unwrap();
    let rows: Vec<Vec<String>> = curve
        .lines()
        .skip(1)
        .map(|l| l.split(',').map(str::to_string).collect())
        .collect();
    let strain = |r: &Vec<String>| r[3].parse::<f64>().unwrap();
    let end_strain = strain(rows.last().unwrap());
    let mut strains = Vec::new();
    let mut balanced = 0;
    for f in &forces {
        let text = std::fs::read_to_string(dir.join(f)).unwrap();
        assert!(text.contains("N per metre of thickness"));
        let doc = roxmltree::Document::parse(&text).unwrap();
        let e = array(&doc, "AxialStrain")[0];
        strains.push(e);
        let points = array(&doc, "Points");
        let lines: Vec<usize> = array(&doc, "connectivity")
            .iter()
            .map(|&v| v as usize)
            .collect();
        let normal = array(&doc, "normal_force");
        let shear = array(&doc, "shear_force");
        let bonded = array(&doc, "bonded");
        assert_eq!(normal.len() * 2, lines.len());
        assert_eq!(bonded.len(), normal.len());
        let walls = array(&doc, "WallForce");
        // Bottom and top platens (walls 0 and 2): the disks push them apart.
        let platen = 0.5 * (walls[1].abs() + walls[5].abs());
        // The frames up to the peak are quasi-static: the contact forces across a cut at
        // mid-height carry the platen's load, the upper part's inertia being small beside it.
        if e <= peak_strain && platen > 0.0 {
            let mut ys: Vec<f64> = points.chunks(3).map(|p| p[1]).collect();
            ys.sort_by(f64::total_cmp);
            let cut = ys[ys.len() / 2];
            let across = force_across(&points, &lines, &normal, &shear, cut);
            assert!(
                (across - platen).abs() <= 0.02 * platen,
                "{f}: {across} N/m across mid-height, platens {platen} N/m"
            );
            balanced += 1;
        }
    }
    assert!(balanced >= 2, "{strains:?}");
    assert!(strains.windows(2).all(|w| w[0] < w[1]), "{strains:?}");
    assert!(
        strains.contains(&peak_strain),
        "{strains:?} lacks the peak {peak_strain}"
    );
    assert_eq!(*strains.last().unwrap(), end_strain);
    assert!(strains[0] < 0.25 * end_strain, "{strains:?}");

    // The crack pictures count what curve.csv records at the peak and at the end.
    let counts = |name: &str| {
        let text = std::fs::read_to_string(dir.join(name)).unwrap();
        let doc = roxmltree::Document::parse(&text).unwrap();
        let find = |what: &str| {
            doc.descendants()
                .filter_map(|n| n.text())
                .find_map(|t| {
                    t.strip_prefix(what)
                        .map(|v| v.trim().parse::<usize>().unwrap())
                })
                .unwrap_or_else(|| panic!("{name}: no {what}"))
        };
        (find("broken in tension:"), find("broken in shear:"))
    };
    let broken = |r: &Vec<String>| (r[9].parse().unwrap(), r[10].parse().unwrap());
    let at_peak = rows.iter().find(|r| strain(r) == peak_strain).unwrap();
    assert_eq!(counts("cracks-peak.svg"), broken(at_peak));
    assert_eq!(counts("cracks-end.svg"), broken(rows.last().unwrap()));
    let end = broken(rows.last().unwrap());
    assert!(end.0 + end.1 > 0, "a UCS run to failure breaks bonds");
}
