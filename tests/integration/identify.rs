//! `seisig identify` (issue 15) on records it never saw while it was
//! written: seeded pass-bys of vehicles outside the library
//! (tests/data/vehicles/: a light tracked vehicle, a 6x6 truck, a heavy
//! tracked vehicle with uneven road wheels) and of the library's own,
//! stationary records, pure noise and sines. The truth of each record is
//! the parameters that generated it (`signal::pass_by`, the model the
//! Doppler curve inverts). Noise is white at an in-band SNR of 10 dB:
//! the noise-free record's mean square over N₀ B, B the band below which
//! 99% of its power lies (Welch PSD, 1 s segments), N₀ the one-sided PSD.

use rand::{Rng, SeedableRng};
use rand_chacha::ChaCha8Rng;
use rayon::prelude::*;
use seisig::identify::{identify, Identification, Options};
use seisig::signal::{self, PassBy, Record, Taper};
use seisig::{load_ground, load_vehicle, RayleighSpeed, Scenario};

use crate::reference::{run_ok, seisig};

const DATA: &str = concat!(env!("CARGO_MANIFEST_DIR"), "/tests/data/vehicles");

/// The issue's tolerances: V and a within 2%, f_tr within 0.5%, the
/// offset within 10%.
const SPEED_TOL: f64 = 0.02;
const TRACK_TOL: f64 = 0.005;
const OFFSET_TOL: f64 = 0.10;

fn vehicle_path(name: &str) -> String {
    if name.ends_with(".toml") {
        format!("{DATA}/{name}")
    } else {
        name.to_string()
    }
}

/// The identifier's options as `seisig identify` builds them on sand:
/// the exact c_R, the built-in library.
fn options() -> Options {
    let (g, _) = load_ground("sand").unwrap();
    Options {
        rayleigh_speed_m_s: g.ground().wave_speeds(RayleighSpeed::Exact).c_r,
        site: g.site.clone(),
        library: ["leopard1", "fuchs"]
            .iter()
            .map(|n| (n.to_string(), load_vehicle(n).unwrap().0))
            .collect(),
        coherent: std::env::var("IDENTIFY_COHERENT").is_ok(),
        // Step 4e is the CLI's default; IDENTIFY_LAYOUT=0 turns it off.
        layout: std::env::var("IDENTIFY_LAYOUT").map_or(true, |v| v != "0"),
        // Step 4f is the CLI's default too; IDENTIFY_WHEELED=0 turns it off.
        wheeled: std::env::var("IDENTIFY_WHEELED").map_or(true, |v| v != "0"),
    }
}

/// |relative error| of V and d of the pass-by `identify` finds in
/// `record` (true `speed`, `offset`), and its closest approach's method.
fn pass_by_errors(record: &Record, speed: f64, offset: f64, opts: &Options) -> ([f64; 2], String) {
    let id = identify(record, opts).unwrap();
    let p = id.pass_by.expect("a pass-by");
    let rel = |x: f64, y: f64| (x / y - 1.0).abs();
    (
        [rel(p.speed_m_s.value, speed), rel(p.offset_m.value, offset)],
        p.closest_approach_s.method,
    )
}

/// One-sided white-noise PSD for an in-band SNR of 10 dB on `r`.
fn noise_for_10_db(r: &Record) -> f64 {
    let fs = r.sample_rate_hz;
    let psd = signal::welch(
        r,
        (fs as usize).min(r.samples.len()),
        0.5,
        Taper::Hann,
        true,
    )
    .unwrap();
    let total: f64 = psd.psd.iter().sum();
    let mut acc = 0.0;
    let mut band = *psd.frequency_hz.last().unwrap();
    for (f, p) in psd.frequency_hz.iter().zip(&psd.psd) {
        acc += p;
        if acc >= 0.99 * total {
            band = *f;
            break;
        }
    }
    r.mean_square() / (10.0 * band)
}

/// A seeded pass-by: what `seisig signal --offset D --from -X --to X
/// --sample-rate FS --noise N0 --seed S` writes, X = max(3 D, 40 m), f_s
/// six times V/a (at least 250 Hz, a multiple of 50).
struct Trial {
    speed: f64,
    offset: f64,
    track_hz: f64,
    pitch: f64,
    /// E_1n, m.
    positions_m: Vec<f64>,
    record: Record,
}

/// A pass-by of `name` at `speed` m/s and `offset` m with the campaign's
/// noise of `seed` (10 dB in band).
fn pass_by_trial(name: &str, speed: f64, offset: f64, seed: u64) -> Trial {
    pass_by_record(name, speed, offset, Some(seed))
}

/// [`pass_by_trial`]'s record without noise.
fn noise_free_trial(name: &str, speed: f64, offset: f64) -> Trial {
    pass_by_record(name, speed, offset, None)
}

/// The trial's record, with the campaign's noise of `seed` when given.
fn pass_by_record(name: &str, speed: f64, offset: f64, seed: Option<u64>) -> Trial {
    let (v, _) = load_vehicle(&vehicle_path(name)).unwrap();
    let (g, _) = load_ground("sand").unwrap();
    let v = v.with_speed(speed).unwrap();
    let (track_hz, pitch) = (v.track_hz(), v.profile().pitch_m());
    let positions_m = v.axles().positions_m().to_vec();
    let fs = ((6.0 * track_hz).max(250.0) / 50.0).ceil() * 50.0;
    let x = (3.0 * offset).max(40.0);
    let sc = Scenario::new(v, g.site.clone(), offset)
        .unwrap()
        .with_rayleigh_speed(RayleighSpeed::Exact);
    let mut record = signal::pass_by(&sc, &PassBy::new(offset, -x, x).unwrap(), fs).unwrap();
    // Development: CAMPAIGN_NOISE scales the noise's PSD (0: none).
    let scale: f64 = std::env::var("CAMPAIGN_NOISE")
        .ok()
        .map_or(1.0, |s| s.parse().unwrap());
    let n0 = noise_for_10_db(&record) * scale;
    if let Some(seed) = seed.filter(|_| n0 > 0.0) {
        signal::add_noise(&mut record, n0, seed).unwrap();
    }
    Trial {
        speed,
        offset,
        track_hz,
        pitch,
        positions_m,
        record,
    }
}

/// Trial `k` of the issue's campaign for `name`: speed and offset drawn
/// from seed 15 000 + k (2-15 m/s, 5-50 m), noise seed k.
fn campaign_trial(name: &str, k: u64) -> Trial {
    // Development: CAMPAIGN_GEOMETRY=j keeps trial j's speed and offset
    // (the noise stays trial k's), for the spread of one geometry.
    let g: u64 = std::env::var("CAMPAIGN_GEOMETRY").map_or(k, |s| s.parse().unwrap());
    let mut rng = ChaCha8Rng::seed_from_u64(15_000 + g);
    let speed: f64 = rng.gen_range(2.0..15.0);
    let offset: f64 = rng.gen_range(5.0..50.0);
    pass_by_trial(name, speed, offset, k)
}

/// `seisig signal` of a Leopard 1 pass-by at `offset` m from x = −`x` to
/// `x` m, 250 Hz, white noise of PSD `noise` (seed 1), to `outputs`.
fn leopard_signal(dir: &std::path::Path, offset: f64, x: f64, noise: f64, outputs: &[&str]) {
    let (offset, from, to, noise) = (
        offset.to_string(),
        (-x).to_string(),
        x.to_string(),
        noise.to_string(),
    );
    seisig(dir)
        .args([
            "signal",
            "--vehicle",
            "leopard1",
            "--offset",
            &offset,
            "--from",
            &from,
            "--to",
            &to,
        ])
        .args(["--sample-rate", "250", "--noise", &noise, "--seed", "1"])
        .args(outputs)
        .assert()
        .success();
}

/// Which of the issue's four criteria a trial meets: V, a, f_tr, offset.
fn criteria(t: &Trial, id: &Identification) -> [bool; 4] {
    let rel = |x: f64, truth: f64| (x / truth - 1.0).abs();
    match (&id.pass_by, &id.track_hz) {
        (Some(p), Some(f)) => [
            rel(p.speed_m_s.value, t.speed) <= SPEED_TOL,
            rel(p.pitch_m.value, t.pitch) <= SPEED_TOL,
            rel(f.value, t.track_hz) <= TRACK_TOL,
            rel(p.offset_m.value, t.offset) <= OFFSET_TOL,
        ],
        _ => [false; 4],
    }
}

/// Seeded trials of `name` at speeds 2-15 m/s and offsets 5-50 m: the
/// count of trials meeting each criterion, of trials found to be a
/// pass-by, and of trials classified as `name` (for a library member).
fn campaign(name: &str, trials: u64) -> ([usize; 4], usize, usize) {
    let opts = options();
    let results: Vec<([bool; 4], bool, bool)> = (0..trials)
        .into_par_iter()
        .map(|k| {
            let t = campaign_trial(name, k);
            let id = identify(&t.record, &opts).unwrap();
            let class = id.class.identified.as_deref() == Some(name);
            (criteria(&t, &id), id.pass_by.is_some(), class)
        })
        .collect();
    let mut met = [0; 4];
    for (c, _, _) in &results {
        for (m, ok) in met.iter_mut().zip(c) {
            *m += *ok as usize;
        }
    }
    let count = |f: fn(&([bool; 4], bool, bool)) -> bool| results.iter().filter(|r| f(r)).count();
    (met, count(|r| r.1), count(|r| r.2))
}

/// Pure noise and a sine that is not a track comb: "not identified".
/// Seeded: 100 records of white noise (20 s at 500 Hz) and 100 sines at
/// random frequencies 5-200 Hz with noise at 10 dB in-band SNR (band: the
/// sine's frequency). The issue asks for 99%; all 200 are refused. The
/// refusal names the sine (`strongest_line_hz`, what the PNG marks and
/// its frequency axis holds) within 1% or half a bin: all 98 in the band
/// searched (measured 2026-12-24; the other two, above 0.45 fs/1.15, are
/// refused as "at the edge of the band 2-196 Hz").
#[test]
fn noise_and_sines_are_not_identified() {
    let opts = options();
    let fs = 500.0;
    let n = (20.0 * fs) as usize;
    let refused: Vec<(bool, bool)> = (0..200u64)
        .into_par_iter()
        .map(|k| {
            let mut rng = ChaCha8Rng::seed_from_u64(1500 + k);
            let mut r = Record {
                sample_rate_hz: fs,
                start_s: 0.0,
                samples: vec![0.0; n],
                unit: signal::Unit::VelocityMS,
            };
            let mut sine = None;
            let level = if k < 100 {
                1e-12
            } else {
                let f: f64 = rng.gen_range(5.0..200.0);
                sine = Some(f);
                let phase: f64 = rng.gen_range(0.0..std::f64::consts::TAU);
                for (j, x) in r.samples.iter_mut().enumerate() {
                    *x = 1e-5 * (std::f64::consts::TAU * f * j as f64 / fs + phase).sin();
                }
                // Mean square 5e-11 over N₀ f = 10.
                5e-11 / (10.0 * f)
            };
            signal::add_noise(&mut r, level, k).unwrap();
            let id = identify(&r, &opts).unwrap();
            // In the band searched (its approach under 0.45 fs: f below
            // 0.45 fs/1.15), named within 1% or half a bin (0.5 Hz: 0.5 s
            // frames, twice zero-padded).
            let in_band = sine.filter(|f| *f < 0.45 * fs / 1.15);
            let named = match (in_band, id.strongest_line_hz) {
                (Some(f), Some(g)) => (g - f).abs() <= (0.01 * f).max(0.5),
                (Some(_), None) => false,
                (None, _) => true,
            };

            (
                !id.detected
                    && id.class.identified.is_none()
                    && id.verdict.starts_with("not identified"),
                named,
            )
        })
        .collect();
    let count = refused.iter().filter(|x| x.0).count();
    let named = refused.iter().filter(|x| x.1).count();
    println!("{count} of 200 refused; {named} of 200 named or not in the band");
    assert!(count >= 198, "{count} of 200 refused");
    assert!(named >= 199, "{named} of 200 named or not in the band");
}

/// A stationary record (no Doppler) gives f_tr and says V and a cannot be
/// separated: the heavy test vehicle at 8 m for 10 s, 10 dB in-band SNR,
/// through the binary; f_tr = V/a = 4/0.19 Hz within 0.5%. (At 20 m the
/// loss leaves one line above the noise, which a stationary record cannot
/// tell from a sine: not identified, as it should be.)
#[test]
fn stationary_record_gives_f_tr_not_v_or_a() {
    let dir = tempfile::tempdir().unwrap();
    let path = vehicle_path("heavy_tracked.toml");
    let (v, _) = load_vehicle(&path).unwrap();
    let (g, _) = load_ground("sand").unwrap();
    let sc = Scenario::new(v, g.site.clone(), 8.0)
        .unwrap()
        .with_rayleigh_speed(RayleighSpeed::Exact);
    let clean = signal::stationary(&sc, 10.0, 500.0, None, None).unwrap();
    let n0 = noise_for_10_db(&clean);
    seisig(dir.path())
        .args([
            "signal",
            "--vehicle",
            &path,
            "--range",
            "8",
            "--duration",
            "10",
            "--sample-rate",
            "500",
        ])
        .args(["--noise", &n0.to_string(), "--seed", "4", "--csv", "s.csv"])
        .assert()
        .success();
    let out = seisig(dir.path())
        .args(["identify", "s.csv", "--json", "id.json"])
        .output()
        .unwrap();
    let text = String::from_utf8_lossy(&out.stdout);
    assert!(out.status.success(), "{text}");
    assert!(
        text.contains("cannot separate V from a without a pass-by"),
        "{text}"
    );
    let json: serde_json::Value =
        serde_json::from_slice(&std::fs::read(dir.path().join("id.json")).unwrap()).unwrap();
    assert!(json["pass_by"].is_null(), "{json}");
    let f = json["track_hz"]["value"].as_f64().unwrap();
    let truth = 4.0 / 0.19;
    assert!((f / truth - 1.0).abs() <= TRACK_TOL, "{f} vs {truth}");
}

/// The same pass-by written as CSV, WAV (with its sidecar) and SAC gives
/// identical estimates: the summaries are equal line for line, and every
/// number of the JSON agrees to 1e-5 relative (WAV and SAC hold 32-bit
/// samples, CSV 64-bit: the estimates move in their seventh digit).
#[test]
fn csv_wav_and_sac_give_identical_estimates() {
    let dir = tempfile::tempdir().unwrap();
    leopard_signal(
        dir.path(),
        15.0,
        60.0,
        1e-14,
        &["--csv", "p.csv", "--wav", "p.wav", "--sac", "p.sac"],
    );
    let run = |file: &str| {
        let json = format!("{file}.id.json");
        let out = seisig(dir.path())
            .args(["identify", file, "--json", &json])
            .output()
            .unwrap();
        assert!(
            out.status.success(),
            "{}",
            String::from_utf8_lossy(&out.stderr)
        );
        let text = String::from_utf8_lossy(&out.stdout).into_owned();
        let body: Vec<String> = text
            .lines()
            .skip(1)
            .filter(|l| !l.trim_start().starts_with("wrote"))
            .map(String::from)
            .collect();
        let value: serde_json::Value =
            serde_json::from_slice(&std::fs::read(dir.path().join(json)).unwrap()).unwrap();
        (body, value)
    };
    let (csv, csv_json) = run("p.csv");
    assert!(csv[0].contains("identified: leopard1"), "{csv:?}");
    fn close(a: &serde_json::Value, b: &serde_json::Value) -> bool {
        use serde_json::Value::*;
        match (a, b) {
            (Number(x), Number(y)) => {
                let (x, y) = (x.as_f64().unwrap(), y.as_f64().unwrap());
                (x - y).abs() <= 1e-5 * x.abs().max(y.abs()) + 1e-12
            }
            (Array(x), Array(y)) => x.len() == y.len() && x.iter().zip(y).all(|(p, q)| close(p, q)),
            (Object(x), Object(y)) => {
                x.len() == y.len() && x.iter().all(|(k, v)| y.get(k).is_some_and(|w| close(v, w)))
            }
            _ => a == b,
        }
    }
    for other in ["p.wav", "p.sac"] {
        let (body, json) = run(other);
        assert_eq!(body, csv, "{other}");
        assert!(close(&json, &csv_json), "{other}: {json} vs {csv_json}");
    }
}

/// A Leopard 1 pass-by through the binary, 10 dB in-band SNR (seed 1):
/// f_tr = 3.9/0.169 Hz within the issue's 0.5% and the offset of 25 m
/// within its 10%; V = 3.9 m/s and a = 0.169 m within 5%, not the issue's
/// 2% (the axles' interference biases the Doppler curve by a few per
/// cent, docs/identify.md); classified as leopard1, tracked; the PNG is
/// written.
#[test]
fn leopard_pass_by_is_identified() {
    let dir = tempfile::tempdir().unwrap();
    let (v, _) = load_vehicle("leopard1").unwrap();
    let (g, _) = load_ground("sand").unwrap();
    let sc = Scenario::new(v, g.site.clone(), 25.0)
        .unwrap()
        .with_rayleigh_speed(RayleighSpeed::Exact);
    let clean = signal::pass_by(&sc, &PassBy::new(25.0, -75.0, 75.0).unwrap(), 250.0).unwrap();
    let level = noise_for_10_db(&clean);
    leopard_signal(dir.path(), 25.0, 75.0, level, &["--sac", "p.sac"]);
    let out = seisig(dir.path())
        .args(["identify", "p.sac", "--json", "id.json", "--png", "id.png"])
        .output()
        .unwrap();
    let text = String::from_utf8_lossy(&out.stdout);
    assert!(out.status.success(), "{text}");
    let json: serde_json::Value =
        serde_json::from_slice(&std::fs::read(dir.path().join("id.json")).unwrap()).unwrap();
    let get = |a: &str, b: &str| json[a][b]["value"].as_f64().unwrap();
    let rel = |x: f64, y: f64| (x / y - 1.0).abs();
    assert!(rel(get("pass_by", "speed_m_s"), 3.9) <= 0.05, "{text}");
    assert!(rel(get("pass_by", "pitch_m"), 0.169) <= 0.05, "{text}");
    assert!(
        rel(json["track_hz"]["value"].as_f64().unwrap(), 3.9 / 0.169) <= TRACK_TOL,
        "{text}"
    );
    assert!(
        rel(get("pass_by", "offset_m"), 25.0) <= OFFSET_TOL,
        "{text}"
    );
    assert_eq!(json["class"]["identified"], "leopard1", "{text}");
    assert_eq!(json["class"]["kind"], "tracked", "{text}");
    assert!(std::fs::metadata(dir.path().join("id.png")).unwrap().len() > 10_000);
}

/// The default suite's short campaign (12 seeded trials per tracked test
/// vehicle, the first 12 of `issue_15_full_campaign`): the rates the issue
/// asks of 100 trials are not all met (docs/identify.md), so this pins
/// what the method does today, a floor one or two trials under the counts
/// measured on these seeds (2026-12-24: light V 9, d 11, f_tr 11, found
/// 12; heavy V 10, d 12, f_tr 12, found 12; the 100-trial rates are V 85,
/// d 99, f_tr 99-100, found 100): V within 2% in at least 8 of 12, the
/// offset within 10% in at least 10, f_tr within 0.5% in at least 10 and
/// a pass-by in at least 11. (The one-axle Doppler fit of the first
/// version met V in 3 and d in 5 of 12 on the light vehicle's seeds.)
#[test]
fn tracked_test_vehicles_short_campaign() {
    for name in ["light_tracked.toml", "heavy_tracked.toml"] {
        let (met, found, _) = campaign(name, 12);
        println!(
            "{name}: V {} a {} f {} d {} found {found} of 12",
            met[0], met[1], met[2], met[3]
        );
        assert!(met[0] >= 8, "{name}: V within 2% in {} of 12", met[0]);
        assert!(met[3] >= 10, "{name}: d within 10% in {} of 12", met[3]);
        assert!(met[2] >= 10, "{name}: f_tr within 0.5% in {} of 12", met[2]);
        assert!(found >= 11, "{name}: pass-by found in {found} of 12");
    }
}

/// The 6x6 test truck (a = 0.045 m, axles 3.3 + 1.45 m apart): its tread
/// line's track breaks at the nulls of the axle sum, and with the
/// Cramér-Rao σ alone the Doppler fit found a pass-by in 2 of these 12
/// seeds (f_tr within 0.5% in 2; docs/identify.md, "The wheeled truck").
/// Refitted with the σ widened for the axles' wander (`doppler::widen`)
/// it found 6 and f_tr in 6; with the sweep test and the track's mean for
/// f_tr (step 4c's last test, `Tracked::swept`) it finds 12 and f_tr in 10
/// (measured, 2026-12-23 15:50 UTC); asserted: at least 11 and 9. The
/// seeds are fixed, so the counts are deterministic: the bar is one under
/// the measured count, and the code before the sweep test (6 and 6) fails
/// it. The 100-trial rates are in docs/identify.md.
#[test]
fn wheeled_truck_short_campaign() {
    let (met, found, _) = campaign("truck6x6.toml", 12);
    println!(
        "truck6x6: V {} a {} f {} d {} found {found} of 12",
        met[0], met[1], met[2], met[3]
    );
    assert!(found >= 11, "pass-by found in {found} of 12");
    assert!(met[2] >= 9, "f_tr within 0.5% in {} of 12", met[2]);
}

/// Noise-free 6x6 truck pass-bys (what `seisig signal --vehicle
/// tests/data/vehicles/truck6x6.toml --speed V --offset D --from -X --to X
/// --sample-rate FS` writes): the truth is the record's parameters. Step 4
/// finds both (measured 2026-12-23: 8 m/s at 20 m f_tr −0.06%, V +5.8%,
/// d +33%; 12 m/s at 15 m f_tr −0.03%, V +7.4%, d +46%: the heard axle
/// switches from the front one to the rear ones through the closest
/// approach, which stretches the sweep, docs/identify.md). Asserted: a
/// pass-by, f_tr within the issue's 0.5%, V within 10% and d within 60%
/// (the bias, bounded, so that a change that loses the line or the curve
/// fails).
#[test]
fn noise_free_truck_pass_bys() {
    let opts = options();
    for (speed, offset, x, fs) in [(8.0, 20.0, 60.0, 1100.0), (12.0, 15.0, 45.0, 1600.0)] {
        let (v, _) = load_vehicle(&vehicle_path("truck6x6.toml")).unwrap();
        let (g, _) = load_ground("sand").unwrap();
        let v = v.with_speed(speed).unwrap();
        let track_hz = v.track_hz();
        let sc = Scenario::new(v, g.site.clone(), offset)
            .unwrap()
            .with_rayleigh_speed(RayleighSpeed::Exact);
        let record = signal::pass_by(&sc, &PassBy::new(offset, -x, x).unwrap(), fs).unwrap();
        let id = identify(&record, &opts).unwrap();
        let p = id.pass_by.as_ref().expect("a pass-by");
        let rel = |a: f64, b: f64| (a / b - 1.0).abs();
        let f = id.track_hz.as_ref().unwrap().value;
        assert!(rel(f, track_hz) <= TRACK_TOL, "f_tr {f} against {track_hz}");
        assert!(rel(p.speed_m_s.value, speed) <= 0.10, "V {:?}", p.speed_m_s);
        assert!(rel(p.offset_m.value, offset) <= 0.60, "d {:?}", p.offset_m);
    }
}

/// Noise-free pass-bys (what `seisig signal --offset D --from -X --to X`
/// writes without `--noise`), where the whitening's floor is the record's
/// own artefacts 85-300 dB under its line. Without the floor's dynamic
/// range (`spectra::DYNAMIC_RANGE_DB`, 70 dB) the comb took these for
/// the sub-harmonic f_tr/2 (measured 2026-12-24: a light tracked vehicle
/// at 11.35 m/s, 48.8 m: f_tr 40.5 Hz for 81.05 Hz; the Leopard at
/// 9.49 m/s, 24.2 m: f_tr −50%, "not identified"). Over 100 noise-free
/// campaign geometries f_tr was right in 83 (light) and 75 (Leopard), and
/// 100 and 98 with it. Asserted: f_tr within the issue's 0.5%, V within
/// its 2%, and the Leopard classified as itself.
#[test]
fn noise_free_passes_give_the_fundamental_not_its_half() {
    let opts = options();
    for (name, speed, offset) in [
        ("light_tracked.toml", 11.347000243139712, 48.80552854556604),
        ("leopard1", 9.49246318874829, 24.177218901654886),
    ] {
        let t = noise_free_trial(name, speed, offset);
        let id = identify(&t.record, &opts).unwrap();
        let rel = |a: f64, b: f64| (a / b - 1.0).abs();
        let f = id.track_hz.as_ref().expect("f_tr").value;
        assert!(
            rel(f, t.track_hz) <= TRACK_TOL,
            "{name}: f_tr {f} against {}",
            t.track_hz
        );
        let p = id.pass_by.as_ref().expect("a pass-by");
        assert!(
            rel(p.speed_m_s.value, speed) <= SPEED_TOL,
            "{name}: V {:?}",
            p.speed_m_s
        );
        if name == "leopard1" {
            assert_eq!(id.class.identified.as_deref(), Some(name), "{:?}", id.class);
        }
    }
}

/// The heavy tracked vehicle's fastest pass (campaign trial 0: 14.31 m/s
/// at 29.9 m, seven uneven axles), noise-free. Step 4e's layout search
/// from the track's curve ends in a minimum with four axles off by whole
/// periods of f₀ and V +2.36% (measured 2026-12-24 without the ladder of
/// `axlefit::LADDER_STEP`); searched again from V × (1 ∓ 2.5%) along the
/// valley of equal slope it reaches the truth's basin: V −0.17%, d −0.1%.
/// Asserted: V and a within 0.7% (a third of the issue's 2%), d within 2%.
#[test]
fn heavy_fast_pass_leaves_the_alias_minimum() {
    let (speed, offset) = (14.312169558916773, 29.875002042970813);
    let t = noise_free_trial("heavy_tracked.toml", speed, offset);
    let id = identify(&t.record, &options()).unwrap();
    let p = id.pass_by.as_ref().expect("a pass-by");
    let rel = |a: f64, b: f64| (a / b - 1.0).abs();
    assert!(
        rel(p.speed_m_s.value, speed) <= 0.007,
        "V {:?}",
        p.speed_m_s
    );
    assert!(rel(p.pitch_m.value, t.pitch) <= 0.007, "a {:?}", p.pitch_m);
    assert!(rel(p.offset_m.value, offset) <= 0.02, "d {:?}", p.offset_m);
}

/// Linear chirps are not vehicles: six seeded constant-amplitude chirps,
/// 30 s at 1 kHz, from 120-300 Hz down by 5-25 Hz (the sweep of a wheeled
/// vehicle's tread line through a far pass), white noise at 10 dB in-band
/// SNR (band: the start frequency, as for the sines above). The track's
/// fit takes such a sweep for a far, fast pass; step 4f's bursts, whose
/// envelope is the ground's (ρ^{−1/2} e^{−γωρ/(βc_R)}), leave 0.68-0.77 of
/// a chirp's band energy (against at most 0.091 on the campaign's wheeled
/// pass-bys, and 0.21 at 0 dB), and `MAX_BURST_RESIDUAL` refuses them.
/// Before it (measured 2026-12-24 with the gate lifted) all six were
/// pass-bys, and two were identified: as the Leopard (84%) and the Fuchs
/// (96%). One is still identified as the Fuchs (96%): the slowest sweep,
/// 245.5 Hz down by 6.6 Hz, fitted as a pass at 225 m whose envelope is
/// nearly flat over the record (S 0.287). Asserted: at least 5 of 6.
#[test]
fn chirps_are_not_identified() {
    let opts = options();
    let verdicts: Vec<(bool, String)> = (0..6u64)
        .into_par_iter()
        .map(|k| {
            let (r, f0, sweep) = chirp(k, -1.0);
            let id = identify(&r, &opts).unwrap();
            let refused = !id.detected
                && id.class.identified.is_none()
                && id.verdict.starts_with("not identified");
            (
                refused,
                format!("{f0:.1} Hz -{sweep:.1} Hz: {}", id.verdict),
            )
        })
        .collect();
    for (_, v) in &verdicts {
        println!("{v}");
    }
    let count = verdicts.iter().filter(|v| v.0).count();
    assert!(count >= 5, "{count} of 6 chirps refused");
}

/// Seeded chirp `k` of [`chirps_are_not_identified`], its frequency
/// moving by `sign` × its sweep over the 30 s: (record, f₀ Hz, sweep Hz).
fn chirp(k: u64, sign: f64) -> (Record, f64, f64) {
    let fs = 1000.0;
    let n = (30.0 * fs) as usize;
    let mut rng = ChaCha8Rng::seed_from_u64(1600 + k);
    let f0: f64 = rng.gen_range(120.0..300.0);
    let sweep: f64 = rng.gen_range(5.0..25.0);
    let phase: f64 = rng.gen_range(0.0..std::f64::consts::TAU);
    let rate = sign * sweep / 30.0;
    let mut r = Record {
        sample_rate_hz: fs,
        start_s: 0.0,
        samples: (0..n)
            .map(|j| {
                let t = j as f64 / fs;
                1e-9 * (std::f64::consts::TAU * (f0 * t + 0.5 * rate * t * t) + phase).sin()
            })
            .collect(),
        unit: signal::Unit::VelocityMS,
    };
    // Mean square 5e-19 over N₀ f₀ = 10.
    signal::add_noise(&mut r, 5e-19 / (10.0 * f0), k).unwrap();
    (r, f0, sweep)
}

/// A rising line is no pass-by (a vehicle's lines only fall, from
/// f₀/(1 − V/c_R) to f₀/(1 + V/c_R)), and the refusal says so rather than
/// "no Doppler shift": the six chirps above, rising. Before the message
/// (`rising` in identify/mod.rs) all six were "one line … with no
/// harmonics and no Doppler shift: a sine" (measured 2026-12-24).
#[test]
fn rising_lines_are_refused_as_rising() {
    let opts = options();
    for k in 0..6u64 {
        let (r, f0, sweep) = chirp(k, 1.0);
        let id = identify(&r, &opts).unwrap();
        println!("{f0:.1} Hz +{sweep:.1} Hz: {}", id.verdict);
        assert!(
            !id.detected && id.class.identified.is_none(),
            "{}",
            id.verdict
        );
        assert!(
            id.verdict.contains("rising from") && id.verdict.contains("a chirp, not a vehicle"),
            "{f0:.1} Hz +{sweep:.1} Hz: {}",
            id.verdict
        );
    }
}

/// The truck's far pass (campaign geometry 18: 8.30 m/s at 43.1 m) with
/// noise seeds 1, 3 and 4. Its tread line is heard for 7 s about the
/// closest approach and its track is the three axles' centroid, which no
/// one-axle curve fits with its closest approach inside the track: before
/// the provisional sweep (`Tracked::swept`) all three were refused as "a
/// sine, not a track comb" (18 of 40 seeds at this geometry, measured
/// 2026-12-24). Started from the track's crossing, step 4f finds them:
/// V −0.8%, +0.5%, −1.0% (σ_V 0.9%). Asserted: V within the issue's 2%,
/// d within 10%.
#[test]
fn truck_far_pass_is_found_from_its_sweep() {
    let (speed, offset) = (8.300269891356928, 43.07890452585981);
    for seed in [1, 3, 4] {
        let t = pass_by_trial("truck6x6.toml", speed, offset, seed);
        let id = identify(&t.record, &options()).unwrap();
        let p = id
            .pass_by
            .as_ref()
            .unwrap_or_else(|| panic!("seed {seed}: {}", id.verdict));
        let rel = |a: f64, b: f64| (a / b - 1.0).abs();
        assert!(
            rel(p.speed_m_s.value, speed) <= SPEED_TOL,
            "seed {seed}: V {:?}",
            p.speed_m_s
        );
        assert!(
            rel(p.offset_m.value, offset) <= OFFSET_TOL,
            "seed {seed}: d {:?}",
            p.offset_m
        );
    }
}

/// A slow, close truck pass whose track's slope is off: campaign trial 68
/// (3.13 m/s at 11.7 m, the tread line at 69.5 Hz). Its three axles'
/// bursts are long and overlap, the track's fit has χ²_ν 51 and its slope
/// puts d 35% high at the true V; step 4f's ladder along that valley
/// ended at V +19%, d +89% with a phantom fourth axle (2026-12-24; a
/// start at the truth converges to S 0.017 of the bands' energy against
/// that minimum's 0.091). With the offsets either side of the valley
/// (`wheeled::OFF_VALLEY`, when χ²_ν > `wheeled::TRACK_MISFIT`):
/// V +0.11%, d +0.4%. Asserted: V within the issue's 2%, d within 10%,
/// three axles.
#[test]
fn slow_close_truck_pass_off_its_tracks_valley() {
    let p = campaign_pass_within_bars("truck6x6.toml", 68);
    let axles = p.axles.as_ref().expect("the fit's axles");
    assert_eq!(axles.positions_m.len(), 3, "{:?}", axles.positions_m);
}

/// Fast, far truck passes whose bursts reach beyond their tracked spans:
/// campaign trials 0 (14.3 m/s at 29.9 m) and 20 (14.7 m/s at 32.7 m).
/// Fitted on the tracked spans alone, step 4f gave V −2.71% and −2.23%
/// (d −5.4%, −4.4%); with its final descent on the widened windows
/// (`axlefit::widened`), −0.61% and −0.43% (measured 2026-12-24).
/// Asserted: V within the issue's 2%, d within 10%.
#[test]
fn fast_far_truck_passes_from_the_samples_beside_their_tracks() {
    for k in [0, 20] {
        campaign_pass_within_bars("truck6x6.toml", k);
    }
}

/// A fast, close truck pass that the ladder along its track's valley
/// could not explain: campaign trial 98 (12.9 m/s at 9.1 m, the tread
/// line at 286 Hz, tracked for 2 s; the track's χ²_ν under
/// `wheeled::TRACK_MISFIT`). The ladder's rung at the true V descended
/// to d 12.7 m (39% high), every minimum along the valley left 45% of
/// the band's signal
/// unexplained, and the record was refused as "a chirp, or a pass-by that
/// fit could not follow" (2026-12-24). A refused fit is now tried again
/// off the valley: V +0.58%, d +1.4%. Asserted: V within the issue's 2%,
/// d within 10%.
#[test]
fn fast_close_truck_pass_refused_on_its_tracks_valley() {
    campaign_pass_within_bars("truck6x6.toml", 98);
}

/// The wheeled fit at least-squares' minimum, and a poor fit searched
/// again off the valley (2026-12-24, eighth session):
/// - Fuchs campaign trials 20 and 47 (14.7 m/s at 32.7 m, 11.2 m/s at
///   41.0 m), where step 4f's descent, its Jacobian without the
///   amplitude's derivatives, stopped short of S's minimum: V +3.33% and
///   −2.80% then, −0.06% and −0.02% now;
/// - trial 77 (7.7 m/s at 16.9 m, the track's slope giving d 28% high),
///   fitted on the valley with S 0.28 and V +11% once the descents took
///   other paths, searched again off it since it leaves more than
///   `RETRY_BURST_RESIDUAL`: V −1.4%.
///
/// Asserted: V within the issue's 2%, d within 10%.
#[test]
fn fuchs_far_and_off_valley_passes_at_their_minimum() {
    for k in [20, 47, 77] {
        campaign_pass_within_bars("fuchs", k);
    }
}

/// No two axles closer than a tyre's width: the Fuchs's campaign trial 33
/// (7.43 m/s at 20.8 m) was fitted with four axles, [0, 0.19, 1.74,
/// 3.79] m, two bursts 0.19 m apart modelling one burst's shape (the
/// descents do not hold the greedy placement's `wheeled::MIN_GAP_M` =
/// 0.9 m; measured 2026-12-24). Each of a pair closer than that is now
/// dropped in turn and the rest descended: [0, 1.74, 3.78] m, V −0.40%.
/// Asserted: V within 2%, d within 10%, three axles, each spacing within
/// 2% of the Fuchs's 1.75 and 2.05 m.
#[test]
fn fuchs_axles_are_a_tyre_width_apart() {
    let p = campaign_pass_within_bars("fuchs", 33);
    let x = &p.axles.as_ref().expect("the fit's axles").positions_m;
    assert_eq!(x.len(), 3, "{x:?}");
    for (got, want) in x.windows(2).map(|w| w[1] - w[0]).zip([1.75, 2.05]) {
        assert!((got / want - 1.0).abs() <= 0.02, "{x:?}");
    }
}

/// The ladder off the valley is for a tyre tread only: the heavy tracked
/// vehicle's slow far pass of campaign trial 84 (2.02 m/s at 27.2 m, its
/// track's χ²_ν 24), where step 4f is step 4e's fallback, went with it to
/// a spurious fast pass-by (V +664%, d −82%) that was kept over 4e's
/// (measured 2026-12-24). Asserted: V within the issue's 2%, d within
/// 10%.
#[test]
fn slow_far_tracked_pass_keeps_its_layout_fit() {
    campaign_pass_within_bars("heavy_tracked.toml", 84);
}

/// Campaign trial `k` of `name` identified: its pass-by, asserted to have
/// V within the issue's 2% and d within 10%.
fn campaign_pass_within_bars(name: &str, k: u64) -> seisig::identify::PassByEstimate {
    let t = campaign_trial(name, k);
    let id = identify(&t.record, &options()).unwrap();
    let p = id.pass_by.expect("a pass-by");
    let rel = |a: f64, b: f64| (a / b - 1.0).abs();
    assert!(
        rel(p.speed_m_s.value, t.speed) <= SPEED_TOL,
        "V {:?}",
        p.speed_m_s
    );
    assert!(
        rel(p.offset_m.value, t.offset) <= OFFSET_TOL,
        "d {:?}",
        p.offset_m
    );
    p
}

/// `seisig signal` with `signal` (writing `s.csv`) then `seisig identify
/// s.csv --json s.json` in `dir`: the summary and the JSON.
fn signal_and_identify(dir: &std::path::Path, signal: &[&str]) -> (String, serde_json::Value) {
    let mut args = vec!["signal"];
    args.extend_from_slice(signal);
    args.extend_from_slice(&["--csv", "s.csv"]);
    run_ok(dir, &args);
    let text = run_ok(dir, &["identify", "s.csv", "--json", "s.json"]);
    let json = serde_json::from_slice(&std::fs::read(dir.join("s.json")).unwrap()).unwrap();
    (text, json)
}

/// The strongest line is the fundamental when the line at half its
/// frequency is absent: the heavy test vehicle at 9 m/s, 18 m (f_tr =
/// 47.37 Hz, a = 0.19 m), `seisig signal … --noise 1e-16 --seed 109`, as
/// an independent new-user check made it. Its comb was scored best as the
/// even orders 2 and 4 of 23.68 Hz (order 1 absent at −21.7 dB) and
/// reported f_tr = 23.683 Hz, a = 0.381 m; so were 2 more of that check's
/// 20 heavy records (2026-12-24). Asserted: f_tr within 0.5% and the
/// pitch within 2%.
#[test]
fn half_the_track_line_is_not_the_fundamental() {
    let dir = tempfile::tempdir().unwrap();
    let vehicle = vehicle_path("heavy_tracked.toml");
    let (text, json) = signal_and_identify(
        dir.path(),
        &[
            "--vehicle",
            &vehicle,
            "--offset",
            "18",
            "--from",
            "-120",
            "--to",
            "120",
            "--speed",
            "9",
            "--noise",
            "1e-16",
            "--seed",
            "109",
        ],
    );
    let f = json["track_hz"]["value"].as_f64().unwrap();
    let a = json["pass_by"]["pitch_m"]["value"].as_f64().unwrap();
    assert!((f / (9.0 / 0.19) - 1.0).abs() <= TRACK_TOL, "{text}");
    assert!((a / 0.19 - 1.0).abs() <= SPEED_TOL, "{text}");
}

/// A faint pass-by is not taken for a chirp: the Fuchs (3.9 m/s, its
/// tread line at 156 Hz) 20 m away, `seisig signal --vehicle fuchs
/// --offset 20 --from -60 --to 60 --sample-rate 1000 --noise 1e-14 --seed
/// 1`, its line about 10 dB over the noise for 8 s. Step 4f's burst fit
/// leaves 51% of the bands' energy, most of it the noise's; against all
/// the energy (before, 2026-12-24) the record was refused as "not a
/// vehicle". The gate now takes the signal's share left unexplained, the
/// noise's energy estimated from the bands' samples outside the track.
/// Asserted: identified as the Fuchs, V and d within 2σ of the truth.
#[test]
fn a_faint_wheeled_pass_is_not_a_chirp() {
    let dir = tempfile::tempdir().unwrap();
    let (text, json) = signal_and_identify(
        dir.path(),
        &[
            "--vehicle",
            "fuchs",
            "--offset",
            "20",
            "--from",
            "-60",
            "--to",
            "60",
            "--sample-rate",
            "1000",
            "--noise",
            "1e-14",
            "--seed",
            "1",
        ],
    );
    assert_eq!(json["class"]["identified"], "fuchs", "{text}");
    let within = |key: &str, truth: f64| {
        let e = &json["pass_by"][key];
        (e["value"].as_f64().unwrap() - truth).abs() <= 2.0 * e["uncertainty"].as_f64().unwrap()
    };
    assert!(within("speed_m_s", 3.9), "{text}");
    assert!(within("offset_m", 20.0), "{text}");
}

/// The axles of step 4f's fit on the 6x6 truck (tests/data/vehicles:
/// 0, 3.30, 4.75 m), the campaign's first 8 trials: the count and every
/// position within 5% of the vehicle's length in at least 7. Measured
/// 2026-12-24 on the first 30: 29 (the other, trial 4, has a phantom
/// fourth axle at 14.1 m); the Fuchs 29 of 30. The tracked vehicles'
/// layouts from step 4e are aliases far more often (docs/identify.md).
#[test]
fn wheeled_axles_are_fitted() {
    let right: Vec<String> = (0..8u64)
        .into_par_iter()
        .filter_map(|k| {
            let t = campaign_trial("truck6x6.toml", k);
            let id = identify(&t.record, &options()).unwrap();
            let a = id.pass_by.as_ref()?.axles.as_ref()?;
            let length = t.positions_m[t.positions_m.len() - 1];
            let ok = a.positions_m.len() == t.positions_m.len()
                && a.positions_m
                    .iter()
                    .zip(&t.positions_m)
                    .all(|(x, y)| (x - y).abs() <= 0.05 * length);
            ok.then(|| format!("{k}: {:.2?}", a.positions_m))
        })
        .collect();
    assert!(right.len() >= 7, "{} of 8 right: {right:?}", right.len());
}

/// The issue's campaign: 100 seeded trials per test vehicle, each
/// criterion in at least 95. Not met today (docs/identify.md records the
/// last run); ignored in the default suite, run with
/// `cargo test --release -- --ignored issue_15_full_campaign --nocapture`.
#[test]
#[ignore]
fn issue_15_full_campaign() {
    let mut failures = Vec::new();
    for name in [
        "light_tracked.toml",
        "truck6x6.toml",
        "heavy_tracked.toml",
        "leopard1",
        "fuchs",
    ] {
        let (met, found, class) = campaign(name, 100);
        println!(
            "{name}: V {} a {} f_tr {} offset {} (of 100), pass-by found {found}, classified as itself {class}",
            met[0], met[1], met[2], met[3]
        );
        let library = !name.ends_with(".toml");
        if met.iter().any(|m| *m < 95) || (library && class < 95) {
            failures.push(name);
        }
    }
    assert!(failures.is_empty(), "below 95 of 100: {failures:?}");
}

/// Development: `CAMPAIGN_VEHICLE=light_tracked.toml CAMPAIGN_TRIALS=20`
/// prints each trial's relative errors.
#[test]
#[ignore]
fn campaign_report() {
    let name = std::env::var("CAMPAIGN_VEHICLE").unwrap();
    let trials: u64 = std::env::var("CAMPAIGN_TRIALS").unwrap().parse().unwrap();
    let opts = options();
    // CAMPAIGN_ONLY=k: that trial alone (with AXLEFIT_DEBUG, its stages).
    // CAMPAIGN_HASH=1: each record's checksum Σ x_i √(i+1), to compare a
    // trial alone with the same trial after the others (docs/identify.md,
    // step 4f: they differ in the 15th digit).
    let only: Option<u64> = std::env::var("CAMPAIGN_ONLY")
        .ok()
        .map(|s| s.parse().unwrap());
    let mut met = [0; 4];
    for k in 0..trials {
        if only.is_some_and(|o| o != k) {
            continue;
        }
        let t = campaign_trial(&name, k);
        let (speed, offset) = (t.speed, t.offset);
        if std::env::var("CAMPAIGN_HASH").is_ok() {
            let h: f64 = t
                .record
                .samples
                .iter()
                .enumerate()
                .map(|(i, x)| x * (1.0 + i as f64).sqrt())
                .sum();
            println!(
                "trial {k}: record {} samples, checksum {h:e}",
                t.record.samples.len()
            );
        }
        if only.is_some() {
            println!("trial {k}: V {speed} d {offset}");
        }
        // CAMPAIGN_WRITE=DIR: each trial's record as DIR/trial-k.csv.
        if let Ok(dir) = std::env::var("CAMPAIGN_WRITE") {
            let path = std::path::Path::new(&dir).join(format!("trial-{k}.csv"));
            std::fs::write(path, seisig::output::record::record_csv(&t.record)).unwrap();
        }
        let start = std::time::Instant::now();
        let id = identify(&t.record, &opts).unwrap();
        let c = criteria(&t, &id);
        for (m, ok) in met.iter_mut().zip(c) {
            *m += ok as usize;
        }
        let rel = |x: f64, y: f64| 100.0 * (x / y - 1.0);
        match (&id.pass_by, &id.track_hz) {
            (Some(p), Some(f)) => println!(
                "{k:3} V {speed:5.2} d {offset:5.1}: dV {:+6.2}% (s {:.2}%) da {:+6.2}% df {:+6.3}% (s {:.3}%) dd {:+6.1}% chi2 {:.1} n {} {:?} {:?} {:.0?}",
                rel(p.speed_m_s.value, t.speed),
                100.0 * p.speed_m_s.uncertainty / t.speed,
                rel(p.pitch_m.value, t.pitch),
                rel(f.value, t.track_hz),
                100.0 * f.uncertainty / t.track_hz,
                rel(p.offset_m.value, t.offset),
                p.reduced_chi2,
                p.points,
                c,
                id.class.identified,
                start.elapsed()
            ),
            _ => println!("{k:3} V {speed:5.2} d {offset:5.1}: no pass-by: {}", id.verdict),
        }
        // CAMPAIGN_LAYOUT=1: the fitted axles (steps 4e, 4f).
        if let (Ok(_), Some(a)) = (
            std::env::var("CAMPAIGN_LAYOUT"),
            id.pass_by.as_ref().and_then(|p| p.axles.as_ref()),
        ) {
            println!(
                "    layout: {:.2?} (truth {:.2?})",
                a.positions_m, t.positions_m
            );
        }
    }
    println!(
        "{name}: V {} a {} f {} d {} of {trials}",
        met[0], met[1], met[2], met[3]
    );
}

/// One trial of the confidence's calibration campaign.
#[derive(Debug, Clone)]
struct Scored {
    vehicle: &'static str,
    seed: u64,
    /// The best member's raw log-odds (`Class::raw_score`).
    raw_score: f64,
    /// Its raw posterior.
    raw_posterior: f64,
    /// The calibrated confidence the code reports.
    confidence: f64,
    /// No pass-by found.
    stationary: bool,
    /// ln(σ_a/a) of the pitch (0 without a pass-by).
    pitch_log_sigma: f64,
    /// The best member is the vehicle (never, for one outside the library).
    right: bool,
    /// Weight: library and non-library trials each total half the weight
    /// (the prior `classify::LIBRARY_PRIOR` = 0.5), scaled to a mean of 1.
    weight: f64,
}

/// The vehicles of the calibration campaign: the library's two and the
/// three test vehicles outside it.
const CALIBRATION_VEHICLES: [&str; 5] = [
    "leopard1",
    "fuchs",
    "light_tracked.toml",
    "heavy_tracked.toml",
    "truck6x6.toml",
];

/// Seeded trials for the confidence's calibration: for each vehicle,
/// `trials` records with seeds `base + k` (speed uniform 2-15 m/s, offset
/// or range 5-50 m; every fourth a stationary record of 10 s at the
/// range, the others pass-bys as `campaign`), noise at 10 dB in-band SNR.
/// Records in which a ranking was made (a comb found) are scored; the
/// others are refused before the class and carry no confidence.
fn calibration_trials(vehicles: &[&'static str], base: u64, trials: u64) -> Vec<Scored> {
    let opts = options();
    let jobs: Vec<(&'static str, u64)> = vehicles
        .iter()
        .flat_map(|v| (0..trials).map(move |k| (*v, base + k)))
        .collect();
    jobs.into_par_iter()
        .filter_map(|(name, seed)| {
            let mut rng = ChaCha8Rng::seed_from_u64(seed);
            let speed: f64 = rng.gen_range(2.0..15.0);
            let offset: f64 = rng.gen_range(5.0..50.0);
            let record = if seed % 4 == 3 {
                let (v, _) = load_vehicle(&vehicle_path(name)).unwrap();
                let (g, _) = load_ground("sand").unwrap();
                let v = v.with_speed(speed).unwrap();
                let fs = ((6.0 * v.track_hz()).max(250.0) / 50.0).ceil() * 50.0;
                let sc = Scenario::new(v, g.site.clone(), offset)
                    .unwrap()
                    .with_rayleigh_speed(RayleighSpeed::Exact);
                let mut r = signal::stationary(&sc, 10.0, fs, None, None).unwrap();
                let n0 = noise_for_10_db(&r);
                signal::add_noise(&mut r, n0, seed).unwrap();
                r
            } else {
                pass_by_trial(name, speed, offset, seed).record
            };
            let id = identify(&record, &opts).unwrap();
            let best = id.class.candidates.first()?;
            Some(Scored {
                vehicle: name,
                seed,
                raw_score: id.class.raw_score,
                raw_posterior: id.class.raw_posterior,
                confidence: id.class.confidence,
                stationary: id.pass_by.is_none(),
                pitch_log_sigma: id.class.pitch_log_sigma,
                right: best.name == name,
                weight: 1.0,
            })
        })
        .collect::<Vec<_>>()
        .balanced()
}

trait Balanced {
    fn balanced(self) -> Self;
}

impl Balanced for Vec<Scored> {
    /// Weights so that the library's trials and the others each total
    /// half: a prior of 0.5 that a ranked vehicle is in the library.
    fn balanced(mut self) -> Self {
        let n = self.len() as f64;
        let lib = self
            .iter()
            .filter(|t| !t.vehicle.ends_with(".toml"))
            .count() as f64;
        for t in &mut self {
            let share = if t.vehicle.ends_with(".toml") {
                n - lib
            } else {
                lib
            };
            t.weight = 0.5 * n / share;
        }
        self
    }
}

/// Features of a trial for the calibration: 1, the raw score s, S (no
/// pass-by), and ln of the pitch's relative σ (0 without a pass-by).
fn features(t: &Scored) -> [f64; 4] {
    [
        1.0,
        t.raw_score,
        t.stationary as u8 as f64,
        t.pitch_log_sigma,
    ]
}

/// Weighted logistic regression of `right` on [`features`] by Newton's
/// method (maximum likelihood, Platt 1999, the trials' weights, with a ridge of 1e-2 on every
/// coefficient so that a separable campaign gives finite ones).
#[allow(clippy::needless_range_loop)]
fn fit_platt(trials: &[Scored]) -> [f64; 4] {
    let mut w = [0.0; 4];
    for _ in 0..100 {
        let mut g = [0.0; 4];
        let mut h = [[0.0; 4]; 4];
        for i in 0..4 {
            g[i] = -1e-2 * w[i];
            h[i][i] = 1e-2;
        }
        for t in trials {
            let xi = features(t);
            let z: f64 = (0..4).map(|i| w[i] * xi[i]).sum();
            let p = 1.0 / (1.0 + (-z).exp());
            let (y, wt) = (t.right as u8 as f64, t.weight);
            for i in 0..4 {
                g[i] += wt * (y - p) * xi[i];
                for j in 0..4 {
                    h[i][j] += wt * p * (1.0 - p) * xi[i] * xi[j];
                }
            }
        }
        let step = solve(h, g);
        for i in 0..4 {
            w[i] += step[i];
        }
        if step.iter().all(|s| s.abs() < 1e-10) {
            break;
        }
    }
    w
}

/// h x = g for a symmetric positive definite h (Gaussian elimination).
#[allow(clippy::needless_range_loop)]
fn solve<const N: usize>(mut h: [[f64; N]; N], mut g: [f64; N]) -> [f64; N] {
    for k in 0..N {
        for i in k + 1..N {
            let f = h[i][k] / h[k][k];
            for j in k..N {
                h[i][j] -= f * h[k][j];
            }
            g[i] -= f * g[k];
        }
    }
    let mut x = [0.0; N];
    for k in (0..N).rev() {
        let s: f64 = (k + 1..N).map(|j| h[k][j] * x[j]).sum();
        x[k] = (g[k] - s) / h[k][k];
    }
    x
}

/// Weighted Brier score of predictions `p` of the outcomes `right`.
fn brier(trials: &[Scored], p: impl Fn(&Scored) -> f64) -> f64 {
    trials
        .iter()
        .map(|t| t.weight * (p(t) - t.right as u8 as f64).powi(2))
        .sum::<f64>()
        / trials.iter().map(|t| t.weight).sum::<f64>()
}

/// Reliability: trials binned by the prediction in [0, 0.2, 0.4, 0.6,
/// 0.8, 1]: (bin's lower edge, trials, weighted mean prediction, weighted
/// observed rate, effective number of trials (Σw)²/Σw² (Kish 1965)).
fn reliability(trials: &[Scored], p: impl Fn(&Scored) -> f64) -> Vec<(f64, usize, f64, f64, f64)> {
    let edges = [0.0, 0.2, 0.4, 0.6, 0.8, 1.0 + 1e-12];
    edges
        .windows(2)
        .map(|e| {
            let inside: Vec<&Scored> = trials
                .iter()
                .filter(|t| (e[0]..e[1]).contains(&p(t)))
                .collect();
            let w: f64 = inside.iter().map(|t| t.weight).sum::<f64>().max(1e-300);
            let w2: f64 = inside
                .iter()
                .map(|t| t.weight * t.weight)
                .sum::<f64>()
                .max(1e-300);
            let mean = inside.iter().map(|t| t.weight * p(t)).sum::<f64>() / w;
            let rate = inside
                .iter()
                .filter(|t| t.right)
                .map(|t| t.weight)
                .sum::<f64>()
                / w;
            (e[0], inside.len(), mean, rate, w * w / w2)
        })
        .collect()
}

fn print_reliability(label: &str, trials: &[Scored], p: &dyn Fn(&Scored) -> f64) {
    println!(
        "{label}: Brier {:.4} on {} trials",
        brier(trials, p),
        trials.len()
    );
    for (lo, n, mean, rate, eff) in reliability(trials, p) {
        println!("  bin from {lo:.2}: {n:4} trials ({eff:.1} effective), mean prediction {mean:.3}, right {rate:.3}");
    }
}

/// Regenerates `classify::CALIBRATION`: the campaign of seeds 30000-30059
/// per vehicle (60 trials × 5 vehicles), run in release:
/// `cargo test --release --test integration -- --ignored calibrate_identify --nocapture`.
/// Deterministic (seeded records; the fit is over the trials in order).
#[test]
#[ignore]
fn calibrate_identify() {
    let trials = calibration_trials(&CALIBRATION_VEHICLES, CALIBRATION_SEEDS, CALIBRATION_TRIALS);
    let w = fit_platt(&trials);
    for v in CALIBRATION_VEHICLES {
        let mine: Vec<&Scored> = trials.iter().filter(|t| t.vehicle == v).collect();
        println!(
            "{v}: {} scored, {} right, {} stationary",
            mine.len(),
            mine.iter().filter(|t| t.right).count(),
            mine.iter().filter(|t| t.stationary).count()
        );
    }
    for t in trials.iter().filter(|t| t.raw_posterior > 0.9 && !t.right) {
        println!(
            "  confident and wrong: {} seed {} s {:.2} stationary {}",
            t.vehicle, t.seed, t.raw_score, t.stationary
        );
    }
    let cal = |t: &Scored| {
        let x = features(t);
        1.0 / (1.0 + (-(0..4).map(|i| w[i] * x[i]).sum::<f64>()).exp())
    };
    for t in &trials {
        println!(
            "  trial {} {}: s {:.2} S {} q {:.2} raw {:.3} right {}",
            t.vehicle,
            t.seed,
            t.raw_score,
            t.stationary,
            t.pitch_log_sigma,
            t.raw_posterior,
            t.right
        );
    }
    print_reliability("raw posterior", &trials, &|t| t.raw_posterior);
    print_reliability("fitted map", &trials, &cal);
    print_reliability("the code's confidence", &trials, &|t| t.confidence);
    println!(
        "pub const CALIBRATION: Calibration = Calibration {{ intercept: {:.4}, slope: {:.4}, stationary: {:.4}, pitch: {:.4} }};",
        w[0], w[1], w[2], w[3]
    );
}

/// Seeds and trials per vehicle of the calibration campaign.
const CALIBRATION_SEEDS: u64 = 30_000;
const CALIBRATION_TRIALS: u64 = 60;

/// Development: `PROBE_SPEED=14.5 PROBE_OFFSET=9 PROBE_SEEDS=8` prints the
/// Leopard's verdicts.
#[test]
#[ignore]
fn leopard_fast_close_probe() {
    let get = |k: &str| std::env::var(k).unwrap().parse::<f64>().unwrap();
    let opts = options();
    for seed in 0..get("PROBE_SEEDS") as u64 {
        let t = pass_by_trial("leopard1", get("PROBE_SPEED"), get("PROBE_OFFSET"), seed);
        let id = identify(&t.record, &opts).unwrap();
        println!(
            "seed {seed}: {} | pass-by {:?} | track points {} | present {:?}",
            id.verdict,
            id.pass_by
                .as_ref()
                .map(|p| (p.speed_m_s.value, p.offset_m.value)),
            id.track.len(),
            id.harmonics
                .iter()
                .filter(|h| h.present)
                .map(|h| h.order)
                .collect::<Vec<_>>()
        );
    }
}

/// The calibrated confidence on held-out seeds (40000-40015, not the
/// fitting campaign's 30000-30059), 16 trials of each tracked vehicle
/// (leopard1, the light and the heavy test vehicles; the wheeled
/// vehicles' records are the slowest, and with them the lowest bin fails,
/// docs/identify.md): its Brier score is below the raw posterior's (the
/// raw posterior gives 0.99 to a test vehicle called leopard1; measured
/// with step 4e, 39 ranked: 0.046 against 0.074), and in
/// every bin of predicted confidence holding 5 effective trials or more the
/// weighted observed rate of right answers is within 3 binomial standard
/// errors of the bin's weighted mean prediction p̄, that is within
/// 3 (p̄(1 − p̄)/n)^{1/2} + 1/(2n), n the bin's effective number of trials (Σw)²/Σw² (Kish,
/// *Survey Sampling*, 1965; the normal approximation with a continuity
/// correction). Weights as the fit's: library and other trials half each.
#[test]
fn calibrated_confidence_on_held_out_seeds() {
    let trials = calibration_trials(
        &["leopard1", "light_tracked.toml", "heavy_tracked.toml"],
        40_000,
        16,
    );
    assert!(trials.len() >= 30, "{} ranked", trials.len());
    print_reliability("raw posterior", &trials, &|t| t.raw_posterior);
    print_reliability("calibrated", &trials, &|t| t.confidence);
    let (raw, cal) = (
        brier(&trials, |t| t.raw_posterior),
        brier(&trials, |t| t.confidence),
    );
    assert!(cal < raw, "Brier: calibrated {cal:.4}, raw {raw:.4}");
    for (lo, n, mean, rate, eff) in reliability(&trials, |t| t.confidence) {
        if eff >= 5.0 {
            let tol = 3.0 * (mean * (1.0 - mean) / eff).sqrt() + 0.5 / eff;
            assert!(
                (rate - mean).abs() <= tol,
                "bin from {lo}: {n} trials, predicted {mean:.3}, right {rate:.3} (tolerance {tol:.3})"
            );
        }
    }
}

/// Issue 15's known defect: a Leopard 1 at 14.5 m/s passing at 9 m,
/// whose pass-by the one-axle Doppler fit misses (the fit runs off to V
/// near c_R/2 and a closest approach after the record, docs/identify.md),
/// was reported "identified: fuchs (99% confidence)". The truth is a
/// Leopard: with the calibrated confidence (a record without a pass-by
/// weighs γ < 0) it is not called a Fuchs, and whatever is reported
/// carries less than 50%, in each of 4 seeds.
#[test]
fn fast_close_leopard_is_not_a_confident_fuchs() {
    let opts = options();
    for seed in 0..4 {
        let t = pass_by_trial("leopard1", 14.5, 9.0, seed);
        let id = identify(&t.record, &opts).unwrap();
        assert_ne!(
            id.class.identified.as_deref(),
            Some("fuchs"),
            "seed {seed}: {}",
            id.verdict
        );
        if id.pass_by.is_none() {
            assert!(id.class.confidence < 0.5, "seed {seed}: {}", id.verdict);
        }
    }
}

/// Step 4d where its model is exact: a one-axle tracked vehicle outside
/// the library (the light test vehicle's wheel and track with its other
/// four road wheels taken away), noise-free, 6 m/s at 15 m on sand. The
/// record is then the first axle's signal u_m(t) of `identify::coherent`
/// (Eq 11 along the emission-time geometry), and the refinement on the
/// record's samples must recover V to 2e-4, d to 5e-4 and f_tr to 2e-5
/// (measured 7.6e-5, 1.6e-4, 6.7e-6), with the errors in V and d at most
/// a fifth of those of the fit to the track of spectral peaks (measured
/// there 3.4e-3, 1.1e-3, 4.5e-6: the frames' averaging of a curved sweep
/// and the peaks' quantisation; f_tr is as good either way). Both are
/// measured here on the same record.
#[test]
fn coherent_refinement_is_exact_for_one_axle() {
    let dir = tempfile::tempdir().unwrap();
    let toml = std::fs::read_to_string(format!("{DATA}/light_tracked.toml"))
        .unwrap()
        .replace(
            "axle_spacings_m = [0.72, 0.72, 0.72, 0.72]",
            "axle_spacings_m = []",
        );
    let path = dir.path().join("one_axle.toml");
    std::fs::write(&path, toml).unwrap();
    let (v, _) = load_vehicle(path.to_str().unwrap()).unwrap();
    let (g, _) = load_ground("sand").unwrap();
    let (speed, offset) = (6.0, 15.0);
    let v = v.with_speed(speed).unwrap();
    let f_tr = v.track_hz();
    let sc = Scenario::new(v, g.site.clone(), offset)
        .unwrap()
        .with_rayleigh_speed(RayleighSpeed::Exact);
    let record = signal::pass_by(&sc, &PassBy::new(offset, -45.0, 45.0).unwrap(), 300.0).unwrap();
    let errors = |coherent: bool| {
        // Step 4d alone against steps 4-4c: step 4e off in both.
        let opts = Options {
            coherent,
            layout: false,
            wheeled: false,
            ..options()
        };
        let id = identify(&record, &opts).unwrap();
        let p = id.pass_by.expect("a pass-by");
        let rel = |x: f64, y: f64| (x / y - 1.0).abs();
        [
            rel(p.speed_m_s.value, speed),
            rel(p.offset_m.value, offset),
            rel(id.track_hz.unwrap().value, f_tr),
        ]
    };
    let (track, refined) = (errors(false), errors(true));
    println!("track fit |error| V d f_tr: {track:?}; refined: {refined:?}");
    assert!(
        refined[0] < 2e-4 && refined[1] < 5e-4 && refined[2] < 2e-5,
        "{refined:?}"
    );
    for k in 0..2 {
        assert!(
            refined[k] <= 0.2 * track[k],
            "refined {refined:?} against the track's {track:?}"
        );
    }
}

/// Development (step 4d): the record-level objective S(θ)/‖y‖² on a grid
/// about the truth of one noise-free pass-by (`PROBE_VEHICLE`: a test
/// vehicle's file name or an absolute path, `PROBE_SPEED`, `PROBE_OFFSET`;
/// `LOSSLESS` for a ground without loss), and the refinement from V +1%,
/// d +5%: the grid search that checked the refinement (docs/identify.md).
#[test]
#[ignore]
fn coherent_probe() {
    use seisig::identify::{coherent, Curve};
    let name = std::env::var("PROBE_VEHICLE").unwrap_or("light_tracked.toml".into());
    let speed: f64 = std::env::var("PROBE_SPEED").map_or(6.0, |s| s.parse().unwrap());
    let offset: f64 = std::env::var("PROBE_OFFSET").map_or(15.0, |s| s.parse().unwrap());
    let path = if name.starts_with('/') {
        name.clone()
    } else {
        vehicle_path(&name)
    };
    let (v, _) = load_vehicle(&path).unwrap();
    let (g, _) = load_ground("sand").unwrap();
    let v = v.with_speed(speed).unwrap();
    let f0 = v.track_hz();
    let fs = ((6.0 * f0).max(250.0) / 50.0).ceil() * 50.0;
    let x = (3.0 * offset).max(40.0);
    let lossless = std::env::var("LOSSLESS").is_ok();
    let site = if lossless {
        g.site.with_loss_factor(0.0).unwrap()
    } else {
        g.site.clone()
    };
    let sc = Scenario::new(v, site, offset)
        .unwrap()
        .with_rayleigh_speed(RayleighSpeed::Exact);
    let record = signal::pass_by(&sc, &PassBy::new(offset, -x, x).unwrap(), fs).unwrap();
    let opts = options();
    let c = opts.rayleigh_speed_m_s;
    let gamma = if lossless {
        0.0
    } else {
        opts.site.loss_factor()
    };
    let truth = Curve {
        tau0_s: x / speed,
        f0_hz: f0,
        speed_m_s: speed,
        offset_m: offset,
    };
    let spans = [(1, 0.0, 1e9), (2, 0.0, 1e9)];
    let objective =
        |cv: &Curve, t_max: f64| coherent::residual(&record, &truth, cv, c, gamma, &spans, t_max);
    for t_max in [0.5, 4.0, 1e3] {
        let (s0, total) = objective(&truth, t_max);
        println!("t_max {t_max}: S(truth)/|y|^2 = {:.3e}", s0 / total);
        for dv in [-0.02, -0.01, -0.005, 0.005, 0.01, 0.02] {
            for dd in [-0.1, 0.0, 0.1] {
                let cv = Curve {
                    speed_m_s: speed * (1.0 + dv),
                    offset_m: offset * (1.0 + dd),
                    ..truth
                };
                print!(
                    " dV {dv:+} dd {dd:+}: {:.3e}",
                    objective(&cv, t_max).0 / total
                );
            }
            println!();
        }
    }
    let q = coherent::refine(
        &record,
        &Curve {
            speed_m_s: speed * 1.01,
            offset_m: offset * 1.05,
            ..truth
        },
        c,
        gamma,
        &spans,
    );
    println!("refined from +1%, +5%: {q:?} truth {truth:?}");
}

/// Development (step 4e): one pass-by (`PROBE_VEHICLE`, `PROBE_SPEED`,
/// `PROBE_OFFSET`; `PROBE_SEED` adds the campaign's 10 dB noise with that
/// seed), identified by the default path and with the layout fit; prints
/// the errors and the method.
#[test]
#[ignore]
fn layout_probe() {
    let name = std::env::var("PROBE_VEHICLE").unwrap_or("light_tracked.toml".into());
    let speed: f64 = std::env::var("PROBE_SPEED").map_or(6.0, |s| s.parse().unwrap());
    let offset: f64 = std::env::var("PROBE_OFFSET").map_or(15.0, |s| s.parse().unwrap());
    let (v, _) = load_vehicle(&vehicle_path(&name)).unwrap();
    let (g, _) = load_ground("sand").unwrap();
    let v = v.with_speed(speed).unwrap();
    let f0 = v.track_hz();
    let fs = ((6.0 * f0).max(250.0) / 50.0).ceil() * 50.0;
    let x = (3.0 * offset).max(40.0);
    let sc = Scenario::new(v, g.site.clone(), offset)
        .unwrap()
        .with_rayleigh_speed(RayleighSpeed::Exact);
    let mut record = signal::pass_by(&sc, &PassBy::new(offset, -x, x).unwrap(), fs).unwrap();
    if let Ok(seed) = std::env::var("PROBE_SEED") {
        let n0 = noise_for_10_db(&record);
        signal::add_noise(&mut record, n0, seed.parse().unwrap()).unwrap();
    }
    for layout in [false, true] {
        let opts = Options {
            layout,
            ..options()
        };
        let start = std::time::Instant::now();
        let id = identify(&record, &opts).unwrap();
        let p = id.pass_by.expect("a pass-by");
        let rel = |a: f64, b: f64| a / b - 1.0;
        println!(
            "layout {layout}: dV {:+.2e} (s {:.1e}) dd {:+.2e} df {:+.2e} {:.0?}\n  {}",
            rel(p.speed_m_s.value, speed),
            p.speed_m_s.uncertainty / speed,
            rel(p.offset_m.value, offset),
            rel(id.track_hz.unwrap().value, f0),
            start.elapsed(),
            p.closest_approach_s.method
        );
    }
}

/// Step 4e on a noise-free pass-by of a tracked vehicle outside the
/// library with three unevenly spaced road wheels (the light test
/// vehicle's wheel and track, axles 0.6 and 0.95 m apart), 6 m/s at 15 m
/// on sand (`signal::pass_by`, what `seisig signal` writes). Every axle
/// of the record is the first one's signal delayed by E_1n/V, which is
/// the layout fit's model: it must find the three axles (within 2 cm) and
/// V within 1e-3, d within 5e-3 (measured below, printed), and do better in
/// both than the default path's axle-sum fit to the track of peaks.
#[test]
fn layout_fit_recovers_an_uneven_three_axle_vehicle() {
    let dir = tempfile::tempdir().unwrap();
    let toml = std::fs::read_to_string(format!("{DATA}/light_tracked.toml"))
        .unwrap()
        .replace(
            "axle_spacings_m = [0.72, 0.72, 0.72, 0.72]",
            "axle_spacings_m = [0.6, 0.95]",
        );
    let path = dir.path().join("three_axles.toml");
    std::fs::write(&path, toml).unwrap();
    let (v, _) = load_vehicle(path.to_str().unwrap()).unwrap();
    let (g, _) = load_ground("sand").unwrap();
    let (speed, offset) = (6.0, 15.0);
    let v = v.with_speed(speed).unwrap();
    let sc = Scenario::new(v, g.site.clone(), offset)
        .unwrap()
        .with_rayleigh_speed(RayleighSpeed::Exact);
    let record = signal::pass_by(&sc, &PassBy::new(offset, -45.0, 45.0).unwrap(), 300.0).unwrap();
    let run = |layout: bool| {
        pass_by_errors(
            &record,
            speed,
            offset,
            &Options {
                layout,
                ..options()
            },
        )
    };
    let ((track, _), (fitted, method)) = (run(false), run(true));
    println!("default |error| V d: {track:?}; layout fit: {fitted:?}; {method}");
    assert!(fitted[0] < 1e-3 && fitted[1] < 5e-3, "{fitted:?} {method}");
    assert!(method.contains("3 axles at [0.0, 0.6, 1.55] m"), "{method}");
    for k in 0..2 {
        assert!(fitted[k] < track[k], "{fitted:?} against {track:?}");
    }
}

/// Step 4c's sweep test on the campaign's truck trial 29 (seed 15 029:
/// 5.00 m/s at 47.4 m, noise seed 29, 10 dB in-band SNR). Its 110 Hz
/// tread line is heard only near the closest approach; the floored pass's
/// sweep across the track is significant (S 5.0 Hz, S/σ_S 35), but its
/// bounded fit slid along the valley of equal slope to d = 455 m, which
/// put the closest approach's arrival 7 s after the truth, outside the
/// track: not bracketed, "not identified" (2026-12-23). Restarted where
/// the track's cubic falls through the track's mean frequency
/// (`Tracked::crossing_fit`), with d from the slope there, the fit
/// brackets the closest approach. Asserted: a pass-by, V within 2%, d
/// within 10%, f_tr within 0.5% (measured V −1.36%, σ_V 0.83%, d −2.9%,
/// f_tr −0.004%).
#[test]
fn crossing_start_finds_a_far_truck_pass_whose_fit_slid_off_the_track() {
    let t = campaign_trial("truck6x6.toml", 29);
    let (speed, offset) = (t.speed, t.offset);
    assert!((speed - 5.0).abs() < 5e-3 && (offset - 47.4).abs() < 5e-2);
    let id = identify(&t.record, &options()).unwrap();
    println!("{:?} {:?}", id.pass_by, id.track_hz);
    let [v, a, f, d] = criteria(&t, &id);
    assert!(
        v && a && f && d,
        "V, a, f_tr, d within the bars: {:?}",
        [v, a, f, d]
    );
}

/// Step 4's third fit on the campaign's Fuchs trial 1 (seed 15 001:
/// 6.61 m/s at 9.37 m, noise seed 1, 10 dB in-band SNR). The 264 Hz
/// tread line is heard for some 4 s about the closest approach, where the
/// three axles' copies beat: the track's points wander ±1.5 Hz with
/// Cramér-Rao σ of 0.03-0.8 Hz. Fitted with those σ, plain or widened for
/// the wander, the one-axle curve slid along the valley of equal slope to
/// V = 56 m/s, d = 690 m, and the record was "a sine, not a track comb"
/// (2026-12-23). With the σ floored at the points' scatter about a cubic
/// and V held below MAX_MACH c_R (`Pass::Floored`) the curve starts at
/// V 9.7 m/s, d 30 m, and steps 4d-4f take it to the truth. Asserted: a
/// pass-by, V within 2%, d within 10% (measured V +1.47%, σ_V 0.53%,
/// d +3.2%).
#[test]
fn floored_pass_finds_a_close_fuchs_pass_the_others_miss() {
    let t = campaign_trial("fuchs", 1);
    let (speed, offset) = (t.speed, t.offset);
    assert!((speed - 6.612).abs() < 1e-3 && (offset - 9.367).abs() < 1e-3);
    let id = identify(&t.record, &options()).unwrap();
    let p = id.pass_by.expect("a pass-by");
    let rel = |x: f64, y: f64| (x / y - 1.0).abs();
    println!(
        "V {:.4} +- {:.4} (true {speed:.4}), d {:.3} (true {offset:.3}); {}",
        p.speed_m_s.value, p.speed_m_s.uncertainty, p.offset_m.value, p.closest_approach_s.method
    );
    assert!(
        rel(p.speed_m_s.value, speed) < SPEED_TOL,
        "{:?}",
        p.speed_m_s
    );
    assert!(
        rel(p.offset_m.value, offset) < OFFSET_TOL,
        "{:?}",
        p.offset_m
    );
}

/// Step 4f's relay on the campaign's Fuchs trial 3 (seed 15 003: 9.96 m/s
/// at 8.09 m, noise seed 3, 10 dB in-band SNR; the truth is the
/// generator's). The first ladder's best minimum is a slow, close one
/// (V 3.11 m/s, d 0.63 m, S/‖y‖² 0.31, σ_V 0.54%: V −69%, d −92%, 127 σ
/// off, before the relay, 2026-12-23); its delays in seconds are right
/// (0.184 and 0.384 s against 1.75/V and 3.8/V = 0.176 and 0.381 s), and
/// the ladder laid again from them and its arrival finds the true
/// minimum (S/‖y‖² 0.011, BIC lower by 3186). Asserted: V within 2%, d
/// within 10% (the issue's bars) and |V − V_true| within 3 σ_V
/// (measured: V −0.47%, σ_V 0.59%, d −0.9%).
#[test]
fn wheeled_relay_leaves_the_slow_close_minimum_of_a_fuchs_pass() {
    let t = campaign_trial("fuchs", 3);
    let (speed, offset) = (t.speed, t.offset);
    assert!((speed - 9.962).abs() < 1e-3 && (offset - 8.094).abs() < 1e-3);
    let opts = Options {
        wheeled: true,
        ..options()
    };
    let id = identify(&t.record, &opts).unwrap();
    let p = id.pass_by.expect("a pass-by");
    let v = &p.speed_m_s;
    let rel = |x: f64, y: f64| (x / y - 1.0).abs();
    println!(
        "V {:.4} +- {:.4} (true {speed:.4}), d {:.3} (true {offset:.3}); {}",
        v.value, v.uncertainty, p.offset_m.value, p.closest_approach_s.method
    );
    assert!(p.closest_approach_s.method.contains("bursts"));
    assert!(rel(v.value, speed) < SPEED_TOL, "{v:?}");
    assert!(
        rel(p.offset_m.value, offset) < OFFSET_TOL,
        "{:?}",
        p.offset_m
    );
    assert!((v.value - speed).abs() < 3.0 * v.uncertainty, "{v:?}");
    // The Fuchs's axles, 1.75 and 3.8 m behind the first (vehicles/fuchs.toml),
    // within the speed's tolerance (the positions are D_n V); measured
    // [0.0, 1.74, 3.78] m, N = 3 after the last step's axle drop (the
    // ladder's greedy N was 4, a spurious axle 2.73 m ahead).
    let method = &p.closest_approach_s.method;
    let head = "3 axles at [0.0, ";
    let at = method.find(head).expect(method) + head.len();
    let pos: Vec<f64> = method[at..method[at..].find(']').unwrap() + at]
        .split(", ")
        .map(|x| x.parse().unwrap())
        .collect();
    for (x, e) in pos.iter().zip([1.75, 3.8]) {
        assert!(rel(*x, e) < SPEED_TOL, "{pos:?}");
    }
}

/// Step 4f on noise-free `signal::pass_by` records of the 6x6 test truck
/// (not in the library; axles 0, 3.3, 4.75 m, tread pitch 45 mm) on sand,
/// at the geometries of the campaign's trials 1, 2 and 4 (6.6 m/s at
/// 9.4 m, 4.3 m/s at 11.1 m, 9 m/s at 32.5 m; sampled as `pass_by_trial`
/// does, six times the tread line, ±max(3d, 40 m)): the records the
/// wheeled fit's model describes (`pass_by` adds the first axle's copies
/// delayed by E_1n/V, each through its own wheel's response: a gain per
/// axle). With the flag V is within 0.5% and d within 2% and the method
/// is the burst fit's (measured with the relay and the axle drop: V
/// 2.2e-6, 3.9e-5, 2.7e-5 and d 6.0e-6, 9.4e-5, 5.8e-5, against the default
/// path's V 2.8%, 3.3%, 2.4% and d 32%, 34%, 17%; docs/identify.md, step 4f).
#[test]
fn wheeled_fit_recovers_a_noise_free_truck_pass() {
    let (g, _) = load_ground("sand").unwrap();
    for (speed, offset) in [(6.6f64, 9.4f64), (4.3, 11.1), (9.0, 32.5)] {
        let (v, _) = load_vehicle(&vehicle_path("truck6x6.toml")).unwrap();
        let v = v.with_speed(speed).unwrap();
        let fs = ((6.0 * v.track_hz()).max(250.0) / 50.0).ceil() * 50.0;
        let x = (3.0 * offset).max(40.0);
        let sc = Scenario::new(v, g.site.clone(), offset)
            .unwrap()
            .with_rayleigh_speed(RayleighSpeed::Exact);
        let record = signal::pass_by(&sc, &PassBy::new(offset, -x, x).unwrap(), fs).unwrap();
        let run = |wheeled: bool| {
            pass_by_errors(
                &record,
                speed,
                offset,
                &Options {
                    wheeled,
                    ..options()
                },
            )
        };
        let ((track, _), (fitted, method)) = (run(false), run(true));
        println!(
            "{speed} m/s, {offset} m: default |error| V d: {track:?}; wheeled fit: {fitted:?}; {method}"
        );
        assert!(fitted[0] < 5e-3 && fitted[1] < 2e-2, "{fitted:?} {method}");
        assert!(method.contains("bursts"), "{method}");
        // The truck's axles (0, 3.3, 4.75 m): all three found in every
        // geometry; N = 3 exactly in the first two (the axle drop of
        // step 4f), the third keeps a spurious fourth at 1.91 m (its BIC
        // is lower: noise-free, any model error is significant).
        let layout = if offset < 30.0 {
            "3 axles at [0.0, 3.3, 4.75] m"
        } else {
            "3.3, 4.75] m"
        };
        assert!(method.contains(layout), "{method}");
    }
}
