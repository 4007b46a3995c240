//! The axes' input shaping (`Command::Shaper`) and E's pressure advance
//! (`Command::PressureAdvance`): the host works out their fixed point (paw-motion's `shaper`),
//! the board checks it — impulses it can run, weights summing to exactly one, its own profile
//! rate — and hands it to the interrupt with the machine standing. No float here.

use paw_hal::AXES;
use paw_motion::shaper::{Advance, Taps};
use paw_motion::MotionPort;
use paw_proto::msg::{AdvanceConfig, ErrorCode, ShaperConfig};

use super::Device;

impl<M: MotionPort> Device<M> {
    /// Whether fixed point counted at `profile_hz` is this board's.
    fn own_rate(&self, profile_hz: u32) -> Result<(), ErrorCode> {
        if profile_hz == self.engine.profile_hz() {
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
        self.change(Change::Taps(k, taps))
    }

    /// Sets the pressure advance on E: refused as [`Device::set_shaper`] is.
    pub(super) fn set_advance(&mut self, c: &AdvanceConfig) -> Result<(), ErrorCode> {
        self.own_rate(c.profile_hz)?;
        let adv = Advance::from_parts(c.half, c.gain).ok_or(ErrorCode::OutOfRange)?;
        self.change(Change::Advance(adv))
    }

    /// Makes `change` unless it changes nothing: only with the machine standing, and only
    /// where the history holds it.
    fn change(&mut self, change: Change) -> Result<(), ErrorCode> {
        let same = self.motion.shaping(|_, s| match change {
            Change::Taps(k, t) => s.taps(k) == t,
            Change::Advance(a) => s.advance() == a,
        });
        if same {
            return Ok(());
        }
        if !self.is_idle() {
            return Err(ErrorCode::Busy);
        }
        let made = self.motion.shaping(|e, s| {
            let x = e.position();
            match change {
                Change::Taps(k, t) => s.set_taps(k, t, &x),
                Change::Advance(a) => s.set_advance(a, &x),
            }
        });
        // Refused where the taps and the pressure advance's delay overrun the history.
        if made {
            Ok(())
        } else {
            Err(ErrorCode::OutOfRange)
        }
    }
}

/// What a shaping command changes.
#[derive(Clone, Copy)]
enum Change {
    /// One axis' taps.
    Taps(usize, Taps),
    /// The pressure advance.
    Advance(Advance),
}
