//! Homing and probing: cycles that run alone. Each is a few moves — watched ones, which end
//! where a switch changes, and plain ones — that the main loop starts one after another as the
//! engine finishes them. A cycle starts when everything queued before it has run; queued
//! commands that arrive while it is queued or running are refused as `Busy` (the host waits
//! for the cycle's event), so the positions it ends at never invalidate a move already planned.

use paw_hal::{switch, AXES};
use paw_motion::{plan_linear, EngineState, LinearMove, MotionPort, Segment, Watch};
use paw_proto::msg::{
    ErrorCode, Event, HomeAxis, HomeOutcome, Micrometres, ProbeMove, ProbeResult,
};

use super::Device;
use crate::queue::Item;

/// A homing or probing cycle as received (distances in steps of its axis).
#[derive(Debug, Clone, Copy, PartialEq)]
pub(crate) enum Cycle {
    /// G38.x: towards `target` until the probe closes (or opens, `away`).
    Probe {
        target: [i32; AXES],
        feed: u32,
        away: bool,
    },
    /// One axis' homing cycle (see [`paw_proto::msg::HomeAxis`]).
    Home {
        axis: usize,
        toward: i32,
        seek: u32,
        feed: u32,
        search: i32,
        pull_off: i32,
        pull_off_um: Micrometres,
        home_um: Micrometres,
    },
}

/// The move of a cycle the engine is running.
#[derive(Debug, Clone, Copy, PartialEq, Eq)]
enum Phase {
    /// The probing move.
    Probe,
    /// Homing: fast, towards the switch.
    Seek,
    /// Homing: back off the switch.
    PullOff,
    /// Homing: slowly towards it again, from `start` (the axis' step there).
    Approach { start: i32 },
    /// Homing: to the home position.
    ToHome,
}

/// A cycle that has started.
#[derive(Debug, Clone, Copy, PartialEq)]
pub(crate) struct Active {
    command: u32,
    index: u32,
    cycle: Cycle,
    phase: Phase,
}

impl<M: MotionPort> Device<M> {
    /// Whether a cycle is queued or running (queued commands are refused until it reports).
    pub(super) fn cycle_busy(&self) -> bool {
        self.cycles.active.is_some()
            || self
                .lookahead
                .pending
                .iter()
                .any(|e| matches!(e.item, Item::Cycle { .. }))
    }

    /// Queues a homing cycle (`Command::Home`).
    pub(super) fn home(&mut self, command: u32, h: &HomeAxis) -> Result<(), ErrorCode> {
        let k = usize::from(h.axis.0);
        if k >= 3 {
            return Err(ErrorCode::NoSuchAxis);
        }
        if h.seek == 0 || h.feed == 0 || h.search <= 0 || h.pull_off <= 0 {
            return Err(ErrorCode::OutOfRange);
        }
        let a = self.axes[k];
        let steps = |um: Micrometres| a.to_steps(um).filter(|&s| s > 0);
        let (Some(search), Some(pull_off)) = (steps(h.search), steps(h.pull_off)) else {
            return Err(ErrorCode::OutOfRange);
        };
        // The home position must be a place the step counter can reach from anywhere.
        a.to_steps(h.home).ok_or(ErrorCode::OutOfRange)?;
        let cycle = Cycle::Home {
            axis: k,
            toward: if h.positive { 1 } else { -1 },
            seek: h.seek,
            feed: h.feed,
            search,
            pull_off,
            pull_off_um: h.pull_off,
            home_um: h.home,
        };
        self.queue_cycle(command, cycle)
    }

    /// Queues a probing move (`Command::Probe`).
    pub(super) fn probe(&mut self, command: u32, p: &ProbeMove) -> Result<(), ErrorCode> {
        if p.feed == 0 {
            return Err(ErrorCode::OutOfRange);
        }
        let target = self.targets(&p.target)?;
        self.limits(self.lookahead.tail, target, p.feed, 0)?;
        let cycle = Cycle::Probe {
            target,
            feed: p.feed,
            away: p.away,
        };
        self.queue_cycle(command, cycle)
    }

    fn queue_cycle(&mut self, command: u32, cycle: Cycle) -> Result<(), ErrorCode> {
        let item = Item::Cycle {
            index: self.accounting.queued,
            cycle,
        };
        self.lookahead.last_exit_cap = 0.0;
        self.push(command, item, self.lookahead.tail)
    }

    /// Starts a queued cycle (the engine has run everything before it).
    pub(super) fn start_cycle(&mut self, command: u32, index: u32, cycle: Cycle) {
        let phase = match cycle {
            Cycle::Probe { .. } => Phase::Probe,
            Cycle::Home { .. } => Phase::Seek,
        };
        let act = Active {
            command,
            index,
            cycle,
            phase,
        };
        self.cycles.active = Some(act);
        self.begin(act);
    }

    /// Queues the engine segment of `act`'s phase, from where the engine stands.
    fn begin(&mut self, act: Active) {
        let here = self.planned_steps();
        let (target, feed, watch) = match (act.cycle, act.phase) {
            (Cycle::Probe { target, feed, away }, _) => {
                (target, feed, Some((switch::PROBE, !away)))
            }
            (c @ Cycle::Home { .. }, phase) => {
                let Cycle::Home {
                    axis,
                    toward,
                    seek,
                    feed,
                    search,
                    pull_off,
                    ..
                } = c
                else {
                    return;
                };
                let mut t = here;
                let limit = Some((switch::limit(axis), true));
                let (d, f, w) = match phase {
                    Phase::Seek => (search, seek, limit),
                    Phase::PullOff => (-pull_off, seek, None),
                    Phase::Approach { .. } => (2 * pull_off, feed, limit),
                    Phase::ToHome | Phase::Probe => (0, seek, None),
                };
                t[axis] = here[axis].saturating_add(toward * d);
                if phase == Phase::ToHome {
                    t[axis] = self.home_steps(c).unwrap_or(here[axis]);
                }
                (t, f, w)
            }
        };
        let seg = self
            .limits(here, target, feed, 0)
            .ok()
            .and_then(|(limits, _, _)| {
                let mv = LinearMove {
                    index: act.index,
                    target,
                    limits,
                    v_entry: 0.0,
                };
                plan_linear(&self.engine_cfg(), self.lookahead.planned, &mv).ok()
            });
        let mut seg = seg.unwrap_or_else(|| Segment::marker(act.index, here));
        seg.watch = watch.map(|(mask, closed)| Watch { mask, closed });
        let _ = self.motion.enqueue(seg);
        self.lookahead.planned = core::array::from_fn(|k| i64::from(seg.target[k]) << 32);
    }

    /// The step of `Cycle::Home`'s home position, with the origin as it now stands.
    fn home_steps(&self, c: Cycle) -> Option<i32> {
        let Cycle::Home { axis, home_um, .. } = c else {
            return None;
        };
        let machine = i64::from(home_um) + self.lookahead.origin[axis];
        self.axes[axis].to_steps(i32::try_from(machine).ok()?)
    }

    /// Main-loop work of a running cycle: stops a watched move at its contact, and starts the
    /// next phase (or reports) when the engine has finished the last.
    pub(super) fn run_cycle(&mut self) {
        let Some(mut act) = self.cycles.active else {
            return;
        };
        let cfg = self.engine_cfg();
        // The queue first, then the engine: the interrupt may take a segment in between, and
        // only this order never sees both empty while one runs.
        let queued = self.motion.queued();
        let (busy, contact, position, completed) = self.motion.engine(|e, _| {
            if e.needs_stop() {
                if let Some(decel) = e.stop_now(&cfg) {
                    e.stop_at_contact(decel);
                }
            }
            let running = matches!(e.state(), EngineState::Idle | EngineState::Running);
            let busy = e.current().is_some() || !running;
            (busy, e.contact(), e.position(), e.completed())
        });
        if busy || queued > 0 {
            return;
        }
        // Every move of the cycle is accounted for (the last may have ended after this
        // round's accounting): they finish as the one cycle command.
        self.accounting.reported = completed;
        self.resync(position);
        let here = self.planned_steps();
        let next = match (act.cycle, act.phase) {
            (Cycle::Probe { .. }, _) => {
                let result = ProbeResult {
                    contact: contact.is_some(),
                    position: self.logical_um(contact.unwrap_or(here)),
                };
                self.cycles.last_probe = Some(result);
                return self.end_cycle(
                    act,
                    Event::Probed {
                        command: act.command,
                        result,
                    },
                );
            }
            (Cycle::Home { .. }, Phase::Seek) if contact.is_none() => Err(HomeOutcome::NotFound),
            (Cycle::Home { .. }, Phase::Seek) => Ok(Phase::PullOff),
            (Cycle::Home { axis, .. }, Phase::PullOff) => Ok(Phase::Approach { start: here[axis] }),
            (c @ Cycle::Home { axis, .. }, Phase::Approach { start }) => match contact {
                None => Err(HomeOutcome::NotFound),
                // Closed before a step was made: the pull-off did not release it.
                Some(at) if at[axis] == start => Err(HomeOutcome::Stuck),
                Some(at) => {
                    self.set_origin(c, at[axis]);
                    Ok(Phase::ToHome)
                }
            },
            (Cycle::Home { .. }, _) => Err(HomeOutcome::Homed),
        };
        match next {
            Ok(phase) => {
                act.phase = phase;
                self.cycles.active = Some(act);
                self.begin(act);
            }
            Err(outcome) => {
                if let (Cycle::Home { axis, .. }, HomeOutcome::NotFound | HomeOutcome::Stuck) =
                    (act.cycle, outcome)
                {
                    // A failed homing leaves the machine's position unknown: the board stands
                    // in alarm (latched until unlocked), as Grbl does.
                    let mask = switch::limit(axis);
                    self.motion.engine(|e, _| e.raise_alarm(mask));
                    self.alarm = Some((mask, act.command));
                    self.alarm_due = true;
                }
                self.end_cycle(
                    act,
                    Event::Homed {
                        command: act.command,
                        outcome,
                    },
                )
            }
        }
    }

    /// The slow approach closed the switch at step `at`: that point is `home + pull_off`
    /// towards the switch in machine coordinates (the axis then backs off to `home`).
    fn set_origin(&mut self, c: Cycle, at: i32) {
        let Cycle::Home {
            axis,
            toward,
            pull_off_um,
            home_um,
            ..
        } = c
        else {
            return;
        };
        let switch_um = i64::from(home_um) + i64::from(toward) * i64::from(pull_off_um);
        self.lookahead.origin[axis] = i64::from(self.axes[axis].to_um(at)) - switch_um;
    }

    /// Reports a cycle's end: its event, and the command as finished.
    fn end_cycle(&mut self, act: Active, event: Event) {
        self.cycles.active = None;
        self.cycles.event = Some(event);
        self.accounting.finished_count = self.accounting.finished_count.wrapping_add(1);
        self.accounting.finished = Some((act.command, self.accounting.finished_count));
        let position = self.lookahead.planned;
        self.resync(position);
    }

    /// For [`Device::check`]: the cycle started is taken as done where the host assumes it
    /// ends (a probe at its target, an axis homed at its home position), moving nothing.
    pub(super) fn assume_cycle_done(&mut self) {
        let Some(act) = self.cycles.active.take() else {
            return;
        };
        let mut at = self.planned_steps();
        match act.cycle {
            Cycle::Probe { target, .. } => at = target,
            c @ Cycle::Home { axis, home_um, .. } => {
                self.lookahead.origin[axis] =
                    i64::from(self.axes[axis].to_um(at[axis])) - i64::from(home_um);
                at[axis] = self.home_steps(c).unwrap_or(at[axis]);
            }
        }
        self.resync(core::array::from_fn(|k| i64::from(at[k]) << 32));
    }
}
