//! The statistics of `dem-cli diagnose`: which registered effect the model lacks, judged
//! against the campaign's own noise with the base knobs projected out (docs/diagnosis.md).
//!
//! The pipeline, one module a stage: [`lab`] runs the campaign's compression and TWHC tests
//! on the replicas; [`features`] reads each curve's modulus, Poisson's ratio, crack-damage
//! stress, dilatancy, peak, drop and residual (a TWHC curve's elastic convergence, failure
//! pressure and convergence past failure); [`noise`] estimates their
//! covariance (packing scatter from the paired replicas with a shipped prior, measurement
//! noise from the curves' roughness); [`signatures`] holds the linear model around the
//! calibrated baseline (knob Jacobian, each effect's signature) in whitened form, knobs
//! projected out; [`decision`] turns it into `effect`, `none` or `undecided`, with thresholds
//! from a bootstrap of noise-only campaigns; [`next_test`] picks the lab test that would
//! separate what is left undecided; [`report`] is the typed diagnose.json. [`curve`]
//! keeps the pointwise curve score that the baseline's calibration minimises.
//!
//! What `dem-cli diagnose` (cmd/diagnose.rs: flags, run, outputs) drives through them:
//! [`job`], the checkpointed configuration and the campaign's tests; [`grid`], the next
//! test's grid; [`evaluator`], the model runs through their cache and the COBYLA fit;
//! [`runs`], the runs in order; [`analysis`], the statistics of those runs; [`next_runs`],
//! the next test's runs and choice; [`conclusion`], from all that to the [`report`].

pub mod analysis;
pub mod conclusion;
pub mod curve;
pub mod decision;
pub mod evaluator;
pub mod features;
pub mod grid;
pub mod job;
pub mod lab;
pub mod next_runs;
pub mod next_test;
pub mod noise;
pub mod report;
pub mod runs;
pub mod signatures;

pub use curve::{assess, reduction, rms, score, Score};
