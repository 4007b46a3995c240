//! Jogging through the via-point streamer, with scripted keys against the simulated board.

mod common;

use std::sync::atomic::Ordering;
use std::time::Duration;

use paw_gcode::MachineConfig;
use paw_host::jog::Jogger;
use paw_host::session::serve_in_thread;
use paw_host::Client;
use paw_proto::msg::{Command, MachineState};
use paw_proto::transport::memory_pair;

#[test]
fn holding_right_for_a_second_at_10_mm_s_jogs_10_mm_and_stops_on_release() {
    let mut jog = Jogger::new([0.0; 3], 0.1, 10.0).unwrap();
    let mut cmds = Vec::new();
    for _ in 0..10 {
        cmds.extend(jog.step([1, 0, 0]).unwrap());
    }
    cmds.extend(jog.step([0, 0, 0]).unwrap()); // release: one stopping segment
    assert!(
        jog.step([0, 0, 0]).unwrap().is_none(),
        "at rest nothing more is sent"
    );
    assert_eq!(cmds.len(), 11);
    let Command::Segment(last) = cmds[10] else {
        panic!()
    };
    assert_eq!(last.end_velocity, [0; 4]);
    assert_eq!(last.end[0], 10_000);

    let (host, dev) = memory_pair();
    let (stop, h) = serve_in_thread(dev, paw_host::SimOptions::default());
    let mut client = Client::new(host);
    let t = Duration::from_secs(10);
    client.connect(t).unwrap();
    for c in paw_gcode::job::configure(&MachineConfig::default(), paw_host::SIM_TICK_HZ) {
        client.send(c, t).unwrap();
    }
    for c in cmds {
        client.send(c, t).unwrap();
    }
    let s = client.wait_idle().unwrap();
    stop.store(true, Ordering::Relaxed);
    h.join().unwrap().unwrap();
    assert!(client.errors.is_empty(), "{:?}", client.errors);
    assert_eq!(s.state, MachineState::Idle);
    assert_eq!(s.steps[0], 800, "10 mm at 80 steps/mm");
    assert_eq!(s.position, [10_000, 0, 0, 0]);
}

#[test]
fn diagonal_and_z_jogs_follow_every_held_key() {
    let mut jog = Jogger::new([5.0, 5.0, 5.0], 0.05, 20.0).unwrap();
    for _ in 0..4 {
        jog.step([1, -1, 0]).unwrap();
    }
    jog.step([0, 0, 1]).unwrap();
    let t = jog.target();
    assert!((t[0] - 9.0).abs() < 1e-9 && (t[1] - 1.0).abs() < 1e-9 && (t[2] - 6.0).abs() < 1e-9);
}

#[test]
fn jog_lines_move_exactly_the_jog_and_leave_the_boards_axis_settings_alone() {
    let dir = common::scratch("jog");
    let (cfg, file) = (dir.join("fine.toml"), dir.join("to10.gcode"));
    // A fine X: 1280 µsteps per mm (not the default 80).
    std::fs::write(&cfg, "[axis.x]\nsteps_per_mm = 1280.0\nmax_feed = 900.0\n").unwrap();
    std::fs::write(&file, "G1 X10 F900\n").unwrap();
    let sim = common::Sim::start(&[]);
    let (f, c) = (file.to_str().unwrap(), cfg.to_str().unwrap());
    let o = common::paw(&["send", f, "--port", &sim.path, "--config", c, "--quiet"]);
    assert!(o.status.success(), "{}", String::from_utf8_lossy(&o.stderr));
    let jogs: &[u8] = b"X 1\nY -0.5\nX -0.25\n";
    let o = common::paw_fed(&["jog", "--port", &sim.path, "--config", c], &[(0, jogs)]);
    let out = String::from_utf8_lossy(&o.stdout);
    assert!(
        o.status.success(),
        "{out} {}",
        String::from_utf8_lossy(&o.stderr)
    );
    assert_eq!(
        out.lines().collect::<Vec<_>>(),
        [
            "at X11.000 Y0.000 Z0.000 E0.000",
            "at X11.000 Y-0.500 Z0.000 E0.000",
            "at X10.750 Y-0.500 Z0.000 E0.000"
        ]
    );
    // Still 1280 steps per mm on X: 10.75 mm is 13 760 steps.
    let o = common::paw(&["status", "--port", &sim.path]);
    let status = String::from_utf8_lossy(&o.stdout);
    assert!(status.contains("steps [13760, -40, 0, 0]"), "{status}");
}

#[test]
fn on_a_terminal_a_chosen_step_size_jogs_exactly_one_step_per_arrow_press() {
    let sim = common::Sim::start(&[]);
    // `3`: steps of 1 mm; right arrow twice; `2`: 0.1 mm; up arrow; `q`.
    // The first key once `paw jog` surely reads the terminal raw (a loaded machine starts it
    // slowly: keys typed before that sit in the line discipline's cooked buffer).
    let keys: Vec<(u64, &[u8])> = [&b"3"[..], b"\x1b[C", b"\x1b[C", b"2", b"\x1b[A", b"q"]
        .into_iter()
        .enumerate()
        .map(|(i, k)| (if i == 0 { 1500 } else { 300 }, k))
        .collect();
    let o = common::paw_on_terminal(&["jog", "--port", &sim.path], &keys);
    let out = String::from_utf8_lossy(&o.stdout);
    assert!(out.contains("at X2.000 Y0.100 Z0.000"), "{out}");
    // The board was never configured: its own 1280 steps/mm stay, and the jog is exact there.
    let o = common::paw(&["status", "--port", &sim.path]);
    let status = String::from_utf8_lossy(&o.stdout);
    assert!(status.contains("steps [2560, 128, 0, 0]"), "{status}");
}

/// Sends 30 jog segments (a key held right) as fast as the host makes them to a board on the
/// wall clock, paced or not; the most segments ever sent and not finished, and where it ended.
fn jog_ahead(paced: bool) -> (u32, i32) {
    let (mut client, stop, h) = common::sim_board(true, false);
    client.connect(Duration::from_secs(5)).unwrap();
    let t = Duration::from_secs(10);
    let mut jog = Jogger::new([0.0; 3], 0.05, 10.0).unwrap();
    let mut pacer = paw_host::jog::Pacer::new();
    let mut worst = 0;
    let mut sent = Vec::new();
    for i in 0..31 {
        let held = if i < 30 { [1, 0, 0] } else { [0, 0, 0] };
        let cmd = jog.step(held).unwrap().unwrap();
        let index = if paced {
            pacer.send(&mut client, cmd, t).unwrap()
        } else {
            client.send(cmd, t).unwrap()
        };
        sent.push(index);
        // Segments only: the status queries a wait sends between them have indices too.
        let waiting = sent
            .iter()
            .filter(|&&i| client.last_finished.is_none_or(|f| i > f))
            .count() as u32;
        worst = worst.max(waiting);
    }
    let s = client.wait_idle().unwrap();
    stop.store(true, Ordering::Relaxed);
    h.join().unwrap();
    (worst, s.position[0])
}

#[test]
fn a_paced_jog_never_has_more_than_one_segment_waiting_so_its_lag_stays_within_t_nav_and_a_segment()
{
    let (worst, x) = jog_ahead(true);
    // The running segment, one waiting, and the one just sent.
    assert!(worst <= 3, "{worst} segments sent and not finished");
    assert_eq!(x, 15_000, "30 periods of 0.05 s at 10 mm/s: 15 mm");
    // Unpaced, a host that runs ahead queues them all: a lag of many T_nav.
    let (worst, x) = jog_ahead(false);
    assert!(worst > 10, "{worst}");
    assert_eq!(x, 15_000);
}

/// `paw jog --arm` fed `lines` (each after its delay, ms), with `--report`: the report. It
/// must exit 0 unless `refusals` targets were refused, and then exit 1 saying how many.
fn jog_arm(lines: &[(u64, &str)], extra: &[&str], refusals: usize) -> serde_json::Value {
    let report = std::env::temp_dir().join(format!("paw-jogarm-{}.json", std::process::id()));
    let r = report.display().to_string();
    let mut args = vec![
        "jog",
        "--arm",
        "../examples/arm-line.toml",
        "--t-nav",
        "0.1",
        "--report",
        &r,
    ];
    args.extend_from_slice(extra);
    let owned: Vec<(u64, Vec<u8>)> = lines
        .iter()
        .map(|(ms, l)| (*ms, format!("{l}\n").into_bytes()))
        .collect();
    let input: Vec<(u64, &[u8])> = owned.iter().map(|(ms, b)| (*ms, b.as_slice())).collect();
    let o = common::paw_fed(&args, &input);
    let (out, err) = (
        String::from_utf8_lossy(&o.stdout),
        String::from_utf8_lossy(&o.stderr),
    );
    if refusals == 0 {
        assert!(o.status.success(), "{out}\n{err}");
    } else {
        assert_eq!(o.status.code(), Some(1), "{out}\n{err}");
        assert!(err.contains(&format!("{refusals} of ")), "{err}");
    }
    serde_json::from_str(&std::fs::read_to_string(&report).unwrap()).unwrap()
}

#[test]
fn scripted_arm_jog_reaches_each_target_refuses_the_unreachable_and_lags_at_most_t_nav_and_a_segment(
) {
    // The example's arm (500/400/100 mm) starts at its first keypoint, (200, 300, -90°).
    let r = jog_arm(
        &[
            // Each line a second or more after the move before it ended on an idle machine:
            // room for a loaded one.
            (1500, "x+ 20"),
            (1500, "goto 450 300 -90"),
            (3000, "goto 2000 0 0"),
            (300, "y- 10"),
            (1500, "phi+ 10"),
            (2000, "quit"),
        ],
        &["--speed", "200"],
        1,
    );
    let t = r["targets"].as_array().unwrap();
    assert_eq!(t.len(), 5, "{r}");
    let goal = |i: usize| floats(&t[i]["goal"]);
    assert_eq!(goal(0), [220.0, 300.0, -90.0]);
    assert_eq!(goal(1), [450.0, 300.0, -90.0]);
    // Out of reach (1 000 mm is the most these links reach): refused, the goal unchanged.
    assert!(
        t[2]["refused"].as_str().unwrap().contains("unreachable"),
        "{r}"
    );
    assert_eq!(goal(2), goal(1));
    assert_eq!(goal(3), [450.0, 290.0, -90.0]);
    assert_eq!(goal(4), [450.0, 290.0, -80.0]);
    // Reached within what the steps resolve: half a step (1/88.9°) per joint moves the tool at
    // most (l1 + l2 + l3 + l2 + l3 + l3)·δ/2 and φ 3·δ/2.
    let half_step = (1.8 / 16.0 / 10.0 / 2.0f64).to_radians();
    let (tol_mm, tol_deg) = (
        (1000.0 + 500.0 + 100.0) * half_step,
        3.0 * half_step.to_degrees(),
    );
    for i in [0, 1, 3, 4] {
        let at = floats(&t[i]["reached"]);
        let g = goal(i);
        assert!(
            (at[0] - g[0]).hypot(at[1] - g[1]) <= tol_mm,
            "target {i}: {at:?} vs {g:?}"
        );
        assert!(
            (at[2] - g[2]).abs() <= tol_deg,
            "target {i}: {at:?} vs {g:?}"
        );
    }
    // The lag from a line to the board moving towards it: at most T_nav (the next via point)
    // and one segment (the one the board runs), plus the board's 1 ms service round, the
    // link's few ms and the scheduling of a loaded machine (the host and the wall-clock board
    // share its two cores with whatever else runs). Unpaced, the lag is many T_nav
    // (`a_paced_jog_never_has_more_than_one_segment_waiting…` counts the segments exactly).
    for i in [0, 1, 3, 4] {
        let lag = t[i]["lag_s"].as_f64().unwrap();
        assert!(lag <= 0.1 + 0.1 + 0.2, "target {i}: lag {lag} s");
    }
    assert!(r["errors"].as_array().unwrap().is_empty(), "{r}");
}

#[test]
fn a_pads_sticks_read_as_deflections_past_a_dead_zone_with_y_up_positive() {
    use paw_host::arm_jog::{Pad, PadEvent, PadRange};
    let mut pad = Pad::new([PadRange::XPAD_STICK; 3]);
    let axis = |code, value| PadEvent::Axis { code, value };
    pad.feed(axis(0x00, 32767));
    pad.feed(axis(0x01, -32768)); // pushed up
    pad.feed(axis(0x03, 2000)); // inside the dead zone
    assert_eq!(pad.held(), [1.0, 1.0, 0.0]);
    pad.feed(axis(0x00, 16384)); // half way: (0.5 - 0.1) / 0.9 of full
    assert!((pad.held()[0] - 0.4 / 0.9).abs() < 1e-3, "{:?}", pad.held());
    pad.feed(axis(0x10, 1)); // a hat axis paw does not use
    assert!(!pad.quit());
    pad.feed(PadEvent::Button {
        code: 0x13b,
        pressed: true,
    });
    assert!(pad.quit());
}

/// `paw jog --arm` at `speed` mm/s steered by a pad `script` (`MS CODE VALUE` lines): the report.
fn pad_jog(script: &str, speed: &str) -> serde_json::Value {
    let file = common::scratch("pad").join(format!("pad-{speed}.txt"));
    std::fs::write(&file, script).unwrap();
    let path = file.display().to_string();
    jog_arm(&[], &["--speed", speed, "--gamepad-script", &path], 0)
}

/// The numbers of a JSON array.
fn floats(v: &serde_json::Value) -> Vec<f64> {
    v.as_array()
        .unwrap_or_else(|| panic!("not an array: {v}"))
        .iter()
        .map(|x| x.as_f64().unwrap())
        .collect()
}

#[test]
fn a_scripted_pad_steers_the_tool_at_the_jog_speed_and_stops_it_at_the_edge_of_its_reach() {
    // Full right for 1 s, centred for half a second, then Start.
    let r = pad_jog("0 ABS_X 32767\n1000 ABS_X 0\n500 BTN_START 1\n", "50");
    let p = floats(&r["final_pose"]);
    // From (200, 300, -90°): 50 mm/s for 1 s, ten periods of 5 mm (the script's events are
    // all queued before the first period, so none applies a period late on a busy machine).
    assert!((p[0] - 250.0).abs() <= 0.05, "{p:?}");
    assert!(
        (p[1] - 300.0).abs() < 0.2 && (p[2] + 90.0).abs() < 0.02,
        "{p:?}"
    );
    assert_eq!(r["pad_refusals"], 0);
    // Held right for 8 s at 200 mm/s (3 s would do on an idle machine): the wrist (100 mm
    // above the tool) reaches 900 mm, so at y = 300 the tool stops before x = √(900² − 400²)
    // ≈ 806.
    let r = pad_jog("0 ABS_X 32767\n8000 ABS_X 0\n500 BTN_START 1\n", "200");
    let x = r["final_pose"][0].as_f64().unwrap();
    let reach = (900.0f64.powi(2) - 400.0f64.powi(2)).sqrt();
    assert!(
        x <= reach + 0.2 && x > reach - 25.0,
        "stopped at x = {x}, reach {reach}"
    );
    assert!(r["pad_refusals"].as_u64().unwrap() >= 1, "{r}");
    assert!(r["errors"].as_array().unwrap().is_empty(), "{r}");
}

#[test]
fn a_stop_line_stops_a_jog_while_it_runs_and_the_jogs_typed_before_it_are_dropped() {
    // 50 mm at 1000 mm/min is 3 s on the wall-clock board; `stop` comes 1.5 s in, behind
    // another jog typed meanwhile.
    let sim = common::Sim::start(&["--realtime"]);
    let o = common::paw_fed(
        &["jog", "--port", &sim.path],
        &[(0, b"X 50\n"), (400, b"Y 5\n"), (1100, b"stop\n")],
    );
    let (out, err) = (
        String::from_utf8_lossy(&o.stdout),
        String::from_utf8_lossy(&o.stderr),
    );
    assert!(o.status.success(), "{out} {err}");
    assert!(err.contains("stopped"), "{err}");
    let (status, x) = common::status_x(&sim.path);
    // 1.5 s at 16.7 mm/s at most (less on a loaded machine, where the jog starts later); the
    // Y jog never ran.
    assert!(x < 30.0, "X{x}: {status}");
    assert!(status.contains("Y 0.000"), "{status}");
}
