//! Physics of the kernel against closed forms (validation.md, section 1) and conservation laws.

use dem_core::law::effects::rolling::RollingResistance;
use dem_core::measure;
use dem_core::prelude::*;
use dem_tests::*;

/// Two equal disks, radius `r`, approaching at relative speed `v` along x, touching at t = 0.
fn head_on<R: Real, L: ContactLaw<R>>(law: L, r: f64, v: f64, dt: f64) -> TestWorld<R, L> {
    let mut cfg = WorldConfig::new(R::of(dt), R::of(0.2 * r));
    cfg.damping = R::ZERO;
    let mut w = TestWorld::new(cfg, law, 2, 4).unwrap();
    let mut a = Disk::new(point::<R>(0.0, 0.0), R::of(r), R::of(RHO));
    let mut b = Disk::new(point::<R>(2.0 * r, 0.0), R::of(r), R::of(RHO));
    a.vel = point::<R>(0.5 * v, 0.0);
    b.vel = point::<R>(-0.5 * v, 0.0);
    w.add_disk(a).unwrap();
    w.add_disk(b).unwrap();
    w
}

/// Runs a head-on impact to separation: (contact time, peak overlap, rebound relative speed).
fn impact<R: Real, L: ContactLaw<R>>(w: &mut TestWorld<R, L>) -> (f64, f64, f64) {
    let (mut steps_in_contact, mut peak) = (0u64, 0.0f64);
    for _ in 0..1_000_000 {
        w.step().unwrap();
        let d = w.disks();
        let overlap = 2.0 * d[0].radius.f64() - (d[1].position_f64().0 - d[0].position_f64().0);
        if overlap > 0.0 {
            steps_in_contact += 1;
            peak = peak.max(overlap);
        } else if steps_in_contact > 0 {
            break;
        }
    }
    let d = w.disks();
    let rebound = d[1].vel.x().f64() - d[0].vel.x().f64();
    (steps_in_contact as f64 * w.config.dt.f64(), peak, rebound)
}

#[test]
fn head_on_impact_matches_linear_spring_closed_form() {
    let (r, v, emod) = (1e-3, 0.1, 1e8);
    let law = BondedParticleLaw::new(
        linear::<f64>(emod, 0.0),
        bond::<f64>(1e8, 1e6, 1e6, 30.0),
        (),
    );
    let m = RHO * std::f64::consts::PI * r * r;
    let m_eff = m / 2.0;
    // kn = 2 min(r) t emod / (r1 + r2) = emod for equal disks at unit thickness.
    let kn = emod;
    let tc = std::f64::consts::PI * (m_eff / kn).sqrt();
    let mut w = head_on::<f64, _>(law, r, v, tc / 2000.0);
    let (t, peak, rebound) = impact(&mut w);
    let peak_expected = v * (m_eff / kn).sqrt();
    assert!((t / tc - 1.0).abs() < 0.01, "contact time {t} vs {tc}");
    assert!(
        (peak / peak_expected - 1.0).abs() < 0.01,
        "peak overlap {peak} vs {peak_expected}"
    );
    assert!(
        (rebound / v - 1.0).abs() < 0.01,
        "rebound speed {rebound} vs {v}"
    );
}

#[test]
fn spring_dashpot_restitution_matches_closed_form() {
    let (r, v, kn) = (1e-3, 0.1, 1e8);
    let m_eff = RHO * std::f64::consts::PI * r * r / 2.0;
    let zeta: f64 = 0.2;
    let gamma_n = 2.0 * zeta * (kn / m_eff).sqrt();
    let law = HookeContact {
        kn,
        kt: kn / 1.5,
        gamma_n,
        mu: 0.5,
    };
    let tc = std::f64::consts::PI * (m_eff / kn).sqrt();
    let mut w = head_on::<f64, _>(law, r, v, tc / 4000.0);
    let (_, _, rebound) = impact(&mut w);
    let e = (-std::f64::consts::PI * zeta / (1.0 - zeta * zeta).sqrt()).exp();
    assert!(
        (rebound / v / e - 1.0).abs() < 0.01,
        "restitution {} vs {e}",
        rebound / v
    );
}

/// The largest relative change of the total energy of the undamped bonded cluster over
/// `steps` steps (see [`energy_drift_of`]).
fn energy_drift<R: Real>(steps: usize) -> f64 {
    let w = bonded_cluster::<R>(6, 6, 1e-3, 2e-5, 0.01, 3);
    energy_drift_of(w, steps, |w| measure::energy(w).contacts)
}

/// The largest relative change of `w`'s total energy over `steps` steps, sampled every 100
/// steps. Total energy at step n: `elastic`, the elastic energy at x_n, read after step n
/// (which brings the bond forces up to x_n and moves the disks on to x_(n+1)), plus kinetic
/// energy at the mid-step average of v(n - 1/2) and v(n + 1/2).
fn energy_drift_of<R: Real, L: ContactLaw<R>>(
    mut w: TestWorld<R, L>,
    steps: usize,
    mut elastic: impl FnMut(&TestWorld<R, L>) -> f64,
) -> f64 {
    let mut e0 = None;
    let mut worst = 0.0f64;
    for s in 0..steps {
        let before: Vec<(f64, f64, f64)> = w
            .disks()
            .iter()
            .map(|d| (d.vel.x().f64(), d.vel.y().f64(), d.spin.f64()))
            .collect();
        w.step().unwrap();
        if s % 100 != 0 {
            continue;
        }
        let elastic = elastic(&w);
        let kinetic: f64 = w
            .disks()
            .iter()
            .zip(&before)
            .map(|(d, b)| {
                let (vx, vy, om) = (
                    (d.vel.x().f64() + b.0) / 2.0,
                    (d.vel.y().f64() + b.1) / 2.0,
                    (d.spin.f64() + b.2) / 2.0,
                );
                0.5 * d.mass().f64() * (vx * vx + vy * vy) + 0.5 * d.inertia().f64() * om * om
            })
            .sum();
        let e = elastic + kinetic;
        let e0 = *e0.get_or_insert(e);
        worst = worst.max((e - e0).abs() / e0);
    }
    worst
}

#[test]
fn undamped_bonded_assembly_conserves_energy_f64() {
    let drift = energy_drift::<f64>(100_000);
    eprintln!("energy drift over 100000 steps, f64: {drift:.3e}");
    assert!(drift < 1e-3, "relative energy drift {drift}");
}

#[test]
fn undamped_bonded_assembly_conserves_energy_f32() {
    let drift = energy_drift::<f32>(100_000);
    eprintln!("energy drift over 100000 steps, f32: {drift:.3e}");
    // f32 carries ~7 digits; the bound is what a 24-bit mantissa allows over 1e5 increments.
    assert!(drift < 2e-2, "relative energy drift {drift}");
}

#[test]
fn linear_momentum_is_conserved_to_rounding() {
    let mut w = bonded_cluster::<f64>(8, 8, 1e-3, 2e-5, 0.01, 11);
    let scale: f64 = w
        .disks()
        .iter()
        .map(|d| d.mass() * (d.vel.x.abs() + d.vel.y.abs()))
        .sum();
    let p0 = measure::momentum(&w);
    for _ in 0..20_000 {
        w.step().unwrap();
    }
    let p = measure::momentum(&w);
    let err = ((p.0 - p0.0).abs() + (p.1 - p0.1).abs()) / scale;
    assert!(err < 1e-12, "momentum changed by {err} of its scale");
}

/// A bonded pair; disk 1 is driven at `vel` with mass and rotation held fixed, disk 0 fixed.
fn driven_pair(vel: (f64, f64), pre: Option<f64>) -> (TestWorld<f64, BondedParticleLaw<f64>>, f64) {
    let r = 1e-3;
    let (ten, coh, fa) = (2e6, 3e6, 30.0);
    let law = BondedParticleLaw::new(linear::<f64>(1e8, 0.5), bond::<f64>(1e8, ten, coh, fa), ());
    let mut cfg = WorldConfig::new(1e-7, 2e-4);
    cfg.damping = 0.0;
    let mut w = TestWorld::new(cfg, law, 2, 4).unwrap();
    for x in [0.0, 2.0 * r] {
        let mut d = Disk::new(point::<f64>(x, 0.0), r, RHO);
        d.inv_mass = 0.0;
        d.inv_inertia = 0.0;
        w.add_disk(d).unwrap();
    }
    assert_eq!(w.install_bonds(1e-9, 1).unwrap(), 1);
    let area = 2.0 * r * THICKNESS;
    if let Some(compress) = pre {
        // Load the bond in compression first: move disk 1 towards disk 0.
        w.disks_mut()[1].vel = point::<f64>(-1e-3, 0.0);
        while w.contacts()[0].hist.bond.fn_ < compress * area {
            w.step().unwrap();
        }
    }
    w.disks_mut()[1].vel = point::<f64>(vel.0, vel.1);
    (w, area)
}

/// Steps until the bond breaks; returns the status and the bond forces just before.
fn until_break(w: &mut TestWorld<f64, BondedParticleLaw<f64>>) -> (BondStatus, Bond<f64>) {
    let mut last = w.contacts()[0].hist.bond;
    for _ in 0..10_000_000 {
        w.step().unwrap();
        let b = w.contacts()[0].hist.bond;
        if b.status != BondStatus::Intact {
            return (b.status, last);
        }
        last = b;
    }
    panic!("the bond never broke");
}

#[test]
fn bonded_pair_breaks_in_tension_at_pb_ten_times_area() {
    let (mut w, area) = driven_pair((1e-3, 0.0), None);
    let (status, last) = until_break(&mut w);
    assert_eq!(status, BondStatus::BrokenTension);
    let strength = w.law.bond.pb_ten * area;
    let f = -last.fn_;
    assert!(
        (f / strength - 1.0).abs() < 0.01,
        "tensile force at break {f} vs {strength}"
    );
}

#[test]
fn bonded_pair_breaks_in_shear_at_the_coulomb_limit() {
    let (mut w, area) = driven_pair((0.0, 1e-3), None);
    let (status, last) = until_break(&mut w);
    assert_eq!(status, BondStatus::BrokenShear);
    // Shearing a pair of fixed disks also stretches the bond a little (the normal turns), so
    // the Coulomb limit is taken at the normal stress the bond carried when it broke.
    assert_shear_break_at_coulomb_limit(&w.law.bond, &last, area);
    assert!(
        last.fn_.abs() / area < 0.05 * w.law.bond.pb_coh,
        "nearly pure shear"
    );
}

fn assert_shear_break_at_coulomb_limit(b: &ParallelBond<f64>, last: &Bond<f64>, area: f64) {
    let strength = (b.pb_coh + last.fn_ / area * b.pb_fa.to_radians().tan()) * area;
    assert!(
        (last.fs.abs() / strength - 1.0).abs() < 0.01,
        "shear force at break {} vs {strength}",
        last.fs
    );
}

#[test]
fn compression_raises_the_bond_shear_strength_by_tan_pb_fa() {
    let sigma = 4e6;
    let (mut w, area) = driven_pair((0.0, 1e-3), Some(sigma));
    let (status, last) = until_break(&mut w);
    assert_eq!(status, BondStatus::BrokenShear);
    assert!(
        last.fn_ / area > 0.5 * sigma,
        "bond still compressed: {} Pa",
        last.fn_ / area
    );
    assert_shear_break_at_coulomb_limit(&w.law.bond, &last, area);
    // and the compression made it stronger than its cohesion alone
    assert!(last.fs.abs() > 1.2 * w.law.bond.pb_coh * area);
}

#[test]
fn disk_slides_on_a_wall_at_fric_times_normal_force() {
    let (r, fric, n) = (1e-3, 0.4, 10.0);
    let law = BondedParticleLaw::new(
        linear::<f64>(1e8, fric),
        bond::<f64>(1e8, 1e6, 1e6, 30.0),
        (),
    );
    let mut w = TestWorld::new(WorldConfig::new(2e-8, 2e-4), law, 1, 4).unwrap();
    let params = WallContactParams {
        kn: 2e8,
        ks: 2e8 / 1.5,
        fric,
    };
    w.add_wall(Wall::new(
        point::<f64>(-1.0, 0.0),
        point::<f64>(1.0, 0.0),
        params,
    ))
    .unwrap();
    let mut d = Disk::new(point::<f64>(0.0, r), r, RHO);
    d.inv_inertia = 0.0; // no rolling: the disk can only stick or slide
    w.add_disk(d).unwrap();
    let (mut onset, mut max_ratio) = (None, 0.0f64);
    let steps = 400_000;
    for s in 0..steps {
        // The push ramps from 0 to 2 fric N.
        let push = 2.0 * fric * n * s as f64 / steps as f64;
        w.set_applied(0, point::<f64>(push, -n));
        w.step().unwrap();
        let wc = w.wall_contacts()[0];
        let normal = wc.force.y; // the wall pushes the disk up
        if normal > 0.5 * n {
            max_ratio = max_ratio.max(wc.force.x.abs() / (fric * normal));
        }
        // Slip begins when the shear force saturates; until then it balances the push.
        if onset.is_none() && normal > 0.5 * n && wc.force.x.abs() >= (1.0 - 1e-9) * fric * normal {
            onset = Some(push);
        }
    }
    let onset = onset.expect("the disk never slid");
    assert!(
        max_ratio <= 1.0 + 1e-9,
        "shear force exceeded fric N: ratio {max_ratio}"
    );
    assert!(
        (max_ratio - 1.0).abs() < 0.01,
        "shear force reached {max_ratio} of fric N"
    );
    assert!(
        (onset / (fric * n) - 1.0).abs() < 0.01,
        "sliding began at push {onset} vs fric N {}",
        fric * n
    );
}

#[test]
fn bond_history_survives_neighbour_rebuilds() {
    // A bonded pair translating together: every rebuild must keep the same bond and forces.
    let mut w = bonded_cluster::<f64>(2, 1, 1e-3, 2e-5, 0.0, 1);
    for d in w.disks_mut() {
        d.vel = point::<f64>(5.0, 0.0);
        d.inv_mass = 0.0; // prescribed motion, so the bond force is steady
        d.inv_inertia = 0.0;
    }
    w.disks_mut()[1].vel = point::<f64>(5.0 + 1e-3, 0.0);
    for _ in 0..200 {
        w.step().unwrap();
    }
    let before = w.contacts()[0].hist.bond;
    let rebuilds = w.rebuilds();
    w.disks_mut()[1].vel = point::<f64>(5.0, 0.0);
    for _ in 0..20_000 {
        w.step().unwrap();
    }
    assert!(
        w.rebuilds() > rebuilds + 5,
        "the pair moved far enough to force rebuilds"
    );
    let after = w.contacts()[0].hist.bond;
    assert_eq!(after.status, BondStatus::Intact);
    assert!(
        (after.fn_ - before.fn_).abs() <= 1e-6 * before.fn_.abs(),
        "bond force {} -> {}",
        before.fn_,
        after.fn_
    );
}

#[test]
fn f32_and_f64_agree_on_a_short_bonded_run() {
    // The same cluster in both precisions: velocities after 5000 steps agree to a few f32 ulps
    // of the velocity scale (0.01 m/s), and positions to a small fraction of a radius.
    let mut a = bonded_cluster::<f64>(6, 6, 1e-3, 2e-5, 0.01, 5);
    let mut b = bonded_cluster::<f32>(6, 6, 1e-3, 2e-5, 0.01, 5);
    b.config.dt = a.config.dt as f32;
    for _ in 0..5000 {
        a.step().unwrap();
        b.step().unwrap();
    }
    let (mut dv, mut dx) = (0.0f64, 0.0f64);
    for (p, q) in a.disks().iter().zip(b.disks()) {
        dv = dv.max(
            (p.vel.x - q.vel.x as f64)
                .abs()
                .max((p.vel.y - q.vel.y as f64).abs()),
        );
        let (pp, qq) = (p.position_f64(), q.position_f64());
        dx = dx.max((pp.0 - qq.0).abs().max((pp.1 - qq.1).abs()));
    }
    eprintln!("f32 vs f64 after 5000 steps: max |dv| {dv:.3e} m/s, max |dx| {dx:.3e} m");
    assert!(dv < 1e-5, "velocity difference {dv} m/s (scale 0.01 m/s)");
    assert!(dx < 1e-9, "position difference {dx} m (radius 1e-3 m)");
}

#[test]
fn full_storage_is_a_typed_error_not_a_panic() {
    let law = BondedParticleLaw::new(
        linear::<f32>(1e8, 0.5),
        bond::<f32>(1e8, 1e6, 1e6, 30.0),
        (),
    );
    let mut w: World<f32, _, Fixed<4, 4>> =
        World::new(WorldConfig::new(1e-7, 1e-4), law, 4, 4).unwrap();
    for i in 0..4 {
        w.add_disk(Disk::new(point::<f32>(i as f64 * 1e-3, 0.0), 5e-4, 2650.0))
            .unwrap();
    }
    let err = w
        .add_disk(Disk::new(point::<f32>(1.0, 0.0), 5e-4, 2650.0))
        .unwrap_err();
    assert_eq!((err.what, err.capacity), ("disks", 4));
    // Four touching disks in a row and one contact slot too few: the rebuild reports it.
    let mut w: World<f32, _, Fixed<4, 2>> =
        World::new(WorldConfig::new(1e-7, 1e-4), law, 4, 2).unwrap();
    for i in 0..4 {
        w.add_disk(Disk::new(point::<f32>(i as f64 * 1e-3, 0.0), 5e-4, 2650.0))
            .unwrap();
    }
    let err = w.step().unwrap_err();
    assert_eq!((err.what, err.capacity), ("contacts", 2));
}

#[test]
fn critical_time_step_of_a_pair_matches_sqrt_m_over_k() {
    let r = 1e-3;
    let law = BondedParticleLaw::new(
        linear::<f64>(1e8, 0.5),
        bond::<f64>(1e8, 1e6, 1e6, 30.0),
        (),
    );
    let mut w = TestWorld::new(WorldConfig::new(1e-7, 2e-4), law, 2, 4).unwrap();
    w.add_disk(Disk::new(point::<f64>(0.0, 0.0), r, RHO))
        .unwrap();
    w.add_disk(Disk::new(point::<f64>(2.0 * r - 1e-7, 0.0), r, RHO))
        .unwrap();
    let dt = w.critical_dt().unwrap().unwrap();
    let m = RHO * std::f64::consts::PI * r * r;
    let kn = 1e8; // emod for equal disks
    let ks = kn / 1.5;
    let tran = (m / (kn + ks)).sqrt();
    let rot = (0.5 * m * r * r / (ks * r * r)).sqrt();
    assert!(
        (dt / tran.min(rot) - 1.0).abs() < 1e-12,
        "dt {dt} vs {}",
        tran.min(rot)
    );
}

/// Guards the f32 wall rounding found against LAMMPS: a platen at y = 0.127 m moving 1e-8 m per
/// step (less than an f32 ulp there) once moved 1.49x too far, inflating the stress by 18 %.
#[test]
fn regression_f32_wall_keeps_sub_ulp_motion() {
    let p = WallContactParams {
        kn: 1e8f32,
        ks: 1e8 / 1.5,
        fric: 0.5,
    };
    // 0.125 and 0.0625 are exact in binary, so only the motion can round.
    let mut w = Wall::new(point::<f32>(0.0, 0.125), point::<f32>(-0.0635, 0.125), p);
    for _ in 0..20_000 {
        w.translate(point::<f32>(0.0, -1e-8));
    }
    // A disk centre just below the wall measures the travelled distance through `offset`.
    let (off, _) = w.offset(point::<f32>(-0.03, 0.0625), point::<f32>(0.0, 0.0));
    let travelled = 0.0625 - off.y as f64;
    // Resolution of the f32 offset (~0.06 m) is 4e-9 m; the old rounding erred by 1e-4 m.
    assert!(
        (travelled - 2e-4).abs() < 2e-8,
        "moved {travelled} m for 2e-4 m"
    );
}

/// A run that diverges between two of its driver's stability checks hands the neighbour
/// search NaN and infinite positions; the step must go on (the driver then stops the run with
/// exit 3), not panic on an out-of-range cell index (seen in a twhc run before its
/// membrane fix).
#[test]
fn regression_non_finite_positions_do_not_panic_the_neighbour_search() {
    for bad in [f64::NAN, f64::INFINITY, f64::NEG_INFINITY, 1e300] {
        let mut w = bonded_cluster::<f64>(4, 4, 1e-3, 1e-5, 0.0, 1);
        w.step().unwrap();
        w.disks_mut()[5].pos = point::<f64>(bad, 0.01);
        w.disks_mut()[6].pos = point::<f64>(0.002, bad);
        for _ in 0..3 {
            w.step()
                .expect("a step with non-finite positions is not a capacity error");
        }
    }
}

/// A bonded ring of 8 disks with rolling resistance on (`mu_r` 1), spun alternately at
/// `+-SPIN`, so that every pair of neighbours rolls on each other and the rolling springs take
/// a large part of the vibration. Rolling needs a normal force, so neighbours overlap: the
/// ring is made with overlaps `OVERLAP`, bonded stress-free, and settled with local damping
/// (the contacts push the ring wider until the bonds hold it). The ring's symmetry keeps the
/// motion a pure rolling one: no shear at the contacts, no turning of the lines between
/// centres, under which an incremental bond holding a preload would err at first order in
/// dt. The contacts are frictionless (no slip to dissipate); the bonds (`pb_rmul` 0.3) are
/// three times stiffer than the contacts in the normal direction, so the overlaps never open
/// (an opened contact forgets its moment), and about as stiff as the rolling springs in
/// rotation; the spin keeps every moment below its limit `R_bar Fn` (a slipping spring
/// dissipates). Returns the drift, the rolling springs' mean share of the stored energy over
/// the samples, and the largest moment over its limit. `without_rolling_energy` leaves the
/// effect's energy out of the total, to show that the bound needs it.
fn rolling_energy_drift(steps: usize, without_rolling_energy: bool) -> (f64, f64, f64) {
    const N: usize = 8;
    const RADIUS: f64 = 1e-3;
    const OVERLAP: f64 = 2e-5;
    // About 60 % of the moment's limit at the peaks.
    const SPIN: f64 = 3000.0;
    let contact = LinearContact {
        emod: 1e8,
        kratio: 2.5,
        fric: 0.0,
    };
    let cement = ParallelBond {
        pb_rmul: 0.3,
        ..bond::<f64>(1e9, 1e12, 1e12, 30.0)
    };
    let law = BondedParticleLaw::new(contact, cement, RollingResistance { mu_r: 1.0 });
    let mut cfg = WorldConfig::new(1e-8, 0.2 * RADIUS);
    cfg.damping = 0.7;
    let mut w = TestWorld::new(cfg, law, N, 4 * N).unwrap();
    let centres = (2.0 * RADIUS - OVERLAP) / (2.0 * (std::f64::consts::PI / N as f64).sin());
    for i in 0..N {
        let a = 2.0 * std::f64::consts::PI * i as f64 / N as f64;
        let d = Disk::new(
            point::<f64>(centres * a.cos(), centres * a.sin()),
            RADIUS,
            RHO,
        );
        w.add_disk(d).unwrap();
    }
    assert_eq!(
        w.install_bonds(0.0, 7).unwrap(),
        N,
        "one bond per neighbour pair"
    );
    w.config.dt = w.critical_dt().unwrap().unwrap() * 0.1;
    for _ in 0..20_000 {
        w.step().unwrap();
    }
    w.config.damping = 0.0;
    for (i, d) in w.disks_mut().iter_mut().enumerate() {
        d.vel = point::<f64>(0.0, 0.0);
        d.spin = if i % 2 == 0 { SPIN } else { -SPIN };
    }
    // The same contacts and bonds without the effect: the rolling springs' share is what the
    // law reports beyond it, whatever the hook computes.
    let plain = BondedParticleLaw::new(contact, cement, ());
    let (kn, _) = contact.stiffness(RADIUS, RADIUS);
    let (mut shares, mut slip) = (Vec::new(), 0.0f64);
    let drift = energy_drift_of(w, steps, |w| {
        // The linear contact's energy is read from the gap, and the disks are at x_(n+1): the
        // gap at x_n is that of the positions one step back, x - v dt.
        let dt = w.config.dt;
        let back = |d: &Disk<f64>| {
            let (x, y) = d.position_f64();
            (x - d.vel.x() * dt, y - d.vel.y() * dt)
        };
        let (mut all, mut rolling) = (0.0, 0.0);
        for c in w.contacts() {
            let (a, b) = (&w.disks()[c.i as usize], &w.disks()[c.j as usize]);
            let mut k = w.contact_kinematics(c).unwrap();
            let ((xa, ya), (xb, yb)) = (back(a), back(b));
            k.gap = (xb - xa).hypot(yb - ya) - a.radius - b.radius;
            assert!(
                k.gap < 0.0,
                "a contact opened: the moment it forgets is lost energy"
            );
            let h = BondedHistory {
                fs: c.hist.fs,
                bond: c.hist.bond,
                effect: (),
            };
            let (e, e_plain) = (w.law.energy(&k, &c.hist), plain.energy(&k, &h));
            all += if without_rolling_energy { e_plain } else { e };
            rolling += e - e_plain;
            let limit = k.ri * k.rj / (k.ri + k.rj) * kn * -k.gap;
            slip = slip.max(c.hist.effect.m.abs() / limit);
        }
        shares.push(rolling / all);
        all
    });
    let share = shares.iter().sum::<f64>() / shares.len() as f64;
    (drift, share, slip)
}

/// Rolling resistance's moment spring is part of the energy balance: the law's energy sums
/// the effect's (`Effect::energy`), and with it the total is conserved to the baseline's
/// bound while the springs hold a tenth of the stored energy or more.
#[test]
fn undamped_bonded_assembly_with_rolling_resistance_conserves_energy() {
    let (drift, share, slip) = rolling_energy_drift(100_000, false);
    eprintln!(
        "rolling ring, 100000 steps: drift {drift:.3e}, rolling share {share:.3} on average, moment <= {slip:.3} of its limit"
    );
    // The same bound as the baseline's f64 test above.
    assert!(drift < 1e-3, "relative energy drift {drift}");
    // And the run is the one described: the springs hold a real share, and stay elastic.
    assert!(
        share >= 0.10,
        "the rolling springs hold only {share} of the stored energy"
    );
    assert!(
        slip < 1.0,
        "a rolling moment reached its limit ({slip}): slip dissipates"
    );
}

/// The test above has teeth: the same ring with the rolling springs' energy left out of the
/// total (what the law summed before `Effect::energy`) misses the baseline's bound.
#[test]
fn leaving_the_rolling_springs_energy_out_breaks_the_bound() {
    let (drift, _, _) = rolling_energy_drift(100_000, true);
    eprintln!("rolling ring without the springs' energy: drift {drift:.3e}");
    assert!(drift > 1e-3, "relative energy drift {drift}");
}
