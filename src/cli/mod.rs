//! The command line: clap definitions, one module per subcommand. The
//! binary (`src/main.rs`) only parses, calls [`run`] and maps errors to
//! exit codes.

pub mod analyse;
pub mod args;
pub mod detect;
pub mod dispersion;
pub mod explain;
pub mod figures;
pub mod files;
pub mod identify;
pub mod levels;
pub mod library;
pub mod progress;
pub mod signal;
pub mod spectrum;
pub mod sweep;
pub mod welch;

use clap::{CommandFactory, Parser, Subcommand};
use seisig::detect::DETECT;
use seisig::model::check::fmt_value;
use seisig::model::pipeline::{GRID, SCENARIO};
use seisig::signal::SIGNAL;

/// Seismic signatures of heavy vehicles: ground vibration spectra from the
/// quarter-car model and the Rayleigh-wave Green's function.
#[derive(Debug, Parser)]
#[command(
    name = "seisig",
    version,
    about,
    long_about = None,
    propagate_version = true,
    after_help = "Example:\n  seisig spectrum --vehicle leopard1 --range 11.8"
)]
pub struct Cli {
    /// What to do.
    #[command(subcommand)]
    pub command: Command,
}

/// Subcommands.
#[derive(Debug, Subcommand)]
pub enum Command {
    /// Compute the ground vibration spectrum of one or more vehicles at a distance.
    Spectrum(spectrum::SpectrumArgs),
    /// Sweep one vehicle over speeds, distances and loss factors (CSV, peaks, heat map).
    Sweep(sweep::SweepArgs),
    /// Time signal at a geophone: stationary, or a pass-by (with --offset).
    Signal(signal::SignalArgs),
    /// Will a geophone hear it? Detection probability against range and the detection range.
    Detect(detect::DetectArgs),
    /// What drove past? Speed, track pitch, offset and vehicle class from a record (CSV, WAV, SAC).
    Identify(identify::IdentifyArgs),
    /// Welch power spectral density of a signal file (CSV or WAV).
    Analyse(analyse::AnalyseArgs),
    /// Vibration levels of a record or a model case (PPV, RMS, dB, VdB, KB_F, one-third octaves) and criteria.
    Levels(levels::LevelsArgs),
    /// Regenerate the paper's Figs 3-9 (PNG and CSV).
    Figures(figures::FiguresArgs),
    /// List the built-in vehicles, or print one's TOML file to start your own from.
    #[command(
        after_help = "Examples:\n  seisig vehicles\n  seisig vehicles --show fuchs > my_apc.toml"
    )]
    Vehicles {
        /// Print this built-in vehicle's TOML file.
        #[arg(long, value_name = "NAME")]
        show: Option<String>,
    },
    /// List the built-in grounds, or print one's TOML file.
    #[command(
        after_help = "Examples:\n  seisig grounds\n  seisig grounds --show sand > my_ground.toml"
    )]
    Grounds {
        /// Print this built-in ground's TOML file.
        #[arg(long, value_name = "NAME")]
        show: Option<String>,
    },
    /// Rayleigh dispersion curve (fundamental mode) of a layered ground.
    Dispersion(dispersion::DispersionArgs),
    /// Print the quantities derived from a vehicle and a ground.
    Describe(library::DescribeArgs),
    /// Print shell completions generated from this command line.
    #[command(
        after_help = "Example:\n  seisig completions bash > ~/.local/share/bash-completion/completions/seisig"
    )]
    Completions {
        /// Shell.
        #[arg(value_enum)]
        shell: clap_complete::Shell,
    },
}

/// Outcome of a command that did not fail.
#[derive(Debug, PartialEq, Eq)]
pub enum Outcome {
    /// Done.
    Done,
    /// Stdout was closed by its reader: stop quietly.
    BrokenPipe,
}

/// Run a parsed command line; the library's errors about the scenario and
/// its grid are reported with the flags that set them ([`in_flags`]).
pub fn run(cli: Cli) -> seisig::Result<Outcome> {
    run_command(cli).map_err(in_flags)
}

/// The flag that sets each quantity the library names in its errors about
/// a scenario, its grid or a signal (origins [`GRID`], [`SCENARIO`],
/// [`SIGNAL`]); the longer names first, so that none is replaced inside
/// another (`input_window_s` before `window_s`).
const FLAGS: &[(&str, &str)] = &[
    ("false_alarms_per_hour", "--false-alarms-per-hour"),
    ("detection_probability", "--pd"),
    ("GreenFunction::Full", "--green full"),
    ("input_window_s", "--input-window"),
    ("sample_rate_hz", "--sample-rate"),
    ("extrapolate", "--extrapolate"),
    ("band_lo_hz", "--band"),
    ("band_hi_hz", "--band"),
    ("position_m", "--position"),
    ("duration_s", "--duration"),
    ("noise_psd", "--noise"),
    ("noise_m_s", "--noise"),
    ("speed_m_s", "--speed"),
    ("segment_s", "--segment"),
    ("window_s", "--window"),
    ("offset_m", "--offset"),
    ("fmax_hz", "--fmax"),
    ("range_m", "--range"),
    ("from_m", "--from"),
    ("df_hz", "--df"),
    ("to_m", "--to"),
];

/// `text` with each `word` that stands alone (not inside a longer name or
/// path: no letter, digit or `_` on either side) replaced by `by`.
fn replace_word(text: &str, word: &str, by: &str) -> String {
    let part = |c: Option<char>| c.is_some_and(|c| c.is_alphanumeric() || c == '_');
    let mut out = String::with_capacity(text.len());
    let mut rest = text;
    while let Some(i) = rest.find(word) {
        let before = out.chars().last().or(None);
        let before = if i == 0 {
            before
        } else {
            rest[..i].chars().last()
        };
        let after = rest[i + word.len()..].chars().next();
        out.push_str(&rest[..i]);
        if part(before) || part(after) {
            out.push_str(word);
        } else {
            out.push_str(by);
        }
        rest = &rest[i + word.len()..];
    }
    out.push_str(rest);
    out
}

/// Keys that are flags only as a key, not in running text.
const KEY_FLAGS: &[(&str, &str)] = &[("green", "--green"), ("overlap", "--overlap")];

/// A library error about the scenario or its grid, in the command line's
/// terms: the flag for the key, `command line` for the origin.
pub fn in_flags(e: seisig::Error) -> seisig::Error {
    use seisig::Error;
    let flags_in = |text: &str| {
        FLAGS.iter().fold(text.to_string(), |t, (key, flag)| {
            replace_word(&t, key, flag)
        })
    };
    match e {
        Error::Invalid {
            origin,
            key,
            value,
            allowed,
        } if origin == GRID || origin == SCENARIO || origin == SIGNAL || origin == DETECT => Error::Invalid {
            origin: "command line".into(),
            key: KEY_FLAGS
                .iter()
                .find(|(k, _)| *k == key)
                .map_or_else(|| flags_in(&key), |(_, f)| f.to_string()),
            value,
            allowed: flags_in(&allowed),
        },
        Error::Usage(text) => Error::Usage(flags_in(&text)),
        Error::TooCostly(text) => Error::TooCostly(flags_in(&text)),
        Error::GridTooLarge {
            fmax_hz,
            df_hz,
            bins,
            limit,
        } => Error::Usage(format!(
            "--fmax {fmax_hz} Hz / --df {df_hz} Hz asks for {bins} bins (0 to --fmax), more than the limit of \
             {limit}: raise --df or lower --fmax"
        )),
        Error::WindowTooLong {
            window_s,
            cycles,
            track_hz,
            speed_m_s,
            pitch_m,
            fmax_hz,
            limit,
        } => Error::Usage(format!(
            "--window {} s holds {cycles:.3e} cycles of max(V/a, --fmax) (V/a = {track_hz:.4e} Hz: speed \
             {} m/s over profile.pitch_m {} m; --fmax {} Hz), more than the limit of {limit:e}, beyond which \
             the phases of Eq 2 lose their precision: lower --window, --speed or --fmax",
            fmt_value(window_s),
            fmt_value(speed_m_s),
            fmt_value(pitch_m),
            fmt_value(fmax_hz)
        )),
        other => other,
    }
}

/// A model's note in the command line's words: its flags for the
/// quantities the user can change.
pub fn note_text(note: &seisig::model::Note) -> String {
    note.describe(|key| match key {
        "df_hz" => "--df",
        "sample_rate_hz" => "--sample-rate",
        "green_full" => "--green full",
        other => other,
    })
}

fn run_command(cli: Cli) -> seisig::Result<Outcome> {
    // `sweep` draws its own bar over its cases.
    if !matches!(cli.command, Command::Sweep(_)) {
        progress::begin();
    }
    let outcome = run_subcommand(cli);
    progress::stop();
    outcome
}

fn run_subcommand(cli: Cli) -> seisig::Result<Outcome> {
    match cli.command {
        Command::Spectrum(args) => spectrum::run(&args),
        Command::Sweep(args) => sweep::run(&args),
        Command::Figures(args) => figures::run(&args),
        Command::Signal(args) => signal::run(&args),
        Command::Detect(args) => detect::run(&args),
        Command::Identify(args) => identify::run(&args),
        Command::Analyse(args) => analyse::analyse(&args),
        Command::Levels(args) => levels::run(&args),
        Command::Vehicles { show: None } => library::print(&library::vehicles_text()?),
        Command::Vehicles { show: Some(name) } => library::print(library::builtin_file(
            "vehicle",
            seisig::config::BUILTIN_VEHICLES,
            &name,
        )?),
        Command::Grounds { show: None } => library::print(&library::grounds_text()?),
        Command::Grounds { show: Some(name) } => library::print(library::builtin_file(
            "ground",
            seisig::config::BUILTIN_GROUNDS,
            &name,
        )?),
        Command::Dispersion(args) => dispersion::run(&args),
        Command::Describe(args) => library::print(&library::describe_text(&args)?),
        Command::Completions { shell } => {
            let mut buf = Vec::new();
            clap_complete::generate(shell, &mut Cli::command(), "seisig", &mut buf);
            library::print(&String::from_utf8_lossy(&buf))
        }
    }
}

/// The end of every command: with data for stdout (`--csv -`), the data go
/// to stdout and the summary to stderr; otherwise the summary goes to
/// stdout. A closed stdout is a quiet stop, not an error.
pub fn finish(summary: &str, stdout_data: Option<&[u8]>) -> seisig::Result<Outcome> {
    use seisig::output::atomic::Destination;
    progress::stop();
    // A summary quotes paths and names the user gave: their control
    // characters are escaped, as in error messages (data are not touched).
    let summary = seisig::error::escape_controls(summary);
    let out = match stdout_data {
        Some(data) => {
            eprint!("{summary}");
            data
        }
        None => summary.as_bytes(),
    };
    Ok(if files::emit(&Destination::Stdout, out)? {
        Outcome::Done
    } else {
        Outcome::BrokenPipe
    })
}

/// The paths of staged output files, comma-separated, for summaries.
pub fn paths(files: &[(std::path::PathBuf, Vec<u8>)]) -> String {
    files
        .iter()
        .map(|(p, _)| p.display().to_string())
        .collect::<Vec<_>>()
        .join(", ")
}

#[cfg(test)]
mod tests {
    use super::*;

    /// A key is replaced where it stands alone, not inside a file name.
    #[test]
    fn keys_become_flags_only_as_words() {
        assert_eq!(
            replace_word(
                "from_m 3 and to_m 5 in photo_mapping.toml, to_m",
                "to_m",
                "--to"
            ),
            "from_m 3 and --to 5 in photo_mapping.toml, --to"
        );
        assert_eq!(replace_word("to_m", "to_m", "--to"), "--to");
        let e = in_flags(seisig::Error::Usage(
            "lower input_window_s or window_s (my_window_s.toml)".into(),
        ));
        assert_eq!(
            e.to_string(),
            "lower --input-window or --window (my_window_s.toml)"
        );
    }
}
