//! The paper's constant loss factor against constant Q at one site: the
//! level difference 20 log10 |v_z(Q)/v_z(γ)| of the sand of Table 2 with
//! γ = 0.05 and with Q_p = Q_s = 10 (the same loss at f_ref) for two
//! reference frequencies, at 10 and 100 m, 10-200 Hz, for Eq 11 and for
//! the full wave field (docs/damping.md prints its output).
//!
//! ```sh
//! cargo run --release --example damping_compare
//! ```

use std::f64::consts::TAU;

use seisig::config::load_ground;
use seisig::model::lamb::LambGreen;
use seisig::model::{RayleighGreen, RayleighSpeed};

fn main() -> Result<(), Box<dyn std::error::Error>> {
    let sand = *load_ground("sand")?.0.ground();
    let freqs = [10.0, 20.0, 50.0, 100.0, 200.0];
    println!(
        "| f_ref | field | range | {} |",
        freqs.map(|f| format!("{f} Hz")).join(" | ")
    );
    println!("|---|---|---|{}", "---|".repeat(freqs.len()));
    for f_ref in [1.0, 50.0] {
        let q = sand.with_constant_q(10.0, 10.0, f_ref)?;
        for (field, eq11) in [("Eq 11", true), ("full", false)] {
            for r in [10.0, 100.0] {
                let db = freqs.map(|f| {
                    let w = TAU * f;
                    let (a, b) = if eq11 {
                        (
                            RayleighGreen::new(&q, RayleighSpeed::Exact).velocity_per_force(w, r),
                            RayleighGreen::new(&sand, RayleighSpeed::Exact)
                                .velocity_per_force(w, r),
                        )
                    } else {
                        (
                            LambGreen::new(&q).velocity_per_force(w, r),
                            LambGreen::new(&sand).velocity_per_force(w, r),
                        )
                    };
                    format!("{:+.1}", 20.0 * (a.norm() / b.norm()).log10())
                });
                println!("| {f_ref} Hz | {field} | {r} m | {} |", db.join(" | "));
            }
        }
    }
    Ok(())
}
