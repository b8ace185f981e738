//! Spectral peaks and what explains them: harmonics n × f_tr of the track
//! (or tread) frequency V/a, and harmonics m × f_wb of the wheelbase
//! frequency V/E_12 (Eq 10's array factor).

use serde::Serialize;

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

/// The frequencies that explain peaks, and the tolerance of the match.
#[derive(Debug, Clone, Copy, PartialEq)]
pub struct Explainers {
    /// f_tr = V/a, Hz.
    pub track_hz: f64,
    /// f_wb = V/E_12, Hz.
    pub wheelbase_hz: Option<f64>,
    /// A peak within this distance of a harmonic is explained by it, Hz.
    pub tolerance_hz: f64,
}

impl Explainers {
    /// Tolerance for a window T and bin spacing Δf: a quarter of the main
    /// lobe's half width 1/T, and never less than two bins. Interference
    /// between the lobes of neighbouring lines moves a peak by a fraction of
    /// 1/T; a larger tolerance would let unrelated peaks claim a label.
    pub fn tolerance(window_s: f64, df_hz: f64) -> f64 {
        (0.25 / window_s).max(2.0 * df_hz)
    }

    /// The label of a peak at `f`: the nearest harmonic n f_tr or m f_wb
    /// (n, m ≥ 1) within the tolerance; the track frequency wins a tie.
    pub fn label(&self, f: f64) -> Option<String> {
        let nearest = |base: f64| -> Option<(u32, f64)> {
            let n = (f / base).round();
            (n >= 1.0).then(|| (n as u32, (f - n * base).abs()))
        };
        let mut best: Option<(f64, String)> = None;
        if let Some((n, d)) = nearest(self.track_hz) {
            if d <= self.tolerance_hz {
                best = Some((d, format!("{n} x V/a")));
            }
        }
        if let Some((m, d)) = self.wheelbase_hz.and_then(nearest) {
            if d <= self.tolerance_hz && best.as_ref().is_none_or(|(bd, _)| d < *bd) {
                best = Some((d, format!("{m} x V/E12")));
            }
        }
        best.map(|(_, s)| s)
    }
}

/// Local maxima of `y` (on the grid `x`) whose prominence is at least
/// `min_prominence` × max(y), strongest first, at most `limit` of them.
/// A plateau counts once, at its first bin; the end points count as peaks
/// when they are higher than their neighbour (so a spectrum falling from
/// f = 0 has a peak at 0).
pub fn find_peaks(x: &[f64], y: &[f64], min_prominence: f64, limit: usize) -> Vec<Peak> {
    let n = y.len();
    let max = y.iter().cloned().fold(0.0, f64::max);
    if n == 0 || max <= 0.0 {
        return Vec::new();
    }
    let mut peaks = Vec::new();
    let mut i = 0;
    while i < n {
        // Extent of a plateau starting at i.
        let mut j = i;
        while j + 1 < n && y[j + 1] == y[i] {
            j += 1;
        }
        let left_lower = i == 0 || y[i - 1] < y[i];
        let right_lower = j + 1 == n || y[j + 1] < y[i];
        if left_lower && right_lower && y[i] > 0.0 {
            let prominence = y[i] - base(y, i, -1).max(base(y, j, 1));
            if prominence >= min_prominence * max {
                peaks.push(Peak { frequency_hz: x[i], amplitude: y[i], prominence, label: None });
            }
        }
        i = j + 1;
    }
    peaks.sort_by(|a, b| b.amplitude.total_cmp(&a.amplitude));
    peaks.truncate(limit);
    peaks
}

/// Lowest value between `start` and the first higher point in `dir`
/// (or the end of the data).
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

/// [`find_peaks`], then label each peak.
pub fn labelled_peaks(x: &[f64], y: &[f64], explain: &Explainers, min_prominence: f64, limit: usize) -> Vec<Peak> {
    let mut peaks = find_peaks(x, y, min_prominence, limit);
    for p in &mut peaks {
        p.label = explain.label(p.frequency_hz);
    }
    peaks
}

#[cfg(test)]
mod tests {
    use super::*;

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

    #[test]
    fn labels() {
        let e = Explainers { track_hz: 23.08, wheelbase_hz: Some(5.865), tolerance_hz: 0.5 };
        assert_eq!(e.label(23.1).as_deref(), Some("1 x V/a"));
        assert_eq!(e.label(46.0).as_deref(), Some("2 x V/a"));
        assert_eq!(e.label(11.8).as_deref(), Some("2 x V/E12"));
        assert_eq!(e.label(14.5), None);
        assert_eq!(e.label(0.0), None);
    }
}
