//! Arbitrary text as a keypoint spline file: splines or a refusal, never a panic.
#![no_main]

use libfuzzer_sys::fuzz_target;

fuzz_target!(|data: &[u8]| {
    if let Ok(text) = std::str::from_utf8(data) {
        let _ = paw_arm::spline_file::splines_from_toml("fuzz.toml", text);
    }
});
