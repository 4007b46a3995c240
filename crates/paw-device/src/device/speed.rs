//! Overrides that meet the move running: the running move's remainder planned again for the
//! new speed and swapped in a few profile ticks ahead, the way feed holds are (`paw_motion`'s
//! `engine/ahead.rs`) — a trapezoid at once, a jerk-limited move once it cruises (in the middle
//! of a speed change it is asked again on every pass). The moves still pending take the
//! override when they are converted; the converted ones each when they start running.

use paw_motion::{EngineState, MotionPort, NoSpeed};

use super::Device;

/// A converted linear move's speed: its programmed feed and cap (mm/s), whether it is a rapid,
/// and the override (percent) it was planned with.
#[derive(Debug, Clone, Copy, PartialEq)]
pub(crate) struct Speed {
    /// The engine segment's index.
    pub seg: u32,
    pub feed: f32,
    pub cap: f32,
    pub rapid: bool,
    pub pct: u8,
}

impl<M: MotionPort> Device<M> {
    /// Notes the speed of a linear move just converted to segment `seg`.
    pub(super) fn converted_speed(&mut self, seg: u32, feed: f32, cap: f32, rapid: bool) {
        let pct = self.lookahead.override_pct(rapid);
        // As long as `in_queue` (one entry per converted segment): room by construction.
        let _ = self.lookahead.speeds.push_back(Speed {
            seg,
            feed,
            cap,
            rapid,
            pct,
        });
    }

    /// Forgets the speeds of segments up to and including `seg`, which finished.
    pub(super) fn speed_finished(&mut self, seg: u32) {
        while self
            .lookahead
            .speeds
            .front()
            .is_some_and(|s| seg.wrapping_sub(s.seg) as i32 >= 0)
        {
            self.lookahead.speeds.pop_front();
        }
    }

    /// Main loop: brings the running move to the override in force, when it was planned with
    /// another. A homing or probing move, one that ends within the planning's lead, or a
    /// jerk-limited one that ends before it cruises keeps its speed (the moves after it take
    /// the new one).
    pub(super) fn follow_override(&mut self) {
        if !self.lookahead.override_due {
            return;
        }
        let pct = [
            self.lookahead.override_pct(false),
            self.lookahead.override_pct(true),
        ];
        if self
            .lookahead
            .speeds
            .iter()
            .all(|s| s.pct == pct[usize::from(s.rapid)])
        {
            self.lookahead.override_due = false;
            return;
        }
        let running = self.motion.engine(|e, _| {
            let plain =
                e.state() == EngineState::Running && !e.hold_pending() && !e.speed_pending();
            e.current().filter(|_| plain).map(|c| c.index)
        });
        let Some(index) = running else { return };
        let Some(speed) = self
            .lookahead
            .speeds
            .iter()
            .find(|s| s.seg == index)
            .copied()
        else {
            return;
        };
        let want = pct[usize::from(speed.rapid)];
        if speed.pct == want {
            return;
        }
        let v_max = super::motion::overridden(speed.feed, speed.cap, want);
        // Nothing converted after it: its exit may come down with it.
        let free_exit = self.motion.queued() == 0;
        let cfg = self.engine_cfg();
        let copy = self.motion.engine(|e, _| e.clone());
        let planned = copy.plan_speed_ahead(&cfg, v_max, free_exit);
        if planned == Err(NoSpeed::Ramping) {
            return; // asked again on the next pass, until the S-curve cruises or ends
        }
        let planned = planned.ok();
        let handed =
            planned.filter(|&(rest, at)| self.motion.engine(|e, _| e.replace_at(rest, at)));
        // Done with this segment once handed over, or when it cannot be (it keeps its speed).
        let handed_over = handed.is_some() || planned.is_none();
        if let Some((rest, _)) = handed {
            if free_exit {
                self.lookahead.planned_exit = rest.resume.v_exit;
            }
        }
        if handed_over {
            if let Some(s) = self.lookahead.speeds.iter_mut().find(|s| s.seg == index) {
                s.pct = want;
            }
        }
    }
}
