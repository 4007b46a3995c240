//! Streaming a job to a board, and the embedded default: the simulated board served in this
//! process behind a real pseudo-terminal when no port is named.

use std::sync::atomic::{AtomicBool, Ordering};
use std::sync::Arc;
use std::thread;
use std::time::Duration;

use std::collections::{BTreeMap, VecDeque};

use paw_device::{Device, DeviceConfig};
use paw_gcode::{Job, Step};
use paw_hal::{Driver, AXES};
use paw_proto::msg::{Command, ErrorCode, MachineState, Status};
use paw_proto::transport::{memory_pair, Transport};
use paw_sim::{Paced, SimBoard};

use crate::client::{Client, ClientError};
use crate::operator::{self, Controls, Handled};
use crate::pack::Packer;
use crate::serial::SerialTransport;
use crate::steps::StepSource;
use paw_proto::msg::BATCH;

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
    /// The board refused a command (or would: `paw check`); the job stopped there.
    #[error("line {line}: the board refuses this command ({code:?}): nothing after it was run")]
    Refused {
        /// The G-code line (0: the machine configuration sent first).
        line: usize,
        /// What the board answered.
        code: ErrorCode,
    },
    /// A hard limit tripped: the board stopped and stands in alarm.
    #[error("line {line}: the board stopped at a hard limit ({switches}): it is in alarm and refuses motion until the alarm is cleared")]
    Alarm {
        /// The line that was executing.
        line: usize,
        /// The switches that tripped, by name (`limit_x`, …).
        switches: String,
    },
    /// A homing cycle failed.
    #[error("line {line}: homing {axis} failed: {}; the board stands in alarm until `paw unlock`", homing_why(*.outcome))]
    Homing {
        /// The G-code line.
        line: usize,
        /// The axis.
        axis: &'static str,
        /// What the board reported.
        outcome: paw_proto::msg::HomeOutcome,
    },
    /// A G38.2/G38.4 probing move ended without contact.
    #[error("line {line}: the probe did not change before the end of the move (G38.2/G38.4 need a contact): the job stopped here")]
    NoContact {
        /// The G-code line.
        line: usize,
    },
    /// The board finished a cycle without reporting its result.
    #[error("line {line}: the board did not report the cycle's result")]
    CycleLost {
        /// The G-code line.
        line: usize,
    },
    /// The board runs or holds a job of another sender's: nothing was planned from it.
    #[error("the board is {} a job from another sender ({queued} commands queued, at X{:.3} Y{:.3} Z{:.3} E{:.3}): nothing is planned from a moving position", busy_word(*.state), at[0], at[1], at[2], at[3])]
    Busy {
        /// Running or Hold.
        state: MachineState,
        /// Commands waiting in its queue.
        queued: u16,
        /// Where it was, mm.
        at: [f64; 4],
    },
    /// The operator stopped the wait before the job began.
    #[error("stopped by the operator before the job began")]
    Stopped,
    /// The program could not go on (a line read as the job ran was bad): what came before it
    /// ran, nothing after.
    #[error("{0}")]
    Program(#[source] ReplanError),
    /// Re-planning the program after a probe failed.
    #[error("re-planning after the probe: {0}")]
    Replan(#[source] ReplanError),
}

fn busy_word(state: MachineState) -> &'static str {
    if state.is_hold() {
        "holding"
    } else {
        "running"
    }
}

fn homing_why(o: paw_proto::msg::HomeOutcome) -> &'static str {
    match o {
        paw_proto::msg::HomeOutcome::NotFound => {
            "the switch did not close within the search distance (1.5 × travel; on the slow approach, 2 × pull_off): check the switch, its wiring and `endstop`"
        }
        paw_proto::msg::HomeOutcome::Stuck => {
            "the switch stayed closed after the pull-off (pressed and will not release): check the switch, or raise `pull_off`"
        }
        paw_proto::msg::HomeOutcome::Homed => "homed",
    }
}

/// Plans the program again after its first probes ran: given where the machine stood after
/// each (machine mm, in order), the job from the start, continuing from the last of them.
pub type Replan<'a> = &'a dyn Fn(&[[f64; 4]]) -> Result<Job, ReplanError>;

/// Why a re-plan failed: the caller's own error (reading the file again, the interpreter, the
/// board's rules), kept as it is.
pub type ReplanError = Box<dyn std::error::Error + Send + Sync>;

/// Runs every command of `job` through the board's own validation and planning (paw-device on
/// a board of `tick_hz` with `drivers`, moving nothing), in order: the first command the board
/// would refuse, with its line. `paw check` runs this, and `paw send` before it sends anything.
pub fn validate(job: &Job, tick_hz: u32, drivers: [Driver; AXES]) -> Result<(), SessionError> {
    let mut dev = checker(tick_hz, drivers);
    for (step, &line) in job.steps.iter().zip(&job.lines) {
        if let Step::Send(cmd, _) = step {
            dev.check(cmd.clone())
                .map_err(|code| SessionError::Refused { line, code })?;
        }
    }
    Ok(())
}

/// The board's own rules (paw-device on a board of `tick_hz` with `drivers`, moving nothing).
pub(crate) fn checker(
    tick_hz: u32,
    drivers: [Driver; AXES],
) -> Device<paw_motion::port::DiscardMotion> {
    Device::checker(DeviceConfig {
        tick_hz,
        firmware: (0, 0, 0),
        drivers,
    })
}

/// How far the board has got: what it has reported finished.
#[derive(Debug, Clone, Copy, Default, PartialEq)]
pub struct Done {
    /// Moves finished.
    pub moves: usize,
    /// Planned time of the motion and dwells finished, s.
    pub planned_s: f64,
    /// The G-code line the board is executing (the one after the last finished).
    pub line: usize,
    /// The feed and rapid overrides in force, percent.
    pub overrides: (u8, u8),
}

/// What a stream tells the person watching it (a progress bar on a terminal, nothing in tests).
pub trait Progress {
    /// A move was sent: `done` of `total` planned seconds sent so far.
    fn moved(&self, done: f64, total: f64);
    /// The board reported more finished (moves, planned time, the line it is on).
    fn progressed(&self, done: &Done) {
        let _ = done;
    }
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

/// Streams a job over a connected client, acting on the operator's `controls` (hold, resume,
/// stop; a bare `&AtomicBool` is a stop flag) at any moment of it — between commands, in `M400`
/// and cycle waits, and while the last moves run. A stop leaves the board idle at its exact
/// position with nothing queued. Returns the final status (at standstill) and whether the
/// stream was stopped early.
pub fn stream<T: Transport>(
    client: &mut Client<T>,
    job: &Job,
    progress: &dyn Progress,
    controls: &dyn Controls,
) -> Result<(Status, bool), SessionError> {
    stream_replanned(client, job, progress, controls, None)
}

/// [`stream`], re-planning the rest of the job with `replan` after each probing move (where
/// the machine stopped is known only then). Without it the job continues as planned, from the
/// probe's target. A board that stops answering or stands still on a move ends the stream
/// with that error, after a hold and an abort sent in case it still hears.
pub fn stream_replanned<T: Transport>(
    client: &mut Client<T>,
    job: &Job,
    progress: &dyn Progress,
    controls: &dyn Controls,
    replan: Option<Replan<'_>>,
) -> Result<(Status, bool), SessionError> {
    stream_steps(
        client,
        &mut crate::steps::JobSteps::new(job, replan),
        progress,
        controls,
    )
}

/// [`stream`] from any [`StepSource`]: a program planned as it is read holds a window of it,
/// never the whole. An error of the source ends the stream once the board has finished what
/// it was sent (a stop on the operator's word still acts at once).
pub fn stream_steps<T: Transport>(
    client: &mut Client<T>,
    source: &mut dyn StepSource,
    progress: &dyn Progress,
    controls: &dyn Controls,
) -> Result<(Status, bool), SessionError> {
    let r = stream_job(client, source, progress, controls);
    if let Err(SessionError::Client(ClientError::Silent { .. } | ClientError::StandsStill { .. })) =
        &r
    {
        for c in [Command::FeedHold, Command::Abort] {
            let _ = client.send(c, Duration::from_millis(200));
        }
        progress.abandoned("the board stopped answering or moving: hold and abort sent");
    }
    r
}

/// What a stream keeps of the commands sent: for each, the moves and planned time done once it
/// has finished and its G-code line — only from the last one the board reported finished on,
/// so it stays small however long the job.
#[derive(Default)]
struct Sent {
    done_at: DoneAt,
    lines: Lines,
}

impl Sent {
    fn insert(&mut self, index: u32, line: usize, done: (usize, f64)) {
        self.lines.insert(index, line);
        self.done_at.insert(index, done);
    }

    /// Forgets what was sent before the board's last finished command.
    fn prune(&mut self, last_finished: Option<u32>) {
        let Some(last) = last_finished else { return };
        if self.lines.len() < 4096 {
            return;
        }
        self.lines = self.lines.split_off(&last);
        self.done_at = self.done_at.split_off(&last);
    }
}

fn stream_job<T: Transport>(
    client: &mut Client<T>,
    source: &mut dyn StepSource,
    progress: &dyn Progress,
    controls: &dyn Controls,
) -> Result<(Status, bool), SessionError> {
    let t = Duration::from_secs(30);
    let mut probes: Vec<[f64; 4]> = Vec::new();
    let total = source.planned_s();
    let mut done_time = 0.0;
    let mut sent_moves = 0usize;
    let mut sent = Sent::default();
    let refused_before = client.errors.len();
    let mut packer = Packer::new();
    // The steps read ahead of the one being sent: the moves a batch may take.
    let mut ahead: VecDeque<(Step, usize)> = VecDeque::new();
    let mut failed = None;
    loop {
        if ahead.is_empty() {
            if failed.is_some() {
                break;
            }
            // A program that comes slowly (a stalled pipe) never keeps a stop waiting.
            while !source.ready() {
                let (done_at, lines) = (&sent.done_at, &sent.lines);
                if let Handled::Stopped(s) = operator::handle(client, controls, None)? {
                    return Ok(stopped(client, lines, done_at, progress, s));
                }
                if !client.pump()? {
                    client.wait(Duration::from_millis(1))?;
                }
                tracked(client, done_at, lines, progress);
            }
            match source.next_step() {
                Ok(Some(s)) => ahead.push_back(s),
                Ok(None) => break,
                Err(e) => {
                    failed = Some(e);
                    break;
                }
            }
        }
        let Some((step, line)) = ahead.pop_front() else {
            break;
        };
        let (done_at, lines) = (&sent.done_at, &sent.lines);
        if let Some(&(index, code)) = client.errors.get(refused_before) {
            if code == ErrorCode::Alarm {
                return Err(alarm(client, lines, t)?);
            }
            // Never run past a refused command (the board refuses everything after it, too):
            // stop the motion, drop the queue, say where.
            halt(client, t)?;
            progress.abandoned("the board refused a command: stopped");
            return Err(SessionError::Refused {
                line: lines.get(&index).copied().unwrap_or(line),
                code,
            });
        }
        if let Handled::Stopped(s) = operator::handle(client, controls, None)? {
            return Ok(stopped(client, lines, done_at, progress, s));
        }
        match step {
            Step::Send(Command::Move(_), _) => {
                ahead.push_front((step, line));
                // Only up to the next step that is not a move (a probe's successor is not
                // planned until the probe has run).
                let moving = |a: &VecDeque<(Step, usize)>| {
                    a.back()
                        .is_some_and(|s| matches!(s.0, Step::Send(Command::Move(_), _)))
                };
                while ahead.len() < BATCH && failed.is_none() && moving(&ahead) && source.ready() {
                    match source.next_step() {
                        Ok(Some(s)) => {
                            let more = matches!(s.0, Step::Send(Command::Move(_), _));
                            ahead.push_back(s);
                            if !more {
                                break;
                            }
                        }
                        Ok(None) => break,
                        Err(e) => failed = Some(e),
                    }
                }
                let Some((cmd, n)) = packer.pack(ahead.iter().map(|s| &s.0)) else {
                    ahead.pop_front();
                    continue;
                };
                let index = match operator::send_queued(client, controls, cmd)? {
                    Ok(index) => index,
                    Err(s) => return Ok(stopped(client, lines, done_at, progress, s)),
                };
                for (k, (s, l)) in ahead.drain(..n).enumerate() {
                    if let Step::Send(_, Some(p)) = s {
                        done_time += p.duration();
                        sent_moves += 1;
                        progress.moved(done_time, total);
                    }
                    sent.insert(index + k as u32, l, (sent_moves, done_time));
                }
                tracked(client, &sent.done_at, &sent.lines, progress);
                sent.prune(client.last_finished);
            }
            Step::Send(cmd, planned) => {
                packer.sent(&cmd);
                let index = match operator::send_queued(client, controls, cmd.clone())? {
                    Ok(index) => index,
                    Err(s) => return Ok(stopped(client, lines, done_at, progress, s)),
                };
                if let Some(p) = planned {
                    done_time += p.duration();
                    sent_moves += 1;
                    progress.moved(done_time, total);
                }
                if let Command::Dwell { ms } = cmd {
                    done_time += paw_proto::units::Milli(ms).to_f64();
                }
                sent.insert(index, line, (sent_moves, done_time));
                tracked(client, &sent.done_at, &sent.lines, progress);
            }
            Step::Wait => {
                let waited = settle(client, controls, (done_at, lines), progress)?;
                if let Err(s) = waited {
                    return Ok(stopped(client, lines, done_at, progress, s));
                }
            }
            Step::Report(p) => progress.note(&m114(client, p)),
            Step::Pause { .. } => {
                let waited = settle(client, controls, (done_at, lines), progress)?;
                if let Err(s) = waited {
                    return Ok(stopped(client, lines, done_at, progress, s));
                }
                progress.note(&format!(
                    "M0 at line {line}: paused — type `resume` to continue, `stop` to end the job"
                ));
                if let Handled::Stopped(s) =
                    operator::handle(client, controls, Some(operator::Operator::Hold))?
                {
                    return Ok(stopped(client, lines, done_at, progress, s));
                }
            }
            Step::EmergencyStop => {
                client.send(Command::EmergencyStop, t)?;
                progress.abandoned("M112: emergency stop");
                return Ok((client.status(t)?, true));
            }
            Step::Cycle { command, require } => {
                packer.sent(&command);
                let done =
                    match crate::cycles::run_cycle(client, controls, &command, require, line)? {
                        Ok(Some(done)) => done,
                        Ok(None) => continue, // refused: the top of the loop reports it
                        Err(s) => return Ok(stopped(client, lines, done_at, progress, s)),
                    };
                sent.lines.insert(done.index, line);
                let Some(result) = done.probe else { continue };
                progress.note(&crate::cycles::probe_line(&result));
                probes.push(crate::to_mm(done.status.position));
                source.probed(&probes)?;
            }
        }
    }
    let (done_at, lines) = (&sent.done_at, &sent.lines);
    // However long the rest takes: the wait ends when the board is done, stops answering or
    // stands still on a move (`crate::watch`).
    let s = match settle(client, controls, (done_at, lines), progress)? {
        Ok(s) => s,
        Err(s) => return Ok(stopped(client, lines, done_at, progress, s)),
    };
    if s.state == MachineState::Alarm {
        return Err(alarm(client, lines, t)?);
    }
    if let Some(&(index, code)) = client.errors.get(refused_before) {
        return Err(SessionError::Refused {
            line: lines.get(&index).copied().unwrap_or(0),
            code,
        });
    }
    if let Some(e) = failed {
        progress.abandoned("the program stopped: the board finished what it had been sent");
        return Err(e);
    }
    progress.finished(total);
    Ok((s, false))
}

/// The M114 line: the planned position, and the last probe's result when there was one.
fn m114<T: Transport>(client: &Client<T>, p: [f64; 4]) -> String {
    let probe = client.probed.map(|(_, r)| {
        let mm = crate::to_mm(r.position);
        format!(
            " PRB X{:.3} Y{:.3} Z{:.3}:{}",
            mm[0],
            mm[1],
            mm[2],
            u8::from(r.contact)
        )
    });
    format!(
        "M114: X{:.3} Y{:.3} Z{:.3} E{:.3}{}",
        p[0],
        p[1],
        p[2],
        p[3],
        probe.unwrap_or_default()
    )
}

/// The alarm a board stands in, with the line it was executing and the switches' names.
fn alarm<T: Transport>(
    client: &mut Client<T>,
    lines: &Lines,
    t: Duration,
) -> Result<SessionError, SessionError> {
    // The board sends its alarm event ahead of any later status reply.
    client.status(t)?;
    let (mask, command) = client.alarm.unwrap_or((0, u32::MAX));
    let switches: Vec<&str> = paw_hal::switch::names(mask).collect();
    Ok(SessionError::Alarm {
        line: lines.get(&command).copied().unwrap_or(0),
        switches: if switches.is_empty() {
            "a switch of another session".into()
        } else {
            switches.join(", ")
        },
    })
}

/// Stops a board that refused a command: an abort (a feed hold — decelerating, never a dead
/// stop — then everything still queued dropped once it stands).
fn halt<T: Transport>(client: &mut Client<T>, _t: Duration) -> Result<(), SessionError> {
    operator::abort(client, &AtomicBool::new(false)).map(|_| ())
}

/// For each command sent: the moves and planned time done once it has finished.
type DoneAt = BTreeMap<u32, (usize, f64)>;
/// The G-code line of each command sent.
type Lines = BTreeMap<u32, usize>;

/// Waits for the board to settle, acting on the operator and telling `progress` how far the
/// board has got: `Err(status)` when the operator stopped the job.
fn settle<T: Transport>(
    client: &mut Client<T>,
    controls: &dyn Controls,
    (done_at, lines): (&DoneAt, &Lines),
    progress: &dyn Progress,
) -> Result<Result<Status, Status>, SessionError> {
    let every = Duration::from_millis(2);
    operator::wait_idle(client, controls, every, &mut |c| {
        tracked(c, done_at, lines, progress)
    })
}

/// Tells `progress` how far the board has got, from its last finished command.
fn tracked<T: Transport>(
    client: &Client<T>,
    done_at: &DoneAt,
    lines: &Lines,
    progress: &dyn Progress,
) {
    let Some(last) = client.last_finished else {
        return;
    };
    let Some(&(moves, planned_s)) = done_at.get(&last) else {
        return;
    };
    let line = executing(lines, Some(last))
        .or_else(|| lines.get(&last).copied())
        .unwrap_or(0);
    progress.progressed(&Done {
        moves,
        planned_s,
        line,
        overrides: client.overrides,
    });
}

/// The G-code line of the first command sent after `last_finished` (the one the board is
/// executing), leaving out the configuration sent before the program (line 0).
fn executing(lines: &Lines, last_finished: Option<u32>) -> Option<usize> {
    let from = last_finished.map_or(0, |c| c.saturating_add(1));
    lines.range(from..).map(|(_, &l)| l).find(|&l| l > 0)
}

/// The stream's end after the operator stopped it: says which line the board was executing.
fn stopped<T: Transport>(
    client: &Client<T>,
    lines: &Lines,
    done_at: &DoneAt,
    progress: &dyn Progress,
    s: Status,
) -> (Status, bool) {
    tracked(client, done_at, lines, progress);
    let line = executing(lines, client.last_finished);
    let mm = crate::to_mm(s.position);
    let at = line.map_or_else(String::new, |l| format!(" at line {l}"));
    if s.state == paw_proto::msg::MachineState::EStop {
        progress.abandoned(&format!(
            "emergency stop{at}: the board stopped at X{:.3} Y{:.3} Z{:.3} E{:.3} and stays in e-stop until `paw unlock`",
            mm[0], mm[1], mm[2], mm[3]
        ));
        return (s, true);
    }
    progress.abandoned(&format!(
        "stopped{at}: the board stands idle at X{:.3} Y{:.3} Z{:.3} E{:.3}, nothing queued",
        mm[0], mm[1], mm[2], mm[3]
    ));
    (s, true)
}

/// Runs a job on an in-process simulated board through an in-memory link: the host's own
/// simulation, which a board's final position and trace checksum must equal.
pub fn simulate(job: &Job) -> Result<Status, SessionError> {
    let (host, dev) = memory_pair();
    let (stop, handle) = serve_in_thread(dev, SimOptions::default());
    let mut client = Client::new(host);
    client.connect(Duration::from_secs(10))?;
    let (s, _) = stream(&mut client, job, &Silent, &AtomicBool::new(false))?;
    stop.store(true, Ordering::Relaxed);
    handle
        .join()
        .map_err(|_| SessionError::Simulator("its thread panicked".into()))??;
    Ok(s)
}

/// A simulated board serving in a thread: the flag that stops it, and the thread (which
/// ends with the motion it sampled, [`SimOptions::sample_motion`]).
pub type ServedBoard = (
    Arc<AtomicBool>,
    thread::JoinHandle<std::io::Result<Vec<paw_sim::Sample>>>,
);

/// How the in-process simulated board keeps time, and the machine around it.
#[derive(Debug, Clone, Copy, Default, PartialEq)]
pub struct SimOptions {
    /// Tick on the wall clock (idle too) instead of in virtual time.
    pub realtime: bool,
    /// Pace its link like a UART at this baud, 8N1, both ways (implies `realtime`).
    pub baud: Option<u32>,
    /// Where X, Y and Z's switches close, mm from where the board powered on.
    pub endstops_mm: [Option<f64>; 3],
    /// The work surface under the probe, Z mm from where the board powered on.
    pub probe_z_mm: Option<f64>,
    /// When its e-stop, feed-hold and cycle-start buttons are pressed, s of board time.
    pub buttons_s: [Option<f64>; 3],
    /// The rotors on its DC joints' bridges and encoders (at rest at 0°).
    pub motors: [Option<paw_sim::DcMotor>; paw_hal::JOINTS],
    /// X, Y and Z's carriages on springs: natural frequency (Hz) and damping ratio.
    pub resonance: [Option<(f64, f64)>; 3],
    /// E's melt lag, s.
    pub melt_lag_s: Option<f64>,
    /// Sample the carriages and the melt every millisecond they move, for a plot: the
    /// thread hands them back when it ends ([`SimHandle::close`]).
    pub sample_motion: bool,
}

impl SimOptions {
    /// Puts the machine around `board`: its switches, its probe's work surface, its DC joints'
    /// rotors.
    pub fn place(&self, board: &mut SimBoard) {
        board.endstops_mm = self.endstops_mm;
        board.probe_z_mm = self.probe_z_mm;
        for (s, bit) in self.buttons_s.iter().zip(paw_sim::board::BUTTONS) {
            if let Some(s) = s {
                let tick = (s * f64::from(paw_sim::SIM_TICK_HZ)).round() as u64;
                board.pins.press(bit, tick);
            }
        }
        board.pins.motors = self.motors;
        for (k, r) in self.resonance.iter().enumerate() {
            board.pins.carriages[k] = r.map(|(f, z)| {
                paw_sim::Carriage::new(f, z, board.pins.position[k] as f64, paw_sim::SIM_TICK_HZ)
            });
        }
        board.pins.sample_motion = self.sample_motion;
        board.pins.melt = self
            .melt_lag_s
            .map(|s| paw_sim::Melt::new(s, board.pins.position[3] as f64, paw_sim::SIM_TICK_HZ));
    }

    /// The machine around the simulated board as `cfg` describes it (`[sim]`, each
    /// `[joint.N]`'s rotor), in virtual time.
    pub fn machine(cfg: &paw_gcode::MachineConfig) -> Self {
        Self {
            realtime: false,
            baud: None,
            endstops_mm: cfg.sim.endstops.mm(),
            probe_z_mm: cfg.sim.probe_z,
            buttons_s: cfg.sim.buttons.seconds(),
            resonance: cfg
                .sim
                .resonance
                .modes()
                .map(|m| m.map(|m| (m.freq_hz, m.damping))),
            melt_lag_s: cfg.sim.melt_lag_s,
            sample_motion: false,
            motors: cfg.joints.map(|j| {
                j.map(|j| {
                    let mut m = paw_sim::DcMotor::new(
                        j.inertia,
                        j.friction,
                        j.torque,
                        j.counts_per_rev,
                        0.0,
                    );
                    m.invert = j.invert;
                    m
                })
            }),
        }
    }
}

/// Serves a simulated board on `io` in a thread until the flag is set.
pub fn serve_in_thread<T: Transport + Send + 'static>(io: T, pacing: SimOptions) -> ServedBoard {
    let stop = Arc::new(AtomicBool::new(false));
    let flag = stop.clone();
    let handle = thread::spawn(move || {
        let mut board = SimBoard::new();
        board.realtime = pacing.realtime || pacing.baud.is_some();
        pacing.place(&mut board);
        match pacing.baud {
            Some(baud) => board.run(&mut Paced::new(io, baud), &flag)?,
            None => board.run(&mut { io }, &flag)?,
        }
        Ok(std::mem::take(&mut board.pins.samples))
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
    pub fn open(port: Option<&str>, baud: u32, pacing: SimOptions) -> Result<Self, SessionError> {
        let mut sim = None;
        let path = match port {
            Some(p) => p.to_string(),
            None => {
                let (served, slave, name) = simulated_on_pty(pacing)?;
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

    /// Stops the simulated board, if this started one: what it sampled
    /// ([`SimOptions::sample_motion`]).
    pub fn close(self) -> Vec<paw_sim::Sample> {
        SimHandle(self.sim).close()
    }

    /// The client, and what stops the simulated board (if this started one) when done.
    pub fn split(self) -> (Client<SerialTransport>, SimHandle) {
        (self.client, SimHandle(self.sim))
    }
}

/// The simulated board a [`Board`] started (its thread and pseudo-terminal), apart from the
/// client ([`Board::split`]).
pub struct SimHandle(Option<(ServedBoard, Box<dyn std::any::Any>)>);

impl SimHandle {
    /// Stops the simulated board, if there is one: what it sampled
    /// ([`SimOptions::sample_motion`]).
    pub fn close(self) -> Vec<paw_sim::Sample> {
        let Some(((flag, handle), slave)) = self.0 else {
            return Vec::new();
        };
        flag.store(true, Ordering::Relaxed);
        let samples = handle.join().ok().and_then(|r| r.ok()).unwrap_or_default();
        drop(slave);
        samples
    }
}

#[cfg(unix)]
fn simulated_on_pty(
    pacing: SimOptions,
) -> Result<(ServedBoard, Box<dyn std::any::Any>, String), SessionError> {
    let (master, slave, name) = crate::serial::pty_pair()?;
    Ok((serve_in_thread(master, pacing), Box::new(slave), name))
}

#[cfg(not(unix))]
fn simulated_on_pty(
    _pacing: SimOptions,
) -> Result<(ServedBoard, Box<dyn std::any::Any>, String), SessionError> {
    Err(SessionError::Io(std::io::Error::other(
        "the simulated board needs a pseudo-terminal (Unix); name a board's serial port instead",
    )))
}
