//! One time step, as a pipeline: the contact pass and the wall pass, then the disk pass
//! (integration), then the rebuild criterion.
//!
//! The step is deterministic by construction: every disk sums its contacts' forces in ascending
//! contact order, starting from its wall load plus its applied force. The serial path scatters
//! each interaction into both disks' sums as the contact pass computes it, in contact order;
//! the rayon path (feature `std`) stores every interaction, and each disk gathers its own in
//! the same order (the adjacency built at the last rebuild), so no float is ever accumulated
//! by two threads. The two paths make the same additions in the same order: the same bits.

use super::kinematics::{kinematics, wall_kinematics};
#[cfg(feature = "std")]
use super::PARALLEL_MIN_DISKS;
use super::{Load, World};
use crate::body::{branch, Disk, Wall};
use crate::contacts::{zero, Contact, WallContact};
use crate::integrate::advance;
use crate::law::{ContactLaw, Interaction};
use crate::real::{Real, Vector, V2};
use crate::storage::{CapacityError, Storage};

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
}
