//! The G-code dialect: every word, every spelling, every error with its line and column.

use paw_gcode::MachineConfig;
use paw_gcode::{parse_program, Op, Program};

fn parse(text: &str) -> Program {
    parse_program("t.gcode", text, &MachineConfig::default())
}

fn moves(p: &Program) -> Vec<([f64; 4], f64)> {
    p.ops
        .iter()
        .filter_map(|o| {
            if let Op::Move(m) = o {
                Some((m.to, m.feed))
            } else {
                None
            }
        })
        .collect()
}

fn ends(p: &Program) -> [f64; 4] {
    moves(p).last().map_or([0.0; 4], |m| m.0)
}

fn close(a: [f64; 4], b: [f64; 4]) -> bool {
    a.iter().zip(b).all(|(x, y)| (x - y).abs() < 1e-9)
}

fn one_error(text: &str) -> (usize, usize, String) {
    let p = parse(text);
    assert_eq!(p.errors.len(), 1, "{text:?}: {:?}", p.errors);
    let e = &p.errors[0];
    (e.line, e.col, e.msg.clone())
}

#[test]
fn g0_and_g1_move_and_bare_coordinates_continue_the_last_motion_mode() {
    let p = parse("G1 X10 Y5 F600\nX20\nG0 Z3\nY7\n");
    let m = moves(&p);
    assert_eq!(m.len(), 4);
    assert!(close(m[1].0, [20.0, 5.0, 0.0, 0.0]) && m[1].1 == 600.0);
    assert!(m[3].1.is_infinite(), "Y7 continues G0, a rapid");
    assert!(close(ends(&p), [20.0, 7.0, 3.0, 0.0]));
}

#[test]
fn numbers_may_be_written_every_way_slicers_write_them_with_or_without_spaces() {
    let p = parse("g1x5.y.5z-.25e+1f100\nG1 X 2 Y-3\n");
    assert!(p.errors.is_empty(), "{:?}", p.errors);
    let m = moves(&p);
    assert!(close(m[0].0, [5.0, 0.5, -0.25, 1.0]));
    assert!(close(m[1].0, [2.0, -3.0, -0.25, 1.0]));
}

#[test]
fn a_number_glued_to_an_e_in_a_spaced_line_is_refused_as_an_ambiguous_exponent() {
    // Marlin would read X1000, paw's compact-line rule X1 E3: neither guess is safe.
    let (line, col, msg) = one_error("G1 X1e3 F100\n");
    assert_eq!((line, col), (1, 4));
    assert!(msg.contains("exponent"), "{msg}");
    let (_, col, _) = one_error("G1 Y2 X-1.5E+2 F100\n");
    assert_eq!(col, 7);
    // With a space it is an E word, as written.
    let p = parse("G1 X1 E3 F100\n");
    assert!(p.errors.is_empty() && close(moves(&p)[0].0, [1.0, 0.0, 0.0, 3.0]));
}

#[test]
fn comments_line_numbers_and_checksums_are_understood() {
    let line = "N3 G1 X1 F100";
    let sum = line.bytes().fold(0u8, |a, b| a ^ b);
    let p = parse(&format!(
        "(setup) G21 ; mm\nG1 (mid-line) X4 F50 ; end\n{line}*{sum}\n"
    ));
    assert!(p.errors.is_empty(), "{:?}", p.errors);
    assert!(close(ends(&p), [1.0, 0.0, 0.0, 0.0]));
    let (l, c, msg) = one_error("G1 X1 F100*7\n");
    assert_eq!((l, c), (1, 11));
    assert!(msg.contains("checksum"), "{msg}");
}

#[test]
fn inches_relative_moves_and_relative_extrusion_follow_their_modes() {
    let p = parse("G20 G91 G1 X1 F10\nG21 X1\nG90 M83 G1 E2\nE2\nM82 E1\n");
    let m = moves(&p);
    assert!(close(m[0].0, [25.4, 0.0, 0.0, 0.0]));
    assert!((m[0].1 - 254.0).abs() < 1e-9, "inch feed is converted");
    assert!(close(m[1].0, [26.4, 0.0, 0.0, 0.0]));
    assert!(
        close(m[3].0, [26.4, 0.0, 0.0, 4.0]),
        "M83: E is relative even under G90"
    );
    assert!(close(m[4].0, [26.4, 0.0, 0.0, 1.0]), "M82: absolute again");
}

#[test]
fn g92_sets_the_position_without_moving_and_g28_returns_to_machine_zero() {
    let p = parse("G1 X10 Y10 F100\nG92 X0 Y0\nG1 X5\nG28 X\nG28\n");
    let m = moves(&p);
    assert!(
        close(m[1].0, [15.0, 10.0, 0.0, 0.0]),
        "X5 after G92 X0 at 10 is machine 15"
    );
    assert!(
        close(m[2].0, [0.0, 10.0, 0.0, 0.0]),
        "G28 X: X to machine zero"
    );
    assert!(close(m[3].0, [0.0, 0.0, 0.0, 0.0]));
}

#[test]
fn an_arc_by_offsets_ends_on_its_end_point_with_chords_within_tolerance() {
    let p = parse("G1 X10 Y0 F600\nG3 X0 Y10 I-10 J0\n");
    let m = moves(&p);
    assert!(close(ends(&p), [0.0, 10.0, 0.0, 0.0]));
    // Every chord end lies on the radius-10 circle about the origin, counter-clockwise.
    for (pt, _) in &m[1..] {
        assert!((pt[0].hypot(pt[1]) - 10.0).abs() < 1e-9);
    }
    let max_angle = m[1..]
        .windows(2)
        .map(|w| (w[1].0[1].atan2(w[1].0[0]) - w[0].0[1].atan2(w[0].0[0])).abs())
        .fold(0.0, f64::max);
    // Sagitta r(1 − cos θ/2) within the 0.01 mm tolerance.
    assert!(10.0 * (1.0 - (max_angle / 2.0).cos()) <= 0.01 + 1e-12);
}

#[test]
fn an_arc_by_radius_takes_the_short_way_for_positive_r_and_the_long_way_for_negative() {
    let short = parse("G1 X0 Y0 F600\nG2 X10 Y0 R5\n");
    let long = parse("G1 X0 Y0 F600\nG2 X10 Y0 R-7\n");
    assert!(
        moves(&short).iter().all(|m| m.0[1] >= -1e-9),
        "CW half circle over the top"
    );
    assert!(moves(&long).len() > moves(&short).len());
    let (_, _, msg) = one_error("G1 X0 Y0 F600\nG2 X10 Y0 R2\n");
    assert!(msg.contains("too small"), "{msg}");
}

#[test]
fn a_full_circle_and_a_helix_in_the_other_planes_are_linearised() {
    let p = parse("G1 X5 Y0 Z0 F600\nG2 X5 Y0 I-5 J0 Z2\n");
    assert!(close(ends(&p), [5.0, 0.0, 2.0, 0.0]));
    assert!(moves(&p).len() > 50, "a full circle, helical");
    let zx = parse("G18 G1 X5 Z0 F600\nG3 X0 Z5 I-5 K0\n");
    assert!(close(ends(&zx), [0.0, 0.0, 5.0, 0.0]));
    let yz = parse("G19 G1 Y5 Z0 F600\nG3 Y0 Z5 J-5 K0\n");
    assert!(close(ends(&yz), [0.0, 0.0, 5.0, 0.0]));
}

#[test]
fn dwell_takes_milliseconds_with_p_and_seconds_with_s() {
    let p = parse("G4 P250\nG4 S1.5\n");
    assert_eq!(p.ops, [Op::Dwell(0.25), Op::Dwell(1.5)]);
}

#[test]
fn machine_codes_become_operations() {
    let p = parse("M17\nM92 X160\nM350 X32\nM203 X100\nM204 S500\nM870 P0.2\nG1 X1 F100\nM114\nM400\nM18\nM84\nM112\n");
    assert!(p.errors.is_empty(), "{:?}", p.errors);
    let kinds: Vec<&str> = p
        .ops
        .iter()
        .map(|o| match o {
            Op::Motors(true) => "on",
            Op::Motors(false) => "off",
            Op::Configure(_) => "cfg",
            Op::Move(_) => "move",
            Op::Report(_) => "report",
            Op::Wait => "wait",
            Op::EmergencyStop => "estop",
            Op::Dwell(_) => "dwell",
            Op::Tool { .. } => "tool",
            Op::Home(_) => "home",
            Op::Probe { .. } => "probe",
            Op::Pause { .. } => "pause",
            Op::FeedOverride(_) => "override",
        })
        .collect();
    assert_eq!(
        kinds,
        ["on", "cfg", "cfg", "cfg", "cfg", "move", "report", "wait", "off", "off", "estop"]
    );
    let Op::Configure(last) = &p.ops[4] else {
        panic!()
    };
    assert_eq!(last.axes[0].microstep, 32);
    assert!(
        (last.axes[0].steps_per_mm - 320.0).abs() < 1e-12,
        "M92 X160 at 1/16 is 10 full steps/mm: 320 steps/mm once M350 X32 doubles the microsteps"
    );
    assert_eq!(last.axes[0].max_feed, 6000.0, "M203 is mm/s");
    assert_eq!(last.axes[1].max_accel, 500.0);
    let Op::Move(m) = &p.ops[5] else { panic!() };
    assert_eq!(m.ramp, 0.2);
}

#[test]
fn m2_and_m30_end_the_program() {
    let p = parse("G1 X1 F100\nM30\nG1 X2\n");
    assert!(close(ends(&p), [1.0, 0.0, 0.0, 0.0]));
    assert!(p.errors.is_empty());
}

#[test]
fn codes_for_other_hardware_are_skipped_with_a_warning() {
    let p = parse("M104 S200\nM109 S200\nM140 S60\nT1\nM6\nG29\n");
    assert!(p.errors.is_empty(), "{:?}", p.errors);
    assert_eq!(p.warnings.len(), 6);
    assert!(p.ops.is_empty());
}

#[test]
fn spindle_coolant_and_fan_codes_become_tool_outputs_in_order() {
    use paw_hal::Tool;
    let p = parse("M106 S255\nM107\nM3 S500\nS1000\nM5\nM8\nM9\nS250\nM4 S500\n");
    assert!(
        p.errors.is_empty() && p.warnings.is_empty(),
        "{:?} {:?}",
        p.errors,
        p.warnings
    );
    let tools: Vec<(Tool, u16, bool)> = p
        .ops
        .iter()
        .map(|o| match o {
            Op::Tool { tool, value, laser } => (*tool, *value, *laser),
            other => panic!("{other:?}"),
        })
        .collect();
    assert_eq!(
        tools,
        [
            (Tool::Fan, 65_535, false),
            (Tool::Fan, 0, false),
            (Tool::Spindle, 32_768, false), // S500 of max_s 1000
            (Tool::Spindle, 65_535, false), // a new S while the spindle runs
            (Tool::Spindle, 0, false),
            (Tool::CoolantFlood, 1, false),
            (Tool::CoolantMist, 0, false),
            (Tool::CoolantFlood, 0, false),
            // S250 with the spindle off only sets the speed; M4 S500 is laser mode at half.
            (Tool::Spindle, 32_768, true),
        ]
    );
}

#[test]
fn errors_name_the_line_and_column() {
    let cases = [
        ("G1 X1 F100\n  G1 O5\n", 2, 6, "unknown word"),
        ("G1 X1 F100\n  G1 X2 Q5\n", 2, 9, "read only by G83"),
        ("G7\n", 1, 1, "unknown code G7"),
        ("M999\n", 1, 1, "unknown code M999"),
        ("G1 X F100\n", 1, 4, "has no number"),
        ("G1 X1..2 F100\n", 1, 4, "not a number"),
        ("G41 D1\n", 1, 1, "cutter radius compensation"),
        ("G1 A5 F100\n", 1, 4, "axis A"),
        ("G1 X1\n", 1, 1, "without a feed"),
        ("G1 X1 F0\n", 1, 7, "greater than zero"),
        ("X5\n", 1, 1, "without a motion mode"),
        ("G1 (oops X1 F1\n", 1, 4, "never closed"),
        ("G2 X10 Y0 I3 J0 F100\n", 1, 1, "not on the circle"),
        ("M350 X3\n", 1, 6, "microstep"),
        ("G1 X1 X2 F100\n", 1, 7, "twice"),
        ("G59.4\n", 1, 1, "unknown code G59.4"),
        ("G4\n", 1, 1, "G4 needs"),
    ];
    for (text, line, col, what) in cases {
        let (l, c, msg) = one_error(text);
        assert_eq!((l, c), (line, col), "{text:?}: {msg}");
        assert!(msg.contains(what), "{text:?}: {msg}");
    }
}

#[test]
fn soft_limits_apply_only_when_configured() {
    assert!(parse("G1 X500 F100\n").errors.is_empty());
    let mut cfg = MachineConfig::default();
    cfg.axes[0].soft_limits = Some((0.0, 200.0));
    let p = parse_program("t.gcode", "G1 X500 F100\n", &cfg);
    assert!(p.errors[0].msg.contains("soft limits"), "{:?}", p.errors);
}

#[test]
fn a_bad_line_changes_no_state() {
    let p = parse("G1 X1 F100\nG91 G1 X1 Q1\nG1 X2\n");
    assert_eq!(p.errors.len(), 1);
    // G91 on the bad line did not stick: X2 is absolute.
    assert!(close(ends(&p), [2.0, 0.0, 0.0, 0.0]));
}

#[test]
fn every_shipped_example_parses_without_errors() {
    for name in ["weld", "square", "polyline", "print"] {
        let path = format!("{}/../../examples/{name}.gcode", env!("CARGO_MANIFEST_DIR"));
        let text = std::fs::read_to_string(&path).unwrap();
        let p = parse_program(&path, &text, &MachineConfig::default());
        assert!(p.errors.is_empty(), "{name}: {:?}", p.errors);
    }
}

/// The planned moves of a job, in order.
fn planned(steps: &[paw_gcode::Step]) -> Vec<paw_gcode::lookahead::Planned> {
    steps
        .iter()
        .filter_map(|s| match s {
            paw_gcode::Step::Send(_, Some(p)) => Some(*p),
            _ => None,
        })
        .collect()
}

#[test]
fn the_streamers_window_plans_no_faster_than_the_whole_file_and_joins_every_move_to_the_next() {
    let mut text = String::from("G1 F6000\n");
    let mut seed = 7u64;
    for _ in 0..400 {
        seed = seed
            .wrapping_mul(6364136223846793005)
            .wrapping_add(1442695040888963407);
        let x = (seed >> 33) % 1000;
        let y = (seed >> 13) % 1000;
        text += &format!("G1 X{:.2} Y{:.2}\n", x as f64 / 10.0, y as f64 / 10.0);
    }
    let cfg = MachineConfig::default();
    let prog = parse(&text);
    let whole = planned(&paw_gcode::job::build(&prog, &cfg, 40_000).steps);
    let mut s = paw_gcode::Streamer::new(&cfg, 40_000, 8);
    for (op, &line) in prog.ops.iter().zip(&prog.lines) {
        s.push(op, line);
    }
    s.flush();
    let mut steps = Vec::new();
    while let Some((step, _)) = s.pop() {
        steps.push(step);
    }
    let win = planned(&steps);
    assert_eq!(win.len(), whole.len());
    for (i, (w, f)) in win.iter().zip(&whole).enumerate() {
        assert!(
            w.entry <= f.entry + 1e-9 && w.exit <= f.exit + 1e-9,
            "move {i}"
        );
        assert!(
            w.profile().is_some(),
            "move {i} is feasible at its planned speeds"
        );
    }
    for (i, pair) in win.windows(2).enumerate() {
        assert!(
            (pair[0].exit - pair[1].entry).abs() < 1e-9,
            "junction {i}: no speed jump"
        );
    }
    assert_eq!(win.last().unwrap().exit, 0.0, "the last move ends at rest");
    // Most junctions are as fast as with the whole file in view.
    let same = win
        .iter()
        .zip(&whole)
        .filter(|(w, f)| (w.exit - f.exit).abs() < 1e-9);
    assert!(same.count() * 10 >= whole.len() * 9);
}

#[test]
fn a_move_longer_than_the_boards_twelve_hours_is_refused_and_one_just_within_runs() {
    // X, Y and Z 1 000 mm each: a path of 1 732 mm. At 1 mm/min it takes 103 923 s.
    let (line, col, msg) = one_error("G1 X1000 Y1000 Z1000 F1");
    assert_eq!((line, col), (1, 22), "{msg}"); // the F word
    assert!(
        msg.contains("takes 103923 s") && msg.contains("(12 h)"),
        "{msg}"
    );
    // At 3 mm/min 34 641 s: within, though the sum of the axes' distances (3 000 mm) at that
    // feed would not be — the quick bound only ever lets a move through, never refuses one.
    let p = parse("G1 X1000 Y1000 Z1000 F3");
    assert!(p.errors.is_empty(), "{:?}", p.errors);
    assert_eq!(moves(&p).len(), 1);
}
