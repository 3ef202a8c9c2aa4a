//! One module per subcommand: flags in, validated configuration, run, outputs.

pub mod calibrate;
pub mod compare;
pub mod diagnose;
pub mod effects;
pub mod figures;
pub mod pack;
pub mod rerun;
pub mod resume;
pub mod sweep;
pub mod triaxial;
pub mod twhc;
