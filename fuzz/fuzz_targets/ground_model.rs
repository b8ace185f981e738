//! Fuzz a ground TOML (half space or layers) through the loader, the
//! Rayleigh band, the fundamental mode and the full wave field at a few
//! bins, each where its own cost estimate says it is quick: an input error
//! or finite numbers, never a panic, and (with -timeout) never a run the
//! estimates let through that hangs.
#![no_main]

use libfuzzer_sys::fuzz_target;
use seisig::model::pipeline::{GreenFunction, Transform};
use seisig::model::{Grid, RayleighSpeed, Scenario, Spectrum};

#[path = "common.rs"]
mod common;

fuzz_target!(|data: &[u8]| {
    let Ok(text) = std::str::from_utf8(data) else { return };
    let Some(g) = common::loaded(seisig::config::ground_from_str("fuzz.toml", text)) else { return };
    let layered = g.layered();
    let (c_min, c_max) = layered.rayleigh_band();
    assert!(c_min.is_finite() && c_max.is_finite() && c_min > 0.0, "band {c_min} {c_max}");
    if layered.dispersion_seconds(&[20.0], 1) < 0.5 {
        if let Some(c) = layered.fundamental_phase_velocity(20.0) {
            assert!(c >= c_min && c < c_max, "c {c} outside [{c_min}, {c_max})");
        }
    }
    let vehicle = seisig::config::load_vehicle("leopard1").unwrap().0;
    let sc = Scenario {
        vehicle,
        ground: g.ground,
        range_m: 11.8,
        rayleigh: RayleighSpeed::Exact,
        grid: Grid { window_s: 0.5, df_hz: 10.0, fmax_hz: 40.0, sample_rate_hz: None },
        transform: Transform::Exact,
        green: GreenFunction::Full,
        layers: g.layers.clone(),
        geometry: None,
    };
    if sc.wave_field_seconds() > 0.5 {
        assert!(sc.validate().is_ok() || sc.wave_field_seconds() > 3600.0);
        return;
    }
    match sc.compute() {
        Ok(s) => common::finite(Spectrum::magnitudes(&s.velocity), "velocity"),
        Err(e) => assert!(e.is_input(), "a refusal must be an input error: {e}"),
    }
});
