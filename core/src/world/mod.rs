//! The world: disks, walls and their contacts over caller-owned storage, with one contact
//! law, and the pipeline it runs each step (neighbours -> contacts -> law -> walls ->
//! integration). By job: `step.rs` (the passes of one time step, and why they give the same
//! bits serially and with rayon), `rebuild.rs` (the neighbour grid, the contact list and its
//! adjacency), `kinematics.rs` (the relative motion a law reads), `state.rs` (what a
//! checkpoint saves and restores), `critical_dt.rs` (the critical time step) and `bonds.rs`
//! (bond installation).

mod bonds;
mod critical_dt;
mod kinematics;
mod rebuild;
mod state;
mod step;

pub use bonds::pair_uniform;
pub use state::{RestoreError, WorldState};

use crate::body::{Disk, Wall};
use crate::contacts::{push, Contact, WallContact};
use crate::grid::Grid;
use crate::integrate::DEFAULT_LOCAL_DAMPING;
use crate::law::{ContactLaw, Interaction};
use crate::real::{Real, V2};
use crate::storage::{CapacityError, Storage};

/// Most walls a world can hold (walls are few: a box, platens, a servo frame).
pub const MAX_WALLS: usize = 16;
/// Fewest disks for which [`World::parallel`] takes effect. Below it a pass is a few tens of
/// microseconds and rayon's fork and join cost more than the second thread gains: measured
/// with `dem-cli bench --size`, two threads broke even at about 900 disks, and a bonded
/// triaxial of 1,194 disks ran 12-16 % slower on two threads than on one. Measured again with
/// one chunk per task (the threshold lowered to 256 for the test): 4.7-4.8 s on two threads
/// against 3.6-3.9 s on one, so the threshold stays.
pub const PARALLEL_MIN_DISKS: usize = 2048;
/// Most neighbour candidates of one disk within `r_i + r_j + skin`.
pub const MAX_NEIGHBOURS: usize = 48;

/// Run settings that do not change during a step.
#[derive(Debug, Clone, Copy, PartialEq)]
#[cfg_attr(feature = "serde", derive(serde::Serialize, serde::Deserialize))]
#[cfg_attr(feature = "serde", serde(bound = ""))]
pub struct WorldConfig<R: Real> {
    /// Time step, s.
    pub dt: R,
    /// Local damping coefficient (PFC default 0.7; 0 for undamped dynamics).
    pub damping: R,
    /// Verlet skin: pairs closer than `ri + rj + skin` are tracked, m.
    pub skin: R,
}

impl<R: Real> WorldConfig<R> {
    /// A configuration with PFC's default damping.
    pub fn new(dt: R, skin: R) -> Self {
        WorldConfig {
            dt,
            damping: R::of(DEFAULT_LOCAL_DAMPING),
            skin,
        }
    }
}

/// Force and torque gathered on one disk from walls during a step.
#[derive(Debug, Clone, Copy, Default)]
struct Load<R: Real> {
    force: V2<R>,
    torque: R,
}

/// Everything the kernel moves: disks, walls and their contacts, over storage `S`, with law `L`.
pub struct World<R: Real, L: ContactLaw<R>, S: Storage> {
    /// Run settings.
    pub config: WorldConfig<R>,
    /// The contact law (fixed for the run).
    pub law: L,
    disks: S::Particles<Disk<R>>,
    loads: S::Particles<Load<R>>,
    refpos: S::Particles<V2<R>>,
    /// Start, in `adj`, of each disk's contacts as `j`.
    adj_start: S::Particles<u32>,
    /// Start, in `contacts`, of each disk's contacts as `i` (one contiguous run: the list is
    /// sorted by `(i, j)`).
    own_start: S::Particles<u32>,
    grid: Grid<R, S>,
    contacts: S::Contacts<Contact<R, L::History>>,
    /// The law's constants of each contact's radii ([`ContactLaw::pair`]), in contact order:
    /// a function of the contact list and the radii, so rebuilt with the list, never saved.
    pairs: S::Contacts<L::Pair>,
    outs: S::Contacts<Interaction<R>>,
    spare: S::Contacts<Contact<R, L::History>>,
    /// Contact indices grouped by their `j` disk, ascending within a disk.
    adj: S::Contacts<u32>,
    wall_contacts: S::Contacts<WallContact<R>>,
    wall_spare: S::Contacts<WallContact<R>>,
    walls: heapless::Vec<Wall<R>, MAX_WALLS>,
    needs_rebuild: bool,
    steps: u64,
    rebuilds: u64,
    time: f64,
    /// Use rayon for the contact and integration passes (same bits as serial), in worlds of at
    /// least [`PARALLEL_MIN_DISKS`] disks.
    #[cfg(feature = "std")]
    pub parallel: bool,
}

impl<R: Real, L: ContactLaw<R>, S: Storage> World<R, L, S> {
    /// An empty world able to hold `max_disks` disks and `max_contacts` contacts.
    pub fn new(
        config: WorldConfig<R>,
        law: L,
        max_disks: usize,
        max_contacts: usize,
    ) -> Result<Self, CapacityError> {
        Ok(World {
            config,
            law,
            disks: S::particles(max_disks)?,
            loads: S::particles(max_disks)?,
            refpos: S::particles(max_disks)?,
            adj_start: S::particles(max_disks)?,
            own_start: S::particles(max_disks)?,
            grid: Grid::new(max_disks)?,
            contacts: S::contacts(max_contacts)?,
            pairs: S::contacts(max_contacts)?,
            outs: S::contacts(max_contacts)?,
            spare: S::contacts(max_contacts)?,
            adj: S::contacts(max_contacts)?,
            wall_contacts: S::contacts(max_contacts)?,
            wall_spare: S::contacts(max_contacts)?,
            walls: heapless::Vec::new(),
            needs_rebuild: true,
            steps: 0,
            rebuilds: 0,
            time: 0.0,
            #[cfg(feature = "std")]
            parallel: false,
        })
    }

    /// Adds a disk; returns its index.
    pub fn add_disk(&mut self, d: Disk<R>) -> Result<usize, CapacityError> {
        push(&mut self.disks, d, "disks")?;
        push(&mut self.loads, Load::default(), "disks")?;
        push(&mut self.refpos, d.pos, "disks")?;
        self.needs_rebuild = true;
        Ok(self.disks.len() - 1)
    }

    /// Adds a wall; returns its index.
    pub fn add_wall(&mut self, w: Wall<R>) -> Result<usize, CapacityError> {
        self.walls.push(w).map_err(|_| CapacityError {
            what: "walls",
            capacity: MAX_WALLS,
            needed: MAX_WALLS + 1,
        })?;
        self.needs_rebuild = true;
        Ok(self.walls.len() - 1)
    }

    /// The disks.
    #[inline]
    pub fn disks(&self) -> &[Disk<R>] {
        &self.disks
    }

    /// The disks, for changes between steps (radii, velocities, applied forces). Marks the
    /// neighbour lists stale, since positions or radii may change.
    #[inline]
    pub fn disks_mut(&mut self) -> &mut [Disk<R>] {
        self.needs_rebuild = true;
        &mut self.disks
    }

    /// Applied (external) force of disk `i`, N; does not invalidate neighbour lists.
    #[inline]
    pub fn set_applied(&mut self, i: usize, f: V2<R>) {
        self.disks[i].applied = f;
    }

    /// The walls.
    #[inline]
    pub fn walls(&self) -> &[Wall<R>] {
        &self.walls
    }

    /// The walls, for servo control between steps (velocities; positions via
    /// [`Wall::translate`], which the rebuild criterion tracks).
    #[inline]
    pub fn walls_mut(&mut self) -> &mut [Wall<R>] {
        &mut self.walls
    }

    /// Disk-disk contacts (all tracked pairs, touching or not).
    #[inline]
    pub fn contacts(&self) -> &[Contact<R, L::History>] {
        &self.contacts
    }

    /// What each disk-disk contact did at the last step, in the order of [`World::contacts`].
    #[inline]
    pub fn interactions(&self) -> &[Interaction<R>] {
        &self.outs
    }

    /// Disk-wall contacts.
    #[inline]
    pub fn wall_contacts(&self) -> &[WallContact<R>] {
        &self.wall_contacts
    }

    /// Steps taken.
    #[inline]
    pub fn steps(&self) -> u64 {
        self.steps
    }

    /// Neighbour rebuilds done.
    #[inline]
    pub fn rebuilds(&self) -> u64 {
        self.rebuilds
    }

    /// Simulated time, s.
    #[inline]
    pub fn time(&self) -> f64 {
        self.time
    }
}
