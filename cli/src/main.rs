//! `dem-cli`: subcommands only; each turns its raw flags into a validated configuration
//! before any work starts.

use clap::{Parser, Subcommand};
use dem_cli::error::CliError;
use std::process::ExitCode;

#[derive(Parser)]
#[command(
    name = "dem-cli",
    version,
    about = "2D bonded-particle DEM for weak rock: genesis, lab tests, comparison"
)]
struct Cli {
    #[command(subcommand)]
    command: Command,
}

#[derive(Subcommand)]
enum Command {
    /// Pack a specimen (Potyondy & Cundall genesis) and write it to a file.
    Pack(dem_cli::cmd::pack::PackArgs),
    /// Biaxial compression at a confining stress (the 2D triaxial test).
    Triaxial(dem_cli::cmd::triaxial::TriaxialArgs),
    /// Unconfined compression (UCS): the triaxial test at 0 MPa.
    Uniaxial(dem_cli::cmd::triaxial::TestArgs),
    /// Thick-walled hollow cylinder: borehole convergence and breakout (or --geometry plate).
    Twhc(Box<dem_cli::cmd::twhc::TwhcArgs>),
    /// Continue a checkpointed run (triaxial, uniaxial, twhc, sweep, calibrate, diagnose) in its output folder.
    Resume(dem_cli::cmd::resume::ResumeArgs),
    /// Compare the model with measured curves or lab properties, per test and stage.
    Compare(dem_cli::cmd::compare::CompareArgs),
    /// Fit base micro-parameters to a measured campaign (COBYLA on compare's error).
    Calibrate(dem_cli::cmd::calibrate::CalibrateArgs),
    /// Which physical effect the model lacks: effect, none or undecided against the noise, and the next test to run.
    Diagnose(dem_cli::cmd::diagnose::DiagnoseArgs),
    /// Run one test for several values of a micro-parameter and tabulate the response.
    Sweep(dem_cli::cmd::sweep::SweepArgs),
    /// List the contact-law effects that --effect NAME=VALUE switches on.
    Effects(dem_cli::cmd::effects::EffectsArgs),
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
        Command::Pack(a) => dem_cli::cmd::pack::run(&a),
        Command::Triaxial(a) => dem_cli::cmd::triaxial::run("triaxial", a.confining, &a.test),
        Command::Uniaxial(a) => dem_cli::cmd::triaxial::run("uniaxial", 0.0, &a),
        Command::Twhc(a) => dem_cli::cmd::twhc::run(&a),
        Command::Resume(a) => dem_cli::cmd::resume::run(&a),
        Command::Compare(a) => dem_cli::cmd::compare::run(&a),
        Command::Calibrate(a) => dem_cli::cmd::calibrate::run(&a),
        Command::Diagnose(a) => dem_cli::cmd::diagnose::run(&a),
        Command::Sweep(a) => dem_cli::cmd::sweep::run(&a),
        Command::Effects(a) => dem_cli::cmd::effects::run(&a),
    };
    match result {
        Ok(()) => ExitCode::SUCCESS,
        Err(e) => {
            eprintln!("error: {e}");
            ExitCode::from(e.code())
        }
    }
}
