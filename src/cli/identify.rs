//! `seisig identify RECORD`: what drove past? The track line and its
//! harmonics, the pass-by's speed, pitch, offset and closest approach, and
//! the library vehicle that explains the record best
//! ([`seisig::identify`], docs/identify.md).

use std::path::{Path, PathBuf};

use clap::Args;

use super::files::input_paths;
use super::Outcome;
use seisig::config::{load_ground, load_vehicle, Source, BUILTIN_VEHICLES};
use seisig::identify::{classify, identify, Identification, Options};
use seisig::model::check::{require, Bound};
use seisig::output::atomic;
use seisig::output::guard::{self, Output};
use seisig::output::heatmap::{self, Overlay};
use seisig::output::record::{read_record, sidecar};
use seisig::{Error, Result};

/// Options of `seisig identify`.
#[derive(Debug, Args)]
#[command(after_help = "Examples:
  seisig signal --vehicle leopard1 --offset 20 --noise 1e-14 --seed 1 --sac pass.sac
  seisig identify pass.sac
  seisig identify pass.csv --json id.json --png id.png
  seisig identify pass.wav --library my_vehicles/ --ground my_ground.toml")]
pub struct IdentifyArgs {
    /// The record: CSV, WAV with its PATH.json sidecar, or SAC, as `seisig signal` writes them.
    #[arg(value_name = "RECORD")]
    pub record: PathBuf,
    /// Built-in ground or path to a ground TOML file: its Rayleigh wave speed and loss factor.
    #[arg(long, value_name = "NAME|PATH", default_value = "sand")]
    pub ground: String,
    /// Rayleigh wave speed of the ground: exact root of the Rayleigh equation, or the paper's 0.92 c_t.
    #[arg(long, value_enum, default_value_t = super::args::RayleighArg::Exact)]
    pub rayleigh: super::args::RayleighArg,
    /// Rayleigh wave speed c_R, m/s (instead of the ground's).
    #[arg(long, value_name = "M/S", allow_negative_numbers = true)]
    pub rayleigh_speed: Option<f64>,
    /// A directory of vehicle TOML files ranked with the built-in vehicles.
    #[arg(long, value_name = "DIR")]
    pub library: Option<PathBuf>,
    /// Write every estimate, its uncertainty and method as JSON to PATH.
    #[arg(long, value_name = "PATH")]
    pub json: Option<PathBuf>,
    /// Write a spectrogram PNG with the fitted lines and the closest approach marked.
    #[arg(long, value_name = "PATH")]
    pub png: Option<PathBuf>,
}

/// Named vehicles to rank.
type Library = Vec<(String, seisig::Vehicle)>;

/// The library: the built-ins, then each `*.toml` of `dir` (sorted by name).
fn library(dir: Option<&Path>) -> Result<(Library, Vec<Source>)> {
    let mut out = Vec::new();
    let mut sources = Vec::new();
    for (name, _) in BUILTIN_VEHICLES {
        out.push((name.to_string(), load_vehicle(name)?.0));
    }
    if let Some(dir) = dir {
        let entries = std::fs::read_dir(dir).map_err(|e| {
            Error::Usage(format!(
                "--library {}: cannot read the directory: {e}",
                dir.display()
            ))
        })?;
        let mut paths: Vec<PathBuf> = entries
            .filter_map(|e| e.ok().map(|e| e.path()))
            .filter(|p| {
                p.extension()
                    .is_some_and(|x| x.eq_ignore_ascii_case("toml"))
            })
            .collect();
        paths.sort();
        if paths.is_empty() {
            return Err(Error::Usage(format!(
                "--library {}: no .toml vehicle files in the directory",
                dir.display()
            )));
        }
        for p in paths {
            let (v, src) = load_vehicle(&p.to_string_lossy())?;
            let name = p
                .file_stem()
                .map_or_else(|| src.stem.clone(), |s| s.to_string_lossy().into_owned());
            out.push((name, v));
            sources.push(src);
        }
    }
    Ok((out, sources))
}

/// `x` to 3 significant digits (a misfit: more would show the rounding
/// of a 32-bit record format).
fn significant(x: f64) -> String {
    if x == 0.0 {
        return "0".into();
    }
    let digits = (2 - x.abs().log10().floor() as i32).max(0) as usize;
    let scale = 10f64.powi(x.abs().log10().floor() as i32 - 2);
    let rounded = (x / scale).round() * scale;
    format!("{rounded:.digits$}")
}

/// The readable summary.
pub fn summary(id: &Identification, record: &str) -> String {
    let mut t = format!("seisig identify: {record}\n  {}\n", id.verdict);
    // At least `digits` decimals, and as many as show σ to two
    // significant digits (a noise-free record's σ is not "± 0.00").
    let pm = |e: &seisig::identify::Estimate, digits: usize| {
        let s = e.uncertainty;
        let digits = if s > 0.0 && s.is_finite() {
            digits.max((1.0 - s.log10().floor()).clamp(0.0, 9.0) as usize)
        } else {
            digits
        };
        format!("{:.*} ± {:.*}", digits, e.value, digits, e.uncertainty)
    };
    if let Some(f) = &id.track_hz {
        t.push_str(&format!("  track line f_tr = V/a: {} Hz\n", pm(f, 3)));
        let lines: Vec<String> = id
            .harmonics
            .iter()
            .map(|h| {
                format!(
                    "{}{} {:.2} Hz ({:.1} dB)",
                    h.order,
                    if h.present { "" } else { " (absent)" },
                    h.frequency_hz,
                    h.strength_db
                )
            })
            .collect();
        t.push_str(&format!("  harmonics: {}\n", lines.join(", ")));
    }
    if let Some(p) = &id.pass_by {
        t.push_str(&format!(
            "  pass-by: closest approach at t = {} s (its waves arrive at {:.2} s)\n",
            pm(&p.closest_approach_s, 2),
            p.arrival_s
        ));
        t.push_str(&format!(
            "  approaching f_a = {} Hz, receding f_r = {} Hz (c_R = {:.1} m/s)\n",
            pm(&p.approach_hz, 3),
            pm(&p.recede_hz, 3),
            id.rayleigh_speed_m_s
        ));
        t.push_str(&format!(
            "  speed V = {} m/s, pitch a = {} m, offset d = {} m\n",
            pm(&p.speed_m_s, 2),
            pm(&p.pitch_m, 4),
            pm(&p.offset_m, 1)
        ));
        if let Some(a) = &p.axles {
            let at: Vec<String> = a.positions_m.iter().map(|x| format!("{x:.2}")).collect();
            t.push_str(&format!(
                "  axles: {} at {} m behind the first{} (the record-level fit, step {}{})\n",
                a.positions_m.len(),
                at.join(", "),
                if a.evenly_spaced {
                    ", evenly spaced"
                } else {
                    ""
                },
                a.step,
                // Measured on the campaign: a tracked vehicle's layout is
                // an alias of its road wheels in half the trials or more.
                if a.step == "4e" {
                    "; a track's road wheels are often fitted as an alias, see docs/identify.md"
                } else {
                    ""
                }
            ));
        } else if let Some(l) = &p.axle_layout {
            t.push_str(&format!(
                "  axles: {} about {} m apart (from the harmonics' modulation; modulo the pitch, see docs/identify.md)\n",
                l.axles,
                pm(&l.spacing_m, 2)
            ));
        }
    }
    if let Some(n) = &id.stationary_note {
        t.push_str(&format!("  {n}\n"));
    }
    if !id.class.candidates.is_empty() {
        t.push_str(&format!(
            "  confidence: {} calibrated (raw posterior {:.3}, raw score {:.2}; docs/identify.md)\n",
            seisig::identify::percent(id.class.confidence),
            id.class.raw_posterior,
            id.class.raw_score
        ));
        t.push_str("  library (best first):\n");
        for c in &id.class.candidates {
            if c.misfit.is_finite() {
                // The class fit keeps ρ in [0, 10 km]: at a bound the
                // lines' decay across the harmonics did not fix it.
                let range = if c.range_m <= 0.0 || c.range_m >= classify::MAX_RANGE_M {
                    format!("{:.0} m (at the fit's bound)", c.range_m)
                } else {
                    format!("{:.1} m", c.range_m)
                };
                t.push_str(&format!(
                    "    {:<16} chi2 {:>9}  raw p {:.3}  at {:.2} m/s, range {range}\n",
                    c.name,
                    significant(c.misfit),
                    c.raw_posterior,
                    c.speed_m_s,
                ));
            } else {
                t.push_str(&format!(
                    "    {:<16} rejected (implied speed {:.2} m/s)\n",
                    c.name, c.speed_m_s
                ));
            }
        }
    }
    match id.class.kind {
        Some(k) => t.push_str(&format!(
            "  kind: {} ({})\n",
            match k {
                seisig::VehicleKind::Tracked => "tracked",
                seisig::VehicleKind::Wheeled => "wheeled",
            },
            id.class.kind_method
        )),
        None if id.detected => t.push_str(&format!("  kind: {}\n", id.class.kind_method)),
        None => {}
    }
    t
}

/// Run `seisig identify`.
pub fn run(args: &IdentifyArgs) -> Result<Outcome> {
    let is_wav = args
        .record
        .extension()
        .is_some_and(|e| e.eq_ignore_ascii_case("wav"));
    if is_wav && !sidecar(&args.record).exists() {
        return Err(Error::BadRecord {
            origin: args.record.display().to_string(),
            message: format!(
                "no sidecar {}: a WAV's samples are scaled to 1 and its sidecar holds the scale, unit and start time; \
                 give the sidecar `signal --wav` wrote, or the CSV or SAC record",
                sidecar(&args.record).display()
            ),
        });
    }
    let (ground, gsrc) = load_ground(&args.ground)?;
    let (lib, vsrcs) = library(args.library.as_deref())?;
    let mut inputs: Vec<&Source> = vec![&gsrc];
    inputs.extend(vsrcs.iter());
    let mut input_files = input_paths(&inputs);
    input_files.push(&args.record);
    let wav_side = sidecar(&args.record);
    if is_wav {
        input_files.push(&wav_side);
    }
    let outputs: Vec<Output> = [
        ("--json", args.json.as_deref()),
        ("--png", args.png.as_deref()),
    ]
    .into_iter()
    .filter_map(|(flag, p)| p.map(|p| Output::new(flag, p)))
    .collect();
    guard::check(&input_files, &outputs)?;
    let c_r = match args.rayleigh_speed {
        Some(c) => require("--rayleigh-speed", c, Bound::Within(1.0, 1e4))
            .map_err(|e| e.with_origin("command line"))?,
        None => ground.ground().wave_speeds(args.rayleigh.into()).c_r,
    };
    let r = read_record(&args.record)?;
    let opts = Options {
        rayleigh_speed_m_s: c_r,
        site: ground.site.clone(),
        library: lib,
        coherent: false,
        layout: true,
        wheeled: true,
    };
    let id = identify(&r, &opts).map_err(|e| match e {
        Error::Usage(m) => Error::BadRecord {
            origin: args.record.display().to_string(),
            message: m,
        },
        other => other,
    })?;
    let mut files: Vec<(PathBuf, Vec<u8>)> = Vec::new();
    if let Some(p) = &args.json {
        let mut text = serde_json::to_string_pretty(&id)
            .map_err(|e| Error::write(p.display().to_string(), e.to_string()))?;
        text.push('\n');
        files.push((p.clone(), text.into_bytes()));
    }
    if let Some(p) = &args.png {
        files.push((p.clone(), png(&r, &id)?));
    }
    atomic::write_all(&files)?;
    let mut text = summary(&id, &args.record.display().to_string());
    if !files.is_empty() {
        text.push_str(&format!("  wrote {}\n", super::paths(&files)));
    }
    super::finish(&text, None)
}

/// The spectrogram with the fitted harmonics n f(t) and the arrival of
/// the closest approach's waves (τ₀ + d/c_R, where f(t) = f_tr) marked.
fn png(r: &seisig::signal::Record, id: &Identification) -> Result<Vec<u8>> {
    let f_tr = id.track_hz.as_ref().map_or(0.0, |e| e.value);
    // The axis holds the strongest line that a refusal names too.
    let line = id.strongest_line_hz.unwrap_or(0.0);
    let fmax = super::signal::spectrogram_fmax(r, f_tr)
        .max(1.2 * line)
        .min(0.5 * r.sample_rate_hz);
    let mut map = super::signal::spectrogram_map(r, &id.verdict, fmax, "");
    // A pass-by's lines are n f(t), at n f_tr only where the closest
    // approach's waves arrive; a stationary record's are n f_tr.
    map.title = match (&id.curve, id.harmonics.iter().any(|h| h.present)) {
        (Some(_), _) => "Identification: spectrogram with the fitted Doppler lines n f(t)",
        (None, true) => "Identification: spectrogram with the fitted track lines n f_tr",
        (None, false) => "Identification: spectrogram (no track lines fitted)",
    }
    .into();
    let (t0, t1) = (
        r.start_s,
        r.start_s + r.samples.len() as f64 / r.sample_rate_hz,
    );
    for h in id.harmonics.iter().filter(|h| h.present) {
        let n = h.order as f64;
        let points: Vec<(f64, f64)> = (0..=200)
            .map(|k| {
                let t = t0 + (t1 - t0) * k as f64 / 200.0;
                let f = id
                    .curve
                    .map_or(f_tr, |c| c.frequency(t, id.rayleigh_speed_m_s));
                (t, n * f)
            })
            .filter(|p| p.1 <= fmax)
            .collect();
        if !points.is_empty() {
            map.overlays.push(Overlay {
                label: match (id.curve.is_some(), h.order) {
                    (true, 1) => "f(t)".into(),
                    (true, n) => format!("{n} f(t)"),
                    (false, 1) => "f_tr".into(),
                    (false, n) => format!("{n} f_tr"),
                },
                points,
            });
        }
    }
    // A refused record: the line that the verdict speaks of, its track
    // where one was followed, else the strongest line's frequency.
    if !id.detected {
        let followed: Vec<(f64, f64)> = id
            .track
            .iter()
            .map(|&(t, f, n)| (t, n as f64 * f))
            .collect();
        if followed.len() >= 2 {
            map.overlays.push(Overlay {
                label: "the line's track".into(),
                points: followed,
            });
        } else if let Some(g) = id.strongest_line_hz {
            map.overlays.push(Overlay {
                label: format!("the strongest line, {g:.2} Hz"),
                points: (0..=200)
                    .map(|k| (t0 + (t1 - t0) * k as f64 / 200.0, g))
                    .collect(),
            });
        }
    }
    if let Some(p) = &id.pass_by {
        map.overlays.push(Overlay {
            label: "closest approach's waves arrive (f = f_tr)".into(),
            points: vec![(p.arrival_s, 0.0), (p.arrival_s, 0.93 * fmax)],
        });
    }
    heatmap::render_png(&map)
}
