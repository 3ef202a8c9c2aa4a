//! The header of a measurement file: its column names (each once) and where each column the
//! reader knows stands, refused with the column it lacks before any row is read.

use crate::error::{CliError, Result};
use std::collections::HashMap;
use std::io::Read;

/// The header's column positions.
pub(super) struct Columns {
    pub(super) names: Vec<String>,
    index: HashMap<String, usize>,
}

impl Columns {
    fn get(&self, name: &str) -> Option<usize> {
        self.index.get(name).copied()
    }
}

/// The columns the reader knows, by position (`None`: not in the header).
pub(super) struct Header<'a> {
    pub(super) file: &'a str,
    /// The header's line (comment lines before it are counted).
    line: u64,
    pub(super) cols: Columns,
    pub(super) test: usize,
    pub(super) kind: usize,
    /// A TWHC curve has no confining stress of its own (`dem-cli twhc` writes none): its rows
    /// may leave the column out, and then count as 0 MPa.
    pub(super) confining: Option<usize>,
    /// A scalar table (a `property` or a `value` column), whose two columns are then `prop`
    /// and `value`.
    pub(super) scalar: bool,
    pub(super) prop: usize,
    pub(super) value: usize,
    pub(super) axial: Option<usize>,
    pub(super) deviatoric: Option<usize>,
    pub(super) lateral: Option<usize>,
    pub(super) volumetric: Option<usize>,
    pub(super) pressure: Option<usize>,
    pub(super) convergence: Option<usize>,
    pub(super) rate: Option<usize>,
}

/// A CSV error of `file`, at its line when the reader knows it.
pub(super) fn not_csv(file: &str, e: csv::Error) -> CliError {
    let at = e
        .position()
        .map_or(String::new(), |p| format!(":{}", p.line()));
    CliError::Input(format!("{file}{at}: not a valid CSV file: {e}"))
}

impl<'a> Header<'a> {
    /// Reads the header of `rdr`.
    pub(super) fn read<R: Read>(rdr: &mut csv::Reader<R>, file: &'a str) -> Result<Self> {
        let header = rdr.headers().map_err(|e| not_csv(file, e))?.clone();
        let names: Vec<String> = header.iter().map(|h| h.trim().to_string()).collect();
        // A duplicated column would be read from one of its copies and the other ignored.
        for (j, n) in names.iter().enumerate() {
            if let Some(i) = names[..j].iter().position(|m| m == n) {
                let line = rdr.position().line().saturating_sub(1).max(1);
                return Err(CliError::Input(format!(
                    "{file}:{line}: column {n} appears twice (columns {} and {}): each column once",
                    i + 1,
                    j + 1
                )));
            }
        }
        let index = names
            .iter()
            .enumerate()
            .map(|(i, n)| (n.clone(), i))
            .collect();
        let cols = Columns { names, index };
        // After the header the reader stands at the start of the next line (comment lines
        // before the header are counted too).
        let line = rdr.position().line().saturating_sub(1).max(1);
        let mut h = Header {
            file,
            line,
            test: 0,
            kind: 0,
            confining: cols.get("confining_mpa"),
            scalar: cols.get("property").is_some() || cols.get("value").is_some(),
            prop: 0,
            value: 0,
            axial: cols.get("axial_strain"),
            deviatoric: cols.get("deviatoric_mpa"),
            lateral: cols.get("lateral_strain"),
            volumetric: cols.get("volumetric_strain"),
            pressure: cols.get("pressure_mpa"),
            convergence: cols.get("convergence_mm"),
            rate: cols.get("strain_rate_per_s"),
            cols,
        };
        let base_what = "a measurement file needs test,kind,confining_mpa";
        h.test = h.required("test", base_what)?;
        h.kind = h.required("kind", base_what)?;
        if h.scalar {
            let w = "a scalar table needs test,kind,confining_mpa,property,value";
            h.prop = h.required("property", w)?;
            h.value = h.required("value", w)?;
        }
        Ok(h)
    }

    fn required(&self, name: &str, what: &str) -> Result<usize> {
        self.cols.get(name).ok_or_else(|| self.missing(name, what))
    }

    /// A column the file needs but the header lacks, at the header's line.
    pub(super) fn missing(&self, name: &str, what: &str) -> CliError {
        CliError::Input(format!(
            "{}:{}: missing column {name} ({what}); the header has: {}",
            self.file,
            self.line,
            self.cols.names.join(",")
        ))
    }
}
