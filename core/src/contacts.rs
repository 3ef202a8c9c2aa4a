//! The contact list: one entry per neighbouring pair, history kept across rebuilds.
//!
//! Entries are sorted by `(i, j)` with `i < j`. A rebuild produces the new candidate pairs in
//! the same order and merges them with the old list, so each surviving pair keeps its shear
//! spring and bond, and pairs the law wants retained (bonds) stay even when far apart.

use crate::law::{ContactLaw, Interaction};
use crate::real::{Real, Vector, V2};
use crate::storage::{Buffer, CapacityError};

/// A disk-disk pair.
#[derive(Debug, Clone, Copy, Default)]
#[cfg_attr(feature = "serde", derive(serde::Serialize, serde::Deserialize))]
#[cfg_attr(
    feature = "serde",
    serde(bound(
        serialize = "H: serde::Serialize",
        deserialize = "H: serde::de::DeserializeOwned"
    ))
)]
pub struct Contact<R: Real, H> {
    /// First disk (the smaller index).
    pub i: u32,
    /// Second disk.
    pub j: u32,
    /// The law's per-contact history.
    pub hist: H,
    /// Ties the precision to the pair (forces live apart, in the world's interaction array).
    pub _precision: core::marker::PhantomData<R>,
}

/// A disk-wall pair.
#[derive(Debug, Clone, Copy, Default)]
#[cfg_attr(feature = "serde", derive(serde::Serialize, serde::Deserialize))]
#[cfg_attr(feature = "serde", serde(bound = ""))]
pub struct WallContact<R: Real> {
    /// Wall index.
    pub wall: u32,
    /// Disk index.
    pub i: u32,
    /// Shear force history, N.
    pub fs: R,
    /// Force on the disk at the last step, N.
    pub force: V2<R>,
}

/// Appends to a contact buffer, turning a full buffer into a typed error.
#[inline]
pub(crate) fn push<T: Copy, B: Buffer<T>>(
    b: &mut B,
    v: T,
    what: &'static str,
) -> Result<(), CapacityError> {
    let cap = b.capacity();
    let len = b.len();
    b.try_push(v).map_err(|_| CapacityError {
        what,
        capacity: cap,
        needed: len + 1,
    })
}

/// Merges the old entries of disk `i` (`old`, sorted by `j`) with its new candidates
/// (`cands`, sorted) into `out`, keeping histories.
pub(crate) fn merge_disk<R: Real, L: ContactLaw<R>, B: Buffer<Contact<R, L::History>>>(
    i: u32,
    old: &[Contact<R, L::History>],
    cands: &[u32],
    out: &mut B,
) -> Result<(), CapacityError> {
    let (mut p, mut a) = (0, 0);
    loop {
        let o = old.get(p).map(|c| c.j);
        let c = cands.get(a).copied();
        let take_old = match (o, c) {
            (None, None) => return Ok(()),
            (Some(oj), Some(cj)) if oj == cj => {
                push(out, old[p], "contacts")?;
                p += 1;
                a += 1;
                continue;
            }
            (Some(oj), Some(cj)) => oj < cj,
            (Some(_), None) => true,
            (None, Some(_)) => false,
        };
        if take_old {
            if L::retain(&old[p].hist) {
                push(out, old[p], "contacts")?;
            }
            p += 1;
        } else {
            let j = cands[a];
            push(
                out,
                Contact {
                    i,
                    j,
                    hist: L::History::default(),
                    _precision: core::marker::PhantomData,
                },
                "contacts",
            )?;
            a += 1;
        }
    }
}

/// Zero force and torque, for resetting.
#[inline(always)]
pub(crate) fn zero<R: Real>() -> Interaction<R> {
    Interaction {
        force: V2::<R>::ZERO,
        torque_i: R::ZERO,
        torque_j: R::ZERO,
    }
}
