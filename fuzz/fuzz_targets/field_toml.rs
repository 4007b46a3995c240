//! Arbitrary text as a field file: a bounded descent or a refusal, in 2-D and 3-D.
#![no_main]

use libfuzzer_sys::fuzz_target;
use paw_arm::field::{run, FieldFile};

fuzz_target!(|data: &[u8]| {
    if let Ok(text) = std::str::from_utf8(data) {
        if let Ok(f) = toml::from_str::<FieldFile>(text) {
            // Keep each run short: the bound is tested, not the patience of the fuzzer.
            if f.max_iterations <= 10_000 {
                let _ = run::<2>("fuzz.toml", &f);
                let _ = run::<3>("fuzz.toml", &f);
            }
        }
    }
});
