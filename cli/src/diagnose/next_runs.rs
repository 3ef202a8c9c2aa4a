//! The next test's model runs and its choice: at the calibrated baseline, the baseline, each
//! knob probe and each candidate effect run on every grid test (on the same replicas), each
//! grid test's rows added to the problem, and the grid ranked by how well it would separate
//! the candidates, as diagnose.json's `next_test`.

use crate::diagnose::analysis::Analysis;
use crate::diagnose::evaluator::Evaluator;
use crate::diagnose::features::{self, Values};
use crate::diagnose::job::{Job, NoisePrior};
use crate::diagnose::lab::{LabTest, Run};
use crate::diagnose::next_test::{self, TestKind};
use crate::diagnose::noise::{self, Slot};
use crate::diagnose::report as rep;
use crate::diagnose::runs::Diagnosis;
use crate::error::{CliError, Result};
use crate::model::Model;
use nalgebra::{DMatrix, DVector};

/// The next test: the grid's model runs at the calibrated baseline (the baseline, each knob
/// probe, each candidate effect at its strength, on the same replicas) and the grid ranked
/// by how well each test would separate the candidates; `None` when the decision needs no
/// further test or the grid is off.
pub(crate) fn next_test_of(
    ev: &Evaluator,
    job: &Job,
    tests: &[LabTest],
    d: &Diagnosis,
    a: &Analysis,
) -> Result<Option<rep::NextTest>> {
    if job.grid.is_empty() {
        return Ok(None);
    }
    let Some(cands) = next_test::candidates(&a.verdict, &a.problem.useful_max) else {
        return Ok(None);
    };
    let effects = job.effects();
    let n = tests.len();
    let mut models = vec![d.baseline];
    models.extend(d.probes.iter().copied());
    let mut effect_run: Vec<Option<(f64, usize)>> = vec![None; effects.len()];
    for c in &cands {
        if let Some(e) = c.effect {
            let s = c.strength.min(effects[e].info.max);
            let mut m = d.baseline;
            m.set(effects[e].name, s)?;
            effect_run[e] = Some((s, models.len()));
            models.push(m);
        }
    }
    let per = models.len();
    let pairs: Vec<(Model, usize)> = (0..job.grid.len())
        .flat_map(|g| models.iter().map(move |m| (*m, n + g)))
        .collect();
    let name_of = |c: Option<usize>| c.map_or("none".to_string(), |e| effects[e].name.to_string());
    crate::progress::note(&format!(
        "next test: separating {} on {} grid test(s): {} model runs",
        cands
            .iter()
            .map(|c| name_of(c.effect))
            .collect::<Vec<_>>()
            .join(", "),
        job.grid.len(),
        pairs.len()
    ));
    // A grid test whose model runs fail (an unstable run at a rate or stress the campaign never
    // asked of the model) is left out of the ranking, said why, and the others go on; the
    // campaign's own runs are not at stake here.
    let mut failed: Vec<String> = Vec::new();
    crate::exec::phase("the next test's grid");
    let mut grid_runs: Vec<Option<Vec<Run>>> = Vec::with_capacity(job.grid.len());
    for (g, chunk) in pairs.chunks(per).enumerate() {
        match ev.assess(chunk) {
            Ok(r) => grid_runs.push(Some(r)),
            Err(e @ CliError::Interrupted(_)) => return Err(e),
            Err(e) => {
                let why = format!("{}: a model run failed: {e}", job.grid[g].name());
                crate::progress::note(&format!("next test: {why}"));
                failed.push(why);
                grid_runs.push(None);
            }
        }
    }
    let k = job.specimens.len();
    let campaign = if job.campaign_replicas == 0 {
        0.0
    } else {
        1.0 / job.campaign_replicas as f64
    };
    let scale = 1.0 / k.max(1) as f64 + campaign;
    // The lab measures the new test as it measured the campaign: each feature's measurement
    // noise relative to its value, averaged over the campaign's tests; a compression feature
    // no campaign test defines is not measured in the new one either. A TWHC test asked of a
    // campaign without one is taken as measured to `TWHC_MEASUREMENT_REL`.
    let mut rel = [(0.0f64, 0usize); features::COUNT];
    for (r, &(_, f)) in a.slots.iter().enumerate() {
        rel[f].0 += a.sd_measurement[r] / a.baseline[r].abs().max(noise::PRIOR_SCALE[f]);
        rel[f].1 += 1;
    }
    if !tests.iter().any(LabTest::is_twhc) {
        for (j, &x) in TWHC_MEASUREMENT_REL.iter().enumerate() {
            rel[features::COMPRESSION + j] = (x, 1);
        }
    }
    let ff = a.thresholds.false_alarm;
    let mut seps = Vec::with_capacity(job.grid.len());
    for (g, runs) in grid_runs.iter().enumerate() {
        let Some(runs) = runs else {
            seps.push(None);
            continue;
        };
        let grid_test = &ev.tests[n + g];
        let vals: Vec<Values> = runs
            .iter()
            .map(|r| grid_test.values(r, &[true; features::COUNT]))
            .collect();
        let base = if grid_test.is_twhc() {
            vals[0]
        } else {
            features::extract(&runs[0].mean)
        };
        let kept: Vec<usize> = (0..features::COUNT)
            .filter(|&f| rel[f].1 > 0 && base[f].is_some() && vals.iter().all(|v| v[f].is_some()))
            .collect();
        if kept.len() < 2 {
            seps.push(None);
            continue;
        }
        let m1 = kept.len();
        let vec_of =
            |v: &Values| DVector::from_iterator(m1, kept.iter().map(|&f| v[f].unwrap_or(0.0)));
        let f0 = vec_of(&vals[0]);
        let mut jac = DMatrix::zeros(m1, d.steps.len());
        for j in 0..d.steps.len() {
            jac.set_column(j, &((vec_of(&vals[1 + j]) - &f0) / d.steps[j]));
        }
        let deltas = effect_run
            .iter()
            .map(|x| x.map(|(s, at)| (s, vec_of(&vals[at]) - &f0)))
            .collect();
        let slots: Vec<Slot> = kept.iter().map(|&f| (n + g, f)).collect();
        let sets: Vec<Vec<DVector<f64>>> = runs
            .iter()
            .filter_map(|r| {
                r.replicas
                    .iter()
                    .map(|v| {
                        kept.iter()
                            .map(|&f| v[f])
                            .collect::<Option<Vec<f64>>>()
                            .map(DVector::from_vec)
                    })
                    .collect::<Option<Vec<_>>>()
            })
            .filter(|v| v.len() == k)
            .collect();
        let (one, _) = noise::packing(
            &sets,
            &f0,
            &slots,
            &ev.disks,
            job.noise_prior == NoisePrior::Preset,
        );
        let meas = DMatrix::from_diagonal(&DVector::from_iterator(
            m1,
            kept.iter().enumerate().map(|(r, &f)| {
                let sd = rel[f].0 / rel[f].1 as f64 * f0[r].abs().max(noise::PRIOR_SCALE[f]);
                sd * sd
            }),
        ));
        let rows = next_test::Rows {
            test: n + g,
            jacobian: jac,
            deltas,
            cov: one
                * (scale
                    + if grid_test.is_twhc() && campaign > 0.0 {
                        1.0 - campaign
                    } else {
                        0.0
                    })
                + meas,
        };
        seps.push(next_test::separation(
            &next_test::augmented(&a.problem, &rows),
            &cands,
            ff,
        ));
    }
    let today = next_test::separation(&a.problem, &cands, ff)
        .unwrap_or(next_test::Separation { gaps: Vec::new() });
    let order = next_test::ranked(&seps);
    let Some(&first) = order.first() else {
        crate::progress::note("next test: no grid test defines enough features to be scored");
        return Ok(None);
    };
    let score = |s: &next_test::Separation| rep::TestScore {
        expected_separation: s.widths(),
        hardest_pair: s
            .hardest()
            .map_or(Vec::new(), |h| vec![name_of(h.truth), name_of(h.taken_for)]),
        pairs_told_apart: s.chance(),
        pairs: s
            .gaps
            .iter()
            .map(|x| rep::PairGap {
                truth: name_of(x.truth),
                taken_for: name_of(x.taken_for),
                chi2: x.chi2,
                chance: x.chance,
            })
            .collect(),
    };
    let option = |g: usize| -> Option<rep::TestOption> {
        let t = &job.grid[g];
        let twhc = t.kind == TestKind::Twhc;
        seps[g].as_ref().map(|s| rep::TestOption {
            test: t.name(),
            kind: t.kind.name(),
            confining_mpa: t.confining / 1e6,
            strain_rate_per_s: (!twhc).then_some(t.strain_rate),
            rate_factor: t.rate_factor,
            pressure_rate_mpa_per_s: twhc.then_some(crate::lab::twhc::DEFAULT_PRESSURE_RATE),
            score: score(s),
        })
    };
    let best = option(first).expect("ranked tests are scored");
    let alternatives: Vec<rep::TestOption> = order
        .iter()
        .skip(1)
        .take(1)
        .filter_map(|&g| option(g))
        .collect();
    let t = &job.grid[first];
    let hard = best.score.hardest_pair.clone();
    let sentence = format!(
        "run {}{}: it separates {} from {} (the hardest pair) by about {:.1} noise widths (today {:.1}), and tells {:.0} % of the candidate pairs apart (today {:.0} %)",
        t.words(),
        order
            .get(1)
            .map_or(String::new(), |&g| format!(", or {}", job.grid[g].words())),
        hard.first().map_or("-", |s| s.as_str()),
        hard.get(1).map_or("-", |s| s.as_str()),
        best.score.expected_separation,
        today.widths(),
        100.0 * best.score.pairs_told_apart,
        100.0 * today.chance(),
    );
    let rated = t.rate_factor != 1.0
        || tests
            .iter()
            .filter_map(LabTest::curve)
            .any(|x| x.strain_rate.is_some());
    let template = if t.kind == TestKind::Twhc {
        format!(
            "test,kind,pressure_mpa,convergence_mm\n{},twhc,PRESSURE_MPA,CONVERGENCE_MM\n",
            t.name()
        )
    } else {
        format!(
        "test,kind,confining_mpa,axial_strain,lateral_strain,deviatoric_mpa{}\n{},{},{},AXIAL_STRAIN,LATERAL_STRAIN,DEVIATORIC_MPA{}\n",
        if rated { ",strain_rate_per_s" } else { "" },
        t.name(),
        t.kind.name(),
        t.confining / 1e6,
        if rated { format!(",{}", t.strain_rate) } else { String::new() }
        )
    };
    Ok(Some(rep::NextTest {
        best,
        alternatives,
        candidates: cands.iter().map(|c| name_of(c.effect)).collect(),
        candidate_strengths: cands.iter().map(|c| c.strength).collect(),
        today: score(&today),
        sentence,
        template,
        grid: (0..job.grid.len()).filter_map(option).collect(),
        model_runs: pairs.len(),
        failed,
    }))
}

/// The measurement noise of a TWHC test's features (elastic convergence, failure pressure,
/// convergence past failure), relative, when the campaign has no TWHC test to read it from:
/// a borehole gauge reading to a few micrometres on a curve sampled every 0.25 MPa (the
/// hidden-effect maker's `TWHC_NOISE_MM`), propagated through the features' fits.
const TWHC_MEASUREMENT_REL: [f64; 3] = [0.02, 0.03, 0.02];
