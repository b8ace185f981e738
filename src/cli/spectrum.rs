//! `seisig spectrum`: one or more vehicles, one ground, one distance; CSV,
//! a PNG or SVG plot, and a summary of derived quantities and peaks.

use std::path::PathBuf;

use clap::{Args, ValueEnum};

use super::args::{
    sample_rate_needs_fft, scenario, ModelArgs, OverrideArgs, Overrides, TransformArg,
};
use super::files::{csv_png_outputs, default_stem, emit, input_paths, unique_stems};
use super::Outcome;
use seisig::config::Source;
use seisig::model::pipeline::{GreenFunction, Transform};
use seisig::model::{Scenario, Spectrum};
use seisig::output::atomic::{self, Destination};
use seisig::output::csv;
use seisig::output::guard;
use seisig::output::plot;
use seisig::output::spectrum_plot::{spectrum_figure, Case, PlotKind, Style};
use seisig::output::summary::{self, Report};
use seisig::peaks::{principal_peaks, Explainers};
use seisig::{Error, Result};

/// Number of peaks in the summary.
pub const SUMMARY_PEAKS: usize = 8;
/// Number of peaks annotated on the plot (per vehicle).
pub const PLOT_PEAKS: usize = 5;

/// `--plot`.
#[derive(Debug, Clone, Copy, PartialEq, Eq, ValueEnum)]
pub enum PlotArg {
    /// Ground vibration velocity |v_z| (Eq 11).
    Velocity,
    /// Single-axle and whole-vehicle ground force (Eqs 7, 10).
    Force,
    /// Track / tread input |z_r| (Eq 2).
    Input,
    /// One panel per stage, sharing the frequency axis.
    All,
}

impl From<PlotArg> for PlotKind {
    fn from(a: PlotArg) -> Self {
        match a {
            PlotArg::Velocity => PlotKind::Velocity,
            PlotArg::Force => PlotKind::Force,
            PlotArg::Input => PlotKind::Input,
            PlotArg::All => PlotKind::All,
        }
    }
}

/// Options of `seisig spectrum`.
#[derive(Debug, Args)]
#[command(after_help = "Examples:
  seisig spectrum --vehicle leopard1 --range 11.8
  seisig spectrum --vehicle leopard1 --vehicle fuchs --db --png compare.png --csv compare.csv
  seisig spectrum --vehicle fuchs --csv - | head")]
pub struct SpectrumArgs {
    /// Built-in vehicle (leopard1, fuchs) or path to a vehicle TOML file; repeat to compare vehicles.
    #[arg(long, value_name = "NAME|PATH", required = true)]
    pub vehicle: Vec<String>,
    /// Source-to-sensor distance ρ, m.
    #[arg(
        long,
        value_name = "M",
        default_value_t = 11.8,
        allow_negative_numbers = true
    )]
    pub range: f64,
    /// Each axle at its own distance: the path passes the sensor at this
    /// closest distance, m (replaces --range; with --position).
    #[arg(long, value_name = "M", allow_negative_numbers = true)]
    pub offset: Option<f64>,
    /// Position of the first axle along the path, m: 0 at the closest
    /// approach, negative approaching, positive past it (needs --offset).
    #[arg(long, value_name = "X", allow_negative_numbers = true)]
    pub position: Option<f64>,
    /// --speed and --loss-factor.
    #[command(flatten)]
    pub overrides: OverrideArgs,
    /// How Eq 2 is evaluated: in closed form (exact at every bin and every column), or by
    /// FFT as in the paper (within 0.1% of the track input's maximum).
    #[arg(long, value_enum, default_value_t = TransformArg::Exact)]
    pub transform: TransformArg,
    /// Model and grid options.
    #[command(flatten)]
    pub model: ModelArgs,
    /// Write the spectra as CSV to PATH (`-` for stdout).
    #[arg(long, value_name = "PATH")]
    pub csv: Option<String>,
    /// Write the plot to PATH: SVG if it ends in .svg, PNG otherwise.
    #[arg(long, value_name = "PATH")]
    pub png: Option<PathBuf>,
    /// What to plot.
    #[arg(long, value_enum, default_value_t = PlotArg::Velocity)]
    pub plot: PlotArg,
    /// Plot in dB: 20 log10(|x| / 1 unit).
    #[arg(long)]
    pub db: bool,
    /// Logarithmic frequency axis.
    #[arg(long)]
    pub log_freq: bool,
    /// Print a machine-readable JSON summary on stdout instead of the text one.
    #[arg(long)]
    pub json: bool,
    /// `fourier`: the paper's Fourier amplitude (rectangular window T); `welch`: the
    /// one-sided Welch PSD of the stationary signal over T, as measured spectra are processed.
    #[arg(long, value_enum, default_value_t = EstimatorArg::Fourier)]
    pub estimator: EstimatorArg,
    /// Plot Eq 11 and the full wave field on one figure with their ratio below
    /// (the CSV then has column groups `rayleigh_…` and `full_…`).
    #[arg(long)]
    pub compare_green: bool,
    /// Welch options (with --estimator welch).
    #[command(flatten)]
    pub welch: super::args::WelchArgs,
    /// Terrain roughness options.
    #[command(flatten)]
    pub roughness: super::args::RoughnessArgs,
    /// Each mechanism's contribution on one chart, as velocity PSDs in dB
    /// (the track lines by Eq 11, with --green full also the full wave
    /// field, the terrain roughness, the engine, their total): a PNG and a
    /// CSV, and the dominant mechanism of each band (docs/engine.md).
    #[arg(long)]
    pub explain: bool,
}

/// `--estimator`.
#[derive(Debug, Clone, Copy, PartialEq, Eq, ValueEnum)]
pub enum EstimatorArg {
    /// Fourier amplitude over the window, as the paper (Eq 2 onwards).
    Fourier,
    /// Welch power spectral density of the time signal.
    Welch,
}

/// One vehicle's case: its scenario, where it came from, its spectra.
#[derive(Debug, Clone)]
pub struct Computed {
    /// The scenario.
    pub scenario: Scenario,
    /// The vehicle file.
    pub source: Source,
    /// The spectra.
    pub spectrum: Spectrum,
    /// Terrain roughness and its expected velocity PSD, (m/s)²/Hz.
    pub roughness: Option<(seisig::model::Roughness, Vec<f64>)>,
    /// The engine's lines' Fourier amplitude V(f), (m/s)/Hz (None: no engine).
    pub engine: Option<Vec<num_complex::Complex64>>,
}

/// The engine's window-T spectrum at the scenario's bins and range (None
/// without an `[engine]` table).
pub(super) fn engine_spectrum(sc: &Scenario) -> Option<Vec<num_complex::Complex64>> {
    sc.vehicle.engine().map(|e| {
        e.fourier_spectrum(
            sc.range_m,
            sc.grid.window_s(),
            sc.grid.df_hz(),
            sc.grid.n_bins(),
        )
    })
}

/// `--csv` and `--png`, or with neither `STEM.csv` and `STEM.png`.
pub(super) fn destinations(
    args: &SpectrumArgs,
    stem: &str,
) -> (Option<Destination>, Option<PathBuf>) {
    match (args.csv.as_deref().map(Destination::parse), &args.png) {
        (None, None) => (
            Some(Destination::File(format!("{stem}.csv").into())),
            Some(PathBuf::from(format!("{stem}.png"))),
        ),
        (c, p) => (c, p.clone()),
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
    let geometry = match (args.offset, args.position) {
        (None, None) => None,
        (None, Some(_)) => {
            return Err(Error::Usage(
                "--position needs --offset (the closest distance of the path to the sensor)".into(),
            ))
        }
        (Some(d), x) => {
            if args.range != 11.8 {
                return Err(Error::Usage(
                    "--range and --offset exclude each other: with --offset each axle's distance follows from --position"
                        .into(),
                ));
            }
            Some(seisig::model::pipeline::Geometry::new(d, x.unwrap_or(0.0))?)
        }
    };
    if args.compare_green
        && args
            .vehicle
            .iter()
            .any(|v| seisig::config::load_vehicle(v).is_ok_and(|(v, _)| v.engine().is_some()))
    {
        return Err(Error::Usage(
            "--compare-green compares the ground's Green's functions for the track lines: the vehicle's [engine] \
             is in the plain spectrum and in --explain"
                .into(),
        ));
    }
    if geometry.is_some() && (args.compare_green || args.estimator == EstimatorArg::Welch) {
        return Err(Error::Usage(
            "--offset/--position place each axle at its own distance in the Fourier spectrum; \
             they do not apply with --compare-green or --estimator welch"
                .into(),
        ));
    }
    if args.estimator == EstimatorArg::Welch || args.compare_green {
        let r = &args.roughness;
        let asked = r.roughness.as_deref().is_some_and(|x| x != "none")
            || r.contact_length.is_some()
            || r.coherence.is_some()
            || (r.roughness.is_none()
                && seisig::config::load_ground(&args.model.ground)?
                    .0
                    .roughness
                    .is_some());
        if asked {
            return Err(Error::Usage(format!(
                "terrain roughness is in the Fourier spectrum only, not with {}: for a measured-style PSD with \
                 roughness, `seisig signal --roughness ... --csv v.csv` and `seisig analyse v.csv`",
                if args.compare_green { "--compare-green" } else { "--estimator welch" }
            )));
        }
    }
    if args.explain {
        let clash = [
            (args.compare_green, "--compare-green"),
            (args.estimator == EstimatorArg::Welch, "--estimator welch"),
            (geometry.is_some(), "--offset/--position"),
            (args.plot != PlotArg::Velocity, "--plot"),
            (args.db, "--db (the chart is in dB already)"),
        ];
        if let Some((_, flag)) = clash.iter().find(|(c, _)| *c) {
            return Err(Error::Usage(format!(
                "{flag} does not apply with --explain"
            )));
        }
    }
    if args.estimator == EstimatorArg::Welch {
        return welch(args);
    }
    sample_rate_needs_fft(args.transform, &args.model)?;
    if args.compare_green {
        return compare_green(args);
    }
    if args.explain {
        return super::explain::run(args);
    }
    let mut cases = Vec::new();
    let mut ground = None;
    for v in &args.vehicle {
        let o = Overrides {
            // With a geometry, the summary's range is the first axle's distance.
            range_m: geometry.map_or(args.range, |g| g.position_m.hypot(g.offset_m)),
            speed_m_s: args.overrides.speed,
            loss_factor: args.overrides.loss_factor,
            transform: args.transform.into(),
            geometry,
        };
        let (sc, vsrc, gsrc, gname) = scenario(v, o, &args.model)?;
        ground = Some((gsrc, gname));
        cases.push((sc, vsrc));
    }
    // clap guarantees at least one --vehicle.
    let (gsrc, ground_name) = ground.expect("at least one vehicle");
    let roughness = match cases.first_mut() {
        Some((sc, _)) => super::args::roughness(&args.roughness, &args.model.ground, sc)?,
        None => None,
    };
    if cases.len() > 1 && cases.iter().any(|(sc, _)| sc.vehicle.engine().is_some()) {
        return Err(Error::Usage(
            "a vehicle with an [engine] table takes one --vehicle (its engine columns)".into(),
        ));
    }
    if roughness.is_some() {
        let refused = [
            (cases.len() > 1, "--roughness takes one --vehicle"),
            (
                args.plot != PlotArg::Velocity,
                "--plot: with --roughness the plot is the velocity PSD (the track lines, the roughness and their sum)",
            ),
        ];
        if let Some((_, why)) = refused.iter().find(|(r, _)| *r) {
            return Err(Error::Usage((*why).into()));
        }
    }
    let stems = unique_stems(&cases.iter().map(|(_, s)| s).collect::<Vec<_>>());
    // A placed vehicle is named by its path and position, not --range.
    let stem = match geometry {
        Some(g) => format!(
            "{}_{}_offset{}m_x{}m",
            stems.join("+"),
            gsrc.stem,
            g.offset_m,
            g.position_m
        ),
        None => default_stem(&stems, &gsrc, args.range),
    };
    let (csv_dest, png_dest) = destinations(args, &stem);
    let sources: Vec<&Source> = cases.iter().map(|(_, s)| s).chain([&gsrc]).collect();
    guard::check(
        &input_paths(&sources),
        &csv_png_outputs(csv_dest.as_ref(), None, png_dest.as_deref()),
    )?;

    let mut computed = Vec::new();
    for (scenario, source) in cases {
        let evaluations = scenario.wave_field_evaluations();
        let seconds = scenario.layered().seconds_for(evaluations);
        if seconds > 30.0 {
            eprintln!(
                "seisig: note: the layered wave field at {} m up to {} Hz needs up to {evaluations:.1e} kernel \
                 evaluations: it may take some {:.0} s",
                scenario.range_m, scenario.grid.fmax_hz(), seconds
            );
        }
        let spectrum = scenario.compute()?;
        for note in &spectrum.notes {
            eprintln!(
                "seisig: {}: {}",
                scenario.vehicle.name(),
                super::note_text(note)
            );
        }
        let velocity = Spectrum::magnitudes(&spectrum.velocity);
        if let Some(note) = summary::field_note("|v_z|", "(m/s)/Hz", &velocity) {
            eprintln!("seisig: note: {}: {note}", scenario.vehicle.name());
        }
        let rough = roughness.clone().map(|r| {
            let psd = r.velocity_psd(&scenario);
            (r, psd)
        });
        let engine = engine_spectrum(&scenario);
        computed.push(Computed {
            scenario,
            source,
            spectrum,
            roughness: rough,
            engine,
        });
    }

    // Render everything before writing anything: a failed plot must not
    // leave a new CSV beside an old PNG.
    let csv_bytes = match &csv_dest {
        None => None,
        Some(_) if computed[0].roughness.is_some() => {
            let c = &computed[0];
            let (r, psd) = c.roughness.as_ref().expect("checked");
            let sc = &c.scenario;
            let track =
                seisig::model::roughness::line_psd(&c.spectrum.velocity, sc.grid.window_s());
            let input: Vec<f64> = c
                .spectrum
                .frequency_hz
                .iter()
                .map(|&f| r.input_psd(f, sc.vehicle.speed_m_s(), sc.vehicle.contact_length_m()))
                .collect();
            let engine = c
                .engine
                .as_ref()
                .map(|e| seisig::model::roughness::line_psd(e, sc.grid.window_s()));
            let total: Vec<f64> = (0..track.len())
                .map(|k| track[k] + psd[k] + engine.as_ref().map_or(0.0, |e| e[k]))
                .collect();
            let mut columns = vec![
                ("track_velocity_psd_m2_s2_per_hz", track.as_slice()),
                ("roughness_input_psd_m2_per_hz", &input),
                ("roughness_velocity_psd_m2_s2_per_hz", psd),
            ];
            if let Some(e) = &engine {
                columns.push(("engine_velocity_psd_m2_s2_per_hz", e));
            }
            columns.push(("total_velocity_psd_m2_s2_per_hz", &total));
            Some(csv::to_bytes_with(&c.spectrum, &columns)?)
        }
        Some(_) if computed.len() == 1 => {
            let c = &computed[0];
            match &c.engine {
                None => Some(csv::to_bytes(&c.spectrum)?),
                Some(e) => {
                    let (engine, total) = engine_columns(&c.spectrum, e);
                    Some(csv::to_bytes_with(
                        &c.spectrum,
                        &[
                            ("engine_velocity_m_s_per_hz", &engine),
                            ("total_velocity_m_s_per_hz", &total),
                        ],
                    )?)
                }
            }
        }
        Some(_) => {
            let groups: Vec<_> = stems
                .iter()
                .cloned()
                .zip(computed.iter().map(|c| &c.spectrum))
                .collect();
            Some(csv::grouped_to_bytes(&groups)?)
        }
    };
    let plot_cases: Vec<Case> = computed
        .iter()
        .map(|c| Case {
            scenario: &c.scenario,
            spectrum: &c.spectrum,
        })
        .collect();
    let style = Style {
        kind: args.plot.into(),
        db: args.db,
        log_freq: args.log_freq,
        annotate: if computed.len() == 1 { PLOT_PEAKS } else { 2 },
    };
    let mut figure = match &computed[0].roughness {
        Some((r, psd)) => seisig::output::spectrum_plot::roughness_figure(
            plot_cases[0],
            &ground_name,
            &seisig::model::roughness::line_psd(
                &computed[0].spectrum.velocity,
                computed[0].scenario.grid.window_s(),
            ),
            psd,
            &r.label(),
            args.log_freq,
        ),
        None => spectrum_figure(&plot_cases, &ground_name, style),
    };
    if let Some(e) = &computed[0].engine {
        let c = &computed[0];
        let engine_label = engine_label(&c.scenario);
        if c.roughness.is_some() {
            let t = c.scenario.grid.window_s();
            let psd = seisig::model::roughness::line_psd(e, t);
            seisig::output::spectrum_plot::add_curve(&mut figure, &engine_label, psd, 2, false);
        } else {
            let (engine, total) = engine_columns(&c.spectrum, e);
            seisig::output::spectrum_plot::add_curve(&mut figure, &engine_label, engine, 1, false);
            let total_label = "total (|v_z|² + |V_engine|²)^½, the two in power".to_string();
            seisig::output::spectrum_plot::add_curve(&mut figure, &total_label, total, 2, true);
        }
    }
    let png_bytes = png_dest
        .as_ref()
        .map(|p| plot::render_for(p, &figure))
        .transpose()?;

    // The files first, then stdout: a reader that closes stdout early
    // (`--csv - | head -1`) must not cost the files.
    let mut written = Vec::new();
    let mut files = Vec::new();
    let mut stdout_csv = None;
    if let (Some(dest), Some(bytes)) = (&csv_dest, csv_bytes) {
        match dest {
            Destination::Stdout => stdout_csv = Some(bytes),
            Destination::File(p) => files.push((p.clone(), bytes)),
        }
    }
    if let (Some(path), Some(bytes)) = (&png_dest, png_bytes) {
        files.push((path.clone(), bytes));
    }
    atomic::write_all(&files)?;
    if let Some(bytes) = stdout_csv {
        if !emit(&Destination::Stdout, &bytes)? {
            return Ok(Outcome::BrokenPipe);
        }
        written.push("-".to_string());
    }
    written.extend(files.iter().map(|(p, _)| p.display().to_string()));

    let reports: Vec<Report> = computed
        .iter()
        .map(|c| report(c, &gsrc, &ground_name, written.clone()))
        .collect();
    let text = if args.json {
        match reports.as_slice() {
            [one] => summary::json(one),
            many => summary::json_list(many),
        }
    } else {
        // One "wrote …" line for the whole run, after the last vehicle.
        let last = reports.len().saturating_sub(1);
        reports
            .iter()
            .enumerate()
            .map(|(i, r)| {
                if i == last {
                    summary::human(r)
                } else {
                    summary::human(&Report {
                        outputs: Vec::new(),
                        ..r.clone()
                    })
                }
            })
            .collect::<Vec<_>>()
            .join("\n")
    };
    let text = seisig::error::escape_controls(&text);
    super::progress::stop();
    if csv_dest == Some(Destination::Stdout) {
        eprint!("{text}");
        Ok(Outcome::Done)
    } else if emit(&Destination::Stdout, text.as_bytes())? {
        Ok(Outcome::Done)
    } else {
        Ok(Outcome::BrokenPipe)
    }
}

/// The summary of one computed case.
pub fn report(c: &Computed, gsrc: &Source, ground_name: &str, outputs: Vec<String>) -> Report {
    let sc = &c.scenario;
    let s = &c.spectrum;
    let explain = Explainers::for_vehicle(
        &sc.vehicle,
        sc.grid.window_s(),
        sc.grid.df_hz(),
        sc.grid.fmax_hz(),
    );
    let vel = Spectrum::magnitudes(&s.velocity);
    Report {
        seisig_version: env!("CARGO_PKG_VERSION"),
        vehicle: sc.vehicle.name().to_string(),
        vehicle_source: c.source.origin.clone(),
        ground: ground_name.to_string(),
        ground_source: gsrc.origin.clone(),
        speed_m_s: sc.vehicle.speed_m_s(),
        range_m: sc.range_m,
        loss_factor: sc.ground().loss_factor(),
        damping: sc.ground().damping_text(),
        layers: sc
            .site
            .layers()
            .iter()
            .map(|l| seisig::output::summary::LayerReport {
                thickness_m: l.thickness_m,
                shear_speed_m_s: l.material.shear_speed(),
                loss_factor: l.material.loss_factor(),
                damping: l.material.damping_text(),
            })
            .collect(),
        rayleigh: sc.rayleigh,
        transform: sc.transform,
        grid: sc.grid,
        sample_rate_hz: s.sampling.map(|p| p.sample_rate_hz),
        fft_len: s.sampling.map(|p| p.fft_len),
        bins: s.frequency_hz.len(),
        derived: s.derived,
        velocity_peaks: principal_peaks(&s.frequency_hz, &vel, &explain, SUMMARY_PEAKS),
        velocity_note: summary::field_note("|v_z|", "(m/s)/Hz", &vel),
        outputs,
        warnings: s.notes.iter().map(super::note_text).collect(),
        geometry: sc.geometry,
        axle_distances_m: sc
            .geometry
            .map(|g| g.distances(sc.vehicle.axles()))
            .unwrap_or_default(),
        roughness: c
            .roughness
            .as_ref()
            .map(|(r, psd)| roughness_report(sc, s, r, psd)),
        engine: c.engine.as_ref().and(sc.vehicle.engine()).map(|e| {
            let t = sc.grid.window_s();
            seisig::output::summary::EngineReport {
                description: e.describe(),
                coupling: e.coupling().describe(),
                idle_hz: e.idle_hz(),
                slant_distance_m: e.slant_distance_m(sc.range_m),
                lines: e
                    .lines(sc.range_m)
                    .into_iter()
                    .filter(|l| l.frequency_hz <= sc.grid.fmax_hz())
                    .map(|l| seisig::output::summary::EngineLineReport {
                        fourier_m_s_per_hz: l.velocity_m_s * t / 2.0,
                        track_m_s_per_hz: vel[((l.frequency_hz / sc.grid.df_hz()).round()
                            as usize)
                            .min(vel.len() - 1)],
                        line: l,
                    })
                    .collect(),
            }
        }),
        explain: Vec::new(),
    }
}

/// The engine's |V(f)| and the total (|v_z|² + |V|²)^{1/2}, (m/s)/Hz: the
/// engine's tones and the track lines are unrelated in phase, so their
/// expected power adds (docs/engine.md).
pub(super) fn engine_columns(
    s: &Spectrum,
    engine: &[num_complex::Complex64],
) -> (Vec<f64>, Vec<f64>) {
    let e = Spectrum::magnitudes(engine);
    let total = Spectrum::magnitudes(&s.velocity)
        .iter()
        .zip(&e)
        .map(|(v, e)| v.hypot(*e))
        .collect();
    (e, total)
}

/// The engine curve's legend.
pub(super) fn engine_label(sc: &Scenario) -> String {
    sc.vehicle.engine().map_or(String::new(), |e| {
        format!(
            "engine through the air: f_0 = {} Hz, {} harmonics",
            (e.fundamental_hz() * 1e4).round() / 1e4,
            e.levels_db().len()
        )
    })
}

/// How the roughness compares with the track lines, both as one-sided
/// PSDs (the lines as 2|v_z|²/T): at the bin of the line's peak within
/// 1/T of V/a, and as mean squares over V/a ± 1/T.
fn roughness_report(
    sc: &Scenario,
    s: &Spectrum,
    r: &seisig::model::Roughness,
    psd: &[f64],
) -> seisig::output::summary::RoughnessReport {
    let t = sc.grid.window_s();
    let df = sc.grid.df_hz();
    let track = seisig::model::roughness::line_psd(&s.velocity, t);
    let f_tr = sc.vehicle.track_hz();
    let in_band = |f: f64| (f - f_tr).abs() <= 1.0 / t;
    let band: Vec<usize> = (0..track.len())
        .filter(|&k| in_band(s.frequency_hz[k]))
        .collect();
    let k_line = band
        .iter()
        .copied()
        .max_by(|&a, &b| track[a].total_cmp(&track[b]))
        .unwrap_or_else(|| ((f_tr / df).round() as usize).min(track.len() - 1));
    let sum = |x: &[f64], ks: &[usize]| ks.iter().map(|&k| x[k]).sum::<f64>() * df;
    let all: Vec<usize> = (0..track.len()).collect();
    let k_peak = all
        .iter()
        .copied()
        .max_by(|&a, &b| psd[a].total_cmp(&psd[b]))
        .unwrap_or(0);
    let ratio = |a: f64, b: f64| if b > 0.0 { a / b } else { f64::INFINITY };
    seisig::output::summary::RoughnessReport {
        description: r.describe(),
        coherence: r.coherence(),
        contact_length_m: sc.vehicle.contact_length_m(),
        roughness_rms_m_s: sum(psd, &all).sqrt(),
        track_rms_m_s: sum(&track, &all).sqrt(),
        track_line_hz: s.frequency_hz[k_line],
        track_line_cycles_per_m: 1.0 / sc.vehicle.profile().pitch_m(),
        track_psd_at_line: track[k_line],
        roughness_psd_at_line: psd[k_line],
        psd_ratio_at_line: ratio(psd[k_line], track[k_line]),
        band_power_ratio: ratio(sum(psd, &band), sum(&track, &band)),
        roughness_peak_hz: s.frequency_hz[k_peak],
    }
}

/// `spectrum --estimator welch`: the stationary signal over the window T,
/// at the FFT's automatic sample rate (or --sample-rate), and its Welch PSD.
fn welch(args: &SpectrumArgs) -> Result<Outcome> {
    use super::welch::{psd_figure, psd_files, psd_of};
    use seisig::output::record::sidecar;
    if args.vehicle.len() != 1 {
        return Err(Error::Usage("--estimator welch takes one --vehicle".into()));
    }
    // What the Welch estimate does not use is refused, not ignored.
    let unused = [
        (
            args.plot != PlotArg::Velocity,
            "--plot (the Welch estimate is of the velocity)",
        ),
        (args.log_freq, "--log-freq"),
        (args.db, "--db (the PSD is plotted in dB already)"),
        (
            args.model.df != 0.1,
            "--df (the resolution is the sample rate over --segment's samples)",
        ),
    ];
    if let Some((_, flag)) = unused.iter().find(|(given, _)| *given) {
        return Err(Error::Usage(format!(
            "{flag} does not apply with --estimator welch"
        )));
    }
    let (sc, vsrc, gsrc, ground_name) =
        single_scenario(args, "--estimator welch", Transform::Exact)?;
    let stem = default_stem(&unique_stems(&[&vsrc]), &gsrc, sc.range_m) + "_welch";
    let (csv_dest, png_dest) = destinations(args, &stem);
    let side_path = match &csv_dest {
        Some(Destination::File(p)) => Some(sidecar(p)),
        _ => None,
    };
    guard::check(
        &input_paths(&[&vsrc, &gsrc]),
        &csv_png_outputs(csv_dest.as_ref(), side_path.as_deref(), png_dest.as_deref()),
    )?;
    let fs = args.model.sample_rate.unwrap_or_else(|| {
        seisig::model::track_input::auto_sample_rate(sc.vehicle.track_hz(), sc.grid.fmax_hz())
    });
    let record = seisig::signal::stationary(&sc, sc.grid.window_s(), fs, None, None)?;
    if sc.vehicle.engine().is_some() {
        eprintln!(
            "seisig: {}: the record holds the engine's tones beside the track lines, as a \
             measurement would ({})",
            sc.vehicle.name(),
            engine_label(&sc)
        );
    }
    let psd = psd_of(&record, &args.welch)?;
    let title = format!(
        "{}   {ground_name}   V = {} m/s   ρ = {} m   T = {} s",
        sc.vehicle.name(),
        sc.vehicle.speed_m_s(),
        sc.range_m,
        sc.grid.window_s()
    );
    let (csv, side) = psd_files(&psd, &record, &args.welch, sc.grid.fmax_hz(), &title);
    let mut files = Vec::new();
    if let (Some(Destination::File(p)), Some(side_path)) = (&csv_dest, side_path) {
        files.push((p.clone(), csv.clone()));
        files.push((side_path, side));
    }
    if let Some(p) = &png_dest {
        files.push((
            p.clone(),
            seisig::output::plot::render_for(
                p,
                &psd_figure(&psd, &record, sc.grid.fmax_hz(), &title),
            )?,
        ));
    }
    atomic::write_all(&files)?;
    let text = format!(
        "seisig spectrum (Welch): {title}\n  {} samples at {fs} Hz, {} segments of {} samples, overlap {}, {:?} taper, resolution {} Hz\n  wrote {}\n",
        record.samples.len(),
        psd.segments,
        psd.segment_len,
        args.welch.overlap,
        args.welch.taper,
        seisig::model::decimal::grid_point(0.0, 1, fs / psd.segment_len as f64),
        super::paths(&files)
    );
    let to_stdout = csv_dest == Some(Destination::Stdout);
    super::finish(&text, to_stdout.then_some(csv.as_slice()))
}

/// The scenario of a one-vehicle mode of `spectrum` (`mode`: `--explain`,
/// `--compare-green`, `--estimator welch`): the one `--vehicle` at
/// `--range`, with `--speed` and `--loss-factor`, Eq 2 by `transform`.
pub(super) fn single_scenario(
    args: &SpectrumArgs,
    mode: &str,
    transform: Transform,
) -> Result<(Scenario, Source, Source, String)> {
    let [vehicle] = args.vehicle.as_slice() else {
        return Err(Error::Usage(format!("{mode} takes one --vehicle")));
    };
    let o = Overrides {
        range_m: args.range,
        speed_m_s: args.overrides.speed,
        loss_factor: args.overrides.loss_factor,
        transform,
        geometry: None,
    };
    scenario(vehicle, o, &args.model)
}

/// `spectrum --compare-green`.
fn compare_green(args: &SpectrumArgs) -> Result<Outcome> {
    use seisig::output::spectrum_plot::compare_green_figure;
    let (mut sc, vsrc, gsrc, ground_name) =
        single_scenario(args, "--compare-green", args.transform.into())?;
    let stem = default_stem(&unique_stems(&[&vsrc]), &gsrc, sc.range_m) + "_green";
    let (csv_dest, png_dest) = destinations(args, &stem);
    guard::check(
        &input_paths(&[&vsrc, &gsrc]),
        &csv_png_outputs(csv_dest.as_ref(), None, png_dest.as_deref()),
    )?;
    // Eq 11 is the half space's (on a layered site, the half space below
    // the layers, said so by name); the full field is the whole site's.
    let mut full_sc = sc.clone();
    full_sc.green = GreenFunction::Full;
    sc.green = GreenFunction::Rayleigh;
    sc.site = seisig::Site::half_space(*sc.ground());
    let ray = sc.compute()?;
    let full = full_sc.compute()?;
    let csv_bytes =
        csv::grouped_to_bytes(&[("rayleigh".to_string(), &ray), ("full".to_string(), &full)])?;
    let mut files = Vec::new();
    if let Some(Destination::File(p)) = &csv_dest {
        files.push((p.clone(), csv_bytes.clone()));
    }
    if let Some(p) = &png_dest {
        let fig = compare_green_figure(
            Case {
                scenario: &sc,
                spectrum: &ray,
            },
            Case {
                scenario: &full_sc,
                spectrum: &full,
            },
            &ground_name,
        );
        files.push((p.clone(), plot::render_for(p, &fig)?));
    }
    atomic::write_all(&files)?;
    let mut text =
        String::from("seisig spectrum --compare-green: |v_z| full / Eq 11\n  f (Hz)   ratio\n");
    for f in [1.0, 2.0, 5.0, 10.0, 20.0, 50.0, 100.0, 200.0] {
        let k = (f / sc.grid.df_hz()).round() as usize;
        if let (Some(a), Some(b)) = (ray.velocity.get(k), full.velocity.get(k)) {
            // A ratio to a zero (or underflowed) Eq 11 is not a number: say so.
            let ratio = if a.norm() >= seisig::model::check::UNDERFLOW {
                format!("{:.3}", b.norm() / a.norm())
            } else {
                format!("undefined (Eq 11 gives |v_z| = {:e})", a.norm())
            };
            text.push_str(&format!("  {f:>6}   {ratio}\n"));
        }
    }
    let vel = Spectrum::magnitudes(&ray.velocity);
    if let Some(note) = summary::field_note("|v_z| by Eq 11", "(m/s)/Hz", &vel) {
        text.push_str(&format!("  no ratio: {note}\n"));
    }
    text.push_str(&format!("  wrote {}\n", super::paths(&files)));
    let to_stdout = csv_dest == Some(Destination::Stdout);
    super::finish(&text, to_stdout.then_some(csv_bytes.as_slice()))
}
