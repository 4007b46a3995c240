//! The operator's controls while a job streams: hold, resume, stop, feed override — from
//! Ctrl-C, from lines on standard input (`hold`, `resume`, `stop`, `feed 50`), or from a test.

use std::io::BufRead;
use std::sync::atomic::{AtomicBool, Ordering};
use std::sync::mpsc::{channel, Receiver};
use std::sync::Mutex;
use std::time::{Duration, Instant};

use paw_proto::msg::{Command, MachineState, Status};
use paw_proto::transport::Transport;

use crate::client::Client;
use crate::session::SessionError;

/// What the operator asks for.
#[derive(Debug, Clone, Copy, PartialEq, Eq)]
pub enum Operator {
    /// Feed hold: decelerate along the path and wait.
    Hold,
    /// Continue after a hold or a pause (`M0`).
    Resume,
    /// Stop the job: hold, then drop everything queued; the board stands idle where it stopped.
    Stop,
    /// Feed override, percent (10…200).
    Feed(u8),
    /// Rapid override, percent (1…100; Grbl's 25, 50, 100).
    Rapid(u8),
    /// Emergency stop: pulses stop at once, the queue goes, the board latches in e-stop
    /// until `paw unlock`.
    EStop,
}

impl Operator {
    /// A control line (`hold`, `resume`, `stop`; case and surrounding blanks ignored).
    pub fn parse(line: &str) -> Option<Self> {
        let line = line.trim().to_ascii_lowercase();
        match line.as_str() {
            "hold" | "!" => Some(Self::Hold),
            "resume" | "~" => Some(Self::Resume),
            "stop" => Some(Self::Stop),
            "estop" => Some(Self::EStop),
            _ => {
                if let Some(rest) = line.strip_prefix("rapid ") {
                    let pct: u8 = rest.trim().parse().ok()?;
                    return (1..=100).contains(&pct).then_some(Self::Rapid(pct));
                }
                let pct: u8 = line.strip_prefix("feed ")?.trim().parse().ok()?;
                (10..=200).contains(&pct).then_some(Self::Feed(pct))
            }
        }
    }
}

/// Where operator actions come from.
pub trait Controls {
    /// The next action, if one is waiting.
    fn poll(&self) -> Option<Operator>;

    /// Whether a `resume` can still come from here (a terminal's keys, lines still to read):
    /// a hold or an `M0` with none ends the job instead of waiting for ever.
    fn can_resume(&self) -> bool {
        false
    }
}

/// A stop flag (Ctrl-C's handler sets it): `Stop` once it is set.
impl Controls for AtomicBool {
    fn poll(&self) -> Option<Operator> {
        self.load(Ordering::Relaxed).then_some(Operator::Stop)
    }
}

/// Ctrl-C's flag and, when standard input is not a terminal, its lines.
pub struct OperatorInput {
    stop: std::sync::Arc<AtomicBool>,
    lines: Option<Mutex<Receiver<Operator>>>,
    /// Set once the lines' source has ended (nothing more will come from it).
    ended: std::sync::Arc<AtomicBool>,
}

impl OperatorInput {
    /// Controls from `stop` only.
    pub fn new(stop: std::sync::Arc<AtomicBool>) -> Self {
        Self {
            stop,
            lines: None,
            ended: std::sync::Arc::new(AtomicBool::new(true)),
        }
    }

    /// Controls from `stop` and from whatever sends on `rx` (the terminal's keys).
    pub fn from_channel(stop: std::sync::Arc<AtomicBool>, rx: Receiver<Operator>) -> Self {
        Self {
            stop,
            lines: Some(Mutex::new(rx)),
            ended: std::sync::Arc::new(AtomicBool::new(false)),
        }
    }

    /// Controls from `stop` and from the lines of `input`, read in a thread (unknown lines are
    /// reported on stderr and ignored).
    pub fn with_lines(
        stop: std::sync::Arc<AtomicBool>,
        input: impl BufRead + Send + 'static,
    ) -> Self {
        let (tx, rx) = channel();
        let ended = std::sync::Arc::new(AtomicBool::new(false));
        let end = ended.clone();
        std::thread::spawn(move || {
            for line in input.lines() {
                let Ok(line) = line else { break };
                if line.trim().is_empty() {
                    continue;
                }
                match Operator::parse(&line) {
                    Some(op) => {
                        if tx.send(op).is_err() {
                            break;
                        }
                    }
                    None => eprintln!(
                        "paw: `{}` is not a control (hold, resume, stop, estop, feed N, rapid N)",
                        line.trim()
                    ),
                }
            }
            end.store(true, Ordering::Relaxed);
        });
        Self {
            stop,
            lines: Some(Mutex::new(rx)),
            ended,
        }
    }
}

impl Controls for OperatorInput {
    fn poll(&self) -> Option<Operator> {
        if self.stop.load(Ordering::Relaxed) {
            return Some(Operator::Stop);
        }
        let rx = self.lines.as_ref()?.lock().ok()?;
        rx.try_recv().ok()
    }

    /// False once the lines' source has ended: what it sent before is already waiting, so a
    /// caller that reads this first and then polls sees every last line.
    fn can_resume(&self) -> bool {
        !self.ended.load(Ordering::Relaxed)
    }
}

/// How an operator action that was handled ended.
#[derive(Debug, Clone, Copy, PartialEq, Eq)]
pub enum Handled {
    /// Nothing asked, or a hold that was resumed: carry on.
    Continue,
    /// Stopped: the board stands idle with nothing queued (or in e-stop).
    Stopped(Status),
}

/// How long one exchange with a board that answers may take before the wait calls it silent.
const EXCHANGE: Duration = crate::watch::SILENCE;

/// Acts on what the operator asked for, if anything: a hold waits (the link kept alive) until
/// resume or stop; a stop aborts the job and waits until the board stands.
pub fn handle<T: Transport>(
    client: &mut Client<T>,
    controls: &dyn Controls,
    first: Option<Operator>,
) -> Result<Handled, SessionError> {
    let mut next = first.or_else(|| controls.poll());
    loop {
        match next {
            None | Some(Operator::Resume) => return Ok(Handled::Continue),
            Some(Operator::Feed(percent)) => {
                client.send(Command::FeedOverride { percent }, EXCHANGE)?;
                eprintln!("paw: feed override {percent} %");
                next = controls.poll();
            }
            Some(Operator::Rapid(percent)) => {
                client.send(Command::RapidOverride { percent }, EXCHANGE)?;
                eprintln!("paw: rapid override {percent} %");
                next = controls.poll();
            }
            Some(Operator::Stop) => return abort(client, controls).map(Handled::Stopped),
            Some(Operator::EStop) => return estop(client).map(Handled::Stopped),
            Some(Operator::Hold) => {
                client.send(Command::FeedHold, EXCHANGE)?;
                eprintln!("paw: feed hold — `resume` to continue, `stop` to end the job");
                next = wait_for_operator(client, controls)?;
                if next == Some(Operator::Resume) {
                    client.send(Command::Resume, EXCHANGE)?;
                }
            }
        }
    }
}

/// Emergency stop: sent at once (ahead of anything queued); the board's status after it.
fn estop<T: Transport>(client: &mut Client<T>) -> Result<Status, SessionError> {
    client.send(Command::EmergencyStop, EXCHANGE)?;
    Ok(client.status(EXCHANGE)?)
}

/// Waits for resume or stop, pumping the link (a further hold is ignored). When no resume
/// can come any more (standard input ended), the job stops: `Some(Stop)`.
pub fn wait_for_operator<T: Transport>(
    client: &mut Client<T>,
    controls: &dyn Controls,
) -> Result<Option<Operator>, SessionError> {
    let mut last = Instant::now();
    loop {
        // Read before polling: once the source has ended, all it sent is already waiting.
        let ended = !controls.can_resume();
        match controls.poll() {
            Some(op @ (Operator::Resume | Operator::Stop | Operator::EStop)) => {
                return Ok(Some(op))
            }
            Some(Operator::Feed(percent)) => {
                client.send(Command::FeedOverride { percent }, EXCHANGE)?;
            }
            Some(Operator::Rapid(percent)) => {
                client.send(Command::RapidOverride { percent }, EXCHANGE)?;
            }
            Some(Operator::Hold) => {}
            None if ended => {
                eprintln!(
                    "paw: held with no way to resume (standard input ended, no terminal): stopping the job"
                );
                return Ok(Some(Operator::Stop));
            }
            None => {}
        }
        client.pump().map_err(SessionError::Io)?;
        if last.elapsed() > Duration::from_millis(500) {
            // Keep the session alive, notice a board that went away — and one resumed or
            // e-stopped by its own buttons.
            let s = client
                .status(EXCHANGE)
                .map_err(|e| e.waiting_for("the operator to resume"))?;
            match s.state {
                MachineState::Hold | MachineState::Holding => {}
                MachineState::EStop | MachineState::Alarm => return Ok(Some(Operator::EStop)),
                _ => {
                    eprintln!("paw: the board resumed (its cycle-start button)");
                    return Ok(Some(Operator::Resume));
                }
            }
            last = Instant::now();
        }
        std::thread::sleep(Duration::from_millis(5));
    }
}

/// Stops the job: `Abort` (a feed hold, then everything queued dropped at standstill), and
/// waits until the board stands idle; its status then. An e-stop asked meanwhile (Esc twice)
/// goes out at once.
pub fn abort<T: Transport>(
    client: &mut Client<T>,
    controls: &dyn Controls,
) -> Result<Status, SessionError> {
    client.send(Command::Abort, EXCHANGE)?;
    loop {
        if controls.poll() == Some(Operator::EStop) {
            return estop(client);
        }
        let waiting = "the board to stop";
        let s = client
            .status(EXCHANGE)
            .map_err(|e| e.waiting_for(waiting))?;
        if s.state != MachineState::Running && !s.state.is_hold() && s.queue_depth == 0 {
            return Ok(s);
        }
        client.alive(waiting)?;
        std::thread::sleep(Duration::from_millis(2));
    }
}

/// Sends the queued command `cmd` once the board has room for it, acting on the operator
/// while it waits (every couple of milliseconds, whatever the queue holds): `Ok(Ok(index))`
/// once sent, `Ok(Err(status))` when the operator stopped the job meanwhile.
pub fn send_queued<T: Transport>(
    client: &mut Client<T>,
    controls: &dyn Controls,
    cmd: Command,
) -> Result<Result<u32, Status>, SessionError> {
    let slots = cmd.queue_slots();
    while !client.can_send_now(slots) {
        if let Handled::Stopped(s) = handle(client, controls, None)? {
            return Ok(Err(s));
        }
        client.ask_for_room()?;
        client.alive("queue room on the board")?;
        if !client.pump().map_err(SessionError::Io)? {
            client
                .wait(Duration::from_micros(500))
                .map_err(SessionError::Io)?;
        }
    }
    Ok(Ok(client.send(cmd, EXCHANGE)?))
}

/// Waits until the board is idle with every command answered, polling every `every` (and
/// calling `tick` each time, for progress), and acts on the operator meanwhile: `Ok(status)`
/// once idle, `Err(status)` when the operator stopped the job (the board then stands idle with
/// nothing queued). It waits as long as the board answers and moves ([`Client::alive`]).
pub fn wait_idle<T: Transport>(
    client: &mut Client<T>,
    controls: &dyn Controls,
    every: Duration,
    tick: &mut dyn FnMut(&Client<T>),
) -> Result<Result<Status, Status>, SessionError> {
    loop {
        tick(client);
        if let Handled::Stopped(s) = handle(client, controls, None)? {
            return Ok(Err(s));
        }
        let waiting = "the board to finish its moves";
        let s = client
            .status(EXCHANGE)
            .map_err(|e| e.waiting_for(waiting))?;
        if client.settled(&s) {
            return Ok(Ok(s));
        }
        client.alive(waiting)?;
        // Short sleeps: the operator is heard within a few milliseconds.
        let end = Instant::now() + every;
        while Instant::now() < end {
            if let Handled::Stopped(s) = handle(client, controls, None)? {
                return Ok(Err(s));
            }
            std::thread::sleep(Duration::from_millis(2).min(every));
        }
    }
}
