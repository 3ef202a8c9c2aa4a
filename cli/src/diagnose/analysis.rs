//! The statistics of a diagnosis from its model runs: the feature slots every run defines,
//! the Jacobian and the effects' signatures, the noise covariance (packing scatter and
//! measurement), and from them the problem's thresholds, verdict, held-out errors, predicted
//! confusion and the effects' cosines.

use crate::diagnose::decision::{self, Problem};
use crate::diagnose::features::{self, Sampled, Values, FEATURES};
use crate::diagnose::job::{Job, NoisePrior};
use crate::diagnose::lab::LabTest;
use crate::diagnose::noise::{self, Slot};
use crate::diagnose::runs::{Diagnosis, SIGNATURE_REACH};
use crate::diagnose::signatures::Signature;
use crate::error::{CliError, Result};
use nalgebra::{DMatrix, DVector};

/// Seeds of the bootstrap and of the measurement-noise draws, mixed with `--seed`.
const BOOTSTRAP_SEED: u64 = 0x0b00_7577;
const MEASUREMENT_SEED: u64 = 0x5ca1_7e57;
const CONFUSION_SEED: u64 = 0xc0f0_5e55;

/// The statistics of a diagnosis: slots, noise, the problem and its verdict.
pub(crate) struct Analysis {
    pub(crate) slots: Vec<Slot>,
    pub(crate) left_out: Vec<String>,
    pub(crate) measured: DVector<f64>,
    pub(crate) baseline: DVector<f64>,
    pub(crate) sd_one: DVector<f64>,
    pub(crate) sd_measurement: DVector<f64>,
    pub(crate) source: noise::Source,
    pub(crate) problem: Problem,
    pub(crate) thresholds: decision::Thresholds,
    pub(crate) verdict: decision::Verdict,
    pub(crate) held_out: Vec<(f64, Vec<f64>)>,
    pub(crate) confusion: Vec<Vec<f64>>,
    /// Per effect: cosines beyond the knobs to every effect.
    pub(crate) cosines: Vec<Vec<f64>>,
    pub(crate) white_residual: DVector<f64>,
}

pub(crate) fn analyse(
    job: &Job,
    tests: &[LabTest],
    masks: &[[bool; features::COUNT]],
    disks: &[usize],
    d: &Diagnosis,
) -> Result<Analysis> {
    let n = tests.len();
    let measured_curves: Vec<Sampled> = tests.iter().map(LabTest::measured).collect();
    let measured: Vec<Values> = measured_curves.iter().map(features::extract).collect();
    let means: Vec<Vec<Values>> = d
        .runs
        .iter()
        .map(|rs| {
            rs.iter()
                .enumerate()
                .map(|(i, r)| tests[i].values(r, &masks[i]))
                .collect()
        })
        .collect();
    let mut slots = Vec::new();
    let mut left_out = Vec::new();
    for i in 0..n {
        // A compression curve's slots, or a TWHC curve's.
        let own = if tests[i].is_twhc() {
            features::COMPRESSION..features::COUNT
        } else {
            0..features::COMPRESSION
        };
        for (f, feat) in FEATURES.iter().enumerate().filter(|(f, _)| own.contains(f)) {
            if measured[i][f].is_none() {
                left_out.push(format!(
                    "{} {}: not defined by the measured curve",
                    tests[i].name(),
                    feat.0
                ));
                continue;
            }
            if means.iter().any(|m| m[i][f].is_none()) {
                left_out.push(format!(
                    "{} {}: not defined by some model run",
                    tests[i].name(),
                    feat.0
                ));
                continue;
            }
            slots.push((i, f));
        }
    }
    let knobs = d.steps.len();
    if slots.len() < knobs + 2 {
        return Err(CliError::Other(format!(
            "the model runs define only {} of the campaign's features ({}), fewer than the {} base knobs plus 2: nothing is left once the knobs are projected out",
            slots.len(),
            left_out.join("; "),
            knobs
        )));
    }
    let m = slots.len();
    let vec_of = |v: &[Values]| {
        DVector::from_iterator(m, slots.iter().map(|&(i, f)| v[i][f].unwrap_or(0.0)))
    };
    let z = vec_of(&measured);
    let f0 = vec_of(&means[0]);
    let r = &z - &f0;
    let mut jac = DMatrix::zeros(m, knobs);
    for j in 0..knobs {
        let fj = vec_of(&means[1 + j]);
        jac.set_column(j, &((fj - &f0) / d.steps[j]));
    }
    let effects = job.effects();
    let mut signatures = Vec::new();
    let mut at = 1 + knobs;
    for (e, list) in d.signature_models.iter().enumerate() {
        let mut deltas = Vec::new();
        let mut strengths = Vec::new();
        for (s, _) in list {
            deltas.push(vec_of(&means[at]) - &f0);
            strengths.push(*s);
            at += 1;
        }
        let info = effects[e].info;
        signatures.push(Signature {
            strengths,
            deltas,
            max: (SIGNATURE_REACH * info.useful_max).min(info.max),
        });
    }
    // Packing scatter: each model's replicas, paired across models.
    let k = job.specimens.len();
    let replica_sets: Vec<Vec<DVector<f64>>> = d
        .runs
        .iter()
        .map(|rs| {
            (0..k)
                .filter_map(|rep| {
                    let x: Option<Vec<f64>> = slots
                        .iter()
                        .map(|&(i, f)| rs[i].replicas.get(rep).and_then(|v| v[f]))
                        .collect();
                    x.map(DVector::from_vec)
                })
                .collect::<Vec<_>>()
        })
        .filter(|v: &Vec<DVector<f64>>| v.len() == k)
        .collect();
    let (one, source) = noise::packing(
        &replica_sets,
        &f0,
        &slots,
        disks,
        job.noise_prior == NoisePrior::Preset,
    );
    let campaign = if job.campaign_replicas == 0 {
        0.0
    } else {
        1.0 / job.campaign_replicas as f64
    };
    let base_curves: Vec<Sampled> = d.runs[0].iter().map(|r| r.mean.clone()).collect();
    let meas = noise::measurement(
        &measured_curves,
        &base_curves,
        masks,
        &slots,
        job.seed ^ MEASUREMENT_SEED,
    );
    // The model's replica mean scatters by one packing's covariance / K on every test; the
    // campaign's compression curves are means of M packings, shared across its tests, and a
    // TWHC test is one specimen (a mean of annuli that fail at different pressures fails
    // nowhere: the hidden-effect maker takes the first packing's), so between two TWHC
    // features the campaign's part is one packing's, and 1/M otherwise.
    let twhc_slot: Vec<bool> = slots.iter().map(|&(i, _)| tests[i].is_twhc()).collect();
    let cov = DMatrix::from_fn(m, m, |r, c| {
        let part = if job.campaign_replicas == 0 {
            0.0
        } else if twhc_slot[r] && twhc_slot[c] {
            1.0
        } else {
            campaign
        };
        one[(r, c)] * (1.0 / k.max(1) as f64 + part)
    }) + &meas;
    let problem = Problem {
        residual: r,
        cov,
        jacobian: jac,
        signatures,
        useful_max: effects.iter().map(|d| d.info.useful_max).collect(),
        test_of: slots.iter().map(|s| s.0).collect(),
    };
    let space = problem.space().ok_or_else(|| {
        CliError::Other(
            "the features' noise covariance is singular: no feature scatters at all".into(),
        )
    })?;
    let thresholds = problem.thresholds(&space, job.seed ^ BOOTSTRAP_SEED);
    let b = space.whiten(&problem.rows(), &problem.residual);
    let verdict = problem.decide(&space, &b, &thresholds);
    let held_out = problem.held_out();
    let confusion = problem.predicted_confusion(&space, &thresholds, job.seed ^ CONFUSION_SEED);
    let ne = problem.signatures.len();
    let ju = |e: usize| space.nearest(e, problem.useful_max[e]);
    let cosines = (0..ne)
        .map(|a| (0..ne).map(|c| space.cosine(a, ju(a), c, ju(c))).collect())
        .collect();
    let sd =
        |c: &DMatrix<f64>| DVector::from_iterator(m, (0..m).map(|i| c[(i, i)].max(0.0).sqrt()));
    Ok(Analysis {
        left_out,
        measured: z,
        baseline: f0,
        sd_one: sd(&one),
        sd_measurement: sd(&meas),
        source,
        thresholds,
        verdict,
        held_out,
        confusion,
        cosines,
        white_residual: b,
        slots,
        problem,
    })
}
