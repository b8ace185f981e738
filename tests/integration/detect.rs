//! `seisig::detect` and `seisig detect` (issue 14, part 1): the chi-square
//! statistics against closed forms, the energy detector's false-alarm rate
//! and P_d against Monte Carlo on seeded Gaussian noise generated here, the
//! detection range against the analytic inversion of Eq 11's range law
//! |v| ∝ ρ^{-1/2} e^{−γ k_R ρ}, and its trends with loss and noise.

use std::f64::consts::TAU;

use rand::SeedableRng;
use rand_chacha::ChaCha8Rng;
use rand_distr::{Distribution, Normal};
use seisig::detect::stats::{chi2_isf, chi2_sf, ncx2_sf};
use seisig::detect::{
    detection_range, predict, signal_window, Detector, DetectorSpec, Kind, NoiseModel, Peterson,
};
use seisig::model::{RayleighSpeed, Scenario};
use seisig::{load_ground, load_vehicle};

use crate::reference::seisig;

fn spec(window_s: f64, fs: f64, lo: f64, hi: f64, per_hour: f64) -> DetectorSpec {
    DetectorSpec {
        window_s,
        sample_rate_hz: fs,
        band_lo_hz: lo,
        band_hi_hz: hi,
        false_alarms_per_hour: per_hour,
    }
}

/// Leopard 1 on sand at `speed`, with loss factor `gamma` if given.
fn leopard(speed: f64, gamma: Option<f64>) -> Scenario {
    let (v, _) = load_vehicle("leopard1").unwrap();
    let (g, _) = load_ground("sand").unwrap();
    let site = match gamma {
        Some(x) => g.site.with_loss_factor(x).unwrap(),
        None => g.site,
    };
    Scenario::new(v.with_speed(speed).unwrap(), site, 10.0).unwrap()
}

/// White Gaussian noise of one-sided PSD `psd` at `fs`: variance psd f_s/2.
fn white(rng: &mut ChaCha8Rng, n: usize, fs: f64, psd: f64) -> Vec<f64> {
    let normal = Normal::new(0.0, (0.5 * psd * fs).sqrt()).unwrap();
    (0..n).map(|_| normal.sample(rng)).collect()
}

/// P(χ²_k > x) for even k: e^{−x/2} Σ_{j<k/2} (x/2)^j / j!.
fn chi2_sf_even(x: f64, k: usize) -> f64 {
    let y = 0.5 * x;
    let mut term = 1.0;
    let mut sum = 1.0;
    for j in 1..k / 2 {
        term *= y / j as f64;
        sum += term;
    }
    (-y).exp() * sum
}

/// P(χ'²_2(λ) > x) by the trapezoidal rule on the density
/// ½ e^{−(t+λ)/2} I_0(√(λt)), I_0 by its series (independent of the
/// library's Poisson mixture).
fn ncx2_sf_2dof(x: f64, lambda: f64) -> f64 {
    let i0 = |z: f64| {
        let (mut term, mut sum, q) = (1.0, 1.0, 0.25 * z * z);
        for k in 1..400 {
            term *= q / (k * k) as f64;
            sum += term;
            if term < 1e-18 * sum {
                break;
            }
        }
        sum
    };
    let pdf = |t: f64| 0.5 * (-(t + lambda) / 2.0).exp() * i0((lambda * t).sqrt());
    let end = x + lambda + 200.0;
    let n = 400_000;
    let h = (end - x) / n as f64;
    let mut s = 0.5 * (pdf(x) + pdf(end));
    for i in 1..n {
        s += pdf(x + i as f64 * h);
    }
    s * h
}

#[test]
fn chi_square_functions_match_closed_forms() {
    for &k in &[2usize, 4, 10, 40, 400] {
        for &x in &[0.5, 3.0, 10.0, 50.0, 500.0] {
            let (a, b) = (chi2_sf(x, k as f64), chi2_sf_even(x, k));
            assert!(
                (a - b).abs() <= 1e-12 * b.max(1e-300) + 1e-300,
                "k {k} x {x}: {a} vs {b}"
            );
        }
    }
    // Tabulated quantiles (Abramowitz & Stegun Table 26.8).
    assert!((chi2_isf(0.05, 2.0) - 5.991_464_547_107_979).abs() < 1e-9);
    assert!((chi2_isf(0.01, 10.0) - 23.209_251_158_954_36).abs() < 1e-8);
    assert!((chi2_isf(0.05, 1.0) - 3.841_458_820_694_124).abs() < 1e-9);
    // Round trip at small P_fa and many degrees of freedom.
    for &(p, k) in &[(1e-8, 2.0), (2.78e-4, 400.0), (1e-3, 1000.0)] {
        let x = chi2_isf(p, k);
        assert!((chi2_sf(x, k) / p - 1.0).abs() < 1e-9, "{p} {k}");
    }
    for &(x, lambda) in &[(5.0, 1.0), (10.0, 5.0), (16.4, 12.0), (30.0, 40.0)] {
        let (a, b) = (ncx2_sf(x, 2.0, lambda), ncx2_sf_2dof(x, lambda));
        assert!((a - b).abs() < 1e-7, "x {x} λ {lambda}: {a} vs {b}");
    }
    assert_eq!(ncx2_sf(10.0, 4.0, 0.0), chi2_sf(10.0, 4.0));
    assert_eq!(ncx2_sf(100.0, 10.0, 1e12), 1.0);
}

/// One sine on a bin in white noise: λ = A² T_w / N, and for a one-bin band
/// P_d = P(χ'²_2(λ) > −2 ln P_fa).
#[test]
fn single_line_in_white_noise_gives_the_analytic_snr_and_pd() {
    let (fs, tw, psd, amp, f0) = (1024.0, 2.0, 1e-12, 3e-6, 20.0);
    let noise = NoiseModel::white(psd).unwrap();
    let n = (fs * tw) as usize;
    let x: Vec<f64> = (0..n)
        .map(|j| amp * (TAU * f0 * j as f64 / fs + 0.3).cos())
        .collect();
    let analytic = amp * amp * tw / psd;
    for (lo, hi) in [(19.9, 20.1), (10.0, 30.0), (1.0, 200.0)] {
        let det =
            Detector::new(spec(tw, fs, lo, hi, 3600.0 * 0.01 / tw), &noise, None, f0).unwrap();
        let lambda = det.statistic(&x, Kind::Energy);
        assert!(
            (lambda / analytic - 1.0).abs() < 1e-9,
            "{lambda} vs {analytic}"
        );
        if det.energy_bins.len() == 1 {
            assert!((det.threshold_energy + 2.0 * 0.01f64.ln()).abs() < 1e-9);
            let pd = det.pd(lambda, Kind::Energy);
            let want = ncx2_sf_2dof(-2.0 * 0.01f64.ln(), analytic);
            assert!((pd - want).abs() < 1e-7, "{pd} vs {want}");
        }
    }
}

/// 2 × 10^4 windows of seeded white noise: the observed false-alarm rate is
/// the design P_fa = rate T_w / 3600 within 4 binomial standard errors.
#[test]
fn false_alarm_rate_matches_its_design_value() {
    let (fs, tw, psd) = (256.0, 1.0, 2e-13);
    let noise = NoiseModel::white(psd).unwrap();
    let trials = 20_000;
    let mut rng = ChaCha8Rng::seed_from_u64(14);
    for (per_hour, lo, hi) in [(180.0, 10.0, 100.0), (36.0, 19.5, 21.0)] {
        let det = Detector::new(spec(tw, fs, lo, hi, per_hour), &noise, None, 20.0).unwrap();
        let p = det.spec.p_fa();
        let alarms = (0..trials)
            .filter(|_| det.detects(&white(&mut rng, det.n, fs, psd), Kind::Energy))
            .count();
        let observed = alarms as f64 / trials as f64;
        let sd = (p * (1.0 - p) / trials as f64).sqrt();
        println!("false alarms, band {lo}-{hi} Hz: observed {observed}, design {p} ± {sd}");
        assert!(
            (observed - p).abs() < 4.0 * sd,
            "band {lo}-{hi} Hz ({} bins): {observed} vs design {p} ± {sd}",
            det.energy_bins.len()
        );
    }
}

/// P_d predicted from the model against Monte Carlo: the model's steady
/// state at three ranges plus seeded white noise, both detectors.
#[test]
fn predicted_pd_matches_monte_carlo_at_three_ranges() {
    let sc = leopard(3.9, None);
    let (fs, tw, psd) = (512.0, 1.0, 1e-16);
    let noise = NoiseModel::white(psd).unwrap();
    let det = Detector::new(
        spec(tw, fs, 5.0, 200.0, 36.0),
        &noise,
        None,
        sc.vehicle.track_hz(),
    )
    .unwrap();
    // For each detector, the three ranges where its predicted P_d is 0.3,
    // 0.6 and 0.85.
    let trials = 3000;
    let mut rng = ChaCha8Rng::seed_from_u64(1993);
    for kind in [Kind::Energy, Kind::Comb] {
        for target in [0.85, 0.6, 0.3] {
            let found = detection_range(&sc, &det, None, kind, target, 5.0, 5000.0).unwrap();
            let rho = found.reach.range_m().unwrap();
            let p = predict(&sc, rho, &det, None).unwrap();
            let pd = match kind {
                Kind::Energy => p.pd_energy,
                Kind::Comb => p.pd_comb,
            };
            assert!((pd - target).abs() < 1e-3, "{pd} vs {target}");
            let mut s = sc.clone();
            s.range_m = rho;
            let signal = signal_window(&s, &det, None).unwrap();
            let hits = (0..trials)
                .filter(|_| {
                    let x: Vec<f64> = white(&mut rng, det.n, fs, psd)
                        .iter()
                        .zip(&signal)
                        .map(|(a, b)| a + b)
                        .collect();
                    det.detects(&x, kind)
                })
                .count();
            let observed = hits as f64 / trials as f64;
            let sd = (pd * (1.0 - pd) / trials as f64).sqrt();
            println!("{kind:?} at {rho:.2} m: Monte Carlo {observed}, predicted {pd:.4} ± {sd:.4}");
            assert!(
                (observed - pd).abs() < 4.5 * sd,
                "{kind:?} at {rho} m: Monte Carlo {observed} vs predicted {pd} ± {sd}"
            );
        }
    }
}

/// One line on a bin (V/a = 20 Hz, T_w = 1 s; every harmonic on a bin, so
/// no leakage) in a band holding only it: λ(ρ) = λ(ρ_0) (ρ_0/ρ)
/// e^{−2γ k_R (ρ − ρ_0)}; the detection range is the root of
/// λ(ρ) = λ*, P_d(λ*) = 0.9.
#[test]
fn detection_range_is_the_analytic_inversion_of_eq_11() {
    let sc = leopard(20.0 * 0.169, None);
    let f_tr = sc.vehicle.track_hz();
    assert!((f_tr - 20.0).abs() < 1e-9);
    let noise = NoiseModel::white(1e-15).unwrap();
    let det = Detector::new(spec(1.0, 1024.0, 15.0, 25.0, 1.0), &noise, None, f_tr).unwrap();
    let rho0 = 10.0;
    let lambda0 = predict(&sc, rho0, &det, None).unwrap().lambda_energy;
    let (mut lo, mut hi) = (0.0f64, 1e6f64);
    for _ in 0..200 {
        let m = 0.5 * (lo + hi);
        if det.pd(m, Kind::Energy) < 0.9 {
            lo = m
        } else {
            hi = m
        }
    }
    let lambda_star = 0.5 * (lo + hi);
    let c_r = sc.site.ground().wave_speeds(RayleighSpeed::Exact).c_r;
    let k_r = TAU * f_tr / c_r;
    let gamma = sc.site.loss_factor();
    let law = |rho: f64| lambda0 * rho0 / rho * (-2.0 * gamma * k_r * (rho - rho0)).exp();
    let (mut a, mut b) = (rho0, 1e5);
    for _ in 0..200 {
        let m = 0.5 * (a + b);
        if law(m) > lambda_star {
            a = m
        } else {
            b = m
        }
    }
    let analytic = 0.5 * (a + b);
    let found = detection_range(&sc, &det, None, Kind::Energy, 0.9, 5.0, 5000.0).unwrap();
    assert!(found.monotonic);
    let r = found.reach.range_m().unwrap();
    assert!(
        (r / analytic - 1.0).abs() < 1e-5,
        "{r} vs analytic {analytic}"
    );
    // The comb detector has the one bin: the same range with its χ²_2.
    let comb = detection_range(&sc, &det, None, Kind::Comb, 0.9, 5.0, 5000.0).unwrap();
    assert_eq!(det.comb_bins, vec![20]);
    assert!(comb.reach.range_m().unwrap() > r);
}

/// More loss, shorter range; less noise, longer range (Leopard 1 on sand,
/// against NLNM and scaled white noise).
#[test]
fn detection_range_falls_with_loss_and_rises_with_lower_noise() {
    let range = |gamma: f64, noise: &NoiseModel| {
        let sc = leopard(3.9, Some(gamma));
        let det = Detector::new(
            spec(1.0, 1024.0, 1.0, 200.0, 1.0),
            noise,
            None,
            sc.vehicle.track_hz(),
        )
        .unwrap();
        let r = detection_range(&sc, &det, None, Kind::Energy, 0.9, 1.0, 20_000.0).unwrap();
        r.reach.range_m().unwrap()
    };
    let nlnm = NoiseModel::Peterson {
        model: Peterson::Nlnm,
    };
    let by_loss: Vec<f64> = [0.01, 0.03, 0.1, 0.3]
        .iter()
        .map(|&g| range(g, &nlnm))
        .collect();
    assert!(by_loss.windows(2).all(|w| w[1] < w[0]), "{by_loss:?}");
    let by_noise: Vec<f64> = [1e-12, 1e-14, 1e-16, 1e-18]
        .iter()
        .map(|&n| range(0.05, &NoiseModel::white(n).unwrap()))
        .collect();
    assert!(by_noise.windows(2).all(|w| w[1] > w[0]), "{by_noise:?}");
}

#[test]
fn peterson_models_at_their_table_values() {
    // At P = 1 s, NLNM = −168.6 + 52.48·0 dB... the segment from 0.8 s:
    // −166.40 + 28.90 log10(1) = −166.4 dB re 1 (m/s²)²/Hz.
    let a = Peterson::Nlnm.acceleration_db(1.0).unwrap();
    assert!((a + 166.4).abs() < 1e-12, "{a}");
    let v = Peterson::Nlnm.velocity_psd(1.0).unwrap();
    assert!((v / (10f64.powf(-16.64) / (TAU * TAU)) - 1.0).abs() < 1e-12);
    // Above 10 Hz the 10 Hz velocity level is held.
    for m in [Peterson::Nlnm, Peterson::Nhnm] {
        assert_eq!(m.velocity_psd(10.0), m.velocity_psd(150.0));
    }
    assert!(
        Peterson::Nhnm.velocity_psd(10.0).unwrap() > Peterson::Nlnm.velocity_psd(10.0).unwrap()
    );
}

#[test]
fn noise_table_is_log_log_and_refuses_outside_its_band() {
    let text = "frequency_hz,psd_m2_s2_per_hz\n1,1e-12\n100,1e-16\n";
    let t = NoiseModel::from_csv_text("n.csv", text, false).unwrap();
    assert!((t.psd(10.0).unwrap() / 1e-14 - 1.0).abs() < 1e-12);
    assert!(t.psd(200.0).is_err());
    let e = NoiseModel::from_csv_text("n.csv", text, true).unwrap();
    assert!((e.psd(1000.0).unwrap() / 1e-18 - 1.0).abs() < 1e-9);
    let db = NoiseModel::from_csv_text("n.csv", "frequency_hz,psd_db\n1,-120\n100,-160\n", false)
        .unwrap();
    assert!((db.psd(10.0).unwrap() / 1e-14 - 1.0).abs() < 1e-12);
}

/// Run a command that must succeed; its output.
pub(crate) fn succeeds(cmd: &mut assert_cmd::Command) -> std::process::Output {
    let out = cmd.output().unwrap();
    assert!(
        out.status.success(),
        "{}",
        String::from_utf8_lossy(&out.stderr)
    );
    out
}

#[test]
fn detect_command_writes_the_table_and_the_sidecar() {
    let dir = tempfile::tempdir().unwrap();
    let out = succeeds(seisig(dir.path()).args([
        "detect",
        "--vehicle",
        "leopard1",
        "--noise",
        "nlnm",
        "--ranges",
        "10:1000:5",
        "--csv",
        "pd.csv",
    ]));
    let text = String::from_utf8_lossy(&out.stdout);
    assert!(text.contains("detection range, energy detector"), "{text}");
    let csv = std::fs::read_to_string(dir.path().join("pd.csv")).unwrap();
    assert_eq!(csv.lines().count(), 6);
    assert!(csv.starts_with("vehicle,ground,range_m,pd_energy,pd_comb,snr_db"));
    let side: serde_json::Value =
        serde_json::from_str(&std::fs::read_to_string(dir.path().join("pd.csv.json")).unwrap())
            .unwrap();
    assert_eq!(side["detector"]["false_alarms_per_hour"], 1.0);
    assert_eq!(side["noise"]["model"], "nlnm");
}

/// The detection range against speed (`--speeds`, `--map-csv`, `--map`):
/// at each speed it is the single-speed run's (the same computation through
/// `--speed`), and where V/a leaves the band (Fuchs above 200/156 x 3.9 =
/// 5 m/s) no line lies in it: an empty range, not a failure of the map.
#[test]
fn detection_range_against_speed_is_each_speed_s_own() {
    let dir = tempfile::tempdir().unwrap();
    let run = |extra: &[&str]| {
        let out = succeeds(
            seisig(dir.path())
                .args([
                    "detect",
                    "--vehicle",
                    "leopard1",
                    "--vehicle",
                    "fuchs",
                    "--noise",
                    "nhnm",
                ])
                .args(extra),
        );
        String::from_utf8_lossy(&out.stdout).into_owned()
    };
    run(&["--speeds", "2,5.5", "--map-csv", "r.csv", "--map", "r.png"]);
    let csv = std::fs::read_to_string(dir.path().join("r.csv")).unwrap();
    let rows: Vec<Vec<&str>> = csv
        .lines()
        .skip(1)
        .map(|l| l.split(',').collect())
        .collect();
    assert_eq!(rows.len(), 4, "{csv}");
    let png = std::fs::read(dir.path().join("r.png")).unwrap();
    assert_eq!(&png[1..4], b"PNG");
    // Fuchs at 5.5 m/s: V/a = 220 Hz, above the 200 Hz band.
    let fuchs_fast = rows
        .iter()
        .find(|r| r[0] == "fuchs" && r[2] == "5.5")
        .unwrap();
    assert_eq!(
        fuchs_fast[4..],
        ["", "no_line_in_band", "", "no_line_in_band", "", "", "0"]
    );
    // Each other row equals the single-speed run's summary (to its 0.1 m print).
    let single = run(&["--speed", "2"]);
    for (vehicle, name) in [
        ("leopard1", "Leopard 1 MBT"),
        ("fuchs", "Transportpanzer Fuchs APC"),
    ] {
        let row = rows
            .iter()
            .find(|r| r[0] == vehicle && r[1] == "sand" && r[2] == "2.0")
            .unwrap();
        assert_eq!((row[5], row[7]), ("range", "range"));
        let line = single.lines().find(|l| l.starts_with(name)).unwrap();
        for (value, detector) in [(row[4], "energy detector"), (row[6], "comb detector")] {
            let m: f64 = value.parse().unwrap();
            assert!(line.contains(&format!("{detector} ")), "{line}");
            let printed = format!("{m:.1} m");
            assert!(line.contains(&printed), "{printed} not in {line}");
        }
    }
}

/// `detect --record`: on seeded white noise of the model's level the
/// windows crossing the threshold are as many as the false-alarm rate
/// designs (binomial, within 3.5 standard deviations); on a pass-by 20 m
/// from the path the window of the closest approach (t = 100 m / 3.9 m/s
/// from the record's start) is detected and holds the strongest statistic
/// within 3 s.
#[test]
fn record_mode_detects_the_pass_by_and_no_more_noise_than_designed() {
    use rand::SeedableRng;
    let dir = tempfile::tempdir().unwrap();
    let (fs, level, seconds) = (512.0, 1e-12, 200usize);
    let mut rng = ChaCha8Rng::seed_from_u64(11);
    let noise = white(&mut rng, seconds * fs as usize, fs, level);
    let mut csv = String::from("time_s,velocity_m_s\n");
    for (j, x) in noise.iter().enumerate() {
        csv.push_str(&format!("{},{x:e}\n", j as f64 / fs));
    }
    std::fs::write(dir.path().join("noise.csv"), csv).unwrap();
    let detect = |record: &str, per_hour: &str| {
        succeeds(
            seisig(dir.path())
                .args([
                    "detect",
                    "--vehicle",
                    "leopard1",
                    "--noise",
                    "white:1e-12",
                    "--band",
                    "1:200",
                ])
                .args([
                    "--false-alarms-per-hour",
                    per_hour,
                    "--record",
                    record,
                    "--csv",
                    "w.csv",
                ]),
        );
        let table = std::fs::read_to_string(dir.path().join("w.csv")).unwrap();
        table
            .lines()
            .skip(1)
            .map(|l| {
                l.split(',')
                    .map(|v| v.parse::<f64>().unwrap())
                    .collect::<Vec<f64>>()
            })
            .collect::<Vec<_>>()
    };
    // 180 an hour in 1 s windows: P_fa = 0.05, 10 expected in 200.
    let rows = detect("noise.csv", "180");
    assert_eq!(rows.len(), seconds);
    let alarms = rows.iter().filter(|r| r[4] == 1.0).count() as f64;
    let (mean, sd) = (0.05 * seconds as f64, (0.05 * 0.95 * seconds as f64).sqrt());
    assert!(
        (alarms - mean).abs() < 3.5 * sd,
        "{alarms} false alarms, {mean} ± {sd} designed"
    );
    succeeds(
        seisig(dir.path())
            .args([
                "signal",
                "--vehicle",
                "leopard1",
                "--offset",
                "20",
                "--noise",
                "1e-12",
            ])
            .args(["--seed", "1", "--csv", "pass.csv"]),
    );
    let rows = detect("pass.csv", "1");
    let closest = 100.0 / 3.9;
    let at = rows
        .iter()
        .find(|r| r[0] <= closest && closest < r[1])
        .unwrap();
    assert_eq!((at[4], at[7]), (1.0, 1.0), "{at:?}");
    let strongest = rows.iter().max_by(|a, b| a[2].total_cmp(&b[2])).unwrap();
    assert!(
        (0.5 * (strongest[0] + strongest[1]) - closest).abs() < 3.0,
        "{strongest:?}"
    );
}

/// The comb follows the vehicle's own profile (issue 16's link tables):
/// a Fourier profile with only its third harmonic (c_3 = 1/2, every other
/// c_m = 0) puts the comb on 3 f_tr alone; a finely tabulated half-sine
/// keeps the half-sine's lines (n = 1 and even: a table sampled uniformly
/// and symmetrically under a half-period shift has no odd lines below its
/// node count, PHYSICS.md's half-sine series).
#[test]
fn the_comb_takes_the_lines_the_profile_excites() {
    use seisig::model::link_profile::{FourierSeries, LinkTable};
    use seisig::model::track_input::ProfileShape;
    let sp = spec(1.0, 1024.0, 1.0, 100.0, 1.0);
    let third = FourierSeries::from_cos_sin(0.0, &[0.0, 0.0, 1.0], &[], ["m", "c", "s"]).unwrap();
    assert_eq!(sp.comb_bins_for(10.0, &ProfileShape::Fourier(third)), [30]);
    let n = 1000;
    let phase: Vec<f64> = (0..n).map(|j| j as f64 / n as f64).collect();
    let height: Vec<f64> = phase.iter().map(|&u| (TAU * u).sin().max(0.0)).collect();
    let table = LinkTable::new(&phase, &height, "phase", "heights_m").unwrap();
    assert_eq!(
        sp.comb_bins_for(10.0, &ProfileShape::Table(table)),
        sp.comb_bins(10.0)
    );
    assert_eq!(sp.comb_bins(10.0), [10, 20, 40, 60, 80, 100]);
}

/// `detect` on the example link table (a flat link with a dip at the gap:
/// odd lines of its own) puts its comb on the odd lines too.
#[test]
fn detect_puts_a_link_tables_comb_on_its_odd_lines() {
    let dir = tempfile::tempdir().unwrap();
    let links = concat!(env!("CARGO_MANIFEST_DIR"), "/examples/leopard1_links.toml");
    succeeds(seisig(dir.path()).args([
        "detect",
        "--vehicle",
        links,
        "--noise",
        "white:1e-12",
        "--band",
        "1:100",
        "--csv",
        "pd.csv",
    ]));
    let side: serde_json::Value =
        serde_json::from_str(&std::fs::read_to_string(dir.path().join("pd.csv.json")).unwrap())
            .unwrap();
    let text = side.to_string();
    let f_tr = 3.9 / 0.169;
    let lines: Vec<f64> = find_comb_lines(&side);
    assert!(!lines.is_empty(), "{text}");
    for m in [1.0, 2.0, 3.0, 4.0] {
        let df = lines
            .iter()
            .map(|l| (l - m * f_tr).abs())
            .fold(f64::MAX, f64::min);
        assert!(df < 1.0, "no comb line near {m} x f_tr in {lines:?}");
    }
}

/// Every number under a "comb_lines_hz" key anywhere in `v`.
fn find_comb_lines(v: &serde_json::Value) -> Vec<f64> {
    match v {
        serde_json::Value::Object(m) => m
            .iter()
            .flat_map(|(k, x)| match (k.as_str(), x) {
                ("comb_lines_hz", serde_json::Value::Array(a)) => {
                    a.iter().filter_map(|y| y.as_f64()).collect()
                }
                _ => find_comb_lines(x),
            })
            .collect(),
        serde_json::Value::Array(a) => a.iter().flat_map(find_comb_lines).collect(),
        _ => vec![],
    }
}
