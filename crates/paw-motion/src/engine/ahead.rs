//! Feed holds planned ahead, outside the interrupt's critical section.
//!
//! A jerk-limited stop takes some 10 000 instructions to plan on the STM32F405 (75 µs: fifteen
//! step ticks at 200 kHz), too long to hold the step interrupt off. So the main loop takes a
//! copy of the engine in one short critical section, runs the copy's profile [`HOLD_AHEAD`]
//! profile ticks on (the engine is deterministic: the copy reaches the state the engine will
//! have), plans the stop from there outside any critical section, and hands it over in a second
//! short one with the profile tick it starts at ([`Engine::hold_at`]). The engine swaps it in at
//! that tick — if it is still running the same segment; otherwise the caller plans the old way.

use super::{Engine, EngineState};
use crate::planner::{plan_stop, EngineConfig};
use crate::segment::Segment;

/// Profile ticks between the copy and the stop (320 µs at 25 kHz): room for the planning.
pub const HOLD_AHEAD: u32 = 8;

impl Engine {
    /// The stop a feed hold swaps in now: [`plan_stop`] from this engine's velocity and
    /// acceleration on its current segment (`None` without one).
    pub fn stop_now(&self, cfg: &EngineConfig) -> Option<Segment> {
        let cur = self.current.as_ref()?;
        Some(plan_stop(cfg, self.velocity(), self.acceleration(), cur))
    }

    /// On a copy of the engine: the stop for [`Engine::hold_at`] and the profile tick it starts
    /// at — the copy's profile run [`HOLD_AHEAD`] profile ticks on, the stop planned from there.
    /// `None` where the copy cannot see that far ([`Engine::profile_ahead`]).
    pub fn plan_hold_ahead(mut self, cfg: &EngineConfig) -> Option<(Segment, u32)> {
        if !self.profile_ahead(HOLD_AHEAD) {
            return None;
        }
        Some((self.stop_now(cfg)?, self.profile_count.wrapping_add(1)))
    }

    /// Profile ticks run so far (wrapping).
    pub fn profile_count(&self) -> u32 {
        self.profile_count
    }

    /// On a copy of the engine: runs its profile `n` profile ticks on, as the engine will (no
    /// pins, no new segment). `false` when the current segment would end or the engine is not
    /// simply running by then: a hold planned from the copy would not fit the engine.
    pub fn profile_ahead(&mut self, n: u32) -> bool {
        for _ in 0..n {
            if self.state != EngineState::Running || self.current.is_none() {
                return false;
            }
            self.profile_count = self.profile_count.wrapping_add(1);
            self.advance();
        }
        self.state == EngineState::Running && self.current.is_some()
    }

    /// Whether a hold handed over with [`Engine::hold_at`] waits for its tick.
    pub fn hold_pending(&self) -> bool {
        self.pending_hold.is_some()
    }

    /// Hands over `decel`, planned from the state a copy reached with
    /// [`Engine::profile_ahead`], to replace the running segment at the profile tick whose
    /// count is `at`. Refused (`false`, nothing changed) unless the engine runs the segment
    /// `decel` stops and `at` is still ahead.
    pub fn hold_at(&mut self, decel: Segment, at: u32) -> bool {
        let ahead = at.wrapping_sub(self.profile_count) as i32 > 0;
        if !self.runs_plainly(&decel) || !ahead {
            return false;
        }
        self.pending_hold = Some((decel, at));
        true
    }

    /// At a profile tick: the pending hold starts if this is its tick (and the engine still
    /// runs its segment; else it is dropped and the engine runs on, as without a hold).
    pub(super) fn start_pending_hold(&mut self) {
        // The tick compared in place: the segment is copied only when it starts.
        if self
            .pending_hold
            .as_ref()
            .is_none_or(|h| h.1 != self.profile_count)
        {
            return;
        }
        let Some((decel, _)) = self.pending_hold.take() else {
            return;
        };
        if self.runs_plainly(&decel) {
            self.begin_hold(Some(decel));
        }
    }

    /// Running the segment `decel` stops, and not a homing or probing one (whose contact may
    /// replace it by its own stop meanwhile).
    fn runs_plainly(&self, decel: &Segment) -> bool {
        self.state == EngineState::Running
            && !self.stopping
            && self
                .current
                .as_ref()
                .is_some_and(|c| c.index == decel.index && c.watch.is_none())
    }
}
