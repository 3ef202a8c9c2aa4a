//! The biaxial ("triaxial" in 2D) and uniaxial compression test.
//!
//! Four rigid walls: two platens (bottom and top) and two side walls. First the specimen is
//! consolidated: all four walls are servo-controlled to the confining stress (or, for a UCS
//! test, to a light seating stress). Then the platens move towards each other at constant
//! speed while the side walls' servo holds the confining stress (at 0 MPa they step away and
//! the specimen stands free).
//!
//! Stop rule (docs/triaxial.md): the run ends at `max_strain`, or once past the peak (below it
//! for 0.1 % of axial strain) when the deviatoric stress has fallen below 30 % of the peak, or when the axial strain reaches
//! twice the strain at peak plus 0.5 % (the post-peak curve has been followed as far again as
//! the pre-peak one).
//!
//! Loading ([`Loading`]): at the fixed rate, or adaptive, where the platens run up to
//! [`ADAPTIVE_CAP`] times the quasi-static rate while the assembly is near equilibrium (PFC's
//! mechanical ratio) and no bond has broken, and come back to the quasi-static rate at the
//! onset of bond breakage (docs/triaxial.md, "Adaptive loading").

//!
//! The run is a state machine ([`Test`]): one [`Test::tick`] is one time step plus its
//! bookkeeping, and everything that decides the future lives either in the world or in
//! [`DriverState`], so a checkpoint taken between two ticks resumes to the same bits. Every
//! [`CHECK_EVERY`] steps, and before every curve point, a stability check looks for
//! non-finite values, disks that passed through a wall, and energy made from nothing.

mod analysis;
mod curve;
mod frame;
mod gauge;
mod machine;
mod run;
mod state;

pub use super::{CHECK_EVERY, ENERGY_BLOWUP};
pub use analysis::{cycles, summarise, CurveSummary, CycleSummary};
pub use curve::{snapshot, CurvePoint, Snapshot, TriaxialResult};
pub use machine::Test;
pub use run::{run, run_controlled, run_with};
use serde::{Deserialize, Serialize};
pub use state::{Controls, DriverState, Event, Stop};

/// Settings of one compression test (SI).
#[derive(Debug, Clone, Copy, PartialEq, Serialize, Deserialize)]
pub struct TriaxialConfig {
    /// Confining stress, Pa (0 for UCS).
    pub confining: f64,
    /// Axial strain rate, 1/s (each platen moves at rate * H / 2).
    pub strain_rate: f64,
    /// Largest axial strain before the run stops regardless.
    pub max_strain: f64,
    /// Axial strain between curve points.
    pub output_every: f64,
    /// Threads.
    pub threads: usize,
    /// Seed for per-bond random draws.
    pub seed: u64,
    /// Particle snapshots to take during loading (0 = none).
    pub snapshots: usize,
    /// Unload-reload cycles (none by default).
    #[serde(default)]
    pub cycles: Cycles,
    /// How the platen speed is chosen: `strain_rate` throughout, or adaptive on top of it.
    #[serde(default)]
    pub loading: Loading,
}

/// How the platens are driven.
#[derive(Debug, Clone, Copy, PartialEq, Eq, Default, Serialize, Deserialize, clap::ValueEnum)]
pub enum Loading {
    /// The strain rate throughout (after the start ramp).
    #[default]
    Fixed,
    /// Up to `ADAPTIVE_CAP` x the strain rate while the assembly is near equilibrium and no
    /// bond has broken; back to the strain rate itself once bonds begin to break.
    Adaptive,
}

impl Loading {
    /// The name `summary.json` records.
    pub fn name(self) -> &'static str {
        match self {
            Loading::Fixed => "fixed",
            Loading::Adaptive => "adaptive",
        }
    }
}

/// The loading of a run given no rate (`--loading`'s default). Fixed until the checks of
/// docs/triaxial.md ("Adaptive loading") make the case for adaptive.
pub const DEFAULT_LOADING: Loading = Loading::Fixed;

/// Default axial strain rate, 1/s: quasi-static at the default resolution, since halving it
/// to 0.0625/s changed the UCS by -0.5 % (docs/triaxial.md; 0.25 -> 0.125 had changed it by
/// -2.7 % before calibration). In the calibrated 2 MPa triaxial, 0.25 -> 0.125 changes the
/// peak by -1.2 %, which is what a user trading accuracy for a 2x faster run gives up.
pub const DEFAULT_STRAIN_RATE: f64 = 0.125;
/// Default largest axial strain.
pub const DEFAULT_MAX_STRAIN: f64 = 0.05;

/// Most the adaptive loading speeds the platens up, as a multiple of the quasi-static rate.
/// Why 8: at the default 0.125 /s it is 1 /s, the strain rate at which `rate_strength` begins
/// to strengthen bonds, so the fast stage never reaches the rates that effect reads; and the
/// platens then move at 2 % of `c x strain at peak`, still well below the speeds where the
/// elastic response lags (docs/triaxial.md: 0.5 /s moved E by 1 %). A larger cap would gain
/// little: the fast stage is at most the elastic part of the curve.
pub const ADAPTIVE_CAP: f64 = 8.0;
/// Steps between two readings of the adaptive loading's signals (mechanical ratio, bonds
/// broken): a few per wave transit of the specimen, rare enough that the O(contacts) reading
/// costs about 1 % of the steps it governs.
pub const ADAPT_EVERY: u64 = 64;
/// Mechanical ratio (mean unbalanced force over mean contact force) above which the adaptive
/// loading stops speeding up: the platens may go faster only while the assembly is near
/// equilibrium. Steady elastic loading of a coarse specimen reads about 1e-5 at 0.125 /s and
/// 0.8e-4 at 1 /s (the main job's specimen 0.5e-4 to 1.3e-4); changing the speed reads more,
/// since every grain must be accelerated with the velocity field (about 2e-4 while the factor
/// runs from 1 to 8 in `ADAPT_CHANGE` of the start ramp); a burst of bond breaks reads 4e-4 to
/// 5e-3. Above the limit the factor holds, so the speed-up itself cannot drive the assembly
/// from equilibrium.
pub const RATIO_LIMIT: f64 = 5e-4;
/// Mechanical ratio, as a multiple of [`RATIO_LIMIT`], that sends the adaptive loading back to
/// the quasi-static rate: a dynamic event (a burst of breaks, a collapse) under way.
pub const RATIO_BURST: f64 = 4.0;
/// Bonds broken since the start of loading, as a fraction of the bonds installed, that mark
/// the onset of cracking (at least one bond): from then on the adaptive loading is back at the
/// quasi-static rate for the rest of the run. The weakest bonds break well before the peak (at
/// about 60 % of it in the coarse specimens, with ten times as many broken by 85 %), so the
/// first breaks are the warning that cracking is coming.
pub const BREAK_ONSET: f64 = 1e-4;
/// The adaptive factor's fastest change, as a fraction of the start ramp's duration for the
/// whole span 1 to [`ADAPTIVE_CAP`]: the speed changes over several wave transits of the
/// specimen (the start ramp is about 24), so the change sends no stress wave worth the name.
pub const ADAPT_CHANGE: f64 = 0.25;

/// Most unload-reload cycles one test takes.
pub const MAX_CYCLES: usize = 8;

/// Unload-reload cycles of a compression test, strain-controlled as on a stiff servo frame:
/// at each axial strain of `at` (increasing) the platens reverse, back off by `unload_by` of
/// axial strain, and reload to where they turned, after which the monotonic loading goes on.
/// The unloading modulus is what tells damage (bonds broken or yielded, whose stiffness is
/// gone) from a strength change, which a monotonic curve cannot.
#[derive(Debug, Clone, Copy, PartialEq, Default, Serialize, Deserialize)]
pub struct Cycles {
    /// Axial strains (fractions) at which unloading starts; the first `count` are used.
    pub at: [f64; MAX_CYCLES],
    /// Cycles.
    pub count: usize,
    /// Axial strain (fraction) each unloading backs off by.
    pub unload_by: f64,
}

impl Cycles {
    /// The cycles' start strains.
    pub fn starts(&self) -> &[f64] {
        &self.at[..self.count]
    }
}

/// Platen reversal time at a cycle, as axial strain at full speed: short beside a cycle, long
/// enough that the reversal sends no stress wave worth the name (rho c 2v is 0.1 MPa at an
/// abrupt reversal at 0.5 /s, 1 % of a typical peak).
pub const REVERSAL_STRAIN: f64 = 2.5e-5;

/// Seating stress of a UCS test's consolidation, Pa.
pub const SEATING_STRESS: f64 = 0.05e6;
/// Axial strain the curve must stay below its peak before the post-peak stop rules apply.
pub const POST_PEAK_STRAIN: f64 = 1e-3;
/// Axial strain over which the platens accelerate to full speed.
pub const RAMP_STRAIN: f64 = 2.5e-4;
