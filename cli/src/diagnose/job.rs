//! A diagnosis's configuration, the `Job` its checkpoint holds, and the campaign's tests read
//! from it: the curve tests diagnose accepts, the annulus of each replica for the TWHC tests,
//! and the refusal of a campaign with too few features to project the base knobs out of.

use crate::calibrate;
use crate::compare::campaign::{self, Measured};
use crate::compare::RunSettings;
use crate::diagnose::features;
use crate::diagnose::lab::LabTest;
use crate::diagnose::next_test::GridTest;
use crate::error::{CliError, Result};
use crate::lab::Precision;
use crate::model::Model;
use crate::specimen::Specimen;
use dem_core::law::effects::{EffectDoc, EFFECTS};
use serde::{Deserialize, Serialize};

/// The packing scatter's prior.
#[derive(clap::ValueEnum, Debug, Clone, Copy, PartialEq, Eq, Serialize, Deserialize)]
pub enum NoisePrior {
    /// The prior measured on the presets (docs/diagnosis.md).
    Preset,
    /// No prior: the replicas alone.
    None,
}

/// Where `--stop-after` ends a diagnosis.
#[derive(clap::ValueEnum, Debug, Clone, Copy, PartialEq, Eq, Serialize, Deserialize)]
pub enum StopAfter {
    /// After scoring the starting model on every test.
    Start,
    /// After calibrating the baseline (no effect) on every test.
    Baseline,
}

impl StopAfter {
    pub(crate) fn name(self) -> &'static str {
        match self {
            StopAfter::Start => "start",
            StopAfter::Baseline => "baseline",
        }
    }
}

/// Everything a diagnosis needs to start or resume (the checkpoint's configuration).
#[derive(Debug, Clone, Serialize, Deserialize)]
pub(crate) struct Job {
    /// Measurement files, absolute, with a checksum of each.
    pub(crate) files: Vec<(String, u64)>,
    pub(crate) tests: Vec<String>,
    pub(crate) start: Model,
    pub(crate) candidates: Vec<String>,
    pub(crate) budget: usize,
    pub(crate) strain_rate: f64,
    pub(crate) output_every: f64,
    #[serde(with = "crate::lab::f32_flag")]
    pub(crate) precision: Precision,
    pub(crate) seed: u64,
    pub(crate) threads: usize,
    /// The replica specimens (text), the first packed with `seed`, the next with `seed + 1`...
    pub(crate) specimens: Vec<String>,
    /// The packing flags that remake them (None when the one specimen was a file).
    pub(crate) pack_flags: Option<String>,
    pub(crate) json: bool,
    pub(crate) stop_after: Option<StopAfter>,
    pub(crate) campaign_replicas: usize,
    pub(crate) noise_prior: NoisePrior,
    /// The next test's grid (empty: not looked for).
    pub(crate) grid: Vec<GridTest>,
    /// diagnose.json's record of the run (crate::output::record), made at the start.
    pub(crate) record: String,
}

impl Job {
    /// The settings of replica 0; replica k runs with the seed plus k, like its packing.
    pub(crate) fn settings(&self) -> RunSettings {
        RunSettings {
            strain_rate: self.strain_rate,
            output_every: self.output_every,
            precision: self.precision,
            seed: self.seed,
        }
    }

    /// The measurement read again (refused if a file changed since the start).
    pub(crate) fn measured(&self) -> Result<Vec<Measured>> {
        campaign::read_fingerprinted(&self.files, &self.tests, "the diagnosis")
    }

    pub(crate) fn effects(&self) -> Vec<&'static EffectDoc> {
        self.candidates
            .iter()
            .filter_map(|c| EFFECTS.iter().find(|d| d.name == c))
            .collect()
    }
}

/// Fewest points of a measured TWHC curve: the elastic line is fitted over 5 to 30 % of its
/// largest pressure and failure is looked for past it, so a curve sampled more coarsely
/// defines neither.
pub const MIN_TWHC_POINTS: usize = 12;

/// The curve tests of a campaign (compression and TWHC curves), refused unless there are two
/// or more, one of them a compression curve, and nothing else.
pub(crate) fn lab_tests(measured: Vec<Measured>) -> Result<Vec<LabTest>> {
    let mut out = Vec::new();
    for m in measured {
        match m {
            Measured::Curve(t) => out.push(LabTest::Curve(t)),
            Measured::Twhc(t) => {
                if t.pressure.len() < MIN_TWHC_POINTS {
                    return Err(CliError::bad(
                        &format!("--measured (twhc test {})", t.name),
                        format!("{} points", t.pressure.len()),
                        &format!(
                            "{MIN_TWHC_POINTS} or more points of pressure_mpa, convergence_mm (the elastic line is fitted over 5 to 30 % of the largest pressure, failure looked for past it)"
                        ),
                    ));
                }
                out.push(LabTest::Twhc {
                    test: t,
                    grid: false,
                })
            }
            other => {
                return Err(CliError::Input(format!(
                    "--measured: test {} is a table of scalar properties; diagnose reads \
                     triaxial, uniaxial and TWHC curves (select curves with --test)",
                    other.name()
                )))
            }
        }
    }
    if out.len() < 2 {
        return Err(CliError::bad(
            "--measured (curve tests)",
            format!(
                "{} ({})",
                out.len(),
                out.iter().map(|t| t.name()).collect::<Vec<_>>().join(", ")
            ),
            "2 or more: the held-out errors fit on all tests but one and predict the one left \
             out, so a single test leaves nothing to fit on (for one test use `dem-cli calibrate`)",
        ));
    }
    if out.iter().all(LabTest::is_twhc) {
        return Err(CliError::bad(
            "--measured (curve tests)",
            "TWHC tests only",
            "at least one triaxial or uniaxial curve beside the TWHC tests (the base knobs need the modulus and strength a compression curve gives)",
        ));
    }
    Ok(out)
}

/// The annulus of each replica, for the TWHC tests: the middle of the block cut, as compare
/// cuts it.
pub(crate) fn annuli_of(specs: &[Specimen]) -> Result<Vec<Specimen>> {
    specs
        .iter()
        .enumerate()
        .map(|(k, s)| {
            crate::compare::twhc::annulus_of(s).map_err(|e| {
                CliError::Input(format!("replica specimen {k}: a TWHC test's annulus: {e}"))
            })
        })
        .collect()
}

/// Refuses a campaign whose tests define too few features to project the base knobs out of.
pub(crate) fn enough_features(tests: &[LabTest]) -> Result<()> {
    let knobs = calibrate::DEFAULT_FIT.len();
    let per: Vec<(String, usize)> = tests
        .iter()
        .map(|t| {
            let m = features::defined(&t.measured());
            (t.name().to_string(), m.iter().filter(|&&x| x).count())
        })
        .collect();
    let total: usize = per.iter().map(|p| p.1).sum();
    if total < knobs + 2 {
        return Err(CliError::bad(
            "--measured (features)",
            format!(
                "{total} ({})",
                per.iter()
                    .map(|(n, k)| format!("{n}: {k}"))
                    .collect::<Vec<_>>()
                    .join(", ")
            ),
            &format!(
                "at least {} features over the tests: the {knobs} base knobs are projected out of them (a lateral strain column gives Poisson's ratio and the crack-damage pair; a peak inside the window gives the peak, the drop and the residual)",
                knobs + 2
            ),
        ));
    }
    Ok(())
}
