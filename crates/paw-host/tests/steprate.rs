//! The simulated board at the step rate the boards have: four axes at 400 steps/mm moving at
//! 250 mm/s each (100 000 steps/s per axis, X, Y, Z and E at once) run uncapped, the trace shows
//! the rate, and every pin edge keeps the driver's datasheet timing; the pin recorder that checks
//! it catches a pulse too short for the driver.

mod common;

use std::sync::atomic::{AtomicBool, Ordering};

use paw_gcode::{job, parse_program, MachineConfig, Step};
use paw_hal::{Driver, StepDir};
use paw_host::{stream, Silent, SIM_TICK_HZ};
use paw_sim::RecordingPins;

/// Every axis at 400 steps/mm on the board's A4988s, 250 mm/s and 20 000 mm/s² each.
const CONFIG: &str =
    "[axis.x]\nsteps_per_mm = 400\nmax_feed = 15000\nmax_accel = 20000\ndriver = \"a4988\"\n\
[axis.y]\nsteps_per_mm = 400\nmax_feed = 15000\nmax_accel = 20000\ndriver = \"a4988\"\n\
[axis.z]\nsteps_per_mm = 400\nmax_feed = 15000\nmax_accel = 20000\ndriver = \"a4988\"\n\
[axis.e]\nsteps_per_mm = 400\nmax_feed = 15000\nmax_accel = 20000\ndriver = \"a4988\"\n";

#[test]
fn four_axes_at_400_steps_per_mm_run_at_250_mm_s_each_uncapped_with_the_datasheet_timing() {
    let cfg = MachineConfig::from_toml("paw.toml", CONFIG).unwrap();
    // The path (X, Y, Z) at 250·√3 mm/s puts each of them at 250 mm/s; E moves alongside.
    let feed = 250.0 * 3f64.sqrt() * 60.0 * 0.999_99;
    let text = format!("G1 X250 Y250 Z250 E250 F{feed:.2}\n");
    let prog = parse_program("rate.gcode", &text, &cfg);
    assert!(prog.errors.is_empty(), "{:?}", prog.errors);
    let job = job::build(&prog, &cfg, SIM_TICK_HZ);
    assert_eq!(
        job.step_rate_cap, None,
        "100 000 steps/s is within the board's rate"
    );
    let planned = job
        .steps
        .iter()
        .find_map(|s| match s {
            Step::Send(_, Some(p)) => Some(*p),
            _ => None,
        })
        .unwrap();
    let (d, v, a) = (planned.length, planned.v_max, planned.accel);
    assert!(
        (v - feed / 60.0).abs() < 1e-3,
        "cruise {v} mm/s: not capped"
    );
    let (mut client, stop, h) = common::sim_board(false, true);
    let (status, _) = stream(&mut client, &job, &Silent, &AtomicBool::new(false)).unwrap();
    stop.store(true, Ordering::Relaxed);
    let board = h.join().unwrap();
    assert!(client.errors.is_empty(), "{:?}", client.errors);
    assert_eq!(status.steps, [100_000; 4], "every axis ends on its step");
    assert!(
        board.pins.timing_violations.is_empty(),
        "edges closer than the A4988 allows: {:?}",
        &board.pins.timing_violations[..board.pins.timing_violations.len().min(5)]
    );
    let trace = board.pins.trace.as_ref().unwrap();
    let hz = f64::from(SIM_TICK_HZ);
    for k in 0..4u8 {
        let ticks: Vec<u64> = trace.iter().filter(|s| s.1 == k).map(|s| s.0).collect();
        assert_eq!(ticks.len(), 100_000);
        // Over the cruise (the middle 80 % of the steps): the rate, and the time it takes.
        let (i, j) = (10_000, 90_000);
        let rate = (j - i) as f64 / ((ticks[j] - ticks[i]) as f64 / hz);
        eprintln!("axis {k}: {rate:.0} steps/s at cruise");
        assert!((rate - 100_000.0).abs() < 50.0, "axis {k}: {rate} steps/s");
        let took = (ticks[ticks.len() - 1] - ticks[0]) as f64 / hz;
        let want = d / v + v / a;
        assert!(
            (took - want).abs() < 0.002,
            "axis {k}: {took} s against d/v + v/a = {want} s"
        );
    }
}

#[test]
fn the_recorded_pins_catch_a_pulse_or_a_set_up_shorter_than_the_driver_allows() {
    let mut pins = RecordingPins::with_timing([Driver::Drv8825.timing(); 4]);
    pins.set_dirs(1, 1);
    pins.now = 1; // 5 µs later: past the DRV8825's 650 ns set-up
    pins.set_steps(1, 1);
    pins.now = 2;
    pins.set_steps(1, 0);
    assert!(
        pins.timing_violations.is_empty(),
        "{:?}",
        pins.timing_violations
    );
    // A pulse that falls in the tick it rose: 0 ns of the 1.9 µs the driver needs.
    pins.now = 3;
    pins.set_steps(1, 1);
    pins.set_steps(1, 0);
    assert_eq!(pins.timing_violations, vec![(3, 0)]);
    // A step edge in the tick the direction turned.
    pins.now = 5;
    pins.set_dirs(1, 0);
    pins.set_steps(1, 1);
    assert_eq!(pins.timing_violations.len(), 2);
    assert_eq!(pins.pulses[0], 3);
}
