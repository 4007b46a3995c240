//! Helpers shared by the CLI tests: run `paw`, and serve `paw sim` in a child process.

#![allow(dead_code)] // each test file uses part of it

pub mod door;
// The simulated-board helpers and the scripted operator are paw-host's test kit, shared here.
#[path = "../../../crates/paw-host/tests/common/script.rs"]
pub mod script;
#[path = "../../../crates/paw-host/tests/common/sim.rs"]
mod sim;
pub use sim::*;

use std::io::{BufRead, BufReader};
use std::process::{Child, Command, Output, Stdio};

/// Runs `paw` with these arguments.
pub fn paw(args: &[&str]) -> Output {
    Command::new(env!("CARGO_BIN_EXE_paw"))
        .args(args)
        .output()
        .unwrap()
}

/// The first line a child prints on its piped stdout (where `paw sim` and `paw serve` say
/// where to connect).
pub fn first_line(child: &mut Child) -> String {
    let mut line = String::new();
    BufReader::new(child.stdout.take().unwrap())
        .read_line(&mut line)
        .unwrap();
    line
}

/// A fresh scratch folder for one test (`paw-TAG-PID` in the temp dir).
pub fn scratch(tag: &str) -> std::path::PathBuf {
    let dir = std::env::temp_dir().join(format!("paw-{tag}-{}", std::process::id()));
    std::fs::create_dir_all(&dir).unwrap();
    dir
}

/// Runs `prog ARGS` with its stdin fed `input` — each chunk after its delay in ms — and then
/// closed; its output.
pub fn run_fed(prog: &str, args: &[&str], input: &[(u64, &[u8])]) -> Output {
    use std::io::Write;
    use std::process::Stdio;
    let mut child = Command::new(prog)
        .args(args)
        .stdin(Stdio::piped())
        .stdout(Stdio::piped())
        .stderr(Stdio::piped())
        .spawn()
        .unwrap_or_else(|e| panic!("{prog} runs: {e}"));
    let mut stdin = child.stdin.take().unwrap();
    for (ms, bytes) in input {
        std::thread::sleep(std::time::Duration::from_millis(*ms));
        stdin.write_all(bytes).unwrap();
        stdin.flush().unwrap();
    }
    drop(stdin);
    child.wait_with_output().unwrap()
}

/// `paw ARGS` with `input` on its stdin (see [`run_fed`]).
pub fn paw_fed(args: &[&str], input: &[(u64, &[u8])]) -> Output {
    run_fed(env!("CARGO_BIN_EXE_paw"), args, input)
}

/// `paw ARGS` on a pseudo-terminal of its own (util-linux `script`), `keys` typed into it.
pub fn paw_on_terminal(args: &[&str], keys: &[(u64, &[u8])]) -> Output {
    let cmd = std::iter::once(env!("CARGO_BIN_EXE_paw"))
        .chain(args.iter().copied())
        .collect::<Vec<_>>()
        .join(" ");
    run_fed("script", &["-qec", &cmd, "/dev/null"], keys)
}

/// A `paw sim` child process, killed when dropped (also when the test fails).
pub struct Sim {
    /// The `paw sim` process.
    pub child: Child,
    /// The pseudo-terminal it serves.
    pub path: String,
}

impl Sim {
    /// Starts `paw sim ARGS` and reads the path it prints.
    pub fn start(args: &[&str]) -> Self {
        let mut child = Command::new(env!("CARGO_BIN_EXE_paw"))
            .arg("sim")
            .args(args)
            .stdout(Stdio::piped())
            .spawn()
            .unwrap();
        let line = first_line(&mut child);
        Self {
            child,
            path: line.trim().to_string(),
        }
    }

    /// Waits for the simulator to end by itself (`--seconds`).
    pub fn wait(mut self) {
        let _ = self.child.wait();
    }
}

impl Drop for Sim {
    fn drop(&mut self) {
        let _ = self.child.kill();
        let _ = self.child.wait();
    }
}

/// `paw status --port PTY`: its text and the X position it reports, mm.
pub fn status_x(pty: &str) -> (String, f64) {
    let out = String::from_utf8_lossy(&paw(&["status", "--port", pty]).stdout).to_string();
    let x = out
        .split("X ")
        .nth(1)
        .and_then(|r| r.split(' ').next())
        .and_then(|v| v.parse().ok())
        .unwrap_or_else(|| panic!("no X in {out}"));
    (out, x)
}

/// The path of example file `name`.
pub fn example(name: &str) -> String {
    format!("{}/../examples/{name}", env!("CARGO_MANIFEST_DIR"))
}

/// A copy of example `name` with `from` replaced by `to`, in a temporary file of its own.
pub fn example_with(name: &str, from: &str, to: &str) -> std::path::PathBuf {
    let text = std::fs::read_to_string(example(name)).unwrap();
    assert!(text.contains(from), "{name} has no {from:?}");
    let tag = format!(
        "{:x}",
        to.bytes()
            .fold(0u64, |h, b| h.wrapping_mul(31) ^ u64::from(b))
    );
    let file = std::env::temp_dir().join(format!("paw-{}-{tag}-{name}", std::process::id()));
    std::fs::write(&file, text.replace(from, to)).unwrap();
    file
}
