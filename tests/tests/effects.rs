//! The contact-law effects against their closed forms, and the baseline kept bit for bit when
//! an effect is off (core/src/law/effects; each module's `//!` states the physics tested).
//!
//! Most tests drive the law directly with prescribed kinematics (a quasi-static pull, a
//! prescribed rotation), which is how the closed forms are stated; the bit-identity tests and
//! the partial-bonding count run whole worlds.

use dem_core::law::effects::dilation::ShearDilation;
use dem_core::law::effects::partial_bonding::PartialBonding;
use dem_core::law::effects::rate_strength::RateStrength;
use dem_core::law::effects::rolling::RollingResistance;
use dem_core::law::effects::softening::BondSoftening;
use dem_core::law::effects::strength_scatter::StrengthScatter;
use dem_core::law::effects::{
    dispatch, for_each, Combined, EffectSet, EffectValues, ForEach, WithLaw, EFFECTS,
};
use dem_core::prelude::*;
use dem_core::world::pair_uniform;
use dem_tests::*;

/// Radius of the test disks, m.
const R: f64 = 1e-3;
/// Moduli of contact and bond, Pa: `kn = emod` for equal disks at unit thickness.
const EMOD: f64 = 1e8;
/// Bond tensile strength and cohesion, Pa.
const TEN: f64 = 1e6;

fn law<E: Effect<f64>>(effect: E, coh: f64) -> BondedParticleLaw<f64, E> {
    BondedParticleLaw::new(
        linear::<f64>(EMOD, 0.5),
        bond::<f64>(EMOD, TEN, coh, 30.0),
        effect,
    )
}

/// Equal disks along x: `gap` (m), normal and shear relative velocities, relative spin.
fn kin(gap: f64, vn: f64, vs: f64, dspin: f64) -> Kinematics<f64> {
    Kinematics {
        n: point::<f64>(1.0, 0.0),
        gap,
        ri: R,
        rj: R,
        vn,
        vs,
        dspin,
        m_eff: 0.0,
    }
}

/// Bond area at unit thickness (pb_rmul 1), m^2.
const AREA: f64 = 2.0 * R;

/// Pulls a freshly bonded pair apart at `v` m/s in steps of `dd` m until the bond breaks;
/// returns (displacement, tensile bond force) at every step, and the break displacement.
fn pull<E: Effect<f64>>(
    law: &BondedParticleLaw<f64, E>,
    v: f64,
    dd: f64,
) -> (Vec<(f64, f64)>, f64) {
    let mut h = BondedHistory::<f64, E::State>::default();
    assert!(law.install_bond(&kin(0.0, 0.0, 0.0, 0.0), &mut h, 0.5));
    let dt = dd / v;
    let mut curve = vec![(0.0, 0.0)];
    for k in 1..10_000_000 {
        let d = k as f64 * dd;
        law.interact(&kin(d, v, 0.0, 0.0), &mut h, dt);
        if h.bond.status != BondStatus::Intact {
            assert_eq!(h.bond.status, BondStatus::BrokenTension);
            curve.push((d, 0.0));
            return (curve, d);
        }
        curve.push((d, -h.bond.fn_));
    }
    panic!("the bond never broke");
}

fn area(curve: &[(f64, f64)]) -> f64 {
    curve
        .windows(2)
        .map(|w| 0.5 * (w[0].1 + w[1].1) * (w[1].0 - w[0].0))
        .sum()
}

#[test]
fn softening_follows_the_triangle_and_dissipates_its_area() {
    let f_peak = TEN * AREA;
    // Bond normal stiffness kn A = pb_emod / (2 R) * A.
    let d_peak = f_peak / (EMOD / (2.0 * R) * AREA);
    for s in [0.0, 1.0, 3.0] {
        let l = law(BondSoftening { s }, 1e9);
        let (curve, broke) = pull(&l, 1e-3, d_peak / 4000.0);
        let peak = curve.iter().map(|p| p.1).fold(0.0, f64::max);
        assert!(
            (peak / f_peak - 1.0).abs() < 1e-3,
            "s {s}: peak {peak} vs {f_peak}"
        );
        let end = (1.0 + s) * d_peak;
        assert!(
            (broke / end - 1.0).abs() < 1e-3,
            "s {s}: broke at {broke} vs {end}"
        );
        let w = area(&curve);
        let expected = 0.5 * f_peak * d_peak * (1.0 + s);
        assert!(
            (w / expected - 1.0).abs() < 2e-3,
            "s {s}: work {w} vs {expected}"
        );
        // On the softening branch the force is the straight line from the peak to the end.
        for &(d, f) in curve
            .iter()
            .filter(|p| p.0 > 1.01 * d_peak && p.0 < 0.99 * end)
        {
            let line = f_peak * (end - d) / (end - d_peak);
            assert!(
                (f - line).abs() < 1e-3 * f_peak,
                "s {s}: F({d}) = {f}, line {line}"
            );
        }
    }
}

#[test]
fn a_softened_bond_unloads_elastically_with_its_damaged_stiffness() {
    let s = 2.0;
    let l = law(BondSoftening { s }, 1e9);
    let f_peak = TEN * AREA;
    let d_peak = f_peak / (EMOD / (2.0 * R) * AREA);
    let mut h = BondedHistory::<f64, _>::default();
    assert!(l.install_bond(&kin(0.0, 0.0, 0.0, 0.0), &mut h, 0.5));
    let (n, dd) = (8000, d_peak / 4000.0);
    let dt = 1.0;
    // Out to the middle of the softening branch (d = 2 d_peak) ...
    for k in 1..=n {
        l.interact(&kin(k as f64 * dd, dd, 0.0, 0.0), &mut h, dt);
    }
    let (d_rev, f_rev) = (n as f64 * dd, -h.bond.fn_);
    let line = f_peak * ((1.0 + s) * d_peak - d_rev) / (s * d_peak);
    assert!((f_rev / line - 1.0).abs() < 1e-3, "{f_rev} vs {line}");
    // ... then back towards the origin: the secant through the origin, F = f_rev d / d_rev.
    for k in 1..n {
        let d = d_rev - k as f64 * dd;
        l.interact(&kin(d, -dd, 0.0, 0.0), &mut h, dt);
        let f = -h.bond.fn_;
        assert!(
            (f - f_rev * d / d_rev).abs() < 1e-9 * f_peak,
            "unloading: F({d}) = {f}"
        );
    }
    assert_eq!(h.bond.status, BondStatus::Intact);
}

#[test]
fn rolling_moment_is_limited_and_its_loop_has_the_elastic_plastic_area() {
    let mu_r = 0.2;
    let l = law(RollingResistance { mu_r }, 1e9);
    let overlap = 1e-6;
    let (kn, ks) = (EMOD, EMOD / 1.5);
    let fn_ = kn * overlap;
    let rb = R / 2.0;
    let (kr, m_lim) = (ks * rb * rb, mu_r * rb * fn_);
    let theta_y = m_lim / kr;
    let mut h = BondedHistory::<f64, _>::default();
    let (dt, dtheta) = (1.0, theta_y / 1000.0);
    let mut theta = 0.0;
    let mut step = |dir: f64, theta: &mut f64| {
        let out = l.interact(&kin(-overlap, 0.0, 0.0, dir * dtheta), &mut h, dt);
        *theta += dir * dtheta;
        assert_eq!(out.torque_i, -out.torque_j, "the moment acts on both disks");
        out.torque_i
    };
    // Elastic at first, with slope kr, then at the limit.
    for k in 1..=3000 {
        let m = step(1.0, &mut theta);
        let elastic = kr * k as f64 * dtheta;
        let expected = elastic.min(m_lim);
        assert!(
            (m - expected).abs() < 1e-9 * m_lim,
            "M({theta}) = {m} vs {expected}"
        );
    }
    // A full cycle between -theta_a and +theta_a (theta_a = 3 theta_y): area 4 M (theta_a - theta_y).
    let mut loop_area = 0.0;
    let mut m_prev = step(-1.0, &mut theta);
    for dir in [-1.0, 1.0] {
        for _ in 0..(if dir < 0.0 { 5999 } else { 6000 }) {
            let m = step(dir, &mut theta);
            loop_area += 0.5 * (m + m_prev) * dir * dtheta;
            m_prev = m;
        }
    }
    let expected = 4.0 * m_lim * (3.0 * theta_y - theta_y);
    assert!(
        (loop_area / expected - 1.0).abs() < 2e-3,
        "loop {loop_area} vs {expected}"
    );
    // Parting the surfaces forgets the moment.
    l.interact(&kin(1e-6, 0.0, 0.0, 0.0), &mut h, dt);
    let out = l.interact(&kin(-overlap, 0.0, 0.0, 0.0), &mut h, dt);
    assert_eq!(out.torque_i, 0.0);
}

#[test]
fn dilation_adds_kn_tan_psi_times_the_shear_displacement_at_cohesive_contacts() {
    let tan_psi = 0.3;
    let l = law(ShearDilation { tan_psi }, 1e9);
    let overlap = 2e-7;
    let kn = EMOD;
    let (vs, dt) = (1e-3, 1e-5); // 10 nm of shear per step
    for status in [BondStatus::BrokenShear, BondStatus::BrokenTension] {
        let mut h = BondedHistory::<f64, _>::default();
        h.bond.status = status;
        for k in 1..=200 {
            let out = l.interact(&kin(-overlap, 0.0, vs, 0.0), &mut h, dt);
            let shear = k as f64 * vs * dt;
            let expected = kn * (overlap + tan_psi * shear);
            let normal = -out.force.x();
            assert!(
                (normal / expected - 1.0).abs() < 1e-9,
                "{normal} vs {expected}"
            );
        }
        // The dilated asperities still touch across a gap below tan(psi) S ...
        let s = 200.0 * vs * dt;
        let out = l.interact(&kin(0.5 * tan_psi * s, 0.0, 0.0, 0.0), &mut h, dt);
        let expected = kn * 0.5 * tan_psi * s;
        assert!((-out.force.x() / expected - 1.0).abs() < 1e-9);
        // ... and let go beyond it, forgetting S.
        let out = l.interact(&kin(2.0 * tan_psi * s, 0.0, 0.0, 0.0), &mut h, dt);
        assert_eq!(out.force.x(), 0.0);
        let out = l.interact(&kin(-overlap, 0.0, 0.0, 0.0), &mut h, dt);
        assert!((-out.force.x() / (kn * overlap) - 1.0).abs() < 1e-12);
    }
    // A contact that never carried cement does not dilate.
    let mut h = BondedHistory::<f64, _>::default();
    for _ in 0..100 {
        let out = l.interact(&kin(-overlap, 0.0, vs, 0.0), &mut h, dt);
        assert!((-out.force.x() / (kn * overlap) - 1.0).abs() < 1e-12);
    }
}

/// A hexagonal grid of `n x n` equal disks with surface gaps of 1 % of the radius, walls off.
fn hex_world<E: Effect<f64>>(effect: E, n: usize) -> TestWorld<f64, BondedParticleLaw<f64, E>> {
    let mut w = TestWorld::new(
        WorldConfig::new(1e-8, 0.2 * R),
        law(effect, 1e6),
        n * n,
        4 * n * n,
    )
    .unwrap();
    let s = 2.01 * R;
    for iy in 0..n {
        for ix in 0..n {
            let x = s * ix as f64 + if iy % 2 == 1 { 0.5 * s } else { 0.0 };
            let y = s * iy as f64 * 3f64.sqrt() / 2.0;
            w.add_disk(Disk::new(point::<f64>(x, y), R, RHO)).unwrap();
        }
    }
    w
}

#[test]
fn partial_bonding_leaves_a_binomial_fraction_unbonded() {
    let candidates = hex_world((), 50).install_bonds(0.02 * R, 11).unwrap();
    assert!(candidates > 7000, "{candidates} candidate contacts");
    for f in [0.1, 0.3, 0.7] {
        let made = hex_world(PartialBonding { fraction: f }, 50)
            .install_bonds(0.02 * R, 11)
            .unwrap();
        let n = candidates as f64;
        let (mean, sd) = ((1.0 - f) * n, (n * f * (1.0 - f)).sqrt());
        assert!(
            (made as f64 - mean).abs() < 3.0 * sd,
            "f {f}: {made} bonds of {candidates}, expected {mean} +- {sd}"
        );
    }
    let all = hex_world(PartialBonding { fraction: 0.0 }, 50)
        .install_bonds(0.02 * R, 11)
        .unwrap();
    assert_eq!(all, candidates, "fraction 0 bonds every candidate");
}

#[test]
fn strength_scatter_keeps_the_mean_and_has_the_coefficient_of_variation() {
    let n = 40_000;
    for cv in [0.1, 0.3, 0.6] {
        let l = law(StrengthScatter { cv }, 2.0 * TEN);
        let mut f = Vec::with_capacity(n);
        for i in 0..n as u32 {
            let mut h = BondedHistory::<f64, ()>::default();
            assert!(l.install_bond(&kin(0.0, 0.0, 0.0, 0.0), &mut h, pair_uniform(5, i, i + 1)));
            let x = h.bond.ten / TEN;
            assert!(x > 0.0, "a strength is never negative");
            assert_eq!(
                h.bond.coh / (2.0 * TEN),
                x,
                "one factor scales both strengths"
            );
            f.push(x);
        }
        let mean = f.iter().sum::<f64>() / n as f64;
        let sd = (f.iter().map(|x| (x - mean).powi(2)).sum::<f64>() / (n - 1) as f64).sqrt();
        // Sampling errors of a lognormal sample of mean 1 and this CV.
        let s2 = (1.0 + cv * cv).ln();
        let kurt_excess = (4.0 * s2).exp() + 2.0 * (3.0 * s2).exp() + 3.0 * (2.0 * s2).exp() - 6.0;
        let se_mean = cv / (n as f64).sqrt();
        let se_sd = cv * ((2.0 + kurt_excess) / n as f64).sqrt() / 2.0;
        assert!((mean - 1.0).abs() < 4.0 * se_mean, "cv {cv}: mean {mean}");
        assert!(
            (sd / mean - cv).abs() < 4.0 * se_sd,
            "cv {cv}: sample CV {}",
            sd / mean
        );
    }
}

#[test]
fn rate_strength_raises_the_strength_by_c_ln_rate_above_the_reference_rate() {
    let c = 0.1;
    let l = law(RateStrength { c }, 1e9);
    let f_peak = TEN * AREA;
    let d_peak = f_peak / (EMOD / (2.0 * R) * AREA);
    // Bond strain rate = vn / (2 R).
    // 0.02 /s is the law's reference rate (docs/effects.md): below it the model's strength.
    for rate in [0.005, 0.02, 0.5, 10.0, 300.0] {
        let (curve, _) = pull(&l, rate * 2.0 * R, d_peak / 5000.0);
        let peak = curve.iter().map(|p| p.1).fold(0.0, f64::max);
        let expected = f_peak * (1.0 + c * f64::ln(f64::max(rate / 0.02, 1.0)));
        assert!(
            (peak / expected - 1.0).abs() < 1e-3,
            "rate {rate}: {peak} vs {expected}"
        );
    }
}

/// Steps a compressed, bonded box of disks and returns every disk's state bits.
fn run_box<E: Effect<f64>>(effect: E) -> (Vec<[u64; 5]>, usize) {
    let l = BondedParticleLaw::new(
        linear::<f64>(EMOD, 0.5),
        bond::<f64>(EMOD, 2e5, 2e5, 30.0),
        effect,
    );
    let mut w = boxed_grid::<f64, _>(l, 10, 10, R, 0.5, 3);
    w.install_bonds(0.3 * R, 9).unwrap();
    for _ in 0..6000 {
        w.step().unwrap();
    }
    let broken = w
        .contacts()
        .iter()
        .filter(|c| {
            matches!(
                c.hist.bond.status,
                BondStatus::BrokenTension | BondStatus::BrokenShear
            )
        })
        .count();
    let bits = w
        .disks()
        .iter()
        .map(|d| {
            let (x, y) = d.position_f64();
            [
                x.to_bits(),
                y.to_bits(),
                d.vel.x.to_bits(),
                d.vel.y.to_bits(),
                d.spin.to_bits(),
            ]
        })
        .collect();
    (bits, broken)
}

#[test]
fn every_effect_at_zero_and_combined_at_zeros_give_the_baseline_bit_for_bit() {
    struct AtZero {
        base: Vec<[u64; 5]>,
        seen: usize,
    }
    impl ForEach<f64> for AtZero {
        fn visit<E: EffectSet<f64>>(&mut self, name: &'static str) {
            let e = E::from_values(&EffectValues::default());
            assert_eq!(run_box(e).0, self.base, "{name} at 0");
            self.seen += 1;
        }
    }
    let (base, broken) = run_box(());
    assert!(
        broken > 0,
        "the test must break bonds to test the failure path"
    );
    let zeros = EffectValues::default();
    assert_eq!(
        run_box(Combined::<f64>::from_values(&zeros)).0,
        base,
        "combined"
    );
    let mut v = AtZero { base, seen: 0 };
    for_each::<f64, _>(&mut v);
    assert_eq!(v.seen, EFFECTS.len());
}

#[test]
fn combined_with_one_effect_on_is_that_effect_and_effects_change_the_run() {
    struct One {
        base: Vec<[u64; 5]>,
    }
    impl ForEach<f64> for One {
        fn visit<E: EffectSet<f64>>(&mut self, name: &'static str) {
            let mut v = EffectValues::default();
            let d = EFFECTS.iter().find(|d| d.name == name).unwrap();
            v.set(name, 0.5 * d.info.max.min(1.0)).unwrap();
            let alone = run_box(E::from_values(&v)).0;
            assert_eq!(run_box(Combined::<f64>::from_values(&v)).0, alone, "{name}");
            assert_ne!(
                alone,
                self.base,
                "{name} at {:?} changed nothing",
                v.get(name)
            );
        }
    }
    for_each::<f64, _>(&mut One {
        base: run_box(()).0,
    });
}

#[test]
fn dispatch_picks_the_baseline_the_single_effect_or_the_combination() {
    struct Name;
    impl WithLaw<f64> for Name {
        type Out = &'static str;
        fn run<E: EffectSet<f64>>(self) -> &'static str {
            core::any::type_name::<E>()
        }
    }
    let mut v = EffectValues::default();
    assert_eq!(dispatch(&v, Name), "()");
    v.parse("rolling=0.1").unwrap();
    assert!(dispatch(&v, Name).ends_with("RollingResistance<f64>"));
    v.parse("softening=2").unwrap();
    assert!(dispatch(&v, Name).ends_with("Combined<f64>"));
    v.parse("rolling=0").unwrap();
    assert!(dispatch(&v, Name).ends_with("BondSoftening<f64>"));
}
