//! Figures of spectra: which columns of which cases go in which panel,
//! their axis titles and units, and the peak labels. Pure: spectra in,
//! [`Figure`] out (rendered by [`super::plot`]).

use super::plot::{Annotation, Curve, Figure, Marker, Panel, YScale, PANEL_HEIGHT, SIZE};
use crate::model::{Scenario, Spectrum};
use crate::peaks::{principal_peaks, Explainers};

/// A quantity of the pipeline that can be plotted.
#[derive(Debug, Clone, Copy, PartialEq, Eq)]
pub enum Column {
    /// |z_r|, Eq 2.
    TrackInput,
    /// |F_t|, one axle, Eq 7.
    ForceAxle,
    /// |F_z^mw|, all axles, Eq 10.
    ForceVehicle,
    /// |v_z|, Eq 11.
    Velocity,
    /// |v_z|², the form of the measured spectra (Fig 8).
    VelocitySquared,
}

impl Column {
    /// Magnitudes on the grid.
    pub fn values(self, s: &Spectrum) -> Vec<f64> {
        let m = |c: &[num_complex::Complex64]| Spectrum::magnitudes(c);
        match self {
            Column::TrackInput => m(&s.track_input),
            Column::ForceAxle => m(&s.force_axle),
            Column::ForceVehicle => m(&s.force_vehicle),
            Column::Velocity => m(&s.velocity),
            Column::VelocitySquared => s.velocity.iter().map(|v| v.norm_sqr()).collect(),
        }
    }

    /// Axis title (quantity).
    pub fn quantity(self) -> &'static str {
        match self {
            Column::TrackInput => "Track input |z_r|",
            Column::ForceAxle => "Axle force |F_t|",
            Column::ForceVehicle => "Vehicle force |F_z|",
            Column::Velocity => "Vertical velocity |v_z|",
            Column::VelocitySquared => "Squared velocity |v_z|²",
        }
    }

    /// Unit.
    pub fn unit(self) -> &'static str {
        match self {
            Column::TrackInput => "m/Hz",
            Column::ForceAxle | Column::ForceVehicle => "N/Hz",
            Column::Velocity => "(m/s)/Hz",
            Column::VelocitySquared => "(m/s)²/Hz²",
        }
    }

    /// Legend name when several columns share a panel.
    pub fn legend(self, axles: usize) -> String {
        match self {
            Column::TrackInput => "track input".into(),
            Column::ForceAxle => "single axle F_t (Eq 7)".into(),
            Column::ForceVehicle => format!("all {axles} axles F_z (Eq 10)"),
            Column::Velocity => "velocity".into(),
            Column::VelocitySquared => "squared velocity".into(),
        }
    }
}

/// One computed case to plot.
#[derive(Debug, Clone, Copy)]
pub struct Case<'a> {
    /// Its scenario.
    pub scenario: &'a Scenario,
    /// Its spectra.
    pub spectrum: &'a Spectrum,
}

impl Case<'_> {
    fn explainers(&self) -> Explainers {
        let g = &self.scenario.grid;
        Explainers::for_vehicle(&self.scenario.vehicle, g.window_s, g.df_hz, g.fmax_hz)
    }
}

/// Peaks below this share of a curve's maximum are not labelled on plots.
pub const ANNOTATE_SHARE: f64 = 0.1;

/// A panel of `columns` for every case; the last column of each case gets
/// its `annotate` strongest explained peaks labelled.
pub fn panel(columns: &[Column], cases: &[Case], y_scale: YScale, annotate: usize) -> Panel {
    let mut curves = Vec::new();
    let mut annotations = Vec::new();
    let many_cases = cases.len() > 1;
    for case in cases {
        for (j, &col) in columns.iter().enumerate() {
            let y = col.values(case.spectrum);
            let axles = case.scenario.vehicle.axles().count();
            let label = match (many_cases, columns.len() > 1) {
                (false, false) => None,
                (false, true) => Some(col.legend(axles)),
                (true, false) => Some(case.scenario.vehicle.name().to_string()),
                (true, true) => Some(format!(
                    "{}: {}",
                    case.scenario.vehicle.name(),
                    col.legend(axles)
                )),
            };
            if j + 1 == columns.len() && annotate > 0 {
                let mut explain = case.explainers();
                if matches!(col, Column::TrackInput | Column::ForceAxle) {
                    // One wheel: the wheelbase plays no part.
                    explain.wheelbase_hz = None;
                }
                let peaks =
                    principal_peaks(&case.spectrum.frequency_hz, &y, &explain, 4 * annotate);
                let floor = ANNOTATE_SHARE * peaks.first().map_or(0.0, |p| p.amplitude);
                let dominant = peaks
                    .into_iter()
                    .filter(|p| p.label.is_some() && p.amplitude >= floor);
                annotations.extend(dominant.take(annotate).map(|p| Annotation {
                    x: p.frequency_hz,
                    y: p.amplitude,
                    text: format!("{:.1} Hz: {}", p.frequency_hz, p.label.unwrap_or_default()),
                    // With several curves, the label takes its curve's colour.
                    colour: (many_cases || columns.len() > 1).then_some(curves.len()),
                }));
            }
            curves.push(Curve {
                label,
                x: case.spectrum.frequency_hz.clone(),
                y,
                dashed: false,
                colour: None,
                points: false,
            });
        }
    }
    let last = columns.last().copied().unwrap_or(Column::Velocity);
    let quantity = match columns {
        [one] => one.quantity(),
        _ if columns.iter().all(|c| c.unit() == "N/Hz") => "Ground force |F|",
        _ => "Magnitude",
    };
    let y_scale = match (y_scale, last) {
        (YScale::Decibel, Column::VelocitySquared) => YScale::DecibelPower,
        (s, _) => s,
    };
    Panel {
        y_label: quantity.into(),
        y_unit: last.unit().into(),
        y_scale,
        curves,
        annotations,
        markers: Vec::new(),
    }
}

/// Vertical markers at n × V/a, n = 1 … while below fmax (Fig 8's circles).
pub fn track_harmonic_markers(sc: &Scenario) -> Vec<Marker> {
    let f = sc.vehicle.track_hz();
    // The half-sine has the first harmonic and the even ones only; a table
    // or a Fourier series may have the odd ones too.
    let odd = crate::peaks::has_odd_lines(sc.vehicle.profile().shape());
    (1..)
        .filter(|n| *n == 1 || n % 2 == 0 || odd)
        .map(|n| (n, n as f64 * f))
        .take_while(|&(_, x)| x <= sc.grid.fmax_hz)
        .map(|(n, x)| Marker {
            x,
            text: if n == 1 {
                "f_tr".into()
            } else {
                format!("{n} f_tr")
            },
        })
        .collect()
}

/// The subtitle: vehicle(s), ground, speed, range, loss factor, window.
/// `with_ground` is false for force and input spectra, which do not depend
/// on the ground or the range.
pub fn subtitle(cases: &[Case], ground_name: &str, with_ground: bool) -> String {
    let Some(first) = cases.first() else {
        return String::new();
    };
    let sc = first.scenario;
    let same_speed = cases
        .iter()
        .all(|c| c.scenario.vehicle.speed_m_s() == sc.vehicle.speed_m_s());
    // The vehicle is named in the title (one case) or the legend (several).
    let mut parts = Vec::new();
    if same_speed {
        parts.push(format!("V = {} m/s", sc.vehicle.speed_m_s()));
    }
    if with_ground {
        parts.push(ground_name.to_string());
        parts.push(match sc.geometry {
            Some(g) => format!(
                "path {} m away, first axle at x = {} m",
                g.offset_m, g.position_m
            ),
            None => format!("ρ = {} m", sc.range_m),
        });
        if let Some(text) = sc.ground().damping_text() {
            parts.push(match sc.site.layers().len() {
                0 => text,
                n => format!("{n} layers over the half space, {text} (half space)"),
            });
        } else if sc.site.layers().is_empty() {
            parts.push(format!("γ = {}", sc.ground().loss_factor()));
        } else {
            let losses: Vec<String> = sc
                .site
                .layers()
                .iter()
                .map(|l| l.material.loss_factor().to_string())
                .collect();
            parts.push(format!(
                "{} layers over the half space, γ = {} / {}",
                sc.site.layers().len(),
                losses.join(", "),
                sc.ground().loss_factor()
            ));
        }
        if sc.green == crate::model::pipeline::GreenFunction::Full {
            parts.push("full wave field".into());
        }
    } else {
        parts.push("force at the ground contact".into());
    }
    parts.push(format!("T = {} s", sc.grid.window_s));
    parts.join("   ")
}

/// What `seisig spectrum --plot` draws.
#[derive(Debug, Clone, Copy, PartialEq, Eq)]
pub enum PlotKind {
    /// |v_z|.
    Velocity,
    /// |F_t| and |F_z^mw|.
    Force,
    /// |z_r|.
    Input,
    /// A panel per stage.
    All,
}

/// Options that shape a spectrum figure.
#[derive(Debug, Clone, Copy, PartialEq)]
pub struct Style {
    /// Which stages.
    pub kind: PlotKind,
    /// dB re 1 unit instead of linear.
    pub db: bool,
    /// Logarithmic frequency axis.
    pub log_freq: bool,
    /// Peaks labelled per curve group.
    pub annotate: usize,
}

/// The figure of `seisig spectrum`.
pub fn spectrum_figure(cases: &[Case], ground_name: &str, style: Style) -> Figure {
    let y = if style.db {
        YScale::Decibel
    } else {
        YScale::Linear
    };
    let name = match cases {
        [one] => format!(": {}", one.scenario.vehicle.name()),
        _ => String::new(),
    };
    let a = style.annotate;
    let (title, panels, with_ground) = match style.kind {
        PlotKind::Velocity => (
            format!("Ground vibration velocity spectrum{name}"),
            vec![panel(&[Column::Velocity], cases, y, a)],
            true,
        ),
        PlotKind::Force => (
            format!("Ground force spectrum{name}"),
            vec![panel(
                &[Column::ForceAxle, Column::ForceVehicle],
                cases,
                y,
                a,
            )],
            false,
        ),
        PlotKind::Input => (
            format!("Track input spectrum{name}"),
            vec![panel(&[Column::TrackInput], cases, y, a)],
            false,
        ),
        PlotKind::All => (
            format!("Seismic signature stage by stage{name}"),
            vec![
                panel(&[Column::TrackInput], cases, y, 0),
                panel(&[Column::ForceAxle, Column::ForceVehicle], cases, y, 0),
                panel(&[Column::Velocity], cases, y, a),
            ],
            true,
        ),
    };
    let fmax = cases.first().map_or(200.0, |c| c.scenario.grid.fmax_hz);
    let extra = (panels.len() as u32).saturating_sub(1) * PANEL_HEIGHT;
    Figure {
        title,
        subtitle: subtitle(cases, ground_name, with_ground),
        x_label: "Frequency f (Hz)".into(),
        x_range: (0.0, fmax),
        log_x: style.log_freq,
        panels,
        size: (SIZE.0, SIZE.1 + extra),
    }
}

/// `spectrum --compare-green`: |v_z| by Eq 11 and by the full wave field on
/// one panel, their ratio on a second.
pub fn compare_green_figure(rayleigh: Case, full: Case, ground_name: &str) -> Figure {
    let f = &rayleigh.spectrum.frequency_hz;
    let (vr, vf) = (
        Column::Velocity.values(rayleigh.spectrum),
        Column::Velocity.values(full.spectrum),
    );
    // From 1 Hz: below, Eq 11 (∝ ω^{3/2}) and the near field part ways
    // without bound, and the ratio would squash the rest of the panel.
    let ratio: Vec<f64> = f
        .iter()
        .zip(vr.iter().zip(&vf))
        .map(|(&fk, (a, b))| {
            if *a >= crate::model::check::UNDERFLOW && fk >= 1.0 {
                b / a
            } else {
                f64::NAN
            }
        })
        .collect();
    let layered = !full.scenario.site.layers().is_empty();
    let mut top = panel(&[Column::Velocity], &[rayleigh], YScale::Linear, 0);
    top.curves = vec![
        Curve {
            label: Some(if layered {
                "Eq 11: far-field Rayleigh wave of the half space alone".into()
            } else {
                "Eq 11: far-field Rayleigh wave".into()
            }),
            x: f.clone(),
            y: vr,
            dashed: false,
            colour: None,
            points: false,
        },
        Curve {
            label: Some(if layered {
                "full wave field of the layered ground".into()
            } else {
                "full wave field".into()
            }),
            x: f.clone(),
            y: vf,
            dashed: false,
            colour: None,
            points: false,
        },
    ];
    // A ratio spanning more than a factor of 10 (layered ground, or far and
    // lossy) reads better in dB, 0 dB where the two agree.
    let (lo, hi) = ratio
        .iter()
        .filter(|r| r.is_finite() && **r > 0.0)
        .fold((f64::INFINITY, 0.0_f64), |(lo, hi), &r| {
            (lo.min(r), hi.max(r))
        });
    let in_db = hi > 10.0 * lo;
    let y_scale = if in_db {
        YScale::RatioDecibel
    } else {
        YScale::Linear
    };
    let bottom = Panel {
        y_label: "Ratio full / Eq 11".into(),
        y_unit: String::new(),
        y_scale,
        curves: vec![Curve {
            label: None,
            x: f.clone(),
            y: ratio,
            dashed: false,
            colour: None,
            points: false,
        }],
        annotations: vec![],
        markers: vec![],
    };
    Figure {
        title: format!(
            "Eq 11 against the full wave field: {}",
            rayleigh.scenario.vehicle.name()
        ),
        subtitle: subtitle(&[rayleigh], ground_name, true),
        x_label: "Frequency f (Hz)".into(),
        x_range: (0.0, rayleigh.scenario.grid.fmax_hz),
        log_x: false,
        panels: vec![top, bottom],
        size: (SIZE.0, SIZE.1 + PANEL_HEIGHT),
    }
}

/// `spectrum --roughness`: the track lines and the terrain roughness as
/// one-sided PSDs on one panel (10 log10, dB re 1 (m/s)²/Hz): the lines'
/// periodogram 2|v_z|²/T over the window T and the roughness's expected
/// PSD (their sum is a column of the CSV: on the plot it hides both).
pub fn roughness_figure(
    case: Case,
    ground_name: &str,
    track_psd: &[f64],
    roughness_psd: &[f64],
    roughness_label: &str,
    log_freq: bool,
) -> Figure {
    let f = &case.spectrum.frequency_hz;
    let t = case.scenario.grid.window_s;
    let curve = |label: String, y: Vec<f64>, colour: usize| Curve {
        label: Some(label),
        x: f.clone(),
        y,
        dashed: false,
        colour: Some(colour),
        points: false,
    };
    // No harmonic markers: their labels would sit under the legend.
    let panel = Panel::new(
        "Velocity PSD",
        "(m/s)²/Hz",
        YScale::DecibelPower,
        vec![
            curve(
                format!("track lines: 2|v_z|²/T, T = {t} s (paper's model)"),
                track_psd.to_vec(),
                0,
            ),
            curve(
                format!("roughness, expected PSD: {roughness_label}"),
                roughness_psd.to_vec(),
                1,
            ),
        ],
    );
    Figure {
        title: format!(
            "Track lines and terrain roughness: {}",
            case.scenario.vehicle.name()
        ),
        subtitle: subtitle(&[case], ground_name, true),
        x_label: "Frequency f (Hz)".into(),
        x_range: (0.0, case.scenario.grid.fmax_hz),
        log_x: log_freq,
        panels: vec![panel],
        size: SIZE,
    }
}

/// Add a curve (on the bins of the panel's first curve) to the figure's
/// last panel, the velocity's; an unlabelled first curve is named as the
/// paper's track lines, so the legend tells the two apart.
pub fn add_curve(fig: &mut Figure, label: &str, y: Vec<f64>, colour: usize, dashed: bool) {
    let Some(panel) = fig.panels.last_mut() else {
        return;
    };
    let x = panel
        .curves
        .first()
        .map(|c| c.x.clone())
        .unwrap_or_default();
    if let Some(first) = panel.curves.first_mut() {
        if first.label.is_none() {
            first.label = Some("track lines (paper's model)".into());
        }
    }
    panel.curves.push(Curve {
        label: Some(label.into()),
        x,
        y,
        dashed,
        colour: Some(colour),
        points: false,
    });
}

/// `spectrum --explain`: every contribution of `e` as a velocity PSD in
/// dB re 1 (m/s)²/Hz on one panel (lines as 2|V|²/T: [`crate::model::explain`]),
/// the ones outside the total dashed, the total first (under the others).
pub fn explain_figure(
    e: &crate::model::explain::Explanation,
    title: &str,
    subtitle: &str,
    fmax_hz: f64,
    log_freq: bool,
) -> Figure {
    let curve = |label: String, y: Vec<f64>, colour: usize, dashed: bool| Curve {
        label: Some(label),
        x: e.frequency_hz.clone(),
        y,
        dashed,
        colour: Some(colour),
        points: false,
    };
    // The total first, so that each contribution is drawn over it and
    // shows where it makes the total.
    let mut curves = vec![curve(
        "total of the solid curves (PSDs added)".into(),
        e.total(),
        0,
        false,
    )];
    curves.extend(e.contributions.iter().enumerate().map(|(i, c)| {
        let label = if c.in_total {
            c.label.clone()
        } else {
            format!("{} (not in the total)", c.label)
        };
        curve(label, c.psd.clone(), i + 1, !c.in_total)
    }));
    // Below: each curve's mean square in one-third-octave bands, at the
    // bands' centres: which mechanism holds a band, at a glance.
    let bands = crate::model::explain::third_octave_bands(fmax_hz);
    let centres: Vec<f64> = bands.iter().map(|b| b.1).collect();
    let band_curves: Vec<Curve> = curves
        .iter()
        .map(|c| Curve {
            label: None,
            x: centres.clone(),
            y: bands
                .iter()
                .map(|&(lo, _, hi)| e.band_mean_square(&c.y, lo, hi, hi >= fmax_hz))
                .collect(),
            points: false,
            ..c.clone()
        })
        .collect();
    Figure {
        title: title.into(),
        subtitle: subtitle.into(),
        x_label: "Frequency f (Hz)".into(),
        x_range: (0.0, fmax_hz),
        log_x: log_freq,
        panels: vec![
            Panel::new("Velocity PSD", "(m/s)²/Hz", YScale::DecibelPower, curves),
            Panel::new(
                "Mean square, 1/3 octave",
                "(m/s)²",
                YScale::DecibelPower,
                band_curves,
            ),
        ],
        size: (SIZE.0, SIZE.1 + PANEL_HEIGHT),
    }
}
