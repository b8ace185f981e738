//! Terrain roughness (issue 16): the expected PSD against an independent
//! product of the paper's stages, seeded realisations against the expected
//! PSD, the wheelbase and tyre filters' zeros, and the binary's outputs
//! (the default outputs stay as they are: every other test checks them).

use std::f64::consts::{PI, TAU};

use seisig::model::roughness::{
    left_right_factor, tyre_filter_power, wheelbase_filter, IsoClass, Roughness,
};
use seisig::model::{Grid, RayleighGreen};
use seisig::signal::{self, Record, Taper, Unit};

use crate::reference::{paper_case, run_ok};

/// E|v|² = |G|² |F_t/z|² |Σ e^{−iωE_1n/V}|² G_d(f/V)/V, each factor from
/// its own stage (Eq 11's pointwise form, Eq 7, Eq 10's direct sum) and
/// the ISO law written out: equal to the library's PSD to 1e-9.
#[test]
fn expected_psd_is_the_product_of_the_stages() {
    for vehicle in ["leopard1", "fuchs"] {
        let sc = paper_case(vehicle);
        let psd = Roughness::iso(IsoClass::C).velocity_psd(&sc);
        let green = RayleighGreen::new(sc.ground(), sc.rayleigh);
        let v = sc.vehicle.speed_m_s();
        for k in [1usize, 37, 153, 231, 560, 1560, 1999] {
            let f = k as f64 * sc.grid.df_hz();
            let w = TAU * f;
            let g_d = 256e-6 * (f / v / 0.1).powi(-2);
            let expect = green.velocity_per_force(w, sc.range_m).norm_sqr()
                * sc.vehicle.wheel().axle_force_per_input(w).norm_sqr()
                * sc.vehicle.axles().phase_sum(w, v).norm_sqr()
                * g_d
                / v;
            assert!(
                (psd[k] - expect).abs() <= 1e-9 * expect,
                "{vehicle} {f} Hz: {} vs {expect}",
                psd[k]
            );
        }
        assert_eq!(psd[0], 0.0);
    }
}

/// The mean of 48 seeded realisations' Welch PSDs (16 s at 1 kHz, Hann
/// segments of 2 s, 50% overlap) equals the expected PSD on every band of
/// three wheelbase harmonics from 2.9 to 179 Hz within four standard errors of the mean (taken
/// from the seeds' spread) plus 2% for the Hann smoothing across a band's
/// edges. Leopard 1's PSD is a few Dirichlet peaks per band (its seven
/// axles), so a band holds few independent bins: its standard error is
/// some 2-3%, the Fuchs' 1-2%.
#[test]
fn mean_of_seeded_welch_psds_is_the_expected_psd() {
    for (vehicle, class) in [("leopard1", IsoClass::C), ("fuchs", IsoClass::A)] {
        let sc = paper_case(vehicle);
        let rough = Roughness::iso(class);
        let (fs, n, seg) = (1000.0, 16_000, 2000);
        let seeds = 48;
        let df = fs / seg as f64;
        // Edges halfway between Leopard 1's wheelbase harmonics k V/E12,
        // where its PSD is near its minima: three harmonics per band.
        let f_wb = 3.9 / 0.665;
        let bands: Vec<(f64, f64)> = (0..10)
            .map(|b| ((0.5 + 3.0 * b as f64) * f_wb, (3.5 + 3.0 * b as f64) * f_wb))
            .collect();
        let in_band = |k: usize, (lo, hi): (f64, f64)| {
            let f = k as f64 * df;
            f >= lo && f < hi
        };
        // Per seed, the Welch PSD summed over each band.
        let mut per_seed = vec![Vec::new(); bands.len()];
        for seed in 0..seeds {
            let samples = rough.record(&sc, n, fs, seed, None).unwrap();
            let r = Record {
                sample_rate_hz: fs,
                start_s: -8.0,
                samples,
                unit: Unit::VelocityMS,
            };
            let p = signal::welch(&r, seg, 0.5, Taper::Hann, true).unwrap();
            for (j, &band) in bands.iter().enumerate() {
                let sum: f64 = (0..p.psd.len())
                    .filter(|&k| in_band(k, band))
                    .map(|k| p.psd[k])
                    .sum();
                per_seed[j].push(sum);
            }
        }
        let mut grid_sc = sc.clone();
        grid_sc.grid = Grid::new(0.5, df, 250.0).unwrap();
        let expect = rough.velocity_psd(&grid_sc);
        for (j, &band) in bands.iter().enumerate() {
            let b: f64 = (0..expect.len())
                .filter(|&k| in_band(k, band))
                .map(|k| expect[k])
                .sum();
            let x = &per_seed[j];
            let mean = x.iter().sum::<f64>() / x.len() as f64;
            let var = x.iter().map(|v| (v - mean).powi(2)).sum::<f64>() / (x.len() - 1) as f64;
            let se = (var / x.len() as f64).sqrt() / b;
            let dev = (mean / b - 1.0).abs();
            eprintln!(
                "{vehicle} {band:?} Hz: mean/expected {:.4}, standard error {se:.4}",
                mean / b
            );
            assert!(
                dev < 4.0 * se + 0.02 && se < 0.05,
                "{vehicle} {band:?} Hz: {mean} vs {b} (standard error {se})"
            );
        }
    }
}

/// The realisation is reproducible from its seed and changes with it.
#[test]
fn realisations_follow_the_seed() {
    let sc = paper_case("fuchs");
    let rough = Roughness::iso(IsoClass::B);
    let a = rough.record(&sc, 4000, 1000.0, 7, None).unwrap();
    let b = rough.record(&sc, 4000, 1000.0, 7, None).unwrap();
    let c = rough.record(&sc, 4000, 1000.0, 8, None).unwrap();
    assert_eq!(a, b);
    assert_ne!(a, c);
}

/// Two equal axles at spacing E: |1 + e^{−iωE/V}|² = 4 cos²(πfE/V), zero at
/// f = (2k + 1) V/(2E) (here V = 3.9 m/s, E = 1.95 m: 1, 3, 5, … Hz), 4 at
/// f = kV/E; and the expected PSD of such a vehicle vanishes there.
#[test]
fn wheelbase_filter_zeros_fall_at_odd_half_harmonics() {
    let axles = seisig::model::Axles::from_spacings(&[1.95]).unwrap();
    let (v, e) = (3.9, 1.95);
    for k in 0..10 {
        let f0 = (2 * k + 1) as f64 * v / (2.0 * e);
        assert!(wheelbase_filter(&axles, f0, v) < 1e-24, "{f0} Hz");
        let f = k as f64 * v / e;
        assert!((wheelbase_filter(&axles, f, v) - 4.0).abs() < 1e-12);
        let x = 0.37 + k as f64;
        let cos2 = 4.0 * (PI * x * e / v).cos().powi(2);
        assert!((wheelbase_filter(&axles, x, v) - cos2).abs() < 1e-12);
    }
    let mut sc = paper_case("fuchs");
    sc.vehicle = sc.vehicle.clone().with_axles(axles);
    let psd = Roughness::iso(IsoClass::D).velocity_psd(&sc);
    let max = psd.iter().cloned().fold(0.0, f64::max);
    for k in 0..20 {
        let bin = ((2 * k + 1) as f64 / sc.grid.df_hz()).round() as usize;
        assert!(psd[bin] < 1e-20 * max, "{} Hz", bin as f64 * 0.1);
    }
}

/// The tyre filter in the pipeline: with contact length L the expected PSD
/// is the point contact's times sinc²(πfL/V): unchanged at low frequency,
/// zero at f = mV/L (L = 0.39 m at 3.9 m/s: 10, 20, 30 Hz).
#[test]
fn tyre_filter_in_the_pipeline() {
    let sc = paper_case("fuchs");
    let mut soft = sc.clone();
    soft.vehicle = soft
        .vehicle
        .clone()
        .with_contact_length(Some(0.39))
        .unwrap();
    let rough = Roughness::iso(IsoClass::C);
    let (point, tyre) = (rough.velocity_psd(&sc), rough.velocity_psd(&soft));
    for m in 1..=3 {
        let k = 100 * m;
        assert!(tyre[k] < 1e-25 * point[k], "{} Hz", m * 10);
    }
    let k = 2; // 0.2 Hz: n L = 0.02
    assert!((tyre[k] / point[k] - 1.0).abs() < 2e-3);
    for k in [37usize, 155, 777] {
        let f = k as f64 * 0.1;
        let expect = point[k] * tyre_filter_power(f / 3.9, Some(0.39));
        assert!((tyre[k] - expect).abs() <= 1e-12 * point[k]);
    }
    assert!(seisig::model::Vehicle::clone(&sc.vehicle)
        .with_contact_length(Some(-1.0))
        .is_err());
}

/// Independent left and right tracks (c = 0) halve the expected PSD (the
/// two wheels' forces add in power), c = 1 keeps it.
#[test]
fn coherence_scales_the_power() {
    let sc = paper_case("leopard1");
    let one = Roughness::iso(IsoClass::C).velocity_psd(&sc);
    let zero = Roughness::iso(IsoClass::C)
        .with_coherence(0.0)
        .unwrap()
        .velocity_psd(&sc);
    for k in [50usize, 231, 900] {
        assert!((zero[k] / one[k] - 0.5).abs() < 1e-12);
    }
    assert_eq!(left_right_factor(0.4), 0.7);
}

/// `spectrum --roughness C`: the five columns of the paper's spectrum, the
/// same values as without roughness, and four PSD columns after them;
/// the summary compares roughness and track line.
#[test]
fn spectrum_with_roughness_adds_columns_and_keeps_the_paper() {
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
            "leopard1",
            "--roughness",
            "C",
            "--csv",
            "rough.csv",
            "--png",
            "rough.png",
        ],
    );
    assert!(
        text.contains("terrain roughness: ISO 8608 class C")
            && text.contains("at the track line")
            && text.contains("ratio"),
        "{text}"
    );
    let plain = std::fs::read_to_string(dir.path().join("plain.csv")).unwrap();
    let rough = std::fs::read_to_string(dir.path().join("rough.csv")).unwrap();
    let header = rough.lines().next().unwrap();
    assert_eq!(
        header,
        format!(
            "{},track_velocity_psd_m2_s2_per_hz,roughness_input_psd_m2_per_hz,\
             roughness_velocity_psd_m2_s2_per_hz,total_velocity_psd_m2_s2_per_hz",
            plain.lines().next().unwrap()
        )
    );
    for (p, r) in plain.lines().zip(rough.lines()).skip(1) {
        assert!(r.starts_with(&format!("{p},")), "{p} vs {r}");
        let x: Vec<f64> = r.split(',').map(|v| v.parse().unwrap()).collect();
        assert!((x[5] + x[7] - x[8]).abs() <= 1e-12 * x[8].max(1e-300));
    }
    assert!(
        std::fs::metadata(dir.path().join("rough.png"))
            .unwrap()
            .len()
            > 1000
    );
    let json = run_ok(
        dir.path(),
        &[
            "spectrum",
            "--vehicle",
            "leopard1",
            "--roughness",
            "C",
            "--json",
            "--csv",
            "j.csv",
        ],
    );
    let v: serde_json::Value = serde_json::from_str(&json).unwrap();
    let ratio = v["roughness"]["psd_ratio_at_line"].as_f64().unwrap();
    assert!(ratio > 0.0 && ratio < 1.0, "{ratio}");
    let plain_json = run_ok(
        dir.path(),
        &[
            "spectrum",
            "--vehicle",
            "leopard1",
            "--json",
            "--csv",
            "k.csv",
        ],
    );
    assert!(!plain_json.contains("roughness"));
}

/// A ground file's `[roughness]` table, a PSD table beside it (relative
/// to the ground file) equal to class B at its rows, gives the class's
/// expected PSD; `--roughness none` turns it off.
#[test]
fn ground_file_roughness_table() {
    let dir = tempfile::tempdir().unwrap();
    let sand = seisig::config::BUILTIN_GROUNDS[0].1;
    let rows: String = [0.01, 0.1, 1.0, 10.0, 100.0]
        .iter()
        .map(|n: &f64| format!("{n},{:e}\n", 64e-6 * (n / 0.1).powi(-2)))
        .collect();
    std::fs::create_dir(dir.path().join("site")).unwrap();
    std::fs::write(
        dir.path().join("site/psd.csv"),
        format!("spatial_frequency_cycles_per_m,psd_m3\n{rows}"),
    )
    .unwrap();
    std::fs::write(
        dir.path().join("site/g.toml"),
        format!("{sand}\n[roughness]\npsd_csv = \"psd.csv\"\n"),
    )
    .unwrap();
    std::fs::write(
        dir.path().join("site/b.toml"),
        format!("{sand}\n[roughness]\nclass = \"B\"\ncoherence = 0.5\n"),
    )
    .unwrap();
    let col = |name: &str| -> Vec<f64> {
        let text = std::fs::read_to_string(dir.path().join(name)).unwrap();
        text.lines()
            .skip(1)
            .map(|l| l.split(',').nth(7).unwrap().parse().unwrap())
            .collect()
    };
    run_ok(
        dir.path(),
        &[
            "spectrum",
            "--vehicle",
            "fuchs",
            "--ground",
            "site/g.toml",
            "--csv",
            "t.csv",
        ],
    );
    run_ok(
        dir.path(),
        &[
            "spectrum",
            "--vehicle",
            "fuchs",
            "--roughness",
            "B",
            "--csv",
            "b.csv",
        ],
    );
    run_ok(
        dir.path(),
        &[
            "spectrum",
            "--vehicle",
            "fuchs",
            "--ground",
            "site/b.toml",
            "--csv",
            "h.csv",
        ],
    );
    let (t, b, h) = (col("t.csv"), col("b.csv"), col("h.csv"));
    for k in 1..t.len() {
        assert!((t[k] - b[k]).abs() <= 1e-9 * b[k], "bin {k}");
        assert!((h[k] - 0.75 * b[k]).abs() <= 1e-12 * b[k], "bin {k}");
    }
    let text = run_ok(
        dir.path(),
        &[
            "spectrum",
            "--vehicle",
            "fuchs",
            "--ground",
            "site/g.toml",
            "--roughness",
            "none",
            "--csv",
            "n.csv",
        ],
    );
    assert!(!text.contains("roughness"));
}

/// `signal --roughness`: seeded, reproducible, the deterministic record
/// plus the realisation (rms adds in power on a long record); a measured
/// profile too.
#[test]
fn signal_with_roughness() {
    let dir = tempfile::tempdir().unwrap();
    let args = |seed: &'static str, out: &'static str| {
        vec![
            "signal",
            "--vehicle",
            "fuchs",
            "--duration",
            "4",
            "--sample-rate",
            "1000",
            "--roughness",
            "C",
            "--seed",
            seed,
            "--csv",
            out,
        ]
    };
    let text = run_ok(dir.path(), &args("5", "a.csv"));
    assert!(text.contains("terrain roughness: ISO 8608 class C") && text.contains("seed 5"));
    run_ok(dir.path(), &args("5", "b.csv"));
    run_ok(dir.path(), &args("6", "c.csv"));
    let read = |n: &str| std::fs::read(dir.path().join(n)).unwrap();
    assert_eq!(read("a.csv"), read("b.csv"));
    assert_ne!(read("a.csv"), read("c.csv"));
    // A measured profile: a sine of 1 mm at 2 m wavelength, 40 m long.
    let rows: String = (0..4001)
        .map(|j| {
            let x = j as f64 * 0.01;
            format!("{x},{:e}\n", 1e-3 * (TAU * x / 2.0).sin())
        })
        .collect();
    std::fs::write(
        dir.path().join("p.csv"),
        format!("position_m,height_m\n{rows}"),
    )
    .unwrap();
    let text = run_ok(
        dir.path(),
        &[
            "signal",
            "--vehicle",
            "fuchs",
            "--duration",
            "4",
            "--sample-rate",
            "1000",
            "--roughness",
            "p.csv",
            "--csv",
            "p_out.csv",
        ],
    );
    assert!(text.contains("measured profile of 4001 points"), "{text}");
}

/// A pass-by over rough terrain: with no roughness it is the plain
/// pass-by (to rounding); with class C its roughness part (the difference)
/// has, over 2 s around the closest approach at 20 m and 8 seeds, the rms
/// of the stationary expected PSD at 20 m within 20% (the PSD is a few
/// narrow peaks near the wheel hop: one seed's 2 s scatter by some 30%,
/// eight seeds' by some 10%, in mean square).
#[test]
fn pass_by_over_rough_terrain() {
    let sc = paper_case("leopard1");
    let pass = signal::PassBy::new(20.0, -50.0, 50.0).unwrap();
    let plain = signal::pass_by(&sc, &pass, 1000.0).unwrap();
    // Equal to rounding (to 1e-12 of the peak): bit for bit when run alone
    // and across processes, but once, under the whole suite's load, not.
    let none = signal::pass_by_over(&sc, &pass, 1000.0, None).unwrap();
    assert_eq!(plain.samples.len(), none.samples.len());
    let peak = plain.samples.iter().fold(0.0_f64, |m, x| m.max(x.abs()));
    let worst = plain
        .samples
        .iter()
        .zip(&none.samples)
        .fold(0.0_f64, |m, (a, b)| m.max((a - b).abs()));
    assert!(worst <= 1e-12 * peak, "{worst:e} of a peak {peak:e}");
    let rough = Roughness::iso(IsoClass::C);
    let mut at20 = sc.clone();
    at20.range_m = 20.0;
    let expect = (rough.velocity_psd(&at20).iter().sum::<f64>() * at20.grid.df_hz()).sqrt();
    let seeds = 8;
    let mut ms = 0.0;
    for seed in 0..seeds {
        let r = signal::pass_by_over(&sc, &pass, 1000.0, Some((&rough, seed))).unwrap();
        let (a, b) = (12_300, 14_300);
        ms += (a..b)
            .map(|j| (r.samples[j] - plain.samples[j]).powi(2))
            .sum::<f64>()
            / (b - a) as f64
            / seeds as f64;
    }
    assert!(
        (ms.sqrt() / expect - 1.0).abs() < 0.2,
        "{} vs {expect}",
        ms.sqrt()
    );
}
