//! Unit phasors on a uniform frequency grid: e^{i c ω_k}, ω_k = k Δω, for
//! k = 0, 1, 2, … by one complex multiplication per bin instead of a sine
//! and a cosine. The product drifts by about one ulp per step, so every
//! [`ANCHOR`] bins the phasor is recomputed exactly; the error stays at
//! about 1e-14 plus what rounding the angle itself costs (an ulp of the
//! angle: 1e-13 at 500 rad), far under any tolerance in seisig.

use num_complex::Complex64;

/// Bins between exact recomputations.
pub const ANCHOR: usize = 32;

/// Iterator over e^{i c ω_k}.
#[derive(Debug, Clone)]
pub struct Phasors {
    angle_step: f64,
    step: Complex64,
    current: Complex64,
    k: usize,
}

impl Phasors {
    /// e^{i c k Δω} for k = 0, 1, …
    pub fn new(c: f64, d_omega: f64) -> Self {
        let angle_step = c * d_omega;
        Phasors {
            angle_step,
            step: Complex64::from_polar(1.0, angle_step),
            current: Complex64::new(1.0, 0.0),
            k: 0,
        }
    }
}

/// Add e^{i c ω_k} to `out[k]` for every k (a tight loop: the block of
/// [`ANCHOR`] products between exact anchors has no branch).
pub fn accumulate(c: f64, d_omega: f64, out: &mut [Complex64]) {
    let angle_step = c * d_omega;
    let step = Complex64::from_polar(1.0, angle_step);
    for (block, chunk) in out.chunks_mut(ANCHOR).enumerate() {
        let mut p = Complex64::from_polar(1.0, angle_step * (block * ANCHOR) as f64);
        for o in chunk {
            *o += p;
            p *= step;
        }
    }
}

impl Iterator for Phasors {
    type Item = Complex64;

    #[inline]
    fn next(&mut self) -> Option<Complex64> {
        let out = if self.k % ANCHOR == 0 {
            Complex64::from_polar(1.0, self.angle_step * self.k as f64)
        } else {
            self.current * self.step
        };
        self.current = out;
        self.k += 1;
        Some(out)
    }
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn accumulate_equals_iterator() {
        let mut out = vec![Complex64::new(1.0, 0.0); 1000];
        accumulate(0.37, 0.628, &mut out);
        for (o, p) in out.iter().zip(Phasors::new(0.37, 0.628)) {
            assert!((o - 1.0 - p).norm() < 1e-14);
        }
    }

    #[test]
    fn matches_direct_evaluation() {
        for c in [0.0, 0.0417, -3.99 / 3.9, 11.8 / 137.2, 1234.5] {
            let dw = std::f64::consts::TAU * 0.1;
            for (k, p) in Phasors::new(c, dw).take(20_001).enumerate() {
                let angle = c * dw * k as f64;
                let exact = Complex64::from_polar(1.0, angle);
                // The reference itself is only as good as its rounded angle.
                let tol = 1e-14 + 4.0 * f64::EPSILON * angle.abs();
                assert!((p - exact).norm() < tol, "c = {c}, k = {k}: {p} vs {exact}");
            }
        }
    }
}
