//! Unit phasors on a uniform frequency grid: e^{i c ω_k}, ω_k = k Δω, for
//! k = 0, 1, 2, … by one complex multiplication per bin instead of a sine
//! and a cosine. The product drifts by about one ulp per step, so every
//! [`ANCHOR`] bins the phasor is recomputed exactly; the error stays at
//! about 1e-14 plus what rounding the angle itself costs (an ulp of the
//! angle: 1e-13 at 500 rad), far under any tolerance in seisig.
//!
//! The anchors' sine and cosine are [`unit()`]'s ([`sin_cos_lanes`]): one
//! sequence of IEEE operations, the same for one angle or four, so that a
//! sweep's four-lane kernel ([`crate::sweep`]) computes each anchor bit for
//! bit as the scalar path does, four at a time in a vector, where libm's
//! `sin_cos` is one angle a call (it was a sixth of a sweep's time).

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

/// |angle| up to which [`sin_cos_lanes`] reduces by its own Cody-Waite
/// step (n·π/2 with |n| < 2^20, so that n times π/2's leading 33 bits is
/// exact); beyond it, and for NaN or infinity, libm's `sin_cos`.
pub const REDUCED_BELOW: f64 = 1.0e6;

/// Whether [`sin_cos_lanes`] reduces x itself (false for NaN and ±∞).
#[inline(always)]
fn reduced(x: f64) -> bool {
    x.abs() < REDUCED_BELOW
}

/// e^{i·angle} = cos + i sin by [`sin_cos_lanes`] (one lane).
#[inline]
pub fn unit(angle: f64) -> Complex64 {
    let (s, c) = sin_cos_lanes([angle]);
    Complex64::new(c[0], s[0])
}

/// (sin x, cos x) of every lane, as musl's `sin` and `cos` compute them for
/// |x| < [`REDUCED_BELOW`] (fdlibm's medium-range reduction x = nπ/2 + r,
/// r carried as r + y, π/2 in 33 + 53 bits; fdlibm's kernels `__sin` and
/// `__cos` on [−π/4, π/4]; the quadrant n mod 4 by bit operations), without
/// branches, so that four lanes compile to vector instructions; other lanes
/// by libm. Each lane's numbers depend only on its own x, whatever N: the
/// same for a lane of four as for one angle alone (no fused multiply-add:
/// Rust never contracts a·b + c). Within 1 ulp of the true values plus
/// 1e-20 absolute (the reduction's π/2 to 86 bits), tested against libm.
#[inline(always)]
#[allow(clippy::excessive_precision)] // fdlibm's constants as it prints them
pub fn sin_cos_lanes<const N: usize>(x: [f64; N]) -> ([f64; N], [f64; N]) {
    // fdlibm's constants (e_rem_pio2.c, k_sin.c, k_cos.c).
    const INV_PIO2: f64 = std::f64::consts::FRAC_2_PI;
    const PIO2_1: f64 = 1.57079632673412561417e+00; // first 33 bits of π/2
    const PIO2_1T: f64 = 6.07710050650619224932e-11; // π/2 − PIO2_1
    const S: [f64; 6] = [
        -1.66666666666666324348e-01,
        8.33333333332248946124e-03,
        -1.98412698298579493134e-04,
        2.75573137070700676789e-06,
        -2.50507602534068634195e-08,
        1.58969099521155010221e-10,
    ];
    const C: [f64; 6] = [
        4.16666666666666019037e-02,
        -1.38888888888741095749e-03,
        2.48015872894767294178e-05,
        -2.75573143513906633035e-07,
        2.08757232129817482790e-09,
        -1.13596475577881948265e-11,
    ];
    // Round to nearest by 1.5·2^52: its low mantissa bits are n mod 2^k.
    const TO_INT: f64 = 6755399441055744.0;
    let mut sin = [0.0; N];
    let mut cos = [0.0; N];
    let mut far = false;
    for l in 0..N {
        let x = x[l];
        far |= !reduced(x);
        let shifted = x * INV_PIO2 + TO_INT;
        let n = shifted - TO_INT;
        let quadrant = shifted.to_bits();
        // x − n·PIO2_1 is exact (n < 2^20, Sterbenz); the tail in (r, y).
        let t = x - n * PIO2_1;
        let w = n * PIO2_1T;
        let r = t - w;
        let y = (t - r) - w;
        let z = r * r;
        // __sin(r, y, 1)
        let v = z * r;
        let p = S[1] + z * (S[2] + z * (S[3] + z * (S[4] + z * S[5])));
        let s = r - ((z * (0.5 * y - v * p) - y) - v * S[0]);
        // __cos(r, y)
        let w2 = z * z;
        let q = z * (C[0] + z * (C[1] + z * C[2])) + w2 * w2 * (C[3] + z * (C[4] + z * C[5]));
        let hz = 0.5 * z;
        let one_hz = 1.0 - hz;
        let c = one_hz + (((1.0 - one_hz) - hz) + (z * q - r * y));
        // Quadrant n mod 4: (s, c), (c, −s), (−s, −c), (−c, s).
        let swap = 0u64.wrapping_sub(quadrant & 1);
        let (s_bits, c_bits) = (s.to_bits(), c.to_bits());
        let sin_bits = (s_bits & !swap) | (c_bits & swap);
        let cos_bits = (c_bits & !swap) | (s_bits & swap);
        sin[l] = f64::from_bits(sin_bits ^ ((quadrant & 2) << 62));
        cos[l] = f64::from_bits(cos_bits ^ ((quadrant.wrapping_add(1) & 2) << 62));
    }
    if far {
        beyond_reduction(&x, &mut sin, &mut cos);
    }
    (sin, cos)
}

/// libm's sine and cosine in the lanes [`sin_cos_lanes`] does not reduce.
/// Not inlined: LLVM takes `sin` and `cos` for pure functions and, inlined,
/// computed them in every lane and selected (a libm call per lane and anchor).
#[cold]
#[inline(never)]
fn beyond_reduction<const N: usize>(x: &[f64; N], sin: &mut [f64; N], cos: &mut [f64; N]) {
    for l in 0..N {
        if !reduced(x[l]) {
            (sin[l], cos[l]) = x[l].sin_cos();
        }
    }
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
        let mut p = unit(angle_step * (block * ANCHOR) as f64);
        for o in chunk {
            *o += p;
            p *= step;
        }
    }
}

/// [`accumulate`] for every c of `cs` in turn, the same numbers bit for bit
/// (each bin adds its phasors in the order of `cs`), bin by bin: the
/// recurrences of different c do not wait for each other, so they overlap
/// in the processor, where one c after another each product waits for the
/// one before (a sweep's axle sum: 7 axles, 2001 bins).
pub fn accumulate_many(cs: &[f64], d_omega: f64, out: &mut [Complex64]) {
    /// Most c held in registers' reach; more go one at a time.
    const MAX_INTERLEAVED: usize = 16;
    let n = cs.len();
    if n > MAX_INTERLEAVED {
        for &c in cs {
            accumulate(c, d_omega, out);
        }
        return;
    }
    let zero = Complex64::new(0.0, 0.0);
    let mut angle_step = [0.0; MAX_INTERLEAVED];
    let mut step = [zero; MAX_INTERLEAVED];
    let mut p = [zero; MAX_INTERLEAVED];
    for (j, &c) in cs.iter().enumerate() {
        angle_step[j] = c * d_omega;
        step[j] = Complex64::from_polar(1.0, angle_step[j]);
    }
    let (angle_step, step, p) = (&angle_step[..n], &step[..n], &mut p[..n]);
    for (block, chunk) in out.chunks_mut(ANCHOR).enumerate() {
        for (pj, a) in p.iter_mut().zip(angle_step) {
            *pj = unit(a * (block * ANCHOR) as f64);
        }
        for o in chunk {
            let mut sum = *o;
            for (pj, sj) in p.iter_mut().zip(step) {
                sum += *pj;
                *pj *= sj;
            }
            *o = sum;
        }
    }
}

impl Iterator for Phasors {
    type Item = Complex64;

    #[inline]
    fn next(&mut self) -> Option<Complex64> {
        let out = if self.k % ANCHOR == 0 {
            unit(self.angle_step * self.k as f64)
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

    /// Angles for the sine tests: random over 12 decades of size, both
    /// signs, next to multiples of π/2 (the reduction's cancellation),
    /// the limits of the own reduction, and the special values.
    fn test_angles() -> Vec<f64> {
        use rand::{Rng, SeedableRng};
        let mut rng = rand_chacha::ChaCha8Rng::seed_from_u64(7);
        let mut rand = || rng.gen::<f64>();
        let mut xs = Vec::new();
        for _ in 0..200_000 {
            let (u, v) = (rand(), rand());
            let x = 10f64.powf(-6.0 + 12.0 * u);
            xs.push(if v < 0.5 { -x } else { x });
        }
        for n in (1..2000).chain([12_345, 99_999, 636_619]) {
            let at = n as f64 * std::f64::consts::FRAC_PI_2;
            for d in [-1e-9, -1e-13, 0.0, 1e-13, 1e-9] {
                xs.push(at + d);
                xs.push(-at - d);
            }
        }
        xs.extend([
            0.0,
            -0.0,
            1e-300,
            REDUCED_BELOW * (1.0 - 1e-16),
            REDUCED_BELOW,
            3e7,
        ]);
        xs.extend([f64::NAN, f64::INFINITY, f64::NEG_INFINITY]);
        xs
    }

    /// At most one ulp from libm's (correctly rounded) values, or 1e-20
    /// (the reduction's π/2 to 86 bits) where that is more; libm itself
    /// beyond [`REDUCED_BELOW`] and for NaN and infinity.
    #[test]
    fn sin_cos_is_libm_s_to_an_ulp() {
        let mut worst = 0.0f64;
        for x in test_angles() {
            let (s, c) = sin_cos_lanes([x]);
            let (s, c) = (s[0], c[0]);
            let (ls, lc) = x.sin_cos();
            if !reduced(x) {
                assert!(
                    s.to_bits() == ls.to_bits() && c.to_bits() == lc.to_bits(),
                    "{x}"
                );
                continue;
            }
            for (got, want) in [(s, ls), (c, lc)] {
                // libm's ulp there (at least the reduction's 1e-20).
                let ulp = (f64::from_bits(want.abs().to_bits() + 1) - want.abs()).max(1e-20);
                let err = (got - want).abs() / ulp;
                worst = worst.max(err);
                assert!(err <= 1.0, "x = {x:e}: {got:e} against libm's {want:e}");
            }
            assert!((s * s + c * c - 1.0).abs() < 4.0 * f64::EPSILON);
        }
        assert!(worst > 0.0, "never differs from libm: not tested");
    }

    /// Four lanes give each angle the bits one lane gives it.
    #[test]
    fn four_lanes_are_one_lane_bit_for_bit() {
        let xs = test_angles();
        for chunk in xs.chunks_exact(4) {
            let x: [f64; 4] = chunk.try_into().unwrap();
            let (s4, c4) = sin_cos_lanes(x);
            for l in 0..4 {
                let (s1, c1) = sin_cos_lanes([x[l]]);
                assert_eq!(s4[l].to_bits(), s1[0].to_bits(), "{}", x[l]);
                assert_eq!(c4[l].to_bits(), c1[0].to_bits(), "{}", x[l]);
            }
        }
    }

    #[test]
    fn accumulate_equals_iterator() {
        let mut out = vec![Complex64::new(1.0, 0.0); 1000];
        accumulate(0.37, 0.628, &mut out);
        for (o, p) in out.iter().zip(Phasors::new(0.37, 0.628)) {
            assert!((o - 1.0 - p).norm() < 1e-14);
        }
    }

    /// Bin by bin equals one c after another, bit for bit (and past the
    /// interleaving limit, where it is the same loop).
    #[test]
    fn accumulate_many_equals_accumulate_in_turn() {
        for n in [0, 1, 7, 16, 17] {
            let cs: Vec<f64> = (0..n).map(|j| -0.37 * j as f64 / 3.9).collect();
            let mut one_by_one = vec![Complex64::new(0.0, 0.0); 2001];
            for &c in &cs {
                accumulate(c, 0.628, &mut one_by_one);
            }
            let mut together = vec![Complex64::new(0.0, 0.0); 2001];
            accumulate_many(&cs, 0.628, &mut together);
            assert!(
                one_by_one
                    .iter()
                    .zip(&together)
                    .all(|(a, b)| a.re.to_bits() == b.re.to_bits()
                        && a.im.to_bits() == b.im.to_bits()),
                "{n} phasors"
            );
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
