//! Heat maps of swept spectra: frequency across, speed up, level in dB as
//! colour (viridis) with a colour bar, and overlay lines (the track
//! harmonics f = n V/a). Rendered to PNG bytes with the embedded font.

use plotters::element::BitMapElement;
use plotters::prelude::*;

use super::plot::{axis_range, fitted_size, FAMILY};
use crate::{Error, Result};

/// A line drawn over the map, with a label at its upper end.
#[derive(Debug, Clone, PartialEq)]
pub struct Overlay {
    /// Label, e.g. "2 V/a".
    pub label: String,
    /// Points (frequency, speed).
    pub points: Vec<(f64, f64)>,
}

/// A heat map.
#[derive(Debug, Clone, PartialEq)]
pub struct HeatMap {
    /// Title.
    pub title: String,
    /// Second title line.
    pub subtitle: String,
    /// Bin frequencies, Hz (uniform from 0).
    pub frequency_hz: Vec<f64>,
    /// Row speeds, m/s, ascending.
    pub speeds: Vec<f64>,
    /// Levels in dB, row-major (speeds × bins).
    pub level_db: Vec<f32>,
    /// Colour-bar title with unit.
    pub level_label: String,
    /// Lines over the map.
    pub overlays: Vec<Overlay>,
    /// Pixel size.
    pub size: (u32, u32),
    /// Title of the axis across (the `frequency_hz` values).
    pub x_label: String,
    /// Title of the axis up (the `speeds` values).
    pub y_label: String,
    /// How `level_db` maps to colour.
    pub scale: Scale,
    /// The axis up is logarithmic (its values > 0).
    pub log_y: bool,
}

/// How a heat map's values map to colour.
#[derive(Debug, Clone, Copy, PartialEq, Eq, Default)]
pub enum Scale {
    /// Levels in dB: [`SPAN_DB`] below the maximum (rounded up to 10 dB).
    #[default]
    Decibels,
    /// A fraction from 0 to 1 (a probability), linearly.
    Fraction,
}

/// Levels shown below the maximum, dB.
pub const SPAN_DB: f32 = 80.0;

/// Colour of t ∈ [0, 1] on viridis (matplotlib's default map, as plotters
/// gives it: 8 control points, interpolated linearly); anything not finite
/// is the bottom colour.
pub fn viridis(t: f32) -> RGBColor {
    let t = if t.is_finite() {
        t.clamp(0.0, 1.0)
    } else {
        0.0
    };
    ViridisRGB.get_color(t)
}

fn err<E: std::fmt::Debug>(e: E) -> Error {
    Error::write("<heat map>", format!("plotting failed: {e:?}"))
}

/// Render to PNG bytes.
pub fn render_png(map: &HeatMap) -> Result<Vec<u8>> {
    super::plot::bitmap_png(map.size, |root| draw(map, root))
}

fn draw(map: &HeatMap, root: &DrawingArea<BitMapBackend, plotters::coord::Shift>) -> Result<()> {
    use plotters::style::text_anchor::{HPos, Pos, VPos};
    let (w, _) = map.size;
    let centred = Pos::new(HPos::Center, VPos::Top);
    let title_size = fitted_size(root, &map.title, 30, w);
    root.draw_text(
        &map.title,
        &TextStyle::from((FAMILY, title_size).into_font()).pos(centred),
        (w as i32 / 2, 14),
    )
    .map_err(err)?;
    let sub = TextStyle::from((FAMILY, fitted_size(root, &map.subtitle, 21, w)).into_font())
        .pos(centred)
        .color(&RGBColor(60, 60, 60));
    root.draw_text(&map.subtitle, &sub, (w as i32 / 2, 54))
        .map_err(err)?;
    let (_, body) = root.split_vertically(88);
    let (main, bar) = body.split_horizontally(w - 170);

    // Both axes through plot::axis_range: finite, ordered, never
    // degenerate, whatever the values (plotters' ticks spin otherwise).
    let x_axis = axis_range(
        map.frequency_hz.first().copied().unwrap_or(0.0),
        map.frequency_hz.last().copied().unwrap_or(1.0),
    );
    let (x0, fmax) = (x_axis.start, x_axis.end);
    // A logarithmic axis up is drawn in log10 of its values, labelled with
    // the values.
    let up = |v: f64| if map.log_y { v.log10() } else { v };
    let rows: Vec<f64> = map.speeds.iter().map(|&v| up(v)).collect();
    let y_axis = match (rows.first(), rows.last()) {
        (Some(&a), Some(&b)) if b > a => axis_range(a, b),
        (Some(&a), _) if map.log_y => axis_range(a - 0.02, a + 0.02),
        (Some(&a), _) => axis_range(a * 0.95, a * 1.05),
        _ => 0.0..1.0,
    };
    let (vmin, vmax) = (y_axis.start, y_axis.end);
    let top = map
        .level_db
        .iter()
        .cloned()
        .filter(|x| x.is_finite())
        .fold(f32::MIN, f32::max);
    let nothing = top == f32::MIN;
    let (bottom, span) = match map.scale {
        Scale::Decibels if nothing => (-SPAN_DB, SPAN_DB),
        Scale::Decibels => ((top / 10.0).ceil() * 10.0 - SPAN_DB, SPAN_DB),
        Scale::Fraction => (0.0, 1.0),
    };
    let top = bottom + span;

    let mut chart = ChartBuilder::on(&main)
        .margin_left(20)
        .margin_right(20)
        .margin_bottom(16)
        .x_label_area_size(70)
        .y_label_area_size(100)
        .build_cartesian_2d(x0..fmax, vmin..vmax)
        .map_err(err)?;
    chart
        .configure_mesh()
        .disable_mesh()
        .x_desc(&map.x_label)
        .y_desc(&map.y_label)
        .x_label_formatter(&|v| super::plot::tick(*v))
        .y_label_formatter(&|v| {
            if map.log_y {
                significant(10f64.powf(*v), 3)
            } else {
                super::plot::tick(*v)
            }
        })
        .label_style((FAMILY, 20))
        .axis_desc_style((FAMILY, 23))
        .draw()
        .map_err(err)?;

    // The raster, one pixel at a time: nearest bin across, nearest speed up.
    let (xr, yr) = chart.plotting_area().get_pixel_range();
    let (pw, ph) = (
        (xr.end - xr.start).max(1) as u32,
        (yr.end - yr.start).max(1) as u32,
    );
    let n_bins = map.frequency_hz.len().max(1);
    let df = (fmax - x0) / (n_bins.max(2) - 1) as f64;
    let mut raster = vec![0u8; (pw * ph * 3) as usize];
    for py in 0..ph {
        let v = vmax - (py as f64 + 0.5) / ph as f64 * (vmax - vmin);
        let row = nearest(&rows, v);
        for px in 0..pw {
            let f = (px as f64 + 0.5) / pw as f64 * (fmax - x0);
            let bin = ((f / df).round() as usize).min(n_bins - 1);
            let level = map
                .level_db
                .get(row * n_bins + bin)
                .copied()
                .unwrap_or(f32::NEG_INFINITY);
            let c = viridis((level - bottom) / span);
            let i = ((py * pw + px) * 3) as usize;
            raster[i..i + 3].copy_from_slice(&[c.0, c.1, c.2]);
        }
    }
    // The buffer is exactly pw × ph × 3 bytes, as the element requires.
    let image = BitMapElement::with_owned_buffer((x0, vmax), (pw, ph), raster)
        .ok_or_else(|| err("raster size"))?;
    chart.draw_series(std::iter::once(image)).map_err(err)?;
    if nothing {
        // Every level is -inf: the field is zero or has underflowed.
        let style = TextStyle::from((FAMILY, 24).into_font())
            .pos(Pos::new(HPos::Center, VPos::Center))
            .color(&WHITE);
        root.draw_text(
            "every level is zero or underflowed: nothing to draw",
            &style,
            ((xr.start + xr.end) / 2, (yr.start + yr.end) / 2),
        )
        .map_err(err)?;
    }

    // Labels already placed (their boxes), so that a label near another
    // moves down below it.
    let mut placed: Vec<(i32, i32, i32, i32)> = Vec::new();
    for o in &map.overlays {
        let pts: Vec<(f64, f64)> = o
            .points
            .iter()
            .map(|&(f, v)| (f, up(v)))
            .filter(|&(f, v)| f <= fmax && v.is_finite())
            .collect();
        if pts.len() < 2 {
            continue;
        }
        chart
            .draw_series(DashedLineSeries::new(
                pts.clone(),
                8,
                6,
                WHITE.mix(0.8).stroke_width(1),
            ))
            .map_err(err)?;
        let (f, v) = pts[pts.len() - 1];
        let (px, py) = chart.backend_coord(&(f, v));
        let style = TextStyle::from((FAMILY, 18).into_font())
            .color(&WHITE)
            .pos(Pos::new(HPos::Right, VPos::Top));
        let (tw, th) = root.estimate_text_size(&o.label, &style).map_err(err)?;
        let (tw, th) = (tw as i32, th as i32);
        let (x1, mut y0) = (px - 4, py + 4);
        while placed
            .iter()
            .any(|&(a, b, c, d)| x1 - tw < c && x1 > a && y0 < d + 2 && y0 + th + 2 > b)
        {
            y0 += th + 4;
        }
        placed.push((x1 - tw, y0, x1, y0 + th));
        // A dark backdrop keeps the white label legible on any colour.
        root.draw(&Rectangle::new(
            [(x1 - tw - 3, y0 - 2), (x1 + 3, y0 + th + 2)],
            BLACK.mix(0.55).filled(),
        ))
        .map_err(err)?;
        root.draw_text(&o.label, &style, (x1, y0)).map_err(err)?;
    }

    // Colour bar.
    let mut cb = ChartBuilder::on(&bar)
        .margin_top(6)
        .margin_bottom(86)
        .margin_right(80)
        .y_label_area_size(0)
        .right_y_label_area_size(60)
        .build_cartesian_2d(0.0..1.0, axis_range(bottom as f64, top as f64))
        .map_err(err)?;
    cb.configure_mesh()
        .disable_mesh()
        .disable_x_axis()
        .y_labels(9)
        .y_label_formatter(&|v| super::plot::tick(*v))
        .label_style((FAMILY, 18))
        .draw()
        .map_err(err)?;
    let steps = 160;
    cb.draw_series((0..steps).map(|i| {
        let lo = bottom as f64 + i as f64 / steps as f64 * span as f64;
        let hi = lo + span as f64 / steps as f64;
        Rectangle::new(
            [(0.0, lo), (1.0, hi)],
            viridis(i as f32 / steps as f32).filled(),
        )
    }))
    .map_err(err)?;
    let (bx, by) = cb.plotting_area().get_pixel_range();
    let label = TextStyle::from((FAMILY, 20).into_font())
        .transform(FontTransform::Rotate270)
        .pos(Pos::new(HPos::Center, VPos::Top));
    root.draw_text(
        &map.level_label,
        &label,
        (bx.end + 62, (by.start + by.end) / 2),
    )
    .map_err(err)?;
    Ok(())
}

/// `x` to `digits` significant digits, without trailing zeros (316.2 → "316").
fn significant(x: f64, digits: i32) -> String {
    if !(x.is_finite() && x > 0.0) {
        return super::plot::tick(x);
    }
    let decimals = (digits - 1 - x.log10().floor() as i32).max(0) as usize;
    let s = format!("{x:.decimals$}");
    if s.contains('.') {
        s.trim_end_matches('0').trim_end_matches('.').to_string()
    } else {
        s
    }
}

/// Index of the value in ascending `xs` nearest to `x`.
fn nearest(xs: &[f64], x: f64) -> usize {
    match xs.binary_search_by(|p| p.total_cmp(&x)) {
        Ok(i) => i,
        Err(0) => 0,
        Err(i) if i >= xs.len() => xs.len().saturating_sub(1),
        Err(i) => {
            if x - xs[i - 1] <= xs[i] - x {
                i - 1
            } else {
                i
            }
        }
    }
}

#[cfg(test)]
mod tests {
    use super::*;

    /// No finite (or non-finite) axis or level can hang the raster, the
    /// ticks or the colour bar; a map with no finite level says so.
    #[test]
    fn extreme_maps_render() {
        let map = |frequency_hz: Vec<f64>, speeds: Vec<f64>, level: f32| {
            let level_db = vec![level; frequency_hz.len() * speeds.len()];
            HeatMap {
                title: "t".into(),
                subtitle: "s".into(),
                frequency_hz,
                speeds,
                level_db,
                level_label: "dB".into(),
                overlays: vec![],
                size: (600, 400),
                x_label: "x".into(),
                y_label: "y".into(),
                scale: Scale::Decibels,
                log_y: false,
            }
        };
        for (f, v) in [
            (vec![0.0, 100.0], vec![1.0, 2.0]),
            (vec![1e300, 1e300], vec![1e308]),
            (vec![0.0], vec![5e-324, 1e-310]),
            (vec![], vec![]),
            (vec![f64::MAX, -f64::MAX], vec![f64::INFINITY, f64::NAN]),
        ] {
            for level in [
                0.0,
                -6000.0,
                f32::NEG_INFINITY,
                f32::NAN,
                f32::MAX,
                f32::MIN,
            ] {
                assert!(
                    render_png(&map(f.clone(), v.clone(), level)).is_ok(),
                    "{f:?} {v:?} {level}"
                );
                // A probability on a logarithmic axis up (negative and zero
                // values have no logarithm).
                let mut m = map(f.clone(), v.clone(), level);
                m.scale = Scale::Fraction;
                m.log_y = true;
                assert!(render_png(&m).is_ok(), "fraction, log: {f:?} {v:?} {level}");
            }
        }
    }

    #[test]
    fn log_axis_labels_have_three_significant_digits() {
        assert_eq!(significant(316.227766, 3), "316");
        assert_eq!(significant(31.6227766, 3), "31.6");
        assert_eq!(significant(1000.0, 3), "1000");
        assert_eq!(significant(0.0316227766, 3), "0.0316");
        assert_eq!(significant(10.0, 3), "10");
    }

    #[test]
    fn colour_map_ends_and_nearest_rows() {
        assert_eq!(viridis(0.0), RGBColor(68, 1, 84));
        assert_eq!(viridis(1.0), RGBColor(254, 232, 37));
        assert_eq!(viridis(f32::NAN), viridis(0.0));
        let xs = [1.0, 2.0, 4.0];
        assert_eq!(
            [
                nearest(&xs, 0.0),
                nearest(&xs, 1.4),
                nearest(&xs, 3.1),
                nearest(&xs, 9.0)
            ],
            [0, 0, 2, 2]
        );
    }
}
