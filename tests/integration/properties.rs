//! Physical properties of the model: linearity, scaling with distance and
//! speed, continuity through resonance, limits at ω = 0.

use std::f64::consts::TAU;

use seisig::model::pipeline::Transform;
use seisig::model::{Profile, RayleighGreen};

use crate::reference::*;

/// Eqs 2, 7, 10, 11 are linear in z_max: every stage scales with the height.
#[test]
fn force_and_velocity_linear_in_profile_height() {
    let sc = paper_case("leopard1");
    let mut tall = sc.clone();
    let p = sc.vehicle.profile();
    tall.vehicle = tall
        .vehicle
        .clone()
        .with_profile(Profile::new(p.shape().clone(), p.pitch_m(), 2.5 * p.height_m()).unwrap());
    let (a, b) = (sc.compute().unwrap(), tall.compute().unwrap());
    for (x, y) in [
        (&a.force_axle, &b.force_axle),
        (&a.force_vehicle, &b.force_vehicle),
        (&a.velocity, &b.velocity),
    ] {
        for (u, v) in x.iter().zip(y) {
            assert!((2.5 * u - v).norm() <= 1e-12 * v.norm().max(1e-300));
        }
    }
}

/// Eq 11: |v_z| ∝ ρ^{-1/2} e^{-γ k_R ρ} at every bin.
#[test]
fn velocity_scales_with_distance() {
    let near = paper_case("leopard1");
    let a = near.compute().unwrap();
    let green = RayleighGreen::new(near.ground(), near.rayleigh);
    for rho in [30.0, 100.0] {
        let mut far = near.clone();
        far.range_m = rho;
        let b = far.compute().unwrap();
        for k in 1..a.frequency_hz.len() {
            let k_r = green.k_r(TAU * a.frequency_hz[k]);
            let expect = (near.range_m / rho).sqrt()
                * (-near.ground().loss_factor() * k_r * (rho - near.range_m)).exp();
            let got = b.velocity[k].norm() / a.velocity[k].norm();
            assert!(
                (got / expect - 1.0).abs() < 1e-10,
                "{rho} m, {} Hz: {got} vs {expect}",
                a.frequency_hz[k]
            );
        }
    }
}

/// The pulse lines move with speed: the track-input line and the Fuchs
/// velocity peak sit at V/a for every speed.
#[test]
fn peak_frequencies_scale_with_speed() {
    for v in [2.0, 3.9, 6.0, 9.0] {
        let mut sc = paper_case("leopard1");
        sc.vehicle = sc.vehicle.with_speed(v).unwrap();
        let s = sc.compute().unwrap();
        // Skip the mean's main lobe (|f| < 1/T) to find the first pulse line.
        let z = mag(&s.track_input);
        let start = (2.0 / sc.grid.window_s() / sc.grid.df_hz()) as usize;
        let (k, _) = argmax(&z[start..]);
        let f = s.frequency_hz[start + k];
        assert!(
            (f - v / 0.169).abs() <= PEAK_TOL_HZ,
            "V = {v}: line at {f} Hz, V/a = {}",
            v / 0.169
        );
    }
    for v in [2.5, 3.0, 3.9, 4.5] {
        let mut sc = paper_case("fuchs");
        sc.vehicle = sc.vehicle.with_speed(v).unwrap();
        let s = sc.compute().unwrap();
        let (k, _) = argmax(&mag(&s.velocity));
        assert!(
            (s.frequency_hz[k] - v / 0.025).abs() <= PEAK_TOL_HZ,
            "V = {v}: {} Hz",
            s.frequency_hz[k]
        );
    }
}

/// PHYSICS.md: F_t/z_r = 2K_t(Z − 1) is continuous through the wheel-hop
/// resonance (15.3 Hz for Leopard 1). The plain-arctan reading of Eq 6
/// flips sign there; the test shows it would catch that.
#[test]
fn axle_force_continuous_through_wheel_hop() {
    let sc = paper_case("leopard1");
    let q = sc.vehicle.wheel();
    let f0 = q.wheel_hop_hz();
    let naive = |w: f64| {
        let re = q.omega0_sq() - w * w;
        let im = 2.0 * w * q.alpha();
        let z =
            num_complex::Complex64::from_polar(q.omega_t_sq() / re.hypot(im), -(im / re).atan());
        2.0 * q.tyre_stiffness_n_m() * (z - 1.0)
    };
    let (mut worst, mut worst_naive) = (0.0_f64, 0.0_f64);
    let step = 1e-3;
    let mut f = f0 - 1.0;
    while f < f0 + 1.0 {
        let (a, b) = (
            q.axle_force_per_input(TAU * f),
            q.axle_force_per_input(TAU * (f + step)),
        );
        worst = worst.max((b - a).norm() / a.norm());
        worst_naive = worst_naive
            .max((naive(TAU * (f + step)) - naive(TAU * f)).norm() / naive(TAU * f).norm());
        f += step;
    }
    assert!(worst < 1e-3, "largest relative step {worst}");
    assert!(
        worst_naive > 0.5,
        "plain arctan should jump, largest step {worst_naive}"
    );
}

/// v_z(0) = 0 and every bin of every stage is finite, for both vehicles,
/// both Rayleigh modes, both transforms and grids that end off the bin grid.
#[test]
fn zero_frequency_and_no_nan() {
    for name in ["leopard1", "fuchs"] {
        for rayleigh in [
            seisig::model::RayleighSpeed::Exact,
            seisig::model::RayleighSpeed::Paper,
        ] {
            for transform in [Transform::Fft, Transform::Exact] {
                let mut sc = paper_case(name);
                sc.rayleigh = rayleigh;
                sc.transform = transform;
                sc.grid = sc.grid.with_fmax(199.95).unwrap();
                sc.grid = sc.grid.with_window(0.4321).unwrap();
                let s = sc.compute().unwrap();
                assert_eq!(s.velocity[0].norm(), 0.0);
                assert_eq!(*s.frequency_hz.last().unwrap(), 199.9);
                for col in [&s.track_input, &s.force_axle, &s.force_vehicle, &s.velocity] {
                    assert!(col.iter().all(|x| x.re.is_finite() && x.im.is_finite()));
                }
            }
        }
    }
}

/// The FFT path and the closed form give the same end result (|v_z|) to
/// the transform's tolerance: the later stages do not amplify its error
/// beyond the 0.1% bar relative to the velocity maximum.
#[test]
fn fft_and_exact_pipelines_agree() {
    for name in ["leopard1", "fuchs"] {
        let mut sc = paper_case(name);
        sc.transform = Transform::Fft;
        let a = sc.compute().unwrap();
        sc.transform = Transform::Exact;
        let b = sc.compute().unwrap();
        let max = argmax(&mag(&b.velocity)).1;
        let worst = a
            .velocity
            .iter()
            .zip(&b.velocity)
            .map(|(x, y)| (x - y).norm())
            .fold(0.0, f64::max);
        eprintln!(
            "observed: {name}: FFT pipeline within {:.2e} of the maximum",
            worst / max
        );
        for (x, y) in a.velocity.iter().zip(&b.velocity) {
            assert!((x - y).norm() <= FFT_REL_TOL * max);
        }
    }
}
