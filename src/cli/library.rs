//! `seisig vehicles`, `seisig grounds` and `seisig describe`: what is built
//! in, and the quantities derived from a vehicle and a ground.

use clap::Args;

use super::Outcome;
use seisig::config::{load_ground, load_vehicle, BUILTIN_GROUNDS, BUILTIN_VEHICLES};
use seisig::model::RayleighSpeed;
use seisig::Result;

/// Text of `seisig vehicles`.
/// The TOML text of a built-in vehicle or ground, to copy and edit.
pub fn builtin_file(
    kind: &str,
    builtin: &'static [(&str, &str)],
    name: &str,
) -> Result<&'static str> {
    builtin
        .iter()
        .find(|(n, _)| *n == name)
        .map(|(_, text)| *text)
        .ok_or_else(|| {
            seisig::Error::Usage(format!(
                "--show {}: no built-in {kind} of that name; the built-ins are {}",
                seisig::error::clip(name),
                builtin
                    .iter()
                    .map(|(n, _)| *n)
                    .collect::<Vec<_>>()
                    .join(", ")
            ))
        })
}

pub fn vehicles_text() -> Result<String> {
    let mut s = format!(
        "{:<10} {:<28} {:>8} {:>6} {:>8} {:>7} {:>8} {:>9}\n",
        "name", "vehicle", "kind", "axles", "V (m/s)", "a (m)", "V/a (Hz)", "mass (kg)"
    );
    for (name, _) in BUILTIN_VEHICLES {
        let (v, _) = load_vehicle(name)?;
        let kind = format!("{:?}", v.kind()).to_lowercase();
        s.push_str(&format!(
            "{:<10} {:<28} {:>8} {:>6} {:>8} {:>7} {:>8.2} {:>9}\n",
            name,
            v.name(),
            kind,
            v.axles().count(),
            v.speed_m_s(),
            v.profile().pitch_m(),
            v.track_hz(),
            v.mass_kg()
        ));
    }
    s.push_str("\nUse a name with --vehicle, or give a path to your own TOML file (see README).\n");
    Ok(s)
}

/// Text of `seisig grounds`.
pub fn grounds_text() -> Result<String> {
    let mut s = format!(
        "{:<8} {:<42} {:>8} {:>9} {:>6} {:>6} {:>8} {:>8}\n",
        "name", "ground", "ρ kg/m³", "μ (Pa)", "σ", "γ", "c_t m/s", "c_R m/s"
    );
    for (name, _) in BUILTIN_GROUNDS {
        let (g, _) = load_ground(name)?;
        let w = g.ground().wave_speeds(RayleighSpeed::Exact);
        s.push_str(&format!(
            "{:<8} {:<42} {:>8} {:>9.3e} {:>6} {:>6} {:>8.1} {:>8.1}\n",
            name,
            g.name,
            g.ground().density_kg_m3(),
            g.ground().shear_modulus_pa(),
            g.ground().poisson_ratio(),
            g.ground().loss_factor(),
            w.c_t,
            w.c_r
        ));
    }
    s.push_str("\nUse a name with --ground, or give a path to your own TOML file (see README).\n");
    Ok(s)
}

/// Options of `seisig describe`.
#[derive(Debug, Args)]
#[command(
    after_help = "Examples:\n  seisig describe --vehicle leopard1 --ground sand\n  seisig describe --ground my_site.toml   (a layered ground, made as in `seisig dispersion --help`)"
)]
pub struct DescribeArgs {
    /// Built-in vehicle or path to a vehicle TOML file (without it, only the
    /// ground is described).
    #[arg(long, value_name = "NAME|PATH")]
    pub vehicle: Option<String>,
    /// Built-in ground or path to a ground TOML file.
    #[arg(long, value_name = "NAME|PATH", default_value = "sand")]
    pub ground: String,
    /// Vehicle speed V, m/s (overrides the vehicle file).
    #[arg(long, value_name = "M_S", allow_negative_numbers = true)]
    pub speed: Option<f64>,
}

/// Text of `seisig describe`.
pub fn describe_text(args: &DescribeArgs) -> Result<String> {
    let vehicle = match &args.vehicle {
        Some(name) => {
            let (mut v, vsrc) = load_vehicle(name)?;
            if let Some(speed) = args.speed {
                v = v
                    .with_speed(speed)
                    .map_err(|e| e.with_origin("command line").renamed("--speed"))?;
            }
            Some((v, vsrc))
        }
        None if args.speed.is_some() => {
            return Err(seisig::Error::Usage("--speed needs --vehicle".into()));
        }
        None => None,
    };
    let (g, gsrc) = load_ground(&args.ground)?;
    let exact = g.ground().wave_speeds(RayleighSpeed::Exact);
    let mut s = String::new();
    if let Some((v, vsrc)) = &vehicle {
        s.push_str(&describe_vehicle(v, &vsrc.origin));
        s.push('\n');
    }
    s.push_str(&describe_ground(&g, &gsrc.origin));
    let Some((v, _)) = &vehicle else {
        return Ok(s);
    };
    let f_tr = v.track_hz();
    let mut line = |l: String| {
        s.push_str(&l);
        s.push('\n');
    };
    line(String::new());
    line("together".into());
    if g.layers().is_empty() {
        line(format!(
            "  Rayleigh wavelength at V/a    {:>10.3} m     (c_R / f_tr, exact c_R)",
            exact.c_r / f_tr
        ));
        let w_tr = std::f64::consts::TAU * f_tr;
        // For constant Q, the Rayleigh wave's own loss at V/a.
        let gamma = if g.ground().is_dispersive() {
            let a_r = seisig::model::ground::complex_rayleigh_factor(g.ground(), w_tr);
            a_r.im / a_r.re
        } else {
            g.ground().loss_factor()
        };
        let decay = 1.0 / (gamma * w_tr / exact.c_r);
        if decay.is_finite() {
            line(format!(
                "  1/e distance of loss at V/a   {decay:>10.2} m     (1 / (γ k_R))"
            ));
        }
    } else if let Some(c) = quick_modes(&g, &[f_tr])
        .then(|| g.layered().fundamental_phase_velocity(f_tr))
        .flatten()
    {
        line(format!(
            "  Rayleigh wavelength at V/a    {:>10.3} m     (fundamental mode, c = {c:.2} m/s)",
            c / f_tr
        ));
    }
    Ok(s)
}

/// The vehicle part of `seisig describe`.
fn describe_vehicle(v: &seisig::model::Vehicle, origin: &str) -> String {
    let f_tr = v.track_hz();
    let q = &v.wheel();
    let mut s = String::new();
    let mut line = |l: String| {
        s.push_str(&l);
        s.push('\n');
    };
    line(format!("{}   [{}]", v.name(), origin));
    line(format!("  kind                          {:?}", v.kind()).to_lowercase());
    line(format!(
        "  speed V                       {:>10.3} m/s",
        v.speed_m_s()
    ));
    line(format!(
        "  pitch a                       {:>10.4} m",
        v.profile().pitch_m()
    ));
    line(format!(
        "  pulse height z_max            {:>10.4} m",
        v.profile().height_m()
    ));
    let pos: Vec<String> = v
        .axles()
        .positions_m()
        .iter()
        .map(|e| format!("{e}"))
        .collect();
    line(format!(
        "  axles N                       {:>10}     at E_1n = {} m",
        v.axles().count(),
        pos.join(", ")
    ));
    line(format!("  track/tread frequency V/a     {f_tr:>10.3} Hz"));
    match v.wheelbase_hz() {
        Some(f) => line(format!("  wheelbase frequency V/E12     {f:>10.3} Hz")),
        None => line("  wheelbase frequency V/E12              -     (one axle)".into()),
    }
    line(format!(
        "  wheel-hop frequency           {:>10.3} Hz   ((K_t + K_s)/M_w)^1/2 / 2π",
        q.wheel_hop_hz()
    ));
    line(format!(
        "  tyre frequency                {:>10.3} Hz   (K_t/M_w)^1/2 / 2π",
        q.tyre_hz()
    ));
    line(format!(
        "  damping α = B_s/2M_w          {:>10.3} 1/s",
        q.alpha()
    ));
    if !matches!(v.profile().shape(), seisig::model::ProfileShape::HalfSine) {
        line(format!(
            "  profile shape                 {:>10}     (pulse height = its peak to peak)",
            v.profile().shape().name()
        ));
    }
    if let seisig::model::Body::TwoDof { mass_kg } = v.body() {
        let (bounce, hop) = v.body().modes_hz(q);
        line(format!(
            "  body (2-DOF) mass per wheel   {mass_kg:>10.1} kg    bounce {:.3} Hz, wheel hop {hop:.3} Hz (undamped)",
            bounce.unwrap_or(f64::NAN)
        ));
    }
    s
}

/// The ground part of `seisig describe`: speeds, layers and, for a layered
/// ground, the fundamental Rayleigh mode.
fn describe_ground(g: &seisig::config::NamedGround, origin: &str) -> String {
    let exact = g.ground().wave_speeds(RayleighSpeed::Exact);
    let paper = g.ground().wave_speeds(RayleighSpeed::Paper);
    let mut s = String::new();
    let mut line = |l: String| {
        s.push_str(&l);
        s.push('\n');
    };
    line(format!("{}   [{}]", g.name, origin));
    line(format!(
        "  c_l                           {:>10.2} m/s",
        exact.c_l
    ));
    line(format!(
        "  c_t                           {:>10.2} m/s",
        exact.c_t
    ));
    line(format!(
        "  c_R (exact root)              {:>10.2} m/s   ({:.4} c_t)",
        exact.c_r,
        exact.c_r / exact.c_t
    ));
    line(format!(
        "  c_R (paper, 0.92 c_t)         {:>10.2} m/s",
        paper.c_r
    ));
    match g.ground().damping_text() {
        None => line(format!(
            "  loss factor γ                 {:>10.3}",
            g.ground().loss_factor()
        )),
        Some(text) => line(format!(
            "  damping                       {text} (docs/damping.md)"
        )),
    }
    if !g.layers().is_empty() {
        line("  (the speeds above are the half space's, below these layers:)".into());
        for (i, l) in g.layers().iter().enumerate() {
            line(format!(
                "  layer {}: {:>6.2} m thick, c_t {:>7.2} m/s, c_l {:>7.2} m/s, density {} kg/m³, {}",
                i + 1,
                l.thickness_m,
                l.material.shear_speed(),
                l.material.longitudinal_speed(),
                l.material.density_kg_m3(),
                l.material
                    .damping_text()
                    .unwrap_or_else(|| format!("γ {}", l.material.loss_factor()))
            ));
        }
        let freqs = [1.0, 2.0, 5.0, 10.0, 20.0, 50.0, 100.0, 200.0];
        let layered = g.layered();
        if !quick_modes(g, &freqs) {
            line(format!(
                "  fundamental Rayleigh mode: not computed here, it would take some {:.0} s for {} layers \
                 (`seisig dispersion` computes the curve)",
                layered.dispersion_seconds(&freqs, 1),
                g.layers().len()
            ));
            return s;
        }
        line("  fundamental Rayleigh mode (`seisig dispersion` writes the whole curve):".into());
        for f in freqs {
            if let Some(c) = layered.fundamental_phase_velocity(f) {
                line(format!(
                    "    {f:>6.1} Hz   c = {c:>7.2} m/s   wavelength {:>8.3} m",
                    c / f
                ));
            }
        }
    }
    s
}

/// `describe` is a quick look: the fundamental mode is computed at `freqs`
/// only if that is estimated under [`seisig::model::layered::NOTE_SECONDS`]
/// on one thread (hundreds of layers take minutes).
fn quick_modes(g: &seisig::config::NamedGround, freqs: &[f64]) -> bool {
    g.layered().dispersion_seconds(freqs, 1) <= seisig::model::layered::NOTE_SECONDS
}

/// Print a text on stdout (a closed pipe is a quiet stop).
pub fn print(text: &str) -> Result<Outcome> {
    super::finish(text, None)
}
