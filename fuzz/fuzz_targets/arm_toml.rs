//! Arbitrary text as an arm file: planned (and tabulated, within its bounds) or refused.
#![no_main]

use libfuzzer_sys::fuzz_target;

fuzz_target!(|data: &[u8]| {
    if let Ok(text) = std::str::from_utf8(data) {
        if let Ok((plan, _)) = paw_arm::arm::plan_arm("fuzz.toml", text) {
            let _ = plan.table(None);
        }
    }
});
