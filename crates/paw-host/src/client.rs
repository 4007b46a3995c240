//! The host end of the link: handshake, flow-controlled sending, replies, status.

use paw_proto::units::Micrometres;
use std::collections::VecDeque;
use std::io;
use std::time::{Duration, Instant};

use crate::watch::{Dead, Watch, SILENCE};
use paw_proto::frame::MAX_FRAME;
use paw_proto::msg::{
    Command, DeviceInfo, ErrorCode, Event, HomeOutcome, JointStatus, MachineState, ProbeResult,
    Reply, Status,
};
use paw_proto::transport::Transport;
use paw_proto::{
    check_handshake, FlowControl, HandshakeError, Link, LinkConfig, LinkStats, PROTOCOL_VERSION,
    SCHEMA_FINGERPRINT,
};

/// A position as the board reports it (µm per axis) in millimetres.
pub fn to_mm(position: [i32; 4]) -> [f64; 4] {
    position.map(|um| Micrometres(um).to_mm())
}

/// The path speed (mm/min, over X Y Z) of a machine that went from `from` to `to` (µm per
/// axis) in `seconds`.
pub fn path_speed(from: [i32; 4], to: [i32; 4], seconds: f64) -> f64 {
    let d2: f64 = (0..3)
        .map(|k| (f64::from(to[k].wrapping_sub(from[k])) / 1000.0).powi(2))
        .sum();
    d2.sqrt() / seconds.max(1e-6) * 60.0
}

/// Why talking to a board failed.
#[derive(Debug, thiserror::Error)]
pub enum ClientError {
    /// The port failed.
    #[error("serial I/O: {0}")]
    Io(#[from] io::Error),
    /// No answer in time.
    #[error("the board did not answer within {0:?} (is it running, and on this port?)")]
    Timeout(Duration),
    /// The board fell silent while the host waited for it.
    #[error("the board stopped answering while paw waited for {waiting} (nothing heard for {quiet:.1?}): is it still powered and on this port?")]
    Silent {
        /// What the host was waiting for.
        waiting: &'static str,
        /// How long nothing was heard.
        quiet: Duration,
    },
    /// The board reports running a move but its position has not changed.
    #[error("the board reports running but has not moved for {still:.1?} while paw waited for {waiting}: its step output looks stuck")]
    StandsStill {
        /// What the host was waiting for.
        waiting: &'static str,
        /// How long it stood.
        still: Duration,
    },
    /// The board speaks another protocol.
    #[error("{0}")]
    Handshake(#[from] HandshakeError),
    /// The board refused the hello.
    #[error("the board refused the handshake: {0:?}")]
    Refused(ErrorCode),
}

impl ClientError {
    /// The same failure, named as part of a longer wait for `waiting` (a silent board while
    /// the host waited for a status report during it is silent during the whole wait).
    pub fn waiting_for(self, waiting: &'static str) -> Self {
        match self {
            Self::Silent { quiet, .. } => Self::Silent { waiting, quiet },
            Self::StandsStill { still, .. } => Self::StandsStill { waiting, still },
            other => other,
        }
    }
}

/// A connection to a board (real, emulated or simulated) over any transport.
pub struct Client<T: Transport> {
    io: T,
    link: Link<Command, Reply, 8, 64>,
    flow: FlowControl<64>,
    free: u16,
    /// The next command index.
    sent: u32,
    /// Commands answered: every index below this one has its reply.
    answered: u32,
    /// (first, last) command index of each command sent and not yet answered, in order.
    spans: VecDeque<(u32, u32)>,
    info: Option<DeviceInfo>,
    status: Option<(u32, Status)>,
    /// Commands the board refused, by index.
    pub errors: Vec<(u32, ErrorCode)>,
    /// Queued commands the board reported finished.
    pub finished: u32,
    /// The board's last status report's starved-stop count.
    pub starved: u32,
    /// The hard-limit alarm the board reported: switches and the command executing.
    pub alarm: Option<(u16, u32)>,
    /// The last queued command the board reported finished.
    pub last_finished: Option<u32>,
    /// The feed and rapid overrides this client last sent, percent (100, 100 until then).
    pub overrides: (u8, u8),
    /// The last probing move the board reported: its command index and result.
    pub probed: Option<(u32, ProbeResult)>,
    /// The last homing cycle the board reported: its command index and outcome.
    pub homed: Option<(u32, HomeOutcome)>,
    /// The answer to the last [`Command::QueryProbe`].
    probe_answer: Option<(u32, Option<ProbeResult>)>,
    /// The last `Reply::Joint` and the command index it answered.
    joint_answer: Option<(u32, JointStatus)>,
    status_pending: bool,
    /// When a status query last went out for room (they are paced, not sent back to back).
    asked: Instant,
    watch: Watch,
    start: Instant,
}

impl<T: Transport> Client<T> {
    /// A client on `io`; call [`Client::connect`] first.
    pub fn new(io: T) -> Self {
        Self {
            io,
            // The host starts sessions; late answers to its resets must not restart it.
            link: Link::new(LinkConfig {
                answer_resets: false,
                // Acks ride on the next command when one follows soon: on a 115 200-baud line
                // a separate 6-byte ack per reply would take a third of what moves need.
                ack_delay_ms: 3,
                ..LinkConfig::default()
            }),
            flow: FlowControl::new(),
            free: 0,
            sent: 0,
            answered: 0,
            spans: VecDeque::new(),
            info: None,
            status: None,
            errors: Vec::new(),
            finished: 0,
            starved: 0,
            alarm: None,
            last_finished: None,
            overrides: (100, 100),
            probed: None,
            homed: None,
            probe_answer: None,
            joint_answer: None,
            status_pending: false,
            asked: Instant::now(),
            watch: Watch::new(Instant::now()),
            start: Instant::now(),
        }
    }

    fn now(&self) -> u64 {
        self.start.elapsed().as_millis() as u64
    }

    /// Writes what the link has to send and handles what arrived.
    pub fn pump(&mut self) -> io::Result<bool> {
        let mut busy = false;
        let mut frame = [0u8; MAX_FRAME];
        while let Some(n) = self.link.poll_transmit(self.now(), &mut frame) {
            self.io.write_all(&frame[..n])?;
            busy = true;
        }
        let mut buf = [0u8; 1024];
        loop {
            let n = self.io.read_available(&mut buf)?;
            if n == 0 {
                break;
            }
            busy = true;
            self.watch.heard(Instant::now());
            self.link.handle_bytes(&buf[..n], self.now());
        }
        while let Some(r) = self.link.recv() {
            self.handle(r);
        }
        Ok(busy)
    }

    /// The board's queue has `free` slots after command `command` (an `Accepted` or a `Room`).
    fn room(&mut self, command: u32, free: u16) {
        self.free = free;
        self.flow.on_accepted(command, free);
    }

    fn handle(&mut self, r: Reply) {
        if let Reply::Event(e) = r {
            match e {
                Event::MoveFinished { finished, command } => {
                    self.finished = finished;
                    self.last_finished = Some(command);
                    self.watch.finished(command, finished, Instant::now());
                }
                Event::Alarm { switches, command } => self.alarm = Some((switches, command)),
                Event::Probed { command, result } => self.probed = Some((command, result)),
                Event::Homed { command, outcome } => self.homed = Some((command, outcome)),
                Event::Room {
                    command,
                    free_slots,
                } => self.room(command, free_slots),
                _ => {}
            }
            return;
        }
        // Replies come in command order, one per command.
        let (index, last) = self
            .spans
            .pop_front()
            .unwrap_or((self.answered, self.answered));
        match r {
            Reply::Hello(info) => {
                self.info = Some(info);
                self.free = info.queue_capacity;
                self.flow.on_accepted(index, info.queue_capacity);
            }
            Reply::Accepted {
                command,
                free_slots,
            } => self.room(command, free_slots),
            Reply::Status(s) => {
                self.status = Some((index, s));
                self.watch.status(&s, Instant::now());
                self.starved = s.starved;
                let capacity = self.info.map_or(0, |i| i.queue_capacity);
                self.free = capacity.saturating_sub(s.queue_depth);
                self.flow.on_accepted(index, self.free);
                self.status_pending = false;
            }
            Reply::Probe(p) => self.probe_answer = Some((index, p)),
            Reply::Joint(j) => self.joint_answer = Some((index, j)),
            Reply::Error { command, code } => {
                self.errors.push((command, code));
                self.flow.on_accepted(command, self.free);
            }
            _ => {}
        }
        self.answered = last.wrapping_add(1);
    }

    /// Waits for `done`, failing only once the board has said nothing for `timeout` (counted
    /// from the start of this wait at the earliest): [`ClientError::Silent`] naming `waiting`,
    /// or, when `None` (the first contact), [`ClientError::Timeout`].
    fn wait_until(
        &mut self,
        timeout: Duration,
        waiting: Option<&'static str>,
        mut done: impl FnMut(&Self) -> bool,
    ) -> Result<(), ClientError> {
        let begun = Instant::now();
        while !done(self) {
            if self.silent_for(begun, timeout) {
                return Err(match waiting {
                    Some(waiting) => ClientError::Silent {
                        waiting,
                        quiet: timeout,
                    },
                    None => ClientError::Timeout(timeout),
                });
            }
            if !self.pump()? {
                self.io.wait_readable(Duration::from_micros(100))?;
            }
        }
        Ok(())
    }

    /// Handshake: protocol version and schema fingerprint must match.
    pub fn connect(&mut self, timeout: Duration) -> Result<DeviceInfo, ClientError> {
        // A new session first, so a board that served another host is not confused.
        self.link.begin_reset(self.now());
        self.wait_until(timeout, None, |c| !c.link.is_resetting())?;
        // The board numbers the new session's commands from 0, and so does the client.
        self.sent = 0;
        self.answered = 0;
        self.spans.clear();
        self.flow = FlowControl::new();
        self.info = None;
        self.status = None;
        self.status_pending = false;
        self.watch.reset(Instant::now());
        // `errors`, `alarm`, `probed` and `homed` stay: what earlier sessions were told.
        self.finished = 0;
        self.last_finished = None;
        self.probe_answer = None;
        self.joint_answer = None;
        let index = self.send(
            Command::Hello {
                protocol: PROTOCOL_VERSION,
                schema: SCHEMA_FINGERPRINT,
            },
            timeout,
        )?;
        self.wait_until(timeout, None, |c| {
            c.info.is_some() || c.errors.iter().any(|e| e.0 == index)
        })?;
        if let Some(&(_, code)) = self.errors.iter().find(|e| e.0 == index) {
            return Err(ClientError::Refused(code));
        }
        let info = self.info.ok_or(ClientError::Timeout(timeout))?;
        check_handshake(info.protocol, info.schema)?;
        Ok(info)
    }

    /// Whether nothing has been heard for `timeout`, counting from `begun`'s start at the
    /// earliest.
    fn silent_for(&self, begun: Instant, timeout: Duration) -> bool {
        let now = Instant::now();
        now.saturating_duration_since(begun) > timeout && self.watch.quiet(now) > timeout
    }

    /// Whether a wait for `waiting` must give up now: the board has said nothing for
    /// [`SILENCE`], or has stood still on one of this session's moves for
    /// [`crate::watch::STANDSTILL`]. Every wait on the board's motion asks this: none has a
    /// fixed length.
    pub fn alive(&self, waiting: &'static str) -> Result<(), ClientError> {
        match self.watch.verdict(Instant::now(), SILENCE) {
            None => Ok(()),
            Some(Dead::Silent(quiet)) => Err(ClientError::Silent { waiting, quiet }),
            Some(Dead::StandsStill(still)) => Err(ClientError::StandsStill { waiting, still }),
        }
    }

    /// One round of a wait on the board: the link pumped, a status asked for every 20 ms (so a
    /// silent board and a board that stands still are told apart from a busy one), and
    /// [`Client::alive`] asked. `Ok(true)` when bytes moved.
    pub fn watch_board(&mut self, waiting: &'static str) -> Result<bool, ClientError> {
        let busy = self.pump()?;
        self.ask_status_every(Duration::from_millis(20))?;
        self.alive(waiting)?;
        Ok(busy)
    }

    /// A status query, unless one is out or the last went out less than `every` ago.
    fn ask_status_every(&mut self, every: Duration) -> Result<(), ClientError> {
        if !self.status_pending && self.link.can_send() && self.asked.elapsed() >= every {
            self.status_pending = true;
            self.asked = Instant::now();
            self.push(Command::QueryStatus)?;
        }
        Ok(())
    }

    /// Sends one command, waiting for window space and, for queue commands, for a free slot
    /// on the board — as long as the board answers and moves, however long that takes; it
    /// fails once the board has said nothing for `timeout` or stands still on a move.
    /// Returns the command's index.
    pub fn send(&mut self, cmd: Command, timeout: Duration) -> Result<u32, ClientError> {
        match cmd {
            Command::FeedOverride { percent } => self.overrides.0 = percent,
            Command::RapidOverride { percent } => self.overrides.1 = percent,
            _ => {}
        }
        let urgent = cmd.is_urgent();
        let slots = cmd.queue_slots();
        let queued = slots > 0;
        // Urgent commands pass the queue, not the link's window: many in a row (an operator
        // holding an override key) wait for acks like the rest.
        let begun = Instant::now();
        let waiting = if queued {
            "queue room on the board"
        } else {
            "the link to take a command"
        };
        loop {
            let ready = if urgent {
                self.link.can_send_urgent()
            } else {
                self.link.can_send() && (!queued || self.flow.can_send_n(slots))
            };
            if ready {
                break;
            }
            if self.silent_for(begun, timeout) {
                return Err(ClientError::Silent {
                    waiting,
                    quiet: timeout,
                });
            }
            if let Err(e @ ClientError::StandsStill { .. }) = self.alive(waiting) {
                return Err(e);
            }
            // Out of queue slots: ask how many the board has freed since.
            if !urgent && queued && !self.flow.can_send_n(slots) {
                self.ask_for_room()?;
            }
            if !self.pump()? {
                self.io.wait_readable(Duration::from_micros(200))?;
            }
        }
        let index = self.push(cmd)?;
        if queued {
            self.flow.on_sent_n(index, slots);
        }
        Ok(index)
    }

    /// Asks the board how many queue slots it has freed (a status query), unless a question
    /// is already out: for a caller that found no room with [`Client::can_send_now`] and will
    /// not wait in [`Client::send`].
    pub fn ask_for_room(&mut self) -> Result<(), ClientError> {
        // A question every millisecond at most: the board's `Room` events say the rest.
        self.ask_status_every(Duration::from_millis(1))
    }

    /// Waits until the board may have written or `timeout` passes (what a loop with nothing
    /// to do calls: on a serial port or pseudo-terminal it wakes as the bytes arrive).
    pub fn wait(&mut self, timeout: Duration) -> io::Result<()> {
        self.io.wait_readable(timeout)
    }

    /// Whether a command taking `slots` queue slots could be sent now without waiting.
    pub fn can_send_now(&self, slots: u16) -> bool {
        self.link.can_send() && self.flow.can_send_n(slots)
    }

    /// Free slots in the board's queue, as far as this client knows (its last `Accepted`,
    /// `Room` or status, less what it sent since).
    pub fn queue_free(&self) -> u16 {
        self.flow.available()
    }

    /// Hands one command to the link (which has room) and numbers it.
    fn push(&mut self, cmd: Command) -> Result<u32, ClientError> {
        let n = cmd.indices();
        self.watch.sent(self.sent, &cmd);
        let r = if cmd.is_urgent() {
            self.link.send_urgent(cmd)
        } else {
            self.link.send(cmd)
        };
        r.map_err(|_| ClientError::Timeout(Duration::ZERO))?;
        let index = self.sent;
        self.sent += n;
        self.spans.push_back((index, index + n - 1));
        self.pump()?;
        Ok(index)
    }

    /// One status report.
    pub fn status(&mut self, timeout: Duration) -> Result<Status, ClientError> {
        let index = self.send(Command::QueryStatus, timeout)?;
        self.wait_until(timeout, Some("a status report"), |c| {
            c.status.is_some_and(|(i, _)| i >= index)
        })?;
        self.status
            .map(|s| s.1)
            .ok_or(ClientError::Timeout(timeout))
    }

    /// The board's last probing result since it powered on (`None`: it has not probed).
    pub fn last_probe(&mut self, timeout: Duration) -> Result<Option<ProbeResult>, ClientError> {
        let index = self.send(Command::QueryProbe, timeout)?;
        self.wait_until(timeout, Some("the last probe's result"), |c| {
            c.probe_answer.is_some_and(|(i, _)| i >= index)
        })?;
        Ok(self.probe_answer.and_then(|p| p.1))
    }

    /// DC joint `joint`'s loop: angle, tracking error, the peak since the hello.
    pub fn joint(&mut self, joint: u8, timeout: Duration) -> Result<JointStatus, ClientError> {
        let index = self.send(Command::QueryJoint { joint }, timeout)?;
        self.wait_until(timeout, Some("a DC joint's status"), |c| {
            c.joint_answer.is_some_and(|(i, _)| i >= index) || c.errors.iter().any(|e| e.0 == index)
        })?;
        match self.joint_answer {
            Some((i, j)) if i >= index => Ok(j),
            _ => match self.errors.iter().find(|e| e.0 == index) {
                Some(&(_, code)) => Err(ClientError::Refused(code)),
                None => Err(ClientError::Timeout(timeout)),
            },
        }
    }

    /// Waits until every command was answered and the board is idle; returns its status.
    /// It waits as long as the board answers and moves ([`Client::alive`]).
    pub fn wait_idle(&mut self) -> Result<Status, ClientError> {
        self.wait_idle_polling(Duration::from_millis(2))
    }

    /// [`Client::wait_idle`], asking for a status every `every` (a long wait, such as a homing
    /// cycle, need not fill the line with status replies).
    pub fn wait_idle_polling(&mut self, every: Duration) -> Result<Status, ClientError> {
        let waiting = "the board to finish its moves";
        loop {
            let s = self.status(SILENCE).map_err(|e| e.waiting_for(waiting))?;
            if self.settled(&s) {
                return Ok(s);
            }
            self.alive(waiting)?;
            std::thread::sleep(every);
        }
    }

    /// Whether every command sent has its reply.
    pub fn all_answered(&self) -> bool {
        self.answered == self.sent
    }

    /// Whether the board, reporting `s`, has nothing more to do for this client: neither
    /// running nor held (a hold from the board's own button is resumed by its start button),
    /// nothing queued, every command answered (what [`Client::wait_idle`] waits for).
    pub fn settled(&self, s: &Status) -> bool {
        !(s.state == MachineState::Running || s.state.is_hold())
            && s.queue_depth == 0
            && self.all_answered()
    }

    /// The commands the board refused so far, each as "command N: Code" for a person.
    pub fn refusals(&self) -> Vec<String> {
        self.errors
            .iter()
            .map(|(i, c)| format!("command {i}: {c:?}"))
            .collect()
    }

    /// The link's counters.
    pub fn link_stats(&self) -> LinkStats {
        self.link.stats()
    }

    /// The board's hello, once connected.
    pub fn info(&self) -> Option<DeviceInfo> {
        self.info
    }
}
