//! Arbitrary bytes as a G-code file, through what `paw check` runs: lines read within their
//! limits, the interpreter, the lookahead as the file streams, and the board's own rules. None
//! may panic, and every error must have a place.
#![no_main]

use libfuzzer_sys::fuzz_target;
use paw_gcode::{LineReader, MachineConfig};

fuzz_target!(|data: &[u8]| {
    let cfg = MachineConfig::default();
    let o = paw_host::pass::check_lines(
        LineReader::file("fuzz.gcode", data),
        &cfg,
        paw_host::SIM_TICK_HZ,
        paw_sim::SIM_DRIVERS,
    );
    for e in &o.shown_errors {
        // `fuzz.gcode:LINE:COLUMN: what`, both from 1.
        let mut place = e.splitn(4, ':').skip(1).map(|n| n.parse::<usize>());
        let (line, col) = (place.next(), place.next());
        assert!(
            matches!((line, col), (Some(Ok(l)), Some(Ok(c))) if l >= 1 && c >= 1),
            "{e}"
        );
    }
});
