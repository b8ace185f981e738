//! General track-link or tread profiles: one period of the irregularity
//! under a wheel, given as a table or as a Fourier series, in place of the
//! paper's half-sine pulse (Eq 1). The paper names "inaccuracy in modelling
//! the track profile" among the reasons its spectrum differs from the
//! measured one (Section 3.2); these shapes let a user put a measured or
//! designed link profile in its place.
//!
//! Both shapes are functions p(u) of the phase u = t f_tr (mod 1) within one
//! period, u = 0 at t = 0 (where the half-sine's pulse starts), so that the
//! input under a wheel is z_r(t) = z_max p(t f_tr) and its Fourier series is
//! PHYSICS.md's,
//!
//! ```text
//! z_r(t) = z_max [c_0 + Σ_{m≥1} (c_m e^{imΩt} + c.c.)],   Ω = 2π f_tr,
//! c_m = ∫_0^1 p(u) e^{−i2πmu} du.
//! ```
//!
//! - [`LinkTable`]: nodes (u_j, p_j), joined by straight lines and repeated
//!   every period (the segment from the last node runs to the first node
//!   of the next period). Its c_m and its transform over any window are
//!   exact sums over the segments of
//!
//!   ```text
//!   ∫_a^b z(t) e^{−iωt} dt = L e^{−iωt_m} [z̄ sinc(x) − (i/2) Δz g(x)],
//!   x = ωL/2,  g(x) = (sin x − x cos x)/x²,
//!   ```
//!
//!   (L = b − a, t_m = (a+b)/2, z̄ the mean and Δz the rise of the segment),
//!   stable at ω → 0 through the series of sinc and g.
//! - [`FourierSeries`]: p(u) = a_0 + Σ_k [a_k cos(2πku) + b_k sin(2πku)],
//!   so c_0 = a_0 and c_k = (a_k − i b_k)/2 in the convention above (the
//!   half-sine has a_0 = 1/π, b_1 = 1/2, a_2k = −2/(π(4k² − 1))). Over the
//!   window T centred on 0 each harmonic transforms exactly,
//!   ∫_{−T/2}^{T/2} e^{imΩt} e^{−iωt} dt = T sinc((mΩ − ω)T/2).

use std::f64::consts::TAU;
use std::sync::Arc;

use num_complex::Complex64;

use super::check::{fmt_value, MODEL};
use crate::{Error, Result};

/// Fewest nodes a table may have: two nodes make only a triangle wave, so
/// a shorter table is taken for a truncated one.
pub const MIN_TABLE_POINTS: usize = 3;
/// Most nodes a table may have (each costs a term per frequency bin).
pub const MAX_TABLE_POINTS: usize = 100_000;
/// Most harmonics a Fourier series may have (each costs a term per bin).
pub const MAX_HARMONICS: usize = 10_000;

/// |x| below which sinc and g are summed as series (5 terms: the next
/// terms are below 1e-19 of the first at |x| = 0.1; above it the direct
/// forms lose at most 3/x² = 300 ulps to cancellation, 3e-14 relative).
const SERIES_BELOW: f64 = 0.1;

/// (sin x / x, (sin x − x cos x)/x²), stable at x → 0.
fn sinc_and_g(x: f64) -> (f64, f64) {
    if x.abs() < SERIES_BELOW {
        let x2 = x * x;
        // sinc = Σ (−1)^n x^{2n}/(2n+1)!; g = Σ (−1)^{n+1} 2n x^{2n−1}/(2n+1)!.
        let sinc = 1.0 - x2 / 6.0 * (1.0 - x2 / 20.0 * (1.0 - x2 / 42.0 * (1.0 - x2 / 72.0)));
        let g =
            x / 3.0 * (1.0 - x2 / 10.0 * (1.0 - x2 / 28.0 * (1.0 - x2 / 54.0 * (1.0 - x2 / 88.0))));
        (sinc, g)
    } else {
        let (s, c) = x.sin_cos();
        (s / x, (s - x * c) / (x * x))
    }
}

/// sin(x)/x, stable at x → 0.
fn sinc(x: f64) -> f64 {
    sinc_and_g(x).0
}

/// ∫_a^b z(t) e^{−iωt} dt for z linear from `z_a` at `a` to `z_b` at `b`.
fn linear_segment(a: f64, b: f64, z_a: f64, z_b: f64, omega: f64) -> Complex64 {
    let len = b - a;
    let (sinc, g) = sinc_and_g(0.5 * omega * len);
    Complex64::from_polar(len, -omega * 0.5 * (a + b))
        * Complex64::new(0.5 * (z_a + z_b) * sinc, -0.5 * (z_b - z_a) * g)
}

/// An error of a table or series, named by `key` (the caller adds the
/// file and the table, e.g. `profile.`).
fn invalid(key: impl Into<String>, value: impl Into<String>, allowed: impl Into<String>) -> Error {
    Error::invalid(MODEL, key.into(), value.into(), allowed.into())
}

/// A piecewise-linear periodic profile through nodes (u_j, p_j), u in
/// periods: built by [`LinkTable::new`], which checks the nodes.
#[derive(Debug, Clone, PartialEq)]
pub struct LinkTable {
    /// Node phases 0 = u_0 < u_1 < … < u_K = 1.
    phase: Arc<[f64]>,
    /// Heights at the nodes, p_K = p_0.
    height: Arc<[f64]>,
}

impl LinkTable {
    /// Checked constructor from phases `phase` (0 ≤ u ≤ 1, strictly
    /// increasing, one period) and heights `height`, the errors naming the
    /// keys `phase_key[j]` and `height_key[j]`. A last node at u = 1 is
    /// the first node of the next period: it needs a first node at u = 0
    /// of the same height. Without a node at 0 the profile's value there is
    /// interpolated on the segment that wraps from the last node to the
    /// first.
    pub fn new(phase: &[f64], height: &[f64], phase_key: &str, height_key: &str) -> Result<Self> {
        let n = phase.len();
        if height.len() != n {
            return Err(invalid(
                height_key,
                format!("{} values", height.len()),
                format!("must have one height per {phase_key} value ({n})"),
            ));
        }
        if !(MIN_TABLE_POINTS..=MAX_TABLE_POINTS).contains(&n) {
            return Err(invalid(
                phase_key,
                format!("{n} values"),
                format!("must have {MIN_TABLE_POINTS} to {MAX_TABLE_POINTS} nodes"),
            ));
        }
        for (j, (&u, &z)) in phase.iter().zip(height).enumerate() {
            if !(u.is_finite() && (0.0..=1.0).contains(&u)) {
                return Err(invalid(
                    format!("{phase_key}[{j}]"),
                    fmt_value(u),
                    "must lie within one period (0 to 1 of the pitch)",
                ));
            }
            if j > 0 && u <= phase[j - 1] {
                return Err(invalid(
                    format!("{phase_key}[{j}]"),
                    fmt_value(u),
                    format!(
                        "must be greater than {phase_key}[{}] = {} (strictly increasing)",
                        j - 1,
                        fmt_value(phase[j - 1])
                    ),
                ));
            }
            if !z.is_finite() {
                return Err(invalid(
                    format!("{height_key}[{j}]"),
                    fmt_value(z),
                    "must be a finite number",
                ));
            }
        }
        let (mut u, mut z) = (phase.to_vec(), height.to_vec());
        if u[n - 1] == 1.0 {
            if u[0] != 0.0 || z[0] != z[n - 1] {
                return Err(invalid(
                    format!("{phase_key}[{}]", n - 1),
                    "1 (one pitch)",
                    format!(
                        "is the start of the next period: it needs a first node at 0 of the same height \
                         ({height_key}[{}] = {}, {height_key}[0] = {})",
                        n - 1,
                        fmt_value(z[n - 1]),
                        fmt_value(z[0])
                    ),
                ));
            }
            u.pop();
            z.pop();
        }
        if u[0] > 0.0 {
            // The value at 0 on the segment from the last node to the first
            // node of the next period.
            let (ul, zl) = (u[u.len() - 1], z[z.len() - 1]);
            let z0 = zl + (z[0] - zl) * (1.0 - ul) / (1.0 - ul + u[0]);
            u.insert(0, 0.0);
            z.insert(0, z0);
        }
        u.push(1.0);
        z.push(z[0]);
        if z.iter().all(|&x| x == z[0]) {
            return Err(invalid(
                height_key,
                format!("all {}", fmt_value(z[0])),
                "must not all be equal (a flat profile excites nothing)",
            ));
        }
        Ok(LinkTable {
            phase: u.into(),
            height: z.into(),
        })
    }

    /// The node phases 0 = u_0 < … < u_K = 1 (the closing node included).
    pub fn phases(&self) -> &[f64] {
        &self.phase
    }

    /// The node heights (p_K = p_0).
    pub fn heights(&self) -> &[f64] {
        &self.height
    }

    /// Largest minus smallest height.
    pub fn peak_to_peak(&self) -> f64 {
        let (lo, hi) = self
            .height
            .iter()
            .fold((f64::INFINITY, f64::NEG_INFINITY), |(l, h), &z| {
                (l.min(z), h.max(z))
            });
        hi - lo
    }

    /// The same table with every height times `s`.
    pub fn scaled(&self, s: f64) -> Self {
        LinkTable {
            phase: self.phase.clone(),
            height: self.height.iter().map(|z| z * s).collect(),
        }
    }

    /// The same table with every height divided by `d` (not times 1/d,
    /// which overflows for a subnormal d).
    pub fn divided(&self, d: f64) -> Self {
        LinkTable {
            phase: self.phase.clone(),
            height: self.height.iter().map(|z| z / d).collect(),
        }
    }

    /// p(u), periodic in u.
    pub fn value_at(&self, u: f64) -> f64 {
        let u = u - u.floor();
        // The segment [u_j, u_{j+1}] holding u (j < K).
        let j = self
            .phase
            .partition_point(|&x| x <= u)
            .clamp(1, self.phase.len() - 1)
            - 1;
        let (u0, u1) = (self.phase[j], self.phase[j + 1]);
        let (z0, z1) = (self.height[j], self.height[j + 1]);
        z0 + (z1 - z0) * (u - u0) / (u1 - u0)
    }

    /// c_m = ∫_0^1 p(u) e^{−i2πmu} du, exact (the segment sum).
    pub fn coefficient(&self, m: usize) -> Complex64 {
        self.period_integral(TAU * m as f64, 1.0)
    }

    /// ∫_0^P p(t/P) e^{−iωt} dt over one period P starting at t = 0.
    fn period_integral(&self, omega: f64, period: f64) -> Complex64 {
        self.phase
            .windows(2)
            .zip(self.height.windows(2))
            .map(|(u, z)| linear_segment(u[0] * period, u[1] * period, z[0], z[1], omega))
            .sum()
    }

    /// ∫_{t0}^{t1} p(t f_tr) e^{−iωt} dt, exact: segment by segment over
    /// every period the interval touches, clipped at its ends. Cost: one
    /// term per node per period; the slow oracle of [`Self::transform_grid_into`].
    pub fn integral(&self, f_tr: f64, t0: f64, t1: f64, omega: f64) -> Complex64 {
        if t1 <= t0 {
            return Complex64::new(0.0, 0.0);
        }
        let period = 1.0 / f_tr;
        let first = (t0 * f_tr).floor() as i64;
        let last = (t1 * f_tr).ceil() as i64;
        let mut sum = Complex64::new(0.0, 0.0);
        for k in first..last {
            let start = k as f64 * period;
            for (u, z) in self.phase.windows(2).zip(self.height.windows(2)) {
                let (a, b) = (start + u[0] * period, start + u[1] * period);
                let (lo, hi) = (a.max(t0), b.min(t1));
                if hi <= lo {
                    continue;
                }
                let at = |t: f64| z[0] + (z[1] - z[0]) * (t - a) / (b - a);
                let (za, zb) = if lo == a && hi == b {
                    (z[0], z[1])
                } else {
                    (at(lo), at(hi))
                };
                sum += linear_segment(lo, hi, za, zb, omega);
            }
        }
        sum
    }

    /// ∫_{−T/2}^{T/2} p(t f_tr) e^{−iωt} dt on ω_k = 2π k Δf, fast: the
    /// periods wholly inside the window are copies of one, so their sum is
    /// one period's integral times the geometric series of
    /// `track_input::pulse_train_sum`, plus the two clipped
    /// periods at the edges ([`Self::integral`]). Equal to
    /// [`Self::integral`] over the window (tested to 1e-12 of the maximum).
    pub fn transform_grid_into(&self, f_tr: f64, window_s: f64, df_hz: f64, out: &mut [Complex64]) {
        let period = 1.0 / f_tr;
        let half = 0.5 * window_s;
        let d_omega = TAU * df_hz;
        // Whole periods [kP, (k+1)P] inside the window.
        let k_lo = (-half / period).ceil() as i64;
        let k_hi = (half / period).floor() as i64 - 1;
        let n_full = k_hi - k_lo + 1;
        for (k, o) in out.iter_mut().enumerate() {
            let omega = d_omega * k as f64;
            *o = if n_full < 1 {
                self.integral(f_tr, -half, half, omega)
            } else {
                self.period_integral(omega, period)
                    * super::track_input::pulse_train_sum(omega, period, k_lo, k_hi)
                    + self.integral(f_tr, -half, k_lo as f64 * period, omega)
                    + self.integral(f_tr, (k_hi + 1) as f64 * period, half, omega)
            };
        }
    }
}

/// A profile as a finite Fourier series p(u) = Re c_0 + Σ_{m=1}^{M}
/// (c_m e^{i2πmu} + c.c.): built by [`FourierSeries::from_cos_sin`].
#[derive(Debug, Clone, PartialEq)]
pub struct FourierSeries {
    /// c_0 … c_M (c_0 real).
    coefficients: Arc<[Complex64]>,
}

impl FourierSeries {
    /// Checked constructor from the mean a_0 and the cosine and sine
    /// amplitudes a_k, b_k (k = 1 …; the shorter list is padded with
    /// zeros), so that c_k = (a_k − i b_k)/2. Errors name `cos_key[k−1]`,
    /// `sin_key[k−1]` and `mean_key`.
    pub fn from_cos_sin(mean: f64, cos: &[f64], sin: &[f64], keys: [&str; 3]) -> Result<Self> {
        let [mean_key, cos_key, sin_key] = keys;
        if !mean.is_finite() {
            return Err(invalid(
                mean_key,
                fmt_value(mean),
                "must be a finite number",
            ));
        }
        let m = cos.len().max(sin.len());
        if m > MAX_HARMONICS {
            return Err(invalid(
                if cos.len() >= sin.len() {
                    cos_key
                } else {
                    sin_key
                },
                format!("{m} values"),
                format!("must have at most {MAX_HARMONICS} harmonics"),
            ));
        }
        for (key, list) in [(cos_key, cos), (sin_key, sin)] {
            if let Some(j) = list.iter().position(|x| !x.is_finite()) {
                return Err(invalid(
                    format!("{key}[{j}]"),
                    fmt_value(list[j]),
                    "must be a finite number",
                ));
            }
        }
        if cos.iter().chain(sin).all(|&x| x == 0.0) {
            return Err(invalid(
                format!("{cos_key} and {sin_key}"),
                "all 0",
                "must hold at least one nonzero harmonic (a constant profile excites nothing)",
            ));
        }
        let at = |l: &[f64], k: usize| l.get(k).copied().unwrap_or(0.0);
        let coefficients = std::iter::once(Complex64::new(mean, 0.0))
            .chain((0..m).map(|k| Complex64::new(0.5 * at(cos, k), -0.5 * at(sin, k))))
            .collect();
        Ok(FourierSeries { coefficients })
    }

    /// c_0 … c_M.
    pub fn coefficients(&self) -> &[Complex64] {
        &self.coefficients
    }

    /// The highest harmonic M.
    pub fn harmonics(&self) -> usize {
        self.coefficients.len() - 1
    }

    /// c_m (None beyond M and where both amplitudes are 0).
    pub fn coefficient(&self, m: usize) -> Option<Complex64> {
        self.coefficients
            .get(m)
            .copied()
            .filter(|c| m == 0 || *c != Complex64::new(0.0, 0.0))
    }

    /// The same series times `s`.
    pub fn scaled(&self, s: f64) -> Self {
        FourierSeries {
            coefficients: self.coefficients.iter().map(|c| c * s).collect(),
        }
    }

    /// The same series divided by `d` (not times 1/d, which overflows for
    /// a subnormal d).
    pub fn divided(&self, d: f64) -> Self {
        FourierSeries {
            coefficients: self.coefficients.iter().map(|c| c / d).collect(),
        }
    }

    /// p(u).
    pub fn value_at(&self, u: f64) -> f64 {
        let u = u - u.floor();
        self.coefficients[0].re
            + 2.0
                * self.coefficients[1..]
                    .iter()
                    .enumerate()
                    .map(|(k, c)| (c * Complex64::from_polar(1.0, TAU * (k + 1) as f64 * u)).re)
                    .sum::<f64>()
    }

    /// Largest minus smallest of p on 64 points per period of the highest
    /// harmonic (at least 1024 points): the profile's scale, for display
    /// and for the size check (the spectra use the coefficients, not it).
    pub fn peak_to_peak(&self) -> f64 {
        let n = (64 * self.harmonics()).max(1024);
        let (lo, hi) = (0..n)
            .map(|j| self.value_at(j as f64 / n as f64))
            .fold((f64::INFINITY, f64::NEG_INFINITY), |(l, h), z| {
                (l.min(z), h.max(z))
            });
        hi - lo
    }

    /// ∫_{−T/2}^{T/2} p(t f_tr) e^{−iωt} dt = Σ_{m=−M}^{M} c_m T sinc((mΩ − ω)T/2),
    /// c_{−m} = conj(c_m), Ω = 2π f_tr: exact.
    pub fn window_transform(&self, f_tr: f64, window_s: f64, omega: f64) -> Complex64 {
        let big = TAU * f_tr;
        let half = 0.5 * window_s;
        let mut sum = self.coefficients[0] * sinc(omega * half);
        for (k, c) in self.coefficients.iter().enumerate().skip(1) {
            let w = k as f64 * big;
            sum += c * sinc((w - omega) * half) + c.conj() * sinc((w + omega) * half);
        }
        sum * window_s
    }
}

#[cfg(test)]
mod tests {
    use super::*;
    use crate::model::quadrature::gauss_legendre_panels;
    use crate::model::track_input::{
        auto_sample_rate, half_sine_coefficient, FftTransform, Profile, ProfileShape, SamplingPlan,
        TrackInput,
    };
    use std::f64::consts::PI;

    /// n uniform nodes of 0.01 f (in m) over one period (u_j = j/n).
    fn uniform(n: usize, f: impl Fn(f64) -> f64) -> LinkTable {
        let u: Vec<f64> = (0..n).map(|j| j as f64 / n as f64).collect();
        let z: Vec<f64> = u.iter().map(|&u| 0.01 * f(u)).collect();
        LinkTable::new(&u, &z, "phase", "heights_m").unwrap()
    }

    /// max_k |a_k − b_k|.
    fn max_diff(a: &[Complex64], b: &[Complex64]) -> f64 {
        a.iter()
            .zip(b)
            .map(|(x, y)| (x - y).norm())
            .fold(0.0, f64::max)
    }

    fn half_sine(u: f64) -> f64 {
        (TAU * u).sin().max(0.0)
    }

    /// The half-sine's Fourier series to harmonic 2K (PHYSICS.md):
    /// a_0 = 1/π, b_1 = 1/2, a_2k = −2/(π(4k² − 1)).
    fn half_sine_series(k_max: usize) -> FourierSeries {
        let mut cos = vec![0.0; 2 * k_max];
        for k in 1..=k_max {
            cos[2 * k - 1] = -2.0 / (PI * (4.0 * (k * k) as f64 - 1.0));
        }
        FourierSeries::from_cos_sin(1.0 / PI, &cos, &[0.5], ["m", "c", "s"]).unwrap()
    }

    /// Leopard 1's input (Table 1: V = 3.9 m/s, a = 0.169 m, z_max = 0.01 m)
    /// with a profile of this shape, over T = 0.5 s.
    fn leopard_with(profile: &Profile) -> TrackInput {
        TrackInput::new(profile, 3.9, 0.5).unwrap()
    }

    fn half_sine_leopard() -> TrackInput {
        leopard_with(&Profile::new(ProfileShape::HalfSine, 0.169, 0.01).unwrap())
    }

    /// The segment closed form against 16-point Gauss-Legendre panels on
    /// each segment (nodes 1e-3 apart: exact to rounding here): the
    /// coefficients of an irregular table, m = 0 … 40, and its integral
    /// over an interval that clips periods at both ends.
    #[test]
    fn segment_closed_form_equals_quadrature() {
        let t = LinkTable::new(
            &[0.05, 0.2, 0.21, 0.6, 0.93],
            &[0.0, 1.0, 0.9, -0.3, 0.2],
            "phase",
            "heights_m",
        )
        .unwrap();
        for m in 0..=40 {
            let w = TAU * m as f64;
            let slow: Complex64 = t
                .phases()
                .windows(2)
                .map(|u| {
                    gauss_legendre_panels(
                        |x| t.value_at(x) * Complex64::from_polar(1.0, -w * x),
                        u[0],
                        u[1],
                        1e-3,
                    )
                })
                .sum();
            let fast = t.coefficient(m);
            assert!((fast - slow).norm() < 1e-14, "m = {m}: {fast} vs {slow}");
        }
        let f_tr = 7.3;
        for f in [0.0, 0.05, 3.0, 7.3, 21.9, 150.0] {
            let w = TAU * f;
            let (t0, t1) = (-0.4321, 0.377);
            // Quadrature panel by panel between every node crossing.
            let mut cuts = vec![t0, t1];
            for k in -5..5 {
                for &u in t.phases() {
                    let x = (k as f64 + u) / f_tr;
                    if x > t0 && x < t1 {
                        cuts.push(x);
                    }
                }
            }
            cuts.sort_by(f64::total_cmp);
            let slow: Complex64 = cuts
                .windows(2)
                .map(|c| {
                    gauss_legendre_panels(
                        |x| t.value_at(x * f_tr) * Complex64::from_polar(1.0, -w * x),
                        c[0],
                        c[1],
                        1e-3,
                    )
                })
                .sum();
            let fast = t.integral(f_tr, t0, t1, w);
            assert!((fast - slow).norm() < 1e-14, "{f} Hz: {fast} vs {slow}");
        }
    }

    /// A table of a pure sine at n uniform nodes has a single line below
    /// its node rate: linear interpolation is the samples convolved with a
    /// hat of width 1/n, so c_m = (DFT of the samples)/n · sinc²(πm/n),
    /// and the samples' DFT holds only m ≡ ±1 (mod n). Hence c_1 =
    /// sinc²(π/n)/(2i) and c_m = 0 for 2 ≤ m ≤ n − 2, to rounding.
    #[test]
    fn pure_sine_table_has_one_line() {
        let n = 16;
        let t = uniform(n, |u| (TAU * u).sin()).scaled(100.0);
        let s = (PI / n as f64).sin() / (PI / n as f64);
        let c1 = Complex64::new(0.0, -0.5 * s * s);
        assert!(
            (t.coefficient(1) - c1).norm() < 1e-15,
            "{}",
            t.coefficient(1)
        );
        for m in (0..=n - 2).filter(|&m| m != 1) {
            assert!(
                t.coefficient(m).norm() < 1e-15,
                "m = {m}: {}",
                t.coefficient(m)
            );
        }
        assert!(t.coefficient(n - 1).norm() > 1e-4);
    }

    /// A tabulated half-sine reproduces the closed-form half-sine spectrum
    /// (Eq 2) within the interpolation bound: linear interpolation of
    /// sin(2πu) at node spacing 1/n (0 and 1/2 among the nodes) errs by at
    /// most (1/n)²/8 · (2π)² = π²/(2n²) of z_max, so |Δz_r(ω)| ≤
    /// T z_max π²/(2n²) at every ω (the tolerance: 2.5e-8 m/Hz at n = 1000,
    /// 1.6e-5 of the spectrum's maximum). Measured: 5.2e-9 m/Hz at n = 1000
    /// (3.3e-6 of the maximum), 5.2e-7 at n = 100 (3.3e-4); the error falls
    /// as 1/n² (n = 100 to 200: a factor 4.0).
    #[test]
    fn tabulated_half_sine_reproduces_the_closed_form() {
        let exact = half_sine_leopard().transform_grid(0.1, 2001);
        let max = exact.iter().map(|x| x.norm()).fold(0.0, f64::max);
        let err = |n: usize| {
            let p = Profile::from_table(uniform(n, half_sine), 0.169).unwrap();
            assert_eq!(p.height_m(), 0.01);
            let got = leopard_with(&p).transform_grid(0.1, 2001);
            max_diff(&got, &exact)
        };
        for n in [100, 200, 1000] {
            let bound = 0.5 * 0.01 * PI * PI / (2.0 * (n * n) as f64);
            let e = err(n);
            println!(
                "observed: half-sine table n = {n}: {e:.3e} m/Hz, bound {bound:.3e}, {:.2e} of max",
                e / max
            );
            assert!(e <= bound, "n = {n}: {e} > {bound}");
        }
        let ratio = err(100) / err(200);
        assert!((ratio - 4.0).abs() < 0.2, "{ratio}");
    }

    /// The half-sine's Fourier coefficients as a `fourier` profile: its
    /// lines are the half-sine's to rounding, and its spectrum over the
    /// window is the closed form's up to the harmonics it leaves out,
    /// each bounded by |c_m T sinc((mΩ ∓ ω)T/2)| ≤ 2|c_m|/|mΩ ∓ ω|:
    /// |Δz_r| ≤ Σ_{k>K} (2 z_max/(π(4k² − 1))) · 2 · 2/(2kΩ − ω_max)
    /// (2.8e-10 m/Hz to m = 400; measured 6.7e-13, 4e-10 of the maximum).
    #[test]
    fn fourier_half_sine_reproduces_lines_and_spectrum() {
        let k_max = 200;
        let z_max = 0.01;
        let p = Profile::from_fourier(half_sine_series(k_max).scaled(z_max), 0.169).unwrap();
        for m in 0..=2 * k_max {
            let want = half_sine_coefficient(m).map(|c| c * z_max);
            let got = p.shape().coefficient(m).map(|c| c * p.height_m());
            match (want, got) {
                (None, None) => {}
                (Some(w), Some(g)) => {
                    assert!((w - g).norm() <= 4e-16 * w.norm(), "m = {m}: {g} vs {w}")
                }
                _ => panic!("m = {m}: {want:?} vs {got:?}"),
            }
        }
        let exact = half_sine_leopard().transform_grid(0.1, 2001);
        let got = leopard_with(&p).transform_grid(0.1, 2001);
        let big = TAU * 3.9 / 0.169;
        let w_max = TAU * 200.0;
        let bound: f64 = (k_max + 1..2_000_000)
            .map(|k| {
                let k = k as f64;
                2.0 * z_max / (PI * (4.0 * k * k - 1.0)) * 4.0 / (2.0 * k * big - w_max)
            })
            .sum::<f64>()
            * 1.01;
        let e = max_diff(&got, &exact);
        println!(
            "observed: half-sine series to m = {}: {e:.3e} m/Hz, bound {bound:.3e}",
            2 * k_max
        );
        assert!(e <= bound, "{e} > {bound}");
    }

    /// A single sine harmonic as a `fourier` profile is one line, and its
    /// window transform equals Gauss-Legendre quadrature of
    /// z_max sin(Ωt) e^{−iωt} over the window.
    #[test]
    fn pure_sine_series_is_one_line() {
        let s = FourierSeries::from_cos_sin(0.0, &[], &[0.004], ["m", "c", "s"]).unwrap();
        let p = Profile::from_fourier(s, 0.169).unwrap();
        assert!((p.height_m() - 0.008).abs() < 1e-15);
        assert!(p.shape().coefficient(1).is_some());
        assert!((2..50).all(|m| p.shape().coefficient(m).is_none()));
        let t = leopard_with(&p);
        for f in [0.0, 5.3, 23.0769, 46.15, 150.0] {
            let w = TAU * f;
            let q = gauss_legendre_panels(
                |tt| 0.004 * (TAU * 3.9 / 0.169 * tt).sin() * Complex64::from_polar(1.0, -w * tt),
                -0.25,
                0.25,
                1e-4,
            );
            let x = t.transform_exact(w);
            assert!((x - q).norm() < 1e-12, "{f} Hz: {x} vs {q}");
        }
    }

    /// The table's fast grid (one period times the geometric series, plus
    /// the clipped edges) equals the segment-by-segment sum over the window
    /// at every bin (1e-12 of the maximum), for windows that clip periods or
    /// not, pulse rates on and off the grid, a table not starting at 0.
    #[test]
    fn table_fast_grid_equals_segment_sum() {
        let t = LinkTable::new(
            &[0.1, 0.3, 0.5, 0.55, 0.9],
            &[0.002, 0.01, 0.004, 0.0, 0.001],
            "phase",
            "heights_m",
        )
        .unwrap();
        let p = Profile::from_table(t, 0.169).unwrap();
        for (speed, window_s) in [
            (3.9, 0.5),
            (1.2337, 1.37),
            (26.364, 0.5),
            (0.4, 0.61),
            (0.17, 1.0),
        ] {
            let tr = TrackInput::new(&p, speed, window_s).unwrap();
            let fast = tr.transform_grid(0.1, 2001);
            let max = fast.iter().map(|x| x.norm()).fold(0.0, f64::max);
            for (k, x) in fast.iter().enumerate() {
                let slow = tr.transform_exact(TAU * 0.1 * k as f64);
                assert!(
                    (x - slow).norm() <= 1e-12 * max,
                    "V {speed}, T {window_s}, bin {k}: {x} vs {slow}"
                );
            }
        }
    }

    /// The FFT path (trapezoidal rule on the sampled profile) agrees with
    /// the exact transforms of a table and of a series within the 0.1% of
    /// the maximum that the half-sine's automatic sample rate guarantees.
    #[test]
    fn fft_path_agrees_for_tables_and_series() {
        let table = Profile::from_table(uniform(40, half_sine), 0.169).unwrap();
        let series = Profile::from_fourier(half_sine_series(20).scaled(0.01), 0.169).unwrap();
        for p in [table, series] {
            let t = leopard_with(&p);
            let plan = SamplingPlan::new(0.5, 0.1, auto_sample_rate(t.f_tr(), 200.0)).unwrap();
            let got = FftTransform::new(plan).transform(&t, 2001);
            let max = got.iter().map(|x| x.norm()).fold(0.0, f64::max);
            for (k, x) in got.iter().enumerate() {
                let exact = t.transform_exact(TAU * 0.1 * k as f64);
                assert!(
                    (x - exact).norm() < 1e-3 * max,
                    "{} bin {k}: {x} vs {exact}",
                    p.shape().name()
                );
            }
        }
    }

    /// Nodes: u = 1 closes the period only at the height of u = 0; the
    /// value at 0 of a table starting later is interpolated on the wrapping
    /// segment; the checks name the key and index.
    #[test]
    fn table_nodes_are_checked_and_closed() {
        let t = LinkTable::new(&[0.0, 0.5, 1.0], &[0.0, 1.0, 0.0], "phase", "h").unwrap();
        assert_eq!(t.phases(), &[0.0, 0.5, 1.0]);
        let t = LinkTable::new(&[0.25, 0.5, 0.75], &[1.0, 2.0, 3.0], "phase", "h").unwrap();
        // Wrap from (0.75, 3) to (1.25, 1): at u = 1, 2.
        assert!((t.value_at(0.0) - 2.0).abs() < 1e-15 && (t.value_at(0.9) - 2.4).abs() < 1e-12);
        let err =
            |u: &[f64], z: &[f64]| LinkTable::new(u, z, "phase", "h").unwrap_err().to_string();
        assert!(err(&[0.0, 0.5], &[0.0, 1.0]).contains("3 to 100000 nodes"));
        assert!(err(&[0.0, 0.5, 0.4], &[0.0, 1.0, 0.0]).contains("phase[2] = 0.4"));
        assert!(err(&[0.0, 0.5, 1.2], &[0.0, 1.0, 0.0]).contains("phase[2] = 1.2"));
        assert!(err(&[0.0, 0.5, 0.7], &[0.0, f64::NAN, 0.0]).contains("h[1] = NaN"));
        assert!(err(&[0.0, 0.5, 1.0], &[0.0, 1.0, 0.5]).contains("start of the next period"));
        assert!(err(&[0.0, 0.5, 0.7], &[1.0, 1.0, 1.0]).contains("flat profile"));
        assert!(err(&[0.0, 0.5, 0.7], &[1.0, 1.0]).contains("one height per phase value"));
        // Subnormal heights are divided, not multiplied by an infinite
        // 1/height: the shape stays finite and of unit scale.
        let tiny = Profile::from_table(uniform(8, half_sine).scaled(1e-310), 0.169).unwrap();
        assert!(tiny.height_m() > 0.0 && tiny.height_m() < 1e-311);
        let x = leopard_with(&tiny).transform_grid(0.1, 11);
        assert!(x.iter().all(|z| z.re.is_finite() && z.im.is_finite()));
        let s = FourierSeries::from_cos_sin(0.0, &[], &[1e-315], ["m", "c", "s"]).unwrap();
        let p = Profile::from_fourier(s, 0.169).unwrap();
        assert!(p
            .shape()
            .coefficient(1)
            .is_some_and(|c| (c.norm() - 0.25).abs() < 1e-3));
    }
}
