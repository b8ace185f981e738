//! Record-level (phase-coherent) refinement of a pass-by's Doppler curve
//! (issue 15, step 4d of docs/identify.md): (f₀, V, d) refitted to the
//! record's samples, not to a track of spectral peaks.
//!
//! # Model
//!
//! The emission-time geometry of [`super::doppler`]: x(τ) = V(τ − τ₀),
//! ρ = (x² + d²)^{1/2}, t = τ + ρ/c_R, β = dt/dτ = 1 + V x/(c_R ρ). One
//! axle's harmonic m has, at the sensor, the analytic signal
//!
//! ```text
//! u_m(t) = ρ^{−1/2} β^{−5/2} e^{−γ ω_m ρ/(β c_R)} · e^{i m 2π f₀ (τ(t) − τ₀)}     (Eq 11, PHYSICS.md's moving source)
//! ```
//!
//! times a constant line amplitude (ω_m = 2π m f₀, γ the ground's loss
//! factor). Every other axle is the same signal delayed by D_n = E_1n/V
//! (it rolls over the same track and passes the same point E_1n/V later:
//! `signal::pass_by` adds exactly these copies), so harmonic m of the
//! record is z_m(t) = Σ_n u_m(t − D_n): the one-axle signal through a
//! linear, time-invariant filter whose impulse response is the layout.
//! The layout is unknown (step 4b's even layout is often an alias), so
//! the filter is: at baseband (each harmonic's band of the record's DFT,
//! sampled at its own band's rate Δt), z_m = Σ_l g_{m,l} u_m(t − l Δt),
//! free complex taps g over lags −[`LEAD_TAPS`] Δt − D/2 … D + [`LEAD_TAPS`] Δt,
//! D = [`AXLE_SPAN_M`]/V (band-limited interpolation puts a delay between
//! taps on its neighbours; the lead taps hold the interpolator's tails and
//! the error of the start's τ₀, which the taps absorb and which is
//! therefore held). The wings of the pass-by, at f_a and f_r, are then
//! followed coherently over their whole length, whatever the layout: they
//! carry f_a and f_r, hence V and f₀; the closest approach, where the
//! taps' interference moves with the frequency, carries d.
//!
//! # Estimator
//!
//! Variable projection (Golub & Pereyra, SIAM J. Numer. Anal. 10 (1973)
//! 413): for θ = (f₀, V, d) the taps are the linear least-squares
//! solution g = (CᴴC)^{−1} Cᴴy (C the lagged copies of u), and the
//! residual S(θ) = ‖y − Cg‖² is minimised by Levenberg-Marquardt with
//! Kaufman's Jacobian J_k = −P⊥ (∂_k C) g (Kaufman, BIT 15 (1975) 49; the
//! phase's derivatives from dτ/dθ = −(∂ρ/∂θ)/(c_R β), the amplitude law's
//! left out). A start off by Δf is Δf T cycles off over a wing of T s,
//! so the fit is continued over windows about the closest approach,
//! ±[`FIRST_WINDOW_S`] (at least ±2 d/V) first, doubled at each level to
//! the whole record, each level started from the last. The covariance is
//! (σ²/2)(Re JᴴJ)^{−1} with σ² = S/(N − taps − 3), the complex samples'
//! noise variance from the residual (the baseband samples are independent
//! for white noise: one per bin of band).

use std::f64::consts::TAU;

use num_complex::Complex64;

use super::doppler::{solve, Curve};
use crate::model::fft;
use crate::signal::{real_dft, Record};

/// Longest span of a vehicle's axles the taps allow for, m (the
/// campaign's vehicles span 2.9-4.9 m).
pub const AXLE_SPAN_M: f64 = 5.0;

/// Taps beyond the span at each end (the band-limited interpolator's
/// tails).
pub const LEAD_TAPS: usize = 4;

/// Half-width of the first continuation window, s (at least 2 d/V).
pub const FIRST_WINDOW_S: f64 = 2.0;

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
}

/// The bands of harmonics `orders` about m f₀ of `curve`: ±(1.4 m f₀
/// (V/c_R)/(1 − V/c_R) + max(1 Hz, 8 bins)), kept when that stays within
/// 0.45 of the gap to the nearest other order (so that no band holds a
/// neighbour's sweep) and below the Nyquist frequency.
pub fn basebands(r: &Record, curve: &Curve, c: f64, orders: &[usize]) -> Vec<Baseband> {
    let fs = r.sample_rate_hz;
    let n = r.samples.len();
    let df = fs / n as f64;
    let mach = (curve.speed_m_s / c).min(0.4);
    let spec = real_dft(&r.samples);
    let mut out = Vec::new();
    for &m in orders {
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
        let len = ((2.0 * half / df).ceil() as usize).next_power_of_two();
        let kc = (f / df).round() as isize;
        let mut buf = vec![Complex64::new(0.0, 0.0); len];
        for q in -(len as isize / 2)..(len as isize / 2) {
            let k = kc + q;
            if k <= 0 || k as usize >= spec.len() {
                continue;
            }
            buf[q.rem_euclid(len as isize) as usize] = spec[k as usize] * (2.0 / n as f64);
        }
        fft::complex_inverse(len).process(&mut buf);
        out.push(Baseband {
            order: m,
            fc_hz: kc as f64 * df,
            start_s: r.start_s,
            dt_s: n as f64 / fs / len as f64,
            y: buf,
        });
    }
    out
}


/// One baseband with the window and lags of a level.
struct Band<'a> {
    bb: &'a Baseband,
    /// Samples [j0, j1) fitted.
    j0: usize,
    j1: usize,
    /// Lags, in samples: l_lo ≤ l ≤ l_hi.
    l_lo: isize,
    l_hi: isize,
}

/// One evaluation: the residual S, Re JᴴJ and Re Jᴴr over (f₀, V, d), the
/// samples and taps counted.
struct Eval {
    residual: f64,
    normal: [[f64; 3]; 3],
    gradient: [f64; 3],
    samples: usize,
    taps: usize,
}

/// Solve the Hermitian positive system G x = b by Cholesky (G loaded by
/// 1e-12 of its mean diagonal); `g` is n × n row-major. None if not
/// positive.
fn cholesky_solve(g: &[Complex64], n: usize, rhs: &[Vec<Complex64>]) -> Option<Vec<Vec<Complex64>>> {
    let load = 1e-12 * (0..n).map(|i| g[i * n + i].re).sum::<f64>() / n as f64;
    let mut l = vec![Complex64::new(0.0, 0.0); n * n];
    for i in 0..n {
        for j in 0..=i {
            let mut s = g[i * n + j];
            if i == j {
                s += load;
            }
            for k in 0..j {
                s -= l[i * n + k] * l[j * n + k].conj();
            }
            if i == j {
                if s.re <= 0.0 || !s.re.is_finite() {
                    return None;
                }
                l[i * n + i] = Complex64::new(s.re.sqrt(), 0.0);
            } else {
                l[i * n + j] = s / l[j * n + j].re;
            }
        }
    }
    Some(
        rhs.iter()
            .map(|b| {
                let mut y = b.clone();
                for i in 0..n {
                    let mut s = y[i];
                    for k in 0..i {
                        s -= l[i * n + k] * y[k];
                    }
                    y[i] = s / l[i * n + i].re;
                }
                for i in (0..n).rev() {
                    let mut s = y[i];
                    for k in i + 1..n {
                        s -= l[k * n + i].conj() * y[k];
                    }
                    y[i] = s / l[i * n + i].re;
                }
                y
            })
            .collect(),
    )
}

/// S(θ) and its Gauss-Newton terms; None when a tap system is singular.
fn evaluate(bands: &[Band], curve: &Curve, c: f64, gamma: f64) -> Option<Eval> {
    let (tau0, f0, v, d) = (curve.tau0_s, curve.f0_hz, curve.speed_m_s, curve.offset_m);
    let mut e = Eval {
        residual: 0.0,
        normal: [[0.0; 3]; 3],
        gradient: [0.0; 3],
        samples: 0,
        taps: 0,
    };
    for band in bands {
        let bb = band.bb;
        let m = bb.order as f64;
        let w = TAU * m * f0;
        let ln_a0 = -0.5 * d.ln() - gamma * w * d / c;
        // u and its phase's derivatives on the samples the lags reach:
        // index i ↔ sample j0 − l_hi + i.
        let first = band.j0 as isize - band.l_hi;
        let count = (band.j1 - band.j0) + (band.l_hi - band.l_lo) as usize;
        let mut u = Vec::with_capacity(count);
        let mut du = Vec::with_capacity(count);
        for i in 0..count {
            let t = bb.start_s + (first + i as isize) as f64 * bb.dt_s;
            let tau = curve.emission_time(t, c);
            let x = v * (tau - tau0);
            let rho = x.hypot(d);
            let beta = 1.0 + v * x / (c * rho);
            let ln_a = -0.5 * rho.ln() - 2.5 * beta.ln() - gamma * w * rho / (beta * c) - ln_a0;
            let amp = if ln_a < -40.0 { 0.0 } else { ln_a.exp() };
            let phase = w * (tau - tau0) - TAU * bb.fc_hz * (t - bb.start_s);
            let z = Complex64::from_polar(amp, phase);
            // dτ/dθ at fixed t: −(∂ρ/∂θ at fixed τ)/(c β); θ = (f₀, V, d).
            let k = -1.0 / (c * beta);
            let dphi = [TAU * m * (tau - tau0), w * k * (x * x / (v * rho)), w * k * (d / rho)];
            u.push(z);
            du.push(dphi.map(|p| Complex64::new(0.0, p) * z));
        }
        let taps = (band.l_hi - band.l_lo + 1) as usize;
        let n = band.j1 - band.j0;
        // Column l (lag l_lo + l) at sample j0 + s is u at index s + l_hi − (l_lo + l).
        let col = |l: usize, s: usize| s + (band.l_hi - band.l_lo) as usize - l;
        let y = &bb.y[band.j0..band.j1];
        let mut g = vec![Complex64::new(0.0, 0.0); taps * taps];
        let mut b = vec![Complex64::new(0.0, 0.0); taps];
        for p in 0..taps {
            for q in p..taps {
                let s: Complex64 = (0..n).map(|s| u[col(p, s)].conj() * u[col(q, s)]).sum();
                g[p * taps + q] = s;
                g[q * taps + p] = s.conj();
            }
            b[p] = (0..n).map(|s| u[col(p, s)].conj() * y[s]).sum();
        }
        let gains = cholesky_solve(&g, taps, &[b.clone()])?.remove(0);
        // The fit, the residual, and v_k = (∂_k C) g.
        let mut r = vec![Complex64::new(0.0, 0.0); n];
        let mut vk = vec![[Complex64::new(0.0, 0.0); 3]; n];
        for s in 0..n {
            let mut fit = Complex64::new(0.0, 0.0);
            let mut dv = [Complex64::new(0.0, 0.0); 3];
            for (l, gl) in gains.iter().enumerate() {
                let i = col(l, s);
                fit += gl * u[i];
                for k in 0..3 {
                    dv[k] += gl * du[i][k];
                }
            }
            r[s] = y[s] - fit;
            vk[s] = dv;
        }
        e.residual += r.iter().map(|x| x.norm_sqr()).sum::<f64>();
        // w_k = Cᴴ v_k; H = Re(v_kᴴ v_p − w_kᴴ G⁻¹ w_p); gradient −Re(v_kᴴ r).
        let wk: Vec<Vec<Complex64>> = (0..3)
            .map(|k| {
                (0..taps)
                    .map(|l| (0..n).map(|s| u[col(l, s)].conj() * vk[s][k]).sum())
                    .collect()
            })
            .collect();
        let gw = cholesky_solve(&g, taps, &wk)?;
        for k in 0..3 {
            e.gradient[k] -= (0..n).map(|s| (vk[s][k].conj() * r[s]).re).sum::<f64>();
            for p in k..3 {
                let vv: f64 = (0..n).map(|s| (vk[s][k].conj() * vk[s][p]).re).sum();
                let proj: f64 = (0..taps).map(|l| (wk[k][l].conj() * gw[p][l]).re).sum();
                e.normal[k][p] += vv - proj;
                if p != k {
                    e.normal[p][k] += vv - proj;
                }
            }
        }
        e.samples += n;
        e.taps += taps;
    }
    Some(e)
}

/// The refined curve: (f₀, V, d) refitted, τ₀ the start's (the taps
/// absorb its error), with the σ of (τ₀, f₀, V, d) (τ₀'s the start's,
/// given), and the residual's reduction.
#[derive(Debug, Clone, PartialEq)]
pub struct Refined {
    /// The curve.
    pub curve: Curve,
    /// Standard deviations of (f₀, V, d).
    pub sigma: [f64; 3],
    /// Harmonics used.
    pub orders: Vec<usize>,
    /// Taps of every harmonic together.
    pub taps: usize,
    /// The start's residual S over the refined one, on the whole record:
    /// above 1 when the refinement explains more.
    pub gain: f64,
}

fn with(start: &Curve, p: &[f64; 3]) -> Curve {
    Curve {
        f0_hz: p[0],
        speed_m_s: p[1],
        offset_m: p[2],
        ..*start
    }
}

/// The bands' windows and lags for `curve` over ±`half` s about its
/// closest approach's arrival.
fn windows<'a>(bbs: &'a [Baseband], curve: &Curve, c: f64, half: f64) -> Vec<Band<'a>> {
    let t_c = curve.arrival_s(c);
    let span = AXLE_SPAN_M / curve.speed_m_s.max(0.1);
    bbs.iter()
        .filter_map(|bb| {
            let n = bb.y.len() as isize;
            let lead = (0.5 * span / bb.dt_s).ceil() as isize + LEAD_TAPS as isize;
            let lag = (span / bb.dt_s).ceil() as isize + LEAD_TAPS as isize;
            let at = |t: f64| ((t - bb.start_s) / bb.dt_s).round() as isize;
            let j0 = at(t_c - half).max(0);
            let j1 = at(t_c + half).min(n);
            (j1 - j0 > 2 * (lag + lead)).then_some(Band {
                bb,
                j0: j0 as usize,
                j1: j1 as usize,
                l_lo: -lead,
                l_hi: lag,
            })
        })
        .collect()
}

/// Levenberg-Marquardt on S over `bands` from `p`.
fn descend(bands: &[Band], start: &Curve, mut p: [f64; 3], c: f64, gamma: f64) -> Option<([f64; 3], Eval)> {
    let mut cur = evaluate(bands, &with(start, &p), c, gamma)?;
    let mut lambda = 1e-3;
    for _ in 0..STEPS_PER_LEVEL {
        let mut improved = false;
        for _ in 0..8 {
            // Equilibrated: the parameters' scales differ by orders of magnitude.
            let s: Vec<f64> = (0..3).map(|k| cur.normal[k][k].max(1e-300).sqrt()).collect();
            let a: Vec<Vec<f64>> = (0..3)
                .map(|i| {
                    (0..3)
                        .map(|j| cur.normal[i][j] / (s[i] * s[j]) * if i == j { 1.0 + lambda } else { 1.0 })
                        .collect()
                })
                .collect();
            let rhs: Vec<f64> = (0..3).map(|k| -cur.gradient[k] / s[k]).collect();
            let Some(step) = solve(a, rhs) else {
                lambda *= 10.0;
                continue;
            };
            let mut trial = p;
            for k in 0..3 {
                trial[k] += step[k] / s[k];
            }
            trial[1] = trial[1].clamp(0.1, 0.5 * c);
            trial[2] = trial[2].max(0.5);
            match evaluate(bands, &with(start, &trial), c, gamma) {
                Some(next) if next.residual.is_finite() && next.residual < cur.residual => {
                    let done = cur.residual - next.residual < 1e-10 * cur.residual;
                    p = trial;
                    cur = next;
                    lambda = (lambda * 0.3).max(1e-9);
                    improved = !done;
                    break;
                }
                _ => lambda *= 10.0,
            }
        }
        if !improved {
            break;
        }
    }
    Some((p, cur))
}

/// The residual S(θ) of `curve` on the bands of `orders` about `at`'s
/// harmonics over the whole record (the lags for `at`), and ‖y‖² there:
/// the objective the refinement minimises, for tests and probes.
pub fn residual(r: &Record, at: &Curve, curve: &Curve, c: f64, gamma: f64, orders: &[usize]) -> Option<(f64, f64)> {
    let bbs = basebands(r, at, c, orders);
    let bands = windows(&bbs, at, c, f64::INFINITY);
    let total = bands
        .iter()
        .map(|b| b.bb.y[b.j0..b.j1].iter().map(|y| y.norm_sqr()).sum::<f64>())
        .sum();
    Some((evaluate(&bands, curve, c, gamma)?.residual, total))
}

/// Refine `start` on the record: the bands of `orders` (those that
/// [`basebands`] keeps), continued over windows from ±max([`FIRST_WINDOW_S`],
/// 2 d/V) to the whole record. None when no band is kept or a system is
/// singular. `gamma` is the ground's loss factor.
pub fn refine(r: &Record, start: &Curve, c: f64, gamma: f64, orders: &[usize]) -> Option<Refined> {
    let bbs = basebands(r, start, c, orders);
    if bbs.is_empty() {
        return None;
    }
    let duration = r.samples.len() as f64 / r.sample_rate_hz;
    let mut p = [start.f0_hz, start.speed_m_s, start.offset_m];
    let mut half = FIRST_WINDOW_S.max(2.0 * start.offset_m / start.speed_m_s);
    loop {
        let bands = windows(&bbs, &with(start, &p), c, half);
        if !bands.is_empty() {
            p = descend(&bands, start, p, c, gamma)?.0;
        }
        if half >= duration {
            break;
        }
        half *= 2.0;
    }
    let bands = windows(&bbs, &with(start, &p), c, f64::INFINITY);
    let last = evaluate(&bands, &with(start, &p), c, gamma)?;
    let first = evaluate(&bands, start, c, gamma)?;
    let dof = last.samples as f64 - last.taps as f64 - 3.0;
    if dof < 1.0 {
        return None;
    }
    let var = last.residual / dof;
    let mut sigma = [0.0; 3];
    let a: Vec<Vec<f64>> = last.normal.iter().map(|r| r.to_vec()).collect();
    for (k, s) in sigma.iter_mut().enumerate() {
        let mut e = vec![0.0; 3];
        e[k] = 1.0;
        let col = solve(a.clone(), e)?;
        *s = (0.5 * var * col[k]).max(0.0).sqrt();
    }
    Some(Refined {
        curve: with(start, &p),
        sigma,
        orders: bands.iter().map(|b| b.bb.order).collect(),
        taps: last.taps,
        gain: first.residual / last.residual.max(1e-300),
    })
}
