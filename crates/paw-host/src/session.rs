//! Streaming a job to a board, and the embedded default: the simulated board served in this
//! process behind a real pseudo-terminal when no port is named.

use std::sync::atomic::{AtomicBool, Ordering};
use std::sync::Arc;
use std::thread;
use std::time::{Duration, Instant};

use paw_gcode::{Job, Step};
use paw_proto::msg::{Command, MachineState, Status};
use paw_proto::transport::{memory_pair, Transport};
use paw_sim::SimBoard;

use crate::client::{Client, ClientError};
use crate::serial::SerialTransport;

/// The step rate of a 40 kHz board with one-tick pulses (the simulated board, the QEMU board).
pub const SIM_MAX_STEP_RATE: f64 = paw_sim::SIM_TICK_HZ as f64 / 2.0;

/// Why a session failed.
#[derive(Debug, thiserror::Error)]
#[non_exhaustive]
pub enum SessionError {
    /// The link to the board failed.
    #[error(transparent)]
    Client(#[from] ClientError),
    /// Opening the port or the pseudo-terminal failed.
    #[error(transparent)]
    Io(#[from] std::io::Error),
    /// The in-process simulated board's thread died.
    #[error("the simulated board stopped: {0}")]
    Simulator(String),
}

/// What a stream tells the person watching it (a progress bar on a terminal, nothing in tests).
pub trait Progress {
    /// A move was sent: `done` of `total` planned seconds.
    fn moved(&self, done: f64, total: f64);
    /// A line to print above the progress (e.g. an M114 report).
    fn note(&self, line: &str);
    /// The stream ended early, for `why`.
    fn abandoned(&self, why: &str);
    /// The stream ended normally.
    fn finished(&self, total: f64);
}

/// Progress that shows nothing.
#[derive(Debug, Default, Clone, Copy)]
pub struct Silent;

impl Progress for Silent {
    fn moved(&self, _: f64, _: f64) {}
    fn note(&self, _: &str) {}
    fn abandoned(&self, _: &str) {}
    fn finished(&self, _: f64) {}
}

/// Streams a job over a connected client. `stop` requests a feed hold and a clean stop.
/// Returns the final status and whether the stream was stopped early.
pub fn stream<T: Transport>(
    client: &mut Client<T>,
    job: &Job,
    progress: &dyn Progress,
    stop: &AtomicBool,
) -> Result<(Status, bool), SessionError> {
    let t = Duration::from_secs(30);
    let total = job.planned_duration();
    let mut done_time = 0.0;
    for step in &job.steps {
        if stop.load(Ordering::Relaxed) {
            client.send(Command::FeedHold, t)?;
            let end = Instant::now() + t;
            while client.status(t)?.state != MachineState::Hold && Instant::now() < end {
                thread::sleep(Duration::from_millis(5));
            }
            progress.abandoned("interrupted: feed hold, stream stopped");
            return Ok((client.status(t)?, true));
        }
        match step {
            Step::Send(cmd, planned) => {
                client.send(*cmd, t)?;
                if let Some(p) = planned {
                    done_time += p.duration();
                    progress.moved(done_time, total);
                }
            }
            Step::Wait => {
                client.wait_idle(Duration::from_secs(3600))?;
            }
            Step::Report(p) => progress.note(&format!(
                "M114: X{:.3} Y{:.3} Z{:.3} E{:.3}",
                p[0], p[1], p[2], p[3]
            )),
            Step::EmergencyStop => {
                client.send(Command::EmergencyStop, t)?;
                progress.abandoned("M112: emergency stop");
                return Ok((client.status(t)?, true));
            }
        }
    }
    let s = client.wait_idle(Duration::from_secs(24 * 3600))?;
    progress.finished(total);
    Ok((s, false))
}

/// Runs a job on an in-process simulated board through an in-memory link: the host's own
/// simulation, which a board's final position and trace checksum must equal.
pub fn simulate(job: &Job) -> Result<Status, SessionError> {
    let (host, dev) = memory_pair();
    let (stop, handle) = serve_in_thread(dev, false);
    let mut client = Client::new(host);
    client.connect(Duration::from_secs(10))?;
    let (s, _) = stream(&mut client, job, &Silent, &AtomicBool::new(false))?;
    stop.store(true, Ordering::Relaxed);
    handle
        .join()
        .map_err(|_| SessionError::Simulator("its thread panicked".into()))??;
    Ok(s)
}

/// A simulated board serving in a thread: the flag that stops it, and the thread.
pub type ServedBoard = (Arc<AtomicBool>, thread::JoinHandle<std::io::Result<()>>);

/// Serves a simulated board on `io` in a thread until the flag is set.
pub fn serve_in_thread<T: Transport + Send + 'static>(mut io: T, realtime: bool) -> ServedBoard {
    let stop = Arc::new(AtomicBool::new(false));
    let flag = stop.clone();
    let handle = thread::spawn(move || {
        let mut board = SimBoard::new();
        board.realtime = realtime;
        board.run(&mut io, &flag)
    });
    (stop, handle)
}

/// A connection to a board: a serial port, or (no port, on Unix) the simulated board served in
/// this process behind a real pseudo-terminal.
pub struct Board {
    /// The host end of the link.
    pub client: Client<SerialTransport>,
    /// Where the board is: the port's path, or the simulated board's pseudo-terminal.
    pub path: String,
    sim: Option<(ServedBoard, Box<dyn std::any::Any>)>,
}

impl std::fmt::Debug for Board {
    fn fmt(&self, f: &mut std::fmt::Formatter<'_>) -> std::fmt::Result {
        f.debug_struct("Board")
            .field("path", &self.path)
            .field("simulated", &self.sim.is_some())
            .finish()
    }
}

impl Board {
    /// Opens `port`, or starts the simulated board when `None`.
    pub fn open(port: Option<&str>, baud: u32, realtime: bool) -> Result<Self, SessionError> {
        let mut sim = None;
        let path = match port {
            Some(p) => p.to_string(),
            None => {
                let (served, slave, name) = simulated_on_pty(realtime)?;
                sim = Some((served, slave));
                name
            }
        };
        Ok(Self {
            client: Client::new(SerialTransport::open(&path, baud)?),
            path,
            sim,
        })
    }

    /// Whether this is the in-process simulated board.
    pub fn is_simulated(&self) -> bool {
        self.sim.is_some()
    }

    /// Stops the simulated board, if this started one.
    pub fn close(self) {
        if let Some(((flag, handle), slave)) = self.sim {
            flag.store(true, Ordering::Relaxed);
            let _ = handle.join();
            drop(slave);
        }
    }
}

#[cfg(unix)]
fn simulated_on_pty(
    realtime: bool,
) -> Result<(ServedBoard, Box<dyn std::any::Any>, String), SessionError> {
    let (master, slave, name) = crate::serial::pty_pair()?;
    Ok((serve_in_thread(master, realtime), Box::new(slave), name))
}

#[cfg(not(unix))]
fn simulated_on_pty(
    _realtime: bool,
) -> Result<(ServedBoard, Box<dyn std::any::Any>, String), SessionError> {
    Err(SessionError::Io(std::io::Error::other(
        "the simulated board needs a pseudo-terminal (Unix); name a board with --port",
    )))
}
