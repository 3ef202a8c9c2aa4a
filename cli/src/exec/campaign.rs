//! A campaign's model runs as one batch of the run executor: every measured test on every
//! replica specimen, and the mean over the replicas of each test's results. Here, below the
//! commands and beside the executor, so that compare (which judges the runs) does not call
//! down into the executor that calls its runs.

use crate::compare::campaign::{Measured, Property};
use crate::compare::{
    check_twhc, mean_curve, model_max_strain, settings_for, twhc, Outcome, RunSettings,
};
use crate::error::{CliError, Result};
use crate::exec::{self, Task};
use crate::lab::triaxial::{self, CurvePoint, TriaxialResult};
use crate::model::Model;
use crate::specimen::Specimen;

/// Runs the model through every measured test on every replica specimen, as one batch of the
/// run executor ([`exec::run_batch`](crate::exec::run_batch): on `pool`, or on the ranks of an MPI job; each run on
/// one thread, so the results do not depend on where it ran), and gives each test the mean
/// curve over the replicas (replica `k` runs with the seed plus `k`, as diagnose's runs do;
/// one specimen gives its run unchanged). `max_strain` bounds the runs behind scalar
/// properties, curves go as far as [`model_max_strain`](crate::compare::model_max_strain); `stop_at_peak` ends every
/// compression run once its peak is confirmed (see [`triaxial::Controls::stop_at_peak`]; for
/// campaigns that [`needs_post_peak`](crate::compare::needs_post_peak) finds nothing in). TWHC tests run on `annuli`
/// ([`crate::compare::twhc::annuli`]; empty when the campaign has none). A mean result keeps the first
/// replica's bookkeeping (particles, bonds, steps, stop reason). `done` is called as each run
/// ends, for a progress display.
#[allow(clippy::too_many_arguments)]
pub fn run_campaign(
    measured: &[Measured],
    specs: &[Specimen],
    annuli: &[Specimen],
    model: &Model,
    settings: &RunSettings,
    max_strain: f64,
    stop_at_peak: bool,
    pool: &rayon::ThreadPool,
    done: &(dyn Fn() + Sync),
) -> Result<Vec<Outcome>> {
    for m in measured {
        if let (Measured::Twhc(t), Some(a)) = (m, annuli.first()) {
            check_twhc(t, a.rmin, a.rratio)?;
        }
    }
    if annuli.is_empty() && measured.iter().any(|m| matches!(m, Measured::Twhc(_))) {
        return Err(CliError::Other(
            "internal: TWHC tests without annuli".into(),
        ));
    }
    // The runs each test needs: none for a table of bulk density alone.
    let plan: Vec<Option<(f64, f64, bool, RunSettings)>> = measured
        .iter()
        .map(|m| match m {
            Measured::Curve(t) => Some((
                t.confining,
                model_max_strain(t),
                false,
                settings_for(t, settings),
            )),
            Measured::Scalar(t) => t
                .properties
                .iter()
                .any(|p| p.0 != Property::BulkDensity)
                .then_some((t.confining, max_strain, true, *settings)),
            Measured::Twhc(_) => None,
        })
        .collect();
    // The compression runs, test by test, then the TWHC runs.
    let mut tasks: Vec<Task> = Vec::new();
    for p in plan.iter().flatten() {
        let &(confining, strain, post_peak_stop, mine) = p;
        tasks.extend((0..specs.len()).map(|k| Task::Compression {
            replica: k,
            model: *model,
            settings: mine.replica(k),
            confining,
            max_strain: strain,
            controls: triaxial::Controls {
                post_peak_stop,
                stop_at_peak,
                ..Default::default()
            },
        }));
    }
    for m in measured {
        if let Measured::Twhc(t) = m {
            tasks.extend((0..annuli.len()).map(|k| Task::Twhc {
                replica: k,
                test: t.clone(),
                model: *model,
                settings: settings.replica(k),
            }));
        }
    }
    struct Counted<'a>(&'a (dyn Fn() + Sync));
    impl exec::Watch for Counted<'_> {
        fn after(&self, _: usize, _: &exec::Output) -> Result<()> {
            (self.0)();
            Ok(())
        }
    }
    let on = exec::Specimens { specs, annuli };
    let mut results = Vec::new();
    let mut hole_runs = Vec::new();
    for out in exec::run_batch(pool, on, &tasks, &Counted(done))? {
        match out {
            exec::Output::Compression(c) => results.push(c.result()?),
            exec::Output::Twhc(c) => hole_runs.push(c),
            exec::Output::Sweep(_) => {
                return Err(CliError::Other(
                    "internal: a sweep's run in a campaign".into(),
                ))
            }
        }
    }
    let mut results = results.into_iter();
    let mut hole_runs = hole_runs.into_iter();
    let mut outcomes = Vec::new();
    for (m, p) in measured.iter().zip(&plan) {
        let mean = match p {
            Some(_) => {
                let mine: Vec<TriaxialResult> = results.by_ref().take(specs.len()).collect();
                let curves: Vec<Vec<CurvePoint>> = mine.iter().map(|r| r.curve.clone()).collect();
                let mut first = mine.into_iter().next().expect("one replica or more");
                first.curve = mean_curve(&curves);
                Some(first)
            }
            None => None,
        };
        outcomes.push(match m {
            Measured::Curve(_) => Outcome::Curve(mean.expect("a curve test is run")),
            Measured::Twhc(_) => {
                let mine: Vec<_> = hole_runs.by_ref().take(annuli.len()).collect();
                let (p, c) = twhc::mean_curve(&mine);
                Outcome::Twhc(p, c)
            }
            _ => Outcome::Scalar(mean),
        });
    }
    Ok(outcomes)
}
