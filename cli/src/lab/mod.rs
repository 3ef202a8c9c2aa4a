//! Lab test drivers: the machines that load a specimen (platens, servo walls, pressure
//! boundaries) and the measurements they record.

pub mod peak;
pub mod triaxial;
pub mod twhc;

use crate::error::{CliError, Result};
use crate::model::{Model, BOND_GAP};
use crate::specimen::Specimen;
use dem_core::law::effects::{dispatch, EffectValues, WithLaw};
use dem_core::measure;
use dem_core::prelude::*;
use serde::{Deserialize, Serialize};

/// The world every lab test runs: the bonded-particle law with effect `E` (by default none)
/// over heap storage. A driver becomes effect-generic by taking `E: EffectSet<R>` where it
/// builds or holds a world and letting [`dem_core::law::effects::dispatch`] pick `E` once.
pub type LabWorld<R, E = ()> = World<R, BondedParticleLaw<R, E>, Heap>;

/// Verlet skin as a fraction of Rmin: pairs within it are tracked. Quasi-static tests move
/// disks little, so a thin skin costs few rebuilds and saves checking far pairs every step.
pub const SKIN: f64 = 0.15;

/// Contacts reserved per disk: bonds (about 2 per disk), pairs within the skin, and margin.
pub const CONTACTS_PER_DISK: usize = 6;

/// Bytes a lab world of `n` disks takes in precision `R` with effect `E`: every per-disk and
/// per-contact array the kernel allocates at construction (it never grows them).
pub fn world_bytes<R: Real, E: Effect<R>>(n: usize) -> u64 {
    use dem_core::contacts::{Contact, WallContact};
    use std::mem::size_of;
    // Disk, reference position, wall load (force and torque), the starts of its contacts as
    // `j` and as `i`, 3 grid arrays.
    let per_disk =
        size_of::<Disk<R>>() + 2 * size_of::<V2<R>>() + size_of::<R>() + 5 * size_of::<u32>();
    // Contacts and their spare list, the law's pair constants, interactions, adjacency, wall
    // contacts and their spare.
    let per_contact = 2 * size_of::<Contact<R, BondedHistory<R, E::State>>>()
        + size_of::<dem_core::law::bonded::BondedPair<R>>()
        + size_of::<Interaction<R>>()
        + size_of::<u32>()
        + 2 * size_of::<WallContact<R>>();
    (n as u64) * (per_disk as u64 + (CONTACTS_PER_DISK * per_contact) as u64)
}

/// Memory the system can give now, bytes (`MemAvailable` of /proc/meminfo), if known.
pub fn available_memory() -> Option<u64> {
    let text = std::fs::read_to_string("/proc/meminfo").ok()?;
    let line = text.lines().find(|l| l.starts_with("MemAvailable:"))?;
    let kib: u64 = line.split_whitespace().nth(1)?.parse().ok()?;
    Some(kib * 1024)
}

/// Refuses, up front, a world of `n` disks that needs more than `available` bytes (a run
/// that swaps or is killed by the OOM killer after minutes of genesis helps nobody).
pub fn check_memory(n: usize, needed: u64, available: Option<u64>) -> Result<()> {
    if n > crate::specimen::MAX_DISKS {
        return Err(CliError::Input(format!(
            "a specimen of {n} disks exceeds the capacity of {} disks",
            crate::specimen::MAX_DISKS
        )));
    }
    if let Some(avail) = available {
        if needed > avail {
            let gib = |b: u64| b as f64 / (1u64 << 30) as f64;
            return Err(CliError::Input(format!(
                "a specimen of {n} disks needs about {:.2} GiB of memory for its world; {:.2} GiB are available (coarsen it with a larger --rmin)",
                gib(needed),
                gib(avail)
            )));
        }
    }
    Ok(())
}

/// Loads the specimen's disks into a world with the model's law, installs bonds, and sets the
/// time step from the bonded stiffness. Walls are the driver's business. The law's effect is
/// `E` with the model's effect values.
pub fn build_world<R: Real, E: EffectSet<R>>(
    spec: &Specimen,
    model: &Model,
    threads: usize,
    seed: u64,
) -> Result<LabWorld<R, E>> {
    let mut sorted = spec.clone();
    sorted.sort_spatially();
    let spec = &sorted;
    let n = spec.disks.len();
    if n == 0 {
        return Err(CliError::Input("the specimen holds no disks".into()));
    }
    check_memory(n, world_bytes::<R, E>(n), available_memory())?;
    let mut cfg = WorldConfig::new(R::of(1e-9), R::of(SKIN * spec.rmin_si()));
    cfg.damping = R::of(model.damping);
    let mut w = LabWorld::<R, E>::new(cfg, model.law::<R, E>(), n, CONTACTS_PER_DISK * n)?;
    w.parallel = threads > 1;
    for i in 0..n {
        let d = spec.disk_si(i);
        w.add_disk(Disk::new(
            point::<R>(d[0], d[1]),
            R::of(d[2]),
            R::of(model.density),
        ))?;
    }
    w.install_bonds(R::of(BOND_GAP * spec.rmin_si()), seed)?;
    Ok(w)
}

/// Floating-point precision of a run. Saved (checkpoints, summaries) by its name, `f32` or
/// `f64`: the bytes the string it replaced wrote.
#[derive(Debug, Clone, Copy, PartialEq, Eq, clap::ValueEnum, Serialize, Deserialize)]
#[serde(into = "&'static str", try_from = "String")]
pub enum Precision {
    /// Single precision (compensated positions keep quasi-static motion).
    F32,
    /// Double precision.
    F64,
}

impl Precision {
    /// Name used in outputs.
    pub fn name(self) -> &'static str {
        match self {
            Precision::F32 => "f32",
            Precision::F64 => "f64",
        }
    }
}

impl From<Precision> for &'static str {
    fn from(p: Precision) -> Self {
        p.name()
    }
}

impl TryFrom<String> for Precision {
    type Error = String;
    fn try_from(s: String) -> std::result::Result<Self, String> {
        match s.as_str() {
            "f32" => Ok(Precision::F32),
            "f64" => Ok(Precision::F64),
            _ => Err(format!("precision {s:?}, expected f32 or f64")),
        }
    }
}

impl std::fmt::Display for Precision {
    fn fmt(&self, f: &mut std::fmt::Formatter<'_>) -> std::fmt::Result {
        f.write_str(self.name())
    }
}

/// [`Precision`] saved as the flag "is it f32" (the bytes of the `precision_f32: bool` it
/// replaced in calibrate's and diagnose's checkpoints), for `#[serde(with)]`.
pub mod f32_flag {
    use super::Precision;

    /// Writes `true` for f32.
    pub fn serialize<S: serde::Serializer>(p: &Precision, s: S) -> Result<S::Ok, S::Error> {
        s.serialize_bool(*p == Precision::F32)
    }

    /// Reads it back.
    pub fn deserialize<'de, D: serde::Deserializer<'de>>(d: D) -> Result<Precision, D::Error> {
        let f32: bool = serde::Deserialize::deserialize(d)?;
        Ok(if f32 { Precision::F32 } else { Precision::F64 })
    }
}

/// Runs `v` in `precision` with the law's effect type for `effects`: both chosen here, once
/// per run, so the step loop inside is monomorphised.
pub fn with_law<O, V>(precision: Precision, effects: &EffectValues, v: V) -> O
where
    V: WithLaw<f32, Out = O> + WithLaw<f64, Out = O>,
{
    match precision {
        Precision::F32 => dispatch::<f32, _>(effects, v),
        Precision::F64 => dispatch::<f64, _>(effects, v),
    }
}

/// Adds the four walls of a `width x height` box (m) with its lower-left corner at the origin:
/// bottom, right, top, left, in that order, each reaching past the corners so that a corner
/// disk touches both of its walls, ordered so that every front side faces into the box.
pub fn add_box_walls<R: Real, L: ContactLaw<R>>(
    w: &mut World<R, L, Heap>,
    width: f64,
    height: f64,
    params: WallContactParams<R>,
) -> Result<()> {
    let (wd, ht) = (width, height);
    for (a, b) in [
        ((-wd, 0.0), (2.0 * wd, 0.0)),
        ((wd, -ht), (wd, 2.0 * ht)),
        ((2.0 * wd, ht), (-wd, ht)),
        ((0.0, 2.0 * ht), (0.0, -ht)),
    ] {
        w.add_wall(Wall::new(
            point::<R>(a.0, a.1),
            point::<R>(b.0, b.1),
            params,
        ))?;
    }
    Ok(())
}

/// Sets the time step to PFC's safety factor times the critical one of the current contacts,
/// with new contacts allowed for by counting every disk as having at least four.
pub fn set_time_step<R: Real, E: Effect<R>>(w: &mut LabWorld<R, E>, model: &Model) -> Result<()> {
    set_time_step_with(w, model, dem_core::integrate::DEFAULT_SAFETY)
}

/// [`set_time_step`] with the safety factor `safety` (the fraction of the critical step).
pub fn set_time_step_with<R: Real, E: Effect<R>>(
    w: &mut LabWorld<R, E>,
    model: &Model,
    safety: f64,
) -> Result<()> {
    let crit = w.critical_dt()?;
    // A disk that gains contacts while loading stiffens; bound it by 4 bonded contacts.
    let rmin = w
        .disks()
        .iter()
        .fold(f64::MAX, |m, d| m.min(d.radius.f64()));
    let m_min = model.density * std::f64::consts::PI * rmin * rmin;
    let k4 = 4.0
        * 1e6
        * (model.emod * (1.0 + 1.0 / model.kratio)
            + model.pb_emod * model.pb_rmul * (1.0 + 1.0 / model.pb_kratio));
    let bound = (m_min / k4).sqrt();
    let crit = crit.map_or(bound, |c| c.f64().min(bound));
    w.config.dt = R::of(safety * crit);
    Ok(())
}

/// Steps between two stability checks (also made before every curve point). A diverging
/// explicit integration grows by a factor per step, so a few hundred steps separate its first
/// visible growth from overflow; a check costs about a third of a step.
pub const CHECK_EVERY: u64 = 256;
/// Energy held by the assembly may exceed the energy put in (initial plus the work of the
/// walls and applied loads) by this factor before the run counts as blown up. Physically it
/// never exceeds it (damping, friction and breaking bonds only dissipate); the margin covers
/// the first-order bookkeeping of the work.
pub const ENERGY_BLOWUP: f64 = 2.0;

/// What a stability check saw, sorted by the cause it points to.
#[derive(Debug, Clone, PartialEq)]
pub enum Symptom {
    /// A disk passed through a wall: the walls are too soft for the stress on them (or the
    /// integration diverged, which a too-large time step also shows as non-finite values).
    Escape(String),
    /// Non-finite values, energy from nowhere, or a time step beyond the stability limit.
    Divergence(String),
}

impl Symptom {
    /// What was seen, in words.
    pub fn what(&self) -> &str {
        match self {
            Symptom::Escape(w) | Symptom::Divergence(w) => w,
        }
    }
}

/// The stability check every lab driver runs: finite state, every disk in front of every
/// wall (a disk behind one has passed through it; `wall_names` names them), no more energy
/// held than `energy0 + work` put in (J), and a time step `dt` (s) within the stability limit
/// of the current contacts. `None` when the state is sound, else what is wrong.
pub fn instability<R: Real, E: Effect<R>>(
    w: &mut LabWorld<R, E>,
    dt: f64,
    energy0: f64,
    work: f64,
    wall_names: &[&str],
) -> Option<Symptom> {
    for (i, d) in w.disks().iter().enumerate() {
        let (x, y) = d.position_f64();
        let v = (d.vel.x().f64(), d.vel.y().f64());
        if !(x.is_finite() && y.is_finite() && v.0.is_finite() && v.1.is_finite()) {
            return Some(Symptom::Divergence(format!(
                "disk {i} has a non-finite position or velocity"
            )));
        }
        for (k, wall) in w.walls().iter().enumerate() {
            let (_, side) = wall.offset(d.pos, d.pos_lo);
            if side.f64() < -d.radius.f64() {
                let name = wall_names.get(k).copied().unwrap_or("wall");
                return Some(Symptom::Escape(format!(
                    "disk {i} escaped the specimen: it passed through the {name}"
                )));
            }
        }
    }
    let e = measure::energy(w);
    let budget = energy0 + work.max(0.0);
    if !e.total().is_finite() || e.total() > ENERGY_BLOWUP * budget + 1e-9 {
        return Some(Symptom::Divergence(format!(
            "energy blow-up: the assembly holds {:.3e} J ({:.3e} J kinetic) but only {budget:.3e} J was put in",
            e.total(),
            e.kinetic
        )));
    }
    // Central differences are stable for dt < 2 sqrt(m/k) on the stiffest disk: beyond it
    // a run can also vibrate without overflowing, breaking bonds that a quasi-static test
    // would keep, so the limit is checked, on the contacts as they are now.
    if let Ok(Some(crit)) = w.critical_dt() {
        let limit = 2.0 * crit.f64();
        if dt > limit {
            return Some(Symptom::Divergence(format!(
                "the time step exceeds the stability limit 2 sqrt(m/k) = {limit:.3e} s of the stiffest disk's current contacts"
            )));
        }
    }
    None
}

/// The message of an unstable run: the step and phase, what was seen, the likely cause and
/// the fix (`rate_flag` names the loading-rate flag of the test), and where the valid outputs
/// end (`ends`).
pub fn unstable_message(
    step: u64,
    phase: &str,
    seen: &Symptom,
    dt: f64,
    dt_safety: f64,
    rate_flag: &str,
    ends: &str,
) -> String {
    let s = dt_safety;
    let what = seen.what();
    let (cause, fix) = if s > 1.0 {
        (
            format!(
                "the time step ({dt:.3e} s) is {s} x the critical one (--dt-safety {s} > 1), where explicit integration diverges"
            ),
            format!(
                "run with --dt-safety {} (the default) or lower",
                dem_core::integrate::DEFAULT_SAFETY
            ),
        )
    } else if let Symptom::Escape(_) = seen {
        // A wall contact's stiffness is 2 t emod (PFC's ball-wall kn = A emod / r with A = 2 r t),
        // so a disk under stress sigma presses into the wall by about r sigma / emod and slips
        // through once that nears its radius, with no divergence at all.
        (
            "walls too soft for the stress they carry: a disk presses into a wall by about its radius x stress / emod and passes through once that nears the radius (emod far below the calibrated presets' 1000 MPa, or a confining stress or pressure near emod), or a loading rate far too high".to_string(),
            format!("raise emod (--set/--model), lower the confining stress or pressure, or lower {rate_flag}"),
        )
    } else {
        (
            format!(
                "a time step ({dt:.3e} s) too large for the stiffness, e.g. stiffness or density settings far from the calibrated ones, or a loading rate far too high"
            ),
            format!(
                "lower --dt-safety (now {s}; try {}), lower {rate_flag}, or check the --set/--model values",
                s / 2.0
            ),
        )
    };
    format!(
        "the run became unstable at step {step} ({phase}): {what}. Likely cause: {cause}. Fix: {fix}. {ends}"
    )
}

#[cfg(test)]
mod tests {
    use super::*;

    /// Checkpoints of format 9 saved the precision as the string `f32`/`f64` (triaxial,
    /// uniaxial, twhc, sweep) or as the bool `precision_f32` (calibrate, diagnose): the typed
    /// precision writes the same bytes, so those checkpoints still resume.
    #[test]
    fn the_precision_is_saved_with_the_bytes_of_what_it_replaced() {
        #[derive(Serialize, Deserialize, PartialEq, Debug)]
        struct Flagged(#[serde(with = "f32_flag")] Precision);
        for (p, name) in [(Precision::F32, "f32"), (Precision::F64, "f64")] {
            let bytes = postcard::to_allocvec(&p).unwrap();
            assert_eq!(bytes, postcard::to_allocvec(name).unwrap());
            assert_eq!(postcard::from_bytes::<Precision>(&bytes).unwrap(), p);
            assert_eq!(serde_json::to_string(&p).unwrap(), format!("\"{name}\""));
            let flag = postcard::to_allocvec(&Flagged(p)).unwrap();
            assert_eq!(flag, postcard::to_allocvec(&(p == Precision::F32)).unwrap());
            assert_eq!(postcard::from_bytes::<Flagged>(&flag).unwrap(), Flagged(p));
        }
        // Anything else is refused, not read as f64.
        let other = postcard::to_allocvec("f16").unwrap();
        assert!(postcard::from_bytes::<Precision>(&other).is_err());
    }
}
