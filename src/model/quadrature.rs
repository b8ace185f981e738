//! Quadrature rules shared by the wave-field integrals.

use num_complex::Complex64;

/// Gauss-Legendre nodes and weights on [−1, 1], 16 points.
const GL16: [(f64, f64); 8] = [
    (0.095_012_509_837_637_44, 0.189_450_610_455_068_5),
    (0.281_603_550_779_258_9, 0.182_603_415_044_923_6),
    (0.458_016_777_657_227_4, 0.169_156_519_395_002_5),
    (0.617_876_244_402_643_7, 0.149_595_988_816_576_7),
    (0.755_404_408_355_003, 0.124_628_971_255_533_9),
    (0.865_631_202_387_831_7, 0.095_158_511_682_492_78),
    (0.944_575_023_073_232_6, 0.062_253_523_938_647_89),
    (0.989_400_934_991_649_9, 0.027_152_459_411_754_1),
];

/// The 16-point Gauss-Legendre rule's nodes on [a, b] and their weights
/// (including the half width), in the order [`gauss_legendre`] sums them.
pub fn gauss_legendre_nodes(a: f64, b: f64) -> [(f64, f64); 16] {
    let (mid, half) = (0.5 * (a + b), 0.5 * (b - a));
    let mut out = [(0.0, 0.0); 16];
    for (i, &(x, w)) in GL16.iter().enumerate() {
        out[2 * i] = (mid - half * x, w * half);
        out[2 * i + 1] = (mid + half * x, w * half);
    }
    out
}

/// ∫_a^b f by the 16-point Gauss-Legendre rule (one panel).
pub fn gauss_legendre(mut f: impl FnMut(f64) -> Complex64, a: f64, b: f64) -> Complex64 {
    let (mid, half) = (0.5 * (a + b), 0.5 * (b - a));
    let mut sum = Complex64::new(0.0, 0.0);
    for &(x, w) in &GL16 {
        sum += (f(mid - half * x) + f(mid + half * x)) * w;
    }
    sum * half
}

/// ∫_a^b f by 16-point Gauss-Legendre panels of equal width whose nodes
/// are about `step` apart (zero if b ≤ a).
pub fn gauss_legendre_panels(
    mut f: impl FnMut(f64) -> Complex64,
    a: f64,
    b: f64,
    step: f64,
) -> Complex64 {
    if b <= a {
        return Complex64::new(0.0, 0.0);
    }
    let panels = ((b - a) / (16.0 * step)).ceil().max(1.0) as usize;
    let h = (b - a) / panels as f64;
    (0..panels)
        .map(|p| gauss_legendre(&mut f, a + p as f64 * h, a + (p + 1) as f64 * h))
        .sum()
}

#[cfg(test)]
mod tests {
    use super::*;

    /// Exact for polynomials up to degree 31 (here x^31 on [0, 1]: 1/32),
    /// and the panels for an oscillation: ∫_0^{10} e^{ix} dx = −i(e^{10i} − 1).
    #[test]
    fn rules_integrate_exactly_where_they_should() {
        let p = gauss_legendre(|x| Complex64::new(x.powi(31), 0.0), 0.0, 1.0);
        assert!((p.re - 1.0 / 32.0).abs() < 1e-15, "{p}");
        let got = gauss_legendre_panels(|x| Complex64::from_polar(1.0, x), 0.0, 10.0, 0.5);
        let exact = Complex64::new(0.0, -1.0) * (Complex64::from_polar(1.0, 10.0) - 1.0);
        assert!((got - exact).norm() < 1e-13, "{got} vs {exact}");
    }
}
