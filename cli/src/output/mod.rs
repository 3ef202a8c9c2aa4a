//! Output files: CSV curves, JSON summaries, SVG plots, VTK snapshots, all written atomically.

pub mod atomic;
pub mod csv;
pub mod picture;
pub mod plot;
pub mod record;
pub mod summary;
pub mod vtk;
pub mod xml;

use crate::error::{CliError, Result};

/// Creates the output folder (only once the inputs have been validated and the run is done).
pub fn create_dir(dir: &std::path::Path) -> Result<()> {
    std::fs::create_dir_all(dir)
        .map_err(|e| CliError::Other(format!("cannot create {}: {e}", dir.display())))
}
