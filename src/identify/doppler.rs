//! The Doppler curve of a pass-by and its least-squares fit.
//!
//! # Formula
//!
//! A source on a straight path at speed V, passing the point nearest the
//! sensor (distance d) at emission time τ₀, is at x(τ) = V (τ − τ₀),
//! ρ(τ) = (x² + d²)^{1/2}. What it emits at τ arrives at t = τ + ρ(τ)/c_R,
//! so dt/dτ = β = 1 + V x/(c_R ρ) and a line emitted at f₀ is received at
//!
//! ```text
//! f(t) = f₀ / β(τ(t)) = f₀ / (1 + (V/c_R) x/ρ)        (PHYSICS.md, moving source)
//! ```
//!
//! (the emission-time geometry `signal::pass_by` synthesises). Far before
//! and after the closest approach x/ρ → ∓1: f_a = f₀/(1 − V/c_R),
//! f_r = f₀/(1 + V/c_R), hence V = c_R (f_a − f_r)/(f_a + f_r) and
//! f₀ = 2 f_a f_r/(f_a + f_r), exactly. Through the closest approach
//! (x = 0, arrival t₀ = τ₀ + d/c_R) the slope is df/dt = −f₀ V²/(c_R d):
//! the offset d. The four parameters (τ₀, f₀, V, d) are fitted to the
//! observed frequency track by Levenberg-Marquardt (Press et al.,
//! Numerical Recipes, 3rd ed., §15.5.2), their covariance from the
//! Jacobian at the optimum scaled by the reduced χ².

use rayon::prelude::*;

/// An amplitude below e^{−40} of the closest approach's: the record-level
/// fits (steps 4d and 4e) skip the sample, nothing of the axle is left.
pub const NEGLIGIBLE: f64 = 4.248_354_255_291_589e-18;

/// Parameters of a Doppler curve.
#[derive(Debug, Clone, Copy, PartialEq)]
pub struct Curve {
    /// Emission time of the closest approach τ₀, s.
    pub tau0_s: f64,
    /// Rest frequency f₀, Hz.
    pub f0_hz: f64,
    /// Speed V, m/s.
    pub speed_m_s: f64,
    /// Offset d, m.
    pub offset_m: f64,
}

impl Curve {
    fn to_array(self) -> [f64; 4] {
        [self.tau0_s, self.f0_hz, self.speed_m_s, self.offset_m]
    }

    fn from_array(p: [f64; 4]) -> Self {
        Curve {
            tau0_s: p[0],
            f0_hz: p[1],
            speed_m_s: p[2],
            offset_m: p[3],
        }
    }

    /// The emission time τ of the wave received at `t`: the root τ < t of
    /// c (t − τ) = ρ(τ), in closed form. With T = t − τ₀ and s = τ − τ₀,
    /// c²(T − s)² = V² s² + d² is the quadratic (c² − V²) s² − 2c²T s +
    /// c²T² − d² = 0, whose smaller root is
    ///
    /// ```text
    /// s = (c²T − √Δ)/(c² − V²) = (c²T² − d²)/(c²T + √Δ),   Δ = c²V²T² + (c² − V²) d²
    /// ```
    ///
    /// the first form taken for T ≤ 0 and the second for T > 0, so that
    /// neither subtracts nearly equal numbers (one square root, against
    /// the two or three Newton steps of [`Curve::emission_time_newton`],
    /// each with a `hypot`; `signal::pass_by::emission_delay`, the form the
    /// pass-by synthesis solves too). For |V| ≥ c (no single emission
    /// time) the Newton iteration is used.
    pub fn emission_time(&self, t: f64, c: f64) -> f64 {
        crate::signal::pass_by::emission_delay(t - self.tau0_s, self.speed_m_s, self.offset_m, c)
            .map_or_else(|| self.emission_time_newton(t, c), |s| self.tau0_s + s)
    }

    /// The geometry at the emission of what is received at `t`: (τ, x, ρ,
    /// β) with x = V (τ − τ₀), ρ = (x² + d²)^{1/2} (no `hypot`: metres
    /// cannot overflow) and β = 1 + V x/(c ρ) = dt/dτ.
    #[inline]
    pub fn geometry(&self, t: f64, c: f64) -> (f64, f64, f64, f64) {
        let tau = self.emission_time(t, c);
        let x = self.speed_m_s * (tau - self.tau0_s);
        let rho = (x * x + self.offset_m * self.offset_m).sqrt();
        (tau, x, rho, 1.0 + self.speed_m_s * x / (c * rho))
    }

    /// The emission time by Newton's method on g(τ) = τ + ρ(τ)/c − t
    /// (g′ = β > 0 for V < c): the slow, obvious form, the oracle of the
    /// closed form's test and its fallback for |V| ≥ c.
    pub fn emission_time_newton(&self, t: f64, c: f64) -> f64 {
        let (v, d) = (self.speed_m_s, self.offset_m);
        // Start from the distance the source has at t − d/c (within
        // (V/c) of the answer): Newton then converges in two or three steps.
        let x0 = v * (t - d / c - self.tau0_s);
        let mut tau = t - x0.hypot(d) / c;
        for _ in 0..30 {
            let x = v * (tau - self.tau0_s);
            let rho = x.hypot(d);
            let g = tau + rho / c - t;
            let step = g / (1.0 + v * x / (c * rho));
            tau -= step;
            if step.abs() < 1e-11 * (1.0 + t.abs()) {
                break;
            }
        }
        tau
    }

    /// The received frequency's rate of change at `t`, Hz/s, by a central
    /// difference of step `h` s.
    pub fn sweep_rate(&self, t: f64, c: f64, h: f64) -> f64 {
        (self.frequency(t + h, c) - self.frequency(t - h, c)) / (2.0 * h)
    }

    /// The received frequency at `t`.
    pub fn frequency(&self, t: f64, c: f64) -> f64 {
        self.f0_hz / self.geometry(t, c).3
    }

    /// What a frame centred at `p.t_s`, `2 p.half_s` long, sees: the
    /// received frequency averaged with the weights of the Hann taper's
    /// power (5-point Gauss-Legendre rule), which removes the bias of a
    /// curved sweep to the frame's second order.
    pub fn model(&self, p: &Point, c: f64) -> f64 {
        if p.half_s <= 0.0 {
            return self.frequency(p.t_s, c);
        }
        const X: [f64; 5] = [
            -0.906_179_845_938_664,
            -0.538_469_310_105_683,
            0.0,
            0.538_469_310_105_683,
            0.906_179_845_938_664,
        ];
        const W: [f64; 5] = [
            0.236_926_885_056_189,
            0.478_628_670_499_366,
            0.568_888_888_888_889,
            0.478_628_670_499_366,
            0.236_926_885_056_189,
        ];
        let (mut num, mut den) = (0.0, 0.0);
        for (x, w) in X.iter().zip(&W) {
            let hann = (0.5 * std::f64::consts::PI * x).cos().powi(2);
            let wt = w * hann * hann;
            num += wt * self.frequency(p.t_s + x * p.half_s, c);
            den += wt;
        }
        num / den
    }

    /// The arrival time of the closest approach, s.
    pub fn arrival_s(&self, c: f64) -> f64 {
        self.tau0_s + self.offset_m / c
    }
}

/// One observation of the track: time, the fundamental's frequency and
/// its standard deviation.
#[derive(Debug, Clone, Copy, PartialEq)]
pub struct Point {
    /// Centre time of the frame, s.
    pub t_s: f64,
    /// Frequency / harmonic order, Hz.
    pub f_hz: f64,
    /// Standard deviation, Hz.
    pub sigma_hz: f64,
    /// Half the frame's length, s: the model is the frame's mean.
    pub half_s: f64,
    /// Harmonic order the point was measured on (the axles' phases
    /// differ by n times the fundamental's).
    pub order: usize,
}

/// Nodes of the frame average of the multi-axle model (midpoint rule).
const AXLE_NODES: usize = 8;

impl Curve {
    /// What a frame sees of a vehicle whose axles stand `positions` m
    /// behind the first (E_1n, first 0; `Curve` is the first axle's):
    /// every axle is the first one delayed by D_n = E_1n/V (it rolls over
    /// the same track E_1n/V later and passes the sensor E_1n/V later), so
    /// the analytic signal of harmonic m is
    /// z(t) = Σ_n ρ_n^{−1/2} e^{i m 2π f₀ τ_n(t − D_n)}, τ the emission
    /// time. A frame's spectral centroid is the mean of the instantaneous
    /// frequency weighted by |w z|² (Cohen, "Time-frequency analysis",
    /// 1995, §1.4: ⟨ω⟩ = ∫ φ′ |s|² dt), and
    /// |z|² IF = Re(Σ_n a_n f_n e^{iφ_n} z*) with f_n axle n's received
    /// frequency: the sum of the axles, each with its own retarded time and
    /// distance, interfering. One axle: [`Curve::model`].
    pub fn model_axles(&self, p: &Point, c: f64, positions: &[f64]) -> f64 {
        if positions.len() <= 1 {
            return self.model(p, c);
        }
        let v = self.speed_m_s;
        let m = p.order.max(1) as f64;
        let (mut num, mut den) = (0.0, 0.0);
        for j in 0..AXLE_NODES {
            let x = -1.0 + (2 * j + 1) as f64 / AXLE_NODES as f64;
            let hann = (0.5 * std::f64::consts::PI * x).cos().powi(2);
            let wt = if p.half_s > 0.0 { hann * hann } else { 1.0 };
            let t = p.t_s + x * p.half_s.max(0.0);
            let (mut zr, mut zi, mut fr, mut fi) = (0.0, 0.0, 0.0, 0.0);
            for e in positions {
                let delay = e / v;
                let axle = Curve {
                    tau0_s: self.tau0_s + delay,
                    ..*self
                };
                let (tau, _, rho, beta) = axle.geometry(t, c);
                let f = self.f0_hz / beta;
                let phase = m * std::f64::consts::TAU * self.f0_hz * (tau - delay);
                let a = 1.0 / rho.sqrt();
                let (s, co) = phase.sin_cos();
                zr += a * co;
                zi += a * s;
                fr += a * f * co;
                fi += a * f * s;
            }
            num += wt * (fr * zr + fi * zi);
            den += wt * (zr * zr + zi * zi);
        }
        if den > 0.0 {
            num / den
        } else {
            self.model(p, c)
        }
    }
}

/// A fitted curve with its covariance.
#[derive(Debug, Clone, PartialEq)]
pub struct Fit {
    /// The curve (of the first axle).
    pub curve: Curve,
    /// Standard deviations of (τ₀, f₀, V, d).
    pub sigma: [f64; 4],
    /// Reduced χ² of the fit.
    pub reduced_chi2: f64,
    /// Points used.
    pub points: usize,
    /// The axle positions fitted with, m (E_1n, first 0), after scaling.
    pub positions_m: Vec<f64>,
    /// The layout's scale factor and its standard deviation (1 and 0 when
    /// the layout was held).
    pub scale: (f64, f64),
}

impl Fit {
    /// Whether `p` lies within 4σ (widened by √χ²_ν) of the curve.
    pub fn keeps(&self, p: &Point, c: f64) -> bool {
        let s = self.reduced_chi2.max(1.0).sqrt();
        ((p.f_hz - self.curve.model_axles(p, c, &self.positions_m)) / p.sigma_hz).abs() <= 4.0 * s
    }
}

/// What is fitted: the curve, and the layout `base` times a scale
/// (fitted when `free_scale`).
#[derive(Debug, Clone, Copy)]
struct Problem<'a> {
    c: f64,
    base: &'a [f64],
    free_scale: bool,
}

impl Problem<'_> {
    fn dim(&self) -> usize {
        4 + self.free_scale as usize
    }

    fn positions(&self, p: &[f64]) -> Vec<f64> {
        let s = if self.free_scale { p[4] } else { 1.0 };
        self.base.iter().map(|e| e * s).collect()
    }

    fn residuals(&self, points: &[Point], p: &[f64]) -> Vec<f64> {
        let curve = Curve::from_array([p[0], p[1], p[2], p[3]]);
        let pos = self.positions(p);
        points
            .par_iter()
            .map(|q| (q.f_hz - curve.model_axles(q, self.c, &pos)) / q.sigma_hz)
            .collect()
    }

    fn chi2(&self, points: &[Point], p: &[f64]) -> f64 {
        self.residuals(points, p).iter().map(|r| r * r).sum()
    }

    /// Steps of finite differences for the Jacobian, relative to each
    /// parameter's scale.
    fn steps(&self, p: &[f64]) -> Vec<f64> {
        let mut h = vec![
            1e-4 * (1.0 + p[3] / p[2].abs().max(1e-3)),
            1e-6 * p[1].abs(),
            1e-5 * p[2].abs().max(1e-3),
            1e-5 * p[3].abs().max(1e-3),
        ];
        if self.free_scale {
            h.push(1e-5);
        }
        h
    }

    /// The normal equations JᵀWJ and JᵀW r at `p` (central differences).
    fn normal(&self, points: &[Point], p: &[f64]) -> (Vec<Vec<f64>>, Vec<f64>) {
        let n = self.dim();
        let h = self.steps(p);
        let r0 = self.residuals(points, p);
        // Central differences for one axle; forward ones for the axle
        // sum, whose model costs 8 × axles emission times per point.
        let central = self.base.len() <= 1;
        let cols: Vec<Vec<f64>> = (0..n)
            .map(|k| {
                let (mut up, mut down) = (p.to_vec(), p.to_vec());
                up[k] += h[k];
                down[k] -= h[k];
                let ru = self.residuals(points, &up);
                let (rd, span) = if central {
                    (self.residuals(points, &down), 2.0 * h[k])
                } else {
                    (r0.clone(), h[k])
                };
                // r = (f − model)/σ: J = ∂model/∂p /σ = −∂r/∂p.
                ru.iter().zip(&rd).map(|(u, d)| -(u - d) / span).collect()
            })
            .collect();
        let mut a = vec![vec![0.0; n]; n];
        let mut g = vec![0.0; n];
        for m in 0..n {
            g[m] = cols[m].iter().zip(&r0).map(|(j, r)| j * r).sum();
            for l in 0..n {
                a[m][l] = cols[m].iter().zip(&cols[l]).map(|(x, y)| x * y).sum();
            }
        }
        (a, g)
    }
}

/// A least-squares objective at one point: S and its Gauss-Newton normal
/// matrix and gradient, for [`descend_equilibrated`].
pub(super) trait GaussNewton {
    fn residual(&self) -> f64;
    fn normal(&self, i: usize, j: usize) -> f64;
    fn gradient(&self, k: usize) -> f64;
}

/// One evaluation of a record-level fit with any number of parameters
/// (steps 4e and 4f): S, Re JᴴJ, Re Jᴴr and the samples used.
#[derive(Clone)]
pub(super) struct Eval {
    pub(super) residual: f64,
    pub(super) normal: Vec<Vec<f64>>,
    pub(super) gradient: Vec<f64>,
    pub(super) samples: usize,
}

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

/// Levenberg-Marquardt (Numerical Recipes 3rd ed. §15.5.2) from `p` over
/// parameters (τ₀, f₀, V, d, …), the normal matrix equilibrated by its
/// diagonal (the scales differ by orders of magnitude), at most `steps`
/// accepted steps, each trial V held within 0.1 m/s … c/2 and d ≥ 0.5 m;
/// stops when S falls by less than 1e-10 of itself. The record-level fits'
/// descent ([`super::coherent`], [`super::axlefit`]).
pub(super) fn descend_equilibrated<E: GaussNewton>(
    mut p: Vec<f64>,
    c: f64,
    steps: usize,
    evaluate: impl Fn(&[f64]) -> E,
) -> (Vec<f64>, E) {
    let np = p.len();
    let mut cur = evaluate(&p);
    let mut lambda = 1e-3;
    for _ in 0..steps {
        let mut improved = false;
        for _ in 0..8 {
            let s: Vec<f64> = (0..np)
                .map(|k| cur.normal(k, k).max(1e-300).sqrt())
                .collect();
            let a: Vec<Vec<f64>> = (0..np)
                .map(|i| {
                    (0..np)
                        .map(|j| {
                            let x = cur.normal(i, j) / (s[i] * s[j]);
                            if i == j {
                                x * (1.0 + lambda)
                            } else {
                                x
                            }
                        })
                        .collect()
                })
                .collect();
            let rhs: Vec<f64> = (0..np).map(|k| -cur.gradient(k) / s[k]).collect();
            let Some(step) = solve(a, rhs) else {
                lambda *= 10.0;
                continue;
            };
            let mut trial = p.clone();
            for k in 0..np {
                trial[k] += step[k] / s[k];
            }
            trial[2] = trial[2].clamp(0.1, 0.5 * c);
            trial[3] = trial[3].max(0.5);
            let next = evaluate(&trial);
            if next.residual().is_finite() && next.residual() < cur.residual() {
                let done = cur.residual() - next.residual() < 1e-10 * cur.residual();
                p = trial;
                cur = next;
                lambda = (lambda * 0.3).max(1e-9);
                improved = !done;
                break;
            }
            lambda *= 10.0;
        }
        if !improved {
            break;
        }
    }
    (p, cur)
}

/// Solve the n×n system A x = b (Gaussian elimination with partial
/// pivoting); None if singular.
#[allow(clippy::needless_range_loop)]
pub(super) fn solve(mut a: Vec<Vec<f64>>, mut b: Vec<f64>) -> Option<Vec<f64>> {
    let n = b.len();
    for col in 0..n {
        let piv = (col..n).max_by(|&i, &j| a[i][col].abs().total_cmp(&a[j][col].abs()))?;
        if a[piv][col].abs() < 1e-300 {
            return None;
        }
        a.swap(col, piv);
        b.swap(col, piv);
        for row in col + 1..n {
            let f = a[row][col] / a[col][col];
            for k in col..n {
                a[row][k] -= f * a[col][k];
            }
            b[row] -= f * b[col];
        }
    }
    let mut x = vec![0.0; n];
    for row in (0..n).rev() {
        let s: f64 = (row + 1..n).map(|k| a[row][k] * x[k]).sum();
        x[row] = (b[row] - s) / a[row][row];
    }
    x.iter().all(|v| v.is_finite()).then_some(x)
}

/// Levenberg-Marquardt from `start` with one axle; V and d kept positive,
/// V below c/2.
pub fn fit(points: &[Point], start: Curve, c: f64) -> Option<Fit> {
    fit_axles(points, start, c, &[0.0], false)
}

/// Levenberg-Marquardt from `start` with the axles at `positions` m
/// behind the first ([`Curve::model_axles`]), their common scale fitted
/// too when `free_scale` (started at 1); V and d kept positive, V below
/// c/2, the scale within 0.5-2.
pub fn fit_axles(
    points: &[Point],
    start: Curve,
    c: f64,
    positions: &[f64],
    free_scale: bool,
) -> Option<Fit> {
    fit_axles_below(points, start, c, positions, free_scale, 0.5 * c)
}

/// [`fit`] with V kept below `v_max` (the start's V too).
pub fn fit_below(points: &[Point], start: Curve, c: f64, v_max: f64) -> Option<Fit> {
    let start = Curve {
        speed_m_s: start.speed_m_s.min(v_max),
        ..start
    };
    fit_axles_below(points, start, c, &[0.0], false, v_max)
}

fn fit_axles_below(
    points: &[Point],
    start: Curve,
    c: f64,
    positions: &[f64],
    free_scale: bool,
    v_max: f64,
) -> Option<Fit> {
    let pr = Problem {
        c,
        base: positions,
        free_scale: free_scale && positions.len() > 1,
    };
    let n = pr.dim();
    if points.len() < n + 2 {
        return None;
    }
    let mut p = start.to_array().to_vec();
    if pr.free_scale {
        p.push(1.0);
    }
    let mut cost = pr.chi2(points, &p);
    let mut lambda = 1e-3;
    // The axle sum's model is costly: fewer steps, a looser stop.
    let (steps, tol) = if positions.len() > 1 {
        (20, 1e-6)
    } else {
        (60, 1e-7)
    };
    for _ in 0..steps {
        let (a, g) = pr.normal(points, &p);
        let mut improved = false;
        for _ in 0..12 {
            let mut damped = a.clone();
            for (k, row) in damped.iter_mut().enumerate() {
                row[k] *= 1.0 + lambda;
            }
            let Some(dp) = solve(damped, g.clone()) else {
                lambda *= 10.0;
                continue;
            };
            let mut trial: Vec<f64> = p.iter().zip(&dp).map(|(x, d)| x + d).collect();
            trial[2] = trial[2].clamp(1e-3, v_max);
            trial[3] = trial[3].max(0.1);
            if pr.free_scale {
                trial[4] = trial[4].clamp(0.5, 2.0);
            }
            let new_cost = pr.chi2(points, &trial);
            if new_cost.is_finite() && new_cost < cost {
                let converged = (cost - new_cost) < tol * cost;
                p = trial;
                cost = new_cost;
                lambda = (lambda * 0.3).max(1e-9);
                improved = true;
                if converged {
                    return finish(points, &p, cost, &pr);
                }
                break;
            }
            lambda *= 10.0;
        }
        if !improved {
            break;
        }
    }
    finish(points, &p, cost, &pr)
}

fn finish(points: &[Point], p: &[f64], cost: f64, pr: &Problem) -> Option<Fit> {
    let n = pr.dim();
    let (a, _) = pr.normal(points, p);
    let dof = (points.len() - n) as f64;
    let reduced = cost / dof;
    let scale = reduced.max(1.0);
    let mut sigma = vec![0.0; n];
    for (k, s) in sigma.iter_mut().enumerate() {
        let mut e = vec![0.0; n];
        e[k] = 1.0;
        let col = solve(a.clone(), e)?;
        *s = (col[k] * scale).max(0.0).sqrt();
    }
    Some(Fit {
        curve: Curve::from_array([p[0], p[1], p[2], p[3]]),
        sigma: [sigma[0], sigma[1], sigma[2], sigma[3]],
        reduced_chi2: reduced,
        points: points.len(),
        positions_m: pr.positions(p),
        scale: if pr.free_scale {
            (p[4], sigma[4])
        } else {
            (1.0, 0.0)
        },
    })
}

/// The one-axle curve's sweep over `points` (sorted by time): the fitted
/// frequency at the first point less that at the last, S = f(t₁) − f(t_N)
/// (Hz, positive for a pass-by), and its standard deviation from the
/// fit's covariance (the one-axle Jacobian at `fit`, scaled by the
/// reduced χ² when above 1; delta method on S's gradient by central
/// differences).
///
/// S is what a track through the closest approach determines even when
/// V and d are not separately determined: a short track (a fine tread
/// line that the ground's loss confines to x/d within about ±0.6 of the
/// closest approach) constrains the slope f₀V²/(c_R d) and the swing
/// across it, not V and d along the valley of equal slope. A stationary
/// line has S = 0 within its σ.
pub fn sweep(points: &[Point], fit: &Fit, c: f64) -> (f64, f64) {
    let (Some(first), Some(last)) = (points.first(), points.last()) else {
        return (0.0, f64::INFINITY);
    };
    let (t1, t2) = (first.t_s, last.t_s);
    let pr = Problem {
        c,
        base: &[0.0],
        free_scale: false,
    };
    let p = fit.curve.to_array();
    let s_of = |p: &[f64]| {
        let cv = Curve::from_array([p[0], p[1], p[2], p[3]]);
        cv.frequency(t1, c) - cv.frequency(t2, c)
    };
    let h = pr.steps(&p);
    let grad: Vec<f64> = (0..4)
        .map(|k| {
            let (mut up, mut down) = (p.to_vec(), p.to_vec());
            up[k] += h[k];
            down[k] -= h[k];
            (s_of(&up) - s_of(&down)) / (2.0 * h[k])
        })
        .collect();
    let (a, _) = pr.normal(points, &p);
    let Some(x) = solve(a, grad.clone()) else {
        return (s_of(&p), f64::INFINITY);
    };
    let var: f64 = grad.iter().zip(&x).map(|(g, y)| g * y).sum();
    let sigma = (var.max(0.0) * fit.reduced_chi2.max(1.0)).sqrt();
    (s_of(&p), sigma)
}

/// Longest vehicle the wander of [`widen`] allows for, m: the spread of
/// its axles' delays is at most this over V.
pub const MAX_AXLE_SPAN_M: f64 = 10.0;

/// The track points with their σ widened for the axles' wander about the
/// one-axle curve `fit`.
///
/// A vehicle's axles are copies of one source delayed by D_n = E_1n/V, so
/// at time t the received line is the sum of copies of the Doppler curve
/// at f(t − D_n); which copy dominates a frame changes as they beat, and
/// at the nulls of the axle sum the frame's peak jumps between them (the
/// track "breaks"). The wander is f′(t) times a delay within the spread of
/// the D_n: a point's variance is modelled as σ_i² + k² f′(t_i)², k (s) the
/// effective spread of delays, one for the record. k is the root of
/// Σ_i min(r_i²/(σ_i² + k² f′_i²), 16) = N − 4 (the reduced χ² of the
/// fit made 1, each term clipped at 4σ so that the null jumps do not set
/// it), r_i the residuals of `fit`, 0 when the fit needs no widening and
/// at most [`MAX_AXLE_SPAN_M`]/V. One axle: k = 0, the points unchanged.
/// The far wings, where f′ → 0 and all copies share f_a or f_r, keep their
/// Cramér-Rao σ: the asymptotes, which carry V, regain the weight the
/// beating centre took from them. Returns the points and k.
pub fn widen(points: &[Point], fit: &Fit, c: f64) -> (Vec<Point>, f64) {
    let cv = fit.curve;
    let h = 0.01;
    let terms: Vec<(f64, f64, f64)> = points
        .iter()
        .map(|p| {
            let r = p.f_hz - cv.model(p, c);
            let slope = cv.sweep_rate(p.t_s, c, h);
            (r * r, p.sigma_hz * p.sigma_hz, slope * slope)
        })
        .collect();
    let nu = points.len() as f64 - 4.0;
    let chi2 = |k: f64| -> f64 {
        terms
            .iter()
            .map(|(r2, s2, d2)| (r2 / (s2 + k * k * d2)).min(16.0))
            .sum()
    };
    let k_max = (MAX_AXLE_SPAN_M / cv.speed_m_s.max(0.1)).min(2.0);
    let k = if nu < 1.0 || chi2(0.0) <= nu {
        0.0
    } else if chi2(k_max) >= nu {
        k_max
    } else {
        let (mut lo, mut hi) = (0.0, k_max);
        for _ in 0..40 {
            let mid = 0.5 * (lo + hi);
            if chi2(mid) > nu {
                lo = mid;
            } else {
                hi = mid;
            }
        }
        0.5 * (lo + hi)
    };
    let out = points
        .iter()
        .zip(&terms)
        .map(|(p, (_, s2, d2))| Point {
            sigma_hz: (s2 + k * k * d2).sqrt(),
            ..*p
        })
        .collect();
    (out, k)
}

/// A starting curve for [`fit`]: f₀ and V from the medians of the first
/// and last fifths of the track (f₀ = 2 f_a f_r/(f_a + f_r), V from the
/// two as if they were the asymptotes, raised by a quarter since they are
/// not quite), τ₀ where the track crosses f₀, and d the best of a
/// log-spaced ladder (1 to 1000 m) by χ².
pub fn start(points: &[Point], c: f64) -> Option<Curve> {
    let n = points.len();
    if n < 6 {
        return None;
    }
    let median = |s: &[Point]| {
        let mut v: Vec<f64> = s.iter().map(|p| p.f_hz).collect();
        v.sort_by(f64::total_cmp);
        v[v.len() / 2]
    };
    let fifth = (n / 5).max(1);
    let (fa, fr) = (median(&points[..fifth]), median(&points[n - fifth..]));
    let f0 = 2.0 * fa * fr / (fa + fr);
    let v = (1.25 * c * (fa - fr) / (fa + fr)).clamp(0.1, 0.4 * c);
    let cross = points
        .windows(2)
        .find(|w| w[0].f_hz >= f0 && w[1].f_hz < f0)
        .map_or(points[n / 2].t_s, |w| 0.5 * (w[0].t_s + w[1].t_s));
    let pr = Problem {
        c,
        base: &[0.0],
        free_scale: false,
    };
    (0..31)
        .map(|k| 10f64.powf(k as f64 * 0.1))
        .map(|d| Curve {
            tau0_s: cross - d / c,
            f0_hz: f0,
            speed_m_s: v,
            offset_m: d,
        })
        .min_by(|a, b| {
            pr.chi2(points, &a.to_array())
                .total_cmp(&pr.chi2(points, &b.to_array()))
        })
}

#[cfg(test)]
mod tests {
    use super::*;

    /// The closed-form emission time against its definition and the
    /// Newton oracle: for V/c from 0 to 0.6, offsets 0.5-80 m and arrival
    /// times from 40 s before the closest approach to 40 s after (through
    /// T = d/c, where the second form's numerator cancels to zero), the
    /// defining equation c (t − τ) = ρ(τ) holds to 1e-12 of ρ (plus c
    /// times a few ulps of |t| + |τ₀|, τ's own rounding), and τ
    /// equals Newton's within 1e-11 s (Newton's own stopping tolerance,
    /// 1e-11 (1 + |t|)). V = 0 is τ = t − d/c exactly (to 1e-12 s).
    #[test]
    fn emission_time_closed_form_and_oracle() {
        let c = 137.0;
        for ratio in [0.0, 0.01, 0.1, 0.3, 0.5, 0.6] {
            for d in [0.5, 5.0, 20.0, 80.0] {
                let cv = Curve {
                    tau0_s: 30.0,
                    f0_hz: 40.0,
                    speed_m_s: ratio * c,
                    offset_m: d,
                };
                for i in 0..=800 {
                    let t = cv.tau0_s - 40.0 + 0.1 * i as f64 + d / c * (i % 3) as f64;
                    let (tau, x, rho, beta) = cv.geometry(t, c);
                    assert!(tau < t, "{cv:?} t {t}");
                    // τ = τ₀ + s is good to a few ulps of |t| + |τ₀|: c of them
                    // is the floor.
                    let ulps = 4e-16 * c * (1.0 + t.abs() + cv.tau0_s.abs());
                    assert!(
                        ((t - tau) * c - rho).abs() < 1e-12 * rho + ulps,
                        "{cv:?} t {t}"
                    );
                    assert!((rho - x.hypot(d)).abs() < 1e-12 * rho);
                    assert!((beta - 1.0 - cv.speed_m_s * x / (c * rho)).abs() < 1e-15);
                    let newton = cv.emission_time_newton(t, c);
                    assert!(
                        (tau - newton).abs() < 1e-11 * (1.0 + t.abs()),
                        "{cv:?} t {t}"
                    );
                    if ratio == 0.0 {
                        assert!((tau - (t - d / c)).abs() < 1e-12, "{cv:?} t {t}");
                    }
                }
            }
        }
    }

    /// The curve's limits and slope are the closed forms of the module's
    /// formula block, and the fit recovers the parameters of an exact
    /// track.
    #[test]
    fn limits_slope_and_fit() {
        let c = 137.0;
        let curve = Curve {
            tau0_s: 20.0,
            f0_hz: 30.0,
            speed_m_s: 6.0,
            offset_m: 15.0,
        };
        let m = 6.0 / c;
        assert!((curve.frequency(-1e5, c) - 30.0 / (1.0 - m)).abs() < 1e-6);
        assert!((curve.frequency(1e5, c) - 30.0 / (1.0 + m)).abs() < 1e-6);
        let t0 = curve.arrival_s(c);
        assert!((curve.frequency(t0, c) - 30.0).abs() < 1e-9);
        let h = 1e-4;
        let slope = curve.sweep_rate(t0, c, h);
        let expected = -30.0 * 36.0 / (c * 15.0);
        assert!((slope / expected - 1.0).abs() < 1e-6, "{slope} {expected}");
        let points: Vec<Point> = (0..400)
            .map(|i| {
                let t = i as f64 * 0.1;
                Point {
                    t_s: t,
                    f_hz: curve.frequency(t, c),
                    sigma_hz: 0.01,
                    half_s: 0.0,
                    order: 1,
                }
            })
            .collect();
        let s = start(&points, c).unwrap();
        let f = fit(&points, s, c).unwrap();
        assert!((f.curve.speed_m_s / 6.0 - 1.0).abs() < 1e-6, "{f:?}");
        assert!((f.curve.offset_m / 15.0 - 1.0).abs() < 1e-6, "{f:?}");
        assert!((f.curve.f0_hz / 30.0 - 1.0).abs() < 1e-9, "{f:?}");
    }

    /// `widen` against its closed form: points on an exact curve (σ
    /// negligible) displaced by ±k₀ f′(t_i) alternately make every term
    /// of Σ r_i²/(k² f′_i²) equal k₀²/k², so the root of Σ = N − 4 is
    /// k = k₀ √(N/(N − 4)); the widened σ is then k |f′|. Points exactly
    /// on the curve need no widening: k = 0, the points unchanged.
    /// The sweep of a short track through the closest approach (the
    /// truck's fast pass: x/d within ±0.6) against the closed form, and its
    /// σ against the spread of 200 seeded noisy fits: S is determined to a
    /// fraction of a percent while V along the valley of equal slope is not.
    #[test]
    fn sweep_closed_form_and_monte_carlo_sigma() {
        use rand::SeedableRng;
        use rand_distr::{Distribution, Normal};
        let c = 137.0;
        let (tau0, f0, v, d) = (5.0, 318.0, 14.3, 29.9);
        let curve = Curve {
            tau0_s: tau0,
            f0_hz: f0,
            speed_m_s: v,
            offset_m: d,
        };
        // Points at emission times τ₀ ± 0.6 d/V, received at τ + ρ/c with
        // f₀/(1 + (V/c) x/ρ): the closed form, not `Curve::frequency`.
        let exact: Vec<(f64, f64)> = (0..=48)
            .map(|i| {
                let x = d * (-0.6 + 1.2 * i as f64 / 48.0);
                let rho = x.hypot(d);
                (tau0 + x / v + rho / c, f0 / (1.0 + v * x / (c * rho)))
            })
            .collect();
        let sigma = 1.0;
        let point = |(t, f): (f64, f64)| Point {
            t_s: t,
            f_hz: f,
            sigma_hz: sigma,
            half_s: 0.0,
            order: 1,
        };
        let points: Vec<Point> = exact.iter().copied().map(point).collect();
        let f = fit(&points, curve, c).unwrap();
        let (s, s_sigma) = sweep(&points, &f, c);
        let closed = exact[0].1 - exact[48].1;
        assert!((s - closed).abs() < 1e-6 * closed, "{s} {closed}");
        let mut rng = rand_chacha::ChaCha8Rng::seed_from_u64(15);
        let noise = Normal::new(0.0, sigma).unwrap();
        let (mut sum, mut sum2, mut n, mut v_big) = (0.0, 0.0, 0.0, 0);
        for _ in 0..200 {
            let noisy: Vec<Point> = exact
                .iter()
                .map(|&(t, f)| point((t, f + noise.sample(&mut rng))))
                .collect();
            if let Some(g) = fit_below(&noisy, curve, c, 0.15 * c) {
                let (si, _) = sweep(&noisy, &g, c);
                sum += si;
                sum2 += si * si;
                n += 1.0;
                v_big += ((g.curve.speed_m_s / v - 1.0).abs() > 0.02) as usize;
            }
        }
        let spread = (sum2 / n - (sum / n).powi(2)).sqrt();
        assert!(n >= 195.0, "{n} fits of 200");
        // The delta method's σ against the seeded spread: within 20% (the
        // spread of 200 samples is itself uncertain by 5%).
        assert!(
            (spread / s_sigma - 1.0).abs() < 0.2,
            "spread {spread} σ {s_sigma}"
        );
        // S/σ_S = 45 here (1 Hz on 49 points): the 5σ test 9 times over.
        assert!(closed > 40.0 * s_sigma, "S {closed} σ {s_sigma}");
        // V itself misses 2% in most of the same fits.
        assert!(v_big > 100, "V off by more than 2% in {v_big} of 200");
    }

    #[test]
    fn widen_recovers_the_wander_in_closed_form() {
        let c = 137.0;
        let curve = Curve {
            tau0_s: 10.0,
            f0_hz: 200.0,
            speed_m_s: 9.0,
            offset_m: 15.0,
        };
        let slope = |t: f64| curve.sweep_rate(t, c, 1e-4);
        let k0 = 0.2;
        let n = 60;
        let at = |i: usize, shift: f64| {
            let t = 8.0 + 4.0 * i as f64 / n as f64;
            let sign = if i % 2 == 0 { 1.0 } else { -1.0 };
            Point {
                t_s: t,
                f_hz: curve.frequency(t, c) + shift * sign * slope(t),
                sigma_hz: 1e-7,
                half_s: 0.0,
                order: 1,
            }
        };
        let fit = Fit {
            curve,
            sigma: [0.0; 4],
            reduced_chi2: 1.0,
            points: n,
            positions_m: vec![0.0],
            scale: (1.0, 0.0),
        };
        let points: Vec<Point> = (0..n).map(|i| at(i, k0)).collect();
        let (wide, k) = widen(&points, &fit, c);
        let expected = k0 * (n as f64 / (n as f64 - 4.0)).sqrt();
        assert!(
            (k / expected - 1.0).abs() < 1e-3,
            "k {k} expected {expected}"
        );
        for (p, q) in points.iter().zip(&wide) {
            let want = expected * slope(p.t_s).abs();
            assert!((q.sigma_hz / want - 1.0).abs() < 2e-3, "{q:?} {want}");
        }
        let exact: Vec<Point> = (0..n).map(|i| at(i, 0.0)).collect();
        let (same, k) = widen(&exact, &fit, c);
        assert_eq!(k, 0.0);
        assert_eq!(same, exact);
    }

    /// The axle sum's model against its limits: axles on one spot are one
    /// axle (the frame's mean over equal phases is the instantaneous
    /// frequency, here with a zero-length frame); far from the closest
    /// approach every axle is received at f_a, whatever their phases; and
    /// an independent slow oracle — the spectral centroid of a
    /// finely sampled, Hann-windowed analytic signal Σ_n ρ_n^{−1/2}
    /// e^{i m 2π f₀ τ_n}, summed bin by bin — agrees with the node rule
    /// through the closest approach to 4% of the axle sum's departure
    /// from one axle (or 2 mHz; measured 0.7-2.9% of departures of
    /// 0.2 Hz: the 8-node midpoint rule).
    #[test]
    fn axle_sum_limits_and_oracle() {
        let c = 137.0;
        let cv = Curve {
            tau0_s: 10.0,
            f0_hz: 40.0,
            speed_m_s: 6.0,
            offset_m: 10.0,
        };
        let at = |t: f64, half: f64, order: usize| Point {
            t_s: t,
            f_hz: 0.0,
            sigma_hz: 1.0,
            half_s: half,
            order,
        };
        let p = at(9.5, 0.0, 1);
        assert!((cv.model_axles(&p, c, &[0.0, 0.0, 0.0]) - cv.frequency(9.5, c)).abs() < 1e-9);
        let far = at(-1e4, 0.4, 2);
        let fa = 40.0 / (1.0 - 6.0 / c);
        assert!((cv.model_axles(&far, c, &[0.0, 0.7, 1.5]) - fa).abs() < 1e-6);
        let pos = [0.0, 0.72, 1.44, 2.16];
        for (t, order) in [(9.6, 1), (10.0, 1), (10.3, 2), (11.0, 1)] {
            let half = 0.4;
            let q = at(t, half, order);
            let model = cv.model_axles(&q, c, &pos);
            // Oracle: 4000 samples of the frame, DFT on a fine grid about
            // the line, centroid of |Z|².
            let n = 4000;
            let z: Vec<(f64, f64)> = (0..n)
                .map(|j| {
                    let x = -1.0 + (2 * j + 1) as f64 / n as f64;
                    let tt = t + x * half;
                    let w = (0.5 * std::f64::consts::PI * x).cos().powi(2);
                    let (mut re, mut im) = (0.0, 0.0);
                    for e in pos {
                        let d = e / cv.speed_m_s;
                        let axle = Curve {
                            tau0_s: cv.tau0_s + d,
                            ..cv
                        };
                        let tau = axle.emission_time(tt, c);
                        let rho = (cv.speed_m_s * (tau - axle.tau0_s)).hypot(cv.offset_m);
                        let ph = order as f64 * std::f64::consts::TAU * cv.f0_hz * (tau - d);
                        re += w * ph.cos() / rho.sqrt();
                        im += w * ph.sin() / rho.sqrt();
                    }
                    (tt, re, im)
                })
                .map(|(tt, re, im)| {
                    // Demodulate by the single axle's mean frequency × order.
                    let ph = -(order as f64) * std::f64::consts::TAU * 40.0 * tt;
                    let (s, co) = ph.sin_cos();
                    (re * co - im * s, re * s + im * co)
                })
                .collect();
            let dt = 2.0 * half / n as f64;
            let (mut num, mut den) = (0.0, 0.0);
            for k in -400..=400 {
                let df = k as f64 * 0.02;
                let (mut re, mut im) = (0.0, 0.0);
                for (j, (a, b)) in z.iter().enumerate() {
                    let ph = -std::f64::consts::TAU * df * (j as f64 * dt);
                    let (s, co) = ph.sin_cos();
                    re += a * co - b * s;
                    im += a * s + b * co;
                }
                let pw = re * re + im * im;
                num += pw * (40.0 + df / order as f64);
                den += pw;
            }
            let oracle = num / den;
            let one = cv.model(&q, c);
            let tol = (0.04 * (model - one).abs()).max(2e-3);
            assert!(
                (model - oracle).abs() < tol,
                "t {t}: model {model} oracle {oracle} one axle {one}"
            );
        }
    }
}
