//! One value of a sweep as a task of the run executor: its test run (or resumed) to its end
//! or to Ctrl-C, checkpointed into its part of the sweep's folder by the process that writes
//! the outputs. Here, below both, so that the executor and `dem-cli sweep` share it without
//! the executor reaching up into the commands.

use crate::checkpoint::{self, Checkpoint, Stint};
use crate::error::{CliError, Result};
use crate::lab::triaxial::{Controls, CurvePoint, DriverState, Test, TriaxialConfig};
use crate::lab::Precision;
use crate::model::Model;
use crate::specimen::Specimen;
use dem_core::Real;
use serde::{Deserialize, Serialize};
use std::path::Path;

/// A value's test once it has ended: what the outputs are made of.
#[derive(Debug, Clone, Serialize, Deserialize)]
pub struct Finished {
    pub(crate) curve: Vec<CurvePoint>,
    pub(crate) stop_reason: String,
    /// The instability's message, when the value went unstable.
    pub(crate) unstable: Option<String>,
}

/// A value's part of the checkpoint.
#[derive(Debug, Clone, Serialize, Deserialize)]
pub(crate) enum Progress {
    /// Its test, running: the world and the driver, as a triaxial run checkpoints them.
    Running(Checkpoint),
    /// Its test has ended.
    Finished(Finished),
}

/// Where a value's test stands after this invocation.
#[derive(Debug, Clone, Serialize, Deserialize)]
pub enum Outcome {
    /// Ended (to a stop rule, or unstable).
    Done(Finished),
    /// Stopped by Ctrl-C (its part checkpointed); the curve so far.
    Interrupted(Finished),
    /// Not begun before Ctrl-C.
    NotStarted,
}

/// One value's test, as the run executor makes it: from its start or from its checkpointed
/// state, to its end.
#[derive(Debug, Clone, Serialize, Deserialize)]
pub struct ValueTask {
    pub(crate) k: usize,
    pub(crate) model: Model,
    pub(crate) cfg: TriaxialConfig,
    pub(crate) controls: Controls,
    pub(crate) precision: Precision,
    pub(crate) checkpoint_every: u64,
    /// The sweep's folder, where the leader checkpoints the running test.
    pub(crate) dir: std::path::PathBuf,
    /// The test's state checkpointed by an earlier invocation.
    pub(crate) prior: Option<Checkpoint>,
}

/// The checkpoint part of value `k`.
pub(crate) fn part(k: usize) -> String {
    format!("checkpoint-value-{k}.bin")
}

/// Runs (or resumes) value `v`'s test on `spec` to its end or to Ctrl-C; the `leader` (the
/// process that writes the outputs) checkpoints it as it goes, another rank does not.
pub(crate) fn run_value(v: &ValueTask, spec: &Specimen, leader: bool) -> Result<Outcome> {
    match v.precision {
        Precision::F32 => value::<f32>(v, spec, leader),
        Precision::F64 => value::<f64>(v, spec, leader),
    }
}

fn value<R: Real>(v: &ValueTask, spec: &Specimen, leader: bool) -> Result<Outcome> {
    let (dir, k) = (v.dir.as_path(), v.k);
    let mut t = match &v.prior {
        Some(c) => {
            let st: DriverState = checkpoint::decode(&c.driver, "driver state")?;
            Test::<R>::resume(spec, &v.model, &v.cfg, v.controls, &c.world, st)?
        }
        None => {
            if crate::interrupt::requested() {
                return Ok(Outcome::NotStarted);
            }
            let t = Test::<R>::new(spec, &v.model, &v.cfg, v.controls)?;
            if leader {
                save(dir, k, &t)?;
            }
            t
        }
    };
    let every = if leader { v.checkpoint_every } else { 0 };
    let stint = checkpoint::advance(&mut t, every, &mut |_| {}, |t| {
        if leader {
            save(dir, k, t)
        } else {
            Ok(())
        }
    })?;
    let r = t.result();
    let mut f = Finished {
        curve: r.curve,
        stop_reason: r.stop_reason.to_string(),
        unstable: None,
    };
    match stint {
        Stint::Interrupted => return Ok(Outcome::Interrupted(f)),
        Stint::Finished => {}
        Stint::Failed(CliError::Unstable(m)) => f.unstable = Some(m),
        Stint::Failed(e) => return Err(e),
    }
    Ok(Outcome::Done(f))
}

/// Writes value `k`'s running test into its checkpoint part.
fn save<R: Real>(dir: &Path, k: usize, t: &Test<R>) -> Result<()> {
    let c = Checkpoint {
        command: "sweep-value".into(),
        step: t.steps(),
        config: checkpoint::encode(&k)?,
        world: checkpoint::world_bytes(t.world())?,
        driver: checkpoint::encode(t.state())?,
    };
    checkpoint::write_part(dir, &part(k), &Progress::Running(c))
}
