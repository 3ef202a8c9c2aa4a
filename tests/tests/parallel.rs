//! The rayon path must give the serial path's bytes: the serial path scatters each contact's
//! force into both disks in contact order, the rayon path gathers them per disk in the same
//! order, so neither the path nor the thread count can change a single bit.

use dem_core::prelude::*;
use dem_tests::*;

fn snapshot<R: Real, L: ContactLaw<R>>(w: &TestWorld<R, L>) -> Vec<u64> {
    let mut out = Vec::new();
    for d in w.disks() {
        for v in d.state() {
            out.push(v.f64().to_bits());
        }
    }
    for wall in w.walls() {
        out.push(wall.force.x().f64().to_bits());
        out.push(wall.force.y().f64().to_bits());
    }
    out
}

fn run<R: Real, L: ContactLaw<R>>(law: L, threads: usize, install: bool) -> Vec<u64> {
    let mut w = boxed_grid::<R, L>(law, 60, 60, 1e-3, 0.5, 9);
    if install {
        w.install_bonds(R::of(1e-4), 3).unwrap();
    }
    w.parallel = threads > 1;
    // Smaller worlds run the serial passes whatever `parallel` says, and the test would compare
    // the serial path with itself.
    assert!(w.disks().len() >= dem_core::world::PARALLEL_MIN_DISKS);
    let pool = rayon::ThreadPoolBuilder::new()
        .num_threads(threads)
        .build()
        .unwrap();
    pool.install(|| {
        for _ in 0..1500 {
            w.step().unwrap();
        }
    });
    assert!(w.rebuilds() > 1, "the run crossed neighbour rebuilds");
    snapshot(&w)
}

#[test]
fn rayon_and_serial_paths_give_identical_bytes_bonded_f64() {
    let law = BondedParticleLaw::new(
        linear::<f64>(1e8, 0.5),
        bond::<f64>(1e8, 2e5, 2e5, 30.0),
        (),
    );
    let serial = run::<f64, _>(law, 1, true);
    assert_eq!(serial, run::<f64, _>(law, 2, true));
    assert_eq!(serial, run::<f64, _>(law, 3, true));
    assert_eq!(serial, run::<f64, _>(law, 4, true));
}

#[test]
fn rayon_and_serial_paths_give_identical_bytes_hooke_f32() {
    let law = HookeContact {
        kn: 1e8f32,
        kt: 1e8 / 1.5,
        gamma_n: 2.2e5,
        mu: 0.5,
    };
    let serial = run::<f32, _>(law, 1, false);
    assert_eq!(serial, run::<f32, _>(law, 2, false));
    assert_eq!(serial, run::<f32, _>(law, 4, false));
}
