//! Fuzz a vehicle TOML through the loader and the model: any bytes give an
//! input error or a spectrum whose magnitudes are all finite and >= 0.
#![no_main]

use libfuzzer_sys::fuzz_target;
use seisig::model::pipeline::{GreenFunction, Transform};
use seisig::model::{Grid, RayleighSpeed, Scenario, Spectrum};

#[path = "common.rs"]
mod common;

fuzz_target!(|data: &[u8]| {
    let Ok(text) = std::str::from_utf8(data) else { return };
    let Some(vehicle) = common::loaded(seisig::config::vehicle_from_str("fuzz.toml", text)) else { return };
    let ground = seisig::config::load_ground("sand").unwrap().0.ground;
    let sc = Scenario {
        vehicle,
        ground,
        range_m: 11.8,
        rayleigh: RayleighSpeed::Exact,
        grid: Grid { window_s: 0.5, df_hz: 1.0, fmax_hz: 50.0, sample_rate_hz: None },
        transform: Transform::Exact,
        green: GreenFunction::Rayleigh,
        layers: Vec::new(),
        geometry: None,
    };
    match sc.compute() {
        Ok(s) => {
            common::finite(Spectrum::magnitudes(&s.force_vehicle), "force_vehicle");
            common::finite(Spectrum::magnitudes(&s.velocity), "velocity");
        }
        Err(e) => assert!(e.is_input(), "a refusal must be an input error: {e}"),
    }
});
