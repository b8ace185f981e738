//! The wheeled vehicles' record-level fit (issue 15, step 4f of
//! docs/identify.md): every axle's burst with its own complex gain.
//!
//! # Why
//!
//! A tyre tread's line (a ≈ 45 mm, 200-600 Hz) loses 0.5-1.4 nepers per
//! metre of range in sand, so each axle is heard only within a few metres
//! of its closest approach: the record is a train of short chirps, one an
//! axle, each the first axle's signal delayed by D_n = E_1n/V. A track of
//! spectral peaks fixes only f₀ and the slope f₀V²/(c_R d) there (step
//! 4c). Step 4e's one gain per harmonic ties the bursts' phases to ω D_n,
//! and with a pitch of 45 mm the aliases D_n ± k/f₀ are a few cm apart
//! in E: the search cannot choose among them.
//!
//! # Model
//!
//! Harmonic m of the record, at baseband, is
//!
//! ```text
//! y_m(t) ≈ Σ_{n=1..N} g_{m,n} ũ_m(t − D_n)
//! ```
//!
//! ũ_m the first axle's analytic signal of [`super::coherent`] (the
//! emission-time geometry of `doppler::Curve::geometry`, Eq 11's
//! amplitude ρ^{−1/2} β^{−5/2} and the ground's loss e^{−γωρ/(βc_R)}),
//! and a free complex gain g_{m,n} for each axle and harmonic. The gain
//! absorbs each burst's phase, so a delay is no longer ambiguous modulo
//! 1/f₀: it is fixed by where the burst's chirp passes f₀ and by its
//! envelope. (τ₀, f₀, V, d) are shared by the bursts. V and d are then
//! separated within one burst by the chirp's shape beyond its slope. With
//! T = d/V, M = V/c_R and u = x/d, the arrival is
//! t − τ₀ = T (u + M(√(1 + u²) − 1)) and the phase ω₀ T u, so the burst
//! is a function of (ω₀, T, M): the slope ω₀ M/T is the track's
//! combination, and the phase's departure from a quadratic (of order
//! ω₀ (d/c_R) M u³ and ω₀ (d/c_R) u⁴/8, tens of radians at 300 Hz, 30 m,
//! M = 0.1, |u| ≤ 0.6) gives M itself, hence V = M c_R and d = V T.
//!
//! # Estimator
//!
//! Variable projection (Golub & Pereyra, SIAM J. Numer. Anal. 10 (1973)
//! 413): the gains are the least-squares solution for given θ = (τ₀, f₀,
//! V, d, D_2 … D_N), and the projected residual S(θ) = Σ_m ‖y_m − U_m g_m‖²
//! is minimised by Levenberg-Marquardt (`doppler::descend_equilibrated`),
//! its Jacobian Kaufman's (BIT 15 (1975) 49) in closed form, amplitude
//! and phase (`axle_d`; the phase's as [`super::axlefit`]'s; the first
//! version's forward differences of the projected residual gave the same
//! campaign counts, 2.6 times slower). The start is the track's curve
//! (steps 4-4c), whose slope is right and whose V and d are not: V is
//! laid on a ladder along the valley of equal slope (d ∝ V², [`LADDER_RATIO`]
//! from [`V_LOW`] to 0.15 c_R; off it too when the track's fit is poor,
//! [`OFF_VALLEY`]); at each rung the axles are placed greedily (N = 1 …
//! [`MAX_AXLES`], each at the shift of the baseband's step that most
//! raises the projected energy, at least [`MIN_GAP_M`]/V from the others;
//! N by BIC, Schwarz 1978), then refined by a few steps; the best distinct
//! rungs (least BIC, more than [`DISTINCT_V`] apart in ln V) are refined to
//! convergence. The greedy layouts at the rungs are often wrong where a
//! minimum's delays in seconds are right (the bursts fix their times, not V),
//! so the ladder is laid again from each converged minimum's delays and arrival
//! (the relay), then from the best one (at most [`RELAYS`] times, while the
//! least BIC falls); then each axle is dropped in turn while the BIC falls (the
//! greedy N is fixed through the descents), and of two axles closer than
//! [`MIN_GAP_M`] one is dropped (whichever leaves the lower BIC). The search is
//! on the tracked spans; the minimum it finds is then descended once more
//! ([`FINAL_STEPS`] at most) on step 4e's widened windows (`axlefit::widened`),
//! whose samples beside the track, below its threshold, still hold the bursts'
//! tails. Measured (100 campaign trials, V within 2%, on the records before
//! `signal`'s ladder followed the loss): truck 87 → 89, its fast far passes
//! (trial 0, 14.3 m/s at 29.9 m: V −2.71% → −0.61%), Fuchs 87 → 87. The whole
//! search on the widened windows gave the truck 92 but refused three close
//! Fuchs passes: their noise-only samples hid the true basin from the ladder
//! (trial 53: minima at V 10-16 m/s against the true 7.9). The σ are the
//! least-squares estimator's covariance on the widened windows, each band's
//! noise from its residual and its samples' correlation
//! (`coherent::covariance_sigma`, as [`super::axlefit`]'s), widened by the
//! other converged minima ([`mixture_sigma`], the weights from every minimum's
//! BIC on the tracked spans). The share left unexplained is taken on the
//! tracked spans.

use std::f64::consts::TAU;

use num_complex::Complex64;
use rayon::prelude::*;

use super::coherent::{basebands, covariance_sigma, Baseband, OVERSAMPLE};
use super::doppler::{descend_equilibrated, Curve, Eval, NEGLIGIBLE};
use crate::model::fft;
use crate::signal::Record;

/// Most axles (bursts) tried: wheeled vehicles have 2-4 axles.
pub const MAX_AXLES: usize = 4;

/// Two axles are at least this far apart, m (a tandem pair is 1.3 m or
/// more apart).
pub const MIN_GAP_M: f64 = 0.9;

/// The bursts are searched within ±(SPAN_M/V + [`SLACK_S`]) of the
/// start's τ₀, m.
pub const SPAN_M: f64 = 7.0;

/// The search reaches this much further, s: the track's closest
/// approach (a one-axle curve through the copies, its f₀ replaced by the
/// track's mean in step 4c) is off the axles' by up to a few tenths of a
/// second (0.4-0.7 s measured on a 14 m/s truck pass).
pub const SLACK_S: f64 = 0.8;

/// Lowest speed of the ladder, m/s.
pub const V_LOW: f64 = 1.5;

/// Ratio of the ladder's rungs.
pub const LADDER_RATIO: f64 = 1.06;

/// The ladder's offsets at each rung's V, as multiples of the offset that
/// the track's slope f₀V²/(c_R d) gives, when a tyre tread's track fit is
/// poor (reduced χ² over [`TRACK_MISFIT`], the caller's test): a close,
/// slow pass whose axles' long, overlapping bursts bias the track's slope
/// (the truck at 3.1 m/s, 11.7 m, campaign trial 68: χ²_ν 51, its slope's
/// d 35% high at the true V) is off the valley. Otherwise the valley alone
/// (the first).
pub const OFF_VALLEY: [f64; 3] = [1.0, 0.7, 1.0 / 0.7];

/// The track fit's reduced χ² above which a tyre tread's slope is not
/// trusted ([`OFF_VALLEY`]): 17 of the truck's 100 campaign tracks and 8
/// of the Fuchs's (close or slow passes, high SNR, the axles'
/// interference the misfit). Not for a track's pitch, where step 4f is
/// the fallback of 4e: on the heavy tracked vehicle's slow far passes
/// (χ²_ν 24) the ladder off the valley found a spurious fast pass-by
/// (trial 84: V +664%, kept over 4e's +0.2%).
pub const TRACK_MISFIT: f64 = 10.0;

/// Rungs refined to convergence: the best, each more than
/// [`DISTINCT_V`] in ln V from every better one.
const BEST_RUNGS: usize = 3;

/// Rungs (after their steps) closer than this in ln V are one minimum.
pub const DISTINCT_V: f64 = 0.1;

/// Relays at most: the ladder laid again from the best minimum's delays
/// and arrival, until its best minimum no longer changes.
pub const RELAYS: usize = 3;

/// Levenberg-Marquardt steps on each rung.
const RUNG_STEPS: usize = 6;
/// Levenberg-Marquardt steps of the final refinements and of the descent
/// on the widened windows.
pub const FINAL_STEPS: usize = 40;

/// The fit takes every STRIDE-th baseband sample (oversampled
/// [`OVERSAMPLE`] times: every second still holds the band).
const STRIDE: usize = 2;

/// The ladder's rungs take every RUNG_STRIDE-th sample (the band's
/// Nyquist rate: the rungs only rank the valley).
const RUNG_STRIDE: usize = 4;

/// The burst search's delays are on a grid of this many of the finest
/// band's steps (a few ms: a burst's chirp of 20-40 Hz correlates over
/// 25-50 ms; the descent then refines the delays).
const SEARCH_STEP: usize = 4;

/// The fitted bursts and curve.
#[derive(Debug, Clone, PartialEq)]
pub struct WheeledFit {
    /// The curve; τ₀ is the first axle's closest approach.
    pub curve: Curve,
    /// σ of (τ₀, f₀, V, d).
    pub sigma: [f64; 4],
    /// Delays of every axle behind the first, s (sorted, the first 0).
    pub delays_s: Vec<f64>,
    /// S over Σ‖y‖² (the fitted samples).
    pub residual: f64,
    /// The signal's share left unexplained: (S − N)/(Σ‖y‖² − N), N the
    /// noise's energy in the fitted samples from the bands' samples
    /// outside them (None when fewer than [`NOISE_SAMPLES`] lie outside,
    /// or N is not below Σ‖y‖²).
    pub unexplained: Option<f64>,
    /// Harmonics used.
    pub orders: Vec<usize>,
}

impl WheeledFit {
    /// Axle positions behind the first, m (D_n V).
    pub fn positions_m(&self) -> Vec<f64> {
        self.delays_s
            .iter()
            .map(|d| d * self.curve.speed_m_s)
            .collect()
    }
}

fn to_curve(p: &[f64]) -> Curve {
    Curve {
        tau0_s: p[0],
        f0_hz: p[1],
        speed_m_s: p[2],
        offset_m: p[3],
    }
}

/// The first axle's baseband signal of `bb` at `t − delay` for `cv`,
/// relative to the closest approach's amplitude; zero where negligible.
#[inline]
fn axle(
    bb: &Baseband,
    cv: &Curve,
    c: f64,
    gamma: f64,
    t: f64,
    delay: f64,
    ln_a0: f64,
) -> Complex64 {
    let w = TAU * bb.order as f64 * cv.f0_hz;
    let (tau, _, rho, beta) = cv.geometry(t - delay, c);
    let loss = -gamma * w * rho / (beta * c) - ln_a0;
    let amp = loss.exp() / (rho.sqrt() * beta * beta * beta.sqrt());
    if !amp.is_finite() || amp < NEGLIGIBLE {
        return Complex64::new(0.0, 0.0);
    }
    Complex64::from_polar(
        amp,
        w * (tau - cv.tau0_s) - TAU * bb.fc_hz * (t - bb.start_s),
    )
}

fn ln_a0(bb: &Baseband, cv: &Curve, c: f64, gamma: f64) -> f64 {
    let w = TAU * bb.order as f64 * cv.f0_hz;
    -0.5 * cv.offset_m.ln() - gamma * w * cv.offset_m / c
}

/// Solve the small Hermitian system G g = b (Gaussian elimination with
/// partial pivoting, a ridge of 1e-12 of the trace); None if singular.
#[allow(clippy::needless_range_loop)]
fn solve_complex(mut a: Vec<Vec<Complex64>>, mut b: Vec<Complex64>) -> Option<Vec<Complex64>> {
    let n = b.len();
    let ridge = 1e-12 * (0..n).map(|i| a[i][i].re).sum::<f64>();
    for (i, row) in a.iter_mut().enumerate() {
        row[i] += ridge;
    }
    for col in 0..n {
        let piv = (col..n).max_by(|&i, &j| a[i][col].norm().total_cmp(&a[j][col].norm()))?;
        if a[piv][col].norm() < 1e-300 {
            return None;
        }
        a.swap(col, piv);
        b.swap(col, piv);
        for row in col + 1..n {
            let f = a[row][col] / a[col][col];
            for k in col..n {
                let x = a[col][k];
                a[row][k] -= f * x;
            }
            let x = b[col];
            b[row] -= f * x;
        }
    }
    let mut x = vec![Complex64::new(0.0, 0.0); n];
    for row in (0..n).rev() {
        let s: Complex64 = (row + 1..n).map(|k| a[row][k] * x[k]).sum();
        x[row] = (b[row] - s) / a[row][row];
    }
    Some(x)
}

/// The first axle's baseband signal at `t − delay` with the derivatives
/// of its logarithm, ∂ln A/∂θ + i ∂φ/∂θ, in (τ₀, f₀, V, d) and in the
/// delay, None where negligible. The phase's are `axlefit`'s; the
/// amplitude's, of ln A = −γωρ/(βc_R) − ½ ln ρ − (5/2) ln β, follow from
/// the emission geometry t = τ + ρ/c_R, x = V(τ − τ₀), ρ² = x² + d²,
/// β = 1 + Vx/(c_R ρ):
///
/// ```text
/// β dτ = dt − (u/c)(τ − τ₀) dV + (uV/c) dτ₀ − (d/(ρc)) dd,   u = x/ρ
/// dx = (τ − τ₀) dV + V (dτ − dτ₀),   dρ = u dx + (d/ρ) dd
/// du = (dx − u dρ)/ρ,   dβ = (u dV + V du)/c
/// ```
///
/// (the delay enters as dt = −dD). Far, on a lossy ground, the loss's
/// e-folds κρ/β (κ = γω/c_R) change with V and d as fast as the chirp's
/// phase. The descent stops where the gradient it is given vanishes, so
/// without these terms it stopped short of S's minimum (by 0.70 σ_V in
/// `far_fast_fit_is_the_minimum_of_its_residual`). Measured on the Fuchs
/// campaign (2026-12-24, eighth session): V within 2% in 82 → 90 of 100
/// trials (91 with `super::RETRY_BURST_RESIDUAL`; the truck 92 → 94 with
/// both). For a tyre tread only ([`Reach::tyres`]; [`evaluate`] zeroes
/// the amplitude's part otherwise). (The closest approach's normalisation
/// ln_a0 is a constant of the band, absorbed by the gains.)
#[inline]
fn axle_d(
    bb: &Baseband,
    cv: &Curve,
    c: f64,
    gamma: f64,
    t: f64,
    delay: f64,
    ln_a0: f64,
) -> Option<(Complex64, [Complex64; 5])> {
    let (tau0, v, d) = (cv.tau0_s, cv.speed_m_s, cv.offset_m);
    let m = bb.order as f64;
    let w = TAU * m * cv.f0_hz;
    let (tau, x, rho, beta) = cv.geometry(t - delay, c);
    let loss = -gamma * w * rho / (beta * c) - ln_a0;
    let amp = loss.exp() / (rho.sqrt() * beta * beta * beta.sqrt());
    if !amp.is_finite() || amp < NEGLIGIBLE {
        return None;
    }
    let u = x / rho;
    let since = tau - tau0;
    let inv_b = 1.0 / beta;
    // d ln A = a_rho dρ + a_beta dβ (+ the f₀ term, through ω).
    let a_rho = -gamma * w * inv_b / c - 0.5 / rho;
    let a_beta = (gamma * w * rho * inv_b / c - 2.5) * inv_b;
    // For a parameter moving τ by dtau (and τ₀ by dtau0, V by dv, d by
    // dd): x, then ρ, u and β, then ln A and φ.
    let along = |dtau: f64, dtau0: f64, dv: f64, dd: f64| {
        let dx = since * dv + v * (dtau - dtau0);
        let drho = u * dx + d / rho * dd;
        let du = (dx - u * drho) / rho;
        let dbeta = (u * dv + v * du) / c;
        Complex64::new(a_rho * drho + a_beta * dbeta, w * (dtau - dtau0))
    };
    let k = u / c * inv_b;
    let dw = TAU * m;
    let dlog = [
        along(k * v, 1.0, 0.0, 0.0),
        Complex64::new(-gamma * dw * rho * inv_b / c, dw * since),
        along(-k * since, 0.0, 1.0, 0.0),
        along(-d / (rho * c) * inv_b, 0.0, 0.0, 1.0),
        along(-inv_b, 0.0, 0.0, 0.0),
    ];
    let phase = w * (tau - tau0) - TAU * bb.fc_hz * (t - bb.start_s);
    Some((Complex64::from_polar(amp, phase), dlog))
}

/// One axle's sample and its logarithm's derivatives ([`axle_d`]).
type Column = (Complex64, [Complex64; 5]);

/// S(θ), θ = (τ₀, f₀, V, d, D_2 …), over every `stride`-th sample, with
/// Kaufman's Jacobian for several linear parameters (Kaufman, BIT 15
/// (1975) 49): with the gains g = G⁻¹Uᴴy (G = UᴴU) and v_k = ∂(U g)/∂θ_k
/// at fixed g, J_k = −P⊥ v_k, P⊥ = 1 − U G⁻¹ Uᴴ; since r = y − U g is
/// orthogonal to U, Jᴴ_k r = −v_kᴴ r and Re Jᴴ_k J_l = Re(v_kᴴ v_l −
/// (Uᴴ v_k)ᴴ G⁻¹ (Uᴴ v_l)). The derivatives of amplitude and phase are
/// in closed form ([`axle_d`]).
#[allow(clippy::needless_range_loop)]
fn evaluate(bands: &[Baseband], p: &[f64], c: f64, law: Law, stride: usize) -> Eval {
    let gamma = law.gamma;
    let cv = to_curve(p);
    let np = p.len();
    let delays: Vec<f64> = std::iter::once(0.0).chain(p[4..].iter().copied()).collect();
    let na = delays.len();
    let zero = Complex64::new(0.0, 0.0);
    let mut e = Eval {
        residual: 0.0,
        normal: vec![vec![0.0; np]; np],
        gradient: vec![0.0; np],
        samples: 0,
    };
    for bb in bands {
        let a0 = ln_a0(bb, &cv, c, gamma);
        let idx: Vec<usize> = (bb.lo..bb.hi).step_by(stride).collect();
        // Columns and their logarithms' derivatives, sample by sample.
        let cols: Vec<Vec<Option<Column>>> = idx
            .iter()
            .map(|&j| {
                let t = bb.start_s + j as f64 * bb.dt_s;
                delays
                    .iter()
                    .map(|&dn| {
                        axle_d(bb, &cv, c, gamma, t, dn, a0).map(|(u, mut dlog)| {
                            if !law.amplitude {
                                dlog.iter_mut().for_each(|z| z.re = 0.0);
                            }
                            (u, dlog)
                        })
                    })
                    .collect()
            })
            .collect();
        let u = |s: usize, n: usize| cols[s][n].map_or(zero, |x| x.0);
        let mut g = vec![vec![zero; na]; na];
        let mut b = vec![zero; na];
        for (s, &j) in idx.iter().enumerate() {
            for k in 0..na {
                let uk = u(s, k).conj();
                b[k] += uk * bb.y[j];
                for l in k..na {
                    g[k][l] += uk * u(s, l);
                }
            }
        }
        for k in 0..na {
            for l in 0..k {
                g[k][l] = g[l][k].conj();
            }
        }
        e.samples += idx.len();
        let yy: f64 = idx.iter().map(|&j| bb.y[j].norm_sqr()).sum();
        let ok = (0..na).all(|i| g[i][i].re > 0.0);
        let Some(gains) = ok.then(|| solve_complex(g.clone(), b.clone())).flatten() else {
            e.residual += yy;
            continue;
        };
        let mut vv = vec![vec![zero; np]; np];
        let mut vr = vec![zero; np];
        let mut uv = vec![vec![zero; np]; na];
        let mut rr = 0.0;
        let mut v = vec![zero; np];
        for (s, &j) in idx.iter().enumerate() {
            let mut fit = zero;
            v.iter_mut().for_each(|x| *x = zero);
            for n in 0..na {
                let Some((un, dlog)) = cols[s][n] else {
                    continue;
                };
                let gu = gains[n] * un;
                fit += gu;
                for k in 0..4 {
                    v[k] += gu * dlog[k];
                }
                if n > 0 {
                    v[3 + n] += gu * dlog[4];
                }
            }
            let r = bb.y[j] - fit;
            rr += r.norm_sqr();
            for k in 0..np {
                vr[k] += v[k].conj() * r;
                for l in k..np {
                    vv[k][l] += v[k].conj() * v[l];
                }
            }
            for n in 0..na {
                let un = u(s, n).conj();
                for k in 0..np {
                    uv[n][k] += un * v[k];
                }
            }
        }
        e.residual += rr;
        // G⁻¹ (Uᴴ v_l) for every l.
        let ginv: Vec<Vec<Complex64>> = (0..np)
            .map(|l| {
                let col: Vec<Complex64> = (0..na).map(|n| uv[n][l]).collect();
                solve_complex(g.clone(), col).unwrap_or_else(|| vec![zero; na])
            })
            .collect();
        for k in 0..np {
            e.gradient[k] += -vr[k].re;
            for l in k..np {
                let proj: Complex64 = (0..na).map(|n| uv[n][k].conj() * ginv[l][n]).sum();
                let h = (vv[k][l] - proj).re;
                e.normal[k][l] += h;
                if l != k {
                    e.normal[l][k] += h;
                }
            }
        }
    }
    e
}

/// S alone at θ over every [`STRIDE`]-th sample.
fn residual_only(bands: &[Baseband], p: &[f64], c: f64, law: Law) -> f64 {
    evaluate(bands, p, c, law, STRIDE).residual
}

/// BIC of S over `samples` strided complex samples with `k` real
/// parameters: n = 2 samples STRIDE/q independent real samples.
fn bic(s: f64, samples: usize, k: usize) -> f64 {
    bic_n(s, samples * STRIDE, k)
}

/// BIC of S over `samples` complex samples of the oversampled basebands.
fn bic_n(s: f64, samples: usize, k: usize) -> f64 {
    let n = 2.0 * samples as f64 / OVERSAMPLE as f64;
    n * (s.max(1e-300) / n).ln() + k as f64 * n.ln()
}

/// Real parameters of N axles on `bands` bands: four, N − 1 delays, two
/// per gain.
fn params(axles: usize, bands: usize) -> usize {
    4 + (axles - 1) + 2 * axles * bands
}

/// One band's tables for the burst search at a curve: the template ũ on
/// the band's grid extended by ±k samples, its spectrum, and c(m) =
/// Σ_i ũ*(t_i + (m − k) Δt) y_i and E(m) = Σ_i |ũ(t_i + (m − k) Δt)|² for
/// m = 0 … 2k (the template delayed by s = k − m samples).
struct Tab {
    dt: f64,
    k: isize,
    n: usize,
    size: usize,
    /// FFT of the template, zero-padded to `size`.
    spec_u: Vec<Complex64>,
    u: Vec<Complex64>,
    corr: Vec<Complex64>,
    energy: Vec<f64>,
}

/// Forward complex FFT through the crate's inverse plan:
/// F(x) = conj(F⁻¹(conj x)).
fn forward(mut x: Vec<Complex64>) -> Vec<Complex64> {
    x.iter_mut().for_each(|z| *z = z.conj());
    fft::complex_inverse(x.len()).process(&mut x);
    x.iter_mut().for_each(|z| *z = z.conj());
    x
}

impl Tab {
    fn new(bb: &Baseband, cv: &Curve, c: f64, gamma: f64, span_s: f64) -> Self {
        let k = (span_s / bb.dt_s).ceil() as isize;
        let a0 = ln_a0(bb, cv, c, gamma);
        let lo = bb.lo as isize - k;
        let u: Vec<Complex64> = (lo..bb.hi as isize + k)
            .map(|j| axle(bb, cv, c, gamma, bb.start_s + j as f64 * bb.dt_s, 0.0, a0))
            .collect();
        let n = bb.hi - bb.lo;
        let size = (u.len() + n).next_power_of_two();
        let mut pu = u.clone();
        pu.resize(size, Complex64::new(0.0, 0.0));
        let spec_u = forward(pu);
        let mut t = Tab {
            dt: bb.dt_s,
            k,
            n,
            size,
            spec_u,
            u,
            corr: vec![],
            energy: vec![],
        };
        t.corr = t.correlate(&bb.y[bb.lo..bb.hi]);
        // Sliding sums of |ũ|² over n samples.
        let mut acc = vec![0.0; t.u.len() + 1];
        for (i, z) in t.u.iter().enumerate() {
            acc[i + 1] = acc[i] + z.norm_sqr();
        }
        t.energy = (0..=(2 * k) as usize)
            .map(|m| acc[m + n] - acc[m])
            .collect();
        t
    }

    /// Σ_i ũ*(i + m) x_i for m = 0 … 2k (x of n samples), by FFT:
    /// F⁻¹(F(ũ) · conj F(x)) at m is Σ_i ũ(i + m) x*_i.
    fn correlate(&self, x: &[Complex64]) -> Vec<Complex64> {
        let mut px = x.to_vec();
        px.resize(self.size, Complex64::new(0.0, 0.0));
        let sx = forward(px);
        let mut z: Vec<Complex64> = self
            .spec_u
            .iter()
            .zip(&sx)
            .map(|(a, b)| a * b.conj())
            .collect();
        fft::complex_inverse(self.size).process(&mut z);
        (0..=(2 * self.k) as usize)
            .map(|m| z[m].conj() / self.size as f64)
            .collect()
    }

    /// The index m of a delay of `d` s.
    fn index(&self, d: f64) -> Option<usize> {
        let m = self.k - (d / self.dt).round() as isize;
        (m >= 0 && m <= 2 * self.k).then_some(m as usize)
    }

    /// The template delayed by `d` over the fitted window.
    fn window(&self, d: f64) -> Option<Vec<Complex64>> {
        let m = self.index(d)?;
        Some(self.u[m..m + self.n].to_vec())
    }
}

/// The greedy bursts about `cv`: delays (relative to τ₀) of N = 1 …
/// [`MAX_AXLES`] axles, each added at the delay (a step of the finest
/// band's grid) that most raises the projected energy Σ_m bᴴG⁻¹b with
/// the others held, then every earlier one re-placed once. Each N's
/// delays and its residual Σ‖y‖² − energy.
#[allow(clippy::needless_range_loop)]
fn greedy(bands: &[Baseband], cv: &Curve, c: f64, gamma: f64) -> Vec<(Vec<f64>, f64)> {
    let v = cv.speed_m_s.max(0.1);
    let span = SPAN_M / v + SLACK_S;
    let tabs: Vec<Tab> = bands
        .iter()
        .map(|b| Tab::new(b, cv, c, gamma, span))
        .collect();
    let total: f64 = bands
        .iter()
        .map(|b| b.y[b.lo..b.hi].iter().map(|y| y.norm_sqr()).sum::<f64>())
        .sum();
    let dt = SEARCH_STEP as f64 * tabs.iter().map(|t| t.dt).fold(f64::INFINITY, f64::min);
    let kmax = (span / dt).floor() as isize;
    let gap = MIN_GAP_M / v;
    // The projected energy of `others` plus a candidate, for every
    // candidate: per band, the others' windows correlated with the
    // template (their cross terms with every candidate).
    let scan = |others: &[f64]| -> Option<f64> {
        let pre: Vec<_> = tabs
            .iter()
            .map(|t| {
                let wins: Vec<Vec<Complex64>> =
                    others.iter().filter_map(|&d| t.window(d)).collect();
                let cross: Vec<Vec<Complex64>> = wins.iter().map(|w| t.correlate(w)).collect();
                let n = wins.len();
                let mut g = vec![vec![Complex64::new(0.0, 0.0); n + 1]; n + 1];
                let mut b = vec![Complex64::new(0.0, 0.0); n + 1];
                for a in 0..n {
                    b[a] = t
                        .index(others[a])
                        .map_or(Complex64::new(0.0, 0.0), |m| t.corr[m]);
                    for q in a..n {
                        g[a][q] = wins[a]
                            .iter()
                            .zip(&wins[q])
                            .map(|(x, y)| x.conj() * y)
                            .sum();
                        g[q][a] = g[a][q].conj();
                    }
                }
                (wins, cross, g, b)
            })
            .collect();
        (-kmax..=kmax)
            .into_par_iter()
            .map(|s| s as f64 * dt)
            .filter(|d| others.iter().all(|o| (d - o).abs() >= gap))
            .filter_map(|d| {
                let mut e = 0.0;
                for (t, (wins, cross, g0, b0)) in tabs.iter().zip(&pre) {
                    if wins.len() != others.len() {
                        return None;
                    }
                    let m = t.index(d)?;
                    let n = others.len() + 1;
                    let mut g = g0.clone();
                    let mut b = b0.clone();
                    for a in 0..n - 1 {
                        // ⟨ũ_cand, ũ_a⟩ = Σ ũ*(i + m) w_a(i).
                        g[n - 1][a] = cross[a][m];
                        g[a][n - 1] = cross[a][m].conj();
                    }
                    b[n - 1] = t.corr[m];
                    g[n - 1][n - 1] = Complex64::new(t.energy[m], 0.0);
                    if g.iter().enumerate().any(|(i, r)| r[i].re <= 0.0) {
                        return None;
                    }
                    let x = solve_complex(g, b.clone())?;
                    e += b
                        .iter()
                        .zip(&x)
                        .map(|(b, x)| (b.conj() * x).re)
                        .sum::<f64>();
                }
                Some((d, e))
            })
            .max_by(|a, b| a.1.total_cmp(&b.1))
            .map(|x| x.0)
    };
    let energy_of = |set: &[f64]| -> f64 {
        tabs.iter()
            .map(|t| {
                let wins: Vec<Vec<Complex64>> = set.iter().filter_map(|&d| t.window(d)).collect();
                let n = wins.len();
                let mut g = vec![vec![Complex64::new(0.0, 0.0); n]; n];
                let mut b = vec![Complex64::new(0.0, 0.0); n];
                for a in 0..n {
                    b[a] = t.corr[t.index(set[a]).unwrap_or(0)];
                    for q in a..n {
                        g[a][q] = wins[a]
                            .iter()
                            .zip(&wins[q])
                            .map(|(x, y)| x.conj() * y)
                            .sum();
                        g[q][a] = g[a][q].conj();
                    }
                }
                if n == 0 || g.iter().enumerate().any(|(i, r)| r[i].re <= 0.0) {
                    return 0.0;
                }
                solve_complex(g, b.clone()).map_or(0.0, |x| {
                    b.iter().zip(&x).map(|(b, x)| (b.conj() * x).re).sum()
                })
            })
            .sum()
    };
    let mut delays: Vec<f64> = Vec::new();
    let mut out = Vec::new();
    while delays.len() < MAX_AXLES {
        let Some(d) = scan(&delays) else { break };
        delays.push(d);
        for i in 0..delays.len().saturating_sub(1) {
            let others: Vec<f64> = delays
                .iter()
                .enumerate()
                .filter(|(k, _)| *k != i)
                .map(|(_, x)| *x)
                .collect();
            if let Some(x) = scan(&others) {
                delays[i] = x;
            }
        }
        out.push((delays.clone(), total - energy_of(&delays)));
    }
    out
}

/// The closest two of θ's axles (τ₀, f₀, V, d, D_2 … D_N; axle 0 the
/// reference): their indices and how far apart they are, s. None for one
/// axle.
fn closest_pair(p: &[f64]) -> Option<(usize, usize, f64)> {
    let d: Vec<f64> = std::iter::once(0.0).chain(p[4..].iter().copied()).collect();
    (0..d.len())
        .flat_map(|i| (i + 1..d.len()).map(move |j| (i, j)))
        .map(|(i, j)| (i, j, (d[i] - d[j]).abs()))
        .min_by(|a, b| a.2.total_cmp(&b.2))
}

/// Whether every two of θ's axles are at least [`MIN_GAP_M`] apart.
fn apart(p: &[f64]) -> bool {
    let gap = MIN_GAP_M / p[2].abs().max(f64::MIN_POSITIVE);
    closest_pair(p).is_none_or(|(_, _, dt)| dt >= gap)
}

/// θ of a curve and delays about its τ₀: the first delay made the
/// reference (τ₀ + D_1, the others less D_1).
fn rereferenced(cv: &Curve, delays: &[f64]) -> Vec<f64> {
    let d0 = delays[0];
    let mut p = vec![cv.tau0_s + d0, cv.f0_hz, cv.speed_m_s, cv.offset_m];
    p.extend(delays[1..].iter().map(|d| d - d0));
    p
}

fn debug() -> bool {
    std::env::var("WHEELED_DEBUG").is_ok()
}

/// How far step 4f's search reaches beyond the track, and what it takes
/// the bursts to be (the caller's policy).
#[derive(Debug, Clone, Copy, Default, PartialEq, Eq)]
pub struct Reach {
    /// The track's slope is not trusted: each rung also off the valley
    /// ([`OFF_VALLEY`]).
    pub off_valley: bool,
    /// The line is a tyre tread's, each burst an axle's with the model's
    /// amplitude law. Then (1) the search's minimum is descended once more
    /// on the widened windows (`axlefit::widened`); (2) no two axles stay
    /// closer than [`MIN_GAP_M`] after the descents (two bursts 0.2-0.4 m
    /// apart model one burst's shape); (3) the Jacobian takes the
    /// amplitude's derivatives as well as the phase's (`axle_d`). Not
    /// for a track's pitch, where step 4f is only 4e's fallback and its
    /// bursts a poor model of a track's road wheels (their amplitudes do
    /// not follow one axle's law, and they are 0.6-0.8 m apart on the
    /// light test vehicle). Measured on the tracked campaign trials: (1)
    /// took the Leopard's V within 2% 75 → 74 and its classifications
    /// 99 → 97 (trial 7, 13.9 m/s at 18.2 m: V −0.44% → −22%); (2) cut
    /// the light vehicle's trial 6 (14.7 m/s at 9.7 m) to one axle at V
    /// −75% (−2.2% without); (3) took the Leopard's trial 81 (12.1 m/s at
    /// 15.8 m) from V +0.9% to −8.7%.
    pub tyres: bool,
}

/// The model's amplitude law in the Jacobian or not ([`Reach::tyres`]).
#[derive(Debug, Clone, Copy)]
struct Law {
    /// The ground's loss factor γ.
    gamma: f64,
    /// The Jacobian takes the amplitude's derivatives.
    amplitude: bool,
}

/// The fit from `start` (the track's curve: its f₀ and slope are used, its
/// V and d only as the valley's direction), as far as `reach`. None when
/// no band is kept or no covariance.
pub fn fit(
    r: &Record,
    start: &Curve,
    reach: Reach,
    c: f64,
    gamma: f64,
    spans: &[(usize, f64, f64)],
) -> Option<WheeledFit> {
    let law = Law {
        gamma,
        amplitude: reach.tyres,
    };
    let v_high = super::MAX_MACH * c;
    // The bands must hold the sweep of the fastest rung.
    let wide = Curve {
        speed_m_s: start.speed_m_s.max(v_high),
        ..*start
    };
    let bands = basebands(r, &wide, c, spans);
    if bands.is_empty() {
        return None;
    }
    let total: f64 = bands
        .iter()
        .map(|b| {
            b.y[b.lo..b.hi]
                .iter()
                .step_by(STRIDE)
                .map(|y| y.norm_sqr())
                .sum::<f64>()
        })
        .sum();
    let noise = noise_energy(&bands);
    let mut rungs = Vec::new();
    let mut v = V_LOW;
    while v <= v_high {
        rungs.push(v);
        v *= LADDER_RATIO;
    }
    let nb = bands.len();
    let slope = start.f0_hz * start.speed_m_s.powi(2) / (c * start.offset_m);
    let arrival = start.arrival_s(c);
    let n_all: usize = bands.iter().map(|b| b.hi - b.lo).sum();
    let offsets = if reach.off_valley {
        &OFF_VALLEY[..]
    } else {
        &OFF_VALLEY[..1]
    };
    let tried: Vec<(Vec<f64>, f64, usize)> = rungs
        .par_iter()
        .filter_map(|&v| {
            // About the valley: the closest approach's arrival τ₀ + d/c_R
            // held (what the track fixes), d at the track's slope (and
            // either side of it, `offsets`); the greedy layout of least
            // BIC (N with it, every sample: n = 2 samples/q) descended.
            let (cv, delays, _) = offsets
                .iter()
                .filter_map(|k| {
                    let d = k * start.f0_hz * v * v / (c * slope);
                    let cv = Curve {
                        tau0_s: arrival - d / c,
                        speed_m_s: v,
                        offset_m: d,
                        ..*start
                    };
                    let layouts = greedy(&bands, &cv, c, gamma);
                    if debug() {
                        for (d, s) in &layouts {
                            eprintln!(
                                "greedy V {v:.2} d {:.2}: S {:.4} delays {d:?}",
                                cv.offset_m,
                                s / total
                            );
                        }
                    }
                    layouts
                        .into_iter()
                        .map(|(d, s)| {
                            let b = bic_n(s, n_all, params(d.len(), nb));
                            (d, b)
                        })
                        .min_by(|a, b| a.1.total_cmp(&b.1))
                        .map(|(d, b)| (cv, d, b))
                })
                .min_by(|a, b| a.2.total_cmp(&b.2))?;
            let p = rereferenced(&cv, &delays);
            let (p, e) = descend_equilibrated(p, c, RUNG_STEPS, |q| {
                evaluate(&bands, q, c, law, RUNG_STRIDE)
            });
            let best = Some((
                p,
                bic_n(
                    e.residual,
                    e.samples * RUNG_STRIDE,
                    params(delays.len(), nb),
                ),
                e.samples,
            ));
            if debug() {
                if let Some(b) = &best {
                    eprintln!(
                        "rung V {v:.2}: -> V {:.3} d {:.2} f0 {:.3} N {} BIC {:.1} S {:.4}",
                        b.0[2],
                        b.0[3],
                        b.0[1],
                        b.0.len() - 3,
                        b.1,
                        residual_only(&bands, &b.0, c, law) / total
                    );
                }
            }
            best
        })
        .collect();
    // The best rungs descended to convergence; every converged minimum
    // is kept for the σ (`mixture_sigma`).
    let refine_best = |tried: &[(Vec<f64>, f64, usize)]| -> Vec<(Vec<f64>, Eval)> {
        let mut order: Vec<usize> = (0..tried.len()).collect();
        order.sort_by(|&a, &b| tried[a].1.total_cmp(&tried[b].1));
        // Distinct rungs: each more than DISTINCT_V in ln V (after its
        // steps) from every better one.
        let mut kept: Vec<usize> = Vec::new();
        for &i in &order {
            if kept
                .iter()
                .all(|&k| (tried[k].0[2] / tried[i].0[2]).ln().abs() > DISTINCT_V)
            {
                kept.push(i);
            }
        }
        kept.iter()
            .take(BEST_RUNGS)
            .collect::<Vec<_>>()
            .par_iter()
            .map(|&&i| {
                descend_equilibrated(tried[i].0.clone(), c, FINAL_STEPS, |q| {
                    evaluate(&bands, q, c, law, STRIDE)
                })
            })
            .collect()
    };
    let bic_of = |p: &[f64], e: &Eval| bic(e.residual, e.samples, params(p.len() - 3, nb));
    let best_of = |m: &[(Vec<f64>, Eval)]| {
        m.iter()
            .min_by(|a, b| bic_of(&a.0, &a.1).total_cmp(&bic_of(&b.0, &b.1)))
            .map(|x| x.0.clone())
    };
    // The relay from a minimum: its delays (s: what the bursts fix) and
    // its closest approach's arrival held, V laid on the ladder again
    // along its own valley of equal slope, the best rungs converged.
    let relay = |p: &[f64]| -> Vec<(Vec<f64>, Eval)> {
        let (a, f0, sl) = (p[0] + p[3] / c, p[1], p[1] * p[2] * p[2] / (c * p[3]));
        let rung: Vec<(Vec<f64>, f64, usize)> = rungs
            .par_iter()
            .map(|&v| {
                let d = f0 * v * v / (c * sl);
                let mut q = vec![a - d / c, f0, v, d];
                q.extend(&p[4..]);
                let (q, e) = descend_equilibrated(q, c, RUNG_STEPS, |x| {
                    evaluate(&bands, x, c, law, RUNG_STRIDE)
                });
                let b = bic_n(e.residual, e.samples * RUNG_STRIDE, params(q.len() - 3, nb));
                if debug() {
                    eprintln!("relay V {v:.2}: -> V {:.3} d {:.2} BIC {b:.1}", q[2], q[3]);
                }
                (q, b, e.samples)
            })
            .collect();
        refine_best(&rung)
    };
    // Relayed from every converged minimum of the ladder, then from the
    // best again while the least BIC falls by 1 or more.
    let mut minima = refine_best(&tried);
    let seeds: Vec<Vec<f64>> = minima.iter().map(|m| m.0.clone()).collect();
    for q in &seeds {
        minima.extend(relay(q));
    }
    let mut p = best_of(&minima)?;
    for _ in 0..RELAYS {
        minima.extend(relay(&p));
        let next = best_of(&minima)?;
        let bic_at = |p: &[f64]| minima.iter().find(|m| m.0 == p).map(|m| bic_of(&m.0, &m.1));
        let gain = bic_at(&p).zip(bic_at(&next)).map_or(0.0, |(a, b)| a - b);
        p = next;
        if gain < 1.0 {
            break;
        }
    }
    // θ without its axle j (the first's removal makes the next the
    // reference), the rest descended to convergence.
    let without = |p: &[f64], j: usize| {
        let mut delays: Vec<f64> = std::iter::once(0.0).chain(p[4..].iter().copied()).collect();
        delays.remove(j);
        let q = rereferenced(&to_curve(p), &delays);
        descend_equilibrated(q, c, FINAL_STEPS, |x| evaluate(&bands, x, c, law, STRIDE))
    };
    // N again: the ladder's N is the greedy search's, fixed in the
    // descents; each axle of the best minimum is dropped in turn (the
    // first's removal makes the next the reference) and the rest
    // descended to convergence, the least BIC kept, while it falls.
    while p.len() > 4 {
        let dropped: Vec<(Vec<f64>, Eval)> = (0..p.len() - 3)
            .into_par_iter()
            .map(|j| without(&p, j))
            .collect();
        minima.extend(dropped);
        let next = best_of(&minima)?;
        if next.len() == p.len() {
            break;
        }
        p = next;
    }
    // Axles closer than MIN_GAP_M (the descents do not hold the greedy
    // placement's gap: two bursts 0.2-0.4 m apart model one burst's
    // shape, not two axles): each of the closest pair dropped in turn and
    // the rest descended, the one of least BIC kept, while any are.
    while reach.tyres && !apart(&p) {
        let (i, j, _) = closest_pair(&p)?;
        let dropped: Vec<(Vec<f64>, Eval)> =
            [i, j].into_par_iter().map(|j| without(&p, j)).collect();
        p = best_of(&dropped)?;
        minima.extend(dropped);
    }
    let (found, at_found) = minima.iter().find(|m| m.0 == p)?;
    // The final descent on the widened windows (step 4e's,
    // `axlefit::widened`): the search, on the tracked spans, has placed
    // the bursts; the samples beside them, whose frames were below the
    // track's threshold, then sharpen V and d. (The search itself on the
    // widened windows loses close passes: their noise-only samples hide
    // the true basin from the ladder: Fuchs campaign trial 53.)
    let wide_bands = if reach.tyres {
        basebands(r, &wide, c, &super::axlefit::widened(r, spans))
    } else {
        Vec::new()
    };
    let same = reach.tyres
        && wide_bands.len() == nb
        && wide_bands
            .iter()
            .zip(&bands)
            .all(|(w, b)| w.order == b.order);
    let (p, last, fitted) = if same {
        let (q, e) = descend_equilibrated(found.clone(), c, FINAL_STEPS, |q| {
            evaluate(&wide_bands, q, c, law, STRIDE)
        });
        (q, e, &wide_bands[..])
    } else {
        (found.clone(), (*at_found).clone(), &bands[..])
    };
    let nm =
        |p: &[f64], e: &Eval, bands: &[Baseband], b: f64| -> Option<([f64; 4], [f64; 4], f64)> {
            let mut theta = [p[0], p[1], p[2], p[3]];
            // τ₀ of the front axle, as reported.
            theta[0] += p[4..].iter().fold(0.0f64, |m, x| m.min(*x));
            let sigma = covariance_sigma(bands, e, STRIDE, p.len() - 3, |b| {
                evaluate(b, p, c, law, STRIDE)
            })?;
            Some((theta, sigma, b))
        };
    // The reported minimum's σ from the widened windows; the weights of
    // the mixture from the BICs on the tracked spans, where every minimum
    // was found (its own the one it was descended from).
    let own = nm(&p, &last, fitted, bic_of(found, at_found))?;
    let others: Vec<_> = minima
        .iter()
        .filter(|m| !reach.tyres || apart(&m.0) || !apart(found))
        .filter_map(|m| nm(&m.0, &m.1, &bands, bic_of(&m.0, &m.1)))
        .collect();
    let sigma = mixture_sigma(&own, &others);
    // The share left unexplained on the tracked spans (where the noise
    // estimate's samples are outside), of the reported minimum. (The
    // widened descent, local and started from a minimum apart, is not
    // checked for MIN_GAP_M again; in the Fuchs's and truck's 100
    // campaign fits none ended closer.)
    let residual = residual_only(&bands, &p, c, law);
    if debug() {
        eprintln!(
            "final: V {:.4} d {:.3} f0 {:.4} tau0 {:.4} delays {:?} S {:.5} BIC {:.1} sigma {:?} (its own minimum's {:?})",
            p[2],
            p[3],
            p[1],
            p[0],
            &p[4..],
            residual / total,
            own.2,
            sigma,
            own.1
        );
        for m in &others {
            eprintln!(
                "  minimum: V {:.4} d {:.3} dBIC {:.1}",
                m.0[2],
                m.0[3],
                m.2 - own.2
            );
        }
    }
    let mut d: Vec<f64> = std::iter::once(0.0).chain(p[4..].iter().copied()).collect();
    d.sort_by(f64::total_cmp);
    let front = d[0];
    let mut curve = to_curve(&p);
    curve.tau0_s += front;
    Some(WheeledFit {
        curve,
        sigma,
        delays_s: d.iter().map(|x| x - front).collect(),
        residual: residual / total,
        unexplained: noise
            .filter(|n| *n < total)
            .map(|n| ((residual - n) / (total - n)).max(0.0)),
        orders: bands.iter().map(|b| b.order).collect(),
    })
}

/// Samples outside the fitted ones that a band's noise estimate needs.
pub const NOISE_SAMPLES: usize = 64;

/// The noise's energy in the bands' fitted samples (every STRIDE-th of
/// [lo, hi)), from the mean |y|² of their samples outside them (where the
/// track did not find the line: noise, and what is left of the line far
/// from the closest approach, so an upper bound). None when a band has
/// fewer than [`NOISE_SAMPLES`] outside.
fn noise_energy(bands: &[Baseband]) -> Option<f64> {
    bands
        .iter()
        .map(|b| {
            let outside: Vec<f64> = b.y[..b.lo]
                .iter()
                .chain(&b.y[b.hi..])
                .step_by(STRIDE)
                .map(|y| y.norm_sqr())
                .collect();
            (outside.len() >= NOISE_SAMPLES).then(|| {
                let mean = outside.iter().sum::<f64>() / outside.len() as f64;
                mean * (b.lo..b.hi).step_by(STRIDE).len() as f64
            })
        })
        .sum()
}

/// σ of the reported minimum θ̂ when the ladder found others: each
/// distinct minimum i (θ_i, its curvature σ_i, BIC_i) weighted by
/// w_i ∝ exp(−(BIC_i − BIC_min)/2), the BIC's approximation of its
/// posterior probability (Schwarz 1978; Raftery, Sociological
/// Methodology 25 (1995) 111, Eq. 14), and
/// σ̂² = Σ_i w_i (σ_i² + (θ_i − θ̂)²), the mixture's mean square error
/// about θ̂: its variance as in Bayesian model averaging (Hoeting,
/// Madigan, Raftery & Volinsky, Statist. Sci. 14 (1999) 382, Eq. 2-3)
/// plus the squared distance of θ̂ from the mixture's mean (θ̂ is the
/// most probable minimum, not the mean: the minima are far apart and the
/// mean between them is no solution). A minimum is the same as one
/// already counted (θ̂ first, then by BIC) when its V is within the
/// larger of their σ_V: the same basin reached from two rungs.
pub fn mixture_sigma(
    own: &([f64; 4], [f64; 4], f64),
    others: &[([f64; 4], [f64; 4], f64)],
) -> [f64; 4] {
    let mut sorted: Vec<&([f64; 4], [f64; 4], f64)> = others.iter().collect();
    sorted.sort_by(|a, b| a.2.total_cmp(&b.2));
    let mut kept = vec![own];
    for m in sorted {
        if kept
            .iter()
            .all(|k| (k.0[2] - m.0[2]).abs() > k.1[2].max(m.1[2]))
        {
            kept.push(m);
        }
    }
    let low = kept.iter().map(|m| m.2).fold(f64::INFINITY, f64::min);
    let w: Vec<f64> = kept.iter().map(|m| (-(m.2 - low) / 2.0).exp()).collect();
    let total: f64 = w.iter().sum();
    let mut sigma = [0.0; 4];
    for (k, s) in sigma.iter_mut().enumerate() {
        let ms: f64 = kept
            .iter()
            .zip(&w)
            .map(|(m, w)| w * (m.1[k].powi(2) + (m.0[k] - own.0[k]).powi(2)))
            .sum();
        *s = (ms / total).sqrt();
    }
    sigma
}

#[cfg(test)]
mod tests {
    use super::*;
    use crate::signal::Unit;

    /// The mixture's σ in closed form: two minima 2 ln 3 apart in BIC
    /// have weights 3/4 and 1/4; θ̂ = 10 (the better, σ 1) and 12 (σ 1)
    /// give σ̂² = (3/4)·1 + (1/4)(1 + 2²) = 2. A minimum 1000 higher in
    /// BIC adds e^{−500}: σ̂ is the curvature's. A second copy of θ̂'s
    /// basin (V within σ_V) is not counted twice: with it σ̂² is still 2.
    #[test]
    fn mixture_sigma_closed_form() {
        let at = |v: f64, b: f64| ([v, v, v, v], [1.0; 4], b);
        let two = mixture_sigma(&at(10.0, 0.0), &[at(12.0, 2.0 * 3f64.ln())]);
        for s in two {
            assert!((s - 2f64.sqrt()).abs() < 1e-12, "{two:?}");
        }
        let far = mixture_sigma(&at(10.0, 0.0), &[at(12.0, 1000.0)]);
        assert_eq!(far, [1.0; 4]);
        let copy = mixture_sigma(
            &at(10.0, 0.0),
            &[at(10.0, 0.0), at(10.5, 0.1), at(12.0, 2.0 * 3f64.ln())],
        );
        for s in copy {
            assert!((s - 2f64.sqrt()).abs() < 1e-12, "{copy:?}");
        }
    }

    /// [`axle_d`]'s derivatives against central differences of ln of
    /// [`axle`] (the model's value, an independent path): amplitude
    /// (real part) and unwrapped phase (imaginary) in τ₀, f₀, V, d and the
    /// delay, on a far fast pass on sand (the Fuchs's tread line, 14 m/s
    /// at 45 m, κd ≈ 59, where the amplitude's derivative in V is as large
    /// as the phase's) and a near slow one, at samples across the burst.
    /// Within 1e-5 of each derivative's scale.
    #[test]
    fn axle_derivatives_match_differences_of_the_model() {
        let c = 137.0;
        let gamma = 0.05;
        let bb = Baseband {
            order: 1,
            fc_hz: 560.0,
            start_s: 0.0,
            dt_s: 1e-3,
            y: Vec::new(),
            lo: 0,
            hi: 0,
            bins: 1,
        };
        for (v, d, f0) in [(14.2, 45.2, 569.0), (3.5, 9.0, 140.0)] {
            let p = [10.0, f0, v, d, 0.3];
            let a0 = ln_a0(&bb, &to_curve(&p), c, gamma);
            for dt in [-0.8, -0.3, 0.0, 0.2, 0.7] {
                let t = 10.0 + d / c + dt;
                let ln_at = |q: &[f64; 5]| {
                    let z = axle(&bb, &to_curve(q), c, gamma, t, q[4], a0);
                    Complex64::new(z.norm().ln(), z.arg())
                };
                let Some((_, dlog)) = axle_d(&bb, &to_curve(&p), c, gamma, t, p[4], a0) else {
                    panic!("negligible at {dt}");
                };
                for k in 0..5 {
                    let h = 1e-6 * p[k].abs().max(1.0);
                    let (mut up, mut down) = (p, p);
                    up[k] += h;
                    down[k] -= h;
                    let (a, b) = (ln_at(&up), ln_at(&down));
                    // The phase's difference unwrapped.
                    let dphi =
                        (a.im - b.im + std::f64::consts::PI).rem_euclid(TAU) - std::f64::consts::PI;
                    let fd = Complex64::new((a.re - b.re) / (2.0 * h), dphi / (2.0 * h));
                    let scale = dlog[k].norm().max(1.0);
                    assert!(
                        (fd - dlog[k]).norm() < 1e-5 * scale,
                        "V {v} d {d} t {dt} θ_{k}: {:?} against differences {fd:?}",
                        dlog[k]
                    );
                }
            }
        }
    }

    /// A record made from the module's formula itself: axles at `delays`,
    /// each with its own complex amplitude of harmonic 1 (`gains`), the
    /// loss law of γ, at `fs`, a drive of ±60 m.
    fn bursts(
        curve: &Curve,
        c: f64,
        gamma: f64,
        delays: &[f64],
        gains: &[Complex64],
        fs: f64,
    ) -> Record {
        let n = (2.0 * 60.0 / curve.speed_m_s * fs) as usize;
        let first = |t: f64, g: Complex64| -> f64 {
            let tau = curve.emission_time(t, c);
            let x = curve.speed_m_s * (tau - curve.tau0_s);
            let rho = x.hypot(curve.offset_m);
            let beta = 1.0 + curve.speed_m_s * x / (c * rho);
            let w = TAU * curve.f0_hz;
            let amp = rho.powf(-0.5) * beta.powf(-2.5) * (-gamma * w * rho / (beta * c)).exp();
            (g * Complex64::from_polar(amp, w * (tau - curve.tau0_s))).re
        };
        Record {
            unit: Unit::VelocityMS,
            start_s: 0.0,
            sample_rate_hz: fs,
            samples: (0..n)
                .map(|j| {
                    let t = j as f64 / fs;
                    delays
                        .iter()
                        .zip(gains)
                        .map(|(d, g)| first(t - d, *g))
                        .sum()
                })
                .collect(),
        }
    }

    /// `clean` with white Gaussian noise of standard deviation `sd`
    /// (ChaCha8, `seed`).
    fn with_noise(clean: &Record, sd: f64, seed: u64) -> Record {
        use rand::SeedableRng;
        use rand_distr::{Distribution, Normal};
        let mut r = clean.clone();
        let mut rng = rand_chacha::ChaCha8Rng::seed_from_u64(seed);
        let noise = Normal::new(0.0, sd).unwrap();
        r.samples
            .iter_mut()
            .for_each(|x| *x += noise.sample(&mut rng));
        r
    }

    /// A tyre tread's reach whose track fits well (the caller's policy).
    const TREAD: Reach = Reach {
        off_valley: false,
        tyres: true,
    };

    /// The truck-like case of the closed form below: c_R, γ, the curve,
    /// the three axles' delays (0, 3.3 and 4.75 m at 9 m/s) and each
    /// axle's own amplitude and phase.
    fn truck_like() -> (f64, f64, Curve, [f64; 3], [Complex64; 3]) {
        let truth = Curve {
            tau0_s: 60.0 / 9.0,
            f0_hz: 200.0,
            speed_m_s: 9.0,
            offset_m: 12.0,
        };
        let gains = [
            Complex64::new(1.0, 0.0),
            Complex64::from_polar(0.6, 2.0),
            Complex64::from_polar(0.8, -1.0),
        ];
        (137.0, 0.05, truth, [0.0, 3.3 / 9.0, 4.75 / 9.0], gains)
    }

    /// Closed form: a truck-like record of the model itself (three axles
    /// 0, 3.3 and 4.75 m behind the first at 9 m/s, 12 m off, a 200 Hz
    /// tread line, each axle's burst with its own amplitude and phase,
    /// sand's loss γ = 0.05 so that each burst is a few metres long).
    /// Started from V +35% with d along the valley of equal slope (d ∝ V²:
    /// the track's fit's kind of error), the fit finds three axles at the
    /// true delays within 1e-6 s, V and d within 1e-6 and f₀ within 1e-8
    /// (S/‖y‖² below 1e-8: the model is exact, what is left is the band
    /// extraction's leakage).
    #[test]
    fn three_bursts_with_their_own_gains_closed_form() {
        let (c, gamma, truth, delays, gains) = truck_like();
        let r = bursts(&truth, c, gamma, &delays, &gains, 1000.0);
        let k = 1.35;
        let start = Curve {
            speed_m_s: truth.speed_m_s * k,
            offset_m: truth.offset_m * k * k,
            ..truth
        };
        let a = truth.arrival_s(c);
        let spans = [(1, a - 1.5, a + 2.0)];
        let q = fit(&r, &start, TREAD, c, gamma, &spans).expect("a fit");
        let rel = |a: f64, b: f64| (a / b - 1.0).abs();
        assert_eq!(q.delays_s.len(), 3, "{q:?}");
        for (d, t) in q.delays_s.iter().zip(delays) {
            assert!((d - t).abs() < 1e-6, "{q:?}");
        }
        assert!(rel(q.curve.speed_m_s, truth.speed_m_s) < 1e-6, "{q:?}");
        assert!(rel(q.curve.offset_m, truth.offset_m) < 1e-6, "{q:?}");
        assert!(rel(q.curve.f0_hz, truth.f0_hz) < 1e-8, "{q:?}");
        assert!(q.residual < 1e-8, "{q:?}");
    }
    /// The reported σ is the spread over noise seeds: the closed form's
    /// three bursts (truck-like, 9 m/s at 12 m) with white noise of 0.3
    /// of the record's rms, 24 seeds, each fit started at the truth. The
    /// sample spread of V and d over the median σ is within 0.75-1.3
    /// (24 seeds: the spread's own σ is 15%).
    #[test]
    fn reported_sigma_is_the_spread_over_noise_seeds() {
        let (c, gamma, truth, delays, gains) = truck_like();
        let clean = bursts(&truth, c, gamma, &delays, &gains, 1000.0);
        let rms = clean.mean_square().sqrt();
        let a = truth.arrival_s(c);
        let spans = [(1, a - 1.5, a + 2.0)];
        let fits: Vec<WheeledFit> = (0..24u64)
            .into_par_iter()
            .map(|seed| {
                let r = with_noise(&clean, 0.3 * rms, seed);
                fit(&r, &truth, TREAD, c, gamma, &spans).expect("a fit")
            })
            .collect();
        let ratio = |k: usize| {
            let x: Vec<f64> = fits
                .iter()
                .map(|f| [0.0, f.curve.f0_hz, f.curve.speed_m_s, f.curve.offset_m][k])
                .collect();
            let m = x.iter().sum::<f64>() / x.len() as f64;
            let spread =
                (x.iter().map(|y| (y - m).powi(2)).sum::<f64>() / (x.len() - 1) as f64).sqrt();
            let mut s: Vec<f64> = fits.iter().map(|f| f.sigma[k]).collect();
            s.sort_by(f64::total_cmp);
            spread / (0.5 * (s[11] + s[12]))
        };
        let (rv, rd) = (ratio(2), ratio(3));
        eprintln!("spread/sigma: f0 {:.3} V {rv:.3} d {rd:.3}", ratio(1));
        assert!((0.75..1.3).contains(&rv), "V: {rv}");
        assert!((0.75..1.3).contains(&rd), "d: {rd}");
    }

    /// The fit is the least-squares minimum of S, not only a stationary
    /// point of its phase's part: a Fuchs-like far fast pass made from the
    /// formula (axles 0, 1.75 and 3.8 m behind the first at 14.2 m/s, 45 m
    /// off, a 569 Hz tread line on sand: κd ≈ 59, where the loss's
    /// e-folds carry as much of V as the chirp's phase) with white noise
    /// of 0.3 of the record's rms, three seeds, started at the truth. At
    /// the reported θ the Newton step of S, −(2N)⁻¹∇S with ∇S by central
    /// differences of S itself (an independent path: `residual_only`, no
    /// Jacobian) and N the Gauss-Newton matrix, is below 5% of σ in V and
    /// d (measured: 3e-5 σ). With the amplitude's derivatives left out of
    /// the Jacobian, as before 2026-12-24, the descent stopped where the
    /// phase's part of ∇S vanishes: on seed 0, 0.70 σ_V from S's minimum
    /// (V 13.89 m/s against the minimum's 14.07).
    #[test]
    fn far_fast_fit_is_the_minimum_of_its_residual() {
        let (c, gamma) = (137.0, 0.05);
        let truth = Curve {
            tau0_s: 60.0 / 14.2,
            f0_hz: 569.0,
            speed_m_s: 14.2,
            offset_m: 45.0,
        };
        let delays = [0.0, 1.75 / 14.2, 3.8 / 14.2];
        let gains = [
            Complex64::new(1.0, 0.0),
            Complex64::from_polar(0.7, 1.0),
            Complex64::from_polar(0.9, -2.0),
        ];
        let clean = bursts(&truth, c, gamma, &delays, &gains, 2000.0);
        let rms = clean.mean_square().sqrt();
        let a = truth.arrival_s(c);
        let spans = [(1, a - 0.8, a + 1.2)];
        for seed in 0..3u64 {
            let r = with_noise(&clean, 0.3 * rms, seed);
            let q = fit(&r, &truth, TREAD, c, gamma, &spans).expect("a fit");
            assert_eq!(q.delays_s.len(), 3, "{q:?}");
            // The final descent's bands, as `fit` makes them.
            let wide = Curve {
                speed_m_s: truth.speed_m_s.max(super::super::MAX_MACH * c),
                ..truth
            };
            let bands = basebands(&r, &wide, c, &super::super::axlefit::widened(&r, &spans));
            let p: Vec<f64> = [
                q.curve.tau0_s,
                q.curve.f0_hz,
                q.curve.speed_m_s,
                q.curve.offset_m,
            ]
            .into_iter()
            .chain(q.delays_s[1..].iter().copied())
            .collect();
            let n = p.len();
            let law = Law {
                gamma,
                amplitude: true,
            };
            let normal = evaluate(&bands, &p, c, law, STRIDE).normal;
            let scale: Vec<f64> = (0..n).map(|k| normal[k][k].sqrt().recip()).collect();
            // Steps of 1e-4 σ (the delays': of σ_τ₀).
            let grad: Vec<f64> = (0..n)
                .map(|k| {
                    let h = 1e-4 * q.sigma[if k < 4 { k } else { 0 }];
                    let (mut up, mut down) = (p.clone(), p.clone());
                    up[k] += h;
                    down[k] -= h;
                    (residual_only(&bands, &up, c, law) - residual_only(&bands, &down, c, law))
                        / (2.0 * h)
                })
                .collect();
            // The Newton step −(2N)⁻¹∇S, in the equilibrated variables.
            let a: Vec<Vec<Complex64>> = (0..n)
                .map(|i| {
                    (0..n)
                        .map(|j| Complex64::new(2.0 * normal[i][j] * scale[i] * scale[j], 0.0))
                        .collect()
                })
                .collect();
            let b: Vec<Complex64> = (0..n)
                .map(|i| Complex64::new(-grad[i] * scale[i], 0.0))
                .collect();
            let step: Vec<f64> = solve_complex(a, b)
                .expect("a step")
                .iter()
                .zip(&scale)
                .map(|(x, s)| x.re * s)
                .collect();
            for (k, name) in [(2, "V"), (3, "d")] {
                let ratio = step[k].abs() / q.sigma[k];
                assert!(
                    ratio < 0.05,
                    "seed {seed}: the Newton step of S in {name} is {ratio:.3} σ ({q:?})"
                );
            }
        }
    }
}
