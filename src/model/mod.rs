//! The paper's model, one module per stage, chained by [`pipeline`].

pub mod adaptive;
pub mod axles;
pub mod body;
pub mod check;
pub mod decimal;
pub mod engine;
pub mod explain;
pub mod fft;
pub mod ground;
pub mod hankel;
pub mod lamb;
pub mod layered;
pub mod link_profile;
pub mod note;
pub mod phasor;
pub mod pipeline;
pub mod quadrature;
pub mod quarter_car;
pub mod rayleigh;
pub mod rayleigh_function;
pub mod roughness;
pub mod site;
pub mod track_input;
pub mod vehicle;

pub use axles::Axles;
pub use body::Body;
pub use engine::{Atmosphere, Coupling, Engine, Fundamental};
pub use ground::{Damping, Ground, RayleighSpeed, WaveSpeeds};
pub use link_profile::{FourierSeries, LinkTable};
pub use note::Note;
pub use pipeline::{Geometry, GreenFunction, Grid, Scenario, Spectrum, Transform};
pub use quarter_car::QuarterCar;
pub use rayleigh::RayleighGreen;
pub use roughness::{IsoClass, Roughness, RoughnessSource, SpatialPsd};
pub use site::Site;
pub use track_input::{Profile, ProfileShape, TrackInput};
pub use vehicle::{Vehicle, VehicleKind};

use num_complex::Complex64;

/// The principal square root (cut along the negative real axis), without
/// the hypot and atan2 of the polar form: the layer kernel takes several
/// per wavenumber.
pub(crate) fn principal_sqrt(z: Complex64) -> Complex64 {
    let (x, y) = (z.re, z.im);
    if x == 0.0 && y == 0.0 {
        return Complex64::new(0.0, y);
    }
    let m = (x * x + y * y).sqrt();
    if x >= 0.0 {
        let t = ((m + x) * 0.5).sqrt();
        Complex64::new(t, y / (2.0 * t))
    } else {
        let t = ((m - x) * 0.5).sqrt();
        Complex64::new(y.abs() / (2.0 * t), t.copysign(y))
    }
}
