//! Helpers for the front-door tests: a `paw serve` child, a line-by-line GRBL/Marlin client on
//! its pseudo-terminal, a character-counting GRBL sender, and `paw send`'s final steps.

use std::io::{Read, Write};
use std::path::{Path, PathBuf};
use std::process::{Child, Command, Stdio};
use std::time::{Duration, Instant};

/// A `paw serve` child process (killed when dropped), with its journal and report files.
pub struct Door {
    child: Child,
    /// Where senders connect.
    pub pty: String,
    journal: PathBuf,
    report: PathBuf,
}

impl Door {
    /// `paw serve PROTOCOL --journal … --report … ARGS` with its files in `dir`.
    pub fn start(protocol: &str, args: &[&str], dir: &Path) -> Self {
        let journal = dir.join("journal.txt");
        let report = dir.join("door.json");
        let mut child = Command::new(env!("CARGO_BIN_EXE_paw"))
            .args(["serve", protocol, "--journal"])
            .arg(&journal)
            .arg("--report")
            .arg(&report)
            .args(args)
            .stdout(Stdio::piped())
            .stderr(Stdio::piped())
            .spawn()
            .unwrap();
        let line = super::first_line(&mut child);
        assert!(line.starts_with("/dev/"), "paw serve printed {line:?}");
        Self {
            child,
            pty: line.trim().to_string(),
            journal,
            report,
        }
    }

    /// Stops the door (Ctrl-C): its report, and the journal as (line, text) in order.
    pub fn finish(mut self) -> (serde_json::Value, Vec<(usize, String)>) {
        let pid = self.child.id().to_string();
        assert!(Command::new("kill")
            .args(["-INT", &pid])
            .status()
            .unwrap()
            .success());
        let out = self.child.wait().unwrap();
        let mut err = String::new();
        if let Some(mut e) = self.child.stderr.take() {
            e.read_to_string(&mut err).unwrap();
        }
        assert!(out.success(), "paw serve failed: {err}");
        let report: serde_json::Value =
            serde_json::from_str(&std::fs::read_to_string(&self.report).unwrap()).unwrap();
        let journal = std::fs::read_to_string(&self.journal)
            .unwrap()
            .lines()
            .map(|l| {
                let (n, text) = l.split_once('\t').unwrap();
                (n.parse().unwrap(), text.to_string())
            })
            .collect();
        (report, journal)
    }
}

impl Drop for Door {
    fn drop(&mut self) {
        let _ = self.child.kill();
        let _ = self.child.wait();
    }
}

/// A report's final steps.
pub fn steps(report: &serde_json::Value) -> Vec<i64> {
    report["steps"]
        .as_array()
        .unwrap()
        .iter()
        .map(|v| v.as_i64().unwrap())
        .collect()
}

/// The final steps `paw send FILE` gives on the simulated board (with `args`).
pub fn send_steps(file: &Path, args: &[&str], dir: &Path) -> Vec<i64> {
    let report = dir.join("send.json");
    let out = Command::new(env!("CARGO_BIN_EXE_paw"))
        .arg("send")
        .arg(file)
        .arg("--report")
        .arg(&report)
        .args(args)
        .output()
        .unwrap();
    assert!(
        out.status.success(),
        "{}",
        String::from_utf8_lossy(&out.stderr)
    );
    let r: serde_json::Value =
        serde_json::from_str(&std::fs::read_to_string(report).unwrap()).unwrap();
    let s = &r["final_position_steps"];
    ["x", "y", "z", "e"]
        .iter()
        .map(|k| s[k].as_i64().unwrap())
        .collect()
}

/// A text client on a door's pseudo-terminal.
pub struct Line {
    port: Box<dyn serialport::SerialPort>,
    buf: Vec<u8>,
}

impl Line {
    /// Opens the door's pseudo-terminal.
    pub fn open(pty: &str) -> Self {
        let port = serialport::new(pty, 115_200)
            .timeout(Duration::from_millis(5))
            .open()
            .unwrap();
        Self {
            port,
            buf: Vec::new(),
        }
    }

    /// Writes bytes as they are.
    pub fn write(&mut self, bytes: &[u8]) {
        self.port.write_all(bytes).unwrap();
    }

    /// Reads lines until one satisfies `done` (or 10 s pass: then panics); every line read.
    pub fn until(&mut self, done: impl Fn(&str) -> bool) -> Vec<String> {
        self.until_within(done, Duration::from_secs(10))
    }

    /// [`Line::until`] waiting up to `limit`.
    pub fn until_within(&mut self, done: impl Fn(&str) -> bool, limit: Duration) -> Vec<String> {
        let end = Instant::now() + limit;
        let mut lines = Vec::new();
        loop {
            while let Some(i) = self.buf.iter().position(|&b| b == b'\n') {
                let l: Vec<u8> = self.buf.drain(..=i).collect();
                let l = String::from_utf8_lossy(&l).trim().to_string();
                if l.is_empty() {
                    continue;
                }
                let stop = done(&l);
                lines.push(l);
                if stop {
                    return lines;
                }
            }
            assert!(Instant::now() < end, "no answer; got {lines:?}");
            let mut b = [0u8; 4096];
            if let Ok(n) = self.port.read(&mut b) {
                self.buf.extend_from_slice(&b[..n]);
            }
        }
    }

    /// Sends one line and reads up to its answer (`ok`, `error:N`, or an `ALARM:`): every line.
    pub fn ask(&mut self, line: &str) -> Vec<String> {
        self.ask_within(line, Duration::from_secs(10))
    }

    /// [`Line::ask`] waiting up to `limit` (a line whose answer comes when its motion or dwell
    /// has run).
    pub fn ask_within(&mut self, line: &str, limit: Duration) -> Vec<String> {
        self.write(format!("{line}\n").as_bytes());
        self.until_within(
            |l| l == "ok" || l.starts_with("error:") || l.starts_with("ALARM:"),
            limit,
        )
    }

    /// A GRBL `?` answer.
    pub fn status(&mut self) -> String {
        self.write(b"?");
        self.until(|l| l.starts_with('<')).pop().unwrap()
    }

    /// A soft reset; waits for the welcome (the one the door printed when it started, still
    /// in the terminal's buffer, is dropped first).
    pub fn reset(&mut self) -> Vec<String> {
        std::thread::sleep(Duration::from_millis(100));
        self.port.clear(serialport::ClearBuffer::Input).unwrap();
        self.buf.clear();
        self.write(b"\x18");
        self.until(|l| l.starts_with("Grbl 1.1h"))
    }
}

/// The machine position in a GRBL status report, mm.
pub fn mpos(status: &str) -> [f64; 3] {
    let p = status
        .split("MPos:")
        .nth(1)
        .unwrap()
        .split('|')
        .next()
        .unwrap();
    let v: Vec<f64> = p.split(',').map(|x| x.parse().unwrap()).collect();
    [v[0], v[1], v[2]]
}

/// What a character-counting stream measured.
#[derive(Debug)]
pub struct Streamed {
    /// Lines answered `ok`.
    pub oks: usize,
    /// Lines answered `error:N`.
    pub errors: usize,
    /// Seconds from the first line to the last answer.
    pub seconds: f64,
    /// The most bytes ever in flight (never more than 128).
    pub most_in_flight: usize,
    /// Each `?`'s answer time, ms.
    pub status_ms: Vec<f64>,
}

/// Streams `lines` by character counting (Grbl's documented scheme: the bytes of every line
/// not yet answered stay within the 128-byte buffer), asking `?` every 50 ms meanwhile.
pub fn char_counting(pty: &str, lines: &[String]) -> Streamed {
    let mut line = Line::open(pty);
    line.reset();
    line.port.set_timeout(Duration::from_micros(200)).unwrap();
    let (mut in_flight, mut sent, mut oks, mut errors, mut most) = (Vec::new(), 0, 0, 0, 0);
    let mut asked: Vec<Instant> = Vec::new();
    let mut status_ms = Vec::new();
    let start = Instant::now();
    let mut next_ask = start;
    let mut out = Vec::new();
    while oks + errors < lines.len() {
        assert!(
            start.elapsed() < Duration::from_secs(600),
            "the stream stalled"
        );
        if Instant::now() >= next_ask {
            out.push(b'?');
            asked.push(Instant::now());
            next_ask += Duration::from_millis(50);
        }
        while sent < lines.len() && in_flight.iter().sum::<usize>() + lines[sent].len() < 128 {
            out.extend_from_slice(lines[sent].as_bytes());
            out.push(b'\n');
            in_flight.push(lines[sent].len() + 1);
            most = most.max(in_flight.iter().sum::<usize>());
            sent += 1;
        }
        if !out.is_empty() {
            line.write(&out);
            out.clear();
        }
        let mut b = [0u8; 4096];
        if let Ok(n) = line.port.read(&mut b) {
            line.buf.extend_from_slice(&b[..n]);
        }
        while let Some(i) = line.buf.iter().position(|&b| b == b'\n') {
            let l: Vec<u8> = line.buf.drain(..=i).collect();
            let l = String::from_utf8_lossy(&l);
            let l = l.trim();
            if l.starts_with('<') && !asked.is_empty() {
                status_ms.push(asked.remove(0).elapsed().as_secs_f64() * 1000.0);
            } else if l == "ok" || l.starts_with("error:") {
                if l == "ok" {
                    oks += 1;
                } else {
                    errors += 1;
                }
                in_flight.remove(0);
            }
        }
    }
    Streamed {
        oks,
        errors,
        seconds: start.elapsed().as_secs_f64(),
        most_in_flight: most,
        status_ms,
    }
}

/// A Marlin line with its number and checksum (XOR of the bytes before `*`).
pub fn numbered(n: i64, cmd: &str) -> String {
    let body = format!("N{n} {cmd}");
    let sum = body.bytes().fold(0u8, |a, b| a ^ b);
    format!("{body}*{sum}")
}
