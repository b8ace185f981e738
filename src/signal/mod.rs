//! What a geophone records: time signals from the model, and the
//! measurement-style spectra (Welch PSD) of such signals.
//!
//! * [`stationary()`]: the paper's geometry, vehicle at a fixed distance. The
//!   input runs over a window T (by default the whole record), and
//!   v(t) is the inverse transform of Eq 11 × Eq 10 × Eq 7 × Eq 2 on the
//!   record's DFT grid: the record is one period of a periodic signal, so
//!   its DFT at bins k/D *is* the model's spectrum (the round trip is exact).
//! * [`pass_by()`]: the vehicle drives along a straight line past the sensor;
//!   each axle radiates from its own position, the Green's function (Eq 11,
//!   or the half space's full wave field split into its arrivals) is
//!   evaluated at the instantaneous distance of each emission, and each
//!   arrival reaches the sensor ρ/c later at its own speed c (so the
//!   Doppler shifts appear by themselves); on layered ground each normal
//!   mode with its own phase and group velocity ([`modal_pass_by`]).
//! * [`Geophone`]: the standard moving-coil response; [`add_noise`]: a
//!   reproducible white noise floor.
//! * [`welch`]: one-sided Welch power spectral density.
//!
//! Time convention as everywhere in seisig: X(ω) = ∫ x e^{−iωt} dt,
//! x(t) = (1/2π) ∫ X e^{iωt} dω.
//!
//! One module per part: [`record`] (the [`Record`] type and its DFTs),
//! [`mod@stationary`] (fixed distance, the steady state), [`mod@pass_by`] (a
//! drive past the sensor), [`modal_pass_by`] (the same on layered ground),
//! [`sensor`] (geophone, decimator, noise) and
//! [`analysis`] (Welch PSD, spectrogram, dominant frequency).

/// The origin named by the signals' errors (their keys `duration_s`,
/// `sample_rate_hz`, `offset_m`, `from_m`, `to_m`, `input_window_s`,
/// `segment_s`, `overlap`, `noise_m_s`, `speed_m_s`; a command line maps
/// them to its flags).
pub const SIGNAL: &str = "signal";

pub mod analysis;
pub mod modal_pass_by;
pub mod pass_by;
pub mod record;
pub mod sensor;
pub mod stationary;

pub use analysis::{dominant_frequency, spectrogram, welch, welch_psd, Psd, Taper};
pub use pass_by::{pass_by, pass_by_over, PassBy, FADE_S, OVERSAMPLE};
pub use record::{real_dft, real_idft, transform, Record, Unit, MAX_SAMPLES};
pub use sensor::{add_noise, Decimator, Digitiser, Geophone};
pub use stationary::{stationary, SteadyState, MAX_STEADY_TERMS};
