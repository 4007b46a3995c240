//! The device's own lookahead: moves wait here, still re-plannable, until the engine needs them.
//!
//! Whatever the link does, the board must always be able to stop at its acceleration limits.
//! So a received move is not turned into step-engine coefficients at once: it waits in the
//! [`Pending`] queue, and the main loop converts the oldest one only when the engine has less
//! than [`LEAD_MS`] of motion left. At that moment the move's exit speed is the highest from
//! which every move received after it can still bring the machine to standstill at the end of
//! the last one (a backward pass over the queue, GRBL's rule), capped by the junction speed the
//! host asked for. A move that arrives in time raises what its predecessors may leave at; one
//! that arrives late finds the machine slowing down or stopped — a *starved* stop, counted —
//! never a jump in speed.

use heapless::Deque;
#[allow(unused_imports)] // float methods come from here on targets whose core lacks them
use num_traits::Float;
use paw_hal::AXES;
use paw_motion::{LinearMove, MicrostepChange, TimingChange, ToolSet};

/// Moves (and other queued commands) the device holds before they become engine segments.
pub const PENDING: usize = 48;

/// How much motion the main loop keeps converted ahead of the engine, ms. Long enough for any
/// main-loop latency (a frame's decoding and planning), short enough that late arrivals still
/// raise the exit speeds.
pub const LEAD_MS: u32 = 20;

/// How long a machine at rest waits for the successor a move's host promised before it starts
/// the move alone, ms (a job's first move, or the first after the queue ran dry).
pub const START_WAIT_MS: u32 = 20;

/// One queued command, before it becomes a segment.
#[derive(Debug, Clone, Copy, PartialEq)]
pub(crate) enum Item {
    /// A linear move: limits resolved, `limits.v_exit` the junction cap into the next move,
    /// `v_entry` the cap into this one, `length` the path length (mm); `laser` the spindle
    /// duty at cruise when laser mode (M4) is on.
    Linear {
        mv: LinearMove,
        length: f32,
        laser: Option<u16>,
        /// The programmed feed (mm/s) and the axes' cap on the path speed: the feed override
        /// sets `mv.limits.v_max` from them.
        feed: f32,
        cap: f32,
        /// A rapid (G0): the rapid override applies, not the feed override.
        rapid: bool,
    },
    /// A tool output set between two moves, at `at`: it takes no time and does not stop them.
    Tool {
        index: u32,
        at: [i32; AXES],
        set: ToolSet,
    },
    /// A joint-space cubic to `target` steps, ending at `v_end` steps/s; `dc` the DC
    /// joints' part.
    Joint {
        index: u32,
        target: [i32; AXES],
        v_end: [f32; AXES],
        duration_s: f32,
        dc: Option<paw_proto::msg::JointEnds>,
    },
    /// A homing or probing cycle: it runs alone, when the engine has run everything before it.
    Cycle {
        index: u32,
        cycle: crate::device::Cycle,
    },
    /// A dwell (or a marker with a microstep change) of `ticks` at `at`.
    Wait {
        index: u32,
        at: [i32; AXES],
        ticks: u32,
        microstep: Option<MicrostepChange>,
        /// A driver's new timing, applied in queue order.
        timing: Option<TimingChange>,
    },
}

impl Item {
    /// A command the host promised a successor: a linear move with an exit above standstill,
    /// or a joint segment that ends moving (its steppers or its DC joints).
    pub(crate) fn promises_successor(&self) -> bool {
        match self {
            Self::Linear { mv, .. } => mv.limits.v_exit > 0.0,
            Self::Joint { v_end, dc, .. } => {
                v_end.iter().any(|v| *v != 0.0)
                    || dc.is_some_and(|d| d.end_velocity.iter().any(|v| *v != 0))
            }
            _ => false,
        }
    }
}

/// A queued command and the command index it answers for.
#[derive(Debug, Clone, Copy, PartialEq)]
pub(crate) struct Entry {
    pub command: u32,
    pub item: Item,
}

/// The pending queue.
pub(crate) type Pending = Deque<Entry, PENDING>;

/// Highest speed move `mv` may enter at so that it can leave at `exit` (mm/s).
fn entry_cap(mv: &LinearMove, length: f32, exit: f32) -> f32 {
    let braking = paw_plan::reach(exit, length, mv.limits.accel, mv.limits.jerk);
    mv.v_entry.min(mv.limits.v_max).min(braking)
}

/// The highest exit speed of the oldest pending move: what lets every later move still stop by
/// the end of the queue (non-linear commands start from rest), capped by its junction speed.
pub(crate) fn head_exit(pending: &Pending) -> f32 {
    let mut next_entry = 0.0f32;
    for e in pending.iter().rev().take(pending.len().saturating_sub(1)) {
        next_entry = match e.item {
            Item::Linear { mv, length, .. } => {
                let exit = mv.limits.v_exit.min(next_entry);
                entry_cap(&mv, length, exit)
            }
            Item::Tool { .. } => next_entry,
            _ => 0.0,
        };
    }
    match pending.front().map(|e| e.item) {
        Some(Item::Linear { mv, .. }) => mv.limits.v_exit.min(next_entry),
        _ => 0.0,
    }
}

/// Whether the queue holds a linear move after the oldest entry, past tool changes only: the
/// oldest move's successor has arrived.
pub(crate) fn successor_arrived(pending: &Pending) -> bool {
    pending
        .iter()
        .skip(1)
        .find(|e| !matches!(e.item, Item::Tool { .. }))
        .is_some()
}
