//! `dem-core`: the bonded-particle kernel of `dem`, a 2D discrete element model for weak rock.
//!
//! Disks (unit thickness, PFC2D conventions) and rigid wall segments interact through a contact
//! law chosen once per run; the baseline is PFC's linear contact with the linear parallel bond
//! of Potyondy & Cundall (2004). The crate is `no_std` and never allocates: the caller picks a
//! [`storage::Storage`] ([`storage::Fixed`] for devices, `storage::Heap` with `std`), and the
//! precision ([`Real`] for `f32` and `f64`).
//!
//! The pipeline of one [`World::step`]: neighbour search ([`grid`]) -> contact list with
//! history ([`contacts`]) -> law stages ([`law`]) -> walls -> integration ([`integrate`]).
//! Measurements are in [`measure`].
//!
//! ```
//! use dem_core::prelude::*;
//! use dem_core::storage::Fixed;
//!
//! // Two disks 1 mm in radius, approaching head-on at 0.1 m/s.
//! let contact = LinearContact { emod: 1e8, kratio: 1.5, fric: 0.5 };
//! let bond = ParallelBond { pb_emod: 1e8, pb_kratio: 1.5, pb_rmul: 1.0, pb_ten: 1e6, pb_coh: 1e6, pb_fa: 30.0 };
//! let law = BondedParticleLaw::new(contact, bond, ());
//! let mut w: World<f64, _, Fixed<8, 8>> = World::new(WorldConfig::new(1e-7, 1e-4), law, 8, 8).unwrap();
//! let mut a = Disk::new(point::<f64>(0.0, 0.0), 1e-3, 2650.0);
//! let mut b = Disk::new(point::<f64>(2.001e-3, 0.0), 1e-3, 2650.0);
//! a.vel = point::<f64>(0.05, 0.0);
//! b.vel = point::<f64>(-0.05, 0.0);
//! w.add_disk(a).unwrap();
//! w.add_disk(b).unwrap();
//! w.config.damping = 0.0;
//! for _ in 0..2000 {
//!     w.step().unwrap();
//! }
//! assert!(w.disks()[0].vel.x < 0.0, "the disks bounced");
//! ```

#![no_std]
#![cfg_attr(not(feature = "std"), forbid(unsafe_code))]

#[cfg(feature = "std")]
extern crate std as _;

pub mod body;
pub mod contacts;
pub mod grid;
pub mod integrate;
pub mod law;
pub mod measure;
pub mod real;
pub mod storage;
pub mod world;

pub use real::{Real, Vector};
pub use world::{RestoreError, World, WorldConfig, WorldState};

/// The names most programs need.
pub mod prelude {
    pub use crate::body::{point, Disk, Wall, WallContactParams, THICKNESS};
    pub use crate::law::bonded::{BondedHistory, BondedParticleLaw};
    pub use crate::law::effects::{Effect, EffectSet, EffectValues, WithLaw};
    pub use crate::law::hooke::HookeContact;
    pub use crate::law::linear::LinearContact;
    pub use crate::law::parallel_bond::{Bond, ParallelBond};
    pub use crate::law::{BondStatus, ContactLaw, Interaction, Kinematics};
    pub use crate::real::{v2, Real, Vector, V2};
    #[cfg(feature = "std")]
    pub use crate::storage::Heap;
    pub use crate::storage::{Buffer, CapacityError, Fixed, Storage};
    pub use crate::world::{World, WorldConfig, WorldState};
}
