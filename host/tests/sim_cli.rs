//! `paw sim` serves a board on a pseudo-terminal that another process (`paw status`) can use.

use std::io::{BufRead, BufReader};
use std::process::{Command, Stdio};

/// Kills the simulator even when the test fails.
struct Guard(std::process::Child);
impl Drop for Guard {
    fn drop(&mut self) {
        let _ = self.0.kill();
        let _ = self.0.wait();
    }
}

#[test]
fn paw_status_reads_the_board_that_paw_sim_serves_on_a_pseudo_terminal() {
    let mut child = Command::new(env!("CARGO_BIN_EXE_paw"))
        .args(["sim", "--seconds", "20"])
        .stdout(Stdio::piped())
        .spawn()
        .unwrap();
    let mut line = String::new();
    BufReader::new(child.stdout.take().unwrap())
        .read_line(&mut line)
        .unwrap();
    let _guard = Guard(child);
    let path = line.trim();
    assert!(path.starts_with("/dev/pts/"), "{path}");
    let out = Command::new(env!("CARGO_BIN_EXE_paw"))
        .args(["status", "--port", path])
        .output()
        .unwrap();
    let text = String::from_utf8_lossy(&out.stdout);
    assert!(
        out.status.success(),
        "{}",
        String::from_utf8_lossy(&out.stderr)
    );
    assert!(
        text.contains("tick 40000 Hz") && text.contains("state Idle"),
        "{text}"
    );
}

#[test]
fn paw_status_on_a_port_nobody_serves_fails_with_a_clear_message() {
    let out = Command::new(env!("CARGO_BIN_EXE_paw"))
        .args(["status", "--port", "/dev/nonexistent-paw"])
        .output()
        .unwrap();
    assert_eq!(out.status.code(), Some(1));
    assert!(String::from_utf8_lossy(&out.stderr).contains("/dev/nonexistent-paw"));
}
