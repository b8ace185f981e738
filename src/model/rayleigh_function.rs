//! The Rayleigh function F, its derivative F′, the integrand of Lamb's
//! problem built on it, and the roots of the rationalised Rayleigh
//! equation (a cubic): the one home of these formulas, shared by Eq 11
//! ([`super::rayleigh`]), Lamb's full wave field ([`super::lamb`]), the
//! ground's exact Rayleigh speed ([`super::ground`]) and the layered
//! ground's half-space kernel and dispersion band ([`super::layered`]).
//!
//! # Formula
//!
//! ```text
//! F(k)  = (2k² − k_t²)² − 4k² ν_l ν_t,      ν_{l,t} = (k² − k_{l,t}²)^{1/2}
//! F′(k) = 8k(2k² − k_t²) − 8k ν_l ν_t − 4k³ (ν_t/ν_l + ν_l/ν_t)
//! K(k)  = k_t² ν_l / F(k)                    (Lamb: u_z = F/(2πμ) ∫ K J_0(kr) k dk)
//! y³ − 8y² + (24 − 16q)y − 16(1 − q) = 0,   y = (c/c_t)², q = (c_t/c_l)²
//! ```
//!
//! F and F′ are Eq 11's (paper, with PHYSICS.md "Eq 11"); K is the kernel
//! of Lamb's problem for a vertical point force on a half space (Lamb
//! 1904; Aki & Richards 2002, *Quantitative Seismology*, 2nd ed., §7.4);
//! the cubic is F = 0 squared free of its roots (Viktorov 1967, *Rayleigh
//! and Lamb Waves*, ch. 1), whose root in (0, 1) is (c_R/c_t)².
//!
//! Glossary: k wavenumber (or, every term being homogeneous in k, the
//! slowness k/ω), k_l and k_t the P and S wavenumbers, ν_l, ν_t the
//! vertical wavenumbers. The branch of each ν is the caller's (real and
//! positive for Eq 11, the deformed contour's sheet in [`super::lamb`], the
//! principal branch in the layered kernel), so the functions here take
//! the ν's as arguments.
//!
//! Every function is generic over [`Scalar`] (f64 and Complex64), written
//! once in the operation order every caller used before, so its results
//! are the same to the bit.

use std::ops::{Add, Div, Mul, Sub};

use num_complex::Complex64;

/// Arithmetic that the formulas need: f64 (elastic, real wavenumbers) and
/// Complex64 (lossy grounds, complex wavenumbers).
pub trait Scalar:
    Copy
    + Add<Output = Self>
    + Sub<Output = Self>
    + Mul<Output = Self>
    + Div<Output = Self>
    + Mul<f64, Output = Self>
    + Sub<f64, Output = Self>
    + Add<f64, Output = Self>
{
}

impl<T> Scalar for T where
    T: Copy
        + Add<Output = T>
        + Sub<Output = T>
        + Mul<Output = T>
        + Div<Output = T>
        + Mul<f64, Output = T>
        + Sub<f64, Output = T>
        + Add<f64, Output = T>
{
}

/// The two terms of F(k): ((2k² − k_t²)², 4k² ν_l ν_t), whose difference
/// is F (their sizes tell how well F = 0 is resolved).
pub fn rayleigh_function_terms<T: Scalar>(k: T, kt2: T, nu_l: T, nu_t: T) -> (T, T) {
    let a = k * 2.0 * k - kt2;
    (a * a, k * 4.0 * k * nu_l * nu_t)
}

/// F(k) = (2k² − k_t²)² − 4k² ν_l ν_t (Eq 11), `kt2` = k_t².
pub fn rayleigh_function<T: Scalar>(k: T, kt2: T, nu_l: T, nu_t: T) -> T {
    let (a2, b) = rayleigh_function_terms(k, kt2, nu_l, nu_t);
    a2 - b
}

/// F′(k) = 8k(2k² − k_t²) − 8k ν_l ν_t − 4k³ (ν_t/ν_l + ν_l/ν_t) (Eq 11),
/// `kt2` = k_t²: the derivative of [`rayleigh_function`] when ν_{l,t} are
/// (k² − k_{l,t}²)^{1/2} on any one branch.
pub fn rayleigh_function_derivative<T: Scalar>(k: T, kt2: T, nu_l: T, nu_t: T) -> T {
    k * 8.0 * (k * 2.0 * k - kt2)
        - k * 8.0 * nu_l * nu_t
        - k * 4.0 * k * k * (nu_t / nu_l + nu_l / nu_t)
}

/// F′(k) for real k > k_t > k_l (in wavenumbers, or in slownesses: it is
/// homogeneous of degree 3), ν_{l,t} real and positive: Eq 11's F′(k_R).
pub fn determinant_derivative(k: f64, k_l: f64, k_t: f64) -> f64 {
    let nu_l = (k * k - k_l * k_l).sqrt();
    let nu_t = (k * k - k_t * k_t).sqrt();
    rayleigh_function_derivative(k, k_t * k_t, nu_l, nu_t)
}

/// F(k) for real k > k_t > k_l, ν_{l,t} real and positive.
pub fn determinant(k: f64, k_l: f64, k_t: f64) -> f64 {
    let nu_l = (k * k - k_l * k_l).sqrt();
    let nu_t = (k * k - k_t * k_t).sqrt();
    rayleigh_function(k, k_t * k_t, nu_l, nu_t)
}

/// Lamb's integrand K(k) = k_t² ν_l / (F(k) · d): with d = 1.0 the kernel
/// of u_z = F/(2πμ) ∫ K J_0(kr) k dk; with d = 2πμ the whole kernel per
/// unit force, as the layered code compares it with its layer system.
pub fn lamb_integrand<T: Scalar + Mul<D, Output = T>, D>(
    k: T,
    kt2: T,
    nu_l: T,
    nu_t: T,
    d: D,
) -> T {
    kt2 * nu_l / (rayleigh_function(k, kt2, nu_l, nu_t) * d)
}

/// The Rayleigh cubic y³ − 8y² + (24 − 16q)y − 16(1 − q) at y, q = (c_t/c_l)²,
/// by Horner's rule on those coefficients.
pub fn rayleigh_cubic<T: Scalar>(y: T, q: f64) -> T {
    ((y - 8.0) * y + (24.0 - 16.0 * q)) * y - 16.0 * (1.0 - q)
}

/// The same cubic with 24 and −16q added one after the other, the order in
/// which [`rayleigh_ratio`] has always tested its sign: the bisection ends
/// on the rounding of this sum, and the Horner form above would move c_R
/// by an ulp for about a third of all σ (measured on a 1e-4 grid of σ;
/// e.g. σ = 0.3), changing every number downstream in its last digit.
fn rayleigh_cubic_sequential(x: f64, q: f64) -> f64 {
    ((x - 8.0) * x + 24.0 - 16.0 * q) * x - 16.0 * (1.0 - q)
}

/// Halvings of [0, 1] in [`rayleigh_ratio`]: 2^−60 < 1e-18, below half an
/// ulp of any x in (0.3, 1) where the root lies, so the bisection ends on
/// the last bit of an f64 (a bound, not a measurement).
const RATIO_BISECTIONS: usize = 60;

/// c_R/c_t for Poisson ratio σ: the square root of the one root in (0, 1)
/// of the Rayleigh cubic ([`rayleigh_cubic`]) with q = (1 − 2σ)/(2(1 − σ)), by bisection
/// (the cubic is −16(1 − q) < 0 at 0 and +1 at 1 for every −1 < σ < 1/2).
pub fn rayleigh_ratio(poisson_ratio: f64) -> f64 {
    let q2 = (1.0 - 2.0 * poisson_ratio) / (2.0 * (1.0 - poisson_ratio));
    let (mut lo, mut hi) = (0.0_f64, 1.0_f64);
    for _ in 0..RATIO_BISECTIONS {
        let mid = 0.5 * (lo + hi);
        if rayleigh_cubic_sequential(mid, q2) < 0.0 {
            lo = mid;
        } else {
            hi = mid;
        }
    }
    (0.5 * (lo + hi)).sqrt()
}

/// Iteration cap of [`rayleigh_cubic_roots`]: Durand-Kerner converges
/// quadratically once near the roots, in some 10-20 steps from its start
/// for every q of a physical ground; 500 only guards against a stall.
const CUBIC_MAX_ITERATIONS: usize = 500;

/// Relative change of every root at which [`rayleigh_cubic_roots`] stops:
/// a few ulps (f64's epsilon is 2.2e-16).
const CUBIC_TOLERANCE: f64 = 1e-15;

/// All three roots y = (c/c_t)² of [`rayleigh_cubic`], complex, by
/// Durand-Kerner from the standard start (0.4 + 0.9i)^{1,2,3}.
pub fn rayleigh_cubic_roots(q: f64) -> [Complex64; 3] {
    durand_kerner(|y| rayleigh_cubic(y, q))
}

/// The same roots for a complex q = (c_t/c_l)² (P and S speeds with
/// different complex factors: constant Q with Q_p ≠ Q_s), the cubic's
/// coefficients complex.
pub fn rayleigh_cubic_roots_complex(q: Complex64) -> [Complex64; 3] {
    durand_kerner(|y| rayleigh_cubic_complex(y, q))
}

/// [`rayleigh_cubic`] with a complex q.
pub fn rayleigh_cubic_complex(y: Complex64, q: Complex64) -> Complex64 {
    ((y - 8.0) * y + (24.0 - 16.0 * q)) * y - 16.0 * (1.0 - q)
}

/// The three roots of the monic cubic `p`, by Durand-Kerner from the
/// standard start (0.4 + 0.9i)^{1,2,3}.
fn durand_kerner(p: impl Fn(Complex64) -> Complex64) -> [Complex64; 3] {
    let start = Complex64::new(0.4, 0.9);
    let mut z = [start, start.powu(2), start.powu(3)];
    for _ in 0..CUBIC_MAX_ITERATIONS {
        let prev = z;
        for i in 0..3 {
            let mut d = Complex64::new(1.0, 0.0);
            for j in 0..3 {
                if j != i {
                    d *= z[i] - z[j];
                }
            }
            z[i] -= p(z[i]) / d;
        }
        if (0..3).all(|i| (z[i] - prev[i]).norm() < CUBIC_TOLERANCE * (1.0 + z[i].norm())) {
            break;
        }
    }
    z
}

#[cfg(test)]
mod tests {
    use super::*;

    /// F′ is the derivative of F (central difference), in real and in
    /// complex arithmetic, with ν on the principal branch.
    #[test]
    fn derivative_is_the_derivative() {
        let (kl, kt) = (1.0 / 258.2, 1.0 / 149.1);
        let f = |k: f64| {
            let (nl, nt) = ((k * k - kl * kl).sqrt(), (k * k - kt * kt).sqrt());
            rayleigh_function(k, kt * kt, nl, nt)
        };
        let k = 1.2 * kt;
        let (nl, nt) = ((k * k - kl * kl).sqrt(), (k * k - kt * kt).sqrt());
        let h = 1e-6 * k;
        let numeric = (f(k + h) - f(k - h)) / (2.0 * h);
        let exact = rayleigh_function_derivative(k, kt * kt, nl, nt);
        assert!((numeric - exact).abs() < 1e-6 * exact.abs());
        let c = |x: f64| Complex64::new(x, 0.0);
        let z = rayleigh_function_derivative(c(k), c(kt * kt), c(nl), c(nt));
        assert_eq!(z, c(exact));
    }

    /// The real root of the cubic is among the complex ones, and every
    /// root solves the cubic.
    #[test]
    fn cubic_roots_include_the_rayleigh_root() {
        for sigma in [0.0, 0.25, 0.33, 0.45] {
            let q = (1.0 - 2.0 * sigma) / (2.0 * (1.0 - sigma));
            let x = rayleigh_ratio(sigma).powi(2);
            let roots = rayleigh_cubic_roots(q);
            assert!(roots.iter().any(|y| (y - x).norm() < 1e-12), "σ {sigma}");
            for y in roots {
                assert!(rayleigh_cubic(y, q).norm() < 1e-12, "σ {sigma}: {y}");
            }
        }
    }
}
