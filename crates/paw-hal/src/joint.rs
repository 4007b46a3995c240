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

/// A counter for boards that fit no encoder (it reads 0).
#[derive(Debug, Clone, Copy, Default)]
pub struct NoCounter;

impl QuadratureCounter for NoCounter {
    fn count(&mut self) -> u16 {
        0
    }
}

/// One DC joint's hardware: its bridge and its encoder.
#[derive(Debug)]
pub struct DcJointPins<P, D, E> {
    /// The H-bridge.
    pub bridge: HBridge<P, D>,
    /// The encoder's counter.
    pub encoder: E,
}

/// A board's DC joints (PWM channels `P`, direction pins `D`, counters `E`), `None` where it
/// fits none.
#[derive(Debug)]
pub struct JointPins<P, D, E, const J: usize> {
    /// Joint 0 … J − 1.
    pub joints: [Option<DcJointPins<P, D, E>>; J],
}

impl<P: SetDutyCycle, D: OutputPin, E: QuadratureCounter, const J: usize> JointPins<P, D, E, J> {
    /// No joint fitted.
    pub fn none() -> Self {
        Self {
            joints: core::array::from_fn(|_| None),
        }
    }
}

impl<P: SetDutyCycle, D: OutputPin, E: QuadratureCounter, const J: usize> crate::DcJoints
    for JointPins<P, D, E, J>
{
    fn set_drive(&mut self, j: usize, duty: i32) {
        if let Some(Some(p)) = self.joints.get_mut(j) {
            p.bridge.set(duty);
        }
    }
    fn encoder(&mut self, j: usize) -> u16 {
        match self.joints.get_mut(j) {
            Some(Some(p)) => p.encoder.count(),
            _ => 0,
        }
    }
}
