//! The device's side of its DC joints: the main loop's call into their loops, and when the
//! next is due (the loops themselves are `crate::joints`).

use paw_hal::{DcJoints, IsrIo};
use paw_motion::{Engine, MotionPort};

use super::Device;

impl<M: MotionPort> Device<M> {
    /// The main loop's machine I/O, every round: the control buttons (`device/buttons.rs`),
    /// then the DC joints' closed loops — each joint whose update is due reads its encoder,
    /// samples its reference at the engine's time and drives its bridge.
    pub fn control<O: IsrIo + DcJoints>(&mut self, out: &mut O) {
        self.buttons(out);
        // Without a joint, no critical section at all (the main loop calls this every round).
        if self.joints.next_due().is_none() {
            return;
        }
        let view = || {
            |e: &mut Engine, _: &mut dyn paw_motion::SegmentSource| {
                let running = e
                    .current()
                    .map(|c| (c.index, c.duration_ticks(), e.ticks_left()));
                let view = crate::joints::EngineView {
                    ticks: e.ticks(),
                    running,
                    state: e.state(),
                };
                (view, e.completed())
            }
        };
        let (mut v, completed) = self.motion.engine(view());
        if completed != self.accounting.reported {
            // A segment finished since the last look: account for it first, so its joints'
            // reference ends where it ended.
            self.account_finished();
            v = self.motion.engine(view()).0;
        }
        self.joints.control(&v, out);
    }

    /// The step tick at which [`Device::control`] next has work, if any joint is configured
    /// (a simulated board runs its clock to it).
    pub fn next_control_tick(&self) -> Option<u64> {
        self.joints.next_due()
    }
}
