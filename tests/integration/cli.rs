//! The binary, driven end to end in a fresh temporary directory.

use std::io::Read;
use std::process::{Command, Stdio};

use assert_cmd::cargo::CommandCargoExt;
use predicates::prelude::*;

use crate::reference::{seisig, Held};

const HEADER: &str =
    "frequency_hz,track_input_m_per_hz,force_axle_n_per_hz,force_vehicle_n_per_hz,velocity_m_s_per_hz";

#[test]
fn spectrum_writes_csv_and_png() {
    let dir = tempfile::tempdir().unwrap();
    seisig(dir.path())
        .args([
            "spectrum",
            "--vehicle",
            "leopard1",
            "--range",
            "11.8",
            "--csv",
            "l.csv",
            "--png",
            "l.png",
        ])
        .assert()
        .success()
        .stdout(predicate::str::contains("23.077 Hz").and(predicate::str::contains("1 x V/a")));
    let csv = std::fs::read_to_string(dir.path().join("l.csv")).unwrap();
    let mut lines = csv.lines();
    assert_eq!(lines.next(), Some(HEADER));
    let rows: Vec<Vec<f64>> = lines
        .map(|l| l.split(',').map(|x| x.parse().unwrap()).collect())
        .collect();
    assert_eq!(rows.len(), 2001);
    assert_eq!(rows[0][0], 0.0);
    assert_eq!(rows[2000][0], 200.0);
    assert_eq!(rows[0][4], 0.0, "v_z(0) = 0");
    assert!(rows.iter().flatten().all(|x| x.is_finite() && *x >= 0.0));
    let img = image::open(dir.path().join("l.png")).unwrap();
    assert_eq!((img.width(), img.height()), (1200, 800));
    // Not blank: a fair share of pixels is not the white background.
    let rgb = img.to_rgb8();
    let inked = rgb.pixels().filter(|p| p.0 != [255, 255, 255]).count();
    assert!(inked > 20_000, "{inked} non-white pixels");
}

#[test]
fn default_output_names() {
    let dir = tempfile::tempdir().unwrap();
    seisig(dir.path())
        .args(["spectrum", "--vehicle", "fuchs"])
        .assert()
        .success();
    for f in ["fuchs_sand_11.8m.csv", "fuchs_sand_11.8m.png"] {
        assert!(dir.path().join(f).is_file(), "{f} missing");
    }
}

#[test]
fn csv_to_stdout_is_data_only() {
    let dir = tempfile::tempdir().unwrap();
    let out = seisig(dir.path())
        .args(["spectrum", "--vehicle", "leopard1", "--csv", "-"])
        .output()
        .unwrap();
    assert!(out.status.success());
    let text = String::from_utf8(out.stdout).unwrap();
    assert!(text.starts_with(HEADER));
    assert_eq!(text.lines().count(), 2002);
    assert!(String::from_utf8_lossy(&out.stderr).contains("derived quantities"));
    assert_eq!(
        std::fs::read_dir(dir.path()).unwrap().count(),
        0,
        "nothing else written"
    );
}

#[test]
fn json_summary() {
    let dir = tempfile::tempdir().unwrap();
    let out = seisig(dir.path())
        .args([
            "spectrum",
            "--vehicle",
            "leopard1",
            "--json",
            "--csv",
            "x.csv",
            "--rayleigh",
            "paper",
        ])
        .output()
        .unwrap();
    assert!(out.status.success());
    let v: serde_json::Value = serde_json::from_slice(&out.stdout).unwrap();
    assert!((v["derived"]["track_hz"].as_f64().unwrap() - 3.9 / 0.169).abs() < 1e-12);
    assert!((v["derived"]["speeds"]["c_r"].as_f64().unwrap() - 137.2).abs() < 0.1);
    assert_eq!(v["bins"], 2001);
    let top = &v["velocity_peaks"][0];
    assert!((top["frequency_hz"].as_f64().unwrap() - 23.1).abs() <= 0.5);
    assert_eq!(v["outputs"][0], "x.csv");
}

#[test]
fn user_vehicle_file_equals_builtin() {
    let dir = tempfile::tempdir().unwrap();
    let text = include_str!("../../vehicles/leopard1.toml");
    std::fs::write(dir.path().join("mine.toml"), text).unwrap();
    seisig(dir.path())
        .args(["spectrum", "--vehicle", "mine.toml", "--csv", "a.csv"])
        .assert()
        .success();
    seisig(dir.path())
        .args(["spectrum", "--vehicle", "leopard1", "--csv", "b.csv"])
        .assert()
        .success();
    assert_eq!(
        std::fs::read(dir.path().join("a.csv")).unwrap(),
        std::fs::read(dir.path().join("b.csv")).unwrap()
    );
}

#[test]
fn unknown_vehicle_exits_2() {
    let dir = tempfile::tempdir().unwrap();
    seisig(dir.path())
        .args(["spectrum", "--vehicle", "tiger"])
        .assert()
        .code(2)
        .stderr(
            predicate::str::contains("unknown vehicle 'tiger'")
                .and(predicate::str::contains("leopard1, fuchs")),
        );
    assert_eq!(std::fs::read_dir(dir.path()).unwrap().count(), 0);
}

#[test]
fn bad_inputs_exit_2_with_message_and_write_nothing() {
    let dir = tempfile::tempdir().unwrap();
    let sand = include_str!("../../grounds/sand.toml");
    std::fs::write(dir.path().join("clay.toml"), sand.replace("0.25", "0.5")).unwrap();
    std::fs::write(
        dir.path().join("typo.toml"),
        sand.replace("density_kg_m3", "densty_kg_m3"),
    )
    .unwrap();
    let cases: &[(&[&str], &str)] = &[
        (
            &["--ground", "clay.toml"],
            "clay.toml: poisson_ratio = 0.5 is not allowed: must be > -1 and < 0.5",
        ),
        (&["--ground", "typo.toml"], "unknown field `densty_kg_m3`"),
        (&["--ground", "missing.toml"], "cannot read missing.toml"),
        (&["--range", "-1"], "--range = -1 is not allowed"),
        (&["--range", "0"], "--range = 0 is not allowed"),
        (&["--speed", "NaN"], "--speed = NaN is not allowed"),
        (
            &["--loss-factor", "1.5"],
            "--loss-factor = 1.5 is not allowed: must be >= 0 and < 1",
        ),
        (&["--df", "1e-9"], "raise --df"),
        (
            &["--window", "0.01"],
            "--window = 0.01 is not allowed: must hold at least one pulse",
        ),
        (
            &["--transform", "fft", "--window", "20"],
            "lower --window or --df",
        ),
        (
            &["--transform", "fft", "--sample-rate", "300"],
            "must exceed 2 x --fmax",
        ),
        (&["--sample-rate", "3000"], "add --transform fft"),
        (&["--json", "--csv", "-"], "would both write to stdout"),
    ];
    for (extra, fragment) in cases {
        let mut args = vec!["spectrum", "--vehicle", "leopard1"];
        args.extend_from_slice(extra);
        let out = seisig(dir.path()).args(&args).output().unwrap();
        let err = String::from_utf8_lossy(&out.stderr);
        assert_eq!(out.status.code(), Some(2), "{args:?}: {err}");
        assert!(err.contains(fragment), "{args:?}: {err}");
        assert!(!err.contains("panicked"), "{args:?}: {err}");
        assert!(out.stdout.is_empty(), "{args:?}");
    }
    let names: Vec<_> = std::fs::read_dir(dir.path())
        .unwrap()
        .map(|e| e.unwrap().file_name())
        .collect();
    assert_eq!(names.len(), 2, "only the input files: {names:?}");
}

#[test]
fn closed_pipe_is_a_quiet_exit() {
    let mut child = Command::cargo_bin("seisig")
        .unwrap()
        .args(["spectrum", "--vehicle", "fuchs", "--csv", "-"])
        .stdout(Stdio::piped())
        .stderr(Stdio::piped())
        .spawn()
        .unwrap();
    let mut first = [0u8; 64];
    child.stdout.take().unwrap().read_exact(&mut first).unwrap(); // then dropped: pipe closed
    let out = child.wait_with_output().unwrap();
    assert!(out.status.success(), "{:?}", out.status);
    assert!(!String::from_utf8_lossy(&out.stderr).contains("error"));
    assert!(first.starts_with(b"frequency_hz,"));
}

#[test]
fn figures_command_writes_every_figure() {
    let dir = tempfile::tempdir().unwrap();
    seisig(dir.path())
        .args(["figures", "--out", "out"])
        .assert()
        .success();
    for n in 3..=9 {
        for ext in ["png", "csv"] {
            assert!(
                dir.path().join(format!("out/fig{n}.{ext}")).is_file(),
                "fig{n}.{ext}"
            );
        }
    }
}

/// `figures --green full`: the forces' CSVs are the paper's, the
/// velocities differ, and the listing says which figures changed.
#[test]
fn figures_with_the_full_wave_field() {
    let dir = tempfile::tempdir().unwrap();
    seisig(dir.path())
        .args(["figures", "--out", "paper"])
        .assert()
        .success();
    let out = seisig(dir.path())
        .args(["figures", "--green", "full", "--out", "full"])
        .output()
        .unwrap();
    assert!(out.status.success());
    let stdout = String::from_utf8(out.stdout).unwrap();
    let read = |d: &str, n: u8| std::fs::read(dir.path().join(format!("{d}/fig{n}.csv"))).unwrap();
    for n in 3..=9u8 {
        let line = stdout
            .lines()
            .find(|l| l.starts_with(&format!("fig{n}.")))
            .unwrap();
        assert_eq!(
            line.contains("(full wave field, not Eq 11)"),
            n >= 6,
            "{line}"
        );
        assert_eq!(read("paper", n) == read("full", n), n < 6, "fig{n}.csv");
    }
}

#[test]
fn several_vehicles_get_column_groups_equal_to_single_runs() {
    let dir = tempfile::tempdir().unwrap();
    seisig(dir.path())
        .args([
            "spectrum",
            "--vehicle",
            "leopard1",
            "--vehicle",
            "fuchs",
            "--csv",
            "both.csv",
            "--png",
            "both.svg",
        ])
        .assert()
        .success();
    seisig(dir.path())
        .args(["spectrum", "--vehicle", "fuchs", "--csv", "f.csv"])
        .assert()
        .success();
    let both = std::fs::read_to_string(dir.path().join("both.csv")).unwrap();
    let single = std::fs::read_to_string(dir.path().join("f.csv")).unwrap();
    let header: Vec<&str> = both.lines().next().unwrap().split(',').collect();
    assert_eq!(header.len(), 9);
    assert_eq!(header[1], "leopard1_track_input_m_per_hz");
    assert_eq!(header[8], "fuchs_velocity_m_s_per_hz");
    for (b, s) in both.lines().skip(1).zip(single.lines().skip(1)) {
        let b: Vec<f64> = b.split(',').map(|x| x.parse().unwrap()).collect();
        let s: Vec<f64> = s.split(',').map(|x| x.parse().unwrap()).collect();
        assert_eq!(&b[5..], &s[1..]);
        assert_eq!(b[0], s[0]);
    }
    let svg = std::fs::read_to_string(dir.path().join("both.svg")).unwrap();
    assert!(svg.starts_with("<svg") && svg.contains("Transportpanzer Fuchs APC"));
}

#[test]
fn plot_options_render() {
    let dir = tempfile::tempdir().unwrap();
    for (extra, name) in [
        (&["--plot", "all", "--db"][..], "all.png"),
        (&["--plot", "force", "--log-freq"][..], "force.png"),
        (&["--plot", "input"][..], "input.png"),
    ] {
        let mut args = vec!["spectrum", "--vehicle", "leopard1", "--png", name];
        args.extend_from_slice(extra);
        seisig(dir.path()).args(&args).assert().success();
        let img = image::open(dir.path().join(name)).unwrap();
        assert_eq!(img.width(), 1200);
    }
    let all = image::open(dir.path().join("all.png")).unwrap();
    assert!(all.height() > 1200, "three panels are taller");
}

#[test]
fn discoverability_commands() {
    let dir = tempfile::tempdir().unwrap();
    seisig(dir.path())
        .arg("vehicles")
        .assert()
        .success()
        .stdout(predicate::str::contains("leopard1").and(predicate::str::contains("156.00")));
    seisig(dir.path())
        .arg("grounds")
        .assert()
        .success()
        .stdout(predicate::str::contains("sand"));
    seisig(dir.path())
        .args(["describe", "--vehicle", "leopard1"])
        .assert()
        .success()
        .stdout(
            predicate::str::contains("23.077 Hz")
                .and(predicate::str::contains("Rayleigh wavelength at V/a")),
        );
    for cmd in [
        "spectrum",
        "figures",
        "vehicles",
        "grounds",
        "describe",
        "completions",
    ] {
        seisig(dir.path())
            .args([cmd, "--help"])
            .assert()
            .success()
            .stdout(predicate::str::contains("Example"));
    }
    let out = seisig(dir.path())
        .args(["completions", "bash"])
        .output()
        .unwrap();
    assert!(out.status.success());
    let script = dir.path().join("seisig.bash");
    std::fs::write(&script, &out.stdout).unwrap();
    let check = Command::new("bash")
        .arg("-n")
        .arg(&script)
        .status()
        .unwrap();
    assert!(check.success(), "bash -n rejects the completion script");
}

#[test]
fn output_equal_to_input_is_refused() {
    let dir = tempfile::tempdir().unwrap();
    let text = include_str!("../../vehicles/fuchs.toml");
    std::fs::write(dir.path().join("apc.toml"), text).unwrap();
    seisig(dir.path())
        .args(["spectrum", "--vehicle", "apc.toml", "--csv", "./apc.toml"])
        .assert()
        .code(2)
        .stderr(predicate::str::contains(
            "is the input file apc.toml: refusing to overwrite it",
        ));
    assert_eq!(
        std::fs::read_to_string(dir.path().join("apc.toml")).unwrap(),
        text
    );
}

/// A run whose plot cannot be written (its directory does not exist) fails
/// with exit 1 and leaves the earlier CSV byte for byte, and no temporary.
#[test]
fn failed_write_keeps_earlier_outputs() {
    let dir = tempfile::tempdir().unwrap();
    seisig(dir.path())
        .args(["spectrum", "--vehicle", "leopard1", "--csv", "s.csv"])
        .assert()
        .success();
    let before = std::fs::read(dir.path().join("s.csv")).unwrap();
    seisig(dir.path())
        .args([
            "spectrum",
            "--vehicle",
            "fuchs",
            "--csv",
            "s.csv",
            "--png",
            "missing/dir/s.png",
        ])
        .assert()
        .code(1)
        .stderr(predicate::str::contains("cannot write missing/dir/s.png"));
    assert_eq!(
        std::fs::read(dir.path().join("s.csv")).unwrap(),
        before,
        "the earlier CSV changed"
    );
    let names: Vec<_> = std::fs::read_dir(dir.path())
        .unwrap()
        .map(|e| e.unwrap().file_name())
        .collect();
    assert_eq!(
        names,
        vec![std::ffi::OsString::from("s.csv")],
        "a temporary was left behind"
    );
}

/// A run killed while it writes leaves either the old file or the new
/// one, never a truncated one: `figures` is stopped by the test hook at the
/// last moment before its renames (every new file complete in its
/// temporary), and killed there: with SIGKILL (which cannot be caught: its
/// temporaries stay, the targets are whole) and with SIGTERM (its
/// temporaries removed, exit 143); every target still holds the old bytes.
/// Run to the end, it replaces them all.
#[test]
fn killed_run_leaves_no_truncated_file() {
    let dir = tempfile::tempdir().unwrap();
    seisig(dir.path())
        .args(["figures", "--out", "f"])
        .assert()
        .success();
    let path = |n: u32| dir.path().join(format!("f/fig{n}.csv"));
    let good: Vec<Vec<u8>> = (3..=9).map(|n| std::fs::read(path(n)).unwrap()).collect();
    let old = |n: u32| format!("old fig{n}\n").into_bytes();
    for n in 3..=9 {
        std::fs::write(path(n), old(n)).unwrap();
    }
    for (signal, code) in [(libc::SIGKILL, None), (libc::SIGTERM, Some(143))] {
        let held = Held::spawn(dir.path(), &["figures", "--out", "f"]);
        let temporaries = std::fs::read_dir(dir.path().join("f"))
            .unwrap()
            .filter(|e| {
                e.as_ref()
                    .unwrap()
                    .file_name()
                    .to_string_lossy()
                    .ends_with(".tmp")
            })
            .count();
        assert!(temporaries >= 7, "{temporaries} temporaries staged");
        let out = held.signal(signal);
        assert_eq!(out.status.code(), code, "signal {signal}");
        for n in 3..=9 {
            let now = std::fs::read(path(n)).unwrap();
            assert_eq!(now, old(n), "fig{n}.csv after signal {signal}");
        }
        if signal == libc::SIGKILL {
            for e in std::fs::read_dir(dir.path().join("f")).unwrap() {
                let e = e.unwrap();
                if e.file_name().to_string_lossy().ends_with(".tmp") {
                    std::fs::remove_file(e.path()).unwrap();
                }
            }
        }
    }
    let names: Vec<_> = std::fs::read_dir(dir.path().join("f"))
        .unwrap()
        .map(|e| e.unwrap().file_name().into_string().unwrap())
        .filter(|n| n.starts_with('.'))
        .collect();
    assert!(names.is_empty(), "SIGTERM left {names:?}");
    seisig(dir.path())
        .args(["figures", "--out", "f"])
        .assert()
        .success();
    for (n, bytes) in (3..=9).zip(&good) {
        assert_eq!(&std::fs::read(path(n)).unwrap(), bytes, "fig{n}.csv");
    }
}

/// `--green full` and `--compare-green`: at the paper's 11.8 m on sand the
/// full wave field puts Eq 11 37% low at 2 Hz and about 14% high at
/// 15-20 Hz, as the issue reports from pygrt-kit and pyprop8 (issue 6).
#[test]
fn full_wave_green_function() {
    let dir = tempfile::tempdir().unwrap();
    seisig(dir.path())
        .args([
            "spectrum",
            "--vehicle",
            "leopard1",
            "--compare-green",
            "--csv",
            "g.csv",
            "--png",
            "g.png",
        ])
        .assert()
        .success();
    let text = std::fs::read_to_string(dir.path().join("g.csv")).unwrap();
    let mut lines = text.lines();
    let header: Vec<&str> = lines.next().unwrap().split(',').collect();
    assert_eq!(
        (header[4], header[8]),
        ("rayleigh_velocity_m_s_per_hz", "full_velocity_m_s_per_hz")
    );
    let rows: Vec<Vec<f64>> = lines
        .map(|l| l.split(',').map(|x| x.parse().unwrap()).collect())
        .collect();
    let ratio = |k: usize| rows[k][8] / rows[k][4];
    assert!(
        (1.0 / ratio(20) - 0.63).abs() < 0.01,
        "2 Hz: Eq 11 / full = {}",
        1.0 / ratio(20)
    );
    let high = (150..=200).map(|k| 1.0 / ratio(k)).fold(0.0, f64::max);
    assert!(
        (high - 1.14).abs() < 0.01,
        "15-20 Hz: Eq 11 / full up to {high}"
    );
    let img = image::open(dir.path().join("g.png")).unwrap();
    assert!(img.height() > 800, "two panels");
}
