//! The GRBL and Marlin front doors (`paw serve --grbl | --marlin`) over their pseudo-terminal,
//! as a sender sees them: replies in each firmware's formats, refusals that run nothing,
//! settings written back, check mode, jogs, overrides, alarms, holds, resends.

mod common;

use common::door::{char_counting, mpos, numbered, send_steps, steps, Door, Line};
use common::scratch;

fn config(dir: &std::path::Path, text: &str) -> String {
    let p = dir.join("machine.toml");
    std::fs::write(&p, text).unwrap();
    p.display().to_string()
}

#[test]
fn the_grbl_door_greets_and_answers_queries_in_grbls_formats() {
    let dir = scratch("door-greet");
    let door = Door::start("--grbl", &[], &dir);
    let mut l = Line::open(&door.pty);
    assert!(l.reset().iter().any(|x| x == "Grbl 1.1h ['$' for help]"));
    let info = l.ask("$I");
    assert!(info[0].starts_with("[VER:1.1h.paw-"), "{info:?}");
    assert_eq!(info[1], "[OPT:VMH,16,128]");
    assert_eq!(l.ask("$G")[0], "[GC:G0 G54 G17 G21 G90 G94 M5 M9 T0 F0 S0]");
    assert_eq!(
        l.status(),
        "<Idle|MPos:0.000,0.000,0.000|Bf:16,128|FS:0,0|Ov:100,100,100|WCO:0.000,0.000,0.000>"
    );
    let set = l.ask("$$");
    assert!(set.contains(&"$100=80".to_string()) && set.contains(&"$122=100".to_string()));
    assert!(l.ask("G92 X5").ends_with(&["ok".to_string()]));
    assert!(l
        .ask("$#")
        .contains(&"[G92:-5.000,0.000,0.000]".to_string()));
    door.finish();
}

#[test]
fn the_grbl_door_listens_on_tcp_for_one_sender_after_another() {
    use std::io::{BufRead, BufReader, Write};
    let mut child = std::process::Command::new(env!("CARGO_BIN_EXE_paw"))
        .args([
            "serve",
            "--grbl",
            "--listen",
            "tcp:127.0.0.1:0",
            "--seconds",
            "20",
        ])
        .stdout(std::process::Stdio::piped())
        .spawn()
        .unwrap();
    let mut out = BufReader::new(child.stdout.take().unwrap());
    let mut addr = String::new();
    out.read_line(&mut addr).unwrap();
    let addr = addr.trim().strip_prefix("tcp:").unwrap().to_string();
    for _ in 0..2 {
        let mut s = std::net::TcpStream::connect(&addr).unwrap();
        s.set_read_timeout(Some(std::time::Duration::from_secs(10)))
            .unwrap();
        let mut r = BufReader::new(s.try_clone().unwrap());
        let mut line = String::new();
        while !line.starts_with("Grbl 1.1h") {
            line.clear();
            r.read_line(&mut line).unwrap();
        }
        s.write_all(b"G91 G1 X1 F600\n").unwrap();
        line.clear();
        r.read_line(&mut line).unwrap();
        assert_eq!(line.trim(), "ok");
    }
    child.kill().unwrap();
    child.wait().unwrap();
}

#[test]
fn bad_lines_get_grbls_error_codes_and_run_nothing() {
    let dir = scratch("door-errors");
    let door = Door::start("--grbl", &[], &dir);
    let mut l = Line::open(&door.pty);
    l.reset();
    for (line, code) in [
        ("G1 X", "error:2"),
        ("G5 X1", "error:20"),
        ("G1 X10", "error:22"),
        ("G1 X1 X2 F100", "error:25"),
        ("G0 G1 X1 F100", "error:21"),
        ("$Q", "error:3"),
    ] {
        let got = l.ask(line);
        assert_eq!(got.last().unwrap(), code, "{line}: {got:?}");
    }
    assert!(l.status().contains("MPos:0.000,0.000,0.000"));
    let (report, journal) = door.finish();
    assert_eq!(steps(&report), [0, 0, 0, 0]);
    assert!(journal.is_empty());
}

#[test]
fn settings_written_with_dollar_go_into_the_config_file_and_change_the_steps() {
    let dir = scratch("door-settings");
    let cfg = config(&dir, "# my machine\n[axis.x]\nmax_feed = 6000 # belt\n");
    let door = Door::start("--grbl", &["--config", &cfg], &dir);
    let mut l = Line::open(&door.pty);
    l.reset();
    assert_eq!(l.ask("$100=100").last().unwrap(), "ok");
    assert_eq!(l.ask("$120=500").last().unwrap(), "ok");
    let text = std::fs::read_to_string(&cfg).unwrap();
    assert!(
        text.contains("# my machine") && text.contains("max_feed = 6000 # belt"),
        "{text}"
    );
    let back = paw_gcode::MachineConfig::from_toml("m", &text).unwrap();
    assert_eq!(back.axes[0].steps_per_mm, 100.0);
    assert_eq!(back.axes[0].max_accel, 500.0);
    assert!(l.ask("$$").contains(&"$100=100".to_string()));
    // Fixed on a paw board, or no setting at all: refused, the file unchanged.
    assert_eq!(l.ask("$1=5").last().unwrap(), "error:3");
    assert_eq!(l.ask("$999=1").last().unwrap(), "error:3");
    assert_eq!(l.ask("$100=-1").last().unwrap(), "error:3");
    assert_eq!(l.ask("$0=0").last().unwrap(), "error:3");
    assert_eq!(std::fs::read_to_string(&cfg).unwrap(), text);
    // $0 is every axis' shortest step pulse, µs.
    assert!(
        l.ask("$$").contains(&"$0=1".to_string()),
        "the board's A4988's 1 µs unless set (as the board times it)"
    );
    assert_eq!(l.ask("G1 X1 F600").last().unwrap(), "ok");
    let (report, _) = door.finish();
    assert_eq!(steps(&report)[0], 100, "1 mm at the new 100 steps/mm");
}

#[test]
fn check_mode_answers_every_line_and_moves_nothing() {
    let dir = scratch("door-check");
    let door = Door::start("--grbl", &[], &dir);
    let mut l = Line::open(&door.pty);
    l.reset();
    assert!(l.ask("$C").contains(&"[MSG:Enabled]".to_string()));
    assert_eq!(l.ask("G1 X10 Y5 F500").last().unwrap(), "ok");
    assert_eq!(l.ask("G1 X").last().unwrap(), "error:2");
    assert!(l.status().starts_with("<Check|MPos:0.000,0.000,0.000"));
    let off = l.ask("$C");
    assert!(off.contains(&"[MSG:Disabled]".to_string()));
    l.until(|x| x.starts_with("Grbl 1.1h"));
    assert!(l.status().starts_with("<Idle|MPos:0.000,0.000,0.000"));
    let (report, _) = door.finish();
    assert_eq!(steps(&report), [0, 0, 0, 0]);
}

#[test]
fn a_cancelled_jog_stops_short_and_the_next_line_starts_where_the_machine_stands() {
    let dir = scratch("door-jog");
    let door = Door::start("--grbl", &["--realtime"], &dir);
    let mut l = Line::open(&door.pty);
    l.reset();
    assert_eq!(l.ask("G1 X2 F60").last().unwrap(), "ok");
    assert_eq!(
        l.ask("$J=G91 X50 F1200").last().unwrap(),
        "error:8",
        "no jog while the program moves"
    );
    std::thread::sleep(std::time::Duration::from_millis(500));
    l.write(&[0x18]);
    l.until(|x| x.starts_with("Grbl 1.1h"));
    let from = mpos(&l.status())[0];
    assert!(
        from > 0.0 && from < 2.0,
        "the reset stopped the program at X{from}"
    );
    assert_eq!(l.ask("$J=G91 X50 F1200").last().unwrap(), "ok");
    std::thread::sleep(std::time::Duration::from_millis(400));
    assert!(l.status().starts_with("<Jog|"));
    l.write(&[0x85]);
    let stood = loop {
        let s = l.status();
        if s.starts_with("<Idle") {
            break mpos(&s)[0];
        }
    };
    assert!(
        stood > from + 1.0 && stood < from + 49.0,
        "stopped at X{stood}"
    );
    // The jog's G91 did not stay; the program continues from where the jog stopped.
    assert!(l.ask("$G")[0].contains(" G90 "));
    assert_eq!(l.ask("G91 G1 X1 F600").last().unwrap(), "ok");
    let (report, _) = door.finish();
    let x = report["position_mm"][0].as_f64().unwrap();
    assert!((x - (stood + 1.0)).abs() < 0.0015, "{x} vs {stood} + 1");
}

#[test]
fn override_bytes_show_in_the_status_and_reset_with_ctrl_x() {
    let dir = scratch("door-ov");
    let door = Door::start("--grbl", &[], &dir);
    let mut l = Line::open(&door.pty);
    l.reset();
    l.write(&[0x91, 0x91, 0x93, 0x96]);
    assert!(l.status().contains("|Ov:121,50,100|"));
    l.write(&[0x92; 30]);
    assert!(
        l.status().contains("|Ov:10,50,100|"),
        "the feed override stops at 10 %"
    );
    l.reset();
    assert!(l.status().contains("|Ov:100,100,100|"));
    door.finish();
}

#[test]
fn a_soft_limit_raises_alarm_2_and_nothing_runs_until_reset_and_unlock() {
    let dir = scratch("door-soft");
    let cfg = config(&dir, "[axis.x]\nsoft_limits = [0.0, 100.0]\n");
    let door = Door::start("--grbl", &["--config", &cfg], &dir);
    let mut l = Line::open(&door.pty);
    l.reset();
    let got = l.ask("G1 X200 F100");
    assert_eq!(got.last().unwrap(), "ALARM:2", "{got:?}");
    l.write(b"G1 X1 F100\n");
    std::thread::sleep(std::time::Duration::from_millis(200));
    assert!(l.status().starts_with("<Alarm|"));
    let welcome = l.reset();
    assert!(welcome.iter().any(|x| x == "Grbl 1.1h ['$' for help]"));
    l.until(|x| x == "[MSG:'$H'|'$X' to unlock]");
    assert_eq!(l.ask("G1 X1 F100").last().unwrap(), "error:9");
    assert!(l.ask("$X").contains(&"[MSG:Caution: Unlocked]".to_string()));
    assert_eq!(l.ask("G1 X2 F600").last().unwrap(), "ok");
    let (report, journal) = door.finish();
    assert_eq!(steps(&report)[0], 160, "only the move after $X ran");
    assert_eq!(journal.len(), 1);
}

#[test]
fn dollar_h_homes_on_the_simulated_switches_and_a_missing_switch_raises_alarm_9() {
    let dir = scratch("door-home");
    let cfg = config(
        &dir,
        "homing_order = [\"x\", \"y\"]\n[axis.x]\nendstop = \"min\"\ntravel = 50.0\nhoming_seek = 3000.0\nhoming_feed = 300.0\n\
         [axis.y]\nendstop = \"min\"\ntravel = 50.0\nhoming_seek = 3000.0\nhoming_feed = 300.0\n\
         [sim]\nendstops = { x = -12.5 }\n",
    );
    let door = Door::start("--grbl", &["--config", &cfg], &dir);
    let mut l = Line::open(&door.pty);
    l.reset();
    assert_eq!(l.ask("$HX").last().unwrap(), "ok");
    assert!(l.status().contains("MPos:0.000,0.000,0.000"));
    // Y's switch is not there: the seek runs out.
    let got = l.ask("$HY");
    assert!(got.contains(&"ALARM:9".to_string()), "{got:?}");
    l.until(|x| x == "ok");
    assert_eq!(l.ask("G1 X1 F100").last().unwrap(), "error:9");
    assert_eq!(l.ask("$X").last().unwrap(), "ok");
    door.finish();
    let dir = scratch("door-nohome");
    let door = Door::start("--grbl", &[], &dir);
    let mut l = Line::open(&door.pty);
    l.reset();
    assert_eq!(l.ask("$H").last().unwrap(), "error:5");
    door.finish();
}

#[test]
fn the_status_shows_a_closed_limit_switch_as_grbls_pin_letter() {
    let dir = scratch("door-pins");
    let cfg = config(
        &dir,
        "hard_limits = true\n[axis.x]\nendstop = \"min\"\n[sim]\nendstops = { x = 0.0 }\n",
    );
    let door = Door::start("--grbl", &["--config", &cfg, "--realtime"], &dir);
    let mut l = Line::open(&door.pty);
    l.reset();
    std::thread::sleep(std::time::Duration::from_millis(100));
    let on = l.status();
    assert!(
        on.contains("|Pn:X|"),
        "the machine stands on its X switch: {on}"
    );
    assert_eq!(l.ask("G1 X5 F600").last().unwrap(), "ok");
    let off = loop {
        let s = l.status();
        if s.starts_with("<Idle") {
            break s;
        }
    };
    assert!(!off.contains("Pn:") && off.contains("MPos:5.000"), "{off}");
    door.finish();
}

#[test]
fn a_feed_hold_stops_within_the_deceleration_distance_and_resumes_to_the_target() {
    let dir = scratch("door-hold");
    let door = Door::start("--grbl", &["--realtime"], &dir);
    let mut l = Line::open(&door.pty);
    l.reset();
    // 50 mm/s on X (2000 mm/s²): v²/2a = 0.625 mm.
    assert_eq!(l.ask("G1 X200 F3000").last().unwrap(), "ok");
    std::thread::sleep(std::time::Duration::from_millis(600));
    l.write(b"!");
    let held = mpos(&l.status())[0];
    // The hold takes 25 ms of machine time; the simulated board keeps the wall clock, so a
    // minute of statuses still in Hold:1 is a hold that never ends (not a slow machine).
    let began = std::time::Instant::now();
    let mut seen = Vec::new();
    let stood = loop {
        let s = l.status();
        if s.starts_with("<Hold:0") {
            break mpos(&s)[0];
        }
        assert!(s.starts_with("<Hold:1"), "{s}");
        seen.push(s);
        assert!(
            began.elapsed() < std::time::Duration::from_secs(60),
            "still holding after a minute: first {:?}, last {:?}",
            seen.first(),
            seen.last()
        );
    };
    // v²/2a, plus what the machine runs before the board's main loop plans the stop (its
    // service round is 1 ms: 0.05 mm at 50 mm/s), plus a step.
    let d = stood - held;
    assert!(
        d <= 0.625 + 0.05 + 0.0125,
        "ran {d} mm after the hold began"
    );
    assert!(d > 0.05, "a dead stop ({d} mm): the hold must decelerate");
    std::thread::sleep(std::time::Duration::from_millis(300));
    assert_eq!(mpos(&l.status())[0], stood, "held still");
    l.write(b"~");
    let (report, _) = door.finish();
    assert_eq!(steps(&report)[0], 16_000);
}

#[test]
fn ctrl_x_behind_buffered_lines_stops_the_move_at_the_limit_and_drops_the_lines() {
    let dir = scratch("door-reset");
    let door = Door::start("--grbl", &["--realtime"], &dir);
    let mut l = Line::open(&door.pty);
    l.reset();
    // A 4 s move at 50 mm/s and two more lines behind it in the door's buffer.
    assert_eq!(l.ask("G1 X200 F3000").last().unwrap(), "ok");
    l.write(b"G1 X0\nG1 X150\n");
    std::thread::sleep(std::time::Duration::from_millis(600));
    let before = mpos(&l.status())[0];
    l.write(&[0x18]);
    l.until(|x| x.starts_with("Grbl 1.1h"));
    let stood = loop {
        let s = l.status();
        if s.starts_with("<Idle") || s.starts_with("<Alarm") {
            break mpos(&s)[0];
        }
    };
    // v²/2a = 0.625 mm after the reset arrived, the time it took to ask for the position
    // before it (a status round trip at 50 mm/s) and the board's 1 ms service round.
    assert!(
        stood > before && stood < before + 0.625 + 0.5 + 0.05,
        "ran from X{before} to X{stood}"
    );
    std::thread::sleep(std::time::Duration::from_millis(300));
    assert_eq!(
        mpos(&l.status())[0],
        stood,
        "the buffered lines were dropped"
    );
    let (report, _) = door.finish();
    let x = report["position_mm"][0].as_f64().unwrap();
    assert!((x - stood).abs() < 0.0015, "{x} vs {stood}");
}

#[test]
fn a_character_counting_stream_of_ten_thousand_lines_never_overflows_the_buffer() {
    let dir = scratch("door-stream");
    let mut lines = vec!["G21 G90".to_string(), "G1 F3000".to_string()];
    for i in 0..10_000 {
        let a = f64::from(i) * 0.01;
        let r = 40.0 * (1.0 + f64::from(i) / 20_000.0);
        lines.push(format!(
            "G1 X{:.3} Y{:.3}",
            50.0 + r * a.cos(),
            50.0 + 40.0 * a.sin()
        ));
    }
    let file = dir.join("big.nc");
    std::fs::write(&file, lines.join("\n") + "\n").unwrap();
    let t = std::time::Instant::now();
    let want = send_steps(&file, &[], &dir);
    let send_s = t.elapsed().as_secs_f64();
    let door = Door::start("--grbl", &[], &dir);
    let s = char_counting(&door.pty, &lines);
    let (report, journal) = door.finish();
    assert_eq!((s.oks, s.errors), (lines.len(), 0));
    assert!(s.most_in_flight <= 128);
    assert_eq!(report["overflows"], 0);
    assert_eq!(steps(&report), want);
    // Every move line finished once, in order (lines 3…10 002 of the stream).
    let got: Vec<usize> = journal.iter().map(|j| j.0).collect();
    assert_eq!(got, (3..=10_002).collect::<Vec<_>>());
    assert!(journal.iter().zip(&lines[2..]).all(|(j, l)| &j.1 == l));
    let mut ms = s.status_ms.clone();
    ms.sort_by(f64::total_cmp);
    eprintln!(
        "GRBL door: {} lines in {:.2} s ({:.0} lines/s); paw send: {:.2} s ({:.0} moves/s) incl. start; `?` answered in {:.2} ms median, {:.2} ms max ({} asked)",
        lines.len(),
        s.seconds,
        lines.len() as f64 / s.seconds,
        send_s,
        10_000.0 / send_s,
        ms[ms.len() / 2],
        ms[ms.len() - 1],
        ms.len()
    );
}

#[test]
fn the_marlin_door_asks_again_for_a_corrupted_or_skipped_line() {
    let dir = scratch("door-resend");
    let door = Door::start("--marlin", &[], &dir);
    let mut l = Line::open(&door.pty);
    l.until(|x| x == "start");
    l.until(|x| x.starts_with("echo:paw"));
    let ok = |l: &mut Line, s: &str| {
        l.write(format!("{s}\n").as_bytes());
        l.until(|x| x.starts_with("ok"))
    };
    assert_eq!(ok(&mut l, &numbered(-1, "M110")), ["ok"]);
    assert_eq!(ok(&mut l, &numbered(0, "G1 X1 F600")), ["ok"]);
    let bad = numbered(1, "G1 X2").replace("X2", "X3");
    let got = ok(&mut l, &bad);
    assert_eq!(
        got,
        ["Error:checksum mismatch, Last Line: 0", "Resend: 1", "ok"]
    );
    let got = ok(&mut l, &numbered(2, "G1 X4"));
    assert_eq!(got[1], "Resend: 1", "{got:?}");
    assert_eq!(ok(&mut l, &numbered(1, "G1 X2")), ["ok"]);
    assert_eq!(ok(&mut l, &numbered(2, "G1 X4")), ["ok"]);
    assert_eq!(
        ok(&mut l, "N3 G1 X5")[1],
        "Resend: 3",
        "a numbered line needs a checksum"
    );
    let long = format!("G1 X9 F600 ;{}", "x".repeat(400));
    let got = ok(&mut l, &long);
    assert!(got[0].starts_with("Error:Line too long"), "{got:?}");
    let (report, journal) = door.finish();
    assert_eq!(
        steps(&report)[0],
        320,
        "X4 at 80 steps/mm: the corrupted X3 never ran"
    );
    let texts: Vec<&str> = journal.iter().map(|j| j.1.as_str()).collect();
    assert_eq!(texts, ["G1 X1 F600", "G1 X2", "G1 X4"]);
}

#[test]
fn the_marlin_door_answers_what_hosts_ask_and_skips_temperatures_with_a_note() {
    let dir = scratch("door-marlin");
    let door = Door::start("--marlin", &[], &dir);
    let mut l = Line::open(&door.pty);
    l.until(|x| x == "start");
    l.until(|x| x.starts_with("echo:paw"));
    let mut ask = |s: &str| {
        l.write(format!("{s}\n").as_bytes());
        l.until(|x| x.starts_with("ok"))
    };
    assert_eq!(ask("M105"), ["ok T:0"]);
    let fw = ask("M115");
    assert!(fw[0].starts_with("FIRMWARE_NAME:paw") && fw.contains(&"Cap:BUSY_PROTOCOL:1".into()));
    let t = ask("M104 S200");
    assert!(
        t[0].starts_with("echo:paw: M104 skipped (temperature)"),
        "{t:?}"
    );
    assert_eq!(ask("M876"), ["echo:Unknown command: \"M876\"", "ok"]);
    ask("G92 E0");
    ask("G1 X10 Y5 E2 F1200");
    ask("M83");
    ask("G1 E-1 F2400");
    ask("M400");
    let m114 = ask("M114");
    assert_eq!(
        m114[0],
        "X:10.00 Y:5.00 Z:0.00 E:1.00 Count X:800 Y:400 Z:0"
    );
    let (report, _) = door.finish();
    assert_eq!(steps(&report), [800, 400, 0, 100]);
}

#[test]
fn m400_waits_for_the_moves_with_busy_keepalives_and_m112_halts_until_m999() {
    let dir = scratch("door-m400");
    let door = Door::start("--marlin", &["--realtime"], &dir);
    let mut l = Line::open(&door.pty);
    l.until(|x| x == "start");
    l.until(|x| x.starts_with("echo:paw"));
    let mut ask = |s: &str| {
        l.write(format!("{s}\n").as_bytes());
        if s == "M112" {
            // An emergency stop is not answered `ok` (Marlin's kill() is not).
            return l.until(|x| x.starts_with("Error"));
        }
        l.until(|x| x.starts_with("ok"))
    };
    ask("G1 X150 F3000");
    let t = std::time::Instant::now();
    let waited = ask("M400");
    assert!(
        waited.contains(&"echo:busy: processing".to_string()),
        "{waited:?}"
    );
    assert!(
        t.elapsed().as_secs_f64() > 2.5,
        "M400 answered before the 3 s move ended"
    );
    assert_eq!(
        ask("M114")[0],
        "X:150.00 Y:0.00 Z:0.00 E:0.00 Count X:12000 Y:0 Z:0"
    );
    assert!(ask("M112")[0].starts_with("Error:Printer halted"));
    let refused = ask("G1 X0 F3000");
    assert!(
        refused[0].starts_with("Error:Printer halted"),
        "{refused:?}"
    );
    assert_eq!(refused[1], "ok", "answered, so a host can send M999");
    assert_eq!(ask("M999"), ["ok"]);
    ask("G1 X149 F3000");
    ask("M400");
    let (report, _) = door.finish();
    assert_eq!(steps(&report)[0], 11_920);
}

/// A Marlin door running a 3 s move (`G1 X150 F3000`) with `behind` buffered after it, and the
/// emergency command `urgent` written 0.5 s in.
fn marlin_behind_m400(tag: &str, behind: &str, urgent: &str) -> (Door, Line) {
    let door = Door::start("--marlin", &["--realtime"], &scratch(tag));
    let mut l = Line::open(&door.pty);
    l.until(|x| x == "start");
    l.until(|x| x.starts_with("echo:paw"));
    l.write(b"G1 X150 F3000\n");
    l.until(|x| x.starts_with("ok"));
    l.write(behind.as_bytes());
    std::thread::sleep(std::time::Duration::from_millis(500));
    l.write(format!("{urgent}\n").as_bytes());
    (door, l)
}

#[test]
fn m112_behind_an_m400_and_buffered_lines_stops_the_machine_as_it_arrives() {
    // Marlin's emergency parser: M112 acts on arrival, not when the lines before it (an M400
    // waiting for a 3 s move, and more moves) have run.
    let (door, mut l) = marlin_behind_m400("door-m112", "M400\nG1 X0\nG1 X100\n", "M112");
    // The M400 is answered once the board stands (in e-stop), the lines after it refused.
    let answers = l.until(|x| x.starts_with("Error:Printer halted"));
    assert!(answers.iter().any(|a| a == "ok"), "{answers:?}");
    let (report, _) = door.finish();
    let x = steps(&report)[0];
    assert!(x > 0 && x < 6_000, "the 150 mm move ran on to {x} steps");
}

#[test]
fn m410_behind_an_m400_and_buffered_lines_stops_the_machine_at_the_limit_as_it_arrives() {
    // Marlin's quickstop through its emergency parser: the planned moves stop and go, the M400
    // before it is answered once the machine stands; the lines read after it run from there,
    // as Marlin's command queue does.
    let (door, mut l) = marlin_behind_m400("door-m410", "M400\nM114\nG1 X0\nG1 X100\n", "M410");
    let answers = l.until(|x| x.starts_with("X:"));
    assert!(!answers.iter().any(|a| a.contains("halted")), "{answers:?}");
    let at = answers.last().unwrap();
    let x: f64 = at["X:".len()..].split(' ').next().unwrap().parse().unwrap();
    // 0.5 s at up to 50 mm/s and the braking, not the 150 mm.
    assert!(x > 0.0 && x < 40.0, "the 150 mm move ran on to X{x}: {at}");
    l.write(b"M400\n");
    l.until(|x| x.starts_with("ok"));
    let (report, _) = door.finish();
    assert_eq!(steps(&report)[0], 8_000, "the lines after it ran, to X100");
}
