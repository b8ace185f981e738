//! The vehicle body over a wheel station: held still (the paper's 'body
//! still' approximation, Eqs 3-7, the default) or free to bounce on its
//! suspension, the two-degree-of-freedom quarter car the paper starts from
//! ("as a 2-DOF system, QCM responds well at both 'wheel hop' and 'body
//! bounce' natural frequencies", Section 2.1; e.g. Wong, *Theory of Ground
//! Vehicles*, 4th ed., 2008, Section 7.2; Gillespie, *Fundamentals of
//! Vehicle Dynamics*, 1992, Ch. 5).
//!
//! # Formula
//!
//! With a sprung (body) mass M_b on the suspension (K_s, B_s) over the
//! wheel (M_w) on its tyre or road-wheel rubber (K_t):
//!
//! ```text
//! M_b z̈_b + B_s (ż_b − ż_w) + K_s (z_b − z_w) = 0
//! M_w z̈_w + B_s (ż_w − ż_b) + K_s (z_w − z_b) + K_t (z_w − z_r) = 0
//! ```
//!
//! With the transform of Eq 2 (d/dt → iω, s = iω) and C = K_s + iωB_s the
//! body eliminates to a spring in series with its own inertia,
//!
//! ```text
//! z_b = C z_w / (M_b s² + C),     C_eff = C · M_b s² / (M_b s² + C),
//! Z_2(ω) = z_w/z_r = K_t / (M_w s² + C_eff + K_t),
//! F_t/z_r = 2 K_t (Z_2 − 1) = −2 K_t (M_w s² + C_eff) / (M_w s² + C_eff + K_t),
//! ```
//!
//! the force of Eq 4, F_t = 2 K_t (z_w − z_r) (two wheels per axle), the
//! paper's definition and sign. As M_b → ∞, C_eff → C and Z_2 → Eq 6's Z:
//! the 'body still' model is the limit. The body mass per wheel station
//! follows the paper's assumption 2 ("total vehicle mass is distributed
//! evenly over all the wheel stations"): M_b = M_v/N_w − M_w with N_w = 2N
//! wheels on N axles (Table 1 counts both sides: 14 wheels, 7 axles, for
//! Leopard 1), the wheel's own mass being unsprung.

use num_complex::Complex64;

use super::check::{require, Bound};
use super::quarter_car::QuarterCar;
use crate::Result;

/// Body masses per wheel station, kg (a toy to a million tonnes).
pub const BODY_MASS_BAND: Bound = Bound::Within(1e-3, 1e9);

/// How the body above each wheel station moves.
#[derive(Debug, Clone, Copy, PartialEq, Default, serde::Serialize)]
#[serde(rename_all = "kebab-case")]
pub enum Body {
    /// Held still: the paper's 1-DOF model (Eqs 3-7).
    #[default]
    Still,
    /// A sprung mass per wheel station bouncing on the suspension: the
    /// 2-DOF quarter car.
    TwoDof {
        /// Sprung mass per wheel station M_b, kg.
        mass_kg: f64,
    },
}

impl Body {
    /// The spellings accepted in a vehicle file's `[body] model`.
    pub const NAMES: &'static [&'static str] = &["still", "two-dof"];

    /// A 2-DOF body of `mass_kg` per wheel station (checked: [`BODY_MASS_BAND`]).
    pub fn two_dof(mass_kg: f64) -> Result<Self> {
        Ok(Body::TwoDof {
            mass_kg: require("body.mass_kg", mass_kg, BODY_MASS_BAND)?,
        })
    }

    /// The TOML spelling.
    pub fn name(&self) -> &'static str {
        match self {
            Body::Still => "still",
            Body::TwoDof { .. } => "two-dof",
        }
    }

    /// F_t/z_r, N/m, the axle force per unit input of `wheel` under this
    /// body: Eq 7 for [`Body::Still`] (bit for bit
    /// [`QuarterCar::axle_force_per_input`]), [`two_dof_axle_force_per_input`]
    /// for [`Body::TwoDof`].
    pub fn axle_force_per_input(&self, wheel: &QuarterCar, omega: f64) -> Complex64 {
        match *self {
            Body::Still => wheel.axle_force_per_input(omega),
            Body::TwoDof { mass_kg } => two_dof_axle_force_per_input(wheel, mass_kg, omega),
        }
    }

    /// The undamped natural frequencies of this body on `wheel`, Hz: for
    /// the 2-DOF body (body bounce, wheel hop) from
    /// [`two_dof_modes_hz`]; for the still body, (None, Eq 6's wheel hop).
    pub fn modes_hz(&self, wheel: &QuarterCar) -> (Option<f64>, f64) {
        match *self {
            Body::Still => (None, wheel.wheel_hop_hz()),
            Body::TwoDof { mass_kg } => {
                let (b, h) = two_dof_modes_hz(wheel, mass_kg);
                (Some(b), h)
            }
        }
    }
}

/// The 2-DOF axle force per unit input, N/m (module formula):
/// −2 K_t (M_w s² + C_eff)/(M_w s² + C_eff + K_t), s = iω, written without
/// the cancellation of Z_2 − 1. `body_mass_kg` must be finite (the still body
/// is [`QuarterCar::axle_force_per_input`]).
pub fn two_dof_axle_force_per_input(
    wheel: &QuarterCar,
    body_mass_kg: f64,
    omega: f64,
) -> Complex64 {
    let k_t = wheel.tyre_stiffness_n_m();
    let c = Complex64::new(
        wheel.suspension_stiffness_n_m(),
        omega * wheel.suspension_damping_n_s_m(),
    );
    let body = -body_mass_kg * omega * omega;
    // C M_b s²/(M_b s² + C); at ω = 0 the body rides along: 0 (C = K_s ≠ 0).
    let c_eff = c * body / (c + body);
    let wheel_term = c_eff - wheel.wheel_mass_kg() * omega * omega;
    -2.0 * k_t * wheel_term / (wheel_term + k_t)
}

/// The undamped natural frequencies (body bounce, wheel hop) of the 2-DOF
/// quarter car, Hz: the roots in ω² of its characteristic polynomial
///
/// ```text
/// M_b M_w ω⁴ − (M_b (K_s + K_t) + M_w K_s) ω² + K_s K_t = 0,
/// ```
///
/// the lower root taken as K_s K_t/(M_b M_w ω²_high) (no cancellation).
/// For M_b ≫ M_w the bounce tends to (K_s K_t/((K_s + K_t) M_b))^{1/2}/2π.
pub fn two_dof_modes_hz(wheel: &QuarterCar, body_mass_kg: f64) -> (f64, f64) {
    let (m_b, m_w) = (body_mass_kg, wheel.wheel_mass_kg());
    let (k_s, k_t) = (wheel.suspension_stiffness_n_m(), wheel.tyre_stiffness_n_m());
    let a = m_b * m_w;
    let b = m_b * (k_s + k_t) + m_w * k_s;
    let c = k_s * k_t;
    let high = (b + (b * b - 4.0 * a * c).sqrt()) / (2.0 * a);
    let low = c / (a * high);
    let hz = |w2: f64| w2.sqrt() / std::f64::consts::TAU;
    (hz(low), hz(high))
}

#[cfg(test)]
mod tests {
    use super::*;
    use std::f64::consts::TAU;

    fn leopard() -> QuarterCar {
        QuarterCar::new(317.0, 4.45e5, 2.5e6, 1.25e4).unwrap()
    }

    /// Leopard 1's sprung mass per wheel station: M_v/N_w − M_w
    /// (Table 1: 42 500 kg on 14 wheels of 317 kg).
    const LEOPARD_BODY_KG: f64 = 42_500.0 / 14.0 - 317.0;

    /// The slow oracle: the module's two equations of motion, written for
    /// the displacements relative to the input, x = z_b − z_r and
    /// y = z_w − z_r (z_r = 1), so that Eq 4's F_t = 2 K_t y carries no
    /// cancellation:
    ///
    /// ```text
    /// (M_b s² + C) x − C y                 = −M_b s²
    /// −C x + (M_w s² + C + K_t) y          = −M_w s²
    /// ```
    ///
    /// solved as a 2x2 complex linear system by Gaussian elimination with
    /// partial pivoting.
    fn oracle(q: &QuarterCar, m_b: f64, omega: f64) -> Complex64 {
        let s = Complex64::new(0.0, omega);
        let c = q.suspension_damping_n_s_m() * s + q.suspension_stiffness_n_m();
        let k_t = q.tyre_stiffness_n_m();
        let m_w = q.wheel_mass_kg();
        let mut a = [
            [m_b * s * s + c, -c, -m_b * s * s],
            [-c, m_w * s * s + c + k_t, -m_w * s * s],
        ];
        if a[1][0].norm() > a[0][0].norm() {
            a.swap(0, 1);
        }
        let l = a[1][0] / a[0][0];
        let row0 = a[0];
        for (x, y) in a[1].iter_mut().zip(row0) {
            *x -= l * y;
        }
        let y = a[1][2] / a[1][1];
        2.0 * k_t * y
    }

    /// The closed form equals the numerically solved 2x2 system (1e-12
    /// relative), from below the body mode to far above the wheel hop.
    #[test]
    fn closed_form_equals_the_linear_system() {
        let q = leopard();
        for m_b in [LEOPARD_BODY_KG, 50.0, 1e6] {
            for f in [
                0.1, 0.5, 1.0, 1.88, 3.0, 5.9, 15.3, 23.08, 46.2, 156.0, 500.0,
            ] {
                let w = TAU * f;
                let (fast, slow) = (two_dof_axle_force_per_input(&q, m_b, w), oracle(&q, m_b, w));
                assert!(
                    (fast - slow).norm() <= 1e-12 * slow.norm(),
                    "M_b {m_b}, {f} Hz: {fast} vs {slow}"
                );
            }
        }
    }

    /// M_b → ∞: the 2-DOF force tends to Eq 7's, the relative difference
    /// falling as |C|/(M_b ω²) (to 1e-9 at 1e20 kg from 0.1 Hz up).
    #[test]
    fn infinite_body_is_the_body_still_model() {
        let q = leopard();
        for f in [0.1, 1.0, 5.9, 15.3, 23.08, 200.0, 1e4] {
            let w = TAU * f;
            let still = q.axle_force_per_input(w);
            let d = (two_dof_axle_force_per_input(&q, 1e20, w) - still).norm() / still.norm();
            assert!(d < 1e-9, "{f} Hz: {d}");
        }
        // And the approach is 1/M_b once M_b ω² ≫ |C|: ten times the mass,
        // a tenth of the gap.
        for f in [0.1, 1.0, 5.9, 15.3, 23.08, 200.0] {
            let w = TAU * f;
            let still = q.axle_force_per_input(w);
            let d9 = (two_dof_axle_force_per_input(&q, 1e9, w) - still).norm();
            let d10 = (two_dof_axle_force_per_input(&q, 1e10, w) - still).norm();
            assert!((d9 / d10 / 10.0 - 1.0).abs() < 2e-3, "{f} Hz: {d9} / {d10}");
        }
    }

    /// The issue's bar: at Leopard 1's track lines n V/a (V = 3.9 m/s,
    /// a = 0.169 m) the 2-DOF force differs from the body-still one by less
    /// than 1% (0.56% at n = 1, the largest, measured; falling as 1/n²);
    /// near the body mode, by more than 100%.
    #[test]
    fn small_at_the_track_lines_large_at_the_body_mode() {
        let q = leopard();
        let ratio = |f: f64| {
            let w = TAU * f;
            two_dof_axle_force_per_input(&q, LEOPARD_BODY_KG, w) / q.axle_force_per_input(w)
        };
        let f_tr = 3.9 / 0.169;
        for n in 1..=8 {
            let d = (ratio(n as f64 * f_tr) - 1.0).norm();
            assert!(d < 0.01, "line {n}: {d}");
        }
        let (body, _) = two_dof_modes_hz(&q, LEOPARD_BODY_KG);
        assert!((ratio(body) - 1.0).norm() > 1.0);
    }

    /// The modes: the roots make the undamped determinant vanish; the
    /// bounce is near its M_b ≫ M_w estimate (1.88 Hz for Leopard 1) and
    /// the 2-DOF force peaks near it; the wheel hop stays near Eq 6's 15.3 Hz.
    #[test]
    fn modes_are_the_roots_and_the_force_peaks_there() {
        let q = leopard();
        let (m_b, m_w) = (LEOPARD_BODY_KG, q.wheel_mass_kg());
        let (k_s, k_t) = (q.suspension_stiffness_n_m(), q.tyre_stiffness_n_m());
        let (body, hop) = two_dof_modes_hz(&q, m_b);
        for f in [body, hop] {
            let w2 = (TAU * f).powi(2);
            let det = (k_s - m_b * w2) * (k_s + k_t - m_w * w2) - k_s * k_s;
            assert!(det.abs() < 1e-9 * k_s * k_t, "{f} Hz: {det}");
        }
        let estimate = (k_s * k_t / ((k_s + k_t) * m_b)).sqrt() / TAU;
        assert!((body / estimate - 1.0).abs() < 0.02, "{body} vs {estimate}");
        assert!((hop - q.wheel_hop_hz()).abs() < 0.05 * q.wheel_hop_hz());
        let peak = (1..500)
            .map(|j| j as f64 * 0.01)
            .max_by(|a, b| {
                let m = |f: f64| two_dof_axle_force_per_input(&q, m_b, TAU * f).norm();
                m(*a).total_cmp(&m(*b))
            })
            .unwrap();
        assert!(
            (peak / body - 1.0).abs() < 0.15,
            "peak {peak} Hz, mode {body} Hz"
        );
    }

    /// At ω = 0 the free body rides along with the input: no dynamic force.
    #[test]
    fn static_input_lifts_the_whole_station() {
        let f = two_dof_axle_force_per_input(&leopard(), LEOPARD_BODY_KG, 0.0);
        assert!(f.norm() == 0.0, "{f}");
    }

    #[test]
    fn still_is_eq7_bit_for_bit() {
        let q = leopard();
        for f in [0.0, 1.0, 23.0] {
            let w = TAU * f;
            assert_eq!(
                Body::Still.axle_force_per_input(&q, w),
                q.axle_force_per_input(w)
            );
        }
        assert!(Body::two_dof(0.0).is_err() && Body::two_dof(f64::NAN).is_err());
    }
}
