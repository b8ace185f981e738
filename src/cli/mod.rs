//! The command line: clap definitions, one module per subcommand. The
//! binary (`src/main.rs`) only parses, calls [`run`] and maps errors to
//! exit codes.

pub mod spectrum;

use clap::{Parser, Subcommand};

/// Seismic signatures of heavy vehicles: ground vibration spectra from the
/// quarter-car model and the Rayleigh-wave Green's function.
#[derive(Debug, Parser)]
#[command(name = "seisig", version, about, long_about = None, propagate_version = true)]
pub struct Cli {
    /// What to do.
    #[command(subcommand)]
    pub command: Command,
}

/// Subcommands.
#[derive(Debug, Subcommand)]
pub enum Command {
    /// Compute the ground vibration spectrum of a vehicle at a distance.
    ///
    /// Example: seisig spectrum --vehicle leopard1 --range 11.8
    Spectrum(spectrum::SpectrumArgs),
}

/// Outcome of a command that did not fail.
#[derive(Debug, PartialEq, Eq)]
pub enum Outcome {
    /// Done.
    Done,
    /// Stdout was closed by its reader: stop quietly.
    BrokenPipe,
}

/// Run a parsed command line.
pub fn run(cli: Cli) -> crate::Result<Outcome> {
    match cli.command {
        Command::Spectrum(args) => spectrum::run(&args),
    }
}
