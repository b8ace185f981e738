//! `seisig signal` (time signals: stationary or pass-by) and
//! `seisig analyse` (Welch PSD of a recorded or computed signal).

use std::path::{Path, PathBuf};

use clap::Args;

use super::args::{scenario_unchecked, ModelArgs, Overrides, TransformArg};
use super::files::input_paths;
use super::Outcome;
use seisig::model::check::{require, Bound};
use seisig::model::GreenFunction;
use seisig::output::atomic;
use seisig::output::guard::{self, Output};
use seisig::output::heatmap::{self, HeatMap};
use seisig::output::plot::{self, Curve, Figure, Panel, YScale, SIZE};
use seisig::output::record::{record_csv, record_wav, sidecar, WavSidecar};
use seisig::output::sac;
use seisig::signal::{self, Geophone, PassBy, Record, Unit};
use seisig::{Error, Result};

/// Options of `seisig signal`.
#[derive(Debug, Args)]
#[command(after_help = "Examples:
  seisig signal --vehicle leopard1 --range 11.8 --duration 10 --csv v.csv --png v.png
  seisig signal --vehicle leopard1 --offset 20 --from -100 --to 100 --sac pass.sac --spectrogram pass-spec.png
  seisig signal --vehicle fuchs --offset 10 --geophone 10,0.7,28.8 --noise 1e-12 --seed 7 --wav pass.wav")]
pub struct SignalArgs {
    /// Built-in vehicle or path to a vehicle TOML file.
    #[arg(long, value_name = "NAME|PATH")]
    pub vehicle: String,
    /// Stationary mode: source-to-sensor distance ρ, m.
    #[arg(
        long,
        value_name = "M",
        default_value_t = 11.8,
        allow_negative_numbers = true,
        conflicts_with = "offset"
    )]
    pub range: f64,
    /// Stationary mode: record length, s.
    #[arg(
        long,
        value_name = "S",
        default_value_t = 10.0,
        allow_negative_numbers = true,
        conflicts_with = "offset"
    )]
    pub duration: f64,
    /// Stationary mode: the input runs over a centred window of this length, s [default: the whole record].
    #[arg(
        long = "input-window",
        value_name = "S",
        allow_negative_numbers = true,
        conflicts_with = "offset"
    )]
    pub input_window: Option<f64>,
    /// Pass-by mode (chosen by giving it): closest distance of the path to the sensor, m.
    #[arg(long, value_name = "M", allow_negative_numbers = true)]
    pub offset: Option<f64>,
    /// Pass-by: --from and --to.
    #[command(flatten)]
    pub drive: super::args::DriveArgs,
    /// --speed and --loss-factor.
    #[command(flatten)]
    pub overrides: super::args::OverrideArgs,
    /// Built-in ground or path to a ground TOML file.
    #[arg(long, value_name = "NAME|PATH", default_value = "sand")]
    pub ground: String,
    /// Sample rate of the signal, Hz.
    #[arg(
        long,
        value_name = "HZ",
        default_value_t = 2000.0,
        allow_negative_numbers = true
    )]
    pub sample_rate: f64,
    /// Rayleigh wave speed.
    #[arg(long, value_enum, default_value_t = super::args::RayleighArg::Exact)]
    pub rayleigh: super::args::RayleighArg,
    /// Green's function: Eq 11 or the full wave field (a pass-by with the
    /// full field: each wave with its own Doppler shift; on layered ground
    /// the modal far field, each mode with its own).
    #[arg(long, value_enum, default_value_t = super::args::GreenArg::Rayleigh)]
    pub green: super::args::GreenArg,
    /// Geophone F0,DAMPING,SENSITIVITY (Hz, ratio, V per m/s): output in volts.
    #[arg(long, value_name = "F0,D,S")]
    pub geophone: Option<String>,
    /// Additive white noise, one-sided PSD in (output unit)²/Hz.
    #[arg(long, value_name = "PSD", allow_negative_numbers = true)]
    pub noise: Option<f64>,
    /// Seed of the noise.
    #[arg(long, value_name = "N", default_value_t = 0)]
    pub seed: u64,
    /// Digitiser after the geophone BITS,FULL_SCALE_V[,NOISE_COUNTS_RMS]: the record is rounded
    /// to its codes (volts = code x LSB) and clipped at ±FULL_SCALE_V, after the converter's own
    /// noise (seeded by --seed + 1) is added.
    #[arg(long, value_name = "BITS,FS[,C]", requires = "geophone")]
    pub digitiser: Option<String>,
    /// Write `time_s,velocity_m_s` (or `time_s,voltage_v`) CSV (`-` for stdout).
    #[arg(long, value_name = "PATH")]
    pub csv: Option<String>,
    /// Write a 32-bit float WAV, scaled to a peak of 1; the scale factor goes to PATH.json.
    #[arg(long, value_name = "PATH")]
    pub wav: Option<PathBuf>,
    /// Write a SAC file (ObsPy: obspy.read(PATH)).
    #[arg(long, value_name = "PATH")]
    pub sac: Option<PathBuf>,
    /// Write a PNG of the waveform.
    #[arg(long, value_name = "PATH")]
    pub png: Option<PathBuf>,
    /// Write a spectrogram PNG (time against frequency, dB colour).
    #[arg(long, value_name = "PATH")]
    pub spectrogram: Option<PathBuf>,
    /// Terrain roughness options (stationary records; --seed draws the realisation).
    #[command(flatten)]
    pub roughness: super::args::RoughnessArgs,
    /// Body over the wheel stations [default: the vehicle file's [body] table, else still].
    #[arg(long, value_enum)]
    pub body: Option<super::args::BodyArg>,
}

fn model_args(args: &SignalArgs) -> ModelArgs {
    ModelArgs {
        body: args.body,
        ..super::args::signal_model_args(&args.ground, args.rayleigh, args.green)
    }
}

/// Compute the record `signal` describes.
pub fn record(args: &SignalArgs) -> Result<(Record, String, String, f64, [String; 2])> {
    let o = Overrides {
        range_m: args.range,
        speed_m_s: args.overrides.speed,
        loss_factor: args.overrides.loss_factor,
        transform: TransformArg::Exact.into(),
        geometry: None,
    };
    // The spectrum grid of `signal` is internal: only what the user gave is
    // checked here, under the user's flags (the record's own checks name
    // --duration, --sample-rate, --input-window, --from and --to).
    let (mut sc, vsrc, gsrc, ground_name) =
        scenario_unchecked(&args.vehicle, o, &model_args(args))?;
    let roughness = super::args::roughness(&args.roughness, &args.ground, &mut sc)?;

    if args.offset.is_none() {
        require("--range", args.range, Bound::Positive)
            .map_err(|e| e.with_origin("command line"))?;
    }
    if args.offset.is_none() && args.input_window.is_none() {
        // The steady state computes the field at every track line below
        // f_s/2: on layered ground that is a layered wave field to guard
        // like any other (an --input-window record is guarded by its grid).
        let f_tr = sc.vehicle.track_hz();
        let lines = (0.5 * args.sample_rate / f_tr).floor();
        if lines.is_finite() && (1.0..=1e7).contains(&lines) {
            let layered = sc.layered();
            let seconds = if sc.site.is_layered() && sc.green == GreenFunction::Full {
                layered.seconds_for(layered.kernel_evaluations(
                    lines * f_tr,
                    lines as usize + 1,
                    sc.range_m,
                ))
            } else {
                0.0
            };
            let what = format!(
                "the layered wave field at {lines} track lines up to {:.1} Hz (--sample-rate / 2) at {} m",
                lines * f_tr,
                args.range
            );
            let remedy = "lower --sample-rate or --range";
            if let Some(note) = seisig::model::layered::guard_seconds(&what, seconds, remedy)? {
                eprintln!("seisig: note: {note}");
            }
        }
    }
    let wav_sidecar = args.wav.as_deref().map(sidecar);
    let outputs: Vec<Output> = [
        (
            "--csv",
            args.csv.as_deref().filter(|c| *c != "-").map(Path::new),
        ),
        ("--wav", args.wav.as_deref()),
        ("--wav sidecar", wav_sidecar.as_deref()),
        ("--sac", args.sac.as_deref()),
        ("--png", args.png.as_deref()),
        ("--spectrogram", args.spectrogram.as_deref()),
    ]
    .into_iter()
    .filter_map(|(flag, p)| p.map(|p| Output::new(flag, p)))
    .collect();
    guard::check(&input_paths(&[&vsrc, &gsrc]), &outputs)?;
    let geophone = args.geophone.as_deref().map(Geophone::parse).transpose()?;
    let (mut r, what) = match args.offset {
        Some(offset) => {
            let pass = PassBy::new(offset, args.drive.from, args.drive.to)?;
            let r = signal::pass_by_over(
                &sc,
                &pass,
                args.sample_rate,
                roughness.as_ref().map(|r| (r, args.seed)),
            )
            .map_err(|e| pass_by_error(e, args, &vsrc, roughness.is_some()))?;
            (
                match &geophone {
                    Some(g) => g.apply(&r),
                    None => r,
                },
                format!(
                    "pass-by at {offset} m, x = {} to {} m",
                    args.drive.from, args.drive.to
                ),
            )
        }
        None => (
            signal::stationary(
                &sc,
                args.duration,
                args.sample_rate,
                args.input_window,
                geophone.as_ref(),
            )?,
            format!("stationary at ρ = {} m", args.range),
        ),
    };
    let mut rough_text = String::new();
    if let (Some(rough), None) = (&roughness, args.offset) {
        let response = geophone.as_ref().map(|g| move |w: f64| g.response(w));
        let response = response
            .as_ref()
            .map(|f| f as &dyn Fn(f64) -> num_complex::Complex64);
        let part = rough
            .record(&sc, r.samples.len(), r.sample_rate_hz, args.seed, response)
            .map_err(|e| e.with_origin("--roughness"))?;
        let ms = part.iter().map(|x| x * x).sum::<f64>() / part.len().max(1) as f64;
        let det = r.mean_square();
        r.samples.iter_mut().zip(&part).for_each(|(x, y)| *x += y);
        rough_text = format!(
            "  terrain roughness: {}, {}seed {}: rms {:.4e} {u} (the track lines alone: {:.4e} {u})\n",
            rough.describe(),
            match sc.vehicle.contact_length_m() {
                Some(l) => format!("contact length {l} m, "),
                None => String::new(),
            },
            args.seed,
            ms.sqrt(),
            det.sqrt(),
            u = r.unit.symbol()
        );
    }
    if let (true, Some(offset)) = (
        sc.site.is_layered() && sc.green == GreenFunction::Full,
        args.offset,
    ) {
        let pass = PassBy::new(offset, args.drive.from, args.drive.to)?;
        let d = signal::modal_pass_by::closest_approach_difference(&sc, &pass, args.sample_rate);
        rough_text.push_str(&format!(
            "  layered ground: the pass-by is the modal far field (normal Rayleigh modes, each with its own Doppler \
             shift); at the closest distance, {offset} m, it differs from the full layered wave field by {:.1}% rms \
             over the track lines ({})\n",
            100.0 * d,
            if d < 0.05 {
                "the modes dominate there"
            } else {
                "the body waves and leaky modes it leaves out matter there: see docs/layered-pass-by.md"
            }
        ));
    }
    if let (Some(rough), Some(_)) = (&roughness, args.offset) {
        rough_text = format!(
            "  terrain roughness: {}, seed {}: a profile fixed in space under every wheel, laid from --from\n",
            rough.describe(),
            args.seed
        );
    }
    if let Some(e) = sc.vehicle.engine() {
        // The tones kept: below f_s/2 (a pass-by's highest, approaching).
        let top = match args.offset {
            None => 1.0,
            Some(_) => 1.0 / (1.0 - sc.vehicle.speed_m_s() / e.atmosphere().speed_of_sound_m_s()),
        };
        let kept = (1..=e.levels_db().len())
            .filter(|&m| m as f64 * e.fundamental_hz() * top < 0.5 * args.sample_rate)
            .count();
        rough_text.push_str(&format!(
            "  engine through the air: {}; {}\n",
            e.describe(),
            match (kept, args.offset) {
                (0, _) => format!(
                    "none of its tones lies below f_s/2 = {} Hz: the record has none",
                    0.5 * args.sample_rate
                ),
                (_, None) => format!(
                    "its {kept} tone(s) at ρ = {} m below f_s/2 are in the record, stationary",
                    args.range
                ),
                (_, Some(_)) => format!(
                    "its {kept} tone(s) below f_s/2 are in the record, delayed by r(t)/c_air \
                     (Doppler-shifted), from the middle of the axles"
                ),
            }
        ));
    }
    if let Some(level) = args.noise {
        signal::add_noise(&mut r, level, args.seed)?;
    }
    if let Some(i) = r.samples.iter().position(|x| !x.is_finite()) {
        return Err(Error::Usage(format!(
            "the signal is not finite at sample {i}: check the inputs' magnitudes"
        )));
    }
    let field = match sc.green {
        seisig::model::pipeline::GreenFunction::Rayleigh => "",
        GreenFunction::Full if sc.site.is_layered() && args.offset.is_some() => ", modal far field",
        seisig::model::pipeline::GreenFunction::Full => ", full wave field",
    };
    let rough_title = roughness
        .as_ref()
        .map(|r| format!(" over {} roughness (seed {})", r.label(), args.seed))
        .unwrap_or_default();
    let title = format!(
        "{}, {what}, V = {} m/s, {}{field}",
        sc.vehicle.name(),
        sc.vehicle.speed_m_s(),
        ground_name
    );
    Ok((
        r,
        title,
        sc.vehicle.name().to_string(),
        sc.vehicle.track_hz(),
        [rough_text, rough_title],
    ))
}

fn waveform_figure(r: &Record, title: &str, rough_title: &str) -> Figure {
    let t: Vec<f64> = r.times().collect();
    let (t0, t1) = (
        t.first().copied().unwrap_or(0.0),
        t.last().copied().unwrap_or(1.0),
    );
    let q = match r.unit {
        Unit::VelocityMS => "Vertical ground velocity v_z",
        Unit::VoltageV => "Geophone output",
    };
    // A plotted line needs no more points than pixels: keep each column's min and max.
    let (x, y) = decimate(&t, &r.samples, 4000);
    Figure {
        title: format!("Ground vibration signal{rough_title}"),
        subtitle: title.into(),
        x_label: "Time t (s)".into(),
        x_range: (t0, t1),
        log_x: false,
        panels: vec![Panel::new(
            q,
            r.unit.symbol(),
            YScale::Signed,
            vec![Curve::line(x, y)],
        )],
        size: SIZE,
    }
}

/// Min-max decimation to at most 2 × `cols` points (keeps the envelope).
fn decimate(t: &[f64], y: &[f64], cols: usize) -> (Vec<f64>, Vec<f64>) {
    if y.len() <= 2 * cols {
        return (t.to_vec(), y.to_vec());
    }
    let mut xs = Vec::with_capacity(2 * cols);
    let mut ys = Vec::with_capacity(2 * cols);
    for c in 0..cols {
        let (a, b) = (c * y.len() / cols, (c + 1) * y.len() / cols);
        let seg = &y[a..b];
        let (lo, hi) = seg
            .iter()
            .fold((f64::INFINITY, f64::NEG_INFINITY), |(l, h), &v| {
                (l.min(v), h.max(v))
            });
        xs.extend_from_slice(&[t[a], t[b - 1]]);
        ys.extend_from_slice(&[lo, hi]);
    }
    (xs, ys)
}

/// The spectrogram heat map of a record (segments of 0.5 s, 87.5% overlap).
/// The spectrogram's frequency range: 0-250 Hz, widened to twice the track
/// line (a fast vehicle or a fine tread), never past Nyquist.
pub(super) fn spectrogram_fmax(r: &Record, track_hz: f64) -> f64 {
    (250.0f64).max(2.2 * track_hz).min(0.5 * r.sample_rate_hz)
}

pub(super) fn spectrogram_map(r: &Record, title: &str, fmax: f64, rough_title: &str) -> HeatMap {
    let seg = ((0.5 * r.sample_rate_hz) as usize)
        .max(16)
        .min(r.samples.len());
    let (times, freqs, levels) = signal::spectrogram(r, seg, (seg / 8).max(1));
    let keep = freqs.iter().take_while(|&&f| f <= fmax).count().max(2);
    let cols = freqs.len();
    // Heat maps put their first axis across: here time across, frequency up.
    let mut level_db = Vec::with_capacity(keep * times.len());
    for k in 0..keep {
        for i in 0..times.len() {
            level_db.push(levels[i * cols + k]);
        }
    }
    HeatMap {
        title: format!("Spectrogram of the pass-by{rough_title}"),
        subtitle: title.into(),
        frequency_hz: times.clone(),
        speeds: freqs[..keep].to_vec(),
        level_db,
        level_label: format!("PSD (dB re 1 {}/Hz)", r.unit.squared()),
        overlays: vec![],
        size: SIZE,
        x_label: "Time t (s)".into(),
        y_label: "Frequency f (Hz)".into(),
        scale: seisig::output::heatmap::Scale::Decibels,
        log_y: false,
    }
}

/// Run `seisig signal`.
pub fn run(args: &SignalArgs) -> Result<Outcome> {
    if args.noise.is_none() && args.digitiser.is_none() && args.seed != 0 {
        let rough = match args.roughness.roughness.as_deref() {
            Some(r) => r != "none",
            None => seisig::config::load_ground(&args.ground)?
                .0
                .roughness
                .is_some(),
        };
        if !rough {
            return Err(Error::Usage(
                "--seed seeds the noise: give --noise (or --digitiser with its converter noise, or --roughness)"
                    .into(),
            ));
        }
    }
    let digitiser = args
        .digitiser
        .as_deref()
        .map(seisig::signal::Digitiser::parse)
        .transpose()?;
    let (mut r, title, vehicle, track_hz, [rough_text, rough_title]) = record(args)?;
    let mut clipped = None;
    if let Some(d) = digitiser {
        let converter = d.noise_counts * d.lsb_v();
        if converter > 0.0 {
            // White noise of variance (q c)²: one-sided PSD 2 (q c)²/f_s.
            let level = 2.0 * converter * converter / r.sample_rate_hz;
            signal::add_noise(&mut r, level, args.seed.wrapping_add(1))?;
        }
        let (q, n) = d.quantise(&r);
        r = q;
        clipped = Some((d, n));
    }
    let mut files: Vec<(PathBuf, Vec<u8>)> = Vec::new();
    let mut stdout_csv = None;
    if let Some(c) = &args.csv {
        if c == "-" {
            stdout_csv = Some(record_csv(&r));
        } else {
            files.push((c.into(), record_csv(&r)));
        }
    }
    let mut scale = None;
    if let Some(p) = &args.wav {
        let (bytes, s) = record_wav(&r)?;
        scale = Some(s);
        files.push((p.clone(), bytes));
        let name = p.file_name().map(|n| n.to_string_lossy().into_owned());
        files.push((sidecar(p), WavSidecar::of(&r, name, s).to_bytes()));
    }
    if let Some(p) = &args.sac {
        let t = sac::Trace {
            delta_s: 1.0 / r.sample_rate_hz,
            begin_s: r.start_s,
            samples: &r.samples,
            station: "SEISIG",
            event: &vehicle,
            component: &sac::channel(r.sample_rate_hz, r.unit == Unit::VoltageV),
            velocity: r.unit == Unit::VelocityMS,
            network: "XX",
            // Stationary: the range; pass-by: the path's closest distance.
            distance_m: Some(args.offset.unwrap_or(args.range)),
        };
        files.push((p.clone(), sac::to_bytes(&t)?));
    }
    if let Some(p) = &args.png {
        files.push((
            p.clone(),
            plot::render_for(p, &waveform_figure(&r, &title, &rough_title))?,
        ));
    }
    if let Some(p) = &args.spectrogram {
        files.push((
            p.clone(),
            heatmap::render_png(&spectrogram_map(
                &r,
                &title,
                spectrogram_fmax(&r, track_hz),
                &rough_title,
            ))?,
        ));
    }
    atomic::write_all(&files)?;
    let rms = r.mean_square().sqrt();
    let mut text = format!(
        "seisig signal: {title}{rough_title}\n  {} samples at {} Hz ({:.3} s from t = {:.3} s), rms {rms:.4e} {}\n",
        r.samples.len(),
        r.sample_rate_hz,
        r.samples.len() as f64 / r.sample_rate_hz,
        r.start_s,
        r.unit.symbol()
    );
    text.push_str(&rough_text);
    if let Some(note) =
        seisig::output::summary::field_note("the signal", r.unit.symbol(), &r.samples)
    {
        text.push_str(&format!("  note: {note}\n"));
    }
    if let Some((d, n)) = clipped {
        text.push_str(&format!(
            "  digitiser: {} bits, ±{} V, LSB {:.3e} V: {n} sample(s) clipped ({:.3}%){}\n",
            d.bits,
            seisig::model::check::fmt_value(d.full_scale_v),
            d.lsb_v(),
            100.0 * n as f64 / r.samples.len().max(1) as f64,
            if n > 0 {
                ": the vehicle saturates the sensor"
            } else {
                ""
            }
        ));
    }
    if let Some(s) = scale {
        text.push_str(&format!(
            "  WAV scale factor: {s:.6e} {} per unit sample\n",
            r.unit.symbol()
        ));
    }
    if !files.is_empty() {
        text.push_str(&format!("  wrote {}\n", super::paths(&files)));
    } else if stdout_csv.is_none() {
        text.push_str("  nothing written: give --csv, --wav, --sac, --png or --spectrogram\n");
    }
    super::finish(&text, stdout_csv.as_deref())
}

/// A pass-by's error under the name the user gave it: the speed under
/// --speed (or the vehicle file's key), the rate under --sample-rate, the
/// rest under --roughness when a roughness was given.
fn pass_by_error(
    e: Error,
    args: &SignalArgs,
    vehicle: &seisig::config::Source,
    rough: bool,
) -> Error {
    let key = match &e {
        Error::Invalid { key, .. } => key.as_str(),
        _ => "",
    };
    match key {
        "sample_rate_hz" => e.with_origin("command line").renamed("--sample-rate"),
        "speed_m_s" if args.overrides.speed.is_some() => {
            e.with_origin("command line").renamed("--speed")
        }
        "speed_m_s" => e.with_origin(&vehicle.origin),
        _ if rough => e.with_origin("--roughness"),
        _ => e,
    }
}
