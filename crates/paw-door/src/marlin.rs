//! The Marlin door: Marlin's host protocol (as 3D-printer hosts speak it) over a [`Machine`]:
//! `start` on connect, one `ok` per line, line numbers and checksums with `Resend:`, and the
//! M codes hosts send to find out what they talk to.

use std::collections::VecDeque;
use std::time::{Duration, Instant};

use paw_proto::msg::Command;
use paw_proto::transport::Transport;

use super::{Happened, Machine};
use paw_host::client::ClientError;

/// How often a line that waits for the machine says so (Marlin's host keepalive).
const KEEPALIVE: Duration = Duration::from_secs(2);
/// The longest line kept; a longer one is an error.
const MAX_LINE: usize = 256;

/// The Marlin door's state.
pub struct Marlin {
    partial: Vec<u8>,
    /// The line being read is longer than [`MAX_LINE`]: it is refused whole at its end.
    overlong: bool,
    /// Lines read, or the length of one too long to keep.
    lines: VecDeque<Result<String, usize>>,
    /// The last good line number (Marlin's `gcode_LastN`).
    last_n: i64,
    /// The line whose `ok` waits for the machine (M400, G28, G38.x), and since when.
    awaiting: Option<(usize, Instant)>,
    keepalive: Instant,
    count: usize,
    halted: bool,
    out: Vec<u8>,
    /// `Resend:` requests sent.
    pub resends: usize,
    /// Lines answered `ok`.
    pub answered: usize,
    /// M112, M410 and M108 lines read and not yet acted on: Marlin's emergency parser acts on
    /// them as they arrive, ahead of every line buffered before them.
    emergency: Vec<&'static str>,
}

impl Default for Marlin {
    fn default() -> Self {
        Self::new()
    }
}

/// The emergency command a line is (`M112`, `M410`, `M108`), whatever its line number and
/// checksum, as Marlin's emergency parser reads it.
fn emergency_code(line: &str) -> Option<&'static str> {
    let mut body = line.trim();
    if let Some(rest) = body.strip_prefix(['N', 'n']) {
        body = rest.trim_start_matches(|c: char| c.is_ascii_digit() || c == '-');
    }
    let body = body.split('*').next().unwrap_or("").trim();
    let word = body.split_whitespace().next().unwrap_or("");
    ["M112", "M410", "M108"]
        .into_iter()
        .find(|c| word.eq_ignore_ascii_case(c))
}

/// A line number a host may set with `M110`: 0 … 2³¹ − 1 (Marlin's 32-bit counter).
fn line_number(n: i64) -> Result<i64, String> {
    if (0..=i64::from(i32::MAX)).contains(&n) {
        Ok(n)
    } else {
        Err(format!(
            "Error:M110 N{n} is not a line number 0…{}",
            i32::MAX
        ))
    }
}

/// What a numbered line is once its number and checksum are checked.
enum Checked<'a> {
    /// A good line (its command text).
    Good(&'a str),
    /// Asks the host to send line `n` again, for `why`.
    Resend(&'static str),
    /// An `M110`: number lines from here.
    Renumber(i64),
}

impl Marlin {
    /// A door that has just said `start`.
    pub fn new() -> Self {
        let mut m = Self {
            partial: Vec::new(),
            overlong: false,
            lines: VecDeque::new(),
            last_n: 0,
            awaiting: None,
            keepalive: Instant::now(),
            count: 0,
            halted: false,
            out: Vec::new(),
            resends: 0,
            answered: 0,
            emergency: Vec::new(),
        };
        m.say("start");
        m.say(&format!(
            "echo:paw {} (Marlin host protocol)",
            env!("CARGO_PKG_VERSION")
        ));
        m
    }

    /// What to send to the host now.
    pub fn take_output(&mut self) -> Vec<u8> {
        std::mem::take(&mut self.out)
    }

    fn say(&mut self, line: &str) {
        self.out.extend_from_slice(line.as_bytes());
        self.out.push(b'\n');
    }

    /// A line's `ok` (with what follows it on the same line, as `ok T:0`), counted.
    fn ok(&mut self, rest: &str) {
        self.answered += 1;
        self.say(&format!("ok{rest}"));
    }

    /// Takes bytes from the host.
    pub fn input(&mut self, bytes: &[u8]) {
        for &b in bytes {
            if b == b'\n' || b == b'\r' {
                let line = String::from_utf8_lossy(&self.partial).trim().to_string();
                if self.overlong {
                    self.lines.push_back(Err(self.partial.len()));
                } else if !line.is_empty() {
                    if let Some(code) = emergency_code(&line) {
                        self.emergency.push(code);
                    }
                    self.lines.push_back(Ok(line));
                }
                self.partial.clear();
                self.overlong = false;
            } else if self.partial.len() < MAX_LINE {
                self.partial.push(b);
            } else {
                self.overlong = true;
            }
        }
    }

    /// Runs the machine and answers the lines it has room for.
    pub fn run<T: Transport>(&mut self, m: &mut Machine<T>) -> Result<(), ClientError> {
        let t = Duration::from_secs(5);
        for code in std::mem::take(&mut self.emergency) {
            match code {
                "M112" => {
                    m.emergency_stop()?;
                    self.halted = true;
                    self.finish_awaited();
                }
                "M410" => m.cancel()?,
                _ => {
                    m.client.send(Command::Resume, t)?;
                }
            }
        }
        for h in m.pump()? {
            self.happened(h);
        }
        if let Some((_, since)) = self.awaiting {
            if since.elapsed() > KEEPALIVE && self.keepalive.elapsed() > KEEPALIVE {
                self.keepalive = Instant::now();
                self.say("echo:busy: processing");
            }
        }
        while self.awaiting.is_none() && m.has_room() {
            let Some(line) = self.lines.pop_front() else {
                break;
            };
            match line {
                Ok(line) => self.line(m, &line)?,
                Err(_) => {
                    // Nothing of a line cut short runs; a numbered one is asked for again.
                    self.resends += 1;
                    self.say(&format!(
                        "Error:Line too long (paw reads {MAX_LINE} bytes), Last Line: {}",
                        self.last_n
                    ));
                    self.say(&format!("Resend: {}", self.last_n + 1));
                    self.ok("");
                }
            }
            for h in m.pump()? {
                self.happened(h);
            }
        }
        Ok(())
    }

    fn happened(&mut self, h: Happened) {
        match h {
            Happened::Done { line } => {
                if self.awaiting.is_some_and(|a| a.0 == line) {
                    self.awaiting = None;
                    self.ok("");
                }
            }
            Happened::HomingFailed { outcome, .. } => {
                self.say(&format!(
                    "Error:Homing failed ({outcome:?}): the board stands in alarm; M999 clears it"
                ));
                self.finish_awaited();
            }
            Happened::NoContact { .. } => {
                self.say("Error:Failed to reach target (the probe did not change)");
                self.finish_awaited();
            }
            Happened::Probed(p) => {
                let mm = paw_host::to_mm(p.position);
                self.say(&format!(
                    "echo:probe X:{:.3} Y:{:.3} Z:{:.3} ({})",
                    mm[0],
                    mm[1],
                    mm[2],
                    if p.contact { "contact" } else { "no contact" }
                ));
            }
            Happened::Refused { line, code } => {
                self.say(&format!(
                    "Error:the board refused line {line} ({code:?}); it stopped there"
                ));
                self.finish_awaited();
            }
            Happened::Alarm { switches } => {
                let names: Vec<&str> = paw_hal::switch::names(switches).collect();
                self.say(&format!(
                    "Error:Printer halted: a hard limit tripped ({}); M999 clears it",
                    names.join(", ")
                ));
                self.finish_awaited();
            }
        }
    }

    fn finish_awaited(&mut self) {
        if self.awaiting.take().is_some() {
            self.ok("");
        }
    }

    /// Checks a line's number and checksum (Marlin's rules).
    fn check<'a>(&self, line: &'a str) -> Checked<'a> {
        let Some(rest) = line.strip_prefix(['N', 'n']) else {
            return Checked::Good(line);
        };
        let digits = rest
            .find(|c: char| !(c.is_ascii_digit() || c == '-'))
            .unwrap_or(rest.len());
        let Ok(n) = rest[..digits].parse::<i64>() else {
            return Checked::Resend("Line Number is not Last Line Number+1");
        };
        let (body, sum) = match line.rsplit_once('*') {
            Some((body, sum)) => (body, Some(sum.trim())),
            None => (line, None),
        };
        let text = body[1 + digits..].trim();
        let Some(sum) = sum else {
            return Checked::Resend("No Checksum with line number");
        };
        let want = body.bytes().fold(0u8, |a, b| a ^ b);
        if sum.parse::<u8>() != Ok(want) {
            return Checked::Resend("checksum mismatch");
        }
        let upper = text.to_ascii_uppercase();
        if upper.starts_with("M110") {
            return Checked::Renumber(n);
        }
        if n != self.last_n + 1 {
            return Checked::Resend("Line Number is not Last Line Number+1");
        }
        Checked::Good(text)
    }

    fn line<T: Transport>(&mut self, m: &mut Machine<T>, raw: &str) -> Result<(), ClientError> {
        let text = match self.check(raw) {
            Checked::Good(t) => t.to_string(),
            Checked::Resend(why) => {
                self.resends += 1;
                self.say(&format!("Error:{why}, Last Line: {}", self.last_n));
                self.say(&format!("Resend: {}", self.last_n + 1));
                self.ok("");
                return Ok(());
            }
            Checked::Renumber(n) => {
                // `N-1 M110` (Printrun's reset) makes the next line 0.
                match line_number(n + 1) {
                    Ok(_) => self.last_n = n,
                    Err(_) => self.say(&format!(
                        "Error:N{n} M110 is not a line number -1…{}",
                        i32::MAX - 1
                    )),
                }
                self.ok("");
                return Ok(());
            }
        };
        if raw.starts_with(['N', 'n']) {
            self.last_n += 1;
        }
        self.count += 1;
        let t = Duration::from_secs(5);
        let upper = text.to_ascii_uppercase();
        let code = upper
            .split(|c: char| !c.is_ascii_alphanumeric())
            .next()
            .unwrap_or("");
        match code {
            "M110" => {
                // Unnumbered M110 N…: the next line is N + 1.
                if let Some(n) = upper.split_whitespace().find_map(|w| w.strip_prefix('N')) {
                    match n
                        .parse::<i64>()
                        .map_err(|_| n.to_string())
                        .and_then(|v| line_number(v).map_err(|_| n.to_string()))
                    {
                        Ok(v) => self.last_n = v,
                        Err(bad) => self.say(&format!(
                            "Error:M110 N{bad} is not a line number 0…{}",
                            i32::MAX
                        )),
                    }
                }
                self.ok("");
            }
            "M105" => self.ok(" T:0"),
            "M115" => {
                self.say(&format!(
                    "FIRMWARE_NAME:paw {} (Marlin host protocol; no heaters) SOURCE_CODE_URL:docs/frontends.md PROTOCOL_VERSION:1.0 MACHINE_TYPE:paw EXTRUDER_COUNT:1",
                    env!("CARGO_PKG_VERSION")
                ));
                for (cap, on) in [
                    ("BUSY_PROTOCOL", 1),
                    ("EMERGENCY_PARSER", 1),
                    ("AUTOREPORT_TEMP", 0),
                    ("EEPROM", 0),
                    ("PROGRESS", 0),
                    ("SOFTWARE_POWER", 0),
                    ("TOGGLE_LIGHTS", 0),
                ] {
                    self.say(&format!("Cap:{cap}:{on}"));
                }
                self.ok("");
            }
            "M114" => {
                let p = m.planned();
                let off = m.interp.offset();
                let s = m.query()?;
                self.say(&format!(
                    "X:{:.2} Y:{:.2} Z:{:.2} E:{:.2} Count X:{} Y:{} Z:{}",
                    p[0] - off[0],
                    p[1] - off[1],
                    p[2] - off[2],
                    p[3] - off[3],
                    s.steps[0],
                    s.steps[1],
                    s.steps[2]
                ));
                self.ok("");
            }
            // The emergency parser acted on these when they arrived (`run`); in their turn
            // they are only answered.
            "M112" => {
                self.halted = true;
                self.say("Error:Printer halted. kill() called! (M999 clears it)");
            }
            "M410" | "M108" => self.ok(""),
            "M999" => {
                m.client.send(Command::Unlock, t)?;
                m.reset()?;
                self.halted = false;
                self.ok("");
            }
            _ if self.halted => {
                // Nothing runs; the `ok` lets a host that waits for it send M999.
                self.say("Error:Printer halted. kill() called! (M999 clears it)");
                self.ok("");
            }
            _ => match m.line(self.count, &text, false).map_err(|e| e.msg) {
                Ok(taken) => {
                    for w in &taken.warnings {
                        self.say(&format!("echo:paw: {w}"));
                    }
                    if taken.blocking {
                        self.awaiting = Some((self.count, Instant::now()));
                        self.keepalive = Instant::now();
                    } else {
                        self.ok("");
                    }
                }
                Err(msg) if msg.starts_with("unknown code") => {
                    self.say(&format!("echo:Unknown command: \"{text}\""));
                    self.ok("");
                }
                Err(msg) => {
                    self.say(&format!("Error:{msg}"));
                    self.ok("");
                }
            },
        }
        Ok(())
    }
}
