//! Programs of any size in bounded memory: `paw check` and `paw send` read a file a line at a
//! time (a memory cap proves it), a file with an error anywhere sends nothing, a program read
//! once is checked a window ahead, and what streams is exactly what the whole plan gives.

mod common;

use std::path::{Path, PathBuf};
use std::process::{Command, Output};

use common::scratch;

/// `paw ARGS` with its address space capped at `mb` MB (`prlimit --as`): a program held whole
/// in memory would not fit.
fn paw_capped(mb: u64, args: &[&str]) -> Output {
    Command::new("prlimit")
        .arg(format!("--as={}", mb * 1024 * 1024))
        .arg(env!("CARGO_BIN_EXE_paw"))
        .args(args)
        .output()
        .expect("prlimit (util-linux) runs")
}

fn text(o: &Output) -> (String, String) {
    (
        String::from_utf8_lossy(&o.stdout).into_owned(),
        String::from_utf8_lossy(&o.stderr).into_owned(),
    )
}

/// A generated CAM program of at least `mb` MB, with `tail` as its last line before `M30`.
fn cam(tag: &str, mb: u64, tail: &str) -> PathBuf {
    let f = scratch(tag).join("cam.nc");
    xtask::cam::write(&f, mb * 1_000_000, tail).unwrap();
    f
}

fn lines(f: &Path) -> usize {
    std::fs::read(f)
        .unwrap()
        .iter()
        .filter(|&&b| b == b'\n')
        .count()
}

#[test]
fn a_thousand_arcs_of_ten_thousand_chords_each_are_checked_within_a_64_mb_cap() {
    let f = scratch("arcs").join("arcs.nc");
    let mut t = String::from("G21 G90\n");
    for _ in 0..1000 {
        t.push_str("G2 X0 Y0 I200000 J0 F1000000\n");
    }
    std::fs::write(&f, t).unwrap();
    let o = paw_capped(64, &["check", f.to_str().unwrap()]);
    let (out, err) = text(&o);
    assert!(o.status.success(), "{err}");
    // Each full circle of radius 200 m is 9 935 chords within the arc tolerance.
    assert!(out.contains("ok — 9935000 moves"), "{out}");
}

#[test]
fn checking_dev_zero_within_a_64_mb_cap_stops_at_the_line_limit_and_names_it() {
    let o = paw_capped(64, &["check", "/dev/zero"]);
    let (_, err) = text(&o);
    assert_eq!(o.status.code(), Some(1), "an error, not an abort: {err}");
    assert!(
        err.contains("/dev/zero:1:1: the line is longer than 4194304 bytes (4 MiB)"),
        "{err}"
    );
    assert!(
        !err.contains("nothing sent"),
        "paw check never sends: {err}"
    );
}

#[test]
fn a_30_mb_file_is_checked_within_a_64_mb_cap_and_an_error_on_its_last_line_sends_nothing() {
    let f = cam("last-line", 30, "G1 X1 Q5\n");
    let n = lines(&f) - 1; // the line before M30
    let name = f.to_str().unwrap();
    let o = paw_capped(64, &["check", name]);
    let (_, err) = text(&o);
    assert!(!o.status.success());
    assert!(
        err.contains(&format!("{name}:{n}:")),
        "the last line named: {err}"
    );
    let o = common::paw(&["send", "--quiet", name]);
    let (out, err) = text(&o);
    assert!(!o.status.success());
    assert!(
        err.contains(&format!("{name}:{n}:")) && err.contains("nothing sent"),
        "{err}"
    );
    assert!(!err.contains("streaming to the simulated board"), "{err}");
    assert!(out.is_empty(), "{out}");
}

#[test]
fn a_streamed_file_ends_on_the_steps_and_checksum_of_the_whole_plan_within_64_mb() {
    let dir = scratch("stream-exact");
    let f = cam("stream-exact", 1, "");
    let report = dir.join("report.json");
    let o = common::paw(&[
        "send",
        "--quiet",
        f.to_str().unwrap(),
        "--report",
        report.to_str().unwrap(),
    ]);
    let (_, err) = text(&o);
    assert!(o.status.success(), "{err}");
    let r: serde_json::Value =
        serde_json::from_str(&std::fs::read_to_string(&report).unwrap()).unwrap();
    // The whole program in memory, planned whole, on the host's own simulated board.
    let cfg = paw_gcode::MachineConfig::default();
    let prog = paw_gcode::parse_bytes("cam.nc", &std::fs::read(&f).unwrap(), &cfg);
    let old = paw_gcode::job::build(&prog, &cfg, paw_host::SIM_TICK_HZ);
    let s = paw_host::simulate(&old).unwrap();
    assert_eq!(r["moves"].as_u64(), Some(old.moves().count() as u64));
    assert_eq!(r["starved"], 0, "the streamed board starved");
    assert_eq!(s.starved, 0, "the whole plan's board starved");
    assert_eq!(
        r["trace_checksum"].as_u64(),
        Some(u64::from(s.trace_checksum))
    );
    let steps: Vec<i64> = ["x", "y", "z", "e"]
        .iter()
        .map(|k| r["final_position_steps"][k].as_i64().unwrap())
        .collect();
    assert_eq!(steps, s.steps.map(i64::from).to_vec());
    let rss = r["peak_rss_bytes"].as_u64().unwrap();
    assert!(rss < 64 << 20, "peak RSS {rss} bytes");
    assert!(r["check_lines_per_s"].as_f64().unwrap() > 0.0);
}

#[test]
fn a_program_on_stdin_runs_up_to_an_error_beyond_the_checked_window_and_stops_there() {
    // More lines than the window checked ahead: the error is found after moves were sent.
    let mut t = String::from("G21 G90 G1 F6000\n");
    let good = paw_host::feed::ONCE_WINDOW + 500;
    for i in 0..good {
        t.push_str(&format!("G1 X{}\n", (i % 2) as f64 * 0.5 + 1.0));
    }
    t.push_str("G1 X5 Q1\nG1 X9\n");
    let o = common::paw_fed(&["send", "--quiet", "-"], &[(0, t.as_bytes())]);
    let (_, err) = text(&o);
    assert!(!o.status.success(), "{err}");
    let bad = good + 2;
    assert!(
        err.contains(&format!("<stdin>:{bad}:"))
            && err.contains("the job stopped before this line"),
        "{err}"
    );
    // Everything before the bad line ran: the machine stands at the last good line's X.
    let last = ((good - 1) % 2) as f64 * 0.5 + 1.0;
    assert!(
        err.contains(&format!("the board stands at X{last:.3} ")),
        "{err}"
    );
}

#[test]
fn a_short_program_on_stdin_with_an_error_is_checked_whole_and_sends_nothing() {
    let t = "G1 X1 F600\nG1 X2\nG1 X3 Q1\n";
    let o = common::paw_fed(&["send", "--quiet", "-"], &[(0, t.as_bytes())]);
    let (out, err) = text(&o);
    assert!(!o.status.success());
    assert!(
        err.contains("<stdin>:3:") && err.contains("nothing sent"),
        "{err}"
    );
    assert!(!out.contains("moves finished"), "{out}");
}

#[test]
fn sigterm_stops_an_unpaced_send_to_the_simulated_board_where_it_stands() {
    // The board keeps virtual time and waits for the host's next move: it must not wait for
    // one while it holds for the stop (it did, and the stop never ended).
    let f = cam("sigterm", 10, "");
    let child = Command::new(env!("CARGO_BIN_EXE_paw"))
        .args(["send", "--quiet", f.to_str().unwrap()])
        .stdout(std::process::Stdio::piped())
        .stderr(std::process::Stdio::piped())
        .spawn()
        .unwrap();
    let (o, rest) = sigterm_once_streaming(child);
    let out = String::from_utf8_lossy(&o.stdout);
    assert!(!o.status.success(), "{out}");
    assert!(rest.contains("the board stands idle at X"), "{rest}");
    assert!(rest.contains("stream stopped before the end"), "{rest}");
    assert!(out.contains("moves finished"), "{out}");
}

#[test]
fn a_stop_acts_while_a_program_on_stdin_has_stalled() {
    use std::io::Write;
    // More steps than the window, then the pipe stays open with nothing more: the board runs
    // what it has, and SIGTERM must stop the job now, not when the next line comes.
    let mut t = String::from("G21 G90 G1 F600\n");
    for i in 0..paw_host::feed::ONCE_WINDOW + 200 {
        t.push_str(&format!("G1 X{}\n", (i % 2) as f64 * 0.5 + 1.0));
    }
    let mut child = Command::new(env!("CARGO_BIN_EXE_paw"))
        .args(["send", "--quiet", "-"])
        .stdin(std::process::Stdio::piped())
        .stdout(std::process::Stdio::piped())
        .stderr(std::process::Stdio::piped())
        .spawn()
        .unwrap();
    let mut stdin = child.stdin.take().unwrap();
    stdin.write_all(t.as_bytes()).unwrap();
    stdin.flush().unwrap();
    // stdin stays open all the while.
    let (o, rest) = sigterm_once_streaming(child);
    drop(stdin);
    assert!(!o.status.success());
    assert!(rest.contains("the board stands idle at X"), "{rest}");
}

/// Waits for `child` (a `paw send`) to say it streams, sends it SIGTERM and waits for it to
/// end — within 120 s, a liveness bound, not a speed (the stop takes well under a second; a
/// hang fails here instead of holding the suite for ever). Its output, and the rest of stderr.
fn sigterm_once_streaming(mut child: std::process::Child) -> (Output, String) {
    use std::io::BufRead;
    let mut err = std::io::BufReader::new(child.stderr.take().unwrap());
    let mut line = String::new();
    while err.read_line(&mut line).unwrap() > 0 && !line.contains("streaming to the simulated") {
        line.clear();
    }
    let pid = child.id().to_string();
    assert!(Command::new("kill")
        .args(["-TERM", &pid])
        .status()
        .unwrap()
        .success());
    let reader = std::thread::spawn(move || {
        let mut rest = String::new();
        std::io::Read::read_to_string(&mut err, &mut rest).unwrap();
        rest
    });
    let deadline = std::time::Instant::now() + std::time::Duration::from_secs(120);
    while child.try_wait().unwrap().is_none() {
        if std::time::Instant::now() > deadline {
            let _ = child.kill();
            panic!("paw send did not stop within 120 s of SIGTERM");
        }
        std::thread::sleep(std::time::Duration::from_millis(50));
    }
    (child.wait_with_output().unwrap(), reader.join().unwrap())
}
