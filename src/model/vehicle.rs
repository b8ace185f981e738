//! A vehicle as the model sees it (Table 1): its wheel stations, axles,
//! track or tread profile and speed.

use super::axles::Axles;
use super::check::{require, Bound};
use super::quarter_car::QuarterCar;
use super::track_input::Profile;
use crate::Result;

/// Tracked (links under road wheels) or wheeled (tyre tread).
#[derive(Debug, Clone, Copy, PartialEq, Eq, serde::Serialize)]
#[serde(rename_all = "lowercase")]
pub enum VehicleKind {
    /// Road wheels on a track of links.
    Tracked,
    /// Tyres with tread blocks.
    Wheeled,
}

impl VehicleKind {
    /// The spellings accepted in TOML files.
    pub const NAMES: &'static [&'static str] = &["tracked", "wheeled"];

    /// Parse a TOML spelling.
    pub fn parse(s: &str) -> Option<Self> {
        match s {
            "tracked" => Some(VehicleKind::Tracked),
            "wheeled" => Some(VehicleKind::Wheeled),
            _ => None,
        }
    }
}

/// One vehicle (Table 1), built only by [`Vehicle::new`] from parts that
/// were checked by their own constructors: an invalid vehicle cannot exist.
#[derive(Debug, Clone, PartialEq)]
pub struct Vehicle {
    /// Display name.
    name: String,
    /// Tracked or wheeled.
    kind: VehicleKind,
    /// Total mass M_v, kg (descriptive: the 'body still' model does not use it).
    mass_kg: f64,
    /// Forward speed V, m/s.
    speed_m_s: f64,
    /// Axle positions.
    axles: Axles,
    /// One wheel station (the same at every axle).
    wheel: QuarterCar,
    /// Track links or tyre tread.
    profile: Profile,
    /// Tyre contact length L, m, for the enveloping of terrain roughness
    /// (None: a point contact, the paper's assumption 1).
    contact_length_m: Option<f64>,
    /// The engine as an acoustic source (None: none, the paper's model).
    engine: Option<super::engine::Engine>,
}

impl Vehicle {
    /// Display name.
    pub fn name(&self) -> &str {
        &self.name
    }

    /// Tracked or wheeled.
    pub fn kind(&self) -> VehicleKind {
        self.kind
    }

    /// Total mass M_v, kg (descriptive: the 'body still' model does not use it).
    pub fn mass_kg(&self) -> f64 {
        self.mass_kg
    }

    /// Forward speed V, m/s.
    pub fn speed_m_s(&self) -> f64 {
        self.speed_m_s
    }

    /// Axle positions.
    pub fn axles(&self) -> &Axles {
        &self.axles
    }

    /// One wheel station (the same at every axle).
    pub fn wheel(&self) -> QuarterCar {
        self.wheel
    }

    /// Track links or tyre tread.
    pub fn profile(&self) -> Profile {
        self.profile
    }

    /// Checked constructor: mass and speed > 0 (the parts are checked by their own).
    pub fn new(
        name: String,
        kind: VehicleKind,
        mass_kg: f64,
        speed_m_s: f64,
        axles: Axles,
        wheel: QuarterCar,
        profile: Profile,
    ) -> Result<Self> {
        Ok(Vehicle {
            name,
            kind,
            // A physical band, as for the wheel: 1 g to a million tonnes.
            mass_kg: require("mass_kg", mass_kg, Bound::Within(1e-3, 1e9))?,
            speed_m_s: require("speed_m_s", speed_m_s, Bound::Positive)?,
            axles,
            wheel,
            profile,
            contact_length_m: None,
            engine: None,
        })
    }

    /// Tyre contact length L, m, that filters terrain roughness
    /// ([`super::roughness::tyre_filter_power`]; None: a point contact).
    /// The track and tread input of the paper is not filtered.
    pub fn contact_length_m(&self) -> Option<f64> {
        self.contact_length_m
    }

    /// The same vehicle with a tyre contact length (checked:
    /// [`super::roughness::CONTACT_LENGTH_M`]).
    pub fn with_contact_length(mut self, contact_length_m: Option<f64>) -> Result<Self> {
        self.contact_length_m = contact_length_m
            .map(|l| super::roughness::check_contact_length("wheel.contact_length_m", l))
            .transpose()?;
        Ok(self)
    }

    /// The engine whose sound couples into the ground
    /// ([`super::engine`]; None: the paper's model, no engine).
    pub fn engine(&self) -> Option<&super::engine::Engine> {
        self.engine.as_ref()
    }

    /// The same vehicle with an engine (or none).
    pub fn with_engine(mut self, engine: Option<super::engine::Engine>) -> Self {
        self.engine = engine;
        self
    }

    /// The same vehicle at another speed (checked).
    pub fn with_speed(mut self, speed_m_s: f64) -> Result<Self> {
        self.speed_m_s = require("speed_m_s", speed_m_s, Bound::Positive)?;
        Ok(self)
    }

    /// The same vehicle on other axles (each part is checked by its own
    /// constructor, so the vehicle stays valid).
    pub fn with_axles(mut self, axles: Axles) -> Self {
        self.axles = axles;
        self
    }

    /// The same vehicle with another wheel station.
    pub fn with_wheel(mut self, wheel: QuarterCar) -> Self {
        self.wheel = wheel;
        self
    }

    /// The same vehicle with another track or tread profile.
    pub fn with_profile(mut self, profile: Profile) -> Self {
        self.profile = profile;
        self
    }

    /// Track / tread frequency f_tr = V/a, Hz.
    pub fn track_hz(&self) -> f64 {
        self.speed_m_s / self.profile.pitch_m()
    }

    /// Wheelbase frequency f_wb = V/E_12, Hz (None for one axle).
    pub fn wheelbase_hz(&self) -> Option<f64> {
        self.axles.first_spacing_m().map(|e| self.speed_m_s / e)
    }
}
