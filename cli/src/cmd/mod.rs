//! One module per subcommand: flags in, validated configuration, run, outputs.

pub mod figures;
pub mod pack;
pub mod resume;
pub mod triaxial;
