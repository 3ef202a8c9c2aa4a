//! A bare-metal program that runs the dem kernel at fixed capacity in f32 and in f64.
//!
//! Nothing here allocates: each world lives on the stack in `heapless` storage sized for
//! 512 disks and 1536 contacts. CI builds it for `thumbv7em-none-eabihf` and runs it under
//! QEMU's mps2-an386 (`cargo run --release --target thumbv7em-none-eabihf`): it prints, per
//! precision, the bonds and a checksum of the final state, which CI compares with the host's
//! run of the same world (`world.rs`), and the instructions each step took, then exits QEMU
//! through semihosting with success, or failure if a run did not complete.

#![no_std]
#![no_main]

mod world;

use core::sync::atomic::{AtomicU32, Ordering};
use cortex_m::peripheral::{syst::SystClkSource, SYST};
use cortex_m_rt::{entry, exception};
use cortex_m_semihosting::{debug, hprintln};
use dem_core::Real;
use world::DeviceWorld;

/// Static memory of one world, bytes, exported so `nm` can read it off the binary.
#[no_mangle]
#[used]
pub static DEM_WORLD_BYTES_F32: usize = core::mem::size_of::<DeviceWorld<f32>>();
/// The same in f64.
#[no_mangle]
#[used]
pub static DEM_WORLD_BYTES_F64: usize = core::mem::size_of::<DeviceWorld<f64>>();

/// SysTick's counter is 24 bits: the exception counts its wraps so long runs still time right.
static WRAPS: AtomicU32 = AtomicU32::new(0);
const RELOAD: u32 = 0x00FF_FFFF;

#[exception]
fn SysTick() {
    WRAPS.fetch_add(1, Ordering::Relaxed);
}

/// SysTick ticks since it was started (it counts down, so elapsed is `RELOAD - current`).
fn ticks() -> u64 {
    loop {
        let w = WRAPS.load(Ordering::Relaxed);
        let c = SYST::get_current();
        // A wrap between the two reads would pair an old count with a new counter: read again.
        if WRAPS.load(Ordering::Relaxed) == w {
            return ((w as u64) << 24) + (RELOAD - c) as u64;
        }
    }
}

/// Instructions per SysTick tick, measured on a loop of known length rather than taken from
/// QEMU's clock settings: under `-icount shift=0` it is constant, otherwise meaningless.
fn instructions_per_tick() -> f64 {
    const ITERS: u32 = 1_000_000;
    let t0 = ticks();
    // Two instructions an iteration, none of them memory: `subs` and the taken `bne`.
    // SAFETY: the loop touches only the one register it is given.
    unsafe {
        core::arch::asm!(
            "2:",
            "subs {n}, #1",
            "bne 2b",
            n = inout(reg) ITERS => _,
            options(nomem, nostack)
        );
    }
    let t = ticks() - t0;
    (2 * ITERS) as f64 / t as f64
}

/// One precision: the run, its report line, and whether it completed.
fn report<R: Real>(per_tick: f64) -> bool {
    let mut marks = [0u64; 2];
    let mut k = 0;
    let out = world::run::<R>(|| {
        marks[k.min(1)] = ticks();
        k += 1;
    });
    let Some(o) = out else {
        hprintln!("dem-device {} failed: capacity ran out", R::NAME);
        return false;
    };
    let per_step = (marks[1] - marks[0]) as f64 * per_tick / world::STEPS as f64;
    hprintln!(
        "dem-device {} installed={} intact={} checksum={:016x} steps={} instructions_per_step={}",
        R::NAME,
        o.installed,
        o.intact,
        o.checksum,
        world::STEPS,
        per_step as u64
    );
    true
}

#[entry]
fn main() -> ! {
    let mut p = cortex_m::Peripherals::take().unwrap();
    p.SYST.set_clock_source(SystClkSource::Core);
    p.SYST.set_reload(RELOAD);
    p.SYST.clear_current();
    p.SYST.enable_interrupt();
    p.SYST.enable_counter();
    // The counter starts at 0 and reloads on its first tick: counting from before that would
    // read RELOAD and then go backwards.
    while SYST::get_current() == 0 {}
    let per_tick = instructions_per_tick();
    hprintln!("dem-device instructions_per_tick={}", per_tick);
    let ok = report::<f32>(per_tick) & report::<f64>(per_tick);
    debug::exit(if ok {
        debug::EXIT_SUCCESS
    } else {
        debug::EXIT_FAILURE
    });
    // Reached only without a semihosting host to end the run: sleep rather than spin.
    loop {
        cortex_m::asm::wfi();
    }
}

#[panic_handler]
fn panic(info: &core::panic::PanicInfo) -> ! {
    hprintln!("dem-device panic: {}", info);
    debug::exit(debug::EXIT_FAILURE);
    loop {
        cortex_m::asm::wfi();
    }
}
