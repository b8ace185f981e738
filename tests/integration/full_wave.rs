//! The full-wave Green's function (`--green full`) against an independent
//! code: pygrt-kit 0.18.0 (generalised reflection-transmission coefficients
//! and discrete wavenumber integration), whose values were written once by
//! tools/reference/full_wave.py into tests/data/full_wave_pygrt.csv (the
//! versions, settings and every command are in full_wave_pygrt.md).

use std::collections::BTreeMap;
use std::f64::consts::TAU;

use num_complex::Complex64;
use seisig::config::load_ground;
use seisig::model::layered::LayeredGround;
use seisig::model::{RayleighGreen, RayleighSpeed};

use crate::layered::data;
use crate::tolerances::{
    EQ11_FAR_FIELD_VS_PYGRT_REL, PYGRT_CONVERGED, PYGRT_HALF_SPACE_REL, PYGRT_LAYERED_REL,
};

/// One stored point.
struct Point {
    case: String,
    freq_hz: f64,
    range_m: f64,
    /// u_z/F, m/N.
    u: Complex64,
    /// |A − B|/|B| between pygrt-kit's two accuracy settings.
    change: f64,
}

fn reference() -> Vec<Point> {
    let text = std::fs::read_to_string(data("full_wave_pygrt.csv")).unwrap();
    let mut lines = text.lines();
    assert_eq!(
        lines.next().unwrap(),
        "case,frequency_hz,range_m,re_u_m_per_n,im_u_m_per_n,abs_v_m_s_per_n,pygrt_change"
    );
    lines
        .map(|line| {
            let f: Vec<&str> = line.split(',').collect();
            let num = |i: usize| f[i].parse::<f64>().unwrap();
            Point {
                case: f[0].to_string(),
                freq_hz: num(1),
                range_m: num(2),
                u: Complex64::new(num(3), num(4)),
                change: num(6),
            }
        })
        .collect()
}

/// The ground of a stored case, as seisig reads it.
fn ground(case: &str) -> LayeredGround {
    let (file, loss) = match case {
        "sand_g0.05" => ("sand".to_string(), Some(0.05)),
        "sand_g0.001" => ("sand".to_string(), Some(0.001)),
        other => (data(&format!("{other}.toml")), None),
    };
    let mut g = load_ground(&file).unwrap().0.layered();
    if let Some(gamma) = loss {
        g.half_space = g.half_space.with_loss_factor(gamma).unwrap();
    }
    g
}

/// |v_z/F| (and the complex u_z/F: phases agree too, both codes use
/// e^{+iωt} with upward u_z for a downward force) within `tolerance`
/// ([`PYGRT_HALF_SPACE_REL`], [`PYGRT_LAYERED_REL`]) of pygrt-kit at every
/// converged point ([`PYGRT_CONVERGED`]), for each case and range, 1–200 Hz.
fn check_case(case: &str, tolerance: f64, min_points_per_range: usize) {
    let g = ground(case);
    let mut counts: BTreeMap<u64, usize> = BTreeMap::new();
    let mut worst = (0.0_f64, 0.0, 0.0);
    let mut worst_v = 0.0_f64;
    let mut errors = Vec::new();
    for p in reference().iter().filter(|p| p.case == case) {
        if p.change > PYGRT_CONVERGED {
            continue;
        }
        let omega = TAU * p.freq_hz;
        let u = g.displacement_per_force(omega, p.range_m);
        let v_ratio = g.velocity_per_force(omega, p.range_m).norm() / (omega * p.u.norm());
        worst_v = worst_v.max((v_ratio - 1.0).abs());
        assert!(
            (v_ratio - 1.0).abs() < tolerance,
            "{case}, {} Hz, {} m: |v_z/F| is {v_ratio} x pygrt-kit's",
            p.freq_hz,
            p.range_m
        );
        let complex_error = (u - p.u).norm() / p.u.norm();
        assert!(
            complex_error < tolerance,
            "{case}, {} Hz, {} m: u_z/F {u} vs pygrt-kit {} ({complex_error:.2e})",
            p.freq_hz,
            p.range_m,
            p.u
        );
        if complex_error > worst.0 {
            worst = (complex_error, p.freq_hz, p.range_m);
        }
        errors.push(complex_error);
        *counts.entry(p.range_m as u64).or_default() += 1;
    }
    errors.sort_by(f64::total_cmp);
    eprintln!(
        "observed: {case}: median {:.2e}, worst {:.2e} at {} Hz, {} m (|v_z/F| {worst_v:.2e}); points {counts:?}",
        errors.get(errors.len() / 2).copied().unwrap_or(0.0),
        worst.0, worst.1, worst.2
    );
    for range in [11, 30, 100] {
        let n = counts.get(&range).copied().unwrap_or(0);
        assert!(
            n >= min_points_per_range,
            "{case}: only {n} converged reference points at {range} m"
        );
    }
}

#[test]
fn homogeneous_sand_lossy_matches_pygrt() {
    check_case("sand_g0.05", PYGRT_HALF_SPACE_REL, 20);
}

#[test]
fn homogeneous_sand_nearly_elastic_matches_pygrt() {
    check_case("sand_g0.001", PYGRT_HALF_SPACE_REL, 35);
}

#[test]
fn soft_layer_matches_pygrt() {
    check_case("soft_layer", PYGRT_LAYERED_REL, 20);
}

#[test]
fn three_layers_matches_pygrt() {
    check_case("three_layers", PYGRT_LAYERED_REL, 20);
}

/// Eq 11 (its far-field Rayleigh wave) within
/// [`EQ11_FAR_FIELD_VS_PYGRT_REL`] of pygrt-kit's full wave
/// field once k_R ρ > 60, for the nearly elastic sand (γ = 0.001: with
/// γ = 0.05 the two loss laws, e^{−γk_Rρ} and complex speeds'
/// e^{−γk_Rρ/(1+γ²)}, drift apart by γ³k_Rρ).
#[test]
fn eq11_matches_pygrt_far_away() {
    let g = ground("sand_g0.001").half_space;
    let eq11 = RayleighGreen::new(&g, RayleighSpeed::Exact);
    let mut checked = 0;
    let mut worst = 0.0_f64;
    for p in reference().iter().filter(|p| p.case == "sand_g0.001") {
        let omega = TAU * p.freq_hz;
        if eq11.k_r(omega) * p.range_m <= 60.0 || p.change > PYGRT_CONVERGED {
            continue;
        }
        let ratio = eq11.velocity_per_force(omega, p.range_m).norm() / (omega * p.u.norm());
        worst = worst.max((ratio - 1.0).abs());
        assert!(
            (ratio - 1.0).abs() < EQ11_FAR_FIELD_VS_PYGRT_REL,
            "{} Hz, {} m (k_R rho = {:.0}): Eq 11 is {ratio} x pygrt-kit",
            p.freq_hz,
            p.range_m,
            eq11.k_r(omega) * p.range_m
        );
        checked += 1;
    }
    eprintln!("observed: Eq 11 against pygrt-kit, k_R rho > 60: worst {worst:.2e}");
    assert!(checked >= 30, "only {checked} points with k_R rho > 60");
}

/// `velocity_per_force_grid` (computed where the adaptive sampler needs it,
/// interpolated between) equals the wave field computed at every bin, to
/// its tolerance (what it measures is the error of a coarser quadratic than
/// the one it fills with), near and far, homogeneous and layered.
#[test]
fn adaptive_grid_equals_every_bin() {
    use seisig::model::layered::GRID_TOLERANCE;
    let d_omega = TAU * 0.1;
    for (case, r, n) in [
        ("sand_g0.05", 11.8, 2001),
        ("sand_g0.001", 100.0, 1001),
        ("three_layers", 11.8, 601),
        ("soft_layer", 300.0, 401),
    ] {
        let g = ground(case);
        let grid = g.velocity_per_force_grid(d_omega, n, r);
        let exact: Vec<Complex64> = (0..n)
            .map(|k| g.velocity_per_force(d_omega * k as f64, r))
            .collect();
        let max = exact.iter().map(|v| v.norm()).fold(0.0, f64::max);
        let worst = grid
            .iter()
            .zip(&exact)
            .map(|(a, b)| (a - b).norm() / b.norm().max(1e-8 * max))
            .fold(0.0, f64::max);
        eprintln!("{case} at {r} m: worst interpolation error {worst:.2e}");
        for (k, (a, b)) in grid.iter().zip(&exact).enumerate() {
            assert!(
                (a - b).norm() <= GRID_TOLERANCE * b.norm().max(1e-8 * max),
                "{case} at {r} m, {:.1} Hz: {a} interpolated, {b} computed",
                0.1 * k as f64
            );
        }
    }
}

/// Poisson ratio 0.45 (wet clay): the half space whose Rayleigh function
/// has a leaky zero on the contour's sheet.
#[test]
fn high_poisson_half_space_matches_pygrt() {
    check_case("wet_clay", PYGRT_HALF_SPACE_REL, 20);
}

/// A nearly incompressible (σ = 0.48) 1.5 m layer over stiffer ground.
#[test]
fn saturated_layer_matches_pygrt() {
    check_case("saturated_layer", PYGRT_LAYERED_REL, 20);
}

/// One stored constant-Q point (tests/data/full_wave_q_pygrt.csv).
struct QPoint {
    case: String,
    freq_hz: f64,
    reference_hz: f64,
    range_m: f64,
    u: Complex64,
    change: f64,
}

fn reference_q() -> Vec<QPoint> {
    let text = std::fs::read_to_string(data("full_wave_q_pygrt.csv")).unwrap();
    let mut lines = text.lines();
    assert_eq!(
        lines.next().unwrap(),
        "case,frequency_hz,reference_frequency_hz,range_m,re_u_m_per_n,im_u_m_per_n,abs_v_m_s_per_n,pygrt_change"
    );
    lines
        .map(|line| {
            let f: Vec<&str> = line.split(',').collect();
            let num = |i: usize| f[i].parse::<f64>().unwrap();
            QPoint {
                case: f[0].to_string(),
                freq_hz: num(1),
                reference_hz: num(2),
                range_m: num(3),
                u: Complex64::new(num(4), num(5)),
                change: num(7),
            }
        })
        .collect()
}

/// `ground` with every material's reference frequency set to `hz` (its
/// Q_p and Q_s kept); with `as_loss_factor`, each material instead with
/// the constant loss factor 1/(2 Q_s) (the same loss at f_ref, no
/// dispersion).
fn at_reference(g: &LayeredGround, hz: f64, as_loss_factor: bool) -> LayeredGround {
    use seisig::model::{Damping, Ground};
    let set = |m: &Ground| match m.damping() {
        Damping::ConstantQ { q_s, .. } if as_loss_factor => Ground::new(
            m.density_kg_m3(),
            m.shear_modulus_pa(),
            m.poisson_ratio(),
            0.5 / q_s,
        )
        .unwrap(),
        Damping::ConstantQ { q_p, q_s, .. } => m.with_constant_q(q_p, q_s, hz).unwrap(),
        Damping::LossFactor => panic!("not a constant-Q ground"),
    };
    let mut out = g.clone();
    for l in &mut out.layers {
        l.material = set(&l.material);
    }
    out.half_space = set(&g.half_space);
    out
}

/// Constant Q (`damping = "constant-q"`, pygrt-kit's law c(ω) = c [1 +
/// ln(ω/ω_ref)/(πQ) + i/(2Q)], Q_p = 2 Q_s): u_z/F (complex) within
/// `tolerance` of pygrt-kit at every converged point, at ω = ω_ref and at
/// ω = ω_ref/2; and the same grounds with the constant loss factor
/// 1/(2 Q_s) (no dispersion, Q_p = Q_s) fail that tolerance at most of the
/// points at ω_ref/2: the reference does tell the two laws apart.
fn check_q_case(case: &str, tolerance: f64, min_points_per_range: usize) {
    let base = load_ground(&data(&format!("{case}.toml")))
        .unwrap()
        .0
        .layered();
    let mut counts: BTreeMap<u64, usize> = BTreeMap::new();
    let mut errors = Vec::new();
    let (mut dispersive_points, mut constant_gamma_fails) = (0, 0);
    for p in reference_q().iter().filter(|p| p.case == case) {
        if p.change > PYGRT_CONVERGED {
            continue;
        }
        let omega = TAU * p.freq_hz;
        let g = at_reference(&base, p.reference_hz, false);
        let u = g.displacement_per_force(omega, p.range_m);
        let error = (u - p.u).norm() / p.u.norm();
        assert!(
            error < tolerance,
            "{case}, {} Hz (f_ref {} Hz), {} m: u_z/F {u} vs pygrt-kit {} ({error:.2e})",
            p.freq_hz,
            p.reference_hz,
            p.range_m,
            p.u
        );
        errors.push(error);
        if p.freq_hz < p.reference_hz {
            dispersive_points += 1;
            let plain = at_reference(&base, p.reference_hz, true);
            let u0 = plain.displacement_per_force(omega, p.range_m);
            if (u0 - p.u).norm() / p.u.norm() > tolerance {
                constant_gamma_fails += 1;
            }
        }
        *counts.entry(p.range_m as u64).or_default() += 1;
    }
    errors.sort_by(f64::total_cmp);
    eprintln!(
        "observed: {case} (constant Q): median {:.2e}, worst {:.2e}; constant γ fails {constant_gamma_fails} of {dispersive_points} points at f_ref/2; points {counts:?}",
        errors[errors.len() / 2],
        errors[errors.len() - 1]
    );
    assert!(
        2 * constant_gamma_fails > dispersive_points,
        "{case}: the constant loss factor fails at only {constant_gamma_fails} of {dispersive_points} points"
    );
    for range in [11, 30, 100] {
        let n = counts.get(&range).copied().unwrap_or(0);
        assert!(
            n >= min_points_per_range,
            "{case}: only {n} converged reference points at {range} m"
        );
    }
}

/// The paper's sand with Q_p = 20, Q_s = 10: Lamb's contour with the
/// complex Rayleigh root of unequal P and S factors.
#[test]
fn constant_q_half_space_matches_pygrt() {
    check_q_case("q_sand", PYGRT_HALF_SPACE_REL, 20);
}

/// The three-layer profile with Q_p = 2 Q_s in every layer.
#[test]
fn constant_q_layers_match_pygrt() {
    check_q_case("q_layers", PYGRT_LAYERED_REL, 20);
}

/// Constant Q against closed forms and limits, full wave field (half
/// space by Lamb's contour, and the three-layer profile): with Q_p = Q_s
/// = Q at ω_ref it is the loss-factor ground with γ = 1/(2Q) (the law's
/// definition); Q → ∞ (1e15) is the undamped ground (γ = 0) to 1e-9; the
/// half space's Rayleigh wave (its pole's part of the field: with Q = 10
/// the P wave, less damped, dominates the sum at 100 m, 100 Hz) travels at
/// c_R(1 + ln 2/(πQ)) at 2ω_ref (the Kramers-Kronig dispersion, Aki &
/// Richards 2002 §5.5.1) to first order: within (2Q)^{−2}, the
/// second-order term of ω/Re k for k = ω/(c_R a); and v_z(0) = 0.
#[test]
fn constant_q_limits_of_the_full_wave_field() {
    use seisig::model::lamb::LambGreen;
    use seisig::model::Ground;
    let (q, f_ref) = (10.0, 50.0);
    let sand = Ground::new(1800.0, 4.0e7, 0.25, 0.05).unwrap();
    let layered = ground("three_layers");
    let with = |g: &LayeredGround, f: &dyn Fn(Ground) -> Ground| {
        let mut out = g.clone();
        for l in &mut out.layers {
            l.material = f(l.material);
        }
        out.half_space = f(g.half_space);
        out
    };
    let q_of = |qq: f64| {
        move |m: Ground| {
            m.with_loss_factor(0.0)
                .unwrap()
                .with_constant_q(qq, qq, f_ref)
                .unwrap()
        }
    };
    let gamma_of = |g: f64| move |m: Ground| m.with_loss_factor(g).unwrap();
    for (f, r) in [(f_ref, 11.8), (f_ref, 100.0), (7.0, 30.0)] {
        let w = TAU * f;
        // At ω_ref (and, for γ = 1/(2Q) vs Q, only there).
        if f == f_ref {
            let a = LambGreen::new(&q_of(q)(sand)).displacement_per_force(w, r);
            let b = LambGreen::new(&gamma_of(0.5 / q)(sand)).displacement_per_force(w, r);
            assert!(
                (a - b).norm() < 1e-12 * b.norm(),
                "Lamb {f} Hz {r} m: {a} vs {b}"
            );
            let a = with(&layered, &q_of(q)).displacement_per_force(w, r);
            let b = with(&layered, &gamma_of(0.5 / q)).displacement_per_force(w, r);
            assert!(
                (a - b).norm() < 1e-12 * b.norm(),
                "layers {f} Hz {r} m: {a} vs {b}"
            );
        }
        let a = LambGreen::new(&q_of(1e15)(sand)).displacement_per_force(w, r);
        let b = LambGreen::new(&gamma_of(0.0)(sand)).displacement_per_force(w, r);
        assert!(
            (a - b).norm() < 1e-9 * b.norm(),
            "Lamb Q → ∞, {f} Hz {r} m: {a} vs {b}"
        );
        let a = with(&layered, &q_of(1e15)).displacement_per_force(w, r);
        let b = with(&layered, &gamma_of(0.0)).displacement_per_force(w, r);
        assert!(
            (a - b).norm() < 1e-9 * b.norm(),
            "layers Q → ∞, {f} Hz {r} m: {a} vs {b}"
        );
    }
    let lamb = LambGreen::new(&q_of(q)(sand));
    let c_r = RayleighGreen::new(&sand, RayleighSpeed::Exact).speeds().c_r;
    let w = TAU * 2.0 * f_ref;
    let (r, d) = (100.0, 0.05);
    let turn = (lamb.arrivals(w, r + d)[0] / lamb.arrivals(w, r)[0]).arg();
    let c = -w * d / turn;
    let expect = c_r * (1.0 + 2f64.ln() / (std::f64::consts::PI * q));
    eprintln!("observed: Lamb, constant Q, phase velocity at 2 f_ref {c} vs {expect}");
    assert!(
        (c / expect - 1.0).abs() < 1.0 / (2.0 * q).powi(2),
        "{c} vs {expect} (undispersed {c_r})"
    );
    assert_eq!(lamb.velocity_per_force(0.0, 11.8).norm(), 0.0);
    let grid = with(&layered, &q_of(q)).velocity_per_force_grid(TAU * 0.5, 41, 11.8);
    assert!(grid[0].norm() == 0.0 && grid.iter().all(|v| v.is_finite()));
}
