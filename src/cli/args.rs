//! The options several subcommands share (the model's flags, the
//! overrides of a vehicle or ground file, the Welch estimate) and the one
//! way they become a [`Scenario`]: `spectrum`, `sweep` and `signal` depend
//! on this module, not on each other.

use clap::{Args, ValueEnum};

use seisig::config::{load_ground, load_vehicle, Source};
use seisig::model::pipeline::{GreenFunction, Grid, Transform};
use seisig::model::{RayleighSpeed, Scenario};
use seisig::signal::Taper;
use seisig::{Error, Result};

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

/// `--transform`.
#[derive(Debug, Clone, Copy, PartialEq, Eq, ValueEnum)]
pub enum TransformArg {
    /// Trapezoidal rule summed by one FFT (the paper's method).
    Fft,
    /// The closed form of the half-sine pulses (exact, and faster at these grids).
    Exact,
}

impl From<TransformArg> for Transform {
    fn from(a: TransformArg) -> Self {
        match a {
            TransformArg::Fft => Transform::Fft,
            TransformArg::Exact => Transform::Exact,
        }
    }
}

/// `--speed` and `--loss-factor`: the file values a command may override.
#[derive(Debug, Clone, Args)]
pub struct OverrideArgs {
    /// Vehicle speed V, m/s (overrides the vehicle file).
    #[arg(long, value_name = "M_S", allow_negative_numbers = true)]
    pub speed: Option<f64>,
    /// Ground loss factor γ (overrides the ground file; in a layered ground,
    /// that of every layer and of the half space).
    #[arg(long, value_name = "G", allow_negative_numbers = true)]
    pub loss_factor: Option<f64>,
}

/// `--green`.
#[derive(Debug, Clone, Copy, PartialEq, Eq, ValueEnum)]
pub enum GreenArg {
    /// Eq 11, the far-field Rayleigh wave (the paper's).
    Rayleigh,
    /// The full wave field of the half space or layered ground (near field, P, S, Rayleigh waves, layer modes).
    Full,
}

impl From<GreenArg> for GreenFunction {
    fn from(a: GreenArg) -> Self {
        match a {
            GreenArg::Rayleigh => GreenFunction::Rayleigh,
            GreenArg::Full => GreenFunction::Full,
        }
    }
}

/// Options shared by every command that computes spectra.
#[derive(Debug, Clone, Args)]
pub struct ModelArgs {
    /// Built-in ground (sand) or path to a ground TOML file.
    #[arg(long, value_name = "NAME|PATH", default_value = "sand")]
    pub ground: String,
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
    /// Green's function: Eq 11 (the paper's far-field Rayleigh wave) or the full wave field.
    #[arg(long, value_enum, default_value_t = GreenArg::Rayleigh)]
    pub green: GreenArg,
}

/// The model's options of a command that makes a time signal (`signal`,
/// `levels`): the spectrum grid is internal, its window long enough to
/// hold a pulse at any speed (the signal's own record, not this window,
/// sets what is computed).
pub fn signal_model_args(ground: &str, rayleigh: RayleighArg, green: GreenArg) -> ModelArgs {
    ModelArgs {
        ground: ground.to_string(),
        window: 3600.0,
        df: 0.1,
        fmax: 200.0,
        sample_rate: None,
        rayleigh,
        green,
    }
}

/// What a command sets on top of the files.
#[derive(Debug, Clone, Copy, PartialEq)]
pub struct Overrides {
    /// Distance ρ, m.
    pub range_m: f64,
    /// `--speed`.
    pub speed_m_s: Option<f64>,
    /// `--loss-factor`.
    pub loss_factor: Option<f64>,
    /// `--transform`.
    pub transform: Transform,
    /// `--offset` and `--position`: each axle at its own distance.
    pub geometry: Option<seisig::model::pipeline::Geometry>,
}

/// `--sample-rate` is the FFT's: refuse it with the closed form (which has
/// no sample rate) rather than ignore it.
pub fn sample_rate_needs_fft(transform: TransformArg, m: &ModelArgs) -> Result<()> {
    match (transform, m.sample_rate) {
        (TransformArg::Exact, Some(fs)) => Err(Error::Usage(format!(
            "--sample-rate {fs} sets the rate of the FFT of Eq 2: add --transform fft (the default, \
             --transform exact, is the closed form and has no sample rate)"
        ))),
        _ => Ok(()),
    }
}

/// Build the scenario of one vehicle from the options, checked as a whole
/// ([`Scenario::validate`]: the grid flags included).
pub fn scenario(
    vehicle: &str,
    o: Overrides,
    m: &ModelArgs,
) -> Result<(Scenario, Source, Source, String)> {
    let built = scenario_unchecked(vehicle, o, m)?;
    built.0.validate()?;
    refuse_costly(&built.0)?;
    Ok(built)
}

/// [`scenario`] without the checks of the grid (`--window`, `--df`,
/// `--fmax`): for `signal`, whose spectrum grid is not the user's (its
/// flags are `--duration`, `--sample-rate`, `--input-window`) and is
/// checked where the record is made. Every file and override is checked.
pub fn scenario_unchecked(
    vehicle: &str,
    o: Overrides,
    m: &ModelArgs,
) -> Result<(Scenario, Source, Source, String)> {
    let (mut vehicle, vsrc) = load_vehicle(vehicle)?;
    let (named, gsrc) = load_ground(&m.ground)?;
    if !named.layers().is_empty() && m.green == GreenArg::Rayleigh {
        return Err(Error::Usage(format!(
            "{}: a layered ground ({} layer(s)): Eq 11 (--green rayleigh, the default) is the Rayleigh wave of a \
             homogeneous half space; use --green full for the layered wave field (`seisig dispersion --ground {}` \
             gives its Rayleigh dispersion curve)",
            gsrc.origin,
            named.layers().len(),
            m.ground
        )));
    }
    let flag = |e: Error, name: &str| e.with_origin("command line").renamed(name);
    if let Some(v) = o.speed_m_s {
        vehicle = vehicle.with_speed(v).map_err(|e| flag(e, "--speed"))?;
    }
    let site = match o.loss_factor {
        Some(g) => named
            .site
            .with_loss_factor(g)
            .map_err(|e| flag(e, "--loss-factor"))?,
        None => named.site.clone(),
    };
    let grid = Grid::new(m.window, m.df, m.fmax)?.with_sample_rate(m.sample_rate)?;
    let sc = Scenario::new(vehicle, site, o.range_m)?
        .with_rayleigh_speed(m.rayleigh.into())
        .with_grid(grid)
        .with_transform(o.transform)
        .with_green(m.green.into())
        .with_geometry(o.geometry);
    Ok((sc, vsrc, gsrc, named.name))
}

/// Refuse a layered wave field estimated to take more than
/// [`MAX_WAVE_FIELD_SECONDS`](seisig::model::layered::MAX_WAVE_FIELD_SECONDS)
/// on this machine's threads (the library gives the estimate; the limit is
/// the command line's policy).
pub fn refuse_costly(sc: &Scenario) -> Result<()> {
    let seconds = sc.wave_field_seconds();
    if seconds <= seisig::model::layered::MAX_WAVE_FIELD_SECONDS {
        return Ok(());
    }
    Err(Error::TooCostly(format!(
        "--green full on this layered ground at --range {} m up to --fmax {} Hz (df {} Hz) needs up to \
         {:.1e} kernel evaluations, about {:.1} hours on {} threads, more than the limit of one hour: lower \
         --range or --fmax, or raise --df",
        sc.range_m,
        sc.grid.fmax_hz(),
        sc.grid.df_hz(),
        sc.wave_field_evaluations(),
        seconds / 3600.0,
        rayon::current_num_threads()
    )))
}

/// `--taper`.
#[derive(Debug, Clone, Copy, PartialEq, Eq, ValueEnum)]
pub enum TaperArg {
    /// Periodic Hann.
    Hann,
    /// None.
    Rectangular,
}

impl From<TaperArg> for Taper {
    fn from(a: TaperArg) -> Self {
        match a {
            TaperArg::Hann => Taper::Hann,
            TaperArg::Rectangular => Taper::Rectangular,
        }
    }
}

/// Welch options shared by `spectrum --estimator welch` and `analyse`.
#[derive(Debug, Clone, Args)]
pub struct WelchArgs {
    /// Taper (window function) of each segment.
    #[arg(long, value_enum, default_value_t = TaperArg::Hann)]
    pub taper: TaperArg,
    /// Segment length, s [default: a quarter of the record].
    #[arg(long, value_name = "S", allow_negative_numbers = true)]
    pub segment: Option<f64>,
    /// Overlap of neighbouring segments, as a fraction.
    #[arg(
        long,
        value_name = "F",
        default_value_t = 0.5,
        allow_negative_numbers = true
    )]
    pub overlap: f64,
}

/// `--roughness`, `--contact-length`, `--coherence`: terrain roughness
/// (`spectrum`, `signal`), on top of a ground file's `[roughness]` table.
#[derive(Debug, Clone, Default, Args)]
pub struct RoughnessArgs {
    /// Terrain roughness under every wheel: an ISO 8608 class A-H, a CSV of
    /// `spatial_frequency_cycles_per_m,psd_m3` or of `position_m,height_m`, or `none`
    /// (overrides the ground file's [roughness] table).
    #[arg(long, value_name = "CLASS|PATH|none")]
    pub roughness: Option<String>,
    /// Tyre contact length L, m, that envelopes the roughness (sinc² filter; overrides the
    /// vehicle file's wheel.contact_length_m) [default: a point contact].
    #[arg(long, value_name = "M", allow_negative_numbers = true)]
    pub contact_length: Option<f64>,
    /// Coherence of the left and right wheel tracks, 0-1 (overrides the ground file) [default: 1].
    #[arg(long, value_name = "C", allow_negative_numbers = true)]
    pub coherence: Option<f64>,
}

/// The terrain roughness of a run: `--roughness` if given (`none` turns a
/// ground file's off), else the ground file's `[roughness]` table; with
/// `--coherence` and `--contact-length` applied to it and to `sc`'s
/// vehicle. Those two without any roughness are refused, not ignored.
pub fn roughness(
    r: &RoughnessArgs,
    ground: &str,
    sc: &mut Scenario,
) -> Result<Option<seisig::model::Roughness>> {
    use seisig::model::roughness::{IsoClass, Roughness};
    let flag = |e: Error, name: &str| e.with_origin("command line").renamed(name);
    let chosen = match r.roughness.as_deref() {
        Some("none") => None,
        Some(text) => Some(match IsoClass::parse(text) {
            Some(c) => Roughness::iso(c),
            None if text.trim().chars().count() <= 1 => {
                return Err(Error::Usage(format!(
                    "--roughness {text:?}: not an ISO 8608 class (A to H), a CSV file or none"
                )))
            }
            None => {
                let path = std::path::Path::new(text);
                if !path.exists() {
                    return Err(Error::Usage(format!(
                        "--roughness {:?}: not an ISO 8608 class (A to H), none, or an existing CSV file",
                        seisig::error::clip(text)
                    )));
                }
                Roughness::new(seisig::config::roughness_csv(path)?, 1.0)
                    .map_err(|e| e.with_origin(text))?
            }
        }),
        None => load_ground(ground)?.0.roughness,
    };
    let Some(mut chosen) = chosen else {
        for (given, name) in [
            (r.contact_length.is_some(), "--contact-length"),
            (r.coherence.is_some(), "--coherence"),
        ] {
            if given {
                return Err(Error::Usage(format!(
                    "{name} shapes the terrain roughness: give --roughness (or a ground file with a [roughness] table)"
                )));
            }
        }
        return Ok(None);
    };
    if let Some(c) = r.coherence {
        chosen = chosen
            .with_coherence(c)
            .map_err(|e| flag(e, "--coherence"))?;
    }
    if let Some(l) = r.contact_length {
        sc.vehicle = sc
            .vehicle
            .clone()
            .with_contact_length(Some(l))
            .map_err(|e| flag(e, "--contact-length"))?;
    }
    Ok(Some(chosen))
}

/// `--from` and `--to`: a pass-by's drive along its path (with `--offset`).
#[derive(Debug, Args)]
pub struct DriveArgs {
    /// Pass-by: start of the drive along the path, m (0 = closest approach).
    #[arg(
        long,
        value_name = "X",
        default_value_t = -100.0,
        allow_negative_numbers = true,
        requires = "offset"
    )]
    pub from: f64,
    /// Pass-by: end of the drive along the path, m.
    #[arg(
        long,
        value_name = "X",
        default_value_t = 100.0,
        allow_negative_numbers = true,
        requires = "offset"
    )]
    pub to: f64,
}

/// Take a vehicle's `[engine]` out of a command that models the track
/// lines only (`sweep`, `detect`), saying so on stderr, so that its
/// steady-state and pass-by paths agree (a pass-by record would carry the
/// engine's tones, the steady-state lines would not).
pub fn without_engine(sc: &mut Scenario, command: &str) {
    if sc.vehicle.engine().is_some() {
        eprintln!(
            "seisig: note: {}: the [engine] table is not used by `{command}` (the track lines only; \
             `spectrum` and `signal` include it)",
            sc.vehicle.name()
        );
        sc.vehicle = sc.vehicle.clone().with_engine(None);
    }
}
