//! The paper's model, one module per stage, chained by [`pipeline`].

pub mod adaptive;
pub mod axles;
pub mod check;
pub mod ground;
pub mod hankel;
pub mod lamb;
pub mod layered;
pub mod phasor;
pub mod pipeline;
pub mod quarter_car;
pub mod rayleigh;
pub mod track_input;
pub mod vehicle;

pub use axles::Axles;
pub use ground::{Ground, RayleighSpeed, WaveSpeeds};
pub use pipeline::{Grid, Scenario, Spectrum};
pub use quarter_car::QuarterCar;
pub use rayleigh::RayleighGreen;
pub use track_input::{Profile, ProfileShape, TrackInput};
pub use vehicle::{Vehicle, VehicleKind};
