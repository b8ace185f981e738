//! The `seisig` binary: parse, run, map errors to exit codes
//! (0 success, 2 usage or input error, 1 anything else).

use std::process::ExitCode;

use clap::Parser;
use seisig::cli::{run, Cli, Outcome};

fn main() -> ExitCode {
    let cli = Cli::parse(); // clap exits with 2 on a usage error
    // SIGINT/SIGTERM/SIGHUP remove the run's temporaries and exit 130/143/129.
    seisig::output::cleanup::install();
    match run(cli) {
        Ok(Outcome::Done) | Ok(Outcome::BrokenPipe) => ExitCode::SUCCESS,
        Err(e) => {
            // Whatever a file or flag held, the message cannot drive the terminal.
            eprintln!(
                "seisig: error: {}",
                seisig::error::escape_controls(&e.to_string())
            );
            ExitCode::from(if e.is_input() { 2 } else { 1 })
        }
    }
}
