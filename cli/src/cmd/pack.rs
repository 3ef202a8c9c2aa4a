//! `dem-cli pack`: Potyondy & Cundall genesis to a specimen file.

use crate::args::{ModelArgs, RunArgs, SpecimenArgs};
use crate::error::{CliError, Result};
use crate::output::atomic;
use std::path::PathBuf;

/// Flags of `dem-cli pack`.
#[derive(clap::Args, Debug, Clone)]
#[command(allow_negative_numbers = true)]
pub struct PackArgs {
    /// The specimen file to write.
    #[arg(long, value_name = "FILE", default_value = "specimen.txt")]
    pub out: PathBuf,
    /// The material.
    #[command(flatten)]
    pub model: ModelArgs,
    /// Precision, threads, seed.
    #[command(flatten)]
    pub run: RunArgs,
    /// The specimen, loaded or packed.
    #[command(flatten)]
    pub specimen: SpecimenArgs,
}

/// Packs and writes the specimen.
pub fn run(a: &PackArgs) -> Result<()> {
    a.run.validate()?;
    if !a.specimen.specimen.is_empty() {
        return Err(CliError::Input(
            "pack makes a specimen: --specimen is not accepted here (use --out)".into(),
        ));
    }
    let model = a.model.resolve()?;
    let cfg = a.specimen.pack_config(&model, &a.run)?;
    let started = std::time::Instant::now();
    let pool = crate::args::thread_pool(a.run.threads)?;
    let spec =
        pool.install(|| crate::genesis::pack(&cfg, |stage| eprintln!("genesis: {stage}")))?;
    atomic::write(&a.out, spec.to_text().as_bytes())?;
    println!(
        "packed {} disks in {:.1} s: porosity {:.4} (target {}), written to {}",
        spec.disks.len(),
        started.elapsed().as_secs_f64(),
        spec.porosity,
        cfg.porosity,
        a.out.display()
    );
    Ok(())
}
