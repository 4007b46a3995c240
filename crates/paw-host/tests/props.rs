//! The fuzz targets' properties (fuzz/), as property tests that run in every `cargo xtask
//! test`: any bytes as G-code or as any TOML file kind never panic, stay bounded, and every
//! error has a place.

use paw_gcode::{job, parse_bytes, MachineConfig, MAX_OPS_PER_LINE};
use proptest::prelude::*;

/// Pieces G-code is made of, so random lines reach deep into the interpreter.
fn word() -> impl Strategy<Value = String> {
    prop_oneof![
        prop::sample::select(vec![
            "G0", "G1", "G2", "G3", "G4", "G17", "G18", "G19", "G20", "G21", "G28", "G90", "G91",
            "G92", "M3", "M5", "M17", "M18", "M82", "M83", "M92", "M112", "M114", "M203", "M204",
            "M350", "M400", "M870", "(c*1)", ";x", "*", "\r", "e3", "N7", "T1",
        ])
        .prop_map(String::from),
        ("[XYZEIJKRFPS]", -1.0e7f64..1.0e7).prop_map(|(l, v)| format!("{l}{v}")),
        ("[XYZEFPS]", 0u32..100_000).prop_map(|(l, v)| format!("{l}{v}")),
    ]
}

fn program() -> impl Strategy<Value = String> {
    prop::collection::vec(prop::collection::vec(word(), 0..8), 0..24).prop_map(|lines| {
        lines
            .iter()
            .map(|w| w.join(" "))
            .collect::<Vec<_>>()
            .join("\n")
    })
}

/// The G-code target's property: no panic, errors in place, work bounded, the board's rules
/// run over whatever plans.
fn gcode_holds(bytes: &[u8]) {
    let cfg = MachineConfig::default();
    let prog = parse_bytes("p.gcode", bytes, &cfg);
    let lines = bytes.iter().filter(|&&b| b == b'\n' || b == b'\r').count() + 1;
    for e in &prog.errors {
        assert!(e.line >= 1 && e.line <= lines && e.col >= 1, "{e}");
    }
    assert!(prog.ops.len() <= lines * MAX_OPS_PER_LINE);
    assert_eq!(prog.ops.len(), prog.lines.len());
    let job = job::build(&prog, &cfg, paw_host::SIM_TICK_HZ);
    assert_eq!(job.steps.len(), job.lines.len());
    let _ = paw_host::validate(&job, paw_sim::SIM_TICK_HZ, paw_sim::SIM_DRIVERS);
}

proptest! {
    #![proptest_config(ProptestConfig::with_cases(256))]

    #[test]
    fn arbitrary_bytes_as_gcode_never_panic_and_errors_have_places(
        bytes in prop::collection::vec(any::<u8>(), 0..512)
    ) {
        gcode_holds(&bytes);
    }

    #[test]
    fn random_gcode_words_never_panic_and_errors_have_places(text in program()) {
        gcode_holds(text.as_bytes());
    }

    #[test]
    fn arbitrary_text_as_any_toml_file_never_panics(text in "\\PC{0,400}") {
        if let Ok(cfg) = MachineConfig::from_toml("m.toml", &text) {
            prop_assert!(cfg.validate().is_ok());
        }
        if let Ok((plan, _)) = paw_arm::arm::plan_arm("a.toml", &text) {
            let _ = plan.table(None);
        }
        if let Ok(f) = toml::from_str::<paw_arm::field::FieldFile>(&text) {
            let _ = paw_arm::field::run::<2>("f.toml", &f);
        }
        let _ = paw_arm::spline_file::splines_from_toml("s.toml", &text);
    }

    #[test]
    fn machine_files_with_random_numbers_are_valid_or_refused(
        spm in -1.0e9f64..1.0e9, feed in -1.0e9f64..1.0e9, accel in -1.0e9f64..1.0e9,
        ms in 0u32..600,
    ) {
        let text = format!(
            "[axis.x]\nsteps_per_mm = {spm}\nmax_feed = {feed}\nmax_accel = {accel}\nmicrostep = {ms}\n"
        );
        if let Ok(cfg) = MachineConfig::from_toml("m.toml", &text) {
            // Whatever the config accepts, the board accepts.
            let job = job::build(&paw_gcode::Program::default(), &cfg, paw_host::SIM_TICK_HZ);
            let drivers = [paw_hal::Driver::Fixed; 4];
            prop_assert!(paw_host::validate(&job, paw_sim::SIM_TICK_HZ, drivers).is_ok());
        }
    }
}
