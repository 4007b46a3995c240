//! The axes' input shaping (`Command::Shaper`): the wire's shaper turned into the interrupt's
//! fixed-point taps here, in the main loop, and handed over with the machine standing.

use paw_hal::AXES;
use paw_motion::shaper::{Advance, ShaperKind, Taps};
use paw_motion::{MotionPort, SUB_SHIFT};
use paw_proto::msg::{ErrorCode, ShaperConfig, ShaperKind as WireKind};

use super::Device;

/// The step engine's shaper of a wire one.
fn kind(k: WireKind) -> ShaperKind {
    match k {
        WireKind::Zv => ShaperKind::Zv,
        WireKind::Mzv => ShaperKind::Mzv,
        WireKind::Zvd => ShaperKind::Zvd,
        WireKind::Ei => ShaperKind::Ei,
        WireKind::TwoHumpEi => ShaperKind::TwoHumpEi,
    }
}

impl<M: MotionPort> Device<M> {
    /// Sets one axis' shaper: `OutOfRange` for a frequency or damping the board cannot take
    /// (below the lowest frequency its history holds, among them), `Busy` for a change while
    /// the machine moves.
    pub(super) fn set_shaper(&mut self, c: &ShaperConfig) -> Result<(), ErrorCode> {
        let k = usize::from(c.axis.0);
        if k >= AXES {
            return Err(ErrorCode::NoSuchAxis);
        }
        let taps = match c.shaper {
            None => Taps::OFF,
            Some(s) => {
                let freq = f64::from(c.freq_mhz) / 1000.0;
                let damping = f64::from(c.damping_ppm) / 1e6;
                let profile_hz = self.cfg.tick_hz >> SUB_SHIFT;
                Taps::for_axis(kind(s), freq, damping, profile_hz)
                    .map_err(|_| ErrorCode::OutOfRange)?
            }
        };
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
    pub(super) fn set_advance(&mut self, k_us: u32, smooth_us: u32) -> Result<(), ErrorCode> {
        let profile_hz = self.cfg.tick_hz >> SUB_SHIFT;
        let adv = Advance::new(
            f64::from(k_us) / 1e6,
            f64::from(smooth_us) / 1e6,
            profile_hz,
        )
        .ok_or(ErrorCode::OutOfRange)?;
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
