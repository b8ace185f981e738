//! Time signals and measurement-style spectra: round trip to the model's
//! spectrum, Parseval, Welch against scipy, pass-by Doppler and envelope,
//! the geophone response.

use std::f64::consts::{PI, TAU};
use std::path::Path;

use seisig::model::pipeline::Transform;
use seisig::model::RayleighGreen;
use seisig::signal::{self, Geophone, PassBy, Record, Taper, Unit};

use crate::reference::*;

/// Stationary signal over a record D with the input over T = 0.5 s: its
/// transform (rectangular window over the record) equals the model's
/// spectrum (window T, Δf = 0.1 Hz) at all 2001 bins both share, to 1e-9 of
/// the maximum. (With the input over the whole record the record is the
/// steady state: tests/integration/steady.rs.)
#[test]
fn stationary_signal_round_trips_to_the_spectrum() {
    let mut sc = paper_case("leopard1");
    sc.transform = Transform::Exact;
    let core = sc.compute().unwrap();
    let r = signal::stationary(&sc, 10.0, 2000.0, Some(0.5), None).unwrap();
    let x = signal::transform(&r);
    let max = argmax(&mag(&core.velocity)).1;
    assert_eq!(core.velocity.len(), 2001);
    for (k, (a, b)) in x.iter().zip(&core.velocity).enumerate() {
        assert!((a.norm() - b.norm()).abs() <= 1e-9 * max, "bin {k}");
    }
}

/// Parseval: with a rectangular taper, one segment and no detrending, the
/// integral of the one-sided PSD is the mean square exactly (1e-12); with
/// Hann segments (50% overlap) the stationary Leopard 1 signal keeps it to
/// 2% (the taper and the segment edges cost a little).
#[test]
fn parseval() {
    let sc = paper_case("leopard1");
    let r = signal::stationary(&sc, 8.0, 2000.0, None, None).unwrap();
    let n = r.samples.len();
    let p = signal::welch(&r, n, 0.0, Taper::Rectangular, false).unwrap();
    let integral: f64 = p.psd.iter().sum::<f64>() * r.sample_rate_hz / n as f64;
    assert!(
        (integral / r.mean_square() - 1.0).abs() < 1e-12,
        "{integral} vs {}",
        r.mean_square()
    );
    let h = signal::welch(&r, 2000, 0.5, Taper::Hann, true).unwrap();
    let integral: f64 = h.psd.iter().sum::<f64>() * r.sample_rate_hz / 2000.0;
    assert!(
        (integral / r.mean_square() - 1.0).abs() < 0.02,
        "{integral} vs {}",
        r.mean_square()
    );
}

/// The test signal of tools/reference/welch_scipy.py, bit for bit.
fn lcg_signal() -> Record {
    let (fs, n, f0, a, sigma) = (1000.0, 8192, 125.0, 2.0, 0.5);
    let mut state: u64 = 12345;
    let samples = (0..n)
        .map(|j| {
            state = state
                .wrapping_mul(6364136223846793005)
                .wrapping_add(1442695040888963407);
            let u = (state >> 11) as f64 / (1u64 << 53) as f64;
            a * (2.0 * PI * f0 * j as f64 / fs).sin() + sigma * 12f64.sqrt() * (u - 0.5)
        })
        .collect();
    Record {
        sample_rate_hz: fs,
        start_s: 0.0,
        samples,
        unit: Unit::VelocityMS,
    }
}

/// Welch against scipy.signal.welch (tests/data/welch_scipy.md: scipy 1.17.1,
/// Hann, 256-sample segments, 128 overlap, constant detrend, density) at
/// every bin to [`SCIPY_WELCH_REL`], and against the analytic values: the sinusoid's peak
/// (A²/2)·(2 N_seg/3)/f_s = 0.3413 (periodic Hann: (Σw)²/Σw² = 2N/3) and
/// the noise floor 2σ²/f_s = 5e-4.
#[test]
fn welch_matches_scipy_and_the_analytic_levels() {
    let r = lcg_signal();
    let p = signal::welch(&r, 256, 0.5, Taper::Hann, true).unwrap();
    let text = std::fs::read_to_string(
        Path::new(env!("CARGO_MANIFEST_DIR")).join("tests/data/welch_scipy.csv"),
    )
    .unwrap();
    let reference: Vec<(f64, f64)> = text
        .lines()
        .skip(1)
        .map(|l| {
            let (a, b) = l.split_once(',').unwrap();
            (a.parse().unwrap(), b.parse().unwrap())
        })
        .collect();
    assert_eq!(reference.len(), p.psd.len());
    let mut worst = 0.0_f64;
    for ((f, s), (fr, pr)) in reference.iter().zip(p.frequency_hz.iter().zip(&p.psd)) {
        assert!((f - fr).abs() < 1e-12);
        let err = (s - pr).abs() / s.abs().max(1e-12);
        assert!(err <= SCIPY_WELCH_REL, "{f} Hz: scipy {s}, seisig {pr}");
        worst = worst.max(err);
    }
    eprintln!("observed: Welch against scipy: worst {worst:.2e}");
    let peak = p.psd[32];
    let expect = 2.0 * 2.0 / 2.0 * (2.0 * 256.0 / 3.0) / 1000.0;
    eprintln!(
        "observed: Welch peak {:.2e} off the analytic level",
        (peak / expect - 1.0).abs()
    );
    assert!(
        (peak / expect - 1.0).abs() < WELCH_PEAK_REL,
        "peak {peak} vs {expect}"
    );
    let mut floor: Vec<f64> = p
        .psd
        .iter()
        .enumerate()
        .filter(|(k, _)| (*k as i64 - 32).abs() > 3 && *k > 0)
        .map(|(_, v)| *v)
        .collect();
    floor.sort_by(f64::total_cmp);
    let median = floor[floor.len() / 2];
    eprintln!(
        "observed: Welch noise floor {:.2e} off the analytic level",
        (median / 5e-4 - 1.0).abs()
    );
    assert!(
        (median / 5e-4 - 1.0).abs() < WELCH_FLOOR_REL,
        "noise floor {median}"
    );
}

/// Pass-by of Leopard 1 at 10 m/s, 10 m from the path, γ = 0.01: the
/// dominant line is V/a at the closest approach (to the 1 Hz resolution of
/// a 1 s look), Doppler-shifted by 1/(1 ∓ V cosθ/c_R) while approaching and
/// receding (to 0.3%), and the envelope peaks at the closest approach and
/// falls with distance.
#[test]
fn pass_by_doppler_and_envelope() {
    let mut sc = paper_case("leopard1");
    sc.rayleigh = seisig::model::RayleighSpeed::Exact;
    sc.vehicle = sc.vehicle.with_speed(10.0).unwrap();
    sc.site = sc.site.with_loss_factor(0.01).unwrap();
    let pass = PassBy::new(10.0, -100.0, 100.0).unwrap();
    let r = signal::pass_by(&sc, &pass, 2000.0).unwrap();
    let c_r = sc.ground().wave_speeds(sc.rayleigh).c_r;
    let f_tr = 10.0 / 0.169;
    let arrival = |x: f64| (x + 100.0) / 10.0 + x.hypot(10.0) / c_r;
    let t_cpa = arrival(0.0);
    let f_cpa = signal::dominant_frequency(&r, t_cpa - 0.5, t_cpa + 0.5, 40.0, 80.0);
    assert!(
        (f_cpa - f_tr).abs() <= 1.0,
        "at closest approach {f_cpa} Hz, V/a = {f_tr}"
    );
    // Approaching: the front axle from x = -90 to -60 (cos θ ≈ 0.99).
    let cos = |x: f64| x.abs() / x.hypot(10.0);
    let f_app = signal::dominant_frequency(&r, arrival(-90.0), arrival(-60.0), 40.0, 80.0);
    let expect_app = f_tr / (1.0 - 10.0 * cos(-75.0) / c_r);
    assert!(
        (f_app / expect_app - 1.0).abs() < 3e-3,
        "approach {f_app} vs {expect_app}"
    );
    let f_rec = signal::dominant_frequency(&r, arrival(60.0), arrival(90.0), 40.0, 80.0);
    let expect_rec = f_tr / (1.0 + 10.0 * cos(75.0) / c_r);
    assert!(
        (f_rec / expect_rec - 1.0).abs() < 3e-3,
        "recede {f_rec} vs {expect_rec}"
    );
    assert!((f_app / f_rec - (1.0 + 10.0 / c_r) / (1.0 - 10.0 / c_r)).abs() < 0.01);
    // Envelope: rms over 0.5 s windows.
    let rms = |t: f64| {
        let i = (t * 2000.0) as usize;
        (r.samples[i - 500..i + 500]
            .iter()
            .map(|x| x * x)
            .sum::<f64>()
            / 1000.0)
            .sqrt()
    };
    let at = |x: f64| rms(arrival(x));
    assert!(at(0.0) > at(-20.0) && at(-20.0) > at(-40.0) && at(-40.0) > at(-80.0));
    assert!(at(0.0) > at(20.0) && at(20.0) > at(40.0) && at(40.0) > at(80.0));
    // Far from the path, the decay with distance follows the Green's function
    // at the Doppler-shifted line (within 25%: the multi-axle pattern beats).
    let g = RayleighGreen::new(sc.ground(), sc.rayleigh);
    let predicted = g
        .velocity_per_force(TAU * expect_app, (-80f64).hypot(10.0))
        .norm()
        / g.velocity_per_force(TAU * expect_app, (-40f64).hypot(10.0))
            .norm();
    let seen = at(-80.0) / at(-40.0);
    assert!(
        (seen / predicted - 1.0).abs() < 0.25,
        "decay {seen} vs {predicted}"
    );
}

/// Geophone: at F0 the gain is S/(2ζ) with phase +90°; far above it, S.
#[test]
fn geophone_response() {
    let g = Geophone::parse("10,0.7,28.8").unwrap();
    let h0 = g.response(TAU * 10.0);
    assert!((h0.norm() - 28.8 / 1.4).abs() < 1e-9);
    assert!((h0.arg() - PI / 2.0).abs() < 1e-12);
    let hi = g.response(TAU * 1e4);
    assert!((hi.norm() / 28.8 - 1.0).abs() < 1e-5 && hi.arg().abs() < 2e-3);
    // On a record: a 10 Hz sine of 1 mm/s gives 28.8/1.4 mV/(mm/s).
    let samples = (0..4000)
        .map(|j| 1e-3 * (TAU * 10.0 * j as f64 / 1000.0).sin())
        .collect();
    let v = Record {
        sample_rate_hz: 1000.0,
        start_s: 0.0,
        samples,
        unit: Unit::VelocityMS,
    };
    let out = g.apply(&v);
    assert_eq!(out.unit, Unit::VoltageV);
    // Past the start-up transient (the ground is at rest before the record:
    // the filter is linear, not circular), the steady response.
    let peak = out.samples[2000..]
        .iter()
        .fold(0.0f64, |m, x| m.max(x.abs()));
    assert!((peak / (1e-3 * 28.8 / 1.4) - 1.0).abs() < 1e-3, "{peak}");
    // +90°: the output is a cosine where the input is a sine (t = 2 s).
    assert!((out.samples[2000] - 1e-3 * 28.8 / 1.4).abs() < 1e-6);
    // Nothing wraps: an impulse in the last sample (response S at once,
    // then a tail decaying over ~1/(ζω_0) = 23 ms, 2ζω_0S/f_s = 2.5 V per
    // sample at first) leaves the first half second silent (a circular
    // filter put the tail there). What remains is the sampled response's
    // Gibbs ringing, ~0.8/n V at n samples from the impulse.
    let mut late = vec![0.0; 4000];
    late[3999] = 1.0;
    let out = g.apply(&Record { samples: late, ..v });
    let start = out.samples[..500]
        .iter()
        .fold(0.0f64, |m, x| m.max(x.abs()));
    assert!(start < 1e-3, "the end wrapped into the start: {start} V");
    assert!(Geophone::parse("10,0,28.8").is_err() && Geophone::parse("10,0.7").is_err());
}

#[test]
fn noise_is_reproducible_and_at_its_level() {
    let base = Record {
        sample_rate_hz: 1000.0,
        start_s: 0.0,
        samples: vec![0.0; 100_000],
        unit: Unit::VelocityMS,
    };
    let (mut a, mut b, mut c) = (base.clone(), base.clone(), base);
    signal::add_noise(&mut a, 2e-6, 7).unwrap();
    signal::add_noise(&mut b, 2e-6, 7).unwrap();
    signal::add_noise(&mut c, 2e-6, 8).unwrap();
    assert_eq!(a, b);
    assert_ne!(a, c);
    // One-sided PSD level L: variance L f_s / 2 = 1e-3.
    assert!((a.mean_square() / 1e-3 - 1.0).abs() < 0.02);
}

/// The binary: every output format, the WAV scale round trip through
/// `analyse`, and bad options refused.
#[test]
fn signal_and_analyse_commands() {
    use predicates::prelude::*;
    let dir = tempfile::tempdir().unwrap();
    seisig(dir.path())
        .args([
            "signal",
            "--vehicle",
            "fuchs",
            "--offset",
            "15",
            "--from",
            "-60",
            "--to",
            "60",
            "--csv",
            "p.csv",
            "--wav",
            "p.wav",
            "--sac",
            "p.sac",
            "--png",
            "p.png",
            "--spectrogram",
            "s.png",
        ])
        .assert()
        .success()
        .stdout(predicate::str::contains("WAV scale factor"));
    for f in ["p.csv", "p.wav", "p.wav.json", "p.sac", "p.png", "s.png"] {
        assert!(dir.path().join(f).is_file(), "{f}");
    }
    let sac = std::fs::read(dir.path().join("p.sac")).unwrap();
    let npts = i32::from_le_bytes([sac[316], sac[317], sac[318], sac[319]]) as usize;
    assert_eq!(sac.len(), 632 + 4 * npts);
    for (input, out) in [("p.csv", "a.csv"), ("p.wav", "b.csv")] {
        seisig(dir.path())
            .args(["analyse", input, "--segment", "0.5", "--csv", out])
            .assert()
            .success();
    }
    let read = |f: &str| -> Vec<f64> {
        std::fs::read_to_string(dir.path().join(f))
            .unwrap()
            .lines()
            .skip(1)
            .map(|l| l.split(',').nth(1).unwrap().parse().unwrap())
            .collect()
    };
    let (a, b) = (read("a.csv"), read("b.csv"));
    let max = a.iter().cloned().fold(0.0, f64::max);
    for (x, y) in a.iter().zip(&b) {
        assert!(
            (x - y).abs() <= 1e-6 * max,
            "WAV (float32, scaled) and CSV agree"
        );
    }
    let side: serde_json::Value =
        serde_json::from_str(&std::fs::read_to_string(dir.path().join("a.csv.json")).unwrap())
            .unwrap();
    assert_eq!(side["taper"], "hann");
    assert_eq!(side["segment_samples"], 1000);
    for (extra, fragment) in [
        (&["--duration", "0"][..], "--duration = 0 is not allowed"),
        (&["--offset", "-5"][..], "--offset = -5 is not allowed"),
        (
            &["--offset", "5", "--from", "10", "--to", "5"][..],
            "--to > --from",
        ),
        (&["--geophone", "10,x,1"][..], "F0,DAMPING,SENSITIVITY"),
        (&["--noise", "-1"][..], "--noise = -1 is not allowed"),
        (
            &["--sample-rate", "0"][..],
            "--sample-rate = 0 is not allowed",
        ),
        (
            &[
                "--offset",
                "0.01",
                "--from",
                "-1000",
                "--to",
                "1000",
                "--sample-rate",
                "20000",
            ][..],
            "filtered signals would hold 1.64e10 values",
        ),
    ] {
        let mut args = vec!["signal", "--vehicle", "leopard1", "--csv", "never.csv"];
        args.extend_from_slice(extra);
        seisig(dir.path())
            .args(&args)
            .assert()
            .code(2)
            .stderr(predicate::str::contains(fragment));
        assert!(!dir.path().join("never.csv").exists());
    }
    seisig(dir.path())
        .args([
            "spectrum",
            "--vehicle",
            "leopard1",
            "--estimator",
            "welch",
            "--window",
            "4",
            "--segment",
            "1",
            "--csv",
            "w.csv",
        ])
        .assert()
        .success();
    let w = std::fs::read_to_string(dir.path().join("w.csv")).unwrap();
    assert!(w.starts_with(
        "frequency_hz,psd_velocity_m_s_squared_per_hz,psd_db_re_1_velocity_m_s_squared_per_hz\n"
    ));
    assert!(dir.path().join("w.csv.json").is_file());
}

/// Pass-by with the full wave field, sand. (1) One axle at 2 m/s past a
/// sensor 10 m away: over the half second around the closest approach
/// (ρ within 1.3 cm of 10 m) its level against Eq 11's is the stationary
/// signals' ratio at 10 m (to 1%). (2) Leopard 1 at 10 m/s, γ = 0.005: the dominant
/// line carries the same Rayleigh-wave Doppler shift as Eq 11's, and the
/// P wave, which Eq 11 lacks, arrives first, at ρ/c_l, before the Rayleigh
/// wave's ρ/c_R.
#[test]
fn full_wave_pass_by() {
    use seisig::model::pipeline::GreenFunction;
    let fs = 1000.0;
    let rms = |r: &Record, a: f64, b: f64| {
        let s = &r.samples[(a * fs) as usize..(b * fs) as usize];
        (s.iter().map(|x| x * x).sum::<f64>() / s.len() as f64).sqrt()
    };
    let full_of = |sc: &seisig::model::Scenario| {
        let mut f = sc.clone();
        f.green = GreenFunction::Full;
        f
    };
    let mut sc = paper_case("leopard1");
    sc.rayleigh = seisig::model::RayleighSpeed::Exact;
    let speeds = sc.ground().wave_speeds(sc.rayleigh);

    let mut one = sc.clone();
    one.vehicle = one
        .vehicle
        .clone()
        .with_axles(seisig::model::Axles::from_spacings(&[]).unwrap());
    one.vehicle = one.vehicle.with_speed(2.0).unwrap();
    let pass = PassBy::new(10.0, -3.0, 3.0).unwrap();
    let (eq11, full) = (
        signal::pass_by(&one, &pass, fs).unwrap(),
        signal::pass_by(&full_of(&one), &pass, fs).unwrap(),
    );
    let t_cpa = 1.5 + 10.0 / speeds.c_r;
    let pass_ratio =
        rms(&full, t_cpa - 0.25, t_cpa + 0.25) / rms(&eq11, t_cpa - 0.25, t_cpa + 0.25);
    one.range_m = 10.0;
    let s_eq11 = signal::stationary(&one, 4.0, fs, None, None).unwrap();
    let s_full = signal::stationary(&full_of(&one), 4.0, fs, None, None).unwrap();
    let still_ratio = (s_full.mean_square() / s_eq11.mean_square()).sqrt();
    assert!(
        (pass_ratio / still_ratio - 1.0).abs() < 0.01,
        "full/Eq 11 at the closest approach {pass_ratio}, stationary {still_ratio}"
    );

    sc.vehicle = sc.vehicle.with_speed(10.0).unwrap();
    // Weak loss, so that Eq 11's e^{−γωρ/c_R} does not smear the Rayleigh
    // onset back over the P wave's window.
    sc.site = sc.site.with_loss_factor(0.005).unwrap();
    let pass = PassBy::new(10.0, -40.0, 40.0).unwrap();
    let (eq11, full) = (
        signal::pass_by(&sc, &pass, fs).unwrap(),
        signal::pass_by(&full_of(&sc), &pass, fs).unwrap(),
    );
    assert_eq!(eq11.samples.len(), full.samples.len());
    let arrival = |x: f64| (x + 40.0) / 10.0 + x.hypot(10.0) / speeds.c_r;
    let f_full = signal::dominant_frequency(&full, arrival(-35.0), arrival(-15.0), 40.0, 80.0);
    let f_eq11 = signal::dominant_frequency(&eq11, arrival(-35.0), arrival(-15.0), 40.0, 80.0);
    assert!(
        (f_full / f_eq11 - 1.0).abs() < 3e-3,
        "approach: {f_full} vs {f_eq11} Hz"
    );
    // First arrivals from x = −40 m (ρ = 41.2 m): P at 0.16 s, Rayleigh at 0.30 s.
    let rho0 = 40f64.hypot(10.0);
    let (t_p, t_r) = (rho0 / speeds.c_l, rho0 / speeds.c_r);
    let early = |r: &Record| rms(r, t_p + 0.02, t_r - 0.04);
    let before = rms(&full, 0.02, t_p - 0.03);
    eprintln!(
        "before P {before:.3e}, between P and R: full {:.3e}, Eq 11 {:.3e}",
        early(&full),
        early(&eq11)
    );
    assert!(
        early(&full) > 4.0 * early(&eq11),
        "the P wave: {} vs Eq 11 {}",
        early(&full),
        early(&eq11)
    );
    assert!(
        before < 0.2 * early(&full),
        "before the P wave: {before} vs {}",
        early(&full)
    );
}

/// The links lie where they lie on the ground: two drives with the same
/// start and different ends (Leopard 1, 10 m from the path, −40 to 40 m and
/// −40 to 70 m) give the same record until the shorter one's fade-out
/// (its last second of emission) can arrive, to 1e-6 of the record's
/// largest sample; the train's phase is referenced to the first axle at
/// x = 0, the closest approach. Before 2026-12-23 it was referenced to the
/// drive's midpoint, and the two records differed by tens of percent.
#[test]
fn links_do_not_move_with_the_drive_s_end() {
    let sc = paper_case("leopard1");
    let v = sc.vehicle.speed_m_s();
    let fs = 500.0;
    let short = signal::pass_by(&sc, &PassBy::new(10.0, -40.0, 40.0).unwrap(), fs).unwrap();
    let long = signal::pass_by(&sc, &PassBy::new(10.0, -40.0, 70.0).unwrap(), fs).unwrap();
    assert_eq!(short.start_s, long.start_s);
    // Every emission before the short drive's fade-out began (80 m / V − 1 s).
    let until = ((80.0 / v - 1.0) * fs) as usize;
    let max = short.samples[..until]
        .iter()
        .fold(0.0f64, |m, x| m.max(x.abs()));
    let worst = short.samples[..until]
        .iter()
        .zip(&long.samples)
        .map(|(a, b)| (a - b).abs())
        .fold(0.0, f64::max);
    assert!(
        max > 0.0 && worst <= 1e-6 * max,
        "worst {worst:e} of {max:e}"
    );
}
