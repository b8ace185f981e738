//! The paper's geometry as a time signal: the vehicle at a fixed distance,
//! the input over a window T (or for ever: the steady state, a line
//! spectrum at the track harmonics), v(t) the inverse transform of Eq 11 ×
//! Eq 10 × Eq 7 × Eq 2 on the record's DFT grid (the record is one period
//! of a periodic signal, so its DFT at bins k/D *is* the model's spectrum).

use std::f64::consts::TAU;

use num_complex::Complex64;
use rayon::prelude::*;

use super::record::{inverse, Record, Unit, MAX_SAMPLES};
use super::sensor::Geophone;
use super::SIGNAL;
use crate::model::check::{require, Bound};
use crate::model::decimal::COUNT_SLACK;
use crate::model::pipeline::Transform;
use crate::model::track_input::half_sine_coefficient;
use crate::model::{Grid, Scenario};
use crate::{Error, Result};

/// Most terms (samples x track lines) of a steady-state record: some
/// 10^11 complex products, a minute on two cores.
pub const MAX_STEADY_TERMS: f64 = 1e11;

fn check_rate_and_count(fs: f64, duration_s: f64) -> Result<usize> {
    let at = |e: Error| e.with_origin(SIGNAL);
    require("sample_rate_hz", fs, Bound::Positive).map_err(at)?;
    require("duration_s", duration_s, Bound::Positive).map_err(at)?;
    let n = (duration_s * fs).round();
    if !(n >= 16.0 && n <= MAX_SAMPLES as f64) {
        return Err(Error::Usage(format!(
            "duration_s {duration_s} s at sample_rate_hz {fs} Hz is {n} samples: allowed 16 to {MAX_SAMPLES}"
        )));
    }
    Ok(n as usize)
}

/// The stationary signal: `sc` (vehicle at `sc.range_m`) over a record of
/// `duration_s` at `fs`, starting at t = −D/2, through `geophone` if given.
///
/// With no input window (`window_s` None) every axle rolls for ever and the
/// record is the steady state ([`SteadyState`]): the sum of the model's
/// lines at the track harmonics, steady from the first sample for any
/// duration, and band-limited below f_s/2 (no aliases). With a centred
/// input window W the input is a finite pulse train and v(t) is the inverse
/// transform of the exact spectrum on the record's DFT grid (band-limited
/// too); the record then holds one period of a periodic signal, so the
/// response must have died away within D − W (it wraps otherwise).
pub fn stationary(
    sc: &Scenario,
    duration_s: f64,
    fs: f64,
    window_s: Option<f64>,
    geophone: Option<&Geophone>,
) -> Result<Record> {
    let n = check_rate_and_count(fs, duration_s)?;
    let d = n as f64 / fs;
    let Some(window) = window_s else {
        // The steady state sums every track line below f_s/2 at every
        // sample: refuse a sum that would run for hours.
        let lines = (0.5 * fs / sc.vehicle.track_hz()).min(1e300);
        let terms = lines * n as f64;
        if terms > MAX_STEADY_TERMS {
            return Err(Error::Usage(format!(
                "duration_s {duration_s} s at sample_rate_hz {fs} Hz: {n} samples x {lines:.3e} track lines \
                 (V/a = {:.4e} Hz) below the Nyquist frequency make {terms:.3e} terms, more than the limit of \
                 {MAX_STEADY_TERMS:e}: lower sample_rate_hz or duration_s, or raise speed_m_s",
                sc.vehicle.track_hz()
            )));
        }
        let mut steady = SteadyState::new(sc, fs)?;
        if let Some(g) = geophone {
            steady = steady.through(g);
        }
        let mut record = steady.record(-0.5 * d, fs, n);
        add_engine(sc, &mut record, geophone);
        return Ok(record);
    };
    let df = 1.0 / d;
    if window > d * (1.0 + COUNT_SLACK) {
        return Err(Error::invalid(
            SIGNAL,
            "input_window_s",
            window,
            format!("must not exceed duration_s = {d} s"),
        ));
    }
    // The record's spectrum grid comes from --duration and --sample-rate,
    // and its window from --input-window: refuse under those flags.
    let period = 1.0 / sc.vehicle.track_hz();
    if window < period {
        return Err(Error::invalid(
            SIGNAL,
            "input_window_s",
            window,
            format!(
                "must hold at least one pulse: >= a/V = {period:.4e} s for {} at {} m/s",
                sc.vehicle.name(),
                sc.vehicle.speed_m_s()
            ),
        ));
    }
    let bins = n / 2 + 1;
    if bins > crate::model::pipeline::MAX_BINS {
        return Err(Error::Usage(format!(
            "duration_s {duration_s} s at sample_rate_hz {fs} Hz with input_window_s: {n} samples need \
             {bins} frequency bins, more than the limit of {}: lower sample_rate_hz or duration_s",
            crate::model::pipeline::MAX_BINS
        )));
    }
    let mut s = sc.clone();
    s.transform = Transform::Exact;
    s.grid = Grid {
        window_s: window.min(d),
        df_hz: df,
        fmax_hz: (n / 2) as f64 * df,
        sample_rate_hz: None,
    };
    let spectrum = s.compute()?;
    let mut velocity = spectrum.velocity;
    if let Some(g) = geophone {
        for (k, v) in velocity.iter_mut().enumerate() {
            *v *= g.response(TAU * k as f64 * df);
        }
    }
    let samples = inverse(&velocity, n, d);
    let mut record = Record {
        sample_rate_hz: fs,
        start_s: -0.5 * d,
        samples,
        unit: if geophone.is_some() {
            Unit::VoltageV
        } else {
            Unit::VelocityMS
        },
    };
    add_engine(sc, &mut record, geophone);
    Ok(record)
}

/// Add the vehicle's engine tones at `sc.range_m` (if it has an engine:
/// [`crate::model::Engine::stationary_samples`]), running for the whole
/// record whatever the track input's window, through `geophone` if given.
fn add_engine(sc: &Scenario, record: &mut Record, geophone: Option<&Geophone>) {
    let Some(engine) = sc.vehicle.engine() else {
        return;
    };
    let response = geophone.map(|g| move |w: f64| g.response(w));
    let response = response.as_ref().map(|f| f as &dyn Fn(f64) -> Complex64);
    let tones = engine.stationary_samples(
        sc.range_m,
        record.start_s,
        record.sample_rate_hz,
        record.samples.len(),
        response,
    );
    record
        .samples
        .iter_mut()
        .zip(&tones)
        .for_each(|(x, y)| *x += y);
}

/// The steady state of a vehicle rolling for ever at a fixed distance: a
/// line spectrum at the track harmonics m f_tr.
///
/// A half-sine train z_max max(sin Ωt, 0), Ω = 2π f_tr, has the Fourier
/// series z_max Σ_m c_m e^{imΩt} with c_0 = 1/π, c_{±1} = ∓i/4,
/// c_{±2k} = −1/(π(4k² − 1)) and no other odd terms (PHYSICS.md). Each line
/// passes through Eq 7, the axle sum of Eq 10 and the Green's function at
/// its own frequency, so
///
/// ```text
/// v(t) = Re a_0 + 2 Re Σ_{m ≥ 1} a_m e^{imΩt},  a_m = z_max c_m H(mΩ),
/// H(ω) = 2K_t(Z(ω) − 1) · Σ_n e^{−iωE_1n/V} · v_z/F_z(ω).
/// ```
///
/// Only the lines below f_s/2 are kept: the record is the band-limited
/// signal, with nothing folded back.
#[derive(Debug, Clone, PartialEq)]
pub struct SteadyState {
    /// Ω = 2π f_tr, rad/s.
    pub omega_tr: f64,
    /// a_m for m = 0 … M (zero at the odd m > 1), in the record's unit.
    pub lines: Vec<Complex64>,
    /// The unit of the lines.
    pub unit: Unit,
}

impl SteadyState {
    /// The lines of `sc` below `fs`/2.
    pub fn new(sc: &Scenario, fs: f64) -> Result<Self> {
        require("sample_rate_hz", fs, Bound::Positive).map_err(|e| e.with_origin(SIGNAL))?;
        let f_tr = sc.vehicle.track_hz();
        // Highest harmonic strictly below Nyquist.
        let m_max = ((0.5 * fs / f_tr) * (1.0 - COUNT_SLACK)).ceil() as usize - 1;
        if m_max < 1 {
            return Err(Error::invalid(
                SIGNAL,
                "sample_rate_hz",
                fs,
                format!(
                    "must exceed 2 V/a = {:.4} Hz, the track line's Nyquist rate",
                    2.0 * f_tr
                ),
            ));
        }
        let mut lines_sc = sc.clone();
        lines_sc.grid = Grid {
            window_s: sc.grid.window_s,
            df_hz: f_tr,
            fmax_hz: m_max as f64 * f_tr,
            sample_rate_hz: None,
        };
        let fixed = lines_sc.fixed_stages();
        let omega_tr = TAU * f_tr;
        let axles = sc
            .vehicle
            .axles()
            .phase_sums(omega_tr, sc.vehicle.speed_m_s(), m_max + 1);
        let z_max = sc.vehicle.profile().height_m();
        let lines = (0..=m_max)
            .map(|m| {
                let Some(c) = half_sine_coefficient(m) else {
                    return Complex64::new(0.0, 0.0);
                };
                z_max * c * fixed.axle_force_per_input[m] * axles[m] * fixed.green[m]
            })
            .collect::<Vec<_>>();
        if let Some(m) = lines
            .iter()
            .position(|a| !(a.re.is_finite() && a.im.is_finite()))
        {
            return Err(Error::Usage(format!(
                "the steady-state line at {m} x V/a = {:.4} Hz is not finite: the inputs overflow double precision; check their magnitudes",
                m as f64 * f_tr
            )));
        }
        Ok(SteadyState {
            omega_tr,
            lines,
            unit: Unit::VelocityMS,
        })
    }

    /// The lines through a geophone (volts).
    pub fn through(mut self, g: &Geophone) -> Self {
        for (m, a) in self.lines.iter_mut().enumerate() {
            *a *= g.response(m as f64 * self.omega_tr);
        }
        self.unit = Unit::VoltageV;
        self
    }

    /// The one-sided amplitude of each line (2|a_m|, |a_0| at m = 0), with
    /// its frequency in Hz.
    pub fn amplitudes(&self) -> Vec<(f64, f64)> {
        self.lines
            .iter()
            .enumerate()
            .map(|(m, a)| {
                (
                    m as f64 * self.omega_tr / TAU,
                    if m == 0 { a.norm() } else { 2.0 * a.norm() },
                )
            })
            .collect()
    }

    /// n samples at `fs` from t = `start_s`: v(t_j) by the sum over the
    /// lines, each advanced by its phasor from a directly evaluated start
    /// at every block of 1024 samples (so rounding cannot accumulate).
    pub fn record(&self, start_s: f64, fs: f64, n: usize) -> Record {
        Record {
            sample_rate_hz: fs,
            start_s,
            samples: sum_of_lines(self.omega_tr, &self.lines, start_s, fs, n),
            unit: self.unit,
        }
    }
}

/// n samples at `fs` from t = `start_s` of Re a_0 + 2 Re Σ_{m≥1} a_m e^{imΩt}
/// (Ω = `omega`, a_m = `lines[m]`): each line advanced by its phasor from a
/// directly evaluated start at every block of 1024 samples, so rounding
/// cannot accumulate.
pub(super) fn sum_of_lines(
    omega: f64,
    lines: &[Complex64],
    start_s: f64,
    fs: f64,
    n: usize,
) -> Vec<f64> {
    const BLOCK: usize = 1024;
    let mut samples = vec![0.0; n];
    let lines: Vec<(usize, Complex64)> = lines
        .iter()
        .enumerate()
        .filter(|(_, a)| a.norm() > 0.0)
        .map(|(m, &a)| (m, a))
        .collect();
    samples
        .par_chunks_mut(BLOCK)
        .enumerate()
        .for_each(|(b, chunk)| {
            let t0 = start_s + (b * BLOCK) as f64 / fs;
            for &(m, a) in &lines {
                let w = m as f64 * omega;
                let scale = if m == 0 { 1.0 } else { 2.0 };
                // Phase of the block start reduced mod 2π in two parts, so
                // a long record keeps the phase to rounding.
                let mut p = a * Complex64::from_polar(1.0, reduced_phase(m, omega, t0));
                let step = Complex64::from_polar(1.0, w / fs);
                for x in chunk.iter_mut() {
                    *x += scale * p.re;
                    p *= step;
                }
            }
        });
    samples
}

/// m Ω t modulo 2π, computed as m times (Ω t mod 2π) reduced again, so
/// that the phase of a late sample keeps its precision.
fn reduced_phase(m: usize, omega: f64, t: f64) -> f64 {
    let base = (omega * t).rem_euclid(TAU);
    (m as f64 * base).rem_euclid(TAU)
}
