//! `seisig sweep`: equal to single spectra bit for bit, shards and thread
//! counts change nothing, bad lists are refused before any work.

use std::collections::BTreeMap;
use std::path::Path;

use predicates::prelude::*;

use crate::reference::seisig;

fn read(path: &Path) -> String {
    std::fs::read_to_string(path).unwrap()
}

/// Rows of spectra.csv (without header) keyed by (speed, range, loss) text.
fn rows_by_case(text: &str) -> BTreeMap<(String, String, String), Vec<String>> {
    let mut out: BTreeMap<_, Vec<String>> = BTreeMap::new();
    for line in text.lines().skip(1) {
        let f: Vec<&str> = line.splitn(4, ',').collect();
        out.entry((f[0].to_string(), f[1].to_string(), f[2].to_string()))
            .or_default()
            .push(f[3].to_string());
    }
    out
}

/// Every case of a sweep equals `seisig spectrum` with the same options,
/// bit for bit (the floats are printed in their shortest exact form), for
/// both transforms.
#[test]
fn sweep_equals_single_spectra() {
    let dir = tempfile::tempdir().unwrap();
    for transform in ["exact", "fft"] {
        let out = format!("sw-{transform}");
        seisig(dir.path())
            .args([
                "sweep",
                "--vehicle",
                "leopard1",
                "--speed",
                "2,3.9,7.5",
                "--range",
                "11.8,40",
                "--transform",
                transform,
                "--out",
                &out,
            ])
            .assert()
            .success();
        let sweep = rows_by_case(&read(&dir.path().join(&out).join("spectra.csv")));
        assert_eq!(sweep.len(), 6);
        for speed in ["2", "3.9", "7.5"] {
            for range in ["11.8", "40"] {
                let csv = format!("{transform}-{speed}-{range}.csv");
                seisig(dir.path())
                    .args([
                        "spectrum",
                        "--vehicle",
                        "leopard1",
                        "--speed",
                        speed,
                        "--range",
                        range,
                        "--transform",
                        transform,
                        "--csv",
                        &csv,
                    ])
                    .assert()
                    .success();
                let single: Vec<String> = read(&dir.path().join(&csv))
                    .lines()
                    .skip(1)
                    .map(String::from)
                    .collect();
                let key = (
                    format!("{:?}", speed.parse::<f64>().unwrap()),
                    format!("{:?}", range.parse::<f64>().unwrap()),
                    "0.05".to_string(),
                );
                assert_eq!(sweep[&key], single, "{transform} V = {speed}, ρ = {range}");
            }
        }
    }
}

/// Shards 1/3, 2/3, 3/3 together hold exactly the rows of the whole sweep;
/// --jobs 1 and --jobs 2 write identical files.
#[test]
fn shards_and_threads_change_nothing() {
    let dir = tempfile::tempdir().unwrap();
    let base = [
        "sweep",
        "--vehicle",
        "fuchs",
        "--speed",
        "2:5:0.25",
        "--range",
        "11.8,30",
        "--loss-factor",
        "0.05,0.1",
    ];
    let run = |extra: &[&str], out: &str| {
        let mut args: Vec<&str> = base.to_vec();
        args.extend_from_slice(extra);
        args.extend_from_slice(&["--out", out]);
        seisig(dir.path()).args(&args).assert().success();
    };
    run(&["--jobs", "1"], "one");
    run(&["--jobs", "2"], "two");
    for f in ["spectra.csv", "peaks.csv"] {
        assert_eq!(
            read(&dir.path().join("one").join(f)),
            read(&dir.path().join("two").join(f)),
            "{f}"
        );
    }
    let mut joined = BTreeMap::new();
    for k in 1..=3 {
        let out = format!("shard{k}");
        run(&["--shard", &format!("{k}/3")], &out);
        let rows = rows_by_case(&read(&dir.path().join(&out).join("spectra.csv")));
        for (key, v) in rows {
            assert!(joined.insert(key, v).is_none(), "a case in two shards");
        }
    }
    assert_eq!(
        joined,
        rows_by_case(&read(&dir.path().join("one/spectra.csv")))
    );
    let json: serde_json::Value =
        serde_json::from_str(&read(&dir.path().join("shard2/sweep.json"))).unwrap();
    assert_eq!(json["cases_in_sweep"], 52);
    assert_eq!(json["shard"]["index"], 2);
    assert!(json["command_line"]
        .as_array()
        .unwrap()
        .iter()
        .any(|a| a == "2/3"));
}

/// peaks.csv: up to N peaks per case, labels quoted. Only lines are peaks
/// (window leakage is not): below 200 Hz Fuchs at 3-4 m/s has one, its
/// tread line, so each case has one row.
#[test]
fn peaks_csv_and_heat_map() {
    let dir = tempfile::tempdir().unwrap();
    seisig(dir.path())
        .args([
            "sweep",
            "--vehicle",
            "fuchs",
            "--speed",
            "3:4:0.5",
            "--peaks",
            "3",
            "--spectra",
            "none",
            "--out",
            "o",
        ])
        .assert()
        .success();
    assert!(!dir.path().join("o/spectra.csv").exists());
    let peaks = read(&dir.path().join("o/peaks.csv"));
    let lines: Vec<&str> = peaks.lines().collect();
    assert_eq!(
        lines[0],
        "speed_m_s,range_m,loss_factor,rank,frequency_hz,velocity_m_s_per_hz,label"
    );
    assert_eq!(lines.len(), 1 + 3);
    for (line, speed) in [(lines[1], 3.0), (lines[2], 3.5), (lines[3], 4.0)] {
        let f: Vec<&str> = line.split(',').collect();
        let freq: f64 = f[4].parse().unwrap();
        assert!((freq - speed / 0.025).abs() <= 0.5, "{line}");
        assert_eq!(f[6], "\"1 x V/a\"");
    }
    let img = image::open(dir.path().join("o/sweep.png")).unwrap();
    assert_eq!((img.width(), img.height()), (1200, 800));
}

#[test]
fn bad_sweeps_are_refused_before_any_work() {
    let dir = tempfile::tempdir().unwrap();
    for (extra, fragment) in [
        (&["--speed", "1:15:0"][..], "STEP = 0 must be > 0"),
        (&["--speed", "15:1:0.1"][..], "STOP = 1 is below START = 15"),
        (&["--speed", ""][..], "empty"),
        (
            &["--speed", "1:5:1", "--range", "10,-5"][..],
            "--range = -5 is not allowed",
        ),
        (&["--speed", "0:5:1"][..], "--speed = 0 is not allowed"),
        (
            &["--speed", "1:5:1", "--loss-factor", "0.1,1.2"][..],
            "--loss-factor = 1.2 is not allowed: must be >= 0 and < 1",
        ),
        (&["--speed", "1:2001:0.001"][..], "more than --max-cases"),
        (&["--speed", "1:5:1", "--shard", "4/3"][..], "--shard"),
        (
            &["--speed", "1:5:1", "--jobs", "0"][..],
            "--jobs = 0 is not allowed",
        ),
    ] {
        let mut args = vec!["sweep", "--vehicle", "leopard1", "--out", "never"];
        args.extend_from_slice(extra);
        seisig(dir.path())
            .args(&args)
            .assert()
            .code(2)
            .stderr(predicate::str::contains(fragment));
        assert!(
            !dir.path().join("never").exists(),
            "{extra:?} created the output directory"
        );
    }
}
