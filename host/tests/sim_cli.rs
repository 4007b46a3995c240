//! `paw sim` serves a board on a pseudo-terminal that another process (`paw status`) can use.

mod common;

use common::{paw, Sim};

#[test]
fn paw_status_reads_the_board_that_paw_sim_serves_on_a_pseudo_terminal() {
    let sim = Sim::start(&["--seconds", "20"]);
    assert!(sim.path.starts_with("/dev/pts/"), "{}", sim.path);
    let out = paw(&["status", "--port", &sim.path]);
    let text = String::from_utf8_lossy(&out.stdout);
    assert!(
        out.status.success(),
        "{}",
        String::from_utf8_lossy(&out.stderr)
    );
    assert!(
        text.contains("tick 200000 Hz") && text.contains("state Idle"),
        "{text}"
    );
}

#[test]
fn paw_status_on_a_port_nobody_serves_fails_with_a_clear_message() {
    let out = paw(&["status", "--port", "/dev/nonexistent-paw"]);
    assert_eq!(out.status.code(), Some(1));
    assert!(String::from_utf8_lossy(&out.stderr).contains("/dev/nonexistent-paw"));
}

#[test]
fn paw_sim_trace_records_every_step_of_a_move() {
    use paw_host::Client;
    use paw_host::SerialTransport;
    use paw_proto::msg::{Command, LinearMove};
    use std::time::Duration;

    let file = std::env::temp_dir().join(format!("paw-trace-{}.csv", std::process::id()));
    let sim = Sim::start(&["--seconds", "4", "--trace", file.to_str().unwrap()]);
    let t = Duration::from_secs(3);
    let mut client = Client::new(SerialTransport::open(&sim.path, 115_200).unwrap());
    client.connect(t).unwrap();
    let mv = LinearMove {
        target: [1_000, -500, 0, 0],
        feed: 3_000_000,
        ramp: 0,
        entry: 0,
        exit: 0,
    };
    client.send(Command::Move(mv), t).unwrap();
    let s = client.wait_idle().unwrap();
    assert_eq!(s.steps, [1280, -640, 0, 0]);
    sim.wait();
    let text = std::fs::read_to_string(&file).unwrap();
    let rows: Vec<&str> = text.lines().collect();
    assert_eq!(
        rows[0], "tick,channel,value",
        "one header for steps, outputs and switches"
    );
    assert_eq!(rows.iter().filter(|r| r.ends_with(",x,1")).count(), 1280);
    assert_eq!(rows.iter().filter(|r| r.ends_with(",y,-1")).count(), 640);
    assert_eq!(rows.len(), 1 + 1280 + 640);
}

#[test]
fn paw_ports_lists_the_machines_serial_ports_and_exits_zero() {
    let o = paw(&["ports"]);
    assert!(o.status.success(), "{}", String::from_utf8_lossy(&o.stderr));
    // Each line is a path, a tab and what it is; none at all is said on stderr instead.
    let out = String::from_utf8_lossy(&o.stdout);
    assert!(out.lines().all(|l| l.contains('\t')), "{out}");
    if out.is_empty() {
        assert!(String::from_utf8_lossy(&o.stderr).contains("no serial ports"));
    }
}

#[test]
fn the_bootloaders_faults_are_reachable_from_the_command_line() {
    let sim = Sim::start(&["--bootloader", "--nack-write", "0", "--seconds", "20"]);
    let bin = std::env::temp_dir().join(format!("paw-nack-{}.bin", std::process::id()));
    std::fs::write(&bin, [0x22; 512]).unwrap();
    let o = paw(&[
        "flash",
        bin.to_str().unwrap(),
        "--port",
        &sim.path,
        "--address",
        "0x08000000",
        "--quiet",
    ]);
    let err = String::from_utf8_lossy(&o.stderr);
    assert_eq!(o.status.code(), Some(1), "{err}");
    assert!(err.contains("NACK") && err.contains("0x08000000"), "{err}");
}

#[test]
fn a_realtime_board_keeps_its_clock_running_while_idle_so_the_trace_shows_the_wait() {
    use paw_host::Client;
    use paw_host::SerialTransport;
    use paw_proto::msg::{Command, LinearMove};
    use std::time::Duration;

    let file = std::env::temp_dir().join(format!("paw-idle-{}.csv", std::process::id()));
    let sim = Sim::start(&[
        "--seconds",
        "4",
        "--realtime",
        "--trace",
        file.to_str().unwrap(),
    ]);
    let t = Duration::from_secs(3);
    let mut client = Client::new(SerialTransport::open(&sim.path, 115_200).unwrap());
    client.connect(t).unwrap();
    let mv = |x: i32| {
        Command::Move(LinearMove {
            target: [x, 0, 0, 0],
            feed: 6_000_000,
            ramp: 0,
            entry: 0,
            exit: 0,
        })
    };
    client.send(mv(1_000), t).unwrap();
    client.wait_idle().unwrap();
    std::thread::sleep(Duration::from_millis(500));
    client.send(mv(2_000), t).unwrap();
    client.wait_idle().unwrap();
    sim.wait();
    let text = std::fs::read_to_string(&file).unwrap();
    let ticks: Vec<u64> = text
        .lines()
        .skip(1)
        .map(|r| r.split(',').next().unwrap().parse().unwrap())
        .collect();
    assert_eq!(ticks.len(), 2 * 1280);
    // Half a second standing still is 100 000 ticks of a 200 kHz board, on its own clock.
    let gap = ticks[1280] - ticks[1279];
    assert!(gap >= 90_000, "gap between the moves: {gap} ticks");
}

#[test]
fn a_relative_move_after_a_job_on_paw_sim_continues_from_where_the_board_stands() {
    let dir = std::env::temp_dir();
    let first = dir.join(format!("paw-rel-a-{}.gcode", std::process::id()));
    let second = dir.join(format!("paw-rel-b-{}.gcode", std::process::id()));
    let report = dir.join(format!("paw-rel-{}.json", std::process::id()));
    std::fs::write(&first, "G21 G90\nG1 X10 F3000\n").unwrap();
    std::fs::write(&second, "G91\nG1 X5 F3000\n").unwrap();
    let sim = Sim::start(&["--seconds", "20"]);
    for f in [&first, &second] {
        let o = paw(&[
            "send",
            f.to_str().unwrap(),
            "--port",
            &sim.path,
            "--quiet",
            "--report",
            report.to_str().unwrap(),
        ]);
        assert!(o.status.success(), "{}", String::from_utf8_lossy(&o.stderr));
    }
    let r: serde_json::Value =
        serde_json::from_str(&std::fs::read_to_string(&report).unwrap()).unwrap();
    assert_eq!(r["start_position_mm"]["x"].as_f64(), Some(10.0));
    assert_eq!(r["final_position_mm"]["x"].as_f64(), Some(15.0));
}

#[test]
fn paw_status_watch_prints_a_line_per_report_until_its_count() {
    let sim = common::Sim::start(&[]);
    let out = paw(&["status", "--port", &sim.path, "--watch", "--count", "3"]);
    let text = String::from_utf8_lossy(&out.stdout);
    assert!(
        out.status.success(),
        "{}",
        String::from_utf8_lossy(&out.stderr)
    );
    let lines: Vec<&str> = text.lines().collect();
    assert_eq!(lines.len(), 3, "{text}");
    assert!(lines
        .iter()
        .all(|l| l.starts_with("Idle  X 0.000 Y 0.000 Z 0.000 E 0.000 mm  0 mm/min  queue 0")));
}

#[test]
fn paw_console_runs_lines_with_modal_state_answers_each_and_runs_nothing_of_a_bad_one() {
    let sim = Sim::start(&[]);
    let lines: &[u8] = b"G91\nG1 X5 F600\nG1 X5 Y-2 Q1\nG1 X5\nstatus\n";
    let o = common::paw_fed(&["console", "--port", &sim.path], &[(0, lines)]);
    let out = String::from_utf8_lossy(&o.stdout);
    let replies: Vec<&str> = out.lines().skip(1).collect();
    assert_eq!(
        replies,
        [
            "ok",
            "ok",
            "error: Q is read only by G83 (the peck depth): nothing on this line uses it",
            "ok",
            "Idle X10.000 Y0.000 Z0.000 E0.000 queue 0"
        ],
        "{}",
        String::from_utf8_lossy(&o.stderr)
    );
}

#[test]
fn paw_console_says_refused_only_for_a_line_the_board_refused_and_that_line_never_moves() {
    // An e-stop, a move it refuses, the unlock, and a move that runs: only the second is
    // refused, and the machine stands where the last one took it.
    let sim = Sim::start(&[]);
    let lines: &[u8] = b"M112\nG1 X1 F600\nunlock\nG1 X2 F100\nstatus\n";
    let o = common::paw_fed(&["console", "--port", &sim.path], &[(0, lines)]);
    let out = String::from_utf8_lossy(&o.stdout);
    // Notes (the e-stop's, the stop after a refusal when it is seen mid-line) aside.
    let note = |l: &&str| l.starts_with("M112") || l.starts_with("the board refused a command");
    let replies: Vec<&str> = out.lines().skip(1).filter(|l| !note(l)).collect();
    assert_eq!(replies.len(), 5, "{out}");
    assert!(replies[1].contains("EStopActive"), "{out}");
    assert_eq!(replies[2..4], ["ok", "ok"], "{out}");
    assert_eq!(
        replies[4], "Idle X2.000 Y0.000 Z0.000 E0.000 queue 0",
        "{out}"
    );
}

#[test]
fn an_arm_on_dc_joints_sent_to_paw_sim_shows_each_joints_loop_in_paw_status() {
    let cfg = common::example("arm-dc.machine.toml");
    let sim = Sim::start(&["--seconds", "30", "--config", &cfg]);
    let o = paw(&[
        "plan",
        "arm",
        &common::example("arm-dc.toml"),
        "--send",
        "--port",
        &sim.path,
        "--config",
        &cfg,
    ]);
    assert!(o.status.success(), "{}", String::from_utf8_lossy(&o.stderr));
    let out = paw(&["status", "--port", &sim.path]);
    let text = String::from_utf8_lossy(&out.stdout);
    // The rotors came from the config: each joint followed its spline to the last keypoint.
    for (j, deg) in [(0, 1.46), (1, 74.04), (2, -165.50)] {
        let line = text
            .lines()
            .find(|l| l.starts_with(&format!("dc joint {j}: ")))
            .unwrap_or_else(|| panic!("no dc joint {j} in {text}"));
        let angle: f64 = line[format!("dc joint {j}: ").len()..]
            .split('°')
            .next()
            .unwrap()
            .parse()
            .unwrap();
        assert!((angle - deg).abs() < 0.1, "{line}");
        assert!(line.contains("updates"), "{line}");
    }
    assert!(
        !text.contains("dc joint 3"),
        "joint 3 is not configured: {text}"
    );
}

#[test]
fn the_trace_of_a_resonant_machine_shows_the_shaped_axis_still_and_the_other_ringing() {
    // X and Y ring at 42 Hz behind their motors; only X is shaped (MZV). 640 steps/mm, so a
    // step (1.6 µm) is far below the ringing measured. Each move is followed by a dwell.
    let dir = common::scratch("resonant");
    let cfg = dir.join("paw.toml");
    std::fs::write(
        &cfg,
        "[axis.x]\nsteps_per_mm = 640.0\nmax_accel = 5000.0\nshaper = \"mzv\"\n\
         shaper_freq_hz = 42.0\nshaper_damping = 0.08\n\
         [axis.y]\nsteps_per_mm = 640.0\nmax_accel = 5000.0\n\
         [sim]\nresonance = { x = { freq_hz = 42.0, damping = 0.08 }, \
         y = { freq_hz = 42.0, damping = 0.08 } }\n",
    )
    .unwrap();
    let gcode = dir.join("moves.gcode");
    std::fs::write(&gcode, "G1 X20 F3600\nG4 P300\nG1 Y20\nG4 P300\n").unwrap();
    let trace = dir.join("trace.csv");
    let (cfg, trace_s) = (cfg.to_str().unwrap(), trace.to_str().unwrap());
    // Served until the trace holds the whole ring-down, however slow this machine is.
    let sim = Sim::start(&["--seconds", "3600", "--config", cfg, "--trace", trace_s]);
    let out = paw(&[
        "send",
        gcode.to_str().unwrap(),
        "--port",
        &sim.path,
        "--config",
        cfg,
        "--quiet",
    ]);
    assert!(
        out.status.success(),
        "{}",
        String::from_utf8_lossy(&out.stderr)
    );
    // The board is idle once `paw send` is done (the last dwell ran in board time): the trace
    // then has every row up to it, written out within a round of the serve loop.
    let done = |t: &str| {
        let y_steps = t.lines().filter(|l| l.ends_with(",y,1")).count();
        let tick = |l: &str| l.split(',').next()?.parse::<u64>().ok();
        let last_row = t.lines().next_back().and_then(tick);
        let last_y = t.lines().rfind(|l| l.ends_with(",y,1")).and_then(tick);
        y_steps == 12_800
            && last_row
                .zip(last_y)
                .is_some_and(|(r, y)| r >= y + 200 * 200)
    };
    let started = std::time::Instant::now();
    let text = loop {
        let t = std::fs::read_to_string(&trace).unwrap_or_default();
        if done(&t) {
            break t;
        }
        assert!(
            started.elapsed() < std::time::Duration::from_secs(120),
            "the trace never held the ring-down"
        );
        std::thread::sleep(std::time::Duration::from_millis(50));
    };
    drop(sim);
    // The motor's position from its steps, the carriage's from its rows, both in steps.
    let swing = |axis: &str| {
        let (mut motor, mut last_step, mut rows) = (0i64, 0u64, Vec::new());
        for line in text.lines().skip(1) {
            let mut f = line.split(',');
            let (tick, ch, v) = (f.next().unwrap(), f.next().unwrap(), f.next().unwrap());
            let tick: u64 = tick.parse().unwrap();
            if ch == axis {
                motor += v.parse::<i64>().unwrap();
                last_step = tick;
            } else if ch == format!("carriage_{axis}") {
                rows.push((tick, v.parse::<f64>().unwrap(), motor));
            }
        }
        assert_eq!(motor, 12_800, "{axis} ends on its exact step");
        // The ring-down from 5 to 200 ms after the motor's last step, in µm.
        let t = |ms: u64| last_step + ms * 200;
        rows.iter()
            .filter(|r| r.0 >= t(5) && r.0 <= t(200))
            .map(|r| (r.1 - r.2 as f64).abs() / 640.0 * 1000.0)
            .fold(0.0, f64::max)
    };
    let (x, y) = (swing("x"), swing("y"));
    println!(
        "ring-down from the trace: X (shaped) {x:.2} µm, Y {y:.2} µm: {:.0}x",
        y / x
    );
    assert!(y > 20.0, "unshaped Y rings by {y} µm");
    assert!(y / x >= 20.0, "shaped X rings by {x} µm against Y's {y}");
}
