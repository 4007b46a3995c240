//! A parsed program turned into what is streamed: protocol commands with planned timing.

use paw_proto::msg::{Axis, AxisConfig as WireAxis, Command, HomeAxis, LinearMove};
use paw_proto::units::{Micrometres, Milli};

use crate::config::MachineConfig;
use crate::lookahead::{self, Planned};
use crate::stream::Streamer;
use crate::Program;

/// One thing the sender does.
#[derive(Debug, Clone, PartialEq)]
// Nearly every step is a `Send`: boxing it would add an allocation per move and save nothing.
#[allow(clippy::large_enum_variant)]
pub enum Step {
    /// Send this command. `planned` is the move it came from, for moves.
    Send(Command, Option<Planned>),
    /// Wait until the board is idle (M400, and before M18/M84).
    Wait,
    /// Print the planned position (M114).
    Report([f64; 4]),
    /// Emergency stop (M112): send it and stop streaming.
    EmergencyStop,
    /// M0 / M1 (`optional`): once everything before it has run, hold and wait for the
    /// operator to resume.
    Pause {
        /// M1.
        optional: bool,
    },
    /// A homing or probing cycle (`Command::Home`, `Command::Probe`): sent when the board is
    /// idle, and the stream waits for its result. `require`: anything but homed (homing) or a
    /// contact (G38.2, G38.4) is an error that ends the job.
    Cycle {
        /// The command.
        command: Command,
        /// Whether a failed cycle ends the job.
        require: bool,
    },
}

/// A program ready to stream.
#[derive(Debug, Clone, Default)]
pub struct Job {
    /// In order.
    pub steps: Vec<Step>,
    /// The G-code line each step came from (parallel to `steps`; 0 for the configuration
    /// sent before the program).
    pub lines: Vec<usize>,
    /// The first move whose feed the board's step rate capped, if any (said once per file).
    pub step_rate_cap: Option<crate::lookahead::StepRateCap>,
}

impl Job {
    fn push(&mut self, step: Step, line: usize) {
        self.steps.push(step);
        self.lines.push(line);
    }

    /// Leaves out the optional stops (`M1`), as a run without `--optional-stop` does.
    pub fn drop_optional_stops(&mut self) {
        let keep: Vec<bool> = self
            .steps
            .iter()
            .map(|s| !matches!(s, Step::Pause { optional: true }))
            .collect();
        let mut k = keep.iter();
        self.steps.retain(|_| *k.next().unwrap_or(&true));
        let mut k = keep.iter();
        self.lines.retain(|_| *k.next().unwrap_or(&true));
    }

    /// Moves in the job.
    pub fn moves(&self) -> impl Iterator<Item = &Planned> {
        self.steps.iter().filter_map(|s| match s {
            Step::Send(_, Some(p)) => Some(p),
            _ => None,
        })
    }

    /// Total planned time of motion and dwells, s.
    pub fn planned_duration(&self) -> f64 {
        self.steps
            .iter()
            .map(|s| match s {
                Step::Send(_, Some(p)) => p.duration(),
                Step::Send(Command::Dwell { ms }, None) => Milli(*ms).to_f64(),
                _ => 0.0,
            })
            .sum()
    }

    /// The commands only (what a board receives), for simulation.
    pub fn commands(&self) -> Vec<Command> {
        self.steps
            .iter()
            .filter_map(|s| match s {
                Step::Send(c, _) | Step::Cycle { command: c, .. } => Some(c.clone()),
                _ => None,
            })
            .collect()
    }
}

/// The four `ConfigureAxis` commands for a configuration, the shaping and pressure advance in
/// the fixed point of a board ticking at `tick_hz`, which switches are hard limits, and the
/// link watchdog when `host_timeout_ms` sets one.
pub fn configure(cfg: &MachineConfig, tick_hz: u32) -> Vec<Command> {
    cfg.axes
        .iter()
        .enumerate()
        .map(|(k, a)| {
            Command::ConfigureAxis(WireAxis {
                axis: Axis(k as u8),
                steps_per_mm_milli: Milli::from_f64(a.steps_per_mm).0,
                microstep: a.microstep as u16,
                invert: a.invert,
                max_feed: a.max_feed.round().max(1.0) as u32,
                max_accel: a.max_accel.round().max(1.0) as u32,
                max_jerk: a.max_jerk.round().clamp(0.0, 4.0e9) as u32,
                soft_limits: a.soft_limits.map(|(lo, hi)| (um(lo), um(hi))),
                driver: a.driver.map(crate::wire::driver),
                pulse_ns: a.step_pulse_ns.unwrap_or(0),
                dir_setup_ns: a.dir_setup_ns.unwrap_or(0),
                dual_edge: a.dual_edge,
            })
        })
        .chain(crate::shaping::commands(cfg, tick_hz))
        .chain(std::iter::once(Command::HardLimits {
            mask: cfg.limit_mask(),
        }))
        .chain((cfg.host_timeout_ms > 0).then_some(Command::HostTimeout {
            ms: cfg.host_timeout_ms,
        }))
        .collect()
}

/// Plans a program for a board ticking at `tick_hz` (each axis' step rate from its driver's
/// timing).
pub fn build(prog: &Program, cfg: &MachineConfig, tick_hz: u32) -> Job {
    let mut job = Job::default();
    for c in configure(cfg, tick_hz) {
        job.push(Step::Send(c, None), 0);
    }
    // Every run of moves is planned as it would be whole.
    let mut s = Streamer::exact(cfg, tick_hz);
    for (i, op) in prog.ops.iter().enumerate() {
        s.push(op, prog.lines.get(i).copied().unwrap_or(0));
    }
    s.flush();
    while let Some((step, line)) = s.pop() {
        job.push(step, line);
    }
    job.step_rate_cap = s.step_rate_cap();
    job
}

/// mm → µm, as the wire carries positions.
pub(crate) fn um(mm: f64) -> i32 {
    Micrometres::from_mm(mm).0
}

/// The homing cycle of axis `k` from its configuration: the switch is looked for over 1.5 ×
/// the travel (as Grbl does), so a machine started anywhere on the axis finds it.
pub(crate) fn home_command(cfg: &MachineConfig, k: usize) -> Command {
    let a = &cfg.axes[k];
    Command::Home(HomeAxis {
        axis: Axis(k as u8),
        positive: a.endstop == Some(crate::config::Endstop::Max),
        seek: Milli::from_f64(a.homing_seek).0,
        feed: Milli::from_f64(a.homing_feed).0,
        search: um(1.5 * a.travel),
        pull_off: um(a.pull_off),
        home: um(a.home_position),
    })
}

pub(crate) fn wire_move(p: &Planned) -> LinearMove {
    LinearMove {
        target: p.mv.to.map(um),
        feed: Milli::from_f64(p.mv.feed).0,
        ramp: lookahead::ramp_byte(p.mv.ramp),
        entry: lookahead::fraction(p.entry, p.mv.feed),
        exit: lookahead::fraction(p.exit, p.mv.feed),
    }
}
