//! One stdout path for every subcommand (issue 11, item 8): a reader that
//! goes away (`| head`, `| true`) ends the command quietly with exit 0; a
//! stdout that cannot be written (`> /dev/full`) is an error, exit 1, with
//! a message — never a panic (101).

use std::process::{Command, Stdio};

fn commands(dir: &std::path::Path) -> Vec<Vec<String>> {
    let d = dir.display();
    [
        "spectrum --vehicle leopard1 --csv a.csv".to_string(),
        "spectrum --vehicle leopard1 --csv - --png p.png".to_string(),
        "spectrum --vehicle leopard1 --json --csv j.csv".to_string(),
        format!("figures --out {d}/figs"),
        "sweep --vehicle leopard1 --speed 3:4:1 --spectra none --out sw".to_string(),
        "signal --vehicle leopard1 --duration 1 --csv s.csv".to_string(),
        "signal --vehicle leopard1 --duration 1 --csv -".to_string(),
        "analyse s.csv --csv psd.csv".to_string(),
        "dispersion --ground tests/data/soft_layer.toml --csv disp.csv".to_string(),
        "describe --vehicle leopard1".to_string(),
        "vehicles".to_string(),
        "grounds".to_string(),
        "completions bash".to_string(),
    ]
    .iter()
    .map(|c| c.split(' ').map(String::from).collect())
    .collect()
}

fn run(dir: &std::path::Path, args: &[String], stdout: Stdio) -> std::process::Child {
    let bin = assert_cmd::cargo::cargo_bin("seisig");
    let mut args = args.to_vec();
    for a in args.iter_mut() {
        if a.starts_with("tests/") {
            *a = format!("{}/{a}", env!("CARGO_MANIFEST_DIR"));
        }
    }
    Command::new(bin)
        .args(&args)
        .current_dir(dir)
        .stdout(stdout)
        .stderr(Stdio::piped())
        .spawn()
        .unwrap()
}

#[test]
fn every_subcommand_stops_quietly_on_a_closed_pipe_and_fails_cleanly_on_a_full_disk() {
    let dir = tempfile::tempdir().unwrap();
    // The record `analyse` reads.
    run(dir.path(), &commands(dir.path())[5], Stdio::null())
        .wait()
        .unwrap();
    for args in commands(dir.path()) {
        let mut child = run(dir.path(), &args, Stdio::piped());
        drop(child.stdout.take());
        let out = child.wait_with_output().unwrap();
        let err = String::from_utf8_lossy(&out.stderr);
        assert_eq!(
            out.status.code(),
            Some(0),
            "{args:?} on a closed pipe: {err}"
        );
        assert!(!err.contains("panicked"), "{args:?}: {err}");

        let full = std::fs::OpenOptions::new()
            .write(true)
            .open("/dev/full")
            .unwrap();
        let out = run(dir.path(), &args, Stdio::from(full))
            .wait_with_output()
            .unwrap();
        let err = String::from_utf8_lossy(&out.stderr);
        assert_eq!(out.status.code(), Some(1), "{args:?} > /dev/full: {err}");
        assert!(
            err.contains("cannot write <stdout>") && !err.contains("panicked"),
            "{args:?}: {err}"
        );
    }
}
