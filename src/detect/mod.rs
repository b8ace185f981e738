//! "Will my sensor hear it?": background noise models ([`noise`]), the
//! chi-square statistics of an energy detector ([`stats`]), and the
//! detection probability of a vehicle at range ρ predicted from the model's
//! steady-state lines ([`crate::signal::SteadyState`], Eqs 2, 7, 10, 11).
//!
//! ## The detectors (docs/physics.md, "Detection")
//!
//! A window of N = round(T_w f_s) samples x_j, j = 0 … N − 1, its DFT
//! X_k = Σ_j x_j e^{−2πijk/N} at f_k = k f_s/N. Under H0 the record is
//! Gaussian noise of one-sided PSD N(f) (through the geophone |H(f)|² N(f)
//! if one is given), and each bin 1 ≤ k < N/2 has
//! P_k = E|X_k|² = (N f_s / 2) N(f_k) (exact for white noise; for coloured
//! noise it holds when N(f) varies little over a bin, 1/T_w), its real and
//! imaginary parts independent with variance P_k/2. The whitened statistic
//!
//! ```text
//! D = Σ_{k ∈ K} 2 |X_k|² / P_k
//! ```
//!
//! is then exactly χ² with 2M degrees of freedom (M = |K| bins). The energy
//! detector takes K = every bin with f_lo ≤ f_k ≤ f_hi; the comb detector
//! the bin nearest each track line n V/a in [f_lo, f_hi] that the profile
//! excites (for the half-sine n = 1 and the even n: the odd harmonics above
//! the first are zero, PHYSICS.md; for a link table or a Fourier series the
//! lines of [`EXCITED_FRACTION`] or more of the largest), each bin once. The threshold is
//! η = χ²_{2M} inverse survival at P_fa, with P_fa per window
//! = (false alarms per hour) × T_w / 3600 for back-to-back windows. With a
//! deterministic signal s_j added, D is noncentral χ²_{2M}(λ),
//! λ = Σ_{k∈K} 2 |S_k|² / P_k (the signal's power in each bin over the
//! noise variance of each of its two parts), and P_d = P(χ'²_{2M}(λ) > η).
//! For a line of amplitude A on a bin in white noise N, λ = A² T_w / N.
//!
//! The signal is the model's steady state at range ρ over the window
//! starting at t = 0 (the lines' phases are the model's): its DFT is taken
//! as it is, so leakage of lines between bins is counted exactly.

pub mod noise;
pub mod optimise;
pub mod pass;
pub mod stats;

pub use noise::{NoiseModel, Peterson, DETECT};

use std::f64::consts::TAU;

use crate::model::check::fmt_value;
use crate::model::track_input::{half_sine_coefficient, ProfileShape};
use crate::model::Scenario;
use crate::signal::{real_dft, Digitiser, Geophone, SteadyState};
use crate::{Error, Result};

/// Most samples in a detector window.
pub const MAX_WINDOW_SAMPLES: usize = 1 << 22;

/// Points of the logarithmic range grid a detection range is bracketed on
/// before bisection.
pub const RANGE_GRID: usize = 64;

/// What the user chooses: window, sample rate, band, false alarms.
#[derive(Debug, Clone, Copy, PartialEq, serde::Serialize)]
pub struct DetectorSpec {
    /// Window T_w, s.
    pub window_s: f64,
    /// Sample rate f_s, Hz.
    pub sample_rate_hz: f64,
    /// Lower band edge f_lo, Hz.
    pub band_lo_hz: f64,
    /// Upper band edge f_hi, Hz (< f_s/2).
    pub band_hi_hz: f64,
    /// False alarms per hour for back-to-back windows.
    pub false_alarms_per_hour: f64,
}

impl DetectorSpec {
    /// Check every quantity (errors of origin [`DETECT`]).
    pub fn validate(&self) -> Result<()> {
        let pos = |key: &str, x: f64| {
            if x.is_finite() && x > 0.0 {
                Ok(())
            } else {
                Err(Error::invalid(
                    DETECT,
                    key,
                    fmt_value(x),
                    "must be finite and > 0",
                ))
            }
        };
        pos("window_s", self.window_s)?;
        pos("sample_rate_hz", self.sample_rate_hz)?;
        pos("band_lo_hz", self.band_lo_hz)?;
        pos("band_hi_hz", self.band_hi_hz)?;
        pos("false_alarms_per_hour", self.false_alarms_per_hour)?;
        let n = (self.window_s * self.sample_rate_hz).round();
        if !(16.0..=MAX_WINDOW_SAMPLES as f64).contains(&n) {
            return Err(Error::invalid(
                DETECT,
                "window_s",
                fmt_value(self.window_s),
                format!(
                    "holds {n} samples at sample_rate_hz {} Hz: allowed 16 to {MAX_WINDOW_SAMPLES}",
                    fmt_value(self.sample_rate_hz)
                ),
            ));
        }
        if self.band_hi_hz <= self.band_lo_hz {
            return Err(Error::invalid(
                DETECT,
                "band_hi_hz",
                fmt_value(self.band_hi_hz),
                format!("must exceed band_lo_hz = {} Hz", fmt_value(self.band_lo_hz)),
            ));
        }
        if self.band_hi_hz >= 0.5 * self.sample_rate_hz {
            return Err(Error::invalid(
                DETECT,
                "band_hi_hz",
                fmt_value(self.band_hi_hz),
                format!(
                    "must be below half of sample_rate_hz, {} Hz (Nyquist)",
                    fmt_value(0.5 * self.sample_rate_hz)
                ),
            ));
        }
        let p = self.p_fa();
        if p >= 1.0 {
            return Err(Error::invalid(
                DETECT,
                "false_alarms_per_hour",
                fmt_value(self.false_alarms_per_hour),
                format!(
                    "gives a false-alarm probability per window of {p} (rate x window_s / 3600): must be < 1"
                ),
            ));
        }
        Ok(())
    }

    /// N = round(T_w f_s).
    pub fn samples(&self) -> usize {
        (self.window_s * self.sample_rate_hz).round() as usize
    }

    /// P_fa per window = rate × T_w / 3600.
    pub fn p_fa(&self) -> f64 {
        self.false_alarms_per_hour * self.window_s / 3600.0
    }

    /// The bins k (1 ≤ k < N/2) with f_lo ≤ k f_s/N ≤ f_hi.
    pub fn band_bins(&self) -> Vec<usize> {
        let n = self.samples();
        let df = self.sample_rate_hz / n as f64;
        (1..n.div_ceil(2))
            .filter(|&k| {
                let f = k as f64 * df;
                f >= self.band_lo_hz * (1.0 - 1e-12) && f <= self.band_hi_hz * (1.0 + 1e-12)
            })
            .collect()
    }

    /// The comb's bins for the paper's half-sine profile: the bin nearest
    /// each excited track line n f_tr in the band (n = 1 and even n), each
    /// once, in increasing order.
    pub fn comb_bins(&self, track_hz: f64) -> Vec<usize> {
        self.comb_bins_for(track_hz, &ProfileShape::HalfSine)
    }

    /// The comb's bins for a vehicle whose link or tread profile is
    /// `shape`: the bin nearest each track line m f_tr in the band that
    /// the profile excites ([`excited_orders`]), each once, increasing.
    pub fn comb_bins_for(&self, track_hz: f64, shape: &ProfileShape) -> Vec<usize> {
        let n = self.samples();
        let df = self.sample_rate_hz / n as f64;
        let orders: Vec<usize> = (1..)
            .take_while(|&m| m as f64 * track_hz <= self.band_hi_hz)
            .filter(|&m| m as f64 * track_hz >= self.band_lo_hz)
            .collect();
        let mut bins: Vec<usize> = excited_orders(shape, &orders)
            .into_iter()
            .map(|m| (m as f64 * track_hz / df).round() as usize)
            .filter(|&k| k >= 1 && 2 * k < n)
            .collect();
        bins.dedup();
        bins
    }
}

/// A line of a tabulated or Fourier profile belongs to the comb when its
/// coefficient |c_m| is at least this fraction of the largest |c_m| among
/// the candidate orders: a table's nominally absent harmonics (a tabulated
/// half-sine's odd orders, ~π²/(2n²) of its lines) stay out.
pub const EXCITED_FRACTION: f64 = 1e-3;

/// The orders among `orders` (each ≥ 1) that `shape` excites. For the
/// half-sine exactly n = 1 and the even n (PHYSICS.md; its odd orders
/// above the first vanish identically); for a table or a Fourier series the
/// orders whose |c_m| reaches [`EXCITED_FRACTION`] of the largest.
pub fn excited_orders(shape: &ProfileShape, orders: &[usize]) -> Vec<usize> {
    if let ProfileShape::HalfSine = shape {
        return orders
            .iter()
            .copied()
            .filter(|&m| half_sine_coefficient(m).is_some())
            .collect();
    }
    let size: Vec<f64> = orders
        .iter()
        .map(|&m| shape.coefficient(m).map_or(0.0, |c| c.norm()))
        .collect();
    let largest = size.iter().copied().fold(0.0, f64::max);
    orders
        .iter()
        .zip(&size)
        .filter(|&(_, &c)| largest > 0.0 && c >= EXCITED_FRACTION * largest)
        .map(|(&m, _)| m)
        .collect()
}

/// Which detector.
#[derive(Debug, Clone, Copy, PartialEq, Eq, serde::Serialize)]
#[serde(rename_all = "lowercase")]
pub enum Kind {
    /// Every bin of the band.
    Energy,
    /// The bins of the track harmonics.
    Comb,
}

/// A detector set up for one noise, sensor and track frequency: bins,
/// per-bin noise powers and thresholds.
#[derive(Debug, Clone)]
pub struct Detector {
    /// The user's choices.
    pub spec: DetectorSpec,
    /// Samples per window.
    pub n: usize,
    /// The energy detector's bins.
    pub energy_bins: Vec<usize>,
    /// The comb detector's bins.
    pub comb_bins: Vec<usize>,
    /// P_k = E|X_k|² under H0 for k = 0 … N/2 (0 where unused).
    pub noise_per_bin: Vec<f64>,
    /// η for the energy detector (χ²_{2M} at P_fa).
    pub threshold_energy: f64,
    /// η for the comb detector.
    pub threshold_comb: f64,
    /// The record is the geophone's output (V).
    pub volts: bool,
    /// The digitiser after the geophone, if any.
    pub digitiser: Option<Digitiser>,
}

impl Detector {
    /// Set up `spec` against `noise` (through `geophone` if given) for a
    /// vehicle whose track line is `track_hz` on the paper's half-sine
    /// profile: the energy detector on every bin of the band, the comb on
    /// the lines in it.
    pub fn new(
        spec: DetectorSpec,
        noise: &NoiseModel,
        geophone: Option<&Geophone>,
        track_hz: f64,
    ) -> Result<Self> {
        Self::for_profile(spec, noise, geophone, track_hz, &ProfileShape::HalfSine)
    }

    /// [`Detector::new`] for a vehicle whose link or tread profile is
    /// `shape`: the comb on the lines that profile excites
    /// ([`DetectorSpec::comb_bins_for`]).
    pub fn for_profile(
        spec: DetectorSpec,
        noise: &NoiseModel,
        geophone: Option<&Geophone>,
        track_hz: f64,
        shape: &ProfileShape,
    ) -> Result<Self> {
        spec.validate()?;
        noise.check_band(spec.band_lo_hz, spec.band_hi_hz)?;
        let energy_bins = spec.band_bins();
        let comb_bins = spec.comb_bins_for(track_hz, shape);
        if !energy_bins.is_empty() && comb_bins.is_empty() {
            return Err(Error::Usage(format!(
                "no track line n x V/a (V/a = {:.4} Hz) lies in the band {} to {} Hz: \
                 the comb detector has no bin",
                track_hz,
                fmt_value(spec.band_lo_hz),
                fmt_value(spec.band_hi_hz)
            )));
        }
        Self::from_bins(spec, noise, geophone, energy_bins, comb_bins)
    }

    /// Set up detectors on given bins (each 1 ≤ k < N/2, increasing):
    /// `energy_bins` for the energy detector, `comb_bins` for the comb.
    pub fn from_bins(
        spec: DetectorSpec,
        noise: &NoiseModel,
        geophone: Option<&Geophone>,
        energy_bins: Vec<usize>,
        comb_bins: Vec<usize>,
    ) -> Result<Self> {
        spec.validate()?;
        let n = spec.samples();
        if energy_bins.is_empty() {
            return Err(Error::invalid(
                DETECT,
                "band_hi_hz",
                fmt_value(spec.band_hi_hz),
                format!(
                    "the band {} to {} Hz holds no DFT bin of the window (spacing 1/window_s = {} Hz): widen it",
                    fmt_value(spec.band_lo_hz),
                    fmt_value(spec.band_hi_hz),
                    fmt_value(spec.sample_rate_hz / n as f64)
                ),
            ));
        }
        if comb_bins.is_empty() {
            return Err(Error::Usage("the comb detector has no bin".into()));
        }
        let df = spec.sample_rate_hz / n as f64;
        let mut noise_per_bin = vec![0.0; n / 2 + 1];
        for &k in energy_bins.iter().chain(&comb_bins) {
            if k == 0 || 2 * k >= n {
                return Err(Error::Usage(format!(
                    "bin {k} is outside 1 to {} (below the Nyquist frequency of {n} samples)",
                    n.div_ceil(2) - 1
                )));
            }
            if noise_per_bin[k] == 0.0 {
                let f = k as f64 * df;
                let mut s = noise.psd(f)?;
                if let Some(g) = geophone {
                    s *= g.response(TAU * f).norm_sqr();
                }
                noise_per_bin[k] = 0.5 * n as f64 * spec.sample_rate_hz * s;
            }
        }
        let det = Detector {
            spec,
            n,
            threshold_energy: 0.0,
            threshold_comb: 0.0,
            energy_bins,
            comb_bins,
            noise_per_bin,
            volts: geophone.is_some(),
            digitiser: None,
        };
        det.check_noise()?;
        Ok(det.with_thresholds())
    }

    /// Every used bin's noise power finite and > 0.
    fn check_noise(&self) -> Result<()> {
        let df = self.spec.sample_rate_hz / self.n as f64;
        match self
            .energy_bins
            .iter()
            .chain(&self.comb_bins)
            .find(|&&k| !(self.noise_per_bin[k].is_finite() && self.noise_per_bin[k] > 0.0))
        {
            Some(&k) => Err(Error::NonFinite(format!(
                "the noise power in bin {k} ({} Hz) is not finite and > 0: check the noise level and the geophone",
                k as f64 * df
            ))),
            None => Ok(()),
        }
    }

    /// The thresholds η of both detectors for their bin counts.
    fn with_thresholds(mut self) -> Self {
        let p_fa = self.spec.p_fa();
        self.threshold_energy = stats::chi2_isf(p_fa, 2.0 * self.energy_bins.len() as f64);
        self.threshold_comb = stats::chi2_isf(p_fa, 2.0 * self.comb_bins.len() as f64);
        self
    }

    /// The same noise, on other bins (each already set up in this
    /// detector): the thresholds follow the bin counts.
    pub fn restrict(&self, energy_bins: Vec<usize>, comb_bins: Vec<usize>) -> Result<Self> {
        if energy_bins.is_empty() || comb_bins.is_empty() {
            return Err(Error::Usage("a detector needs at least one bin".into()));
        }
        if let Some(&k) = energy_bins
            .iter()
            .chain(&comb_bins)
            .find(|&&k| self.noise_per_bin.get(k).is_none_or(|&p| p <= 0.0))
        {
            return Err(Error::Usage(format!(
                "bin {k} is not one of the detector's bins"
            )));
        }
        let mut d = self.clone();
        d.energy_bins = energy_bins;
        d.comb_bins = comb_bins;
        Ok(d.with_thresholds())
    }

    /// Add a digitiser after the geophone: its white noise floor
    /// ([`Digitiser::noise_variance_v2`], σ² per sample, so N σ² per bin)
    /// joins the ground noise in every bin, and [`predict`] reports the
    /// signal's peak against its full scale. Needs a geophone (the
    /// converter digitises volts).
    pub fn with_digitiser(mut self, d: Digitiser) -> Result<Self> {
        if !self.volts {
            return Err(Error::Usage(
                "a digitiser converts the geophone's voltage: give the geophone too".into(),
            ));
        }
        let add = self.n as f64 * d.noise_variance_v2();
        for p in self.noise_per_bin.iter_mut().filter(|p| **p > 0.0) {
            *p += add;
        }
        self.digitiser = Some(d);
        Ok(self)
    }

    /// f of the energy detector's lowest and highest bins, Hz.
    pub fn energy_band_hz(&self) -> (f64, f64) {
        let df = self.spec.sample_rate_hz / self.n as f64;
        let (a, b) = (
            self.energy_bins[0],
            self.energy_bins[self.energy_bins.len() - 1],
        );
        (a as f64 * df, b as f64 * df)
    }

    /// The bins of `kind`.
    pub fn bins(&self, kind: Kind) -> &[usize] {
        match kind {
            Kind::Energy => &self.energy_bins,
            Kind::Comb => &self.comb_bins,
        }
    }

    /// The threshold η of `kind`.
    pub fn threshold(&self, kind: Kind) -> f64 {
        match kind {
            Kind::Energy => self.threshold_energy,
            Kind::Comb => self.threshold_comb,
        }
    }

    /// Σ_{k∈K} 2|X_k|²/P_k of a window `x` of N samples: the statistic D
    /// for a record, and the noncentrality λ for a noise-free signal.
    pub fn statistic(&self, x: &[f64], kind: Kind) -> f64 {
        let spectrum = real_dft(x);
        self.bins(kind)
            .iter()
            .map(|&k| 2.0 * spectrum[k].norm_sqr() / self.noise_per_bin[k])
            .sum()
    }

    /// Does the window `x` cross the threshold of `kind`?
    pub fn detects(&self, x: &[f64], kind: Kind) -> bool {
        self.statistic(x, kind) > self.threshold(kind)
    }

    /// P_d of `kind` for noncentrality λ.
    pub fn pd(&self, lambda: f64, kind: Kind) -> f64 {
        let dof = 2.0 * self.bins(kind).len() as f64;
        stats::ncx2_sf(self.threshold(kind), dof, lambda)
    }
}

/// The model's steady-state signal over one window from t = 0: `sc` at
/// its range, through `geophone` if given (N samples at f_s).
pub fn signal_window(
    sc: &Scenario,
    det: &Detector,
    geophone: Option<&Geophone>,
) -> Result<Vec<f64>> {
    let mut steady = SteadyState::new(sc, det.spec.sample_rate_hz)?;
    if let Some(g) = geophone {
        steady = steady.through(g);
    }
    Ok(steady.record(0.0, det.spec.sample_rate_hz, det.n).samples)
}

/// The prediction at one range.
#[derive(Debug, Clone, Copy, PartialEq, serde::Serialize)]
pub struct Prediction {
    /// ρ, m.
    pub range_m: f64,
    /// λ of the energy detector.
    pub lambda_energy: f64,
    /// λ of the comb detector.
    pub lambda_comb: f64,
    /// P_d of the energy detector.
    pub pd_energy: f64,
    /// P_d of the comb detector.
    pub pd_comb: f64,
    /// 10 log10 λ_energy, dB (for one line on a bin: A² T_w / N).
    pub snr_db: f64,
    /// The signal's largest |x| over the window, m/s (V through a geophone).
    pub peak: f64,
    /// The peak reaches the digitiser's full scale (false without one).
    pub clipped: bool,
}

/// P_d of both detectors for `sc` moved to `range_m`.
pub fn predict(
    sc: &Scenario,
    range_m: f64,
    det: &Detector,
    geophone: Option<&Geophone>,
) -> Result<Prediction> {
    let mut s = sc.clone();
    s.range_m =
        crate::model::check::require("range_m", range_m, crate::model::check::Bound::Positive)
            .map_err(|e| e.with_origin(crate::model::pipeline::SCENARIO))?;
    let x = signal_window(&s, det, geophone)?;
    let lambda_energy = det.statistic(&x, Kind::Energy);
    let lambda_comb = det.statistic(&x, Kind::Comb);
    let peak = x.iter().fold(0.0_f64, |m, v| m.max(v.abs()));
    Ok(Prediction {
        peak,
        clipped: det.digitiser.is_some_and(|d| peak >= d.full_scale_v),
        range_m,
        lambda_energy,
        lambda_comb,
        pd_energy: det.pd(lambda_energy, Kind::Energy),
        pd_comb: det.pd(lambda_comb, Kind::Comb),
        snr_db: 10.0 * lambda_energy.log10(),
    })
}

/// Where P_d ≥ the target ends.
#[derive(Debug, Clone, Copy, PartialEq, serde::Serialize)]
#[serde(tag = "kind", content = "range_m", rename_all = "snake_case")]
pub enum Reach {
    /// The largest ρ with P_d ≥ target, m.
    Range(f64),
    /// P_d < target already at the search's shortest range, m.
    Below(f64),
    /// P_d ≥ target still at the search's longest range, m.
    Beyond(f64),
}

impl Reach {
    /// The range if found, None otherwise.
    pub fn range_m(self) -> Option<f64> {
        match self {
            Reach::Range(r) => Some(r),
            _ => None,
        }
    }
}

/// A detection range and whether P_d fell monotonically over the search.
#[derive(Debug, Clone, Copy, PartialEq, serde::Serialize)]
pub struct DetectionRange {
    /// The result.
    pub reach: Reach,
    /// The search grid's ranges with P_d ≥ the target form one run from
    /// its shortest range: P_d crosses the target once (else the result is
    /// the largest ρ found, and the summary says P_d is not monotonic).
    pub monotonic: bool,
}

/// The largest ρ in [`lo_m`, `hi_m`] with P_d of `kind` ≥ `target`:
/// bracketed on [`RANGE_GRID`] log-spaced ranges, then bisected on log ρ to
/// a relative 1e-6.
pub fn detection_range(
    sc: &Scenario,
    det: &Detector,
    geophone: Option<&Geophone>,
    kind: Kind,
    target: f64,
    lo_m: f64,
    hi_m: f64,
) -> Result<DetectionRange> {
    if !(target > 0.0 && target < 1.0) {
        return Err(Error::invalid(
            DETECT,
            "detection_probability",
            fmt_value(target),
            "must be strictly between 0 and 1",
        ));
    }
    largest_range(
        |r| {
            let p = predict(sc, r, det, geophone)?;
            Ok(match kind {
                Kind::Energy => p.pd_energy,
                Kind::Comb => p.pd_comb,
            })
        },
        target,
        lo_m,
        hi_m,
        RANGE_GRID,
        1e-6,
    )
}

/// The largest ρ in [`lo_m`, `hi_m`] within which the signal's peak
/// reaches the digitiser's full scale (the sensor saturates there), as
/// [`detection_range`] searches; None without a digitiser.
pub fn clipping_range(
    sc: &Scenario,
    det: &Detector,
    geophone: Option<&Geophone>,
    lo_m: f64,
    hi_m: f64,
) -> Result<Option<DetectionRange>> {
    let Some(d) = det.digitiser else {
        return Ok(None);
    };
    largest_range(
        |r| Ok(predict(sc, r, det, geophone)?.peak),
        d.full_scale_v,
        lo_m,
        hi_m,
        RANGE_GRID,
        1e-6,
    )
    .map(Some)
}

/// The largest ρ in [lo, hi] with `value(ρ)` ≥ `target`: bracketed on
/// `points` log-spaced ranges, then bisected on log ρ to a relative `tol`;
/// `monotonic` when the grid's points at or above the target are one run
/// from the shortest range (the value crosses the target once there).
pub fn largest_range(
    value: impl Fn(f64) -> Result<f64>,
    target: f64,
    lo_m: f64,
    hi_m: f64,
    points: usize,
    tol: f64,
) -> Result<DetectionRange> {
    // The grid, then about log2(grid step / tol) bisection steps.
    let steps = ((hi_m / lo_m).ln() / (points - 1) as f64 / tol)
        .log2()
        .ceil()
        .max(0.0);
    crate::progress::expect(points as u64 + steps as u64);
    let value = |r: f64| {
        crate::progress::advance(1);
        value(r)
    };
    let (a, b) = (lo_m.ln(), hi_m.ln());
    let grid: Vec<f64> = (0..points)
        .map(|i| match i {
            0 => lo_m,
            i if i == points - 1 => hi_m,
            i => (a + (b - a) * i as f64 / (points - 1) as f64).exp(),
        })
        .collect();
    let values = grid
        .iter()
        .map(|&r| value(r))
        .collect::<Result<Vec<f64>>>()?;
    let last = values.iter().rposition(|&p| p >= target);
    let monotonic = match last {
        Some(i) => values[..i].iter().all(|&p| p >= target),
        None => true,
    };
    let Some(i) = last else {
        return Ok(DetectionRange {
            reach: Reach::Below(lo_m),
            monotonic,
        });
    };
    if i == points - 1 {
        return Ok(DetectionRange {
            reach: Reach::Beyond(hi_m),
            monotonic,
        });
    }
    let (mut l, mut h) = (grid[i].ln(), grid[i + 1].ln());
    while h - l > tol {
        let m = 0.5 * (l + h);
        if value(m.exp())? >= target {
            l = m;
        } else {
            h = m;
        }
    }
    Ok(DetectionRange {
        reach: Reach::Range(l.exp()),
        monotonic,
    })
}
