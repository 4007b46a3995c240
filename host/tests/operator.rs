//! Operator control while a job runs: hold, resume and stop against the realtime simulated
//! board, M0 pauses, and the latched e-stop that only `paw unlock` clears.

mod common;

use std::process::{Command, Stdio};
use std::sync::atomic::Ordering;
use std::time::{Duration, Instant};

use common::script::Script;
use paw_gcode::{job, parse_program, MachineConfig};
use paw_host::operator::Operator;
use paw_host::{stream, Silent, SIM_TICK_HZ};
use paw_proto::msg::MachineState;

/// A 100 mm line on X at F3000 (2 s of motion).
const LINE: &str = "G1 X100 F3000\n";

fn run(gcode: &str, script: &Script) -> (paw_proto::msg::Status, bool, paw_sim::SimBoard) {
    let cfg = MachineConfig::default();
    let prog = parse_program("t.gcode", gcode, &cfg);
    assert!(prog.errors.is_empty(), "{:?}", prog.errors);
    let job = job::build(&prog, &cfg, SIM_TICK_HZ);
    let (mut client, stop, h) = common::paced_sim_board(true, true, None);
    let (s, interrupted) = stream(&mut client, &job, &Silent, script).unwrap();
    stop.store(true, Ordering::Relaxed);
    (s, interrupted, h.join().unwrap())
}

#[test]
fn hold_then_resume_finishes_the_move_with_every_step_emitted_once() {
    let script = Script::new(&[(500, Operator::Hold), (1200, Operator::Resume)]);
    let (s, interrupted, b) = run(LINE, &script);
    assert!(!interrupted);
    assert_eq!(s.steps[0], 100 * 80);
    // Every step once: as many pulses as the position moved, all forwards.
    assert_eq!(b.pins.pulses[0], 100 * 80);
    let trace = b.pins.trace.as_ref().unwrap();
    assert!(trace.iter().all(|t| t.2));
    // The hold decelerated at the axis limit (2000 mm/s² at 80 steps/mm), and the machine
    // stood for a while in the middle.
    let p = common::position_per_tick(trace, 0, b.pins.now);
    let bound = 2000.0 * 80.0 * 0.0025f64.powi(2) + 4.0;
    assert!(common::largest_second_difference(&p, 100) as f64 <= bound);
    let longest_gap = trace.windows(2).map(|w| w[1].0 - w[0].0).max().unwrap();
    assert!(longest_gap > 40 * 500, "no standstill: {longest_gap} ticks");
}

#[test]
fn stop_leaves_the_board_idle_with_nothing_queued_where_its_last_step_was() {
    let script = Script::new(&[(600, Operator::Stop)]);
    let (s, interrupted, b) = run(&format!("{LINE}G1 X0\nG1 X50\n"), &script);
    assert!(interrupted);
    assert_eq!((s.state, s.queue_depth), (MachineState::Idle, 0));
    // The status is taken at standstill: it agrees with the last step the pins saw.
    assert_eq!(i64::from(s.steps[0]), b.pins.position[0]);
    assert!(s.steps[0] > 0 && s.steps[0] < 100 * 80, "{}", s.steps[0]);
    // Stopped at the acceleration limit, not dead.
    let trace = b.pins.trace.as_ref().unwrap();
    let p = common::position_per_tick(trace, 0, b.pins.now);
    let bound = 2000.0 * 80.0 * 0.0025f64.powi(2) + 4.0;
    assert!(common::largest_second_difference(&p, 100) as f64 <= bound);
}

#[test]
fn a_stop_during_the_final_wait_still_stops_the_machine() {
    // Everything is queued at once; the stop comes while the host waits for the end.
    let script = Script::new(&[(800, Operator::Stop)]);
    let (s, interrupted, _) = run(LINE, &script);
    assert!(interrupted, "the stream ran to the end");
    assert!(s.steps[0] < 100 * 80);
}

#[test]
fn m0_waits_for_resume_then_finishes() {
    let script = Script::new(&[(1500, Operator::Resume)]);
    let t = Instant::now();
    let (s, interrupted, b) = run("G1 X10 F3000\nM0\nG1 X20\n", &script);
    assert!(!interrupted);
    assert_eq!(s.steps[0], 20 * 80);
    assert!(t.elapsed() > Duration::from_millis(1500), "did not wait");
    // Nothing of the second move before the resume: a long standstill between the moves.
    let trace = b.pins.trace.as_ref().unwrap();
    let gap = trace.windows(2).map(|w| w[1].0 - w[0].0).max().unwrap();
    assert!(gap > 40 * 1000, "{gap} ticks");
}

#[test]
fn m112_latches_until_paw_unlock_and_paw_send_refuses_meanwhile() {
    let dir = common::scratch("latch");
    let (stop_file, move_file) = (dir.join("stop.gcode"), dir.join("move.gcode"));
    std::fs::write(&stop_file, "G1 X1 F600\nM400\nM112\n").unwrap();
    std::fs::write(&move_file, "G1 X2 F600\n").unwrap();
    let sim = common::Sim::start(&[]);
    let send = |f: &std::path::Path| {
        common::paw(&["send", f.to_str().unwrap(), "--port", &sim.path, "--quiet"])
    };
    let o = send(&stop_file);
    assert_eq!(o.status.code(), Some(1), "M112 ends the stream early");
    let o = common::paw(&["status", "--port", &sim.path]);
    assert!(String::from_utf8_lossy(&o.stdout).contains("state EStop"));
    let o = send(&move_file);
    let err = String::from_utf8_lossy(&o.stderr);
    assert_eq!(o.status.code(), Some(1), "{err}");
    assert!(
        err.contains("emergency stop") && err.contains("paw unlock --port"),
        "{err}"
    );
    let o = common::paw(&["unlock", "--port", &sim.path]);
    assert!(String::from_utf8_lossy(&o.stdout).contains("was EStop, now Idle"));
    let o = send(&move_file);
    assert!(o.status.success(), "{}", String::from_utf8_lossy(&o.stderr));
}

#[test]
fn paw_send_takes_stop_as_a_line_on_stdin() {
    let dir = common::scratch("stdin");
    let (file, report) = (dir.join("line.gcode"), dir.join("r.json"));
    std::fs::write(&file, LINE).unwrap();
    let (f, r) = (file.to_str().unwrap(), report.to_str().unwrap());
    let args = ["send", f, "--realtime", "--quiet", "--report", r];
    let o = common::paw_fed(&args, &[(300, b"feed 50\n"), (1200, b"stop\n")]);
    let err = String::from_utf8_lossy(&o.stderr);
    assert_eq!(o.status.code(), Some(1), "{err}");
    let v: serde_json::Value =
        serde_json::from_str(&std::fs::read_to_string(&report).unwrap()).unwrap();
    assert_eq!(v["interrupted"], true);
    let x = v["final_position_mm"]["x"].as_f64().unwrap();
    assert!(x > 0.0 && x < 100.0, "{x}");
    // What was done, not what was sent: the one move was sent and did not finish.
    assert_eq!(
        (v["moves"].as_u64(), v["moves_finished"].as_u64()),
        (Some(1), Some(0))
    );
    assert!(String::from_utf8_lossy(&o.stdout).contains("0 of 1 moves finished"));
    assert!(
        err.contains("stopped at line 1: the board stands idle at X"),
        "{err}"
    );
    assert!(err.contains("paw: feed override 50 %"), "{err}");
}

#[test]
fn progress_off_a_terminal_counts_the_moves_the_board_finished() {
    let dir = common::scratch("progress");
    let file = dir.join("four.gcode");
    // Four moves of 0.5 s each, all sent at once: a count of moves sent would read 4/4 at once.
    std::fs::write(&file, "G1 X25 F3000\nG1 X0\nG1 X25\nG1 X0\n").unwrap();
    let o = Command::new(env!("CARGO_BIN_EXE_paw"))
        .args(["send", file.to_str().unwrap(), "--realtime"])
        .stdin(Stdio::null())
        .output()
        .unwrap();
    let err = String::from_utf8_lossy(&o.stderr);
    assert!(o.status.success(), "{err}");
    let counts: Vec<&str> = err
        .lines()
        .filter_map(|l| l.strip_prefix("progress: "))
        .collect();
    assert!(!counts.is_empty(), "{err}");
    assert!(
        counts.iter().any(|c| !c.starts_with("4/4")),
        "only complete counts: {counts:?}"
    );
    assert!(String::from_utf8_lossy(&o.stdout).contains("4 of 4 moves finished"));
}

#[test]
fn repeated_warnings_are_one_line_with_a_count_and_the_first_place() {
    let dir = common::scratch("warn");
    let file = dir.join("w.gcode");
    std::fs::write(
        &file,
        "M104 S200\nG1 X1 F600\nM104 S210\nM104 S220\nM140 S60\n",
    )
    .unwrap();
    let o = common::paw(&["check", file.to_str().unwrap()]);
    let err = String::from_utf8_lossy(&o.stderr);
    let warnings: Vec<&str> = err.lines().filter(|l| l.contains("warning")).collect();
    assert_eq!(warnings.len(), 2, "{err}");
    assert!(
        warnings[0].ends_with("w.gcode:1:1: warning: M104 skipped (temperature) ×3 (first here)"),
        "{err}"
    );
}

#[test]
fn feed_50_halves_the_path_speed_in_the_step_trace_without_an_acceleration_jump() {
    // 150 moves of 1 mm on X at F6000 (100 mm/s) through junctions that need no slowing.
    let mut g = String::from("G1 X0 F6000\n");
    for i in 1..=150 {
        g.push_str(&format!("G1 X{i}\n"));
    }
    let script = Script::new(&[(500, Operator::Feed(50))]);
    let (s, interrupted, b) = run(&g, &script);
    assert!(!interrupted);
    assert_eq!(s.steps[0], 150 * 80, "every move ran to its exact end");
    let trace = b.pins.trace.as_ref().unwrap();
    let p = common::position_per_tick(trace, 0, b.pins.now);
    // Speed (steps per 10 ms window) before the override, and in the middle of the rest.
    let first = trace[0].0 as usize;
    let last = trace.last().unwrap().0 as usize;
    let ms = SIM_TICK_HZ as usize / 1000;
    let rate =
        |at: usize| (p[at + 10 * ms] - p[at]) as f64 / (10 * ms) as f64 * 1000.0 * ms as f64 / 80.0;
    let before = rate(first + ms * 250);
    let after = rate((last - ms * 300).max(first));
    assert!((before - 100.0).abs() < 2.0, "before: {before} mm/s");
    assert!((after - 50.0).abs() < 2.0, "after: {after} mm/s");
    let bound = 2000.0 * 80.0 * 0.0025f64.powi(2) + 4.0;
    assert!(common::largest_second_difference(&p, 100) as f64 <= bound);
}

#[test]
fn from_line_replays_the_tools_and_goes_up_across_and_down_to_where_the_line_starts() {
    use paw_gcode::Op;
    let cfg = MachineConfig::default();
    let text = "G21 G90\nG0 Z5\nM3 S500\nG1 X10 Y10 F1000\nG1 Z2\nG1 X20\nM5\n";
    let prog = parse_program("t.gcode", text, &cfg);
    // The machine stands at Z 0, below line 6's start (X10 Y10 Z2).
    let (p, _) = paw_gcode::resume::from_line(&prog, &cfg, 6, [0.0; 4]).unwrap();
    let moves: Vec<[f64; 4]> = p
        .ops
        .iter()
        .filter_map(|o| match o {
            Op::Move(m) => Some(m.to),
            _ => None,
        })
        .collect();
    assert_eq!(
        moves,
        [
            [0.0, 0.0, 2.0, 0.0],   // up first
            [10.0, 10.0, 2.0, 0.0], // across
            [20.0, 10.0, 2.0, 0.0]  // line 6 itself (already at its Z: no move down)
        ]
    );
    let spindle_on = p
        .ops
        .iter()
        .position(|o| matches!(o, Op::Tool { value, .. } if *value > 0));
    let first_move = p.ops.iter().position(|o| matches!(o, Op::Move(_)));
    assert!(
        spindle_on < first_move,
        "M3 S500 replayed before the approach"
    );
    // On the board: the spindle is on before the first step, and the job ends on line 6's
    // target with the spindle off (line 7).
    let job = job::build(&p, &cfg, SIM_TICK_HZ);
    let (mut client, stop, h) = common::paced_sim_board(false, true, None);
    let (s, _) = stream(
        &mut client,
        &job,
        &Silent,
        &std::sync::atomic::AtomicBool::new(false),
    )
    .unwrap();
    stop.store(true, Ordering::Relaxed);
    let b = h.join().unwrap();
    assert_eq!(s.position[..3], [20_000, 10_000, 2_000]);
    let first_step = b.pins.trace.as_ref().unwrap()[0].0;
    let on = b.pins.tool_changes.iter().find(|c| c.2 > 0).unwrap();
    assert!(on.0 <= first_step);
    assert_eq!(b.pins.tool_changes.last().unwrap().2, 0);
    // Past the end is an error that names the range.
    let e = paw_gcode::resume::from_line(&prog, &cfg, 99, [0.0; 4]).unwrap_err();
    assert_eq!(
        e,
        paw_gcode::resume::ResumeError::NoSuchLine { line: 99, last: 7 }
    );
    assert_eq!(
        e.to_string(),
        "line 99: the program's operations are on lines 1…7"
    );
}

#[test]
fn on_a_terminal_space_holds_and_resumes_and_esc_stops() {
    // `script` (util-linux) runs paw send on a pseudo-terminal of its own and passes our bytes
    // through as key presses.
    let dir = common::scratch("keys");
    let (file, report) = (dir.join("line.gcode"), dir.join("r.json"));
    std::fs::write(&file, "G1 X100 F3000\nG1 X0\n").unwrap();
    let (f, r) = (file.to_str().unwrap(), report.to_str().unwrap());
    let args = ["send", f, "--realtime", "--report", r];
    let o = common::paw_on_terminal(&args, &[(1500, b" "), (600, b" "), (400, b"\x1b")]);
    let out = String::from_utf8_lossy(&o.stdout);
    assert!(out.contains("feed hold"), "{out}");
    assert!(out.contains("stopped at line 1"), "{out}");
    let v: serde_json::Value =
        serde_json::from_str(&std::fs::read_to_string(&report).unwrap()).unwrap();
    assert_eq!(v["interrupted"], true);
    let x = v["final_position_mm"]["x"].as_f64().unwrap();
    assert!(x > 0.0 && x < 100.0, "{x}");
}

#[test]
fn the_rapid_override_scales_rapids_and_leaves_feed_moves_alone() {
    // G0 runs at X's 12 000 mm/min (200 mm/s); at 50 % it cruises at 100 mm/s. The G1 after it
    // keeps its F3000 (50 mm/s): the rapid override does not touch feed moves.
    let script = Script::new(&[(0, Operator::Rapid(50))]);
    let (s, _, b) = run("G0 X100\nG1 X0 F3000\n", &script);
    assert_eq!(s.steps[0], 0);
    let trace = b.pins.trace.as_ref().unwrap();
    let p = common::position_per_tick(trace, 0, b.pins.now);
    let turn = trace.iter().position(|t| !t.2).unwrap();
    let (t_turn, first) = (trace[turn].0 as usize, trace[0].0 as usize);
    let ms = SIM_TICK_HZ as usize / 1000;
    let rate = |at: usize| {
        (p[at + 10 * ms] - p[at]).abs() as f64 / (10 * ms) as f64 * 1000.0 * ms as f64 / 80.0
    };
    let rapid = rate((first + t_turn) / 2);
    let feed = rate(t_turn + (trace.last().unwrap().0 as usize - t_turn) / 2);
    assert!((rapid - 100.0).abs() < 2.0, "rapid at {rapid} mm/s");
    assert!((feed - 50.0).abs() < 2.0, "feed move at {feed} mm/s");
}
