//! A program sent as it is read ([`FileSteps`]): each step planned and checked against the
//! board's rules just before it goes. A file was checked whole first ([`crate::pass::check`]);
//! a program read once (standard input, a pipe) is checked [`ONCE_WINDOW`] steps ahead, on a
//! thread of its own, so that a stalled pipe never keeps the stream from the operator's stop.

use std::collections::VecDeque;
use std::sync::mpsc::{self, Receiver, Sender, SyncSender, TryRecvError};

use paw_device::Device;
use paw_gcode::timeline::{Timeline, TimelineBuilder};
use paw_gcode::{Event, Planner, Step};
use paw_motion::port::DiscardMotion;
use paw_proto::msg::Command;

use crate::pass::{check, read_once, Outline, Plan};
use crate::program::{self, ProgramError, Warnings};
use crate::session::{checker, SessionError};
use crate::steps::StepSource;

/// How the job is sent.
#[derive(Debug, Clone, Copy, Default)]
pub struct SendMode {
    /// Bad lines are skipped (they were said when checked).
    pub lenient: bool,
    /// `M1` pauses too.
    pub optional_stop: bool,
}

/// Steps a program read once is checked ahead of what has been sent: a program this short is
/// checked whole before anything moves.
pub const ONCE_WINDOW: usize = 4096;

/// Why a program cannot go on, said as it is (file:line:column: what).
struct Halt(String);

impl Halt {
    /// The stream's error: whether anything of the program had been handed out decides how
    /// it ends.
    fn error(self, handed: bool) -> SessionError {
        let end = if handed {
            "the job stopped before this line"
        } else {
            "nothing sent"
        };
        SessionError::Program(format!("{}: {end}", self.0).into())
    }
}

fn is_probe(s: &Step) -> bool {
    matches!(
        s,
        Step::Cycle {
            command: Command::Probe(_),
            ..
        }
    )
}

/// The program's lines planned and checked, a step at a time.
struct Puller {
    planner: Planner<Box<dyn std::io::BufRead + Send>>,
    dev: Device<DiscardMotion>,
    mode: SendMode,
    name: String,
    /// The program is standard input: a pause could never be resumed.
    stdin: bool,
    /// Said as they come (a program read once): the warnings' first of each kind, the lines
    /// skipped.
    speak: bool,
    warnings: Warnings,
    /// A line that cannot run, said once the steps before it are out.
    deferred: Option<Halt>,
}

impl Puller {
    /// The next step, planned and checked; `say` hears what a program read once reports.
    fn pull(&mut self, say: &mut dyn FnMut(String)) -> Result<Option<(Step, usize)>, Halt> {
        let name = &self.name;
        while let Some(e) = self.planner.next_event() {
            match e {
                Event::Step(Step::Pause { optional: true }, _) if !self.mode.optional_stop => {}
                Event::Step(Step::Pause { .. }, line) if self.stdin => {
                    return Err(Halt(format!(
                        "{name}:{line}: M0 pauses until `resume`, which needs a terminal or control lines on stdin; the program is stdin here"
                    )));
                }
                Event::Step(step, line) => {
                    if let Step::Send(cmd, _) = &step {
                        if let Err(code) = self.dev.check(cmd.clone()) {
                            return Err(Halt(format!(
                                "{name}:{line}: the board would refuse this line ({code:?})"
                            )));
                        }
                    }
                    return Ok(Some((step, line)));
                }
                Event::Error(e) if self.mode.lenient => {
                    if self.speak {
                        say(format!("{e} (line skipped: --lenient)"));
                    }
                }
                // What came before the line still runs: the moves waiting in the lookahead
                // are planned to rest and handed out first.
                Event::Error(e) => {
                    self.planner.end();
                    self.deferred.get_or_insert(Halt(e.to_string()));
                }
                Event::Warning(w) => {
                    self.warnings.add(&w);
                    let kinds = &self.warnings.kinds;
                    let first = kinds.iter().any(|k| k.msg == w.msg && k.count == 1);
                    if self.speak && first {
                        say(format!(
                            "{name}:{}:{}: warning: {} (said once)",
                            w.line, w.col, w.msg
                        ));
                    }
                }
                Event::Stopped(e) => {
                    self.planner.end();
                    self.deferred.get_or_insert(Halt(e.to_string()));
                }
            }
        }
        self.deferred.take().map_or(Ok(None), Err)
    }
}

/// What the reading thread of a program read once hands over.
// Nearly every item is a step: boxing it would add an allocation per move and save nothing.
#[allow(clippy::large_enum_variant)]
enum Item {
    Step(Step, usize),
    Say(String),
    Halt(Halt),
    End,
}

/// A program read once: planned and checked on its own thread, a window ahead.
struct Once {
    rx: Receiver<Item>,
    /// Where the last probe handed out stopped (`None`: at its target), for the thread that
    /// waits for it before it reads on.
    probed: Sender<Option<[f64; 4]>>,
    probe_out: bool,
    ahead: VecDeque<(Step, usize)>,
    halted: Option<Halt>,
    ended: bool,
    handed: bool,
}

impl Once {
    fn start(mut puller: Puller) -> Self {
        let (tx, rx): (SyncSender<Item>, _) = mpsc::sync_channel(ONCE_WINDOW);
        let (probed, probes) = mpsc::channel::<Option<[f64; 4]>>();
        std::thread::spawn(move || loop {
            let say_tx = tx.clone();
            let mut say = |s: String| {
                let _ = say_tx.send(Item::Say(s));
            };
            let item = match puller.pull(&mut say) {
                Ok(Some((step, line))) => {
                    let probe = is_probe(&step);
                    if tx.send(Item::Step(step, line)).is_err() {
                        return;
                    }
                    if probe {
                        // What follows is planned from where it stops.
                        match probes.recv() {
                            Ok(Some(at)) => puller.planner.probed(at),
                            Ok(None) => {}
                            Err(_) => return,
                        }
                    }
                    continue;
                }
                Ok(None) => Item::End,
                Err(h) => Item::Halt(h),
            };
            let _ = tx.send(item);
            return;
        });
        Self {
            rx,
            probed,
            probe_out: false,
            ahead: VecDeque::new(),
            halted: None,
            ended: false,
            handed: false,
        }
    }

    /// Takes one item from the thread (waiting for it when `wait`): false when none came.
    fn take(&mut self, wait: bool, say: &dyn Fn(&str)) -> bool {
        let item = if wait {
            self.rx.recv().map_err(|_| TryRecvError::Disconnected)
        } else {
            self.rx.try_recv()
        };
        match item {
            Ok(Item::Step(s, l)) => self.ahead.push_back((s, l)),
            Ok(Item::Say(s)) => say(&s),
            Ok(Item::Halt(h)) => self.halted = Some(h),
            Ok(Item::End) => self.ended = true,
            Err(TryRecvError::Empty) => return false,
            Err(TryRecvError::Disconnected) => {
                self.halted
                    .get_or_insert(Halt("the program's reader stopped".into()));
            }
        }
        true
    }

    /// Whether the window is full or final: a step may go out (or the error be said).
    fn ready(&mut self, say: &dyn Fn(&str)) -> bool {
        if self.probe_out {
            // The probe handed out has run and no position came: on from its target.
            let _ = self.probed.send(None);
            self.probe_out = false;
        }
        while self.ahead.len() < ONCE_WINDOW
            && self.halted.is_none()
            && !self.ended
            && !self.ahead.back().is_some_and(|s| is_probe(&s.0))
            && self.take(false, say)
        {}
        let last = self.halted.is_some() || self.ended;
        let probe = self.ahead.back().is_some_and(|s| is_probe(&s.0));
        if self.handed {
            !self.ahead.is_empty() || last
        } else {
            last || probe || self.ahead.len() >= ONCE_WINDOW
        }
    }

    fn next(&mut self, say: &dyn Fn(&str)) -> Result<Option<(Step, usize)>, SessionError> {
        while !self.ready(say) {
            self.take(true, say);
        }
        if !self.handed {
            if let Some(h) = self.halted.take() {
                // Found before anything went out: nothing is sent at all.
                self.ahead.clear();
                return Err(h.error(false));
            }
        }
        match self.ahead.pop_front() {
            Some(s) => {
                self.handed = true;
                self.probe_out = is_probe(&s.0);
                Ok(Some(s))
            }
            None => self.halted.take().map_or(Ok(None), |h| Err(h.error(true))),
        }
    }
}

/// Where the steps come from.
enum Source {
    /// A file, checked whole before: read again here.
    File(Box<Puller>),
    /// A program read once.
    Once(Once),
}

/// The program read again as the job runs (see the module's documentation).
pub struct FileSteps<'a> {
    plan: Plan,
    mode: SendMode,
    planned_s: f64,
    source: Source,
    /// What was handed out: moves, planned time.
    seen: Outline,
    /// A program read once is laid out for `--plot` as it goes.
    pic: Option<TimelineBuilder>,
    /// Says what a program read once skips or warns of, as it comes.
    say: &'a dyn Fn(&str),
}

impl<'a> FileSteps<'a> {
    /// Opens `plan`'s file to send it; `planned_s` is its planned time (from the check, or 0
    /// when read once). `say` hears the warnings and skipped lines of a program read once.
    pub fn open(
        plan: &Plan,
        mode: SendMode,
        planned_s: f64,
        say: &'a dyn Fn(&str),
    ) -> Result<Self, ProgramError> {
        let (lines, _) = program::open(&plan.file)?;
        let once = read_once(&plan.file);
        let puller = Puller {
            planner: plan.planner(lines, &[]),
            dev: checker(plan.tick_hz, plan.drivers),
            mode,
            name: program::name(&plan.file),
            stdin: program::is_stdin(&plan.file),
            speak: once,
            warnings: Warnings::default(),
            deferred: None,
        };
        Ok(Self {
            plan: plan.clone(),
            mode,
            planned_s,
            source: match once {
                true => Source::Once(Once::start(puller)),
                false => Source::File(Box::new(puller)),
            },
            seen: Outline::default(),
            pic: once.then(TimelineBuilder::default),
            say,
        })
    }

    /// Moves handed out so far, and their planned time (with the dwells), s.
    pub fn seen(&self) -> (usize, f64) {
        (self.seen.moves, self.seen.planned_s)
    }

    /// What was handed out, laid out over time (a program read once; empty otherwise: the
    /// check lays out a file).
    pub fn timeline(&mut self, stopped_at: Option<f64>) -> Timeline {
        self.pic.take().unwrap_or_default().finish(stopped_at)
    }
}

impl StepSource for FileSteps<'_> {
    fn next_step(&mut self) -> Result<Option<(Step, usize)>, SessionError> {
        let say = self.say;
        let next = match &mut self.source {
            Source::File(p) => p.pull(&mut |s| say(&s)).map_err(|h| h.error(true))?,
            Source::Once(o) => o.next(say)?,
        };
        if let Some((step, line)) = &next {
            self.seen.count(step, *line);
            if let Some(pic) = &mut self.pic {
                pic.push(step);
            }
        }
        Ok(next)
    }

    fn ready(&mut self) -> bool {
        match &mut self.source {
            Source::File(_) => true,
            Source::Once(o) => o.ready(self.say),
        }
    }

    fn probed(&mut self, probes: &[[f64; 4]]) -> Result<(), SessionError> {
        let Some(&at) = probes.last() else {
            return Ok(());
        };
        match &mut self.source {
            Source::File(p) => {
                let o = check(&self.plan, probes, false, &mut |_, _| {})
                    .map_err(|e| SessionError::Replan(e.into()))?;
                if let Some(first) = o.shown_errors.first().filter(|_| !self.mode.lenient) {
                    return Err(SessionError::Replan(first.clone().into()));
                }
                if let Some((line, code)) = o.refused {
                    return Err(SessionError::Replan(
                        format!("line {line}: the board would refuse this line ({code:?})").into(),
                    ));
                }
                p.planner.probed(at);
            }
            Source::Once(o) => {
                if std::mem::take(&mut o.probe_out) {
                    let _ = o.probed.send(Some(at));
                }
            }
        }
        Ok(())
    }

    fn planned_s(&self) -> f64 {
        self.planned_s
    }
}
