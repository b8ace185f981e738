//! Engine harmonics through the air (issue 16): the Leopard 1 example's
//! lines at the level the coupling model predicts, computed here by hand
//! (spreading × absorption × reflection × coupling × the Fourier scaling
//! T/2); the stationary and pass-by records' tones; `--explain`; and a
//! vehicle without an `[engine]` table gives today's outputs.

use seisig::model::engine::{Atmosphere, Coupling, Engine, Fundamental};
use seisig::model::Scenario;
use seisig::signal::{self, PassBy};

use crate::reference::{csv, run_ok, seisig};

const EXAMPLE: &str = concat!(env!("CARGO_MANIFEST_DIR"), "/examples/leopard1_engine.toml");

/// The fundamental of the example (19.65 Hz, 100 dB at 10 m, 2 m up, a
/// rigid ground, 3e-6 (m/s)/Pa) at ρ = 11.8 m, by hand:
/// r = (11.8² + 2²)^½ = 11.9683 m; p = √2 · 20 µPa · 10^(100/20) · (10/r)
/// · 10^(−α (r − 10)/20) · 2 with α = 8.8385e-6 dB/m (ISO 9613-1 at
/// 20 °C, 70 %, 101.325 kPa, evaluated separately in Python from the
/// standard's equations); v = 3e-6 p; over a window T the line's Fourier
/// amplitude is v T/2. The library's line and the T = 10 s spectrum at
/// 19.65 Hz (Δf = 0.05 Hz puts a bin on it; the other harmonics' and the
/// image's side lobes there are below 2e-3 of it) agree to 1e-6 and 5e-3.
#[test]
fn leopard_engine_line_has_the_closed_form_level() {
    let (vehicle, _) = seisig::config::load_vehicle(EXAMPLE).unwrap();
    let engine = vehicle.engine().unwrap().clone();
    let r = 11.8f64.hypot(2.0);
    let alpha = 8.8385e-6;
    let p = 2f64.sqrt() * 20e-6 * 1e5 * (10.0 / r) * 10f64.powf(-alpha * (r - 10.0) / 20.0) * 2.0;
    let v = 3e-6 * p;
    let line = engine.lines(11.8)[0];
    assert!((line.frequency_hz - 19.65).abs() < 1e-12);
    assert!(
        (line.velocity_m_s / v - 1.0).abs() < 1e-6,
        "{} vs {v}",
        line.velocity_m_s
    );
    // About 1.418e-5 m/s: 4.73 Pa at the ground.
    assert!(
        (v - 1.418e-5).abs() < 1e-8 && (p - 4.7265).abs() < 1e-3,
        "{v} {p}"
    );
    let t = 10.0;
    let spectrum = engine.fourier_spectrum(11.8, t, 0.05, 4001);
    let k = 393; // 19.65 Hz
    assert!((spectrum[k].norm() / (v * t / 2.0) - 1.0).abs() < 5e-3);
    // Every harmonic below 200 Hz is a local maximum at m × 19.65 Hz.
    for m in 1..=10 {
        let k = (m as f64 * 19.65 / 0.05).round() as usize;
        assert!(
            spectrum[k].norm() > spectrum[k - 2].norm()
                && spectrum[k].norm() > spectrum[k + 2].norm(),
            "harmonic {m}"
        );
    }
}

/// `spectrum` of the example: the paper's five columns equal the built-in
/// Leopard 1's (the engine changes nothing of the track lines), then
/// `engine_velocity_m_s_per_hz`, at every bin the window-T transform of
/// the tones written out here, |Σ_m (v_m T/2)[sinc(π(f − f_m)T) +
/// sinc(π(f + f_m)T)]| with v_m the lines' amplitudes (to 1e-9 of the
/// largest), and the total (|v_z|² + |V|²)^½; the summary lists the lines.
#[test]
fn spectrum_with_engine_adds_columns_and_keeps_the_paper() {
    let dir = tempfile::tempdir().unwrap();
    run_ok(
        dir.path(),
        &["spectrum", "--vehicle", "leopard1", "--csv", "plain.csv"],
    );
    let text = run_ok(
        dir.path(),
        &[
            "spectrum",
            "--vehicle",
            EXAMPLE,
            "--csv",
            "engine.csv",
            "--png",
            "engine.png",
        ],
    );
    assert!(
        text.contains("engine through the air: f_0 = 19.65 Hz, 10 harmonics"),
        "{text}"
    );
    let (ph, plain) = csv(&dir.path().join("plain.csv"));
    let (eh, rows) = csv(&dir.path().join("engine.csv"));
    assert_eq!(eh[..5], ph[..]);
    assert_eq!(
        eh[5..],
        ["engine_velocity_m_s_per_hz", "total_velocity_m_s_per_hz"]
    );
    for (p, e) in plain.iter().zip(&rows) {
        assert_eq!(p[..], e[..5]);
        assert!((e[4].hypot(e[5]) - e[6]).abs() <= 1e-15 * e[6].max(1e-300));
    }
    let (vehicle, _) = seisig::config::load_vehicle(EXAMPLE).unwrap();
    let lines = vehicle.engine().unwrap().lines(11.8);
    let t = 0.5;
    let pi = std::f64::consts::PI;
    let sinc = |x: f64| if x == 0.0 { 1.0 } else { x.sin() / x };
    let max = lines[0].velocity_m_s * t / 2.0;
    for row in &rows {
        let f = row[0];
        let want: f64 = lines
            .iter()
            .map(|l| {
                0.5 * l.velocity_m_s
                    * t
                    * (sinc(pi * (f - l.frequency_hz) * t) + sinc(pi * (f + l.frequency_hz) * t))
            })
            .sum();
        assert!(
            (row[5] - want.abs()).abs() <= 1e-9 * max,
            "{f} Hz: {} vs {want}",
            row[5]
        );
    }
    assert!(
        std::fs::metadata(dir.path().join("engine.png"))
            .unwrap()
            .len()
            > 1000
    );
}

/// Without its `[engine]` table the example is the built-in Leopard 1:
/// the same CSV bytes and the same stationary record.
#[test]
fn no_engine_table_is_todays_output() {
    let dir = tempfile::tempdir().unwrap();
    let text = std::fs::read_to_string(EXAMPLE).unwrap();
    let cut = text.find("\n[engine]").unwrap();
    let bare = text[..cut].replace("Leopard 1 MBT with engine", "Leopard 1 MBT");
    std::fs::write(dir.path().join("bare.toml"), bare).unwrap();
    for (v, out) in [("leopard1", "a"), ("bare.toml", "b")] {
        run_ok(
            dir.path(),
            &[
                "spectrum",
                "--vehicle",
                v,
                "--csv",
                &format!("{out}.csv"),
                "--png",
                &format!("{out}.png"),
            ],
        );
        run_ok(
            dir.path(),
            &[
                "signal",
                "--vehicle",
                v,
                "--duration",
                "1",
                "--sample-rate",
                "500",
                "--csv",
                &format!("{out}_s.csv"),
            ],
        );
    }
    for f in ["a.csv", "a_s.csv"] {
        let a = std::fs::read(dir.path().join(f)).unwrap();
        let b = std::fs::read(dir.path().join(f.replace('a', "b"))).unwrap();
        assert!(a == b, "{f}");
    }
}

fn one_tone(level_db: f64, f_hz: f64, height_m: f64) -> Engine {
    Engine::new(
        Fundamental::Frequency(f_hz),
        None,
        vec![level_db],
        10.0,
        height_m,
        true,
        Atmosphere::default(),
        Coupling::Constant(3e-6),
    )
    .unwrap()
}

fn leopard(engine: Option<Engine>, speed: f64) -> Scenario {
    let mut sc = crate::reference::paper_case("leopard1");
    sc.vehicle = sc
        .vehicle
        .clone()
        .with_speed(speed)
        .unwrap()
        .with_engine(engine);
    sc
}

/// A stationary record with an engine is the one without plus
/// v_1 cos(2π f_0 t) at every sample (to 1e-12 of v_1), v_1 the line's
/// amplitude at ρ.
#[test]
fn stationary_record_adds_the_tone() {
    let e = one_tone(100.0, 19.65, 2.0);
    let v1 = e.lines(11.8)[0].velocity_m_s;
    let with = signal::stationary(&leopard(Some(e), 3.9), 2.0, 500.0, None, None).unwrap();
    let without = signal::stationary(&leopard(None, 3.9), 2.0, 500.0, None, None).unwrap();
    for (j, (a, b)) in with.samples.iter().zip(&without.samples).enumerate() {
        let t = with.start_s + j as f64 / 500.0;
        let tone = v1 * (std::f64::consts::TAU * 19.65 * t).cos();
        assert!((a - b - tone).abs() < 1e-12 * v1, "sample {j}");
    }
}

/// A pass-by at 10 m/s, 20 m off, from −150 to 150 m, one 41.3 Hz tone at
/// 1.5 m: the engine part (the record with it minus without) is heard
/// Doppler-shifted by the speed of sound, f_0/(1 ∓ V cos θ/c) with c =
/// 343.2 m/s: a 4 s segment while far on the approach (θ near 0, mean
/// cos θ 0.99) and one while far past, within 0.03 Hz of the prediction
/// (the shift is ±1.2 Hz); its largest sample, at the closest approach,
/// is v_1 at the slant distance (20² + 1.5²)^½ within 1% (the samples,
/// 12 per cycle, miss the crest by up to 1 − cos(π/12)/… of it).
#[test]
fn pass_by_tone_is_doppler_shifted_by_the_air() {
    let e = one_tone(100.0, 41.3, 1.5);
    let (v, c) = (10.0, Atmosphere::default().speed_of_sound_m_s());
    let pass = PassBy::new(20.0, -150.0, 150.0).unwrap();
    let fs = 500.0;
    let with = signal::pass_by(&leopard(Some(e.clone()), v), &pass, fs).unwrap();
    let without = signal::pass_by(&leopard(None, v), &pass, fs).unwrap();
    let part = signal::Record {
        samples: with
            .samples
            .iter()
            .zip(&without.samples)
            .map(|(a, b)| a - b)
            .collect(),
        ..with.clone()
    };
    let middle = 0.5 * 6.0 * 0.665;
    // The emission time τ at which the engine is at x, and its arrival.
    let arrival = |x: f64| (x + middle + 150.0) / v + x.hypot(20.0f64.hypot(1.5)) / c;
    let cos_theta = |x: f64| -x / x.hypot(20.0);
    for (x0, x1) in [(-140.0, -100.0), (100.0, 140.0)] {
        let f = signal::dominant_frequency(&part, arrival(x0), arrival(x1), 30.0, 50.0);
        let mean_cos = 0.5 * (cos_theta(x0) + cos_theta(x1));
        let want = 41.3 / (1.0 - v * mean_cos / c);
        assert!((f - want).abs() < 0.03, "{x0}..{x1} m: {f} vs {want}");
    }
    let peak = part.samples.iter().fold(0.0f64, |m, x| m.max(x.abs()));
    let closest = e.lines(20.0)[0].velocity_m_s;
    assert!((peak / closest - 1.0).abs() < 1e-2, "{peak} vs {closest}");
}

/// `--explain` with the engine and class C roughness: a CSV of the three
/// contributions and their total (the sum of the columns), the dominant
/// mechanism of each band in the summary (the track lines at the track
/// frequency's octave, 20-40 Hz), and a PNG.
#[test]
fn explain_lists_every_contribution() {
    let dir = tempfile::tempdir().unwrap();
    let text = run_ok(
        dir.path(),
        &[
            "spectrum",
            "--vehicle",
            EXAMPLE,
            "--roughness",
            "C",
            "--explain",
            "--csv",
            "x.csv",
            "--png",
            "x.png",
        ],
    );
    assert!(text.contains("which mechanism dominates"), "{text}");
    let band = text.lines().find(|l| l.contains("20.0-40.0")).unwrap();
    assert!(band.contains("track_eq11"), "{band}");
    let (h, rows) = csv(&dir.path().join("x.csv"));
    assert_eq!(
        h,
        [
            "frequency_hz",
            "track_eq11_psd_m2_s2_per_hz",
            "roughness_psd_m2_s2_per_hz",
            "engine_psd_m2_s2_per_hz",
            "total_psd_m2_s2_per_hz"
        ]
    );
    // The track column is 2|v_z|²/T of the plain spectrum's.
    run_ok(
        dir.path(),
        &["spectrum", "--vehicle", "leopard1", "--csv", "plain.csv"],
    );
    let (_, plain) = csv(&dir.path().join("plain.csv"));
    for (r, p) in rows.iter().zip(&plain).skip(1) {
        assert!((r[1] - 2.0 * p[4] * p[4] / 0.5).abs() <= 1e-12 * r[1].max(1e-300));
        assert!((r[1] + r[2] + r[3] - r[4]).abs() <= 1e-12 * r[4]);
    }
    assert!(std::fs::metadata(dir.path().join("x.png")).unwrap().len() > 1000);
    let e = seisig(dir.path())
        .args(["spectrum", "--vehicle", "leopard1", "--explain", "--db"])
        .output()
        .unwrap();
    assert!(String::from_utf8_lossy(&e.stderr)
        .contains("--db (the chart is in dB already) does not apply with --explain"));
}

/// A bad `[engine]` key is a one-line error naming the file and the key.
#[test]
fn bad_engine_table_names_the_key() {
    let dir = tempfile::tempdir().unwrap();
    let text = std::fs::read_to_string(EXAMPLE).unwrap();
    for (from, to, want) in [
        ("height_m = 2.0", "height_m = -2.0", "engine.height_m = -2"),
        (
            "coupling_m_s_per_pa = 3e-6",
            "coupling_m_s_per_pa = 0.0",
            "engine.coupling_m_s_per_pa = 0",
        ),
        (
            "frequency_hz = 19.65",
            "rpm = 1179.0",
            "[engine] needs either frequency_hz, or rpm and cylinders",
        ),
        (
            "reference_distance_m = 10.0",
            "reference_distance_m = 10.0\nwind_m_s = 3.0",
            "unknown field `wind_m_s`",
        ),
    ] {
        std::fs::write(dir.path().join("v.toml"), text.replace(from, to)).unwrap();
        let out = seisig(dir.path())
            .args(["spectrum", "--vehicle", "v.toml"])
            .output()
            .unwrap();
        let err = String::from_utf8_lossy(&out.stderr);
        assert!(
            !out.status.success() && err.contains("v.toml") && err.contains(want),
            "{to}: {err}"
        );
    }
}

/// What does not take an engine says so: two vehicles, `--compare-green`
/// (refused), `sweep` (a note on stderr, the track lines only).
#[test]
fn engine_refusals_and_notes() {
    let dir = tempfile::tempdir().unwrap();
    for (args, want) in [
        (
            vec!["spectrum", "--vehicle", "leopard1", "--vehicle", EXAMPLE],
            "a vehicle with an [engine] table takes one --vehicle",
        ),
        (
            vec!["spectrum", "--vehicle", EXAMPLE, "--compare-green"],
            "--compare-green compares the ground's Green's functions",
        ),
    ] {
        let out = seisig(dir.path()).args(&args).output().unwrap();
        assert!(!out.status.success());
        assert!(
            String::from_utf8_lossy(&out.stderr).contains(want),
            "{args:?}"
        );
    }
    let out = seisig(dir.path())
        .args([
            "sweep",
            "--vehicle",
            EXAMPLE,
            "--speed",
            "3:4:1",
            "--out",
            "sw",
        ])
        .output()
        .unwrap();
    let err = String::from_utf8_lossy(&out.stderr);
    assert!(
        out.status.success() && err.contains("is not used by `sweep`"),
        "{err}"
    );
}

/// `--explain --green full`: Eq 11's curve stays for comparison but the
/// full wave field's counts in the total instead (the total is the full
/// field plus the engine, not Eq 11 too).
#[test]
fn explain_with_the_full_field_counts_it_instead_of_eq11() {
    let dir = tempfile::tempdir().unwrap();
    run_ok(
        dir.path(),
        &[
            "spectrum",
            "--vehicle",
            EXAMPLE,
            "--green",
            "full",
            "--explain",
            "--csv",
            "f.csv",
            "--png",
            "f.png",
        ],
    );
    let (h, rows) = csv(&dir.path().join("f.csv"));
    assert_eq!(
        h[1..],
        [
            "track_eq11_psd_m2_s2_per_hz",
            "track_full_psd_m2_s2_per_hz",
            "engine_psd_m2_s2_per_hz",
            "total_psd_m2_s2_per_hz"
        ]
    );
    let mut differ = 0;
    for r in rows.iter().skip(1) {
        assert!((r[2] + r[3] - r[4]).abs() <= 1e-12 * r[4], "{r:?}");
        differ += usize::from((r[1] - r[2]).abs() > 1e-3 * r[2]);
    }
    assert!(
        differ > 100,
        "Eq 11 and the full field should differ: {differ} bins"
    );
}
