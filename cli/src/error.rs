//! Errors of the front end and their exit codes.
//!
//! Bad input is exit code 2 with one line naming the field, the value and the accepted range;
//! a numerical instability is exit code 3; an interruption (Ctrl-C, after the checkpoint is
//! written) is 130, the shell's code for SIGINT; anything else (I/O) is 1.

use std::fmt;

/// What went wrong, with the exit code it maps to.
#[derive(Debug)]
pub enum CliError {
    /// The user's input is wrong (exit 2).
    Input(String),
    /// The run became unstable (exit 3).
    Unstable(String),
    /// An I/O or internal failure (exit 1).
    Other(String),
    /// Interrupted by the user, with the run checkpointed (exit 130).
    Interrupted(String),
}

impl CliError {
    /// The process exit code.
    pub fn code(&self) -> u8 {
        match self {
            CliError::Input(_) => 2,
            CliError::Unstable(_) => 3,
            CliError::Other(_) => 1,
            CliError::Interrupted(_) => 130,
        }
    }

    /// A bad value: `field`, the value given, and the accepted range.
    pub fn bad(field: &str, value: impl fmt::Display, accepted: &str) -> Self {
        CliError::Input(format!("invalid {field} = {value}: accepted {accepted}"))
    }
}

impl fmt::Display for CliError {
    fn fmt(&self, f: &mut fmt::Formatter<'_>) -> fmt::Result {
        match self {
            CliError::Input(m)
            | CliError::Unstable(m)
            | CliError::Other(m)
            | CliError::Interrupted(m) => f.write_str(m),
        }
    }
}

impl From<std::io::Error> for CliError {
    fn from(e: std::io::Error) -> Self {
        CliError::Other(format!("i/o error: {e}"))
    }
}

impl From<dem_core::storage::CapacityError> for CliError {
    fn from(e: dem_core::storage::CapacityError) -> Self {
        CliError::Input(format!("specimen exceeds the configured capacity: {e}"))
    }
}

/// Shorthand.
pub type Result<T, E = CliError> = std::result::Result<T, E>;
