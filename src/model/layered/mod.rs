//! Layered ground: horizontal layers over a homogeneous half space.
//!
//! The site's types and cost estimates live here; the mathematics in one
//! module per piece:
//!
//! * [`dispersion`]: the real P-SV secular determinant and the phase
//!   velocity of the fundamental Rayleigh mode (the dispersion curve that a
//!   layered site gives the signature's wavelengths);
//! * [`system`]: the P-SV layer matrix (placed once, for the real
//!   determinant and the complex wave field alike) and the complex layer
//!   system loaded by a unit point force;
//! * [`field`]: the vertical surface wave field of a point force, the
//!   integral of that system's kernel over wavenumber;
//! * [`modal`]: the normal modes (fundamental and higher) of that kernel,
//!   their poles and residues, and their sum, the modal far field (the
//!   pass-by on layered ground uses it).

use super::check::{require, Bound};
use super::ground::Ground;
use crate::Result;

pub mod dispersion;
pub mod field;
pub mod interpolant;
pub mod modal;
pub mod system;

pub use field::GRID_TOLERANCE;

/// The longest a layered wave field may be estimated to take
/// ([`LayeredGround::seconds_for`]), s: one hour.
pub const MAX_WAVE_FIELD_SECONDS: f64 = 3600.0;

/// Above this estimated time a layered computation is announced on stderr, s.
pub const NOTE_SECONDS: f64 = 30.0;

/// Seconds per evaluation of the layered kernel inside
/// [`LayeredGround::velocity_per_force_grid`] (one thread), for `layers`
/// layers: 5e-7 + 4.5e-7 L. The block elimination from the half space up
/// carries two equations from layer to layer, so its cost is linear in
/// the layers (the whole (4L + 2)² system it replaced grew as L² to L³).
///
/// Measured 2026-12-18 on the 2-core development machine (optimised
/// build, one `displacement_per_force` at 20 Hz and 11.8 m over its
/// estimated evaluations, 1 m layers over a half space; the machine
/// lightly loaded): 4.4e-7 s for 1 layer, 8.9e-7 for 3, 2.5e-6 for 10,
/// 7.1e-6 for 30, 2.3e-5 for 100, 6.9e-5 for 300, i.e. 2e-7 + 2.25e-7 L
/// within 3 %. The formula is twice that slope: at long range and high
/// frequency an evaluation cost up to 2.2x more in the 2026-12-15
/// measurements (8.4e-7 against 3.9e-7 s for 1 layer at 10 km), so the
/// estimate stays an upper bound.
pub fn kernel_seconds(layers: usize) -> f64 {
    let l = layers as f64;
    5e-7 + 4.5e-7 * l
}

/// Seconds per [`LayeredGround::secular_sign`] (one thread) for `layers`
/// layers: 6e-7 + 3e-7 L + 3e-7 L² + 1e-9 L³ (a dense LU of the
/// (4L + 2)² real system). Measured 2026-12-15, as [`kernel_seconds`]:
/// 8.9e-7 s for 1 layer, 4.0e-6 for 3, 3.1e-5 for 10, 3.1e-4 for 30,
/// 3.5e-3 for 100, 6.9e-2 for 300, 0.93 s for 1000 (this formula: 1.2e-6,
/// 4.2e-6, 3.5e-5, 3.1e-4, 4.0e-3, 5.4e-2, 1.3 s). `dispersion` on 100
/// layers, 1-50 Hz: 7.25 s on 2 threads (estimate 11 s); 1-200 Hz: 16.3 s
/// (estimate 46 s); `describe`: 0.94 s.
pub fn secular_seconds(layers: usize) -> f64 {
    let l = layers as f64;
    6e-7 + 3e-7 * l + 3e-7 * l * l + 1e-9 * l * l * l
}

/// Refuse a layered computation estimated above [`MAX_WAVE_FIELD_SECONDS`]
/// (`what` says which, `remedy` what to change); above [`NOTE_SECONDS`],
/// the note to print (the library prints nothing).
pub fn guard_seconds(what: &str, seconds: f64, remedy: &str) -> Result<Option<String>> {
    // A NaN estimate is refused too.
    if seconds.is_nan() || seconds > MAX_WAVE_FIELD_SECONDS {
        return Err(crate::Error::Usage(format!(
            "{what} would take about {:.1} hours on {} threads, more than the limit of one hour: {remedy}",
            seconds / 3600.0,
            rayon::current_num_threads()
        )));
    }
    Ok((seconds > NOTE_SECONDS).then(|| format!("{what} may take some {seconds:.0} s")))
}

/// One layer: a thickness of a homogeneous material.
#[derive(Debug, Clone, Copy, PartialEq)]
pub struct Layer {
    /// Thickness, m.
    pub thickness_m: f64,
    /// Its material (density, μ, σ, γ).
    pub material: Ground,
}

impl Layer {
    /// Checked constructor.
    pub fn new(thickness_m: f64, material: Ground) -> Result<Self> {
        Ok(Layer {
            thickness_m: require("thickness_m", thickness_m, Bound::Positive)?,
            material,
        })
    }
}

/// Layers (top first) over a half space.
#[derive(Debug, Clone, PartialEq)]
pub struct LayeredGround {
    /// The layers, from the surface down.
    pub layers: Vec<Layer>,
    /// The half space below them.
    pub half_space: Ground,
}

impl LayeredGround {
    /// The fastest P-wave speed of any layer or the half space, m/s.
    pub fn max_longitudinal_speed(&self) -> f64 {
        self.layers
            .iter()
            .map(|l| l.material.longitudinal_speed())
            .fold(self.half_space.longitudinal_speed(), f64::max)
    }

    /// The slowest shear speed of any layer or the half space, m/s.
    pub fn min_shear_speed(&self) -> f64 {
        self.layers
            .iter()
            .map(|l| l.material.shear_speed())
            .fold(self.half_space.shear_speed(), f64::min)
    }
}

#[cfg(test)]
mod tests {
    use super::field::HomogeneousKernel;
    use super::*;
    use crate::model::principal_sqrt;
    use crate::model::rayleigh_function::rayleigh_ratio;
    use num_complex::Complex64;

    thread_local! {
        /// Kernel evaluations made on this thread (counted in tests only).
        pub(super) static KERNEL_CALLS: std::cell::Cell<usize> = const { std::cell::Cell::new(0) };
        pub(super) static J0_CALLS: std::cell::Cell<usize> = const { std::cell::Cell::new(0) };
    }

    /// The cost estimate that guards `--green full` on layered ground is an
    /// upper bound: the kernel evaluations of `displacement_per_force` at
    /// every bin (what the adaptive grid does at worst), with the J_0 of
    /// every quadrature node at its cost in kernel evaluations, stay below
    /// `kernel_evaluations`, near and far, and not far below it (within a
    /// factor of 4, so the estimate is also a fair one).
    #[test]
    fn cost_estimate_bounds_the_kernel_evaluations() {
        let g = LayeredGround {
            layers: vec![
                Layer::new(1.5, material(1600.0, 1.5e7, 0.3)).unwrap(),
                Layer::new(4.0, material(1750.0, 3.0e7, 0.28)).unwrap(),
            ],
            half_space: material(1900.0, 8e7, 0.25),
        };
        let d_omega = std::f64::consts::TAU * 2.0;
        let n = 101;
        for r in [11.8, 100.0, 400.0] {
            KERNEL_CALLS.with(|c| c.set(0));
            J0_CALLS.with(|c| c.set(0));
            for k in 1..n {
                g.displacement_per_force(d_omega * k as f64, r);
            }
            // Kernel evaluations and, in their cost, the J_0 of every node.
            let counted = KERNEL_CALLS.with(|c| c.get()) as f64
                + field::J0_COST * J0_CALLS.with(|c| c.get()) as f64;
            let estimate = g.kernel_evaluations(200.0, n, r);
            eprintln!("{r} m: {counted} evaluations, estimated {estimate}");
            assert!(
                counted <= estimate && estimate <= 4.0 * counted,
                "{r} m: {counted} evaluations, estimated {estimate}"
            );
        }
    }

    /// The cost model grows with the layer count as the kernel's measured
    /// cost does (about quadratically: 10 → 40 layers costs some 15 times
    /// more per evaluation, where a model linear in the layers said 3.7),
    /// timed here on this machine. A calibration, not a check of
    /// correctness: wall-clock times on a loaded machine are not
    /// reproducible, so it runs only when asked
    /// (`cargo test --lib measured_kernel_cost -- --ignored`, on an idle
    /// machine).
    #[test]
    #[ignore = "timing calibration: run alone on an idle machine with --ignored"]
    fn cost_estimate_scales_with_layers_as_the_measured_kernel_cost() {
        let soft = material(1600.0, 1.5e7, 0.3);
        let mid = material(1750.0, 3.0e7, 0.28);
        let ground = |l: usize| LayeredGround {
            layers: (0..l)
                .map(|i| Layer::new(1.0, if i % 2 == 0 { soft } else { mid }).unwrap())
                .collect(),
            half_space: material(1900.0, 8e7, 0.25),
        };
        let omega = std::f64::consts::TAU * 20.0;
        let per_evaluation = |l: usize| {
            let g = ground(l);
            let fastest = (0..3)
                .map(|_| {
                    let t = std::time::Instant::now();
                    std::hint::black_box(g.displacement_per_force(omega, 11.8));
                    t.elapsed().as_secs_f64()
                })
                .fold(f64::INFINITY, f64::min);
            fastest / g.kernel_evaluations(20.0, 1, 11.8)
        };
        let measured = per_evaluation(40) / per_evaluation(10);
        let model = kernel_seconds(40) / kernel_seconds(10);
        eprintln!("10 -> 40 layers: measured x{measured:.1}, model x{model:.1}");
        assert!(
            measured / model < 2.5 && model / measured < 2.5,
            "measured x{measured:.1}, model x{model:.1}"
        );
    }

    /// The calibrated cost formulas keep the measured 30 → 300 layer ratios
    /// (the kernel's block elimination 6.9e-5 / 7.1e-6 s, x9.7, measured
    /// 2026-12-18 as [`kernel_seconds`] says; the secular determinant
    /// 6.9e-2 / 3.1e-4 s, x220) within a factor 2.
    #[test]
    fn cost_formulas_keep_the_measured_layer_ratios() {
        let within_2 = |model: f64, measured: f64| model > measured / 2.0 && model < 2.0 * measured;
        let ratio = kernel_seconds(300) / kernel_seconds(30);
        assert!(within_2(ratio, 6.9e-5 / 7.1e-6), "{ratio}");
        let ratio = secular_seconds(300) / secular_seconds(30);
        assert!(within_2(ratio, 6.9e-2 / 3.1e-4), "{ratio}");
    }

    /// The hand-written square root is num-complex's principal branch.
    #[test]
    fn principal_sqrt_is_the_principal_branch() {
        for re in [-3.0, -1e-9, -0.0, 0.0, 2e-7, 5.0] {
            for im in [-2.0, -1e-12, -0.0, 0.0, 1e-12, 4.0] {
                let z = Complex64::new(re, im);
                let (a, b) = (principal_sqrt(z), z.sqrt());
                assert!(
                    (a - b).norm() <= 1e-15 * (1.0 + b.norm()),
                    "{z}: {a} vs {b}"
                );
            }
        }
    }

    fn material(rho: f64, mu: f64, sigma: f64) -> Ground {
        Ground::new(rho, mu, sigma, 0.05).unwrap()
    }

    /// No layers: the half space's own Rayleigh speed at every frequency.
    #[test]
    fn half_space_alone_is_its_rayleigh_speed() {
        let g = LayeredGround {
            layers: vec![],
            half_space: material(1800.0, 4e7, 0.25),
        };
        let expect = rayleigh_ratio(0.25) * g.half_space.shear_speed();
        for f in [1.0, 30.0, 200.0] {
            let c = g.fundamental_phase_velocity(f).unwrap();
            assert!((c / expect - 1.0).abs() < 1e-6, "{f} Hz: {c} vs {expect}");
        }
    }

    /// The layered Green's function, with no layer or with a layer of the
    /// half space's own material, equals Lamb's (contour method) to 2e-3.
    #[test]
    fn layered_green_equals_lamb_for_a_homogeneous_ground() {
        let sand = material(1800.0, 4e7, 0.25);
        let lamb = crate::model::lamb::LambGreen::new(&sand);
        for layers in [vec![], vec![Layer::new(3.0, sand).unwrap()]] {
            let g = LayeredGround {
                layers,
                half_space: sand,
            };
            for (f, r) in [(2.0, 11.8), (20.0, 11.8), (50.0, 30.0), (10.0, 100.0)] {
                let w = std::f64::consts::TAU * f;
                let (a, b) = (g.velocity_per_force(w, r), lamb.velocity_per_force(w, r));
                assert!(
                    (a / b - 1.0).norm() < 2e-3,
                    "{} layer(s), {f} Hz, {r} m: ratio {}",
                    g.layers.len(),
                    a / b
                );
            }
        }
    }

    #[test]
    fn closed_form_kernel_equals_the_layer_system() {
        let sand = material(1800.0, 4e7, 0.25);
        let g = LayeredGround {
            layers: vec![],
            half_space: sand,
        };
        let w = std::f64::consts::TAU * 30.0;
        for k in [0.01, 0.5, 1.3, 1.37, 2.0, 20.0] {
            let (a, b) = (
                g.surface_kernel(w, k.into()),
                HomogeneousKernel::new(&sand, w).at(k.into()),
            );
            assert!((a - b).norm() < 1e-10 * b.norm(), "k = {k}: {a} vs {b}");
        }
    }

    /// The fast form (Lamb for the top material + the layering's difference
    /// along the lifted path) equals the direct real-axis integral for the
    /// soft layer over sand, and for a nearly incompressible 1.5 m layer
    /// (σ = 0.48, whose Lamb part has a leaky zero on its sheet), near and
    /// far, from 0.1 to 500 Hz (where the wave field is above the oracle's
    /// floor of about 1e-15 m/N).
    #[test]
    fn difference_form_equals_direct_integral() {
        let soft = LayeredGround {
            layers: vec![Layer::new(2.0, material(1700.0, 2e7, 0.3)).unwrap()],
            half_space: material(1800.0, 4e7, 0.25),
        };
        let saturated = LayeredGround {
            layers: vec![Layer::new(1.5, material(1900.0, 1.2e7, 0.48)).unwrap()],
            half_space: material(2000.0, 8e7, 0.33),
        };
        for (g, f, r) in [soft, saturated].iter().flat_map(|g| {
            [
                (2.0, 11.8),
                (23.0, 11.8),
                (60.0, 30.0),
                (10.0, 100.0),
                (0.1, 500.0),
                (0.5, 200.0),
                (0.1, 1.0),
                (500.0, 1.0),
            ]
            .map(|(f, r)| (g, f, r))
        }) {
            let w = std::f64::consts::TAU * f;
            let (fast, slow) = (g.displacement_per_force(w, r), g.displacement_direct(w, r));
            assert!(
                (fast / slow - 1.0).norm() < 3e-3,
                "σ {}, {f} Hz, {r} m: ratio {}",
                g.layers[0].material.poisson_ratio(),
                fast / slow
            );
        }
    }

    /// Far from the source the field of a layered site travels at the
    /// fundamental mode's phase velocity: the phase falls by ω/c per metre
    /// (soft 2 m layer over sand at 10 Hz, where only that mode exists).
    #[test]
    fn far_field_travels_at_the_fundamental_phase_velocity() {
        let g = LayeredGround {
            layers: vec![Layer::new(2.0, material(1700.0, 2e7, 0.3)).unwrap()],
            half_space: material(1800.0, 4e7, 0.25),
        };
        let f = 10.0;
        let w = std::f64::consts::TAU * f;
        let c = g.fundamental_phase_velocity(f).unwrap();
        let (r0, dr) = (100.0, 2.0);
        let slope = -(g.velocity_per_force(w, r0 + dr) / g.velocity_per_force(w, r0)).arg() / dr;
        assert!(
            (slope / (w / c) - 1.0).abs() < 0.01,
            "phase slope {slope} rad/m, ω/c = {}",
            w / c
        );
    }

    /// A layer of the half space's own material changes nothing.
    #[test]
    fn layer_of_the_same_material_is_invisible() {
        let sand = material(1800.0, 4e7, 0.25);
        let g = LayeredGround {
            layers: vec![Layer::new(3.0, sand).unwrap()],
            half_space: sand,
        };
        let expect = rayleigh_ratio(0.25) * sand.shear_speed();
        for f in [2.0, 20.0, 150.0] {
            let c = g.fundamental_phase_velocity(f).unwrap();
            assert!((c / expect - 1.0).abs() < 1e-6, "{f} Hz: {c} vs {expect}");
        }
    }
}
