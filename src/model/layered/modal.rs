//! The modal far field of a layered ground: the normal Rayleigh modes
//! (fundamental and higher) of the surface kernel, each with its complex
//! wavenumber and its residue, and their sum, the part of the wave field
//! that dominates far from the source.
//!
//! # Formula
//!
//! With J_0 = (H_0^(1) + H_0^(2))/2 and the kernel K(k) of
//! u_z = ∫_0^∞ K(k) J_0(kr) k dk even in k (the layer system depends on k²
//! only), u_z = ½ ∫_{−∞}^{∞} K(k) H_0^(2)(kr) k dk. Closed in the lower
//! half plane (losses c(1 + iγ) put every pole below the real axis, Eq 2's
//! e^{+iωt} convention), this is −2πi times the residues of the poles on
//! the principal sheet of the half space's radicals, plus the integrals
//! along that sheet's branch cuts (the body waves of the half space and the
//! leaky modes):
//!
//! ```text
//! u_z(r, ω) ≈ Σ_m −πi R_m k_m H_0^(2)(k_m r),   R_m = Res_{k = k_m} K(k),
//! v_z = −iω u_z                                  (the sign of `lamb`)
//! ```
//!
//! (Aki & Richards 2002, *Quantitative Seismology*, 2nd ed., ch. 7, the
//! surface waves of a layered half space as the residues of its poles;
//! Harkrider 1964, BSSA 54, 627-679, for the modal amplitudes of a layered
//! half space; Kausel 2006, *Fundamental Solutions in Elastodynamics*,
//! Cambridge, for the residue form). For a homogeneous ground the
//! one mode is the Rayleigh pole of [`crate::model::lamb`], whose far field
//! is Eq 11.
//!
//! **Method.** The elastic modes are the sign changes of the real secular
//! determinant ([`LayeredGround::secular_sign`]) on the root scan of
//! [`LayeredGround::scan_speeds`] (the band from Rayleigh's lower bound to
//! the half space's shear speed), each bisected. Each elastic root
//! ω/c_m is carried to the lossy pole by raising every loss factor from a
//! quarter to its full value in four steps, at each a secant iteration on
//! 1/K(k) (linear in k − k_m near the pole); the residue is the
//! trapezoidal sum of K around a circle about the pole (16 points, radius
//! a twentieth of the distance to the nearest other pole or branch point:
//! error about 20^{−16}). Only normal modes (phase velocity below the half
//! space's shear speed) are found; the branch-cut part is left out, so the
//! sum is a far-field approximation (tested against the full wave field:
//! tests in this module and tests/integration/layered_pass_by.rs).

use num_complex::Complex64;

use super::system::SurfaceSystem;
use super::{Layer, LayeredGround};
use crate::model::ground::Ground;
use crate::model::hankel::h0_2;

/// Relative width to which an elastic mode's phase velocity is bisected (a
/// start for the lossy pole's secant iteration, which converges to
/// [`POLE_TOLERANCE`] from there).
const ELASTIC_TOLERANCE: f64 = 1e-12;

/// The loss factors are raised to their value in this many equal steps,
/// the pole followed by a secant iteration at each.
const LOSS_STEPS: usize = 8;

/// The secant iteration stops when the pole moves by less than this,
/// relative.
const POLE_TOLERANCE: f64 = 1e-13;

/// Most secant steps per loss step.
const MAX_SECANT_STEPS: usize = 40;

/// Points of the trapezoidal sum around a pole for its residue.
const RESIDUE_POINTS: usize = 16;

/// The residue circle's radius, as a fraction of the distance from the
/// pole to the nearest other pole or branch point of the half space (and
/// at most this fraction of |k|): the trapezoidal sum's error is about
/// this fraction to the power [`RESIDUE_POINTS`].
const RESIDUE_RADIUS: f64 = 0.05;

/// A lossy pole is kept only if Re k lies within this relative margin of the
/// band of normal modes, ω/c_max to ω/c_min ([`LayeredGround::rayleigh_band`]).
const BAND_MARGIN: f64 = 0.1;

/// Two poles closer than this (relative) are one: the secant iteration of
/// two elastic roots reached the same pole, and it is kept once.
const SAME_POLE: f64 = 1e-8;

/// One normal Rayleigh mode at one frequency.
#[derive(Debug, Clone, Copy, PartialEq)]
pub struct Mode {
    /// Its pole k_m of the surface kernel, 1/m (Im k_m < 0 with losses).
    pub wavenumber: Complex64,
    /// The residue of the kernel there, Res K(k_m), m/N · m.
    pub residue: Complex64,
}

impl Mode {
    /// This mode's u_z/F at distance r, m/N: −πi R_m k_m H_0^(2)(k_m r).
    pub fn displacement_per_force(&self, r: f64) -> Complex64 {
        let k = self.wavenumber;
        Complex64::new(0.0, -std::f64::consts::PI) * self.residue * k * h0_2(k * r)
    }

    /// Its v_z/F at (ω, r), (m/s)/N: −iω u_z/F, the sign of
    /// [`LayeredGround::velocity_per_force`].
    pub fn velocity_per_force(&self, omega: f64, r: f64) -> Complex64 {
        -Complex64::new(0.0, omega) * self.displacement_per_force(r)
    }
}

impl LayeredGround {
    /// The phase velocities of every normal mode of the elastic ground at
    /// `freq_hz`, m/s, ascending (the fundamental first): each sign change
    /// of [`Self::secular_sign`] on [`Self::scan_speeds`], bisected.
    pub fn mode_phase_velocities(&self, freq_hz: f64) -> Vec<f64> {
        let omega = std::f64::consts::TAU * freq_hz;
        let speeds = self.scan_speeds(omega);
        let mut roots = Vec::new();
        let mut s0 = self.secular_sign(omega, speeds[0]);
        for w in speeds.windows(2) {
            let s1 = self.secular_sign(omega, w[1]);
            if s1 == 0.0 {
                roots.push(w[1]);
            } else if s0 != 0.0 && s1 != s0 {
                let (mut a, mut b) = (w[0], w[1]);
                while b - a > ELASTIC_TOLERANCE * b {
                    let mid = 0.5 * (a + b);
                    if mid <= a || mid >= b {
                        break;
                    }
                    if self.secular_sign(omega, mid) == s0 {
                        a = mid;
                    } else {
                        b = mid;
                    }
                }
                roots.push(0.5 * (a + b));
            }
            s0 = s1;
        }
        roots
    }

    /// The same ground with every loss factor times `scale`.
    fn with_losses_scaled(&self, scale: f64) -> LayeredGround {
        let scaled = |g: &Ground| {
            Ground::new(
                g.density_kg_m3(),
                g.shear_modulus_pa(),
                g.poisson_ratio(),
                g.loss_factor() * scale,
            )
            .unwrap_or(*g)
        };
        LayeredGround {
            layers: self
                .layers
                .iter()
                .map(|l| Layer {
                    thickness_m: l.thickness_m,
                    material: scaled(&l.material),
                })
                .collect(),
            half_space: scaled(&self.half_space),
        }
    }

    /// The normal modes at angular frequency ω (ω > 0), fundamental first:
    /// each elastic root of [`Self::mode_phase_velocities`] followed to the
    /// lossy pole, with the kernel's residue there. A mode whose pole
    /// cannot be followed (the iteration fails, leaves the band or reaches
    /// a pole already found) is left out.
    pub fn modes(&self, omega: f64) -> Vec<Mode> {
        let elastic: Vec<f64> = self
            .mode_phase_velocities(omega / std::f64::consts::TAU)
            .iter()
            .map(|c| omega / c)
            .collect();
        let steps: Vec<LayeredGround> = (1..=LOSS_STEPS)
            .map(|i| self.with_losses_scaled(i as f64 / LOSS_STEPS as f64))
            .collect();
        let mut systems: Vec<SurfaceSystem> =
            steps.iter().map(|g| SurfaceSystem::new(g, omega)).collect();
        let (c_min, c_max) = self.rayleigh_band();
        let band = (omega / c_max * (1.0 - BAND_MARGIN))..(omega / c_min * (1.0 + BAND_MARGIN));
        let mut found: Vec<Complex64> = Vec::with_capacity(elastic.len());
        for &k0 in &elastic {
            let mut k = Some(Complex64::new(k0, 0.0));
            for system in systems.iter_mut() {
                k = k.and_then(|k| secant_pole(system, k));
            }
            // A pole that left the band, or that another root reached too
            // (the iteration jumped), is not followed.
            if let Some(k) = k.filter(|k| k.im <= 0.0 && band.contains(&k.re)) {
                if found.iter().all(|q| (q - k).norm() > SAME_POLE * k.norm()) {
                    found.push(k);
                }
            }
        }
        let lossy = systems.last_mut().expect("LOSS_STEPS > 0");
        let hs = super::system::LossyMedium::of(&self.half_space, omega);
        let branch = [
            (hs.kp2_over_w2 * omega * omega).sqrt(),
            (hs.ks2_over_w2 * omega * omega).sqrt(),
        ];
        found
            .iter()
            .enumerate()
            .map(|(i, &k)| {
                let nearest = found
                    .iter()
                    .enumerate()
                    .filter(|&(j, _)| j != i)
                    .map(|(_, &q)| (q - k).norm())
                    .chain(branch.iter().map(|b| (b - k).norm()))
                    .fold(k.norm(), f64::min);
                let radius = RESIDUE_RADIUS * nearest;
                let residue = (0..RESIDUE_POINTS)
                    .map(|j| {
                        let e = Complex64::from_polar(
                            radius,
                            std::f64::consts::TAU * j as f64 / RESIDUE_POINTS as f64,
                        );
                        lossy.kernel(k + e) * e
                    })
                    .sum::<Complex64>()
                    / RESIDUE_POINTS as f64;
                Mode {
                    wavenumber: k,
                    residue,
                }
            })
            .collect()
    }

    /// The modal far field u_z/F at (ω, r), m/N: the sum over
    /// [`Self::modes`] of −πi R_m k_m H_0^(2)(k_m r) (zero at ω = 0).
    pub fn modal_displacement_per_force(&self, omega: f64, r: f64) -> Complex64 {
        if omega == 0.0 {
            return Complex64::new(0.0, 0.0);
        }
        self.modes(omega)
            .iter()
            .map(|m| m.displacement_per_force(r))
            .sum()
    }

    /// The modal far field v_z/F at (ω, r), (m/s)/N.
    pub fn modal_velocity_per_force(&self, omega: f64, r: f64) -> Complex64 {
        -Complex64::new(0.0, omega) * self.modal_displacement_per_force(omega, r)
    }
}

/// The pole of `system`'s kernel near k: the secant iteration on 1/K(k),
/// which is analytic and linear in k − k_m there. None if it does not
/// converge or the kernel is singular.
fn secant_pole(system: &mut SurfaceSystem, k: Complex64) -> Option<Complex64> {
    let mut g = |k: Complex64| {
        let v = system.kernel(k);
        (v.norm() > 0.0).then(|| 1.0 / v)
    };
    let (mut k0, mut k1) = (k * (1.0 + 1e-6), k);
    let (mut g0, mut g1) = (g(k0)?, g(k1)?);
    for _ in 0..MAX_SECANT_STEPS {
        let d = g1 - g0;
        if d.norm() == 0.0 {
            return Some(k1);
        }
        let k2 = k1 - g1 * (k1 - k0) / d;
        if !(k2.re.is_finite() && k2.im.is_finite()) {
            return None;
        }
        if (k2 - k1).norm() <= POLE_TOLERANCE * k1.norm() {
            return Some(k2);
        }
        (k0, g0, k1) = (k1, g1, k2);
        g1 = g(k1)?;
    }
    None
}

#[cfg(test)]
mod tests {
    use super::*;
    use crate::model::lamb::LambGreen;
    use std::f64::consts::TAU;

    fn load(name: &str) -> LayeredGround {
        let path = std::path::Path::new(env!("CARGO_MANIFEST_DIR"))
            .join("tests/data")
            .join(format!("{name}.toml"));
        let (g, _) = crate::config::load_ground(path.to_str().unwrap()).unwrap();
        g.site.layered_ground()
    }

    /// A layer of the half space's own material: one mode, the Rayleigh
    /// pole of Lamb's problem, with Lamb's residue (its part of
    /// `LambGreen::arrivals`, the first) to 1e-9.
    #[test]
    fn homogeneous_layers_have_one_mode_the_rayleigh_pole() {
        let sand = *crate::config::load_ground("sand").unwrap().0.ground();
        let lamb = LambGreen::new(&sand);
        for layers in [vec![], vec![Layer::new(3.0, sand).unwrap(); 2]] {
            let g = LayeredGround {
                layers,
                half_space: sand,
            };
            for (f, r) in [(5.0, 11.8), (23.1, 30.0), (120.0, 100.0)] {
                let w = TAU * f;
                let modes = g.modes(w);
                assert_eq!(modes.len(), 1, "{f} Hz: {modes:?}");
                let (a, b) = (modes[0].displacement_per_force(r), lamb.arrivals(w, r)[0]);
                assert!((a / b - 1.0).norm() < 1e-9, "{f} Hz {r} m: {a} vs {b}");
            }
        }
    }

    /// The fundamental mode's elastic phase velocity is the dispersion
    /// curve's (`fundamental_phase_velocity`, checked against disba).
    #[test]
    fn fundamental_is_the_dispersion_curve() {
        let g = load("three_layers");
        for f in [3.0, 20.0, 80.0] {
            let c = g.mode_phase_velocities(f);
            let c0 = g.fundamental_phase_velocity(f).unwrap();
            assert!((c[0] / c0 - 1.0).abs() < 1e-9, "{f} Hz: {c:?} vs {c0}");
        }
    }

    /// The residue by the circle equals 1/(d(1/K)/dk) at the pole by a
    /// central difference (an independent estimate), for every mode of
    /// the three-layer profile at 60 Hz, to 1e-6.
    #[test]
    fn residue_equals_inverse_derivative_of_inverse_kernel() {
        let g = load("three_layers");
        let w = TAU * 60.0;
        let modes = g.modes(w);
        assert!(modes.len() >= 2, "{modes:?}");
        let mut system = SurfaceSystem::new(&g, w);
        for m in modes {
            let h = 1e-5 * m.wavenumber.norm();
            let d = (1.0 / system.kernel(m.wavenumber + h) - 1.0 / system.kernel(m.wavenumber - h))
                / (2.0 * h);
            let r = 1.0 / d;
            assert!(
                (r / m.residue - 1.0).norm() < 1e-6,
                "{}: {r} vs {}",
                m.wavenumber,
                m.residue
            );
        }
    }
}
