//! The full-wave Green's function of a homogeneous half space (Lamb's
//! problem): vertical surface velocity at distance r from a vertical
//! harmonic point force on the surface, with the near field, the body
//! waves and the Rayleigh wave — what Eq 11 keeps only the far-field
//! Rayleigh part of.
//!
//! ```text
//! u_z(r, ω) = F/(2πμ) ∫_0^∞ k_t² ν_l(k) / F(k) · J_0(kr) k dk,      v_z = iω u_z
//! F(k) = (2k² − k_t²)² − 4k² ν_l ν_t,   ν_{l,t} = (k² − k_{l,t}²)^{1/2}
//! ```
//!
//! (the static limit is Boussinesq's (1 − σ)F/(2πμr); the Rayleigh-pole
//! residue in the far field is exactly Eq 11).
//!
//! **Loss**: every wave speed is complex, c(1 + iγ) (Eq 2's time
//! convention, e^{+iωt}), and with the density real so is every modulus,
//! μ(1 + iγ)²; k = ω/(c(1 + iγ)) has a negative imaginary part and waves
//! decay as e^{−γ k ρ/(1+γ²)}: to first order the e^{−γ k_R ρ} of Eq 11.
//!
//! **Method**: with J_0 = (H_0^(1) + H_0^(2))/2 and the integrand even in k,
//! the integral is ½∫_{−∞}^{∞} … H_0^(2)(kr) k dk, closed in the lower half
//! plane where H_0^(2) decays: minus 2πi times the residues of the zeros
//! of F enclosed (the Rayleigh pole k_p = ω/(c_R(1 + iγ)), c_R the exact
//! root, and, for Poisson ratios above about 0.32, a "leaky" zero that the
//! vertical cuts leave on the contour's sheet), plus one integral along
//! each branch cut, drawn vertically down from k_l and k_t, of the jump of
//! the integrand between the cut's two sides. The zeros are the roots of
//! the rationalised Rayleigh cubic ([`super::rayleigh_function`]), each kept if F
//! vanishes there on this sheet below the real axis. Along a cut
//! k = k_b − is, H_0^(2)(kr) falls like e^{−sr}, so the integrals converge
//! fast at every distance; they are summed by Gauss-Legendre panels in
//! t = √s (which removes the √s at the branch point) on a geometric grid
//! of s, graded down to its distance around any zero of F (on either
//! side's sheet) that lies close to a cut. Accuracy: 1e-6 relative against
//! a brute-force real-axis integral for σ = 0.25, 5e-5 (the oracle's own
//! limit) from σ = 0.2 to 0.499, and within the tolerances stated in the
//! tests against the static and far-field limits and pygrt-kit.

use std::f64::consts::{PI, TAU};

use num_complex::Complex64;

use super::ground::{complex_rayleigh_factor, Damping, Ground};
use super::hankel::h0_2;
use super::quadrature::gauss_legendre;
use super::rayleigh_function::{
    lamb_integrand, rayleigh_cubic_roots, rayleigh_cubic_roots_complex,
    rayleigh_function_derivative, rayleigh_function_terms, rayleigh_ratio,
};

/// The cut integrals' panels in s: a geometric grid from START·min(|k_b|, 1/r)
/// by factors of RATIO (t = √s makes the integrand analytic at the branch
/// point, so the grid only has to follow the scales |k_b| and 1/r). Against
/// a grid from 1e-8 by factors of 1.5: within 2e-11, σ = 0.2-0.499,
/// γ = 0-0.2, 0.1-500 Hz, 1-500 m (400 points).
const START: f64 = 1e-2;
/// See [`START`].
const RATIO: f64 = 4.0;

/// Depth of the cut integrals, in units of 1/r: H_0^(2)(kr) falls like
/// e^{−sr} along a cut, and e^{−32} = 1.3e-14 (a bound on the truncated
/// tail relative to the integrand's size near the branch point).
const CUT_DEPTH: f64 = 32.0;

/// Relative distance within which a root of the Rayleigh cubic is the
/// Rayleigh root itself, and relative size of F (against its two terms)
/// below which it vanishes on the contour's sheet: the roots are found to
/// about 1e-15 ([`rayleigh_cubic_roots`]), F at the wrong sheet's image
/// is of order one, so anything from 1e-12 to 1e-3 separates the two.
const ROOT_MATCH: f64 = 1e-9;

/// Narrowest panel, relative to its depth s0, around a zero of F next to a
/// cut: 1e-12 keeps the grading finite (about 40 halvings) when a zero
/// lies on the cut itself; a zero that close is integrable at f64 accuracy.
const GRADING_FLOOR: f64 = 1e-12;

/// √z with its cut along −i·ℝ⁺ (straight down).
fn sqrt_down(z: Complex64) -> Complex64 {
    Complex64::from_polar(1.0, PI / 4.0) * (z * Complex64::new(0.0, -1.0)).sqrt()
}

/// √z with its cut along +i·ℝ⁺ (straight up).
fn sqrt_up(z: Complex64) -> Complex64 {
    Complex64::from_polar(1.0, -PI / 4.0) * (z * Complex64::new(0.0, 1.0)).sqrt()
}

/// ν_b(k) = (k² − k_b²)^{1/2} on the sheet of the deformed contour: cuts
/// from k_b straight down and from −k_b straight up; Re ν > 0 on the real
/// axis (the radiation condition for e^{+iωt}).
fn nu(k: Complex64, k_b: Complex64) -> Complex64 {
    sqrt_down(k - k_b) * sqrt_up(k + k_b)
}

/// The full-wave Green's function of one ground.
#[derive(Debug, Clone, Copy, PartialEq)]
pub struct LambGreen {
    /// Slownesses 1/(c(1 + iγ)) for P, S and the Rayleigh pole.
    s_l: Complex64,
    s_t: Complex64,
    s_p: Complex64,
    /// The complex shear modulus μ(1 + iγ)² that goes with the complex speeds.
    mu: Complex64,
    /// Other zeros of the Rayleigh function on the contour's sheet in the
    /// lower half plane (the "leaky" roots, which exist for Poisson ratios
    /// above about 0.26), as k/ω like the slownesses: their residues are
    /// part of the closed contour as much as the Rayleigh pole's. At most
    /// four.
    leaky: [Option<Complex64>; 4],
    /// Every root ±1/√y of the Rayleigh cubic on any sheet, times s_t
    /// (k/ω): where one comes close to a branch cut the cut's quadrature
    /// is refined around it.
    zeros: [Complex64; 6],
    /// A constant-Q ground: [`Self::arrivals`] rebuilds these at each ω.
    dispersive: Option<Ground>,
}

impl LambGreen {
    /// For `ground` (its loss factor gives the complex speeds; for constant
    /// Q, those at its reference frequency here, and each ω's own in
    /// [`Self::arrivals`]).
    pub fn new(ground: &Ground) -> Self {
        match ground.damping() {
            Damping::LossFactor => {
                Self::with_damping(ground, Complex64::new(1.0, ground.loss_factor()))
            }
            Damping::ConstantQ { reference_hz, .. } => {
                Self::at_frequency(ground, TAU * reference_hz)
            }
        }
    }

    /// The constant-Q `ground` at ω (complex speeds c_l a_p(ω), c_t a_s(ω),
    /// modulus ρ (c_t a_s)²): the field of a homogeneous half space at that
    /// one frequency.
    fn at_frequency(ground: &Ground, omega: f64) -> Self {
        let (a_p, a_s) = ground.speed_factors(omega);
        if a_p == a_s {
            return LambGreen {
                dispersive: Some(*ground),
                ..Self::with_damping(ground, a_s)
            };
        }
        let (s_l, s_t) = (
            1.0 / (ground.longitudinal_speed() * a_p),
            1.0 / (ground.shear_speed() * a_s),
        );
        let y_r = (complex_rayleigh_factor(ground, omega) / a_s).powi(2);
        let (leaky, zeros) = Self::other_zeros(
            s_l,
            s_t,
            y_r,
            rayleigh_cubic_roots_complex((s_l / s_t).powi(2)),
        );
        LambGreen {
            s_l,
            s_t,
            s_p: 1.0 / (ground.shear_speed() * complex_rayleigh_factor(ground, omega)),
            mu: ground.shear_modulus_pa() * a_s * a_s,
            leaky,
            zeros,
            dispersive: Some(*ground),
        }
    }

    /// Every speed c·damp, the modulus μ·damp².
    fn with_damping(ground: &Ground, damp: Complex64) -> Self {
        let c_t = ground.shear_speed();
        let c_l = ground.longitudinal_speed();
        let c_r = rayleigh_ratio(ground.poisson_ratio()) * c_t;
        let (s_l, s_t) = (1.0 / (c_l * damp), 1.0 / (c_t * damp));
        let y_r = Complex64::new((c_r / c_t).powi(2), 0.0);
        let (leaky, zeros) =
            Self::other_zeros(s_l, s_t, y_r, rayleigh_cubic_roots((c_t / c_l).powi(2)));
        LambGreen {
            s_l,
            s_t,
            s_p: 1.0 / (c_r * damp),
            mu: ground.shear_modulus_pa() * damp * damp,
            leaky,
            zeros,
            dispersive: None,
        }
    }

    /// Which roots y of the rationalised equation (`roots`; y_r is the
    /// Rayleigh root's) are zeros of F on this sheet, below the axis
    /// (independent of ω: everything scales with it), and every root as
    /// k/ω.
    fn other_zeros(
        s_l: Complex64,
        s_t: Complex64,
        y_r: Complex64,
        roots: [Complex64; 3],
    ) -> ([Option<Complex64>; 4], [Complex64; 6]) {
        let (k_l, k_t) = (s_l, s_t);
        let kt2 = k_t * k_t;
        let f = |k: Complex64| {
            let (a2, b) = rayleigh_function_terms(k, kt2, nu(k, k_l), nu(k, k_t));
            ((a2 - b).norm(), a2.norm() + b.norm())
        };
        let mut leaky = [None; 4];
        let mut zeros = [Complex64::new(0.0, 0.0); 6];
        let mut n = 0;
        for (i, y) in roots.into_iter().enumerate() {
            zeros[2 * i] = k_t / y.sqrt();
            zeros[2 * i + 1] = -k_t / y.sqrt();
            if (y - y_r).norm() < ROOT_MATCH * y_r.norm() {
                continue;
            }
            for k in [zeros[2 * i], zeros[2 * i + 1]] {
                let (value, size) = f(k);
                if k.im < 0.0 && value <= ROOT_MATCH * size && n < 4 {
                    leaky[n] = Some(k);
                    n += 1;
                }
            }
        }
        (leaky, zeros)
    }

    /// u_z/F at (ω, r), m/N (the integral, by poles and cuts): the sum of
    /// [`Self::arrivals`].
    pub fn displacement_per_force(&self, omega: f64, r: f64) -> Complex64 {
        self.arrivals(omega, r).into_iter().sum()
    }

    /// The slownesses (s/m) of the parts [`Self::arrivals`] returns, in its
    /// order: the Rayleigh pole, each leaky zero on the sheet, the P wave's
    /// cut, the S wave's cut (Re k / ω of the pole or branch point; each
    /// part is that phase e^{−iωsr} times an envelope that varies slowly
    /// with r and ω).
    pub fn arrival_slownesses(&self) -> Vec<f64> {
        std::iter::once(self.s_p.re)
            .chain(self.leaky.iter().flatten().map(|s| s.re))
            .chain([self.s_l.re, self.s_t.re])
            .collect()
    }

    /// u_z/F at (ω, r), m/N, as its parts: the Rayleigh pole's residue, each
    /// leaky zero's, and the two branch-cut integrals (the order of
    /// [`Self::arrival_slownesses`]).
    pub fn arrivals(&self, omega: f64, r: f64) -> Vec<Complex64> {
        if let Some(g) = self.dispersive {
            let here = LambGreen {
                dispersive: None,
                ..Self::at_frequency(&g, omega)
            };
            return here.arrivals(omega, r);
        }
        let (k_l, k_t, k_p) = (self.s_l * omega, self.s_t * omega, self.s_p * omega);
        let kt2 = k_t * k_t;
        let g = |k: Complex64, nl: Complex64, nt: Complex64| lamb_integrand(k, kt2, nl, nt, 1.0);
        // A pole: −2πi · ½ k_t² ν_l k H_0^(2)(kr) / F′(k). The Rayleigh pole,
        // and the leaky roots where the contour's sheet has them.
        let residue = |k: Complex64| {
            let (nl, nt) = (nu(k, k_l), nu(k, k_t));
            let f_prime = rayleigh_function_derivative(k, kt2, nl, nt);
            Complex64::new(0.0, -PI) * kt2 * nl * k * h0_2(k * r) / f_prime
        };
        let poles = std::iter::once(residue(k_p))
            .chain(self.leaky.iter().flatten().map(|&s| residue(s * omega)));
        // Branch cuts from k_l and k_t: (−i) ∫_0^∞ [G(−ν_b) − G(ν_b)](k_b − is) ds,
        // G = ½ g k H_0^(2)(kr), ν_b changing sign across its own cut.
        let cut = |k_b: Complex64, is_l: bool| {
            let jump = |s: f64| {
                let k = k_b - Complex64::new(0.0, s);
                // Right side of the cut: arg(k − k_b) just above −π/2.
                let own = Complex64::from_polar(s.sqrt(), -PI / 4.0) * sqrt_up(k + k_b);
                let other = nu(k, if is_l { k_t } else { k_l });
                let (nl_r, nt_r) = if is_l { (own, other) } else { (other, own) };
                let (nl_l, nt_l) = if is_l { (-own, other) } else { (other, -own) };
                0.5 * k * h0_2(k * r) * (g(k, nl_l, nt_l) - g(k, nl_r, nt_r))
            };
            // Panels in t = √s over s ∈ [0, S], S = [`CUT_DEPTH`]/r, on a
            // geometric grid ([`START`], [`RATIO`]).
            let s_max = CUT_DEPTH / r;
            let mut edges = vec![0.0];
            let mut s = (START * k_b.norm()).min(START / r).max(1e-300);
            while s < s_max {
                edges.push(s);
                s *= RATIO;
            }
            edges.push(s_max);
            // A zero of F (on either side's sheet) a distance d from the cut
            // at depth s0 makes the jump nearly singular there: panels
            // graded geometrically down to width d around s0.
            for z in self.zeros {
                let k_c = z * omega;
                let (s0, d) = (k_b.im - k_c.im, (k_c.re - k_b.re).abs());
                if s0 <= 0.0 || s0 >= s_max || d >= 0.5 * s0 {
                    continue;
                }
                let d = d.max(GRADING_FLOOR * s0);
                let mut w = d;
                while w < 0.5 * s0 {
                    edges.push(s0 - w);
                    edges.push((s0 + w).min(s_max));
                    w *= 2.0;
                }
            }
            edges.sort_by(f64::total_cmp);
            edges.dedup();
            let mut total = Complex64::new(0.0, 0.0);
            for w in edges.windows(2) {
                total += gauss_legendre(|t| jump(t * t) * (2.0 * t), w[0].sqrt(), w[1].sqrt());
            }
            Complex64::new(0.0, -1.0) * total
        };
        // The loops around the cuts enter with a minus sign (the deformed
        // path runs up the left side of each cut and down its right side):
        // checked against the brute-force real-axis integral below.
        let scale = 1.0 / (2.0 * PI * self.mu);
        poles
            .chain([-cut(k_l, true), -cut(k_t, false)])
            .map(|u| u * scale)
            .collect()
    }

    /// v_z/F at (ω, r), (m/s)/N: iω u_z/F, with the sign that makes its far
    /// field Eq 11's ([`super::rayleigh::RayleighGreen`]). Zero at ω = 0.
    pub fn velocity_per_force(&self, omega: f64, r: f64) -> Complex64 {
        if omega == 0.0 {
            return Complex64::new(0.0, 0.0);
        }
        -Complex64::new(0.0, omega) * self.displacement_per_force(omega, r)
    }
}

/// The same integral by brute force along the real k axis, with the static
/// term A/k subtracted (∫ A J_0(kr) dk = A/r added back): the slow oracle
/// of [`LambGreen::displacement_per_force`], for lossy grounds (the pole
/// must be off the axis) at moderate kr.
pub fn displacement_by_real_axis(
    ground: &Ground,
    omega: f64,
    r: f64,
    points_per_unit_k: f64,
    k_max_over_kt: f64,
) -> Complex64 {
    let lg = LambGreen::new(ground);
    let (k_l, k_t) = (lg.s_l * omega, lg.s_t * omega);
    let kt2 = k_t * k_t;
    let a_static = kt2 / (2.0 * (k_l * k_l - kt2));
    let k_max = k_max_over_kt * k_t.norm();
    let n = (k_max * points_per_unit_k).ceil() as usize;
    let h = k_max / n as f64;
    let f = |x: f64| {
        if x == 0.0 {
            // lim (g − A/k)·k = −A, since g·k → 0.
            return -a_static;
        }
        let k = Complex64::new(x, 0.0);
        let (nl, nt) = ((k * k - k_l * k_l).sqrt(), (k * k - kt2).sqrt());
        let g = lamb_integrand(k, kt2, nl, nt, 1.0);
        (g - a_static / x) * h0_2(Complex64::new(x * r, 0.0)).re * x
    };
    // Simpson's rule.
    let mut sum = f(0.0) + f(k_max);
    for j in 1..n {
        sum += f(j as f64 * h) * if j % 2 == 1 { 4.0 } else { 2.0 };
    }
    (sum * h / 3.0 + a_static / r) / (2.0 * PI * lg.mu)
}

#[cfg(test)]
mod tests {
    use super::*;
    use crate::model::{RayleighGreen, RayleighSpeed};
    use std::f64::consts::TAU;

    fn sand(loss: f64) -> Ground {
        Ground::new(1800.0, 4.0e7, 0.25, loss).unwrap()
    }

    /// Poles and cuts against the brute-force real-axis integral (γ = 0.1,
    /// so that the pole is well off the axis), several frequencies and
    /// distances.
    #[test]
    fn contour_equals_real_axis_integral() {
        let g = sand(0.1);
        let lg = LambGreen::new(&g);
        for (f, r) in [(2.0, 5.0), (20.0, 3.0), (20.0, 11.8), (60.0, 2.0)] {
            let fast = lg.displacement_per_force(TAU * f, r);
            let slow = displacement_by_real_axis(&g, TAU * f, r, 4000.0 / (TAU * f / 149.0), 400.0);
            assert!(
                (fast - slow).norm() < 1e-6 * slow.norm(),
                "{f} Hz, {r} m: {fast} vs {slow}"
            );
        }
    }

    /// Above a Poisson ratio of about 0.31 the Rayleigh function has a
    /// pair of leaky zeros; one crosses the P wave's cut onto the
    /// contour's sheet near σ = 0.32–0.335 (where it passes the cut the
    /// cut's quadrature must resolve it). Poles, leaky residues and cuts
    /// against the real-axis integral from σ = 0.2 to 0.499, through the
    /// crossing, for two loss factors. (Before the leaky residues were
    /// added this was 33% out at σ = 0.45, 5 Hz, 11.8 m.)
    #[test]
    fn contour_equals_real_axis_integral_at_every_poisson_ratio() {
        let sigmas = [
            0.2, 0.26, 0.3, 0.317, 0.32, 0.325, 0.33, 0.335, 0.34, 0.4, 0.45, 0.49, 0.499,
        ];
        for sigma in sigmas {
            for loss in [0.05, 0.2] {
                let g = Ground::new(1600.0, 1.5e7, sigma, loss).unwrap();
                let lg = LambGreen::new(&g);
                for (f, r) in [(5.0, 11.8), (20.0, 1.0)] {
                    let fast = lg.displacement_per_force(TAU * f, r);
                    let slow = displacement_by_real_axis(&g, TAU * f, r, 1600.0, 80.0);
                    assert!(
                        (fast - slow).norm() < 5e-5 * slow.norm(),
                        "σ {sigma}, γ {loss}, {f} Hz, {r} m: {fast} vs {slow}"
                    );
                }
            }
        }
    }

    /// σ = 0.45 against pygrt-kit 0.18.0 (`grt greenfn`, the settings of
    /// tools/reference/full_wave.py, Q = 10 ⇔ γ = 0.05): ρ = 1600 kg/m³,
    /// μ = 1.5e7 Pa, 5 Hz.
    #[test]
    fn high_poisson_ratio_matches_pygrt() {
        let g = Ground::new(1600.0, 1.5e7, 0.45, 0.05).unwrap();
        let lg = LambGreen::new(&g);
        for (r, reference) in [
            (11.8, Complex64::new(1.581e-10, -5.442e-10)),
            (1.0, Complex64::new(-5.016e-9, 2.795e-9)),
        ] {
            let u = lg.displacement_per_force(TAU * 5.0, r);
            assert!(
                (u - reference).norm() < 2e-3 * reference.norm(),
                "{r} m: {u} vs pygrt-kit {reference}"
            );
        }
    }

    /// Static limit: Boussinesq's (1 − σ)F/(2πμr) at k r ≪ 1.
    #[test]
    fn static_limit_is_boussinesq() {
        let g = sand(0.05);
        let lg = LambGreen::new(&g);
        for r in [1.0, 11.8, 100.0] {
            let u = lg.displacement_per_force(TAU * 1e-3, r);
            // With the complex modulus μ(1 + iγ)² that the complex speeds imply.
            let b = (1.0 - 0.25) / (2.0 * PI * 4.0e7 * (1.0 + 0.05f64.powi(2)) * r);
            assert!(
                (u.norm() / b - 1.0).abs() < 1e-3,
                "r = {r}: {} vs {b}",
                u.norm()
            );
        }
    }

    /// Far field: the full wave tends to Eq 11 (exact c_R): within 2% once
    /// k_R ρ > 60, in magnitude and phase, for a weakly lossy ground. (With
    /// γ = 0.05 the P and S waves, attenuated less over the same distance
    /// than the slower Rayleigh wave, beat with it by several per cent:
    /// physics that Eq 11 leaves out.)
    #[test]
    fn far_field_is_eq11() {
        for loss in [0.0, 0.001] {
            let g = sand(loss);
            let lg = LambGreen::new(&g);
            let r11 = RayleighGreen::new(&g, RayleighSpeed::Exact);
            for (f, r) in [(200.0, 11.8), (100.0, 30.0), (50.0, 100.0), (30.0, 100.0)] {
                let k_r = r11.k_r(TAU * f);
                assert!(k_r * r > 60.0);
                let full = lg.velocity_per_force(TAU * f, r);
                let eq11 = r11.velocity_per_force(TAU * f, r);
                assert!(
                    (full / eq11 - 1.0).norm() < 0.02,
                    "γ {loss}, {f} Hz, {r} m: ratio {}",
                    full / eq11
                );
            }
        }
    }
}
