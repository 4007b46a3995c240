//! `paw send` and `paw check` end to end: every example streams over a pseudo-terminal and the
//! board's final position and trace checksum equal the host's own simulation of the file.

mod common;

use std::path::Path;

use common::{load_program, paw, Sim};

use paw_gcode::job;
use paw_gcode::MachineConfig;
use paw_host::{simulate, SIM_TICK_HZ};

fn example(name: &str) -> String {
    format!("{}/../examples/{name}.gcode", env!("CARGO_MANIFEST_DIR"))
}

fn tmp(name: &str) -> String {
    std::env::temp_dir()
        .join(format!("paw-send-{}-{name}", std::process::id()))
        .display()
        .to_string()
}

/// (final steps, trace checksum) the host's own simulation gives for a file.
fn expected(file: &str) -> ([i64; 4], u64) {
    let cfg = MachineConfig::default();
    let prog = load_program(Path::new(file), &cfg, false).unwrap();
    let s = simulate(&job::build(&prog, &cfg, SIM_TICK_HZ)).unwrap();
    (s.steps.map(i64::from), u64::from(s.trace_checksum))
}

fn reported(report: &str) -> ([i64; 4], u64, serde_json::Value) {
    let v: serde_json::Value =
        serde_json::from_str(&std::fs::read_to_string(report).unwrap()).unwrap();
    let st = &v["final_position_steps"];
    let steps = ["x", "y", "z", "e"].map(|k| st[k].as_i64().unwrap());
    (steps, v["trace_checksum"].as_u64().unwrap(), v)
}

#[test]
fn every_example_streamed_to_the_simulated_board_matches_the_hosts_own_simulation() {
    for name in ["weld", "square", "polyline", "print"] {
        let report = tmp(&format!("{name}.json"));
        let o = paw(&["send", &example(name), "--quiet", "--report", &report]);
        assert!(
            o.status.success(),
            "{name}: {}",
            String::from_utf8_lossy(&o.stderr)
        );
        let (steps, sum, v) = reported(&report);
        assert_eq!((steps, sum), expected(&example(name)), "{name}");
        for key in [
            "moves",
            "final_position_mm",
            "planned_duration_s",
            "retransmits",
            "crc_errors",
            "errors",
        ] {
            assert!(v.get(key).is_some(), "{name}: report lacks {key}");
        }
        assert_eq!(v["errors"].as_array().unwrap().len(), 0);
    }
}

#[test]
fn the_weld_ends_at_home_after_welding_its_circle() {
    let report = tmp("weld-home.json");
    let o = paw(&["send", &example("weld"), "--quiet", "--report", &report]);
    assert!(o.status.success());
    let (steps, _, v) = reported(&report);
    assert_eq!(steps, [0, 0, 0, 0]);
    assert!(
        v["moves"].as_u64().unwrap() > 100,
        "the circle is linearised into chords"
    );
}

#[test]
fn a_board_whose_link_corrupts_one_percent_of_bytes_still_ends_identically() {
    let sim = Sim::start(&["--faults", "0.01", "--seconds", "120"]);
    for name in ["weld", "print"] {
        let report = tmp(&format!("faulty-{name}.json"));
        let o = paw(&[
            "send",
            &example(name),
            "--port",
            &sim.path,
            "--quiet",
            "--report",
            &report,
        ]);
        assert!(
            o.status.success(),
            "{name}: {}",
            String::from_utf8_lossy(&o.stderr)
        );
        let (steps, sum, v) = reported(&report);
        assert_eq!(steps, expected(&example(name)).0, "{name}");
        // The same board ran both files: its trace continues, so compare positions, and the
        // first file's checksum exactly.
        if name == "weld" {
            assert_eq!(sum, expected(&example(name)).1);
        }
        assert!(
            v["retransmits"].as_u64().unwrap() + v["crc_errors"].as_u64().unwrap() > 0,
            "{name}: faults were injected"
        );
    }
}

#[test]
fn a_file_with_errors_sends_nothing_and_lists_every_error_with_its_place() {
    let file = tmp("bad.gcode");
    std::fs::write(&file, "G1 X1 F100\nG1 Q2\nG7\n").unwrap();
    let report = tmp("bad.json");
    let o = paw(&["send", &file, "--quiet", "--report", &report]);
    assert_eq!(o.status.code(), Some(1));
    let err = String::from_utf8_lossy(&o.stderr);
    assert!(
        err.contains(&format!("{file}:2:4:")) && err.contains(&format!("{file}:3:1:")),
        "{err}"
    );
    assert!(err.contains("nothing sent"), "{err}");
    assert!(!Path::new(&report).exists(), "nothing was streamed");
    let o = paw(&["check", &file]);
    assert_eq!(o.status.code(), Some(1));
}

#[test]
fn lenient_skips_bad_lines_with_a_warning_and_sends_the_rest() {
    let file = tmp("lenient.gcode");
    std::fs::write(&file, "G1 X1 F600\nG1 Q2\nG1 X2\n").unwrap();
    let report = tmp("lenient.json");
    let o = paw(&["send", &file, "--quiet", "--lenient", "--report", &report]);
    assert!(o.status.success(), "{}", String::from_utf8_lossy(&o.stderr));
    assert!(String::from_utf8_lossy(&o.stderr).contains("line skipped"));
    let (steps, _, _) = reported(&report);
    assert_eq!(steps[0], 160, "X2 at 80 steps/mm");
}

#[test]
fn check_accepts_every_example_including_the_slicer_style_print() {
    for name in ["weld", "square", "polyline", "print"] {
        let o = paw(&["check", &example(name)]);
        assert!(
            o.status.success(),
            "{name}: {}",
            String::from_utf8_lossy(&o.stderr)
        );
        assert!(String::from_utf8_lossy(&o.stdout).contains("ok"));
    }
}

#[test]
fn a_polyline_with_gentle_corners_never_stops_at_its_interior_corners() {
    let cfg = MachineConfig::default();
    let prog = load_program(Path::new(&example("polyline")), &cfg, false).unwrap();
    let job = job::build(&prog, &cfg, SIM_TICK_HZ);
    let moves: Vec<_> = job.moves().collect();
    let interior = &moves[1..moves.len()];
    // The first move is the rapid to the start; the feed moves follow as one blended run.
    for pair in interior.windows(2) {
        assert!(
            pair[0].exit > 1.0 && pair[1].entry > 1.0,
            "stopped at a corner: {} → {}",
            pair[0].exit,
            pair[1].entry
        );
    }
    assert_eq!(moves.last().unwrap().exit, 0.0);
}

#[test]
fn a_bad_config_file_is_refused_with_its_name() {
    let cfg = tmp("bad.toml");
    std::fs::write(&cfg, "[axis.x]\nmicrostep = 3\n").unwrap();
    let o = paw(&["check", &example("weld"), "--config", &cfg]);
    assert_eq!(o.status.code(), Some(2));
    assert!(String::from_utf8_lossy(&o.stderr).contains("microstep"));
}

#[test]
fn paw_check_says_which_config_it_used_and_shows_its_effective_figures() {
    let dir = common::scratch("showcfg");
    let (cfg, file) = (dir.join("m.toml"), dir.join("a.gcode"));
    std::fs::write(
        &cfg,
        "[axis.z]\nmax_feed = 300\nendstop = \"max\"\nmax_jerk = 5000\n",
    )
    .unwrap();
    std::fs::write(&file, "G1 X1 F600\n").unwrap();
    let o = common::paw(&[
        "check",
        file.to_str().unwrap(),
        "--config",
        cfg.to_str().unwrap(),
        "--show-config",
    ]);
    let (out, err) = (
        String::from_utf8_lossy(&o.stdout),
        String::from_utf8_lossy(&o.stderr),
    );
    assert!(o.status.success(), "{err}");
    assert!(err.contains(&format!("config: {}", cfg.display())), "{err}");
    // Z keeps its 400 steps/mm and 100 mm/s² with the file's feed, jerk and switch.
    let z = out.lines().find(|l| l.starts_with("z ")).unwrap();
    let cols: Vec<&str> = z.split_whitespace().collect();
    assert_eq!(
        cols[..7],
        ["z", "400", "16", "300", "100", "5000", "-"],
        "{z}"
    );
    assert_eq!(cols[7], "max");
    // No driver named: the board's own, planned as the A4988 the simulated board fits and the
    // board's rules are checked against (one truth; it said 1900/650 while the board timed
    // 1000/200).
    assert_eq!(
        cols[8..],
        ["board's", "(a4988)", "1000/200", "100000"],
        "{z}"
    );
}

#[test]
fn paw_send_dash_reads_the_program_from_standard_input() {
    let program: &[u8] = b"G91\nG1 X5 F600\nG1 X5\n";
    let o = common::paw_fed(&["send", "-", "--quiet"], &[(0, program)]);
    let out = String::from_utf8_lossy(&o.stdout);
    assert!(o.status.success(), "{}", String::from_utf8_lossy(&o.stderr));
    assert!(out.contains("final X10.000 Y0.000"), "{out}");
}

#[test]
fn m870_blends_take_their_fraction_of_a_lone_move_and_lookahead_runs_collinear_moves_through() {
    // P 0.5, 50 mm at 50 mm/s: a move alone spends half its time in blends, 2 s in all; two in
    // a row keep that acceleration but not the stop between them: 2D/V + PD/(V(1 − P)) = 3 s.
    for (text, want) in [
        ("G21 G90\nM870 P0.5\nG1 X50 F3000\n", 2.0),
        ("G21 G90\nM870 P0.5\nG1 X50 F3000\nG1 X100\n", 3.0),
    ] {
        let file = tmp(&format!("m870-{}.gcode", text.len()));
        std::fs::write(&file, text).unwrap();
        let report = tmp(&format!("m870-{}.json", text.len()));
        let o = paw(&["send", &file, "--quiet", "--report", &report]);
        assert!(o.status.success(), "{}", String::from_utf8_lossy(&o.stderr));
        let (_, _, v) = reported(&report);
        let planned = v["planned_duration_s"].as_f64().unwrap();
        assert!(
            (planned - want).abs() < 0.01,
            "{text:?}: planned {planned} s, want {want}"
        );
    }
}
