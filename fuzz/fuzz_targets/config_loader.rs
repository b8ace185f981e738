//! Fuzz the TOML loader: any bytes must give a vehicle, a ground or an
//! input error, never a panic. Run with
//! `RUSTC_BOOTSTRAP=1 cargo fuzz run config_loader` (see README).
#![no_main]

use libfuzzer_sys::fuzz_target;

fuzz_target!(|data: &[u8]| {
    let Ok(text) = std::str::from_utf8(data) else { return };
    for result in [
        seisig::config::vehicle_from_str("fuzz.toml", text).map(|_| ()),
        seisig::config::ground_from_str("fuzz.toml", text).map(|_| ()),
    ] {
        if let Err(e) = result {
            assert!(e.is_input(), "a loader error must be an input error: {e}");
            assert!(!e.to_string().is_empty());
        }
    }
});
