//! A run's state as bytes: the postcard encoding of every checkpoint part, the kernel's world
//! state, and the [`Stepper`] a checkpoint loop drives. Below both the lab drivers (which
//! restore their worlds and step) and the checkpoint file (which stores the parts), so neither
//! needs the other.

use crate::error::{CliError, Result};
use dem_core::contacts::{Contact, WallContact};
use dem_core::prelude::*;
use dem_core::storage::Storage;
use dem_core::world::WorldState;
use serde::de::DeserializeOwned;
use serde::{Deserialize, Serialize};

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

/// A run that advances one step at a time and can be checkpointed between any two steps.
pub trait Stepper {
    /// What a step reports to the caller (progress, snapshots).
    type Event;
    /// Whether the run has ended.
    fn done(&self) -> bool;
    /// Steps taken.
    fn steps(&self) -> u64;
    /// One step; an error ends the run (an instability, with the state so far still valid).
    fn tick(&mut self, events: &mut impl FnMut(Self::Event)) -> Result<()>;
}

/// What a checkpoint keeps of a lab driver to resume it: the world's bytes and the driver's.
pub struct Saved {
    /// The world's state, as [`world_bytes`] wrote it.
    pub world: Vec<u8>,
    /// The driver's own state (servo integrals, meters, the curve so far), encoded.
    pub driver: Vec<u8>,
}

/// A lab driver whose state a checkpoint can hold: each driver's own resume constructor reads
/// the two parts back ([`Saved`]).
pub trait Checkpointed {
    /// The world's state, encoded with [`world_bytes`].
    fn world_bytes(&self) -> Result<Vec<u8>>;
    /// The driver's own state, encoded with [`encode`].
    fn driver_bytes(&self) -> Result<Vec<u8>>;
}
