//! Model against measurement: stages of a measured curve, strain-aligned errors per stage, and
//! the runner that puts a model through the test a measurement describes (docs/compare.md).
//!
//! Stages are defined on the measured loading envelope, with q0 its first deviatoric stress and
//! qp its largest, and "level f" meaning q0 + f (qp - q0):
//! `elastic` up to the first point at level 0.5 (the span of the secant modulus),
//! `pre_peak` on to the first point at level 0.95, `peak` on to the first point after the peak
//! below level 0.95, `residual` the last 10 % of the points (those `residual_deviatoric_mpa`
//! averages) when they lie after the peak stage, and `post_peak` what lies between.
//!
//! Alignment: in `elastic` and `pre_peak` the model is read at the measured axial strain. From
//! the peak stage on it is read at the measured strain plus the difference of the two peak
//! strains, so that a peak reached early or late (a stiffness error, already counted before
//! the peak and in `peak_strain_error_pct`) is not counted again in every later stage, and the
//! later stages judge the strength and the softening themselves.

pub mod campaign;
pub mod peak;
pub mod report;
pub mod twhc;

use crate::error::{CliError, Result};
use crate::lab::triaxial::{self, summarise, CurvePoint, TriaxialConfig, TriaxialResult};
use crate::lab::Precision;
use crate::model::Model;
use crate::specimen::Specimen;
use campaign::{CurveTest, Measured, Property, TwhcTest};

/// Stage names, in curve order.
pub const STAGES: [&str; 5] = ["elastic", "pre_peak", "peak", "post_peak", "residual"];

/// Index of each measured point's stage in [`STAGES`].
pub fn stages(q: &[f64]) -> Vec<usize> {
    let n = q.len();
    if n == 0 {
        return Vec::new();
    }
    let ip = peak_index(q);
    let (q0, qp) = (q[0], q[ip]);
    let level = |f: f64| q0 + f * (qp - q0);
    let first_at = |f: f64| (0..=ip).find(|&i| q[i] >= level(f)).unwrap_or(ip);
    let i50 = first_at(0.5);
    let i95 = first_at(0.95).max(i50);
    let i_down = (ip..n).find(|&i| q[i] < level(0.95)).unwrap_or(n);
    let i_res = (n - (n / 10).max(1)).max(i_down);
    (0..n)
        .map(|i| match i {
            i if i < i50 => 0,
            i if i < i95 => 1,
            i if i < i_down => 2,
            i if i < i_res => 3,
            _ => 4,
        })
        .collect()
}

/// Index of the largest value (the first, when several are equal).
pub fn peak_index(q: &[f64]) -> usize {
    let mut ip = 0;
    for (i, &x) in q.iter().enumerate() {
        if x > q[ip] {
            ip = i;
        }
    }
    ip
}

/// Linear interpolation of `(x, y)` (x increasing) at `x`, holding the end values outside.
pub fn interpolate(xs: &[f64], ys: &[f64], x: f64) -> f64 {
    let n = xs.len();
    if n == 0 {
        return 0.0;
    }
    if x <= xs[0] {
        return ys[0];
    }
    if x >= xs[n - 1] {
        return ys[n - 1];
    }
    let k = xs.partition_point(|&v| v <= x);
    let (x0, x1, y0, y1) = (xs[k - 1], xs[k], ys[k - 1], ys[k]);
    if x1 > x0 {
        y0 + (y1 - y0) * (x - x0) / (x1 - x0)
    } else {
        y1
    }
}

/// The mean of replica curves (the same test on specimens packed with different seeds), at
/// the first curve's axial strains: the micro-model's expected curve, which is what a lab
/// specimen of millions of grains measures, rather than one coarse packing's. Each other
/// curve is interpolated linearly (held at its ends). The bond-break counts are the rounded
/// means.
pub fn mean_curve(curves: &[Vec<CurvePoint>]) -> Vec<CurvePoint> {
    let Some(first) = curves.first() else {
        return Vec::new();
    };
    if curves.len() == 1 {
        return first.clone();
    }
    let k = curves.len() as f64;
    let axes: Vec<Vec<f64>> = curves
        .iter()
        .map(|c| c.iter().map(|p| p.axial_strain).collect())
        .collect();
    let fields: [fn(&CurvePoint) -> f64; 6] = [
        |p| p.lateral_strain,
        |p| p.volumetric_strain,
        |p| p.sigma1,
        |p| p.sigma3,
        |p| p.broken_tension as f64,
        |p| p.broken_shear as f64,
    ];
    let values: Vec<Vec<Vec<f64>>> = curves
        .iter()
        .map(|c| fields.iter().map(|&f| c.iter().map(f).collect()).collect())
        .collect();
    first
        .iter()
        .map(|p| {
            let mut m = [0.0f64; 6];
            for (c, ax) in values.iter().zip(&axes) {
                for (j, v) in c.iter().enumerate() {
                    m[j] += if ax.is_empty() {
                        0.0
                    } else {
                        interpolate(ax, v, p.axial_strain)
                    };
                }
            }
            CurvePoint {
                axial_strain: p.axial_strain,
                lateral_strain: m[0] / k,
                volumetric_strain: m[1] / k,
                sigma1: m[2] / k,
                sigma3: m[3] / k,
                broken_tension: (m[4] / k).round() as usize,
                broken_shear: (m[5] / k).round() as usize,
            }
        })
        .collect()
}

/// A measured value, the model's, and their difference.
#[derive(Debug, Clone, Copy, PartialEq, serde::Serialize)]
pub struct Pair {
    /// Measured.
    pub measured: f64,
    /// Model.
    pub model: f64,
    /// (model - measured) / measured in per cent; `None` when the measured value is 0.
    pub error_pct: Option<f64>,
}

impl Pair {
    /// A pair; non-finite inputs become 0 so that no NaN reaches an output.
    pub fn new(measured: f64, model: f64) -> Self {
        let fin = |x: f64| if x.is_finite() { x } else { 0.0 };
        let (a, b) = (fin(measured), fin(model));
        Pair {
            measured: a,
            model: b,
            error_pct: (a != 0.0).then(|| 100.0 * (b - a) / a.abs()),
        }
    }

    /// The pair scaled to interface units.
    pub fn scaled(self, f: f64) -> Self {
        Pair {
            measured: self.measured * f,
            model: self.model * f,
            error_pct: self.error_pct,
        }
    }
}

/// A measured curve compared with the model's.
#[derive(Debug, Clone)]
pub struct CurveComparison {
    /// RMS of (model - measured) q over each stage, divided by the measured peak; `None` for
    /// a stage with no points.
    pub stage_errors: [Option<f64>; 5],
    /// Points in each stage.
    pub stage_points: [usize; 5],
    /// Stage of each measured point.
    pub stage_of: Vec<usize>,
    /// The same RMS over every point.
    pub error: f64,
    /// Model q at each measured point as aligned (Pa).
    pub aligned: Vec<f64>,
    /// Model peak strain minus measured peak strain (the shift from the peak stage on).
    pub peak_shift: f64,
    /// Peak deviatoric stress, Pa.
    pub peak: Pair,
    /// Axial strain at peak.
    pub strain_at_peak: Pair,
    /// Secant Young's modulus at 50 % of the peak, Pa.
    pub modulus: Pair,
    /// Poisson's ratio at the same point, when the measurement has lateral strain.
    pub poisson: Option<Pair>,
}

/// Compares a measured curve with a model curve that covers at least its strain range; a
/// measured curve whose peak was not reached has its peak and later stages left out
/// (compare's and calibrate's error, issue 28).
pub fn compare_curve(m: &CurveTest, model: &[CurvePoint]) -> CurveComparison {
    let mut c = compare_curve_whole(m, model);
    peak::leave_out_unreached(m, &mut c);
    c
}

/// [`compare_curve`] over every stage, reached peak or not: diagnose's pointwise score, whose
/// own features flag a missing peak instead (leaving the stages out there moved its baseline
/// and turned the shifted rolling campaign's decision to `undecided`).
pub fn compare_curve_whole(m: &CurveTest, model: &[CurvePoint]) -> CurveComparison {
    let me: Vec<f64> = model.iter().map(|p| p.axial_strain).collect();
    let mq: Vec<f64> = model.iter().map(|p| p.q()).collect();
    let stage_of = stages(&m.q);
    let ip = peak_index(&m.q);
    let qp = m.q[ip];
    // The model's peak within the measured strain range (the run goes a little further so
    // that the shifted post-peak stages have model points to read).
    let last = *m.strain.last().unwrap_or(&0.0);
    let in_range = me.partition_point(|&e| e <= last).max(1).min(me.len());
    let ipm = peak_index(&mq[..in_range]);
    let model_peak_strain = me.get(ipm).copied().unwrap_or(0.0);
    let peak_shift = model_peak_strain - m.strain[ip];
    let aligned: Vec<f64> = m
        .strain
        .iter()
        .zip(&stage_of)
        .map(|(&e, &s)| {
            let at = if s >= 2 { e + peak_shift } else { e };
            interpolate(&me, &mq, at)
        })
        .collect();
    let scale = if qp.abs() > 0.0 { qp.abs() } else { 1.0 };
    let mut sums = [0.0f64; 5];
    let mut counts = [0usize; 5];
    for ((&a, &q), &s) in aligned.iter().zip(&m.q).zip(&stage_of) {
        let d = (a - q) / scale;
        sums[s] += d * d;
        counts[s] += 1;
    }
    let mut stage_errors = [None; 5];
    for s in 0..5 {
        if counts[s] > 0 {
            stage_errors[s] = Some((sums[s] / counts[s] as f64).sqrt());
        }
    }
    let n: usize = counts.iter().sum();
    let error = (sums.iter().sum::<f64>() / n.max(1) as f64).sqrt();
    // The plain figures, from the same summary as summary.json on both curves.
    let as_points = |lat: Option<&Vec<f64>>| -> Vec<CurvePoint> {
        m.strain
            .iter()
            .enumerate()
            .map(|(i, &e)| {
                let el = lat.map_or(0.0, |l| l[i]);
                CurvePoint {
                    axial_strain: e,
                    lateral_strain: el,
                    volumetric_strain: 1.0 - (1.0 - e) * (1.0 - el),
                    sigma1: m.q[i] + m.confining,
                    sigma3: m.confining,
                    broken_tension: 0,
                    broken_shear: 0,
                }
            })
            .collect()
    };
    let ms = summarise(&as_points(m.lateral.as_ref()));
    let ds = summarise(&model[..in_range]);
    CurveComparison {
        stage_errors,
        stage_points: counts,
        stage_of,
        error: if error.is_finite() { error } else { 0.0 },
        aligned,
        peak_shift,
        peak: Pair::new(ms.peak_q, ds.peak_q),
        strain_at_peak: Pair::new(ms.strain_at_peak, ds.strain_at_peak),
        modulus: Pair::new(ms.youngs_modulus, ds.youngs_modulus),
        poisson: m
            .lateral
            .as_ref()
            .map(|_| Pair::new(ms.poisson_ratio, ds.poisson_ratio)),
    }
}

/// How the model is run for a comparison or a sweep (SI).
#[derive(Debug, Clone, Copy, serde::Serialize, serde::Deserialize)]
pub struct RunSettings {
    /// Axial strain rate, 1/s.
    pub strain_rate: f64,
    /// Axial strain between curve points.
    pub output_every: f64,
    /// Precision of the kernel.
    pub precision: Precision,
    /// Seed of per-bond draws.
    pub seed: u64,
}

impl RunSettings {
    /// The settings of replica `k` (0 is these): the seed plus `k`, as its packing's, so
    /// each replica draws its own per-bond values.
    pub fn replica(&self, k: usize) -> RunSettings {
        RunSettings {
            seed: self.seed.wrapping_add(k as u64),
            ..*self
        }
    }
}

/// The settings a curve test runs with: its own strain rate, when the campaign gives one.
pub fn settings_for(t: &CurveTest, s: &RunSettings) -> RunSettings {
    RunSettings {
        strain_rate: t.strain_rate.unwrap_or(s.strain_rate),
        ..*s
    }
}

/// Runs one compression test single-threaded (tests run in parallel with each other), at
/// `confining` Pa up to `max_strain`, with or without the post-peak stop rules.
pub fn run_test(
    spec: &Specimen,
    model: &Model,
    s: &RunSettings,
    confining: f64,
    max_strain: f64,
    post_peak_stop: bool,
) -> Result<TriaxialResult> {
    let controls = triaxial::Controls {
        post_peak_stop,
        ..Default::default()
    };
    run_test_controlled(spec, model, s, confining, max_strain, controls)
}

/// [`run_test`] with the run controls `controls` (which stop rules apply).
pub fn run_test_controlled(
    spec: &Specimen,
    model: &Model,
    s: &RunSettings,
    confining: f64,
    max_strain: f64,
    controls: triaxial::Controls,
) -> Result<TriaxialResult> {
    let cfg = TriaxialConfig {
        confining,
        strain_rate: s.strain_rate,
        max_strain,
        output_every: s.output_every,
        threads: 1,
        seed: s.seed,
        snapshots: 0,
        cycles: Default::default(),
        loading: Default::default(),
    };
    let quiet = |_: f64, _: f64, _: f64| {};
    match s.precision {
        Precision::F32 => triaxial::run_controlled::<f32>(spec, model, &cfg, controls, quiet),
        Precision::F64 => triaxial::run_controlled::<f64>(spec, model, &cfg, controls, quiet),
    }
}

/// The axial strain a model run for `m` goes to: the measured range plus half the measured
/// peak strain, room for the peak-aligned stages of a model that peaks later.
pub fn model_max_strain(m: &CurveTest) -> f64 {
    let last = *m.strain.last().unwrap_or(&0.0);
    let peak = m.strain[peak_index(&m.q)].max(0.0);
    (last + 0.5 * peak).clamp(1e-4, 0.5)
}

/// What the model gave for one measured test.
pub enum Outcome {
    /// The run behind a measured curve.
    Curve(TriaxialResult),
    /// The run behind scalar properties (none when only the bulk density is measured).
    Scalar(Option<TriaxialResult>),
    /// The TWHC runs behind a measured convergence curve: their mean (pressure, convergence), SI.
    Twhc(Vec<f64>, Vec<f64>),
}

/// Refuses what a TWHC comparison cannot model, before anything runs: a confining stress
/// (the 2D annulus is loaded by its external pressure alone) and disks too coarse for the
/// hole (`rmin`, `rratio` in mm).
pub fn check_twhc(t: &TwhcTest, rmin: f64, rratio: f64) -> Result<()> {
    if t.confining != 0.0 {
        return Err(CliError::Input(format!(
            "{}:{}: column confining_mpa: {} MPa on twhc test {:?}: the 2D hollow cylinder is \
             loaded by pressure_mpa alone; accepted 0 or the column left out",
            t.origin.file,
            t.origin.line,
            t.confining / 1e6,
            t.name
        )));
    }
    twhc::check_resolution(&t.name, rmin, rratio)
}

/// Whether a campaign's comparison needs the model's curves past their peaks: a measured curve
/// with points after its peak stage begins falling (the `post_peak` and `residual` stages, and
/// the end of the `peak` stage), or a measured residual stress. `calibrate --stop-at-peak`
/// is refused then; `None` names nothing that does.
pub fn needs_post_peak(measured: &[Measured]) -> Option<String> {
    measured.iter().find_map(|m| match m {
        Measured::Curve(t) => {
            let ip = peak_index(&t.q);
            (ip + 1 < t.q.len()).then(|| format!("curve test {:?} (points after its peak)", t.name))
        }
        Measured::Scalar(t) => t
            .properties
            .iter()
            .any(|p| p.0 == Property::ResidualDeviatoric)
            .then(|| format!("test {:?} (residual_deviatoric_mpa)", t.name)),
        Measured::Twhc(_) => None,
    })
}

/// How many model runs [`crate::exec::campaign::run_campaign`] makes for `measured` on `replicas` specimens.
pub fn campaign_runs(measured: &[Measured], replicas: usize) -> usize {
    measured
        .iter()
        .filter(|m| match m {
            Measured::Scalar(t) => t.properties.iter().any(|p| p.0 != Property::BulkDensity),
            _ => true,
        })
        .count()
        * replicas
}

/// The mean porosity of the replica specimens (the bulk density the model reports).
pub fn mean_porosity(specs: &[Specimen]) -> f64 {
    specs.iter().map(|s| s.porosity).sum::<f64>() / specs.len().max(1) as f64
}

/// The comparison report of `outcomes` against `measured`, and with `plots` one SVG per
/// curve test (name, text).
pub fn build_report(
    measured: &[Measured],
    outcomes: &[Outcome],
    model: &Model,
    specs: &[Specimen],
    settings: serde_json::Value,
    plots: bool,
) -> Result<(report::Report, Vec<(String, String)>)> {
    let bulk_density = model.density * (1.0 - mean_porosity(specs));
    let mut tests = Vec::new();
    let mut svgs = Vec::new();
    for (k, (m, o)) in measured.iter().zip(outcomes).enumerate() {
        match (m, o) {
            (Measured::Curve(t), Outcome::Curve(r)) => {
                let c = compare_curve(t, &r.curve);
                let name = plots.then(|| report::plot_name(k, &t.name));
                if let Some(name) = &name {
                    svgs.push((name.clone(), report::curve_svg(t, &c, &r.curve)));
                }
                tests.push(report::curve_test(t, &c, name));
            }
            (Measured::Scalar(t), Outcome::Scalar(r)) => {
                let s = r.as_ref().map(|r| summarise(&r.curve));
                tests.push(report::scalar_test(t, |p| match (p, s) {
                    (Property::BulkDensity, _) => bulk_density,
                    (_, None) => 0.0,
                    (Property::PeakDeviatoric, Some(s)) => s.peak_q,
                    (Property::StrainAtPeak, Some(s)) => s.strain_at_peak,
                    (Property::YoungsModulus, Some(s)) => s.youngs_modulus,
                    (Property::PoissonRatio, Some(s)) => s.poisson_ratio,
                    (Property::ResidualDeviatoric, Some(s)) => s.residual_q,
                }));
            }
            (Measured::Twhc(t), Outcome::Twhc(p, c)) => {
                let cmp = twhc::compare(t, p, c);
                let name = plots.then(|| report::plot_name(k, &t.name));
                if let Some(name) = &name {
                    svgs.push((name.clone(), report::twhc_svg(t, &cmp, p, c)));
                }
                tests.push(report::twhc_test(t, &cmp, name));
            }
            _ => return Err(CliError::Other("internal: outcome of another test".into())),
        }
    }
    let mut rep = report::assemble(tests, settings);
    rep.notes.extend(peak::unreached_notes(measured));
    Ok((rep, svgs))
}

/// A curve point at axial strain `e`, deviatoric stress `q` (Pa) and lateral strain `lat`,
/// under 1 MPa confining: the unit tests' hand-made curves (compare's and diagnose's).
#[cfg(test)]
pub(crate) fn test_point(e: f64, q: f64, lat: f64) -> CurvePoint {
    CurvePoint {
        axial_strain: e,
        lateral_strain: lat,
        volumetric_strain: 1.0 - (1.0 - e) * (1.0 - lat),
        sigma1: q + 1e6,
        sigma3: 1e6,
        broken_tension: 0,
        broken_shear: 0,
    }
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn stages_follow_the_measured_curve() {
        // Rise to 10, fall to 4 and stay.
        let mut q: Vec<f64> = (0..=10).map(|i| i as f64).collect();
        q.extend([9.0, 7.0, 5.0, 4.0, 4.0, 4.0, 4.0, 4.0, 4.0, 4.0]);
        let s = stages(&q);
        assert_eq!(s[0], 0);
        assert_eq!(s[4], 0);
        assert_eq!(s[5], 1); // q = 5: level 0.5
        assert_eq!(s[9], 1);
        assert_eq!(s[10], 2); // the peak
        assert_eq!(s[11], 3); // 9 < 9.5: after the peak
        assert_eq!(*s.last().unwrap(), 4);
        assert!(s.windows(2).all(|w| w[1] >= w[0]));
    }

    #[test]
    fn interpolation_holds_the_ends() {
        let (x, y) = ([0.0, 1.0, 2.0], [0.0, 10.0, 30.0]);
        assert_eq!(interpolate(&x, &y, 0.5), 5.0);
        assert_eq!(interpolate(&x, &y, 1.5), 20.0);
        assert_eq!(interpolate(&x, &y, -1.0), 0.0);
        assert_eq!(interpolate(&x, &y, 3.0), 30.0);
    }

    use super::test_point as point;

    #[test]
    fn the_mean_of_two_linear_curves_sampled_apart_is_their_midline() {
        // q = 1e9 e and q = 3e9 e (lateral -0.2 e and -0.4 e), the second on other strains:
        // linear interpolation is exact on lines, so the mean is q = 2e9 e, lateral -0.3 e.
        let a: Vec<CurvePoint> = (0..11)
            .map(|i| point(1e-3 * i as f64, 1e9 * 1e-3 * i as f64, -0.2e-3 * i as f64))
            .collect();
        let b: Vec<CurvePoint> = (0..8)
            .map(|i| {
                let e = 1.5e-3 * i as f64;
                point(e, 3e9 * e, -0.4 * e)
            })
            .collect();
        let m = mean_curve(&[a.clone(), b]);
        assert_eq!(m.len(), a.len());
        for (p, q) in m.iter().zip(&a) {
            assert_eq!(p.axial_strain, q.axial_strain);
            assert!((p.q() - 2e9 * p.axial_strain).abs() < 1e-3, "{p:?}");
            assert!(
                (p.lateral_strain + 0.3 * p.axial_strain).abs() < 1e-15,
                "{p:?}"
            );
        }
        // One curve is its own mean.
        assert_eq!(mean_curve(std::slice::from_ref(&a)), a);
    }
}
