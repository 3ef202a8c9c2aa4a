//! A bare-metal program that runs the dem kernel at fixed capacity in f32 and in f64.
//!
//! Nothing here allocates: each world lives on the stack in `heapless` storage sized for
//! 512 disks and 1536 contacts. CI builds it for `thumbv7em-none-eabihf`; its code size and
//! the `size_of` of each world are what a device integrator budgets for.

#![no_std]
#![no_main]

use dem_core::prelude::*;

/// Disks a device world holds.
pub const DISKS: usize = 512;
/// Contacts a device world holds (three per disk is ample for a dense 2D packing).
pub const CONTACTS: usize = 1536;

/// The device world in precision `R`.
pub type DeviceWorld<R> = World<R, BondedParticleLaw<R>, Fixed<DISKS, CONTACTS>>;

/// Static memory of one world, bytes, exported so `nm` can read it off the binary.
#[no_mangle]
#[used]
pub static DEM_WORLD_BYTES_F32: usize = core::mem::size_of::<DeviceWorld<f32>>();
/// The same in f64.
#[no_mangle]
#[used]
pub static DEM_WORLD_BYTES_F64: usize = core::mem::size_of::<DeviceWorld<f64>>();

/// Builds a bonded 16 x 16 block, loads it for `steps` steps, and returns the intact bonds.
fn run<R: Real>(steps: u32) -> usize {
    let contact = LinearContact { emod: R::of(1e8), kratio: R::of(1.5), fric: R::of(0.5) };
    let bond = ParallelBond {
        pb_emod: R::of(1e8),
        pb_kratio: R::of(1.5),
        pb_rmul: R::ONE,
        pb_ten: R::of(1e6),
        pb_coh: R::of(1e6),
        pb_fa: R::of(30.0),
    };
    let law = BondedParticleLaw::new(contact, bond, ());
    let Ok(mut w) = DeviceWorld::<R>::new(WorldConfig::new(R::of(1e-7), R::of(1e-4)), law, DISKS, CONTACTS) else {
        return 0;
    };
    let r = 1e-3;
    for iy in 0..16 {
        for ix in 0..16 {
            let d = Disk::new(point::<R>(2.0 * r * ix as f64, 2.0 * r * iy as f64), R::of(r), R::of(2650.0));
            if w.add_disk(d).is_err() {
                return 0;
            }
        }
    }
    if w.install_bonds(R::of(1e-9), 1).is_err() {
        return 0;
    }
    w.disks_mut()[0].vel = point::<R>(-0.01, 0.0);
    for _ in 0..steps {
        if w.step().is_err() {
            return 0;
        }
    }
    dem_core::measure::bonds(&w).intact
}

/// Entry point: runs both precisions forever (a device would report the results).
#[no_mangle]
pub extern "C" fn _start() -> ! {
    let mut sink = 0usize;
    loop {
        sink = sink.wrapping_add(run::<f32>(100));
        sink = sink.wrapping_add(run::<f64>(100));
        core::hint::black_box(sink);
    }
}

#[panic_handler]
fn panic(_: &core::panic::PanicInfo) -> ! {
    loop {}
}
