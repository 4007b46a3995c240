//! Jerk-limited motion on a board whose clock runs on the wall clock, through a 115 200-baud
//! line: from the step trace, no axis' acceleration changes faster than its jerk limit allows
//! (the third difference of its position), every axis ends on its step, and the same file
//! without the jerk limit shows the acceleration jumps the check is there to catch.

mod common;

use common::{largest_third_difference, position_per_tick};

use std::sync::atomic::Ordering;

use paw_gcode::{job, parse_program, MachineConfig};
use paw_host::SIM_TICK_HZ;

/// T = 25 ms of board ticks.
const WINDOW: usize = SIM_TICK_HZ as usize / 40;
const T: f64 = 0.025;

/// Straight moves only, and reversals: corners would jump each axis' speed by the junction
/// speed, jerk limit or not (junction deviation, as in GRBL and Marlin).
const MOVES: &str = "G21 G90
G1 X20 F6000
G1 X40 F3000
G1 X60 F6000
G1 X5 F6000
G1 X35 Y30 F4800
G1 X5 Y0
G1 X0 Y0
G1 Z4 F600
G1 Z0
";

/// The third difference over [`WINDOW`] axis `k` may show at jerk `j` (mm/s³) with `rho`
/// steps/mm: j·ρ·T³ plus the quantisation of four samples (8 steps).
fn bound(j: f64, rho: f64) -> f64 {
    j * rho * T.powi(3) + 8.0
}

/// Straight moves planned with a tiny junction deviation (no corner speed), paced.
fn run_paced(text: &str) -> (paw_proto::msg::Status, paw_sim::SimBoard) {
    let cfg = MachineConfig::from_toml("paw.toml", "junction_deviation = 0.0001\n").unwrap();
    common::run_paced(text, &cfg)
}

/// The largest third difference per axis (X, Y, Z).
fn worst(board: &paw_sim::SimBoard) -> [i64; 3] {
    let trace = board.pins.trace.as_ref().unwrap();
    core::array::from_fn(|k| {
        largest_third_difference(&position_per_tick(trace, k as u8, board.pins.now), WINDOW)
    })
}

#[test]
fn s_curves_on_the_paced_board_never_change_an_axis_acceleration_faster_than_its_jerk() {
    let (status, board) = run_paced(&format!("M871 S10000\n{MOVES}"));
    assert_eq!(
        status.steps,
        [0, 0, 0, 0],
        "every axis back on its exact step"
    );
    assert_eq!(status.starved, 0, "the line kept up: no stop was forced");
    let w = worst(&board);
    eprintln!("S-curves: largest third difference per axis over 25 ms: {w:?} steps");
    for (k, rho) in [80.0, 80.0, 400.0].into_iter().enumerate() {
        assert!(
            w[k] as f64 <= bound(10_000.0, rho),
            "axis {k}: third difference {} steps over 25 ms, more than {} (a jerk above the limit)",
            w[k],
            bound(10_000.0, rho)
        );
    }
    assert!(w[0] > 0 && w[1] > 0, "the check sees the motion: {w:?}");
}

#[test]
fn the_same_moves_as_trapezoids_show_the_acceleration_jumps_the_check_catches() {
    let (status, board) = run_paced(MOVES);
    assert_eq!(status.steps, [0, 0, 0, 0]);
    // X's acceleration jumps by 2000 mm/s² at every phase change: about 0.75·a·ρ·T² = 75 steps
    // in one window, where the jerk limit allows 20.5.
    let w = worst(&board);
    eprintln!("trapezoids: largest third difference per axis over 25 ms: {w:?} steps");
    assert!(
        w[0] as f64 > 2.0 * bound(10_000.0, 80.0),
        "trapezoids must fail the jerk check: {w:?}"
    );
}

#[test]
fn m871_sets_the_jerk_and_refuses_what_the_board_cannot_take() {
    let cfg = MachineConfig::default();
    let prog = parse_program("m.gcode", "M871 S5000\nM871 E800\nG1 X1 F600\n", &cfg);
    assert!(prog.errors.is_empty(), "{:?}", prog.errors);
    let job = job::build(&prog, &cfg, SIM_TICK_HZ);
    let sent: Vec<u32> = job
        .steps
        .iter()
        .filter_map(|s| match s {
            job::Step::Send(paw_proto::msg::Command::ConfigureAxis(a), _) => Some(a.max_jerk),
            _ => None,
        })
        .collect();
    assert!(sent.ends_with(&[5000, 5000, 5000, 800]), "{sent:?}");
    for (line, why) in [
        ("M871\n", "needs S"),
        ("M871 S-5\n", "max_jerk"),
        ("M871 X5\n", "max_jerk"),
        ("M871 S2000000000\n", "max_jerk"),
    ] {
        let prog = parse_program("m.gcode", line, &cfg);
        let e = prog
            .errors
            .first()
            .unwrap_or_else(|| panic!("{line:?} refused"));
        assert!(e.msg.contains(why), "{line:?}: {}", e.msg);
    }
}

/// Sends `text`'s job to a realtime simulated board, holds it `hold_after` into the motion,
/// resumes once it stands, and returns the final status and the board.
fn held_run(text: &str) -> (paw_proto::msg::Status, paw_sim::SimBoard) {
    use paw_gcode::job::Step;
    use paw_proto::msg::Command;
    use std::time::Duration;
    const T: Duration = Duration::from_secs(60);
    let cfg = MachineConfig::default();
    let prog = parse_program("hold.gcode", text, &cfg);
    assert!(prog.errors.is_empty(), "{:?}", prog.errors);
    let job = job::build(&prog, &cfg, SIM_TICK_HZ);
    let (mut client, stop, h) = common::sim_board(true, true);
    for step in &job.steps {
        if let Step::Send(cmd, _) = step {
            client.send(cmd.clone(), T).unwrap();
        }
    }
    // 0.3 s in: the end of the acceleration, 100 mm/s reached at 2000 mm/s² and 10⁴ mm/s³.
    std::thread::sleep(Duration::from_millis(300));
    client.send(Command::FeedHold, T).unwrap();
    let mut held = client.status(T).unwrap();
    for _ in 0..100 {
        std::thread::sleep(Duration::from_millis(50));
        let again = client.status(T).unwrap();
        if again.steps == held.steps {
            break;
        }
        held = again;
    }
    assert!(
        held.steps[0] > 0 && held.steps[0] < 60 * 80,
        "held mid-move: {:?}",
        held.steps
    );
    client.send(Command::Resume, T).unwrap();
    let done = client.wait_idle().unwrap();
    stop.store(true, Ordering::Relaxed);
    (done, h.join().unwrap())
}

#[test]
fn a_feed_hold_during_an_s_curve_stops_and_resumes_without_a_jerk_above_the_limit() {
    let (done, board) = held_run("G21 G90\nM871 S10000\nG1 X60 F6000\n");
    assert_eq!(done.steps[0], 60 * 80, "the resumed move ends on its step");
    assert_eq!(board.pins.pulses[0], 60 * 80, "every step emitted once");
    let w = worst(&board);
    eprintln!("held S-curve: largest third difference over 25 ms: {w:?} steps");
    assert!(
        w[0] as f64 <= bound(10_000.0, 80.0),
        "X: {} (hold or resume jumped the acceleration)",
        w[0]
    );
    // The same hold on a trapezoid move: its stop starts with a jump in acceleration.
    let (done, board) = held_run("G21 G90\nG1 X60 F6000\n");
    assert_eq!(done.steps[0], 60 * 80);
    let w = worst(&board);
    assert!(w[0] as f64 > bound(10_000.0, 80.0), "trapezoid hold: {w:?}");
}
