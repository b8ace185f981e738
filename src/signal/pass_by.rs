//! A pass-by: the vehicle drives along a straight line past the sensor;
//! each axle radiates from its own position, the Green's function (Eq 11,
//! or the half space's full wave field split into its arrivals) is
//! evaluated at the instantaneous distance of each emission, and each
//! arrival reaches the sensor ρ/c later at its own speed c (so the Doppler
//! shifts appear by themselves). On layered ground the full wave field's
//! pass-by is the modal far field of [`super::modal_pass_by`] instead.

use std::f64::consts::TAU;

use num_complex::Complex64;
use rayon::prelude::*;

use super::record::{real_dft, real_idft, Record, Unit, MAX_SAMPLES};
use super::sensor::{Decimator, BAND_EDGE};
use super::stationary::sum_of_lines;
use super::SIGNAL;
use crate::model::check::{require, Bound};
use crate::model::decimal::COUNT_SLACK;
use crate::model::lamb::LambGreen;
use crate::model::pipeline::GreenFunction;
use crate::model::track_input::next_smooth;
use crate::model::{RayleighGreen, Scenario};
use crate::{Error, Result};

/// A pass-by's drive fades in and out over this long at its ends (or a
/// quarter of the drive if shorter), s.
pub const FADE_S: f64 = 1.0;

/// A straight drive past the sensor.
#[derive(Debug, Clone, Copy, PartialEq, serde::Serialize)]
pub struct PassBy {
    /// Closest distance of the path to the sensor, m.
    pub offset_m: f64,
    /// Start of the drive along the path (0 = closest approach), m.
    pub from_m: f64,
    /// End of the drive, m.
    pub to_m: f64,
}

impl PassBy {
    /// Checked constructor.
    pub fn new(offset_m: f64, from_m: f64, to_m: f64) -> Result<Self> {
        let at = |e: Error| e.with_origin(SIGNAL);
        require("offset_m", offset_m, Bound::Positive).map_err(at)?;
        if !(from_m.is_finite() && to_m.is_finite() && to_m > from_m) {
            return Err(Error::Usage(format!(
                "from_m {from_m} and to_m {to_m}: need finite values with to_m > from_m"
            )));
        }
        Ok(PassBy {
            offset_m,
            from_m,
            to_m,
        })
    }
}

/// Distances from the sensor at which the attenuation filter is
/// precomputed per factor of this ratio (interpolated between, cubically in
/// log ρ: `ladder_weights`). 3%: the loss e^{−γωρ/c_R} of a 327 Hz tread
/// line at 30 m on sand is then interpolated within 0.05 dB (0.48 dB
/// linearly; 1.35 dB linearly at the former 5%).
const RANGE_RATIO: f64 = 1.03;

/// The cubic's relative error allowed at the closest approach, where the
/// signal is strongest (`range_ratio`).
const LADDER_ERROR: f64 = 1e-3;

/// The ladder's ratio for a pass-by: [`RANGE_RATIO`], or finer where the
/// loss changes faster from one distance to the next than it allows. The
/// cubic's error in a step is below 0.0234 x⁴ of the value, x = κρ ln r,
/// κ = γω/c_R (`ladder_weights`), and relative to the closest approach's
/// signal (at ρ = d, an amplitude ∝ e^{−κd}) the largest of
/// 0.0234 (κρ ln r)⁴ e^{−κ(ρ−d)} over ρ ≥ d is at ρ = max(d, 4/κ). So
/// ln r = (ε/0.0234)^{1/4}/max(κd, 4), ε = [`LADDER_ERROR`], at the
/// highest frequency whose received amplitude at d, |F(ω)| ω^{3/2}
/// e^{−κd}, is at least ε of the strongest bin's. Measured (2026-12-24):
/// the Fuchs's far fast passes (campaign trials 19 and 38, a 419-472 Hz
/// tread line at 40-43 m on sand, κd ≈ 40) were synthesised with a
/// ripple of the envelope that no pass-by explains (x ≈ 1.2 at 1.03: the
/// error bound 5%; the envelope measured 0.936-0.994 of the rule's at
/// 11.8 m/s, 40 m, 0.998-1.0004 with this ratio, 1.011: integration test
/// `far_fast_tread_pass_by_envelope_follows_the_loss`); the identifier
/// fitted them noise-free 1.7% and 1.2% slow, 0.01% with it.
fn range_ratio(force: &[Complex64], df: f64, loss: f64, c_r: f64, offset: f64) -> f64 {
    let received = |k: usize| {
        let w = TAU * k as f64 * df;
        force[k].norm() * w * w.sqrt() * (-loss * w * offset / c_r).exp()
    };
    // f64::max passes over NaN bins: an all-NaN force gives a peak of 0.
    let peak = (0..force.len()).map(received).fold(0.0f64, f64::max);
    if peak <= 0.0 {
        return RANGE_RATIO;
    }
    let top = (0..force.len())
        .rev()
        .find(|&k| received(k) >= LADDER_ERROR * peak)
        .unwrap_or(0);
    let kd = loss * TAU * top as f64 * df * offset / c_r;
    let ln_r = (LADDER_ERROR / 0.0234).powf(0.25) / kd.max(4.0);
    ln_r.clamp(FINEST_RATIO.ln(), RANGE_RATIO.ln()).exp()
}

/// The finest ladder, 6 times as many distances as [`RANGE_RATIO`]'s (and
/// as much memory for the filtered signals): the bound of `range_ratio`
/// is met up to κd = 91, where the closest approach's signal is e^{−91}
/// of the lossless one's (beyond it, the error allowed grows as
/// (κd/91)⁴). The ladder is uniform in ln ρ, so its fine steps reach the
/// farthest distance too, where only the first few metres beyond d need
/// them: a ladder fine near d only would cost a few more distances.
const FINEST_RATIO: f64 = 1.005;
/// Time padded on both sides of the drive for the filters' tails, s.
const PAD_S: f64 = 1.0;

/// The Catmull-Rom cubic through p[1] (t = 0) and p[2] (t = 1).
fn catmull_rom<T>(p: [T; 4], t: f64) -> T
where
    T: Copy
        + std::ops::Add<Output = T>
        + std::ops::Sub<Output = T>
        + std::ops::Mul<f64, Output = T>,
{
    let [p0, p1, p2, p3] = p;
    let a = p2 - p0;
    let b = p0 * 2.0 - p1 * 5.0 + p2 * 4.0 - p3;
    let c = (p1 - p2) * 3.0 + p3 - p0;
    p1 + (a + (b + c * t) * t) * (0.5 * t)
}

/// Cubic (Catmull-Rom) interpolation of `y` at fractional index `x`
/// (zero outside the samples).
fn cubic(y: &[f64], x: f64) -> f64 {
    if !(x >= 1.0 && x < (y.len() - 2) as f64) {
        return 0.0;
    }
    let i = x.floor() as usize;
    catmull_rom([y[i - 1], y[i], y[i + 1], y[i + 2]], x - i as f64)
}

/// The emission time, after the closest approach's, of what a source on a
/// straight path at speed `v` and offset `d` sends to arrive `t` after
/// that closest approach's emission, at wave speed `c`: the smaller root
/// s of c²(t − s)² = v²s² + d², in closed form,
///
/// ```text
/// s = (c²t − √Δ)/(c² − v²) (t ≤ 0),  s = (c²t² − d²)/(c²t + √Δ) (t > 0),  Δ = c²v²t² + (c² − v²)d²
/// ```
///
/// (the forms that do not cancel). None for |v| ≥ c.
pub fn emission_delay(t: f64, v: f64, d: f64, c: f64) -> Option<f64> {
    let (c2, v2) = (c * c, v * v);
    (v2 < c2).then(|| {
        let root = (c2 * v2 * t * t + (c2 - v2) * d * d).sqrt();
        if t <= 0.0 {
            (c2 * t - root) / (c2 - v2)
        } else {
            (c2 * t * t - d * d) / (c2 * t + root)
        }
    })
}

/// The four-point Lagrange interpolation across the distance ladder at
/// fractional index `pos` (log ρ in steps of the ladder's ratio) of a
/// ladder of `len` distances: the first row m − 1 of the four and their
/// weights. The reduced response varies with ρ as e^{−γωρ/c_R} (Eq 11),
/// which linear interpolation overshoots by about (γωΔρ/c_R)²/8 Np
/// midway between distances (1.35 dB at 11 m/s, 30 m on sand, measured
/// against the moving-source rule); the cubic's error is below
/// (γωΔρ/c_R)⁴ × 0.0234 (the largest of |(s + 1)s(s − 1)(s − 2)|/24 on
/// [0, 1]). Clamped to the ladder's inner intervals.
fn ladder_weights(pos: f64, len: usize) -> (usize, [f64; 4]) {
    let pos = pos.clamp(1.0, (len - 2) as f64);
    let m = (pos.floor() as usize).min(len - 3);
    let s = pos - m as f64;
    (
        m,
        [
            -s * (s - 1.0) * (s - 2.0) / 6.0,
            (s + 1.0) * (s - 1.0) * (s - 2.0) / 2.0,
            -(s + 1.0) * s * (s - 2.0) / 2.0,
            (s + 1.0) * s * (s - 1.0) / 6.0,
        ],
    )
}

/// The pass-by's Green's function as arrivals: each the waves that travel
/// at one slowness s (s/m), given as their distance-reduced response
/// √ρ · v_z/F · e^{iωsρ} at each distance of the ladder, on the emission
/// grid. Reduced so, each varies slowly with ρ and can be interpolated
/// between the ladder's distances. Rows are made one at a time
/// ([`Arrivals::row`]), so only the filtered signals are ever held whole.
struct Arrivals {
    /// Slowness of each arrival, s/m.
    slowness: Vec<f64>,
    ladder: Vec<f64>,
    n_bins: usize,
    df: f64,
    kind: Kind,
}

enum Kind {
    /// Eq 11: one arrival, C ω^{3/2} e^{−γωρ/c_R}.
    Eq11 {
        fixed: Complex64,
        c_r: f64,
        loss: f64,
    },
    /// Eq 11 on a constant-Q ground (c_R complex and dispersive): one
    /// arrival at the reference 1/c_R, the rest of the phase in the filter.
    Eq11Dispersive { green: RayleighGreen, c_r: f64 },
    /// The half space's full wave field: the arrivals of
    /// [`LambGreen::arrivals`], one table per ladder distance.
    Lamb(Vec<Table>),
}

/// The arrivals at one distance: on a coarse grid (`coarse[j][g]` at
/// ω = 2π j `df_c`) and at the first bins of the emission grid (`low[k][g]`).
struct Table {
    df_c: f64,
    coarse: Vec<Vec<Complex64>>,
    low: Vec<Vec<Complex64>>,
}

/// Most values the filtered signals of one arrival may hold (distances ×
/// samples: 4 GB of f64).
const MAX_PASS_BY_VALUES: f64 = 5.0e8;

impl Arrivals {
    /// The arrivals of `sc`'s Green's function at the `ladder` distances,
    /// on `n_bins` bins of `df` Hz. Eq 11 is one arrival, at 1/c_R, in
    /// closed form. The full wave field of the half space is three or more
    /// (the Rayleigh pole, any leaky zero, the P and S branch cuts), each
    /// reduced by its own slowness, computed on a coarse frequency grid (the
    /// reduced responses are short in time: spacing 1/(4 ρ Δs) at distance ρ,
    /// Δs the spread of the slownesses, at most 2 Hz) and interpolated
    /// (Catmull-Rom) to the emission grid, except below twice that spacing,
    /// where each bin is computed.
    fn new(sc: &Scenario, ladder: Vec<f64>, n_bins: usize, df: f64) -> Result<Self> {
        let values = (ladder.len() * n_bins) as f64 * 2.0;
        if values > MAX_PASS_BY_VALUES {
            return Err(Error::Usage(format!(
                "the pass-by's filtered signals would hold {values:.2e} values ({} distances {:.0}% apart from offset_m \
                 to the farthest point x {} samples at {OVERSAMPLE} x sample_rate_hz), more than {MAX_PASS_BY_VALUES:.0e}: \
                 shorten the drive, raise offset_m or lower sample_rate_hz",
                ladder.len(),
                100.0 * (ladder[1] / ladder[0] - 1.0),
                2 * n_bins
            )));
        }
        if sc.green == GreenFunction::Rayleigh {
            let green = RayleighGreen::new(sc.ground(), sc.rayleigh);
            let c_r = green.speeds().c_r;
            let kind = if green.is_dispersive() {
                Kind::Eq11Dispersive { green, c_r }
            } else {
                Kind::Eq11 {
                    fixed: green.distance_free_factor(),
                    c_r,
                    loss: sc.ground().loss_factor(),
                }
            };
            return Ok(Arrivals {
                slowness: vec![1.0 / c_r],
                ladder,
                n_bins,
                df,
                kind,
            });
        }
        if !sc.site.layers().is_empty() {
            return Err(Error::Usage(format!(
                "a pass-by with GreenFunction::Full is for a homogeneous ground: on the {} layer(s) of this one the modes \
                 are dispersive and have no one travel time per part; drop offset_m for the stationary signal",
                sc.site.layers().len()
            )));
        }
        let lamb = LambGreen::new(sc.ground());
        let slowness = lamb.arrival_slownesses();
        let spread = slowness.iter().fold(0.0f64, |m, s| m.max(*s))
            - slowness.iter().fold(f64::INFINITY, |m, s| m.min(*s));
        let reduce = |w: f64, rho: f64| -> Vec<Complex64> {
            if w == 0.0 {
                return vec![Complex64::new(0.0, 0.0); slowness.len()];
            }
            lamb.arrivals(w, rho)
                .iter()
                .zip(&slowness)
                .map(|(u, s)| {
                    -Complex64::new(0.0, w) * u * Complex64::from_polar(rho.sqrt(), w * s * rho)
                })
                .collect()
        };
        // Per distance: the coarse spacing, its number of points, and the
        // bins below 2 df_c, where the parts (not their sum) have the
        // logarithms of the Hankel functions at small kρ: those are computed.
        let plan: Vec<(f64, usize, usize)> = ladder
            .iter()
            .map(|rho| {
                let df_c = (1.0 / (4.0 * rho * spread)).min(2.0);
                let n_c = (n_bins as f64 * df / df_c).ceil() as usize + 3;
                (df_c, n_c, ((2.0 * df_c / df).ceil() as usize).min(n_bins))
            })
            .collect();
        let jobs: Vec<(usize, f64)> = plan
            .iter()
            .enumerate()
            .flat_map(|(m, &(df_c, n_c, k_low))| {
                let coarse = (0..n_c).map(move |j| (m, TAU * j as f64 * df_c));
                coarse.chain((0..k_low).map(move |k| (m, TAU * k as f64 * df)))
            })
            .collect();
        let mut values = jobs
            .par_iter()
            .map(|&(m, w)| reduce(w, ladder[m]))
            .collect::<Vec<_>>()
            .into_iter();
        let tables = plan
            .iter()
            .map(|&(df_c, n_c, k_low)| Table {
                df_c,
                coarse: values.by_ref().take(n_c).collect(),
                low: values.by_ref().take(k_low).collect(),
            })
            .collect();
        let kind = Kind::Lamb(tables);
        Ok(Arrivals {
            slowness,
            ladder,
            n_bins,
            df,
            kind,
        })
    }

    /// Arrival g's reduced response at ladder distance m, every bin.
    fn row(&self, g: usize, m: usize) -> Vec<Complex64> {
        let (rho, df) = (self.ladder[m], self.df);
        match &self.kind {
            Kind::Eq11 { fixed, c_r, loss } => (0..self.n_bins)
                .map(|k| {
                    let w = TAU * k as f64 * df;
                    fixed * (w * w.sqrt()) * (-loss * w * rho / c_r).exp()
                })
                .collect(),
            Kind::Eq11Dispersive { green, c_r } => (0..self.n_bins)
                .map(|k| {
                    let w = TAU * k as f64 * df;
                    green.velocity_per_force(w, rho)
                        * Complex64::from_polar(rho.sqrt(), w * rho / c_r)
                })
                .collect(),
            Kind::Lamb(tables) => {
                let t = &tables[m];
                let at = |j: usize| t.coarse[j][g];
                (0..self.n_bins)
                    .map(|k| {
                        if let Some(v) = t.low.get(k) {
                            return v[g];
                        }
                        let x = k as f64 * df / t.df_c;
                        let j = x.floor() as usize;
                        catmull_rom([at(j - 1), at(j), at(j + 1), at(j + 2)], x - j as f64)
                    })
                    .collect()
            }
        }
    }
}

/// The pass-by signal at sample rate `fs`. The record starts when the
/// first axle is at `from_m` (t = 0) and ends when the sound of the last
/// axle at `to_m` has arrived.
///
/// Method: the axle force f(τ) (Eqs 1, 2, 7 for a steady input over the
/// drive) is filtered once per arrival of the Green's function and per
/// distance ρ_m of a ladder (3% apart) by that arrival's reduced response
/// (`Arrival`: for Eq 11 C ω^{3/2} e^{−γωρ/c_R}); axle n, at
/// x_n(τ) = from + V(τ − E_1n/V), contributes ρ^{−1/2} × that signal
/// (interpolated cubically in log ρ and in time) at its emission time τ,
/// arriving at t = τ + s ρ_n(τ) with the arrival's slowness s — so each
/// wave (Rayleigh, P, S) carries its own Doppler shift. The Green's
/// function is that of a fixed source at the instantaneous distance (the
/// vehicle is far slower than the waves).
pub fn pass_by(sc: &Scenario, pass: &PassBy, fs: f64) -> Result<Record> {
    pass_by_over(sc, pass, fs, None)
}

/// [`pass_by`] over rough terrain: `roughness` (with its seed) adds a
/// profile fixed in space under the wheels, laid from the drive's start
/// (a measured profile's first point there), so axle n at x_n(τ) meets
/// z(x_n(τ)): the first axle's input delayed by E_1n/V, as the track
/// input is. None is [`pass_by`], bit for bit.
pub fn pass_by_over(
    sc: &Scenario,
    pass: &PassBy,
    fs: f64,
    roughness: Option<(&crate::model::Roughness, u64)>,
) -> Result<Record> {
    require("sample_rate_hz", fs, Bound::Positive).map_err(|e| e.with_origin(SIGNAL))?;
    if sc.site.is_layered() && sc.green == GreenFunction::Full {
        if roughness.is_some() {
            return Err(Error::Usage(
                "terrain roughness in a pass-by on layered ground is not modelled (the modal pass-by follows \
                 the track lines only): drop the roughness, or offset_m for the stationary signal"
                    .into(),
            ));
        }
        let layered = sc.layered();
        let constant_q = layered
            .layers
            .iter()
            .map(|l| &l.material)
            .chain(std::iter::once(&layered.half_space))
            .any(|g| matches!(g.damping(), crate::model::Damping::ConstantQ { .. }));
        if constant_q {
            return Err(Error::Usage(
                "a pass-by on layered ground with damping = \"constant-q\" is not modelled (the modal \
                 pass-by follows the modes' poles with a constant loss factor): give the layers a \
                 loss_factor, or drop --offset for the stationary signal"
                    .into(),
            ));
        }
        return super::modal_pass_by::pass_by(sc, pass, fs).map(|r| with_engine(sc, pass, r));
    }
    let fir = Decimator::new(OVERSAMPLE);
    let half = fir.half_len();
    let fs_int = OVERSAMPLE as f64 * fs;
    // The internal record: from `half` internal samples before t = 0 to
    // `half` after the last output sample, so that every output sample
    // sees the whole filter.
    let (n_out, internal) = received(sc, pass, fs, fs_int, half, roughness, usize::MAX)?;
    let samples = fir.decimate(&internal, n_out);
    let record = Record {
        sample_rate_hz: fs,
        start_s: 0.0,
        samples,
        unit: Unit::VelocityMS,
    };
    Ok(with_engine(sc, pass, record))
}

/// `record` with the vehicle's engine tones added, if it has an engine.
fn with_engine(sc: &Scenario, pass: &PassBy, mut record: Record) -> Record {
    if let Some(engine) = sc.vehicle.engine() {
        let n = record.samples.len();
        let tones = engine_pass_by(sc, engine, pass, record.sample_rate_hz, n);
        record
            .samples
            .iter_mut()
            .zip(&tones)
            .for_each(|(x, y)| *x += y);
    }
    record
}

/// The engine's tones in a pass-by ([`crate::model::engine`]), m/s, at
/// t_k = k/f_s, k < `n`: the source at the middle of the axles,
/// x_e(τ) = from + Vτ − E_1N/2, at height h, runs over the drive (faded as
/// the track input is); the sound emitted at τ reaches the sensor at
/// t = τ + r(τ)/c_air, r = (x_e² + offset² + h²)^{1/2} (solved by Newton:
/// g′ = 1 + V x_e/(r c_air) > 0), with the spherical spreading and
/// absorption of r(τ) and the coupling at the emitted frequency. The delay
/// makes the Doppler shift f_m/(1 − V cos θ/c_air). Left out: the moving
/// monopole's convective amplification (a factor within 1 ± V/c_air, 1.1 %
/// at 3.9 m/s) and the coupling's change over the shift. Only tones whose
/// highest received frequency stays below f_s/2 are kept.
fn engine_pass_by(
    sc: &Scenario,
    engine: &crate::model::Engine,
    pass: &PassBy,
    fs: f64,
    n: usize,
) -> Vec<f64> {
    let v = sc.vehicle.speed_m_s();
    let c = engine.atmosphere().speed_of_sound_m_s();
    let drive_s = (pass.to_m - pass.from_m) / v;
    let middle = 0.5
        * sc.vehicle
            .axles()
            .positions_m()
            .last()
            .copied()
            .unwrap_or(0.0);
    let side = pass.offset_m.hypot(engine.height_m());
    let f0 = engine.fundamental_hz();
    let tones: Vec<(f64, f64)> = engine
        .levels_db()
        .iter()
        .enumerate()
        .map(|(i, &l)| ((i + 1) as f64 * f0, l))
        .filter(|(f, _)| f / (1.0 - v / c) < 0.5 * fs)
        .collect();
    let x_of = |tau: f64| pass.from_m + v * tau - middle;
    let mut tau = 0.0;
    (0..n)
        .map(|k| {
            let t = k as f64 / fs;
            for _ in 0..4 {
                let x = x_of(tau);
                let r = x.hypot(side);
                tau -= (tau + r / c - t) / (1.0 + v * x / (r * c));
            }
            let fade = fade(tau, drive_s);
            if fade == 0.0 {
                return 0.0;
            }
            let r = x_of(tau).hypot(side);
            fade * tones
                .iter()
                .map(|&(f, l)| {
                    engine.coupling().at(f)
                        * engine.pressure_at(l, f, r)
                        * (TAU * f * tau).rem_euclid(TAU).cos()
                })
                .sum::<f64>()
        })
        .collect()
}

/// [`pass_by`] on homogeneous ground with the Green's function's first
/// arrival only (the Rayleigh pole of the full wave field): the oracle of
/// the modal pass-by's homogeneous limit.
#[cfg(test)]
pub(super) fn pass_by_first_arrival(sc: &Scenario, pass: &PassBy, fs: f64) -> Result<Record> {
    let fir = Decimator::new(OVERSAMPLE);
    let half = fir.half_len();
    let (n_out, internal) = received(sc, pass, fs, OVERSAMPLE as f64 * fs, half, None, 1)?;
    Ok(Record {
        sample_rate_hz: fs,
        start_s: 0.0,
        samples: fir.decimate(&internal, n_out),
        unit: Unit::VelocityMS,
    })
}

/// The Rayleigh wave's speed a pass-by of `sc` uses, m/s: the scenario's
/// c_R for Eq 11, the exact root for the full wave field.
pub fn rayleigh_speed(sc: &Scenario) -> f64 {
    match sc.green {
        GreenFunction::Rayleigh => sc.ground().wave_speeds(sc.rayleigh).c_r,
        GreenFunction::Full => {
            sc.ground()
                .wave_speeds(crate::model::RayleighSpeed::Exact)
                .c_r
        }
    }
}

/// Internal oversampling of the pass-by: the receive step interpolates in
/// time (Catmull-Rom, error ~60 ν⁴ at ν cycles per sample), so it runs at
/// 4 f_s, where everything below the output's f_s/2 has ν < 1/8, and the
/// result is filtered and decimated to f_s by [`Decimator`].
pub const OVERSAMPLE: usize = 4;

/// How long each end of a drive of `drive_s` fades: [`FADE_S`], or a
/// quarter of the drive if shorter, s.
fn fade_s(drive_s: f64) -> f64 {
    FADE_S.min(0.25 * drive_s)
}

/// The raised-cosine fade of the drive's input at emission time τ (0 at
/// the start of the drive, which lasts `drive_s`): 0 outside the drive,
/// rising over [`fade_s`] at both ends, 1 between.
pub(super) fn fade(tau: f64, drive_s: f64) -> f64 {
    let fade = fade_s(drive_s);
    let edge = tau.min(drive_s - tau);
    if edge <= 0.0 {
        0.0
    } else if edge < fade {
        0.5 * (1.0 - (std::f64::consts::PI * edge / fade).cos())
    } else {
        1.0
    }
}

/// How far below its lowest line the pass-by keeps the faded input's
/// spectrum (tapered over the outer half: `cut_below`), Hz: 50 Hz
/// for a 1 s fade, as 1/F for a fade F ([`fade_s`]). The raised cosine's
/// rise is a half-sine pulse in its derivative, so a faded line leaks
/// about 1/(8π f³ F²) of itself at f from the line (3e-7 at 50 Hz for
/// F = 1 s). That leakage and the DFT's rounding (1e-16 of the lines) are
/// all the input holds away from its lines, and below them the ground
/// passes both far better than a tread line it attenuates by tens of
/// e-folds: a fast Fuchs 30 m from the path (572 Hz, e^{−39}) gave a
/// record whose power was 99.9999% a 7-16 Hz hump from the fades and the
/// rounding, the line 1e-9 of it. The band is narrow because the leakage
/// it keeps is boosted too, by e^{γ 2π Δf ρ/c_R} against the line: with
/// 100 Hz, a noise-free 200 Hz truck tread 32.5 m away carried leakage at
/// 100 Hz, 100 dB down, that the comb took for f_tr/2. It is no narrower
/// because a track line below it (a light tracked vehicle's 43 Hz) then
/// keeps its record as it was.
pub(super) fn line_band_hz(drive_s: f64) -> f64 {
    LINE_BAND_HZ_S / fade_s(drive_s)
}

/// [`line_band_hz`] times the fade's length, Hz s.
const LINE_BAND_HZ_S: f64 = 50.0;

/// The input lines under a wheel, z_max c_m for m = 0 … M (the profile's
/// series, PHYSICS.md's convention, without its mean), every line below the
/// band edge [`BAND_EDGE`] × `fs_out` (so that nothing folds back).
pub(super) fn input_lines(sc: &Scenario, fs_out: f64) -> Vec<Complex64> {
    let f_tr = sc.vehicle.track_hz();
    let m_max = ((BAND_EDGE * fs_out / f_tr) * (1.0 - COUNT_SLACK)).floor() as usize;
    let z_max = sc.vehicle.profile().height_m();
    let shape = sc.vehicle.profile().shape();
    (0..=m_max)
        .map(|m| z_max * shape.coefficient(m).filter(|_| m > 0).unwrap_or_default())
        .collect()
}

/// Weights the bins of `spectrum` (bin k at k `df` Hz) by a raised cosine
/// in their distance below `f_lo` (the lowest line): 1 down to `band`/2
/// below it, 0 from `band` below, and every bin above `f_lo` kept whole.
/// Below the lowest line the ground boosts the fades' leakage against the
/// lines; above it, it attenuates the leakage against the line below, so
/// only that end is cut. A sharp cut would put a spectral edge there,
/// which in a noise-free record reads as a faint line (a truck's 200 Hz
/// tread cut 100 Hz below: a "harmonic" at 100 Hz, 114 dB down, that made
/// the comb take f_tr/2).
fn cut_below(spectrum: &mut [Complex64], f_lo: f64, df: f64, band: f64) {
    let half = 0.5 * band;
    for (k, x) in spectrum.iter_mut().enumerate() {
        let delta = f_lo - k as f64 * df;
        if delta >= band {
            *x = Complex64::new(0.0, 0.0);
        } else if delta > half {
            *x *= 0.5 * (1.0 + (std::f64::consts::PI * (delta - half) / half).cos());
        }
    }
}

/// The pass-by received at `fs_int` (= [`OVERSAMPLE`] × `fs`) on t_k =
/// (k − `margin`)/fs_int, for the output record of n_out samples at `fs`
/// plus `margin` internal samples on both sides, from the first
/// `arrivals_kept` arrivals of the Green's function. The emitted force is
/// band-limited below 0.55 `fs` (the decimator's stop band).
fn received(
    sc: &Scenario,
    pass: &PassBy,
    fs_out: f64,
    fs: f64,
    margin: usize,
    roughness: Option<(&crate::model::Roughness, u64)>,
    arrivals_kept: usize,
) -> Result<(usize, Vec<f64>)> {
    let v = sc.vehicle.speed_m_s();
    let drive_s = (pass.to_m - pass.from_m) / v;
    let delays: Vec<f64> = sc
        .vehicle
        .axles()
        .positions_m()
        .iter()
        .map(|e| e / v)
        .collect();
    let last_delay = delays.last().copied().unwrap_or(0.0);
    let dist = |x: f64| x.hypot(pass.offset_m);
    let rho_max = dist(pass.from_m).max(dist(pass.to_m)).max(dist(
        pass.from_m
            - sc.vehicle
                .axles()
                .positions_m()
                .last()
                .copied()
                .unwrap_or(0.0),
    ));
    // The latest arrival is the Rayleigh wave's (c_R < c_t < c_l; a leaky
    // zero is faster); the full wave field uses the exact c_R.
    let c_r = rayleigh_speed(sc);
    let out_s = drive_s + last_delay + rho_max / c_r;
    let n = (out_s + 2.0 * PAD_S) * fs;
    if n.is_nan() || n > MAX_SAMPLES as f64 {
        return Err(Error::Usage(format!(
            "the pass-by lasts {out_s:.1} s (from_m {} to to_m {} at {v} m/s, plus the travel time) and would need \
             {n:.3e} samples at sample_rate_hz {fs_out} Hz (computed at {OVERSAMPLE} x that rate), more than \
             {MAX_SAMPLES}: shorten the drive or lower the rate",
            pass.from_m, pass.to_m
        )));
    }
    if fs_out <= 2.0 * sc.vehicle.track_hz() {
        return Err(Error::invalid(
            SIGNAL,
            "sample_rate_hz",
            fs_out,
            format!("must exceed 2 V/a = {:.1} Hz", 2.0 * sc.vehicle.track_hz()),
        ));
    }

    // Emission grid τ_j = −PAD + j/fs covering the drive of every axle.
    let n_emit = next_smooth(((drive_s + 2.0 * PAD_S) * fs).ceil() as usize + 4);
    let d = n_emit as f64 / fs;
    let tau0 = -PAD_S;
    // The input under a wheel over the drive: the half-sine train's lines
    // (PHYSICS.md's series) below the band edge — so nothing above it
    // folds back — without its mean (a static offset, not a vibration),
    // faded in and out by a raised cosine over FADE_S at the ends of the
    // drive. A train switched on and off like a step rings the wheel hop
    // and radiates a broadband burst from --from and --to that can exceed
    // the lines themselves by orders of magnitude.
    let df = 1.0 / d;
    let f_tr = sc.vehicle.track_hz();
    let lines = input_lines(sc, fs_out);
    // Local time u = τ + from/V, zero when the first axle is at x = 0,
    // the closest approach (the train's phase as in Eq 1 over a window
    // centred there): the links lie where they lie on the ground, whatever
    // the drive's ends.
    let mut z = sum_of_lines(TAU * f_tr, &lines, tau0 + pass.from_m / v, fs, n_emit);
    if let Some((r, seed)) = roughness {
        // Band-limited like the lines, so that nothing folds back.
        let rough = r.input_samples(
            n_emit,
            fs,
            v,
            sc.vehicle.contact_length_m(),
            seed,
            BAND_EDGE * fs_out,
        )?;
        z.iter_mut().zip(&rough).for_each(|(x, y)| *x += y);
    }
    for (j, x) in z.iter_mut().enumerate() {
        *x *= fade(tau0 + j as f64 / fs, drive_s);
    }
    let mut zk = real_dft(&z);
    let lowest = lines.iter().position(|c| c.norm() > 0.0);
    if let (None, Some(m)) = (roughness, lowest) {
        // Nothing far below the lowest line (`line_band_hz`: there the
        // input is its fades' leakage and the DFT's rounding, which the
        // ground would pass where it attenuates a tread line by tens of
        // e-folds).
        cut_below(&mut zk, m as f64 * f_tr, df, line_band_hz(drive_s));
    }
    // The axle force spectrum on the DFT grid (through the vehicle's body).
    let force: Vec<Complex64> = zk
        .iter()
        .enumerate()
        .map(|(k, x)| x * sc.vehicle.axle_force_per_input(TAU * k as f64 * df))
        .collect();

    // The ladder of distances and, per arrival, the filtered signals.
    // The moving source (below): the Rayleigh arrival's loss is looked up
    // at ρ/β, β = 1 − V cos θ/c_R within 1 ± V/c_R, so the ladder spans
    // that much more on both sides.
    let mach = v / c_r;
    if mach >= 0.5 {
        return Err(Error::invalid(
            SIGNAL,
            "speed_m_s",
            v,
            format!("a pass-by needs V < c_R/2 = {:.2} m/s (the moving-source factor is far from 1 beyond)", 0.5 * c_r),
        ));
    }
    // One distance more on either side than the span needs: the
    // four-point interpolation between them (`ladder_weights`) takes
    // the neighbours of the interval too.
    let ratio = range_ratio(&force, df, sc.ground().loss_factor(), c_r, pass.offset_m);
    let rho_min = pass.offset_m / (1.0 + mach) / ratio;
    let rho_max = rho_max / (1.0 - mach);
    let steps = ((rho_max / rho_min).ln() / ratio.ln()).ceil() as usize + 2;
    let ladder: Vec<f64> = (0..=steps)
        .map(|m| rho_min * ratio.powi(m as i32))
        .collect();
    let n_out = (out_s * fs_out).ceil() as usize + 1;
    let n_int = (n_out - 1) * OVERSAMPLE + 1 + 2 * margin;
    let mut samples = vec![0.0; n_int];
    let ln_ratio = ratio.ln();
    let arrivals = Arrivals::new(sc, ladder.clone(), force.len(), df)?;
    for (g, &s) in arrivals.slowness.iter().enumerate().take(arrivals_kept) {
        let filtered: Vec<Vec<f64>> = (0..ladder.len())
            .into_par_iter()
            .map(|m| {
                let row = arrivals.row(g, m);
                real_idft(force.iter().zip(&row).map(|(f, r)| f * r).collect(), n_emit)
            })
            .collect();
        // Receive: for each output time and axle, solve t = τ + s ρ_n(τ).
        let side = pass.offset_m;
        for &delay in &delays {
            // The emission time at which the axle is at x = 0.
            let closest = delay - pass.from_m / v;
            for (k, out) in samples.iter_mut().enumerate() {
                let t = (k as f64 - margin as f64) / fs;
                // t = τ + s ρ(τ), solved in closed form (V < c_R/2 < 1/s).
                let Some(after) = emission_delay(t - closest, v, side, 1.0 / s) else {
                    continue;
                };
                let tau = closest + after;
                let x = v * after;
                let rho = (x * x + side * side).sqrt();
                // The moving source (PHYSICS.md): the emission at τ reaches
                // the sensor compressed in time by β = dt/dτ = 1 + s V x/ρ,
                // so it arrives at the received frequency ω/β and with the
                // Jacobian 1/β. Every arrival's reduced response has the
                // form ω^{3/2} Φ(ωρ): Eq 11's C ω^{3/2} e^{−γωρ/c_R}, and each
                // part of the half space's field too (its wavenumber
                // integral scales as k = ω q, the complex speeds do not
                // depend on ω), so the response at ω/β is exactly β^{−3/2}
                // times that at ω at the distance ρ/β: a factor β^{−5/2},
                // the filtered signal of ρ/β.
                let beta = 1.0 + s * v * x / rho;
                let (look, gain) = (rho / beta, 1.0 / (beta * beta * beta.sqrt()));
                let pos = (look / rho_min).ln() / ln_ratio;
                let (m, w) = ladder_weights(pos, ladder.len());
                // Axle n's force is axle 1's delayed by E_1n/V.
                let idx = (tau - delay - tau0) * fs;
                let near: f64 = (0..4)
                    .map(|k| w[k] * cubic(&filtered[m - 1 + k], idx))
                    .sum();
                *out += gain * near / rho.sqrt();
            }
        }
    }
    Ok((n_out, samples))
}

#[cfg(test)]
mod tests {
    use super::*;
    use crate::config::load_ground;
    use crate::model::Ground;

    /// `range_ratio` against its closed form. One line at bin k (all other
    /// bins zero) is its own strongest and highest bin, so the ratio is
    /// exp((ε/0.0234)^{1/4}/max(κd, 4)), κ = γω_k/c_R, clamped to
    /// [`FINEST_RATIO`, `RANGE_RATIO`]: lossless or near (κd < 15) gives
    /// the coarse 3%; κd = 40 gives exp(0.4547/40) = 1.01143; κd = 200
    /// gives the floor. A second line 1e-4 of the first, above it, is below
    /// ε of the peak and does not count; at 1e-1 of it, it does. No signal
    /// at all (every bin zero or NaN) gives the coarse ratio, and a NaN bin
    /// beside a line is passed over: never a NaN ratio.
    #[test]
    fn range_ratio_follows_the_highest_received_line() {
        let (df, c_r, d) = (0.5, 137.0, 40.0);
        let n = 2000;
        let at = |lines: &[(usize, f64)]| {
            let mut f = vec![Complex64::new(0.0, 0.0); n];
            for &(k, a) in lines {
                f[k] = Complex64::new(a, 0.0);
            }
            f
        };
        let k = 900; // 450 Hz
        let kappa_d = |loss: f64, k: usize| loss * TAU * k as f64 * df * d / c_r;
        let expect = |kd: f64| {
            ((LADDER_ERROR / 0.0234).powf(0.25) / kd.max(4.0))
                .exp()
                .clamp(FINEST_RATIO, RANGE_RATIO)
        };
        assert!(((LADDER_ERROR / 0.0234).powf(0.25) - 0.4547).abs() < 1e-4);
        // Lossless: the coarse ratio.
        assert_eq!(range_ratio(&at(&[(k, 1.0)]), df, 0.0, c_r, d), RANGE_RATIO);
        for kd in [10.0, 40.0, 80.0, 200.0] {
            let loss = kd / kappa_d(1.0, k);
            let r = range_ratio(&at(&[(k, 1.0)]), df, loss, c_r, d);
            assert!((r - expect(kd)).abs() < 1e-12, "κd {kd}: {r}");
        }
        assert!((expect(40.0) - 1.01143).abs() < 1e-5);
        assert_eq!(expect(10.0), RANGE_RATIO);
        assert_eq!(expect(200.0), FINEST_RATIO);
        // A line above the first: it sets the ratio only when received at
        // ε of the peak or more. Its received amplitude relative to the
        // first is a (ω₂/ω₁)^{3/2} e^{−κ₂d + κ₁d}; at loss giving κ₁d = 20
        // and k₂ = 1.1 k₁ that is a × 1.154 × e^{−2}.
        let loss = 20.0 / kappa_d(1.0, k);
        let k2 = 990;
        let weak = range_ratio(&at(&[(k, 1.0), (k2, 1e-4)]), df, loss, c_r, d);
        assert!((weak - expect(20.0)).abs() < 1e-12, "{weak}");
        let strong = range_ratio(&at(&[(k, 1.0), (k2, 1e-1)]), df, loss, c_r, d);
        assert!((strong - expect(22.0)).abs() < 1e-12, "{strong}");
        // No signal.
        assert_eq!(range_ratio(&at(&[]), df, 0.05, c_r, d), RANGE_RATIO);
        let nan = vec![Complex64::new(f64::NAN, 0.0); n];
        assert_eq!(range_ratio(&nan, df, 0.05, c_r, d), RANGE_RATIO);
        let mut beside = at(&[(k, 1.0)]);
        beside[10] = Complex64::new(f64::NAN, 0.0);
        let r = range_ratio(&beside, df, loss, c_r, d);
        assert!((r - expect(20.0)).abs() < 1e-12, "{r}");
    }

    /// The ladder's interpolation against the closed form it interpolates:
    /// Eq 11's reduced response varies with ρ as e^{−γωρ/c_R}. On a ladder
    /// of [`RANGE_RATIO`] from 4 m, for the tread and track lines of sand
    /// (γ = 0.05 and 0.15, c_R = 137 m/s, 20-700 Hz) at every ρ of 5-60 m
    /// where x = (γω/c_R) ρ ln r ≤ 1.5 (about γωΔρ/c_R, Δρ the ladder's
    /// step there), the interpolated value is within the cubic's remainder
    /// bound (0.0234 |g⁗| in the ladder's index, `ladder_weights`: about
    /// x⁴ × 0.0234, with the terms of the geometric spacing and the
    /// stencil's e^{2x}) plus 1e-12 of the exact one. At
    /// the independent checker's worst case (a 327 Hz tread line at 30 m
    /// on γ = 0.05, where the former linear interpolation on a 5% ladder
    /// overshot by 1.35 dB) the error is below 0.05 dB, and the linear
    /// interpolation on this same ladder would be off by more than 0.15 dB
    /// (so the test tells the two apart).
    #[test]
    fn ladder_interpolation_of_the_loss() {
        let c = 137.0;
        let ladder: Vec<f64> = (0..100).map(|m| 4.0 * RANGE_RATIO.powi(m)).collect();
        let ln_r = RANGE_RATIO.ln();
        let interp = |a: f64, rho: f64| {
            let (m, w) = ladder_weights((rho / ladder[0]).ln() / ln_r, ladder.len());
            (0..4)
                .map(|k| w[k] * (-a * ladder[m - 1 + k]).exp())
                .sum::<f64>()
        };
        let linear = |a: f64, rho: f64| {
            let pos = (rho / ladder[0]).ln() / ln_r;
            let m = pos.floor() as usize;
            let s = pos - m as f64;
            (1.0 - s) * (-a * ladder[m]).exp() + s * (-a * ladder[m + 1]).exp()
        };
        for gamma in [0.05, 0.15] {
            for f in [20.0, 50.0, 100.0, 327.0, 500.0, 700.0] {
                let a = gamma * TAU * f / c;
                for i in 0..=2200 {
                    let rho = 5.0 + 0.025 * i as f64;
                    let x = a * rho * ln_r;
                    if x > 1.5 {
                        continue;
                    }
                    // g(u) = e^{−aρ₀ r^u}: g⁗ = ln⁴r (y⁴ − 6y³ + 7y² − y) g,
                    // y = aρ, taken at most e^{2x} larger over the stencil.
                    let fourth = x.powi(4)
                        + 6.0 * ln_r * x.powi(3)
                        + 7.0 * ln_r.powi(2) * x * x
                        + ln_r.powi(3) * x;
                    let bound = 0.0234 * fourth * (2.0 * x).exp();
                    let exact = (-a * rho).exp();
                    let err = (interp(a, rho) / exact - 1.0).abs();
                    assert!(
                        err <= 1.05 * bound + 1e-12,
                        "γ {gamma} f {f} ρ {rho}: {err:e} (aρ ln r {x}, bound {bound:e})"
                    );
                }
            }
        }
        let a = 0.05 * TAU * 327.0 / c;
        let db = |v: f64| 20.0 * v.log10();
        let (mut cubic_worst, mut linear_worst) = (0.0f64, 0.0f64);
        for i in 0..=400 {
            let rho = 28.0 + 0.01 * i as f64;
            let exact = (-a * rho).exp();
            cubic_worst = cubic_worst.max(db(interp(a, rho) / exact).abs());
            linear_worst = linear_worst.max(db(linear(a, rho) / exact).abs());
        }
        assert!(cubic_worst < 0.05, "{cubic_worst} dB");
        assert!(linear_worst > 0.15, "{linear_worst} dB");
    }

    /// The closed-form emission delay against its definition: c (t − s) =
    /// ρ(s), ρ = (v²s² + d²)^{1/2}, s < t, for v/c from 0 to 0.9 and t
    /// from −60 s to 60 s through t = d/c (to 1e-12 of ρ plus c ulps of t);
    /// None from v = c on.
    #[test]
    fn emission_delay_solves_the_retarded_time() {
        let c = 137.0;
        for ratio in [0.0, 0.05, 0.3, 0.5, 0.9] {
            for d in [0.3, 9.7, 50.0] {
                let v = ratio * c;
                for i in 0..=1200 {
                    let t = -60.0 + 0.1 * i as f64 + d / c * (i % 2) as f64;
                    let s = emission_delay(t, v, d, c).unwrap();
                    let rho = (v * v * s * s + d * d).sqrt();
                    assert!(s < t);
                    let tol = 1e-12 * rho + 4e-16 * c * (1.0 + t.abs());
                    assert!((c * (t - s) - rho).abs() < tol, "v {v} d {d} t {t}");
                }
            }
        }
        assert!(emission_delay(1.0, c, 5.0, c).is_none());
        assert!(emission_delay(1.0, 2.0 * c, 5.0, c).is_none());
    }

    /// The full-wave pass-by's arrivals, computed on the coarse grid and
    /// interpolated, put back together (each times e^{−iωsρ}/√ρ) equal the
    /// half space's v_z/F computed at the bin, near and far, to 1e-3 of the
    /// largest value at that distance, for the paper's sand, for a
    /// Poisson ratio of 0.45 (a leaky zero among the arrivals), and for the
    /// sand with constant Q (Q_p = 20, Q_s = 10, f_ref = 50 Hz: each
    /// arrival dispersive, reduced by its slowness at f_ref), for Eq 11 as
    /// well as the full wave field.
    #[test]
    fn arrivals_reassemble_the_wave_field() {
        for (sigma, constant_q) in [(0.25, false), (0.45, false), (0.25, true)] {
            let ground = *load_ground("sand").unwrap().0.ground();
            let ground = Ground::new(
                ground.density_kg_m3(),
                ground.shear_modulus_pa(),
                sigma,
                ground.loss_factor(),
            )
            .unwrap();
            let ground = if constant_q {
                ground.with_constant_q(20.0, 10.0, 50.0).unwrap()
            } else {
                ground
            };
            let sc = Scenario {
                site: ground.into(),
                green: GreenFunction::Full,
                ..crate::figures::paper_scenario("leopard1").unwrap().0
            };
            let ladder = [11.8, 30.0, 100.0];
            let (n, df) = (6001, 0.0371);
            let parts = Arrivals::new(&sc, ladder.to_vec(), n, df).unwrap();
            assert_eq!(parts.slowness.len(), if sigma > 0.4 { 4 } else { 3 });
            let lamb = LambGreen::new(sc.ground());
            for (m, &rho) in ladder.iter().enumerate() {
                let bins: Vec<usize> = (1..n).step_by(53).collect();
                let exact: Vec<Complex64> = bins
                    .iter()
                    .map(|&k| lamb.velocity_per_force(TAU * k as f64 * df, rho))
                    .collect();
                let max = exact.iter().map(|v| v.norm()).fold(0.0, f64::max);
                let rows: Vec<_> = (0..parts.slowness.len()).map(|g| parts.row(g, m)).collect();
                for (&k, e) in bins.iter().zip(&exact) {
                    let w = TAU * k as f64 * df;
                    let sum: Complex64 = rows
                        .iter()
                        .zip(&parts.slowness)
                        .map(|(row, s)| {
                            row[k] * Complex64::from_polar(1.0 / rho.sqrt(), -w * s * rho)
                        })
                        .sum();
                    assert!(
                        (sum - e).norm() <= 1e-3 * max,
                        "σ {sigma}, constant Q {constant_q}, {rho} m, {:.2} Hz: {sum} vs {e}",
                        k as f64 * df
                    );
                }
            }
            if constant_q {
                let sc = Scenario {
                    green: GreenFunction::Rayleigh,
                    ..sc
                };
                let parts = Arrivals::new(&sc, ladder.to_vec(), n, df).unwrap();
                let eq11 = RayleighGreen::new(sc.ground(), sc.rayleigh);
                for (m, &rho) in ladder.iter().enumerate() {
                    let row = parts.row(0, m);
                    for k in (1..n).step_by(53) {
                        let w = TAU * k as f64 * df;
                        let e = eq11.velocity_per_force(w, rho);
                        let back = row[k]
                            * Complex64::from_polar(1.0 / rho.sqrt(), -w * rho * parts.slowness[0]);
                        assert!(
                            (back - e).norm() <= 1e-12 * e.norm(),
                            "Eq 11, {rho} m, bin {k}"
                        );
                    }
                }
            }
        }
    }
}
