//! A diagnosis concluded: from its model runs and their statistics to the typed
//! diagnose.json (the decision and its sentence, the ranking, the stages each effect
//! repairs, the verification run, the next test, the noise, the detectability, the
//! commands that reproduce it and the method in words).

use crate::args::{saved_specimen_flags, specimen_file};
use crate::calibrate;
use crate::compare::campaign;
use crate::compare::STAGES;
use crate::diagnose;
use crate::diagnose::analysis::analyse;
use crate::diagnose::decision::{self, Decision};
use crate::diagnose::evaluator::Evaluator;
use crate::diagnose::features::{self, Values, FEATURES};
use crate::diagnose::job::{Job, NoisePrior};
use crate::diagnose::lab::LabTest;
use crate::diagnose::next_runs::next_test_of;
use crate::diagnose::noise;
use crate::diagnose::report as rep;
use crate::diagnose::runs::{Diagnosis, JACOBIAN_STEP, SIGNATURE_AT, SIGNATURE_REACH};
use crate::error::Result;
use nalgebra::DVector;

/// A feature more than this many noise widths off after the best candidate is named as
/// carrying an unexplained misfit.
pub(crate) const MISFIT_NAMED: f64 = 2.5;

/// What the pointwise error is, for the reports.
pub(crate) const POINTWISE_ERROR: &str = "per test, the RMS of compare's q error and the volumetric-strain error of the model's curve averaged over the replica specimens; over tests, their RMS";

/// A value with its unit, for sentences.
fn with_unit(v: f64, unit: &str) -> String {
    if unit == "-" {
        format!("{v:.3}")
    } else {
        format!("{v:.3} {unit}")
    }
}

/// The diagnosis concluded from its model runs: the statistics, each effect's ranking and
/// sentence, the verification run of a recommended effect, the next test, and the typed
/// diagnose.json. Runs the verification, the next test's grid and the best model's score.
pub(crate) fn conclude(
    ev: &Evaluator,
    job: &Job,
    tests: &[LabTest],
    d: Diagnosis,
) -> Result<rep::Report> {
    let a = analyse(job, tests, &ev.masks, &ev.disks, &d)?;
    let effects = job.effects();
    let v = &a.verdict;
    let th = &a.thresholds;
    let all: Vec<usize> = (0..tests.len()).collect();
    let base_knobs = calibrate::knobs(&[])?;
    // Stages each effect repairs: its fit cuts the noise-scaled misfit of the stage's features
    // by a quarter or more, where the baseline's was above the noise.
    let std_base = a.problem.standardized(None, &v.fits[0]);
    let stage_norms = |x: &DVector<f64>| {
        let mut s = [(0.0f64, 0usize); 5];
        for (r, &(_, f)) in a.slots.iter().enumerate() {
            let st = FEATURES[f].2;
            s[st].0 += x[r] * x[r];
            s[st].1 += 1;
        }
        s
    };
    let base_stages = stage_norms(&std_base);
    let repaired = |e: usize| -> Vec<&'static str> {
        let x = a.problem.standardized(Some(e), &v.fits[e + 1]);
        let s = stage_norms(&x);
        (0..5)
            .filter(|&st| {
                let (b, c) = base_stages[st];
                c > 0 && b >= c as f64 && s[st].0.sqrt() <= 0.75 * b.sqrt()
            })
            .map(|st| STAGES[st])
            .collect()
    };
    let base_heldout = a.held_out[0].0;
    let mut order: Vec<usize> = (0..effects.len()).collect();
    // Strongest evidence first; ties keep the registry's order (the sort is stable).
    order.sort_by(|&x, &y| v.evidence[y].chi2_drop.total_cmp(&v.evidence[x].chi2_drop));
    let sentence_of = |e: usize| -> String {
        let d0 = effects[e];
        let ev0 = &v.evidence[e];
        let val = with_unit(ev0.strength, d0.info.unit);
        if v.recommended == Some(e) {
            let st = repaired(e);
            let where_ = if st.is_empty() {
                String::new()
            } else {
                format!(
                    ", mostly in the {} stage(s)",
                    st.join(", ").replace('_', "-")
                )
            };
            format!(
                "Adding {} ({val}) explains what the base knobs cannot: the misfit falls from {:.1} to {:.1} (chi-square; a claim needs a fall of {:.1}, which 5 % of campaigns without an effect reach by chance){where_}: {}.",
                d0.name, v.chi2_baseline, ev0.chi2, th.false_alarm, d0.info.symptom
            )
        } else if !ev0.ruled_out {
            format!(
                "{} ({val}) is not ruled out: it fits within {:.2} of the best candidate (chi-square drop {:.1}, the bar for a claim {:.1}).",
                d0.name, decision::RULED_OUT, ev0.chi2_drop, th.false_alarm
            )
        } else {
            format!(
                "{} is ruled out: at any strength that matters it fits worse than the best candidate by more than {:.2} (chi-square drop {:.1}).",
                d0.name, decision::RULED_OUT, ev0.chi2_drop
            )
        }
    };
    let name_of = |c: &Option<usize>| c.map_or("none".to_string(), |e| effects[e].name.to_string());
    let ranking: Vec<rep::Ranked> = order
        .iter()
        .map(|&e| {
            let (h, folds) = &a.held_out[e + 1];
            rep::Ranked {
                effect: effects[e].name.into(),
                value: v.evidence[e].strength,
                unit: effects[e].info.unit,
                heldout_error: *h,
                reduction: diagnose::reduction(base_heldout, *h),
                fold_heldout_errors: folds.clone(),
                stages: repaired(e),
                chi2_drop: v.evidence[e].chi2_drop,
                ruled_out: v.evidence[e].ruled_out,
                sentence: sentence_of(e),
            }
        })
        .collect();
    // The verification run: the recommended effect at its fitted strength, with the knob
    // change the fit asked for.
    let mut verification = None;
    let mut best_model = d.baseline;
    if let Some(e) = v.recommended {
        let fit = &v.fits[e + 1];
        let u: Vec<f64> =
            d.u0.iter()
                .zip(fit.knobs.iter())
                .map(|(a, b)| (a + b).clamp(0.0, 1.0))
                .collect();
        let mut m = calibrate::model_at(&base_knobs, &d.baseline, &u)?;
        m.set(effects[e].name, fit.strength.min(effects[e].info.max))?;
        crate::progress::note(&format!(
            "verification: {} at {:.4} with the knobs refitted, on every test",
            effects[e].name, fit.strength
        ));
        crate::exec::phase("the verification");
        let runs = ev.assess(&all.iter().map(|&i| (m, i)).collect::<Vec<_>>())?;
        let fv: Vec<Values> = runs
            .iter()
            .enumerate()
            .map(|(i, r)| tests[i].values(r, &ev.masks[i]))
            .collect();
        let space = a.problem.space().expect("the space was built once");
        let rv = DVector::from_iterator(
            a.slots.len(),
            a.slots.iter().enumerate().map(|(r, &(i, f))| {
                fv[i][f].map_or(a.measured[r] - a.baseline[r], |x| a.measured[r] - x)
            }),
        );
        let achieved = space.whiten(&a.problem.rows(), &rv).norm_squared();
        let before = a.white_residual.norm_squared();
        let predicted = fit.residual.norm_squared();
        let error = diagnose::rms(runs.iter().map(|r| r.score.error));
        verification = Some(rep::Verification {
            effect: effects[e].name.into(),
            value: fit.strength,
            model: m,
            chi2_baseline: before,
            chi2_predicted: predicted,
            chi2_achieved: achieved,
            predicted_reduction: diagnose::reduction(before, predicted),
            achieved_reduction: diagnose::reduction(before, achieved),
            error_baseline: d.baseline_error,
            error,
        });
        best_model = m;
    }
    let next = next_test_of(ev, job, tests, &d, &a)?;
    let best_error = diagnose::rms(ev.scores(&best_model, &all)?.iter().map(|s| s.error));

    let files = campaign::measured_flags(&job.files);
    let run_flags = format!(
        "--strain-rate {} --output-every {} --precision {} --seed {}",
        job.strain_rate,
        job.output_every,
        job.settings().precision.name(),
        job.seed
    );
    // compare loads the saved replicas (packing them again with the best model's emod would
    // give other specimens), so it shows the mean curves of the reports; diagnose starts
    // from the same model, so its packing flags remake them.
    let saved = format!("{} {run_flags}", saved_specimen_flags(job.specimens.len()));
    let diagnose_flags = match &job.pack_flags {
        Some(p) => format!("{p} {run_flags}"),
        None => saved.clone(),
    };
    let tests_flags: String = job.tests.iter().map(|t| format!(" --test {t}")).collect();
    let commands = vec![
        format!("dem-cli compare {files}{tests_flags} --model DIR/model.toml {saved}"),
        format!(
            "dem-cli diagnose {files}{tests_flags} --model DIR/start.toml --candidates {} --budget {} --campaign-replicas {} --noise-prior {} --threads {} {diagnose_flags}",
            job.candidates.join(","),
            job.budget,
            job.campaign_replicas,
            match job.noise_prior {
                NoisePrior::Preset => "preset",
                NoisePrior::None => "none",
            },
            job.threads
        ),
    ];
    let ruled_in: Vec<String> = v.not_ruled_out.iter().map(name_of).collect();
    let largest = order.first().copied();
    let verdict = match (v.decision, v.recommended) {
        (Decision::Effect, Some(e)) => sentence_of(e),
        (Decision::None, _) => {
            let (who, drop) = largest.map_or(("no effect".to_string(), 0.0), |e| {
                (effects[e].name.to_string(), v.evidence[e].chi2_drop)
            });
            format!(
                "No effect explains more than the noise: the largest misfit drop ({who}, {drop:.1}) is below the bar for a claim, {:.1}, which 5 % of campaigns without an effect pass by chance.",
                th.false_alarm
            )
        }
        _ => format!(
            "The campaign needs an effect beyond the base knobs, but the data cannot tell {} apart: each fits within {:.2} of the best.",
            ruled_in.join(", "),
            decision::RULED_OUT
        ),
    };
    let unexplained = v.unexplained.then(|| {
        let best = v.recommended.or(v.best);
        let x = a
            .problem
            .standardized(best, &v.fits[best.map_or(0, |e| e + 1)]);
        let mut list: Vec<rep::Misfit> = a
            .slots
            .iter()
            .enumerate()
            .filter(|(r, _)| x[*r].abs() >= MISFIT_NAMED)
            .map(|(r, &(i, f))| rep::Misfit {
                test: tests[i].name().to_string(),
                feature: FEATURES[f].0,
                stage: STAGES[FEATURES[f].2],
                noise_widths: x[r],
            })
            .collect();
        list.sort_by(|p, q| q.noise_widths.abs().total_cmp(&p.noise_widths.abs()));
        rep::Unexplained {
            chi2: best.map_or(v.chi2_baseline, |e| v.evidence[e].chi2),
            threshold: th.unexplained,
            features: list,
        }
    });
    let k = job.specimens.len();
    let campaign = if job.campaign_replicas == 0 {
        0.0
    } else {
        1.0 / job.campaign_replicas as f64
    };
    let report = rep::Report {
        complete: true,
        tests: tests.iter().map(|t| t.name().to_string()).collect(),
        measured: job.files.iter().map(|f| f.0.clone()).collect(),
        decision: v.decision.name(),
        recommended: v.recommended.map(|e| effects[e].name.to_string()),
        not_ruled_out: ruled_in.clone(),
        unexplained,
        verdict: verdict.clone(),
        baseline: rep::Baseline {
            error_start: d.start_error,
            error: d.baseline_error,
            heldout_error: base_heldout,
            fold_heldout_errors: a.held_out[0].1.clone(),
            chi2: v.chi2_baseline,
            features: a.slots.len(),
            model: d.baseline,
        },
        ranking: ranking.clone(),
        evidence: effects
            .iter()
            .enumerate()
            .map(|(e, d0)| (d0.name.to_string(), v.evidence[e].clone()))
            .collect(),
        detectable_strength: effects
            .iter()
            .enumerate()
            .map(|(e, d0)| (d0.name.to_string(), v.evidence[e].detectable_strength))
            .collect(),
        verification: verification.clone(),
        next_test: next.clone(),
        noise: rep::NoiseReport {
            source: a.source,
            replicas: k,
            campaign_replicas: job.campaign_replicas,
            features: a
                .slots
                .iter()
                .enumerate()
                .map(|(r, &(i, f))| rep::FeatureNoise {
                    test: tests[i].name().to_string(),
                    feature: FEATURES[f].0,
                    unit: FEATURES[f].1,
                    measured: a.measured[r],
                    baseline: a.baseline[r],
                    sd_one_packing: a.sd_one[r],
                    sd_measurement: a.sd_measurement[r],
                    sd_total: a.problem.cov[(r, r)].max(0.0).sqrt(),
                })
                .collect(),
            left_out: a.left_out.clone(),
        },
        thresholds: rep::ThresholdReport {
            bootstrap: *th,
            ruled_out: decision::RULED_OUT,
            false_alarm_rate: decision::FALSE_ALARM,
        },
        detectability: rep::Detectability {
            effects: effects
                .iter()
                .enumerate()
                .map(|(e, d0)| rep::EffectDetectability {
                    effect: d0.name.into(),
                    useful_max: d0.info.useful_max,
                    noise_widths_at_useful_max: v.evidence[e].noise_widths_at_useful_max,
                    knob_share: v.evidence[e].knob_share,
                    cosines: effects
                        .iter()
                        .enumerate()
                        .filter(|&(c, _)| c != e)
                        .map(|(c, d1)| (d1.name.to_string(), a.cosines[e][c]))
                        .collect(),
                })
                .collect(),
            predicted_confusion: rep::Confusion {
                strength: decision::CONFUSION_STRENGTH,
                rows: std::iter::once("none".to_string())
                    .chain(effects.iter().map(|d0| d0.name.to_string()))
                    .collect(),
                columns: std::iter::once("none".to_string())
                    .chain(effects.iter().map(|d0| d0.name.to_string()))
                    .chain(std::iter::once("undecided".to_string()))
                    .collect(),
                shares: a.confusion.clone(),
            },
        },
        best: rep::Best {
            effect: v.recommended.map(|e| effects[e].name.to_string()),
            value: verification.as_ref().map(|x| x.value),
            error: best_error,
            model_file: "model.toml",
            model: best_model,
        },
        commands: commands.clone(),
        commands_note: "DIR is this diagnosis's folder",
        model_runs: ev.runs(),
        replicas: k,
        specimens: (0..k).map(specimen_file).collect(),
        method: [
            ("baseline", format!("COBYLA from the starting model on {}, every test, budget {}, on the pointwise curve error", calibrate::DEFAULT_FIT.join(", "), job.budget)),
            ("features", format!("per compression test: {}; per TWHC test: {} (docs/diagnosis.md), read on the measured strains (pressures) after a {}-point moving average", FEATURES[..features::COMPRESSION].iter().map(|f| f.0).collect::<Vec<_>>().join(", "), FEATURES[features::COMPRESSION..].iter().map(|f| f.0).collect::<Vec<_>>().join(", "), 2 * features::SMOOTH_HALF + 1)),
            ("signatures", format!("at the calibrated baseline, on the same replicas: each base knob moved by {JACOBIAN_STEP} of its unit box, each effect at {SIGNATURE_AT:?} x its useful maximum; an effect's signature is the feature change, joined linearly through the origin and extended to {SIGNATURE_REACH} x the useful maximum")),
            ("noise", format!("one packing's scatter from the replicas (K - 1 = {} degrees of freedom) shrunk towards the shipped prior (weight {}), times 1/K + 1/M (K = {k} replicas, M = {} campaign replicas), plus the measurement noise read off the measured curves' roughness ({} draws)", k.saturating_sub(1), noise::PRIOR_WEIGHT, job.campaign_replicas, noise::MEASUREMENT_DRAWS)),
            ("fit", format!("residual = knob changes (Gaussian prior of {} per unit box) + one effect's signature at a fitted strength, whitened by the noise covariance; chi-square with the knobs solved in closed form", crate::diagnose::signatures::KNOB_PRIOR)),
            ("decision", format!("no effect is ruled out when the largest chi-square drop exceeds the {:.0} % point of {} noise-only campaigns ({:.2}); an effect is ruled out when it fits worse than the best candidate by more than {}; one effect left: effect; several: undecided", 100.0 * (1.0 - decision::FALSE_ALARM), th.draws, th.false_alarm, decision::RULED_OUT)),
            ("heldout_error", "leave one test out: the knobs (and the strength) fitted on the other tests' features predict the one left out; its whitened residual per feature, RMS over folds (noise widths)".to_string()),
            ("campaign_scatter", format!("{campaign} of one packing's variance")),
            ("error", POINTWISE_ERROR.to_string()),
        ]
        .into_iter()
        .collect(),
        record: crate::output::record::keys(&job.record),
    };
    Ok(report)
}
