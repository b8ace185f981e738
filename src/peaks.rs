//! Spectral peaks and what explains them: harmonics n × f_tr of the track
//! (or tread) frequency V/a, and harmonics m × f_wb of the wheelbase
//! frequency V/E_12 (Eq 10's array factor).

use serde::Serialize;

use crate::model::Vehicle;

/// One peak of a magnitude spectrum.
#[derive(Debug, Clone, PartialEq, Serialize)]
pub struct Peak {
    /// Frequency of the local maximum, Hz.
    pub frequency_hz: f64,
    /// Magnitude at the maximum (unit of the spectrum).
    pub amplitude: f64,
    /// Topographic prominence (height above the higher of the two bases).
    pub prominence: f64,
    /// What explains it, e.g. "1 x V/a" or "4 x V/E12"; None if nothing does.
    pub label: Option<String>,
}

/// Highest wheelbase harmonic named in a label: beyond it the harmonics are
/// so dense (Fuchs: every 2.2 Hz) that a match means nothing.
pub const MAX_WHEELBASE_ORDER: u32 = 20;

/// Where a peak of a window-T spectrum comes from.
///
/// With a periodic track the input's only lines are the half-sine's
/// harmonics n V/a, n = 1 or even (PHYSICS.md: no other odd ones), and its
/// mean (n = 0). Over a window T each line is a main lobe of half width
/// 1/T with side lobes beyond; every later stage multiplies that by a
/// smooth transfer function. So a peak within 1/T of a line is that line;
/// every other peak is window leakage, the lines' side lobes lifted where
/// the transfer is large (the axle sum of Eq 10 peaks at the wheelbase
/// harmonics m V/E12, which is where the paper's V/E12 peaks sit: they fall
/// as 1/T against the lines, tested).
#[derive(Debug, Clone, Copy, PartialEq, Eq)]
pub enum Origin {
    /// The main lobe of the line n V/a.
    Line(u32),
    /// The main lobe of the mean (0 Hz).
    Mean,
    /// Side lobes of the lines.
    Leakage,
}

/// The frequencies that explain peaks, and the tolerance of the match.
#[derive(Debug, Clone, PartialEq)]
pub struct Explainers {
    /// f_tr = V/a, Hz.
    pub track_hz: f64,
    /// f_wb = V/E_12, Hz.
    pub wheelbase_hz: Option<f64>,
    /// Half width of a line's main lobe, 1/T, Hz.
    pub main_lobe_hz: f64,
    /// A peak within this distance of m V/E12 is said to sit at it, Hz.
    pub tolerance_hz: f64,
    /// E_1n / V for every axle, s (for the axle sum at a peak).
    delays_s: Vec<f64>,
    /// Whether the profile has lines at the odd n > 1 (a table or a
    /// Fourier series may; the half-sine has none).
    odd_lines: bool,
}

/// Whether a profile has a line at some odd harmonic 3 … 99 (the half-sine
/// has none beyond the first).
pub fn has_odd_lines(shape: &crate::model::ProfileShape) -> bool {
    (3..100).step_by(2).any(|m| shape.coefficient(m).is_some())
}

/// Share of its largest value N that the axle sum |Σ_n e^{−iωE_1n/V}| must
/// reach at a peak for the label to name a wheelbase harmonic.
pub const AXLE_SUM_SHARE: f64 = 0.9;

impl Explainers {
    /// Tolerance for a window T and bin spacing Δf: a quarter of the main
    /// lobe's half width 1/T, and never less than two bins.
    pub fn tolerance(window_s: f64, df_hz: f64) -> f64 {
        (0.25 / window_s).max(2.0 * df_hz)
    }

    /// The explainers of a scenario (`fmax_hz` is kept for the callers'
    /// symmetry; the axle sum is evaluated at each peak).
    pub fn for_vehicle(vehicle: &Vehicle, window_s: f64, df_hz: f64, _fmax_hz: f64) -> Self {
        Explainers {
            track_hz: vehicle.track_hz(),
            wheelbase_hz: vehicle.wheelbase_hz(),
            main_lobe_hz: (1.0 / window_s).max(df_hz),
            tolerance_hz: Self::tolerance(window_s, df_hz),
            delays_s: vehicle
                .axles()
                .positions_m()
                .iter()
                .map(|e| e / vehicle.speed_m_s())
                .collect(),
            odd_lines: has_odd_lines(vehicle.profile().shape()),
        }
    }

    /// |Σ_n e^{−iωE_1n/V}| / N at `f` Hz.
    fn axle_share(&self, f: f64) -> f64 {
        let w = std::f64::consts::TAU * f;
        let (re, im) = self.delays_s.iter().fold((0.0, 0.0), |(re, im), d| {
            (re + (w * d).cos(), im - (w * d).sin())
        });
        re.hypot(im) / self.delays_s.len().max(1) as f64
    }

    /// Where a peak at `f` comes from: the nearest line n V/a the profile
    /// has (the half-sine: n = 1 or even) if within 1/T, the mean below
    /// 1/T, else leakage.
    pub fn origin(&self, f: f64) -> Origin {
        if f < self.main_lobe_hz {
            return Origin::Mean;
        }
        let nearest = |n: f64| (f - n * self.track_hz).abs();
        let mut n = (f / self.track_hz).round().max(1.0);
        if !self.odd_lines && n > 1.0 && n as u64 % 2 == 1 {
            // Odd n > 1 carry no line: the nearer even neighbour (or 1).
            n = if nearest(n - 1.0) <= nearest(n + 1.0) {
                n - 1.0
            } else {
                n + 1.0
            };
        }
        if nearest(n) <= self.main_lobe_hz {
            Origin::Line(n as u32)
        } else {
            Origin::Leakage
        }
    }

    /// The wheelbase harmonic m (≤ [`MAX_WHEELBASE_ORDER`]) at `f` where the
    /// axle sum is near its maximum (≥ [`AXLE_SUM_SHARE`] N), if any.
    pub fn wheelbase_order(&self, f: f64) -> Option<u32> {
        let fwb = self.wheelbase_hz?;
        let m = (f / fwb).round();
        (m >= 1.0
            && m <= MAX_WHEELBASE_ORDER as f64
            && (f - m * fwb).abs() <= self.tolerance_hz
            && self.axle_share(f) >= AXLE_SUM_SHARE)
            .then_some(m as u32)
    }

    /// The label of a peak at `f`: "n x V/a" for a line (", at m x V/E12"
    /// where the axle sum is near its maximum there), the mean, or window
    /// leakage (", at m x V/E12" likewise).
    pub fn label(&self, f: f64) -> Option<String> {
        let at = self
            .wheelbase_order(f)
            .map(|m| format!(", at {m} x V/E12"))
            .unwrap_or_default();
        Some(match self.origin(f) {
            Origin::Line(n) => format!("{n} x V/a{at}"),
            Origin::Mean => "mean of the pulses (0 x V/a)".to_string(),
            Origin::Leakage => format!("{LEAKAGE}{at}"),
        })
    }
}

/// The label of a window-leakage peak.
pub const LEAKAGE: &str = "window leakage";

/// Local maxima of `y` (on the grid `x`) whose prominence is at least
/// `min_prominence` × max(y), strongest first, at most `limit` of them.
/// A plateau counts once, at its first bin; the end points count as peaks
/// when they are higher than their neighbour (so a spectrum falling from
/// f = 0 has a peak at 0).
///
/// Linear, and cheap where most bins are low: only a maximum at least
/// `min_prominence` × max(y) high can pass, and only points that high can
/// end its walk to a base, so the monotonic stack (see `bases`, the oracle)
/// holds those points alone (`TallPoints`); the others enter as the
/// minima of the gaps between them. The same peaks as the stack over every point
/// (`find_peaks_every_base`, tested).
pub fn find_peaks(x: &[f64], y: &[f64], min_prominence: f64, limit: usize) -> Vec<Peak> {
    find_peaks_below(x, y, largest(y), min_prominence, limit)
}

/// [`find_peaks`] given max(0, y...) (NaN skipped), `max`.
fn find_peaks_below(
    x: &[f64],
    y: &[f64],
    max: f64,
    min_prominence: f64,
    limit: usize,
) -> Vec<Peak> {
    let n = y.len();
    if n == 0 || max <= 0.0 {
        return Vec::new();
    }
    let floor = min_prominence * max;
    let tall = TallPoints::new(y, floor);
    let candidates = tall.plateau_maxima(y);
    let left = tall.bases(y, true, candidates.iter().map(|c| c.0));
    let right = tall.bases(y, false, candidates.iter().rev().map(|c| c.1));
    let prominences = candidates
        .iter()
        .zip(&left)
        .zip(right.iter().rev())
        .map(|((&(i, _), l), r)| (i, y[i] - l.max(*r)));
    strongest(x, y, prominences, floor, limit)
}

/// Points [`TallPoints`] looks at together (two AVX2 registers).
const CHUNK: usize = 8;

/// The points of y at least `floor` high (the only ones a peak that can
/// pass, or the walk to its base, stops at), in order, and the minimum of
/// the lower points in each gap between them (NaN skipped; +∞ for an empty
/// gap): `gap_min[t]` before `index[t]`, the last one after the last point.
/// Found [`CHUNK`] points at a time where all are low (most of a spectrum
/// lies far below its peaks), the gap's minimum by a tree of comparisons
/// (the minimum does not round: any order gives the same number).
struct TallPoints {
    index: Vec<usize>,
    gap_min: Vec<f64>,
}

impl TallPoints {
    fn new(y: &[f64], floor: f64) -> Self {
        // NaN as +∞, so that the tree's order does not matter.
        let low = |v: f64| if v < f64::INFINITY { v } else { f64::INFINITY };
        let less = |a: f64, b: f64| if b < a { b } else { a };
        let tall = |v: f64| v >= floor;
        // Room for the tall points of a spectrum (5-8% of its bins) without
        // growing.
        let mut index = Vec::with_capacity(y.len() / 8 + 4);
        let mut gap_min = Vec::with_capacity(y.len() / 8 + 5);
        let mut between = f64::INFINITY;
        let mut i = 0;
        while i < y.len() {
            if let Some(c) = y.get(i..i + CHUNK) {
                // Not tall: below the floor, or NaN. Every comparison and the
                // tree of minima without a branch, so that they are vector
                // instructions.
                let c: &[f64; CHUNK] = c.try_into().expect("a chunk");
                if !c.iter().fold(false, |any, &v| any | tall(v)) {
                    let mut m = c.map(low);
                    let mut width = CHUNK;
                    while width > 1 {
                        width /= 2;
                        for k in 0..width {
                            m[k] = less(m[k], m[k + width]);
                        }
                    }
                    between = less(between, m[0]);
                    i += CHUNK;
                    continue;
                }
            }
            let v = y[i];
            if tall(v) {
                index.push(i);
                gap_min.push(between);
                between = f64::INFINITY;
            } else {
                between = less(between, low(v));
            }
            i += 1;
        }
        gap_min.push(between);
        TallPoints { index, gap_min }
    }

    /// [`plateau_maxima`] of the tall points (a plateau of tall points is
    /// all tall, and no lower point can be a maximum that passes).
    fn plateau_maxima(&self, y: &[f64]) -> Vec<(usize, usize)> {
        let n = y.len();
        let mut out = Vec::new();
        // The end of the last plateau seen: its points are not starts.
        let mut past = 0;
        for &i in &self.index {
            if i < past {
                continue;
            }
            let mut j = i;
            while j + 1 < n && y[j + 1] == y[i] {
                j += 1;
            }
            let left_lower = i == 0 || y[i - 1] < y[i];
            let right_lower = j + 1 == n || y[j + 1] < y[i];
            if left_lower && right_lower && y[i] > 0.0 {
                out.push((i, j));
            }
            past = j + 1;
        }
        out
    }

    /// The bases on one side (`forward`: the left bases, in order; else the
    /// right ones, from the end) at the indices `wanted` (in that order),
    /// each a tall point: the monotonic stack of the tall points, each gap
    /// entering as its minimum (as [`bases`], the oracle, over every point).
    fn bases(&self, y: &[f64], forward: bool, wanted: impl Iterator<Item = usize>) -> Vec<f64> {
        let mut wanted = wanted.peekable();
        let mut out = Vec::new();
        let mut stack: Vec<(f64, f64)> = Vec::new();
        let m = self.index.len();
        let edge = if forward { 0 } else { y.len() - 1 };
        for step in 0..m {
            let Some(&next) = wanted.peek() else { break };
            // The point and the gap on the side already walked.
            let (i, between) = if forward {
                (self.index[step], self.gap_min[step])
            } else {
                (self.index[m - 1 - step], self.gap_min[m - step])
            };
            let mut low = y[i].min(between);
            while let Some(&(h, lm)) = stack.last() {
                if h > y[i] {
                    break;
                }
                low = low.min(lm);
                stack.pop();
            }
            if i == next {
                // No higher point on this side: at the very edge the base is 0.
                out.push(if stack.is_empty() && i == edge {
                    0.0
                } else {
                    low
                });
                wanted.next();
            }
            stack.push((y[i], low));
        }
        out
    }
}

/// The peaks at (index, prominence) whose prominence reaches `floor`,
/// strongest first, at most `limit`.
fn strongest(
    x: &[f64],
    y: &[f64],
    found: impl Iterator<Item = (usize, f64)>,
    floor: f64,
    limit: usize,
) -> Vec<Peak> {
    let mut peaks: Vec<Peak> = found
        .filter(|&(_, prominence)| prominence >= floor)
        .map(|(i, prominence)| Peak {
            frequency_hz: x[i],
            amplitude: y[i],
            prominence,
            label: None,
        })
        .collect();
    peaks.sort_by(|a, b| b.amplitude.total_cmp(&a.amplitude));
    peaks.truncate(limit);
    peaks
}

/// The plateaus (first, last index) that are local maxima, above 0 and at
/// least `floor` high: a plateau counts once; an end point is a maximum
/// when it is higher than its neighbour (over every point: the oracle of
/// [`TallPoints::plateau_maxima`]).
#[cfg(test)]
fn plateau_maxima(y: &[f64], floor: f64) -> Vec<(usize, usize)> {
    let n = y.len();
    let mut out = Vec::new();
    let mut i = 0;
    while i < n {
        // Extent of a plateau starting at i.
        let mut j = i;
        while j + 1 < n && y[j + 1] == y[i] {
            j += 1;
        }
        let left_lower = i == 0 || y[i - 1] < y[i];
        let right_lower = j + 1 == n || y[j + 1] < y[i];
        // Prominence never exceeds height: skip the walk for peaks too low to pass.
        if left_lower && right_lower && y[i] > 0.0 && y[i] >= floor {
            out.push((i, j));
        }
        i = j + 1;
    }
    out
}

/// max(0, y...) with NaN skipped, as `fold(0.0, f64::max)`, in four
/// independent chains (the maximum does not round, so any order gives the
/// same number).
fn largest(y: &[f64]) -> f64 {
    largest_and_finite(y).0
}

/// [`crate::model::check::significant_max`] of a slice, the same number, by
/// the pass [`principal_peaks`] makes (four chains, not one).
pub fn significant_max_of(y: &[f64]) -> Option<f64> {
    let max = largest_and_finite(y).1;
    (max >= crate::model::check::UNDERFLOW).then_some(max)
}

/// [`largest`], and max(0, |y|...) over the finite y (as
/// [`crate::model::check::significant_max`] folds it), in one pass.
#[allow(clippy::eq_op)] // a − a: 0, or NaN for ∞ (deliberate)
pub(crate) fn largest_and_finite(y: &[f64]) -> (f64, f64) {
    let pick = |m: f64, v: f64| if v > m { v } else { m };
    // |v| where finite, else NaN (∞ − ∞ is NaN), which `pick` skips: no
    // select, so that the chains stay vector maxima.
    let finite = |v: f64| {
        let a = v.abs();
        a + (a - a)
    };
    let mut lanes = [0.0f64; 4];
    let mut finite_lanes = [0.0f64; 4];
    let chunks = y.chunks_exact(4);
    let rest = chunks.remainder();
    for c in chunks {
        for l in 0..4 {
            lanes[l] = pick(lanes[l], c[l]);
            finite_lanes[l] = pick(finite_lanes[l], finite(c[l]));
        }
    }
    let m = rest.iter().fold(0.0, |m, &v| pick(m, v));
    let f = rest.iter().fold(0.0, |m, &v| pick(m, finite(v)));
    (
        lanes.into_iter().fold(m, pick),
        finite_lanes.into_iter().fold(f, pick),
    )
}

/// [`find_peaks`] with the bases of every point (`bases`) and the maximum
/// by `f64::max`: the oracle.
#[cfg(test)]
fn find_peaks_every_base(x: &[f64], y: &[f64], min_prominence: f64, limit: usize) -> Vec<Peak> {
    let n = y.len();
    let max = y.iter().cloned().fold(0.0, f64::max);
    if n == 0 || max <= 0.0 {
        return Vec::new();
    }
    let (left, right) = bases(y);
    let found = plateau_maxima(y, min_prominence * max)
        .into_iter()
        .map(|(i, j)| (i, y[i] - left[i].max(right[j])));
    strongest(x, y, found, min_prominence * max, limit)
}

/// For every index, [`base`] to the left and to the right, in O(n) with a
/// monotonic stack: each entry holds an index and the minimum of y over the
/// stretch since the previous (strictly higher) entry; a new point pops the
/// entries not higher than itself and merges their minima. The oracle of
/// [`TallPoints`] (and itself tested against the walk, `base`).
#[cfg(test)]
fn bases(y: &[f64]) -> (Vec<f64>, Vec<f64>) {
    let pass = |order: &mut dyn Iterator<Item = usize>, edge: usize| {
        let mut out = vec![0.0; y.len()];
        let mut stack: Vec<(usize, f64)> = Vec::new();
        for i in order {
            let mut low = y[i];
            while let Some(&(k, m)) = stack.last() {
                if y[k] > y[i] {
                    break;
                }
                low = low.min(m);
                stack.pop();
            }
            // No higher point on this side: at the very edge the base is 0
            // (the peak stands alone), otherwise the lowest point to the edge.
            out[i] = if stack.is_empty() && i == edge {
                0.0
            } else {
                low
            };
            stack.push((i, low));
        }
        out
    };
    let n = y.len();
    let left = pass(&mut (0..n), 0);
    let right = pass(&mut (0..n).rev(), n.saturating_sub(1));
    (left, right)
}

/// Lowest value between `start` and the first higher point in `dir`
/// (or the end of the data): the obvious walk, kept as the oracle of
/// [`bases`].
#[cfg(test)]
fn base(y: &[f64], start: usize, dir: isize) -> f64 {
    let h = y[start];
    let mut low = h;
    let mut k = start as isize + dir;
    while k >= 0 && (k as usize) < y.len() {
        let v = y[k as usize];
        if v > h {
            return low;
        }
        low = low.min(v);
        k += dir;
    }
    // No higher point on this side: the base is the lowest point to the edge.
    if dir < 0 && start == 0 || dir > 0 && start + 1 == y.len() {
        0.0
    } else {
        low
    }
}

/// [`find_peaks`], then label each peak ([`Explainers::label`]): the
/// strongest peak in a line's main lobe is the line; weaker peaks in the
/// same lobe (ripple of the axle sum across it) are window leakage too.
pub fn labelled_peaks(
    x: &[f64],
    y: &[f64],
    explain: &Explainers,
    min_prominence: f64,
    limit: usize,
) -> Vec<Peak> {
    let mut peaks = find_peaks(x, y, min_prominence, limit);
    let mut seen = Vec::new();
    for p in &mut peaks {
        p.label = explain.label(p.frequency_hz);
        if let Origin::Line(n) = explain.origin(p.frequency_hz) {
            if seen.contains(&n) {
                p.label = Some(LEAKAGE.to_string() + &format!(" (in the main lobe of {n} x V/a)"));
            }
            seen.push(n);
        }
    }
    peaks
}

/// Minimum prominence, as a share of the maximum, of a peak worth reporting.
pub const REPORT_PROMINENCE: f64 = 0.02;

/// The `n` strongest peaks worth reporting: prominence at least
/// [`REPORT_PROMINENCE`] of the maximum, one per line (the strongest in its
/// main lobe); the mean's main lobe and window leakage are never reported
/// as peaks.
pub fn principal_peaks(x: &[f64], y: &[f64], explain: &Explainers, n: usize) -> Vec<Peak> {
    principal_peaks_given(x, y, largest_and_finite(y), explain, n)
}

/// [`principal_peaks`] given `largest_and_finite(y)` (a sweep's kernel
/// finds the maximum as it computes y).
pub(crate) fn principal_peaks_given(
    x: &[f64],
    y: &[f64],
    (max, finite_max): (f64, f64),
    explain: &Explainers,
    n: usize,
) -> Vec<Peak> {
    // An underflowed field has no peaks, only rounding noise (or a DC bin).
    if finite_max < crate::model::check::UNDERFLOW {
        return Vec::new();
    }
    let mut seen = Vec::new();
    let mut out = Vec::new();
    for mut p in find_peaks_below(x, y, max, REPORT_PROMINENCE, usize::MAX) {
        if out.len() >= n {
            break;
        }
        if let Origin::Line(line) = explain.origin(p.frequency_hz) {
            if !seen.contains(&line) {
                seen.push(line);
                p.label = explain.label(p.frequency_hz);
                out.push(p);
            }
        }
    }
    out
}

/// The early-stopping form equals the labelled list's lines.
#[cfg(test)]
fn principal_by_filter(x: &[f64], y: &[f64], explain: &Explainers, n: usize) -> Vec<Peak> {
    labelled_peaks(x, y, explain, REPORT_PROMINENCE, usize::MAX)
        .into_iter()
        .filter(|p| {
            p.label.as_deref().is_some_and(|l| {
                l.contains("x V/a") && !l.starts_with(LEAKAGE) && !l.starts_with("mean")
            })
        })
        .take(n)
        .collect()
}

#[cfg(test)]
mod tests {
    use super::*;

    /// The O(n) bases equal the walk at every index, on random data with
    /// plateaus and on a real spectrum.
    #[test]
    fn stack_bases_equal_the_walk() {
        let mut state = 1u64;
        let mut rand = || {
            state = state
                .wrapping_mul(6364136223846793005)
                .wrapping_add(1442695040888963407);
            (state >> 60) as f64 // 16 levels: many plateaus
        };
        for len in [1, 2, 3, 10, 200] {
            let y: Vec<f64> = (0..len).map(|_| rand()).collect();
            let (l, r) = bases(&y);
            for i in 0..len {
                assert_eq!(l[i], base(&y, i, -1), "left {i} of {y:?}");
                assert_eq!(r[i], base(&y, i, 1), "right {i} of {y:?}");
            }
        }
    }

    /// The stack of the tall points alone gives the peaks of the stack of
    /// every point, on random data with plateaus at every threshold, and on
    /// real spectra.
    #[test]
    fn tall_bases_give_the_same_peaks() {
        let mut state = 7u64;
        let mut rand = || {
            state = state
                .wrapping_mul(6364136223846793005)
                .wrapping_add(1442695040888963407);
            (state >> 60) as f64
        };
        for len in [1, 2, 3, 5, 10, 200, 2001] {
            for trial in 0..40 {
                // Every other trial mostly low, with rare tall points (a
                // spectrum's shape: long gaps between the peaks).
                let y: Vec<f64> = (0..len)
                    .map(|_| {
                        let v = rand();
                        if trial % 2 == 1 && v < 14.0 {
                            v / 16.0
                        } else {
                            v
                        }
                    })
                    .collect();
                let x: Vec<f64> = (0..len).map(|i| i as f64 * 0.1).collect();
                for share in [0.0, 0.02, 0.3, 0.6, 0.9, 1.0] {
                    assert_eq!(
                        find_peaks(&x, &y, share, usize::MAX),
                        find_peaks_every_base(&x, &y, share, usize::MAX),
                        "{share} of {y:?}"
                    );
                }
            }
        }
        for (name, speed) in [("leopard1", 3.9), ("leopard1", 11.3), ("fuchs", 5.5)] {
            let (mut sc, _) = crate::figures::paper_scenario(name).unwrap();
            sc.vehicle = sc.vehicle.with_speed(speed).unwrap();
            let s = sc.compute().unwrap();
            let v = crate::model::Spectrum::magnitudes(&s.velocity);
            for share in [0.0, 1e-4, REPORT_PROMINENCE, 0.5] {
                assert_eq!(
                    find_peaks(&s.frequency_hz, &v, share, usize::MAX),
                    find_peaks_every_base(&s.frequency_hz, &v, share, usize::MAX),
                    "{name} {speed} {share}"
                );
            }
        }
    }

    #[test]
    fn largest_is_the_fold() {
        for y in [
            vec![],
            vec![-1.0],
            vec![3.0, f64::NAN, 2.0, 7.0, 1.0],
            (0..2001).map(|i| ((i * 7919) % 1013) as f64).collect(),
            vec![f64::NAN; 5],
            vec![-0.0, 0.0, f64::INFINITY],
            vec![
                -5.0,
                2.0,
                f64::NEG_INFINITY,
                1e-320,
                3.0,
                f64::INFINITY,
                -7.5,
            ],
        ] {
            let fold = y.iter().cloned().fold(0.0, f64::max);
            assert_eq!(largest(&y).to_bits(), fold.to_bits(), "{y:?}");
            // significant_max's fold.
            let finite = y
                .iter()
                .filter(|v| v.is_finite())
                .fold(0.0_f64, |m, v| m.max(v.abs()));
            assert_eq!(
                largest_and_finite(&y).1.to_bits(),
                finite.to_bits(),
                "{y:?}"
            );
            assert_eq!(
                significant_max_of(&y),
                crate::model::check::significant_max(y.iter().copied())
            );
        }
    }

    #[test]
    fn prominence_of_two_humps() {
        // Two humps 1.0 and 0.5 separated by a valley at 0.2.
        let y = [0.0, 0.5, 1.0, 0.5, 0.2, 0.4, 0.5, 0.3, 0.0];
        let x: Vec<f64> = (0..y.len()).map(|i| i as f64).collect();
        let p = find_peaks(&x, &y, 0.0, 10);
        assert_eq!(p.len(), 2);
        assert_eq!((p[0].frequency_hz, p[0].prominence), (2.0, 1.0));
        assert_eq!(p[1].frequency_hz, 6.0);
        assert!((p[1].prominence - 0.3).abs() < 1e-12);
        assert_eq!(find_peaks(&x, &y, 0.5, 10).len(), 1);
    }

    /// The early-stopping form gives what filtering the labelled list gives.
    #[test]
    fn principal_peaks_equal_filtered_labelled_peaks() {
        for (name, speed) in [
            ("leopard1", 3.9),
            ("leopard1", 7.7),
            ("fuchs", 3.9),
            ("fuchs", 2.2),
        ] {
            let (mut sc, _) = crate::figures::paper_scenario(name).unwrap();
            sc.vehicle = sc.vehicle.with_speed(speed).unwrap();
            let s = sc.compute().unwrap();
            let v = crate::model::Spectrum::magnitudes(&s.velocity);
            let e = Explainers::for_vehicle(&sc.vehicle, 0.5, 0.1, 200.0);
            for n in [1, 3, 8] {
                assert_eq!(
                    principal_peaks(&s.frequency_hz, &v, &e, n),
                    principal_by_filter(&s.frequency_hz, &v, &e, n),
                    "{name} {speed} n = {n}"
                );
            }
        }
    }

    #[test]
    fn labels() {
        let (leopard, _) = crate::config::load_vehicle("leopard1").unwrap();
        let e = Explainers::for_vehicle(&leopard, 0.5, 0.1, 200.0);
        assert_eq!((e.tolerance_hz, e.main_lobe_hz), (0.5, 2.0));
        // V/a = 23.08 Hz, V/E12 = 5.865 Hz: the track line, pulled by the
        // axle sum's maximum at 4 V/E12 = 23.46 Hz.
        assert_eq!(e.label(22.9).as_deref(), Some("1 x V/a"));
        assert_eq!(e.label(23.4).as_deref(), Some("1 x V/a, at 4 x V/E12"));
        assert_eq!(e.label(46.8).as_deref(), Some("2 x V/a, at 8 x V/E12"));
        assert_eq!(e.label(45.7).as_deref(), Some("2 x V/a"));
        // 3 V/E12 and 5 V/E12: outside every line's main lobe.
        assert_eq!(
            e.label(17.6).as_deref(),
            Some("window leakage, at 3 x V/E12")
        );
        assert_eq!(
            e.label(29.3).as_deref(),
            Some("window leakage, at 5 x V/E12")
        );
        // Near 3 V/a = 69.2 Hz: the half-sine has no third harmonic.
        assert_eq!(e.origin(69.2), Origin::Leakage);
        assert_eq!(e.origin(92.3), Origin::Line(4));
        assert_eq!(e.origin(1.5), Origin::Mean);
        // Fuchs: E13/E12 = 3.8/1.75 = 2.17 is not an integer, so the axle
        // sum reaches 0.9 N only at the few m where m E13/E12 is close to a
        // whole number.
        let (fuchs, _) = crate::config::load_vehicle("fuchs").unwrap();
        let e = Explainers::for_vehicle(&fuchs, 0.5, 0.1, 200.0);
        let fwb = fuchs.wheelbase_hz().unwrap();
        for m in 1..=20 {
            if e.wheelbase_order(m as f64 * fwb).is_some() {
                let x = m as f64 * 3.8 / 1.75;
                assert!((x - x.round()).abs() < 0.2, "m = {m}");
            }
        }
    }
}
