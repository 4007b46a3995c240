//! Operations to the steps a sender runs, as they arrive: runs of moves are planned by the
//! lookahead over a window of moves not yet sent, so a sender that streams lines (the GRBL and
//! Marlin doors) blends moves as `paw send` does with a whole file.

use std::collections::VecDeque;

use paw_proto::msg::{Command, ProbeMove, ToolChange};

use crate::config::MachineConfig;
use crate::job::{configure, home_command, um, wire_move, Step};
use crate::lookahead::{self, Planned, StepRateCap};
use crate::Op;

/// Turns operations into steps. Moves wait in a window of `window` until later moves (or a
/// [`Streamer::flush`]) fix their exit speeds; everything else passes through in order.
pub struct Streamer {
    cfg: MachineConfig,
    tick_hz: u32,
    /// What caps the moves under `cfg` at `tick_hz` ([`lookahead::Caps`]).
    caps: lookahead::Caps,
    window: usize,
    /// The first move whose feed the step rate capped.
    capped: Option<StepRateCap>,
    moves: Vec<Planned>,
    /// Tool changes between the waiting moves: (before move index, command, line).
    tools: Vec<(usize, Command, usize)>,
    /// Whether the board takes moves as rapids now (`Command::MotionMode`).
    rapid: bool,
    /// The exit speed of the last move handed out, mm/s (the next one enters at most at it).
    entry: f64,
    out: VecDeque<(Step, usize)>,
    /// [`Streamer::exact`]: when to look next for moves planned for good.
    exact: Option<usize>,
    /// The lookahead's junction speeds, kept between runs.
    junction: Vec<f64>,
}

/// The most moves [`Streamer::exact`] waits for before it plans a run that is still open (its
/// speeds still depend on moves further on): then the run is planned to rest after the last,
/// and the oldest half handed out. A file's runs settle within a few moves unless thousands of
/// tiny moves at a high feed all lie within one braking distance.
pub const EXACT_WINDOW: usize = 1 << 15;
/// How many moves [`Streamer::exact`] lets come before it looks for settled ones.
const CHECK_EVERY: usize = 64;

impl Streamer {
    /// A streamer for a board ticking at `tick_hz` (each axis' step rate follows from its
    /// driver's timing), holding back `window` moves for the lookahead (`usize::MAX`: until
    /// [`Streamer::flush`]).
    pub fn new(cfg: &MachineConfig, tick_hz: u32, window: usize) -> Self {
        Self {
            cfg: cfg.clone(),
            tick_hz,
            caps: lookahead::Caps::of(cfg, tick_hz),
            window: window.max(1),
            capped: None,
            moves: Vec::new(),
            tools: Vec::new(),
            rapid: false,
            entry: 0.0,
            out: VecDeque::new(),
            exact: None,
            junction: Vec::new(),
        }
    }

    /// A streamer that hands out moves exactly as planning each run whole would (what
    /// `paw send` and `paw check` plan a file with), holding only the moves whose plan later
    /// moves can still change (see [`lookahead::settled`]), at most [`EXACT_WINDOW`].
    pub fn exact(cfg: &MachineConfig, tick_hz: u32) -> Self {
        Self {
            exact: Some(CHECK_EVERY),
            ..Self::new(cfg, tick_hz, usize::MAX)
        }
    }

    /// Takes one operation from G-code line `line`.
    pub fn push(&mut self, op: &Op, line: usize) {
        match op {
            Op::Move(m) => {
                let p = lookahead::limits_at(m, &self.cfg, &self.caps);
                if self.capped.is_none() {
                    self.capped = p.step_rate_cap(&self.cfg, self.tick_hz);
                }
                self.moves.push(p);
                if self.moves.len() > self.window {
                    self.emit(self.moves.len() - self.window);
                }
                self.settle();
            }
            // A tool change rides between the moves of a run: it does not stop them.
            Op::Tool { tool, value, laser } => {
                let cmd = Command::Tool(ToolChange {
                    tool: crate::wire::tool(*tool),
                    value: *value,
                    laser: *laser,
                });
                self.tools.push((self.moves.len(), cmd, line));
            }
            other => {
                self.flush();
                self.other(other, line);
            }
        }
    }

    /// The first move whose feed the board's step rate capped, if one was (a sender says it
    /// once).
    pub fn step_rate_cap(&self) -> Option<StepRateCap> {
        self.capped
    }

    /// Plans and hands out every waiting move (the run ends at rest).
    pub fn flush(&mut self) {
        self.emit(self.moves.len());
        if self.exact.is_some() {
            self.exact = Some(CHECK_EVERY);
        }
        for (_, cmd, line) in std::mem::take(&mut self.tools) {
            self.out.push_back((Step::Send(cmd, None), line));
        }
        self.entry = 0.0;
    }

    /// Plans the waiting moves (ending at rest after the last) and hands out the first `n` of
    /// them: a board about to run dry gets its next move without a stop being planned.
    pub fn release(&mut self, n: usize) {
        self.emit(n.min(self.moves.len()));
    }

    /// The next step ready to run.
    pub fn pop(&mut self) -> Option<(Step, usize)> {
        self.out.pop_front()
    }

    /// The next step ready to run, left in place.
    pub fn peek(&self) -> Option<&(Step, usize)> {
        self.out.front()
    }

    /// The moves at the front of the ready steps (at most `n`), for packing into a batch.
    pub fn leading_moves(&self, n: usize) -> Vec<Step> {
        self.out
            .iter()
            .take(n)
            .take_while(|(s, _)| matches!(s, Step::Send(Command::Move(_), _)))
            .map(|(s, _)| s.clone())
            .collect()
    }

    /// Steps ready to run.
    pub fn ready(&self) -> usize {
        self.out.len()
    }

    /// Moves waiting for the lookahead.
    pub fn waiting(&self) -> usize {
        self.moves.len()
    }

    /// The configuration moves are planned with (M92, M203 … change it).
    pub fn config(&self) -> &MachineConfig {
        &self.cfg
    }

    /// Drops everything not yet handed out (after a stop): the next move starts at rest.
    pub fn clear(&mut self) {
        if self.exact.is_some() {
            self.exact = Some(CHECK_EVERY);
        }
        self.moves.clear();
        self.tools.clear();
        self.out.clear();
        self.entry = 0.0;
    }

    /// In [`Streamer::exact`]: hands out the moves planned for good, now and then.
    fn settle(&mut self) {
        let Some(next) = self.exact else { return };
        let n = self.moves.len();
        if n < next {
            return;
        }
        let settled = lookahead::settled(&self.moves, self.cfg.junction_deviation);
        if settled > 0 {
            self.emit(settled);
        } else if n >= EXACT_WINDOW {
            self.emit(n / 2);
        }
        // Look again once as many moves again have come (at least CHECK_EVERY): linear work.
        self.exact = Some(self.moves.len() + CHECK_EVERY.max(self.moves.len()));
    }

    /// Plans the waiting moves (entered at the last exit, at rest after the last) and hands out
    /// the first `n` with the tool changes before them.
    fn emit(&mut self, n: usize) {
        if n == 0 {
            return;
        }
        let delta = self.cfg.junction_deviation;
        lookahead::plan_with(&mut self.moves, delta, self.entry, &mut self.junction);
        self.entry = self.moves[n - 1].exit;
        // Nearly always none: not even looked at then (a peek copies the command).
        let any_tools = !self.tools.is_empty();
        let mut tools = std::mem::take(&mut self.tools).into_iter().peekable();
        for (i, p) in self.moves.drain(..n).enumerate() {
            if any_tools {
                while let Some((_, cmd, line)) = tools.next_if(|t| t.0 == i) {
                    self.out.push_back((Step::Send(cmd, None), line));
                }
            }
            let line = p.mv.line;
            if p.mv.rapid != self.rapid {
                self.rapid = p.mv.rapid;
                let mode = Command::MotionMode { rapid: self.rapid };
                self.out.push_back((Step::Send(mode, None), line));
            }
            self.out
                .push_back((Step::Send(Command::Move(wire_move(&p)), Some(p)), line));
        }
        self.tools = tools.map(|(i, c, l)| (i - n, c, l)).collect();
    }

    fn other(&mut self, op: &Op, line: usize) {
        let step = |s| (s, line);
        match op {
            Op::Dwell(s) => {
                let ms = paw_proto::units::Milli::from_f64(*s).0;
                self.out
                    .push_back(step(Step::Send(Command::Dwell { ms }, None)));
            }
            Op::Configure(c) => {
                self.cfg = (**c).clone();
                self.caps = lookahead::Caps::of(&self.cfg, self.tick_hz);
                for c in configure(&self.cfg, self.tick_hz) {
                    self.out.push_back(step(Step::Send(c, None)));
                }
            }
            Op::Wait => self.out.push_back(step(Step::Wait)),
            Op::EmergencyStop => self.out.push_back(step(Step::EmergencyStop)),
            Op::Motors(on) => {
                if !on {
                    self.out.push_back(step(Step::Wait));
                }
                let cmd = Command::Motors { enabled: *on };
                self.out.push_back(step(Step::Send(cmd, None)));
            }
            Op::Report(p) => self.out.push_back(step(Step::Report(*p))),
            Op::FeedOverride(percent) => {
                let cmd = Command::FeedOverride { percent: *percent };
                self.out.push_back(step(Step::Send(cmd, None)));
            }
            Op::Pause { optional } => {
                let optional = *optional;
                self.out.push_back(step(Step::Pause { optional }));
            }
            Op::Home(axes) => {
                for &k in axes {
                    let command = home_command(&self.cfg, k);
                    let require = true;
                    self.out.push_back(step(Step::Cycle { command, require }));
                }
            }
            Op::Probe { mv, away, require } => {
                let command = Command::Probe(ProbeMove {
                    target: mv.to.map(um),
                    feed: paw_proto::units::Milli::from_f64(mv.feed).0,
                    away: *away,
                });
                let require = *require;
                self.out.push_back(step(Step::Cycle { command, require }));
            }
            Op::Move(_) | Op::Tool { .. } => {}
        }
    }
}
