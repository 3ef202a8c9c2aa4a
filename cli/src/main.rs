//! `dem-cli`: the command line of `dem_cli::app`; this file only prints how it ended and
//! returns the exit code.

use dem_cli::app::{run_args, Outcome};
use std::process::ExitCode;

fn main() -> ExitCode {
    let outcome = run_args(std::env::args_os());
    match &outcome {
        Outcome::Done => {}
        // clap's own printing: coloured on a terminal, to stdout for --help and --version.
        Outcome::Usage(e) => {
            let _ = e.print();
        }
        Outcome::Failed(e) => eprintln!("error: {e}"),
    }
    ExitCode::from(outcome.code())
}
