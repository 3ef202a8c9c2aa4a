//! Measurement files for `dem-cli compare`: campaigns of curves and tables of scalar lab
//! properties, read in one streaming pass (docs/compare.md).
//!
//! A campaign is a CSV file whose rows are curve points, grouped by the `test` column:
//! required `test,kind,confining_mpa,axial_strain,deviatoric_mpa`, optional
//! `volumetric_strain`, `lateral_strain` and `strain_rate_per_s` (the test's own loading
//! rate); rows of `kind=twhc` carry `pressure_mpa, convergence_mm` instead. Other columns are
//! ignored, so every `curve.csv` is a campaign. A scalar table has
//! `test,kind,confining_mpa,property,value` instead (Table 1 of the paper is one). Lines
//! starting with `#` are comments. Values are SI once read.
//!
//! Unload-reload loops are handled by keeping the loading envelope: a point counts only when
//! its axial strain exceeds that of every point kept before it in the same test.
//!
//! This file holds what a measurement is and the files' entry points; the reader is split by
//! job: `header.rs` (the columns), `cells.rs` (one cell, checked against its range),
//! `rows.rs` (a row into its test), `validation.rs` (each test once the file is read),
//! `reader.rs` (the streaming pass that ties them).

mod cells;
mod header;
mod reader;
mod rows;
mod validation;

pub use reader::read_from;

use crate::error::{CliError, Result};
use std::path::Path;

/// Fewest points (on the loading envelope) a measured curve must have to be compared.
pub const MIN_POINTS: usize = 5;

/// The kind of lab test a row belongs to.
#[derive(Debug, Clone, Copy, PartialEq, Eq)]
pub enum Kind {
    /// Compression under a confining stress (biaxial in 2D).
    Triaxial,
    /// Unconfined compression.
    Uniaxial,
    /// Thick-walled hollow cylinder test (borehole convergence).
    Twhc,
}

impl Kind {
    /// Name in files and outputs.
    pub fn name(self) -> &'static str {
        match self {
            Kind::Triaxial => "triaxial",
            Kind::Uniaxial => "uniaxial",
            Kind::Twhc => "twhc",
        }
    }

    fn parse(s: &str) -> Option<Kind> {
        match s {
            "triaxial" => Some(Kind::Triaxial),
            "uniaxial" => Some(Kind::Uniaxial),
            "twhc" => Some(Kind::Twhc),
            _ => None,
        }
    }
}

/// Where a test came from, for error messages and the report.
#[derive(Debug, Clone, PartialEq, serde::Serialize, serde::Deserialize)]
pub struct Origin {
    /// The file, as given.
    pub file: String,
    /// Line of the test's first row (1-based, comments counted).
    pub line: u64,
}

/// A measured compression curve (triaxial or uniaxial), on its loading envelope.
#[derive(Debug, Clone, PartialEq)]
pub struct CurveTest {
    /// Test name.
    pub name: String,
    /// Triaxial or uniaxial.
    pub kind: Kind,
    /// Confining stress, Pa.
    pub confining: f64,
    /// The test's own axial strain rate, 1/s (column `strain_rate_per_s`), when the campaign
    /// gives one; the run's `--strain-rate` otherwise. Tests at several rates are what tell a
    /// rate-dependent strength from a stronger one.
    pub strain_rate: Option<f64>,
    /// Axial strain (compression positive), strictly increasing.
    pub strain: Vec<f64>,
    /// Deviatoric stress, Pa.
    pub q: Vec<f64>,
    /// Lateral strain (contraction positive), when every point has one (given, or derived
    /// from the volumetric strain).
    pub lateral: Option<Vec<f64>>,
    /// Rows left out because they were not on the loading envelope (unload-reload loops).
    pub off_envelope: usize,
    /// Where it came from.
    pub origin: Origin,
}

/// A measured TWHC curve: borehole convergence against the external pressure.
#[derive(Debug, Clone, PartialEq, serde::Serialize, serde::Deserialize)]
pub struct TwhcTest {
    /// Test name.
    pub name: String,
    /// Confining stress, Pa.
    pub confining: f64,
    /// External pressure, Pa.
    pub pressure: Vec<f64>,
    /// Borehole convergence, m.
    pub convergence: Vec<f64>,
    /// Where it came from.
    pub origin: Origin,
}

/// A scalar lab property of a test.
#[derive(Debug, Clone, Copy, PartialEq, Eq, Hash)]
pub enum Property {
    /// Peak deviatoric stress (the UCS of a uniaxial test).
    PeakDeviatoric,
    /// Axial strain at the peak.
    StrainAtPeak,
    /// Secant Young's modulus at 50 % of the peak.
    YoungsModulus,
    /// Poisson's ratio at the same point.
    PoissonRatio,
    /// Residual deviatoric stress.
    ResidualDeviatoric,
    /// Bulk density of the specimen.
    BulkDensity,
}

/// Property names accepted in a scalar table, the property, and the factor to SI.
const PROPERTIES: &[(&str, Property, f64)] = &[
    ("ucs_mpa", Property::PeakDeviatoric, 1e6),
    ("peak_deviatoric_mpa", Property::PeakDeviatoric, 1e6),
    ("axial_strain_at_peak", Property::StrainAtPeak, 1.0),
    ("youngs_modulus_mpa", Property::YoungsModulus, 1e6),
    ("poisson_ratio", Property::PoissonRatio, 1.0),
    ("residual_deviatoric_mpa", Property::ResidualDeviatoric, 1e6),
    ("bulk_density_kg_m3", Property::BulkDensity, 1.0),
];

impl Property {
    /// Name in outputs (the `summary.json` key).
    pub fn name(self) -> &'static str {
        match self {
            Property::PeakDeviatoric => "peak_deviatoric_mpa",
            Property::StrainAtPeak => "axial_strain_at_peak",
            Property::YoungsModulus => "youngs_modulus_mpa",
            Property::PoissonRatio => "poisson_ratio",
            Property::ResidualDeviatoric => "residual_deviatoric_mpa",
            Property::BulkDensity => "bulk_density_kg_m3",
        }
    }

    /// Factor from SI to the interface unit of [`Property::name`].
    pub fn to_interface(self) -> f64 {
        match self {
            Property::PeakDeviatoric | Property::YoungsModulus | Property::ResidualDeviatoric => {
                1e-6
            }
            _ => 1.0,
        }
    }
}

/// Scalar lab properties of one test (a row group of a scalar table).
#[derive(Debug, Clone, PartialEq)]
pub struct ScalarTest {
    /// Test name.
    pub name: String,
    /// Triaxial or uniaxial.
    pub kind: Kind,
    /// Confining stress, Pa.
    pub confining: f64,
    /// `(property, value in SI)` in file order.
    pub properties: Vec<(Property, f64)>,
    /// Where it came from.
    pub origin: Origin,
}

/// One measured test.
#[derive(Debug, Clone, PartialEq)]
pub enum Measured {
    /// A compression curve.
    Curve(CurveTest),
    /// A TWHC curve.
    Twhc(TwhcTest),
    /// Scalar properties.
    Scalar(ScalarTest),
}

impl Measured {
    /// Test name.
    pub fn name(&self) -> &str {
        match self {
            Measured::Curve(t) => &t.name,
            Measured::Twhc(t) => &t.name,
            Measured::Scalar(t) => &t.name,
        }
    }

    /// Where it came from.
    pub fn origin(&self) -> &Origin {
        match self {
            Measured::Curve(t) => &t.origin,
            Measured::Twhc(t) => &t.origin,
            Measured::Scalar(t) => &t.origin,
        }
    }
}

/// Reads a campaign or a scalar table from a file.
pub fn read(path: &Path) -> Result<Vec<Measured>> {
    let file = std::fs::File::open(path).map_err(|e| {
        CliError::Input(format!(
            "cannot read the measurement file {}: {e}",
            path.display()
        ))
    })?;
    read_from(
        std::io::BufReader::with_capacity(1 << 16, file),
        &path.display().to_string(),
    )
}

/// The `--measured FILE ...` flags that name fingerprinted files again, for the reproduce
/// commands a resumable command prints.
pub fn measured_flags(files: &[(String, u64)]) -> String {
    files
        .iter()
        .map(|f| format!("--measured {}", f.0))
        .collect::<Vec<_>>()
        .join(" ")
}

/// The measurement files as absolute paths, each with a checksum of its bytes: what a
/// resumable command keeps so that a resume reads the same campaign, or refuses.
pub fn fingerprint(files: &[std::path::PathBuf]) -> Result<Vec<(String, u64)>> {
    let mut out = Vec::new();
    for f in files {
        let read = |e: std::io::Error| {
            CliError::Input(format!(
                "cannot read the measurement file {}: {e}",
                f.display()
            ))
        };
        let abs = std::fs::canonicalize(f).map_err(read)?;
        let bytes = std::fs::read(&abs).map_err(read)?;
        out.push((abs.display().to_string(), crate::checkpoint::fnv64(&bytes)));
    }
    Ok(out)
}

/// The campaign read again from [`fingerprint`]ed files, refused if one changed since `run`
/// ("the calibration", "the diagnosis") started.
pub fn read_fingerprinted(
    files: &[(String, u64)],
    keep: &[String],
    run: &str,
) -> Result<Vec<Measured>> {
    let mut paths = Vec::new();
    for (f, sum) in files {
        let bytes = std::fs::read(f)
            .map_err(|e| CliError::Input(format!("cannot read the measurement file {f}: {e}")))?;
        if crate::checkpoint::fnv64(&bytes) != *sum {
            let short = run.trim_start_matches("the ");
            return Err(CliError::Input(format!(
                "{f} changed since {run} started: a resumed {short} needs the same campaign"
            )));
        }
        paths.push(std::path::PathBuf::from(f));
    }
    read_all(&paths, keep)
}

/// Reads every measurement file of a comparison: test names unique across the files, only
/// the tests named in `keep` (all when empty).
pub fn read_all(files: &[std::path::PathBuf], keep: &[String]) -> Result<Vec<Measured>> {
    let mut measured: Vec<Measured> = Vec::new();
    let mut names = std::collections::HashSet::new();
    for f in files {
        for m in read(f)? {
            if !names.insert(m.name().to_string()) {
                return Err(CliError::Input(format!(
                    "{}:{}: column 1 (test): test {:?} appears in two files; test names must be unique",
                    m.origin().file,
                    m.origin().line,
                    m.name()
                )));
            }
            measured.push(m);
        }
    }
    if !keep.is_empty() {
        for t in keep {
            if !names.contains(t.as_str()) {
                let mut all: Vec<&str> = measured.iter().map(|m| m.name()).collect();
                all.sort_unstable();
                return Err(CliError::bad(
                    "--test",
                    t,
                    &format!("one of {}", all.join(", ")),
                ));
            }
        }
        measured.retain(|m| keep.iter().any(|t| t == m.name()));
    }
    Ok(measured)
}

#[cfg(test)]
mod tests {
    use super::*;
    use crate::lab::triaxial::CurvePoint;
    use crate::output::csv::triaxial_curve;

    fn read(text: &str) -> Result<Vec<Measured>> {
        read_from(text.as_bytes(), "m.csv")
    }

    fn message(text: &str) -> String {
        match read(text) {
            Err(CliError::Input(m)) => m,
            other => panic!("expected an input error, got {other:?}"),
        }
    }

    const HEAD: &str = "test,kind,confining_mpa,axial_strain,deviatoric_mpa\n";

    fn rows(name: &str, n: usize) -> String {
        (0..n)
            .map(|i| format!("{name},triaxial,2,{},{}\n", i as f64 * 1e-3, i as f64))
            .collect()
    }

    #[test]
    fn a_test_may_carry_its_own_strain_rate_one_per_test() {
        let head = "test,kind,confining_mpa,axial_strain,deviatoric_mpa,strain_rate_per_s\n";
        let at = |name: &str, rate: &str| -> String {
            (0..5)
                .map(|i| format!("{name},triaxial,2,{},{},{rate}\n", i as f64 * 1e-3, i))
                .collect()
        };
        let m = read(&format!("{head}{}{}", at("fast", "2"), at("plain", ""))).unwrap();
        let rate = |k: usize| match &m[k] {
            Measured::Curve(t) => t.strain_rate,
            _ => panic!(),
        };
        assert_eq!((rate(0), rate(1)), (Some(2.0), None));
        let mut mixed = format!("{head}{}", at("t", "2"));
        mixed.push_str("t,triaxial,2,0.01,9,0.5\n");
        let e = message(&mixed);
        assert!(
            e.contains("m.csv:7: column 6 (strain_rate_per_s)") && e.contains("one rate per test"),
            "{e}"
        );
        let e = message(&format!("{head}{}", at("t", "0")));
        assert!(
            e.contains("strain_rate_per_s") && e.contains("[1e-6, 1000]"),
            "{e}"
        );
    }

    #[test]
    fn groups_rows_by_test_and_converts_to_si() {
        let text = format!("{HEAD}{}{}", rows("a", 6), rows("b", 5));
        let m = read(&text).unwrap();
        assert_eq!(m.len(), 2);
        let Measured::Curve(a) = &m[0] else { panic!() };
        assert_eq!(a.strain.len(), 6);
        assert_eq!(a.q[2], 2e6);
        assert_eq!(a.confining, 2e6);
        assert!(a.lateral.is_none());
    }

    #[test]
    fn unload_reload_loops_are_left_out() {
        let text = format!(
            "{HEAD}t,uniaxial,0,0,0\nt,uniaxial,0,0.001,1\nt,uniaxial,0,0.002,2\n\
             t,uniaxial,0,0.0015,1\nt,uniaxial,0,0.0012,0.5\nt,uniaxial,0,0.0018,1.8\n\
             t,uniaxial,0,0.0025,2.4\nt,uniaxial,0,0.003,2.6\n"
        );
        let m = read(&text).unwrap();
        let Measured::Curve(t) = &m[0] else { panic!() };
        assert_eq!(t.off_envelope, 3);
        assert!(t.strain.windows(2).all(|w| w[1] > w[0]));
        assert_eq!(t.strain.len(), 5);
    }

    #[test]
    fn lines_are_counted_with_comments() {
        let text = format!("# source\n{HEAD}{}t,triaxial,2,0.01,x\n", rows("t", 5));
        let m = message(&text);
        assert!(m.starts_with("m.csv:8: column 5 (deviatoric_mpa)"), "{m}");
    }

    #[test]
    fn bad_cells_name_line_and_column() {
        let m = message(&format!("{HEAD}{}t,shear,2,0.01,1\n", rows("t", 5)));
        assert!(m.contains("m.csv:7: column 2 (kind)"), "{m}");
        let m = message("test,kind,confining_mpa,axial_strain\nt,triaxial,2,0\n");
        assert!(m.contains("m.csv:2") && m.contains("deviatoric_mpa"), "{m}");
        let m = message(&format!("{HEAD}{}", rows("t", 3)));
        assert!(
            m.contains("m.csv:2: column 1 (test)") && m.contains("3 point"),
            "{m}"
        );
    }

    #[test]
    fn regression_a_strongly_dilatant_triaxial_curve_csv_is_a_valid_campaign() {
        // A dilatant specimen's sides move out: lateral and area strain far below -0.05, as
        // in a triaxial run's own curve.csv after the peak.
        let curve: Vec<CurvePoint> = (0..8)
            .map(|i| {
                let (ea, el) = (i as f64 * 2e-3, -0.04 * i as f64);
                CurvePoint {
                    axial_strain: ea,
                    lateral_strain: el,
                    volumetric_strain: 1.0 - (1.0 - ea) * (1.0 - el),
                    sigma1: 2e6 + 1e6 * i as f64,
                    sigma3: 2e6,
                    broken_tension: 0,
                    broken_shear: 0,
                }
            })
            .collect();
        assert!(curve[7].lateral_strain < -0.05 && curve[7].volumetric_strain < -0.05);
        let text = triaxial_curve("dilatant", "triaxial", 2.0, &curve);
        let m = read(&text).unwrap();
        let Measured::Curve(t) = &m[0] else { panic!() };
        let lateral = t.lateral.as_ref().unwrap();
        assert_eq!(lateral[7], curve[7].lateral_strain);
    }

    #[test]
    fn a_lateral_or_volumetric_strain_outside_minus_one_to_one_is_refused() {
        let head = "test,kind,confining_mpa,axial_strain,deviatoric_mpa,lateral_strain\n";
        let ok = "t,triaxial,2,0.001,1,-0.5\n";
        let m = message(&format!("{head}{ok}t,triaxial,2,0.002,1,-1\n"));
        assert!(m.contains("m.csv:3: column 6 (lateral_strain)"), "{m}");
        assert!(m.contains("(-1, 1)"), "{m}");
        let m = message(&format!("{head}{ok}t,triaxial,2,0.002,1,1.5\n"));
        assert!(m.contains("m.csv:3: column 6 (lateral_strain)"), "{m}");
        // Per cent for a fraction, the mistake the bound is there to catch.
        let head = "test,kind,confining_mpa,axial_strain,deviatoric_mpa,volumetric_strain\n";
        let m = message(&format!("{head}t,triaxial,2,0.001,1,-20\n"));
        assert!(m.contains("m.csv:2: column 6 (volumetric_strain)"), "{m}");
        // An area strain in range whose lateral strain is not: the dilation of a width doubled.
        let m = message(&format!("{head}t,triaxial,2,0.4,1,-0.95\n"));
        assert!(
            m.contains("m.csv:2: column 6 (volumetric_strain)") && m.contains("lateral strain"),
            "{m}"
        );
    }

    #[test]
    fn scalar_tables_and_twhc_rows() {
        let m = read(
            "test,kind,confining_mpa,property,value\nc10,uniaxial,0,ucs_mpa,4.96\nc10,uniaxial,0,poisson_ratio,0.243\n",
        )
        .unwrap();
        let Measured::Scalar(s) = &m[0] else { panic!() };
        assert_eq!(s.properties[0], (Property::PeakDeviatoric, 4.96e6));
        let text: String =
            std::iter::once("test,kind,confining_mpa,pressure_mpa,convergence_mm\n".to_string())
                .chain((0..5).map(|i| format!("h,twhc,5,{i},{}\n", i as f64 * 0.1)))
                .collect();
        let m = read(&text).unwrap();
        let Measured::Twhc(t) = &m[0] else { panic!() };
        assert_eq!(t.convergence.len(), 5);
    }

    #[test]
    fn a_twhc_curve_csv_reads_as_a_campaign_without_confining_mpa() {
        let curve: Vec<crate::lab::twhc::TwhcPoint> = (0..6)
            .map(|k| crate::lab::twhc::TwhcPoint {
                time: k as f64 * 1e-2,
                pressure: k as f64 * 1e6,
                convergence: k as f64 * 3e-5,
                directions: [k as f64 * 3e-5; 4],
                broken_tension: k,
                broken_shear: 0,
            })
            .collect();
        let m = read(&crate::output::csv::twhc_curve("twhc", &curve)).unwrap();
        let Measured::Twhc(t) = &m[0] else { panic!() };
        assert_eq!((t.name.as_str(), t.confining), ("twhc", 0.0));
        assert_eq!(t.pressure.len(), 6);
        assert!((t.pressure[5] - 5e6).abs() < 1e-6);
        assert!((t.convergence[5] - 1.5e-4).abs() < 1e-12);
        // Compression rows still need the column.
        let e = read("test,kind,axial_strain,deviatoric_mpa\nt,triaxial,0,0\n").unwrap_err();
        assert!(e.to_string().contains("confining_mpa"), "{e}");
    }
}
