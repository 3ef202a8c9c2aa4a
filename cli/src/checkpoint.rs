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
use dem_core::contacts::{Contact, WallContact};
use dem_core::prelude::*;
use dem_core::storage::Storage;
use dem_core::world::WorldState;
use serde::de::DeserializeOwned;
use serde::{Deserialize, Serialize};
use std::path::{Path, PathBuf};

/// The checkpoint's file name inside a run's output folder.
pub const FILE: &str = "checkpoint.bin";
/// First bytes of every checkpoint file.
const MAGIC: &[u8; 8] = b"dem-ckpt";
/// Layout version: bump whenever a command's checkpointed state changes shape.
pub const FORMAT: u32 = 2;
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

/// Encodes a value with postcard.
pub fn encode<T: Serialize + ?Sized>(v: &T) -> Result<Vec<u8>> {
    postcard::to_allocvec(v)
        .map_err(|e| CliError::Other(format!("cannot encode a checkpoint: {e}")))
}

/// Decodes a value encoded with [`encode`]; `what` names it in the error.
pub fn decode<T: DeserializeOwned>(bytes: &[u8], what: &str) -> Result<T> {
    postcard::from_bytes(bytes)
        .map_err(|e| CliError::Input(format!("checkpoint {what} does not decode ({e})")))
}

/// The world's state, encoded.
pub fn world_bytes<R: Real, L: ContactLaw<R>, S: Storage>(w: &World<R, L, S>) -> Result<Vec<u8>>
where
    L::History: Serialize,
{
    encode(&w.state())
}

/// [`WorldState`] with owned arrays: the same fields in the same order, so the bytes of a
/// borrowed state decode into it (postcard writes a slice and a vector alike).
#[derive(Deserialize)]
#[serde(bound(deserialize = "H: DeserializeOwned"))]
struct OwnedWorldState<R: Real, H> {
    config: WorldConfig<R>,
    disks: Vec<Disk<R>>,
    refpos: Vec<V2<R>>,
    contacts: Vec<Contact<R, H>>,
    interactions: Vec<Interaction<R>>,
    wall_contacts: Vec<WallContact<R>>,
    walls: Vec<Wall<R>>,
    needs_rebuild: bool,
    steps: u64,
    rebuilds: u64,
    time: f64,
}

/// Restores a world from [`world_bytes`]; the world must have been built with the same law
/// and at least the same capacities.
pub fn restore_world<R: Real, L: ContactLaw<R>, S: Storage>(
    w: &mut World<R, L, S>,
    bytes: &[u8],
) -> Result<()>
where
    L::History: DeserializeOwned,
{
    let s: OwnedWorldState<R, L::History> = decode(bytes, "world state")?;
    let view = WorldState {
        config: s.config,
        disks: &s.disks,
        refpos: &s.refpos,
        contacts: &s.contacts,
        interactions: &s.interactions,
        wall_contacts: &s.wall_contacts,
        walls: &s.walls,
        needs_rebuild: s.needs_rebuild,
        steps: s.steps,
        rebuilds: s.rebuilds,
        time: s.time,
    };
    w.restore(&view)
        .map_err(|e| CliError::Input(format!("checkpoint world state: {e}")))
}

/// FNV-1a, 64 bits: enough to tell a damaged file from a good one (not a defence against
/// forgery, which a local checkpoint does not need).
fn fnv64(bytes: &[u8]) -> u64 {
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
    let payload = encode(c)?;
    let mut out = Vec::with_capacity(payload.len() + 20);
    out.extend_from_slice(MAGIC);
    out.extend_from_slice(&FORMAT.to_le_bytes());
    out.extend_from_slice(&payload);
    out.extend_from_slice(&fnv64(&payload).to_le_bytes());
    Ok(out)
}

/// Parses checkpoint file bytes; `origin` names the file in errors.
pub fn from_bytes(bytes: &[u8], origin: &str) -> Result<Checkpoint> {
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
            let done = dir.join("summary.json").is_file()
                && std::fs::read_to_string(dir.join("summary.json"))
                    .is_ok_and(|s| s.contains("\"complete\": true"));
            return Err(CliError::Input(if done {
                format!(
                    "{} holds a complete run (summary.json says \"complete\": true): nothing to resume",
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
    match std::fs::remove_file(path(dir)) {
        Err(e) if e.kind() != std::io::ErrorKind::NotFound => Err(e.into()),
        _ => Ok(()),
    }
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
