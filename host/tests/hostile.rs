//! Hostile input, as an attacker would give it: every case gets a clear error with its place
//! (or the right result) and an exit code, never a panic, a hang, unbounded memory, or motion.

mod common;

use std::path::PathBuf;
use std::time::{Duration, Instant};

use common::paw;
use paw_gcode::{parse_bytes, parse_program, MachineConfig, Op, Program};

fn parse(text: &str) -> Program {
    parse_program("t.gcode", text, &MachineConfig::default())
}

fn tmp(name: &str) -> PathBuf {
    std::env::temp_dir().join(format!("paw-hostile-{}-{name}", std::process::id()))
}

/// Writes `text` to a temporary file and runs `paw ARGS… FILE`.
fn paw_on(name: &str, text: &[u8], args: &[&str]) -> std::process::Output {
    let f = tmp(name);
    std::fs::write(&f, text).unwrap();
    let mut all: Vec<&str> = args.to_vec();
    let path = f.display().to_string();
    all.push(&path);
    paw(&all)
}

fn stderr(o: &std::process::Output) -> String {
    String::from_utf8_lossy(&o.stderr).into_owned()
}

#[test]
fn an_arc_with_a_radius_below_a_micrometre_is_an_error_not_a_panic() {
    for text in [
        "G2 X0 Y0 I0.0000005 J0 F100\n",
        "G20\nG2 X0 Y0 I0.00000002 J0 F100\n",
    ] {
        let p = parse(text);
        assert_eq!(p.errors.len(), 1, "{:?}", p.errors);
        assert!(p.errors[0].msg.contains("radius"), "{}", p.errors[0]);
    }
    let o = paw_on(
        "tiny-arc.gcode",
        b"G2 X0 Y0 I0.0000005 J0 F100\n",
        &["check", "--lenient-not-a-flag"],
    );
    assert_eq!(
        o.status.code(),
        Some(2),
        "clap refuses the unknown flag: no panic path"
    );
    let o = paw_on(
        "tiny-arc.gcode",
        b"G2 X0 Y0 I0.0000005 J0 F100\n",
        &["check"],
    );
    assert_eq!(o.status.code(), Some(1), "{}", stderr(&o));
}

#[test]
fn huge_arcs_are_refused_by_their_chord_count_before_any_is_made() {
    let text = "G2 X0 Y0 I1000000000 J0 F6000\n".repeat(200);
    let start = Instant::now();
    let p = parse(&text);
    assert_eq!(p.errors.len(), 200);
    assert!(p.errors[0].msg.contains("chords"), "{}", p.errors[0]);
    assert!(p.ops.is_empty());
    assert!(
        start.elapsed() < Duration::from_secs(20),
        "no 9 GB of chords"
    );
}

#[test]
fn far_targets_tiny_feeds_and_endless_dwells_are_errors_with_their_column() {
    let cases: [(&str, usize, &str); 5] = [
        ("G0 X3000000\n", 4, "beyond"),
        ("G1 X1 F0.0000001\n", 7, "feed"),
        ("G4 P4294967296000\n", 4, "dwell"),
        ("M92 X0.001\n", 5, "steps_per_mm"),
        ("M203 X0.001\n", 6, "max_feed"),
    ];
    for (text, col, what) in cases {
        let p = parse(text);
        assert_eq!(p.errors.len(), 1, "{text:?}: {:?}", p.errors);
        assert_eq!(p.errors[0].col, col, "{text:?}: {}", p.errors[0]);
        assert!(p.errors[0].msg.contains(what), "{text:?}: {}", p.errors[0]);
    }
}

#[test]
fn paw_check_runs_the_boards_rules_so_what_it_passes_the_board_takes() {
    // 1/256 on the simulated board's A4988s: the board would refuse it; check says so first.
    let o = paw_on("m350.gcode", b"G1 X1 F100\nM350 Z256\nG1 X2\n", &["check"]);
    let err = stderr(&o);
    assert_eq!(o.status.code(), Some(1), "{err}");
    assert!(
        err.contains(":2:6:") && err.contains("256 is not a divisor the a4988 driver can select"),
        "{err}"
    );
    let cfg = tmp("tiny-steps.toml");
    std::fs::write(&cfg, "[axis.x]\nsteps_per_mm = 0.00001\n").unwrap();
    let o = paw_on(
        "plain.gcode",
        b"G1 X1 F100\n",
        &["check", "--config", cfg.to_str().unwrap()],
    );
    assert_eq!(o.status.code(), Some(2), "{}", stderr(&o));
    assert!(stderr(&o).contains("axis.x.steps_per_mm"), "{}", stderr(&o));
}

#[test]
fn a_star_inside_a_comment_is_not_a_checksum() {
    let p = parse("G1 X1 F100 (part*2)\n");
    assert!(p.errors.is_empty(), "{:?}", p.errors);
    assert_eq!(p.ops.len(), 1);
}

#[test]
fn g4_with_s_dwells_in_seconds_without_a_spindle_warning() {
    let p = parse("G4 S2\n");
    assert!(p.warnings.is_empty(), "{:?}", p.warnings);
    assert!(matches!(p.ops[..], [Op::Dwell(s)] if s == 2.0));
}

#[test]
fn cr_only_line_ends_separate_lines() {
    let p = parse("G1 X10 F6000\rY10\r");
    assert!(p.errors.is_empty(), "{:?}", p.errors);
    assert_eq!(p.ops.len(), 2, "two moves, not one diagonal");
    assert_eq!(p.lines, [1, 2]);
}

#[test]
fn invalid_utf8_is_an_error_at_its_line_and_column() {
    let p = parse_bytes(
        "t.gcode",
        b"G1 X1 F100\nG1 X\xff2\n",
        &MachineConfig::default(),
    );
    assert_eq!(p.errors.len(), 1);
    assert_eq!(
        (p.errors[0].line, p.errors[0].col),
        (2, 5),
        "{}",
        p.errors[0]
    );
    assert!(p.errors[0].msg.contains("UTF-8"));
}

#[test]
fn soft_limit_errors_point_at_the_axis_word() {
    let mut cfg = MachineConfig::default();
    cfg.axes[1].soft_limits = Some((0.0, 200.0));
    let p = parse_program("t.gcode", "G1 X5 Y500 F100\n", &cfg);
    assert_eq!(p.errors[0].col, 7, "{}", p.errors[0]);
}

#[test]
fn control_bytes_are_escaped_and_long_words_cut_in_error_messages() {
    let p = parse("G1 X1\0 F100\n");
    assert!(p.errors[0].msg.contains("\\u{0}"), "{}", p.errors[0].msg);
    let long = format!("G1 X{}.1.1 F100\n", "9".repeat(1_000_000));
    let p = parse(&long);
    assert!(
        p.errors[0].msg.len() < 200,
        "{} bytes",
        p.errors[0].msg.len()
    );
}

#[test]
fn a_megabyte_line_lexes_in_linear_time() {
    // Quadratic lexing took 24 s for 1 MB; linear takes milliseconds. The bound is loose on
    // purpose: it fails only for the quadratic algorithm.
    let line = format!("G1 X1 F100 {}\n", "(c)".repeat(350_000));
    let start = Instant::now();
    let p = parse(&line);
    assert!(p.errors.is_empty());
    assert!(
        start.elapsed() < Duration::from_secs(5),
        "{:?}",
        start.elapsed()
    );
}

#[test]
fn plan_arguments_that_would_take_unbounded_memory_are_usage_errors() {
    for line in [
        "plan lspb --from 0 --to 1 --duration 1 --blend 0.2 --rate 1e9",
        "plan lspb --from 0 --to 1 --duration 1e12 --blend 0.2",
        "plan cubic --t0 -1e300 --t1 1e300 --from 0 --to 1",
        "plan lspb --from 0 --to 1 --velocity 1 --accel 1e-300",
    ] {
        let args: Vec<&str> = line.split_whitespace().collect();
        let o = paw(&args);
        let err = stderr(&o);
        assert_eq!(o.status.code(), Some(2), "{line}: {err}");
        assert!(
            err.contains("samples") || err.contains("finite"),
            "{line}: {err}"
        );
        assert!(err.len() < 300, "no 300-digit numbers: {err}");
    }
}

#[test]
fn negative_times_after_at_are_read_as_times() {
    let o = paw(&[
        "plan", "cubic", "--t0", "0", "--t1", "1", "--from", "0", "--to", "1", "--at", "-1,0.5",
    ]);
    assert!(o.status.success(), "{}", stderr(&o));
    assert_eq!(String::from_utf8_lossy(&o.stdout).lines().count(), 3);
}

#[test]
fn a_field_goal_inside_an_obstacle_or_beyond_what_f64_computes_is_a_usage_error() {
    let rest = "start = [0.0, 0.0]\nzeta = 1.0\nd_star = 2.0\neta = 1.0\nrho0 = 1.0\n\
                tolerance = 0.01\nstep = 0.01\nmax_iterations = 1000\n\
                [[obstacle]]\ncenter = [5.0, 0.0]\nradius = 1.0\n";
    for (goal, what) in [
        ("[5.0, 0.5]", "goal is inside obstacle 1"),
        ("[1e300, 1e300]", "goal coordinate 1e300 is beyond"),
    ] {
        let o = paw_on(
            "field-goal.toml",
            format!("goal = {goal}\n{rest}").as_bytes(),
            &["plan", "field"],
        );
        assert_eq!(o.status.code(), Some(2), "{goal}: {}", stderr(&o));
        assert!(stderr(&o).contains(what), "{goal}: {}", stderr(&o));
        assert!(!stderr(&o).contains("local minimum"), "{}", stderr(&o));
    }
}

#[test]
fn field_files_that_would_run_forever_or_start_inside_an_obstacle_are_usage_errors() {
    let base =
        "goal = [10.0, 0.0]\nzeta = 1.0\nd_star = 2.0\neta = 1.0\nrho0 = 1.0\ntolerance = 0.01\n";
    let obstacle = "[[obstacle]]\ncenter = [5.0, 0.0]\nradius = 1.0\n";
    for (extra, what) in [
        (
            "start = [0.0, 0.0]\nstep = 1e-9\nmax_iterations = 1000000000000\n",
            "max_iterations",
        ),
        (
            "start = [5.0, 0.5]\nstep = 0.01\nmax_iterations = 1000\n",
            "inside obstacle",
        ),
        (
            "start = [nan, 0.0]\nstep = 0.01\nmax_iterations = 1000\n",
            "finite",
        ),
    ] {
        let o = paw_on(
            "field.toml",
            format!("{base}{extra}{obstacle}").as_bytes(),
            &["plan", "field"],
        );
        assert_eq!(o.status.code(), Some(2), "{extra}: {}", stderr(&o));
        assert!(stderr(&o).contains(what), "{extra}: {}", stderr(&o));
    }
}

#[test]
fn sim_seconds_that_are_not_a_time_are_usage_errors() {
    for s in ["nan", "inf", "1e300", "-1"] {
        let o = paw(&["sim", "--bootloader", "--seconds", s]);
        assert_eq!(o.status.code(), Some(2), "{s}: {}", stderr(&o));
    }
}

#[test]
fn an_unwritable_report_path_is_refused_before_the_machine_moves() {
    let o = paw_on(
        "ok.gcode",
        b"G1 X1 F100\n",
        &["send", "--quiet", "--report", "/nonexistent-folder/r.json"],
    );
    let err = stderr(&o);
    assert_eq!(o.status.code(), Some(2), "{err}");
    assert!(
        err.contains("--report") && !err.contains("streaming"),
        "{err}"
    );
}

#[test]
fn an_arm_keypoint_with_an_absurd_velocity_is_a_usage_error() {
    let arm = format!("{}/../examples/arm-line.toml", env!("CARGO_MANIFEST_DIR"));
    let text = std::fs::read_to_string(arm).unwrap().replacen(
        "velocity = [100.0, 0.0, 0.0]",
        "velocity = [1e300, 0.0, 0.0]",
        1,
    );
    let o = paw_on("arm.toml", text.as_bytes(), &["plan", "arm"]);
    let err = stderr(&o);
    assert_eq!(o.status.code(), Some(2), "{err}");
    assert!(
        err.contains("keypoint 2") && err.contains("velocity"),
        "{err}"
    );
}
