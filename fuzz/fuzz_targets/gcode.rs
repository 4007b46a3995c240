//! Arbitrary bytes as a G-code file: lexer, interpreter, lookahead, job building and the
//! board's own rules must never panic, and every error must have a place.
#![no_main]

use libfuzzer_sys::fuzz_target;
use paw_gcode::{job, parse_bytes, MachineConfig};

fuzz_target!(|data: &[u8]| {
    let cfg = MachineConfig::default();
    let prog = parse_bytes("fuzz.gcode", data, &cfg);
    for e in &prog.errors {
        assert!(e.line >= 1 && e.col >= 1, "{e}");
    }
    let job = job::build(&prog, &cfg, paw_host::SIM_MAX_STEP_RATE);
    let _ = paw_host::validate(&job, paw_sim::SIM_TICK_HZ, paw_sim::SIM_DRIVERS);
});
