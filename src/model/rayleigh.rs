//! The Rayleigh-wave Green's function of a homogeneous half space (Eq 11):
//! vertical surface velocity at distance ρ per unit vertical point force.
//!
//! ```text
//! v_z(ω) = (2π/(k_R ρ))^{1/2} · (−iω) k_R k_t² ν_l / (2π μ F′(k_R)) · F_z(ω)
//!          · e^{−γ k_R ρ} · e^{i k_R ρ − i3π/4}                            (Eq 11)
//! F(k)  = (2k² − k_t²)² − 4k² ν_l ν_t,   ν_{l,t} = (k² − k_{l,t}²)^{1/2}
//! F′(k) = 8k(2k² − k_t²) − 8k ν_l ν_t − 4k³ (ν_t/ν_l + ν_l/ν_t)
//! ```
//!
//! with k_R = ω/c_R, k_{l,t} = ω/c_{l,t}. Every wavenumber is ω times a
//! slowness s = 1/c, so the whole prefactor is ω^{3/2} times a constant of
//! the ground: it is evaluated in that form, which is exact, cheap, and
//! finite at ω = 0 where v_z(0) = 0 (no 0/0 is ever formed).
//!
//! The loss factor γ enters only through k_R → k_R(1 + iγ) in the
//! propagation phase e^{ik_Rρ}, which gives the factor e^{−γ k_R ρ}.
//!
//! **Phase convention.** Eq 11 is written for harmonic time dependence
//! e^{−iωt} ((−iω) is its time derivative, e^{ik_Rρ} its outgoing wave);
//! Eq 2's transform has the kernel e^{−iωt}, i.e. time dependence e^{+iωt},
//! under which the same physics reads as the complex conjugate:
//! (+iω) … e^{−γ k_R ρ} e^{−ik_Rρ + i3π/4}. seisig uses the conjugate so
//! that the propagation is a delay ρ/c_R and time signals are causal;
//! |v_z| is unchanged. [`eq11_as_printed`] keeps the printed form.
//! This is the far-field Rayleigh pole of Lamb's problem: it does not hold
//! for layered ground or for k_R ρ ≲ 1.
//!
//! **Constant Q** ([`super::ground::Damping::ConstantQ`]): Eq 11 is
//! evaluated at each ω with the ground's speeds there, c_l,t(ω) = c_l,t ·
//! Re a_p,s(ω), μ(ω) = ρ c_t(ω)², c_R(ω) = c_t Re(c_R/c_t) of the complex
//! Rayleigh root ([`super::ground::complex_rayleigh_factor`]; the paper's
//! 0.92 c_t(ω) in paper mode), and the loss factor of that root,
//! γ_R(ω) = Im c_R/Re c_R (1/(2Q) at f_ref when Q_p = Q_s): c_R becomes
//! complex and dispersive, and the amplitude falls as
//! e^{−γ_R k_R ρ} = e^{−ωρ/(2Q c_R(ω))} to first order in 1/Q.

use std::f64::consts::PI;

use num_complex::Complex64;

use super::ground::{
    complex_rayleigh_factor, Ground, RayleighSpeed, WaveSpeeds, PAPER_RAYLEIGH_RATIO,
};
use super::phasor::Phasors;
pub use super::rayleigh_function::{determinant, determinant_derivative};

/// Eq 11 for one ground, precomputed.
#[derive(Debug, Clone, Copy, PartialEq)]
pub struct RayleighGreen {
    speeds: WaveSpeeds,
    loss_factor: f64,
    /// (2π/s_R)^{1/2} · s_R s_t² ν̂_l / (2π μ F̂′): v_z/F_z = C ω^{3/2} ρ^{−1/2} (−i) …
    constant: f64,
    /// A constant-Q ground and the c_R mode: Eq 11 rebuilt at every ω
    /// from the speeds there ([`Self::at_frequency`]); None for a loss factor.
    dispersive: Option<(Ground, RayleighSpeed)>,
}

impl RayleighGreen {
    /// Eq 11 for `ground`, with c_R chosen by `mode` (for constant Q, its
    /// speeds and loss at the reference frequency; each ω has its own).
    pub fn new(ground: &Ground, mode: RayleighSpeed) -> Self {
        RayleighGreen {
            dispersive: ground.is_dispersive().then_some((*ground, mode)),
            ..Self::elastic(
                ground.wave_speeds(mode),
                ground.shear_modulus_pa(),
                ground.loss_factor(),
            )
        }
    }

    /// Eq 11 for these speeds, shear modulus and loss factor.
    fn elastic(speeds: WaveSpeeds, shear_modulus_pa: f64, loss_factor: f64) -> Self {
        let (s_r, s_l, s_t) = (1.0 / speeds.c_r, 1.0 / speeds.c_l, 1.0 / speeds.c_t);
        let nu_l = (s_r * s_r - s_l * s_l).sqrt();
        let nu_t = (s_r * s_r - s_t * s_t).sqrt();
        let f_prime = determinant_derivative(s_r, s_l, s_t);
        let constant = (2.0 * PI / s_r).sqrt() * s_r * s_t * s_t * nu_l
            / (2.0 * PI * shear_modulus_pa * f_prime);
        debug_assert!(nu_t.is_finite() && constant.is_finite());
        RayleighGreen {
            speeds,
            loss_factor,
            constant,
            dispersive: None,
        }
    }

    /// True for a constant-Q ground (c_R complex and dispersive).
    pub fn is_dispersive(&self) -> bool {
        self.dispersive.is_some()
    }

    /// Eq 11 at angular frequency ω > 0: for a constant-Q ground, the
    /// elastic Eq 11 of its speeds at ω with the loss factor γ_R(ω) of its
    /// complex Rayleigh speed (module notes); otherwise this one.
    pub fn at_frequency(&self, omega: f64) -> RayleighGreen {
        let Some((g, mode)) = self.dispersive else {
            return *self;
        };
        let (a_p, a_s) = g.speed_factors(omega);
        let (c_l, c_t) = (g.longitudinal_speed() * a_p.re, g.shear_speed() * a_s.re);
        let a_r = complex_rayleigh_factor(&g, omega);
        let c_r = match mode {
            RayleighSpeed::Exact => g.shear_speed() * a_r.re,
            RayleighSpeed::Paper => PAPER_RAYLEIGH_RATIO * c_t,
        };
        Self::elastic(
            WaveSpeeds { c_l, c_t, c_r },
            g.density_kg_m3() * c_t * c_t,
            a_r.im / a_r.re,
        )
    }

    /// The distance-free factor of Eq 11: v_z/F_z = this · ω^{3/2} ρ^{−1/2}
    /// e^{−γ k_R ρ} e^{−ik_Rρ} (Eq 2's convention).
    pub fn distance_free_factor(&self) -> Complex64 {
        Complex64::from_polar(self.constant, 1.25 * PI)
    }

    /// The wave speeds used.
    pub fn speeds(&self) -> WaveSpeeds {
        self.speeds
    }

    /// Rayleigh wavenumber k_R = ω/c_R, rad/m.
    pub fn k_r(&self, omega: f64) -> f64 {
        omega / self.speeds.c_r
    }

    /// v_z/F_z at angular frequency ω and distance ρ, (m/s)/N (Eq 11, in
    /// Eq 2's time convention: see the module notes).
    pub fn velocity_per_force(&self, omega: f64, range_m: f64) -> Complex64 {
        if self.dispersive.is_some() {
            if omega == 0.0 {
                return Complex64::new(0.0, 0.0);
            }
            return self.at_frequency(omega).velocity_per_force(omega, range_m);
        }
        let k_r = self.k_r(omega);
        let magnitude = self.constant * omega.abs().powf(1.5) / range_m.sqrt()
            * (-self.loss_factor * k_r * range_m).exp();
        // (−i) e^{i k_R ρ − i3π/4}
        // conj[(−i) e^{i k_R ρ − i3π/4}] = e^{−i k_R ρ + i5π/4}
        Complex64::from_polar(magnitude, -k_r * range_m + 1.25 * PI)
    }
}

impl RayleighGreen {
    /// v_z/F_z at ω_k = k Δω, k = 0 … n−1, distance ρ: Eq 11 with the
    /// propagation phase e^{ik_Rρ} advanced as a phasor; equal to
    /// [`Self::velocity_per_force`] at every bin.
    pub fn velocity_per_force_grid(&self, d_omega: f64, n: usize, range_m: f64) -> Vec<Complex64> {
        if self.dispersive.is_some() {
            return (0..n)
                .map(|k| self.velocity_per_force(d_omega * k as f64, range_m))
                .collect();
        }
        let s_r = 1.0 / self.speeds.c_r;
        let fixed = Complex64::from_polar(self.constant / range_m.sqrt(), 1.25 * PI);
        Phasors::new(-s_r * range_m, d_omega)
            .take(n)
            .enumerate()
            .map(|(k, phase)| {
                let omega = d_omega * k as f64;
                let decay = (-self.loss_factor * omega * s_r * range_m).exp();
                fixed * phase * (omega * omega.sqrt() * decay)
            })
            .collect()
    }
}

/// Eq 11 term by term in wavenumbers, exactly as printed: the slow oracle
/// for [`RayleighGreen::velocity_per_force`] (undefined at ω = 0; the
/// ground's loss factor, whatever its damping law).
pub fn eq11_as_printed(
    ground: &Ground,
    mode: RayleighSpeed,
    omega: f64,
    range_m: f64,
) -> Complex64 {
    let s = ground.wave_speeds(mode);
    let (k_r, k_l, k_t) = (omega / s.c_r, omega / s.c_l, omega / s.c_t);
    let nu_l = (k_r * k_r - k_l * k_l).sqrt();
    let f_prime = determinant_derivative(k_r, k_l, k_t);
    let i = Complex64::i();
    (2.0 * PI / (k_r * range_m)).sqrt() * (-i * omega) * k_r * k_t * k_t * nu_l
        / (2.0 * PI * ground.shear_modulus_pa() * f_prime)
        * (-ground.loss_factor() * k_r * range_m).exp()
        * (i * (k_r * range_m - 0.75 * PI)).exp()
}

#[cfg(test)]
mod tests {
    use super::*;
    use std::f64::consts::{PI, TAU};

    fn sand() -> Ground {
        Ground::new(1800.0, 4.0e7, 0.25, 0.05).unwrap()
    }

    #[test]
    fn fast_form_equals_conjugate_of_eq11_as_printed() {
        for mode in [RayleighSpeed::Exact, RayleighSpeed::Paper] {
            let g = RayleighGreen::new(&sand(), mode);
            for f in [0.1, 1.0, 23.1, 156.0, 200.0] {
                for rho in [1.0, 11.8, 100.0] {
                    let fast = g.velocity_per_force(TAU * f, rho);
                    // The printed form in the other time convention: its conjugate.
                    let slow = eq11_as_printed(&sand(), mode, TAU * f, rho).conj();
                    assert!(
                        (fast - slow).norm() <= 1e-12 * slow.norm(),
                        "{f} Hz {rho} m"
                    );
                }
            }
        }
    }

    #[test]
    fn grid_form_equals_pointwise() {
        let g = RayleighGreen::new(&sand(), RayleighSpeed::Exact);
        let dw = TAU * 0.1;
        for (k, v) in g.velocity_per_force_grid(dw, 2001, 11.8).iter().enumerate() {
            let p = g.velocity_per_force(dw * k as f64, 11.8);
            assert!((v - p).norm() <= 1e-12 * p.norm().max(1e-300), "bin {k}");
        }
    }

    /// The exact c_R is a zero of F(k) (it is the Rayleigh pole), and F′
    /// agrees with a central difference of F.
    #[test]
    fn exact_speed_is_pole_and_derivative_is_right() {
        let s = sand().wave_speeds(RayleighSpeed::Exact);
        let (k, kl, kt) = (1.0 / s.c_r, 1.0 / s.c_l, 1.0 / s.c_t);
        assert!(determinant(k, kl, kt).abs() < 1e-12 * k.powi(4));
        let h = 1e-6 * k;
        let numeric = (determinant(k + h, kl, kt) - determinant(k - h, kl, kt)) / (2.0 * h);
        assert!((numeric - determinant_derivative(k, kl, kt)).abs() < 1e-6 * numeric.abs());
    }

    /// |v_z| ∝ ω^{3/2} without loss, ∝ ρ^{−1/2} e^{−γ k_R ρ}, and 0 at ω = 0.
    #[test]
    fn scaling_laws_and_zero_frequency() {
        let lossless =
            RayleighGreen::new(&sand().with_loss_factor(0.0).unwrap(), RayleighSpeed::Paper);
        let a = lossless.velocity_per_force(TAU * 10.0, 11.8).norm();
        let b = lossless.velocity_per_force(TAU * 40.0, 11.8).norm();
        assert!((b / a - 8.0).abs() < 1e-12);
        let g = RayleighGreen::new(&sand(), RayleighSpeed::Paper);
        let w = TAU * 23.1;
        let ratio = g.velocity_per_force(w, 30.0).norm() / g.velocity_per_force(w, 11.8).norm();
        let expect = (11.8f64 / 30.0).sqrt() * (-0.05 * g.k_r(w) * (30.0 - 11.8)).exp();
        assert!((ratio - expect).abs() < 1e-12 * expect);
        assert_eq!(g.velocity_per_force(0.0, 11.8).norm(), 0.0);
    }

    /// Constant Q in Eq 11 (Q_p = Q_s = Q = 10, f_ref = 50 Hz):
    /// at f_ref it is the loss-factor ground with γ = 1/(2Q); its phase
    /// velocity, −ω/(∂ arg v_z/∂ρ), is c_R at f_ref and c_R(1 + ln 2/(πQ))
    /// at 2 f_ref (the Kramers-Kronig dispersion of Aki & Richards 2002,
    /// §5.5.1); the amplitude over distance falls, relative to the
    /// undamped ground's, as e^{−ωΔρ/(2Q c_R(ω))} to first order in 1/Q
    /// (exactly e^{−γ_R k_R Δρ}, γ_R = (1/(2Q))/(1 + L), k_R = ω/c_R(ω),
    /// c_R(ω) = c_R(1 + L), L = ln(ω/ω_ref)/(πQ)); and Q → ∞ is the
    /// undamped Eq 11.
    #[test]
    fn constant_q_eq11() {
        let q = 10.0;
        let f_ref = 50.0;
        let ground = sand().with_constant_q(q, q, f_ref).unwrap();
        for mode in [RayleighSpeed::Exact, RayleighSpeed::Paper] {
            let g = RayleighGreen::new(&ground, mode);
            let plain = RayleighGreen::new(&sand().with_loss_factor(0.5 / q).unwrap(), mode);
            let c_ref = plain.speeds().c_r;
            for rho in [11.8, 100.0] {
                let (a, b) = (
                    g.velocity_per_force(TAU * f_ref, rho),
                    plain.velocity_per_force(TAU * f_ref, rho),
                );
                assert!(
                    (a - b).norm() < 1e-12 * b.norm(),
                    "{mode:?} {rho} m: {a} vs {b}"
                );
            }
            for (f, expect) in [
                (f_ref, c_ref),
                (2.0 * f_ref, c_ref * (1.0 + 2f64.ln() / (PI * q))),
            ] {
                let (w, d) = (TAU * f, 0.01);
                let turn =
                    (g.velocity_per_force(w, 30.0 + d) / g.velocity_per_force(w, 30.0)).arg();
                let c = -w * d / turn;
                assert!(
                    (c / expect - 1.0).abs() < 1e-9,
                    "{mode:?} {f} Hz: {c} vs {expect}"
                );
            }
            let undamped = sand().with_constant_q(1e15, 1e15, f_ref).unwrap();
            let lossless = RayleighGreen::new(&undamped, mode);
            for f in [10.0, 100.0, 200.0] {
                let w = TAU * f;
                let (r1, r2) = (11.8, 100.0);
                let decay = (g.velocity_per_force(w, r2) / g.velocity_per_force(w, r1)).norm()
                    / (lossless.velocity_per_force(w, r2) / lossless.velocity_per_force(w, r1))
                        .norm();
                let l = (f / f_ref).ln() / (PI * q);
                let c = c_ref * (1.0 + l);
                let exponent = w * (r2 - r1) / (2.0 * q * c);
                let exact = exponent / (1.0 + l);
                assert!(
                    (-decay.ln() / exact - 1.0).abs() < 1e-9,
                    "{mode:?} {f} Hz: decay {decay}, e^-{exact}"
                );
                // First order: the exponents agree to O(L) relative.
                assert!(
                    (-decay.ln() / exponent - 1.0).abs() <= 1.1 * l.abs(),
                    "{mode:?} {f} Hz: decay {decay}, e^-{exponent}"
                );
                // Q → ∞: the elastic Eq 11.
                let elastic = RayleighGreen::new(&sand().with_loss_factor(0.0).unwrap(), mode);
                let (a, b) = (
                    lossless.velocity_per_force(w, r2),
                    elastic.velocity_per_force(w, r2),
                );
                assert!(
                    (a - b).norm() < 1e-9 * b.norm(),
                    "{mode:?} {f} Hz: {a} vs {b}"
                );
            }
            assert_eq!(g.velocity_per_force(0.0, 11.8).norm(), 0.0);
            let grid = g.velocity_per_force_grid(TAU * 0.5, 401, 11.8);
            assert!(grid.iter().all(|v| v.is_finite()));
            assert_eq!(grid[100], g.velocity_per_force(TAU * 50.0, 11.8));
        }
    }
}
