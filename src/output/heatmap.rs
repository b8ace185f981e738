//! Heat maps of swept spectra: frequency across, speed up, level in dB as
//! colour (viridis) with a colour bar, and overlay lines (the track
//! harmonics f = n V/a). Rendered to PNG bytes with the embedded font.

use plotters::element::BitMapElement;
use plotters::prelude::*;
use rayon::prelude::*;

use super::plot::{axis_range, draw_subtitle, fitted_size, FAMILY};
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
    let mut rows = InMemory {
        level_db: &map.level_db,
        n_bins: map.frequency_hz.len().max(1),
    };
    render_png_from(map, &mut rows)
}

/// Render to PNG bytes with the levels read one row at a time from `rows`
/// (`map.level_db` is not read): the same bytes as [`render_png`] of the
/// map holding those levels, without holding them all. The raster reads
/// only the rows some pixel row shows, each once, from the top down
/// (descending speed).
pub fn render_png_from(map: &HeatMap, rows: &mut dyn LevelRows) -> Result<Vec<u8>> {
    super::plot::bitmap_png(map.size, |root| draw(map, rows, root))
}

/// A heat map's levels, row by row (rows in the order of `HeatMap::speeds`,
/// each of `frequency_hz.len()` bins), for [`render_png_from`].
pub trait LevelRows {
    /// The largest finite level of all rows; `f32::MIN` when there is none.
    fn top(&self) -> f32;
    /// The levels of row `i`; a row shorter than the bins is drawn with
    /// the missing bins at the floor colour.
    fn row(&mut self, i: usize) -> Result<&[f32]>;
}

/// The rows of a map's own `level_db`.
struct InMemory<'a> {
    level_db: &'a [f32],
    n_bins: usize,
}

impl LevelRows for InMemory<'_> {
    fn top(&self) -> f32 {
        largest_finite(self.level_db)
    }

    fn row(&mut self, i: usize) -> Result<&[f32]> {
        let start = i.saturating_mul(self.n_bins).min(self.level_db.len());
        let end = start.saturating_add(self.n_bins).min(self.level_db.len());
        Ok(&self.level_db[start..end])
    }
}

/// `(20.0 * m.log10()) as f32`, bit for bit, for the heat maps' 1200
/// levels a row: 20·log10 m by fdlibm's `log` (its reduction to [√½, √2)
/// and polynomial, without branches, four values at once in a vector where
/// the processor has AVX2) times 1/ln 10, within a few ulps of libm's
/// value; where that is within 1e-12 relative (plus 1e-12 dB) of a point
/// halfway between two f32, so that the two could round apart (about one
/// value in 10^5), and for m not a positive normal finite number, libm's
/// own. `out` as long as `m`.
pub fn levels_db(m: &[f64], out: &mut [f32]) {
    assert_eq!(m.len(), out.len(), "levels_db: lengths");
    #[cfg(target_arch = "x86_64")]
    if std::arch::is_x86_feature_detected!("avx2") {
        // SAFETY: AVX2 is present, checked just above.
        return unsafe { levels_db_avx2(m, out) };
    }
    levels_db_lanes(m, out);
}

/// [`levels_db`] compiled for AVX2.
///
/// # Safety
/// The processor must support AVX2.
#[cfg(target_arch = "x86_64")]
#[target_feature(enable = "avx2")]
unsafe fn levels_db_avx2(m: &[f64], out: &mut [f32]) {
    levels_db_lanes(m, out);
}

/// libm's level. Not inlined: LLVM takes `log10` for a pure function and,
/// inlined, computed it in every lane and selected.
#[cold]
#[inline(never)]
fn libm_level(m: f64) -> f32 {
    (20.0 * m.log10()) as f32
}

#[inline(always)]
fn levels_db_lanes(m: &[f64], out: &mut [f32]) {
    let libm = libm_level;
    let mut chunks = m.chunks_exact(4);
    let mut outs = out.chunks_exact_mut(4);
    for (c, o) in (&mut chunks).zip(&mut outs) {
        let c: [f64; 4] = [c[0], c[1], c[2], c[3]];
        let (level, sure) = level_db_lanes(c);
        for l in 0..4 {
            o[l] = if sure[l] { level[l] } else { libm(c[l]) };
        }
    }
    for (&v, o) in chunks.remainder().iter().zip(outs.into_remainder()) {
        let (level, sure) = level_db_lanes([v]);
        *o = if sure[0] { level[0] } else { libm(v) };
    }
}

/// The level of each lane by fdlibm's `log` (`e_log.c` without its
/// branches for zero, subnormals, infinity and NaN), and whether it is
/// libm's for certain (false also where m is not positive, normal and
/// finite).
#[inline(always)]
#[allow(clippy::excessive_precision)] // fdlibm's constants as it prints them
fn level_db_lanes<const N: usize>(m: [f64; N]) -> ([f32; N], [bool; N]) {
    const LN2_HI: f64 = 6.93147180369123816490e-01;
    const LN2_LO: f64 = 1.90821492927058770002e-10;
    const LG: [f64; 7] = [
        6.666666666666735130e-01,
        3.999999999940941908e-01,
        2.857142874366239149e-01,
        2.222219843214978396e-01,
        1.818357216161805012e-01,
        1.531383769920937332e-01,
        1.479819860511658591e-01,
    ];
    let mut level = [0.0f32; N];
    let mut sure = [false; N];
    for l in 0..N {
        let bits = m[l].to_bits();
        let mantissa = f64::from_bits((bits & 0x000f_ffff_ffff_ffff) | 0x3ff0_0000_0000_0000);
        // The mantissa into [√½, √2): halved (and the exponent one up)
        // above √2, by masks (no branch).
        let up = 0u64.wrapping_sub(u64::from(mantissa > std::f64::consts::SQRT_2));
        let x = f64::from_bits((mantissa.to_bits() & !up) | ((0.5 * mantissa).to_bits() & up));
        let k = ((bits >> 52) as i64 - 1023) as f64 + f64::from_bits(1f64.to_bits() & up);
        let f = x - 1.0;
        let s = f / (2.0 + f);
        let z = s * s;
        let w = z * z;
        let t1 = w * (LG[1] + w * (LG[3] + w * LG[5]));
        let t2 = z * (LG[0] + w * (LG[2] + w * (LG[4] + w * LG[6])));
        let r = t2 + t1;
        let hfsq = 0.5 * f * f;
        let ln = k * LN2_HI - ((hfsq - (s * (hfsq + r) + k * LN2_LO)) - f);
        let a = 20.0 * ln * std::f64::consts::LOG10_E;
        let slack = a.abs() * 1e-12 + 1e-12;
        let (low, high) = ((a - slack) as f32, (a + slack) as f32);
        level[l] = low;
        sure[l] = low == high && m[l] >= f64::MIN_POSITIVE && m[l] < f64::INFINITY;
    }
    (level, sure)
}

/// The largest finite value, `f32::MIN` when there is none (the colour
/// scale's top; the fold of any order of the same values gives the same).
pub fn largest_finite(levels: &[f32]) -> f32 {
    levels
        .iter()
        .cloned()
        .filter(|x| x.is_finite())
        .fold(f32::MIN, f32::max)
}

fn draw(
    map: &HeatMap,
    levels: &mut dyn LevelRows,
    root: &DrawingArea<BitMapBackend, plotters::coord::Shift>,
) -> Result<()> {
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
    draw_subtitle(root, &map.subtitle, w).map_err(err)?;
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
    let top = levels.top();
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

    let (xr, yr) = chart.plotting_area().get_pixel_range();
    let (pw, ph) = (
        (xr.end - xr.start).max(1) as u32,
        (yr.end - yr.start).max(1) as u32,
    );
    let raster = raster(
        (pw, ph),
        (x0, fmax),
        (vmin, vmax),
        map.frequency_hz.len(),
        &rows,
        levels,
        (bottom, span),
    )?;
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

/// The plot area's pixels, RGB row by row (`pw` × `ph` × 3 bytes): each
/// pixel the colour of the nearest bin across and the nearest row up
/// (`rows`, the rows' positions on the axis up, ascending). Where the map
/// has more rows or bins than the area has pixels, the rows and bins
/// between two pixels' centres are not drawn (nearest neighbour, no
/// pooling). A pixel row showing the same map row as the one above is a
/// copy of it, so each map row's colours are computed once.
fn raster(
    (pw, ph): (u32, u32),
    (x0, fmax): (f64, f64),
    (vmin, vmax): (f64, f64),
    n_freq: usize,
    rows: &[f64],
    levels: &mut dyn LevelRows,
    (bottom, span): (f32, f32),
) -> Result<Vec<u8>> {
    let (pw, ph) = (pw as usize, ph as usize);
    let n_bins = n_freq.max(1);
    let df = (fmax - x0) / (n_bins.max(2) - 1) as f64;
    // The bin of each pixel column: the same for every pixel row.
    let bins: Vec<usize> = (0..pw)
        .map(|px| {
            let f = (px as f64 + 0.5) / pw as f64 * (fmax - x0);
            ((f / df).round() as usize).min(n_bins - 1)
        })
        .collect();
    let line = pw * 3;
    // The levels of each pixel row that shows another map row than the one
    // above (read in order, one row at a time); the others copy that one.
    let mut shown: Option<usize> = None;
    let mut own: Vec<Option<Vec<f32>>> = Vec::with_capacity(ph);
    for py in 0..ph {
        let v = vmax - (py as f64 + 0.5) / ph as f64 * (vmax - vmin);
        let row = nearest(rows, v);
        if shown == Some(row) {
            own.push(None);
            continue;
        }
        shown = Some(row);
        let values = levels.row(row)?;
        own.push(Some(
            bins.iter()
                .map(|&bin| values.get(bin).copied().unwrap_or(f32::NEG_INFINITY))
                .collect(),
        ));
    }
    // The colours, pixel rows in parallel (the thread pool in force).
    let mut raster = vec![0u8; line * ph];
    raster
        .par_chunks_mut(line)
        .zip(own.par_iter())
        .for_each(|(pixels, levels)| {
            for (px, &level) in levels.iter().flatten().enumerate() {
                pixels[px * 3..px * 3 + 3].copy_from_slice(&viridis_bytes((level - bottom) / span));
            }
        });
    for (py, levels) in own.iter().enumerate().skip(1) {
        if levels.is_none() {
            raster.copy_within((py - 1) * line..py * line, py * line);
        }
    }
    Ok(raster)
}

/// Viridis's 8 control points, as plotters 0.3.7 has them
/// (`colormaps::ViridisRGB`).
const VIRIDIS: [[u8; 3]; 8] = [
    [68, 1, 84],
    [70, 50, 127],
    [54, 92, 141],
    [39, 127, 143],
    [31, 162, 136],
    [74, 194, 110],
    [160, 219, 57],
    [254, 232, 37],
];

/// [`viridis`] computed in place, bit for bit the same bytes: plotters'
/// interpolation (`(1 − r)·upper + r·lower`, r = ⌈7t⌉ − 7t, in f32, rounded
/// half away from zero) without its generic casts and libm calls, for the
/// raster's million pixels.
#[inline]
fn viridis_bytes(t: f32) -> [u8; 3] {
    // As `viridis`: NaN and ±inf are the bottom, the rest clamped to [0, 1].
    let t = if t.is_finite() {
        t.clamp(0.0, 1.0)
    } else {
        0.0
    };
    let x = t * 7.0;
    // x in [0, 7]: truncation is the floor, and ceil is one more unless x
    // is whole.
    let lower = x as usize;
    let upper = lower + usize::from(x > lower as f32);
    let ceil = upper as f32;
    let r = ceil - x;
    let (a, b) = (VIRIDIS[upper], VIRIDIS[lower]);
    let channel = |k: usize| {
        let y = (1.0 - r) * f32::from(a[k]) + r * f32::from(b[k]);
        // y in [0, 255]: y minus its truncation is exact, so this is
        // `f32::round` (half away from zero).
        let whole = y as u32;
        (whole + u32::from(y - whole as f32 >= 0.5)) as u8
    };
    [channel(0), channel(1), channel(2)]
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
    /// One level by [`levels_db`].
    fn level_db(m: f64) -> f32 {
        let mut out = [0.0];
        levels_db(&[m], &mut out);
        out[0]
    }

    /// The level of one lane, None where it goes to libm.
    fn level_db_near(m: f64) -> Option<f32> {
        let (level, sure) = level_db_lanes([m]);
        sure[0].then_some(level[0])
    }

    /// `levels_db` is libm's level rounded to f32, bit for bit: over 22
    /// decades of |v_z| at random, at whole and half decibels, and at the
    /// f64 values nearest the midpoints between neighbouring f32 levels
    /// (where the slack sends it to libm), and at the edges.
    #[test]
    fn level_db_is_libm_s_level() {
        let libm = |m: f64| (20.0 * m.log10()) as f32;
        use rand::{Rng, SeedableRng};
        let mut rng = rand_chacha::ChaCha8Rng::seed_from_u64(3);
        let mut rand = || rng.gen::<f64>();
        let mut ms: Vec<f64> = (0..300_000)
            .map(|_| 10f64.powf(-300.0 + 310.0 * rand()))
            .collect();
        ms.extend((-600..=200).map(|d| 10f64.powf(d as f64 / 40.0)));
        let random = ms.len();
        let fallbacks = ms.iter().filter(|&&m| level_db_near(m).is_none()).count();
        assert!(
            fallbacks * 10_000 < random,
            "{fallbacks} of {random} by libm"
        );
        let mut at_midpoints = 0;
        for _ in 0..20_000 {
            let v = (-400.0 + 500.0 * rand()) as f32;
            let next = f32::from_bits(v.to_bits() + 1);
            let m = 10f64.powf(0.5 * (v as f64 + next as f64) / 20.0);
            for m in [m, m.next_down(), m.next_up()] {
                at_midpoints += usize::from(level_db_near(m).is_none());
                ms.push(m);
            }
        }
        // The midpoints do go to libm.
        assert!(at_midpoints > 50_000, "{at_midpoints}");
        ms.extend([1.0, 0.5, 2.0, 1e-300, f64::MIN_POSITIVE, 1e300, f64::MAX]);
        ms.extend([0.0, 1e-310, f64::INFINITY, f64::NAN]);
        for m in &ms {
            assert_eq!(level_db(*m).to_bits(), libm(*m).to_bits(), "{m:e}");
        }
        // Four at a time (and a remainder), as one at a time.
        let mut out = vec![0.0; ms.len()];
        levels_db(&ms, &mut out);
        assert!(ms
            .iter()
            .zip(&out)
            .all(|(&m, o)| o.to_bits() == libm(m).to_bits()));
        // The sure levels are those of the true 20·log10 m, to f32's 2^-24.
        for m in [1e-250, 3.7e-9, 0.9, 1.7, 42.0, 1e200] {
            let a = level_db_near(m).unwrap() as f64;
            let b = 20.0 * m.log10();
            // (a is rounded to f32 here: 2^-24 relative.)
            assert!((a - b).abs() <= 6e-8 * b.abs(), "{m}: {a} {b}");
        }
    }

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

    /// plotters' colour of `t` as bytes (the oracle of `viridis_bytes`).
    fn plotters_bytes(t: f32) -> [u8; 3] {
        let c = viridis(t);
        [c.0, c.1, c.2]
    }

    /// The raster's colours are plotters' viridis byte for byte: every
    /// 101st f32 from 0 to 1 (10.5 million values, all 7 segments and
    /// every rounding boundary's neighbourhood many times), the control
    /// points and their neighbours, and what lies outside [0, 1].
    /// `every_f32_in_0_1_is_plotters_colour` (ignored: 9.5 min in the test
    /// profile on the loaded 2-core machine) checks all 1.07e9 of them
    /// (passed, 2026-12-23).
    #[test]
    fn fast_colours_are_plotters_colours() {
        for bits in (0..=1f32.to_bits()).step_by(101) {
            let t = f32::from_bits(bits);
            assert_eq!(viridis_bytes(t), plotters_bytes(t), "{t:e}");
        }
        for k in 0..=7 {
            let t = k as f32 / 7.0;
            for t in [t, t.next_up(), t.next_down()] {
                assert_eq!(viridis_bytes(t), plotters_bytes(t), "{t:e}");
            }
        }
        for t in [
            -0.0,
            -1e-30,
            -5.0,
            1.0f32.next_up(),
            3.0,
            f32::MAX,
            f32::MIN,
            f32::INFINITY,
            f32::NEG_INFINITY,
            f32::NAN,
            f32::MIN_POSITIVE / 2.0,
        ] {
            assert_eq!(viridis_bytes(t), plotters_bytes(t), "{t:e}");
        }
        // Half-way between control points 3 (39, 127, 143) and 4 (31, 162,
        // 136): 35, 144.5 and 139.5, rounded half away from zero.
        assert_eq!(viridis_bytes(0.5), [35, 145, 140]);
    }

    #[test]
    #[ignore = "every f32 in [0, 1]: 9.5 min in the test profile"]
    fn every_f32_in_0_1_is_plotters_colour() {
        for bits in 0..=1f32.to_bits() {
            let t = f32::from_bits(bits);
            assert_eq!(viridis_bytes(t), plotters_bytes(t), "{t:e}");
        }
    }

    /// The raster as it was drawn before it was made fast: every pixel on
    /// its own through plotters' colour map.
    #[allow(clippy::too_many_arguments)]
    fn raster_pixel_by_pixel(
        (pw, ph): (u32, u32),
        (x0, fmax): (f64, f64),
        (vmin, vmax): (f64, f64),
        n_freq: usize,
        rows: &[f64],
        level_db: &[f32],
        (bottom, span): (f32, f32),
    ) -> Vec<u8> {
        let n_bins = n_freq.max(1);
        let df = (fmax - x0) / (n_bins.max(2) - 1) as f64;
        let mut raster = vec![0u8; (pw * ph * 3) as usize];
        for py in 0..ph {
            let v = vmax - (py as f64 + 0.5) / ph as f64 * (vmax - vmin);
            let row = nearest(rows, v);
            for px in 0..pw {
                let f = (px as f64 + 0.5) / pw as f64 * (fmax - x0);
                let bin = ((f / df).round() as usize).min(n_bins - 1);
                let level = level_db
                    .get(row * n_bins + bin)
                    .copied()
                    .unwrap_or(f32::NEG_INFINITY);
                let c = viridis((level - bottom) / span);
                let i = ((py * pw + px) * 3) as usize;
                raster[i..i + 3].copy_from_slice(&[c.0, c.1, c.2]);
            }
        }
        raster
    }

    /// Rows that count their reads.
    struct Counted<'a> {
        inner: InMemory<'a>,
        reads: Vec<usize>,
    }

    impl LevelRows for Counted<'_> {
        fn top(&self) -> f32 {
            self.inner.top()
        }
        fn row(&mut self, i: usize) -> Result<&[f32]> {
            self.reads.push(i);
            self.inner.row(i)
        }
    }

    /// The fast raster (column bins once, a pixel row showing the row above
    /// copied, colours in place) is the pixel-by-pixel raster byte for byte:
    /// one row and many, more rows and bins than pixels and fewer, repeated
    /// speeds, levels below the scale, non-finite levels and a level_db
    /// short of rows × bins; each row is read at most once, top down.
    #[test]
    fn fast_raster_is_the_pixel_by_pixel_raster() {
        use rand::{Rng, SeedableRng};
        let mut rng = rand_chacha::ChaCha8Rng::seed_from_u64(17);
        for (n_rows, n_bins, short) in [
            (1usize, 1usize, 0usize),
            (1, 1200, 0),
            (2, 2, 0),
            (3, 201, 0),
            (10, 1200, 0),
            (700, 1200, 0),
            (2000, 1200, 0),
            (37, 53, 100),
            (5, 7, 35),
        ] {
            let mut rows: Vec<f64> = (0..n_rows).map(|_| rng.gen_range(1.0..15.0)).collect();
            rows.sort_by(f64::total_cmp);
            if n_rows > 4 {
                rows[3] = rows[2];
            }
            let level_db: Vec<f32> = (0..(n_rows * n_bins).saturating_sub(short))
                .map(|_| match rng.gen_range(0..50) {
                    0 => f32::NEG_INFINITY,
                    1 => f32::NAN,
                    2 => f32::INFINITY,
                    _ => rng.gen_range(-230.0..-100.0),
                })
                .collect();
            let fmax = 200.0;
            let (vmin, vmax) = match (rows.first(), rows.last()) {
                (Some(&a), Some(&b)) if b > a => (a, b),
                (Some(&a), _) => (a * 0.95, a * 1.05),
                _ => (0.0, 1.0),
            };
            for size in [(890, 626), (40, 30), (60, 2500), (1, 1)] {
                for scale in [(-190.0, 80.0), (0.0, 1.0)] {
                    let mut counted = Counted {
                        inner: InMemory {
                            level_db: &level_db,
                            n_bins,
                        },
                        reads: Vec::new(),
                    };
                    let fast = raster(
                        size,
                        (0.0, fmax),
                        (vmin, vmax),
                        n_bins,
                        &rows,
                        &mut counted,
                        scale,
                    )
                    .unwrap();
                    let slow = raster_pixel_by_pixel(
                        size,
                        (0.0, fmax),
                        (vmin, vmax),
                        n_bins,
                        &rows,
                        &level_db,
                        scale,
                    );
                    assert!(
                        fast == slow,
                        "{n_rows} rows, {n_bins} bins, {size:?}, {scale:?}"
                    );
                    assert!(
                        counted.reads.windows(2).all(|w| w[0] > w[1]),
                        "{n_rows} rows, {size:?}: reads {:?}",
                        &counted.reads[..counted.reads.len().min(20)]
                    );
                    assert!(counted.reads.len() <= n_rows.min(size.1 as usize));
                }
            }
        }
    }
}
