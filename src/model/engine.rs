//! Engine harmonics through the air: an addition to the paper's model,
//! which names acousto-seismic coupling of the engine's sound as the
//! origin of the measured Leopard 1 lines at 19.65 Hz and its harmonics
//! (Section 3, discussion of Fig 8) but leaves it out.
//!
//! # Formula
//!
//! ```text
//! f_m = m f_0                         (harmonic m of the fundamental f_0)
//! f_0 = (rpm/60) · n_cyl · 2/n_str    (firing frequency; a four-stroke: rpm/60 · n_cyl/2)
//! p_m(r_ref) = √2 · 20 µPa · 10^(L_m/20)       (amplitude of an SPL L_m, dB re 20 µPa rms)
//! p_m(r) = p_m(r_ref) · (r_ref/r) · 10^(−α(f_m)(r − r_ref)/20) · g    (spherical spreading)
//! r = (ρ² + h²)^(1/2)                 (source at height h, sensor on the ground at ρ)
//! g = 2 (image source, rigid ground)  or 1 (free field)
//! v_m = C(f_m) · p_m(r)               (acoustic-to-seismic transfer ratio C, (m/s)/Pa)
//! v(t) = Σ_m v_m cos(2π f_m t)        (stationary tones, phase 0 at t = 0)
//! V(f) = Σ_m (v_m/2) T [sinc(π(f − f_m)T) + sinc(π(f + f_m)T)]    (window T, Eq 2's transform)
//! ```
//!
//! **Firing frequency.** A four-stroke cylinder fires once every two
//! crankshaft revolutions, a two-stroke once per revolution (Heywood,
//! *Internal Combustion Engine Fundamentals*, McGraw-Hill, 1988, ch. 1),
//! so n_cyl cylinders fire at rpm/60 · n_cyl · 2/n_str Hz.
//!
//! **Atmospheric absorption** α(f), dB/m, is ISO 9613-1:1993, *Acoustics —
//! Attenuation of sound during propagation outdoors — Part 1: Calculation
//! of the absorption of sound by the atmosphere*, Eqs (3)–(5) and Annex B
//! (the saturation vapour pressure): the classical and rotational part and
//! the vibrational relaxation of O₂ and N₂ ([`Atmosphere::absorption_db_per_m`]).
//! Defaults 20 °C, 70 % relative humidity, 101.325 kPa. At the engine's
//! tens of Hz α is below 0.1 dB/km (0.0088 dB/km at 19.65 Hz), so over
//! tens of metres it is negligible; it matters for long ranges and kHz.
//!
//! **Ground reflection.** The sensor is on the ground, so the direct path
//! and the path from the image source (mirrored in the ground) have the
//! same length r; over a rigid ground the reflection coefficient is 1 and
//! the pressure doubles (g = 2: pressure doubling at a rigid boundary,
//! e.g. Salomons, *Computational Atmospheric Acoustics*, Kluwer, 2001, the
//! image-source solution for a point source over a rigid plane). A finite
//! ground impedance lowers the spherical-wave reflection coefficient below
//! 1 at grazing incidence; at the low frequencies of engine lines a soil's
//! impedance is high and the rigid value is its limit. `image_source =
//! false` takes the free field (g = 1). Whether g belongs in the budget
//! depends on how the coupling ratio was measured: a ratio against the
//! pressure of a microphone on the ground (the usual way) wants g = 2.
//!
//! **Coupling.** The ratio C(f) of the ground's vertical velocity to the
//! acoustic pressure at the surface depends strongly on the soil (its
//! porosity, flow resistivity, layering) and shows resonances; it is the
//! user's to give, as a constant or a table of (f, C) interpolated in
//! log f – log C and held constant beyond its ends. The measured order of
//! magnitude for soils at tens to hundreds of Hz is 1e-6 to 1e-5 (m/s)/Pa
//! (the acoustic-to-seismic coupling measurements of Bass, Bolen and
//! co-workers, e.g. Sabatier, Bass, Bolen & Attenborough, "Acoustically
//! induced seismic waves", J. Acoust. Soc. Am. 80 (1986) 646; quoted from
//! memory as an order of magnitude, not as the values of a given soil).
//! [`TYPICAL_COUPLING_M_S_PER_PA`] is a labelled typical value for examples,
//! not a measurement.
//!
//! **Limits.** A fixed engine speed (the lines do not move with the
//! vehicle's speed unless the file's rpm is changed); every harmonic a
//! point monopole at one height, radiating equally in every direction;
//! no wind or temperature gradient (straight rays); the tones' phases 0 at
//! t = 0 (their phases relative to the track lines are unknown, so spectra
//! add them in power).

use std::f64::consts::{PI, TAU};

use num_complex::Complex64;

use super::check::{fmt_value, require, Bound};
use crate::{Error, Result};

/// The origin named by the engine's errors (a file replaces it).
pub const ENGINE: &str = "engine";

/// Reference sound pressure of a level in dB, Pa (rms).
pub const P_REF_PA: f64 = 20e-6;

/// A typical acoustic-to-seismic transfer ratio of soil, (m/s)/Pa: the
/// geometric middle of the 1e-6 – 1e-5 measured for soils at tens to
/// hundreds of Hz (see the module's notes). For examples; not a measurement.
pub const TYPICAL_COUPLING_M_S_PER_PA: f64 = 3e-6;

/// ISO 9613-1's reference temperature T_0, K (20 °C).
const T0_K: f64 = 293.15;
/// The triple-point isotherm T_01 of ISO 9613-1 Annex B, K.
const T01_K: f64 = 273.16;
/// ISO 9613-1's reference pressure p_r, kPa.
pub const P_R_KPA: f64 = 101.325;
/// Speed of sound at T_0, m/s (ISO 9613-1: c = 343.2 (T/T_0)^{1/2}).
const C0_M_S: f64 = 343.2;

/// Most harmonics an engine may list.
pub const MAX_HARMONICS: usize = 1000;

/// The air between the engine and the sensor: ISO 9613-1's meteorological
/// inputs (checked against the ranges the standard states for its
/// accuracy: −20 to 50 °C, pressures below 200 kPa).
#[derive(Debug, Clone, Copy, PartialEq, serde::Serialize)]
pub struct Atmosphere {
    temperature_c: f64,
    relative_humidity_pct: f64,
    pressure_kpa: f64,
}

impl Default for Atmosphere {
    /// 20 °C, 70 % relative humidity, 101.325 kPa.
    fn default() -> Self {
        Atmosphere {
            temperature_c: 20.0,
            relative_humidity_pct: 70.0,
            pressure_kpa: P_R_KPA,
        }
    }
}

impl Atmosphere {
    /// Checked constructor: −20 ≤ T ≤ 50 °C, 1 ≤ h_r ≤ 100 %, 50 ≤ p ≤ 200 kPa.
    pub fn new(temperature_c: f64, relative_humidity_pct: f64, pressure_kpa: f64) -> Result<Self> {
        let at = |e: Error| e.with_origin(ENGINE);
        Ok(Atmosphere {
            temperature_c: require("temperature_c", temperature_c, Bound::Within(-20.0, 50.0))
                .map_err(at)?,
            relative_humidity_pct: require(
                "relative_humidity_pct",
                relative_humidity_pct,
                Bound::Within(1.0, 100.0),
            )
            .map_err(at)?,
            pressure_kpa: require("pressure_kpa", pressure_kpa, Bound::Within(50.0, 200.0))
                .map_err(at)?,
        })
    }

    /// Air temperature, °C.
    pub fn temperature_c(&self) -> f64 {
        self.temperature_c
    }

    /// Relative humidity, %.
    pub fn relative_humidity_pct(&self) -> f64 {
        self.relative_humidity_pct
    }

    /// Ambient pressure, kPa.
    pub fn pressure_kpa(&self) -> f64 {
        self.pressure_kpa
    }

    /// Speed of sound c = 343.2 (T/T_0)^{1/2} m/s (ISO 9613-1, its note on
    /// the speed of sound; dry-air value, the humidity's effect is under 0.4 %).
    pub fn speed_of_sound_m_s(&self) -> f64 {
        C0_M_S * ((self.temperature_c + 273.15) / T0_K).sqrt()
    }

    /// The pure-tone absorption coefficient α(f), dB/m, ISO 9613-1:1993:
    ///
    /// ```text
    /// h = h_r (p_sat/p_r)/(p_a/p_r),  p_sat/p_r = 10^C,  C = −6.8346 (T_01/T)^1.261 + 4.6151
    /// f_rO = (p_a/p_r) (24 + 4.04e4 h (0.02 + h)/(0.391 + h))
    /// f_rN = (p_a/p_r) (T/T_0)^(−1/2) (9 + 280 h exp(−4.170 ((T/T_0)^(−1/3) − 1)))
    /// α = 8.686 f² [1.84e-11 (p_r/p_a)(T/T_0)^(1/2)
    ///       + (T/T_0)^(−5/2) (0.01275 e^(−2239.1/T)/(f_rO + f²/f_rO)
    ///                        + 0.1068 e^(−3352.0/T)/(f_rN + f²/f_rN))]
    /// ```
    ///
    /// (h the molar concentration of water vapour in %, T in K.)
    pub fn absorption_db_per_m(&self, f_hz: f64) -> f64 {
        let t = self.temperature_c + 273.15;
        let pa = self.pressure_kpa / P_R_KPA;
        let tr = t / T0_K;
        let c = -6.8346 * (T01_K / t).powf(1.261) + 4.6151;
        let h = self.relative_humidity_pct * 10f64.powf(c) / pa;
        let fr_o = pa * (24.0 + 4.04e4 * h * (0.02 + h) / (0.391 + h));
        let fr_n =
            pa * tr.powf(-0.5) * (9.0 + 280.0 * h * (-4.170 * (tr.powf(-1.0 / 3.0) - 1.0)).exp());
        let f2 = f_hz * f_hz;
        8.686
            * f2
            * (1.84e-11 / pa * tr.sqrt()
                + tr.powf(-2.5)
                    * (0.01275 * (-2239.1 / t).exp() / (fr_o + f2 / fr_o)
                        + 0.1068 * (-3352.0 / t).exp() / (fr_n + f2 / fr_n)))
    }
}

/// The acoustic-to-seismic transfer ratio C(f), (m/s)/Pa.
#[derive(Debug, Clone, PartialEq)]
pub enum Coupling {
    /// The same ratio at every frequency.
    Constant(f64),
    /// Measured values at increasing frequencies, interpolated in log f –
    /// log C, held at the end values outside.
    Table {
        /// Frequencies, Hz, strictly increasing, > 0.
        frequency_hz: Vec<f64>,
        /// Ratios, (m/s)/Pa, > 0.
        ratio_m_s_per_pa: Vec<f64>,
    },
}

/// Ratios accepted, (m/s)/Pa: far beyond anything measured on either side.
pub const COUPLING_RANGE: (f64, f64) = (1e-12, 1e-1);

impl Coupling {
    /// A checked constant ratio.
    pub fn constant(ratio: f64) -> Result<Self> {
        let (lo, hi) = COUPLING_RANGE;
        require("coupling_m_s_per_pa", ratio, Bound::Within(lo, hi))
            .map_err(|e| e.with_origin(ENGINE))?;
        Ok(Coupling::Constant(ratio))
    }

    /// A checked table (same lengths, at least one point, f > 0 strictly
    /// increasing, ratios within [`COUPLING_RANGE`]).
    pub fn table(frequency_hz: Vec<f64>, ratio_m_s_per_pa: Vec<f64>) -> Result<Self> {
        let (lo, hi) = COUPLING_RANGE;
        if frequency_hz.len() != ratio_m_s_per_pa.len() || frequency_hz.is_empty() {
            return Err(Error::invalid(
                ENGINE,
                "coupling_hz",
                format!("[{} values]", frequency_hz.len()),
                format!(
                    "must hold one frequency per value of coupling_m_s_per_pa ({} values), at least one",
                    ratio_m_s_per_pa.len()
                ),
            ));
        }
        for (i, (&f, &c)) in frequency_hz.iter().zip(&ratio_m_s_per_pa).enumerate() {
            require(&format!("coupling_hz[{i}]"), f, Bound::Within(1e-3, 1e6))
                .map_err(|e| e.with_origin(ENGINE))?;
            require(
                &format!("coupling_m_s_per_pa[{i}]"),
                c,
                Bound::Within(lo, hi),
            )
            .map_err(|e| e.with_origin(ENGINE))?;
            if i > 0 && f <= frequency_hz[i - 1] {
                return Err(Error::invalid(
                    ENGINE,
                    format!("coupling_hz[{i}]"),
                    fmt_value(f),
                    format!(
                        "must exceed the one before ({} Hz): the table's frequencies increase",
                        fmt_value(frequency_hz[i - 1])
                    ),
                ));
            }
        }
        Ok(Coupling::Table {
            frequency_hz,
            ratio_m_s_per_pa,
        })
    }

    /// C(f), (m/s)/Pa.
    pub fn at(&self, f_hz: f64) -> f64 {
        match self {
            Coupling::Constant(c) => *c,
            Coupling::Table {
                frequency_hz: f,
                ratio_m_s_per_pa: c,
            } => {
                let n = f.len();
                if f_hz <= f[0] {
                    return c[0];
                }
                if f_hz >= f[n - 1] {
                    return c[n - 1];
                }
                let i = f.partition_point(|&x| x <= f_hz) - 1;
                let w = (f_hz / f[i]).ln() / (f[i + 1] / f[i]).ln();
                (c[i].ln() * (1.0 - w) + c[i + 1].ln() * w).exp()
            }
        }
    }

    /// One line for summaries.
    pub fn describe(&self) -> String {
        match self {
            Coupling::Constant(c) => format!("{c:e} (m/s)/Pa at every frequency"),
            Coupling::Table { frequency_hz, .. } => format!(
                "a table of {} values from {} to {} Hz (log-log, held at its ends)",
                frequency_hz.len(),
                frequency_hz[0],
                frequency_hz[frequency_hz.len() - 1]
            ),
        }
    }
}

/// Where the fundamental came from.
#[derive(Debug, Clone, Copy, PartialEq, serde::Serialize)]
pub enum Fundamental {
    /// Given directly, Hz.
    Frequency(f64),
    /// The firing frequency of an engine at `rpm`.
    Firing {
        /// Running speed, rpm.
        rpm: f64,
        /// Number of cylinders.
        cylinders: u32,
        /// 2 or 4.
        strokes: u32,
    },
}

/// f_0 = (rpm/60) · n_cyl · 2/n_str, Hz: the firing frequency (a
/// four-stroke cylinder fires every second revolution; Heywood 1988).
pub fn firing_hz(rpm: f64, cylinders: u32, strokes: u32) -> f64 {
    rpm / 60.0 * cylinders as f64 * 2.0 / strokes as f64
}

/// One engine line as it reaches the sensor.
#[derive(Debug, Clone, Copy, PartialEq, serde::Serialize)]
pub struct EngineLine {
    /// Harmonic number m (1 = the fundamental).
    pub harmonic: usize,
    /// f_m, Hz.
    pub frequency_hz: f64,
    /// L_m at the reference distance, dB re 20 µPa.
    pub level_db: f64,
    /// Pressure amplitude at the sensor (spreading, absorption, reflection), Pa.
    pub pressure_pa: f64,
    /// Atmospheric absorption α(f_m), dB/km.
    pub absorption_db_per_km: f64,
    /// C(f_m), (m/s)/Pa.
    pub coupling_m_s_per_pa: f64,
    /// Ground velocity amplitude v_m, m/s.
    pub velocity_m_s: f64,
}

/// An engine as an acoustic source (the `[engine]` table of a vehicle
/// file), built only by [`Engine::new`]: an invalid engine cannot exist.
#[derive(Debug, Clone, PartialEq)]
pub struct Engine {
    fundamental: Fundamental,
    idle_rpm: Option<f64>,
    levels_db: Vec<f64>,
    reference_distance_m: f64,
    height_m: f64,
    image_source: bool,
    atmosphere: Atmosphere,
    coupling: Coupling,
}

impl Engine {
    /// Checked constructor: f_0 within 0.1 Hz – 10 kHz (rpm 1 – 1e5, 1 – 64
    /// cylinders, 2 or 4 strokes), 1 to [`MAX_HARMONICS`] levels within
    /// −50 – 200 dB, reference distance 0.01 – 1e4 m, height 0 – 100 m, idle
    /// rpm (descriptive) > 0 and at most the running rpm.
    #[allow(clippy::too_many_arguments)]
    pub fn new(
        fundamental: Fundamental,
        idle_rpm: Option<f64>,
        levels_db: Vec<f64>,
        reference_distance_m: f64,
        height_m: f64,
        image_source: bool,
        atmosphere: Atmosphere,
        coupling: Coupling,
    ) -> Result<Self> {
        let at = |e: Error| e.with_origin(ENGINE);
        let f0 = match fundamental {
            Fundamental::Frequency(f) => {
                require("frequency_hz", f, Bound::Within(0.1, 1e4)).map_err(at)?
            }
            Fundamental::Firing {
                rpm,
                cylinders,
                strokes,
            } => {
                require("rpm", rpm, Bound::Within(1.0, 1e5)).map_err(at)?;
                if !(1..=64).contains(&cylinders) {
                    return Err(Error::invalid(
                        ENGINE,
                        "cylinders",
                        cylinders,
                        "must be 1 to 64",
                    ));
                }
                if strokes != 2 && strokes != 4 {
                    return Err(Error::invalid(ENGINE, "strokes", strokes, "must be 2 or 4"));
                }
                firing_hz(rpm, cylinders, strokes)
            }
        };
        require("frequency_hz", f0, Bound::Within(0.1, 1e4)).map_err(at)?;
        if let Some(idle) = idle_rpm {
            let top = match fundamental {
                Fundamental::Firing { rpm, .. } => rpm,
                Fundamental::Frequency(_) => 1e5,
            };
            require("idle_rpm", idle, Bound::Within(1.0, top)).map_err(at)?;
        }
        if levels_db.is_empty() || levels_db.len() > MAX_HARMONICS {
            return Err(Error::invalid(
                ENGINE,
                "levels_db",
                format!("[{} values]", levels_db.len()),
                format!("must list 1 to {MAX_HARMONICS} levels, one per harmonic"),
            ));
        }
        for (i, &l) in levels_db.iter().enumerate() {
            require(&format!("levels_db[{i}]"), l, Bound::Within(-50.0, 200.0)).map_err(at)?;
        }
        Ok(Engine {
            fundamental,
            idle_rpm,
            levels_db,
            reference_distance_m: require(
                "reference_distance_m",
                reference_distance_m,
                Bound::Within(0.01, 1e4),
            )
            .map_err(at)?,
            height_m: require("height_m", height_m, Bound::Within(0.0, 100.0)).map_err(at)?,
            image_source,
            atmosphere,
            coupling,
        })
    }

    /// f_0, Hz.
    pub fn fundamental_hz(&self) -> f64 {
        match self.fundamental {
            Fundamental::Frequency(f) => f,
            Fundamental::Firing {
                rpm,
                cylinders,
                strokes,
            } => firing_hz(rpm, cylinders, strokes),
        }
    }

    /// Where f_0 came from.
    pub fn fundamental(&self) -> Fundamental {
        self.fundamental
    }

    /// The firing frequency at idle, Hz (with rpm, cylinders and idle_rpm).
    pub fn idle_hz(&self) -> Option<f64> {
        match (self.fundamental, self.idle_rpm) {
            (
                Fundamental::Firing {
                    cylinders, strokes, ..
                },
                Some(idle),
            ) => Some(firing_hz(idle, cylinders, strokes)),
            _ => None,
        }
    }

    /// Idle speed, rpm (descriptive: the model runs at the running speed).
    pub fn idle_rpm(&self) -> Option<f64> {
        self.idle_rpm
    }

    /// L_m at the reference distance, dB re 20 µPa, m = 1, 2, …
    pub fn levels_db(&self) -> &[f64] {
        &self.levels_db
    }

    /// The reference distance r_ref of the levels, m.
    pub fn reference_distance_m(&self) -> f64 {
        self.reference_distance_m
    }

    /// Source height h above the ground, m.
    pub fn height_m(&self) -> f64 {
        self.height_m
    }

    /// Whether the rigid ground's image source doubles the pressure.
    pub fn image_source(&self) -> bool {
        self.image_source
    }

    /// The air.
    pub fn atmosphere(&self) -> &Atmosphere {
        &self.atmosphere
    }

    /// C(f).
    pub fn coupling(&self) -> &Coupling {
        &self.coupling
    }

    /// The slant distance r = (ρ² + h²)^{1/2} from the source to a sensor on
    /// the ground at horizontal distance ρ, m.
    pub fn slant_distance_m(&self, horizontal_m: f64) -> f64 {
        horizontal_m.hypot(self.height_m)
    }

    /// g: 2 with the image source over a rigid ground, 1 in the free field.
    pub fn reflection_gain(&self) -> f64 {
        if self.image_source {
            2.0
        } else {
            1.0
        }
    }

    /// Pressure amplitude of a tone of level `level_db` at the reference
    /// distance, after spherical spreading, absorption at `f_hz` and the
    /// ground reflection, at slant distance `r_m`, Pa.
    pub fn pressure_at(&self, level_db: f64, f_hz: f64, r_m: f64) -> f64 {
        let r_ref = self.reference_distance_m;
        let p_ref = 2f64.sqrt() * P_REF_PA * 10f64.powf(level_db / 20.0);
        let alpha = self.atmosphere.absorption_db_per_m(f_hz);
        p_ref * (r_ref / r_m) * 10f64.powf(-alpha * (r_m - r_ref) / 20.0) * self.reflection_gain()
    }

    /// Every line at a sensor on the ground at horizontal distance
    /// `horizontal_m` from the engine.
    pub fn lines(&self, horizontal_m: f64) -> Vec<EngineLine> {
        let r = self.slant_distance_m(horizontal_m);
        let f0 = self.fundamental_hz();
        self.levels_db
            .iter()
            .enumerate()
            .map(|(i, &level_db)| {
                let f = (i + 1) as f64 * f0;
                let p = self.pressure_at(level_db, f, r);
                let c = self.coupling.at(f);
                EngineLine {
                    harmonic: i + 1,
                    frequency_hz: f,
                    level_db,
                    pressure_pa: p,
                    absorption_db_per_km: 1e3 * self.atmosphere.absorption_db_per_m(f),
                    coupling_m_s_per_pa: c,
                    velocity_m_s: c * p,
                }
            })
            .collect()
    }

    /// The lines' window-T Fourier transform V(f) at bins k Δf, k < `n`,
    /// (m/s)/Hz, in Eq 2's convention (window [−T/2, T/2], each tone
    /// v_m cos(2π f_m t)): Σ_m (v_m/2) T [sinc(π(f − f_m)T) + sinc(π(f + f_m)T)],
    /// v_m T/2 at a line's own frequency, as a track line of amplitude v_m
    /// (PHYSICS.md). Real, the tones having phase 0 at t = 0.
    pub fn fourier_spectrum(
        &self,
        horizontal_m: f64,
        window_s: f64,
        df_hz: f64,
        n: usize,
    ) -> Vec<Complex64> {
        let lines = self.lines(horizontal_m);
        let sinc = |x: f64| if x.abs() < 1e-12 { 1.0 } else { x.sin() / x };
        (0..n)
            .map(|k| {
                let f = k as f64 * df_hz;
                let v: f64 = lines
                    .iter()
                    .map(|l| {
                        0.5 * l.velocity_m_s
                            * window_s
                            * (sinc(PI * (f - l.frequency_hz) * window_s)
                                + sinc(PI * (f + l.frequency_hz) * window_s))
                    })
                    .sum();
                Complex64::new(v, 0.0)
            })
            .collect()
    }

    /// n samples at `fs` from t = `start_s` of the stationary tones at
    /// horizontal distance `horizontal_m`, Σ_m Re(v_m R(ω_m) e^{iω_m t}),
    /// through `response` R (a sensor's transfer; None: the velocity);
    /// only the tones below f_s/2 (nothing folds back).
    pub fn stationary_samples(
        &self,
        horizontal_m: f64,
        start_s: f64,
        fs: f64,
        n: usize,
        response: Option<&dyn Fn(f64) -> Complex64>,
    ) -> Vec<f64> {
        let tones: Vec<(f64, Complex64)> = self
            .lines(horizontal_m)
            .iter()
            .filter(|l| l.frequency_hz < 0.5 * fs)
            .map(|l| {
                let w = TAU * l.frequency_hz;
                let r = response.map_or(Complex64::new(1.0, 0.0), |g| g(w));
                (w, l.velocity_m_s * r)
            })
            .collect();
        (0..n)
            .map(|j| {
                let t = start_s + j as f64 / fs;
                tones
                    .iter()
                    .map(|(w, a)| (a * Complex64::from_polar(1.0, (w * t).rem_euclid(TAU))).re)
                    .sum()
            })
            .collect()
    }

    /// One line for summaries.
    pub fn describe(&self) -> String {
        let f0 = self.fundamental_hz();
        let source = match self.fundamental {
            Fundamental::Frequency(_) => format!("f_0 = {f0} Hz"),
            Fundamental::Firing {
                rpm,
                cylinders,
                strokes,
            } => format!(
                "f_0 = {f0:.4} Hz (firing: {rpm} rpm, {cylinders} cylinders, {strokes}-stroke)"
            ),
        };
        format!(
            "{source}, {} harmonics, levels at {} m, source {} m up, {}",
            self.levels_db.len(),
            self.reference_distance_m,
            self.height_m,
            if self.image_source {
                "rigid-ground image source (x2)"
            } else {
                "free field"
            }
        )
    }
}

#[cfg(test)]
mod tests {
    use super::*;

    /// ISO 9613-2:1996 Table 2 (the absorption coefficient computed from
    /// ISO 9613-1 at the exact octave midband frequencies 1000·10^(k/10),
    /// rounded to 0.1 dB/km below 100 dB/km): the rows for 10 °C 70 % and
    /// 20 °C 70 % at 101.325 kPa, 63 Hz to 8 kHz.
    #[test]
    fn absorption_matches_iso_9613_2_table_2() {
        let rows: [(f64, f64, [f64; 8]); 2] = [
            (10.0, 70.0, [0.1, 0.4, 1.0, 1.9, 3.7, 9.7, 32.8, 117.0]),
            (20.0, 70.0, [0.1, 0.3, 1.1, 2.8, 5.0, 9.0, 22.9, 76.6]),
        ];
        for (t, h, table) in rows {
            let air = Atmosphere::new(t, h, P_R_KPA).unwrap();
            for (i, want) in table.iter().enumerate() {
                let f = 1000.0 * 10f64.powf((3 * i as i32 - 12) as f64 / 10.0);
                let got = 1e3 * air.absorption_db_per_m(f);
                // Half the last digit: 0.05 dB/km (0.5 for 117).
                let tol = if *want >= 100.0 { 0.5 } else { 0.05 };
                assert!(
                    (got - want).abs() <= tol + 1e-9,
                    "{t} °C {h} %: {f:.1} Hz: {got} vs {want} dB/km"
                );
            }
        }
    }

    /// Four-stroke: rpm/60 · n/2 (a 10-cylinder at 2200 rpm fires at
    /// 183.3 Hz); a two-stroke fires twice as often.
    #[test]
    fn firing_frequency() {
        assert!((firing_hz(2200.0, 10, 4) - 2200.0 / 60.0 * 5.0).abs() < 1e-12);
        assert_eq!(firing_hz(1200.0, 6, 2), 2.0 * firing_hz(1200.0, 6, 4));
        assert_eq!(firing_hz(600.0, 4, 4), 20.0);
    }

    fn engine(levels: Vec<f64>, coupling: Coupling) -> Engine {
        Engine::new(
            Fundamental::Frequency(19.65),
            None,
            levels,
            10.0,
            1.5,
            true,
            Atmosphere::default(),
            coupling,
        )
        .unwrap()
    }

    /// Spreading is 1/r: the pressure at 4 r_ref is a quarter of that at
    /// r_ref times the absorption over the 30 m between (α = 0.0088 dB/km at
    /// 19.65 Hz: 2.6e-4 dB, 3e-5 of the amplitude); the level at r_ref
    /// comes back (93.98 dB = 1 Pa rms, ×√2 amplitude, ×2 image source).
    #[test]
    fn spreading_and_level() {
        let e = engine(vec![93.9794], Coupling::Constant(1e-6));
        let p1 = e.pressure_at(93.9794, 19.65, 10.0);
        assert!((p1 / (2.0 * 2f64.sqrt()) - 1.0).abs() < 1e-5, "{p1}");
        let p4 = e.pressure_at(93.9794, 19.65, 40.0);
        let alpha = Atmosphere::default().absorption_db_per_m(19.65);
        assert!((alpha * 1e3 - 0.0088).abs() < 5e-5, "{alpha}");
        let want = 0.25 * 10f64.powf(-alpha * 30.0 / 20.0);
        assert!(
            (p4 / p1 / want - 1.0).abs() < 1e-12,
            "{} vs {want}",
            p4 / p1
        );
        assert!((p4 / p1 / 0.25 - 1.0).abs() < 4e-5);
        // At 8 kHz over 1 km, absorption takes 76.6 dB more (ISO 9613-2).
        let far = e.pressure_at(94.0, 7943.28, 1010.0) / e.pressure_at(94.0, 7943.28, 10.0);
        let extra_db = -20.0 * (far * 101.0).log10();
        assert!((extra_db - 76.6).abs() < 0.5, "{extra_db}");
    }

    /// The table interpolates log-log (the geometric mean halfway in log f)
    /// and holds its end values; bad tables name their key.
    #[test]
    fn coupling_table() {
        let c = Coupling::table(vec![10.0, 1000.0], vec![1e-6, 1e-4]).unwrap();
        assert!((c.at(100.0) / 1e-5 - 1.0).abs() < 1e-12);
        assert_eq!(c.at(1.0), 1e-6);
        assert_eq!(c.at(1e4), 1e-4);
        let e = Coupling::table(vec![10.0, 5.0], vec![1e-6, 1e-6])
            .unwrap_err()
            .to_string();
        assert!(
            e.contains("coupling_hz[1]") && e.contains("must exceed"),
            "{e}"
        );
        let e = Coupling::table(vec![10.0], vec![1e-6, 1e-6])
            .unwrap_err()
            .to_string();
        assert!(e.contains("coupling_hz"), "{e}");
        let e = Coupling::constant(f64::NAN).unwrap_err().to_string();
        assert!(e.contains("coupling_m_s_per_pa = NaN"), "{e}");
    }

    /// The Fourier transform of the tones equals the direct quadrature of
    /// ∫ v(t) e^{−iωt} dt over the window (midpoint rule, 20000 points),
    /// and a line's peak is v_m T/2.
    #[test]
    fn fourier_spectrum_is_the_window_transform() {
        let e = engine(vec![100.0, 90.0, 80.0], Coupling::Constant(3e-6));
        let (t, df, n) = (0.5, 0.1, 2001);
        let spec = e.fourier_spectrum(11.8, t, df, n);
        let m = 20000;
        let samples =
            e.stationary_samples(11.8, -0.5 * t + 0.5 * t / m as f64, m as f64 / t, m, None);
        let lines = e.lines(11.8);
        let max = lines[0].velocity_m_s * t / 2.0;
        for k in (0..n).step_by(37) {
            let w = TAU * k as f64 * df;
            let direct: Complex64 = samples
                .iter()
                .enumerate()
                .map(|(j, x)| {
                    let tj = -0.5 * t + (j as f64 + 0.5) * t / m as f64;
                    x * Complex64::from_polar(t / m as f64, -w * tj)
                })
                .sum();
            assert!(
                (direct - spec[k]).norm() < 1e-6 * max,
                "bin {k}: {direct} vs {}",
                spec[k]
            );
        }
        // One tone alone: at 19.6 Hz, 0.05 Hz off f_0, sinc(π 0.05 T) = 0.99897
        // of v T/2 (and the image at −f_0 adds sinc(π 39.25 T) = −0.016).
        let one = engine(vec![100.0], Coupling::Constant(3e-6));
        let v = one.lines(11.8)[0].velocity_m_s;
        let peak = one.fourier_spectrum(11.8, t, df, 200)[196].re;
        let sinc = |x: f64| x.sin() / x;
        let want = 0.5 * v * t * (sinc(PI * 0.05 * t) + sinc(PI * 39.25 * t));
        assert!((peak / want - 1.0).abs() < 1e-9, "{peak} vs {want}");
        assert!((peak / (v * t / 2.0) - 0.983).abs() < 0.001);
    }

    #[test]
    fn bad_engines_name_their_key() {
        let bad = |f: Fundamental, levels: Vec<f64>, h: f64| {
            Engine::new(
                f,
                None,
                levels,
                10.0,
                h,
                true,
                Atmosphere::default(),
                Coupling::Constant(1e-6),
            )
            .unwrap_err()
            .to_string()
        };
        let f = Fundamental::Frequency(19.65);
        assert!(bad(Fundamental::Frequency(-1.0), vec![90.0], 1.0).contains("frequency_hz = -1"));
        assert!(bad(f, vec![], 1.0).contains("levels_db"));
        assert!(bad(f, vec![90.0, f64::NAN], 1.0).contains("levels_db[1] = NaN"));
        assert!(bad(f, vec![90.0], -1.0).contains("height_m = -1"));
        let firing = Fundamental::Firing {
            rpm: 2000.0,
            cylinders: 10,
            strokes: 3,
        };
        assert!(bad(firing, vec![90.0], 1.0).contains("strokes = 3"));
        let e = Atmosphere::new(20.0, 0.0, 101.325).unwrap_err().to_string();
        assert!(e.contains("relative_humidity_pct = 0"), "{e}");
    }
}
