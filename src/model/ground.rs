//! The ground: a homogeneous elastic half space (Table 2) and its wave speeds.
//!
//! ```text
//! λ = 2μσ/(1 − 2σ),   c_l = ((λ + 2μ)/ρ)^{1/2},   c_t = (μ/ρ)^{1/2}
//! ```
//!
//! The Rayleigh speed c_R is either the paper's 0.92 c_t (any σ; it
//! reproduces Table 2 and the figures) or the exact root of the Rayleigh
//! equation, found by [`super::rayleigh_function::rayleigh_ratio`] from the
//! cubic in x = (c_R/c_t)²
//!
//! ```text
//! x³ − 8x² + (24 − 16q²)x − 16(1 − q²) = 0,   q² = c_t²/c_l² = (1 − 2σ)/(2(1 − σ))
//! ```
//!
//! which has exactly one root in (0, 1) for every −1 < σ < 1/2 (its value is
//! −16(1 − q²) < 0 at x = 0 and +1 at x = 1).
//!
//! **Damping** ([`Damping`]): the paper's constant loss factor γ (every
//! wave speed c(1 + iγ) at every frequency, Eq 11's k_R → k_R(1 + iγ)), or
//! constant Q with its causal (Kramers-Kronig) velocity dispersion, the
//! law of pygrt-kit (Zhu Dengda, `grt_attenuation_law`, after Aki &
//! Richards 2002, *Quantitative Seismology*, 2nd ed., §5.5.1; the
//! linearised form of Kjartansson 1979, JGR 84, 4737-4748):
//!
//! ```text
//! c(ω) = c_ref · [1 + ln(ω/ω_ref)/(πQ) + i/(2Q)]      (e^{+iωt}; Q_p for P, Q_s for S)
//! ```
//!
//! with c_ref the speed the file's μ, σ and ρ give, at ω_ref. At ω_ref this
//! is the constant-γ ground with γ = 1/(2Q).

use num_complex::Complex64;

use super::check::{require, Bound};
pub use super::rayleigh_function::rayleigh_ratio;
use crate::Result;

/// Quality factors accepted for [`Damping::ConstantQ`]: the law is first
/// order in 1/Q (Aki & Richards 2002, §5.5.1), so Q ≥ 2 (γ = 1/(2Q) ≤
/// 0.25); 1e15 is elastic to f64's precision.
pub const Q_BAND: Bound = Bound::Within(2.0, 1e15);

/// Reference frequencies accepted, Hz.
pub const REFERENCE_FREQUENCY_BAND: Bound = Bound::Within(1e-3, 1e6);

/// How the ground dissipates.
#[derive(Debug, Clone, Copy, PartialEq)]
pub enum Damping {
    /// The paper's constant loss factor γ: complex speeds c(1 + iγ),
    /// frequency independent (Eq 11).
    LossFactor,
    /// Constant Q with its causal velocity dispersion (module notes):
    /// c(ω) = c_ref [1 + ln(ω/ω_ref)/(πQ) + i/(2Q)], pygrt-kit's law.
    ConstantQ {
        /// Q of P waves.
        q_p: f64,
        /// Q of S waves.
        q_s: f64,
        /// f_ref = ω_ref/2π, Hz: where the speeds are the file's.
        reference_hz: f64,
    },
}

/// [`Damping::ConstantQ`]'s factor 1 + ln(ω/ω_ref)/(πQ) + i/(2Q). Below
/// ω_ref e^{−πQ/2}, where the linearised law's real part would fall under
/// 1/2 (and reach 0 at ω_ref e^{−πQ}: for Q = 10 that is 1.5e-7 ω_ref),
/// the logarithm is held at −πQ/2: a speed of half the reference one,
/// finite down to ω = 0.
pub fn constant_q_factor(q: f64, omega_ref: f64, omega: f64) -> Complex64 {
    let log = (omega / omega_ref)
        .ln()
        .max(-0.5 * std::f64::consts::PI * q);
    Complex64::new(1.0 + log / (std::f64::consts::PI * q), 0.5 / q)
}

/// The highest frequency at which a constant-Q ground's speeds are
/// checked, Hz (far above any grid's f_max).
const DISPERSION_CHECK_HZ: f64 = 1e7;

/// Constant Q keeps a solid at every frequency: with Q_p ≠ Q_s the
/// dispersive speeds' ratio c_l(ω)/c_t(ω) changes with ω, and where it
/// falls to (4/3)^½ (Poisson's ratio −1) or below the medium is no longer
/// elastic and Eq 11 has no Rayleigh root. The ratio is monotonic between
/// the law's floors ([`constant_q_factor`]), so checking it at both floors
/// and at [`DISPERSION_CHECK_HZ`] covers every frequency.
fn check_dispersive_solid(g: &Ground, q_p: f64, q_s: f64, reference_hz: f64) -> Result<()> {
    let w_ref = std::f64::consts::TAU * reference_hz;
    let ratio0 = g.longitudinal_speed() / g.shear_speed();
    let floor_hz = |q: f64| reference_hz * (-0.5 * std::f64::consts::PI * q).exp();
    for f in [floor_hz(q_p), floor_hz(q_s), DISPERSION_CHECK_HZ] {
        let w = std::f64::consts::TAU * f;
        let r = ratio0 * constant_q_factor(q_p, w_ref, w).re / constant_q_factor(q_s, w_ref, w).re;
        if r * r <= 4.0 / 3.0 * (1.0 + 1e-9) {
            return Err(crate::Error::invalid(
                super::check::MODEL,
                "q_p",
                super::check::fmt_value(q_p),
                format!(
                    "with q_s = {} the dispersive speeds give c_l/c_t = {:.4} at {} Hz \
                     (a solid needs more than (4/3)^1/2 = 1.1547): raise q_p towards q_s",
                    super::check::fmt_value(q_s),
                    r,
                    if f >= 0.01 {
                        format!("{f:.4}")
                    } else {
                        format!("{f:.3e}")
                    }
                ),
            ));
        }
    }
    Ok(())
}

/// Which Rayleigh wave speed to use.
#[derive(Debug, Clone, Copy, PartialEq, Eq, Default, serde::Serialize)]
#[serde(rename_all = "lowercase")]
pub enum RayleighSpeed {
    /// Exact root of the Rayleigh equation for the ground's Poisson ratio.
    #[default]
    Exact,
    /// The paper's c_R = 0.92 c_t, whatever the Poisson ratio.
    Paper,
}

/// Densities accepted, kg/m³: far beyond any soil or rock (1e3-3e3) both
/// ways, yet every wave speed stays finite and non-zero.
pub const DENSITY_BAND: Bound = Bound::Within(1e-3, 1e6);
/// Shear moduli accepted, Pa (soils 1e5-1e9, diamond 5e11).
pub const SHEAR_MODULUS_BAND: Bound = Bound::Within(1e-3, 1e13);

/// The paper's ratio c_R/c_t.
pub const PAPER_RAYLEIGH_RATIO: f64 = 0.92;

/// A homogeneous, weakly lossy elastic half space (Table 2), built only
/// by [`Ground::new`]: an unphysical ground cannot exist.
#[derive(Debug, Clone, Copy, PartialEq)]
pub struct Ground {
    density_kg_m3: f64,
    shear_modulus_pa: f64,
    poisson_ratio: f64,
    loss_factor: f64,
    damping: Damping,
}

/// Bulk and surface wave speeds, m/s.
#[derive(Debug, Clone, Copy, PartialEq, serde::Serialize)]
pub struct WaveSpeeds {
    /// Longitudinal (P) speed c_l.
    pub c_l: f64,
    /// Shear (S) speed c_t.
    pub c_t: f64,
    /// Rayleigh speed c_R.
    pub c_r: f64,
}

impl Ground {
    /// Checked constructor: density and μ > 0, −1 < σ < 1/2, 0 ≤ γ < 1.
    pub fn new(
        density_kg_m3: f64,
        shear_modulus_pa: f64,
        poisson_ratio: f64,
        loss_factor: f64,
    ) -> Result<Self> {
        Ok(Ground {
            density_kg_m3: require("density_kg_m3", density_kg_m3, DENSITY_BAND)?,
            shear_modulus_pa: require("shear_modulus_pa", shear_modulus_pa, SHEAR_MODULUS_BAND)?,
            poisson_ratio: require("poisson_ratio", poisson_ratio, Bound::Open(-1.0, 0.5))?,
            loss_factor: require("loss_factor", loss_factor, Bound::ClosedOpen(0.0, 1.0))?,
            damping: Damping::LossFactor,
        })
    }

    /// The same material with constant-Q damping (checked: Q_p, Q_s in
    /// [`Q_BAND`], f_ref in [`REFERENCE_FREQUENCY_BAND`]); its
    /// [`Self::loss_factor`] becomes 1/(2 max(Q_p, Q_s)), the smaller loss
    /// at f_ref (what the integration steps that follow pole widths need).
    pub fn with_constant_q(self, q_p: f64, q_s: f64, reference_hz: f64) -> Result<Self> {
        let q_p = require("q_p", q_p, Q_BAND)?;
        let q_s = require("q_s", q_s, Q_BAND)?;
        let reference_hz = require(
            "reference_frequency_hz",
            reference_hz,
            REFERENCE_FREQUENCY_BAND,
        )?;
        check_dispersive_solid(&self, q_p, q_s, reference_hz)?;
        Ok(Ground {
            loss_factor: 0.5 / q_p.max(q_s),
            damping: Damping::ConstantQ {
                q_p,
                q_s,
                reference_hz,
            },
            ..self
        })
    }

    /// How this ground dissipates.
    pub fn damping(&self) -> Damping {
        self.damping
    }

    /// For constant Q, its parameters in words ("constant Q: Q_p = 20,
    /// Q_s = 10 at f_ref = 50 Hz") for summaries and plots; None for a
    /// loss factor (whose reports are as they always were).
    pub fn damping_text(&self) -> Option<String> {
        match self.damping {
            Damping::LossFactor => None,
            Damping::ConstantQ {
                q_p,
                q_s,
                reference_hz,
            } => Some(format!(
                "constant Q: Q_p = {q_p}, Q_s = {q_s} at f_ref = {reference_hz} Hz"
            )),
        }
    }

    /// True for constant Q: the complex speeds change with frequency.
    pub fn is_dispersive(&self) -> bool {
        matches!(self.damping, Damping::ConstantQ { .. })
    }

    /// The complex factors a_p(ω), a_s(ω) of the P and S speeds, c(ω) =
    /// c · a(ω) (e^{+iωt}): 1 + iγ for a loss factor, the constant-Q law
    /// ([`constant_q_factor`]) otherwise.
    pub fn speed_factors(&self, omega: f64) -> (Complex64, Complex64) {
        match self.damping {
            Damping::LossFactor => {
                let d = Complex64::new(1.0, self.loss_factor);
                (d, d)
            }
            Damping::ConstantQ {
                q_p,
                q_s,
                reference_hz,
            } => {
                let w_ref = std::f64::consts::TAU * reference_hz;
                (
                    constant_q_factor(q_p, w_ref, omega),
                    constant_q_factor(q_s, w_ref, omega),
                )
            }
        }
    }

    /// The same ground with another loss factor (checked). Refused for a
    /// constant-Q ground: a loss factor is the other damping law, and
    /// replacing one by the other silently would change the physics.
    pub fn with_loss_factor(self, loss_factor: f64) -> Result<Self> {
        if let Damping::ConstantQ { q_p, q_s, .. } = self.damping {
            return Err(crate::Error::Usage(format!(
                "a loss factor ({loss_factor}) cannot be set on a ground with damping = \"constant-q\" \
                 (q_p = {q_p}, q_s = {q_s}): edit q_p and q_s in the ground file, or use a ground \
                 file with loss_factor (damping = \"loss-factor\") to sweep or override it"
            )));
        }
        Ground::new(
            self.density_kg_m3,
            self.shear_modulus_pa,
            self.poisson_ratio,
            loss_factor,
        )
    }

    /// Mass density ρ, kg/m³.
    pub fn density_kg_m3(&self) -> f64 {
        self.density_kg_m3
    }

    /// Lamé shear modulus μ, Pa.
    pub fn shear_modulus_pa(&self) -> f64 {
        self.shear_modulus_pa
    }

    /// Poisson's ratio σ, −1 < σ < 1/2.
    pub fn poisson_ratio(&self) -> f64 {
        self.poisson_ratio
    }

    /// Loss factor γ, 0 ≤ γ < 1 (Eq 11: k_R → k_R(1 + iγ)); for constant Q,
    /// 1/(2 max(Q_p, Q_s)), the smaller loss at the reference frequency.
    pub fn loss_factor(&self) -> f64 {
        self.loss_factor
    }

    /// Lamé's first parameter λ = 2μσ/(1 − 2σ), Pa.
    pub fn lambda_pa(&self) -> f64 {
        2.0 * self.shear_modulus_pa * self.poisson_ratio / (1.0 - 2.0 * self.poisson_ratio)
    }

    /// c_t = (μ/ρ)^{1/2}, m/s.
    pub fn shear_speed(&self) -> f64 {
        (self.shear_modulus_pa / self.density_kg_m3).sqrt()
    }

    /// c_l = ((λ + 2μ)/ρ)^{1/2}, m/s.
    pub fn longitudinal_speed(&self) -> f64 {
        ((self.lambda_pa() + 2.0 * self.shear_modulus_pa) / self.density_kg_m3).sqrt()
    }

    /// All three speeds, with c_R chosen by `mode`.
    pub fn wave_speeds(&self, mode: RayleighSpeed) -> WaveSpeeds {
        let c_t = self.shear_speed();
        let ratio = match mode {
            RayleighSpeed::Exact => rayleigh_ratio(self.poisson_ratio),
            RayleighSpeed::Paper => PAPER_RAYLEIGH_RATIO,
        };
        WaveSpeeds {
            c_l: self.longitudinal_speed(),
            c_t,
            c_r: ratio * c_t,
        }
    }
}

/// Newton steps on the Rayleigh cubic from the elastic root: the complex
/// root moves by O(|1/Q_p − 1/Q_s|), and Newton converges quadratically
/// from there (a bound: 8 steps are far more than enough for Q ≥ 2).
const COMPLEX_ROOT_STEPS: usize = 8;

/// The complex Rayleigh speed of a ground at ω over its elastic shear
/// speed, c_R(ω)/c_t: a_s(ω) (y)^{1/2}, y the root of the Rayleigh cubic
/// y³ − 8y² + (24 − 16q)y − 16(1 − q) = 0 with the complex
/// q = (c_t a_s/(c_l a_p))² ([`super::rayleigh_function`]), by Newton from
/// the elastic root of the real parts. With a_p = a_s (a loss factor, or
/// Q_p = Q_s) q is real and this is rayleigh_ratio(σ) · a_s.
pub fn complex_rayleigh_factor(ground: &Ground, omega: f64) -> Complex64 {
    let (a_p, a_s) = ground.speed_factors(omega);
    let q = (ground.shear_speed() * a_s / (ground.longitudinal_speed() * a_p)).powi(2);
    let sigma_re = {
        let r2 = 1.0 / q.re;
        (r2 - 2.0) / (2.0 * (r2 - 1.0))
    };
    let mut y = Complex64::new(rayleigh_ratio(sigma_re).powi(2), 0.0);
    for _ in 0..COMPLEX_ROOT_STEPS {
        let p = super::rayleigh_function::rayleigh_cubic_complex(y, q);
        let dp = (3.0 * y - 16.0) * y + (24.0 - 16.0 * q);
        y -= p / dp;
    }
    a_s * y.sqrt()
}

#[cfg(test)]
mod tests {
    use super::*;
    use std::f64::consts::PI;

    fn sand() -> Ground {
        Ground::new(1800.0, 4.0e7, 0.25, 0.05).unwrap()
    }

    /// Table 2 of the paper: 258.2, 149.1, 137.2 m/s (paper mode), to 0.1 m/s.
    /// (0.92 c_t is 137.15 m/s; the paper's 137.2 is 0.92 × the rounded 149.1.)
    #[test]
    fn table2_speeds() {
        let s = sand().wave_speeds(RayleighSpeed::Paper);
        assert!((s.c_l - 258.2).abs() < 0.1, "{s:?}");
        assert!((s.c_t - 149.1).abs() < 0.1, "{s:?}");
        assert!((s.c_r - 137.2).abs() < 0.1, "{s:?}");
        assert!((s.c_r - 0.92 * 149.1).abs() < 0.1);
    }

    /// σ = 0.25 (λ = μ): the exact root is (2 − 2/√3)^{1/2} c_t.
    #[test]
    fn exact_root_for_quarter_poisson() {
        let expect = (2.0 - 2.0 / 3f64.sqrt()).sqrt();
        assert!((rayleigh_ratio(0.25) - expect).abs() < 1e-14);
        let s = sand().wave_speeds(RayleighSpeed::Exact);
        assert!((s.c_r - expect * s.c_t).abs() < 1e-10);
    }

    /// The root satisfies the Rayleigh equation in its irrational form
    /// (2 − ξ²)² = 4 (1 − q²ξ²)^{1/2} (1 − ξ²)^{1/2} across the whole range
    /// of σ, and tends to the known limits: ≈ 0.9553 at σ = 0.5 (incompressible)
    /// and ≈ 0.874 at σ = 0 (Viktorov's approximation (0.87 + 1.12σ)/(1 + σ)
    /// is within 0.5%).
    #[test]
    fn root_solves_rayleigh_equation_for_all_sigma() {
        for i in 1..150 {
            let sigma = -1.0 + i as f64 * 0.01;
            let xi = rayleigh_ratio(sigma);
            let q2 = (1.0 - 2.0 * sigma) / (2.0 * (1.0 - sigma));
            let x = xi * xi;
            let lhs = (2.0 - x).powi(2);
            let rhs = 4.0 * (1.0 - q2 * x).sqrt() * (1.0 - x).sqrt();
            assert!((lhs - rhs).abs() < 1e-12, "sigma {sigma}: {lhs} vs {rhs}");
            assert!(xi > 0.0 && xi < 1.0);
            let viktorov = (0.87 + 1.12 * sigma) / (1.0 + sigma);
            if sigma >= 0.0 {
                assert!((xi - viktorov).abs() < 0.005 * viktorov, "sigma {sigma}");
            }
        }
        assert!((rayleigh_ratio(0.499999) - 0.9553).abs() < 1e-3);
    }

    /// The constant-Q law (Kramers-Kronig dispersion, Aki & Richards 2002
    /// §5.5.1): at ω_ref the speed is the reference one with the loss
    /// 1/(2Q) (the loss-factor ground with γ = 1/(2Q)); at 2ω_ref its real
    /// part is 1 + ln 2/(πQ); below ω_ref e^{−πQ/2} it is held at 1/2, so
    /// ω = 0 is finite.
    #[test]
    fn constant_q_law() {
        let q = sand().with_constant_q(20.0, 10.0, 50.0).unwrap();
        let w_ref = std::f64::consts::TAU * 50.0;
        let (a_p, a_s) = q.speed_factors(w_ref);
        assert_eq!(
            (a_p, a_s),
            (Complex64::new(1.0, 0.025), Complex64::new(1.0, 0.05))
        );
        let (a_p, a_s) = q.speed_factors(2.0 * w_ref);
        let ln2 = 2f64.ln();
        assert!((a_s.re - (1.0 + ln2 / (PI * 10.0))).abs() < 1e-15);
        assert!((a_p.re - (1.0 + ln2 / (PI * 20.0))).abs() < 1e-15);
        for w in [0.0, 1e-300, w_ref * (-0.5 * PI * 10.0).exp() * 0.999] {
            let (a_p, a_s) = q.speed_factors(w);
            assert!(
                (a_s.re - 0.5).abs() < 1e-12 && a_p.re >= 0.5,
                "{w}: {a_s} {a_p}"
            );
        }
        assert_eq!(q.loss_factor(), 0.025);
        assert!(q.is_dispersive() && !sand().is_dispersive());
        assert_eq!(
            sand().speed_factors(123.0),
            (Complex64::new(1.0, 0.05), Complex64::new(1.0, 0.05))
        );
        // A loss factor cannot be set on a constant-Q ground.
        let e = q.with_loss_factor(0.1).unwrap_err().to_string();
        assert!(e.contains("constant-q") && e.contains("q_p = 20"), "{e}");
        assert!(sand().with_constant_q(1.0, 10.0, 50.0).is_err());
        assert!(sand().with_constant_q(20.0, f64::NAN, 50.0).is_err());
        assert!(sand().with_constant_q(20.0, 10.0, 0.0).is_err());
    }

    /// The complex Rayleigh speed: with Q_p = Q_s, the elastic ratio times
    /// the common factor; with Q_p ≠ Q_s, a root of the complex Rayleigh
    /// equation in its irrational form (2 − ξ²)² = 4(1 − qξ²)^{1/2}(1 − ξ²)^{1/2},
    /// ξ = c_R/c_t(ω), its loss between those of P and S.
    #[test]
    fn complex_rayleigh_speed() {
        let w = std::f64::consts::TAU * 20.0;
        let equal = sand().with_constant_q(10.0, 10.0, 50.0).unwrap();
        let (_, a) = equal.speed_factors(w);
        let c = complex_rayleigh_factor(&equal, w);
        assert!((c - rayleigh_ratio(0.25) * a).norm() < 1e-14);
        let unequal = sand().with_constant_q(20.0, 10.0, 50.0).unwrap();
        let (a_p, a_s) = unequal.speed_factors(w);
        let xi = complex_rayleigh_factor(&unequal, w) / a_s;
        let q = (unequal.shear_speed() * a_s / (unequal.longitudinal_speed() * a_p)).powi(2);
        let x = xi * xi;
        let (lhs, rhs) = (
            (2.0 - x).powi(2),
            4.0 * (1.0 - q * x).sqrt() * (1.0 - x).sqrt(),
        );
        assert!((lhs - rhs).norm() < 1e-13, "{lhs} vs {rhs}");
        let loss = |a: Complex64| a.im / a.re;
        let g_r = loss(complex_rayleigh_factor(&unequal, w));
        assert!(g_r > loss(a_p) && g_r < loss(a_s), "{g_r}");
    }

    #[test]
    fn refuses_unphysical_ground() {
        assert!(Ground::new(1800.0, 4e7, 0.5, 0.05).is_err());
        assert!(Ground::new(1800.0, 4e7, -1.0, 0.05).is_err());
        assert!(Ground::new(0.0, 4e7, 0.25, 0.05).is_err());
        assert!(Ground::new(1800.0, 4e7, 0.25, 1.0).is_err());
        assert!(Ground::new(1800.0, f64::NAN, 0.25, 0.05).is_err());
        // Physically absurd (the wave speeds would be 0 or infinite).
        assert!(Ground::new(1800.0, 5e-324, 0.25, 0.05).is_err());
        assert!(Ground::new(5e-324, 4e7, 0.25, 0.05).is_err());
        assert!(Ground::new(1800.0, 1e300, 0.25, 0.05).is_err());
    }
}
