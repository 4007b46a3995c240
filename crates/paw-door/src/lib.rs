//! # paw-door — the front doors
//!
//! The text protocols senders already speak — [`grbl`] (GRBL 1.1: cncjs,
//! Universal G-code Sender, bCNC, gSender) and [`marlin`] (Marlin's host protocol: OctoPrint,
//! Printrun, Pronterface) — served over a paw board. Each door reads lines, answers them as that
//! firmware would, and drives a [`Machine`]: paw's interpreter, its lookahead over a window of
//! moves, and the board's link, as `paw send` uses them (docs/frontends.md).

mod dispatch;
pub mod grbl;
mod grbl_codes;
mod grbl_settings;
pub mod listen;
pub mod marlin;
pub mod summary;

use std::collections::VecDeque;
use std::io::Write;
use std::time::{Duration, Instant};

use paw_gcode::{job, Interpreter, MachineConfig, Op, Streamer};
use paw_proto::msg::{Command, ErrorCode, HomeOutcome, MachineState, ProbeResult, Status};
use paw_proto::transport::Transport;

use paw_host::client::{Client, ClientError};
use paw_host::pack::Packer;

/// Moves the door holds back for the lookahead before it sends the first of them.
pub const WINDOW: usize = 8;
/// Steps (moves and the rest) the door takes from the sender before the board has room: its
/// planner buffer, as Grbl's 16 blocks.
pub const BLOCKS: usize = 16;
/// With no new line for this long, the moves held for the lookahead go out (ending at rest).
const QUIET: Duration = Duration::from_millis(30);
/// How often a wait (M400, a cycle) asks the board how it is doing.
const POLL: Duration = Duration::from_millis(10);

/// What the door waits for before it sends more.
#[derive(Debug, Clone)]
enum Wait {
    /// The board to finish everything (M400, M0, before a cycle): then `then`.
    Idle { line: usize, then: Then },
    /// A cycle's result.
    Cycle {
        index: u32,
        command: Command,
        require: bool,
        line: usize,
    },
}

/// What follows an idle wait.
#[derive(Debug, Clone)]
enum Then {
    Nothing,
    Hold,
    Cycle(Command, bool),
}

/// Something the door tells the sender about.
#[derive(Debug, Clone, PartialEq)]
pub enum Happened {
    /// The blocking step (M400, a cycle) of `line` finished.
    Done {
        /// Its line.
        line: usize,
    },
    /// A homing cycle did not home.
    HomingFailed {
        /// Its line.
        line: usize,
        /// What the board said.
        outcome: HomeOutcome,
    },
    /// A G38.2/G38.4 ended without contact.
    NoContact {
        /// Its line.
        line: usize,
    },
    /// A probe's result.
    Probed(ProbeResult),
    /// The board refused a command of `line` (the door stopped and started a new session).
    Refused {
        /// Its line.
        line: usize,
        /// Why.
        code: ErrorCode,
    },
    /// A hard limit tripped: the board stands in alarm.
    Alarm {
        /// The switches (`paw_hal::switch` mask).
        switches: u16,
    },
}

/// What taking a line did.
#[derive(Debug, Clone, Default, PartialEq)]
pub struct Taken {
    /// Codes skipped, with why.
    pub warnings: Vec<String>,
    /// The line waits for the machine (M400, a homing or probing cycle): its answer comes
    /// with [`Happened::Done`] (or the cycle's failure).
    pub blocking: bool,
    /// The line was an emergency stop (M112): the board stands latched.
    pub estop: bool,
}

/// A board behind a door: the interpreter's modes, the lookahead window, the link.
pub struct Machine<T: Transport> {
    /// The link to the board.
    pub client: Client<T>,
    /// The modal state after every line taken.
    pub interp: Interpreter,
    /// Grbl's reading of the dialect: G4 P in seconds, and a G4 answered once it has run.
    grbl: bool,
    streamer: Streamer,
    packer: Packer,
    wait: Option<Wait>,
    polled: Instant,
    tick_hz: u32,
    capacity: u16,
    /// Lines with commands on the board not finished yet: (last command index, line).
    running: VecDeque<(u32, usize)>,
    /// The text of the last lines taken, for the journal.
    texts: VecDeque<(usize, String)>,
    journal: Option<Box<dyn Write + Send>>,
    last_input: Instant,
    status: Option<(Instant, Status)>,
    /// The path speed the last two status reports give, mm/min.
    pub speed: f64,
    /// The last probe's result.
    pub probe: Option<ProbeResult>,
    refused: usize,
    /// Lines whose commands have all finished, counted.
    pub finished_lines: usize,
    /// Commands sent to the board.
    pub sent_commands: usize,
    events: Vec<Happened>,
    /// Whose reading of the dialect's differing codes (G28, G30, G4 P).
    dialect: paw_gcode::Dialect,
    /// The state file the work offsets are kept in (none: for this session only), and the
    /// offsets kept: those of the last line run (not of lines only checked, Grbl's `$C`).
    offsets: (Option<std::path::PathBuf>, paw_gcode::wcs::Stored),
}

use paw_host::client::to_mm as mm;

impl<T: Transport> Machine<T> {
    /// Connects to the board on `client`, sends `cfg`'s axis settings, and starts the
    /// interpreter where the board stands. `journal` gets `line<TAB>text` for every line whose
    /// commands all finished on the board, in order.
    pub fn start(
        mut client: Client<T>,
        cfg: &MachineConfig,
        journal: Option<Box<dyn Write + Send>>,
    ) -> Result<Self, ClientError> {
        let info = client.connect(Duration::from_secs(5))?;
        let mut m = Self {
            client,
            interp: Interpreter::new("line", cfg, [0.0; 4]),
            grbl: false,
            streamer: Streamer::new(cfg, info.tick_hz, WINDOW),
            packer: Packer::new(),
            wait: None,
            polled: Instant::now(),
            tick_hz: info.tick_hz,
            capacity: info.queue_capacity,
            running: VecDeque::new(),
            texts: VecDeque::new(),
            journal,
            last_input: Instant::now(),
            status: None,
            speed: 0.0,
            probe: None,
            refused: 0,
            finished_lines: 0,
            sent_commands: 0,
            events: Vec::new(),
            dialect: paw_gcode::Dialect::Paw,
            offsets: (None, cfg.offsets),
        };
        m.configure(cfg)?;
        Ok(m)
    }

    /// Sends `cfg`'s axis settings and restarts the interpreter where the board stands, in
    /// `cfg`'s default modes.
    fn configure(&mut self, cfg: &MachineConfig) -> Result<(), ClientError> {
        let t = Duration::from_secs(5);
        for c in job::configure(cfg, self.tick_hz) {
            self.client.send(c, t)?;
        }
        let s = self.client.status(t)?;
        self.interp = self.fresh(cfg, mm(s.position));
        self.streamer = Streamer::new(cfg, self.tick_hz, WINDOW);
        self.refused = self.client.errors.len();
        Ok(())
    }

    /// Reads lines as Grbl does: G4's P in seconds, and a dwell's line answered when the
    /// dwell has run (senders use `G4 P0` to wait for the machine).
    pub fn grbl_dialect(&mut self) {
        self.grbl = true;
        self.set_dialect(paw_gcode::Dialect::Grbl);
    }

    /// Reads G28, G30 and G4's P as `dialect` does (docs/gcode.md's table).
    pub fn set_dialect(&mut self, dialect: paw_gcode::Dialect) {
        self.dialect = dialect;
        self.interp.set_dialect(dialect);
    }

    /// Keeps the work offsets (G10, G28.1, G30.1) in `file` as they change, as Grbl keeps
    /// them in EEPROM; `None`: for this session only.
    pub fn keep_offsets(&mut self, file: Option<std::path::PathBuf>) {
        self.offsets.0 = file;
    }

    /// Keeps the offsets when a line changed them: `Err` with why they could not be written.
    fn save_offsets(&mut self) -> Result<(), String> {
        let now = self.interp.offsets().stored;
        if now == self.offsets.1 {
            return Ok(());
        }
        let first = self.offsets.1 == self.interp.config().offsets;
        self.offsets.1 = now;
        match &self.offsets.0 {
            Some(file) => {
                paw_gcode::config_file::save_offsets(file, &now).map_err(|e| e.to_string())
            }
            None if first => Err(
                "no machine config file to keep them beside: they last until paw serve ends".into(),
            ),
            None => Ok(()),
        }
    }

    /// A new interpreter where the board stands, in the default modes: the coordinate systems
    /// and stored positions stay (they are kept), the G92 offset and tool length do not.
    fn fresh(&self, cfg: &MachineConfig, at: [f64; 4]) -> Interpreter {
        let mut cfg = cfg.clone();
        cfg.offsets = self.offsets.1;
        let mut i = Interpreter::new("line", &cfg, at);
        i.set_dialect(self.dialect);
        i
    }

    /// Starts the modes over (as a Grbl reset does): defaults, G54, no G92 offset or tool
    /// length, where the board stands; the coordinate systems stay.
    pub fn restart_modes(&mut self) -> Result<(), ClientError> {
        let s = self.client.status(Duration::from_secs(3))?;
        let cfg = self.interp.config().clone();
        self.interp = self.fresh(&cfg, mm(s.position));
        Ok(())
    }

    /// Whether another line may be taken now: no wait in progress and room in the buffer.
    pub fn has_room(&self) -> bool {
        self.wait.is_none() && self.streamer.ready() + self.streamer.waiting() < BLOCKS
    }

    /// Free blocks of the door's planner buffer (Grbl's `Bf:` first figure).
    pub fn free_blocks(&self) -> usize {
        BLOCKS.saturating_sub(self.streamer.ready() + self.streamer.waiting())
    }

    /// Whether the door and the board have nothing left to do.
    pub fn is_idle(&self) -> bool {
        self.wait.is_none()
            && self.streamer.ready() == 0
            && self.streamer.waiting() == 0
            && self.running.is_empty()
    }

    /// Interprets line `n` and queues what it does; `Err` with what is wrong and where when it
    /// is bad (nothing of it runs). With `check`, the line is only interpreted (Grbl's `$C`).
    pub fn line(
        &mut self,
        n: usize,
        text: &str,
        check: bool,
    ) -> Result<Taken, paw_gcode::GcodeError> {
        self.last_input = Instant::now();
        let (ops, warns) = self.interp.line(n, Ok(text))?;
        let mut warns: Vec<String> = warns.into_iter().map(|w| w.msg).collect();
        if check {
            // Grbl's check mode writes no offsets: the next reset forgets what it set.
        } else if let Err(e) = self.save_offsets() {
            warns.push(format!("the work offsets could not be kept: {e}"));
        }
        if self.journal.is_some() {
            if self.texts.len() >= usize::from(self.capacity) + 2 * BLOCKS + 8 {
                self.texts.pop_front();
            }
            self.texts.push_back((n, text.to_string()));
        }
        // A program's end (M2, M30) ends it; the next line starts the next.
        self.interp.restart();
        let dwell = self.grbl && ops.iter().any(|o| matches!(o, Op::Dwell(_)));
        let blocking = dwell
            || ops
                .iter()
                .any(|o| matches!(o, Op::Home(_) | Op::Probe { .. } | Op::Wait));
        if !check {
            for op in &ops {
                self.push(op, n);
            }
            if dwell {
                self.push(&Op::Wait, n);
            }
        }
        Ok(Taken {
            warnings: warns,
            blocking: blocking && !check,
            estop: !check && ops.contains(&Op::EmergencyStop),
        })
    }

    /// Queues one operation of line `n` (a jog's moves, a homing cycle).
    pub fn push(&mut self, op: &Op, n: usize) {
        self.last_input = Instant::now();
        self.streamer.push(op, n);
    }

    /// Sends what can go now, follows waits and the board's reports; returns what the
    /// sender should hear about.
    pub fn pump(&mut self) -> Result<Vec<Happened>, ClientError> {
        self.client.pump()?;
        loop {
            if self.wait.is_some() {
                if !self.follow_wait()? {
                    break;
                }
                continue;
            }
            if self.streamer.ready() == 0 {
                if self.streamer.waiting() == 0 {
                    break;
                }
                // The sender went quiet: what waits goes out, ending at rest. The board about
                // to run dry: the oldest waiting move goes out, planned to stop after the rest.
                if self.last_input.elapsed() > QUIET {
                    self.streamer.flush();
                } else if self.capacity.saturating_sub(self.client.queue_free()) < 2 {
                    self.streamer.release(1);
                } else {
                    break;
                }
                continue;
            }
            if !self.send_next()? {
                break;
            }
        }
        self.track();
        // Everything sent: ask now and then what has finished (the board says so with its
        // status when no more commands come).
        if self.wait.is_none()
            && self.streamer.ready() + self.streamer.waiting() == 0
            && !self.running.is_empty()
            && self.polled.elapsed() >= POLL
        {
            self.polled = Instant::now();
            self.query()?;
            self.track();
        }
        self.check_refusals()?;
        Ok(std::mem::take(&mut self.events))
    }

    /// Stops the board (decelerating), drops everything queued, starts a new session and
    /// continues from where the machine stands, modes kept.
    pub fn reset(&mut self) -> Result<Status, ClientError> {
        let s = self.abort()?;
        self.streamer.clear();
        self.wait = None;
        self.running.clear();
        // The journal lists lines of this session only: line numbers start again after it.
        self.texts.clear();
        self.packer = Packer::new();
        self.client.connect(Duration::from_secs(5))?;
        // What the last session was told has been acted on.
        self.client.alarm = None;
        let cfg = self.interp.config().clone();
        let t = Duration::from_secs(5);
        for c in job::configure(&cfg, self.tick_hz) {
            self.client.send(c, t)?;
        }
        self.refused = self.client.errors.len();
        self.interp.resync(mm(s.position));
        Ok(s)
    }

    /// Emergency stop (`M112`): the pulses stop at once and the board latches in e-stop;
    /// everything streamed or waiting here is forgotten (none of it will finish).
    pub fn emergency_stop(&mut self) -> Result<(), ClientError> {
        self.client
            .send(Command::EmergencyStop, Duration::from_secs(5))?;
        self.streamer.clear();
        self.wait = None;
        self.running.clear();
        self.packer = Packer::new();
        self.resync()
    }

    /// The next line starts where the board stands (after an e-stop cut a move short, the
    /// program's planned position is not the machine's).
    pub fn resync(&mut self) -> Result<(), ClientError> {
        let s = self.client.status(Duration::from_secs(3))?;
        self.interp.resync(mm(s.position));
        Ok(())
    }

    /// Stops a jog (or anything else) without a new session: hold, drop, continue from where
    /// the machine stands.
    pub fn cancel(&mut self) -> Result<(), ClientError> {
        self.streamer.clear();
        let s = self.abort()?;
        self.running.clear();
        self.packer = Packer::new();
        self.interp.resync(mm(s.position));
        Ok(())
    }

    /// The operator's stop (`Abort`: hold, then drop the queue at standstill); the board's
    /// status once it stands.
    fn abort(&mut self) -> Result<Status, ClientError> {
        paw_host::operator::abort(&mut self.client, &std::sync::atomic::AtomicBool::new(false))
            .map_err(|e| match e {
                paw_host::session::SessionError::Client(c) => c,
                other => ClientError::Io(std::io::Error::other(other.to_string())),
            })
    }

    /// A fresh status report (and the path speed from the one before).
    pub fn query(&mut self) -> Result<Status, ClientError> {
        let s = self.client.status(Duration::from_secs(3))?;
        let now = Instant::now();
        if let Some((at, p)) = self.status {
            let dt = now.duration_since(at).as_secs_f64();
            if dt >= 0.004 {
                self.speed = paw_host::client::path_speed(p.position, s.position, dt);
                self.status = Some((now, s));
            }
        } else {
            self.status = Some((now, s));
        }
        if !(s.state == MachineState::Running || s.state.is_hold()) {
            self.speed = 0.0;
        }
        Ok(s)
    }

    /// Writes a setting change into the interpreter and the board.
    pub fn set_config(&mut self, cfg: MachineConfig) -> Result<(), ClientError> {
        let t = Duration::from_secs(5);
        for c in job::configure(&cfg, self.tick_hz) {
            self.client.send(c, t)?;
        }
        self.interp.set_config(cfg.clone());
        self.streamer = Streamer::new(&cfg, self.tick_hz, WINDOW);
        Ok(())
    }

    /// The machine position after everything taken so far, mm (what Marlin's `M114` reports).
    pub fn planned(&self) -> [f64; 4] {
        self.interp.machine_position()
    }
}
