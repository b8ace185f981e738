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
//! takes the same branch: the sinc of the edge pulses by a per-lane select
//! of the two forms, the whole pulse near resonance and the Dirichlet kernel
//! near a harmonic (rare bins) by the scalar functions for that lane, the
//! exact phasor anchors every [`ANCHOR`] bins by the phasors' own sine and
//! cosine ([`sin_cos_lanes`]), four lanes at once. The vector type is a plain `[f64; 4]` whose loops LLVM compiles to
//! ymm instructions inside [`kernel_avx2`], but for the select and the
//! square root, which it would turn into a branch and a scalar division or
//! root per lane: those are AVX intrinsics ([`Ops`]). Without AVX2 (or off
//! x86-64) the sweep uses the scalar path, which stays the oracle the tests
//! compare with (and the kernel's portable build too).

use num_complex::Complex64;

use crate::model::phasor::{sin_cos_lanes, ANCHOR};
use crate::model::pipeline::{magnitude, FixedStages};
use crate::model::track_input::{
    dirichlet, whole_pulse, WholePulses, DIRICHLET_FROM, RESONANCE_BAND, SINC_SERIES_BELOW,
};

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

    /// `mask[l] ? a[l] : b[l]`.
    #[inline(always)]
    fn select(mask: [bool; LANES], a: F4, b: F4) -> F4 {
        F4::from_fn(|l| if mask[l] { a.0[l] } else { b.0[l] })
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

/// The two lane operations that LLVM, left to itself, turns back into one
/// branch and one scalar division or root per lane: a select between two
/// computed values and the square root. [`Portable`] in plain Rust,
/// [`Avx2`] by AVX instructions (the same IEEE operations).
trait Ops {
    /// `x[l] < bound ? a[l] : b[l]`.
    fn select_lt(x: F4, bound: f64, a: F4, b: F4) -> F4;
    /// √x per lane, correctly rounded.
    fn sqrt(x: F4) -> F4;
    /// Whether `x[l] < bound` in some lane.
    fn any_lt(x: F4, bound: f64) -> bool;
}

/// [`Ops`] in plain Rust, for any target.
struct Portable;

impl Ops for Portable {
    #[inline(always)]
    fn select_lt(x: F4, bound: f64, a: F4, b: F4) -> F4 {
        F4::from_fn(|l| if x.0[l] < bound { a.0[l] } else { b.0[l] })
    }

    #[inline(always)]
    fn sqrt(x: F4) -> F4 {
        F4::from_fn(|l| x.0[l].sqrt())
    }

    #[inline(always)]
    fn any_lt(x: F4, bound: f64) -> bool {
        x.0.iter().any(|&v| v < bound)
    }
}

/// [`Ops`] by AVX's `vcmppd`, `vblendvpd` and `vsqrtpd`: used only inside
/// [`kernel_avx2`].
#[cfg(target_arch = "x86_64")]
struct Avx2;

#[cfg(target_arch = "x86_64")]
impl Ops for Avx2 {
    #[inline(always)]
    fn select_lt(x: F4, bound: f64, a: F4, b: F4) -> F4 {
        use std::arch::x86_64::*;
        // SAFETY: only called from kernel_avx2, run where AVX2 is present;
        // the loads and stores are of [f64; 4].
        unsafe {
            let (x, bound) = (_mm256_loadu_pd(x.0.as_ptr()), _mm256_set1_pd(bound));
            let (a, b) = (_mm256_loadu_pd(a.0.as_ptr()), _mm256_loadu_pd(b.0.as_ptr()));
            // Ordered, non-signalling: false for NaN, as `<` is.
            let mask = _mm256_cmp_pd::<_CMP_LT_OQ>(x, bound);
            let mut out = [0.0; LANES];
            _mm256_storeu_pd(out.as_mut_ptr(), _mm256_blendv_pd(b, a, mask));
            F4(out)
        }
    }

    #[inline(always)]
    fn sqrt(x: F4) -> F4 {
        use std::arch::x86_64::*;
        // SAFETY: as above.
        unsafe {
            let mut out = [0.0; LANES];
            _mm256_storeu_pd(
                out.as_mut_ptr(),
                _mm256_sqrt_pd(_mm256_loadu_pd(x.0.as_ptr())),
            );
            F4(out)
        }
    }

    #[inline(always)]
    fn any_lt(x: F4, bound: f64) -> bool {
        use std::arch::x86_64::*;
        // SAFETY: as above.
        unsafe {
            let mask =
                _mm256_cmp_pd::<_CMP_LT_OQ>(_mm256_loadu_pd(x.0.as_ptr()), _mm256_set1_pd(bound));
            _mm256_movemask_pd(mask) != 0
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

    #[inline(always)]
    fn select(mask: [bool; LANES], a: C4, b: C4) -> C4 {
        C4 {
            re: F4::select(mask, a.re, b.re),
            im: F4::select(mask, a.im, b.im),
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

/// A clipped edge pulse of each lane ([`crate::model::track_input::Segment`]),
/// with a mask of the lanes that have one.
struct SegmentLanes {
    present: [bool; LANES],
    len: F4,
    const_half: [C4; 2],
    const_mid: [C4; 2],
    centre: PhasorLanes,
    half_len: PhasorLanes,
}

impl SegmentLanes {
    /// Slot `slot` (0 the left edge, 1 the right) of every lane; a lane
    /// without one gets a harmless stand-in whose value is never used.
    fn new(plans: &[WholePulses; LANES], slot: usize, d_omega: f64) -> Self {
        let seg = |l: usize| plans[l].segments[slot].as_ref();
        let one = Complex64::new(1.0, 0.0);
        let konst = |i: usize, mid: bool| {
            C4::from_fn(|l| {
                seg(l).map_or(one, |s| if mid { s.const_mid[i] } else { s.const_half[i] })
            })
        };
        SegmentLanes {
            present: std::array::from_fn(|l| seg(l).is_some()),
            len: F4::from_fn(|l| seg(l).map_or(1.0, |s| s.len)),
            const_half: [konst(0, false), konst(1, false)],
            const_mid: [konst(0, true), konst(1, true)],
            centre: PhasorLanes::new(
                std::array::from_fn(|l| seg(l).map_or(0.0, |s| s.centre_c)),
                d_omega,
            ),
            half_len: PhasorLanes::new(
                std::array::from_fn(|l| seg(l).map_or(0.0, |s| s.half_len_c)),
                d_omega,
            ),
        }
    }

    /// The pulse's integral at ω (`Segment::next`'s operations), from its
    /// phasors c = e^{−iωm}, h = e^{−iωL/2}.
    #[inline(always)]
    fn value<S: Ops>(&self, omega: F4, big_omega: F4, c: C4, h: C4) -> C4 {
        let mut total = C4::ZERO;
        for (i, (sign, s)) in [(1.0, big_omega), (-1.0, -big_omega)]
            .into_iter()
            .enumerate()
        {
            let beta = s - omega;
            let x = F4::splat(0.5) * beta * self.len;
            // (const_half · h).im
            let k = self.const_half[i];
            let ratio = (k.re * h.im + k.im * h.re) / x;
            // The series only in the rare bins where a lane needs it (two
            // divisions saved where none does).
            let sinc = if S::any_lt(x.abs(), SINC_SERIES_BELOW) {
                let x2 = x * x;
                let series = F4::splat(1.0) - x2 / F4::splat(6.0) + x2 * x2 / F4::splat(120.0);
                S::select_lt(x.abs(), SINC_SERIES_BELOW, series, ratio)
            } else {
                ratio
            };
            let phase = self.const_mid[i] * c;
            total = total + phase.scale(F4::splat(sign) * self.len * sinc);
        }
        total * C4::splat(Complex64::new(0.0, -0.5))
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

/// |v_z| of four cases into `outs` (each already of the grid's length).
/// Returns per lane whether every number was finite; where not, the
/// caller recomputes that lane by the scalar path.
pub(crate) fn velocity_magnitudes(input: &Inputs, outs: &mut [Vec<f64>; LANES]) -> [bool; LANES] {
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
unsafe fn kernel_avx2(input: &Inputs, outs: &mut [Vec<f64>; LANES]) -> [bool; LANES] {
    kernel::<Avx2>(input, outs)
}

/// The four-lane computation, block by block of [`ANCHOR`] bins: Eq 2's
/// closed form ([`crate::model::TrackInput::transform_grid_into`]), the axle
/// sum ([`crate::model::phasor::accumulate_many`]), the products and |v_z|
/// ([`crate::sweep::velocity_magnitudes`]), each in the scalar order.
#[inline(always)]
fn kernel<S: Ops>(input: &Inputs, outs: &mut [Vec<f64>; LANES]) -> [bool; LANES] {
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
    let big_omega_sq = big_omega * big_omega;
    let band = lane(|p| RESONANCE_BAND * p.big_omega);
    let z_max = lane(|p| p.z_max);
    let ph = |f: fn(&WholePulses) -> f64| {
        PhasorLanes::new(std::array::from_fn(|l| f(&plans[l])), d_omega_track)
    };
    let (half_ph, n_half_ph, shift_ph) =
        (ph(|p| p.half_step), ph(|p| p.n_half_step), ph(|p| p.shift));
    let segments = [0, 1].map(|slot| SegmentLanes::new(plans, slot, d_omega_track));
    let n_axles = delays.len();
    let mut axle_ph = [PhasorLanes::new([0.0; LANES], 0.0); MAX_AXLES];
    for (a, d) in axle_ph.iter_mut().zip(delays) {
        *a = PhasorLanes::new(*d, d_omega_axles);
    }
    let axle_ph = &axle_ph[..n_axles];
    let one = F4::splat(1.0);
    let mut not_finite = F4::splat(0.0);
    let mut z = [C4::ZERO; ANCHOR];
    let mut axles = [C4::ZERO; ANCHOR];
    let mut p = [C4::ZERO; MAX_AXLES];
    for k0 in (0..n).step_by(ANCHOR) {
        let len = ANCHOR.min(n - k0);
        // Eq 2: the whole pulses' J(ω) · e^{−iωP(k_lo+k_hi)/2} · Dirichlet
        // kernel, plus the edge pulses, times z_max.
        let (mut half, mut n_half, mut shift) = (
            half_ph.anchor(k0),
            n_half_ph.anchor(k0),
            shift_ph.anchor(k0),
        );
        let mut seg_c = [segments[0].centre.anchor(k0), segments[1].centre.anchor(k0)];
        let mut seg_h = [
            segments[0].half_len.anchor(k0),
            segments[1].half_len.anchor(k0),
        ];
        for (i, zi) in z[..len].iter_mut().enumerate() {
            let omega = d_omega_track * (k0 + i) as f64;
            let w = F4::splat(omega);
            let den = big_omega_sq - w * w;
            let mut j = C4 {
                re: big_omega * (one + half.re) / den,
                im: big_omega * -half.im / den,
            };
            let mut d = n_half.im / half.im;
            let off = (w - big_omega).abs();
            let s1 = half.im.abs();
            // Off resonance and off the harmonics in every lane (NaN
            // compares false: the scalar functions then decide).
            let plain: [bool; LANES] =
                std::array::from_fn(|l| off.0[l] > band.0[l] && s1.0[l] > DIRICHLET_FROM);
            if plain != [true; LANES] {
                for l in (0..LANES).filter(|&l| !plain[l]) {
                    let (pl, hl) = (&plans[l], half.lane(l));
                    j.set(l, whole_pulse(omega, pl.big_omega, pl.period, hl));
                    d.0[l] = dirichlet(hl.im, n_half.im.0[l], omega, pl.period, pl.n_full);
                }
            }
            let mut zz = (j * shift).scale(d);
            for (s, seg) in segments.iter().enumerate() {
                if seg.present.iter().any(|&x| x) {
                    let v = seg.value::<S>(w, big_omega, seg_c[s], seg_h[s]);
                    zz = C4::select(seg.present, zz + v, zz);
                }
                seg_c[s] = seg_c[s] * seg.centre.step;
                seg_h[s] = seg_h[s] * seg.half_len.step;
            }
            *zi = zz.scale(z_max);
            half = half * half_ph.step;
            n_half = n_half * n_half_ph.step;
            shift = shift * shift_ph.step;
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
            let root = S::sqrt(v.re * v.re + v.im * v.im);
            for (l, out) in outs.iter_mut().enumerate() {
                out[k] = root.0[l];
            }
            let m = F4::from_fn(|l| v.re.0[l].abs().max(v.im.0[l].abs()));
            let usual: [bool; LANES] = std::array::from_fn(|l| m.0[l] > 1e-150 && m.0[l] < 1e150);
            if usual != [true; LANES] {
                for (l, out) in outs.iter_mut().enumerate() {
                    out[k] = magnitude(v.lane(l));
                }
            }
        }
    }
    std::array::from_fn(|l| not_finite.0[l] == 0.0)
}

/// [`kernel`] as compiled for any x86-64 (SSE2) or other target, for the
/// tests to compare with the AVX2 build and the scalar path.
#[cfg(test)]
pub(crate) fn kernel_without_avx2(input: &Inputs, outs: &mut [Vec<f64>; LANES]) -> [bool; LANES] {
    kernel::<Portable>(input, outs)
}
