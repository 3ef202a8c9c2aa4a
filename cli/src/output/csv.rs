//! `curve.csv`: the compression-test curve, also the measurement format of `dem-cli compare`.
//!
//! Columns: `test,kind,confining_mpa,axial_strain,lateral_strain,volumetric_strain,sigma1_mpa,
//! sigma3_mpa,deviatoric_mpa,broken_tension,broken_shear`; compression and contraction
//! positive, strains as fractions. Numbers use shortest round-trip formatting.

use crate::lab::triaxial::CurvePoint;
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
