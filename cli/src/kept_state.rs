//! The consolidated specimen a compression run keeps with `--keep-state`: `state.bin`, the
//! run's checkpoint at the step consolidation ended (world, driver, configuration), which
//! `--from-state FILE` loads to load that specimen again, to the same or another strain, rate,
//! cycles or snapshots, without consolidating it again.

use crate::checkpoint::{self, Checkpoint};
use crate::error::{CliError, Result};
use crate::output::atomic;
use crate::state::{Checkpointed, Stepper};
use std::path::Path;

/// The kept state's file name in a run's folder.
pub const FILE: &str = "state.bin";

/// Reads a kept state: a checkpoint file of this dem-cli's format (another format, a damaged
/// or a foreign file is bad input, exit 2, as for `resume`).
pub fn read(path: &Path) -> Result<Checkpoint> {
    let bytes = std::fs::read(path).map_err(|e| {
        CliError::Input(format!("--from-state {}: cannot read: {e}", path.display()))
    })?;
    checkpoint::from_bytes(&bytes, &format!("--from-state {}", path.display()))
}

/// A stepper that writes the kept state once, after the tick at which `consolidated` first
/// holds; every other call passes through to the run it wraps.
pub struct Keeping<'a, T, C, W> {
    /// The run.
    pub inner: &'a mut T,
    /// Whether the run has left consolidation.
    pub consolidated: C,
    /// Builds the checkpoint to keep.
    pub state: W,
    /// Where to write it, or None once written (or not wanted).
    pub dir: Option<&'a Path>,
}

impl<T: Stepper, C: Fn(&T) -> bool, W: Fn(&T) -> Result<Checkpoint>> Stepper
    for Keeping<'_, T, C, W>
{
    type Event = T::Event;
    fn done(&self) -> bool {
        self.inner.done()
    }
    fn steps(&self) -> u64 {
        self.inner.steps()
    }
    fn tick(&mut self, events: &mut impl FnMut(T::Event)) -> Result<()> {
        self.inner.tick(events)?;
        if let Some(dir) = self.dir {
            if (self.consolidated)(self.inner) {
                let c = (self.state)(self.inner)?;
                atomic::write(&dir.join(FILE), &checkpoint::to_bytes(&c)?)?;
                self.dir = None;
            }
        }
        Ok(())
    }
}

impl<T: Checkpointed, C, W> Checkpointed for Keeping<'_, T, C, W> {
    fn world_bytes(&self) -> Result<Vec<u8>> {
        self.inner.world_bytes()
    }
    fn driver_bytes(&self) -> Result<Vec<u8>> {
        self.inner.driver_bytes()
    }
}
