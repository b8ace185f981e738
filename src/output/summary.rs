//! The summary of a run: derived quantities and the strongest peaks, as
//! text for people or as JSON for scripts (`--json`).

use serde::Serialize;

use crate::model::check::{significant_max, UNDERFLOW};
use crate::model::pipeline::{Derived, Grid, Transform};
use crate::model::RayleighSpeed;
use crate::peaks::Peak;

/// Everything the summary reports.
#[derive(Debug, Clone, Serialize)]
pub struct Report {
    /// seisig version.
    pub seisig_version: &'static str,
    /// Vehicle display name and where it came from.
    pub vehicle: String,
    /// Vehicle origin (built-in or path).
    pub vehicle_source: String,
    /// Ground display name.
    pub ground: String,
    /// Ground origin.
    pub ground_source: String,
    /// V, m/s.
    pub speed_m_s: f64,
    /// ρ, m.
    pub range_m: f64,
    /// γ (of the half space; for constant Q, 1/(2 max(Q_p, Q_s))).
    pub loss_factor: f64,
    /// Constant-Q damping of the half space, in words (absent for the
    /// paper's loss factor).
    #[serde(skip_serializing_if = "Option::is_none")]
    pub damping: Option<String>,
    /// The layers over the half space, from the surface down (empty for a
    /// homogeneous ground).
    pub layers: Vec<LayerReport>,
    /// Which c_R.
    pub rayleigh: RayleighSpeed,
    /// Eq 2 method.
    pub transform: Transform,
    /// Window and bins.
    pub grid: Grid,
    /// FFT sample rate actually used, Hz.
    pub sample_rate_hz: Option<f64>,
    /// FFT length.
    pub fft_len: Option<usize>,
    /// Number of bins.
    pub bins: usize,
    /// Derived quantities.
    pub derived: Derived,
    /// Strongest explained peaks of |v_z|, strongest first (none when the
    /// field is zero or has underflowed).
    pub velocity_peaks: Vec<Peak>,
    /// Why there are no peaks: |v_z| is zero or has underflowed (None
    /// for a field that is there).
    pub velocity_note: Option<String>,
    /// Files written (`-` for stdout).
    pub outputs: Vec<String>,
    /// Notes and warnings about the case (e.g. wheel lift-off).
    pub warnings: Vec<String>,
    /// Where the vehicle is, if each axle has its own distance.
    pub geometry: Option<crate::model::pipeline::Geometry>,
    /// Each axle's distance with a geometry, m (empty otherwise).
    pub axle_distances_m: Vec<f64>,
    /// Terrain roughness against the track lines (absent without roughness).
    #[serde(skip_serializing_if = "Option::is_none")]
    pub roughness: Option<RoughnessReport>,
    /// The engine's lines against the track lines (absent without an engine).
    #[serde(skip_serializing_if = "Option::is_none")]
    pub engine: Option<EngineReport>,
    /// `--explain`: the dominant mechanism of each band (empty otherwise).
    #[serde(skip_serializing_if = "Vec::is_empty")]
    pub explain: Vec<crate::model::explain::BandShare>,
}

/// The engine in a spectrum's summary ([`crate::model::engine`]).
#[derive(Debug, Clone, Serialize)]
pub struct EngineReport {
    /// Fundamental, harmonics, reference distance, height, reflection.
    pub description: String,
    /// The coupling ratio.
    pub coupling: String,
    /// The firing frequency at idle, Hz (with rpm and idle_rpm).
    pub idle_hz: Option<f64>,
    /// Source-to-sensor slant distance, m.
    pub slant_distance_m: f64,
    /// The lines up to fmax, with their Fourier amplitude v T/2 and the
    /// track lines' |v_z| at the same bin.
    pub lines: Vec<EngineLineReport>,
}

/// One engine line in the summary.
#[derive(Debug, Clone, Serialize)]
pub struct EngineLineReport {
    /// The line at the sensor.
    #[serde(flatten)]
    pub line: crate::model::engine::EngineLine,
    /// Its Fourier amplitude over the window, v T/2, (m/s)/Hz.
    pub fourier_m_s_per_hz: f64,
    /// The track lines' |v_z| at the nearest bin, (m/s)/Hz.
    pub track_m_s_per_hz: f64,
}

/// Terrain roughness in a spectrum's summary: what it is and how it
/// compares with the track lines, both as one-sided PSDs in (m/s)²/Hz
/// (the lines as the periodogram 2|v_z|²/T of the window T).
#[derive(Debug, Clone, Serialize)]
pub struct RoughnessReport {
    /// The source (class, table or profile).
    pub description: String,
    /// Left/right coherence.
    pub coherence: f64,
    /// Tyre contact length, m (None: a point contact).
    pub contact_length_m: Option<f64>,
    /// RMS velocity of the roughness over 0-fmax, m/s.
    pub roughness_rms_m_s: f64,
    /// RMS velocity of the track lines over the window T (0-fmax), m/s.
    pub track_rms_m_s: f64,
    /// The frequency of the track line's peak (within 1/T of V/a), Hz.
    pub track_line_hz: f64,
    /// Spatial frequency of the track line, 1/a, cycles/m.
    pub track_line_cycles_per_m: f64,
    /// The lines' PSD 2|v_z|²/T at that bin, (m/s)²/Hz.
    pub track_psd_at_line: f64,
    /// The roughness's expected PSD at that bin, (m/s)²/Hz.
    pub roughness_psd_at_line: f64,
    /// Their ratio, roughness / track.
    pub psd_ratio_at_line: f64,
    /// Mean square of each in the band V/a ± 1/T, (m/s)²: roughness / track.
    pub band_power_ratio: f64,
    /// The frequency of the roughness PSD's maximum, Hz.
    pub roughness_peak_hz: f64,
}

/// One layer of a layered ground, as the summary reports it.
#[derive(Debug, Clone, serde::Serialize)]
pub struct LayerReport {
    /// Thickness, m.
    pub thickness_m: f64,
    /// Shear speed c_t, m/s.
    pub shear_speed_m_s: f64,
    /// Loss factor γ.
    pub loss_factor: f64,
    /// Constant-Q damping, in words (absent for a loss factor).
    #[serde(skip_serializing_if = "Option::is_none")]
    pub damping: Option<String>,
}

/// A sweep's JSON sidecar (`sweep.json`): every parameter of the run, so
/// that its CSVs can be read and the run repeated.
#[derive(Debug, Clone, serde::Serialize)]
pub struct SweepReport {
    /// seisig's version.
    pub seisig_version: &'static str,
    /// The command line as given.
    pub command_line: Vec<String>,
    /// Vehicle name.
    pub vehicle: String,
    /// Where the vehicle came from.
    pub vehicle_source: String,
    /// Ground name.
    pub ground: String,
    /// Where the ground came from.
    pub ground_source: String,
    /// The speeds, m/s.
    pub speeds_m_s: Vec<f64>,
    /// The ranges, m (None when the vehicle is placed on a path).
    pub ranges_m: Option<Vec<f64>>,
    /// The path's closest distance, m, when placed.
    pub offset_m: Option<f64>,
    /// The first axle's positions along the path, m, when placed.
    pub positions_m: Option<Vec<f64>>,
    /// The loss factors.
    pub loss_factors: Vec<f64>,
    /// The order of the cases in the CSVs.
    pub case_order: &'static str,
    /// Cases in the whole sweep.
    pub cases_in_sweep: usize,
    /// Cases in this run (its shard).
    pub cases_in_this_run: usize,
    /// The shard K/N.
    pub shard: crate::sweep::Shard,
    /// Window and bins.
    pub grid: Grid,
    /// Which c_R.
    pub rayleigh: RayleighSpeed,
    /// How Eq 2 was evaluated.
    pub transform: Transform,
    /// Which Green's function.
    pub green: crate::model::GreenFunction,
    /// The layers over the half space.
    pub layers: Vec<SweepLayer>,
    /// Peaks per case in peaks.csv.
    pub peaks_per_case: usize,
    /// Whether spectra.csv was written ("csv" or "none").
    pub spectra: &'static str,
    /// The heat maps' file names.
    pub heat_maps: Vec<Option<String>>,
}

/// One layer as `sweep.json` reports it.
#[derive(Debug, Clone, serde::Serialize)]
pub struct SweepLayer {
    /// Thickness, m.
    pub thickness_m: f64,
    /// Shear speed c_t, m/s.
    pub shear_speed_m_s: f64,
    /// Density, kg/m³.
    pub density_kg_m3: f64,
    /// Poisson's ratio.
    pub poisson_ratio: f64,
    /// Loss factor γ.
    pub loss_factor: f64,
}

impl SweepReport {
    /// Pretty JSON with a final newline.
    pub fn to_json(&self) -> String {
        let mut s = serde_json::to_string_pretty(self).expect("plain data serialises");
        s.push('\n');
        s
    }
}

/// The human summary.
pub fn human(r: &Report) -> String {
    let d = &r.derived;
    let mut s = String::new();
    let mut line = |l: String| {
        s.push_str(&l);
        s.push('\n');
    };
    line(format!(
        "seisig {}: {} on {}",
        r.seisig_version, r.vehicle, r.ground
    ));
    line(format!(
        "  speed V = {} m/s, {}, {}{}, window T = {} s, df = {} Hz, 0-{} Hz ({} bins)",
        r.speed_m_s,
        match &r.geometry {
            // The axles' distances are on the geometry line below.
            Some(g) => format!("path {} m away", g.offset_m),
            None => format!("range = {} m", r.range_m),
        },
        r.damping
            .clone()
            .unwrap_or_else(|| format!("loss factor = {}", r.loss_factor)),
        if r.layers.is_empty() {
            ""
        } else {
            " (half space)"
        },
        r.grid.window_s,
        r.grid.df_hz,
        r.grid.fmax_hz,
        r.bins
    ));
    if let Some(g) = &r.geometry {
        let (lo, hi) = r
            .axle_distances_m
            .iter()
            .fold((f64::INFINITY, 0.0f64), |(a, b), d| (a.min(*d), b.max(*d)));
        line(format!(
            "  geometry: path {} m from the sensor, first axle at x = {} m; each axle at its own distance, {lo:.3}-{hi:.3} m",
            g.offset_m, g.position_m
        ));
    }
    if let (Some(fs), Some(n)) = (r.sample_rate_hz, r.fft_len) {
        line(format!("  transform: FFT, sample rate {fs} Hz, N = {n}"));
    } else {
        line("  transform: exact closed form".to_string());
    }
    line(match d.green {
        crate::model::pipeline::GreenFunction::Rayleigh => "  Green's function: Eq 11 (far-field Rayleigh wave)".to_string(),
        crate::model::pipeline::GreenFunction::Full if r.layers.is_empty() => {
            "  Green's function: full wave field of the half space (exact c_R, speeds c(1 + i loss))".to_string()
        }
        crate::model::pipeline::GreenFunction::Full => format!(
            "  Green's function: full wave field of {} layer(s) over the half space (speeds c(1 + i loss))",
            r.layers.len()
        ),
    });
    for (i, l) in r.layers.iter().enumerate() {
        line(format!(
            "    layer {}: {} m thick, c_t = {:.2} m/s, loss factor = {}",
            i + 1,
            l.thickness_m,
            l.shear_speed_m_s,
            l.loss_factor
        ));
    }
    line(String::new());
    line("derived quantities".into());
    line(format!(
        "  track/tread frequency V/a   {:>9.3} Hz",
        d.track_hz
    ));
    match d.wheelbase_hz {
        Some(f) => line(format!(
            "  wheelbase frequency V/E12   {f:>9.3} Hz   ({} axles)",
            d.axles
        )),
        None => line("  wheelbase frequency V/E12         -      (1 axle)".into()),
    }
    line(format!(
        "  wheel-hop frequency         {:>9.3} Hz",
        d.wheel_hop_hz
    ));
    line(format!(
        "  tyre frequency              {:>9.3} Hz",
        d.tyre_hz
    ));
    if let Some(f) = d.body_bounce_hz {
        line(format!(
            "  body bounce (2-DOF body)    {f:>9.3} Hz   (undamped; wheel hop above is the 2-DOF's)"
        ));
    }
    let half = if r.layers.is_empty() {
        ""
    } else {
        " (half space)"
    };
    line(format!(
        "  c_l                         {:>9.2} m/s{half}",
        d.speeds.c_l
    ));
    line(format!(
        "  c_t                         {:>9.2} m/s{half}",
        d.speeds.c_t
    ));
    let mode = match r.rayleigh {
        RayleighSpeed::Exact => "exact root",
        RayleighSpeed::Paper => "paper, 0.92 c_t",
    };
    line(format!(
        "  c_R                         {:>9.2} m/s   ({mode}{})",
        d.speeds.c_r,
        if r.layers.is_empty() {
            ""
        } else {
            ", half space"
        }
    ));
    for w in &r.warnings {
        line(format!("  {w}"));
    }
    line(String::new());
    line("strongest lines of |v_z| (a peak within 1/T of n V/a, prominence at least 2% of the maximum; window leakage not listed)".into());
    line(format!(
        "  {:>10}  {:>13}  explained by",
        "f (Hz)", "(m/s)/Hz"
    ));
    if let Some(note) = &r.velocity_note {
        line(format!("  none: {note}"));
    } else if r.velocity_peaks.is_empty() {
        line("  none: no line of the half-sine (n V/a, n = 1 or even) below --fmax stands out by 2% of the maximum".into());
    }
    for p in &r.velocity_peaks {
        line(format!(
            "  {:>10.1}  {:>13.4e}  {}",
            p.frequency_hz,
            p.amplitude,
            p.label.as_deref().unwrap_or("none")
        ));
    }
    if let Some(g) = &r.roughness {
        line(String::new());
        line(format!("terrain roughness: {}", g.description));
        line(format!(
            "  left/right coherence {}, {}",
            g.coherence,
            match g.contact_length_m {
                Some(l) => format!("tyre contact length {l} m (sinc² enveloping)"),
                None => "point contact (no enveloping)".into(),
            }
        ));
        line(format!(
            "  rms velocity 0-{} Hz: roughness {:.4e} m/s (expected), track lines {:.4e} m/s (over T)",
            r.grid.fmax_hz, g.roughness_rms_m_s, g.track_rms_m_s
        ));
        line(format!(
            "  at the track line {:.1} Hz (n = 1/a = {:.3} cycles/m): roughness {:.4e}, track 2|v_z|²/T {:.4e} (m/s)²/Hz, ratio {:.3e}",
            g.track_line_hz,
            g.track_line_cycles_per_m,
            g.roughness_psd_at_line,
            g.track_psd_at_line,
            g.psd_ratio_at_line
        ));
        line(format!(
            "  mean square in V/a ± 1/T: roughness / track = {:.3e}; the roughness PSD peaks at {:.1} Hz",
            g.band_power_ratio, g.roughness_peak_hz
        ));
    }
    if let Some(e) = &r.engine {
        line(String::new());
        line(format!("engine through the air: {}", e.description));
        line(format!(
            "  coupling {}; slant distance {:.3} m{}",
            e.coupling,
            e.slant_distance_m,
            e.idle_hz
                .map(|f| format!("; at idle f_0 = {f:.4} Hz (not modelled)"))
                .unwrap_or_default()
        ));
        line(format!(
            "  {:>3}  {:>9}  {:>6}  {:>10}  {:>10}  {:>10}  {:>12}  {:>12}",
            "m",
            "f (Hz)",
            "L (dB)",
            "p (Pa)",
            "α (dB/km)",
            "v (m/s)",
            "vT/2 (m/s/Hz)",
            "track |v_z|"
        ));
        for l in &e.lines {
            let x = &l.line;
            line(format!(
                "  {:>3}  {:>9.3}  {:>6.1}  {:>10.4e}  {:>10.4}  {:>10.4e}  {:>12.4e}  {:>12.4e}",
                x.harmonic,
                x.frequency_hz,
                x.level_db,
                x.pressure_pa,
                x.absorption_db_per_km,
                x.velocity_m_s,
                l.fourier_m_s_per_hz,
                l.track_m_s_per_hz
            ));
        }
    }
    if !r.explain.is_empty() {
        line(String::new());
        line("which mechanism dominates (mean square of each band, PSDs added):".into());
        for b in &r.explain {
            line(format!(
                "  {:>6.1}-{:<6.1} Hz  {:<22} {:>5.1} %  (total rms {:.3e} m/s)",
                b.from_hz,
                b.to_hz,
                b.dominant,
                100.0 * b.share,
                b.total_rms_m_s
            ));
        }
    }
    if !r.outputs.is_empty() {
        line(String::new());
        line(format!("wrote {}", r.outputs.join(", ")));
    }
    s
}

/// What to say of a field with no significant value: all zero, or every
/// magnitude below [`UNDERFLOW`] (None: the field is there).
pub fn field_note(quantity: &str, unit: &str, values: &[f64]) -> Option<String> {
    if significant_max(values.iter().copied()).is_some() {
        return None;
    }
    let max = values
        .iter()
        .copied()
        .filter(|x| x.is_finite())
        .fold(0.0_f64, |m, x| m.max(x.abs()));
    Some(if max == 0.0 {
        format!("{quantity} is 0 at every bin")
    } else {
        format!(
            "{quantity} has underflowed: its largest value, {max:e} {unit}, is below {UNDERFLOW:e}, \
             where double precision keeps no digits (check the range and the profile height)"
        )
    })
}

/// The JSON summary (pretty-printed, one trailing newline).
pub fn json(r: &Report) -> String {
    // A struct of numbers, strings and options always serialises.
    let mut s = serde_json::to_string_pretty(r).expect("report serialises");
    s.push('\n');
    s
}

/// Several summaries as one JSON array (several `--vehicle`s).
pub fn json_list(r: &[Report]) -> String {
    // As for `json`: plain data always serialises.
    let mut s = serde_json::to_string_pretty(r).expect("reports serialise");
    s.push('\n');
    s
}
