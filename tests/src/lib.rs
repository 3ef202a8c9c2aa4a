//! Shared builders for the cross-crate tests: small assemblies with known closed forms.

use dem_core::prelude::*;

/// Rock-like density used by the tests, kg/m^3.
pub const RHO: f64 = 2650.0;

/// The heap-backed world the tests use.
pub type TestWorld<R, L> = World<R, L, Heap>;

/// A linear contact with the given modulus and friction, `kratio` 1.5, no dashpot.
pub fn linear<R: Real>(emod: f64, fric: f64) -> LinearContact<R> {
    LinearContact {
        emod: R::of(emod),
        kratio: R::of(1.5),
        fric: R::of(fric),
    }
}

/// A parallel bond with the given strengths (Pa) and `pb_emod` (Pa).
pub fn bond<R: Real>(pb_emod: f64, pb_ten: f64, pb_coh: f64, pb_fa: f64) -> ParallelBond<R> {
    ParallelBond {
        pb_emod: R::of(pb_emod),
        pb_kratio: R::of(1.5),
        pb_rmul: R::ONE,
        pb_ten: R::of(pb_ten),
        pb_coh: R::of(pb_coh),
        pb_fa: R::of(pb_fa),
    }
}

/// A small deterministic generator (64-bit LCG) for test velocities and radii.
pub struct Lcg(pub u64);

impl Lcg {
    /// Uniform in [0, 1).
    pub fn uniform(&mut self) -> f64 {
        self.0 = self
            .0
            .wrapping_mul(6364136223846793005)
            .wrapping_add(1442695040888963407);
        (self.0 >> 11) as f64 / (1u64 << 53) as f64
    }
}

/// A bonded hexagonal cluster of `nx * ny` equal disks of radius `r`, spaced with a surface
/// gap of `gap` so that the linear contacts stay open and only bonds act. Each disk gets a
/// random velocity of order `v` and spin of order `v / r`; damping is off.
pub fn bonded_cluster<R: Real>(
    nx: usize,
    ny: usize,
    r: f64,
    gap: f64,
    v: f64,
    seed: u64,
) -> TestWorld<R, BondedParticleLaw<R>> {
    let law = BondedParticleLaw::new(linear::<R>(1e8, 0.0), bond::<R>(1e8, 1e12, 1e12, 30.0), ());
    let mut cfg = WorldConfig::new(R::of(1e-8), R::of(0.2 * r));
    cfg.damping = R::ZERO;
    let mut w = TestWorld::new(cfg, law, nx * ny, 4 * nx * ny).unwrap();
    let s = 2.0 * r + gap;
    let mut rng = Lcg(seed);
    for iy in 0..ny {
        for ix in 0..nx {
            let x = s * ix as f64 + if iy % 2 == 1 { 0.5 * s } else { 0.0 };
            let y = s * iy as f64 * 3f64.sqrt() / 2.0;
            let mut d = Disk::new(point::<R>(x, y), R::of(r), R::of(RHO));
            d.vel = point::<R>(v * (rng.uniform() - 0.5), v * (rng.uniform() - 0.5));
            d.spin = R::of(v / r * (rng.uniform() - 0.5));
            w.add_disk(d).unwrap();
        }
    }
    let made = w.install_bonds(R::of(1.5 * gap), 7).unwrap();
    assert!(
        made >= 2 * nx * ny - nx - ny,
        "a hex cluster has about 3 bonds per disk, made {made}"
    );
    let dt = w.critical_dt().unwrap().unwrap();
    w.config.dt = dt * R::of(0.1);
    w
}

/// A box of four walls around `nx * ny` disks on a square grid with random radii in
/// [0.6, 1.0] r (some pairs overlapping a little), top and bottom walls closing at `v` m/s.
pub fn boxed_grid<R: Real, L: ContactLaw<R>>(
    law: L,
    nx: usize,
    ny: usize,
    r: f64,
    v: f64,
    seed: u64,
) -> TestWorld<R, L> {
    let mut w = TestWorld::new(
        WorldConfig::new(R::of(1e-8), R::of(0.2 * r)),
        law,
        nx * ny,
        6 * nx * ny,
    )
    .unwrap();
    let s = 1.95 * r;
    let (width, height) = (s * nx as f64, s * ny as f64);
    let p = WallContactParams {
        kn: R::of(2e8),
        ks: R::of(2e8 / 1.5),
        fric: R::of(0.5),
    };
    let corners = [(0.0, 0.0), (width, 0.0), (width, height), (0.0, height)];
    for k in 0..4 {
        let (a, b) = (corners[k], corners[(k + 1) % 4]);
        let mut wall = Wall::new(point::<R>(a.0, a.1), point::<R>(b.0, b.1), p);
        wall.vel = match k {
            0 => point::<R>(0.0, v),
            2 => point::<R>(0.0, -v),
            _ => point::<R>(0.0, 0.0),
        };
        w.add_wall(wall).unwrap();
    }
    let mut rng = Lcg(seed);
    for iy in 0..ny {
        for ix in 0..nx {
            let rad = r * (0.6 + 0.4 * rng.uniform());
            let d = Disk::new(
                point::<R>(s * (ix as f64 + 0.5), s * (iy as f64 + 0.5)),
                R::of(rad),
                R::of(RHO),
            );
            w.add_disk(d).unwrap();
        }
    }
    let dt = w.critical_dt().unwrap().unwrap_or(R::of(1e-7));
    w.config.dt = dt * R::of(0.5);
    w
}
