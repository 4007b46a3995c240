//! Input shaping and pressure advance in the dialect and the configuration: `M593`, `M900`,
//! the config keys, the commands the board is sent, and every refusal with its place.

use paw_gcode::shaping::AxisShaper;
use paw_gcode::{job, parse_program, MachineConfig, Op, Program};
use paw_motion::shaper::{Advance, ShaperKind, Taps};
use paw_proto::msg::{AdvanceConfig, Command};

fn parse(text: &str) -> Program {
    parse_program("t.gcode", text, &MachineConfig::default())
}

/// The configuration the program's last `Configure` set, and whether a wait came right
/// before it.
fn last_config(p: &Program) -> (MachineConfig, bool) {
    assert!(p.errors.is_empty(), "{:?}", p.errors);
    let i = p
        .ops
        .iter()
        .rposition(|o| matches!(o, Op::Configure(_)))
        .expect("a configuration");
    let Op::Configure(c) = &p.ops[i] else {
        unreachable!()
    };
    ((**c).clone(), i > 0 && matches!(p.ops[i - 1], Op::Wait))
}

fn refused(text: &str) -> String {
    MachineConfig::from_toml("m.toml", text)
        .map(|_| String::new())
        .unwrap_or_else(|e| e.to_string())
}

#[test]
fn m593_shapes_x_and_y_unless_it_names_axes_and_waits_for_the_machine_to_stand() {
    let (cfg, waited) = last_config(&parse("G1 X5 F600\nM593 F42.5 D0.07 P2\nG1 X0\n"));
    assert!(waited, "a shaper changes only at standstill");
    let mzv = Some(AxisShaper {
        kind: ShaperKind::Mzv,
        freq_hz: 42.5,
        damping: 0.07,
    });
    assert_eq!([cfg.axes[0].shaper, cfg.axes[1].shaper], [mzv, mzv]);
    assert_eq!([cfg.axes[2].shaper, cfg.axes[3].shaper], [None, None]);
    // Bare axis letters name the axes; no P keeps an axis' shaper (else ZV); D defaults 0.1.
    let (cfg, _) = last_config(&parse("M593 Z F60\nM593 Z F70\n"));
    let z = cfg.axes[2].shaper.unwrap();
    assert_eq!((z.kind, z.freq_hz, z.damping), (ShaperKind::Zv, 70.0, 0.1));
    assert_eq!(cfg.axes[0].shaper, None);
    let (cfg, _) = last_config(&parse("M593 X F40 P5\nM593 X D0.2\n"));
    let x = cfg.axes[0].shaper.unwrap();
    assert_eq!(
        (x.kind, x.freq_hz, x.damping),
        (ShaperKind::TwoHumpEi, 40.0, 0.2)
    );
    // F0 or P0 turns it off.
    for off in ["M593 X F0", "M593 X P0"] {
        let (cfg, _) = last_config(&parse(&format!("M593 X F40 P3\n{off}\n")));
        assert_eq!(cfg.axes[0].shaper, None, "{off}");
    }
}

#[test]
fn the_f_of_an_m593_line_is_its_frequency_not_a_feed() {
    let p = parse("G1 X1 F600\nM593 F42\nG1 X2\n");
    let feeds: Vec<f64> = p
        .ops
        .iter()
        .filter_map(|o| match o {
            Op::Move(m) => Some(m.feed),
            _ => None,
        })
        .collect();
    assert_eq!(feeds, [600.0, 600.0]);
}

#[test]
fn a_bad_m593_or_m900_is_an_error_at_its_word_and_changes_nothing() {
    for (line, col, says) in [
        ("M593 X", 1, "M593 needs F"),
        ("M593 X F40 P6", 12, "the shaper is 0 (none) or 1 … 5"),
        ("M593 X F40 P1.5", 12, "the shaper is 0 (none) or 1 … 5"),
        ("M593 X F4000", 8, "outside 1…1000 Hz"),
        ("M593 X F3 P1", 8, "below the 6.2 Hz"),
        ("M593 X F40 D1", 8, "outside [0, 1)"),
        ("M900", 1, "M900 needs K"),
        ("M900 K2", 6, "outside 0…1 s"),
        ("M900 K-0.1", 6, "outside 0…1 s"),
    ] {
        let p = parse(&format!("{line}\n"));
        assert_eq!(p.errors.len(), 1, "{line}: {:?}", p.errors);
        let e = &p.errors[0];
        assert!(e.msg.contains(says), "{line}: {}", e.msg);
        assert_eq!((e.line, e.col), (1, col), "{line}: {}", e.msg);
        assert!(
            !p.ops.iter().any(|o| matches!(o, Op::Configure(_))),
            "{line}"
        );
    }
}

#[test]
fn a_refused_m593_leaves_the_shaper_as_it_was() {
    let p = parse("M593 X F40 P1\nM593 X F3 P4\nM593 X D0.2\n");
    assert_eq!(p.errors.len(), 1);
    let configs: Vec<&MachineConfig> = p
        .ops
        .iter()
        .filter_map(|o| match o {
            Op::Configure(c) => Some(&**c),
            _ => None,
        })
        .collect();
    let x = configs.last().unwrap().axes[0].shaper.unwrap();
    assert_eq!((x.kind, x.freq_hz, x.damping), (ShaperKind::Zv, 40.0, 0.2));
}

#[test]
fn m900_sets_the_pressure_advance_and_a_shaper_too_long_for_it_is_refused() {
    let (cfg, waited) = last_config(&parse("M900 K0.045\n"));
    assert!(waited);
    assert_eq!(cfg.pressure_advance, 0.045);
    // 2-hump EI at 19 Hz ends 79 ms after its first impulse: with the advance's 10 ms delay it
    // no longer fits the board's 81 ms.
    let p = parse("M593 X F19 P5\nM900 K0.04\n");
    assert_eq!(p.errors.len(), 1, "{:?}", p.errors);
    assert!(p.errors[0].msg.contains("history"), "{}", p.errors[0].msg);
    assert_eq!(p.errors[0].line, 2);
}

#[test]
fn the_config_keys_set_the_shapers_and_the_advance_and_the_board_is_sent_them() {
    let cfg = MachineConfig::from_toml(
        "m.toml",
        "pressure_advance = 0.03\npressure_advance_smooth_s = 0.01\n\
         [axis.y]\nshaper = \"2hump_ei\"\nshaper_freq_hz = 55.5\n",
    )
    .unwrap();
    let y = cfg.axes[1].shaper.unwrap();
    assert_eq!(
        (y.kind, y.freq_hz, y.damping),
        (ShaperKind::TwoHumpEi, 55.5, 0.1)
    );
    let sent: Vec<Command> = job::configure(&cfg, 200_000)
        .into_iter()
        .filter(|c| matches!(c, Command::Shaper(_) | Command::PressureAdvance { .. }))
        .collect();
    assert_eq!(
        sent.len(),
        5,
        "the advance and every axis' shaper (off included)"
    );
    // In the board's fixed point, at its 25 kHz profile rate.
    let (half, gain) = Advance::new(0.03, 0.01, 25_000).unwrap().parts();
    assert_eq!(
        (half, gain),
        (125, 196_608),
        "K / window = 3 per profile tick"
    );
    assert_eq!(
        sent[0],
        Command::PressureAdvance(AdvanceConfig {
            profile_hz: 25_000,
            half,
            gain
        })
    );
    let Command::Shaper(s) = &sent[2] else {
        panic!()
    };
    let taps = Taps::for_axis(ShaperKind::TwoHumpEi, 55.5, 0.1, 25_000).unwrap();
    assert_eq!((s.axis.0, s.profile_hz, s.impulses.len()), (1, 25_000, 4));
    assert_eq!(Taps::from_parts(&s.impulses), Some(taps));
    let Command::Shaper(s) = &sent[1] else {
        panic!()
    };
    assert!(s.impulses.is_empty(), "X: off");
    // For a board ticking at 100 kHz (the RP2040's), at its own 12.5 kHz profile rate.
    let slow = job::configure(&cfg, 100_000);
    let Some(Command::Shaper(s)) = slow
        .iter()
        .filter(|c| matches!(c, Command::Shaper(_)))
        .nth(1)
    else {
        panic!()
    };
    let taps = Taps::for_axis(ShaperKind::TwoHumpEi, 55.5, 0.1, 12_500).unwrap();
    assert_eq!(s.profile_hz, 12_500);
    assert_eq!(Taps::from_parts(&s.impulses), Some(taps));
}

#[test]
fn shaper_and_advance_keys_out_of_range_are_refused_naming_the_key() {
    for (text, key, says) in [
        (
            "[axis.x]\nshaper = \"zv\"\n",
            "shaper_freq_hz",
            "needs the resonance's frequency",
        ),
        (
            "[axis.x]\nshaper_freq_hz = 40.0\n",
            "axis.x.shaper",
            "need a shaper",
        ),
        (
            "[axis.x]\nshaper = \"zv\"\nshaper_freq_hz = 40.0\nshaper_damping = -0.1\n",
            "shaper_damping",
            "outside [0, 1)",
        ),
        (
            "[axis.x]\nshaper = \"zv\"\nshaper_freq_hz = 2.0\n",
            "shaper_freq_hz",
            "below the 6.2 Hz",
        ),
        (
            "pressure_advance = 1.5\n",
            "pressure_advance",
            "outside 0…1 s",
        ),
        (
            "pressure_advance_smooth_s = 0.5\n",
            "pressure_advance_smooth_s",
            "outside 0.001…0.08 s",
        ),
        ("[sim]\nmelt_lag_s = 0.0\n", "sim.melt_lag_s", "above 0"),
        (
            "[sim]\nresonance = { x = { freq_hz = 42.0, damping = 0.0 } }\n",
            "sim.resonance.x.damping",
            "outside (0, 1)",
        ),
    ] {
        let e = refused(text);
        assert!(e.contains(key) && e.contains(says), "{text}: {e}");
    }
    let e = refused("[axis.x]\nshaper = \"zz\"\nshaper_freq_hz = 40.0\n");
    assert!(e.contains("zz"), "{e}");
}
