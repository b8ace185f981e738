//! The `[profile]` and `[body]` tables of a vehicle file: the shape of the
//! track links or tread (the paper's half-sine, a table, a Fourier series)
//! and the body over the wheel stations (held still, or a 2-DOF quarter
//! car). Every error names the file and the key.

use serde::Deserialize;

use crate::model::link_profile::{FourierSeries, LinkTable};
use crate::model::{Body, Profile, ProfileShape, Vehicle};
use crate::{Error, Result};

/// `[profile]` table: `shape` and `pitch_m`, then the keys of that shape
/// (half-sine: `height_m`; table: `phase` or `position_m`, and
/// `heights_m`; fourier: `mean_m`, `cos_m`, `sin_m`).
#[derive(Debug, Deserialize)]
#[serde(deny_unknown_fields)]
pub struct ProfileFile {
    /// "half-sine" (the paper's), "table" or "fourier".
    pub shape: String,
    /// a, m.
    pub pitch_m: f64,
    /// z_max, m (half-sine).
    #[serde(default)]
    pub height_m: Option<f64>,
    /// Node positions within one period, as fractions of the pitch, 0 to 1 (table).
    #[serde(default)]
    pub phase: Option<Vec<f64>>,
    /// Node positions within one period, m, 0 to pitch_m (table).
    #[serde(default)]
    pub position_m: Option<Vec<f64>>,
    /// Node heights, m (table).
    #[serde(default)]
    pub heights_m: Option<Vec<f64>>,
    /// Mean height a_0, m (fourier; default 0).
    #[serde(default)]
    pub mean_m: Option<f64>,
    /// Cosine amplitudes a_1, a_2, …, m (fourier).
    #[serde(default)]
    pub cos_m: Option<Vec<f64>>,
    /// Sine amplitudes b_1, b_2, …, m (fourier).
    #[serde(default)]
    pub sin_m: Option<Vec<f64>>,
}

/// `[body]` table.
#[derive(Debug, Deserialize)]
#[serde(deny_unknown_fields)]
pub struct BodyFile {
    /// "still" (the paper's) or "two-dof".
    pub model: String,
    /// Sprung mass per wheel station, kg (two-dof; default mass_kg/(2 ×
    /// axles) − wheel.mass_kg).
    #[serde(default)]
    pub mass_kg: Option<f64>,
}

/// A one-line error of the `[profile]` or `[body]` table.
fn toml(origin: &str, message: String) -> Error {
    Error::Toml {
        origin: origin.to_string(),
        message,
    }
}

/// The keys of `p` that `shape` does not use, if any are given.
fn refuse_foreign(origin: &str, p: &ProfileFile, allowed: &[&str]) -> Result<()> {
    let given = [
        ("height_m", p.height_m.is_some()),
        ("phase", p.phase.is_some()),
        ("position_m", p.position_m.is_some()),
        ("heights_m", p.heights_m.is_some()),
        ("mean_m", p.mean_m.is_some()),
        ("cos_m", p.cos_m.is_some()),
        ("sin_m", p.sin_m.is_some()),
    ];
    match given.iter().find(|(k, g)| *g && !allowed.contains(k)) {
        Some((k, _)) => Err(toml(
            origin,
            format!(
                "[profile] {k} is not a key of shape = {:?} (its keys: {})",
                p.shape,
                allowed.join(", ")
            ),
        )),
        None => Ok(()),
    }
}

/// A `[profile]` table as a checked [`Profile`].
pub(super) fn profile_from_file(origin: &str, p: &ProfileFile) -> Result<Profile> {
    let key = |e: Error| super::prefixed(e, origin, "profile.");
    let pitch = crate::model::check::require(
        "profile.pitch_m",
        p.pitch_m,
        crate::model::check::Bound::Positive,
    )
    .map_err(|e| e.with_origin(origin))?;
    match p.shape.as_str() {
        "half-sine" => {
            refuse_foreign(origin, p, &["height_m"])?;
            let height = p.height_m.ok_or_else(|| {
                toml(
                    origin,
                    "missing key `height_m` in [profile] (the half-sine's pulse height z_max, m)"
                        .into(),
                )
            })?;
            Profile::new(ProfileShape::HalfSine, pitch, height).map_err(|e| e.with_origin(origin))
        }
        "table" => {
            refuse_foreign(origin, p, &["phase", "position_m", "heights_m"])?;
            let heights = p.heights_m.as_deref().ok_or_else(|| {
                toml(
                    origin,
                    "missing key `heights_m` in [profile] (shape = \"table\")".into(),
                )
            })?;
            let table = match (&p.phase, &p.position_m) {
                (Some(u), None) => LinkTable::new(u, heights, "phase", "heights_m"),
                (None, Some(x)) => {
                    // Positions as fractions of the pitch; the key named is the user's.
                    let u: Vec<f64> = x.iter().map(|x| x / pitch).collect();
                    LinkTable::new(&u, heights, "position_m", "heights_m").map_err(|e| match e {
                        Error::Invalid {
                            origin,
                            key,
                            allowed,
                            ..
                        } if key.starts_with("position_m[") => {
                            let j: usize = key["position_m[".len()..key.len() - 1].parse().unwrap_or(0);
                            Error::Invalid {
                                origin,
                                key,
                                value: crate::model::check::fmt_value(x[j]),
                                // The previous node as the user wrote it, in m.
                                allowed: if allowed.starts_with("must be greater than") && j > 0 {
                                    format!(
                                        "must be greater than position_m[{}] = {} (strictly increasing)",
                                        j - 1,
                                        crate::model::check::fmt_value(x[j - 1])
                                    )
                                } else {
                                    allowed.replace("0 to 1 of the pitch", "0 to pitch_m")
                                },
                            }
                        }
                        other => other,
                    })
                }
                _ => {
                    return Err(toml(
                        origin,
                        "[profile] shape = \"table\" needs exactly one of phase (0 to 1) and position_m (0 to pitch_m)"
                            .into(),
                    ))
                }
            }
            .map_err(key)?;
            Profile::from_table(table, pitch).map_err(|e| {
                e.with_origin(origin)
                    .renamed("profile.heights_m (peak to peak)")
            })
        }
        "fourier" => {
            refuse_foreign(origin, p, &["mean_m", "cos_m", "sin_m"])?;
            if p.cos_m.is_none() && p.sin_m.is_none() {
                return Err(toml(
                    origin,
                    "[profile] shape = \"fourier\" needs cos_m or sin_m (amplitudes of harmonics 1, 2, … in m)"
                        .into(),
                ));
            }
            let series = FourierSeries::from_cos_sin(
                p.mean_m.unwrap_or(0.0),
                p.cos_m.as_deref().unwrap_or(&[]),
                p.sin_m.as_deref().unwrap_or(&[]),
                ["mean_m", "cos_m", "sin_m"],
            )
            .map_err(key)?;
            Profile::from_fourier(series, pitch).map_err(|e| {
                e.with_origin(origin)
                    .renamed("profile.cos_m, sin_m (peak to peak)")
            })
        }
        other => Err(Error::invalid(
            origin,
            "profile.shape",
            format!("{other:?}"),
            format!("must be one of {}", ProfileShape::NAMES.join(", ")),
        )),
    }
}

/// `vehicle` with the body of its `[body]` table (none: held still).
pub(super) fn with_body_from_file(
    origin: &str,
    vehicle: Vehicle,
    body: Option<&BodyFile>,
) -> Result<Vehicle> {
    let Some(b) = body else {
        return Ok(vehicle);
    };
    match b.model.as_str() {
        "still" => {
            if b.mass_kg.is_some() {
                return Err(toml(
                    origin,
                    "[body] mass_kg goes with model = \"two-dof\" (a still body has no mass to move)".into(),
                ));
            }
            Ok(vehicle)
        }
        "two-dof" => {
            let mass = match b.mass_kg {
                Some(m) => m,
                None => vehicle
                    .default_body_mass_kg()
                    .map_err(|e| e.with_origin(origin))?,
            };
            let body = Body::two_dof(mass).map_err(|e| e.with_origin(origin))?;
            Ok(vehicle.with_body(body))
        }
        other => Err(Error::invalid(
            origin,
            "body.model",
            format!("{other:?}"),
            format!("must be one of {}", Body::NAMES.join(", ")),
        )),
    }
}
