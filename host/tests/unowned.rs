//! A board is never left running unowned, never planned from mid-motion, and never waited on
//! for ever: `paw send` processes against `paw sim` on the wall clock — killed, terminated,
//! frozen, or left with nothing to resume a pause.

mod common;

use std::path::PathBuf;
use std::process::{Child, Command, Output, Stdio};
use std::time::{Duration, Instant};

use common::{paw, scratch, Sim};

fn file(tag: &str, text: &str) -> PathBuf {
    let p = scratch(tag).join(format!("{tag}.gcode"));
    std::fs::write(&p, text).unwrap();
    p
}

/// A 10 s move on X and a few short ones after it.
fn long_job() -> PathBuf {
    let mut g = String::from("G1 X100 F600\n");
    for i in 1..=20 {
        g.push_str(&format!("G1 X{:.1}\n", 100.0 - f64::from(i) * 0.1));
    }
    file("long", &g)
}

fn spawn_paw(args: &[&str]) -> Child {
    Command::new(env!("CARGO_BIN_EXE_paw"))
        .args(args)
        .stdin(Stdio::null())
        .stdout(Stdio::piped())
        .stderr(Stdio::piped())
        .spawn()
        .unwrap()
}

/// Waits for `child` at most `limit`; its output and how long it took.
fn finish_within(mut child: Child, limit: Duration) -> (Output, Duration) {
    let start = Instant::now();
    while child.try_wait().unwrap().is_none() {
        if start.elapsed() > limit {
            let _ = child.kill();
            panic!("still running after {limit:?}");
        }
        std::thread::sleep(Duration::from_millis(20));
    }
    (child.wait_with_output().unwrap(), start.elapsed())
}

fn signal(pid: u32, sig: &str) {
    let ok = Command::new("kill")
        .args([sig, &pid.to_string()])
        .status()
        .unwrap()
        .success();
    assert!(ok, "kill {sig} {pid}");
}

/// Leaves [`long_job`] running on `sim` without its sender: `paw send` (with `args`) killed
/// (SIGKILL) `ms` into it. The instant of the kill.
fn orphan(sim: &Sim, args: &[&str], ms: u64) -> Instant {
    let long = long_job();
    let mut send = vec![
        "send",
        long.to_str().unwrap(),
        "--port",
        &sim.path,
        "--quiet",
    ];
    send.extend_from_slice(args);
    let mut first = spawn_paw(&send);
    std::thread::sleep(Duration::from_millis(ms));
    first.kill().unwrap();
    let killed = Instant::now();
    first.wait().unwrap();
    killed
}

fn report(path: &std::path::Path) -> serde_json::Value {
    serde_json::from_str(&std::fs::read_to_string(path).unwrap()).unwrap()
}

#[test]
fn a_job_left_running_by_a_killed_sender_is_refused_and_flush_runs_from_where_it_stands() {
    let sim = Sim::start(&["--realtime"]);
    orphan(&sim, &[], 1500);
    let rel = file("rel", "G91\nG1 X10 F600\n");
    // Every door onto the board refuses it: paw send, and paw serve for a G-code sender.
    for args in [
        vec!["send", rel.to_str().unwrap(), "--port", &sim.path],
        vec!["serve", "--grbl", "--port", &sim.path],
    ] {
        let o = paw(&args);
        let err = String::from_utf8_lossy(&o.stderr);
        assert!(!o.status.success(), "{args:?}");
        assert!(
            err.contains("running a job from another sender") && err.contains("--flush"),
            "{args:?}: {err}"
        );
    }
    let r = scratch("flush").join("r.json");
    let o = paw(&[
        "send",
        rel.to_str().unwrap(),
        "--port",
        &sim.path,
        "--flush",
        "--report",
        r.to_str().unwrap(),
    ]);
    assert!(o.status.success(), "{}", String::from_utf8_lossy(&o.stderr));
    let v = report(&r);
    let start = v["start_position_mm"]["x"].as_f64().unwrap();
    let end = v["final_position_mm"]["x"].as_f64().unwrap();
    assert!(start > 5.0 && start < 100.0, "flushed at X{start}");
    assert!((end - start - 10.0).abs() < 1e-9, "X{start} -> X{end}");
    for k in ["y", "z"] {
        assert_eq!(v["final_position_mm"][k].as_f64(), Some(0.0), "{k} moved");
    }
}

#[test]
fn with_host_timeout_ms_the_board_holds_within_half_a_second_of_its_sender_dying() {
    let dir = scratch("watchdog");
    let trace = dir.join("trace.csv");
    let sim = Sim::start(&["--realtime", "--trace", trace.to_str().unwrap()]);
    let zero = Instant::now();
    let cfg = dir.join("machine.toml");
    std::fs::write(&cfg, "host_timeout_ms = 500\n").unwrap();
    let killed = orphan(&sim, &["--config", cfg.to_str().unwrap()], 1500);
    // The board stands idle with its queue dropped: asked until it says so (a busy machine
    // runs the realtime board late; when it stopped is the trace's to say, in board time).
    let mut out = String::new();
    for _ in 0..120 {
        std::thread::sleep(Duration::from_millis(500));
        let o = paw(&["status", "--port", &sim.path]);
        out = String::from_utf8_lossy(&o.stdout).into_owned();
        if out.contains("state Idle") {
            break;
        }
    }
    assert!(
        out.contains("state Idle") && out.contains("queue 0"),
        "{out}"
    );
    let csv = std::fs::read_to_string(&trace).unwrap();
    let last = csv
        .lines()
        .skip(1)
        .filter_map(|l| l.split(',').next()?.parse::<u64>().ok())
        .max()
        .unwrap();
    let hz = f64::from(paw_host::SIM_TICK_HZ);
    let kill_tick = killed.duration_since(zero).as_secs_f64() * hz;
    // 500 ms of silence, then a stop from 10 mm/s at 2000 mm/s² (5 ms), and 60 ms for the
    // board's clock starting before this test could note it.
    let bound = kill_tick + (0.5 + 0.005 + 0.06) * hz;
    assert!(
        (last as f64) <= bound,
        "last step {:.3} s after the kill",
        (last as f64 - kill_tick) / hz
    );
    assert!(last as f64 > kill_tick, "it stopped before the kill");
}

#[test]
fn a_frozen_board_fails_the_send_within_10_s_naming_what_it_waited_for() {
    let sim = Sim::start(&["--realtime"]);
    let long = long_job();
    let child = spawn_paw(&[
        "send",
        long.to_str().unwrap(),
        "--port",
        &sim.path,
        "--quiet",
    ]);
    std::thread::sleep(Duration::from_millis(1000));
    signal(sim.child.id(), "-STOP");
    let (o, took) = finish_within(child, Duration::from_secs(30));
    signal(sim.child.id(), "-CONT");
    let err = String::from_utf8_lossy(&o.stderr);
    assert!(!o.status.success());
    assert!(took < Duration::from_secs(10), "gave up after {took:?}");
    assert!(
        err.contains("stopped answering while paw waited for"),
        "{err}"
    );
}

#[test]
fn a_50_s_move_and_40_more_stream_to_the_end_through_a_board_that_answers() {
    let mut g = String::from("G1 X50 F60\n");
    for i in 1..=40 {
        g.push_str(&format!("G1 X{:.1} F600\n", 50.0 - f64::from(i) * 0.1));
    }
    let f = file("fifty", &g);
    let r = scratch("fifty").join("r.json");
    let child = spawn_paw(&[
        "send",
        f.to_str().unwrap(),
        "--realtime",
        "--quiet",
        "--report",
        r.to_str().unwrap(),
    ]);
    let (o, _) = finish_within(child, Duration::from_secs(600));
    assert!(o.status.success(), "{}", String::from_utf8_lossy(&o.stderr));
    let v = report(&r);
    assert_eq!(v["moves_finished"].as_u64(), Some(41));
    assert_eq!(v["final_position_steps"]["x"].as_i64(), Some(46 * 80));
}

#[test]
fn ctrl_c_and_sigterm_stop_the_job_behind_a_full_queue_in_m400_and_in_an_m0_pause() {
    let m400 = file("m400", "G1 X30 F600\nM400\nG1 X0\n");
    let m0 = file("m0-held", "G1 X3 F600\nM0\nG1 X50\n");
    let long = long_job();
    // (the file, where X may stand once stopped 1.5 s in)
    let cases = [(&long, 5.0..30.0), (&m400, 5.0..30.0), (&m0, 3.0..3.0001)];
    for sig in ["-INT", "-TERM"] {
        for (gcode, stands) in cases.clone() {
            let r = scratch("signals").join("r.json");
            let _ = std::fs::remove_file(&r);
            let mut child = Command::new(env!("CARGO_BIN_EXE_paw"))
                .args(["send", gcode.to_str().unwrap(), "--realtime", "--quiet"])
                .args(["--report", r.to_str().unwrap()])
                // Open and silent: the M0 pause waits for a control line that never comes.
                .stdin(Stdio::piped())
                .stdout(Stdio::piped())
                .stderr(Stdio::piped())
                .spawn()
                .unwrap();
            let stdin = child.stdin.take();
            std::thread::sleep(Duration::from_millis(1500));
            signal(child.id(), sig);
            let (o, took) = finish_within(child, Duration::from_secs(30));
            drop(stdin);
            let what = format!("{sig} in {}", gcode.display());
            assert!(!o.status.success(), "{what}");
            // (The 50 ms are measured against the board's clock in tests/control.rs.)
            assert!(
                took < Duration::from_secs(5),
                "{what}: took {took:?} to stop"
            );
            let v = report(&r);
            assert_eq!(v["interrupted"].as_bool(), Some(true), "{what}");
            let x = v["final_position_mm"]["x"].as_f64().unwrap();
            assert!(stands.contains(&x), "{what}: stopped at X{x}");
        }
    }
}

#[test]
fn a_pause_with_nothing_to_resume_it_ends_instead_of_waiting_for_ever() {
    let m0 = file("m0", "G1 X1 F600\nM0\nG1 X2\n");
    // stdin at its end at once, and a hold with nothing after it.
    for input in [&b""[..], b"hold\n"] {
        let o = common::paw_fed(&["send", m0.to_str().unwrap()], &[(0, input)]);
        let err = String::from_utf8_lossy(&o.stderr);
        assert!(!o.status.success(), "{err}");
        assert!(err.contains("no way to resume"), "{err}");
    }
    // The program on stdin leaves no room for a control line: refused before anything moves.
    let text = std::fs::read(&m0).unwrap();
    let o = common::paw_fed(&["send", "-"], &[(0, &text[..])]);
    let err = String::from_utf8_lossy(&o.stderr);
    assert!(!o.status.success());
    assert!(
        err.contains(":2: M0 pauses until `resume`") && err.contains("nothing sent"),
        "{err}"
    );
}

#[test]
fn resume_waits_for_the_other_job_and_sigterm_stops_the_machine_and_sends_nothing() {
    let sim = Sim::start(&["--realtime"]);
    orphan(&sim, &[], 1000);
    let rel = file("rel-resume", "G91\nG1 X10 F600\n");
    let waiting = spawn_paw(&[
        "send",
        rel.to_str().unwrap(),
        "--port",
        &sim.path,
        "--resume",
        "--quiet",
    ]);
    std::thread::sleep(Duration::from_millis(1500));
    signal(waiting.id(), "-TERM");
    let (o, took) = finish_within(waiting, Duration::from_secs(30));
    let err = String::from_utf8_lossy(&o.stderr);
    assert!(!o.status.success());
    // Well short of the 7.5 s the other job had left (a wait behind it would take those), with
    // room for a machine busy enough to run the realtime board late; where the machine stood
    // when it stopped is the physical check below.
    assert!(took < Duration::from_secs(5), "took {took:?}");
    assert!(
        err.contains("stopped by the operator before the job began"),
        "{err}"
    );
    // A stop stops the machine: the other job braked and was dropped where it stood (2.5 s
    // into its 10 mm/s move), and nothing of this one was sent.
    let (out, x) = common::status_x(&sim.path);
    assert!(
        out.contains("state Idle") && out.contains("queue 0"),
        "{out}"
    );
    assert!(x > 15.0 && x < 40.0, "X{x}");
}
