//! The stationary signal is the steady state from its first sample (issue
//! 11, item 2): against an independent time-domain sum of the track
//! harmonics (PHYSICS.md's Fourier series of the half-sine train, each line
//! through the paper's Eqs 6, 7, 10 and 11 written out in
//! [`crate::exact::transfer`]), for records of any length.

use std::f64::consts::{PI, TAU};

use num_complex::Complex64;
use seisig::model::{RayleighSpeed, Scenario};
use seisig::signal::{self, Geophone, Record, Taper, Unit};

use crate::exact::transfer;
use crate::reference::*;

/// v(t_j), t_j = −D/2 + j/f_s, summed line by line with cos and sin of the
/// full phase at each sample: the track harmonics m V/a below f_s/2 with
/// the half-sine's coefficients c_1 = 1/(4i), c_2k = −1/(π(4k² − 1)), each
/// through `sensor` (1 for velocity).
fn harmonic_sum(
    sc: &Scenario,
    duration_s: f64,
    fs: f64,
    sensor: impl Fn(f64) -> Complex64,
) -> Vec<f64> {
    let f_tr = sc.vehicle.speed_m_s() / sc.vehicle.profile().pitch_m();
    let z_max = sc.vehicle.profile().height_m();
    let n = (duration_s * fs).round() as usize;
    let start = -0.5 * n as f64 / fs;
    let lines: Vec<(f64, Complex64)> = (1..)
        .map(|m| m as f64 * f_tr)
        .take_while(|f| *f < 0.5 * fs)
        .enumerate()
        .filter_map(|(i, f)| {
            let m = i + 1;
            let c = if m == 1 {
                Complex64::new(0.0, -0.25)
            } else if m % 2 == 0 {
                let k = (m / 2) as f64;
                Complex64::new(-1.0 / (PI * (4.0 * k * k - 1.0)), 0.0)
            } else {
                return None;
            };
            Some((f, z_max * c * transfer(sc, TAU * f) * sensor(TAU * f)))
        })
        .collect();
    (0..n)
        .map(|j| {
            let t = start + j as f64 / fs;
            lines
                .iter()
                .map(|(f, a)| 2.0 * (a * Complex64::from_polar(1.0, TAU * f * t)).re)
                .sum()
        })
        .collect()
}

fn paper_exact(vehicle: &str) -> Scenario {
    let mut sc = paper_case(vehicle);
    sc.rayleigh = RayleighSpeed::Exact;
    sc
}

fn max_abs(x: &[f64]) -> f64 {
    x.iter().fold(0.0, |m, v| m.max(v.abs()))
}

/// Every sample of the record equals the harmonic sum to 1e-6 of the
/// maximum: Leopard 1 (its track line and harmonics to 1 kHz) and Fuchs
/// (156 Hz tread), records of 10 s, 1.37 s and 0.1 s (none holding a whole
/// number of track periods).
#[test]
fn stationary_record_is_the_steady_state_at_every_sample() {
    for vehicle in ["leopard1", "fuchs"] {
        let sc = paper_exact(vehicle);
        for duration in [10.0, 1.37, 0.1] {
            let r = signal::stationary(&sc, duration, 2000.0, None, None).unwrap();
            let want = harmonic_sum(&sc, duration, 2000.0, |_| Complex64::new(1.0, 0.0));
            assert_eq!(r.samples.len(), want.len());
            let max = max_abs(&want);
            for (j, (a, b)) in r.samples.iter().zip(&want).enumerate() {
                assert!(
                    (a - b).abs() <= 1e-6 * max,
                    "{vehicle}, {duration} s, sample {j}: {a} vs {b}"
                );
            }
        }
    }
}

/// Issue 11's reproducer: the first 1.1 s of a 10 s Leopard 1 record peaked
/// at 1.36e-2 m/s against 8.33e-3 inside (+63%). The steady state is
/// periodic in a/V, so the start and the middle peak alike (1%), and so do
/// their rms values.
#[test]
fn stationary_record_starts_steady() {
    let sc = paper_exact("leopard1");
    let r = signal::stationary(&sc, 10.0, 2000.0, None, None).unwrap();
    let (head, middle) = (&r.samples[..2200], &r.samples[9000..11200]);
    let rms = |x: &[f64]| (x.iter().map(|v| v * v).sum::<f64>() / x.len() as f64).sqrt();
    assert!(
        (max_abs(head) / max_abs(middle) - 1.0).abs() < 0.01,
        "{} vs {}",
        max_abs(head),
        max_abs(middle)
    );
    assert!((rms(head) / rms(middle) - 1.0).abs() < 0.01);
}

/// Through a geophone (10 Hz, ζ 0.7, 28.8 V/(m/s)) the steady record is the
/// harmonic sum with each line times H = S(iω)²/((iω)² + 2ζω_0 iω + ω_0²):
/// no start-up transient and nothing wrapped from the end.
#[test]
fn stationary_record_through_a_geophone_is_steady() {
    let sc = paper_exact("leopard1");
    let g = Geophone::parse("10,0.7,28.8").unwrap();
    let r = signal::stationary(&sc, 3.3, 2000.0, None, Some(&g)).unwrap();
    assert_eq!(r.unit, Unit::VoltageV);
    let w0 = TAU * 10.0;
    let h = |w: f64| {
        let s = Complex64::new(0.0, w);
        28.8 * s * s / (s * s + 2.0 * 0.7 * w0 * s + w0 * w0)
    };
    let want = harmonic_sum(&sc, 3.3, 2000.0, h);
    let max = max_abs(&want);
    for (j, (a, b)) in r.samples.iter().zip(&want).enumerate() {
        assert!((a - b).abs() <= 1e-6 * max, "sample {j}: {a} vs {b}");
    }
}

/// The Welch estimate of the stationary record (what `spectrum --estimator
/// welch` reports) is that of the steady state: equal at every bin (1e-9 of
/// the maximum) to the Welch PSD of the independent harmonic sum, so the
/// floor between the lines is the taper's leakage, not a start-up error.
#[test]
fn welch_of_the_stationary_record_is_the_steady_state_psd() {
    let sc = paper_exact("leopard1");
    let fs = 3200.0;
    let r = signal::stationary(&sc, 10.0, fs, None, None).unwrap();
    let reference = Record {
        sample_rate_hz: fs,
        start_s: -5.0,
        samples: harmonic_sum(&sc, 10.0, fs, |_| Complex64::new(1.0, 0.0)),
        unit: Unit::VelocityMS,
    };
    let (a, b) = (
        signal::welch(&r, 3200, 0.5, Taper::Hann, true).unwrap(),
        signal::welch(&reference, 3200, 0.5, Taper::Hann, true).unwrap(),
    );
    let max = b.psd.iter().cloned().fold(0.0, f64::max);
    for (k, (x, y)) in a.psd.iter().zip(&b.psd).enumerate() {
        assert!(
            (x - y).abs() <= 1e-9 * max + 1e-6 * y,
            "{} Hz: {x} vs {y}",
            a.frequency_hz[k]
        );
    }
}

/// No aliases in a pass-by (issue 11, item 4): a Fuchs pass-by at the
/// default 2 kHz (156 Hz tread, harmonics to several kHz) against the same
/// pass-by at 20 kHz. Away from the Doppler-smeared track harmonics and
/// below 0.45 f_s (the anti-alias filter's pass band), the default's Welch
/// PSD may exceed the reference's by at most 10% plus 100 dB below the
/// strongest line. (Before the input was band-limited, lines 12, 14 and 26
/// times the tread frequency folded back to 56, 127 and 185 Hz some 57 dB
/// above their true level, failing at 282 of these 618 bins.)
#[test]
fn pass_by_has_no_aliases() {
    use seisig::signal::PassBy;
    let sc = paper_exact("fuchs");
    let pass = PassBy::new(10.0, -30.0, 30.0).unwrap();
    let psd = |fs: f64| {
        let r = signal::pass_by(&sc, &pass, fs).unwrap();
        signal::welch(&r, fs as usize, 0.5, Taper::Hann, true).unwrap()
    };
    let (p, reference) = (psd(2000.0), psd(20000.0));
    let max = p.psd.iter().cloned().fold(0.0, f64::max);
    let f_tr = sc.vehicle.track_hz();
    let mut checked = 0;
    for (k, (&f, &x)) in p.frequency_hz.iter().zip(&p.psd).enumerate() {
        let near_line =
            (1..40).any(|m| (f - m as f64 * f_tr).abs() <= 0.05 * m as f64 * f_tr + 3.0);
        if near_line || f <= 3.0 || f >= 900.0 {
            continue;
        }
        assert_eq!(reference.frequency_hz[k], f);
        let y = reference.psd[k];
        assert!(
            x <= 1.1 * y + 1e-10 * max,
            "{f} Hz: {:.1} dB re the strongest line, reference {:.1} dB",
            10.0 * (x / max).log10(),
            10.0 * (y / max).log10()
        );
        checked += 1;
    }
    assert!(checked > 500, "{checked} bins checked");
}

/// The pass-by's anti-alias filter: flat to 1e-5 below 0.45 f_s, at least
/// 100 dB down from 0.55 f_s (frequencies in cycles per input sample at
/// the internal rate, q = 4).
#[test]
fn decimator_meets_its_specification() {
    let d = signal::Decimator::new(signal::OVERSAMPLE);
    let q = signal::OVERSAMPLE as f64;
    for i in 0..=450 {
        let f = i as f64 / 1000.0 / q;
        assert!(
            (d.gain(f) - 1.0).abs() < 1e-5,
            "pass band at {} f_s: {}",
            f * q,
            d.gain(f)
        );
    }
    for i in 550..=(500.0 * q) as usize {
        let f = i as f64 / 1000.0 / q;
        assert!(
            d.gain(f).abs() < 1e-5,
            "stop band at {} f_s: {}",
            f * q,
            d.gain(f)
        );
    }
}

/// The moving source (issue 11, item 3), against an independent
/// retarded-time superposition u(t) = Σ_n ∫ F_n(τ) g(t − τ; R_n(τ)) dτ.
/// Eq 11 is G(ω; R) = K ω^{3/2} R^{−1/2} e^{−γωR/c_R} e^{−iωR/c_R} (ω > 0),
/// whose impulse response has the closed form
/// g(t; R) = (1/π) Re[K R^{−1/2} Γ(5/2) (γR/c_R − i(t − R/c_R))^{−5/2}];
/// the steady axle force F(τ) is the half-sine's Fourier series through
/// Eq 7. The integral is summed directly (trapezoid, 0.2 ms steps, ±0.15 s
/// around the retarded time). Leopard 1 with one and seven axles at 3.9 and
/// 15 m/s, 20 m from the path: at bursts of 0.1 s with the vehicle within
/// 80° of the closest approach (x = ±50 m), the rms of seisig's record is
/// within 1% of the oracle's at 3.9 m/s on the paper's sand (γ = 0.05) and
/// at 15 m/s on weakly lossy ground (γ = 0.005: within 1e-3), where the
/// fixed-source Green's function was off by up to a factor 3.1 approaching
/// and 0.36 receding. At 15 m/s on the paper's sand the 89 Hz line loses
/// γωR/c_R ≈ 11 nepers over 54 m, and the first-order (stationary-phase)
/// moving-source factor of PHYSICS.md, with the loss interpolated between
/// distances 3% apart (cubically), is within 1% only near the closest
/// approach (|x| ≤ 10 m, measured: 0.03-0.16%); at x = ±30 m it is within
/// 2.6% (4% with the former 5% ladder, linear), at ±50 m 8-16% high (one
/// axle) and 37% low (seven axles, near a cancellation of their sum):
/// README states it.
#[test]
fn pass_by_moving_source_matches_the_retarded_time_superposition() {
    use crate::exact::{axle_force_per_input, green};
    use seisig::model::Axles;
    use seisig::signal::PassBy;
    let (offset, from, to, fs) = (20.0, -70.0, 70.0, 2000.0);
    for (speed, loss, near) in [(3.9, 0.05, 50.0), (15.0, 0.005, 50.0), (15.0, 0.05, 10.0)] {
        for seven in [false, true] {
            let mut sc = paper_exact("leopard1");
            sc.vehicle = sc.vehicle.with_speed(speed).unwrap();
            sc.site = sc.site.with_loss_factor(loss).unwrap();
            if !seven {
                sc.vehicle = sc
                    .vehicle
                    .clone()
                    .with_axles(Axles::from_spacings(&[]).unwrap());
            }
            let record = signal::pass_by(&sc, &PassBy::new(offset, from, to).unwrap(), fs).unwrap();
            // K: Eq 11 at ω = 1, R = 1 without loss, its delay removed.
            let mut lossless = sc.clone();
            lossless.site = lossless.site.with_loss_factor(0.0).unwrap();
            let c_r = crate::exact::speeds(&sc).2;
            let k = green(&lossless, 1.0, 1.0) * Complex64::from_polar(1.0, 1.0 / c_r);
            let gamma = sc.ground().loss_factor();
            let gamma_52 = 0.75 * PI.sqrt();
            let g = |t: f64, r: f64| {
                (k / r.sqrt()
                    * gamma_52
                    * Complex64::new(gamma * r / c_r, -(t - r / c_r)).powf(-2.5))
                .re / PI
            };
            // The steady force of axle 1, local time u = τ − drive/2.
            let drive = (to - from) / speed;
            let f_tr = sc.vehicle.track_hz();
            let z_max = sc.vehicle.profile().height_m();
            let lines: Vec<(f64, Complex64)> = (1..)
                .map(|m| m as f64 * f_tr)
                .take_while(|f| *f < 0.45 * fs)
                .enumerate()
                .filter(|(i, _)| *i == 0 || (i + 1) % 2 == 0)
                .map(|(i, f)| {
                    let m = (i + 1) as f64;
                    let c = if i == 0 {
                        Complex64::new(0.0, -0.25)
                    } else {
                        Complex64::new(-1.0 / (PI * (m * m - 1.0)), 0.0)
                    };
                    (f, z_max * c * axle_force_per_input(&sc, TAU * f))
                })
                .collect();
            let force = |tau: f64| -> f64 {
                let u = tau - 0.5 * drive;
                lines
                    .iter()
                    .map(|(f, a)| 2.0 * (a * Complex64::from_polar(1.0, TAU * f * u)).re)
                    .sum()
            };
            let delays: Vec<f64> = sc
                .vehicle
                .axles()
                .positions_m()
                .iter()
                .map(|e| e / speed)
                .collect();
            let oracle = |t: f64| -> f64 {
                let mut u = 0.0;
                for &d in &delays {
                    let r_of = |tau: f64| (from + speed * (tau - d)).hypot(offset);
                    // Retarded time: t = τ + R(τ)/c_R (fixed point).
                    let mut tau = t - offset / c_r;
                    for _ in 0..50 {
                        tau = t - r_of(tau) / c_r;
                    }
                    let h = 2e-4;
                    let n = (0.15 / h) as i64;
                    u += (-n..=n)
                        .map(|i| {
                            let s = tau + i as f64 * h;
                            let w = if i.abs() == n { 0.5 } else { 1.0 };
                            w * force(s - d) * g(t - s, r_of(s))
                        })
                        .sum::<f64>()
                        * h;
                }
                u
            };
            let max_x = offset * 80f64.to_radians().tan();
            for x in [-50.0, -30.0, -10.0, 0.0, 10.0, 30.0, 50.0] {
                assert!(f64::abs(x) < max_x);
                if f64::abs(x) > near {
                    continue;
                }
                let t_c = (x - from) / speed + f64::hypot(x, offset) / c_r;
                let j0 = (t_c * fs) as usize;
                let idx: Vec<usize> = (j0..j0 + (0.1 * fs) as usize).collect();
                let want: Vec<f64> = idx.iter().map(|&j| oracle(j as f64 / fs)).collect();
                let got: Vec<f64> = idx.iter().map(|&j| record.samples[j]).collect();
                let rms =
                    |v: &[f64]| (v.iter().map(|a| a * a).sum::<f64>() / v.len() as f64).sqrt();
                let ratio = rms(&got) / rms(&want);
                assert!(
                    (ratio - 1.0).abs() < 0.01,
                    "{speed} m/s, γ = {loss}, {} axle(s), x = {x} m: rms {:.4e} against the superposition's {:.4e} (ratio {ratio:.4})",
                    delays.len(), rms(&got), rms(&want)
                );
            }
        }
    }
}

/// A far, fast pass of a fine tyre tread on the paper's sand, where the
/// loss changes fastest with distance: the Fuchs with one axle at 11.8
/// m/s, 40 m from the path. Its 472 Hz tread line loses γωρ/c_R ≈ 43
/// nepers at the closest approach, 1.3 over each 3% of distance, where
/// the superposition above (its window's edges leak the unattenuated low
/// frequencies) cannot be the oracle. The oracle is the moving-source rule
/// itself evaluated at every sample, without the record's ladder of
/// distances: the line's amplitude 2|F₁| |K| ω^{3/2} ρ^{−1/2} β^{−5/2}
/// e^{−γωρ/(βc_R)} (PHYSICS.md's moving source, checked against the
/// superposition above at low loss), ρ and β = 1 + V x/(ρ c_R) at the
/// emission time of each sample, its rms A/√2 over bursts of 0.1 s
/// (47 periods) about x = −10 … 8 m (the second harmonic is e^{−43}
/// weaker). With the distances 3% apart, as before 2026-12-24, the
/// interpolated loss rippled the envelope (measured: 0.936-0.994 of the
/// rule's; 0.9982-1.0004 now) and the identifier fitted the campaign's noise-free
/// Fuchs trials 19 and 38 1.7% and 1.2% slow (0.01% now); the ladder's
/// ratio now follows the loss (`range_ratio`, src/signal/pass_by.rs).
/// Bar: 0.5%.
#[test]
fn far_fast_tread_pass_by_envelope_follows_the_loss() {
    use crate::exact::{axle_force_per_input, green};
    use seisig::model::Axles;
    use seisig::signal::PassBy;
    let (offset, from, to, fs) = (40.0, -60.0, 60.0, 4000.0);
    let mut sc = paper_exact("fuchs");
    sc.vehicle = sc
        .vehicle
        .with_speed(11.8)
        .unwrap()
        .with_axles(Axles::from_spacings(&[]).unwrap());
    let v = sc.vehicle.speed_m_s();
    let record = signal::pass_by(&sc, &PassBy::new(offset, from, to).unwrap(), fs).unwrap();
    let mut lossless = sc.clone();
    lossless.site = lossless.site.with_loss_factor(0.0).unwrap();
    let c_r = crate::exact::speeds(&sc).2;
    let gamma = sc.ground().loss_factor();
    let w = TAU * sc.vehicle.track_hz();
    let k = green(&lossless, 1.0, 1.0).norm();
    let f1 = (sc.vehicle.profile().height_m() * 0.25 * axle_force_per_input(&sc, w)).norm();
    let amplitude = |t: f64| {
        // Emission time: t = τ + ρ(τ)/c_R, the axle at x = from + V τ.
        let mut tau = t - offset / c_r;
        for _ in 0..60 {
            tau = t - (from + v * tau).hypot(offset) / c_r;
        }
        let x = from + v * tau;
        let rho = x.hypot(offset);
        let beta = 1.0 + v * x / (rho * c_r);
        2.0 * f1 * k * w * w.sqrt() * (-gamma * w * rho / (beta * c_r)).exp()
            / (rho.sqrt() * beta * beta * beta.sqrt())
    };
    let mut worst: f64 = 0.0;
    for x in [-10.0, -6.0, -3.0, -1.0, 0.0, 2.0, 5.0, 8.0] {
        let t_c = (x - from) / v + f64::hypot(x, offset) / c_r;
        let j0 = (t_c * fs) as usize;
        let n = (0.1 * fs) as usize;
        let got = (record.samples[j0..j0 + n]
            .iter()
            .map(|a| a * a)
            .sum::<f64>()
            / n as f64)
            .sqrt();
        let want = ((j0..j0 + n)
            .map(|j| amplitude(j as f64 / fs).powi(2) / 2.0)
            .sum::<f64>()
            / n as f64)
            .sqrt();
        let ratio = got / want;
        eprintln!("x {x} m: rms {got:.4e} against {want:.4e}, ratio {ratio:.5}");
        worst = worst.max((ratio - 1.0).abs());
    }
    assert!(
        worst < 0.005,
        "the envelope is off by {worst:.4} of the moving-source rule's"
    );
    // At ten times sand's loss (κd ≈ 430) the ladder stops at its finest
    // ratio: the record is still made, finite, and as long.
    let mut lossy = sc.clone();
    lossy.site = lossy.site.with_loss_factor(0.5).unwrap();
    let far = signal::pass_by(&lossy, &PassBy::new(offset, from, to).unwrap(), fs).unwrap();
    assert_eq!(far.samples.len(), record.samples.len());
    assert!(far.samples.iter().all(|x| x.is_finite()));
}

/// The full wave field's pass-by carries the moving-source factor in every
/// arrival (each part of the half space's field is ω^{3/2} Φ(ωρ), so its
/// response at the received frequency ω/β is β^{−3/2} that at ω at ρ/β):
/// in the far field (k_R ρ ≥ 80) on weakly lossy sand (γ = 0.001), at
/// 15 m/s, the full-wave pass-by of one axle matches Eq 11's, whose moving
/// source is checked against the retarded-time superposition above:
/// measured 0.2% approaching (x = −50 m), 0.8% at the closest approach and
/// 0.2% receding; the bar is 3%. With the Jacobian 1/β alone, as the
/// full-wave pass-by had for all but its Rayleigh arrival, the approach was
/// 11% low.
#[test]
fn full_wave_pass_by_carries_the_moving_source_factor() {
    use seisig::model::pipeline::GreenFunction;
    use seisig::model::Axles;
    use seisig::signal::PassBy;
    let mut sc = paper_exact("leopard1");
    sc.vehicle = sc.vehicle.with_speed(15.0).unwrap();
    sc.vehicle = sc
        .vehicle
        .clone()
        .with_axles(Axles::from_spacings(&[]).unwrap());
    sc.site = sc.site.with_loss_factor(0.001).unwrap();
    let full = sc.clone().with_green(GreenFunction::Full);
    let (offset, from, to, fs) = (20.0, -70.0, 70.0, 2000.0);
    let pass = PassBy::new(offset, from, to).unwrap();
    let (a, b) = (
        signal::pass_by(&sc, &pass, fs).unwrap(),
        signal::pass_by(&full, &pass, fs).unwrap(),
    );
    let c_r = crate::exact::speeds(&sc).2;
    let rms = |v: &[f64]| (v.iter().map(|a| a * a).sum::<f64>() / v.len() as f64).sqrt();
    for x in [-50.0, 0.0, 50.0] {
        let t_c = (x - from) / 15.0 + f64::hypot(x, offset) / c_r;
        let j0 = (t_c * fs) as usize;
        let (ra, rb) = (rms(&a.samples[j0..j0 + 200]), rms(&b.samples[j0..j0 + 200]));
        assert!(
            (rb / ra - 1.0).abs() < 0.03,
            "x = {x} m: full {rb:.4e} against Eq 11's {ra:.4e}"
        );
    }
}

/// The drive fades in and out (1 s raised cosine), so the vehicle does not
/// switch on and off like a step (new-user review: the step rang the wheel
/// hop and sent a broadband burst from --from and --to, 1e-5 m/s for a
/// 780 Hz tread whose line is 5e-10 m/s). A single-axle 780 Hz tread 10 m
/// from the path: the record's largest sample is at the closest approach;
/// the Fuchs: its first and last 3 s stay below 1e-8 of the largest.
#[test]
fn pass_by_has_no_switch_on_burst() {
    use seisig::model::{Axles, Profile, ProfileShape};
    use seisig::signal::PassBy;
    let mut sc = paper_exact("fuchs");
    sc.vehicle = sc
        .vehicle
        .clone()
        .with_axles(Axles::from_spacings(&[]).unwrap());
    sc.vehicle = sc
        .vehicle
        .clone()
        .with_profile(Profile::new(ProfileShape::HalfSine, 0.005, 0.001).unwrap());
    let r = signal::pass_by(&sc, &PassBy::new(10.0, -30.0, 30.0).unwrap(), 2000.0).unwrap();
    let (j, _) = r
        .samples
        .iter()
        .enumerate()
        .fold(
            (0, 0.0f64),
            |(k, m), (i, x)| if x.abs() > m { (i, x.abs()) } else { (k, m) },
        );
    let c_r = crate::exact::speeds(&sc).2;
    let t_cpa = 30.0 / 3.9 + 10.0 / c_r;
    assert!(
        (r.time(j) - t_cpa).abs() < 1.0,
        "largest sample at {} s, closest approach {t_cpa} s",
        r.time(j)
    );

    let fuchs = paper_exact("fuchs");
    let r = signal::pass_by(&fuchs, &PassBy::new(10.0, -100.0, 100.0).unwrap(), 2000.0).unwrap();
    let peak = max_abs(&r.samples);
    let n = r.samples.len();
    let ends = max_abs(&r.samples[..6000]).max(max_abs(&r.samples[n - 6000..]));
    assert!(
        ends < 1e-8 * peak,
        "ends {ends:.3e} against the peak {peak:.3e}"
    );
}

/// A fast Fuchs far from the path: the ground attenuates its tread line
/// (V/a = 572 Hz at 14.31 m/s) by e^{−γωρ/c_R} = e^{−39} at the closest
/// approach, 30 m, and by e^{−123} at the drive's ends, 94 m (Eq 11,
/// γ = 0.05). Whatever the input holds away from its lines, the ground
/// passes far better: before the pass-by kept only the lines' bands, the
/// fades' leakage and the DFT's rounding made a 7-16 Hz hump that was
/// 99.9999% of the record's power and the line 1e-9 of it (an independent
/// check found the same for fast, distant truck passes). Now the lines'
/// Doppler bands, n V/a (1 ± V/c_R) ± 10 Hz, hold all but 1e-4 of the
/// power (a Welch PSD of 1 s Hann segments), and the first and last 3 s,
/// where the line has died away, stay below 1e-12 of the largest sample.
#[test]
fn distant_tread_line_is_not_buried_by_the_fades() {
    use seisig::signal::PassBy;
    let mut sc = paper_exact("fuchs");
    sc.vehicle = sc.vehicle.clone().with_speed(14.31).unwrap();
    let f_tr = sc.vehicle.track_hz();
    let c_r = crate::exact::speeds(&sc).2;
    let fs = 3450.0;
    let r = signal::pass_by(&sc, &PassBy::new(29.9, -89.7, 89.7).unwrap(), fs).unwrap();
    let psd = signal::welch(&r, fs as usize, 0.5, Taper::Hann, true).unwrap();
    let mach = 14.31 / c_r;
    let in_band = |f: f64| {
        (1..=3).any(|n| {
            let line = n as f64 * f_tr;
            f > line * (1.0 - mach) - 10.0 && f < line * (1.0 + mach) + 10.0
        })
    };
    let total: f64 = psd.psd.iter().sum();
    let lines: f64 = psd
        .frequency_hz
        .iter()
        .zip(&psd.psd)
        .filter(|(f, _)| in_band(**f))
        .map(|(_, p)| p)
        .sum();
    assert!(
        lines > (1.0 - 1e-4) * total,
        "the lines' bands hold {:.3e} of the power",
        lines / total
    );
    let peak = max_abs(&r.samples);
    let (n, k) = (r.samples.len(), (3.0 * fs) as usize);
    let ends = max_abs(&r.samples[..k]).max(max_abs(&r.samples[n - k..]));
    assert!(
        ends < 1e-12 * peak,
        "ends {ends:.3e} against the peak {peak:.3e}"
    );
}
