//! Benchmarks of the pipeline (divan). Run with `cargo bench`; the figures
//! are recorded in README.md's performance section.

use seisig::figures::paper_scenario;
use seisig::model::pipeline::Transform;
use seisig::model::track_input::{FftTransform, TrackInput};

fn main() {
    divan::main();
}

/// One spectrum, 0-200 Hz at 0.1 Hz, T = 0.5 s, all stages, Eq 2 by FFT.
#[divan::bench(args = ["leopard1", "fuchs"])]
fn spectrum_fft(bencher: divan::Bencher, vehicle: &str) {
    let (sc, _) = paper_scenario(vehicle).unwrap();
    bencher.bench(|| divan::black_box(&sc).compute().unwrap().velocity.len());
}

/// The same through the closed form of Eq 2 (geometric series).
#[divan::bench(args = ["leopard1", "fuchs"])]
fn spectrum_exact(bencher: divan::Bencher, vehicle: &str) {
    let (mut sc, _) = paper_scenario(vehicle).unwrap();
    sc.transform = Transform::Exact;
    bencher.bench(|| divan::black_box(&sc).compute().unwrap().velocity.len());
}

/// Eq 2 alone by FFT with the plan made once.
#[divan::bench(args = ["leopard1", "fuchs"])]
fn track_input_fft(bencher: divan::Bencher, vehicle: &str) {
    let (sc, _) = paper_scenario(vehicle).unwrap();
    let (plan, _) = sc.sampling_plan().unwrap();
    let mut fft = FftTransform::new(plan);
    let track = TrackInput::new(
        sc.vehicle.profile(),
        sc.vehicle.speed_m_s(),
        sc.grid.window_s(),
    )
    .unwrap();
    bencher.bench_local(|| fft.transform(divan::black_box(&track), 2001).len());
}

/// Eq 2 alone in closed form.
#[divan::bench(args = ["leopard1", "fuchs"])]
fn track_input_exact(bencher: divan::Bencher, vehicle: &str) {
    let (sc, _) = paper_scenario(vehicle).unwrap();
    let track = TrackInput::new(
        sc.vehicle.profile(),
        sc.vehicle.speed_m_s(),
        sc.grid.window_s(),
    )
    .unwrap();
    bencher.bench(|| divan::black_box(&track).transform_grid(0.1, 2001).len());
}

/// Peak finding and labelling on one velocity spectrum (2001 bins).
#[divan::bench]
fn peaks_of_one_spectrum(bencher: divan::Bencher) {
    let (sc, _) = paper_scenario("leopard1").unwrap();
    let s = sc.compute().unwrap();
    let v = seisig::model::Spectrum::magnitudes(&s.velocity);
    let ex = seisig::peaks::Explainers::for_vehicle(&sc.vehicle, 0.5, 0.1, 200.0);
    bencher.bench(|| {
        seisig::peaks::principal_peaks(&s.frequency_hz, divan::black_box(&v), &ex, 5).len()
    });
}

/// A 1,000-speed sweep of Leopard 1 (1 to 15 m/s), peaks only, on 2 threads.
#[divan::bench(sample_count = 20)]
fn sweep_1000_speeds_peaks_only(bencher: divan::Bencher) {
    use rayon::prelude::*;
    let (mut base, _) = paper_scenario("leopard1").unwrap();
    base.transform = seisig::sweep::DEFAULT_TRANSFORM;
    let speeds: Vec<f64> = (0..1000).map(|i| 1.0 + 14.0 * i as f64 / 999.0).collect();
    let cases = seisig::sweep::cases(&speeds, &[11.8], &[0.05], seisig::sweep::Shard::ALL);
    let pool = rayon::ThreadPoolBuilder::new()
        .num_threads(2)
        .build()
        .unwrap();
    bencher.bench(|| {
        let fixed = base.fixed_stages();
        pool.install(|| {
            // As `seisig sweep` groups them: LANES speeds at a time (one
            // range and loss factor here), computed together where the
            // processor has AVX2.
            cases
                .par_chunks(seisig::sweep::LANES)
                .map_init(seisig::sweep::Scratch::default, |scratch, c| {
                    seisig::sweep::run_cases_with(&base, c, Some(&fixed), 5, false, scratch)
                        .into_iter()
                        .map(|o| o.unwrap().peaks.len())
                        .sum::<usize>()
                })
                .sum::<usize>()
        })
    });
}

/// One case of that sweep on one thread (speed-independent stages given).
#[divan::bench]
fn sweep_one_case(bencher: divan::Bencher) {
    let (mut base, _) = paper_scenario("leopard1").unwrap();
    base.transform = seisig::sweep::DEFAULT_TRANSFORM;
    let cases = seisig::sweep::cases(&[7.3], &[11.8], &[0.05], seisig::sweep::Shard::ALL);
    let fixed = base.fixed_stages();
    // The thread's buffers, reused from case to case as the sweep does.
    let mut scratch = seisig::sweep::Scratch::default();
    bencher.bench_local(|| {
        seisig::sweep::run_case_with(&base, &cases[0], Some(&fixed), 5, false, &mut scratch)
            .unwrap()
            .peaks
            .len()
    });
}

/// Four cases of that sweep at once on one thread (7.3 to 7.3 + 3 × 0.014
/// m/s, one per lane of a vector where the processor has AVX2): divide by 4
/// for a case.
#[divan::bench]
fn sweep_four_cases(bencher: divan::Bencher) {
    let (mut base, _) = paper_scenario("leopard1").unwrap();
    base.transform = seisig::sweep::DEFAULT_TRANSFORM;
    let speeds = [7.3, 7.314, 7.328, 7.342];
    let cases = seisig::sweep::cases(&speeds, &[11.8], &[0.05], seisig::sweep::Shard::ALL);
    let fixed = base.fixed_stages();
    let mut scratch = seisig::sweep::Scratch::default();
    bencher.bench_local(|| {
        let outcomes =
            seisig::sweep::run_cases_with(&base, &cases, Some(&fixed), 5, false, &mut scratch);
        let mut peaks = 0;
        for o in outcomes {
            // As the sweep's workers do: |v_z| back to the thread's buffers.
            let o = o.unwrap();
            peaks += o.peaks.len();
            scratch.recycle(o.velocity);
        }
        peaks
    });
}

/// The arithmetic floor of a sweep case (docs/performance.md derives it):
/// per bin of one speed, the closed form of Eq 2 as the half-period series
/// (Ω/q times e^{−iω(j0+j1)P/4} sin(MωP/4)/sin(ωP/4), q = Ω² − ω², one
/// division), the 7-axle phasor sum of Eq 10, one product with the
/// speed-independent stages (quarter car times Green's function,
/// precomputed as one vector) and a modulus, every phasor advanced by one
/// complex product, none re-anchored, no branch, no window-edge terms, no
/// check: about 12 complex multiplies and one division a bin, 2001 bins,
/// one thread. Not a usable spectrum (a lower bound).
#[divan::bench]
fn sweep_floor(bencher: divan::Bencher) {
    use num_complex::Complex64;
    use std::f64::consts::TAU;
    let (base, _) = paper_scenario("leopard1").unwrap();
    let fixed = base.fixed_stages();
    let transfer: Vec<Complex64> = fixed
        .axle_force_per_input
        .iter()
        .zip(&fixed.green)
        .map(|(h, g)| h * g)
        .collect();
    let positions: Vec<f64> = base.vehicle.axles().positions_m().to_vec();
    assert_eq!(positions.len(), 7);
    let pitch = base.vehicle.profile().pitch_m();
    let z_max = base.vehicle.profile().height_m();
    let d_omega = TAU * 0.1;
    let mut out = vec![0.0f64; transfer.len()];
    bencher.bench_local(|| {
        let speed: f64 = divan::black_box(7.3);
        let period = pitch / speed;
        let big_omega = TAU / period;
        let m = 2.0 * (10.0 / period).floor();
        let e = |c: f64| Complex64::from_polar(1.0, c * d_omega);
        let (s_centre, s_quarter, s_m) = (e(-0.1), e(-0.25 * period), e(-0.25 * m * period));
        let mut steps = [Complex64::new(1.0, 0.0); 7];
        for (s, x) in steps.iter_mut().zip(&positions) {
            *s = e(-x / speed);
        }
        let one = Complex64::new(1.0, 0.0);
        let (mut centre, mut quarter, mut m_quarter) = (one, e(0.37), e(0.21));
        let mut axle = [one; 7];
        let mut omega = 0.0;
        for (o, t) in out.iter_mut().zip(&transfer) {
            let q = (big_omega - omega) * (big_omega + omega);
            let g = z_max * big_omega * m_quarter.im / (q * quarter.im);
            let z = centre * g;
            let mut sum = Complex64::new(0.0, 0.0);
            for (p, s) in axle.iter_mut().zip(&steps) {
                sum += *p;
                *p *= s;
            }
            let v = z * sum * t;
            *o = (v.re * v.re + v.im * v.im).sqrt();
            centre *= s_centre;
            quarter *= s_quarter;
            m_quarter *= s_m;
            omega += d_omega;
        }
        divan::black_box(&out);
    });
}

/// A 60 s pass-by of Leopard 1 (3.9 m/s, 20 m from the path, x = -117 to
/// 117 m) at 2 kHz.
#[divan::bench(sample_count = 10)]
fn pass_by_60_s(bencher: divan::Bencher) {
    let (sc, _) = paper_scenario("leopard1").unwrap();
    let pass = seisig::signal::PassBy::new(20.0, -117.0, 117.0).unwrap();
    bencher.bench(|| {
        seisig::signal::pass_by(&sc, &pass, 2000.0)
            .unwrap()
            .samples
            .len()
    });
}

/// The same geometry for 20 s (x = -39 to 39 m), with Eq 11 and with the
/// half space's full wave field (`signal --offset 20 --green full`).
#[divan::bench(args = ["rayleigh", "full"], sample_count = 3)]
fn pass_by_20_s(bencher: divan::Bencher, green: &str) {
    let (mut sc, _) = paper_scenario("leopard1").unwrap();
    if green == "full" {
        sc.green = seisig::model::pipeline::GreenFunction::Full;
    }
    let pass = seisig::signal::PassBy::new(20.0, -39.0, 39.0).unwrap();
    bencher.bench(|| {
        seisig::signal::pass_by(&sc, &pass, 2000.0)
            .unwrap()
            .samples
            .len()
    });
}

/// The full-wave Green's function v_z/F, 0-200 Hz at 0.1 Hz (2001 bins, as
/// `spectrum --green full` computes it: adaptive sampling on all cores), for
/// the sand half space and for the two layered test grounds, at the paper's
/// 11.8 m and at 100 m.
#[divan::bench(
    args = ["sand@11.8", "sand@100", "soft_layer@11.8", "three_layers@11.8", "three_layers@100"],
    sample_count = 5
)]
fn full_wave_green_2001_bins(bencher: divan::Bencher, case: &str) {
    let (name, range) = case.split_once('@').unwrap();
    let file = match name {
        "sand" => "sand".to_string(),
        other => format!("{}/tests/data/{other}.toml", env!("CARGO_MANIFEST_DIR")),
    };
    let ground = seisig::config::load_ground(&file).unwrap().0.layered();
    let r: f64 = range.parse().unwrap();
    bencher.bench(|| {
        ground
            .velocity_per_force_grid(std::f64::consts::TAU * 0.1, 2001, divan::black_box(r))
            .len()
    });
}

/// `detect`'s map for one vehicle: P_d of both detectors at 200 log-spaced
/// ranges (5 m to 5 km) for each of 100 speeds (1 to 15 m/s), against
/// Peterson's NHNM with the command's defaults (1 s windows at 1024 Hz,
/// 1-200 Hz, 1 false alarm an hour). Issue target: under 1 s.
#[divan::bench(sample_count = 3)]
fn detect_map_100_speeds_200_ranges(bencher: divan::Bencher) {
    use seisig::detect::{predict, Detector, DetectorSpec, NoiseModel, Peterson};
    let (sc, _) = paper_scenario("leopard1").unwrap();
    let spec = DetectorSpec {
        window_s: 1.0,
        sample_rate_hz: 1024.0,
        band_lo_hz: 1.0,
        band_hi_hz: 200.0,
        false_alarms_per_hour: 1.0,
    };
    let noise = NoiseModel::Peterson {
        model: Peterson::Nhnm,
    };
    let ranges: Vec<f64> = (0..200)
        .map(|i| 5.0 * 1000f64.powf(i as f64 / 199.0))
        .collect();
    bencher.bench(|| {
        let mut cells = 0;
        for j in 0..100 {
            let speed = 1.0 + 14.0 * j as f64 / 99.0;
            let mut at = sc.clone();
            at.vehicle = at.vehicle.with_speed(speed).unwrap();
            let det = Detector::new(spec, &noise, None, at.vehicle.track_hz()).unwrap();
            for &rho in &ranges {
                divan::black_box(predict(&at, rho, &det, None).unwrap());
                cells += 1;
            }
        }
        cells
    });
}

/// `seisig identify` on a 60 s record at 2 kHz: the Leopard 1 pass-by of
/// `pass_by_60_s` with seeded white noise (1e-14 (m/s)²/Hz), ranked
/// against the built-in library (issue 15: under 1 s); `path`: the
/// default steps 4-4c ("track"), with the record-level refinement of step
/// 4d ("coherent"), or with step 4e's layout fit ("layout"); or the
/// default path on the same pass by the heavy tracked test vehicle
/// (tests/data/vehicles, seven unevenly spaced axles, 4 m/s: step 4e's
/// free layout, searched again from the ladder's two rungs) ("heavy"),
/// or by the Fuchs (its tyre tread: step 4f's burst fit) ("fuchs").
#[divan::bench(
    sample_count = 5,
    args = ["track", "coherent", "layout", "heavy", "fuchs"]
)]
fn identify_60_s_at_2_khz(bencher: divan::Bencher, path: &str) {
    let vehicle = match path {
        "heavy" => "tests/data/vehicles/heavy_tracked.toml",
        "fuchs" => "fuchs",
        _ => "leopard1",
    };
    let (sc, _) = paper_scenario(vehicle).unwrap();
    let pass = seisig::signal::PassBy::new(20.0, -117.0, 117.0).unwrap();
    let mut r = seisig::signal::pass_by(&sc, &pass, 2000.0).unwrap();
    r.samples.truncate(120_000);
    seisig::signal::add_noise(&mut r, 1e-14, 1).unwrap();
    let opts = seisig::identify::Options {
        rayleigh_speed_m_s: sc.ground().wave_speeds(sc.rayleigh).c_r,
        site: sc.site.clone(),
        library: ["leopard1", "fuchs"]
            .iter()
            .map(|n| (n.to_string(), seisig::load_vehicle(n).unwrap().0))
            .collect(),
        coherent: path == "coherent",
        layout: matches!(path, "layout" | "heavy" | "fuchs"),
        // The default path (`seisig identify`): steps 4e and 4f.
        wheeled: matches!(path, "layout" | "heavy" | "fuchs"),
    };
    bencher.bench(|| {
        seisig::identify::identify(divan::black_box(&r), &opts)
            .unwrap()
            .detected
    });
}
