//! The streaming pass over a measurement file: the header, then one record at a time into
//! its test, then each test checked.

use super::cells::Cells;
use super::header::{not_csv, Header};
use super::{rows, validation, Measured};
use crate::error::Result;
use std::collections::HashMap;
use std::io::Read;

/// Reads a campaign or a scalar table from any reader; `file` names it in errors.
pub fn read_from(input: impl Read, file: &str) -> Result<Vec<Measured>> {
    let mut rdr = csv::ReaderBuilder::new()
        .comment(Some(b'#'))
        .trim(csv::Trim::All)
        .flexible(false)
        .from_reader(input);
    let h = Header::read(&mut rdr, file)?;
    let mut tests: Vec<rows::Building> = Vec::new();
    let mut by_name: HashMap<String, usize> = HashMap::new();
    let mut record = csv::StringRecord::new();
    loop {
        // Streaming: one record at a time into the same buffer; only the numbers are kept.
        let line = rdr.position().line();
        if !rdr.read_record(&mut record).map_err(|e| not_csv(file, e))? {
            break;
        }
        let line = record.position().map_or(line, |p| p.line());
        let cells = Cells {
            file,
            cols: &h.cols,
            line,
            record: &record,
        };
        let row = rows::key(&h, &cells)?;
        let k = match by_name.get(row.name) {
            Some(&k) => k,
            None => {
                tests.push(rows::start(&h, &cells, &row)?);
                by_name.insert(row.name.to_string(), tests.len() - 1);
                tests.len() - 1
            }
        };
        rows::add(&h, &cells, &row, &mut tests[k])?;
    }
    validation::finish(tests, file, h.test)
}
