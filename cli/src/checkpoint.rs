//! Checkpoints: a run's whole state in one file, written atomically, so that a run killed at
//! any moment resumes from its last checkpoint and writes the same bytes as a run never stopped.
//!
//! A checkpoint holds three parts, each the command's business to fill:
//! - `config`: everything needed to rebuild the run (flags, model, the specimen itself, so the
//!   run does not depend on a file that may have moved);
//! - `world`: the kernel's state ([`dem_core::WorldState`]: disks with their compensated low
//!   parts, the contact list in its order with histories and bonds, walls, the rebuild
//!   reference positions, the step counter);
//! - `driver`: the lab driver's own state (servo integrals, meters, the curve so far, the stop
//!   rule's state).
//!
//! Every part is encoded with postcard, a compact binary format that stores each float's bits
//! (no decimal round trip to trust). The file is `MAGIC | format (u32 LE) | payload | FNV-1a 64
//! of the payload (LE)`, so a damaged, foreign or newer file is refused with exit code 2, never
//! misread. Any command can use it: `resume` dispatches on [`Checkpoint::command`].

use crate::error::{CliError, Result};
use crate::output::atomic;
use serde::de::DeserializeOwned;
use serde::{Deserialize, Serialize};
use std::path::{Path, PathBuf};

/// The checkpoint's file name inside a run's output folder.
pub const FILE: &str = "checkpoint.bin";
/// First bytes of every checkpoint file.
const MAGIC: &[u8; 8] = b"dem-ckpt";
/// Layout version: bump whenever a command's checkpointed state changes shape (3: diagnose
/// keeps replica specimens and each run's residuals; 4: diagnose's `--stop-after`, and
/// calibrate's replica specimens; 5: the unload-reload cycles of triaxial and uniaxial; 6:
/// diagnose's per-replica features; 7: diagnose's next-test grid, and `--stop-at-peak` in the
/// compression tests' controls and calibrate's job; 8: the compression tests' adaptive loading,
/// its speed factor and signals in the driver's state and the curve's point spacing as platen
/// travel; 9: diagnose's TWHC tests, eleven feature slots and a curve's kind in each run's mean;
/// 10: the compression driver's snapshot frames (candidates kept, the peak's state) in place
/// of its snapshot times; 11: with them, the compression and TWHC jobs' settings, for
/// summary.json and `dem-cli rerun` (two branches each took 10 the same day); 12: the calibrate,
/// diagnose and sweep jobs' records (crate::output::record), for their JSON and `rerun`, and
/// each wall's last force and velocity in the compression driver's state, for its work's
/// booking (two branches of one day, landed together).
pub const FORMAT: u32 = 12;
/// Default interval between checkpoints, steps: about a minute and a half of the full default
/// specimen on 2 cores, and a negligible cost (one file of a few MB) at that interval.
pub const DEFAULT_EVERY: u64 = 50_000;

/// One checkpoint: which command, at which step, and its three encoded parts.
#[derive(Debug, Clone, Serialize, Deserialize, PartialEq)]
pub struct Checkpoint {
    /// The subcommand that wrote it (the key `resume` dispatches on).
    pub command: String,
    /// Steps taken when it was written.
    pub step: u64,
    /// The command's configuration, encoded with [`encode`].
    pub config: Vec<u8>,
    /// The world's state, encoded with [`world_bytes`].
    pub world: Vec<u8>,
    /// The driver's state, encoded with [`encode`].
    pub driver: Vec<u8>,
}

pub use crate::state::{decode, encode, restore_world, world_bytes, Stepper};

/// How [`advance`] left a run.
#[derive(Debug)]
pub enum Stint {
    /// The run reached its end.
    Finished,
    /// Ctrl-C: a checkpoint was written after the last step.
    Interrupted,
    /// A step failed (the run's own error, e.g. [`CliError::Unstable`]); no checkpoint was
    /// written after it.
    Failed(CliError),
}

/// Steps `run` to its end, checkpointing with `save` every `every` steps (0: never) and when
/// Ctrl-C is pressed, which ends the stint. An error of `save` itself is returned as such.
pub fn advance<T: Stepper>(
    run: &mut T,
    every: u64,
    events: &mut impl FnMut(T::Event),
    mut save: impl FnMut(&T) -> Result<()>,
) -> Result<Stint> {
    loop {
        if run.done() {
            return Ok(Stint::Finished);
        }
        if let Err(e) = run.tick(events) {
            return Ok(Stint::Failed(e));
        }
        if every > 0 && run.steps().is_multiple_of(every) {
            save(run)?;
        }
        if crate::interrupt::requested() {
            save(run)?;
            return Ok(Stint::Interrupted);
        }
    }
}

/// FNV-1a, 64 bits: enough to tell a damaged file from a good one (not a defence against
/// forgery, which a local checkpoint does not need).
pub fn fnv64(bytes: &[u8]) -> u64 {
    bytes.iter().fold(0xcbf2_9ce4_8422_2325, |h, &b| {
        (h ^ b as u64).wrapping_mul(0x0000_0100_0000_01b3)
    })
}

/// The checkpoint's path in `dir`.
pub fn path(dir: &Path) -> PathBuf {
    dir.join(FILE)
}

/// The file bytes of a checkpoint.
pub fn to_bytes(c: &Checkpoint) -> Result<Vec<u8>> {
    seal(c)
}

/// Any checkpointed value in the file layout (magic, format, payload, checksum), for a command
/// that keeps more than one [`Checkpoint`] (a sweep keeps one part per value).
pub fn seal<T: Serialize + ?Sized>(v: &T) -> Result<Vec<u8>> {
    let payload = encode(v)?;
    let mut out = Vec::with_capacity(payload.len() + 20);
    out.extend_from_slice(MAGIC);
    out.extend_from_slice(&FORMAT.to_le_bytes());
    out.extend_from_slice(&payload);
    out.extend_from_slice(&fnv64(&payload).to_le_bytes());
    Ok(out)
}

/// Parses checkpoint file bytes; `origin` names the file in errors.
pub fn from_bytes(bytes: &[u8], origin: &str) -> Result<Checkpoint> {
    unseal(bytes, origin)
}

/// Reads back what [`seal`] wrote: a damaged, foreign or newer file is bad input (exit 2).
pub fn unseal<T: DeserializeOwned>(bytes: &[u8], origin: &str) -> Result<T> {
    let bad = |why: &str| CliError::Input(format!("{origin}: {why}"));
    if bytes.len() < MAGIC.len() + 12 || &bytes[..MAGIC.len()] != MAGIC {
        return Err(bad("not a dem checkpoint (wrong magic bytes)"));
    }
    let format = u32::from_le_bytes(bytes[8..12].try_into().expect("4 bytes"));
    if format != FORMAT {
        return Err(bad(&format!(
            "checkpoint format {format}, this dem-cli reads format {FORMAT}: resume it with the dem-cli that wrote it"
        )));
    }
    let (payload, sum) = bytes[12..].split_at(bytes.len() - 20);
    if fnv64(payload).to_le_bytes() != sum {
        return Err(bad("checksum mismatch: the checkpoint is damaged"));
    }
    decode(payload, origin)
}

/// Writes `c` into `dir` atomically (a kill during the write leaves the previous checkpoint).
pub fn write(dir: &Path, c: &Checkpoint) -> Result<()> {
    atomic::write(&path(dir), &to_bytes(c)?)
}

/// Writes a part `name` of a run's checkpoint into `dir` atomically, sealed with [`seal`].
pub fn write_part<T: Serialize + ?Sized>(dir: &Path, name: &str, v: &T) -> Result<()> {
    atomic::write(&dir.join(name), &seal(v)?)
}

/// Reads the part `name` of a run's checkpoint in `dir`; `None` when there is none (yet).
pub fn read_part<T: DeserializeOwned>(dir: &Path, name: &str) -> Result<Option<T>> {
    let p = dir.join(name);
    match std::fs::read(&p) {
        Ok(b) => unseal(&b, &p.display().to_string()).map(Some),
        Err(e) if e.kind() == std::io::ErrorKind::NotFound => Ok(None),
        Err(e) => Err(CliError::Input(format!("cannot read {}: {e}", p.display()))),
    }
}

/// Removes a part written by [`write_part`], if there is one.
pub fn remove_part(dir: &Path, name: &str) -> Result<()> {
    match std::fs::remove_file(dir.join(name)) {
        Err(e) if e.kind() != std::io::ErrorKind::NotFound => Err(e.into()),
        _ => Ok(()),
    }
}

/// Reads the checkpoint of the run in `dir`; a missing folder or file is bad input (exit 2).
pub fn read(dir: &Path) -> Result<Checkpoint> {
    if !dir.is_dir() {
        return Err(CliError::bad(
            "resume DIR",
            dir.display(),
            "an existing output folder of an interrupted run",
        ));
    }
    let p = path(dir);
    let bytes = match std::fs::read(&p) {
        Ok(b) => b,
        Err(e) if e.kind() == std::io::ErrorKind::NotFound => {
            // A run's summary.json, a sweep's sweep.json, a calibration's calibrate.json, a
            // diagnosis's diagnose.json.
            let done = [
                "summary.json",
                "sweep.json",
                "calibrate.json",
                "diagnose.json",
            ]
            .into_iter()
            .find(|f| {
                std::fs::read_to_string(dir.join(f)).is_ok_and(|s| s.contains("\"complete\": true"))
            });
            return Err(CliError::Input(if let Some(f) = done {
                format!(
                    "{} holds a complete run ({f} says \"complete\": true): nothing to resume",
                    dir.display()
                )
            } else {
                format!(
                    "no {FILE} in {}: not the output folder of a checkpointed run",
                    dir.display()
                )
            }));
        }
        Err(e) => return Err(CliError::Input(format!("cannot read {}: {e}", p.display()))),
    };
    from_bytes(&bytes, &p.display().to_string())
}

/// Removes the checkpoint once the run is complete (its outputs then say all there is).
pub fn remove(dir: &Path) -> Result<()> {
    remove_part(dir, FILE)
}

/// Refuses an `--out` that already holds files, for the commands that keep their cache of
/// model runs in their folder (calibrate, diagnose: a start there would mix two runs' caches).
/// `what` names the interrupted work `resume` would continue.
pub fn require_empty(dir: &Path, what: &str) -> Result<()> {
    if dir.read_dir().is_ok_and(|mut d| d.next().is_some()) {
        return Err(CliError::bad(
            "--out",
            dir.display(),
            &format!(
                "a new or empty folder (this one holds files; `dem-cli resume DIR` continues an interrupted {what})"
            ),
        ));
    }
    Ok(())
}

/// What a cached command (calibrate, diagnose) resumes from: its configuration and the cache
/// of the runs it finished (`unit`s, named in the messages), read from checkpoint `c` of `dir`
/// with the partial files of the runs in flight removed. The command then replays from the
/// start, taking each cached result instead of running it again.
pub fn resume_cache<J: DeserializeOwned, C: DeserializeOwned>(
    dir: &Path,
    c: &Checkpoint,
    command: &str,
    unit: &str,
) -> Result<(J, Vec<C>)> {
    let job: J = decode(&c.config, "configuration")?;
    let cache: Vec<C> = decode(&c.driver, &format!("{unit} cache"))?;
    clean_temporaries(dir)?;
    crate::progress::note(&format!(
        "resuming {command} in {}: {} {unit}(s) cached, replaying",
        dir.display(),
        cache.len()
    ));
    Ok((job, cache))
}

/// Removes temporary files that a kill during an atomic write left in `dir` (never a real
/// output: those appear only by rename, complete).
pub fn clean_temporaries(dir: &Path) -> Result<()> {
    for e in std::fs::read_dir(dir)?.flatten() {
        let name = e.file_name();
        let name = name.to_string_lossy();
        if name.starts_with(atomic::TEMP_PREFIX) && name.ends_with(atomic::TEMP_SUFFIX) {
            let _ = std::fs::remove_file(e.path());
        }
    }
    Ok(())
}

/// Opens a run's folder: a fresh run creates it (only now, with every input checked and the
/// world built), saves the specimen it packed and its first checkpoint; a resumed run sweeps
/// up the temporaries a kill left and says where it resumes.
pub fn begin(
    dir: &Path,
    resumed: Option<(&str, u64)>,
    packed_specimen: Option<&str>,
    save: impl FnOnce() -> Result<()>,
) -> Result<()> {
    match resumed {
        None => {
            crate::output::create_dir(dir)?;
            if let Some(text) = packed_specimen {
                atomic::write(&dir.join("specimen.txt"), text.as_bytes())?;
            }
            save()
        }
        Some((name, step)) => {
            clean_temporaries(dir)?;
            crate::progress::note(&format!(
                "resuming {name} in {} at step {step}",
                dir.display()
            ));
            Ok(())
        }
    }
}

/// [`advance`] for a run that is a whole command (triaxial, twhc): installs the Ctrl-C
/// handler and turns the stint into how the run ended, Ctrl-C being [`CliError::Interrupted`].
/// The outer error is a failed checkpoint write; the inner result is how the run ended (its
/// curve so far stays valid either way).
pub fn run_loop<T: Stepper>(
    t: &mut T,
    dir: &Path,
    every: u64,
    events: &mut impl FnMut(T::Event),
    save: impl FnMut(&T) -> Result<()>,
) -> Result<Result<()>> {
    crate::interrupt::install();
    Ok(match advance(t, every, events, save)? {
        Stint::Finished => Ok(()),
        Stint::Failed(e) => Err(e),
        Stint::Interrupted => Err(interrupted(t.steps(), dir)),
    })
}

/// The error of a run stopped by Ctrl-C at `step`, its checkpoint written in `dir`.
pub fn interrupted(step: u64, dir: &Path) -> CliError {
    CliError::Interrupted(format!(
        "interrupted at step {step}: checkpoint written; continue with `dem-cli resume {}`",
        dir.display()
    ))
}

/// After the outputs are written: a complete run no longer needs its checkpoint, nor does an
/// unstable one (it would only repeat itself); an interrupted one keeps it for `resume`.
pub fn finish(dir: &Path, outcome: &Result<()>) -> Result<()> {
    match outcome {
        Ok(()) | Err(CliError::Unstable(_)) => remove(dir),
        Err(_) => Ok(()),
    }
}

/// Ends a checkpointed command: writes its JSON record `v` to `dir/file` (atomically) and then
/// removes the checkpoint, in that order, so a kill between the two leaves a resumable
/// folder, never one without its result. Returns the JSON text.
pub fn write_result<T: serde::Serialize>(dir: &Path, file: &str, v: &T) -> Result<String> {
    let json = crate::output::atomic::write_json(&dir.join(file), v)?;
    remove(dir)?;
    Ok(json)
}

#[cfg(test)]
mod tests {
    use super::*;

    fn sample() -> Checkpoint {
        Checkpoint {
            command: "uniaxial".into(),
            step: 42,
            config: vec![1, 2, 3],
            world: vec![4, 5],
            driver: vec![],
        }
    }

    #[test]
    fn round_trips() {
        let c = sample();
        assert_eq!(from_bytes(&to_bytes(&c).unwrap(), "t").unwrap(), c);
    }

    #[test]
    fn a_flipped_bit_or_a_cut_is_refused() {
        let b = to_bytes(&sample()).unwrap();
        for k in 0..b.len() {
            let mut d = b.clone();
            d[k] ^= 0x10;
            assert!(from_bytes(&d, "t").is_err(), "flip at byte {k} accepted");
            assert!(from_bytes(&b[..k], "t").is_err(), "cut at {k} accepted");
        }
    }
}
