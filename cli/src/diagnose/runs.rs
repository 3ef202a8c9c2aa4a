//! The model runs of a diagnosis, in order: the starting model's score, the baseline's COBYLA
//! calibration, then at the calibrated baseline one run per base knob (the Jacobian) and two
//! per effect (its signature), all on the same replicas; `--stop-after` ends it early.

use crate::calibrate;
use crate::diagnose;
use crate::diagnose::evaluator::{Evaluator, RHO_BASE};
use crate::diagnose::job::{Job, StopAfter};
use crate::diagnose::lab::{LabTest, Run};
use crate::error::Result;
use crate::model::Model;

/// Effect strengths of each signature run, as fractions of the useful maximum: two points
/// show where a response bends (softening's does).
pub const SIGNATURE_AT: [f64; 2] = [0.5, 1.0];
/// The signature is extended linearly to this multiple of the useful maximum (or the
/// effect's largest value, if smaller): strengths just past the useful range can be fitted.
pub const SIGNATURE_REACH: f64 = 1.5;
/// The forward-difference step of the Jacobian in the unit box of each base knob (a factor
/// of 1.3 on a modulus or a strength): large enough to rise above what the paired replicas
/// leave of the scatter, small enough to stay near linear.
pub(crate) const JACOBIAN_STEP: f64 = 0.05;

/// The model runs of a diagnosis, before the statistics.
pub(crate) struct Diagnosis {
    pub(crate) start_error: f64,
    pub(crate) baseline: Model,
    pub(crate) baseline_error: f64,
    /// The baseline's knobs in the unit box.
    pub(crate) u0: Vec<f64>,
    /// Each knob's probe step in the unit box.
    pub(crate) steps: Vec<f64>,
    /// The probe models, one per knob.
    pub(crate) probes: Vec<Model>,
    /// Each effect's signature models and strengths.
    pub(crate) signature_models: Vec<Vec<(f64, Model)>>,
    /// Runs on every test: the baseline, the knob probes, then each effect's signature runs.
    pub(crate) runs: Vec<Vec<Run>>,
}

/// How far a diagnosis went: all the way, or to its `--stop-after` stage.
pub(crate) enum Reached {
    Start {
        start_error: f64,
    },
    Baseline {
        start_error: f64,
        baseline: Model,
        baseline_error: f64,
    },
    All(Diagnosis),
}

pub(crate) fn diagnose_all(ev: &Evaluator, job: &Job, tests: &[LabTest]) -> Result<Reached> {
    let n = tests.len();
    let all: Vec<usize> = (0..n).collect();
    let base_knobs = calibrate::knobs(&[])?;
    if job.stop_after == Some(StopAfter::Start) {
        crate::progress::note(&format!(
            "diagnose: scoring the starting model on {n} tests (--stop-after start)"
        ));
    } else {
        crate::progress::note(&format!(
            "diagnose: calibrating the baseline ({}) on {n} tests, budget {}",
            base_knobs
                .iter()
                .map(|k| k.name.as_str())
                .collect::<Vec<_>>()
                .join(", "),
            job.budget
        ));
    }
    crate::exec::phase("the start model's score");
    let start_error = diagnose::rms(ev.scores(&job.start, &all)?.iter().map(|s| s.error));
    crate::progress::note(&format!(
        "start model: error {start_error:.4} on {n} tests ({} replica specimen(s))",
        ev.specs.len()
    ));
    if job.stop_after == Some(StopAfter::Start) {
        return Ok(Reached::Start { start_error });
    }
    crate::exec::phase("the baseline's calibration");
    let (baseline, baseline_error) = ev.fit(&base_knobs, &job.start, &all, job.budget, RHO_BASE)?;
    crate::progress::note(&format!(
        "baseline calibrated: error {start_error:.4} -> {baseline_error:.4} ({} model runs so far)",
        ev.runs()
    ));
    if job.stop_after == Some(StopAfter::Baseline) {
        return Ok(Reached::Baseline {
            start_error,
            baseline,
            baseline_error,
        });
    }
    let u0: Vec<f64> = base_knobs
        .iter()
        .map(|k| k.unit(k.get(&baseline)))
        .collect();
    let mut steps = Vec::new();
    let mut models = vec![baseline];
    for j in 0..base_knobs.len() {
        let mut u = u0.clone();
        let h = if u[j] + JACOBIAN_STEP <= 1.0 {
            JACOBIAN_STEP
        } else {
            -JACOBIAN_STEP
        };
        u[j] += h;
        steps.push(h);
        models.push(calibrate::model_at(&base_knobs, &baseline, &u)?);
    }
    let effects = job.effects();
    let mut signature_models = Vec::new();
    for d in &effects {
        let mut list = Vec::new();
        for f in SIGNATURE_AT {
            let s = (f * d.info.useful_max).min(d.info.max);
            let mut m = baseline;
            m.set(d.name, s)?;
            list.push((s, m));
            models.push(m);
        }
        signature_models.push(list);
    }
    crate::progress::note(&format!(
        "signatures: each of {} base knobs and {} effect(s) at {:?} x their useful maximum on the calibrated baseline, on the same replicas: {} model runs",
        base_knobs.len(),
        effects.len(),
        SIGNATURE_AT,
        (models.len() - 1) * n
    ));
    let pairs: Vec<(Model, usize)> = models
        .iter()
        .flat_map(|m| all.iter().map(move |&i| (*m, i)))
        .collect();
    crate::exec::phase("the Jacobian and the signatures");
    let flat = ev.assess(&pairs)?;
    let runs: Vec<Vec<Run>> = flat.chunks(n).map(|c| c.to_vec()).collect();
    let probes = models[1..=base_knobs.len()].to_vec();
    Ok(Reached::All(Diagnosis {
        start_error,
        baseline,
        baseline_error,
        u0,
        steps,
        probes,
        signature_models,
        runs,
    }))
}
