//! Machine outputs besides the steppers — spindle or laser, coolant, fan, RC servos — and their
//! embedded-hal adapters. The step engine sets them in queue order, between two moves, through
//! [`crate::ToolOutputs::set_tool`]; so no division happens where they are set.

use embedded_hal::digital::OutputPin;
use embedded_hal::pwm::SetDutyCycle;
use serde::{Deserialize, Serialize};

/// A machine output besides the steppers.
#[derive(Debug, Clone, Copy, PartialEq, Eq, Serialize, Deserialize)]
pub enum Tool {
    /// Spindle speed or laser power (PWM): value = duty in 1/65 535 of full.
    Spindle,
    /// Mist coolant (M7): value 0 = off, anything else on.
    CoolantMist,
    /// Flood coolant (M8): value 0 = off, anything else on.
    CoolantFlood,
    /// Part-cooling fan (PWM): value = duty in 1/65 535 of full.
    Fan,
    /// RC servo `n`: value = pulse width in µs.
    Servo(u8),
}

/// Full scale of a duty value: 65 535 = always on.
pub const FULL_DUTY: u16 = u16::MAX;

/// A PWM output driven by a duty fraction (spindle, laser, fan).
#[derive(Debug)]
pub struct PwmTool<P> {
    pin: P,
}

impl<P: SetDutyCycle> PwmTool<P> {
    /// Wraps a PWM channel.
    pub fn new(pin: P) -> Self {
        Self { pin }
    }

    /// Sets the duty to `value` / 65 535 of the channel's maximum (multiply and shift only).
    pub fn set(&mut self, value: u16) {
        let max = u32::from(self.pin.max_duty_cycle());
        let duty = (u32::from(value) * max + u32::from(FULL_DUTY) / 2) >> 16;
        let _ = self.pin.set_duty_cycle(duty.min(max) as u16);
    }
}

/// An RC-servo output: a PWM channel at the servo's frame rate, driven by a pulse width.
#[derive(Debug)]
pub struct ServoTool<P> {
    pin: P,
    /// Duty units per µs × 2¹⁶ (set once, so setting a pulse needs no division).
    per_us: u32,
}

impl<P: SetDutyCycle> ServoTool<P> {
    /// Wraps a PWM channel running at a period of `period_us` µs (20 000 for 50 Hz).
    pub fn new(pin: P, period_us: u32) -> Self {
        let max = u64::from(pin.max_duty_cycle());
        let per_us = ((max << 16) / u64::from(period_us.max(1))).min(u64::from(u32::MAX)) as u32;
        Self { pin, per_us }
    }

    /// Sets the pulse width to `us` µs (clamped to the period).
    pub fn set(&mut self, us: u16) {
        let max = u32::from(self.pin.max_duty_cycle());
        let duty = ((u64::from(us) * u64::from(self.per_us)) >> 16).min(u64::from(max));
        let _ = self.pin.set_duty_cycle(duty as u16);
    }
}

/// A board's tool outputs over embedded-hal: one PWM channel type `P` (type-erased by the
/// board where its channels differ), one digital pin type `D`, up to `N` servos. Outputs the
/// board does not have are `None` and ignore what they are sent.
#[derive(Debug)]
pub struct ToolPins<P, D, const N: usize> {
    /// Spindle or laser PWM.
    pub spindle: Option<PwmTool<P>>,
    /// Fan PWM.
    pub fan: Option<PwmTool<P>>,
    /// Mist coolant relay or MOSFET.
    pub mist: Option<D>,
    /// Flood coolant relay or MOSFET.
    pub flood: Option<D>,
    /// RC servo channels, by number.
    pub servos: [Option<ServoTool<P>>; N],
}

impl<P: SetDutyCycle, D: OutputPin, const N: usize> ToolPins<P, D, N> {
    /// Sets one output.
    pub fn set(&mut self, tool: Tool, value: u16) {
        match tool {
            Tool::Spindle => self.spindle.as_mut().map_or((), |p| p.set(value)),
            Tool::Fan => self.fan.as_mut().map_or((), |p| p.set(value)),
            Tool::CoolantMist => set_digital(self.mist.as_mut(), value),
            Tool::CoolantFlood => set_digital(self.flood.as_mut(), value),
            Tool::Servo(n) => {
                if let Some(Some(s)) = self.servos.get_mut(usize::from(n)) {
                    s.set(value);
                }
            }
        }
    }
}

fn set_digital<D: OutputPin>(pin: Option<&mut D>, value: u16) {
    if let Some(p) = pin {
        let _ = if value != 0 {
            p.set_high()
        } else {
            p.set_low()
        };
    }
}

#[cfg(test)]
mod tests {
    use super::*;
    use core::convert::Infallible;

    struct Channel {
        max: u16,
        duty: u16,
    }
    impl embedded_hal::pwm::ErrorType for Channel {
        type Error = Infallible;
    }
    impl SetDutyCycle for Channel {
        fn max_duty_cycle(&self) -> u16 {
            self.max
        }
        fn set_duty_cycle(&mut self, duty: u16) -> Result<(), Infallible> {
            self.duty = duty;
            Ok(())
        }
    }

    #[test]
    fn a_duty_fraction_scales_to_the_channels_maximum() {
        let mut t = PwmTool::new(Channel { max: 1000, duty: 0 });
        t.set(FULL_DUTY);
        assert_eq!(t.pin.duty, 1000);
        t.set(FULL_DUTY / 2);
        assert_eq!(t.pin.duty, 500);
        t.set(0);
        assert_eq!(t.pin.duty, 0);
    }

    #[test]
    fn a_servo_pulse_in_microseconds_becomes_the_duty_of_a_20_ms_frame() {
        // A 50 Hz timer counting 20 000 per frame: one count per µs.
        let mut s = ServoTool::new(
            Channel {
                max: 20_000,
                duty: 0,
            },
            20_000,
        );
        s.set(1500);
        assert_eq!(s.pin.duty, 1500);
        // A 16-bit timer at 50 Hz: 65 535 counts per 20 ms, 3.27675 per µs.
        let mut s = ServoTool::new(
            Channel {
                max: 65_535,
                duty: 0,
            },
            20_000,
        );
        s.set(1000);
        assert!((i32::from(s.pin.duty) - 3277).abs() <= 1, "{}", s.pin.duty);
    }
}
