//! `seisig signal` (time signals: stationary or pass-by) and
//! `seisig analyse` (Welch PSD of a recorded or computed signal).

use std::path::{Path, PathBuf};

use clap::{Args, ValueEnum};

use super::spectrum::{
    csv_png_outputs, input_paths, scenario_unchecked, ModelArgs, Overrides, TransformArg,
};
use super::Outcome;
use crate::config::{read_bounded, MAX_RECORD_BYTES, MAX_TEXT_BYTES};
use crate::model::check::{require, Bound};
use crate::output::atomic;
use crate::output::atomic::Destination;
use crate::output::guard::{self, Output};
use crate::output::heatmap::{self, HeatMap};
use crate::output::plot::{self, Curve, Figure, Panel, YScale, SIZE};
use crate::output::sac;
use crate::signal::{self, Geophone, PassBy, Psd, Record, Taper, Unit};
use crate::{Error, Result};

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
    /// Pass-by: start of the drive along the path, m (0 = closest approach).
    #[arg(long, value_name = "X", default_value_t = -100.0, allow_negative_numbers = true, requires = "offset")]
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
    /// --speed and --loss-factor.
    #[command(flatten)]
    pub overrides: super::spectrum::OverrideArgs,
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
    #[arg(long, value_enum, default_value_t = super::spectrum::RayleighArg::Exact)]
    pub rayleigh: super::spectrum::RayleighArg,
    /// Green's function: Eq 11 or the full wave field (a pass-by with the
    /// full field: homogeneous ground only, each wave with its own Doppler shift).
    #[arg(long, value_enum, default_value_t = super::spectrum::GreenArg::Rayleigh)]
    pub green: super::spectrum::GreenArg,
    /// Geophone F0,DAMPING,SENSITIVITY (Hz, ratio, V per m/s): output in volts.
    #[arg(long, value_name = "F0,D,S")]
    pub geophone: Option<String>,
    /// Additive white noise, one-sided PSD in (output unit)²/Hz.
    #[arg(long, value_name = "PSD", allow_negative_numbers = true)]
    pub noise: Option<f64>,
    /// Seed of the noise.
    #[arg(long, value_name = "N", default_value_t = 0, requires = "noise")]
    pub seed: u64,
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
}

fn model_args(args: &SignalArgs) -> ModelArgs {
    ModelArgs {
        ground: args.ground.clone(),
        // Long enough to hold a pulse at any speed: the signal's own
        // record, not this window, sets what is computed.
        window: 3600.0,
        df: 0.1,
        fmax: 200.0,
        sample_rate: None,
        rayleigh: args.rayleigh,
        green: args.green,
    }
}

/// Compute the record `signal` describes.
pub fn record(args: &SignalArgs) -> Result<(Record, String, String, f64)> {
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
    let (sc, vsrc, gsrc, ground_name) = scenario_unchecked(&args.vehicle, o, &model_args(args))?;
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
            let mut at_lines = sc.clone();
            at_lines.grid = crate::model::Grid {
                window_s: sc.grid.window_s,
                df_hz: f_tr,
                fmax_hz: lines * f_tr,
                sample_rate_hz: None,
            };
            let what = format!(
                "the layered wave field at {lines} track lines up to {:.1} Hz (--sample-rate / 2) at {} m",
                lines * f_tr,
                args.range
            );
            let remedy = "lower --sample-rate or --range";
            if let Some(note) =
                crate::model::layered::guard_seconds(&what, at_lines.wave_field_seconds(), remedy)?
            {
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
            let pass = PassBy::new(offset, args.from, args.to)?;
            let r = signal::pass_by(&sc, &pass, args.sample_rate)?;
            (
                match &geophone {
                    Some(g) => g.apply(&r),
                    None => r,
                },
                format!("pass-by at {offset} m, x = {} to {} m", args.from, args.to),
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
    if let Some(level) = args.noise {
        signal::add_noise(&mut r, level, args.seed)?;
    }
    if let Some(i) = r.samples.iter().position(|x| !x.is_finite()) {
        return Err(Error::Usage(format!(
            "the signal is not finite at sample {i}: check the inputs' magnitudes"
        )));
    }
    let field = match sc.green {
        crate::model::pipeline::GreenFunction::Rayleigh => "",
        crate::model::pipeline::GreenFunction::Full => ", full wave field",
    };
    let title = format!(
        "{}, {what}, V = {} m/s, {}{field}",
        sc.vehicle.name, sc.vehicle.speed_m_s, ground_name
    );
    Ok((r, title, sc.vehicle.name.clone(), sc.vehicle.track_hz()))
}

/// CSV of a record.
pub fn record_csv(r: &Record) -> Vec<u8> {
    let mut out = format!("time_s,{}\n", r.unit.column()).into_bytes();
    let mut b = ryu::Buffer::new();
    for (t, x) in r.times().zip(&r.samples) {
        out.extend_from_slice(b.format(t).as_bytes());
        out.push(b',');
        out.extend_from_slice(b.format(*x).as_bytes());
        out.push(b'\n');
    }
    out
}

/// WAV bytes (mono, 32-bit float, samples / scale) and the scale.
pub fn record_wav(r: &Record) -> Result<(Vec<u8>, f64)> {
    let peak = r.samples.iter().fold(0.0f64, |m, x| m.max(x.abs()));
    let scale = if peak > 0.0 { peak } else { 1.0 };
    let rate = r.sample_rate_hz.round();
    if !(1.0..=u32::MAX as f64).contains(&rate) || (rate - r.sample_rate_hz).abs() > 1e-9 * rate {
        return Err(Error::Usage(format!(
            "WAV needs a whole-number sample rate; --sample-rate is {}",
            r.sample_rate_hz
        )));
    }
    let spec = hound::WavSpec {
        channels: 1,
        sample_rate: rate as u32,
        bits_per_sample: 32,
        sample_format: hound::SampleFormat::Float,
    };
    let mut cursor = std::io::Cursor::new(Vec::new());
    let werr = |e: hound::Error| Error::Write {
        path: "<wav>".into(),
        message: e.to_string(),
    };
    {
        let mut w = hound::WavWriter::new(&mut cursor, spec).map_err(werr)?;
        for (j, x) in r.samples.iter().enumerate() {
            // In [-1, 1] by the scaling; whatever is below f32's range
            // next to the peak is flushed, as the format's rounding does.
            let v = x / scale;
            let v = sac::flushed_f32(v)
                .ok_or_else(|| sac::not_f32(&format!("WAV sample {j} / scale"), v))?;
            w.write_sample(v).map_err(werr)?;
        }
        w.finalize().map_err(werr)?;
    }
    Ok((cursor.into_inner(), scale))
}

fn waveform_figure(r: &Record, title: &str) -> Figure {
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
        title: "Ground vibration signal".into(),
        subtitle: title.into(),
        x_label: "Time t (s)".into(),
        x_range: (t0, t1),
        log_x: false,
        panels: vec![Panel {
            y_label: q.into(),
            y_unit: r.unit.symbol().into(),
            y_scale: YScale::Signed,
            curves: vec![Curve {
                label: None,
                x,
                y,
                dashed: false,
                colour: None,
                points: false,
            }],
            annotations: vec![],
            markers: vec![],
        }],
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
fn spectrogram_fmax(r: &Record, track_hz: f64) -> f64 {
    (250.0f64).max(2.2 * track_hz).min(0.5 * r.sample_rate_hz)
}

fn spectrogram_map(r: &Record, title: &str, fmax: f64) -> HeatMap {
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
        title: "Spectrogram of the pass-by".into(),
        subtitle: title.into(),
        frequency_hz: times.clone(),
        speeds: freqs[..keep].to_vec(),
        level_db,
        level_label: format!("PSD (dB re 1 {}/Hz)", r.unit.squared()),
        overlays: vec![],
        size: SIZE,
        x_label: "Time t (s)".into(),
        y_label: "Frequency f (Hz)".into(),
    }
}

/// Run `seisig signal`.
pub fn run(args: &SignalArgs) -> Result<Outcome> {
    let (r, title, vehicle, track_hz) = record(args)?;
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
        let side = serde_json::json!({
            "file": p.file_name().map(|n| n.to_string_lossy().into_owned()),
            "scale_factor": s,
            "meaning": format!("physical value = sample x scale_factor, in {}", r.unit.symbol()),
            "unit": r.unit,
            "sample_rate_hz": r.sample_rate_hz,
            "start_s": r.start_s,
        });
        let mut text = serde_json::to_string_pretty(&side).expect("plain JSON");
        text.push('\n');
        files.push((sidecar(p), text.into_bytes()));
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
            plot::render_for(p, &waveform_figure(&r, &title))?,
        ));
    }
    if let Some(p) = &args.spectrogram {
        files.push((
            p.clone(),
            heatmap::render_png(&spectrogram_map(&r, &title, spectrogram_fmax(&r, track_hz)))?,
        ));
    }
    atomic::write_all(&files)?;
    let rms = r.mean_square().sqrt();
    let mut text = format!(
        "seisig signal: {title}\n  {} samples at {} Hz ({:.3} s from t = {:.3} s), rms {rms:.4e} {}\n",
        r.samples.len(),
        r.sample_rate_hz,
        r.samples.len() as f64 / r.sample_rate_hz,
        r.start_s,
        r.unit.symbol()
    );
    if let Some(note) =
        crate::output::summary::field_note("the signal", r.unit.symbol(), &r.samples)
    {
        text.push_str(&format!("  note: {note}\n"));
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

/// `PATH.json` beside `PATH`.
pub fn sidecar(p: &Path) -> PathBuf {
    let mut s = p.as_os_str().to_owned();
    s.push(".json");
    PathBuf::from(s)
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

/// The Welch PSD of a record with these options.
pub fn psd_of(r: &Record, w: &WelchArgs) -> Result<Psd> {
    let record_s = r.samples.len() as f64 / r.sample_rate_hz;
    let Some(seg_s) = w.segment else {
        // The default segment, a quarter of the record: a record too short
        // for it is the record's fault, not a --segment nobody gave.
        if !(record_s.is_finite() && record_s > 0.0 && r.samples.len() >= 16) {
            return Err(Error::Usage(format!(
                "the record has {} samples at {} Hz: at least 16 at a finite rate > 0 are needed",
                r.samples.len(),
                r.sample_rate_hz
            )));
        }
        let seg = (record_s / 4.0 * r.sample_rate_hz).round() as usize;
        return signal::welch(r, seg, w.overlap, w.taper.into(), true);
    };
    crate::model::check::require("--segment", seg_s, crate::model::check::Bound::Positive)
        .map_err(|e| e.with_origin("command line"))?;
    let seg = (seg_s * r.sample_rate_hz).round() as usize;
    signal::welch(r, seg, w.overlap, w.taper.into(), true)
}

/// PSD as CSV (up to `fmax`) and its JSON sidecar.
pub fn psd_files(
    psd: &Psd,
    r: &Record,
    w: &WelchArgs,
    fmax: f64,
    source: &str,
) -> (Vec<u8>, Vec<u8>) {
    let u = r.unit.column();
    let mut out = format!("frequency_hz,psd_{u}_squared_per_hz,psd_db_re_1_{u}_squared_per_hz\n")
        .into_bytes();
    let mut b = ryu::Buffer::new();
    for (f, p) in psd
        .frequency_hz
        .iter()
        .zip(&psd.psd)
        .take_while(|(f, _)| **f <= fmax)
    {
        out.extend_from_slice(b.format(*f).as_bytes());
        out.push(b',');
        out.extend_from_slice(b.format(*p).as_bytes());
        out.push(b',');
        // dB of an exact zero is −∞: the field is left empty (a missing
        // value to pandas and MATLAB), never a sentinel level.
        if *p > 0.0 {
            out.extend_from_slice(b.format(10.0 * p.log10()).as_bytes());
        }
        out.push(b'\n');
    }
    let side = serde_json::json!({
        "source": source,
        "estimator": "welch",
        "scaling": "one-sided power spectral density (scipy.signal.welch scaling='density'); dB = 10 log10(PSD / 1 unit^2/Hz); empty where the PSD is exactly 0",
        "unit": format!("{}/Hz", r.unit.squared()),
        "taper": Taper::from(w.taper),
        "segment_samples": psd.segment_len,
        "segment_s": psd.segment_len as f64 / r.sample_rate_hz,
        "overlap": w.overlap,
        "segments_averaged": psd.segments,
        "detrend": "mean of each segment removed",
        "sample_rate_hz": r.sample_rate_hz,
        "record_s": r.samples.len() as f64 / r.sample_rate_hz,
    });
    let mut text = serde_json::to_string_pretty(&side).expect("plain JSON");
    text.push('\n');
    (out, text.into_bytes())
}

/// The PSD plot.
pub fn psd_figure(psd: &Psd, r: &Record, fmax: f64, title: &str) -> Figure {
    let keep = psd.frequency_hz.iter().take_while(|&&f| f <= fmax).count();
    Figure {
        title: "Power spectral density (Welch)".into(),
        subtitle: title.into(),
        x_label: "Frequency f (Hz)".into(),
        x_range: (
            0.0,
            fmax.min(psd.frequency_hz.last().copied().unwrap_or(fmax)),
        ),
        log_x: false,
        panels: vec![Panel {
            y_label: "PSD".into(),
            y_unit: format!("{}/Hz", r.unit.squared()),
            y_scale: YScale::DecibelPower,
            curves: vec![Curve {
                label: None,
                x: psd.frequency_hz[..keep].to_vec(),
                y: psd.psd[..keep].to_vec(),
                dashed: false,
                colour: None,
                points: false,
            }],
            annotations: vec![],
            markers: vec![],
        }],
        size: SIZE,
    }
}

/// Options of `seisig analyse`.
#[derive(Debug, Args)]
#[command(
    after_help = "Example:\n  seisig analyse pass.wav --segment 1 --overlap 0.5 --csv psd.csv --png psd.png"
)]
pub struct AnalyseArgs {
    /// A `time_s,<value>` CSV (as `seisig signal --csv` writes) or a WAV file (its PATH.json scale factor is applied if present).
    pub file: PathBuf,
    /// Welch options.
    #[command(flatten)]
    pub welch: WelchArgs,
    /// Highest frequency written, Hz [default: Nyquist].
    #[arg(long, value_name = "HZ", allow_negative_numbers = true)]
    pub fmax: Option<f64>,
    /// Write the PSD as CSV (`-` for stdout); a JSON sidecar PATH.json states the scaling.
    #[arg(long, value_name = "PATH")]
    pub csv: Option<String>,
    /// Write a PNG of the PSD in dB.
    #[arg(long, value_name = "PATH")]
    pub png: Option<PathBuf>,
}

/// Read a record from CSV or WAV: at most [`MAX_RECORD_BYTES`] and
/// [`signal::MAX_SAMPLES`] samples, every sample (after the sidecar's
/// scale factor) finite, the sample rate finite and positive.
pub fn read_record(path: &Path) -> Result<Record> {
    let name = path.display().to_string();
    let bad = |m: String| Error::Toml {
        origin: name.clone(),
        message: m,
    };
    let too_long = || {
        bad(format!(
            "more than {} samples, the limit of a record",
            signal::MAX_SAMPLES
        ))
    };
    if path
        .extension()
        .is_some_and(|e| e.eq_ignore_ascii_case("sac"))
    {
        return Err(bad(
            "SAC records are written (signal --sac) but not read: give the CSV (signal --csv) or the WAV with its sidecar".into(),
        ));
    }
    let bytes = read_bounded(path, MAX_RECORD_BYTES, "a record")?;
    let is_wav = path
        .extension()
        .is_some_and(|e| e.eq_ignore_ascii_case("wav"));
    let record = if is_wav {
        let mut reader = hound::WavReader::new(std::io::Cursor::new(bytes))
            .map_err(|e| bad(format!("not a readable WAV file: {e}")))?;
        let spec = reader.spec();
        if reader.duration() as usize > signal::MAX_SAMPLES {
            return Err(too_long());
        }
        let samples: Vec<f64> = match spec.sample_format {
            hound::SampleFormat::Float => reader
                .samples::<f32>()
                .map(|s| s.map(f64::from))
                .collect::<std::result::Result<_, _>>(),
            hound::SampleFormat::Int => {
                // The header's bit depth sizes the full scale: 0 or more
                // than 32 (an extensible header's valid bits can say 800)
                // overflowed the shift (found by the `record` fuzz target).
                let bits = spec.bits_per_sample;
                if !(1..=32).contains(&bits) {
                    return Err(bad(format!(
                        "{bits} bits per integer sample: a WAV of integer samples must have 1 to 32"
                    )));
                }
                let full = (1u64 << (bits - 1)) as f64;
                reader
                    .samples::<i32>()
                    .map(|s| s.map(|v| v as f64 / full))
                    .collect::<std::result::Result<_, _>>()
            }
        }
        .map_err(|e| bad(format!("WAV samples: {e}")))?;
        let samples: Vec<f64> = samples
            .into_iter()
            .step_by(spec.channels.max(1) as usize)
            .collect();
        // As for a CSV record: an empty WAV is refused here, naming the
        // file, not later by the Welch estimate (as a --segment of 0 s).
        if samples.len() < 16 {
            return Err(bad(format!(
                "{} samples: at least 16 are needed",
                samples.len()
            )));
        }
        let (scale, unit, start) = wav_sidecar(&sidecar(path))?;
        Record {
            sample_rate_hz: spec.sample_rate as f64,
            start_s: start,
            samples: samples.iter().map(|x| x * scale).collect(),
            unit,
        }
    } else {
        let text = String::from_utf8(bytes).map_err(|e| {
            bad(format!(
                "not UTF-8 text (invalid byte at offset {})",
                e.utf8_error().valid_up_to()
            ))
        })?;
        let mut lines = text.lines();
        let header = lines.next().ok_or_else(|| bad("empty file".into()))?;
        let unit = if header.trim() == "time_s,voltage_v" {
            Unit::VoltageV
        } else if header.trim() == "time_s,velocity_m_s" {
            Unit::VelocityMS
        } else {
            return Err(bad(format!(
                "header {:?}: expected time_s,velocity_m_s or time_s,voltage_v",
                crate::error::clip(header)
            )));
        };
        let mut t = Vec::new();
        let mut y = Vec::new();
        for (i, l) in lines.enumerate() {
            if t.len() >= signal::MAX_SAMPLES {
                return Err(too_long());
            }
            let (a, b) = l.split_once(',').ok_or_else(|| {
                bad(format!(
                    "line {}: expected two comma-separated numbers",
                    i + 2
                ))
            })?;
            let p = |s: &str| s.trim().parse::<f64>().ok().filter(|v| v.is_finite());
            match (p(a), p(b)) {
                (Some(ta), Some(yb)) => {
                    t.push(ta);
                    y.push(yb);
                }
                _ => {
                    return Err(bad(format!(
                        "line {}: {:?} is not two finite numbers",
                        i + 2,
                        crate::error::clip(l)
                    )))
                }
            }
        }
        if t.len() < 16 {
            return Err(bad(format!("{} samples: at least 16 are needed", t.len())));
        }
        let dt = (t[t.len() - 1] - t[0]) / (t.len() - 1) as f64;
        if !(dt.is_finite() && dt > 0.0)
            || t.windows(2).any(|w| ((w[1] - w[0]) - dt).abs() > 1e-6 * dt)
        {
            return Err(bad("time_s is not evenly spaced and increasing".into()));
        }
        Record {
            sample_rate_hz: 1.0 / dt,
            start_s: t[0],
            samples: y,
            unit,
        }
    };
    if !(record.sample_rate_hz.is_finite() && record.sample_rate_hz > 0.0) {
        return Err(bad(format!(
            "sample rate {} Hz: must be finite and > 0",
            record.sample_rate_hz
        )));
    }
    if let Some(j) = record.samples.iter().position(|x| !x.is_finite()) {
        return Err(bad(format!(
            "sample {j} is {} (after any scale factor): every sample must be finite",
            record.samples[j]
        )));
    }
    if is_wav && !sidecar(path).exists() {
        eprintln!(
            "seisig: note: no sidecar {}: the WAV's samples are taken as velocity in m/s, scale factor 1",
            sidecar(path).display()
        );
    }
    Ok(record)
}

/// The scale factor, unit and start time of a WAV's `PATH.json` sidecar
/// (1, velocity, 0 without one). A sidecar that is there must be valid:
/// a wrong scale would go unnoticed into every number.
fn wav_sidecar(path: &Path) -> Result<(f64, Unit, f64)> {
    if !path.exists() {
        return Ok((1.0, Unit::VelocityMS, 0.0));
    }
    let origin = path.display().to_string();
    let bytes = read_bounded(path, MAX_TEXT_BYTES, "a sidecar")?;
    let v: serde_json::Value = serde_json::from_slice(&bytes).map_err(|e| Error::Toml {
        origin: origin.clone(),
        message: format!("not a JSON sidecar: {e}"),
    })?;
    let number = |key: &str, default: f64, bound: Bound| -> Result<f64> {
        match &v[key] {
            serde_json::Value::Null => Ok(default),
            serde_json::Value::Number(n) => {
                let x = n.as_f64().unwrap_or(f64::NAN);
                require(key, x, bound).map_err(|e| e.with_origin(&origin))
            }
            other => Err(Error::invalid(
                origin.as_str(),
                key,
                crate::error::clip(&other.to_string()),
                "must be a number",
            )),
        }
    };
    // Scaled samples must stay finite: a WAV's samples are at most 1 in
    // magnitude, so the scale factor must be finite and below f64::MAX.
    let scale = number("scale_factor", 1.0, Bound::Positive)?;
    let start = number("start_s", 0.0, Bound::Open(-1e300, 1e300))?;
    let unit = if v["unit"] == "voltage_v" {
        Unit::VoltageV
    } else {
        Unit::VelocityMS
    };
    Ok((scale, unit, start))
}

/// Run `seisig analyse`.
pub fn analyse(args: &AnalyseArgs) -> Result<Outcome> {
    let record_sidecar = sidecar(&args.file);
    let mut inputs = vec![args.file.as_path()];
    if record_sidecar.exists() {
        inputs.push(&record_sidecar);
    }
    let csv_dest = args.csv.as_deref().map(Destination::parse);
    let csv_sidecar = match &csv_dest {
        Some(Destination::File(p)) => Some(sidecar(p)),
        _ => None,
    };
    guard::check(
        &inputs,
        &csv_png_outputs(
            csv_dest.as_ref(),
            csv_sidecar.as_deref(),
            args.png.as_deref(),
        ),
    )?;
    let r = read_record(&args.file)?;
    let psd = psd_of(&r, &args.welch)?;
    if let Some(f) = args.fmax {
        crate::model::check::require("--fmax", f, crate::model::check::Bound::Positive)
            .map_err(|e| e.with_origin("command line"))?;
    }
    let fmax = args.fmax.unwrap_or(r.sample_rate_hz / 2.0);
    let source = args.file.display().to_string();
    let (csv, side) = psd_files(&psd, &r, &args.welch, fmax, &source);
    let mut files = Vec::new();
    let to_stdout = csv_dest == Some(Destination::Stdout);
    if let (Some(Destination::File(p)), Some(side_path)) = (&csv_dest, csv_sidecar) {
        files.push((p.clone(), csv.clone()));
        files.push((side_path, side));
    }
    if let Some(p) = &args.png {
        files.push((
            p.clone(),
            plot::render_for(p, &psd_figure(&psd, &r, fmax, &source))?,
        ));
    }
    let integral: f64 = psd.psd.iter().sum::<f64>() * r.sample_rate_hz / psd.segment_len as f64;
    let mean_square = r.mean_square();
    if !(mean_square.is_finite() && integral.is_finite()) {
        return Err(Error::Usage(format!(
            "{source}: the mean square of the record ({mean_square:e}) or the integral of its PSD \
             ({integral:e}) exceeds double precision: rescale the record"
        )));
    }
    atomic::write_all(&files)?;
    let text = format!(
        "seisig analyse: {source}: {} samples at {} Hz, {} segments of {} samples\n  mean square {:.4e} {u}, integral of the PSD {:.4e} {u}\n",
        r.samples.len(),
        r.sample_rate_hz,
        psd.segments,
        psd.segment_len,
        mean_square,
        integral,
        u = r.unit.squared()
    );
    super::finish(&text, to_stdout.then_some(csv.as_slice()))
}
