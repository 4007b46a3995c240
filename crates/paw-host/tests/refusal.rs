//! A command the board refuses stops the job there: nothing after it runs.

mod common;

use std::sync::atomic::{AtomicBool, Ordering};
use std::thread;
use std::time::Duration;

use paw_gcode::{job, parse_program, MachineConfig, Step};
use paw_host::{stream, SessionError, Silent, SIM_TICK_HZ};
use paw_proto::msg::{Command, ErrorCode, LinearMove};

#[test]
fn a_refused_command_stops_the_stream_and_names_its_line() {
    let cfg = MachineConfig::default();
    let prog = parse_program("t.gcode", "G1 X10 F3000\nG1 X11\nG1 X20\n", &cfg);
    let mut job = job::build(&prog, &cfg, SIM_TICK_HZ);
    // Line 2's move made unacceptable (zero feed), as a board with other rules might see it.
    let i = job.lines.iter().position(|&l| l == 2).unwrap();
    job.steps[i] = Step::Send(
        Command::Move(LinearMove {
            target: [11_000, 0, 0, 0],
            feed: 0,
            ramp: 0,
            entry: 0,
            exit: 0,
        }),
        None,
    );
    let (mut client, stop, h) = common::sim_board(true, false);
    let r = stream(&mut client, &job, &Silent, &AtomicBool::new(false));
    thread::sleep(Duration::from_millis(300));
    stop.store(true, Ordering::Relaxed);
    let board = h.join().unwrap();
    match r {
        Err(SessionError::Refused { line, code }) => {
            assert_eq!((line, code), (2, ErrorCode::OutOfRange));
        }
        other => panic!("expected a refusal, got {other:?}"),
    }
    // X10 at 5 × 16 steps/mm is 800 steps; X20 (line 3) must never have run.
    let x = board.pins.pulses[0];
    assert!(x <= 800, "{x} steps: a move after the refused one ran");
}

#[test]
fn a_board_that_stops_answering_in_the_final_wait_is_an_error_within_seconds_not_a_day() {
    let cfg = MachineConfig::default();
    let prog = parse_program("t.gcode", "G1 X40 F1200\n", &cfg); // two seconds of motion
    let job = job::build(&prog, &cfg, SIM_TICK_HZ);
    let (mut client, stop, h) = common::sim_board(true, false);
    // The board dies half a second into the move: the host is in its final wait by then.
    let killer = thread::spawn(move || {
        thread::sleep(Duration::from_millis(500));
        stop.store(true, Ordering::Relaxed);
    });
    let start = std::time::Instant::now();
    let r = stream(&mut client, &job, &Silent, &AtomicBool::new(false));
    killer.join().unwrap();
    h.join().unwrap();
    let err = r.unwrap_err().to_string();
    assert!(
        err.contains("stopped answering while paw waited for the board to finish its moves"),
        "{err}"
    );
    assert!(
        start.elapsed() < Duration::from_secs(10),
        "{:?}",
        start.elapsed()
    );
}

#[test]
fn a_shaper_change_sent_while_the_machine_moves_is_refused_busy_but_the_same_one_is_taken() {
    // With X shaped, M204 mid-program sends the configuration again, shapers included, while
    // the machine moves: the same shaper again changes nothing and is accepted.
    let cfg = MachineConfig::from_toml(
        "m.toml",
        "[axis.x]\nshaper = \"mzv\"\nshaper_freq_hz = 40.0\n",
    )
    .unwrap();
    let prog = parse_program("t.gcode", "G1 X10 F3000\nM204 S500\nG1 X0\n", &cfg);
    let job = job::build(&prog, &cfg, SIM_TICK_HZ);
    let (mut client, stop, h) = common::sim_board(true, false);
    let r = stream(&mut client, &job, &Silent, &AtomicBool::new(false));
    stop.store(true, Ordering::Relaxed);
    let board = h.join().unwrap();
    assert!(r.is_ok(), "{r:?}");
    assert_eq!(board.pins.position[0], 0);
    // A change sent behind a move without waiting for it (as no G-code does: M593 waits).
    let prog = parse_program("t.gcode", "G1 X10 F3000\nG1 X11\n", &cfg);
    let mut job = job::build(&prog, &cfg, SIM_TICK_HZ);
    let i = job.lines.iter().position(|&l| l == 2).unwrap();
    job.steps[i] = Step::Send(
        Command::Shaper(paw_proto::msg::ShaperConfig {
            axis: paw_proto::msg::Axis(0),
            profile_hz: SIM_TICK_HZ / 8,
            // ZV at 55 Hz: two halves, 9 ms apart.
            impulses: [(32_768, 0), (32_768, 227)].into_iter().collect(),
        }),
        None,
    );
    let (mut client, stop, h) = common::sim_board(true, false);
    let r = stream(&mut client, &job, &Silent, &AtomicBool::new(false));
    stop.store(true, Ordering::Relaxed);
    h.join().unwrap();
    match r {
        Err(SessionError::Refused { line, code }) => {
            assert_eq!((line, code), (2, ErrorCode::Busy));
        }
        other => panic!("expected a refusal, got {other:?}"),
    }
}
