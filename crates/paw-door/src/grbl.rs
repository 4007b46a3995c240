//! The GRBL 1.1 door: Grbl's serial interface (its interface documentation's message formats)
//! over a [`Machine`]. Real-time bytes act at once; every other byte goes through a 128-byte
//! receive buffer, as on Grbl, so character-counting senders can fill it exactly; one `ok` or
//! `error:N` per line.

use std::collections::VecDeque;
use std::path::PathBuf;
use std::time::Duration;

use paw_proto::msg::{Command, MachineState};
use paw_proto::transport::Transport;

mod system;

use super::grbl_codes as code;
use super::{Happened, Machine};
use paw_host::client::ClientError;

/// Grbl's serial receive buffer, bytes.
pub const RX_BUFFER: usize = 128;
/// What Grbl prints after a reset; senders look for it.
pub const WELCOME: &str = "\r\nGrbl 1.1h ['$' for help]\r\n";

/// Whether the machine takes G-code.
#[derive(Debug, Clone, Copy, PartialEq, Eq)]
enum Lock {
    /// Yes.
    Open,
    /// Alarm: only `$` commands until `$X` or `$H`.
    Alarm,
    /// Critical alarm (a limit): nothing until a soft reset (Ctrl-X).
    Critical,
}

/// The GRBL door's state.
pub struct Grbl {
    rx: VecDeque<u8>,
    /// Bytes the sender sent into a full receive buffer (lost, as on Grbl): a correct
    /// character-counting sender never causes one.
    pub overflows: usize,
    /// A line too long for the buffer is being dropped up to its end.
    discarding: bool,
    line_no: usize,
    check: bool,
    lock: Lock,
    jogging: bool,
    homing: bool,
    /// The line whose `ok` waits for the machine ($H, G38.x, M400).
    awaiting: Option<usize>,
    config_path: Option<PathBuf>,
    /// Feed, rapid and spindle overrides, percent.
    ov: (u8, u8, u8),
    out: Vec<u8>,
    /// Lines answered (ok or error).
    pub answered: usize,
}

/// Stands in the buffer for a line that was longer than it (no G-code has a NUL byte).
const TOO_LONG: u8 = 0;

fn mm3(p: [f64; 4]) -> String {
    format!("{:.3},{:.3},{:.3}", p[0], p[1], p[2])
}

impl Grbl {
    /// A door whose `$N=` writes go to `config_path` (kept in memory only when `None`).
    pub fn new(config_path: Option<PathBuf>) -> Self {
        Self {
            rx: VecDeque::with_capacity(RX_BUFFER),
            overflows: 0,
            discarding: false,
            line_no: 0,
            check: false,
            lock: Lock::Open,
            jogging: false,
            homing: false,
            awaiting: None,
            config_path,
            ov: (100, 100, 100),
            out: Vec::new(),
            answered: 0,
        }
    }

    /// What to send to the sender now.
    pub fn take_output(&mut self) -> Vec<u8> {
        std::mem::take(&mut self.out)
    }

    fn say(&mut self, line: &str) {
        self.out.extend_from_slice(line.as_bytes());
        self.out.extend_from_slice(b"\r\n");
    }

    fn ok(&mut self) {
        self.answered += 1;
        self.say("ok");
    }

    fn error(&mut self, n: u8, why: &str) {
        self.answered += 1;
        if !why.is_empty() {
            self.say(&format!("[MSG:{}]", why.replace([']', '\r', '\n'], " ")));
        }
        self.say(&format!("error:{n}"));
    }

    /// The welcome and, for a board that stands latched, the alarm: what a reset prints.
    pub fn greet<T: Transport>(&mut self, m: &mut Machine<T>) -> Result<(), ClientError> {
        self.out.extend_from_slice(WELCOME.as_bytes());
        let s = m.query()?;
        if matches!(s.state, MachineState::Alarm | MachineState::EStop) {
            self.lock = Lock::Alarm;
        }
        if self.lock != Lock::Open {
            self.say("[MSG:'$H'|'$X' to unlock]");
        }
        Ok(())
    }

    /// Takes bytes from the sender: real-time commands act now, the rest fills the buffer.
    pub fn input<T: Transport>(
        &mut self,
        m: &mut Machine<T>,
        bytes: &[u8],
    ) -> Result<(), ClientError> {
        let t = Duration::from_secs(5);
        for &b in bytes {
            match b {
                b'?' => {
                    let report = self.status(m)?;
                    self.say(&report);
                }
                b'!' => {
                    m.client.send(Command::FeedHold, t)?;
                }
                b'~' => {
                    m.client.send(Command::Resume, t)?;
                }
                0x18 => self.soft_reset(m)?,
                0x85 if self.jogging => {
                    m.cancel()?;
                    self.jogging = false;
                }
                0x90..=0x97 => self.override_byte(b),
                // Spindle overrides: paw's spindle power follows S only (reported at 100 %).
                0x80..=0xff => {}
                // The rest of a line longer than the buffer: dropped up to its end, where a
                // marker takes its place (answered `error:11` in turn, the next line read).
                b'\n' | b'\r' if self.discarding => {
                    self.discarding = false;
                    self.rx.extend([TOO_LONG, b'\n']);
                }
                _ if self.discarding => {}
                _ if self.rx.len() < RX_BUFFER => self.rx.push_back(b),
                // A full buffer holding no line end is one line longer than the buffer.
                _ if !self.rx.iter().any(|&c| c == b'\n' || c == b'\r') => {
                    self.rx.clear();
                    match b {
                        b'\n' | b'\r' => self.rx.extend([TOO_LONG, b'\n']),
                        _ => self.discarding = true,
                    }
                }
                _ => self.overflows += 1,
            }
        }
        self.send_overrides(m)
    }

    /// An override byte: the new percentages (sent once the bytes at hand are read).
    fn override_byte(&mut self, b: u8) {
        let feed = i16::from(self.ov.0);
        let feed = match b {
            0x90 => 100,
            0x91 => feed + 10,
            0x92 => feed - 10,
            0x93 => feed + 1,
            0x94 => feed - 1,
            _ => feed,
        }
        .clamp(10, 200) as u8;
        let rapid = match b {
            0x95 => 100,
            0x96 => 50,
            0x97 => 25,
            _ => self.ov.1,
        };
        self.ov = (feed, rapid, self.ov.2);
    }

    /// Sends the overrides the board does not have yet.
    fn send_overrides<T: Transport>(&mut self, m: &mut Machine<T>) -> Result<(), ClientError> {
        let t = Duration::from_secs(5);
        let (feed, rapid) = m.client.overrides;
        if feed != self.ov.0 {
            m.client
                .send(Command::FeedOverride { percent: self.ov.0 }, t)?;
        }
        if rapid != self.ov.1 {
            m.client
                .send(Command::RapidOverride { percent: self.ov.1 }, t)?;
        }
        Ok(())
    }

    /// Ctrl-X: the machine decelerates to a stop (paw keeps its exact position, so no alarm),
    /// everything queued and buffered is dropped, modes and overrides go back to their defaults.
    fn soft_reset<T: Transport>(&mut self, m: &mut Machine<T>) -> Result<(), ClientError> {
        m.reset()?;
        m.restart_modes()?;
        self.rx.clear();
        self.discarding = false;
        self.awaiting = None;
        self.jogging = false;
        self.homing = false;
        self.check = false;
        self.line_no = 0;
        if self.lock == Lock::Critical {
            self.lock = Lock::Alarm;
        }
        self.ov = (100, 100, 100);
        self.send_overrides(m)?;
        self.greet(m)
    }

    /// The real-time status report.
    pub fn status<T: Transport>(&mut self, m: &mut Machine<T>) -> Result<String, ClientError> {
        let s = m.query()?;
        let state = match s.state {
            _ if self.check => "Check",
            MachineState::Alarm | MachineState::EStop | MachineState::Error => "Alarm",
            _ if self.lock != Lock::Open => "Alarm",
            // The board says whether the hold still decelerates: a speed from two reports
            // reads 0 between the slow last steps of the stop.
            MachineState::Holding => "Hold:1",
            MachineState::Hold => "Hold:0",
            _ if self.homing => "Home",
            _ if self.jogging && !m.is_idle() => "Jog",
            MachineState::Running => "Run",
            MachineState::Idle if !m.is_idle() => "Run",
            MachineState::Idle => "Idle",
        };
        if m.is_idle() && s.state == MachineState::Idle {
            self.jogging = false;
        }
        let pos = paw_host::to_mm(s.position);
        let modes = m.interp.modes();
        let spindle = if modes.spindle == 5 {
            0.0
        } else {
            modes.spindle_speed
        };
        // Grbl's pin letters for the closed switches (left out when none is).
        let pins: String = [
            (paw_hal::switch::LIMIT_X, 'X'),
            (paw_hal::switch::LIMIT_Y, 'Y'),
            (paw_hal::switch::LIMIT_Z, 'Z'),
            (paw_hal::switch::PROBE, 'P'),
            (paw_hal::switch::ESTOP, 'R'),
            (paw_hal::switch::FEED_HOLD, 'H'),
            (paw_hal::switch::CYCLE_START, 'S'),
        ]
        .iter()
        .filter(|(bit, _)| s.switches & bit != 0)
        .map(|(_, c)| *c)
        .collect();
        let pins = if pins.is_empty() {
            pins
        } else {
            format!("|Pn:{pins}")
        };
        Ok(format!(
            "<{state}|MPos:{}|Bf:{},{}|FS:{:.0},{:.0}{pins}|Ov:{},{},{}|WCO:{}>",
            mm3(pos),
            m.free_blocks(),
            RX_BUFFER - self.rx.len(),
            m.speed,
            spindle,
            self.ov.0,
            self.ov.1,
            self.ov.2,
            mm3(m.interp.offset())
        ))
    }

    /// Runs the machine and takes the buffered lines it has room for.
    pub fn run<T: Transport>(&mut self, m: &mut Machine<T>) -> Result<(), ClientError> {
        for h in m.pump()? {
            self.happened(h);
        }
        while self.awaiting.is_none() && self.lock != Lock::Critical && m.has_room() {
            let Some(end) = self.rx.iter().position(|&b| b == b'\n' || b == b'\r') else {
                break;
            };
            let bytes: Vec<u8> = self.rx.drain(..=end).take(end).collect();
            let text = String::from_utf8_lossy(&bytes).trim().to_string();
            self.line(m, &text)?;
            for h in m.pump()? {
                self.happened(h);
            }
        }
        Ok(())
    }

    fn happened(&mut self, h: Happened) {
        match h {
            Happened::Done { line } => {
                if self.awaiting == Some(line) {
                    self.awaiting = None;
                    self.homing = false;
                    self.ok();
                }
            }
            Happened::HomingFailed { outcome, .. } => {
                self.say(&format!("ALARM:{}", code::for_homing(outcome)));
                self.lock = Lock::Alarm;
                self.finish_awaited();
            }
            Happened::NoContact { .. } => {
                self.say(&format!("ALARM:{}", code::ALARM_PROBE_FAIL));
                self.lock = Lock::Alarm;
                self.finish_awaited();
            }
            Happened::Probed(_) => {}
            Happened::Refused { line, code: c } => {
                self.say(&format!(
                    "[MSG:paw: the board refused line {line} ({c:?}); it stopped there]"
                ));
                self.say(&format!("ALARM:{}", code::ALARM_ABORT_CYCLE));
                self.lock = Lock::Alarm;
                self.finish_awaited();
            }
            Happened::Alarm { .. } => {
                self.say(&format!("ALARM:{}", code::ALARM_HARD_LIMIT));
                self.say("[MSG:Reset to continue]");
                self.lock = Lock::Critical;
                self.awaiting = None;
            }
        }
    }

    fn finish_awaited(&mut self) {
        if self.awaiting.take().is_some() {
            self.homing = false;
            self.ok();
        }
    }

    fn line<T: Transport>(&mut self, m: &mut Machine<T>, text: &str) -> Result<(), ClientError> {
        self.line_no += 1;
        if text.as_bytes() == [TOO_LONG] {
            self.overflows += 1;
            self.error(
                code::OVERFLOW,
                "the line is longer than the 128-byte buffer",
            );
            return Ok(());
        }
        if text.is_empty() {
            self.ok();
            return Ok(());
        }
        if let Some(cmd) = text.strip_prefix('$') {
            return self.system(m, cmd.trim());
        }
        if self.lock != Lock::Open {
            self.error(code::SYSTEM_GC_LOCK, "");
            return Ok(());
        }
        match m.line(self.line_no, text, self.check).map_err(|e| e.msg) {
            Ok(taken) => {
                for w in &taken.warnings {
                    self.say(&format!("[MSG:paw: {w}]"));
                }
                if taken.blocking {
                    self.awaiting = Some(self.line_no);
                } else {
                    self.ok();
                }
                if taken.estop {
                    // At once, not behind what is queued (Marlin's emergency parser acts so
                    // too); then the board stands latched and G-code is locked out until `$X`.
                    m.emergency_stop()?;
                    self.say("[MSG:paw: emergency stop (M112): '$X' to unlock]");
                    self.lock = Lock::Alarm;
                }
            }
            Err(msg) if code::is_soft_limit(&msg) && !self.check => {
                self.say(&format!("[MSG:paw: {msg}]"));
                self.say(&format!("ALARM:{}", code::ALARM_SOFT_LIMIT));
                self.say("[MSG:Reset to continue]");
                self.lock = Lock::Critical;
            }
            Err(msg) => self.error(code::for_message(&msg), &format!("paw: {msg}")),
        }
        Ok(())
    }
}
