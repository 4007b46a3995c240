//! What an audit of the front doors found, each as a sender meets it: a line longer than
//! Grbl's buffer in one write, lines after `M112`, the journal across a soft reset, `$N=`
//! values of the wrong kind, the Marlin door's counts and `M110`.

mod common;

use common::door::{steps, Door, Line};
use common::scratch;

#[test]
fn a_line_longer_than_the_buffer_in_one_write_gets_error_11_and_the_next_line_is_answered() {
    let dir = scratch("door-long");
    let door = Door::start("--grbl", &[], &dir);
    let mut l = Line::open(&door.pty);
    l.reset();
    let long = format!("G1 X1 F100 ({})", "x".repeat(200));
    l.write(format!("{long}\nG91 G0 X2\n").as_bytes());
    let got = l.until(|x| x == "ok");
    assert!(got.contains(&"error:11".to_string()), "{got:?}");
    assert_eq!(got.last().unwrap(), "ok", "{got:?}");
    // Exactly the buffer's size, then its line end: too long as well, the next line read.
    l.write(format!("{}\nG4 P0\n", "G".repeat(128)).as_bytes());
    let got = l.until(|x| x == "ok");
    assert!(got.contains(&"error:11".to_string()), "{got:?}");
    let (report, _) = door.finish();
    assert_eq!(
        steps(&report)[0],
        160,
        "only G91 G0 X2 moved: 2 mm at 80 steps/mm"
    );
    assert_eq!(report["overflows"], 2);
}

#[test]
fn after_m112_motion_is_refused_with_error_9_until_unlocked() {
    let dir = scratch("door-estop");
    let door = Door::start("--grbl", &["--realtime"], &dir);
    let mut l = Line::open(&door.pty);
    l.reset();
    // A 10 s move under way: M112 stops it at once, not when it ends.
    assert_eq!(l.ask("G1 X100 F600").last().unwrap(), "ok");
    std::thread::sleep(std::time::Duration::from_millis(300));
    assert_eq!(l.ask("M112").last().unwrap(), "ok");
    let stopped = common::door::mpos(&l.status());
    std::thread::sleep(std::time::Duration::from_millis(300));
    assert_eq!(common::door::mpos(&l.status()), stopped, "it stands");
    assert!(stopped[0] < 100.0, "stopped at {stopped:?}");
    for line in ["G1 X5 F100", "G0 Y1"] {
        let got = l.ask(line);
        assert_eq!(got.last().unwrap(), "error:9", "{line}: {got:?}");
        assert!(!got.iter().any(|x| x.starts_with("ALARM")), "{got:?}");
    }
    assert!(l.status().starts_with("<Alarm"));
    assert_eq!(l.ask("$X").last().unwrap(), "ok");
    assert_eq!(l.ask("G91 G0 X1").last().unwrap(), "ok");
    assert_eq!(l.ask("G4 P0").last().unwrap(), "ok");
    let (report, _) = door.finish();
    let x = steps(&report)[0];
    assert_eq!(
        x,
        (stopped[0] * 80.0).round() as i64 + 80,
        "1 mm on from where it stopped"
    );
}

#[test]
fn the_journal_lists_no_line_from_before_a_soft_reset() {
    let dir = scratch("door-journal-reset");
    let door = Door::start("--grbl", &["--realtime"], &dir);
    let mut l = Line::open(&door.pty);
    l.reset();
    // A long move, reset while it runs: it never finishes, so it is never journalled, and the
    // new session's line 1 is journalled with its own text.
    assert_eq!(l.ask("G1 X50 F300").last().unwrap(), "ok");
    std::thread::sleep(std::time::Duration::from_millis(300));
    l.reset();
    assert_eq!(l.ask("G0 Y1").last().unwrap(), "ok");
    assert_eq!(l.ask("G4 P0").last().unwrap(), "ok");
    let (_, journal) = door.finish();
    let texts: Vec<&str> = journal.iter().map(|j| j.1.as_str()).collect();
    assert!(!texts.contains(&"G1 X50 F300"), "{journal:?}");
    assert!(journal.contains(&(1, "G0 Y1".to_string())), "{journal:?}");
}

#[test]
fn settings_of_the_wrong_kind_or_for_missing_switches_are_refused() {
    let dir = scratch("door-setting-kinds");
    let door = Door::start("--grbl", &[], &dir);
    let mut l = Line::open(&door.pty);
    l.reset();
    for bad in [
        "$3=-1", "$3=1.5", "$23=99", "$24=100", "$27=2", "$130=200", "$21=2",
    ] {
        let got = l.ask(bad);
        assert_eq!(got.last().unwrap(), "error:3", "{bad}: {got:?}");
    }
    assert!(l.ask("$24=100")[0].contains("would do nothing"));
    assert!(l.ask("$$").contains(&"$3=0".to_string()));
    door.finish();
}

#[test]
fn the_marlin_door_counts_the_lines_it_answered_and_refuses_an_m110_that_does_not_fit() {
    let dir = scratch("door-marlin-counts");
    let door = Door::start("--marlin", &[], &dir);
    let mut l = Line::open(&door.pty);
    l.until(|x| x == "start");
    l.until(|x| x.starts_with("echo:paw"));
    let mut ask = |s: &str| {
        l.write(format!("{s}\n").as_bytes());
        l.until(|x| x.starts_with("ok"))
    };
    for bad in ["M110 N-5", "M110 N99999999999"] {
        let got = ask(bad);
        assert!(got[0].starts_with("Error:M110 N"), "{bad}: {got:?}");
    }
    assert_eq!(ask("M110 N7"), ["ok"]);
    assert_eq!(ask(&common::door::numbered(8, "G1 X1 F600")), ["ok"]);
    assert_eq!(ask("M400"), ["ok"]);
    let (report, _) = door.finish();
    assert_eq!(report["lines_answered"], 5);
    assert_eq!(steps(&report)[0], 80);
}

#[test]
fn with_pace_the_answers_take_at_least_the_time_a_uart_at_that_baud_needs() {
    let dir = scratch("door-pace");
    let door = Door::start("--grbl", &["--pace", "9600"], &dir);
    let mut l = Line::open(&door.pty);
    l.reset();
    let t = std::time::Instant::now();
    let got = l.ask("$$");
    let elapsed = t.elapsed().as_secs_f64();
    // Every byte both ways is ten bits on the line; the lines read lost only "\r\n".
    let bytes: usize = got.iter().map(|x| x.len() + 2).sum::<usize>() + 3;
    let line_time = bytes as f64 * 10.0 / 9600.0;
    assert!(
        elapsed >= line_time * 0.95,
        "{elapsed:.3} s for {bytes} bytes at 9600 baud"
    );
    door.finish();
}
