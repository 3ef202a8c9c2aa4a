//! Each test of a measurement file checked once the whole file is read: enough points on its
//! loading envelope (a TWHC curve: enough points), and a file with at least one test.

use super::rows::Building;
use super::{Measured, MIN_POINTS};
use crate::error::{CliError, Result};

/// The tests gathered from `file`, in the order of their first rows; `test_col` is the
/// `test` column (0-based), named in the errors at each test's first row.
pub(super) fn finish(tests: Vec<Building>, file: &str, test_col: usize) -> Result<Vec<Measured>> {
    let mut out = Vec::with_capacity(tests.len());
    for mut b in tests {
        let origin = b.measured.origin().clone();
        let at = |what: String| {
            CliError::Input(format!(
                "{}:{}: column {} (test): {what}",
                origin.file,
                origin.line,
                test_col + 1
            ))
        };
        match &mut b.measured {
            Measured::Curve(t) => {
                if !b.lateral_ok {
                    t.lateral = None;
                }
                if t.strain.len() < MIN_POINTS {
                    return Err(at(format!(
                        "test {:?} has {} point(s) on its loading envelope; at least {MIN_POINTS} are needed",
                        t.name,
                        t.strain.len()
                    )));
                }
            }
            Measured::Twhc(t) => {
                if t.pressure.len() < MIN_POINTS {
                    return Err(at(format!(
                        "test {:?} has {} point(s); at least {MIN_POINTS} are needed",
                        t.name,
                        t.pressure.len()
                    )));
                }
            }
            Measured::Scalar(_) => {}
        }
        out.push(b.measured);
    }
    if out.is_empty() {
        return Err(CliError::Input(format!(
            "{file}: no measurements in the file (only a header or comments)"
        )));
    }
    Ok(out)
}
