//! Borehole convergence against measurement: the stages of a measured TWHC curve, the model's
//! convergence read at the measured pressures, and the annulus runs behind it
//! (docs/compare.md, "TWHC tests").
//!
//! Lab data carry no bond counts, so the onset of failure is read off the curve alone, the
//! same way on the measurement and on the model: the elastic line is fitted over
//! [`FIT_WINDOW`] of the measured largest pressure, and failure is the first point past the
//! window whose convergence exceeds [`FAILURE_FACTOR`] times the line (the factor the TWHC
//! driver uses, docs/twhc.md). Stages, by pressure: `elastic` up to the end of the fitting
//! window, `pre_peak` on to the measured failure pressure, `post_peak` from there (the hole
//! closing ever faster); a pressure ramp has no peak or residual stage of its own.

use super::campaign::{Measured, TwhcTest};
use super::{interpolate, Pair, RunSettings};
use crate::args::{PackingArgs, RunArgs, SpecimenArgs};
use crate::error::{CliError, Result};
use crate::lab::twhc::{annulus_from_block, fit_line, mean_diameter, run_annulus};
use crate::lab::twhc::{TwhcConfig, TwhcPoint, DEFAULT_OUTPUT_EVERY, DEFAULT_PRESSURE_RATE};
use crate::lab::twhc::{FAILURE_FACTOR, MIN_HOLE_DIAMETERS};
use crate::model::Model;
use crate::specimen::{Shape, Specimen};
use std::path::PathBuf;

/// Outer diameter of the modelled hollow cylinder, mm (the reference study's specimen).
pub const OUTER_MM: f64 = 63.5;
/// Its borehole diameter, mm.
pub const BOREHOLE_MM: f64 = 15.0;
/// Share of the measured largest pressure over which the elastic line is fitted: from the
/// bedding-in at the start to well below the damage that precedes failure (in dem's own runs
/// the first 0.5 % of the bonds break at about 40 % of the failure pressure).
pub const FIT_WINDOW: (f64, f64) = (0.05, 0.3);

/// The elastic line and the onset of failure read off a curve of convergence against pressure.
#[derive(Debug, Clone, Copy, PartialEq)]
pub struct CurveOnset {
    /// Elastic convergence per pressure, m/Pa (0 when the window holds under two points).
    pub slope: f64,
    /// The line's convergence at zero pressure, m.
    pub intercept: f64,
    /// Index of the onset of failure, if the curve reaches it.
    pub failure: Option<usize>,
}

/// The onset of failure on `(pressure, convergence)`, with the fitting window taken from
/// `p_ref` (the measured largest pressure, for the model's curve too, so both are read alike).
pub fn curve_onset(pressure: &[f64], convergence: &[f64], p_ref: f64) -> CurveOnset {
    let (lo, hi) = (FIT_WINDOW.0 * p_ref, FIT_WINDOW.1 * p_ref);
    let pts = window(pressure, convergence, lo, hi);
    let Some((c, s)) = fit_line(&pts).filter(|l| l.1 > 0.0) else {
        return CurveOnset {
            slope: 0.0,
            intercept: 0.0,
            failure: None,
        };
    };
    CurveOnset {
        slope: s,
        intercept: c,
        failure: failure_past(pressure, convergence, hi, (c, s)),
    }
}

/// The points of `(pressure, convergence)` with the pressure in `[lo, hi]`.
pub fn window(pressure: &[f64], convergence: &[f64], lo: f64, hi: f64) -> Vec<(f64, f64)> {
    pressure
        .iter()
        .zip(convergence)
        .filter(|(&p, _)| p >= lo && p <= hi)
        .map(|(&p, &c)| (p, c))
        .collect()
}

/// The first point past `hi` whose convergence exceeds [`FAILURE_FACTOR`] times the elastic
/// line `(intercept, slope)`: the onset of failure.
pub fn failure_past(
    pressure: &[f64],
    convergence: &[f64],
    hi: f64,
    (c, s): (f64, f64),
) -> Option<usize> {
    pressure
        .iter()
        .zip(convergence)
        .position(|(&p, &v)| p > hi && v > FAILURE_FACTOR * (c + s * p))
}

/// Stage of each measured point in [`super::STAGES`] (0 elastic, 1 pre_peak, 3 post_peak).
pub fn stages(t: &TwhcTest) -> Vec<usize> {
    let p_max = largest(&t.pressure);
    stages_with(t, p_max, &curve_onset(&t.pressure, &t.convergence, p_max))
}

fn largest(v: &[f64]) -> f64 {
    v.iter().cloned().fold(0.0, f64::max)
}

/// [`stages`] from the measured curve's onset `o` and largest pressure `p_max`.
fn stages_with(t: &TwhcTest, p_max: f64, o: &CurveOnset) -> Vec<usize> {
    let hi = FIT_WINDOW.1 * p_max;
    let pf = o.failure.map_or(f64::INFINITY, |k| t.pressure[k]);
    t.pressure
        .iter()
        .map(|&p| match p {
            p if p <= hi => 0,
            p if p < pf => 1,
            _ => 3,
        })
        .collect()
}

/// A measured TWHC curve compared with the model's.
#[derive(Debug, Clone)]
pub struct TwhcComparison {
    /// RMS of (model - measured) convergence over each stage, divided by the measured largest
    /// convergence; `None` for a stage with no points.
    pub stage_errors: [Option<f64>; 5],
    /// Points in each stage.
    pub stage_points: [usize; 5],
    /// The same RMS over every point.
    pub error: f64,
    /// Stage of each measured point.
    pub stage_of: Vec<usize>,
    /// Pressure at the onset of failure, Pa (each curve's largest pressure when it has none).
    pub failure_pressure: Pair,
    /// Elastic convergence per pressure, m/Pa.
    pub elastic_slope: Pair,
    /// Measured points above the model's largest pressure (compared with its last
    /// convergence: the model's run ended before them).
    pub beyond_model: usize,
}

/// Compares a measured TWHC curve with a model curve (`pressure`, `convergence`, SI).
pub fn compare(t: &TwhcTest, pressure: &[f64], convergence: &[f64]) -> TwhcComparison {
    let p_max = largest(&t.pressure);
    let c_max = largest(&t.convergence);
    let measured = curve_onset(&t.pressure, &t.convergence, p_max);
    let stage_of = stages_with(t, p_max, &measured);
    let model: Vec<f64> = t
        .pressure
        .iter()
        .map(|&p| interpolate(pressure, convergence, p))
        .collect();
    let model_top = pressure.last().copied().unwrap_or(0.0);
    let beyond_model = t.pressure.iter().filter(|&&p| p > model_top).count();
    let scale = if c_max > 0.0 { c_max } else { 1.0 };
    let mut sums = [0.0; 5];
    let mut counts = [0usize; 5];
    let mut all = 0.0;
    for ((&m, &c), &s) in model.iter().zip(&t.convergence).zip(&stage_of) {
        let d = ((m - c) / scale).powi(2);
        sums[s] += d;
        counts[s] += 1;
        all += d;
    }
    let stage_errors =
        core::array::from_fn(|k| (counts[k] > 0).then(|| (sums[k] / counts[k] as f64).sqrt()));
    let modelled = curve_onset(pressure, convergence, p_max);
    let pf = |o: &CurveOnset, p: &[f64]| o.failure.map_or(largest(p), |k| p[k]);
    TwhcComparison {
        stage_errors,
        stage_points: counts,
        error: (all / t.pressure.len().max(1) as f64).sqrt(),
        stage_of,
        failure_pressure: Pair::new(pf(&measured, &t.pressure), pf(&modelled, pressure)),
        elastic_slope: Pair::new(measured.slope, modelled.slope),
        beyond_model,
    }
}

/// Checks that the modelled borehole is at least [`MIN_HOLE_DIAMETERS`] disk diameters wide
/// at the specimens' resolution (`rmin`, `rratio`, mm), as `dem-cli twhc` does.
pub fn check_resolution(test: &str, rmin: f64, rratio: f64) -> Result<()> {
    let d = mean_diameter(rmin, rratio);
    if BOREHOLE_MM < MIN_HOLE_DIAMETERS * d {
        return Err(CliError::Input(format!(
            "test {test}: the {BOREHOLE_MM} mm borehole of a TWHC comparison needs disks of at most \
             {:.3} mm mean diameter (at least {MIN_HOLE_DIAMETERS} across the hole); --rmin {} \
             with --rratio {} gives {d:.3} mm: use --rmin {:.2} or finer",
            BOREHOLE_MM / MIN_HOLE_DIAMETERS,
            rmin,
            rratio,
            rmin * BOREHOLE_MM / (MIN_HOLE_DIAMETERS * d)
        )));
    }
    Ok(())
}

/// The annulus of a TWHC test from a specimen: an annulus as it is, a block's middle cut.
pub fn annulus_of(s: &Specimen) -> Result<Specimen> {
    match s.shape {
        Shape::Annulus { .. } => Ok(s.clone()),
        Shape::Rectangle { .. } => annulus_from_block(s, OUTER_MM, BOREHOLE_MM),
    }
}

/// Checks a campaign's TWHC tests against the specimen flags before anything is packed (a
/// hole too coarse for `--rmin` is refused before genesis); specimen files are checked once
/// loaded, by [`check_specimens`].
pub fn check_flags(measured: &[Measured], args: &SpecimenArgs) -> Result<()> {
    if !args.specimen.is_empty() {
        return Ok(());
    }
    for m in measured {
        if let Measured::Twhc(t) = m {
            super::check_twhc(t, args.packing.rmin, args.packing.rratio)?;
        }
    }
    Ok(())
}

/// Checks, before anything runs, that a campaign's specimens suit its tests: an annulus only
/// when every test is a TWHC test, and for TWHC tests a block big enough to cut one from and
/// disks fine enough for the hole; `files` names the specimens in errors.
pub fn check_specimens(measured: &[Measured], specs: &[Specimen], files: &[PathBuf]) -> Result<()> {
    let name = |k: usize| {
        files.get(k).map_or("the packed specimen".to_string(), |p| {
            format!("--specimen {}", p.display())
        })
    };
    let solid_tests = measured.iter().any(|m| !matches!(m, Measured::Twhc(_)));
    for (k, s) in specs.iter().enumerate() {
        if solid_tests && matches!(s.shape, Shape::Annulus { .. }) {
            return Err(CliError::Input(format!(
                "{}: an annulus serves TWHC tests only; the campaign's triaxial and uniaxial \
                 tests need a rectangular specimen (its middle is cut for the TWHC tests)",
                name(k)
            )));
        }
    }
    for m in measured {
        if let Measured::Twhc(t) = m {
            for (k, s) in specs.iter().enumerate() {
                super::check_twhc(t, s.rmin, s.rratio)?;
                annulus_of(s).map_err(|e| CliError::Input(format!("{}: {e}", name(k))))?;
            }
        }
    }
    Ok(())
}

/// The annulus specimens of a comparison's TWHC tests, one per replica, as `dem-cli twhc`
/// makes them: from each `--specimen` file (an annulus as it is, a block cut), or packed as
/// a block [`OUTER_MM`] square with the seed plus the replica's index, then cut.
pub fn annuli(
    args: &SpecimenArgs,
    model: &Model,
    run: &RunArgs,
    replicas: usize,
) -> Result<Vec<Specimen>> {
    let cut = |s: Specimen| annulus_of(&s);
    if !args.specimen.is_empty() {
        return args
            .specimen
            .iter()
            .map(|p| Specimen::load(p).and_then(cut))
            .collect();
    }
    let block = SpecimenArgs {
        packing: PackingArgs {
            width: OUTER_MM,
            height: OUTER_MM,
            ..args.packing.clone()
        },
        ..args.clone()
    };
    (0..replicas)
        .map(|j| {
            let run = RunArgs {
                seed: run.seed + j as u64,
                ..run.clone()
            };
            block.obtain(model, &run).and_then(|b| cut(b.0))
        })
        .collect()
}

/// Runs the TWHC test behind `t` single-threaded on `annulus` with `dem-cli twhc`'s defaults:
/// the pressure ramps at its default rate up to the measured largest pressure (or
/// 1.2 x the model's failure pressure, the driver's own stop rule, if that comes first).
pub fn run(
    t: &TwhcTest,
    annulus: &Specimen,
    model: &Model,
    s: &RunSettings,
) -> Result<Vec<TwhcPoint>> {
    let p_max = largest(&t.pressure);
    let cfg = TwhcConfig {
        pressure_rate: DEFAULT_PRESSURE_RATE * 1e6,
        pressure_max: p_max,
        hold: None,
        hold_time: 0.0,
        // `dem-cli twhc`'s own interval: the instability check runs at every point, so the
        // same interval makes the same run, and a curve of `dem-cli twhc` compared with the
        // model that made it reads zero.
        output_every: DEFAULT_OUTPUT_EVERY * 1e6,
        borehole: BOREHOLE_MM * 1e-3,
        threads: 1,
        seed: s.seed,
        dt_safety: dem_core::integrate::DEFAULT_SAFETY,
    };
    let r = run_annulus(annulus, model, &cfg, s.precision)?;
    Ok(r.curve)
}

/// The mean convergence of several runs at the pressures of the first (each run read by
/// interpolation; one run is returned as it is).
pub fn mean_curve(runs: &[Vec<TwhcPoint>]) -> (Vec<f64>, Vec<f64>) {
    let Some(first) = runs.first() else {
        return (Vec::new(), Vec::new());
    };
    // Only as far as every run went, so the mean is not of runs held at their last value.
    let top = runs
        .iter()
        .map(|r| r.last().map_or(0.0, |p| p.pressure))
        .fold(f64::INFINITY, f64::min);
    let p: Vec<f64> = first
        .iter()
        .map(|q| q.pressure)
        .filter(|&x| x <= top)
        .collect();
    let c = p
        .iter()
        .map(|&x| {
            runs.iter()
                .map(|r| {
                    let ps: Vec<f64> = r.iter().map(|q| q.pressure).collect();
                    let cs: Vec<f64> = r.iter().map(|q| q.convergence).collect();
                    interpolate(&ps, &cs, x)
                })
                .sum::<f64>()
                / runs.len() as f64
        })
        .collect();
    (p, c)
}

#[cfg(test)]
mod tests {
    use super::*;
    use crate::compare::campaign::Origin;

    fn test_of(p: Vec<f64>, c: Vec<f64>) -> TwhcTest {
        TwhcTest {
            name: "t".into(),
            confining: 0.0,
            pressure: p,
            convergence: c,
            origin: Origin {
                file: "f".into(),
                line: 1,
            },
        }
    }

    /// A line of slope 0.03 mm/MPa up to 6 MPa, then convergence growing as (p - 6)^2.
    fn failing(p: f64) -> f64 {
        0.03e-9 * p
            + if p > 6e6 {
                2e-17 * (p - 6e6).powi(2)
            } else {
                0.0
            }
    }

    #[test]
    fn the_onset_is_where_the_curve_leaves_its_line_by_the_driver_factor() {
        let p: Vec<f64> = (0..=40).map(|i| i as f64 * 0.25e6).collect();
        let c: Vec<f64> = p.iter().map(|&x| failing(x)).collect();
        let o = curve_onset(&p, &c, 10e6);
        assert!((o.slope - 0.03e-9).abs() < 1e-15, "slope {}", o.slope);
        // 2e-17 (p - 6e6)^2 = 0.25 * 0.03e-9 p at p = 7.70 MPa; the first point past it.
        let k = o.failure.expect("the curve fails");
        assert_eq!(p[k], 7.75e6);
        let s = stages(&test_of(p.clone(), c.clone()));
        assert_eq!(s[12], 0); // 3 MPa: the end of the fitting window
        assert_eq!(s[13], 1);
        assert_eq!(s[30], 1); // 7.5 MPa
        assert_eq!(s[31], 3); // 7.75 MPa, failure
        assert!(s.windows(2).all(|w| w[1] >= w[0]));
    }

    #[test]
    fn a_stiffer_model_reads_low_in_every_stage_by_its_share_of_convergence() {
        let p: Vec<f64> = (0..=40).map(|i| i as f64 * 0.25e6).collect();
        let c: Vec<f64> = p.iter().map(|&x| failing(x)).collect();
        let t = test_of(p.clone(), c.clone());
        let same = compare(&t, &p, &c);
        assert_eq!(same.error, 0.0);
        assert_eq!(same.failure_pressure.error_pct, Some(0.0));
        // 20 % less convergence everywhere: RMS of 0.2 c / c_max over each stage.
        let stiff: Vec<f64> = c.iter().map(|v| 0.8 * v).collect();
        let r = compare(&t, &p, &stiff);
        let c_max = c.iter().cloned().fold(0.0, f64::max);
        let want = |k: usize| {
            let s = stages(&t);
            let v: Vec<f64> = (0..p.len())
                .filter(|&i| s[i] == k)
                .map(|i| 0.2 * c[i] / c_max)
                .collect();
            (v.iter().map(|x| x * x).sum::<f64>() / v.len() as f64).sqrt()
        };
        for k in [0, 1, 3] {
            let e = r.stage_errors[k].expect("points in the stage");
            assert!((e - want(k)).abs() < 1e-12, "stage {k}: {e} vs {}", want(k));
        }
        assert_eq!(r.stage_errors[2], None);
        assert_eq!(r.stage_errors[4], None);
        assert!((r.elastic_slope.error_pct.unwrap() + 20.0).abs() < 1e-9);
        assert_eq!(r.beyond_model, 0);
    }
}
