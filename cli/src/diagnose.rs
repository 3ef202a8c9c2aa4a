//! What `dem-cli diagnose` measures: the score of one model run against one measured curve
//! (deviatoric stress and, where measured, volumetric strain, per stage), and how the
//! held-out scores of the baseline and of each effect become a ranking (docs/diagnosis.md).
//!
//! The score adds the volumetric strain to compare's q error because q alone cannot tell a
//! stiffer contact from a stiffer bond in shear, nor a dilating contact from a weaker one;
//! the lateral strain is what separates them (docs/calibration.md found a perfect q fit with
//! kn/ks twice the truth).

use crate::compare::campaign::CurveTest;
use crate::compare::{compare_curve, interpolate, STAGES};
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
    /// Measured peak q over the model's (1 when the model's is not positive).
    pub peak_ratio: f64,
}

/// Scores a model curve against a measured one. The q term is compare's (RMS of the aligned
/// q difference over the measured peak); the volumetric term is the RMS of the volumetric
/// strain difference at the same aligned strains over the largest measured |volumetric
/// strain|.
pub fn score(t: &CurveTest, model: &[CurvePoint]) -> Score {
    let c = compare_curve(t, model);
    let peak_ratio = if c.peak.model > 0.0 && c.peak.measured > 0.0 {
        c.peak.measured / c.peak.model
    } else {
        1.0
    };
    let Some(lat) = &t.lateral else {
        return Score {
            error: c.error,
            stages: c.stage_errors,
            peak_ratio,
        };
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
    Score {
        error: if error.is_finite() { error } else { 1.0 },
        stages,
        peak_ratio,
    }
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
