//! Arbitrary text as a machine configuration: an error or a valid configuration, no panic.
#![no_main]

use libfuzzer_sys::fuzz_target;
use paw_gcode::MachineConfig;

fuzz_target!(|data: &[u8]| {
    if let Ok(text) = std::str::from_utf8(data) {
        if let Ok(cfg) = MachineConfig::from_toml("fuzz.toml", text) {
            assert!(cfg.validate().is_ok());
        }
    }
});
