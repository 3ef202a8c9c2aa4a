//! `dem-cli pack`: Potyondy & Cundall genesis to a specimen file.

use crate::args::{MaterialArgs, PackingArgs, RunArgs};
use crate::error::Result;
use crate::output::atomic;
use std::path::PathBuf;

/// Flags of `dem-cli pack`.
#[derive(clap::Args, Debug, Clone)]
#[command(allow_negative_numbers = true)]
pub struct PackArgs {
    /// The specimen file to write.
    #[arg(long, value_name = "FILE", default_value = "specimen.txt")]
    pub out: PathBuf,
    /// The material (genesis scales its packing stress by the modulus; effects act at load
    /// time, not here).
    #[command(flatten)]
    pub model: MaterialArgs,
    /// Threads, seed (genesis runs in f64 whatever a test's precision).
    #[command(flatten)]
    pub run: RunArgs,
    /// The packing.
    #[command(flatten)]
    pub packing: PackingArgs,
}

/// Packs and writes the specimen.
pub fn run(a: &PackArgs) -> Result<()> {
    a.run.validate()?;
    let model = a.model.resolve()?;
    let cfg = a.packing.pack_config(&model, &a.run)?;
    let started = std::time::Instant::now();
    let pool = crate::args::thread_pool(a.run.threads)?;
    let spec = pool.install(|| {
        crate::genesis::pack(&cfg, |stage| {
            crate::progress::note(&format!("genesis: {stage}"))
        })
    })?;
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
