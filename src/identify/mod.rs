//! What drove past? The inverse of the model (issue 15): from a record,
//! the track (or tread) line f_tr = V/a and its harmonics, and for a
//! pass-by the speed V, pitch a and path offset d from the Doppler curve,
//! the closest approach, and the library vehicle that best explains the
//! line spectrum.
//!
//! # Method (docs/identify.md has the full account)
//!
//! 1. **Strongest line and its track.** Short Hann frames (0.5 s); the
//!    strongest whitened spectral peak of the record (power over a
//!    block-median noise floor, [`spectra`]), followed through the frames
//!    within ±[`MAX_MACH`] of its frequency: g(t).
//! 2. **Harmonic comb, Doppler-compensated.** Every harmonic of a moving
//!    source shares its Doppler factor β(t), so harmonic n of f_tr sits at
//!    (n/n_s) g(t) if g is harmonic n_s. For each hypothesis n_s ∈ {1, 2,
//!    4, 6, 8} the mean whitened power L_n at (n/n_s) g(t) is scored over
//!    the half-sine train's excited orders n ∈ {1, 2, 4, 6, …} (PHYSICS.md:
//!    the odd harmonics above the first are absent), each predicted line
//!    adding ln L_n − ln [`LINE_MIN`]: a predicted line that is absent
//!    costs, so the sub-harmonic comb f_tr/2 (which also fits every even
//!    line, but predicts absent lines at f_tr/2, 3f_tr/2…) loses (a comb
//!    fit in the manner of the harmonic-sum pitch estimators, Hermes 1988,
//!    with a penalty for predicted but absent partials).
//! 3. **Tracks of every detected harmonic** with frames matched to the
//!    sweep rate (T = 0.7/√|df/dt|, 0.1-2 s), the peak refined by a
//!    parabola, σ_f from the Cramér-Rao bound ([`spectra::frequency_sigma`]);
//!    each point divided by its order is a point of the fundamental's
//!    track.
//! 4. **Pass-by or not.** The Doppler curve ([`doppler`]) fitted to the
//!    track by least squares in (τ₀, f₀, V, d): a pass-by when V is
//!    significant (V ≥ 5σ_V and ≥ [`MIN_SPEED`]) and the closest approach
//!    lies inside the track. Then f_tr = f₀, a = V/f₀, f_a,r = f₀/(1 ∓ V/c_R).
//!    A record with no pass-by is fitted again with each point's σ widened
//!    for the axles' wander, σ² + k² f′(t)² ([`doppler::widen`]): the
//!    frames' peak jumps between the axles' delayed copies where the track
//!    of a fine tread under a long wheelbase breaks at the nulls of the
//!    axle sum. If V is still not significant, the record is a pass-by
//!    when the fitted sweep across the track is (`Tracked::swept`, V held
//!    within ±[`MAX_MACH`]), f_tr then the track's mean frequency. Otherwise the record is stationary: f_tr from the whole record's
//!    harmonic peaks, f_tr = Σ n f_n w_n / Σ n² w_n (w_n = 1/σ_n²), and V
//!    and a cannot be separated.
//!    Optionally (step 4d, [`coherent`], `Options::coherent`, off by
//!    default: measured worse on the noisy campaign) the pass-by's curve is
//!    refined on the record's samples by variable projection.
//!    Then (step 4e, [`axlefit`], `Options::layout`, on by default since
//!    2026-12-23 and in `seisig identify`; only for a track pitch, V/f₀ ≥
//!    `classify::TRACKED_PITCH_M`) the pass-by is refitted to the record's
//!    harmonics with the axle layout as unknowns: N delayed copies of the
//!    first axle's signal, one complex gain per harmonic, started from
//!    step 4d's refinement and from the track's fit. Before it, for a
//!    wheeled pass-by (step 4f, [`wheeled`], `Options::wheeled`, off by
//!    default), every axle's burst gets its own complex gain per harmonic
//!    (no sub-period alias of the delays), V on a ladder along the valley
//!    of equal slope.
//! 5. **Class** ([`classify`]): each library vehicle at the estimated speed
//!    (stationary: at V = f_tr a of its own pitch), its line spectrum
//!    ([`crate::signal::SteadyState`]) against the observed line
//!    amplitudes with gain and range fitted, plus the pitch misfit.
//!
//! Not identified: no comb (the strongest line does not persist, or a
//! single line that does not move — a sine is not a track comb), or no
//! library member fits.

pub mod axlefit;
pub mod classify;
pub mod coherent;
pub mod doppler;
pub mod layout;
pub mod spectra;
pub mod wheeled;

use crate::model::{Site, Vehicle};
use crate::signal::Record;
use crate::{Error, Result};

pub use classify::{Candidate, Class};
pub use doppler::{Curve, Fit, Point};

/// The origin named by the identifier's errors.
pub const IDENTIFY: &str = "identify";

/// Largest Doppler factor V/c_R searched: lines are followed within
/// ±15% of their frequency at the closest approach (V up to 20 m/s on the
/// paper's sand, c_R = 137 m/s).
pub const MAX_MACH: f64 = 0.15;

/// Lowest track line searched, Hz.
pub const MIN_TRACK_HZ: f64 = 2.0;

/// A predicted harmonic counts as present when its mean whitened power,
/// over the frames of the track, is at least this (relative to noise, 1,
/// or to the higher of the two valleys half an order either side, if
/// they stand above the noise).
pub const LINE_MIN: f64 = 2.5;

/// The strongest line must stand this far over the noise (mean whitened
/// power over its track, each frame's value at the frequency its
/// neighbours predict) for a record to hold a signal at all.
pub const DETECT_MIN: f64 = 4.0;

/// Frames a track must hold at least.
pub const MIN_TRACK_FRAMES: usize = 6;

/// A track point needs this much power over the floor in its frame.
pub const POINT_SNR: f64 = 10.0;

/// Step 4f's residual, as a share of its bands' energy, above which the
/// record's line is not a pass-by's (when step 4e did not fit it): the
/// campaign's wheeled pass-bys at 10 dB in-band SNR leave at most 0.091
/// (197 of 198 fitted; the other, a truck at 9.1 m fitted 36% slow,
/// 0.457), the truck's at 5 dB 0.12 and at 0 dB 0.21 (30 trials each);
/// constant-amplitude chirps 0.29-1.0, most 0.68-0.78 (measured
/// 2026-12-24, docs/identify.md, "Chirps").
pub const MAX_BURST_RESIDUAL: f64 = 0.3;

/// A tyre tread's step-4f fit that leaves more than this share is searched
/// again off the track's valley (`wheeled::OFF_VALLEY`), the retry kept
/// when it explains more: above the 0.091 that every well-fitted campaign
/// pass-by at 10 dB leaves, below [`MAX_BURST_RESIDUAL`]. Fuchs campaign
/// trial 77 (7.7 m/s at 16.9 m, the track's slope giving d 28% high) was
/// fitted with S 0.28 on the valley and V +11%; off it, V −1.4% and d
/// −2.8% (2026-12-24, eighth session).
pub const RETRY_BURST_RESIDUAL: f64 = 0.15;

/// A pass-by's speed must be at least this (and 5σ), m/s.
pub const MIN_SPEED: f64 = 0.2;

/// Points of the first pass that seed the Doppler fit, at most.
const FIRST_FIT_POINTS: usize = 400;

/// Points the axle sum's Doppler fit uses at most (evenly spread): its
/// model costs 8 × axles emission times per point.
const AXLE_FIT_POINTS: usize = 150;

/// Times the one-axle fit's σ are widened for the axles' wander and the
/// fit repeated ([`doppler::widen`]).
const WANDER_PASSES: usize = 2;

/// Frames of the first stage, s.
const FRAME_S: f64 = 0.5;

/// Frames of the second look at a record with one line, s.
const LONG_FRAME_S: f64 = 4.0;

/// Above this the first stage's frames are shortened, Hz.
const FAST_HZ: f64 = 80.0;

/// Excited orders of the half-sine train at most.
const MAX_ORDER: usize = 16;

/// What the identifier needs besides the record.
#[derive(Debug, Clone)]
pub struct Options {
    /// Rayleigh wave speed c_R, m/s.
    pub rayleigh_speed_m_s: f64,
    /// The site the library's spectra are computed on (loss factor, Green's function).
    pub site: Site,
    /// The vehicles to rank: (name, vehicle).
    pub library: Vec<(String, Vehicle)>,
    /// Refine a pass-by's Doppler curve on the record's samples
    /// ([`coherent`], step 4d); false keeps the fit to the track of
    /// spectral peaks (steps 4-4c), for comparison.
    pub coherent: bool,
    /// Refit a pass-by with the axle layout as unknowns of the
    /// record-level model ([`axlefit`], step 4e), started from step 4d's
    /// refinement; `seisig identify` sets it (the default path); false
    /// keeps steps 4-4d, for comparison.
    pub layout: bool,
    /// Refit a wheeled vehicle's pass-by (a pitch under
    /// `classify::TRACKED_PITCH_M`, or one found only with the widened σ
    /// or the sweep test of step 4c) with every axle's burst its own
    /// complex gain per harmonic ([`wheeled`], step 4f); `seisig identify`
    /// sets it (the default path since the evening of 2026-12-23).
    pub wheeled: bool,
}

/// An estimate with its one-sigma uncertainty and how it was made.
#[derive(Debug, Clone, PartialEq, serde::Serialize)]
pub struct Estimate {
    /// The value.
    pub value: f64,
    /// One standard deviation.
    pub uncertainty: f64,
    /// How it was obtained.
    pub method: String,
}

impl Estimate {
    fn new(value: f64, uncertainty: f64, method: &str) -> Self {
        Estimate {
            value,
            uncertainty,
            method: method.into(),
        }
    }
}

/// One harmonic of the comb.
#[derive(Debug, Clone, PartialEq, serde::Serialize)]
pub struct Harmonic {
    /// Order n (1, 2, 4, 6, …).
    pub order: usize,
    /// n f_tr, Hz (at the closest approach for a pass-by).
    pub frequency_hz: f64,
    /// Mean whitened power over the track, dB over the noise.
    pub strength_db: f64,
    /// At least [`LINE_MIN`].
    pub present: bool,
}

/// The Doppler analysis of a pass-by.
#[derive(Debug, Clone, PartialEq, serde::Serialize)]
pub struct PassByEstimate {
    /// Time the vehicle is nearest the sensor (emission time τ₀), s on the record's clock.
    pub closest_approach_s: Estimate,
    /// Time its waves from there arrive, τ₀ + d/c_R, s.
    pub arrival_s: f64,
    /// Approaching frequency of the fundamental, f₀/(1 − V/c_R), Hz.
    pub approach_hz: Estimate,
    /// Receding frequency, f₀/(1 + V/c_R), Hz.
    pub recede_hz: Estimate,
    /// Speed V = c_R (f_a − f_r)/(f_a + f_r), m/s.
    pub speed_m_s: Estimate,
    /// Pitch a = V/f_tr, m.
    pub pitch_m: Estimate,
    /// Offset of the path from the sensor, m.
    pub offset_m: Estimate,
    /// Reduced χ² of the Doppler fit.
    pub reduced_chi2: f64,
    /// Track points fitted.
    pub points: usize,
    /// The axle layout, when the harmonics' modulation shows one.
    pub axle_layout: Option<AxleLayout>,
    /// The axles of the record-level fit (step 4e or 4f), when one was kept.
    pub axles: Option<FittedAxles>,
}

/// The axles a record-level fit (step 4e or 4f) found: its delays
/// D_n = E_1n/V at the fitted speed.
#[derive(Debug, Clone, PartialEq, serde::Serialize)]
pub struct FittedAxles {
    /// Every axle's distance behind the first (the first 0), m.
    pub positions_m: Vec<f64>,
    /// One spacing was fitted for all (a track's road wheels).
    pub evenly_spaced: bool,
    /// The step of docs/identify.md that fitted them: "4e" (a track's
    /// pitch: one gain per harmonic) or "4f" (a tyre tread: each axle its
    /// own gains).
    pub step: String,
    /// Which fit.
    pub method: String,
}

/// An estimated axle layout: N evenly spaced axles.
#[derive(Debug, Clone, PartialEq, serde::Serialize)]
pub struct AxleLayout {
    /// Number of axles.
    pub axles: usize,
    /// The spacing, m.
    pub spacing_m: Estimate,
    /// A single axle's misfit of the amplitudes over this layout's.
    pub misfit_ratio: f64,
}

/// Everything `identify` found.
#[derive(Debug, Clone, PartialEq, serde::Serialize)]
pub struct Identification {
    /// A track comb was found.
    pub detected: bool,
    /// One line for the reader: what was found, or why not.
    pub verdict: String,
    /// The track fundamental f_tr, Hz.
    pub track_hz: Option<Estimate>,
    /// The comb's harmonics (all predicted orders in the band).
    pub harmonics: Vec<Harmonic>,
    /// The Rayleigh wave speed used, m/s.
    pub rayleigh_speed_m_s: f64,
    /// The strongest line's frequency g*, Hz (step 1: the record's
    /// strongest spectral peak, followed through the frames), when there
    /// is one: what a refusal names ("the strongest line (… Hz) …").
    pub strongest_line_hz: Option<f64>,
    /// The Doppler analysis, for a pass-by.
    pub pass_by: Option<PassByEstimate>,
    /// For a record without a pass-by: why V and a are not given.
    pub stationary_note: Option<String>,
    /// The library ranking and the class.
    pub class: Class,
    /// The fundamental's track: (t, f / n, n).
    #[serde(skip)]
    pub track: Vec<(f64, f64, usize)>,
    /// The fitted Doppler curve.
    #[serde(skip)]
    pub curve: Option<Curve>,
}

/// A probability as a percentage for the reader: whole percent, but one
/// decimal (rounded down) between 99% and 100%, so that 0.995 is not
/// "100%".
pub fn percent(p: f64) -> String {
    let x = 100.0 * p;
    if x > 99.0 && x < 100.0 {
        format!("{:.1}%", (10.0 * x).floor() / 10.0)
    } else {
        format!("{x:.0}%")
    }
}

/// Median of a slice (not empty).
fn median(v: &mut [f64]) -> f64 {
    v.sort_by(f64::total_cmp);
    v[v.len() / 2]
}

/// The rise of a line's track that no pass-by makes: the weighted
/// least-squares line through the points (f / n against t), its rise
/// over their span when it is at least 5σ and at least the fall of a pass
/// at [`MIN_SPEED`] (2 f V/c_R). A vehicle's lines only fall
/// (f = f₀/(1 − (V/c_R) x/ρ), x/ρ from +1 to −1). Returns the line's
/// frequency at the first and last points (Hz) and their span (s).
fn rising(points: &[(doppler::Point, usize)], c: f64) -> Option<(f64, f64, f64)> {
    if points.len() < MIN_TRACK_FRAMES {
        return None;
    }
    let w = |p: &doppler::Point| p.sigma_hz.max(1e-12).powi(-2);
    let sw: f64 = points.iter().map(|(p, _)| w(p)).sum();
    let mt = points.iter().map(|(p, _)| w(p) * p.t_s).sum::<f64>() / sw;
    let mf = points.iter().map(|(p, _)| w(p) * p.f_hz).sum::<f64>() / sw;
    let stt: f64 = points
        .iter()
        .map(|(p, _)| w(p) * (p.t_s - mt).powi(2))
        .sum();
    if stt <= 0.0 {
        return None;
    }
    let slope = points
        .iter()
        .map(|(p, _)| w(p) * (p.t_s - mt) * (p.f_hz - mf))
        .sum::<f64>()
        / stt;
    let span = points[points.len() - 1].0.t_s - points[0].0.t_s;
    let rise = slope * span;
    // The points' scatter about the line sets σ (the σ_hz weights are
    // relative): σ_slope² = χ²_ν / Σw(t − t̄)².
    let nu = (points.len() - 2) as f64;
    let chi2 = points
        .iter()
        .map(|(p, _)| w(p) * (p.f_hz - mf - slope * (p.t_s - mt)).powi(2))
        .sum::<f64>()
        / nu;
    // Frames overlap by 3/4: about every second one is independent.
    let sigma = span * (2.0 * chi2.max(1.0) / stt).sqrt();
    let from = mf + slope * (points[0].0.t_s - mt);
    (rise >= 5.0 * sigma && rise >= 2.0 * mf * MIN_SPEED / c).then_some((from, from + rise, span))
}

/// Linear interpolation of a track (sorted by time), held at its ends.
fn interp(track: &[(f64, f64)], t: f64) -> f64 {
    let j = track.partition_point(|p| p.0 <= t);
    if j == 0 {
        track[0].1
    } else if j == track.len() {
        track[j - 1].1
    } else {
        let (a, b) = (track[j - 1], track[j]);
        a.1 + (b.1 - a.1) * (t - a.0) / (b.0 - a.0)
    }
}

/// The orders of the half-sine comb: 1 and the even ones.
fn orders() -> impl Iterator<Item = usize> {
    std::iter::once(1).chain((2..=MAX_ORDER).step_by(2))
}

/// The strongest line's track in the first frames: (t, g) of every frame
/// whose peak within ±MAX_MACH of the strongest frequency stands
/// [`POINT_SNR`] over the floor, cleaned of points off a running median.
fn strongest_track(
    fr: &spectra::Frames,
    floors: &[Vec<f64>],
    f_lo: f64,
    f_hi: f64,
) -> Option<(f64, Vec<(f64, f64)>)> {
    // The strongest against floors of the record's dynamic range: in a
    // noise-free record an artefact (a fade's 2 Hz transient) can stand
    // higher over its own floor than the line does over its.
    let least = spectra::least_floor(&fr.power);
    let best = fr
        .power
        .iter()
        .zip(floors)
        .filter_map(|(p, fl)| spectra::peak(p, &|k| fl[k].max(least), fr.df, f_lo, f_hi))
        .max_by(|a, b| a.snr.total_cmp(&b.snr))?;
    let g = best.frequency_hz;
    let raw: Vec<(f64, f64)> = fr
        .power
        .iter()
        .zip(floors)
        .zip(&fr.times)
        .filter_map(|((p, fl), &t)| {
            spectra::peak(
                p,
                &|k| fl[k],
                fr.df,
                g / (1.0 + MAX_MACH),
                g * (1.0 + MAX_MACH),
            )
            .filter(|q| q.snr >= POINT_SNR)
            .map(|q| (t, q.frequency_hz))
        })
        .collect();
    // A point more than 2 bins (or 2%) off the median of its 5
    // neighbours in time is noise that happened to peak in the band.
    let clean: Vec<(f64, f64)> = (0..raw.len())
        .filter(|&i| {
            let (a, b) = (i.saturating_sub(2), (i + 3).min(raw.len()));
            let mut v: Vec<f64> = raw[a..b].iter().map(|p| p.1).collect();
            (raw[i].1 - median(&mut v)).abs() <= (2.0 * fr.df).max(0.02 * g)
        })
        .map(|i| raw[i])
        .collect();
    Some((g, clean))
}

/// Mean whitened power (normalised so that noise gives 1) at `f(t_i)`
/// over frames `idx`, within ±`tol` Hz.
fn strength(fr: &spectra::Frames, floors: &[Vec<f64>], idx: &[(usize, f64)], tol: f64) -> f64 {
    let mut sum = 0.0;
    let mut bins = 1.0;
    for &(i, f) in idx {
        let (p, fl) = (&fr.power[i], &floors[i]);
        let k0 = ((f - tol) / fr.df).floor().max(1.0) as usize;
        let k1 = (((f + tol) / fr.df).ceil() as usize).min(p.len() - 1);
        if k1 < k0 {
            continue;
        }
        bins = (k1 - k0 + 1) as f64;
        sum += (k0..=k1).map(|k| p[k] / fl[k]).fold(0.0, f64::max);
    }
    // The mean of the largest of m unit exponentials is the harmonic
    // number H_m ≈ ln m + 0.577: divided by it, noise gives 1.
    let h_m = (1..=bins as usize).map(|j| 1.0 / j as f64).sum::<f64>();
    sum / idx.len().max(1) as f64 / h_m
}

/// Identify what is in `r`.
pub fn identify(r: &Record, opts: &Options) -> Result<Identification> {
    let fs = r.sample_rate_hz;
    let n = r.samples.len();
    let duration = n as f64 / fs;
    if n < 64 || duration < 1.0 {
        return Err(Error::Usage(format!(
            "the record has {n} samples at {fs} Hz ({duration:.3} s): identify needs at least 1 s and 64 samples"
        )));
    }
    if let Some(j) = r.samples.iter().position(|x| !x.is_finite()) {
        return Err(Error::Usage(format!(
            "sample {j} of the record is {}: every sample must be finite",
            r.samples[j]
        )));
    }
    let c = opts.rayleigh_speed_m_s;
    let f_top = 0.45 * fs;
    let f_lo = MIN_TRACK_HZ.max(4.0 / duration);
    let empty =
        |verdict: String, line: Option<f64>, track: Vec<(f64, f64, usize)>| Identification {
            detected: false,
            verdict,
            track_hz: None,
            harmonics: vec![],
            rayleigh_speed_m_s: c,
            strongest_line_hz: line,
            pass_by: None,
            stationary_note: None,
            class: Class::none("no track comb in the record"),
            track,
            curve: None,
        };
    // Step 1-2 in frames of 0.5 s; a record with one line then gets a
    // second look in frames of 4 s (a quarter of a shorter record), where
    // a stationary record's weaker harmonics rise 9 dB.
    let first = comb_stage(r, FRAME_S, f_lo, f_top);
    let stage = match first {
        Ok(s) if s.present.len() >= 2 => s,
        other => match (comb_stage(r, LONG_FRAME_S, f_lo, f_top), other) {
            (Ok(long), Ok(short)) if long.present.len() > short.present.len() => long,
            (_, Ok(short)) => short,
            (Ok(long), Err(_)) if long.present.len() >= 2 => long,
            (_, Err((why, line))) => return Ok(empty(why, line, vec![])),
        },
    };
    let Stage {
        g_star,
        track,
        ns,
        mut harmonics,
        present,
    } = stage;

    // Step 3: every present harmonic's track with frames matched to its sweep.
    let g_track: Vec<(f64, f64)> = track.iter().map(|&(t, g)| (t, g / ns as f64)).collect();
    let rate = g_track
        .windows(2)
        .map(|w| ((w[1].1 - w[0].1) / (w[1].0 - w[0].0)).abs())
        .collect::<Vec<_>>();
    let rate = if rate.len() >= 3 {
        // The third largest: one noisy step does not set the frames.
        let mut r = rate.clone();
        r.sort_by(|a, b| b.total_cmp(a));
        r[2]
    } else {
        0.0
    };
    let t_max = 4.0f64.min(duration / 4.0);
    // Steps 3-4 with the points' Cramér-Rao σ; a record in which they find
    // no pass-by is tried again with the σ widened for the axles' wander
    // (`doppler::widen`): the fine tread line of a wheeled vehicle under a
    // long wheelbase, whose track breaks at the nulls of the axle sum.
    // The first pass's frames follow the strongest line's track, the same
    // for both fits: computed once.
    let first =
        |order: usize, _t: f64| (0.7 / (rate * order as f64).max(1e-9).sqrt()).clamp(0.1, t_max);
    let pass1 = |order: usize, t: f64| order as f64 * interp(&g_track, t);
    let first_pass = harmonic_points(r, &present, &pass1, &first);
    let mut tracked = doppler_passes(r, &present, &first_pass, t_max, opts, Pass::Plain);
    // A provisional sweep (no fit of the points brackets its closest
    // approach) neither ends the passes nor replaces another sweep.
    for pass in [Pass::Widened, Pass::Floored] {
        if tracked.is_pass_by(c) || (tracked.sweep.is_some() && !tracked.provisional) {
            break;
        }
        let next = doppler_passes(r, &present, &first_pass, t_max, opts, pass);
        if next.is_pass_by(c) {
            tracked = next;
        } else if let Some(swept) = next.swept(c) {
            if !swept.provisional || tracked.sweep.is_none() {
                tracked = swept;
            }
        }
    }
    let track_out: Vec<(f64, f64, usize)> = tracked
        .points
        .iter()
        .map(|(p, n)| (p.t_s, p.f_hz, *n))
        .collect();
    let is_pass_by = tracked.is_pass_by(c) || tracked.sweep.is_some();
    if present.len() < 2 && !is_pass_by {
        let why = match rising(&tracked.points, c) {
            Some((from, to, span)) => format!(
                "not identified: one line with no harmonics, rising from {from:.2} to {to:.2} Hz over {span:.1} s; a pass-by's lines fall (higher approaching than receding): a chirp, not a vehicle"
            ),
            None => {
                // How long the line was heard: a short one (a far wheeled
                // pass) may hide a sweep that a longer record would show.
                let heard = match (tracked.points.first(), tracked.points.last()) {
                    (Some(a), Some(b)) => format!(" over the {:.1} s it is heard", b.0.t_s - a.0.t_s),
                    _ => String::new(),
                };
                format!(
                    "not identified: one line at {g_star:.3} Hz with no harmonics and no Doppler shift{heard}: a sine, not a track comb"
                )
            }
        };
        return Ok(empty(why, Some(g_star), track_out));
    }
    let from_pass_by = if is_pass_by {
        match pass_by_estimates(r, &tracked, opts) {
            PassByOutcome::Found(est, pb, cv) => {
                Some((est, Some(*pb), None, Some(cv), Some(cv.arrival_s(c))))
            }
            PassByOutcome::Unfitted => None,
            PassByOutcome::Refused(why) => return Ok(empty(why, Some(g_star), track_out)),
        }
    } else {
        None
    };
    let Tracked { amps, .. } = tracked;
    let (track_hz, pass_by, note, curve, t_obs) = if let Some(found) = from_pass_by {
        found
    } else {
        if present.len() < 2 {
            return Ok(empty(
                format!(
                    "not identified: one line at {g_star:.3} Hz with no harmonics, its sweep fitted by no pass-by of the axles: a sine, not a track comb"
                ),
                Some(g_star),
                track_out,
            ));
        }
        let est = stationary_track(r, &g_track, &present)?;
        (
            est,
            None,
            Some("no Doppler shift (the lines keep their frequencies): a stationary record gives f_tr = V/a but cannot separate V from a without a pass-by".into()),
            None,
            None,
        )
    };
    for h in &mut harmonics {
        h.frequency_hz = h.order as f64 * track_hz.value;
    }
    // Observed line amplitudes for the class: at the closest approach's
    // arrival for a pass-by (where β = 1 and lines are at n f_tr), the
    // median over the record otherwise.
    let observed: Vec<(usize, f64)> = amps
        .iter()
        .filter(|(_, a)| !a.is_empty())
        .map(|(order, a)| {
            let mut near: Vec<f64> = match (t_obs, &pass_by) {
                (Some(t0), Some(pb)) => {
                    let half = (0.25 * pb.offset_m.value / pb.speed_m_s.value).max(0.3);
                    a.iter()
                        .filter(|(t, _)| (t - t0).abs() <= half)
                        .map(|p| p.1)
                        .collect()
                }
                _ => a.iter().map(|p| p.1).collect(),
            };
            if near.is_empty() {
                near = a.iter().map(|p| p.1).collect();
            }
            let mut v = near;
            let mut s = v.clone();
            let top = median(&mut s);
            v.retain(|x| *x <= 4.0 * top);
            (*order, median(&mut v))
        })
        .collect();
    let class = classify::rank(&observed, track_hz.value, pass_by.as_ref(), opts, fs)?;
    let best = class
        .candidates
        .first()
        .filter(|b| b.misfit <= classify::REJECT_CHI2);
    let what = if pass_by.is_some() {
        "track comb and pass-by found"
    } else {
        "track comb found (stationary)"
    };
    let verdict = match (&class.identified, best) {
        (Some(name), _) => format!(
            "identified: {name} ({} calibrated confidence)",
            percent(class.confidence)
        ),
        (None, Some(b)) => format!(
            "not identified: {what}; the best fit, {}, has a calibrated confidence of {:.0}%, below {:.0}%",
            b.name,
            100.0 * class.confidence,
            100.0 * classify::IDENTIFY_MIN
        ),
        (None, None) => match pass_by {
            Some(_) => "not identified: no library vehicle fits the pass-by measured below (a vehicle outside the library: its speed, pitch and offset stand)".into(),
            None => "not identified: no library vehicle fits the stationary track comb measured below (its f_tr stands)".into(),
        },
    };
    Ok(Identification {
        detected: true,
        verdict,
        track_hz: Some(track_hz),
        harmonics,
        rayleigh_speed_m_s: c,
        strongest_line_hz: Some(g_star),
        pass_by,
        stationary_note: note,
        class,
        track: track_out,
        curve,
    })
}

/// Where the track found each harmonic: (order, first frame's start,
/// last frame's end), s.
fn spans(points: &[(Point, usize)]) -> Vec<(usize, f64, f64)> {
    let mut out: Vec<(usize, f64, f64)> = Vec::new();
    for (p, order) in points {
        let (lo, hi) = (p.t_s - p.half_s, p.t_s + p.half_s);
        match out.iter_mut().find(|s| s.0 == *order) {
            Some(s) => (s.1, s.2) = (s.1.min(lo), s.2.max(hi)),
            None => out.push((*order, lo, hi)),
        }
    }
    out.sort_by_key(|s| s.0);
    out
}

/// Track points of each harmonic in `orders`: frames centred every
/// quarter of their length `len_at(n, t)` s, the peak searched within
/// ±max(1.5/T, 1%) of `pred(n, t)`, kept at [`POINT_SNR`]; and each
/// harmonic's line amplitude in every frame kept (t, A).
#[allow(clippy::type_complexity)]
/// The track points of each harmonic (with its order) and each harmonic's
/// line amplitudes along the track, as [`harmonic_points`] gives them.
type HarmonicPoints = (Vec<(Point, usize)>, Vec<(usize, Vec<(f64, f64)>)>);

fn harmonic_points(
    r: &Record,
    orders: &[usize],
    pred: &(dyn Fn(usize, f64) -> f64 + Sync),
    len_at: &(dyn Fn(usize, f64) -> f64 + Sync),
) -> HarmonicPoints {
    use rayon::prelude::*;
    let fs = r.sample_rate_hz;
    let n = r.samples.len();
    // The frames, laid out by their start, each as long as its centre
    // asks (one correction step), a quarter of its length apart.
    let mut jobs = Vec::new();
    for &order in orders {
        let mut t = r.start_s;
        loop {
            let len = ((len_at(order, t) * fs).round() as usize).clamp(16, n);
            let centre = t + 0.5 * len as f64 / fs;
            let len = ((len_at(order, centre) * fs).round() as usize).clamp(16, n);
            let i0 = ((t - r.start_s) * fs).round() as usize;
            if i0 + len > n {
                break;
            }
            jobs.push((order, i0, len));
            t += 0.25 * len as f64 / fs;
        }
    }
    let found: Vec<(usize, Option<(Point, f64)>)> = jobs
        .par_iter()
        .map(|&(order, i0, len)| {
            let fr = spectra::frames(
                &r.samples[i0..i0 + len],
                fs,
                r.start_s + i0 as f64 / fs,
                len,
                len,
                4,
            );
            let p = &fr.power[0];
            let tc = fr.times[0];
            let f = pred(order, tc);
            let w = (1.5 * fs / len as f64).max(0.01 * f);
            // The floor from the 64 (unpadded) bins about the line.
            let k = ((f / fr.df).round() as usize).min(p.len() - 1);
            let floor = spectra::local_floor(p, k, 4 * 32);
            let q =
                spectra::peak(p, &|_| floor, fr.df, f - w, f + w).filter(|q| q.snr >= POINT_SNR);
            let t_len = len as f64 / fs;
            let point = q.map(|q| {
                (
                    Point {
                        t_s: tc,
                        f_hz: q.frequency_hz / order as f64,
                        // Frames overlap by 3/4: about every second one is independent.
                        sigma_hz: std::f64::consts::SQRT_2 * spectra::frequency_sigma(t_len, q.snr)
                            / order as f64,
                        half_s: 0.5 * t_len,
                        order,
                    },
                    2.0 * q.power.sqrt() / (0.5 * len as f64),
                )
            });
            (order, point)
        })
        .collect();
    let mut points = Vec::new();
    let amps = orders
        .iter()
        .map(|&order| {
            let a_n = found
                .iter()
                .filter(|(o, _)| *o == order)
                .filter_map(|(_, p)| p.map(|(q, a)| (q.t_s, a)))
                .collect();
            (order, a_n)
        })
        .collect();
    for (order, p) in &found {
        if let Some((q, _)) = p {
            points.push((*q, *order));
        }
    }
    points.sort_by(|a, b| a.0.t_s.total_cmp(&b.0.t_s));
    (points, amps)
}

/// What steps 3-4 found: the harmonics' track points and line
/// amplitudes, the Doppler fit, the points the pass-by test counts, the
/// axle layout, and the wander k of [`doppler::widen`] (0: not widened).
#[derive(Clone)]
struct Tracked {
    points: Vec<(Point, usize)>,
    amps: Vec<(usize, Vec<(f64, f64)>)>,
    fit: Option<Fit>,
    fit_points: Vec<Point>,
    layout: Option<AxleLayout>,
    wander_s: f64,
    /// The sweep S and its σ ([`doppler::sweep`]) when the pass-by was
    /// declared from it ([`Tracked::swept`]).
    sweep: Option<(f64, f64)>,
    /// The sweep is significant but no fit of the points brackets its
    /// closest approach: the fit is [`Tracked::crossing_curve`], a start
    /// for the record-level fits, which must then find the pass-by.
    provisional: bool,
}

impl Tracked {
    /// At least 3 points within 4σ of the fit's curve either side of its
    /// closest approach.
    fn brackets(&self, f: &Fit, c: f64) -> bool {
        let t0 = f.curve.arrival_s(c);
        let kept = self.fit_points.iter().filter(|p| f.keeps(p, c));
        let (before, after) = kept.fold(
            (0, 0),
            |(b, a), p| {
                if p.t_s < t0 {
                    (b + 1, a)
                } else {
                    (b, a + 1)
                }
            },
        );
        before >= 3 && after >= 3
    }

    /// A pass-by: V ≥ max([`MIN_SPEED`], 5σ_V) and at least 3 points
    /// within 4σ of the curve either side of the closest approach.
    fn is_pass_by(&self, c: f64) -> bool {
        self.fit.as_ref().is_some_and(|f| {
            f.curve.speed_m_s >= MIN_SPEED.max(5.0 * f.sigma[2]) && self.brackets(f, c)
        })
    }

    /// For a sweep fit whose closest approach slid outside the track
    /// along the valley of equal slope (a far truck pass, 5 m/s at 47 m:
    /// d 455 m, its arrival 7 s after the true one, past the track): the
    /// bounded fit of least χ²_ν that brackets it, started where the
    /// track's cubic ([`TrackCubic`]) falls through the track's mean
    /// frequency (f = f₀ at the closest approach's arrival, to first order
    /// in V/c_R) with d = f₀V²/(c_R |f′|) from the slope there, at ¼, ½ and
    /// 1 of the bound. None when no start ends bracketed.
    fn crossing_fit(&self, c: f64, v_max: f64) -> Option<Fit> {
        [0.25, 0.5, 1.0]
            .iter()
            .filter_map(|k| {
                let start = self.crossing_curve(c, k * v_max)?;
                let g = fit_below_kept(&self.fit_points, start, c, v_max)?;
                self.brackets(&g, c).then_some(g)
            })
            .min_by(|a, b| a.reduced_chi2.total_cmp(&b.reduced_chi2))
    }

    /// The curve at speed `v` whose closest approach arrives where the
    /// track's cubic ([`TrackCubic`]) falls through the track's mean
    /// frequency, f₀ that mean and d = f₀V²/(c_R |f′|) from the cubic's
    /// slope there. None when the cubic does not fall through it.
    fn crossing_curve(&self, c: f64, v: f64) -> Option<Curve> {
        let pts = &self.fit_points;
        let cubic = TrackCubic::fit(pts)?;
        let mean = pts.iter().map(|p| p.f_hz).sum::<f64>() / pts.len() as f64;
        let (t, slope) = cubic.falls_through(mean)?;
        let d = mean * v * v / (c * slope.abs());
        Some(Curve {
            tau0_s: t - d / c,
            f0_hz: mean,
            speed_m_s: v,
            offset_m: d,
        })
    }

    /// The mean of the track's frequencies (each point divided by its
    /// order; the points within 4σ of `fit`) and its standard error.
    /// Every axle's copy of the line is at f₀ at its own closest approach,
    /// and the track's extent is set by the line's amplitude
    /// ρ^{−1/2} e^{−γωρ/c_R}, even in the emission time τ − τ₀ (the record
    /// is the emitted wave resampled at t = τ + ρ/c_R), while f − f₀ is
    /// odd in it to first order in V/c_R. On frames uniform in t,
    /// Σ f dt = f₀ ∫ dτ and Σ dt = ∫ β dτ with β = 1 + (V/c_R) x/ρ odd
    /// about 1, so the mean is f₀ whatever V, d and the layout: the one-axle
    /// curve's own f₀ is biased by up to |f′| E_1N/(2V) where the dominant
    /// copy switches from the front axle to the rear one through the
    /// closest approach. Measured on the truck's first 24 campaign trials:
    /// uniform weights or the lines' amplitudes A, 16 within 0.5%; A², 14;
    /// A⁴, 13; the curve's f₀, 13 (every one biased low by 0.1-0.9% on the
    /// fast passes: the track's approaching side is cut sooner).
    fn track_mean(&self, fit: &Fit, c: f64) -> Option<(f64, f64)> {
        let f: Vec<f64> = self
            .fit_points
            .iter()
            .filter(|q| fit.keeps(q, c))
            .map(|q| q.f_hz)
            .collect();
        if f.len() < MIN_TRACK_FRAMES {
            return None;
        }
        let n = f.len() as f64;
        let mean = f.iter().sum::<f64>() / n;
        let var = f.iter().map(|x| (x - mean).powi(2)).sum::<f64>() / (n - 1.0);
        // Frames overlap by 3/4: about every second one is independent.
        Some((mean, (2.0 * var / n).sqrt()))
    }

    /// Step 4c's last test, for a widened fit whose V is not significant:
    /// refitted with V within the band the tracker searched
    /// (V ≤ [`MAX_MACH`] c_R), a pass-by when the fitted curve's sweep
    /// across the track, S = f(t₁) − f(t_N) ([`doppler::sweep`]), is at
    /// least 5σ_S and at least that of a pass at [`MIN_SPEED`]
    /// (2 f₀ V/c_R), and the closest approach is bracketed. A fine tread
    /// line under the ground's loss is seen only near the closest approach,
    /// where the track fixes the sweep and f₀ but not V and d apart (the
    /// valley of equal slope f₀V²/(c_R d)): the pass-by and f_tr are
    /// reported, V and d with the fit's (large) σ.
    ///
    /// When no fit brackets it (a wheeled vehicle's far pass, whose track
    /// is the centroid of three axles' lines and bends away from any one
    /// axle's curve: fitted, its closest approach slides before the
    /// track), a significant sweep is returned as provisional, its curve
    /// [`Tracked::crossing_curve`] at ½ [`MAX_MACH`] c_R: a start for the
    /// record-level fits (steps 4e, 4f), which must then find the pass-by.
    fn swept(&self, c: f64) -> Option<Tracked> {
        let f = self.fit.as_ref()?;
        let v_max = MAX_MACH * c;
        let start = Curve {
            speed_m_s: f.curve.speed_m_s.min(v_max),
            // Along the valley of equal slope: d ∝ V².
            offset_m: f.curve.offset_m * (f.curve.speed_m_s.min(v_max) / f.curve.speed_m_s).powi(2),
            ..f.curve
        };
        let first = fit_below_kept(&self.fit_points, start, c, v_max);
        let bracketing = first
            .clone()
            .filter(|g| self.brackets(g, c))
            .or_else(|| self.crossing_fit(c, v_max));
        let (mut g, bracketed) = match bracketing {
            Some(g) => (g, true),
            None => {
                let crossing = self.crossing_curve(c, 0.5 * v_max);
                let g = crossing
                    .and_then(|s| fit_below_kept(&self.fit_points, s, c, v_max))
                    .or(first)?;
                (g, false)
            }
        };
        let (s, sigma) = doppler::sweep(&self.fit_points, &g, c);
        let significant = s >= 5.0 * sigma
            && s >= 2.0 * g.curve.f0_hz * MIN_SPEED / c
            && g.curve.speed_m_s >= MIN_SPEED;
        if !significant {
            return None;
        }
        if !bracketed {
            g.curve = self.crossing_curve(c, 0.5 * v_max)?;
            return Some(Tracked {
                fit: Some(g),
                sweep: Some((s, sigma)),
                provisional: true,
                ..self.clone()
            });
        }
        let mut swept = Tracked {
            fit: Some(g.clone()),
            sweep: Some((s, sigma)),
            ..self.clone()
        };
        if let Some((f0, sf)) = self.track_mean(&g, c) {
            (g.curve.f0_hz, g.sigma[1]) = (f0, sf);
            swept.fit = Some(g);
        }
        Some(swept)
    }
}

/// Which of step 4's fits of the one-axle curve [`doppler_passes`] makes.
#[derive(Debug, Clone, Copy, PartialEq, Eq)]
enum Pass {
    /// The points' Cramér-Rao σ.
    Plain,
    /// The σ widened for the axles' wander ([`doppler::widen`]).
    Widened,
    /// Widened, with the seeding fit's points' σ floored at their scatter
    /// about a cubic ([`scatter_floored`]) and V held below [`MAX_MACH`]
    /// c_R in every fit ([`within_mach`]), for a record in which neither of
    /// the others found a pass-by.
    Floored,
}

impl Pass {
    /// Whether the points' σ are widened for the axles' wander.
    fn widens(self) -> bool {
        self != Pass::Plain
    }

    /// Whether V is held below [`MAX_MACH`] c_R (and the seeding points'
    /// σ floored at their scatter).
    fn bounded(self) -> bool {
        self == Pass::Floored
    }
}

/// Steps 3-4: the tracks of the `present` harmonics, first along the
/// strongest line's track (`first_pass`: its points and line amplitudes,
/// frames from its steepest sweep), then along the first fit's curve with frames matched to its
/// local sweep (T = 0.7/√|n df/dt|, at most `t_max`), so that the slow
/// wings of a pass-by get long, precise frames; each fitted with one
/// axle as `pass` says ([`Pass`]). After the plain pass the axle sum
/// follows (the layout from the harmonics' modulation,
/// `layout::estimate`, then `robust_axles`).
fn doppler_passes(
    r: &Record,
    present: &[usize],
    first_pass: &HarmonicPoints,
    t_max: f64,
    opts: &Options,
    pass: Pass,
) -> Tracked {
    let c = opts.rayleigh_speed_m_s;
    let prepare = |p: Vec<Point>| {
        if pass.bounded() {
            scatter_floored(&p)
        } else {
            p
        }
    };
    let (mut points, mut amps) = first_pass.clone();
    let pts: Vec<Point> = points.iter().map(|p| p.0).collect();
    // The first fit only seeds the second pass: on at most FIRST_FIT_POINTS
    // of the first pass's points, evenly spread.
    let step = pts.len().div_ceil(FIRST_FIT_POINTS).max(1);
    let thin = prepare(pts.iter().copied().step_by(step).collect());
    let mut fit = doppler::start(&thin, c)
        .and_then(|s| robust_fit(&thin, s, c, pass))
        .map(|x| x.0);
    let mut fit_points: Vec<Point> = vec![];
    let mut wander_s = 0.0;
    if let Some(f1) = fit.clone().filter(|f| f.curve.speed_m_s >= MIN_SPEED) {
        let cv = f1.curve;
        let sweep = move |order: usize, t: f64| {
            let slope = cv.sweep_rate(t, c, 0.05);
            (0.7 / (slope.abs() * order as f64).max(1e-9).sqrt()).clamp(0.1, t_max)
        };
        let pred = move |order: usize, t: f64| order as f64 * cv.frequency(t, c);
        let (p, a) = harmonic_points(r, present, &pred, &sweep);
        let pts: Vec<Point> = p.iter().map(|q| q.0).collect();
        if let Some((next, fitted, k)) = robust_fit(&pts, cv, c, pass) {
            (points, amps, fit, fit_points, wander_s) = (p, a, Some(next), fitted, k);
        }
    }
    // The axle sum: the layout from the harmonics' modulation along the
    // one-axle curve, then the curve refitted with every axle at its own
    // retarded time and distance (`doppler::Curve::model_axles`).
    let mut layout_est = None;
    if let Some(f1) = fit
        .clone()
        .filter(|f| pass == Pass::Plain && f.curve.speed_m_s >= MIN_SPEED)
    {
        let gamma = opts.site.loss_factor();
        if let Some(l) = layout::estimate(&amps, &f1.curve, c, gamma) {
            let pts: Vec<Point> = points.iter().map(|q| q.0).collect();
            let step = pts.len().div_ceil(AXLE_FIT_POINTS).max(1);
            let thin: Vec<Point> = pts.iter().copied().step_by(step).collect();
            if let Some(g) = robust_axles(&thin, f1.curve, c, &l.positions_m()) {
                let spacing = g.positions_m[1];
                layout_est = Some(AxleLayout {
                    axles: l.axles,
                    spacing_m: Estimate::new(
                        spacing,
                        l.spacing_m * g.scale.1,
                        "even layout from the harmonics' modulation across the pass-by (layout::estimate), its scale refitted with the Doppler curve of the axle sum",
                    ),
                    misfit_ratio: l.misfit_ratio,
                });
                fit = Some(g);
                fit_points = pts;
                wander_s = 0.0;
            }
        }
    }
    if fit_points.is_empty() {
        fit_points = points.iter().map(|p| p.0).collect();
    }
    Tracked {
        points,
        amps,
        fit,
        fit_points,
        layout: layout_est,
        wander_s,
        sweep: None,
        provisional: false,
    }
}

/// `points` with each σ_i replaced by (σ_i² + s²)^{1/2}, s the RMS
/// residual of the least-squares cubic in t through them (unweighted, t
/// centred and scaled to ±1). The Cramér-Rao σ of a track point is often
/// a hundredth of the wander of a wheeled vehicle's line, whose axles'
/// copies beat (a Fuchs at 6.6 m/s, 9 m: points' σ 0.03-0.8 Hz, wander
/// ±1.5 Hz); fitted with those σ the one-axle curve follows the wander and
/// slides to any speed. The cubic takes the sweep through the closest
/// approach, the residual is the wander. Unchanged with fewer than 8
/// points.
fn scatter_floored(points: &[Point]) -> Vec<Point> {
    let Some(cubic) = TrackCubic::fit(points) else {
        return points.to_vec();
    };
    let ss: f64 = points
        .iter()
        .map(|p| (p.f_hz - cubic.at(p.t_s)).powi(2))
        .sum();
    let s2 = ss / (points.len() - 4) as f64;
    points
        .iter()
        .map(|p| Point {
            sigma_hz: (p.sigma_hz * p.sigma_hz + s2).sqrt(),
            ..*p
        })
        .collect()
}

/// The least-squares cubic in t through a track's frequencies (in
/// u = (t − mid)/half over the track's span): the sweep through the
/// closest approach without the axles' wander.
struct TrackCubic {
    mid: f64,
    half: f64,
    coef: Vec<f64>,
    span: (f64, f64),
}

impl TrackCubic {
    /// The cubic through `points`, in time order (as `harmonic_points`
    /// sorts them): the first and last set the span. None with fewer than
    /// 8 points or a singular system.
    fn fit(points: &[Point]) -> Option<TrackCubic> {
        let n = points.len();
        if n < 8 {
            return None;
        }
        let (t0, t1) = (points[0].t_s, points[n - 1].t_s);
        let (mid, half) = (0.5 * (t0 + t1), (0.5 * (t1 - t0)).max(1e-9));
        let mut a = vec![vec![0.0; 4]; 4];
        let mut b = vec![0.0; 4];
        for p in points {
            let x = Self::basis((p.t_s - mid) / half);
            for i in 0..4 {
                b[i] += x[i] * p.f_hz;
                for j in 0..4 {
                    a[i][j] += x[i] * x[j];
                }
            }
        }
        let coef = doppler::solve(a, b)?;
        Some(TrackCubic {
            mid,
            half,
            coef,
            span: (t0, t1),
        })
    }

    fn basis(u: f64) -> [f64; 4] {
        [1.0, u, u * u, u * u * u]
    }

    fn at(&self, t: f64) -> f64 {
        let x = Self::basis((t - self.mid) / self.half);
        (0..4).map(|i| self.coef[i] * x[i]).sum()
    }

    /// df/dt at `t`.
    fn slope(&self, t: f64) -> f64 {
        let u = (t - self.mid) / self.half;
        (self.coef[1] + 2.0 * self.coef[2] * u + 3.0 * self.coef[3] * u * u) / self.half
    }

    /// The first time in the track's span where the cubic falls through
    /// `f` (on a grid of 200 steps, refined by bisection), and the slope
    /// there. None when it does not, or rises there.
    fn falls_through(&self, f: f64) -> Option<(f64, f64)> {
        let (t0, t1) = self.span;
        let step = (t1 - t0) / 200.0;
        let (mut a, mut b) = (0..200)
            .map(|i| (t0 + i as f64 * step, t0 + (i + 1) as f64 * step))
            .find(|&(a, b)| self.at(a) >= f && self.at(b) < f)?;
        for _ in 0..50 {
            let m = 0.5 * (a + b);
            if self.at(m) >= f {
                a = m;
            } else {
                b = m;
            }
        }
        let t = 0.5 * (a + b);
        let slope = self.slope(t);
        (slope < 0.0).then_some((t, slope))
    }
}

/// The one-axle fit from `start` with V held below `v_max`
/// ([`doppler::fit_below`]), refitted once on the points within 4σ of it
/// (the first fit when the refit fails).
fn fit_below_kept(points: &[Point], start: Curve, c: f64, v_max: f64) -> Option<Fit> {
    let g = doppler::fit_below(points, start, c, v_max)?;
    let kept: Vec<Point> = points.iter().copied().filter(|p| g.keeps(p, c)).collect();
    Some(doppler::fit_below(&kept, g.curve, c, v_max).unwrap_or(g))
}

/// `fit`, or when its V exceeds [`MAX_MACH`] c_R (beyond what the track
/// followed, step 1) the least-χ² fit held below that speed from starts
/// along the valley of equal slope through the closest approach
/// (df/dt = f₀V²/(c_R d): d ∝ V², the arrival kept). A short track, the
/// close pass of a line the ground attenuates within metres, shows the
/// slope but little of the asymptotes, and its fit can slide along that
/// valley to any speed.
fn within_mach(points: &[Point], fit: Fit, c: f64) -> Fit {
    let v_max = MAX_MACH * c;
    let cv = fit.curve;
    if cv.speed_m_s <= v_max {
        return fit;
    }
    let arrival = cv.arrival_s(c);
    [0.25, 0.5, 1.0]
        .iter()
        .filter_map(|k| {
            let v = k * v_max;
            let d = cv.offset_m * (v / cv.speed_m_s).powi(2);
            let start = Curve {
                tau0_s: arrival - d / c,
                speed_m_s: v,
                offset_m: d,
                ..cv
            };
            doppler::fit_below(points, start, c, v_max)
        })
        .min_by(|a, b| a.reduced_chi2.total_cmp(&b.reduced_chi2))
        .unwrap_or(fit)
}

fn robust_axles(points: &[Point], start: Curve, c: f64, pos: &[f64]) -> Option<Fit> {
    use rayon::prelude::*;
    // Three starts along the valley of equal slope through the closest
    // approach (df/dt = f0 V²/(c d): V ∝ √d), the best kept: a track that
    // covers only the closest approach leaves V and d correlated, and one
    // start may end in a side minimum.
    let f = [0.8, 1.0, 1.25]
        .into_par_iter()
        .filter_map(|k: f64| {
            let s = Curve {
                speed_m_s: start.speed_m_s * k.sqrt(),
                offset_m: start.offset_m * k,
                ..start
            };
            doppler::fit_axles(points, s, c, pos, true)
        })
        .min_by(|a, b| a.reduced_chi2.total_cmp(&b.reduced_chi2))?;
    let kept: Vec<Point> = points.iter().copied().filter(|p| f.keeps(p, c)).collect();
    doppler::fit_axles(&kept, f.curve, c, &f.positions_m, true).or(Some(f))
}

/// Steps 4d-4f on a pass-by (`tracked`'s fit: steps 4-4c): the curve
/// refined on the record's samples (step 4d, with `opts.coherent`), the
/// wheeled bursts (4f) and the layout fit (4e), and the estimates of the
/// one kept: f_tr (the curve's f₀), the pass-by and the curve.
fn pass_by_estimates(r: &Record, tracked: &Tracked, opts: &Options) -> PassByOutcome {
    let c = opts.rayleigh_speed_m_s;
    let provisional = tracked.provisional && !tracked.is_pass_by(c);
    let Tracked {
        points,
        wander_s,
        sweep,
        layout: layout_est,
        ..
    } = tracked;
    let (wander_s, sweep) = (*wander_s, *sweep);
    let mut f = tracked.fit.clone().expect("a pass-by has a fit");
    // Step 4d: the curve refined on the record's samples, kept when it
    // explains more of the record than the track's fit did.
    let refined = opts
        .coherent
        .then(|| coherent::refine(r, &f.curve, c, opts.site.loss_factor(), &spans(points)))
        .flatten()
        .filter(|q| q.gain > 1.0 && credible(&q.curve, &q.sigma, c));
    if let Some(q) = &refined {
        f.curve = q.curve;
        f.sigma = q.sigma;
    }
    // Step 4e: the layout as unknowns, one gain per harmonic, started
    // from step 4d's refinement (its first continuation level) and
    // from the track's fit. Only for a track pitch (a ≥
    // `classify::TRACKED_PITCH_M`): under a fine tyre tread E/a is
    // about 70 and the aliases of every axle are too dense (measured on
    // the campaign: the wheeled vehicles lost V, d and classifications).
    // Step 4f: a wheeled vehicle's bursts, each with its own gains
    // (the tread's pitch, or a pass-by that only step 4c found).
    let tread = f.curve.speed_m_s / f.curve.f0_hz < classify::TRACKED_PITCH_M;
    let off_valley = tread && f.reduced_chi2 > wheeled::TRACK_MISFIT;
    let wheeled_at = |off_valley: bool| {
        wheeled::fit(
            r,
            &f.curve,
            wheeled::Reach {
                off_valley,
                tyres: tread,
            },
            c,
            opts.site.loss_factor(),
            &spans(points),
        )
    };
    // The signal's share left unexplained where the bands' noise is
    // known (the share of all the energy otherwise: at low SNR the noise
    // alone is most of it).
    let unexplained = |q: &wheeled::WheeledFit| q.unexplained.unwrap_or(q.residual);
    let wheeled_raw = (opts.wheeled && (tread || wander_s > 0.0 || sweep.is_some()))
        .then(|| wheeled_at(off_valley))
        .flatten()
        .map(|q| {
            // A tyre tread's fit that leaves much unexplained is tried
            // again off the valley (`wheeled::OFF_VALLEY`: the track's
            // slope not trusted), the retry kept when it explains more.
            if !tread || off_valley || unexplained(&q) <= RETRY_BURST_RESIDUAL {
                return q;
            }
            match wheeled_at(true) {
                Some(p) if unexplained(&p) < unexplained(&q) => p,
                _ => q,
            }
        });
    let misfit = wheeled_raw
        .as_ref()
        .map(unexplained)
        .filter(|s| *s > MAX_BURST_RESIDUAL);
    let wheeled_fit = wheeled_raw.filter(|q| credible(&q.curve, &q.sigma, c));
    if let Some(q) = &wheeled_fit {
        f.curve = q.curve;
        f.sigma = q.sigma;
    }
    let tracked_pitch = f.curve.speed_m_s / f.curve.f0_hz >= classify::TRACKED_PITCH_M;
    let layout_fit = (opts.layout && tracked_pitch)
        .then(|| {
            let gamma = opts.site.loss_factor();
            let sp = spans(points);
            let mut starts = vec![];
            if let Some(q) = refined
                .clone()
                .or_else(|| coherent::refine(r, &f.curve, c, gamma, &sp))
            {
                starts.push(q.curve);
            }
            starts.push(f.curve);
            axlefit::fit(r, &starts, c, gamma, &sp)
        })
        .flatten()
        .filter(|q| credible(&q.curve, &q.sigma, c));
    if let Some(q) = &layout_fit {
        f.curve = q.curve;
        f.sigma = q.sigma;
    }
    // A line whose bursts no pass-by's envelope explains (step 4f leaves
    // most of its band's energy, and step 4e did not fit it) is not a
    // vehicle: a constant-amplitude chirp, whose sweep the track's fit
    // takes for a far pass.
    if let (Some(s), None) = (misfit, &layout_fit) {
        return PassByOutcome::Refused(format!(
            "not identified: the line at {:.3} Hz sweeps, but no pass-by's amplitude explains it (the wheeled vehicles' burst fit leaves {:.0}% of its band's signal unexplained, at most {:.0}% allowed): a chirp, or a pass-by that fit could not follow",
            f.curve.f0_hz,
            100.0 * s,
            100.0 * MAX_BURST_RESIDUAL
        ));
    }
    // A provisional sweep is a pass-by only if a record-level fit of
    // the axles (step 4e or 4f) found one.
    if provisional && wheeled_fit.is_none() && layout_fit.is_none() {
        return PassByOutcome::Unfitted;
    }
    let cv = f.curve;
    let m = cv.speed_m_s / c;
    let (sf, sv) = (f.sigma[1], f.sigma[2]);
    let fa = cv.f0_hz / (1.0 - m);
    let fr_ = cv.f0_hz / (1.0 + m);
    let dfa =
        ((sf / (1.0 - m)).powi(2) + (cv.f0_hz * sv / (c * (1.0 - m) * (1.0 - m))).powi(2)).sqrt();
    let dfr =
        ((sf / (1.0 + m)).powi(2) + (cv.f0_hz * sv / (c * (1.0 + m) * (1.0 + m))).powi(2)).sqrt();
    let a = cv.speed_m_s / cv.f0_hz;
    let da = a * ((sv / cv.speed_m_s).powi(2) + (sf / cv.f0_hz).powi(2)).sqrt();
    let widened = format!("least-squares fit of the Doppler curve f(t) = f0/(1 + (V/c_R) x/rho) (emission-time geometry) to the tracks of every present harmonic, each point's variance widened by (k df/dt)^2 for the axles' wander, k = {wander_s:.3} s");
    let coherent_method = refined.as_ref().map(|q| {
            format!(
                "record-level (phase-coherent) refinement of the Doppler curve: variable-projection least squares of the record's harmonics {:?} at baseband, one complex gain per segment of constant axle interference ({} segments), started from the track's fit",
                q.orders, q.segments
            )
        });
    let swept = sweep.map(|(s, ss)| format!("{widened}; a pass-by from the sweep across the track, {s:.3} +- {ss:.3} Hz (V within the tracked band, V <= {MAX_MACH} c_R): V and d are correlated along the valley of equal slope f0 V^2/(c_R d), see their sigma"));
    let layout_method = layout_fit.as_ref().map(|q| {
            format!(
                "record-level fit with the axle layout as unknowns: variable-projection least squares of the record's harmonics {:?} at baseband as N delayed copies of the first axle's signal, one complex gain per harmonic ({} axles{} at {:?} m behind the first, N by BIC), started from the segment-gain refinement and the track's fit (a free layout searched again from V x (1 -+ {:.3}) along the valley of equal slope)",
                q.orders,
                q.delays_s.len(),
                if q.even_spacing_s.is_some() { ", evenly spaced" } else { "" },
                q.positions_m().iter().map(|x| (x * 100.0).round() / 100.0).collect::<Vec<_>>(),
                axlefit::LADDER_STEP
            )
        });
    let wheeled_method = wheeled_fit.as_ref().map(|q| {
            format!(
                "record-level fit of a wheeled vehicle's bursts: variable-projection least squares of the record's harmonics {:?} at baseband as N delayed copies of the first axle's signal, each axle its own complex gain per harmonic ({} axles at {:?} m behind the first, N by BIC), V laid on a ladder along the valley of equal slope from the track's fit",
                q.orders,
                q.delays_s.len(),
                q.positions_m().iter().map(|x| (x * 100.0).round() / 100.0).collect::<Vec<_>>()
            )
        });
    let axles = match (&layout_fit, &wheeled_fit) {
        (Some(q), _) => Some(FittedAxles {
            positions_m: q.positions_m(),
            evenly_spaced: q.even_spacing_s.is_some(),
            step: "4e".into(),
            method: "step 4e: the record's harmonics as delayed copies of the first axle's signal, one gain per harmonic, N by BIC".into(),
        }),
        (None, Some(q)) => Some(FittedAxles {
            positions_m: q.positions_m(),
            evenly_spaced: false,
            step: "4f".into(),
            method: "step 4f: the record's harmonics as delayed copies of the first axle's signal, each axle its own gains (a wheeled vehicle's bursts), N by BIC".into(),
        }),
        (None, None) => None,
    };
    let method = if let Some(m) = &layout_method {
        m.as_str()
    } else if let Some(m) = &wheeled_method {
        m.as_str()
    } else if let Some(m) = &coherent_method {
        m.as_str()
    } else if let Some(m) = &swept {
        m.as_str()
    } else if layout_est.is_some() {
        "least-squares fit of the axle sum's Doppler curve (each axle the first delayed by E_1n/V, with its own retarded time and distance; the frames' spectral centroid) to the tracks of every present harmonic"
    } else if wander_s > 0.0 {
        widened.as_str()
    } else {
        "least-squares fit of the Doppler curve f(t) = f0/(1 + (V/c_R) x/rho) (emission-time geometry) to the tracks of every present harmonic"
    };
    let pb = PassByEstimate {
            closest_approach_s: Estimate::new(cv.tau0_s, f.sigma[0], method),
            arrival_s: cv.arrival_s(c),
            approach_hz: Estimate::new(fa, dfa, "f0/(1 - V/c_R) from the fitted curve"),
            recede_hz: Estimate::new(fr_, dfr, "f0/(1 + V/c_R) from the fitted curve"),
            speed_m_s: Estimate::new(cv.speed_m_s, sv, "V = c_R (f_a - f_r)/(f_a + f_r), the amplitude of the fitted Doppler curve"),
            pitch_m: Estimate::new(a, da, "a = V/f_tr"),
            offset_m: Estimate::new(cv.offset_m, f.sigma[3], "the rate of the Doppler shift through the closest approach, df/dt = -f0 V^2/(c_R d), as the width of the fitted curve"),
            reduced_chi2: f.reduced_chi2,
            points: f.points,
            axle_layout: layout_est.clone(),
            axles,
        };
    PassByOutcome::Found(
        Estimate::new(cv.f0_hz, sf, "rest frequency f0 of the fitted Doppler curve (the received frequency at the closest approach)"),
        Box::new(pb),
        cv,
    )
}

/// A record-level fit's curve is kept when V ≥ max([`MIN_SPEED`], 5σ_V),
/// V ≤ [`MAX_MACH`] c_R and every σ is finite.
fn credible(curve: &Curve, sigma: &[f64; 4], c: f64) -> bool {
    curve.speed_m_s >= MIN_SPEED.max(5.0 * sigma[2])
        && curve.speed_m_s <= MAX_MACH * c
        && sigma.iter().all(|s| s.is_finite())
}

/// What [`pass_by_estimates`] makes of a pass-by.
enum PassByOutcome {
    /// f_tr, the pass-by and its curve.
    Found(Estimate, Box<PassByEstimate>, Curve),
    /// A provisional sweep (`Tracked::swept`) that neither step 4e nor 4f
    /// fits: the record goes on as one without a pass-by.
    Unfitted,
    /// Not a vehicle: the verdict.
    Refused(String),
}

/// The one-axle fit from `start`, refitted once without the points
/// beyond 4σ. When `pass` widens, the points' σ are first widened for the
/// axles' wander ([`doppler::widen`], [`WANDER_PASSES`] times, each from
/// the last fit); when it is bounded, V is held below [`MAX_MACH`] c_R.
/// Returns the fit, the points it was fitted to (all of them, widened or
/// not) and the wander k, s.
fn robust_fit(
    points: &[Point],
    start: Curve,
    c: f64,
    pass: Pass,
) -> Option<(Fit, Vec<Point>, f64)> {
    let bounded = pass.bounded();
    let mut f = doppler::fit(points, start, c)?;
    let mut pts = points.to_vec();
    let mut wander = 0.0;
    for _ in 0..if pass.widens() { WANDER_PASSES } else { 0 } {
        let (w, k) = doppler::widen(points, &f, c);
        if k == 0.0 {
            break;
        }
        match doppler::fit(&w, f.curve, c) {
            Some(g) => (f, pts, wander) = (g, w, k),
            None => break,
        }
    }
    // Bounded: V held below what the track followed (`within_mach`), the
    // refit on the kept points too.
    let f = if bounded { within_mach(&pts, f, c) } else { f };
    let kept: Vec<Point> = pts.iter().copied().filter(|p| f.keeps(p, c)).collect();
    let f = doppler::fit(&kept, f.curve, c)
        .filter(|g| !bounded || g.curve.speed_m_s <= MAX_MACH * c)
        .unwrap_or(f);
    Some((f, pts, wander))
}

/// The comb stage: the strongest line's track in frames of `seconds`
/// (shortened for a line above [`FAST_HZ`]), the comb hypotheses, the
/// present harmonics. Err: why there is no comb.
fn comb_stage(
    r: &Record,
    seconds: f64,
    f_lo: f64,
    f_top: f64,
) -> std::result::Result<Stage, (String, Option<f64>)> {
    let fs = r.sample_rate_hz;
    let duration = r.samples.len() as f64 / fs;
    // Step 1: frames of 0.5 s (a quarter of a shorter record), hop 1/4,
    // the line searched below f_hi (its approach stays under f_top).
    let f_hi = f_top / (1.0 + MAX_MACH);
    let band = format!("{f_lo:.0}-{f_hi:.0} Hz");
    let stage1 = |seconds: f64| {
        let len = ((seconds.min(duration / 4.0)) * fs).round() as usize;
        let fr = spectra::frames(&r.samples, fs, r.start_s, len, (len / 4).max(1), 2);
        let floors: Vec<Vec<f64>> = fr.power.iter().map(|p| spectra::floor(p, 2)).collect();
        let found = strongest_track(&fr, &floors, f_lo, f_hi);
        (fr, floors, found)
    };
    let (mut fr, mut floors, mut found) = stage1(seconds);
    // A line above FAST_HZ sweeps faster through a close pass (df/dt =
    // f V²/(c_R d)): the frames are shortened as 1/√f to follow it.
    if let Some(g) = found.as_ref().map(|x| x.0).filter(|g| *g > FAST_HZ) {
        (fr, floors, found) = stage1((seconds * (FAST_HZ / g).sqrt()).max(0.1));
    }
    let Some((g_star, track)) = found else {
        return Err((
            format!("not identified: no spectral line in the band {band}"),
            None,
        ));
    };
    if track.len() < MIN_TRACK_FRAMES {
        return Err((
            format!(
            "not identified: the strongest line of the band {band} ({g_star:.2} Hz) holds in {} frame{} of {:.2} s, fewer than {MIN_TRACK_FRAMES}",
            track.len(),
            if track.len() == 1 { "" } else { "s" },
            fr.len as f64 / fs
        ),
            Some(g_star),
        ));
    }
    // Frames of the track, and g(t) there (for the strongest line itself,
    // each frame's value predicted by its neighbours, so that the peak
    // picked in a frame does not vouch for itself).
    let frame_of = |t: f64| {
        fr.times
            .partition_point(|&x| x < t - 1e-9)
            .min(fr.times.len() - 1)
    };
    let idx: Vec<(usize, f64)> = track.iter().map(|&(t, g)| (frame_of(t), g)).collect();
    let loo: Vec<(usize, f64)> = (0..track.len())
        .map(|i| {
            let others: Vec<(f64, f64)> = track
                .iter()
                .enumerate()
                .filter(|(j, _)| *j != i)
                .map(|(_, p)| *p)
                .collect();
            (idx[i].0, interp(&others, track[i].0))
        })
        .collect();
    let tol = |f: f64| (2.0 * fr.df).max(0.01 * f);
    let own = strength(&fr, &floors, &loo, tol(g_star));
    if own < DETECT_MIN {
        return Err((
            format!(
            "not identified: the strongest line of the band {band} ({g_star:.2} Hz) does not persist: {:.1} dB over the noise along its track, below {:.1} dB",
            10.0 * own.log10(),
            10.0 * DETECT_MIN.log10()
        ),
            Some(g_star),
        ));
    }
    // Step 2: the comb hypotheses, against floors of the record's dynamic
    // range (a noise-free record's own artefacts are not its noise).
    spectra::limit_dynamic_range(&mut floors, &fr.power);
    let own = strength(&fr, &floors, &loo, tol(g_star));
    let comb = |ns: usize| -> (f64, Vec<Harmonic>) {
        let mut score = 0.0;
        let mut lines = Vec::new();
        for order in orders() {
            let ratio = order as f64 / ns as f64;
            let f = ratio * g_star;
            if f < f_lo || f > f_top / (1.0 + MAX_MACH) {
                continue;
            }
            let at = |ratio: f64| {
                let at: Vec<(usize, f64)> = idx.iter().map(|&(i, g)| (i, ratio * g)).collect();
                strength(&fr, &floors, &at, tol(ratio * g_star))
            };
            let l = if order == ns { own } else { at(ratio) };
            // Against the valleys half an order either side: a line on the
            // skirt of a stronger one (taper leakage, a smeared sweep) is
            // not a line.
            let valleys =
                at((order as f64 - 0.5) / ns as f64).max(at((order as f64 + 0.5) / ns as f64));
            let l = l / valleys.max(1.0);
            score += l.max(1e-3).ln() - LINE_MIN.ln();
            lines.push(Harmonic {
                order,
                frequency_hz: f,
                strength_db: 10.0 * l.max(1e-3).log10(),
                present: l >= LINE_MIN,
            });
        }
        (score, lines)
    };
    let Some((ns, (_, mut harmonics))) = [1usize, 2, 4, 6, 8]
        .into_iter()
        .map(|ns| (ns, comb(ns)))
        .filter(|(ns, (_, lines))| {
            // The strongest line as order ns > 1 only with its
            // fundamental present: lines at g and 2g alone are f_tr = g,
            // not the even orders of g/2 (the heavy test vehicle at 9 m/s,
            // 18 m: 3 of 20 records reported at half f_tr before).
            let fundamental = *ns == 1 || lines.iter().any(|h| h.order == 1 && h.present);
            g_star / *ns as f64 >= f_lo && lines.iter().any(|h| h.order == *ns) && fundamental
        })
        .max_by(|a, b| a.1 .0.total_cmp(&b.1 .0))
    else {
        return Err((
            format!(
                "not identified: the strongest line of the band {band} ({g_star:.2} Hz) is at the edge of the band"
            ),
            Some(g_star),
        ));
    };
    // The comb ends at its last present line (a weaker line above is lost
    // in the loss of the ground, not absent from the train).
    let last = harmonics.iter().rposition(|h| h.present).unwrap_or(0);
    harmonics.truncate(last + 2);
    let present: Vec<usize> = harmonics
        .iter()
        .filter(|h| h.present)
        .map(|h| h.order)
        .collect();

    Ok(Stage {
        g_star,
        track,
        ns,
        harmonics,
        present,
    })
}

/// What [`comb_stage`] found.
struct Stage {
    g_star: f64,
    track: Vec<(f64, f64)>,
    ns: usize,
    harmonics: Vec<Harmonic>,
    present: Vec<usize>,
}

/// f_tr of a stationary record: each present harmonic's peak in the
/// whole record's spectrum (Hann, 4× zero padding, parabola), combined as
/// f_tr = Σ n f_n w_n / Σ n² w_n with w_n = 1/σ_n² (σ_n the Cramér-Rao
/// bound of the record's length and the line's SNR); the uncertainty is
/// (Σ n² w_n)^{−1/2}, widened by √χ²_ν when the harmonics disagree.
fn stationary_track(r: &Record, g_track: &[(f64, f64)], present: &[usize]) -> Result<Estimate> {
    let fs = r.sample_rate_hz;
    let n = r.samples.len();
    let whole = spectra::frames(&r.samples, fs, r.start_s, n, n, 4);
    let p = &whole.power[0];
    let fl = spectra::floor(p, 4);
    let mut g: Vec<f64> = g_track.iter().map(|x| x.1).collect();
    let g0 = median(&mut g);
    let duration = n as f64 / fs;
    let mut lines = Vec::new();
    for &order in present {
        let f = order as f64 * g0;
        let w = (3.0 / duration).max(0.01 * f);
        if let Some(q) = spectra::peak(p, &|k| fl[k], whole.df, f - w, f + w) {
            lines.push((
                order as f64,
                q.frequency_hz,
                spectra::frequency_sigma(duration, q.snr),
            ));
        }
    }
    if lines.is_empty() {
        return Err(Error::Usage(
            "no harmonic peak in the whole record's spectrum".into(),
        ));
    }
    let (num, den) = lines.iter().fold((0.0, 0.0), |(a, b), (m, f, s)| {
        (a + m * f / (s * s), b + m * m / (s * s))
    });
    let f_tr = num / den;
    let chi2: f64 = lines
        .iter()
        .map(|(m, f, s)| ((f - m * f_tr) / s).powi(2))
        .sum();
    let nu = (lines.len() as f64 - 1.0).max(1.0);
    let sigma = den.powf(-0.5) * (chi2 / nu).max(1.0).sqrt();
    Ok(Estimate::new(
        f_tr,
        sigma,
        "harmonic peaks of the whole record's spectrum (Hann, parabolic refinement), f_tr = sum n f_n w_n / sum n^2 w_n",
    ))
}

#[cfg(test)]
mod tests {
    use super::*;

    /// The track's mean is f₀ for the truck's dominant-copy track (its
    /// three axles 0, 3.3 and 4.75 m behind the first, each copy heard
    /// while its closest approach's arrival is the nearest, as the
    /// ground's loss has it; the track's ends where the heard copy is
    /// 6 m farther than at its closest approach, symmetric in its emission
    /// time). By the symmetry argument of [`Tracked::track_mean`] the mean
    /// is f₀ up to the frames' discreteness; the one-axle curve fitted to
    /// the same points has its f₀ where the copies switch.
    #[test]
    fn track_mean_of_the_dominant_copies_is_f0() {
        let c = 137.0;
        let (tau0, f0, v, d) = (5.0, 318.0, 14.3, 29.9);
        let copies = [0.0, 3.3 / v, 4.75 / v];
        let axle = |k: usize| Curve {
            tau0_s: tau0 + copies[k],
            f0_hz: f0,
            speed_m_s: v,
            offset_m: d,
        };
        let arrivals: Vec<f64> = (0..3).map(|k| axle(k).arrival_s(c)).collect();
        let mut pts = Vec::new();
        let mut t = tau0 - 3.0;
        while t < tau0 + 4.0 {
            let k = (0..3)
                .min_by(|&a, &b| (t - arrivals[a]).abs().total_cmp(&(t - arrivals[b]).abs()))
                .unwrap();
            let cv = axle(k);
            let x = v * (cv.emission_time(t, c) - cv.tau0_s);
            if x.hypot(d) - d <= 6.0 {
                pts.push(Point {
                    t_s: t,
                    f_hz: cv.frequency(t, c),
                    sigma_hz: 0.5,
                    half_s: 0.0,
                    order: 1,
                });
            }
            t += 0.025;
        }
        let one = doppler::fit(&pts, axle(0), c).unwrap();
        let tracked = Tracked {
            points: pts.iter().map(|p| (*p, 1)).collect(),
            amps: vec![],
            fit: Some(one.clone()),
            fit_points: pts.clone(),
            layout: None,
            wander_s: 0.0,
            sweep: None,
            provisional: false,
        };
        // Every point is kept: the 4σ test is against the fit with χ²_ν.
        let (mean, sigma) = tracked.track_mean(&one, c).unwrap();
        let err = mean / f0 - 1.0;
        let fit_err = one.curve.f0_hz / f0 - 1.0;
        assert!(
            err.abs() < 5e-4,
            "mean {mean} ({err:+.2e}), fit {fit_err:+.2e}"
        );
        assert!(sigma > 0.0 && sigma.is_finite());
        assert!(
            fit_err.abs() > err.abs(),
            "mean {err:+.2e}, fit {fit_err:+.2e}"
        );
    }

    /// [`scatter_floored`] against its closed form: points on a cubic in t
    /// plus an alternating ±w, whose least-squares cubic is the cubic
    /// itself up to the alternation's small projection on the smooth
    /// basis. The residual's mean square is then w² n/(n − 4) to within
    /// that projection, so each σ becomes (σ² + w²)^{1/2} within 3%; a
    /// pure cubic keeps its σ to 1e-9.
    #[test]
    fn scatter_floor_is_the_wander_about_a_cubic() {
        let (n, w, sigma) = (60, 1.5, 0.04);
        let cubic = |t: f64| 264.0 - 4.0 * (t - 6.0) + 0.3 * (t - 6.0).powi(3);
        let pts = |wiggle: f64| -> Vec<Point> {
            (0..n)
                .map(|i| {
                    let t = 4.0 + 4.0 * i as f64 / (n - 1) as f64;
                    Point {
                        t_s: t,
                        f_hz: cubic(t) + wiggle * if i % 2 == 0 { 1.0 } else { -1.0 },
                        sigma_hz: sigma,
                        half_s: 0.0,
                        order: 1,
                    }
                })
                .collect()
        };
        let expect = (sigma * sigma + w * w * n as f64 / (n - 4) as f64).sqrt();
        for p in scatter_floored(&pts(w)) {
            assert!(
                (p.sigma_hz / expect - 1.0).abs() < 0.03,
                "{} vs {expect}",
                p.sigma_hz
            );
        }
        for p in scatter_floored(&pts(0.0)) {
            assert!((p.sigma_hz / sigma - 1.0).abs() < 1e-9, "{}", p.sigma_hz);
        }
    }

    /// [`TrackCubic`] through the points of an exact cubic,
    /// f = 264 − 4 (t − 6) + 0.3 (t − 6)³ on 4-8 s, which falls through
    /// 264 Hz at t = 6 s with slope −4 Hz/s (closed form): the fit
    /// reproduces it to 1e-9, the crossing within 1e-9 s, the slope within
    /// 1e-9 Hz/s; a frequency the track never reaches has no crossing, and
    /// a rising track none either.
    #[test]
    fn track_cubic_falls_through_its_mean_where_the_closed_form_does() {
        let pts = |sign: f64| -> Vec<Point> {
            (0..41)
                .map(|i| {
                    let t = 4.0 + 0.1 * i as f64;
                    Point {
                        t_s: t,
                        f_hz: 264.0 + sign * (-4.0 * (t - 6.0) + 0.3 * (t - 6.0).powi(3)),
                        sigma_hz: 0.1,
                        half_s: 0.0,
                        order: 1,
                    }
                })
                .collect()
        };
        let falling = pts(1.0);
        let cubic = TrackCubic::fit(&falling).unwrap();
        for p in &falling {
            assert!((cubic.at(p.t_s) - p.f_hz).abs() < 1e-9);
        }
        let (t, slope) = cubic.falls_through(264.0).unwrap();
        assert!((t - 6.0).abs() < 1e-9, "{t}");
        assert!((slope + 4.0).abs() < 1e-9, "{slope}");
        assert!(cubic.falls_through(300.0).is_none());
        assert!(TrackCubic::fit(&pts(-1.0))
            .unwrap()
            .falls_through(264.0)
            .is_none());
    }

    /// [`Tracked::crossing_curve`] on the exact one-axle track of a far
    /// pass heard only within x/d = ±0.63 of its closest approach (the
    /// truck's campaign geometry 18: 8.3 m/s at 43.1 m, f₀ 184.4 Hz,
    /// c_R 137.1 m/s, ±3.3 s about the arrival, uniform in t): the
    /// track's mean is f₀ to first order in M = V/c_R (f − f₀ is odd about
    /// the arrival to that order; measured +5.8e-4, against M² = 3.7e-3),
    /// the cubic falls through it at the arrival less that offset over the
    /// slope (measured −0.045 s, 0.107 Hz over 2.15 Hz/s) and, at the true
    /// V, d = f₀V²/(c_R |f′|) is the truth's within the cubic's truncation
    /// of −u/√(1 + u²) (measured +1.0%). Asserted: f₀ within 1e-3, the
    /// arrival within 0.1 s, d within 3%, and V as given.
    #[test]
    fn crossing_curve_of_a_far_pass_is_its_closest_approach() {
        let c = 137.1;
        let truth = Curve {
            tau0_s: 15.58,
            f0_hz: 184.4,
            speed_m_s: 8.3,
            offset_m: 43.1,
        };
        let t0 = truth.arrival_s(c);
        let fit_points: Vec<Point> = (0..=132)
            .map(|i| {
                let t = t0 - 3.3 + 0.05 * i as f64;
                Point {
                    t_s: t,
                    f_hz: truth.frequency(t, c),
                    sigma_hz: 0.1,
                    half_s: 0.0,
                    order: 1,
                }
            })
            .collect();
        let tracked = Tracked {
            points: vec![],
            amps: vec![],
            fit: None,
            fit_points,
            layout: None,
            wander_s: 0.0,
            sweep: None,
            provisional: false,
        };
        let cv = tracked.crossing_curve(c, truth.speed_m_s).unwrap();
        let (df, dt, dd) = (
            cv.f0_hz / truth.f0_hz - 1.0,
            cv.arrival_s(c) - t0,
            cv.offset_m / truth.offset_m - 1.0,
        );
        assert!(df.abs() < 1e-3, "f0 {df:+.2e}");
        assert!(dt.abs() < 0.1, "arrival {dt:+.3} s");
        assert!(dd.abs() < 0.03, "d {dd:+.3}");
        assert_eq!(cv.speed_m_s, truth.speed_m_s);
    }

    /// [`within_mach`] on a close pass whose track shows the sweep through
    /// the closest approach but not the asymptotes (V 8 m/s, d 20 m,
    /// ±1 s: ±22°, noise-free points on the exact curve): a fit that slid
    /// along the valley of equal slope to V = 60 m/s (d ∝ V², beyond
    /// MAX_MACH c_R = 20.6 m/s) is replaced by the bounded fit from starts
    /// on that valley, which finds the truth (V within 1e-3); a fit within
    /// the bound is returned as it is.
    #[test]
    fn within_mach_leaves_the_valley_of_equal_slope() {
        let c = 137.0;
        let truth = Curve {
            tau0_s: 6.0 - 20.0 / c,
            f0_hz: 264.0,
            speed_m_s: 8.0,
            offset_m: 20.0,
        };
        let pts: Vec<Point> = (0..41)
            .map(|i| {
                let t = truth.arrival_s(c) - 1.0 + 0.05 * i as f64;
                Point {
                    t_s: t,
                    f_hz: truth.frequency(t, c),
                    sigma_hz: 0.05,
                    half_s: 0.0,
                    order: 1,
                }
            })
            .collect();
        let slid = Curve {
            speed_m_s: 60.0,
            offset_m: 20.0 * (60.0f64 / 8.0).powi(2),
            tau0_s: truth.arrival_s(c) - 20.0 * (60.0f64 / 8.0).powi(2) / c,
            ..truth
        };
        let far = Fit {
            curve: slid,
            ..doppler::fit_below(&pts, truth, c, 30.0).unwrap()
        };
        let fixed = within_mach(&pts, far, c);
        assert!(
            (fixed.curve.speed_m_s / 8.0 - 1.0).abs() < 1e-3,
            "{:?}",
            fixed.curve
        );
        let near = doppler::fit_below(&pts, truth, c, 30.0).unwrap();
        assert_eq!(within_mach(&pts, near.clone(), c).curve, near.curve);
    }
}
