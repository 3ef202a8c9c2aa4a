//! The campaign's tests as diagnose runs them: compression curves and TWHC curves, each run
//! on the replica specimens (a TWHC test on the annulus cut from each) and read into one
//! shape, a [`Run`]: the pointwise score of the mean curve, the mean on the measured
//! abscissae and each replica's features.
//!
//! A TWHC curve's replicas fail at very different pressures (at Rmin 1.4 mm from 4 to 17 MPa
//! on the preset), and each run stops at 1.2 x its own failure; so each replica is read at the
//! measured pressures (held at its last point past its stop), and the model's features of a
//! TWHC test are the mean of its replicas' features, not those of a mean curve that would fail
//! nowhere ([`LabTest::values`]).

use super::curve::{self, Score};
use super::features::{self, Sampled, Values, COUNT};
use crate::compare::campaign::{CurveTest, TwhcTest};
use crate::compare::{interpolate, mean_curve, model_max_strain, settings_for, twhc, RunSettings};
use crate::error::{CliError, Result};
use crate::exec::{Output, Task};
use crate::lab::triaxial::Controls;
use crate::lab::triaxial::CurvePoint;
use crate::lab::twhc::TwhcPoint;
use crate::model::Model;
use serde::{Deserialize, Serialize};

/// The pressure a TWHC test of the next test's grid ramps to at most, Pa: far past the
/// preset's failure (about 8 MPa at Rmin 1.4 mm), so each run ends by its own stop rule,
/// 1.2 x its failure pressure.
pub const GRID_TWHC_MAX: f64 = 50e6;

/// A test diagnose runs: a compression curve, or a TWHC curve (`grid`: a test of the next
/// test's grid, without a measurement).
#[derive(Debug, Clone)]
pub enum LabTest {
    /// A triaxial or uniaxial curve.
    Curve(CurveTest),
    /// A TWHC curve.
    Twhc {
        /// The measurement (for a grid test, the pressure range only).
        test: TwhcTest,
        /// A grid test: read on the model's own pressures.
        grid: bool,
    },
}

/// What one model run of one test on the replicas gave: the pointwise score of the mean curve
/// and its residual vector (for the calibration and the reports), the mean curve at the
/// measured abscissae, and each replica's features (for the noise).
#[derive(Debug, Clone, Serialize, Deserialize)]
pub struct Run {
    /// The mean curve's pointwise score.
    pub score: Score,
    /// Its residual vector.
    pub residual: Vec<f64>,
    /// The mean curve, read like the measurement.
    pub mean: Sampled,
    /// Each replica's features under the test's mask.
    pub replicas: Vec<Values>,
}

/// One replica's model curve.
#[derive(Debug, Clone)]
pub enum Raw {
    /// A compression curve.
    Curve(Vec<CurvePoint>),
    /// A TWHC curve.
    Twhc(Vec<TwhcPoint>),
}

impl Raw {
    /// A replica's curve from the run executor's result.
    pub fn of(out: &Output) -> Result<Raw> {
        match out {
            Output::Compression(c) => Ok(Raw::Curve(c.curve().to_vec())),
            Output::Twhc(c) => Ok(Raw::Twhc(c.clone())),
            Output::Sweep(_) => Err(CliError::Other(
                "internal: a sweep's run in a diagnosis".into(),
            )),
        }
    }
}

impl LabTest {
    /// The test's name in the campaign.
    pub fn name(&self) -> &str {
        match self {
            LabTest::Curve(t) => &t.name,
            LabTest::Twhc { test, .. } => &test.name,
        }
    }

    /// A TWHC test.
    pub fn is_twhc(&self) -> bool {
        matches!(self, LabTest::Twhc { .. })
    }

    /// The compression curve, if it is one.
    pub fn curve(&self) -> Option<&CurveTest> {
        match self {
            LabTest::Curve(t) => Some(t),
            LabTest::Twhc { .. } => None,
        }
    }

    /// The measured curve as the features read it.
    pub fn measured(&self) -> Sampled {
        match self {
            LabTest::Curve(t) => features::measured(t),
            LabTest::Twhc { test, .. } => features::measured_twhc(test),
        }
    }

    /// The model's features of one of its runs under `mask`: a compression curve's read off
    /// the mean curve; a TWHC curve's the mean of its replicas' features (missing where one
    /// replica's is), since a mean of curves that fail at different pressures fails nowhere.
    pub fn values(&self, run: &Run, mask: &[bool; COUNT]) -> Values {
        if !self.is_twhc() || run.replicas.is_empty() {
            return features::masked(&run.mean, mask);
        }
        let k = run.replicas.len() as f64;
        core::array::from_fn(|f| {
            if !mask[f] {
                return None;
            }
            run.replicas
                .iter()
                .map(|v| v[f])
                .sum::<Option<f64>>()
                .map(|x| x / k)
        })
    }

    /// The run of the model through the test on replica `k` (a TWHC test on the annulus cut
    /// from the replica), for the run executor.
    pub fn task(&self, m: &Model, s: &RunSettings, k: usize) -> Task {
        match self {
            LabTest::Curve(t) => Task::Compression {
                replica: k,
                model: *m,
                settings: settings_for(t, s).replica(k),
                confining: t.confining,
                max_strain: model_max_strain(t),
                controls: Controls {
                    post_peak_stop: false,
                    ..Default::default()
                },
            },
            LabTest::Twhc { test, .. } => Task::Twhc {
                replica: k,
                test: test.clone(),
                model: *m,
                settings: s.replica(k),
            },
        }
    }

    /// The replicas' runs read into one [`Run`], each replica's features under `mask`.
    pub fn evaluate(&self, raws: &[Raw], mask: &[bool; COUNT]) -> Run {
        match self {
            LabTest::Curve(t) => {
                let curves: Vec<Vec<CurvePoint>> = raws
                    .iter()
                    .filter_map(|r| match r {
                        Raw::Curve(c) => Some(c.clone()),
                        Raw::Twhc(_) => None,
                    })
                    .collect();
                let mean = mean_curve(&curves);
                let (score, residual) = curve::assess(t, &mean);
                Run {
                    score,
                    residual,
                    mean: features::resample(t, &mean),
                    replicas: curves
                        .iter()
                        .map(|c| features::masked(&features::resample(t, c), mask))
                        .collect(),
                }
            }
            LabTest::Twhc { test, grid } => {
                let curves: Vec<(Vec<f64>, Vec<f64>)> = raws
                    .iter()
                    .filter_map(|r| match r {
                        Raw::Twhc(c) => Some((
                            c.iter().map(|p| p.pressure).collect(),
                            c.iter().map(|p| p.convergence).collect(),
                        )),
                        Raw::Curve(_) => None,
                    })
                    .collect();
                // The pressures every replica is read at: the measurement's, or for a grid
                // test the longest run's own (the others held at their last point).
                let at: Vec<f64> = if *grid {
                    curves
                        .iter()
                        .max_by(|a, b| {
                            let top = |c: &(Vec<f64>, Vec<f64>)| c.0.last().copied().unwrap_or(0.0);
                            top(a).total_cmp(&top(b))
                        })
                        .map_or(Vec::new(), |c| c.0.clone())
                } else {
                    test.pressure.clone()
                };
                let read: Vec<Vec<f64>> = curves
                    .iter()
                    .map(|(p, c)| at.iter().map(|&x| interpolate(p, c, x)).collect())
                    .collect();
                let k = read.len().max(1) as f64;
                let mean: Vec<f64> = (0..at.len())
                    .map(|i| read.iter().map(|r| r[i]).sum::<f64>() / k)
                    .collect();
                let cmp = twhc::compare(test, &at, &mean);
                let c_max = test.convergence.iter().cloned().fold(0.0, f64::max);
                let scale = if c_max > 0.0 { c_max } else { 1.0 };
                let w = 1.0 / (test.pressure.len().max(1) as f64).sqrt();
                let residual: Vec<f64> = test
                    .pressure
                    .iter()
                    .zip(&test.convergence)
                    .map(|(&p, &c)| (interpolate(&at, &mean, p) - c) / scale * w)
                    .collect();
                let (score, residual) = curve::finite((
                    Score {
                        error: cmp.error,
                        stages: cmp.stage_errors,
                    },
                    residual,
                ));
                Run {
                    score,
                    residual,
                    mean: features::own_twhc(&at, &mean),
                    replicas: read
                        .iter()
                        .map(|r| features::masked(&features::own_twhc(&at, r), mask))
                        .collect(),
                }
            }
        }
    }
}

/// A TWHC test of the next test's grid: the pressure range only, up to [`GRID_TWHC_MAX`].
pub fn grid_twhc(name: String) -> LabTest {
    LabTest::Twhc {
        test: TwhcTest {
            name,
            confining: 0.0,
            pressure: vec![0.0, GRID_TWHC_MAX],
            convergence: vec![0.0, 0.0],
            origin: crate::compare::campaign::Origin {
                file: "(next-test grid)".into(),
                line: 0,
            },
        },
        grid: true,
    }
}
