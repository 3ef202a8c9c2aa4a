//! What `dem-cli diagnose` measures: the score of one model run against one measured curve
//! (deviatoric stress and, where measured, volumetric strain, per stage), and how the
//! held-out scores of the baseline and of each effect become a ranking (docs/diagnosis.md).
//!
//! The score adds the volumetric strain to compare's q error because q alone cannot tell a
//! stiffer contact from a stiffer bond in shear, nor a dilating contact from a weaker one;
//! the lateral strain is what separates them (docs/calibration.md found a perfect q fit with
//! kn/ks twice the truth).

use crate::compare::campaign::CurveTest;
use crate::compare::{compare_curve, interpolate, peak_index, STAGES};
use crate::lab::triaxial::CurvePoint;
use serde::{Deserialize, Serialize};

/// An effect's held-out reduction below which diagnose does not recommend it (the issue's
/// bar for a claim). A recommendation also needs the effect to lower the held-out error in
/// every fold ([`consistent`]): at coarse resolution scatter alone gives one fold a large
/// gain often enough (docs/diagnosis.md).
pub const MEANINGFUL_REDUCTION: f64 = 0.2;
/// A stage counts as repaired when the effect cuts its held-out error by this fraction...
pub const STAGE_REPAIR: f64 = 0.25;
/// ...and the baseline's error there was at least this (a fraction of the measured peak).
pub const STAGE_FLOOR: f64 = 0.01;

/// One model run scored against one measured curve.
#[derive(Debug, Clone, Copy, PartialEq, Serialize, Deserialize)]
pub struct Score {
    /// The test's error: the RMS of the q and volumetric terms (q alone when the
    /// measurement has no lateral strain).
    pub error: f64,
    /// The same per stage ([`STAGES`]), `None` where the stage has no points.
    pub stages: [Option<f64>; 5],
}

/// Scores a model curve against a measured one. The q term is compare's (RMS of the aligned
/// q difference over the measured peak); the volumetric term is the RMS of the volumetric
/// strain difference at the same aligned strains over the largest measured |volumetric
/// strain|.
pub fn score(t: &CurveTest, model: &[CurvePoint]) -> Score {
    assess(t, model).0
}

/// The score and its residual vector: the terms whose squares add up to the score's
/// error squared (q and volumetric differences over their scales, each over the square root
/// of twice the point count; q alone without a measured lateral strain), for a least-squares
/// step on the model's knobs.
pub fn assess(t: &CurveTest, model: &[CurvePoint]) -> (Score, Vec<f64>) {
    let c = compare_curve(t, model);
    // compare's scale: the measured q at its peak.
    let qp = t.q.get(peak_index(&t.q)).map_or(0.0, |q| q.abs());
    let q_scale = if qp > 0.0 { qp } else { 1.0 };
    let mut residual: Vec<f64> = c
        .aligned
        .iter()
        .zip(&t.q)
        .map(|(a, q)| (a - q) / q_scale)
        .collect();
    let Some(lat) = &t.lateral else {
        let w = 1.0 / (residual.len().max(1) as f64).sqrt();
        residual.iter_mut().for_each(|r| *r *= w);
        return finite((
            Score {
                error: c.error,
                stages: c.stage_errors,
            },
            residual,
        ));
    };
    let me: Vec<f64> = model.iter().map(|p| p.axial_strain).collect();
    let mv: Vec<f64> = model.iter().map(|p| p.volumetric_strain).collect();
    let measured_v: Vec<f64> = t
        .strain
        .iter()
        .zip(lat)
        .map(|(&e, &l)| 1.0 - (1.0 - e) * (1.0 - l))
        .collect();
    let scale = measured_v
        .iter()
        .fold(0.0f64, |a, v| a.max(v.abs()))
        .max(1e-9);
    let mut sums = [0.0f64; 5];
    let mut counts = [0usize; 5];
    for (i, (&e, &s)) in t.strain.iter().zip(&c.stage_of).enumerate() {
        let at = if s >= 2 { e + c.peak_shift } else { e };
        let d = (interpolate(&me, &mv, at) - measured_v[i]) / scale;
        residual.push(d);
        sums[s] += d * d;
        counts[s] += 1;
    }
    let mut stages = [None; 5];
    for s in 0..5 {
        if let Some(q) = c.stage_errors[s] {
            let v = (sums[s] / counts[s].max(1) as f64).sqrt();
            stages[s] = Some(((q * q + v * v) / 2.0).sqrt());
        }
    }
    let n: usize = counts.iter().sum();
    let v = (sums.iter().sum::<f64>() / n.max(1) as f64).sqrt();
    let error = ((c.error * c.error + v * v) / 2.0).sqrt();
    let w = 1.0 / (2.0 * n.max(1) as f64).sqrt();
    residual.iter_mut().for_each(|r| *r *= w);
    finite((Score { error, stages }, residual))
}

/// A non-finite score (a model run gone wrong) counts as an error of 1, the whole peak, with
/// a residual of the same norm, so that a step never heads for it.
fn finite((s, r): (Score, Vec<f64>)) -> (Score, Vec<f64>) {
    if s.error.is_finite() && r.iter().all(|x| x.is_finite()) {
        return (s, r);
    }
    let w = 1.0 / (r.len().max(1) as f64).sqrt();
    let n = r.len().max(1);
    (
        Score {
            error: 1.0,
            stages: s.stages,
        },
        vec![w; n],
    )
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

/// One regularised Gauss-Newton step on knobs: the `du` that minimises
/// `|r + J du|^2 + damping * mean(diag JᵀJ) * |du|^2` over the tests in `fit`, where
/// `jacobian[j][i]` is the derivative of test i's residual in knob j and `r[i]` test i's
/// residual. Zero when the residuals do not move with the knobs.
pub fn gauss_newton_step(
    jacobian: &[Vec<Vec<f64>>],
    r: &[Vec<f64>],
    fit: &[usize],
    damping: f64,
) -> Vec<f64> {
    let p = jacobian.len();
    let mut a = nalgebra::DMatrix::<f64>::zeros(p, p);
    let mut b = nalgebra::DVector::<f64>::zeros(p);
    for &i in fit {
        for j in 0..p {
            for l in 0..p {
                a[(j, l)] += dot(&jacobian[j][i], &jacobian[l][i]);
            }
            b[j] -= dot(&jacobian[j][i], &r[i]);
        }
    }
    let scale = (0..p).map(|j| a[(j, j)]).sum::<f64>() / p.max(1) as f64;
    if !(scale.is_finite() && scale > 0.0) {
        return vec![0.0; p];
    }
    for j in 0..p {
        a[(j, j)] += damping * scale;
    }
    match a.cholesky() {
        Some(c) => {
            let du = c.solve(&b);
            if du.iter().all(|x| x.is_finite()) {
                du.iter().copied().collect()
            } else {
                vec![0.0; p]
            }
        }
        None => vec![0.0; p],
    }
}

/// The error over the tests in `fit` that the linearised residuals `r + J du` predict (the
/// RMS over tests of each test's residual norm).
pub fn predicted_error(
    jacobian: &[Vec<Vec<f64>>],
    r: &[Vec<f64>],
    fit: &[usize],
    du: &[f64],
) -> f64 {
    let mut total = 0.0;
    for &i in fit {
        total += r[i]
            .iter()
            .enumerate()
            .map(|(t, x)| {
                let y = x
                    + (0..du.len())
                        .map(|j| jacobian[j][i][t] * du[j])
                        .sum::<f64>();
                y * y
            })
            .sum::<f64>();
    }
    (total / fit.len().max(1) as f64).sqrt()
}

fn dot(a: &[f64], b: &[f64]) -> f64 {
    a.iter().zip(b).map(|(x, y)| x * y).sum()
}

/// The RMS of the errors (0 for none).
pub fn rms(errors: impl IntoIterator<Item = f64>) -> f64 {
    let (mut s, mut n) = (0.0, 0usize);
    for e in errors {
        s += e * e;
        n += 1;
    }
    if n == 0 {
        0.0
    } else {
        (s / n as f64).sqrt()
    }
}

/// Per-stage RMS over held-out scores (a stage none of them has stays `None`).
pub fn stage_rms(scores: &[Score]) -> [Option<f64>; 5] {
    let mut out = [None; 5];
    for (s, o) in out.iter_mut().enumerate() {
        let v: Vec<f64> = scores.iter().filter_map(|x| x.stages[s]).collect();
        if !v.is_empty() {
            *o = Some(rms(v));
        }
    }
    out
}

/// The stages an effect repairs: where its held-out error is at least [`STAGE_REPAIR`] below
/// the baseline's, on stages where the baseline's was at least [`STAGE_FLOOR`].
pub fn repaired(baseline: &[Option<f64>; 5], with: &[Option<f64>; 5]) -> Vec<&'static str> {
    (0..5)
        .filter(|&s| match (baseline[s], with[s]) {
            (Some(b), Some(w)) => b >= STAGE_FLOOR && w <= (1.0 - STAGE_REPAIR) * b,
            _ => false,
        })
        .map(|s| STAGES[s])
        .collect()
}

/// Whether the effect's held-out error is below the baseline's in every fold.
pub fn consistent(baseline: &[f64], with: &[f64]) -> bool {
    baseline.len() == with.len() && baseline.iter().zip(with).all(|(b, w)| w < b)
}

/// 1 - with / baseline (0 when the baseline is already exact).
pub fn reduction(baseline: f64, with: f64) -> f64 {
    if baseline > 0.0 {
        1.0 - with / baseline
    } else {
        0.0
    }
}

/// The plain sentence for an effect's result.
pub fn sentence(
    effect: &str,
    value: f64,
    unit: &str,
    reduction: f64,
    consistent: bool,
    stages: &[&str],
    symptom: &str,
) -> String {
    let v = if unit == "-" {
        format!("{value:.3}")
    } else {
        format!("{value:.3} {unit}")
    };
    let pct = (100.0 * reduction).round();
    let where_ = if stages.is_empty() {
        String::new()
    } else {
        format!(
            ", mostly in the {} stage(s)",
            stages.join(", ").replace('_', "-")
        )
    };
    if reduction >= MEANINGFUL_REDUCTION && !consistent {
        format!(
            "Adding {effect} ({v}) cuts the held-out error by {pct:.0} %, but not on every test left out: scatter between specimens does as much, so the data do not show it."
        )
    } else if reduction >= MEANINGFUL_REDUCTION {
        format!(
            "Adding {effect} ({v}) cuts the error on tests it was not fitted to by {pct:.0} %{where_}: {symptom}."
        )
    } else if reduction > 0.0 {
        format!(
            "Adding {effect} ({v}) improves the held-out error by only {pct:.0} %, no more than an extra free parameter gains on scatter: the data give no sign of it."
        )
    } else {
        format!(
            "Adding {effect} does not help on tests it was not fitted to (held-out error {:.0} % higher): the data give no sign of it.",
            -pct
        )
    }
}

#[cfg(test)]
mod tests {
    use super::*;
    use crate::compare::campaign::{Kind, Origin};

    fn point(e: f64, q: f64, lat: f64) -> CurvePoint {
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

    fn measured(n: usize, lat: bool) -> (CurveTest, Vec<CurvePoint>) {
        // A rise to a peak at 60 % of the range, then a fall to 40 % of it.
        let pts: Vec<CurvePoint> = (0..n)
            .map(|i| {
                let e = 1e-3 * i as f64 / (n - 1) as f64 * 10.0;
                let x = i as f64 / (n - 1) as f64;
                let q = if x < 0.6 {
                    x / 0.6
                } else {
                    1.0 - (x - 0.6) * 1.5
                };
                point(e, 1e7 * q, -0.3 * e)
            })
            .collect();
        let t = CurveTest {
            name: "t".into(),
            kind: Kind::Triaxial,
            confining: 1e6,
            strain_rate: None,
            strain: pts.iter().map(|p| p.axial_strain).collect(),
            q: pts.iter().map(|p| p.q()).collect(),
            lateral: lat.then(|| pts.iter().map(|p| p.lateral_strain).collect()),
            off_envelope: 0,
            origin: Origin {
                file: "t.csv".into(),
                line: 1,
            },
        };
        (t, pts)
    }

    #[test]
    fn the_measurement_itself_scores_zero_and_a_volume_error_counts() {
        let (t, pts) = measured(101, true);
        let s = score(&t, &pts);
        assert!(s.error < 1e-12, "{s:?}");
        // The same q with twice the lateral expansion: only the volumetric term is wrong.
        let fat: Vec<CurvePoint> = pts
            .iter()
            .map(|p| point(p.axial_strain, p.q(), 2.0 * p.lateral_strain))
            .collect();
        let s = score(&t, &fat);
        assert!(s.error > 0.05, "{s:?}");
        // Without a measured lateral strain the score is compare's q error, here zero.
        let (t, _) = measured(101, false);
        assert!(score(&t, &fat).error < 1e-12);
    }

    #[test]
    fn a_uniform_q_error_of_ten_percent_of_the_peak_scores_ten_percent_in_every_stage() {
        let (t, pts) = measured(101, false);
        let up: Vec<CurvePoint> = pts
            .iter()
            .map(|p| point(p.axial_strain, p.q() + 1e6, p.lateral_strain))
            .collect();
        let s = score(&t, &up);
        assert!((s.error - 0.1).abs() < 1e-9, "{s:?}");
        for e in s.stages.iter().flatten() {
            assert!((e - 0.1).abs() < 1e-9, "{s:?}");
        }
    }

    #[test]
    fn the_residual_squares_add_up_to_the_error_squared() {
        for lat in [true, false] {
            let (t, pts) = measured(101, lat);
            // Off in q by a ramp and in the lateral strain by a factor: both terms non-zero.
            let off: Vec<CurvePoint> = pts
                .iter()
                .map(|p| point(p.axial_strain, 1.1 * p.q() + 2e5, 1.5 * p.lateral_strain))
                .collect();
            let (s, r) = assess(&t, &off);
            let norm = r.iter().map(|x| x * x).sum::<f64>().sqrt();
            assert!(s.error > 0.05, "{s:?}");
            assert!((norm - s.error).abs() < 1e-12 * s.error, "{norm} vs {s:?}");
            assert_eq!(r.len(), if lat { 202 } else { 101 });
        }
    }

    #[test]
    fn a_gauss_newton_step_solves_a_linear_least_squares_problem() {
        // Residuals r(u) = r0 + J u of two knobs over two tests, zero at u* = (0.3, -0.2):
        // undamped, one step lands on u*; a test left out of the fit is not used.
        let j = [[1.0, 2.0, 0.5], [0.0, 1.0, -1.0]];
        let target = [0.3, -0.2];
        let jac: Vec<Vec<Vec<f64>>> = (0..2)
            .map(|k| vec![j[k].to_vec(), j[k].to_vec(), vec![1e9; 3]])
            .collect();
        let r0: Vec<f64> = (0..3)
            .map(|i| -(j[0][i] * target[0] + j[1][i] * target[1]))
            .collect();
        let r = vec![r0.clone(), r0, vec![1e9; 3]];
        let du = gauss_newton_step(&jac, &r, &[0, 1], 0.0);
        assert!(
            (du[0] - 0.3).abs() < 1e-12 && (du[1] + 0.2).abs() < 1e-12,
            "{du:?}"
        );
        // ...where the linearised residuals vanish, and at no step they are r's RMS norm.
        assert!(predicted_error(&jac, &r, &[0, 1], &du) < 1e-12);
        let norm0 = r[0].iter().map(|x| x * x).sum::<f64>().sqrt();
        assert!((predicted_error(&jac, &r, &[0, 1], &[0.0, 0.0]) - norm0).abs() < 1e-12);
        // Damping shortens the step; residuals that do not move give no step.
        let damped = gauss_newton_step(&jac, &r, &[0, 1], 0.5);
        assert!(damped[0].abs() < 0.3 && damped[0] > 0.0, "{damped:?}");
        let flat = vec![vec![vec![0.0; 3]; 3]; 2];
        assert_eq!(gauss_newton_step(&flat, &r, &[0, 1], 0.01), vec![0.0, 0.0]);
    }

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

    #[test]
    fn repaired_stages_need_a_real_cut_on_a_real_error() {
        let b = [Some(0.05), Some(0.05), Some(0.005), Some(0.1), None];
        let w = [Some(0.02), Some(0.045), Some(0.0), Some(0.07), Some(0.0)];
        assert_eq!(repaired(&b, &w), vec!["elastic", "post_peak"]);
        assert!((reduction(0.1, 0.04) - 0.6).abs() < 1e-12);
        assert_eq!(reduction(0.0, 0.1), 0.0);
        assert!((rms([3.0, 4.0]) - (12.5f64).sqrt()).abs() < 1e-12);
    }

    #[test]
    fn the_sentence_says_whether_to_add_the_effect() {
        let yes = sentence(
            "rolling",
            0.15,
            "-",
            0.6,
            true,
            &["residual"],
            "grains roll",
        );
        assert!(yes.contains("60 %") && yes.contains("residual") && yes.contains("grains roll"));
        let lucky = sentence(
            "rolling",
            0.15,
            "-",
            0.6,
            false,
            &["residual"],
            "grains roll",
        );
        assert!(lucky.contains("not on every test"), "{lucky}");
        let meh = sentence("rolling", 0.15, "-", 0.1, true, &[], "grains roll");
        assert!(meh.contains("no sign"), "{meh}");
        let no = sentence("rolling", 0.0, "-", -0.3, false, &[], "grains roll");
        assert!(no.contains("30 % higher"), "{no}");
        assert!(consistent(&[0.1, 0.2], &[0.05, 0.19]));
        assert!(!consistent(&[0.1, 0.2], &[0.05, 0.21]));
    }
}
