//! The axle layout from the modulation of the harmonics across a pass-by.
//!
//! # Method
//!
//! Every axle is the first one delayed by D_n = E_1n/V (it rolls over the
//! same track E_1n/V later), so harmonic m of the record is the first
//! axle's times the axle sum evaluated at the received frequency
//! m f₀/β(t) (PHYSICS.md, Eq 10 with the moving source's β):
//!
//! ```text
//! |H_m(t)| = |Σ_n e^{−2πi ν E_1n}|,   ν = m/(a β(t))   (1/m, a = V/f₀)
//! ```
//!
//! The Doppler sweep moves ν across ±V/c_R of m/a, and the harmonics
//! m = 1, 2, 4, … sample the comb at other ν: the observed line
//! amplitudes, divided by the first axle's smooth law along the fitted
//! curve (ρ^{−1/2} e^{−γ ω ρ/c_R} β^{−5/2}, Eq 11 and PHYSICS.md's moving
//! source) and by a free constant per harmonic, are compared in log
//! amplitude with |H| of a layout of N evenly spaced axles E apart
//! (N = 2 … [`MAX_AXLES`], E on a 1 cm grid over 0.5-5 m), and the layout
//! of least squared misfit is kept when it beats a single axle by an
//! F-ratio of [`F_MIN`]. Its uncertainty is from the misfit's curvature in
//! E (the Gauss-Newton σ of a one-parameter least-squares fit, scaled by
//! the residual variance). E and E ± a/m give nearly the same phases on
//! harmonic m: with one harmonic the spacing is determined modulo the
//! pitch, a limit of the data, not of the method.

use super::doppler::Curve;

/// Most axles of a layout searched.
pub const MAX_AXLES: usize = 8;

/// A layout is taken when its misfit is below a single axle's by this
/// ratio (the squared log-amplitude residuals, per degree of freedom).
pub const F_MIN: f64 = 2.0;

/// |H| is floored at this fraction of N in log amplitude (the frames
/// average over a null; the points at a null are those kept at
/// [`super::POINT_SNR`] above the noise).
const NULL_FLOOR: f64 = 0.15;

/// An estimated layout.
#[derive(Debug, Clone, PartialEq, serde::Serialize)]
pub struct Layout {
    /// Number of axles.
    pub axles: usize,
    /// The (dominant) spacing, m.
    pub spacing_m: f64,
    /// One standard deviation of the spacing, m.
    pub spacing_sigma_m: f64,
    /// Misfit of the layout over that of a single axle.
    pub misfit_ratio: f64,
}

impl Layout {
    /// Axle positions behind the first, m.
    pub fn positions_m(&self) -> Vec<f64> {
        (0..self.axles).map(|n| n as f64 * self.spacing_m).collect()
    }
}

/// One observed line amplitude: (order m, ν = m/(a β), y = ln A − smooth law).
type Sample = (usize, f64, f64);

/// The samples of `amps` ((order, [(t, A)])) along `curve`.
fn samples(amps: &[(usize, Vec<(f64, f64)>)], curve: &Curve, c: f64, gamma: f64) -> Vec<Sample> {
    let a = curve.speed_m_s / curve.f0_hz;
    let mut out = Vec::new();
    for (order, pts) in amps {
        for &(t, amp) in pts {
            if amp.is_nan() || amp <= 0.0 {
                continue;
            }
            let tau = curve.emission_time(t, c);
            let x = curve.speed_m_s * (tau - curve.tau0_s);
            let rho = x.hypot(curve.offset_m);
            let beta = 1.0 + curve.speed_m_s * x / (c * rho);
            let w = std::f64::consts::TAU * *order as f64 * curve.f0_hz / beta;
            let law = -0.5 * rho.ln() - gamma * w * rho / c - 2.5 * beta.ln();
            out.push((*order, *order as f64 / (a * beta), amp.ln() - law));
        }
    }
    out
}

/// For spacing `e`: the misfit of every N = 1 … [`MAX_AXLES`] (index
/// N − 1), the squared residuals of `s` about ln|H(ν; N, e)| plus a
/// constant per order. |H| = |sin(πNνE)/sin(πνE)| (the geometric series of
/// the module's block), sin(Nx) by the recurrence
/// sin((N+1)x) = 2 cos x sin(Nx) − sin((N−1)x).
fn misfits(s: &[Sample], orders: &[usize], e: f64) -> [f64; MAX_AXLES] {
    // Per order and N: Σ r, Σ r², count.
    let mut acc = vec![[(0.0f64, 0.0f64); MAX_AXLES]; orders.len()];
    let mut count = vec![0.0f64; orders.len()];
    for x in s {
        let o = orders.partition_point(|&m| m < x.0);
        count[o] += 1.0;
        let arg = std::f64::consts::PI * x.1 * e;
        let (s1, c1) = arg.sin_cos();
        let (mut prev, mut cur) = (0.0, s1);
        for n in 1..=MAX_AXLES {
            let h = if s1.abs() < 1e-12 {
                1.0
            } else {
                (cur / (n as f64 * s1)).abs()
            };
            let r = x.2 - h.max(NULL_FLOOR).ln();
            let a = &mut acc[o][n - 1];
            a.0 += r;
            a.1 += r * r;
            (prev, cur) = (cur, 2.0 * c1 * cur - prev);
        }
    }
    let mut out = [0.0; MAX_AXLES];
    for (a, n) in acc.iter().zip(&count) {
        if *n > 0.0 {
            for (k, v) in out.iter_mut().enumerate() {
                *v += a[k].1 - a[k].0 * a[k].0 / n;
            }
        }
    }
    out
}

/// The misfit of `n` axles `e` apart.
fn misfit(s: &[Sample], orders: &[usize], n: usize, e: f64) -> f64 {
    misfits(s, orders, e)[n - 1]
}

/// The layout that best explains the amplitudes `amps` along `curve`, if
/// one beats a single axle by [`F_MIN`]. `gamma` is the ground's loss factor.
pub fn estimate(
    amps: &[(usize, Vec<(f64, f64)>)],
    curve: &Curve,
    c: f64,
    gamma: f64,
) -> Option<Layout> {
    let s = samples(amps, curve, c, gamma);
    let mut orders: Vec<usize> = s.iter().map(|x| x.0).collect();
    orders.dedup();
    orders.sort_unstable();
    orders.dedup();
    let dof = s.len() as f64 - orders.len() as f64 - 2.0;
    if dof < 4.0 {
        return None;
    }
    let single = misfit(&s, &orders, 1, 1.0);
    let mut best: Option<(usize, f64, f64)> = None;
    for k in 50..=500 {
        let e = k as f64 * 0.01;
        for (i, &m) in misfits(&s, &orders, e).iter().enumerate().skip(1) {
            if best.is_none_or(|b| m < b.2) {
                best = Some((i + 1, e, m));
            }
        }
    }
    let (n, e, m) = best?;
    let ratio = (single / (s.len() as f64 - orders.len() as f64)) / (m / dof);
    if ratio < F_MIN {
        return None;
    }
    // Refine E by a parabola through the misfit at ±1 mm, σ from its
    // curvature: σ² = 2 s²/M″, s² = M/dof.
    let h = 1e-3;
    let (l, r) = (misfit(&s, &orders, n, e - h), misfit(&s, &orders, n, e + h));
    let curv = (l - 2.0 * m + r) / (h * h);
    let (e, sigma) = if curv > 0.0 {
        let shift = (0.5 * h * (l - r) / (l - 2.0 * m + r)).clamp(-0.005, 0.005);
        (e + shift, (2.0 * (m / dof) / curv).sqrt())
    } else {
        (e, 0.01)
    };
    Some(Layout {
        axles: n,
        spacing_m: e,
        spacing_sigma_m: sigma.max(1e-3),
        misfit_ratio: ratio,
    })
}

#[cfg(test)]
mod tests {
    use super::*;

    /// Amplitudes made from the formula of the module's block for five
    /// axles 0.72 m apart (a = 0.14 m, V = 6.5 m/s, d = 10 m, no loss)
    /// give back N = 5 and E = 0.72 m (or its alias E ± a/m is not
    /// preferred, with harmonics 1 and 2 both sampled).
    #[test]
    fn recovers_an_even_layout() {
        let c = 137.0;
        let curve = Curve {
            tau0_s: 10.0,
            f0_hz: 6.5 / 0.14,
            speed_m_s: 6.5,
            offset_m: 10.0,
        };
        let amps: Vec<(usize, Vec<(f64, f64)>)> = [1usize, 2]
            .iter()
            .map(|&m| {
                let pts = (0..200)
                    .map(|i| {
                        let t = 2.0 + 0.08 * i as f64;
                        let tau = curve.emission_time(t, c);
                        let x = 6.5 * (tau - 10.0);
                        let rho = x.hypot(10.0);
                        let beta = 1.0 + 6.5 * x / (c * rho);
                        let nu = m as f64 / (0.14 * beta);
                        let (mut re, mut im) = (0.0, 0.0);
                        for k in 0..5 {
                            let (s, co) = (std::f64::consts::TAU * nu * 0.72 * k as f64).sin_cos();
                            re += co;
                            im += s;
                        }
                        let a = re.hypot(im).max(0.75) * rho.powf(-0.5) * beta.powf(-2.5);
                        (t, a)
                    })
                    .collect();
                (m, pts)
            })
            .collect();
        let l = estimate(&amps, &curve, c, 0.0).expect("a layout");
        assert_eq!(l.axles, 5, "{l:?}");
        assert!((l.spacing_m - 0.72).abs() < 0.01, "{l:?}");
    }
}
