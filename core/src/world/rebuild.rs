//! The neighbour rebuild: the grid, the contact list merged with the old one (histories
//! kept), the adjacency and pair constants that follow from the list, and the wall contacts.

use super::{World, MAX_NEIGHBOURS};
use crate::body::branch;
use crate::contacts::{merge_disk, push, zero, WallContact};
use crate::law::ContactLaw;
use crate::real::{Real, Vector, V2};
use crate::storage::{Buffer, CapacityError, Storage};

impl<R: Real, L: ContactLaw<R>, S: Storage> World<R, L, S> {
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
    pub(super) fn build_adjacency(&mut self) -> Result<(), CapacityError> {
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
}
