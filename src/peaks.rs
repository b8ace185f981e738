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

/// Highest wheelbase harmonic used as an explanation: beyond it the
/// harmonics are so dense (Fuchs: every 2.2 Hz) that a match means nothing.
pub const MAX_WHEELBASE_ORDER: u32 = 20;

/// The frequencies that explain peaks, and the tolerance of the match.
#[derive(Debug, Clone, PartialEq)]
pub struct Explainers {
    /// f_tr = V/a, Hz.
    pub track_hz: f64,
    /// f_wb = V/E_12, Hz.
    pub wheelbase_hz: Option<f64>,
    /// The harmonics m ≤ [`MAX_WHEELBASE_ORDER`] of f_wb at which the axles
    /// add coherently (the multi-axle factor |Σ| of Eq 10 is at least 90% of
    /// N): all of them for equal spacings, few for unequal ones. Only these
    /// explain peaks.
    pub wheelbase_orders: Vec<u32>,
    /// A peak within this distance of a harmonic is explained by it, Hz.
    pub tolerance_hz: f64,
    /// Side lobes: an unexplained peak within this distance (10/T: the
    /// rectangular window's side lobes, spaced 1/T, fall as 1/f and are near
    /// 3% of the line ten lobes out) of an explained one at least 1/0.3
    /// times stronger is labelled as its window side lobe, Hz.
    pub side_lobe_hz: f64,
}

impl Explainers {
    /// Tolerance for a window T and bin spacing Δf: a quarter of the main
    /// lobe's half width 1/T, and never less than two bins. Interference
    /// between the lobes of neighbouring lines moves a peak by a fraction of
    /// 1/T; a larger tolerance would let unrelated peaks claim a label.
    pub fn tolerance(window_s: f64, df_hz: f64) -> f64 {
        (0.25 / window_s).max(2.0 * df_hz)
    }

    /// The explainers of a scenario up to `fmax_hz`.
    pub fn for_vehicle(vehicle: &Vehicle, window_s: f64, df_hz: f64, fmax_hz: f64) -> Self {
        let wheelbase_hz = vehicle.wheelbase_hz();
        let n = vehicle.axles.count() as f64;
        let wheelbase_orders = wheelbase_hz
            .map(|fwb| {
                (1..=((fmax_hz / fwb).floor() as u32).min(MAX_WHEELBASE_ORDER))
                    .filter(|&m| {
                        let omega = std::f64::consts::TAU * m as f64 * fwb;
                        vehicle.axles.phase_sum(omega, vehicle.speed_m_s).norm() >= 0.9 * n
                    })
                    .collect()
            })
            .unwrap_or_default();
        Explainers {
            track_hz: vehicle.track_hz(),
            wheelbase_hz,
            wheelbase_orders,
            tolerance_hz: Self::tolerance(window_s, df_hz),
            side_lobe_hz: 10.0 / window_s,
        }
    }

    /// What explains a peak at `f`: every harmonic n f_tr and coherent
    /// m f_wb within the tolerance, track first ("1 x V/a, 4 x V/E12");
    /// n = 0 is the mean of the pulse train. None if nothing does.
    pub fn label(&self, f: f64) -> Option<String> {
        let mut parts = Vec::new();
        let n = (f / self.track_hz).round();
        if (f - n * self.track_hz).abs() <= self.tolerance_hz {
            parts.push(if n == 0.0 {
                "mean of the pulses (0 x V/a)".to_string()
            } else {
                format!("{n} x V/a")
            });
        }
        if let Some(fwb) = self.wheelbase_hz {
            let m = (f / fwb).round();
            if m >= 1.0
                && (f - m * fwb).abs() <= self.tolerance_hz
                && self.wheelbase_orders.contains(&(m as u32))
            {
                parts.push(format!("{m} x V/E12"));
            }
        }
        (!parts.is_empty()).then(|| parts.join(", "))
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
    let (left, right) = bases(y);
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
        // Prominence never exceeds height: skip the walk for peaks too low to pass.
        if left_lower && right_lower && y[i] > 0.0 && y[i] >= min_prominence * max {
            let prominence = y[i] - left[i].max(right[j]);
            if prominence >= min_prominence * max {
                peaks.push(Peak {
                    frequency_hz: x[i],
                    amplitude: y[i],
                    prominence,
                    label: None,
                });
            }
        }
        i = j + 1;
    }
    peaks.sort_by(|a, b| b.amplitude.total_cmp(&a.amplitude));
    peaks.truncate(limit);
    peaks
}

/// For every index, [`base`] to the left and to the right, in O(n) with a
/// monotonic stack: each entry holds an index and the minimum of y over the
/// stretch since the previous (strictly higher) entry; a new point pops the
/// entries not higher than itself and merges their minima.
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

/// [`find_peaks`], then label each peak; an unexplained peak close to a
/// stronger explained one is labelled as a side lobe of the window T.
pub fn labelled_peaks(
    x: &[f64],
    y: &[f64],
    explain: &Explainers,
    min_prominence: f64,
    limit: usize,
) -> Vec<Peak> {
    let mut peaks = find_peaks(x, y, min_prominence, limit);
    for p in &mut peaks {
        p.label = explain.label(p.frequency_hz);
    }
    // Strongest first, so every candidate parent has been labelled already.
    for i in 0..peaks.len() {
        if peaks[i].label.is_some() {
            continue;
        }
        let f = peaks[i].frequency_hz;
        let parent = peaks[..i]
            .iter()
            .filter(|q| {
                q.label.is_some()
                    && !is_side_lobe(q)
                    && (q.frequency_hz - f).abs() <= explain.side_lobe_hz
                    && peaks[i].amplitude <= 0.3 * q.amplitude
            })
            .min_by(|a, b| {
                (a.frequency_hz - f)
                    .abs()
                    .total_cmp(&(b.frequency_hz - f).abs())
            });
        if let Some(q) = parent {
            peaks[i].label = Some(format!("{SIDE_LOBE} {:.1} Hz", q.frequency_hz));
        }
    }
    peaks
}

/// Prefix of a side-lobe label.
pub const SIDE_LOBE: &str = "window side lobe of";

/// True if the peak was labelled as a side lobe.
pub fn is_side_lobe(p: &Peak) -> bool {
    p.label.as_deref().is_some_and(|l| l.starts_with(SIDE_LOBE))
}

/// Minimum prominence, as a share of the maximum, of a peak worth reporting.
pub const REPORT_PROMINENCE: f64 = 0.02;

/// The `n` strongest peaks worth reporting: prominence at least
/// [`REPORT_PROMINENCE`] of the maximum, window side lobes left out.
///
/// The same as `labelled_peaks(…)` without its side lobes, cut to `n`, but
/// stops as soon as it has `n` (the side-lobe test looks only at stronger
/// peaks, all of which are already in hand).
pub fn principal_peaks(x: &[f64], y: &[f64], explain: &Explainers, n: usize) -> Vec<Peak> {
    // An underflowed field has no peaks, only rounding noise (or a DC bin).
    if crate::model::check::significant_max(y.iter().copied()).is_none() {
        return Vec::new();
    }
    let mut out: Vec<Peak> = Vec::with_capacity(n.min(y.len()));
    for mut p in find_peaks(x, y, REPORT_PROMINENCE, usize::MAX) {
        if out.len() >= n {
            break;
        }
        p.label = explain.label(p.frequency_hz);
        if p.label.is_none() {
            let f = p.frequency_hz;
            let parent = out.iter().any(|q| {
                q.label.is_some()
                    && (q.frequency_hz - f).abs() <= explain.side_lobe_hz
                    && p.amplitude <= 0.3 * q.amplitude
            });
            if parent {
                continue;
            }
        }
        out.push(p);
    }
    out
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
            for n in [1, 5, 8, 20] {
                let slow: Vec<Peak> =
                    labelled_peaks(&s.frequency_hz, &v, &e, REPORT_PROMINENCE, usize::MAX)
                        .into_iter()
                        .filter(|p| !is_side_lobe(p))
                        .take(n)
                        .collect();
                assert_eq!(
                    principal_peaks(&s.frequency_hz, &v, &e, n),
                    slow,
                    "{name} {speed} n = {n}"
                );
            }
        }
    }

    #[test]
    fn labels() {
        let (leopard, _) = crate::config::load_vehicle("leopard1").unwrap();
        let e = Explainers::for_vehicle(&leopard, 0.5, 0.1, 200.0);
        assert_eq!(e.tolerance_hz, 0.5);
        assert_eq!(e.wheelbase_orders, (1..=20).collect::<Vec<_>>());
        assert_eq!(e.label(22.9).as_deref(), Some("1 x V/a"));
        assert_eq!(e.label(23.4).as_deref(), Some("1 x V/a, 4 x V/E12"));
        assert_eq!(e.label(46.0).as_deref(), Some("2 x V/a"));
        assert_eq!(e.label(11.8).as_deref(), Some("2 x V/E12"));
        assert_eq!(e.label(14.5), None);
        assert_eq!(
            e.label(0.0).as_deref(),
            Some("mean of the pulses (0 x V/a)")
        );
        // Fuchs: E13/E12 = 3.8/1.75 = 2.17 is not an integer, so at the m-th
        // wheelbase harmonic the third axle is in phase only where m E13/E12
        // is close to a whole number; only those orders may explain a peak.
        let (fuchs, _) = crate::config::load_vehicle("fuchs").unwrap();
        let e = Explainers::for_vehicle(&fuchs, 0.5, 0.1, 200.0);
        for m in &e.wheelbase_orders {
            let x = *m as f64 * 3.8 / 1.75;
            assert!((x - x.round()).abs() < 0.2, "m = {m}");
        }
    }
}
