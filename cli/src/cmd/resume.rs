//! `dem-cli resume DIR`: continues the run checkpointed in an output folder.
//!
//! The checkpoint names the command that wrote it; each checkpointing command adds its arm to
//! [`run`]'s dispatch.

use crate::checkpoint;
use crate::error::{CliError, Result};
use std::path::PathBuf;

/// Flags of `dem-cli resume`.
#[derive(clap::Args, Debug, Clone)]
pub struct ResumeArgs {
    /// The output folder of the interrupted run (it holds checkpoint.bin).
    #[arg(value_name = "DIR")]
    pub dir: PathBuf,
}

/// Resumes the run in `a.dir`.
pub fn run(a: &ResumeArgs) -> Result<()> {
    let c = checkpoint::read(&a.dir)?;
    match c.command.as_str() {
        "triaxial" | "uniaxial" => super::triaxial::resume(&a.dir, c),
        "twhc" => super::twhc::resume(&a.dir, c),
        "calibrate" => super::calibrate::resume(&a.dir, c),
        "diagnose" => super::diagnose::resume(&a.dir, c),
        "sweep" => super::sweep::resume(&a.dir, c),
        other => Err(CliError::Input(format!(
            "{}: checkpoint of command {other:?}, which this dem-cli cannot resume",
            checkpoint::path(&a.dir).display()
        ))),
    }
}
