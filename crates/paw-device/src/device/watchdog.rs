//! The link watchdog (`Command::HostTimeout`, machine config `host_timeout_ms`): a board that
//! hears no command from its host for that long while it moves holds, then drops its queue
//! once it stands — at the acceleration (or jerk) limit, keeping its exact position, as an
//! abort does. Off (0) by default and in every new session until its host turns it on.

use paw_motion::{EngineState, MotionPort};

use super::Device;

impl<M: MotionPort> Device<M> {
    /// A command arrived at the device's `now_ms`.
    pub(super) fn heard_host(&mut self) {
        self.session.last_command_ms = self.now_ms;
    }

    /// Main loop: stops the machine when its host has been silent too long while it moves.
    pub(super) fn watchdog(&mut self) {
        if self.session.host_timeout_ms == 0 || self.aborting {
            return;
        }
        let quiet = self.now_ms.saturating_sub(self.session.last_command_ms);
        if quiet <= u64::from(self.session.host_timeout_ms) {
            return;
        }
        let running = self
            .motion
            .engine(|e, _| matches!(e.state(), EngineState::Running | EngineState::Holding));
        if running || !self.lookahead.pending.is_empty() {
            self.aborting = true;
            self.hold();
            self.finish_abort();
        }
    }
}
