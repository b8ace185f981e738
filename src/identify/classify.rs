//! The class: which library vehicle explains the record best.
//!
//! # Method
//!
//! Each member k is put at the estimated speed (a pass-by's V; a
//! stationary record's V_k = f_tr a_k, its own pitch a_k) and its steady
//! line amplitudes |v_n| at a reference range ρ_ref
//! ([`crate::signal::SteadyState`], Eqs 1-11 at the lines n V/a_k) are
//! compared with the observed ones, the sensor gain G and the range ρ
//! fitted as nuisance parameters. Eq 11's range law gives
//!
//! ```text
//! ln A_n(obs) − ln |v_n(ρ_ref)| = G − γ ω_n ρ / c_R          (ρ ≥ 0)
//! ```
//!
//! (ρ^{−1/2} goes into G), a linear least-squares problem per member with
//! each line's scatter [`LINE_SIGMA_DB`]. The misfit is
//! χ²_k = Σ_n (residual_n/σ)² + (ln(a/a_k))²/(σ_a² + [`PITCH_TOL`]²), the
//! second term for a pass-by only (its pitch a = V/f_tr). The raw
//! posterior of equal priors is p_k = e^{−χ²_k/2} / (Σ_j e^{−χ²_j/2} +
//! e^{−[`REJECT_CHI2`]/2}), with a "none of these" hypothesis at the
//! rejection threshold. A member whose implied speed is outside 1 m/s to
//! 0.3 c_R is rejected.
//!
//! # Calibrated confidence
//!
//! The raw posterior is not a probability of being right: the 4 dB line
//! scatter is a guess, and vehicles outside the library are often fitted
//! by a member at χ² of a few (raw posterior 0.99). The reported
//! confidence is the logistic calibration of Platt ("Probabilistic
//! outputs for support vector machines", in *Advances in Large Margin
//! Classifiers*, MIT Press, 1999) of the raw score s = ln(p/(1 − p)) of
//! the best member (its log-odds against all the others and "none"):
//! P(the best member is the vehicle) = 1/(1 + e^{−(α + β s + γ S)}), S = 1
//! for a record without a pass-by (no pitch term; a missed pass-by is
//! where the identifier is most often wrong). [`CALIBRATION`] holds α, β,
//! γ fitted by maximum likelihood on a seeded campaign (its comment names
//! it; a record with a pass-by adds δ q, q = ln(σ_a/a) its pitch's
//! relative uncertainty); `tests/integration/identify.rs` `calibrate_identify` regenerates
//! them. Identified when the calibrated confidence is at least
//! [`IDENTIFY_MIN`] and the best χ² is within [`REJECT_CHI2`].

use crate::identify::{Options, PassByEstimate};
use crate::model::{Scenario, VehicleKind};
use crate::signal::SteadyState;
use crate::Result;

/// Scatter of an observed line amplitude about the model, dB (model error,
/// the axle sum's sensitivity to the spacings, and the estimate's noise).
pub const LINE_SIGMA_DB: f64 = 4.0;

/// Relative tolerance of a library pitch (a vehicle's real links or tread
/// differ from its file's by this much).
pub const PITCH_TOL: f64 = 0.02;

/// The χ² beyond which no member is taken: 4σ on one degree of freedom.
pub const REJECT_CHI2: f64 = 16.0;

/// Platt calibration of the raw score: P(right) = 1/(1 + e^{−(α + β s +
/// γ S)}), s the best member's raw log-odds ([`Class::raw_score`]), S = 1
/// for a record without a pass-by.
#[derive(Debug, Clone, Copy, PartialEq)]
pub struct Calibration {
    /// α, the intercept.
    pub intercept: f64,
    /// β, per unit of the raw log-odds.
    pub slope: f64,
    /// γ, added for a record without a pass-by.
    pub stationary: f64,
    /// δ, per unit of q = ln(σ_a/a), the pitch's relative uncertainty
    /// (q = 0 without a pass-by).
    pub pitch: f64,
}

impl Calibration {
    /// The calibrated probability that the best member is the vehicle,
    /// from the raw log-odds s and q = ln(σ_a/a) (None: no pass-by).
    pub fn probability(&self, raw_score: f64, pitch_log_sigma: Option<f64>) -> f64 {
        let z = self.intercept
            + self.slope * raw_score
            + pitch_log_sigma.map_or(self.stationary, |q| self.pitch * q);
        1.0 / (1.0 + (-z).exp())
    }
}

/// The calibration in use: fitted by `calibrate_identify`
/// (tests/integration/identify.rs) on the campaign of seeds 30000-30059
/// for each of leopard1, fuchs and the three test vehicles outside the
/// library (tests/data/vehicles/), 300 records (every fourth stationary,
/// 10 s; the others pass-bys at 2-15 m/s, 5-50 m), noise at 10 dB in-band
/// SNR on sand, of which 237 were ranked; refitted 2026-12-24 05:28 UTC
/// after step 4e's σ became the least-squares covariance with each band's
/// own noise correlation (σ_a up to √2 larger, so the pitch term's input
/// moved): Brier 0.0133 (the constants before, fitted 2026-12-23 21:20 on
/// 203 records, scored 0.0142 on the path before this change and 0.0184
/// after it). δ is positive: a small σ_a/a is less, not more, evidence
/// that the member is right (the wrong members' fits end on their own
/// confident minima). Weighted so that library and other vehicles each
/// total half: [`LIBRARY_PRIOR`].
pub const CALIBRATION: Calibration = Calibration {
    intercept: 2.8531,
    slope: 0.4754,
    stationary: -10.5240,
    pitch: 0.5552,
};

/// The prior probability, built into [`CALIBRATION`], that a ranked
/// record's vehicle is a library member. For another prior π the
/// calibrated log-odds shift by ln(π/(1 − π)) (Saerens, Latinne &
/// Decaestecker, "Adjusting the outputs of a classifier to new a priori
/// probabilities", Neural Computation 14 (2002) 21).
pub const LIBRARY_PRIOR: f64 = 0.5;

/// A member is identified when its calibrated confidence is at least this
/// (the best member more likely right than not).
pub const IDENTIFY_MIN: f64 = 0.5;

/// Floor of the pitch's relative σ in the calibration's q = ln(σ_a/a):
/// 1% (the pitch's error is rarely below it, docs/identify.md; the
/// campaign's q lies above ln 0.01 but for a few records).
pub const PITCH_SIGMA_FLOOR: f64 = 0.01;

/// The raw log-odds are clipped to ±this (a member rejected outright has
/// −∞).
pub const RAW_SCORE_CLIP: f64 = 30.0;

/// Track pitch above which an unidentified vehicle is called tracked, m:
/// track links are 0.1-0.2 m long, tyre tread blocks under 0.06 m.
pub const TRACKED_PITCH_M: f64 = 0.08;

/// A member whose implied speed is below this is rejected, m/s (a heavy
/// vehicle's walking pace).
pub const MIN_SPEED_M_S: f64 = 1.0;

/// The class fit's range ρ is kept in [0, this], m.
pub const MAX_RANGE_M: f64 = 1e4;

/// Reference range of the library's spectra, m.
const RHO_REF: f64 = 10.0;

/// One library member's fit.
#[derive(Debug, Clone, PartialEq, serde::Serialize)]
pub struct Candidate {
    /// The member's name.
    pub name: String,
    /// Tracked or wheeled.
    pub kind: VehicleKind,
    /// χ² of its fit (infinite when rejected).
    pub misfit: f64,
    /// Speed it was evaluated at, m/s.
    pub speed_m_s: f64,
    /// Fitted range, m.
    pub range_m: f64,
    /// Fitted gain: observed over model amplitude at the fitted range, dB.
    pub gain_db: f64,
    /// Raw posterior of equal priors (not calibrated).
    pub raw_posterior: f64,
}

/// The ranking and the decision.
#[derive(Debug, Clone, PartialEq, serde::Serialize)]
pub struct Class {
    /// Members, best first.
    pub candidates: Vec<Candidate>,
    /// The identified member, if any fits.
    pub identified: Option<String>,
    /// Tracked or wheeled, if known.
    pub kind: Option<VehicleKind>,
    /// How the kind was decided.
    pub kind_method: String,
    /// Calibrated probability that the best member is the vehicle
    /// ([`CALIBRATION`] of [`Class::raw_score`]; 0 when no member was
    /// ranked).
    pub confidence: f64,
    /// Raw posterior of the best member (equal priors, not calibrated).
    pub raw_posterior: f64,
    /// Raw score: the best member's log-odds ln(p/(1 − p)) of its raw
    /// posterior, clipped to ±[`RAW_SCORE_CLIP`].
    pub raw_score: f64,
    /// q = ln(σ_a/a) of the pass-by's pitch, σ_a/a floored at
    /// [`PITCH_SIGMA_FLOOR`] (0 without a pass-by), the calibration's
    /// second input.
    pub pitch_log_sigma: f64,
    /// How the confidence was calibrated.
    pub calibration: String,
    /// Method of the ranking.
    pub method: String,
}

impl Class {
    /// No ranking, with the reason.
    pub fn none(reason: &str) -> Self {
        Class {
            candidates: vec![],
            identified: None,
            kind: None,
            kind_method: reason.into(),
            confidence: 0.0,
            raw_posterior: 0.0,
            raw_score: -RAW_SCORE_CLIP,
            pitch_log_sigma: 0.0,
            calibration: reason.into(),
            method: reason.into(),
        }
    }
}

/// Rank `opts.library` on the observed (order, amplitude) lines.
pub fn rank(
    observed: &[(usize, f64)],
    f_tr: f64,
    pass_by: Option<&PassByEstimate>,
    opts: &Options,
    fs: f64,
) -> Result<Class> {
    let c = opts.rayleigh_speed_m_s;
    let gamma = opts.site.loss_factor();
    let sigma = LINE_SIGMA_DB / (20.0 / std::f64::consts::LN_10);
    let top = observed.iter().map(|o| o.0).max().unwrap_or(1);
    let mut candidates = Vec::new();
    for (name, v) in &opts.library {
        let a_k = v.profile().pitch_m();
        let speed = pass_by.map_or(f_tr * a_k, |p| p.speed_m_s.value);
        let reject = |speed: f64| Candidate {
            name: name.clone(),
            kind: v.kind(),
            misfit: f64::INFINITY,
            speed_m_s: speed,
            range_m: f64::NAN,
            gain_db: f64::NAN,
            raw_posterior: 0.0,
        };
        if !(MIN_SPEED_M_S..=0.3 * c).contains(&speed) {
            candidates.push(reject(speed));
            continue;
        }
        let vehicle = v.clone().with_speed(speed)?;
        let f_k = vehicle.track_hz();
        let sc = Scenario::new(vehicle, opts.site.clone(), RHO_REF)?;
        let fs_model = (2.5 * (top as f64 + 1.0) * f_k).max(fs.min(1e6));
        let lines = SteadyState::new(&sc, fs_model)?.amplitudes();
        // y_n = ln A_obs − ln |v_n|, x_n = γ ω_n / c_R: y = G − x ρ.
        let data: Vec<(f64, f64)> = observed
            .iter()
            .filter_map(|&(n, a)| {
                let m = lines.get(n)?.1;
                (m > 0.0 && a > 0.0).then(|| {
                    (
                        gamma * std::f64::consts::TAU * n as f64 * f_k / c,
                        a.ln() - m.ln(),
                    )
                })
            })
            .collect();
        if data.is_empty() {
            candidates.push(reject(speed));
            continue;
        }
        let k = data.len() as f64;
        let (sx, sy) = data.iter().fold((0.0, 0.0), |(a, b), p| (a + p.0, b + p.1));
        let (mx, my) = (sx / k, sy / k);
        let sxx: f64 = data.iter().map(|p| (p.0 - mx).powi(2)).sum();
        let sxy: f64 = data.iter().map(|p| (p.0 - mx) * (p.1 - my)).sum();
        // Slope −ρ; ρ kept in [0, 10 km]. One line: the range is
        // undetermined and held at ρ_ref (the pass-by's offset if known).
        let rho = if sxx > 0.0 {
            (-sxy / sxx).clamp(0.0, MAX_RANGE_M)
        } else {
            pass_by.map_or(RHO_REF, |p| p.offset_m.value)
        };
        let g = my + mx * rho;
        let shape: f64 = data
            .iter()
            .map(|p| ((p.1 - (g - p.0 * rho)) / sigma).powi(2))
            .sum();
        let pitch = pass_by.map_or(0.0, |p| {
            let rel = p.pitch_m.uncertainty / p.pitch_m.value;
            (p.pitch_m.value / a_k).ln().powi(2) / (rel * rel + PITCH_TOL * PITCH_TOL)
        });
        candidates.push(Candidate {
            name: name.clone(),
            kind: v.kind(),
            misfit: shape + pitch,
            speed_m_s: speed,
            range_m: rho,
            gain_db: 20.0 * g / std::f64::consts::LN_10,
            raw_posterior: 0.0,
        });
    }
    candidates.sort_by(|a, b| a.misfit.total_cmp(&b.misfit));
    let best = candidates.first().map_or(f64::INFINITY, |b| b.misfit);
    let weight = |x: f64| (-(x - best.min(REJECT_CHI2)) / 2.0).exp();
    let total: f64 = candidates.iter().map(|c| weight(c.misfit)).sum::<f64>() + weight(REJECT_CHI2);
    for cand in &mut candidates {
        cand.raw_posterior = weight(cand.misfit) / total;
    }
    // The best member's log-odds against every other hypothesis, from the
    // misfit differences (no rounding of a posterior near 1).
    let raw_score = if best.is_finite() {
        let others: f64 = candidates
            .iter()
            .skip(1)
            .map(|c| (-(c.misfit - best) / 2.0).exp())
            .sum::<f64>()
            + (-(REJECT_CHI2 - best) / 2.0).exp();
        (-others.ln()).clamp(-RAW_SCORE_CLIP, RAW_SCORE_CLIP)
    } else {
        -RAW_SCORE_CLIP
    };
    // The pitch's relative σ, floored at PITCH_SIGMA_FLOOR: the axle
    // sum's σ can be far too small (docs/identify.md step 4b), and the
    // campaign's records lie above it.
    let pitch_log_sigma = pass_by.map(|p| {
        (p.pitch_m.uncertainty / p.pitch_m.value)
            .max(PITCH_SIGMA_FLOOR)
            .ln()
    });
    let confidence = if candidates.is_empty() {
        0.0
    } else {
        CALIBRATION.probability(raw_score, pitch_log_sigma)
    };
    let chosen = candidates
        .first()
        .filter(|b| b.misfit <= REJECT_CHI2 && confidence >= IDENTIFY_MIN)
        .cloned();
    let (kind, kind_method) = match (&chosen, pass_by) {
        (Some(b), _) => (Some(b.kind), format!("that of the identified member, {}", b.name)),
        (None, Some(p)) => (
            Some(if p.pitch_m.value >= TRACKED_PITCH_M {
                VehicleKind::Tracked
            } else {
                VehicleKind::Wheeled
            }),
            format!(
                "from the pitch: a = {:.4} m against {TRACKED_PITCH_M} m (track links 0.1-0.2 m, tyre tread under 0.06 m)",
                p.pitch_m.value
            ),
        ),
        (None, None) => (None, "unknown: no member fits and a stationary record has no pitch".into()),
    };
    Ok(Class {
        identified: chosen.as_ref().map(|b| b.name.clone()),
        confidence,
        raw_posterior: candidates.first().map_or(0.0, |b| b.raw_posterior),
        raw_score,
        pitch_log_sigma: pitch_log_sigma.unwrap_or(0.0),
        calibration: format!(
            "Platt (1999) logistic map of the raw log-odds s{}: 1/(1 + exp(-({:.3} {:+.3} s {}))), fitted on the seeded campaign \
             of docs/identify.md; identified at {IDENTIFY_MIN} or more",
            if pass_by.is_some() { " and q = ln(sigma_a/a)" } else { "" },
            CALIBRATION.intercept,
            CALIBRATION.slope,
            match pitch_log_sigma {
                Some(_) => format!("{:+.3} q", CALIBRATION.pitch),
                None => format!("{:+.3} (no pass-by)", CALIBRATION.stationary),
            }
        ),
        candidates,
        kind,
        kind_method,
        method: format!(
            "each member at the estimated speed, its line amplitudes (Eqs 1-11) against the observed ones with gain and range fitted \
             (sigma {LINE_SIGMA_DB} dB per line), plus the pitch misfit for a pass-by (tolerance {:.0}%); posterior of equal priors with \
             a 'none' hypothesis at chi2 = {REJECT_CHI2}",
            100.0 * PITCH_TOL
        ),
    })
}
