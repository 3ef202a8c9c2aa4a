//! One time step, as a pipeline: neighbours -> contacts -> law -> walls -> integration.
//!
//! The step is deterministic by construction: every disk sums its contacts' forces in ascending
//! contact order, starting from its wall load plus its applied force. The serial path scatters
//! each interaction into both disks' sums as the contact pass computes it, in contact order;
//! the rayon path (feature `std`) stores every interaction, and each disk gathers its own in
//! the same order (the adjacency built at the last rebuild), so no float is ever accumulated
//! by two threads. The two paths make the same additions in the same order: the same bits.

use crate::body::{branch, Disk, Wall};
use crate::contacts::{merge_disk, push, zero, Contact, WallContact};
use crate::grid::Grid;
use crate::integrate::{advance, body_critical_dt, DEFAULT_LOCAL_DAMPING};
use crate::law::{ContactLaw, Interaction, Kinematics};
use crate::real::{Real, Vector, V2};
use crate::storage::{Buffer, CapacityError, Storage};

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

/// `1 / inv_mass_sum`, or 0 between bodies that are both held fixed (so no dashpot turns
/// infinity times zero into NaN).
#[inline(always)]
fn reduced_mass<R: Real>(inv_mass_sum: R) -> R {
    if inv_mass_sum > R::ZERO {
        R::ONE / inv_mass_sum
    } else {
        R::ZERO
    }
}

/// Relative kinematics of disks `a` (as `i`) and `b` (as `j`) at centre distance `d` along `l`.
#[inline(always)]
/// `mass` says whether to compute the reduced mass; callers pass a law's associated constant,
/// so the test folds away.
fn kinematics<R: Real>(a: &Disk<R>, b: &Disk<R>, l: V2<R>, d: R, mass: bool) -> Kinematics<R> {
    let n = l / d;
    let t = n.perp();
    let dv = b.vel - a.vel;
    Kinematics {
        n,
        gap: d - a.radius - b.radius,
        ri: a.radius,
        rj: b.radius,
        vn: dv.dot(n),
        vs: dv.dot(t) - (a.spin * a.radius + b.spin * b.radius),
        dspin: b.spin - a.spin,
        m_eff: if mass {
            reduced_mass(a.inv_mass + b.inv_mass)
        } else {
            R::ZERO
        },
    }
}

/// Kinematics of disk `a` against wall `w`, or `None` when the disk is behind it.
#[inline(always)]
fn wall_kinematics<R: Real>(a: &Disk<R>, w: &Wall<R>) -> Option<Kinematics<R>> {
    let (l, side) = w.offset(a.pos, a.pos_lo);
    let d2 = l.length_squared();
    if side <= R::ZERO || d2 <= R::ZERO {
        return None;
    }
    let d = d2.sqrt();
    let n = l / d;
    let t = n.perp();
    let dv = w.vel - a.vel;
    Some(Kinematics {
        n,
        gap: d - a.radius,
        ri: a.radius,
        rj: R::ZERO,
        vn: dv.dot(n),
        vs: dv.dot(t) - a.spin * a.radius,
        dspin: -a.spin,
        m_eff: reduced_mass(a.inv_mass),
    })
}

/// Stage work of one disk-disk contact for one step.
#[inline(always)]
fn contact_kernel<R: Real, L: ContactLaw<R>>(
    law: &L,
    disks: &[Disk<R>],
    c: &mut Contact<R, L::History>,
    p: &L::Pair,
    out: &mut Interaction<R>,
    dt: R,
) {
    let a = &disks[c.i as usize];
    let b = &disks[c.j as usize];
    let l = branch(a, b);
    let d2 = l.length_squared();
    let rs = a.radius + b.radius;
    if d2 >= rs * rs && !L::cohesive(&c.hist) {
        L::separated(&mut c.hist);
        *out = zero();
        return;
    }
    let k = kinematics(a, b, l, d2.sqrt(), L::USES_REDUCED_MASS);
    *out = law.interact_with(p, &k, &mut c.hist, dt);
}

/// Gathers disk `i`'s forces in ascending contact order and integrates it; returns its squared
/// displacement since the last rebuild.
///
/// `theirs` are the indices of the contacts where the disk is `j`; `mine` are the interactions
/// of the contacts where it is `i`. Every `j`-side contact has a smaller `i`, so it comes
/// before all of `mine` in the list: summing `theirs` then `mine` is ascending order, the order
/// that fixes the bits.
#[cfg(feature = "std")]
#[inline(always)]
#[allow(clippy::too_many_arguments)]
fn disk_kernel<R: Real>(
    d: &mut Disk<R>,
    load: &mut Load<R>,
    refpos: V2<R>,
    theirs: &[u32],
    mine: &[Interaction<R>],
    outs: &[Interaction<R>],
    alpha: R,
    dt: R,
) -> R {
    let mut f = load.force + d.applied;
    let mut m = load.torque;
    for &k in theirs {
        let o = &outs[k as usize];
        f -= o.force;
        m += o.torque_j;
    }
    // Read in place: the `i` side needs no index, which halves the gather's indirect loads.
    for o in mine {
        f += o.force;
        m += o.torque_i;
    }
    advance(d, f, m, alpha, dt);
    (d.pos - refpos).length_squared()
}

/// The rayon contact pass: every interaction is stored, for each disk to gather its own in
/// [`disk_kernel`].
// Kept out of line so profiles show the stages of a step apart.
#[cfg(feature = "std")]
#[inline(never)]
fn contact_pass<R: Real, L: ContactLaw<R>>(
    law: &L,
    disks: &[Disk<R>],
    contacts: &mut [Contact<R, L::History>],
    pairs: &[L::Pair],
    outs: &mut [Interaction<R>],
    dt: R,
) {
    {
        use rayon::prelude::*;
        const CHUNK: usize = 1024;
        // One chunk per rayon task. Left to itself rayon splits a pass into a few large pieces
        // and cannot split the piece a thread is running, so the thread that finishes first
        // idled for up to a piece's length at the end of every pass: on the peer benchmark two
        // threads gave a median 1.62x one instead of 1.755x (benches/README.md).
        contacts
            .par_chunks_mut(CHUNK)
            .zip(pairs.par_chunks(CHUNK))
            .zip(outs.par_chunks_mut(CHUNK))
            .with_max_len(1)
            .for_each(|((cs, ps), os)| {
                for ((c, p), o) in cs.iter_mut().zip(ps).zip(os.iter_mut()) {
                    contact_kernel(law, disks, c, p, o, dt);
                }
            });
    }
}

/// The serial contact pass: each interaction is stored (measurements and checkpoints read it)
/// and added at once to both disks' sums in `loads`, which hold each disk's wall load plus its
/// applied force on entry. Contacts are visited in list order, so each disk receives its
/// contacts in ascending order, the order of [`disk_kernel`]'s gather: the same bits, without
/// the gather's second pass over the interactions (callgrind, bonded specimen: 9.5e6
/// instructions per step against 11.1e6).
// Kept out of line so profiles show the stages of a step apart.
#[inline(never)]
fn scatter_pass<R: Real, L: ContactLaw<R>>(
    law: &L,
    disks: &[Disk<R>],
    contacts: &mut [Contact<R, L::History>],
    pairs: &[L::Pair],
    outs: &mut [Interaction<R>],
    loads: &mut [Load<R>],
    dt: R,
) {
    if core::mem::size_of::<L::Pair>() == 0 {
        // A law without pair constants (the Hooke law): stepping through a third, empty array
        // beside the two cost it 3 instructions per contact (80.8 -> 83.8 in callgrind).
        let p = L::Pair::default();
        for (c, o) in contacts.iter_mut().zip(outs.iter_mut()) {
            scatter_one(law, disks, c, &p, o, loads, dt);
        }
        return;
    }
    for ((c, p), o) in contacts.iter_mut().zip(pairs).zip(outs.iter_mut()) {
        scatter_one(law, disks, c, p, o, loads, dt);
    }
}

/// One contact of [`scatter_pass`]: the law, then the interaction added into both disks.
#[inline(always)]
fn scatter_one<R: Real, L: ContactLaw<R>>(
    law: &L,
    disks: &[Disk<R>],
    c: &mut Contact<R, L::History>,
    p: &L::Pair,
    o: &mut Interaction<R>,
    loads: &mut [Load<R>],
    dt: R,
) {
    contact_kernel(law, disks, c, p, o, dt);
    let li = &mut loads[c.i as usize];
    li.force += o.force;
    li.torque += o.torque_i;
    let lj = &mut loads[c.j as usize];
    lj.force -= o.force;
    lj.torque += o.torque_j;
}

// Kept out of line so profiles show the stages of a step apart.
#[inline(never)]
fn wall_pass<R: Real, L: ContactLaw<R>>(
    law: &L,
    disks: &[Disk<R>],
    walls: &mut [Wall<R>],
    wall_contacts: &mut [WallContact<R>],
    loads: &mut [Load<R>],
    dt: R,
) {
    for w in walls.iter_mut() {
        w.force = V2::<R>::ZERO;
    }
    for wc in wall_contacts.iter_mut() {
        let d = &disks[wc.i as usize];
        let w = &walls[wc.wall as usize];
        let out = match wall_kinematics(d, w) {
            Some(k) if k.gap < R::ZERO => law.wall(&w.params, &k, &mut wc.fs, dt),
            _ => {
                wc.fs = R::ZERO;
                zero()
            }
        };
        wc.force = out.force;
        let l = &mut loads[wc.i as usize];
        l.force += out.force;
        l.torque += out.torque_i;
        walls[wc.wall as usize].force -= out.force;
    }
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

    /// Rebuilds the grid, the contact list (keeping histories) and the adjacency.
    pub fn rebuild(&mut self) -> Result<(), CapacityError> {
        let n = self.disks.len();
        let skin = self.config.skin;
        let rmax = self.disks.iter().fold(R::ZERO, |m, d| m.max(d.radius));
        self.grid.build(&self.disks, R::TWO * rmax + skin)?;
        self.spare.clear();
        let mut p = 0;
        for i in 0..n {
            let mut cands: heapless::Vec<u32, MAX_NEIGHBOURS> = heapless::Vec::new();
            let a = &self.disks[i];
            let mut overflow = false;
            self.grid.for_each_near(i, |j| {
                if j <= i {
                    return;
                }
                let b = &self.disks[j];
                let cut = a.radius + b.radius + skin;
                if branch(a, b).length_squared() < cut * cut && cands.push(j as u32).is_err() {
                    overflow = true;
                }
            });
            if overflow {
                return Err(CapacityError {
                    what: "neighbours of one disk",
                    capacity: MAX_NEIGHBOURS,
                    needed: MAX_NEIGHBOURS + 1,
                });
            }
            cands.sort_unstable();
            let start = p;
            while p < self.contacts.len() && self.contacts[p].i as usize == i {
                p += 1;
            }
            merge_disk::<R, L, _>(i as u32, &self.contacts[start..p], &cands, &mut self.spare)?;
        }
        core::mem::swap(&mut self.contacts, &mut self.spare);
        let nc = self.contacts.len();
        self.outs.resize(nc, zero()).map_err(|e| CapacityError {
            what: "contacts",
            ..e
        })?;
        self.build_adjacency()?;
        self.rebuild_walls()?;
        for (r, d) in self.refpos.iter_mut().zip(self.disks.iter()) {
            *r = d.pos;
        }
        for w in self.walls.iter_mut() {
            w.moved = V2::<R>::ZERO;
        }
        self.needs_rebuild = false;
        self.rebuilds += 1;
        Ok(())
    }

    /// The index arrays and per-contact constants that follow from the contact list and the
    /// disks: the adjacency, each disk's run of contacts as `i`, and the law's pair constants.
    fn build_adjacency(&mut self) -> Result<(), CapacityError> {
        let n = self.disks.len();
        let nc = self.contacts.len();
        self.pairs.clear();
        for c in self.contacts.iter() {
            let (a, b) = (&self.disks[c.i as usize], &self.disks[c.j as usize]);
            push(
                &mut self.pairs,
                self.law.pair(a.radius, b.radius),
                "contacts",
            )?;
        }
        self.adj_start.resize(n, 0)?;
        self.own_start.resize(n, 0)?;
        self.adj.resize(nc, 0).map_err(|e| CapacityError {
            what: "adjacency",
            ..e
        })?;
        for s in self.adj_start.iter_mut() {
            *s = 0;
        }
        for c in self.contacts.iter() {
            self.adj_start[c.j as usize] += 1;
        }
        let mut acc = 0;
        for s in self.adj_start.iter_mut() {
            acc += *s;
            *s = acc;
        }
        // Filling backwards turns ends into starts and keeps each disk's contacts ascending.
        for k in (0..nc).rev() {
            let s = &mut self.adj_start[self.contacts[k].j as usize];
            *s -= 1;
            self.adj[*s as usize] = k as u32;
        }
        let mut p = 0;
        for (i, s) in self.own_start.iter_mut().enumerate() {
            while p < nc && (self.contacts[p].i as usize) < i {
                p += 1;
            }
            *s = p as u32;
        }
        Ok(())
    }

    fn rebuild_walls(&mut self) -> Result<(), CapacityError> {
        let skin = self.config.skin;
        self.wall_spare.clear();
        let mut p = 0;
        for (wi, w) in self.walls.iter().enumerate() {
            for (i, d) in self.disks.iter().enumerate() {
                let (l, side) = w.offset(d.pos, d.pos_lo);
                let cut = d.radius + skin;
                if side <= R::ZERO || l.length_squared() >= cut * cut {
                    continue;
                }
                let key = (wi as u32, i as u32);
                while p < self.wall_contacts.len()
                    && (self.wall_contacts[p].wall, self.wall_contacts[p].i) < key
                {
                    p += 1;
                }
                let fs = match self.wall_contacts.get(p) {
                    Some(o) if (o.wall, o.i) == key => o.fs,
                    _ => R::ZERO,
                };
                push(
                    &mut self.wall_spare,
                    WallContact {
                        wall: key.0,
                        i: key.1,
                        fs,
                        force: V2::<R>::ZERO,
                    },
                    "wall contacts",
                )?;
            }
        }
        core::mem::swap(&mut self.wall_contacts, &mut self.wall_spare);
        Ok(())
    }

    /// Advances the world by one time step.
    pub fn step(&mut self) -> Result<(), CapacityError> {
        if self.needs_rebuild {
            self.rebuild()?;
        }
        let dt = self.config.dt;
        self.force_passes();
        let max_d2 = self.disk_pass();
        // Only disks touching a wall received a load; clearing just those spares a write per disk
        // (on the rayon path; the serial disk pass has cleared every load as it read it).
        for wc in self.wall_contacts.iter() {
            self.loads[wc.i as usize] = Load::default();
        }
        let mut max_w2 = R::ZERO;
        for w in self.walls.iter_mut() {
            w.translate(w.vel * dt);
            max_w2 = max_w2.max(w.moved.length_squared());
        }
        let half = R::HALF * self.config.skin;
        if max_d2 > half * half || max_w2 > half * half {
            self.needs_rebuild = true;
        }
        self.steps += 1;
        self.time += dt.f64();
        Ok(())
    }

    /// Whether this step's passes go to rayon: asked for, and the world is big enough to gain.
    #[cfg(feature = "std")]
    #[inline]
    fn use_rayon(&self) -> bool {
        self.parallel && self.disks.len() >= PARALLEL_MIN_DISKS
    }

    /// The contact pass and the wall pass. They touch disjoint data (contacts and their
    /// interactions; wall contacts, walls and wall loads), so with rayon the serial wall pass
    /// runs beside the parallel contact pass instead of after it.
    fn force_passes(&mut self) {
        #[cfg(feature = "std")]
        let par = self.use_rayon();
        let dt = self.config.dt;
        let (law, disks) = (&self.law, &self.disks[..]);
        let (contacts, pairs, outs) = (&mut self.contacts[..], &self.pairs[..], &mut self.outs[..]);
        let (walls, wall_contacts, loads) = (
            &mut self.walls[..],
            &mut self.wall_contacts[..],
            &mut self.loads[..],
        );
        #[cfg(feature = "std")]
        if par {
            rayon::join(
                || contact_pass(law, disks, contacts, pairs, outs, dt),
                || wall_pass(law, disks, walls, wall_contacts, loads, dt),
            );
            return;
        }
        // Serially the wall pass goes first: the scatter starts each disk's sum from its wall
        // load plus its applied force, as the gather does (`load.force + d.applied`).
        wall_pass(law, disks, walls, wall_contacts, loads, dt);
        for (l, d) in loads.iter_mut().zip(disks) {
            l.force += d.applied;
        }
        scatter_pass(law, disks, contacts, pairs, outs, loads, dt);
    }

    // Kept out of line so profiles show the stages of a step apart.
    #[inline(never)]
    fn disk_pass(&mut self) -> R {
        #[cfg(feature = "std")]
        if self.use_rayon() {
            return self.gather_pass();
        }
        let (alpha, dt) = (self.config.damping, self.config.dt);
        // Serially the contact pass has already summed every disk's force and torque into its
        // load (`scatter_pass`); the load is cleared for the next step as it is read.
        let mut m = R::ZERO;
        let refpos = &self.refpos[..];
        for ((d, l), r) in self.disks.iter_mut().zip(self.loads.iter_mut()).zip(refpos) {
            advance(d, l.force, l.torque, alpha, dt);
            *l = Load::default();
            m = m.max((d.pos - *r).length_squared());
        }
        m
    }

    /// The rayon disk pass: each disk gathers its interactions ([`disk_kernel`]) and moves.
    #[cfg(feature = "std")]
    fn gather_pass(&mut self) -> R {
        use rayon::prelude::*;
        const CHUNK: usize = 512;
        let (alpha, dt) = (self.config.damping, self.config.dt);
        let n = self.disks.len();
        let nc = self.adj.len();
        let (adj_start, own_start) = (&self.adj_start[..], &self.own_start[..]);
        let adj = &self.adj[..];
        let outs = &self.outs[..];
        let refpos = &self.refpos[..];
        let end = move |starts: &[u32], i: usize| {
            if i + 1 < n {
                starts[i + 1] as usize
            } else {
                nc
            }
        };
        let theirs = move |i: usize| &adj[adj_start[i] as usize..end(adj_start, i)];
        let mine = move |i: usize| &outs[own_start[i] as usize..end(own_start, i)];
        let one = move |i: usize, d: &mut Disk<R>, l: &mut Load<R>| {
            disk_kernel(d, l, refpos[i], theirs(i), mine(i), outs, alpha, dt)
        };
        // One chunk per task, for the reason given in `contact_pass`.
        self.disks
            .par_chunks_mut(CHUNK)
            .zip(self.loads.par_chunks_mut(CHUNK))
            .with_max_len(1)
            .enumerate()
            .map(|(ci, (ds, ls))| {
                let mut m = R::ZERO;
                for (k, (d, l)) in ds.iter_mut().zip(ls.iter_mut()).enumerate() {
                    let i = ci * CHUNK + k;
                    m = m.max(one(i, d, l));
                }
                m
            })
            .reduce(|| R::ZERO, |a, b| a.max(b))
    }

    /// The critical time step `min over disks of min(sqrt(m/k_tran), sqrt(I/k_rot))` from the
    /// current contacts (touching pairs, intact bonds and walls), before any safety factor.
    /// `None` when no disk has a stiffness yet.
    pub fn critical_dt(&mut self) -> Result<Option<R>, CapacityError> {
        if self.needs_rebuild {
            self.rebuild()?;
        }
        for l in self.loads.iter_mut() {
            *l = Load::default();
        }
        for c in self.contacts.iter() {
            let (a, b) = (&self.disks[c.i as usize], &self.disks[c.j as usize]);
            let l = branch(a, b);
            let d = l.length_squared().sqrt();
            if d <= R::ZERO {
                continue;
            }
            let k = kinematics(a, b, l, d, true);
            if k.gap >= R::ZERO && !L::cohesive(&c.hist) {
                continue;
            }
            let s = self.law.stiffness(&k, &c.hist);
            let li = &mut self.loads[c.i as usize];
            li.force += V2::<R>::new(s.translational, R::ZERO);
            li.torque += s.rotational_i;
            let lj = &mut self.loads[c.j as usize];
            lj.force += V2::<R>::new(s.translational, R::ZERO);
            lj.torque += s.rotational_j;
        }
        for wc in self.wall_contacts.iter() {
            let (d, w) = (&self.disks[wc.i as usize], &self.walls[wc.wall as usize]);
            if let Some(k) = wall_kinematics(d, w) {
                if k.gap < R::ZERO {
                    let s = self.law.wall_stiffness(&w.params, &k);
                    let l = &mut self.loads[wc.i as usize];
                    l.force += V2::<R>::new(s.translational, R::ZERO);
                    l.torque += s.rotational_i;
                }
            }
        }
        let mut dt: Option<R> = None;
        for (d, l) in self.disks.iter().zip(self.loads.iter_mut()) {
            let b = body_critical_dt(d, l.force.x(), l.torque);
            if b < R::MAX {
                dt = Some(dt.map_or(b, |x: R| x.min(b)));
            }
            *l = Load::default();
        }
        Ok(dt)
    }

    /// Relative kinematics of contact `c` now (for measurements and bond installation).
    pub fn contact_kinematics(&self, c: &Contact<R, L::History>) -> Option<Kinematics<R>> {
        let (a, b) = (&self.disks[c.i as usize], &self.disks[c.j as usize]);
        let l = branch(a, b);
        let d = l.length_squared().sqrt();
        if d <= R::ZERO {
            return None;
        }
        Some(kinematics(a, b, l, d, true))
    }

    /// Installs bonds on every tracked pair whose gap is at most `gap_tol` (m). `seed` feeds
    /// the per-pair random number a law may use; it depends only on the pair, not the order.
    /// Returns the number of bonds made.
    pub fn install_bonds(&mut self, gap_tol: R, seed: u64) -> Result<usize, CapacityError> {
        if self.needs_rebuild {
            self.rebuild()?;
        }
        let mut made = 0;
        for idx in 0..self.contacts.len() {
            let c = self.contacts[idx];
            let Some(k) = self.contact_kinematics(&c) else {
                continue;
            };
            if k.gap > gap_tol {
                continue;
            }
            let u = R::of(pair_uniform(seed, c.i, c.j));
            let mut h = c.hist;
            if self.law.install_bond(&k, &mut h, u) {
                made += 1;
            }
            self.contacts[idx].hist = h;
        }
        Ok(made)
    }
}

/// A uniform number in [0, 1) from a seed and a pair of indices (SplitMix64), so a random
/// choice per bond does not depend on the order bonds are visited.
pub fn pair_uniform(seed: u64, i: u32, j: u32) -> f64 {
    let mut z = seed ^ ((i as u64) << 32 | j as u64).wrapping_mul(0x9E37_79B9_7F4A_7C15);
    z = (z ^ (z >> 30)).wrapping_mul(0xBF58_476D_1CE4_E5B9);
    z = (z ^ (z >> 27)).wrapping_mul(0x94D0_49BB_1331_11EB);
    z ^= z >> 31;
    (z >> 11) as f64 / (1u64 << 53) as f64
}
