//! Neighbour search: a uniform cell grid over caller-owned buffers (broad phase).
//!
//! Disks are binned by a counting sort into square cells at least as wide as the largest
//! interaction distance (`2 r_max + skin`), so every partner of a disk lies in its own cell or
//! one of the eight around it. Building is O(N) and allocation free; the cell count is capped
//! at the buffer capacity by widening cells, which costs speed but never fails.

use crate::body::Disk;
use crate::real::{Real, Vector};
use crate::storage::{Buffer, CapacityError, Storage};

/// A cell grid over the disks' bounding box.
pub struct Grid<R: Real, S: Storage> {
    cell_of: S::Particles<u32>,
    cell_start: S::Particles<u32>,
    items: S::Particles<u32>,
    origin: (R, R),
    inv_h: R,
    nx: usize,
    ny: usize,
}

impl<R: Real, S: Storage> Grid<R, S> {
    /// Buffers for up to `cap` disks (and as many cells).
    pub fn new(cap: usize) -> Result<Self, CapacityError> {
        Ok(Grid {
            cell_of: S::particles(cap)?,
            cell_start: S::particles(cap)?,
            items: S::particles(cap)?,
            origin: (R::ZERO, R::ZERO),
            inv_h: R::ONE,
            nx: 1,
            ny: 1,
        })
    }

    /// Bins `disks` into cells of width at least `min_cell`.
    pub fn build(&mut self, disks: &[Disk<R>], min_cell: R) -> Result<(), CapacityError> {
        let n = disks.len();
        if n == 0 {
            self.cell_start.clear();
            return Ok(());
        }
        // A diverged run can hand over non-finite positions between two of its driver's
        // stability checks: the box spans the finite ones only and the others are clamped
        // into edge cells, so the search stays in bounds until the driver stops the run.
        let (mut x0, mut y0, mut x1, mut y1) = (R::MAX, R::MAX, -R::MAX, -R::MAX);
        for d in disks {
            let (x, y) = (d.pos.x(), d.pos.y());
            if x.f64().is_finite() && y.f64().is_finite() {
                x0 = x0.min(x);
                y0 = y0.min(y);
                x1 = x1.max(x);
                y1 = y1.max(y);
            }
        }
        if x0 > x1 {
            (x0, y0, x1, y1) = (R::ZERO, R::ZERO, R::ZERO, R::ZERO);
        }
        let cap = self.cell_start.capacity().max(1);
        let mut h = min_cell;
        let (mut nx, mut ny);
        loop {
            // Capped before the cast, so a disk flung far away widens cells, never overflows.
            nx = ((x1 - x0) / h).f64().min(cap as f64) as usize + 1;
            ny = ((y1 - y0) / h).f64().min(cap as f64) as usize + 1;
            if nx.saturating_mul(ny) <= cap {
                break;
            }
            h *= R::of(1.25);
        }
        self.origin = (x0, y0);
        self.inv_h = R::ONE / h;
        self.nx = nx;
        self.ny = ny;
        let cells = nx * ny;
        self.cell_of.resize(n, 0)?;
        self.items.resize(n, 0)?;
        self.cell_start.resize(cells, 0)?;
        for c in self.cell_start.iter_mut() {
            *c = 0;
        }
        for (i, d) in disks.iter().enumerate() {
            let c = self.cell(d.pos);
            self.cell_of[i] = c as u32;
            self.cell_start[c] += 1;
        }
        let mut acc = 0u32;
        for c in self.cell_start.iter_mut() {
            acc += *c;
            *c = acc;
        }
        // Filling backwards turns each cell's end into its start and keeps indices ascending.
        for i in (0..n).rev() {
            let c = self.cell_of[i] as usize;
            self.cell_start[c] -= 1;
            self.items[self.cell_start[c] as usize] = i as u32;
        }
        Ok(())
    }

    #[inline(always)]
    fn cell(&self, p: <R as Real>::V2) -> usize {
        let cx = (((p.x() - self.origin.0) * self.inv_h).f64() as usize).min(self.nx - 1);
        let cy = (((p.y() - self.origin.1) * self.inv_h).f64() as usize).min(self.ny - 1);
        cx + cy * self.nx
    }

    /// Calls `f(j)` for every disk `j` in the 3 x 3 cells around disk `i` (including `i`).
    #[inline]
    pub fn for_each_near(&self, i: usize, mut f: impl FnMut(usize)) {
        let c = self.cell_of[i] as usize;
        let (cx, cy) = (c % self.nx, c / self.nx);
        let n = self.items.len();
        for y in cy.saturating_sub(1)..=(cy + 1).min(self.ny - 1) {
            for x in cx.saturating_sub(1)..=(cx + 1).min(self.nx - 1) {
                let cell = x + y * self.nx;
                let start = self.cell_start[cell] as usize;
                let end = if cell + 1 < self.cell_start.len() {
                    self.cell_start[cell + 1] as usize
                } else {
                    n
                };
                for &j in &self.items[start..end] {
                    f(j as usize);
                }
            }
        }
    }
}
