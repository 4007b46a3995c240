//! Per-axis limits, fractional feeds, the board's own range and what a configuration means:
//! planned on the host and executed on the simulated board by the same rules.

mod common;

use std::sync::atomic::{AtomicBool, Ordering};

use common::paw;
use paw_gcode::{job, parse_program, MachineConfig, Step};
use paw_host::{stream, Silent, SIM_TICK_HZ};
use paw_proto::msg::Command;

fn planned(text: &str, cfg: &MachineConfig) -> job::Job {
    let prog = parse_program("t.gcode", text, cfg);
    assert!(prog.errors.is_empty(), "{:?}", prog.errors);
    job::build(&prog, cfg, SIM_TICK_HZ)
}

/// Streams `text` to the simulated board and returns the board tick of the last step, s.
fn run_seconds(text: &str, cfg: &MachineConfig) -> f64 {
    let job = planned(text, cfg);
    let (mut client, stop, h) = common::sim_board(false, true);
    stream(&mut client, &job, &Silent, &AtomicBool::new(false)).unwrap();
    stop.store(true, Ordering::Relaxed);
    let b = h.join().unwrap();
    assert!(client.errors.is_empty(), "{:?}", client.errors);
    let last = b
        .pins
        .trace
        .as_ref()
        .unwrap()
        .iter()
        .map(|s| s.0)
        .max()
        .unwrap();
    last as f64 / f64::from(paw_host::SIM_TICK_HZ)
}

#[test]
fn a_long_x_move_with_a_little_z_is_limited_by_each_axis_for_its_own_share() {
    // X at 100 mm/s and 2000 mm/s²; Z moves 1 % of the path, so its 600 mm/min and 100 mm/s²
    // allow 1000 mm/s and 10 000 mm/s² along it: 100 mm / 100 mm/s + 100/2000 s = 1.05 s.
    let cfg = MachineConfig::default();
    let t = planned("G1 X100 Z1 F6000\n", &cfg).planned_duration();
    assert!((t - 1.05).abs() < 0.105, "planned {t} s");
    // The board applies the same rule: its last step comes at the same time.
    let board = run_seconds("G1 X100 Z1 F6000\n", &cfg);
    assert!((board - t).abs() < 0.01, "board {board} s, planned {t} s");
}

#[test]
fn an_extruding_move_is_not_capped_at_the_extruders_feed_when_its_share_is_small() {
    // E moves 0.5 mm along 10 mm of XY: at F6000 E runs at 5 mm/s, inside its 50 mm/s.
    let t = planned("G1 X10 E0.5 F6000\n", &MachineConfig::default()).planned_duration();
    assert!(
        t < 0.16,
        "planned {t} s (capped at E's 3000 mm/min it would be 0.2 s and more)"
    );
}

#[test]
fn a_fractional_feed_keeps_its_fraction_to_the_board() {
    let cfg = MachineConfig::default();
    let job = planned("G1 X10 F0.5\n", &cfg);
    assert!((job.planned_duration() - 1200.0).abs() < 0.01);
    let feeds: Vec<u32> = job
        .steps
        .iter()
        .filter_map(|s| match s {
            Step::Send(Command::Move(m), _) => Some(m.feed),
            _ => None,
        })
        .collect();
    assert_eq!(feeds, [500], "0.5 mm/min in thousandths");
}

fn check(text: &str, config: Option<&str>) -> (Option<i32>, String) {
    let dir = std::env::temp_dir();
    let file = dir.join(format!(
        "paw-limits-{}-{}.gcode",
        std::process::id(),
        text.len()
    ));
    std::fs::write(&file, text).unwrap();
    let mut args = vec!["check".to_string(), file.display().to_string()];
    if let Some(c) = config {
        let p = dir.join(format!(
            "paw-limits-{}-{}.toml",
            std::process::id(),
            c.len()
        ));
        std::fs::write(&p, c).unwrap();
        args.extend(["--config".to_string(), p.display().to_string()]);
    }
    let argv: Vec<&str> = args.iter().map(String::as_str).collect();
    let o = paw(&argv);
    let _ = std::fs::remove_file(&file);
    if config.is_some() {
        let _ = std::fs::remove_file(&args[3]);
    }
    (
        o.status.code(),
        String::from_utf8_lossy(&o.stderr).into_owned(),
    )
}

#[test]
fn a_target_beyond_what_the_board_can_address_is_refused_with_its_line_and_column() {
    let (code, err) = check("G21\nG0 X3000000\n", None);
    assert_ne!(code, Some(0));
    assert!(
        err.contains(":2:4:") && err.contains("X 3000000.000"),
        "{err}"
    );
    // And on `paw send`, before anything moves.
    let file = std::env::temp_dir().join(format!("paw-far-{}.gcode", std::process::id()));
    std::fs::write(&file, "G1 X1 F600\nG0 X3000000\n").unwrap();
    let o = paw(&["send", file.to_str().unwrap(), "--quiet"]);
    std::fs::remove_file(&file).unwrap();
    assert_ne!(o.status.code(), Some(0));
    let err = String::from_utf8_lossy(&o.stderr);
    assert!(
        err.contains(":2:4:") && err.contains("nothing sent"),
        "{err}"
    );
}

#[test]
fn a_target_beyond_the_step_counter_at_this_resolution_is_refused() {
    // 1 000 000 steps/mm: the ±2³⁰-step counter holds ±1073.742 mm.
    let (code, err) = check(
        "G1 X2000 F600\n",
        Some("[axis.x]\nsteps_per_mm = 1000000\nmax_feed = 1\n"),
    );
    assert_ne!(code, Some(0));
    assert!(err.contains(":1:4:") && err.contains("1073.742"), "{err}");
}

#[test]
fn a_move_longer_than_the_board_can_time_is_refused_at_its_feed() {
    let (code, err) = check("G1 X1000 F0.01\n", None);
    assert_ne!(code, Some(0));
    assert!(err.contains(":1:10:") && err.contains("43200"), "{err}");
}

#[test]
fn absurd_steps_per_mm_are_refused_naming_the_key() {
    let (code, err) = check("G1 X1 F600\n", Some("[axis.x]\nsteps_per_mm = 1e12\n"));
    assert_ne!(code, Some(0));
    assert!(err.contains("axis.x.steps_per_mm"), "{err}");
}

#[test]
fn a_feed_above_the_step_rate_is_capped_and_paw_check_says_so_once_with_the_axis_and_figures() {
    // 12 000 mm/min at 1600 steps/mm would be 320 000 steps/s; the board's A4988 steps at most
    // 100 000 (one 5 µs tick high, one low): 3750 mm/min.
    let text = "G1 X10 F12000\nG1 X20\nG1 X30 F600\n";
    let (code, err) = check(
        text,
        Some("[axis.x]\nsteps_per_mm = 1600\ndriver = \"a4988\"\n"),
    );
    assert_eq!(code, Some(0), "{err}");
    assert_eq!(err.matches("step rate").count(), 1, "said once: {err}");
    assert!(
        err.contains("line 1")
            && err.contains("12000 mm/min capped at 3750 mm/min")
            && err.contains("X's step rate (100000 steps/s at 1600 steps/mm)"),
        "{err}"
    );
    // Within the rate nothing is said.
    let (code, err) = check("G1 X10 F3000\n", Some("[axis.x]\nsteps_per_mm = 1600\n"));
    assert_eq!(code, Some(0));
    assert!(!err.contains("capped"), "{err}");
    // The planned move takes what the capped feed takes: 10 mm at 62.5 mm/s and its ramps.
    let cfg = MachineConfig::from_toml("paw.toml", "[axis.x]\nsteps_per_mm = 1600\n").unwrap();
    let t = run_seconds("G1 X10 F12000\n", &cfg);
    let (v, a) = (3750.0 / 60.0, cfg.axes[0].max_accel);
    assert!((t - (10.0 / v + v / a)).abs() < 0.01, "{t} s");
}

#[test]
fn steps_per_mm_means_what_grbl_and_marlin_mean_and_a_partial_axis_table_keeps_that_axis_defaults()
{
    let cfg = MachineConfig::from_toml("paw.toml", "[axis.z]\nmax_feed = 300\n").unwrap();
    let z = &cfg.axes[2];
    assert_eq!(
        (z.steps_per_mm, z.max_feed, z.max_accel),
        (400.0, 300.0, 100.0)
    );
    // 80 steps/mm (GRBL's $100=80) moves X 1 mm in 80 steps, whatever the microstepping.
    let cfg = MachineConfig::from_toml("paw.toml", "[axis.x]\nsteps_per_mm = 80\nmicrostep = 8\n")
        .unwrap();
    let job = planned("G1 X1 F600\n", &cfg);
    let (mut client, stop, h) = common::sim_board(false, false);
    let (s, _) = stream(&mut client, &job, &Silent, &AtomicBool::new(false)).unwrap();
    stop.store(true, Ordering::Relaxed);
    h.join().unwrap();
    assert_eq!(s.steps[0], 80);
}
