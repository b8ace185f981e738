//! What the paper states about its figures (Section 2.2 and 3.2), and the
//! FFT path against the closed form of Eq 2 (PHYSICS.md).

use std::f64::consts::TAU;

use seisig::model::pipeline::Transform;
use seisig::model::track_input::{Profile, ProfileShape, TrackInput};

use crate::reference::*;

/// Eq 2 by FFT agrees with the closed form to 0.1% of the spectrum's
/// maximum at every bin 0-200 Hz, for both built-in vehicles, with the
/// automatic sample rate.
#[test]
fn fft_matches_closed_form_for_builtin_vehicles() {
    for name in ["leopard1", "fuchs"] {
        let mut sc = paper_case(name);
        // The paper's case computes Eq 2 in closed form: ask for the FFT.
        sc.transform = Transform::Fft;
        let s = sc.compute().unwrap();
        let track = TrackInput::new(
            sc.vehicle.profile(),
            sc.vehicle.speed_m_s(),
            sc.grid.window_s(),
        )
        .unwrap();
        let exact: Vec<_> = s
            .frequency_hz
            .iter()
            .map(|f| track.transform_exact(TAU * f))
            .collect();
        let max = mag(&exact).into_iter().fold(0.0, f64::max);
        let worst = s
            .track_input
            .iter()
            .zip(&exact)
            .map(|(fft, ex)| (fft - ex).norm())
            .fold(0.0, f64::max);
        eprintln!(
            "observed: {name}: FFT within {:.2e} of the maximum",
            worst / max
        );
        for (k, (fft, ex)) in s.track_input.iter().zip(&exact).enumerate() {
            let err = (fft - ex).norm();
            assert!(
                err <= FFT_REL_TOL * max,
                "{name}: bin {k} ({} Hz): |error| {err:e} vs max {max:e}",
                s.frequency_hz[k]
            );
        }
    }
}

/// Too coarse a sample rate fails that bar: the check has teeth.
#[test]
fn coarse_sampling_is_detectably_wrong() {
    let mut sc = paper_case("fuchs");
    sc.transform = Transform::Fft;
    sc.grid = sc.grid.with_sample_rate(Some(1000.0)).unwrap();
    let s = sc.compute().unwrap();
    assert!(
        !s.notes.is_empty(),
        "a rate below the automatic one is noted"
    );
    let track = TrackInput::new(
        sc.vehicle.profile(),
        sc.vehicle.speed_m_s(),
        sc.grid.window_s(),
    )
    .unwrap();
    let worst = s
        .frequency_hz
        .iter()
        .zip(&s.track_input)
        .map(|(f, x)| (x - track.transform_exact(TAU * f)).norm())
        .fold(0.0, f64::max);
    let max = mag(&s.track_input).into_iter().fold(0.0, f64::max);
    assert!(worst > FFT_REL_TOL * max);
}

/// Fig 3: the single-axle force of Leopard 1 peaks at f_tr = 23.1 Hz,
/// stronger than any other peak (Section 2.2).
#[test]
fn leopard_single_axle_force_peaks_at_track_frequency() {
    let sc = paper_case("leopard1");
    let s = sc.compute().unwrap();
    let f_t = mag(&s.force_axle);
    let (k, max) = argmax(&f_t);
    assert!(
        (s.frequency_hz[k] - LEOPARD_TRACK_HZ).abs() <= PEAK_TOL_HZ,
        "peak at {} Hz",
        s.frequency_hz[k]
    );
    let peaks = peaks_of(&sc, &s, &s.force_axle, 10);
    assert_eq!(peaks[0].amplitude, max);
    // The next one (the second harmonic) is well below it.
    assert!(peaks[1].amplitude < 0.5 * max, "{peaks:?}");
    assert!(peaks[0].label.as_deref().unwrap().starts_with("1 x V/a"));
    // Harmonics of V/a are present: 2 f_tr is among the reported peaks.
    assert!(peaks
        .iter()
        .any(|p| (p.frequency_hz - 2.0 * LEOPARD_TRACK_HZ).abs() <= PEAK_TOL_HZ));
}

/// Fig 4: the multi-axle force spectrum adds peaks at harmonics of
/// f_wb = V/E12 = 5.9 Hz. Every local maximum of the curve above 5% of the
/// maximum is a harmonic of 5.9 Hz or within the main lobe (1/T) of a
/// track line, and at least four distinct wheelbase harmonics appear. (The
/// summary labels them as window leakage: the next test.)
#[test]
fn leopard_multi_axle_peaks_at_wheelbase_harmonics() {
    let sc = paper_case("leopard1");
    let s = sc.compute().unwrap();
    let f_wb = sc.vehicle.wheelbase_hz().unwrap();
    assert!((f_wb - LEOPARD_WHEELBASE_HZ).abs() < 0.05);
    let y = mag(&s.force_vehicle);
    let peaks = seisig::peaks::find_peaks(&s.frequency_hz, &y, 0.02, 12);
    let max = peaks[0].amplitude;
    let lobe = 1.0 / sc.grid.window_s();
    let mut orders = Vec::new();
    for p in peaks
        .iter()
        .filter(|p| p.amplitude > 0.05 * max && p.frequency_hz > lobe)
    {
        let m = (p.frequency_hz / f_wb).round();
        let n = (p.frequency_hz / sc.vehicle.track_hz()).round();
        let on_wb = (p.frequency_hz - m * f_wb).abs() <= PEAK_TOL_HZ;
        let on_tr = (p.frequency_hz - n * sc.vehicle.track_hz()).abs() <= lobe;
        assert!(on_wb || on_tr, "unexplained multi-axle peak {p:?}");
        if on_wb {
            orders.push(m as u32);
        }
    }
    orders.sort();
    orders.dedup();
    assert!(orders.len() >= 4, "wheelbase harmonics seen: {orders:?}");
    // The strongest multi-axle peak is where the track line and the 4th
    // wheelbase harmonic (23.46 Hz) coincide.
    assert!((peaks[0].frequency_hz - LEOPARD_TRACK_HZ).abs() <= PEAK_TOL_HZ);
}

/// The paper's V/E12 peaks away from the track lines are window leakage
/// (issue 11, item 6): with a periodic track the only lines are n V/a, so a
/// line's Fourier amplitude grows as T while the side lobes the axle sum
/// lifts at m V/E12 do not. Against the track line, the peak at 3 V/E12 =
/// 17.6 Hz falls by about 4 when T grows 4 times (measured: the bars are a
/// factor 2 either side), and the summary calls it leakage.
#[test]
fn wheelbase_peaks_off_the_lines_are_window_leakage() {
    let ratio = |window: f64| {
        let mut sc = paper_case("leopard1");
        sc.grid = sc.grid.with_window(window).unwrap();
        let s = sc.compute().unwrap();
        let y = mag(&s.force_vehicle);
        let band = |lo: f64, hi: f64| {
            s.frequency_hz
                .iter()
                .zip(&y)
                .filter(|(f, _)| **f >= lo && **f <= hi)
                .fold(0.0f64, |m, (_, v)| m.max(*v))
        };
        band(17.1, 18.1) / band(22.6, 23.6)
    };
    let (a, b, c) = (ratio(0.5), ratio(2.0), ratio(8.0));
    for (x, y) in [(a, b), (b, c)] {
        assert!(
            x / y > 2.0 && x / y < 8.0,
            "3 V/E12 against the line: {a:.3e}, {b:.3e}, {c:.3e}"
        );
    }
    let sc = paper_case("leopard1");
    let s = sc.compute().unwrap();
    let all = peaks_of(&sc, &s, &s.force_vehicle, 20);
    assert!(
        all.iter()
            .all(|p| p.label.as_deref().is_some_and(|l| l.contains("x V/a"))),
        "{all:?}"
    );
    let e = seisig::peaks::Explainers::for_vehicle(&sc.vehicle, 0.5, 0.1, 200.0);
    assert_eq!(
        e.label(17.6).as_deref(),
        Some("window leakage, at 3 x V/E12")
    );
}

/// Figs 5 and 7: the Fuchs force and velocity spectra peak at 156 Hz, and
/// that is the only major velocity peak in 0-200 Hz: every other local
/// maximum outside its main lobe (±2/T) is below 15% of it.
#[test]
fn fuchs_single_major_peak_at_tread_frequency() {
    let sc = paper_case("fuchs");
    let s = sc.compute().unwrap();
    for col in [&s.force_axle, &s.force_vehicle, &s.velocity] {
        let (k, _) = argmax(&mag(col));
        assert!(
            (s.frequency_hz[k] - FUCHS_TREAD_HZ).abs() <= PEAK_TOL_HZ,
            "peak at {} Hz",
            s.frequency_hz[k]
        );
    }
    let v = mag(&s.velocity);
    let (_, vmax) = argmax(&v);
    let lobe = 2.0 / sc.grid.window_s();
    let all = seisig::peaks::find_peaks(&s.frequency_hz, &v, 0.0, usize::MAX);
    for p in all
        .iter()
        .filter(|p| (p.frequency_hz - FUCHS_TREAD_HZ).abs() > lobe)
    {
        assert!(p.amplitude < 0.15 * vmax, "second major peak {p:?}");
    }
}

/// Section 2.2: Fuchs forces are "substantially smaller than for the tank,
/// approximately 10%" (PHYSICS.md: an order of magnitude, not a bar). The
/// model gives about 3% for one axle and 1.5% for the whole vehicle.
#[test]
fn fuchs_forces_far_below_the_tanks() {
    let l = paper_case("leopard1").compute().unwrap();
    let f = paper_case("fuchs").compute().unwrap();
    let ratio = |a: &[num_complex::Complex64], b: &[num_complex::Complex64]| {
        argmax(&mag(a)).1 / argmax(&mag(b)).1
    };
    let single = ratio(&f.force_axle, &l.force_axle);
    let multi = ratio(&f.force_vehicle, &l.force_vehicle);
    assert!(single > 0.01 && single < 0.1, "single-axle ratio {single}");
    assert!(multi > 0.005 && multi < 0.1, "multi-axle ratio {multi}");
    assert!(ratio(&f.velocity, &l.velocity) < 0.1);
}

/// Section 3.2 / Fig 6: the velocity spectrum at 11.8 m repeats the force
/// spectrum's main features: its strongest peak is the track-frequency one.
#[test]
fn leopard_velocity_repeats_force_peaks() {
    let sc = paper_case("leopard1");
    let s = sc.compute().unwrap();
    let v = peaks_of(&sc, &s, &s.velocity, 8);
    assert!((v[0].frequency_hz - LEOPARD_TRACK_HZ).abs() <= PEAK_TOL_HZ);
    // The second harmonic's line, its peak pulled within its main lobe (1/T)
    // towards the axle sum's maximum at 8 V/E12 = 46.9 Hz.
    assert!(v.iter().any(
        |p| p.label.as_deref().is_some_and(|l| l.starts_with("2 x V/a"))
            && (p.frequency_hz - 2.0 * LEOPARD_TRACK_HZ).abs() <= 1.0 / sc.grid.window_s()
    ));
}

/// "Fine enough for any sensible vehicle": the automatic sample rate keeps
/// the FFT within 0.1% of the closed form for pulse rates from 2 to 400 Hz
/// (a = 1 cm to 1 m at walking pace to motorway speed) and windows from
/// 0.2 s to 2 s, including pulse rates above fmax.
#[test]
fn automatic_sample_rate_meets_closed_form_for_sensible_vehicles() {
    use seisig::model::track_input::{auto_sample_rate, FftTransform, SamplingPlan};
    for f_tr in [2.0, 7.3, 23.08, 61.0, 156.0, 250.0, 400.0] {
        for window_s in [0.2, 0.5, 1.37, 2.0] {
            if window_s * f_tr < 1.0 {
                continue; // refused: less than one pulse in the window
            }
            // A pitch of 1 m: the speed is f_tr.
            let profile = Profile::new(ProfileShape::HalfSine, 1.0, 0.01).unwrap();
            let track = TrackInput::new(&profile, f_tr, window_s).unwrap();
            let plan = SamplingPlan::new(window_s, 0.1, auto_sample_rate(f_tr, 200.0)).unwrap();
            let got = FftTransform::new(plan).transform(&track, 2001);
            let exact: Vec<_> = (0..2001)
                .map(|k| track.transform_exact(TAU * 0.1 * k as f64))
                .collect();
            let max = mag(&exact).into_iter().fold(0.0, f64::max);
            let worst = got
                .iter()
                .zip(&exact)
                .map(|(a, b)| (a - b).norm())
                .fold(0.0, f64::max);
            eprintln!(
                "observed: f_tr {f_tr} Hz, T {window_s} s: FFT within {:.2e} of the maximum",
                worst / max
            );
            assert!(
                worst <= FFT_REL_TOL * max,
                "f_tr {f_tr} Hz, T {window_s} s: {:.2e}",
                worst / max
            );
        }
    }
}
