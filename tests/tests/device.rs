//! The device's world (`examples/device/src/world.rs`, compiled here from the same source) on
//! the host: its physics, and whether the emulated Cortex-M4F reached the host's bits.
//!
//! The bit check needs the device's output, which `.ci/run` produces by running the device
//! under QEMU and hands over as `DEM_DEVICE_LOG`; without it that test says so and passes, so
//! the README's `cargo test --workspace` needs no QEMU.

#[path = "../../examples/device/src/world.rs"]
mod world;

use dem_core::Real;
use world::{Outcome, SIDE};

fn host<R: Real>() -> Outcome {
    world::run::<R>(|| {}).expect("the device world fits its fixed capacity")
}

#[test]
fn device_block_is_bonded_to_its_lattice_neighbours_and_the_kick_breaks_none() {
    // Disks touching on a square lattice: each row and each column has SIDE - 1 touching pairs
    // and the diagonals are 0.83 r apart, so only the lattice edges get a bond.
    let lattice_edges = 2 * SIDE * (SIDE - 1);
    // The kicked disk's 0.01 m/s loads a bond to about rho c v = 2650 * sqrt(1e8 / 2650) * 0.01,
    // 5 kPa, far below the 1 MPa strengths: a run that breaks a bond has gone wrong.
    for o in [host::<f32>(), host::<f64>()] {
        assert_eq!(o.installed, lattice_edges);
        assert_eq!(o.intact, lattice_edges);
    }
}

/// The device's report for precision `name`, from lines such as
/// `dem-device f32 installed=480 intact=480 checksum=8cff5a89c0286c31 ...`.
fn device(log: &str, name: &str) -> Outcome {
    let line = log
        .lines()
        .find(|l| l.split_whitespace().take(2).eq(["dem-device", name]))
        .unwrap_or_else(|| panic!("the device printed no {name} result:\n{log}"));
    let field = |key: &str| {
        line.split_whitespace()
            .find_map(|kv| kv.strip_prefix(key)?.strip_prefix('='))
            .unwrap_or_else(|| panic!("no {key} in {line:?}"))
    };
    Outcome {
        installed: field("installed").parse().unwrap(),
        intact: field("intact").parse().unwrap(),
        checksum: u64::from_str_radix(field("checksum"), 16).unwrap(),
    }
}

#[test]
fn device_under_qemu_reaches_the_host_bits_in_each_precision() {
    let Some(path) = std::env::var_os("DEM_DEVICE_LOG") else {
        eprintln!("skipped: DEM_DEVICE_LOG is not set (.ci/run sets it to the output of the device run under QEMU)");
        return;
    };
    let log = std::fs::read_to_string(&path).expect("DEM_DEVICE_LOG names a readable file");
    for (name, host) in [("f32", host::<f32>()), ("f64", host::<f64>())] {
        let dev = device(&log, name);
        assert_eq!(
            dev, host,
            "{name}: device checksum {:016x}, host {:016x}",
            dev.checksum, host.checksum
        );
    }
}
