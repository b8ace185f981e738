//! Track or tyre-tread input: the half-sine profile under each wheel (Eq 1)
//! and its Fourier integral over the observation window T (Eq 2).
//!
//! A wheel rolling at speed V over links (or tread blocks) of pitch a sees
//! the elevation
//!
//! ```text
//! z_r(t) = z_max · max(sin(2π f_tr t), 0),   f_tr = V/a,   −T/2 ≤ t ≤ T/2   (Eq 1)
//! ```
//!
//! a half-wave rectified sine, and
//!
//! ```text
//! z_r(ω) = ∫_{−T/2}^{T/2} z_r(t) e^{−iωt} dt                               (Eq 2)
//! ```
//!
//! Two evaluations of Eq 2 live here: [`FftTransform`], the fast path (the
//! trapezoidal rule on a uniform grid, zero-padded and summed by one real
//! FFT), and [`TrackInput::transform_exact`], the exact closed form, kept as
//! the slow oracle that the fast path is tested against.

use std::f64::consts::{PI, TAU};
use std::sync::Arc;

use num_complex::Complex64;
use realfft::RealToComplex;

use super::link_profile::{FourierSeries, LinkTable};
use super::phasor::{unit, Phasors};

use super::check::{require, Bound};
use crate::{Error, Result};

/// The shape of one period of the irregularity under a wheel, of unit
/// scale: [`Profile::height_m`] times it is the input in metres.
#[derive(Debug, Clone, PartialEq)]
pub enum ProfileShape {
    /// Half-wave rectified sine, one pulse per pitch (Eq 1): p(u) =
    /// max(sin 2πu, 0).
    HalfSine,
    /// A table of nodes joined by straight lines ([`LinkTable`]).
    Table(LinkTable),
    /// A finite Fourier series ([`FourierSeries`]).
    Fourier(FourierSeries),
}

impl ProfileShape {
    /// The spellings accepted in TOML files (`shape = ...`).
    pub const NAMES: &'static [&'static str] = &["half-sine", "table", "fourier"];

    /// The TOML spelling of this shape.
    pub fn name(&self) -> &'static str {
        match self {
            ProfileShape::HalfSine => "half-sine",
            ProfileShape::Table(_) => "table",
            ProfileShape::Fourier(_) => "fourier",
        }
    }

    /// The Fourier coefficient c_m of p(u) = c_0 + Σ_{m≥1} (c_m e^{i2πmu} +
    /// c.c.) (PHYSICS.md's convention), None where the shape has none: the
    /// half-sine's odd m > 1 ([`half_sine_coefficient`]), a series' m beyond
    /// its last harmonic or with both amplitudes 0. A table has every m.
    pub fn coefficient(&self, m: usize) -> Option<Complex64> {
        match self {
            ProfileShape::HalfSine => half_sine_coefficient(m),
            ProfileShape::Table(t) => Some(t.coefficient(m)),
            ProfileShape::Fourier(f) => f.coefficient(m),
        }
    }

    /// p(u), periodic in the phase u (in periods; u = 0 at t = 0).
    pub fn value_at(&self, u: f64) -> f64 {
        match self {
            ProfileShape::HalfSine => (2.0 * PI * u).sin().max(0.0),
            ProfileShape::Table(t) => t.value_at(u),
            ProfileShape::Fourier(f) => f.value_at(u),
        }
    }
}

/// Track links or tyre tread: pitch a and pulse height z_max (Table 1),
/// and the shape of one period.
#[derive(Debug, Clone, PartialEq)]
pub struct Profile {
    /// Pulse shape.
    shape: ProfileShape,
    /// Track / tread pitch a, m.
    pitch_m: f64,
    /// Magnitude of the discontinuity z_r,max, m.
    height_m: f64,
}

impl Profile {
    /// Pulse shape.
    pub fn shape(&self) -> &ProfileShape {
        &self.shape
    }

    /// Track / tread pitch a, m.
    pub fn pitch_m(&self) -> f64 {
        self.pitch_m
    }

    /// Magnitude of the discontinuity z_r,max, m: the scale of the shape
    /// (the half-sine's pulse height; a table's or a series' peak-to-peak
    /// height, [`Profile::from_table`], [`Profile::from_fourier`]).
    pub fn height_m(&self) -> f64 {
        self.height_m
    }

    /// A tabulated profile in metres ([`LinkTable`], heights in m) of pitch
    /// `pitch_m`: its shape scaled to unit peak-to-peak height, and that
    /// height as z_max (checked as by [`Profile::new`]).
    pub fn from_table(table: LinkTable, pitch_m: f64) -> Result<Self> {
        let height_m = table.peak_to_peak();
        Profile::new(
            ProfileShape::Table(table.divided(height_m)),
            pitch_m,
            height_m,
        )
    }

    /// A profile given by its Fourier series in metres ([`FourierSeries`])
    /// of pitch `pitch_m`: scaled to unit (sampled) peak-to-peak height, and
    /// that height as z_max (checked as by [`Profile::new`]).
    pub fn from_fourier(series: FourierSeries, pitch_m: f64) -> Result<Self> {
        let height_m = series.peak_to_peak();
        if height_m == 0.0 {
            return Err(Error::invalid(
                super::check::MODEL,
                "profile.height_m",
                "0",
                "must be > 0: the series' harmonics are too small to sample",
            ));
        }
        Profile::new(
            ProfileShape::Fourier(series.divided(height_m)),
            pitch_m,
            height_m,
        )
    }

    /// Checked constructor: pitch > 0, 0 <= height <= pitch/2 (the model
    /// takes small irregularities: a pulse taller than half its own length
    /// is not a track link or a tread block).
    pub fn new(shape: ProfileShape, pitch_m: f64, height_m: f64) -> Result<Self> {
        let pitch_m = require("profile.pitch_m", pitch_m, Bound::Positive)?;
        let height_m = require("profile.height_m", height_m, Bound::NonNegative)?;
        if height_m > 0.5 * pitch_m {
            return Err(crate::Error::invalid(
                super::check::MODEL,
                "profile.height_m",
                super::check::fmt_value(height_m),
                format!(
                    "must be small against profile.pitch_m: at most pitch_m/2 = {} m",
                    0.5 * pitch_m
                ),
            ));
        }
        Ok(Profile {
            shape,
            pitch_m,
            height_m,
        })
    }
}

/// The input seen by one wheel at one speed over one window (Eq 1).
#[derive(Debug, Clone, PartialEq)]
pub struct TrackInput {
    /// Shape of one period (of unit scale).
    shape: ProfileShape,
    /// Pulse (track / tread) frequency f_tr = V/a, Hz.
    f_tr: f64,
    /// Pulse height z_max, m.
    z_max: f64,
    /// Observation window T, s (centred on t = 0).
    window_s: f64,
}

impl TrackInput {
    /// Pulse (track / tread) frequency f_tr = V/a, Hz.
    pub fn f_tr(&self) -> f64 {
        self.f_tr
    }

    /// Pulse height z_max, m.
    pub fn z_max(&self) -> f64 {
        self.z_max
    }

    /// Observation window T, s (centred on t = 0).
    pub fn window_s(&self) -> f64 {
        self.window_s
    }

    /// The input of `profile` at `speed_m_s` over a window of `window_s`
    /// (checked: speed and window > 0).
    pub fn new(profile: &Profile, speed_m_s: f64, window_s: f64) -> Result<Self> {
        let speed_m_s = require("speed_m_s", speed_m_s, Bound::Positive)?;
        let window_s = require("window_s", window_s, Bound::Positive)?;
        Ok(TrackInput {
            shape: profile.shape.clone(),
            f_tr: speed_m_s / profile.pitch_m,
            z_max: profile.height_m,
            window_s,
        })
    }

    /// z_r(t), Eq 1 (or the profile's shape); zero outside the window.
    pub fn displacement(&self, t: f64) -> f64 {
        if t.abs() > 0.5 * self.window_s {
            return 0.0;
        }
        match &self.shape {
            ProfileShape::HalfSine => self.z_max * (2.0 * PI * self.f_tr * t).sin().max(0.0),
            shape => self.z_max * shape.value_at(t * self.f_tr),
        }
    }

    /// Eq 2 in closed form: the sum over every positive half cycle
    /// [k/f_tr, k/f_tr + 1/(2 f_tr)], clipped to the window, of
    /// ∫ z_max sin(Ωt) e^{−iωt} dt = (z_max/2i)[I(Ω−ω) − I(−Ω−ω)],
    /// I(β) = ∫_a^b e^{iβt} dt = (b−a) e^{iβ(a+b)/2} sinc(β(b−a)/2), Ω = 2π f_tr.
    ///
    /// The sinc form is exact and stable at ω = Ω. Cost: one term per pulse
    /// in the window; this is the slow oracle for [`FftTransform`].
    ///
    /// A table's is the same sum over its segments
    /// ([`LinkTable::integral`]), a Fourier series' the sum over its
    /// harmonics ([`FourierSeries::window_transform`]): both exact.
    pub fn transform_exact(&self, omega: f64) -> Complex64 {
        let half = 0.5 * self.window_s;
        match &self.shape {
            ProfileShape::HalfSine => {}
            ProfileShape::Table(t) => {
                return self.z_max * t.integral(self.f_tr, -half, half, omega);
            }
            ProfileShape::Fourier(f) => {
                return self.z_max * f.window_transform(self.f_tr, self.window_s, omega);
            }
        }
        let period = 1.0 / self.f_tr;
        let big_omega = 2.0 * PI * self.f_tr;
        let first = (-half * self.f_tr).floor() as i64 - 1;
        let last = (half * self.f_tr).ceil() as i64 + 1;
        let mut sum = Complex64::new(0.0, 0.0);
        for k in first..=last {
            let a = (k as f64 * period).max(-half);
            let b = ((k as f64 + 0.5) * period).min(half);
            if b <= a {
                continue;
            }
            sum += exp_integral(big_omega - omega, a, b) - exp_integral(-big_omega - omega, a, b);
        }
        // 1/(2i) = −i/2
        sum * Complex64::new(0.0, -0.5 * self.z_max)
    }
}

impl TrackInput {
    /// Eq 2 in closed form on the grid ω_k = 2π k Δf, k = 0 … n_bins−1,
    /// fast: every pulse's integral is the antiderivative
    /// F(t) = e^{−iωt}(−iω sin Ωt − Ω cos Ωt)/(Ω² − ω²) at its two ends, the
    /// ends at the half periods jP/2 (P = 1/f_tr) add one geometric series,
    ///
    /// ```text
    /// Σ_{j=j0}^{j1} e^{−iωjP/2} = e^{−iω(j0+j1)P/4} · sin(MωP/4)/sin(ωP/4),
    /// ```
    ///
    /// and the (at most two) ends at the window's edges ±T/2 add their own
    /// terms (`WholePulses`). Every factor is a unit phasor in ω_k,
    /// advanced by [`Phasors`] with one complex product per bin, and a bin
    /// costs one division; near the resonance and the even harmonics, the
    /// pulse-by-pulse closed form (`WholePulses::special`). Equal to
    /// [`Self::transform_exact`] (tested to 1e-12 of the maximum); cost
    /// independent of the number of pulses.
    pub fn transform_grid(&self, df_hz: f64, n_bins: usize) -> Vec<Complex64> {
        let mut out = vec![Complex64::new(0.0, 0.0); n_bins];
        self.transform_grid_into(df_hz, &mut out);
        out
    }

    /// [`Self::transform_grid`] into `out` (one bin per element, the same
    /// numbers bit for bit), for a caller that reuses its buffer across
    /// speeds (a sweep).
    ///
    /// A table's periods are summed the same way
    /// ([`LinkTable::transform_grid_into`]); a Fourier series' closed form
    /// is already a sum over its harmonics.
    pub fn transform_grid_into(&self, df_hz: f64, out: &mut [Complex64]) {
        match &self.shape {
            ProfileShape::HalfSine => {}
            ProfileShape::Table(t) => {
                t.transform_grid_into(self.f_tr, self.window_s, df_hz, out);
                out.iter_mut().for_each(|o| *o *= self.z_max);
                return;
            }
            ProfileShape::Fourier(f) => {
                for (k, o) in out.iter_mut().enumerate() {
                    let omega = TAU * df_hz * k as f64;
                    *o = self.z_max * f.window_transform(self.f_tr, self.window_s, omega);
                }
                return;
            }
        }
        let d_omega = 2.0 * PI * df_hz;
        let Some(plan) = self.whole_pulses() else {
            // Less than one whole pulse: the pulse-by-pulse sum is short.
            for (k, o) in out.iter_mut().enumerate() {
                *o = self.transform_exact(d_omega * k as f64);
            }
            return;
        };
        let mut centre = Phasors::new(plan.centre, d_omega);
        let mut quarter = Phasors::new(plan.quarter, d_omega);
        let mut m_quarter = Phasors::new(plan.m_quarter, d_omega);
        let mut edge = Phasors::new(plan.half_window, d_omega);
        for (k, o) in out.iter_mut().enumerate() {
            let at = BinPhasors {
                centre: centre.next().unwrap_or_default(),
                quarter_im: quarter.next().unwrap_or_default().im,
                m_quarter_im: m_quarter.next().unwrap_or_default().im,
                edge: edge.next().unwrap_or_default(),
            };
            *o = plan.value(d_omega * k as f64, &at) * self.z_max;
        }
    }

    /// The closed form's parameters on the grid of spacing `df_hz` for a
    /// half-sine input with at least one whole pulse in the window (None
    /// otherwise): what [`Self::transform_grid_into`] evaluates, shared
    /// with the sweep's four-speed kernel so that both compute the same
    /// numbers.
    pub(crate) fn whole_pulses(&self) -> Option<WholePulses> {
        if self.shape != ProfileShape::HalfSine {
            return None;
        }
        let period = 1.0 / self.f_tr;
        let half = 0.5 * self.window_s;
        let k_lo = (-half / period).ceil() as i64;
        let k_hi = ((half - 0.5 * period) / period).floor() as i64;
        let n_full = k_hi - k_lo + 1;
        if n_full < 1 {
            return None;
        }
        let big_omega = 2.0 * PI * self.f_tr;
        // Edge pulses clipped by the window (the whole pulse J(ω) has a
        // closed form of its own, [`whole_pulse`]).
        let left = ((k_lo - 1) as f64 * period).max(-half)..((k_lo - 1) as f64 + 0.5) * period;
        let right = ((k_hi + 1) as f64 * period)..(((k_hi + 1) as f64 + 0.5) * period).min(half);
        let segment = |r: std::ops::Range<f64>| {
            (r.end > r.start).then(|| Segment::new(r.start, r.end, big_omega))
        };
        let segments = [segment(left), segment(right)];
        let (l, r) = (
            f64::from(u8::from(segments[0].is_some())),
            f64::from(u8::from(segments[1].is_some())),
        );
        // The half periods t_j = jP/2, j0 … j1, that bound a pulse in the
        // window: the whole pulses' and the inner ends of the edge pulses.
        let j0 = 2 * k_lo - segments[0].is_some() as i64;
        let j1 = 2 * k_hi + 1 + segments[1].is_some() as i64;
        let (sin_edge, cos_edge) = (big_omega * half).sin_cos();
        let n = n_full as f64;
        Some(WholePulses {
            period,
            big_omega,
            n_full,
            z_max: self.z_max,
            segments,
            shift: -0.5 * period * (k_lo + k_hi) as f64,
            half_step: 0.5 * period,
            n_half_step: 0.5 * n * period,
            centre: -0.25 * period * (j0 + j1) as f64,
            quarter: -0.25 * period,
            m_quarter: -0.25 * (j1 - j0 + 1) as f64 * period,
            half_window: half,
            edge_sin: sin_edge,
            edge_cos: big_omega * cos_edge,
            edge_lambda: l - r,
            edge_mu: l + r,
        })
    }
}

/// Eq 2's closed form for one speed ([`TrackInput::whole_pulses`]): the
/// whole pulses k_lo … k_hi and the edge pulses clipped by the window.
///
/// With the antiderivative F(t) = e^{−iωt}(−iω sin Ωt − Ω cos Ωt)/q of
/// sin(Ωt) e^{−iωt}, q = Ω² − ω², every pulse's integral is F at its
/// ends. Where a pulse ends at a half period t_j = jP/2, sin Ωt_j = 0 and
/// the end adds Ω e^{−iωt_j}/q, so those ends add Ω/q times the geometric
/// series over the half periods j0 … j1 (M terms) that bound a pulse in
/// the window,
///
/// ```text
/// Σ_{j0}^{j1} e^{−iωjP/2} = e^{−iω(j0+j1)P/4} · sin(MωP/4)/sin(ωP/4),
/// ```
///
/// and an edge pulse clipped by the window at ∓T/2 adds ∓F(∓T/2): with
/// s = sin(ΩT/2), v = Ω cos(ΩT/2), u = ωs and e^{iωT/2} = e_r + i e_i,
/// W = (L − R)(v e_r + u e_i) + i (L + R)(v e_i − u e_r), L, R ∈ {0, 1}
/// for the edge pulses present. So z_r(ω) = z_max (Ω Σ + W)/q.
pub(crate) struct WholePulses {
    /// P = 1/f_tr, s.
    pub period: f64,
    /// Ω = 2π f_tr, rad/s.
    pub big_omega: f64,
    /// n = k_hi − k_lo + 1 ≥ 1.
    pub n_full: i64,
    /// z_max, m.
    pub z_max: f64,
    /// The clipped pulses at the left and the right edge, where there are.
    pub segments: [Option<Segment>; 2],
    /// The pulse-by-pulse form's c (e^{icω}, [`WholePulses::special`]): the
    /// centring −P(k_lo + k_hi)/2, P/2, nP/2.
    pub shift: f64,
    pub half_step: f64,
    pub n_half_step: f64,
    /// The half-period series' c: −P(j0 + j1)/4, −P/4, −MP/4; and T/2.
    pub centre: f64,
    pub quarter: f64,
    pub m_quarter: f64,
    pub half_window: f64,
    /// s = sin(ΩT/2), v = Ω cos(ΩT/2), L − R, L + R.
    pub edge_sin: f64,
    pub edge_cos: f64,
    pub edge_lambda: f64,
    pub edge_mu: f64,
}

/// The phasors of one bin ω that [`WholePulses::value`] combines:
/// e^{−iω(j0+j1)P/4}, Im e^{−iωP/4}, Im e^{−iωMP/4} and e^{iωT/2}.
#[derive(Clone, Copy, Debug)]
pub(crate) struct BinPhasors {
    pub centre: Complex64,
    pub quarter_im: f64,
    pub m_quarter_im: f64,
    pub edge: Complex64,
}

impl WholePulses {
    /// Whether bin ω is off the points where [`Self::value`]'s quotient
    /// loses accuracy: the resonance ω = Ω (within [`RESONANCE_BAND`],
    /// where Ω Σ + W and q vanish together) and the even harmonics of 1/P
    /// (|sin(ωP/4)| at most [`SERIES_FROM`]).
    #[inline(always)]
    pub(crate) fn is_plain(&self, omega: f64, quarter_im: f64) -> bool {
        (self.big_omega - omega).abs() > RESONANCE_BAND * self.big_omega
            && quarter_im.abs() > SERIES_FROM
    }

    /// Eq 2 at bin ω without the factor z_max: (Ω Σ + W)/q with one
    /// division a bin (r₂ = 1/(q sin(ωP/4)); Σ/q and 1/q are its
    /// products). Off the plain bins ([`Self::is_plain`]): [`Self::special`].
    /// The sweep's four-speed kernel (`sweep::lanes`) performs these
    /// operations in this order, so both give the same numbers bit for bit.
    #[inline]
    pub(crate) fn value(&self, omega: f64, at: &BinPhasors) -> Complex64 {
        if !self.is_plain(omega, at.quarter_im) {
            return self.special(omega);
        }
        let (below, above) = (self.big_omega - omega, self.big_omega + omega);
        let q = below * above;
        let r2 = 1.0 / (q * at.quarter_im);
        let g = self.big_omega * (at.m_quarter_im * r2);
        let u = omega * self.edge_sin;
        let a = self.edge_cos * at.edge.re + u * at.edge.im;
        let b = self.edge_cos * at.edge.im - u * at.edge.re;
        let w = Complex64::new(self.edge_lambda * a, self.edge_mu * b);
        let inv_q = at.quarter_im * r2;
        at.centre.scale(g) + w.scale(inv_q)
    }

    /// Eq 2 at ω without z_max, pulse by pulse in closed form: one whole
    /// pulse's [`whole_pulse`] (its sinc form at resonance), times the
    /// centring phasor and the train's [`dirichlet`] kernel (its limit at
    /// the harmonics), plus each edge pulse's sinc form (its series near
    /// x = 0). Stable everywhere; the phasors from [`unit`] at ω.
    pub(crate) fn special(&self, omega: f64) -> Complex64 {
        let h = unit(self.half_step * omega);
        let sn = unit(self.n_half_step * omega).im;
        let j = whole_pulse(omega, self.big_omega, self.period, h);
        let d = dirichlet(h.im, sn, omega, self.period, self.n_full);
        let mut z = j * unit(self.shift * omega) * d;
        for seg in self.segments.iter().flatten() {
            z += seg.value(omega);
        }
        z
    }
}

/// One whole pulse, J(ω) = ∫_0^{P/2} sin(Ωt) e^{−iωt} dt = Ω (1 + e^{−iωP/2})
/// / (Ω² − ω²) from h = e^{iωP/2}; 0/0 at ω = Ω: there (within
/// [`RESONANCE_BAND`]), the sinc form.
#[inline]
pub(crate) fn whole_pulse(omega: f64, big_omega: f64, period: f64, h: Complex64) -> Complex64 {
    if (omega - big_omega).abs() > RESONANCE_BAND * big_omega {
        big_omega * (1.0 + h.conj()) / (big_omega * big_omega - omega * omega)
    } else {
        (exp_integral(big_omega - omega, 0.0, 0.5 * period)
            - exp_integral(-big_omega - omega, 0.0, 0.5 * period))
            * Complex64::new(0.0, -0.5)
    }
}

/// sin(nωP/2)/sin(ωP/2) from s1 = sin(ωP/2) and sn = sin(nωP/2), n =
/// `n_full` pulses of period P: the ratio where |s1| is not small, and near
/// a harmonic of 1/P, sin(nε)/sin(ε) with ε = ωP/2 − mπ and its sign.
pub(crate) fn dirichlet(s1: f64, sn: f64, omega: f64, period: f64, n_full: i64) -> f64 {
    let n = n_full as f64;
    if s1.abs() > DIRICHLET_FROM {
        sn / s1
    } else {
        // Near a harmonic of f_tr: sin(nε)/sin(ε) with ε = ωP/2 − mπ.
        let m = (omega * period / (2.0 * PI)).round();
        let eps = 0.5 * omega * period - m * PI;
        let sign = if (m as i64 * (n_full - 1)) % 2 == 0 {
            1.0
        } else {
            -1.0
        };
        sign * if eps.abs() < 1e-300 {
            n
        } else {
            (n * eps).sin() / eps.sin()
        }
    }
}

/// Σ_{k=k_lo}^{k_hi} e^{−iωkP} = e^{−iωP(k_lo+k_hi)/2} · sin(nωP/2)/sin(ωP/2),
/// n = k_hi − k_lo + 1 ≥ 1: the sum over the copies of one period, shifted
/// by kP, of a periodic input ([`dirichlet`] near the harmonics).
pub(crate) fn pulse_train_sum(omega: f64, period: f64, k_lo: i64, k_hi: i64) -> Complex64 {
    let n_full = k_hi - k_lo + 1;
    let s1 = (0.5 * omega * period).sin();
    let sn = (0.5 * n_full as f64 * omega * period).sin();
    Complex64::from_polar(1.0, -0.5 * omega * period * (k_lo + k_hi) as f64)
        * dirichlet(s1, sn, omega, period, n_full)
}

/// ∫_a^b sin(Ωt) e^{−iωt} dt on the grid, one bin after another:
/// (1/2i)[I(Ω−ω) − I(−Ω−ω)], I(β) = L e^{iβm} sinc(βL/2), m = (a+b)/2,
/// L = b−a, with e^{−iωm} and e^{−iωL/2} advanced as phasors.
pub(crate) struct Segment {
    /// L = b − a, s.
    pub len: f64,
    big_omega: f64,
    /// e^{±iΩL/2} and e^{±iΩm}, for +Ω and −Ω.
    const_half: [Complex64; 2],
    const_mid: [Complex64; 2],
    /// −m and −L/2: the phasors e^{−iωm}, e^{−iωL/2} are e^{icω}.
    centre_c: f64,
    half_len_c: f64,
}

impl Segment {
    fn new(a: f64, b: f64, big_omega: f64) -> Self {
        let (len, mid) = (b - a, 0.5 * (a + b));
        let e = |x: f64| Complex64::from_polar(1.0, x);
        Segment {
            len,
            big_omega,
            const_half: [e(0.5 * big_omega * len), e(-0.5 * big_omega * len)],
            const_mid: [e(big_omega * mid), e(-big_omega * mid)],
            centre_c: -mid,
            half_len_c: -0.5 * len,
        }
    }

    /// The pulse's integral at ω, each sinc in its stable form (the series
    /// near x = 0).
    fn value(&self, omega: f64) -> Complex64 {
        let c = unit(self.centre_c * omega);
        let h = unit(self.half_len_c * omega);
        let mut total = Complex64::new(0.0, 0.0);
        for (i, (sign, s)) in [(1.0, self.big_omega), (-1.0, -self.big_omega)]
            .into_iter()
            .enumerate()
        {
            // I(β) with β = s − ω.
            let beta = s - omega;
            let x = 0.5 * beta * self.len;
            let sinc = if x.abs() < SINC_SERIES_BELOW {
                let x2 = x * x;
                1.0 - x2 / 6.0 + x2 * x2 / 120.0
            } else {
                // sin(βL/2) = Im(e^{isL/2} e^{−iωL/2})
                (self.const_half[i] * h).im / x
            };
            let phase = self.const_mid[i] * c;
            total += sign * self.len * sinc * phase;
        }
        total * Complex64::new(0.0, -0.5)
    }
}

/// Relative distance |ω − Ω|/Ω within which one pulse's integral is taken
/// in its sinc form, not Ω(1 + e^{−iωP/2})/(Ω² − ω²): that quotient loses
/// about ε/1e-3 ≈ 2e-13 relative to cancellation at the edge (a bound).
pub(crate) const RESONANCE_BAND: f64 = 1e-3;

/// |sin ε| above which the pulse train's Dirichlet kernel is the ratio
/// sin(nε)/sin(ε) of phasors (rounding ε/1e-4 ≈ 2e-12 relative at the edge);
/// below it, near a harmonic, it is evaluated directly (a bound).
pub(crate) const DIRICHLET_FROM: f64 = 1e-4;

/// |sin(ωP/4)| above which the half-period series' sin(MωP/4)/sin(ωP/4)
/// is the ratio of phasors ([`WholePulses::value`]). Its rounding is about
/// 30 ε/|sin(ωP/4)| (phasors 32 products from their anchor): measured
/// 3.7e-12 of the line's value at 1.3e-4 (tests), so 1e-3 keeps it under
/// 1e-12 of the line; nearer an even harmonic, [`WholePulses::special`]
/// (bins within 6.4e-4 f_tr of one: under one bin in a spectrum).
pub(crate) const SERIES_FROM: f64 = 1e-3;

/// |x| below which sin(x)/x is 1 − x²/6 + x⁴/120 (the next term, x⁶/5040,
/// is below 2e-22, under f64's epsilon; a bound).
pub(crate) const SINC_SERIES_BELOW: f64 = 1e-3;

/// |x| below which sin(x)/x is 1 − x²/6 (the next term below 1e-34).
const SINC_TWO_TERMS_BELOW: f64 = 1e-8;

/// A window's remainder after its whole sampling steps below this fraction
/// of a step is rounding, not a partial step (a bound: 1e-9 of a step is
/// far above the ulps of T f_s).
const NEGLIGIBLE_TAIL: f64 = 1e-9;

/// ∫_a^b e^{iβt} dt, stable for β → 0.
fn exp_integral(beta: f64, a: f64, b: f64) -> Complex64 {
    let len = b - a;
    let x = 0.5 * beta * len;
    let sinc = if x.abs() < SINC_TWO_TERMS_BELOW {
        1.0 - x * x / 6.0
    } else {
        x.sin() / x
    };
    Complex64::from_polar(len * sinc, 0.5 * beta * (a + b))
}

/// The half-sine train's Fourier coefficient c_m (PHYSICS.md): c_0 = 1/π,
/// c_1 = 1/(4i), c_2k = −1/(π(4k² − 1)); None for the odd m > 1, which it
/// lacks.
pub fn half_sine_coefficient(m: usize) -> Option<Complex64> {
    match m {
        0 => Some(Complex64::new(1.0 / std::f64::consts::PI, 0.0)),
        1 => Some(Complex64::new(0.0, -0.25)),
        m if m % 2 == 0 => {
            let k = (m / 2) as f64;
            Some(Complex64::new(
                -1.0 / (std::f64::consts::PI * (4.0 * k * k - 1.0)),
                0.0,
            ))
        }
        _ => None,
    }
}

/// Samples of the window per pulse period in the automatic sample rate.
pub const SAMPLES_PER_PULSE: f64 = 64.0;
/// Samples per period of the highest frequency wanted in the automatic rate.
pub const SAMPLES_PER_FMAX: f64 = 16.0;
/// Lowest automatic sample rate, Hz.
pub const MIN_SAMPLE_RATE_HZ: f64 = 2000.0;
/// Largest FFT that seisig will plan (2^26 points, about 0.5 GiB of work
/// space); beyond it the grid is refused with a message naming the options.
pub const MAX_FFT_LEN: usize = 1 << 26;

/// The automatic sample rate: max(64 f_tr, 16 f_max, 2 kHz).
///
/// The trapezoidal rule on the kinked half-sine converges as 1/f_s², and the
/// aliased harmonics of the pulse train fall as (f_tr/f_s)²; 64 samples per
/// pulse keeps the transform within 0.1% of its maximum of the closed form
/// (tested for both built-in vehicles) and 16 per period of f_max keeps the
/// highest bins resolved. [`SamplingPlan::new`] then rounds it up so that
/// f_s/Δf is an FFT-friendly integer.
pub fn auto_sample_rate(f_tr: f64, fmax: f64) -> f64 {
    (SAMPLES_PER_PULSE * f_tr)
        .max(SAMPLES_PER_FMAX * fmax)
        .max(MIN_SAMPLE_RATE_HZ)
}

/// How the window is sampled and padded for the FFT.
#[derive(Debug, Clone, Copy, PartialEq)]
pub struct SamplingPlan {
    /// Sample rate f_s = N Δf, Hz.
    pub sample_rate_hz: f64,
    /// FFT length N = f_s/Δf.
    pub fft_len: usize,
    /// Samples on the window: t_j = −T/2 + j/f_s, j = 0 … n_samples−1.
    pub n_samples: usize,
    /// T/2 − t_last ∈ [0, 1/f_s): the part of the window after the last sample.
    pub tail_s: f64,
    /// Bin spacing Δf, Hz.
    pub df_hz: f64,
}

impl SamplingPlan {
    /// Plan the sampling of a window `window_s` for bins spaced `df_hz`, at
    /// no less than `min_rate_hz`. The rate is raised to the next N Δf with
    /// N a product of 2, 3 and 5 (fast FFT sizes).
    pub fn new(window_s: f64, df_hz: f64, min_rate_hz: f64) -> Result<Self> {
        let n_min = (min_rate_hz / df_hz).ceil();
        if !(n_min.is_finite() && n_min <= MAX_FFT_LEN as f64) {
            return Err(Error::invalid(
                super::pipeline::GRID,
                "df_hz",
                super::check::fmt_value(df_hz),
                format!(
                    "the FFT would need {n_min:.3e} points (sample rate {min_rate_hz} Hz / df_hz), more than the \
                     limit of {MAX_FFT_LEN}: raise df_hz or lower sample_rate_hz"
                ),
            ));
        }
        let fft_len = next_smooth(n_min as usize);
        let sample_rate_hz = fft_len as f64 * df_hz;
        let h = 1.0 / sample_rate_hz;
        // Number of whole steps in the window, tolerant of rounding when T f_s
        // is an integer in exact arithmetic.
        // Compared as a float before any conversion: a count that saturates
        // usize (a window of 1e16 s) must be refused, not wrapped to 0.
        let steps_f = (window_s * sample_rate_hz * (1.0 + super::decimal::COUNT_SLACK)).floor();
        if !(steps_f.is_finite() && steps_f + 2.0 <= fft_len as f64) {
            return Err(Error::invalid(
                super::pipeline::GRID,
                "window_s",
                super::check::fmt_value(window_s),
                format!(
                    "must be shorter than the record 1/df_hz = {} s, or the zero-padded FFT wraps around: lower \
                     window_s or df_hz",
                    1.0 / df_hz
                ),
            ));
        }
        let steps = steps_f as usize;
        let tail_s = (window_s - steps as f64 * h).max(0.0);
        let n_samples = steps + 1;
        Ok(SamplingPlan {
            sample_rate_hz,
            fft_len,
            n_samples,
            tail_s: if tail_s < NEGLIGIBLE_TAIL * h {
                0.0
            } else {
                tail_s
            },
            df_hz,
        })
    }
}

/// The smallest integer >= n whose only prime factors are 2, 3 and 5.
pub fn next_smooth(n: usize) -> usize {
    let mut m = n.max(1);
    loop {
        let mut r = m;
        for p in [2, 3, 5] {
            while r % p == 0 {
                r /= p;
            }
        }
        if r == 1 {
            return m;
        }
        m += 1;
    }
}

/// The fast path for Eq 2: trapezoidal rule on t_j = −T/2 + j/f_s, summed by
/// one real FFT of the zero-padded samples, so that
/// z_r(ω_k) ≈ (1/f_s) · DFT_k · e^{iω_k T/2} (+ the exact-length tail
/// [t_last, T/2] when T f_s is not an integer).
///
/// Plan once, transform many times: the FFT plan and buffers are reused.
pub struct FftTransform {
    plan: SamplingPlan,
    fft: Arc<dyn RealToComplex<f64>>,
    input: Vec<f64>,
    output: Vec<Complex64>,
    scratch: Vec<Complex64>,
}

impl FftTransform {
    /// Plan the FFT for `plan`.
    pub fn new(plan: SamplingPlan) -> Self {
        let fft = super::fft::forward(plan.fft_len);
        let input = fft.make_input_vec();
        let output = fft.make_output_vec();
        let scratch = fft.make_scratch_vec();
        FftTransform {
            plan,
            fft,
            input,
            output,
            scratch,
        }
    }

    /// The sampling this transform was planned for.
    pub fn plan(&self) -> &SamplingPlan {
        &self.plan
    }

    /// z_r(ω_k) for k = 0 … n_bins−1, ω_k = 2π k Δf. `n_bins` must not
    /// exceed N/2 + 1 (the pipeline guarantees f_max < f_s/2).
    pub fn transform(&mut self, track: &TrackInput, n_bins: usize) -> Vec<Complex64> {
        let p = self.plan;
        let h = 1.0 / p.sample_rate_hz;
        let half = 0.5 * track.window_s;
        let last = p.n_samples - 1;
        self.input.iter_mut().for_each(|x| *x = 0.0);
        for (j, x) in self.input[..p.n_samples].iter_mut().enumerate() {
            *x = track.displacement(-half + j as f64 * h);
        }
        // Trapezoidal end weights.
        self.input[0] *= 0.5;
        self.input[last] *= 0.5;
        // A transform of the fixed length N planned for these buffers cannot fail.
        self.fft
            .process_with_scratch(&mut self.input, &mut self.output, &mut self.scratch)
            .expect("buffer lengths come from the plan itself");
        let t_last = -half + last as f64 * h;
        let z_last = track.displacement(t_last);
        let z_end = track.displacement(half);
        (0..n_bins)
            .map(|k| {
                let omega = 2.0 * PI * k as f64 * p.df_hz;
                let mut x = self.output[k] * h * Complex64::from_polar(1.0, omega * half);
                if p.tail_s > 0.0 {
                    // Trapezoid over the last, shorter step [t_last, T/2].
                    x += 0.5
                        * p.tail_s
                        * (z_last * Complex64::from_polar(1.0, -omega * t_last)
                            + z_end * Complex64::from_polar(1.0, -omega * half));
                }
                x
            })
            .collect()
    }
}

#[cfg(test)]
mod tests {
    use super::*;

    fn leopard() -> TrackInput {
        let p = Profile::new(ProfileShape::HalfSine, 0.169, 0.01).unwrap();
        TrackInput::new(&p, 3.9, 0.5).unwrap()
    }

    /// Closed form at ω = 0: the area under the pulses, computed by hand for
    /// a window holding whole pulses only (f_tr = 10 Hz, T = 0.5 s: pulses
    /// on [−0.25, −0.2], … five of them, each of area 2 z_max/Ω).
    #[test]
    fn exact_dc_is_pulse_area() {
        let t = TrackInput {
            shape: ProfileShape::HalfSine,
            f_tr: 10.0,
            z_max: 0.01,
            window_s: 0.5,
        };
        let area = 5.0 * 2.0 * 0.01 / (2.0 * PI * 10.0);
        let x = t.transform_exact(0.0);
        assert!((x.re - area).abs() < 1e-15 && x.im.abs() < 1e-15, "{x}");
    }

    /// Closed form against brute-force quadrature (Simpson, 200k intervals).
    #[test]
    fn exact_matches_quadrature() {
        let t = leopard();
        for f in [0.0, 5.3, t.f_tr, 46.15, 150.0] {
            let omega = 2.0 * PI * f;
            let n = 200_000;
            let h = t.window_s / n as f64;
            let mut s = Complex64::new(0.0, 0.0);
            for j in 0..=n {
                let tt = -0.5 * t.window_s + j as f64 * h;
                let w = if j == 0 || j == n {
                    1.0
                } else if j % 2 == 1 {
                    4.0
                } else {
                    2.0
                };
                s += w * t.displacement(tt) * Complex64::from_polar(1.0, -omega * tt);
            }
            s *= h / 3.0;
            let x = t.transform_exact(omega);
            assert!((x - s).norm() < 1e-9, "f = {f}: exact {x}, quadrature {s}");
        }
    }

    /// The half-period series (`WholePulses::value`) against the pulse sum
    /// (`transform_exact`) over a sweep's speeds (Leopard 1's pitch, 1 to
    /// 14.7 m/s) in the paper's 0.5 s window and a 10 s one (up to 870
    /// pulses), and the pulse-by-pulse closed form it replaces on the plain
    /// bins (`WholePulses::special`) against the same sum. Measured, of
    /// each spectrum's maximum, on the plain bins: 0.5 s 2.6e-13 (`special`
    /// there 1.1e-13), 10 s 1.6e-13 (9.8e-14; over 200 speeds 1.74e-13
    /// against 1.67e-13). Every bin: 1.9e-12 and 1.2e-12, at special bins
    /// (the line at 2 f_tr, where the pulse sum's own rounding is of that
    /// size). An independent check in 30 digits (mpmath, the pulses'
    /// antiderivative summed, 0.5 s, 12 speeds, every 7th bin of a sweep's
    /// spectra.csv): the old form 2.5e-13 of the maximum, this one 6.2e-14.
    #[test]
    fn half_period_series_equals_pulse_sum() {
        let (mut plain_worst, mut worst, mut special_worst) = (0.0f64, 0.0f64, 0.0f64);
        for (i, window_s) in (0..25).flat_map(|i| [(i, 0.5), (i, 10.0)]) {
            let speed = 1.0 + 0.5704 * i as f64;
            let t = TrackInput {
                shape: ProfileShape::HalfSine,
                f_tr: speed / 0.169,
                z_max: 0.01,
                window_s,
            };
            let plan = t.whole_pulses().unwrap();
            let fast = t.transform_grid(0.1, 2001);
            let max = fast.iter().map(|x| x.norm()).fold(0.0, f64::max);
            for (k, x) in fast.iter().enumerate() {
                let omega = 2.0 * PI * 0.1 * k as f64;
                let err = (x - t.transform_exact(omega)).norm() / max;
                worst = worst.max(err);
                if plan.is_plain(omega, unit(plan.quarter * omega).im) {
                    plain_worst = plain_worst.max(err);
                    let sp =
                        (plan.special(omega) * t.z_max - t.transform_exact(omega)).norm() / max;
                    special_worst = special_worst.max(sp);
                }
            }
        }
        assert!(
            plain_worst <= 5e-13,
            "plain bins {plain_worst:e}, the pulse-by-pulse form {special_worst:e}"
        );
        assert!(worst <= 3e-12, "all bins {worst:e}");
    }

    /// The geometric-series form equals the pulse-by-pulse closed form at
    /// every bin, for windows that clip pulses at either end or not at all,
    /// for pulse rates on and off the bin grid, and near every harmonic.
    #[test]
    fn fast_closed_form_equals_pulse_sum() {
        for (f_tr, window_s) in [
            (23.0769, 0.5),
            (156.0, 0.5),
            (10.0, 0.5),
            (7.3, 1.37),
            (2.0, 0.61),
            (400.0, 0.2),
            (1.01, 1.0),
        ] {
            let t = TrackInput {
                shape: ProfileShape::HalfSine,
                f_tr,
                z_max: 0.01,
                window_s,
            };
            let fast = t.transform_grid(0.1, 2001);
            let max = fast.iter().map(|x| x.norm()).fold(0.0, f64::max);
            for (k, x) in fast.iter().enumerate() {
                let slow = t.transform_exact(2.0 * PI * 0.1 * k as f64);
                assert!(
                    (x - slow).norm() <= 1e-12 * max,
                    "f_tr {f_tr}, T {window_s}, bin {k}: {x} vs {slow}"
                );
            }
        }
    }

    #[test]
    fn smooth_sizes() {
        assert_eq!(next_smooth(1), 1);
        assert_eq!(next_smooth(7), 8);
        assert_eq!(next_smooth(20001), 20250);
        assert_eq!(next_smooth(1024), 1024);
    }

    #[test]
    fn plan_refuses_huge_and_wrapping_grids() {
        assert!(SamplingPlan::new(0.5, 1e-9, 2000.0).is_err());
        assert!(SamplingPlan::new(20.0, 0.1, 2000.0).is_err());
        // Counts beyond usize (and a Δf so coarse that N = 1) are refused,
        // not wrapped around to an empty sample set.
        assert!(SamplingPlan::new(1e16, 0.1, 3200.0).is_err());
        assert!(SamplingPlan::new(0.5, 1e300, 3200.0).is_err());
    }

    /// The FFT path with a tail (T f_s not an integer) agrees with the closed form.
    #[test]
    fn fft_with_tail_matches_exact() {
        let t = TrackInput {
            shape: ProfileShape::HalfSine,
            f_tr: 23.0769,
            z_max: 0.01,
            window_s: 0.4987,
        };
        let plan = SamplingPlan::new(t.window_s, 0.1, auto_sample_rate(t.f_tr, 200.0)).unwrap();
        assert!(plan.tail_s > 0.0);
        let mut fft = FftTransform::new(plan);
        let got = fft.transform(&t, 2001);
        let max = got.iter().map(|x| x.norm()).fold(0.0, f64::max);
        for (k, x) in got.iter().enumerate() {
            let exact = t.transform_exact(2.0 * PI * k as f64 * 0.1);
            assert!((x - exact).norm() < 1e-3 * max, "bin {k}: {x} vs {exact}");
        }
    }
}
