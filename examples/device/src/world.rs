//! The device's world, shared with the host: a bonded 16 x 16 block at fixed capacity, and a
//! checksum of its state.
//!
//! This file depends on nothing but `dem-core`, so the workspace's test crate compiles the very
//! same source on the host (`tests/tests/device.rs` includes it by path) and can check that the
//! emulated Cortex-M4F and the host reach the same bits in each precision.

use dem_core::prelude::*;

/// Disks a device world holds.
pub const DISKS: usize = 512;
/// Contacts a device world holds (three per disk is ample for a dense 2D packing).
pub const CONTACTS: usize = 1536;
/// Disks per side of the square block.
pub const SIDE: usize = 16;
/// Steps the device runs in each precision.
pub const STEPS: u32 = 100;

/// The device world in precision `R`.
pub type DeviceWorld<R> = World<R, BondedParticleLaw<R>, Fixed<DISKS, CONTACTS>>;

/// What one precision's run reports.
#[derive(Debug, Clone, Copy, PartialEq, Eq)]
pub struct Outcome {
    /// Bonds installed before the first step.
    pub installed: usize,
    /// Bonds still intact after the last step.
    pub intact: usize,
    /// FNV-1a of the bits of every disk's position, velocity, spin and rotation.
    pub checksum: u64,
}

/// Builds the block: disks of 1 mm radius touching on a square lattice, bonded to their
/// touching neighbours, with one corner disk kicked so that the run does not sit at rest.
/// Returns the world and the number of bonds installed, or `None` if capacity ran out.
pub fn build<R: Real>() -> Option<(DeviceWorld<R>, usize)> {
    let contact = LinearContact {
        emod: R::of(1e8),
        kratio: R::of(1.5),
        fric: R::of(0.5),
    };
    let bond = ParallelBond {
        pb_emod: R::of(1e8),
        pb_kratio: R::of(1.5),
        pb_rmul: R::ONE,
        pb_ten: R::of(1e6),
        pb_coh: R::of(1e6),
        pb_fa: R::of(30.0),
    };
    let law = BondedParticleLaw::new(contact, bond, ());
    let mut w = DeviceWorld::<R>::new(
        WorldConfig::new(R::of(1e-7), R::of(1e-4)),
        law,
        DISKS,
        CONTACTS,
    )
    .ok()?;
    let r = 1e-3;
    for iy in 0..SIDE {
        for ix in 0..SIDE {
            let d = Disk::new(
                point::<R>(2.0 * r * ix as f64, 2.0 * r * iy as f64),
                R::of(r),
                R::of(2650.0),
            );
            w.add_disk(d).ok()?;
        }
    }
    let installed = w.install_bonds(R::of(1e-9), 1).ok()?;
    w.disks_mut()[0].vel = point::<R>(-0.01, 0.0);
    Some((w, installed))
}

/// FNV-1a over the state that the integrator writes. Each value goes through `f64`, which is
/// exact for `f32`, so one checksum serves both precisions and any changed bit changes it.
pub fn checksum<R: Real>(w: &DeviceWorld<R>) -> u64 {
    let mut h: u64 = 0xcbf2_9ce4_8422_2325;
    let mut eat = |v: R| {
        for b in v.f64().to_bits().to_le_bytes() {
            h = (h ^ b as u64).wrapping_mul(0x0000_0100_0000_01b3);
        }
    };
    for d in w.disks() {
        for v in d.state() {
            eat(v);
        }
    }
    h
}

/// The whole run of one precision: build, `STEPS` steps, tally. `between` is called just
/// before the first step and just after the last, so the device can read its timer around the
/// steps alone.
pub fn run<R: Real>(mut between: impl FnMut()) -> Option<Outcome> {
    let (mut w, installed) = build::<R>()?;
    between();
    for _ in 0..STEPS {
        w.step().ok()?;
    }
    between();
    Some(Outcome {
        installed,
        intact: dem_core::measure::bonds(&w).intact,
        checksum: checksum(&w),
    })
}
