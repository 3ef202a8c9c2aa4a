//! The `dem-cli` command line as a library: the clap parser and the dispatch to each
//! subcommand, so that the binary and the Python package parse and run exactly the same way
//! (the same flags, the same validation, the same messages).

use crate::error::CliError;
use clap::{Parser, Subcommand};
use std::ffi::OsString;

/// The version of dem (the crates' version), as `dem-cli --version` prints it.
pub const VERSION: &str = env!("CARGO_PKG_VERSION");

/// The top-level command line of `dem-cli`.
#[derive(Parser)]
#[command(
    name = "dem-cli",
    version,
    about = "2D bonded-particle DEM for weak rock: genesis, lab tests, comparison"
)]
pub struct Cli {
    /// No progress on stderr: neither the bar on a terminal nor the plain lines elsewhere
    /// (a line every DEM_PROGRESS_SECONDS seconds, default 10).
    #[arg(short, long, global = true)]
    pub quiet: bool,
    /// The subcommand and its flags.
    #[command(subcommand)]
    pub command: Command,
}

/// Every subcommand, each with its own flags.
#[derive(Subcommand)]
pub enum Command {
    /// Pack a specimen (Potyondy & Cundall genesis) and write it to a file.
    Pack(crate::cmd::pack::PackArgs),
    /// Biaxial compression at a confining stress (the 2D triaxial test).
    Triaxial(crate::cmd::triaxial::TriaxialArgs),
    /// Unconfined compression (UCS): the triaxial test at 0 MPa.
    Uniaxial(crate::cmd::triaxial::TestArgs),
    /// Thick-walled hollow cylinder: borehole convergence and breakout (or --geometry plate).
    Twhc(Box<crate::cmd::twhc::TwhcArgs>),
    /// Continue a checkpointed run (triaxial, uniaxial, twhc, sweep, calibrate, diagnose) in its output folder.
    Resume(crate::cmd::resume::ResumeArgs),
    /// Run a folder's command again (triaxial, uniaxial, twhc, compare, calibrate, sweep, diagnose) from its own record, into a new folder.
    Rerun(crate::cmd::rerun::RerunArgs),
    /// Compare the model with measured curves or lab properties, per test and stage.
    Compare(crate::cmd::compare::CompareArgs),
    /// Fit base micro-parameters to a measured campaign (COBYLA on compare's error).
    Calibrate(crate::cmd::calibrate::CalibrateArgs),
    /// Which physical effect the model lacks: effect, none or undecided against the noise, and the next test to run.
    Diagnose(crate::cmd::diagnose::DiagnoseArgs),
    /// Run one test for several values of a micro-parameter and tabulate the response.
    Sweep(crate::cmd::sweep::SweepArgs),
    /// List the contact-law effects that --effect NAME=VALUE switches on.
    Effects(crate::cmd::effects::EffectsArgs),
    /// Peer benchmark: the LAMMPS loading stage on a given packing (unbonded, spring-dashpot).
    Bench(crate::bench::BenchArgs),
}

/// How one command line ended. Nothing is printed here: the caller (the binary, or the Python
/// package) decides where the text goes.
#[derive(Debug)]
pub enum Outcome {
    /// The command ran to its end.
    Done,
    /// clap stopped before running anything: a usage error (exit 2), or `--help` / `--version`
    /// (exit 0, the text meant for stdout).
    Usage(clap::Error),
    /// The command ran and failed.
    Failed(CliError),
}

impl Outcome {
    /// The process exit code the binary returns for it.
    pub fn code(&self) -> u8 {
        match self {
            Outcome::Done => 0,
            Outcome::Usage(e) => {
                if e.use_stderr() {
                    2
                } else {
                    0
                }
            }
            Outcome::Failed(e) => e.code(),
        }
    }

    /// The text the binary prints for it (without clap's colours), empty when it is done.
    pub fn message(&self) -> String {
        match self {
            Outcome::Done => String::new(),
            Outcome::Usage(e) => e.render().to_string(),
            Outcome::Failed(e) => format!("error: {e}"),
        }
    }
}

/// Parses `argv` (the program name first, as `std::env::args_os` gives it) and runs the command.
pub fn run_args<I, T>(argv: I) -> Outcome
where
    I: IntoIterator<Item = T>,
    T: Into<OsString> + Clone,
{
    use clap::{CommandFactory, FromArgMatches};
    let parsed = Cli::command()
        .try_get_matches_from(argv)
        .and_then(|m| Cli::from_arg_matches(&m).map(|cli| (cli, m)));
    match parsed {
        Ok((mut cli, m)) => {
            // twhc refuses a flag of the other geometry when it is typed, not when its value
            // differs from the default (a default typed is still a flag that would be ignored).
            if let (Command::Twhc(a), Some(("twhc", sub))) = (&mut cli.command, m.subcommand()) {
                a.typed = sub
                    .ids()
                    .filter(|id| {
                        sub.value_source(id.as_str())
                            == Some(clap::parser::ValueSource::CommandLine)
                    })
                    .map(|id| id.to_string())
                    .collect();
            }
            match dispatch(cli) {
                Ok(()) => Outcome::Done,
                Err(e) => Outcome::Failed(e),
            }
        }
        Err(e) => Outcome::Usage(e),
    }
}

/// Runs a parsed command line.
pub fn dispatch(cli: Cli) -> Result<(), CliError> {
    // Set on every run, not only when given: an embedder runs many command lines in one process.
    crate::progress::set_quiet(cli.quiet);
    match cli.command {
        Command::Bench(a) => crate::bench::run(a),
        Command::Pack(a) => crate::cmd::pack::run(&a),
        Command::Triaxial(a) => crate::cmd::triaxial::run("triaxial", a.confining, &a.test),
        Command::Uniaxial(a) => crate::cmd::triaxial::run("uniaxial", 0.0, &a),
        Command::Twhc(a) => crate::cmd::twhc::run(&a),
        Command::Resume(a) => crate::cmd::resume::run(&a),
        Command::Rerun(a) => crate::cmd::rerun::run(&a),
        Command::Compare(a) => crate::cmd::compare::run(&a),
        Command::Calibrate(a) => crate::cmd::calibrate::run(&a),
        Command::Diagnose(a) => crate::cmd::diagnose::run(&a),
        Command::Sweep(a) => crate::cmd::sweep::run(&a),
        Command::Effects(a) => crate::cmd::effects::run(&a),
    }
}
