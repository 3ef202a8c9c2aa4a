//! `curve.csv`: the compression-test curve, also the measurement format of `dem-cli compare`;
//! the TWHC test's curve (`kind=twhc`, read by `compare` too) and its `broken_bonds.csv`.
//!
//! Columns: `test,kind,confining_mpa,axial_strain,lateral_strain,volumetric_strain,sigma1_mpa,
//! sigma3_mpa,deviatoric_mpa,broken_tension,broken_shear`; compression and contraction
//! positive, strains as fractions. Numbers use shortest round-trip formatting.

use crate::lab::triaxial::CurvePoint;
use crate::lab::twhc::{Break, TwhcPoint};
use std::fmt::Write as _;

/// Header of a compression curve.
pub const TRIAXIAL_HEADER: &str =
    "test,kind,confining_mpa,axial_strain,lateral_strain,volumetric_strain,sigma1_mpa,sigma3_mpa,deviatoric_mpa,broken_tension,broken_shear";

/// The CSV text of a compression curve.
pub fn triaxial_curve(test: &str, kind: &str, confining_mpa: f64, curve: &[CurvePoint]) -> String {
    let mut s = String::with_capacity(120 * (curve.len() + 1));
    s.push_str(TRIAXIAL_HEADER);
    s.push('\n');
    for p in curve {
        let _ = writeln!(
            s,
            "{test},{kind},{confining_mpa},{},{},{},{},{},{},{},{}",
            p.axial_strain,
            p.lateral_strain,
            p.volumetric_strain,
            p.sigma1 / 1e6,
            p.sigma3 / 1e6,
            p.q() / 1e6,
            p.broken_tension,
            p.broken_shear
        );
    }
    s
}

/// Header of a TWHC curve (convergence: reduction of the borehole's diameter, mm; the
/// simulated time last, for the convergence during a hold).
pub const TWHC_HEADER: &str = "test,kind,pressure_mpa,convergence_mm,convergence_0_mm,convergence_45_mm,convergence_90_mm,convergence_135_mm,broken_tension,broken_shear,time_s";

/// The CSV text of a TWHC curve (`kind` = `twhc`).
pub fn twhc_curve(test: &str, curve: &[TwhcPoint]) -> String {
    let mut s = String::with_capacity(140 * (curve.len() + 1));
    s.push_str(TWHC_HEADER);
    s.push('\n');
    for p in curve {
        let d = p.directions;
        let _ = writeln!(
            s,
            "{test},twhc,{},{},{},{},{},{},{},{},{}",
            p.pressure / 1e6,
            p.convergence * 1e3,
            d[0] * 1e3,
            d[1] * 1e3,
            d[2] * 1e3,
            d[3] * 1e3,
            p.broken_tension,
            p.broken_shear,
            p.time
        );
    }
    s
}

/// The CSV text of a mean TWHC curve (replicas averaged: pressure and mean convergence only,
/// SI in), a campaign `compare` reads like a full one.
pub fn twhc_mean_curve(test: &str, pressure: &[f64], convergence: &[f64]) -> String {
    let mut s = String::from("test,kind,pressure_mpa,convergence_mm\n");
    for (p, c) in pressure.iter().zip(convergence) {
        let _ = writeln!(s, "{test},twhc,{},{}", p / 1e6, c * 1e3);
    }
    s
}

/// Header of the bond-break record (position relative to the hole's initial centre).
pub const BREAKS_HEADER: &str = "time_s,pressure_mpa,kind,x_mm,y_mm,radius_mm,angle_deg";

/// The CSV text of the bond-break record, in the order the breaks were seen.
pub fn broken_bonds(breaks: &[Break]) -> String {
    let mut s = String::with_capacity(80 * (breaks.len() + 1));
    s.push_str(BREAKS_HEADER);
    s.push('\n');
    for b in breaks {
        let kind = if b.kind == 2 { "tension" } else { "shear" };
        let _ = writeln!(
            s,
            "{},{},{kind},{},{},{},{}",
            b.time,
            b.pressure / 1e6,
            b.x * 1e3,
            b.y * 1e3,
            b.radius() * 1e3,
            b.angle().to_degrees()
        );
    }
    s
}
