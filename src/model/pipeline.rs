//! The whole model for one case: vehicle and ground in, the spectra of
//! every stage out (Eqs 1, 2, 6, 7, 10, 11 in that order).

use std::f64::consts::TAU;

use num_complex::Complex64;

use super::check::{fmt_value, require, Bound};
use super::ground::{Ground, RayleighSpeed, WaveSpeeds};
use super::note::Note;
use super::rayleigh::RayleighGreen;
use super::site::Site;
use super::track_input::{
    auto_sample_rate, FftTransform, SamplingPlan, TrackInput, SAMPLES_PER_PULSE,
};
use super::vehicle::Vehicle;
use crate::{Error, Result};

/// A user's sample rate below this many samples per pulse period is raised
/// to it (with a note): below it the pulse shape itself is not resolved.
pub const MIN_SAMPLES_PER_PULSE: f64 = 8.0;

/// Below this k_R ρ at the track line Eq 11, the Rayleigh wave's far field,
/// is flagged ([`Note::NearField`]): its leading term is of relative order
/// 1/(k_R ρ), so 3 keeps the neglected terms near a third or less.
pub const NEAR_FIELD_K_RHO: f64 = 3.0;

/// Standard gravity, m/s² (for the static axle load).
pub const GRAVITY_M_S2: f64 = 9.80665;

/// Largest number of output bins (f_max/Δf + 1) accepted.
pub const MAX_BINS: usize = 10_000_000;

/// Most cycles of the pulse train or of f_max a window may hold: a phase of
/// 2π × 1e12 keeps about 1e-3 rad of precision in double precision.
pub const MAX_WINDOW_CYCLES: f64 = 1e12;

/// The observation window and frequency grid (checked by [`Grid::new`]
/// and [`Grid::with_sample_rate`]; errors name the quantities `window_s`,
/// `df_hz`, `fmax_hz`, `sample_rate_hz` of the origin [`GRID`]).
#[derive(Debug, Clone, Copy, PartialEq, serde::Serialize)]
pub struct Grid {
    pub(crate) window_s: f64,
    pub(crate) df_hz: f64,
    pub(crate) fmax_hz: f64,
    pub(crate) sample_rate_hz: Option<f64>,
}

/// The origin named by the grid's errors (a command line maps it and the
/// keys to its flags).
pub const GRID: &str = "grid";

/// The origin named by a scenario's errors (`range_m`, `offset_m`,
/// `position_m`; the grid's are [`GRID`]'s).
pub const SCENARIO: &str = "scenario";

impl Default for Grid {
    /// The paper's grid: T = 0.5 s, Δf = 0.1 Hz, f_max = 200 Hz.
    fn default() -> Self {
        Grid {
            window_s: 0.5,
            df_hz: 0.1,
            fmax_hz: 200.0,
            sample_rate_hz: None,
        }
    }
}

impl Grid {
    /// Checked constructor: a window T of `window_s`, bins 0, Δf, …, f_max
    /// (all > 0, Δf ≤ f_max, at most [`MAX_BINS`] bins).
    pub fn new(window_s: f64, df_hz: f64, fmax_hz: f64) -> Result<Self> {
        let grid = Grid {
            window_s,
            df_hz,
            fmax_hz,
            sample_rate_hz: None,
        };
        grid.validate()?;
        Ok(grid)
    }

    /// The same grid with the sample rate of the FFT path (None: the
    /// automatic [`auto_sample_rate`]); checked against Nyquist.
    pub fn with_sample_rate(mut self, sample_rate_hz: Option<f64>) -> Result<Self> {
        self.sample_rate_hz = sample_rate_hz;
        self.validate()?;
        Ok(self)
    }

    /// The same grid with another window T, s (checked).
    pub fn with_window(mut self, window_s: f64) -> Result<Self> {
        self.window_s = window_s;
        self.validate()?;
        Ok(self)
    }

    /// The same grid with another bin spacing Δf, Hz (checked).
    pub fn with_df(mut self, df_hz: f64) -> Result<Self> {
        self.df_hz = df_hz;
        self.validate()?;
        Ok(self)
    }

    /// The same grid with another highest frequency f_max, Hz (checked).
    pub fn with_fmax(mut self, fmax_hz: f64) -> Result<Self> {
        self.fmax_hz = fmax_hz;
        self.validate()?;
        Ok(self)
    }

    /// Observation window T, s (paper: 0.5).
    pub fn window_s(&self) -> f64 {
        self.window_s
    }

    /// Bin spacing Δf, Hz (paper: 0.1).
    pub fn df_hz(&self) -> f64 {
        self.df_hz
    }

    /// Highest frequency reported, Hz (paper: 200).
    pub fn fmax_hz(&self) -> f64 {
        self.fmax_hz
    }

    /// Sample rate of the FFT path; None = [`auto_sample_rate`].
    pub fn sample_rate_hz(&self) -> Option<f64> {
        self.sample_rate_hz
    }

    /// Number of bins 0, Δf, …, f_max (f_max included when it is on the grid).
    pub fn n_bins(&self) -> usize {
        (self.fmax_hz / self.df_hz * (1.0 + 1e-12)).floor() as usize + 1
    }

    /// Check the grid on its own.
    pub fn validate(&self) -> Result<()> {
        let key =
            |key: &str, x: f64| require(key, x, Bound::Positive).map_err(|e| e.with_origin(GRID));
        key("window_s", self.window_s)?;
        key("df_hz", self.df_hz)?;
        key("fmax_hz", self.fmax_hz)?;
        if let Some(fs) = self.sample_rate_hz {
            key("sample_rate_hz", fs)?;
            if fs <= 2.0 * self.fmax_hz {
                return Err(Error::invalid(
                    GRID,
                    "sample_rate_hz",
                    fmt_value(fs),
                    format!(
                        "must exceed 2 x fmax_hz = {} Hz (Nyquist)",
                        2.0 * self.fmax_hz
                    ),
                ));
            }
        }
        if self.df_hz > self.fmax_hz {
            return Err(Error::invalid(
                GRID,
                "df_hz",
                fmt_value(self.df_hz),
                format!(
                    "must be <= fmax_hz = {} Hz (a coarser Δf leaves only the bin at 0 Hz)",
                    self.fmax_hz
                ),
            ));
        }
        // The bins are counted as n_bins counts them (0 to fmax inclusive),
        // and the count is printed whole: the message and the comparison
        // agree (10000001 bins, not "1.000e7", against the limit 10000000).
        let ratio = self.fmax_hz / self.df_hz;
        if ratio.is_nan() || ratio >= MAX_BINS as f64 || self.n_bins() > MAX_BINS {
            let bins = if ratio < 1e15 {
                self.n_bins().to_string()
            } else {
                format!("{:.3e}", ratio)
            };
            return Err(Error::GridTooLarge {
                fmax_hz: fmt_value(self.fmax_hz),
                df_hz: fmt_value(self.df_hz),
                bins,
                limit: MAX_BINS,
            });
        }
        Ok(())
    }
}

/// How Eq 2 is evaluated.
#[derive(Debug, Clone, Copy, PartialEq, Eq, Default, serde::Serialize)]
#[serde(rename_all = "lowercase")]
pub enum Transform {
    /// Trapezoidal rule summed by one FFT (the paper's method). Within 0.1%
    /// of the track input's maximum at the automatic sample rate, but the
    /// later stages reshape the spectrum, so a later column's error relative
    /// to its own maximum can be larger (see README, "What is approximate").
    Fft,
    /// The closed form of the half-sine pulses ([`TrackInput::transform_grid`]):
    /// exact at every bin, and so every later column too. The default.
    #[default]
    Exact,
}

/// Which Green's function carries the force to the sensor.
#[derive(Debug, Clone, Copy, PartialEq, Eq, Default, serde::Serialize)]
#[serde(rename_all = "lowercase")]
pub enum GreenFunction {
    /// Eq 11: the far-field Rayleigh wave (the paper's).
    #[default]
    Rayleigh,
    /// The full wave field of the half space or of the layered ground: near
    /// field, P, S, Rayleigh waves and layer modes ([`super::lamb`],
    /// [`super::layered`]); uses the exact Rayleigh root whatever
    /// `rayleigh` says, and complex wave speeds c(1 + iγ) for the loss.
    Full,
}

/// Where the vehicle is on a straight path past the sensor, so that each
/// axle has its own distance (the paper puts every axle at one
/// distance ρ, the default).
///
/// The path passes the sensor at `offset_m`; the first axle is at
/// `position_m` along it (0 at the closest approach, positive once past
/// it: the vehicle drives towards +x) and axle n at position_m − E_1n, at
/// distance ρ_n = ((position_m − E_1n)² + offset_m²)^{1/2}. Eq 11 (like the
/// full wave field of a vertical point force) is axisymmetric, so the
/// bearing enters only through ρ_n: v_z = F_t Σ_n e^{−iωE_1n/V} G(ω; ρ_n).
#[derive(Debug, Clone, Copy, PartialEq, serde::Serialize)]
pub struct Geometry {
    /// Closest distance of the path to the sensor, m.
    pub offset_m: f64,
    /// Position of the first axle along the path, m.
    pub position_m: f64,
}

impl Geometry {
    /// Checked constructor (offset > 0, position finite).
    pub fn new(offset_m: f64, position_m: f64) -> Result<Self> {
        let at = |e: Error| e.with_origin(SCENARIO);
        require("offset_m", offset_m, Bound::Positive).map_err(at)?;
        if !position_m.is_finite() {
            return Err(Error::invalid(
                SCENARIO,
                "position_m",
                fmt_value(position_m),
                "must be finite",
            ));
        }
        Ok(Geometry {
            offset_m,
            position_m,
        })
    }

    /// ρ_n for every axle, m.
    pub fn distances(&self, axles: &super::Axles) -> Vec<f64> {
        axles
            .positions_m()
            .iter()
            .map(|e| (self.position_m - e).hypot(self.offset_m))
            .collect()
    }
}

/// One case: a vehicle on a site, a sensor at a distance.
///
/// Made by [`Scenario::new`] with the paper's defaults, changed by the
/// `with_*` options, checked as a whole by [`Scenario::validate`] (which
/// [`Scenario::compute`] calls first). Its fields may be read and set;
/// more may come (`#[non_exhaustive]`).
#[derive(Debug, Clone, PartialEq)]
#[non_exhaustive]
pub struct Scenario {
    /// The vehicle (its speed included).
    pub vehicle: Vehicle,
    /// The ground: a half space, or layers over one (loss factors included).
    pub site: Site,
    /// Source-to-sensor distance ρ, m.
    pub range_m: f64,
    /// Which c_R.
    pub rayleigh: RayleighSpeed,
    /// Window and bins.
    pub grid: Grid,
    /// FFT or closed form for Eq 2.
    pub transform: Transform,
    /// Eq 11 or the full wave field (a layered site needs the full field).
    pub green: GreenFunction,
    /// Where the vehicle is (None: every axle at `range_m`, the paper's
    /// approximation). With a geometry, `range_m` is not used for the
    /// velocity; set it to the first axle's distance for the summaries.
    pub geometry: Option<Geometry>,
}

impl Scenario {
    /// `vehicle` on `site` seen at `range_m` (checked: > 0), with the
    /// paper's grid ([`Grid::default`]), the exact Rayleigh speed, the
    /// closed form of Eq 2 and Eq 11 (the full wave field for a layered
    /// site), every axle at `range_m`.
    pub fn new(vehicle: Vehicle, site: impl Into<Site>, range_m: f64) -> Result<Self> {
        let site = site.into();
        let range_m =
            require("range_m", range_m, Bound::Positive).map_err(|e| e.with_origin(SCENARIO))?;
        let green = if site.is_layered() {
            GreenFunction::Full
        } else {
            GreenFunction::Rayleigh
        };
        Ok(Scenario {
            vehicle,
            site,
            range_m,
            rayleigh: RayleighSpeed::default(),
            grid: Grid::default(),
            transform: Transform::default(),
            green,
            geometry: None,
        })
    }

    /// The half space (the whole ground when the site is homogeneous).
    pub fn ground(&self) -> &Ground {
        self.site.ground()
    }

    /// With this grid.
    pub fn with_grid(mut self, grid: Grid) -> Self {
        self.grid = grid;
        self
    }

    /// With this Rayleigh speed (exact root or the paper's 0.92 c_t).
    pub fn with_rayleigh_speed(mut self, rayleigh: RayleighSpeed) -> Self {
        self.rayleigh = rayleigh;
        self
    }

    /// With this evaluation of Eq 2.
    pub fn with_transform(mut self, transform: Transform) -> Self {
        self.transform = transform;
        self
    }

    /// With this Green's function.
    pub fn with_green(mut self, green: GreenFunction) -> Self {
        self.green = green;
        self
    }

    /// With each axle at its own distance on a straight path.
    pub fn with_geometry(mut self, geometry: Option<Geometry>) -> Self {
        self.geometry = geometry;
        self
    }
}

/// The speed-independent stages on a grid ([`Scenario::fixed_stages`]).
#[derive(Debug, Clone, PartialEq)]
pub struct FixedStages {
    /// 2K_t(Z(ω) − 1), N/m, per bin (Eq 7).
    pub axle_force_per_input: Vec<Complex64>,
    /// v_z/F_z at ρ, (m/s)/N, per bin (Eq 11).
    pub green: Vec<Complex64>,
    /// With a [`Geometry`]: v_z/F at each axle's own distance, per axle and
    /// bin (empty otherwise).
    pub green_per_axle: Vec<Vec<Complex64>>,
}

/// Quantities derived from a scenario, for summaries and peak labels.
#[derive(Debug, Clone, Copy, PartialEq, serde::Serialize)]
pub struct Derived {
    /// f_tr = V/a, Hz.
    pub track_hz: f64,
    /// f_wb = V/E_12, Hz (None for one axle).
    pub wheelbase_hz: Option<f64>,
    /// Wheel-hop frequency ω_0/2π, Hz.
    pub wheel_hop_hz: f64,
    /// Tyre frequency ω_t/2π, Hz.
    pub tyre_hz: f64,
    /// Body-bounce frequency of a 2-DOF body, Hz (undamped; None with the
    /// body held still, and then not serialised).
    #[serde(skip_serializing_if = "Option::is_none")]
    pub body_bounce_hz: Option<f64>,
    /// c_l, c_t, c_R, m/s.
    pub speeds: WaveSpeeds,
    /// Number of axles N.
    pub axles: usize,
    /// The Green's function used.
    pub green: GreenFunction,
}

/// The spectra of every stage on the grid 0, Δf, …, f_max (complex; the
/// outputs report magnitudes).
#[derive(Debug, Clone, PartialEq)]
pub struct Spectrum {
    /// Bin frequencies, Hz.
    pub frequency_hz: Vec<f64>,
    /// z_r(ω), m/Hz (Eq 2).
    pub track_input: Vec<Complex64>,
    /// F_t(ω), one axle, N/Hz (Eq 7).
    pub force_axle: Vec<Complex64>,
    /// F_z^mw(ω), all axles, N/Hz (Eq 10).
    pub force_vehicle: Vec<Complex64>,
    /// v_z(ω) at ρ, (m/s)/Hz (Eq 11).
    pub velocity: Vec<Complex64>,
    /// The FFT sampling used (None for the closed form).
    pub sampling: Option<SamplingPlan>,
    /// Derived quantities.
    pub derived: Derived,
    /// Advisories for the user (e.g. a sample rate below the automatic one).
    pub notes: Vec<Note>,
}

/// Points per period at which the lift-off check samples the axle force.
const LIFT_OFF_PHASES: usize = 1024;

/// max_j |Σ_m Re(a_m e^{i m 2πj/n})| by the direct sum: the oracle of
/// [`Scenario::lift_off_ratio`]'s FFT.
fn lift_off_direct(lines: &[(f64, Complex64)], n: usize) -> f64 {
    (0..n)
        .map(|j| {
            let phase = TAU * j as f64 / n as f64;
            lines
                .iter()
                .map(|(m, a)| (a * Complex64::from_polar(1.0, m * phase)).re)
                .sum::<f64>()
                .abs()
        })
        .fold(0.0, f64::max)
}

impl Scenario {
    /// Check everything that depends on more than one part, before any work.
    pub fn validate(&self) -> Result<()> {
        self.grid.validate()?;
        require("range_m", self.range_m, Bound::Positive).map_err(|e| e.with_origin(SCENARIO))?;
        let period = 1.0 / self.vehicle.track_hz();
        if self.grid.window_s < period {
            return Err(Error::invalid(
                GRID,
                "window_s",
                fmt_value(self.grid.window_s),
                format!(
                    "must hold at least one pulse: >= a/V = {period:.4} s for {} at {} m/s",
                    self.vehicle.name(),
                    self.vehicle.speed_m_s()
                ),
            ));
        }
        if self.site.is_layered() && self.green == GreenFunction::Rayleigh {
            return Err(Error::invalid(
                SCENARIO,
                "green",
                "rayleigh",
                format!(
                    "Eq 11 is the Rayleigh wave of a homogeneous half space, and this site has {} layer(s): \
                     use GreenFunction::Full",
                    self.site.layers().len()
                ),
            ));
        }
        self.validate_precision()?;
        if self.transform == Transform::Fft {
            // Refuse an impossible FFT now, not at the first computation.
            self.sampling_plan()?;
        }
        Ok(())
    }

    /// Refuse a window holding so many pulses or cycles that the phases of
    /// Eq 2 (ω T/2, k/f_tr near T/2) keep no significant digit: beyond
    /// [`MAX_WINDOW_CYCLES`] the spectrum would silently come out as noise
    /// or zeros.
    fn validate_precision(&self) -> Result<()> {
        let f_tr = self.vehicle.track_hz();
        let cycles = self.grid.window_s * f_tr.max(self.grid.fmax_hz);
        if cycles.is_finite() && cycles <= MAX_WINDOW_CYCLES {
            return Ok(());
        }
        Err(Error::WindowTooLong {
            window_s: self.grid.window_s,
            cycles,
            track_hz: f_tr,
            speed_m_s: self.vehicle.speed_m_s(),
            pitch_m: self.vehicle.profile().pitch_m(),
            fmax_hz: self.grid.fmax_hz,
            limit: MAX_WINDOW_CYCLES,
        })
    }

    /// The ground as layers over the half space (none for a homogeneous one).
    pub fn layered(&self) -> super::layered::LayeredGround {
        self.site.layered_ground()
    }

    /// The estimated time of the layered wave field on this machine's
    /// threads, s ([`super::layered::LayeredGround::seconds_for`]; 0 unless
    /// `--green full` on a layered ground).
    pub fn wave_field_seconds(&self) -> f64 {
        self.layered().seconds_for(self.wave_field_evaluations())
    }

    /// Upper bound on the layered wave field's kernel evaluations (0 unless
    /// `--green full` on a layered ground).
    pub fn wave_field_evaluations(&self) -> f64 {
        if self.green != GreenFunction::Full || !self.site.is_layered() {
            return 0.0;
        }
        let layered = self.layered();
        let at = |r: f64| layered.kernel_evaluations(self.grid.fmax_hz, self.grid.n_bins(), r);
        at(self.range_m)
            + self.geometry.map_or(0.0, |g| {
                g.distances(self.vehicle.axles())
                    .iter()
                    .map(|&r| at(r))
                    .sum()
            })
    }

    /// Derived quantities.
    pub fn derived(&self) -> Derived {
        // The body still: Eq 7's wheel hop; a 2-DOF body: its two modes.
        let (body_bounce_hz, wheel_hop_hz) = self.vehicle.body().modes_hz(&self.vehicle.wheel());
        Derived {
            track_hz: self.vehicle.track_hz(),
            wheelbase_hz: self.vehicle.wheelbase_hz(),
            wheel_hop_hz,
            tyre_hz: self.vehicle.wheel().tyre_hz(),
            body_bounce_hz,
            speeds: self.ground().wave_speeds(self.rayleigh),
            axles: self.vehicle.axles().count(),
            green: self.green,
        }
    }

    /// The FFT sampling this scenario uses, and any note about it.
    pub fn sampling_plan(&self) -> Result<(SamplingPlan, Option<Note>)> {
        let f_tr = self.vehicle.track_hz();
        let auto = auto_sample_rate(f_tr, self.grid.fmax_hz);
        let floor = MIN_SAMPLES_PER_PULSE * f_tr;
        let (rate, note) = match self.grid.sample_rate_hz {
            None => (auto, None),
            Some(fs) if fs < floor => (
                floor,
                Some(Note::SampleRateRaised {
                    asked_hz: fs,
                    used_hz: floor,
                    track_hz: f_tr,
                    auto_hz: auto,
                }),
            ),
            Some(fs) if fs < auto => (
                fs,
                Some(Note::SampleRateBelowAuto {
                    asked_hz: fs,
                    auto_hz: auto,
                }),
            ),
            Some(fs) => (fs, None),
        };
        let plan = SamplingPlan::new(self.grid.window_s, self.grid.df_hz, rate).map_err(|e| match e {
            Error::Invalid {
                origin,
                key,
                value,
                allowed,
            } if self.grid.sample_rate_hz.is_none() && rate == SAMPLES_PER_PULSE * f_tr => Error::Invalid {
                origin,
                key,
                value,
                allowed: format!(
                    "{allowed} (the automatic rate is 64 x V/a, V/a = {f_tr:.4e} Hz: check speed_m_s and \
                     profile.pitch_m)"
                ),
            },
            other => other,
        })?;
        Ok((plan, note))
    }

    /// The stages that do not depend on the speed, on this scenario's grid:
    /// the axle force per unit input 2K_t(Z − 1) (Eq 7) and the Green's
    /// function v_z/F_z at ρ (Eq 11). A sweep over speed computes them once.
    pub fn fixed_stages(&self) -> FixedStages {
        let n = self.grid.n_bins();
        let d_omega = TAU * self.grid.df_hz;
        let vehicle = &self.vehicle;
        FixedStages {
            axle_force_per_input: (0..n)
                .map(|k| vehicle.axle_force_per_input(d_omega * k as f64))
                .collect(),
            green: self.green_at(self.range_m),
            green_per_axle: match &self.geometry {
                Some(g) => g
                    .distances(self.vehicle.axles())
                    .iter()
                    .map(|&r| self.green_at(r))
                    .collect(),
                None => Vec::new(),
            },
        }
    }

    /// The Green's function v_z/F at distance `range_m` on the grid.
    fn green_at(&self, range_m: f64) -> Vec<Complex64> {
        let n = self.grid.n_bins();
        let d_omega = TAU * self.grid.df_hz;
        match self.green {
            GreenFunction::Rayleigh => RayleighGreen::new(self.ground(), self.rayleigh)
                .velocity_per_force_grid(d_omega, n, range_m),
            GreenFunction::Full => self.layered().velocity_per_force_grid(d_omega, n, range_m),
        }
    }

    /// The peak of the steady dynamic axle force |F_t(t) − mean| over the
    /// static axle load M_v g/N. F_t(t) is the half-sine's Fourier series
    /// (c_1 = 1/(4i), c_2k = −1/(π(4k² − 1)), PHYSICS.md) through Eq 7, 200
    /// harmonics (the terms fall as 1/m²; a table's or series' own, to
    /// m = 200), through the vehicle's body model, sampled at 1024 points per
    /// period. Above 1 the wheels would lift off: the model, whose tyre
    /// pushes as well as pulls, no longer holds.
    pub fn lift_off_ratio(&self) -> f64 {
        let v = &self.vehicle;
        let lines = self.axle_force_lines();
        // Σ_m Re(a_m e^{imφ_j}) at φ_j = 2πj/1024: one inverse real FFT of
        // the half amplitudes (the lines stop at m = 200 < 512), where the
        // direct sum took 1024 × 101 sines and cosines (it is the test's
        // oracle).
        let mut spectrum = vec![Complex64::new(0.0, 0.0); LIFT_OFF_PHASES / 2 + 1];
        for &(m, a) in &lines {
            spectrum[m as usize] = 0.5 * a;
        }
        let mut force = vec![0.0; LIFT_OFF_PHASES];
        let peak = match super::fft::inverse(LIFT_OFF_PHASES).process(&mut spectrum, &mut force) {
            Ok(()) => force.iter().fold(0.0, |p: f64, x| p.max(x.abs())),
            // Bins 0 and N/2 hold nothing, so the transform cannot refuse;
            // if it did, the direct sum.
            Err(_) => lift_off_direct(&lines, LIFT_OFF_PHASES),
        };
        peak / (v.mass_kg() * GRAVITY_M_S2 / v.axles().count() as f64)
    }

    /// The steady axle force's lines (m, amplitude) at m V/a, m = 1 … 200
    /// where the profile has them (the half-sine: m = 1 and the even m),
    /// Eq 7 (or the 2-DOF body's force) on the profile's Fourier coefficients.
    fn axle_force_lines(&self) -> Vec<(f64, Complex64)> {
        let v = &self.vehicle;
        let omega = TAU * v.track_hz();
        (1..=200usize)
            .filter_map(|m| {
                let c = v.profile().shape().coefficient(m)?;
                let w = m as f64 * omega;
                Some((
                    m as f64,
                    2.0 * v.profile().height_m() * c * v.axle_force_per_input(w),
                ))
            })
            .collect()
    }

    /// Run the model, with a warning in the notes where the wheels would
    /// lift off ([`Self::lift_off_ratio`]; a sweep's cases, through
    /// [`Self::compute_with`], skip that check).
    pub fn compute(&self) -> Result<Spectrum> {
        let mut spectrum = self.compute_with(&self.fixed_stages())?;
        let mut notes = Vec::new();
        if self.grid.window_s * self.grid.df_hz > 1.0 + 1e-9 {
            notes.push(Note::WindowLongerThanBin {
                window_s: self.grid.window_s,
                df_hz: self.grid.df_hz,
            });
        }
        if self.green == GreenFunction::Rayleigh {
            // Eq 11 is the Rayleigh wave's far field: k_R ρ ≫ 1.
            let rho = self
                .geometry
                .map(|g| {
                    g.distances(self.vehicle.axles())
                        .into_iter()
                        .fold(f64::INFINITY, f64::min)
                })
                .unwrap_or(self.range_m);
            let k_rho =
                TAU * self.vehicle.track_hz() * rho / self.ground().wave_speeds(self.rayleigh).c_r;
            if k_rho < NEAR_FIELD_K_RHO {
                notes.push(Note::NearField {
                    k_rho,
                    range_m: rho,
                });
            }
        }
        let lift = self.lift_off_ratio();
        if lift > 1.0 {
            let axles = self.vehicle.axles().count();
            notes.push(Note::LiftOff {
                ratio: lift,
                static_load_n: self.vehicle.mass_kg() * GRAVITY_M_S2 / axles as f64,
                mass_kg: self.vehicle.mass_kg(),
                axles,
            });
        }
        spectrum.notes.extend(notes);
        Ok(spectrum)
    }

    /// Run the model with the speed-independent stages given (they must be
    /// this scenario's [`Self::fixed_stages`], or those of one that differs
    /// only in speed).
    pub fn compute_with(&self, fixed: &FixedStages) -> Result<Spectrum> {
        self.validate()?;
        let n_bins = self.grid.n_bins();
        let track = TrackInput::new(
            self.vehicle.profile(),
            self.vehicle.speed_m_s(),
            self.grid.window_s,
        )?;
        let mut notes = Vec::new();
        let (track_input, sampling) = match self.transform {
            Transform::Fft => {
                let (plan, note) = self.sampling_plan()?;
                notes.extend(note);
                (
                    with_fft(plan, |fft| fft.transform(&track, n_bins)),
                    Some(plan),
                )
            }
            Transform::Exact => (track.transform_grid(self.grid.df_hz, n_bins), None),
        };
        let mut spectrum = self.stages_from_input(track_input, fixed);
        spectrum.sampling = sampling;
        spectrum.notes = notes;
        spectrum.check_finite()?;
        Ok(spectrum)
    }

    /// The whole chain per unit input, v_z/z_r at every bin of `fixed`'s
    /// grid, (m/s)/m: Eqs 7, 10 and 11 (with this scenario's geometry, if
    /// any) applied to z_r = 1. A random input (terrain roughness,
    /// [`super::roughness`]) goes through this transfer.
    pub fn velocity_per_input(&self, fixed: &FixedStages) -> Vec<Complex64> {
        let n = fixed.green.len();
        self.stages_from_input(vec![Complex64::new(1.0, 0.0); n], fixed)
            .velocity
    }

    /// Eqs 7, 10 and 11 applied to a given z_r on the grid.
    fn stages_from_input(&self, track_input: Vec<Complex64>, fixed: &FixedStages) -> Spectrum {
        let n = track_input.len();
        assert_eq!(fixed.green.len(), n, "fixed stages of another grid");
        let d_omega = TAU * self.grid.df_hz;
        let green = &fixed.green;
        let axles = self
            .vehicle
            .axles()
            .phase_sums(d_omega, self.vehicle.speed_m_s(), n);
        let bins = super::decimal::Grid::new(0.0, self.grid.df_hz);
        let frequency_hz: Vec<f64> = (0..n).map(|k| bins.point(k)).collect();
        let force_axle: Vec<Complex64> = track_input
            .iter()
            .zip(&fixed.axle_force_per_input)
            .map(|(z, h)| h * z)
            .collect();
        let force_vehicle: Vec<Complex64> =
            force_axle.iter().zip(&axles).map(|(f, a)| f * a).collect();
        let velocity = if fixed.green_per_axle.is_empty() {
            force_vehicle
                .iter()
                .zip(green)
                .map(|(f, g)| f * g)
                .collect()
        } else {
            // Each axle from its own distance: F_t Σ_n e^{−iωE_1n/V} G(ω; ρ_n).
            let delays: Vec<f64> = self
                .vehicle
                .axles()
                .positions_m()
                .iter()
                .map(|e| e / self.vehicle.speed_m_s())
                .collect();
            (0..n)
                .map(|k| {
                    let w = d_omega * k as f64;
                    let sum: Complex64 = delays
                        .iter()
                        .zip(&fixed.green_per_axle)
                        .map(|(d, g)| Complex64::from_polar(1.0, -w * d) * g[k])
                        .sum();
                    force_axle[k] * sum
                })
                .collect()
        };
        Spectrum {
            frequency_hz,
            track_input,
            force_axle,
            force_vehicle,
            velocity,
            sampling: None,
            derived: self.derived(),
            notes: Vec::new(),
        }
    }
}

/// |z|, as every output reports it: sqrt(re² + im²) where that cannot
/// overflow or underflow (every value the model produces in practice; twice
/// as fast as `hypot`), `hypot` otherwise. Both are within an ulp of |z|.
#[inline]
pub fn magnitude(z: Complex64) -> f64 {
    let m = z.re.abs().max(z.im.abs());
    if m > 1e-150 && m < 1e150 {
        (z.re * z.re + z.im * z.im).sqrt()
    } else {
        z.norm()
    }
}

/// Run `f` with this thread's FFT for `plan`, made once per plan: the plan
/// and its buffers (N = f_s/Δf points) cost more to make than to use.
fn with_fft<T>(plan: SamplingPlan, f: impl FnOnce(&mut FftTransform) -> T) -> T {
    thread_local! {
        static CACHE: std::cell::RefCell<Option<FftTransform>> = const { std::cell::RefCell::new(None) };
    }
    CACHE.with(|cell| {
        let mut slot = cell.borrow_mut();
        if slot.as_ref().is_none_or(|t| *t.plan() != plan) {
            *slot = Some(FftTransform::new(plan));
        }
        // Set just above when missing or stale.
        f(slot.as_mut().expect("FFT cached"))
    })
}

impl Spectrum {
    /// Refuse to hand on a non-finite number (a bug, or an input so extreme
    /// that f64 overflows).
    pub fn check_finite(&self) -> Result<()> {
        let columns = [
            ("track_input", &self.track_input),
            ("force_axle", &self.force_axle),
            ("force_vehicle", &self.force_vehicle),
            ("velocity", &self.velocity),
        ];
        for (name, col) in columns {
            if let Some(k) = col
                .iter()
                .position(|x| !(x.re.is_finite() && x.im.is_finite()))
            {
                return Err(Error::NonFinite(format!(
                    "the {name} spectrum is not finite at {} Hz: the inputs overflow double precision; check their magnitudes",
                    self.frequency_hz[k]
                )));
            }
        }
        Ok(())
    }

    /// |·| of a column.
    pub fn magnitudes(col: &[Complex64]) -> Vec<f64> {
        col.iter().map(|&x| magnitude(x)).collect()
    }
}

#[cfg(test)]
mod tests {
    /// The lift-off check's FFT equals the direct sum over its 1024 phases
    /// (to 1e-12), for both vehicles at several speeds.
    #[test]
    fn lift_off_fft_equals_the_direct_sum() {
        let (g, _) = crate::config::load_ground("sand").unwrap();
        for name in ["leopard1", "fuchs"] {
            let (v, _) = crate::config::load_vehicle(name).unwrap();
            for speed in [1.0, 3.9, 11.0] {
                let sc = super::Scenario::new(
                    v.clone().with_speed(speed).unwrap(),
                    g.site.clone(),
                    11.8,
                )
                .unwrap();
                let lines = sc.axle_force_lines();
                let load =
                    sc.vehicle.mass_kg() * super::GRAVITY_M_S2 / sc.vehicle.axles().count() as f64;
                let direct = super::lift_off_direct(&lines, super::LIFT_OFF_PHASES) / load;
                let fast = sc.lift_off_ratio();
                assert!(
                    (fast / direct - 1.0).abs() < 1e-12,
                    "{name} {speed}: {fast} vs {direct}"
                );
            }
        }
    }
}
