//! Line plots of spectra, rendered to PNG bytes with plotters. Text comes
//! from DejaVu Sans embedded in the binary (no system fonts are assumed).
//!
//! [`LinePlot`] is the data of a plot (titles, axis titles with units,
//! curves, annotated peaks); [`render_png`] is a pure function of it.

use std::sync::Once;

use plotters::coord::Shift;
use plotters::prelude::*;
use plotters::style::text_anchor::{HPos, Pos, VPos};
use plotters::style::{register_font, FontStyle};

use crate::{Error, Result};

/// DejaVu Sans 2.37 (Bitstream Vera licence, see assets/fonts/LICENSE-DejaVu.txt).
static FONT: &[u8] = include_bytes!("../../assets/fonts/DejaVuSans.ttf");
/// The family name plotters looks the embedded font up by.
pub const FAMILY: &str = "sans-serif";

fn register() {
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
    /// Ordinates, in the unit of the y axis before scaling.
    pub y: Vec<f64>,
    /// Drawn dashed.
    pub dashed: bool,
}

/// A labelled point (a peak).
#[derive(Debug, Clone, PartialEq)]
pub struct Annotation {
    /// Abscissa.
    pub x: f64,
    /// Ordinate (unscaled).
    pub y: f64,
    /// Text.
    pub text: String,
}

/// A plot: everything that is drawn.
#[derive(Debug, Clone, PartialEq)]
pub struct LinePlot {
    /// First title line (what is plotted).
    pub title: String,
    /// Second title line (vehicle, ground, speed, range …).
    pub subtitle: String,
    /// x axis title with unit.
    pub x_label: String,
    /// y axis quantity (the unit goes in `y_unit`, after the power of ten).
    pub y_label: String,
    /// y unit, e.g. "(m/s)/Hz".
    pub y_unit: String,
    /// x range.
    pub x_range: (f64, f64),
    /// Curves.
    pub curves: Vec<Curve>,
    /// Peak labels.
    pub annotations: Vec<Annotation>,
    /// Pixel size.
    pub size: (u32, u32),
}

/// Default size: readable at journal-column print size.
pub const SIZE: (u32, u32) = (1200, 800);

/// The power of ten that brings `max` into [1, 10), and its label (10⁻³).
fn decade(max: f64) -> (f64, String) {
    let e = if max > 0.0 && max.is_finite() {
        max.log10().floor() as i32
    } else {
        0
    };
    let sup: String = e
        .to_string()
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
        .collect();
    (
        10f64.powi(e),
        if e == 0 {
            String::new()
        } else {
            format!("10{sup} ")
        },
    )
}

fn plot_err<E: std::fmt::Debug>(e: E) -> Error {
    Error::Write {
        path: "<plot>".into(),
        message: format!("plotting failed: {e:?}"),
    }
}

/// Render to PNG bytes.
pub fn render_png(plot: &LinePlot) -> Result<Vec<u8>> {
    register();
    let (w, h) = plot.size;
    let mut buf = vec![255u8; (w * h * 3) as usize];
    {
        let root = BitMapBackend::with_buffer(&mut buf, (w, h)).into_drawing_area();
        draw(plot, &root)?;
        root.present().map_err(plot_err)?;
    }
    let mut png = Vec::new();
    image::codecs::png::PngEncoder::new(&mut png)
        .write_image(&buf, w, h, image::ColorType::Rgb8)
        .map_err(plot_err)?;
    Ok(png)
}

use image::ImageEncoder;

const PALETTE: [RGBColor; 4] = [
    RGBColor(0, 90, 170),
    RGBColor(200, 60, 20),
    RGBColor(30, 130, 60),
    RGBColor(120, 60, 160),
];

fn draw<DB: DrawingBackend>(plot: &LinePlot, root: &DrawingArea<DB, Shift>) -> Result<()> {
    root.fill(&WHITE).map_err(plot_err)?;
    let (w, _) = plot.size;
    let title_style =
        TextStyle::from((FAMILY, 30).into_font()).pos(Pos::new(HPos::Center, VPos::Top));
    let sub_style = TextStyle::from((FAMILY, 21).into_font())
        .pos(Pos::new(HPos::Center, VPos::Top))
        .color(&RGBColor(60, 60, 60));
    root.draw_text(&plot.title, &title_style, (w as i32 / 2, 14))
        .map_err(plot_err)?;
    root.draw_text(&plot.subtitle, &sub_style, (w as i32 / 2, 54))
        .map_err(plot_err)?;
    let (_, body) = root.split_vertically(88);

    let ymax = plot
        .curves
        .iter()
        .flat_map(|c| c.y.iter())
        .cloned()
        .fold(0.0, f64::max);
    let (scale, prefix) = decade(ymax);
    let top = if ymax > 0.0 { ymax / scale * 1.18 } else { 1.0 };
    let mut chart = ChartBuilder::on(&body)
        .margin_left(20)
        .margin_right(40)
        .margin_bottom(16)
        .x_label_area_size(70)
        .y_label_area_size(100)
        .build_cartesian_2d(plot.x_range.0..plot.x_range.1, 0.0..top)
        .map_err(plot_err)?;
    chart
        .configure_mesh()
        .x_desc(&plot.x_label)
        .y_desc(format!("{} ({prefix}{})", plot.y_label, plot.y_unit))
        .label_style((FAMILY, 20))
        .axis_desc_style((FAMILY, 23))
        .x_labels(11)
        .y_labels(8)
        .x_label_formatter(&|v| format!("{v:.0}"))
        .y_label_formatter(&|v| format!("{v:.1}"))
        .light_line_style(RGBColor(235, 235, 235))
        .bold_line_style(RGBColor(205, 205, 205))
        .draw()
        .map_err(plot_err)?;

    for (i, c) in plot.curves.iter().enumerate() {
        let color = PALETTE[i % PALETTE.len()];
        let pts = c.x.iter().zip(&c.y).map(|(&x, &y)| (x, y / scale));
        let style = color.stroke_width(2);
        let series = if c.dashed {
            chart
                .draw_series(DashedLineSeries::new(pts, 10, 6, style))
                .map_err(plot_err)?
        } else {
            chart
                .draw_series(LineSeries::new(pts, style))
                .map_err(plot_err)?
        };
        if let Some(label) = &c.label {
            series.label(label.as_str()).legend(move |(x, y)| {
                PathElement::new(vec![(x, y), (x + 30, y)], color.stroke_width(3))
            });
        }
    }
    if plot.curves.iter().any(|c| c.label.is_some()) {
        chart
            .configure_series_labels()
            .label_font((FAMILY, 20))
            .background_style(WHITE.mix(0.9))
            .border_style(BLACK)
            .position(SeriesLabelPosition::UpperRight)
            .draw()
            .map_err(plot_err)?;
    }

    // Peak labels: tried right then left of their marker, moved up until
    // they overlap neither an earlier label nor a curve, kept inside the
    // plotting area; a label moved away from its peak gets a leader line.
    let area = chart.plotting_area().get_pixel_range();
    let mut skyline = vec![i32::MAX; (area.0.end.max(0) + 1) as usize];
    for c in &plot.curves {
        let mut prev: Option<(i32, i32)> = None;
        for (&x, &y) in c.x.iter().zip(&c.y) {
            let (px, py) = chart.backend_coord(&(x, y / scale));
            let (lo, hi) = match prev {
                Some((qx, _)) => (qx.min(px), qx.max(px)),
                None => (px, px),
            };
            let top = prev.map_or(py, |(_, qy)| qy.min(py));
            for col in lo.max(0)..=hi.min(area.0.end) {
                let cell = &mut skyline[col as usize];
                *cell = (*cell).min(top);
            }
            prev = Some((px, py));
        }
    }
    let font = 18;
    let height = font + 4;
    const PAD: i32 = 6;
    let mut taken: Vec<(i32, i32, i32, i32)> = Vec::new();
    for a in &plot.annotations {
        let (px, py) = chart.backend_coord(&(a.x, a.y / scale));
        let text_w = (a.text.chars().count() as f64 * font as f64 * 0.56) as i32;
        let free = |x0: i32, y0: i32| {
            let clear_of_labels = !taken
                .iter()
                .any(|&(l, t, r, b)| x0 < r && x0 + text_w > l && y0 < b && y0 + height > t);
            let cols = (x0 - PAD).max(area.0.start)..(x0 + text_w + PAD).min(area.0.end);
            let clear_of_curves = cols
                .into_iter()
                .all(|c| y0 + height + PAD < skyline[c as usize]);
            clear_of_labels && clear_of_curves && x0 >= area.0.start && x0 + text_w <= area.0.end
        };
        let mut placed = None;
        let mut y0 = py - height - 4;
        while placed.is_none() && y0 >= area.1.start {
            for x0 in [px + 8, px - 8 - text_w] {
                if free(x0, y0) {
                    placed = Some((x0, y0));
                    break;
                }
            }
            y0 -= 4;
        }
        let (x0, y0) = placed.unwrap_or((px + 8, area.1.start));
        taken.push((x0, y0, x0 + text_w, y0 + height));
        if y0 + height + 8 < py {
            let anchor_x = if x0 > px { x0 } else { x0 + text_w };
            root.draw(&PathElement::new(
                vec![(px, py - 6), (anchor_x, y0 + height)],
                RGBColor(170, 90, 90).stroke_width(1),
            ))
            .map_err(plot_err)?;
        }
        root.draw(&Circle::new(
            (px, py),
            5,
            RGBColor(200, 30, 30).stroke_width(2),
        ))
        .map_err(plot_err)?;
        let style = TextStyle::from((FAMILY, font).into_font()).color(&RGBColor(140, 20, 20));
        root.draw_text(&a.text, &style, (x0, y0))
            .map_err(plot_err)?;
    }
    Ok(())
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn decades() {
        assert_eq!(decade(2.78e-3), (1e-3, "10⁻³ ".to_string()));
        assert_eq!(decade(6.48e4).1, "10⁴ ");
        assert_eq!(decade(5.0).1, "");
    }
}
