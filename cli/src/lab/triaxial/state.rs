//! The driver's state and its controls: what a checkpoint saves beside the world (phase,
//! servo integrals, the curve so far, the running peak), the run controls that are not part
//! of the physical test, the stop rules, and the events a tick reports.

use super::frames::Frames;
use super::gauge::{LateralGauge, Meter};
use super::{CurvePoint, Snapshot};
use serde::{Deserialize, Serialize};

/// Run controls that are not part of the physical test.
#[derive(Debug, Clone, Copy, PartialEq, Serialize, Deserialize)]
pub struct Controls {
    /// Time step as a fraction of the critical one (PFC's 0.8; above 1 integration diverges).
    pub dt_safety: f64,
    /// Whether the post-peak stop rules apply. `dem-cli compare` turns them off to run the
    /// model over the measured strain range whatever its own curve does; up to where they
    /// would have stopped it, the curve is the same point for point.
    #[serde(default = "yes")]
    pub post_peak_stop: bool,
    /// Whether the run ends as soon as the peak is confirmed (the curve has stayed below it for
    /// [`POST_PEAK_STRAIN`](super::POST_PEAK_STRAIN) of axial strain, the rule that arms the post-peak stops): for uses
    /// that need the properties up to the peak and the pre-peak curve only
    /// (`--stop-at-peak`). Off by default.
    #[serde(default)]
    pub stop_at_peak: bool,
}

fn yes() -> bool {
    true
}

impl Default for Controls {
    fn default() -> Self {
        Controls {
            dt_safety: dem_core::integrate::DEFAULT_SAFETY,
            post_peak_stop: true,
            stop_at_peak: false,
        }
    }
}

/// Which stop rule ended the run.
#[derive(Debug, Clone, Copy, PartialEq, Eq, Serialize, Deserialize)]
pub enum Stop {
    /// `--max-strain` reached.
    MaxStrain,
    /// Post-peak q below 30 % of the peak.
    Fell,
    /// Post-peak strain twice the strain at peak plus 0.5 %.
    Far,
    /// The peak confirmed, with `--stop-at-peak`.
    Peak,
}

impl Stop {
    /// The text `summary.json` records.
    pub fn text(self) -> &'static str {
        match self {
            Stop::MaxStrain => "reached --max-strain",
            Stop::Fell => "post-peak: q fell below 30 % of the peak",
            Stop::Far => "post-peak: strain reached twice the strain at peak plus 0.5 %",
            Stop::Peak => "--stop-at-peak: the peak confirmed (0.1 % of axial strain below it)",
        }
    }
}

/// Where the test is.
#[derive(Debug, Clone, PartialEq, Serialize, Deserialize)]
pub(super) enum Phase {
    /// All four walls servoed to the isotropic stress.
    Consolidating {
        /// Steps of consolidation so far.
        iterations: u32,
        /// Consecutive steps within 1 % of the target.
        settled: u32,
    },
    /// Platens moving.
    Loading,
    /// Platens backing off from axial strain `from` (which cycle: `cycles_begun` - 1).
    Unloading {
        /// Axial strain where the cycle began.
        from: f64,
    },
    /// Platens reloading back to axial strain `to`.
    Reloading {
        /// Axial strain where the cycle began (and ends).
        to: f64,
    },
    /// A stop rule ended the run.
    Done(Stop),
    /// The stability check failed (the message says where and why).
    Unstable(String),
}

/// The driver's own state: with the world's, everything that decides the rest of the run.
#[derive(Debug, Clone, Serialize, Deserialize)]
pub struct DriverState {
    pub(super) phase: Phase,
    pub(super) integral: [f64; 4],
    pub(super) bonds: usize,
    pub(super) consolidation_steps: u64,
    pub(super) gauge: Option<LateralGauge>,
    pub(super) w0: f64,
    pub(super) h0: f64,
    pub(super) curve: Vec<CurvePoint>,
    /// The candidate frames of `--snapshots` (docs/triaxial.md, "Snapshots").
    pub(super) frames: Frames,
    /// The state at the highest q so far (for the peak's crack picture and frame).
    pub(super) peak_snapshot: Option<Snapshot>,
    pub(super) peak_q: f64,
    pub(super) peak_strain: f64,
    pub(super) meter: Meter,
    /// Energy held at the start, J.
    pub(super) energy0: f64,
    /// Work done on the disks by the walls' imposed motion so far, J.
    pub(super) work: f64,
    /// Each wall's `[fx, fy, vx, vy]` of the last step, whose work is booked with the next
    /// step's force (see `machine::wall_work`).
    pub(super) wall_last: [[f64; 4]; 4],
    /// Step of the last passed stability check.
    pub(super) checked_step: u64,
    /// Cycles begun so far.
    #[serde(default)]
    pub(super) cycles_begun: usize,
    /// The platens' direction factor: 1 loading, -1 unloading, in between while reversing.
    #[serde(default = "one")]
    pub(super) direction: f64,
    /// The adaptive loading's speed factor on the quasi-static rate, in [1, ADAPTIVE_CAP]
    /// (1 throughout at fixed loading).
    pub(super) factor: f64,
    /// The factor the adaptive loading is moving towards.
    pub(super) factor_target: f64,
    /// Platen travel since the last curve point, in steps at the quasi-static rate: a point is
    /// recorded every `steps_per_point` of them, so points stay `output_every` of axial strain
    /// apart whatever the speed (at fixed loading it is the step count).
    pub(super) advance: f64,
    /// Bonds broken when loading began (consolidation may break a few).
    pub(super) broken_at_start: usize,
    /// Whether bonds have begun to break in loading: the adaptive loading stays quasi-static.
    pub(super) cracking: bool,
    /// The last mechanical ratio read (0 before the first reading).
    pub(super) ratio: f64,
}

fn one() -> f64 {
    1.0
}

/// What a tick reports.
#[derive(Debug)]
pub enum Event {
    /// A curve point was recorded: axial strain, the largest axial strain, q (Pa).
    Point(f64, f64, f64),
    /// Candidate frame `id` of `--snapshots` was taken (see [`super::Frames`]).
    Snapshot(usize, Snapshot),
    /// Candidate frame `id` was dropped: it will not be in the final series.
    DropSnapshot(usize),
}
