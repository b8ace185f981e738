//! Vehicle and ground descriptions in TOML: the schema, its validation and
//! the built-in library (the files under `vehicles/` and `grounds/`,
//! embedded in the binary so that `--vehicle leopard1` works anywhere).
//!
//! Keys carry their SI unit in their name; unknown keys are refused. The raw
//! serde structs below are the schema; [`load_vehicle`] and [`load_ground`]
//! turn them into checked model objects, so every error names the file.

use std::path::Path;

use serde::Deserialize;

use crate::model::layered::{Layer, LayeredGround};
use crate::model::{Axles, Ground, QuarterCar, Site, Vehicle, VehicleKind};
use crate::{Error, Result};

mod profile;
pub use profile::{BodyFile, ProfileFile};

/// Built-in vehicles: (name, TOML text).
pub const BUILTIN_VEHICLES: &[(&str, &str)] = &[
    ("leopard1", include_str!("../../vehicles/leopard1.toml")),
    ("fuchs", include_str!("../../vehicles/fuchs.toml")),
];

/// Built-in grounds: (name, TOML text).
pub const BUILTIN_GROUNDS: &[(&str, &str)] = &[("sand", include_str!("../../grounds/sand.toml"))];

/// `vehicles/NAME.toml` as written in the repository.
#[derive(Debug, Deserialize)]
#[serde(deny_unknown_fields)]
pub struct VehicleFile {
    /// Display name.
    pub name: String,
    /// "tracked" or "wheeled".
    pub kind: String,
    /// Total mass, kg.
    pub mass_kg: f64,
    /// Forward speed V, m/s.
    pub speed_m_s: f64,
    /// E_12, E_23, …, m.
    pub axle_spacings_m: Vec<f64>,
    /// One wheel station.
    pub wheel: WheelFile,
    /// Track links or tread.
    pub profile: ProfileFile,
    /// The body over the wheel stations (optional; absent, held still).
    #[serde(default)]
    pub body: Option<BodyFile>,
    /// The engine as an acoustic source (optional; absent, the paper's model).
    #[serde(default)]
    pub engine: Option<EngineFile>,
}

/// `[engine]` table of a vehicle file ([`crate::model::engine`]): the
/// fundamental as `frequency_hz`, or as the firing frequency of `rpm`,
/// `cylinders` and `strokes`; the level of each harmonic at a reference
/// distance; the source height; the coupling into the ground (a constant,
/// or a table with `coupling_hz`); optionally the air.
#[derive(Debug, Deserialize)]
#[serde(deny_unknown_fields)]
pub struct EngineFile {
    /// The fundamental f_0, Hz (instead of rpm, cylinders, strokes).
    pub frequency_hz: Option<f64>,
    /// Running speed, rpm.
    pub rpm: Option<f64>,
    /// Idle speed, rpm (descriptive).
    pub idle_rpm: Option<f64>,
    /// Number of cylinders.
    pub cylinders: Option<u32>,
    /// 2 or 4 (default 4).
    pub strokes: Option<u32>,
    /// Sound pressure level of harmonic 1, 2, … at the reference distance, dB re 20 µPa.
    pub levels_db: Vec<f64>,
    /// Distance at which the levels hold, m.
    pub reference_distance_m: f64,
    /// Source height above the ground, m.
    pub height_m: f64,
    /// Acoustic-to-seismic transfer ratio, (m/s)/Pa: one number, or one per `coupling_hz`.
    pub coupling_m_s_per_pa: CouplingValue,
    /// Frequencies of a coupling table, Hz.
    pub coupling_hz: Option<Vec<f64>>,
    /// The rigid ground's image source (default true: pressure doubling).
    pub image_source: Option<bool>,
    /// Air temperature, °C (default 20).
    pub temperature_c: Option<f64>,
    /// Relative humidity, % (default 70).
    pub relative_humidity_pct: Option<f64>,
    /// Ambient pressure, kPa (default 101.325).
    pub pressure_kpa: Option<f64>,
}

/// `coupling_m_s_per_pa`: a number or a list.
#[derive(Debug, Deserialize)]
#[serde(untagged)]
pub enum CouplingValue {
    /// The same at every frequency.
    Constant(f64),
    /// One per `coupling_hz`.
    Table(Vec<f64>),
}

/// `[wheel]` table.
#[derive(Debug, Deserialize)]
#[serde(deny_unknown_fields)]
pub struct WheelFile {
    /// M_w, kg.
    pub mass_kg: f64,
    /// K_s, N/m.
    pub suspension_stiffness_n_m: f64,
    /// K_t, N/m.
    pub tyre_stiffness_n_m: f64,
    /// B_s, N s/m.
    pub suspension_damping_n_s_m: f64,
    /// Tyre contact length L, m (optional): the enveloping of terrain
    /// roughness; absent, a point contact.
    #[serde(default)]
    pub contact_length_m: Option<f64>,
}

/// `grounds/NAME.toml`.
#[derive(Debug, Deserialize)]
#[serde(deny_unknown_fields)]
pub struct GroundFile {
    /// Display name.
    pub name: String,
    /// ρ, kg/m³.
    pub density_kg_m3: f64,
    /// μ, Pa.
    pub shear_modulus_pa: f64,
    /// σ.
    pub poisson_ratio: f64,
    /// γ (required unless `damping = "constant-q"`, which refuses it).
    #[serde(default)]
    pub loss_factor: Option<f64>,
    /// The damping law: "loss-factor" (the default, the paper's) or
    /// "constant-q" (docs/damping.md).
    #[serde(default)]
    pub damping: Option<String>,
    /// Constant Q: the frequency where the speeds are the file's, Hz.
    #[serde(default)]
    pub reference_frequency_hz: Option<f64>,
    /// Constant Q: Q of P waves.
    #[serde(default)]
    pub q_p: Option<f64>,
    /// Constant Q: Q of S waves.
    #[serde(default)]
    pub q_s: Option<f64>,
    /// Layers over the half space, from the surface down (optional).
    #[serde(default)]
    pub layers: Vec<LayerFile>,
    /// Terrain roughness (optional; absent, the paper's flat ground).
    #[serde(default)]
    pub roughness: Option<RoughnessFile>,
}

/// `[roughness]` table of a ground file: exactly one of `class`,
/// `gd_n0_m3`, `psd_csv`, `profile_csv`, and optionally the left/right
/// coherence.
#[derive(Debug, Deserialize)]
#[serde(deny_unknown_fields)]
pub struct RoughnessFile {
    /// ISO 8608 class, "A" to "H".
    pub class: Option<String>,
    /// G_d(n0) of a power law, m³ (with `waviness`).
    pub gd_n0_m3: Option<f64>,
    /// Waviness w of the power law (default 2).
    pub waviness: Option<f64>,
    /// A CSV of spatial frequency and PSD (relative to the ground file).
    pub psd_csv: Option<String>,
    /// A CSV of position and height (relative to the ground file).
    pub profile_csv: Option<String>,
    /// Coherence of the left and right wheel tracks, 0 to 1 (default 1).
    pub coherence: Option<f64>,
}

/// `[[layers]]` table: the half space's keys plus a thickness.
#[derive(Debug, Deserialize)]
#[serde(deny_unknown_fields)]
pub struct LayerFile {
    /// Thickness, m.
    pub thickness_m: f64,
    /// ρ, kg/m³.
    pub density_kg_m3: f64,
    /// μ, Pa.
    pub shear_modulus_pa: f64,
    /// σ.
    pub poisson_ratio: f64,
    /// γ (as the half space's).
    #[serde(default)]
    pub loss_factor: Option<f64>,
    /// Constant Q: Q of P waves (as the half space's).
    #[serde(default)]
    pub q_p: Option<f64>,
    /// Constant Q: Q of S waves (as the half space's).
    #[serde(default)]
    pub q_s: Option<f64>,
}

/// A ground with its display name.
#[derive(Debug, Clone, PartialEq)]
pub struct NamedGround {
    /// Terrain roughness of the site's `[roughness]` table (None: flat).
    pub roughness: Option<crate::model::Roughness>,
    /// Display name.
    pub name: String,
    /// The site: a half space, or layers over one.
    pub site: Site,
}

impl NamedGround {
    /// The layered description (also for a homogeneous half space).
    pub fn layered(&self) -> LayeredGround {
        self.site.layered_ground()
    }

    /// The half space (below any layers).
    pub fn ground(&self) -> &Ground {
        self.site.ground()
    }

    /// The layers over the half space, from the surface down (empty: a
    /// homogeneous half space).
    pub fn layers(&self) -> &[Layer] {
        self.site.layers()
    }
}

/// Where a description came from: its display origin and a short stem for
/// file names (`leopard1`, or the file stem of a user's file).
#[derive(Debug, Clone, PartialEq)]
pub struct Source {
    /// For messages: `vehicles/leopard1.toml (built-in)` or the user's path.
    pub origin: String,
    /// For output file names.
    pub stem: String,
    /// The TOML text.
    pub text: String,
    /// The file read (None for a built-in), which no output may overwrite.
    pub path: Option<std::path::PathBuf>,
}

/// Largest vehicle or ground file, or JSON sidecar, read (the built-ins
/// are under 2 KiB): `--vehicle /dev/zero` must not fill the memory.
pub const MAX_TEXT_BYTES: u64 = 16 << 20;
/// Largest record (`seisig analyse` CSV or WAV) read.
pub const MAX_RECORD_BYTES: u64 = 2 << 30;

/// Read at most `limit` bytes of `path` (a file, a FIFO, a device, an
/// endless stdin), refusing what is longer with the limit in the message.
pub fn read_bounded(path: &Path, limit: u64, what: &str) -> Result<Vec<u8>> {
    use std::io::Read;
    let read_err = |source| Error::Read {
        path: path.to_path_buf(),
        source,
    };
    let file = std::fs::File::open(path).map_err(read_err)?;
    let mut bytes = Vec::new();
    file.take(limit + 1)
        .read_to_end(&mut bytes)
        .map_err(read_err)?;
    if bytes.len() as u64 > limit {
        return Err(Error::Usage(format!(
            "cannot read {}: longer than {} MiB, the limit for {what}",
            path.display(),
            limit >> 20
        )));
    }
    Ok(bytes)
}

/// Find a built-in by name or read a file by path.
pub fn resolve(
    what: &'static str,
    name_or_path: &str,
    builtins: &[(&str, &str)],
) -> Result<Source> {
    let dir = if what == "vehicle" {
        "vehicles"
    } else {
        "grounds"
    };
    if let Some((name, text)) = builtins.iter().find(|(n, _)| *n == name_or_path) {
        return Ok(Source {
            origin: format!("{dir}/{name}.toml (built-in)"),
            stem: name.to_string(),
            text: text.to_string(),
            path: None,
        });
    }
    let path = Path::new(name_or_path);
    let looks_like_path =
        name_or_path.ends_with(".toml") || name_or_path.contains(std::path::MAIN_SEPARATOR);
    // Anything that exists is read (a FIFO or a device too: it is not
    // "no file of that name"), within MAX_TEXT_BYTES.
    if path.exists() || looks_like_path {
        let bytes = read_bounded(path, MAX_TEXT_BYTES, &format!("a {what} file"))?;
        let text = String::from_utf8(bytes).map_err(|e| Error::Toml {
            origin: name_or_path.to_string(),
            message: format!(
                "not UTF-8 text (invalid byte at offset {}): is this a TOML file?",
                e.utf8_error().valid_up_to()
            ),
        })?;
        let stem = path
            .file_stem()
            .map(|s| s.to_string_lossy().into_owned())
            .unwrap_or_else(|| what.to_string());
        return Ok(Source {
            origin: name_or_path.to_string(),
            stem,
            text,
            path: Some(path.to_path_buf()),
        });
    }
    Err(Error::Unknown {
        what,
        name: crate::error::clip(name_or_path),
        known: builtins
            .iter()
            .map(|(n, _)| *n)
            .collect::<Vec<_>>()
            .join(", "),
    })
}

/// Parse TOML text into a schema struct, with errors as `origin:line:col: message`
/// followed by the offending line and a caret.
pub fn parse_toml<T: serde::de::DeserializeOwned>(origin: &str, text: &str) -> Result<T> {
    toml::from_str(text).map_err(|e| {
        let message = crate::error::clip_middle(e.message().trim());
        match e.span() {
            Some(span) => {
                // Spans come from the parser; clamp them and slice only on
                // character boundaries, whatever the text holds.
                let mut start = span.start.min(text.len());
                while !text.is_char_boundary(start) {
                    start -= 1;
                }
                let before = &text[..start];
                let line_no = before.matches('\n').count() + 1;
                let line_start = before.rfind('\n').map_or(0, |i| i + 1);
                let line = text[line_start..].lines().next().unwrap_or("");
                let col = text[line_start..start].chars().count() + 1;
                let width = text[start..]
                    .chars()
                    .take(span.end.saturating_sub(span.start))
                    .take_while(|&c| c != '\n')
                    .count()
                    .max(1);
                let (shown, col, width) = snippet(line, col, width);
                if message.starts_with("missing field") {
                    // The span is the whole table: name where it starts, no caret.
                    let table = if line_no == 1 {
                        "the top level".to_string()
                    } else {
                        format!("the table on line {line_no}")
                    };
                    return Error::Toml {
                        origin: origin.to_string(),
                        message: format!(
                            "{} in {table} (every key of the schema is required; see README)",
                            message.replace("missing field", "missing key")
                        ),
                    };
                }
                Error::Toml {
                    origin: format!("{origin}:{line_no}:{col}"),
                    message: format!(
                        "{message}\n  {line_no:>4} | {shown}\n       | {}{}",
                        " ".repeat(col - 1),
                        "^".repeat(width)
                    ),
                }
            }
            None => Error::Toml {
                origin: origin.to_string(),
                message,
            },
        }
    })
}

/// The part of a line quoted under a TOML error: at most
/// [`crate::error::MAX_QUOTED_CHARS`] characters around column `col`, with
/// an ellipsis at a cut end, control characters shown as `?`; and the
/// caret's column and width within it.
fn snippet(line: &str, col: usize, width: usize) -> (String, usize, usize) {
    let max = crate::error::MAX_QUOTED_CHARS;
    let chars: Vec<char> = line.chars().collect();
    let first = (col - 1)
        .saturating_sub(max / 2)
        .min(chars.len().saturating_sub(max));
    let last = (first + max).min(chars.len());
    let mut shown: String = chars[first..last]
        .iter()
        .map(|&c| if c.is_control() { '?' } else { c })
        .collect();
    let mut col = col - first;
    if first > 0 {
        shown.insert(0, '…');
        col += 1;
    }
    if last < chars.len() {
        shown.push('…');
    }
    let width = width
        .min(shown.chars().count().saturating_sub(col - 1))
        .max(1);
    (shown, col, width)
}

/// Longest `name` of a vehicle or ground: it titles plots and messages.
pub const MAX_NAME_CHARS: usize = 200;

/// Refuse a display name that is too long for a title or holds control
/// characters (which would reach the terminal in every summary).
fn check_name(origin: &str, name: &str) -> Result<()> {
    let n = name.chars().count();
    if n > MAX_NAME_CHARS {
        return Err(Error::invalid(
            origin,
            "name",
            format!("{:?}", name),
            format!("must be at most {MAX_NAME_CHARS} characters (it has {n})"),
        ));
    }
    if let Some(c) = name.chars().find(|c| c.is_control()) {
        return Err(Error::invalid(
            origin,
            "name",
            format!("{:?}", name),
            format!("must not hold control characters (it holds {c:?})"),
        ));
    }
    Ok(())
}

/// Load a vehicle: built-in name or path to a TOML file.
pub fn load_vehicle(name_or_path: &str) -> Result<(Vehicle, Source)> {
    let src = resolve("vehicle", name_or_path, BUILTIN_VEHICLES)?;
    let vehicle = vehicle_from_str(&src.origin, &src.text)?;
    Ok((vehicle, src))
}

/// Load a ground: built-in name or path to a TOML file.
pub fn load_ground(name_or_path: &str) -> Result<(NamedGround, Source)> {
    let src = resolve("ground", name_or_path, BUILTIN_GROUNDS)?;
    let base = src
        .path
        .as_deref()
        .and_then(Path::parent)
        .map(Path::to_path_buf);
    let ground = ground_from_str_in(&src.origin, &src.text, base.as_deref())?;
    Ok((ground, src))
}

/// Parse and check a vehicle description.
pub fn vehicle_from_str(origin: &str, text: &str) -> Result<Vehicle> {
    let f: VehicleFile = parse_toml(origin, text)?;
    check_name(origin, &f.name)?;
    let at = |e: Error| e.with_origin(origin);
    let kind = VehicleKind::parse(&f.kind).ok_or_else(|| {
        Error::invalid(
            origin,
            "kind",
            format!("{:?}", f.kind),
            format!("must be one of {}", VehicleKind::NAMES.join(", ")),
        )
    })?;
    let w = &f.wheel;
    let wheel = QuarterCar::new(
        w.mass_kg,
        w.suspension_stiffness_n_m,
        w.tyre_stiffness_n_m,
        w.suspension_damping_n_s_m,
    )
    .map_err(at)?;
    let profile = profile::profile_from_file(origin, &f.profile)?;
    let axles = Axles::from_spacings(&f.axle_spacings_m).map_err(at)?;
    let vehicle = Vehicle::new(f.name, kind, f.mass_kg, f.speed_m_s, axles, wheel, profile)
        .map_err(at)?
        .with_contact_length(w.contact_length_m)
        .map_err(at)?;
    let vehicle = profile::with_body_from_file(origin, vehicle, f.body.as_ref())?;
    let engine = f
        .engine
        .as_ref()
        .map(|e| engine_from_file(origin, e))
        .transpose()?;
    Ok(vehicle.with_engine(engine))
}

/// An `[engine]` table as a checked [`crate::model::Engine`].
fn engine_from_file(origin: &str, e: &EngineFile) -> Result<crate::model::Engine> {
    use crate::model::engine::{Atmosphere, Coupling, Engine, Fundamental, P_R_KPA};
    let key = |err: Error| prefixed(err, origin, "engine.");
    let table = |message: &str| Error::Toml {
        origin: origin.to_string(),
        message: format!("[engine] {message}"),
    };
    let firing = (e.rpm, e.cylinders);
    let fundamental = match (e.frequency_hz, firing) {
        (Some(f), (None, None)) if e.strokes.is_none() => Fundamental::Frequency(f),
        (None, (Some(rpm), Some(cylinders))) => Fundamental::Firing {
            rpm,
            cylinders,
            strokes: e.strokes.unwrap_or(4),
        },
        _ => return Err(table(
            "needs either frequency_hz, or rpm and cylinders (and optionally strokes), not both",
        )),
    };
    let coupling = match (&e.coupling_m_s_per_pa, &e.coupling_hz) {
        (CouplingValue::Constant(c), None) => Coupling::constant(*c),
        (CouplingValue::Table(c), Some(f)) => Coupling::table(f.clone(), c.clone()),
        (CouplingValue::Constant(_), Some(_)) => {
            return Err(table(
                "coupling_hz needs a list coupling_m_s_per_pa, one value per frequency",
            ))
        }
        (CouplingValue::Table(_), None) => {
            return Err(table(
                "a list coupling_m_s_per_pa needs coupling_hz, its frequencies",
            ))
        }
    }
    .map_err(key)?;
    let atmosphere = Atmosphere::new(
        e.temperature_c.unwrap_or(20.0),
        e.relative_humidity_pct.unwrap_or(70.0),
        e.pressure_kpa.unwrap_or(P_R_KPA),
    )
    .map_err(key)?;
    Engine::new(
        fundamental,
        e.idle_rpm,
        e.levels_db.clone(),
        e.reference_distance_m,
        e.height_m,
        e.image_source.unwrap_or(true),
        atmosphere,
        coupling,
    )
    .map_err(key)
}

/// Parse and check a ground description (a `[roughness]` table's files
/// relative to the current directory).
pub fn ground_from_str(origin: &str, text: &str) -> Result<NamedGround> {
    ground_from_str_in(origin, text, None)
}

/// Parse and check a ground description, a `[roughness]` table's files
/// relative to `base` (the ground file's directory).
pub fn ground_from_str_in(origin: &str, text: &str, base: Option<&Path>) -> Result<NamedGround> {
    let f: GroundFile = parse_toml(origin, text)?;
    check_name(origin, &f.name)?;
    let law = damping_law(origin, &f)?;
    let ground = material(
        origin,
        "",
        [f.density_kg_m3, f.shear_modulus_pa, f.poisson_ratio],
        [f.loss_factor, f.q_p, f.q_s],
        law,
    )?;
    let mut layers = Vec::with_capacity(f.layers.len());
    for (i, l) in f.layers.iter().enumerate() {
        let prefix = format!("layers[{i}].");
        let material = material(
            origin,
            &prefix,
            [l.density_kg_m3, l.shear_modulus_pa, l.poisson_ratio],
            [l.loss_factor, l.q_p, l.q_s],
            law,
        )?;
        layers.push(Layer::new(l.thickness_m, material).map_err(|e| prefixed(e, origin, &prefix))?);
    }
    let roughness = f
        .roughness
        .as_ref()
        .map(|r| roughness_from_file(origin, r, base))
        .transpose()?;
    Ok(NamedGround {
        roughness,
        name: f.name,
        site: Site::layered(layers, ground),
    })
}

/// The `damping` names a ground file accepts.
pub const DAMPING_NAMES: [&str; 2] = ["loss-factor", "constant-q"];

/// The ground file's damping law: None for the loss factor (the default),
/// Some(f_ref) for constant Q (its `reference_frequency_hz`, required).
fn damping_law(origin: &str, f: &GroundFile) -> Result<Option<f64>> {
    let toml = |message: String| Error::Toml {
        origin: origin.to_string(),
        message,
    };
    match f.damping.as_deref() {
        None | Some("loss-factor") => match f.reference_frequency_hz {
            Some(_) => Err(toml(
                "reference_frequency_hz goes with damping = \"constant-q\" (a loss factor is the same at every frequency)".into(),
            )),
            None => Ok(None),
        },
        Some("constant-q") => match f.reference_frequency_hz {
            Some(hz) => Ok(Some(hz)),
            None => Err(toml(
                "damping = \"constant-q\" needs reference_frequency_hz, the frequency at which the file's moduli hold (docs/damping.md)".into(),
            )),
        },
        Some(other) => Err(Error::invalid(
            origin,
            "damping",
            format!("{other:?}"),
            format!("must be one of {}", DAMPING_NAMES.join(", ")),
        )),
    }
}

/// One material (the half space, or a layer under `prefix`) of a ground
/// file: density, μ, σ, and its loss factor or, with `reference_hz`
/// (constant Q), its Q_p and Q_s; the keys of the other law refused.
fn material(
    origin: &str,
    prefix: &str,
    [density, mu, sigma]: [f64; 3],
    [loss, q_p, q_s]: [Option<f64>; 3],
    reference_hz: Option<f64>,
) -> Result<Ground> {
    let at = |e: Error| prefixed(e, origin, prefix);
    let table = if prefix.is_empty() {
        "the top level".to_string()
    } else {
        prefix.trim_end_matches('.').to_string()
    };
    let toml = |message: String| Error::Toml {
        origin: origin.to_string(),
        message,
    };
    match (reference_hz, loss, q_p, q_s) {
        (None, Some(loss), None, None) => Ground::new(density, mu, sigma, loss).map_err(at),
        (None, None, None, None) => Err(toml(format!(
            "missing key `loss_factor` in {table} (every key of the schema is required; see README)"
        ))),
        (None, _, _, _) => Err(toml(format!(
            "{prefix}q_p and {prefix}q_s go with damping = \"constant-q\" at the top level (with a loss factor give only loss_factor)"
        ))),
        (Some(_), Some(_), _, _) => Err(toml(format!(
            "{prefix}loss_factor is not used with damping = \"constant-q\": give q_p and q_s (Q = 1/(2 loss_factor) is the same loss at reference_frequency_hz)"
        ))),
        (Some(hz), None, Some(q_p), Some(q_s)) => Ground::new(density, mu, sigma, 0.0)
            .and_then(|g| g.with_constant_q(q_p, q_s, hz))
            .map_err(|e| match (e, prefix.is_empty()) {
                // reference_frequency_hz is a top-level key.
                (e @ Error::Invalid { .. }, false) if e.to_string().contains("reference_frequency_hz") => {
                    e.with_origin(origin)
                }
                (e, _) => at(e),
            }),
        (Some(_), None, _, _) => Err(toml(format!(
            "missing key `{prefix}{}` in {table}: damping = \"constant-q\" needs q_p and q_s in every material",
            if q_p.is_none() { "q_p" } else { "q_s" }
        ))),
    }
}

/// An error of a table's constructor, named by the file and by the key
/// under the table (`layers[0].loss_factor`, `roughness.coherence`).
pub(crate) fn prefixed(e: Error, origin: &str, prefix: &str) -> Error {
    match e.with_origin(origin) {
        Error::Invalid {
            origin,
            key,
            value,
            allowed,
        } => Error::Invalid {
            origin,
            key: format!("{prefix}{key}"),
            value,
            allowed,
        },
        other => other,
    }
}

/// A `[roughness]` table as a checked [`crate::model::Roughness`].
fn roughness_from_file(
    origin: &str,
    r: &RoughnessFile,
    base: Option<&Path>,
) -> Result<crate::model::Roughness> {
    use crate::model::roughness::{IsoClass, Roughness, RoughnessSource, SpatialPsd};
    let key = |e: Error| prefixed(e, origin, "roughness.");
    let given = [
        r.class.is_some(),
        r.gd_n0_m3.is_some(),
        r.psd_csv.is_some(),
        r.profile_csv.is_some(),
    ];
    if given.iter().filter(|g| **g).count() != 1 {
        return Err(Error::Toml {
            origin: origin.to_string(),
            message: "[roughness] needs exactly one of class, gd_n0_m3, psd_csv, profile_csv"
                .into(),
        });
    }
    if r.waviness.is_some() && r.gd_n0_m3.is_none() {
        return Err(Error::Toml {
            origin: origin.to_string(),
            message: "[roughness] waviness goes with gd_n0_m3 (an ISO class has w = 2)".into(),
        });
    }
    let source = if let Some(c) = &r.class {
        let class = IsoClass::parse(c).ok_or_else(|| {
            Error::invalid(
                origin,
                "roughness.class",
                format!("{c:?}"),
                "must be an ISO 8608 class, A to H",
            )
        })?;
        RoughnessSource::Psd(SpatialPsd::iso(class))
    } else if let Some(g) = r.gd_n0_m3 {
        RoughnessSource::Psd(
            SpatialPsd::power_law(
                g,
                r.waviness.unwrap_or(crate::model::roughness::ISO_WAVINESS),
            )
            .map_err(key)?,
        )
    } else {
        let file = r
            .psd_csv
            .as_ref()
            .or(r.profile_csv.as_ref())
            .map_or("", |s| s);
        let path = match base {
            Some(b) => b.join(file),
            None => Path::new(file).to_path_buf(),
        };
        let source = roughness_csv(&path)?;
        let want_profile = r.profile_csv.is_some();
        if matches!(source, RoughnessSource::Profile(_)) != want_profile {
            return Err(Error::Toml {
                origin: origin.to_string(),
                message: format!(
                    "[roughness] {}: {} holds {}",
                    if want_profile {
                        "profile_csv"
                    } else {
                        "psd_csv"
                    },
                    path.display(),
                    if want_profile {
                        "a PSD table, not a profile (use psd_csv)"
                    } else {
                        "a profile, not a PSD table (use profile_csv)"
                    }
                ),
            });
        }
        source
    };
    Roughness::new(source, r.coherence.unwrap_or(1.0)).map_err(key)
}

/// Read a roughness CSV (a PSD table or a measured profile, told apart by
/// its header: [`crate::model::roughness::source_from_csv`]).
pub fn roughness_csv(path: &Path) -> Result<crate::model::RoughnessSource> {
    let bytes = read_bounded(path, MAX_RECORD_BYTES, "a roughness CSV")?;
    let text = String::from_utf8(bytes).map_err(|e| {
        Error::Usage(format!(
            "{}: not UTF-8 text (invalid byte at offset {})",
            path.display(),
            e.utf8_error().valid_up_to()
        ))
    })?;
    let origin = path.display().to_string();
    crate::model::roughness::source_from_csv(&origin, &text)
}

#[cfg(test)]
mod tests {
    use super::*;

    /// Table 1 of the paper, as carried by the built-in files.
    #[test]
    fn builtins_carry_table1_and_table2() {
        let (l, _) = load_vehicle("leopard1").unwrap();
        assert_eq!(l.axles().count(), 7);
        assert_eq!(
            (
                l.wheel().wheel_mass_kg(),
                l.wheel().suspension_stiffness_n_m()
            ),
            (317.0, 4.45e5)
        );
        assert_eq!(
            (
                l.wheel().tyre_stiffness_n_m(),
                l.wheel().suspension_damping_n_s_m()
            ),
            (2.5e6, 1.25e4)
        );
        assert_eq!(
            (l.speed_m_s(), l.profile().pitch_m(), l.profile().height_m()),
            (3.9, 0.169, 0.01)
        );
        let (f, _) = load_vehicle("fuchs").unwrap();
        assert_eq!(f.axles().positions_m(), &[0.0, 1.75, 3.8]);
        assert_eq!(
            (
                f.wheel().wheel_mass_kg(),
                f.wheel().suspension_stiffness_n_m()
            ),
            (315.0, 4.40e5)
        );
        assert_eq!(
            (
                f.wheel().tyre_stiffness_n_m(),
                f.profile().pitch_m(),
                f.profile().height_m()
            ),
            (1.25e6, 0.025, 0.001)
        );
        let (s, _) = load_ground("sand").unwrap();
        assert_eq!(*s.ground(), Ground::new(1800.0, 4.0e7, 0.25, 0.05).unwrap());
    }

    #[test]
    fn unknown_key_is_refused_with_location() {
        let text = BUILTIN_GROUNDS[0].1.replace("loss_factor", "los_factor");
        let e = ground_from_str("g.toml", &text).unwrap_err().to_string();
        assert!(
            e.starts_with("g.toml:") && e.contains("los_factor") && e.contains('^'),
            "{e}"
        );
    }

    #[test]
    fn wrong_type_and_bad_values_name_the_key() {
        let text = BUILTIN_GROUNDS[0].1.replace("0.25", "\"a quarter\"");
        let e = ground_from_str("g.toml", &text).unwrap_err().to_string();
        assert!(
            e.starts_with("g.toml:5:17:") && e.contains("expected f64"),
            "{e}"
        );
        let text = BUILTIN_VEHICLES[0]
            .1
            .replace("mass_kg = 317.0", "mass_kg = -317.0");
        let e = vehicle_from_str("v.toml", &text).unwrap_err().to_string();
        assert_eq!(
            e,
            "v.toml: wheel.mass_kg = -317 is not allowed: must be between 1e-4 and 1e7"
        );
        let text = BUILTIN_VEHICLES[0]
            .1
            .replace("\"tracked\"", "\"hovercraft\"");
        let e = vehicle_from_str("v.toml", &text).unwrap_err().to_string();
        assert!(
            e.contains("kind = \"hovercraft\"") && e.contains("tracked, wheeled"),
            "{e}"
        );
    }

    #[test]
    fn long_lines_and_names_give_short_messages() {
        // A 10 MB line with an error in its middle: the quoted part is cut
        // around the column, and the caret still points at the error.
        let text = format!("name = \"{}\" \"\n", "x".repeat(10_000_000));
        let e = vehicle_from_str("v.toml", &text).unwrap_err().to_string();
        assert!(e.len() < 1000, "{} bytes", e.len());
        let text = BUILTIN_VEHICLES[0]
            .1
            .replace("0.169", &format!("0.1{}69x", "0".repeat(5000)));
        let e = vehicle_from_str("v.toml", &text).unwrap_err().to_string();
        assert!(e.len() < 1000 && e.contains('…') && e.contains('^'), "{e}");
        let long = BUILTIN_VEHICLES[0]
            .1
            .replace("Leopard 1 MBT", &"L".repeat(10_000));
        let e = vehicle_from_str("v.toml", &long).unwrap_err().to_string();
        assert!(
            e.contains("name = ")
                && e.contains("must be at most 200 characters (it has 10000)")
                && e.len() < 600,
            "{e}"
        );
        let ansi = BUILTIN_GROUNDS[0].1.replace("Sand", "\\u001b[31mSand");
        let e = ground_from_str("g.toml", &ansi).unwrap_err().to_string();
        assert!(e.contains("must not hold control characters"), "{e}");
    }

    #[test]
    fn unknown_builtin() {
        let e = load_vehicle("tiger").unwrap_err();
        assert!(e.is_input());
        assert_eq!(e.to_string(), "unknown vehicle 'tiger': not a built-in (leopard1, fuchs) and no file of that name exists");
    }
}
