//! Issue 12: inputs at the edges of the arithmetic, of the memory and of
//! the file system. Every reproducer of the issue exits 0 or 2 with a
//! one-line message: no panic (101), no abort (134), no hang (each run has
//! a timeout), and no output ever replaces an input.

use std::path::Path;
use std::time::Duration;

use predicates::prelude::*;

use crate::reference::{seisig, Held};

/// `seisig ARGS` in `dir`, killed after a minute: a hang fails the test.
fn run(dir: &Path, args: &[&str]) -> std::process::Output {
    seisig(dir)
        .args(args)
        .timeout(Duration::from_secs(60))
        .output()
        .unwrap()
}

/// [`run`] with the words of `line` (none of which holds a space).
fn run_words(dir: &Path, line: &str) -> std::process::Output {
    run(dir, &line.split_whitespace().collect::<Vec<_>>())
}

fn stderr(o: &std::process::Output) -> String {
    String::from_utf8_lossy(&o.stderr).into_owned()
}

/// `line` (words without spaces) in `dir` exits 2 with `fragment` in its
/// one-line message.
fn assert_refused(dir: &Path, line: &str, fragment: &str) {
    let o = run_words(dir, line);
    assert_eq!(o.status.code(), Some(2), "{line}: {}", stderr(&o));
    assert!(stderr(&o).contains(fragment), "{line}: {}", stderr(&o));
}

/// A vehicle file: the built-in `name` with `from` replaced by `to`.
fn vehicle_with(dir: &Path, file: &str, builtin: &str, from: &str, to: &str) {
    let text = std::fs::read_to_string(
        Path::new(env!("CARGO_MANIFEST_DIR")).join(format!("vehicles/{builtin}.toml")),
    )
    .unwrap();
    assert!(text.contains(from));
    std::fs::write(dir.join(file), text.replacen(from, to, 1)).unwrap();
}

/// No temporary left behind in `dir` (and its subdirectories).
fn no_temporaries(dir: &Path) {
    for e in std::fs::read_dir(dir).unwrap() {
        let p = e.unwrap().path();
        assert!(
            !p.file_name().unwrap().to_string_lossy().ends_with(".tmp"),
            "{p:?} left behind"
        );
        if p.is_dir() {
            no_temporaries(&p);
        }
    }
}

/// `--jobs 100000` once spawned 100 000 threads: capped at 4 per core,
/// with a note; the result is the same as with the default.
#[test]
fn jobs_beyond_four_per_core_are_capped_with_a_note() {
    let dir = tempfile::tempdir().unwrap();
    let d = dir.path();
    let sweep = |jobs: &str, out: &str| {
        run(
            d,
            &[
                "sweep",
                "--vehicle",
                "leopard1",
                "--speed",
                "3:4:0.5",
                "--spectra",
                "none",
                "--jobs",
                jobs,
                "--out",
                out,
            ],
        )
    };
    let many = sweep("100000", "many");
    assert_eq!(many.status.code(), Some(0), "{}", stderr(&many));
    assert!(
        stderr(&many).contains("note: --jobs 100000 capped at"),
        "{}",
        stderr(&many)
    );
    assert!(sweep("1", "one").status.success());
    assert_eq!(
        std::fs::read(d.join("many/peaks.csv")).unwrap(),
        std::fs::read(d.join("one/peaks.csv")).unwrap()
    );
}

/// `--peaks` huge once overflowed a capacity (101) or aborted on a 48 TB
/// allocation (134), leaving two temporaries: refused before the output
/// directory is touched.
#[test]
fn peaks_beyond_the_limit_are_refused_before_anything_is_staged() {
    let dir = tempfile::tempdir().unwrap();
    for (n, code) in [
        ("18446744073709551615", 2),
        ("1000000000000", 2),
        ("1001", 2),
        ("1000", 0),
    ] {
        let args = [
            "sweep",
            "--vehicle",
            "leopard1",
            "--speed",
            "3.9",
            "--peaks",
            n,
            "--out",
            "pk",
        ];
        let o = run(dir.path(), &args);
        assert_eq!(o.status.code(), Some(code), "{n}: {}", stderr(&o));
        if code == 2 {
            assert!(stderr(&o).contains("--peaks"), "{}", stderr(&o));
            assert!(!dir.path().join("pk").exists());
        }
    }
    no_temporaries(dir.path());
}

/// Each range × loss-factor combination held a heat map in memory (up to
/// 2000 × 1200 levels each): beyond 100 combinations none is drawn, with a
/// note, and peaks.csv is still complete.
#[test]
fn many_range_and_loss_combinations_draw_no_heat_maps_but_complete_csvs() {
    let dir = tempfile::tempdir().unwrap();
    let o = run_words(
        dir.path(),
        "sweep --vehicle leopard1 --speed 3.9 --range 10:110:1 --spectra none --out m",
    );
    assert_eq!(o.status.code(), Some(0), "{}", stderr(&o));
    assert!(
        stderr(&o).contains("heat maps are drawn for at most 100"),
        "{}",
        stderr(&o)
    );
    let peaks = std::fs::read_to_string(dir.path().join("m/peaks.csv")).unwrap();
    let ranges: std::collections::BTreeSet<&str> = peaks
        .lines()
        .skip(1)
        .map(|l| l.split(',').nth(1).unwrap())
        .collect();
    assert_eq!(ranges.len(), 101);
    assert!(!std::fs::read_dir(dir.path().join("m")).unwrap().any(|e| e
        .unwrap()
        .path()
        .extension()
        .is_some_and(|x| x == "png")));
}

/// A field below 1e-300 (a range of 3000 km; a profile of 1e-308 m; a
/// signal of 1e-310 m) used to hang the plot: the axis scale 10^-310
/// underflowed to 0 and plotters' tick search spun. Now every plot ends,
/// the plot says the field has underflowed, and so does the summary
/// (which no longer reports the DC bin as the strongest peak).
#[test]
fn underflowed_fields_are_reported_and_every_plot_finishes() {
    let dir = tempfile::tempdir().unwrap();
    let d = dir.path();
    let o = run_words(
        d,
        "spectrum --vehicle leopard1 --range 3e6 --png r.png --csv r.csv",
    );
    assert_eq!(o.status.code(), Some(0), "{}", stderr(&o));
    let out = String::from_utf8_lossy(&o.stdout);
    assert!(out.contains("none: |v_z| has underflowed"), "{out}");
    assert!(
        !out.contains("       0.0  "),
        "the DC bin is not a peak: {out}"
    );
    assert!(stderr(&o).contains("note: Leopard 1 MBT: |v_z| has underflowed"));
    image::open(d.join("r.png")).unwrap();

    vehicle_with(
        d,
        "h308.toml",
        "leopard1",
        "height_m = 0.01",
        "height_m = 1e-308",
    );
    vehicle_with(
        d,
        "h310.toml",
        "leopard1",
        "height_m = 0.01",
        "height_m = 1e-310",
    );
    vehicle_with(
        d,
        "h0.toml",
        "leopard1",
        "height_m = 0.01",
        "height_m = 0.0",
    );
    for args in [
        "spectrum --vehicle h308.toml --png a.png",
        "spectrum --vehicle h308.toml --plot all --db --log-freq --png b.svg",
        "spectrum --vehicle h0.toml --png z.png",
        "signal --vehicle h310.toml --duration 2 --png s.png --spectrogram sg.png",
        "sweep --vehicle leopard1 --speed 3:4:0.5 --range 3e6 --out sw",
    ] {
        let o = run_words(d, args);
        assert_eq!(o.status.code(), Some(0), "{args:?}: {}", stderr(&o));
        let all = format!("{}{}", String::from_utf8_lossy(&o.stdout), stderr(&o));
        assert!(
            all.contains("underflowed") || all.contains("is 0 at every bin"),
            "{args:?}: {all}"
        );
    }
    image::open(d.join("sw/sweep.png")).unwrap();
}

/// Every subcommand refuses an output that is one of its inputs (directly,
/// through a symlink, inside `--out`, as a sidecar) and leaves the input
/// byte for byte.
#[test]
fn no_output_overwrites_an_input() {
    let dir = tempfile::tempdir().unwrap();
    let d = dir.path();
    vehicle_with(d, "in.toml", "fuchs", "name", "name");
    std::fs::create_dir(d.join("sw")).unwrap();
    std::fs::copy(d.join("in.toml"), d.join("sw/peaks.csv")).unwrap();
    std::fs::copy(d.join("in.toml"), d.join("x.wav.json")).unwrap();
    std::fs::copy(
        Path::new(env!("CARGO_MANIFEST_DIR")).join("grounds/sand.toml"),
        d.join("soft.toml"),
    )
    .unwrap();
    assert!(run_words(
        d,
        "signal --vehicle fuchs --duration 2 --csv s.csv --wav sig.wav"
    )
    .status
    .success());
    #[cfg(unix)]
    std::os::unix::fs::symlink("in.toml", d.join("link.csv")).unwrap();
    let inputs = [
        "in.toml",
        "sw/peaks.csv",
        "x.wav.json",
        "soft.toml",
        "s.csv",
        "sig.wav",
        "sig.wav.json",
    ];
    let before: Vec<Vec<u8>> = inputs
        .iter()
        .map(|f| std::fs::read(d.join(f)).unwrap())
        .collect();
    let mut cases: Vec<&str> = vec![
        "signal --vehicle in.toml --csv in.toml",
        "signal --vehicle x.wav.json --wav x.wav",
        "signal --vehicle in.toml --sac ./in.toml",
        "analyse s.csv --csv s.csv",
        "analyse sig.wav --png sig.wav",
        "analyse sig.wav --csv sig.wav",
        "sweep --vehicle sw/peaks.csv --speed 3 --out sw",
        "dispersion --ground soft.toml --csv soft.toml",
        "spectrum --vehicle in.toml --estimator welch --csv sw/../in.toml",
        "spectrum --vehicle leopard1 --ground soft.toml --compare-green --png soft.toml",
    ];
    if cfg!(unix) {
        cases.push("spectrum --vehicle in.toml --csv link.csv");
    }
    for args in &cases {
        let o = run_words(d, args);
        assert_eq!(o.status.code(), Some(2), "{args:?}: {}", stderr(&o));
        assert!(
            stderr(&o).contains("is the input file")
                && stderr(&o).contains("refusing to overwrite it"),
            "{args:?}: {}",
            stderr(&o)
        );
    }
    for (f, b) in inputs.iter().zip(&before) {
        assert_eq!(&std::fs::read(d.join(f)).unwrap(), b, "{f} changed");
    }
    no_temporaries(d);
}

/// A 10 MB name took 90 s to plot and a TOML error on a 10 MB line printed
/// 20 MB: names are limited, quoted lines and values are cut, and control
/// characters from files or flags are escaped in messages.
#[test]
fn huge_names_and_lines_give_short_messages() {
    let dir = tempfile::tempdir().unwrap();
    let d = dir.path();
    let big = "N".repeat(10_000_000);
    vehicle_with(d, "name.toml", "leopard1", "Leopard 1 MBT", &big);
    let number = format!("1{}x", "1".repeat(10_000_000));
    vehicle_with(d, "line.toml", "leopard1", "42500.0", &number);
    vehicle_with(
        d,
        "kind.toml",
        "leopard1",
        "\"tracked\"",
        &format!("\"{big}\""),
    );
    for (file, fragment) in [
        (
            "name.toml",
            "must be at most 200 characters (it has 10000000)",
        ),
        ("line.toml", "line.toml:"),
        ("kind.toml", "kind = "),
    ] {
        let o = run(d, &["spectrum", "--vehicle", file, "--png", "p.png"]);
        assert_eq!(o.status.code(), Some(2), "{file}: {}", stderr(&o));
        let e = stderr(&o);
        assert!(e.len() < 2000, "{file}: {} bytes of message", e.len());
        assert!(e.contains(fragment), "{file}: {e}");
    }
    // A long name on the command line is cut too.
    let o = run(d, &["describe", "--vehicle", &"z".repeat(100_000)]);
    assert_eq!(o.status.code(), Some(2));
    assert!(
        stderr(&o).len() < 1000 && stderr(&o).contains("(100000 characters)"),
        "{}",
        stderr(&o)
    );
}

/// NaN, inf and numbers beyond double precision used to reach the outputs
/// with exit 0: refused on reading, in the Welch sums, and before a 32-bit
/// SAC sample or header word would become ±inf.
#[test]
fn non_finite_records_and_values_beyond_f32_are_refused() {
    let dir = tempfile::tempdir().unwrap();
    let d = dir.path();
    let wav = |name: &str, samples: &[f32]| {
        let spec = hound::WavSpec {
            channels: 1,
            sample_rate: 1000,
            bits_per_sample: 32,
            sample_format: hound::SampleFormat::Float,
        };
        let mut w = hound::WavWriter::create(d.join(name), spec).unwrap();
        for &x in samples {
            w.write_sample(x).unwrap();
        }
        w.finalize().unwrap();
    };
    let sine: Vec<f32> = (0..1000).map(|i| (i as f32 * 0.1).sin()).collect();
    let mut nan = sine.clone();
    nan[500] = f32::NAN;
    let mut inf = sine.clone();
    inf[500] = f32::INFINITY;
    wav("nan.wav", &nan);
    wav("inf.wav", &inf);
    wav("big.wav", &sine);
    std::fs::write(
        d.join("big.wav.json"),
        r#"{"scale_factor": 1e308, "unit": "velocity_m_s"}"#,
    )
    .unwrap();
    wav("neg.wav", &sine);
    std::fs::write(d.join("neg.wav.json"), r#"{"scale_factor": -1}"#).unwrap();
    let mut csv = String::from("time_s,velocity_m_s\n");
    for i in 0..1000 {
        csv.push_str(&format!(
            "{},{}\n",
            i as f64 * 1e-3,
            if i % 2 == 0 { 1.7e308 } else { -1.7e308 }
        ));
    }
    std::fs::write(d.join("huge.csv"), csv).unwrap();
    // White noise of ±1.5e154: a PSD in range (about 5e305), a mean
    // square beyond it (2.25e308).
    let mut csv = String::from("time_s,velocity_m_s\n");
    let mut state = 12345u64;
    for i in 0..1000 {
        state = state
            .wrapping_mul(6364136223846793005)
            .wrapping_add(1442695040888963407);
        let sign = if state >> 63 == 0 { 1.0 } else { -1.0 };
        csv.push_str(&format!("{},{}\n", i as f64 * 1e-3, sign * 1.5e154));
    }
    std::fs::write(d.join("square.csv"), csv).unwrap();
    for (args, fragment) in [
        ("analyse nan.wav --csv o.csv", "sample 500 is NaN"),
        ("analyse inf.wav --csv o.csv", "sample 500 is inf"),
        (
            "analyse big.wav --csv o.csv",
            "the PSD exceeds double precision",
        ),
        (
            "analyse neg.wav --csv o.csv",
            "scale_factor = -1 is not allowed",
        ),
        (
            "analyse huge.csv --csv o.csv",
            "the PSD exceeds double precision",
        ),
        (
            "analyse square.csv --csv o.csv",
            "exceeds double precision: rescale the record",
        ),
        (
            "signal --vehicle leopard1 --noise 1e300 --sac n.sac",
            "does not fit a 32-bit float",
        ),
        (
            "signal --vehicle leopard1 --range 1e-300 --sac r.sac",
            "does not fit a 32-bit float",
        ),
    ] {
        let o = run_words(d, args);
        assert_eq!(o.status.code(), Some(2), "{args:?}: {}", stderr(&o));
        assert!(stderr(&o).contains(fragment), "{args:?}: {}", stderr(&o));
    }
    for f in ["o.csv", "n.sac", "r.sac"] {
        assert!(!d.join(f).exists(), "{f} written");
    }
    // A record scaled into range is analysed as before (the PSD is computed
    // on scaled samples and scaled back).
    std::fs::write(d.join("big.wav.json"), r#"{"scale_factor": 1e150}"#).unwrap();
    let o = run_words(d, "analyse big.wav --csv ok.csv");
    assert_eq!(o.status.code(), Some(0), "{}", stderr(&o));
    let text = std::fs::read_to_string(d.join("ok.csv")).unwrap();
    assert!(!text.contains("NaN") && !text.contains("inf"), "{text}");
}

/// `--compare-green` printed a table of NaN for a vehicle with no profile
/// (height 0): the ratio to a zero field is said to be undefined.
#[test]
fn compare_green_ratio_to_a_zero_field_is_undefined_not_nan() {
    let dir = tempfile::tempdir().unwrap();
    vehicle_with(
        dir.path(),
        "flat.toml",
        "leopard1",
        "height_m = 0.01",
        "height_m = 0.0",
    );
    seisig(dir.path())
        .args([
            "spectrum",
            "--vehicle",
            "flat.toml",
            "--compare-green",
            "--csv",
            "g.csv",
            "--png",
            "g.png",
        ])
        .timeout(Duration::from_secs(60))
        .assert()
        .success()
        .stdout(
            predicate::str::contains("undefined (Eq 11 gives |v_z| = 0e0)")
                .and(predicate::str::contains(
                    "no ratio: |v_z| by Eq 11 is 0 at every bin",
                ))
                .and(predicate::str::contains("NaN").not()),
        );
}

/// `--vehicle /dev/zero` (and an endless stdin) was read without limit; a
/// FIFO was "no file of that name". Now every input is read up to a limit
/// stated in the message, and a FIFO is read like a file.
#[cfg(unix)]
#[test]
fn endless_inputs_are_cut_at_a_limit_and_fifos_are_read() {
    let dir = tempfile::tempdir().unwrap();
    let d = dir.path();
    for args in [
        "describe --vehicle /dev/zero",
        "spectrum --vehicle leopard1 --ground /dev/zero",
    ] {
        assert_refused(
            d,
            args,
            "cannot read /dev/zero: longer than 16 MiB, the limit for a",
        );
    }
    let fifo = d.join("fifo");
    assert!(std::process::Command::new("mkfifo")
        .arg(&fifo)
        .status()
        .unwrap()
        .success());
    let text =
        std::fs::read_to_string(Path::new(env!("CARGO_MANIFEST_DIR")).join("vehicles/fuchs.toml"))
            .unwrap();
    let writer = std::thread::spawn(move || std::fs::write(fifo, text).unwrap());
    let o = run_words(d, "describe --vehicle fifo");
    writer.join().unwrap();
    assert_eq!(o.status.code(), Some(0), "{}", stderr(&o));
    assert!(String::from_utf8_lossy(&o.stdout).contains("Transportpanzer Fuchs"));
}

/// `--csv keep.csv --png /dev/full` replaced keep.csv and then failed on
/// the device (exit 1): devices are now written after every file is
/// staged and before any is renamed, so a failed run changes no file.
#[test]
fn a_failing_device_output_changes_no_file() {
    let dir = tempfile::tempdir().unwrap();
    let d = dir.path();
    std::fs::write(d.join("keep.csv"), "OLD\n").unwrap();
    let o = run_words(
        d,
        "spectrum --vehicle leopard1 --csv keep.csv --png /dev/full",
    );
    assert_eq!(o.status.code(), Some(1), "{}", stderr(&o));
    assert!(stderr(&o).contains("/dev/full"), "{}", stderr(&o));
    assert_eq!(
        std::fs::read_to_string(d.join("keep.csv")).unwrap(),
        "OLD\n"
    );
    no_temporaries(d);
    // /dev/null as an output still works, beside a file.
    let o = run_words(
        d,
        "spectrum --vehicle leopard1 --csv keep.csv --png /dev/null",
    );
    assert_eq!(o.status.code(), Some(0), "{}", stderr(&o));
    assert!(std::fs::read_to_string(d.join("keep.csv"))
        .unwrap()
        .starts_with("frequency_hz"));
}

/// `--csv - --png p.png | head -1` exited 0 and never wrote p.png (the
/// CSV went to stdout first and the closed pipe ended the run): the files
/// are written before stdout, so a reader that goes away costs nothing.
#[test]
fn files_are_written_before_stdout_so_a_closed_pipe_keeps_them() {
    let dir = tempfile::tempdir().unwrap();
    let d = dir.path();
    for args in [
        "spectrum --vehicle fuchs --csv - --png p.png",
        "spectrum --vehicle fuchs --estimator welch --csv - --png w.png",
        "signal --vehicle fuchs --duration 2 --csv - --png s.png",
        "dispersion --csv - --png d.png",
    ] {
        let mut child = std::process::Command::new(env!("CARGO_BIN_EXE_seisig"))
            .current_dir(d)
            .args(args.split_whitespace())
            .stdout(std::process::Stdio::piped())
            .stderr(std::process::Stdio::piped())
            .spawn()
            .unwrap();
        // The reader goes away before the first byte: the worst `head -1`.
        drop(child.stdout.take());
        let o = child.wait_with_output().unwrap();
        assert_eq!(o.status.code(), Some(0), "{args}: {}", stderr(&o));
        let png = args.split_whitespace().last().unwrap();
        let bytes = std::fs::read(d.join(png)).unwrap_or_default();
        assert!(bytes.starts_with(b"\x89PNG"), "{args}: {png} not written");
    }
}

/// A killed sweep left its 200-260 MB `.seisig-*.tmp` streams behind:
/// SIGTERM and SIGINT now remove every registered temporary and exit with
/// 143 and 130, as a shell reports the signal. The sweep is signalled at a
/// known point (the test hook: every case streamed, its JSON and heat maps
/// staged, nothing renamed), where all its temporaries exist at once.
#[test]
fn an_interrupted_sweep_removes_its_temporaries() {
    for (signal, code) in [(libc::SIGTERM, 143), (libc::SIGINT, 130)] {
        let dir = tempfile::tempdir().unwrap();
        let out = dir.path().join("big");
        let held = Held::spawn(
            dir.path(),
            &[
                "sweep",
                "--vehicle",
                "leopard1",
                "--speed",
                "1:15:0.25",
                "--jobs",
                "2",
                "--out",
                out.to_str().unwrap(),
            ],
        );
        let staged: Vec<u64> = std::fs::read_dir(&out)
            .unwrap()
            .map(|e| e.unwrap())
            .filter(|e| e.file_name().to_string_lossy().starts_with(".seisig-"))
            .map(|e| e.metadata().unwrap().len())
            .collect();
        assert!(
            staged.len() >= 3 && staged.iter().any(|&n| n > 1 << 20),
            "staged temporaries of {staged:?} bytes"
        );
        let o = held.signal(signal);
        assert_eq!(
            o.status.code(),
            Some(code),
            "signal {signal}: {}",
            stderr(&o)
        );
        no_temporaries(dir.path());
        assert!(!out.join("spectra.csv").exists() && !out.join("peaks.csv").exists());
    }
}

/// A dangling symlink as an output was silently replaced by a regular
/// file: it is refused up front (as `cp` refuses to write through one),
/// the link kept and nothing created where it points.
#[test]
fn a_dangling_symlink_output_is_refused_and_kept() {
    let dir = tempfile::tempdir().unwrap();
    let d = dir.path();
    std::os::unix::fs::symlink("missing.csv", d.join("out.csv")).unwrap();
    std::os::unix::fs::symlink("nowhere/sweep.json", d.join("j")).unwrap();
    for args in [
        "spectrum --vehicle leopard1 --csv out.csv",
        "spectrum --vehicle leopard1 --csv x.csv --png out.csv",
        "signal --vehicle leopard1 --csv out.csv",
        "analyse x.wav --csv out.csv",
        "dispersion --csv out.csv",
    ] {
        assert_refused(
            d,
            args,
            "out.csv is a symbolic link to missing.csv, which does not exist",
        );
    }
    assert!(std::fs::symlink_metadata(d.join("out.csv"))
        .unwrap()
        .file_type()
        .is_symlink());
    assert!(!d.join("missing.csv").exists() && !d.join("x.csv").exists());
    // The library refuses it too, for callers that skip the guard.
    let e = seisig::output::atomic::write_file(&d.join("out.csv"), b"x").unwrap_err();
    assert!(e.to_string().contains("which does not exist"), "{e}");
}

/// Each reproducer of issue 12 named a flag the command does not have, or
/// one the user never gave: each message names the flags of the command
/// given, and never the wrong one.
#[test]
fn errors_name_the_flags_of_the_command_given() {
    let dir = tempfile::tempdir().unwrap();
    let d = dir.path();
    // A WAV with no samples, and one at 0 Hz.
    let wav = |rate: u32, n: usize| {
        let data: Vec<u8> = (0..n)
            .flat_map(|i| (0.1 * i as f32).to_le_bytes())
            .collect();
        let mut fmt = Vec::new();
        for x in [3u16, 1] {
            fmt.extend(x.to_le_bytes());
        }
        fmt.extend(rate.to_le_bytes());
        fmt.extend((rate * 4).to_le_bytes());
        for x in [4u16, 32] {
            fmt.extend(x.to_le_bytes());
        }
        let mut body = b"WAVEfmt ".to_vec();
        body.extend(16u32.to_le_bytes());
        body.extend(fmt);
        body.extend(b"data");
        body.extend((data.len() as u32).to_le_bytes());
        body.extend(data);
        let mut out = b"RIFF".to_vec();
        out.extend((body.len() as u32).to_le_bytes());
        out.extend(body);
        out
    };
    std::fs::write(d.join("none.wav"), wav(1000, 0)).unwrap();
    std::fs::write(d.join("zero.wav"), wav(0, 100)).unwrap();
    std::fs::write(d.join("empty.wav"), b"").unwrap();
    for (args, names, never) in [
        (
            "signal --vehicle leopard1 --input-window 1e9",
            "--input-window",
            "--window =",
        ),
        (
            "signal --vehicle leopard1 --offset 20 --speed 1e-9",
            "--from -100 to --to 100",
            "--window",
        ),
        (
            "signal --vehicle leopard1 --speed 1e-9",
            "--duration",
            "--window",
        ),
        (
            "signal --vehicle leopard1 --input-window 0.01",
            "--input-window",
            "--window =",
        ),
        (
            "signal --vehicle leopard1 --sample-rate 1e9 --duration 0.1",
            "--sample-rate",
            "--fmax",
        ),
        (
            "signal --vehicle leopard1 --sample-rate 1e9 --duration 0.1 --input-window 0.05",
            "--sample-rate",
            "--df",
        ),
        (
            "spectrum --vehicle leopard1 --estimator welch --window 1e300",
            "--window",
            "--duration",
        ),
        ("analyse none.wav", "none.wav: 0 samples", "--segment"),
        ("analyse zero.wav", "zero.wav", "--segment"),
        ("analyse empty.wav", "empty.wav", "--segment"),
    ] {
        let o = run_words(d, args);
        let e = stderr(&o);
        assert_eq!(o.status.code(), Some(2), "{args}: {e}");
        assert!(e.contains(names) && !e.contains(never), "{args}: {e}");
        assert_eq!(e.lines().count(), 1, "{args}: {e}");
    }
}

/// Paths the user gives are echoed in the summary ("wrote …"): their
/// terminal control characters are escaped there as in error messages.
#[test]
fn control_characters_in_echoed_paths_are_escaped() {
    let dir = tempfile::tempdir().unwrap();
    let o = run(
        dir.path(),
        &[
            "spectrum",
            "--vehicle",
            "leopard1",
            "--csv",
            "a\u{1b}[31m.csv",
        ],
    );
    assert_eq!(o.status.code(), Some(0), "{}", stderr(&o));
    let out = String::from_utf8_lossy(&o.stdout);
    assert!(
        !out.contains('\u{1b}') && out.contains("a\\u{1b}[31m.csv"),
        "{out}"
    );
    assert!(dir.path().join("a\u{1b}[31m.csv").exists());
}

/// The layered cost estimate was once linear in the layers while the
/// whole-matrix solve was not (30 layers: no note and 66 s; 1000: "some
/// 165 s", really hours), `describe` and
/// `dispersion` had no guard, and a sweep started thousands of wave fields
/// without a word. Every one of these is now refused or guarded at once.
#[test]
fn many_layers_and_layered_sweeps_are_guarded_at_once() {
    let dir = tempfile::tempdir().unwrap();
    let d = dir.path();
    let mut text = String::from(
        "name = \"1000 layers\"\ndensity_kg_m3 = 1900.0\nshear_modulus_pa = 8.0e7\npoisson_ratio = 0.25\nloss_factor = 0.04\n",
    );
    for i in 0..1000 {
        let mu = if i % 2 == 0 { "1.5e7" } else { "3.0e7" };
        text.push_str(&format!(
            "\n[[layers]]\nthickness_m = 1.0\ndensity_kg_m3 = 1700.0\nshear_modulus_pa = {mu}\npoisson_ratio = 0.3\nloss_factor = 0.05\n"
        ));
    }
    std::fs::write(d.join("many.toml"), text).unwrap();
    let data = Path::new(env!("CARGO_MANIFEST_DIR")).join("tests/data/three_layers.toml");
    let three = data.to_str().unwrap();
    for (args, code, says) in [
        ("describe --ground many.toml".to_string(), 0, "fundamental Rayleigh mode: not computed here"),
        ("dispersion --ground many.toml --csv d.csv".into(), 2, "more than the limit of one hour"),
        (
            // Since the block elimination (2026-12-18) a kernel evaluation
            // is linear in the layers: 0-20 Hz at 11.8 m on 1000 layers is
            // estimated at 35 s and takes 10 s, so the refused case is 3 km.
            "spectrum --vehicle leopard1 --ground many.toml --green full --fmax 200 --range 3000 --csv s.csv".into(),
            2,
            "more than the limit of one hour",
        ),
        (
            format!("sweep --vehicle leopard1 --ground {three} --green full --speed 3:4:1 --range 10:3000:1 --out sw"),
            2,
            "the sweep's 2991 layered wave field(s) (--green full) would take about",
        ),
    ] {
        let start = std::time::Instant::now();
        let o = run_words(d, &args);
        assert_eq!(o.status.code(), Some(code), "{args}: {}", stderr(&o));
        let all = format!("{}{}", stderr(&o), String::from_utf8_lossy(&o.stdout));
        assert!(all.contains(says), "{args}: {all}");
        assert!(start.elapsed() < Duration::from_secs(10), "{args}: {:?}", start.elapsed());
    }
    assert!(!d.join("sw").exists() && !d.join("d.csv").exists());
}

/// A steady-state `signal` on layered ground computes the full field at
/// every track line below f_s/2; at 100-200 kHz and 300 m that ran on
/// without a word. It is guarded like any layered wave field: at 400 kHz
/// the estimate is 2.5 hours (200 kHz, with the kernel interpolated, is
/// estimated at 37 minutes and allowed).
#[test]
fn a_layered_steady_state_signal_is_guarded() {
    let dir = tempfile::tempdir().unwrap();
    let data = Path::new(env!("CARGO_MANIFEST_DIR")).join("tests/data/three_layers.toml");
    let line = format!(
        "signal --vehicle leopard1 --ground {} --green full --duration 0.1 --sample-rate 400000 --range 300 --csv x.csv",
        data.display()
    );
    let start = std::time::Instant::now();
    assert_refused(dir.path(), &line, "track lines up to");
    assert!(start.elapsed() < Duration::from_secs(10));
    assert!(!dir.path().join("x.csv").exists());
}
