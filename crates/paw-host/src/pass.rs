//! A program checked as it is read, in bounded memory: [`check`] runs the whole file through
//! the interpreter, the lookahead and the board's own rules and keeps only counts (a file with
//! an error sends nothing); [`crate::feed::FileSteps`] reads it again as the job runs.

use std::path::{Path, PathBuf};
use std::time::Instant;

use paw_device::Device;
use paw_gcode::lookahead::StepRateCap;
use paw_gcode::timeline::{Timeline, TimelineBuilder};
use paw_gcode::{Event, MachineConfig, Planner, Step};
use paw_hal::{Driver, AXES};
use paw_motion::port::DiscardMotion;
use paw_proto::msg::{Command, ErrorCode};

use crate::program::{self, Lines, ProgramError, Warnings};
use crate::session::checker;

/// How a program is planned: the file, the machine and the board.
#[derive(Debug, Clone)]
pub struct Plan {
    /// The file (`-`: standard input).
    pub file: PathBuf,
    /// The machine configuration.
    pub cfg: MachineConfig,
    /// The board's tick rate.
    pub tick_hz: u32,
    /// The board's drivers (the board's rules depend on their timing).
    pub drivers: [Driver; AXES],
    /// Where the machine stands, mm.
    pub start: [f64; 4],
    /// `--from-line`.
    pub from_line: Option<usize>,
}

impl Plan {
    pub(crate) fn planner(
        &self,
        lines: Lines,
        probes: &[[f64; 4]],
    ) -> Planner<Box<dyn std::io::BufRead + Send>> {
        let mut p = Planner::new(lines, &self.cfg, self.tick_hz, (self.start, probes));
        p.set_board_drivers(self.drivers);
        match self.from_line {
            Some(n) => p.from_line(n, self.start),
            None => p,
        }
    }
}

/// The errors a check keeps to show; more are counted.
pub const SHOWN_ERRORS: usize = 100;

/// What a check of the whole program found: counts, never the program.
#[derive(Debug, Clone, Default)]
pub struct Outline {
    /// Moves.
    pub moves: usize,
    /// Planned time of the motion and dwells, s.
    pub planned_s: f64,
    /// Lines read, and bytes.
    pub lines: usize,
    /// Bytes read.
    pub bytes: u64,
    /// The last line with an operation.
    pub last_op_line: usize,
    /// Errors (lines that cannot run, and a read that stopped).
    pub errors: usize,
    /// The first [`SHOWN_ERRORS`] errors, as messages.
    pub shown_errors: Vec<String>,
    /// The first command the board would refuse: its line and the code.
    pub refused: Option<(usize, ErrorCode)>,
    /// The warnings, grouped.
    pub warnings: Warnings,
    /// The first move whose feed the board's step rate capped.
    pub step_rate_cap: Option<StepRateCap>,
    /// The first `M0`'s line, and the first `M1`'s.
    pub first_pause: (Option<usize>, Option<usize>),
    /// The job laid out over time, reduced to what a picture shows (when asked for).
    pub timeline: Option<Timeline>,
    /// How long the check took, s.
    pub seconds: f64,
    /// The work offsets in force after the last line (what G10, G28.1, G30.1, G92 … left).
    pub offsets: paw_gcode::wcs::Offsets,
}

impl Outline {
    /// Lines checked per second.
    pub fn lines_per_s(&self) -> f64 {
        self.lines as f64 / self.seconds.max(1e-9)
    }

    /// The first pause that needs the operator (`M1` only with `optional_stop`).
    pub fn first_pause(&self, optional_stop: bool) -> Option<usize> {
        match self.first_pause {
            (a, Some(b)) if optional_stop => Some(a.map_or(b, |a| a.min(b))),
            (a, _) => a,
        }
    }
}

/// Checks the whole of `plan`'s file (after probes that ended at `probes`): every line through
/// the interpreter, the lookahead and the board's rules, in constant memory. `timeline`: lay
/// the job out for a picture too. `progress` hears (bytes, lines) now and then.
pub fn check(
    plan: &Plan,
    probes: &[[f64; 4]],
    timeline: bool,
    progress: &mut dyn FnMut(u64, usize),
) -> Result<Outline, ProgramError> {
    let began = Instant::now();
    let (lines, _) = program::open(&plan.file)?;
    let mut p = plan.planner(lines, probes);
    let mut c = Checker::new(plan.tick_hz, plan.drivers, timeline);
    // Two stages on two threads: reading, the interpreter and the lookahead on one; the
    // board's rules, the counts and the picture on this one. Batches keep the hand-over cheap;
    // the channel's bound keeps memory bounded.
    let (tx, rx) = std::sync::mpsc::sync_channel::<(Vec<Event>, u64, usize)>(4);
    let planned = std::thread::scope(|s| {
        let producer = s.spawn(move || {
            let mut batch = Vec::with_capacity(BATCH_EVENTS);
            while let Some(e) = p.next_event() {
                batch.push(e);
                if batch.len() == BATCH_EVENTS {
                    let full = std::mem::replace(&mut batch, Vec::with_capacity(BATCH_EVENTS));
                    if tx.send((full, p.bytes(), p.lines())).is_err() {
                        break;
                    }
                }
            }
            let _ = tx.send((batch, p.bytes(), p.lines()));
            p
        });
        for (events, bytes, lines) in rx {
            for e in events {
                c.take(e);
            }
            progress(bytes, lines);
        }
        producer.join()
    });
    let p = planned.map_err(|_| ProgramError::Read {
        name: program::name(&plan.file),
        source: std::io::Error::other("the planning thread failed"),
    })?;
    let mut o = c.finish(&p);
    o.seconds = began.elapsed().as_secs_f64();
    Ok(o)
}

/// [`check`] on this thread, of lines from anywhere (what the G-code fuzz target runs): the
/// machine stands at 0.
pub fn check_lines<R: std::io::BufRead>(
    lines: paw_gcode::LineReader<R>,
    cfg: &MachineConfig,
    tick_hz: u32,
    drivers: [Driver; AXES],
) -> Outline {
    let mut p = Planner::new(lines, cfg, tick_hz, ([0.0; 4], &[]));
    p.set_board_drivers(drivers);
    let mut c = Checker::new(tick_hz, drivers, false);
    while let Some(e) = p.next_event() {
        c.take(e);
    }
    c.finish(&p)
}

/// The board's rules and the counts over a program's events, one at a time.
struct Checker {
    dev: Device<DiscardMotion>,
    o: Outline,
    pic: Option<TimelineBuilder>,
}

impl Checker {
    fn new(tick_hz: u32, drivers: [Driver; AXES], timeline: bool) -> Self {
        Self {
            dev: checker(tick_hz, drivers),
            o: Outline::default(),
            pic: timeline.then(TimelineBuilder::default),
        }
    }

    fn take(&mut self, e: Event) {
        let o = &mut self.o;
        let mut error = |msg: String| {
            o.errors += 1;
            if o.shown_errors.len() < SHOWN_ERRORS {
                o.shown_errors.push(msg);
            }
        };
        match e {
            Event::Step(step, line) => {
                if let Some(pic) = &mut self.pic {
                    pic.push(&step);
                }
                self.o.count(&step, line);
                if let (Step::Send(cmd, _), None) = (step, self.o.refused) {
                    if let Err(code) = self.dev.check(cmd) {
                        self.o.refused = Some((line, code));
                    }
                }
            }
            Event::Error(e) => error(e.to_string()),
            Event::Warning(w) => self.o.warnings.add(&w),
            Event::Stopped(e) => error(e.to_string()),
        }
    }

    fn finish<R: std::io::BufRead>(self, p: &Planner<R>) -> Outline {
        Outline {
            lines: p.lines(),
            bytes: p.bytes(),
            last_op_line: p.last_op_line(),
            step_rate_cap: p.step_rate_cap(),
            timeline: self.pic.map(|b| b.finish(None)),
            offsets: p.offsets(),
            ..self.o
        }
    }
}

/// Events handed from the planning thread to the checking one at a time.
const BATCH_EVENTS: usize = 1024;

impl Outline {
    pub(crate) fn count(&mut self, step: &Step, line: usize) {
        match step {
            Step::Send(_, Some(p)) => {
                self.moves += 1;
                self.planned_s += p.duration();
            }
            Step::Send(Command::Dwell { ms }, None) => {
                self.planned_s += paw_proto::units::Milli(*ms).to_f64()
            }
            Step::Pause { optional: false } if self.first_pause.0.is_none() => {
                self.first_pause.0 = Some(line)
            }
            Step::Pause { optional: true } if self.first_pause.1.is_none() => {
                self.first_pause.1 = Some(line)
            }
            _ => {}
        }
    }
}

/// Whether `file` is read once (standard input, a pipe, a FIFO, a device): checked only a
/// window ahead. A file that does not exist is not: opening it for the check says so.
pub fn read_once(file: &Path) -> bool {
    program::is_stdin(file) || std::fs::metadata(file).is_ok_and(|m| !m.is_file())
}
