//! The axle layout as unknowns of the record-level fit (issue 15, step 4e
//! of docs/identify.md).
//!
//! # Model
//!
//! Every axle is the first one delayed by D_n = E_1n/V (`signal::pass_by`
//! adds exactly those copies), so harmonic m of the record is, at baseband,
//!
//! ```text
//! w_m(t) = Σ_{n=1..N} ũ_m(t − D_n) e^{−2πi f_c D_n},   y_m ≈ g_m w_m
//! ```
//!
//! ũ_m the first axle's analytic signal of [`super::coherent`] (the
//! emission-time geometry, Eq 11's amplitude and the ground's loss)
//! demodulated at the band's f_c, with ONE complex gain g_m per harmonic.
//! The unknowns are θ = (τ₀, f₀, V, d, D_2 … D_N) (D_1 = 0 the reference
//! axle; the delays are re-referenced to the first axle at the end).
//!
//! # Estimator
//!
//! Variable projection (Golub & Pereyra 1973): g_m = ⟨w, y⟩/⟨w, w⟩ in
//! closed form, S(θ) = Σ_m ‖y_m‖² − |⟨w, y⟩|²/⟨w, w⟩ minimised by
//! Levenberg-Marquardt with Kaufman's Jacobian (the phase derivatives in
//! closed form, ∂/∂D_n of axle n's phase = −ω_m/β_n). The layout is
//! started by a greedy search on S over the delays, with (τ₀, f₀, V, d)
//! held at the start: the cross-correlation c(D) = Σ_j ũ*(t_j − D) y_j and
//! the Gram term G(D_b, x) = Σ_j ũ*(t_j − D_b − x) ũ(t_j − D_b) of each
//! band over its fitted window are tabulated at half the baseband's step
//! (cubic interpolation between; G by sliding sums, bicubic), so that S of
//! any layout is Σ_m ‖y‖² − |Σ_n e^{2πi f_c D_n} c(D_n)|² /
//! (Σ_a E(D_a) + 2 Re Σ_{a<b} e^{2πi f_c (D_a − D_b)} G(D_b, D_a − D_b)),
//! the exact S but for the interpolation. (G was first taken as a function
//! of the difference alone, R(D_a − D_b), neglecting where the window cuts
//! each copy: on short windows that made the Gram matrix indefinite, S
//! negative, and BIC chose N = 8 on it.) Axles are added one at a time at the
//! delay of least S within ±[`SPAN_M`]/V of the start's τ₀ (the first
//! one too: the segment-gain fit's τ₀ is the vehicle's middle, not an
//! axle), each addition followed by one rescan of every axle's delay with
//! the others held, for N = 1 … [`MAX_AXLES`]; the N of least BIC
//! (n ln(S/n) + k ln n, n the independent real samples, k the parameters:
//! four, N − 1 delays, two per gain) is refined by Levenberg-Marquardt on
//! the exact S (every second baseband sample), then the delays are
//! rescanned about the refined curve and refined again while S falls
//! (twice at most). The start of least BIC is kept. Evenly spaced layouts
//! (N = 2 … 8 axles between the fitted front and rear axles, each also
//! moved by ±1/f₀) are scored by the search's S about the kept curve, the
//! one of least BIC refined, and kept when its BIC after refinement is
//! lower by [`EVEN_MARGIN`] (tracked vehicles' road wheels are often evenly spaced, and the
//! greedy search places single axles at aliases). On it single axles
//! are hopped by ±1/f₀ (the alias that keeps every harmonic's phase at
//! f₀), each hop followed by a few steps, while that lowers S ([`HOPS`]
//! times at most). Last, the even model: the three even layouts of least
//! search S refined with one spacing g as the layout's only unknown
//! (θ = τ₀, f₀, V, d, g; the normal matrix through the chain rule
//! ∂D_n/∂g = n − 1), kept when its BIC (k = 5 + two per gain) is below the
//! free layout's. When the free layout is kept, the whole search (greedy,
//! refinement, even starts, hops; the first axle pinned or not as in the
//! winning start) is run again from the two rungs of a
//! ladder about its curve, V × (1 ∓ [`LADDER_STEP`]) with d scaled by the
//! square of the same factor (the valley of equal slope f₀V²/(c_R d)),
//! and the result of least BIC kept: from a curve 2% off in V the search
//! places axles at whole periods of f₀ (the heavy tracked vehicle's
//! fastest passes). Each harmonic's window is its tracked span widened by
//! [`WINDOW_EXTENSION`] times its length each side (at most
//! [`WINDOW_EXTENSION_MAX_S`]). The σ are the least-squares estimator's
//! covariance N⁻¹ M N⁻¹ (N = Re JᴴJ, M = Σ_b (q_b σ_b²/2) N_b: each band's
//! noise variance σ_b² from its residual and its samples' correlation q_b,
//! `coherent::covariance_sigma`). With the environment variable
//! `AXLEFIT_DEBUG` set, each stage's layout, S and time go to stderr
//! (development only).

use std::f64::consts::TAU;

use num_complex::Complex64;
use rayon::prelude::*;

use super::coherent::{basebands, covariance_sigma, Baseband, OVERSAMPLE};
use super::doppler::{descend_equilibrated, Curve, Eval, NEGLIGIBLE};
use crate::signal::Record;

/// Most axles tried.
pub const MAX_AXLES: usize = 8;

/// The delays are searched within ±SPAN_M/V of the reference axle, m.
pub const SPAN_M: f64 = 6.0;

/// Two axles are at least this far apart, m (road wheels and axles are
/// 0.5 m apart or more).
pub const MIN_GAP_M: f64 = 0.35;

/// The exact fit takes every STRIDE-th baseband sample: the bands are
/// sampled [`OVERSAMPLE`] times faster than their width, so every second
/// sample still holds the band without aliasing (half the cost).
const STRIDE: usize = 2;

/// The delays' scan step, periods of the highest harmonic (refined
/// eightfold about the best).
const SCAN_STEP: f64 = 0.1;

/// The Gram table's largest size, entries (16 MB a band): kc ≤ 353
/// table steps each side. Larger spans (a start's V far too small, or a
/// wide band) take the shift-invariant form, one row (a campaign record
/// asked for 24 GB without this bound).
const GRAM_ENTRIES: usize = 1 << 20;

/// The BIC by which the even start must beat the kept fit: 2, "positive"
/// evidence on the scale of Kass & Raftery (JASA 90, 1995, 773). On the
/// heavy test vehicle's seed 15008 (uneven wheels) an even start tied it
/// (ΔBIC below 0.1) and moved V from −1.7% to −2.5%.
pub const EVEN_MARGIN: f64 = 2.0;

/// Each harmonic's fitted window reaches this many times its tracked
/// span beyond it on either side (within the record): the coherent fit
/// takes information from samples whose frames were below the track's
/// threshold. Measured on the campaign with the even model (100 trials
/// each, V within 2%): 0 → 1 took the light tracked vehicle 74 → 83, the
/// Leopard 48 → 63, the heavy 77 → 76; the whole record (100) gave the
/// same fits on the light vehicle's first 24 and cost 5-10% more time.
pub const WINDOW_EXTENSION: f64 = 1.0;

/// The extension is at most this long, s: the slow passes' tracks are
/// long already, and the benchmark's 60 s Leopard record spent a third of
/// its time in the widened windows. Measured (100 trials, V within 2%):
/// at 6 s the light vehicle and the Leopard as without the bound (84,
/// 66); at 3 s, 80 and 61. Benchmark mean 775-861 ms against 934 ms
/// without it (load 1.7-2).
pub const WINDOW_EXTENSION_MAX_S: f64 = 6.0;

/// Levenberg-Marquardt steps at most.
const STEPS: usize = 20;

/// The fitted layout and curve.
#[derive(Debug, Clone, PartialEq)]
pub struct LayoutFit {
    /// The curve; τ₀ is the first axle's closest approach.
    pub curve: Curve,
    /// σ of (τ₀, f₀, V, d) from the curvature.
    pub sigma: [f64; 4],
    /// Delays of every axle behind the first, s (sorted, the first 0).
    pub delays_s: Vec<f64>,
    /// The residual S over Σ‖y‖².
    pub residual: f64,
    /// The BIC of the fit.
    pub bic: f64,
    /// The spacing when the even model (one spacing for every gap) was
    /// kept, s; None for a free layout.
    pub even_spacing_s: Option<f64>,
    /// Harmonics used.
    pub orders: Vec<usize>,
}

impl LayoutFit {
    /// Axle positions behind the first, m (D_n V).
    pub fn positions_m(&self) -> Vec<f64> {
        self.delays_s
            .iter()
            .map(|d| d * self.curve.speed_m_s)
            .collect()
    }
}

/// The first axle's baseband signal of `bb` at `t` for `cv`: its value,
/// the phase's derivatives in (τ₀, f₀, V, d) and −ω/β (the derivative in
/// a delay of the axle), relative to the amplitude at the closest approach.
#[inline]
fn first_axle(
    bb: &Baseband,
    cv: &Curve,
    c: f64,
    gamma: f64,
    t_model: f64,
    t_demod: f64,
    ln_a0: f64,
) -> Option<(Complex64, [f64; 5])> {
    let (tau0, v, d) = (cv.tau0_s, cv.speed_m_s, cv.offset_m);
    let m = bb.order as f64;
    let w = TAU * m * cv.f0_hz;
    let (tau, x, rho, beta) = cv.geometry(t_model, c);
    // e^{ln A − ln A₀}, ln A = −ln ρ/2 − 5 ln β/2 − γωρ/(βc): one exp.
    let loss = -gamma * w * rho / (beta * c) - ln_a0;
    let amp = loss.exp() / (rho.sqrt() * beta * beta * beta.sqrt());
    if amp.is_nan() || amp < NEGLIGIBLE {
        return None;
    }
    let phase = w * (tau - tau0) - TAU * bb.fc_hz * (t_demod - bb.start_s);
    let k = -1.0 / (c * beta);
    let dphi = [
        w * (k * (-v * x / rho) - 1.0),
        TAU * m * (tau - tau0),
        w * k * (x * x / (v * rho)),
        w * k * (d / rho),
        -w / beta,
    ];
    Some((Complex64::from_polar(amp, phase), dphi))
}

/// [`first_axle`] with its per-curve constants computed once: the fast
/// path of [`band_sums`]' inner loop (one square root for the emission
/// time and one for the amplitude, three divisions; `first_axle`, its
/// oracle in the tests, takes four and nine). From the closed-form
/// emission delay s = τ − τ₀ (`signal::pass_by::emission_delay`) with
/// R = (c²V²t² + (c² − V²)d²)^{1/2}, the distance is ρ = c(t − s) =
/// c(R − V²t)/(c² − V²) (no cancellation for V < c), and
/// ρ^{−1/2}β^{−5/2} = β^{−2}(ρβ)^{−1/2}.
struct AxleModel {
    tau0: f64,
    v: f64,
    d: f64,
    inv_c: f64,
    inv_v: f64,
    c2: f64,
    c2v2: f64,
    d2: f64,
    gap: f64,
    c_over_gap: f64,
    inv_gap: f64,
    w: f64,
    gamma_w: f64,
    m_tau: f64,
    fc_tau: f64,
    start: f64,
    ln_a0: f64,
}

impl AxleModel {
    fn new(bb: &Baseband, cv: &Curve, c: f64, gamma: f64) -> AxleModel {
        let (v, d) = (cv.speed_m_s, cv.offset_m);
        let m = bb.order as f64;
        let w = TAU * m * cv.f0_hz;
        let gap = c * c - v * v;
        AxleModel {
            tau0: cv.tau0_s,
            v,
            d,
            inv_c: 1.0 / c,
            inv_v: 1.0 / v,
            c2: c * c,
            c2v2: c * c * v * v,
            d2: d * d,
            gap,
            c_over_gap: c / gap,
            inv_gap: 1.0 / gap,
            w,
            gamma_w: gamma * w,
            m_tau: TAU * m,
            fc_tau: TAU * bb.fc_hz,
            start: bb.start_s,
            ln_a0: ln_a0(bb, cv, c, gamma),
        }
    }

    /// [`first_axle`]'s value and derivatives (None where it does; a curve
    /// with V ≥ c_R is left to it).
    #[inline]
    fn at(&self, t_model: f64, t_demod: f64) -> Option<(Complex64, [f64; 5])> {
        let t = t_model - self.tau0;
        let root = (self.c2v2 * t * t + self.gap * self.d2).sqrt();
        let s = if t <= 0.0 {
            (self.c2 * t - root) * self.inv_gap
        } else {
            (self.c2 * t * t - self.d2) / (self.c2 * t + root)
        };
        let x = self.v * s;
        let rho = self.c_over_gap * (root - self.v * self.v * t);
        let inv_rho = 1.0 / rho;
        let beta = 1.0 + self.v * x * self.inv_c * inv_rho;
        let inv_beta = 1.0 / beta;
        let loss = -self.gamma_w * rho * inv_beta * self.inv_c - self.ln_a0;
        let amp = loss.exp() * inv_beta * inv_beta * (inv_rho * inv_beta).sqrt();
        if amp.is_nan() || amp < NEGLIGIBLE {
            return None;
        }
        let phase = self.w * s - self.fc_tau * (t_demod - self.start);
        let k = -self.inv_c * inv_beta;
        let wk = self.w * k;
        let dphi = [
            self.w * (k * (-self.v * x * inv_rho) - 1.0),
            self.m_tau * s,
            wk * (x * x * self.inv_v * inv_rho),
            wk * (self.d * inv_rho),
            -self.w * inv_beta,
        ];
        Some((Complex64::from_polar(amp, phase), dphi))
    }
}

fn ln_a0(bb: &Baseband, cv: &Curve, c: f64, gamma: f64) -> f64 {
    let w = TAU * bb.order as f64 * cv.f0_hz;
    -0.5 * cv.offset_m.ln() - gamma * w * cv.offset_m / c
}

fn params_curve(p: &[f64]) -> Curve {
    Curve {
        tau0_s: p[0],
        f0_hz: p[1],
        speed_m_s: p[2],
        offset_m: p[3],
    }
}

/// S(θ) with θ = (τ₀, f₀, V, d, D_2 …), one gain per band.
fn evaluate(bands: &[Baseband], p: &[f64], c: f64, gamma: f64) -> Eval {
    evaluate_strided(bands, p, c, gamma, STRIDE)
}

/// [`evaluate`] on every `stride`-th sample.
fn evaluate_strided(bands: &[Baseband], p: &[f64], c: f64, gamma: f64, stride: usize) -> Eval {
    let np = p.len();
    // Each band's samples in chunks of CHUNK (a multiple of the stride),
    // all in parallel: three bands do not keep two cores busy (measured
    // on the heavy record: 1.3 cores). The chunks' sums are added in
    // their order and the bands' terms in theirs (a fixed order of the
    // sums: the same record gives the same bits).
    const CHUNK: usize = 1024;
    let jobs: Vec<(usize, usize, usize)> = bands
        .iter()
        .enumerate()
        .flat_map(|(i, bb)| {
            (bb.lo..bb.hi)
                .step_by(CHUNK * stride)
                .map(move |j| (i, j, (j + CHUNK * stride).min(bb.hi)))
        })
        .collect();
    let sums: Vec<(usize, BandSums)> = jobs
        .par_iter()
        .map(|&(i, j0, j1)| (i, band_sums(&bands[i], p, c, gamma, j0..j1, stride)))
        .collect();
    let mut total = zero_eval(np);
    let mut add = |f: Eval| {
        total.residual += f.residual;
        total.samples += f.samples;
        for k in 0..np {
            total.gradient[k] += f.gradient[k];
            for l in 0..np {
                total.normal[k][l] += f.normal[k][l];
            }
        }
    };
    let mut band: Option<(usize, BandSums)> = None;
    for (i, s) in sums {
        band = match band {
            Some((b, mut acc)) if b == i => {
                acc.add(&s);
                Some((b, acc))
            }
            Some((_, acc)) => {
                add(acc.eval());
                Some((i, s))
            }
            None => Some((i, s)),
        };
    }
    if let Some((_, acc)) = band {
        add(acc.eval());
    }
    total
}

/// S = 0 and no Gauss-Newton terms for `np` parameters: the start of a sum.
fn zero_eval(np: usize) -> Eval {
    Eval {
        residual: 0.0,
        normal: vec![vec![0.0; np]; np],
        gradient: vec![0.0; np],
        samples: 0,
    }
}

/// One band's sums over some of its samples, from which its gain is
/// projected out ([`BandSums::eval`]): with w the model (gain 1), y the
/// samples and J = ∂w/∂θ, a = Σ|w|², b = Σ w̄y, Σ|y|², c = Jᴴw (as Σ w̄J),
/// e = Jᴴy and Re JᴴJ (its upper triangle; only its real part enters).
struct BandSums {
    a: f64,
    b: Complex64,
    yy: f64,
    cvec: Vec<Complex64>,
    evec: Vec<Complex64>,
    g: Vec<Vec<f64>>,
    samples: usize,
}

impl BandSums {
    fn add(&mut self, o: &BandSums) {
        self.a += o.a;
        self.b += o.b;
        self.yy += o.yy;
        self.samples += o.samples;
        for k in 0..self.cvec.len() {
            self.cvec[k] += o.cvec[k];
            self.evec[k] += o.evec[k];
            for l in k..self.cvec.len() {
                self.g[k][l] += o.g[k][l];
            }
        }
    }

    /// S and its Gauss-Newton terms with the band's gain b/a projected
    /// out (variable projection).
    fn eval(&self) -> Eval {
        let np = self.cvec.len();
        let mut e = zero_eval(np);
        e.samples = self.samples;
        e.residual = self.yy;
        let a = self.a;
        if a <= 0.0 {
            return e;
        }
        let (cvec, evec) = (&self.cvec, &self.evec);
        e.residual -= self.b.norm_sqr() / a;
        let gain = self.b / a;
        let g2 = gain.norm_sqr();
        for k in 0..np {
            e.gradient[k] += (-gain.conj() * (evec[k] - gain * cvec[k].conj())).re;
            for l in k..np {
                let h = g2 * (self.g[k][l] - (cvec[k].conj() * cvec[l] / a).re);
                e.normal[k][l] += h;
                if l != k {
                    e.normal[l][k] += h;
                }
            }
        }
        e
    }
}

/// [`BandSums`] of one band over its samples `range` (every `stride`-th).
fn band_sums(
    bb: &Baseband,
    p: &[f64],
    c: f64,
    gamma: f64,
    range: std::ops::Range<usize>,
    stride: usize,
) -> BandSums {
    let cv = params_curve(p);
    let np = p.len();
    let delays: Vec<f64> = std::iter::once(0.0).chain(p[4..].iter().copied()).collect();
    let zero = Complex64::new(0.0, 0.0);
    let mut dw = vec![zero; np];
    let a0 = ln_a0(bb, &cv, c, gamma);
    let fast = (cv.speed_m_s < c).then(|| AxleModel::new(bb, &cv, c, gamma));
    let mut s = BandSums {
        a: 0.0,
        b: zero,
        yy: 0.0,
        cvec: vec![zero; np],
        evec: vec![zero; np],
        g: vec![vec![0.0; np]; np],
        samples: 0,
    };
    for j in range.step_by(stride) {
        let y = bb.y[j];
        s.yy += y.norm_sqr();
        let t = bb.start_s + j as f64 * bb.dt_s;
        let mut w = zero;
        dw.iter_mut().for_each(|x| *x = zero);
        for (n, dn) in delays.iter().enumerate() {
            let at = match &fast {
                Some(f) => f.at(t - dn, t),
                None => first_axle(bb, &cv, c, gamma, t - dn, t, a0),
            };
            let Some((u, dphi)) = at else {
                continue;
            };
            let iu = Complex64::new(0.0, 1.0) * u;
            w += u;
            for k in 0..4 {
                dw[k] += iu * dphi[k];
            }
            if n > 0 {
                dw[3 + n] += iu * dphi[4];
            }
        }
        s.samples += 1;
        s.a += w.norm_sqr();
        s.b += w.conj() * y;
        for k in 0..np {
            s.cvec[k] += w.conj() * dw[k];
            s.evec[k] += dw[k].conj() * y;
            for l in k..np {
                s.g[k][l] += dw[k].re * dw[l].re + dw[k].im * dw[l].im;
            }
        }
    }
    s
}

/// Levenberg-Marquardt on the exact S from `p`.
fn descend(bands: &[Baseband], p: Vec<f64>, c: f64, gamma: f64, steps: usize) -> (Vec<f64>, Eval) {
    descend_equilibrated(p, c, steps, |q| evaluate(bands, q, c, gamma))
}

/// The delays of `axles` evenly spaced axles behind the reference, `g`
/// apart: θ = (τ₀, f₀, V, d, g) expanded to (τ₀, f₀, V, d, g, 2g, …).
fn even_params(q: &[f64], axles: usize) -> Vec<f64> {
    let mut p = q[..4].to_vec();
    p.extend((1..axles).map(|i| i as f64 * q[4]));
    p
}

/// S and its Gauss-Newton terms for the evenly spaced layout
/// θ = (τ₀, f₀, V, d, g): the free layout's, through the chain rule
/// ∂D_n/∂g = n − 1 (the normal matrix Mᵀ(Re JᴴJ)M and gradient Mᵀ(Re Jᴴr),
/// M = ∂(τ₀, f₀, V, d, D_2 …)/∂θ).
fn evaluate_even(bands: &[Baseband], q: &[f64], axles: usize, c: f64, gamma: f64) -> Eval {
    let full = evaluate(bands, &even_params(q, axles), c, gamma);
    // Row i of M: the unit vector for i < 4; ∂D_n/∂g = n − 1 below.
    let rows: Vec<[f64; 5]> = (0..full.gradient.len())
        .map(|i| {
            let mut r = [0.0; 5];
            if i < 4 {
                r[i] = 1.0;
            } else {
                r[4] = (i - 3) as f64;
            }
            r
        })
        .collect();
    let gradient: Vec<f64> = (0..5)
        .map(|a| rows.iter().zip(&full.gradient).map(|(r, g)| r[a] * g).sum())
        .collect();
    let normal: Vec<Vec<f64>> = (0..5)
        .map(|a| {
            (0..5)
                .map(|b| {
                    rows.iter()
                        .zip(&full.normal)
                        .map(|(ra, ni)| {
                            ra[a] * ni.iter().zip(&rows).map(|(x, rb)| x * rb[b]).sum::<f64>()
                        })
                        .sum()
                })
                .collect()
        })
        .collect();
    Eval {
        residual: full.residual,
        normal,
        gradient,
        samples: full.samples,
    }
}

fn descend_even(
    bands: &[Baseband],
    q: Vec<f64>,
    axles: usize,
    c: f64,
    gamma: f64,
    steps: usize,
) -> (Vec<f64>, Eval) {
    descend_equilibrated(q, c, steps, |q| evaluate_even(bands, q, axles, c, gamma))
}

/// One band's tables for the layout search: c(D), the Gram table G and
/// E(D) = Σ_j |ũ(t_j − D)|² at D = k h.
struct Tables {
    fc: f64,
    h: f64,
    /// c(k h), k = −kc … kc.
    corr: Vec<Complex64>,
    kc: usize,
    /// G(D_b, x) = Σ_j ũ*(t_j − D_b − x) ũ(t_j − D_b) over the fitted
    /// window, D_b = k_b h (k_b = −kc … kc, the rows) and x = k h
    /// (k = −2 kc … 2 kc, 4 kc + 1 a row): the exact Gram term of two
    /// axles, window edges included. One row (D_b = 0 only) when the
    /// table would exceed [`GRAM_ENTRIES`].
    gram: Vec<Complex64>,
    /// Rows of `gram`: 2 kc + 1, or 1.
    rows: usize,
    /// E(k h), k = −kc … kc.
    energy: Vec<f64>,
}

/// Catmull-Rom interpolation of `v` at fractional index `x`.
fn cubic<T>(v: &[T], x: f64) -> T
where
    T: Copy + std::ops::Mul<f64, Output = T> + std::ops::Add<Output = T>,
{
    let i = (x.floor() as isize).clamp(1, v.len() as isize - 3) as usize;
    let s = x - i as f64;
    let (p0, p1, p2, p3) = (v[i - 1], v[i], v[i + 1], v[i + 2]);
    let s2 = s * s;
    let s3 = s2 * s;
    p0 * (-0.5 * s3 + s2 - 0.5 * s)
        + p1 * (1.5 * s3 - 2.5 * s2 + 1.0)
        + p2 * (-1.5 * s3 + 2.0 * s2 + 0.5 * s)
        + p3 * (0.5 * s3 - 0.5 * s2)
}

/// L(x) = Σ_{m < b.len()} conj(F[p − x + 2m]) b_m for every x in `xs`
/// (F zero outside its indices; p − x ≥ 0 over `xs`), by FFT: F's even
/// and odd samples S are each correlated with b, C_S(q) = Σ_m
/// conj(S[q + m]) b_m = conj(IFFT(FFT S · conj FFT b)[q])/N for N ≥
/// len S + len b (no wrap), and L(x) = C_S((p − x) div 2) with S the
/// parity of p − x. [`lagged_sums_direct`] is its oracle.
fn lagged_sums(
    f: &[Complex64],
    p: isize,
    b: &[Complex64],
    xs: std::ops::RangeInclusive<isize>,
) -> Vec<Complex64> {
    let zero = Complex64::new(0.0, 0.0);
    let half = f.len().div_ceil(2);
    let size = (half + b.len()).next_power_of_two();
    let spectrum = |mut v: Vec<Complex64>| {
        v.resize(size, zero);
        crate::model::fft::complex_forward(size).process(&mut v);
        v
    };
    let sb = spectrum(b.to_vec());
    let correlations: Vec<Vec<Complex64>> = (0..2)
        .map(|parity| {
            let s: Vec<Complex64> = f.iter().skip(parity).step_by(2).copied().collect();
            let mut z: Vec<Complex64> = spectrum(s)
                .iter()
                .zip(&sb)
                .map(|(a, c)| a * c.conj())
                .collect();
            crate::model::fft::complex_inverse(size).process(&mut z);
            z.iter().map(|v| v.conj() / size as f64).collect()
        })
        .collect();
    xs.map(|x| {
        let i0 = p - x;
        debug_assert!(i0 >= 0);
        let q = (i0 / 2) as usize;
        correlations[(i0 % 2) as usize]
            .get(q)
            .copied()
            .unwrap_or(zero)
    })
    .collect()
}

/// [`lagged_sums`] summed term by term: the slow, obvious oracle.
#[cfg(test)]
fn lagged_sums_direct(
    f: &[Complex64],
    p: isize,
    b: &[Complex64],
    xs: std::ops::RangeInclusive<isize>,
) -> Vec<Complex64> {
    let get = |i: isize| {
        usize::try_from(i)
            .ok()
            .and_then(|i| f.get(i).copied())
            .unwrap_or_default()
    };
    xs.map(|x| {
        b.iter()
            .enumerate()
            .map(|(m, bm)| get(p - x + 2 * m as isize).conj() * bm)
            .sum()
    })
    .collect()
}

impl Tables {
    fn new(bb: &Baseband, cv: &Curve, c: f64, gamma: f64, dmax: f64) -> Self {
        let h = 0.5 * bb.dt_s;
        let kc = (dmax / h).ceil() as usize + 2;
        // ũ on the fine grid t_lo − 2 kc h … t_hi + 2 kc h.
        let a0 = ln_a0(bb, cv, c, gamma);
        let t_lo = bb.start_s + bb.lo as f64 * bb.dt_s;
        let nj = bb.hi - bb.lo;
        let nf = 2 * nj + 4 * kc + 2;
        let origin = t_lo - (2 * kc) as f64 * h;
        let fine: Vec<Complex64> = (0..nf)
            .into_par_iter()
            .map(|i| {
                let t = origin + i as f64 * h;
                first_axle(bb, cv, c, gamma, t, t, a0).map_or(Complex64::new(0.0, 0.0), |x| x.0)
            })
            .collect();
        // Sample j of the fit sits at fine index 2 kc + 2 (j − lo); D = k h
        // at index 2 kc + 2 (j − lo) − k.
        let (kci, nji) = (kc as isize, nj as isize);
        // corr(k) = Σ_j conj(ũ(t_j − k h)) y_j: the lagged sums about
        // p = 2 kc (fine index of sample lo).
        let corr = lagged_sums(&fine, 2 * kci, &bb.y[bb.lo..bb.hi], -kci..=kci);
        // energy(k) = Σ_j |ũ(t_j − k h)|²: window sums of each parity's
        // running sum of |ũ|².
        let mut running = vec![0.0; nf + 2];
        for (i, u) in fine.iter().enumerate() {
            running[i + 2] = running[i] + u.norm_sqr();
        }
        let energy: Vec<f64> = (-kci..=kci)
            .map(|k| {
                let first = (2 * kci - k) as usize;
                (running[first + 2 * nj] - running[first]).max(0.0)
            })
            .collect();
        // G(k_b, x) for each x by a sliding sum over k_b (same parity:
        // k_b + 2 moves the window by one sample; the two parities each
        // started by a full sum). Fine indices outside the grid count zero
        // (only |k_b + x| > 2 kc, which the search never asks for).
        let get = |i: isize| {
            if i >= 0 && (i as usize) < nf {
                fine[i as usize]
            } else {
                Complex64::new(0.0, 0.0)
            }
        };
        // The exact table's rows when it stays within GRAM_ENTRIES; else
        // the one row D_b = 0 (the shift-invariant R(D_a − D_b)).
        let rows = if (2 * kc + 1) * (4 * kc + 1) <= GRAM_ENTRIES {
            2 * kc + 1
        } else {
            1
        };
        if rows == 1 && debug() {
            eprintln!("gram: kc {kc}, one row");
        }
        // Each start's full sums over the window, every x at once.
        let window = |p: isize| -> Vec<Complex64> {
            let b: Vec<Complex64> = (0..nji).map(|m| get(p + 2 * m)).collect();
            lagged_sums(&fine, p, &b, -2 * kci..=2 * kci)
        };
        let firsts: Vec<Vec<Complex64>> = if rows == 1 {
            vec![window(2 * kci)]
        } else {
            vec![window(3 * kci), window(3 * kci - 1)]
        };
        let cols: Vec<Vec<Complex64>> = (-2 * kci..=2 * kci)
            .into_par_iter()
            .map(|x| {
                let xi = (x + 2 * kci) as usize;
                let mut col = vec![Complex64::new(0.0, 0.0); rows];
                if rows == 1 {
                    col[0] = firsts[0][xi];
                    return col;
                }
                for (s, start) in [-kci, -kci + 1].into_iter().enumerate() {
                    // p = 2 kc − k_b: the window's first fine index.
                    let mut p = 2 * kci - start;
                    let mut acc = firsts[s][xi];
                    let mut kb = start;
                    while kb <= kci {
                        col[(kb + kci) as usize] = acc;
                        let end = p + 2 * (nji - 1);
                        acc += get(p - 2 - x).conj() * get(p - 2) - get(end - x).conj() * get(end);
                        p -= 2;
                        kb += 2;
                    }
                }
                col
            })
            .collect();
        let width = 4 * kc + 1;
        let mut gram = vec![Complex64::new(0.0, 0.0); rows * width];
        for (xi, col) in cols.iter().enumerate() {
            for (r, g) in col.iter().enumerate() {
                gram[r * width + xi] = *g;
            }
        }
        Tables {
            fc: bb.fc_hz,
            h,
            corr,
            kc,
            rows,
            gram,
            energy,
        }
    }

    /// G(D_b, x) (without the carrier's e^{2πi f_c x}): bicubic in the
    /// row (D_b) and the lag (x).
    fn gram(&self, db: f64, x: f64) -> Complex64 {
        let width = 4 * self.kc + 1;
        let (r, c) = (
            db / self.h + self.kc as f64,
            x / self.h + 2.0 * self.kc as f64,
        );
        let rows = self.rows;
        if rows == 1 {
            return cubic(&self.gram[..width], c);
        }
        let i = (r.floor() as isize).clamp(1, rows as isize - 3) as usize;
        let row = |k: usize| cubic(&self.gram[k * width..(k + 1) * width], c);
        let v = [row(i - 1), row(i), row(i + 1), row(i + 2)];
        cubic(&v, r - i as f64 + 1.0)
    }

    /// The row of G at `db` (cubic across the rows), for a scan of x
    /// with D_b held: `cubic(&row, x / h + 2 kc)` is `gram(db, x)`.
    fn gram_row(&self, db: f64) -> Vec<Complex64> {
        let width = 4 * self.kc + 1;
        if self.rows == 1 {
            return self.gram[..width].to_vec();
        }
        let r = db / self.h + self.kc as f64;
        let i = (r.floor() as isize).clamp(1, self.rows as isize - 3) as usize;
        let s = r - i as f64;
        let s2 = s * s;
        let s3 = s2 * s;
        let w = [
            -0.5 * s3 + s2 - 0.5 * s,
            1.5 * s3 - 2.5 * s2 + 1.0,
            -1.5 * s3 + 2.0 * s2 + 0.5 * s,
            0.5 * s3 - 0.5 * s2,
        ];
        (0..width)
            .map(|x| {
                (0..4)
                    .map(|k| self.gram[(i - 1 + k) * width + x] * w[k])
                    .sum()
            })
            .collect()
    }

    fn corr(&self, d: f64) -> Complex64 {
        cubic(&self.corr, d / self.h + self.kc as f64)
            * Complex64::from_polar(1.0, TAU * self.fc * d)
    }

    fn energy(&self, d: f64) -> f64 {
        cubic(&self.energy, d / self.h + self.kc as f64)
    }

    fn pair(&self, da: f64, db: f64) -> f64 {
        let x = da - db;
        (self.gram(db, x) * Complex64::from_polar(1.0, TAU * self.fc * x)).re
    }
}

/// The projected energy Σ_m |⟨w, y⟩|²/⟨w, w⟩ of a layout (the search's
/// approximation).
fn projected(tables: &[Tables], delays: &[f64]) -> f64 {
    tables
        .iter()
        .map(|t| {
            let b: Complex64 = delays.iter().map(|&d| t.corr(d)).sum();
            let mut a: f64 = delays.iter().map(|&d| t.energy(d)).sum();
            for i in 0..delays.len() {
                for k in 0..i {
                    a += 2.0 * t.pair(delays[i], delays[k]);
                }
            }
            if a > 0.0 {
                b.norm_sqr() / a
            } else {
                0.0
            }
        })
        .sum()
}

/// Per band: b and a of a layout's `others`, and each other's
/// e^{−2πi f_c o} and Gram row ([`Tables::gram_row`]).
type ScanBase = (Complex64, f64, Vec<(Complex64, Vec<Complex64>)>);

/// [`ScanBase`] of `others` in every band.
fn scan_base(tables: &[Tables], others: &[f64]) -> Vec<ScanBase> {
    tables
        .iter()
        .map(|t| {
            let b: Complex64 = others.iter().map(|&d| t.corr(d)).sum();
            let mut a: f64 = others.iter().map(|&d| t.energy(d)).sum();
            for i in 0..others.len() {
                for k in 0..i {
                    a += 2.0 * t.pair(others[i], others[k]);
                }
            }
            let rot = others
                .iter()
                .map(|&o| (Complex64::from_polar(1.0, -TAU * t.fc * o), t.gram_row(o)))
                .collect();
            (b, a, rot)
        })
        .collect()
}

/// The projected energy of `others` plus one axle at `d` (−∞ within
/// `gap` of another): the score [`Scan::best`] maximises, the slow,
/// obvious form of its grid.
fn scan_score(tables: &[Tables], base: &[ScanBase], others: &[f64], gap: f64, d: f64) -> f64 {
    if others.iter().any(|o| (d - o).abs() < gap) {
        return f64::NEG_INFINITY;
    }
    tables
        .iter()
        .zip(base)
        .map(|(t, (b, a, rot))| {
            let e = Complex64::from_polar(1.0, TAU * t.fc * d);
            let b = b + cubic(&t.corr, d / t.h + t.kc as f64) * e;
            let mut a = a + t.energy(d);
            for (&o, (r, row)) in others.iter().zip(rot) {
                a += 2.0 * (cubic(row, (d - o) / t.h + 2.0 * t.kc as f64) * e * r).re;
            }
            if a > 0.0 {
                b.norm_sqr() / a
            } else {
                0.0
            }
        })
        .sum()
}

/// The scan of one more (or a moved) axle's delay over ±dmax at `step`,
/// at least `gap` from the others ([`Scan::best`]). Its grid
/// d_i = i step − dmax takes, per band, what [`scan_score`] computes from d_i alone
/// (e^{2πi f_c d_i}, the correlation's and the energy's terms) once, and
/// each other axle's Gram term at every d_i once per delay: the greedy
/// search's rescans hold all axles but one, so most recur. The same sums
/// in the same order as `scan_score`: the same bits.
struct Scan<'a> {
    tables: &'a [Tables],
    dmax: f64,
    step: f64,
    gap: f64,
    n: usize,
    /// Per band, at each d_i: e^{2πi f_c d_i}, the correlation's term
    /// and the energy.
    fixed: Vec<Vec<(Complex64, Complex64, f64)>>,
    /// Per other axle (its delay's bits), per band, at each d_i:
    /// 2 Re(G(o, d_i − o) e^{2πi f_c d_i} e^{−2πi f_c o}).
    terms: std::collections::HashMap<u64, Vec<Vec<f64>>>,
}

impl<'a> Scan<'a> {
    fn new(tables: &'a [Tables], dmax: f64, step: f64, gap: f64) -> Self {
        let n = (2.0 * dmax / step).ceil() as usize;
        let fixed = tables
            .iter()
            .map(|t| {
                (0..=n)
                    .into_par_iter()
                    .map(|i| {
                        let d = -dmax + i as f64 * step;
                        let e = Complex64::from_polar(1.0, TAU * t.fc * d);
                        (e, cubic(&t.corr, d / t.h + t.kc as f64) * e, t.energy(d))
                    })
                    .collect()
            })
            .collect();
        Scan {
            tables,
            dmax,
            step,
            gap,
            n,
            fixed,
            terms: std::collections::HashMap::new(),
        }
    }

    /// The best delay (and its score) for one more axle with `others`
    /// held: the grid's maximum, refined on a grid eight times finer
    /// about it.
    fn best(&mut self, others: &[f64]) -> Option<(f64, f64)> {
        let base = scan_base(self.tables, others);
        let (dmax, step, n) = (self.dmax, self.step, self.n);
        for (k, &o) in others.iter().enumerate() {
            if self.terms.contains_key(&o.to_bits()) {
                continue;
            }
            let per_band = self
                .tables
                .iter()
                .zip(&base)
                .zip(&self.fixed)
                .map(|((t, (_, _, rot)), fixed)| {
                    let (r, row) = &rot[k];
                    (0..=n)
                        .into_par_iter()
                        .map(|i| {
                            let d = -dmax + i as f64 * step;
                            let x = (d - o) / t.h + 2.0 * t.kc as f64;
                            2.0 * (cubic(row, x) * fixed[i].0 * r).re
                        })
                        .collect()
                })
                .collect();
            self.terms.insert(o.to_bits(), per_band);
        }
        let terms: Vec<&Vec<Vec<f64>>> = others.iter().map(|o| &self.terms[&o.to_bits()]).collect();
        let (fixed, gap) = (&self.fixed, self.gap);
        let (d, _) = (0..=n)
            .into_par_iter()
            .map(|i| {
                let d = -dmax + i as f64 * step;
                if others.iter().any(|o| (d - o).abs() < gap) {
                    return (d, f64::NEG_INFINITY);
                }
                let score = base
                    .iter()
                    .enumerate()
                    .map(|(band, (b, a, _))| {
                        let (_, bc, energy) = fixed[band][i];
                        let b = b + bc;
                        let mut a = a + energy;
                        for t in &terms {
                            a += t[band][i];
                        }
                        if a > 0.0 {
                            b.norm_sqr() / a
                        } else {
                            0.0
                        }
                    })
                    .sum();
                (d, score)
            })
            .max_by(|a, b| a.1.total_cmp(&b.1))?;
        (-8..=8)
            .map(|k| {
                let x = d + k as f64 * step / 8.0;
                (x, scan_score(self.tables, &base, others, gap, x))
            })
            .filter(|x| x.1.is_finite())
            .max_by(|a, b| a.1.total_cmp(&b.1))
    }
}

/// The greedy layouts of 1 … [`MAX_AXLES`] axles about `cv` (delays,
/// the reference axle at 0) and each one's projected energy.
fn greedy(tables: &[Tables], cv: &Curve, f_top: f64, pinned: bool) -> Vec<(Vec<f64>, f64)> {
    let mut scan = scan_about(tables, cv, f_top);
    // Pinned: the first axle at the start's τ₀. Free: the start's τ₀ need
    // not be an axle's (the segment-gain fit settles on the vehicle's
    // middle), and the first axle is searched too.
    let from = usize::from(pinned);
    let mut delays = if pinned { vec![0.0] } else { vec![] };
    let mut out = if pinned {
        vec![(delays.clone(), projected(tables, &delays))]
    } else {
        vec![]
    };
    while delays.len() < MAX_AXLES {
        let Some((d, _)) = scan.best(&delays) else {
            break;
        };
        delays.push(d);
        // One rescan of every axle (but a pinned one), the others held.
        rescan(&mut scan, &mut delays, from);
        out.push((delays.clone(), projected(tables, &delays)));
    }
    out
}

/// The parameters (τ₀, f₀, V, d, D_2 …) of a layout whose delays
/// `delays` are about the τ₀ of `curve` (τ₀, f₀, V, d): axle 1 the
/// reference (τ₀ + D_1, the other delays less D_1).
fn rereferenced(curve: &[f64], delays: &[f64]) -> Vec<f64> {
    let d0 = delays[0];
    let mut p = curve.to_vec();
    p[0] += d0;
    p.extend(delays[1..].iter().map(|d| d - d0));
    p
}

fn debug() -> bool {
    std::env::var("AXLEFIT_DEBUG").is_ok()
}

/// The even layouts of least search S refined as the even model.
const EVEN_REFINED: usize = 3;

/// Hops of one axle by ±1/f₀ tried, at most, and the steps each. Ten,
/// not three: on the heavy test vehicle's uneven wheels the fit from a
/// biased start hops axle by axle towards the true layout (noise-free,
/// 14.2 m/s at 45 m: S 1.9e-3 → 2.2e-4 of ‖y‖² in three hops, V still
/// +4.5%). Measured on the campaign (100 trials, V within 2%): heavy 76 →
/// 83, light 83 → 84, Leopard 63 → 62; twenty hops gave the same counts.
pub const HOPS: usize = 10;
const HOP_STEPS: usize = 3;

/// The hops' candidates are descended and ranked on every HOP_STRIDE-th
/// sample (the bands' Nyquist rate, [`OVERSAMPLE`]: half the samples of
/// the fit's [`STRIDE`]); the best is then refined on the fit's samples.
const HOP_STRIDE: usize = 4;

/// Rounds of alias hopping after the first refinement, at most.
const ROUNDS: usize = 2;

/// Relative step of the ladder along the valley of equal slope.
///
/// A free layout's fit is searched again from its curve at V × (1 ± this)
/// with d × (1 ± this)², so that f₀V²/(c_R d), the slope of the Doppler
/// curve at the closest approach, is held. From a curve whose V is off by
/// 2% the layout search ends with axles off by whole periods of f₀ (the
/// heavy tracked vehicle's fastest pass, noise-free: V +2.36%); from the
/// rung on the truth's side it reaches the truth's basin (V −0.17%;
/// docs/identify.md, "The ladder of starts").
pub const LADDER_STEP: f64 = 0.025;

/// The scan of [`greedy`] and [`rescan`] about `cv`: delays within
/// ±[`SPAN_M`]/V, [`MIN_GAP_M`]/V apart, at a step of [`SCAN_STEP`] of
/// the top band's period.
fn scan_about<'a>(tables: &'a [Tables], cv: &Curve, f_top: f64) -> Scan<'a> {
    let v = cv.speed_m_s.max(0.1);
    Scan::new(tables, SPAN_M / v, SCAN_STEP / f_top, MIN_GAP_M / v)
}

/// One rescan of every axle's delay from `from` on over the whole span,
/// the others held.
fn rescan(scan: &mut Scan, delays: &mut [f64], from: usize) {
    for i in from..delays.len() {
        let others: Vec<f64> = delays
            .iter()
            .enumerate()
            .filter(|(k, _)| *k != i)
            .map(|(_, d)| *d)
            .collect();
        if let Some((d, _)) = scan.best(&others) {
            delays[i] = d;
        }
    }
}

/// Evenly spaced layouts about the fit `p` (N = 2 … [`MAX_AXLES`] axles
/// between its front and rear axles, each also moved by ±1/f₀, the alias
/// that keeps every harmonic's phase), with the search's S of each from
/// tables about `p`'s curve. Delays about `p`'s τ₀, front first.
fn even_layouts(
    bands: &[Baseband],
    p: &[f64],
    c: f64,
    gamma: f64,
    total: f64,
) -> Vec<(Vec<f64>, f64)> {
    let cv = params_curve(p);
    let dmax = SPAN_M / cv.speed_m_s.max(0.1);
    let gap = MIN_GAP_M / cv.speed_m_s.max(0.1);
    let tables = tables_about(bands, &cv, c, gamma);
    let fitted = std::iter::once(0.0).chain(p[4..].iter().copied());
    let front = fitted.clone().fold(f64::INFINITY, f64::min);
    let rear = fitted.fold(f64::NEG_INFINITY, f64::max);
    let per = 1.0 / cv.f0_hz;
    let mut cands = vec![];
    for n in 2..=MAX_AXLES {
        for df in [-per, 0.0, per] {
            for dr in [-per, 0.0, per] {
                let (a, b) = (front + df, rear + dr);
                let g = (b - a) / (n - 1) as f64;
                if g < gap || a < -dmax || b > dmax {
                    continue;
                }
                cands.push((0..n).map(|i| a + i as f64 * g).collect::<Vec<f64>>());
            }
        }
    }
    cands
        .into_par_iter()
        .map(|d| {
            let s = total - projected(&tables, &d);
            (d, s)
        })
        .collect()
}

/// The evenly spaced start of least BIC with its delays free (N − 1 of
/// them counted), from [`even_layouts`].
fn even_start(
    bands: &[Baseband],
    p: &[f64],
    c: f64,
    gamma: f64,
    total: f64,
    samples: usize,
) -> Option<Vec<f64>> {
    even_layouts(bands, p, c, gamma, total)
        .into_iter()
        .map(|(d, s)| {
            let k = 4 + d.len() - 1 + 2 * bands.len();
            let score = bic(s, samples, 1, k);
            (d, score)
        })
        .min_by(|a, b| a.1.total_cmp(&b.1))
        .map(|x| x.0)
}

/// Σ‖y‖² of the bands' fitted windows, every `stride`-th sample.
fn window_energy(bands: &[Baseband], stride: usize) -> f64 {
    bands
        .iter()
        .map(|b| {
            b.y[b.lo..b.hi]
                .iter()
                .step_by(stride)
                .map(|y| y.norm_sqr())
                .sum::<f64>()
        })
        .sum()
}

/// BIC of a residual `s` of `samples` complex samples taken every
/// `stride` of the baseband, `k` parameters: n = 2 samples stride/q
/// independent real samples (the bands are oversampled q = [`OVERSAMPLE`]
/// times).
fn bic(s: f64, samples: usize, stride: usize, k: usize) -> f64 {
    let n = 2.0 * (samples * stride) as f64 / OVERSAMPLE as f64;
    n * (s.max(1e-300) / n).ln() + k as f64 * n.ln()
}

/// BIC of a fit's evaluation `e` with `np` parameters θ and one complex
/// gain per band of `bands` (every STRIDE-th sample).
fn fit_bic(e: &Eval, np: usize, bands: usize) -> f64 {
    bic(e.residual, e.samples, STRIDE, np + 2 * bands)
}

/// The search's tables of every band about the curve `cv`, delays within
/// ±[`SPAN_M`]/V.
fn tables_about(bands: &[Baseband], cv: &Curve, c: f64, gamma: f64) -> Vec<Tables> {
    let dmax = SPAN_M / cv.speed_m_s.max(0.1);
    bands
        .iter()
        .map(|b| Tables::new(b, cv, c, gamma, dmax))
        .collect()
}

/// The two rungs of the ladder along the valley of equal slope about
/// `cv` ([`LADDER_STEP`]): V × (1 ∓ s), d scaled by the square of the
/// same factor.
fn rungs(cv: &Curve) -> [Curve; 2] {
    [1.0 - LADDER_STEP, 1.0 + LADDER_STEP].map(|k| Curve {
        speed_m_s: cv.speed_m_s * k,
        offset_m: cv.offset_m * k * k,
        ..*cv
    })
}

/// What the layout search of [`fit`] works on: the bands, c_R, γ, and the
/// bands' energy (all samples, every STRIDE-th), sample count and top
/// frequency.
#[derive(Clone, Copy)]
struct Search<'a> {
    bands: &'a [Baseband],
    c: f64,
    gamma: f64,
    total: f64,
    samples: usize,
    strided_total: f64,
    f_top: f64,
}

impl Search<'_> {
    /// The free layout from `starts`: from each (first axle pinned at the
    /// curve's τ₀ or not) the greedy search, descent and alias rescans,
    /// the one of least BIC; then the even starts and the alias hops.
    fn free_layout(&self, starts: &[Curve], pinned: &[bool]) -> Option<(Vec<f64>, Eval, bool)> {
        let Search {
            bands,
            c,
            gamma,
            total,
            samples,
            strided_total,
            f_top,
        } = *self;
        // The search's tables about each start, shared by its pinned and
        // free searches.
        let clock = std::time::Instant::now();
        let tables: Vec<Vec<Tables>> = starts
            .par_iter()
            .map(|cv| tables_about(bands, cv, c, gamma))
            .collect();
        let jobs: Vec<(usize, bool)> = (0..starts.len())
            .flat_map(|i| pinned.iter().map(move |&f| (i, f)))
            .collect();
        let (p, last, _, winner) = jobs
            .par_iter()
            .filter_map(|&(i, pinned)| {
                let (cv, tables) = (&starts[i], &tables[i]);
                if debug() {
                    eprintln!(
                        "tables {:?} samples {samples} bands {:?}",
                        clock.elapsed(),
                        bands
                            .iter()
                            .map(|b| (b.order, b.hi - b.lo, b.dt_s))
                            .collect::<Vec<_>>()
                    );
                }
                let layouts = greedy(tables, cv, f_top, pinned);
                if debug() {
                    eprintln!("greedy {:?}", clock.elapsed());
                }
                if debug() {
                    for (n, (d, e)) in layouts.iter().enumerate() {
                        eprintln!(
                            "greedy N {}: S {:.3e} delays {:?}",
                            n + 1,
                            1.0 - e / total,
                            d
                        );
                    }
                }
                let (delays, _) = layouts
                    .iter()
                    .enumerate()
                    .min_by(|a, b| {
                        let k = |n: usize| 4 + n + 2 * bands.len();
                        bic(total - a.1 .1, samples, 1, k(a.0)).total_cmp(&bic(
                            total - b.1 .1,
                            samples,
                            1,
                            k(b.0),
                        ))
                    })
                    .map(|(_, l)| l.clone())?;
                let p = rereferenced(&[cv.tau0_s, cv.f0_hz, cv.speed_m_s, cv.offset_m], &delays);
                let (mut p, mut last) = descend(bands, p, c, gamma, STEPS);
                if debug() {
                    eprintln!("descend {:?}", clock.elapsed());
                }
                // Alias hopping: the delays rescanned over the whole span about
                // the refined curve (each with the others held), and refined
                // again while that lowers S.
                for _ in 0..ROUNDS {
                    let cv = params_curve(&p);
                    let tables = tables_about(bands, &cv, c, gamma);
                    let mut delays: Vec<f64> =
                        std::iter::once(0.0).chain(p[4..].iter().copied()).collect();
                    let before = delays.clone();
                    // The reference is a fitted axle now: held.
                    rescan(&mut scan_about(&tables, &cv, f_top), &mut delays, 1);
                    if debug() {
                        eprintln!(
                            "round: S {:.3e} delays {:?} -> {:?}",
                            last.residual / strided_total,
                            before,
                            delays
                        );
                    }
                    if delays == before {
                        break;
                    }
                    let q = rereferenced(&p[..4], &delays);
                    let (q, next) = descend(bands, q, c, gamma, STEPS);
                    if next.residual >= last.residual {
                        break;
                    }
                    (p, last) = (q, next);
                }
                if debug() {
                    eprintln!("rounds {:?}", clock.elapsed());
                }
                let score = fit_bic(&last, p.len(), bands.len());
                Some((p, last, score, pinned))
            })
            .min_by(|a, b| a.2.total_cmp(&b.2))?;
        let (p, last) = self.polish(p, last);
        Some((p, last, winner))
    }

    /// A free layout's fit `p` polished: the even starts, kept when their
    /// refined BIC is lower, then the alias hops.
    fn polish(&self, mut p: Vec<f64>, mut last: Eval) -> (Vec<f64>, Eval) {
        let Search {
            bands,
            c,
            gamma,
            total,
            samples,
            strided_total,
            ..
        } = *self;
        let clock = std::time::Instant::now();
        // Evenly spaced road wheels as further starts (the fitted front and
        // rear axles, each ± one alias, N − 1 equal gaps between): kept when
        // the refined fit's BIC is lower.
        if let Some(delays) = even_start(bands, &p, c, gamma, total, samples) {
            let q = rereferenced(&p[..4], &delays);
            let (q, next) = descend(bands, q, c, gamma, STEPS);
            let (old, new) = (
                fit_bic(&last, p.len(), bands.len()),
                fit_bic(&next, q.len(), bands.len()),
            );
            if debug() {
                eprintln!(
                    "even: S {:.3e} -> {:.3e}, BIC {old:.1} -> {new:.1}, {} axles {:?}",
                    last.residual / strided_total,
                    next.residual / strided_total,
                    q.len() - 3,
                    clock.elapsed()
                );
            }
            if new < old - EVEN_MARGIN {
                (p, last) = (q, next);
            }
        }
        // Alias hops of one axle by ±1/f₀ (the reference's: τ₀ moved
        // and every other delay the other way), each followed by a few
        // steps on the HOP_STRIDE samples; the best, when it lowers S
        // there, refined on the fit's samples and kept when it lowers S.
        for _ in 0..HOPS {
            let per = 1.0 / p[1];
            let coarse = evaluate_strided(bands, &p, c, gamma, HOP_STRIDE).residual;
            let axles = p.len() - 3;
            let cands: Vec<(usize, f64)> = (0..axles)
                .flat_map(|i| [-1.0, 1.0].map(|k| (i, k * per)))
                .collect();
            let best = cands
                .par_iter()
                .map(|&(i, dk)| {
                    let mut q = p.clone();
                    if i == 0 {
                        q[0] += dk;
                        q[4..].iter_mut().for_each(|x| *x -= dk);
                    } else {
                        q[3 + i] += dk;
                    }
                    descend_equilibrated(q, c, HOP_STEPS, |x| {
                        evaluate_strided(bands, x, c, gamma, HOP_STRIDE)
                    })
                })
                .min_by(|a, b| a.1.residual.total_cmp(&b.1.residual));
            let Some((q, landed)) = best else { break };
            if landed.residual >= coarse * (1.0 - 1e-6) {
                break;
            }
            let (q, next) = descend(bands, q, c, gamma, STEPS);
            if debug() {
                eprintln!(
                    "hop: S {:.3e} -> {:.3e}",
                    last.residual / strided_total,
                    next.residual / strided_total
                );
            }
            if next.residual >= last.residual * (1.0 - 1e-6) {
                break;
            }
            (p, last) = (q, next);
        }
        if debug() {
            eprintln!(
                "final: S {:.3e} p {:?} {:?}",
                last.residual / strided_total,
                p,
                clock.elapsed()
            );
        }
        (p, last)
    }
}

/// Each harmonic's tracked span widened by [`WINDOW_EXTENSION`] times its
/// length on either side, at most [`WINDOW_EXTENSION_MAX_S`], within the
/// record (step 4e's windows, and step 4f's final descent).
pub fn widened(r: &Record, spans: &[(usize, f64, f64)]) -> Vec<(usize, f64, f64)> {
    let end = r.start_s + r.samples.len() as f64 / r.sample_rate_hz;
    spans
        .iter()
        .map(|&(m, lo, hi)| {
            let w = (WINDOW_EXTENSION * (hi - lo)).min(WINDOW_EXTENSION_MAX_S);
            (m, (lo - w).max(r.start_s), (hi + w).min(end))
        })
        .collect()
}

/// The layout fit from each of `starts` (the bands taken about the first),
/// the one of least BIC. None when no band is kept or no covariance.
pub fn fit(
    r: &Record,
    starts: &[Curve],
    c: f64,
    gamma: f64,
    spans: &[(usize, f64, f64)],
) -> Option<LayoutFit> {
    let first = starts.first()?;
    let bands = basebands(r, first, c, &widened(r, spans));
    if bands.is_empty() {
        return None;
    }
    let total: f64 = bands
        .iter()
        .map(|b| b.y[b.lo..b.hi].iter().map(|y| y.norm_sqr()).sum::<f64>())
        .sum();
    let samples: usize = bands.iter().map(|b| b.hi - b.lo).sum();
    let strided_total = window_energy(&bands, STRIDE);
    let f_top = bands.iter().map(|b| b.order).max()? as f64 * first.f0_hz;
    let search = Search {
        bands: &bands,
        c,
        gamma,
        total,
        samples,
        strided_total,
        f_top,
    };
    let clock = std::time::Instant::now();
    let (mut p, mut last, pinned) = search.free_layout(starts, &[true, false])?;
    if debug() {
        eprintln!(
            "free layout {:?}, first axle pinned: {pinned}",
            clock.elapsed()
        );
    }
    // Evenly spaced road wheels as a model of their own (θ = τ₀, f₀, V,
    // d and one spacing g): the best few layouts of the search refined
    // with the spacing as the only unknown of the layout, kept when their
    // BIC (five parameters and the gains) is below the free layout's.
    let mut even = None;
    {
        let free = fit_bic(&last, p.len(), bands.len());
        let mut layouts = even_layouts(&bands, &p, c, gamma, total);
        layouts.sort_by(|a, b| a.1.total_cmp(&b.1));
        let best = layouts
            .par_iter()
            .take(EVEN_REFINED)
            .map(|(d, _)| {
                let q = vec![p[0] + d[0], p[1], p[2], p[3], d[1] - d[0]];
                let (q, e) = descend_even(&bands, q, d.len(), c, gamma, STEPS);
                (q, e, d.len())
            })
            .min_by(|a, b| a.1.residual.total_cmp(&b.1.residual));
        if let Some((q, e, n)) = best {
            let score = bic(e.residual, e.samples, STRIDE, 5 + 2 * bands.len());
            if debug() {
                eprintln!(
                    "even model: {n} axles {:.3} m apart, S {:.3e} BIC {score:.1} against the free layout's {:.3e} {free:.1}",
                    q[4] * q[2],
                    e.residual / strided_total,
                    last.residual / strided_total
                );
            }
            if score < free {
                p = even_params(&q, n);
                last = e;
                even = Some((q, n));
            }
        }
    }
    // The ladder: a free layout (the even model did not win) searched
    // again from the two rungs about its curve (first axle pinned or not
    // as in the winning search), kept when its BIC is lower (the even
    // model's, above the first free layout's, is then above it too).
    if even.is_none() {
        if let Some((q, next, _)) = search.free_layout(&rungs(&params_curve(&p)), &[pinned]) {
            let (old, new) = (
                fit_bic(&last, p.len(), bands.len()),
                fit_bic(&next, q.len(), bands.len()),
            );
            if debug() {
                eprintln!(
                    "ladder: S {:.3e} -> {:.3e}, BIC {old:.1} -> {new:.1}, V {} -> {}",
                    last.residual / strided_total,
                    next.residual / strided_total,
                    p[2],
                    q[2]
                );
            }
            if new < old {
                (p, last) = (q, next);
            }
        }
    }
    let sigma = covariance_sigma(&bands, &last, STRIDE, 2, |b| match &even {
        Some((q, n)) => evaluate_even(b, q, *n, c, gamma),
        None => evaluate(b, &p, c, gamma),
    })?;
    // Re-referenced to the first axle.
    let mut d: Vec<f64> = std::iter::once(0.0).chain(p[4..].iter().copied()).collect();
    d.sort_by(f64::total_cmp);
    let front = d[0];
    let mut curve = params_curve(&p);
    curve.tau0_s += front;
    Some(LayoutFit {
        curve,
        sigma,
        delays_s: d.iter().map(|x| x - front).collect(),
        residual: last.residual / strided_total,
        bic: fit_bic(&last, last.gradient.len(), bands.len()),
        even_spacing_s: even.map(|(q, _)| q[4].abs()),
        orders: bands.iter().map(|b| b.order).collect(),
    })
}

#[cfg(test)]
mod tests {
    use super::*;
    use crate::signal::Unit;

    /// A record made from the module's formula itself: `delays` copies of
    /// the first axle's harmonics 1 and 2 (their own complex amplitudes,
    /// the loss law of γ), 250 Hz, a drive of ±150 m (the ends 1e-6 of the
    /// closest approach, so the DFT's band extraction needs no taper).
    fn axles(curve: &Curve, c: f64, gamma: f64, delays: &[f64]) -> Record {
        let fs = 250.0;
        let n = (2.0 * 150.0 / curve.speed_m_s * fs) as usize;
        let amps = [
            (1usize, Complex64::new(1.0, 0.0)),
            (2, Complex64::from_polar(0.5, 0.7)),
        ];
        let first = |t: f64| -> f64 {
            let tau = curve.emission_time(t, c);
            let x = curve.speed_m_s * (tau - curve.tau0_s);
            let rho = x.hypot(curve.offset_m);
            let beta = 1.0 + curve.speed_m_s * x / (c * rho);
            amps.into_iter()
                .map(|(m, a)| {
                    let w = TAU * m as f64 * curve.f0_hz;
                    let amp =
                        rho.powf(-0.5) * beta.powf(-2.5) * (-gamma * w * rho / (beta * c)).exp();
                    (a * Complex64::from_polar(amp, w * (tau - curve.tau0_s))).re
                })
                .sum()
        };
        Record {
            unit: Unit::VelocityMS,
            start_s: 0.0,
            sample_rate_hz: fs,
            samples: (0..n)
                .map(|j| delays.iter().map(|d| first(j as f64 / fs - d)).sum())
                .collect(),
        }
    }

    /// The three uneven axles of the closed-form tests: the curve (8 m/s
    /// at 12 m, 40 Hz), c_R, γ and the delays of axles 0, 0.9 and 2.3 m
    /// behind the first.
    fn three_uneven_axles() -> (Curve, f64, f64, [f64; 3]) {
        let truth = Curve {
            tau0_s: 150.0 / 8.0,
            f0_hz: 40.0,
            speed_m_s: 8.0,
            offset_m: 12.0,
        };
        (truth, 137.0, 0.05, [0.0, 0.9 / 8.0, 2.3 / 8.0])
    }

    /// The FFT's lagged sums against the direct sums: a seeded complex
    /// sequence of 517 samples, windows of 1, 64 and 200 at p = 2-300,
    /// lags to ±150 (some windows run past F's end, some lags reach
    /// index 0). Agreement to 1e-12 of ‖F‖ ‖b‖.
    #[test]
    fn lagged_sums_are_the_direct_sums() {
        use rand::{Rng, SeedableRng};
        let mut rng = rand_chacha::ChaCha8Rng::seed_from_u64(7);
        let mut draw = |n: usize| -> Vec<Complex64> {
            (0..n)
                .map(|_| Complex64::new(rng.gen_range(-1.0..1.0), rng.gen_range(-1.0..1.0)))
                .collect()
        };
        let f = draw(517);
        let norm = |v: &[Complex64]| v.iter().map(|z| z.norm_sqr()).sum::<f64>().sqrt();
        for (n, p, lag) in [(1, 2, 2), (64, 150, 150), (200, 300, 150), (200, 151, 150)] {
            let b = draw(n);
            let fast = lagged_sums(&f, p, &b, -lag..=lag.min(p));
            let slow = lagged_sums_direct(&f, p, &b, -lag..=lag.min(p));
            let scale = norm(&f) * norm(&b);
            for (x, (u, v)) in fast.iter().zip(&slow).enumerate() {
                assert!(
                    (u - v).norm() <= 1e-12 * scale,
                    "n {n} p {p} lag {x}: {u} against {v}"
                );
            }
        }
    }

    /// The fast path against its oracle: [`AxleModel::at`] and
    /// [`first_axle`] (the geometry of `Curve::geometry`) on passes at
    /// 0.5-30 m/s and 1-200 m, harmonics 1-8, every 0.37 s from 80 s
    /// before the closest approach to 80 s after, with the demodulation at
    /// another time. Value and derivatives agree to 1e-9 of their size
    /// (measured: 3e-11 at worst, 2026-12-24), and both are None together.
    #[test]
    fn axle_model_is_first_axle() {
        let (c, gamma) = (137.0, 0.05);
        let mut worst: f64 = 0.0;
        for &(v, d) in &[
            (0.5, 1.0),
            (3.9, 11.8),
            (8.0, 40.0),
            (15.0, 5.0),
            (30.0, 200.0),
        ] {
            for order in [1, 2, 8] {
                let cv = Curve {
                    tau0_s: 90.0,
                    f0_hz: 23.0,
                    speed_m_s: v,
                    offset_m: d,
                };
                let bb = Baseband {
                    order,
                    fc_hz: 23.0 * order as f64 + 0.4,
                    start_s: 3.0,
                    dt_s: 0.01,
                    y: vec![],
                    lo: 0,
                    hi: 0,
                    bins: 1,
                };
                let fast = AxleModel::new(&bb, &cv, c, gamma);
                let a0 = ln_a0(&bb, &cv, c, gamma);
                for k in 0..=432 {
                    let t = 10.0 + 0.37 * k as f64;
                    let slow = first_axle(&bb, &cv, c, gamma, t, t + 0.2, a0);
                    match (fast.at(t, t + 0.2), slow) {
                        (None, None) => {}
                        (Some((u, du)), Some((w, dw))) => {
                            worst = worst.max((u - w).norm() / w.norm());
                            for (x, y) in du.iter().zip(dw) {
                                worst = worst.max((x - y).abs() / y.abs().max(1e-300));
                            }
                        }
                        (f, s) => panic!("V {v} d {d} n {order} t {t}: {f:?} against {s:?}"),
                    }
                }
            }
        }
        assert!(worst < 1e-9, "worst relative difference {worst:e}");
    }

    /// Closed form: three uneven axles (0, 0.9 and 2.3 m behind the first
    /// at 8 m/s: delays 0, 0.1125 and 0.2875 s), a record of the model
    /// itself. Started with V +0.3%, d +3% and f₀ +2e-5 and no layout, the
    /// fit finds three axles (N by BIC among 1-8) at the true delays
    /// within 1e-7 s, V and d within 1e-7 and f₀ within 1e-9 of the truth,
    /// and S/‖y‖² below 1e-10 (measured: delays and τ₀ 1e-12 s, V 6e-12,
    /// d 2e-11, f₀ 7e-14, S 8e-14: the model is exact; what is left is the
    /// band extraction's leakage). The greedy search alone put the axles at
    /// 0.11223 and 0.28722 s (its tabulated S 4e-3 of ‖y‖²).
    #[test]
    fn three_uneven_axles_closed_form() {
        let (truth, c, gamma, delays) = three_uneven_axles();
        let r = axles(&truth, c, gamma, &delays);
        let spans = [(1, 0.0, 1e9), (2, 0.0, 1e9)];
        let start = Curve {
            f0_hz: truth.f0_hz * (1.0 + 2e-5),
            speed_m_s: truth.speed_m_s * 1.003,
            offset_m: truth.offset_m * 1.03,
            ..truth
        };
        let q = fit(&r, &[start], c, gamma, &spans).expect("a fit");
        let rel = |a: f64, b: f64| (a / b - 1.0).abs();
        assert_eq!(q.delays_s.len(), 3, "{q:?}");
        for (d, t) in q.delays_s.iter().zip(delays) {
            assert!((d - t).abs() < 1e-7, "{q:?}");
        }
        assert!(rel(q.curve.speed_m_s, 8.0) < 1e-7, "{q:?}");
        assert!(rel(q.curve.offset_m, 12.0) < 1e-7, "{q:?}");
        assert!(rel(q.curve.f0_hz, 40.0) < 1e-9, "{q:?}");
        assert!((q.curve.tau0_s - truth.tau0_s).abs() < 1e-7, "{q:?}");
        assert!(q.residual < 1e-10, "{q:?}");
        // Uneven: the free layout is kept, not the even model.
        assert_eq!(q.even_spacing_s, None, "{q:?}");
    }

    /// Monte Carlo: the reported σ of V and d are the estimator's spread.
    /// The three uneven axles' record of the model (harmonics 1 and 2 at
    /// 8 m/s, 12 m) with 24 seeds of white noise (σ 0.2 of the record's
    /// rms: about 17 dB in band), each fitted from the truth's curve with
    /// no layout. The sample standard deviation of V and d over the seeds
    /// is within 0.8-1.2 of the median reported σ (24 seeds: a standard
    /// deviation's own standard error is 15%). Measured: V 1.035, d 1.053;
    /// with the one q = OVERSAMPLE/STRIDE of before (σ too small), about
    /// 1.2-1.3 (1.21 and 1.24 over 40 seeds).
    #[test]
    fn reported_sigma_is_the_spread_over_noise_seeds() {
        use rand::SeedableRng;
        use rand_distr::{Distribution, Normal};
        let (truth, c, gamma, delays) = three_uneven_axles();
        let clean = axles(&truth, c, gamma, &delays);
        let rms = clean.mean_square().sqrt();
        let spans = [(1, 10.0, 27.5), (2, 10.0, 27.5)];
        let (mut v, mut d, mut sv, mut sd) = (vec![], vec![], vec![], vec![]);
        for seed in 0..24 {
            let mut r = clean.clone();
            let mut rng = rand_chacha::ChaCha8Rng::seed_from_u64(seed);
            let noise = Normal::new(0.0, 0.2 * rms).unwrap();
            r.samples
                .iter_mut()
                .for_each(|x| *x += noise.sample(&mut rng));
            let q = fit(&r, &[truth], c, gamma, &spans).expect("a fit");
            v.push(q.curve.speed_m_s);
            d.push(q.curve.offset_m);
            sv.push(q.sigma[2]);
            sd.push(q.sigma[3]);
        }
        let spread = |x: &[f64]| {
            let m = x.iter().sum::<f64>() / x.len() as f64;
            (x.iter().map(|y| (y - m).powi(2)).sum::<f64>() / (x.len() - 1) as f64).sqrt()
        };
        let median = |x: &mut Vec<f64>| {
            x.sort_by(f64::total_cmp);
            0.5 * (x[x.len() / 2 - 1] + x[x.len() / 2])
        };
        let ratio_v = spread(&v) / median(&mut sv);
        let ratio_d = spread(&d) / median(&mut sd);
        eprintln!("spread/sigma: V {ratio_v:.3} d {ratio_d:.3}");
        assert!((0.8..1.2).contains(&ratio_v), "V: {ratio_v}");
        assert!((0.8..1.2).contains(&ratio_d), "d: {ratio_d}");
    }

    /// Closed form: seven evenly spaced road wheels (a Leopard 1's 0.665 m
    /// at 9 m/s: delays k 0.0739 s), a record of the module's model. From
    /// V +0.3%, d +3%, f₀ +2e-5 and no layout the fit keeps the even model
    /// (one spacing, BIC against the free layout's six delays) with seven
    /// axles at the true spacing within 1e-9 s, V and d within 1e-7 and S
    /// below 1e-10 of ‖y‖² (measured: spacing 1e-14 s, V 2e-11, d 5e-11,
    /// |S| 4e-15).
    #[test]
    fn seven_even_axles_closed_form() {
        let (c, gamma) = (137.0, 0.05);
        let v = 9.0;
        let truth = Curve {
            tau0_s: 150.0 / v,
            f0_hz: v / 0.169,
            speed_m_s: v,
            offset_m: 20.0,
        };
        let gap = 0.665 / v;
        let delays: Vec<f64> = (0..7).map(|k| k as f64 * gap).collect();
        let r = axles(&truth, c, gamma, &delays);
        let spans = [(1, 0.0, 1e9), (2, 0.0, 1e9)];
        let start = Curve {
            f0_hz: truth.f0_hz * (1.0 + 2e-5),
            speed_m_s: v * 1.003,
            offset_m: truth.offset_m * 1.03,
            ..truth
        };
        let q = fit(&r, &[start], c, gamma, &spans).expect("a fit");
        println!("{q:?}");
        let rel = |a: f64, b: f64| (a / b - 1.0).abs();
        assert_eq!(q.delays_s.len(), 7, "{q:?}");
        let g = q.even_spacing_s.expect("the even model kept");
        assert!((g - gap).abs() < 1e-9, "spacing {g} s against {gap} s");
        for (d, t) in q.delays_s.iter().zip(&delays) {
            assert!((d - t).abs() < 1e-8, "{q:?}");
        }
        assert!(rel(q.curve.speed_m_s, v) < 1e-7, "{q:?}");
        assert!(rel(q.curve.offset_m, 20.0) < 1e-7, "{q:?}");
        assert!(q.residual < 1e-10, "{q:?}");
    }

    /// The delay scan's grid with its cached terms ([`Scan::best`])
    /// against [`scan_score`] at every grid delay and the same
    /// refinement: the same delay and score, bit for bit, for one held
    /// axle and for two (the second call takes the first's cached term).
    #[test]
    fn scan_is_its_direct_score() {
        let (truth, c, gamma, delays) = three_uneven_axles();
        let r = axles(&truth, c, gamma, &delays);
        let (t0, t1) = (truth.tau0_s - 2.0, truth.tau0_s + 2.0);
        let bands = basebands(&r, &truth, c, &[(1, t0, t1), (2, t0, t1)]);
        let tables = tables_about(&bands, &truth, c, gamma);
        let f_top = 2.0 * truth.f0_hz;
        let mut scan = scan_about(&tables, &truth, f_top);
        for others in [vec![0.0], vec![0.0, delays[2]]] {
            let got = scan.best(&others).expect("a delay");
            let base = scan_base(&tables, &others);
            let grid = (0..=scan.n)
                .map(|i| {
                    let d = -scan.dmax + i as f64 * scan.step;
                    (d, scan_score(&tables, &base, &others, scan.gap, d))
                })
                .max_by(|a, b| a.1.total_cmp(&b.1))
                .unwrap();
            let want = (-8..=8)
                .map(|k| {
                    let x = grid.0 + k as f64 * scan.step / 8.0;
                    (x, scan_score(&tables, &base, &others, scan.gap, x))
                })
                .filter(|x| x.1.is_finite())
                .max_by(|a, b| a.1.total_cmp(&b.1))
                .unwrap();
            assert_eq!(got, want, "others {others:?}");
        }
        // The missing axle is found: 0.9 m behind the first at 8 m/s.
        let last = scan.best(&[0.0, delays[2]]).unwrap();
        assert!((last.0 - delays[1]).abs() < 0.01, "{last:?}");
    }

    /// The search's S of a layout against the exact S of [`evaluate`]
    /// (the fit's own objective, the oracle) on a window cut where the
    /// signal is strong (±2 s about the closest approach of the record of
    /// `three_uneven_axles_closed_form`): the Gram term of two axles over
    /// the window is tabulated exactly (edges included), so the two agree
    /// but for the interpolation and the fit's every-second sample. The
    /// shift-invariant R(D_a − D_b) the search used before gave negative
    /// S on the campaign's records (down to −5.7 of ‖y‖², leopard1 seed
    /// 15011), because it ignored that the window cuts each copy at
    /// another place. Measured here: largest |ΔS|/‖y‖² 3.1e-4 over the
    /// layouts below (the fit's every-second sample and the interpolation),
    /// the shift-invariant form's 3.0e-3; the Gram table at its grid points
    /// equals the direct sum within 1e-9 of the window's energy.
    #[test]
    fn search_s_is_the_exact_s_on_a_cut_window() {
        let (c, gamma) = (137.0, 0.05);
        let truth = Curve {
            tau0_s: 150.0 / 8.0,
            f0_hz: 40.0,
            speed_m_s: 8.0,
            offset_m: 12.0,
        };
        let r = axles(&truth, c, gamma, &[0.0, 0.9 / 8.0, 2.3 / 8.0]);
        let (t0, t1) = (truth.tau0_s - 2.0, truth.tau0_s + 2.0);
        let bands = basebands(&r, &truth, c, &[(1, t0, t1), (2, t0, t1)]);
        assert_eq!(bands.len(), 2);
        let dmax = SPAN_M / truth.speed_m_s;
        let tables: Vec<Tables> = bands
            .iter()
            .map(|b| Tables::new(b, &truth, c, gamma, dmax))
            .collect();
        // The Gram table at grid points against the direct sum.
        for (bb, t) in bands.iter().zip(&tables) {
            let a0 = ln_a0(bb, &truth, c, gamma);
            let u = |x: f64| {
                first_axle(bb, &truth, c, gamma, x, x, a0).map_or(Complex64::new(0.0, 0.0), |v| v.0)
            };
            let energy: f64 = (bb.lo..bb.hi)
                .map(|j| u(bb.start_s + j as f64 * bb.dt_s).norm_sqr())
                .sum();
            for (kb, k) in [(0i32, 7i32), (-20, 31), (15, -40), (3, 0), (-9, -2)] {
                let (db, x) = (kb as f64 * t.h, k as f64 * t.h);
                let direct: Complex64 = (bb.lo..bb.hi)
                    .map(|j| {
                        let tj = bb.start_s + j as f64 * bb.dt_s;
                        u(tj - db - x).conj() * u(tj - db)
                    })
                    .sum();
                let err = (t.gram(db, x) - direct).norm() / energy;
                assert!(err < 1e-9, "G({db}, {x}) off by {err:e} of the energy");
            }
        }
        let total: f64 = bands
            .iter()
            .map(|b| b.y[b.lo..b.hi].iter().map(|y| y.norm_sqr()).sum::<f64>())
            .sum();
        let strided = window_energy(&bands, STRIDE);
        let (mut worst, mut worst_shifted): (f64, f64) = (0.0, 0.0);
        for layout in [
            vec![0.0, 0.1125, 0.2875],
            vec![0.0, 0.1, 0.3, 0.45],
            vec![-0.4, 0.05, 0.5],
            vec![-0.6, -0.2, 0.2, 0.6, 0.7],
        ] {
            let search = 1.0 - projected(&tables, &layout) / total;
            let p = rereferenced(
                &[truth.tau0_s, truth.f0_hz, truth.speed_m_s, truth.offset_m],
                &layout,
            );
            let exact = evaluate(&bands, &p, c, gamma).residual / strided;
            // The former search: the pair terms R(D_a − D_b) = G(0, ·).
            let shifted: f64 = tables
                .iter()
                .map(|t| {
                    let b: Complex64 = layout.iter().map(|&d| t.corr(d)).sum();
                    let mut a: f64 = layout.iter().map(|&d| t.energy(d)).sum();
                    for i in 0..layout.len() {
                        for k in 0..i {
                            let x = layout[i] - layout[k];
                            a += 2.0
                                * (t.gram(0.0, x) * Complex64::from_polar(1.0, TAU * t.fc * x)).re;
                        }
                    }
                    b.norm_sqr() / a
                })
                .sum();
            let shifted = 1.0 - shifted / total;
            println!("{layout:?}: search S {search:.6e}, exact {exact:.6e}, shift-invariant {shifted:.6e}");
            worst_shifted = worst_shifted.max((shifted - exact).abs());
            assert!(search >= 0.0, "{layout:?}: search S {search}");
            worst = worst.max((search - exact).abs());
        }
        println!("worst {worst:e}, shift-invariant {worst_shifted:e}");
        assert!(worst < 1e-3, "search and exact S differ by {worst:e}");
        // Measured: 3.1e-4 against the shift-invariant form's 3.0e-3.
        assert!(
            worst_shifted > 5.0 * worst,
            "{worst_shifted:e} against {worst:e}"
        );
    }
}
