//! `dem-cli`: subcommands only; each turns its raw flags into a validated configuration
//! before any work starts.

use clap::{Parser, Subcommand};
use dem_cli::error::CliError;
use std::process::ExitCode;

#[derive(Parser)]
#[command(name = "dem-cli", version, about = "2D bonded-particle DEM for weak rock: genesis, lab tests, comparison")]
struct Cli {
    #[command(subcommand)]
    command: Command,
}

#[derive(Subcommand)]
enum Command {
    /// Peer benchmark: the LAMMPS loading stage on a given packing (unbonded, spring-dashpot).
    Bench(dem_cli::bench::BenchArgs),
}

fn main() -> ExitCode {
    let cli = match Cli::try_parse() {
        Ok(c) => c,
        Err(e) => {
            let code = if e.use_stderr() { 2 } else { 0 };
            let _ = e.print();
            return ExitCode::from(code);
        }
    };
    let result: Result<(), CliError> = match cli.command {
        Command::Bench(a) => dem_cli::bench::run(a),
    };
    match result {
        Ok(()) => ExitCode::SUCCESS,
        Err(e) => {
            eprintln!("error: {e}");
            ExitCode::from(e.code())
        }
    }
}
