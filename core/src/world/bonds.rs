//! Bond installation on the tracked pairs, with a per-pair random number that does not
//! depend on the order bonds are visited.

use super::World;
use crate::law::ContactLaw;
use crate::real::Real;
use crate::storage::{CapacityError, Storage};

impl<R: Real, L: ContactLaw<R>, S: Storage> World<R, L, S> {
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
