//! The biaxial ("triaxial" in 2D) and uniaxial compression test.
//!
//! Four rigid walls: two platens (bottom and top) and two side walls. First the specimen is
//! consolidated: all four walls are servo-controlled to the confining stress (or, for a UCS
//! test, to a light seating stress). Then the platens move towards each other at constant
//! speed while the side walls' servo holds the confining stress (at 0 MPa they step away and
//! the specimen stands free).
//!
//! Stop rule (docs/triaxial.md): the run ends at `max_strain`, or once past the peak (below it
//! for 0.1 % of axial strain) when the deviatoric stress has fallen below 30 % of the peak, or when the axial strain reaches
//! twice the strain at peak plus 0.5 % (the post-peak curve has been followed as far again as
//! the pre-peak one).
//!
//! Loading ([`Loading`]): at the fixed rate, or adaptive, where the platens run up to
//! [`ADAPTIVE_CAP`] times the quasi-static rate while the assembly is near equilibrium (PFC's
//! mechanical ratio) and no bond has broken, and come back to the quasi-static rate at the
//! onset of bond breakage (docs/triaxial.md, "Adaptive loading").

//!
//! The run is a state machine ([`Test`]): one [`Test::tick`] is one time step plus its
//! bookkeeping, and everything that decides the future lives either in the world or in
//! [`DriverState`], so a checkpoint taken between two ticks resumes to the same bits. Every
//! [`CHECK_EVERY`] steps, and before every curve point, a stability check looks for
//! non-finite values, disks that passed through a wall, and energy made from nothing.

use super::{add_box_walls, build_world, set_time_step_with, LabWorld, CONTACTS_PER_DISK};
pub use super::{CHECK_EVERY, ENERGY_BLOWUP};
use crate::error::{CliError, Result};
use crate::model::Model;
use crate::specimen::{Shape, Specimen};
use dem_core::measure;
use dem_core::prelude::*;
use serde::{Deserialize, Serialize};

/// Settings of one compression test (SI).
#[derive(Debug, Clone, Copy, PartialEq, Serialize, Deserialize)]
pub struct TriaxialConfig {
    /// Confining stress, Pa (0 for UCS).
    pub confining: f64,
    /// Axial strain rate, 1/s (each platen moves at rate * H / 2).
    pub strain_rate: f64,
    /// Largest axial strain before the run stops regardless.
    pub max_strain: f64,
    /// Axial strain between curve points.
    pub output_every: f64,
    /// Threads.
    pub threads: usize,
    /// Seed for per-bond random draws.
    pub seed: u64,
    /// Particle snapshots to take during loading (0 = none).
    pub snapshots: usize,
    /// Unload-reload cycles (none by default).
    #[serde(default)]
    pub cycles: Cycles,
    /// How the platen speed is chosen: `strain_rate` throughout, or adaptive on top of it.
    #[serde(default)]
    pub loading: Loading,
}

/// How the platens are driven.
#[derive(Debug, Clone, Copy, PartialEq, Eq, Default, Serialize, Deserialize, clap::ValueEnum)]
pub enum Loading {
    /// The strain rate throughout (after the start ramp).
    #[default]
    Fixed,
    /// Up to `ADAPTIVE_CAP` x the strain rate while the assembly is near equilibrium and no
    /// bond has broken; back to the strain rate itself once bonds begin to break.
    Adaptive,
}

impl Loading {
    /// The name `summary.json` records.
    pub fn name(self) -> &'static str {
        match self {
            Loading::Fixed => "fixed",
            Loading::Adaptive => "adaptive",
        }
    }
}

/// The loading of a run given no rate (`--loading`'s default). Fixed until the checks of
/// docs/triaxial.md ("Adaptive loading") make the case for adaptive.
pub const DEFAULT_LOADING: Loading = Loading::Fixed;

/// Default axial strain rate, 1/s: quasi-static at the default resolution, since halving it
/// to 0.0625/s changed the UCS by -0.5 % (docs/triaxial.md; 0.25 -> 0.125 had changed it by
/// -2.7 % before calibration). In the calibrated 2 MPa triaxial, 0.25 -> 0.125 changes the
/// peak by -1.2 %, which is what a user trading accuracy for a 2x faster run gives up.
pub const DEFAULT_STRAIN_RATE: f64 = 0.125;
/// Default largest axial strain.
pub const DEFAULT_MAX_STRAIN: f64 = 0.05;

/// Most the adaptive loading speeds the platens up, as a multiple of the quasi-static rate.
/// Why 8: at the default 0.125 /s it is 1 /s, the strain rate at which `rate_strength` begins
/// to strengthen bonds, so the fast stage never reaches the rates that effect reads; and the
/// platens then move at 2 % of `c x strain at peak`, still well below the speeds where the
/// elastic response lags (docs/triaxial.md: 0.5 /s moved E by 1 %). A larger cap would gain
/// little: the fast stage is at most the elastic part of the curve.
pub const ADAPTIVE_CAP: f64 = 8.0;
/// Steps between two readings of the adaptive loading's signals (mechanical ratio, bonds
/// broken): a few per wave transit of the specimen, rare enough that the O(contacts) reading
/// costs about 1 % of the steps it governs.
pub const ADAPT_EVERY: u64 = 64;
/// Mechanical ratio (mean unbalanced force over mean contact force) above which the adaptive
/// loading stops speeding up: the platens may go faster only while the assembly is near
/// equilibrium. Steady elastic loading of a coarse specimen reads about 1e-5 at 0.125 /s and
/// 0.8e-4 at 1 /s (the main job's specimen 0.5e-4 to 1.3e-4); changing the speed reads more,
/// since every grain must be accelerated with the velocity field (about 2e-4 while the factor
/// runs from 1 to 8 in `ADAPT_CHANGE` of the start ramp); a burst of bond breaks reads 4e-4 to
/// 5e-3. Above the limit the factor holds, so the speed-up itself cannot drive the assembly
/// from equilibrium.
pub const RATIO_LIMIT: f64 = 5e-4;
/// Mechanical ratio, as a multiple of [`RATIO_LIMIT`], that sends the adaptive loading back to
/// the quasi-static rate: a dynamic event (a burst of breaks, a collapse) under way.
pub const RATIO_BURST: f64 = 4.0;
/// Bonds broken since the start of loading, as a fraction of the bonds installed, that mark
/// the onset of cracking (at least one bond): from then on the adaptive loading is back at the
/// quasi-static rate for the rest of the run. The weakest bonds break well before the peak (at
/// about 60 % of it in the coarse specimens, with ten times as many broken by 85 %), so the
/// first breaks are the warning that cracking is coming.
pub const BREAK_ONSET: f64 = 1e-4;
/// The adaptive factor's fastest change, as a fraction of the start ramp's duration for the
/// whole span 1 to [`ADAPTIVE_CAP`]: the speed changes over several wave transits of the
/// specimen (the start ramp is about 24), so the change sends no stress wave worth the name.
pub const ADAPT_CHANGE: f64 = 0.25;

/// Most unload-reload cycles one test takes.
pub const MAX_CYCLES: usize = 8;

/// Unload-reload cycles of a compression test, strain-controlled as on a stiff servo frame:
/// at each axial strain of `at` (increasing) the platens reverse, back off by `unload_by` of
/// axial strain, and reload to where they turned, after which the monotonic loading goes on.
/// The unloading modulus is what tells damage (bonds broken or yielded, whose stiffness is
/// gone) from a strength change, which a monotonic curve cannot.
#[derive(Debug, Clone, Copy, PartialEq, Default, Serialize, Deserialize)]
pub struct Cycles {
    /// Axial strains (fractions) at which unloading starts; the first `count` are used.
    pub at: [f64; MAX_CYCLES],
    /// Cycles.
    pub count: usize,
    /// Axial strain (fraction) each unloading backs off by.
    pub unload_by: f64,
}

impl Cycles {
    /// The cycles' start strains.
    pub fn starts(&self) -> &[f64] {
        &self.at[..self.count]
    }
}

/// Platen reversal time at a cycle, as axial strain at full speed: short beside a cycle, long
/// enough that the reversal sends no stress wave worth the name (rho c 2v is 0.1 MPa at an
/// abrupt reversal at 0.5 /s, 1 % of a typical peak).
pub const REVERSAL_STRAIN: f64 = 2.5e-5;

/// Seating stress of a UCS test's consolidation, Pa.
pub const SEATING_STRESS: f64 = 0.05e6;
/// Axial strain the curve must stay below its peak before the post-peak stop rules apply.
pub const POST_PEAK_STRAIN: f64 = 1e-3;
/// Axial strain over which the platens accelerate to full speed.
pub const RAMP_STRAIN: f64 = 2.5e-4;
/// Fraction of the force error the servo removes per step (PFC's 0.5).
const SERVO_ALPHA: f64 = 0.5;

/// One row of `curve.csv` (SI inside).
#[derive(Debug, Clone, Copy, PartialEq, Serialize, Deserialize)]
pub struct CurvePoint {
    /// Axial strain (compression positive).
    pub axial_strain: f64,
    /// Lateral strain (contraction positive).
    pub lateral_strain: f64,
    /// Area strain (contraction positive).
    pub volumetric_strain: f64,
    /// Axial stress, Pa.
    pub sigma1: f64,
    /// Lateral stress, Pa.
    pub sigma3: f64,
    /// Bonds broken in tension so far.
    pub broken_tension: usize,
    /// Bonds broken in shear so far.
    pub broken_shear: usize,
}

impl CurvePoint {
    /// Deviatoric stress q = sigma1 - sigma3, Pa.
    pub fn q(&self) -> f64 {
        self.sigma1 - self.sigma3
    }
}

/// A particle snapshot for VTK output.
#[derive(Debug, Clone)]
pub struct Snapshot {
    /// Simulated time, s.
    pub time: f64,
    /// Axial strain.
    pub axial_strain: f64,
    /// `(x, y, r, vx, vy, rot, spin)` per disk.
    pub disks: Vec<[f64; 7]>,
    /// `(i, j, status)` per bond ever installed (1 intact, 2 tension, 3 shear).
    pub bonds: Vec<(u32, u32, u8)>,
}

/// What a test produced.
#[derive(Debug, Clone)]
pub struct TriaxialResult {
    /// The curve.
    pub curve: Vec<CurvePoint>,
    /// Disks.
    pub particles: usize,
    /// Bonds installed.
    pub bonds: usize,
    /// Steps (consolidation plus loading).
    pub steps: u64,
    /// Time step, s.
    pub dt: f64,
    /// Steps spent consolidating.
    pub consolidation_steps: u64,
    /// Snapshots.
    pub snapshots: Vec<Snapshot>,
    /// Why the run stopped.
    pub stop_reason: &'static str,
}

/// Summary figures of a curve.
#[derive(Debug, Clone, Copy, PartialEq)]
pub struct CurveSummary {
    /// Peak q, Pa.
    pub peak_q: f64,
    /// Axial strain at peak.
    pub strain_at_peak: f64,
    /// Secant Young's modulus at 50 % of peak, Pa.
    pub youngs_modulus: f64,
    /// Poisson's ratio at the same secant point.
    pub poisson_ratio: f64,
    /// Residual q (mean of the last 10 % of the points), Pa.
    pub residual_q: f64,
}

/// Summarises a compression curve.
pub fn summarise(curve: &[CurvePoint]) -> CurveSummary {
    let mut s = CurveSummary {
        peak_q: 0.0,
        strain_at_peak: 0.0,
        youngs_modulus: 0.0,
        poisson_ratio: 0.0,
        residual_q: 0.0,
    };
    let Some((ip, peak)) = curve
        .iter()
        .enumerate()
        .max_by(|a, b| a.1.q().total_cmp(&b.1.q()))
    else {
        return s;
    };
    s.peak_q = peak.q();
    s.strain_at_peak = peak.axial_strain;
    let q0 = curve[0].q();
    let half = q0 + 0.5 * (s.peak_q - q0);
    if let Some(k) = (1..=ip).find(|&k| curve[k].q() >= half) {
        let (a, b) = (&curve[k - 1], &curve[k]);
        let f = if b.q() > a.q() {
            (half - a.q()) / (b.q() - a.q())
        } else {
            1.0
        };
        let ea = a.axial_strain + f * (b.axial_strain - a.axial_strain) - curve[0].axial_strain;
        let el =
            a.lateral_strain + f * (b.lateral_strain - a.lateral_strain) - curve[0].lateral_strain;
        if ea > 0.0 {
            s.youngs_modulus = (half - q0) / ea;
            s.poisson_ratio = -el / ea;
        }
    }
    let tail = (curve.len() / 10).max(1);
    s.residual_q = curve[curve.len() - tail..]
        .iter()
        .map(|p| p.q())
        .sum::<f64>()
        / tail as f64;
    s
}

/// One unload-reload cycle of a curve, read from the curve itself.
#[derive(Debug, Clone, Copy, PartialEq)]
pub struct CycleSummary {
    /// Axial strain where the unloading began.
    pub start_axial_strain: f64,
    /// q there, Pa.
    pub start_q: f64,
    /// Axial strain where the unloading ended (the branch's smallest).
    pub end_axial_strain: f64,
    /// q there, Pa.
    pub end_q: f64,
    /// Secant modulus of the unloading branch, (start q - end q) / (start - end strain), Pa.
    pub unloading_modulus: f64,
    /// q when the reloading is back at the start strain, Pa: below `start_q` by what the
    /// cycle cost (hysteresis and damage done on the way).
    pub return_q: f64,
}

/// The unload-reload cycles of a curve: each turn of the axial strain from rising to falling
/// begins one, and it ends where the reloading is back at the strain it turned at.
pub fn cycles(curve: &[CurvePoint]) -> Vec<CycleSummary> {
    let mut out = Vec::new();
    let e = |k: usize| curve[k].axial_strain;
    let mut i = 1;
    while i + 1 < curve.len() {
        if e(i + 1) < e(i) && e(i) >= e(i - 1) {
            let mut j = i;
            while j + 1 < curve.len() && e(j + 1) < e(j) {
                j += 1;
            }
            let mut k = j;
            while k + 1 < curve.len() && e(k) < e(i) {
                k += 1;
            }
            // Where the reloading passes the start strain, between two points.
            let return_q = if k > j && e(k) >= e(i) && e(k) > e(k - 1) {
                let f = (e(i) - e(k - 1)) / (e(k) - e(k - 1));
                curve[k - 1].q() + f * (curve[k].q() - curve[k - 1].q())
            } else {
                curve[k].q()
            };
            let (a, b) = (&curve[i], &curve[j]);
            let de = a.axial_strain - b.axial_strain;
            out.push(CycleSummary {
                start_axial_strain: a.axial_strain,
                start_q: a.q(),
                end_axial_strain: b.axial_strain,
                end_q: b.q(),
                unloading_modulus: if de > 0.0 { (a.q() - b.q()) / de } else { 0.0 },
                return_q,
            });
            i = k;
        }
        i += 1;
    }
    out
}

/// Lateral strain from the disks of the middle half (in height) of the specimen: the slope of
/// horizontal displacement against initial horizontal position, by least squares. It is the
/// mean lateral strain of that region, insensitive to a few disks spalling off the sides.
#[derive(Debug, Clone, Serialize, Deserialize)]
struct LateralGauge {
    members: Vec<(usize, f64)>,
    mean_x: f64,
    var_x: f64,
}

impl LateralGauge {
    fn new<R: Real, E: Effect<R>>(w: &LabWorld<R, E>, height: f64) -> Self {
        let members: Vec<(usize, f64)> = w
            .disks()
            .iter()
            .enumerate()
            .filter_map(|(i, d)| {
                let (x, y) = d.position_f64();
                ((y - 0.5 * height).abs() < 0.25 * height).then_some((i, x))
            })
            .collect();
        let n = members.len().max(1) as f64;
        let mean_x = members.iter().map(|m| m.1).sum::<f64>() / n;
        let var_x = members.iter().map(|m| (m.1 - mean_x).powi(2)).sum::<f64>() / n;
        LateralGauge {
            members,
            mean_x,
            var_x,
        }
    }

    /// Lateral strain, contraction positive.
    fn strain<R: Real, E: Effect<R>>(&self, w: &LabWorld<R, E>) -> f64 {
        let d = w.disks();
        let n = self.members.len().max(1) as f64;
        let mean_u = self
            .members
            .iter()
            .map(|&(i, x0)| d[i].position_f64().0 - x0)
            .sum::<f64>()
            / n;
        let cov = self
            .members
            .iter()
            .map(|&(i, x0)| (x0 - self.mean_x) * (d[i].position_f64().0 - x0 - mean_u))
            .sum::<f64>()
            / n;
        if self.var_x > 0.0 {
            -cov / self.var_x
        } else {
            0.0
        }
    }
}

/// Running sums of the wall readings between two curve points.
#[derive(Debug, Clone, Default, Serialize, Deserialize)]
struct Meter {
    count: u64,
    s1: f64,
    s3: f64,
    ea: f64,
    width: f64,
}

impl Meter {
    fn add(&mut self, s1: f64, s3: f64, ea: f64, width: f64) {
        self.count += 1;
        self.s1 += s1;
        self.s3 += s3;
        self.ea += ea;
        self.width += width;
    }
}

/// Wall indices.
const BOTTOM: usize = 0;
const RIGHT: usize = 1;
const TOP: usize = 2;
const LEFT: usize = 3;

/// The loading frame's servo: proportional-integral on each wall's stress. The proportional
/// part is PFC's (remove `SERVO_ALPHA` of the force error per step); the integral part supplies
/// the steady velocity a dilating specimen needs, which a proportional servo can only get from
/// a standing error. Its integrals are state and live in [`DriverState`].
struct Frame {
    kn: f64,
    vmax: f64,
}

/// Per-step gain of the servo's integral part.
const SERVO_INTEGRAL: f64 = 2e-3;

impl Frame {
    /// Servo velocity of wall `k` (along its inward normal) for a target stress.
    #[allow(clippy::too_many_arguments)]
    fn servo<R: Real, E: Effect<R>>(
        &self,
        integral: &mut [f64; 4],
        w: &LabWorld<R, E>,
        k: usize,
        target: f64,
        contacts: usize,
        dt: f64,
    ) -> f64 {
        let walls = w.walls();
        let (len, f) = match k {
            BOTTOM | TOP => (
                walls[RIGHT].a.x().f64() - walls[LEFT].a.x().f64(),
                walls[k].force.y().f64().abs(),
            ),
            _ => (
                walls[TOP].a.y().f64() - walls[BOTTOM].a.y().f64(),
                walls[k].force.x().f64().abs(),
            ),
        };
        let err = target * len - f;
        // Move in (positive) when the wall carries too little; none touching: approach.
        if contacts == 0 {
            integral[k] = 0.0;
            return self.vmax;
        }
        let p = SERVO_ALPHA * err / (self.kn * contacts as f64 * dt);
        integral[k] = (integral[k] + SERVO_INTEGRAL * p).clamp(-self.vmax, self.vmax);
        (p + integral[k]).clamp(-self.vmax, self.vmax)
    }
}

fn inward<R: Real>(k: usize, v: f64) -> V2<R> {
    match k {
        BOTTOM => point::<R>(0.0, v),
        TOP => point::<R>(0.0, -v),
        LEFT => point::<R>(v, 0.0),
        _ => point::<R>(-v, 0.0),
    }
}

fn wall_contact_counts<R: Real, E: Effect<R>>(w: &LabWorld<R, E>) -> [usize; 4] {
    let mut n = [0; 4];
    for wc in w.wall_contacts() {
        if wc.force.x() != R::ZERO || wc.force.y() != R::ZERO {
            n[wc.wall as usize] += 1;
        }
    }
    n
}

fn stresses<R: Real, E: Effect<R>>(w: &LabWorld<R, E>) -> (f64, f64, f64, f64) {
    let walls = w.walls();
    let width = walls[RIGHT].a.x().f64() - walls[LEFT].a.x().f64();
    let height = walls[TOP].a.y().f64() - walls[BOTTOM].a.y().f64();
    let s1 = 0.5 * (walls[BOTTOM].force.y().f64().abs() + walls[TOP].force.y().f64().abs()) / width;
    let s3 =
        0.5 * (walls[LEFT].force.x().f64().abs() + walls[RIGHT].force.x().f64().abs()) / height;
    (s1, s3, width, height)
}

/// The particles and bonds of `w` now, for VTK snapshots and damage pictures.
pub fn snapshot<R: Real, E: Effect<R>>(w: &LabWorld<R, E>, axial_strain: f64) -> Snapshot {
    let disks = w
        .disks()
        .iter()
        .map(|d| {
            let (x, y) = d.position_f64();
            [
                x,
                y,
                d.radius.f64(),
                d.vel.x().f64(),
                d.vel.y().f64(),
                d.rot.f64(),
                d.spin.f64(),
            ]
        })
        .collect();
    let bonds = w
        .contacts()
        .iter()
        .filter_map(|c| match c.hist.bond.status {
            BondStatus::None => None,
            s => Some((c.i, c.j, s as u8)),
        })
        .collect();
    Snapshot {
        time: w.time(),
        axial_strain,
        disks,
        bonds,
    }
}

/// Most steps of consolidation before loading starts regardless.
const MAX_CONSOLIDATION: u32 = 200_000;
/// Consecutive steps within 1 % of the target that end consolidation.
const SETTLED_STEPS: u32 = 200;
/// Run controls that are not part of the physical test.
#[derive(Debug, Clone, Copy, PartialEq, Serialize, Deserialize)]
pub struct Controls {
    /// Time step as a fraction of the critical one (PFC's 0.8; above 1 integration diverges).
    pub dt_safety: f64,
    /// Whether the post-peak stop rules apply. `dem-cli compare` turns them off to run the
    /// model over the measured strain range whatever its own curve does; up to where they
    /// would have stopped it, the curve is the same point for point.
    #[serde(default = "yes")]
    pub post_peak_stop: bool,
    /// Whether the run ends as soon as the peak is confirmed (the curve has stayed below it for
    /// [`POST_PEAK_STRAIN`] of axial strain, the rule that arms the post-peak stops): for uses
    /// that need the properties up to the peak and the pre-peak curve only
    /// (`--stop-at-peak`). Off by default.
    #[serde(default)]
    pub stop_at_peak: bool,
}

fn yes() -> bool {
    true
}

impl Default for Controls {
    fn default() -> Self {
        Controls {
            dt_safety: dem_core::integrate::DEFAULT_SAFETY,
            post_peak_stop: true,
            stop_at_peak: false,
        }
    }
}

/// Which stop rule ended the run.
#[derive(Debug, Clone, Copy, PartialEq, Eq, Serialize, Deserialize)]
pub enum Stop {
    /// `--max-strain` reached.
    MaxStrain,
    /// Post-peak q below 30 % of the peak.
    Fell,
    /// Post-peak strain twice the strain at peak plus 0.5 %.
    Far,
    /// The peak confirmed, with `--stop-at-peak`.
    Peak,
}

impl Stop {
    /// The text `summary.json` records.
    pub fn text(self) -> &'static str {
        match self {
            Stop::MaxStrain => "reached --max-strain",
            Stop::Fell => "post-peak: q fell below 30 % of the peak",
            Stop::Far => "post-peak: strain reached twice the strain at peak plus 0.5 %",
            Stop::Peak => "--stop-at-peak: the peak confirmed (0.1 % of axial strain below it)",
        }
    }
}

/// Where the test is.
#[derive(Debug, Clone, PartialEq, Serialize, Deserialize)]
enum Phase {
    /// All four walls servoed to the isotropic stress.
    Consolidating {
        /// Steps of consolidation so far.
        iterations: u32,
        /// Consecutive steps within 1 % of the target.
        settled: u32,
    },
    /// Platens moving.
    Loading,
    /// Platens backing off from axial strain `from` (which cycle: `cycles_begun` - 1).
    Unloading {
        /// Axial strain where the cycle began.
        from: f64,
    },
    /// Platens reloading back to axial strain `to`.
    Reloading {
        /// Axial strain where the cycle began (and ends).
        to: f64,
    },
    /// A stop rule ended the run.
    Done(Stop),
    /// The stability check failed (the message says where and why).
    Unstable(String),
}

/// The driver's own state: with the world's, everything that decides the rest of the run.
#[derive(Debug, Clone, Serialize, Deserialize)]
pub struct DriverState {
    phase: Phase,
    integral: [f64; 4],
    bonds: usize,
    consolidation_steps: u64,
    gauge: Option<LateralGauge>,
    w0: f64,
    h0: f64,
    curve: Vec<CurvePoint>,
    snapshot_times: Vec<f64>,
    next_snap: f64,
    peak_q: f64,
    peak_strain: f64,
    meter: Meter,
    /// Energy held at the start, J.
    energy0: f64,
    /// Work done on the disks by the walls' imposed motion so far, J.
    work: f64,
    /// Step of the last passed stability check.
    checked_step: u64,
    /// Cycles begun so far.
    #[serde(default)]
    cycles_begun: usize,
    /// The platens' direction factor: 1 loading, -1 unloading, in between while reversing.
    #[serde(default = "one")]
    direction: f64,
    /// The adaptive loading's speed factor on the quasi-static rate, in [1, ADAPTIVE_CAP]
    /// (1 throughout at fixed loading).
    factor: f64,
    /// The factor the adaptive loading is moving towards.
    factor_target: f64,
    /// Platen travel since the last curve point, in steps at the quasi-static rate: a point is
    /// recorded every `steps_per_point` of them, so points stay `output_every` of axial strain
    /// apart whatever the speed (at fixed loading it is the step count).
    advance: f64,
    /// Bonds broken when loading began (consolidation may break a few).
    broken_at_start: usize,
    /// Whether bonds have begun to break in loading: the adaptive loading stays quasi-static.
    cracking: bool,
    /// The last mechanical ratio read (0 before the first reading).
    ratio: f64,
}

fn one() -> f64 {
    1.0
}

/// What a tick reports.
#[derive(Debug)]
pub enum Event {
    /// A curve point was recorded: axial strain, the largest axial strain, q (Pa).
    Point(f64, f64, f64),
    /// Snapshot number `k` was taken.
    Snapshot(usize, Snapshot),
}

/// One compression test in progress, with the law's effect `E` (by default none).
pub struct Test<R: Real, E: Effect<R> = ()> {
    w: LabWorld<R, E>,
    cfg: TriaxialConfig,
    controls: Controls,
    width: f64,
    height: f64,
    frame: Frame,
    platen_v: f64,
    dt: f64,
    ramp_steps: f64,
    reversal_steps: f64,
    steps_per_point: u64,
    snap_every: f64,
    unconfined: bool,
    particles: usize,
    /// Adaptive loading on (asked for, and no cycles: an unloading modulus needs the slow rate).
    adaptive: bool,
    /// The adaptive factor's largest change per step.
    factor_step: f64,
    /// Bonds broken in loading that mark the onset of cracking.
    onset_bonds: usize,
    /// Per-disk force sums of the mechanical ratio's reading (scratch, not state).
    unbalanced: Vec<[f64; 2]>,
    st: DriverState,
}

fn rectangle(spec: &Specimen) -> Result<(f64, f64)> {
    let Shape::Rectangle { width, height } = spec.shape else {
        return Err(CliError::Input(
            "a compression test needs a rectangular specimen (this one is an annulus)".into(),
        ));
    };
    Ok((width * 1e-3, height * 1e-3))
}

impl<R: Real, E: EffectSet<R>> Test<R, E> {
    /// Builds the world from the specimen and sets up the machine, ready for the first tick.
    pub fn new(
        spec: &Specimen,
        model: &Model,
        cfg: &TriaxialConfig,
        controls: Controls,
    ) -> Result<Self> {
        let (width, height) = rectangle(spec)?;
        let mut w = build_world::<R, E>(spec, model, cfg.threads, cfg.seed)?;
        let bonds = measure::bonds(&w).intact;
        add_box_walls(&mut w, width, height, model.wall_params::<R>(0.0))?;
        set_time_step_with(&mut w, model, controls.dt_safety)?;
        let energy0 = measure::energy(&w).total();
        let st = DriverState {
            phase: Phase::Consolidating {
                iterations: 0,
                settled: 0,
            },
            integral: [0.0; 4],
            bonds,
            consolidation_steps: 0,
            gauge: None,
            w0: 0.0,
            h0: 0.0,
            curve: Vec::new(),
            snapshot_times: Vec::new(),
            next_snap: 0.0,
            peak_q: f64::MIN,
            peak_strain: 0.0,
            meter: Meter::default(),
            energy0,
            work: 0.0,
            checked_step: 0,
            cycles_begun: 0,
            direction: 1.0,
            factor: 1.0,
            factor_target: 1.0,
            advance: 0.0,
            broken_at_start: 0,
            cracking: false,
            ratio: 0.0,
        };
        Ok(Self::assemble(w, spec, model, cfg, controls, st))
    }

    /// Rebuilds a test from a checkpoint: the world's state ([`crate::state::world_bytes`])
    /// and the driver's. `spec`, `model`, `cfg` and `controls` must be the original ones.
    pub fn resume(
        spec: &Specimen,
        model: &Model,
        cfg: &TriaxialConfig,
        controls: Controls,
        world: &[u8],
        st: DriverState,
    ) -> Result<Self> {
        rectangle(spec)?;
        let n = spec.disks.len();
        let wc = WorldConfig::new(R::of(1e-9), R::ZERO);
        let mut w = LabWorld::<R, E>::new(wc, model.law::<R, E>(), n, CONTACTS_PER_DISK * n)?;
        w.parallel = cfg.threads > 1;
        crate::state::restore_world(&mut w, world)?;
        if w.disks().len() != n || w.walls().len() != 4 {
            return Err(CliError::Input(format!(
                "checkpoint world holds {} disks and {} walls, the specimen {n} disks and a box of 4",
                w.disks().len(),
                w.walls().len()
            )));
        }
        Ok(Self::assemble(w, spec, model, cfg, controls, st))
    }

    fn assemble(
        w: LabWorld<R, E>,
        spec: &Specimen,
        model: &Model,
        cfg: &TriaxialConfig,
        controls: Controls,
        st: DriverState,
    ) -> Self {
        let (width, height) = rectangle(spec).expect("checked by the caller");
        let dt = w.config.dt.f64();
        let platen_v = cfg.strain_rate * height / 2.0;
        let frame = Frame {
            kn: model.wall_params::<R>(0.0).kn.f64(),
            vmax: (10.0 * platen_v).max(0.05),
        };
        let ramp_steps = (2.0 * RAMP_STRAIN / (cfg.strain_rate * dt)).max(1.0);
        Test {
            adaptive: cfg.loading == Loading::Adaptive && cfg.cycles.count == 0,
            factor_step: (ADAPTIVE_CAP - 1.0) / (ADAPT_CHANGE * ramp_steps),
            onset_bonds: ((BREAK_ONSET * st.bonds as f64).ceil() as usize).max(1),
            unbalanced: Vec::new(),
            cfg: *cfg,
            controls,
            width,
            height,
            frame,
            platen_v,
            dt,
            ramp_steps,
            reversal_steps: (2.0 * REVERSAL_STRAIN / (cfg.strain_rate * dt)).max(1.0),
            steps_per_point: ((cfg.output_every / (cfg.strain_rate * dt)).ceil() as u64).max(1),
            snap_every: if cfg.snapshots > 0 {
                cfg.max_strain / cfg.snapshots as f64
            } else {
                f64::INFINITY
            },
            unconfined: cfg.confining == 0.0,
            particles: spec.disks.len(),
            w,
            st,
        }
    }

    /// The world (for checkpoints and measurements).
    pub fn world(&self) -> &LabWorld<R, E> {
        &self.w
    }

    /// The driver's state (for checkpoints).
    pub fn state(&self) -> &DriverState {
        &self.st
    }

    /// Steps taken.
    pub fn steps(&self) -> u64 {
        self.w.steps()
    }

    /// The last curve point recorded.
    pub fn last_point(&self) -> Option<&CurvePoint> {
        self.st.curve.last()
    }

    /// Whether the run has ended (a stop rule, or an instability).
    pub fn done(&self) -> bool {
        matches!(self.st.phase, Phase::Done(_) | Phase::Unstable(_))
    }

    /// The time step, s.
    pub fn dt(&self) -> f64 {
        self.dt
    }

    /// One step of the test and its bookkeeping. An instability is an [`CliError::Unstable`]
    /// naming the step, the likely cause and the fix; the curve so far stays valid.
    pub fn tick(&mut self, events: &mut impl FnMut(Event)) -> Result<()> {
        match self.st.phase.clone() {
            Phase::Consolidating {
                iterations,
                settled,
            } => self.consolidate(iterations, settled),
            Phase::Loading | Phase::Unloading { .. } | Phase::Reloading { .. } => self.load(events),
            Phase::Done(_) => Ok(()),
            Phase::Unstable(m) => Err(CliError::Unstable(m)),
        }
    }

    /// Steps the world once and books the walls' work: the force of this step times the
    /// displacement the walls then make (their imposed velocity times dt).
    fn step_world(&mut self) -> Result<()> {
        self.w.step()?;
        for wall in self.w.walls() {
            let f = wall.force;
            let v = wall.vel;
            // `force` is what the disks do to the wall; the wall does the opposite to them.
            self.st.work -= (f.x().f64() * v.x().f64() + f.y().f64() * v.y().f64()) * self.dt;
        }
        if self.w.steps().is_multiple_of(CHECK_EVERY) {
            self.check()?;
        }
        Ok(())
    }

    fn consolidate(&mut self, iterations: u32, settled: u32) -> Result<()> {
        let iso = self.cfg.confining.max(SEATING_STRESS);
        let n = wall_contact_counts(&self.w);
        for (k, &contacts) in n.iter().enumerate() {
            let v = self
                .frame
                .servo(&mut self.st.integral, &self.w, k, iso, contacts, self.dt);
            self.w.walls_mut()[k].vel = inward::<R>(k, v);
        }
        self.step_world()?;
        let (s1, s3, _, _) = stresses(&self.w);
        if !(s1.is_finite() && s3.is_finite()) {
            return Err(self.unstable(super::Symptom::Divergence(
                "a non-finite wall stress during consolidation".into(),
            )));
        }
        let ok = (s1 - iso).abs() <= 0.01 * iso && (s3 - iso).abs() <= 0.01 * iso;
        let settled = if ok { settled + 1 } else { 0 };
        let iterations = iterations + 1;
        if settled >= SETTLED_STEPS || iterations >= MAX_CONSOLIDATION {
            self.start_loading();
        } else {
            self.st.phase = Phase::Consolidating {
                iterations,
                settled,
            };
        }
        Ok(())
    }

    fn start_loading(&mut self) {
        let w = &mut self.w;
        self.st.consolidation_steps = w.steps();
        if self.unconfined {
            // A UCS specimen stands free: the side walls step far away and are not servoed again.
            let far = 10.0 * self.width;
            w.walls_mut()[LEFT].translate(point::<R>(-far, 0.0));
            w.walls_mut()[RIGHT].translate(point::<R>(far, 0.0));
            for k in [LEFT, RIGHT] {
                w.walls_mut()[k].vel = point::<R>(0.0, 0.0);
            }
        }
        self.st.gauge = Some(LateralGauge::new(w, self.height));
        let (_, _, w0, h0) = stresses(w);
        self.st.w0 = w0;
        self.st.h0 = h0;
        self.st.meter = Meter::default();
        let (s1, s3, wdt, hgt) = stresses(w);
        self.st.meter.add(s1, s3, (h0 - hgt) / h0, wdt);
        let t = measure::bonds(w);
        self.st.broken_at_start = t.tension + t.shear;
        self.st.phase = Phase::Loading;
    }

    fn load(&mut self, events: &mut impl FnMut(Event)) -> Result<()> {
        let spp = self.steps_per_point as f64;
        if self.st.curve.is_empty() || self.st.advance >= spp {
            // The remainder carries over, so adaptive points stay `output_every` apart on
            // average and fixed ones (whole steps) land on every `steps_per_point`-th step.
            self.st.advance = (self.st.advance - spp).max(0.0);
            if let Some(stop) = self.record(events)? {
                self.st.phase = Phase::Done(stop);
                if self.cfg.snapshots > 0 {
                    let e = self.st.curve.last().map_or(0.0, |p| p.axial_strain);
                    self.take_snapshot(e, events);
                }
                return Ok(());
            }
        }
        let n = wall_contact_counts(&self.w);
        // The platens accelerate smoothly: a sudden start sends a stress wave of rho c v
        // through the specimen that a quasi-static test must not see.
        let ramp =
            ((self.w.steps() - self.st.consolidation_steps) as f64 / self.ramp_steps).min(1.0);
        // A reversal is a ramp too: the direction factor moves at most 2 / reversal_steps.
        let target = match self.st.phase {
            Phase::Unloading { .. } => -1.0,
            _ => 1.0,
        };
        if self.st.direction != target {
            let d = 2.0 / self.reversal_steps;
            self.st.direction =
                (self.st.direction + (target - self.st.direction).clamp(-d, d)).clamp(-1.0, 1.0);
        }
        if self.adaptive {
            self.adapt(ramp);
        }
        let ramp = ramp * self.st.direction * self.st.factor;
        let w = &mut self.w;
        w.walls_mut()[BOTTOM].vel = inward::<R>(BOTTOM, self.platen_v * ramp);
        w.walls_mut()[TOP].vel = inward::<R>(TOP, self.platen_v * ramp);
        if !self.unconfined {
            for k in [LEFT, RIGHT] {
                let v = self.frame.servo(
                    &mut self.st.integral,
                    &self.w,
                    k,
                    self.cfg.confining,
                    n[k],
                    self.dt,
                );
                self.w.walls_mut()[k].vel = inward::<R>(k, v);
            }
        }
        self.step_world()?;
        let (s1, s3, wdt, hgt) = stresses(&self.w);
        let h0 = self.st.h0;
        self.st.meter.add(s1, s3, (h0 - hgt) / h0, wdt);
        self.st.advance += self.st.factor;
        Ok(())
    }

    /// The adaptive loading's control, before a step: every [`ADAPT_EVERY`] steps it reads the
    /// signals and sets the target factor: 1 once cracking has begun or during a dynamic burst
    /// (mechanical ratio above [`RATIO_BURST`] x [`RATIO_LIMIT`]); the present factor while the
    /// ratio is above [`RATIO_LIMIT`]; [`ADAPTIVE_CAP`] otherwise. Every step the factor moves
    /// towards it by at most `factor_step`. It stays 1 during the start ramp.
    fn adapt(&mut self, ramp: f64) {
        let since_start = self.w.steps() - self.st.consolidation_steps;
        if since_start.is_multiple_of(ADAPT_EVERY) {
            let t = measure::bonds(&self.w);
            let broken = t.tension + t.shear;
            if broken >= self.st.broken_at_start + self.onset_bonds {
                self.st.cracking = true;
            }
            self.st.ratio = self.mechanical_ratio();
            let ratio = self.st.ratio;
            // Quasi-static once cracking has begun, during the start ramp, and in a dynamic
            // burst; holding while out of balance (a change of speed is itself out of balance:
            // every grain accelerates); otherwise towards the cap.
            let slow = self.st.cracking || ramp < 1.0 || ratio > RATIO_BURST * RATIO_LIMIT;
            self.st.factor_target = if slow {
                1.0
            } else if ratio > RATIO_LIMIT {
                self.st.factor
            } else {
                ADAPTIVE_CAP
            };
        }
        let d = self.st.factor_target - self.st.factor;
        self.st.factor = (self.st.factor + d.clamp(-self.factor_step, self.factor_step))
            .clamp(1.0, ADAPTIVE_CAP);
    }

    /// PFC's mechanical ratio: the mean unbalanced force on the disks over the mean contact
    /// force (disk-disk and disk-wall), from the forces of the last step. 0 without contacts.
    /// Summed serially in contact order, so it has the same bits on any thread count.
    fn mechanical_ratio(&mut self) -> f64 {
        let disks = self.w.disks();
        self.unbalanced.clear();
        self.unbalanced.extend(
            disks
                .iter()
                .map(|d| [d.applied.x().f64(), d.applied.y().f64()]),
        );
        let (mut sum_f, mut nf) = (0.0, 0usize);
        for (c, o) in self.w.contacts().iter().zip(self.w.interactions()) {
            let (fx, fy) = (o.force.x().f64(), o.force.y().f64());
            if fx == 0.0 && fy == 0.0 {
                continue;
            }
            let (i, j) = (c.i as usize, c.j as usize);
            self.unbalanced[i][0] += fx;
            self.unbalanced[i][1] += fy;
            self.unbalanced[j][0] -= fx;
            self.unbalanced[j][1] -= fy;
            sum_f += fx.hypot(fy);
            nf += 1;
        }
        for wc in self.w.wall_contacts() {
            let (fx, fy) = (wc.force.x().f64(), wc.force.y().f64());
            if fx == 0.0 && fy == 0.0 {
                continue;
            }
            self.unbalanced[wc.i as usize][0] += fx;
            self.unbalanced[wc.i as usize][1] += fy;
            sum_f += fx.hypot(fy);
            nf += 1;
        }
        let (mut sum_u, mut nd) = (0.0, 0usize);
        for (u, d) in self.unbalanced.iter().zip(disks) {
            if d.inv_mass > R::ZERO {
                sum_u += u[0].hypot(u[1]);
                nd += 1;
            }
        }
        if nf == 0 || nd == 0 || sum_f == 0.0 {
            return 0.0;
        }
        (sum_u / nd as f64) / (sum_f / nf as f64)
    }

    fn take_snapshot(&mut self, strain: f64, events: &mut impl FnMut(Event)) {
        let s = snapshot(&self.w, strain);
        self.st.snapshot_times.push(s.time);
        events(Event::Snapshot(self.st.snapshot_times.len() - 1, s));
    }

    /// Records a curve point; returns the stop rule that ends the run, if one does.
    fn record(&mut self, events: &mut impl FnMut(Event)) -> Result<Option<Stop>> {
        // Each point is the mean over the steps since the last one (a gauge's averaging
        // window), so that one step's rattle at a failure event does not stand for the curve.
        let m = std::mem::take(&mut self.st.meter);
        let k = m.count.max(1) as f64;
        let (s1, s3, ea) = (m.s1 / k, m.s3 / k, m.ea / k);
        let wdt = m.width / k;
        let (width, w0) = (self.width, self.st.w0);
        // Confined, the side walls are the specimen's sides; unconfined, a gauge over the
        // middle half of the specimen reads the lateral strain from the disks themselves.
        let el = match (&self.st.gauge, self.unconfined) {
            (Some(g), true) => g.strain(&self.w),
            _ => (w0 - wdt) / w0,
        };
        let s3 = if self.unconfined { 0.0 } else { s3 };
        let s1 = if self.unconfined {
            s1 * wdt / width
        } else {
            s1
        };
        let ev = 1.0 - (1.0 - ea) * (1.0 - el);
        if !(s1.is_finite() && s3.is_finite() && ea.is_finite() && el.is_finite()) {
            return Err(self.unstable(super::Symptom::Divergence(
                "a non-finite stress or strain".into(),
            )));
        }
        // No point enters the curve unless the state it comes from passes the check.
        self.check()?;
        let t = measure::bonds(&self.w);
        let p = CurvePoint {
            axial_strain: ea,
            lateral_strain: el,
            volumetric_strain: ev,
            sigma1: s1,
            sigma3: s3,
            broken_tension: t.tension,
            broken_shear: t.shear,
        };
        self.st.curve.push(p);
        events(Event::Point(ea, self.cfg.max_strain, p.q()));
        // A cycle's branches are not the envelope: they set no peak and stop nothing.
        match self.st.phase {
            Phase::Unloading { from } => {
                if ea <= from - self.cfg.cycles.unload_by {
                    self.st.phase = Phase::Reloading { to: from };
                }
                return Ok(None);
            }
            Phase::Reloading { to } => {
                if ea >= to {
                    self.st.phase = Phase::Loading;
                }
                return Ok(None);
            }
            _ => {}
        }
        if let Some(&at) = self.cfg.cycles.starts().get(self.st.cycles_begun) {
            if ea >= at {
                self.st.phase = Phase::Unloading { from: ea };
                self.st.cycles_begun += 1;
            }
        }
        if p.q() > self.st.peak_q {
            self.st.peak_q = p.q();
            self.st.peak_strain = ea;
        }
        // Without --snapshots none is taken (the first point would otherwise match 0).
        if self.cfg.snapshots > 0 && ea >= self.st.next_snap {
            self.take_snapshot(ea, events);
            self.st.next_snap += self.snap_every;
        }
        if ea >= self.cfg.max_strain {
            return Ok(Some(Stop::MaxStrain));
        }
        // A peak counts once the curve has stayed below it for POST_PEAK_STRAIN of axial
        // strain: at the start of loading q is noise around 0 and must not look like a fall.
        let (peak_q, peak_strain) = (self.st.peak_q, self.st.peak_strain);
        let confirmed = ea >= peak_strain + POST_PEAK_STRAIN && peak_q > 0.0;
        if confirmed && self.controls.stop_at_peak {
            return Ok(Some(Stop::Peak));
        }
        let past_peak = self.controls.post_peak_stop && confirmed;
        if past_peak && p.q() < 0.3 * peak_q {
            return Ok(Some(Stop::Fell));
        }
        if past_peak && ea >= 2.0 * peak_strain + 0.005 {
            return Ok(Some(Stop::Far));
        }
        Ok(None)
    }

    /// The stability check: finite state, every disk in front of every wall (a disk behind one
    /// has passed through it), no more energy held than was put in, and a time step within the
    /// stability limit of the current contacts.
    fn check(&mut self) -> Result<()> {
        match self.instability() {
            Some(what) => Err(self.unstable(what)),
            None => {
                self.st.checked_step = self.w.steps();
                Ok(())
            }
        }
    }

    /// What is wrong with the state now, if anything (see [`Test::check`]).
    fn instability(&mut self) -> Option<super::Symptom> {
        let names = ["bottom platen", "right wall", "top platen", "left wall"];
        super::instability(&mut self.w, self.dt, self.st.energy0, self.st.work, &names)
    }

    /// Marks the run unstable and builds the error: the step, what was seen, the likely cause
    /// and the fix, and where the valid outputs end.
    fn unstable(&mut self, what: super::Symptom) -> CliError {
        let step = self.w.steps();
        let phase = match self.st.phase {
            Phase::Consolidating { .. } => "consolidation",
            _ => "loading",
        };
        let ends = match self.st.curve.last() {
            Some(p) => format!(
                "The outputs keep the {} curve points up to axial strain {:.5}; the last passed check was at step {}",
                self.st.curve.len(),
                p.axial_strain,
                self.st.checked_step
            ),
            None => format!(
                "No curve point was recorded (the last passed check was at step {})",
                self.st.checked_step
            ),
        };
        let msg = super::unstable_message(
            step,
            phase,
            &what,
            self.dt,
            self.controls.dt_safety,
            "--strain-rate",
            &ends,
        );
        self.st.phase = Phase::Unstable(msg.clone());
        CliError::Unstable(msg)
    }

    /// What the test has produced so far (all of it once [`Test::done`]). Snapshots are
    /// delivered by [`Event::Snapshot`] and are not repeated here.
    pub fn result(&self) -> TriaxialResult {
        TriaxialResult {
            curve: self.st.curve.clone(),
            particles: self.particles,
            bonds: self.st.bonds,
            steps: self.w.steps(),
            dt: self.dt,
            consolidation_steps: self.st.consolidation_steps,
            snapshots: Vec::new(),
            stop_reason: match &self.st.phase {
                Phase::Done(s) => s.text(),
                Phase::Unstable(_) => "unstable",
                _ => "interrupted",
            },
        }
    }

    /// Simulated times of the snapshots taken so far (for the `.pvd` series).
    pub fn snapshot_times(&self) -> &[f64] {
        &self.st.snapshot_times
    }
}

impl<R: Real, E: EffectSet<R>> crate::state::Checkpointed for Test<R, E> {
    fn world_bytes(&self) -> Result<Vec<u8>> {
        crate::state::world_bytes(&self.w)
    }
    fn driver_bytes(&self) -> Result<Vec<u8>> {
        crate::state::encode(&self.st)
    }
}

impl<R: Real, E: EffectSet<R>> crate::state::Stepper for Test<R, E> {
    type Event = Event;
    fn done(&self) -> bool {
        Test::done(self)
    }
    fn steps(&self) -> u64 {
        Test::steps(self)
    }
    fn tick(&mut self, events: &mut impl FnMut(Event)) -> Result<()> {
        Test::tick(self, events)
    }
}

/// Runs the test; `progress(strain, max_strain, q)` is called at every curve point.
pub fn run<R: Real>(
    spec: &Specimen,
    model: &Model,
    cfg: &TriaxialConfig,
    progress: impl FnMut(f64, f64, f64),
) -> Result<TriaxialResult> {
    run_with::<R>(spec, model, cfg, true, progress)
}

/// [`run`] with the run controls `controls` (stop rules, time-step safety factor).
pub fn run_controlled<R: Real>(
    spec: &Specimen,
    model: &Model,
    cfg: &TriaxialConfig,
    controls: Controls,
    progress: impl FnMut(f64, f64, f64),
) -> Result<TriaxialResult> {
    struct Go<'a, P> {
        spec: &'a Specimen,
        model: &'a Model,
        cfg: &'a TriaxialConfig,
        controls: Controls,
        progress: P,
    }
    impl<R: Real, P: FnMut(f64, f64, f64)> WithLaw<R> for Go<'_, P> {
        type Out = Result<TriaxialResult>;
        fn run<E: EffectSet<R>>(self) -> Self::Out {
            run_effect_controlled::<R, E>(
                self.spec,
                self.model,
                self.cfg,
                self.controls,
                self.progress,
            )
        }
    }
    let go = Go {
        spec,
        model,
        cfg,
        controls,
        progress,
    };
    dem_core::law::effects::dispatch::<R, _>(&model.effects, go)
}

/// [`run`], with the post-peak stop rules optional (see [`Controls::post_peak_stop`]).
/// The law's effect type is chosen once, from the model's effect values.
pub fn run_with<R: Real>(
    spec: &Specimen,
    model: &Model,
    cfg: &TriaxialConfig,
    post_peak_stop: bool,
    progress: impl FnMut(f64, f64, f64),
) -> Result<TriaxialResult> {
    let controls = Controls {
        post_peak_stop,
        ..Controls::default()
    };
    run_controlled::<R>(spec, model, cfg, controls, progress)
}

/// [`run_controlled`] with the effect type `E`.
fn run_effect_controlled<R: Real, E: EffectSet<R>>(
    spec: &Specimen,
    model: &Model,
    cfg: &TriaxialConfig,
    controls: Controls,
    mut progress: impl FnMut(f64, f64, f64),
) -> Result<TriaxialResult> {
    let mut t = Test::<R, E>::new(spec, model, cfg, controls)?;
    let mut snapshots = Vec::new();
    let mut events = |e: Event| match e {
        Event::Point(e, max, q) => progress(e, max, q),
        Event::Snapshot(_, s) => snapshots.push(s),
    };
    while !t.done() {
        t.tick(&mut events)?;
    }
    let mut r = t.result();
    r.snapshots = snapshots;
    Ok(r)
}
