//! diagnose.json as types: what a script reads of a diagnosis (docs/diagnosis.md, "Output").
//! The fields of the first version (`baseline.heldout_error`, `ranking[]` with `effect`,
//! `value`, `reduction`, `stages`, and `verdict`) keep their names and meaning so that
//! scripts go on working; the decision and its evidence are new.

use super::decision::{Evidence, Thresholds};
use super::noise::Source;
use crate::model::Model;
use serde::Serialize;
use std::collections::BTreeMap;

/// The whole report of a finished diagnosis.
#[derive(Debug, Clone, Serialize)]
pub struct Report {
    /// Always true here (an interrupted diagnosis writes `Interrupted`).
    pub complete: bool,
    /// The curve tests diagnosed.
    pub tests: Vec<String>,
    /// The measurement files.
    pub measured: Vec<String>,
    /// `effect`, `none` or `undecided`.
    pub decision: &'static str,
    /// The effect recommended with `effect`.
    pub recommended: Option<String>,
    /// The candidates the data do not rule out (`none` among them where no effect is needed).
    pub not_ruled_out: Vec<String>,
    /// A misfit beyond the knobs and the noise that no registered effect explains, or null.
    pub unexplained: Option<Unexplained>,
    /// The decision in one sentence.
    pub verdict: String,
    /// The calibrated baseline.
    pub baseline: Baseline,
    /// Every candidate effect, the strongest evidence first.
    pub ranking: Vec<Ranked>,
    /// Per effect: its evidence.
    pub evidence: BTreeMap<String, Evidence>,
    /// Per effect: the smallest strength this campaign could have detected (80 % of the
    /// time), null where not within the fitted range.
    pub detectable_strength: BTreeMap<String, Option<f64>>,
    /// The recommended effect run at its fitted point: predicted against achieved.
    pub verification: Option<Verification>,
    /// The lab test that would separate the candidates best, or null when the decision needs
    /// none (an effect decided, or no effect with the power to have seen one).
    pub next_test: Option<NextTest>,
    /// The noise the features were judged against.
    pub noise: NoiseReport,
    /// The decision's thresholds.
    pub thresholds: ThresholdReport,
    /// How separable the effects are on this campaign.
    pub detectability: Detectability,
    /// The model written to model.toml.
    pub best: Best,
    /// Commands that reproduce the figures (DIR is this folder).
    pub commands: Vec<String>,
    /// What DIR means.
    pub commands_note: &'static str,
    /// Model runs made (each on every replica).
    pub model_runs: usize,
    /// Replica specimens per model run.
    pub replicas: usize,
    /// Their files.
    pub specimens: Vec<String>,
    /// The method in words.
    pub method: BTreeMap<&'static str, String>,
    /// The diagnosis's record of its run (crate::output::record), for `dem-cli rerun`.
    #[serde(flatten)]
    pub record: serde_json::Map<String, serde_json::Value>,
}

/// The baseline's part.
#[derive(Debug, Clone, Serialize)]
pub struct Baseline {
    /// Pointwise error of the starting model.
    pub error_start: f64,
    /// Pointwise error after the calibration (every test).
    pub error: f64,
    /// Held-out error in noise widths: per fold (one test left out), the knobs refitted on
    /// the other tests' features and the one left out predicted; RMS over folds.
    pub heldout_error: f64,
    /// Per fold.
    pub fold_heldout_errors: Vec<f64>,
    /// χ² of the features with the knobs refitted.
    pub chi2: f64,
    /// Features in the fit.
    pub features: usize,
    /// The calibrated model.
    pub model: Model,
}

/// One effect in the ranking.
#[derive(Debug, Clone, Serialize)]
pub struct Ranked {
    /// Its name.
    pub effect: String,
    /// Its fitted strength.
    pub value: f64,
    /// The strength's unit.
    pub unit: &'static str,
    /// Held-out error in noise widths (as the baseline's).
    pub heldout_error: f64,
    /// 1 - its held-out error over the baseline's.
    pub reduction: f64,
    /// Per fold.
    pub fold_heldout_errors: Vec<f64>,
    /// The stages whose features it repairs.
    pub stages: Vec<&'static str>,
    /// Its χ² drop (the ranking's key).
    pub chi2_drop: f64,
    /// Whether the data rule it out.
    pub ruled_out: bool,
    /// A sentence.
    pub sentence: String,
}

/// A misfit no registered effect explains.
#[derive(Debug, Clone, Serialize)]
pub struct Unexplained {
    /// χ² left after the best candidate.
    pub chi2: f64,
    /// The bar (99 % of noise-only campaigns stay below it).
    pub threshold: f64,
    /// The features carrying it, largest first.
    pub features: Vec<Misfit>,
}

/// One feature's misfit after the best candidate.
#[derive(Debug, Clone, Serialize)]
pub struct Misfit {
    /// Test name.
    pub test: String,
    /// Feature name.
    pub feature: &'static str,
    /// Its stage.
    pub stage: &'static str,
    /// Measured minus fitted model, in noise widths.
    pub noise_widths: f64,
}

/// The verification run.
#[derive(Debug, Clone, Serialize)]
pub struct Verification {
    /// The effect.
    pub effect: String,
    /// Its strength.
    pub value: f64,
    /// The model run.
    pub model: Model,
    /// χ² of the features (no refit) at the calibrated baseline.
    pub chi2_baseline: f64,
    /// What the linear model predicted at the fitted point.
    pub chi2_predicted: f64,
    /// What the run gave.
    pub chi2_achieved: f64,
    /// 1 - predicted / baseline.
    pub predicted_reduction: f64,
    /// 1 - achieved / baseline.
    pub achieved_reduction: f64,
    /// Pointwise error (every test) of the baseline and of the fitted point.
    pub error_baseline: f64,
    /// Of the fitted point.
    pub error: f64,
}

/// The noise model.
#[derive(Debug, Clone, Serialize)]
pub struct NoiseReport {
    /// Where the packing scatter came from.
    pub source: Source,
    /// Replicas of the model runs.
    pub replicas: usize,
    /// The campaign's scatter, as the mean of this many model specimens.
    pub campaign_replicas: usize,
    /// Per feature in the fit.
    pub features: Vec<FeatureNoise>,
    /// Features the campaign's tests do not define, or some model run did not.
    pub left_out: Vec<String>,
}

/// One feature's values and noise.
#[derive(Debug, Clone, Serialize)]
pub struct FeatureNoise {
    /// Test.
    pub test: String,
    /// Feature.
    pub feature: &'static str,
    /// Its unit.
    pub unit: &'static str,
    /// Measured value.
    pub measured: f64,
    /// The calibrated baseline's.
    pub baseline: f64,
    /// One replica's packing scatter (standard deviation).
    pub sd_one_packing: f64,
    /// Measurement noise.
    pub sd_measurement: f64,
    /// The residual's total (model mean, campaign and measurement).
    pub sd_total: f64,
}

/// Thresholds.
#[derive(Debug, Clone, Serialize)]
pub struct ThresholdReport {
    /// From the bootstrap.
    #[serde(flatten)]
    pub bootstrap: Thresholds,
    /// The ruled-out margin.
    pub ruled_out: f64,
    /// The designed false-alarm rate.
    pub false_alarm_rate: f64,
}

/// Separability of the effects on this campaign.
#[derive(Debug, Clone, Serialize)]
pub struct Detectability {
    /// Per effect.
    pub effects: Vec<EffectDetectability>,
    /// The decisions this campaign's noise and signatures predict for hidden effects at
    /// `confusion_strength` x the useful maximum: rows (truth) and columns (decided).
    pub predicted_confusion: Confusion,
}

/// One effect's separability.
#[derive(Debug, Clone, Serialize)]
pub struct EffectDetectability {
    /// Effect.
    pub effect: String,
    /// Its useful maximum.
    pub useful_max: f64,
    /// Its signature beyond the knobs at the useful maximum, noise widths.
    pub noise_widths_at_useful_max: f64,
    /// Share the knobs reproduce.
    pub knob_share: f64,
    /// Cosine to each other effect beyond the knobs (1: indistinguishable).
    pub cosines: BTreeMap<String, f64>,
}

/// A confusion matrix of shares.
#[derive(Debug, Clone, Serialize)]
pub struct Confusion {
    /// The hidden effects' strength as a fraction of their useful maximum.
    pub strength: f64,
    /// Truth labels.
    pub rows: Vec<String>,
    /// Decision labels.
    pub columns: Vec<String>,
    /// Shares, rows by columns.
    pub shares: Vec<Vec<f64>>,
}

/// The model written to model.toml.
#[derive(Debug, Clone, Serialize)]
pub struct Best {
    /// The effect in it, if any.
    pub effect: Option<String>,
    /// Its value.
    pub value: Option<f64>,
    /// Its pointwise error on every test.
    pub error: f64,
    /// The file.
    pub model_file: &'static str,
    /// The model.
    pub model: Model,
}

/// The next test asked for.
#[derive(Debug, Clone, Serialize)]
pub struct NextTest {
    /// The best test of the grid.
    #[serde(flatten)]
    pub best: TestOption,
    /// The next best.
    pub alternatives: Vec<TestOption>,
    /// The hypotheses it separates (`none` among them where no effect is one).
    pub candidates: Vec<String>,
    /// Their strengths, as the separation assumes them.
    pub candidate_strengths: Vec<f64>,
    /// How well the campaign as it is separates them.
    pub today: TestScore,
    /// What to say to the lab.
    pub sentence: String,
    /// The rows to add to the campaign file, with the measured columns to fill in.
    pub template: String,
    /// Every test of the grid, in the grid's order.
    pub grid: Vec<TestOption>,
    /// Model runs made for the grid.
    pub model_runs: usize,
    /// Grid tests left out because a model run of theirs failed, each with why.
    pub failed: Vec<String>,
}

/// One test of the grid and how well it would separate the candidates.
#[derive(Debug, Clone, Serialize)]
pub struct TestOption {
    /// Its name in a campaign.
    pub test: String,
    /// `uniaxial`, `triaxial` or `twhc`.
    pub kind: &'static str,
    /// Confining stress, MPa (0 for uniaxial and TWHC tests).
    pub confining_mpa: f64,
    /// The model's axial strain rate for it, 1/s (null for a TWHC test).
    pub strain_rate_per_s: Option<f64>,
    /// The rate as a multiple of the lab's.
    pub rate_factor: f64,
    /// The rate of the external pressure of a TWHC test in the model, MPa/s (null for the
    /// compression tests).
    pub pressure_rate_mpa_per_s: Option<f64>,
    /// How well the campaign with it added separates the candidates.
    #[serde(flatten)]
    pub score: TestScore,
}

/// How well a set of tests separates the candidates.
#[derive(Debug, Clone, Serialize)]
pub struct TestScore {
    /// The hardest pair's noise-free gap, noise widths.
    pub expected_separation: f64,
    /// The hardest pair: the hypothesis that made the data, the one they are taken for.
    pub hardest_pair: Vec<String>,
    /// The mean chance over the candidate pairs that the decision tells them apart.
    pub pairs_told_apart: f64,
    /// Every ordered pair.
    pub pairs: Vec<PairGap>,
}

/// One ordered pair's gap.
#[derive(Debug, Clone, Serialize)]
pub struct PairGap {
    /// The hypothesis that made the data.
    pub truth: String,
    /// The one fitted to them.
    pub taken_for: String,
    /// The χ² it leaves, noise-free.
    pub chi2: f64,
    /// The chance the decision tells them apart.
    pub chance: f64,
}
