//! `seisig spectrum`: one vehicle, one ground, one distance; CSV, PNG and
//! a summary of derived quantities and peaks.

use std::path::{Path, PathBuf};

use clap::{Args, ValueEnum};

use super::Outcome;
use crate::config::{load_ground, load_vehicle, Source};
use crate::model::pipeline::{Grid, Transform};
use crate::model::{RayleighSpeed, Scenario, Spectrum};
use crate::output::atomic::{self, Destination, WriteError};
use crate::output::csv;
use crate::output::plot::{self, Annotation, Curve, LinePlot};
use crate::output::summary::{self, Report};
use crate::peaks::{principal_peaks, Explainers};
use crate::{Error, Result};

/// Number of peaks in the summary.
pub const SUMMARY_PEAKS: usize = 8;
/// Number of peaks annotated on the plot.
pub const PLOT_PEAKS: usize = 5;

/// `--rayleigh`.
#[derive(Debug, Clone, Copy, PartialEq, Eq, ValueEnum)]
pub enum RayleighArg {
    /// Exact root of the Rayleigh equation.
    Exact,
    /// The paper's c_R = 0.92 c_t.
    Paper,
}

impl From<RayleighArg> for RayleighSpeed {
    fn from(a: RayleighArg) -> Self {
        match a {
            RayleighArg::Exact => RayleighSpeed::Exact,
            RayleighArg::Paper => RayleighSpeed::Paper,
        }
    }
}

/// Options of `seisig spectrum`.
#[derive(Debug, Args)]
#[command(
    after_help = "Example:\n  seisig spectrum --vehicle leopard1 --range 11.8\n  seisig spectrum --vehicle fuchs --csv - | head"
)]
pub struct SpectrumArgs {
    /// Built-in vehicle (leopard1, fuchs) or path to a vehicle TOML file.
    #[arg(long, value_name = "NAME|PATH")]
    pub vehicle: String,
    /// Built-in ground (sand) or path to a ground TOML file.
    #[arg(long, value_name = "NAME|PATH", default_value = "sand")]
    pub ground: String,
    /// Source-to-sensor distance ρ, m.
    #[arg(
        long,
        value_name = "M",
        default_value_t = 11.8,
        allow_negative_numbers = true
    )]
    pub range: f64,
    /// Vehicle speed V, m/s (overrides the vehicle file).
    #[arg(long, value_name = "M_S", allow_negative_numbers = true)]
    pub speed: Option<f64>,
    /// Ground loss factor γ (overrides the ground file).
    #[arg(long, value_name = "G", allow_negative_numbers = true)]
    pub loss_factor: Option<f64>,
    /// Observation window T, s.
    #[arg(
        long,
        value_name = "S",
        default_value_t = 0.5,
        allow_negative_numbers = true
    )]
    pub window: f64,
    /// Frequency resolution Δf, Hz.
    #[arg(
        long,
        value_name = "HZ",
        default_value_t = 0.1,
        allow_negative_numbers = true
    )]
    pub df: f64,
    /// Highest frequency, Hz.
    #[arg(
        long,
        value_name = "HZ",
        default_value_t = 200.0,
        allow_negative_numbers = true
    )]
    pub fmax: f64,
    /// FFT sample rate, Hz [default: max(64 V/a, 16 fmax, 2000), rounded up to a fast FFT size].
    #[arg(long, value_name = "HZ", allow_negative_numbers = true)]
    pub sample_rate: Option<f64>,
    /// Rayleigh wave speed: exact root of the Rayleigh equation, or the paper's 0.92 c_t.
    #[arg(long, value_enum, default_value_t = RayleighArg::Exact)]
    pub rayleigh: RayleighArg,
    /// Write the spectra as CSV to PATH (`-` for stdout).
    #[arg(long, value_name = "PATH")]
    pub csv: Option<String>,
    /// Write the velocity spectrum plot as PNG to PATH.
    #[arg(long, value_name = "PATH")]
    pub png: Option<PathBuf>,
    /// Print a machine-readable JSON summary on stdout instead of the text one.
    #[arg(long)]
    pub json: bool,
}

/// The default output stem: `<vehicle>_<ground>_<range>m` (vehicle and
/// ground by built-in name or file stem), in the current directory.
pub fn default_stem(vehicle: &Source, ground: &Source, range_m: f64) -> String {
    format!("{}_{}_{}m", vehicle.stem, ground.stem, range_m)
}

/// Build the scenario from the options.
pub fn scenario(args: &SpectrumArgs) -> Result<(Scenario, Source, Source, String)> {
    let (mut vehicle, vsrc) = load_vehicle(&args.vehicle)?;
    let (named, gsrc) = load_ground(&args.ground)?;
    let mut ground = named.ground;
    if let Some(v) = args.speed {
        vehicle = vehicle
            .with_speed(v)
            .map_err(|e| e.with_origin("command line").renamed("--speed"))?;
    }
    if let Some(g) = args.loss_factor {
        ground = ground
            .with_loss_factor(g)
            .map_err(|e| e.with_origin("command line").renamed("--loss-factor"))?;
    }
    let sc = Scenario {
        vehicle,
        ground,
        range_m: args.range,
        rayleigh: args.rayleigh.into(),
        grid: Grid {
            window_s: args.window,
            df_hz: args.df,
            fmax_hz: args.fmax,
            sample_rate_hz: args.sample_rate,
        },
        transform: Transform::Fft,
    };
    sc.validate()?;
    Ok((sc, vsrc, gsrc, named.name))
}

/// The velocity plot of a spectrum.
pub fn velocity_plot(
    sc: &Scenario,
    ground_name: &str,
    s: &Spectrum,
    peaks: &[crate::peaks::Peak],
) -> LinePlot {
    let v = Spectrum::magnitudes(&s.velocity);
    LinePlot {
        title: format!("Ground vibration velocity spectrum: {}", sc.vehicle.name),
        subtitle: format!(
            "{ground_name}   V = {} m/s   ρ = {} m   γ = {}   T = {} s",
            sc.vehicle.speed_m_s, sc.range_m, sc.ground.loss_factor, sc.grid.window_s
        ),
        x_label: "Frequency f (Hz)".into(),
        y_label: "Vertical velocity |v_z|".into(),
        y_unit: "(m/s)/Hz".into(),
        x_range: (0.0, sc.grid.fmax_hz),
        curves: vec![Curve {
            label: None,
            x: s.frequency_hz.clone(),
            y: v,
            dashed: false,
        }],
        annotations: peaks
            .iter()
            .filter(|p| p.label.is_some())
            .take(PLOT_PEAKS)
            .map(|p| Annotation {
                x: p.frequency_hz,
                y: p.amplitude,
                text: format!(
                    "{:.1} Hz: {}",
                    p.frequency_hz,
                    p.label.as_deref().unwrap_or("")
                ),
            })
            .collect(),
        size: plot::SIZE,
    }
}

fn same_file(a: &Path, b: &Path) -> bool {
    match (a.canonicalize(), b.canonicalize()) {
        (Ok(x), Ok(y)) => x == y,
        _ => false,
    }
}

/// Run `seisig spectrum`.
pub fn run(args: &SpectrumArgs) -> Result<Outcome> {
    let csv_dest = args.csv.as_deref().map(Destination::parse);
    if args.json && csv_dest == Some(Destination::Stdout) {
        return Err(Error::Usage(
            "--json and --csv - would both write to stdout: give --csv a file path".into(),
        ));
    }
    let (sc, vsrc, gsrc, ground_name) = scenario(args)?;
    let (csv_dest, png_dest) = match (csv_dest, &args.png) {
        (None, None) => {
            let stem = default_stem(&vsrc, &gsrc, sc.range_m);
            (
                Some(Destination::File(format!("{stem}.csv").into())),
                Some(PathBuf::from(format!("{stem}.png"))),
            )
        }
        (c, p) => (c, p.clone()),
    };
    let inputs = [Path::new(&args.vehicle), Path::new(&args.ground)];
    let outputs: Vec<&Path> = csv_dest
        .iter()
        .filter_map(|d| match d {
            Destination::File(p) => Some(p.as_path()),
            Destination::Stdout => None,
        })
        .chain(png_dest.as_deref())
        .collect();
    for out in &outputs {
        if let Some(inp) = inputs.iter().find(|i| same_file(i, out)) {
            return Err(Error::Usage(format!(
                "output {} is the input file {}: refusing to overwrite it",
                out.display(),
                inp.display()
            )));
        }
    }

    let spectrum = sc.compute()?;
    for note in &spectrum.notes {
        eprintln!("seisig: {note}");
    }
    let explain = Explainers::for_vehicle(
        &sc.vehicle,
        sc.grid.window_s,
        sc.grid.df_hz,
        sc.grid.fmax_hz,
    );
    let vel = Spectrum::magnitudes(&spectrum.velocity);
    let peaks = principal_peaks(&spectrum.frequency_hz, &vel, &explain, SUMMARY_PEAKS);

    // Render everything before writing anything: a failed plot must not
    // leave a new CSV beside an old PNG.
    let csv_bytes = csv_dest
        .as_ref()
        .map(|_| csv::to_bytes(&spectrum))
        .transpose()?;
    let png_bytes = png_dest
        .as_ref()
        .map(|_| plot::render_png(&velocity_plot(&sc, &ground_name, &spectrum, &peaks)))
        .transpose()?;

    let mut written = Vec::new();
    if let (Some(dest), Some(bytes)) = (&csv_dest, &csv_bytes) {
        match atomic::write(dest, bytes) {
            Ok(()) => {}
            Err(WriteError::BrokenPipe) => return Ok(Outcome::BrokenPipe),
            Err(WriteError::Other(e)) => return Err(e),
        }
        written.push(match dest {
            Destination::Stdout => "-".to_string(),
            Destination::File(p) => p.display().to_string(),
        });
    }
    if let (Some(path), Some(bytes)) = (&png_dest, &png_bytes) {
        atomic::write_file(path, bytes)?;
        written.push(path.display().to_string());
    }

    let report = Report {
        seisig_version: env!("CARGO_PKG_VERSION"),
        vehicle: sc.vehicle.name.clone(),
        vehicle_source: vsrc.origin.clone(),
        ground: ground_name.clone(),
        ground_source: gsrc.origin.clone(),
        speed_m_s: sc.vehicle.speed_m_s,
        range_m: sc.range_m,
        loss_factor: sc.ground.loss_factor,
        rayleigh: sc.rayleigh,
        transform: sc.transform,
        grid: sc.grid,
        sample_rate_hz: spectrum.sampling.map(|p| p.sample_rate_hz),
        fft_len: spectrum.sampling.map(|p| p.fft_len),
        bins: spectrum.frequency_hz.len(),
        derived: spectrum.derived,
        velocity_peaks: peaks,
        outputs: written,
    };
    let text = if args.json {
        summary::json(&report)
    } else {
        summary::human(&report)
    };
    if csv_dest == Some(Destination::Stdout) {
        eprint!("{text}");
        Ok(Outcome::Done)
    } else {
        match atomic::write(&Destination::Stdout, text.as_bytes()) {
            Ok(()) => Ok(Outcome::Done),
            Err(WriteError::BrokenPipe) => Ok(Outcome::BrokenPipe),
            Err(WriteError::Other(e)) => Err(e),
        }
    }
}
