//! Four peaks-only sweep cases at once, one per lane of a 4-wide vector of
//! f64 (AVX2's `f64x4`): four speeds at the same range and loss factor, so
//! the same speed-independent stages (quarter car and Green's function).
//!
//! Every lane performs exactly the scalar path's IEEE operations in the
//! same order ([`crate::sweep::velocity_magnitudes`]: z_r by Eq 2's closed
//! form, the axle sum of Eq 10, the products of Eqs 7, 10, 11, |v_z|):
//! additions, subtractions, multiplications, divisions and square roots are
//! correctly rounded in both, and no product is fused with a sum (Rust never
//! contracts a·b + c, and only `avx2` is enabled, not `fma`), so every number
//! is the scalar path's bit for bit. Where the scalar path branches, a lane
//! takes the same branch: near the resonance and the even harmonics (rare
//! bins) Eq 2 by the scalar pulse-by-pulse form for that lane
//! (`WholePulses::special`), the exact phasor anchors every [`ANCHOR`] bins
//! by the phasors' own sine and cosine ([`sin_cos_lanes`]), four lanes at
//! once. The vector type is a plain `[f64; 4]` whose loops LLVM compiles to
//! ymm instructions inside [`kernel_avx2`], but for the square root, which
//! it would turn into a branch and a scalar root per lane: that is an AVX
//! intrinsic ([`Ops`]). Without AVX2 (or off
//! x86-64) the sweep uses the scalar path, which stays the oracle the tests
//! compare with (and the kernel's portable build too).

use num_complex::Complex64;

use crate::model::phasor::{sin_cos_lanes, ANCHOR};
use crate::model::pipeline::{magnitude, FixedStages};
use crate::model::track_input::{WholePulses, RESONANCE_BAND, SERIES_FROM};

/// Cases computed together.
pub const LANES: usize = 4;

/// Most axles the kernel interleaves (more: the scalar path).
pub(crate) const MAX_AXLES: usize = 16;

/// Whether the sweep computes four cases at once: on x86-64 with AVX2, unless
/// the environment sets `SEISIG_NO_SIMD` (the scalar path, for comparisons).
pub(crate) fn available() -> bool {
    #[cfg(target_arch = "x86_64")]
    {
        static ON: std::sync::OnceLock<bool> = std::sync::OnceLock::new();
        *ON.get_or_init(|| {
            std::arch::is_x86_feature_detected!("avx2")
                && std::env::var_os("SEISIG_NO_SIMD").is_none()
        })
    }
    #[cfg(not(target_arch = "x86_64"))]
    {
        false
    }
}

/// One f64 per lane.
#[derive(Clone, Copy, Debug)]
struct F4([f64; LANES]);

impl F4 {
    #[inline(always)]
    fn splat(x: f64) -> Self {
        F4([x; LANES])
    }

    #[inline(always)]
    fn from_fn(f: impl FnMut(usize) -> f64) -> Self {
        F4(std::array::from_fn(f))
    }

    #[inline(always)]
    fn abs(self) -> Self {
        F4::from_fn(|l| self.0[l].abs())
    }
}

macro_rules! lanewise {
    ($trait:ident, $f:ident, $op:tt) => {
        impl std::ops::$trait for F4 {
            type Output = F4;
            #[inline(always)]
            fn $f(self, o: F4) -> F4 {
                F4([
                    self.0[0] $op o.0[0],
                    self.0[1] $op o.0[1],
                    self.0[2] $op o.0[2],
                    self.0[3] $op o.0[3],
                ])
            }
        }
    };
}
lanewise!(Add, add, +);
lanewise!(Sub, sub, -);
lanewise!(Mul, mul, *);
lanewise!(Div, div, /);

impl std::ops::Neg for F4 {
    type Output = F4;
    #[inline(always)]
    fn neg(self) -> F4 {
        F4::from_fn(|l| -self.0[l])
    }
}

/// The lane operation that LLVM, left to itself, turns back into one
/// branch and one scalar root per lane: the square root. [`Portable`] in
/// plain Rust, [`Avx2`] by AVX's instruction (the same IEEE operation).
trait Ops {
    /// √x per lane, correctly rounded.
    fn sqrt(x: F4) -> F4;
}

/// [`Ops`] in plain Rust, for any target.
struct Portable;

impl Ops for Portable {
    #[inline(always)]
    fn sqrt(x: F4) -> F4 {
        F4::from_fn(|l| x.0[l].sqrt())
    }
}

/// [`Ops`] by AVX's `vsqrtpd`: used only inside [`kernel_avx2`].
#[cfg(target_arch = "x86_64")]
struct Avx2;

#[cfg(target_arch = "x86_64")]
impl Ops for Avx2 {
    #[inline(always)]
    fn sqrt(x: F4) -> F4 {
        use std::arch::x86_64::*;
        // SAFETY: only called from kernel_avx2, run where AVX2 is present;
        // the load and the store are of [f64; 4].
        unsafe {
            let mut out = [0.0; LANES];
            _mm256_storeu_pd(
                out.as_mut_ptr(),
                _mm256_sqrt_pd(_mm256_loadu_pd(x.0.as_ptr())),
            );
            F4(out)
        }
    }
}

/// One complex number per lane, with num-complex's operations.
#[derive(Clone, Copy, Debug)]
struct C4 {
    re: F4,
    im: F4,
}

impl C4 {
    const ZERO: C4 = C4 {
        re: F4([0.0; LANES]),
        im: F4([0.0; LANES]),
    };

    #[inline(always)]
    fn splat(c: Complex64) -> Self {
        C4 {
            re: F4::splat(c.re),
            im: F4::splat(c.im),
        }
    }

    #[inline(always)]
    fn from_fn(mut f: impl FnMut(usize) -> Complex64) -> Self {
        let c: [Complex64; LANES] = std::array::from_fn(&mut f);
        C4 {
            re: F4::from_fn(|l| c[l].re),
            im: F4::from_fn(|l| c[l].im),
        }
    }

    #[inline(always)]
    fn lane(&self, l: usize) -> Complex64 {
        Complex64::new(self.re.0[l], self.im.0[l])
    }

    #[inline(always)]
    fn set(&mut self, l: usize, c: Complex64) {
        self.re.0[l] = c.re;
        self.im.0[l] = c.im;
    }

    /// `Complex * f64` (and `f64 * Complex`): each part times r.
    #[inline(always)]
    fn scale(self, r: F4) -> C4 {
        C4 {
            re: self.re * r,
            im: self.im * r,
        }
    }
}

impl std::ops::Add for C4 {
    type Output = C4;
    #[inline(always)]
    fn add(self, o: C4) -> C4 {
        C4 {
            re: self.re + o.re,
            im: self.im + o.im,
        }
    }
}

impl std::ops::Mul for C4 {
    type Output = C4;
    /// num-complex's product: (ac − bd) + i(ad + bc).
    #[inline(always)]
    fn mul(self, o: C4) -> C4 {
        C4 {
            re: self.re * o.re - self.im * o.im,
            im: self.re * o.im + self.im * o.re,
        }
    }
}

/// e^{i c_l ω_k} per lane, as [`crate::model::phasor::Phasors`] computes
/// it: exact at k = 0, ANCHOR, 2·ANCHOR, …, one product by e^{i c Δω} a bin
/// in between.
#[derive(Clone, Copy)]
struct PhasorLanes {
    angle_step: [f64; LANES],
    step: C4,
}

impl PhasorLanes {
    fn new(c: [f64; LANES], d_omega: f64) -> Self {
        let angle_step = c.map(|c| c * d_omega);
        PhasorLanes {
            angle_step,
            step: C4::from_fn(|l| Complex64::from_polar(1.0, angle_step[l])),
        }
    }

    /// The exact phasor at bin k ([`crate::model::phasor::unit`]'s, the
    /// four lanes at once).
    #[inline(always)]
    fn anchor(&self, k: usize) -> C4 {
        let (sin, cos) = sin_cos_lanes(self.angle_step.map(|a| a * k as f64));
        C4 {
            re: F4(cos),
            im: F4(sin),
        }
    }
}

/// What the kernel computes |v_z| from.
pub(crate) struct Inputs<'a> {
    /// Each lane's Eq 2 ([`crate::model::TrackInput::whole_pulses`]).
    pub plans: &'a [WholePulses; LANES],
    /// `delays[j][l]` = −E_1j/V_l of axle j in lane l.
    pub delays: &'a [[f64; LANES]],
    /// The grid's spacing Δf, Hz.
    pub df_hz: f64,
    /// The speed-independent stages, the same for every lane.
    pub fixed: &'a FixedStages,
}

/// Per lane: whether every number was finite, and the largest |v_z|
/// (max(0, |v_z|…), as [`crate::peaks::largest_and_finite`] folds it).
pub(crate) type Lanes = ([bool; LANES], [f64; LANES]);

/// |v_z| of four cases into `outs` (each already of the grid's length).
/// Returns per lane whether every number was finite; where not, the
/// caller recomputes that lane by the scalar path.
pub(crate) fn velocity_magnitudes(input: &Inputs, outs: &mut [Vec<f64>; LANES]) -> Lanes {
    assert!(
        input.delays.len() <= MAX_AXLES,
        "more axles than the kernel holds"
    );
    for o in outs.iter() {
        assert_eq!(o.len(), input.fixed.green.len(), "output of another grid");
    }
    #[cfg(target_arch = "x86_64")]
    if std::arch::is_x86_feature_detected!("avx2") {
        // SAFETY: AVX2 is present, checked just above.
        return unsafe { kernel_avx2(input, outs) };
    }
    kernel::<Portable>(input, outs)
}

/// [`kernel`] compiled for AVX2 (4 lanes a ymm register).
///
/// # Safety
/// The processor must support AVX2.
#[cfg(target_arch = "x86_64")]
#[target_feature(enable = "avx2")]
unsafe fn kernel_avx2(input: &Inputs, outs: &mut [Vec<f64>; LANES]) -> Lanes {
    kernel::<Avx2>(input, outs)
}

/// The four-lane computation, block by block of [`ANCHOR`] bins: Eq 2's
/// closed form ([`crate::model::TrackInput::transform_grid_into`]), the axle
/// sum ([`crate::model::phasor::accumulate_many`]), the products and |v_z|
/// ([`crate::sweep::velocity_magnitudes`]), each in the scalar order.
#[inline(always)]
fn kernel<S: Ops>(input: &Inputs, outs: &mut [Vec<f64>; LANES]) -> Lanes {
    let Inputs {
        plans,
        delays,
        df_hz,
        fixed,
    } = *input;
    let n = fixed.green.len();
    // As the scalar path has them: 2π Δf for Eq 2, τ Δf for the axles (the
    // same number).
    let d_omega_track = 2.0 * std::f64::consts::PI * df_hz;
    let d_omega_axles = std::f64::consts::TAU * df_hz;
    let lane = |f: fn(&WholePulses) -> f64| F4::from_fn(|l| f(&plans[l]));
    let big_omega = lane(|p| p.big_omega);
    let band = lane(|p| RESONANCE_BAND * p.big_omega);
    let z_max = lane(|p| p.z_max);
    let (edge_sin, edge_cos) = (lane(|p| p.edge_sin), lane(|p| p.edge_cos));
    let (edge_lambda, edge_mu) = (lane(|p| p.edge_lambda), lane(|p| p.edge_mu));
    let ph = |f: fn(&WholePulses) -> f64| {
        PhasorLanes::new(std::array::from_fn(|l| f(&plans[l])), d_omega_track)
    };
    let (centre_ph, quarter_ph, m_quarter_ph, edge_ph) = (
        ph(|p| p.centre),
        ph(|p| p.quarter),
        ph(|p| p.m_quarter),
        ph(|p| p.half_window),
    );
    let n_axles = delays.len();
    let mut axle_ph = [PhasorLanes::new([0.0; LANES], 0.0); MAX_AXLES];
    for (a, d) in axle_ph.iter_mut().zip(delays) {
        *a = PhasorLanes::new(*d, d_omega_axles);
    }
    let axle_ph = &axle_ph[..n_axles];
    let one = F4::splat(1.0);
    let mut not_finite = F4::splat(0.0);
    let mut largest = F4::splat(0.0);
    let mut z = [C4::ZERO; ANCHOR];
    let mut axles = [C4::ZERO; ANCHOR];
    let mut p = [C4::ZERO; MAX_AXLES];
    for k0 in (0..n).step_by(ANCHOR) {
        let len = ANCHOR.min(n - k0);
        // Eq 2 as (Ω Σ + W)/q (`WholePulses::value`), times z_max.
        let (mut centre, mut quarter, mut m_quarter, mut edge) = (
            centre_ph.anchor(k0),
            quarter_ph.anchor(k0),
            m_quarter_ph.anchor(k0),
            edge_ph.anchor(k0),
        );
        for (i, zi) in z[..len].iter_mut().enumerate() {
            let omega = d_omega_track * (k0 + i) as f64;
            let w = F4::splat(omega);
            let (below, above) = (big_omega - w, big_omega + w);
            let q = below * above;
            let r2 = one / (q * quarter.im);
            let g = big_omega * (m_quarter.im * r2);
            let u = w * edge_sin;
            let a = edge_cos * edge.re + u * edge.im;
            let b = edge_cos * edge.im - u * edge.re;
            let wv = C4 {
                re: edge_lambda * a,
                im: edge_mu * b,
            };
            let inv_q = quarter.im * r2;
            let mut zz = centre.scale(g) + wv.scale(inv_q);
            // Off resonance and off the even harmonics in every lane (NaN
            // compares false: the scalar function then decides).
            let (off, s1) = (below.abs(), quarter.im.abs());
            let plain: [bool; LANES] =
                std::array::from_fn(|l| off.0[l] > band.0[l] && s1.0[l] > SERIES_FROM);
            if plain != [true; LANES] {
                for l in (0..LANES).filter(|&l| !plain[l]) {
                    zz.set(l, plans[l].special(omega));
                }
            }
            *zi = zz.scale(z_max);
            centre = centre * centre_ph.step;
            quarter = quarter * quarter_ph.step;
            m_quarter = m_quarter * m_quarter_ph.step;
            edge = edge * edge_ph.step;
        }
        // Eq 10: Σ_n e^{−iωE_1n/V}, the axles' phasors side by side.
        for (pj, a) in p.iter_mut().zip(axle_ph) {
            *pj = a.anchor(k0);
        }
        for ai in &mut axles[..len] {
            let mut sum = C4::ZERO;
            for (pj, a) in p.iter_mut().zip(axle_ph) {
                sum = sum + *pj;
                *pj = *pj * a.step;
            }
            *ai = sum;
        }
        // v_z = ((2K_t(Z − 1) · z_r) · axle sum) · G, and |v_z|.
        for i in 0..len {
            let k = k0 + i;
            let h = C4::splat(fixed.axle_force_per_input[k]);
            let g = C4::splat(fixed.green[k]);
            let zz = z[i];
            let force_axle = h * zz;
            let force_vehicle = force_axle * axles[i];
            let v = force_vehicle * g;
            let zero = F4::splat(0.0);
            not_finite = not_finite
                + ((zz.re + zz.im + force_axle.re + force_axle.im) * zero
                    + (force_vehicle.re + force_vehicle.im + v.re + v.im) * zero);
            // `magnitude`: the root of the sum of squares where neither
            // part is tiny or huge, else the scalar function.
            let mut root = S::sqrt(v.re * v.re + v.im * v.im);
            let m = F4::from_fn(|l| v.re.0[l].abs().max(v.im.0[l].abs()));
            let usual: [bool; LANES] = std::array::from_fn(|l| m.0[l] > 1e-150 && m.0[l] < 1e150);
            if usual != [true; LANES] {
                root = F4::from_fn(|l| magnitude(v.lane(l)));
            }
            for (l, out) in outs.iter_mut().enumerate() {
                out[k] = root.0[l];
            }
            largest = F4::from_fn(|l| {
                if root.0[l] > largest.0[l] {
                    root.0[l]
                } else {
                    largest.0[l]
                }
            });
        }
    }
    (std::array::from_fn(|l| not_finite.0[l] == 0.0), largest.0)
}

/// [`kernel`] as compiled for any x86-64 (SSE2) or other target, for the
/// tests to compare with the AVX2 build and the scalar path.
#[cfg(test)]
pub(crate) fn kernel_without_avx2(input: &Inputs, outs: &mut [Vec<f64>; LANES]) -> Lanes {
    kernel::<Portable>(input, outs)
}
