//! Plot seisig's full-wave |v_z/F| against the pygrt-kit reference values
//! (tests/data/full_wave_pygrt.csv): one panel per ground, one colour per
//! distance, seisig as a line on a fine frequency grid, pygrt-kit as dots
//! at its 40 frequencies (only the converged ones), both down to 70 dB
//! below the panel's largest value.
//!
//! ```sh
//! cargo run --release --example full_wave_check -- docs/examples/full_wave_pygrt.png
//! ```

use std::f64::consts::TAU;

use seisig::config::load_ground;
use seisig::output::plot::{render_for, Curve, Figure, Panel, YScale};

const CASES: [(&str, &str); 6] = [
    ("sand_g0.05", "Sand, γ 0.05"),
    ("sand_g0.001", "Sand, γ 0.001"),
    ("soft_layer", "Soft layer"),
    ("three_layers", "Three layers"),
    ("wet_clay", "Wet clay σ 0.45"),
    ("saturated_layer", "Saturated layer"),
];
const RANGES: [f64; 3] = [11.8, 30.0, 100.0];

fn main() -> Result<(), Box<dyn std::error::Error>> {
    let out = std::env::args()
        .nth(1)
        .unwrap_or_else(|| "full_wave_pygrt.png".into());
    let root = env!("CARGO_MANIFEST_DIR");
    let text = std::fs::read_to_string(format!("{root}/tests/data/full_wave_pygrt.csv"))?;
    let rows: Vec<Vec<&str>> = text
        .lines()
        .skip(1)
        .map(|l| l.split(',').collect())
        .collect();
    let mut panels = Vec::new();
    for (p, (case, title)) in CASES.iter().enumerate() {
        let (file, loss) = match *case {
            "sand_g0.05" => ("sand".to_string(), Some(0.05)),
            "sand_g0.001" => ("sand".to_string(), Some(0.001)),
            other => (format!("{root}/tests/data/{other}.toml"), None),
        };
        let mut ground = load_ground(&file)?.0.layered();
        if let Some(g) = loss {
            ground.half_space = ground.half_space.with_loss_factor(g)?;
        }
        let mut curves = Vec::new();
        for (c, &r) in RANGES.iter().enumerate() {
            let (mut fx, mut fy) = (Vec::new(), Vec::new());
            for row in rows
                .iter()
                .filter(|row| row[0] == *case && row[2].parse::<f64>() == Ok(r))
            {
                if row[6].parse::<f64>()? < 2e-3 {
                    fx.push(row[1].parse::<f64>()?);
                    fy.push(row[5].parse::<f64>()?);
                }
            }
            // seisig on a geometric grid of 400 frequencies, 1-200 Hz.
            let f: Vec<f64> = (0..400).map(|k| 200f64.powf(k as f64 / 399.0)).collect();
            let v: Vec<f64> = f
                .iter()
                .map(|&f| ground.velocity_per_force(TAU * f, r).norm())
                .collect();
            let label = |who: &str| (p == 0).then(|| format!("{who}, {r} m"));
            curves.push(Curve {
                label: label("seisig"),
                x: f,
                y: v,
                dashed: false,
                colour: Some(c),
                points: false,
            });
            curves.push(Curve {
                label: label("pygrt-kit"),
                x: fx,
                y: fy,
                dashed: false,
                colour: Some(c),
                points: true,
            });
        }
        // Down to 70 dB below the panel's maximum (within the axis span).
        let max = curves
            .iter()
            .flat_map(|c| c.y.iter().cloned())
            .fold(0.0, f64::max);
        for c in &mut curves {
            c.y.iter_mut()
                .filter(|v| **v < 10f64.powf(-3.5) * max)
                .for_each(|v| *v = f64::NAN);
        }
        panels.push(Panel {
            y_label: title.to_string(),
            y_unit: "(m/s)/N".into(),
            y_scale: YScale::Decibel,
            curves,
            annotations: vec![],
            markers: vec![],
        });
    }
    let fig = Figure {
        title: "Full wave field: seisig against pygrt-kit 0.18.0".into(),
        subtitle: "|v_z/F|, vertical force and velocity on the surface; pygrt-kit where its two settings agree to 0.2%"
            .into(),
        x_label: "Frequency f (Hz)".into(),
        x_range: (1.0, 200.0),
        log_x: true,
        panels,
        size: (1200, 2400),
    };
    std::fs::write(&out, render_for(std::path::Path::new(&out), &fig)?)?;
    println!("wrote {out}");
    Ok(())
}
