//! `seisig detect`: will a geophone hear the vehicle? The energy and comb
//! detectors of [`seisig::detect`] against a noise model, P_d against
//! range for each vehicle, and the detection range (largest ρ with
//! P_d ≥ --pd at --false-alarms-per-hour), docs/physics.md "Detection".

use std::path::PathBuf;

use clap::Args;

use super::args::{
    refuse_costly, scenario_unchecked, GreenArg, ModelArgs, OverrideArgs, Overrides, RayleighArg,
};
use super::files::{csv_png_outputs, emit, input_paths};
use super::Outcome;
use seisig::config::Source;
use seisig::detect::optimise::optimise;
use seisig::detect::pass::{predict_pass, Drive, PassCache, PassPrediction};
use seisig::detect::{
    clipping_range, detection_range, predict, DetectionRange, Detector, DetectorSpec, Kind,
    NoiseModel, Peterson, Prediction, Reach,
};
use seisig::model::check::fmt_value;
use seisig::model::pipeline::Transform;
use seisig::model::Scenario;
use seisig::output::atomic::{self, Destination};
use seisig::output::guard;
use seisig::output::plot::{Curve, Figure, Panel, YScale, SIZE};
use seisig::output::record::sidecar;
use seisig::signal::{Digitiser, Geophone};
use seisig::{Error, Result};

/// Options of `seisig detect`.
#[derive(Debug, Args)]
#[command(after_help = "Examples:
  seisig detect --vehicle leopard1 --noise nlnm
  seisig detect --vehicle leopard1 --vehicle fuchs --noise nhnm --band 5:100 --csv pd.csv
  seisig detect --vehicle fuchs --noise white:1e-14 --geophone 10,0.7,28.8 --ranges 10:3000:30
  seisig detect --vehicle leopard1 --vehicle fuchs --noise nhnm --speeds 1:15:0.5 --map range.png --map-csv range.csv
  seisig signal --vehicle leopard1 --offset 20 --noise 1e-12 --seed 1 --csv pass.csv
  seisig detect --vehicle leopard1 --noise white:1e-12 --record pass.csv --csv windows.csv")]
pub struct DetectArgs {
    /// Built-in vehicle (leopard1, fuchs) or path to a vehicle TOML file; repeat to compare vehicles.
    #[arg(long, value_name = "NAME|PATH", required = true)]
    pub vehicle: Vec<String>,
    /// Built-in ground (sand) or path to a ground TOML file; repeat to compare grounds.
    #[arg(long, value_name = "NAME|PATH", default_value = "sand")]
    pub ground: Vec<String>,
    /// --speed and --loss-factor.
    #[command(flatten)]
    pub overrides: OverrideArgs,
    /// Rayleigh wave speed: exact root of the Rayleigh equation, or the paper's 0.92 c_t.
    #[arg(long, value_enum, default_value_t = RayleighArg::Exact)]
    pub rayleigh: RayleighArg,
    /// Green's function: Eq 11 (the paper's far-field Rayleigh wave) or the full wave field.
    #[arg(long, value_enum, default_value_t = GreenArg::Rayleigh)]
    pub green: GreenArg,
    /// Background noise: `white:LEVEL` ((m/s)²/Hz), `nlnm` or `nhnm` (Peterson 1993, the 10 Hz
    /// velocity level held above 10 Hz), or a CSV file (frequency_hz, psd_m2_s2_per_hz or psd_db).
    #[arg(
        long,
        value_name = "white:LEVEL|nlnm|nhnm|FILE.csv",
        required_unless_present = "noise_record",
        conflicts_with = "noise_record"
    )]
    pub noise: Option<String>,
    /// Background noise from a record of it (CSV, or WAV with its sidecar, as `signal` writes
    /// them): its Welch PSD in segments of --window (Hann, 50% overlap). A record of geophone
    /// output (V) needs its --geophone, whose response is divided out.
    #[arg(long, value_name = "FILE")]
    pub noise_record: Option<PathBuf>,
    /// Continue a noise file's end segments (log-log) outside its band instead of refusing.
    #[arg(long)]
    pub extrapolate: bool,
    /// Detector band LO:HI, Hz; or `auto` (`auto:LO:HI` to search LO..HI, by default 1..200 Hz):
    /// for each vehicle the energy band and the comb's lines that reach farthest.
    #[arg(long, value_name = "LO:HI|auto[:LO:HI]", default_value = "1:200")]
    pub band: String,
    /// Detector window T_w, s.
    #[arg(
        long,
        value_name = "S",
        default_value_t = 1.0,
        allow_negative_numbers = true
    )]
    pub window: f64,
    /// Sample rate of the detector's record, Hz.
    #[arg(
        long,
        value_name = "HZ",
        default_value_t = 1024.0,
        allow_negative_numbers = true
    )]
    pub sample_rate: f64,
    /// False alarms per hour allowed (back-to-back windows).
    #[arg(
        long,
        value_name = "R",
        default_value_t = 1.0,
        allow_negative_numbers = true
    )]
    pub false_alarms_per_hour: f64,
    /// Detection probability that defines the detection range.
    #[arg(
        long,
        value_name = "P",
        default_value_t = 0.9,
        allow_negative_numbers = true
    )]
    pub pd: f64,
    /// Ranges LO:HI:N, m (N log-spaced points for the table; the detection range is searched in LO..HI).
    #[arg(long, value_name = "LO:HI:N", default_value = "5:5000:40")]
    pub ranges: String,
    /// Geophone F0,DAMPING,SENSITIVITY (Hz, ratio, V/(m/s)): signal and noise pass through it.
    #[arg(long, value_name = "F0,D,S")]
    pub geophone: Option<String>,
    /// Digitiser after the geophone BITS,FULL_SCALE_V[,NOISE_COUNTS_RMS] (codes span ±FULL_SCALE_V):
    /// its noise floor joins the ground's, and the range within which the vehicle clips it is reported.
    #[arg(long, value_name = "BITS,FS[,C]", requires = "geophone")]
    pub digitiser: Option<String>,
    /// Write P_d against range as CSV to PATH (`-` for stdout); a JSON sidecar PATH.json holds every parameter.
    #[arg(long, value_name = "PATH")]
    pub csv: Option<String>,
    /// Run the detectors over a record (CSV, or WAV with its sidecar, as `signal` writes them) in
    /// back-to-back windows at the record's sample rate, and report the windows that cross the
    /// thresholds (one --vehicle: its V/a places the comb).
    #[arg(long, value_name = "FILE", conflicts_with_all = ["speeds", "sample_rate"])]
    pub record: Option<PathBuf>,
    /// P_d of a whole pass-by instead of a vehicle at a fixed range: --ranges are then the
    /// closest distance of a straight path, the record is the moving-source synthesis of
    /// `signal --offset` and the pass is detected if any window is (about 0.4 s per offset).
    #[arg(long, conflicts_with_all = ["record", "speeds"])]
    pub pass_by: bool,
    /// The pass-by's drive FROM:TO along the path, m (0 = closest approach).
    #[arg(
        long,
        value_name = "FROM:TO",
        default_value = "-100:100",
        requires = "pass_by",
        allow_hyphen_values = true
    )]
    pub drive: String,
    /// Speeds START:STOP:STEP (or a list), m/s, for the detection range against speed
    /// (written by --map and --map-csv).
    #[arg(long, value_name = "START:STOP:STEP", conflicts_with = "speed")]
    pub speeds: Option<String>,
    /// Plot the detection range against speed (each vehicle, both detectors) to PATH (.png or .svg).
    #[arg(long, value_name = "PATH", requires = "speeds")]
    pub map: Option<PathBuf>,
    /// Write the detection range against speed as CSV to PATH (and every parameter to PATH.json).
    #[arg(long, value_name = "PATH", requires = "speeds")]
    pub map_csv: Option<PathBuf>,
    /// Plot P_d of the energy detector over speed and range as a heat map with a colour bar, the
    /// detection ranges of both detectors over it, to PATH (PNG; one --vehicle and --ground, evenly
    /// spaced --speeds, the ranges of --ranges).
    #[arg(long, value_name = "PATH.png", requires = "speeds")]
    pub pd_map: Option<PathBuf>,
}

fn numbers(flag: &str, text: &str, count: usize, example: &str) -> Result<Vec<f64>> {
    let parts: Vec<&str> = text.split(':').collect();
    let values: Vec<f64> = parts.iter().filter_map(|p| p.trim().parse().ok()).collect();
    if parts.len() != count || values.len() != count {
        return Err(Error::Usage(format!("{flag} {text:?}: give {example}")));
    }
    Ok(values)
}

/// `--noise`: white:LEVEL, nlnm, nhnm or a file.
pub fn parse_noise(text: &str, extrapolate: bool) -> Result<(NoiseModel, Option<PathBuf>)> {
    if let Some(level) = text.strip_prefix("white:") {
        let v: f64 = level.trim().parse().map_err(|_| {
            Error::Usage(format!(
                "--noise {text:?}: give white:LEVEL with LEVEL in (m/s)²/Hz, e.g. white:1e-14"
            ))
        })?;
        return Ok((NoiseModel::white(v)?, None));
    }
    match text {
        "nlnm" => Ok((
            NoiseModel::Peterson {
                model: Peterson::Nlnm,
            },
            None,
        )),
        "nhnm" => Ok((
            NoiseModel::Peterson {
                model: Peterson::Nhnm,
            },
            None,
        )),
        path => {
            let p = PathBuf::from(path);
            Ok((NoiseModel::from_csv_file(&p, extrapolate)?, Some(p)))
        }
    }
}

/// Most track lines below the detector's Nyquist frequency (a vehicle
/// creeping at millimetres a second is no track-line source, and each line
/// is a Green's function evaluation).
const MAX_TRACK_LINES: f64 = 1e5;

/// Fewer Welch segments than this in a `--noise-record` get a note.
const MIN_NOISE_SEGMENTS: f64 = 16.0;

/// One vehicle on one ground: its detectors and their results.
struct Case {
    name: String,
    source: Source,
    ground: String,
    ground_source: Source,
    speed_m_s: f64,
    track_hz: f64,
    tuned: Tuned,
    table: Table,
}

/// P_d against range (a vehicle at a fixed range) or against the offset of
/// a pass-by.
enum Table {
    Fixed(Vec<Prediction>),
    Pass(Vec<PassPrediction>),
}

/// What is fixed for every case: the detector's choices, the noise, the
/// sensor chain and the search.
struct Setting<'a> {
    spec: DetectorSpec,
    auto: bool,
    noise: &'a NoiseModel,
    geophone: Option<&'a Geophone>,
    digitiser: Option<Digitiser>,
    pd: f64,
    lo_m: f64,
    hi_m: f64,
    /// `--pass-by`: the drive.
    drive: Option<Drive>,
}

/// A case's detectors (optimised with `--band auto`), their detection
/// ranges, and the range within which the digitiser clips.
struct Tuned {
    detector: Detector,
    energy: DetectionRange,
    comb: DetectionRange,
    clipping: Option<DetectionRange>,
}

impl Setting<'_> {
    /// `--pass-by`: the detectors on the whole band, the detection ranges
    /// and clipping range of a pass against the offset, and the table.
    fn tune_pass(&self, sc: &Scenario, drive: Drive, grid: &[f64]) -> Result<(Tuned, Table)> {
        use rayon::prelude::*;
        let detector = self.detector(sc)?;
        let cache = PassCache::new(sc, drive, &detector, self.geophone);
        let energy = cache.detection_range(Kind::Energy, self.pd, self.lo_m, self.hi_m)?;
        let comb = cache.detection_range(Kind::Comb, self.pd, self.lo_m, self.hi_m)?;
        let clipping = cache.clipping_range(self.lo_m, self.hi_m)?;
        seisig::progress::expect(grid.len() as u64);
        let table = grid
            .par_iter()
            .map(|&d| {
                let p = predict_pass(sc, d, drive, &detector, self.geophone);
                seisig::progress::advance(1);
                p
            })
            .collect::<Result<Vec<_>>>()?;
        Ok((
            Tuned {
                detector,
                energy,
                comb,
                clipping,
            },
            Table::Pass(table),
        ))
    }

    /// The detectors on the band and the vehicle's lines, with the digitiser.
    fn detector(&self, sc: &Scenario) -> Result<Detector> {
        let det = Detector::new(self.spec, self.noise, self.geophone, sc.vehicle.track_hz())?;
        match self.digitiser {
            Some(d) => det.with_digitiser(d),
            None => Ok(det),
        }
    }

    fn tune(&self, sc: &Scenario) -> Result<Tuned> {
        let det = self.detector(sc)?;
        let (g, pd, lo, hi) = (self.geophone, self.pd, self.lo_m, self.hi_m);
        let (detector, energy, comb) = if self.auto {
            let (de, energy) = optimise(sc, &det, g, Kind::Energy, pd, lo, hi)?;
            let (dc, comb) = optimise(sc, &det, g, Kind::Comb, pd, lo, hi)?;
            (det.restrict(de.energy_bins, dc.comb_bins)?, energy, comb)
        } else {
            let energy = detection_range(sc, &det, g, Kind::Energy, pd, lo, hi)?;
            let comb = detection_range(sc, &det, g, Kind::Comb, pd, lo, hi)?;
            (det, energy, comb)
        };
        let clipping = clipping_range(sc, &detector, g, lo, hi)?;
        Ok(Tuned {
            detector,
            energy,
            comb,
            clipping,
        })
    }
}

fn reach_text(r: &DetectionRange, lo: f64, hi: f64) -> String {
    let text = match r.reach {
        Reach::Range(m) => format!("{m:.1} m"),
        Reach::Below(_) => format!("none (P_d below target already at {} m)", fmt_value(lo)),
        Reach::Beyond(_) => format!("beyond {} m (the search's end)", fmt_value(hi)),
    };
    if r.monotonic {
        text
    } else {
        format!("{text} (P_d crosses the target more than once in range: the largest range found)")
    }
}

/// The detectors use the steady state, not the spectrum's window: give the
/// scenario a window holding at least one pulse of a slow vehicle (0.5 s,
/// or 1.25 a/V if longer), then check it.
fn fit_window(sc: &mut Scenario, sample_rate_hz: f64) -> Result<()> {
    let f_tr = sc.vehicle.track_hz();
    let lines = 0.5 * sample_rate_hz / f_tr;
    if lines > MAX_TRACK_LINES {
        return Err(Error::Usage(format!(
            "{} at {} m/s: V/a = {f_tr:.4e} Hz puts {lines:.3e} track lines below the detector's Nyquist \
             frequency, more than {MAX_TRACK_LINES:e} (each one computed): give a speed of at least {:.3e} m/s",
            sc.vehicle.name(),
            fmt_value(sc.vehicle.speed_m_s()),
            sc.vehicle.speed_m_s() * lines / MAX_TRACK_LINES
        )));
    }
    let w = (1.25 / f_tr).max(0.5);
    if w > sc.grid.window_s() {
        sc.grid = sc.grid.with_window(w)?;
    }
    sc.validate()
}

/// `--band`: LO:HI, or auto[:LO:HI] (search band, 1 to 200 Hz by default).
fn parse_band(text: &str) -> Result<((f64, f64), bool)> {
    let (rest, auto) = match text.strip_prefix("auto") {
        Some("") => return Ok(((1.0, 200.0), true)),
        Some(r) => match r.strip_prefix(':') {
            Some(r) => (r, true),
            None => (text, false),
        },
        None => (text, false),
    };
    let example = "LO:HI in Hz (e.g. 1:200), auto, or auto:LO:HI";
    let b = numbers("--band", rest, 2, example)
        .map_err(|_| Error::Usage(format!("--band {text:?}: give {example}")))?;
    Ok(((b[0], b[1]), auto))
}

/// `--noise` or `--noise-record`.
fn noise_of(
    args: &DetectArgs,
    spec: &DetectorSpec,
    g: Option<&Geophone>,
) -> Result<(NoiseModel, Option<PathBuf>)> {
    if let Some(p) = &args.noise_record {
        let r = seisig::output::record::read_record(p)?;
        if r.unit == seisig::signal::Unit::VoltageV && g.is_none() {
            return Err(Error::Usage(format!(
                "--noise-record {} holds geophone output (V): give its --geophone, whose response is divided out",
                p.display()
            )));
        }
        let segment = (spec.window_s * r.sample_rate_hz).round() as usize;
        let noise = NoiseModel::from_record(&p.display().to_string(), &r, segment, g)?;
        return Ok((noise, Some(p.clone())));
    }
    parse_noise(
        args.noise
            .as_deref()
            .expect("clap requires --noise or --noise-record"),
        args.extrapolate,
    )
}

/// Run `seisig detect`.
pub fn run(args: &DetectArgs) -> Result<Outcome> {
    if !(args.pd > 0.0 && args.pd < 1.0) {
        return Err(Error::invalid(
            "command line",
            "--pd",
            fmt_value(args.pd),
            "must be strictly between 0 and 1",
        ));
    }
    let ((band_lo, band_hi), auto) = parse_band(&args.band)?;
    let drive = if args.pass_by {
        if auto {
            return Err(Error::Usage(
                "--band auto optimises for a vehicle at a fixed range: give --pass-by a band LO:HI"
                    .into(),
            ));
        }
        let d = numbers("--drive", &args.drive, 2, "FROM:TO in m, e.g. -100:100")?;
        if !(d[0].is_finite() && d[1].is_finite() && d[1] > d[0]) {
            return Err(Error::Usage(format!(
                "--drive {:?}: give FROM:TO with FROM < TO, m along the path (0 = closest approach)",
                args.drive
            )));
        }
        Some(Drive {
            from_m: d[0],
            to_m: d[1],
        })
    } else {
        None
    };
    let r = numbers("--ranges", &args.ranges, 3, "LO:HI:N, e.g. 5:5000:40")?;
    let (lo_m, hi_m) = (r[0], r[1]);
    if !(lo_m > 0.0
        && hi_m > lo_m
        && hi_m.is_finite()
        && r[2] >= 2.0
        && r[2] <= 10_000.0
        && r[2].fract() == 0.0)
    {
        return Err(Error::Usage(format!(
            "--ranges {:?}: give 0 < LO < HI (m) and an integer 2 <= N <= 10000",
            args.ranges
        )));
    }
    let n_ranges = r[2] as usize;
    let record = match &args.record {
        Some(p) => {
            if args.vehicle.len() != 1 || args.ground.len() != 1 {
                return Err(Error::Usage(
                    "--record takes one --vehicle (its V/a places the comb detector's bins)".into(),
                ));
            }
            if auto {
                return Err(Error::Usage(
                    "--band auto optimises the band for a range of the model: give --record a band LO:HI \
                     (e.g. the one `detect --band auto` chose)"
                        .into(),
                ));
            }
            Some(seisig::output::record::read_record(p)?)
        }
        None => None,
    };
    let spec = DetectorSpec {
        window_s: args.window,
        sample_rate_hz: record
            .as_ref()
            .map_or(args.sample_rate, |r| r.sample_rate_hz),
        band_lo_hz: band_lo,
        band_hi_hz: band_hi,
        false_alarms_per_hour: args.false_alarms_per_hour,
    };
    spec.validate()?;
    let geophone = args.geophone.as_deref().map(Geophone::parse).transpose()?;
    let digitiser = args
        .digitiser
        .as_deref()
        .map(Digitiser::parse)
        .transpose()?;
    let (noise, noise_path) = noise_of(args, &spec, geophone.as_ref())?;
    noise.check_band(spec.band_lo_hz, spec.band_hi_hz)?;
    let csv_dest = args.csv.as_deref().map(Destination::parse);
    let side_path = match &csv_dest {
        Some(Destination::File(p)) => Some(sidecar(p)),
        _ => None,
    };
    // Every vehicle on every ground, grounds outermost.
    let mut scenarios = Vec::new();
    for gr in &args.ground {
        let model = ModelArgs {
            ground: gr.clone(),
            window: 0.5,
            df: 0.1,
            fmax: 200.0,
            sample_rate: None,
            rayleigh: args.rayleigh,
            green: args.green,
        };
        for v in &args.vehicle {
            let o = Overrides {
                range_m: lo_m,
                speed_m_s: args.overrides.speed,
                loss_factor: args.overrides.loss_factor,
                transform: Transform::Exact,
                geometry: None,
            };
            let (mut sc, vsrc, gsrc, gname) = scenario_unchecked(v, o, &model)?;
            super::args::without_engine(&mut sc, "detect");
            fit_window(&mut sc, spec.sample_rate_hz)?;
            refuse_costly(&sc)?;
            scenarios.push((sc, vsrc, gsrc, gname));
        }
    }
    let sources: Vec<&Source> = scenarios.iter().flat_map(|(_, v, g, _)| [v, g]).collect();
    let mut inputs = input_paths(&sources);
    inputs.extend(noise_path.as_deref());
    inputs.extend(args.record.as_deref());
    // A WAV's sidecar is read with it: never an output.
    let wav_sidecars: Vec<PathBuf> = noise_path
        .iter()
        .chain(args.record.iter())
        .map(|p| sidecar(p))
        .filter(|p| p.exists())
        .collect();
    inputs.extend(wav_sidecars.iter().map(PathBuf::as_path));
    let speeds = match &args.speeds {
        Some(text) => {
            if args.map.is_none() && args.map_csv.is_none() && args.pd_map.is_none() {
                return Err(Error::Usage(
                    "--speeds computes the detection range against speed: give --map PATH.png, --map-csv PATH \
                     or --pd-map PATH.png"
                        .into(),
                ));
            }
            let v = seisig::sweep::parse_values("--speeds", text)?;
            if let Some(p) = &args.pd_map {
                if !p.extension().is_some_and(|e| e.eq_ignore_ascii_case("png")) {
                    return Err(Error::Usage(format!(
                        "--pd-map {}: the heat map is written as PNG: give a .png path",
                        p.display()
                    )));
                }
                if args.vehicle.len() != 1 || args.ground.len() != 1 {
                    return Err(Error::Usage(
                        "--pd-map draws one case: give one --vehicle and one --ground".into(),
                    ));
                }
                let step = v.get(1).map_or(0.0, |b| b - v[0]);
                let even = v.len() >= 2
                    && step > 0.0
                    && v.windows(2)
                        .all(|w| ((w[1] - w[0]) / step - 1.0).abs() < 1e-6);
                if !even {
                    return Err(Error::Usage(format!(
                        "--pd-map needs at least two evenly spaced, increasing --speeds (START:STOP:STEP), not {text:?}"
                    )));
                }
            }
            v
        }
        None => Vec::new(),
    };
    let mut outputs = csv_png_outputs(csv_dest.as_ref(), side_path.as_deref(), None);
    if let Some(p) = &args.map {
        outputs.push(seisig::output::guard::Output::new("--map", p));
    }
    let map_side = args.map_csv.as_deref().map(sidecar);
    if let Some(p) = &args.map_csv {
        outputs.push(seisig::output::guard::Output::new("--map-csv", p));
    }
    if let Some(p) = &map_side {
        outputs.push(seisig::output::guard::Output::new("--map-csv sidecar", p));
    }
    if let Some(p) = &args.pd_map {
        outputs.push(seisig::output::guard::Output::new("--pd-map", p));
    }
    guard::check(&inputs, &outputs)?;

    let setting = Setting {
        spec,
        auto,
        noise: &noise,
        geophone: geophone.as_ref(),
        digitiser,
        pd: args.pd,
        lo_m,
        hi_m,
        drive,
    };
    if let Some(r) = &record {
        let (sc, ..) = &scenarios[0];
        return run_record(args, r, sc, &setting, csv_dest.as_ref());
    }
    let grid: Vec<f64> = (0..n_ranges)
        // The ends exactly as given (exp(ln 5) is 4.999999999999999).
        .map(|i| match i {
            0 => lo_m,
            i if i == n_ranges - 1 => hi_m,
            i => (lo_m.ln() + (hi_m / lo_m).ln() * i as f64 / (n_ranges - 1) as f64).exp(),
        })
        .collect();
    let mut cases = Vec::new();
    for (sc, source, gsrc, gname) in &scenarios {
        let (tuned, table) = match setting.drive {
            Some(drive) => setting.tune_pass(sc, drive, &grid)?,
            None => {
                let tuned = setting.tune(sc)?;
                let table = grid
                    .iter()
                    .map(|&rho| predict(sc, rho, &tuned.detector, geophone.as_ref()))
                    .collect::<Result<Vec<_>>>()?;
                (tuned, Table::Fixed(table))
            }
        };
        cases.push(Case {
            name: sc.vehicle.name().to_string(),
            source: source.clone(),
            ground: gname.clone(),
            ground_source: gsrc.clone(),
            speed_m_s: sc.vehicle.speed_m_s(),
            track_hz: sc.vehicle.track_hz(),
            tuned,
            table,
        });
    }

    let mut files = Vec::new();
    if !speeds.is_empty() {
        let mut rows = Vec::new();
        let mut pd_columns: Vec<Vec<f64>> = Vec::new();
        for (sc, source, gsrc, gname) in &scenarios {
            for &v in &speeds {
                let mut at = sc.clone();
                at.vehicle = at
                    .vehicle
                    .with_speed(v)
                    .map_err(|e| e.with_origin("command line").renamed("--speeds"))?;
                fit_window(&mut at, spec.sample_rate_hz)?;
                let track_hz = at.vehicle.track_hz();
                // No line of the vehicle in the band (the comb's own test):
                // no detection at this speed, not an error of the whole map.
                let tuned = if spec.comb_bins(track_hz).is_empty() {
                    None
                } else {
                    Some(setting.tune(&at)?)
                };
                if args.pd_map.is_some() {
                    // P_d of the energy detector at every range (0 with no line in the band).
                    pd_columns.push(match &tuned {
                        Some(t) => grid
                            .iter()
                            .map(|&rho| {
                                Ok(predict(&at, rho, &t.detector, geophone.as_ref())?.pd_energy)
                            })
                            .collect::<Result<Vec<f64>>>()?,
                        None => vec![0.0; grid.len()],
                    });
                }
                rows.push(SpeedRow {
                    vehicle: source.stem.clone(),
                    ground: gsrc.stem.clone(),
                    name: format!("{} on {gname}", at.vehicle.name()),
                    speed_m_s: v,
                    track_hz,
                    tuned,
                });
            }
        }
        if let Some(p) = &args.map_csv {
            files.push((p.clone(), map_csv(&rows)));
            let side = sidecar_json(args, &setting, &cases, n_ranges, Some(&speeds));
            files.push((map_side.clone().expect("a sidecar"), side));
        }
        if let Some(p) = &args.pd_map {
            let map = pd_heat_map(
                &rows,
                &speeds,
                &grid,
                &pd_columns,
                &setting,
                noise.describe(),
            );
            files.push((p.clone(), seisig::output::heatmap::render_png(&map)?));
        }
        if let Some(p) = &args.map {
            let title = format!(
                "Detection range at P_d = {}, {} false alarm(s)/h",
                fmt_value(args.pd),
                fmt_value(spec.false_alarms_per_hour)
            );
            let subtitle = format!(
                "noise {}; {} s windows, {} {}-{} Hz",
                noise.describe(),
                fmt_value(spec.window_s),
                if auto { "bands optimised in" } else { "band" },
                fmt_value(spec.band_lo_hz),
                fmt_value(spec.band_hi_hz)
            );
            files.push((
                p.clone(),
                seisig::output::plot::render_for(
                    p,
                    &map_figure(&rows, &speeds, &title, &subtitle),
                )?,
            ));
        }
    }
    let mut stdout_csv = None;
    if let Some(dest) = &csv_dest {
        let bytes = csv_bytes(&cases, digitiser.is_some(), geophone.is_some());
        match dest {
            Destination::Stdout => stdout_csv = Some(bytes),
            Destination::File(p) => {
                files.push((p.clone(), bytes));
                let side = sidecar_json(args, &setting, &cases, n_ranges, None);
                files.push((side_path.clone().expect("a file has a sidecar"), side));
            }
        }
    }
    atomic::write_all(&files)?;
    if let Some(bytes) = stdout_csv {
        if !emit(&Destination::Stdout, &bytes)? {
            return Ok(Outcome::BrokenPipe);
        }
    }
    let grounds: Vec<&str> = {
        let mut g: Vec<&str> = cases.iter().map(|c| c.ground.as_str()).collect();
        g.dedup();
        g
    };
    let mut text = format!(
        "detect: ground {}, noise {}, window {} s at {} Hz, {} {} to {} Hz, {} false alarm(s)/h \
         (P_fa {:.3e} per window), P_d target {}\n",
        grounds.join(" | "),
        noise.describe(),
        fmt_value(spec.window_s),
        fmt_value(spec.sample_rate_hz),
        if auto { "bands optimised in" } else { "band" },
        fmt_value(spec.band_lo_hz),
        fmt_value(spec.band_hi_hz),
        fmt_value(spec.false_alarms_per_hour),
        spec.p_fa(),
        fmt_value(args.pd)
    );
    if let Some(d) = &digitiser {
        text.push_str(&format!(
            "digitiser: {} bits, ±{} V full scale, LSB {:.3e} V, noise floor {:.3e} V²/Hz\n",
            d.bits,
            fmt_value(d.full_scale_v),
            d.lsb_v(),
            d.psd_v2_per_hz(spec.sample_rate_hz)
        ));
        // The background alone, over the band (Parseval: mean square
        // (2/N²) Σ P_k over the band's bins).
        if let Some(c) = cases.first() {
            let det = &c.tuned.detector;
            let ms: f64 = det
                .energy_bins
                .iter()
                .map(|&k| det.noise_per_bin[k])
                .sum::<f64>()
                * 2.0
                / (det.n as f64 * det.n as f64);
            if ms.sqrt() > d.full_scale_v / 3.0 {
                text.push_str(&format!(
                    "  note: the background alone is {:.3e} V RMS in the band, more than a third of full scale: \
                     the digitiser clips on noise, and the detection ranges, which assume it does not, are too long\n",
                    ms.sqrt()
                ));
            }
        }
    }
    if let NoiseModel::Table {
        welch_segments: Some(k),
        ..
    } = &noise
    {
        let k = *k as f64;
        if k < MIN_NOISE_SEGMENTS {
            text.push_str(&format!(
                "  note: the background record holds {k} window(s): each bin's PSD scatters by about {:.0}% \
                 (1/sqrt(0.53 K)), so the false-alarm rate is not as designed; give a record of at least \
                 {MIN_NOISE_SEGMENTS} windows\n",
                100.0 / (0.53 * k).sqrt()
            ));
        }
    }
    let what = match drive {
        Some(d) => format!(
            "pass-by detection range (closest distance of the path, drive {} to {} m)",
            fmt_value(d.from_m),
            fmt_value(d.to_m)
        ),
        None => "detection range".to_string(),
    };
    for c in &cases {
        let t = &c.tuned;
        let on = if args.ground.len() > 1 {
            format!(" on {}", c.ground)
        } else {
            String::new()
        };
        text.push_str(&format!(
            "{}{on} at {} m/s (V/a = {:.3} Hz): {what}, energy detector ({} bins{}): {}; \
             comb detector ({} bins{}): {}\n",
            c.name,
            fmt_value(c.speed_m_s),
            c.track_hz,
            t.detector.energy_bins.len(),
            band_text(&t.detector, auto),
            reach_text(&t.energy, lo_m, hi_m),
            t.detector.comb_bins.len(),
            comb_text(&t.detector, auto),
            reach_text(&t.comb, lo_m, hi_m),
        ));
        if let Some(cl) = &t.clipping {
            let fs = digitiser.map_or(0.0, |d| d.full_scale_v);
            text.push_str(&match cl.reach {
                Reach::Range(m) => format!(
                    "  saturates the digitiser (±{} V) within {m:.1} m\n",
                    fmt_value(fs)
                ),
                Reach::Below(_) => format!(
                    "  stays within the digitiser's ±{} V from {} m\n",
                    fmt_value(fs),
                    fmt_value(lo_m)
                ),
                Reach::Beyond(_) => format!(
                    "  saturates the digitiser (±{} V) over the whole search, to {} m\n",
                    fmt_value(fs),
                    fmt_value(hi_m)
                ),
            });
        }
    }
    if !files.is_empty() {
        text.push_str(&format!("wrote {}\n", super::paths(&files)));
    }
    super::finish(&text, None)
}

/// ", 30-70 Hz" for an optimised energy band.
fn band_text(det: &Detector, auto: bool) -> String {
    if !auto {
        return String::new();
    }
    match det.energy_band_hz() {
        (a, b) if a == b => format!(", {} Hz", fmt_value(a)),
        (a, b) => format!(", {}-{} Hz", fmt_value(a), fmt_value(b)),
    }
}

/// ", lines at 34, 68 Hz" for an optimised comb.
fn comb_text(det: &Detector, auto: bool) -> String {
    if !auto {
        return String::new();
    }
    let df = det.spec.sample_rate_hz / det.n as f64;
    let lines: Vec<String> = det
        .comb_bins
        .iter()
        .map(|&k| fmt_value(k as f64 * df))
        .collect();
    format!(", lines at {} Hz", lines.join(", "))
}

/// `detect --record`: both detectors over back-to-back windows of the
/// record; the windows that cross their thresholds, merged into intervals.
fn run_record(
    args: &DetectArgs,
    r: &seisig::signal::Record,
    sc: &Scenario,
    setting: &Setting,
    csv_dest: Option<&Destination>,
) -> Result<Outcome> {
    let (spec, noise, geophone) = (setting.spec, setting.noise, setting.geophone);
    use seisig::signal::Unit;
    let source = args
        .record
        .as_ref()
        .expect("record mode")
        .display()
        .to_string();
    match (r.unit, geophone) {
        (Unit::VelocityMS, None) | (Unit::VoltageV, Some(_)) => {}
        (Unit::VelocityMS, Some(_)) => {
            return Err(Error::Usage(format!(
                "{source} holds velocity (m/s): --geophone is for a record of geophone output (V)"
            )))
        }
        (Unit::VoltageV, None) => {
            return Err(Error::Usage(format!(
                "{source} holds geophone output (V): give its --geophone so that the noise model passes through it"
            )))
        }
    }
    let detector = setting.detector(sc)?;
    let n = spec.samples();
    let windows = r.samples.len() / n;
    if windows == 0 {
        return Err(Error::BadRecord {
            origin: source,
            message: format!(
                "{} samples, shorter than one --window of {} s ({n} samples)",
                r.samples.len(),
                fmt_value(spec.window_s)
            ),
        });
    }
    let mut rows = Vec::with_capacity(windows);
    for w in 0..windows {
        let x = &r.samples[w * n..(w + 1) * n];
        let t0 = r.start_s + (w * n) as f64 / r.sample_rate_hz;
        rows.push((
            t0,
            detector.statistic(x, Kind::Energy),
            detector.statistic(x, Kind::Comb),
        ));
    }
    let t_w = n as f64 / r.sample_rate_hz;
    let intervals = |kind: usize, eta: f64| {
        let mut out: Vec<(f64, f64)> = Vec::new();
        for row in &rows {
            let d = if kind == 0 { row.1 } else { row.2 };
            if d > eta {
                match out.last_mut() {
                    Some(last) if (last.1 - row.0).abs() < 1e-9 * t_w.max(1.0) => {
                        last.1 = row.0 + t_w
                    }
                    _ => out.push((row.0, row.0 + t_w)),
                }
            }
        }
        out
    };
    let (eta_e, eta_c) = (
        detector.threshold(Kind::Energy),
        detector.threshold(Kind::Comb),
    );
    let energy = intervals(0, eta_e);
    let comb = intervals(1, eta_c);
    let count = |kind: usize, eta: f64| {
        rows.iter()
            .filter(|row| (if kind == 0 { row.1 } else { row.2 }) > eta)
            .count()
    };
    let mut files = Vec::new();
    let mut stdout_csv = None;
    if let Some(dest) = csv_dest {
        let mut out = b"t_start_s,t_end_s,d_energy,threshold_energy,detected_energy,d_comb,threshold_comb,detected_comb\n".to_vec();
        let mut b = ryu::Buffer::new();
        for &(t0, de, dc) in &rows {
            seisig::output::csv::push_row(&mut out, &mut b, [t0, t0 + t_w, de, eta_e]);
            out.pop();
            out.extend_from_slice(if de > eta_e { b",1," } else { b",0," });
            seisig::output::csv::push_row(&mut out, &mut b, [dc, eta_c]);
            out.pop();
            out.extend_from_slice(if dc > eta_c { b",1\n" } else { b",0\n" });
        }
        match dest {
            Destination::Stdout => stdout_csv = Some(out),
            Destination::File(p) => files.push((p.clone(), out)),
        }
    }
    atomic::write_all(&files)?;
    if let Some(bytes) = stdout_csv {
        if !emit(&Destination::Stdout, &bytes)? {
            return Ok(Outcome::BrokenPipe);
        }
    }
    let list = |v: &[(f64, f64)]| {
        if v.is_empty() {
            "none".to_string()
        } else {
            v.iter()
                .map(|(a, b)| format!("{a:.1}-{b:.1} s"))
                .collect::<Vec<_>>()
                .join(", ")
        }
    };
    let mut text = format!(
        "detect: {source}: {windows} windows of {} s at {} Hz, band {} to {} Hz, noise {}, {} false alarm(s)/h \
         (P_fa {:.3e} per window; {:.3} expected in this record), comb on V/a = {:.3} Hz of {}\n",
        fmt_value(t_w),
        fmt_value(r.sample_rate_hz),
        fmt_value(spec.band_lo_hz),
        fmt_value(spec.band_hi_hz),
        noise.describe(),
        fmt_value(spec.false_alarms_per_hour),
        spec.p_fa(),
        spec.p_fa() * windows as f64,
        sc.vehicle.track_hz(),
        sc.vehicle.name()
    );
    text.push_str(&format!(
        "  energy detector: {} window(s) detected: {}\n  comb detector:   {} window(s) detected: {}\n",
        count(0, eta_e),
        list(&energy),
        count(1, eta_c),
        list(&comb)
    ));
    if !files.is_empty() {
        text.push_str(&format!("wrote {}\n", super::paths(&files)));
    }
    super::finish(&text, None)
}

/// One vehicle on one ground at one speed of `--speeds`.
struct SpeedRow {
    vehicle: String,
    ground: String,
    name: String,
    speed_m_s: f64,
    track_hz: f64,
    /// The detectors and their ranges (None: no line n V/a in the band).
    tuned: Option<Tuned>,
}

/// The range of a detection as a number, with what it means: a range,
/// or the search's end when P_d is below the target already at its
/// shortest range (`below`) or still above it at its longest (`beyond`).
fn reach_value(r: Option<&DetectionRange>) -> (Option<f64>, &'static str) {
    match r.map(|r| r.reach) {
        Some(Reach::Range(m)) => (Some(m), "range"),
        Some(Reach::Below(m)) => (Some(m), "below"),
        Some(Reach::Beyond(m)) => (Some(m), "beyond"),
        None => (None, "no_line_in_band"),
    }
}

/// The detection range against speed as CSV, with the energy band and the
/// comb's line count used at each speed.
fn map_csv(rows: &[SpeedRow]) -> Vec<u8> {
    let mut out =
        b"vehicle,ground,speed_m_s,track_hz,range_energy_m,energy_status,range_comb_m,comb_status,\
energy_lo_hz,energy_hi_hz,comb_lines\n"
            .to_vec();
    let mut b = ryu::Buffer::new();
    for r in rows {
        let (e, es) = reach_value(r.tuned.as_ref().map(|t| &t.energy));
        let (c, cs) = reach_value(r.tuned.as_ref().map(|t| &t.comb));
        out.extend_from_slice(format!("{},{},", r.vehicle, r.ground).as_bytes());
        seisig::output::csv::push_row(&mut out, &mut b, [r.speed_m_s, r.track_hz]);
        for (value, status) in [(e, es), (c, cs)] {
            out.pop();
            out.push(b',');
            // No range (no line in the band): an empty field.
            if let Some(m) = value {
                seisig::output::csv::push_f64(&mut out, &mut b, m);
            }
            out.extend_from_slice(format!(",{status}\n").as_bytes());
        }
        out.pop();
        match &r.tuned {
            Some(t) => {
                let (lo, hi) = t.detector.energy_band_hz();
                out.push(b',');
                seisig::output::csv::push_row(&mut out, &mut b, [lo, hi]);
                out.pop();
                out.extend_from_slice(format!(",{}\n", t.detector.comb_bins.len()).as_bytes());
            }
            None => out.extend_from_slice(b",,,0\n"),
        }
    }
    out
}

/// The detection range against speed: a curve per vehicle and detector
/// (energy solid, comb dashed, one colour per vehicle); only true ranges
/// are drawn (not the search's ends).
fn map_figure(rows: &[SpeedRow], speeds: &[f64], title: &str, subtitle: &str) -> Figure {
    let mut curves = Vec::new();
    let mut names: Vec<&str> = Vec::new();
    for r in rows {
        if !names.contains(&r.name.as_str()) {
            names.push(&r.name);
        }
    }
    for (i, name) in names.iter().enumerate() {
        for (comb, label) in [(false, "energy detector"), (true, "comb detector")] {
            let (x, y): (Vec<f64>, Vec<f64>) = rows
                .iter()
                .filter(|r| r.name == *name)
                .filter_map(|r| {
                    let t = r.tuned.as_ref()?;
                    match (if comb { &t.comb } else { &t.energy }).reach {
                        Reach::Range(m) => Some((r.speed_m_s, m)),
                        _ => None,
                    }
                })
                .unzip();
            curves.push(Curve {
                label: Some(format!("{name}, {label}")),
                x,
                y,
                dashed: comb,
                colour: Some(i),
                points: speeds.len() == 1,
            });
        }
    }
    let lo = speeds.iter().copied().fold(f64::INFINITY, f64::min);
    let hi = speeds.iter().copied().fold(f64::NEG_INFINITY, f64::max);
    let pad = if hi > lo { 0.0 } else { 0.5 };
    Figure {
        title: title.to_string(),
        subtitle: subtitle.to_string(),
        x_label: "Speed V (m/s)".into(),
        x_range: (lo - pad, hi + pad),
        log_x: false,
        panels: vec![Panel {
            y_label: "Detection range".into(),
            y_unit: "m".into(),
            y_scale: YScale::Linear,
            curves,
            annotations: Vec::new(),
            markers: Vec::new(),
        }],
        size: SIZE,
    }
}

/// P_d against range (or a pass-by's offset): one row per case and range.
fn csv_bytes(cases: &[Case], digitiser: bool, volts: bool) -> Vec<u8> {
    let columns = match cases.first().map(|c| &c.table) {
        Some(Table::Pass(_)) => {
            "offset_m,pd_energy,pd_comb,windows,closest_s,lambda_max_energy,lambda_max_comb"
        }
        _ => "range_m,pd_energy,pd_comb,snr_db,lambda_energy,lambda_comb",
    };
    let mut out = format!(
        "vehicle,ground,{columns},{}{}\n",
        if volts { "peak_v" } else { "peak_m_s" },
        if digitiser { ",clipped" } else { "" }
    )
    .into_bytes();
    let mut b = ryu::Buffer::new();
    for c in cases {
        let rows: Vec<(Vec<f64>, bool)> = match &c.table {
            Table::Fixed(t) => t
                .iter()
                .map(|p| {
                    let row = vec![
                        p.range_m,
                        p.pd_energy,
                        p.pd_comb,
                        p.snr_db,
                        p.lambda_energy,
                        p.lambda_comb,
                        p.peak,
                    ];
                    (row, p.clipped)
                })
                .collect(),
            Table::Pass(t) => t
                .iter()
                .map(|p| {
                    let row = vec![
                        p.offset_m,
                        p.pd_energy,
                        p.pd_comb,
                        p.windows as f64,
                        p.closest_s,
                        p.lambda_max_energy,
                        p.lambda_max_comb,
                        p.peak,
                    ];
                    (row, p.clipped)
                })
                .collect(),
        };
        for (row, clipped) in rows {
            // Numbers in ryu's shortest form (1e-240, not 240 zeros).
            out.extend_from_slice(
                format!("{},{},", c.source.stem, c.ground_source.stem).as_bytes(),
            );
            // A value that is not finite (10 log10 of a λ that underflowed
            // to 0 far away) is left empty: a missing value to pandas.
            for (i, x) in row.iter().enumerate() {
                if i > 0 {
                    out.push(b',');
                }
                if x.is_finite() {
                    seisig::output::csv::push_f64(&mut out, &mut b, *x);
                }
            }
            out.push(b'\n');
            if digitiser {
                out.pop();
                out.extend_from_slice(if clipped { b",1\n" } else { b",0\n" });
            }
        }
    }
    out
}

/// The P_d heat map: speed across, range up (log), P_d of the energy
/// detector as colour, and both detection ranges over it.
fn pd_heat_map(
    rows: &[SpeedRow],
    speeds: &[f64],
    grid: &[f64],
    columns: &[Vec<f64>],
    s: &Setting,
    noise: String,
) -> seisig::output::heatmap::HeatMap {
    use seisig::output::heatmap::{HeatMap, Overlay, Scale};
    let level_db = (0..grid.len())
        .flat_map(|i| columns.iter().map(move |c| c[i] as f32))
        .collect();
    let overlays = [("energy", false), ("comb", true)]
        .into_iter()
        .map(|(label, comb)| Overlay {
            label: format!("{label}: P_d = {}", fmt_value(s.pd)),
            points: rows
                .iter()
                .filter_map(|r| {
                    let t = r.tuned.as_ref()?;
                    match (if comb { &t.comb } else { &t.energy }).reach {
                        Reach::Range(m) => Some((r.speed_m_s, m)),
                        _ => None,
                    }
                })
                .collect(),
        })
        .collect();
    HeatMap {
        title: format!(
            "P_d of the energy detector, {}",
            rows.first().map_or("", |r| r.name.as_str())
        ),
        subtitle: format!(
            "noise {noise}; {} s windows, {}-{} Hz, {} false alarm(s)/h",
            fmt_value(s.spec.window_s),
            fmt_value(s.spec.band_lo_hz),
            fmt_value(s.spec.band_hi_hz),
            fmt_value(s.spec.false_alarms_per_hour)
        ),
        frequency_hz: speeds.to_vec(),
        speeds: grid.to_vec(),
        level_db,
        level_label: "Detection probability P_d".into(),
        overlays,
        size: SIZE,
        x_label: "Speed V (m/s)".into(),
        y_label: "Range ρ (m)".into(),
        scale: Scale::Fraction,
        log_y: true,
    }
}

/// The sidecar: every parameter, and each case's detectors and ranges
/// (with the speeds of a map).
fn sidecar_json(
    args: &DetectArgs,
    s: &Setting,
    cases: &[Case],
    n_ranges: usize,
    speeds: Option<&[f64]>,
) -> Vec<u8> {
    let df = s.spec.sample_rate_hz / s.spec.samples() as f64;
    let vehicles: Vec<serde_json::Value> = cases
        .iter()
        .map(|c| {
            let d = &c.tuned.detector;
            let (lo, hi) = d.energy_band_hz();
            serde_json::json!({
                "name": c.name,
                "file": c.source.origin,
                "csv_stem": c.source.stem,
                "ground": { "name": c.ground, "file": c.ground_source.origin, "csv_stem": c.ground_source.stem },
                "speed_m_s": c.speed_m_s,
                "track_hz": c.track_hz,
                "energy_bins": d.energy_bins.len(),
                "energy_band_hz": [lo, hi],
                "comb_bins": d.comb_bins,
                "comb_lines_hz": d.comb_bins.iter().map(|&k| k as f64 * df).collect::<Vec<_>>(),
                "threshold_energy": d.threshold_energy,
                "threshold_comb": d.threshold_comb,
                "detection_range_energy": c.tuned.energy,
                "detection_range_comb": c.tuned.comb,
                "clipping_range": c.tuned.clipping,
            })
        })
        .collect();
    let v = serde_json::json!({
        "command": "detect",
        "grounds": args.ground,
        "loss_factor_override": args.overrides.loss_factor,
        "speed_override_m_s": args.overrides.speed,
        "rayleigh": format!("{:?}", args.rayleigh).to_lowercase(),
        "green": format!("{:?}", args.green).to_lowercase(),
        "noise": s.noise,
        "noise_description": s.noise.describe(),
        "detector": s.spec,
        "band": if s.auto { "optimised per case in the detector's band (docs/physics.md, Detection)" } else { "as given" },
        "p_fa_per_window": s.spec.p_fa(),
        "statistic": "D = sum over bins k of 2|X_k|^2/P_k, P_k = (N f_s/2) N(f_k) |H(f_k)|^2 (+ N sigma^2 of a digitiser); chi-square 2M dof under H0, noncentral with lambda = sum 2|S_k|^2/P_k",
        "pd_target": s.pd,
        "ranges_m": { "lo": s.lo_m, "hi": s.hi_m, "n": n_ranges, "spacing": "logarithmic" },
        "pass_by": s.drive.map(|d| serde_json::json!({
            "drive_m": d,
            "ranges_are": "the closest distance (offset) of the straight path",
            "pd": "1 - prod over back-to-back windows (one centred on the closest approach) of (1 - P_d of the window)",
        })),
        "geophone": s.geophone,
        "digitiser": s.digitiser,
        "vehicles": vehicles,
        "map_speeds_m_s": speeds,
        "seisig_version": env!("CARGO_PKG_VERSION"),
    });
    let mut s = serde_json::to_string_pretty(&v).expect("JSON of plain values");
    s.push('\n');
    s.into_bytes()
}
