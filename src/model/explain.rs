//! Each mechanism's contribution to the ground velocity on one scale
//! (`seisig spectrum --explain`), so that a user sees which one dominates
//! which band.
//!
//! # The common scale
//!
//! Deterministic lines (the paper's track lines, the engine's tones) and a
//! random process (terrain roughness) are different things: a line has a
//! finite mean square A²/2 at one frequency, a random process a power
//! spectral density. They meet on the one-sided PSD of the observation
//! window T, in (m/s)²/Hz:
//!
//! ```text
//! lines:   S(f) = 2 |V(f)|² / T     (the periodogram of the window; |V(0)|²/T at 0 Hz)
//! random:  S(f) = E|v(f)|² PSD       (its expected one-sided PSD)
//! ```
//!
//! The periodogram of a line of amplitude A integrates to A²/2 over its
//! main lobe (Parseval), so the mean square in any band is the integral of
//! S over it, for both kinds alike ([`Explanation::band_mean_square`]);
//! a line's peak PSD is A² T/2 (grows with T), a random PSD does not
//! depend on T. In dB: 10 log10(S / 1 (m/s)²/Hz); a Fourier amplitude
//! |V| in dB re 1 (m/s)/Hz (the paper's scale) is that minus 10 log10(2/T)
//! (6.0 dB for T = 0.5 s). This is the convention of
//! [`super::roughness::line_psd`], which `spectrum --roughness` uses.
//!
//! Mechanisms of different origin (track, roughness, engine) are taken as
//! uncorrelated: the total adds their PSDs. Two models of one mechanism
//! (the track lines by Eq 11 and by the full wave field) are alternatives:
//! only the one marked `in_total` counts.
//!
//! # Adding a mechanism
//!
//! [`Explanation::add_lines`] for a deterministic spectrum V(f) (a Fourier
//! amplitude in Eq 2's convention), [`Explanation::add_psd`] for a random
//! one; the output (CSV columns, curves, the summary's bands) follows the
//! list.

use num_complex::Complex64;

/// Whether a contribution is deterministic lines or a random process.
#[derive(Debug, Clone, Copy, PartialEq, Eq, serde::Serialize)]
#[serde(rename_all = "lowercase")]
pub enum Nature {
    /// Lines: a Fourier amplitude over the window, shown as 2|V|²/T.
    Lines,
    /// A random process: its expected PSD.
    Random,
}

/// One mechanism's contribution.
#[derive(Debug, Clone, PartialEq)]
pub struct Contribution {
    /// Legend text.
    pub label: String,
    /// Short name for the CSV column (`<name>_psd_m2_s2_per_hz`) and the summary.
    pub name: String,
    /// Lines or random.
    pub nature: Nature,
    /// Whether it counts in the total (false: an alternative model of a
    /// mechanism already counted, shown for comparison).
    pub in_total: bool,
    /// One-sided PSD per bin, (m/s)²/Hz.
    pub psd: Vec<f64>,
}

/// The contributions on one frequency grid.
#[derive(Debug, Clone, PartialEq)]
pub struct Explanation {
    /// Bin frequencies, Hz (0, Δf, …).
    pub frequency_hz: Vec<f64>,
    /// The window T of the line spectra, s.
    pub window_s: f64,
    /// In the order added.
    pub contributions: Vec<Contribution>,
}

/// How much of a band one mechanism holds.
#[derive(Debug, Clone, PartialEq, serde::Serialize)]
pub struct BandShare {
    /// Band edges, Hz.
    pub from_hz: f64,
    /// Upper edge, Hz.
    pub to_hz: f64,
    /// The name of the contribution with the largest mean square in the band.
    pub dominant: String,
    /// Its share of the total mean square in the band, 0-1.
    pub share: f64,
    /// The total's rms in the band, m/s.
    pub total_rms_m_s: f64,
}

impl Explanation {
    /// No contributions yet, on the bins `frequency_hz` of a window `window_s`.
    pub fn new(frequency_hz: Vec<f64>, window_s: f64) -> Self {
        Explanation {
            frequency_hz,
            window_s,
            contributions: Vec::new(),
        }
    }

    /// Add a line spectrum V(f), (m/s)/Hz, as 2|V|²/T.
    pub fn add_lines(&mut self, label: &str, name: &str, in_total: bool, fourier: &[Complex64]) {
        self.contributions.push(Contribution {
            label: label.into(),
            name: name.into(),
            nature: Nature::Lines,
            in_total,
            psd: super::roughness::line_psd(fourier, self.window_s),
        });
    }

    /// Add a random process's expected one-sided PSD, (m/s)²/Hz.
    pub fn add_psd(&mut self, label: &str, name: &str, in_total: bool, psd: Vec<f64>) {
        self.contributions.push(Contribution {
            label: label.into(),
            name: name.into(),
            nature: Nature::Random,
            in_total,
            psd,
        });
    }

    /// The sum of the contributions marked `in_total`, per bin.
    pub fn total(&self) -> Vec<f64> {
        let mut total = vec![0.0; self.frequency_hz.len()];
        for c in self.contributions.iter().filter(|c| c.in_total) {
            total.iter_mut().zip(&c.psd).for_each(|(t, p)| *t += p);
        }
        total
    }

    /// ∫ S df over the bins f_k with lo ≤ f_k < hi (the last band's top
    /// edge included), (m/s)².
    pub fn band_mean_square(&self, psd: &[f64], lo: f64, hi: f64, last: bool) -> f64 {
        let df = match self.frequency_hz.as_slice() {
            [a, b, ..] => b - a,
            _ => 1.0,
        };
        self.frequency_hz
            .iter()
            .zip(psd)
            .filter(|(&f, _)| f >= lo && (f < hi || (last && f <= hi)))
            .map(|(_, p)| p * df)
            .sum()
    }

    /// For each band between consecutive `edges_hz`, the contribution (of
    /// those in the total) with the largest mean square and its share.
    pub fn dominance(&self, edges_hz: &[f64]) -> Vec<BandShare> {
        let total = self.total();
        edges_hz
            .windows(2)
            .enumerate()
            .map(|(i, w)| {
                let last = i + 2 == edges_hz.len();
                let whole = self.band_mean_square(&total, w[0], w[1], last);
                let (name, ms) = self
                    .contributions
                    .iter()
                    .filter(|c| c.in_total)
                    .map(|c| {
                        (
                            c.name.clone(),
                            self.band_mean_square(&c.psd, w[0], w[1], last),
                        )
                    })
                    .fold((String::from("none"), 0.0), |best, x| {
                        if x.1 > best.1 {
                            x
                        } else {
                            best
                        }
                    });
                BandShare {
                    from_hz: w[0],
                    to_hz: w[1],
                    dominant: name,
                    share: if whole > 0.0 { ms / whole } else { 0.0 },
                    total_rms_m_s: whole.sqrt(),
                }
            })
            .collect()
    }
}

/// One-third-octave bands (lower edge, centre, upper edge), Hz: the
/// centres 1000 · 10^(k/10) (IEC 61260's base-ten series), from the band
/// of 5 Hz to the last whose centre is at most `fmax_hz` (its upper edge
/// then clipped to `fmax_hz`).
pub fn third_octave_bands(fmax_hz: f64) -> Vec<(f64, f64, f64)> {
    let half = 10f64.powf(0.05);
    (-23..=40)
        .map(|k| 1000.0 * 10f64.powf(k as f64 / 10.0))
        .filter(|&c| c <= fmax_hz * (1.0 + 1e-9))
        .map(|c| (c / half, c, (c * half).min(fmax_hz)))
        .collect()
}

/// The summary's bands: octaves from 5 Hz (0-5, 5-10, 10-20, …) up to
/// `fmax_hz`, the last ending there.
pub fn octave_edges(fmax_hz: f64) -> Vec<f64> {
    let mut edges = vec![0.0];
    let mut f = 5.0;
    while f < fmax_hz * (1.0 - 1e-9) {
        edges.push(f);
        f *= 2.0;
    }
    edges.push(fmax_hz);
    edges
}

#[cfg(test)]
mod tests {
    use super::*;

    /// A tone of amplitude A over T: its 2|V|²/T integrates to A²/2 over
    /// the bins (Parseval, within the side lobes' leakage beyond ±20/T); a
    /// white PSD S_0 over a band B integrates to S_0 B; the total adds only
    /// what is in it, and the dominance names the larger.
    #[test]
    fn lines_and_psd_on_one_scale() {
        let (t, df, n) = (0.5, 0.01, 20001);
        let f: Vec<f64> = (0..n).map(|k| k as f64 * df).collect();
        let (a, f0) = (2.0e-5, 50.0);
        let sinc = |x: f64| if x == 0.0 { 1.0 } else { x.sin() / x };
        let v: Vec<Complex64> = f
            .iter()
            .map(|&x| {
                let pi = std::f64::consts::PI;
                Complex64::new(
                    0.5 * a * t * (sinc(pi * (x - f0) * t) + sinc(pi * (x + f0) * t)),
                    0.0,
                )
            })
            .collect();
        let mut e = Explanation::new(f, t);
        e.add_lines("tone", "tone", true, &v);
        e.add_psd("white", "white", true, vec![1e-12; n]);
        e.add_psd("other model", "alt", false, vec![1.0; n]);
        let ms = e.band_mean_square(&e.contributions[0].psd, f0 - 40.0, f0 + 40.0, false);
        assert!(
            (ms / (a * a / 2.0) - 1.0).abs() < 0.01,
            "{}",
            ms / (a * a / 2.0)
        );
        let white = e.band_mean_square(&e.contributions[1].psd, 100.0, 200.0, false);
        assert!((white / 1e-10 - 1.0).abs() < 1e-9, "{white}");
        let total = e.total();
        assert_eq!(total[0], e.contributions[0].psd[0] + 1e-12);
        let bands = e.dominance(&[0.0, 30.0, 70.0, 200.0]);
        assert_eq!(bands[1].dominant, "tone");
        assert_eq!(bands[2].dominant, "white");
        // Tone A²/2 = 2e-10 against white 1e-12 × 40 Hz = 4e-11: 5/6.
        let tone = e.band_mean_square(&e.contributions[0].psd, 30.0, 70.0, false);
        let want = tone / (tone + e.band_mean_square(&e.contributions[1].psd, 30.0, 70.0, false));
        assert!((bands[1].share - want).abs() < 1e-12 && (want - 5.0 / 6.0).abs() < 0.01);
    }

    #[test]
    fn third_octaves() {
        let b = third_octave_bands(200.0);
        // 5, 6.3, 8, 10, ..., 200 Hz: 17 bands; edges a factor 10^0.05 from the centre.
        assert_eq!(b.len(), 17);
        assert!((b[0].1 - 5.0119).abs() < 1e-4 && (b[16].1 - 199.53).abs() < 0.01);
        assert!((b[3].2 / b[3].0 - 10f64.powf(0.1)).abs() < 1e-12);
        assert_eq!(b[16].2, 200.0);
    }

    #[test]
    fn octaves() {
        assert_eq!(
            octave_edges(200.0),
            vec![0.0, 5.0, 10.0, 20.0, 40.0, 80.0, 160.0, 200.0]
        );
        assert_eq!(
            octave_edges(160.0),
            vec![0.0, 5.0, 10.0, 20.0, 40.0, 80.0, 160.0]
        );
        assert_eq!(octave_edges(3.0), vec![0.0, 3.0]);
    }
}
