//! Issue 16, "the body and the track": the 2-DOF body and the tabulated or
//! Fourier link profile through every stage of the pipeline (every CSV
//! column of `spectrum`, the steady state of `signal`, the pass-by), each
//! against an independent calculation.

use std::f64::consts::{PI, TAU};

use num_complex::Complex64;
use seisig::model::body::two_dof_axle_force_per_input;
use seisig::model::pipeline::Transform;
use seisig::model::{Body, FourierSeries, Profile, Scenario};
use seisig::signal::{self, PassBy, SteadyState};

use crate::reference::*;

/// The 2-DOF axle force per unit input, written here from the two
/// equations of motion by Cramer's rule (independent of the library's
/// series-spring form): z_w = K_t D_b/(D_b D_w − C²), D_b = M_b s² + C,
/// D_w = M_w s² + C + K_t, F = 2 K_t (z_w − 1).
fn cramer(sc: &Scenario, m_b: f64, omega: f64) -> Complex64 {
    let q = sc.vehicle.wheel();
    let s = Complex64::new(0.0, omega);
    let c = q.suspension_damping_n_s_m() * s + q.suspension_stiffness_n_m();
    let k_t = q.tyre_stiffness_n_m();
    let d_b = m_b * s * s + c;
    let d_w = q.wheel_mass_kg() * s * s + c + k_t;
    let z_w = k_t * d_b / (d_b * d_w - c * c);
    2.0 * k_t * (z_w - 1.0)
}

/// Leopard 1's sprung mass per wheel station (Table 1, assumption 2):
/// 42 500 kg / 14 wheels − 317 kg.
const LEOPARD_BODY_KG: f64 = 42_500.0 / 14.0 - 317.0;

/// With the 2-DOF body every column after the input is the body-still
/// column times F_2/F_1 at its bin (the body enters only through Eq 7's
/// transfer), for the closed form and the FFT path: z_r identical bit for
/// bit, F_t, F_z and v_z (after the FFT too) within 1e-9 of themselves
/// (Cramer's rule loses digits to z_w − 1 at low frequency) from 0.1 Hz.
/// At the track lines the velocity changes by under 1% (measured 0.56% at
/// V/a, the bar), at the body mode by a factor of several.
#[test]
fn two_dof_body_scales_every_column_by_its_transfer() {
    for transform in [Transform::Exact, Transform::Fft] {
        let still = paper_case("leopard1").with_transform(transform);
        let mut free = still.clone();
        free.vehicle = free.vehicle.clone().with_two_dof_body().unwrap();
        assert_eq!(
            free.vehicle.body(),
            Body::TwoDof {
                mass_kg: LEOPARD_BODY_KG
            }
        );
        let (a, b) = (still.compute().unwrap(), free.compute().unwrap());
        assert_eq!(a.track_input, b.track_input);
        for (name, x, y) in [
            ("force_axle", &a.force_axle, &b.force_axle),
            ("force_vehicle", &a.force_vehicle, &b.force_vehicle),
            ("velocity", &a.velocity, &b.velocity),
        ] {
            for (k, (x, y)) in x.iter().zip(y).enumerate().skip(1) {
                let w = TAU * a.frequency_hz[k];
                let r = cramer(&free, LEOPARD_BODY_KG, w)
                    / still.vehicle.wheel().axle_force_per_input(w);
                assert!(
                    (x * r - y).norm() <= 1e-9 * y.norm(),
                    "{transform:?} {name} {} Hz: {} vs {y}",
                    a.frequency_hz[k],
                    x * r
                );
            }
        }
        let f_tr = still.vehicle.track_hz();
        let bin = |f: f64| (f / still.grid.df_hz()).round() as usize;
        let mut worst: f64 = 0.0;
        for n in [1.0, 2.0, 4.0, 6.0, 8.0] {
            let k = bin(n * f_tr);
            worst = worst.max((b.velocity[k].norm() / a.velocity[k].norm() - 1.0).abs());
        }
        println!("observed: 2-DOF vs body still at the track lines: {worst:.2e}");
        assert!(worst < 0.01, "{worst}");
        let (bounce, _) = free.vehicle.body().modes_hz(&free.vehicle.wheel());
        let k = bin(bounce.unwrap());
        assert!(b.force_axle[k].norm() / a.force_axle[k].norm() > 2.0);
    }
}

/// A vehicle file with `[body] model = "still"` is the paper's vehicle bit
/// for bit, and `--body still` undoes a file's 2-DOF body.
#[test]
fn still_body_is_the_paper_s_model_bit_for_bit() {
    let text = format!(
        "{}\n[body]\nmodel = \"still\"\n",
        seisig::config::BUILTIN_VEHICLES[0].1
    );
    let v = seisig::config::vehicle_from_str("v.toml", &text).unwrap();
    let sc = paper_case("leopard1");
    let mut same = sc.clone();
    same.vehicle = v;
    assert_eq!(sc.compute().unwrap(), same.compute().unwrap());
}

/// Every CSV column of `seisig spectrum` for a tabulated half-sine (1000
/// nodes, 0 and 1/2 among them) equals the half-sine's within the
/// interpolation bound carried through each stage's transfer H (1 for
/// z_r, 2K_t(Z − 1), its axle sum, and v_z/z_r): |Δ| ≤ |H| T z_max π²/(2n²)
/// (link_profile's derivation), plus the CSV's 1e-15 printing.
#[test]
fn tabulated_half_sine_through_every_csv_column() {
    let dir = tempfile::tempdir().unwrap();
    let n = 1000;
    let phase: Vec<String> = (0..n).map(|j| format!("{}", j as f64 / n as f64)).collect();
    let height: Vec<String> = (0..n)
        .map(|j| format!("{:e}", 0.01 * (TAU * j as f64 / n as f64).sin().max(0.0)))
        .collect();
    let text = seisig::config::BUILTIN_VEHICLES[0].1.replace(
        "shape = \"half-sine\"\npitch_m = 0.169\nheight_m = 0.01",
        &format!(
            "shape = \"table\"\npitch_m = 0.169\nphase = [{}]\nheights_m = [{}]",
            phase.join(", "),
            height.join(", ")
        ),
    );
    assert!(text.contains("\"table\""));
    std::fs::write(dir.path().join("table.toml"), text).unwrap();
    let csv = |v: &str| {
        let out = seisig(dir.path())
            .args(["spectrum", "--vehicle", v, "--csv", "-"])
            .assert()
            .success()
            .get_output()
            .stdout
            .clone();
        String::from_utf8(out)
            .unwrap()
            .lines()
            .skip(1)
            .map(|l| {
                l.split(',')
                    .map(|x| x.parse::<f64>().unwrap())
                    .collect::<Vec<f64>>()
            })
            .collect::<Vec<_>>()
    };
    let (half, table) = (csv("leopard1"), csv("table.toml"));
    let sc = paper_case("leopard1");
    let fixed = sc.fixed_stages();
    let axles =
        sc.vehicle
            .axles()
            .phase_sums(TAU * sc.grid.df_hz(), sc.vehicle.speed_m_s(), half.len());
    let per_input = sc.velocity_per_input(&fixed);
    let bound = 0.5 * 0.01 * PI * PI / (2.0 * (n * n) as f64);
    let mut observed = [0.0f64; 4];
    for (k, (h, t)) in half.iter().zip(&table).enumerate() {
        assert_eq!(h[0], t[0]);
        let gain = [
            1.0,
            fixed.axle_force_per_input[k].norm(),
            (fixed.axle_force_per_input[k] * axles[k]).norm(),
            per_input[k].norm(),
        ];
        for c in 0..4 {
            let d = (h[c + 1] - t[c + 1]).abs();
            observed[c] = observed[c].max(d / (gain[c] * bound));
            assert!(
                d <= gain[c] * bound + 1e-15 * h[c + 1].abs(),
                "column {c} at {} Hz: {} vs {}",
                h[0],
                t[c + 1],
                h[c + 1]
            );
        }
    }
    println!("observed: tabulated half-sine, share of the bound per column: {observed:.2?}");
}

/// `signal`'s steady state: the 2-DOF body multiplies each line m V/a by
/// F_2/F_1 there (1e-12), and a table's lines include the odd harmonics the
/// half-sine lacks.
#[test]
fn steady_lines_follow_the_body_and_the_profile() {
    let sc = paper_case("leopard1");
    let mut free = sc.clone();
    free.vehicle = free.vehicle.clone().with_two_dof_body().unwrap();
    let fs = 1000.0;
    let (a, b) = (
        SteadyState::new(&sc, fs).unwrap(),
        SteadyState::new(&free, fs).unwrap(),
    );
    assert_eq!(a.lines.len(), b.lines.len());
    for (m, (x, y)) in a.lines.iter().zip(&b.lines).enumerate().skip(1) {
        let w = m as f64 * a.omega_tr;
        let r = two_dof_axle_force_per_input(&sc.vehicle.wheel(), LEOPARD_BODY_KG, w)
            / sc.vehicle.wheel().axle_force_per_input(w);
        assert!(
            (x * r - y).norm() <= 1e-12 * y.norm().max(1e-300),
            "m = {m}"
        );
    }
    let (v, _) = seisig::config::load_vehicle(concat!(
        env!("CARGO_MANIFEST_DIR"),
        "/examples/leopard1_links.toml"
    ))
    .unwrap();
    let mut links = sc.clone();
    links.vehicle = v;
    let l = SteadyState::new(&links, fs).unwrap();
    assert!(a.lines[3].norm() == 0.0 && l.lines[3].norm() > 0.1 * l.lines[1].norm());
}

/// The pass-by: with a single-line profile (a Fourier series of one sine)
/// the record is one Doppler-shifted line, so a 2-DOF body scales its rms
/// by |F_2/F_1| at V/a (the transfer is smooth over the line's width):
/// within 1%, for a light body (100 kg per station) whose factor is far
/// from 1.
#[test]
fn pass_by_follows_the_body() {
    let mut sc = paper_case("leopard1");
    let series = FourierSeries::from_cos_sin(0.0, &[], &[0.005], ["m", "c", "s"]).unwrap();
    sc.vehicle = sc
        .vehicle
        .clone()
        .with_profile(Profile::from_fourier(series, 0.169).unwrap());
    let mut free = sc.clone();
    free.vehicle = free
        .vehicle
        .clone()
        .with_body(Body::two_dof(100.0).unwrap());
    let pass = PassBy::new(10.0, -30.0, 30.0).unwrap();
    let rms = |sc: &Scenario| {
        let r = signal::pass_by(sc, &pass, 500.0).unwrap();
        (r.samples.iter().map(|x| x * x).sum::<f64>() / r.samples.len() as f64).sqrt()
    };
    let w = sc.vehicle.track_hz() * TAU;
    let expect = (two_dof_axle_force_per_input(&sc.vehicle.wheel(), 100.0, w)
        / sc.vehicle.wheel().axle_force_per_input(w))
    .norm();
    assert!((expect - 1.0).abs() > 0.05, "{expect}");
    let got = rms(&free) / rms(&sc);
    println!("observed: pass-by rms ratio {got:.5} vs |F_2/F_1| {expect:.5}");
    assert!((got / expect - 1.0).abs() < 0.01, "{got} vs {expect}");
}

/// `--body two-dof` on the command line equals the vehicle file's `[body]`
/// table, and bad `[profile]` or `[body]` values are refused with one line
/// naming the file, the key and the value.
#[test]
fn cli_body_flag_and_file_errors() {
    let dir = tempfile::tempdir().unwrap();
    let run = |args: &[&str]| seisig(dir.path()).args(args).output().unwrap();
    let flag = run(&[
        "spectrum",
        "--vehicle",
        "leopard1",
        "--body",
        "two-dof",
        "--csv",
        "-",
    ]);
    let file = format!(
        "{}\n[body]\nmodel = \"two-dof\"\n",
        seisig::config::BUILTIN_VEHICLES[0].1
    );
    std::fs::write(dir.path().join("b.toml"), file).unwrap();
    let from_file = run(&["spectrum", "--vehicle", "b.toml", "--csv", "-"]);
    assert!(flag.status.success() && from_file.status.success());
    assert_eq!(flag.stdout, from_file.stdout);
    let still = run(&[
        "spectrum",
        "--vehicle",
        "b.toml",
        "--body",
        "still",
        "--csv",
        "-",
    ]);
    let paper = run(&["spectrum", "--vehicle", "leopard1", "--csv", "-"]);
    assert_eq!(still.stdout, paper.stdout);

    let base = seisig::config::BUILTIN_VEHICLES[0].1;
    let table = |rows: &str| {
        base.replace(
            "shape = \"half-sine\"\npitch_m = 0.169\nheight_m = 0.01",
            &format!("shape = \"table\"\npitch_m = 0.169\n{rows}"),
        )
    };
    for (text, want) in [
        (
            table("phase = [0.0, 0.5, 0.3]\nheights_m = [0.0, 0.01, 0.0]"),
            "v.toml: profile.phase[2] = 0.3 is not allowed: must be greater than phase[1] = 0.5",
        ),
        (
            // The earlier node in the user's unit, m (it once printed its phase).
            table("position_m = [0.0, 0.05, 0.05]\nheights_m = [0.0, -0.01, 0.0]"),
            "v.toml: profile.position_m[2] = 0.05 is not allowed: must be greater than position_m[1] = 0.05 (strictly increasing)",
        ),
        (
            table("position_m = [0.0, 0.1, 0.2]\nheights_m = [0.0, 0.01, 0.0]"),
            "v.toml: profile.position_m[2] = 0.2 is not allowed: must lie within one period (0 to pitch_m)",
        ),
        (
            table("phase = [0.0, 0.5, 0.7]\nheights_m = [0.0, nan, 0.0]"),
            "v.toml: profile.heights_m[1] = NaN is not allowed",
        ),
        (
            table("phase = [0.0, 0.5]\nheights_m = [0.0, 0.01]"),
            "v.toml: profile.phase = 2 values is not allowed: must have 3 to 100000 nodes",
        ),
        (
            table("phase = [0.0, 0.5, 0.7]\nposition_m = [0.0, 0.05, 0.1]\nheights_m = [0.0, 0.01, 0.0]"),
            "exactly one of phase",
        ),
        (
            table("phase = [0.0, 0.5, 0.7]\nheights_m = [0.0, 0.1, 0.0]"),
            "profile.heights_m (peak to peak) = 0.1 is not allowed",
        ),
        (
            table("height_m = 0.01\nphase = [0.0, 0.5, 0.7]\nheights_m = [0.0, 0.01, 0.0]"),
            "[profile] height_m is not a key of shape = \"table\"",
        ),
        (base.replace("height_m = 0.01", ""), "missing key `height_m` in [profile]"),
        (base.replace("\"half-sine\"", "\"square\""), "profile.shape = \"square\" is not allowed: must be one of half-sine, table, fourier"),
        (
            format!("{base}\n[body]\nmodel = \"two-dof\"\nmass_kg = -5.0\n"),
            "v.toml: body.mass_kg = -5 is not allowed",
        ),
        (format!("{base}\n[body]\nmodel = \"pitch\"\n"), "body.model = \"pitch\" is not allowed: must be one of still, two-dof"),
        (
            format!("{base}\n[body]\nmodel = \"still\"\nmass_kg = 3000.0\n"),
            "[body] mass_kg goes with model = \"two-dof\"",
        ),
        (
            format!("{}\n[body]\nmodel = \"two-dof\"\n", base.replace("mass_kg = 42500.0", "mass_kg = 4000.0")),
            "v.toml: mass_kg = 4000 is not allowed: is at most the 14 wheels' mass",
        ),
    ] {
        let e = seisig::config::vehicle_from_str("v.toml", &text).unwrap_err().to_string();
        assert!(e.contains(want) && !e.contains('\n'), "{e}\n  wanted: {want}");
    }
}

/// `--explain` on a vehicle with a link table and a 2-DOF body: the
/// paper's model (half-sine of the same pitch and peak-to-peak height,
/// body still: the built-in Leopard 1, whose height is the table's 1 cm) is
/// drawn but not counted; the vehicle's own lines are, and each column is
/// 2|v_z|²/T of the plain spectrum of that vehicle.
#[test]
fn explain_shows_the_paper_s_lines_beside_the_vehicle_s_own() {
    let dir = tempfile::tempdir().unwrap();
    let links = concat!(env!("CARGO_MANIFEST_DIR"), "/examples/leopard1_links.toml");
    run_ok(
        dir.path(),
        &[
            "spectrum",
            "--vehicle",
            links,
            "--explain",
            "--csv",
            "x.csv",
            "--png",
            "x.png",
        ],
    );
    let (h, rows) = csv(&dir.path().join("x.csv"));
    assert_eq!(
        h[1..],
        [
            "track_eq11_psd_m2_s2_per_hz",
            "track_vehicle_eq11_psd_m2_s2_per_hz",
            "total_psd_m2_s2_per_hz"
        ]
    );
    run_ok(
        dir.path(),
        &["spectrum", "--vehicle", "leopard1", "--csv", "paper.csv"],
    );
    run_ok(
        dir.path(),
        &["spectrum", "--vehicle", links, "--csv", "own.csv"],
    );
    let (_, paper) = csv(&dir.path().join("paper.csv"));
    let (_, own) = csv(&dir.path().join("own.csv"));
    let t = 0.5;
    let close = |a: f64, b: f64| (a - b).abs() <= 1e-12 * a.abs().max(b.abs()).max(1e-300);
    let mut differ = 0;
    for ((r, p), o) in rows.iter().zip(&paper).zip(&own).skip(1) {
        assert!(close(r[1], 2.0 * p[4] * p[4] / t), "{r:?} {p:?}");
        assert!(close(r[2], 2.0 * o[4] * o[4] / t), "{r:?} {o:?}");
        assert!(close(r[3], r[2]), "{r:?}");
        differ += usize::from((r[1] - r[2]).abs() > 0.1 * r[2]);
    }
    assert!(
        differ > 100,
        "the table and the half-sine should differ: {differ} bins"
    );
}

/// The summary of a 2-DOF vehicle gives the 2-DOF's own modes: the body
/// bounce and the wheel hop are the roots of its undamped characteristic
/// polynomial, 1.8735 and 15.361 Hz for Leopard 1 (computed independently
/// by the checker from k_s, k_t, M_w and M_b = 42500/14 − 317 kg), not
/// Eq 7's body-still wheel hop (15.340 Hz).
#[test]
fn two_dof_summary_names_the_two_dof_modes() {
    let dir = tempfile::tempdir().unwrap();
    let two_dof = concat!(
        env!("CARGO_MANIFEST_DIR"),
        "/examples/leopard1_two_dof.toml"
    );
    let text = run_ok(
        dir.path(),
        &["spectrum", "--vehicle", two_dof, "--csv", "x.csv"],
    );
    let value = |key: &str| -> f64 {
        let line = text
            .lines()
            .find(|l| l.contains(key))
            .unwrap_or_else(|| panic!("{text}"));
        line[line.find(key).unwrap() + key.len()..]
            .split_whitespace()
            .next()
            .unwrap()
            .parse()
            .unwrap()
    };
    assert!(
        (value("wheel-hop frequency") - 15.361).abs() < 1.5e-3,
        "{text}"
    );
    assert!(
        (value("body bounce (2-DOF body)") - 1.8735).abs() < 1e-3,
        "{text}"
    );
}
