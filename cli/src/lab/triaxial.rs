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

use super::{add_box_walls, build_world, set_time_step, LabWorld};
use crate::error::{CliError, Result};
use crate::model::Model;
use crate::specimen::{Shape, Specimen};
use dem_core::measure;
use dem_core::prelude::*;

/// Settings of one compression test (SI).
#[derive(Debug, Clone, Copy)]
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
}

/// Seating stress of a UCS test's consolidation, Pa.
pub const SEATING_STRESS: f64 = 0.05e6;
/// Axial strain the curve must stay below its peak before the post-peak stop rules apply.
pub const POST_PEAK_STRAIN: f64 = 1e-3;
/// Axial strain over which the platens accelerate to full speed.
pub const RAMP_STRAIN: f64 = 2.5e-4;
/// Fraction of the force error the servo removes per step (PFC's 0.5).
const SERVO_ALPHA: f64 = 0.5;

/// One row of `curve.csv` (SI inside).
#[derive(Debug, Clone, Copy, PartialEq)]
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

/// Lateral strain from the disks of the middle half (in height) of the specimen: the slope of
/// horizontal displacement against initial horizontal position, by least squares. It is the
/// mean lateral strain of that region, insensitive to a few disks spalling off the sides.
struct LateralGauge {
    members: Vec<(usize, f64)>,
    mean_x: f64,
    var_x: f64,
}

impl LateralGauge {
    fn new<R: Real>(w: &LabWorld<R>, height: f64) -> Self {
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
    fn strain<R: Real>(&self, w: &LabWorld<R>) -> f64 {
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
#[derive(Default)]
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
/// a standing error.
struct Frame {
    kn: f64,
    vmax: f64,
    integral: [f64; 4],
}

/// Per-step gain of the servo's integral part.
const SERVO_INTEGRAL: f64 = 2e-3;

impl Frame {
    /// Servo velocity of wall `k` (along its inward normal) for a target stress.
    fn servo<R: Real>(
        &mut self,
        w: &LabWorld<R>,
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
            self.integral[k] = 0.0;
            return self.vmax;
        }
        let p = SERVO_ALPHA * err / (self.kn * contacts as f64 * dt);
        self.integral[k] = (self.integral[k] + SERVO_INTEGRAL * p).clamp(-self.vmax, self.vmax);
        (p + self.integral[k]).clamp(-self.vmax, self.vmax)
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

fn wall_contact_counts<R: Real>(w: &LabWorld<R>) -> [usize; 4] {
    let mut n = [0; 4];
    for wc in w.wall_contacts() {
        if wc.force.x() != R::ZERO || wc.force.y() != R::ZERO {
            n[wc.wall as usize] += 1;
        }
    }
    n
}

fn stresses<R: Real>(w: &LabWorld<R>) -> (f64, f64, f64, f64) {
    let walls = w.walls();
    let width = walls[RIGHT].a.x().f64() - walls[LEFT].a.x().f64();
    let height = walls[TOP].a.y().f64() - walls[BOTTOM].a.y().f64();
    let s1 = 0.5 * (walls[BOTTOM].force.y().f64().abs() + walls[TOP].force.y().f64().abs()) / width;
    let s3 =
        0.5 * (walls[LEFT].force.x().f64().abs() + walls[RIGHT].force.x().f64().abs()) / height;
    (s1, s3, width, height)
}

fn snapshot<R: Real>(w: &LabWorld<R>, axial_strain: f64) -> Snapshot {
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

/// Runs the test; `progress(strain, max_strain, q)` is called at every curve point.
pub fn run<R: Real>(
    spec: &Specimen,
    model: &Model,
    cfg: &TriaxialConfig,
    progress: impl FnMut(f64, f64, f64),
) -> Result<TriaxialResult> {
    run_with::<R>(spec, model, cfg, true, progress)
}

/// [`run`], with the post-peak stop rules optional: `dem-cli compare` runs the model over the
/// measured strain range whatever its own curve does. Up to where it stops, the curve is the
/// same point for point as [`run`]'s.
pub fn run_with<R: Real>(
    spec: &Specimen,
    model: &Model,
    cfg: &TriaxialConfig,
    post_peak_stop: bool,
    mut progress: impl FnMut(f64, f64, f64),
) -> Result<TriaxialResult> {
    let Shape::Rectangle { width, height } = spec.shape else {
        return Err(CliError::Input(
            "a compression test needs a rectangular specimen (this one is an annulus)".into(),
        ));
    };
    let (width, height) = (width * 1e-3, height * 1e-3);
    let mut w = build_world::<R>(spec, model, cfg.threads, cfg.seed)?;
    let bonds = measure::bonds(&w).intact;
    let params = model.wall_params::<R>(0.0);
    add_box_walls(&mut w, width, height, params)?;
    set_time_step(&mut w, model)?;
    let dt = w.config.dt.f64();
    let platen_v = cfg.strain_rate * height / 2.0;
    let mut frame = Frame {
        kn: params.kn.f64(),
        vmax: (10.0 * platen_v).max(0.05),
        integral: [0.0; 4],
    };
    let unstable = |w: &LabWorld<R>, what: &str| {
        CliError::Unstable(format!(
            "the run became unstable at step {}: {what}. Likely cause: a time step too large for the stiffness \
             (dt = {dt:.3e} s) or a loading rate far too high; lower --strain-rate or raise density",
            w.steps()
        ))
    };

    // Consolidation: all four walls to the isotropic stress.
    let iso = cfg.confining.max(SEATING_STRESS);
    let mut settled = 0;
    for _ in 0..200_000 {
        let n = wall_contact_counts(&w);
        for (k, &contacts) in n.iter().enumerate() {
            let v = frame.servo(&w, k, iso, contacts, dt);
            w.walls_mut()[k].vel = inward::<R>(k, v);
        }
        w.step()?;
        let (s1, s3, _, _) = stresses(&w);
        if !(s1.is_finite() && s3.is_finite()) {
            return Err(unstable(&w, "non-finite wall stress during consolidation"));
        }
        let ok = (s1 - iso).abs() <= 0.01 * iso && (s3 - iso).abs() <= 0.01 * iso;
        settled = if ok { settled + 1 } else { 0 };
        if settled >= 200 {
            break;
        }
    }
    let consolidation_steps = w.steps();
    let unconfined = cfg.confining == 0.0;
    if unconfined {
        // A UCS specimen stands free: the side walls step far away and are not servoed again.
        let far = 10.0 * width;
        w.walls_mut()[LEFT].translate(point::<R>(-far, 0.0));
        w.walls_mut()[RIGHT].translate(point::<R>(far, 0.0));
        for k in [LEFT, RIGHT] {
            w.walls_mut()[k].vel = point::<R>(0.0, 0.0);
        }
    }
    let gauge = LateralGauge::new(&w, height);

    // Loading.
    let (_, _, w0, h0) = stresses(&w);
    let ramp_steps = (2.0 * RAMP_STRAIN / (cfg.strain_rate * dt)).max(1.0);
    let steps_per_point = ((cfg.output_every / (cfg.strain_rate * dt)).ceil() as u64).max(1);
    let mut curve: Vec<CurvePoint> = Vec::new();
    let mut snapshots = Vec::new();
    let snap_every = if cfg.snapshots > 0 {
        cfg.max_strain / cfg.snapshots as f64
    } else {
        f64::INFINITY
    };
    let mut next_snap = 0.0;
    let (mut peak_q, mut peak_strain) = (f64::MIN, 0.0);
    let stop_reason;
    let mut since = 0u64;
    let mut meter = Meter::default();
    {
        let (s1, s3, wdt, hgt) = stresses(&w);
        meter.add(s1, s3, (h0 - hgt) / h0, wdt);
    }
    loop {
        if since == 0 {
            // Each point is the mean over the steps since the last one (a gauge's averaging
            // window), so that one step's rattle at a failure event does not stand for the curve.
            let k = meter.count.max(1) as f64;
            let (s1, s3, ea) = (meter.s1 / k, meter.s3 / k, meter.ea / k);
            let wdt = meter.width / k;
            meter = Meter::default();
            // Confined, the side walls are the specimen's sides; unconfined, a gauge over the
            // middle half of the specimen reads the lateral strain from the disks themselves.
            let el = if unconfined {
                gauge.strain(&w)
            } else {
                (w0 - wdt) / w0
            };
            let s3 = if unconfined { 0.0 } else { s3 };
            let s1 = if unconfined { s1 * wdt / width } else { s1 };
            let ev = 1.0 - (1.0 - ea) * (1.0 - el);
            if !(s1.is_finite() && s3.is_finite() && ea.is_finite() && el.is_finite()) {
                return Err(unstable(&w, "non-finite stress or strain"));
            }
            let t = measure::bonds(&w);
            let p = CurvePoint {
                axial_strain: ea,
                lateral_strain: el,
                volumetric_strain: ev,
                sigma1: s1,
                sigma3: s3,
                broken_tension: t.tension,
                broken_shear: t.shear,
            };
            curve.push(p);
            progress(ea, cfg.max_strain, p.q());
            if p.q() > peak_q {
                peak_q = p.q();
                peak_strain = ea;
            }
            if ea >= next_snap {
                snapshots.push(snapshot(&w, ea));
                next_snap += snap_every;
            }
            if ea >= cfg.max_strain {
                stop_reason = "reached --max-strain";
                break;
            }
            // A peak counts once the curve has stayed below it for POST_PEAK_STRAIN of axial
            // strain: at the start of loading q is noise around 0 and must not look like a fall.
            let past_peak = post_peak_stop && ea >= peak_strain + POST_PEAK_STRAIN && peak_q > 0.0;
            if past_peak && p.q() < 0.3 * peak_q {
                stop_reason = "post-peak: q fell below 30 % of the peak";
                break;
            }
            if past_peak && ea >= 2.0 * peak_strain + 0.005 {
                stop_reason = "post-peak: strain reached twice the strain at peak plus 0.5 %";
                break;
            }
        }
        let n = wall_contact_counts(&w);
        // The platens accelerate smoothly: a sudden start sends a stress wave of rho c v
        // through the specimen that a quasi-static test must not see.
        let ramp = ((w.steps() - consolidation_steps) as f64 / ramp_steps).min(1.0);
        w.walls_mut()[BOTTOM].vel = inward::<R>(BOTTOM, platen_v * ramp);
        w.walls_mut()[TOP].vel = inward::<R>(TOP, platen_v * ramp);
        if !unconfined {
            for k in [LEFT, RIGHT] {
                let v = frame.servo(&w, k, cfg.confining, n[k], dt);
                w.walls_mut()[k].vel = inward::<R>(k, v);
            }
        }
        w.step()?;
        let (s1, s3, wdt, hgt) = stresses(&w);
        meter.add(s1, s3, (h0 - hgt) / h0, wdt);
        since = (since + 1) % steps_per_point;
    }
    if cfg.snapshots > 0 {
        snapshots.push(snapshot(&w, curve.last().map_or(0.0, |p| p.axial_strain)));
    }
    Ok(TriaxialResult {
        curve,
        particles: spec.disks.len(),
        bonds,
        steps: w.steps(),
        dt,
        consolidation_steps,
        snapshots,
        stop_reason,
    })
}
