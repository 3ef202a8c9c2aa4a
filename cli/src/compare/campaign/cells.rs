//! One cell of a measurement file: read as text or as a finite number inside its accepted
//! range, every error naming the file, line and column; and the ranges of each quantity.

use super::header::Columns;
use crate::error::{CliError, Result};

/// A cell reader that names the file, line and column of anything wrong.
pub(super) struct Cells<'a> {
    pub(super) file: &'a str,
    pub(super) cols: &'a Columns,
    pub(super) line: u64,
    pub(super) record: &'a csv::StringRecord,
}

impl Cells<'_> {
    pub(super) fn err(&self, col: usize, what: String) -> CliError {
        CliError::Input(format!(
            "{}:{}: column {} ({}): {what}",
            self.file,
            self.line,
            col + 1,
            self.cols.names[col]
        ))
    }

    pub(super) fn text(&self, col: usize) -> &str {
        self.record.get(col).unwrap_or("").trim()
    }

    /// A required cell, as a finite number within `range`.
    pub(super) fn number(&self, col: usize, range: (f64, f64), accepted: &str) -> Result<f64> {
        let t = self.text(col);
        if t.is_empty() {
            return Err(self.err(col, "empty cell: a number is required".into()));
        }
        let x: f64 = t
            .parse()
            .map_err(|_| self.err(col, format!("{t:?} is not a number")))?;
        if !(x.is_finite() && x >= range.0 && x <= range.1) {
            return Err(self.err(col, format!("{t} is out of range: accepted {accepted}")));
        }
        Ok(x)
    }

    /// An optional cell: empty is `None`.
    pub(super) fn optional(
        &self,
        col: Option<usize>,
        range: (f64, f64),
        accepted: &str,
    ) -> Result<Option<f64>> {
        match col {
            Some(c) if !self.text(c).is_empty() => self.number(c, range, accepted).map(Some),
            _ => Ok(None),
        }
    }

    /// A column that rows of this kind need but the header lacks.
    pub(super) fn missing(&self, name: &str, why: &str) -> CliError {
        CliError::Input(format!(
            "{}:{}: missing column {name} ({why}); the header has: {}",
            self.file,
            self.line,
            self.cols.names.join(",")
        ))
    }
}

/// Axial strain cells: fractions, with room for a small negative start (seating, noise).
pub(super) const STRAIN_RANGE: (f64, f64) = (-0.05, 0.5);
pub(super) const STRAIN_ACCEPTED: &str = "a fraction in [-0.05, 0.5] (not per cent)";
/// Lateral and volumetric strain cells (contraction positive): a dilatant specimen goes well
/// below zero (a triaxial run's own curve.csv reaches -0.2 and more after the peak), so only
/// what no specimen can do is refused: a side that has closed up (1) or a width doubled (-1).
pub(super) const DEFORMATION_RANGE: (f64, f64) = ((-1.0f64).next_up(), 1.0f64.next_down());
pub(super) const DEFORMATION_ACCEPTED: &str = "a fraction in (-1, 1) (not per cent)";
/// Stress cells, MPa.
pub(super) const STRESS_RANGE: (f64, f64) = (-1e4, 1e4);
pub(super) const STRESS_ACCEPTED: &str = "MPa in [-10000, 10000]";
/// A test's own axial strain rate, 1/s: the `--strain-rate` bound, with zero left out.
pub(super) const RATE_RANGE: (f64, f64) = (1e-6, 1e3);
pub(super) const RATE_ACCEPTED: &str = "1/s in [1e-6, 1000]";
