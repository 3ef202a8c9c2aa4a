//! `curve.csv`: the compression-test curve, also the measurement format of `dem-cli compare`;
//! the TWHC test's curve (`kind=twhc`, read by `compare` too) and its `broken_bonds.csv`.
//!
//! Columns: `test,kind,confining_mpa,axial_strain,lateral_strain,volumetric_strain,sigma1_mpa,
//! sigma3_mpa,deviatoric_mpa,broken_tension,broken_shear`; compression and contraction
//! positive, strains as fractions. Numbers use shortest round-trip formatting.
//!
//! Every CSV file dem writes goes through [`Table`], the `csv` crate's writer: a field holding
//! a comma, a quote, a line break or `#` (the campaign reader's comment character) is quoted,
//! so a test named `s1, "dry"` reads back as one field; every other field is written as it
//! is, so the files of ordinary names keep their bytes (tests/golden guards them).

use crate::lab::triaxial::CurvePoint;
use crate::lab::twhc::{Break, TwhcPoint};

/// A CSV table built in memory through the `csv` crate (quoting only the fields that need
/// it, records ended by `\n`), its header first.
pub struct Table(csv::Writer<Vec<u8>>);

impl Table {
    /// A table with this header row.
    pub fn new<I, T>(header: I) -> Self
    where
        I: IntoIterator<Item = T>,
        T: AsRef<[u8]>,
    {
        let w = csv::WriterBuilder::new()
            .comment(Some(b'#'))
            .from_writer(Vec::new());
        let mut t = Table(w);
        t.row(header);
        t
    }

    /// A table whose header is the comma-separated `header` (one of the constants here).
    pub fn with_header(header: &str) -> Self {
        Self::new(header.split(','))
    }

    /// Appends one record. Writing to memory cannot fail; the writer refuses only a record
    /// whose field count differs from the header's, which each writer here fixes by
    /// construction, so that is a bug and panics with the record's length.
    pub fn row<I, T>(&mut self, fields: I)
    where
        I: IntoIterator<Item = T>,
        T: AsRef<[u8]>,
    {
        if let Err(e) = self.0.write_record(fields) {
            panic!("a CSV record does not fit its table: {e}");
        }
    }

    /// The table's text.
    pub fn into_string(self) -> String {
        let bytes = match self.0.into_inner() {
            Ok(b) => b,
            Err(e) => panic!("flushing a CSV table to memory failed: {}", e.error()),
        };
        // Every field was a `&str` or a number's Display, so the bytes are UTF-8.
        String::from_utf8(bytes).unwrap_or_else(|e| panic!("a CSV table is not UTF-8: {e}"))
    }
}

/// Header of a compression curve.
pub const TRIAXIAL_HEADER: &str =
    "test,kind,confining_mpa,axial_strain,lateral_strain,volumetric_strain,sigma1_mpa,sigma3_mpa,deviatoric_mpa,broken_tension,broken_shear";

/// The CSV text of a compression curve.
pub fn triaxial_curve(test: &str, kind: &str, confining_mpa: f64, curve: &[CurvePoint]) -> String {
    let mut t = Table::with_header(TRIAXIAL_HEADER);
    triaxial_rows(&mut t, test, kind, confining_mpa, curve);
    t.into_string()
}

/// Appends a compression curve's rows to a table of [`TRIAXIAL_HEADER`] (`sweep`'s
/// `curves.csv` holds several curves under one header).
pub fn triaxial_rows(
    t: &mut Table,
    test: &str,
    kind: &str,
    confining_mpa: f64,
    curve: &[CurvePoint],
) {
    let confining = confining_mpa.to_string();
    for p in curve {
        t.row([
            test,
            kind,
            &confining,
            &p.axial_strain.to_string(),
            &p.lateral_strain.to_string(),
            &p.volumetric_strain.to_string(),
            &(p.sigma1 / 1e6).to_string(),
            &(p.sigma3 / 1e6).to_string(),
            &(p.q() / 1e6).to_string(),
            &p.broken_tension.to_string(),
            &p.broken_shear.to_string(),
        ]);
    }
}

/// Header of a TWHC curve (convergence: reduction of the borehole's diameter, mm; the
/// simulated time last, for the convergence during a hold).
pub const TWHC_HEADER: &str = "test,kind,pressure_mpa,convergence_mm,convergence_0_mm,convergence_45_mm,convergence_90_mm,convergence_135_mm,broken_tension,broken_shear,time_s";

/// The CSV text of a TWHC curve (`kind` = `twhc`).
pub fn twhc_curve(test: &str, curve: &[TwhcPoint]) -> String {
    let mut t = Table::with_header(TWHC_HEADER);
    for p in curve {
        let d = p.directions;
        t.row([
            test,
            "twhc",
            &(p.pressure / 1e6).to_string(),
            &(p.convergence * 1e3).to_string(),
            &(d[0] * 1e3).to_string(),
            &(d[1] * 1e3).to_string(),
            &(d[2] * 1e3).to_string(),
            &(d[3] * 1e3).to_string(),
            &p.broken_tension.to_string(),
            &p.broken_shear.to_string(),
            &p.time.to_string(),
        ]);
    }
    t.into_string()
}

/// The CSV text of a mean TWHC curve (replicas averaged: pressure and mean convergence only,
/// SI in), a campaign `compare` reads like a full one.
pub fn twhc_mean_curve(test: &str, pressure: &[f64], convergence: &[f64]) -> String {
    let mut t = Table::with_header("test,kind,pressure_mpa,convergence_mm");
    for (p, c) in pressure.iter().zip(convergence) {
        t.row([test, "twhc", &(p / 1e6).to_string(), &(c * 1e3).to_string()]);
    }
    t.into_string()
}

/// Header of the bond-break record (position relative to the hole's initial centre).
pub const BREAKS_HEADER: &str = "time_s,pressure_mpa,kind,x_mm,y_mm,radius_mm,angle_deg";

/// The CSV text of the bond-break record, in the order the breaks were seen.
pub fn broken_bonds(breaks: &[Break]) -> String {
    let mut t = Table::with_header(BREAKS_HEADER);
    for b in breaks {
        let kind = if b.kind == 2 { "tension" } else { "shear" };
        t.row([
            &b.time.to_string(),
            &(b.pressure / 1e6).to_string(),
            kind,
            &(b.x * 1e3).to_string(),
            &(b.y * 1e3).to_string(),
            &(b.radius() * 1e3).to_string(),
            &b.angle().to_degrees().to_string(),
        ]);
    }
    t.into_string()
}
