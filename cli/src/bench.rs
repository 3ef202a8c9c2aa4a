//! The shared peer benchmark (../shared/peers): placeholder until implemented.

use crate::error::{CliError, Result};

/// Flags of `dem-cli bench`.
#[derive(clap::Args, Debug)]
pub struct BenchArgs {
    /// The packing file (`x y r` in metres per line, `#` comments).
    #[arg(long)]
    pub packing: std::path::PathBuf,
}

/// Runs the benchmark.
pub fn run(_a: BenchArgs) -> Result<()> {
    Err(CliError::Other("bench: not implemented yet".into()))
}
