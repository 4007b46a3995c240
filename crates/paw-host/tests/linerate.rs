//! Motion that holds on a real line: thousands of short fast moves through a 115 200-baud link
//! to a board whose clock runs on the wall clock. The board must never change an axis' speed
//! faster than its acceleration limit — whatever the line lets through in time — and must end on
//! the exact step; the stops the line forces are counted.

mod common;

use common::{largest_second_difference, position_per_tick, run_paced};

use paw_gcode::MachineConfig;

/// A straight line on X in `n` moves of `step` mm at `feed` mm/min.
fn line(n: usize, step: f64, feed: f64) -> String {
    let mut g = format!("G21 G90\nG1 X0 F{feed}\n");
    for i in 1..=n {
        g.push_str(&format!("G1 X{:.3}\n", i as f64 * step));
    }
    g
}

/// T = 2.5 ms of board ticks.
const WINDOW: usize = paw_host::SIM_TICK_HZ as usize / 400;

/// The largest second difference over [`WINDOW`] an X axis at 80 steps/mm may show at
/// acceleration `a` (mm/s²): a·T² in steps, plus 4 for the quantisation (a sample is within a
/// step of the ideal position: half a step of rounding, at most a tick late).
fn bound(a: f64) -> f64 {
    a * 80.0 * 0.0025f64.powi(2) + 4.0
}

#[test]
fn short_fast_moves_through_a_paced_line_never_change_speed_faster_than_the_axis_allows() {
    // 3000 moves of 0.1 mm at F12000 (200 mm/s): the motion wants 2000 moves/s, more than any
    // 115 200-baud line carries, so the board must slow down — at its limit, never dead.
    let cfg = MachineConfig::from_toml("paw.toml", "[axis.x]\nmax_accel = 20000\n").unwrap();
    let (status, board) = run_paced(&line(3000, 0.1, 12_000.0), &cfg);
    assert_eq!(status.steps[0], 300 * 80, "X ends on its exact step");
    assert_eq!(&status.steps[1..], &[0, 0, 0]);
    assert!(
        status.starved > 0,
        "the line cannot keep up: stops are counted"
    );
    let trace = board.pins.trace.as_ref().unwrap();
    let p = position_per_tick(trace, 0, board.pins.now);
    let worst = largest_second_difference(&p, WINDOW);
    assert!(
        worst as f64 <= bound(20_000.0),
        "second difference {worst} steps over 2.5 ms: more than {} (an acceleration above the limit)",
        bound(20_000.0)
    );
}

#[test]
fn the_acceleration_check_sees_a_dead_stop() {
    // The check above must be able to fail: a profile that runs at 200 mm/s and stops within a
    // tick, as a board that ran dry did before it could plan to stop.
    let hz = f64::from(paw_host::SIM_TICK_HZ);
    let mut p = vec![0i64; (0.1 * hz) as usize];
    for (t, v) in p.iter_mut().enumerate() {
        let t = (t as f64).min(0.05 * hz);
        *v = (t / hz * 200.0 * 80.0) as i64; // 200 mm/s for 50 ms, then standing
    }
    // 16 000 steps/s · 2.5 ms = 40 steps in one window, against 10 + 4 allowed.
    assert!(largest_second_difference(&p, WINDOW) as f64 > bound(20_000.0));
}

#[test]
fn a_line_the_link_keeps_up_with_runs_without_a_starved_stop_after_the_first_move() {
    // 600 moves of 1 mm at F3000 (50 mm/s: 50 moves/s) — the line carries far more.
    let cfg = MachineConfig::default();
    let (status, board) = run_paced(&line(600, 1.0, 3000.0), &cfg);
    assert_eq!(status.steps[0], 600 * 80);
    // Only the very first move may run before its successor arrives.
    assert!(status.starved <= 1, "starved {}", status.starved);
    let trace = board.pins.trace.as_ref().unwrap();
    let p = position_per_tick(trace, 0, board.pins.now);
    assert!(largest_second_difference(&p, WINDOW) as f64 <= bound(2000.0));
}

#[test]
fn random_lengths_and_feeds_through_the_paced_line_keep_every_speed_change_within_the_limit() {
    use rand::rngs::StdRng;
    use rand::{Rng, SeedableRng};
    // Moves of 0.05–2 mm on X, forward and back, at F600–F12000: feed changes split the
    // batches, reversals stop at the junction, short ones starve the queue.
    let mut rng = StdRng::seed_from_u64(13);
    let mut text = String::from("G21 G90\n");
    let mut x = 0.0f64;
    for _ in 0..600 {
        let step = rng.random_range(0.05..2.0) * if rng.random_bool(0.1) { -1.0 } else { 1.0 };
        x = (x + step).max(0.0);
        text.push_str(&format!("G1 X{x:.3} F{}\n", rng.random_range(600..12_000)));
    }
    let cfg = MachineConfig::default();
    let (status, board) = run_paced(&text, &cfg);
    let target = (x * 1000.0).round() as i64 * 80 / 1000;
    assert!(
        (i64::from(status.steps[0]) - target).abs() <= 1,
        "ends on its step"
    );
    let trace = board.pins.trace.as_ref().unwrap();
    let p = position_per_tick(trace, 0, board.pins.now);
    let worst = largest_second_difference(&p, WINDOW);
    assert!(worst as f64 <= bound(2000.0), "second difference {worst}");
}
