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
}

impl OperatorInput {
    /// Controls from `stop` only.
    pub fn new(stop: std::sync::Arc<AtomicBool>) -> Self {
        Self { stop, lines: None }
    }

    /// Controls from `stop` and from whatever sends on `rx` (the terminal's keys).
    pub fn from_channel(stop: std::sync::Arc<AtomicBool>, rx: Receiver<Operator>) -> Self {
        Self {
            stop,
            lines: Some(Mutex::new(rx)),
        }
    }

    /// Controls from `stop` and from the lines of `input`, read in a thread (unknown lines are
    /// reported on stderr and ignored).
    pub fn with_lines(
        stop: std::sync::Arc<AtomicBool>,
        input: impl BufRead + Send + 'static,
    ) -> Self {
        let (tx, rx) = channel();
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
                        "paw: `{}` is not a control (hold, resume, stop)",
                        line.trim()
                    ),
                }
            }
        });
        Self {
            stop,
            lines: Some(Mutex::new(rx)),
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
}

/// How an operator action that was handled ended.
#[derive(Debug, Clone, Copy, PartialEq, Eq)]
pub enum Handled {
    /// Nothing asked, or a hold that was resumed: carry on.
    Continue,
    /// Stopped: the board stands idle with nothing queued.
    Stopped(Status),
}

/// Acts on what the operator asked for, if anything: a hold waits (the link kept alive) until
/// resume or stop; a stop aborts the job and waits until the board stands.
pub fn handle<T: Transport>(
    client: &mut Client<T>,
    controls: &dyn Controls,
    first: Option<Operator>,
) -> Result<Handled, SessionError> {
    let t = Duration::from_secs(30);
    let mut next = first.or_else(|| controls.poll());
    loop {
        match next {
            None | Some(Operator::Resume) => return Ok(Handled::Continue),
            Some(Operator::Feed(percent)) => {
                client.send(Command::FeedOverride { percent }, t)?;
                eprintln!("paw: feed override {percent} %");
                next = controls.poll();
            }
            Some(Operator::Rapid(percent)) => {
                client.send(Command::RapidOverride { percent }, t)?;
                eprintln!("paw: rapid override {percent} %");
                next = controls.poll();
            }
            Some(Operator::Stop) => return abort(client).map(Handled::Stopped),
            Some(Operator::EStop) => {
                client.send(Command::EmergencyStop, t)?;
                return Ok(Handled::Stopped(client.status(t)?));
            }
            Some(Operator::Hold) => {
                client.send(Command::FeedHold, t)?;
                eprintln!("paw: feed hold — `resume` to continue, `stop` to end the job");
                next = wait_for_operator(client, controls)?;
                if next == Some(Operator::Resume) {
                    client.send(Command::Resume, t)?;
                }
            }
        }
    }
}

/// Waits for resume or stop, pumping the link (a further hold is ignored).
pub fn wait_for_operator<T: Transport>(
    client: &mut Client<T>,
    controls: &dyn Controls,
) -> Result<Option<Operator>, SessionError> {
    let mut last = Instant::now();
    loop {
        match controls.poll() {
            Some(op @ (Operator::Resume | Operator::Stop | Operator::EStop)) => {
                return Ok(Some(op))
            }
            Some(Operator::Feed(percent)) => {
                client.send(Command::FeedOverride { percent }, Duration::from_secs(30))?;
            }
            Some(Operator::Rapid(percent)) => {
                client.send(Command::RapidOverride { percent }, Duration::from_secs(30))?;
            }
            _ => {}
        }
        client.pump().map_err(SessionError::Io)?;
        if last.elapsed() > Duration::from_secs(1) {
            // Keep the session alive: a status now and then.
            client.status(Duration::from_secs(30))?;
            last = Instant::now();
        }
        std::thread::sleep(Duration::from_millis(10));
    }
}

/// Stops the job: `Abort` (a feed hold, then everything queued dropped at standstill), and
/// waits until the board stands idle; its status then.
pub fn abort<T: Transport>(client: &mut Client<T>) -> Result<Status, SessionError> {
    let t = Duration::from_secs(30);
    client.send(Command::Abort, t)?;
    let end = Instant::now() + Duration::from_secs(60);
    loop {
        let s = client.status(t)?;
        if s.state != MachineState::Running && s.state != MachineState::Hold && s.queue_depth == 0 {
            return Ok(s);
        }
        if Instant::now() > end {
            return Err(SessionError::Stalled(Duration::from_secs(60)));
        }
        std::thread::sleep(Duration::from_millis(5));
    }
}

/// Waits until the board is idle with every command answered, polling every `every` (and
/// calling `tick` each time, for progress), and acts on the operator meanwhile: `Ok(status)`
/// once idle, `Err(status)` when the operator stopped the job (the board then stands idle with
/// nothing queued).
pub fn wait_idle<T: Transport>(
    client: &mut Client<T>,
    controls: &dyn Controls,
    timeout: Duration,
    every: Duration,
    tick: &mut dyn FnMut(&Client<T>),
) -> Result<Result<Status, Status>, SessionError> {
    let end = Instant::now() + timeout;
    loop {
        tick(client);
        if let Handled::Stopped(s) = handle(client, controls, None)? {
            return Ok(Err(s));
        }
        let s = client.status(Duration::from_secs(10))?;
        if client.settled(&s) {
            return Ok(Ok(s));
        }
        if Instant::now() > end {
            return Err(SessionError::Stalled(timeout));
        }
        std::thread::sleep(every);
    }
}
