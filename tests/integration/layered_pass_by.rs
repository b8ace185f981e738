//! The pass-by on layered ground (issue 16, "layered ground under a moving
//! vehicle"): the modal far field against the layered full wave field, the
//! level at the closest approach against the stationary record, each
//! mode's Doppler shift, and the commands that use it.

use std::f64::consts::TAU;

use seisig::model::pipeline::GreenFunction;
use seisig::model::{Axles, Scenario};
use seisig::signal::{self, PassBy, Record};

use crate::reference::*;

fn layered_case(vehicle: &str, ground: &str, loss: f64) -> Scenario {
    let mut sc = paper_case(vehicle);
    let path = format!("{}/tests/data/{ground}.toml", env!("CARGO_MANIFEST_DIR"));
    let (g, _) = seisig::config::load_ground(&path).unwrap();
    sc.site = g.site.with_loss_factor(loss).unwrap();
    sc.green = GreenFunction::Full;
    sc.vehicle = sc
        .vehicle
        .clone()
        .with_axles(Axles::from_spacings(&[]).unwrap());
    sc
}

/// Where the normal modes dominate the layered field, their sum equals it
/// (the slow, complete wave field of `velocity_per_force`, checked against
/// pygrt-kit) within 2%: the soft 2 m layer over sand with γ = 0.005, at
/// 60-200 m (k r of 60 to 1000) and 20, 35, 75-85 Hz (measured: at most
/// 1.1%, at 35 Hz and 60 m). The table of docs/layered-pass-by.md shows
/// where they do not (near a mode's cut-off, close to the source, on
/// lossy ground far away, where the half space's body waves win).
#[test]
fn modal_far_field_equals_the_layered_wave_field_where_modes_dominate() {
    let sc = layered_case("leopard1", "soft_layer", 0.005);
    let g = sc.layered();
    let mut worst: f64 = 0.0;
    for f in [20.0, 35.0, 75.0, 80.0, 85.0] {
        let w = TAU * f;
        for r in [60.0, 100.0, 200.0] {
            let err = (g.modal_velocity_per_force(w, r) / g.velocity_per_force(w, r) - 1.0).norm();
            worst = worst.max(err);
            assert!(err < 0.02, "{f} Hz, {r} m: modal sum off by {err}");
        }
    }
    eprintln!("worst {worst:.2e}");
}

/// The amplitude of the line at `f` Hz over [a, b) s (a whole number of
/// its periods): 2|Σ x e^{−iωt}|/N, exact for a steady line.
fn line_amplitude(r: &Record, f: f64, a: f64, b: f64) -> f64 {
    let fs = r.sample_rate_hz;
    let (i0, i1) = ((a * fs).round() as usize, (b * fs).round() as usize);
    let sum: num_complex::Complex64 = (i0..i1)
        .map(|i| num_complex::Complex64::from_polar(r.samples[i], -TAU * f * i as f64 / fs))
        .sum();
    2.0 * sum.norm() / (i1 - i0) as f64
}

/// At the closest approach of a slow vehicle (one Fuchs axle at 0.5 m/s,
/// its 20 Hz tread line, 60 m from the path over the soft layer with
/// γ = 0.005) the pass-by's line has the amplitude of the stationary
/// record at 60 m (`signal::stationary`, the full layered wave field)
/// within 2% (measured 0.4%, the modal sum's own difference there): over
/// 2 s around the arrival the distance changes by 5 mm and the Doppler
/// shift is below 1e-4.
#[test]
fn closest_approach_level_is_the_stationary_layered_field() {
    let mut sc = layered_case("fuchs", "soft_layer", 0.005);
    sc.vehicle = sc.vehicle.with_speed(0.5).unwrap();
    let f_tr = sc.vehicle.track_hz();
    assert!((f_tr - 20.0).abs() < 1e-9);
    let fs = 60.0;
    let pass = PassBy::new(60.0, -2.0, 2.0).unwrap();
    let r = signal::pass_by(&sc, &pass, fs).unwrap();
    // Emitted from 1 to 7 s at full strength; arrives 60 m / U later
    // (U between 60 and 150 m/s): 3.5-5.5 s holds only the steady part.
    let moving = line_amplitude(&r, f_tr, 3.5, 5.5);
    sc.range_m = 60.0;
    let still = signal::SteadyState::new(&sc, fs).unwrap().amplitudes()[1].1;
    eprintln!("pass-by {moving:.5e}, stationary {still:.5e}");
    assert!(
        (moving / still - 1.0).abs() < 0.02,
        "closest approach {moving}, stationary {still}"
    );
}

/// Each mode's line is Doppler-shifted at the mode's phase velocity, not
/// its group velocity: one Leopard 1 axle at 3.9 m/s over the soft layer
/// (γ = 0.005) 10 m from the path, its 23.1 Hz line, where the fundamental
/// is the only mode: approaching (x from −150 to −90 m, cos θ ≈ 0.996) and
/// receding its frequency is f/(1 ∓ V cos θ/c(f)), c the fundamental's
/// phase velocity (`fundamental_phase_velocity`, checked against disba),
/// within 1e-3 (a twentieth of the shift); with the group velocity instead
/// the shift would be 28% larger (measured; asserted: more than 8%).
#[test]
fn each_mode_is_doppler_shifted_at_its_phase_velocity() {
    let mut sc = layered_case("leopard1", "soft_layer", 0.005);
    let v = sc.vehicle.speed_m_s();
    sc.vehicle = sc.vehicle.with_speed(v).unwrap();
    let f_tr = sc.vehicle.track_hz();
    let fs = 80.0;
    let pass = PassBy::new(10.0, -160.0, 160.0).unwrap();
    let r = signal::pass_by(&sc, &pass, fs).unwrap();
    let g = sc.layered();
    assert_eq!(g.modes(TAU * f_tr).len(), 1);
    let c = |f: f64| g.fundamental_phase_velocity(f).unwrap();
    // Group velocity at f_tr from the dispersion curve: 1/U = d(f/c)/df.
    let h = 0.01;
    let slowness = |f: f64| f / c(f);
    let u = 2.0 * h / (slowness(f_tr + h) - slowness(f_tr - h));
    for (x0, x1, sign) in [(-150.0, -90.0, 1.0), (90.0, 150.0, -1.0)] {
        let xm: f64 = 0.5 * (x0 + x1);
        let cos = xm.abs() / xm.hypot(10.0);
        // Received at t = τ + ρ/U: the window of emission x0..x1.
        let t = |x: f64| (x + 160.0) / v + x.hypot(10.0) / u;
        let seen = signal::dominant_frequency(&r, t(x0), t(x1), 15.0, 30.0);
        // Solve f = f_tr/(1 − sign V cos θ/c(f)).
        let mut f = f_tr;
        for _ in 0..20 {
            f = f_tr / (1.0 - sign * v * cos / c(f));
        }
        let by_group = f_tr / (1.0 - sign * v * cos / u);
        eprintln!(
            "{sign}: seen {seen} Hz, phase velocity {f}, group velocity {by_group} (c {}, U {u})",
            c(f)
        );
        assert!((seen / f - 1.0).abs() < 1e-3, "seen {seen}, expected {f}");
        assert!((by_group - f_tr).abs() > 1.08 * (f - f_tr).abs());
    }
}

/// The stdout of a run that must succeed.
fn stdout_of(dir: &std::path::Path, args: &[&str]) -> String {
    let out = seisig(dir).args(args).output().unwrap();
    assert!(
        out.status.success(),
        "{}",
        String::from_utf8_lossy(&out.stderr)
    );
    String::from_utf8(out.stdout).unwrap()
}

const SOFT: &str = concat!(env!("CARGO_MANIFEST_DIR"), "/tests/data/soft_layer.toml");

/// `signal --offset --green full` on a layered ground file writes the
/// modal pass-by (it was refused), and `levels --offset` on the same case
/// (the same `signal::pass_by`) reports the PPV of that record read back
/// (to 1e-6: the CSV's digits); `detect --pass-by` runs on it too, its
/// closest approach arriving at the fundamental mode's group velocity.
#[test]
fn commands_run_the_layered_pass_by() {
    let dir = tempfile::tempdir().unwrap();
    let case = [
        "--vehicle",
        "leopard1",
        "--ground",
        SOFT,
        "--green",
        "full",
        "--from",
        "-20",
        "--to",
        "20",
        "--sample-rate",
        "250",
    ];
    let mut args = vec!["signal", "--offset", "15", "--csv", "p.csv"];
    args.extend(case);
    let text = stdout_of(dir.path(), &args);
    assert!(text.contains("pass-by at 15 m"), "{text}");
    assert!(
        text.contains("the pass-by is the modal far field"),
        "{text}"
    );
    let mut args = vec!["levels", "--offset", "15"];
    args.extend(case);
    let model = stdout_of(dir.path(), &args);
    let record = stdout_of(dir.path(), &["levels", "p.csv"]);
    let ppv = |text: &str| -> f64 {
        let line = text.lines().find(|l| l.contains("PPV")).unwrap();
        line.split_whitespace().nth(1).unwrap().parse().unwrap()
    };
    assert!(ppv(&model) > 0.0);
    assert!(
        (ppv(&model) / ppv(&record) - 1.0).abs() < 1e-6,
        "{model}\n{record}"
    );
    let out = seisig(dir.path())
        .args([
            "detect",
            "--vehicle",
            "leopard1",
            "--ground",
            SOFT,
            "--green",
            "full",
            "--noise",
            "nlnm",
            "--pass-by",
            "--drive",
            "-10:10",
            "--ranges",
            "15:20:2",
            "--band",
            "5:100",
            "--sample-rate",
            "256",
            "--csv",
            "d.csv",
        ])
        .assert()
        .success();
    let csv = std::fs::read_to_string(dir.path().join("d.csv")).unwrap();
    assert_eq!(csv.lines().count(), 3, "{csv}\n{:?}", out.get_output());
    // The closest approach arrives 15 m / U after the vehicle is there, U
    // the fundamental mode's group velocity at V/a (from the elastic
    // dispersion curve; the losses move it by well under 1%).
    let row: Vec<&str> = csv.lines().nth(1).unwrap().split(',').collect();
    let closest: f64 = row[6].parse().unwrap();
    let (g, _) = seisig::config::load_ground(SOFT).unwrap();
    let g = g.site.layered_ground();
    let f = 3.9 / 0.169;
    let slowness = |f: f64| f / g.fundamental_phase_velocity(f).unwrap();
    let u = 0.02 / (slowness(f + 0.01) - slowness(f - 0.01));
    let expect = 10.0 / 3.9 + 15.0 / u;
    assert!(
        (closest - expect).abs() < 0.01 * 15.0 / u,
        "closest_s {closest}, expected {expect}"
    );
}
