//! The board's control buttons, as Grbl's control pins: e-stop (the step engine acts on it in
//! the profile tick it reads it; here the queue goes), feed hold and cycle start (a hold and a
//! resume, as the host's `FeedHold` and `Resume`, on the button's closing edge).

use paw_hal::switch::{CONTROLS, CYCLE_START, FEED_HOLD};
use paw_hal::SwitchInputs;
use paw_motion::{EngineState, MotionPort};

use super::Device;

impl<M: MotionPort> Device<M> {
    /// Main loop: arms the engine's reading of the buttons `out` wires, and acts on them.
    pub(super) fn buttons<O: SwitchInputs>(&mut self, out: &mut O) {
        let wired = out.wired() & CONTROLS;
        if wired != self.buttons_wired {
            self.buttons_wired = wired;
            self.motion.engine(|e, _| e.set_controls(wired));
        }
        if wired == 0 {
            return;
        }
        let (closed, state) = self.motion.engine(|e, _| (e.switches() & wired, e.state()));
        let pressed = closed & !self.buttons_closed;
        self.buttons_closed = closed;
        let queued = !self.lookahead.pending.is_empty() || !self.accounting.in_queue.is_empty();
        if state == EngineState::EStop && queued {
            // The e-stop button stopped the engine: drop what was queued, as an e-stop command.
            let (completed, position) = self.motion.engine(|e, queue| {
                while queue.next_segment().is_some() {}
                (e.completed(), e.position())
            });
            self.drop_queue(completed, position);
        }
        if pressed & FEED_HOLD != 0 {
            self.hold();
        }
        if pressed & CYCLE_START != 0 {
            self.resume();
        }
    }
}
