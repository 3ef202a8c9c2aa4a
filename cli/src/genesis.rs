//! Specimen genesis after Potyondy & Cundall (2004), in f64 whatever the test's precision.
//!
//! 1. Disks with radii uniform in [Rmin, Rmax] (as many as the target porosity needs) at random
//!    positions in a vessel of frictionless walls, at half their final size.
//! 2. Rearrangement at zero friction: the radii grow to full size in stages and the assembly
//!    relaxes under local damping.
//! 3. A low isotropic stress `sigma0` is installed by scaling all radii together.
//! 4. Floater elimination: a disk with fewer than two contacts grows until it touches two
//!    neighbours, then the assembly relaxes; repeated until no floater is left.
//!
//! Bonds are installed by the test commands at load time (the bond parameters belong to the
//! material, not to the packing), at every pair whose gap is at most [`BOND_GAP`] x Rmin.

use crate::error::{CliError, Result};
use crate::model::BOND_GAP;
use crate::specimen::{Shape, Specimen};
use dem_core::measure;
use dem_core::prelude::*;
use rand::{Rng, SeedableRng};
use rand_chacha::ChaCha8Rng;

/// Genesis settings (SI).
#[derive(Debug, Clone, Copy)]
pub struct PackConfig {
    /// Vessel width, m.
    pub width: f64,
    /// Vessel height, m.
    pub height: f64,
    /// Minimum radius, m.
    pub rmin: f64,
    /// Rmax / Rmin.
    pub rratio: f64,
    /// Target porosity (void area fraction).
    pub porosity: f64,
    /// Random seed.
    pub seed: u64,
    /// Contact modulus, Pa (sets the overlaps that carry the installed stress).
    pub emod: f64,
    /// Isotropic stress installed, Pa.
    pub sigma0: f64,
    /// Threads for the force evaluation.
    pub threads: usize,
}

/// Grain density during genesis, kg/m^3. The rearrangement is frictionless and ends at rest,
/// so density and the tangential stiffness only shape the path, not the physics of the
/// result; fixing them makes a specimen independent of the material's `density` and `kratio`,
/// so one file serves every calibration of those parameters.
pub const GENESIS_DENSITY: f64 = 2650.0;
/// kn/ks during genesis (see [`GENESIS_DENSITY`]).
pub const GENESIS_KRATIO: f64 = 1.0;

/// Default installed isotropic stress (about 1 % of the weakest preset's UCS, as P&C advise).
pub const DEFAULT_SIGMA0: f64 = 0.05e6;

impl PackConfig {
    /// Checks every setting, naming the flag in errors.
    pub fn validate(&self) -> Result<()> {
        let pos = |name: &str, v: f64| {
            if v.is_finite() && v > 0.0 {
                Ok(())
            } else {
                Err(CliError::bad(name, v, "> 0"))
            }
        };
        pos("--width (mm)", self.width * 1e3)?;
        pos("--height (mm)", self.height * 1e3)?;
        pos("--rmin (mm)", self.rmin * 1e3)?;
        if !(self.rratio.is_finite() && self.rratio >= 1.0 && self.rratio <= 10.0) {
            return Err(CliError::bad("--rratio", self.rratio, "[1, 10]"));
        }
        if !(self.porosity > 0.1 && self.porosity < 0.5) {
            return Err(CliError::bad("--porosity", self.porosity, "(0.1, 0.5) for a dense 2D disk packing (porosity must lie in (0, 1); below 0.1 or above 0.5 a 2D packing cannot be made)"));
        }
        let rmax = self.rmin * self.rratio;
        if self.width < 10.0 * rmax || self.height < 10.0 * rmax {
            return Err(CliError::Input(format!(
                "specimen {} x {} mm is too small for Rmax = {} mm: each side must hold at least 5 of the largest disks",
                self.width * 1e3,
                self.height * 1e3,
                rmax * 1e3
            )));
        }
        let n = self.disk_count();
        if n > crate::specimen::MAX_DISKS {
            return Err(CliError::Input(format!(
                "this specimen would need {n} disks; at most {} are supported (raise --rmin)",
                crate::specimen::MAX_DISKS
            )));
        }
        Ok(())
    }

    /// Disks needed for the target porosity at the mean disk area.
    pub fn disk_count(&self) -> usize {
        let (a, b) = (self.rmin, self.rmin * self.rratio);
        let mean_r2 = (a * a + a * b + b * b) / 3.0;
        (self.width * self.height * (1.0 - self.porosity) / (std::f64::consts::PI * mean_r2))
            .round() as usize
    }
}

type PackWorld = World<f64, BondedParticleLaw<f64>, Heap>;

/// Runs `steps` steps, or fewer once kinetic energy is below `tol` of the elastic energy.
fn relax(w: &mut PackWorld, steps: usize, tol: f64) -> Result<()> {
    for s in 0..steps {
        w.step()?;
        if s % 200 == 199 {
            let e = measure::energy(w);
            if !e.total().is_finite() {
                return Err(CliError::Unstable(format!(
                    "genesis became unstable at step {}: non-finite energy (the time step is too large for emod)",
                    w.steps()
                )));
            }
            if e.kinetic <= tol * (e.contacts + e.walls).max(f64::MIN_POSITIVE) {
                break;
            }
        }
    }
    Ok(())
}

/// Sets every radius to `scale` times its final radius (masses stay those of the final radii).
fn scale_radii(w: &mut PackWorld, finals: &[f64], scale: f64) {
    for (d, r) in w.disks_mut().iter_mut().zip(finals) {
        d.radius = r * scale;
    }
}

/// Mean in-plane stress over the vessel, Pa.
fn mean_stress(w: &PackWorld, area: f64) -> f64 {
    let s = measure::stress(w, area, false);
    0.5 * (s[0] + s[1])
}

/// Sum of kn d^2 over touching disk pairs, N m.
fn pair_stiffness_sum(w: &PackWorld) -> f64 {
    let mut k = 0.0;
    for c in w.contacts() {
        if let Some(kin) = w.contact_kinematics(c) {
            if kin.gap < 0.0 {
                let (kn, _) = w.law.contact.stiffness(kin.ri, kin.rj);
                let d = kin.ri + kin.rj + kin.gap;
                k += kn * d * d;
            }
        }
    }
    k
}

/// Contacts of each disk: walls it touches and disks within `tol` of it (the gap at which a
/// bond will be installed, so a disk counted here is a disk that will be cemented in).
fn contact_counts(w: &PackWorld, tol: f64) -> Vec<u32> {
    let mut n = vec![0u32; w.disks().len()];
    for c in w.contacts() {
        if w.contact_kinematics(c).is_some_and(|k| k.gap <= tol) {
            n[c.i as usize] += 1;
            n[c.j as usize] += 1;
        }
    }
    for wc in w.wall_contacts() {
        if wc.force.x != 0.0 || wc.force.y != 0.0 {
            n[wc.i as usize] += 1;
        }
    }
    n
}

/// Packs a rectangular specimen. `progress` is told the stage name.
pub fn pack(cfg: &PackConfig, mut progress: impl FnMut(&str)) -> Result<Specimen> {
    cfg.validate()?;
    let n = cfg.disk_count();
    let (wd, ht) = (cfg.width, cfg.height);
    let rmax = cfg.rmin * cfg.rratio;
    let law = BondedParticleLaw::new(
        LinearContact {
            emod: cfg.emod,
            kratio: GENESIS_KRATIO,
            fric: 0.0,
        },
        ParallelBond {
            pb_emod: cfg.emod,
            pb_kratio: GENESIS_KRATIO,
            pb_rmul: 1.0,
            pb_ten: 1.0,
            pb_coh: 1.0,
            pb_fa: 0.0,
        },
        (),
    );
    let m_min = GENESIS_DENSITY * std::f64::consts::PI * cfg.rmin * cfg.rmin;
    // Six contacts of kn <= emod each bound the stiffness a disk can feel.
    let dt = 0.8 * (m_min / (6.0 * cfg.emod * (1.0 + 1.0 / GENESIS_KRATIO))).sqrt();
    let mut w = PackWorld::new(WorldConfig::new(dt, 0.5 * cfg.rmin), law, n, 6 * n)?;
    w.parallel = cfg.threads > 1;
    let walls = WallContactParams {
        kn: 2.0 * cfg.emod,
        ks: 2.0 * cfg.emod / GENESIS_KRATIO,
        fric: 0.0,
    };
    crate::lab::add_box_walls(&mut w, wd, ht, walls)?;
    let mut rng = ChaCha8Rng::seed_from_u64(cfg.seed);
    let mut placed = Specimen {
        shape: Shape::Rectangle {
            width: wd,
            height: ht,
        },
        seed: cfg.seed,
        rmin: cfg.rmin,
        rratio: cfg.rratio,
        porosity: cfg.porosity,
        emod: cfg.emod,
        disks: Vec::with_capacity(n),
    };
    for _ in 0..n {
        let r = cfg.rmin + (rmax - cfg.rmin) * rng.random::<f64>();
        let x = r + (wd - 2.0 * r) * rng.random::<f64>();
        let y = r + (ht - 2.0 * r) * rng.random::<f64>();
        placed.disks.push([x, y, r]);
    }
    placed.sort_spatially();
    let mut finals = Vec::with_capacity(n);
    for &[x, y, r] in &placed.disks {
        w.add_disk(Disk::new(point::<f64>(x, y), r, GENESIS_DENSITY))?;
        finals.push(r);
    }

    progress("rearranging at zero friction");
    let stages = 20;
    for s in 0..=stages {
        scale_radii(&mut w, &finals, 0.5 + 0.5 * s as f64 / stages as f64);
        relax(&mut w, 100, 0.0)?;
    }
    relax(&mut w, 2000, 1e-4)?;

    progress("installing the isotropic stress");
    let area = wd * ht;
    let mut scale = 1.0;
    for _ in 0..30 {
        let s = mean_stress(&w, area);
        if std::env::var_os("DEM_DEBUG").is_some() {
            eprintln!("  step {} mean stress {:.4e} scale {scale}", w.steps(), s);
        }
        if (s - cfg.sigma0).abs() <= 0.1 * cfg.sigma0 {
            break;
        }
        // Scaling every radius by (1 + e) changes each overlap by e (ri + rj) ~ e d, so the mean
        // stress changes by e sum(kn d^2) / (2 A) over the touching pairs: a Newton step.
        let stiffness = pair_stiffness_sum(&w) / (2.0 * area);
        if stiffness <= 0.0 {
            scale *= 1.001;
        } else {
            scale *= 1.0 + ((cfg.sigma0 - s) / stiffness).clamp(-0.01, 0.01);
        }
        scale_radii(&mut w, &finals, scale);
        relax(&mut w, 600, 1e-4)?;
    }
    for r in finals.iter_mut() {
        *r *= scale;
    }

    progress("eliminating floaters");
    for _ in 0..20 {
        let counts = contact_counts(&w, BOND_GAP * cfg.rmin);
        let floaters: Vec<usize> = (0..counts.len()).filter(|&i| counts[i] < 2).collect();
        if std::env::var_os("DEM_DEBUG").is_some() {
            eprintln!("  step {} floaters {}", w.steps(), floaters.len());
        }
        if floaters.is_empty() {
            break;
        }
        // Grow each floater just enough to reach its second-nearest neighbour.
        let mut gaps: Vec<Vec<f64>> = vec![Vec::new(); w.disks().len()];
        for c in w.contacts() {
            if let Some(k) = w.contact_kinematics(c) {
                gaps[c.i as usize].push(k.gap);
                gaps[c.j as usize].push(k.gap);
            }
        }
        let skin = w.config.skin;
        for &i in &floaters {
            let g = &mut gaps[i];
            g.sort_by(f64::total_cmp);
            let grow = match g.get(1) {
                // Just touching the second neighbour: within bonding distance without an
                // overlap whose release would load the bonds once they are installed.
                Some(&second) => second.max(0.0),
                None => 0.5 * skin,
            };
            finals[i] += grow.min(0.5 * finals[i]);
        }
        scale_radii(&mut w, &finals, 1.0);
        relax(&mut w, 400, 1e-4)?;
    }
    relax(&mut w, 1000, 1e-5)?;

    let solid: f64 = w
        .disks()
        .iter()
        .map(|d| std::f64::consts::PI * d.radius * d.radius)
        .sum();
    let disks = w
        .disks()
        .iter()
        .map(|d| {
            let (x, y) = d.position_f64();
            [x * 1e3, y * 1e3, d.radius * 1e3]
        })
        .collect();
    // The specimen keeps the file's units (mm, MPa), so writing and reading it is exact.
    Ok(Specimen {
        shape: Shape::Rectangle {
            width: wd * 1e3,
            height: ht * 1e3,
        },
        seed: cfg.seed,
        rmin: cfg.rmin * 1e3,
        rratio: cfg.rratio,
        porosity: 1.0 - solid / area,
        emod: cfg.emod / 1e6,
        disks,
    })
}
