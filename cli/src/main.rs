//! `dem-cli`: the command line of `dem_cli::app`; this file only prints how it ended and
//! returns the exit code (under MPI, rank 0's; the other ranks serve its model runs).

use dem_cli::app::{run_args, Outcome};
use std::process::ExitCode;

fn main() -> ExitCode {
    let args: Vec<std::ffi::OsString> = std::env::args_os().collect();
    let code = dem_cli::exec::launched(&args, || {
        let outcome = run_args(args.clone());
        match &outcome {
            Outcome::Done => {}
            // clap's own printing: coloured on a terminal, to stdout for --help and --version.
            Outcome::Usage(e) => {
                let _ = e.print();
            }
            Outcome::Failed(e) => eprintln!("error: {e}"),
        }
        outcome.code()
    });
    ExitCode::from(code)
}
