//! Spectrum plots, rendered to PNG or SVG bytes with plotters. Text comes
//! from DejaVu Sans embedded in the binary (no system fonts are assumed).
//!
//! A [`Figure`] is the data of a plot (titles, one or more [`Panel`]s that
//! share the frequency axis, curves, peak labels, marker lines);
//! [`render_png`] and [`render_svg`] are pure functions of it.

use std::ops::Range;
use std::sync::Once;

use image::ImageEncoder;
use plotters::coord::ranged1d::{AsRangedCoord, ValueFormatter};
use plotters::coord::types::RangedCoordf64;
use plotters::coord::Shift;
use plotters::prelude::*;
use plotters::style::text_anchor::{HPos, Pos, VPos};
use plotters::style::{register_font, FontStyle};

use crate::model::check::{significant_max, UNDERFLOW};
use crate::{Error, Result};

/// DejaVu Sans 2.37 (Bitstream Vera licence, see assets/fonts/LICENSE-DejaVu.txt).
static FONT: &[u8] = include_bytes!("../../assets/fonts/DejaVuSans.ttf");
/// The family name plotters looks the embedded font up by.
pub const FAMILY: &str = "sans-serif";

/// Register the embedded font with plotters (once per process).
pub fn register_fonts() {
    static ONCE: Once = Once::new();
    ONCE.call_once(|| {
        // The font is a valid TrueType file compiled into the binary.
        register_font(FAMILY, FontStyle::Normal, FONT)
            .unwrap_or_else(|_| unreachable!("embedded font parses"));
    });
}

/// One curve.
#[derive(Debug, Clone, PartialEq)]
pub struct Curve {
    /// Legend entry (None: no legend).
    pub label: Option<String>,
    /// Abscissae.
    pub x: Vec<f64>,
    /// Ordinates in the panel's unit (linear, before any dB conversion).
    pub y: Vec<f64>,
    /// Drawn dashed.
    pub dashed: bool,
    /// Palette index (None: the curve's position in its panel), so that
    /// related curves can share a colour.
    pub colour: Option<usize>,
    /// Drawn as dots at its points (reference values), not as a line.
    pub points: bool,
}

impl Curve {
    /// An unlabelled solid line in the panel's first colour.
    pub fn line(x: Vec<f64>, y: Vec<f64>) -> Curve {
        Curve {
            label: None,
            x,
            y,
            dashed: false,
            colour: None,
            points: false,
        }
    }
}

/// A labelled point (a peak).
#[derive(Debug, Clone, PartialEq)]
pub struct Annotation {
    /// Abscissa.
    pub x: f64,
    /// Ordinate (linear, in the panel's unit).
    pub y: f64,
    /// Text.
    pub text: String,
    /// The curve's colour (index into [`PALETTE`]) when several curves
    /// share a panel, so a label says whose peak it is; None: dark red.
    pub colour: Option<usize>,
}

/// A vertical marker line with a short label at its top (e.g. "2 f_tr").
#[derive(Debug, Clone, PartialEq)]
pub struct Marker {
    /// Abscissa.
    pub x: f64,
    /// Label.
    pub text: String,
}

/// How the y axis is drawn.
#[derive(Debug, Clone, Copy, PartialEq, Eq, Default)]
pub enum YScale {
    /// Linear from 0, values scaled by a power of ten shown in the title.
    #[default]
    Linear,
    /// Linear and symmetric about 0 (signals), scaled likewise.
    Signed,
    /// 20 log10(y / 1 unit), the reference in the axis title.
    Decibel,
    /// 10 log10(y / 1 unit²) for power-like quantities (|v|²).
    DecibelPower,
    /// A ratio of two like quantities drawn as 20 log10(y) dB, the axis
    /// spanning the data and 0 dB (agreement).
    RatioDecibel,
}

/// One panel: a y axis and what is drawn against it.
#[derive(Debug, Clone, PartialEq)]
pub struct Panel {
    /// y quantity, e.g. "Vertical velocity |v_z|".
    pub y_label: String,
    /// y unit, e.g. "(m/s)/Hz".
    pub y_unit: String,
    /// Linear or dB.
    pub y_scale: YScale,
    /// Curves.
    pub curves: Vec<Curve>,
    /// Peak labels.
    pub annotations: Vec<Annotation>,
    /// Vertical marker lines.
    pub markers: Vec<Marker>,
}

impl Panel {
    /// A panel of `curves` against `y_label` in `y_unit`, without labels or markers.
    pub fn new(
        y_label: impl Into<String>,
        y_unit: impl Into<String>,
        y_scale: YScale,
        curves: Vec<Curve>,
    ) -> Panel {
        Panel {
            y_label: y_label.into(),
            y_unit: y_unit.into(),
            y_scale,
            curves,
            annotations: Vec::new(),
            markers: Vec::new(),
        }
    }
}

/// A figure: a title block over panels sharing the x axis.
#[derive(Debug, Clone, PartialEq)]
pub struct Figure {
    /// First title line (what is plotted).
    pub title: String,
    /// Second title line (vehicle, ground, speed, range …).
    pub subtitle: String,
    /// x axis title with unit.
    pub x_label: String,
    /// x range.
    pub x_range: (f64, f64),
    /// Logarithmic frequency axis.
    pub log_x: bool,
    /// Panels, top to bottom.
    pub panels: Vec<Panel>,
    /// Pixel size.
    pub size: (u32, u32),
}

/// Default size: readable at journal-column print size.
pub const SIZE: (u32, u32) = (1200, 800);
/// Height added per extra panel.
pub const PANEL_HEIGHT: u32 = 330;
/// Span of a dB axis below its maximum (values below are drawn at the floor).
pub const DB_SPAN: f64 = 80.0;
/// Curves with more points than this are drawn one pixel wide.
pub const DENSE: usize = 1000;

fn superscript(e: i32) -> String {
    e.to_string()
        .chars()
        .map(|c| match c {
            '-' => '⁻',
            '0' => '⁰',
            '1' => '¹',
            '2' => '²',
            '3' => '³',
            '4' => '⁴',
            '5' => '⁵',
            '6' => '⁶',
            '7' => '⁷',
            '8' => '⁸',
            _ => '⁹',
        })
        .collect()
}

/// The power of ten that brings `max` into [1, 10), and its label (10⁻³).
/// An underflowed `max` (below [`UNDERFLOW`]) gets none: 10^e would itself
/// underflow to 0 and every value would be divided by it.
fn decade(max: f64) -> (f64, String) {
    let e = if max >= UNDERFLOW && max.is_finite() {
        max.log10().floor() as i32
    } else {
        0
    };
    (
        10f64.powi(e),
        if e == 0 {
            String::new()
        } else {
            format!("10{} ", superscript(e))
        },
    )
}

/// Largest magnitude an axis end may have: every span of two such ends,
/// and every tick step, stays finite.
const AXIS_LIMIT: f64 = 1e300;

/// An axis range that plotters can always tick: finite ends within
/// ±`AXIS_LIMIT` (1e300), in order, and a span of at least 1e-9 of their
/// magnitude (or ±1 about 0). Plotters' tick search loops forever on an
/// infinite span, or on one lost below the ends' rounding, so every axis
/// of every plot goes through here.
pub fn axis_range(lo: f64, hi: f64) -> Range<f64> {
    let tame = |x: f64| {
        if x.is_nan() {
            0.0
        } else {
            x.clamp(-AXIS_LIMIT, AXIS_LIMIT)
        }
    };
    let (lo, hi) = (tame(lo), tame(hi));
    let (lo, hi) = (lo.min(hi), lo.max(hi));
    let magnitude = lo.abs().max(hi.abs());
    if hi - lo > 1e-9 * magnitude && magnitude > 0.0 {
        return lo..hi;
    }
    let centre = 0.5 * (lo + hi);
    let half = if centre.abs() >= UNDERFLOW {
        1e-3 * centre.abs()
    } else {
        1.0
    };
    let centre = if centre.abs() >= UNDERFLOW {
        centre
    } else {
        0.0
    };
    (centre - half)..(centre + half)
}

/// [`axis_range`] for a logarithmic axis: both ends positive, a decade
/// at least when they are not in order.
pub fn log_axis_range(lo: f64, hi: f64) -> Range<f64> {
    let hi = if hi.is_finite() && hi > UNDERFLOW {
        hi.min(AXIS_LIMIT)
    } else {
        1.0
    };
    let lo = if lo.is_finite() && lo > 0.0 && lo < hi * (1.0 - 1e-9) {
        lo.max(hi * 1e-12).max(UNDERFLOW)
    } else {
        hi * 0.1
    };
    lo..hi
}

fn plot_err<E: std::fmt::Debug>(e: E) -> Error {
    Error::write("<plot>", format!("plotting failed: {e:?}"))
}

/// Render to PNG bytes.
pub fn render_png(fig: &Figure) -> Result<Vec<u8>> {
    bitmap_png(fig.size, |root| draw(fig, root))
}

/// Draw on a white RGB bitmap of `size` with the embedded font registered,
/// and encode it as PNG: the one place where bitmaps become bytes.
pub fn bitmap_png(
    size: (u32, u32),
    paint: impl FnOnce(&DrawingArea<BitMapBackend, Shift>) -> Result<()>,
) -> Result<Vec<u8>> {
    register_fonts();
    let (w, h) = size;
    let mut buf = vec![255u8; (w * h * 3) as usize];
    {
        let root = BitMapBackend::with_buffer(&mut buf, (w, h)).into_drawing_area();
        paint(&root)?;
        root.present().map_err(plot_err)?;
    }
    let mut png = Vec::new();
    image::codecs::png::PngEncoder::new(&mut png)
        .write_image(&buf, w, h, image::ColorType::Rgb8)
        .map_err(plot_err)?;
    Ok(png)
}

/// Render to SVG text (the font is named `sans-serif`; viewers substitute theirs).
pub fn render_svg(fig: &Figure) -> Result<Vec<u8>> {
    register_fonts();
    let mut s = String::new();
    {
        let root = SVGBackend::with_string(&mut s, fig.size).into_drawing_area();
        draw(fig, &root)?;
        root.present().map_err(plot_err)?;
    }
    Ok(s.into_bytes())
}

/// Render by the extension of `path`: `.svg` gives SVG, anything else PNG.
pub fn render_for(path: &std::path::Path, fig: &Figure) -> Result<Vec<u8>> {
    match path.extension().and_then(|e| e.to_str()) {
        Some(e) if e.eq_ignore_ascii_case("svg") => render_svg(fig),
        _ => render_png(fig),
    }
}

/// Colours of successive curves (colour-blind safe: Okabe-Ito).
pub const PALETTE: [RGBColor; 5] = [
    RGBColor(0, 114, 178),
    RGBColor(213, 94, 0),
    RGBColor(0, 158, 115),
    RGBColor(204, 121, 167),
    RGBColor(86, 180, 233),
];

const TITLE_BLOCK: u32 = 88;

fn draw<DB: DrawingBackend>(fig: &Figure, root: &DrawingArea<DB, Shift>) -> Result<()> {
    root.fill(&WHITE).map_err(plot_err)?;
    let (w, _) = fig.size;
    let centred = Pos::new(HPos::Center, VPos::Top);
    let title_style =
        TextStyle::from((FAMILY, fitted_size(root, &fig.title, 30, w)).into_font()).pos(centred);
    root.draw_text(&fig.title, &title_style, (w as i32 / 2, 14))
        .map_err(plot_err)?;
    draw_subtitle(root, &fig.subtitle, w).map_err(plot_err)?;
    let (_, body) = root.split_vertically(TITLE_BLOCK);
    let n = fig.panels.len().max(1);
    let areas = body.split_evenly((n, 1));
    for (i, (panel, area)) in fig.panels.iter().zip(areas.iter()).enumerate() {
        let last = i + 1 == n;
        if fig.log_x {
            let lo = first_positive_x(fig).max(fig.x_range.1 * 1e-4);
            let x = log_axis_range(lo, fig.x_range.1);
            draw_panel(fig, panel, area, root, x.log_scale(), last)?;
        } else {
            let x = axis_range(fig.x_range.0, fig.x_range.1);
            draw_panel(fig, panel, area, root, x, last)?;
        }
    }
    Ok(())
}

/// The lowest positive abscissa of any curve (the left end of a log axis).
fn first_positive_x(fig: &Figure) -> f64 {
    let xs = fig
        .panels
        .iter()
        .flat_map(|p| p.curves.iter())
        .flat_map(|c| c.x.iter());
    xs.cloned()
        .filter(|&x| x > 0.0 && x >= fig.x_range.0)
        .fold(fig.x_range.1, f64::min)
}

/// A tick label without trailing zeros: 20, 0.5, 1e-3 stays readable.
pub fn tick(v: f64) -> String {
    let s = format!("{v:.6}");
    let s = s.trim_end_matches('0').trim_end_matches('.');
    if s == "-0" {
        "0".into()
    } else {
        s.to_string()
    }
}

/// The y values of a panel as drawn, and the y axis title.
/// Maps a value to its drawn ordinate (None: not drawable, e.g. 0 in dB).
type YMap = Box<dyn Fn(f64) -> Option<f64>>;

fn y_transform(panel: &Panel) -> (YMap, Range<f64>, String) {
    let all = panel.curves.iter().flat_map(|c| c.y.iter().cloned());
    let ymax = all.filter(|y| y.is_finite()).fold(0.0, |m: f64, y| {
        if panel.y_scale == YScale::Signed {
            m.max(y.abs())
        } else {
            m.max(y)
        }
    });
    match panel.y_scale {
        YScale::Signed => {
            let (scale, prefix) = decade(ymax);
            let top = if ymax > 0.0 { ymax / scale * 1.1 } else { 1.0 };
            let title = format!("{} ({prefix}{})", panel.y_label, panel.y_unit);
            (
                Box::new(move |y| y.is_finite().then_some(y / scale)),
                -top..top,
                title,
            )
        }
        YScale::Linear => {
            let (scale, prefix) = decade(ymax);
            let top = if ymax > 0.0 { ymax / scale * 1.18 } else { 1.0 };
            let title = if panel.y_unit.is_empty() && prefix.is_empty() {
                panel.y_label.clone()
            } else {
                format!("{} ({prefix}{})", panel.y_label, panel.y_unit)
            };
            (
                Box::new(move |y| y.is_finite().then_some(y / scale)),
                0.0..top,
                title,
            )
        }
        YScale::RatioDecibel => {
            let db = |y: f64| (y > 0.0 && y.is_finite()).then(|| 20.0 * y.log10());
            let (lo, hi) = panel
                .curves
                .iter()
                .flat_map(|c| c.y.iter().filter_map(|&y| db(y)))
                .fold((0.0_f64, 0.0_f64), |(lo, hi), v| (lo.min(v), hi.max(v)));
            let range = ((lo / 5.0).floor() * 5.0 - 5.0)..((hi / 5.0).ceil() * 5.0 + 5.0);
            (Box::new(db), range, format!("{} (dB)", panel.y_label))
        }
        YScale::Decibel | YScale::DecibelPower => {
            let k = if panel.y_scale == YScale::Decibel {
                20.0
            } else {
                10.0
            };
            let top = if ymax > 0.0 {
                (k * ymax.log10() / 10.0).ceil() * 10.0 + 10.0
            } else {
                0.0
            };
            let floor = top - DB_SPAN - 10.0;
            let title = format!("{} (dB re 1 {})", panel.y_label, panel.y_unit);
            let f = move |y: f64| (y > 0.0).then(|| (k * y.log10()).max(floor));
            (Box::new(f), floor..top, title)
        }
    }
}

fn draw_panel<DB, X>(
    fig: &Figure,
    panel: &Panel,
    area: &DrawingArea<DB, Shift>,
    root: &DrawingArea<DB, Shift>,
    x_spec: X,
    last: bool,
) -> Result<()>
where
    DB: DrawingBackend,
    X: AsRangedCoord<Value = f64>,
    X::CoordDescType: ValueFormatter<f64>,
{
    let (ty, y_range, y_title) = y_transform(panel);
    let y_range = axis_range(y_range.start, y_range.end);
    let mut chart = ChartBuilder::on(area)
        .margin_left(20)
        .margin_right(40)
        .margin_bottom(if last { 16 } else { 6 })
        .margin_top(6)
        .x_label_area_size(if last { 70 } else { 36 })
        .y_label_area_size(110)
        .build_cartesian_2d(x_spec, y_range.clone())
        .map_err(plot_err)?;
    let linear = matches!(panel.y_scale, YScale::Linear | YScale::Signed);
    let y_fmt = move |v: &f64| {
        if linear {
            format!("{v:.1}")
        } else {
            format!("{v:.0}")
        }
    };
    let mut mesh = chart.configure_mesh();
    mesh.y_desc(y_title)
        .label_style((FAMILY, 20))
        .axis_desc_style((FAMILY, 22))
        .x_labels(11)
        .x_label_formatter(&|v| tick(*v))
        .y_labels(if fig.panels.len() > 1 { 5 } else { 8 })
        .y_label_formatter(&y_fmt)
        .light_line_style(RGBColor(238, 238, 238))
        .bold_line_style(RGBColor(205, 205, 205));
    if last {
        mesh.x_desc(&fig.x_label);
    }
    mesh.draw().map_err(plot_err)?;

    // Marker lines behind the curves.
    for m in &panel.markers {
        let (px, top) = chart.backend_coord(&(m.x, y_range.end));
        let (_, bottom) = chart.backend_coord(&(m.x, y_range.start));
        let label_h = 24;
        let mut y = top + label_h;
        while y < bottom {
            let end = (y + 6).min(bottom);
            root.draw(&PathElement::new(
                vec![(px, y), (px, end)],
                RGBColor(150, 150, 150),
            ))
            .map_err(plot_err)?;
            y += 11;
        }
        let style = TextStyle::from((FAMILY, 17).into_font())
            .pos(Pos::new(HPos::Center, VPos::Top))
            .color(&RGBColor(90, 90, 90));
        root.draw_text(&m.text, &style, (px, top + 4))
            .map_err(plot_err)?;
    }

    if let Some(note) = nothing_to_draw(panel) {
        // An all-zero or underflowed field is said so, not drawn as a flat
        // (or rounding-noise) spectrum.
        let (xs, ys) = chart.plotting_area().get_pixel_range();
        let style = TextStyle::from((FAMILY, 24).into_font())
            .pos(Pos::new(HPos::Center, VPos::Center))
            .color(&RGBColor(140, 20, 20));
        root.draw_text(
            &note,
            &style,
            ((xs.start + xs.end) / 2, (ys.start + ys.end) / 2),
        )
        .map_err(plot_err)?;
        return Ok(());
    }
    for (i, c) in panel.curves.iter().enumerate() {
        let color = PALETTE[c.colour.unwrap_or(i) % PALETTE.len()];
        let pts: Vec<(f64, f64)> =
            c.x.iter()
                .zip(&c.y)
                .filter_map(|(&x, &y)| ty(y).map(|v| (x, v)))
                .collect();
        // Thick polylines get miter spikes at sharp turns (peaks, min-max
        // decimated signals): dense curves are drawn one pixel wide.
        let style = color.stroke_width(if pts.len() > DENSE { 1 } else { 2 });
        let series = if c.points {
            chart
                .draw_series(pts.into_iter().map(|p| Circle::new(p, 5, color.filled())))
                .map_err(plot_err)?
        } else if c.dashed {
            chart
                .draw_series(DashedLineSeries::new(pts, 10, 6, style))
                .map_err(plot_err)?
        } else {
            chart
                .draw_series(LineSeries::new(pts, style))
                .map_err(plot_err)?
        };
        if let Some(label) = &c.label {
            let dashed = c.dashed;
            series.label(label.as_str()).legend(move |(x, y)| {
                let seg = if dashed { 12 } else { 30 };
                PathElement::new(vec![(x, y), (x + seg, y)], color.stroke_width(3))
            });
        }
    }
    let sky = skyline(&chart, panel, &ty);
    let legend_box = legend(&chart, panel, root, &sky)?;
    annotate(&chart, panel, root, &ty, legend_box, &sky)
}

/// For every pixel column of the plotting area, the highest pixel (smallest
/// y) any curve reaches in it (i32::MAX where none does).
fn skyline<DB, XC>(
    chart: &ChartContext<DB, Cartesian2d<XC, RangedCoordf64>>,
    panel: &Panel,
    ty: &dyn Fn(f64) -> Option<f64>,
) -> Vec<i32>
where
    DB: DrawingBackend,
    XC: Ranged<ValueType = f64>,
{
    let area = chart.plotting_area().get_pixel_range();
    let mut skyline = vec![i32::MAX; (area.0.end.max(0) + 1) as usize];
    for c in &panel.curves {
        let mut prev: Option<(i32, i32)> = None;
        for (&x, &y) in c.x.iter().zip(&c.y) {
            let Some(v) = ty(y) else { continue };
            let (px, py) = chart.backend_coord(&(x, v));
            let (lo, hi) = prev.map_or((px, px), |(qx, _)| (qx.min(px), qx.max(px)));
            let top = prev.map_or(py, |(_, qy)| qy.min(py));
            for col in lo.max(0)..=hi.min(area.0.end) {
                let cell = &mut skyline[col as usize];
                *cell = (*cell).min(top);
            }
            prev = Some((px, py));
        }
    }
    skyline
}

/// What to say instead of drawing a panel whose values are all zero or
/// underflowed (None: draw it). A panel with no values at all is drawn
/// empty, as before.
pub fn nothing_to_draw(panel: &Panel) -> Option<String> {
    let values = || panel.curves.iter().flat_map(|c| c.y.iter().copied());
    values().next()?;
    if significant_max(values()).is_some() {
        return None;
    }
    Some(if !values().any(f64::is_finite) {
        format!("{}: no value is defined", panel.y_label)
    } else if values().all(|y| y == 0.0 || y.is_nan()) {
        format!("{}: every value is 0", panel.y_label)
    } else {
        format!(
            "{}: every value is below {UNDERFLOW:e} {} (underflowed): nothing to draw",
            panel.y_label, panel.y_unit
        )
    })
}

/// Pixel box (left, top, right, bottom).
type PixelBox = (i32, i32, i32, i32);

/// The font size for a title line of `text` on a figure `width` pixels
/// wide: `size`, or smaller (down to 11 px) so that the line keeps a 16 px
/// margin each side instead of being clipped.
pub fn fitted_size<DB: DrawingBackend>(
    root: &DrawingArea<DB, Shift>,
    text: &str,
    size: i32,
    width: u32,
) -> i32 {
    let room = width as i32 - 32;
    let mut s = size;
    while s > 11 && text_width(root, text, s) > room {
        s -= 1;
    }
    s
}

/// Draw a figure's subtitle under its title (centred at x = width/2):
/// one line at 21 px, shrunk to no less than 16 px to fit; a longer one
/// (an identification's verdict runs to 250 characters) in two lines,
/// broken at the space that balances them, at the largest size up to 17
/// px at which both fit (11 px at least). Both fit within the title block.
pub fn draw_subtitle<DB: DrawingBackend>(
    root: &DrawingArea<DB, Shift>,
    text: &str,
    width: u32,
) -> std::result::Result<(), String> {
    let room = width as i32 - 32;
    let fits = |t: &str, s: i32| text_width(root, t, s) <= room;
    let lines: (i32, Vec<&str>) = match (16..=21).rev().find(|&s| fits(text, s)) {
        Some(s) => (s, vec![text]),
        None => {
            let half = text.len() / 2;
            let cut = text
                .match_indices(' ')
                .map(|(i, _)| i)
                .min_by_key(|&i| i.abs_diff(half))
                .unwrap_or(text.len());
            let (a, b) = text.split_at(cut);
            let (a, b) = (a.trim_end(), b.trim_start());
            let s = (11..=17)
                .rev()
                .find(|&s| fits(a, s) && fits(b, s))
                .unwrap_or(11);
            (s, vec![a, b])
        }
    };
    let (size, rows) = lines;
    let style = TextStyle::from((FAMILY, size).into_font())
        .pos(Pos::new(HPos::Center, VPos::Top))
        .color(&RGBColor(60, 60, 60));
    let top = if rows.len() == 1 { 54 } else { 50 };
    for (k, row) in rows.iter().enumerate() {
        root.draw_text(row, &style, (width as i32 / 2, top + k as i32 * (size + 3)))
            .map_err(|e| e.to_string())?;
    }
    Ok(())
}

/// Width in pixels of `text` at `size`, from the embedded font's metrics
/// (a generous 0.6 em per character if the backend cannot say).
fn text_width<DB: DrawingBackend>(root: &DrawingArea<DB, Shift>, text: &str, size: i32) -> i32 {
    let style = TextStyle::from((FAMILY, size).into_font());
    root.estimate_text_size(text, &style)
        .map(|(w, _)| w as i32)
        .unwrap_or((text.chars().count() as f64 * size as f64 * 0.6) as i32)
}

/// The legend, in the upper right corner of the plotting area, on white;
/// returns its box so that peak labels keep clear of it.
fn legend<DB, XC>(
    chart: &ChartContext<DB, Cartesian2d<XC, RangedCoordf64>>,
    panel: &Panel,
    root: &DrawingArea<DB, Shift>,
    skyline: &[i32],
) -> Result<Option<PixelBox>>
where
    DB: DrawingBackend,
    XC: Ranged<ValueType = f64>,
{
    let entries: Vec<(usize, &Curve)> = panel
        .curves
        .iter()
        .enumerate()
        .filter(|(_, c)| c.label.is_some())
        .collect();
    if entries.is_empty() {
        return Ok(None);
    }
    let (font, line, sample) = (19, 28, 40);
    let area = chart.plotting_area().get_pixel_range();
    let width = entries
        .iter()
        .map(|(_, c)| text_width(root, c.label.as_deref().unwrap_or(""), font))
        .max()
        .unwrap_or(0)
        + sample
        + 30;
    let height = entries.len() as i32 * line + 12;
    // The upper corner the curves cover least (right first), so the legend
    // hides as little of them as it can.
    let top = area.1.start + 10;
    let covered = |left: i32| {
        (left.max(area.0.start)..(left + width).min(area.0.end))
            .filter(|&c| skyline.get(c as usize).is_some_and(|&y| y <= top + height))
            .count()
    };
    let (right_left, left_left) = (area.0.end - 10 - width, area.0.start + 10);
    let left = if covered(right_left) > 0 && covered(left_left) < covered(right_left) {
        left_left
    } else {
        right_left
    };
    let b = (left, top, left + width, top + height);
    root.draw(&Rectangle::new([(b.0, b.1), (b.2, b.3)], WHITE.filled()))
        .map_err(plot_err)?;
    root.draw(&Rectangle::new(
        [(b.0, b.1), (b.2, b.3)],
        RGBColor(120, 120, 120),
    ))
    .map_err(plot_err)?;
    for (row, (i, c)) in entries.iter().enumerate() {
        let color = PALETTE[c.colour.unwrap_or(*i) % PALETTE.len()];
        let y = top + 6 + row as i32 * line + line / 2;
        let x = b.0 + 10;
        if c.points {
            root.draw(&Circle::new((x + sample / 2, y), 5, color.filled()))
                .map_err(plot_err)?;
        } else if c.dashed {
            for k in 0..3 {
                let x0 = x + k * 15;
                root.draw(&PathElement::new(
                    vec![(x0, y), (x0 + 9, y)],
                    color.stroke_width(3),
                ))
                .map_err(plot_err)?;
            }
        } else {
            root.draw(&PathElement::new(
                vec![(x, y), (x + sample, y)],
                color.stroke_width(3),
            ))
            .map_err(plot_err)?;
        }
        let style =
            TextStyle::from((FAMILY, font).into_font()).pos(Pos::new(HPos::Left, VPos::Center));
        root.draw_text(
            c.label.as_deref().unwrap_or(""),
            &style,
            (x + sample + 10, y),
        )
        .map_err(plot_err)?;
    }
    Ok(Some(b))
}

/// Peak labels: tried right then left of their marker, moved up until they
/// overlap neither an earlier label, the legend nor a curve, kept inside the
/// plotting area; failing that, clear of labels only; failing that, left
/// out (never drawn over another label). A label moved away from its peak
/// gets a leader line.
fn annotate<DB, XC>(
    chart: &ChartContext<DB, Cartesian2d<XC, RangedCoordf64>>,
    panel: &Panel,
    root: &DrawingArea<DB, Shift>,
    ty: &dyn Fn(f64) -> Option<f64>,
    legend_box: Option<PixelBox>,
    skyline: &[i32],
) -> Result<()>
where
    DB: DrawingBackend,
    XC: Ranged<ValueType = f64>,
{
    let area = chart.plotting_area().get_pixel_range();
    let font = 18;
    let height = font + 4;
    // Peaks on the axes, with their labels' widths.
    let mut shown = Vec::new();
    for a in &panel.annotations {
        let Some(v) = ty(a.y) else { continue };
        let (px, py) = chart.backend_coord(&(a.x, v));
        if !(area.0.contains(&px) && area.1.start <= py && py <= area.1.end) {
            // A peak off the axes (outside the x range) gets no label.
            continue;
        }
        shown.push((
            a,
            LabelRequest {
                px,
                py,
                width: text_width(root, &a.text, font),
            },
        ));
    }
    let frame = LabelFrame {
        left: area.0.start,
        right: area.0.end,
        top: area.1.start,
        height,
        skyline,
    };
    let requests: Vec<LabelRequest> = shown.iter().map(|(_, r)| *r).collect();
    for ((a, req), place) in shown
        .iter()
        .zip(place_labels(&frame, &requests, legend_box))
    {
        let (px, py, text_w) = (req.px, req.py, req.width);
        let (mark, ink, lead) = match a.colour {
            Some(i) => {
                let c = PALETTE[i % PALETTE.len()];
                // The text a shade darker than the curve, for contrast on white.
                let dark = RGBColor(
                    (c.0 as f64 * 0.7) as u8,
                    (c.1 as f64 * 0.7) as u8,
                    (c.2 as f64 * 0.7) as u8,
                );
                (c, dark, c)
            }
            None => (
                RGBColor(200, 30, 30),
                RGBColor(140, 20, 20),
                RGBColor(170, 90, 90),
            ),
        };
        root.draw(&Circle::new((px, py), 5, mark.stroke_width(2)))
            .map_err(plot_err)?;
        // No spot clear of the curves, the other labels and their leader
        // lines: the peak is marked, not labelled.
        let Some(LabelPlace { x0, y0, leader }) = place else {
            continue;
        };
        if let Some((from, to)) = leader {
            root.draw(&PathElement::new(vec![from, to], lead.stroke_width(1)))
                .map_err(plot_err)?;
        }
        let backing = Rectangle::new(
            [(x0 - 3, y0 - 1), (x0 + text_w + 3, y0 + height)],
            WHITE.mix(0.8).filled(),
        );
        root.draw(&backing).map_err(plot_err)?;
        let style = TextStyle::from((FAMILY, font).into_font()).color(&ink);
        root.draw_text(&a.text, &style, (x0, y0))
            .map_err(plot_err)?;
    }
    Ok(())
}

/// A peak to label: its pixel position and the label's width.
#[derive(Debug, Clone, Copy, PartialEq)]
pub struct LabelRequest {
    /// Peak, px.
    pub px: i32,
    /// Peak, py (down from the top).
    pub py: i32,
    /// Label width, px.
    pub width: i32,
}

/// Where a label goes: its top-left corner and, if it is not right by its
/// peak, the leader line from the peak to it.
#[derive(Debug, Clone, Copy, PartialEq)]
pub struct LabelPlace {
    /// Left, px.
    pub x0: i32,
    /// Top, px.
    pub y0: i32,
    /// Leader line, peak end first.
    pub leader: Option<((i32, i32), (i32, i32))>,
}

/// The plotting area as the labels see it: its edges, the label height, and
/// for every pixel column the highest curve pixel (smallest y) in it.
#[derive(Debug, Clone, Copy)]
pub struct LabelFrame<'a> {
    /// Left edge, px.
    pub left: i32,
    /// Right edge, px.
    pub right: i32,
    /// Top edge, px.
    pub top: i32,
    /// Label height, px.
    pub height: i32,
    /// Highest curve pixel per column (i32::MAX where none).
    pub skyline: &'a [i32],
}

/// Clearance kept around labels, px.
const LABEL_PAD: i32 = 6;

/// Place labels, strongest peak first: each in the first spot, going up
/// from its peak and then out to either side, whose box (padded) stays
/// clear of every curve, the legend, the labels already placed and their
/// leader lines, and whose own leader line crosses no label. A label with
/// no such spot is left out (None): labels never overlap a curve, each
/// other or a leader line.
pub fn place_labels(
    frame: &LabelFrame,
    peaks: &[LabelRequest],
    legend: Option<PixelBox>,
) -> Vec<Option<LabelPlace>> {
    let pad = LABEL_PAD;
    let h = frame.height;
    let mut boxes: Vec<PixelBox> = legend.into_iter().collect();
    let mut leaders: Vec<((i32, i32), (i32, i32))> = Vec::new();
    let overlaps = |a: PixelBox, b: PixelBox| {
        a.0 < b.2 + pad && a.2 + pad > b.0 && a.1 < b.3 + pad && a.3 + pad > b.1
    };
    // A segment meets a box if a point of it, every 2 px, lies in the box.
    let crosses = |(p, q): ((i32, i32), (i32, i32)), b: PixelBox| {
        let steps = ((q.0 - p.0).abs().max((q.1 - p.1).abs()) / 2).max(1);
        (0..=steps).any(|i| {
            let x = p.0 + (q.0 - p.0) * i / steps;
            let y = p.1 + (q.1 - p.1) * i / steps;
            x >= b.0 - 2 && x <= b.2 + 2 && y >= b.1 - 2 && y <= b.3 + 2
        })
    };
    peaks
        .iter()
        .map(|r| {
            let w = r.width;
            let clear = |x0: i32, y0: i32| -> Option<LabelPlace> {
                let b = (x0, y0, x0 + w, y0 + h);
                if x0 < frame.left || x0 + w > frame.right || y0 < frame.top {
                    return None;
                }
                let cols = (x0 - pad).max(frame.left)..(x0 + w + pad).min(frame.right);
                if !cols
                    .into_iter()
                    .all(|c| y0 + h + pad < frame.skyline[c as usize])
                {
                    return None;
                }
                if boxes.iter().any(|&o| overlaps(b, o)) || leaders.iter().any(|&l| crosses(l, b)) {
                    return None;
                }
                let near = y0 + h + 8 >= r.py && (x0 - r.px).abs() <= w + 16;
                let leader = (!near).then(|| {
                    let anchor_x = if x0 > r.px { x0 } else { x0 + w };
                    ((r.px, r.py - 6), (anchor_x, y0 + h))
                });
                if let Some(l) = leader {
                    if boxes.iter().any(|&o| crosses(l, o)) {
                        return None;
                    }
                }
                Some(LabelPlace { x0, y0, leader })
            };
            let mut found = None;
            'search: for shift in 0..12 {
                let mut y0 = r.py - h - 4;
                while y0 >= frame.top {
                    for x0 in [r.px + 8 + 24 * shift, r.px - 8 - w - 24 * shift] {
                        if let Some(p) = clear(x0, y0) {
                            found = Some(p);
                            break 'search;
                        }
                    }
                    y0 -= 4;
                }
            }
            if let Some(p) = found {
                boxes.push((p.x0, p.y0, p.x0 + w, p.y0 + h));
                leaders.extend(p.leader);
            }
            found
        })
        .collect()
}

#[cfg(test)]
mod tests {
    use super::*;

    /// Labels never overlap a curve, each other, the legend or a leader
    /// line: a dense random skyline, peaks crowded together; and a label
    /// with no room is left out rather than drawn over the curve.
    #[test]
    fn labels_keep_clear_of_curves_labels_and_leaders() {
        let mut state = 7u64;
        let mut rand = |n: u64| {
            state = state
                .wrapping_mul(6364136223846793005)
                .wrapping_add(1442695040888963407);
            (state >> 33) % n
        };
        let (left, right, top, bottom) = (100, 1100, 90, 700);
        for trial in 0..50 {
            let skyline: Vec<i32> = (0..=right).map(|_| 300 + rand(400) as i32).collect();
            let peaks: Vec<LabelRequest> = (0..6)
                .map(|_| {
                    let px = left + 50 + rand(900) as i32;
                    LabelRequest {
                        px,
                        py: skyline[px as usize].min(bottom),
                        width: 150 + rand(200) as i32,
                    }
                })
                .collect();
            let l = (900, 100, 1090, 160);
            let legend = Some(l);
            let frame = LabelFrame {
                left,
                right,
                top,
                height: 22,
                skyline: &skyline,
            };
            let placed = place_labels(&frame, &peaks, legend);
            let boxes: Vec<PixelBox> = placed
                .iter()
                .zip(&peaks)
                .filter_map(|(p, r)| p.map(|p| (p.x0, p.y0, p.x0 + r.width, p.y0 + 22)))
                .collect();
            assert!(!boxes.is_empty(), "trial {trial}: nothing placed");
            for (i, b) in boxes.iter().enumerate() {
                assert!(
                    b.0 >= left && b.2 <= right && b.1 >= top,
                    "trial {trial}: {b:?} off the area"
                );
                for c in b.0..b.2 {
                    assert!(
                        b.3 < skyline[c as usize],
                        "trial {trial}: label {b:?} over the curve at {c}"
                    );
                }
                assert!(
                    b.2 <= l.0 || b.0 >= l.2 || b.3 <= l.1 || b.1 >= l.3,
                    "trial {trial}: over the legend"
                );
                for o in &boxes[i + 1..] {
                    assert!(
                        b.2 <= o.0 || o.2 <= b.0 || b.3 <= o.1 || o.3 <= b.1,
                        "trial {trial}: {b:?} and {o:?}"
                    );
                }
                for (p, _) in placed.iter().zip(&peaks) {
                    if let Some(LabelPlace {
                        leader: Some((from, to)),
                        ..
                    }) = p
                    {
                        for k in 0..=20 {
                            let x = from.0 + (to.0 - from.0) * k / 20;
                            let y = from.1 + (to.1 - from.1) * k / 20;
                            let own = (x - to.0).abs() <= 2 && (y - to.1).abs() <= 2;
                            assert!(
                                own || !(x > b.0 && x < b.2 && y > b.1 && y < b.3),
                                "trial {trial}: a leader line through {b:?}"
                            );
                        }
                    }
                }
            }
        }
        // No room at all (the curve fills the area): nothing is placed.
        let full = vec![top; (right + 1) as usize];
        let frame = LabelFrame {
            left,
            right,
            top,
            height: 22,
            skyline: &full,
        };
        assert_eq!(
            place_labels(
                &frame,
                &[LabelRequest {
                    px: 500,
                    py: top,
                    width: 100
                }],
                None
            ),
            vec![None]
        );
    }

    #[test]
    fn decades() {
        assert_eq!(decade(2.78e-3), (1e-3, "10⁻³ ".to_string()));
        assert_eq!(decade(6.48e4).1, "10⁴ ");
        assert_eq!(decade(5.0).1, "");
        // 10^-310 would underflow to 0: no scaling at all.
        assert_eq!(decade(1e-310), (1.0, String::new()));
    }

    #[test]
    fn axis_ranges_are_finite_ordered_and_wide_enough() {
        let edges = [
            0.0,
            -0.0,
            1.0,
            -1.0,
            1e-310,
            1e-300,
            1e300,
            f64::MAX,
            -f64::MAX,
            f64::INFINITY,
            f64::NEG_INFINITY,
            f64::NAN,
            1e16,
            1e16 + 2.0,
        ];
        for &a in &edges {
            for &b in &edges {
                let r = axis_range(a, b);
                let m = r.start.abs().max(r.end.abs());
                assert!(r.start.is_finite() && r.end.is_finite(), "{a} {b}: {r:?}");
                assert!(r.end - r.start > 1e-9 * m && m > 0.0, "{a} {b}: {r:?}");
                assert!((r.end - r.start).is_finite(), "{a} {b}: {r:?}");
                let l = log_axis_range(a, b);
                assert!(
                    l.start > 0.0 && l.end > l.start && l.end.is_finite(),
                    "{a} {b}: {l:?}"
                );
            }
        }
        assert_eq!(axis_range(0.0, 200.0), 0.0..200.0);
        assert_eq!(log_axis_range(0.1, 200.0), 0.1..200.0);
    }

    fn panel_of(y: Vec<f64>) -> Panel {
        Panel {
            y_label: "v".into(),
            y_unit: "m/s".into(),
            y_scale: YScale::Linear,
            curves: vec![Curve {
                label: None,
                x: (0..y.len()).map(|i| i as f64).collect(),
                y,
                dashed: false,
                colour: None,
                points: false,
            }],
            annotations: vec![],
            markers: vec![],
        }
    }

    #[test]
    fn zero_and_underflowed_panels_are_reported_not_drawn() {
        assert_eq!(nothing_to_draw(&panel_of(vec![0.0, 1e-3])), None);
        assert!(nothing_to_draw(&panel_of(vec![0.0, 0.0]))
            .unwrap()
            .contains("every value is 0"));
        assert!(nothing_to_draw(&panel_of(vec![0.0, 1e-310]))
            .unwrap()
            .contains("underflowed"));
    }

    /// Every scale over values at the edges of double precision renders
    /// (the axis once underflowed to 0 and plotters' tick search spun).
    #[test]
    fn extreme_values_render_on_every_scale() {
        for y in [
            vec![1e-310, 5e-324, 0.0],
            vec![1e-308, 1e-309],
            vec![f64::MAX, 1.0],
            vec![-f64::MAX, f64::MAX],
            vec![1e16, 1e16 + 2.0],
            vec![f64::NAN, f64::INFINITY],
        ] {
            for scale in [
                YScale::Linear,
                YScale::Signed,
                YScale::Decibel,
                YScale::DecibelPower,
                YScale::RatioDecibel,
            ] {
                for (log_x, x_range) in [
                    (false, (0.0, 2.0)),
                    (true, (0.0, 2.0)),
                    (false, (1e300, 1e300)),
                ] {
                    let mut panel = panel_of(y.clone());
                    panel.y_scale = scale;
                    let fig = Figure {
                        title: "t".into(),
                        subtitle: "s".into(),
                        x_label: "x".into(),
                        x_range,
                        log_x,
                        panels: vec![panel],
                        size: (300, 200),
                    };
                    assert!(render_svg(&fig).is_ok(), "{y:?} {scale:?}");
                }
            }
        }
    }
}
