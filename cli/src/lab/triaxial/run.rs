//! Running a compression test to its end in one call, with the law's effect type chosen
//! once from the model (the checkpointed commands drive [`Test`] through `crate::run`).

use super::{Controls, Event, Test, TriaxialConfig, TriaxialResult};
use crate::error::Result;
use crate::model::Model;
use crate::specimen::Specimen;
use dem_core::law::effects::WithLaw;
use dem_core::prelude::*;

/// Runs the test; `progress(strain, max_strain, q)` is called at every curve point.
pub fn run<R: Real>(
    spec: &Specimen,
    model: &Model,
    cfg: &TriaxialConfig,
    progress: impl FnMut(f64, f64, f64),
) -> Result<TriaxialResult> {
    run_with::<R>(spec, model, cfg, true, progress)
}

/// [`run`] with the run controls `controls` (stop rules, time-step safety factor).
pub fn run_controlled<R: Real>(
    spec: &Specimen,
    model: &Model,
    cfg: &TriaxialConfig,
    controls: Controls,
    progress: impl FnMut(f64, f64, f64),
) -> Result<TriaxialResult> {
    struct Go<'a, P> {
        spec: &'a Specimen,
        model: &'a Model,
        cfg: &'a TriaxialConfig,
        controls: Controls,
        progress: P,
    }
    impl<R: Real, P: FnMut(f64, f64, f64)> WithLaw<R> for Go<'_, P> {
        type Out = Result<TriaxialResult>;
        fn run<E: EffectSet<R>>(self) -> Self::Out {
            run_effect_controlled::<R, E>(
                self.spec,
                self.model,
                self.cfg,
                self.controls,
                self.progress,
            )
        }
    }
    let go = Go {
        spec,
        model,
        cfg,
        controls,
        progress,
    };
    dem_core::law::effects::dispatch::<R, _>(&model.effects, go)
}

/// [`run`], with the post-peak stop rules optional (see [`Controls::post_peak_stop`]).
/// The law's effect type is chosen once, from the model's effect values.
pub fn run_with<R: Real>(
    spec: &Specimen,
    model: &Model,
    cfg: &TriaxialConfig,
    post_peak_stop: bool,
    progress: impl FnMut(f64, f64, f64),
) -> Result<TriaxialResult> {
    let controls = Controls {
        post_peak_stop,
        ..Controls::default()
    };
    run_controlled::<R>(spec, model, cfg, controls, progress)
}

/// [`run_controlled`] with the effect type `E`.
fn run_effect_controlled<R: Real, E: EffectSet<R>>(
    spec: &Specimen,
    model: &Model,
    cfg: &TriaxialConfig,
    controls: Controls,
    mut progress: impl FnMut(f64, f64, f64),
) -> Result<TriaxialResult> {
    let mut t = Test::<R, E>::new(spec, model, cfg, controls)?;
    let mut snapshots = Vec::new();
    let mut events = |e: Event| match e {
        Event::Point(e, max, q) => progress(e, max, q),
        Event::Snapshot(_, s) => snapshots.push(s),
    };
    while !t.done() {
        t.tick(&mut events)?;
    }
    let mut r = t.result();
    r.snapshots = snapshots;
    Ok(r)
}
