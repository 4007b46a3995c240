//! The parts a [`Device`](super::Device) is made of, each owning one concern's state: the
//! host session, the lookahead queue, the homing and probing cycles, the accounting of what
//! finished. The device's `impl` blocks wire them together; what each part can decide alone
//! is here, with its tests.

use heapless::Deque;
use paw_hal::AXES;
use paw_proto::msg::{Command, ErrorCode, Event, ProbeResult, Reply};
use paw_proto::{Link, LinkConfig};

use super::{cycle, speed};
use crate::queue::{Item, Pending};

/// Replies and events waiting for room in the link window.
pub(crate) const OUTBOX: usize = 24;

/// The host session: the link, the replies waiting for it, how commands are numbered, and
/// whether this session refused one.
pub(crate) struct Session {
    pub link: Link<Reply, Command, 8, 8>,
    pub outbox: Deque<Reply, OUTBOX>,
    /// The index the next received command gets.
    pub next_command: u32,
    pub handshake_ok: bool,
    /// A command of this session was refused: every later one that would change the motion
    /// or the settings is refused too, until a new hello.
    pub refused: bool,
    /// The command index a refusal names: the command's own, or the move of a batch refused.
    pub refused_index: u32,
    /// Free slots the host was last told of (in an `Accepted` or a `Room` event).
    pub advertised: u16,
    /// The link watchdog's time (`Command::HostTimeout`), ms; 0: off.
    pub host_timeout_ms: u16,
    /// When the last command arrived (the device's ms clock).
    pub last_command_ms: u64,
}

impl Session {
    pub fn new() -> Self {
        Self {
            link: Link::new(LinkConfig::default()),
            outbox: Deque::new(),
            next_command: 0,
            handshake_ok: false,
            refused: false,
            refused_index: 0,
            advertised: 0,
            host_timeout_ms: 0,
            last_command_ms: 0,
        }
    }

    /// A new host: its commands are numbered from 0 again, replies meant for the previous one
    /// are dropped, its watchdog is off until it sets one.
    pub fn restart(&mut self) {
        self.next_command = 0;
        self.outbox.clear();
        self.handshake_ok = false;
        self.host_timeout_ms = 0;
    }

    /// Whether a command may be taken from the link: its reply, and the alarm, cycle and
    /// finished events a status reply may put ahead of it, have room.
    pub fn has_room(&self) -> bool {
        self.outbox.len() + 4 <= OUTBOX
    }

    /// Numbers a command that takes `indices` indices (a batch one per move): its first and
    /// last index.
    pub fn number(&mut self, indices: u32) -> (u32, u32) {
        let first = self.next_command;
        self.next_command = first.wrapping_add(indices);
        (first, first.wrapping_add(indices.saturating_sub(1)))
    }

    /// The index of the last command numbered.
    pub fn last_numbered(&self) -> u32 {
        self.next_command.wrapping_sub(1)
    }
}

/// The lookahead: the moves received and not yet planned, where the planned ones leave the
/// machine, where the received ones leave it, the overrides and the offsets.
pub(crate) struct Lookahead {
    /// Received commands not yet converted to engine segments.
    pub pending: Pending,
    /// Exact position after the last converted segment (2⁻³² steps): where the next starts.
    pub planned: [i64; AXES],
    /// Axis velocity at the end of the last converted segment (2⁻³² steps per tick).
    pub planned_velocity: [i64; AXES],
    /// Path speed the last converted segment leaves at, mm/s: the next one's entry cap.
    pub planned_exit: f32,
    /// Steps after the last received command: where the next received move starts.
    pub tail: [i32; AXES],
    /// Logical µm target of the last received move: what batch deltas add to.
    pub reference: [i32; AXES],
    /// Feed of the last received move (0.001 mm/min), for batches that keep it; 0 = none yet.
    pub feed: u32,
    /// Junction cap of the last received move into the next (mm/s).
    pub last_exit_cap: f32,
    /// Laser mode's power at cruise (M4), for the moves received from now on.
    pub laser: Option<u16>,
    /// The moves received now are rapids (`Command::MotionMode`).
    pub rapid_mode: bool,
    /// Feed override, percent of the programmed feed (100 until the host sets it).
    pub feed_override: u8,
    /// Rapid override, percent of the rapid speed.
    pub rapid_override: u8,
    /// An override changed since the converted moves were planned.
    pub override_due: bool,
    /// G92 offset: machine µm = logical µm + offset.
    pub offset: [i64; AXES],
    /// Where machine 0 is, µm of the step counter (0 until the axis is homed).
    pub origin: [i64; AXES],
    /// The speeds of the converted linear moves, in order (`device/speed.rs`).
    pub speeds: Deque<speed::Speed, { paw_motion::QUEUE + 2 }>,
    /// A `SegmentJoints` and its command index: the DC part of the segment that comes next.
    pub segment_joints: Option<(u32, paw_proto::msg::JointEnds)>,
}

impl Lookahead {
    pub fn new() -> Self {
        Self {
            pending: Deque::new(),
            planned: [0; AXES],
            planned_velocity: [0; AXES],
            planned_exit: 0.0,
            tail: [0; AXES],
            reference: [0; AXES],
            feed: 0,
            last_exit_cap: 0.0,
            laser: None,
            rapid_mode: false,
            feed_override: 100,
            rapid_override: 100,
            override_due: false,
            offset: [0; AXES],
            origin: [0; AXES],
            speeds: Deque::new(),
            segment_joints: None,
        }
    }

    /// The override in force for a move: the rapid override for rapids, the feed override
    /// for the rest, percent.
    pub fn override_pct(&self, rapid: bool) -> u8 {
        if rapid {
            self.rapid_override
        } else {
            self.feed_override
        }
    }

    /// Sets the feed override (`feed`: 10…200 %) or the rapid override (1…100 %): the moves
    /// not yet planned take it at once, the running move once `override_due` is seen.
    pub fn set_override(&mut self, feed: bool, percent: u8) -> Result<(), ErrorCode> {
        let range = if feed { 10..=200 } else { 1..=100 };
        if !range.contains(&percent) {
            return Err(ErrorCode::OutOfRange);
        }
        if feed {
            self.feed_override = percent;
        } else {
            self.rapid_override = percent;
        }
        self.override_due = true;
        let pct = [self.override_pct(false), self.override_pct(true)];
        for e in self.pending.iter_mut() {
            if let Item::Linear {
                mv,
                feed,
                cap,
                rapid,
                ..
            } = &mut e.item
            {
                mv.limits.v_max = super::motion::overridden(*feed, *cap, pct[usize::from(*rapid)]);
            }
        }
        Ok(())
    }
}

/// The homing and probing cycles: the one running, its end still to report, the last probe.
pub(crate) struct Cycles {
    /// The homing or probing cycle running, if any.
    pub active: Option<cycle::Active>,
    /// A cycle's end, still to be reported.
    pub event: Option<Event>,
    /// The last probing move's result since power-on.
    pub last_probe: Option<ProbeResult>,
}

impl Cycles {
    pub fn new() -> Self {
        Self {
            active: None,
            event: None,
            last_probe: None,
        }
    }
}

/// What was queued and what finished: the segments in the engine's queue and their commands,
/// the finished commands still to report, the starved stops.
pub(crate) struct Accounting {
    /// (command index, ticks, engine segment index) of the converted segments not yet seen
    /// finished, in order.
    pub in_queue: Deque<(u32, u32, u32), { paw_motion::QUEUE + 2 }>,
    /// Engine completions already accounted for.
    pub reported: u32,
    /// The last command seen finished and how many have finished this session, when the host
    /// has not been told yet.
    pub finished: Option<(u32, u32)>,
    /// Queued commands finished this session.
    pub finished_count: u32,
    /// Segments queued so far: the move index of the step trace, which must not depend on how
    /// many status queries the host interleaved.
    pub queued: u32,
    /// Starved stops since boot.
    pub starved: u32,
}

impl Accounting {
    pub fn new() -> Self {
        Self {
            in_queue: Deque::new(),
            reported: 0,
            finished: None,
            finished_count: 0,
            queued: 0,
            starved: 0,
        }
    }

    /// A new host session counts its finished commands from 0.
    pub fn restart(&mut self) {
        self.finished = None;
        self.finished_count = 0;
    }

    /// The queued segment at the head finished: its command is the last finished, and the
    /// engine segment index it had (for the joints' and speeds' bookkeeping).
    pub fn finish_head(&mut self) -> Option<u32> {
        let (command, _, seg) = self.in_queue.pop_front()?;
        self.finished_count = self.finished_count.wrapping_add(1);
        self.finished = Some((command, self.finished_count));
        Some(seg)
    }

    /// The one event that stands for every command finished since the host was last told.
    pub fn finished_event(&mut self) -> Option<Reply> {
        let (command, finished) = self.finished.take()?;
        Some(Reply::Event(Event::MoveFinished { command, finished }))
    }
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn a_session_numbers_a_batch_by_its_moves_and_starts_again_from_zero_for_a_new_host() {
        let mut s = Session::new();
        assert_eq!(s.number(1), (0, 0));
        assert_eq!(s.number(8), (1, 8), "a batch of eight takes eight indices");
        assert_eq!(s.last_numbered(), 8);
        let _ = s.outbox.push_back(Reply::Probe(None));
        s.handshake_ok = true;
        s.host_timeout_ms = 500;
        s.restart();
        assert_eq!(s.number(1), (0, 0));
        assert!(s.outbox.is_empty() && !s.handshake_ok && s.host_timeout_ms == 0);
    }

    #[test]
    fn a_session_takes_a_command_only_while_four_replies_still_fit() {
        let mut s = Session::new();
        while s.has_room() {
            let _ = s.outbox.push_back(Reply::Probe(None));
        }
        assert_eq!(s.outbox.len(), OUTBOX - 3);
        assert!(s.outbox.len() + 4 > OUTBOX && s.outbox.len() < OUTBOX);
    }

    #[test]
    fn an_override_out_of_its_range_is_refused_and_changes_nothing() {
        let mut q = Lookahead::new();
        assert_eq!(q.set_override(true, 9), Err(ErrorCode::OutOfRange));
        assert_eq!(q.set_override(true, 201), Err(ErrorCode::OutOfRange));
        assert_eq!(q.set_override(false, 0), Err(ErrorCode::OutOfRange));
        assert_eq!(q.set_override(false, 101), Err(ErrorCode::OutOfRange));
        assert_eq!((q.feed_override, q.rapid_override), (100, 100));
        assert!(!q.override_due);
        assert_eq!(q.set_override(true, 150), Ok(()));
        assert_eq!(q.set_override(false, 25), Ok(()));
        assert_eq!((q.override_pct(false), q.override_pct(true)), (150, 25));
        assert!(q.override_due, "the running move is told");
    }

    #[test]
    fn accounting_reports_every_finished_segment_in_one_event_counted_from_the_restart() {
        let mut a = Accounting::new();
        for (command, seg) in [(4, 10), (5, 11), (7, 12)] {
            let _ = a.in_queue.push_back((command, 100, seg));
        }
        assert_eq!(a.finish_head(), Some(10));
        assert_eq!(a.finish_head(), Some(11));
        let event = Reply::Event(Event::MoveFinished {
            command: 5,
            finished: 2,
        });
        assert_eq!(a.finished_event(), Some(event));
        assert_eq!(a.finished_event(), None, "told once");
        a.restart();
        assert_eq!(a.finish_head(), Some(12));
        assert_eq!(a.finished, Some((7, 1)), "a new session counts from 1");
        assert_eq!(a.finish_head(), None, "nothing queued: nothing finishes");
    }
}
