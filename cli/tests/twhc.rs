//! `dem-cli twhc` against closed forms, through the binary: in the elastic range the annulus's
//! mean borehole convergence is Lame's (plane stress) with E and nu measured on the same block
//! in an unconfined biaxial test; the plate with a hole under unequal stresses breaks out at
//! the sides facing the minor stress (Kirsch). Its bad input is in bad_input_table.rs (T rows).

use std::path::{Path, PathBuf};
use std::sync::OnceLock;

mod common;
use common::bin;

fn scratch(name: &str) -> PathBuf {
    common::scratch("twhc", name)
}

fn run_ok(args: &[&str]) {
    let out = bin().args(args).output().unwrap();
    assert!(
        out.status.success(),
        "{args:?}: {}",
        String::from_utf8_lossy(&out.stderr)
    );
}

/// Packs a `width x height` mm block at `rmin` mm with `seed`, once per test process.
fn pack(name: &str, rmin: &str, width: &str, height: &str, seed: &str) -> PathBuf {
    let d = scratch(name);
    let p = d.join("block.txt");
    let ps = p.display().to_string();
    run_ok(&[
        "pack",
        "--rmin",
        rmin,
        "--width",
        width,
        "--height",
        height,
        "--seed",
        seed,
        "--threads",
        "1",
        "--out",
        &ps,
    ]);
    p
}

/// The square 63.5 mm block at Rmin 0.8 mm the annulus is cut from (about 950 disks).
fn square_block() -> &'static Path {
    static B: OnceLock<PathBuf> = OnceLock::new();
    B.get_or_init(|| pack("square", "0.8", "63.5", "63.5", "2"))
}

fn summary(dir: &Path) -> serde_json::Value {
    serde_json::from_str(&std::fs::read_to_string(dir.join("summary.json")).unwrap()).unwrap()
}

fn num(v: &serde_json::Value, key: &str) -> f64 {
    v[key]
        .as_f64()
        .unwrap_or_else(|| panic!("summary.json has no number {key}: {v}"))
}

/// `(pressure MPa, mean convergence mm, bonds broken)` of a curve.csv.
fn curve(dir: &Path) -> Vec<(f64, f64, usize)> {
    let text = std::fs::read_to_string(dir.join("curve.csv")).unwrap();
    let mut lines = text.lines();
    let head: Vec<&str> = lines.next().unwrap().split(',').collect();
    let col = |n: &str| head.iter().position(|h| *h == n).unwrap();
    let (cp, cc, ct, cs) = (
        col("pressure_mpa"),
        col("convergence_mm"),
        col("broken_tension"),
        col("broken_shear"),
    );
    lines
        .map(|l| {
            let v: Vec<&str> = l.split(',').collect();
            (
                v[cp].parse().unwrap(),
                v[cc].parse().unwrap(),
                v[ct].parse::<usize>().unwrap() + v[cs].parse::<usize>().unwrap(),
            )
        })
        .collect()
}

#[test]
fn elastic_convergence_matches_lame_in_plane_stress_within_15_percent() {
    let block = square_block().display().to_string();
    let d = scratch("lame");
    let (u, t) = (d.join("ucs"), d.join("twhc"));
    // E and nu of the same block and material: the hole's wall is in uniaxial hoop
    // compression, so the unconfined biaxial test is the one that measures its stiffness.
    run_ok(&[
        "uniaxial",
        "--specimen",
        &block,
        "--threads",
        "1",
        "--out",
        &u.display().to_string(),
    ]);
    let s = summary(&u);
    let (e, nu) = (num(&s, "youngs_modulus_mpa"), num(&s, "poisson_ratio"));
    // Well inside the elastic range (failure is near 5 MPa at this resolution), at twice the
    // default rate: the elastic convergence is the same within 0.1 % (docs/twhc.md).
    run_ok(&[
        "twhc",
        "--specimen",
        &block,
        "--pressure-max",
        "3",
        "--output-every",
        "0.1",
        "--pressure-rate",
        "25",
        "--threads",
        "1",
        "--out",
        &t.display().to_string(),
    ]);
    let s = summary(&t);
    // The elastic range as docs/twhc.md defines it (fewer than 0.5 % of the bonds broken),
    // without its first tenth, where the disks' inertia still lags the starting ramp.
    let bonds = num(&s, "bonds");
    let pts: Vec<(f64, f64)> = curve(&t)
        .into_iter()
        .filter(|p| (p.2 as f64) < 0.005 * bonds && p.0 >= 0.3)
        .map(|p| (p.0, p.1))
        .collect();
    assert!(pts.len() >= 20, "only {} unbroken points", pts.len());
    let n = pts.len() as f64;
    let (mx, my) = (
        pts.iter().map(|p| p.0).sum::<f64>() / n,
        pts.iter().map(|p| p.1).sum::<f64>() / n,
    );
    let slope = pts.iter().map(|p| (p.0 - mx) * (p.1 - my)).sum::<f64>()
        / pts.iter().map(|p| (p.0 - mx).powi(2)).sum::<f64>();
    // Lame, plane stress, external pressure p on radius b, hole of radius a free: the inward
    // displacement at radius r is p b^2 / (E (b^2 - a^2)) ((1 - nu) r + (1 + nu) a^2 / r),
    // 2 p a b^2 / (E (b^2 - a^2)) at the wall; the gauge reads twice it at its disks' centres.
    // a, r and b are measured on the disks, not the nominal diameters.
    let (a, r, b) = (
        num(&s, "hole_radius_mm"),
        num(&s, "lining_radius_mm"),
        num(&s, "outer_radius_mm"),
    );
    assert!(a > 7.0 && a < 10.0 && b > 27.0 && b < 32.0, "a {a} b {b}");
    let lame = 2.0 * b * b / (e * (b * b - a * a)) * ((1.0 - nu) * r + (1.0 + nu) * a * a / r);
    let ratio = slope / lame;
    assert!(
        (ratio - 1.0).abs() <= 0.15,
        "convergence {slope:.5} mm/MPa, Lame {lame:.5} mm/MPa (E {e:.0} MPa, nu {nu:.3}, a {a:.3}, r {r:.3}, b {b:.3} mm): ratio {ratio:.3}"
    );
}

#[test]
fn plate_breaks_out_at_the_sides_facing_the_minor_stress_as_kirsch_says() {
    let block = pack("plate", "0.8", "63.5", "127", "1");
    let d = scratch("kirsch");
    run_ok(&[
        "twhc",
        "--geometry",
        "plate",
        "--confining",
        "3",
        "--specimen",
        &block.display().to_string(),
        "--threads",
        "1",
        "--out",
        &d.display().to_string(),
    ]);
    let s = summary(&d);
    // sigma1 is vertical (the platens), so the hoop stress peaks at 0 and 180 degrees from the
    // x axis: the breakout axis, taken modulo 180 degrees, must lie within 20 degrees of it.
    let angle = num(&s, "breakout_angle_deg");
    let off = angle.min(180.0 - angle);
    assert!(
        off <= 20.0,
        "breakout axis {angle:.1} deg, {off:.1} deg from Kirsch's"
    );
    assert!(num(&s, "breakout_depth_mm") > 0.0);
    // And the hole closes along sigma1 and opens across it, as Kirsch's displacements say.
    let text = std::fs::read_to_string(d.join("curve.csv")).unwrap();
    let row = text
        .lines()
        .skip(1)
        .map(|l| l.split(',').map(|v| v.to_string()).collect::<Vec<_>>())
        .find(|v| v[2].parse::<f64>().unwrap() > 6.0)
        .unwrap();
    let (c0, c90): (f64, f64) = (row[4].parse().unwrap(), row[6].parse().unwrap());
    assert!(c90 > 0.0 && c90 > c0, "0 deg {c0} mm, 90 deg {c90} mm");
}
