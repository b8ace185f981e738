//! Record-level (phase-coherent) refinement of a pass-by's Doppler curve
//! (issue 15, step 4d of docs/identify.md): (τ₀, f₀, V, d) refitted to the
//! record's samples, not to a track of spectral peaks.
//!
//! # Model
//!
//! The emission-time geometry of [`super::doppler`]: x(τ) = V(τ − τ₀),
//! ρ = (x² + d²)^{1/2}, t = τ + ρ/c_R, β = dt/dτ = 1 + V x/(c_R ρ). The
//! first axle's harmonic m has, at the sensor, the analytic signal
//!
//! ```text
//! u_m(t) = ρ^{−1/2} β^{−5/2} e^{−γ ω_m ρ/(β c_R)} · e^{i m 2π f₀ (τ(t) − τ₀)}     (Eq 11, PHYSICS.md's moving source)
//! ```
//!
//! times a constant line amplitude; every other axle is the same signal
//! delayed by D_n = E_1n/V, so harmonic m of the record is
//! Σ_n u_m(t − D_n) ≈ H(f_m(t)) u_m(t), H(f) = Σ_n e^{−2πi f D_n} the axle
//! sum at the received frequency f_m(t) = m f₀/β. The layout is unknown
//! (and step 4b's even layout is often an alias): instead of modelling
//! it, the record is cut into segments over which H is constant, and each
//! segment of each harmonic gets its own complex gain. H moves by
//! 2π m |f′(t)| T D over a segment of length T, D ≤ [`AXLE_SPAN_M`]/V, so
//! a segment is at most [`KAPPA`]/(m |f′| D_span) long: long (up to the
//! whole wing) where the line stands at f_a or f_r, short through the
//! closest approach. The phase of the record is then followed coherently
//! across each wing, which is what carries f_a and f_r (hence V and f₀)
//! to the Cramér-Rao bound's precision (docs/identify-crb.md, set D), while
//! the interference of the unknown axles costs only the segments' gains.
//!
//! # Estimator
//!
//! Variable projection (Golub & Pereyra, SIAM J. Numer. Anal. 10 (1973)
//! 413): the gains g_s = ⟨u, y⟩_s/⟨u, u⟩_s are solved in closed form, and
//! the residual S(θ) = ‖y‖² − Σ_s |⟨u, y⟩_s|²/⟨u, u⟩_s is minimised over
//! θ = (τ₀, f₀, V, d) by Levenberg-Marquardt with Kaufman's Jacobian
//! J_k = −g_s (∂_k u − u ⟨u, ∂_k u⟩_s/⟨u, u⟩_s) (Kaufman, BIT 15 (1975)
//! 49; the phase's derivatives from dτ/dθ = −(∂ρ/∂θ)/(c_R β), the
//! amplitude law's neglected). y is each harmonic's band of the record's
//! DFT, shifted to baseband: a few tens of samples a second, so an
//! evaluation costs one emission time per baseband sample. The phase
//! ambiguity of long segments (a start off by Δf in a segment of T is
//! ΔfT cycles off) is met by continuation: the longest segment is
//! [`FIRST_SEGMENT_S`] at first and doubled at each level up to the
//! record's length, each level started from the last. The covariance is
//! q (σ²/2)(Re JᴴJ)^{−1}, σ² = S/(N − q (segments + 2)) the samples'
//! noise variance from the residual (N complex samples, oversampled
//! q = [`OVERSAMPLE`] times, one complex gain a segment, four parameters).
//!
//! # Status (docs/identify.md, step 4d)
//!
//! Exact where its model is (one axle: back to the truth to 1e-4 from
//! V +1%, d +5%), but the segments' free gains are only an approximation
//! of the axle sum (noise-free, five axles: d +4%) and take up most of
//! the closest approach's information: on the noisy campaign it does
//! worse than the track's fit, so `Options::coherent` is off by default.

use std::f64::consts::TAU;

use num_complex::Complex64;

use super::doppler::{self, descend_equilibrated, solve, Curve, GaussNewton, NEGLIGIBLE};
use crate::model::fft;
use crate::signal::{real_dft, Record};

/// Longest span of a vehicle's axles the segments allow for, m (the
/// campaign's vehicles span 2.9-4.9 m).
pub const AXLE_SPAN_M: f64 = 5.0;

/// The axle sum's phase change allowed over one segment, cycles:
/// m |f′(t)| T D_span ≤ KAPPA.
pub const KAPPA: f64 = 0.03;

/// The longest segment of the first continuation level, s.
pub const FIRST_SEGMENT_S: f64 = 0.5;

/// The basebands are sampled this many times faster than their band
/// (zero-padded spectra), so that the short segments through the closest
/// approach hold samples; their noise is then correlated over this many.
pub const OVERSAMPLE: usize = 4;

/// Levenberg-Marquardt steps per continuation level at most.
const STEPS_PER_LEVEL: usize = 8;

/// One harmonic's band of the record at baseband: y_j = z(t_j)
/// e^{−2πi f_c (t_j − t_start)}, z the analytic signal (the band's bins of
/// the record's DFT, doubled), t_j = t_start + j Δt.
#[derive(Debug, Clone)]
pub struct Baseband {
    /// Harmonic order m.
    pub order: usize,
    /// Demodulation frequency f_c, Hz (a bin of the record's DFT).
    pub fc_hz: f64,
    /// Time of the record's first sample, s.
    pub start_s: f64,
    /// Sample step Δt, s.
    pub dt_s: f64,
    /// The samples.
    pub y: Vec<Complex64>,
    /// The samples [lo, hi) fitted: where the track found this harmonic.
    pub lo: usize,
    /// End of the fitted samples.
    pub hi: usize,
    /// The record's DFT bins the band holds: its noise is white over
    /// them, so the samples are correlated over y.len()/bins of them.
    pub bins: usize,
}

impl Baseband {
    /// Samples taken every `stride` that make one independent complex
    /// sample of the band's noise: len/(stride × bins). The length is
    /// [`OVERSAMPLE`] times the band's width in bins rounded up to a power
    /// of two, so this is about OVERSAMPLE/stride to 2 OVERSAMPLE/stride.
    /// (Step 4d still takes OVERSAMPLE for every band.)
    pub fn correlation(&self, stride: usize) -> f64 {
        self.y.len() as f64 / (stride * self.bins.max(1)) as f64
    }
}

/// The σ of (τ₀, f₀, V, d) at the fit `last` of steps 4e and 4f: the
/// least-squares estimator's covariance N⁻¹ M N⁻¹, N = Re JᴴJ over every
/// band and M = Σ_b (q_b σ_b²/2) N_b, N_b the band's own (`band_eval` of
/// that band alone), σ_b² = S_b/(n_b − q_b (k/B + 2G)/2) its noise
/// variance from its residual (n_b samples taken every `stride`, k
/// parameters θ, B bands, G complex gains each: one for step 4e, one an
/// axle for 4f) and q_b its samples' correlation
/// ([`Baseband::correlation`]): the bands differ in width, so in noise
/// per sample and in correlation. (Until 2026-12-24 one q =
/// OVERSAMPLE/stride for all, which is the least a band's can be: σ up to
/// √2 too small.) None when the samples do not exceed the parameters or N
/// is singular.
pub(super) fn covariance_sigma(
    bands: &[Baseband],
    last: &doppler::Eval,
    stride: usize,
    gains: usize,
    band_eval: impl Fn(&[Baseband]) -> doppler::Eval,
) -> Option<[f64; 4]> {
    let np = last.gradient.len();
    let per_band = (np as f64 / bands.len() as f64 + 2.0 * gains as f64) / 2.0;
    let mut m = vec![vec![0.0; np]; np];
    for b in 0..bands.len() {
        let e = band_eval(&bands[b..=b]);
        let q = bands[b].correlation(stride);
        let dof = e.samples as f64 - q * per_band;
        if dof < q {
            continue;
        }
        let var = q * e.residual / dof;
        for (mr, er) in m.iter_mut().zip(&e.normal) {
            for (x, y) in mr.iter_mut().zip(er) {
                *x += 0.5 * var * y;
            }
        }
    }
    // As many independent samples as parameters at least (at the least
    // correlation a band can have).
    let q_min = OVERSAMPLE as f64 / stride as f64;
    if (last.samples as f64) < q_min * (1.0 + per_band * bands.len() as f64) {
        return None;
    }
    let mut sigma = [0.0; 4];
    for (k, s) in sigma.iter_mut().enumerate() {
        let mut e = vec![0.0; np];
        e[k] = 1.0;
        let x = solve(last.normal.clone(), e)?;
        let mx: Vec<f64> = m
            .iter()
            .map(|r| r.iter().zip(&x).map(|(a, b)| a * b).sum())
            .collect();
        *s = x
            .iter()
            .zip(&mx)
            .map(|(a, b)| a * b)
            .sum::<f64>()
            .max(0.0)
            .sqrt();
    }
    Some(sigma)
}

/// The bands of harmonics `orders` about m f₀ of `curve`: ±(1.4 m f₀
/// (V/c_R)/(1 − V/c_R) + max(1 Hz, 8 bins)), kept when that stays within
/// 0.45 of the gap to the nearest other order (so that no band holds a
/// neighbour's sweep) and below the Nyquist frequency.
pub fn basebands(r: &Record, curve: &Curve, c: f64, spans: &[(usize, f64, f64)]) -> Vec<Baseband> {
    let orders: Vec<usize> = spans.iter().map(|s| s.0).collect();
    let fs = r.sample_rate_hz;
    let n = r.samples.len();
    let df = fs / n as f64;
    let mach = (curve.speed_m_s / c).min(0.4);
    let spec = real_dft(&r.samples);
    let mut out = Vec::new();
    for &(m, t_lo, t_hi) in spans {
        let f = m as f64 * curve.f0_hz;
        let half = 1.4 * f * mach / (1.0 - mach) + (8.0 * df).max(1.0);
        let gap = orders
            .iter()
            .filter(|&&o| o != m)
            .map(|&o| (o as f64 - m as f64).abs())
            .fold(f64::INFINITY, f64::min)
            .min(m as f64)
            * curve.f0_hz;
        if half > 0.45 * gap || f + half >= 0.5 * fs {
            continue;
        }
        let len = OVERSAMPLE * ((2.0 * half / df).ceil() as usize).next_power_of_two();
        let kc = (f / df).round() as isize;
        let mut buf = vec![Complex64::new(0.0, 0.0); len];
        // The band's bins only; the rest of the buffer is the zero padding
        // of the oversampling.
        let reach = (half / df).ceil() as isize;
        let mut bins = 0;
        for q in -reach..=reach {
            let k = kc + q;
            if k <= 0 || k as usize >= spec.len() {
                continue;
            }
            buf[q.rem_euclid(len as isize) as usize] = spec[k as usize] * (2.0 / n as f64);
            bins += 1;
        }
        fft::complex_inverse(len).process(&mut buf);
        let dt = n as f64 / fs / len as f64;
        let at = |t: f64| (((t - r.start_s) / dt).round().max(0.0) as usize).min(len);
        out.push(Baseband {
            order: m,
            fc_hz: kc as f64 * df,
            start_s: r.start_s,
            dt_s: dt,
            y: buf,
            lo: at(t_lo),
            hi: at(t_hi),
            bins,
        });
    }
    out
}

/// Segments [j0, j1) of a baseband for the curve: each at most `t_max` s
/// and [`KAPPA`]/(m |f′(t)| D_span) long (D_span = [`AXLE_SPAN_M`]/V), at
/// least 2 samples.
fn segments(bb: &Baseband, curve: &Curve, c: f64, t_max: f64) -> Vec<(usize, usize)> {
    let span = AXLE_SPAN_M / curve.speed_m_s.max(0.1);
    let m = bb.order as f64;
    let n = bb.hi;
    let mut out = Vec::new();
    let mut j = bb.lo;
    while j < n {
        let t = bb.start_s + j as f64 * bb.dt_s;
        // The last axle sees the sweep up to D_span later than the first.
        let rate = m * [0.0, 0.5, 1.0]
            .iter()
            .map(|k| curve.sweep_rate(t - k * span, c, 0.02).abs())
            .fold(0.0, f64::max);
        let len_s = (KAPPA / (rate * span).max(1e-12)).min(t_max);
        let len = ((len_s / bb.dt_s).round() as usize).max(2);
        out.push((j, (j + len).min(n)));
        j += len;
    }
    out
}

/// What one evaluation gives: the residual S, the projected energy, the
/// Gauss-Newton matrix Re JᴴJ and gradient Re Jᴴr, the samples and
/// segments counted.
struct Eval {
    residual: f64,
    normal: [[f64; 4]; 4],
    gradient: [f64; 4],
    samples: usize,
    segments: usize,
}

/// S(θ) and its Gauss-Newton terms over the segmented basebands.
impl GaussNewton for Eval {
    fn residual(&self) -> f64 {
        self.residual
    }
    fn normal(&self, i: usize, j: usize) -> f64 {
        self.normal[i][j]
    }
    fn gradient(&self, k: usize) -> f64 {
        self.gradient[k]
    }
}

fn evaluate(bands: &[(Baseband, Vec<(usize, usize)>)], curve: &Curve, c: f64, gamma: f64) -> Eval {
    let (tau0, f0, v, d) = (curve.tau0_s, curve.f0_hz, curve.speed_m_s, curve.offset_m);
    let mut e = Eval {
        residual: 0.0,
        normal: [[0.0; 4]; 4],
        gradient: [0.0; 4],
        samples: 0,
        segments: 0,
    };
    for (bb, segs) in bands {
        let m = bb.order as f64;
        let w = TAU * m * f0;
        let ln_a0 = -0.5 * d.ln() - gamma * w * d / c;
        for &(j0, j1) in segs {
            let (mut a, mut b) = (0.0, Complex64::new(0.0, 0.0));
            let mut ck = [0.0f64; 4]; // c_k = i ck[k]
            let mut ek = [Complex64::new(0.0, 0.0); 4]; // e_k = −i ek[k]
            let mut g = [[0.0f64; 4]; 4];
            let mut yy = 0.0;
            for j in j0..j1 {
                let y = bb.y[j];
                yy += y.norm_sqr();
                let t = bb.start_s + j as f64 * bb.dt_s;
                let (tau, x, rho, beta) = curve.geometry(t, c);
                let loss = -gamma * w * rho / (beta * c) - ln_a0;
                let amp = loss.exp() / (rho.sqrt() * beta * beta * beta.sqrt());
                if amp.is_nan() || amp < NEGLIGIBLE {
                    continue;
                }
                let phase = w * (tau - tau0) - TAU * bb.fc_hz * (t - bb.start_s);
                let u = Complex64::from_polar(amp, phase);
                let uu = amp * amp;
                // dτ/dθ at fixed t: −(∂ρ/∂θ at fixed τ)/(c β).
                let k = -1.0 / (c * beta);
                let dtau = [
                    k * (-v * x / rho),
                    0.0,
                    k * (x * x / (v * rho)),
                    k * (d / rho),
                ];
                let dphi = [
                    w * (dtau[0] - 1.0),
                    TAU * m * (tau - tau0),
                    w * dtau[2],
                    w * dtau[3],
                ];
                let uy = u.conj() * y;
                a += uu;
                b += uy;
                for p in 0..4 {
                    ck[p] += dphi[p] * uu;
                    ek[p] += dphi[p] * uy;
                    for q in p..4 {
                        g[p][q] += dphi[p] * dphi[q] * uu;
                    }
                }
                e.samples += 1;
            }
            e.residual += yy;
            if a <= 0.0 {
                continue;
            }
            e.segments += 1;
            e.residual -= b.norm_sqr() / a;
            let gain = b / a;
            let g2 = gain.norm_sqr();
            // c_k = i ck, e_k = −i ek: Re(c̄_k c_l) = ck_k ck_l;
            // e_k − g c̄_k = −i ek + i g ck.
            for p in 0..4 {
                let dev =
                    Complex64::new(0.0, -1.0) * ek[p] + Complex64::new(0.0, 1.0) * gain * ck[p];
                e.gradient[p] += (-(gain.conj()) * dev).re;
                for q in p..4 {
                    let h = g2 * (g[p][q] - ck[p] * ck[q] / a);
                    e.normal[p][q] += h;
                    if q != p {
                        e.normal[q][p] += h;
                    }
                }
            }
        }
    }
    e
}

/// The residual S(θ) of `curve` on the bands of `orders` about `at`'s
/// harmonics, segmented for `at` with segments of at most `t_max` s, and
/// ‖y‖² (for tests and probes: the objective the refinement minimises).
pub fn residual(
    r: &Record,
    at: &Curve,
    curve: &Curve,
    c: f64,
    gamma: f64,
    spans: &[(usize, f64, f64)],
    t_max: f64,
) -> (f64, f64) {
    let bands: Vec<_> = basebands(r, at, c, spans)
        .into_iter()
        .map(|b| {
            let s = segments(&b, at, c, t_max);
            (b, s)
        })
        .collect();
    let total = bands
        .iter()
        .map(|(b, _)| b.y.iter().map(|y| y.norm_sqr()).sum::<f64>())
        .sum();
    (evaluate(&bands, curve, c, gamma).residual, total)
}

/// The refined curve, its σ of (τ₀, f₀, V, d), and the residual's
/// reduction against the start's on the final segments (a fraction of
/// the start's residual).
#[derive(Debug, Clone, PartialEq)]
pub struct Refined {
    /// The curve.
    pub curve: Curve,
    /// Standard deviations of (τ₀, f₀, V, d).
    pub sigma: [f64; 4],
    /// Harmonics used.
    pub orders: Vec<usize>,
    /// Segments of the last level.
    pub segments: usize,
    /// The residual S at the start over S at the end (both on the last
    /// level's segments): above 1 when the refinement explains more.
    pub gain: f64,
}

fn to_curve(p: &[f64; 4]) -> Curve {
    Curve {
        tau0_s: p[0],
        f0_hz: p[1],
        speed_m_s: p[2],
        offset_m: p[3],
    }
}

/// Levenberg-Marquardt on S over fixed segments from `p`; returns the
/// new parameters and the last evaluation at them.
fn descend(
    bands: &[(Baseband, Vec<(usize, usize)>)],
    p: [f64; 4],
    c: f64,
    gamma: f64,
) -> ([f64; 4], Eval) {
    let (q, e) = descend_equilibrated(p.to_vec(), c, STEPS_PER_LEVEL, |q| {
        evaluate(bands, &to_curve(&[q[0], q[1], q[2], q[3]]), c, gamma)
    });
    ([q[0], q[1], q[2], q[3]], e)
}

/// Refine `start` on the record: the bands of `orders` (those that
/// [`basebands`] keeps), continuation from [`FIRST_SEGMENT_S`] to the
/// record's length. None when no band is kept or the covariance is
/// singular. `gamma` is the ground's loss factor.
pub fn refine(
    r: &Record,
    start: &Curve,
    c: f64,
    gamma: f64,
    spans: &[(usize, f64, f64)],
) -> Option<Refined> {
    let bbs = basebands(r, start, c, spans);
    if bbs.is_empty() {
        return None;
    }
    let duration = r.samples.len() as f64 / r.sample_rate_hz;
    let mut p = [start.tau0_s, start.f0_hz, start.speed_m_s, start.offset_m];
    let mut t_max = FIRST_SEGMENT_S;
    let mut bands;
    loop {
        let cv = to_curve(&p);
        bands = bbs
            .iter()
            .map(|b| (b.clone(), segments(b, &cv, c, t_max)))
            .collect::<Vec<_>>();
        let (q, _) = descend(&bands, p, c, gamma);
        p = q;
        if t_max >= duration {
            break;
        }
        t_max *= 2.0;
    }
    let last = evaluate(&bands, &to_curve(&p), c, gamma);
    let first = evaluate(&bands, start, c, gamma);
    // The oversampled samples' noise is correlated over OVERSAMPLE: that
    // many samples make one independent one.
    let q = OVERSAMPLE as f64;
    let dof = last.samples as f64 - q * (last.segments as f64 + 2.0);
    if dof < q {
        return None;
    }
    let var = q * last.residual / dof;
    let mut sigma = [0.0; 4];
    let a: Vec<Vec<f64>> = last.normal.iter().map(|r| r.to_vec()).collect();
    for (k, s) in sigma.iter_mut().enumerate() {
        let mut e = vec![0.0; 4];
        e[k] = 1.0;
        let col = solve(a.clone(), e)?;
        *s = (0.5 * var * col[k]).max(0.0).sqrt();
    }
    Some(Refined {
        curve: to_curve(&p),
        sigma,
        orders: bbs.iter().map(|b| b.order).collect(),
        segments: last.segments,
        gain: first.residual / last.residual.max(1e-300),
    })
}

#[cfg(test)]
mod tests {
    use super::*;
    use crate::signal::Unit;

    /// A record made from the module's formula itself: one axle, harmonics
    /// 1 and 2 with their own complex amplitudes, the loss law of γ, 250 Hz,
    /// a drive long enough (±150 m) that the ends are 1e-6 of the closest
    /// approach (no taper needed for the DFT's band extraction).
    fn one_axle(curve: &Curve, c: f64, gamma: f64) -> Record {
        let fs = 250.0;
        let n = (2.0 * 150.0 / curve.speed_m_s * fs) as usize;
        let amps = [
            (1usize, Complex64::new(1.0, 0.0)),
            (2, Complex64::from_polar(0.5, 0.7)),
        ];
        let sample = |j: usize| -> f64 {
            let t = j as f64 / fs;
            let tau = curve.emission_time(t, c);
            let x = curve.speed_m_s * (tau - curve.tau0_s);
            let rho = x.hypot(curve.offset_m);
            let beta = 1.0 + curve.speed_m_s * x / (c * rho);
            let at = |(m, a): (usize, Complex64)| {
                let w = TAU * m as f64 * curve.f0_hz;
                let amp = rho.powf(-0.5) * beta.powf(-2.5) * (-gamma * w * rho / (beta * c)).exp();
                (a * Complex64::from_polar(amp, w * (tau - curve.tau0_s))).re
            };
            amps.into_iter().map(at).sum()
        };
        Record {
            unit: Unit::VelocityMS,
            start_s: 0.0,
            sample_rate_hz: fs,
            samples: (0..n).map(sample).collect(),
        }
    }

    /// Closed form: on a one-axle record of the model itself the
    /// residual at the true θ is zero (asserted below 1e-10 of ‖y‖²;
    /// measured 7e-14, the band extraction's leakage and rounding), every
    /// θ off it along the valley of equal slope (V ±0.5%, d ±5%) or across
    /// it (V or d alone) leaves more than 1e-8 of ‖y‖², and the refinement
    /// started 1% off in V, 5% in d and 1e-4 in f₀ returns the truth to
    /// 1e-7 in V and d and 1e-8 in f₀ (measured 2e-10, 1e-9, 2.5e-11).
    #[test]
    fn one_axle_record_closed_form() {
        let c = 137.0;
        let gamma = 0.05;
        let truth = Curve {
            tau0_s: 150.0 / 8.0,
            f0_hz: 40.0,
            speed_m_s: 8.0,
            offset_m: 12.0,
        };
        let r = one_axle(&truth, c, gamma);
        let spans = [(1, 0.0, 1e9), (2, 0.0, 1e9)];
        let (s0, total) = residual(&r, &truth, &truth, c, gamma, &spans, 1e9);
        assert!(s0 < 1e-10 * total, "S(truth) {s0:e} of {total:e}");
        for (dv, dd) in [
            (0.005, 0.05),
            (-0.005, -0.05),
            (0.005, 0.0),
            (0.0, 0.05),
            (-0.005, 0.0),
        ] {
            let off = Curve {
                speed_m_s: truth.speed_m_s * (1.0 + dv),
                offset_m: truth.offset_m * (1.0 + dd),
                ..truth
            };
            let (s, _) = residual(&r, &truth, &off, c, gamma, &spans, 1e9);
            assert!(
                s > 10.0 * s0.max(1e-9 * total),
                "dV {dv} dd {dd}: {s:e} against {s0:e}"
            );
        }
        let start = Curve {
            f0_hz: truth.f0_hz * 1.0001,
            speed_m_s: truth.speed_m_s * 1.01,
            offset_m: truth.offset_m * 1.05,
            ..truth
        };
        let q = refine(&r, &start, c, gamma, &spans).expect("a refinement");
        let rel = |a: f64, b: f64| (a / b - 1.0).abs();
        assert!(rel(q.curve.speed_m_s, 8.0) < 1e-7, "{q:?}");
        assert!(rel(q.curve.f0_hz, 40.0) < 1e-8, "{q:?}");
        assert!(rel(q.curve.offset_m, 12.0) < 1e-7, "{q:?}");
        assert!(q.gain > 1.0, "{q:?}");
    }
}
