//! What a checkpoint saves of a world ([`WorldState`], borrowed from it) and its restoration,
//! every index checked once so that the kernel can index without checks.

use super::{Load, World, WorldConfig, MAX_WALLS};
use crate::body::{Disk, Wall};
use crate::contacts::{push, Contact, WallContact};
use crate::law::{ContactLaw, Interaction};
use crate::real::{Real, V2};
use crate::storage::{Buffer, CapacityError, Storage};

/// Everything of a world that decides its future, borrowed from it: what a checkpoint saves.
///
/// Scratch arrays are left out because each step rebuilds or overwrites them before reading
/// them: the grid (rebuilt from positions at every neighbour rebuild), the adjacency (a function
/// of the contact list), the spare lists, and the per-step wall loads (zero between steps).
/// Slices serialise as sequences, so a caller with an allocator can deserialise the same bytes
/// into vectors and hand them back to [`World::restore`] as a `WorldState` again.
#[derive(Debug, Clone, Copy)]
#[cfg_attr(feature = "serde", derive(serde::Serialize))]
#[cfg_attr(feature = "serde", serde(bound(serialize = "H: serde::Serialize")))]
pub struct WorldState<'a, R: Real, H> {
    /// Run settings (time step, damping, skin).
    pub config: WorldConfig<R>,
    /// Disks, compensated low parts of their positions included.
    pub disks: &'a [Disk<R>],
    /// Disk positions at the last neighbour rebuild (the rebuild criterion's reference).
    pub refpos: &'a [V2<R>],
    /// The contact list in its order, with histories (shear springs, bonds).
    pub contacts: &'a [Contact<R, H>],
    /// What each contact did at the last step (read by measurements between steps).
    pub interactions: &'a [Interaction<R>],
    /// Disk-wall contacts with their shear histories.
    pub wall_contacts: &'a [WallContact<R>],
    /// Walls, with velocities, forces, compensated low parts and motion since the last rebuild.
    pub walls: &'a [Wall<R>],
    /// Whether the next step starts with a neighbour rebuild.
    pub needs_rebuild: bool,
    /// Steps taken.
    pub steps: u64,
    /// Neighbour rebuilds done.
    pub rebuilds: u64,
    /// Simulated time, s.
    pub time: f64,
}

/// Why a [`WorldState`] could not be restored.
#[derive(Debug, Clone, Copy, PartialEq, Eq)]
pub enum RestoreError {
    /// The state holds more than this world's buffers can.
    Capacity(CapacityError),
    /// The state contradicts itself (for example a contact naming a disk that does not exist).
    Inconsistent(&'static str),
}

impl core::fmt::Display for RestoreError {
    fn fmt(&self, f: &mut core::fmt::Formatter<'_>) -> core::fmt::Result {
        match self {
            RestoreError::Capacity(e) => write!(f, "{e}"),
            RestoreError::Inconsistent(what) => write!(f, "inconsistent state: {what}"),
        }
    }
}

impl From<CapacityError> for RestoreError {
    fn from(e: CapacityError) -> Self {
        RestoreError::Capacity(e)
    }
}

impl<R: Real, L: ContactLaw<R>, S: Storage> World<R, L, S> {
    /// Everything that decides this world's future (see [`WorldState`]).
    pub fn state(&self) -> WorldState<'_, R, L::History> {
        WorldState {
            config: self.config,
            disks: &self.disks,
            refpos: &self.refpos,
            contacts: &self.contacts,
            interactions: &self.outs,
            wall_contacts: &self.wall_contacts,
            walls: &self.walls,
            needs_rebuild: self.needs_rebuild,
            steps: self.steps,
            rebuilds: self.rebuilds,
            time: self.time,
        }
    }

    /// Replaces this world's state by `s` (taken by [`World::state`], possibly in another
    /// process), so that the following steps give the same bits as the original world's would.
    /// The law is not part of the state: the caller builds the world with the same law. On an
    /// error the world holds a partial state: discard it.
    pub fn restore(&mut self, s: &WorldState<'_, R, L::History>) -> Result<(), RestoreError> {
        let n = s.disks.len();
        if s.refpos.len() != n {
            return Err(RestoreError::Inconsistent(
                "one reference position per disk",
            ));
        }
        if s.interactions.len() != s.contacts.len() {
            return Err(RestoreError::Inconsistent("one interaction per contact"));
        }
        // The kernel indexes without checks it can prove, so every index is checked here once.
        let mut prev: Option<(u32, u32)> = None;
        for c in s.contacts {
            if c.i >= c.j || c.j as usize >= n || prev.is_some_and(|p| p >= (c.i, c.j)) {
                return Err(RestoreError::Inconsistent(
                    "contacts must be pairs i < j < disks, sorted",
                ));
            }
            prev = Some((c.i, c.j));
        }
        let mut prev: Option<(u32, u32)> = None;
        for wc in s.wall_contacts {
            if wc.wall as usize >= s.walls.len()
                || wc.i as usize >= n
                || prev.is_some_and(|p| p >= (wc.wall, wc.i))
            {
                return Err(RestoreError::Inconsistent(
                    "wall contacts must name existing walls and disks, sorted",
                ));
            }
            prev = Some((wc.wall, wc.i));
        }
        if s.walls.len() > MAX_WALLS {
            return Err(CapacityError {
                what: "walls",
                capacity: MAX_WALLS,
                needed: s.walls.len(),
            }
            .into());
        }
        self.disks.clear();
        self.contacts.clear();
        self.refpos.clear();
        self.loads.clear();
        self.outs.clear();
        self.wall_contacts.clear();
        self.walls.clear();
        for d in s.disks {
            push(&mut self.disks, *d, "disks")?;
            push(&mut self.loads, Load::default(), "disks")?;
        }
        for r in s.refpos {
            push(&mut self.refpos, *r, "disks")?;
        }
        for c in s.contacts {
            push(&mut self.contacts, *c, "contacts")?;
        }
        for o in s.interactions {
            push(&mut self.outs, *o, "contacts")?;
        }
        for wc in s.wall_contacts {
            push(&mut self.wall_contacts, *wc, "wall contacts")?;
        }
        for w in s.walls {
            // Checked against MAX_WALLS above.
            let _ = self.walls.push(*w);
        }
        self.config = s.config;
        self.steps = s.steps;
        self.rebuilds = s.rebuilds;
        self.time = s.time;
        self.build_adjacency()?;
        self.needs_rebuild = s.needs_rebuild;
        Ok(())
    }
}
