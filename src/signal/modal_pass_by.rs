//! The pass-by on layered ground: the modal far field of the layers
//! ([`crate::model::layered::modal`]), each normal Rayleigh mode with its
//! own phase velocity (its Doppler shift), group velocity (the delay of the
//! drive's envelope) and modal amplitude, per track line.
//!
//! # Formula
//!
//! An axle emits the lines f(τ) = Σ_l F_l a(τ) e^{iω_l τ} (the half-sine
//! train's lines through the quarter car, Eq 7, and the drive's slow fade
//! a(τ)) from x(τ), at distance R(τ) from the sensor. The exact
//! moving-source integral u(t) = ∫ f(τ) g(t − τ; R(τ)) dτ, with one mode's
//! Green's function G_m(ω, R) = A_m(ω, R) e^{−ik_m(ω)R}, is evaluated by
//! stationary phase in (ω, τ) (PHYSICS.md, "moving harmonic source"; for a
//! dispersive mode, Whitham 1974, *Linear and Nonlinear Waves*, ch. 11, and
//! Aki & Richards 2002, ch. 7):
//!
//! ```text
//! ω_l = ω (1 + Ṙ/c_m(ω))          the Doppler shift, phase velocity c_m = ω/Re k_m
//! t   = τ + R(τ)/U_m(ω)           the envelope's delay, group velocity U_m = dω/dRe k_m
//! u(t) = 2 Re Σ_{l,m} F_l a(τ) G_m(ω, R(τ)) e^{i[ω(t − τ) + ω_l τ]} / (1 + Ṙ/U_m)
//! ```
//!
//! G_m at the received ω and the emission distance R(τ), and 1/(1 + Ṙ/U_m)
//! = dτ/dt, the 2-D stationary phase's determinant (its terms in
//! d²k/dω² · R̈ are of order V²/(c U) and left out). For a
//! non-dispersive mode U = c and this is the homogeneous pass-by's
//! [`super::pass_by()`] construction (G at ω/β, factor 1/β); at the closest
//! approach (Ṙ = 0) it is the stationary field F_l G_m(ω_l, R) exactly.
//!
//! **Fast**: per line the modes are computed once, at five Chebyshev
//! points across the line's Doppler band ω_l/(1 ± V/c_min), and their
//! wavenumbers and residues interpolated in ω (a quartic; k_m's derivative
//! gives U_m); each mode is matched from the line's own frequency to the
//! others by its wavenumber. Per sample only the stationary point (three
//! Newton steps, started from the previous sample's) and one Hankel
//! function per axle, line and mode are evaluated. The decimator of the
//! homogeneous pass-by is applied as its gain at each received frequency.
//!
//! **Valid** where the normal modes dominate the layered field (far from
//! the source, k r ≫ 1, and where the branch-cut part, the half space's
//! body waves and the leaky modes, is small: on weakly lossy ground; see
//! docs/layered-pass-by.md for the measured error), for V well below every
//! mode's group velocity (V < U_min/2 is required). Terrain roughness is
//! not followed on layered ground.

use std::f64::consts::{PI, TAU};

use num_complex::Complex64;
use rayon::prelude::*;

use super::pass_by::{fade, input_lines, PassBy, OVERSAMPLE};
use super::record::{Record, Unit, MAX_SAMPLES};
use super::sensor::Decimator;
use super::SIGNAL;
use crate::model::layered::modal::Mode;
use crate::model::layered::LayeredGround;
use crate::model::Scenario;
use crate::{Error, Result};

/// Chebyshev points across a line's Doppler band at which the modes are
/// computed (odd, so that the line's own frequency is one of them).
const NODES: usize = 5;

/// The band's relative half-width is this many times the largest Doppler
/// shift, (V/c_min)/(1 − V/c_min) ...
const BAND_SAFETY: f64 = 1.25;

/// ... and at least this (a band for the group velocity at any speed).
const MIN_BAND: f64 = 2e-3;

/// A mode at the band's other points is the one nearest its wavenumber at
/// the line, scaled by frequency, if it is nearer than this fraction of the
/// distance to every other mode there.
const MATCH_FRACTION: f64 = 0.5;

/// Modes weaker than this, relative to the strongest mode of any line, at
/// both the closest and the farthest distance of the drive, are left out.
const NEGLIGIBLE: f64 = 1e-6;

/// Newton steps per sample for the stationary point (from the previous
/// sample's), and at the start of each block of samples.
const STEPS: usize = 3;
/// See [`STEPS`].
const START_STEPS: usize = 12;

/// Samples per block of the parallel synthesis.
const BLOCK: usize = 2048;

/// A polynomial in x ∈ [−1, 1] in Newton's form through the Chebyshev
/// points, with complex values.
#[derive(Debug, Clone)]
struct Newton {
    x: [f64; NODES],
    a: [Complex64; NODES],
}

impl Newton {
    fn nodes() -> [f64; NODES] {
        std::array::from_fn(|j| (PI * (j as f64 + 0.5) / NODES as f64).cos())
    }

    /// The interpolant of the values y at [`Self::nodes`] (divided differences).
    fn new(y: [Complex64; NODES]) -> Self {
        let x = Self::nodes();
        let mut a = y;
        for level in 1..NODES {
            for i in (level..NODES).rev() {
                a[i] = (a[i] - a[i - 1]) / (x[i] - x[i - level]);
            }
        }
        Newton { x, a }
    }

    /// The value and the derivative at x.
    fn at(&self, x: f64) -> (Complex64, Complex64) {
        let mut p = self.a[NODES - 1];
        let mut dp = Complex64::new(0.0, 0.0);
        for i in (0..NODES - 1).rev() {
            dp = dp * (x - self.x[i]) + p;
            p = p * (x - self.x[i]) + self.a[i];
        }
        (p, dp)
    }
}

/// One mode across one line's Doppler band: ω = ω_l (1 + b x).
#[derive(Debug, Clone)]
struct Branch {
    omega_l: f64,
    band: f64,
    /// k_m(ω), 1/m.
    k: Newton,
    /// Res K(k_m) times the decimator's gain at ω.
    residue: Newton,
}

impl Branch {
    fn x(&self, omega: f64) -> f64 {
        (omega / self.omega_l - 1.0) / self.band
    }

    /// k_m and its group slowness d Re k_m/dω at ω.
    fn wavenumber(&self, omega: f64) -> (Complex64, f64) {
        let (k, dk) = self.k.at(self.x(omega));
        (k, dk.re / (self.band * self.omega_l))
    }

    /// v_z/F of this mode at (ω, R), (m/s)/N, the decimator's gain included.
    fn velocity_per_force(&self, omega: f64, r: f64) -> Complex64 {
        let x = self.x(omega);
        let mode = Mode {
            wavenumber: self.k.at(x).0,
            residue: self.residue.at(x).0,
        };
        mode.velocity_per_force(omega, r)
    }
}

/// The modes of one line (the force line F_l, ω_l) that reach the sensor.
struct Line {
    omega: f64,
    force: Complex64,
    branches: Vec<Branch>,
}

/// The modes at the band's points, matched to those at the line's own
/// frequency (the middle point): one [`Branch`] per mode found at every
/// point.
fn branches(
    omega_l: f64,
    band: f64,
    modes: &[Vec<Mode>; NODES],
    gain: &[f64; NODES],
) -> Vec<Branch> {
    let x = Newton::nodes();
    let mid = NODES / 2;
    modes[mid]
        .iter()
        .filter_map(|centre| {
            let mut k = [Complex64::new(0.0, 0.0); NODES];
            let mut res = [Complex64::new(0.0, 0.0); NODES];
            for j in 0..NODES {
                let predicted = centre.wavenumber * (1.0 + band * x[j]);
                let mut by_distance: Vec<(f64, &Mode)> = modes[j]
                    .iter()
                    .map(|m| ((m.wavenumber - predicted).norm(), m))
                    .collect();
                by_distance.sort_by(|a, b| a.0.total_cmp(&b.0));
                let (d, m) = *by_distance.first()?;
                if let Some((d2, _)) = by_distance.get(1) {
                    if d > MATCH_FRACTION * d2 {
                        return None;
                    }
                }
                k[j] = m.wavenumber;
                res[j] = m.residue * gain[j];
            }
            Some(Branch {
                omega_l,
                band,
                k: Newton::new(k),
                residue: Newton::new(res),
            })
        })
        .collect()
}

/// The pass-by of `sc` (a layered site, `--green full`) at sample rate
/// `fs`: the record of [`super::pass_by()`] (same start, same lines, same
/// fade, the same decimator's gain), from the modal far field.
pub fn pass_by(sc: &Scenario, pass: &PassBy, fs: f64) -> Result<Record> {
    let v = sc.vehicle.speed_m_s();
    let f_tr = sc.vehicle.track_hz();
    if fs <= 2.0 * f_tr {
        return Err(Error::invalid(
            SIGNAL,
            "sample_rate_hz",
            fs,
            format!("must exceed 2 V/a = {:.1} Hz", 2.0 * f_tr),
        ));
    }
    let ground: LayeredGround = sc.layered();
    let (c_min, _) = ground.rayleigh_band();
    let mach = v / c_min;
    if mach >= 0.5 {
        return Err(Error::invalid(
            SIGNAL,
            "speed_m_s",
            v,
            format!(
                "a pass-by on layered ground needs V < c_min/2 = {:.2} m/s (half the lower bound of its modes' speeds)",
                0.5 * c_min
            ),
        ));
    }
    let drive_s = (pass.to_m - pass.from_m) / v;
    let positions = sc.vehicle.axles().positions_m();
    let delays: Vec<f64> = positions.iter().map(|e| e / v).collect();
    let last_delay = delays.last().copied().unwrap_or(0.0);
    let y = pass.offset_m;
    let dist = |x: f64| x.hypot(y);
    let rho_max = dist(pass.from_m)
        .max(dist(pass.to_m))
        .max(dist(pass.from_m - positions.last().copied().unwrap_or(0.0)));

    // The lines and their modes across each Doppler band.
    let band = (BAND_SAFETY * mach / (1.0 - mach)).max(MIN_BAND);
    let fir = Decimator::new(OVERSAMPLE);
    let fs_int = OVERSAMPLE as f64 * fs;
    let x = Newton::nodes();
    let lines_in: Vec<(f64, Complex64)> = input_lines(sc, fs)
        .iter()
        .enumerate()
        .filter(|(_, z)| z.norm() > 0.0)
        .map(|(m, z)| {
            let w = TAU * f_tr * m as f64;
            (w, z * sc.vehicle.axle_force_per_input(w))
        })
        .collect();
    let jobs: Vec<f64> = lines_in
        .iter()
        .flat_map(|&(w, _)| x.iter().map(move |xj| w * (1.0 + band * xj)))
        .collect();
    let mut computed = jobs
        .par_iter()
        .map(|&w| (ground.modes(w), fir.gain(w / TAU / fs_int)))
        .collect::<Vec<_>>()
        .into_iter();
    let mut lines: Vec<Line> = lines_in
        .iter()
        .map(|&(w, force)| {
            let at: Vec<(Vec<Mode>, f64)> = computed.by_ref().take(NODES).collect();
            let modes: [Vec<Mode>; NODES] = std::array::from_fn(|j| at[j].0.clone());
            let gain: [f64; NODES] = std::array::from_fn(|j| at[j].1);
            Line {
                omega: w,
                force,
                branches: branches(w, band, &modes, &gain),
            }
        })
        .collect();
    // Leave out the modes too weak to matter at both ends of the range.
    let strength =
        |l: &Line, b: &Branch, r: f64| (l.force * b.velocity_per_force(l.omega, r)).norm();
    let largest = |r: f64| {
        lines
            .iter()
            .flat_map(|l| l.branches.iter().map(move |b| strength(l, b, r)))
            .fold(0.0, f64::max)
    };
    let (near, far) = (largest(y), largest(rho_max));
    for l in lines.iter_mut() {
        let (w, force) = (l.omega, l.force);
        l.branches.retain(|b| {
            let s = |r: f64| (force * b.velocity_per_force(w, r)).norm();
            s(y) > NEGLIGIBLE * near || s(rho_max) > NEGLIGIBLE * far
        });
    }
    // The slowest envelope sets the record's length; every mode must
    // outrun the vehicle.
    let slowest = lines
        .iter()
        .flat_map(|l| l.branches.iter())
        .flat_map(|b| {
            x.iter()
                .map(move |&xj| b.wavenumber(b.omega_l * (1.0 + b.band * xj)).1)
        })
        .fold(1.0 / c_min, f64::max);
    if v * slowest >= 0.5 {
        return Err(Error::invalid(
            SIGNAL,
            "speed_m_s",
            v,
            format!(
                "a pass-by on layered ground needs V below half the slowest group velocity of its modes, {:.2} m/s",
                0.5 / slowest
            ),
        ));
    }
    let out_s = drive_s + last_delay + rho_max * slowest;
    let n = out_s * fs;
    if n.is_nan() || n > MAX_SAMPLES as f64 {
        return Err(Error::Usage(format!(
            "the pass-by lasts {out_s:.1} s (from_m {} to to_m {} at {v} m/s, plus the travel time) and would need \
             {n:.3e} samples at sample_rate_hz {fs} Hz, more than {MAX_SAMPLES}: shorten the drive or lower the rate",
            pass.from_m, pass.to_m
        )));
    }
    let n_out = (out_s * fs).ceil() as usize + 1;
    let mut samples = vec![0.0; n_out];
    samples
        .par_chunks_mut(BLOCK)
        .enumerate()
        .for_each(|(block, chunk)| {
            let t0 = (block * BLOCK) as f64 / fs;
            for &delay in &delays {
                for l in &lines {
                    for b in &l.branches {
                        add_mode(chunk, t0, fs, delay, drive_s, pass, v, l, b);
                    }
                }
            }
        });
    if let Some(i) = samples.iter().position(|s| !s.is_finite()) {
        return Err(Error::Usage(format!(
            "the layered pass-by is not finite at sample {i}: check the inputs' magnitudes"
        )));
    }
    Ok(Record {
        sample_rate_hz: fs,
        start_s: 0.0,
        samples,
        unit: Unit::VelocityMS,
    })
}

/// The speed at which a pass-by's closest approach reaches the sensor,
/// m/s: on layered ground with the full wave field the group velocity of
/// the fundamental mode at the track line V/a (a central difference of
/// its Re k over ±0.1%), else, or if that mode is not found there, the
/// Rayleigh speed of [`super::pass_by::rayleigh_speed`].
pub fn arrival_speed(sc: &Scenario) -> f64 {
    let fallback = super::pass_by::rayleigh_speed(sc);
    if !(sc.site.is_layered() && sc.green == crate::model::pipeline::GreenFunction::Full) {
        return fallback;
    }
    let ground = sc.layered();
    let w = TAU * sc.vehicle.track_hz();
    let h = 1e-3 * w;
    let k = |w: f64| ground.modes(w).first().map(|m| m.wavenumber.re);
    match (k(w - h), k(w + h)) {
        (Some(a), Some(b)) if b > a => 2.0 * h / (b - a),
        _ => fallback,
    }
}

/// How far the modal far field is from the full layered wave field at
/// the closest distance of `pass`: the rms over the track lines of the
/// record at `fs`, weighted by each line's force, of the difference,
/// relative to the full field's, (Σ|F_l (G_modal − G_full)|² /
/// Σ|F_l G_full|²)^{1/2} at ω_l and ρ = offset_m (one axle). A number to
/// print beside a layered pass-by: where it is small the modes dominate
/// and the pass-by is as close to the full field as the stationary record.
pub fn closest_approach_difference(sc: &Scenario, pass: &PassBy, fs: f64) -> f64 {
    let ground = sc.layered();
    let f_tr = sc.vehicle.track_hz();
    let terms: Vec<(f64, f64)> = input_lines(sc, fs)
        .iter()
        .enumerate()
        .filter(|(_, z)| z.norm() > 0.0)
        .collect::<Vec<_>>()
        .par_iter()
        .map(|&(m, z)| {
            let w = TAU * f_tr * m as f64;
            let force = z * sc.vehicle.axle_force_per_input(w);
            let full = ground.velocity_per_force(w, pass.offset_m);
            let modal = ground.modal_velocity_per_force(w, pass.offset_m);
            (
                (force * (modal - full)).norm_sqr(),
                (force * full).norm_sqr(),
            )
        })
        .collect();
    let (d, f) = terms
        .iter()
        .fold((0.0, 0.0), |(a, b), (x, y)| (a + x, b + y));
    if f > 0.0 {
        (d / f).sqrt()
    } else {
        0.0
    }
}

/// Add one axle's (delayed by `delay`) line `l` through mode `b` to the
/// samples of `chunk` (from t0, at fs): the stationary point (τ, ω) by
/// Newton's method, followed from sample to sample, and the mode's field
/// there (module docs).
#[allow(clippy::too_many_arguments)]
fn add_mode(
    chunk: &mut [f64],
    t0: f64,
    fs: f64,
    delay: f64,
    drive_s: f64,
    pass: &PassBy,
    v: f64,
    l: &Line,
    b: &Branch,
) {
    let y = pass.offset_m;
    let geometry = |tau: f64| {
        let x = pass.from_m + v * (tau - delay);
        let r = x.hypot(y);
        (r, v * x / r)
    };
    let (_, s0) = b.wavenumber(l.omega);
    let (mut tau, mut omega) = (t0 - y * s0, l.omega);
    let mut steps = START_STEPS;
    for (i, out) in chunk.iter_mut().enumerate() {
        let t = t0 + i as f64 / fs;
        for _ in 0..steps {
            let (r, r_dot) = geometry(tau);
            let (k, s_g) = b.wavenumber(omega);
            let jac = 1.0 + s_g * r_dot;
            // ω_l = ω + Re k(ω) Ṙ and t = τ + R s_g(ω), each by one Newton step.
            omega -= (omega + k.re * r_dot - l.omega) / jac;
            tau -= (tau + r * s_g - t) / jac;
        }
        steps = STEPS;
        let a = fade(tau - delay, drive_s);
        if a == 0.0 {
            continue;
        }
        let (r, r_dot) = geometry(tau);
        let (_, s_g) = b.wavenumber(omega);
        // The links' phase: u = τ − E/V + from/V, zero when this axle is at x = 0
        // (as in `pass_by`).
        let phase = omega * (t - tau) + l.omega * (tau - delay + pass.from_m / v);
        let g = b.velocity_per_force(omega, r) * l.force * Complex64::from_polar(1.0, phase);
        *out += 2.0 * a * g.re / (1.0 + s_g * r_dot);
    }
}

#[cfg(test)]
mod tests {
    use super::*;

    /// The Newton-form interpolant reproduces a quartic and its derivative.
    #[test]
    fn newton_form_is_exact_for_a_quartic() {
        let f = |x: f64| Complex64::new(1.0 + 2.0 * x - x.powi(4), 3.0 * x * x);
        let df = |x: f64| Complex64::new(2.0 - 4.0 * x.powi(3), 6.0 * x);
        let p = Newton::new(Newton::nodes().map(f));
        for x in [-1.0, -0.3, 0.0, 0.7, 1.0] {
            let (a, d) = p.at(x);
            assert!(
                (a - f(x)).norm() < 1e-13 && (d - df(x)).norm() < 1e-12,
                "{x}"
            );
        }
    }

    /// A "layered" ground of two layers of the half space's own material
    /// (the paper's sand) has one mode, the Rayleigh pole: its modal
    /// pass-by equals today's homogeneous full-wave pass-by restricted to
    /// that arrival ([`super::super::pass_by::pass_by_first_arrival`]),
    /// sample by sample, to 1e-3 of the record's peak between the drive's
    /// fades and 5e-3 within them, where the fade (a slow envelope here,
    /// the filtered force there) is treated differently (Leopard 1,
    /// 3.9 m/s, 15 m from the path, −20 to 20 m, 300 Hz; measured 1.2e-4
    /// and 3.2e-3); and the whole full-wave pass-by, body waves included,
    /// to the body waves' share (5% of the peak there; measured 3.9e-2).
    #[test]
    fn homogeneous_layers_give_the_homogeneous_pass_by() {
        use crate::model::layered::Layer;
        use crate::model::pipeline::GreenFunction;
        use crate::model::Site;
        let mut sc = crate::figures::paper_scenario("leopard1").unwrap().0;
        sc.green = GreenFunction::Full;
        let sand = *sc.ground();
        let pass = PassBy::new(15.0, -20.0, 20.0).unwrap();
        let fs = 300.0;
        let pole = super::super::pass_by::pass_by_first_arrival(&sc, &pass, fs).unwrap();
        let full = super::super::pass_by(&sc, &pass, fs).unwrap();
        let mut layered = sc.clone();
        layered.site = Site::layered(vec![Layer::new(2.0, sand).unwrap(); 2], sand);
        let modal = super::super::pass_by(&layered, &pass, fs).unwrap();
        let peak = pole.samples.iter().fold(0.0f64, |m, x| m.max(x.abs()));
        let worst = |r: &Record| {
            modal
                .samples
                .iter()
                .zip(&r.samples)
                .map(|(a, b)| (a - b).abs())
                .fold(0.0, f64::max)
                / peak
        };
        assert_eq!(modal.samples.len(), pole.samples.len());
        let steady = (3.0 * fs) as usize..(9.0 * fs) as usize;
        let inside = modal.samples[steady.clone()]
            .iter()
            .zip(&pole.samples[steady])
            .map(|(a, b)| (a - b).abs())
            .fold(0.0, f64::max)
            / peak;
        eprintln!(
            "modal - pole: {inside:.2e} of the peak between the fades, {:.2e} overall; modal - full {:.2e}",
            worst(&pole),
            worst(&full)
        );
        assert!(inside < 1e-3, "{inside}");
        assert!(worst(&pole) < 5e-3, "{}", worst(&pole));
        assert!(worst(&full) < 0.05, "{}", worst(&full));
    }
}
