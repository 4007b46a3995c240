//! Work coordinates, G53, stored positions, tool length offsets, `%`, several codes on a line
//! and the canned cycles, against what Grbl 1.1's and LinuxCNC's documentation give: the
//! machine position (what the board is sent) after every line.

use paw_gcode::{Dialect, Interpreter, MachineConfig, Op};

/// Runs `lines` in `dialect` from machine 0: the machine position after each, or the error.
fn run(dialect: Dialect, cfg: &MachineConfig, text: &str) -> Result<Vec<[f64; 4]>, String> {
    let mut it = Interpreter::new("t.nc", cfg, [0.0; 4]);
    it.set_dialect(dialect);
    let mut out = Vec::new();
    for (i, l) in text.lines().enumerate() {
        it.line(i + 1, Ok(l)).map_err(|e| e.to_string())?;
        out.push(it.machine_position());
    }
    Ok(out)
}

fn after(dialect: Dialect, text: &str) -> [f64; 4] {
    *run(dialect, &MachineConfig::default(), text)
        .unwrap()
        .last()
        .unwrap()
}

fn error(text: &str) -> String {
    run(Dialect::Grbl, &MachineConfig::default(), text).unwrap_err()
}

fn ops(text: &str) -> Vec<Op> {
    let p = paw_gcode::parse_program("t.nc", text, &MachineConfig::default());
    assert!(p.errors.is_empty(), "{:?}", p.errors);
    p.ops
}

/// The moves' ends and whether each is a rapid.
fn moves(text: &str) -> Vec<([f64; 3], bool)> {
    ops(text)
        .iter()
        .filter_map(|o| match o {
            Op::Move(m) => Some(([m.to[0], m.to[1], m.to[2]], m.rapid)),
            _ => None,
        })
        .collect()
}

fn near(a: [f64; 4], b: [f64; 4]) -> bool {
    a.iter().zip(b).all(|(x, y)| (x - y).abs() < 1e-9)
}

#[test]
fn g10_l2_sets_a_systems_origin_and_selecting_it_moves_the_work_origin_not_the_machine() {
    let p = run(
        Dialect::Grbl,
        &MachineConfig::default(),
        "G10 L2 P2 X10 Y20 Z-5\nG55\nG0 X0 Y0 Z0\nG0 X1\nG54 X1",
    )
    .unwrap();
    assert_eq!(p[1], [0.0; 4], "selecting G55 moves nothing");
    assert!(near(p[2], [10.0, 20.0, -5.0, 0.0]), "{:?}", p[2]);
    assert!(near(p[3], [11.0, 20.0, -5.0, 0.0]));
    assert!(
        near(p[4], [1.0, 20.0, -5.0, 0.0]),
        "back in G54: {:?}",
        p[4]
    );
}

#[test]
fn g10_l20_makes_the_current_position_read_the_given_value_p0_being_the_active_system() {
    // cncjs' and UGS' "zero X/Y" buttons.
    let text = "G0 X30 Y40 Z-2\nG10 L20 P1 X0 Y0\nG0 X5 Y5\nG56\nG10 L20 P0 Z1\nG0 Z0";
    let p = run(Dialect::Grbl, &MachineConfig::default(), text).unwrap();
    assert!(near(p[2], [35.0, 45.0, -2.0, 0.0]), "{:?}", p[2]);
    // G56's Z origin was set at machine Z −2 reading 1: Z0 is machine −3.
    assert!(near(p[5], [35.0, 45.0, -3.0, 0.0]), "{:?}", p[5]);
    let mut it = Interpreter::new("t", &MachineConfig::default(), [0.0; 4]);
    for (i, l) in text.lines().enumerate() {
        it.line(i + 1, Ok(l)).unwrap();
    }
    let o = it.offsets();
    assert_eq!(o.stored.systems[0], [30.0, 40.0, 0.0]);
    assert_eq!(o.stored.systems[2], [0.0, 0.0, -3.0]);
    assert_eq!(o.active_name(), "G56");
}

#[test]
fn g92_adds_to_the_system_and_g92_1_g92_2_g92_3_clear_suspend_and_restore_it() {
    let text = "G10 L2 P1 X100\nG0 X10\nG92 X0\nG0 X1\nG92.2\nG0 X1\nG92.3\nG0 X2\nG92.1\nG0 X3";
    let p = run(Dialect::Grbl, &MachineConfig::default(), text).unwrap();
    assert!(near(p[1], [110.0, 0.0, 0.0, 0.0]));
    assert!(
        near(p[3], [111.0, 0.0, 0.0, 0.0]),
        "G92 X0 at 110: X1 is 111"
    );
    assert!(near(p[5], [101.0, 0.0, 0.0, 0.0]), "suspended: G54 only");
    assert!(near(p[7], [112.0, 0.0, 0.0, 0.0]), "restored");
    assert!(near(p[9], [103.0, 0.0, 0.0, 0.0]), "cleared");
}

#[test]
fn g53_moves_in_machine_coordinates_for_its_one_line_whatever_the_distance_mode() {
    let text = "G10 L2 P1 X5 Y5 Z-10\nG0 X0 Y0 Z0\nG91\nG53 G0 Z-1\nX1";
    let p = run(Dialect::Grbl, &MachineConfig::default(), text).unwrap();
    assert!(near(p[3], [5.0, 5.0, -1.0, 0.0]), "{:?}", p[3]);
    assert!(
        near(p[4], [6.0, 5.0, -1.0, 0.0]),
        "G91 again after: {:?}",
        p[4]
    );
    assert!(error("G53 G2 X1 I1").contains("G53 needs G0 or G1"));
}

#[test]
fn grbl_g28_and_g30_go_to_their_stored_positions_through_the_intermediate_point() {
    let text = "G0 X10 Y20 Z-3\nG28.1\nG0 X50 Y50 Z-1\nG30.1\nG0 X0 Y0 Z0\nG28 Z5\nG28";
    let cfg = MachineConfig::default();
    let mut it = Interpreter::new("t", &cfg, [0.0; 4]);
    it.set_dialect(Dialect::Grbl);
    let mut last = Vec::new();
    for (i, l) in text.lines().enumerate() {
        let (ops, _) = it.line(i + 1, Ok(l)).unwrap();
        last = ops;
    }
    assert!(near(it.machine_position(), [10.0, 20.0, -3.0, 0.0]));
    assert!(last.iter().all(|o| matches!(o, Op::Move(m) if m.rapid)));
    // `G28 Z5`: to Z5, then only Z to the stored −3; X and Y stay.
    let p = run(Dialect::Grbl, &cfg, text).unwrap();
    assert!(near(p[5], [0.0, 0.0, -3.0, 0.0]), "{:?}", p[5]);
    assert_eq!(it.offsets().stored.g30, [50.0, 50.0, -1.0]);
    // G30 goes to the G30.1 position in paw's dialect too; G28 stays homing there.
    assert!(near(
        after(Dialect::Paw, "G0 X7 Y8\nG30.1\nG0 X0 Y0\nG30"),
        [7.0, 8.0, 0.0, 0.0]
    ));
    assert!(near(after(Dialect::Paw, "G0 X7\nG28.1\nG28"), [0.0; 4]));
    assert!(error("G28.1 X1").contains("takes no axis words"));
}

#[test]
fn g43_1_offsets_z_by_the_tool_length_until_g49() {
    let p = run(
        Dialect::Grbl,
        &MachineConfig::default(),
        "G43.1 Z2.5\nG0 Z0\nG49\nG0 Z0",
    )
    .unwrap();
    assert!(near(p[1], [0.0, 0.0, 2.5, 0.0]));
    assert!(near(p[3], [0.0; 4]));
    assert!(error("G43.1 X1").contains("Z only"));
    assert!(error("G43.1").contains("needs Z"));
}

#[test]
fn soft_limits_stay_in_machine_coordinates() {
    let mut cfg = MachineConfig::default();
    cfg.axes[0].soft_limits = Some((0.0, 100.0));
    let e = run(Dialect::Grbl, &cfg, "G10 L2 P1 X90\nG0 X20").unwrap_err();
    assert!(e.contains("X 110.000 is outside the soft limits"), "{e}");
    assert!(run(Dialect::Grbl, &cfg, "G10 L2 P1 X90\nG0 X10").is_ok());
}

#[test]
fn the_stored_offsets_of_the_config_are_in_force_from_the_first_line() {
    let mut cfg = MachineConfig::default();
    cfg.offsets.systems[0] = [1.0, 2.0, 3.0];
    assert!(near(
        *run(Dialect::Paw, &cfg, "G0 X0 Y0 Z0")
            .unwrap()
            .last()
            .unwrap(),
        [1.0, 2.0, 3.0, 0.0]
    ));
}

#[test]
fn percent_lines_delimit_the_program_and_what_follows_the_second_is_not_read() {
    let p = paw_gcode::parse_program(
        "t.nc",
        "%\nG0 X1\n%\nthis is not G-code\n",
        &MachineConfig::default(),
    );
    assert!(p.errors.is_empty(), "{:?}", p.errors);
    assert_eq!(p.ops.len(), 1);
}

#[test]
fn codes_of_different_groups_on_one_line_run_in_rs274_order() {
    let o = ops("M3 S1000\nG17 G20 G90 G94 G54 M0 M5 M9\nG21 G1 X10 F100 M0\n");
    let kinds: Vec<&str> = o
        .iter()
        .map(|op| match op {
            Op::Tool { tool, .. } => match tool {
                paw_hal::Tool::Spindle => "spindle",
                _ => "coolant",
            },
            Op::Pause { .. } => "pause",
            Op::Move(_) => "move",
            _ => "other",
        })
        .collect();
    // Spindle and coolant before the stop; a motion before the stop on its line.
    assert_eq!(
        kinds,
        ["spindle", "spindle", "coolant", "coolant", "pause", "move", "pause"]
    );
}

#[test]
fn an_arc_with_both_r_and_ijk_and_two_planes_on_a_line_are_refused() {
    assert!(error("G2 X10 Y0 R5 I5 F100").contains("R or I/J/K, not both"));
    assert!(error("G17 G18").contains("G17 and G18"));
    assert!(error("G1 G92 X0 F100").contains("both use the line's axis words"));
}

#[test]
fn a_g81_hole_is_rapid_to_r_feed_to_z_and_rapid_back_to_the_start_height_under_g98() {
    let m = moves("G0 Z5\nG98 G81 X10 Y10 Z-2 R1 F100\nX20\nG80\nG0 X0\n");
    assert_eq!(
        m,
        [
            ([0.0, 0.0, 5.0], true),
            ([10.0, 10.0, 5.0], true),
            ([10.0, 10.0, 1.0], true),
            ([10.0, 10.0, -2.0], false),
            ([10.0, 10.0, 5.0], true),
            ([20.0, 10.0, 5.0], true),
            ([20.0, 10.0, 1.0], true),
            ([20.0, 10.0, -2.0], false),
            ([20.0, 10.0, 5.0], true),
            ([0.0, 10.0, 5.0], true),
        ]
    );
}

#[test]
fn g99_retracts_to_r_and_g82_dwells_at_the_bottom() {
    let o = ops("G0 Z5\nG99 G82 X1 Y1 Z-1 R2 P0.5 F100\n");
    let last = o.iter().rev().find_map(|op| match op {
        Op::Move(m) => Some(m.to[2]),
        _ => None,
    });
    assert_eq!(last, Some(2.0));
    assert!(o.contains(&Op::Dwell(0.5)));
}

#[test]
fn g83_pecks_by_q_rapids_up_to_r_and_back_down_to_just_above_the_last_depth() {
    let m = moves("G0 Z5\nG99 G83 X0 Y0 Z-2 R1 Q1 F100\n");
    let z: Vec<f64> = m.iter().skip(1).map(|(p, _)| p[2]).collect();
    let c = paw_gcode::drill::PECK_CLEARANCE;
    let want = [1.0, 0.0, 1.0, c, -1.0, 1.0, -1.0 + c, -2.0, 1.0];
    assert_eq!(z.len(), want.len(), "{z:?}");
    assert!(
        z.iter().zip(want).all(|(a, b)| (a - b).abs() < 1e-9),
        "{z:?}"
    );
}

#[test]
fn incremental_cycles_repeat_l_times_from_the_last_hole() {
    let m = moves("G0 X0 Y0 Z5\nG91 G99 G81 X10 R-4 Z-3 L3 F100\n");
    let bottoms: Vec<[f64; 3]> = m.iter().filter(|(_, r)| !r).map(|(p, _)| *p).collect();
    assert_eq!(
        bottoms,
        [[10.0, 0.0, -2.0], [20.0, 0.0, -2.0], [30.0, 0.0, -2.0]]
    );
}

#[test]
fn bad_cycles_are_refused_with_what_is_missing() {
    assert!(error("G81 X1 Y1 Z-1 F100").contains("needs Z (the hole's bottom) and R"));
    assert!(error("G81 X1 Z1 R0 F100").contains("above its retract plane"));
    assert!(error("G83 X1 Z-1 R1 F100").contains("G83 needs Q"));
    assert!(error("G81 X1 Z-1 R1 L0 F100").contains("L0 must be a whole number"));
    assert!(error("G18 G81 X1 Z-1 R1 F100").contains("XY plane"));
    assert!(error("G80 X1").contains("G80"));
}

#[test]
fn an_interpreter_started_where_the_board_stands_keeps_that_machine_position_under_offsets() {
    let mut cfg = MachineConfig::default();
    cfg.offsets.systems[0] = [1.0, 2.0, 3.0];
    let it = Interpreter::new("t", &cfg, [5.0, 6.0, 7.0, 0.0]);
    assert_eq!(it.machine_position(), [5.0, 6.0, 7.0, 0.0]);
}

#[test]
fn g93_makes_each_feed_move_take_one_over_f_minutes_and_wants_f_on_every_line() {
    // 30 mm at F2 (1/min): half a minute, so 60 mm/min; a quarter circle of radius 10 at F4.
    let m: Vec<f64> = ops("G93 G1 X30 F2\nG2 X40 Y-10 I0 J-10 F4\nG94 G1 X0 F600\n")
        .iter()
        .filter_map(|o| match o {
            Op::Move(m) => Some(m.feed),
            _ => None,
        })
        .collect();
    assert!((m[0] - 60.0).abs() < 1e-9, "{m:?}");
    let arc_len = 10.0 * std::f64::consts::FRAC_PI_2;
    assert!(m[1..m.len() - 1].iter().all(|f| (f - m[1]).abs() < 1e-9));
    assert!((m[1] - arc_len * 4.0).abs() < 0.01 * m[1], "{m:?}");
    assert_eq!(*m.last().unwrap(), 600.0);
    assert!(error("G93 G1 X1 F2\nG1 X2").contains("needs a feed rate (F) on every"));
    assert!(error("G93 G81 X1 Z-1 R1 F2").contains("inverse time"));
}

#[test]
fn a_motion_code_alone_sets_the_mode_for_the_lines_after_it() {
    assert!(near(
        after(Dialect::Grbl, "G1\nX5 F100"),
        [5.0, 0.0, 0.0, 0.0]
    ));
    assert!(near(
        after(Dialect::Grbl, "G2\nG0 X1"),
        [1.0, 0.0, 0.0, 0.0]
    ));
    // A full circle needs no axis words: its centre is given.
    assert!(ops("G2 I5 F100\n").len() > 10);
}

#[test]
fn a_bare_g92_is_refused_in_grbls_reading_and_zeroes_every_axis_in_paws() {
    assert!(error("G0 X5\nG92").contains("G92 needs axis words"));
    let mut it = Interpreter::new("t", &MachineConfig::default(), [0.0; 4]);
    it.line(1, Ok("G0 X5")).unwrap();
    it.line(2, Ok("G92")).unwrap();
    assert_eq!(it.offsets().g92[0], 5.0);
}

#[test]
fn a_line_that_fails_after_changing_the_configuration_or_the_offsets_changes_neither() {
    let cfg = MachineConfig::default();
    let mut it = Interpreter::new("t.nc", &cfg, [0.0; 4]);
    it.line(1, Ok("G10 L2 P2 X10")).unwrap();
    let (spm, off) = (it.config().axes[0].steps_per_mm, it.offsets());
    // M92 sets X, then refuses Y: X is as before.
    assert!(it.line(2, Ok("M92 X123 Y-1")).is_err());
    assert_eq!(it.config().axes[0].steps_per_mm, spm);
    // G55 selects the system, then the move is refused: still G54.
    assert!(it.line(3, Ok("G55 G1 X1 F-5")).is_err());
    assert_eq!(it.offsets(), off);
    assert_eq!(it.machine_position(), [0.0; 4]);
    // The same lines without the error take effect.
    it.line(4, Ok("M92 X123")).unwrap();
    assert_eq!(it.config().axes[0].steps_per_mm, 123.0);
    it.line(5, Ok("G55 G1 X1 F100")).unwrap();
    assert_eq!(it.machine_position()[0], 11.0);
}
