//! The pointwise score of one model run against one measured curve (deviatoric stress and,
//! where measured, volumetric strain, per stage): what the baseline's calibration minimises,
//! and what the reports and the verification run print beside the features.
//!
//! The score adds the volumetric strain to compare's q error because q alone cannot tell a
//! stiffer contact from a stiffer bond in shear, nor a dilating contact from a weaker one;
//! the lateral strain is what separates them (docs/calibration.md found a perfect q fit with
//! kn/ks twice the truth).

use crate::compare::campaign::CurveTest;
use crate::compare::{compare_curve_whole, interpolate, peak_index};
use crate::lab::triaxial::CurvePoint;
use serde::{Deserialize, Serialize};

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
    let c = compare_curve_whole(t, model);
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
pub(crate) fn finite((s, r): (Score, Vec<f64>)) -> (Score, Vec<f64>) {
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

/// 1 - with / baseline (0 when the baseline is already exact).
pub fn reduction(baseline: f64, with: f64) -> f64 {
    if baseline > 0.0 {
        1.0 - with / baseline
    } else {
        0.0
    }
}

#[cfg(test)]
mod tests {
    use super::*;
    use crate::compare::campaign::{Kind, Origin};

    use crate::compare::test_point as point;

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
}
