//! X, Y, Z and E's step and direction pins, all on port C, written a tick's worth at once: the
//! bits of every pin that changes go into one BSRR store, as grblHAL's STM32 drivers do, where
//! a pin-by-pin write computes each pin's register and bit again. Enable and microstep selects
//! stay embedded-hal pins ([`PinAxes`]): the main loop sets them rarely.

use paw_hal::{PinAxes, StepDir, AXES};
use stm32f4xx_hal::gpio::PinExt;
use stm32f4xx_hal::pac;

use crate::board::Pin;

/// Port C's index among the GPIO ports (A = 0).
const PORT_C: u8 = 2;

/// Masks of axes: every subset of the four.
const SUBSETS: usize = 1 << AXES;

/// The step and direction pins as port C bits, beside the pins themselves.
pub struct PortCSteps {
    /// For each subset of axes (bit k: axis k), the port bits of their step pins.
    step: [u16; SUBSETS],
    /// The same for their direction pins.
    dir: [u16; SUBSETS],
    /// The axes whose direction pin is inverted (bit k: axis k).
    inverted: u8,
    /// The pins (owned, so nothing else drives them), for enable and microstep selects.
    pins: PinAxes<Pin>,
}

impl PortCSteps {
    /// Takes `pins` over; `None` unless every step and direction pin is on port C.
    pub fn new(pins: PinAxes<Pin>) -> Option<Self> {
        let (mut step, mut dir) = ([0; SUBSETS], [0; SUBSETS]);
        let mut inverted = 0;
        for (k, a) in pins.axes.iter().enumerate() {
            if a.step.port_id() != PORT_C || a.dir.port_id() != PORT_C {
                return None;
            }
            for m in (0..SUBSETS).filter(|m| m & (1 << k) != 0) {
                step[m] |= 1 << a.step.pin_id();
                dir[m] |= 1 << a.dir.pin_id();
            }
            if a.invert_dir {
                inverted |= 1 << k;
            }
        }
        Some(Self {
            step,
            dir,
            inverted,
            pins,
        })
    }
}

/// The BSRR word that sets the pins (`bits` of each subset of axes) of the axes in `mask` to
/// their bit in `levels`: set bits in the low half, reset bits in the high half. Two table
/// reads, no loop.
#[inline(always)]
fn bsrr(bits: &[u16; SUBSETS], mask: u8, levels: u8) -> u32 {
    let at = |m: u8| u32::from(bits[usize::from(m) & (SUBSETS - 1)]);
    at(mask & levels) | at(mask & !levels) << 16
}

#[inline(always)]
fn write(w: u32) {
    // SAFETY: BSRR is write-only and atomic: the store changes only the pins whose bits are
    // set, all of them step or direction pins this value owns.
    let gpioc = unsafe { &*pac::GPIOC::ptr() };
    gpioc.bsrr().write(|r| unsafe { r.bits(w) });
}

impl StepDir for PortCSteps {
    #[inline(always)]
    fn set_steps(&mut self, mask: u8, levels: u8) {
        write(bsrr(&self.step, mask, levels));
    }
    #[inline(always)]
    fn set_dirs(&mut self, mask: u8, positive: u8) {
        write(bsrr(&self.dir, mask, positive ^ self.inverted));
    }
    fn set_enabled(&mut self, enabled: bool) {
        self.pins.set_enabled(enabled);
    }
    fn set_microstep(&mut self, axis: usize, levels: u8) {
        self.pins.set_microstep(axis, levels);
    }
}
