//! Homing (G28 with switches) and probing (G38.2–G38.5) on the simulated board, whose switches
//! and probe surface sit where the config's `[sim]` table puts them.

mod common;

use std::sync::atomic::{AtomicBool, Ordering};
use std::time::Duration;

use paw_gcode::{job, parse_bytes_probed, parse_program, Job, MachineConfig};
use paw_host::{stream, stream_replanned, SessionError, Silent, SIM_TICK_HZ};
use paw_proto::msg::{Command, ErrorCode, HomeOutcome, LinearMove, MachineState, Status};
use paw_sim::SimBoard;

/// X's switch at its minimum 12.5 mm below power-on, Y's at −3, Z's at its maximum 7.5 mm up;
/// each axis with its own pull-off and home position.
const MACHINE: &str = "\
[axis.x]\nendstop = \"min\"\npull_off = 2.0\nhome_position = 0.0\n\
[axis.y]\nendstop = \"min\"\npull_off = 1.0\nhome_position = -1.0\n\
[axis.z]\nendstop = \"max\"\npull_off = 1.5\nhome_position = 20.0\n\
[sim]\nendstops = { x = -12.5, y = -3.0, z = 7.5 }\nprobe_z = -7.25\n";

fn run(cfg_text: &str, gcode: &str) -> (Result<(Status, bool), SessionError>, SimBoard) {
    let cfg = MachineConfig::from_toml("paw.toml", cfg_text).unwrap();
    let prog = parse_program("t.gcode", gcode, &cfg);
    assert!(prog.errors.is_empty(), "{:?}", prog.errors);
    let job = job::build(&prog, &cfg, SIM_TICK_HZ);
    let (mut client, stop, h) = common::sim_machine(false, true, None, cfg.sim);
    let replan = |probes: &[[f64; 4]]| -> Result<Job, paw_host::ReplanError> {
        let p = parse_bytes_probed("t.gcode", gcode.as_bytes(), &cfg, [0.0; 4], probes);
        Ok(job::build(&p, &cfg, SIM_TICK_HZ))
    };
    let r = stream_replanned(
        &mut client,
        &job,
        &Silent,
        &AtomicBool::new(false),
        Some(&replan),
    );
    stop.store(true, Ordering::Relaxed);
    (r, h.join().unwrap())
}

/// The job of `gcode` on the machine `cfg`.
fn job_of(cfg: &MachineConfig, gcode: &str) -> Job {
    job::build(&parse_program("t.gcode", gcode, cfg), cfg, SIM_TICK_HZ)
}

/// Lengths of the runs of same-direction steps of `axis` in the trace, signed.
fn runs(b: &SimBoard, axis: u8) -> Vec<i64> {
    let mut out: Vec<i64> = Vec::new();
    for &(_, a, positive) in b.pins.trace.as_ref().unwrap() {
        if a != axis {
            continue;
        }
        let d = if positive { 1 } else { -1 };
        match out.last_mut() {
            Some(r) if (*r > 0) == (d > 0) => *r += d,
            _ => out.push(d),
        }
    }
    out
}

#[test]
fn homing_ends_every_axis_at_its_home_position_pulled_off_its_switch() {
    let (r, b) = run(MACHINE, "G28\n");
    let (s, _) = r.unwrap();
    assert_eq!(s.state, MachineState::Idle);
    // The board's machine coordinates: each axis at its home position, exactly.
    assert_eq!(s.position[..3], [0, -1_000, 20_000]);
    // Physically: pull_off away from where the switch closes (80, 80, 400 steps/mm).
    assert_eq!(b.pins.position[..3], [-1_000 + 160, -240 + 80, 3_000 - 600]);
    // Z first, then X, then Y.
    let trace = b.pins.trace.as_ref().unwrap();
    let first = |axis: u8| trace.iter().position(|s| s.1 == axis).unwrap();
    assert!(first(2) < first(0) && first(0) < first(1));
}

#[test]
fn the_steps_between_the_two_approaches_are_exactly_the_pull_off() {
    let (r, b) = run(MACHINE, "G28 X\nG28 Z\n");
    r.unwrap();
    // X: seek (−), pull-off (+), slow approach (−), back to home (+).
    let x = runs(&b, 0);
    assert_eq!(x.len(), 4, "{x:?}");
    assert!(x[0] < -900 && x[2] < 0);
    assert_eq!(x[1], 160, "2 mm at 80 steps/mm");
    // Z homes towards +: the pull-off is 1.5 mm at 400 steps/mm.
    let z = runs(&b, 2);
    assert_eq!(z.len(), 4, "{z:?}");
    assert_eq!(z[1], -600);
    // The seek stopped at the acceleration limit past the switch, and the approach, slower,
    // overshot less.
    assert!(x[0].abs() > 1_000 && x[2].abs() < x[0].abs() - 1_000 + 160);
}

#[test]
fn homing_and_probing_stop_at_the_acceleration_limit_never_dead() {
    let (r, b) = run(MACHINE, "G28\nG1 X5 Y5 F3000\nG38.2 Z-30 F300\n");
    r.unwrap();
    let trace = b.pins.trace.as_ref().unwrap();
    // Over 2.5 ms windows, the second difference of each axis' position is at most a·T² in
    // steps plus 4 for quantisation: X, Y at 2000 mm/s² and 80 steps/mm, Z at 100 and 400.
    for (axis, accel, spm) in [(0u8, 2000.0, 80.0), (1, 2000.0, 80.0), (2, 100.0, 400.0)] {
        let p = common::position_per_tick(trace, axis, b.pins.now);
        let worst = common::largest_second_difference(&p, 100);
        let bound = accel * spm * 0.0025f64.powi(2) + 4.0;
        assert!(
            worst as f64 <= bound,
            "axis {axis}: second difference {worst} steps over 2.5 ms, more than {bound}"
        );
    }
}

#[test]
fn a_switch_pressed_before_homing_starts_is_left_then_found_again() {
    // X's switch closes at or below power-on: it is pressed from the start.
    let cfg = MACHINE.replace("x = -12.5", "x = 0.0");
    let (r, b) = run(&cfg, "G28 X\n");
    let (s, _) = r.unwrap();
    assert_eq!(s.position[0], 0);
    assert_eq!(b.pins.position[0], 160);
    // No step towards the switch before the pull-off: the seek found it at once.
    assert_eq!(runs(&b, 0)[0], 160);
}

#[test]
fn a_switch_out_of_reach_fails_homing_naming_the_axis_and_the_line() {
    let cfg = MACHINE.replace("pull_off = 2.0", "pull_off = 2.0\ntravel = 5.0");
    let (r, b) = run(&cfg, "G1 X1 F600\nG28 X\nG1 X5\n");
    match r {
        Err(SessionError::Homing {
            line: 2,
            axis: "X",
            outcome: HomeOutcome::NotFound,
        }) => {}
        other => panic!("expected the homing error, got {other:?}"),
    }
    // It looked 1.5 × the travel, then stopped; line 3 never ran.
    assert_eq!(b.pins.position[0], 80 + (-7.5f64 * 80.0) as i64);
}

#[test]
fn a_failed_homing_leaves_the_board_in_alarm_until_unlocked() {
    let text = MACHINE.replace("pull_off = 2.0", "pull_off = 2.0\ntravel = 5.0");
    let cfg = MachineConfig::from_toml("paw.toml", &text).unwrap();
    let job = job_of(&cfg, "G28 X\n");
    let (mut client, stop, h) = common::sim_machine(false, false, None, cfg.sim);
    let r = stream(&mut client, &job, &Silent, &AtomicBool::new(false));
    assert!(matches!(r, Err(SessionError::Homing { .. })), "{r:?}");
    let t = Duration::from_secs(10);
    // Latched: a new session still finds the alarm, and motion is refused.
    client.connect(t).unwrap();
    assert_eq!(client.status(t).unwrap().state, MachineState::Alarm);
    assert_eq!(client.alarm.map(|a| a.0), Some(paw_hal::switch::LIMIT_X));
    client.send(Command::Unlock, t).unwrap();
    assert_eq!(client.status(t).unwrap().state, MachineState::Idle);
    stop.store(true, Ordering::Relaxed);
    h.join().unwrap();
}

#[test]
fn a_switch_that_will_not_release_fails_homing_as_stuck() {
    let cfg = MachineConfig::from_toml("paw.toml", MACHINE).unwrap();
    let job = job_of(&cfg, "G28 Y\n");
    let (mut client, stop, h) = common::sim_machine_with(false, true, None, cfg.sim, |b| {
        b.pins.stuck_closed = paw_hal::switch::LIMIT_Y;
    });
    let r = stream(&mut client, &job, &Silent, &AtomicBool::new(false));
    assert!(
        matches!(
            r,
            Err(SessionError::Homing {
                line: 1,
                axis: "Y",
                outcome: HomeOutcome::Stuck
            })
        ),
        "{r:?}"
    );
    stop.store(true, Ordering::Relaxed);
    let b = h.join().unwrap();
    // It pulled off once (1 mm, 80 steps) and tried again: the switch was still closed.
    assert_eq!(runs(&b, 1), [80]);
}

#[test]
fn g28_without_switches_still_moves_to_machine_zero() {
    let (r, b) = run("", "G1 X10 Y5 F3000\nG28\n");
    let (s, _) = r.unwrap();
    assert_eq!(s.position, [0; 4]);
    assert_eq!(b.pins.position, [0; 4]);
}

#[test]
fn g38_2_reports_contact_at_the_surface_within_one_step_and_stops_past_it() {
    let (r, b) = run(MACHINE, "G38.2 Z-20 F100\n");
    let (s, _) = r.unwrap();
    let touched = b.pins.switch_changes.first().unwrap();
    assert_eq!(touched.1, paw_hal::switch::PROBE);
    // Z at 400 steps/mm: one step is 2.5 µm; the probe closes at −7.25 mm (−2900 steps).
    let stop_um = s.position[2];
    assert!(
        (-7_250 - 100..-7_250).contains(&stop_um),
        "stopped at {stop_um} µm"
    );
    // The contact the board reports (also what `paw send --report` writes as probe_mm).
    let (_, result) = contact(MACHINE, "G38.2 Z-20 F100\n");
    assert!(result.contact);
    assert!(
        (result.position[2] + 7_250).abs() <= 3,
        "{:?}",
        result.position
    );
}

#[test]
fn with_z_shaped_and_pressure_advance_a_probe_still_reports_contact_where_the_probe_closed() {
    // MZV on Z at 40 Hz (its last impulse 19 ms after the first) and every axis 10 ms late for
    // the pressure advance: the machine runs on past the contact by up to F × 29 ms (48 µm at
    // F100) more, but the contact is where the probe closed, within a step.
    let shaped = format!(
        "pressure_advance = 0.04\n{}",
        MACHINE.replace(
            "[axis.z]\n",
            "[axis.z]\nshaper = \"mzv\"\nshaper_freq_hz = 40.0\n"
        )
    );
    let (_, result) = contact(&shaped, "G38.2 Z-20 F100\n");
    assert!(result.contact);
    assert!(
        (result.position[2] + 7_250).abs() <= 3,
        "{:?}",
        result.position
    );
    let (r, b) = run(&shaped, "G38.2 Z-20 F100\nG91 G1 Z5 F600\n");
    let (s, _) = r.unwrap();
    // Five up from where it stood after the probe's stop and the shaping's tail: the report
    // is the pins' position, so nothing ran after the status that planned the move.
    assert_eq!(i64::from(s.steps[2]), b.pins.position[2]);
    let stood_um = s.position[2] - 5_000;
    assert!(
        (-7_250 - 150..-7_250).contains(&stood_um),
        "stood at {stood_um} µm after the probe"
    );
}

/// The probe result a job's last probing move reported.
fn contact(cfg_text: &str, gcode: &str) -> (Status, paw_proto::msg::ProbeResult) {
    let cfg = MachineConfig::from_toml("paw.toml", cfg_text).unwrap();
    let job = job_of(&cfg, gcode);
    let (mut client, stop, h) = common::sim_machine(false, false, None, cfg.sim);
    let (s, _) = stream(&mut client, &job, &Silent, &AtomicBool::new(false)).unwrap();
    let last = client.last_probe(Duration::from_secs(10)).unwrap().unwrap();
    assert_eq!(client.probed.map(|p| p.1), Some(last));
    stop.store(true, Ordering::Relaxed);
    h.join().unwrap();
    (s, last)
}

#[test]
fn moves_after_a_probe_start_from_where_the_machine_stopped() {
    let (r, b) = run(MACHINE, "G38.2 Z-20 F100\nG91 G0 Z5\nG90 G1 X3 F600\n");
    let (s, _) = r.unwrap();
    // Relative Z5 from the stop, not from the probe's target −20.
    let (stopped, _) = contact(MACHINE, "G38.2 Z-20 F100\n");
    assert_eq!(s.position[2], stopped.position[2] + 5_000);
    assert_eq!(s.position[0], 3_000);
    assert_eq!(b.pins.position[2], i64::from(stopped.steps[2]) + 2_000);
}

#[test]
fn g38_2_without_contact_stops_the_job_and_g38_3_carries_on() {
    let (r, _) = run(MACHINE, "G38.2 Z-5 F100\nG1 X10 F600\n");
    assert!(
        matches!(r, Err(SessionError::NoContact { line: 1 })),
        "{r:?}"
    );
    let (r, _) = run(MACHINE, "G38.3 Z-5 F100\nG1 X10 F600\n");
    let (s, _) = r.unwrap();
    assert_eq!((s.position[0], s.position[2]), (10_000, -5_000));
}

#[test]
fn g38_4_moves_away_until_the_probe_opens() {
    // The probe touches the work at power-on (the surface at Z 0).
    let cfg = MACHINE.replace("probe_z = -7.25", "probe_z = 0.0");
    let (_, result) = contact(&cfg, "G38.4 Z5 F100\n");
    assert!(result.contact);
    assert_eq!(result.position[2], 3, "the first step up opens it (2.5 µm)");
}

#[test]
fn a_queued_command_sent_during_a_cycle_is_refused_as_busy() {
    let cfg = MachineConfig::from_toml("paw.toml", MACHINE).unwrap();
    let (mut client, stop, h) = common::sim_machine(false, false, None, cfg.sim);
    let t = Duration::from_secs(10);
    for c in job::configure(&cfg, SIM_TICK_HZ) {
        client.send(c, t).unwrap();
    }
    let probe = job_of(&cfg, "G38.2 Z-20 F100\n").commands().pop().unwrap();
    assert!(matches!(probe, Command::Probe(_)));
    client.send(probe, t).unwrap();
    let mv = Command::Move(LinearMove {
        target: [1_000, 0, 0, 0],
        feed: 600_000,
        ramp: 0,
        entry: 0,
        exit: 0,
    });
    let index = client.send(mv, t).unwrap();
    client.wait_idle().unwrap();
    assert_eq!(client.errors, vec![(index, ErrorCode::Busy)]);
    assert!(client.probed.is_some_and(|p| p.1.contact));
    stop.store(true, Ordering::Relaxed);
    let b = h.join().unwrap();
    assert_eq!(b.pins.position[0], 0, "the refused move did not run");
}

#[test]
fn paw_send_homes_probes_and_reports_the_contact_as_probe_mm() {
    let dir = common::scratch("homing");
    let (cfg, gcode, report) = (
        dir.join("machine.toml"),
        dir.join("probe.gcode"),
        dir.join("r.json"),
    );
    // No homing of Z here: its switch is 7.5 mm up, so machine Z is where the board started.
    std::fs::write(&cfg, MACHINE).unwrap();
    std::fs::write(&gcode, "G28 X Y\nG1 X10 Y10 F3000\nG38.2 Z-20 F100\nM114\n").unwrap();
    let (g, c) = (gcode.to_str().unwrap(), cfg.to_str().unwrap());
    let send = |more: &[&str]| {
        let args: Vec<&str> = ["send", g, "--config", c, "--quiet"]
            .into_iter()
            .chain(more.iter().copied())
            .collect();
        common::paw(&args)
    };
    let o = send(&["--report", report.to_str().unwrap()]);
    assert!(o.status.success(), "{}", String::from_utf8_lossy(&o.stderr));
    let v: serde_json::Value =
        serde_json::from_str(&std::fs::read_to_string(&report).unwrap()).unwrap();
    let z = v["probe_mm"]["z"].as_f64().unwrap();
    assert!((z + 7.25).abs() <= 0.0025, "probe_mm.z = {z}");
    assert_eq!(v["probe_mm"]["x"].as_f64(), Some(10.0));
    // A probe that touches nothing ends the job with exit 1, naming the line.
    std::fs::write(&gcode, "G1 X1 F600\nG38.2 Z-3 F100\nG1 X2\n").unwrap();
    let o = send(&[]);
    let err = String::from_utf8_lossy(&o.stderr);
    assert_eq!(o.status.code(), Some(1), "{err}");
    assert!(
        err.contains("probe.gcode: line 2: the probe did not change"),
        "{err}"
    );
}

#[test]
fn a_pull_off_the_seek_cannot_stop_within_or_an_unordered_switch_is_refused_by_the_config() {
    let e = MachineConfig::from_toml("m.toml", "[axis.z]\nendstop = \"max\"\npull_off = 0.1\n")
        .unwrap_err();
    assert_eq!(e.key(), Some("axis.z.pull_off"), "{e}");
    assert!(e.to_string().contains("0.364 mm the seek"), "{e}");
    // Without a switch the homing keys are not checked (a slow Z without homing is fine).
    MachineConfig::from_toml("m.toml", "[axis.z]\nmax_accel = 10\n").unwrap();
    let e = MachineConfig::from_toml(
        "m.toml",
        "homing_order = [\"x\"]\n[axis.y]\nendstop = \"min\"\n",
    )
    .unwrap_err();
    assert_eq!(e.key(), Some("homing_order"), "{e}");
    assert!(
        e.to_string()
            .contains("homing_order: axis y has an endstop"),
        "{e}"
    );
}

#[test]
fn homing_with_hard_limits_armed_does_not_trip_on_the_switch_it_homes_on() {
    let (r, _) = run(
        &format!("hard_limits = true\n{MACHINE}"),
        "G28\nG1 X5 F3000\n",
    );
    let (s, _) = r.unwrap();
    assert_eq!(s.state, MachineState::Idle);
    assert_eq!(s.position[0], 5_000);
}

#[test]
fn paw_status_prints_the_last_probe_of_the_board_that_paw_sim_serves() {
    let dir = common::scratch("status-probe");
    let (cfg, gcode) = (dir.join("machine.toml"), dir.join("p.gcode"));
    std::fs::write(&cfg, MACHINE).unwrap();
    std::fs::write(&gcode, "G38.3 Z-10 F200\n").unwrap();
    let sim = common::Sim::start(&["--config", cfg.to_str().unwrap()]);
    let (g, c) = (gcode.to_str().unwrap(), cfg.to_str().unwrap());
    let o = common::paw(&["send", g, "--port", &sim.path, "--config", c, "--quiet"]);
    assert!(o.status.success(), "{}", String::from_utf8_lossy(&o.stderr));
    let o = common::paw(&["status", "--port", &sim.path]);
    let out = String::from_utf8_lossy(&o.stdout);
    assert!(out.contains("probe: X0.000 Y0.000 Z-7.25"), "{out}");
    assert!(out.contains("(contact)"), "{out}");
}

#[test]
fn homing_through_a_paced_115200_line_on_the_wall_clock_ends_exactly_at_home() {
    let cfg = MachineConfig::from_toml("paw.toml", MACHINE).unwrap();
    let job = job_of(&cfg, "G28 X\n");
    let (mut client, stop, h) = common::sim_machine(true, false, Some(115_200), cfg.sim);
    let (s, _) = stream(&mut client, &job, &Silent, &AtomicBool::new(false)).unwrap();
    stop.store(true, Ordering::Relaxed);
    let b = h.join().unwrap();
    assert_eq!(s.position[0], 0);
    assert_eq!(b.pins.position[0], -1_000 + 160);
}
