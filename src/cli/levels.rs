//! `seisig levels`: vibration levels of a record or of a model case (PPV,
//! RMS, L_v re 1e-9 m/s, VdB re 1 µin/s, KB_Fmax per DIN 45669-1 /
//! DIN 4150-2, one-third-octave bands per IEC 61260-1), compared with a
//! criterion (DIN 4150-3 Table 1, FTA 2006 Table 8-1), and for a model
//! case the distance beyond which the criterion is met.

use std::path::{Path, PathBuf};

use clap::Args;

use super::args::{scenario_unchecked, ModelArgs, OverrideArgs, Overrides, TransformArg};
use super::files::{csv_png_outputs, input_paths};
use super::Outcome;
use seisig::levels::{self, criterion_distance, distance_text, Criterion, Distance, Levels};
use seisig::model::check::{require, Bound};
use seisig::model::Scenario;
use seisig::output::atomic::{self, Destination};
use seisig::output::csv::push_row;
use seisig::output::guard;
use seisig::output::record::{read_record, sidecar};
use seisig::signal::{self, Record};
use seisig::{Error, Result};

/// Relative tolerance of the criterion distance.
pub const DISTANCE_TOL: f64 = 1e-6;

/// Relative tolerance of a pass-by's criterion offset (each step is a
/// whole pass-by synthesis).
pub const PASS_DISTANCE_TOL: f64 = 1e-4;

/// The tolerance of the criterion distance of `args`' model case.
fn distance_tol(args: &LevelsArgs) -> f64 {
    if args.offset.is_some() {
        PASS_DISTANCE_TOL
    } else {
        DISTANCE_TOL
    }
}

/// Options of `seisig levels`.
#[derive(Debug, Args)]
#[command(after_help = "Examples:
  seisig levels --vehicle leopard1 --range 11.8 --criterion din4150-3:dwellings
  seisig levels --vehicle fuchs --range 20 --criterion fta:residential-frequent --csv bands.csv
  seisig signal --vehicle leopard1 --range 11.8 --csv v.csv && seisig levels v.csv")]
pub struct LevelsArgs {
    /// A `time_s,velocity_m_s` CSV or a WAV file (as `analyse` reads them); or give --vehicle.
    #[arg(
        value_name = "RECORD",
        required_unless_present = "vehicle",
        conflicts_with = "vehicle"
    )]
    pub file: Option<PathBuf>,
    /// Model case: built-in vehicle or path to a vehicle TOML file (the steady state at --range).
    #[arg(long, value_name = "NAME|PATH")]
    pub vehicle: Option<String>,
    /// Model case: source-to-sensor distance ρ, m.
    #[arg(
        long,
        value_name = "M",
        default_value_t = 11.8,
        allow_negative_numbers = true,
        conflicts_with = "file"
    )]
    pub range: f64,
    /// Model case: a pass-by instead of the steady state, the path's closest distance to the
    /// sensor, m (the criterion distance is then this offset).
    #[arg(
        long,
        value_name = "M",
        allow_negative_numbers = true,
        conflicts_with_all = ["file", "range", "duration"]
    )]
    pub offset: Option<f64>,
    /// Pass-by: --from and --to.
    #[command(flatten)]
    pub drive: super::args::DriveArgs,
    /// Model case: record length, s.
    #[arg(
        long,
        value_name = "S",
        default_value_t = 10.0,
        allow_negative_numbers = true,
        conflicts_with = "file"
    )]
    pub duration: f64,
    /// Model case: sample rate, Hz.
    #[arg(
        long,
        value_name = "HZ",
        default_value_t = 2000.0,
        allow_negative_numbers = true,
        conflicts_with = "file"
    )]
    pub sample_rate: f64,
    /// --speed and --loss-factor (model case).
    #[command(flatten)]
    pub overrides: OverrideArgs,
    /// Model case: built-in ground or path to a ground TOML file.
    #[arg(
        long,
        value_name = "NAME|PATH",
        default_value = "sand",
        conflicts_with = "file"
    )]
    pub ground: String,
    /// Rayleigh wave speed (model case).
    #[arg(long, value_enum, default_value_t = super::args::RayleighArg::Exact)]
    pub rayleigh: super::args::RayleighArg,
    /// Model case: Green's function, Eq 11 or the full wave field (a layered ground needs full;
    /// a pass-by on layered ground: the modal far field).
    #[arg(long, value_enum, default_value_t = super::args::GreenArg::Rayleigh)]
    pub green: super::args::GreenArg,
    /// Compare with a criterion: din4150-3:commercial|dwellings|sensitive,
    /// fta:sensitive, fta:residential-frequent|infrequent, fta:institutional-frequent|infrequent.
    #[arg(long, value_name = "NAME")]
    pub criterion: Option<String>,
    /// Write the one-third-octave bands as CSV (`-` for stdout); a JSON sidecar PATH.json holds every parameter.
    #[arg(long, value_name = "PATH")]
    pub csv: Option<String>,
}

fn model_args(args: &LevelsArgs) -> ModelArgs {
    super::args::signal_model_args(&args.ground, args.rayleigh, args.green)
}

/// The model's record at distance `range_m`: with `--offset` the pass-by
/// on a path that far from the sensor, else the steady state at that range,
/// a whole number of track periods long ([`levels::whole_periods`]).
fn model_record(sc: &Scenario, range_m: f64, args: &LevelsArgs) -> Result<Record> {
    if args.offset.is_some() {
        let pass = signal::PassBy::new(range_m, args.drive.from, args.drive.to)?;
        return signal::pass_by(sc, &pass, args.sample_rate);
    }
    let mut at = sc.clone();
    at.range_m = require("range_m", range_m, Bound::Positive)?;
    let (d, fs) = levels::whole_periods(args.duration, args.sample_rate, sc.vehicle.track_hz());
    signal::stationary(&at, d, fs, None, None)
}

/// The band CSV.
fn bands_csv(l: &Levels) -> Vec<u8> {
    let mut out = b"band_centre_hz,nominal_hz,lower_hz,upper_hz,v_rms_m_s,l_v_db_re_1e-9_m_s,vdb_re_1_uin_s\n"
        .to_vec();
    let mut buf = ryu::Buffer::new();
    for b in &l.bands {
        let band = [
            b.band.centre_hz,
            b.band.nominal_hz,
            b.band.lower_hz,
            b.band.upper_hz,
        ];
        if b.resolved {
            push_row(
                &mut out,
                &mut buf,
                band.into_iter().chain([b.v_rms_m_s, b.level_db(), b.vdb()]),
            );
        } else {
            // Rounding only (below the numerical floor): the levels are
            // left empty, a missing value to pandas and MATLAB.
            push_row(&mut out, &mut buf, band);
            out.pop();
            out.extend_from_slice(b",,,\n");
        }
    }
    out
}

/// A level in dB for text: `-inf` kept short.
fn db(x: f64) -> String {
    if x.is_finite() {
        format!("{x:7.2}")
    } else {
        format!("{:>7}", "-inf")
    }
}

/// Run `seisig levels`.
pub fn run(args: &LevelsArgs) -> Result<Outcome> {
    let criterion = args
        .criterion
        .as_deref()
        .map(|c| {
            Criterion::parse(c).map_err(|e| e.with_origin("command line").renamed("--criterion"))
        })
        .transpose()?;
    let csv_dest = args.csv.as_deref().map(Destination::parse);
    let csv_sidecar = match &csv_dest {
        Some(Destination::File(p)) => Some(sidecar(p)),
        _ => None,
    };
    let outputs = csv_png_outputs(csv_dest.as_ref(), csv_sidecar.as_deref(), None);
    let bands = levels::default_bands();
    let (record, source, model, inputs) = match (&args.file, &args.vehicle) {
        (Some(file), _) => {
            if args.overrides.speed.is_some() || args.overrides.loss_factor.is_some() {
                return Err(Error::Usage(
                    "--speed and --loss-factor set a model case: give --vehicle, not a RECORD"
                        .into(),
                ));
            }
            let record_sidecar = sidecar(file);
            let mut inputs: Vec<&Path> = vec![file.as_path()];
            if record_sidecar.exists() {
                inputs.push(&record_sidecar);
            }
            guard::check(&inputs, &outputs)?;
            (
                read_record(file)?,
                file.display().to_string(),
                None,
                serde_json::json!({ "record": file.display().to_string() }),
            )
        }
        (None, Some(vehicle)) => {
            let o = Overrides {
                range_m: args.range,
                speed_m_s: args.overrides.speed,
                loss_factor: args.overrides.loss_factor,
                transform: TransformArg::Exact.into(),
                geometry: None,
            };
            let (sc, vsrc, gsrc, ground_name) = scenario_unchecked(vehicle, o, &model_args(args))?;
            for (flag, x) in [
                match args.offset {
                    Some(d) => ("--offset", d),
                    None => ("--range", args.range),
                },
                ("--duration", args.duration),
                ("--sample-rate", args.sample_rate),
            ] {
                require(flag, x, Bound::Positive).map_err(|e| e.with_origin("command line"))?;
            }
            guard::check(&input_paths(&[&vsrc, &gsrc]), &outputs)?;
            let distance = args.offset.unwrap_or(args.range);
            let r = model_record(&sc, distance, args)?;
            let field = match args.green {
                super::args::GreenArg::Rayleigh => "",
                super::args::GreenArg::Full => ", full wave field",
            };
            let title = match args.offset {
                Some(d) => format!(
                    "{}, pass-by at {d} m, x = {} to {} m, V = {} m/s, {ground_name}{field}",
                    sc.vehicle.name(),
                    args.drive.from,
                    args.drive.to,
                    sc.vehicle.speed_m_s(),
                ),
                None => format!(
                    "{}, steady state at ρ = {} m, V = {} m/s, {ground_name}{field} (a whole number of track periods)",
                    sc.vehicle.name(),
                    args.range,
                    sc.vehicle.speed_m_s(),
                ),
            };
            let inputs = serde_json::json!({
                "vehicle": vsrc.origin,
                "ground": gsrc.origin,
                "range_m": args.offset.is_none().then_some(args.range),
                "speed_m_s": sc.vehicle.speed_m_s(),
                "loss_factor_override": args.overrides.loss_factor,
                "rayleigh_speed": format!("{:?}", args.rayleigh).to_lowercase(),
                "green_function": match args.green {
                    super::args::GreenArg::Rayleigh => "Eq 11 (Rayleigh wave)",
                    super::args::GreenArg::Full => "full wave field",
                },
                "signal": match args.offset {
                    Some(_) => "pass-by (signal::pass_by: each axle at its instantaneous distance, Doppler shifts included)",
                    None => "steady state (signal::stationary, no input window)",
                },
                "pass_by": args.offset.map(|d| serde_json::json!({"offset_m": d, "from_m": args.drive.from, "to_m": args.drive.to})),
                "duration_s_asked": args.offset.is_none().then_some(args.duration),
                "sample_rate_hz_asked": args.sample_rate,
                "duration_s": r.samples.len() as f64 / r.sample_rate_hz,
                "sample_rate_hz": r.sample_rate_hz,
                "whole_track_periods": "duration and sample rate moved to the nearest whole number of track periods and of samples",
            });
            (r, title, Some(sc), inputs)
        }
        (None, None) => {
            return Err(Error::Usage(
                "give a RECORD file or --vehicle (a model case)".into(),
            ))
        }
    };
    let l = Levels::of(&record, &bands)?;
    let assessment = criterion.map(|c| (c, c.assess(&l)));
    let distance = match (&criterion, &model) {
        (Some(c), Some(sc)) => Some(criterion_distance(
            c,
            args.offset.unwrap_or(args.range),
            distance_tol(args),
            |rho| Levels::of(&model_record(sc, rho, args)?, &bands),
        )?),
        _ => None,
    };
    let csv = bands_csv(&l);
    let mut files = Vec::new();
    if let (Some(Destination::File(p)), Some(side_path)) = (&csv_dest, &csv_sidecar) {
        files.push((p.clone(), csv.clone()));
        files.push((
            side_path.clone(),
            sidecar_json(
                &l,
                &source,
                inputs,
                assessment,
                distance,
                distance_tol(args),
            ),
        ));
    }
    atomic::write_all(&files)?;
    let mut text = format!(
        "seisig levels: {source}\n  {} samples at {:.4} Hz ({:.4} s)\n  PPV     {:.4e} m/s ({:.4} mm/s), dominant frequency {:.2} Hz\n  RMS     {:.4e} m/s (loudest 1 s: {:.4e} m/s, {} VdB)\n  L_v     {} dB re 1e-9 m/s\n  L_v     {} VdB re 1 µin/s\n  KB_Fmax {:.4e} m/s ({:.4} mm/s; DIN 4150-2, f0 = 5.6 Hz, τ = 0.125 s)\n",
        record.samples.len(),
        record.sample_rate_hz,
        record.samples.len() as f64 / record.sample_rate_hz,
        l.ppv_m_s,
        1e3 * l.ppv_m_s,
        l.dominant_hz,
        l.v_rms_m_s,
        l.max_rms_1s_m_s,
        db(l.max_vdb()).trim(),
        db(l.level_db()).trim(),
        db(l.vdb()).trim(),
        l.kb_f_max_m_s,
        1e3 * l.kb_f_max_m_s,
    );
    text.push_str("  one-third-octave bands (IEC 61260-1, base 10):\n   nominal Hz   v_rms m/s   L_v dB      VdB\n");
    for b in &l.bands {
        if !b.resolved {
            text.push_str(&format!(
                "   {:>10}           -        -        -  (nothing above rounding)\n",
                b.band.nominal_hz
            ));
            continue;
        }
        text.push_str(&format!(
            "   {:>10} {:>11.4e}  {}  {}{}\n",
            b.band.nominal_hz,
            b.v_rms_m_s,
            db(b.level_db()),
            db(b.vdb()),
            if b.complete {
                ""
            } else {
                "  (band beyond Nyquist)"
            }
        ));
    }
    if let Some((c, a)) = assessment {
        let shown = |x: f64| {
            if a.unit == "m/s" {
                format!("{:.4} mm/s", 1e3 * x)
            } else {
                format!("{x:.2} VdB")
            }
        };
        text.push_str(&format!(
            "  criterion {}: {} {} limit {} ({})\n",
            c.name(),
            shown(a.value),
            if a.pass { "<=" } else { ">" },
            shown(a.limit),
            if a.pass { "PASS" } else { "FAIL" }
        ));
        text.push_str(&format!("    source: {}\n", c.source()));
        if let Some(d) = &distance {
            text.push_str(&format!(
                "    distance: {} (root of the model's levels in {}, relative tolerance {:e})\n",
                distance_text(d),
                if args.offset.is_some() {
                    "the path's offset"
                } else {
                    "ρ"
                },
                distance_tol(args)
            ));
        }
    }
    if !files.is_empty() {
        text.push_str(&format!("  wrote {}\n", super::paths(&files)));
    }
    let to_stdout = csv_dest == Some(Destination::Stdout);
    super::finish(&text, to_stdout.then_some(csv.as_slice()))
}

fn sidecar_json(
    l: &Levels,
    source: &str,
    inputs: serde_json::Value,
    assessment: Option<(Criterion, levels::Assessment)>,
    distance: Option<Distance>,
    tol: f64,
) -> Vec<u8> {
    let side = serde_json::json!({
        "source": source,
        "inputs": inputs,
        "quantity": "vertical ground velocity, m/s",
        "bands": "one-third-octave, base 10 (IEC 61260-1): f_m = 1000·10^(x/10) Hz, edges f_m·10^(±1/20), x = -30..-6 (nominal 1-250 Hz)",
        "band_rms_method": "periodogram of the whole record (rectangular window), bins with lower <= f < upper summed (Parseval): ideal band filters",
        "l_v_reference_m_s": levels::V_REF_M_S,
        "vdb_reference_m_s": levels::VDB_REF_M_S,
        "kb_weighting": {"standard": "DIN 45669-1 / DIN 4150-2", "corner_hz": levels::KB_CORNER_HZ, "time_constant_s": levels::KB_TIME_CONSTANT_S,
                         "method": "first-order high pass on the record's DFT; exponential running RMS (tau 0.125 s) over the record taken as periodic: two passes, the second kept"},
        "ppv_m_s": l.ppv_m_s,
        "v_rms_m_s": l.v_rms_m_s,
        "max_rms_1s_m_s": l.max_rms_1s_m_s,
        "max_vdb_1s_re_1_uin_s": l.max_vdb(),
        "fta_compares": "VdB of the loudest 1 s (sliding rectangular RMS, FTA 2006 ch. 7)",
        "l_v_db_re_1e-9_m_s": l.level_db(),
        "vdb_re_1_uin_s": l.vdb(),
        "kb_f_max_m_s": l.kb_f_max_m_s,
        "dominant_hz": l.dominant_hz,
        "criterion": assessment.map(|(c, a)| serde_json::json!({
            "name": c.name(), "source": c.source(), "value": a.value, "limit": a.limit, "unit": a.unit, "pass": a.pass,
        })),
        "criterion_distance": distance.map(|d| match d {
            Distance::Beyond(r) => serde_json::json!({"met_beyond_m": r, "relative_tolerance": tol}),
            Distance::MetFrom(r) => serde_json::json!({"met_from_m": r}),
            Distance::NotWithin(r) => serde_json::json!({"not_met_within_m": r}),
        }),
    });
    let mut text = serde_json::to_string_pretty(&side).expect("a sidecar is plain JSON");
    text.push('\n');
    text.into_bytes()
}
