//! Telling a live board from a dead one: how long every host wait may last.
//!
//! No wait on the board has a fixed length. A wait goes on as long as the board answers and
//! its motion progresses, however long a move is (a `G1 F60` move of 50 s, or the emulated
//! board running several times slower than the wall clock). It fails only when
//!
//! - the board has said nothing for [`SILENCE`] (it is switched off, unplugged, frozen), or
//! - it reports `Running` on a move of this session's and its step position, trace checksum,
//!   queue and finished count stay the same for [`STANDSTILL`] (the board stands where it
//!   should move).
//!
//! A dwell, a tool change, a DC-joint segment (its joints move, its steppers may not), a feed
//! hold or an idle board are not expected to move: they never count as standing still.

use std::collections::BTreeMap;
use std::time::{Duration, Instant};

use paw_proto::msg::{Command, MachineState, Status};

/// How long the board may say nothing before a wait gives up on it.
pub const SILENCE: Duration = Duration::from_secs(5);

/// How long a board running a move of this session's may stand still before a wait gives up.
pub const STANDSTILL: Duration = Duration::from_secs(8);

/// What a status says about motion: any change of it is progress.
type Mark = ([i32; 4], u32, MachineState, u16, u32);

/// The watch on one board's answers and motion.
#[derive(Debug, Clone)]
pub struct Watch {
    heard: Instant,
    progressed: Instant,
    mark: Option<Mark>,
    /// Queued commands sent and not yet finished: whether each moves steppers.
    queued: BTreeMap<u32, bool>,
    finished: u32,
}

/// Whether a queued command is expected to move the steppers while it runs.
fn moves(cmd: &Command) -> bool {
    matches!(
        cmd,
        Command::Move(_) | Command::Moves(_) | Command::Home(_) | Command::Probe(_)
    )
}

impl Watch {
    /// A watch that has just heard the board (at `now`).
    pub fn new(now: Instant) -> Self {
        Self {
            heard: now,
            progressed: now,
            mark: None,
            queued: BTreeMap::new(),
            finished: 0,
        }
    }

    /// `cmd` went out as commands `index ..` (one per move of a batch).
    pub fn sent(&mut self, index: u32, cmd: &Command) {
        let slots = u32::from(cmd.queue_slots());
        let m = moves(cmd);
        for k in 0..slots {
            self.queued.insert(index.wrapping_add(k), m);
        }
    }

    /// Bytes came from the board at `now`.
    pub fn heard(&mut self, now: Instant) {
        self.heard = now;
    }

    /// The board finished every queued command up to `command`, `finished` in all.
    pub fn finished(&mut self, command: u32, finished: u32, now: Instant) {
        self.queued = self.queued.split_off(&command.wrapping_add(1));
        if finished != self.finished {
            self.finished = finished;
            self.progressed = now;
        }
    }

    /// A status report arrived at `now`.
    pub fn status(&mut self, s: &Status, now: Instant) {
        let mark = (
            s.steps,
            s.trace_checksum,
            s.state,
            s.queue_depth,
            self.finished,
        );
        if self.mark != Some(mark) || !self.should_move(s.state) {
            self.progressed = now;
        }
        self.mark = Some(mark);
    }

    /// Whether a board in `state` is expected to move now: running one of this session's
    /// moves, or decelerating for a hold.
    fn should_move(&self, state: MachineState) -> bool {
        matches!(state, MachineState::Running | MachineState::Holding)
            && self.queued.values().next().copied().unwrap_or(false)
    }

    /// Forgets the commands of an earlier session (a new handshake numbers from 0).
    pub fn reset(&mut self, now: Instant) {
        *self = Self::new(now);
    }

    /// How long the board has said nothing, at `now`.
    pub fn quiet(&self, now: Instant) -> Duration {
        now.saturating_duration_since(self.heard)
    }

    /// Why a wait for `what` must give up at `now`, if it must: the board has been silent
    /// for longer than `silence`, or has stood still on a move for longer than [`STANDSTILL`].
    pub fn verdict(&self, now: Instant, silence: Duration) -> Option<Dead> {
        let quiet = self.quiet(now);
        if quiet > silence {
            return Some(Dead::Silent(quiet));
        }
        let still = now.saturating_duration_since(self.progressed);
        let moving = self.mark.is_some_and(|m| self.should_move(m.2));
        (moving && still > STANDSTILL).then_some(Dead::StandsStill(still))
    }
}

/// Why a board counts as gone.
#[derive(Debug, Clone, Copy, PartialEq, Eq)]
pub enum Dead {
    /// Nothing heard from it for this long.
    Silent(Duration),
    /// It reports running a move but has not moved for this long.
    StandsStill(Duration),
}

#[cfg(test)]
mod tests {
    use super::*;
    use paw_proto::msg::LinearMove;

    fn status(steps: i32, state: MachineState) -> Status {
        Status {
            steps: [steps, 0, 0, 0],
            position: [0; 4],
            state,
            queue_depth: 3,
            trace_checksum: steps as u32,
            starved: 0,
            switches: 0,
        }
    }

    fn a_move() -> Command {
        Command::Move(LinearMove {
            target: [1000, 0, 0, 0],
            feed: 1000,
            ramp: 0,
            entry: 0,
            exit: 0,
        })
    }

    #[test]
    fn a_board_that_keeps_stepping_is_never_given_up_on_however_long_the_move() {
        let t0 = Instant::now();
        let mut w = Watch::new(t0);
        w.sent(0, &a_move());
        for k in 0..1000u32 {
            let now = t0 + Duration::from_secs(u64::from(k));
            w.heard(now);
            w.status(&status(k as i32, MachineState::Running), now);
            assert_eq!(w.verdict(now, SILENCE), None, "at {k} s");
        }
    }

    #[test]
    fn a_board_running_a_move_without_stepping_is_given_up_on_after_the_standstill_time() {
        let t0 = Instant::now();
        let mut w = Watch::new(t0);
        w.sent(0, &a_move());
        let s = status(7, MachineState::Running);
        let mut verdict = None;
        for k in 0..100u64 {
            let now = t0 + Duration::from_millis(100 * k);
            w.heard(now);
            w.status(&s, now);
            verdict = w.verdict(now, SILENCE);
            if verdict.is_some() {
                assert!(now - t0 > STANDSTILL && now - t0 <= STANDSTILL + Duration::from_secs(1));
                break;
            }
        }
        assert!(matches!(verdict, Some(Dead::StandsStill(_))));
    }

    #[test]
    fn a_dwell_a_hold_or_an_idle_board_may_stand_still_as_long_as_it_answers() {
        let t0 = Instant::now();
        for (cmd, state) in [
            (Command::Dwell { ms: 60_000 }, MachineState::Running),
            (a_move(), MachineState::Hold),
            (a_move(), MachineState::Idle),
        ] {
            let mut w = Watch::new(t0);
            w.sent(0, &cmd);
            let s = status(7, state);
            for k in 0..600u64 {
                let now = t0 + Duration::from_millis(100 * k);
                w.heard(now);
                w.status(&s, now);
                assert_eq!(w.verdict(now, SILENCE), None, "{cmd:?} {state:?}");
            }
        }
    }

    #[test]
    fn a_silent_board_is_given_up_on_after_the_silence_and_a_finished_move_stops_counting() {
        let t0 = Instant::now();
        let mut w = Watch::new(t0);
        w.sent(0, &a_move());
        w.sent(1, &Command::Dwell { ms: 60_000 });
        let later = t0 + SILENCE + Duration::from_millis(1);
        assert!(matches!(w.verdict(later, SILENCE), Some(Dead::Silent(_))));
        // The move finished: the dwell runs, which stands still.
        w.heard(later);
        w.finished(0, 1, later);
        w.status(&status(7, MachineState::Running), later);
        let much_later = later + STANDSTILL * 2;
        w.heard(much_later);
        w.status(&status(7, MachineState::Running), much_later);
        assert_eq!(w.verdict(much_later, SILENCE), None);
    }
}
