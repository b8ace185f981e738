//! Detection along a pass-by (`detect --pass-by`): the vehicle drives a
//! straight path at closest distance d (the offset) past the sensor, and
//! the record is the moving-source synthesis of [`crate::signal::pass_by()`]
//! (each axle at its own instantaneous distance, each arrival with its
//! Doppler shift). The detectors run over back-to-back windows of T_w, one
//! of them centred on the closest approach t_c = −x_from/V + d/c_R.
//!
//! With noise independent between non-overlapping windows (exact for white
//! noise, and for coloured noise when its correlation time is short against
//! T_w), the pass is detected unless every window misses:
//!
//! ```text
//! P_d,pass = 1 − Π_w (1 − P_d(λ_w))
//! ```
//!
//! with λ_w each window's noncentrality ([`Detector::statistic`] of the
//! noise-free window). The expected false alarms over the pass are
//! (windows) × P_fa.

use std::cell::RefCell;
use std::collections::HashMap;

use super::{largest_range, DetectionRange, Detector, Kind};
use crate::model::Scenario;
use crate::signal::modal_pass_by::arrival_speed;
use crate::signal::{pass_by, Geophone, PassBy};
use crate::Result;

/// Points of the logarithmic offset grid a pass-by's detection range is
/// bracketed on (each is a whole synthesis, so fewer than the stationary
/// search's).
pub const PASS_GRID: usize = 16;

/// Relative tolerance of a pass-by's detection range.
pub const PASS_TOL: f64 = 1e-3;

/// The drive: from `from_m` to `to_m` along the path (0 = closest
/// approach), m.
#[derive(Debug, Clone, Copy, PartialEq, serde::Serialize)]
pub struct Drive {
    /// Start, m.
    pub from_m: f64,
    /// End, m.
    pub to_m: f64,
}

/// P_d of one pass at one offset.
#[derive(Debug, Clone, Copy, PartialEq, serde::Serialize)]
pub struct PassPrediction {
    /// Closest distance of the path d, m.
    pub offset_m: f64,
    /// Windows in the record.
    pub windows: usize,
    /// Time of the closest approach's arrival, s from the record's start.
    pub closest_s: f64,
    /// The largest λ of a window, energy detector.
    pub lambda_max_energy: f64,
    /// The largest λ of a window, comb detector.
    pub lambda_max_comb: f64,
    /// P_d of the pass, energy detector.
    pub pd_energy: f64,
    /// P_d of the pass, comb detector.
    pub pd_comb: f64,
    /// The record's largest |x|, m/s (V through a geophone).
    pub peak: f64,
    /// The peak reaches the digitiser's full scale.
    pub clipped: bool,
}

impl PassPrediction {
    /// P_d of `kind`.
    pub fn pd(&self, kind: Kind) -> f64 {
        match kind {
            Kind::Energy => self.pd_energy,
            Kind::Comb => self.pd_comb,
        }
    }
}

/// P_d of both detectors for one pass of `sc` at `offset_m` over `drive`.
pub fn predict_pass(
    sc: &Scenario,
    offset_m: f64,
    drive: Drive,
    det: &Detector,
    geophone: Option<&Geophone>,
) -> Result<PassPrediction> {
    let fs = det.spec.sample_rate_hz;
    let mut r = pass_by(sc, &PassBy::new(offset_m, drive.from_m, drive.to_m)?, fs)?;
    if let Some(g) = geophone {
        r = g.apply(&r);
    }
    let c_r = arrival_speed(sc);
    let closest_s = -drive.from_m / sc.vehicle.speed_m_s() + offset_m / c_r;
    let n = det.n;
    // The window centred on t_c, and its neighbours back to the start.
    let centre = ((closest_s - 0.5 * det.spec.window_s) * fs).round() as i64;
    let first = centre.rem_euclid(n as i64) as usize;
    let (mut windows, mut log_miss_e, mut log_miss_c) = (0, 0.0, 0.0);
    let (mut max_e, mut max_c) = (0.0_f64, 0.0_f64);
    let mut start = first;
    while start + n <= r.samples.len() {
        let x = &r.samples[start..start + n];
        let (le, lc) = (det.statistic(x, Kind::Energy), det.statistic(x, Kind::Comb));
        log_miss_e += (-det.pd(le, Kind::Energy)).ln_1p();
        log_miss_c += (-det.pd(lc, Kind::Comb)).ln_1p();
        (max_e, max_c) = (max_e.max(le), max_c.max(lc));
        windows += 1;
        start += n;
    }
    let peak = r.samples.iter().fold(0.0_f64, |m, v| m.max(v.abs()));
    Ok(PassPrediction {
        offset_m,
        windows,
        closest_s,
        lambda_max_energy: max_e,
        lambda_max_comb: max_c,
        pd_energy: -log_miss_e.exp_m1(),
        pd_comb: -log_miss_c.exp_m1(),
        peak,
        clipped: det.digitiser.is_some_and(|d| peak >= d.full_scale_v),
    })
}

/// Pass predictions by offset, each synthesis done once for both detectors.
pub struct PassCache<'a> {
    sc: &'a Scenario,
    drive: Drive,
    det: &'a Detector,
    geophone: Option<&'a Geophone>,
    done: RefCell<HashMap<u64, PassPrediction>>,
}

impl<'a> PassCache<'a> {
    /// An empty cache for `sc` over `drive`.
    pub fn new(
        sc: &'a Scenario,
        drive: Drive,
        det: &'a Detector,
        geophone: Option<&'a Geophone>,
    ) -> Self {
        PassCache {
            sc,
            drive,
            det,
            geophone,
            done: RefCell::new(HashMap::new()),
        }
    }

    /// The prediction at `offset_m` (computed once).
    pub fn at(&self, offset_m: f64) -> Result<PassPrediction> {
        if let Some(p) = self.done.borrow().get(&offset_m.to_bits()) {
            return Ok(*p);
        }
        let p = predict_pass(self.sc, offset_m, self.drive, self.det, self.geophone)?;
        self.done.borrow_mut().insert(offset_m.to_bits(), p);
        Ok(p)
    }

    /// The largest offset in [lo, hi] with P_d of the pass ≥ `target`
    /// ([`PASS_GRID`] points, then bisection to [`PASS_TOL`]).
    pub fn detection_range(
        &self,
        kind: Kind,
        target: f64,
        lo_m: f64,
        hi_m: f64,
    ) -> Result<DetectionRange> {
        largest_range(
            |d| Ok(self.at(d)?.pd(kind)),
            target,
            lo_m,
            hi_m,
            PASS_GRID,
            PASS_TOL,
        )
    }

    /// The largest offset within which the pass clips the digitiser.
    pub fn clipping_range(&self, lo_m: f64, hi_m: f64) -> Result<Option<DetectionRange>> {
        let Some(d) = self.det.digitiser else {
            return Ok(None);
        };
        largest_range(
            |o| Ok(self.at(o)?.peak),
            d.full_scale_v,
            lo_m,
            hi_m,
            PASS_GRID,
            PASS_TOL,
        )
        .map(Some)
    }
}
