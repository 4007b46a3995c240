//! DC joints: a motor on an H-bridge (a direction pin and a PWM channel) and a quadrature
//! encoder on its shaft. The device closes the loop in its main loop (paw-device's `joints`);
//! the board only drives the bridge and reads the counter.

use embedded_hal::digital::OutputPin;
use embedded_hal::pwm::SetDutyCycle;

use crate::FULL_DUTY;

/// DC joints a board may drive (`paw_proto::msg::JointConfig::joint` is 0 … `JOINTS − 1`).
pub const JOINTS: usize = 4;

/// A quadrature encoder's counter as the hardware holds it: a timer in encoder mode counts
/// both edges of both channels (×4) and wraps. The device extends it from the wrapping
/// difference between reads, so a 16-bit counter is enough if read at least once per 32 767
/// counts of travel.
pub trait QuadratureCounter {
    /// The counter's low 16 bits now.
    fn count(&mut self) -> u16;
}

/// An H-bridge driven by a direction pin and a PWM channel (sign–magnitude, as the L298,
/// DRV8871-style boards and most hobby motor shields take it).
#[derive(Debug)]
pub struct HBridge<P, D> {
    pwm: P,
    dir: D,
    invert: bool,
}

impl<P: SetDutyCycle, D: OutputPin> HBridge<P, D> {
    /// Wraps a PWM channel and a direction pin; `invert` swaps the direction pin's meaning.
    pub fn new(pwm: P, dir: D, invert: bool) -> Self {
        Self { pwm, dir, invert }
    }

    /// Drives the motor at `duty` / 65 535 of full voltage, forward when positive (clamped;
    /// multiply and shift only).
    pub fn set(&mut self, duty: i32) {
        let forward = (duty >= 0) != self.invert;
        let _ = if forward {
            self.dir.set_high()
        } else {
            self.dir.set_low()
        };
        let mag = duty.unsigned_abs().min(u32::from(FULL_DUTY));
        let max = u32::from(self.pwm.max_duty_cycle());
        let d = (mag * max + u32::from(FULL_DUTY) / 2) >> 16;
        let _ = self.pwm.set_duty_cycle(d.min(max) as u16);
    }
}
