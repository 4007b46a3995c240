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
use crate::jerk::path_motion;
use crate::planner::{plan_linear, plan_stop, EngineConfig, LinearMove};
use crate::segment::{Resume, Segment};
#[allow(unused_imports)] // float methods come from here on targets whose core lacks them
use num_traits::Float;

/// Why [`Engine::plan_speed_ahead`] hands over no new speed.
#[derive(Debug, Clone, Copy, PartialEq, Eq)]
pub enum NoSpeed {
    /// A jerk-limited move in the middle of a speed change: ask again when it cruises.
    Ramping,
    /// Not for this move: no move, a homing or probing one, one that ends within the lead, or
    /// an exit the remainder cannot keep. It keeps its speed; the moves after it take the new.
    Never,
}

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
        self.pending_hold.is_some() && self.pending_is_hold
    }

    /// Whether a new speed handed over with [`Engine::replace_at`] waits for its tick.
    pub fn speed_pending(&self) -> bool {
        self.pending_hold.is_some() && !self.pending_is_hold
    }

    /// Hands over `decel`, planned from the state a copy reached with
    /// [`Engine::profile_ahead`], to replace the running segment at the profile tick whose
    /// count is `at`. Refused (`false`, nothing changed) unless the engine runs the segment
    /// `decel` stops and `at` is still ahead.
    pub fn hold_at(&mut self, decel: Segment, at: u32) -> bool {
        self.swap_at(decel, at, true)
    }

    /// Hands over `rest`, the remainder of the running segment planned again from the state a
    /// copy reached with [`Engine::profile_ahead`] (a new speed limit: an override that meets
    /// the move running), to replace it at the profile tick whose count is `at`; the move goes
    /// on as `rest` to the same target, the engine still running. Refused as
    /// [`Engine::hold_at`] is.
    pub fn replace_at(&mut self, rest: Segment, at: u32) -> bool {
        self.swap_at(rest, at, false)
    }

    fn swap_at(&mut self, seg: Segment, at: u32, hold: bool) -> bool {
        let ahead = at.wrapping_sub(self.profile_count) as i32 > 0;
        // A hold takes the place of a new speed waiting for its tick, never the other way.
        let room = self.pending_hold.is_none() || (hold && !self.pending_is_hold);
        if !self.runs_plainly(&seg) || !ahead || !room {
            return false;
        }
        self.pending_hold = Some((seg, at));
        self.pending_is_hold = hold;
        true
    }

    /// On a copy of the engine: the running move's remainder planned again for a new path
    /// speed limit `v_max` (mm/s) from where the copy's profile is [`HOLD_AHEAD`] profile
    /// ticks on, with the tick it starts at, for [`Engine::replace_at`]. It leaves at the exit
    /// speed the running segment promised — or, with `free_exit` (nothing converted after it
    /// yet), at most that and `v_max`. A trapezoid takes it at once; a jerk-limited move where
    /// its acceleration is zero (cruising), so the remainder starts as an S-curve does.
    pub fn plan_speed_ahead(
        mut self,
        cfg: &EngineConfig,
        v_max: f32,
        free_exit: bool,
    ) -> Result<(Segment, u32), NoSpeed> {
        let cur = *self.current.as_ref().ok_or(NoSpeed::Never)?;
        if cur.watch.is_some() || !(v_max > 0.0) {
            return Err(NoSpeed::Never);
        }
        if !self.profile_ahead(HOLD_AHEAD) {
            return Err(NoSpeed::Never);
        }
        let hz = cfg.profile_hz() as f32;
        let r = cur.resume;
        let (speed, along) =
            path_motion(self.velocity(), self.acceleration(), &r.path_per_step, hz);
        if r.jerk > 0.0 && along.abs() > r.accel * 1e-3 {
            return Err(NoSpeed::Ramping);
        }
        let promised = r.v_exit;
        let v_exit = if free_exit {
            promised.min(v_max)
        } else {
            promised
        };
        let mv = LinearMove {
            index: cur.index,
            target: cur.target,
            limits: Resume { v_max, v_exit, ..r },
            v_entry: speed,
        };
        let mut rest = plan_linear(cfg, self.x, &mv).map_err(|_| NoSpeed::Never)?;
        // The next segment starts at the promised speed: the rest must end there, or (free)
        // no faster.
        let off = rest.resume.v_exit - v_exit;
        let keeps = if free_exit {
            off <= 1e-3 * promised + 1e-3
        } else {
            off.abs() <= 1e-3 * promised + 1e-3
        };
        if !keeps {
            return Err(NoSpeed::Never);
        }
        rest.laser = cur.laser;
        Ok((rest, self.profile_count.wrapping_add(1)))
    }

    /// At a profile tick: the pending hold or new speed starts if this is its tick (and the
    /// engine still runs its segment; else it is dropped and the engine runs on, as without).
    pub(super) fn start_pending_hold(&mut self) {
        // The tick compared in place: the segment is copied only when it starts.
        if self
            .pending_hold
            .as_ref()
            .is_none_or(|h| h.1 != self.profile_count)
        {
            return;
        }
        let hold = self.pending_is_hold;
        let Some((seg, _)) = self.pending_hold.take() else {
            return;
        };
        if !self.runs_plainly(&seg) {
            return;
        }
        if hold {
            self.begin_hold(Some(seg));
        } else {
            // The same move goes on: no new index in the trace, its tick count runs on.
            self.current = Some(seg);
            self.phase = 0;
            self.enter_phase();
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
