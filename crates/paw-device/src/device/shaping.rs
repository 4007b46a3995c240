//! The axes' input shaping (`Command::Shaper`) and E's pressure advance
//! (`Command::PressureAdvance`): the host works out their fixed point (paw-motion's `shaper`),
//! the board checks it — impulses it can run, weights summing to exactly one, its own profile
//! rate — and hands it to the interrupt with the machine standing. No float here.

use paw_hal::AXES;
use paw_motion::shaper::{Advance, Taps};
use paw_motion::{MotionPort, SUB_SHIFT};
use paw_proto::msg::{AdvanceConfig, ErrorCode, ShaperConfig};

use super::Device;

impl<M: MotionPort> Device<M> {
    /// Whether fixed point counted at `profile_hz` is this board's.
    fn own_rate(&self, profile_hz: u32) -> Result<(), ErrorCode> {
        if profile_hz == self.cfg.tick_hz >> SUB_SHIFT {
            Ok(())
        } else {
            Err(ErrorCode::OutOfRange)
        }
    }

    /// Sets one axis' shaper: `OutOfRange` for impulses the board cannot run (or counted at
    /// another rate), `Busy` for a change while the machine moves.
    pub(super) fn set_shaper(&mut self, c: &ShaperConfig) -> Result<(), ErrorCode> {
        let k = usize::from(c.axis.0);
        if k >= AXES {
            return Err(ErrorCode::NoSuchAxis);
        }
        self.own_rate(c.profile_hz)?;
        let taps = Taps::from_parts(&c.impulses).ok_or(ErrorCode::OutOfRange)?;
        if self.motion.shaping(|_, s| s.taps(k)) == taps {
            return Ok(());
        }
        if !self.is_idle() {
            return Err(ErrorCode::Busy);
        }
        // Refused where the taps and the pressure advance's delay overrun the history.
        if self
            .motion
            .shaping(|e, s| s.set_taps(k, taps, &e.position()))
        {
            Ok(())
        } else {
            Err(ErrorCode::OutOfRange)
        }
    }

    /// Sets the pressure advance on E: refused as [`Device::set_shaper`] is.
    pub(super) fn set_advance(&mut self, c: &AdvanceConfig) -> Result<(), ErrorCode> {
        self.own_rate(c.profile_hz)?;
        let adv = Advance::from_parts(c.half, c.gain).ok_or(ErrorCode::OutOfRange)?;
        if self.motion.shaping(|_, s| s.advance()) == adv {
            return Ok(());
        }
        if !self.is_idle() {
            return Err(ErrorCode::Busy);
        }
        if self
            .motion
            .shaping(|e, s| s.set_advance(adv, &e.position()))
        {
            Ok(())
        } else {
            Err(ErrorCode::OutOfRange)
        }
    }
}
