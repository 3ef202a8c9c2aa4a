//! Property tests of the kernel over arbitrary small assemblies: contact forces are equal and
//! opposite, linear momentum is conserved without walls and damping, nothing turns non-finite
//! at a stable time step, a world restored from its state steps to the same bits, and the
//! square root the kernel uses with `std` gives libm's bits (the one a no_std build uses).

use dem_core::measure;
use dem_core::prelude::*;
use dem_tests::*;
use proptest::prelude::*;

type W = TestWorld<f64, BondedParticleLaw<f64>>;

/// An arbitrary assembly: up to 8 disks of radius 0.5-1.5 mm scattered in a 6 mm square (so
/// that many overlap, some deeply), with velocities up to 0.5 m/s and spins, bonded where
/// they touch, under a contact law with arbitrary stiffness, friction and bond strengths.
#[derive(Debug, Clone)]
struct Assembly {
    disks: Vec<(f64, f64, f64, f64, f64, f64)>,
    emod: f64,
    fric: f64,
    pb_ten: f64,
    kratio: f64,
    bonded: bool,
}

fn assembly() -> impl Strategy<Value = Assembly> {
    (
        prop::collection::vec(
            (
                0.0..6e-3f64,
                0.0..6e-3f64,
                0.5e-3..1.5e-3f64,
                -0.5..0.5f64,
                -0.5..0.5f64,
                -300.0..300.0f64,
            ),
            2..=8,
        ),
        1e7..1e9f64,
        0.0..1.0f64,
        1e5..1e8f64,
        1.0..3.0f64,
        any::<bool>(),
    )
        .prop_map(|(disks, emod, fric, pb_ten, kratio, bonded)| Assembly {
            disks,
            emod,
            fric,
            pb_ten,
            kratio,
            bonded,
        })
}

fn world(a: &Assembly) -> W {
    let contact = LinearContact {
        emod: a.emod,
        kratio: a.kratio,
        fric: a.fric,
    };
    let bond = ParallelBond {
        pb_emod: a.emod,
        pb_kratio: a.kratio,
        pb_rmul: 1.0,
        pb_ten: a.pb_ten,
        pb_coh: a.pb_ten,
        pb_fa: 30.0,
    };
    let law = BondedParticleLaw::new(contact, bond, ());
    let mut cfg = WorldConfig::new(1e-9, 2e-4);
    cfg.damping = 0.0;
    let n = a.disks.len();
    let mut w = W::new(cfg, law, n, n * n).unwrap();
    for &(x, y, r, vx, vy, spin) in &a.disks {
        let mut d = Disk::new(point::<f64>(x, y), r, RHO);
        d.vel = point::<f64>(vx, vy);
        d.spin = spin;
        w.add_disk(d).unwrap();
    }
    if a.bonded {
        w.install_bonds(1e-5, 7).unwrap();
    }
    // Half the critical step of the densest arrangement: deep overlaps stiffen nothing in a
    // linear law, so this stays stable whatever the assembly.
    let crit = w.critical_dt().unwrap().unwrap_or(1e-7);
    w.config.dt = 0.5 * crit;
    w
}

fn momentum_scale(w: &W) -> f64 {
    w.disks()
        .iter()
        .map(|d| d.mass() * (d.vel.x.abs() + d.vel.y.abs()))
        .sum::<f64>()
}

proptest! {
    #![proptest_config(ProptestConfig { cases: 64, .. ProptestConfig::default() })]

    /// Each pair's force on j is minus its force on i: over one step, the momentum one disk
    /// gains the rest lose, to rounding, whatever the overlaps, bonds and friction.
    #[test]
    fn forces_are_equal_and_opposite(a in assembly()) {
        let mut w = world(&a);
        let before: Vec<(f64, f64)> = w.disks().iter().map(|d| (d.vel.x, d.vel.y)).collect();
        w.step().unwrap();
        let (mut sx, mut sy, mut scale) = (0.0, 0.0, 0.0);
        for (d, v0) in w.disks().iter().zip(&before) {
            let (fx, fy) = (d.mass() * (d.vel.x - v0.0), d.mass() * (d.vel.y - v0.1));
            sx += fx;
            sy += fy;
            scale += fx.abs() + fy.abs();
        }
        prop_assert!(sx.abs() <= 1e-9 * scale + 1e-30, "net x impulse {sx} of {scale}");
        prop_assert!(sy.abs() <= 1e-9 * scale + 1e-30, "net y impulse {sy} of {scale}");
    }

    /// Without walls or damping the total linear momentum is conserved over many steps.
    #[test]
    fn momentum_is_conserved(a in assembly()) {
        let mut w = world(&a);
        let p0 = measure::momentum(&w);
        let mut scale = momentum_scale(&w);
        for _ in 0..200 {
            w.step().unwrap();
            scale = scale.max(momentum_scale(&w));
        }
        let p1 = measure::momentum(&w);
        prop_assert!((p1.0 - p0.0).abs() <= 1e-9 * scale, "{p0:?} -> {p1:?}");
        prop_assert!((p1.1 - p0.1).abs() <= 1e-9 * scale, "{p0:?} -> {p1:?}");
        for d in w.disks() {
            prop_assert!(d.pos.x.is_finite() && d.pos.y.is_finite() && d.vel.x.is_finite());
        }
    }

    /// A world restored from another's state steps to the same bits (what checkpoints rely on).
    #[test]
    fn a_restored_world_steps_to_the_same_bits(a in assembly(), k in 0usize..50) {
        let mut w = world(&a);
        for _ in 0..k {
            w.step().unwrap();
        }
        let s = w.state();
        let (disks, refpos, contacts, outs, wcs, walls) = (
            s.disks.to_vec(), s.refpos.to_vec(), s.contacts.to_vec(),
            s.interactions.to_vec(), s.wall_contacts.to_vec(), s.walls.to_vec(),
        );
        let copy = dem_core::WorldState {
            disks: &disks, refpos: &refpos, contacts: &contacts, interactions: &outs,
            wall_contacts: &wcs, walls: &walls, ..s
        };
        let n = a.disks.len();
        let mut r = W::new(WorldConfig::new(1.0, 0.0), w.law, n, n * n).unwrap();
        r.restore(&copy).unwrap();
        for _ in 0..50 {
            w.step().unwrap();
            r.step().unwrap();
        }
        prop_assert_eq!(w.disks(), r.disks());
        prop_assert_eq!(w.steps(), r.steps());
        prop_assert_eq!(w.rebuilds(), r.rebuilds());
        prop_assert_eq!(w.time().to_bits(), r.time().to_bits());
    }
}

#[test]
fn restore_refuses_an_inconsistent_state() {
    let a = Assembly {
        disks: vec![
            (0.0, 0.0, 1e-3, 0.0, 0.0, 0.0),
            (1.9e-3, 0.0, 1e-3, 0.0, 0.0, 0.0),
        ],
        emod: 1e8,
        fric: 0.5,
        pb_ten: 1e6,
        kratio: 1.5,
        bonded: true,
    };
    let w = world(&a);
    let s = w.state();
    assert_eq!(s.contacts.len(), 1);
    let mut bad = s.contacts.to_vec();
    bad[0].j = 5; // no such disk
    let mut r = W::new(WorldConfig::new(1.0, 0.0), w.law, 2, 4).unwrap();
    let e = r
        .restore(&dem_core::WorldState {
            contacts: &bad,
            ..s
        })
        .unwrap_err();
    assert!(matches!(e, dem_core::RestoreError::Inconsistent(_)), "{e}");
    let e = r
        .restore(&dem_core::WorldState {
            refpos: &s.refpos[..1],
            ..s
        })
        .unwrap_err();
    assert!(matches!(e, dem_core::RestoreError::Inconsistent(_)), "{e}");
    // More disks than the world can hold.
    let mut small = W::new(WorldConfig::new(1.0, 0.0), w.law, 1, 4).unwrap();
    let e = small.restore(&s).unwrap_err();
    assert!(matches!(e, dem_core::RestoreError::Capacity(_)), "{e}");
}

proptest! {
    #![proptest_config(ProptestConfig { cases: 4096, .. ProptestConfig::default() })]

    /// Guards the promise that a device build (libm) and a std build (the compiler's square
    /// root) compute the same contacts: both must be the correctly rounded root.
    #[test]
    fn the_square_root_gives_the_same_bits_with_and_without_std(
        b64 in 0u64..0x7ff0_0000_0000_0000u64,
        b32 in 0u32..0x7f80_0000u32,
    ) {
        let (x, y) = (f64::from_bits(b64), f32::from_bits(b32));
        prop_assert_eq!(<f64 as Real>::sqrt(x).to_bits(), libm::sqrt(x).to_bits());
        prop_assert_eq!(<f32 as Real>::sqrt(y).to_bits(), libm::sqrtf(y).to_bits());
    }
}
